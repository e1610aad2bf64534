//! The robot seen from its other arm, for the second half of a crossing (paper Fig. 2:
//! "the forearm performs the same operation as the rear arm").
//!
//! The model's equations hang the robot from the *forearm's* wheel. While the forearm
//! crosses, the robot hangs from the *rear* arm's wheel instead. Rather than a second set
//! of equations, the robot is described again with the arms' roles swapped: the model's
//! "forearm" (the gripping arm, origin O at its wheel) is the physical rear arm, and its
//! "rear arm" (the arm that follows the plan) is the physical forearm.
//!
//! No reflection of the x axis is needed: both pitch joints are measured the same way
//! (at A, from the box's up axis, clockwise positive), so swapping θ1 ↔ θ5 and moving the
//! origin to the other wheel describes the same rigid robot with the same x axis. The
//! conventions then hold unchanged in the swapped description: a positive pitch of the
//! moving arm leans it to +x, δ = −x of the box centre from the gripping wheel, the wind
//! is positive towards −x, torques are counter-clockwise positive.
//!
//! Two descriptions are given:
//! - [`Robot::mirrored`]: exactly the same robot in the same telescopic state, described
//!   from the rear wheel G. Every body's position relative to G is the same as in the
//!   original description (tests), so it is a pure change of description.
//! - [`Robot::for_forearm_crossing`]: the robot *after* the arms exchange roles. The
//!   telescopic joints (outside the cross-section model) set each arm's length: the
//!   gripping arm's wheel is on the line (A→line = l6), the lifted arm's wheel is raised
//!   (A→wheel = l5). With the symmetric structure the paper states, the gripping-state
//!   geometry (l6, l7) and the lifted-state geometry (l3, l5) belong to the *roles*, while
//!   masses and link inertias stay with their physical arm.

use crate::kinematics::Pose;
use crate::Robot;

impl Pose {
    /// The same configuration in the swapped description: θ1 ↔ θ5, the tilt unchanged
    /// (the rigid rotation about the line is the same rotation).
    pub fn mirrored(&self) -> Pose {
        Pose {
            forearm_pitch: self.rear_pitch,
            rear_pitch: self.forearm_pitch,
            body_tilt: self.body_tilt,
        }
    }
}

impl Robot {
    /// Exactly this robot, described from the rear arm's wheel G: the model's "forearm"
    /// becomes the physical rear arm (A→G = l5, its centroid l5 − l3 from G, mass m3,
    /// wheel m5, its inertia and θ5's limits) and the model's "rear arm" the physical
    /// forearm (centroid l6 − l7 from A, wheel at l6, mass m2, wheel m4, θ1's limits). The
    /// box and everything else are unchanged. Use it with [`Pose::mirrored`]; positions
    /// come out relative to G instead of the forearm's wheel.
    ///
    /// Needs l3 ≤ l5 (the rear arm's centroid on the arm) to be a valid robot.
    pub fn mirrored(&self) -> Robot {
        Robot {
            forearm_length: self.rear_wheel_distance,
            forearm_centroid_from_line: self.rear_wheel_distance - self.rear_arm_centroid,
            rear_arm_centroid: self.forearm_centroid_from_joint(),
            rear_wheel_distance: self.forearm_length,
            ..self.arms_swapped()
        }
    }

    /// The robot while the forearm crosses (the second half of Fig. 2), described from
    /// the gripping rear arm: the arms exchange roles and their telescopic states. The
    /// gripping arm's geometry stays l6, l7 (its wheel on the line) and the lifted arm's
    /// stays l3, l5, because the telescopic joints set them; masses, wheel masses, link
    /// inertias and joint limits move with their physical arm (m2 ↔ m3, m4 ↔ m5).
    ///
    /// This is an assumption — the paper only says the structure is symmetric — and it
    /// makes the switch pose-preserving: with both arms aligned (θ1 = θ5) both wheels are
    /// on the line and the box is at the same place in both descriptions. Applying it
    /// twice gives the original robot back. A robot whose forearm wheel mass m4 is 0 (it
    /// drops out of the first half, so the paper's Table 1 omits it) crosses with a
    /// massless forearm wheel: give m4 for a symmetric robot.
    pub fn for_forearm_crossing(&self) -> Robot {
        self.arms_swapped()
    }

    /// Masses, inertias and limits of the two arms exchanged; geometry kept.
    fn arms_swapped(&self) -> Robot {
        Robot {
            forearm_mass: self.rear_arm_mass,
            rear_arm_mass: self.forearm_mass,
            forearm_wheel_mass: self.rear_wheel_mass,
            rear_wheel_mass: self.forearm_wheel_mass,
            forearm_inertia: self.rear_arm_inertia,
            rear_arm_inertia: self.forearm_inertia,
            forearm_pitch_min: self.rear_pitch_min,
            forearm_pitch_max: self.rear_pitch_max,
            rear_pitch_min: self.forearm_pitch_min,
            rear_pitch_max: self.forearm_pitch_max,
            ..self.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{Centroids, Vec2};
    use crate::Loads;

    fn sub(a: Vec2, b: Vec2) -> Vec2 {
        Vec2::new(a.x - b.x, a.y - b.y)
    }

    fn close(a: Vec2, b: Vec2, what: &str) {
        assert!(
            (a.x - b.x).abs() < 1e-14 && (a.y - b.y).abs() < 1e-14,
            "{what}: {a:?} vs {b:?}"
        );
    }

    fn poses() -> impl Iterator<Item = Pose> {
        // A deterministic spread of poses over the joints' travel and ±0.4 rad of tilt.
        (0..60).map(|i| {
            let f = i as f64;
            Pose {
                forearm_pitch: 0.9 * libm::sin(1.3 * f),
                rear_pitch: 0.9 * libm::sin(0.7 * f + 0.4),
                body_tilt: 0.4 * libm::sin(2.1 * f + 1.0),
            }
        })
    }

    fn robot() -> Robot {
        Robot {
            forearm_wheel_mass: 1.7,
            box_inertia: 0.2,
            forearm_inertia: 0.38,
            rear_arm_inertia: 0.47,
            rear_pitch_min: -0.9,
            ..Robot::paper()
        }
    }

    #[test]
    fn mirrored_robot_puts_every_body_where_the_original_does() {
        let r = robot();
        let m = r.mirrored();
        for p in poses() {
            let c: Centroids = r.centroids(&p);
            let g = c.rear_wheel;
            let cm = m.centroids(&p.mirrored());
            close(sub(c.control_box, g), cm.control_box, "box");
            close(sub(c.arm_joint, g), cm.arm_joint, "arm joint");
            close(sub(c.rear_arm, g), cm.forearm, "rear arm");
            close(sub(c.forearm, g), cm.rear_arm, "forearm");
            close(sub(c.forearm_wheel, g), cm.rear_wheel, "forearm wheel");
            assert!(cm.forearm_wheel.x == 0.0 && cm.forearm_wheel.y == 0.0);
            // The whole robot's centre of mass, an independent sum over the masses.
            let (com, comm) = (r.centre_of_mass(&p), m.centre_of_mass(&p.mirrored()));
            close(sub(com, g), comm, "centre of mass");
            // Gravity torque about G: −g·Σ mᵢ (xᵢ − x_G).
            let about_g = r.gravity_torque(&p) + r.gravity * r.total_mass() * g.x;
            assert!((about_g - m.gravity_torque(&p.mirrored())).abs() < 1e-11);
        }
    }

    #[test]
    fn mirrored_swing_inertia_is_the_inertia_about_the_rear_wheel() {
        // Parallel-axis theorem: J_G = J_O − 2 M c·g + M |g|², with c the centre of mass.
        let r = robot();
        let m = r.mirrored();
        for p in poses() {
            let j = crate::JointMotion {
                forearm_pitch: p.forearm_pitch,
                rear_pitch: p.rear_pitch,
                ..Default::default()
            };
            let jm = crate::JointMotion {
                forearm_pitch: p.rear_pitch,
                rear_pitch: p.forearm_pitch,
                ..Default::default()
            };
            let z = Pose {
                body_tilt: 0.0,
                ..p
            };
            let (c, g) = (r.centre_of_mass(&z), r.centroids(&z).rear_wheel);
            let mass = r.total_mass();
            let j_g = r.swing_inertia(&j) - 2.0 * mass * c.dot(g) + mass * g.dot(g);
            assert!((j_g - m.swing_inertia(&jm)).abs() < 1e-12);
        }
    }

    #[test]
    fn mirrored_static_equilibrium_is_the_original_rest_pose_about_the_rear_wheel() {
        // Without friction, hanging from G the robot rests with its centre of mass straight
        // below G; the mirrored robot's static solution must say the same.
        let r = robot();
        let m = r.mirrored();
        for (th1, th5) in [(0.0, 0.0), (0.1, 0.3), (-0.2, 0.15), (0.35, -0.1)] {
            let eq = m.static_equilibrium(th5, th1, Loads::NONE).unwrap();
            let p = eq.pose.mirrored();
            let c = r.centroids(&p);
            let com = sub(r.centre_of_mass(&p), c.rear_wheel);
            assert!(com.x.abs() < 1e-12 && com.y < 0.0, "{com:?}");
            assert!((eq.body_offset + (c.control_box.x - c.rear_wheel.x)).abs() < 1e-13);
        }
    }

    #[test]
    fn mirroring_twice_is_the_original() {
        let r = robot();
        let back = r.mirrored().mirrored();
        for (a, b) in [
            (back.forearm_length, r.forearm_length),
            (
                back.forearm_centroid_from_line,
                r.forearm_centroid_from_line,
            ),
            (back.rear_arm_centroid, r.rear_arm_centroid),
            (back.rear_wheel_distance, r.rear_wheel_distance),
        ] {
            assert!((a - b).abs() < 1e-15);
        }
        let exact = Robot {
            forearm_length: r.forearm_length,
            forearm_centroid_from_line: r.forearm_centroid_from_line,
            rear_arm_centroid: r.rear_arm_centroid,
            rear_wheel_distance: r.rear_wheel_distance,
            ..back
        };
        assert_eq!(exact, r);
        assert_eq!(r.for_forearm_crossing().for_forearm_crossing(), r);
    }

    #[test]
    fn forearm_crossing_robot_is_the_mirror_of_a_robot_without_telescopes() {
        // With equal arm lengths and centroids (no telescopic lift), exchanging roles is
        // exactly the change of description.
        let r = Robot {
            rear_wheel_distance: 0.61,
            rear_arm_centroid: 0.32,
            ..robot()
        };
        let (a, b) = (r.for_forearm_crossing(), r.mirrored());
        assert!((a.forearm_centroid_from_line - b.forearm_centroid_from_line).abs() < 1e-15);
        assert_eq!(
            Robot {
                forearm_centroid_from_line: a.forearm_centroid_from_line,
                ..b
            },
            a
        );
        // And the paper's robot is not such a robot: its rear arm is lifted by l5 − l6.
        let p = Robot::paper();
        assert!(p.for_forearm_crossing().forearm_length != p.mirrored().forearm_length);
    }

    #[test]
    fn at_an_aligned_pose_the_box_is_where_it_was_before_the_exchange() {
        // Both arms at the same pitch: both wheels could sit on the line, and the box (hung
        // from A, which the gripping arm places) is at the same place in both descriptions.
        let r = robot();
        let x = r.for_forearm_crossing();
        for p in poses() {
            let aligned = Pose {
                rear_pitch: p.forearm_pitch,
                ..p
            };
            let (a, b) = (r.centroids(&aligned), x.centroids(&aligned.mirrored()));
            close(a.control_box, b.control_box, "box");
            close(a.arm_joint, b.arm_joint, "arm joint");
            assert!((r.body_offset(&aligned) - x.body_offset(&aligned.mirrored())).abs() < 1e-15);
        }
    }
}
