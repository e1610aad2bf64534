//! The swing's equation of motion in a form that is cheap to evaluate.
//!
//! Every body point of the robot's shape (zero body tilt) is a fixed linear
//! combination p = a·u1 + b·u5 + c·ŷ of the forearm's unit vector u1 = (sin θ1, cos θ1),
//! the rear arm's u5 = (sin θ5, cos θ5) and the box's up axis ŷ. So the mass-weighted
//! sums that make the gravity torque, the swing inertia J and the arm momentum h
//! collapse to nine constants ([`SwingCoefficients`]) and one sin/cos per angle. The
//! results equal `antisway_model::Robot::{gravity_torque, swing_inertia, arm_momentum, …}`
//! (checked by the tests below); the model's functions are the readable reference, this
//! is the hot path.
//!
//! Swing coordinate for friction: the forearm's absolute angle ψ = φ − θ1 (counter-
//! clockwise), because the wheel–line contact is on the forearm: while the wheel sticks,
//! ψ is constant and turning the pitch joint turns the body (φ̇ = θ̇1).
//! With L = J·φ̇ + h the total angular momentum about the line,
//! L = J·ψ̇ + h_f where h_f = h + J·θ̇1 is the momentum at ψ̇ = 0 ("forearm-frame momentum").

use antisway_model::Robot;

/// Joint angle, rate and acceleration of one driven joint at an instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointState {
    pub angle: f64,
    pub rate: f64,
    pub accel: f64,
}

/// Both driven joints, with the sines and cosines of their angles.
#[derive(Clone, Copy, Debug, Default)]
pub struct Joints {
    pub forearm: JointState,
    pub rear: JointState,
    pub sin1: f64,
    pub cos1: f64,
    pub sin5: f64,
    pub cos5: f64,
}

impl Joints {
    pub fn new(forearm: JointState, rear: JointState) -> Self {
        let (sin1, cos1) = sincos(forearm.angle);
        let (sin5, cos5) = sincos(rear.angle);
        Joints {
            forearm,
            rear,
            sin1,
            cos1,
            sin5,
            cos5,
        }
    }
}

#[inline]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// The constants of the swing dynamics of a robot (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingCoefficients {
    /// Σ m a², Σ m b², Σ m c², Σ m a b, Σ m a c, Σ m b c (kg·m²).
    saa: f64,
    sbb: f64,
    scc: f64,
    sab: f64,
    sac: f64,
    sbc: f64,
    /// Σ m a, Σ m b, Σ m c (kg·m).
    sa: f64,
    sb: f64,
    sc: f64,
    box_inertia: f64,
    forearm_inertia: f64,
    rear_arm_inertia: f64,
    /// The configuration-independent part of J: Σ m (a² + b² + c²) + the links' own inertias.
    inertia_fixed: f64,
    gravity: f64,
    /// Box centre in the shape frame: −l6·u1 + (0, −l1).
    box_drop: f64,
    forearm_length: f64,
    /// Saa + I_forearm and Sbb + I_rear: the parts of h's factors that do not move.
    forearm_own: f64,
    rear_own: f64,
}

/// Everything the equation of motion needs at one instant (joints known, tilt known).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SwingTerms {
    /// J (kg·m²).
    pub inertia: f64,
    /// h (kg·m²/s).
    pub arm_momentum: f64,
    /// Gravity torque about the line (N·m, CCW positive).
    pub gravity_torque: f64,
}

impl SwingCoefficients {
    pub fn new(r: &Robot) -> Self {
        let (l1, l3, l5, l6, l7) = (
            r.box_arm_length,
            r.rear_arm_centroid,
            r.rear_wheel_distance,
            r.forearm_length,
            r.forearm_centroid_from_line,
        );
        // (mass, a, b, c) for box, forearm, forearm wheel, rear arm, rear wheel.
        let bodies = [
            (r.box_mass, -l6, 0.0, -l1),
            (r.forearm_mass, -l7, 0.0, 0.0),
            (r.forearm_wheel_mass, 0.0, 0.0, 0.0),
            (r.rear_arm_mass, -l6, l3, 0.0),
            (r.rear_wheel_mass, -l6, l5, 0.0),
        ];
        let sum = |f: &dyn Fn(f64, f64, f64) -> f64| -> f64 {
            bodies.iter().map(|&(m, a, b, c)| m * f(a, b, c)).sum()
        };
        let (saa, sbb, scc) = (
            sum(&|a, _, _| a * a),
            sum(&|_, b, _| b * b),
            sum(&|_, _, c| c * c),
        );
        SwingCoefficients {
            inertia_fixed: saa + sbb + scc + r.box_inertia + r.forearm_inertia + r.rear_arm_inertia,
            saa: sum(&|a, _, _| a * a),
            sbb: sum(&|_, b, _| b * b),
            scc: sum(&|_, _, c| c * c),
            sab: sum(&|a, b, _| a * b),
            sac: sum(&|a, _, c| a * c),
            sbc: sum(&|_, b, c| b * c),
            sa: sum(&|a, _, _| a),
            sb: sum(&|_, b, _| b),
            sc: sum(&|_, _, c| c),
            box_inertia: r.box_inertia,
            forearm_inertia: r.forearm_inertia,
            rear_arm_inertia: r.rear_arm_inertia,
            gravity: r.gravity,
            box_drop: l1,
            forearm_length: l6,
            forearm_own: saa + r.forearm_inertia,
            rear_own: sbb + r.rear_arm_inertia,
        }
    }

    /// cos(θ1 − θ5) and sin(θ1 − θ5).
    #[inline(always)]
    fn diff(j: &Joints) -> (f64, f64) {
        (
            j.cos1.mul_add(j.cos5, j.sin1 * j.sin5),
            j.sin1.mul_add(j.cos5, -(j.cos1 * j.sin5)),
        )
    }

    /// J, h and the first moments Σ m s (shape frame) together, each computed once: the
    /// state-independent part of one integration stage. h, the arms' momentum s × ṡ summed,
    /// is −[Saa + Sab c15 + Sac c1] θ̇1 − [Sbb + Sab c15 + Sbc c5] θ̇5.
    #[inline(always)]
    pub fn stage_terms(&self, j: &Joints) -> (f64, f64, f64, f64) {
        // Written as a + b·cos θ1 + c·sin θ1 with a, b, c of θ5 alone (cos(θ1 − θ5) =
        // cos θ1 cos θ5 + sin θ1 sin θ5): the rear arm moves on a plan, so a, b, c are ready
        // before θ1 is, and θ1 (which the controller moves) is a few multiply-adds from J.
        let sab_c = self.sab * j.cos5;
        let sab_s = self.sab * j.sin5;
        let sbc_c = self.sbc * j.cos5;
        let forearm_cos = sab_c + self.sac;
        // J = J_fixed + 2·(Sab c15 + Sac c1 + Sbc c5).
        let inertia = 2.0f64.mul_add(
            sab_s.mul_add(j.sin1, forearm_cos.mul_add(j.cos1, sbc_c)),
            self.inertia_fixed,
        );
        let (forearm, rear) = self.momentum_factors(j);
        let arm_momentum = (-forearm).mul_add(j.forearm.rate, -(rear * j.rear.rate));
        let (sx, sy) = self.first_moments(j);
        (inertia, arm_momentum, sx, sy)
    }

    /// h's factors of θ̇1 and θ̇5, Saa + Sab c15 + Sac c1 (+ the forearm's own inertia) and
    /// Sbb + Sab c15 + Sbc c5 (+ the rear arm's), written as a + b·cos θ1 + c·sin θ1 like J
    /// (see [`SwingCoefficients::stage_terms`]); h and dh/dt both take them from here.
    #[inline(always)]
    fn momentum_factors(&self, j: &Joints) -> (f64, f64) {
        let sab_c = self.sab * j.cos5;
        let sab_s = self.sab * j.sin5;
        let forearm = sab_s.mul_add(j.sin1, (sab_c + self.sac).mul_add(j.cos1, self.forearm_own));
        let rear = sab_s.mul_add(
            j.sin1,
            sab_c.mul_add(j.cos1, self.rear_own + self.sbc * j.cos5),
        );
        (forearm, rear)
    }

    /// Swing inertia J(θ) (kg·m²).
    #[inline]
    pub fn inertia(&self, j: &Joints) -> f64 {
        self.stage_terms(j).0
    }

    /// J, h and the gravity torque at body tilt φ given as (sin φ, cos φ).
    #[inline]
    pub fn terms(&self, j: &Joints, sin_tilt: f64, cos_tilt: f64) -> SwingTerms {
        let (inertia, arm_momentum, sx, sy) = self.stage_terms(j);
        SwingTerms {
            inertia,
            arm_momentum,
            gravity_torque: self.gravity_of(sx, sy, sin_tilt, cos_tilt),
        }
    }

    /// Σ m s (kg·m) in the shape frame.
    #[inline(always)]
    pub fn first_moments(&self, j: &Joints) -> (f64, f64) {
        (
            self.sa.mul_add(j.sin1, self.sb * j.sin5),
            self.sa.mul_add(j.cos1, self.sb.mul_add(j.cos5, self.sc)),
        )
    }

    /// Gravity torque (N·m) at tilt (sin φ, cos φ).
    #[inline]
    pub fn gravity_torque(&self, j: &Joints, sin_tilt: f64, cos_tilt: f64) -> f64 {
        let (sx, sy) = self.first_moments(j);
        self.gravity_of(sx, sy, sin_tilt, cos_tilt)
    }

    /// Gravity torque (N·m) of the first moments (`sx`, `sy`) at tilt (sin φ, cos φ): the
    /// one formula every path uses, so that they agree to the bit.
    #[inline(always)]
    pub fn gravity_of(&self, sx: f64, sy: f64, sin_tilt: f64, cos_tilt: f64) -> f64 {
        -self.gravity * cos_tilt.mul_add(sx, -(sin_tilt * sy))
    }

    /// Gravitational potential energy (J), zero at the line: g·Σ m y.
    pub fn potential_energy(&self, j: &Joints, sin_tilt: f64, cos_tilt: f64) -> f64 {
        let (sx, sy) = self.first_moments(j);
        self.gravity * (sin_tilt * sx + cos_tilt * sy)
    }

    /// dJ/dt (kg·m²/s).
    #[inline(always)]
    pub fn inertia_rate(&self, j: &Joints) -> f64 {
        let (_, s15) = Self::diff(j);
        let (w1, w5) = (j.forearm.rate, j.rear.rate);
        -2.0 * (self.sab * s15).mul_add(
            w1 - w5,
            (self.sac * j.sin1).mul_add(w1, self.sbc * j.sin5 * w5),
        )
    }

    /// dh/dt (kg·m²/s²), exact for the given joint accelerations.
    #[inline(always)]
    pub fn arm_momentum_rate(&self, j: &Joints) -> f64 {
        let (_, s15) = Self::diff(j);
        let (w1, w5) = (j.forearm.rate, j.rear.rate);
        let (forearm, rear) = self.momentum_factors(j);
        let coriolis = (self.sab * s15 * (w1 - w5)).mul_add(
            w1 + w5,
            (self.sac * j.sin1 * w1).mul_add(w1, self.sbc * j.sin5 * w5 * w5),
        );
        (-forearm).mul_add(j.forearm.accel, (-rear).mul_add(j.rear.accel, coriolis))
    }

    /// Rate of the forearm-frame momentum h_f = h + J·θ̇1: the torque needed to keep the
    /// forearm still (ψ̇ = 0) is this minus the external torques.
    #[inline(always)]
    pub fn forearm_frame_momentum_rate(&self, j: &Joints, inertia: f64) -> f64 {
        self.inertia_rate(j).mul_add(
            j.forearm.rate,
            inertia.mul_add(j.forearm.accel, self.arm_momentum_rate(j)),
        )
    }

    /// Box centre in the shape frame (m).
    #[inline]
    pub fn box_shape(&self, j: &Joints) -> (f64, f64) {
        self.box_shape_from(j.sin1, j.cos1)
    }

    /// Box centre in the shape frame (m) from sin θ1, cos θ1.
    #[inline(always)]
    pub fn box_shape_from(&self, sin1: f64, cos1: f64) -> (f64, f64) {
        (
            -self.forearm_length * sin1,
            (-self.forearm_length).mul_add(cos1, -self.box_drop),
        )
    }

    /// Body offset δ (m) = −x of the box centre at tilt (sin φ, cos φ).
    #[inline(always)]
    pub fn body_offset(&self, j: &Joints, sin_tilt: f64, cos_tilt: f64) -> f64 {
        let (x, y) = self.box_shape(j);
        Self::offset_of(x, y, sin_tilt, cos_tilt)
    }

    /// δ (m) of the box centre (`x`, `y`) in the shape frame at tilt (sin φ, cos φ).
    #[inline(always)]
    pub fn offset_of(x: f64, y: f64, sin_tilt: f64, cos_tilt: f64) -> f64 {
        sin_tilt.mul_add(y, -(cos_tilt * x))
    }

    /// l8 = |OB| (m), the line-to-box-centre distance (paper Eq. 6).
    #[inline(always)]
    pub fn line_to_box(&self, sin1: f64, cos1: f64) -> f64 {
        let (x, y) = self.box_shape_from(sin1, cos1);
        x.mul_add(x, y * y).sqrt()
    }

    /// Torque (N·m) of a horizontal force `force` (N, positive towards +δ, i.e. −x) acting at
    /// the point `height_above_box` (m) above the box centre along the box's up axis.
    #[inline]
    pub fn wind_torque(
        &self,
        j: &Joints,
        sin_tilt: f64,
        cos_tilt: f64,
        force: f64,
        height_above_box: f64,
    ) -> f64 {
        let (x, y) = self.box_shape(j);
        Self::wind_of(x, y + height_above_box, sin_tilt, cos_tilt, force)
    }

    /// Torque (N·m) of the horizontal force (−F, 0) at the shape-frame point (`x`, `y`)
    /// at tilt (sin φ, cos φ): the world point's height times F.
    #[inline(always)]
    pub fn wind_of(x: f64, y: f64, sin_tilt: f64, cos_tilt: f64, force: f64) -> f64 {
        sin_tilt.mul_add(x, cos_tilt * y) * force
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use antisway_model::{JointMotion, Pose};

    fn robot() -> Robot {
        let mut r = Robot::paper();
        r.box_inertia = 0.2;
        r.forearm_inertia = 0.38;
        r.rear_arm_inertia = 0.47;
        r.forearm_wheel_mass = 0.7;
        r
    }

    #[test]
    fn coefficients_reproduce_the_model_functions() {
        let r = robot();
        let c = SwingCoefficients::new(&r);
        for &(t1, t5, w1, w5, a1, a5, phi) in &[
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            (0.1, 0.3, 0.2, -0.4, 1.0, -2.0, 0.05),
            (-0.4, 0.9, -0.7, 0.3, -0.3, 0.8, -0.2),
        ] {
            let jm = JointMotion {
                forearm_pitch: t1,
                rear_pitch: t5,
                forearm_rate: w1,
                rear_rate: w5,
                forearm_accel: a1,
                rear_accel: a5,
            };
            let j = Joints::new(
                JointState {
                    angle: t1,
                    rate: w1,
                    accel: a1,
                },
                JointState {
                    angle: t5,
                    rate: w5,
                    accel: a5,
                },
            );
            let pose = Pose {
                forearm_pitch: t1,
                rear_pitch: t5,
                body_tilt: phi,
            };
            let (s, co) = phi.sin_cos();
            let terms = c.terms(&j, s, co);
            assert!((terms.inertia - r.swing_inertia(&jm)).abs() < 1e-12);
            assert!((terms.arm_momentum - r.arm_momentum(&jm)).abs() < 1e-12);
            assert!((terms.gravity_torque - r.gravity_torque(&pose)).abs() < 1e-11);
            assert!((c.arm_momentum_rate(&j) - r.arm_momentum_rate(&jm)).abs() < 1e-11);
            assert!((c.inertia_rate(&j) - r.swing_inertia_rate(&jm)).abs() < 1e-12);
            assert!((c.body_offset(&j, s, co) - r.body_offset(&pose)).abs() < 1e-14);
            let lever = 0.3;
            let wm = r.wind_torque(&pose, 10.0, -lever);
            assert!((c.wind_torque(&j, s, co, 10.0, lever) - wm).abs() < 1e-12);
        }
    }
}

/// How far (rad) from its anchor an angle's sin/cos is taken by the series; beyond, the
/// anchor is reset from libm (every 5 mrad of motion).
const ANCHOR_REACH: f64 = 0.005;

/// sin and cos near an angle whose sin and cos are known: for the RK4 stages the angles
/// move by a small Δ within a step, and sin(x0 + Δ), cos(x0 + Δ) from the addition
/// theorem with Taylor series of Δ (error below 2e-20 for |Δ| < 0.005) cost a few
/// multiplications instead of a libm call. Larger Δ falls back to libm.

#[derive(Clone, Copy, Debug)]
pub struct Anchor {
    x0: f64,
    s0: f64,
    c0: f64,
}

impl Anchor {
    #[inline]
    pub fn new(x0: f64) -> Self {
        let (s0, c0) = sincos(x0);
        Anchor { x0, s0, c0 }
    }

    #[inline]
    pub fn known(x0: f64, s0: f64, c0: f64) -> Self {
        Anchor { x0, s0, c0 }
    }

    /// The anchor itself if `x` is near it, else a fresh exact anchor at `x` (stored).
    /// Anchors are only ever set from libm values, so errors do not accumulate.
    #[inline(always)]
    pub fn near_or_new(a: &mut Anchor, x: f64) -> Anchor {
        if (x - a.x0).abs() >= ANCHOR_REACH {
            // (Once per 5 mrad of motion.)
            crate::rare();
            *a = Anchor::new(x);
        }
        *a
    }

    /// `near_or_new(a, x).at(x)` with one reach test: a fresh anchor at `x` gives its own
    /// sin and cos (what `at` returns for Δ = 0), a kept one `at(x)` past its reach test
    /// (passed already). The same values and the same anchor stored.
    #[inline(always)]
    pub fn near_at(a: &mut Anchor, x: f64) -> (f64, f64) {
        let d = x - a.x0;
        if d.abs() >= ANCHOR_REACH {
            crate::rare();
            *a = Anchor::new(x);
            // (x − x = 0 for a finite x; for ±∞ `at` would give NaN from the series, here
            // sincos(±∞) = NaN.)
            return (a.s0, a.c0);
        }
        a.series(d)
    }

    /// The angle the anchor is set at (rad).
    #[inline(always)]
    pub fn origin(&self) -> f64 {
        self.x0
    }

    #[inline(always)]
    pub fn at(&self, x: f64) -> (f64, f64) {
        let d = x - self.x0;
        if d.abs() >= ANCHOR_REACH {
            return sincos(x);
        }
        self.series(d)
    }

    /// sin, cos at x0 + `d` for |d| < the reach (`d` = 0: the anchor's own).
    #[inline(always)]
    fn series(&self, d: f64) -> (f64, f64) {
        if d == 0.0 {
            return (self.s0, self.c0);
        }
        let d2 = d * d;
        // sin Δ to Δ⁵, cos Δ to Δ⁶: the next terms, Δ⁷/7! and Δ⁸/8!, are below 2e-20 at
        // |Δ| = 0.005 (ulp(1) = 2.2e-16). Multiplications by the reciprocals, not divisions:
        // this is the hot path of every step.
        const S3: f64 = 1.0 / 6.0;
        const S5: f64 = 1.0 / 20.0;
        const C4: f64 = 1.0 / 12.0;
        const C6: f64 = 1.0 / 30.0;
        let sd = (-d2 * S3).mul_add((-d2).mul_add(S5, 1.0), 1.0) * d;
        let cd = (-0.5 * d2).mul_add((-d2 * C4).mul_add((-d2).mul_add(C6, 1.0), 1.0), 1.0);
        (
            self.s0.mul_add(cd, self.c0 * sd),
            self.c0.mul_add(cd, -(self.s0 * sd)),
        )
    }
}

impl Joints {
    /// Like [`Joints::new`] with the trigonometry taken from anchors near the angles.
    #[inline]
    pub fn near(forearm: JointState, rear: JointState, a1: &Anchor, a5: &Anchor) -> Self {
        let (sin1, cos1) = a1.at(forearm.angle);
        let (sin5, cos5) = a5.at(rear.angle);
        Joints {
            forearm,
            rear,
            sin1,
            cos1,
            sin5,
            cos5,
        }
    }
}

#[cfg(test)]
mod anchor_tests {
    use super::*;

    #[test]
    fn anchor_matches_libm() {
        for &x0 in &[0.0, 0.3, -1.2, 2.9] {
            let a = Anchor::new(x0);
            for &d in &[0.0, 1e-9, -3e-5, 1e-3, -0.00499, 0.0199, 0.05] {
                let (s, c) = a.at(x0 + d);
                let (se, ce) = (x0 + d).sin_cos();
                assert!((s - se).abs() < 4e-16 && (c - ce).abs() < 4e-16, "{x0} {d}");
            }
        }
    }
}
