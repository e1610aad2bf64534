//! The general plant step: stick and slip phases with their events (breakaway, ψ̇ = 0)
//! located inside the step, and the root finders it uses.

use super::*;

pub(super) const EVENT_BUDGET: usize = 12;

/// |needed torque| − limit below this (N·m) is a breakaway to rounding.
pub(super) const BREAKAWAY_TORQUE_EPS: f64 = 1e-12;

/// Slip rates below this (rad/s) are rounding noise around an exact zero.
pub(super) const SLIP_RATE_EPS: f64 = 1e-12;

/// The search for ψ̇ = 0 inside a slipping plant step: every trial integrates from the same
/// start (its inputs computed once, passed to each trial); the last trial's τ, ψ and L are
/// kept.
pub(super) struct SlipSearch<'a> {
    pub(super) seg: &'a ServoSegment,
    pub(super) t: f64,
    pub(super) psi0: f64,
    pub(super) l0: f64,
    pub(super) dir: f64,
    /// ψ̇ at the start (rad/s).
    pub(super) v0: f64,
    pub(super) tol: f64,
    pub(super) hint: usize,
    pub(super) span: Span,
    pub(super) tilt: &'a Anchor,
    /// The last trial (none yet: nothing copied in).
    pub(super) last: Option<Trial>,
}

/// Where a trial of a [`SlipSearch`] ended.
#[derive(Clone, Copy, Debug)]
pub(super) struct Trial {
    pub(super) tau: f64,
    pub(super) psi: f64,
    /// L there, and L̇ where the trial's slope was computed (else NaN).
    pub(super) momentum: f64,
    pub(super) momentum_rate: f64,
    /// Taken by Taylor's formula, which put its stage inputs at τ in place of the start's
    /// (the search ends there). An RK4 trial's end inputs are not kept: its end is rarely
    /// the root, where they are computed again (the same bits).
    pub(super) by_taylor: bool,
}

impl Model {
    /// |needed torque| − static limit at `tt` while sticking at ψ = `psi`, and the needed
    /// torque: zero at a breakaway.
    #[inline(always)]
    pub(super) fn breakaway_gap(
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
    pub(super) fn slip_trial(
        &self,
        s: &mut SlipSearch,
        x0: &StageInputs,
        tau: f64,
        slope: bool,
    ) -> (f64, f64) {
        if tau <= 0.0 {
            return (s.v0 * s.dir, f64::NAN);
        }
        let (p, l, v, x1) = self.rk4_over(
            x0,
            s.seg,
            s.t,
            tau,
            s.psi0,
            s.l0,
            s.dir,
            &mut s.hint,
            s.span,
            s.tilt,
        );
        let (dv, momentum_rate) = if slope && (v * s.dir).abs() > s.tol {
            let (accel, ldot) = self.slip_accel(&x1, p, l, s.dir, s.tilt);
            (accel * s.dir, ldot)
        } else {
            (f64::NAN, f64::NAN)
        };
        s.last = Some(Trial {
            tau,
            psi: p,
            momentum: l,
            momentum_rate,
            by_taylor: false,
        });
        (v * s.dir, dv)
    }

    /// The search's last trial (at τ1, with its slope) carried to τ = `tau` by Taylor's
    /// formula instead of another RK4 trial from the step start: Newton leaves |τ − τ1| ≈
    /// 1e-8 s from the Hermite guess, so ψ(τ) = ψ1 + ψ̇1·Δ + ψ̈1·Δ²/2 and L(τ) = L1 + L̇1·Δ
    /// are exact to far below rounding (Δ³ ≈ 1e-24). Only the stage inputs at τ are new.
    /// Taken if ψ̇ there is zero to the search's tolerance: kept in `s.last`, and the stage
    /// inputs at τ replace the start's `x0` (the next phase starts there).
    #[inline(always)]
    pub(super) fn taylor_to_root(
        &self,
        s: &mut SlipSearch,
        x0: &mut StageInputs,
        tau: f64,
        fx: f64,
        dfx: f64,
    ) -> bool {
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
        let x = self.stage_near(x0, s.seg, s.t + tau, &mut s.hint, s.span);
        if (x.slip_rate_at(l) * s.dir).abs() > s.tol {
            return false;
        }
        *x0 = x;
        s.last = Some(Trial {
            tau,
            psi,
            momentum: l,
            momentum_rate: f64::NAN,
            by_taylor: true,
        });
        true
    }

    /// Advances the plant from t over dt with stick/slip events located inside the step.
    /// `whole`: ψ and ψ̇ at the step's end by the fast path's integration of the whole step
    /// in the current slip direction, when it found ψ̇ changing sign (it is not repeated).
    /// Only the choice of build here (out of line: inlined, it changed the fast path's code).
    #[inline(never)]
    pub(super) fn plant_step(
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
        self.plant_step_portable(d, seg, t0, dt, whole)
    }

    /// [`Model::plant_step`] without FMA instructions.
    #[inline(never)]
    pub(super) fn plant_step_portable(
        &self,
        d: &mut Data,
        seg: &ServoSegment,
        t0: f64,
        dt: f64,
        whole: Option<(f64, f64)>,
    ) {
        self.plant_step_inline(d, seg, t0, dt, whole)
    }

    /// [`Model::plant_step`] compiled with FMA (see [`run_with`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn plant_step_fma(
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
    pub(super) fn plant_step_inline(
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
        // The stage inputs at t, where `x0_at_t` says they are (an event just computed them:
        // at the zero of ψ̇, those of the root's trial; at a breakaway, its joints; at the step
        // start, from what the fast path hands over in a slipping step): the next slip phase
        // starts there. One slot for the whole step, so that no phase moves them to another.
        let (mut x0, mut x0_at_t) = match (d.fast.handover.take(), d.contact) {
            (Some((forearm, x)), Contact::Slip(_)) => (self.stage_from(d, forearm, &x), true),
            _ => (StageInputs::default(), false),
        };
        // The fast path found the event: its end inputs at t_end are in `d.fast.end`.
        let end_known = whole.is_some();
        let by_taylor = d.fast.root_by_taylor;
        loop {
            let known = std::mem::take(&mut x0_at_t);
            let remaining = t_end - t;
            if remaining <= 1e-13 * dt.max(1e-300) {
                break;
            }
            let out_of_budget = budget == 0;
            budget = budget.saturating_sub(1);
            match d.contact {
                Contact::Stick => {
                    d.counters.stick_steps += 1;
                    // (t_end through `black_box`: the servo's exponential at t_end depends on
                    // nothing the loop changes, and LLVM hoisted it out of the loop, into every
                    // slipping step too; the same value.)
                    let j1 = self.joints_anchored(
                        seg,
                        std::hint::black_box(t_end),
                        &mut hint,
                        &mut d.anchors,
                    );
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
                    x0 = self.stage_inputs(jb, tb, span);
                    x0_at_t = true;
                    d.contact = Contact::Slip(if n_b > 0.0 { -1 } else { 1 });
                    d.counters.breakaways += 1;
                    t = tb;
                }
                Contact::Slip(s) => {
                    if !known {
                        let j0 = self.joints_anchored(seg, t, &mut hint, &mut d.anchors);
                        x0 = self.stage_inputs(j0, t, span);
                    }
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
                    // (The anchor used in place: no copy of it for the phase.)
                    Anchor::near_or_new(&mut d.anchors[2], psi0 + x0.j.forearm.angle);
                    let tilt = &d.anchors[2];
                    let (psi1, l1, v1) = match whole.take() {
                        Some((p, v)) if t == t0 && s as f64 == dir && v * dir <= 0.0 => {
                            (p, f64::NAN, v)
                        }
                        _ if end_known => {
                            let xm =
                                self.stage_near(&x0, seg, t + 0.5 * remaining, &mut hint, span);
                            self.rk4_with(&x0, &xm, &d.fast.end, remaining, psi0, l0, dir, tilt)
                        }
                        _ => {
                            let (p, l, v, _) = self.rk4_over(
                                &x0, seg, t, remaining, psi0, l0, dir, &mut hint, span, tilt,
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
                            let fm = self.slip_trial(&mut search, &x0, tau, false).0;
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
                            let (fx, dfx) = self.slip_trial(&mut search, &x0, xt, true);
                            tighten(&mut br, xt, fx);
                            if fx.abs() <= tol {
                                found = Some(xt);
                                break;
                            }
                            let next = xt + newton_step(fx, dfx, prev, xt);
                            prev = (xt, fx);
                            x = (dfx < 0.0 && next > br.0 .0 && next < br.1 .0).then_some(next);
                            if let Some(xn) = x.filter(|_| by_taylor) {
                                if self.taylor_to_root(&mut search, &mut x0, xn, fx, dfx) {
                                    found = x;
                                    break;
                                }
                            }
                        }
                        match found {
                            Some(x) => x,
                            None => {
                                let ((a, fa), (b, fb)) = br;
                                let f = |x| self.slip_trial(&mut search, &x0, x, false).0;
                                illinois(f, a, b, fa, fb, tol)
                            }
                        }
                    };
                    let ts = t + tau;
                    // ψ at ts (that of the trial that found it), and the stage inputs there
                    // in `x0`: the next phase starts at ts.
                    let psi_s = match search.last {
                        _ if tau <= 0.0 => psi0,
                        Some(last) if last.tau == tau => {
                            if !last.by_taylor {
                                // (t + τ, as at the trial's end: the same inputs.)
                                x0 = self.stage_near(&x0, seg, ts, &mut hint, span);
                            }
                            last.psi
                        }
                        _ => {
                            let (p, _, _, x) = self
                                .rk4_over(&x0, seg, t, tau, psi0, l0, dir, &mut hint, span, tilt);
                            x0 = x;
                            p
                        }
                    };
                    d.forearm_angle = psi_s;
                    // Held: L = h + J·θ̇1, as `held_momentum` (its J and h are these).
                    d.momentum = x0.momentum + x0.inertia * x0.j.forearm.rate;
                    d.slip_rate = 0.0;
                    let tilt_s = Anchor::near_or_new(&mut d.anchors[2], psi_s + x0.j.forearm.angle);
                    let need = self.needed_torque_of(&x0, psi_s, &tilt_s);
                    x0_at_t = true;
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
}

/// Where ψ̇ = 0 inside a step by the cubic Hermite interpolant of ψ through (0, 0, ψ̇0) and
/// (h, Δψ, ψ̇1): the first root τ ∈ (0, h] of its derivative (a quadratic). None if the
/// quadratic has no root in the step (rounding).
pub(super) fn hermite_rate_root(dpsi: f64, v0: f64, v1: f64, h: f64) -> Option<f64> {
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
pub(super) fn newton_step(fx: f64, dfx: f64, prev: (f64, f64), x: f64) -> f64 {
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
pub(super) fn tighten(br: &mut ((f64, f64), (f64, f64)), x: f64, fx: f64) {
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
pub(super) fn illinois(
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
