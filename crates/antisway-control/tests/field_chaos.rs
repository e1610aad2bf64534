//! Field chaos on the controller files: every numeric key of every shipped file in
//! `controllers/` (inside arrays too: the fuzzy ranges and correction gains), set in turn to
//! each of a list of nasty values (signed zeros, the smallest subnormal, huge and tiny
//! magnitudes, NaN, ±∞, the original ×1e6 and ×1e-6, f64's largest and smallest normal, and
//! whole numbers at i64's edges). Each edited file must be refused — when read or when built
//! for the paper robot — with a message naming the key, or built into a controller that
//! steps 2000 samples of a small swing (5 mm at 0.6 Hz, 1 kHz, a rear-arm plan, with a few
//! absurd measurements among them) with a finite command at every one. Accepting a value no
//! controller means — NaN, ±∞, a magnitude of 1e15 or more or a non-zero one of 1e-15 or less
//! (a law that does nothing, silently), or a negative time, scale or bandwidth — is a finding
//! too. Every case runs under `catch_unwind` and a time limit; all findings are listed at the
//! end.
use antisway_control::config::{build_for_robot, ControllerConfig};
use antisway_control::{Controller, Fault, JointLimits, Measurement};
use antisway_testkit::{edits, nasty_values, numeric_leaves, run_cases, Edit, Findings};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Longest a single case may take before it is reported as a hang.
const HANG_LIMIT: Duration = Duration::from_secs(20);
/// Samples per built controller.
const STEPS: usize = 2000;
const DT: f64 = 1e-3;

/// Keys whose values may be negative: gains (either sign), the loop's sign, δ_target, the
/// fuzzy domains' ends, multipliers and b0. Times, scales, bandwidths and counts may not.
const MAY_BE_NEGATIVE: [&str; 11] = [
    "pid.kp",
    "pid.ki",
    "pid.kd",
    "pid.direction",
    "pid.target_offset",
    "fuzzy.error_range",
    "fuzzy.error_rate_range",
    "fuzzy.correction_gains",
    "feedforward.gain",
    "feedforward.input_gain",
    "adrc.input_gain",
];

/// Whether accepting `value` for `key` is accepting a value no controller means.
fn absurd(key: &str, value: f64) -> bool {
    let a = value.abs();
    !value.is_finite()
        || a >= 1e15
        || (a > 0.0 && a <= 1e-15)
        || (value < 0.0 && !MAY_BE_NEGATIVE.contains(&key))
}

/// The forearm joint: the paper robot's ±60° at 0.5 rad/s.
fn limits() -> JointLimits {
    let r = antisway_model::Robot::paper();
    JointLimits {
        max_speed: 0.5,
        min_angle: r.forearm_pitch_min,
        max_angle: r.forearm_pitch_max,
    }
}

/// Steps `c` over a small swing; the first symptom, and how many samples were faults of the
/// law itself (a reported fault, not a finding).
fn exercise(c: &mut dyn Controller) -> Result<usize, String> {
    let w = 2.0 * std::f64::consts::PI * 0.6;
    let mut forearm_pitch = 0.0;
    let mut law_faults = 0;
    for k in 0..STEPS {
        let t = k as f64 * DT;
        // The rear arm leaning out and back (0 … 0.4 rad over 5 s), as in a crossing.
        let wr = 2.0 * std::f64::consts::PI * 0.2;
        let m = Measurement {
            time: t,
            dt: DT,
            body_offset: 0.005 * (w * t).sin(),
            body_offset_rate: 0.005 * w * (w * t).cos(),
            forearm_pitch,
            rear_pitch: Some((0.2 * (1.0 - (wr * t).cos()), 0.2 * wr * (wr * t).sin())),
        };
        // A few absurd samples among the good ones (the controllers' own tests cover them;
        // here they must just not upset the loop).
        let bad = match k {
            500 => Some(Measurement {
                body_offset: f64::NAN,
                ..m
            }),
            1000 => Some(Measurement {
                body_offset: 1e304,
                ..m
            }),
            1500 => Some(Measurement { dt: 0.0, ..m }),
            _ => None,
        };
        if let Some(b) = bad {
            let cmd = c.step(&b);
            if !cmd.forearm_speed.is_finite() {
                return Err(format!(
                    "absurd sample {k}: command {} (not finite)",
                    cmd.forearm_speed
                ));
            }
            if cmd.fault != Some(Fault::InvalidMeasurement) {
                return Err(format!(
                    "absurd sample {k}: fault {:?}, not InvalidMeasurement",
                    cmd.fault
                ));
            }
        }
        let cmd = c.step(&m);
        if !cmd.forearm_speed.is_finite() {
            return Err(format!(
                "sample {k}: command {} (not finite, fault {:?})",
                cmd.forearm_speed, cmd.fault
            ));
        }
        if cmd.forearm_speed.abs() > 0.5 {
            return Err(format!(
                "sample {k}: command {} beyond the joint's 0.5 rad/s",
                cmd.forearm_speed
            ));
        }
        if cmd.fault == Some(Fault::NonFiniteOutput) {
            law_faults += 1;
        }
        forearm_pitch += cmd.forearm_speed * DT;
    }
    Ok(law_faults)
}

/// One case's verdict.
struct Verdict {
    accepted: bool,
    /// Samples at which the law reported a non-finite output.
    law_faults: usize,
    symptom: Option<String>,
}

impl Verdict {
    /// A case that ended without a verdict of its own (a panic, a hang).
    fn trouble(symptom: String) -> Verdict {
        Verdict {
            accepted: false,
            law_faults: 0,
            symptom: Some(symptom),
        }
    }
}

fn run_case(text: &str, key: &str, value: f64) -> Verdict {
    let refused = |e: String, named: &str| Verdict {
        accepted: false,
        law_faults: 0,
        symptom: (!e.contains(named)).then(|| format!("refused without naming `{named}`: {e}")),
    };
    // The reader quotes the file's line, which has the key without its section.
    let line_key = key.rsplit('.').next().unwrap_or(key);
    let cfg: ControllerConfig = match toml::from_str(text) {
        Ok(c) => c,
        Err(e) => return refused(e.to_string(), line_key),
    };
    let robot = antisway_model::Robot::paper();
    let mut c = match build_for_robot(&cfg, limits(), DT, &robot, 0.0, None) {
        Ok(c) => c,
        Err(e) => return refused(e.to_string(), key),
    };
    let mut symptoms = Vec::new();
    if absurd(key, value) {
        symptoms.push("accepted a value no controller means".to_string());
    }
    let law_faults = match exercise(c.as_mut()) {
        Ok(n) => n,
        Err(e) => {
            symptoms.push(e);
            0
        }
    };
    Verdict {
        accepted: true,
        law_faults,
        symptom: (!symptoms.is_empty()).then(|| symptoms.join("; ")),
    }
}

/// One case: a shipped file with one key set to one value.
struct Case {
    file: String,
    edit: Edit,
}

impl Case {
    fn label(&self) -> String {
        format!("{}: {} = {}", self.file, self.edit.path, self.edit.value)
    }
}

fn cases() -> (usize, usize, Vec<Case>) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../controllers");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .collect();
    files.sort();
    let (mut keys, mut out) = (0, Vec::new());
    for path in &files {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(path).unwrap();
        // The file as shipped builds (else every case below would be refused for it).
        let cfg: ControllerConfig = toml::from_str(&text).unwrap();
        build_for_robot(
            &cfg,
            limits(),
            DT,
            &antisway_model::Robot::paper(),
            0.0,
            None,
        )
        .unwrap_or_else(|e| panic!("{file}: {e}"));
        let base: toml::Value = toml::from_str(&text).unwrap();
        let leaves = numeric_leaves(&base);
        keys += leaves.len();
        for edit in edits(&file, &base, &leaves, nasty_values) {
            out.push(Case {
                file: file.clone(),
                edit,
            });
        }
    }
    (files.len(), keys, out)
}

#[test]
fn every_numeric_key_of_every_controller_file_survives_nasty_values() {
    let start = Instant::now();
    let (files, keys, cases) = cases();
    assert!(
        files >= 5 && keys >= 40,
        "{files} files, {keys} numeric keys"
    );
    let n = cases.len();

    let cases = Arc::new(cases);
    // A refusal should name `section.key` (an array's elements by the array's key).
    let run = run_cases(cases.clone(), HANG_LIMIT, |c: &Case| {
        run_case(
            &c.edit.text,
            &c.edit.path.table_keys(),
            c.edit.value.as_f64(),
        )
    });
    let mut findings = Findings::new();
    let (mut accepted, mut faulting) = (Vec::new(), Vec::new());
    for (c, ending) in cases.iter().zip(run.endings) {
        let v = ending.outcome().unwrap_or_else(Verdict::trouble);
        if v.accepted {
            accepted.push(c.label());
        }
        if v.law_faults > 0 {
            faulting.push(format!("{} ({} samples)", c.label(), v.law_faults));
        }
        if let Some(s) = v.symptom {
            findings.note(c.label(), s);
        }
    }
    eprintln!(
        "field chaos (controller files): {files} files, {keys} keys, {n} cases, {} accepted, \
         {:.1} s\naccepted:\n  {}\nwith law faults (reported): {}",
        accepted.len(),
        start.elapsed().as_secs_f64(),
        accepted.join("\n  "),
        if faulting.is_empty() {
            "none".to_string()
        } else {
            faulting.join(", ")
        }
    );
    findings.assert_none();
}

/// Builds `text` for the paper robot at 1 kHz; the error's message if any.
fn build_error(text: &str) -> Option<String> {
    let c: ControllerConfig = toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"));
    build_for_robot(&c, limits(), DT, &antisway_model::Robot::paper(), 0.0, None)
        .err()
        .map(|e| e.to_string())
}

/// The bounds the chaos above found missing refuse nothing a controller would use — each end
/// builds — and just past an end the key and its range are named.
#[test]
fn the_bounds_the_chaos_found_take_their_ends() {
    let fuzzy = "kind = \"fuzzy-pid\"\n";
    let ff = "kind = \"feedforward-fuzzy-pid\"\n";
    let adrc = "kind = \"adrc\"\n";
    let back = "anti_windup = \"back-calculation\"\n";
    for text in [
        format!("{fuzzy}[pid]\nkp = 1e-12\nki = -1e-12\nkd = 0.0\n"),
        format!("{fuzzy}[pid]\nkd = -0.0\n"),
        format!("{fuzzy}[pid]\ntarget_offset = 1e-9\n"),
        format!("{adrc}[pid]\ntarget_offset = -1e-9\n"),
        format!("{fuzzy}[pid]\nderivative_filter_time = 1e-9\n"),
        format!("{fuzzy}[pid]\nderivative_filter_time = 1000.0\n"),
        format!("{fuzzy}[pid]\nderivative_filter_time = 0.0\n"),
        format!("{fuzzy}[pid]\n{back}tracking_time = 1000.0\n"),
        format!("{fuzzy}[pid]\n{back}tracking_time = 0.001\n"),
        format!("{fuzzy}[fuzzy]\ncorrection_gains = [1e-12, -1e-12, 0.0]\n"),
        format!("{ff}[feedforward]\ngain = 1e-12\n"),
        format!("{ff}[feedforward]\ngain = -1e-12\n"),
        format!("{adrc}[adrc]\ncontroller_bandwidth = 999.0\n"),
    ] {
        assert_eq!(build_error(&text), None, "{text}");
    }
    for (text, key, range) in [
        (format!("{fuzzy}[pid]\nkp = 9e-13\n"), "pid.kp", "1e-12"),
        (format!("{fuzzy}[pid]\nki = -5e-324\n"), "pid.ki", "1e-12"),
        (format!("{fuzzy}[pid]\nkd = 1e-300\n"), "pid.kd", "1e-12"),
        (
            format!("{fuzzy}[pid]\ntarget_offset = 9e-10\n"),
            "pid.target_offset",
            "1e-9",
        ),
        (
            format!("{adrc}[pid]\ntarget_offset = 5e-324\n"),
            "pid.target_offset",
            "1e-9",
        ),
        (
            format!("{fuzzy}[pid]\nderivative_filter_time = 9e-10\n"),
            "pid.derivative_filter_time",
            "1e-9 to 1000 s",
        ),
        (
            format!("{fuzzy}[pid]\nderivative_filter_time = 1000.5\n"),
            "pid.derivative_filter_time",
            "1e-9 to 1000 s",
        ),
        (
            format!("{fuzzy}[pid]\n{back}tracking_time = 1000.5\n"),
            "pid.tracking_time",
            "1000 s",
        ),
        (
            format!("{fuzzy}[pid]\ntracking_time = 1e300\n"),
            "pid.tracking_time",
            "1000 s",
        ),
        (
            format!("{fuzzy}[fuzzy]\ncorrection_gains = [1.0, 9e-13, 1.0]\n"),
            "fuzzy.correction_gains",
            "1e-12",
        ),
        (
            format!("{ff}[feedforward]\ngain = -9e-13\n"),
            "feedforward.gain",
            "1e-12",
        ),
        (
            format!("{adrc}[adrc]\ncontroller_bandwidth = 1000.0\n"),
            "adrc.controller_bandwidth",
            "ω_c·dt < 1",
        ),
        (
            format!("{adrc}[adrc]\ncontroller_bandwidth = 1e300\n"),
            "adrc.controller_bandwidth",
            "ω_c·dt < 1",
        ),
    ] {
        let e = build_error(&text).unwrap_or_else(|| panic!("{text}: built"));
        assert!(
            e.starts_with(&format!("`{key}`: ")) && e.contains(range),
            "{text}: {e}"
        );
    }
}
