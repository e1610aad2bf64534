//! docs/workflow.md walks one robot — the paper's with a control box 4 kg heavier — through
//! statics, simulate, reproduce, analyze, tune and the comparison (and quotes the delay margin
//! `hil` writes and antisway's side of the MuJoCo cross-check); docs/firmware.md quotes what
//! the tabulated controllers do to the crossing, their tables' sizes, the PID's peak on the
//! processor-in-the-loop crossing and the C ABI's counts. This test computes each of those
//! numbers with the library calls the commands make, formats it at the doc's precision and
//! checks that the doc says it, so a number that moves cannot leave either doc stale.
//!
//! Left out: the sweep (the CLI's `the_walkthroughs_sweep_prints_what_the_page_shows` runs
//! it), the board's and QEMU's counts and timings, hil's cycles and round trips, and MuJoCo's
//! side of the cross-check.

#[path = "../../antisway-sim/tests/common/compare_row.rs"]
mod compare_row;
use compare_row::compare_row;
use std::path::PathBuf;
use std::sync::OnceLock;

use antisway_control::config::{ControllerConfig, ControllerKind};
use antisway_control::GainRecorder;
use antisway_experiments::cases::{Case, PAPER_CASES};
use antisway_experiments::controllers::{parse_controller, shipped_controller_files};
use antisway_experiments::linear::{
    along_crossing, analyze_controller, delay_margin, linear_controller, AlongSummary,
    ControllerAnalysis,
};
use antisway_experiments::reproduce::{CaseScenarios, EditedCase};
use antisway_experiments::tune::{design_for_margins, MarginDesign, MarginDesignOptions};
use antisway_experiments::{build_controller, report, reproduce, ReproduceOptions, Reproduction};
use antisway_model::{Loads, Robot};
use antisway_sim::{builtin, Model, RunResult, Scenario};
use antisway_testkit::{grouped, workspace_root, Doc};
use rayon::prelude::*;

/// The box's mass on the walkthrough's robot (kg): the edit the page makes to the robot file.
const MY_BOX_MASS: &str = "15.5";

/// `antisway robot default`, then the page's `sed` on its `box_mass` line.
fn my_robot() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| {
        let paper = Robot::paper();
        let text = paper
            .to_toml_string()
            .expect("the paper's robot serialises");
        let from = format!("box_mass = {}", paper.box_mass);
        let mut edited = false;
        let lines: Vec<String> = text
            .lines()
            .map(|l| match l.strip_prefix(&from) {
                Some(rest) if !edited => {
                    edited = true;
                    format!("box_mass = {MY_BOX_MASS}{rest}")
                }
                _ => l.to_string(),
            })
            .collect();
        assert!(
            edited,
            "`robot default` has no line `{from}` for the sed to edit"
        );
        Robot::from_toml_str(&lines.join("\n")).expect("my_robot.toml is a robot file")
    })
}

/// A built-in scenario, read.
fn builtin_scenario(name: &str) -> Scenario {
    let text = builtin::scenario_text(name).unwrap_or_else(|| panic!("no scenario {name}"));
    Scenario::from_toml_str(text).expect("a built-in scenario reads")
}

/// A built-in scenario pointed at my_robot.toml (its `[robot]` overrides kept).
fn on_my_robot(name: &str) -> Scenario {
    let mut s = builtin_scenario(name);
    s.robot.file = Some("my_robot.toml".into());
    s
}

/// my_crossing.toml: scenarios/paper-tail.toml without its `[calibration]`, named
/// my-crossing, on my_robot.toml.
fn my_crossing() -> &'static Scenario {
    static S: OnceLock<Scenario> = OnceLock::new();
    S.get_or_init(|| {
        let mut s = on_my_robot("paper-tail");
        s.name = "my-crossing".into();
        s.calibration.clear();
        s
    })
}

fn my_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        my_crossing()
            .build_with(my_robot(), None)
            .expect("my crossing builds")
    })
}

fn paper_model(name: &str) -> Model {
    builtin_scenario(name)
        .build()
        .expect("a built-in case builds")
}

/// A controller as `--controller NAME` resolves it: a shipped file of that name, else the
/// kind with its paper defaults.
fn named(entry: &str) -> ControllerConfig {
    if let Some((n, t)) = shipped_controller_files()
        .find(|(n, _)| *n == entry || n.strip_suffix(".toml") == Some(entry))
    {
        return parse_controller(n, t).expect("a shipped controller parses");
    }
    ControllerConfig::of_kind(ControllerKind::from_name(entry).expect("a controller kind"))
}

fn controllers_dir() -> PathBuf {
    workspace_root().join("controllers")
}

/// One crossing as `antisway simulate` runs it (the gains recorded, the trace kept).
fn simulate(model: &Model, cfg: &ControllerConfig) -> RunResult {
    let ctl = build_controller(cfg, model, &controllers_dir()).expect("the controller builds");
    let mut rec = GainRecorder::new(ctl);
    antisway_sim::try_run(model, &mut rec, true).expect("the crossing runs")
}

/// The crossings of my_crossing.toml the page quotes, by `--controller` entry.
struct MyRuns {
    runs: Vec<(&'static str, RunResult)>,
}

impl MyRuns {
    fn get(&self, entry: &str) -> &RunResult {
        &self.runs.iter().find(|(e, _)| *e == entry).unwrap().1
    }
}

/// Called from test threads only, never inside a rayon job (nor is [`my_design`]): it
/// initialises with rayon, and a rayon worker that waits on its `OnceLock` while another
/// thread's initialisation waits on that worker's stolen job deadlocks the test (it did, once,
/// with `rayon::join(my_design, my_runs)`).
fn my_runs() -> &'static MyRuns {
    static R: OnceLock<MyRuns> = OnceLock::new();
    R.get_or_init(|| {
        let entries = ["none", "pid", "fuzzy-pid", "adrc"];
        let model = my_model();
        let runs = entries
            .par_iter()
            .map(|&e| (e, simulate(model, &named(e))))
            .collect();
        MyRuns { runs }
    })
}

/// `antisway tune --method margins --scenario my_crossing.toml`, with
/// `--min-modulus-margin` if given (the page relaxes the default, which the start misses).
fn margin_design(min_modulus_margin: Option<f64>) -> Result<MarginDesign, String> {
    let defaults = MarginDesignOptions::default();
    design_for_margins(&MarginDesignOptions {
        plant: Some(my_model().clone()),
        scenario: "my_crossing.toml".into(),
        min_modulus_margin: min_modulus_margin.unwrap_or(defaults.min_modulus_margin),
        ..defaults
    })
    .map_err(|e| e.to_string())
}

/// From test threads only, like [`my_runs`] (the same hazard if the design ever uses rayon).
fn my_design() -> &'static MarginDesign {
    static D: OnceLock<MarginDesign> = OnceLock::new();
    D.get_or_init(|| margin_design(Some(0.2)).expect("the relaxed design runs"))
}

/// `antisway analyze SCENARIO --controller …` at the start of the run.
fn analysis(model: &Model, cfg: &ControllerConfig) -> ControllerAnalysis {
    let mut ctl = linear_controller(cfg, model, &controllers_dir(), 0.0, 0.0).unwrap();
    analyze_controller(model, model.start_time, &mut ctl).unwrap()
}

/// `antisway analyze SCENARIO --controller … --along` (every 0.25 s, the default).
fn along(model: &Model, cfg: &ControllerConfig) -> AlongSummary {
    let law = linear_controller(cfg, model, &controllers_dir(), 0.0, 0.0)
        .unwrap()
        .pid;
    let mut ctl = build_controller(cfg, model, &controllers_dir()).unwrap();
    along_crossing(model, ctl.as_mut(), &law, 0.25)
        .unwrap()
        .summary
}

fn case(scenario: &str) -> Case {
    *PAPER_CASES.iter().find(|c| c.scenario == scenario).unwrap()
}

/// Peak |δ| (mm) of the run labelled `label` on `scenario`'s case.
fn peak(rep: &Reproduction, scenario: &str, label: &str) -> f64 {
    rep.find(&case(scenario), label)
        .unwrap_or_else(|| panic!("no run of {label} on {scenario}"))
        .summary
        .peak_offset_mm
}

/// An analyze row's loop as its table prints it, up to the delay margin (the page cuts the
/// rest): stable, phase margin, gain margins, delay margin.
fn loop_row(a: &antisway_analysis::LoopAnalysis) -> String {
    let m = &a.margins;
    let pm = match (m.phase_margin_deg, m.gain_crossover_hz) {
        (Some(pm), Some(hz)) => format!("{pm:.1}° at {hz:.3} Hz"),
        _ => "none".into(),
    };
    let gm: Vec<String> = [
        (m.gain_margin_db, m.phase_crossover_hz),
        (m.gain_reduction_margin_db, m.gain_reduction_crossover_hz),
    ]
    .into_iter()
    .filter_map(|(db, hz)| Some(format!("{:+.1} dB at {:.2} Hz", db?, hz?)))
    .collect();
    let dm = m
        .delay_margin_s
        .map_or("none".into(), |d| format!("{:.1} ms", d * 1e3));
    format!(
        "{} {} {pm} {} {dm}",
        a.regime.name(),
        if a.stable { "yes" } else { "NO" },
        gm.join(", ")
    )
}

/// Section 1: the statics of both robots, at the paper's θ5 peak with 1 N·m of friction.
#[test]
fn workflow_statics_are_the_models() {
    let mut doc = Doc::open("docs/workflow.md");
    let (paper, mine) = (Robot::paper(), my_robot());
    doc.says(&format!(
        "a control box {} kg heavier ({} → {} kg)",
        mine.box_mass - paper.box_mass,
        paper.box_mass,
        mine.box_mass
    ));
    // `--rear-pitch 11`: the calibrated plan's peak, rounded.
    let peak_deg = builtin_scenario("paper-tail")
        .plan
        .rear_pitch_peak
        .to_degrees();
    doc.says(&format!("the paper's θ5 peak of about {peak_deg:.0}°"));
    let lean = |r: &Robot| {
        r.static_equilibrium(0.0, 11f64.to_radians(), Loads::friction(1.0))
            .unwrap()
    };
    // `robot check`: the symmetric pose, no wind, no friction.
    let symmetric = |r: &Robot| r.static_equilibrium(0.0, 0.0, Loads::NONE).unwrap();
    doc.says(&format!(
        "δ {:.3} mm (the paper's robot: {:.3} mm), static stiffness {:.4} N·m per mm of δ \
         (paper's robot, the same command: {:.4}; `robot check` gives the symmetric pose's \
         {:.4} and {:.4})",
        lean(mine).body_offset * 1e3,
        lean(&paper).body_offset * 1e3,
        lean(mine).offset_stiffness * 1e-3,
        lean(&paper).offset_stiffness * 1e-3,
        symmetric(mine).offset_stiffness * 1e-3,
        symmetric(&paper).offset_stiffness * 1e-3,
    ));
    doc.finish();
}

/// Section 2: the scenario, the three crossings `simulate` runs and the study `reproduce
/// --set 'robot.file="my_robot.toml"'` runs — the same runs for the tailwind.
#[test]
fn workflow_crossings_and_study_are_the_simulators() {
    let mut doc = Doc::open("docs/workflow.md");
    let tail = builtin_scenario("paper-tail");
    let w = &tail.wind;
    doc.says(&format!(
        "the paper's {} s plan, a {} N tailwind from {} s to {} s",
        tail.duration,
        w.force.expect("paper-tail gives the wind's force"),
        w.start,
        w.start + w.duration
    ));
    let r = &tail.robot;
    doc.says(&format!("payload_mass = {:?}", r.payload_mass));
    doc.says(&format!("box_inertia = {}", r.box_inertia.unwrap()));
    doc.says(&format!("forearm_inertia = {}", r.forearm_inertia.unwrap()));
    doc.says(&format!(
        "rear_arm_inertia = {}",
        r.rear_arm_inertia.unwrap()
    ));

    // The study: the paper's PID and printed fuzzy PID beside no control, on the three
    // cases of section 5.2 (each run is one controller on one case, so a subset of the
    // built-in controllers gives the same runs).
    let cases: Vec<Case> = ["paper-calm", "paper-tail", "paper-head"]
        .map(case)
        .to_vec();
    let controllers: Vec<ControllerConfig> =
        ["none", "paper_pid", "paper_fuzzy_pid"].map(named).to_vec();
    let edit = r#"robot.file="my_robot.toml""#.to_string();
    let edited: Vec<EditedCase> = cases
        .iter()
        .map(|c| EditedCase {
            scenario_name: c.scenario,
            scenario: on_my_robot(c.scenario),
            robot: my_robot().clone(),
            trajectory: None,
        })
        .collect();
    let study = |scenarios: CaseScenarios, controllers: Vec<ControllerConfig>| {
        reproduce(&ReproduceOptions {
            controllers,
            cases: cases.clone(),
            scenarios,
            record: false,
            ..Default::default()
        })
        .expect("the study runs")
    };
    let (mine, paper) = rayon::join(
        || study(CaseScenarios::edited(vec![edit], edited), controllers),
        || study(CaseScenarios::default(), vec![named("none")]),
    );

    let runs = my_runs();
    let sim = |e: &str| runs.get(e).summary.peak_offset_mm;
    doc.says(&format!(
        "Peak |δ|: {:.2} mm uncontrolled (paper's robot, same scenario: {:.2} mm), **{:.2} mm** \
         with the paper's PID, **{:.2} mm** with the paper's fuzzy PID as printed",
        sim("none"),
        peak(&paper, "paper-tail", "none"),
        sim("pid"),
        sim("fuzzy-pid"),
    ));

    let note = report::edits_note(&mine).expect("an edited study says so");
    let said = note.split(':').next().unwrap();
    doc.says(&format!("It prints \"{said}\""));
    let p = |s: &str, l: &str| peak(&mine, s, l);
    doc.says(&format!(
        "uncontrolled {:.3} / {:.3} / {:.3} mm calm / tail / head (paper's robot {:.2} / {:.2} / \
         {:.2}), the paper's PID {:.3} / {:.3} / {:.3} mm, the printed fuzzy PID {:.3} mm calm \
         and {:.3} mm in the tailwind — the same runs as `simulate` above ({:.2}, {:.2}, {:.2} mm)",
        p("paper-calm", "none"),
        p("paper-tail", "none"),
        p("paper-head", "none"),
        peak(&paper, "paper-calm", "none"),
        peak(&paper, "paper-tail", "none"),
        peak(&paper, "paper-head", "none"),
        p("paper-calm", "pid"),
        p("paper-tail", "pid"),
        p("paper-head", "pid"),
        p("paper-calm", "fuzzy-pid"),
        p("paper-tail", "fuzzy-pid"),
        sim("none"),
        sim("pid"),
        sim("fuzzy-pid"),
    ));
    // "The same runs": the study's tailwind case is the crossing `simulate` ran, to the bit.
    for (label, entry) in [("none", "none"), ("pid", "pid"), ("fuzzy-pid", "fuzzy-pid")] {
        assert_eq!(
            p("paper-tail", label).to_bits(),
            sim(entry).to_bits(),
            "{label}: reproduce's tailwind run is not simulate's"
        );
    }
    doc.finish();
}

/// Section 3, `analyze`: the PID's loops on both robots and the fuzzy PIDs along the crossing.
#[test]
fn workflow_linear_loops_are_the_analysis() {
    let mut doc = Doc::open("docs/workflow.md");
    let model = my_model();
    let ((mine, paper), ((printed, floored), printed_on_paper)) = rayon::join(
        || {
            rayon::join(
                || analysis(model, &named("pid")),
                || analysis(&paper_model("paper-tail"), &named("pid")),
            )
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || along(model, &named("fuzzy-pid")),
                        || along(model, &named("paper_fuzzy_pid_nonnegative")),
                    )
                },
                || along(&paper_model("paper-tail"), &named("fuzzy-pid")),
            )
        },
    );
    let p = &mine.plants[0];
    let zeta = p.swing_damping_ratio();
    doc.says(&format!(
        "swing: J {:.3} kg·m², k {:.2} N·m/rad ({:.3} N·m per mm of δ), mode {:.3} Hz, damping \
         ratio {zeta:.3}",
        p.swing_inertia,
        p.swing_stiffness,
        p.swing_stiffness / (p.offset_per_tilt.abs() * 1e3),
        p.swing_mode() / std::f64::consts::TAU,
    ));
    for l in &mine.loops {
        doc.says(&loop_row(l));
    }
    let needs = mine.damping_boundary.expect("the PID needs some damping");
    doc.says(&format!(
        "damping study (slip): these gains need a swing damping ratio above {needs:.3} (the \
         scenario's is {zeta:.3})"
    ));
    let paper_zeta = paper.plants[0].swing_damping_ratio();
    let paper_needs = paper.damping_boundary.expect("the PID needs some damping");
    let fall = |a: &ControllerAnalysis| {
        a.loops[0]
            .margins
            .gain_reduction_margin_db
            .expect("the slip loop has a gain-reduction margin")
            .abs()
    };
    doc.says(&format!(
        "({zeta:.3} against the paper robot's {paper_zeta:.2}), and the paper's PID needs \
         {needs:.3}: the margin that was {paper_zeta:.2} / {paper_needs:.3} is now {zeta:.3} / \
         {needs:.3}, and the slip loop's gain may fall only {:.1} dB before it goes unstable \
         ({:.1} dB on the paper's robot)",
        fall(&mine),
        fall(&paper)
    ));

    let lost = printed
        .first_active_unstable_s
        .expect("the printed fuzzy PID loses its loop");
    // "With the joint still free, as on the paper's robot": the loop itself, on both robots.
    for a in [&printed, &printed_on_paper] {
        assert!(a.first_active_unstable_s.is_some());
        assert_eq!(a.first_unstable_joint_free, Some(true));
    }
    doc.says(&format!(
        "the printed fuzzy PID loses its loop at **{lost:.2} s**, with the joint still free, as on \
         the paper's robot"
    ));
    let (slip, stick) = (
        floored.least_slip_delay_margin.unwrap().1,
        floored.least_stick_delay_margin.unwrap().1,
    );
    doc.says(&format!(
        "is stable at {} of {} instants but not at **{:.2} s** (the wind's end), and its least \
         delay margins fall to {:.1} ms (slip) / {:.1} ms (stick)",
        floored.active_stable,
        floored.instants,
        floored
            .first_active_unstable_s
            .expect("the floored schedule fails once"),
        slip * 1e3,
        stick * 1e3
    ));
    doc.finish();
}

/// Section 3, `tune --method margins` and the comparison; the delay margin `hil` writes;
/// antisway's side of the MuJoCo cross-check.
#[test]
fn workflow_margin_design_and_comparison_are_the_tuners() {
    let mut doc = Doc::open("docs/workflow.md");
    let model = my_model();
    // One after the other, outside rayon: see `my_runs`.
    let (d, runs) = (my_design(), my_runs());
    let (start, designed) = (&d.start, &d.designed);
    // The default bound refuses the paper's gains, naming their modulus margin.
    let refused = margin_design(None).expect_err("the start misses the default bound");
    let defaults = MarginDesignOptions::default();
    let bounds = format!(
        "modulus margin {:.3}; bounds {:.1} ms, {:.3})",
        start.modulus_margin,
        defaults.min_delay_margin_s * 1e3,
        defaults.min_modulus_margin
    );
    assert!(
        refused.contains("the start `pid` misses a bound") && refused.contains(&bounds),
        "{refused}"
    );
    doc.says(&format!("the start `pid` misses a bound (… {bounds} …"));
    for (name, w) in [("start", start), ("designed", designed)] {
        doc.says(&format!(
            "{name} worst decay rate {:.3} /s, delay margin {:.1} ms, modulus margin {:.3}",
            w.decay_rate,
            w.delay_margin_s * 1e3,
            w.modulus_margin
        ));
    }
    doc.says(&format!(
        "Kp = {:.5}, Ki = {:.5}, Kd = {:.6}",
        d.kp, d.ki, d.kd
    ));
    let (case, from, to) = &d.peaks[0];
    doc.says(&format!("{case} {from:.4} → {to:.4}"));
    doc.says(&format!(
        "the paper's gains keep only {0:.3} of modulus margin (the Nyquist curve comes within \
         {0:.3} of −1), so the default bound of {1} cannot start from them",
        start.modulus_margin, defaults.min_modulus_margin
    ));
    let my_pid = &d.config;
    let (ours, papers) = rayon::join(
        || analysis(model, my_pid).damping_boundary.unwrap(),
        || analysis(model, &named("pid")).damping_boundary.unwrap(),
    );
    doc.says(&format!(
        "the design raises the modulus margin to {:.3} anyway, and `antisway analyze \
         my_crossing.toml --controller my_pid.toml` reports that it needs a swing damping ratio \
         above {ours:.3} (the paper's gains: {papers:.3})",
        designed.modulus_margin
    ));

    // `simulate my_crossing.toml --controller none --controller pid --controller my_pid.toml
    // --controller adrc`: each row as the comparison prints it.
    let mine = simulate(model, my_pid);
    doc.says(&format!(
        "{}: 4 controllers on the same crossing",
        my_crossing().name
    ));
    for (label, r) in [
        ("none", runs.get("none")),
        ("pid", runs.get("pid")),
        ("my_pid", &mine),
        ("adrc", runs.get("adrc")),
    ] {
        doc.says(&compare_row(label, &r.summary));
    }
    // The tuner's check run is the comparison's.
    assert_eq!(to.to_bits(), mine.summary.peak_offset_mm.to_bits());

    // `hil --rate 200 --controller pid`: the loop's delay margin at 200 Hz (hil.json).
    let mut at_200 = my_crossing().clone();
    at_200.integration.control_rate = 200.0;
    let at_200 = at_200.build_with(my_robot(), None).unwrap();
    let law = linear_controller(&named("pid"), &at_200, &controllers_dir(), 0.0, 0.0).unwrap();
    let margin = delay_margin(&at_200, &law)
        .unwrap()
        .expect("the PID is stable at 200 Hz");
    doc.says(&format!("(`delay_margin_ms`: {:.2})", margin * 1e3));

    // MuJoCo's numbers come from MuJoCo; antisway's beside them are these runs.
    doc.says(&format!(
        "against antisway's {:.3} mm",
        runs.get("none").summary.peak_offset_mm
    ));
    doc.says(&format!(
        "in the loop 0.5799 against {:.4} mm",
        mine.summary.peak_offset_mm
    ));
    doc.finish();
}

/// docs/firmware.md: the tabulated controllers against the exact ones on the paper's cases,
/// their tables' sizes, and the PID's peak on the crossing `antisway pil` steers.
#[test]
fn firmware_tables_and_pil_peak_are_the_simulators() {
    let mut doc = Doc::open("docs/firmware.md");
    // The cases each pair's move is quoted on (docs/controllers.md's): the fuzzy PID's in
    // calm air and the headwind (in the tailwind the printed schedule diverges either way),
    // the feedforward's in the two winds.
    let pairs = [
        (
            "paper_fuzzy_pid",
            "paper_fuzzy_pid_table",
            ["paper-calm", "paper-head"],
        ),
        (
            "feedforward_fuzzy_pid",
            "feedforward_fuzzy_pid_table",
            ["paper-tail", "paper-prototype-fans"],
        ),
    ];
    // Every crossing, exact and tabulated: peak |δ| (mm).
    let jobs: Vec<(&str, &str)> = pairs
        .iter()
        .flat_map(|(exact, table, cases)| {
            cases.iter().flat_map(move |c| [(*c, *exact), (*c, *table)])
        })
        .collect();
    let peaks: Vec<f64> = jobs
        .par_iter()
        .map(|(scenario, entry)| {
            let m = paper_model(scenario);
            let mut ctl = build_controller(&named(entry), &m, &controllers_dir()).unwrap();
            antisway_sim::try_run(&m, ctl.as_mut(), false)
                .unwrap()
                .summary
                .peak_offset_mm
        })
        .collect();
    let peak_of = |scenario: &str, entry: &str| {
        peaks[jobs.iter().position(|j| *j == (scenario, entry)).unwrap()]
    };
    // The change the table makes to the peak (%), least and most over the pair's cases.
    let spread = |(exact, table, cases): &(&str, &str, [&str; 2])| {
        let moves = cases.map(|c| {
            let (a, b) = (peak_of(c, exact), peak_of(c, table));
            100.0 * (b - a).abs() / a
        });
        (moves[0].min(moves[1]), moves[0].max(moves[1]))
    };
    let (fz_lo, fz_hi) = spread(&pairs[0]);
    let (ff_lo, ff_hi) = spread(&pairs[1]);
    let (ff, ff_table) = (pairs[1].0, pairs[1].1);
    doc.says(&format!(
        "On the crossing the tables move the peak of δ by {fz_lo:.1}–{fz_hi:.1} % for the fuzzy \
         PID (paper-calm and paper-head) and {ff_lo:.2}–{ff_hi:.2} % for the feedforward \
         (paper-tail {:.5} → {:.5} mm, prototype fans {:.5} → {:.5} mm;",
        peak_of("paper-tail", ff),
        peak_of("paper-tail", ff_table),
        peak_of("paper-prototype-fans", ff),
        peak_of("paper-prototype-fans", ff_table),
    ));

    // The tables' sizes, as the shipped files set them.
    let fz = named("paper_fuzzy_pid_table");
    let ff = named("feedforward_fuzzy_pid_table");
    let grid = fz.fuzzy.table_grid.expect("the fuzzy PID is tabulated");
    let ff_grid = ff.fuzzy.table_grid.expect("the feedforward is tabulated");
    let pitches = ff
        .feedforward
        .table_points
        .expect("its statics are tabulated");
    doc.says(&format!(
        "`paper_fuzzy_pid_table.toml` (the schedule on {grid} × {grid} nodes)"
    ));
    doc.says(&format!(
        "`feedforward_fuzzy_pid_table.toml` ({ff_grid} × {ff_grid}, inverse statics on {pitches} \
         pitches)"
    ));
    doc.says(&format!(
        "on its {grid} × {grid} schedule (`fuzzy.table_grid`; 40 KB of heap, 1.3 s at start-up \
         for its {} exact evaluations)",
        grouped((grid * grid) as u64)
    ));
    doc.says(&format!(
        "with its inverse statics on {pitches} rear-arm pitches too (`feedforward.table_points`"
    ));

    // `antisway pil paper-tail --controller controllers/paper_pid.toml`: the board steers
    // the simulated crossing, identical to the bit, so its peak is the simulation's.
    let m = paper_model("paper-tail");
    let pil = simulate(&m, &named("paper_pid")).summary.peak_offset_mm;
    doc.says(&format!(
        "reports \"δ and ω identical to the bit\" against the simulation here (peak {pil:.6} mm)"
    ));
    doc.finish();
}

/// A small count as the docs spell it.
fn in_words(n: usize) -> &'static str {
    const WORDS: [&str; 21] = [
        "zero",
        "one",
        "two",
        "three",
        "four",
        "five",
        "six",
        "seven",
        "eight",
        "nine",
        "ten",
        "eleven",
        "twelve",
        "thirteen",
        "fourteen",
        "fifteen",
        "sixteen",
        "seventeen",
        "eighteen",
        "nineteen",
        "twenty",
    ];
    WORDS
        .get(n)
        .unwrap_or_else(|| panic!("{n}: no word for it here"))
}

/// docs/firmware.md counts the C ABI: the controller's functions (`antisway-ffi`'s lib.rs),
/// all of the header's (lib.rs and link.rs) and its plain structs, each an exported
/// `#[no_mangle]` function or a `#[repr(C)]` type of the crate's sources (the header is
/// checked against those by antisway-ffi's tests/header.rs).
#[test]
fn firmware_counts_the_c_abi() {
    let mut doc = Doc::open("docs/firmware.md");
    let src = |file: &str| {
        std::fs::read_to_string(workspace_root().join("crates/antisway-ffi/src").join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"))
    };
    let (controller, link) = (src("lib.rs"), src("link.rs"));
    let count = |what: &str| controller.matches(what).count() + link.matches(what).count();
    doc.says(&format!(
        "behind {} C functions",
        in_words(controller.matches("#[no_mangle]").count())
    ));
    doc.says(&format!(
        "the header is {} functions and {} plain structs",
        in_words(count("#[no_mangle]")),
        in_words(count("#[repr(C)]"))
    ));
    doc.finish();
}
