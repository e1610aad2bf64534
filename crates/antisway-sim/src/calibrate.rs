//! Fitting the parameters the paper does not state so that the uncontrolled runs give
//! its peak body offsets (section 5.2: 49.31 / 58.51 / 39.92 mm; 5.3: 57.13 / 74.90 mm).
//!
//! What is fitted and why (details and the numbers in docs/simulator.md):
//! - swing damping c: set from a damping ratio ζ of the swing mode at the symmetric pose
//!   (c = 2ζ√(kJ)); not a peak fit — the paper's PID gains need real damping;
//! - the static friction torque is *not* identifiable from one calm peak together with
//!   the θ5 amplitude (a larger amplitude and more friction give the same peak), so it is
//!   fixed at the scenario's value and the θ5 amplitude is fitted to the calm peak;
//! - the wind's point of action (`wind.height_above_box`) is fitted to the mean of the
//!   tail and head effects; the two residuals show how well one number explains both;
//! - the prototype-like pair the same way with its own amplitude and point of action,
//!   with friction varying along the line (a seeded profile), after checking whether
//!   friction alone (at the simulation's amplitude) could explain its calm peak.

use antisway_control::{Command, Controller, Measurement};
use antisway_model::Loads;

use crate::scenario::Scenario;
use crate::SimError;

/// ω = 0: the uncontrolled crossing.
pub struct HoldStill;

impl Controller for HoldStill {
    fn step(&mut self, _: &Measurement) -> Command {
        Command {
            forearm_speed: 0.0,
            fault: None,
        }
    }
    fn reset(&mut self) {}
}

/// Peak |δ| (mm) of the uncontrolled run of a scenario.
pub fn uncontrolled_peak_mm(s: &Scenario) -> Result<f64, SimError> {
    let m = s.build()?;
    Ok(crate::run(&m, &mut HoldStill, false).summary.peak_offset_mm)
}

/// The paper's uncontrolled peaks (mm).
pub const PAPER_CALM_MM: f64 = 49.31;
pub const PAPER_TAIL_MM: f64 = 58.51;
pub const PAPER_HEAD_MM: f64 = 39.92;
pub const PROTOTYPE_CALM_MM: f64 = 57.13;
pub const PROTOTYPE_FANS_MM: f64 = 74.90;

/// Solves f(x) = 0 for increasing-or-decreasing f on [lo, hi] (bisection + secant).
fn solve(
    f: &mut dyn FnMut(f64) -> Result<f64, SimError>,
    lo: f64,
    hi: f64,
    tol: f64,
) -> Result<Option<f64>, SimError> {
    solve_from(f, None, lo, hi, tol)
}

/// [`solve`], keeping `current` (the value the scenario holds) when it already solves f to
/// `tol`: a calibrated file is then a fixed point of `calibrate`, instead of moving by a few
/// ulps whenever the simulator's rounding changes (which reshuffles the chaotic runs of a
/// diverging controller for nothing).
fn solve_from(
    f: &mut dyn FnMut(f64) -> Result<f64, SimError>,
    current: Option<f64>,
    lo: f64,
    hi: f64,
    tol: f64,
) -> Result<Option<f64>, SimError> {
    if let Some(x) = current.filter(|x| x.is_finite() && (lo..=hi).contains(x)) {
        if f(x)?.abs() < tol {
            return Ok(Some(x));
        }
    }
    let (mut a, mut b) = (lo, hi);
    let (mut fa, mut fb) = (f(a)?, f(b)?);
    if fa * fb > 0.0 {
        return Ok(None);
    }
    for _ in 0..60 {
        // secant guess, kept inside the bracket, else bisection
        let mut c = b - fb * (b - a) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) {
            c = 0.5 * (a + b);
        }
        let fc = f(c)?;
        if fc.abs() < tol {
            return Ok(Some(c));
        }
        if fa * fc < 0.0 {
            b = c;
            fb = fc;
            // pull the other end halfway to avoid one-sided secant stalls
            let m = 0.5 * (a + c);
            let fm = f(m)?;
            if fm * fc < 0.0 {
                a = m;
                fa = fm;
            }
        } else {
            a = c;
            fa = fc;
            let m = 0.5 * (c + b);
            let fm = f(m)?;
            if fm * fc < 0.0 {
                b = m;
                fb = fm;
            }
        }
        if (b - a).abs() < 1e-12 {
            return Ok(Some(0.5 * (a + b)));
        }
    }
    Ok(Some(0.5 * (a + b)))
}

/// One fitted parameter.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Fitted {
    pub scenario_group: String,
    pub field: String,
    pub value: f64,
    pub unit: String,
    pub how: String,
}

/// One target and how close the calibrated scenario comes.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Residual {
    pub scenario: String,
    pub target_mm: f64,
    pub achieved_mm: f64,
    pub residual_percent: f64,
}

#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct Report {
    pub fitted: Vec<Fitted>,
    pub residuals: Vec<Residual>,
    /// Findings worth stating (impossible fits, degeneracies, discrepancies).
    pub notes: Vec<String>,
}

fn residual(name: &str, target: f64, achieved: f64) -> Residual {
    Residual {
        scenario: name.to_string(),
        target_mm: target,
        achieved_mm: achieved,
        residual_percent: 100.0 * (achieved - target) / target,
    }
}

/// Calibrates the five paper scenarios in place: [calm, tail, head, prototype calm,
/// prototype fans]. `zeta` is the swing damping ratio to set.
pub fn calibrate(sc: &mut [Scenario; 5], zeta: f64) -> Result<Report, SimError> {
    let mut rep = Report::default();
    let deg = 180.0 / core::f64::consts::PI;
    // 1. damping from ζ at the symmetric pose, per group (same robot, so the same c).
    let m = sc[0].build()?;
    let (k, j) = m.swing_stiffness_and_inertia();
    let c = 2.0 * zeta * (k * j).sqrt();
    let fnat = (k / j).sqrt() / (2.0 * core::f64::consts::PI);
    for s in sc.iter_mut() {
        s.swing.damping = c;
    }
    rep.fitted.push(Fitted {
        scenario_group: "all".into(),
        field: "swing.damping".into(),
        value: c,
        unit: "N·m·s/rad".into(),
        how: format!("2ζ√(kJ) with ζ = {zeta}, k = {k:.2} N·m/rad, J = {j:.3} kg·m² (swing mode {fnat:.3} Hz)"),
    });
    rep.notes.push(format!(
        "Static swing stiffness at the symmetric pose: {:.4} N·m per mm of δ (k / |dδ/dφ|).",
        k / (m.box_depth() * 1e3)
    ));

    // 2. θ5 amplitude from the calm peak (friction fixed).
    let fs = sc[0].friction.static_torque;
    let base = sc[0].clone();
    let peak_at = |amp: f64, s0: &Scenario| -> Result<f64, SimError> {
        let mut s = s0.clone();
        s.plan.rear_pitch_peak = amp;
        uncontrolled_peak_mm(&s)
    };
    let amp = solve_from(
        &mut |a| Ok(peak_at(a, &base)? - PAPER_CALM_MM),
        Some(base.plan.rear_pitch_peak),
        0.02,
        0.6,
        1e-6,
    )?;
    let amp = amp.ok_or_else(|| {
        SimError::invalid(
            "plan.rear_pitch_peak",
            "no θ5 amplitude in 1°..34° gives the calm peak",
        )
    })?;
    for s in sc[..3].iter_mut() {
        s.plan.rear_pitch_peak = amp;
    }
    rep.fitted.push(Fitted {
        scenario_group: "simulation".into(),
        field: "plan.rear_pitch_peak".into(),
        value: amp,
        unit: "rad".into(),
        how: format!(
            "calm peak {PAPER_CALM_MM} mm with static friction torque {fs} N·m ({:.3}°)",
            amp * deg
        ),
    });
    // the degeneracy, shown
    let mut line =
        String::from("θ5 amplitude vs. assumed static friction torque for the same calm peak:");
    for f in [0.0, 0.5, 1.0, 1.5, 2.0] {
        let mut s = base.clone();
        s.friction.static_torque = f;
        s.friction.kinetic_torque =
            f * base.friction.kinetic_torque / base.friction.static_torque.max(1e-300);
        if let Some(a) = solve(
            &mut |a| Ok(peak_at(a, &s)? - PAPER_CALM_MM),
            0.02,
            0.6,
            1e-4,
        )? {
            line += &format!(" {f} N·m → {:.2}°;", a * deg);
        }
    }
    rep.notes.push(line);

    // 3. wind point of action from the mean tail/head effect.
    let calm = uncontrolled_peak_mm(&sc[0])?;
    let (tail0, head0) = (sc[1].clone(), sc[2].clone());
    let effect = |hab: f64| -> Result<f64, SimError> {
        let mut t = tail0.clone();
        let mut h = head0.clone();
        t.wind.height_above_box = hab;
        h.wind.height_above_box = hab;
        Ok(0.5 * (uncontrolled_peak_mm(&t)? - uncontrolled_peak_mm(&h)?))
    };
    let want = 0.5 * (PAPER_TAIL_MM - PAPER_HEAD_MM);
    let at_box = effect(0.0)?;
    let static_shift = {
        let r = m.robot.clone();
        let mut r = r;
        r.rear_pitch_max = r.rear_pitch_max.max(1.0);
        let eq = |f: f64| {
            r.static_equilibrium(
                0.0,
                amp,
                Loads {
                    wind_force: f,
                    friction_torque: -fs,
                    ..Loads::NONE
                },
            )
            .map(|e| e.body_offset)
        };
        match (eq(10.0), eq(0.0)) {
            (Ok(a), Ok(b)) => (a - b) * 1e3,
            _ => f64::NAN,
        }
    };
    let current = Some(tail0.wind.height_above_box);
    let hab =
        solve_from(&mut |x| Ok(effect(x)? - want), current, 0.0, 0.78, 1e-6)?.ok_or_else(|| {
            SimError::invalid(
            "wind.height_above_box",
            "no point of action between the box centre and the line gives the paper's wind effect",
        )
        })?;
    sc[1].wind.height_above_box = hab;
    sc[2].wind.height_above_box = hab;
    sc[0].wind.height_above_box = hab;
    let depth = m.box_depth();
    rep.fitted.push(Fitted {
        scenario_group: "simulation".into(),
        field: "wind.height_above_box".into(),
        value: hab,
        unit: "m".into(),
        how: format!(
            "mean wind effect ±{want:.3} mm; the force acts {:.3} m below the line (effective force factor at the box centre {:.3})",
            depth - hab,
            (depth - hab) / depth
        ),
    });
    rep.notes.push(format!(
        "With the force at the box centre ({depth:.3} m below the line), half the tail−head peak difference of the dynamic runs is {at_box:.2} mm, {:.1}× the paper's {want:.2} mm; the static balance (Robot::static_equilibrium at the calm peak's θ5, friction at its limit) moves δ by {static_shift:.2} mm for 10 N there.",
        at_box / want
    ));
    let tail = uncontrolled_peak_mm(&sc[1])?;
    let head = uncontrolled_peak_mm(&sc[2])?;
    rep.residuals
        .push(residual(&sc[0].name, PAPER_CALM_MM, calm));
    rep.residuals
        .push(residual(&sc[1].name, PAPER_TAIL_MM, tail));
    rep.residuals
        .push(residual(&sc[2].name, PAPER_HEAD_MM, head));

    // 4. prototype: can friction alone (at the simulation's amplitude) give 57.13 mm?
    let mut p0 = sc[3].clone();
    p0.plan.rear_pitch_peak = amp;
    p0.friction.static_torque = 0.0;
    p0.friction.kinetic_torque = 0.0;
    let frictionless = uncontrolled_peak_mm(&p0)?;
    if frictionless < PROTOTYPE_CALM_MM {
        rep.notes.push(format!(
            "Prototype calm peak {PROTOTYPE_CALM_MM} mm cannot come from less friction alone: with the simulation's θ5 amplitude and no friction at all the peak is {frictionless:.2} mm. So the prototype's θ5 amplitude is fitted instead (its Fig. 15 plan is not given)."
        ));
    }
    let pbase = sc[3].clone();
    let pamp = solve_from(
        &mut |a| Ok(peak_at(a, &pbase)? - PROTOTYPE_CALM_MM),
        Some(pbase.plan.rear_pitch_peak),
        0.02,
        0.6,
        1e-6,
    )?
    .ok_or_else(|| {
        SimError::invalid(
            "plan.rear_pitch_peak",
            "no θ5 amplitude gives the prototype's calm peak",
        )
    })?;
    sc[3].plan.rear_pitch_peak = pamp;
    sc[4].plan.rear_pitch_peak = pamp;
    rep.fitted.push(Fitted {
        scenario_group: "prototype".into(),
        field: "plan.rear_pitch_peak".into(),
        value: pamp,
        unit: "rad".into(),
        how: format!(
            "prototype calm peak {PROTOTYPE_CALM_MM} mm ({:.3}°), static friction {} N·m varying along the line (log-σ {})",
            pamp * deg, sc[3].friction.static_torque, sc[3].friction.variation
        ),
    });
    let fans0 = sc[4].clone();
    let fans_peak = |hab: f64| -> Result<f64, SimError> {
        let mut s = fans0.clone();
        s.wind.height_above_box = hab;
        uncontrolled_peak_mm(&s)
    };
    let phab = solve_from(
        &mut |x| Ok(fans_peak(x)? - PROTOTYPE_FANS_MM),
        Some(fans0.wind.height_above_box),
        0.0,
        0.78,
        1e-6,
    )?;
    match phab {
        Some(x) => {
            sc[4].wind.height_above_box = x;
            sc[3].wind.height_above_box = x;
            rep.fitted.push(Fitted {
                scenario_group: "prototype".into(),
                field: "wind.height_above_box".into(),
                value: x,
                unit: "m".into(),
                how: format!(
                    "fans peak {PROTOTYPE_FANS_MM} mm; the fans' 10.29 N acts {:.3} m below the line (effective force factor at the box centre {:.3})",
                    depth - x,
                    (depth - x) / depth
                ),
            });
        }
        None => rep.notes.push(format!(
            "No point of action between the box centre and the line gives the fans' {PROTOTYPE_FANS_MM} mm (box centre: {:.2} mm).",
            fans_peak(0.0)?
        )),
    }
    rep.residuals.push(residual(
        &sc[3].name,
        PROTOTYPE_CALM_MM,
        uncontrolled_peak_mm(&sc[3])?,
    ));
    rep.residuals.push(residual(
        &sc[4].name,
        PROTOTYPE_FANS_MM,
        uncontrolled_peak_mm(&sc[4])?,
    ));
    Ok(rep)
}
