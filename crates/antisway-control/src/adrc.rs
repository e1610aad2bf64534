//! `adrc` (ours, beyond the paper): first-order active disturbance rejection control.
//!
//! Why it fits this plant: turning the forearm joint moves the control box at once
//! (δ̇ = b0·ω + f with b0 = ∂δ/∂θ1, the kinematic gain), while everything else that
//! moves δ — the swing, the rear arm's plan, wind, friction — is lumped into the
//! "total disturbance" f. A linear extended state observer (Gao's bandwidth
//! parametrisation: poles at −ω_o) estimates z1 ≈ δ and z2 ≈ f from the measured δ
//! and the applied ω, and the law ω = (ω_c·(δ_target − z1) − z2)/b0 cancels f and
//! leaves a first-order loop of bandwidth ω_c. It needs no plan and no wind model,
//! only b0 (from the robot model) — a model-light alternative to the feedforward.
//!
//! The observer is fed the *limited* ω actually sent, so saturation cannot wind it up.
use crate::{Command, Controller, Fault, JointLimits, Measurement};

/// Settings of the ADRC law (SI units throughout).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdrcSettings {
    /// δ_target (m).
    pub target_offset: f64,
    /// b0 = ∂δ/∂θ1 (m/rad) at the working pose, with its sign.
    pub input_gain: f64,
    /// ω_c (rad/s): closed-loop bandwidth.
    pub controller_bandwidth: f64,
    /// ω_o (rad/s): observer bandwidth (3–10 × ω_c is usual).
    pub observer_bandwidth: f64,
}

impl AdrcSettings {
    /// Validates the settings for a loop of period `dt_hint` (s): the first bad value's key
    /// in the controller file and why. The bandwidths must be at least
    /// [`crate::config::BANDWIDTH_MIN`], below 1/(2·dt) (ω_o) and 1/dt (ω_c), and b0 within
    /// [`crate::config::INPUT_GAIN_RANGE`] in size (see there).
    pub(crate) fn check(&self, dt_hint: f64) -> Result<(), crate::config::Refusal> {
        if !crate::config::input_gain_ok(self.input_gain) {
            return Err((
                "adrc.input_gain",
                "b0 = ∂δ/∂θ1 must be 1e-6 to 1e6 m/rad in size, either sign (the paper robot's \
                 is about -0.17): the law divides by it, and outside that range ω underflows \
                 to 0 (control silently off) or overflows (left out, b0 is the robot model's)",
            ));
        }
        if !(self.controller_bandwidth.is_finite()
            && self.controller_bandwidth >= crate::config::BANDWIDTH_MIN)
        {
            return Err((
                "adrc.controller_bandwidth",
                "must be at least 0.001 rad/s (a time constant of 1000 s, longer than any \
                 run): below it the loop does not pull δ back within a run, and toward 0 it \
                 silently does nothing",
            ));
        }
        if !(self.observer_bandwidth.is_finite()
            && self.observer_bandwidth >= crate::config::BANDWIDTH_MIN)
        {
            return Err((
                "adrc.observer_bandwidth",
                "must be at least 0.001 rad/s (a time constant of 1000 s; 3–10 × \
                 controller_bandwidth is usual): toward 0 ω_o² underflows and the observer \
                 stops following δ, which switches control off without a fault",
            ));
        }
        // Forward-Euler observer: 2·ω_o·dt < 1 keeps it well inside stability.
        if 2.0 * self.observer_bandwidth * dt_hint >= 1.0 {
            return Err((
                "adrc.observer_bandwidth",
                "too high for the sample period (need 2·ω_o·dt < 1)",
            ));
        }
        // The sampled loop e ← (1 − ω_c·dt)·e: beyond ω_c·dt = 1 it overshoots at every
        // sample (beyond 2 it diverges), and ω_c = 1e300 rad/s was taken and ran the joint
        // from one speed limit to the other, without a word.
        if self.controller_bandwidth * dt_hint >= 1.0 {
            return Err((
                "adrc.controller_bandwidth",
                "too high for the sample period (need ω_c·dt < 1: at most 1000 rad/s at 1 kHz; \
                 the sampled loop overshoots at every sample beyond it)",
            ));
        }
        crate::config::check_target_offset(self.target_offset)
    }
}

/// First-order linear ADRC.
#[derive(Clone, Debug)]
pub struct Adrc {
    settings: AdrcSettings,
    limits: JointLimits,
    started: bool,
    z1: f64,
    z2: f64,
    last_speed: f64,
}

impl Adrc {
    pub fn new(settings: AdrcSettings, limits: JointLimits) -> Self {
        // Once here rather than at every sample (`limit_speed` tests it each call).
        limits.assert_speed_limit();
        Adrc {
            settings,
            limits,
            started: false,
            z1: 0.0,
            z2: 0.0,
            last_speed: 0.0,
        }
    }
    /// The observer's disturbance estimate f̂ (m/s).
    pub fn disturbance_estimate(&self) -> f64 {
        self.z2
    }
}

impl Controller for Adrc {
    fn step(&mut self, m: &Measurement) -> Command {
        if !m.is_valid() {
            return Command::halt(Fault::InvalidMeasurement);
        }
        let s = self.settings;
        if !self.started {
            self.started = true;
            self.z1 = m.body_offset;
            self.z2 = 0.0;
            self.last_speed = 0.0;
        } else {
            let wo = s.observer_bandwidth;
            let err = m.body_offset - self.z1;
            let z1 = self.z1 + m.dt * (self.z2 + s.input_gain * self.last_speed + 2.0 * wo * err);
            let z2 = self.z2 + m.dt * wo * wo * err;
            if !(z1.is_finite() && z2.is_finite()) {
                return Command::halt(Fault::NonFiniteOutput);
            }
            self.z1 = z1;
            self.z2 = z2;
        }
        let wanted =
            (s.controller_bandwidth * (s.target_offset - self.z1) - self.z2) / s.input_gain;
        // As the PID: a non-finite law is a fault, not a speed (the limits made NaN a silent
        // 0 and ±∞ the full speed).
        if !wanted.is_finite() {
            return Command::halt(Fault::NonFiniteOutput);
        }
        let l = &self.limits;
        let speed = l
            .limit_speed_within(wanted, m.forearm_pitch, m.dt, l.reach(m.dt), -l.max_speed)
            .0;
        self.last_speed = speed;
        Command {
            forearm_speed: speed,
            fault: None,
        }
    }
    fn reset(&mut self) {
        self.started = false;
        self.z1 = 0.0;
        self.z2 = 0.0;
        self.last_speed = 0.0;
    }
}
