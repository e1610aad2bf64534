//! `feedforward-fuzzy-pid` (ours, beyond the paper).
//!
//! The rear arm's plan θ5(t) is known before the crossing, and the inverse moment
//! balance gives the forearm pitch θ1*(θ5) that keeps δ = 0 in static balance. The
//! paper's fuzzy PID only reacts once δ has moved; feeding the rate
//! ω_ff = dθ1*/dθ5 · θ̇5 forward lets the joint move *with* the plan, and the fuzzy PID
//! (the paper's, unchanged) corrects only what the statics does not know — swing
//! dynamics, friction, wind.
//!
//! dθ1*/dθ5 is a central difference of the inverse balance over θ5 ± 10⁻⁴ rad (the
//! balance is smooth; the inverse is a warm-started Newton solve, so this costs two
//! cheap solves per sample). Optionally the balance is solved for an estimated wind
//! force instead of zero (see [`FeedforwardSettings::wind_estimate_gain`]).
use crate::fuzzy_pid::{FuzzyPid, GainSchedule};
use crate::{Command, Controller, Fault, Measurement};

/// The inverse statics the feedforward needs: the θ1 (rad) that makes δ = 0 for a rear
/// pitch θ5 (rad), a wind force on the box (N, + = tailwind) and a friction torque at
/// the wheel (N·m); `None` when there is no such θ1 within the joint's range.
pub trait BalancePose {
    fn balancing_forearm_pitch(
        &mut self,
        rear_pitch: f64,
        wind_force: f64,
        friction_torque: f64,
    ) -> Option<f64>;
}

impl<B: BalancePose + ?Sized> BalancePose for alloc::boxed::Box<B> {
    fn balancing_forearm_pitch(&mut self, r: f64, w: f64, f: f64) -> Option<f64> {
        (**self).balancing_forearm_pitch(r, w, f)
    }
}

/// Settings of the feedforward part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedforwardSettings {
    /// Multiplier on ω_ff (1: the full inverse-statics rate).
    pub feedforward_gain: f64,
    /// Half-width of the central difference over θ5 (rad).
    pub difference_step: f64,
    /// 0 disables the wind estimate. Otherwise the controller integrates an equivalent
    /// tailwind force F̂ (N) from the measured offset, dF̂/dt = gain·δ (N/(m·s)), and
    /// feeds forward the rate of θ1*(θ5, F̂) as well.
    pub wind_estimate_gain: f64,
}

impl Default for FeedforwardSettings {
    fn default() -> Self {
        FeedforwardSettings {
            feedforward_gain: 1.0,
            difference_step: 1e-4,
            wind_estimate_gain: 0.0,
        }
    }
}

impl FeedforwardSettings {
    pub(crate) fn check(&self) -> Result<(), &'static str> {
        if !self.feedforward_gain.is_finite() {
            return Err("feedforward_gain must be finite");
        }
        if !(self.difference_step.is_finite() && self.difference_step > 0.0) {
            return Err("difference_step must be > 0 rad");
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
    prev_reference: Option<f64>,
    last_feedforward: f64,
}

impl<S: GainSchedule, B: BalancePose> FeedforwardFuzzyPid<S, B> {
    pub fn new(feedback: FuzzyPid<S>, balance: B, settings: FeedforwardSettings) -> Self {
        FeedforwardFuzzyPid {
            feedback,
            balance,
            settings,
            wind_estimate: 0.0,
            prev_reference: None,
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
        let h = self.settings.difference_step;
        let w = self.wind_estimate;
        if self.settings.wind_estimate_gain == 0.0 {
            let up = self
                .balance
                .balancing_forearm_pitch(rear_pitch + h, w, 0.0)?;
            let down = self
                .balance
                .balancing_forearm_pitch(rear_pitch - h, w, 0.0)?;
            return Some((up - down) / (2.0 * h) * rear_rate);
        }
        // With a moving estimate F̂ the reference depends on time through both θ5 and F̂:
        // difference the reference itself between samples.
        self.wind_estimate += self.settings.wind_estimate_gain * m.body_offset * m.dt;
        let now = self
            .balance
            .balancing_forearm_pitch(rear_pitch, self.wind_estimate, 0.0)?;
        let rate = match self.prev_reference {
            Some(prev) => (now - prev) / m.dt,
            None => 0.0,
        };
        self.prev_reference = Some(now);
        Some(rate)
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
        self.prev_reference = None;
        self.last_feedforward = 0.0;
    }
}
