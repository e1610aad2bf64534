//! The sweep spec probed field by field from the command line: each bad value is refused
//! before any run, naming the field, in plain words and readable numbers.
mod common;
use common::antisway;

fn tmp(name: &str) -> common::TmpPath {
    common::fresh_tmp("sweep-spec-cli", name)
}

/// `antisway sweep sweeps/default.toml --samples 2 --quiet --jobs 1 --out OUT` with a
/// `--controller` per entry of `controllers` and `extra` after: (success, stderr).
fn sweep_of(controllers: &[&str], out: &std::path::Path, extra: &[&str]) -> (bool, String) {
    let mut args = vec!["sweep", "sweeps/default.toml", "--samples", "2"];
    for c in controllers {
        args.extend(["--controller", c]);
    }
    args.extend(["--quiet", "--jobs", "1", "--out", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    let (ok, _, err) = antisway(&args);
    (ok, err)
}

/// `antisway sweep sweeps/default.toml --samples 2 --controller none --set SET`: must fail;
/// its stderr.
fn refused(set: &str, out: &str) -> String {
    let out = tmp(out);
    let (ok, err) = sweep_of(&["none"], &out, &["--set", set]);
    assert!(!ok, "--set {set} was accepted");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!err.contains("0000000000"), "a 309-digit number: {err}");
    assert!(
        !out.join("samples.csv").exists(),
        "--set {set}: rows were written"
    );
    err
}

#[test]
fn draws_the_scenario_refuses_are_refused_before_any_run() {
    // Two samples happen to draw usable values; a long sweep would have stopped on sample k.
    let e = refused(
        r#"parameters.static_friction_torque = { dist = "normal", mean = 1.0, std = 0.25 }"#,
        "friction",
    );
    assert!(
        e.contains("`parameters.static_friction_torque`") && e.contains("no `min`"),
        "{e}"
    );
    let e = refused(
        r#"parameters.wind_speed = { dist = "uniform", low = 0.0, high = 1001.0 }"#,
        "wind",
    );
    assert!(
        e.contains("`parameters.wind_speed`") && e.contains("1000 m/s"),
        "{e}"
    );
    let e = refused(
        r#"parameters.payload_mass = { dist = "log-normal", mu = 1000.0, sigma = 1.0 }"#,
        "payload",
    );
    assert!(e.contains("`parameters.payload_mass`"), "{e}");
    let e = refused(
        r#"parameters.wind_side = { dist = "choice", values = ["tail", "tail"] }"#,
        "twice",
    );
    assert!(e.contains("listed twice"), "{e}");
}

#[test]
fn values_beyond_sense_and_wrong_forms_are_named_plainly() {
    let e = refused("safety.max_peak_offset_mm=1e308", "limit");
    assert!(
        e.contains("`safety.max_peak_offset_mm`") && e.contains("1e308"),
        "{e}"
    );
    let e = refused("seed=-1", "seed");
    assert!(e.contains("expected a whole number ≥ 0, got -1"), "{e}");
    let e = refused("parameters.sensor_noise=[]", "array");
    assert!(e.contains("expected a distribution table"), "{e}");
    let e = refused("safety=\"x\"", "safety");
    assert!(
        e.contains("expected a [safety] table") && !e.contains("struct"),
        "{e}"
    );
}

/// Two spellings of one controller (a shipped file and its kind with the same settings) are
/// refused: they ran the same controller twice.
#[test]
fn one_controller_spelled_twice_is_refused() {
    let out = tmp("spelled-twice");
    let (ok, err) = sweep_of(&["none", "none.toml"], &out, &[]);
    assert!(
        !ok && err.contains("`none` and `none.toml` are the same controller"),
        "{err}"
    );
    // Different settings of one kind are two controllers.
    let (ok, err) = sweep_of(&["pid", "paper_pid.toml"], &out, &[]);
    assert!(ok, "{err}");
}
