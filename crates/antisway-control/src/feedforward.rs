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
//! `antisway-model`; one warm-started Newton solve per sample). Optionally the balance
//! is solved for an estimated wind force instead of zero, and that estimate's rate is
//! fed forward too (see [`FeedforwardSettings::wind_estimate_gain`]).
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
        let s = self
            .robot
            .zero_offset_solution(rear, wind, friction, self.wind_lever, self.last)
            .ok()?;
        self.last = s.forearm_pitch;
        Some(Balance {
            forearm_pitch: s.forearm_pitch,
            d_forearm_d_rear: s.d_forearm_d_rear,
            d_forearm_d_wind: s.d_forearm_d_wind,
        })
    }
}

/// Settings of the feedforward part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedforwardSettings {
    /// Multiplier on ω_ff (1: the full inverse-statics rate).
    pub feedforward_gain: f64,
    /// 0 disables the wind estimate. Otherwise the controller integrates an equivalent
    /// tailwind force F̂ (N) from the measured offset, dF̂/dt = gain·δ (N/(m·s)), and
    /// feeds forward the rate of θ1*(θ5, F̂) as well.
    pub wind_estimate_gain: f64,
}

impl Default for FeedforwardSettings {
    fn default() -> Self {
        FeedforwardSettings {
            feedforward_gain: 1.0,
            wind_estimate_gain: 0.0,
        }
    }
}

impl FeedforwardSettings {
    pub(crate) fn check(&self) -> Result<(), &'static str> {
        if !self.feedforward_gain.is_finite() {
            return Err("feedforward_gain must be finite");
        }
        if !(self.wind_estimate_gain.is_finite() && self.wind_estimate_gain >= 0.0) {
            return Err("wind_estimate_gain must be ≥ 0");
        }
        Ok(())
    }
}

/// Inverse-statics rate feedforward + the paper's fuzzy PID.
pub struct FeedforwardFuzzyPid<S: GainSchedule, B: BalancePose> {
    feedback: FuzzyPid<S>,
    balance: B,
    settings: FeedforwardSettings,
    wind_estimate: f64,
    last_feedforward: f64,
}

impl<S: GainSchedule, B: BalancePose> FeedforwardFuzzyPid<S, B> {
    pub fn new(feedback: FuzzyPid<S>, balance: B, settings: FeedforwardSettings) -> Self {
        FeedforwardFuzzyPid {
            feedback,
            balance,
            settings,
            wind_estimate: 0.0,
            last_feedforward: 0.0,
        }
    }
    /// The feedforward speed of the last sample (rad/s).
    pub fn last_feedforward(&self) -> f64 {
        self.last_feedforward
    }
    /// The current equivalent wind-force estimate (N).
    pub fn wind_estimate(&self) -> f64 {
        self.wind_estimate
    }
    pub fn feedback(&self) -> &FuzzyPid<S> {
        &self.feedback
    }

    fn feedforward(&mut self, m: &Measurement, rear_pitch: f64, rear_rate: f64) -> Option<f64> {
        let gain = self.settings.wind_estimate_gain;
        // dF̂/dt: a positive offset is what a tailwind makes, so it integrates as one.
        let wind_rate = gain * m.body_offset;
        let b = self.balance.balance(rear_pitch, self.wind_estimate, 0.0)?;
        if gain > 0.0 {
            self.wind_estimate += wind_rate * m.dt;
        }
        Some(b.d_forearm_d_rear * rear_rate + b.d_forearm_d_wind * wind_rate)
    }
}

impl<S: GainSchedule, B: BalancePose> Controller for FeedforwardFuzzyPid<S, B> {
    fn step(&mut self, m: &Measurement) -> Command {
        if !m.is_valid() {
            return Command::halt(Fault::NonFiniteMeasurement);
        }
        let (ff, fault) = match m.rear_pitch {
            Some((p, r)) => match self.feedforward(m, p, r) {
                Some(v) if v.is_finite() => (v * self.settings.feedforward_gain, None),
                // No balancing pose (out of the joint's range): feedback alone.
                _ => (0.0, None),
            },
            None => (0.0, Some(Fault::MissingPlan)),
        };
        self.last_feedforward = ff;
        let mut cmd = self.feedback.step_with_feedforward(m, ff);
        if cmd.fault.is_none() {
            cmd.fault = fault;
        }
        cmd
    }
    fn reset(&mut self) {
        self.feedback.reset();
        self.wind_estimate = 0.0;
        self.last_feedforward = 0.0;
    }
}
