//! Centroid kinematics (paper Eq. 1–4) and the swing's inertia and arm momentum.
//!
//! Every body position is the robot's *shape* s(θ1, θ5) — the positions at zero
//! body tilt — rotated rigidly about the line by the body tilt φ: p = R(φ)·s. That
//! split is what makes the swing dynamics simple: the swing inertia J(θ) and the
//! momentum the moving arms carry h(θ, θ̇) do not depend on φ, and the angular
//! momentum about the line is L = J·φ̇ + h. Velocities and accelerations are exact
//! derivatives of the joint motion (no finite differences).

use crate::math::{cos, sin};
use crate::Robot;

/// A point or vector in the cross-section plane (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }
    pub(crate) fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
    pub(crate) fn scale(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
    /// z-component of the cross product self × o.
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// Rotated counter-clockwise by `angle` (rad).
    pub fn rotated(self, angle: f64) -> Vec2 {
        let (s, c) = (sin(angle), cos(angle));
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
}

/// The robot's configuration in the cross-section plane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    /// θ1 (rad): forearm pitch joint.
    pub forearm_pitch: f64,
    /// θ5 (rad): rear-arm pitch joint.
    pub rear_pitch: f64,
    /// φ (rad): rigid rotation of the whole robot about the line, counter-clockwise.
    pub body_tilt: f64,
}

/// The driven joints' motion at one instant: angles (rad), rates (rad/s), accelerations (rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointMotion {
    pub forearm_pitch: f64,
    pub rear_pitch: f64,
    pub forearm_rate: f64,
    pub rear_rate: f64,
    pub forearm_accel: f64,
    pub rear_accel: f64,
}

/// Positions of the body centroids relative to the line O (paper Eq. 1), m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Centroids {
    /// A: where both arms meet the control box.
    pub arm_joint: Vec2,
    /// B: control box (m1).
    pub control_box: Vec2,
    /// C: forearm (m2).
    pub forearm: Vec2,
    /// E: forearm wheel (m4), on the line.
    pub forearm_wheel: Vec2,
    /// D: rear arm (m3).
    pub rear_arm: Vec2,
    /// G: rear-arm wheel (m5).
    pub rear_wheel: Vec2,
}

impl Centroids {
    /// The five massive bodies, in the order of [`Robot::masses`].
    pub(crate) fn bodies(&self) -> [Vec2; 5] {
        [
            self.control_box,
            self.forearm,
            self.forearm_wheel,
            self.rear_arm,
            self.rear_wheel,
        ]
    }

    pub(crate) fn map(self, f: impl Fn(Vec2) -> Vec2) -> Centroids {
        Centroids {
            arm_joint: f(self.arm_joint),
            control_box: f(self.control_box),
            forearm: f(self.forearm),
            forearm_wheel: f(self.forearm_wheel),
            rear_arm: f(self.rear_arm),
            rear_wheel: f(self.rear_wheel),
        }
    }
}

/// Unit vector of an arm at pitch `angle` from the box's up axis (clockwise), at zero tilt,
/// and its first derivative with respect to the angle.
fn arm_direction(angle: f64) -> (Vec2, Vec2) {
    let (s, c) = (sin(angle), cos(angle));
    (Vec2::new(s, c), Vec2::new(c, -s))
}

impl Robot {
    /// The shape: centroid positions at zero body tilt, with their time derivatives
    /// for the given joint motion (position, velocity, acceleration).
    pub fn shape(&self, j: &JointMotion) -> [Centroids; 3] {
        let (u1, du1) = arm_direction(j.forearm_pitch);
        let (u5, du5) = arm_direction(j.rear_pitch);
        // d/dt u = θ̇ u';  d²/dt² u = θ̈ u' − θ̇² u   (since u'' = −u)
        let v1 = du1.scale(j.forearm_rate);
        let v5 = du5.scale(j.rear_rate);
        let a1 = du1
            .scale(j.forearm_accel)
            .add(u1.scale(-j.forearm_rate * j.forearm_rate));
        let a5 = du5
            .scale(j.rear_accel)
            .add(u5.scale(-j.rear_rate * j.rear_rate));
        let l6 = self.forearm_length;
        let l7 = self.forearm_centroid_from_line;
        let (l1, l3, l5) = (
            self.box_arm_length,
            self.rear_arm_centroid,
            self.rear_wheel_distance,
        );
        // Bodies on the forearm scale u1 about O; the box hangs from A; the rear arm
        // leaves A along u5. The same linear map applies to position, velocity, acceleration.
        let build = |w1: Vec2, w5: Vec2, box_drop: f64| {
            let a = w1.scale(-l6);
            Centroids {
                arm_joint: a,
                control_box: a.add(Vec2::new(0.0, -box_drop)),
                forearm: w1.scale(-l7),
                forearm_wheel: Vec2::default(),
                rear_arm: a.add(w5.scale(l3)),
                rear_wheel: a.add(w5.scale(l5)),
            }
        };
        [build(u1, u5, l1), build(v1, v5, 0.0), build(a1, a5, 0.0)]
    }

    /// Centroid positions at a pose (paper Eq. 1), relative to the line.
    pub fn centroids(&self, pose: &Pose) -> Centroids {
        let j = JointMotion {
            forearm_pitch: pose.forearm_pitch,
            rear_pitch: pose.rear_pitch,
            ..Default::default()
        };
        self.shape(&j)[0].map(|p| p.rotated(pose.body_tilt))
    }

    /// The masses in the order of [`Centroids::weighted`].
    pub(crate) fn masses(&self) -> [f64; 5] {
        [
            self.box_mass,
            self.forearm_mass,
            self.forearm_wheel_mass,
            self.rear_arm_mass,
            self.rear_wheel_mass,
        ]
    }

    /// Mass-weighted sum Σ mᵢ·f(pᵢ) over the five bodies.
    pub(crate) fn weighted(&self, c: &Centroids, f: impl Fn(usize, Vec2) -> f64) -> f64 {
        let m = self.masses();
        let pts = c.bodies();
        (0..5).map(|i| m[i] * f(i, pts[i])).sum()
    }

    /// Mass-weighted sum Σ mᵢ·f(aᵢ, bᵢ) over the bodies of two centroid sets
    /// (positions with velocities or accelerations).
    fn weighted_pairs(&self, a: &Centroids, b: &Centroids, f: impl Fn(Vec2, Vec2) -> f64) -> f64 {
        let (m, a, b) = (self.masses(), a.bodies(), b.bodies());
        (0..5).map(|i| m[i] * f(a[i], b[i])).sum()
    }

    /// Whole-robot centre of mass relative to the line (paper Eq. 2), m.
    pub fn centre_of_mass(&self, pose: &Pose) -> Vec2 {
        let c = self.centroids(pose);
        let m = self.total_mass();
        Vec2::new(
            self.weighted(&c, |_, p| p.x) / m,
            self.weighted(&c, |_, p| p.y) / m,
        )
    }

    /// Body offset δ (m): −x of the control box centre.
    pub fn body_offset(&self, pose: &Pose) -> f64 {
        -self.centroids(pose).control_box.x
    }

    /// Gravity torque about the line (N·m, counter-clockwise positive): −g·Σ mᵢ xᵢ.
    pub fn gravity_torque(&self, pose: &Pose) -> f64 {
        let c = self.centroids(pose);
        -self.gravity * self.weighted(&c, |_, p| p.x)
    }

    /// Torque about the line (N·m, counter-clockwise positive) of a horizontal wind
    /// force on the control box, positive as a tailwind (pushing the box towards +δ),
    /// acting `lever_below_box` metres below (positive) or above the box centre.
    pub fn wind_torque(&self, pose: &Pose, wind_force: f64, lever_below_box: f64) -> f64 {
        let b = self.centroids(pose).control_box;
        // Force (−F, 0) at height y: torque = x·0 − y·(−F) = y·F.
        (b.y - lever_below_box * cos(pose.body_tilt)) * wind_force
    }

    /// Swing inertia J(θ) about the line (kg·m²): Σ mᵢ|sᵢ|² plus the links' own inertias.
    pub fn swing_inertia(&self, j: &JointMotion) -> f64 {
        let s = self.shape(j)[0];
        self.weighted(&s, |_, p| p.dot(p))
            + self.box_inertia
            + self.forearm_inertia
            + self.rear_arm_inertia
    }

    /// Angular momentum about the line carried by the arms' own motion, h(θ, θ̇) (kg·m²/s),
    /// so that the total is L = J·φ̇ + h. The forearm's absolute angle is φ − θ1 and the
    /// rear arm's φ − θ5, hence the link-inertia terms.
    pub fn arm_momentum(&self, j: &JointMotion) -> f64 {
        let [s, v, _] = self.shape(j);
        self.weighted_pairs(&s, &v, Vec2::cross)
            - self.forearm_inertia * j.forearm_rate
            - self.rear_arm_inertia * j.rear_rate
    }

    /// Time derivative of [`Robot::arm_momentum`] (kg·m²/s²): Σ mᵢ sᵢ × s̈ᵢ − I·θ̈ (exact).
    pub fn arm_momentum_rate(&self, j: &JointMotion) -> f64 {
        let [s, _, a] = self.shape(j);
        self.weighted_pairs(&s, &a, Vec2::cross)
            - self.forearm_inertia * j.forearm_accel
            - self.rear_arm_inertia * j.rear_accel
    }

    /// Rate of change of the swing inertia, dJ/dt = 2 Σ mᵢ sᵢ·ṡᵢ (kg·m²/s).
    pub fn swing_inertia_rate(&self, j: &JointMotion) -> f64 {
        let [s, v, _] = self.shape(j);
        2.0 * self.weighted_pairs(&s, &v, Vec2::dot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_pose_has_zero_offset_and_torque() {
        let r = Robot::paper();
        let p = Pose::default();
        assert!(r.body_offset(&p).abs() < 1e-15);
        assert!(r.gravity_torque(&p).abs() < 1e-12);
    }

    #[test]
    fn leaning_rear_arm_swings_the_box_to_positive_offset() {
        let r = Robot::paper();
        // θ5 > 0 puts the rear arm at +x: gravity turns the robot clockwise (negative torque),
        // which moves the box (below the line) towards −x, i.e. +δ.
        let p = Pose {
            rear_pitch: 0.2,
            ..Default::default()
        };
        assert!(r.gravity_torque(&p) < 0.0);
        let tilted = Pose {
            body_tilt: -0.01,
            ..p
        };
        assert!(r.body_offset(&tilted) > r.body_offset(&p));
    }

    #[test]
    fn arm_momentum_rate_matches_its_numerical_derivative() {
        // Exactness check of the analytic derivative along a smooth joint motion.
        let r = Robot::paper();
        let motion = |t: f64| JointMotion {
            forearm_pitch: 0.3 * sin(t),
            rear_pitch: 0.5 * sin(0.7 * t),
            forearm_rate: 0.3 * cos(t),
            rear_rate: 0.35 * cos(0.7 * t),
            forearm_accel: -0.3 * sin(t),
            rear_accel: -0.245 * sin(0.7 * t),
        };
        let (t, h) = (1.3, 1e-5);
        let numeric = (r.arm_momentum(&motion(t + h)) - r.arm_momentum(&motion(t - h))) / (2.0 * h);
        assert!((numeric - r.arm_momentum_rate(&motion(t))).abs() < 1e-8);
        let numeric_j =
            (r.swing_inertia(&motion(t + h)) - r.swing_inertia(&motion(t - h))) / (2.0 * h);
        assert!((numeric_j - r.swing_inertia_rate(&motion(t))).abs() < 1e-8);
    }
}
