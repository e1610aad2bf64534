//! `antisway analyze`: the loop linearised, its margins and poles, the damping it needs.
mod common;
use common::antisway;

fn tmp(name: &str) -> common::TmpPath {
    common::fresh_tmp("analyze-cli", name)
}

#[test]
fn the_paper_pid_is_analysed_by_default() {
    let out = tmp("default");
    let (ok, stdout, err) = antisway(&["analyze", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(stdout.contains("analysing the paper's PID"), "{stdout}");
    assert!(
        stdout.contains("mode 0.624 Hz, damping ratio 0.220"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    let loops = v["loops"].as_array().unwrap();
    assert_eq!(loops.len(), 2);
    for (l, regime) in loops.iter().zip(["slip", "stick"]) {
        assert_eq!(l["regime"], regime);
        assert_eq!(l["stable"], true, "{regime}");
        let pm = l["margins"]["phase_margin_deg"].as_f64().unwrap();
        assert!(pm > 30.0 && pm < 90.0, "{regime}: {pm}");
        assert!(l["spectral_radius"].as_f64().unwrap() < 1.0);
        // A stable loop passes the sensor's noise on by a finite gain.
        let g = l["noise"]["body_offset"].as_f64().unwrap();
        assert!(g > 0.0 && g < 1.0, "{regime}: {g}");
    }
    assert!(
        stdout.contains("white noise σ on the measured δ"),
        "{stdout}"
    );
    // The paper's gains rely on the swing's damping, but not on all of it.
    let b = v["damping_study"]["stable_above_damping_ratio"]
        .as_f64()
        .unwrap();
    assert!(b > 0.05 && b < 0.22, "{b}");
    assert!(
        stdout.contains(&format!("need a swing damping ratio above {b:.3}")),
        "{stdout}"
    );
    for f in ["loop_bode", "plant_bode", "nyquist", "damping"] {
        for ext in ["png", "svg"] {
            assert!(out.join(format!("{f}.{ext}")).is_file(), "{f}.{ext}");
        }
    }
}

/// A hundred times the paper's Kp: the servo lag and the sample hold leave the stick loop unstable.
#[test]
fn gains_given_on_the_command_line_are_analysed() {
    let out = tmp("gains");
    let (ok, stdout, err) = antisway(&["analyze", "--kp", "30", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(stdout.contains("Kp 30.0000,"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(v["loops"][1]["stable"], false, "{stdout}");
    assert!(stdout.contains("stick  NO"), "{stdout}");
}

#[test]
fn a_fuzzy_pid_is_analysed_at_frozen_gains() {
    let out = tmp("fuzzy");
    let (ok, stdout, err) = antisway(&[
        "analyze",
        "--controller",
        "paper_fuzzy_pid",
        "--error",
        "-2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("(frozen at e = -2 mm, ec = 0 mm/s)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("frozen gains over the schedule's 121-point input grid"),
        "{stdout}"
    );
    // The scan as heat maps, and every grid point in analysis.json.
    for f in ["frozen_gains_slip.png", "frozen_gains_stick.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(
        v["frozen_gain_scan"]["loops"].as_array().unwrap().len(),
        121
    );
}

/// The forearm's crossing of full-crossing: the robot hangs from the rear wheel and the rear
/// arm's pitch joint is the controlled one; its run starts where the rear arm's ends.
#[test]
fn the_forearm_crossing_is_analysed() {
    let out = tmp("forearm");
    let (ok, stdout, err) = antisway(&[
        "analyze",
        "full-crossing",
        "--phase",
        "forearm",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("the rear arm grips") && stdout.contains("at t = 41.050 s"),
        "{stdout}"
    );
    assert!(stdout.contains("∂δ/∂θ5 (wheel held)"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(v["phase"], "forearm");
    assert_eq!(v["loops"][0]["stable"], true);
    // A scenario without the forearm's crossing, or a phase of no name, is refused by name.
    for (args, needle) in [
        (
            vec!["analyze", "--phase", "forearm"],
            "[plan.forearm_crossing]",
        ),
        (vec!["analyze", "--phase", "middle"], "--phase middle"),
        (
            vec![
                "analyze",
                "full-crossing",
                "--phase",
                "forearm",
                "--time",
                "10",
            ],
            "--time",
        ),
    ] {
        let mut a = args.clone();
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let (ok, _, err) = antisway(&a);
        assert!(!ok && err.contains(needle), "{a:?}: {err}");
    }
}

#[test]
fn bad_requests_name_the_option() {
    let out = tmp("bad");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["analyze", "--controller", "none", "--out", o],
            "--controller",
        ),
        (vec!["analyze", "--time", "100", "--out", o], "--time"),
        (vec!["analyze", "--kp", "nan", "--out", o], "--kp"),
        // Options the chosen controller would ignore are refused, not dropped.
        (vec!["analyze", "--error", "2", "--out", o], "--error"),
        (
            vec!["analyze", "--controller", "adrc", "--kp", "1", "--out", o],
            "--kp",
        ),
        (
            vec!["analyze", "--controller", "nonsense", "--out", o],
            "--controller",
        ),
        // Gains beyond what the law holds (it was reported stable at NaN poles), and a huge
        // number said in e-notation, the option once.
        (
            vec!["analyze", "--kp=1e308", "--out", o],
            "`pid.kp`: a gain must be a finite number within ±1e12",
        ),
        (
            vec!["analyze", "--time=1e308", "--out", o],
            "--time: 1e308 s is outside the run",
        ),
    ] {
        let (ok, _, err) = antisway(&args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// `--along`: the loop at every second of the simulated crossing, in along.csv and along.json
/// with its figure; the first instant is the point analysis at t = 0.
#[test]
fn the_loop_is_analysed_along_the_crossing() {
    let out = tmp("along");
    let (ok, stdout, err) = antisway(&[
        "analyze",
        "paper-tail",
        "--along",
        "--every",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("along the crossing (42 instants every 1.000 s"),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("along.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 43);
    let header: Vec<&str> = rows[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let first: Vec<&str> = rows[1].split(',').collect();
    assert_eq!(first.len(), header.len());
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap()).unwrap();
    let dm = v["loops"][0]["margins"]["delay_margin_s"].as_f64().unwrap() * 1e3;
    let along_dm: f64 = first[col("slip_delay_margin_ms")].parse().unwrap();
    assert!((along_dm - dm).abs() < 1e-9, "{along_dm} vs {dm}");
    // The tailwind (15–25 s) shows in the rows.
    let wind: Vec<f64> = rows[1..]
        .iter()
        .map(|r| {
            r.split(',')
                .nth(col("wind_force_n"))
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert_eq!(wind[10], 0.0);
    assert!(wind[20] > 9.0);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("along.json")).unwrap()).unwrap();
    assert_eq!(s["instants"], 42);
    assert_eq!(s["active_stable"], 42);
    assert!(s["first_active_unstable_s"].is_null());
    for ext in ["png", "svg"] {
        assert!(out.join(format!("along.{ext}")).is_file());
    }
}

#[test]
fn a_bad_interval_along_the_crossing_is_refused() {
    let out = tmp("along-bad");
    for every in ["0", "-1", "NaN", "100"] {
        let (ok, _, err) = antisway(&[
            "analyze",
            "--along",
            "--every",
            every,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok && err.contains("--every"), "{every}: {err}");
    }
    let (ok, _, err) = antisway(&["analyze", "--every", "1", "--out", out.to_str().unwrap()]);
    assert!(!ok && err.contains("--along"), "{err}");
    assert!(!out.join("along.csv").exists());
}

/// A fuzzy PID along the tailwind crossing: its gain maps are drawn, and a negative gain given
/// on the command line is taken (Kd −0.0092, where the schedule went, leaves the stick loop
/// unstable).
#[test]
fn a_scheduled_law_gets_its_gain_maps() {
    let out = tmp("gain-maps");
    let (ok, stdout, err) = antisway(&[
        "analyze",
        "paper-tail",
        "--controller",
        "fuzzy-pid",
        "--along",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("first instant whose active loop is unstable: t = 15.34 s (the joint free"),
        "{stdout}"
    );
    for f in ["gain_map_slip", "gain_map_stick"] {
        assert!(out.join(format!("{f}.svg")).is_file(), "{f}");
    }
    let out = tmp("negative-kd");
    let (ok, stdout, err) = antisway(&[
        "analyze",
        "paper-tail",
        "--kd",
        "-0.0092",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("Kd -0.00920"), "{stdout}");
    assert!(
        stdout.lines().any(|l| l.starts_with("stick  NO")),
        "{stdout}"
    );
    assert!(!out.join("gain_map_slip.svg").exists());
}

/// What a report shows is a number: large gains in e-notation (1e300 printed 301 digits),
/// an integrator's pole without a NaN damping ratio, and a frozen error beyond the schedule's
/// range noted as held at its edge (it was reported as if the gains were those of that error).
#[test]
fn reports_show_numbers_and_say_what_they_hold() {
    let out = tmp("numbers");
    let o = out.to_str().unwrap();
    let (ok, stdout, err) = antisway(&["analyze", "--kp=1e12", "--out", o]);
    assert!(ok, "{err}");
    assert!(stdout.contains("Kp 1.0000e12"), "{stdout}");
    assert!(stdout.lines().all(|l| l.len() < 400), "{stdout}");
    let (ok, stdout, err) = antisway(&["analyze", "--kp=0", "--ki=0", "--kd=0", "--out", o]);
    assert!(ok, "{err}");
    assert!(
        !stdout.contains("NaN") && stdout.contains("(ζ undefined)"),
        "{stdout}"
    );
    let args = [
        "analyze",
        "--controller",
        "paper_fuzzy_pid",
        "--error=1e6",
        "--out",
        o,
    ];
    let (ok, stdout, err) = antisway(&args);
    assert!(ok, "{err}");
    assert!(
        err.contains("--error 1e6 mm is outside the schedule's range [-30, 30]"),
        "{err}"
    );
    assert!(stdout.contains("frozen at e = 1e6 mm"), "{stdout}");
}
