//! The whole obstacle crossing of Fig. 2: the rear arm crosses (phase 1, the robot hangs
//! from the forearm's wheel), then the forearm does the same (phase 2, the robot hangs from
//! the rear arm's wheel), with one controller in the loop throughout.
//!
//! Phase 2 reuses the simulator unchanged: its [`Model`] is built with the robot described
//! from the gripping rear arm ([`antisway_model::Robot::for_forearm_crossing`]), so the
//! simulator's "forearm" (the pivot, the servo-driven joint the controller commands) is the
//! physical rear arm and its "rear arm" (the planned joint) is the physical forearm. The
//! x axis is the same in both phases (no reflection), so δ, β, the wind's and the
//! friction torque's signs keep their meaning; the trace and summaries here are written in
//! physical quantities (θ1 = the forearm's pitch, θ5 = the rear arm's, in both phases).
//!
//! The switch (end of phase 1, assumptions — see docs/simulator.md):
//! - the rear arm's wheel is lowered onto the line and both wheels clamp (Fig. 2c). For its
//!   wheel to be on the line in the cross-section, the rear arm must point where the
//!   forearm does: θ5 is aligned to θ1 (a jump of θ1 − θ5, zero for an uncontrolled run);
//! - the clamping holds the body: the box keeps its pose (φ and δ continuous) and phase 2
//!   starts from rest, the new contact sticking;
//! - the forearm's plan then leans θ1 out from the aligned angle by the peak and back.
//!
//! The controller is not reset at the switch: its integrator and filters carry on, as a
//! board running one loop through the whole crossing would. The sensor chain (delay line,
//! rate filter) restarts at the switch, from rest (the true rate is then zero).

use antisway_control::{Command, Controller};
use antisway_model::Robot;
use serde::Serialize;

use crate::plan::Trajectory;
use crate::scenario::{ForearmCrossingSection, PlanShape, RobotSection};
use crate::sim::{Contact, Counters, Data, Model, MAX_RECORDED_SAMPLES};
use crate::{Scenario, SimError};

/// Which arm holds the line (the swing's pivot and the controlled pitch joint).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GrippingArm {
    /// Phase 1: the forearm grips, the rear arm crosses; the controller drives θ1.
    Forearm,
    /// Phase 2: the rear arm grips, the forearm crosses; the controller drives θ5.
    Rear,
}

impl GrippingArm {
    pub fn name(self) -> &'static str {
        match self {
            GrippingArm::Forearm => "forearm",
            GrippingArm::Rear => "rear",
        }
    }
}

/// The forearm's crossing plan, resolved from `[plan.forearm_crossing]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ForearmPlan {
    /// Lean of θ1 from the aligned angle at the switch (rad).
    pub forearm_pitch_peak: f64,
    /// Move times after the switch (s).
    pub rise_start: f64,
    pub rise_end: f64,
    pub return_end: f64,
    /// Length of phase 2 (s).
    pub duration: f64,
    pub shape: PlanShape,
    pub ramp_time: f64,
}

impl ForearmPlan {
    /// θ1(t) in absolute time for a switch at `switch_time` with both arms at `aligned` (rad).
    pub fn trajectory(&self, switch_time: f64, aligned: f64) -> Result<Trajectory, SimError> {
        let moves = [
            (
                switch_time + self.rise_start,
                switch_time + self.rise_end,
                aligned + self.forearm_pitch_peak,
            ),
            (
                switch_time + self.rise_end,
                switch_time + self.return_end,
                aligned,
            ),
        ];
        match self.shape {
            PlanShape::MinimumJerk => Trajectory::moves(aligned, &moves),
            PlanShape::Trapezoid => Trajectory::trapezoid_moves(aligned, &moves, self.ramp_time),
        }
    }
}

/// Both phases of a crossing, ready to run.
#[derive(Clone, Debug)]
pub struct Crossing {
    /// Phase 1, exactly the model [`Scenario::build_with`] gives.
    pub rear_phase: Model,
    /// Phase 2 before the switch is known: robot, environment, servo, sensor and rates set,
    /// `start_time` at the end of phase 1; the plan and start pose are set by
    /// [`Crossing::forearm_phase_at`].
    pub forearm_template: Model,
    pub forearm_plan: ForearmPlan,
    /// Things the user should know about this crossing (printed by the CLI).
    pub notes: Vec<String>,
}

/// Seeds phase 2's sensor noise apart from phase 1's (which uses the scenario's seed), so
/// the two phases do not replay the same noise.
const FOREARM_PHASE_SEED: u64 = 0x5eed_f0ea_4a2c_0002;

/// An alignment of θ5 to θ1 at the switch larger than this (rad, 1°) is worth a note: the
/// rear arm had not come back to the forearm's pitch, so the switch moves it noticeably.
const ALIGNMENT_NOTE: f64 = 0.017_453_292_519_943_295;

impl Scenario {
    /// The forearm's crossing plan of `[plan.forearm_crossing]` with its defaults filled in
    /// and checked; None when the scenario has none.
    pub fn forearm_plan(&self) -> Result<Option<ForearmPlan>, SimError> {
        let Some(fc) = &self.plan.forearm_crossing else {
            return Ok(None);
        };
        let ForearmCrossingSection {
            forearm_pitch_peak,
            rise_start,
            rise_end,
            return_end,
            duration,
        } = fc.clone();
        let p = &self.plan;
        let plan = ForearmPlan {
            forearm_pitch_peak: forearm_pitch_peak.unwrap_or(p.rear_pitch_peak),
            rise_start: rise_start.unwrap_or(p.rise_start),
            rise_end: rise_end.unwrap_or(p.rise_end),
            return_end: return_end.unwrap_or(p.return_end),
            duration: duration.unwrap_or(self.duration),
            shape: p.shape,
            ramp_time: p.ramp_time,
        };
        let field = |f: &str| format!("plan.forearm_crossing.{f}");
        let num = |v: f64| crate::readable_number(v, None);
        // Times within a year (as the rear plan's, `scenario::MAX_TIME`): 1e308 s made the
        // trajectory's check fail at t = inf naming the pitch instead.
        let finite = |f: &str, v: f64, max: f64| {
            if v.is_finite() && v.abs() <= max {
                Ok(())
            } else {
                Err(SimError::invalid(
                    &field(f),
                    format!("must be finite and within ±{}, got {}", num(max), num(v)),
                ))
            }
        };
        finite("forearm_pitch_peak", plan.forearm_pitch_peak, f64::MAX)?;
        let max_time = crate::scenario::MAX_TIME;
        finite("rise_start", plan.rise_start, max_time)?;
        finite("rise_end", plan.rise_end, max_time)?;
        finite("return_end", plan.return_end, max_time)?;
        finite("duration", plan.duration, max_time)?;
        if plan.rise_start < 0.0 {
            return Err(SimError::invalid(
                &field("rise_start"),
                format!(
                    "must be ≥ 0 s (seconds after the switch), got {} s",
                    plan.rise_start
                ),
            ));
        }
        if !(plan.rise_start < plan.rise_end && plan.rise_end < plan.return_end) {
            let bad = if plan.rise_end <= plan.rise_start {
                "rise_end"
            } else {
                "return_end"
            };
            return Err(SimError::invalid(
                &field(bad),
                format!(
                    "needs rise_start < rise_end < return_end (seconds after the switch), got {} s, {} s, {} s",
                    num(plan.rise_start), num(plan.rise_end), num(plan.return_end)
                ),
            ));
        }
        if plan.duration <= 0.0 {
            return Err(SimError::invalid(
                &field("duration"),
                format!("must be > 0 s, got {} s", plan.duration),
            ));
        }
        // The rate checked first: a rate of 0 or −1 made this "shorter than one control
        // period (inf s)" naming the duration.
        let period = self.control_period()?;
        let n = plan.duration / period;
        // (A phase of no period ran and was reported: duration = 1e-320 s.)
        if n.round() < 1.0 {
            return Err(SimError::invalid(
                &field("duration"),
                format!(
                    "{} s is shorter than one control period ({} s at integration.control_rate = {} Hz); the forearm's phase needs at least one",
                    num(plan.duration),
                    num(period),
                    num(self.integration.control_rate)
                ),
            ));
        }
        if (n - n.round()).abs() > 1e-6 * n.round().max(1.0) {
            return Err(SimError::invalid(
                &field("duration"),
                format!(
                    "{} s is not a whole number of control periods ({period} s); use e.g. {} s",
                    plan.duration,
                    n.round() * period
                ),
            ));
        }
        Ok(Some(plan))
    }

    /// Builds both phases (the scenario must have `[plan.forearm_crossing]`), from a base
    /// robot and optionally a θ5 trajectory for phase 1, as [`Scenario::build_with`].
    pub fn build_crossing_with(
        &self,
        base: &Robot,
        rear_trajectory: Option<Trajectory>,
    ) -> Result<Crossing, SimError> {
        let plan = self.forearm_plan()?.ok_or_else(|| {
            SimError::invalid(
                "plan.forearm_crossing",
                "this scenario has no forearm crossing: add a [plan.forearm_crossing] table",
            )
        })?;
        let rear_phase = self.build_with(base, rear_trajectory)?;
        let robot = self.robot(base)?;
        let mut notes = vec![];
        if robot.forearm_wheel_mass == 0.0 && robot.rear_wheel_mass > 0.0 {
            notes.push(format!(
                "robot.forearm_wheel_mass = 0: the forearm crosses with a massless wheel while the rear arm's weighs {} kg (set robot.forearm_wheel_mass for a symmetric robot)",
                robot.rear_wheel_mass
            ));
        }
        if plan.return_end > plan.duration {
            notes.push(format!(
                "the forearm's phase (plan.forearm_crossing.duration = {} s) ends before its plan does (return_end = {} s after the switch)",
                plan.duration, plan.return_end
            ));
        }
        // Phase 2 from the same scenario over the whole crossing (so the seeded wind and
        // friction tables run on through phase 2 in absolute time), with the robot already
        // made (overrides and payload applied) and seen from the gripping rear arm.
        let switch_time = rear_phase.duration();
        let mut s2 = self.clone();
        s2.robot = RobotSection::default();
        s2.plan.trajectory = None;
        s2.plan.forearm_crossing = None;
        s2.swing.initial_body_tilt = 0.0;
        s2.duration = self.duration + plan.duration;
        let nominal = plan.trajectory(switch_time, self.plan.forearm_pitch)?;
        let mut forearm_template = s2
            .build_with(&robot.for_forearm_crossing(), Some(nominal))
            .map_err(|e| match e {
                SimError::Invalid { field, message } if field == "plan.trajectory" => {
                    SimError::Invalid {
                        field: "plan.forearm_crossing.forearm_pitch_peak".into(),
                        message: message.replace("θ5", "θ1 (the forearm)").replace(
                            "rear-pitch range",
                            "forearm-pitch range (forearm_pitch_min … forearm_pitch_max)",
                        ),
                    }
                }
                // s2's duration is the two phases' sum: say which field made it.
                SimError::Invalid { field, message } if field == "duration" => SimError::Invalid {
                    field: "plan.forearm_crossing.duration".into(),
                    message: format!(
                        "the whole crossing (duration + plan.forearm_crossing.duration): {message}"
                    ),
                },
                e => e,
            })?;
        forearm_template.start_time = switch_time;
        forearm_template.periods = (plan.duration / rear_phase.control_period).round() as usize;
        forearm_template.seed = self.seed ^ FOREARM_PHASE_SEED;
        Ok(Crossing {
            rear_phase,
            forearm_template,
            forearm_plan: plan,
            notes,
        })
    }

    /// [`Scenario::build_crossing_with`] with the paper's robot and the built-in plan.
    pub fn build_crossing(&self) -> Result<Crossing, SimError> {
        if let Some(f) = &self.robot.file {
            return Err(SimError::invalid(
                "robot.file",
                format!("`{f}`: this command does not read it; remove it, or use `antisway simulate`, which does"),
            ));
        }
        if let Some(f) = &self.plan.trajectory {
            return Err(SimError::invalid(
                "plan.trajectory",
                format!("`{f}`: this command does not read it; remove it, or use `antisway simulate`, which does"),
            ));
        }
        self.build_crossing_with(&Robot::paper(), None)
    }
}

impl Crossing {
    /// Phase 2's model for a switch with both arms aligned at `aligned_pitch` (rad, the
    /// forearm's θ1 at the end of phase 1) and the body tilt `body_tilt` (rad), from rest.
    pub fn forearm_phase_at(&self, aligned_pitch: f64, body_tilt: f64) -> Result<Model, SimError> {
        let mut m = self.forearm_template.clone();
        let plan = self.forearm_plan.trajectory(m.start_time, aligned_pitch)?;
        let r = &m.robot;
        if let Some((t, _)) = plan.first_outside(r.rear_pitch_min - 1e-12, r.rear_pitch_max + 1e-12)
        {
            let peak = self.forearm_plan.forearm_pitch_peak;
            // (The first value outside, to four decimals, read as within the range when
            // phase 1 left θ1 at its limit: "would reach 1.0472 rad, outside … 1.0472".)
            return Err(SimError::invalid(
                "plan.forearm_crossing.forearm_pitch_peak",
                format!(
                    "the forearm's plan leans θ1 from {aligned_pitch:.4} rad (its pitch at the switch, where phase 1 left it) by {peak:.4} rad to {:.4} rad, leaving its range {:.4} … {:.4} rad at t = {t:.3} s: lower the peak, or keep θ1 off its limit in phase 1",
                    aligned_pitch + peak,
                    r.rear_pitch_min,
                    r.rear_pitch_max
                ),
            ));
        }
        m.rear_plan = plan;
        // The simulator's "forearm" is now the rear arm, aligned with the forearm.
        m.initial_forearm_pitch = aligned_pitch;
        m.initial_body_tilt = body_tilt;
        Ok(m)
    }
}

/// One row of a crossing's trace, in physical quantities.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct CrossingSample {
    /// Absolute time (s).
    pub time: f64,
    /// 1 (rear arm crosses) or 2 (forearm crosses).
    pub phase: u8,
    pub gripping_arm: GrippingArm,
    /// δ (m), measured δ (m), β (rad).
    pub body_offset: f64,
    pub measured_offset: f64,
    pub swing_angle: f64,
    /// θ1 and θ5 (rad), the physical forearm's and rear arm's pitch.
    pub forearm_pitch: f64,
    pub rear_pitch: f64,
    /// Speed command (rad/s) of the gripping arm's pitch joint (θ1 in phase 1, θ5 in 2).
    pub pitch_speed_command: f64,
    pub wind_force: f64,
    pub friction_torque: f64,
    /// 0 stick, ±1 slip direction of the gripping wheel.
    pub contact: i8,
    /// The gains (Kp, Ki, Kd) of the controller's last step
    /// ([`antisway_control::Controller::gains_in_use`]; `None` for a law without PID gains).
    pub gains: Option<(f64, f64, f64)>,
}

/// Figures of one phase or of the whole crossing (true δ at every control instant),
/// physical quantities.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PhaseSummary {
    pub peak_offset_mm: f64,
    pub peak_time_s: f64,
    pub min_offset_mm: f64,
    pub max_offset_mm: f64,
    pub mean_offset_mm: f64,
    pub std_offset_mm: f64,
    pub final_offset_mm: f64,
    pub forearm_pitch_min_deg: f64,
    pub forearm_pitch_max_deg: f64,
    pub rear_pitch_min_deg: f64,
    pub rear_pitch_max_deg: f64,
    /// Largest |speed| of the gripping arm's pitch joint (rad/s) and |β| (rad).
    pub peak_gripping_pitch_speed: f64,
    pub max_swing_angle: f64,
    pub controller_faults: usize,
    /// Simulator counters (for the whole crossing: summed over both phases).
    pub counters: Counters,
    pub samples: usize,
    /// The plant's state became NaN or infinite (see [`crate::Summary::diverged`]); the δ
    /// statistics are then NaN.
    pub diverged: bool,
}

/// The state at the switch.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SwitchReport {
    pub time: f64,
    /// δ (m) at the end of phase 1 and at the start of phase 2 (equal to rounding).
    pub body_offset_before: f64,
    pub body_offset_after: f64,
    /// φ (rad) carried over.
    pub body_tilt: f64,
    /// θ1 (rad) at the switch: both arms are aligned to it.
    pub forearm_pitch: f64,
    /// θ5 (rad) at the end of phase 1's plan; the alignment moves it by
    /// `forearm_pitch − rear_pitch_before`.
    pub rear_pitch_before: f64,
    /// The forearm's slip rate ψ̇ (rad/s) and contact at the end of phase 1: the clamp of
    /// both wheels stops the swing, so this rate is dropped.
    pub slip_rate_before: f64,
    pub contact_before: i8,
}

#[derive(Clone, Debug, Serialize)]
pub struct CrossingSummary {
    /// Both phases (the switch instant counted once).
    pub whole: PhaseSummary,
    pub rear_phase: PhaseSummary,
    pub forearm_phase: PhaseSummary,
    pub switch: SwitchReport,
    pub notes: Vec<String>,
}

#[derive(Clone, Debug)]
pub struct CrossingResult {
    pub summary: CrossingSummary,
    /// Both phases; the switch instant appears twice, once per phase (θ5 before and
    /// after the alignment).
    pub trace: Option<Vec<CrossingSample>>,
}

/// Running figures over control instants.
#[derive(Clone, Debug)]
struct Stats {
    n: usize,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
    peak: f64,
    peak_t: f64,
    last: f64,
    th1: (f64, f64),
    th5: (f64, f64),
    speed: f64,
    beta: f64,
    faults: usize,
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            peak: 0.0,
            peak_t: 0.0,
            last: 0.0,
            th1: (f64::INFINITY, f64::NEG_INFINITY),
            th5: (f64::INFINITY, f64::NEG_INFINITY),
            speed: 0.0,
            beta: 0.0,
            faults: 0,
        }
    }
}

impl Stats {
    fn push(&mut self, x: &CrossingSample, gripping_speed: f64) {
        let d = x.body_offset;
        self.n += 1;
        let dm = d - self.mean;
        self.mean += dm / self.n as f64;
        self.m2 += dm * (d - self.mean);
        self.min = self.min.min(d);
        self.max = self.max.max(d);
        if d.abs() > self.peak {
            self.peak = d.abs();
            self.peak_t = x.time;
        }
        self.last = d;
        self.th1 = (
            self.th1.0.min(x.forearm_pitch),
            self.th1.1.max(x.forearm_pitch),
        );
        self.th5 = (self.th5.0.min(x.rear_pitch), self.th5.1.max(x.rear_pitch));
        self.speed = self.speed.max(gripping_speed.abs());
        self.beta = self.beta.max(x.swing_angle.abs());
    }

    fn summary(&self, counters: Counters) -> PhaseSummary {
        let deg = 180.0 / core::f64::consts::PI;
        // NaN or ∞ stays in the running mean and sum of squares, not in the comparisons.
        let diverged = !(self.mean.is_finite() && self.m2.is_finite());
        let or_nan = |x: f64| if diverged { f64::NAN } else { x };
        PhaseSummary {
            peak_offset_mm: or_nan(self.peak * 1e3),
            peak_time_s: or_nan(self.peak_t),
            min_offset_mm: or_nan(self.min * 1e3),
            max_offset_mm: or_nan(self.max * 1e3),
            mean_offset_mm: self.mean * 1e3,
            std_offset_mm: or_nan((self.m2 / self.n.max(1) as f64).sqrt() * 1e3),
            final_offset_mm: self.last * 1e3,
            forearm_pitch_min_deg: self.th1.0 * deg,
            forearm_pitch_max_deg: self.th1.1 * deg,
            rear_pitch_min_deg: self.th5.0 * deg,
            rear_pitch_max_deg: self.th5.1 * deg,
            peak_gripping_pitch_speed: self.speed,
            max_swing_angle: self.beta,
            controller_faults: self.faults,
            counters,
            samples: self.n,
            diverged,
        }
    }
}

fn add_counters(a: Counters, b: Counters) -> Counters {
    Counters {
        speed_saturations: a.speed_saturations + b.speed_saturations,
        angle_limit_hits: a.angle_limit_hits + b.angle_limit_hits,
        breakaways: a.breakaways + b.breakaways,
        sticks: a.sticks + b.sticks,
        reversals: a.reversals + b.reversals,
        unresolved_events: a.unresolved_events + b.unresolved_events,
        stick_steps: a.stick_steps + b.stick_steps,
        plant_steps: a.plant_steps + b.plant_steps,
    }
}

/// Runs one phase with `controller` (not reset), the same loop as [`crate::run`]: measure,
/// command (not at the last instant), record, step. Returns the final state.
fn run_phase(
    model: &Model,
    arm: GrippingArm,
    controller: &mut dyn Controller,
    phase: &mut Stats,
    whole: &mut Stats,
    trace: &mut Option<Vec<CrossingSample>>,
) -> Data {
    let mut d = model.make_data();
    let mut cmd = Command {
        forearm_speed: 0.0,
        fault: None,
    };
    for k in 0..=model.periods {
        let (m, o) = model.measure_observe(&mut d);
        if k < model.periods {
            cmd = controller.step(&m);
            if cmd.fault.is_some() {
                phase.faults += 1;
                whole.faults += 1;
            }
        }
        // Physical joints: in phase 2 the simulator's forearm is the rear arm.
        let (th1, th5) = match arm {
            GrippingArm::Forearm => (o.forearm_pitch, o.rear_pitch),
            GrippingArm::Rear => (o.rear_pitch, o.forearm_pitch),
        };
        let x = CrossingSample {
            time: o.time,
            phase: match arm {
                GrippingArm::Forearm => 1,
                GrippingArm::Rear => 2,
            },
            gripping_arm: arm,
            body_offset: o.body_offset,
            measured_offset: m.body_offset,
            swing_angle: o.swing_angle,
            forearm_pitch: th1,
            rear_pitch: th5,
            pitch_speed_command: cmd.forearm_speed,
            wind_force: o.wind_force,
            friction_torque: o.friction_torque,
            contact: o.contact.code(),
            gains: controller.gains_in_use().map(|g| (g.kp, g.ki, g.kd)),
        };
        phase.push(&x, o.forearm_rate);
        // The switch instant is phase 1's last and phase 2's first: count it once.
        if !(arm == GrippingArm::Rear && k == 0) {
            whole.push(&x, o.forearm_rate);
        }
        if let Some(t) = trace.as_mut() {
            t.push(x);
        }
        if k < model.periods {
            model.step(&mut d, cmd.forearm_speed);
        }
    }
    d
}

/// Runs the whole crossing with one `controller` (reset once, at the start). With
/// `record`, every control instant of both phases is kept (bounded like
/// [`crate::try_run`]). Errors: a trace too long to keep, or a forearm plan that leaves
/// the forearm's range from the pose the switch reaches.
pub fn run_crossing(
    crossing: &Crossing,
    controller: &mut dyn Controller,
    record: bool,
) -> Result<CrossingResult, SimError> {
    let (m1, t2) = (&crossing.rear_phase, &crossing.forearm_template);
    let mut trace = if record {
        let n = m1.periods + t2.periods + 2;
        if n > MAX_RECORDED_SAMPLES {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "the whole crossing records {n} samples; a recorded run keeps at most {MAX_RECORDED_SAMPLES}: shorten duration or plan.forearm_crossing.duration, or lower integration.control_rate"
                ),
            ));
        }
        let mut v = Vec::new();
        v.try_reserve_exact(n).map_err(|_| {
            SimError::invalid(
                "duration",
                format!("cannot allocate a trace of {n} samples"),
            )
        })?;
        Some(v)
    } else {
        None
    };
    controller.reset();
    let mut whole = Stats::default();
    let mut s1 = Stats::default();
    let d1 = run_phase(
        m1,
        GrippingArm::Forearm,
        controller,
        &mut s1,
        &mut whole,
        &mut trace,
    );
    let end = m1.observe(&d1);
    let m2 = crossing.forearm_phase_at(end.forearm_pitch, end.body_tilt)?;
    let mut s2 = Stats::default();
    let d2 = run_phase(
        &m2,
        GrippingArm::Rear,
        controller,
        &mut s2,
        &mut whole,
        &mut trace,
    );
    let mut probe = m2.make_data();
    let start = m2.measure_observe(&mut probe).1;
    let switch = SwitchReport {
        time: end.time,
        body_offset_before: end.body_offset,
        body_offset_after: start.body_offset,
        body_tilt: end.body_tilt,
        forearm_pitch: end.forearm_pitch,
        rear_pitch_before: end.rear_pitch,
        slip_rate_before: end.slip_rate,
        contact_before: end.contact.code(),
    };
    let mut notes = crossing.notes.clone();
    let alignment = end.forearm_pitch - end.rear_pitch;
    if alignment.abs() > ALIGNMENT_NOTE {
        notes.push(format!(
            "at the switch the rear arm was {:.3}° away from the forearm's pitch (θ1 = {:.3}°, θ5 = {:.3}°); aligning it to put its wheel on the line is a jump the clamp is assumed to absorb",
            alignment.to_degrees(),
            end.forearm_pitch.to_degrees(),
            end.rear_pitch.to_degrees()
        ));
    }
    if end.contact != Contact::Stick {
        notes.push(format!(
            "the forearm's wheel was still slipping at the switch (ψ̇ = {:.3e} rad/s); the clamp of both wheels is assumed to stop it",
            end.slip_rate
        ));
    }
    let whole = whole.summary(add_counters(d1.counters, d2.counters));
    if whole.diverged {
        return Err(SimError::diverged(
            trace.iter().flatten().map(|x| (x.time, x.body_offset)),
        ));
    }
    Ok(CrossingResult {
        summary: CrossingSummary {
            whole,
            rear_phase: s1.summary(d1.counters),
            forearm_phase: s2.summary(d2.counters),
            switch,
            notes,
        },
        trace,
    })
}
