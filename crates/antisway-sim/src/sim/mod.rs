//! The simulator proper: an immutable [`Model`] (robot, plan, environment, sensors,
//! servo, rates) and a mutable [`Data`] (the state), MuJoCo-style. One call of
//! [`Model::step`] advances one control period with the forearm speed command held.
//!
//! Here: the model, the data and one control period ([`Model::step`]). The parts, in the
//! order a control period meets them:
//! - `sensor`: what the plant shows ([`Model::observe`]) and what the sensor reads
//!   ([`Model::measure`]);
//! - `servo`: the forearm joint's motion under the held speed command;
//! - `schedule`: the time-only inputs tabulated on every stage time;
//! - `fast`: the common period, whose plant steps stick or slip throughout;
//! - `events`: the general plant step, which locates breakaways and zeros of ψ̇;
//! - `stage`: the equation's right-hand side at one integration stage, and RK4;
//! - `run`: the whole control loop ([`run`], [`try_run`]) and its statistics.

use antisway_control::{Command, Controller, JointLimits, Measurement};
use antisway_model::Robot;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use crate::dynamics::{sincos, Anchor, JointState, Joints, SwingCoefficients};
use crate::env::{stream, Friction, Table, Wind};
use crate::plan::Trajectory;
use crate::SimError;

mod events;
mod fast;
mod run;
mod schedule;
mod sensor;
mod servo;
mod stage;
#[cfg(test)]
mod tests;

// The parts share their items within `sim` (each is `pub(super)`): a part reads the others'
// through `use super::*`.
use events::*;
use fast::*;
use run::*;
pub use run::{run, try_run, RunResult, Sample, Summary, MAX_RECORDED_SAMPLES};
use schedule::*;
use sensor::SensorKnown;
use servo::*;
use stage::*;

/// The forearm pitch servo: first-order speed lag, speed and angle limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Servo {
    /// Speed lag time constant (s); 0: the joint takes the commanded speed at once.
    pub time_constant: f64,
    /// Largest |ω| (rad/s); larger commands are clipped and counted.
    pub max_speed: f64,
    /// Hard stops of θ1 (rad).
    pub min_angle: f64,
    pub max_angle: f64,
}

/// The angle sensor and the upper computer's δ estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Sensor {
    /// Standard deviation of white noise on β (rad).
    pub noise_std: f64,
    /// Constant bias on β (rad).
    pub bias: f64,
    /// Resolution (rad, 0 = none): β is rounded to a multiple of it.
    pub quantisation: f64,
    /// Delay of β in whole control periods.
    pub latency_periods: usize,
    /// Time constant of the first-order filter on the difference quotient of δ (s).
    pub rate_filter_time: f64,
}

impl Sensor {
    pub fn ideal() -> Self {
        Sensor {
            noise_std: 0.0,
            bias: 0.0,
            quantisation: 0.0,
            latency_periods: 0,
            rate_filter_time: 0.0,
        }
    }

    /// No bias, noise, quantisation or latency: the sensor gives δ itself.
    pub fn is_ideal(&self) -> bool {
        self.bias == 0.0
            && self.noise_std == 0.0
            && self.quantisation == 0.0
            && self.latency_periods == 0
    }
}

/// Friction state of the wheel–line contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Contact {
    /// The forearm's absolute angle ψ is held by static friction.
    Stick,
    /// Sliding with ψ̇ of this sign (+1 counter-clockwise, −1 clockwise).
    Slip(i8),
}

impl Contact {
    /// 0 stick, ±1 slip direction (as written to run.csv).
    pub fn code(self) -> i8 {
        match self {
            Contact::Stick => 0,
            Contact::Slip(s) => s,
        }
    }
}

/// Everything fixed about one simulated crossing.
#[derive(Debug)]
pub struct Model {
    pub robot: Robot,
    pub(crate) coeffs: SwingCoefficients,
    pub rear_plan: Trajectory,
    pub initial_forearm_pitch: f64,
    pub initial_body_tilt: f64,
    pub friction: Friction,
    /// Viscous swing damping on the forearm's slip rate ψ̇ (N·m·s/rad).
    pub damping: f64,
    pub wind: Wind,
    pub servo: Servo,
    pub sensor: Sensor,
    /// Control period T (s) and plant steps per period.
    pub control_period: f64,
    pub substeps: usize,
    /// Number of control periods in the run.
    pub periods: usize,
    /// Time of the first control instant (s): control instant k is at
    /// `start_time + k·control_period`. 0 for a scenario; a later phase of a crossing
    /// (one that continues another model's run) starts where that one ended.
    pub start_time: f64,
    pub seed: u64,
    /// Times at which an input jumps (s), sorted.
    pub breaks: Vec<f64>,
    /// The time-only inputs (rear-arm plan, wind, friction level) tabulated on the plant
    /// steps' stage times, built at the first run and shared by every run of this model.
    pub(crate) schedule: std::sync::OnceLock<Option<std::sync::Arc<Schedule>>>,
}

impl Clone for Model {
    /// A copy without the cached schedule: a clone is usually changed before it runs.
    fn clone(&self) -> Self {
        Model {
            robot: self.robot.clone(),
            coeffs: self.coeffs,
            rear_plan: self.rear_plan.clone(),
            initial_forearm_pitch: self.initial_forearm_pitch,
            initial_body_tilt: self.initial_body_tilt,
            friction: self.friction.clone(),
            damping: self.damping,
            wind: self.wind.clone(),
            servo: self.servo,
            sensor: self.sensor,
            control_period: self.control_period,
            substeps: self.substeps,
            periods: self.periods,
            start_time: self.start_time,
            seed: self.seed,
            breaks: self.breaks.clone(),
            schedule: std::sync::OnceLock::new(),
        }
    }
}

/// The changing state of one run.
#[derive(Clone, Debug)]
pub struct Data {
    /// Control periods done; time = periods_done·T.
    pub periods_done: usize,
    pub time: f64,
    /// ψ = φ − θ1 (rad): the forearm's absolute angle about the line.
    pub forearm_angle: f64,
    /// L (kg·m²/s): angular momentum about the line.
    pub momentum: f64,
    pub contact: Contact,
    /// θ1 (rad) and θ̇1 (rad/s).
    pub forearm_pitch: f64,
    pub forearm_rate: f64,
    /// The forearm speed the servo is following in the current period (after its limits).
    pub servo_target: f64,
    /// Friction torque (N·m) at the end of the last step (the wind force now is
    /// [`Model::observe`]'s `wind_force`).
    pub friction_torque: f64,
    /// ψ̇ (rad/s) at the end of the last step.
    pub slip_rate: f64,
    /// Exact sin/cos of θ1, θ5 and φ at nearby angles, so most steps need no libm call.
    anchors: [Anchor; 3],
    pub counters: Counters,
    /// The fast path's per-run constants and its cache of the last plant step's end.
    fast: FastPath,
    plan_hint: usize,
    rng: ChaCha8Rng,
    delay: Vec<f64>,
    delay_head: usize,
    prev_offset: Option<f64>,
    rate_estimate: f64,
}

/// Things worth reporting that happened during the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    /// Control periods in which the command |ω| was at the servo's speed limit or above it
    /// (clipped here). At it counts too: the controllers limit their own command to the
    /// joint's speed, so a controller sitting at its limit never reached "above".
    pub speed_saturations: usize,
    /// Times θ1 hit a hard stop.
    pub angle_limit_hits: usize,
    /// Stick → slip and slip → stick transitions.
    pub breakaways: usize,
    pub sticks: usize,
    /// Slip reversals without sticking.
    pub reversals: usize,
    /// Plant steps whose friction events could not be resolved within the event budget
    /// (the rest of the step was integrated without event location).
    pub unresolved_events: usize,
    /// Plant steps spent sticking.
    pub stick_steps: usize,
    pub plant_steps: usize,
}

/// What can be read from the plant at an instant (true values, not measured).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Observation {
    pub time: f64,
    /// δ (m).
    pub body_offset: f64,
    /// β (rad) = asin(δ / l8).
    pub swing_angle: f64,
    /// φ (rad).
    pub body_tilt: f64,
    /// θ1 (rad), θ̇1 (rad/s), θ5 (rad).
    pub forearm_pitch: f64,
    pub forearm_rate: f64,
    pub rear_pitch: f64,
    /// ψ̇ (rad/s): the forearm's slip rate on the line.
    pub slip_rate: f64,
    pub contact: Contact,
    pub friction_torque: f64,
    pub wind_force: f64,
}

impl Model {
    /// The limits a controller must honour for this plant.
    pub fn joint_limits(&self) -> JointLimits {
        JointLimits {
            max_speed: self.servo.max_speed,
            min_angle: self.servo.min_angle,
            max_angle: self.servo.max_angle,
        }
    }

    /// Simulated duration (s).
    pub fn duration(&self) -> f64 {
        self.periods as f64 * self.control_period
    }

    /// Fresh state at t = 0: joints still at the plan's start, the wheel sticking.
    pub fn make_data(&self) -> Data {
        let mut hint = 0;
        let rear = self.rear_plan.eval(self.start_time, &mut hint);
        let forearm = JointState {
            angle: self.initial_forearm_pitch,
            rate: 0.0,
            accel: 0.0,
        };
        let j = Joints::new(forearm, rear);
        let phi = self.initial_body_tilt;
        let (s, c) = sincos(phi);
        let terms = self.coeffs.terms(&j, s, c);
        let mut d = Data {
            periods_done: 0,
            time: self.start_time,
            forearm_angle: phi - forearm.angle,
            momentum: terms.arm_momentum + terms.inertia * forearm.rate,
            contact: Contact::Stick,
            forearm_pitch: forearm.angle,
            forearm_rate: 0.0,
            servo_target: 0.0,
            friction_torque: 0.0,
            slip_rate: 0.0,
            anchors: [
                Anchor::new(forearm.angle),
                Anchor::new(rear.angle),
                Anchor::new(phi),
            ],
            counters: Counters::default(),
            fast: FastPath::new(self),
            plan_hint: hint,
            rng: stream(self.seed, 3),
            delay: vec![0.0; self.sensor.latency_periods + 1],
            delay_head: 0,
            prev_offset: None,
            rate_estimate: 0.0,
        };
        let t0 = self.start_time;
        let need = self.needed_torque(&j, t0, d.forearm_angle, (t0, t0));
        d.friction_torque = need;
        d
    }
}

impl Model {
    /// Advances one control period holding the forearm speed command `forearm_speed` (rad/s).
    pub fn step(&self, d: &mut Data, forearm_speed: f64) {
        // Moved out for the period (no reference count traffic), put back below.
        let schedule = d.fast.schedule.take();
        let (t0, t1) = self.period_times(d.periods_done);
        let jump = self.breaks.iter().any(|&x| breaks_inside(x, t0, t1));
        self.step_inline(d, schedule.as_deref(), forearm_speed, (t0, t1), jump, false);
        d.fast.schedule = schedule;
    }

    /// The start and end times of control period `k`.
    #[inline(always)]
    pub(super) fn period_times(&self, k: usize) -> (f64, f64) {
        let period = self.control_period;
        (
            self.start_time + k as f64 * period,
            self.start_time + (k + 1) as f64 * period,
        )
    }

    /// [`Model::step`], inlined into the run loop; `sch`: the schedule, moved out of `d`
    /// for the whole run; `(t0, t1)`: [`Model::period_times`] of `d.periods_done`; `jump`:
    /// whether an input jumps inside the period (a break `x` with [`breaks_inside`]);
    /// `common`: the fast path is known on, with one plant step per period (else `d` and
    /// the model say).
    #[inline(always)]
    fn step_inline(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        forearm_speed: f64,
        (t0, t1): (f64, f64),
        jump: bool,
        common: bool,
    ) {
        let period = self.control_period;
        let mut target = forearm_speed;
        // A command strictly inside the speed limit is finite and kept as it is: one test
        // for it (the two below give it unchanged; NaN is not inside).
        let inside = target.abs() < self.servo.max_speed;
        if !inside {
            if !target.is_finite() {
                target = 0.0;
            }
            if target.abs() >= self.servo.max_speed {
                d.counters.speed_saturations += 1;
                target = target.clamp(-self.servo.max_speed, self.servo.max_speed);
            }
        }
        let mut angle0 = d.forearm_pitch;
        let mut rate0 = d.forearm_rate;
        // At a hard stop the joint does not move further into it.
        if (angle0 >= self.servo.max_angle && target > 0.0)
            || (angle0 <= self.servo.min_angle && target < 0.0)
        {
            target = 0.0;
            if rate0 * (angle0 - 0.5 * (self.servo.min_angle + self.servo.max_angle)) > 0.0 {
                rate0 = 0.0;
            }
            angle0 = angle0.clamp(self.servo.min_angle, self.servo.max_angle);
        }
        d.servo_target = target;
        let seg = ServoSegment {
            t0,
            angle0,
            rate0,
            target,
            time_constant: self.servo.time_constant,
        };
        // The common period: no hard stop reached and no input jump inside it.
        let end = if common || self.substeps == 1 {
            seg.at_lag(self.control_period, &d.fast.exps3[2])
        } else {
            seg.at_exp(self.control_period, d.fast.exps[2 * self.substeps])
        };
        if (common || d.fast.enabled)
            && end.angle <= self.servo.max_angle
            && end.angle >= self.servo.min_angle
            && !jump
        {
            // The joint's state at the period's end, written first (the plant steps do not
            // read it): `end` need not outlive them.
            d.forearm_pitch = end.angle;
            d.forearm_rate = end.rate;
            self.step_fast(d, sch, &seg, t0, t1, common);
            d.periods_done += 1;
            d.time = t1;
            return;
        }
        // Does θ1 reach a hard stop within the period? Then split there.
        let end = seg.at(t1);
        let mut segments: [(ServoSegment, f64, f64); 2] = [(seg, t0, t1), (seg, t1, t1)];
        let mut n_seg = 1;
        let stop = if end.angle > self.servo.max_angle {
            Some(self.servo.max_angle)
        } else if end.angle < self.servo.min_angle {
            Some(self.servo.min_angle)
        } else {
            None
        };
        if let Some(lim) = stop {
            d.counters.angle_limit_hits += 1;
            let (mut a, mut b) = (t0, t1);
            let above = lim > angle0;
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                let beyond = if above {
                    seg.at(m).angle >= lim
                } else {
                    seg.at(m).angle <= lim
                };
                if beyond {
                    b = m
                } else {
                    a = m
                }
            }
            let held = ServoSegment {
                t0: b,
                angle0: lim,
                rate0: 0.0,
                target: 0.0,
                time_constant: 0.0,
            };
            segments = [(seg, t0, b), (held, b, t1)];
            n_seg = 2;
        }
        for &(sg, ta, tb) in &segments[..n_seg] {
            if tb <= ta {
                continue;
            }
            // Inputs that jump (a step-edged wind) start a new plant step at the jump.
            let mut a = ta;
            for &brk in self
                .breaks
                .iter()
                .filter(|&&x| x > ta + 1e-12 && x < tb - 1e-12)
            {
                self.integrate(d, &sg, a, brk, period);
                a = brk;
            }
            self.integrate(d, &sg, a, tb, period);
        }
        let (last, _, _) = segments[n_seg - 1];
        let js = last.at(t1);
        d.forearm_pitch = js.angle;
        d.forearm_rate = js.rate;
        d.periods_done += 1;
        d.time = t1;
    }

    /// Plant steps of at most T/substeps from ta to tb.
    fn integrate(&self, d: &mut Data, seg: &ServoSegment, ta: f64, tb: f64, period: f64) {
        let n = (((tb - ta) / period) * self.substeps as f64 - 1e-9)
            .ceil()
            .max(1.0) as usize;
        let h = (tb - ta) / n as f64;
        for i in 0..n {
            self.plant_step(d, seg, ta + i as f64 * h, h, None);
        }
    }
}

/// Whether the input jump at `x` lies inside the period (t0, t1) (not at its ends).
#[inline(always)]
pub(super) fn breaks_inside(x: f64, t0: f64, t1: f64) -> bool {
    x > t0 + 1e-12 && x < t1 - 1e-12
}

/// The model's breaks for one run, sorted, and a cursor past those that lie before every
/// period still to come: the run's periods come in order, so (t0 + 1e-12 never decreasing)
/// a break at or before one period's start is at or before every later one's, and the
/// first one left is the only one to compare with the period's end.
pub(super) struct BreakCursor {
    sorted: Vec<f64>,
    next: usize,
}

impl BreakCursor {
    pub(super) fn new(breaks: &[f64]) -> Self {
        let mut sorted: Vec<f64> = breaks.iter().copied().filter(|x| !x.is_nan()).collect();
        sorted.sort_by(f64::total_cmp);
        BreakCursor { sorted, next: 0 }
    }

    /// `breaks.iter().any(|&x| breaks_inside(x, t0, t1))`, for periods in increasing order.
    #[inline(always)]
    pub(super) fn inside(&mut self, t0: f64, t1: f64) -> bool {
        let lo = t0 + 1e-12;
        while self.next < self.sorted.len() && self.sorted[self.next] <= lo {
            self.next += 1;
        }
        self.next < self.sorted.len() && self.sorted[self.next] < t1 - 1e-12
    }
}

impl Model {
    /// Mechanical energy ½Jφ̇² + V (J) — meaningful when the joints are still.
    pub fn energy(&self, d: &Data) -> f64 {
        let mut hint = 0;
        let rear = self.rear_plan.eval(d.time, &mut hint);
        let forearm = JointState {
            angle: d.forearm_pitch,
            rate: d.forearm_rate,
            accel: 0.0,
        };
        let j = Joints::new(forearm, rear);
        let (s, c) = sincos(d.forearm_angle + d.forearm_pitch);
        let terms = self.coeffs.terms(&j, s, c);
        let phidot = (d.momentum - terms.arm_momentum) / terms.inertia;
        0.5 * terms.inertia * phidot * phidot + self.coeffs.potential_energy(&j, s, c)
    }
}

impl Model {
    /// Swing stiffness k = −dτ_g/dφ (N·m/rad) and inertia J (kg·m²) at the start pose.
    pub fn swing_stiffness_and_inertia(&self) -> (f64, f64) {
        let mut hint = 0;
        let j = Joints::new(
            JointState {
                angle: self.initial_forearm_pitch,
                rate: 0.0,
                accel: 0.0,
            },
            self.rear_plan.eval(self.start_time, &mut hint),
        );
        let e: f64 = 1e-6;
        let k = -(self.coeffs.gravity_torque(&j, e.sin(), e.cos())
            - self.coeffs.gravity_torque(&j, (-e).sin(), (-e).cos()))
            / (2.0 * e);
        (k, self.coeffs.inertia(&j))
    }

    /// Distance of the box centre below the line at the start pose (m): |dδ/dφ|.
    pub fn box_depth(&self) -> f64 {
        let (s, c) = sincos(self.initial_forearm_pitch);
        self.coeffs.line_to_box(s, c)
    }
}
