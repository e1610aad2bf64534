//! The spec probed field by field: what used to be accepted silently, fail hours in, or be
//! answered in serde's words.

use std::sync::atomic::{AtomicUsize, Ordering};

use antisway_model::Robot;
mod common;
use antisway_sweep::optimize::optimize;
use antisway_sweep::sample::draw;
use antisway_sweep::seed::held_out_seed;
use antisway_sweep::sim_eval::SimEvaluator;
use antisway_sweep::spec::OptimizeSpec;
use antisway_sweep::toy::{ToyController, ToyModel};
use antisway_sweep::{sweep_to_dir, Evaluate, Metrics, RunOptions, Sample, Shard, SweepSpec};
use common::short_base;
#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

const BASE: &str = "scenario = \"toy\"\ncontrollers = [\"none\"]\nsamples = 5\nseed = 1\n";

fn parse(text: &str) -> Result<SweepSpec, String> {
    SweepSpec::from_toml(text, &ToyModel.parameters()).map_err(|e| e.to_string())
}

fn refused(text: &str, expected: &[&str]) {
    let e = parse(text).expect_err(text);
    for x in expected {
        assert!(e.contains(x), "{text}\n→ {e}\n(wanted {x:?})");
    }
    // No serde jargon, no 309-digit numbers.
    for jargon in [
        "u64",
        "usize",
        "struct ",
        "sequence",
        "a map",
        "enum ",
        "variant identifier",
    ] {
        assert!(!e.contains(jargon), "{text}\n→ {e}");
    }
    assert!(!e.contains("0000000000000000000000"), "{text}\n→ {e}");
}

#[test]
fn whole_numbers_and_types_are_refused_in_plain_words() {
    for key in ["samples", "seed"] {
        let t = BASE.replace(&format!("{key} = "), &format!("{key} = -1 #"));
        refused(&t, &["expected a whole number ≥ 0, got -1"]);
    }
    refused(
        &format!("{BASE}fuzzy_surface_grid = -1\n"),
        &["expected a whole number ≥ 0, got -1"],
    );
    refused(
        &BASE.replace("[\"none\"]", "\"none\""),
        &[
            "expected an array of names in quotes",
            "got string \"none\"",
        ],
    );
    refused(
        &format!("{BASE}safety = \"x\"\n"),
        &["expected a [safety] table"],
    );
    refused(
        &format!("{BASE}parameters = \"x\"\n"),
        &["expected a [parameters] table"],
    );
    refused(
        &format!("{BASE}[parameters]\nwind_side = {{ dist = \"choice\", values = \"tail\" }}\n"),
        &["expected an array of values"],
    );
    refused(
        &format!(
            "{BASE}[parameters]\nwind_side = {{ dist = \"choice\", values = [\"tail\"], weights = 1 }}\n"
        ),
        &["expected an array of numbers, one per value"],
    );
    let opt = "[optimize]\ncontroller = \"toy\"\ntrain_samples = 2\ntest_samples = 2\n";
    refused(
        &format!("{BASE}{opt}statistic = \"p100\"\n"),
        &[
            "unknown statistic \"p100\"",
            "p50, p90, p95, p99, max, mean",
        ],
    );
    refused(
        &format!("{BASE}{opt}statistic = 1\n"),
        &["expected one of the words \"p50\""],
    );
    refused(
        &format!("{BASE}{opt}tune = \"pid.kp\"\n"),
        &["expected an array of controller parameters"],
    );
    refused(
        &format!("{BASE}optimize = \"x\"\n"),
        &["expected an [optimize] table"],
    );
    for key in ["train_samples", "test_samples"] {
        refused(
            &format!(
                "{BASE}{}",
                opt.replace(&format!("{key} = 2"), &format!("{key} = -1"))
            ),
            &["expected a whole number ≥ 0, got -1"],
        );
    }
    refused(
        &format!("{BASE}{opt}max_iterations = -1\n"),
        &["expected a whole number ≥ 0, got -1"],
    );
    // What worked still works.
    let ok = parse(&format!(
        "{BASE}{opt}statistic = \"p99\"\ntune = [\"gain\"]\n"
    ))
    .unwrap();
    let o = ok.optimize.unwrap();
    assert_eq!(o.statistic, antisway_sweep::Statistic::P99);
    assert_eq!(o.tune, vec!["gain".to_string()]);
}

#[test]
fn limits_and_steps_beyond_sense_are_refused_readably() {
    for (v, ok) in [
        ("1e308", false),
        ("1e-320", false),
        ("1e6", true),
        ("5.0", true),
    ] {
        let t = format!("{BASE}[safety]\nmax_peak_offset_mm = {v}\n");
        if ok {
            parse(&t).unwrap();
        } else {
            refused(&t, &["`safety.max_peak_offset_mm`", "1e-6 to 1e6"]);
        }
    }
    for v in ["1e308", "1e-320", "181"] {
        refused(
            &format!("{BASE}[safety]\nmax_swing_angle_deg = {v}\n"),
            &["`safety.max_swing_angle_deg`", "to 180"],
        );
    }
    let opt = "[optimize]\ncontroller = \"toy\"\ntrain_samples = 2\ntest_samples = 2\n";
    for v in ["1e308", "1e-320", "11"] {
        refused(
            &format!("{BASE}{opt}initial_step = {v}\n"),
            &["`optimize.initial_step`", "1e-6 to 10"],
        );
        let e = parse(&format!("{BASE}{opt}initial_step = {v}\n")).unwrap_err();
        assert!(!e.contains("000000000"), "{e}");
    }
    parse(&format!("{BASE}{opt}initial_step = 2.0\n")).unwrap();
    for v in ["1e308", "1e-320"] {
        refused(
            &format!("{BASE}{opt}min_delay_margin_ms = {v}\n"),
            &["`optimize.min_delay_margin_ms`", "1e-6 to 1e6"],
        );
    }
    parse(&format!("{BASE}{opt}min_delay_margin_ms = 20\n")).unwrap();
}

#[test]
fn distributions_that_cannot_be_drawn_as_written_are_refused() {
    let p = |line: &str| format!("{BASE}[parameters]\n{line}\n");
    // A value listed twice was silently twice as likely.
    refused(
        &p(r#"wind_side = { dist = "choice", values = ["tail", "tail"] }"#),
        &["`parameters.wind_side.values`", "\"tail\" is listed twice"],
    );
    refused(
        &p(r#"wind_speed = { dist = "choice", values = [3, 3.0] }"#),
        &["3 is listed twice"],
    );
    // Draws of ±∞.
    refused(
        &p(r#"payload_mass = { dist = "log-normal", mu = 1000.0, sigma = 1.0 }"#),
        &["`parameters.payload_mass`", "overflows"],
    );
    refused(
        &p(r#"payload_mass = { dist = "log-normal", mu = 0.0, sigma = 1e308 }"#),
        &["`parameters.payload_mass`", "overflows"],
    );
    refused(
        &p(r#"wind_speed = { dist = "normal", mean = 0.0, std = 1e308 }"#),
        &["`parameters.wind_speed`", "±∞", "min"],
    );
    parse(&p(
        r#"wind_speed = { dist = "normal", mean = 0.0, std = 1e307, min = 0.0, max = 1e308 }"#,
    ))
    .unwrap();
    // Readable numbers.
    refused(
        &p(r#"wind_speed = { dist = "uniform", low = 1e300, high = 1e299 }"#),
        &["low = 1e300, high = 1e299"],
    );
}

/// What the field-chaos test (tests/field_chaos.rs) found taken without a word: a uniform
/// narrower than any range, a log-normal that draws only 0, a weight lost beside a huge one,
/// a tuning of 4.6e18 iterations, and a training set larger than memory holds.
#[test]
fn degenerate_draws_and_endless_tunings_are_refused_by_name() {
    let p = |line: &str| format!("{BASE}[parameters]\n{line}\n");
    for high in ["5e-324", "1e-300"] {
        refused(
            &p(&format!(
                "wind_speed = {{ dist = \"uniform\", low = 0.0, high = {high} }}"
            )),
            &["`parameters.wind_speed`", "is no range", "constant"],
        );
    }
    parse(&p(
        r#"wind_speed = { dist = "uniform", low = 0.0, high = 1e-9 }"#,
    ))
    .unwrap();
    refused(
        &p(r#"payload_mass = { dist = "log-normal", mu = -1e300, sigma = 0.7 }"#),
        &["`parameters.payload_mass`", "mu -1e300", "underflows to 0"],
    );
    parse(&p(
        r#"payload_mass = { dist = "log-normal", mu = -700.0, sigma = 1.0 }"#,
    ))
    .unwrap();
    refused(
        &p(r#"wind_side = { dist = "choice", values = ["none", "tail"], weights = [1e300, 0.4] }"#),
        &[
            "`parameters.wind_side.weights`",
            "weights[1] = 0.4",
            "never be drawn",
        ],
    );
    refused(
        &p(
            r#"wind_side = { dist = "choice", values = ["none", "tail"], weights = [5e-324, 0.4] }"#,
        ),
        &["weights[0] = 5e-324"],
    );
    parse(&p(
        r#"wind_side = { dist = "choice", values = ["none", "tail"], weights = [0.0, 1e14] }"#,
    ))
    .unwrap();
    let opt = "[optimize]\ncontroller = \"toy\"\ntrain_samples = 2\ntest_samples = 2\n";
    for n in ["4611686018427387904", "100001"] {
        refused(
            &format!("{BASE}{opt}max_iterations = {n}\n"),
            &["`optimize.max_iterations`", "at most 100000"],
        );
    }
    parse(&format!("{BASE}{opt}max_iterations = 100000\n")).unwrap();
    // The training set is held whole: 4096 at most (MAX_SAMPLES would be terabytes).
    let train = |n: u64| {
        format!("{BASE}[optimize]\ncontroller = \"toy\"\ntrain_samples = {n}\ntest_samples = 2\n")
    };
    refused(
        &train(4097),
        &["`optimize.train_samples`", "at most 4096", "6.5 GB"],
    );
    parse(&train(4096)).unwrap();
}

fn sim_check(params: &str) -> Result<(), String> {
    let e = SimEvaluator::new(short_base(), Robot::paper(), None).unwrap();
    let text = format!("scenario = \"paper-calm\"\ncontrollers = [\"none\"]\nsamples = 2\nseed = 1\n[parameters]\nwind_side = {{ dist = \"choice\", values = [\"tail\", \"head\"] }}\n{params}\n");
    let spec = SweepSpec::from_toml(&text, &e.parameters()).map_err(|e| e.to_string())?;
    e.check_spec(&spec)
}

#[test]
fn a_distribution_that_can_draw_what_the_scenario_refuses_is_refused_at_the_start() {
    // Two samples happen to draw valid values; sample k of a long sweep would not.
    let e = sim_check(r#"static_friction_torque = { dist = "normal", mean = 1.0, std = 0.25 }"#)
        .unwrap_err();
    assert!(
        e.contains("`parameters.static_friction_torque`")
            && e.contains("-0.5")
            && e.contains("no `min`")
            && e.contains("friction.static_torque"),
        "{e}"
    );
    sim_check(r#"static_friction_torque = { dist = "normal", mean = 1.0, std = 0.25, min = 0.3 }"#)
        .unwrap();
    let e =
        sim_check(r#"wind_speed = { dist = "uniform", low = 0.0, high = 1001.0 }"#).unwrap_err();
    assert!(
        e.contains("`parameters.wind_speed`") && e.contains("1001") && e.contains("wind.speed"),
        "{e}"
    );
    sim_check(r#"wind_speed = { dist = "uniform", low = 0.0, high = 1000.0 }"#).unwrap();
    let e =
        sim_check(r#"payload_mass = { dist = "log-normal", mu = 10.0, sigma = 1.0 }"#).unwrap_err();
    assert!(
        e.contains("`parameters.payload_mass`") && e.contains("e^(mu + 6 sigma)"),
        "{e}"
    );
    let e = sim_check(r#"sensor_noise = { dist = "constant", value = "x" }"#).unwrap_err();
    assert!(
        e.contains("`parameters.sensor_noise`") && e.contains("expected a number"),
        "{e}"
    );
    let e = sim_check(
        r#"sensor_bias = { dist = "normal", mean = 0.0, std = 1e300, min = -1e308, max = 1e308 }"#,
    )
    .unwrap_err();
    assert!(
        e.contains("`parameters.sensor_bias`") && e.contains("-1e308") && !e.contains("00000000"),
        "{e}"
    );
    // The default sweep's distributions pass.
    sim_check(
        r#"static_friction_torque = { dist = "normal", mean = 1.0, std = 0.25, min = 0.3 }
friction_variation = { dist = "uniform", low = 0.0, high = 0.3 }
wind_speed = { dist = "uniform", low = 0.0, high = 12.0 }
turbulence_intensity = { dist = "uniform", low = 0.0, high = 0.2 }
payload_mass = { dist = "log-normal", mu = -1.0, sigma = 0.7 }
sensor_noise = { dist = "uniform", low = 0.0, high = 0.001 }
sensor_bias = { dist = "normal", mean = 0.0, std = 0.0005 }"#,
    )
    .unwrap();
}

/// The toy, refusing one sample's scenario and counting its runs.
struct FailsOn {
    seed: u64,
    runs: AtomicUsize,
}

impl Evaluate for FailsOn {
    type Scenario = Sample;
    type Controller = ToyController;
    fn parameters(&self) -> Vec<String> {
        ToyModel.parameters()
    }
    fn prepare(&self, s: &Sample) -> Result<Sample, String> {
        if s.simulation_seed == self.seed {
            return Err("refused".into());
        }
        ToyModel.prepare(s)
    }
    fn evaluate(&self, s: &Sample, c: &ToyController) -> Result<Metrics, String> {
        self.runs.fetch_add(1, Ordering::Relaxed);
        ToyModel.evaluate(s, c)
    }
}

const TOY: &str = r#"scenario = "toy"
controllers = ["a"]
samples = 2000
seed = 3
[parameters]
wind_speed = { dist = "uniform", low = 0.0, high = 12.0 }
[optimize]
controller = "a"
train_samples = 4
test_samples = 600
max_iterations = 5
"#;

/// One thread, no progress: how these tests run the toy.
const ONE_THREAD: RunOptions = RunOptions {
    jobs: Some(1),
    progress: false,
};

/// The toy spec's one controller, "a".
fn toy_controllers() -> [(String, ToyController); 1] {
    [(
        "a".to_string(),
        ToyController {
            gain: 1.0,
            feedforward: 0.0,
        },
    )]
}

/// `sweep_to_dir` of the toy spec over `model` into a fresh directory `dir`, which must fail:
/// its error.
fn sweep_toy_err<E: Evaluate<Controller = ToyController>>(
    spec: &SweepSpec,
    model: &E,
    dir: &str,
) -> String {
    let dir = TmpPath::fresh("spec-fields", dir);
    sweep_to_dir(
        TOY,
        spec,
        model,
        &toy_controllers(),
        Shard::WHOLE,
        ONE_THREAD,
        &dir,
    )
    .unwrap_err()
    .to_string()
}

/// `optimize` of the toy controller's gain from 1.0 over `model`, which must fail: its error.
fn optimize_toy_err<E: Evaluate<Controller = ToyController>>(
    spec: &SweepSpec,
    settings: &OptimizeSpec,
    model: &E,
) -> String {
    let build = |x: &[f64]| -> Result<ToyController, String> {
        Ok(ToyController {
            gain: x[0],
            feedforward: 0.0,
        })
    };
    optimize(
        spec,
        settings,
        model,
        &["gain".to_string()],
        &[1.0],
        &build,
        ONE_THREAD,
    )
    .unwrap_err()
    .to_string()
}

#[test]
fn a_whole_sweep_checks_every_sample_before_it_runs_any() {
    let spec = parse(TOY).unwrap();
    // The last sample, beyond the first preparation batches: it used to fail after
    // 1 536 samples had run.
    let model = FailsOn {
        seed: draw(&spec, spec.seed, 1999).simulation_seed,
        runs: AtomicUsize::new(0),
    };
    let e = sweep_toy_err(&spec, &model, "checked-first");
    assert!(e.starts_with("sample 1999:"), "{e}");
    assert_eq!(
        model.runs.load(Ordering::Relaxed),
        0,
        "no run before the check"
    );
}

#[test]
fn optimize_checks_its_held_out_set_before_tuning() {
    let spec = parse(TOY).unwrap();
    let settings = spec.optimize.clone().unwrap();
    let model = FailsOn {
        seed: draw(&spec, held_out_seed(spec.seed), 599).simulation_seed,
        runs: AtomicUsize::new(0),
    };
    let e = optimize_toy_err(&spec, &settings, &model);
    assert!(
        e.contains("held-out set") && e.contains("sample 599"),
        "{e}"
    );
    assert_eq!(
        model.runs.load(Ordering::Relaxed),
        0,
        "no tuning before the check"
    );
}

/// A spec or optimize settings built in code (their fields are public) are checked at the
/// library's entry points as a spec file is: nothing runs.
#[test]
fn specs_built_in_code_are_checked_where_they_enter() {
    let model = FailsOn {
        seed: u64::MAX,
        runs: AtomicUsize::new(0),
    };
    let mut spec = parse(TOY).unwrap();
    spec.samples = u64::MAX;
    let e = sweep_toy_err(&spec, &model, "built-in-code");
    assert!(e.contains("`samples`"), "{e}");
    let spec = parse(TOY).unwrap();
    for (edit, key) in [
        (
            (|o: &mut OptimizeSpec| o.max_iterations = u64::MAX) as fn(&mut OptimizeSpec),
            "`optimize.max_iterations`",
        ),
        (|o| o.train_samples = 1 << 40, "`optimize.train_samples`"),
        (|o| o.initial_step = f64::NAN, "`optimize.initial_step`"),
    ] {
        let mut settings = spec.optimize.clone().unwrap();
        edit(&mut settings);
        let e = optimize_toy_err(&spec, &settings, &model);
        assert!(e.contains(key), "{key}: {e}");
    }
    assert_eq!(model.runs.load(Ordering::Relaxed), 0, "nothing ran");
}

/// The TOML reader's own message, as `--set` reports it (without the spec's hints).
fn toml_message(text: &str) -> String {
    let e = toml::from_str::<SweepSpec>(text).expect_err(text);
    antisway_model::plain_toml_message(e.message())
}

#[test]
fn a_distribution_of_the_wrong_form_is_named_as_such() {
    let p = |v: &str| format!("{BASE}[parameters]\nwind_speed = {v}\n");
    for (v, wanted) in [
        ("[]", "expected a distribution table"),
        ("[1, 2]", "got an array"),
        ("3", "got the number 3"),
        ("{ low = 1.0 }", "has no `dist`"),
        ("{ dist = 1 }", "`dist` must be one of the words"),
        ("{ dist = true }", "got `true`"),
        (
            "{ dist = \"uniform\", low = \"x\", high = 1.0 }",
            "expected a number, got string \"x\"",
        ),
        ("{ dist = \"uniform\", low = 0.0 }", "missing field `high`"),
    ] {
        let m = toml_message(&p(v));
        assert!(m.contains(wanted), "{v}: {m}");
        assert!(
            !m.contains("variant identifier") && !m.contains("enum "),
            "{v}: {m}"
        );
        // The spec file's own reading says the same, with its line.
        let e = parse(&p(v)).unwrap_err();
        assert!(
            e.contains("line 6") || e.contains("parameters.wind_speed"),
            "{v}: {e}"
        );
    }
    parse(&p("{ dist = \"uniform\", low = 0.0, high = 1.0 }")).unwrap();
}
