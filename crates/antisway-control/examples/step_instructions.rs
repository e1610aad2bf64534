//! N control steps of one controller kind on a synthetic crossing-like measurement stream,
//! for instruction counts that do not move with the machine's load:
//!
//! ```text
//! cargo build --release -p antisway-control --example step_instructions
//! for n in 0 41050; do valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/step_instructions pid $n 2>&1 | grep refs; done
//! ```
//!
//! Subtract the two counts (`Collected :` / `I refs:`) and divide by 41 050: the cost of one
//! step, without the build of the controller and of the stream (both done for N = 0 too).
//!
//! Kinds: `none`, `pid`, `adrc`, `fuzzy-pid`, `feedforward-fuzzy-pid` (as `simulate` and
//! `reproduce` build them: the exact fuzzy engine), `fuzzy-pid@table`,
//! `feedforward-fuzzy-pid@table` (as a sweep with `fuzzy_surface_grid = 401` builds them:
//! `build_tabulated` with a 401 × 401 `GainTable` and a `BalanceTable`) and
//! `fuzzy-pid@surface`, `feedforward-fuzzy-pid@surface` (as sweeps built them before: the
//! fuzzy engine's `CompiledSurface` behind `Box<dyn GainSchedule>`, and the exact Newton
//! inverse statics).
//!
//! The stream (41 050 samples at 1 kHz, cycled if N is larger): θ5 follows the built-in
//! crossing plan's shape (0 → 0.2 rad over 5–22 s, back to 0 by 35 s, minimum-jerk), δ a
//! few-mm swing at 0.6 Hz with a slow drift and small pseudo-random noise, so the fuzzy
//! inputs sweep their domains and the joint's limits are rarely hit; θ1 integrates the
//! commands (the joint in the loop).
use std::hint::black_box;
use std::sync::Arc;

use antisway_control::config::{build_for_robot, kinematic_input_gain, ControllerConfig};
use antisway_control::{
    build, build_tabulated, BalanceTable, BuildParts, ControllerKind, EngineSchedule, JointLimits,
    Measurement, ModelBalance, SharedTables, SurfaceSchedule, DEFAULT_BALANCE_TABLE_POINTS,
};
use antisway_fuzzy::CompiledSurface;

const DT: f64 = 1e-3;
const PERIODS: usize = 41_050;

/// Minimum-jerk move from `a` to `b` over [t0, t1]: (value, rate).
fn min_jerk(t: f64, t0: f64, t1: f64, a: f64, b: f64) -> (f64, f64) {
    let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
    let dp = 30.0 * s * s * (1.0 - s) * (1.0 - s) / (t1 - t0);
    (a + (b - a) * p, (b - a) * dp)
}

fn rear_plan(t: f64) -> (f64, f64) {
    if t < 22.0 {
        min_jerk(t, 5.0, 22.0, 0.0, 0.2)
    } else {
        min_jerk(t, 22.0, 35.0, 0.2, 0.0)
    }
}

/// (time, δ, dδ/dt, θ5, θ̇5) per sample; θ1 is filled in by the loop.
fn stream() -> Vec<[f64; 5]> {
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut noise = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let w = 2.0 * std::f64::consts::PI * 0.6;
    (0..PERIODS)
        .map(|k| {
            let t = k as f64 * DT;
            let (th5, th5_rate) = rear_plan(t);
            let offset = 0.004 * (w * t).sin() + 0.01 * th5_rate + 2e-5 * noise();
            let rate = 0.004 * w * (w * t).cos();
            [t, offset, rate, th5, th5_rate]
        })
        .collect()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "pid".into());
    let n: usize = args
        .next()
        .map(|s| s.parse().expect("N: a number of steps"))
        .unwrap_or(PERIODS);
    let (kind_name, variant) = match name.split_once('@') {
        Some((k, v)) => (k, v),
        None => (name.as_str(), ""),
    };
    let kind = ControllerKind::from_name(kind_name).expect("a controller kind");
    let limits = JointLimits {
        max_speed: 0.5,
        min_angle: -1.0,
        max_angle: 1.0,
    };
    let robot = antisway_model::Robot::paper();
    let config = ControllerConfig::of_kind(kind);
    let mut controller = if variant == "surface" && kind.needs_schedule() {
        let engine = EngineSchedule::builtin(&config.fuzzy.rules).unwrap();
        let surface = CompiledSurface::compile(engine.engine(), 401, 401).unwrap();
        let parts = BuildParts {
            schedule: Some(Box::new(SurfaceSchedule(Arc::new(surface)))),
            balance: (kind == ControllerKind::FeedforwardFuzzyPid)
                .then(|| Box::new(ModelBalance::new(robot.clone(), 0.0)) as _),
            input_gain: kinematic_input_gain(&robot),
        };
        build(&config, limits, DT, parts).unwrap()
    } else if variant == "table" {
        // As a sweep builds them: the tables once, the controller from them.
        let tables = SharedTables {
            gains: SharedTables::gain_table(&config, None, 401)
                .unwrap()
                .map(|(t, _)| Arc::new(t)),
            balance: BalanceTable::for_robot(&robot, 0.0, DEFAULT_BALANCE_TABLE_POINTS)
                .map(Arc::new),
        };
        build_tabulated(&config, limits, DT, &tables, kinematic_input_gain(&robot)).unwrap()
    } else {
        build_for_robot(&config, limits, DT, &robot, 0.0, None).unwrap()
    };
    let samples = stream();
    let mut forearm_pitch = 0.0;
    let mut sum = 0.0;
    for k in 0..n {
        let [time, body_offset, body_offset_rate, th5, th5_rate] = samples[k % PERIODS];
        let m = Measurement {
            time,
            dt: DT,
            body_offset,
            body_offset_rate,
            forearm_pitch,
            rear_pitch: Some((th5, th5_rate)),
        };
        let w = controller.step(black_box(&m)).forearm_speed;
        forearm_pitch += w * DT;
        sum += w;
    }
    println!("{name}: {n} steps, sum of ω {sum:.9} rad/s");
}
