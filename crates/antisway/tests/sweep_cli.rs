//! `antisway sweep`'s command-line overrides of a spec (`--samples`, `--seed`, `--controller`):
//! the spec that runs is the one written to DIR/spec.toml, a sample is the same whatever the
//! number of samples, and bad values exit non-zero naming the option.
use std::path::{Path, PathBuf};
mod common;
use common::antisway;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("antisway-sweep-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn sweep(samples: &str, out: &Path) -> String {
    let (ok, _, err) = antisway(&[
        "sweep",
        "sweeps/default.toml",
        "--samples",
        samples,
        "--seed",
        "7",
        "--controller",
        "pid",
        "--quiet",
        "--jobs",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    std::fs::read_to_string(out.join("samples.csv")).unwrap()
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
    assert!(spec.starts_with("# sweeps/default.toml with --samples 2 --seed 7 --controller pid"));
    assert!(spec.contains("samples = 2"), "{spec}");
    assert!(spec.contains("seed = 7"), "{spec}");
    assert!(spec.contains("controllers = [\"pid\"]"), "{spec}");
    // It runs as a spec of its own, to the same rows.
    let again = tmp("again");
    let (ok, _, err) = antisway(&[
        "sweep",
        two.join("spec.toml").to_str().unwrap(),
        "--quiet",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert_eq!(
        std::fs::read_to_string(again.join("samples.csv")).unwrap(),
        rows2
    );
    for d in [two, three, again] {
        let _ = std::fs::remove_dir_all(d);
    }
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
}
