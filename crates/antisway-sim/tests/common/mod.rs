//! Helpers shared by the simulator's integration tests.

// Each test binary compiles this module and uses only a part of it.
#![allow(dead_code)]

use antisway_control::config::{build_for_robot, BuildError, ControllerKind};
use antisway_control::{Controller, ControllerConfig};
use antisway_model::{Pose, Robot};
use antisway_sim::Model;

/// The `kind` of controller with its default settings (for `Pid`, the paper's gains), built
/// for `model`'s robot, joint limits and control period: the fuzzy rules built in, the wind
/// acting at the box centre (lever 0).
pub fn controller(
    kind: ControllerKind,
    model: &Model,
) -> Result<Box<dyn Controller + Send>, BuildError> {
    build_for_robot(
        &ControllerConfig::of_kind(kind),
        model.joint_limits(),
        model.control_period,
        &model.robot,
        0.0,
        None,
    )
}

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
