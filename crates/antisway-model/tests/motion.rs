//! Eq. 3–5: exact world-frame velocities and accelerations, and the line force.
use antisway_model::{JointMotion, Pose, Robot, TiltMotion, Vec2};

fn state(t: f64) -> (JointMotion, TiltMotion) {
    (
        JointMotion {
            forearm_pitch: 0.3 * t.sin(),
            rear_pitch: 0.5 * (0.7 * t).sin(),
            forearm_rate: 0.3 * t.cos(),
            rear_rate: 0.35 * (0.7 * t).cos(),
            forearm_accel: -0.3 * t.sin(),
            rear_accel: -0.245 * (0.7 * t).sin(),
        },
        TiltMotion {
            body_tilt: 0.2 * (1.3 * t).cos(),
            tilt_rate: -0.26 * (1.3 * t).sin(),
            tilt_accel: -0.338 * (1.3 * t).cos(),
        },
    )
}

#[test]
fn velocities_and_accelerations_are_the_derivatives_of_the_positions() {
    let r = Robot::paper();
    let com = |t: f64| {
        let (j, tm) = state(t);
        r.centre_of_mass_motion(&j, &tm)
    };
    let (t, h) = (0.9, 1e-5);
    let [_, v, a] = com(t);
    let [p_plus, v_plus, _] = com(t + h);
    let [p_minus, v_minus, _] = com(t - h);
    let dv = Vec2::new(
        (p_plus.x - p_minus.x) / (2.0 * h),
        (p_plus.y - p_minus.y) / (2.0 * h),
    );
    let da = Vec2::new(
        (v_plus.x - v_minus.x) / (2.0 * h),
        (v_plus.y - v_minus.y) / (2.0 * h),
    );
    assert!(
        (dv.x - v.x).abs() < 1e-9 && (dv.y - v.y).abs() < 1e-9,
        "{dv:?} vs {v:?}"
    );
    assert!(
        (da.x - a.x).abs() < 1e-9 && (da.y - a.y).abs() < 1e-9,
        "{da:?} vs {a:?}"
    );
    // Positions agree with Eq. 1–2 (kinematics::centre_of_mass).
    let (j, tm) = state(t);
    let p = r.centre_of_mass(&Pose {
        forearm_pitch: j.forearm_pitch,
        rear_pitch: j.rear_pitch,
        body_tilt: tm.body_tilt,
    });
    assert!((p.x - com(t)[0].x).abs() < 1e-15);
}

#[test]
fn at_rest_the_line_carries_the_weight_and_the_wind() {
    let r = Robot::paper();
    let j = JointMotion::default();
    let f = r.line_force(&j, &TiltMotion::default(), 10.0);
    assert!((f.y - r.total_mass() * r.gravity).abs() < 1e-12);
    assert!((f.x - 10.0).abs() < 1e-12);
}
