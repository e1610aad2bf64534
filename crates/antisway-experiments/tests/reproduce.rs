//! The study machinery on a few cells: bookkeeping exact, physics-given orderings, outputs.
use antisway_control::config::{ControllerConfig, ControllerKind};
use antisway_experiments::cases::{Case, Study, WindCase, PAPER_CASES};
use antisway_experiments::paper::{paper_cell, PaperController};
use antisway_experiments::{report, reproduce, ReproduceOptions, Reproduction};
#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

/// The transcription of the paper's numbers is self-consistent: each reported reduction
/// equals 1 − controlled peak / uncontrolled peak of the same cell (to the paper's rounding).
#[test]
fn paper_reductions_match_paper_peaks() {
    let mut checked = 0;
    for c in PAPER_CASES {
        let Some(none) = paper_cell(c.study, c.wind, PaperController::None) else {
            continue;
        };
        for k in [PaperController::Pid, PaperController::FuzzyPid] {
            if let Some(cell) = paper_cell(c.study, c.wind, k) {
                let red = 100.0 * (1.0 - cell.peak_offset_mm / none.peak_offset_mm);
                let printed = cell.reduction_pct.unwrap();
                assert!(
                    (red - printed).abs() < 0.1,
                    "{c:?} {k:?}: {red:.2} vs printed {printed}"
                );
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 8);
}

/// The study of `controllers` on the paper's cases that `keep` picks (`record`: with traces).
fn study(
    controllers: Vec<ControllerConfig>,
    keep: impl Fn(&Case) -> bool,
    record: bool,
) -> Reproduction {
    let cases = PAPER_CASES.iter().copied().filter(|c| keep(c)).collect();
    reproduce(&ReproduceOptions {
        controllers,
        cases,
        record,
        ..Default::default()
    })
    .unwrap()
}

/// The shipped controllers that `keep` picks.
fn shipped(keep: impl Fn(&ControllerConfig) -> bool) -> Vec<ControllerConfig> {
    antisway_experiments::builtin_controllers()
        .into_iter()
        .filter(|c| keep(c))
        .collect()
}

/// The controllers of these kinds, with their paper defaults.
fn of_kinds(kinds: &[ControllerKind]) -> Vec<ControllerConfig> {
    kinds
        .iter()
        .map(|&k| ControllerConfig::of_kind(k))
        .collect()
}

fn small_study() -> Reproduction {
    study(
        of_kinds(&[
            ControllerKind::None,
            ControllerKind::Pid,
            ControllerKind::FeedforwardFuzzyPid,
        ]),
        |c| c.study == Study::Simulation && c.wind != WindCase::Head,
        true,
    )
}

#[test]
fn study_bookkeeping_and_physics() {
    let rep = small_study();
    assert_eq!(rep.runs.len(), 6);
    for case in &rep.cases {
        let none = rep.find_kind(case, ControllerKind::None).unwrap();
        let pid = rep.find_kind(case, ControllerKind::Pid).unwrap();
        let ff = rep
            .find_kind(case, ControllerKind::FeedforwardFuzzyPid)
            .unwrap();
        // Reduction is exactly 1 − peak/peak_none.
        let expect = 100.0 * (1.0 - pid.summary.peak_offset_mm / none.summary.peak_offset_mm);
        assert!((pid.reduction_pct.unwrap() - expect).abs() < 1e-12);
        assert!(none.reduction_pct.is_none());
        // The paper's cell is attached to its own controller kind only.
        assert!(pid.paper.is_some() && ff.paper.is_none());
        // The uncontrolled robot leans with the rear arm (δ > 0 side) and returns.
        assert!(none.summary.max_offset_mm > 10.0 && none.summary.min_offset_mm > -0.5);
        // Feedback of any kind removes most of it; the plan feedforward + observer
        // removes more than PID alone, since it does not wait for δ to move.
        assert!(pid.summary.peak_offset_mm < 0.1 * none.summary.peak_offset_mm);
        assert!(ff.summary.peak_offset_mm < pid.summary.peak_offset_mm);
        // Every sample recorded, joint limits respected by the commands.
        let tr = pid.trace.as_ref().unwrap();
        assert_eq!(tr.len(), pid.summary.samples);
        assert!(tr
            .iter()
            .all(|s| s.forearm_speed_command.abs() <= 1.0 + 1e-12));
    }
    // Tailwind pushes δ further than calm air without control (wind on the sway side).
    let calm = rep.find_kind(&rep.cases[0], ControllerKind::None).unwrap();
    let tail = rep.find_kind(&rep.cases[1], ControllerKind::None).unwrap();
    assert!(tail.summary.peak_offset_mm > calm.summary.peak_offset_mm);
}

#[test]
fn outputs_are_written_with_the_named_fields() {
    let rep = small_study();
    let dir = TmpPath::fresh("reproduce", "outputs");
    let md = report::write_all(
        &rep,
        &dir,
        std::path::Path::new("controllers"),
        false,
        10,
        0.0,
    )
    .unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let runs = summary.as_array().unwrap();
    assert_eq!(runs.len(), 6);
    for r in runs {
        for f in [
            "study",
            "wind",
            "controller",
            "peak_offset_mm",
            "min_offset_mm",
            "max_offset_mm",
            "std_offset_mm",
            "reduction_pct",
            "paper_peak_offset_mm",
        ] {
            assert!(r.get(f).is_some(), "missing {f}");
        }
        let csv = dir.join(r["csv"].as_str().unwrap());
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        assert!(lines.next().unwrap().starts_with("time_s,body_offset_mm,"));
        // 41.05 s at 1 kHz, every 10th sample: 4106 rows.
        assert_eq!(lines.count(), 4106);
    }
    let claims: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("claims.json")).unwrap()).unwrap();
    assert!(claims.as_array().is_some_and(|c| !c.is_empty()));
    let report = std::fs::read_to_string(md).unwrap();
    assert!(report.contains("| study | wind | controller |"));
    assert!(report.contains("## Simulation study"));
    // The noisy-sensor table says when each peak happened, beside the ideal run's.
    assert!(report.contains("| std δ (mm) | ideal-sensor peak (mm) | at (s) |"));
    // The PID-family loops, linearised: the feedforward controller with its observer too.
    assert!(report.contains("## The loop, linearised"));
    assert!(
        report.contains("| pid | slip | Kp 0.3000, Ki 0.0720, Kd 0.00050 | yes |"),
        "{report}"
    );
    assert!(report.contains("| pid | stick | Kp 0.3000, Ki 0.0720, Kd 0.00050 | yes |"));
    assert!(
        report.contains("| feedforward-fuzzy-pid | slip"),
        "{report}"
    );
    // Along the crossings: the analysis re-simulates each run, to the same peak.
    assert!(report.contains("### Along the crossing"));
    let pid_tail = rep.find_kind(&rep.cases[1], ControllerKind::Pid).unwrap();
    let row = format!(
        "| paper-tail | pid | {:.3} | 83 of 83 | none |",
        pid_tail.summary.peak_offset_mm
    );
    assert!(report.contains(&row), "{row}\n{report}");
}

#[test]
fn duplicate_labels_are_an_error() {
    let c = ControllerConfig::of_kind(ControllerKind::Pid);
    let e = reproduce(&ReproduceOptions {
        controllers: vec![c.clone(), c],
        record: false,
        ..Default::default()
    })
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("label"), "{e}");
}

/// Our claim, as shipped: the feedforward controller's peak is at most a quarter of the
/// paper's fuzzy PID's (as printed, and with its gains floored at 0) in the tailwind and
/// prototype-like cells.
#[test]
fn feedforward_peak_is_at_most_a_quarter_of_fuzzy_pids() {
    let controllers = shipped(|c| {
        c.kind == ControllerKind::FeedforwardFuzzyPid
            || (c.kind == ControllerKind::FuzzyPid && c.fuzzy.rules == "paper")
    });
    assert_eq!(controllers.len(), 3);
    let rep = study(
        controllers,
        |c| c.wind == WindCase::Tail || c.study == Study::Prototype,
        false,
    );
    for case in &rep.cases {
        let ff = rep
            .find_kind(case, ControllerKind::FeedforwardFuzzyPid)
            .unwrap()
            .summary
            .peak_offset_mm;
        for f in rep
            .runs
            .iter()
            .filter(|r| r.case == *case && r.controller.kind == ControllerKind::FuzzyPid)
        {
            assert!(
                ff <= 0.25 * f.summary.peak_offset_mm,
                "{case:?}: {ff} vs {} ({})",
                f.summary.peak_offset_mm,
                f.label()
            );
        }
    }
}

/// The printed rule tables let the scheduled gains go negative (the reason the fuzzy PID
/// as printed can run away); the classic ΔKd table as well.
#[test]
fn scheduled_gains_can_go_negative_on_the_printed_tables() {
    use antisway_experiments::reproduce::scheduled_gain_range;
    use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
    let base = [0.3, 0.072, 0.0005];
    let (lo, hi) = scheduled_gain_range(&fuzzy_pid(DkdTable::AsPrinted), base);
    assert!(lo[0] < 0.0 && lo[2] < 0.0, "{lo:?}");
    assert!(hi[0] > 0.6 && hi[2] > 0.04, "{hi:?}");
    // Table 4 as printed is Table 2, so ΔKd spans exactly a tenth of ΔKp's span.
    assert!(((hi[2] - lo[2]) - 0.1 * (hi[0] - lo[0])).abs() < 1e-9);
    let (lo_c, _) = scheduled_gain_range(&fuzzy_pid(DkdTable::Classic), base);
    assert!(lo_c[2] < 0.0);
}

/// Without a `none` controller no reduction can be computed, so the "> 95 %" claim has no
/// verdict — it used to say "holds" with an empty detail while every run of this diverging
/// PID (kp < 0) ran away; with the baseline it fails.
#[test]
fn reduction_claim_without_a_baseline_is_not_checked_and_a_diverging_pid_fails_it() {
    use antisway_experiments::report::ClaimStatus;
    let mut bad = ControllerConfig::of_kind(ControllerKind::Pid);
    bad.pid.kp = -0.3;
    let on_case_1 = |controllers| study(controllers, |c| *c == PAPER_CASES[1], false);
    let reduction = |rep: &Reproduction| {
        report::claims(rep)
            .into_iter()
            .find(|c| c.claim.contains("cuts the uncontrolled peak"))
            .unwrap()
    };
    let alone = reduction(&on_case_1(vec![bad.clone()]));
    assert_eq!(alone.status, ClaimStatus::NotChecked, "{alone:?}");
    assert!(
        alone.unchecked.contains("no `none` controller"),
        "{alone:?}"
    );
    let mut with_baseline = of_kinds(&[ControllerKind::None]);
    with_baseline.push(bad);
    let with_none = reduction(&on_case_1(with_baseline));
    assert_eq!(with_none.status, ClaimStatus::Fails, "{with_none:?}");
    assert!(
        with_none.detail.starts_with("simulation tail: -"),
        "{with_none:?}"
    );
}

/// The Fig. 11 b/d and Fig. 17 analogues say in their titles which fuzzy PID they draw
/// (the gains-≥0 variant, where the printed one diverges), not just "fuzzy PID".
#[test]
fn figure_titles_name_the_fuzzy_pid_variant_drawn() {
    let controllers = shipped(|c| {
        c.kind == ControllerKind::None
            || (c.kind == ControllerKind::FuzzyPid && c.fuzzy.rules == "paper")
    });
    let rep = study(
        controllers,
        |c| c.wind == WindCase::Tail || c.wind == WindCase::Fans,
        true,
    );
    let dir = TmpPath::dir("reproduce", "figure-titles");
    antisway_experiments::figures::write_figures(&rep, &dir, None).unwrap();
    for stem in ["fig11b_d_tailwind", "fig17_before_after"] {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("fuzzy-pid (gains ≥ 0)"), "{stem}");
        assert!(
            svg.contains("fuzzy-pid diverged (fig11_16_diverged)"),
            "{stem}"
        );
    }
}

/// A write error names the path once and keeps the OS reason as its source (the CLI's
/// `{:#}` used to print the reason twice).
#[test]
fn write_errors_name_the_path_and_give_the_reason_once() {
    let rep = study(
        of_kinds(&[ControllerKind::None]),
        |c| *c == PAPER_CASES[0],
        false,
    );
    let e = report::write_all(
        &rep,
        std::path::Path::new("/proc/antisway-nope"),
        std::path::Path::new("controllers"),
        false,
        10,
        0.0,
    )
    .unwrap_err();
    // What anyhow's `{:#}` prints: the message, then each source.
    let mut chain = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        chain += &format!(": {s}");
        source = s.source();
    }
    assert!(chain.starts_with("writing /proc/antisway-nope"), "{chain}");
    assert_eq!(chain.matches("os error").count(), 1, "{chain}");
}

/// The report says why the printed fuzzy PID loses the swing in the tailwind: its loop, frozen
/// along the run, goes unstable at 15.34 s with the joint still free (the analysis along the
/// crossing, not saturation).
#[test]
fn the_report_says_the_fuzzy_pids_loop_goes_first() {
    let rep = study(
        of_kinds(&[
            ControllerKind::None,
            ControllerKind::Pid,
            ControllerKind::FuzzyPid,
        ]),
        |c| c.study == Study::Simulation && c.wind == WindCase::Tail,
        true,
    );
    let dir = TmpPath::fresh("reproduce", "along");
    let md = report::write_all(
        &rep,
        &dir,
        std::path::Path::new("controllers"),
        false,
        100,
        0.0,
    )
    .unwrap();
    let report = std::fs::read_to_string(md).unwrap();
    assert!(
        report.contains(
            "its loop, frozen along the run, is unstable from 15.34 s with the joint still free"
        ),
        "{report}"
    );
    assert!(
        report.contains("| paper-tail | fuzzy-pid | 292.421 |"),
        "{report}"
    );
}
