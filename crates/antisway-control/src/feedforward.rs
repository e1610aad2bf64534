//! `feedforward-fuzzy-pid` (ours, beyond the paper).
//!
//! The rear arm's plan θ5(t) is known before the crossing, and the inverse moment
//! balance gives the forearm pitch θ1*(θ5) that keeps δ = 0 in static balance. The
//! paper's fuzzy PID only reacts once δ has moved; feeding the rate
//! ω_ff = dθ1*/dθ5 · θ̇5 forward lets the joint move *with* the plan, and the fuzzy PID
//! (the paper's, unchanged) corrects only what the statics does not know — swing
//! dynamics, friction, wind.
//!
//! dθ1*/dθ5 comes with the inverse solution (implicit-function theorem in
//! `antisway-model`; one warm-started Newton solve per sample).
//!
//! The plan is known but the wind and the friction are not, and a 10 N gust moves δ
//! faster than the fuzzy PID reacts. So, optionally (on in `controllers/`), a
//! disturbance observer estimates what still moves δ once the plan is fed forward:
//! an extended state observer on δ̇ = b0·(ω − ω_ff) + f (b0 = ∂δ/∂θ1 with the wheel
//! sticking, from the robot model; poles at −ω_o) gives f̂, and −f̂/b0 is added to ω.
//! Because the observer is told about ω_ff, it sees only the residual (wind,
//! friction, swing) and does not undo the feedforward.
use crate::fuzzy_pid::{FuzzyPid, GainSchedule};
use crate::{Command, Controller, Fault, Measurement};

/// The statically balancing forearm pitch θ1* and its sensitivities.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Balance {
    /// θ1* (rad).
    pub forearm_pitch: f64,
    /// dθ1*/dθ5 (rad/rad).
    pub d_forearm_d_rear: f64,
    /// dθ1*/dF_w (rad/N).
    pub d_forearm_d_wind: f64,
}

/// The inverse statics the feedforward needs: θ1* (rad) that makes δ = 0 for a rear
/// pitch θ5 (rad), a wind force on the box (N, + = tailwind) and a friction torque at
/// the wheel (N·m); `None` when there is no such θ1 within the joint's range.
pub trait BalancePose {
    fn balance(
        &mut self,
        rear_pitch: f64,
        wind_force: f64,
        friction_torque: f64,
    ) -> Option<Balance>;
}

impl<B: BalancePose + ?Sized> BalancePose for alloc::boxed::Box<B> {
    fn balance(&mut self, r: f64, w: f64, f: f64) -> Option<Balance> {
        (**self).balance(r, w, f)
    }
}

/// [`BalancePose`] from the robot model's inverse statics (warm-started from the last
/// solution).
#[derive(Clone, Debug)]
pub struct ModelBalance {
    robot: antisway_model::Robot,
    /// Where the wind acts below the box centre (m), as the model takes it.
    wind_lever: f64,
    last: f64,
}

impl ModelBalance {
    pub fn new(robot: antisway_model::Robot, wind_lever: f64) -> Self {
        ModelBalance {
            robot,
            wind_lever,
            last: 0.0,
        }
    }
}

impl BalancePose for ModelBalance {
    fn balance(&mut self, rear: f64, wind: f64, friction: f64) -> Option<Balance> {
        let loads = antisway_model::Loads {
            wind_force: wind,
            friction_torque: friction,
            wind_lever: self.wind_lever,
        };
        let s = self
            .robot
            .zero_offset_solution(rear, loads, self.last)
            .ok()?;
        self.last = s.forearm_pitch;
        Some(Balance {
            forearm_pitch: s.forearm_pitch,
            d_forearm_d_rear: s.d_forearm_d_rear,
            d_forearm_d_wind: s.d_forearm_d_wind,
        })
    }
}

/// θ1*(θ5) and dθ1*/dθ5 at zero wind and friction — all the feedforward asks of the inverse
/// statics — tabulated once on evenly spaced rear pitches, so a step costs a linear
/// interpolation (~30 instructions) instead of a Newton solve (~3 000). Built once per robot
/// and shared (`Arc`) by every controller of a sweep. The interpolation error on dθ1*/dθ5 is
/// h²/8·|d³θ1*/dθ5³| with h the node spacing; [`BalanceTable::max_error`] measures it.
#[derive(Clone, Debug, PartialEq)]
pub struct BalanceTable {
    rear_min: f64,
    rear_max: f64,
    inv_step: f64,
    /// (θ1*, dθ1*/dθ5, dθ1*/dF_w) per node; NaN where no balancing pose is within the
    /// joint's range.
    nodes: alloc::vec::Vec<[f64; 3]>,
}

/// Nodes of the [`BalanceTable`] sweeps build (over the paper robot's ±60°: 2 mrad apart; 24 kB).
pub const DEFAULT_BALANCE_TABLE_POINTS: usize = 1025;

/// The largest error on dθ1*/dθ5 (rad/rad) a [`BalanceTable`] of
/// [`DEFAULT_BALANCE_TABLE_POINTS`] may have on the paper robot (a test checks it); at a
/// plan rate of 0.03 rad/s it moves ω_ff by at most 3·10⁻⁸ rad/s.
pub const BALANCE_TABLE_SLOPE_TOLERANCE: f64 = 1e-6;

/// Smallest and largest node count of a [`BalanceTable`].
pub const BALANCE_TABLE_POINTS: (usize, usize) = (2, 1 << 20);

impl BalanceTable {
    /// Tabulates `balance` (zero wind and friction) on `points` rear pitches from `rear_min`
    /// to `rear_max` (rad), solving from the middle outwards so each solve starts next to
    /// the previous solution. `None` for fewer than 2 or more than 2²⁰ points or a bad range.
    pub fn tabulate<B: BalancePose + ?Sized>(
        balance: &mut B,
        rear_min: f64,
        rear_max: f64,
        points: usize,
    ) -> Option<BalanceTable> {
        let (lo, hi) = BALANCE_TABLE_POINTS;
        let range_ok = rear_min.is_finite() && rear_max.is_finite() && rear_min < rear_max;
        if !((lo..=hi).contains(&points) && range_ok) {
            return None;
        }
        let step = (rear_max - rear_min) / (points - 1) as f64;
        let at = |i: usize| {
            if i + 1 == points {
                rear_max
            } else {
                rear_min + step * i as f64
            }
        };
        let mut nodes = alloc::vec![[f64::NAN; 3]; points];
        let mid = points / 2;
        let mut solve = |i: usize| {
            if let Some(b) = balance.balance(at(i), 0.0, 0.0) {
                nodes[i] = [b.forearm_pitch, b.d_forearm_d_rear, b.d_forearm_d_wind];
            }
        };
        for i in (0..=mid).rev() {
            solve(i);
        }
        for i in mid + 1..points {
            solve(i);
        }
        Some(BalanceTable {
            rear_min,
            rear_max,
            inv_step: 1.0 / step,
            nodes,
        })
    }

    /// `points` nodes over `robot`'s rear-pitch range, from its exact inverse statics.
    pub fn for_robot(
        robot: &antisway_model::Robot,
        wind_lever: f64,
        points: usize,
    ) -> Option<BalanceTable> {
        let mut exact = ModelBalance::new(robot.clone(), wind_lever);
        Self::tabulate(
            &mut exact,
            robot.rear_pitch_min,
            robot.rear_pitch_max,
            points,
        )
    }

    /// Number of nodes.
    pub fn points(&self) -> usize {
        self.nodes.len()
    }

    /// θ1* and its sensitivities at `rear_pitch` by linear interpolation; `None` outside the table's
    /// range, for NaN, or in a cell touching a node without a balancing pose.
    #[inline]
    pub fn lookup(&self, rear_pitch: f64) -> Option<Balance> {
        if !(rear_pitch >= self.rear_min && rear_pitch <= self.rear_max) {
            return None;
        }
        let x = (rear_pitch - self.rear_min) * self.inv_step;
        // 0 ≤ x ≤ 2²⁰, so truncation is floor, and 32 bits convert faster; the last node's
        // cell is the one before it.
        let i = (x as u32 as usize).min(self.nodes.len() - 2);
        let t = x - i as f64;
        // The cell's two nodes: one range test.
        let [a, b] = self.nodes[i..i + 2] else {
            unreachable!("a range of two nodes");
        };
        let forearm_pitch = a[0] + t * (b[0] - a[0]);
        let d_forearm_d_rear = a[1] + t * (b[1] - a[1]);
        if !(forearm_pitch.is_finite() && d_forearm_d_rear.is_finite()) {
            return None;
        }
        Some(Balance {
            forearm_pitch,
            d_forearm_d_rear,
            d_forearm_d_wind: a[2] + t * (b[2] - a[2]),
        })
    }

    /// Largest |Δθ1*| and |ΔdΘ1*/dθ5| against `exact` at the midpoints of the cells (where
    /// linear interpolation errs most), over the cells where both answer.
    pub fn max_error<B: BalancePose + ?Sized>(&self, exact: &mut B) -> (f64, f64) {
        let mut worst = (0.0f64, 0.0f64);
        for i in 0..self.nodes.len() - 1 {
            let r = self.rear_min + (i as f64 + 0.5) / self.inv_step;
            if let (Some(t), Some(e)) = (self.lookup(r), exact.balance(r, 0.0, 0.0)) {
                worst.0 = worst.0.max((t.forearm_pitch - e.forearm_pitch).abs());
                worst.1 = worst.1.max((t.d_forearm_d_rear - e.d_forearm_d_rear).abs());
            }
        }
        worst
    }
}

/// [`BalancePose`] from a shared [`BalanceTable`]: zero wind and friction only (all the
/// feedforward asks); other loads get `None`.
#[derive(Clone, Debug)]
pub struct TabulatedBalance(pub alloc::sync::Arc<BalanceTable>);

impl BalancePose for TabulatedBalance {
    #[inline]
    fn balance(&mut self, rear: f64, wind: f64, friction: f64) -> Option<Balance> {
        if wind == 0.0 && friction == 0.0 {
            self.0.lookup(rear)
        } else {
            None
        }
    }
}

/// Settings of the feedforward part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedforwardSettings {
    /// Multiplier on ω_ff (1: the full inverse-statics rate).
    pub feedforward_gain: f64,
    /// ω_o (rad/s) of the disturbance observer; 0 = no observer.
    pub observer_bandwidth: f64,
    /// b0 = ∂δ/∂θ1 (m/rad) the observer assumes.
    pub input_gain: f64,
}

impl Default for FeedforwardSettings {
    fn default() -> Self {
        FeedforwardSettings {
            feedforward_gain: 1.0,
            observer_bandwidth: 0.0,
            input_gain: -0.17,
        }
    }
}

impl FeedforwardSettings {
    /// Validates the settings for a loop of period `dt` (s): the first bad value's key in
    /// the controller file's `[feedforward]` section and why. A running observer's bandwidth
    /// must be at least [`crate::config::BANDWIDTH_MIN`] and its b0 within
    /// [`crate::config::INPUT_GAIN_RANGE`] in size (see there).
    pub(crate) fn check(&self, dt: f64) -> Result<(), crate::config::Refusal> {
        if !crate::config::multiplier_ok(self.feedforward_gain) {
            return Err((
                "feedforward.gain",
                "must be a finite number within ±1e6 (a multiplier on ω_ff; 1: the full rate, \
                 0: off), and 0 or at least 1e-12 in size (a smaller one underflows to no \
                 feedforward, silently)",
            ));
        }
        let wo = self.observer_bandwidth;
        if !(wo.is_finite() && (wo == 0.0 || wo >= crate::config::BANDWIDTH_MIN)) {
            return Err((
                "feedforward.observer_bandwidth",
                "must be 0 (no observer) or at least 0.001 rad/s: a slower observer (a time \
                 constant above 1000 s) estimates nothing within a run, and toward 0 ω_o² \
                 underflows, leaving the observer on but silently doing nothing",
            ));
        }
        // Forward-Euler observer: 2·ω_o·dt < 1 keeps it well inside stability.
        if 2.0 * wo * dt >= 1.0 {
            return Err((
                "feedforward.observer_bandwidth",
                "too high for the sample period (need 2·ω_o·dt < 1)",
            ));
        }
        if wo > 0.0 && !crate::config::input_gain_ok(self.input_gain) {
            return Err((
                "feedforward.input_gain",
                "b0 = ∂δ/∂θ1 must be 1e-6 to 1e6 m/rad in size, either sign (the paper robot's \
                 is about -0.17): the observer divides by it, and outside that range its \
                 correction underflows to nothing or overflows (left out, b0 is the robot \
                 model's)",
            ));
        }
        Ok(())
    }
}

/// Observer state: z1 ≈ δ, z2 ≈ f (the residual disturbance, m/s).
#[derive(Clone, Copy, Debug, Default)]
struct Observer {
    started: bool,
    z1: f64,
    z2: f64,
    /// ω − ω_ff actually applied over the last sample (rad/s).
    last_input: f64,
}

/// Inverse-statics rate feedforward + the paper's fuzzy PID (+ optional disturbance observer).
pub struct FeedforwardFuzzyPid<S: GainSchedule, B: BalancePose> {
    feedback: FuzzyPid<S>,
    balance: B,
    settings: FeedforwardSettings,
    observer: Observer,
    last_feedforward: f64,
}

impl<S: GainSchedule, B: BalancePose> FeedforwardFuzzyPid<S, B> {
    pub fn new(feedback: FuzzyPid<S>, balance: B, settings: FeedforwardSettings) -> Self {
        FeedforwardFuzzyPid {
            feedback,
            balance,
            settings,
            observer: Observer::default(),
            last_feedforward: 0.0,
        }
    }
    /// The plan feedforward speed of the last sample (rad/s).
    pub fn last_feedforward(&self) -> f64 {
        self.last_feedforward
    }
    /// The observer's residual-disturbance estimate f̂ (m/s); 0 without observer.
    pub fn disturbance_estimate(&self) -> f64 {
        self.observer.z2
    }
    pub fn feedback(&self) -> &FuzzyPid<S> {
        &self.feedback
    }

    /// Updates the observer with this sample's δ; returns the compensation −f̂/b0 (rad/s).
    fn compensation(&mut self, m: &Measurement) -> Option<f64> {
        let wo = self.settings.observer_bandwidth;
        if wo == 0.0 {
            return Some(0.0);
        }
        let b0 = self.settings.input_gain;
        let o = &mut self.observer;
        if !o.started {
            *o = Observer {
                started: true,
                z1: m.body_offset,
                ..Observer::default()
            };
        } else {
            let err = m.body_offset - o.z1;
            let z1 = o.z1 + m.dt * (o.z2 + b0 * o.last_input + 2.0 * wo * err);
            let z2 = o.z2 + m.dt * wo * wo * err;
            if !(z1.is_finite() && z2.is_finite()) {
                return None;
            }
            o.z1 = z1;
            o.z2 = z2;
        }
        Some(-o.z2 / b0)
    }
}

impl<S: GainSchedule, B: BalancePose> Controller for FeedforwardFuzzyPid<S, B> {
    fn step(&mut self, m: &Measurement) -> Command {
        if !m.is_valid() {
            return Command::halt(Fault::InvalidMeasurement);
        }
        let (ff, fault) = match m.rear_pitch {
            Some((p, r)) => match self.balance.balance(p, 0.0, 0.0) {
                Some(b) => {
                    let v = b.d_forearm_d_rear * r * self.settings.feedforward_gain;
                    (if v.is_finite() { v } else { 0.0 }, None)
                }
                // No balancing pose within the joint's range: feedback alone.
                None => (0.0, None),
            },
            None => (0.0, Some(Fault::MissingPlan)),
        };
        let Some(comp) = self.compensation(m) else {
            return Command::halt(Fault::NonFiniteOutput);
        };
        self.last_feedforward = ff;
        let mut cmd = self.feedback.step_with_feedforward(m, ff + comp);
        // The observer learns from what was actually applied beyond the plan's share.
        self.observer.last_input = cmd.forearm_speed - ff;
        if cmd.fault.is_none() {
            cmd.fault = fault;
        }
        cmd
    }
    fn reset(&mut self) {
        self.feedback.reset();
        self.observer = Observer::default();
        self.last_feedforward = 0.0;
    }
    fn gains_in_use(&self) -> Option<crate::PidGains> {
        self.feedback.gains_in_use()
    }
}
