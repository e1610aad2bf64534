//! One control step of the paper's fuzzy PID (and, for scale, the PID and our controllers),
//! exact and as sweeps build them (`KIND@table`). Load-independent counts:
//! `examples/step_instructions.rs`.
use antisway_control::config::{
    build_for_robot, kinematic_input_gain, ControllerConfig, ControllerKind,
};
use antisway_control::{
    build_tabulated, BalanceTable, JointLimits, Measurement, SharedTables,
    DEFAULT_BALANCE_TABLE_POINTS,
};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let limits = JointLimits {
        max_speed: 1.0,
        min_angle: -1.0,
        max_angle: 1.0,
    };
    let robot = antisway_model::Robot::paper();
    let mut g = c.benchmark_group("controller_step");
    for kind in [
        ControllerKind::Pid,
        ControllerKind::FuzzyPid,
        ControllerKind::FeedforwardFuzzyPid,
        ControllerKind::Adrc,
    ] {
        let cfg = ControllerConfig::of_kind(kind);
        let exact = build_for_robot(&cfg, limits, 1e-3, &robot, 0.0, None).unwrap();
        // As sweeps build them (`fuzzy_surface_grid = 401`): tabulated schedule and statics.
        let tabulated = kind.needs_schedule().then(|| {
            let tables = SharedTables {
                gains: SharedTables::gain_table(&cfg, None, 401)
                    .unwrap()
                    .map(|(t, _)| Arc::new(t)),
                balance: BalanceTable::for_robot(&robot, 0.0, DEFAULT_BALANCE_TABLE_POINTS)
                    .map(Arc::new),
            };
            build_tabulated(&cfg, limits, 1e-3, &tables, kinematic_input_gain(&robot)).unwrap()
        });
        // Precomputed samples (so the timing is the controller's alone): a slowly varying
        // offset that keeps the schedule moving over its domain.
        let samples: Vec<Measurement> = (0..4096)
            .map(|k| {
                let t = k as f64 * 1e-3;
                Measurement {
                    time: t,
                    dt: 1e-3,
                    body_offset: 0.004 * (t * 3.0).sin(),
                    body_offset_rate: 0.012 * (t * 3.0).cos(),
                    forearm_pitch: 0.05,
                    rear_pitch: Some((0.1 * (t * 0.2).sin(), 0.02 * (t * 0.2).cos())),
                }
            })
            .collect();
        let variants = [
            (kind.name().to_string(), Some(exact)),
            (format!("{}@table", kind.name()), tabulated),
        ];
        for (name, ctl) in variants {
            let Some(mut ctl) = ctl else { continue };
            let mut k = 0usize;
            g.bench_function(name, |b| {
                b.iter(|| {
                    k = (k + 1) & 4095;
                    black_box(ctl.step(black_box(&samples[k])))
                })
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
