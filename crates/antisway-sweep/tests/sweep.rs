//! The sweep machinery on the toy model: spec errors, determinism, sharding and merging.

use std::path::{Path, PathBuf};

use antisway_sweep::toy::{ToyController, ToyModel};
use antisway_sweep::{
    merge, sweep_to_dir, Evaluate, Metrics, RunOptions, Shard, SpecError, SweepSpec,
};

const SPEC: &str = r#"
scenario = "toy"
controllers = ["none", "gain2"]
samples = 40
seed = 11

[safety]
max_peak_offset_mm = 30.0

[parameters]
static_friction_torque = { dist = "normal", mean = 1.0, std = 0.3, min = 0.0 }
wind_speed = { dist = "uniform", low = 0.0, high = 12.0 }
wind_side = { dist = "choice", values = ["tail", "head"] }
payload_mass = { dist = "log-normal", mu = 0.0, sigma = 0.5 }
"#;

fn known() -> Vec<String> {
    ToyModel.parameters()
}

fn parse(text: &str) -> Result<SweepSpec, SpecError> {
    SweepSpec::from_toml(text, &known())
}

fn controllers() -> Vec<(String, ToyController)> {
    vec![
        (
            "none".into(),
            ToyController {
                gain: 0.0,
                feedforward: 0.0,
            },
        ),
        (
            "gain2".into(),
            ToyController {
                gain: 2.0,
                feedforward: 0.0,
            },
        ),
    ]
}

#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

/// A fresh directory of the test's own, removed when the test passes.
fn tmp(name: &str) -> TmpPath {
    TmpPath::fresh("sweep-test", name)
}

fn run(spec_text: &str, shard: Shard, jobs: usize, out: &Path) {
    run_on(&ToyModel, spec_text, shard, jobs, out)
}

fn run_on<E: Evaluate<Controller = ToyController>>(
    model: &E,
    spec_text: &str,
    shard: Shard,
    jobs: usize,
    out: &Path,
) {
    let spec = parse(spec_text).unwrap();
    let opts = RunOptions {
        jobs: Some(jobs),
        progress: false,
    };
    sweep_to_dir(spec_text, &spec, model, &controllers(), shard, opts, out).unwrap();
}

/// The toy as a whole crossing: each run also reports the two arms' peaks (the second
/// arm's a seeded fraction of the first's, so that either may be the larger).
struct ToyWholeCrossing;

impl Evaluate for ToyWholeCrossing {
    type Scenario = <ToyModel as Evaluate>::Scenario;
    type Controller = ToyController;

    fn parameters(&self) -> Vec<String> {
        ToyModel.parameters()
    }
    fn prepare(&self, s: &antisway_sweep::Sample) -> Result<Self::Scenario, String> {
        ToyModel.prepare(s)
    }
    fn evaluate(&self, s: &Self::Scenario, c: &ToyController) -> Result<Metrics, String> {
        let mut m = ToyModel.evaluate(s, c)?;
        let k = 0.5 + (s.simulation_seed % 1000) as f64 / 1000.0;
        m.phase_peaks = Some(if k < 1.0 {
            [m.peak_offset, k * m.peak_offset]
        } else {
            [m.peak_offset / k, m.peak_offset]
        });
        Ok(m)
    }
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn shards_merged_equal_the_unsharded_sweep_byte_for_byte() {
    let whole = tmp("whole");
    run(SPEC, Shard::WHOLE, 2, &whole);
    let shards: Vec<TmpPath> = (1..=3).map(|k| tmp(&format!("shard{k}"))).collect();
    let dirs: Vec<PathBuf> = shards.iter().map(|d| d.to_path_buf()).collect();
    // Shards run with different thread counts, and are merged out of order.
    for (k, d) in dirs.iter().enumerate() {
        run(
            SPEC,
            Shard {
                index: k as u64 + 1,
                count: 3,
            },
            k + 1,
            d,
        );
    }
    let merged = tmp("merged");
    let reversed: Vec<PathBuf> = dirs.iter().rev().cloned().collect();
    merge(&reversed, &merged).unwrap();
    for f in ["samples.csv", "aggregate.json", "spec.toml"] {
        assert_eq!(bytes(&whole.join(f)), bytes(&merged.join(f)), "{f} differs");
    }
    // The shards really split the work: each holds a third of the rows.
    let rows = |d: &Path| {
        String::from_utf8(bytes(&d.join("samples.csv")))
            .unwrap()
            .lines()
            .count()
            - 1
    };
    assert_eq!(rows(&whole), 80);
    assert_eq!(
        dirs.iter().map(|d| rows(d)).collect::<Vec<_>>(),
        vec![26, 26, 28]
    );
}

/// The same with the phase columns of a whole crossing: they survive shard and merge, and
/// the aggregate has each arm's statistics.
#[test]
fn a_whole_crossings_shards_merged_equal_its_unsharded_sweep() {
    let whole = tmp("phases-whole");
    run_on(&ToyWholeCrossing, SPEC, Shard::WHOLE, 2, &whole);
    let shards: Vec<TmpPath> = (1..=3).map(|k| tmp(&format!("phases-shard{k}"))).collect();
    let dirs: Vec<PathBuf> = shards.iter().map(|d| d.to_path_buf()).collect();
    for (k, d) in dirs.iter().enumerate() {
        let shard = Shard {
            index: k as u64 + 1,
            count: 3,
        };
        run_on(&ToyWholeCrossing, SPEC, shard, 1, d);
    }
    let merged = tmp("phases-merged");
    merge(&dirs, &merged).unwrap();
    for f in ["samples.csv", "aggregate.json", "spec.toml"] {
        assert_eq!(bytes(&whole.join(f)), bytes(&merged.join(f)), "{f} differs");
    }
    let csv = String::from_utf8(bytes(&whole.join("samples.csv"))).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with("peak_offset_rear_phase_mm,peak_offset_forearm_phase_mm"));
    let a: serde_json::Value =
        serde_json::from_slice(&bytes(&whole.join("aggregate.json"))).unwrap();
    let forearm_peaks = a["controllers"][0]["phases"]["runs_peaking_in_forearm_phase"]
        .as_u64()
        .unwrap();
    assert!(forearm_peaks > 0 && forearm_peaks < 40, "{forearm_peaks}");
    // The toy as one phase has none of it.
    let one = tmp("phases-one");
    run(SPEC, Shard::WHOLE, 2, &one);
    let csv = String::from_utf8(bytes(&one.join("samples.csv"))).unwrap();
    assert!(!csv.contains("phase"));
    let a: serde_json::Value = serde_json::from_slice(&bytes(&one.join("aggregate.json"))).unwrap();
    assert!(a["controllers"][0].get("phases").is_none());
}

#[test]
fn thread_count_does_not_change_results() {
    let one = tmp("jobs1");
    let two = tmp("jobs2");
    let four = tmp("jobs4");
    run(SPEC, Shard::WHOLE, 1, &one);
    run(SPEC, Shard::WHOLE, 2, &two);
    run(SPEC, Shard::WHOLE, 4, &four);
    for f in ["samples.csv", "aggregate.json"] {
        assert_eq!(bytes(&one.join(f)), bytes(&two.join(f)));
        assert_eq!(bytes(&one.join(f)), bytes(&four.join(f)));
    }
}

#[test]
fn another_seed_gives_other_samples() {
    let a = tmp("seed-a");
    let b = tmp("seed-b");
    run(SPEC, Shard::WHOLE, 2, &a);
    run(&SPEC.replace("seed = 11", "seed = 12"), Shard::WHOLE, 2, &b);
    assert_ne!(bytes(&a.join("samples.csv")), bytes(&b.join("samples.csv")));
}

#[test]
fn every_controller_sees_the_same_samples() {
    let d = tmp("crn");
    run(SPEC, Shard::WHOLE, 2, &d);
    let (_, records) = antisway_sweep::record::read_csv(&d.join("samples.csv")).unwrap();
    assert_eq!(records.len(), 80);
    for pair in records.chunks(2) {
        assert_eq!(pair[0].sample, pair[1].sample);
        assert_eq!(
            (pair[0].controller.as_str(), pair[1].controller.as_str()),
            ("none", "gain2")
        );
        assert_eq!(pair[0].parameters, pair[1].parameters);
        assert_eq!(pair[0].simulation_seed, pair[1].simulation_seed);
        // Same scenario, more gain: a smaller peak on the toy model.
        assert!(pair[1].peak_offset_mm < pair[0].peak_offset_mm);
    }
}

#[test]
fn aggregate_counts_limit_crossings_and_orders_quantiles() {
    let d = tmp("agg");
    run(SPEC, Shard::WHOLE, 2, &d);
    let text = String::from_utf8(bytes(&d.join("aggregate.json"))).unwrap();
    let a: antisway_sweep::Aggregate = serde_json::from_str(&text).unwrap();
    assert_eq!(a.controllers.len(), 2);
    let (_, records) = antisway_sweep::record::read_csv(&d.join("samples.csv")).unwrap();
    for c in &a.controllers {
        let crossing = records
            .iter()
            .filter(|r| r.controller == c.controller && r.peak_offset_mm > 30.0)
            .count() as u64;
        assert_eq!(c.limit_crossings, crossing);
        assert_eq!(c.runs, 40);
        let q = &c.peak_offset_mm;
        assert!(q.p50 <= q.p90 && q.p90 <= q.p95 && q.p95 <= q.p99 && q.p99 <= q.max);
        let [lo, hi] = c.limit_crossing_rate_ci95;
        assert!(lo <= c.limit_crossing_rate && c.limit_crossing_rate <= hi);
    }
    // The toy's uncontrolled runs do cross 30 mm sometimes, the controlled ones less often.
    assert!(a.controllers[0].limit_crossings > a.controllers[1].limit_crossings);
}

#[test]
fn sampled_values_follow_their_distributions() {
    let spec = parse(&SPEC.replace("samples = 40", "samples = 4000")).unwrap();
    let samples = antisway_sweep::run::draw_samples(&spec, spec.seed, 0..4000);
    let nums = |name: &str| -> Vec<f64> {
        samples
            .iter()
            .map(|s| s.number(name).unwrap().unwrap())
            .collect()
    };
    let wind = nums("wind_speed");
    assert!(wind.iter().all(|w| (0.0..12.0).contains(w)));
    let mean_wind = wind.iter().sum::<f64>() / wind.len() as f64;
    assert!((mean_wind - 6.0).abs() < 0.3, "{mean_wind}");
    let friction = nums("static_friction_torque");
    assert!(
        friction.iter().all(|f| *f >= 0.0),
        "truncation at min = 0 must hold"
    );
    let mut mass = nums("payload_mass");
    mass.sort_by(f64::total_cmp);
    let median = mass[2000];
    assert!(
        (median - 1.0).abs() < 0.05,
        "log-normal median e^0 = 1, got {median}"
    );
    let tails = samples
        .iter()
        .filter(|s| s.get("wind_side") == Some(&antisway_sweep::Value::Text("tail".into())))
        .count();
    assert!((1800..2200).contains(&tails), "{tails}");
}

#[test]
fn bad_specs_get_errors_naming_the_field() {
    let cases: [(&str, &str); 15] = [
        (
            r#"wind_speed = { dist = "uniform", low = 0.0, high = 12.0 }"#,
            "",
        ),
        (
            r#"wind_speeed = { dist = "uniform", low = 0.0, high = 12.0 }"#,
            "parameters.wind_speeed`: unknown parameter",
        ),
        (
            r#"wind_speed = { dist = "normal", mean = 1.0, std = -0.5 }"#,
            "parameters.wind_speed.std`: a standard deviation cannot be negative",
        ),
        (
            r#"wind_speed = { dist = "log-normal", mu = 1.0, sigma = -1.0 }"#,
            "sigma`: a standard deviation cannot be negative",
        ),
        (
            r#"wind_speed = { dist = "uniform", low = 5.0, high = 1.0 }"#,
            "low < high",
        ),
        (
            r#"wind_speed = { dist = "uniform", low = 0.0, hihg = 1.0 }"#,
            "unknown field `hihg`",
        ),
        (
            r#"wind_speed = { dist = "gamma", k = 1.0 }"#,
            "unknown value `gamma`",
        ),
        (
            r#"wind_side = { dist = "choice", values = [] }"#,
            "list at least one value",
        ),
        // rand's weighted index would panic on a sum that overflows.
        (
            r#"wind_side = { dist = "choice", values = ["tail", "head"], weights = [1e308, 1e308] }"#,
            "weights`: their sum overflows f64",
        ),
        // high − low overflowing would have drawn `low` every time.
        (
            r#"wind_speed = { dist = "uniform", low = -1e308, high = 1e308 }"#,
            "high − low overflows f64",
        ),
        // A window 1e-10 wide at 2σ holds ~6e-12 of the mass: redrawing would give up and
        // clamp.
        (
            r#"wind_speed = { dist = "normal", mean = 1.0, std = 0.25, min = 1.5, max = 1.5000000001 }"#,
            "holds only",
        ),
        // Within 3σ and wide enough: accepted.
        (
            r#"wind_speed = { dist = "normal", mean = 1.0, std = 0.25, min = 1.5, max = 1.6 }"#,
            "",
        ),
        // A value that is neither a number nor a word is named as such (serde's untagged
        // enum said "data did not match any variant").
        (
            r#"wind_side = { dist = "choice", values = ["none", true] }"#,
            "expected a number (SI units) or a quoted word such as \"tail\", got boolean `true`",
        ),
        // Whole numbers are numbers.
        (r#"wind_speed = { dist = "choice", values = [3, 4.5] }"#, ""),
        (r#"wind_speed = { dist = "constant", value = 7 }"#, ""),
    ];
    for (param, expected) in cases {
        let text = format!("scenario = \"toy\"\ncontrollers = [\"none\"]\nsamples = 5\nseed = 1\n[parameters]\n{param}\n");
        match parse(&text) {
            Ok(_) => assert!(expected.is_empty(), "{param} was accepted"),
            Err(e) => {
                let msg = e.to_string();
                assert!(
                    !expected.is_empty() && msg.contains(expected),
                    "{param}: {msg}"
                );
            }
        }
    }
    let base = "scenario = \"toy\"\ncontrollers = [\"none\"]\nsamples = 5\nseed = 1\n";
    let e = parse(&base.replace("samples = 5", "samples = 0"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`samples`: must be at least 1"), "{e}");
    // Too many to hold: an error, not a 40 GB allocation.
    let e = parse(&base.replace("samples = 5", "samples = 1000000000"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`samples`: 1000000000 is more than one sweep holds"),
        "{e}"
    );
    let e = parse(&format!("{base}colour = 3\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `colour`"), "{e}");
    let e = parse(&format!("{base}[parameters]\nextra_key = 3\n"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("parameters.extra_key") && e.contains("distribution table"),
        "{e}"
    );
    let e = parse(&base.replace("[\"none\"]", "[]"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("controllers"), "{e}");
}

#[test]
fn merge_refuses_incomplete_or_mismatched_shards() {
    let (m1, m2, m3) = (tmp("m1"), tmp("m2"), tmp("m3-other"));
    let (a, b, c) = (m1.to_path_buf(), m2.to_path_buf(), m3.to_path_buf());
    run(SPEC, Shard { index: 1, count: 3 }, 1, &a);
    run(SPEC, Shard { index: 2, count: 3 }, 1, &b);
    let e = merge(&[a.clone(), b.clone()], &tmp("m-out"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("shards missing: 3/3"), "{e}");
    run(
        &SPEC.replace("seed = 11", "seed = 99"),
        Shard { index: 3, count: 3 },
        1,
        &c,
    );
    let e = merge(&[a.clone(), b.clone(), c], &tmp("m-out"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("different spec"), "{e}");
    let e = merge(&[a.clone(), a.clone(), b.clone()], &tmp("m-out"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard 1/3 was given twice"), "{e}");
    // Writing the merge into a shard would overwrite what is being merged.
    let e = merge(&[a.clone(), b.clone()], &a).unwrap_err().to_string();
    assert!(e.contains("is one of the shard directories"), "{e}");
    let not_a_shard = tmp("m-not-a-shard");
    std::fs::create_dir_all(&not_a_shard).unwrap();
    let e = merge(&[a.clone(), not_a_shard.to_path_buf()], &tmp("m-out"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("is not a shard directory"), "{e}");
    let e = merge(&[a.clone(), tmp("m-missing").to_path_buf()], &tmp("m-out"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("does not exist"), "{e}");
    // Many missing slices: ten named and the rest counted (every one was listed).
    let d = tmp("m-many");
    run(
        SPEC,
        Shard {
            index: 1,
            count: 50,
        },
        1,
        &d,
    );
    let e = merge(&[d.to_path_buf()], &tmp("m-out"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("shards missing: 2/50, 3/50") && e.contains("11/50, and 39 more"),
        "{e}"
    );
}

/// A shard whose files were edited after it ran is refused, whatever was edited: the
/// manifest's numbers (a count of 0 divided by zero before), or a row of samples.csv.
#[test]
fn merge_refuses_edited_shards() {
    let shards: Vec<TmpPath> = (1..=2).map(|k| tmp(&format!("edit{k}"))).collect();
    let dirs: Vec<PathBuf> = shards.iter().map(|d| d.to_path_buf()).collect();
    for (k, d) in dirs.iter().enumerate() {
        run(
            SPEC,
            Shard {
                index: k as u64 + 1,
                count: 2,
            },
            1,
            d,
        );
    }
    assert!(merge(&dirs, &tmp("edit-out")).is_ok());
    let manifest = dirs[0].join("shard.json");
    let good = std::fs::read_to_string(&manifest).unwrap();
    for (from, to, expected) in [
        ("\"count\": 2", "\"count\": 0", "`shard` says 1/2 but"),
        ("\"index\": 1", "\"index\": 0", "`shard` says 1/2 but"),
        (
            "\"shard\": \"1/2\"",
            "\"shard\": \"7/9\"",
            "`shard` says 7/9 but",
        ),
        (
            "\"shard\": \"1/2\"",
            "\"shard\": \"0/2\"",
            "K counts from 1",
        ),
    ] {
        assert!(good.contains(from), "{good}");
        std::fs::write(&manifest, good.replace(from, to)).unwrap();
        let e = merge(&dirs, &tmp("edit-out")).unwrap_err().to_string();
        assert!(e.contains(expected), "{to}: {e}");
    }
    std::fs::write(&manifest, &good).unwrap();
    let csv = dirs[1].join("samples.csv");
    let rows = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = rows.lines().collect();
    let edit = |f: &dyn Fn(&mut Vec<String>)| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        f(&mut l);
        std::fs::write(&csv, l.join("\n") + "\n").unwrap();
        merge(&dirs, &tmp("edit-out")).unwrap_err().to_string()
    };
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let set = |l: &mut Vec<String>, row: usize, c: usize, v: &str| {
        let mut cells: Vec<String> = l[row].split(',').map(String::from).collect();
        cells[c] = v.into();
        l[row] = cells.join(",");
    };
    let e = edit(&|l| l.swap(1, 2));
    assert!(e.contains("should come next"), "{e}");
    let e = edit(&|l| set(l, 1, col("peak_offset_mm"), "NaN"));
    assert!(e.contains("a metric is negative or not finite"), "{e}");
    let e = edit(&|l| set(l, 1, col("simulation_seed"), "1"));
    assert!(e.contains("not those the spec draws"), "{e}");
    let e = edit(&|l| set(l, 1, col("wind_side"), "sideways"));
    assert!(e.contains("not those the spec draws"), "{e}");
    let limit = col("limit_crossed");
    let flipped = if lines[1].split(',').nth(limit) == Some("1") {
        "0"
    } else {
        "1"
    };
    let e = edit(&|l| set(l, 1, limit, flipped));
    assert!(e.contains("`limit_crossed` is"), "{e}");
    assert!(
        e.contains("samples.csv was changed after the shard ran"),
        "{e}"
    );
    std::fs::write(&csv, &rows).unwrap();
    assert!(merge(&dirs, &tmp("edit-out")).is_ok());
}

#[test]
fn a_bad_draw_names_its_sample_and_stops_every_shard() {
    // A friction torque drawn negative is refused by the model, and the sweep says where.
    let text = SPEC
        .replace(", min = 0.0", "")
        .replace("std = 0.3", "std = 3.0");
    let spec = parse(&text).unwrap();
    let opts = RunOptions {
        jobs: Some(1),
        progress: false,
    };
    let run = |shard: Shard, dir: &str| {
        sweep_to_dir(
            &text,
            &spec,
            &ToyModel,
            &controllers(),
            shard,
            opts,
            &tmp(dir),
        )
        .expect_err("some friction draw is negative")
        .to_string()
    };
    let e = run(Shard::WHOLE, "fail");
    assert!(
        e.starts_with("sample ") && e.contains("static_friction_torque must be ≥ 0"),
        "{e}"
    );
    assert!(
        e.contains("sampled ") && e.contains("min = 0.0"),
        "names the draw and the fix: {e}"
    );
    // A shard checks all samples, so even the shard without the bad draw refuses to start.
    let bad: u64 = e
        .split_whitespace()
        .nth(1)
        .unwrap()
        .trim_end_matches(':')
        .parse()
        .unwrap();
    let other = if bad < 20 {
        Shard { index: 2, count: 2 }
    } else {
        Shard { index: 1, count: 2 }
    };
    let e2 = run(other, "fail2");
    assert!(e2.contains("static_friction_torque must be ≥ 0"), "{e2}");
}

#[test]
fn batched_preparation_gives_the_records_of_preparing_everything_at_once() {
    // More samples than one preparation batch, so run_samples goes through three batches.
    use antisway_sweep::run::{
        draw_samples, prepare_samples, run_prepared, run_samples, PREPARE_BATCH,
    };
    let n = 2 * PREPARE_BATCH + 37;
    let text = SPEC.replace("samples = 40", &format!("samples = {n}"));
    let spec = parse(&text).unwrap();
    let samples = draw_samples(&spec, spec.seed, 0..n as u64);
    let opts = RunOptions {
        jobs: Some(2),
        progress: false,
    };
    let batched = run_samples(&spec, &ToyModel, &controllers(), &samples, opts).unwrap();
    let all = prepare_samples(&ToyModel, &samples, Some(2)).unwrap();
    let at_once = run_prepared(&spec, &ToyModel, &controllers(), &samples, &all, opts).unwrap();
    assert_eq!(batched.len(), n * 2);
    assert_eq!(format!("{batched:?}"), format!("{at_once:?}"));
}
