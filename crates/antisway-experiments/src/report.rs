//! Tables, CSV, summary.json, the paper's claims checked, and report.md.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use antisway_control::config::ControllerKind;
use serde::Serialize;

use crate::cases::{Case, Study, WindCase};
use crate::reproduce::{Reproduction, RunRecord};
use crate::{io_err, ExperimentError};

/// One entry of summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    pub study: &'static str,
    pub wind: &'static str,
    pub controller: String,
    pub kind: &'static str,
    pub scenario: &'static str,
    /// The `--set` edits the scenario ran with (absent: the built-in scenario as shipped).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub scenario_edits: Vec<String>,
    pub peak_offset_mm: f64,
    pub peak_time_s: f64,
    pub min_offset_mm: f64,
    pub max_offset_mm: f64,
    pub std_offset_mm: f64,
    pub reduction_pct: Option<f64>,
    pub paper_peak_offset_mm: Option<f64>,
    pub paper_min_offset_mm: Option<f64>,
    pub paper_max_offset_mm: Option<f64>,
    pub paper_std_offset_mm: Option<f64>,
    pub paper_reduction_pct: Option<f64>,
    pub forearm_pitch_min_deg: f64,
    pub forearm_pitch_max_deg: f64,
    pub speed_saturations: usize,
    pub angle_limit_hits: usize,
    pub controller_faults: usize,
    /// For fuzzy-PID kinds: samples with a negative scheduled Kp / Kd, and the minima.
    pub schedule: Option<crate::controllers::ScheduleStats>,
    pub csv: Option<String>,
}

/// Whether a claim was found to hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClaimStatus {
    /// Computed in every case it speaks of, and true in each.
    Holds,
    /// False in at least one computed case.
    Fails,
    /// Not computable in some (or all) of its cases and false in none: no verdict.
    NotChecked,
}

impl ClaimStatus {
    /// How the terminal and report.md show it.
    pub fn name(self) -> &'static str {
        match self {
            ClaimStatus::Holds => "holds",
            ClaimStatus::Fails => "fails",
            ClaimStatus::NotChecked => "not checked",
        }
    }
}

/// A claim of the paper (or of ours), checked on this plant.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    pub claim: String,
    pub status: ClaimStatus,
    /// The computed cases, `; `-separated.
    pub detail: String,
    /// Why some cases could not be computed (empty when all were).
    pub unchecked: String,
}

impl Claim {
    /// Judges `claim` over `cases`: each is `(case name, Some((passed, text)))` when it could
    /// be computed, `(case name, None)` when not (`missing` says why). It holds only when
    /// there is at least one case and every case was computed and passed — never vacuously.
    fn judge(claim: String, cases: Vec<(String, Option<(bool, String)>)>, missing: &str) -> Claim {
        let mut detail = Vec::new();
        let mut not_computed = Vec::new();
        let mut failed = false;
        for (name, outcome) in &cases {
            match outcome {
                Some((passed, text)) => {
                    failed |= !passed;
                    detail.push(format!("{name}: {text}"));
                }
                None => not_computed.push(name.as_str()),
            }
        }
        let status = if failed {
            ClaimStatus::Fails
        } else if cases.is_empty() || !not_computed.is_empty() {
            ClaimStatus::NotChecked
        } else {
            ClaimStatus::Holds
        };
        let unchecked = if cases.is_empty() {
            "no cases to check it on".to_string()
        } else if not_computed.is_empty() {
            String::new()
        } else if not_computed.len() == cases.len() {
            missing.to_string()
        } else {
            format!("{missing} (not computed: {})", not_computed.join(", "))
        };
        Claim {
            claim,
            status,
            detail: detail.join("; "),
            unchecked,
        }
    }

    pub fn holds(&self) -> bool {
        self.status == ClaimStatus::Holds
    }
}

/// File-name-safe form of a label.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        match c {
            'a'..='z' | '0'..='9' => out.push(c),
            'A'..='Z' => out.push(c.to_ascii_lowercase()),
            '≥' => out.push_str("ge"),
            'Δ' => out.push('d'),
            _ => {
                if !out.ends_with('-') {
                    out.push('-')
                }
            }
        }
    }
    out.trim_matches('-').to_string()
}

pub fn csv_name(r: &RunRecord) -> String {
    format!(
        "{}-{}-{}.csv",
        r.case.study.name(),
        r.case.wind.name(),
        slug(r.label())
    )
}

pub fn summaries(rep: &Reproduction, with_csv: bool) -> Vec<RunSummary> {
    rep.runs
        .iter()
        .map(|r| {
            let s = &r.summary;
            RunSummary {
                study: r.case.study.name(),
                wind: r.case.wind.name(),
                controller: r.label().to_string(),
                kind: r.controller.kind.name(),
                scenario: r.case.scenario,
                scenario_edits: rep.scenarios.edits.clone(),
                peak_offset_mm: s.peak_offset_mm,
                peak_time_s: s.peak_time_s,
                min_offset_mm: s.min_offset_mm,
                max_offset_mm: s.max_offset_mm,
                std_offset_mm: s.std_offset_mm,
                reduction_pct: r.reduction_pct,
                paper_peak_offset_mm: r.paper.map(|p| p.peak_offset_mm),
                paper_min_offset_mm: r.paper.and_then(|p| p.min_offset_mm),
                paper_max_offset_mm: r.paper.and_then(|p| p.max_offset_mm),
                paper_std_offset_mm: r.paper.and_then(|p| p.std_offset_mm),
                paper_reduction_pct: r.paper.and_then(|p| p.reduction_pct),
                forearm_pitch_min_deg: s.forearm_pitch_min_deg,
                forearm_pitch_max_deg: s.forearm_pitch_max_deg,
                speed_saturations: s.counters.speed_saturations,
                angle_limit_hits: s.counters.angle_limit_hits,
                controller_faults: s.controller_faults,
                schedule: r.schedule,
                csv: (with_csv && r.trace.is_some()).then(|| format!("runs/{}", csv_name(r))),
            }
        })
        .collect()
}

fn opt(v: Option<f64>, digits: usize) -> String {
    match v {
        Some(x) => format!("{x:.digits$}"),
        None => "–".into(),
    }
}

/// The table: study | wind | controller | min δ | max δ | peak |δ| | std δ | reduction | paper.
pub fn table_markdown(rep: &Reproduction) -> String {
    let mut t = String::new();
    t.push_str("| study | wind | controller | min δ (mm) | max δ (mm) | peak \\|δ\\| (mm) | std δ (mm) | reduction vs none | paper peak (mm) | paper reduction |\n");
    t.push_str("|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in &rep.runs {
        let s = &r.summary;
        let _ = writeln!(
            t,
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {} |",
            r.case.study.name(),
            r.case.wind.name(),
            r.label(),
            s.min_offset_mm,
            s.max_offset_mm,
            s.peak_offset_mm,
            s.std_offset_mm,
            r.reduction_pct
                .map(|x| format!("{x:.2} %"))
                .unwrap_or("–".into()),
            opt(r.paper.map(|p| p.peak_offset_mm), 2),
            r.paper
                .and_then(|p| p.reduction_pct)
                .map(|x| format!("{x:.2} %"))
                .unwrap_or("–".into()),
        );
    }
    t
}

/// What the study ran on when its scenarios were edited (`reproduce --set`): the paper's
/// numbers are then beside a different plant, and the claims are checked on that plant.
pub fn edits_note(rep: &Reproduction) -> Option<String> {
    let e = &rep.scenarios.edits;
    (!e.is_empty()).then(|| {
        let said: Vec<String> = e.iter().map(|s| format!("--set {}", s.trim())).collect();
        format!(
            "Every case ran with its built-in scenario edited by {}: the paper's columns stay those \
             of the paper's robot, and the claims are checked on the edited plant.",
            said.join(" ")
        )
    })
}

/// The same table as aligned plain text for the terminal.
pub fn table_text(rep: &Reproduction) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{:<10} {:<5} {:<25} {:>9} {:>9} {:>9} {:>8} {:>9} {:>7}",
        "study",
        "wind",
        "controller",
        "min δ mm",
        "max δ mm",
        "peak mm",
        "std mm",
        "reduct.",
        "paper"
    );
    for r in &rep.runs {
        let s = &r.summary;
        let _ = writeln!(
            t,
            "{:<10} {:<5} {:<25} {:>9.3} {:>9.3} {:>9.3} {:>8.3} {:>9} {:>7}",
            r.case.study.name(),
            r.case.wind.name(),
            r.label(),
            s.min_offset_mm,
            s.max_offset_mm,
            s.peak_offset_mm,
            s.std_offset_mm,
            r.reduction_pct
                .map(|x| format!("{x:.2}%"))
                .unwrap_or("–".into()),
            opt(r.paper.map(|p| p.peak_offset_mm), 2),
        );
    }
    t
}

fn peak(rep: &Reproduction, case: &Case, label: &str) -> Option<f64> {
    rep.find(case, label).map(|r| r.summary.peak_offset_mm)
}

fn labels_of(rep: &Reproduction, kind: ControllerKind) -> Vec<String> {
    rep.controllers
        .iter()
        .filter(|c| c.kind == kind)
        .map(|c| c.display_name().to_string())
        .collect()
}

fn case_name(case: &Case) -> String {
    format!("{} {}", case.study.name(), case.wind.name())
}

/// The paper's claims and ours, checked on the runs.
/// Why a claim's case was not checked: its run is missing, or the peak it is measured
/// against is 0 (nothing swung: a ratio of 0/0 held "≤ ¼" and the reduction was NaN).
const NO_PEAK: &str = "a run is missing or its reference peak is 0 (a run too short to swing?)";

pub fn claims(rep: &Reproduction) -> Vec<Claim> {
    let mut out = Vec::new();
    let pid = labels_of(rep, ControllerKind::Pid);
    let fuzzy = labels_of(rep, ControllerKind::FuzzyPid);
    let ff = labels_of(rep, ControllerKind::FeedforwardFuzzyPid);
    if let Some(pid) = pid.first() {
        for f in &fuzzy {
            let cases = rep
                .cases
                .iter()
                .map(|case| {
                    // (A case where the PID's peak is 0 has nothing to compare: not checked.)
                    let both = peak(rep, case, pid).zip(peak(rep, case, f));
                    let outcome = both.filter(|&(p, _)| p > 0.0).map(|(p, q)| {
                        (
                            q < p,
                            format!("{q:.3} vs {p:.3} mm ({:+.1} %)", 100.0 * (q / p - 1.0)),
                        )
                    });
                    (case_name(case), outcome)
                })
                .collect();
            out.push(Claim::judge(
                format!(
                    "`{f}` has a lower peak |δ| than `{pid}` in every case (paper: −19 % to −39 %)"
                ),
                cases,
                NO_PEAK,
            ));
        }
    }
    // The reduction needs the uncontrolled run of the same case as its baseline.
    let has_none = rep
        .controllers
        .iter()
        .any(|c| c.kind == ControllerKind::None);
    let missing_baseline = if has_none {
        NO_PEAK
    } else {
        "no `none` controller in the set, so there is no uncontrolled peak to reduce \
         (add controllers/none.toml)"
    };
    for c in pid.iter().take(1).chain(fuzzy.iter()) {
        let cases = rep
            .cases
            .iter()
            .map(|case| {
                let outcome = rep
                    .find(case, c)
                    .and_then(|r| r.reduction_pct)
                    .map(|r| (r > 95.0, format!("{r:.2} %")));
                (case_name(case), outcome)
            })
            .collect();
        out.push(Claim::judge(
            format!("`{c}` cuts the uncontrolled peak by more than 95 % in every case (paper: 95.7–99.6 %)"),
            cases,
            missing_baseline,
        ));
    }
    let windy: Vec<&Case> = rep
        .cases
        .iter()
        .filter(|c| c.wind == WindCase::Tail || c.study == Study::Prototype)
        .collect();
    for o in &ff {
        for f in &fuzzy {
            let cases = windy
                .iter()
                .map(|case| {
                    let both = peak(rep, case, o).zip(peak(rep, case, f));
                    let outcome = both.filter(|&(_, b)| b > 0.0).map(|(a, b)| {
                        (
                            a <= 0.25 * b,
                            format!("{a:.3} vs {b:.3} mm (ratio {:.3})", a / b),
                        )
                    });
                    (case_name(case), outcome)
                })
                .collect();
            out.push(Claim::judge(
                format!("`{o}` peak |δ| ≤ ¼ of `{f}`'s in the tailwind and prototype-like cases"),
                cases,
                NO_PEAK,
            ));
        }
    }
    out
}

/// Writes one run's time series, every `every`-th control sample (1 = all, at 1 kHz).
pub fn write_csv(r: &RunRecord, path: &Path, every: usize) -> Result<(), ExperimentError> {
    let Some(trace) = &r.trace else {
        return Ok(());
    };
    let mut w = csv::Writer::from_path(path).map_err(|e| ExperimentError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let deg = 180.0 / std::f64::consts::PI;
    let err = |e: csv::Error| ExperimentError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    w.write_record([
        "time_s",
        "body_offset_mm",
        "measured_offset_mm",
        "swing_angle_deg",
        "forearm_pitch_deg",
        "rear_pitch_deg",
        "forearm_speed_command_rad_s",
        "wind_force_n",
        "friction_torque_nm",
        "contact",
    ])
    .map_err(err)?;
    for s in trace.iter().step_by(every.max(1)) {
        w.write_record(&[
            format!("{:.3}", s.time),
            format!("{:.6}", s.body_offset * 1e3),
            format!("{:.6}", s.measured_offset * 1e3),
            format!("{:.6}", s.swing_angle * deg),
            format!("{:.6}", s.forearm_pitch * deg),
            format!("{:.6}", s.rear_pitch * deg),
            format!("{:.6}", s.forearm_speed_command),
            format!("{:.4}", s.wind_force),
            format!("{:.4}", s.friction_torque),
            s.contact.to_string(),
        ])
        .map_err(err)?;
    }
    w.flush().map_err(io_err(path))
}

/// Writes runs/*.csv, summary.json (the list of runs) and claims.json into `dir`; returns
/// the summary path.
pub fn write_data(
    rep: &Reproduction,
    dir: &Path,
    csv_every: usize,
) -> Result<PathBuf, ExperimentError> {
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).map_err(io_err(&runs))?;
    let written: Result<Vec<()>, ExperimentError> = {
        use rayon::prelude::*;
        rep.runs
            .par_iter()
            .map(|r| write_csv(r, &runs.join(csv_name(r)), csv_every))
            .collect()
    };
    written?;
    // summary.json is the list of runs (the format); the claims go beside it.
    let path = dir.join("summary.json");
    write_json(&summaries(rep, true), &path)?;
    write_json(&claims(rep), &dir.join("claims.json"))?;
    Ok(path)
}

/// What report.md needs besides the runs.
pub struct ReportExtras<'a> {
    pub units: &'a [crate::reproduce::UnitsRow],
    pub noise: &'a [crate::reproduce::NoiseRow],
    /// Scheduled gain range of the paper rules as printed: (`[min]`, `[max]`) of Kp, Ki, Kd.
    pub gain_range: Option<([f64; 3], [f64; 3])>,
    /// Figure stems relative to the report's directory.
    pub figures: &'a [String],
    pub elapsed_s: f64,
    /// The PID-family controllers' loops, linearised (`crate::linear::loop_rows`).
    pub loops: &'a [crate::linear::LoopRow],
    /// The same controllers' loops along every case's crossing (`crate::linear::along_rows`).
    pub along: &'a [crate::linear::AlongRow],
}

fn find_label<'a>(
    rep: &'a Reproduction,
    case: &Case,
    kind: ControllerKind,
    nonneg: Option<bool>,
) -> Option<&'a RunRecord> {
    rep.runs.iter().find(|r| {
        r.case == *case
            && r.controller.kind == kind
            && r.controller.fuzzy.rules == "paper"
            && (nonneg.is_none()
                || r.controller.fuzzy.nonnegative_gains.unwrap_or(false) == nonneg.unwrap())
    })
}

/// a against b in per cent; "–" when b is 0 (nothing to compare: 0/0 printed "NaN %").
fn pct(a: f64, b: f64) -> String {
    let r = 100.0 * (a / b - 1.0);
    if r.is_finite() {
        format!("{r:+.1} %")
    } else {
        "–".into()
    }
}

fn study_paragraph(rep: &Reproduction, study: Study, x: &ReportExtras) -> String {
    let mut p = String::new();
    let cases: Vec<&Case> = rep.cases.iter().filter(|c| c.study == study).collect();
    // Uncontrolled peaks against the paper's (the calibration target).
    let mut none = Vec::new();
    for c in &cases {
        if let Some(r) = rep.find_kind(c, ControllerKind::None) {
            none.push(format!(
                "{} {:.2} mm (paper {})",
                c.wind.name(),
                r.summary.peak_offset_mm,
                opt(r.paper.map(|q| q.peak_offset_mm), 2)
            ));
        }
    }
    if none.is_empty() {
        p.push_str(
            "No `none` controller was run, so there is no uncontrolled peak to compare with. ",
        );
    } else {
        let _ = write!(
            p,
            "Without control the calibrated plant peaks at {}. ",
            none.join(", ")
        );
    }
    for c in &cases {
        let pid = find_label(rep, c, ControllerKind::Pid, None);
        let fz = find_label(rep, c, ControllerKind::FuzzyPid, Some(false));
        let fz0 = find_label(rep, c, ControllerKind::FuzzyPid, Some(true));
        let Some(pid) = pid else { continue };
        let ps = &pid.summary;
        let _ = write!(
            p,
            "**{}:** PID peaks at {:.3} mm ({} reduction; paper {} mm)",
            c.wind.name(),
            ps.peak_offset_mm,
            opt(pid.reduction_pct, 2) + " %",
            opt(pid.paper.map(|q| q.peak_offset_mm), 2)
        );
        if let Some(f) = fz {
            let fs = &f.summary;
            let diverged =
                f.reduction_pct.is_some_and(|r| r < 0.0) || fs.counters.angle_limit_hits > 0;
            if diverged {
                let _ = write!(
                    p,
                    "; the fuzzy PID as printed loses the swing: peak {:.1} mm, θ1 between {:.1}° and {:.1}°{}",
                    fs.peak_offset_mm,
                    fs.forearm_pitch_min_deg,
                    fs.forearm_pitch_max_deg,
                    if fs.counters.angle_limit_hits > 0 { " (it hits the joint's stop)" } else { "" }
                );
                // The analysis along the crossing says whether the loop or the actuator went first.
                let along = x
                    .along
                    .iter()
                    .find(|r| r.case == c.scenario && r.controller == f.label());
                if let Some(r) = along {
                    match (
                        r.summary.first_active_unstable_s,
                        r.summary.first_unstable_joint_free,
                    ) {
                        (Some(t), Some(true)) => {
                            let _ = write!(
                                p,
                                ", and its loop, frozen along the run, is unstable from {t:.2} s with the joint still free (\"Along the crossing\")"
                            );
                        }
                        (Some(t), _) => {
                            let _ = write!(
                                p,
                                ", its loop frozen along the run first unstable at {t:.2} s, the joint then at a limit"
                            );
                        }
                        _ => {}
                    }
                }
            } else {
                let _ = write!(
                    p,
                    "; the fuzzy PID as printed peaks at {:.3} mm ({} vs PID; paper {} mm)",
                    fs.peak_offset_mm,
                    pct(fs.peak_offset_mm, ps.peak_offset_mm),
                    opt(f.paper.map(|q| q.peak_offset_mm), 2)
                );
            }
        }
        if let Some(f) = fz0 {
            let _ = write!(
                p,
                "; with its gains floored at 0 it peaks at {:.3} mm ({} vs PID)",
                f.summary.peak_offset_mm,
                pct(f.summary.peak_offset_mm, ps.peak_offset_mm)
            );
        }
        for k in [ControllerKind::FeedforwardFuzzyPid, ControllerKind::Adrc] {
            if let Some(o) = rep.find_kind(c, k) {
                let _ = write!(p, "; `{}` {:.3} mm", o.label(), o.summary.peak_offset_mm);
            }
        }
        p.push_str(". ");
    }
    if let Some((lo, hi)) = x.gain_range {
        let _ = write!(
            p,
            "On the rule tables as printed the scheduled gains span Kp ∈ [{:.3}, {:.3}] rad/s per mm and \
             Kd ∈ [{:.4}, {:.4}] rad/s per mm/s: ΔKd's range (±0.06) is 120 × Kd0 = 0.0005, so wherever Table 4 \
             (a copy of Table 2) says N* the derivative gain is negative. ",
            lo[0], hi[0], lo[2], hi[2]
        );
    }
    for c in &cases {
        for r in rep
            .runs
            .iter()
            .filter(|r| r.case == **c && r.controller.kind == ControllerKind::FuzzyPid)
        {
            if let Some(st) = r.schedule {
                if st.samples == 0 {
                    continue;
                }
                let _ = write!(
                    p,
                    "`{}`, {}: scheduled Kd0 + ΔKd < 0 (before any floor) in {:.1} % of samples (min {:.4}), Kp0 + ΔKp < 0 in {:.1} % (min {:.3}). ",
                    r.label(),
                    c.wind.name(),
                    100.0 * st.negative_kd_samples as f64 / st.samples as f64,
                    st.min_kd,
                    100.0 * st.negative_kp_samples as f64 / st.samples as f64,
                    st.min_kp
                );
            }
        }
    }
    if study == Study::Prototype {
        p.push_str(
            "The prototype-like plant adds friction that varies along the line and the fans' force, but keeps the \
             ideal default sensor and the first-order servo; the paper's prototype had real sensing and actuation, \
             which this plant does not model — one reason to expect its controlled offsets (2–3 mm) to be larger \
             than ours. ",
        );
    }
    p
}

/// report.md: the table, the claims, one paragraph per study, the units check, the figures.
pub fn report_markdown(rep: &Reproduction, x: &ReportExtras) -> String {
    let mut m = String::new();
    m.push_str("# antisway reproduce: the paper's anti-swing study on the simulated robot\n\n");
    let _ = writeln!(
        m,
        "Made by `antisway reproduce` ({} runs of the 41.05 s crossing at 1 kHz control, {:.2} s wall time). \
         Every number below was computed by that command; the *paper* columns are the values the paper reports \
         (sections 5.2–5.3), shown for comparison. Offsets are the true body offset δ of the plant.\n",
        rep.runs.len(),
        x.elapsed_s
    );
    if let Some(note) = edits_note(rep) {
        let _ = writeln!(m, "**{note}**\n");
    }
    m.push_str("## Table\n\n");
    m.push_str(&table_markdown(rep));
    m.push_str("\n## The claims, checked\n\n");
    for c in claims(rep) {
        let _ = write!(m, "- **{}** — {}", c.status.name(), c.claim);
        if !c.detail.is_empty() {
            let _ = write!(m, ": {}", c.detail);
        }
        if !c.unchecked.is_empty() {
            let _ = write!(m, " — not checked: {}", c.unchecked);
        }
        m.push('\n');
    }
    m.push_str("\n## Simulation study (paper section 5.2)\n\n");
    m.push_str(&study_paragraph(rep, Study::Simulation, x));
    m.push_str("\n\n## Prototype-like study (paper section 5.3)\n\n");
    m.push_str(&study_paragraph(rep, Study::Prototype, x));
    m.push_str("\n\n## Units of the paper's gains\n\n");
    m.push_str(
        "The paper gives Kp = 0.3, Ki = 0.072, Kd = 0.0005 without units. Read with e in mm and ω in rad/s \
         (our default) or with ω in deg/s, the PID gives:\n\n| study | wind | controller | ω unit | peak \\|δ\\| (mm) | paper peak (mm) |\n|---|---|---|---|---:|---:|\n",
    );
    for u in x.units {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {:.3} | {} |",
            u.study,
            u.wind,
            u.controller,
            u.omega_unit,
            u.peak_offset_mm,
            opt(u.paper_peak_offset_mm, 2)
        );
    }
    // Which reading lands closer to the paper (in log ratio, summed over the cells).
    let score = |unit: &str| -> f64 {
        x.units
            .iter()
            .filter(|u| u.omega_unit == unit)
            .filter_map(|u| {
                u.paper_peak_offset_mm
                    .map(|p| (u.peak_offset_mm / p).ln().abs())
            })
            .sum()
    };
    let (rad, deg) = (score("rad/s"), score("deg/s"));
    if !x.units.is_empty() {
        let _ = writeln!(
            m,
            "\nSummed |ln(ours / paper)| over these cells: {rad:.2} with ω in rad/s, {deg:.2} with ω in deg/s — \
             the {} reading is the closer one on this plant (docs/controllers.md).",
            if rad <= deg { "rad/s" } else { "deg/s" }
        );
    }
    if !x.noise.is_empty() {
        let _ = writeln!(
            m,
            "\n## With a real angle sensor\n\nThe table above uses the ideal sensor. Rerun with white noise of \
             σβ = {}° on the swing angle and {} ms latency (the scenario's seed), the stable controllers give \
             (true δ):\n\n| study | wind | controller | peak \\|δ\\| (mm) | at (s) | std δ (mm) | ideal-sensor peak (mm) | at (s) |\n|---|---|---|---:|---:|---:|---:|---:|",
            crate::reproduce::NOISE_STD_DEG,
            crate::reproduce::NOISE_LATENCY_S * 1e3
        );
        let mut helped = Vec::new();
        for n in x.noise {
            let ideal = rep.runs.iter().find(|r| {
                r.case.study.name() == n.study
                    && r.case.wind.name() == n.wind
                    && r.label() == n.controller
            });
            let (ideal_peak, ideal_time) = (
                ideal.map(|r| r.summary.peak_offset_mm),
                ideal.map(|r| r.summary.peak_time_s),
            );
            let _ = writeln!(
                m,
                "| {} | {} | {} | {:.3} | {:.2} | {:.3} | {} | {} |",
                n.study,
                n.wind,
                n.controller,
                n.peak_offset_mm,
                n.peak_time_s,
                n.std_offset_mm,
                opt(ideal_peak, 3),
                opt(ideal_time, 2)
            );
            if let (Some(p), Some(t)) = (ideal_peak, ideal_time) {
                if n.peak_offset_mm < 0.5 * p {
                    helped.push(format!(
                        "`{}`, {} {}: {p:.3} mm at {t:.2} s → {:.3} mm at {:.2} s",
                        n.controller, n.study, n.wind, n.peak_offset_mm, n.peak_time_s
                    ));
                }
            }
        }
        if !helped.is_empty() {
            let _ = writeln!(
                m,
                "\nThe noisy sensor *lowers* the peak of {}. That is the angle noise, not the latency: \
                 it makes the measured rate ec swing across its whole ±15 mm/s domain, so a schedule with \
                 its gains floored at 0 no longer dwells in the cells where Kp0 + ΔKp and Kd0 + ΔKd are \
                 both ≤ 0 (e ≈ 0, ec ≳ +10 mm/s: δ falling), where the ideal-sensor run loses its grip \
                 when the wind stops; the noisy run's own peak is jitter (docs/controllers.md, \
                 \"Sensor noise and the floored fuzzy PID\").",
                helped.join("; ")
            );
        }
    }
    if !x.loops.is_empty() {
        m.push_str(&loops_section(x.loops));
    }
    m.push_str(&along_section(x.along));
    m.push_str("\n## Figures\n\n");
    for f in x.figures {
        let _ = writeln!(m, "![{f}](figures/{f}.png)\n");
    }
    m
}

/// "+GM dB / −GM dB": how far the loop gain may rise, and fall (a conditionally stable loop).
fn gain_margins(up: Option<f64>, down: Option<f64>) -> String {
    match (up, down) {
        (Some(u), Some(d)) => format!("+{u:.1} dB / {d:.1} dB"),
        (Some(u), None) => format!("+{u:.1} dB"),
        (None, Some(d)) => format!("{d:.1} dB"),
        (None, None) => "none".into(),
    }
}

/// The report's section on the linearised loops.
fn loops_section(rows: &[crate::linear::LoopRow]) -> String {
    let mut m = String::from(
        "\n## The loop, linearised\n\nThe PID-family controllers on the calm simulation plant at t = 0, \
         linearised with the wheel slipping and with it held, sampled at the control rate \
         (`antisway analyze`, docs/analysis.md). A fuzzy PID's gains are frozen at e = ec = 0, and its \
         last column counts the points of an 11 × 11 grid over its fuzzy inputs at which the loop with \
         the gains frozen there is stable.\n\n\
         | controller | loop | law | stable | phase margin | gain margin | delay margin | needs swing ζ above | frozen-gain points stable |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let pm = match (r.phase_margin_deg, r.gain_crossover_hz) {
            (Some(pm), Some(hz)) => format!("{pm:.1}° at {hz:.2} Hz"),
            _ => "none".into(),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.controller,
            r.regime.name(),
            r.law,
            if r.stable { "yes" } else { "**no**" },
            pm,
            gain_margins(r.gain_margin_db, r.gain_reduction_margin_db),
            r.delay_margin_s
                .map(|d| format!("{:.1} ms", d * 1e3))
                .unwrap_or_else(|| "none".into()),
            r.needs_damping_ratio
                .map(|z| format!("{z:.3}"))
                .unwrap_or_default(),
            r.frozen_stable
                .map(|(k, n)| format!("{k} of {n}"))
                .unwrap_or_default(),
        );
    }
    m
}

/// The interval of the report's analysis along the crossings (s).
pub const ALONG_EVERY: f64 = 0.5;

/// The report's table of the loops along each case's crossing.
fn along_section(rows: &[crate::linear::AlongRow]) -> String {
    let Some(first) = rows.first() else {
        return format!(
            "\n### Along the crossing\n\nNot analysed: the runs are shorter than {} s, the finest \
             interval of the analysis along a crossing.\n",
            crate::linear::MIN_ALONG_INTERVAL
        );
    };
    let mut m = format!(
        "\n### Along the crossing\n\nThe same loops along each case's simulated crossing: every {:.2} s the plant is \
         linearised at the run's pose (θ1 where the controller had moved it, θ5 and the wind of the plan) and the \
         law frozen at the gains the controller used then (`antisway analyze SCENARIO --controller C --along`). \
         \"Active\" is the loop of the contact regime the wheel was in; at an instant with the joint at its \
         speed or angle limit the loop is open, and the frozen loop does not describe it. The first unstable \
         instant is located to 10 ms.\n\n\
         | case | controller | peak \\|δ\\| (mm) | active loop stable | first unstable instant | least delay margin, slip / stick | instants at a joint limit |\n\
         |---|---|---|---|---|---|---|\n",
        first.summary.every_s
    );
    let dm = |v: Option<(f64, f64)>| match v {
        Some((t, d)) => format!("{:.1} ms ({t:.1} s)", d * 1e3),
        None => "none".into(),
    };
    for r in rows {
        let first = match (
            r.summary.first_active_unstable_s,
            r.summary.first_unstable_joint_free,
        ) {
            (Some(t), Some(true)) => format!("**{t:.2} s**, joint free"),
            (Some(t), _) => format!("{t:.2} s, joint at a limit"),
            (None, _) => "none".into(),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {:.3} | {} of {} | {} | {} / {} | {} |",
            r.case,
            r.controller,
            r.summary.peak_offset_mm,
            r.summary.active_stable,
            r.summary.instants,
            first,
            dm(r.summary.least_slip_delay_margin),
            dm(r.summary.least_stick_delay_margin),
            r.summary.at_limit
        );
    }
    m
}

/// Everything `reproduce` writes into `dir`: runs/*.csv, summary.json, figures/, report.md.
pub fn write_all(
    rep: &Reproduction,
    dir: &Path,
    base_dir: &Path,
    figures: bool,
    csv_every: usize,
    elapsed_s: f64,
) -> Result<PathBuf, ExperimentError> {
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    write_data(rep, dir, csv_every)?;
    let schedule = antisway_fuzzy::paper::fuzzy_pid(antisway_fuzzy::paper::DkdTable::AsPrinted);
    let pid = antisway_control::PidGains::PAPER;
    let gain_range = Some(crate::reproduce::scheduled_gain_range(
        &schedule,
        [pid.kp, pid.ki, pid.kd],
    ));
    let mut stems = Vec::new();
    if figures {
        let fig_dir = dir.join("figures");
        std::fs::create_dir_all(&fig_dir).map_err(io_err(&fig_dir))?;
        for p in crate::figures::write_figures(rep, &fig_dir, Some(&schedule))? {
            if let Some(s) = p.file_name().and_then(|s| s.to_str()) {
                stems.push(s.to_string());
            }
        }
    }
    let units = crate::reproduce::units_check(&rep.controllers, &rep.scenarios, base_dir)?;
    let noise = crate::reproduce::noise_check(rep, base_dir)?;
    let loops = match rep
        .cases
        .iter()
        .find(|c| c.study == Study::Simulation && c.wind == crate::WindCase::None)
    {
        Some(calm) => {
            crate::linear::loop_rows(&rep.controllers, &rep.scenarios.model(calm)?, base_dir)?
        }
        None => Vec::new(),
    };
    let models = rep
        .cases
        .iter()
        .map(|c| Ok((c.scenario.to_string(), rep.scenarios.model(c)?)))
        .collect::<Result<Vec<_>, ExperimentError>>()?;
    // Every ALONG_EVERY, or once per run when the runs are shorter (`--set duration=…`); none
    // for runs shorter than the finest interval (the section is then left out).
    let shortest = models
        .iter()
        .map(|(_, m)| m.duration())
        .fold(ALONG_EVERY, f64::min);
    let along = if shortest >= crate::linear::MIN_ALONG_INTERVAL {
        crate::linear::along_rows(&rep.controllers, &models, base_dir, shortest)?
    } else {
        Vec::new()
    };
    let md = report_markdown(
        rep,
        &ReportExtras {
            units: &units,
            noise: &noise,
            gain_range,
            figures: &stems,
            elapsed_s,
            loops: &loops,
            along: &along,
        },
    );
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(io_err(&path))?;
    Ok(path)
}

fn write_json<T: Serialize>(value: &T, path: &Path) -> Result<(), ExperimentError> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| ExperimentError::Invalid(e.to_string()))?;
    std::fs::write(path, text).map_err(io_err(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str, outcome: Option<bool>) -> (String, Option<(bool, String)>) {
        (name.into(), outcome.map(|p| (p, format!("{p}"))))
    }

    #[test]
    fn a_claim_holds_only_when_every_case_was_computed_and_passed() {
        let judge = |cases| Claim::judge("c".into(), cases, "why").status;
        assert_eq!(judge(vec![]), ClaimStatus::NotChecked);
        assert_eq!(judge(vec![case("a", None)]), ClaimStatus::NotChecked);
        assert_eq!(
            judge(vec![case("a", Some(true)), case("b", None)]),
            ClaimStatus::NotChecked
        );
        assert_eq!(
            judge(vec![case("a", Some(false)), case("b", None)]),
            ClaimStatus::Fails
        );
        assert_eq!(
            judge(vec![case("a", Some(true)), case("b", Some(true))]),
            ClaimStatus::Holds
        );
        let c = Claim::judge(
            "c".into(),
            vec![case("a", Some(true)), case("b", None)],
            "why",
        );
        assert_eq!(c.detail, "a: true");
        assert_eq!(c.unchecked, "why (not computed: b)");
    }
}
