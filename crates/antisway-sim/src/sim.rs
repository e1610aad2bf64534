//! The simulator proper: an immutable [`Model`] (robot, plan, environment, sensors,
//! servo, rates) and a mutable [`Data`] (the state), MuJoCo-style. One call of
//! [`Model::step`] advances one control period with the forearm speed command held.

use antisway_control::{Command, Controller, JointLimits, Measurement};
use antisway_model::Robot;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

use crate::dynamics::{sincos, Anchor, JointState, Joints, SwingCoefficients};
use crate::env::{stream, Friction, Wind};
use crate::plan::Trajectory;
use crate::SimError;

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

/// What the fast slip step did.
#[derive(Clone, Copy, Debug)]
enum FastSlip {
    /// Took the step.
    Taken,
    /// Left it to the general step.
    General,
    /// Integrated the whole step and found ψ̇ changing sign: ψ and ψ̇ at its end.
    Event { psi: f64, rate: f64 },
}

/// The inputs that depend on time only, at one stage time of a plant step.
#[derive(Clone, Copy, Debug)]
struct TimeInputs {
    /// θ5, θ̇5, θ̈5 and sin/cos θ5.
    rear: JointState,
    sin5: f64,
    cos5: f64,
    /// Wind force (N), read inside the plant step the stage belongs to.
    wind: f64,
    /// Friction level factor (1 without a profile).
    friction: f64,
}

/// See [`Model::schedule`]: the rear-arm plan, the wind and the friction level at every
/// stage time of every plant step of the run (stage q = 2i start, 2i + 1 middle, 2i + 2 end
/// of plant step i). A step's start and the previous step's end share the plan entry; the
/// wind has its own entry per stage and step because a step-edged wind is read inside
/// the step (so the entries at a shared instant may differ).
#[derive(Debug)]
pub(crate) struct Schedule {
    /// What the tables were made from: a model whose public fields were changed after its
    /// first run (or a changed clone of it) does not match, and evaluates its inputs directly.
    key: ScheduleKey,
    /// θ5, θ̇5, θ̈5, sin θ5, cos θ5 at stage q (shared with every model of a clone of
    /// the same trajectory on the same grid).
    rear: crate::plan::RearTable,
    /// Wind force at (start, middle, end) of plant step i; empty: no wind.
    wind: Vec<[f64; 3]>,
    /// Friction factor at stage q; empty: constant 1.
    friction: Vec<f64>,
}

/// The model's fields a [`Schedule`] depends on.
#[derive(Clone, Debug, PartialEq)]
struct ScheduleKey {
    start_time: f64,
    control_period: f64,
    substeps: usize,
    periods: usize,
    rear_plan: Trajectory,
    wind: Wind,
    friction: Friction,
}

impl ScheduleKey {
    /// Whether `m` has the fields this key was made from (compared in place, no copies).
    fn matches(&self, m: &Model) -> bool {
        self.start_time == m.start_time
            && self.control_period == m.control_period
            && self.substeps == m.substeps
            && self.periods == m.periods
            && self.rear_plan == m.rear_plan
            && self.wind == m.wind
            && self.friction == m.friction
    }

    fn of(m: &Model) -> Self {
        ScheduleKey {
            start_time: m.start_time,
            control_period: m.control_period,
            substeps: m.substeps,
            periods: m.periods,
            rear_plan: m.rear_plan.clone(),
            wind: m.wind.clone(),
            friction: m.friction.clone(),
        }
    }
}

/// Longest run (plant steps) whose inputs are tabulated: 2 M steps ≈ 160 MB of plan entries.
const MAX_SCHEDULED_STEPS: usize = 2_000_000;

impl Schedule {
    fn build(m: &Model) -> Option<Schedule> {
        let n = m.substeps.max(1);
        let steps = m.periods.checked_mul(n)?;
        if steps > MAX_SCHEDULED_STEPS {
            return None;
        }
        let h = m.control_period / n as f64;
        let eps = 1e-9 * h;
        let grid = (
            m.start_time.to_bits(),
            m.control_period.to_bits(),
            n,
            m.periods,
        );
        let rear = m.rear_plan.table(grid, || {
            let mut rear = Vec::with_capacity(2 * steps + 1);
            let mut hint = 0;
            // sin/cos θ5 by the series about an anchor set from libm (as in the run
            // itself): the plan moves slowly, so libm is called about once per 5 mrad.
            let mut anchor = Anchor::new(m.rear_plan.eval(m.start_time, &mut hint).angle);
            let mut push = |t: f64, rear: &mut Vec<[f64; 5]>| {
                let r = m.rear_plan.eval(t, &mut hint);
                let (s5, c5) = Anchor::near_or_new(&mut anchor, r.angle).at(r.angle);
                rear.push([r.angle, r.rate, r.accel, s5, c5]);
            };
            for i in 0..steps {
                let (ta, tm, tb) = m.stage_times(i, n, h);
                if i == 0 {
                    push(ta, &mut rear);
                }
                push(tm, &mut rear);
                push(tb, &mut rear);
            }
            rear
        });
        let windy = m.wind.sign != 0.0;
        let profiled = m.friction.profile.is_some();
        // Sized up front: a sweep builds these for every sample (megabytes, no regrowth).
        let mut wind = Vec::with_capacity(if windy { steps } else { 0 });
        let mut friction = Vec::with_capacity(if profiled { 2 * steps + 1 } else { 0 });
        if windy || profiled {
            for i in 0..steps {
                let (ta, tm, tb) = m.stage_times(i, n, h);
                if profiled {
                    if i == 0 {
                        friction.push(m.friction.factor(ta));
                    }
                    friction.push(m.friction.factor(tm));
                    friction.push(m.friction.factor(tb));
                }
                if windy {
                    let (a, b) = (ta + eps, tb - eps);
                    wind.push([
                        m.wind.force(ta.clamp(a, b)),
                        m.wind.force(tm.clamp(a, b)),
                        m.wind.force(tb.clamp(a, b)),
                    ]);
                }
            }
        }
        Some(Schedule {
            key: ScheduleKey::of(m),
            rear,
            wind,
            friction,
        })
    }

    /// The three stages of plant step `i` (one bounds check per table, not one per stage).
    #[inline(always)]
    fn step_at(&self, i: usize) -> [TimeInputs; 3] {
        let q = 2 * i;
        let rear = &self.rear[q..q + 3];
        let wind = if self.wind.is_empty() {
            [0.0; 3]
        } else {
            self.wind[i]
        };
        let friction = if self.friction.is_empty() {
            [1.0; 3]
        } else {
            let f = &self.friction[q..q + 3];
            [f[0], f[1], f[2]]
        };
        core::array::from_fn(|s| TimeInputs::from_row(rear[s], wind[s], friction[s]))
    }

    /// Stage `stage` (0 start, 1 middle, 2 end) of plant step `i`.
    #[inline(always)]
    fn at(&self, i: usize, stage: usize) -> TimeInputs {
        let q = 2 * i + stage;
        let wind = if self.wind.is_empty() {
            0.0
        } else {
            self.wind[i][stage]
        };
        let friction = if self.friction.is_empty() {
            1.0
        } else {
            self.friction[q]
        };
        TimeInputs::from_row(self.rear[q], wind, friction)
    }
}

impl TimeInputs {
    /// From a row of the rear-arm table (θ5, θ̇5, θ̈5, sin θ5, cos θ5), the wind force and
    /// the friction level.
    #[inline(always)]
    fn from_row(r: [f64; 5], wind: f64, friction: f64) -> Self {
        TimeInputs {
            rear: JointState {
                angle: r[0],
                rate: r[1],
                accel: r[2],
            },
            sin5: r[3],
            cos5: r[4],
            wind,
            friction,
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
    /// Control periods in which |ω| was above the servo's speed limit (clipped).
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

/// The forearm's motion over a time interval: first-order approach of the rate to
/// `target` from (angle0, rate0) at t0, exact.
#[derive(Clone, Copy, Debug)]
struct ServoSegment {
    t0: f64,
    angle0: f64,
    rate0: f64,
    target: f64,
    time_constant: f64,
}

impl ServoSegment {
    #[inline]
    fn at(&self, t: f64) -> JointState {
        let u = t - self.t0;
        if self.time_constant <= 0.0 || self.rate0 == self.target {
            return self.at_exp(u, 0.0);
        }
        // θ̇1 = ω0·e + ω·(1 − e), not ω + (ω0 − ω)·e: exactly ω0 at the segment's start, so
        // a period's first step finds the joint where the last one left it and reuses that
        // step's end inputs (see `slip_step_fast`).
        self.at_exp(u, exp_of_negative(-u / self.time_constant))
    }
}

impl ServoSegment {
    /// [`ServoSegment::at`] at `u` = t − t0 with e = exp(−u/τ) given.
    #[inline(always)]
    fn at_exp(&self, u: f64, e: f64) -> JointState {
        if self.time_constant <= 0.0 || self.rate0 == self.target {
            return JointState {
                angle: self.target.mul_add(u, self.angle0),
                rate: self.target,
                accel: 0.0,
            };
        }
        let tau = self.time_constant;
        // Affine in the target ω (the controller's command, the last input to arrive):
        // θ1 = θ0 + ω0·τ(1 − e) + ω·(u − τ(1 − e)), θ̇1 = ω0·e + ω·(1 − e) (exactly ω0 at
        // u = 0), θ̈1 = (ω − ω0)·e/τ — one multiply-add each after ω.
        let lag = tau * (1.0 - e);
        let ke = e / tau;
        JointState {
            angle: self
                .target
                .mul_add(u - lag, self.rate0.mul_add(lag, self.angle0)),
            rate: self.target.mul_add(1.0 - e, self.rate0 * e),
            accel: self.target.mul_add(ke, -(self.rate0 * ke)),
        }
    }
}

/// e^x for the servo's lag inside a control period: a Taylor polynomial for the small
/// −x of the event searches (x ∈ [−1/8, 0]: the terms beyond x¹¹/11! are below 3e-20 of the
/// sum, so the result is e^x to rounding, like libm's within an ulp), libm elsewhere. The
/// searches evaluate the servo at a few arbitrary instants per event; the fast path takes
/// its exponentials from a table.
#[inline(always)]
fn exp_of_negative(x: f64) -> f64 {
    if !(-0.125..=0.0).contains(&x) {
        return exp_elsewhere(x);
    }
    const C: [f64; 12] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
    ];
    let mut p = C[11];
    for &c in C[..11].iter().rev() {
        p = p.mul_add(x, c);
    }
    p
}

/// libm's e^x out of line: inline, LLVM computes the pure `exp` ahead of the range check
/// (speculation), which put a libm call back into every general step.
#[cold]
#[inline(never)]
fn exp_elsewhere(x: f64) -> f64 {
    x.exp()
}

/// What makes the common control period cheap (see [`Model::step_fast`]): the servo's
/// exponentials at the plant steps' stage offsets, computed once per run, and the stage
/// inputs at the end of the last plant step, which are those at the start of the next.
#[derive(Clone, Debug)]
struct FastPath {
    /// Plant step h = T / substeps (s).
    step: f64,
    /// exp(−k·h/2 / τ) for k = 0 ..= 2·substeps (the servo's lag at every stage time).
    exps: Vec<f64>,
    /// Stage inputs at the end of the last plant step, and that instant (s; NaN if the
    /// step was not taken by the fast path, so that nothing matches it).
    end: StageInputs,
    end_time: f64,
    /// The model's schedule, if it is valid for the model as it is now.
    schedule: Option<std::sync::Arc<Schedule>>,
    /// Off only in tests that compare the fast path with the general step.
    enabled: bool,
    /// The forearm joint and the time-only inputs at the start of a slipping step the fast
    /// path hands to the general step (set just before the call, taken by it): its start
    /// inputs from these instead of from the plan, the servo and the environment again.
    handover: Option<(JointState, TimeInputs)>,
    /// A zero of ψ̇ taken by Taylor's formula from the first trial ([`Model::taylor_to_root`]);
    /// off only in a test that compares it with a further trial.
    root_by_taylor: bool,
    /// The last sin/cos of the body tilt taken from the tilt anchor (see [`TiltCache`]).
    tilt: TiltCache,
    /// No bias, noise, quantisation or latency: the sensor gives δ itself.
    ideal_sensor: bool,
    /// 1/T (1/s) and the gain T/(T_f + T) of the rate filter on δ's difference quotient.
    inv_period: f64,
    rate_gain: f64,
    /// The general plant step runs its AVX2 + FMA build: true only where the CPU has both
    /// (a test runs the portable build on such a CPU to compare the two).
    fma: bool,
}

impl FastPath {
    fn new(m: &Model) -> Self {
        let n = m.substeps.max(1);
        let step = m.control_period / n as f64;
        let tau = m.servo.time_constant;
        let exps = (0..=2 * n)
            .map(|k| {
                if tau > 0.0 {
                    (-(k as f64 * 0.5 * step) / tau).exp()
                } else {
                    0.0
                }
            })
            .collect();
        let t = m.control_period;
        FastPath {
            step,
            exps,
            end: StageInputs::default(),
            end_time: f64::NAN,
            schedule: m.valid_schedule(),
            enabled: true,
            handover: None,
            root_by_taylor: true,
            tilt: TiltCache::EMPTY,
            ideal_sensor: m.sensor.bias == 0.0
                && m.sensor.noise_std == 0.0
                && m.sensor.quantisation == 0.0
                && m.sensor.latency_periods == 0,
            inv_period: 1.0 / t,
            rate_gain: t / (m.sensor.rate_filter_time + t),
            fma: fused_multiply_add(),
        }
    }
}

/// sin and cos of the body tilt φ as the tilt anchor gave them, with the anchor's origin:
/// the control instant's observation, the next plant step's start and a sticking step's
/// end are often the same φ about the same anchor, and then the same bits (an anchor is
/// only ever set from libm, so one origin means one anchor).
#[derive(Clone, Copy, Debug)]
struct TiltCache {
    tilt: f64,
    origin: f64,
    sin: f64,
    cos: f64,
}

impl TiltCache {
    const EMPTY: TiltCache = TiltCache {
        tilt: f64::NAN,
        origin: f64::NAN,
        sin: f64::NAN,
        cos: f64::NAN,
    };

    /// sin φ, cos φ about `anchor` if the cache holds them.
    #[inline(always)]
    fn holds(&self, anchor: &Anchor, phi: f64) -> Option<(f64, f64)> {
        (self.tilt == phi && self.origin == anchor.origin()).then_some((self.sin, self.cos))
    }

    /// sin φ, cos φ about `anchor`, from the cache if it holds them.
    #[inline(always)]
    fn get(&self, anchor: &Anchor, phi: f64) -> (f64, f64) {
        self.holds(anchor, phi).unwrap_or_else(|| anchor.at(phi))
    }

    #[inline(always)]
    fn set(&mut self, anchor: &Anchor, phi: f64, (sin, cos): (f64, f64)) {
        *self = TiltCache {
            tilt: phi,
            origin: anchor.origin(),
            sin,
            cos,
        };
    }
}

const EVENT_BUDGET: usize = 12;

/// Largest tilt change |Δ| (rad) within a plant step for the short series of
/// [`Rotated::rhs`]: sin Δ to Δ³ and cos Δ to Δ⁴ err by Δ⁵/120 < 9e-18 and Δ⁶/720 < 2e-21
/// here. Steps that turn the body further take the general step.
const ROTATED_REACH: f64 = 1e-3;
/// ROTATED_REACH², compared with the Δ² each stage has anyway.
const ROTATED_REACH_SQUARED: f64 = ROTATED_REACH * ROTATED_REACH;

/// One stage of the fast slip step (see [`Model::rotated`]).
#[derive(Clone, Copy, Debug)]
struct Rotated {
    cos_part: f64,
    sin_part: f64,
    /// θ1 at the stage − θ1 at the step start (rad).
    pitch_offset: f64,
    momentum: f64,
    inv_inertia: f64,
    forearm_rate: f64,
    /// dir · kinetic friction torque (N·m).
    kinetic: f64,
}

impl Rotated {
    /// (ψ̇, L̇, Δ²) at ψ = ψ0 + `dpsi` and momentum `l`; `damping` = viscous + swing damping.
    #[inline(always)]
    fn rhs(&self, dpsi: f64, l: f64, damping: f64) -> (f64, f64, f64) {
        let delta = dpsi + self.pitch_offset;
        let d2 = delta * delta;
        const S3: f64 = 1.0 / 6.0;
        const C4: f64 = 1.0 / 24.0;
        let sd = (-d2 * S3).mul_add(delta, delta);
        let cd = (-d2).mul_add(d2.mul_add(-C4, 0.5), 1.0);
        let psidot = (l - self.momentum).mul_add(self.inv_inertia, -self.forearm_rate);
        let ldot = (-damping).mul_add(
            psidot,
            cd.mul_add(self.cos_part, sd.mul_add(self.sin_part, -self.kinetic)),
        );
        (psidot, ldot, d2)
    }
}

/// |needed torque| − limit below this (N·m) is a breakaway to rounding.
const BREAKAWAY_TORQUE_EPS: f64 = 1e-12;

/// Slip rates below this (rad/s) are rounding noise around an exact zero.
const SLIP_RATE_EPS: f64 = 1e-12;

/// The state-independent part of the right-hand side at one stage time.
#[derive(Clone, Copy, Debug, Default)]
struct StageInputs {
    j: Joints,
    inertia: f64,
    /// 1 / J.
    inv_inertia: f64,
    momentum: f64,
    sx: f64,
    sy: f64,
    bx: f64,
    by: f64,
    wind: f64,
    kinetic: f64,
}

/// The search for ψ̇ = 0 inside a slipping plant step: every trial integrates from the same
/// start (its inputs computed once); the last trial's (τ, ψ, end inputs) are kept.
struct SlipSearch<'a> {
    x0: &'a StageInputs,
    seg: &'a ServoSegment,
    t: f64,
    psi0: f64,
    l0: f64,
    dir: f64,
    /// ψ̇ at the start (rad/s).
    v0: f64,
    tol: f64,
    hint: usize,
    span: Span,
    tilt: Anchor,
    /// The last trial (none yet: nothing copied in).
    last: Option<Trial>,
}

/// Where a trial of a [`SlipSearch`] ended.
#[derive(Clone, Copy, Debug)]
struct Trial {
    tau: f64,
    psi: f64,
    /// L there, and L̇ where the trial's slope was computed (else NaN).
    momentum: f64,
    momentum_rate: f64,
    end: StageInputs,
}

impl StageInputs {
    /// ψ̇ = (L − h)/J − θ̇1 (rad/s) at momentum `l`, with 1/J.
    #[inline(always)]
    fn slip_rate_at(&self, l: f64) -> f64 {
        (l - self.momentum).mul_add(self.inv_inertia, -self.j.forearm.rate)
    }
}

/// Time span of the current plant step, for evaluating inputs that may jump at its ends.
type Span = (f64, f64);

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

    /// Joints with their sin/cos from the anchors (reset to exact values when far).
    #[inline(always)]
    fn joints_anchored(
        &self,
        seg: &ServoSegment,
        t: f64,
        hint: &mut usize,
        a: &mut [Anchor; 3],
    ) -> Joints {
        let f = seg.at(t);
        let r = self.rear_plan.eval(t, hint);
        let a1 = Anchor::near_or_new(&mut a[0], f.angle);
        let a5 = Anchor::near_or_new(&mut a[1], r.angle);
        Joints::near(f, r, &a1, &a5)
    }

    /// [`Model::needed_torque`] with the tilt's sin/cos from an anchor.
    #[inline(always)]
    fn needed_torque_with(&self, j: &Joints, t: f64, psi: f64, span: Span, tilt: &Anchor) -> f64 {
        let (ext, inertia, _) = self.torques(j, t, psi, span, tilt);
        self.coeffs.forearm_frame_momentum_rate(j, inertia) - ext
    }

    /// [`Model::needed_torque`] with the tilt's sin/cos from the anchors `a`.
    #[inline(always)]
    fn needed_torque_near(
        &self,
        j: &Joints,
        t: f64,
        psi: f64,
        span: Span,
        a: &mut [Anchor; 3],
    ) -> f64 {
        let tilt = Anchor::near_or_new(&mut a[2], psi + j.forearm.angle);
        self.needed_torque_with(j, t, psi, span, &tilt)
    }

    /// External torques other than friction and damping: gravity + wind (N·m), and J, h.
    #[inline(always)]
    fn torques(&self, j: &Joints, t: f64, psi: f64, span: Span, tilt: &Anchor) -> (f64, f64, f64) {
        let (s, c) = tilt.at(psi + j.forearm.angle);
        let terms = self.coeffs.terms(j, s, c);
        // The wind may jump at a step edge: evaluate it inside the current step so that a
        // whole step sees one side of the jump (edges are step boundaries, see `step`).
        let f = self.wind.force(t.clamp(span.0, span.1));
        let tw = if f == 0.0 {
            0.0
        } else {
            self.coeffs
                .wind_torque(j, s, c, f, self.wind.height_above_box)
        };
        (terms.gravity_torque + tw, terms.inertia, terms.arm_momentum)
    }

    /// Friction torque needed to hold ψ̇ = 0 (N·m).
    #[inline]
    fn needed_torque(&self, j: &Joints, t: f64, psi: f64, span: Span) -> f64 {
        let (ext, inertia, _) = self.torques(j, t, psi, span, &Anchor::new(psi + j.forearm.angle));
        self.coeffs.forearm_frame_momentum_rate(j, inertia) - ext
    }

    /// The static limit (N·m) at t.
    #[inline(always)]
    fn static_limit(&self, t: f64) -> f64 {
        self.friction.static_torque * self.friction.factor(t)
    }

    /// Everything at one stage time that does not depend on the swing state (ψ, L).
    #[inline(always)]
    fn stage_inputs(&self, j: Joints, t: f64, span: Span) -> StageInputs {
        let wind = self.wind.force(t.clamp(span.0, span.1));
        self.stage_of(j, wind, self.friction.factor(t))
    }

    /// The stage inputs of the joints `j` with the wind force (N) and friction level given.
    #[inline(always)]
    fn stage_of(&self, j: Joints, wind: f64, friction_level: f64) -> StageInputs {
        let (inertia, momentum, sx, sy) = self.coeffs.stage_terms(&j);
        let (bx, by) = self.coeffs.box_shape_from(j.sin1, j.cos1);
        StageInputs {
            inertia,
            inv_inertia: 1.0 / inertia,
            momentum,
            sx,
            sy,
            bx,
            by: by + self.wind.height_above_box,
            wind,
            kinetic: self.friction.kinetic_torque * friction_level,
            j,
        }
    }

    /// A slip stage's inputs with the gravity and wind torque written for the tilt
    /// φ0 + Δ about the step start's tilt φ0 (sin φ0 = `s0`, cos φ0 = `c0`). The torque of
    /// both is P·cos φ + Q·sin φ with P = −g·Σms_x + F·b_y and Q = g·Σms_y + F·b_x (the
    /// same terms as [`Model::stage_rhs`]), so by the addition theorem it is
    /// cos Δ·(P c0 + Q s0) + sin Δ·(Q c0 − P s0): per RK4 stage only sin Δ, cos Δ of a tiny Δ.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rotated(
        &self,
        x: &StageInputs,
        wind: f64,
        kinetic: f64,
        s0: f64,
        c0: f64,
        theta0: f64,
        dir: f64,
    ) -> Rotated {
        let g = self.robot.gravity;
        let p = (-g).mul_add(x.sx, wind * x.by);
        let q = g.mul_add(x.sy, wind * x.bx);
        Rotated {
            cos_part: p.mul_add(c0, q * s0),
            sin_part: q.mul_add(c0, -(p * s0)),
            pitch_offset: x.j.forearm.angle - theta0,
            momentum: x.momentum,
            inv_inertia: x.inv_inertia,
            forearm_rate: x.j.forearm.rate,
            kinetic: dir * kinetic,
        }
    }

    /// (ψ̇, L̇) while slipping in direction `dir`, from precomputed stage inputs.
    #[inline(always)]
    fn stage_rhs(&self, x: &StageInputs, psi: f64, l: f64, dir: f64, tilt: &Anchor) -> (f64, f64) {
        let (s, c) = tilt.at(psi + x.j.forearm.angle);
        let gravity = self.coeffs.gravity_of(x.sx, x.sy, s, c);
        let wind = SwingCoefficients::wind_of(x.bx, x.by, s, c, x.wind);
        let psidot = x.slip_rate_at(l);
        let fr = (-(self.friction.viscous + self.damping)).mul_add(psidot, -dir * x.kinetic);
        (psidot, gravity + wind + fr)
    }

    /// One RK4 step from the stage inputs `x0` at t over dt: (ψ, L, ψ̇) at t + dt and the
    /// joints there. The event searches call this many times from the same start.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rk4_over(
        &self,
        x0: &StageInputs,
        seg: &ServoSegment,
        t: f64,
        dt: f64,
        psi: f64,
        l: f64,
        dir: f64,
        hint: &mut usize,
        span: Span,
        tilt: &Anchor,
    ) -> (f64, f64, f64, StageInputs) {
        let xm = self.stage_near(x0, seg, t + 0.5 * dt, hint, span);
        let x1 = self.stage_near(x0, seg, t + dt, hint, span);
        let (p1, l1, v1) = self.rk4_with(x0, &xm, &x1, dt, psi, l, dir, tilt);
        (p1, l1, v1, x1)
    }

    /// The stage inputs at t with the joints' sin/cos from those of `x0` (the step start).
    #[inline(always)]
    fn stage_near(
        &self,
        x0: &StageInputs,
        seg: &ServoSegment,
        t: f64,
        hint: &mut usize,
        span: Span,
    ) -> StageInputs {
        // Trigonometry of the stages from the step start (see dynamics::Anchor).
        let j0 = &x0.j;
        let a1 = Anchor::known(j0.forearm.angle, j0.sin1, j0.cos1);
        let a5 = Anchor::known(j0.rear.angle, j0.sin5, j0.cos5);
        let j = Joints::near(seg.at(t), self.rear_plan.eval(t, hint), &a1, &a5);
        self.stage_inputs(j, t, span)
    }

    /// One RK4 step over dt with the stage inputs at its start, middle and end:
    /// (ψ, L, ψ̇) at the end.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn rk4_with(
        &self,
        x0: &StageInputs,
        xm: &StageInputs,
        x1: &StageInputs,
        dt: f64,
        psi: f64,
        l: f64,
        dir: f64,
        tilt: &Anchor,
    ) -> (f64, f64, f64) {
        let hdt = 0.5 * dt;
        let (k1p, k1l) = self.stage_rhs(x0, psi, l, dir, tilt);
        let (k2p, k2l) = self.stage_rhs(xm, k1p.mul_add(hdt, psi), k1l.mul_add(hdt, l), dir, tilt);
        let (k3p, k3l) = self.stage_rhs(xm, k2p.mul_add(hdt, psi), k2l.mul_add(hdt, l), dir, tilt);
        let (k4p, k4l) = self.stage_rhs(x1, k3p.mul_add(dt, psi), k3l.mul_add(dt, l), dir, tilt);
        let p1 = (dt / 6.0).mul_add(2.0f64.mul_add(k2p + k3p, k1p + k4p), psi);
        let l1 = (dt / 6.0).mul_add(2.0f64.mul_add(k2l + k3l, k1l + k4l), l);
        let v1 = x1.slip_rate_at(l1);
        (p1, l1, v1)
    }

    /// (dψ̇/dt (rad/s²), L̇ (N·m)) while slipping in direction `dir` at (ψ, L) with the stage inputs `x`:
    /// (L̇ − ḣ)/J − (L − h)·J̇/J² − θ̈1, exact for the joints' accelerations.
    #[inline(always)]
    fn slip_accel(&self, x: &StageInputs, psi: f64, l: f64, dir: f64, tilt: &Anchor) -> (f64, f64) {
        let (_, ldot) = self.stage_rhs(x, psi, l, dir, tilt);
        let h_rate = self.coeffs.arm_momentum_rate(&x.j);
        let j_rate = self.coeffs.inertia_rate(&x.j);
        let accel = (ldot - h_rate) * x.inv_inertia
            - (l - x.momentum) * j_rate * x.inv_inertia * x.inv_inertia
            - x.j.forearm.accel;
        (accel, ldot)
    }

    /// L at ψ̇ = 0 (the forearm-frame momentum h + J·θ̇1).
    #[inline(always)]
    fn held_momentum(&self, j: &Joints) -> f64 {
        let terms = self.coeffs.terms(j, 0.0, 1.0);
        terms.arm_momentum + terms.inertia * j.forearm.rate
    }

    /// [`Model::needed_torque`] from the stage inputs `x` (the same terms as
    /// [`Model::torques`]), with the tilt's sin/cos from `tilt`.
    #[inline(always)]
    fn needed_torque_of(&self, x: &StageInputs, psi: f64, tilt: &Anchor) -> f64 {
        let (s, c) = tilt.at(psi + x.j.forearm.angle);
        let gravity = self.coeffs.gravity_of(x.sx, x.sy, s, c);
        let wind = SwingCoefficients::wind_of(x.bx, x.by, s, c, x.wind);
        self.coeffs.forearm_frame_momentum_rate(&x.j, x.inertia) - (gravity + wind)
    }

    /// |needed torque| − static limit at `tt` while sticking at ψ = `psi`, and the needed
    /// torque: zero at a breakaway.
    #[inline(always)]
    fn breakaway_gap(
        &self,
        seg: &ServoSegment,
        tt: f64,
        psi: f64,
        span: Span,
        hint: &mut usize,
        a: &mut [Anchor; 3],
    ) -> (f64, f64) {
        let j = self.joints_anchored(seg, tt, hint, a);
        let n = self.needed_torque_near(&j, tt, psi, span, a);
        (n.abs() - self.static_limit(tt), n)
    }

    /// ψ̇·dir at t + τ of the search `s` and, with `slope`, its rate of change there (not
    /// needed, so not computed, where ψ̇ is zero to the tolerance: the search ends there).
    /// The trial's state is kept in `s.last`.
    #[inline(always)]
    fn slip_trial(&self, s: &mut SlipSearch, tau: f64, slope: bool) -> (f64, f64) {
        if tau <= 0.0 {
            return (s.v0 * s.dir, f64::NAN);
        }
        let (p, l, v, x1) = self.rk4_over(
            s.x0,
            s.seg,
            s.t,
            tau,
            s.psi0,
            s.l0,
            s.dir,
            &mut s.hint,
            s.span,
            &s.tilt,
        );
        let (dv, momentum_rate) = if slope && (v * s.dir).abs() > s.tol {
            let (accel, ldot) = self.slip_accel(&x1, p, l, s.dir, &s.tilt);
            (accel * s.dir, ldot)
        } else {
            (f64::NAN, f64::NAN)
        };
        s.last = Some(Trial {
            tau,
            psi: p,
            momentum: l,
            momentum_rate,
            end: x1,
        });
        (v * s.dir, dv)
    }

    /// The search's last trial (at τ1, with its slope) carried to τ = `tau` by Taylor's
    /// formula instead of another RK4 trial from the step start: Newton leaves |τ − τ1| ≈
    /// 1e-8 s from the Hermite guess, so ψ(τ) = ψ1 + ψ̇1·Δ + ψ̈1·Δ²/2 and L(τ) = L1 + L̇1·Δ
    /// are exact to far below rounding (Δ³ ≈ 1e-24). Only the stage inputs at τ are new.
    /// Taken (and kept in `s.last`) if ψ̇ there is zero to the search's tolerance.
    #[inline(always)]
    fn taylor_to_root(&self, s: &mut SlipSearch, tau: f64, fx: f64, dfx: f64) -> bool {
        let Some(last) = s.last else {
            return false;
        };
        let (tau1, psi1, l1, ldot) = (last.tau, last.psi, last.momentum, last.momentum_rate);
        let dt = tau - tau1;
        // Only for the small Newton correction this is made for (and with L̇ known); the
        // check on ψ̇ below bounds the neglected L̈·Δ²/2.
        if !(ldot.is_finite() && dt.abs() <= 1e-3 * tau1) {
            return false;
        }
        let (v1, a1) = (fx * s.dir, dfx * s.dir);
        let psi = (0.5 * a1 * dt).mul_add(dt, v1.mul_add(dt, psi1));
        let l = ldot.mul_add(dt, l1);
        let x = self.stage_near(s.x0, s.seg, s.t + tau, &mut s.hint, s.span);
        if (x.slip_rate_at(l) * s.dir).abs() > s.tol {
            return false;
        }
        s.last = Some(Trial {
            tau,
            psi,
            momentum: l,
            momentum_rate: f64::NAN,
            end: x,
        });
        true
    }

    /// Advances the plant from t over dt with stick/slip events located inside the step.
    /// `whole`: ψ and ψ̇ at the step's end by the fast path's integration of the whole step
    /// in the current slip direction, when it found ψ̇ changing sign (it is not repeated).
    fn plant_step(
        &self,
        d: &mut Data,
        seg: &ServoSegment,
        t0: f64,
        dt: f64,
        whole: Option<(f64, f64)>,
    ) {
        #[cfg(target_arch = "x86_64")]
        if d.fast.fma {
            // SAFETY: `fma` is only set where the CPU has AVX2 and FMA (`FastPath::new`).
            return unsafe { self.plant_step_fma(d, seg, t0, dt, whole) };
        }
        self.plant_step_inline(d, seg, t0, dt, whole)
    }

    /// [`Model::plant_step`] compiled with FMA (see [`run_with`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn plant_step_fma(
        &self,
        d: &mut Data,
        seg: &ServoSegment,
        t0: f64,
        dt: f64,
        whole: Option<(f64, f64)>,
    ) {
        self.plant_step_inline(d, seg, t0, dt, whole)
    }

    /// The body of [`Model::plant_step`], compiled into both of its builds.
    #[inline(always)]
    fn plant_step_inline(
        &self,
        d: &mut Data,
        seg: &ServoSegment,
        t0: f64,
        dt: f64,
        mut whole: Option<(f64, f64)>,
    ) {
        d.fast.end_time = f64::NAN;
        let t_end = t0 + dt;
        let mut t = t0;
        let mut hint = d.plan_hint;
        let mut budget = EVENT_BUDGET;
        let eps = 1e-9 * dt;
        let span: Span = (t0 + eps, t_end - eps);
        d.counters.plant_steps += 1;
        // The stage inputs at t when an event just computed them (at the zero of ψ̇, the
        // last trial's end; at a breakaway, its joints): the next slip phase starts there.
        // At the step start, from what the fast path hands over (a slipping step).
        let mut start: Option<StageInputs> = match (d.fast.handover.take(), d.contact) {
            (Some((forearm, x)), Contact::Slip(_)) => Some(self.stage_from(d, forearm, &x)),
            _ => None,
        };
        // The fast path found the event: its end inputs at t_end are in `d.fast.end`.
        let end_known = whole.is_some();
        let by_taylor = d.fast.root_by_taylor;
        loop {
            let known = start.take();
            let remaining = t_end - t;
            if remaining <= 1e-13 * dt.max(1e-300) {
                break;
            }
            let out_of_budget = budget == 0;
            budget = budget.saturating_sub(1);
            match d.contact {
                Contact::Stick => {
                    d.counters.stick_steps += 1;
                    let j1 = self.joints_anchored(seg, t_end, &mut hint, &mut d.anchors);
                    let tilt =
                        Anchor::near_or_new(&mut d.anchors[2], d.forearm_angle + j1.forearm.angle);
                    let need = self.needed_torque_with(&j1, t_end, d.forearm_angle, span, &tilt);
                    if need.abs() <= self.static_limit(t_end) || out_of_budget {
                        d.momentum = self.held_momentum(&j1);
                        d.friction_torque = need;
                        d.slip_rate = 0.0;
                        if out_of_budget {
                            d.counters.unresolved_events += 1;
                        }
                        break;
                    }
                    // Breakaway inside (t, t_end]: locate |need| = limit by regula falsi (Illinois).
                    let psi = d.forearm_angle;
                    let mut hint2 = hint;
                    let mut a2 = d.anchors;
                    let (ga, _) = self.breakaway_gap(seg, t, psi, span, &mut hint2, &mut a2);
                    let tb = if ga >= 0.0 {
                        t
                    } else {
                        illinois(
                            |x| self.breakaway_gap(seg, x, psi, span, &mut hint2, &mut a2).0,
                            t,
                            t_end,
                            ga,
                            need.abs() - self.static_limit(t_end),
                            BREAKAWAY_TORQUE_EPS,
                        )
                    };
                    let (_, n_b) = self.breakaway_gap(seg, tb, psi, span, &mut hint2, &mut a2);
                    let jb = self.joints_anchored(seg, tb, &mut hint, &mut d.anchors);
                    d.momentum = self.held_momentum(&jb);
                    start = Some(self.stage_inputs(jb, tb, span));
                    d.contact = Contact::Slip(if n_b > 0.0 { -1 } else { 1 });
                    d.counters.breakaways += 1;
                    t = tb;
                }
                Contact::Slip(s) => {
                    let x0 = match known {
                        Some(x) => x,
                        None => {
                            let j0 = self.joints_anchored(seg, t, &mut hint, &mut d.anchors);
                            self.stage_inputs(j0, t, span)
                        }
                    };
                    let j0 = x0.j;
                    let v0 = x0.slip_rate_at(d.momentum);
                    let mut dir = s as f64;
                    // (ψ̇ set to zero at an event is zero only to rounding: ignore that.)
                    if v0 * dir < -SLIP_RATE_EPS {
                        // The joint's speed changed at the period boundary: friction follows
                        // the actual slip direction.
                        dir = v0.signum();
                        d.contact = Contact::Slip(dir as i8);
                    }
                    let psi0 = d.forearm_angle;
                    let l0 = d.momentum;
                    let tilt = Anchor::near_or_new(&mut d.anchors[2], psi0 + j0.forearm.angle);
                    let (psi1, l1, v1) = match whole.take() {
                        Some((p, v)) if t == t0 && s as f64 == dir && v * dir <= 0.0 => {
                            (p, f64::NAN, v)
                        }
                        _ if end_known => {
                            let xm =
                                self.stage_near(&x0, seg, t + 0.5 * remaining, &mut hint, span);
                            self.rk4_with(&x0, &xm, &d.fast.end, remaining, psi0, l0, dir, &tilt)
                        }
                        _ => {
                            let (p, l, v, _) = self.rk4_over(
                                &x0, seg, t, remaining, psi0, l0, dir, &mut hint, span, &tilt,
                            );
                            (p, l, v)
                        }
                    };
                    if v1 * dir > 0.0 || out_of_budget {
                        d.forearm_angle = psi1;
                        d.momentum = l1;
                        d.slip_rate = v1;
                        d.friction_torque =
                            -dir * self.friction.kinetic_torque * self.friction.factor(t_end)
                                - self.friction.viscous * v1;
                        if out_of_budget {
                            d.counters.unresolved_events += 1;
                        }
                        break;
                    }
                    // ψ̇ reaches zero inside the step: locate it. Every trial integrates from
                    // the same start (its inputs computed once); the last trial's state is kept.
                    let tol = 0.1 * SLIP_RATE_EPS;
                    let mut search = SlipSearch {
                        x0: &x0,
                        seg,
                        t,
                        psi0,
                        l0,
                        dir,
                        v0,
                        tol,
                        hint,
                        span,
                        tilt,
                        last: None,
                    };
                    let mut a = 0.0;
                    // ψ̇ set to zero at an event is zero only to rounding (±1e-20 rad/s): its
                    // sign must not decide between the two searches below.
                    let mut fa = if (v0 * dir).abs() <= SLIP_RATE_EPS {
                        0.0
                    } else {
                        v0 * dir
                    };
                    let mut right = (remaining, v1 * dir);
                    if fa <= 0.0 {
                        // ψ̇ starts at zero (just after a breakaway or a zero of ψ̇): the slip
                        // grows from zero and may die out again anywhere in the step, even
                        // very early when the needed torque barely exceeds the limit (kinetic
                        // = static friction). Look for where it is under way, nearer the start
                        // each time; with only the half step tried, a slip dying out earlier
                        // was taken as none at all and the step repeated the same event until
                        // its budget ran out.
                        let mut tau = 0.5 * remaining;
                        for _ in 0..40 {
                            let fm = self.slip_trial(&mut search, tau, false).0;
                            if fm > 0.0 {
                                a = tau;
                                fa = fm;
                                break;
                            }
                            right = (tau, fm);
                            tau *= 0.5;
                        }
                    }
                    let tau = if fa <= 0.0 {
                        0.0
                    } else {
                        // Newton from the root of the step's cubic Hermite interpolant of ψ
                        // (ψ, ψ̇ at both ends are known), with the exact slope and a curvature
                        // from the previous point; Illinois on the bracket it has tightened
                        // if Newton leaves it or does not settle.
                        let mut br = ((a, fa), right);
                        let mut found = None;
                        let mut x = if a == 0.0 {
                            hermite_rate_root(psi1 - psi0, v0, v1, remaining)
                        } else {
                            None
                        };
                        let mut prev = (a, fa);
                        for _ in 0..4 {
                            let Some(xt) = x else { break };
                            let (fx, dfx) = self.slip_trial(&mut search, xt, true);
                            tighten(&mut br, xt, fx);
                            if fx.abs() <= tol {
                                found = Some(xt);
                                break;
                            }
                            let next = xt + newton_step(fx, dfx, prev, xt);
                            prev = (xt, fx);
                            x = (dfx < 0.0 && next > br.0 .0 && next < br.1 .0).then_some(next);
                            if let Some(xn) = x.filter(|_| by_taylor) {
                                if self.taylor_to_root(&mut search, xn, fx, dfx) {
                                    found = x;
                                    break;
                                }
                            }
                        }
                        match found {
                            Some(x) => x,
                            None => {
                                let ((a, fa), (b, fb)) = br;
                                let f = |x| self.slip_trial(&mut search, x, false).0;
                                illinois(f, a, b, fa, fb, tol)
                            }
                        }
                    };
                    let last = search.last.filter(|l| l.tau == tau);
                    let ts = t + tau;
                    // ψ and the stage inputs at ts (those of the trial that found it).
                    let (psi_s, xs) = if tau <= 0.0 {
                        (psi0, x0)
                    } else if let Some(last) = last {
                        (last.psi, last.end)
                    } else {
                        let (p, _, _, x) =
                            self.rk4_over(&x0, seg, t, tau, psi0, l0, dir, &mut hint, span, &tilt);
                        (p, x)
                    };
                    d.forearm_angle = psi_s;
                    // Held: L = h + J·θ̇1, as `held_momentum` (its J and h are these).
                    d.momentum = xs.momentum + xs.inertia * xs.j.forearm.rate;
                    d.slip_rate = 0.0;
                    let tilt_s = Anchor::near_or_new(&mut d.anchors[2], psi_s + xs.j.forearm.angle);
                    let need = self.needed_torque_of(&xs, psi_s, &tilt_s);
                    start = Some(xs);
                    if need.abs() <= self.static_limit(ts) {
                        d.contact = Contact::Stick;
                        d.counters.sticks += 1;
                        d.friction_torque = need;
                    } else {
                        let nd: i8 = if need > 0.0 { -1 } else { 1 };
                        if nd != s {
                            d.counters.reversals += 1;
                        }
                        d.contact = Contact::Slip(nd);
                    }
                    t = ts;
                }
            }
        }
        d.plan_hint = hint;
        if end_known {
            // Nothing here writes `d.fast.end`: it still holds the inputs at the step's end
            // (the joints do not depend on the contact), so the next observation and the
            // next fast step start from them, as after a fast step.
            d.fast.end_time = t_end;
        }
    }

    /// The schedule of time-only inputs, built at the first run of this model; None when
    /// the run is too long to tabulate or the model was changed since the schedule was made
    /// (then the fast path evaluates the inputs directly). Checked once per run.
    fn valid_schedule(&self) -> Option<std::sync::Arc<Schedule>> {
        let sc = self
            .schedule
            .get_or_init(|| Schedule::build(self).map(std::sync::Arc::new))
            .as_ref()?;
        sc.key.matches(self).then(|| sc.clone())
    }

    /// Stage times of plant step `i` (global index, `n` steps per period): start, middle, end.
    #[inline(always)]
    fn stage_times(&self, i: usize, n: usize, h: f64) -> (f64, f64, f64) {
        let (k, s) = (i / n, i % n);
        let t0 = self.start_time + k as f64 * self.control_period;
        let ta = if s == 0 { t0 } else { t0 + s as f64 * h };
        let tb = if s + 1 == n {
            self.start_time + (k + 1) as f64 * self.control_period
        } else {
            t0 + (s + 1) as f64 * h
        };
        (ta, ta + 0.5 * (tb - ta), tb)
    }

    /// The time-only inputs at stage `stage` (0 start, 1 middle, 2 end) of plant step `i`,
    /// at time `t`, from the schedule or evaluated.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn time_inputs(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        i: usize,
        stage: usize,
        t: f64,
        span: Span,
    ) -> TimeInputs {
        if let Some(sc) = sch {
            return sc.at(i, stage);
        }
        let rear = self.rear_plan.eval(t, &mut d.plan_hint);
        let a5 = Anchor::near_or_new(&mut d.anchors[1], rear.angle);
        let (sin5, cos5) = a5.at(rear.angle);
        TimeInputs {
            rear,
            sin5,
            cos5,
            wind: self.wind.force(t.clamp(span.0, span.1)),
            friction: self.friction.factor(t),
        }
    }

    /// sin φ, cos φ of the body tilt from the tilt anchor (moved to φ if it is out of reach),
    /// through the [`TiltCache`].
    #[inline(always)]
    fn tilt_sincos(&self, d: &mut Data, phi: f64) -> (f64, f64) {
        let a = Anchor::near_or_new(&mut d.anchors[2], phi);
        if let Some(sc) = d.fast.tilt.holds(&a, phi) {
            return sc;
        }
        let sc = a.at(phi);
        d.fast.tilt.set(&a, phi, sc);
        sc
    }

    /// Stage inputs from the forearm joint and the time-only inputs.
    #[inline(always)]
    fn stage_from(&self, d: &mut Data, forearm: JointState, x: &TimeInputs) -> StageInputs {
        let a1 = Anchor::near_or_new(&mut d.anchors[0], forearm.angle);
        let (sin1, cos1) = a1.at(forearm.angle);
        let j = Joints {
            forearm,
            rear: x.rear,
            sin1,
            cos1,
            sin5: x.sin5,
            cos5: x.cos5,
        };
        self.stage_of(j, x.wind, x.friction)
    }

    /// One control period without a hard stop or an input jump inside it: the plant steps
    /// that stick or slip throughout are taken here, with the time-only inputs from the
    /// schedule, the servo's exponentials from a table and each step's start inputs reused
    /// from the previous step's end; a step with a friction event in it is handed to the
    /// general [`Model::plant_step`], from the same state.
    #[inline(always)]
    fn step_fast(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        seg: &ServoSegment,
        t0: f64,
        t1: f64,
    ) {
        // One plant step per period (the default) with the loop and its indices folded.
        if self.substeps == 1 {
            self.step_fast_with::<1>(d, sch, seg, t0, t1)
        } else {
            self.step_fast_with::<0>(d, sch, seg, t0, t1)
        }
    }

    /// [`Model::step_fast`] with `N` plant steps per period (0: `self.substeps`).
    #[inline(always)]
    fn step_fast_with<const N: usize>(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        seg: &ServoSegment,
        t0: f64,
        t1: f64,
    ) {
        let n = if N == 0 { self.substeps } else { N };
        let h = d.fast.step;
        let eps = 1e-9 * h;
        let first = d.periods_done * n;
        for s in 0..n {
            let i = first + s;
            // The same stage times as `Model::stage_times` (the schedule's).
            let ta = if s == 0 { t0 } else { t0 + s as f64 * h };
            let tb = if s + 1 == n {
                t1
            } else {
                t0 + (s + 1) as f64 * h
            };
            let tm = ta + 0.5 * (tb - ta);
            let span: Span = (ta + eps, tb - eps);
            let ua = s as f64 * h;
            // The period's end exactly as `step` computes it, so the next period's start
            // matches this step's end bit for bit.
            let ub = if s + 1 == n {
                self.control_period
            } else {
                (s + 1) as f64 * h
            };
            let outcome = match d.contact {
                Contact::Stick => {
                    let f1 = seg.at_exp(ub, d.fast.exps[2 * s + 2]);
                    let x1 = self.time_inputs(d, sch, i, 2, tb, span);
                    if self.stick_step_fast(d, f1, &x1, tb) {
                        FastSlip::Taken
                    } else {
                        FastSlip::General
                    }
                }
                Contact::Slip(dir) => {
                    let f = [
                        seg.at_exp(ua, d.fast.exps[2 * s]),
                        seg.at_exp(0.5 * (ua + ub), d.fast.exps[2 * s + 1]),
                        seg.at_exp(ub, d.fast.exps[2 * s + 2]),
                    ];
                    let x = match sch {
                        Some(sc) => sc.step_at(i),
                        None => [
                            self.time_inputs(d, sch, i, 0, ta, span),
                            self.time_inputs(d, sch, i, 1, tm, span),
                            self.time_inputs(d, sch, i, 2, tb, span),
                        ],
                    };
                    self.slip_step_fast(d, &f, &x, (ta, tb), dir as f64)
                }
            };
            match outcome {
                FastSlip::Taken => {}
                FastSlip::General => self.plant_step(d, seg, ta, tb - ta, None),
                FastSlip::Event { psi, rate } => {
                    self.plant_step(d, seg, ta, tb - ta, Some((psi, rate)))
                }
            }
        }
    }

    /// A plant step ending at `tb` that sticks throughout, if it does (else nothing changes).
    #[inline(always)]
    fn stick_step_fast(&self, d: &mut Data, f1: JointState, x: &TimeInputs, tb: f64) -> bool {
        let psi = d.forearm_angle;
        let phi = psi + f1.angle;
        let (s, c) = self.tilt_sincos(d, phi);
        // Written in place (see `slip_step_fast`).
        d.fast.end = self.stage_from(d, f1, x);
        let x1 = &d.fast.end;
        let gravity = self.coeffs.gravity_of(x1.sx, x1.sy, s, c);
        let wind = SwingCoefficients::wind_of(x1.bx, x1.by, s, c, x1.wind);
        let need = self.coeffs.forearm_frame_momentum_rate(&x1.j, x1.inertia) - (gravity + wind);
        if need.abs() > self.friction.static_torque * x.friction {
            return false;
        }
        d.counters.plant_steps += 1;
        d.counters.stick_steps += 1;
        d.momentum = x1.momentum + x1.inertia * f1.rate;
        d.friction_torque = need;
        d.slip_rate = 0.0;
        d.fast.end_time = tb;
        true
    }

    /// A plant step over (ta, tb) that slips in direction `dir` throughout, if it does;
    /// `f` and `x`: the forearm joint and the time-only inputs at its start, middle, end.
    #[inline(always)]
    fn slip_step_fast(
        &self,
        d: &mut Data,
        f: &[JointState; 3],
        x: &[TimeInputs; 3],
        (ta, tb): (f64, f64),
        dir: f64,
    ) -> FastSlip {
        // The last step ended here with the joints where they are now: its end inputs are
        // this step's start inputs (used in place), but for the wind and friction level,
        // which are read inside each step's own span (they may jump at a step edge).
        let e = &d.fast.end;
        let reuse = d.fast.end_time == ta
            && e.j.forearm.angle == f[0].angle
            && e.j.forearm.rate == f[0].rate;
        if !reuse {
            d.fast.end = self.stage_from(d, f[0], &x[0]);
        }
        let (psi, l) = (d.forearm_angle, d.momentum);
        let x0 = &d.fast.end;
        let v0 = x0.slip_rate_at(l);
        if v0 * dir < -SLIP_RATE_EPS {
            d.fast.handover = Some((f[0], x[0]));
            return FastSlip::General;
        }
        let dt = tb - ta;
        // The tilt at the step start, exactly (series about a libm anchor); within the step
        // it moves by Δ = (ψ − ψ0) + (θ1 − θ1(t0)), a few µrad to mrad.
        let theta0 = d.fast.end.j.forearm.angle;
        let phi0 = psi + theta0;
        let (s0, c0) = self.tilt_sincos(d, phi0);
        let damping = self.friction.viscous + self.damping;
        let kinetic0 = self.friction.kinetic_torque * x[0].friction;
        let g0 = self.rotated(&d.fast.end, x[0].wind, kinetic0, s0, c0, theta0, dir);
        let xm = self.stage_from(d, f[1], &x[1]);
        let gm = self.rotated(&xm, xm.wind, xm.kinetic, s0, c0, theta0, dir);
        // The end inputs go straight where the next step looks for its start inputs (no
        // copy through the stack): a step not taken here goes to the general step, which
        // marks them stale.
        d.fast.end = self.stage_from(d, f[2], &x[2]);
        let x1 = &d.fast.end;
        let g1 = self.rotated(x1, x1.wind, x1.kinetic, s0, c0, theta0, dir);
        // RK4 on (ψ − ψ0, L).
        let hdt = 0.5 * dt;
        let (k1p, k1l, r1) = g0.rhs(0.0, l, damping);
        let (k2p, k2l, r2) = gm.rhs(hdt * k1p, k1l.mul_add(hdt, l), damping);
        let (k3p, k3l, r3) = gm.rhs(hdt * k2p, k2l.mul_add(hdt, l), damping);
        let (k4p, k4l, r4) = g1.rhs(dt * k3p, k3l.mul_add(dt, l), damping);
        // (Comparisons, not f64::max: the NaN-aware max costs several instructions.)
        if r1 >= ROTATED_REACH_SQUARED
            || r2 >= ROTATED_REACH_SQUARED
            || r3 >= ROTATED_REACH_SQUARED
            || r4 >= ROTATED_REACH_SQUARED
        {
            // The tilt moved too far in one step for the short series: the general step.
            d.fast.handover = Some((f[0], x[0]));
            return FastSlip::General;
        }
        let psi1 = (dt / 6.0).mul_add(2.0f64.mul_add(k2p + k3p, k1p + k4p), psi);
        let l1 = (dt / 6.0).mul_add(2.0f64.mul_add(k2l + k3l, k1l + k4l), l);
        let v1 = x1.slip_rate_at(l1);
        if v1 * dir <= 0.0 {
            // ψ̇ reaches zero inside the step: the general step locates it, starting from
            // this whole-step result instead of integrating the step again.
            d.fast.handover = Some((f[0], x[0]));
            return FastSlip::Event {
                psi: psi1,
                rate: v1,
            };
        }
        d.counters.plant_steps += 1;
        d.forearm_angle = psi1;
        d.momentum = l1;
        d.slip_rate = v1;
        d.friction_torque = -dir * x1.kinetic - self.friction.viscous * v1;
        d.fast.end_time = tb;
        FastSlip::Taken
    }

    /// Advances one control period holding the forearm speed command `forearm_speed` (rad/s).
    pub fn step(&self, d: &mut Data, forearm_speed: f64) {
        // Moved out for the period (no reference count traffic), put back below.
        let schedule = d.fast.schedule.take();
        self.step_inline(d, schedule.as_deref(), forearm_speed);
        d.fast.schedule = schedule;
    }

    /// [`Model::step`], inlined into the run loop; `sch`: the schedule, moved out of `d`
    /// for the whole run.
    #[inline(always)]
    fn step_inline(&self, d: &mut Data, sch: Option<&Schedule>, forearm_speed: f64) {
        let period = self.control_period;
        let t0 = self.start_time + d.periods_done as f64 * period;
        let t1 = self.start_time + (d.periods_done + 1) as f64 * period;
        let mut target = if forearm_speed.is_finite() {
            forearm_speed
        } else {
            0.0
        };
        if target.abs() > self.servo.max_speed {
            d.counters.speed_saturations += 1;
            target = target.clamp(-self.servo.max_speed, self.servo.max_speed);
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
        let last = d.fast.exps[2 * self.substeps];
        let end = seg.at_exp(self.control_period, last);
        if d.fast.enabled
            && end.angle <= self.servo.max_angle
            && end.angle >= self.servo.min_angle
            && !self
                .breaks
                .iter()
                .any(|&x| x > t0 + 1e-12 && x < t1 - 1e-12)
        {
            self.step_fast(d, sch, &seg, t0, t1);
            d.forearm_pitch = end.angle;
            d.forearm_rate = end.rate;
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

    /// The plant's true state now.
    pub fn observe(&self, d: &Data) -> Observation {
        self.observe_inner(d).0
    }

    /// The observation, the planned rear-arm motion and l8 (m).
    #[inline]
    fn observe_inner(&self, d: &Data) -> (Observation, JointState, f64) {
        let core = self.observe_core(d);
        (self.observation(d, &core), core.rear, core.line_to_box)
    }

    /// The full observation from its core.
    #[inline]
    fn observation(&self, d: &Data, core: &Core) -> Observation {
        Observation {
            time: d.time,
            body_offset: core.body_offset,
            swing_angle: (core.body_offset / core.line_to_box).asin(),
            body_tilt: core.body_tilt,
            forearm_pitch: d.forearm_pitch,
            forearm_rate: d.forearm_rate,
            rear_pitch: core.rear.angle,
            slip_rate: d.slip_rate,
            contact: d.contact,
            friction_torque: d.friction_torque,
            wind_force: self.wind.force(d.time),
        }
    }

    /// δ, l8, φ and the rear arm now: what every control instant needs.
    #[inline(always)]
    fn observe_core(&self, d: &Data) -> Core {
        // The last plant step's end is now: its joints (and their sin/cos) are known.
        let e = &d.fast.end;
        let (rear, s1, c1) = match d.fast.end_time == d.time && e.j.forearm.angle == d.forearm_pitch
        {
            true => (e.j.rear, e.j.sin1, e.j.cos1),
            false => {
                let mut hint = d.plan_hint;
                let rear = self.rear_plan.eval(d.time, &mut hint);
                let (s1, c1) = d.anchors[0].at(d.forearm_pitch);
                (rear, s1, c1)
            }
        };
        let phi = d.forearm_angle + d.forearm_pitch;
        let (s, c) = d.fast.tilt.get(&d.anchors[2], phi);
        let (bx, by) = self.coeffs.box_shape_from(s1, c1);
        Core {
            body_offset: SwingCoefficients::offset_of(bx, by, s, c),
            line_to_box: self.coeffs.line_to_box(s1, c1),
            // The box's depth below the line, l8·cos β: the other coordinate of the same point.
            box_depth: c.mul_add(by, s * bx).abs(),
            body_tilt: phi,
            tilt_sincos: (s, c),
            rear,
        }
    }

    /// What the controller sees now: β through the angle sensor, δ = l8·sin β computed by
    /// the upper computer, dδ/dt by a filtered difference. Advances the sensor's state
    /// (noise, delay line, filter), so call it once per control period.
    pub fn measure(&self, d: &mut Data) -> Measurement {
        self.measure_observe(d).0
    }

    /// [`Model::measure`] together with the [`Model::observe`] it is based on.
    pub fn measure_observe(&self, d: &mut Data) -> (Measurement, Observation) {
        let core = self.observe_core(d);
        let m = self.measure_core(d, &core);
        (m, self.observation(d, &core))
    }

    /// The measurement from the observation's core (see [`Model::measure`]).
    #[inline(always)]
    fn measure_core(&self, d: &mut Data, core: &Core) -> Measurement {
        // The next plant step starts at this tilt.
        let a = d.anchors[2];
        d.fast.tilt.set(&a, core.body_tilt, core.tilt_sincos);
        let sn = &self.sensor;
        let ideal = d.fast.ideal_sensor;
        // δ = l8·sin β as the upper computer computes it (an ideal sensor gives δ itself).
        let offset = if ideal {
            core.body_offset
        } else if sn.quantisation == 0.0 && sn.latency_periods == 0 {
            // Noise and bias only: β + ε with ε small, and l8·sin(β + ε) by the addition
            // theorem (l8·sin β = δ, l8·cos β = the box's depth, both coordinates of the box
            // centre) — the same number as asin then sin, without the two libm calls or a
            // square root; a large ε (> 0.01 rad) takes them.
            let mut eps = sn.bias;
            if sn.noise_std > 0.0 {
                let n: f64 = StandardNormal.sample(&mut d.rng);
                eps += sn.noise_std * n;
            }
            let (delta, l8) = (core.body_offset, core.line_to_box);
            if eps.abs() < 0.01 {
                let e2 = eps * eps;
                const S3: f64 = 1.0 / 6.0;
                const S5: f64 = 1.0 / 20.0;
                const S7: f64 = 1.0 / 42.0;
                const C4: f64 = 1.0 / 12.0;
                const C6: f64 = 1.0 / 30.0;
                const C8: f64 = 1.0 / 56.0;
                let se = eps * (1.0 - e2 * S3 * (1.0 - e2 * S5 * (1.0 - e2 * S7)));
                let ce = 1.0 - 0.5 * e2 * (1.0 - e2 * C4 * (1.0 - e2 * C6 * (1.0 - e2 * C8)));
                delta.mul_add(ce, core.box_depth * se)
            } else {
                l8 * ((delta / l8).asin() + eps).sin()
            }
        } else {
            let mut beta = (core.body_offset / core.line_to_box).asin() + sn.bias;
            if sn.noise_std > 0.0 {
                let n: f64 = StandardNormal.sample(&mut d.rng);
                beta += sn.noise_std * n;
            }
            if sn.quantisation > 0.0 {
                beta = sn.quantisation * (beta / sn.quantisation).round();
            }
            let len = d.delay.len();
            if d.periods_done == 0 {
                d.delay.iter_mut().for_each(|x| *x = beta);
            }
            d.delay[d.delay_head] = beta;
            d.delay_head += 1;
            if d.delay_head == len {
                d.delay_head = 0;
            }
            core.line_to_box * d.delay[d.delay_head].sin()
        };
        let rate = match d.prev_offset {
            None => 0.0,
            Some(p) => {
                let raw = (offset - p) * d.fast.inv_period;
                d.rate_estimate + d.fast.rate_gain * (raw - d.rate_estimate)
            }
        };
        d.rate_estimate = rate;
        d.prev_offset = Some(offset);
        Measurement {
            time: d.time,
            dt: self.control_period,
            body_offset: offset,
            body_offset_rate: rate,
            forearm_pitch: d.forearm_pitch,
            rear_pitch: Some((core.rear.angle, core.rear.rate)),
        }
    }
}

/// The part of an observation every control instant needs.
#[derive(Clone, Copy, Debug)]
struct Core {
    body_offset: f64,
    /// l8 (m).
    line_to_box: f64,
    /// |l8·cos β| (m): the box centre's distance below (or above) the line.
    box_depth: f64,
    body_tilt: f64,
    /// sin φ, cos φ as the tilt anchor gives them.
    tilt_sincos: (f64, f64),
    rear: JointState,
}

/// Where ψ̇ = 0 inside a step by the cubic Hermite interpolant of ψ through (0, 0, ψ̇0) and
/// (h, Δψ, ψ̇1): the first root τ ∈ (0, h] of its derivative (a quadratic). None if the
/// quadratic has no root in the step (rounding).
fn hermite_rate_root(dpsi: f64, v0: f64, v1: f64, h: f64) -> Option<f64> {
    // ψ̇(s·h) = qa s² + qb s + qc
    let k = -dpsi / h;
    let (qa, qb, qc) = (
        6.0 * k + 3.0 * (v0 + v1),
        -6.0 * k - 4.0 * v0 - 2.0 * v1,
        v0,
    );
    let root = if qa.abs() <= 1e-12 * (qb.abs() + qc.abs()) {
        (qb != 0.0).then(|| -qc / qb)
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        (disc >= 0.0).then(|| {
            // Both roots without cancellation; the first one in (0, 1].
            let q = -0.5 * (qb + qb.signum() * disc.sqrt());
            let (r1, r2) = (q / qa, if q != 0.0 { qc / q } else { f64::NAN });
            let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
            if lo > 0.0 && lo <= 1.0 {
                lo
            } else {
                hi
            }
        })
    }?;
    (root > 0.0 && root <= 1.0).then_some(root * h)
}

/// The step to the zero of f from x (f(x) = `fx`, f'(x) = `dfx`) on the parabola through
/// them and the earlier point `prev` = (x', f(x')): Newton's step with its quadratic term.
/// From the Hermite guess a plain Newton step leaves f''·δ²/2 ≈ 1e-13 to 1e-12 (above the
/// tolerance, so a third trial); this leaves the error of the curvature estimate.
fn newton_step(fx: f64, dfx: f64, prev: (f64, f64), x: f64) -> f64 {
    let d = -fx / dfx;
    let u = prev.0 - x;
    if u == 0.0 {
        return d;
    }
    // f(x + s) ≈ fx + dfx·s + c·s²; one fixed-point step on s = d − c·s²/dfx.
    let c = (prev.1 - fx - dfx * u) / (u * u);
    let corr = c * d * d / dfx;
    if corr.abs() < 0.5 * d.abs() {
        d - corr
    } else {
        d
    }
}

/// Narrows the bracket ((a, f(a) > 0), (b, f(b) ≤ 0)) with the trial (x, f(x)).
fn tighten(br: &mut ((f64, f64), (f64, f64)), x: f64, fx: f64) {
    if x > br.0 .0 && x < br.1 .0 {
        if fx > 0.0 {
            br.0 = (x, fx);
        } else {
            br.1 = (x, fx);
        }
    }
}

/// Regula falsi with the Illinois modification on [a, b] with f(a) > 0 ≥ f(b) or
/// f(a) < 0 ≤ f(b); returns the root's abscissa: to 1e-13 of the interval, or the first
/// point where |f| ≤ `f_tol` (the event functions are zero to rounding there; iterating on
/// would only move the root within the rounding of f).
#[inline(always)]
fn illinois(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut fa: f64,
    mut fb: f64,
    f_tol: f64,
) -> f64 {
    let tol = 1e-13 * (b - a).abs().max(1e-300);
    let mut side = 0;
    for _ in 0..60 {
        if (b - a).abs() <= tol || fa == fb {
            break;
        }
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = f(c);
        if fc.abs() <= f_tol {
            return c;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    // The root lies in [a, b]; return the end on the far side (the event has happened).
    b
}

/// One row of a recorded run (at a control instant).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sample {
    pub time: f64,
    pub body_offset: f64,
    pub measured_offset: f64,
    pub swing_angle: f64,
    pub forearm_pitch: f64,
    pub rear_pitch: f64,
    pub forearm_speed_command: f64,
    pub wind_force: f64,
    pub friction_torque: f64,
    pub contact: i8,
}

/// Figures of one run (true δ, sampled at every control instant including t = 0 and the end).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    pub peak_offset_mm: f64,
    pub peak_time_s: f64,
    pub min_offset_mm: f64,
    pub max_offset_mm: f64,
    pub mean_offset_mm: f64,
    pub std_offset_mm: f64,
    pub final_offset_mm: f64,
    pub forearm_pitch_min_deg: f64,
    pub forearm_pitch_max_deg: f64,
    pub rear_pitch_max_deg: f64,
    /// Largest |θ̇1| (rad/s) and |β| (rad) at the control instants.
    pub peak_forearm_speed: f64,
    pub max_swing_angle: f64,
    pub controller_faults: usize,
    pub counters: Counters,
    pub samples: usize,
}

/// Running statistics of δ: sums shifted by the first sample (so that the variance does
/// not cancel catastrophically, and without a division per sample as Welford's needs).
#[derive(Clone, Debug, Default)]
struct Stats {
    n: usize,
    shift: f64,
    sum: f64,
    sum2: f64,
    min: f64,
    max: f64,
    peak: f64,
    peak_t: f64,
}

/// `*m = max(*m, x)` for the run's trackers, by one comparison (f64::max's NaN handling
/// costs several instructions per call; the trackers start from finite values, and a NaN
/// `x` leaves them unchanged either way).
#[inline(always)]
fn raise(m: &mut f64, x: f64) {
    if x > *m {
        *m = x;
    }
}

/// `*m = min(*m, x)`, see [`raise`].
#[inline(always)]
fn lower(m: &mut f64, x: f64) {
    if x < *m {
        *m = x;
    }
}

impl Stats {
    #[inline]
    fn push(&mut self, t: f64, x: f64) {
        if self.n == 0 {
            self.min = x;
            self.max = x;
            self.shift = x;
        }
        self.n += 1;
        let d = x - self.shift;
        self.sum += d;
        self.sum2 += d * d;
        lower(&mut self.min, x);
        raise(&mut self.max, x);
        if x.abs() > self.peak {
            self.peak = x.abs();
            self.peak_t = t;
        }
    }

    fn mean(&self) -> f64 {
        self.shift + self.sum / self.n as f64
    }

    /// Population standard deviation.
    fn std(&self) -> f64 {
        let n = self.n as f64;
        let m = self.sum / n;
        (self.sum2 / n - m * m).max(0.0).sqrt()
    }
}

/// Result of [`run`].
#[derive(Clone, Debug)]
pub struct RunResult {
    pub summary: Summary,
    pub trace: Option<Vec<Sample>>,
}

/// Most control instants [`try_run`] records in a trace (80 bytes each, ≈ 160 MB;
/// 2000 s at 1 kHz — fifty paper crossings).
pub const MAX_RECORDED_SAMPLES: usize = 2_000_000;

/// As [`run`], but a recorded trace longer than [`MAX_RECORDED_SAMPLES`], or one the
/// allocator cannot provide, is an error instead of exhausting the machine's memory.
/// Use this for models built from user input.
pub fn try_run(
    model: &Model,
    controller: &mut dyn Controller,
    record: bool,
) -> Result<RunResult, SimError> {
    let trace = if record {
        let n = model.periods + 1;
        let too_long = || {
            SimError::invalid(
                "duration",
                format!(
                    "{} s at {} Hz records {n} samples; a recorded run keeps at most {MAX_RECORDED_SAMPLES}: shorten the run or lower integration.control_rate",
                    model.duration(),
                    1.0 / model.control_period
                ),
            )
        };
        if n > MAX_RECORDED_SAMPLES {
            return Err(too_long());
        }
        let mut v = Vec::new();
        v.try_reserve_exact(n).map_err(|_| too_long())?;
        Some(v)
    } else {
        None
    };
    Ok(run_with(model, controller, trace))
}

/// Runs a whole crossing with `controller` in the loop at the model's control rate.
/// With `record`, every control instant is kept in the trace (see [`try_run`] for a
/// bounded version).
pub fn run(model: &Model, controller: &mut dyn Controller, record: bool) -> RunResult {
    let trace = record.then(|| Vec::with_capacity(model.periods + 1));
    run_with(model, controller, trace)
}

/// The run loop, compiled twice on x86-64: for any CPU and, picked at run time, with AVX2
/// and FMA. The whole period (fast plant step, observation, sensor) is inlined into the
/// loop; AVX's three-operand instructions save about a sixth of its instructions (most of
/// them register copies; x86-64's SSE2 baseline has two-operand forms only), and the
/// physics' fused multiply-adds (`f64::mul_add`) become one instruction each, which
/// shortens the chain of dependent operations through a plant step, the loop's real cost.
/// The results are the same bits either way: a fused multiply-add is rounded once by IEEE
/// 754 on every machine, and the portable build computes it with libm's `fma` (slower,
/// and on x86-64 CPUs without FMA — none made since 2013 — much slower, but equal).
fn run_with(
    model: &Model,
    controller: &mut dyn Controller,
    trace: Option<Vec<Sample>>,
) -> RunResult {
    #[cfg(target_arch = "x86_64")]
    if fused_multiply_add() {
        // SAFETY: the CPU has AVX2 and FMA, checked just above.
        return unsafe { run_with_avx2(model, controller, trace) };
    }
    run_loop(model, controller, trace, false)
}

/// Whether this CPU has AVX2 and FMA, the features the fast builds of the run loop and
/// the plant step are compiled for.
#[inline(always)]
fn fused_multiply_add() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn run_with_avx2(
    model: &Model,
    controller: &mut dyn Controller,
    trace: Option<Vec<Sample>>,
) -> RunResult {
    run_loop(model, controller, trace, true)
}

#[inline(always)]
fn run_loop(
    model: &Model,
    controller: &mut dyn Controller,
    mut trace: Option<Vec<Sample>>,
    fma: bool,
) -> RunResult {
    let mut d = model.make_data();
    // The portable loop calls the portable general step (the same bits, see `run_with`).
    d.fast.fma &= fma;
    // The schedule out of `d` for the run (read in place each period), put back below.
    let schedule = d.fast.schedule.take();
    controller.reset();
    let mut st = Stats::default();
    let mut th1 = (f64::INFINITY, f64::NEG_INFINITY);
    let mut th5max = f64::NEG_INFINITY;
    let mut faults = 0;
    let mut peak_speed = 0.0;
    let mut cmd = Command {
        forearm_speed: 0.0,
        fault: None,
    };
    // max |β| = asin(max |δ/l8|): asin is increasing, so one call at the end.
    let mut max_sin_beta: f64 = 0.0;
    for k in 0..=model.periods {
        let core = model.observe_core(&d);
        let m = model.measure_core(&mut d, &core);
        if k < model.periods {
            cmd = controller.step(&m);
            if cmd.fault.is_some() {
                faults += 1;
            }
        }
        st.push(d.time, core.body_offset);
        lower(&mut th1.0, d.forearm_pitch);
        raise(&mut th1.1, d.forearm_pitch);
        raise(&mut th5max, core.rear.angle);
        raise(&mut peak_speed, d.forearm_rate.abs());
        raise(
            &mut max_sin_beta,
            (core.body_offset / core.line_to_box).abs(),
        );
        if let Some(tr) = trace.as_mut() {
            let o = model.observation(&d, &core);
            tr.push(Sample {
                time: o.time,
                body_offset: o.body_offset,
                measured_offset: m.body_offset,
                swing_angle: o.swing_angle,
                forearm_pitch: o.forearm_pitch,
                rear_pitch: o.rear_pitch,
                forearm_speed_command: cmd.forearm_speed,
                wind_force: o.wind_force,
                friction_torque: o.friction_torque,
                contact: o.contact.code(),
            });
        }
        if k < model.periods {
            model.step_inline(&mut d, schedule.as_deref(), cmd.forearm_speed);
        }
    }
    d.fast.schedule = schedule;
    let max_beta = max_sin_beta.min(1.0).asin();
    let o = model.observe(&d);
    let deg = 180.0 / core::f64::consts::PI;
    RunResult {
        summary: Summary {
            peak_offset_mm: st.peak * 1e3,
            peak_time_s: st.peak_t,
            min_offset_mm: st.min * 1e3,
            max_offset_mm: st.max * 1e3,
            mean_offset_mm: st.mean() * 1e3,
            std_offset_mm: st.std() * 1e3,
            final_offset_mm: o.body_offset * 1e3,
            forearm_pitch_min_deg: th1.0 * deg,
            forearm_pitch_max_deg: th1.1 * deg,
            rear_pitch_max_deg: th5max * deg,
            peak_forearm_speed: peak_speed,
            max_swing_angle: max_beta,
            controller_faults: faults,
            counters: d.counters,
            samples: st.n,
        },
        trace,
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

#[cfg(test)]
mod fast_path_tests {
    use super::*;
    use crate::{builtin, calibrate::HoldStill, Scenario};

    /// A proportional–derivative law on δ that keeps the joint moving (so the servo, the
    /// stick/slip events and the forearm's anchors are all exercised).
    struct Pd;
    impl Controller for Pd {
        fn step(&mut self, m: &Measurement) -> Command {
            Command {
                forearm_speed: (8.0 * m.body_offset + 0.5 * m.body_offset_rate).clamp(-1.0, 1.0),
                fault: None,
            }
        }
        fn reset(&mut self) {}
    }

    fn offsets(m: &Model, ctl: &mut dyn Controller, fast: bool) -> (Vec<f64>, Counters) {
        offsets_with(m, ctl, |d| d.fast.enabled = fast)
    }

    /// δ at every control instant and the counters, with `setup` applied to the run's data.
    fn offsets_with(
        m: &Model,
        ctl: &mut dyn Controller,
        setup: impl FnOnce(&mut Data),
    ) -> (Vec<f64>, Counters) {
        let mut d = m.make_data();
        setup(&mut d);
        let mut out = vec![];
        for _ in 0..m.periods {
            let meas = m.measure(&mut d);
            out.push(m.observe(&d).body_offset);
            let c = ctl.step(&meas);
            m.step(&mut d, c.forearm_speed);
        }
        (out, d.counters)
    }

    fn model(name: &str) -> Model {
        Scenario::from_toml_str(builtin::scenario_text(name).unwrap())
            .unwrap()
            .build()
            .unwrap()
    }

    #[test]
    fn the_fast_path_agrees_with_the_general_step() {
        let mut three =
            Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
        three.integration.substeps = 3;
        three.duration = 12.0;
        let cases = [
            ("paper-tail", model("paper-tail")),
            ("paper-prototype-fans", model("paper-prototype-fans")),
            ("paper-tail, 3 substeps, 12 s", three.build().unwrap()),
        ];
        for (name, m) in &cases {
            for pd in [false, true] {
                let ctl = || -> Box<dyn Controller> {
                    if pd {
                        Box::new(Pd)
                    } else {
                        Box::new(HoldStill)
                    }
                };
                let (fast, cf) = offsets(m, ctl().as_mut(), true);
                let (general, cg) = offsets(m, ctl().as_mut(), false);
                let worst = fast
                    .iter()
                    .zip(&general)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                eprintln!("{name}, pd {pd}: largest difference {worst:.2e} m");
                assert!(
                    worst < 1e-9,
                    "{name}, pd {pd}: fast and general differ by {worst} m"
                );
                assert_eq!(cf.breakaways, cg.breakaways, "{name}, pd {pd}");
                assert_eq!(cf.sticks, cg.sticks, "{name}, pd {pd}");
                assert_eq!(cf.plant_steps, cg.plant_steps, "{name}, pd {pd}");
            }
        }
    }

    /// The servo's exponential by its Taylor polynomial is libm's to an ulp on its range,
    /// and libm's itself outside it.
    #[test]
    fn the_small_exponential_is_libms_to_an_ulp() {
        for k in 0..=10_000 {
            let x = -0.125 * k as f64 / 10_000.0;
            let (a, b) = (exp_of_negative(x), x.exp());
            assert!((a - b).abs() <= f64::EPSILON * b, "{x}: {a} vs {b}");
        }
        for x in [-0.2, -3.0, 0.5] {
            assert_eq!(exp_of_negative(x), x.exp());
        }
    }

    /// A zero of ψ̇ carried from the first trial by Taylor's formula is where a second RK4
    /// trial puts it: a crossing with thousands of slip reversals (a noisy sensor in the
    /// loop) has the same events and δ to 1e-12 m either way.
    #[test]
    fn the_taylor_root_gives_the_trials_result() {
        let mut sc =
            Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
        sc.sensor.noise_std = 0.0005;
        sc.duration = 12.0;
        let m = sc.build().unwrap();
        let run = |taylor: bool| offsets_with(&m, &mut Pd, |d| d.fast.root_by_taylor = taylor);
        let ((taylor, ct), (trials, cr)) = (run(true), run(false));
        assert!(ct.reversals > 500, "{ct:?}");
        // Kinetic = static friction here, so slips that die out right after a breakaway
        // occur; each is located (they once exhausted the event budget).
        assert_eq!(ct.unresolved_events, 0, "{ct:?}");
        assert_eq!(ct, cr);
        let worst = taylor
            .iter()
            .zip(&trials)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "{} reversals: largest difference {worst:.2e} m",
            ct.reversals
        );
        assert!(worst < 1e-12, "Taylor and trials differ by {worst} m");
    }

    /// The tilt cache gives what the anchor gives: from the cache only for the same φ about
    /// the same anchor, recomputed for another φ or after the anchor moved.
    #[test]
    fn the_tilt_cache_gives_the_anchors_bits() {
        let mut anchor = Anchor::new(0.01);
        let mut cache = TiltCache::EMPTY;
        for phi in [0.011, 0.0123, 0.0123, 0.009, 0.0149, 0.0151, 0.0151, 0.02] {
            let a = Anchor::near_or_new(&mut anchor, phi);
            let got = cache.get(&a, phi);
            let want = a.at(phi);
            assert_eq!(
                (got.0.to_bits(), got.1.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "φ = {phi}"
            );
            cache.set(&a, phi, got);
        }
        // A stale entry (same φ, another anchor) is not used.
        let far = Anchor::new(0.0);
        cache.set(&far, 0.004, (0.0, 1.0));
        let near = Anchor::new(0.003);
        assert_eq!(cache.get(&near, 0.004), near.at(0.004));
    }

    /// The run loop as `run` picks it (compiled for AVX2 + FMA where the CPU has them, with
    /// the general plant step's FMA build) gives the portable loop's bits (with the portable
    /// general step, its fused multiply-adds by libm), in every recorded signal and the
    /// summary: with a noisy, biased sensor and a moving joint, so that events and the
    /// general step are exercised too.
    #[test]
    fn the_avx2_run_loop_gives_the_portable_loops_bits() {
        let mut sc =
            Scenario::from_toml_str(builtin::scenario_text("paper-prototype-fans").unwrap())
                .unwrap();
        sc.sensor.noise_std = 5e-4;
        sc.sensor.bias = 3e-4;
        sc.duration = 10.0;
        let m = sc.build().unwrap();
        #[cfg(target_arch = "x86_64")]
        eprintln!("AVX2 and FMA: {}", fused_multiply_add());
        let picked = run(&m, &mut Pd, true);
        let portable = run_loop(&m, &mut Pd, Some(Vec::new()), false);
        let bits = |r: &RunResult| -> Vec<u64> {
            let mut v = vec![];
            for x in r.trace.as_ref().unwrap() {
                v.extend(
                    [
                        x.time,
                        x.body_offset,
                        x.measured_offset,
                        x.swing_angle,
                        x.forearm_pitch,
                        x.rear_pitch,
                        x.forearm_speed_command,
                        x.wind_force,
                        x.friction_torque,
                        x.contact as f64,
                    ]
                    .map(f64::to_bits),
                );
            }
            v
        };
        assert!(picked.summary.counters.sticks > 10, "events exercised");
        assert_eq!(bits(&picked), bits(&portable));
        assert_eq!(
            format!("{:?}", picked.summary),
            format!("{:?}", portable.summary)
        );
    }

    /// On a parabola the quadratic Newton step lands far closer to the root than Newton's:
    /// Newton's error is the curvature term q·d², this one's about 2q·d times that.
    #[test]
    fn the_quadratic_newton_step_beats_newtons_on_a_parabola() {
        // f(x) = −(x − r)(1 − q·(x − r)): a root at r, falling through it as ψ̇·dir does.
        let (r, q) = (3e-4, 400.0);
        let f = |x: f64| -(x - r) * (1.0 - q * (x - r));
        let df = |x: f64| -(1.0 - 2.0 * q * (x - r));
        let (x, prev) = (r - 2e-6, r - 5e-5);
        let step = newton_step(f(x), df(x), (prev, f(prev)), x);
        let plain = -f(x) / df(x);
        let (e_quad, e_plain) = ((x + step - r).abs(), (x + plain - r).abs());
        assert!(e_plain > 1e-9, "the example is curved enough: {e_plain:e}");
        assert!(
            e_quad < 1e-2 * e_plain,
            "quadratic {e_quad:e} vs Newton {e_plain:e}"
        );
        // Without an earlier point it is Newton's step.
        assert_eq!(newton_step(f(x), df(x), (x, f(x)), x), plain);
    }

    #[test]
    fn the_hermite_guess_is_exact_for_a_cubic_swing() {
        // ψ(τ) = v0·τ + b·τ² + c·τ³ is its own Hermite interpolant: the guess is ψ̇'s root.
        let h = 1e-3;
        for &(v0, root2) in &[(0.02, 4e-4), (-0.5, 9.9e-4), (1e-6, 1e-5)] {
            // ψ̇(τ) = v0 (1 − τ/r)(1 + τ/r2) with roots r and −r2 (outside the step).
            let r = root2;
            let r2 = 3e-3;
            let rate = |t: f64| v0 * (1.0 - t / r) * (1.0 + t / r2);
            let psi =
                |t: f64| v0 * (t + t * t * (1.0 / r2 - 1.0 / r) / 2.0 - t * t * t / (3.0 * r * r2));
            let guess = hermite_rate_root(psi(h), rate(0.0), rate(h), h).unwrap();
            assert!((guess - r).abs() < 1e-15, "{guess} vs {r}");
        }
        // No sign change in the step: no root.
        assert!(hermite_rate_root(1e-5, 0.01, 0.01, 1e-3).is_none());
    }

    #[test]
    fn a_biased_sensor_reads_l8_sin_of_beta_plus_the_bias() {
        // The addition-theorem path (noise and bias, no quantisation or latency) against
        // asin then sin, over a whole swinging crossing, for small and large biases.
        for bias in [3e-4, -0.004, 0.0099, 0.05] {
            let mut s =
                Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
            s.sensor.bias = bias;
            s.duration = 20.0;
            let m = s.build().unwrap();
            let mut d = m.make_data();
            let mut worst: f64 = 0.0;
            for _ in 0..m.periods {
                let core = m.observe_core(&d);
                let meas = m.measure_core(&mut d, &core);
                let l8 = core.line_to_box;
                let expect = l8 * ((core.body_offset / l8).asin() + bias).sin();
                worst = worst.max((meas.body_offset - expect).abs());
                m.step(&mut d, 0.0);
            }
            assert!(worst < 1e-15, "bias {bias}: {worst:e} m");
        }
    }

    #[test]
    fn a_model_changed_after_its_first_run_does_not_use_stale_tables() {
        let mut m = model("paper-calm");
        run(&m, &mut HoldStill, false);
        let tail = model("paper-tail");
        m.wind = tail.wind.clone();
        m.breaks = tail.breaks.clone();
        // The stale schedule is refused (the inputs are evaluated directly), so the result
        // is the tailwind's, to rounding (the two ways round differently).
        let changed = run(&m, &mut HoldStill, false).summary.peak_offset_mm;
        let fresh = run(&tail, &mut HoldStill, false).summary.peak_offset_mm;
        assert!((changed - fresh).abs() < 1e-9, "{changed} vs {fresh} mm");
        assert!(
            (changed
                - run(&model("paper-calm"), &mut HoldStill, false)
                    .summary
                    .peak_offset_mm)
                .abs()
                > 1.0
        );
        // A clone starts without the cache and tabulates its own inputs.
        let c = m.clone();
        assert!(c.schedule.get().is_none());
        assert_eq!(run(&c, &mut HoldStill, false).summary.peak_offset_mm, fresh);
    }
}
