//! Guards the numbers docs/analysis.md and docs/fuzzy.md quote: each is computed here with the
//! library calls `antisway analyze` and `antisway fis` make (or read from the committed
//! reference data the fuzzy engine is checked against), formatted at the doc's precision, and
//! looked for in the doc. A doc left stale by a change of the code fails here, naming the
//! quote and what the doc says instead.
//!
//! The simulated runs quoted (`antisway simulate`, `analyze --along`, `reproduce`'s table
//! along the crossings, `tune`'s ultimate gain, the analysis crate's checks against the
//! simulator) are rerun here too: each is a 4–300 s crossing, a fraction of a second.
//! Not checked here (see the docs' own commands): numbers from sweeps and `optimize` runs
//! (minutes), from figures, and timings.

use std::path::{Path, PathBuf};

use antisway_analysis::{LinearPid, LoopAnalysis, Pole, MAX_DELAY_PERIODS, MAX_RATE_PER_PERIOD};
use antisway_control::ControllerConfig;
use antisway_experiments::cases::PAPER_CASES;
use antisway_experiments::controllers::{
    build_controller, load_controller_file, parse_controller, shipped_controller_files,
};
use antisway_experiments::linear::{
    along_crossing, along_rows, analyze_controller, damping_grid, linear_controller, AlongCrossing,
    AlongRow, AlongSummary, ControllerAnalysis, LoopBrief, SCAN_POINTS,
};
use antisway_experiments::report::ALONG_EVERY;
use antisway_experiments::reproduce::case_model;
use antisway_experiments::tune::{
    ultimate_gain, MarginDesignOptions, UltimateGain, UltimateGainOptions,
};
use antisway_fuzzy::paper::{fuzzy_pid, DkdTable, RuleTable, SET_NAMES};
use antisway_fuzzy::surface::{MAX_CHECK_POINTS, MAX_GRID_POINTS, MAX_TABLE_VALUES};
use antisway_fuzzy::{CheckPoints, CompiledSurface, Engine, Membership, Sampling};
use antisway_sim::{builtin, Model, Scenario};
use antisway_testkit::{power_of_ten, superscript, with_minus_signs, workspace_root, Doc};

// ---------------------------------------------------------------------------------------
// Formatting as the docs print numbers.

/// At most `digits` decimals, trailing zeros dropped (0.2, not 0.20000000000000007).
fn plain(x: f64, digits: usize) -> String {
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    with_minus_signs(&if s == "-0" { "0".into() } else { s })
}

/// A power of two as the doc writes it: 2²⁶.
fn power_of_two(n: usize) -> String {
    assert!(n.is_power_of_two(), "{n} is not a power of two");
    format!("2{}", superscript(n.trailing_zeros() as i64))
}

fn yes(stable: bool) -> &'static str {
    if stable {
        "yes"
    } else {
        "NO"
    }
}

/// `analyze`'s phase margin cell: "71.5° at 3.211 Hz".
fn phase_margin(a: &LoopAnalysis) -> String {
    let m = &a.margins;
    format!(
        "{}° at {:.3} Hz",
        with_minus_signs(&format!("{:.1}", m.phase_margin_deg.unwrap())),
        m.gain_crossover_hz.unwrap()
    )
}

/// `analyze`'s gain margin cell: "+38.4 dB at 74.19 Hz, −4.7 dB at 1.29 Hz".
fn gain_margins(a: &LoopAnalysis) -> String {
    let m = &a.margins;
    let one = |db: Option<f64>, hz: Option<f64>| match (db, hz) {
        (Some(db), Some(hz)) => Some(with_minus_signs(&format!("{db:+.1} dB at {hz:.2} Hz"))),
        _ => None,
    };
    [
        one(m.gain_margin_db, m.phase_crossover_hz),
        one(m.gain_reduction_margin_db, m.gain_reduction_crossover_hz),
    ]
    .into_iter()
    .flatten()
    .collect::<Vec<_>>()
    .join(", ")
}

fn ms(seconds: f64) -> String {
    with_minus_signs(&format!("{:.1}", seconds * 1e3))
}

fn delay_margin(a: &LoopAnalysis) -> String {
    ms(a.margins.delay_margin_s.unwrap())
}

/// The oscillatory closed-loop pole with the least damping, as `analyze` picks it.
fn least_damped(a: &LoopAnalysis) -> Pole {
    *a.poles
        .iter()
        .filter(|p| p.frequency_hz > 0.0 && p.frequency_hz.is_finite())
        .min_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio))
        .expect("an oscillatory pole")
}

/// The table's cells of one loop from "stable" to "least-damped closed-loop mode".
fn loop_cells(a: &LoopAnalysis) -> String {
    let p = least_damped(a);
    format!(
        "{} | {} | {} | {} ms | {:.3} Hz, ζ {} |",
        yes(a.stable),
        phase_margin(a),
        gain_margins(a),
        delay_margin(a),
        p.frequency_hz,
        with_minus_signs(&format!("{:.3}", p.damping_ratio))
    )
}

// ---------------------------------------------------------------------------------------
// The robot, the controllers and their analyses.

fn scenario(name: &str) -> Scenario {
    Scenario::from_toml_str(builtin::scenario_text(name).expect("a built-in scenario")).unwrap()
}

fn model(name: &str) -> Model {
    scenario(name).build().unwrap()
}

/// A controller as `--controller` names it: a shipped file (`paper_pid`) or a file path
/// relative to the workspace root; and the directory its `fuzzy.file` is read from.
fn controller(entry: &str) -> (ControllerConfig, PathBuf) {
    let root = workspace_root();
    if let Some((n, t)) =
        shipped_controller_files().find(|(n, _)| n.strip_suffix(".toml") == Some(entry))
    {
        return (parse_controller(n, t).unwrap(), root.join("controllers"));
    }
    let path = root.join(entry);
    let dir = path.parent().unwrap().to_path_buf();
    (load_controller_file(&path).unwrap(), dir)
}

/// `antisway analyze --controller C` at plan time `time` (e = ec = 0 for a fuzzy PID).
fn analysis(model: &Model, time: f64, cfg: &ControllerConfig, dir: &Path) -> Analysed {
    let mut ctl = linear_controller(cfg, model, dir, 0.0, 0.0).unwrap();
    let a = analyze_controller(model, time, &mut ctl).unwrap();
    Analysed { law: ctl.pid, a }
}

struct Analysed {
    law: LinearPid,
    a: ControllerAnalysis,
}

impl Analysed {
    fn slip(&self) -> &LoopAnalysis {
        &self.a.loops[0]
    }
    fn stick(&self) -> &LoopAnalysis {
        &self.a.loops[1]
    }
    fn needs(&self) -> String {
        format!("{:.3}", self.a.damping_boundary.unwrap())
    }
}

/// `antisway analyze SCENARIO --controller C --along --every S`.
fn along(model: &Model, entry: &str, every: f64) -> AlongCrossing {
    let (cfg, dir) = controller(entry);
    let ctl = linear_controller(&cfg, model, &dir, 0.0, 0.0).unwrap();
    let mut c = build_controller(&cfg, model, &dir).unwrap();
    along_crossing(model, c.as_mut(), &ctl.pid, every).unwrap()
}

/// The first instant, on a grid of `every` s, at which the forearm joint runs at its speed
/// limit in `entry`'s run of `model` (as `--along` marks an instant at a limit), and the run's
/// (time s, δ m) at every control period.
fn first_at_speed_limit(model: &Model, entry: &str, every: f64) -> (f64, Vec<(f64, f64)>) {
    let (cfg, dir) = controller(entry);
    let mut c = build_controller(&cfg, model, &dir).unwrap();
    let trace = antisway_sim::try_run(model, c.as_mut(), true)
        .unwrap()
        .trace
        .unwrap();
    let limit = model.joint_limits().max_speed * (1.0 - 1e-9);
    let stride = (every / model.control_period).round() as usize;
    let at_limit = trace
        .iter()
        .step_by(stride)
        .find(|s| s.forearm_speed_command.abs() >= limit)
        .expect("the joint reaches its speed limit")
        .time;
    (
        at_limit,
        trace.iter().map(|s| (s.time, s.body_offset)).collect(),
    )
}

/// The controllers of `reproduce`'s table along the crossings the doc quotes: (label, file).
const REPRODUCE_ALONG: [(&str, &str); 5] = [
    ("pid", "paper_pid"),
    ("feedforward", "feedforward_fuzzy_pid"),
    ("adrc", "adrc"),
    ("nonnegative", "paper_fuzzy_pid_nonnegative"),
    ("classic-kd", "paper_fuzzy_pid_classic_kd"),
];

/// The analyses the quotes of docs/analysis.md share, computed once (in parallel).
struct Study {
    calm: Model,
    pid: Analysed,
    fuzzy: Analysed,
    tuned_fuzzy: Analysed,
    feedforward: Analysed,
    tuned_feedforward: Analysed,
    adrc: Analysed,
    classic_kd: Analysed,
    nonnegative: Analysed,
    tail_pid: Analysed,
    tail_time: f64,
    tail: Model,
    forearm: Analysed,
    forearm_start: f64,
    latency_26ms: Analysed,
    latency_20ms: Analysed,
    tuned_feedforward_1ms: Analysed,
    proportional: Analysed,
    tail_negative_kd: Analysed,
    fuzzy_tail: AlongCrossing,
    /// The first instant on `--every 0.01`'s grid with the forearm joint at its speed limit,
    /// in the fuzzy PID's tailwind run.
    fuzzy_tail_speed_limit_s: f64,
    /// That run's (time s, δ m).
    fuzzy_tail_offsets: Vec<(f64, f64)>,
    fuzzy_fans: AlongCrossing,
    /// `reproduce`'s table along the crossings: these controllers on every paper case.
    along_cases: Vec<AlongRow>,
    runs: Simulated,
}

/// The `antisway simulate` runs the doc quotes, and those of the analysis crate's checks
/// against the simulator.
struct Simulated {
    /// paper-calm, the paper's PID, σ_β = 0.2 mrad: (latency s, std δ mm, share of the plant
    /// steps with the wheel held).
    noisy_calm: Vec<(f64, f64, f64)>,
    /// paper-tail with the tuned feedforward design and with the PID: (latency s, summary).
    tuned_feedforward_tail: Vec<(f64, antisway_sim::Summary)>,
    pid_tail: Vec<(f64, antisway_sim::Summary)>,
    /// `simulate full-crossing --controller pid`: peak |δ| of each arm's crossing (mm).
    full_crossing_peaks_mm: (f64, f64),
    /// The frictionless swing: std δ with σ_β = 0.5 mrad (m), and the growth of the swing
    /// 0.03 below and above the damping boundary.
    noise_std_m: f64,
    growth: (f64, f64),
    /// `antisway tune`'s ultimate-gain experiment (its defaults).
    ultimate: UltimateGain,
    /// Peak |δ| (mm) of the paper's PID and of the margin design in each paper case.
    margin_design_peaks: Vec<(f64, f64)>,
}

/// A recorded run of `model` with the paper's PID (`--controller pid`).
fn pid_run(model: &Model) -> antisway_sim::RunResult {
    let cfg = ControllerConfig::of_kind(antisway_control::ControllerKind::Pid);
    let mut c = build_controller(&cfg, model, Path::new(".")).unwrap();
    antisway_sim::try_run(model, c.as_mut(), true).unwrap()
}

/// paper-calm made linear enough to compare with the analysis, as the analysis crate's
/// checks make it: the rear arm still, no Coulomb friction, a tilt of `tilt` rad at the start.
fn frictionless_calm(duration: f64, tilt: f64) -> Model {
    let mut s = scenario("paper-calm");
    s.duration = duration;
    s.plan.rear_pitch_peak = 0.0;
    s.friction.static_torque = 0.0;
    s.friction.kinetic_torque = 0.0;
    s.swing.initial_body_tilt = tilt;
    s.build().unwrap()
}

fn simulated(boundary: f64, law: &LinearPid) -> Simulated {
    use rayon::prelude::*;
    let with = |name: &str, edit: &dyn Fn(&mut Scenario)| {
        let mut s = scenario(name);
        edit(&mut s);
        s.build().unwrap()
    };
    let noisy_calm = [0.0, 0.020, 0.026, 0.030]
        .par_iter()
        .map(|&latency| {
            let m = with("paper-calm", &|s| {
                s.sensor.noise_std = 0.0002;
                s.sensor.latency = latency;
            });
            let summary = pid_run(&m).summary;
            let held = summary.counters.stick_steps as f64 / summary.counters.plant_steps as f64;
            (latency, summary.std_offset_mm, held)
        })
        .collect();
    let tail_at = |latency: f64| with("paper-tail", &|s| s.sensor.latency = latency);
    let tuned_feedforward_tail = [0.0, 0.001, 0.002, 0.003]
        .par_iter()
        .map(|&latency| {
            let m = tail_at(latency);
            let (cfg, dir) = controller("sweeps/tuned/tuned_feedforward_fuzzy_pid.toml");
            let mut c = build_controller(&cfg, &m, &dir).unwrap();
            (
                latency,
                antisway_sim::try_run(&m, c.as_mut(), false)
                    .unwrap()
                    .summary,
            )
        })
        .collect();
    let pid_tail = [0.0, 0.001, 0.002, 0.003, 0.005, 0.010]
        .par_iter()
        .map(|&latency| (latency, pid_run(&tail_at(latency)).summary))
        .collect();
    let crossing = scenario("full-crossing").build_crossing().unwrap();
    let cfg = ControllerConfig::of_kind(antisway_control::ControllerKind::Pid);
    let mut c = build_controller(&cfg, &crossing.rear_phase, Path::new(".")).unwrap();
    let whole = antisway_sim::run_crossing(&crossing, c.as_mut(), false).unwrap();
    let full_crossing_peaks_mm = (
        whole.summary.rear_phase.peak_offset_mm,
        whole.summary.forearm_phase.peak_offset_mm,
    );
    // `the_noise_gain_is_the_simulators`: 300 s of noise, its first 10 s left to settle.
    let mut noisy = frictionless_calm(300.0, 0.0);
    noisy.sensor.noise_std = 0.0005;
    let trace = pid_run(&noisy).trace.unwrap();
    let settled: Vec<f64> = trace
        .iter()
        .filter(|x| x.time > 10.0)
        .map(|x| x.body_offset)
        .collect();
    let mean = settled.iter().sum::<f64>() / settled.len() as f64;
    let noise_std_m =
        (settled.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / settled.len() as f64).sqrt();
    // `the_damping_boundary_is_the_simulators`: |δ| over the last 5 s of 30 against the first.
    let growth = |ratio: f64| {
        let mut m = frictionless_calm(30.0, 0.001);
        let (plant, _) = antisway_analysis::slip_loop_with_damping(&m, 0.0, law, ratio).unwrap();
        m.damping =
            ratio * 2.0 * (plant.swing_stiffness * plant.swing_inertia).sqrt() - m.friction.viscous;
        let trace = pid_run(&m).trace.unwrap();
        let peak = |a: f64, b: f64| {
            trace
                .iter()
                .filter(|x| x.time >= a && x.time < b)
                .map(|x| x.body_offset.abs())
                .fold(0.0, f64::max)
        };
        peak(25.0, 30.0) / peak(0.0, 5.0)
    };
    let (margin_cfg, margin_dir) = controller("sweeps/tuned/margin_pid.toml");
    let (paper_cfg, paper_dir) = controller("paper_pid");
    let margin_design_peaks = PAPER_CASES
        .par_iter()
        .map(|case| {
            let m = case_model(case).unwrap();
            let peak = |cfg: &ControllerConfig, dir: &Path| {
                let mut c = build_controller(cfg, &m, dir).unwrap();
                let r = antisway_sim::try_run(&m, c.as_mut(), false).unwrap();
                r.summary.peak_offset_mm
            };
            (peak(&paper_cfg, &paper_dir), peak(&margin_cfg, &margin_dir))
        })
        .collect();
    Simulated {
        ultimate: ultimate_gain(&UltimateGainOptions::default()).unwrap(),
        margin_design_peaks,
        noisy_calm,
        tuned_feedforward_tail,
        pid_tail,
        full_crossing_peaks_mm,
        noise_std_m,
        growth: (growth(boundary - 0.03), growth(boundary + 0.03)),
    }
}

fn at_latency(latency: f64) -> Model {
    let mut s = scenario("paper-calm");
    s.sensor.latency = latency;
    s.build().unwrap()
}

fn study() -> Study {
    let calm = model("paper-calm");
    let tail = model("paper-tail");
    let on_calm = |entry: &str| {
        let (cfg, dir) = controller(entry);
        analysis(&calm, 0.0, &cfg, &dir)
    };
    // `antisway analyze paper-tail --time 20`.
    let tail_time = 20.0;
    let (pid_cfg, pid_dir) = controller("paper_pid");
    let gains_replaced = |m: &Model, edit: &dyn Fn(&mut ControllerConfig)| {
        let mut cfg = pid_cfg.clone();
        edit(&mut cfg);
        analysis(m, m.start_time, &cfg, &pid_dir)
    };
    std::thread::scope(|s| {
        // The runs along the crossings on one thread, the point analyses and the other runs
        // on this one.
        let along_runs = s.spawn(|| {
            let cases: Vec<(String, Model)> = PAPER_CASES
                .iter()
                .map(|c| (c.scenario.to_string(), case_model(c).unwrap()))
                .collect();
            let controllers: Vec<ControllerConfig> = REPRODUCE_ALONG
                .iter()
                .map(|(_, entry)| controller(entry).0)
                .collect();
            let dir = workspace_root().join("controllers");
            (
                along(&tail, "paper_fuzzy_pid", 0.25),
                first_at_speed_limit(&tail, "paper_fuzzy_pid", 0.01),
                along(&model("paper-prototype-fans"), "paper_fuzzy_pid", 0.25),
                along_rows(&controllers, &cases, &dir, ALONG_EVERY).unwrap(),
            )
        });
        let crossing = scenario("full-crossing").build_crossing().unwrap();
        // Both arms aligned at the forearm's start pitch, as `analyze --phase forearm` does.
        let forearm = crossing
            .forearm_phase_at(crossing.rear_phase.initial_forearm_pitch, 0.0)
            .unwrap();
        let (ff_cfg, ff_dir) = controller("sweeps/tuned/tuned_feedforward_fuzzy_pid.toml");
        let pid = on_calm("paper_pid");
        let fuzzy = on_calm("paper_fuzzy_pid");
        let tuned_fuzzy = on_calm("sweeps/tuned/tuned_fuzzy_pid.toml");
        let feedforward = on_calm("feedforward_fuzzy_pid");
        let tuned_feedforward = on_calm("sweeps/tuned/tuned_feedforward_fuzzy_pid.toml");
        let adrc = on_calm("adrc");
        let classic_kd = on_calm("paper_fuzzy_pid_classic_kd");
        let nonnegative = on_calm("paper_fuzzy_pid_nonnegative");
        let tail_pid = analysis(&tail, tail_time, &pid_cfg, &pid_dir);
        let forearm_pid = analysis(&forearm, forearm.start_time, &pid_cfg, &pid_dir);
        let latency_26ms = gains_replaced(&at_latency(0.026), &|_| {});
        let latency_20ms = gains_replaced(&at_latency(0.020), &|_| {});
        let tuned_feedforward_1ms = analysis(&at_latency(0.001), 0.0, &ff_cfg, &ff_dir);
        // `--kp 1 --ki 0 --kd 0`.
        let proportional = gains_replaced(&calm, &|c| {
            (c.pid.kp, c.pid.ki, c.pid.kd) = (1.0, 0.0, 0.0);
        });
        // `antisway analyze paper-tail --kd -0.0092`.
        let tail_negative_kd = gains_replaced(&tail, &|c| c.pid.kd = -0.0092);
        let runs = simulated(pid.a.damping_boundary.unwrap(), &pid.law);
        let (fuzzy_tail, (fuzzy_tail_speed_limit_s, fuzzy_tail_offsets), fuzzy_fans, along_cases) =
            along_runs.join().unwrap();
        Study {
            calm: calm.clone(),
            pid,
            fuzzy,
            tuned_fuzzy,
            feedforward,
            tuned_feedforward,
            adrc,
            classic_kd,
            nonnegative,
            tail_pid,
            tail_time,
            tail: tail.clone(),
            forearm: forearm_pid,
            forearm_start: forearm.start_time,
            latency_26ms,
            latency_20ms,
            tuned_feedforward_1ms,
            proportional,
            tail_negative_kd,
            fuzzy_tail,
            fuzzy_tail_speed_limit_s,
            fuzzy_tail_offsets,
            fuzzy_fans,
            along_cases,
            runs,
        }
    })
}

// ---------------------------------------------------------------------------------------
// docs/analysis.md

#[test]
fn the_loop_analysis_doc_quotes_the_code() {
    let st = study();
    let mut doc = Doc::open("docs/analysis.md");
    let calm_plant = &st.pid.a.plants[0];
    let period = st.calm.control_period;

    // The choices.
    doc.says(&format!(
        "(∂δ/∂θ1 = {} mm/rad on the paper's robot: the box turns about the pitch joint, l1 = {} m below it)",
        with_minus_signs(&format!("{:.0}", calm_plant.offset_per_pitch * 1e3)),
        plain(st.calm.robot.box_arm_length, 3)
    ));
    doc.says(&format!(
        "the analysis takes at most {MAX_DELAY_PERIODS} periods ({} s at {} kHz, `MAX_DELAY_PERIODS`); a plant whose rates exceed {} per period",
        plain(MAX_DELAY_PERIODS as f64 * period, 3),
        plain(1e-3 / period, 3),
        power_of_ten(MAX_RATE_PER_PERIOD)
    ));
    doc.says(&format!(
        "as a scan, at each point of an {SCAN_POINTS} × {SCAN_POINTS} grid over its fuzzy inputs"
    ));
    let grid = damping_grid();
    doc.says(&format!(
        "with the swing damping set to ratios ζ = {} … {} of 2√(kJ)",
        plain(grid[0], 2),
        plain(*grid.last().unwrap(), 2)
    ));

    // How it is checked: the numbers that come from the analysis itself (the simulated ones
    // are the analysis crate's tests' own).
    let tilt = 0.004;
    doc.says(&format!(
        "a {tilt} rad initial tilt, the paper's PID in the loop for 6 s: the closed loop's matrix, stepped from the same start, follows the simulator's δ to 46 nm of a {:.1} mm swing",
        tilt * calm_plant.offset_per_tilt.abs() * 1e3
    ));
    doc.says(&format!(
        "at ζ 0.03 below and above the study's boundary ({:.4})",
        st.pid.a.damping_boundary.unwrap()
    ));
    // σ_β × the box's depth below the line is the measured δ's noise.
    let sigma_beta = 0.0005;
    let predicted_um = st.pid.slip().noise.unwrap().body_offset
        * sigma_beta
        * calm_plant.offset_per_tilt.abs()
        * 1e6;
    doc.says(&format!(
        "σ_β = {} mrad of sensor noise for 300 s: std δ",
        plain(sigma_beta * 1e3, 3)
    ));
    let (below, above) = st.runs.growth;
    doc.says(&format!(
        "the simulated swing grows {below:.0}× below it and shrinks to {above:.3}× above it."
    ));
    doc.says(&format!(
        "std δ {:.2} µm simulated, {predicted_um:.2} µm predicted",
        st.runs.noise_std_m * 1e6
    ));
    doc.says(&format!(
        "(k, J as `antisway calibrate` fitted them: {:.3} Hz, ζ = {:.2})",
        calm_plant.swing_mode() / std::f64::consts::TAU,
        calm_plant.swing_damping_ratio()
    ));

    // What it finds: the table.
    let ideal = st.calm.sensor.latency_periods == 0 && st.calm.sensor.noise_std == 0.0;
    doc.says(&format!(
        "control at {} kHz, servo lag {} ms, {} sensor",
        plain(1e-3 / period, 3),
        plain(calm_plant.servo_time_constant * 1e3, 1),
        if ideal { "ideal" } else { "non-ideal" }
    ));
    // Each controller's slip row and the stick row under it.
    let rows = |a: &Analysed| {
        format!(
            "| slip | {} {} | | | stick | {} |",
            loop_cells(a.slip()),
            a.needs(),
            loop_cells(a.stick())
        )
    };
    let g = st.pid.law.gains;
    doc.says(&format!(
        "| paper PID ({}, {}, {}) {}",
        g.kp,
        g.ki,
        g.kd,
        rows(&st.pid)
    ));
    for (name, a) in [
        ("paper fuzzy PID", &st.fuzzy),
        ("tuned fuzzy PID", &st.tuned_fuzzy),
    ] {
        let g = a.law.gains;
        doc.says(&format!(
            "| {name} at e = ec = 0 ({:.3}, {:.3}, {:.4}) {}",
            g.kp,
            g.ki,
            g.kd,
            rows(a)
        ));
    }
    let tail_plant = &st.tail_pid.a.plants[0];
    doc.says(&format!(
        "| paper PID, paper-tail at t = {} s (θ5 {:.2}°, {} N) | slip | {} {} |",
        st.tail_time,
        tail_plant.rear_pitch.to_degrees(),
        plain(tail_plant.wind_force, 2),
        loop_cells(st.tail_pid.slip()),
        st.tail_pid.needs()
    ));

    // Finding 1.
    let calibrated = calm_plant.swing_damping_ratio();
    let boundary = st.pid.a.damping_boundary.unwrap();
    doc.says(&format!(
        "its gains need a swing damping ratio above {}; the calibrated plant has {calibrated:.2} (docs/simulator.md)",
        st.pid.needs()
    ));
    doc.says(&format!(
        "the least damping that keeps them stable is {}, so the calibrated {calibrated:.2} leaves a margin of {:.2} in ζ",
        st.pid.needs(),
        calibrated - boundary
    ));
    // Finding 2.
    let m = &st.pid.slip().margins;
    doc.says(&format!(
        "Its gain may rise by {:.1} dB (at {:.0} Hz, where the servo lag and the hold take the phase past −180°) but fall by only {:.1} dB (at {:.2} Hz)",
        m.gain_margin_db.unwrap(),
        m.phase_crossover_hz.unwrap(),
        -m.gain_reduction_margin_db.unwrap(),
        m.gain_reduction_crossover_hz.unwrap()
    ));
    let swing = least_damped(st.pid.slip());
    // The slow integral mode: the slowest real pole.
    let integral = st
        .pid
        .slip()
        .poles
        .iter()
        .filter(|p| p.frequency_hz == 0.0)
        .max_by(|x, y| x.magnitude.total_cmp(&y.magnitude))
        .unwrap();
    let integral_rate = -integral.magnitude.ln() / period;
    doc.says(&format!(
        "({calibrated:.2} open, {:.3} closed, at {:.2} Hz instead of {:.2} Hz) and leaves a slow integral mode (|z| = {:.5}, a {:.1} s time constant)",
        swing.damping_ratio,
        swing.frequency_hz,
        calm_plant.swing_mode() / std::f64::consts::TAU,
        integral.magnitude,
        1.0 / integral_rate
    ));
    // Finding 3.
    let scan = st.fuzzy.a.scan.as_ref().unwrap();
    let range = |r: (f64, f64)| with_minus_signs(&format!("{:.3}…{:.3}", r.0, r.1));
    doc.says(&format!(
        "Frozen at the {} points of its input grid, its gains range over Kp {}, Ki {}, Kd {}, and the slip loop is stable at {} points, the stick loop at {}",
        scan.points,
        range(scan.kp_range),
        range(scan.ki_range),
        range(scan.kd_range),
        scan.slip_stable,
        scan.stick_stable
    ));
    let tuned_scan = st.tuned_fuzzy.a.scan.as_ref().unwrap();
    doc.says(&format!(
        "The tuned schedule is stable at {} and {} points and needs only ζ > {}.",
        tuned_scan.slip_stable,
        tuned_scan.stick_stable,
        st.tuned_fuzzy.needs()
    ));
    let classic = &st.classic_kd;
    let both_unstable = !classic.slip().stable && !classic.stick().stable;
    doc.says(&format!(
        "it makes Kd = {} at the centre itself, and frozen there both loops are {} (slip: phase margin {}°)",
        with_minus_signs(&format!("{:.4}", classic.law.gains.kd)),
        if both_unstable { "unstable" } else { "NOT both unstable" },
        with_minus_signs(&format!("{:.1}", classic.slip().margins.phase_margin_deg.unwrap()))
    ));
    let floored = st.nonnegative.a.scan.as_ref().unwrap();
    doc.says(&format!(
        "Floored at 0 (`nonnegative_gains`), the printed schedule is stable at {} (slip) and {} (stick) of the {} points.",
        floored.slip_stable, floored.stick_stable, floored.points
    ));
    // Finding 4.
    doc.says(&format!(
        "**The stick loop's delay margin is the tight one:** {} ms for the paper's PID, {} ms for the tuned fuzzy PID.",
        delay_margin(st.pid.stick()),
        delay_margin(st.tuned_fuzzy.stick())
    ));
    let held = st.latency_26ms.stick();
    let growing = held.poles[0];
    doc.says(&format!(
        "With the paper's PID and `[sensor] latency = 0.026` the held-wheel loop is {} (a {:.2} Hz pole at |z| = {:.4}; at 0.020 s it is {} with {} ms left).",
        if held.stable { "stable" } else { "unstable" },
        growing.frequency_hz,
        growing.magnitude,
        if st.latency_20ms.stick().stable { "stable" } else { "unstable" },
        delay_margin(st.latency_20ms.stick())
    ));
    let noisy = &st.runs.noisy_calm;
    assert_eq!(noisy[0].0, 0.0);
    let at = |k: usize| plain(noisy[k].0 * 1e3, 3);
    let (least_held, most_held) = noisy.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| {
        (lo.min(r.2), hi.max(r.2))
    });
    doc.says(&format!(
        "with σ = 0.2 mrad of noise the wheel is held in only {:.1}–{:.1} % of the plant steps",
        100.0 * least_held,
        100.0 * most_held
    ));
    doc.says(&format!(
        "δ's standard deviation rises from {:.2} mm (no latency) to {:.2}, {:.2} and {:.2} mm at {}, {} and {} ms",
        noisy[0].1,
        noisy[1].1,
        noisy[2].1,
        noisy[3].1,
        at(1),
        at(2),
        at(3)
    ));
    doc.says(&format!(
        "The slip loop, whose delay margin is {} ms, is the one the robot mostly lives in.",
        delay_margin(st.pid.slip())
    ));

    // The forearm's crossing.
    let f = &st.forearm;
    let fp = &f.a.plants[0];
    doc.says(&format!(
        "(`--time` defaults to that start, {:.2} s)",
        st.forearm_start
    ));
    let fm = &f.slip().margins;
    doc.says(&format!(
        "the same swing (J {:.3} kg·m², {:.3} Hz, ζ {:.2}), the slip loop {} with {} at {:.3} Hz, gain margins {} / {} dB, a {} ms delay margin, and it needs a swing damping ratio above {} ({} in the rear arm's crossing)",
        fp.swing_inertia,
        fp.swing_mode() / std::f64::consts::TAU,
        fp.swing_damping_ratio(),
        if f.slip().stable { "stable" } else { "unstable" },
        with_minus_signs(&format!("{:.1}°", fm.phase_margin_deg.unwrap())),
        fm.gain_crossover_hz.unwrap(),
        with_minus_signs(&format!("{:+.1}", fm.gain_margin_db.unwrap())),
        with_minus_signs(&format!("{:+.1}", fm.gain_reduction_margin_db.unwrap())),
        delay_margin(f.slip()),
        f.needs(),
        st.pid.needs()
    ));
    let same = phase_margin(f.stick()) == phase_margin(st.pid.stick())
        && delay_margin(f.stick()) == delay_margin(st.pid.stick());
    doc.says(&format!(
        "the stick loop is the rear arm's crossing's {} ({:.1}°, {} ms)",
        if same {
            "to the digit"
        } else {
            "NOT to the digit"
        },
        f.stick().margins.phase_margin_deg.unwrap(),
        delay_margin(f.stick())
    ));

    let (rear, fore) = st.runs.full_crossing_peaks_mm;
    doc.says(&format!(
        "the linear side of `simulate full-crossing`'s {rear:.3} / {fore:.3} mm."
    ));

    doc.says(&format!(
        "**The first unstable instant** is located to {} ms",
        plain(antisway_experiments::linear::ONSET_RESOLUTION * 1e3, 3)
    ));
    doc.says(&format!(
        "the same analysis for every PID-family controller on every case, every {} s",
        plain(ALONG_EVERY, 3)
    ));

    // Along the crossing: the paper's fuzzy PID in the tailwind.
    let run = &st.fuzzy_tail;
    let onset = run.onset.expect("the fuzzy PID loses its loop");
    let free = run.summary.first_unstable_joint_free == Some(true);
    let wind_start = scenario("paper-tail").wind.start;
    doc.says(&format!(
        "**The paper's fuzzy PID in the tailwind loses its loop at {:.2} s, with the joint {}**: {:.2} s after the wind arrives",
        onset.time,
        if free { "still free" } else { "at a limit" },
        onset.time - wind_start
    ));
    // How far δ rose in the wind before the loop was lost.
    let risen = st
        .fuzzy_tail_offsets
        .iter()
        .filter(|(t, _)| (wind_start..=onset.time).contains(t))
        .map(|&(_, d)| d)
        .fold(f64::NEG_INFINITY, f64::max);
    doc.says(&format!(
        "as δ rises to {:.2} mm and turns back,",
        risen * 1e3
    ));
    let both = |b: (&LoopBrief, &LoopBrief)| !b.0.stable && !b.1.stable;
    doc.says(&format!(
        "its schedule takes Kd from {} through zero to {} rad/s per mm/s (Kp {:.2}), and the frozen slip and stick loops are {} from there.",
        with_minus_signs(&format!("{:+.4}", st.fuzzy.law.gains.kd)),
        with_minus_signs(&format!("{:.4}", onset.kd)),
        onset.kp,
        if both((&onset.slip, &onset.stick)) { "both unstable" } else { "NOT both unstable" }
    ));
    doc.says(&format!(
        "The joint reaches its {} rad/s speed limit at {:.2} s, and the swing runs to {:.0} mm.",
        plain(st.tail.joint_limits().max_speed, 3),
        st.fuzzy_tail_speed_limit_s,
        run.summary.peak_offset_mm
    ));
    let fans = st
        .fuzzy_fans
        .onset
        .expect("the fuzzy PID loses its loop with the fans");
    doc.says(&format!(
        "the same happens at {:.2} s, at a δ of only {} mm (Kd {})",
        fans.time,
        with_minus_signs(&format!("{:.2}", fans.body_offset * 1e3)),
        with_minus_signs(&format!("{:.4}", fans.kd))
    ));
    // `reproduce`'s table along every case: a controller's rows, by its label.
    let rows_of = |label: &str| -> Vec<&AlongSummary> {
        let (_, entry) = REPRODUCE_ALONG.iter().find(|(l, _)| *l == label).unwrap();
        let name = controller(entry).0.display_name().to_string();
        let rows: Vec<&AlongSummary> = st
            .along_cases
            .iter()
            .filter(|r| r.controller == name)
            .map(|r| &r.summary)
            .collect();
        assert_eq!(rows.len(), PAPER_CASES.len(), "{label}");
        rows
    };
    let stable_throughout = |rows: &[&AlongSummary]| {
        rows.iter()
            .all(|r| r.active_stable == r.instants && r.slip_stable == r.instants)
            && rows.iter().all(|r| r.stick_stable == r.instants)
    };
    // The least delay margin of each loop over every case (ms).
    let least = |rows: &[&AlongSummary]| {
        let min = |pick: fn(&AlongSummary) -> Option<(f64, f64)>| {
            rows.iter()
                .filter_map(|r| pick(r))
                .map(|(_, d)| d)
                .fold(f64::INFINITY, f64::min)
        };
        (
            ms(min(|r| r.least_slip_delay_margin)),
            ms(min(|r| r.least_stick_delay_margin)),
        )
    };
    let pid_rows = rows_of("pid");
    let (slip_least, stick_least) = least(&pid_rows);
    doc.says(&format!(
        "**The paper's PID** is {} at every instant of every case, with its margins nearly unchanged (delay margins {slip_least} ms slip / {stick_least} ms stick at their least)",
        if stable_throughout(&pid_rows) { "stable" } else { "NOT stable" }
    ));
    let (ff_rows, adrc_rows) = (rows_of("feedforward"), rows_of("adrc"));
    let (ff, ad) = (least(&ff_rows), least(&adrc_rows));
    doc.says(&format!(
        "The feedforward design and ADRC are {} throughout too, at their few-ms delay margins (least {} / {} ms and {} / {} ms).",
        if stable_throughout(&ff_rows) && stable_throughout(&adrc_rows) {
            "stable"
        } else {
            "NOT stable"
        },
        ff.0,
        ff.1,
        ad.0,
        ad.1
    ));
    let floored_rows = rows_of("nonnegative");
    let floored_tail = st
        .along_cases
        .iter()
        .find(|r| {
            r.case == "paper-tail"
                && r.controller == controller("paper_fuzzy_pid_nonnegative").0.display_name()
        })
        .unwrap();
    let n = &floored_tail.summary;
    let (slip_t, slip_dm) = n.least_slip_delay_margin.unwrap();
    let (stick_t, stick_dm) = n.least_stick_delay_margin.unwrap();
    assert_eq!(
        slip_t, stick_t,
        "the least margins of the floored schedule at one instant"
    );
    doc.says(&format!(
        "is {} at every instant, but in the tailwind its least delay margins fall to {} / {} ms (at {slip_t:.1} s, the wind's end).",
        if stable_throughout(&floored_rows) { "stable" } else { "NOT stable" },
        ms(slip_dm),
        ms(stick_dm)
    ));
    let classic_rows = rows_of("classic-kd");
    let classic_peaks: Vec<String> = classic_rows
        .iter()
        .map(|r| format!("{:.0}", (r.peak_offset_mm / 5.0).round() * 5.0))
        .collect();
    assert!(
        classic_peaks.iter().all(|p| *p == classic_peaks[0]),
        "the classic ΔKd's peaks differ by case: {classic_peaks:?}"
    );
    doc.says(&format!(
        "the linear reason `reproduce` finds that variant diverging to ≈ {} mm in every case.",
        classic_peaks[0]
    ));
    let from_the_first = classic_rows
        .iter()
        .zip(&PAPER_CASES)
        .all(|(r, c)| r.first_active_unstable_s == Some(model(c.scenario).start_time));
    doc.says(&format!(
        "**The literature's ΔKd table** is unstable from {} in every case",
        if from_the_first {
            "the first instant"
        } else {
            "NOT the first instant"
        }
    ));
    doc.says(&format!(
        "**The literature's ΔKd table** is unstable from the first instant in every case (its Kd at e = ec = 0 is {}).",
        with_minus_signs(&format!("{:.4}", classic.law.gains.kd))
    ));
    // The gain maps at that onset.
    doc.says(&format!(
        "the path runs from the schedule's centre (Kp {:.2}, Kd {}) straight down",
        st.fuzzy.law.gains.kp,
        with_minus_signs(&format!("{:+.3}", st.fuzzy.law.gains.kd))
    ));
    doc.says(&format!(
        "at the onset it is only just unstable (spectral radius {:.5}) while the stick loop is clearly so ({:.4}). The map is a slice: Ki is held at the instant's value ({:.3};",
        onset.slip.spectral_radius, onset.stick.spectral_radius, onset.ki
    ));
    let neg = st.tail_negative_kd.stick();
    doc.says(&format!(
        "`antisway analyze paper-tail --kd -0.0092` (the paper's Kp and Ki) reports the stick loop {}, {}° of phase margin.",
        if neg.stable { "stable" } else { "unstable" },
        with_minus_signs(&format!("{:.1}", neg.margins.phase_margin_deg.unwrap()))
    ));

    // Designing on the linear loop: the slowest mode, and the margin design's Ki.
    let (margin_pid, _) = controller("sweeps/tuned/margin_pid.toml");
    doc.says(&format!(
        "the slowest closed-loop mode is the integral action (a real pole at {integral_rate:.2} /s), not the swing, and raises Ki {:.0}-fold (`sweeps/tuned/margin_pid.toml`)",
        margin_pid.pid.ki / g.ki
    ));

    let design = MarginDesignOptions::default();
    let count = ["no", "one", "two", "three", "four", "five", "six", "seven"];
    doc.says(&format!(
        "searches PID gains for the fastest worst-case closed-loop decay over the slip and stick loops at {} operating points of a crossing, with every loop's delay margin (default ≥ {} ms) and modulus margin (≥ {}) kept.",
        count[design.times.len()],
        plain(design.min_delay_margin_s * 1e3, 3),
        plain(design.min_modulus_margin, 3)
    ));
    let falls: Vec<f64> = st
        .runs
        .margin_design_peaks
        .iter()
        .map(|(paper, margin)| (1.0 - margin / paper) * 100.0)
        .collect();
    let (lo, hi) = (
        falls.iter().copied().fold(f64::INFINITY, f64::min),
        falls.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    doc.says(&format!(
        "simulated, the peaks fall by {lo:.0}–{hi:.0} % in {} paper case",
        if lo > 0.0 { "every" } else { "NOT every" }
    ));

    // Our controllers' delay margins.
    let (adrc_cfg, _) = controller("adrc");
    for (row, a) in [
        ("paper PID (`paper_pid`)".to_string(), &st.pid),
        (
            "tuned fuzzy PID (`sweeps/tuned/tuned_fuzzy_pid.toml`)".into(),
            &st.tuned_fuzzy,
        ),
        (
            "feedforward fuzzy PID (`feedforward_fuzzy_pid`)".into(),
            &st.feedforward,
        ),
        (
            "tuned feedforward fuzzy PID (`sweeps/tuned/tuned_feedforward_fuzzy_pid.toml`)".into(),
            &st.tuned_feedforward,
        ),
        (
            format!(
                "ADRC (`adrc`, ω_c {}, ω_o {} rad/s)",
                adrc_cfg.adrc.controller_bandwidth, adrc_cfg.adrc.observer_bandwidth
            ),
            &st.adrc,
        ),
    ] {
        doc.says(&format!(
            "| {row} | {} ms | {} ms |",
            delay_margin(a.slip()),
            delay_margin(a.stick())
        ));
    }
    let pm =
        |a: &LoopAnalysis| with_minus_signs(&format!("{:.1}", a.margins.phase_margin_deg.unwrap()));
    let latency_kills = !st.tuned_feedforward_1ms.stick().stable;
    doc.says(&format!(
        "The feedforward designs buy their small peaks with little phase: {}° / {}° for the shipped one, {}° / {}° for the tuned one (Kp {:.2} against {}), whose held-wheel loop goes {} with 1 ms of sensor latency.",
        pm(st.feedforward.slip()),
        pm(st.feedforward.stick()),
        pm(st.tuned_feedforward.slip()),
        pm(st.tuned_feedforward.stick()),
        st.tuned_feedforward.law.gains.kp,
        g.kp,
        if latency_kills { "unstable" } else { "NOT unstable" }
    ));
    doc.says(&format!(
        "noisy-sensor check has 2 ms, inside the shipped design's {} ms",
        delay_margin(st.feedforward.stick())
    ));

    // One crossing at each latency.
    let ff = &st.runs.tuned_feedforward_tail;
    let peak = |k: usize| format!("{:.2}", ff[k].1.peak_offset_mm);
    let latency_ms = |k: usize| plain(ff[k].0 * 1e3, 3);
    assert_eq!(ff[0].0, 0.0);
    let duration = st.tail.duration();
    let late_peak = [1, 2]
        .iter()
        .all(|&k| ff[k].1.peak_time_s >= duration - 0.3);
    let pid_peaks = st.runs.pid_tail.iter().map(|(_, r)| r.peak_offset_mm);
    let (lo, hi) = pid_peaks.fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
        (lo.min(p), hi.max(p))
    });
    doc.says(&format!(
        "goes from {} mm without latency to {}, {} and {} mm at {}, {} and {} ms (at {} and {} ms {} in the last 0.3 s of the run: a growing oscillation); the paper's PID stays at {lo:.2}–{hi:.2} mm up to {} ms.",
        peak(0),
        peak(1),
        peak(2),
        peak(3),
        latency_ms(1),
        latency_ms(2),
        latency_ms(3),
        latency_ms(1),
        latency_ms(2),
        if late_peak { "reached" } else { "NOT reached" },
        plain(st.runs.pid_tail.last().unwrap().0 * 1e3, 3)
    ));

    // Sensor noise.
    doc.says(&format!(
        "an angle sensor's σ_β gives σ ≈ σ_β × {:.0} mm, the box's depth below the line",
        calm_plant.offset_per_tilt.abs() * 1e3
    ));
    doc.says(&format!(
        "has std δ {:.2} µm in the simulator against {predicted_um:.2} µm predicted",
        st.runs.noise_std_m * 1e6
    ));
    let noisy = [
        ("paper PID", &st.pid),
        ("tuned fuzzy PID", &st.tuned_fuzzy),
        ("feedforward fuzzy PID", &st.feedforward),
        ("tuned feedforward fuzzy PID", &st.tuned_feedforward),
        ("ADRC", &st.adrc),
    ];
    for (name, a) in noisy {
        let n = a.slip().noise.unwrap();
        doc.says(&format!(
            "| {name} | {:.3} | {:.3} |",
            n.body_offset,
            n.forearm_speed * 1e-3
        ));
    }
    let stick_over_slip: Vec<f64> = noisy
        .iter()
        .map(|(_, a)| a.stick().noise.unwrap().body_offset / a.slip().noise.unwrap().body_offset)
        .collect();
    let lo = stick_over_slip
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = stick_over_slip.iter().copied().fold(0.0, f64::max);
    doc.says(&format!(
        "slip loop; the stick loop's std δ per σ is {:.0}–{:.0} % higher)",
        (lo - 1.0) * 100.0,
        (hi - 1.0) * 100.0
    ));
    let (p, t) = (
        st.pid.slip().noise.unwrap(),
        st.tuned_feedforward.slip().noise.unwrap(),
    );
    doc.says(&format!(
        "The tuned feedforward design passes {:.1} times as much as the paper's PID, and commands {:.0} times the joint-speed jitter.",
        t.body_offset / p.body_offset,
        t.forearm_speed / p.forearm_speed
    ));

    // Against the ultimate-gain experiment: the P-only loop, Kp = 1.
    let (ps, pk) = (st.proportional.slip(), st.proportional.stick());
    let tens = |hz: f64| (hz / 10.0).round() * 10.0;
    let (slip_hz, stick_hz) = (
        ps.margins.phase_crossover_hz.unwrap(),
        pk.margins.phase_crossover_hz.unwrap(),
    );
    assert_eq!(tens(slip_hz), tens(stick_hz), "{slip_hz} and {stick_hz} Hz");
    let stick_gm = pk.margins.gain_margin_db.unwrap();
    doc.says(&format!(
        "may gain {stick_gm:+.1} dB with the wheel held and {:+.1} dB with it slipping before it goes unstable, both at ≈ {} Hz: a small-signal ultimate gain of {:.1} rad/s per mm (stick), Tu = {:.1} ms.",
        ps.margins.gain_margin_db.unwrap(),
        tens(stick_hz),
        10f64.powf(stick_gm / 20.0),
        1e3 / stick_hz
    ));
    let u = &st.runs.ultimate;
    doc.says(&format!(
        "Kp raised until the swing oscillates (Ku = {:.3} rad/s per mm, Tu = {:.4} s on paper-calm)",
        u.ku, u.tu_s
    ));
    let small_signal = 10f64.powf(stick_gm / 20.0);
    doc.says(&format!(
        "The two agree on Ku to {:.0} %; the simulated oscillation is {}.",
        (small_signal / u.ku - 1.0).abs() * 100.0,
        if u.tu_s > 1e-3 / stick_hz {
            "slower"
        } else {
            "NOT slower"
        }
    ));
    let released = 0.01;
    let offset_mm = released * calm_plant.offset_per_tilt.abs() * 1e3;
    doc.says(&format!(
        "released from {released} rad (δ ≈ {offset_mm:.1} mm), a gain of 11 rad/s per mm asks for ≈ {:.0} rad/s, far beyond the servo's {} rad/s",
        11.0 * offset_mm,
        plain(st.calm.joint_limits().max_speed, 3)
    ));

    doc.finish();
}

// ---------------------------------------------------------------------------------------
// docs/fuzzy.md

/// The shipped rule base `fis compile` and the controllers read.
fn shipped_engine() -> Engine {
    let path = workspace_root().join("controllers/paper_fuzzy_pid.fis");
    antisway_fuzzy::fis::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// A reference CSV of `crates/antisway-fuzzy/tests/data` (e, ec, dKp, dKi, dKd per row), as
/// tools/fuzzy_reference.py wrote it.
fn reference_rows(name: &str) -> Vec<[f64; 5]> {
    let path = workspace_root()
        .join("crates/antisway-fuzzy/tests/data")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("e,ec,dKp,dKi,dKd"), "{name}");
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}

/// The largest |engine − reference| over the rows and the three outputs, and the row count.
fn worst_difference(engine: &Engine, name: &str) -> (f64, usize) {
    let rows = reference_rows(name);
    let worst = rows
        .iter()
        .flat_map(|r| {
            let (out, _) = engine.eval(&[r[0], r[1]]).unwrap();
            (0..3).map(move |k| (out[k] - r[2 + k]).abs())
        })
        .fold(0.0, f64::max);
    (worst, rows.len())
}

/// A rule table as the doc prints it: header, rule, rows e = NB..PB.
fn table_text(t: &RuleTable) -> String {
    let mut s = format!("| e \\ ec | {} |\n|---|", SET_NAMES.join(" | "));
    s.push_str(&"---|".repeat(7));
    for (e, row) in t.iter().enumerate() {
        let cells: Vec<&str> = row.iter().map(|&k| SET_NAMES[k as usize]).collect();
        s.push_str(&format!("\n| {} | {} |", SET_NAMES[e], cells.join(" | ")));
    }
    s
}

#[test]
fn the_fuzzy_doc_quotes_the_code() {
    use antisway_fuzzy::paper::{
        half_crossing_sigma, TABLE_DKD_CLASSIC, TABLE_DKD_PRINTED, TABLE_DKI, TABLE_DKP,
    };
    let mut doc = Doc::open("docs/fuzzy.md");
    let engine = shipped_engine();

    // Limits.
    doc.says(&format!(
        "more than `MAX_INPUTS` = {} inputs or `MAX_OUTPUTS` = {} outputs, and more than `MAX_ANTECEDENT_TERMS` = {} `input is term` parts in one rule; the `.fll` reader also allows at most `fll::MAX_NESTING` = {} levels of parentheses",
        antisway_fuzzy::engine::MAX_INPUTS,
        antisway_fuzzy::engine::MAX_OUTPUTS,
        antisway_fuzzy::engine::MAX_ANTECEDENT_TERMS,
        antisway_fuzzy::fll::MAX_NESTING
    ));
    let outputs = engine.outputs().len();
    let fits = MAX_GRID_POINTS * MAX_GRID_POINTS * outputs <= MAX_TABLE_VALUES;
    doc.says(&format!(
        "`surface::MAX_GRID_POINTS` = {MAX_GRID_POINTS} points and the table at most `surface::MAX_TABLE_VALUES` = {} values ({} MiB; {outputs} outputs on {MAX_GRID_POINTS} × {MAX_GRID_POINTS} {})",
        power_of_two(MAX_TABLE_VALUES),
        (MAX_TABLE_VALUES * std::mem::size_of::<f64>()) >> 20,
        if fits { "fit" } else { "do NOT fit" }
    ));
    doc.says(&format!(
        "The check evaluates at most `surface::MAX_CHECK_POINTS` = {} points",
        power_of_two(MAX_CHECK_POINTS)
    ));
    // The largest grid each kind of check takes.
    let largest = |kind: CheckPoints| {
        (2..=MAX_GRID_POINTS)
            .take_while(|&n| CheckPoints::within(n, n, MAX_CHECK_POINTS) == kind)
            .last()
            .unwrap()
    };
    let four = largest(CheckPoints::Refined(4));
    let two = (four + 1..=MAX_GRID_POINTS)
        .take_while(|&n| CheckPoints::within(n, n, MAX_CHECK_POINTS) == CheckPoints::Refined(2))
        .last()
        .unwrap();
    doc.says(&format!(
        "up to {four} points per axis it is 4× finer, up to {two} 2× finer (cell centres and edge midpoints), above that at every cell's centre"
    ));
    let g = MAX_GRID_POINTS;
    let at = CheckPoints::within(g, g, MAX_CHECK_POINTS);
    assert_eq!(at, CheckPoints::CellCentres);
    doc.says(&format!(
        "(`{g}×{g} grid, checked at {} points (the centre of each cell; …)`)",
        at.count(g, g).unwrap()
    ));
    doc.says(&format!(
        "`--grid {g}` takes about 10 s instead of 140 s (a 4× check there is {} M points)",
        CheckPoints::Refined(4).count(g, g).unwrap() / 1_000_000
    ));

    // The paper's controller: ranges, sets and shapes.
    let range = |lo: f64, hi: f64| format!("[{}, {}]", plain(lo, 6), plain(hi, 6));
    let (e, ec) = (&engine.inputs()[0], &engine.inputs()[1]);
    let o = engine.outputs();
    doc.says(&format!(
        "Inputs (order): **{}** = body-offset error in **mm**, range {}; **{}** = its rate in **mm/s**, range {}. Outputs (order): **{}** ∈ {}, **{}** ∈ {}, **{}** ∈ {}.",
        e.name,
        range(e.minimum, e.maximum),
        ec.name,
        range(ec.minimum, ec.maximum),
        o[0].name,
        range(o[0].minimum, o[0].maximum),
        o[1].name,
        range(o[1].minimum, o[1].maximum),
        o[2].name,
        range(o[2].minimum, o[2].maximum)
    ));
    let mut sigmas = Vec::new();
    for (v, unit) in [(e, "mm"), (ec, "mm/s")] {
        let (means, sigma): (Vec<f64>, Vec<f64>) = v
            .terms
            .iter()
            .map(|t| match t.membership {
                Membership::Gaussian { mean, sigma } => (mean, sigma),
                ref m => panic!("{}: {m:?} is not a Gaussian", v.name),
            })
            .unzip();
        let h = means[1] - means[0];
        assert!(sigma.iter().all(|&s| s == sigma[0]));
        // Neighbours cross at μ = 0.5, and one step away μ is 1/16.
        let mu = |d: f64| (-d * d / (2.0 * sigma[0] * sigma[0])).exp();
        assert!((mu(h / 2.0) - 0.5).abs() < 1e-12 && (mu(h) - 1.0 / 16.0).abs() < 1e-12);
        assert_eq!(sigma[0], half_crossing_sigma(h));
        let centres: Vec<String> = means.iter().map(|&m| plain(m, 6)).collect();
        doc.says(&format!(
            "| {} ({unit}) | {} | {} | Gaussian σ = {} |",
            v.name,
            plain(h, 6),
            centres.join(" "),
            sigma[0]
        ));
        sigmas.push(sigma[0]);
    }
    doc.says(&format!(
        "(MATLAB would display σ as {:.3} and {:.3}; the files carry the full values.)",
        sigmas[0], sigmas[1]
    ));
    for v in o {
        let mut h = None;
        let centres: Vec<String> = v
            .terms
            .iter()
            .map(|t| match t.membership {
                Membership::Triangle { a, b, c } => {
                    assert!(((c - b) - (b - a)).abs() < 1e-12, "{}: {a} {b} {c}", v.name);
                    h.get_or_insert(c - b);
                    plain(b, 6)
                }
                ref m => panic!("{}: {m:?} is not a triangle", v.name),
            })
            .collect();
        let h = plain(h.unwrap(), 6);
        doc.says(&format!(
            "| {} | {h} | {} | triangles [c − {h}, c, c + {h}] |",
            v.name,
            centres.join(" ")
        ));
    }

    // The rule tables, as the code holds them.
    doc.says(&format!(
        "Table 2, ΔKp (as printed; also Table 4 as printed):\n\n{}",
        table_text(&TABLE_DKP)
    ));
    doc.says(&format!(
        "Table 3, ΔKi (as printed; kept). It differs from the classic ΔKi table in one cell:\n(e = PS, ec = ZO) is **{}** here, PS in the classic table.\n\n{}",
        SET_NAMES[TABLE_DKI[4][3] as usize],
        table_text(&TABLE_DKI)
    ));
    let copy = TABLE_DKD_PRINTED == TABLE_DKP;
    let ratio = o[2].maximum / o[0].maximum;
    doc.says(&format!(
        "Table 4, ΔKd: **as printed it is {} of Table 2**, almost surely a slip. The default (`DkdTable::AsPrinted`) is faithful to the print, so ΔKd = {} · ΔKp everywhere",
        if copy { "a cell-for-cell copy" } else { "NOT a copy" },
        plain(ratio, 6)
    ));
    doc.says(&format!(
        "not something the paper states):\n\n{}",
        table_text(&TABLE_DKD_CLASSIC)
    ));
    let same: Vec<String> = (0..7)
        .flat_map(|e| (0..7).map(move |ec| (e, ec)))
        .filter(|&(e, ec)| TABLE_DKD_CLASSIC[e][ec] == TABLE_DKD_PRINTED[e][ec])
        .map(|(e, ec)| {
            let set = SET_NAMES[TABLE_DKD_CLASSIC[e][ec] as usize];
            format!("({}, {}) = {set}", SET_NAMES[e], SET_NAMES[ec])
        })
        .collect();
    assert_eq!(same.len(), 3, "{same:?}");
    doc.says(&format!(
        "{} of the 49 cells differ from the printed Table 4; the same three are {}, {} and {}.",
        49 - same.len(),
        same[0],
        same[1],
        same[2]
    ));

    // Agreement with other tools: the committed reference rows against the engine.
    let e3 = |x: f64| format!("{x:.1e}");
    let printed = fuzzy_pid(DkdTable::AsPrinted);
    let at = |s: Sampling| printed.with_sampling(s).unwrap();
    let (py_printed, rows) = worst_difference(
        &at(Sampling::Midpoints(100)),
        "paper_fuzzy_pid.pyfuzzylite_centroid100.csv",
    );
    let (py_classic, classic_rows) = worst_difference(
        &fuzzy_pid(DkdTable::Classic)
            .with_sampling(Sampling::Midpoints(100))
            .unwrap(),
        "paper_fuzzy_pid_classic_dkd.pyfuzzylite_centroid100.csv",
    );
    assert_eq!(rows, classic_rows);
    doc.says(&format!(
        "| pyfuzzylite `Centroid(100)` ({rows} rows, both ΔKd tables) | `Midpoints(100)` | {} |",
        e3(py_printed.max(py_classic))
    ));
    for (row, engine, file) in [
        (
            "scikit-fuzzy `defuzz` on a 101-point universe | `Trapezoidal(101)`",
            at(Sampling::Trapezoidal(101)),
            "skfuzzy_defuzz101",
        ),
        (
            "MATLAB's rule (101 points, Σxμ/Σμ), written in numpy — not MATLAB | `Samples(101)`",
            at(Sampling::Samples(101)),
            "numpy_matlab_rule101",
        ),
        (
            "pyfuzzylite `Centroid(100000)` | `Exact`",
            printed.clone(),
            "pyfuzzylite_centroid100000",
        ),
        (
            "scikit-fuzzy `ControlSystem`, 100 001-point universes | `Exact`",
            printed.clone(),
            "skfuzzy_controlsystem100001",
        ),
    ] {
        let (w, _) = worst_difference(&engine, &format!("paper_fuzzy_pid.{file}.csv"));
        doc.says(&format!("| {row} | {} |", e3(w)));
    }
    let exact =
        |file: &str| e3(worst_difference(&printed, &format!("paper_fuzzy_pid.{file}.csv")).0);
    doc.says(&format!(
        "pyfuzzylite 100 midpoints {}, scikit-fuzzy 101 points {}, MATLAB's 101-point rule {}",
        exact("pyfuzzylite_centroid100"),
        exact("skfuzzy_defuzz101"),
        exact("numpy_matlab_rule101")
    ));

    // The compiled surface against the exact engine, checked 4× finer (`fis compile --grid N`).
    for grid in [61, 121, 241] {
        let surface = CompiledSurface::compile(&engine, grid, grid).unwrap();
        let at = CheckPoints::within(grid, grid, MAX_CHECK_POINTS);
        assert_eq!(at, CheckPoints::Refined(4));
        let report = surface.check(&engine, at).unwrap();
        let worst = report.max_abs_error[0];
        doc.says(&format!(
            "| {grid} × {grid} | {} | {} |",
            e3(worst),
            e3(worst / (o[0].maximum - o[0].minimum))
        ));
    }

    doc.finish();
}
