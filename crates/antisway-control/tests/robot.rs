//! The controllers against the paper robot's model: signs and magnitudes the physics fixes.
use antisway_control::config::*;
use antisway_control::{BALANCE_TABLE_SLOPE_TOLERANCE, DEFAULT_BALANCE_TABLE_POINTS};
use antisway_model::{Loads, Robot};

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
            .static_equilibrium(th1, 0.0, Loads::NONE)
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

/// The tabulated inverse statics stays within its stated tolerance of the exact Newton solve
/// over the paper robot's whole rear-pitch range (checked at the cell midpoints, where linear
/// interpolation errs most), and a finer table is closer (the error is really interpolation).
#[test]
fn the_balance_table_matches_the_exact_inverse_statics() {
    use antisway_control::{BalancePose, BalanceTable, ModelBalance};
    let robot = Robot::paper();
    let mut exact = ModelBalance::new(robot.clone(), 0.0);
    let coarse = BalanceTable::for_robot(&robot, 0.0, 257).unwrap();
    let fine = BalanceTable::for_robot(&robot, 0.0, DEFAULT_BALANCE_TABLE_POINTS).unwrap();
    let (c_pitch, c_slope) = coarse.max_error(&mut exact);
    let (f_pitch, f_slope) = fine.max_error(&mut exact);
    eprintln!("257 nodes: Δθ1* {c_pitch:.3e} rad, ΔdΘ1*/dθ5 {c_slope:.3e}; {DEFAULT_BALANCE_TABLE_POINTS} nodes: {f_pitch:.3e} rad, {f_slope:.3e}");
    assert!(f_slope <= BALANCE_TABLE_SLOPE_TOLERANCE, "{f_slope}");
    assert!(f_pitch <= 1e-7, "{f_pitch}");
    assert!(f_slope < c_slope / 10.0);
    // At the nodes themselves the table is the solver's answer.
    let r = robot.rear_pitch_min;
    let (t, e) = (fine.lookup(r).unwrap(), exact.balance(r, 0.0, 0.0).unwrap());
    assert!((t.d_forearm_d_rear - e.d_forearm_d_rear).abs() < 1e-12);
    // Outside the range: no answer (the exact solver refuses too).
    assert!(fine.lookup(robot.rear_pitch_max + 1e-3).is_none());
    assert!(fine.lookup(f64::NAN).is_none());
}

/// The largest |Δω| (rad/s) between two controllers fed the same measurements over a 41 s
/// crossing at 1 kHz, and the largest |ω|. The plant is static, in the loop of `a`: θ5 rises
/// 0 → 0.2 rad over 5–22 s and returns by 35 s (smoothstep), δ = b0·(θ1 − 0.794·θ5) plus a
/// 4 mm swing at 0.6 Hz (0.794 = dθ1*/dθ5 of the paper robot; b0 = −0.17 m/rad), θ̇1 = ω_a.
fn max_command_difference(
    a: &mut dyn antisway_control::Controller,
    b: &mut dyn antisway_control::Controller,
) -> (f64, f64) {
    let smooth = |t: f64, t0: f64, t1: f64| {
        let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / (t1 - t0))
    };
    let (dt, w) = (1e-3, 2.0 * std::f64::consts::PI * 0.6);
    let (mut th1, mut prev, mut worst, mut largest) = (0.0, 0.0, 0.0f64, 0.0f64);
    for k in 0..41_050 {
        let t = k as f64 * dt;
        let (up, dup) = smooth(t, 5.0, 22.0);
        let (down, ddown) = smooth(t, 22.0, 35.0);
        let (th5, th5_rate) = (0.2 * (up - down), 0.2 * (dup - ddown));
        let offset = -0.17 * (th1 - 0.794 * th5) + 0.004 * (w * t).sin();
        let m = antisway_control::Measurement {
            time: t,
            dt,
            body_offset: offset,
            body_offset_rate: if k == 0 { 0.0 } else { (offset - prev) / dt },
            forearm_pitch: th1,
            rear_pitch: Some((th5, th5_rate)),
        };
        let (wa, wb) = (a.step(&m).forearm_speed, b.step(&m).forearm_speed);
        worst = worst.max((wa - wb).abs());
        largest = largest.max(wa.abs());
        th1 += wa * dt;
        prev = offset;
    }
    (worst, largest)
}

/// The feedforward controller with the tabulated inverse statics commands the same ω as with
/// the exact Newton solve, within 1e-9 rad/s at every step of a 41 s crossing (the table's
/// slope error, ≤ 4e-8, times the plan's rate, ≤ 0.03 rad/s; seen: 1.4e-10). Both use the
/// same gain schedule. With the gain schedule tabulated too (401 × 401, as sweeps do)
/// against the exact engine: within 1e-3 rad/s (seen: 2.2e-4), the schedule table's error
/// (ΔKp ≤ 8.6e-4 per mm of e) over the crossing's few-mm errors. (Before the anti-windup
/// fix of `pid.rs`, a one-ulp difference in the feedforward could freeze the integral for a
/// sample and the two drifted apart by 0.1 rad/s.)
#[test]
fn the_tabulated_feedforward_commands_what_the_exact_one_does() {
    use antisway_control::*;
    use std::sync::Arc;
    let robot = Robot::paper();
    let cfg = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
    let b0 = kinematic_input_gain(&robot);
    let table =
        Arc::new(BalanceTable::for_robot(&robot, 0.0, DEFAULT_BALANCE_TABLE_POINTS).unwrap());
    let (gains, _) = SharedTables::gain_table(&cfg, None, 401).unwrap().unwrap();
    let gains = Arc::new(gains);
    let mut statics_exact = build(
        &cfg,
        LIMITS,
        1e-3,
        BuildParts {
            schedule: Some(Box::new(TableSchedule(gains.clone()))),
            balance: Some(Box::new(ModelBalance::new(robot.clone(), 0.0))),
            input_gain: b0,
        },
    )
    .unwrap();
    let tables = SharedTables {
        gains: Some(gains),
        balance: Some(table),
    };
    let mut tabulated = build_tabulated(&cfg, LIMITS, 1e-3, &tables, b0).unwrap();
    let (d, largest) = max_command_difference(statics_exact.as_mut(), tabulated.as_mut());
    eprintln!("tabulated statics: max |Δω| {d:.3e} rad/s (largest |ω| {largest:.3})");
    assert!(d <= 1e-9, "{d}");
    assert!(largest > 0.01, "the stream must move the joint");

    let mut exact = build_for_robot(&cfg, LIMITS, 1e-3, &robot, 0.0, None).unwrap();
    let mut tabulated = build_tabulated(&cfg, LIMITS, 1e-3, &tables, b0).unwrap();
    let (d, _) = max_command_difference(exact.as_mut(), tabulated.as_mut());
    eprintln!("tabulated statics and schedule vs all exact: max |Δω| {d:.3e} rad/s");
    assert!(d <= 1e-3, "{d}");
}
