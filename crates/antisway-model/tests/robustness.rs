//! Any robot that passes validation gets answers or errors from the statics, never panics or
//! NaN; any text gets a robot or an error from the file parser.
use antisway_model::{Loads, Robot, StaticsError};
use proptest::prelude::*;

prop_compose! {
    fn valid_robot()(
        l1 in 0.02..0.5f64, l6 in 0.1..1.0f64, l7_frac in 0.05..1.0f64,
        l3 in 0.05..0.8f64, l5 in 0.05..1.0f64, r in 0.002..0.03f64,
        m1 in 1.0..30.0f64, m2 in 1.0..20.0f64, m3 in 1.0..20.0f64, m5 in 0.2..5.0f64,
        lim1 in 0.2..1.5f64, lim5 in 0.2..1.5f64,
    ) -> Robot {
        let mut robot = Robot::paper();
        robot.box_arm_length = l1;
        robot.forearm_length = l6;
        robot.forearm_centroid_from_line = l7_frac * l6;
        robot.rear_arm_centroid = l3;
        robot.rear_wheel_distance = l5;
        robot.line_radius = r;
        robot.box_mass = m1;
        robot.forearm_mass = m2;
        robot.rear_arm_mass = m3;
        robot.rear_wheel_mass = m5;
        robot.forearm_pitch_min = -lim1;
        robot.forearm_pitch_max = lim1;
        robot.rear_pitch_min = -lim5;
        robot.rear_pitch_max = lim5;
        robot
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, rng_seed: proptest::test_runner::RngSeed::Fixed(33), ..ProptestConfig::default() })]

    #[test]
    fn statics_of_any_valid_robot_are_finite_or_errors(
        robot in valid_robot(), a in 0.0..1.0f64, b in 0.0..1.0f64,
        f in -20.0..20.0f64, m in -3.0..3.0f64, guess in -1.0..1.0f64,
    ) {
        prop_assume!(robot.validate().is_ok());
        let t1 = robot.forearm_pitch_min + a * (robot.forearm_pitch_max - robot.forearm_pitch_min);
        let t5 = robot.rear_pitch_min + b * (robot.rear_pitch_max - robot.rear_pitch_min);
        let loads = Loads { wind_force: f, friction_torque: m, ..Loads::NONE };
        match robot.static_equilibrium(t1, t5, loads) {
            Ok(e) => {
                prop_assert!(e.body_offset.is_finite() && e.torques.residual.abs() < 1e-9);
                prop_assert!(e.tilt_stiffness > 0.0);
            }
            Err(StaticsError::NoEquilibrium { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected {other}"),
        }
        let windless = robot.static_equilibrium(t1, t5, Loads::NONE).unwrap();
        prop_assert!(robot.centre_of_mass(&windless.pose).x.abs() < 1e-12);
        match robot.zero_offset_solution(t5, loads, guess) {
            Ok(s) => {
                prop_assert!(s.forearm_pitch >= robot.forearm_pitch_min && s.forearm_pitch <= robot.forearm_pitch_max);
                let e = robot.static_equilibrium(s.forearm_pitch, t5, loads).unwrap();
                prop_assert!(e.body_offset.abs() < 1e-10, "δ = {}", e.body_offset);
                prop_assert!(s.d_forearm_d_rear.is_finite());
            }
            Err(StaticsError::ZeroOffsetOutOfReach { .. } | StaticsError::Unstable { .. }) => {}
            Err(other) => prop_assert!(false, "unexpected {other}"),
        }
    }

    #[test]
    fn the_file_parser_never_panics(text in "[a-z_ =.0-9\n\\[\\]\"#-]{0,200}") {
        let _ = Robot::from_toml_str(&text);
    }
}
