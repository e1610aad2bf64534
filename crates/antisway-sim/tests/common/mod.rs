//! Helpers shared by the simulator's integration tests.

use antisway_model::{Pose, Robot};

/// Frictionless static balance by bisection on the model crate's gravity torque (the
/// simulator's own torque code is not used): δ (m) at the tilt where the torque is zero.
pub fn static_offset(r: &Robot, gripping: f64, moving: f64) -> f64 {
    let tau = |phi: f64| {
        r.gravity_torque(&Pose {
            forearm_pitch: gripping,
            rear_pitch: moving,
            body_tilt: phi,
        })
    };
    let (mut a, mut b) = (-0.5, 0.5);
    assert!(tau(a) * tau(b) < 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if tau(m) * tau(a) > 0.0 {
            a = m
        } else {
            b = m
        }
    }
    r.body_offset(&Pose {
        forearm_pitch: gripping,
        rear_pitch: moving,
        body_tilt: 0.5 * (a + b),
    })
}
