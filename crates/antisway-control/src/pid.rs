//! `pid`: the discrete PID law shared by the PID, fuzzy-PID and feedforward controllers.
//!
//! Law (position form, computed in the controller's own units — see [`PidSettings`]):
//! e = s_e·(δ_target − δ), u = Kp·e + I + Kd·ė_f, ω = s_ω·dir·u (+ feedforward),
//! where ė_f is the rate of −s_e·δ (derivative on measurement, so a target change
//! kicks nothing) through a first-order low-pass of time constant T_f, and the
//! integral I accumulates Ki·e·dt (the gain inside the integral, so a scheduled Ki
//! changes the output smoothly). Anti-windup, two ways: *conditional integration*
//! (default) — while the joint's limits cut ω, the integral only moves if that
//! pulls the output back inside — or *back-calculation*, bleeding the integral by
//! (u_sat − u)·dt/T_t. Conditional integration is the default because this plant
//! turns the joint's speed into offset at once (an integrating actuator with a large
//! P term): back-calculation then drives I to cancel the saturated P term, and once
//! the limit releases the loop is left with only the slow Ki/Kp dynamics (a test
//! shows it). Bumpless start: on the
//! first sample the rate filter starts from the current δ and the integral is set
//! so the first output is zero — the joint is at rest when control begins.
use crate::{Command, Controller, Fault, JointLimits, Measurement};

/// PID gains in the controller's units: with the default scales (δ in mm, ω in rad/s)
/// Kp is rad/s per mm, Ki rad/s per mm·s, Kd rad/s per mm/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

impl PidGains {
    /// The paper's gains (section 5.1): Kp = 0.3, Ki = 0.072, Kd = 0.0005.
    pub const PAPER: PidGains = PidGains {
        kp: 0.3,
        ki: 0.072,
        kd: 0.0005,
    };
}

/// Where the error rate comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RateSource {
    /// Backward difference of the measured δ (what a Simulink derivative block does).
    Difference,
    /// The sensing chain's own dδ/dt (`Measurement::body_offset_rate`).
    Measured,
}

/// How the integral is kept from winding up against the joint's limits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AntiWindup {
    /// Freeze the integral while limited, unless it would pull the output back in.
    ConditionalIntegration,
    /// Bleed the integral by (u_sat − u)·dt/T_t.
    BackCalculation,
}

/// Everything about the PID loop except the gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidSettings {
    /// δ_target (m); the paper's is 0.
    pub target_offset: f64,
    /// Controller error units per metre of δ: 1000 means e is in mm (the paper's domain).
    pub offset_scale: f64,
    /// rad/s of ω per unit of controller output: 1 means the output is rad/s;
    /// π/180 would read the paper's output as deg/s.
    pub speed_scale: f64,
    /// +1 or −1: the sign of ω for a positive controller output. It must make the
    /// loop's feedback negative: with e = δ_target − δ, dir = sign(∂δ/∂θ1), since
    /// δ̇ ≈ (∂δ/∂θ1)·dir·Kp·(−δ) must decay.
    pub direction: f64,
    /// T_f (s): time constant of the derivative's first-order filter (0 = none).
    pub derivative_filter_time: f64,
    pub anti_windup: AntiWindup,
    /// T_t (s): back-calculation tracking time; must be ≥ the sample period.
    pub tracking_time: f64,
    /// Start with zero output whatever the first error (see the module docs).
    pub bumpless_start: bool,
    pub rate_source: RateSource,
}

impl Default for PidSettings {
    fn default() -> Self {
        PidSettings {
            target_offset: 0.0,
            offset_scale: 1000.0,
            speed_scale: 1.0,
            direction: 1.0,
            // Simulink's PID block filters its derivative with N = 100 rad/s.
            derivative_filter_time: 0.01,
            anti_windup: AntiWindup::ConditionalIntegration,
            tracking_time: 0.1,
            bumpless_start: true,
            rate_source: RateSource::Difference,
        }
    }
}

/// State and arithmetic of the PID loop, reused by the gain-scheduled controllers.
#[derive(Clone, Debug)]
pub(crate) struct PidCore {
    pub settings: PidSettings,
    pub limits: JointLimits,
    started: bool,
    prev_offset: f64,
    /// I, controller output units. (Between δ_prev and ė_f: side by side, as the rate
    /// filter's k and 1 − a are, LLVM multiplied them as one pair and then took the pair
    /// apart, three instructions more than two products.)
    integral: f64,
    /// ė_f, controller units per second.
    error_rate: f64,
    /// The rate filter's coefficients for the sample period `filter_dt` (NaN until the
    /// first sample): they are the same every sample at a fixed rate, and two divisions.
    filter_dt: f64,
    filter: RateFilter,
    /// The joint limits' reach for `filter_dt` ([`JointLimits::reach`]) and −max_speed.
    reach: f64,
    least_speed: f64,
    /// s_e·δ_target and k_ω = s_ω·dir, products of settings alone (the same bits every sample).
    error_offset: f64,
    speed_gain: f64,
    /// `filter_dt` once the loop has started with a rate from the difference of δ and
    /// conditional integration (the defaults), NaN otherwise: a sample of this period then
    /// takes [`PidCore::signals_as`] and [`PidCore::output_as`] with all four known.
    steady_dt: f64,
}

/// a = dt/(T_f + dt), 1 − a and a·s_e/dt: the rate filter's coefficients for one period.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RateFilter {
    gain: f64,
    kept: f64,
    difference_gain: f64,
}

impl RateFilter {
    fn of(s: &PidSettings, dt: f64) -> Self {
        let gain = dt / (s.derivative_filter_time + dt);
        RateFilter {
            gain,
            kept: 1.0 - gain,
            difference_gain: gain * (s.offset_scale / dt),
        }
    }
}

/// The error and its filtered rate at one sample, in controller units.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ErrorSignals {
    pub error: f64,
    pub error_rate: f64,
}

impl PidCore {
    pub fn new(settings: PidSettings, limits: JointLimits) -> Self {
        // Once here rather than in `clamp` at every sample.
        limits.assert_speed_limit();
        PidCore {
            settings,
            limits,
            started: false,
            prev_offset: 0.0,
            error_rate: 0.0,
            integral: 0.0,
            filter_dt: f64::NAN,
            filter: RateFilter::of(&settings, f64::NAN),
            reach: f64::NAN,
            least_speed: -limits.max_speed,
            error_offset: settings.offset_scale * settings.target_offset,
            speed_gain: settings.speed_scale * settings.direction,
            steady_dt: f64::NAN,
        }
    }

    pub fn reset(&mut self) {
        self.started = false;
        self.prev_offset = 0.0;
        self.error_rate = 0.0;
        self.integral = 0.0;
        self.steady_dt = f64::NAN;
    }

    /// Whether a sample with period `dt` is steady (see `steady_dt`).
    #[inline(always)]
    pub fn is_steady(&self, dt: f64) -> bool {
        dt == self.steady_dt
    }

    /// Sets `steady_dt` after a sample that was not steady.
    #[inline(always)]
    pub fn note_steadiness(&mut self) {
        let s = &self.settings;
        self.steady_dt = if self.started
            && s.rate_source == RateSource::Difference
            && s.anti_windup == AntiWindup::ConditionalIntegration
        {
            self.filter_dt
        } else {
            f64::NAN
        };
    }

    /// Updates the rate filter and returns e, ė_f. Call once per sample, first.
    #[inline(always)]
    pub fn signals(&mut self, m: &Measurement) -> ErrorSignals {
        self.signals_as(m, false)
    }

    /// [`PidCore::signals`]; `steady`: the sample is steady ([`PidCore::is_steady`]), so
    /// that its coefficients, the start and the rate source are known without a test.
    #[inline(always)]
    pub fn signals_as(&mut self, m: &Measurement, steady: bool) -> ErrorSignals {
        let s = &self.settings;
        let delta = m.body_offset;
        // Both signals are affine in δ, written so that all but one multiplication and one
        // addition is known before δ arrives: a sample's time is mostly the chain
        // δ → ω → plant → δ, and this shortens the PID's part of it. (Plain operations, not
        // `mul_add`: `core` has none, and the board's build must give the simulation's bits.)
        // e = s_e·δ_target − s_e·δ.
        let error = self.error_offset - s.offset_scale * delta;
        // The period's coefficients (also on the first sample: the limits' reach is used then).
        if !steady && m.dt != self.filter_dt {
            self.filter = RateFilter::of(s, m.dt);
            self.reach = self.limits.reach(m.dt);
            self.filter_dt = m.dt;
        }
        if steady || self.started {
            // ė_f ← ė_f + a·(raw − ė_f) = (1 − a)·ė_f + a·raw, raw = −s_e·δ̇.
            let f = self.filter;
            let kept = f.kept * self.error_rate;
            let source = if steady {
                RateSource::Difference
            } else {
                s.rate_source
            };
            self.error_rate = match source {
                RateSource::Measured => kept - f.gain * s.offset_scale * m.body_offset_rate,
                // raw = −s_e·(δ − δ_prev)/dt = k·δ_prev − k·δ with k = s_e/dt.
                RateSource::Difference => {
                    let ak = f.difference_gain;
                    (kept + ak * self.prev_offset) - ak * delta
                }
            };
        } else {
            self.error_rate = match s.rate_source {
                RateSource::Measured => -m.body_offset_rate * s.offset_scale,
                RateSource::Difference => 0.0,
            };
        }
        self.prev_offset = delta;
        ErrorSignals {
            error,
            error_rate: self.error_rate,
        }
    }

    /// The law with `gains`, plus a feedforward speed (rad/s) added after the PID
    /// and inside the limits. Call after [`PidCore::signals`].
    #[inline(always)]
    pub fn output(
        &mut self,
        m: &Measurement,
        sig: ErrorSignals,
        gains: PidGains,
        feedforward_speed: f64,
    ) -> Command {
        self.output_as(m, sig, gains, feedforward_speed, false)
    }

    /// [`PidCore::output`]; `steady` as for [`PidCore::signals_as`] (the start and the
    /// anti-windup known).
    #[inline(always)]
    pub fn output_as(
        &mut self,
        m: &Measurement,
        sig: ErrorSignals,
        gains: PidGains,
        feedforward_speed: f64,
        steady: bool,
    ) -> Command {
        if !steady && !self.started {
            self.started = true;
            if self.settings.bumpless_start {
                self.integral = -(gains.kp * sig.error + gains.kd * sig.error_rate);
            }
        }
        // u = Kp·e + (Kd·ė_f + I), ω = k_ω·u + feedforward, k_ω = s_ω·dir.
        let u = gains.kp * sig.error + (gains.kd * sig.error_rate + self.integral);
        let wanted = u * self.speed_gain + feedforward_speed;
        if !wanted.is_finite() {
            // The sample may have left the rate filter's state non-finite: start over.
            self.reset();
            return Command::halt(Fault::NonFiniteOutput);
        }
        // (The reach of m.dt, which `signals` keeps.)
        // Limited or not is decided on the speed itself, speed ≠ wanted (limit_speed
        // returns `wanted` bit for bit when nothing cuts it): recomputing u from the speed,
        // (speed − feedforward)/k, can differ from u by rounding when there is a
        // feedforward, which froze the integral at random unsaturated samples.
        let (speed, limited) = self.limits.limit_speed_within(
            wanted,
            m.forearm_pitch,
            m.dt,
            self.reach,
            self.least_speed,
        );
        // The controller output that the limited speed corresponds to.
        let u_sat = if limited {
            (speed - feedforward_speed) / self.speed_gain
        } else {
            u
        };
        let gain = gains.ki * sig.error * m.dt;
        let anti_windup = if steady {
            AntiWindup::ConditionalIntegration
        } else {
            self.settings.anti_windup
        };
        let next = match anti_windup {
            AntiWindup::BackCalculation => {
                let bleed = (m.dt / self.settings.tracking_time).min(1.0);
                self.integral + gain + (u_sat - u) * bleed
            }
            AntiWindup::ConditionalIntegration => {
                if !limited || gain * (u - u_sat) < 0.0 {
                    self.integral + gain
                } else {
                    self.integral
                }
            }
        };
        if next.is_finite() {
            self.integral = next;
        }
        Command {
            forearm_speed: speed,
            fault: None,
        }
    }

    /// Validates the settings: the first bad value's key in the controller file's `[pid]`
    /// section and why. The scales must lie in [`crate::config::SCALE_RANGE`] (see there).
    pub fn check(settings: &PidSettings) -> Result<(), crate::config::Refusal> {
        if !crate::config::in_scale_range(settings.offset_scale) {
            return Err((
                "pid.offset_scale",
                "must be from 1e-12 to 1e12 error units per metre of δ (1000: e in mm; 1e9: nm): \
                 a scale outside it is no unit of length, and toward f64's limits e = s_e·δ \
                 underflows to 0 (control silently off) or overflows",
            ));
        }
        if !crate::config::in_scale_range(settings.speed_scale) {
            return Err((
                "pid.speed_scale",
                "must be from 1e-12 to 1e12 rad/s per output unit (1: rad/s; 0.0174533: deg/s): \
                 a scale outside it is no unit of speed, and toward f64's limits ω = s_ω·u \
                 underflows to 0 (control silently off) or overflows",
            ));
        }
        if settings.direction != 1.0 && settings.direction != -1.0 {
            return Err(("pid.direction", "must be +1 or -1"));
        }
        if !crate::config::filter_time_ok(settings.derivative_filter_time) {
            return Err((
                "pid.derivative_filter_time",
                "must be 0 (no filter) or from 1e-9 to 1000 s: a shorter filter is none, and a \
                 longer one, beyond any run, silently freezes the derivative term",
            ));
        }
        if !crate::config::tracking_time_ok(settings.tracking_time) {
            return Err((
                "pid.tracking_time",
                "must be from the sample period to 1000 s: a longer tracking time, beyond any \
                 run, bleeds nothing from the integral within one",
            ));
        }
        crate::config::check_target_offset(settings.target_offset)
    }
}

/// `pid`: a fixed-gain discrete PID (see the module docs for the law).
#[derive(Clone, Debug)]
pub struct Pid {
    core: PidCore,
    gains: PidGains,
}

impl Pid {
    pub fn new(gains: PidGains, settings: PidSettings, limits: JointLimits) -> Self {
        Pid {
            core: PidCore::new(settings, limits),
            gains,
        }
    }
    pub fn gains(&self) -> PidGains {
        self.gains
    }
}

impl Controller for Pid {
    fn step(&mut self, m: &Measurement) -> Command {
        // A steady sample's dt is a period the loop took before, so valid: the rest is tested.
        if self.core.is_steady(m.dt) {
            if !m.others_valid() {
                return Command::halt(Fault::InvalidMeasurement);
            }
            let sig = self.core.signals_as(m, true);
            return self.core.output_as(m, sig, self.gains, 0.0, true);
        }
        if !m.is_valid() {
            return Command::halt(Fault::InvalidMeasurement);
        }
        let sig = self.core.signals(m);
        let c = self.core.output(m, sig, self.gains, 0.0);
        self.core.note_steadiness();
        c
    }
    fn reset(&mut self) {
        self.core.reset();
    }
    fn gains_in_use(&self) -> Option<PidGains> {
        Some(self.gains)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample whose law comes out non-finite leaves no state behind: the next sample
    /// starts over as after `reset` (the rate filter's infinite state made every later
    /// command NaN, a controller dead until reset).
    #[test]
    fn a_non_finite_output_starts_the_law_over() {
        let limits = JointLimits {
            max_speed: 1.0,
            min_angle: -1.0,
            max_angle: 1.0,
        };
        let m = |k: usize, offset: f64| Measurement {
            time: k as f64 * 1e-3,
            dt: 1e-3,
            body_offset: offset,
            body_offset_rate: 0.0,
            forearm_pitch: 0.0,
            rear_pitch: None,
        };
        let mut core = PidCore::new(PidSettings::default(), limits);
        let mut fresh = PidCore::new(PidSettings::default(), limits);
        for k in 0..5 {
            let sig = core.signals(&m(k, 0.001 * k as f64));
            core.output(&m(k, 0.001 * k as f64), sig, PidGains::PAPER, 0.0);
        }
        // Gains that overflow on this sample's error (a schedule's, say).
        let huge = PidGains {
            kp: f64::MAX,
            ..PidGains::PAPER
        };
        let sig = core.signals(&m(5, 0.01));
        let c = core.output(&m(5, 0.01), sig, huge, 0.0);
        assert_eq!(c.fault, Some(Fault::NonFiniteOutput));
        for k in 6..50 {
            let x = m(k, 0.002);
            let (sa, sb) = (core.signals(&x), fresh.signals(&x));
            let a = core.output(&x, sa, PidGains::PAPER, 0.0);
            let b = fresh.output(&x, sb, PidGains::PAPER, 0.0);
            assert_eq!(a.fault, None, "sample {k}");
            assert_eq!(
                a.forearm_speed.to_bits(),
                b.forearm_speed.to_bits(),
                "sample {k}"
            );
        }
    }

    /// A steady sample (`signals_as`/`output_as` with the settings known) gives the bits of
    /// the general one, through the speed and angle limits, a change of period and a reset.
    #[test]
    fn the_steady_sample_gives_the_general_bits() {
        let limits = JointLimits {
            max_speed: 0.4,
            min_angle: -0.05,
            max_angle: 0.05,
        };
        for settings in [
            PidSettings::default(),
            PidSettings {
                rate_source: RateSource::Measured,
                ..PidSettings::default()
            },
            PidSettings {
                anti_windup: AntiWindup::BackCalculation,
                ..PidSettings::default()
            },
        ] {
            let mut pid = Pid::new(PidGains::PAPER, settings, limits);
            let mut general = PidCore::new(settings, limits);
            let mut pitch = 0.0;
            for k in 0..6000 {
                if k == 4000 {
                    pid.reset();
                    general.reset();
                }
                let dt = if k < 2500 { 1e-3 } else { 5e-4 };
                let t = k as f64 * dt;
                let m = Measurement {
                    time: t,
                    dt,
                    body_offset: 0.004 * (5.0 * t).sin() + 0.002 * (31.0 * t).cos(),
                    body_offset_rate: 0.02 * (5.0 * t).cos(),
                    forearm_pitch: pitch,
                    rear_pitch: Some((0.1, 0.0)),
                };
                if k % 1000 == 700 {
                    // A non-finite number on a steady sample: the halt, nothing changed.
                    let bad = Measurement {
                        body_offset_rate: f64::NAN,
                        ..m
                    };
                    let h = pid.step(&bad);
                    assert_eq!(h.fault, Some(Fault::InvalidMeasurement), "sample {k}");
                    assert_eq!(h.forearm_speed, 0.0);
                }
                let a = pid.step(&m);
                let sig = general.signals(&m);
                let b = general.output(&m, sig, PidGains::PAPER, 0.0);
                assert_eq!(
                    a.forearm_speed.to_bits(),
                    b.forearm_speed.to_bits(),
                    "sample {k}"
                );
                assert_eq!(pid.core.integral.to_bits(), general.integral.to_bits());
                pitch += a.forearm_speed * dt;
            }
        }
    }

    /// Conditional integration freezes the integral only when the limits cut ω: with a
    /// feedforward that does not round-trip ((ω − ff)/k ≠ u by an ulp), an unsaturated loop
    /// integrates at every sample, exactly as without it.
    #[test]
    fn a_feedforward_does_not_freeze_the_integral() {
        let limits = JointLimits {
            max_speed: 10.0,
            min_angle: -10.0,
            max_angle: 10.0,
        };
        let settings = PidSettings {
            direction: -1.0,
            ..PidSettings::default()
        };
        let (mut plain, mut fed) = (
            PidCore::new(settings, limits),
            PidCore::new(settings, limits),
        );
        for k in 0..5000 {
            let t = k as f64 * 1e-3;
            let m = Measurement {
                time: t,
                dt: 1e-3,
                body_offset: 0.003 * (7.0 * t).sin(),
                body_offset_rate: 0.0,
                forearm_pitch: 0.0,
                rear_pitch: None,
            };
            let ff = 1e-4 * (3.1 * t).sin() + 0.1;
            let (sa, sb) = (plain.signals(&m), fed.signals(&m));
            plain.output(&m, sa, PidGains::PAPER, 0.0);
            fed.output(&m, sb, PidGains::PAPER, ff);
            assert_eq!(plain.integral, fed.integral, "sample {k}");
        }
    }
}
