//! The controllers against the paper robot's model: signs and magnitudes the physics fixes.
use antisway_control::config::*;
use antisway_model::Robot;

/// ∂δ/∂θ1 < 0 on the paper's robot both with the wheel sticking (the forearm held,
/// the box turning about A: −l1) and after the swing settles (static) — so the
/// feedback sign `direction` = sign(∂δ/∂θ1) = −1, and the two agree in sign.
#[test]
fn forearm_pitch_reduces_the_offset_on_the_paper_robot() {
    let robot = Robot::paper();
    let b0 = kinematic_input_gain(&robot).unwrap();
    let h = 1e-4;
    let st = |th1: f64| {
        robot
            .static_equilibrium(th1, 0.0, 0.0, 0.0, 0.0)
            .unwrap()
            .body_offset
    };
    let static_gain = (st(h) - st(-h)) / (2.0 * h);
    eprintln!("kinematic b0 = {b0} m/rad, static dδ/dθ1 = {static_gain} m/rad");
    assert!((b0 + robot.box_arm_length).abs() < 1e-6, "b0 {b0}");
    assert!(static_gain < 0.0);
    assert_eq!(PAPER_DIRECTION, static_gain.signum());
}

const LIMITS: antisway_control::JointLimits = antisway_control::JointLimits {
    max_speed: 1.0,
    min_angle: -1.0,
    max_angle: 1.0,
};

#[test]
fn every_kind_builds_for_the_paper_robot() {
    for kind in ControllerKind::ALL {
        let c = ControllerConfig::of_kind(kind);
        assert!(
            build_for_robot(&c, LIMITS, 1e-3, &Robot::paper(), 0.0, None).is_ok(),
            "{kind:?}"
        );
    }
    let mut c = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
    c.fuzzy.rules = "paper-typo".into();
    let e = build_for_robot(&c, LIMITS, 1e-3, &Robot::paper(), 0.0, None)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("paper-typo"), "{e}");
}

/// The paper schedule through the trait: at the corner (NB, NB) Table 2 says PB, i.e.
/// ΔKp near its top; the printed Table 4 is Table 2, so ΔKd = ΔKp·(0.06/0.6) everywhere.
/// (At e = ec = 0 ΔKp is not 0 — about +0.026: the neighbours of the ZO cell are not
/// antisymmetric, and the Gaussians overlap.)
#[test]
fn paper_schedule_through_the_trait() {
    use antisway_control::{EngineSchedule, GainSchedule};
    let mut s = EngineSchedule::builtin("paper").unwrap();
    let c = s.corrections(0.0, 0.0);
    assert!((c.kd - c.kp * 0.1).abs() < 1e-12, "{c:?}");
    let corner = s.corrections(-30.0, -15.0);
    assert!(corner.kp > 0.4, "{corner:?}");
    // Table 4 as printed is Table 2 scaled to ΔKd's range (0.06 / 0.6).
    assert!((corner.kd - corner.kp * 0.1).abs() < 1e-12, "{corner:?}");
    let mut classic = EngineSchedule::builtin("paper-classic-kd").unwrap();
    assert!((classic.corrections(-30.0, -15.0).kd - corner.kd).abs() > 1e-3);
}
