//! Anti-swing controllers for the line robot: they read the body offset δ and command
//! the forearm pitch-joint speed ω (the paper's section 4).
//!
//! No I/O and no `std`: the same code runs in the simulator, in the host loop of
//! `antisway hil`, and on the robot's control board. Units are SI throughout
//! (m, m/s, rad, rad/s, s); a controller that was tuned in other units (the paper's
//! gains take δ in mm) converts inside and says so in its docs.
//!
//! The controllers:
//! - [`Hold`] (`none`): holds θ1 (ω = 0).
//! - [`Pid`] (`pid`): discrete PID, derivative on measurement through a first-order
//!   filter, anti-windup (conditional integration or back-calculation) against the
//!   joint limits, bumpless start.
//! - [`FuzzyPid`] (`fuzzy-pid`): the paper's gain-scheduled PID, Kp = Kp0 + ΔKp(e, ec)
//!   etc., with the schedule behind the small [`GainSchedule`] trait (the fuzzy engine
//!   implements it in `antisway-fuzzy`'s paper system, adapted in the factory).
//! - [`FeedforwardFuzzyPid`] (`feedforward-fuzzy-pid`, ours): the rate of the statically
//!   balancing forearm pitch θ1*(θ5(t)) fed forward, the fuzzy PID correcting the rest.
//! - [`Adrc`] (`adrc`, ours): first-order active-disturbance-rejection control — an
//!   extended state observer estimates everything that moves δ besides ω (swing, plan,
//!   wind, friction) and the law cancels it.
//!
//! Every controller honours [`JointLimits`] (speed, and never a speed that would carry
//! θ1 past its angle limits within one sample) and never returns NaN: a non-finite
//! measurement gives ω = 0 with [`Fault::InvalidMeasurement`].
//!
//! [`config`] holds the serde-friendly description of a controller (the TOML files in
//! `controllers/`) and the factory that builds any of them.
//!
//! For sweeps, which build thousands of controllers of one description, [`build_tabulated`]
//! takes the expensive parts precomputed and shared ([`SharedTables`]): the gain schedule on a
//! grid ([`GainTable`]) and the feedforward's inverse statics on a θ5 grid ([`BalanceTable`]).
//! `examples/step_instructions.rs` counts what a step costs (docs/performance.md).
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

mod adrc;
pub mod config;
mod feedforward;
mod fuzzy_pid;
mod hold;
mod pid;
mod schedule;
mod table;

pub use adrc::{Adrc, AdrcSettings};
pub use config::{
    build, build_tabulated, BuildParts, ConfigError, ControllerConfig, ControllerKind, SharedTables,
};
pub use feedforward::{
    Balance, BalancePose, BalanceTable, FeedforwardFuzzyPid, FeedforwardSettings, ModelBalance,
    TabulatedBalance, BALANCE_TABLE_POINTS, BALANCE_TABLE_SLOPE_TOLERANCE,
    DEFAULT_BALANCE_TABLE_POINTS,
};
pub use fuzzy_pid::{FuzzyPid, FuzzyPidSettings, GainCorrection, GainSchedule, ZeroSchedule};
pub use hold::Hold;
pub use pid::{AntiWindup, Pid, PidGains, PidSettings, RateSource};
pub use schedule::{
    EngineSchedule, ScheduleError, SurfaceSchedule, SCHEDULE_INPUTS, SCHEDULE_OUTPUTS,
};
pub use table::{GainTable, GainTableError, TableSchedule, MAX_GAIN_TABLE_POINTS};

/// `x.clamp(lo, hi)` for bounds known to be ordered (lo ≤ hi, checked once when they were
/// set): the same result bit for bit, NaN passing through, without `clamp`'s test of the
/// bounds at every call.
#[inline(always)]
pub(crate) fn saturate(x: f64, lo: f64, hi: f64) -> f64 {
    // `clamp`'s own steps, in its order.
    let mut s = x;
    if s < lo {
        s = lo;
    }
    if s > hi {
        s = hi;
    }
    s
}

/// What a controller sees at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Time since the controller was started (s).
    pub time: f64,
    /// Sample period: time since the previous call (s).
    pub dt: f64,
    /// Body offset δ (m): horizontal distance of the control box's centre from the
    /// vertical plane of the line; positive away from the side the rear arm leans to.
    pub body_offset: f64,
    /// Rate of the body offset dδ/dt (m/s), as estimated by the sensing chain.
    pub body_offset_rate: f64,
    /// Measured forearm pitch θ1 (rad).
    pub forearm_pitch: f64,
    /// Planned rear-arm pitch θ5 (rad) and its rate (rad/s), when the plan is known.
    pub rear_pitch: Option<(f64, f64)>,
}

/// Shortest and longest sample period a controller takes (s): 1 GHz to one sample per 1000 s
/// (the simulator's control rates are 0.001 Hz to 1 MHz). Toward 0 the rate filter's 1/dt
/// overflowed, and a dt of 1e300 s put e·dt into the integral at once.
pub const SAMPLE_PERIOD_RANGE: (f64, f64) = (1e-9, 1e3);

/// Largest |δ| a controller takes as a measurement (m): δ = l8·sin β and l8 ≤ l1 + l6, each
/// link at most [`antisway_model::MAX_LENGTH`]. One sample of 1e304 m was finite, so taken:
/// the rate filter's state became infinite and every later command NaN.
pub const MAX_MEASURED_OFFSET: f64 = 2.0 * antisway_model::MAX_LENGTH;

/// Largest |dδ/dt| a controller takes as a measurement (m/s): 10 km/s, far past any swing.
pub const MAX_MEASURED_OFFSET_RATE: f64 = 1e4;

impl Measurement {
    /// True when every number is finite, the sample period within [`SAMPLE_PERIOD_RANGE`]
    /// and δ, dδ/dt within [`MAX_MEASURED_OFFSET`], [`MAX_MEASURED_OFFSET_RATE`].
    #[inline]
    pub fn is_valid(&self) -> bool {
        // Two comparisons each, as "finite" took (NaN fails them all).
        self.dt >= SAMPLE_PERIOD_RANGE.0 && self.dt <= SAMPLE_PERIOD_RANGE.1 && self.others_valid()
    }

    /// [`Measurement::is_valid`] but for dt (for a caller that knows dt to be a sample period
    /// it took before).
    #[inline]
    pub(crate) fn others_valid(&self) -> bool {
        let ok = self.time.is_finite()
            && self.body_offset.abs() <= MAX_MEASURED_OFFSET
            && self.body_offset_rate.abs() <= MAX_MEASURED_OFFSET_RATE
            && self.forearm_pitch.is_finite();
        match self.rear_pitch {
            Some((p, r)) => ok && p.is_finite() && r.is_finite(),
            None => ok,
        }
    }
}

/// Why a controller's output is not its normal law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// A measurement was NaN or infinite, δ or dδ/dt beyond any robot's
    /// ([`MAX_MEASURED_OFFSET`], [`MAX_MEASURED_OFFSET_RATE`]), or the sample period outside
    /// [`SAMPLE_PERIOD_RANGE`]; the command was set to zero and the controller's state left
    /// untouched.
    InvalidMeasurement,
    /// The control law itself produced a non-finite value (e.g. a gain schedule
    /// returned NaN); the command was set to zero, and a PID law's state, which that
    /// sample may have made non-finite, starts over as after `reset` (it had stayed NaN,
    /// so every later command too).
    NonFiniteOutput,
    /// A plan-based controller got no planned rear-arm pitch; it ran its feedback
    /// part alone.
    MissingPlan,
}

impl Fault {
    /// The fault's number on the wire and in the C ABI (`ANTISWAY_FAULT_*`): 1, 2, 3; 0 is
    /// "no fault".
    pub const fn code(fault: Option<Fault>) -> u8 {
        match fault {
            None => 0,
            Some(Fault::InvalidMeasurement) => 1,
            Some(Fault::NonFiniteOutput) => 2,
            Some(Fault::MissingPlan) => 3,
        }
    }

    /// The fault of a [`Fault::code`]; `Err(code)` for a number no fault has.
    pub const fn from_code(code: u8) -> Result<Option<Fault>, u8> {
        match code {
            0 => Ok(None),
            1 => Ok(Some(Fault::InvalidMeasurement)),
            2 => Ok(Some(Fault::NonFiniteOutput)),
            3 => Ok(Some(Fault::MissingPlan)),
            c => Err(c),
        }
    }
}

/// What a controller asks of the forearm pitch joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Forearm pitch-joint speed ω (rad/s), already within the joint's limits.
    pub forearm_speed: f64,
    /// Set when the output is a fallback rather than the control law.
    pub fault: Option<Fault>,
}

impl Command {
    /// ω = 0 with a fault flag: the safe fallback.
    pub const fn halt(fault: Fault) -> Self {
        Command {
            forearm_speed: 0.0,
            fault: Some(fault),
        }
    }
}

/// The forearm pitch joint's limits, which every controller honours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Largest |ω| (rad/s).
    pub max_speed: f64,
    /// Smallest and largest θ1 (rad).
    pub min_angle: f64,
    pub max_angle: f64,
}

impl JointLimits {
    /// True when the limits are finite, the speed limit positive and the angle range non-empty.
    pub fn is_valid(&self) -> bool {
        self.max_speed.is_finite()
            && self.max_speed > 0.0
            && self.min_angle.is_finite()
            && self.max_angle.is_finite()
            && self.min_angle < self.max_angle
    }

    /// The speed closest to `speed` that stays within ±`max_speed` and, held for one
    /// sample `dt`, does not carry θ1 from `forearm_pitch` past the angle limits.
    /// If θ1 is already outside its range the result drives it back (at most at
    /// `max_speed`). NaN in gives 0 out.
    #[inline(always)]
    pub fn limit_speed(&self, speed: f64, forearm_pitch: f64, dt: f64) -> f64 {
        // (A NaN speed gives 0 before the speed limit is looked at, bad or not.)
        if !speed.is_nan() {
            self.assert_speed_limit();
        }
        self.limit_speed_within(speed, forearm_pitch, dt, self.reach(dt), -self.max_speed)
            .0
    }

    /// Panics, as `f64::clamp` would when limiting a speed, unless −max_speed ≤ max_speed
    /// (max_speed ≥ 0, not NaN): [`JointLimits::limit_speed_within`] relies on it.
    pub(crate) fn assert_speed_limit(&self) {
        assert!(
            -self.max_speed <= self.max_speed,
            "the joint's speed limit must be a number ≥ 0"
        );
    }

    /// max_speed·dt with a margin far above rounding: farther than this from both stops,
    /// neither angle bound can cut a speed inside ±max_speed (see [`JointLimits::limit_speed`]).
    #[inline(always)]
    pub(crate) fn reach(&self, dt: f64) -> f64 {
        self.max_speed * dt * (1.0 + 1e-6)
    }

    /// [`JointLimits::limit_speed`] with `reach` = [`JointLimits::reach`] of `dt` and
    /// `least` = −max_speed given (a controller at a fixed rate keeps them), for limits that
    /// passed [`JointLimits::assert_speed_limit`],
    /// and whether the result differs from `speed`: far from both stops by the
    /// comparisons that cut it (the PID's anti-windup reads it), not by a comparison of the
    /// result.
    #[inline(always)]
    pub(crate) fn limit_speed_within(
        &self,
        speed: f64,
        forearm_pitch: f64,
        dt: f64,
        reach: f64,
        least: f64,
    ) -> (f64, bool) {
        if speed.is_nan() {
            return (0.0, true);
        }
        // Far from both stops (more than max_speed·dt, with a margin far above rounding)
        // neither angle bound can cut a speed inside ±max_speed: the two divisions below
        // would give bounds beyond it, so the result is the speed limit's alone, bit for bit.
        if self.max_angle - forearm_pitch > reach && forearm_pitch - self.min_angle > reach {
            // `saturate`'s steps (least ≤ max_speed), each telling whether it cut.
            return if speed < least {
                (least, true)
            } else if speed > self.max_speed {
                (self.max_speed, true)
            } else {
                (speed, false)
            };
        }
        let mut w = speed;
        if dt > 0.0 && forearm_pitch.is_finite() {
            let hi = (self.max_angle - forearm_pitch) / dt;
            let lo = (self.min_angle - forearm_pitch) / dt;
            if w > hi {
                w = hi;
            }
            if w < lo {
                w = lo;
            }
        }
        // The speed limit wins over the angle bound (a joint cannot go faster).
        let limited = saturate(w, least, self.max_speed);
        (limited, limited != speed)
    }
}

/// One controller interface for all: simulator, host loop and board.
pub trait Controller {
    /// One control step. Must never return a NaN speed.
    fn step(&mut self, m: &Measurement) -> Command;
    /// Back to the initial state (integrators, filters, schedules).
    fn reset(&mut self);
    /// The PID gains the law used at the last sample, for a PID-family controller (a
    /// fuzzy PID's scheduled gains change every sample); `None` for laws without PID gains.
    /// Telemetry for analyses along a run: it does not change what the controller does.
    fn gains_in_use(&self) -> Option<PidGains> {
        None
    }
}

impl<C: Controller + ?Sized> Controller for alloc::boxed::Box<C> {
    fn step(&mut self, m: &Measurement) -> Command {
        (**self).step(m)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn gains_in_use(&self) -> Option<PidGains> {
        (**self).gains_in_use()
    }
}

impl<C: Controller + ?Sized> Controller for &mut C {
    fn step(&mut self, m: &Measurement) -> Command {
        (**self).step(m)
    }
    fn reset(&mut self) {
        (**self).reset()
    }
    fn gains_in_use(&self) -> Option<PidGains> {
        (**self).gains_in_use()
    }
}

/// A controller that records, after every sample, the gains its inner controller used
/// ([`Controller::gains_in_use`]): a run's scheduled gains, for its trace or an analysis
/// along it. It does not change what the inner controller does.
pub struct GainRecorder<C> {
    pub inner: C,
    /// One entry per step since the last reset.
    pub gains: alloc::vec::Vec<Option<PidGains>>,
}

impl<C: Controller> GainRecorder<C> {
    pub fn new(inner: C) -> Self {
        GainRecorder {
            inner,
            gains: alloc::vec::Vec::new(),
        }
    }
}

impl<C: Controller> Controller for GainRecorder<C> {
    fn step(&mut self, m: &Measurement) -> Command {
        let c = self.inner.step(m);
        self.gains.push(self.inner.gains_in_use());
        c
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.gains.clear();
    }
    fn gains_in_use(&self) -> Option<PidGains> {
        self.inner.gains_in_use()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: JointLimits = JointLimits {
        max_speed: 0.5,
        min_angle: -0.6,
        max_angle: 0.6,
    };

    /// The measurement's bounds: at each one it is taken, just past it (or NaN) refused.
    #[test]
    fn measurements_beyond_any_robot_are_invalid() {
        let ok = Measurement {
            time: 0.0,
            dt: 1e-3,
            body_offset: 0.01,
            body_offset_rate: 0.0,
            forearm_pitch: 0.0,
            rear_pitch: None,
        };
        assert!(ok.is_valid());
        let (dt_lo, dt_hi) = SAMPLE_PERIOD_RANGE;
        for (m, valid) in [
            (Measurement { dt: dt_lo, ..ok }, true),
            (Measurement { dt: dt_hi, ..ok }, true),
            (Measurement { dt: 5e-324, ..ok }, false),
            (Measurement { dt: 1e300, ..ok }, false),
            (
                Measurement {
                    body_offset: -MAX_MEASURED_OFFSET,
                    ..ok
                },
                true,
            ),
            (
                Measurement {
                    body_offset: 1e304,
                    ..ok
                },
                false,
            ),
            (
                Measurement {
                    body_offset: f64::NAN,
                    ..ok
                },
                false,
            ),
            (
                Measurement {
                    body_offset_rate: MAX_MEASURED_OFFSET_RATE,
                    ..ok
                },
                true,
            ),
            (
                Measurement {
                    body_offset_rate: -1e308,
                    ..ok
                },
                false,
            ),
        ] {
            assert_eq!(m.is_valid(), valid, "{m:?}");
        }
    }

    /// One absurd sample halts that sample only: the PID and the fuzzy PID (whose state had
    /// stayed infinite, every later command NaN) command as before at the next ones.
    #[test]
    fn one_absurd_sample_does_not_disable_the_controllers() {
        use crate::config::{build_for_robot, ControllerConfig, ControllerKind};
        let robot = antisway_model::Robot::paper();
        for kind in [
            ControllerKind::Pid,
            ControllerKind::FuzzyPid,
            ControllerKind::Adrc,
        ] {
            let cfg = ControllerConfig::of_kind(kind);
            let mut c = build_for_robot(&cfg, LIM, 1e-3, &robot, 0.0, None).unwrap();
            let mut twin = build_for_robot(&cfg, LIM, 1e-3, &robot, 0.0, None).unwrap();
            let m = |k: usize| Measurement {
                time: k as f64 * 1e-3,
                dt: 1e-3,
                body_offset: 0.003 * (k as f64 * 0.01).sin(),
                body_offset_rate: 0.0003 * (k as f64 * 0.01).cos(),
                forearm_pitch: 0.0,
                rear_pitch: None,
            };
            for k in 0..100 {
                c.step(&m(k));
                twin.step(&m(k));
            }
            let bad = Measurement {
                body_offset: 1e304,
                ..m(100)
            };
            assert_eq!(
                c.step(&bad).fault,
                Some(Fault::InvalidMeasurement),
                "{kind:?}"
            );
            for k in 101..300 {
                let (a, b) = (c.step(&m(k)), twin.step(&m(k)));
                assert_eq!(a.fault, None, "{kind:?} sample {k}");
                assert_eq!(
                    a.forearm_speed.to_bits(),
                    b.forearm_speed.to_bits(),
                    "{kind:?}"
                );
            }
        }
    }

    #[test]
    fn speed_limit_clamps_both_signs() {
        assert_eq!(LIM.limit_speed(3.0, 0.0, 1e-3), 0.5);
        assert_eq!(LIM.limit_speed(-3.0, 0.0, 1e-3), -0.5);
        assert_eq!(LIM.limit_speed(0.2, 0.0, 1e-3), 0.2);
    }

    #[test]
    fn angle_limit_stops_at_the_bound_within_one_sample() {
        // 0.1 mrad short of the top: the most allowed is 0.1 mrad per 1 ms = 0.1 rad/s.
        let w = LIM.limit_speed(0.5, 0.6 - 1e-4, 1e-3);
        assert!((w - 0.1).abs() < 1e-9, "{w}");
        // Moving away from the bound is free.
        assert_eq!(LIM.limit_speed(-0.5, 0.6 - 1e-4, 1e-3), -0.5);
        // Beyond the bound: driven back, at most at the speed limit.
        assert_eq!(LIM.limit_speed(0.3, 0.9, 1e-3), -0.5);
    }

    /// `limit_speed` by its two divisions alone (the form before the far-from-the-stops
    /// shortcut), to check that the shortcut changes no bit.
    fn limit_speed_by_division(l: &JointLimits, speed: f64, pitch: f64, dt: f64) -> f64 {
        if speed.is_nan() {
            return 0.0;
        }
        let mut w = speed;
        if dt > 0.0 && pitch.is_finite() {
            let (hi, lo) = ((l.max_angle - pitch) / dt, (l.min_angle - pitch) / dt);
            if w > hi {
                w = hi;
            }
            if w < lo {
                w = lo;
            }
        }
        w.clamp(-l.max_speed, l.max_speed)
    }

    #[test]
    fn the_far_from_the_stops_shortcut_changes_no_bit() {
        let dts = [1e-3, 2.5e-4, 0.0, -1e-3, f64::INFINITY];
        let mut checked = 0;
        for &dt in &dts {
            // Pitches on both sides of the shortcut's edge (max_speed·dt from a stop), at
            // and beyond the stops, and a few non-finite ones.
            let mut pitches = vec![0.0, 0.9, -0.9, f64::NAN, f64::INFINITY];
            for k in -400..=400 {
                let off = k as f64 * 2.5e-6 + 0.5 * 1e-3;
                pitches.extend([0.6 - off, -0.6 + off, 0.6 + off, -0.6 - off]);
            }
            for &p in &pitches {
                for k in -60..=60 {
                    let w = k as f64 * 0.01;
                    let (a, b) = (
                        LIM.limit_speed(w, p, dt),
                        limit_speed_by_division(&LIM, w, p, dt),
                    );
                    assert_eq!(a.to_bits(), b.to_bits(), "speed {w}, pitch {p}, dt {dt}");
                    // The flag the PID's anti-windup reads: the result differs from the speed.
                    let (c, cut) = LIM.limit_speed_within(w, p, dt, LIM.reach(dt), -LIM.max_speed);
                    assert_eq!(c.to_bits(), a.to_bits(), "speed {w}, pitch {p}, dt {dt}");
                    assert_eq!(cut, c != w, "speed {w}, pitch {p}, dt {dt}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 100_000);
    }

    #[test]
    fn nan_speed_gives_zero() {
        assert_eq!(LIM.limit_speed(f64::NAN, 0.0, 1e-3), 0.0);
    }

    /// A speed limit that `clamp` would refuse at every sample is refused once, when the
    /// controller is made; `limit_speed` itself still refuses it (and still gives 0 for NaN).
    #[test]
    fn a_negative_speed_limit_is_refused() {
        let bad = JointLimits {
            max_speed: -0.5,
            ..LIM
        };
        assert_eq!(bad.limit_speed(f64::NAN, 0.0, 1e-3), 0.0);
        assert!(std::panic::catch_unwind(|| bad.limit_speed(0.1, 0.0, 1e-3)).is_err());
        let settings = PidSettings::default();
        assert!(std::panic::catch_unwind(|| Pid::new(PidGains::PAPER, settings, bad)).is_err());
    }

    #[test]
    fn measurement_validity() {
        let mut m = Measurement {
            time: 0.0,
            dt: 1e-3,
            body_offset: 0.0,
            body_offset_rate: 0.0,
            forearm_pitch: 0.0,
            rear_pitch: Some((0.0, 0.0)),
        };
        assert!(m.is_valid());
        m.rear_pitch = Some((f64::NAN, 0.0));
        assert!(!m.is_valid());
        m.rear_pitch = None;
        m.dt = 0.0;
        assert!(!m.is_valid());
    }

    /// Every field, each non-finite value, and finite extremes, against the field-by-field
    /// definition (kept for whoever makes `is_valid` cheaper: a branch-free version was
    /// tried and made the controlled crossing slower, its result on the loop's critical path).
    #[test]
    fn measurement_validity_field_by_field() {
        let base = Measurement {
            time: 1.0,
            dt: 1e-3,
            body_offset: -0.01,
            body_offset_rate: 0.02,
            forearm_pitch: 0.1,
            rear_pitch: Some((0.2, -0.3)),
        };
        let odd = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
            1e300,
        ];
        let reference = |m: &Measurement| {
            let plan_ok = m
                .rear_pitch
                .is_none_or(|(p, r)| p.is_finite() && r.is_finite());
            [
                m.time,
                m.dt,
                m.body_offset,
                m.body_offset_rate,
                m.forearm_pitch,
            ]
            .iter()
            .all(|x| x.is_finite())
                && (SAMPLE_PERIOD_RANGE.0..=SAMPLE_PERIOD_RANGE.1).contains(&m.dt)
                && m.body_offset.abs() <= MAX_MEASURED_OFFSET
                && m.body_offset_rate.abs() <= MAX_MEASURED_OFFSET_RATE
                && plan_ok
        };
        for field in 0..7 {
            for &x in &odd {
                let mut m = base;
                match field {
                    0 => m.time = x,
                    1 => m.dt = x,
                    2 => m.body_offset = x,
                    3 => m.body_offset_rate = x,
                    4 => m.forearm_pitch = x,
                    5 => m.rear_pitch = Some((x, 0.0)),
                    _ => m.rear_pitch = Some((0.0, x)),
                }
                assert_eq!(m.is_valid(), reference(&m), "field {field} = {x}");
            }
        }
        // All at their largest at once: valid (the unbounded ones at f64's largest).
        let big = Measurement {
            time: f64::MAX,
            dt: SAMPLE_PERIOD_RANGE.1,
            body_offset: MAX_MEASURED_OFFSET,
            body_offset_rate: -MAX_MEASURED_OFFSET_RATE,
            forearm_pitch: f64::MAX,
            rear_pitch: Some((f64::MAX, f64::MAX)),
        };
        assert!(big.is_valid());
    }
}
