//! Field chaos on the sweep specs: every numeric key of every shipped spec (`sweeps/*.toml`
//! and `sweeps/diagnose/*.toml`; the controller files beside them and in `sweeps/tuned/` are
//! not specs and are skipped), set in turn to each of the testkit's nasty values (signed zeros,
//! the smallest subnormal, huge and tiny magnitudes, NaN, ±∞, the original ×1e6 and ×1e-6,
//! f64's largest and smallest normal, and whole numbers at i64's edges). The keys are the
//! sample count, the seed, `fuzzy_surface_grid`, the safety limits, every distribution's
//! parameters (`weights[i]` included) and the `[optimize]` section's numbers; the optional
//! keys a spec leaves out (`safety.max_swing_angle_deg`, `optimize.min_delay_margin_ms`, a
//! normal's `min` or `max`) are probed the same way, from a plausible value.
//!
//! Each edited spec is read as `antisway sweep` reads it (`crates/antisway/src/cmd/sweep.rs`,
//! `load_with`): `SweepSpec::parse_unchecked` to find the base scenario, the scenario's
//! `SimEvaluator`, `SweepSpec::from_toml` with the evaluator's parameter names, and
//! `SimEvaluator::check_spec`. An accepted spec then has its first samples (at most
//! [`RUN_SAMPLES`]: every case but the `samples` key's own runs with `samples` lowered to
//! that) checked as the sweep checks them (`check_samples`), drawn, and run under the paper's
//! PID (`run_samples`), and aggregated; a spec with `[optimize]` has the first samples of its
//! training and held-out sets checked too. The `samples` key's own values are read and
//! validated only (a sweep of 10¹⁸ samples is not run to find it is too long).
//!
//! A case passes when it is refused with an error naming the key (its dotted path or its
//! last part), with readable numbers (no run of more than [`antisway_testkit::MAX_DIGITS`] digits) and no NaN
//! the spec does not hold; or when it is accepted and every drawn value is finite and every
//! run finishes with finite metrics. It fails on a panic, a hang ([`HANG_LIMIT`]), an error
//! that does not name the key, and on an absurd value accepted without a word: NaN, ±∞, a
//! magnitude of [`ABSURD`] or more, a subnormal or 1e-300 where 0 is refused (a missing
//! floor), or a count (`samples`, `optimize.train_samples`, `optimize.test_samples`,
//! `optimize.max_iterations`) beyond any bound. `FIELD_CHAOS_LIST=1` (with `--nocapture`)
//! prints every case's outcome.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use antisway_control::ControllerKind;
use antisway_model::Robot;
use antisway_sim::{builtin, Scenario};
use antisway_sweep::aggregate::aggregate;
use antisway_sweep::run::{check_samples, draw_samples, run_samples};
use antisway_sweep::seed::held_out_seed;
use antisway_sweep::sim_eval::{SimController, SimEvaluator};
use antisway_sweep::spec::MAX_SAMPLES;
use antisway_sweep::{Evaluate, RunOptions, SweepSpec, Value};
use antisway_testkit::{
    edits, leaf_at, missing_floors, nasty_values, numeric_leaves, refusal_fault, run_cases,
    set_leaf, Findings, Leaf, LeafPath, Number,
};

/// Longest a single case may take before it is reported as a hang.
const HANG_LIMIT: Duration = Duration::from_secs(20);

/// Samples run per accepted case (the spec's `samples` is lowered to this).
const RUN_SAMPLES: u64 = 3;

/// A magnitude no key of a spec may take.
const ABSURD: f64 = 1e300;

/// The count keys whose size is what a sweep or an optimisation costs: each must be bounded.
const COUNTS: [&str; 4] = [
    "samples",
    "optimize.train_samples",
    "optimize.test_samples",
    "optimize.max_iterations",
];

/// Most Nelder–Mead iterations this test takes as bounded: more would be days of tuning.
const MAX_BOUNDED_ITERATIONS: u64 = 1_000_000;

fn sweeps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps")
}

/// The shipped sweep specs: the TOML files of `sweeps/` and its subdirectories that name a
/// base `scenario` (the others are controller files), by their path under `sweeps/`.
fn shipped_specs() -> Vec<(String, String)> {
    let root = sweeps_dir();
    let mut out = Vec::new();
    for dir in ["", "tuned", "diagnose"] {
        let d = root.join(dir);
        let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
            .unwrap_or_else(|e| panic!("{}: {e}", d.display()))
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let doc: toml::Table =
                toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            if doc.contains_key("scenario") && doc.contains_key("controllers") {
                let name = f.strip_prefix(&root).unwrap().display().to_string();
                out.push((name, text));
            }
        }
    }
    out
}

/// One case: a spec with one key set to one value.
struct Case {
    spec: String,
    path: LeafPath,
    value: Number,
    text: String,
}

impl Case {
    fn label(&self) -> String {
        format!("{} {} = {}", self.spec, self.path, self.value)
    }
    /// The key as the spec's messages name it: table keys dotted (an array's element by its
    /// array), and its last part.
    fn key(&self) -> (String, String) {
        (self.path.table_keys(), self.path.last_key())
    }
}

/// The optional keys the spec leaves out, each with a plausible value to scale.
fn absent_leaves(doc: &toml::Value) -> Vec<Leaf> {
    let mut out = Vec::new();
    let mut add = |keys: &[&str], v: f64| {
        let path = LeafPath::of_keys(keys);
        if leaf_at(doc, &path).is_none() {
            out.push(Leaf {
                path,
                value: Number::Float(v),
            });
        }
    };
    add(&["safety", "max_swing_angle_deg"], 2.0);
    if doc.get("optimize").is_some() {
        add(&["optimize", "min_delay_margin_ms"], 20.0);
        add(&["optimize", "initial_step"], 0.5);
    }
    if let Some(toml::Value::Table(params)) = doc.get("parameters") {
        for (name, d) in params {
            if d.get("dist").and_then(|x| x.as_str()) != Some("normal") {
                continue;
            }
            let num = |k: &str| d.get(k).and_then(|x| x.as_float()).unwrap_or(0.0);
            let (mean, std) = (num("mean"), num("std"));
            add(&["parameters", name, "min"], mean - 4.0 * std);
            add(&["parameters", name, "max"], mean + 4.0 * std);
        }
    }
    out
}

fn cases() -> Vec<Case> {
    let specs = shipped_specs();
    assert!(
        specs.len() >= 11,
        "found only {} specs in sweeps/: {:?}",
        specs.len(),
        specs.iter().map(|s| &s.0).collect::<Vec<_>>()
    );
    let samples_key = LeafPath::of_keys(&["samples"]);
    let mut out = Vec::new();
    for (name, text) in specs {
        let doc: toml::Value = toml::from_str(&text).unwrap();
        let mut leaves = numeric_leaves(&doc);
        leaves.extend(absent_leaves(&doc));
        // Every case but the sample count's own runs at most RUN_SAMPLES samples.
        let mut short = doc.clone();
        let n = doc.get("samples").and_then(|v| v.as_integer()).unwrap();
        set_leaf(
            &mut short,
            &samples_key,
            toml::Value::Integer(n.min(RUN_SAMPLES as i64)),
        );
        for leaf in leaves {
            let base = if leaf.path == samples_key {
                &doc
            } else {
                &short
            };
            for e in edits(&name, base, std::slice::from_ref(&leaf), nasty_values) {
                out.push(Case {
                    spec: name.clone(),
                    path: e.path,
                    value: e.value,
                    text: e.text,
                });
            }
        }
    }
    out
}

/// What became of a case.
#[derive(Debug)]
enum Outcome {
    /// Refused, naming the key (the message, for `FIELD_CHAOS_LIST`).
    Refused(String),
    /// Accepted; its samples drew finite values and ran finite (or, for `samples`, accepted
    /// by validation within its bound).
    Accepted,
    Failed(String),
}

fn refused(case: &Case, stage: &str, message: String) -> Outcome {
    let (dotted, last) = case.key();
    match refusal_fault(&message, [&dotted, &last], case.value) {
        Some(why) => Outcome::Failed(format!("{stage} refused it {why}: {message}")),
        None => Outcome::Refused(format!("{stage}: {message}")),
    }
}

/// The evaluators of the shipped specs' base scenarios (built-in names), built once.
type Evaluators = BTreeMap<String, SimEvaluator>;

fn evaluators() -> Evaluators {
    let mut out = BTreeMap::new();
    for (_, text) in shipped_specs() {
        let loose = SweepSpec::parse_unchecked(&text).unwrap();
        if out.contains_key(&loose.scenario) {
            continue;
        }
        let t = builtin::scenario_text(&loose.scenario)
            .unwrap_or_else(|| panic!("`{}` is not a built-in scenario", loose.scenario));
        let base = Scenario::from_toml_str(t).unwrap();
        let e = SimEvaluator::new(base, Robot::paper(), None).unwrap();
        out.insert(loose.scenario, e);
    }
    out
}

fn run_case(evaluators: &Evaluators, case: &Case) -> Outcome {
    let loose = match SweepSpec::parse_unchecked(&case.text) {
        Ok(s) => s,
        Err(e) => return refused(case, "parse_unchecked", e.to_string()),
    };
    let evaluator = &evaluators[&loose.scenario];
    let spec = match SweepSpec::from_toml(&case.text, &evaluator.parameters()) {
        Ok(s) => s,
        Err(e) => return refused(case, "from_toml", e.to_string()),
    };
    if let Err(e) = evaluator.check_spec(&spec) {
        return refused(case, "check_spec", e);
    }
    let (dotted, _) = case.key();
    // A count must have a bound.
    if COUNTS.contains(&dotted.as_str()) {
        let n = match case.value {
            Number::Int(i) => i as f64,
            Number::Float(v) => v,
        };
        let bound = if dotted == "optimize.max_iterations" {
            MAX_BOUNDED_ITERATIONS as f64
        } else {
            MAX_SAMPLES as f64
        };
        if n > bound {
            return Outcome::Failed(format!(
                "accepted {dotted} = {n:e}, beyond any bound (at most {bound:e} is sensible): it would run for ages"
            ));
        }
    }
    if dotted == "samples" {
        return Outcome::Accepted;
    }
    let jobs = Some(1);
    let n = spec.samples.min(RUN_SAMPLES);
    if let Err(e) = check_samples(evaluator, &spec, spec.seed, 0..n, jobs) {
        return refused(case, "check_samples", e.to_string());
    }
    if let Some(o) = &spec.optimize {
        let train = o.train_samples.min(RUN_SAMPLES);
        if let Err(e) = check_samples(evaluator, &spec, spec.seed, 0..train, jobs) {
            return refused(case, "check_samples (training set)", e.to_string());
        }
        let test = o.test_samples.min(RUN_SAMPLES);
        let held_out = held_out_seed(spec.seed);
        if let Err(e) = check_samples(evaluator, &spec, held_out, 0..test, jobs) {
            return refused(case, "check_samples (held-out set)", e.to_string());
        }
    }
    let samples = draw_samples(&spec, spec.seed, 0..n);
    for s in &samples {
        for (name, v) in &s.values {
            if let Value::Number(x) = v {
                if !x.is_finite() {
                    return Outcome::Failed(format!(
                        "sample {} drew {name} = {x}, not finite",
                        s.index
                    ));
                }
            }
        }
    }
    let controllers = [(
        "pid".to_string(),
        SimController::of_kind(ControllerKind::Pid),
    )];
    let options = RunOptions {
        jobs,
        progress: false,
    };
    let records = match run_samples(&spec, evaluator, &controllers, &samples, options) {
        Ok(r) => r,
        Err(e) => return refused(case, "run_samples", e.to_string()),
    };
    let mut run_spec = spec.clone();
    run_spec.controllers = vec!["pid".into()];
    run_spec.samples = n;
    let a = aggregate(&run_spec, &records);
    let figures = a.controllers.iter().flat_map(|c| {
        [
            c.peak_offset_mm.max,
            c.peak_offset_mm.mean,
            c.limit_crossing_rate,
        ]
    });
    if let Some(bad) = figures.into_iter().find(|x| !x.is_finite()) {
        return Outcome::Failed(format!("ran, but its aggregate holds {bad}"));
    }
    // Accepted and ran: an absurd value should not have been.
    if let Number::Float(v) = case.value {
        if !v.is_finite() || v.abs() >= ABSURD {
            return Outcome::Failed(format!(
                "accepted and ran: {} is no sensible value of {dotted} (no bound?)",
                case.value
            ));
        }
    }
    Outcome::Accepted
}

#[test]
fn every_numeric_key_of_every_shipped_spec_set_to_every_nasty_value_is_refused_by_name_or_runs_finite(
) {
    let started = Instant::now();
    let cases = Arc::new(cases());
    let n = cases.len();
    let evaluators = Arc::new(evaluators());
    let run = {
        let evaluators = evaluators.clone();
        run_cases(cases.clone(), HANG_LIMIT, move |c: &Case| {
            run_case(&evaluators, c)
        })
    };
    let workers = run.workers;
    let (mut outcomes, slowest) = run.outcomes(Outcome::Failed);
    let slowest = slowest.unwrap_or((Duration::ZERO, 0));
    // Where 0 is refused, a value that is 0 in all but name must be too.
    let keyed: Vec<((&str, String), Number)> = cases
        .iter()
        .map(|c| ((c.spec.as_str(), c.path.to_string()), c.value))
        .collect();
    let floors = missing_floors(
        &keyed,
        |i| matches!(outcomes[i], Outcome::Refused(_)),
        |i| matches!(outcomes[i], Outcome::Accepted),
    );
    for i in floors {
        outcomes[i] = Outcome::Failed(format!(
            "accepted, though {} = 0 is refused: a value this small is 0 in all but name (no floor?)",
            cases[i].path
        ));
    }
    let mut findings = Findings::new();
    let (mut refused, mut accepted) = (0, 0);
    let list = std::env::var_os("FIELD_CHAOS_LIST").is_some();
    for (case, what) in cases.iter().zip(&outcomes) {
        if list {
            let shown = match what {
                Outcome::Refused(message) => format!("refused: {message}"),
                Outcome::Accepted => "accepted, ran finite".into(),
                Outcome::Failed(why) => format!("FAILED: {why}"),
            };
            eprintln!("{}: {shown}", case.label());
        }
        match what {
            Outcome::Refused(_) => refused += 1,
            Outcome::Accepted => accepted += 1,
            Outcome::Failed(why) => findings.note(case.label(), why),
        }
    }
    let specs: BTreeSet<&str> = cases.iter().map(|c| c.spec.as_str()).collect();
    eprintln!(
        "field chaos: {n} cases ({} specs) in {:.1} s on {workers} threads: {refused} refused by name, {accepted} accepted and ran finite, {} failed; slowest {:.2} s ({})",
        specs.len(),
        started.elapsed().as_secs_f64(),
        findings.len(),
        slowest.0.as_secs_f64(),
        cases[slowest.1].label()
    );
    findings.assert_none();
}
