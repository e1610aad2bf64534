//! Diagnosis of docs/robustness.md: how often the feedforward fuzzy PID's scheduled Kp is
//! floored at 0, and how often its ec is saturated, over one noisy crossing.
//!
//! ```text
//! cargo run --release -p antisway-sweep --example ff_noise_gains -- NOISE_RAD SEED [DKP_SCALE]
//! ```
use std::sync::Arc;

use antisway_control::config::{
    kinematic_input_gain, ControllerConfig, ControllerKind, DEFAULT_OBSERVER_BANDWIDTH,
};
use antisway_control::{
    BalanceTable, Controller, FeedforwardFuzzyPid, FeedforwardSettings, FuzzyPid, SharedTables,
    TableSchedule, TabulatedBalance, DEFAULT_BALANCE_TABLE_POINTS,
};
use antisway_sim::{builtin, Scenario};

fn main() {
    let mut args = std::env::args().skip(1);
    let noise: f64 = args.next().expect("NOISE_RAD").parse().unwrap();
    let seed: u64 = args.next().expect("SEED").parse().unwrap();
    let dkp: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let mut s = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    s.sensor.noise_std = noise;
    s.seed = seed;
    let model = s.build().unwrap();
    let robot = antisway_model::Robot::paper();
    let mut cfg = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
    cfg.fuzzy.correction_gains[0] = dkp;
    let (table, _) = SharedTables::gain_table(&cfg, None, 401).unwrap().unwrap();
    let balance = BalanceTable::for_robot(&robot, 0.0, DEFAULT_BALANCE_TABLE_POINTS).unwrap();
    let fz = cfg.fuzzy.settings(cfg.pid.gains(), cfg.kind);
    let ff = FeedforwardSettings {
        feedforward_gain: 1.0,
        observer_bandwidth: DEFAULT_OBSERVER_BANDWIDTH,
        input_gain: kinematic_input_gain(&robot).unwrap(),
    };
    let mut c = FeedforwardFuzzyPid::new(
        FuzzyPid::new(
            TableSchedule(Arc::new(table)),
            fz,
            cfg.pid.settings(),
            model.joint_limits(),
        ),
        TabulatedBalance(Arc::new(balance)),
        ff,
    );
    c.reset();
    let mut d = model.make_data();
    let (mut floored, mut high, mut peak, mut flips, mut last_zero) =
        (0usize, 0usize, 0.0f64, 0usize, false);
    for _ in 0..model.periods {
        let m = model.measure(&mut d);
        let w = c.step(&m).forearm_speed;
        let kp = c.feedback().last_gains().kp;
        let zero = kp == 0.0;
        floored += zero as usize;
        high += (kp > 0.6) as usize;
        flips += (zero != last_zero) as usize;
        last_zero = zero;
        peak = peak.max(model.observe(&d).body_offset.abs());
        model.step(&mut d, w);
    }
    let n = model.periods as f64;
    println!(
        "noise {noise} rad, seed {seed}, ΔKp × {dkp}: peak |δ| {:.3} mm; Kp = 0 at {:.1} % of the samples, Kp > 0.6 at {:.1} %, Kp switched to/from 0 {flips} times; ec saturated at {:.1} %",
        peak * 1e3,
        100.0 * floored as f64 / n,
        100.0 * high as f64 / n,
        100.0 * c.feedback().saturated_samples() as f64 / n
    );
}
