//! `optimize` on the toy model: it must find the toy's known optimum direction and report the
//! held-out result.

use antisway_sweep::optimize::optimize;
use antisway_sweep::toy::{ToyController, ToyModel};
use antisway_sweep::{Evaluate, RunOptions, SweepSpec};

const SPEC: &str = r#"
scenario = "toy"
controllers = ["toy"]
samples = 10
seed = 5

[parameters]
static_friction_torque = { dist = "uniform", low = 0.5, high = 1.5 }
wind_speed = { dist = "uniform", low = 0.0, high = 10.0 }

[optimize]
controller = "toy"
train_samples = 30
test_samples = 60
max_iterations = 150
"#;

#[test]
fn tuning_lowers_the_statistic_on_training_and_held_out_sets() {
    let known = ToyModel.parameters();
    let spec = SweepSpec::from_toml(SPEC, &known).unwrap();
    let settings = spec.optimize.clone().unwrap();
    let names = vec!["gain".to_string(), "feedforward".to_string()];
    let build = |x: &[f64]| -> Result<ToyController, String> {
        Ok(ToyController {
            gain: x[0],
            feedforward: x[1],
        })
    };
    let opts = RunOptions {
        jobs: Some(2),
        progress: false,
    };
    let out = optimize(
        &spec,
        &settings,
        &ToyModel,
        &names,
        &[1.0, 0.5],
        &build,
        opts,
    )
    .unwrap();
    assert!(out.train_tuned_mm < 0.8 * out.train_initial_mm, "{out:?}");
    assert!(out.test_tuned_mm < 0.8 * out.test_initial_mm, "{out:?}");
    // The toy's feedforward term vanishes at weight 1: the tuner must find it.
    assert!(
        (out.tuned[1] - 1.0).abs() < 0.05,
        "feedforward {}",
        out.tuned[1]
    );
    assert_eq!(out.test_tuned.runs, 60);
    assert!(out.evaluations > 10 && out.iterations <= 150);
    // The same settings give the same result (deterministic objective and solver).
    let again = optimize(
        &spec,
        &settings,
        &ToyModel,
        &names,
        &[1.0, 0.5],
        &build,
        opts,
    )
    .unwrap();
    assert_eq!(out, again);
}

#[test]
fn a_zero_initial_value_is_refused() {
    let known = ToyModel.parameters();
    let spec = SweepSpec::from_toml(SPEC, &known).unwrap();
    let settings = spec.optimize.clone().unwrap();
    let build = |x: &[f64]| -> Result<ToyController, String> {
        Ok(ToyController {
            gain: x[0],
            feedforward: 0.0,
        })
    };
    let e = optimize(
        &spec,
        &settings,
        &ToyModel,
        &["gain".into()],
        &[0.0],
        &build,
        RunOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`gain` starts at 0") && e.contains("positive"),
        "{e}"
    );
}
