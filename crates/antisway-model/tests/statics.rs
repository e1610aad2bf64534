//! The moment balance and its two solutions (issue 3's "must show" list).
use antisway_model::{Loads, Robot, StaticsError};
use proptest::prelude::*;

fn deg(x: f64) -> f64 {
    x.to_radians()
}

#[test]
fn symmetric_pose_rests_with_zero_offset() {
    let r = Robot::paper();
    let e = r.static_equilibrium(0.0, 0.0, Loads::NONE).unwrap();
    assert!(e.body_offset.abs() < 1e-15, "δ = {}", e.body_offset);
    assert!(e.pose.body_tilt.abs() < 1e-15);
    let s = r.zero_offset_solution(0.0, Loads::NONE, 0.3).unwrap();
    assert!(s.forearm_pitch.abs() < 1e-13, "θ1* = {}", s.forearm_pitch);
}

#[test]
fn leaning_rear_arm_and_tailwind_push_the_box_to_positive_offset() {
    let r = Robot::paper();
    let lean = r.static_equilibrium(0.0, deg(20.0), Loads::NONE).unwrap();
    assert!(lean.body_offset > 0.05);
    let tail = r.static_equilibrium(0.0, 0.0, Loads::wind(10.0)).unwrap();
    assert!(tail.body_offset > 0.0);
    let head = r.static_equilibrium(0.0, 0.0, Loads::wind(-10.0)).unwrap();
    assert!((tail.body_offset + head.body_offset).abs() < 1e-12);
    // Friction in the paper's sense (f_max·r, counter-clockwise) holds the lean back.
    let held = r
        .static_equilibrium(0.0, deg(20.0), Loads::friction(2.0))
        .unwrap();
    assert!(held.body_offset < lean.body_offset);
}

#[test]
fn eq7_terms_balance_at_rest() {
    let r = Robot::paper();
    let e = r
        .static_equilibrium(
            deg(-7.0),
            deg(33.0),
            Loads {
                wind_force: 8.0,
                friction_torque: -0.4,
                wind_lever: 0.05,
            },
        )
        .unwrap();
    let t = e.torques;
    let lhs = t.rear_arm_gravity + t.rear_wheel_gravity + t.wind;
    let rhs = t.friction + t.box_gravity + t.forearm_gravity;
    assert!((lhs - rhs).abs() < 1e-12, "{lhs} vs {rhs}");
    assert!(t.residual.abs() < 1e-12);
    assert!(e.tilt_stiffness > 0.0 && e.offset_stiffness > 0.0);
    // Eq. 6's l10, l11 are the x of D and G, l9 = −x_C, δ = −x_B.
    let c = r.centroids(&e.pose);
    assert!((e.geometry.rear_arm_lever - c.rear_arm.x).abs() < 1e-14);
    assert!((e.geometry.rear_wheel_lever - c.rear_wheel.x).abs() < 1e-14);
    assert!((e.geometry.forearm_lever + c.forearm.x).abs() < 1e-14);
    assert!((e.body_offset - r.body_offset(&e.pose)).abs() < 1e-14);
    assert!(
        (e.geometry.swing_angle - (e.body_offset / e.geometry.box_distance).asin()).abs() < 1e-14
    );
}

#[test]
fn signed_eq6_matches_the_paper_arccos_only_for_positive_forearm_pitch() {
    let r = Robot::paper();
    let (l1, l6) = (r.box_arm_length, r.forearm_length);
    let paper_gamma = |t1: f64| {
        let l8 = r.box_distance(t1);
        ((l1 * l1 + l8 * l8 - l6 * l6) / (2.0 * l1 * l8)).acos()
    };
    for t1 in [deg(5.0), deg(20.0), deg(45.0)] {
        assert!((r.box_line_angle(t1) - paper_gamma(t1)).abs() < 1e-12);
        // The wrong branch: at −θ1 the arccos gives +|γ|, the true angle is −|γ|.
        assert!((r.box_line_angle(-t1) + paper_gamma(-t1)).abs() < 1e-12);
        assert!(r.box_line_angle(-t1) < 0.0);
    }
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let r = Robot::paper();
    assert!(matches!(
        r.static_equilibrium(f64::NAN, 0.0, Loads::NONE),
        Err(StaticsError::NonFinite {
            quantity: "forearm_pitch",
            ..
        })
    ));
    assert!(matches!(
        r.static_equilibrium(deg(80.0), 0.0, Loads::NONE),
        Err(StaticsError::OutOfRange {
            quantity: "forearm_pitch",
            ..
        })
    ));
    // The message says which robot fields set the limits (the fix).
    let msg = r
        .static_equilibrium(0.0, deg(90.0), Loads::NONE)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("rear_pitch = 90.000°") && msg.contains("rear_pitch_max_deg"),
        "{msg}"
    );
    assert!(matches!(
        r.static_equilibrium(0.0, 0.0, Loads::friction(1e4)),
        Err(StaticsError::NoEquilibrium { .. })
    ));
    assert!(matches!(
        r.zero_offset_solution(deg(50.0), Loads::wind(1000.0), 0.0),
        Err(StaticsError::ZeroOffsetOutOfReach { .. })
    ));
    assert!(matches!(
        r.swing_geometry(0.0, 0.0, 2.0),
        Err(StaticsError::OffsetBeyondReach { .. })
    ));
    let msg = r
        .static_equilibrium(deg(80.0), 0.0, Loads::NONE)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("forearm_pitch") && msg.contains("80.000°"),
        "{msg}"
    );
    // A load that is not finite is named by its field.
    let nan = f64::NAN;
    for (loads, field) in [
        (Loads::wind(nan), "wind_force"),
        (Loads::friction(f64::INFINITY), "friction_torque"),
        (
            Loads {
                wind_lever: nan,
                ..Loads::NONE
            },
            "wind_lever",
        ),
    ] {
        for result in [
            loads.check(),
            r.static_equilibrium(0.0, 0.0, loads).map(|_| ()),
            r.solve_offset_implicit(0.0, 0.0, loads).map(|_| ()),
            r.zero_offset_solution(0.0, loads, 0.0).map(|_| ()),
        ] {
            let msg = result.unwrap_err().to_string();
            assert!(
                msg.starts_with(&format!("{field} must be a finite number")),
                "{msg}"
            );
        }
    }
    assert_eq!(Loads::default(), Loads::NONE);
}

#[test]
fn zero_offset_sensitivities_match_the_perturbed_solutions() {
    // Finite differences only here, to check the analytic implicit-function derivatives.
    let r = Robot::paper();
    let (t5, f, m) = (deg(25.0), 4.0, 0.3);
    let loads = |wind_force: f64, friction_torque: f64| Loads {
        wind_force,
        friction_torque,
        ..Loads::NONE
    };
    let s = r.zero_offset_solution(t5, loads(f, m), 0.0).unwrap();
    let sol = |t5: f64, f: f64, m: f64| {
        r.forearm_pitch_for_zero_offset(t5, loads(f, m), 0.0)
            .unwrap()
    };
    let h = 1e-6;
    let d5 = (sol(t5 + h, f, m) - sol(t5 - h, f, m)) / (2.0 * h);
    let dw = (sol(t5, f + h, m) - sol(t5, f - h, m)) / (2.0 * h);
    let dm = (sol(t5, f, m + h) - sol(t5, f, m - h)) / (2.0 * h);
    assert!(
        (d5 - s.d_forearm_d_rear).abs() < 1e-7,
        "{d5} vs {}",
        s.d_forearm_d_rear
    );
    assert!((dw - s.d_forearm_d_wind).abs() < 1e-8);
    assert!((dm - s.d_forearm_d_friction).abs() < 1e-8);
}

#[test]
fn warm_start_converges_in_few_newton_steps() {
    let r = Robot::paper();
    let a = r.zero_offset_solution(deg(30.0), Loads::NONE, 0.0).unwrap();
    // The next 1 ms sample of a 20°/s rear-arm motion.
    let b = r
        .zero_offset_solution(deg(30.02), Loads::NONE, a.forearm_pitch)
        .unwrap();
    assert!(b.iterations <= 3, "{} iterations", b.iterations);
}

fn admissible() -> impl Strategy<Value = (f64, f64)> {
    let r = Robot::paper();
    (
        r.forearm_pitch_min..=r.forearm_pitch_max,
        r.rear_pitch_min..=r.rear_pitch_max,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(3), ..ProptestConfig::default() })]

    #[test]
    fn frictionless_windless_rest_puts_the_centre_of_mass_below_the_line((t1, t5) in admissible()) {
        let r = Robot::paper();
        let e = r.static_equilibrium(t1, t5, Loads::NONE).unwrap();
        let com = r.centre_of_mass(&e.pose);
        prop_assert!(com.x.abs() < 1e-12, "x_c = {}", com.x);
        prop_assert!(com.y < 0.0);
    }

    #[test]
    fn closed_form_and_eq9_root_finder_agree(
        (t1, t5) in admissible(), f in -15.0..15.0f64, m in -1.0..1.0f64, lever in -0.1..0.1f64
    ) {
        let r = Robot::paper();
        let loads = Loads { wind_force: f, friction_torque: m, wind_lever: lever };
        let a = r.static_equilibrium(t1, t5, loads).unwrap();
        let b = r.solve_offset_implicit(t1, t5, loads).unwrap();
        prop_assert!((a.body_offset - b.body_offset).abs() < 1e-12);
        prop_assert!(a.torques.residual.abs() < 1e-11);
        prop_assert!((r.net_torque(&a.pose, loads)).abs() < 1e-11);
    }

    #[test]
    fn inverse_and_forward_agree(
        t5 in -0.6..0.6f64, f in -12.0..12.0f64, m in -1.0..1.0f64, guess in -0.5..0.5f64
    ) {
        let r = Robot::paper();
        let loads = Loads { wind_force: f, friction_torque: m, ..Loads::NONE };
        let t1 = r.forearm_pitch_for_zero_offset(t5, loads, guess).unwrap();
        let e = r.static_equilibrium(t1, t5, loads).unwrap();
        prop_assert!(e.body_offset.abs() < 1e-12, "δ = {}", e.body_offset);
        // And from the other side: the forward offset's sign tells which way θ1* lies.
        let e0 = r.static_equilibrium(0.0, t5, loads).unwrap();
        prop_assert!(e0.body_offset * t1 >= -1e-15);
    }
}

#[test]
fn no_rest_pose_with_the_box_on_the_line_says_why() {
    // l1 = l6 and θ1 → 180°: the box centre comes onto the line (l8 → 0).
    let mut r = Robot::paper();
    r.box_arm_length = r.forearm_length;
    r.forearm_pitch_min = deg(-179.9999);
    r.forearm_pitch_max = deg(179.9999);
    r.validate().unwrap();
    let msg = r
        .solve_offset_implicit(deg(179.9999), 0.0, Loads::NONE)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("l8 = |OB| = 0.00 mm") && msg.contains("box centre sits"),
        "{msg}"
    );
}
