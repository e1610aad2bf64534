//! The command-line overrides of a spec (`--samples`, `--seed`, `--controller`, `--set`, and
//! `optimize`'s): the spec that runs is the one written to DIR/spec.toml, a sample is the same
//! whatever the number of samples, and bad values exit non-zero naming the option.
use std::path::Path;
mod common;
use common::antisway;

fn tmp(name: &str) -> common::TmpPath {
    common::fresh_tmp("sweep-cli", name)
}

/// `antisway sweep SPEC --quiet --out OUT EXTRA…` (must succeed): its samples.csv.
fn run_sweep(spec: &str, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["sweep", spec, "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (ok, _, err) = antisway(&args);
    assert!(ok, "{err}");
    std::fs::read_to_string(out.join("samples.csv")).unwrap()
}

fn sweep(samples: &str, out: &Path) -> String {
    run_sweep(
        "sweeps/default.toml",
        out,
        &[
            "--samples",
            samples,
            "--seed",
            "7",
            "--controller",
            "pid",
            "--jobs",
            "1",
        ],
    )
}

#[test]
fn overrides_run_the_spec_they_write() {
    let (two, three) = (tmp("two"), tmp("three"));
    let rows2 = sweep("2", &two);
    let rows3 = sweep("3", &three);
    // One row per sample under the one controller asked for, after the header.
    let lines2: Vec<&str> = rows2.lines().collect();
    let lines3: Vec<&str> = rows3.lines().collect();
    assert_eq!(lines2.len(), 3, "{rows2}");
    assert_eq!(lines3.len(), 4, "{rows3}");
    assert!(lines2[1..].iter().all(|l| l.contains(",pid,")), "{rows2}");
    // Sample k is the same whatever the number of samples.
    assert_eq!(lines2[..], lines3[..3]);
    // The spec that ran, with the overrides in it and saying so.
    let spec = std::fs::read_to_string(two.join("spec.toml")).unwrap();
    // (The spec's path canonical, so that however it was spelled the text is the same.)
    let first = spec.lines().next().unwrap();
    assert!(
        first.starts_with("# /")
            && first.contains("/sweeps/default.toml with --samples 2 --seed 7 --controller pid"),
        "{first}"
    );
    assert!(spec.contains("samples = 2"), "{spec}");
    assert!(spec.contains("seed = 7"), "{spec}");
    assert!(spec.contains("controllers = [\"pid\"]"), "{spec}");
    // It runs as a spec of its own, to the same rows.
    let again = tmp("again");
    assert_eq!(
        run_sweep(two.join("spec.toml").to_str().unwrap(), &again, &[]),
        rows2
    );
}

#[test]
fn bad_overrides_name_the_option() {
    let (ok, _, err) = antisway(&["sweep", "sweeps/default.toml", "--samples", "0"]);
    assert!(!ok);
    assert!(err.contains("--samples"), "{err}");
    let (ok, _, err) = antisway(&[
        "sweep",
        "sweeps/default.toml",
        "--samples",
        "1",
        "--controller",
        "no_such_controller.toml",
    ]);
    assert!(!ok);
    assert!(err.contains("no_such_controller.toml"), "{err}");
    // A whole number beyond TOML's says so (the reader said "u64 value was too large").
    let (ok, _, err) = antisway(&[
        "sweep",
        "sweeps/default.toml",
        "--set",
        "samples=18446744073709551615",
    ]);
    assert!(
        !ok && err.contains("is beyond TOML's whole numbers (at most 9223372036854775807)"),
        "{err}"
    );
}

/// A count option given a negative number, a fraction or too large a number says the range
/// the command takes, in one wording for every command (clap read `-1` as an unknown option
/// and advised `-- -1`, and gave each limit in its own integer type, e.g. u64's 2⁶⁴ − 1 for
/// a sample count that stops at 10⁸).
#[test]
fn count_options_name_the_range_they_take() {
    for (args, says) in [
        (
            &["sweep", "sweeps/default.toml", "--samples", "-1"][..],
            "'--samples <SAMPLES>': expected a whole number from 1 to 100000000",
        ),
        (
            &["sweep", "sweeps/default.toml", "--samples", "200000000"][..],
            "expected a whole number from 1 to 100000000",
        ),
        (
            &["sweep", "sweeps/default.toml", "--samples", "1.5"][..],
            "expected a whole number from 1 to 100000000",
        ),
        (
            &["sweep", "sweeps/default.toml", "--jobs", "0"][..],
            "'--jobs <JOBS>': expected a whole number from 1 to 1024",
        ),
        (
            &["sweep", "sweeps/default.toml", "--seed", "-5"][..],
            "'--seed <SEED>': expected a whole number from 0 to 9223372036854775807",
        ),
        (
            &["optimize", "sweeps/optimize.toml", "--test-samples", "-2"][..],
            "expected a whole number from 1 to 100000000",
        ),
        (
            &["tune", "--max-iters", "-1"][..],
            "'--max-iters <MAX_ITERS>': expected a whole number from 1",
        ),
        (
            &["reproduce", "--csv-every", "-3"][..],
            "'--csv-every <CSV_EVERY>': expected a whole number from 1 to 4294967295",
        ),
        (
            &["board-sim", "--pty", "--telemetry-every", "0"][..],
            "expected a whole number from 1 to 4294967295",
        ),
    ] {
        let (ok, _, err) = antisway(args);
        assert!(!ok, "{args:?} was accepted");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!err.contains("-- -"), "{args:?}: clap's tip again: {err}");
    }
    // A negative float still reaches its option's own check.
    let (ok, _, err) = antisway(&["hil", "--udp", "127.0.0.1:9", "--duration", "-1"]);
    assert!(!ok);
    assert!(err.contains("--duration -1: must be a positive"), "{err}");
}

/// A spec written with overrides names the directory its relative files start from
/// (`base_dir`), so it re-runs from its output directory to the same rows and labels.
#[test]
fn a_written_spec_keeps_its_relative_files() {
    let root = tmp("relative");
    let src = root.join("src");
    std::fs::create_dir_all(src.join("ctl")).unwrap();
    std::fs::copy(
        "../../controllers/paper_pid.toml",
        src.join("ctl/my_pid.toml"),
    )
    .unwrap();
    std::fs::write(
        src.join("spec.toml"),
        r#"scenario = "paper-calm"
controllers = ["ctl/my_pid.toml"]
samples = 3
seed = 1
[parameters]
static_friction_torque = { dist = "uniform", low = 0.8, high = 1.2 }
"#,
    )
    .unwrap();
    let (first, again) = (root.join("first"), root.join("again"));
    let run =
        |spec: &Path, out: &Path, extra: &[&str]| run_sweep(spec.to_str().unwrap(), out, extra);
    // The controller again from the command line, by its absolute path (the temporary
    // directory is not under the current one): written relative to the spec's directory, so
    // that its label is the spec's own name for it.
    let cli = src.join("ctl/my_pid.toml");
    let rows = run(
        &src.join("spec.toml"),
        &first,
        &["--samples", "2", "--controller", cli.to_str().unwrap()],
    );
    let written = std::fs::read_to_string(first.join("spec.toml")).unwrap();
    let base = std::fs::canonicalize(&src).unwrap();
    assert!(
        written.contains(&format!("base_dir = \"{}\"", base.display())),
        "{written}"
    );
    assert!(
        written.contains("controllers = [\"ctl/my_pid.toml\"]"),
        "{written}"
    );
    assert_eq!(rows.lines().count(), 3, "{rows}");
    assert!(
        rows.lines()
            .skip(1)
            .all(|l| l.contains(",ctl/my_pid.toml,")),
        "{rows}"
    );
    assert_eq!(run(&first.join("spec.toml"), &again, &[]), rows);
}

/// `antisway optimize SPEC --jobs 1 --out OUT EXTRA…` (must succeed): its stderr and
/// OUT/tuned_controller.toml.
fn optimize_ok(spec: &str, out: &Path, extra: &[&str]) -> (String, String) {
    let mut args = vec![
        "optimize",
        spec,
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (ok, _, err) = antisway(&args);
    assert!(ok, "{err}");
    let tuned = std::fs::read_to_string(out.join("tuned_controller.toml")).unwrap();
    (err, tuned)
}

/// `antisway optimize`'s overrides go into the spec it writes beside the tuned controller,
/// and that spec repeats the run.
#[test]
fn optimize_overrides_are_written_and_repeat_the_run() {
    let (first, again) = (tmp("optimize-first"), tmp("optimize-again"));
    let run = |spec: &str, out: &Path, extra: &[&str]| {
        let (err, tuned) = optimize_ok(spec, out, extra);
        // The spec's sweep settings are not run, and it says so (they were read and unused).
        assert!(
            err.contains(
                "`samples` = 30 and `controllers` are what `antisway sweep` of this spec runs"
            ),
            "{err}"
        );
        let report = std::fs::read_to_string(out.join("optimize.json")).unwrap();
        (tuned, report)
    };
    let (tuned, report) = run(
        "sweeps/optimize.toml",
        &first,
        &[
            "--train-samples",
            "2",
            "--test-samples",
            "1",
            "--max-iterations",
            "1",
            "--seed",
            "3",
        ],
    );
    let spec = std::fs::read_to_string(first.join("spec.toml")).unwrap();
    for s in [
        "train_samples = 2",
        "test_samples = 1",
        "max_iterations = 1",
        "seed = 3",
    ] {
        assert!(spec.contains(s), "{s} not in {spec}");
    }
    let header = tuned.lines().next().unwrap();
    assert!(
        header.contains("--train-samples 2 --test-samples 1 --max-iterations 1"),
        "{header}"
    );
    assert!(report.contains("\"train_samples\": 2"), "{report}");
    let (tuned2, report2) = run(first.join("spec.toml").to_str().unwrap(), &again, &[]);
    // The same result; only the first comment line names the command that made it.
    let body = |t: &str| t.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&tuned2), body(&tuned));
    assert_eq!(report2, report);
}

/// A sweep into a directory that holds an earlier run's results replaces them: a shard's
/// shard.json left beside a whole sweep made `sweep merge` take the whole sweep for that
/// shard, and a whole sweep's aggregate.json and figures stayed beside a later shard.
#[test]
fn a_sweep_replaces_an_earlier_runs_files() {
    let out = tmp("replaces-earlier");
    let o = out.to_str().unwrap();
    let run = |shard: Option<&str>| {
        let mut args = vec![
            "sweep",
            "sweeps/default.toml",
            "--samples",
            "2",
            "--controller",
            "none",
            "--quiet",
            "--out",
            o,
        ];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        let (ok, _, err) = antisway(&args);
        assert!(ok, "{err}");
        err
    };
    let err = run(Some("1/2"));
    assert!(out.join("shard.json").is_file());
    // The spec tabulates fuzzy schedules, and `none` has none: said, not passed over.
    assert!(
        err.contains("`fuzzy_surface_grid` is not used: no controller of this sweep schedules"),
        "{err}"
    );
    let err = run(None);
    assert!(
        !out.join("shard.json").exists(),
        "a stale shard.json stayed"
    );
    assert!(
        err.contains("note: removed an earlier run's shard.json from"),
        "{err}"
    );
    let (ok, _, err) = antisway(&["sweep", "merge", o, "--out", &format!("{o}-merged")]);
    assert!(!ok && err.contains("is not a shard directory"), "{err}");
    let err = run(Some("2/2"));
    for f in [
        "aggregate.json",
        "peak_offset_cdf.png",
        "peak_offset_histogram.svg",
    ] {
        assert!(!out.join(f).exists(), "a stale {f} stayed");
        assert!(err.contains(f), "{err}");
    }
    // The same run again rewrites its own files and says nothing about them.
    let err = run(Some("2/2"));
    assert!(!err.contains("removed an earlier run's"), "{err}");
}

/// A spec with an [optimize] section swept says that the sweep does not run that section.
#[test]
fn a_sweep_of_an_optimize_spec_says_what_it_runs() {
    let out = tmp("optimize-spec-swept");
    let (ok, _, err) = antisway(&[
        "sweep",
        "sweeps/optimize.toml",
        "--samples",
        "1",
        "--controller",
        "none",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains(
            "its [optimize] section is read by `antisway optimize`; this sweep runs `samples` = 1"
        ),
        "{err}"
    );
}

#[test]
fn optimize_overrides_need_an_optimize_section() {
    let (ok, _, err) = antisway(&["optimize", "sweeps/default.toml", "--train-samples", "2"]);
    assert!(!ok);
    assert!(
        err.contains("--train-samples 2") && err.contains("[optimize]"),
        "{err}"
    );
    let (ok, _, err) = antisway(&["optimize", "sweeps/optimize.toml", "--test-samples", "0"]);
    assert!(!ok);
    assert!(err.contains("--test-samples"), "{err}");
}

/// `--set KEY=VALUE` changes any key of the spec; a parameter made constant leaves every
/// other parameter's draws as they were (each has its own stream).
#[test]
fn set_changes_one_parameter_and_no_other_draw() {
    let (plain, fixed) = (tmp("set-plain"), tmp("set-fixed"));
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["--samples", "2", "--controller", "pid"];
        args.extend_from_slice(extra);
        run_sweep("sweeps/default.toml", out, &args)
    };
    let a = run(&plain, &[]);
    let b = run(
        &fixed,
        &[
            "--set",
            "parameters.sensor_noise = { dist = \"constant\", value = 0.0 }",
            "--set",
            "safety.max_peak_offset_mm=0.5",
        ],
    );
    let rows = |t: &str| -> Vec<Vec<String>> {
        t.lines()
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let (a, b) = (rows(&a), rows(&b));
    let header = &a[0];
    assert_eq!(header, &b[0]);
    let noise = header.iter().position(|c| c == "sensor_noise").unwrap();
    let first_metric = header.iter().position(|c| c == "peak_offset_mm").unwrap();
    for (ra, rb) in a[1..].iter().zip(&b[1..]) {
        assert_eq!(rb[noise], "0");
        assert_ne!(ra[noise], "0");
        for i in (0..first_metric).filter(|&i| i != noise) {
            assert_eq!(ra[i], rb[i], "column {}", header[i]);
        }
    }
    let spec = std::fs::read_to_string(fixed.join("spec.toml")).unwrap();
    assert!(spec.contains("max_peak_offset_mm = 0.5"), "{spec}");
}

/// A table for a whole section of the spec would drop the keys it leaves out: refused, as a
/// scenario's (a parameter's distribution, one value, is replaced whole as before).
#[test]
fn a_table_that_would_drop_spec_keys_is_refused() {
    let (ok, err) = default_sweep_with("parameters={wind_speed={dist=\"constant\", value=1.0}}");
    assert!(!ok, "{err}");
    assert!(
        err.contains("a table replaces the whole [parameters] of sweeps/default.toml")
            && err.contains("parameters.friction_variation")
            && !err.contains("parameters.wind_speed.low"),
        "{err}"
    );
}

#[test]
fn a_bad_set_names_the_option_and_the_fix() {
    for (set, says) in [
        ("samples", "expected `.` or `=`"),
        ("samples = 1 2", "not TOML"),
        ("samples.x = 1", "is a value, not a section"),
        // 30 000 parts overflowed the stack (an abort, not an error).
        (
            &format!("{}=1", vec!["a"; 30_000].join(".")),
            "a key of more than 32 dotted parts",
        ),
        (
            "parameters.bogus = { dist = \"constant\", value = 1.0 }",
            "bogus",
        ),
        // The spec's controller files fell back to the shipped ones without a word.
        ("base_dir=\"no/such/dir\"", "is not a directory"),
    ] {
        let (ok, err) = default_sweep_with(set);
        assert!(!ok, "{set}");
        assert!(err.contains(says), "{set}: {err}");
    }
}

/// `sweep sweeps/default.toml --samples 1 --set SET`: whether it succeeded, and its stderr.
fn default_sweep_with(set: &str) -> (bool, String) {
    let (ok, _, err) = antisway(&[
        "sweep",
        "sweeps/default.toml",
        "--samples",
        "1",
        "--set",
        set,
    ]);
    (ok, err)
}

/// An error in the spec read with overrides is told in the user's own terms: a spec that does
/// not read by itself with its own line numbers, an override that breaks it by its option —
/// not with the line numbers of the rewritten spec (they pointed nowhere in the user's file).
#[test]
fn errors_with_overrides_point_at_the_users_file_or_option() {
    let dir = tmp("override-errors");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("spec.toml");
    let text = include_str!("../../../sweeps/default.toml")
        .replace("\nsamples = ", "\nsamples = \"many\" # was ");
    std::fs::write(&spec, &text).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("samples = \"many\""))
        .unwrap()
        + 1;
    // The spec's own error, with its own line whatever the override.
    let (ok, _, err) = antisway(&["sweep", spec.to_str().unwrap(), "--set", "seed=3"]);
    assert!(!ok);
    assert!(err.contains(&format!("line {line}")), "{err}");
    // An override's, by its option.
    let (ok, _, err) = antisway(&[
        "sweep",
        "sweeps/default.toml",
        "--set",
        "seed=3",
        "--set",
        "parameters.sensor_noise.dist=\"uniformm\"",
    ]);
    assert!(!ok);
    assert!(
        err.contains("--set parameters.sensor_noise.dist=\"uniformm\": unknown value `uniformm`")
            && !err.contains("line "),
        "{err}"
    );
}

/// `optimize.min_delay_margin_ms`: candidates whose linearised loops (base scenario) have less
/// delay margin are not run, the tuned controller has at least that much, and a start that
/// fails the bound is refused with its margin named.
#[test]
fn optimize_keeps_the_delay_margin_it_is_given() {
    let out = tmp("optimize-margin");
    let small = [
        "--train-samples",
        "2",
        "--test-samples",
        "1",
        "--max-iterations",
        "3",
        "--jobs",
        "1",
    ];
    let mut args = vec![
        "optimize",
        "sweeps/optimize_feedforward.toml",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(&small);
    let mut bounded = args.clone();
    bounded.extend_from_slice(&["--set", "optimize.min_delay_margin_ms = 4.0"]);
    let (ok, stdout, err) = antisway(&bounded);
    assert!(ok, "{err}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("delay margin"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let tuned: f64 = line
        .rsplit("→ ")
        .next()
        .and_then(|s| s.trim_end_matches(" ms").parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(tuned >= 4.0, "{line}");
    // The shipped feedforward design has 4.7 ms: a 10 ms bound is refused at the start.
    let mut strict = args.clone();
    strict.extend_from_slice(&["--set", "optimize.min_delay_margin_ms = 10.0"]);
    let (ok, _, err) = antisway(&strict);
    assert!(!ok);
    assert!(
        err.contains("optimize.min_delay_margin_ms = 10") && err.contains("4.73 ms"),
        "{err}"
    );
    let mut bad = args.clone();
    bad.extend_from_slice(&["--set", "optimize.min_delay_margin_ms = -1.0"]);
    let (ok, _, err) = antisway(&bad);
    assert!(!ok && err.contains("optimize.min_delay_margin_ms"), "{err}");
}

/// `antisway ARGS…` run in directory `dir`.
fn antisway_in(dir: &Path, args: &[&str]) -> (bool, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_antisway"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run antisway");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A spec named by its bare file name (run from its own directory) takes overrides (its
/// directory was "" before, and every override failed); shards of one sweep merge however
/// the spec's path was spelled, and a merge into one of them is refused.
#[test]
fn a_spec_by_bare_name_and_its_shards_spelled_differently() {
    let root = tmp("bare");
    std::fs::create_dir_all(&root).unwrap();
    let repo = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let spec = std::fs::read_to_string(Path::new(repo).join("sweeps/default.toml")).unwrap();
    std::fs::write(root.join("s.toml"), spec).unwrap();
    let common = [
        "--samples",
        "2",
        "--controller",
        "pid",
        "--quiet",
        "--jobs",
        "1",
    ];
    let with = |extra: &[&str]| -> Vec<String> {
        common.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let args = |spec: &str, extra: &[&str]| -> Vec<String> {
        let mut a = vec!["sweep".to_string(), spec.to_string()];
        a.extend(with(extra));
        a
    };
    let run = |dir: &Path, a: Vec<String>| {
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        antisway_in(dir, &a)
    };
    let (ok, err) = run(&root, args("s.toml", &["--out", "whole"]));
    assert!(ok, "{err}");
    let (ok, err) = run(&root, args("s.toml", &["--shard", "1/2", "--out", "p1"]));
    assert!(ok, "{err}");
    let abs = root.join("s.toml");
    let (ok, err) = run(
        Path::new(repo),
        args(
            abs.to_str().unwrap(),
            &["--shard", "2/2", "--out", root.join("p2").to_str().unwrap()],
        ),
    );
    assert!(ok, "{err}");
    let (ok, err) = run(
        &root,
        ["sweep", "merge", "p1", "p2", "--out", "merged"]
            .map(String::from)
            .to_vec(),
    );
    assert!(ok, "{err}");
    let read = |d: &str| std::fs::read(root.join(d).join("samples.csv")).unwrap();
    assert_eq!(read("whole"), read("merged"));
    let (ok, err) = run(
        &root,
        ["sweep", "merge", "p1", "p2", "--out", "p1"]
            .map(String::from)
            .to_vec(),
    );
    assert!(
        !ok && err.contains("is one of the shard directories"),
        "{err}"
    );
    // An --out that cannot be made is refused before any run.
    std::fs::write(root.join("a-file"), "").unwrap();
    let (ok, err) = run(&root, args("s.toml", &["--out", "a-file"]));
    assert!(
        !ok && err.contains("--out is a file, not a directory"),
        "{err}"
    );
    let (ok, err) = antisway_in(
        &root,
        &["sweep", "s.toml", "--samples", "1", "--jobs", "100000"],
    );
    assert!(
        !ok && err.contains("'100000' for '--jobs <JOBS>': expected a whole number from 1 to 1024"),
        "{err}"
    );
}

/// `optimize.tune` listing a parameter twice, a whole-number one or a fuzzy input domain (which
/// must equal the rule base's input range) is refused naming it.
#[test]
fn optimize_refuses_a_repeated_or_whole_number_parameter() {
    for (tune, expected) in [
        (r#"["pid.kp", "pid.kp"]"#, "`pid.kp` is listed twice"),
        (
            r#"["fuzzy.table_grid"]"#,
            "`fuzzy.table_grid` is a whole number",
        ),
        (
            r#"["fuzzy.error_range.1"]"#,
            "`fuzzy.error_range.1` cannot be tuned",
        ),
    ] {
        let (ok, _, err) = antisway(&[
            "optimize",
            "sweeps/optimize.toml",
            "--set",
            &format!("optimize.tune={tune}"),
            "--set",
            "optimize.controller=\"paper_fuzzy_pid_table.toml\"",
            "--out",
            tmp("tune-twice").to_str().unwrap(),
        ]);
        assert!(!ok && err.contains(expected), "{tune}: {err}");
    }
}

/// A `--controller` that is no file here, no shipped controller and no kind is refused by the
/// option (it was looked for in the spec's directory instead, silently); an --out that is a
/// file and a merge of a directory that does not exist are named as such.
#[test]
fn command_line_paths_are_named_for_what_they_are() {
    let root = tmp("paths");
    std::fs::create_dir_all(&root).unwrap();
    let file = root.join("a-file");
    std::fs::write(&file, "").unwrap();
    let f = file.to_str().unwrap();
    let base = ["sweep", "sweeps/default.toml", "--samples", "1", "--quiet"];
    for (extra, says) in [
        (
            &["--controller", "no-such-controller.toml"][..],
            "--controller: `no-such-controller.toml` is not a file",
        ),
        (&["--out", f][..], "--out is a file, not a directory"),
    ] {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let (ok, _, err) = antisway(&args);
        assert!(!ok && err.contains(says), "{extra:?}: {err}");
    }
    let missing = root.join("no-such-shard");
    let out = root.join("merged");
    let (ok, _, err) = antisway(&[
        "sweep",
        "merge",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("does not exist"), "{err}");
}

/// optimize refuses edits of the sweep's own `samples` and `controllers`, which it does not
/// run (they were accepted and changed nothing).
#[test]
fn optimize_refuses_edits_it_would_not_run() {
    for set in ["samples=999", "controllers=[\"adrc\"]"] {
        let (ok, _, err) = antisway(&["optimize", "sweeps/optimize.toml", "--set", set]);
        assert!(
            !ok && err.contains("optimize does not run the spec's `samples` or `controllers`"),
            "{set}: {err}"
        );
    }
}

/// With stderr not a terminal (a batch job's log) a sweep logs a line at each tenth of its
/// runs instead of drawing a bar, and `--quiet` silences it; the results are the same.
#[test]
fn a_sweep_logs_its_progress_unless_quiet() {
    let (logged, quiet) = (tmp("progress-logged"), tmp("progress-quiet"));
    let args = |out: &Path| {
        vec![
            "sweep".to_owned(),
            "sweeps/default.toml".to_owned(),
            "--samples".to_owned(),
            "2".to_owned(),
            "--controller".to_owned(),
            "none".to_owned(),
            "--out".to_owned(),
            out.to_str().unwrap().to_owned(),
        ]
    };
    let a = args(&logged);
    let (ok, _, err) = antisway(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(ok, "{err}");
    let progress: Vec<&str> = err.lines().filter(|l| l.starts_with("sweep: ")).collect();
    assert_eq!(progress.len(), 2, "a line after each of the 2 runs:\n{err}");
    assert!(progress[0].starts_with("sweep: 1/2 runs (50 %), "), "{err}");
    assert!(
        progress[1].starts_with("sweep: 2/2 runs (100 %), "),
        "{err}"
    );
    let mut q = args(&quiet);
    q.push("--quiet".to_owned());
    let (ok, _, err) = antisway(&q.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(ok, "{err}");
    assert!(!err.contains("sweep: "), "--quiet logs no progress:\n{err}");
    assert_eq!(
        std::fs::read(logged.join("samples.csv")).unwrap(),
        std::fs::read(quiet.join("samples.csv")).unwrap()
    );
}

/// `optimize` logs its progress on stderr (the first iteration is always a new best), and
/// `--quiet` silences it without changing the tuned controller.
#[test]
fn optimize_logs_its_progress_unless_quiet() {
    let (logged, quiet) = (tmp("optimize-logged"), tmp("optimize-quiet"));
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec![
            "--train-samples",
            "2",
            "--test-samples",
            "1",
            "--max-iterations",
            "2",
        ];
        args.extend_from_slice(extra);
        optimize_ok("sweeps/optimize.toml", out, &args)
    };
    let (err, tuned) = run(&logged, &[]);
    let first = err
        .lines()
        .find(|l| l.starts_with("optimize: iteration 1/2, best p95 "))
        .unwrap_or_else(|| panic!("no first iteration line:\n{err}"));
    assert!(
        first.contains(" mm on the training set (initial "),
        "{first}"
    );
    let (err_quiet, tuned_quiet) = run(&quiet, &["--quiet"]);
    assert!(!err_quiet.contains("optimize: iteration"), "{err_quiet}");
    assert_eq!(tuned, tuned_quiet);
}

/// docs/robustness/aggregate.json is what `antisway sweep sweeps/default.toml` writes now,
/// byte for byte: the docs quote it (checked by antisway-sweep's `doc_numbers` test), so a
/// change that moves any run must come with the file remade. About a minute in the test
/// profile on two cores.
#[test]
fn the_default_sweep_writes_the_committed_aggregate() {
    // The committed file was written on x86_64 Linux. The sweep's noisy-sensor crossings are
    // chaotic, so another platform's libm, rounding a sin or exp in its last bit, moves them.
    if !cfg!(all(target_arch = "x86_64", target_os = "linux")) {
        eprintln!("skipped: docs/robustness/aggregate.json is an x86_64 Linux run");
        return;
    }
    let out = tmp("default-aggregate");
    run_sweep("sweeps/default.toml", &out, &[]);
    assert_writes_the_committed(
        "antisway sweep sweeps/default.toml",
        &out.join("aggregate.json"),
        "docs/robustness/aggregate.json",
    );
}

/// `fresh` (what `command` wrote just now) is byte for byte the repository's `committed`, or
/// the first line where they differ is named with the command that remakes it.
fn assert_writes_the_committed(command: &str, fresh: &Path, committed: &str) {
    let fresh = std::fs::read_to_string(fresh).unwrap();
    let root = antisway_testkit::workspace_root();
    let committed_text = std::fs::read_to_string(root.join(committed)).unwrap();
    if let Some((line, (f, c))) = fresh
        .lines()
        .zip(committed_text.lines())
        .enumerate()
        .find(|(_, (f, c))| f != c)
    {
        panic!(
            "`{command}` now writes another file than {committed} (remake it with that command \
             and its docs' numbers): line {}: fresh {f:?}, committed {c:?}",
            line + 1
        );
    }
    assert_eq!(
        fresh.len(),
        committed_text.len(),
        "`{command}` and {committed}: the files' lengths differ (one has more lines)"
    );
}

/// The two `optimize` runs docs/robustness.md quotes (`sweeps/optimize.toml` and
/// `sweeps/optimize_feedforward.toml`) still end at the committed tuned controllers and write
/// the committed `optimize*.json`, whose numbers the sweep crate's doc test checks the docs
/// against. Like the default sweep, x86_64 Linux only (its training crossings are chaotic).
#[test]
fn the_optimize_runs_write_the_committed_tuned_controllers() {
    if !cfg!(all(target_arch = "x86_64", target_os = "linux")) {
        eprintln!("skipped: sweeps/tuned/ is an x86_64 Linux run");
        return;
    }
    for (spec, tuned, report) in [
        (
            "sweeps/optimize.toml",
            "sweeps/tuned/tuned_fuzzy_pid.toml",
            "sweeps/tuned/optimize.json",
        ),
        (
            "sweeps/optimize_feedforward.toml",
            "sweeps/tuned/tuned_feedforward_fuzzy_pid.toml",
            "sweeps/tuned/optimize_feedforward.json",
        ),
    ] {
        let out = tmp(&format!("committed-{}", spec.replace('/', "-")));
        let (ok, _, err) = antisway(&["optimize", spec, "--quiet", "--out", out.to_str().unwrap()]);
        assert!(ok, "{err}");
        let command = format!("antisway optimize {spec}");
        assert_writes_the_committed(&command, &out.join("tuned_controller.toml"), tuned);
        assert_writes_the_committed(&command, &out.join("optimize.json"), report);
    }
}

/// docs/workflow.md's sweep (section 4), run as the page runs it — its robot (`robot default`
/// and the page's `sed`), its scenario (paper-tail on that robot, without `[calibration]`) and
/// the spec file as the page prints it — prints the table, the correlations and the crossing
/// rate the page shows.
#[test]
fn the_walkthroughs_sweep_prints_what_the_page_shows() {
    let dir = tmp("workflow-sweep");
    std::fs::create_dir_all(&*dir).unwrap();
    let (ok, robot, err) = antisway(&["robot", "default"]);
    assert!(ok, "{err}");
    // sed -i 's/^box_mass = 11.5/box_mass = 15.5/'
    assert!(robot.lines().any(|l| l.starts_with("box_mass = 11.5")));
    let robot: Vec<String> = robot
        .lines()
        .map(|l| match l.strip_prefix("box_mass = 11.5") {
            Some(rest) => format!("box_mass = 15.5{rest}"),
            None => l.to_string(),
        })
        .collect();
    std::fs::write(dir.join("my_robot.toml"), robot.join("\n")).unwrap();
    let root = antisway_testkit::workspace_root();
    let tail = std::fs::read_to_string(root.join("scenarios/paper-tail.toml")).unwrap();
    let mut crossing: toml::Table = toml::from_str(&tail).unwrap();
    assert!(crossing.remove("calibration").is_some());
    crossing.insert("name".into(), "my-crossing".into());
    crossing["robot"]
        .as_table_mut()
        .unwrap()
        .insert("file".into(), "my_robot.toml".into());
    std::fs::write(
        dir.join("my_crossing.toml"),
        toml::to_string(&crossing).unwrap(),
    )
    .unwrap();
    // The spec exactly as the page prints it.
    let page = std::fs::read_to_string(root.join("docs/workflow.md")).unwrap();
    let spec_start = page
        .find("# my_sweep.toml\n")
        .expect("the page prints my_sweep.toml");
    let spec = &page[spec_start..spec_start + page[spec_start..].find("```").unwrap()];
    std::fs::write(dir.join("my_sweep.toml"), spec).unwrap();

    let out = std::process::Command::new(env!("CARGO_BIN_EXE_antisway"))
        .args(["sweep", "my_sweep.toml", "--out", "out/sweep", "--quiet"])
        .current_dir(&*dir)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    let mut doc = antisway_testkit::Doc::open("docs/workflow.md");
    // The count line (on stderr) ends with the run's time, which the page's run had its own of.
    let count = stderr
        .lines()
        .find(|l| l.contains(" runs (") && l.contains(") in "))
        .expect("the sweep says how many runs it made");
    doc.says(&count[..count.find(") in ").unwrap() + 5]);
    let drives = lines
        .iter()
        .position(|l| l.starts_with("what drives peak"))
        .expect("the sweep prints what drives the peak");
    // The table (header and a row per controller), the correlations' header and the first
    // controller's (the page shows only that one).
    for line in &lines[..=drives + 1] {
        doc.says(line);
    }
    let floored = lines
        .iter()
        .find(|l| l.starts_with("paper_fuzzy_pid_nonnegative"))
        .unwrap();
    let rate: f64 = floored.split_whitespace().nth(7).unwrap().parse().unwrap();
    doc.says(&format!(
        "The floored fuzzy PID crosses the 5 mm limit in {:.1} % of the sampled crossings",
        100.0 * rate
    ));
    doc.finish();
}
