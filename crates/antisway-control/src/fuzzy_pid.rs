//! `fuzzy-pid`: the paper's gain-scheduled PID (section 4.2).
//!
//! Kp = Kp0 + ΔKp(e, ec), Ki = Ki0 + ΔKi(e, ec), Kd = Kd0 + ΔKd(e, ec), where the
//! corrections come from a fuzzy system over e (mm) and ec (mm/s). The controller
//! only needs "the gain schedule", the [`GainSchedule`] trait, so it is tested here
//! without the engine; the factory plugs in `antisway-fuzzy`'s paper system or any
//! .fis/.fll file.
//!
//! Inputs: e and ec are multiplied by the input gains and *saturated* to the fuzzy
//! domains ([-30, 30] and [-15, 15] by default) before evaluation — the classic
//! fuzzy-controller quantiser, so the engine's out-of-range policy never matters.
//! The number of saturated samples is counted ([`FuzzyPid::saturated_samples`]) so a
//! report can say how often the schedule ran at its edge.
//!
//! Units: with the default scales e is in mm and ω in rad/s (see `docs/controllers.md`
//! for why that reading of the paper's gains is the one that matches its results).
use crate::pid::{PidCore, PidGains, PidSettings};
use crate::{Command, Controller, Fault, JointLimits, Measurement};

/// The three gain corrections a schedule returns.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GainCorrection {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

/// "The gain schedule": ΔKp, ΔKi, ΔKd for an error and error rate in the schedule's
/// own (fuzzy-domain) units.
pub trait GainSchedule {
    fn corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection;

    /// [`GainSchedule::corrections`] at inputs the fuzzy PID has already saturated to its
    /// domains, so each is finite or NaN. A schedule may skip its own test for non-finite
    /// inputs here, as long as NaN in still gives a non-finite correction out (the fuzzy PID
    /// then halts, as it does for the NaN that `corrections` returns).
    #[inline]
    fn saturated_corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        self.corrections(error, error_rate)
    }
}

impl<S: GainSchedule + ?Sized> GainSchedule for alloc::boxed::Box<S> {
    fn corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        (**self).corrections(error, error_rate)
    }
    #[inline]
    fn saturated_corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        (**self).saturated_corrections(error, error_rate)
    }
}

/// No corrections: a fuzzy PID with this schedule is the plain PID with the base gains.
#[derive(Clone, Copy, Debug, Default)]
pub struct ZeroSchedule;

impl GainSchedule for ZeroSchedule {
    fn corrections(&mut self, _: f64, _: f64) -> GainCorrection {
        GainCorrection::default()
    }
}

/// The schedule's side of the fuzzy PID.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyPidSettings {
    /// Kp0, Ki0, Kd0.
    pub base_gains: PidGains,
    /// Fuzzy-domain units per controller error unit (1: e in mm straight in).
    pub error_gain: f64,
    /// Fuzzy-domain units per controller error-rate unit (1: ec in mm/s straight in).
    pub error_rate_gain: f64,
    /// The e and ec domains the inputs are saturated to.
    pub error_range: (f64, f64),
    pub error_rate_range: (f64, f64),
    /// Multipliers on ΔKp, ΔKi, ΔKd (1: as the schedule gives them).
    pub correction_gains: GainCorrection,
    /// Floor the scheduled gains at 0. The paper's ranges let Kp0 + ΔKp reach −0.3;
    /// off by default (faithful to the paper's formula).
    pub nonnegative_gains: bool,
}

impl Default for FuzzyPidSettings {
    fn default() -> Self {
        FuzzyPidSettings {
            base_gains: PidGains::PAPER,
            error_gain: 1.0,
            error_rate_gain: 1.0,
            error_range: (-30.0, 30.0),
            error_rate_range: (-15.0, 15.0),
            correction_gains: GainCorrection {
                kp: 1.0,
                ki: 1.0,
                kd: 1.0,
            },
            nonnegative_gains: false,
        }
    }
}

impl FuzzyPidSettings {
    /// Validates the settings: the first bad value's key in the controller file and why.
    /// The input gains are scales and must lie in [`crate::config::SCALE_RANGE`].
    pub(crate) fn check(&self) -> Result<(), crate::config::Refusal> {
        let finite = |x: f64| x.is_finite();
        crate::config::check_gains(self.base_gains)?;
        if !crate::config::in_scale_range(self.error_gain) {
            return Err((
                "fuzzy.error_gain",
                "must be from 1e-12 to 1e12 fuzzy-domain units per error unit (1: e straight \
                 in): toward f64's limits the schedule's input underflows to 0 (the gains \
                 silently stop changing) or overflows",
            ));
        }
        if !crate::config::in_scale_range(self.error_rate_gain) {
            return Err((
                "fuzzy.error_rate_gain",
                "must be from 1e-12 to 1e12 fuzzy-domain units per error-rate unit (1: ec \
                 straight in): toward f64's limits the schedule's input underflows to 0 (the \
                 gains silently stop changing) or overflows",
            ));
        }
        let (a, b) = self.error_range;
        if !(finite(a) && finite(b) && a < b) {
            return Err((
                "fuzzy.error_range",
                "must be [lo, hi] with lo < hi, both finite",
            ));
        }
        let (a, b) = self.error_rate_range;
        if !(finite(a) && finite(b) && a < b) {
            return Err((
                "fuzzy.error_rate_range",
                "must be [lo, hi] with lo < hi, both finite",
            ));
        }
        let c = self.correction_gains;
        let ok = crate::config::multiplier_ok;
        if !(ok(c.kp) && ok(c.ki) && ok(c.kd)) {
            return Err((
                "fuzzy.correction_gains",
                "must be three finite numbers within ±1e6 (multipliers on ΔKp, ΔKi, ΔKd; 1: \
                 the rule base's own), each 0 (off) or at least 1e-12 in size (a smaller share \
                 underflows to no correction, silently)",
            ));
        }
        Ok(())
    }

    /// The gains the controller uses at error `error` and error rate `error_rate` (in the
    /// controller's units, before the fuzzy input gains): what a frozen-gain analysis of the
    /// loop at that point needs. `None` if the schedule gives a non-finite gain.
    pub fn gains_at<S: GainSchedule + ?Sized>(
        &self,
        schedule: &mut S,
        error: f64,
        error_rate: f64,
    ) -> Option<PidGains> {
        self.assert_ranges();
        let (fe, fec, _) = self.fuzzy_inputs(error, error_rate);
        self.scheduled(schedule, fe, fec)
    }

    /// The gains for a schedule evaluated at fuzzy inputs (`fe`, `fec`, from
    /// [`FuzzyPidSettings::fuzzy_inputs`]).
    #[inline]
    pub(crate) fn scheduled<S: GainSchedule + ?Sized>(
        &self,
        schedule: &mut S,
        fe: f64,
        fec: f64,
    ) -> Option<PidGains> {
        let c = schedule.saturated_corrections(fe, fec);
        let k = self.correction_gains;
        let b = self.base_gains;
        let mut g = PidGains {
            kp: b.kp + k.kp * c.kp,
            ki: b.ki + k.ki * c.ki,
            kd: b.kd + k.kd * c.kd,
        };
        if !(g.kp.is_finite() && g.ki.is_finite() && g.kd.is_finite()) {
            return None;
        }
        if self.nonnegative_gains {
            g.kp = g.kp.max(0.0);
            g.ki = g.ki.max(0.0);
            g.kd = g.kd.max(0.0);
        }
        Some(g)
    }

    /// Panics, as `f64::clamp` would at every sample, unless both domains are ordered
    /// (lo ≤ hi, neither NaN): [`FuzzyPidSettings::fuzzy_inputs`] relies on it.
    fn assert_ranges(&self) {
        let ordered = |(lo, hi): (f64, f64)| lo <= hi;
        assert!(
            ordered(self.error_range) && ordered(self.error_rate_range),
            "fuzzy input domains must be [lo, hi] with lo <= hi"
        );
    }

    /// Scales and saturates (e, ec) into the fuzzy domains; the flag says whether
    /// either input was cut. The domains must be ordered ([`FuzzyPidSettings::assert_ranges`]).
    #[inline]
    pub(crate) fn fuzzy_inputs(&self, error: f64, error_rate: f64) -> (f64, f64, bool) {
        let fe = error * self.error_gain;
        let fec = error_rate * self.error_rate_gain;
        let ce = crate::saturate(fe, self.error_range.0, self.error_range.1);
        let cec = crate::saturate(fec, self.error_rate_range.0, self.error_rate_range.1);
        (ce, cec, ce != fe || cec != fec)
    }
}

/// `fuzzy-pid`: PID whose gains a fuzzy schedule adjusts every sample.
pub struct FuzzyPid<S: GainSchedule = alloc::boxed::Box<dyn GainSchedule + Send>> {
    core: PidCore,
    settings: FuzzyPidSettings,
    schedule: S,
    last_gains: PidGains,
    saturated: u64,
}

impl<S: GainSchedule> FuzzyPid<S> {
    pub fn new(
        schedule: S,
        settings: FuzzyPidSettings,
        pid: PidSettings,
        limits: JointLimits,
    ) -> Self {
        settings.assert_ranges();
        FuzzyPid {
            core: PidCore::new(pid, limits),
            last_gains: settings.base_gains,
            settings,
            schedule,
            saturated: 0,
        }
    }
    /// The gains used at the last sample.
    pub fn last_gains(&self) -> PidGains {
        self.last_gains
    }
    /// The gain schedule.
    pub fn schedule(&self) -> &S {
        &self.schedule
    }
    /// Samples since the last reset at which e or ec was saturated to its domain.
    pub fn saturated_samples(&self) -> u64 {
        self.saturated
    }

    /// One step with an extra feedforward speed (rad/s); shared with the feedforward controller.
    #[inline]
    pub(crate) fn step_with_feedforward(&mut self, m: &Measurement, feedforward: f64) -> Command {
        let sig = self.core.signals(m);
        let (fe, fec, cut) = self.settings.fuzzy_inputs(sig.error, sig.error_rate);
        if cut {
            self.saturated += 1;
        }
        let Some(gains) = self.settings.scheduled(&mut self.schedule, fe, fec) else {
            return Command::halt(Fault::NonFiniteOutput);
        };
        self.last_gains = gains;
        self.core.output(m, sig, gains, feedforward)
    }
}

impl<S: GainSchedule> Controller for FuzzyPid<S> {
    fn step(&mut self, m: &Measurement) -> Command {
        if !m.is_valid() {
            return Command::halt(Fault::InvalidMeasurement);
        }
        self.step_with_feedforward(m, 0.0)
    }
    fn reset(&mut self) {
        self.core.reset();
        self.last_gains = self.settings.base_gains;
        self.saturated = 0;
    }
    fn gains_in_use(&self) -> Option<PidGains> {
        Some(self.last_gains)
    }
}
