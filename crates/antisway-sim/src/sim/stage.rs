//! The right-hand side of the swing's equation at one integration stage: the stage inputs
//! (J, h, first moments, box shape, wind, friction), torques and RK4 steps from them.

use super::*;

/// The state-independent part of the right-hand side at one stage time.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct StageInputs {
    pub(super) j: Joints,
    pub(super) inertia: f64,
    /// 1 / J.
    pub(super) inv_inertia: f64,
    pub(super) momentum: f64,
    pub(super) sx: f64,
    pub(super) sy: f64,
    pub(super) bx: f64,
    pub(super) by: f64,
    pub(super) wind: f64,
    pub(super) kinetic: f64,
}

impl StageInputs {
    /// ψ̇ = (L − h)/J − θ̇1 (rad/s) at momentum `l`, with 1/J.
    #[inline(always)]
    pub(super) fn slip_rate_at(&self, l: f64) -> f64 {
        (l - self.momentum).mul_add(self.inv_inertia, -self.j.forearm.rate)
    }
}

/// Time span of the current plant step, for evaluating inputs that may jump at its ends.
pub(super) type Span = (f64, f64);

impl Model {
    /// Joints with their sin/cos from the anchors (reset to exact values when far).
    #[inline(always)]
    pub(super) fn joints_anchored(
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
    pub(super) fn needed_torque_with(
        &self,
        j: &Joints,
        t: f64,
        psi: f64,
        span: Span,
        tilt: &Anchor,
    ) -> f64 {
        let (ext, inertia, _) = self.torques(j, t, psi, span, tilt);
        self.coeffs.forearm_frame_momentum_rate(j, inertia) - ext
    }

    /// [`Model::needed_torque`] with the tilt's sin/cos from the anchors `a`.
    #[inline(always)]
    pub(super) fn needed_torque_near(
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
    pub(super) fn torques(
        &self,
        j: &Joints,
        t: f64,
        psi: f64,
        span: Span,
        tilt: &Anchor,
    ) -> (f64, f64, f64) {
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
    pub(super) fn needed_torque(&self, j: &Joints, t: f64, psi: f64, span: Span) -> f64 {
        let (ext, inertia, _) = self.torques(j, t, psi, span, &Anchor::new(psi + j.forearm.angle));
        self.coeffs.forearm_frame_momentum_rate(j, inertia) - ext
    }

    /// The static limit (N·m) at t.
    #[inline(always)]
    pub(super) fn static_limit(&self, t: f64) -> f64 {
        self.friction.static_torque * self.friction.factor(t)
    }

    /// Everything at one stage time that does not depend on the swing state (ψ, L).
    #[inline(always)]
    pub(super) fn stage_inputs(&self, j: Joints, t: f64, span: Span) -> StageInputs {
        let wind = self.wind.force(t.clamp(span.0, span.1));
        self.stage_of(j, wind, self.friction.factor(t))
    }

    /// The stage inputs of the joints `j` with the wind force (N) and friction level given.
    #[inline(always)]
    pub(super) fn stage_of(&self, j: Joints, wind: f64, friction_level: f64) -> StageInputs {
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
}

impl Model {
    /// (ψ̇, L̇) while slipping in direction `dir`, from precomputed stage inputs.
    #[inline(always)]
    pub(super) fn stage_rhs(
        &self,
        x: &StageInputs,
        psi: f64,
        l: f64,
        dir: f64,
        tilt: &Anchor,
    ) -> (f64, f64) {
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
    pub(super) fn rk4_over(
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
    pub(super) fn stage_near(
        &self,
        x0: &StageInputs,
        seg: &ServoSegment,
        t: f64,
        hint: &mut usize,
        span: Span,
    ) -> StageInputs {
        // The joints first, then x0's angles and sin/cos for the anchors: read where they
        // are used, not held (spilled) across the servo and the plan.
        let (f, r) = (seg.at(t), self.rear_plan.eval(t, hint));
        // Trigonometry of the stages from the step start (see dynamics::Anchor).
        let j0 = &x0.j;
        let a1 = Anchor::known(j0.forearm.angle, j0.sin1, j0.cos1);
        let a5 = Anchor::known(j0.rear.angle, j0.sin5, j0.cos5);
        let j = Joints::near(f, r, &a1, &a5);
        self.stage_inputs(j, t, span)
    }

    /// One RK4 step over dt with the stage inputs at its start, middle and end:
    /// (ψ, L, ψ̇) at the end.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn rk4_with(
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
    pub(super) fn slip_accel(
        &self,
        x: &StageInputs,
        psi: f64,
        l: f64,
        dir: f64,
        tilt: &Anchor,
    ) -> (f64, f64) {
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
    pub(super) fn held_momentum(&self, j: &Joints) -> f64 {
        let terms = self.coeffs.terms(j, 0.0, 1.0);
        terms.arm_momentum + terms.inertia * j.forearm.rate
    }

    /// [`Model::needed_torque`] from the stage inputs `x` (the same terms as
    /// [`Model::torques`]), with the tilt's sin/cos from `tilt`.
    #[inline(always)]
    pub(super) fn needed_torque_of(&self, x: &StageInputs, psi: f64, tilt: &Anchor) -> f64 {
        let (s, c) = tilt.at(psi + x.j.forearm.angle);
        let gravity = self.coeffs.gravity_of(x.sx, x.sy, s, c);
        let wind = SwingCoefficients::wind_of(x.bx, x.by, s, c, x.wind);
        self.coeffs.forearm_frame_momentum_rate(&x.j, x.inertia) - (gravity + wind)
    }
}
