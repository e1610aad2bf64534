//! One whole 41.05 s crossing at 1 kHz control (41 050 control periods, RK4 plant step 1 ms).

use antisway_control::{
    build, build_tabulated, BuildParts, ControllerConfig, ControllerKind, EngineSchedule,
    SharedTables,
};
use antisway_sim::{builtin, calibrate::HoldStill, run, Scenario};
use criterion::{criterion_group, criterion_main, Criterion};
use std::sync::Arc;

fn scenario(name: &str) -> Scenario {
    Scenario::from_toml_str(builtin::scenario_text(name).unwrap()).unwrap()
}

fn crossing(c: &mut Criterion) {
    let mut g = c.benchmark_group("crossing_41s_1kHz");
    for name in ["paper-calm", "paper-tail", "paper-prototype-fans"] {
        let m = scenario(name).build().unwrap();
        g.bench_function(format!("{name}/none"), |b| {
            b.iter(|| run(&m, &mut HoldStill, false).summary.peak_offset_mm)
        });
    }
    let m = scenario("paper-tail").build().unwrap();
    let cfg = ControllerConfig::of_kind(ControllerKind::Pid);
    let mut pid = build(
        &cfg,
        m.joint_limits(),
        m.control_period,
        BuildParts::default(),
    )
    .unwrap();
    g.bench_function("paper-tail/pid", |b| {
        b.iter(|| run(&m, &mut pid, false).summary.peak_offset_mm)
    });
    g.bench_function("paper-tail/pid+trace", |b| {
        b.iter(|| run(&m, &mut pid, true).trace.map(|t| t.len()))
    });
    // What a sweep's controlled crossings look like: a noisy, biased angle sensor in the
    // loop makes the wheel reverse thousands of times (each a located event).
    let mut noisy = scenario("paper-calm");
    noisy.sensor.noise_std = 0.0005;
    noisy.sensor.bias = 0.0003;
    let mn = noisy.build().unwrap();
    g.bench_function("paper-calm, noisy sensor/pid", |b| {
        b.iter(|| run(&mn, &mut pid, false).summary.peak_offset_mm)
    });
    // The paper's fuzzy PID (its rules as printed), with the exact fuzzy engine in the loop
    // and with the sweeps' 401 × 401 table of its gain schedule.
    let cfg = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
    let parts = BuildParts {
        schedule: Some(Box::new(EngineSchedule::builtin(&cfg.fuzzy.rules).unwrap())),
        ..BuildParts::default()
    };
    let mut exact = build(&cfg, m.joint_limits(), m.control_period, parts).unwrap();
    g.bench_function("paper-tail/fuzzy-pid", |b| {
        b.iter(|| run(&m, &mut exact, false).summary.peak_offset_mm)
    });
    let (table, _) = SharedTables::gain_table(&cfg, None, 401).unwrap().unwrap();
    let tables = SharedTables {
        gains: Some(Arc::new(table)),
        balance: None,
    };
    let mut tabulated =
        build_tabulated(&cfg, m.joint_limits(), m.control_period, &tables, None).unwrap();
    g.bench_function("paper-tail/fuzzy-pid, 401² table", |b| {
        b.iter(|| run(&m, &mut tabulated, false).summary.peak_offset_mm)
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = crossing
}
criterion_main!(benches);
