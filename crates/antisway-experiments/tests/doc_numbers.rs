//! README.md's "What it finds" (all but its sweep paragraph, whose numbers come from a
//! 1 000-crossing sweep) and docs/controllers.md quote the study's numbers: this test computes
//! each with the library, as the command the doc names does, formats it at the doc's precision
//! and checks that the doc says it — so a number that moves cannot leave a doc stale.
//!
//! The study (`antisway reproduce`) runs once and every quote reads it; the few other runs
//! (the whole crossing, the tabulated controllers, the sensor-noise variants, the linear
//! analyses) are the ones the docs name.
//!
//! Not checked here: the MuJoCo cross-check's numbers (Python tools), the emulated board's
//! instruction counts (QEMU), timings, `tune --method optimize` and the sweeps (minutes; the
//! sweep paragraph is antisway-sweep's `doc_numbers` test's).

use std::path::Path;
use std::sync::OnceLock;

use antisway_control::config::{ControllerConfig, ControllerKind};
use antisway_experiments::cases::{Case, PAPER_CASES};
use antisway_experiments::linear::{
    along_crossing, analyze_controller, linear_controller, ControllerAnalysis, ONSET_RESOLUTION,
};
use antisway_experiments::paper::{paper_cell, PaperController};
use antisway_experiments::reproduce::{
    case_model, noise_check, scheduled_gain_range, units_check, NoiseRow, UnitsRow,
    NOISE_LATENCY_S, NOISE_STD_DEG,
};
use antisway_experiments::tune::{
    design_for_margins, ultimate_gain, MarginDesign, MarginDesignOptions, UltimateGainOptions,
};
use antisway_experiments::{build_controller, reproduce, ReproduceOptions, Reproduction};
use antisway_sim::linear::Regime;
use antisway_sim::{builtin, Model, Scenario};
use antisway_testkit::{grouped, with_minus_signs, workspace_root, Doc};

/// The study as `antisway reproduce` runs it, with its units and sensor-noise checks.
struct Study {
    rep: Reproduction,
    units: Vec<UnitsRow>,
    noise: Vec<NoiseRow>,
}

/// `reproduce`'s noisy angle sensor (σβ = 0.01° white noise, 2 ms latency) on a scenario.
fn noisy_sensor(sc: &mut Scenario) {
    sc.sensor.noise_std = NOISE_STD_DEG.to_radians();
    sc.sensor.latency = NOISE_LATENCY_S;
}

/// The study once, for every quote of both docs.
fn study() -> &'static Study {
    static STUDY: OnceLock<Study> = OnceLock::new();
    STUDY.get_or_init(|| {
        let opts = ReproduceOptions::default();
        let rep = reproduce(&opts).expect("the study runs");
        let units = units_check(&rep.controllers, &rep.scenarios, &opts.base_dir).unwrap();
        let noise = noise_check(&rep, &opts.base_dir).unwrap();
        Study { rep, units, noise }
    })
}

fn case(scenario: &str) -> Case {
    *PAPER_CASES
        .iter()
        .find(|c| c.scenario == scenario)
        .unwrap_or_else(|| panic!("no case {scenario}"))
}

impl Study {
    /// Peak |δ| (mm) of the controller labelled `label` on the case of `scenario`.
    fn peak(&self, scenario: &str, label: &str) -> f64 {
        self.run(scenario, label).summary.peak_offset_mm
    }

    fn run(&self, scenario: &str, label: &str) -> &antisway_experiments::RunRecord {
        self.rep
            .find(&case(scenario), label)
            .unwrap_or_else(|| panic!("no run of {label} on {scenario}"))
    }

    /// The noisy-sensor rerun of `label` on the case of `scenario`.
    fn noisy(&self, scenario: &str, label: &str) -> &NoiseRow {
        let c = case(scenario);
        self.noise
            .iter()
            .find(|r| r.study == c.study.name() && r.wind == c.wind.name() && r.controller == label)
            .unwrap_or_else(|| panic!("no noisy run of {label} on {scenario}"))
    }

    /// The units check's peak of the PID with ω read in `unit` on the case of `scenario`.
    fn units(&self, scenario: &str, unit: &str) -> &UnitsRow {
        let c = case(scenario);
        self.units
            .iter()
            .find(|r| r.study == c.study.name() && r.wind == c.wind.name() && r.omega_unit == unit)
            .unwrap_or_else(|| panic!("no units row {unit} on {scenario}"))
    }
}

const PID: &str = "pid";
const FUZZY: &str = "fuzzy-pid";
const FUZZY_FLOORED: &str = "fuzzy-pid (gains ≥ 0)";
const CLASSIC: &str = "fuzzy-pid (classic ΔKd)";
const FEEDFORWARD: &str = "feedforward-fuzzy-pid";
const ADRC: &str = "adrc";

/// `antisway tune --method margins` from the paper's PID (as it wrote
/// sweeps/tuned/margin_pid.toml), once for both docs.
fn margin_design() -> &'static MarginDesign {
    static DESIGN: OnceLock<MarginDesign> = OnceLock::new();
    DESIGN.get_or_init(|| design_for_margins(&MarginDesignOptions::default()).unwrap())
}

/// The least and the largest of `values`.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    })
}

/// `v` to three significant digits (the docs' precision for peaks from 0.1 to 10 mm).
fn sig3(v: f64) -> String {
    let decimals = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

fn builtin_model(name: &str) -> Model {
    let text = builtin::scenario_text(name).unwrap_or_else(|| panic!("no scenario {name}"));
    Scenario::from_toml_str(text).unwrap().build().unwrap()
}

/// A controller shipped in controllers/, by file name.
fn shipped(file: &str) -> ControllerConfig {
    antisway_experiments::load_controller_file(&workspace_root().join("controllers").join(file))
        .unwrap()
}

/// A controller file under the workspace (the tuned ones in sweeps/tuned/).
fn controller_file(path: &str) -> ControllerConfig {
    antisway_experiments::load_controller_file(&workspace_root().join(path)).unwrap()
}

/// Peak |δ| (mm) of `cfg` on the built-in scenario `name`, as `antisway simulate` runs it.
fn simulated_peak(cfg: &ControllerConfig, name: &str) -> f64 {
    let model = builtin_model(name);
    let mut c = build_controller(cfg, &model, Path::new(".")).unwrap();
    antisway_sim::try_run(&model, c.as_mut(), false)
        .unwrap()
        .summary
        .peak_offset_mm
}

/// `antisway analyze --controller C` on paper-calm at t = 0 (fuzzy gains frozen at e = ec = 0).
fn analysed(cfg: &ControllerConfig) -> ControllerAnalysis {
    let model = builtin_model("paper-calm");
    let mut ctl = linear_controller(cfg, &model, Path::new("."), 0.0, 0.0).unwrap();
    analyze_controller(&model, 0.0, &mut ctl).unwrap()
}

fn loop_of(a: &ControllerAnalysis, regime: Regime) -> &antisway_analysis::LoopAnalysis {
    a.loops.iter().find(|l| l.regime == regime).unwrap()
}

fn delay_ms(a: &ControllerAnalysis, regime: Regime) -> f64 {
    loop_of(a, regime).margins.delay_margin_s.unwrap() * 1e3
}

fn phase_deg(a: &ControllerAnalysis, regime: Regime) -> f64 {
    loop_of(a, regime).margins.phase_margin_deg.unwrap()
}

fn noise_gain(a: &ControllerAnalysis, regime: Regime) -> f64 {
    loop_of(a, regime).noise.unwrap().body_offset
}

#[test]
fn the_readme_says_what_the_code_finds() {
    let s = study();
    let mut doc = Doc::open("README.md");

    doc.says(&format!("{} runs in under a second", s.rep.runs.len()));

    // Uncontrolled peaks beside the paper's.
    let none = |name: &str| s.peak(name, "none");
    let paper_none = |name: &str| {
        let c = case(name);
        paper_cell(c.study, c.wind, PaperController::None)
            .unwrap()
            .peak_offset_mm
    };
    doc.says(&format!(
        "the paper's uncontrolled peaks: {:.2} / {:.2} / {:.2} mm (paper {} / {} / {}, no wind / tailwind / headwind) and {:.2} / {:.2} mm in the prototype-like study",
        none("paper-calm"),
        none("paper-tail"),
        none("paper-head"),
        paper_none("paper-calm"),
        paper_none("paper-tail"),
        paper_none("paper-head"),
        none("paper-prototype-calm"),
        none("paper-prototype-fans"),
    ));

    // The paper's PID in every case.
    let reductions: Vec<f64> = PAPER_CASES
        .iter()
        .map(|c| s.rep.find(c, PID).unwrap().reduction_pct.unwrap())
        .collect();
    let (lo, hi) = span(reductions.iter().copied());
    doc.says(&format!(
        "Classic PID with the paper's gains (e in mm, ω in rad/s) cuts the peak by {lo:.1}–{hi:.1} % in every case."
    ));

    // The paper's fuzzy PID: better than the PID where the wind does not push the swing,
    // lost in the tailwind and to the fans.
    let versus = |name: &str| format!("{:.3} vs {:.3}", s.peak(name, FUZZY), s.peak(name, PID));
    for name in ["paper-calm", "paper-head", "paper-prototype-calm"] {
        assert!(s.peak(name, FUZZY) < s.peak(name, PID), "{name}");
    }
    doc.says(&format!(
        "beats PID where the wind does not push the swing (no wind {} mm, headwind {}, the \
         prototype's calm {})",
        versus("paper-calm"),
        versus("paper-head"),
        versus("paper-prototype-calm")
    ));
    let lost = (s.peak("paper-tail", FUZZY) + s.peak("paper-prototype-fans", FUZZY)) / 2.0;
    let lost_mm = (lost / 100.0).round() * 100.0;
    doc.says(&format!(
        "diverges in the tailwind and fan cases** (≈ {lost_mm:.0} mm, the forearm joint at its stop)"
    ));
    let engine = antisway_fuzzy::paper::fuzzy_pid(antisway_fuzzy::paper::DkdTable::AsPrinted);
    let dkd = &engine.outputs()[2];
    let kd0 = antisway_control::PidGains::PAPER.kd;
    doc.says(&format!(
        "ΔKd's range (±{}) is {:.0} × Kd0",
        dkd.maximum,
        dkd.maximum / kd0
    ));

    // Our feedforward design.
    doc.says(&format!(
        "peaks at {:.3} mm in the tailwind and {:.3} mm with the fans",
        s.peak("paper-tail", FEEDFORWARD),
        s.peak("paper-prototype-fans", FEEDFORWARD)
    ));

    // The whole crossing of Fig. 2, uncontrolled and with the paper's PID.
    let crossing = Scenario::from_toml_str(builtin::scenario_text("full-crossing").unwrap())
        .unwrap()
        .build_crossing()
        .unwrap();
    let whole = |cfg: &ControllerConfig| {
        let mut c = build_controller(cfg, &crossing.rear_phase, Path::new(".")).unwrap();
        let r = antisway_sim::run_crossing(&crossing, &mut c, false).unwrap();
        (
            r.summary.rear_phase.peak_offset_mm,
            r.summary.forearm_phase.peak_offset_mm,
        )
    };
    let (rear, fore) = whole(&ControllerConfig::of_kind(ControllerKind::None));
    doc.says(&format!(
        "swings to {rear:.2} mm and then {fore:.2} mm uncontrolled"
    ));
    let (rear, fore) = whole(&shipped("paper_pid.toml"));
    doc.says(&format!("holds both halves to {rear:.3} / {fore:.3} mm"));

    // The tabulated schedule's cost in peak δ (paper-calm and paper-head, as firmware.md).
    let table = shipped("paper_fuzzy_pid_table.toml");
    let moved = ["paper-calm", "paper-head"]
        .iter()
        .map(|n| 100.0 * (simulated_peak(&table, n) / s.peak(n, FUZZY) - 1.0).abs())
        .fold(0.0, f64::max);
    // (The grid and the step's instruction count before it are the emulated board's run's:
    // antisway-ffi's board_m4.rs checks them.)
    doc.says(&format!(", moving the crossing's peak δ by {moved:.1} %"));

    // Linearised: the paper's PID, the fuzzy schedule's frozen gains, our designs.
    let pid = analysed(&shipped("paper_pid.toml"));
    let calm = builtin_model("paper-calm");
    let plant = calm.linearize(Regime::Slip, 0.0).unwrap();
    let zeta = plant.swing_damping / (2.0 * (plant.swing_stiffness * plant.swing_inertia).sqrt());
    let slip = loop_of(&pid, Regime::Slip);
    doc.says(&format!(
        "only above a swing damping ratio of {:.3} (the calibrated plant has {zeta:.2}), with {:.1}° of phase margin and a gain that may rise {:.1} dB but fall only {:.1} dB",
        pid.damping_boundary.unwrap(),
        slip.margins.phase_margin_deg.unwrap(),
        slip.margins.gain_margin_db.unwrap(),
        -slip.margins.gain_reduction_margin_db.unwrap(),
    ));
    let fuzzy = analysed(&shipped("paper_fuzzy_pid.toml"));
    let scan = fuzzy.scan.as_ref().unwrap();
    doc.says(&format!(
        "frozen at the {} points of its input grid, gives gains that destabilise the slip loop at {} of them",
        scan.points,
        scan.points - scan.slip_stable
    ));
    let classic = analysed(&shipped("paper_fuzzy_pid_classic_kd.toml"));
    assert!(
        classic.loops.iter().all(|l| !l.stable),
        "the classic ΔKd table's loop at the schedule's centre"
    );
    doc.says("the literature's ΔKd table makes the loop unstable at the schedule's very centre");
    let feedforward = analysed(&shipped("feedforward_fuzzy_pid.toml"));
    let tuned = analysed(&controller_file(
        "sweeps/tuned/tuned_feedforward_fuzzy_pid.toml",
    ));
    doc.says(&format!(
        "delay margins of a few ms (the tuned one: {:.1} ms with the wheel held)",
        delay_ms(&tuned, Regime::Stick)
    ));
    let pid_noise = noise_gain(&pid, Regime::Slip);
    doc.says(&format!(
        "pass {:.0}–{:.0} times as much of the angle sensor's noise on to δ as the paper's PID",
        noise_gain(&feedforward, Regime::Slip) / pid_noise,
        noise_gain(&tuned, Regime::Slip) / pid_noise
    ));

    // Along the tailwind crossing: the fuzzy PID's loop goes before its joint saturates.
    let tail = case_model(&case("paper-tail")).unwrap();
    let printed = shipped("paper_fuzzy_pid.toml");
    let law = linear_controller(&printed, &tail, Path::new("."), 0.0, 0.0).unwrap();
    let mut c = build_controller(&printed, &tail, Path::new(".")).unwrap();
    let along = along_crossing(
        &tail,
        c.as_mut(),
        &law.pid,
        antisway_experiments::report::ALONG_EVERY,
    )
    .unwrap();
    let lost_at = along.summary.first_active_unstable_s.unwrap();
    assert_eq!(along.summary.first_unstable_joint_free, Some(true));
    let wind_start = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap())
        .unwrap()
        .wind
        .start;
    // The joint's first command at its speed limit, at the analysis's 10 ms resolution (the
    // onset is located to 10 ms, and analysis.md reads both off `--along --every 0.01`).
    let trace = s.run("paper-tail", FUZZY).trace.as_ref().unwrap();
    let max_speed = tail.joint_limits().max_speed;
    let saturated_at = trace
        .iter()
        .find(|p| p.forearm_speed_command.abs() >= max_speed)
        .unwrap()
        .time;
    let saturated_at = (saturated_at / ONSET_RESOLUTION).round() * ONSET_RESOLUTION;
    doc.says(&format!(
        "the paper's fuzzy PID loses its loop at {lost_at:.2} s, {:.2} s after the wind arrives, with its joint still free: the schedule has taken Kd below zero; the joint saturates {:.0} ms later",
        lost_at - wind_start,
        (saturated_at - lost_at) * 1e3
    ));
    assert!(along.onset.unwrap().kd < 0.0);

    // Designed on the linear loop (`antisway tune --method margins`), checked in simulation.
    let d = margin_design();
    let (lo, hi) = span(d.peaks.iter().map(|(_, a, b)| 100.0 * (1.0 - b / a)));
    doc.says(&format!(
        "a PID with Ki raised {:.0}-fold cuts the simulated peak by {lo:.0}–{hi:.0} % in every paper case",
        d.ki / antisway_control::PidGains::PAPER.ki
    ));

    eprintln!("README.md: {} quotes", doc.checked());
    doc.finish();
}

#[test]
fn the_controllers_page_says_what_the_code_finds() {
    let s = study();
    let mut doc = Doc::open("docs/controllers.md");
    let paper = antisway_control::PidGains::PAPER;

    // Sign: ∂δ/∂θ1 with the wheel held (the kinematic b0) and along the static balance.
    let robot = antisway_model::Robot::paper();
    let held = antisway_control::config::kinematic_input_gain(&robot).unwrap();
    let h = 1e-4;
    let offset = |th1: f64| {
        robot
            .static_equilibrium(th1, 0.0, antisway_model::Loads::NONE)
            .unwrap()
            .body_offset
    };
    let balance = (offset(h) - offset(-h)) / (2.0 * h);
    doc.says(&with_minus_signs(&format!(
        "−l1 = {:.0} mm/rad while the wheel sticks",
        held * 1e3
    )));
    doc.says(&with_minus_signs(&format!(
        "{:.0} mm/rad along the static balance",
        balance * 1e3
    )));

    // The bounds of a measurement and of a controller file's values (`antisway_control`).
    use antisway_control::config::{
        BANDWIDTH_MIN, GAIN_MAX, GAIN_MIN, INPUT_GAIN_RANGE, MULTIPLIER_MAX, MULTIPLIER_MIN,
        SCALE_RANGE, TARGET_OFFSET_MAX, TARGET_OFFSET_MIN, TIME_CONSTANT_RANGE,
    };
    use antisway_control::{MAX_MEASURED_OFFSET, MAX_MEASURED_OFFSET_RATE, SAMPLE_PERIOD_RANGE};
    assert_eq!(MAX_MEASURED_OFFSET, 2.0 * antisway_model::MAX_LENGTH);
    assert_eq!(MAX_MEASURED_OFFSET_RATE, 1e4);
    doc.says(&format!(
        "|δ| > {MAX_MEASURED_OFFSET:.0} m, twice the longest link a robot file takes, or |dδ/dt| > 10⁴ m/s — or dt outside {:e} … {} s",
        SAMPLE_PERIOD_RANGE.0, SAMPLE_PERIOD_RANGE.1
    ));
    doc.says(&format!(
        "must be from {:e} to {:e} (every unit",
        SCALE_RANGE.0, SCALE_RANGE.1
    ));
    doc.says(&format!(
        "at least {BANDWIDTH_MIN} rad/s, and `feedforward.observer_bandwidth`"
    ));
    doc.says(&format!(
        "from {:e} to {:e} m/rad in size, either sign (the laws divide by it; the paper robot's is about {})",
        INPUT_GAIN_RANGE.0,
        INPUT_GAIN_RANGE.1,
        with_minus_signs(&format!("{held:.2}"))
    ));
    doc.says(&format!(
        "`pid.kd` within ±{GAIN_MAX:e} in the file's units"
    ));
    doc.says(&format!("multipliers, within ±{MULTIPLIER_MAX:e};"));
    doc.says(&format!(
        "`pid.target_offset` within ±{TARGET_OFFSET_MAX} m"
    ));
    doc.says(&format!(
        "is 0 (the term off) or at least {GAIN_MIN:e} in size, a multiplier 0 or at least {MULTIPLIER_MIN:e}, a target 0 or at least {TARGET_OFFSET_MIN:e} m"
    ));
    doc.says(&format!(
        "0 (no filter) or from {:e} to {} s, `pid.tracking_time` from the sample period to {} s",
        TIME_CONSTANT_RANGE.0, TIME_CONSTANT_RANGE.1, TIME_CONSTANT_RANGE.1
    ));
    let dt = builtin_model("paper-calm").control_period;
    doc.says(&format!(
        "below 1/dt, {:.0} rad/s at {:.0} kHz",
        1.0 / dt,
        1e-3 / dt
    ));

    // Units of the paper's gains.
    let pid_file = shipped("paper_pid.toml");
    doc.says(&format!(
        "Kp = {}, Ki = {}, Kd = {} come without units",
        paper.kp, paper.ki, paper.kd
    ));
    doc.says(&format!(
        "e in mm (`offset_scale = {}`) and read the output as rad/s (`speed_scale = {}`)",
        pid_file.pid.offset_scale, pid_file.pid.speed_scale
    ));
    let cell = |name: &str| {
        (
            s.units(name, "rad/s").peak_offset_mm,
            s.units(name, "deg/s").peak_offset_mm,
            s.units(name, "rad/s").paper_peak_offset_mm.unwrap(),
        )
    };
    let (rad, deg, pap) = cell("paper-calm");
    doc.says(&format!(
        "| simulation, no wind | {rad:.3} mm | {deg:.2} mm | {pap:.2} mm |"
    ));
    let (rad_t, deg_t, pap_t) = cell("paper-tail");
    doc.says(&format!(
        "| simulation, tailwind | {rad_t:.2} mm | {deg_t:.1} mm | {pap_t:.2} mm |"
    ));
    let (below_lo, below_hi) = span([pap / rad, pap_t / rad_t].into_iter());
    let (above_lo, above_hi) = span([deg / pap, deg_t / pap_t].into_iter());
    doc.says(&format!(
        "lands {below_lo:.1}–{below_hi:.1} times below the paper, the deg/s reading {above_lo:.1}–{above_hi:.1} times above it"
    ));
    let log_sum = |rows: [(f64, f64); 2]| rows.iter().map(|(o, p)| (o / p).ln().abs()).sum::<f64>();
    doc.says(&format!(
        "(the report sums |ln(ours/paper)|: {:.2} for rad/s, {:.2} for deg/s)",
        log_sum([(rad, pap), (rad_t, pap_t)]),
        log_sum([(deg, pap), (deg_t, pap_t)])
    ));

    // The PID's derivative filter.
    let tf = antisway_control::config::PidConfig::default().derivative_filter_time;
    doc.says(&format!(
        "first-order filter T_f = {tf} s (Simulink's PID block default N = {:.0} rad/s)",
        1.0 / tf
    ));

    // The paper's fuzzy system, and what its printed tables let the gains do.
    let engine = antisway_fuzzy::paper::fuzzy_pid(antisway_fuzzy::paper::DkdTable::AsPrinted);
    let (e, ec) = (&engine.inputs()[0], &engine.inputs()[1]);
    let out = engine.outputs();
    doc.says(&with_minus_signs(&format!(
        "{} Gaussian sets on e ∈ [{}, {}] mm and ec ∈ [{}, {}] mm/s, {} triangles on ΔKp ∈ ±{}, ΔKi ∈ ±{}, ΔKd ∈ ±{}",
        e.terms.len(),
        e.minimum,
        e.maximum,
        ec.minimum,
        ec.maximum,
        out[0].terms.len(),
        out[0].maximum,
        out[1].maximum,
        out[2].maximum
    )));
    let (lo, hi) = scheduled_gain_range(&engine, [paper.kp, paper.ki, paper.kd]);
    doc.says(&with_minus_signs(&format!(
        "the scheduled gains reach Kp0 + ΔKp = {:.2} and Kd0 + ΔKd = {:.3}: the ΔKd range is {:.0} × Kd0",
        lo[0],
        lo[2],
        out[2].maximum / paper.kd
    )));
    // Where the printed fuzzy PID keeps the swing in hand (the calm cells and the headwind).
    let kept: Vec<&Case> = PAPER_CASES
        .iter()
        .filter(|c| s.peak(c.scenario, FUZZY) < 0.2 * s.peak(c.scenario, "none"))
        .collect();
    let (least, most) = span(
        kept.iter()
            .map(|c| 100.0 * (1.0 - s.peak(c.scenario, FUZZY) / s.peak(c.scenario, PID))),
    );
    assert!(least > 0.0, "the fuzzy PID beats the PID wherever it holds");
    let kept_names: Vec<&str> = kept.iter().map(|c| c.scenario).collect();
    assert_eq!(
        kept_names,
        ["paper-calm", "paper-head", "paper-prototype-calm"],
        "the cells the doc names"
    );
    doc.says(&format!(
        "the fuzzy PID beats the PID by {least:.0}–{most:.0} % (no wind, headwind, the prototype's calm)"
    ));
    let lost = (s.peak("paper-tail", FUZZY) + s.peak("paper-prototype-fans", FUZZY)) / 2.0;
    doc.says(&format!(
        "(peaks of ~{:.0} mm in the tailwind and fan cells)",
        (lost / 100.0).round() * 100.0
    ));

    // How often the printed schedule's gains went negative where it lost the swing ("a few %
    // of the samples"), and the classic ΔKd table's Kd in calm air ("about three quarters").
    let negative_kd = |name: &str, label: &str| {
        let st = s.run(name, label).schedule.unwrap();
        st.negative_kd_samples as f64 / st.samples as f64
    };
    for name in ["paper-tail", "paper-prototype-fans"] {
        let share = negative_kd(name, FUZZY);
        assert!((0.01..0.1).contains(&share), "{name}: {share}");
    }
    doc.says("the gains turn negative (a few % of the samples)");
    for name in ["paper-calm", "paper-prototype-calm"] {
        let quarters = (4.0 * negative_kd(name, CLASSIC)).round();
        assert_eq!(quarters, 3.0, "{name}: {}", negative_kd(name, CLASSIC));
    }
    assert!(PAPER_CASES
        .iter()
        .all(|c| s.peak(c.scenario, CLASSIC) > 0.2 * s.peak(c.scenario, "none")));
    doc.says("Kd0 + ΔKd < 0 in about three quarters of the samples even in calm air, and it diverges in every cell.");
    // Floored at 0: stable everywhere, better than the PID without wind and in the headwind,
    // worse in the tailwind and with the fans.
    doc.says("it still beats the PID without wind and in the headwind, and loses in the tailwind and to the fans");
    assert!(PAPER_CASES
        .iter()
        .all(|c| s.peak(c.scenario, FUZZY_FLOORED) < 0.2 * s.peak(c.scenario, "none")));
    for name in ["paper-calm", "paper-head", "paper-prototype-calm"] {
        assert!(s.peak(name, FUZZY_FLOORED) < s.peak(name, PID), "{name}");
    }
    for name in ["paper-tail", "paper-prototype-fans"] {
        assert!(s.peak(name, FUZZY_FLOORED) > s.peak(name, PID), "{name}");
    }

    // The tabulated schedule (`fuzzy.table_grid`), against the exact engine.
    doc.says(&format!(
        "(the same table a sweep's `fuzzy_surface_grid` makes; N from 2 to {})",
        antisway_control::MAX_GAIN_TABLE_POINTS
    ));
    let table = shipped("paper_fuzzy_pid_table.toml");
    let tabulated = |name: &str| {
        let (exact, tab) = (s.peak(name, FUZZY), simulated_peak(&table, name));
        format!(
            "from {exact:.4} to {tab:.4} mm ({:.2} %)",
            100.0 * (tab / exact - 1.0).abs()
        )
    };
    doc.says(&format!(
        "moves the paper-calm peak of δ {} and the paper-head one {}",
        tabulated("paper-calm"),
        tabulated("paper-head")
    ));

    // "about the same at 21, 41 or 81 nodes": within a tenth of a percentage point of 41's.
    for name in ["paper-calm", "paper-head"] {
        let moved = |cfg: &ControllerConfig| {
            100.0 * (simulated_peak(cfg, name) / s.peak(name, FUZZY) - 1.0).abs()
        };
        let at_41 = moved(&table);
        for n in [21, 81] {
            let mut c = table.clone();
            c.fuzzy.table_grid = Some(n);
            let at_n = moved(&c);
            assert!(
                (at_n - at_41).abs() < 0.1,
                "{name}: {at_n} % at {n} nodes, {at_41} % at 41"
            );
        }
    }

    // Linearised: the fuzzy schedule frozen at its centre and over its input grid.
    let fuzzy = analysed(&shipped("paper_fuzzy_pid.toml"));
    let scan = fuzzy.scan.as_ref().unwrap();
    let floored = analysed(&shipped("paper_fuzzy_pid_nonnegative.toml"));
    let floored_scan = floored.scan.as_ref().unwrap();
    let classic_cfg = shipped("paper_fuzzy_pid_classic_kd.toml");
    let classic_kd = linear_controller(
        &classic_cfg,
        &builtin_model("paper-calm"),
        Path::new("."),
        0.0,
        0.0,
    )
    .unwrap()
    .pid
    .gains
    .kd;
    assert!(analysed(&classic_cfg).loops.iter().all(|l| !l.stable));
    let side = (scan.points as f64).sqrt().round();
    doc.says(&format!(
        "at the schedule's centre the loop is stable (slip phase margin {:.1}°), but with the gains frozen at the {} points of an {side} × {side} grid over (e, ec) the slip loop is unstable at {} of them, filling the upper-right half of the grid; floored at 0, at {}; with the classic ΔKd table the loop is unstable at the centre itself (Kd = {} there)",
        phase_deg(&fuzzy, Regime::Slip),
        scan.points,
        scan.points - scan.slip_stable,
        floored_scan.points - floored_scan.slip_stable,
        with_minus_signs(&format!("{classic_kd:.4}")),
    ));

    // Our feedforward design: its settings and its tables.
    let ff = shipped("feedforward_fuzzy_pid.toml");
    doc.says(&format!(
        "poles at −ω_o (ω_o = {:.0} rad/s)",
        ff.feedforward.observer_bandwidth
    ));
    doc.says(&format!(
        "a slower derivative filter, T_f = {} s instead of {tf} s",
        ff.pid.derivative_filter_time
    ));
    doc.says(&format!(
        "(the sweeps' `BalanceTable`; N from {} to {})",
        antisway_control::BALANCE_TABLE_POINTS.0,
        antisway_control::BALANCE_TABLE_POINTS.1
    ));
    doc.says(&format!(
        "at zero load on {} nodes",
        grouped(antisway_control::DEFAULT_BALANCE_TABLE_POINTS as u64)
    ));
    let ff_table = shipped("feedforward_fuzzy_pid_table.toml");
    let (grid, points) = (
        ff_table.fuzzy.table_grid.unwrap(),
        ff_table.feedforward.table_points.unwrap(),
    );
    doc.says(&format!(
        "(`feedforward_fuzzy_pid_table.toml`: {grid} × {grid} and {points})"
    ));
    doc.says(&format!(
        "| `feedforward-fuzzy-pid` | `feedforward_fuzzy_pid_table.toml` | the same on tables (schedule {grid} × {grid}, inverse statics on {points} pitches), for boards |"
    ));
    let g = table.fuzzy.table_grid.unwrap();
    doc.says(&format!(
        "the paper's fuzzy PID on its schedule tabulated {g} × {g} (`fuzzy.table_grid`), for boards"
    ));
    let on_tables = |name: &str| simulated_peak(&ff_table, name);
    doc.says(&format!(
        "The paper-tail peak of δ moves from {:.5} to {:.5} mm, the prototype-fans one from {:.5} to {:.5} mm",
        s.peak("paper-tail", FEEDFORWARD),
        on_tables("paper-tail"),
        s.peak("paper-prototype-fans", FEEDFORWARD),
        on_tables("paper-prototype-fans")
    ));
    // "65 or 1025 points give the same to four digits".
    for n in [65, 1025] {
        let mut c = ff_table.clone();
        c.feedforward.table_points = Some(n);
        for name in ["paper-tail", "paper-prototype-fans"] {
            assert_eq!(
                format!("{:.4}", simulated_peak(&c, name)),
                format!("{:.4}", on_tables(name)),
                "{n} points on {name}"
            );
        }
    }

    // The settings not shipped, ω_o = 200 rad/s and T_f = 0.01 s: about half the shipped
    // peaks on the ideal sensor, about 1 mm with the noisy one.
    let mut quick = ff.clone();
    quick.feedforward.observer_bandwidth = 200.0;
    quick.pid.derivative_filter_time = 0.01;
    let mut quick_noisy = Vec::new();
    for name in ["paper-tail", "paper-prototype-fans"] {
        let half = simulated_peak(&quick, name) / s.peak(name, FEEDFORWARD);
        assert!(
            (0.4..0.6).contains(&half),
            "{name}: {half} of the shipped peak"
        );
        let model = s
            .rep
            .scenarios
            .model_with(&case(name), noisy_sensor)
            .unwrap();
        let mut k = build_controller(&quick, &model, Path::new(".")).unwrap();
        let r = antisway_sim::try_run(&model, k.as_mut(), false).unwrap();
        quick_noisy.push(r.summary.peak_offset_mm);
    }
    let (quick_lo, quick_hi) = span(quick_noisy.into_iter());
    assert_eq!(format!("{quick_lo:.0}"), format!("{quick_hi:.0}"));

    doc.says(&format!(
        "with ω_o = {:.0} rad/s and T_f = {} s the ideal-sensor peaks were about half of the shipped ones",
        quick.feedforward.observer_bandwidth, quick.pid.derivative_filter_time
    ));
    doc.says(&format!(
        "the schedule's ec (and Kd up to {:.2}) turned the noise into {quick_hi:.0} mm of real offset",
        hi[2]
    ));

    // The noisy sensor of `reproduce`'s check.
    doc.says(&format!(
        "with σβ = {NOISE_STD_DEG}° of angle noise and {:.0} ms latency",
        NOISE_LATENCY_S * 1e3
    ));

    // The ideal-sensor table, and the same cells with the noisy sensor.
    let row = |name: &str, label: &str, noisy: bool| {
        let (floored, ours) = (s.peak(name, FUZZY_FLOORED), s.peak(name, FEEDFORWARD));
        let noisy = if noisy {
            format!(
                "{:.2} / {:.2} / {:.2} mm",
                s.noisy(name, FUZZY_FLOORED).peak_offset_mm,
                s.noisy(name, FEEDFORWARD).peak_offset_mm,
                s.noisy(name, PID).peak_offset_mm
            )
        } else {
            "–".into()
        };
        format!(
            "| {label} | {} mm | {ours:.3} mm | {:.3} | {noisy} |",
            sig3(floored),
            ours / floored
        )
    };
    doc.says(&row("paper-tail", "simulation, tailwind", true));
    doc.says(&row(
        "paper-prototype-calm",
        "prototype-like, no wind",
        false,
    ));
    doc.says(&row("paper-prototype-fans", "prototype-like, fans", true));
    let against_printed = ["paper-tail", "paper-prototype-fans"]
        .iter()
        .map(|n| s.peak(n, FEEDFORWARD) / s.peak(n, FUZZY))
        .fold(0.0, f64::max);
    assert!(against_printed < 0.001, "ratio {against_printed}");
    doc.says("Against the fuzzy PID as printed (which diverges in those wind cells) the ratios are below 0.001.");
    let fans = "paper-prototype-fans";
    assert!(s.noisy(fans, PID).peak_offset_mm < s.noisy(fans, FEEDFORWARD).peak_offset_mm);
    doc.says(&format!(
        "the advantage shrinks from {:.0}× to about {:.0}× once the sensor is not ideal",
        s.peak(fans, FUZZY_FLOORED) / s.peak(fans, FEEDFORWARD),
        s.noisy(fans, FUZZY_FLOORED).peak_offset_mm / s.noisy(fans, FEEDFORWARD).peak_offset_mm
    ));

    // The feedforward design's and the PID's loops, linearised.
    let pid = analysed(&pid_file);
    let feedforward = analysed(&ff);
    doc.says(&format!(
        "its feedback and observer leave {:.1}° of phase and {:.1} / {:.1} ms of delay margin (slipping / held) where the PID has {:.1}° and {:.1} / {:.1} ms",
        phase_deg(&feedforward, Regime::Slip),
        delay_ms(&feedforward, Regime::Slip),
        delay_ms(&feedforward, Regime::Stick),
        phase_deg(&pid, Regime::Slip),
        delay_ms(&pid, Regime::Slip),
        delay_ms(&pid, Regime::Stick),
    ));
    let pid_noise = noise_gain(&pid, Regime::Slip);
    doc.says(&format!(
        "(noise gain {:.3} against {pid_noise:.3};",
        noise_gain(&feedforward, Regime::Slip)
    ));

    // Sensor noise and the floored fuzzy PID in the tailwind.
    let tail = s.run("paper-tail", FUZZY_FLOORED);
    let noisy_tail = s.noisy("paper-tail", FUZZY_FLOORED);
    doc.says(&format!(
        "peak *drops* from {:.2} mm (at {:.2} s, just after the wind stops) to {:.2} mm (at {:.2} s, before the plan moves anything",
        tail.summary.peak_offset_mm,
        tail.summary.peak_time_s,
        noisy_tail.peak_offset_mm,
        noisy_tail.peak_time_s
    ));
    let floored_cfg = shipped("paper_fuzzy_pid_nonnegative.toml");
    let tail_case = case("paper-tail");
    let with_sensor = |noise: f64, latency: f64| {
        let model = s
            .rep
            .scenarios
            .model_with(&tail_case, |sc| {
                sc.sensor.noise_std = noise;
                sc.sensor.latency = latency;
            })
            .unwrap();
        let mut c = build_controller(&floored_cfg, &model, Path::new(".")).unwrap();
        let r = antisway_sim::try_run(&model, c.as_mut(), false).unwrap();
        r.summary.peak_offset_mm
    };
    let sigma = NOISE_STD_DEG.to_radians();
    doc.says(&format!(
        "peaks at {:.2} mm as shipped, {:.2} mm with only `sensor.latency = {NOISE_LATENCY_S}`, {:.2} mm with only `sensor.noise_std = {sigma:.3e}` ({NOISE_STD_DEG}°) and {:.2} mm with both",
        with_sensor(0.0, 0.0),
        with_sensor(0.0, NOISE_LATENCY_S),
        with_sensor(sigma, 0.0),
        with_sensor(sigma, NOISE_LATENCY_S),
    ));
    // `antisway fis eval controllers/paper_fuzzy_pid.fis` at e = 0 and four error rates.
    let fis = antisway_experiments::controllers::load_fuzzy_file(
        &workspace_root().join("controllers/paper_fuzzy_pid.fis"),
    )
    .unwrap();
    let at = |ec: f64| fis.eval(&[0.0, ec]).unwrap().0;
    let rates = [5.0, 10.0, 15.0, -15.0];
    let column = |k: usize, digits: usize| {
        rates
            .iter()
            .map(|&r| format!("{:+.digits$}", at(r)[k]))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let names: Vec<&str> = fis.outputs().iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["dKp", "dKi", "dKd"]);
    doc.says(&format!(
        "gives ΔKp = {} and ΔKd = {}, i.e. Kd0 + ΔKd < 0 already at ec = +5 and Kp0 + ΔKp < 0 from ec ≈ +10 mm/s",
        with_minus_signs(&column(0, 3)),
        with_minus_signs(&column(2, 4))
    ));
    assert!(paper.kd + at(5.0)[2] < 0.0 && paper.kp + at(5.0)[0] > 0.0);
    assert!(paper.kp + at(10.0)[0] < 0.0);
    // The ideal run's θ1 over the half second up to its peak, and δ there.
    let trace = tail.trace.as_ref().unwrap();
    let near = |t: f64| {
        trace
            .iter()
            .min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()))
            .unwrap()
    };
    // run.csv's rows (every 10th sample, 100 Hz): the last one before the peak.
    let peak_at = near((tail.summary.peak_time_s * 100.0).floor() / 100.0);
    doc.says(&with_minus_signs(&format!(
        "θ1 barely moves ({:.1}° → {:.1}° in 0.5 s while δ reaches {:.1} mm; run.csv)",
        near(peak_at.time - 0.5).forearm_pitch.to_degrees(),
        peak_at.forearm_pitch.to_degrees(),
        peak_at.body_offset * 1e3
    )));
    let noisy_model = s
        .rep
        .scenarios
        .model_with(&tail_case, |sc| sc.sensor.noise_std = sigma)
        .unwrap();
    doc.says(&format!(
        "(`measured_offset_m` through the {:.0} ms rate filter) is dominated by the noise and swings across the whole ±{} mm/s domain",
        noisy_model.sensor.rate_filter_time * 1e3,
        ec.maximum
    ));

    // ADRC.
    let adrc = shipped("adrc.toml");
    doc.says(&format!(
        "ESO with poles at −ω_o ({:.0} rad/s), law ω = (ω_c·(δ_target − z1) − z2)/b0 with ω_c = {:.0} rad/s",
        adrc.adrc.observer_bandwidth, adrc.adrc.controller_bandwidth
    ));
    doc.says(&format!(
        "It peaks at {:.3} mm (tailwind) and {:.3} mm (fans) on the ideal sensor and at {:.2} / {:.2} mm with the noisy one",
        s.peak("paper-tail", ADRC),
        s.peak("paper-prototype-fans", ADRC),
        s.noisy("paper-tail", ADRC).peak_offset_mm,
        s.noisy("paper-prototype-fans", ADRC).peak_offset_mm
    ));
    let adrc_loops = analysed(&adrc);
    doc.says(&format!(
        "(delay margin {:.1} ms slipping, {:.1} ms held; noise gain {:.3} against the PID's {pid_noise:.3};",
        delay_ms(&adrc_loops, Regime::Slip),
        delay_ms(&adrc_loops, Regime::Stick),
        noise_gain(&adrc_loops, Regime::Slip)
    ));

    // `antisway tune` (ultimate gain).
    let opts = UltimateGainOptions::default();
    let u = ultimate_gain(&opts).unwrap();
    doc.says(&format!(
        "a P-only loop on `{}` with the plan frozen, released from a {} rad body tilt",
        opts.scenario, opts.initial_tilt
    ));
    // "gains 20–9000 times the paper's": the folds to one significant digit.
    let one_digit = |v: f64| {
        let scale = 10f64.powi(v.log10().floor() as i32);
        format!("{:.0}", (v / scale).round() * scale)
    };
    let (fold_lo, fold_hi) = span([u.kp / paper.kp, u.ki / paper.ki, u.kd / paper.kd].into_iter());
    doc.says(&format!(
        "it finds Ku = {:.2} rad/s per mm, Tu = {:.3} s, so Ziegler–Nichols gives Kp = {:.2}, Ki = {:.0}, Kd = {:.3} — gains {}–{} times the paper's. The paper's Kp = {} sits at 1/{:.0} of Ku",
        u.ku,
        u.tu_s,
        u.kp,
        u.ki,
        u.kd,
        one_digit(fold_lo),
        one_digit(fold_hi),
        paper.kp,
        u.ku / paper.kp
    ));

    // `antisway tune --method margins`, and the design's loops and simulated peaks.
    let d = margin_design();
    let o = MarginDesignOptions::default();
    doc.says(&format!(
        "the operating points t = {} s of `{}`",
        o.times
            .iter()
            .map(|t| t.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        o.scenario
    ));
    doc.says(&format!(
        "[--min-delay-margin-ms {:.0}] [--min-modulus-margin {}]",
        o.min_delay_margin_s * 1e3,
        o.min_modulus_margin
    ));
    doc.says(&format!("{} evaluations,", d.evaluations));
    // Kd to two significant digits (0.00050, 0.000038), the other columns to fixed decimals.
    let two_digits = |v: f64| {
        let decimals = (1 - v.log10().floor() as i32) as usize;
        format!("{v:.decimals$}")
    };
    let design_row =
        |name: &str, (kp, ki, kd): (f64, f64, f64), w: &antisway_experiments::tune::WorstLoop| {
            format!(
                "| {name} | {kp:.3} | {ki:.3} | {} | {:.3} /s | {:.1} ms | {:.3} |",
                two_digits(kd),
                w.decay_rate,
                w.delay_margin_s * 1e3,
                w.modulus_margin
            )
        };
    doc.says(&design_row(
        "the paper's PID",
        (paper.kp, paper.ki, paper.kd),
        &d.start,
    ));
    doc.says(&design_row(
        "margin design",
        (d.kp, d.ki, d.kd),
        &d.designed,
    ));
    let file = controller_file("sweeps/tuned/margin_pid.toml");
    assert_eq!(
        (file.pid.kp, file.pid.ki, file.pid.kd),
        (d.kp, d.ki, d.kd),
        "sweeps/tuned/margin_pid.toml is what `tune --method margins` writes now"
    );
    let slowest = |a: &ControllerAnalysis, regime: Regime| {
        let p = loop_of(a, regime).poles[0];
        (
            p,
            -p.magnitude.ln() / builtin_model("paper-calm").control_period,
        )
    };
    let (p_slip, rate_slip) = slowest(&pid, Regime::Slip);
    let (p_stick, rate_stick) = slowest(&pid, Regime::Stick);
    assert!(p_slip.z_im == 0.0 && p_stick.z_im == 0.0, "a real pole");
    assert_eq!(format!("{rate_slip:.2}"), format!("{rate_stick:.2}"));
    doc.says(&format!(
        "The slowest mode of the paper's PID is a real pole at {rate_slip:.2} /s in both regimes — its integral action, a {:.0} s time constant",
        1.0 / rate_slip
    ));
    let design = analysed(&d.config);
    let slip = loop_of(&design, Regime::Slip);
    let integral = slip
        .poles
        .iter()
        .find(|p| p.z_im == 0.0)
        .map(|p| -p.magnitude.ln() / builtin_model("paper-calm").control_period)
        .unwrap();
    let (swing, swing_rate) = slowest(&design, Regime::Slip);
    doc.says(&format!(
        "The design raises Ki {:.0}-fold, which moves that pole to {integral:.1} /s",
        d.ki / paper.ki
    ));
    doc.says(&format!(
        "its slowest mode is then the closed-loop swing ({:.2} Hz, ζ {:.3}, {swing_rate:.2} /s at t = 0)",
        swing.frequency_hz, swing.damping_ratio
    ));
    let peaks: Vec<String> = d
        .peaks
        .iter()
        .zip(["calm", "tailwind", "headwind", "prototype-calm", "fans"])
        .map(|((_, a, b), name)| format!("{name} {a:.4} → {b:.4}"))
        .collect();
    let (cut_lo, cut_hi) = span(d.peaks.iter().map(|(_, a, b)| 100.0 * (b / a - 1.0)));
    // (Listed from the least cut to the largest.)
    doc.says(&format!(
        "Simulated peak |δ|, paper's PID → margin design: {} mm, {}, {}, {}, {} mm ({} to {} %)",
        peaks[0],
        peaks[1],
        peaks[2],
        peaks[3],
        peaks[4],
        with_minus_signs(&format!("{cut_hi:.0}")),
        with_minus_signs(&format!("{cut_lo:.0}"))
    ));
    doc.says(&format!(
        "slip {:.1}° / {:.1} ms, stick {:.1}° / {:.1} ms, and it needs a swing damping ratio above {:.3} (the paper's PID {:.3})",
        phase_deg(&design, Regime::Slip),
        delay_ms(&design, Regime::Slip),
        phase_deg(&design, Regime::Stick),
        delay_ms(&design, Regime::Stick),
        design.damping_boundary.unwrap(),
        pid.damping_boundary.unwrap()
    ));
    let plant = builtin_model("paper-calm")
        .linearize(Regime::Slip, 0.0)
        .unwrap();
    let zeta = plant.swing_damping / (2.0 * (plant.swing_stiffness * plant.swing_inertia).sqrt());
    doc.says(&format!("is not the swing (it is damped, ζ {zeta:.2})"));

    eprintln!("docs/controllers.md: {} quotes", doc.checked());
    doc.finish();
}
