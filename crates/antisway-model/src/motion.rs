//! World-frame motion of the centroids (paper Eq. 1–4) and the force the line exerts on
//! the robot (Eq. 5, corrected), for a given joint motion and body-tilt motion.
//!
//! With p = R(φ)·s (see [`crate::kinematics`]), exact differentiation gives
//! ṗ = R(φ)·(ṡ + φ̇·⊥s) and p̈ = R(φ)·(s̈ + 2φ̇·⊥ṡ + φ̈·⊥s − φ̇²·s), where ⊥(x, y) = (−y, x).

use crate::kinematics::{Centroids, JointMotion, Vec2};
use crate::Robot;

/// The body tilt's motion at one instant: φ (rad), φ̇ (rad/s), φ̈ (rad/s²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TiltMotion {
    pub body_tilt: f64,
    pub tilt_rate: f64,
    pub tilt_accel: f64,
}

fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

impl Robot {
    /// Centroid positions, velocities and accelerations relative to the line, world frame.
    pub fn centroid_motion(&self, joints: &JointMotion, tilt: &TiltMotion) -> [Centroids; 3] {
        let [s, v, a] = self.shape(joints);
        let (phi, w, al) = (tilt.body_tilt, tilt.tilt_rate, tilt.tilt_accel);
        let pos = s.map(|p| p.rotated(phi));
        let pick = |c: &Centroids, i: usize| match i {
            0 => c.arm_joint,
            1 => c.control_box,
            2 => c.forearm,
            3 => c.forearm_wheel,
            4 => c.rear_arm,
            _ => c.rear_wheel,
        };
        let build = |f: &dyn Fn(usize) -> Vec2| Centroids {
            arm_joint: f(0),
            control_box: f(1),
            forearm: f(2),
            forearm_wheel: f(3),
            rear_arm: f(4),
            rear_wheel: f(5),
        };
        let vel = build(&|i| pick(&v, i).add(perp(pick(&s, i)).scale(w)).rotated(phi));
        let acc = build(&|i| {
            let (si, vi, ai) = (pick(&s, i), pick(&v, i), pick(&a, i));
            ai.add(perp(vi).scale(2.0 * w))
                .add(perp(si).scale(al))
                .add(si.scale(-w * w))
                .rotated(phi)
        });
        [pos, vel, acc]
    }

    /// Centre of mass position, velocity and acceleration (paper Eq. 2–4), world frame.
    pub fn centre_of_mass_motion(&self, joints: &JointMotion, tilt: &TiltMotion) -> [Vec2; 3] {
        let m = self.total_mass();
        self.centroid_motion(joints, tilt).map(|c| {
            Vec2::new(
                self.weighted(&c, |_, p| p.x) / m,
                self.weighted(&c, |_, p| p.y) / m,
            )
        })
    }

    /// Force of the line on the robot (N), world frame (paper Eq. 5, corrected): Newton's
    /// law M·a_c = F_line + F_wind + M·g⃗ with the wind (−F_w, 0) on the box (tailwind
    /// positive) gives F_line = M·a_c + (F_w, M·g). The paper's F_y = Σ mᵢÿᵢ − Σ mᵢ g has
    /// the weight's sign flipped and omits the wind.
    pub fn line_force(&self, joints: &JointMotion, tilt: &TiltMotion, wind_force: f64) -> Vec2 {
        let m = self.total_mass();
        let [_, _, a] = self.centre_of_mass_motion(joints, tilt);
        Vec2::new(m * a.x + wind_force, m * a.y + m * self.gravity)
    }
}
