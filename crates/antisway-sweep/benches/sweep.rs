//! Benchmarks of sweeps: the machinery alone (toy model) and whole 41.05 s crossings of the
//! paper's scenario under each controller (the real cost of a sweep run).
//!
//! `cargo bench -p antisway-sweep --bench sweep`; figures in docs/performance.md.
use std::time::Duration;

use antisway_control::ControllerKind;
use antisway_model::Robot;
use antisway_sim::{builtin, Scenario};
use antisway_sweep::run::{draw_samples, prepare_samples, run_prepared};
use antisway_sweep::sim_eval::{SimController, SimEvaluator};
use antisway_sweep::toy::{ToyController, ToyModel};
use antisway_sweep::{Evaluate, RunOptions, SweepSpec};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};

const TOY_SPEC: &str = r#"
scenario = "toy"
controllers = ["a", "b"]
samples = 1000
seed = 3
[parameters]
static_friction_torque = { dist = "normal", mean = 1.0, std = 0.2, min = 0.2 }
wind_speed = { dist = "uniform", low = 0.0, high = 12.0 }
wind_side = { dist = "choice", values = ["tail", "head"] }
payload_mass = { dist = "log-normal", mu = -1.0, sigma = 0.5 }
"#;

const SIM_SPEC: &str = r#"
scenario = "paper-tail"
controllers = ["c"]
samples = 1
seed = 3
[parameters]
static_friction_torque = { dist = "normal", mean = 1.0, std = 0.2, min = 0.3 }
wind_speed = { dist = "uniform", low = 0.0, high = 12.0 }
"#;

fn machinery(c: &mut Criterion) {
    let spec = SweepSpec::from_toml(TOY_SPEC, &ToyModel.parameters()).unwrap();
    let ctl = [
        (
            "a".to_string(),
            ToyController {
                gain: 0.0,
                feedforward: 0.0,
            },
        ),
        (
            "b".to_string(),
            ToyController {
                gain: 2.0,
                feedforward: 0.5,
            },
        ),
    ];
    let opts = RunOptions {
        jobs: Some(1),
        progress: false,
    };
    c.bench_function(
        "toy sweep: draw + run 1000 samples × 2 controllers, 1 thread",
        |b| {
            b.iter(|| {
                let samples = draw_samples(&spec, spec.seed, 0..1000);
                let scen = prepare_samples(&ToyModel, &samples, Some(1)).unwrap();
                run_prepared(&spec, &ToyModel, &ctl, &samples, &scen, opts).unwrap()
            })
        },
    );
}

fn crossings(c: &mut Criterion) {
    let base = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
    let eval = SimEvaluator::new(base, Robot::paper(), None).unwrap();
    let spec = SweepSpec::from_toml(SIM_SPEC, &eval.parameters()).unwrap();
    let samples = draw_samples(&spec, spec.seed, 0..1);
    let opts = RunOptions {
        jobs: Some(1),
        progress: false,
    };
    let scen = prepare_samples(&eval, &samples, Some(1)).unwrap();
    let mut g = c.benchmark_group("one 41.05 s crossing at 1 kHz (sampled paper-tail), 1 thread");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    for kind in [
        ControllerKind::None,
        ControllerKind::Pid,
        ControllerKind::FuzzyPid,
        ControllerKind::FeedforwardFuzzyPid,
    ] {
        let ctl = [("c".to_string(), SimController::of_kind(kind))];
        g.bench_with_input(BenchmarkId::from_parameter(kind.name()), &ctl, |b, ctl| {
            b.iter(|| run_prepared(&spec, &eval, ctl, &samples, &scen, opts).unwrap())
        });
    }
    g.bench_function("prepare (build the model of a sample)", |b| {
        b.iter(|| prepare_samples(&eval, &samples, Some(1)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, machinery, crossings);
criterion_main!(benches);
