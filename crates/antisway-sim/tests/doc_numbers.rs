//! Guards the numbers docs/model.md and docs/simulator.md print: each is computed here with
//! the workspace's library (antisway-model's statics, antisway-sim's runs and calibration)
//! or read from the shipped files (robots/paper.toml, the built-in scenarios, the
//! controller files), formatted at the doc's precision, and looked for in the doc
//! (`antisway_testkit::Doc`). A result that moves makes this test name the stale quote.
//!
//! Out of reach here, and so not checked: the MuJoCo engine's columns (Python tools),
//! timings and instruction counts (docs/performance.md), the linear analysis' ζ (the
//! antisway-analysis crate), and the tolerances and case counts other tests assert.

mod common;
#[path = "common/compare_row.rs"]
mod compare_row;
use compare_row::compare_row;

use antisway_control::config::build_for_robot;
use antisway_control::{Controller, ControllerConfig, ControllerKind, PidGains};
use antisway_model::{paper, JointMotion, Loads, Robot};
use antisway_sim::calibrate::{self, HoldStill};
use antisway_sim::scenario::{self as sc, WindSide};
use antisway_sim::{run, run_crossing, CrossingSummary, Model, Scenario, Summary};
use antisway_testkit::{power_of_ten, with_minus_signs, workspace_root, Doc};

/// A shipped file's text (path from the workspace root).
fn shipped(path: &str) -> String {
    let full = workspace_root().join(path);
    std::fs::read_to_string(&full).unwrap_or_else(|e| panic!("{}: {e}", full.display()))
}

/// The paper's robot as the shipped robot file describes it (Table 1).
fn paper_robot() -> Robot {
    Robot::from_toml_str(&shipped("robots/paper.toml")).expect("robots/paper.toml is valid")
}

/// A built-in scenario, through the sim crate's scenario API.
fn scenario(name: &str) -> Scenario {
    let text = antisway_sim::builtin::scenario_text(name)
        .unwrap_or_else(|| panic!("{name} is a built-in scenario"));
    Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `x` at `decimals`, a value that rounds to zero written without its sign (as the
/// summaries the doc's tables were read from print it).
fn fixed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    match s.strip_prefix('-') {
        Some(unsigned) if unsigned.chars().all(|c| c == '0' || c == '.') => unsigned.to_string(),
        _ => s,
    }
}

/// A controller as `antisway simulate --controller` builds it: a kind with its defaults, or
/// a controller file (none of the files named here reads a fuzzy rule file).
enum Law<'a> {
    Kind(ControllerKind),
    File(&'a str),
}

fn controller(law: &Law, model: &Model) -> Box<dyn Controller + Send> {
    match law {
        Law::Kind(ControllerKind::None) => Box::new(HoldStill),
        Law::Kind(kind) => common::controller(*kind, model).expect("the kind builds"),
        Law::File(path) => {
            let config: ControllerConfig =
                toml::from_str(&shipped(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
            assert!(config.fuzzy.file.is_none(), "{path} reads no rule file");
            build_for_robot(
                &config,
                model.joint_limits(),
                model.control_period,
                &model.robot,
                0.0,
                None,
            )
            .unwrap_or_else(|e| panic!("{path}: {e}"))
        }
    }
}

/// One crossing of the rear arm (a single-phase run) of `s` under `law`.
fn single(s: &Scenario, law: &Law) -> Summary {
    let model = s.build().expect("the scenario builds");
    let mut c = controller(law, &model);
    run(&model, &mut *c, false).summary
}

/// The whole crossing of `s` (both arms) under `law`, with the trace when `record`.
fn crossing(
    s: &Scenario,
    law: &Law,
    record: bool,
) -> (CrossingSummary, Vec<antisway_sim::CrossingSample>) {
    let c = s.build_crossing().expect("the crossing builds");
    let mut ctl = controller(law, &c.rear_phase);
    let r = run_crossing(&c, &mut *ctl, record).expect("the crossing runs");
    (r.summary, r.trace.unwrap_or_default())
}

/// A doc's markdown table row that starts with `start`, split into its cells (trimmed),
/// for rows whose other columns (MuJoCo's) come from elsewhere: the quote is then built
/// from this test's cells and the doc's own ones. Empty if no row starts so (the quote
/// then fails and shows what the doc has).
fn row_cells(doc_text: &str, start: &str) -> Vec<String> {
    doc_text
        .lines()
        .find(|l| l.starts_with(start))
        .map(|l| {
            l.trim()
                .trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// The row of `cells`, with `ours` put in at the given columns; a row the doc lacks is a
/// quote naming `start` (which the doc then does not hold).
fn row_with(start: &str, cells: &[String], ours: &[(usize, String)]) -> String {
    if cells.is_empty() {
        return format!("{start} (a table row)");
    }
    let mut c = cells.to_vec();
    for (i, v) in ours {
        if let Some(cell) = c.get_mut(*i) {
            *cell = v.clone();
        }
    }
    format!("| {} |", c.join(" | "))
}

// ---------------------------------------------------------------------------------------
// docs/model.md: the statics of the paper's robot (antisway-model).
// ---------------------------------------------------------------------------------------

#[test]
fn model_md_says_what_the_statics_compute() {
    let mut doc = Doc::open("docs/model.md");
    let r = paper_robot();
    assert_eq!(r, Robot::paper(), "robots/paper.toml is Table 1");
    let deg = f64::to_radians;

    // The coefficient table (computed column {:.6}, the paper's at its own decimals).
    let c = paper::coefficients(&r);
    let printed = |i: usize| format!("{:.*}", c[i].printed_decimals as usize, paper::PRINTED[i]);
    for i in (0..4).chain(7..13) {
        doc.says(&format!(
            "| {} | {} | {:.6} | {} |",
            c[i].role,
            c[i].formula,
            c[i].value,
            printed(i)
        ));
    }
    let lengths: Vec<String> = (4..7)
        .map(|i| format!("{:.*}", c[i].printed_decimals as usize, c[i].value))
        .collect();
    let lengths_printed: Vec<String> = (4..7).map(printed).collect();
    doc.says(&format!(
        "| Eq. 10: lengths | l3, l5, l6 | {} | {} |",
        lengths.join(", "),
        lengths_printed.join(", ")
    ));
    doc.says(&format!(
        "| Eq. 11: leading factor | {} | {:.6} | 10/{:.0} |",
        c[13].formula,
        c[13].value,
        10.0 / paper::PRINTED[13]
    ));
    // The paper's 122.834 summed from its own rounded terms.
    doc.says(&format!(
        "({}·{} + {}·{} + {} = {:.4})",
        paper::PRINTED[0],
        paper::PRINTED[6],
        paper::PRINTED[1],
        paper::PRINTED[6],
        paper::PRINTED[3],
        paper::PRINTED[0] * paper::PRINTED[6]
            + paper::PRINTED[1] * paper::PRINTED[6]
            + paper::PRINTED[3]
    ));
    doc.says(&format!(
        "1/(m1 g) = 10/{:.0}",
        10.0 * r.box_mass * r.gravity
    ));
    doc.says(&format!(
        "Eq. 10's {:.3} = m2·g·l7",
        r.forearm_mass * r.gravity * r.forearm_centroid_from_line
    ));
    doc.says(&format!(
        "Eq. 10's {} = m5·g = {}·{}",
        r.rear_wheel_mass * r.gravity,
        r.rear_wheel_mass,
        r.gravity
    ));

    // Correction 5: a headwind's balance needs θ1 < 0, where the unsigned arccos is wrong.
    let theta1_star = |t5: f64, wind: f64| {
        r.forearm_pitch_for_zero_offset(deg(t5), Loads::wind(wind), 0.0)
            .expect("θ1* exists")
            .to_degrees()
    };
    doc.says(&with_minus_signs(&format!(
        "(θ1* = {:.3}° for F_w = -10 N at θ5 = 0, table below)",
        theta1_star(0.0, -10.0)
    )));
    let offset = |t1: f64, t5: f64, wind: f64, friction: f64| {
        r.static_equilibrium(
            deg(t1),
            deg(t5),
            Loads {
                wind_force: wind,
                friction_torque: friction,
                ..Loads::NONE
            },
        )
        .expect("a rest pose")
        .body_offset
            * 1e3
    };
    let exact = paper::Eq11Constants::from_robot(&r);
    let unsigned = |t1: f64| {
        paper::eq11_offset(&exact, false, deg(t1), 0.0, 0.0, 0.0).expect("Eq. 11 evaluates") * 1e3
    };
    let printed_eq11 = |t1: f64| {
        paper::printed_eq11_offset(deg(t1), 0.0, 0.0, 0.0).expect("Eq. 11 evaluates") * 1e3
    };
    doc.says(&with_minus_signs(&format!(
        "Effect at θ1 = -10°, θ5 = 0: model δ = {:.3} mm, Eq. 11 with the unsigned arccos \
         (exact constants) {:.3} mm",
        offset(-10.0, 0.0, 0.0, 0.0),
        unsigned(-10.0)
    )));
    // Correction 6: the printed constants' rounding.
    doc.says(&format!(
        "Eq. 11 gives δ = {:.3} mm at the symmetric pose, where the model gives {:.3} mm",
        printed_eq11(0.0),
        offset(0.0, 0.0, 0.0, 0.0).abs()
    ));
    doc.says(&with_minus_signs(&format!(
        "at θ1 = 10° the rounding costs {:.1} mm ({:.3} vs {:.3} mm,",
        (printed_eq11(10.0) - offset(10.0, 0.0, 0.0, 0.0)).abs(),
        printed_eq11(10.0),
        offset(10.0, 0.0, 0.0, 0.0)
    )));

    // The two sweeps, row by row (θ5 printed as `antisway statics --rear-sweep` prints it).
    let winds = [-10.0, 0.0, 10.0];
    let mut largest_star = f64::MIN;
    for t5 in (0..=40).step_by(5).map(f64::from) {
        let d: Vec<String> = winds
            .iter()
            .map(|&w| format!("{:.2}", offset(0.0, t5, w, 0.0)))
            .collect();
        doc.says(&format!("| {t5} | {} |", d.join(" | ")));
        let s: Vec<String> = winds
            .iter()
            .map(|&w| {
                let t = theta1_star(t5, w);
                largest_star = largest_star.max(t);
                format!("{t:.3}")
            })
            .collect();
        doc.says(&format!("| {t5} | {} |", s.join(" | ")));
    }
    let rate = r
        .zero_offset_solution(0.0, Loads::NONE, 0.0)
        .expect("θ1* at the symmetric pose")
        .d_forearm_d_rear;
    doc.says(&format!(
        "(dθ1*/dθ5 ≈ {rate:.2}), so the feedforward rate is about {rate:.1}·θ̇5"
    ));
    doc.says(&format!(
        "the θ1* that balances it in ±10 N ({largest_star:.1}° at most)"
    ));
    doc.says(&with_minus_signs(&format!(
        "θ1, θ5 ∈ [{:.0}°, {:.0}°] for the paper's robot",
        r.forearm_pitch_min.to_degrees(),
        r.forearm_pitch_max.to_degrees()
    )));
    assert_eq!(
        (r.forearm_pitch_min, r.forearm_pitch_max),
        (r.rear_pitch_min, r.rear_pitch_max),
        "the doc gives one range for both joints"
    );
    doc.says(&format!(
        "not in the paper (assumed ±{:.0}°)",
        r.forearm_pitch_max.to_degrees()
    ));
    assert_eq!(
        r.forearm_pitch_min, -r.forearm_pitch_max,
        "a symmetric range"
    );

    // Static stiffness and the 10 N wind.
    let rest = r.static_equilibrium(0.0, 0.0, Loads::NONE).unwrap();
    let leaning = r.static_equilibrium(0.0, deg(20.0), Loads::NONE).unwrap();
    doc.says(&format!(
        "**dτ/dδ = {:.4} N·m/mm** (−dτ/dφ = {:.2} N·m/rad); at θ5 = 20° it is {:.4} N·m/mm",
        rest.offset_stiffness * 1e-3,
        rest.tilt_stiffness,
        leaning.offset_stiffness * 1e-3
    ));
    let tailwind = Loads::wind(10.0);
    let windy = r.static_equilibrium(0.0, 0.0, tailwind).unwrap();
    doc.says(&with_minus_signs(&format!(
        "**δ = {:.3} mm** (φ = {:.3}°)",
        windy.body_offset * 1e3,
        windy.geometry.body_tilt.to_degrees()
    )));
    let cancel = r.zero_offset_solution(0.0, tailwind, 0.0).unwrap();
    doc.says(&format!(
        "**θ1* = {:.3}°**, with dθ1*/dF_w = {:.3} °/N",
        cancel.forearm_pitch.to_degrees(),
        cancel.d_forearm_d_wind.to_degrees()
    ));
    doc.says(&format!(
        "Eq. 12 gives {:.2} N for V = 10 m/s on A = {} m²",
        antisway_model::wind_force(antisway_model::PAPER_AIR_DENSITY, r.box_wind_area, 10.0),
        r.box_wind_area
    ));
    doc.says(&format!("(≈ {:.0} mm per 10 N)", windy.body_offset * 1e3));
    doc.says(&format!(
        "Friction: at θ1 = 0, θ5 = 11°, δ = {:.3} mm without friction, {:.3} mm with M_f = +1 \
         N·m, {:.3} mm with −1 N·m",
        offset(0.0, 11.0, 0.0, 0.0),
        offset(0.0, 11.0, 0.0, 1.0),
        offset(0.0, 11.0, 0.0, -1.0)
    ));
    let j = r.swing_inertia(&JointMotion::default());
    doc.says(&format!(
        "J = {j:.3} kg·m², f = √(k_φ/J)/2π = {:.3} Hz",
        (rest.tilt_stiffness / j).sqrt() / (2.0 * std::f64::consts::PI)
    ));
    // The paper's peak increases under wind (its numbers, as the simulator holds them).
    doc.says(&format!(
        "(+{:.1} mm in simulation, +{:.1} mm on the prototype",
        calibrate::PAPER_TAIL_MM - calibrate::PAPER_CALM_MM,
        calibrate::PROTOTYPE_FANS_MM - calibrate::PROTOTYPE_CALM_MM
    ));

    // Values the symbol table names.
    doc.says(&format!(
        "box area facing the wind ({} m², section 5.3)",
        r.box_wind_area
    ));
    doc.says(&format!(
        "`PAPER_AIR_DENSITY` ({})",
        antisway_model::PAPER_AIR_DENSITY
    ));
    doc.says(&format!(
        "PID gains (paper: {}, {}, {})",
        PidGains::PAPER.kp,
        PidGains::PAPER.ki,
        PidGains::PAPER.kd
    ));
    doc.says(&format!(
        "g = {} m/s² for the paper's robot (its coefficients use {}); robot files default to {}",
        r.gravity,
        antisway_model::PAPER_GRAVITY,
        antisway_model::STANDARD_GRAVITY
    ));
    // The robot file's ranges (the crate exports these bounds; the floors of mass and
    // gravity are private to it).
    doc.says(&format!(
        "{} t] and [{} µm, {} m]",
        antisway_model::MAX_MASS * 1e-3,
        antisway_model::MIN_LENGTH * 1e6,
        antisway_model::MAX_LENGTH
    ));
    doc.says(&format!(", {}] m/s²", antisway_model::MAX_GRAVITY));
    doc.finish();
}

// ---------------------------------------------------------------------------------------
// docs/simulator.md: the scenarios, the calibration, the runs.
// ---------------------------------------------------------------------------------------

/// The five calibrated scenarios, in `calibrate`'s order.
const CALIBRATED: [&str; 5] = [
    "paper-calm",
    "paper-tail",
    "paper-head",
    "paper-prototype-calm",
    "paper-prototype-fans",
];

#[test]
fn simulator_md_says_what_the_calibration_gives() {
    let mut doc = Doc::open("docs/simulator.md");
    let [calm, tail, head, proto, fans] = CALIBRATED.map(scenario);
    // The ζ the files were fitted with, from their own record of the command.
    let command = calm.calibration["command"].as_str().expect("a command");
    let zeta: f64 = command
        .rsplit("--zeta ")
        .next()
        .and_then(|z| z.parse().ok())
        .expect("the command names its ζ");
    doc.says(&format!("[--zeta {zeta}]"));
    doc.says(&format!(
        "`calibrate` sets c = 2ζ√(kJ) at the symmetric pose, ζ = {zeta} by default"
    ));
    // The fit itself (a fixed point of the shipped files, so it runs each case about once);
    // its residuals are the five uncontrolled runs of the fitted scenarios.
    let mut fitted = [&calm, &tail, &head, &proto, &fans].map(Scenario::clone);
    let report = calibrate::calibrate(&mut fitted, zeta).expect("the fit runs");
    for (f, s) in fitted.iter().zip(CALIBRATED.map(scenario)) {
        assert_eq!(f.plan, s.plan, "{}: the file holds the fit", s.name);
        assert_eq!(f.wind, s.wind, "{}: the file holds the fit", s.name);
        assert_eq!(f.swing, s.swing, "{}: the file holds the fit", s.name);
    }

    // The table of calibrated values, from the files.
    let model = calm.build().unwrap();
    let (k, j) = model.swing_stiffness_and_inertia();
    doc.says(&format!(
        "| all | `swing.damping` | {:.6} N·m·s/rad | 2ζ√(kJ), ζ = {zeta}, k = {k:.2} N·m/rad, J \
         = {j:.3} kg·m² (swing mode {:.3} Hz) |",
        calm.swing.damping,
        (k / j).sqrt() / (2.0 * std::f64::consts::PI)
    ));
    assert!(
        (calm.swing.damping - 2.0 * zeta * (k * j).sqrt()).abs() < 1e-9,
        "the damping is 2ζ√(kJ)"
    );
    assert_eq!(calm.friction.static_torque, calm.friction.kinetic_torque);
    doc.says(&format!(
        "| all | `friction.static_torque` = `kinetic_torque` | {:.1} N·m (fixed, not fitted) |",
        calm.friction.static_torque
    ));
    let inertia = |x: Option<f64>| x.expect("the scenario sets the link inertias");
    doc.says(&format!(
        "| all | link inertias | box {}, forearm {}, rear arm {} kg·m² |",
        inertia(calm.robot.box_inertia),
        inertia(calm.robot.forearm_inertia),
        inertia(calm.robot.rear_arm_inertia)
    ));
    let amp = calm.plan.rear_pitch_peak;
    doc.says(&format!(
        "| simulation | `plan.rear_pitch_peak` | {amp:.6} rad ({:.3}°) | calm peak {} mm |",
        amp.to_degrees(),
        calibrate::PAPER_CALM_MM
    ));
    let depth = model.box_depth();
    let hab = tail.wind.height_above_box;
    let wind_force = tail.wind.force.expect("paper-tail gives a force");
    let want = 0.5 * (calibrate::PAPER_TAIL_MM - calibrate::PAPER_HEAD_MM);
    doc.says(&format!(
        "| simulation | `wind.height_above_box` | {hab:.6} m: {wind_force} N acting {:.3} m below \
         the line (effective factor {:.3} at the box centre) | mean of tail/head effect, \
         ±{want:.3} mm |",
        depth - hab,
        (depth - hab) / depth
    ));
    let pamp = proto.plan.rear_pitch_peak;
    doc.says(&format!(
        "| prototype | `plan.rear_pitch_peak` | {pamp:.6} rad ({:.3}°) | calm peak {} mm, \
         friction {} N·m with log-σ {} along-line variation (seed {}) |",
        pamp.to_degrees(),
        calibrate::PROTOTYPE_CALM_MM,
        proto.friction.static_torque,
        proto.friction.variation,
        proto.seed
    ));
    let fans_force = antisway_model::wind_force(
        fans.wind.air_density,
        fans.wind.area,
        fans.wind.speed.expect("the fans give a speed"),
    );
    let phab = fans.wind.height_above_box;
    doc.says(&format!(
        "| prototype | `wind.height_above_box` | {phab:.6} m: the fans' {fans_force:.2} N acting \
         {:.3} m below the line (factor {:.3}) | fans peak {:.2} mm (fan field ±{} s around {} s, \
         {} % Dryden turbulence) |",
        depth - phab,
        (depth - phab) / depth,
        calibrate::PROTOTYPE_FANS_MM,
        fans.wind.fan_half_width,
        fans.wind.fan_centre,
        fans.wind.turbulence_intensity * 100.0
    ));

    // The residual table (and the files' own record of it).
    for r in &report.residuals {
        doc.says(&format!(
            "| {} | {:.2} mm | {:.4} mm | {:+.3} % |",
            r.scenario, r.target_mm, r.achieved_mm, r.residual_percent
        ));
    }
    let residual = |name: &str| {
        report
            .residuals
            .iter()
            .find(|r| r.scenario == name)
            .expect("a residual per scenario")
            .residual_percent
    };
    doc.says(&format!(
        "with one point of action the two residuals are {:+.2} % and {:+.2} %",
        residual("paper-tail"),
        residual("paper-head")
    ));

    // Findings. The degeneracy, as the fit prints it ("0 N·m → 10.05°; …").
    let line = report
        .notes
        .iter()
        .find(|n| n.starts_with("θ5 amplitude vs."))
        .expect("the fit shows the degeneracy");
    let pairs: Vec<(String, String)> = line
        .split(':')
        .nth(1)
        .unwrap()
        .split(';')
        .filter_map(|p| {
            let (f, a) = p.split_once(" N·m → ")?;
            Some((f.trim().to_string(), a.trim().to_string()))
        })
        .collect();
    assert_eq!(pairs.len(), 5, "{line}");
    let later: Vec<String> = pairs[1..]
        .iter()
        .map(|(f, a)| format!("{f} → {a}"))
        .collect();
    doc.says(&format!(
        "the same {} mm comes from {} N·m → {}, {} (printed by",
        calibrate::PAPER_CALM_MM,
        pairs[0].0,
        pairs[0].1,
        later.join(", ")
    ));
    let robot = model.robot.clone();
    let f_max = calm.friction.static_torque / robot.line_radius;
    // The paper gives the prototype's weight (43 kg, section 5.3), not Table 1's sum.
    let prototype_mass = 43.0;
    doc.says(&format!(
        "(f_max = {f_max} N on r = {} m, μ ≈ {:.2} for Table 1's {:.1} kg robot, {:.2} for the \
         prototype's stated {prototype_mass} kg)",
        robot.line_radius,
        f_max / (robot.total_mass() * robot.gravity),
        robot.total_mass(),
        f_max / (prototype_mass * robot.gravity),
    ));
    let per_mm = k / (depth * 1e3);
    doc.says(&format!(
        "a residual offset of about τ_static / stiffness ≈ {:.0} mm",
        calm.friction.static_torque / per_mm
    ));
    doc.says(&format!(
        "**Stiffness** {per_mm:.4} N·m per mm of δ at the symmetric pose"
    ));
    // The static balance at the calm peak's θ5, friction at its limit (as the fit does).
    let shift = |f: f64| {
        robot
            .static_equilibrium(
                0.0,
                amp,
                Loads {
                    wind_force: f,
                    friction_torque: -calm.friction.static_torque,
                    ..Loads::NONE
                },
            )
            .expect("a rest pose")
            .body_offset
    };
    let static_shift = (shift(wind_force) - shift(0.0)) * 1e3;
    doc.says(&format!(
        "moves δ by {static_shift:.2} mm for {wind_force} N at the box centre ({depth:.3} m below \
         the line): {:.1}× the paper's ±{want:.1} mm. The calibrated point of action is {:.3} m \
         below the line (an effective force factor of {:.3} at the box centre)",
        static_shift / want,
        depth - hab,
        (depth - hab) / depth
    ));
    doc.says(&format!(
        "The prototype's fans act more ({:.3} m below the line, factor {:.3})",
        depth - phab,
        (depth - phab) / depth
    ));
    let mut frictionless = proto.clone();
    frictionless.plan.rear_pitch_peak = amp;
    frictionless.friction.static_torque = 0.0;
    frictionless.friction.kinetic_torque = 0.0;
    doc.says(&format!(
        "no friction at all gives {:.2} mm < {} mm. So its θ5 amplitude is fitted ({:.2}°)",
        single(&frictionless, &Law::Kind(ControllerKind::None)).peak_offset_mm,
        calibrate::PROTOTYPE_CALM_MM,
        pamp.to_degrees()
    ));
    doc.says(&format!(
        "Its friction variation (log-σ {}, {} cm correlation, {} cm/s)",
        proto.friction.variation,
        proto.friction.variation_length * 100.0,
        proto.friction.wheel_speed * 100.0
    ));

    // Scenario values the model section quotes.
    let p = &calm.plan;
    doc.says(&format!(
        "θ5 rises from 0 to `plan.rear_pitch_peak` between {} s and {} s and returns by {} s \
         (Fig. 10) and is held to the end ({} s)",
        p.rise_start, p.rise_end, p.return_end, calm.duration
    ));
    doc.says(&format!(
        "(peak ≈ calm peak instead of {:.2} mm)",
        calibrate::PAPER_HEAD_MM
    ));
    doc.says(&format!(
        "{} m/s on {} m² at {} kg/m³ gives {fans_force:.2} N",
        fans.wind.speed.unwrap(),
        fans.wind.area,
        fans.wind.air_density
    ));
    doc.finish();
}

#[test]
fn simulator_md_says_what_the_single_crossings_give() {
    let mut doc = Doc::open("docs/simulator.md");
    let text = shipped("docs/simulator.md");
    let none = Law::Kind(ControllerKind::None);
    let pid = Law::Kind(ControllerKind::Pid);
    let fuzzy = Law::Kind(ControllerKind::FuzzyPid);
    let feedforward = Law::Kind(ControllerKind::FeedforwardFuzzyPid);
    let adrc = Law::Kind(ControllerKind::Adrc);
    let margin = Law::File("sweeps/tuned/margin_pid.toml");
    let (calm, tail, head) = (
        scenario("paper-calm"),
        scenario("paper-tail"),
        scenario("paper-head"),
    );

    // `antisway simulate paper-tail --controller none --controller pid …`: one crossing,
    // six laws. These runs also give the MuJoCo tables' antisway columns below.
    let tail_runs: Vec<(&str, Summary)> = [
        ("none", &none),
        ("pid", &pid),
        ("fuzzy-pid", &fuzzy),
        ("margin_pid", &margin),
        ("feedforward-fuzzy-pid", &feedforward),
        ("adrc", &adrc),
    ]
    .into_iter()
    .map(|(label, law)| (label, single(&tail, law)))
    .collect();
    for (label, s) in &tail_runs {
        doc.says(&compare_row(label, s));
    }
    let tail_of = |label: &str| &tail_runs.iter().find(|(l, _)| *l == label).unwrap().1;

    // The MuJoCo replay table: antisway's peak and final δ (MuJoCo's columns are the
    // Python tool's, taken from the doc's row as they are).
    let replay = |doc: &mut Doc, start: &str, s: &Summary| {
        let cells = row_cells(&text, start);
        let theirs = cells
            .get(6)
            .and_then(|c| c.split(" / ").nth(1))
            .unwrap_or("")
            .to_string();
        doc.says(&row_with(
            start,
            &cells,
            &[
                (2, format!("{:.3}", s.peak_offset_mm)),
                (
                    6,
                    with_minus_signs(&format!("{:.3} / {theirs}", s.final_offset_mm)),
                ),
            ],
        ));
    };
    let calm_none = single(&calm, &none);
    let exported = format!(
        "{} s (exported)",
        antisway_sim::mjcf::FRICTION_TIME_CONSTANT
    );
    for friction_time in ["0.02 s", "0.005 s", exported.as_str()] {
        replay(
            &mut doc,
            &format!("| paper-calm, none | {friction_time}"),
            &calm_none,
        );
    }
    replay(&mut doc, "| paper-tail, none (", tail_of("none"));
    let head_none = single(&head, &none);
    replay(&mut doc, "| paper-head, none (", &head_none);
    replay(&mut doc, "| paper-calm, paper's PID", &single(&calm, &pid));
    replay(
        &mut doc,
        "| paper-calm, feedforward fuzzy PID",
        &single(&calm, &feedforward),
    );
    replay(&mut doc, "| paper-tail, paper's PID", tail_of("pid"));
    replay(
        &mut doc,
        "| paper-tail, paper's fuzzy PID",
        tail_of("fuzzy-pid"),
    );
    let mut proto = scenario("paper-prototype-calm");
    replay(
        &mut doc,
        "| paper-prototype-calm, none",
        &single(&proto, &none),
    );
    proto.friction.variation = 0.0;
    replay(
        &mut doc,
        "| the same with `--set friction.variation=0`",
        &single(&proto, &none),
    );
    let mut fans = scenario("paper-prototype-fans");
    fans.friction.variation = 0.0;
    replay(
        &mut doc,
        "| paper-prototype-fans, `--set friction.variation=0`",
        &single(&fans, &none),
    );
    // The export's friction time constant against its own time step.
    let xml = antisway_sim::mjcf::mjcf(&calm.build().unwrap(), "paper-calm");
    let timestep: f64 = xml
        .split("timestep=\"")
        .nth(1)
        .and_then(|t| t.split('"').next())
        .and_then(|t| t.parse().ok())
        .expect("the export states its time step");
    let steps = (antisway_sim::mjcf::FRICTION_TIME_CONSTANT / timestep).round() as usize;
    let words = [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight",
    ];
    doc.says(&format!(
        "the export sets {} ms ({} of its {} ms steps)",
        antisway_sim::mjcf::FRICTION_TIME_CONSTANT * 1e3,
        words[steps],
        timestep * 1e3
    ));
    doc.says(&format!(
        "(the fans' {:.2} N profile)",
        antisway_model::wind_force(
            fans.wind.air_density,
            fans.wind.area,
            fans.wind.speed.unwrap()
        )
    ));
    doc.says(&format!(
        "of {:.2}, {:.2} and {:.2} mm: no wind, tailwind, headwind",
        calm_none.peak_offset_mm,
        tail_of("none").peak_offset_mm,
        head_none.peak_offset_mm
    ));
    doc.says(&format!(
        "throws θ1 to its stop and the box {:.0} mm out",
        tail_of("fuzzy-pid").peak_offset_mm
    ));

    // The closed loops around MuJoCo: antisway's peak and std δ of paper-tail under the
    // controller files.
    let closed = |doc: &mut Doc, start: &str, s: &Summary| {
        let cells = row_cells(&text, start);
        doc.says(&row_with(
            start,
            &cells,
            &[
                (1, format!("{:.3}", s.peak_offset_mm)),
                (3, format!("{:.4}", s.std_offset_mm)),
            ],
        ));
    };
    for file in [
        "controllers/paper_pid.toml",
        "controllers/feedforward_fuzzy_pid.toml",
        "controllers/adrc.toml",
        "controllers/paper_fuzzy_pid.toml",
    ] {
        // The diverging law's row says so.
        let tag = if file.contains("fuzzy_pid.toml") && !file.contains("feedforward") {
            " (diverges)"
        } else {
            ""
        };
        closed(
            &mut doc,
            &format!("| `{file}`{tag} |"),
            &single(&tail, &Law::File(file)),
        );
    }
    closed(
        &mut doc,
        "| `sweeps/tuned/margin_pid.toml` |",
        tail_of("margin_pid"),
    );
    // The noisy, biased sensor of the last two rows (the row names its settings).
    let mut noisy = tail.clone();
    noisy.sensor.noise_std = 0.0005;
    noisy.sensor.bias = 0.0003;
    closed(
        &mut doc,
        "| `controllers/paper_pid.toml`, noisy biased sensor",
        &single(&noisy, &Law::File("controllers/paper_pid.toml")),
    );
    closed(
        &mut doc,
        "| `controllers/adrc.toml`, the same sensor",
        &single(&noisy, &Law::File("controllers/adrc.toml")),
    );
    doc.finish();
}

/// An exact number, or "0" for an exact zero (the doc writes a zero so).
fn or_zero(x: f64, formatted: String) -> String {
    if x == 0.0 {
        "0".to_string()
    } else {
        with_minus_signs(&formatted)
    }
}

#[test]
fn simulator_md_says_what_the_whole_crossing_gives() {
    let mut doc = Doc::open("docs/simulator.md");
    let full = scenario("full-crossing");
    let calm = scenario("paper-calm");
    let tail = scenario("paper-tail");
    let robot = Robot::paper();

    // The scenario file as the doc describes it.
    let fc = full
        .plan
        .forearm_crossing
        .clone()
        .expect("full-crossing crosses the forearm too");
    let (rise_start, rise_end, return_end, phase2) = (
        fc.rise_start.unwrap(),
        fc.rise_end.unwrap(),
        fc.return_end.unwrap(),
        fc.duration.unwrap(),
    );
    let lean = fc.forearm_pitch_peak.unwrap();
    assert_eq!(lean, calm.plan.rear_pitch_peak, "the same calibrated peak");
    doc.says(&format!(
        "({rise_start} → {rise_end} → {return_end} s after the switch, {phase2} s long: {} s in \
         all) with the same calibrated peak ({lean:.6} rad = {:.3}°), and \
         `robot.forearm_wheel_mass = {}` kg",
        full.duration + phase2,
        lean.to_degrees(),
        full.robot.forearm_wheel_mass.unwrap()
    ));
    doc.says(&format!(
        "`full-crossing` sets m4 = m5 = {} kg",
        full.robot.forearm_wheel_mass.unwrap()
    ));
    assert_eq!(full.robot.forearm_wheel_mass, Some(robot.rear_wheel_mass));
    doc.says(&format!(
        "the lifted rear arm reaches l5 = {} m while the gripping forearm is l6 = {} m",
        robot.rear_wheel_distance, robot.forearm_length
    ));
    doc.says(&format!(
        "m2 ↔ m3 ({} vs {} kg)",
        robot.forearm_mass, robot.rear_arm_mass
    ));
    doc.says(&format!(
        "(m2 = {} vs m3 = {} kg)",
        robot.forearm_mass, robot.rear_arm_mass
    ));
    doc.says(&format!(
        "The paper's wind window ({}–{} s)",
        tail.wind.start,
        tail.wind.start + tail.wind.duration
    ));
    doc.says(&format!(
        "`wind.start = {:.2}`",
        full.duration + tail.wind.start
    ));

    // The figures' table: `antisway simulate full-crossing --controller C`.
    let laws = [
        ("none", ControllerKind::None),
        ("pid", ControllerKind::Pid),
        ("fuzzy-pid", ControllerKind::FuzzyPid),
        ("feedforward-fuzzy-pid", ControllerKind::FeedforwardFuzzyPid),
        ("adrc", ControllerKind::Adrc),
    ];
    let mut runs = Vec::new();
    for (label, kind) in laws {
        // The uncontrolled run's trace times the start of the swing in each phase.
        let (s, trace) = crossing(&full, &Law::Kind(kind), kind == ControllerKind::None);
        let (p1, p2) = (&s.rear_phase, &s.forearm_phase);
        let range = if p2.rear_pitch_min_deg == 0.0 && p2.rear_pitch_max_deg == 0.0 {
            "0".to_string()
        } else {
            format!(
                "{:.3}° … {:.3}°",
                p2.rear_pitch_min_deg, p2.rear_pitch_max_deg
            )
        };
        doc.says(&format!(
            "| {label} | {:.4} mm | {:.4} mm ({:.2} s) | {} mm | {:.3}° | {range} |",
            p1.peak_offset_mm,
            p2.peak_offset_mm,
            p2.peak_time_s,
            fixed(s.switch.body_offset_before * 1e3, 4),
            s.switch.forearm_pitch.to_degrees()
        ));
        runs.push((label, s, trace));
    }
    // How much lower the controlled phase-2 peaks are: (PID, fuzzy PID), (feedforward, ADRC).
    let below = |s: &CrossingSummary| {
        100.0 * (1.0 - s.forearm_phase.peak_offset_mm / s.rear_phase.peak_offset_mm)
    };
    let span = |a: &CrossingSummary, b: &CrossingSummary| {
        let (x, y) = (below(a), below(b));
        format!("{:.1}–{:.1} %", x.min(y), x.max(y))
    };
    doc.says(&format!(
        "the phase-2 peak is {} below phase 1's with the PID and the fuzzy PID, {} below with the \
         feedforward fuzzy PID and ADRC",
        span(&runs[1].1, &runs[2].1),
        span(&runs[3].1, &runs[4].1)
    ));
    let (_, none, trace) = &runs[0];
    let (_, pid, _) = &runs[1];
    doc.says(&format!(
        "peaking {:.1} % higher than phase 1 because phase 2 starts from phase 1's friction-held \
         residual ({:.2} mm)",
        100.0 * (none.forearm_phase.peak_offset_mm / none.rear_phase.peak_offset_mm - 1.0),
        none.switch.body_offset_before * 1e3
    ));
    // When δ first moves 0.05 mm (the doc's threshold) off its value at the phase's start.
    let swing_starts = |phase: u8| {
        let rows: Vec<_> = trace.iter().filter(|r| r.phase == phase).collect();
        let start = rows[0].body_offset;
        rows.iter()
            .find(|r| (r.body_offset - start).abs() > 0.05e-3)
            .expect("the box swings")
            .time
    };
    let (t1, t2) = (swing_starts(1), swing_starts(2));
    doc.says(&format!(
        "(δ moves 0.05 mm off its start at {t2:.2} s, {:.2} s after the forearm starts leaning, \
         against {t1:.2} s, {:.2} s after θ5 starts, in phase 1",
        t2 - (full.duration + rise_start),
        t1 - full.plan.rise_start
    ));
    doc.says(&format!(
        "(θ5 up to {:.2}°)",
        pid.forearm_phase.rear_pitch_max_deg
    ));
    let mut windy = full.clone();
    windy.wind.side = WindSide::Tail;
    let (w, _) = crossing(&windy, &Law::Kind(ControllerKind::Pid), false);
    doc.says(&format!(
        "With `--wind tail` the PID's phase-1 peak is {:.3} mm and phase 2 (no wind there) {:.3} \
         mm",
        w.rear_phase.peak_offset_mm, w.forearm_phase.peak_offset_mm
    ));

    // The crossing tests' setting: one controller through both phases' periods, the
    // symmetric robot's phase 2 repeating phase 1 one phase later.
    let c = full.build_crossing().unwrap();
    assert_eq!(c.rear_phase.periods, c.forearm_template.periods);
    doc.says(&format!(
        "one controller, one reset, 2 × {} steps",
        c.rear_phase.periods
    ));
    doc.says(&format!("shifted by {} s: max", full.duration));

    // The switch.
    let jump = pid.switch.forearm_pitch - pid.switch.rear_pitch_before;
    doc.says(&format!(
        "with the paper's PID θ1 ends at {:.3}°, so θ5 jumps by {:.3}°",
        pid.switch.forearm_pitch.to_degrees(),
        jump.to_degrees()
    ));
    doc.says(&format!(
        "(`switch.slip_rate_before`): {} without control (the forearm wheel sticks from {} s \
         on), {} rad/s with PID",
        or_zero(
            none.switch.slip_rate_before,
            format!("{:.1e}", none.switch.slip_rate_before)
        ),
        full.plan.return_end,
        or_zero(
            pid.switch.slip_rate_before,
            format!("{:.1e}", pid.switch.slip_rate_before.abs())
        )
    ));
    let step = |s: &CrossingSummary| s.switch.body_offset_after - s.switch.body_offset_before;
    let largest = runs
        .iter()
        .map(|(_, s, _)| step(s).abs())
        .fold(0.0, f64::max);
    let adrc = &runs[4].1;
    doc.says(&format!(
        "at most {largest:.1e} m in size for the five controllers (PID {} m, ADRC {}, \
         uncontrolled {} m)",
        or_zero(step(pid), format!("{:.2e}", step(pid))),
        or_zero(step(adrc), format!("{:.2e}", step(adrc))),
        or_zero(step(none), format!("{:.1e}", step(none)))
    ));
    doc.finish();
}

#[test]
fn simulator_md_says_the_scenario_checks_bounds() {
    let mut doc = Doc::open("docs/simulator.md");
    doc.says(&format!(
        "friction torques up to {} N·m, viscous friction and swing damping up to {} N·m·s/rad, a \
         wind of {} N or {} m/s",
        power_of_ten(sc::MAX_TORQUE),
        power_of_ten(sc::MAX_DAMPING),
        power_of_ten(sc::MAX_WIND_FORCE),
        sc::MAX_WIND_SPEED
    ));
    doc.says(&format!(
        "a control rate of {} Hz to {} MHz, a servo lag up to {} s",
        sc::MIN_CONTROL_RATE,
        sc::MAX_CONTROL_RATE * 1e-6,
        sc::MAX_SERVO_TIME_CONSTANT
    ));
    doc.says(&format!(
        "an angle sensor's resolution 0 or at least {:e} rad",
        sc::MIN_SENSOR_QUANTISATION
    ));
    doc.says(&format!(
        "`plan.ramp_time` at least {} µs",
        sc::MIN_POSITIVE_TIME * 1e6
    ));
    doc.says(&format!(
        "`wind.area` {} mm² to {} m² and `wind.air_density` {} to",
        sc::MIN_WIND_AREA * 1e6,
        antisway_model::MAX_AREA,
        sc::MIN_AIR_DENSITY
    ));
    doc.says(&format!(
        "`friction.variation_length` {} µm to {} km, `friction.wheel_speed` {} µm/s to {} m/s",
        sc::MIN_POSITIVE_LENGTH * 1e6,
        sc::MAX_VARIATION_LENGTH * 1e-3,
        sc::MIN_WHEEL_SPEED * 1e6,
        sc::MAX_WHEEL_SPEED
    ));
    doc.says(&format!(
        "must lie in 0…{} rad and `bias` in ±{} rad (≈ {:.1}°",
        sc::MAX_SENSOR_ANGLE,
        sc::MAX_SENSOR_ANGLE,
        sc::MAX_SENSOR_ANGLE.to_degrees()
    ));
    doc.says(&format!(
        "nor {} control periods",
        power_of_ten(sc::MAX_LATENCY_PERIODS)
    ));
    doc.says(&format!(
        "at most {} control periods and {} plant steps",
        power_of_ten(sc::MAX_PERIODS),
        power_of_ten(sc::MAX_PLANT_STEPS)
    ));
    let integration = sc::IntegrationSection::default();
    doc.says(&format!(
        "(default {}: h = {} ms at the default {} kHz)",
        integration.substeps,
        1e3 / integration.control_rate / integration.substeps as f64,
        integration.control_rate * 1e-3
    ));
    let samples = antisway_sim::MAX_RECORDED_SAMPLES as f64;
    doc.says(&format!(
        "(2·{} control instants, ≈ {:.0} MB)",
        power_of_ten(samples / 2.0),
        samples * std::mem::size_of::<antisway_sim::Sample>() as f64 * 1e-6
    ));
    // The refusals the doc quotes, as the scenario's checks word them.
    let refusal = |edit: &dyn Fn(&mut Scenario)| {
        let mut s = scenario("paper-tail");
        edit(&mut s);
        match s.build() {
            Ok(_) => panic!("the edit is refused"),
            Err(e) => e.to_string(),
        }
    };
    doc.says(&format!(
        "(`--set sensor.latency=-1` → \"{}\"",
        refusal(&|s| s.sensor.latency = -1.0)
    ));
    doc.says(&format!(
        "(`--set wind.force=1e308` → \"{}\"",
        refusal(&|s| s.wind.force = Some(1e308))
    ));
    doc.finish();
}
