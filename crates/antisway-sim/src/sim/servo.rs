//! The forearm pitch servo's motion within a control period (a first-order speed lag, exact)
//! and the exponentials it needs.

use super::*;

/// The forearm's motion over a time interval: first-order approach of the rate to
/// `target` from (angle0, rate0) at t0, exact.
#[derive(Clone, Copy, Debug)]
pub(super) struct ServoSegment {
    pub(super) t0: f64,
    pub(super) angle0: f64,
    pub(super) rate0: f64,
    pub(super) target: f64,
    pub(super) time_constant: f64,
}

impl ServoSegment {
    #[inline]
    pub(super) fn at(&self, t: f64) -> JointState {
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
    pub(super) fn at_exp(&self, u: f64, e: f64) -> JointState {
        self.at_lag(u, &Lag::of(e, self.time_constant))
    }

    /// [`ServoSegment::at_exp`] with e's lag terms given (a table's, made with this
    /// segment's τ).
    #[inline(always)]
    pub(super) fn at_lag(&self, u: f64, l: &Lag) -> JointState {
        if self.time_constant <= 0.0 || self.rate0 == self.target {
            return JointState {
                angle: self.target.mul_add(u, self.angle0),
                rate: self.target,
                accel: 0.0,
            };
        }
        // Affine in the target ω (the controller's command, the last input to arrive):
        // θ1 = θ0 + ω0·τ(1 − e) + ω·(u − τ(1 − e)), θ̇1 = ω0·e + ω·(1 − e) (exactly ω0 at
        // u = 0), θ̈1 = (ω − ω0)·e/τ — one multiply-add each after ω.
        let (e, lag, ke) = (l.e, l.lag, l.ke);
        JointState {
            angle: self
                .target
                .mul_add(u - lag, self.rate0.mul_add(lag, self.angle0)),
            rate: self.target.mul_add(l.one_minus_e, self.rate0 * e),
            accel: self.target.mul_add(ke, -(self.rate0 * ke)),
        }
    }
}

/// The servo's lag terms at one stage time, e = exp(−u/τ): 1 − e, τ(1 − e) and e/τ (the
/// same operations wherever they are made: a table of them per run saves a division and
/// two more operations per stage).
#[derive(Clone, Copy, Debug)]
pub(super) struct Lag {
    pub(super) e: f64,
    pub(super) one_minus_e: f64,
    pub(super) lag: f64,
    pub(super) ke: f64,
}

impl Lag {
    #[inline(always)]
    pub(super) fn of(e: f64, tau: f64) -> Self {
        Lag {
            e,
            one_minus_e: 1.0 - e,
            lag: tau * (1.0 - e),
            ke: e / tau,
        }
    }
}

/// e^x for the servo's lag inside a control period: a Taylor polynomial for the small
/// −x of the event searches (x ∈ [−1/8, 0]: the terms beyond x¹¹/11! are below 3e-20 of the
/// sum, so the result is e^x to rounding, like libm's within an ulp), libm elsewhere. The
/// searches evaluate the servo at a few arbitrary instants per event; the fast path takes
/// its exponentials from a table.
#[inline(always)]
pub(super) fn exp_of_negative(x: f64) -> f64 {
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
pub(super) fn exp_elsewhere(x: f64) -> f64 {
    x.exp()
}
