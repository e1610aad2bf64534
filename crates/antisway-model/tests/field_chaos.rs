//! Field chaos on the robot file: every numeric key of the built-in robot's file (as
//! `antisway robot default` writes it), set in turn to each of a list of nasty values (signed
//! zeros, the smallest subnormal, huge and tiny magnitudes, NaN, ±∞, the original ×1e6 and
//! ×1e-6, f64's largest and smallest normal, and whole numbers at i64's edges). Each edited
//! file must be refused with a message naming the key, or accepted as a robot whose statics
//! (the rest pose over a few joint angles, by both solvers, and the inverse, θ1* for δ = 0)
//! are finite or a reported error, and which writes back out to a file that reads back.
//! Accepting a value no robot has — NaN, ±∞, a magnitude of 1e15 or more or a non-zero one of
//! 1e-15 or less, a negative mass or length — is a finding too. Every case runs under
//! `catch_unwind` and a time limit; all findings are listed at the end.
use antisway_model::{Robot, RobotError, RobotFileError};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Longest a single case may take before it is reported as a hang.
const HANG_LIMIT: Duration = Duration::from_secs(20);

/// A key's place in the file: table keys and array indices from the top.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn path_name(path: &[Step]) -> String {
    let mut s = String::new();
    for p in path {
        match p {
            Step::Key(k) if s.is_empty() => s.push_str(k),
            Step::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// The key a message should name: the last table key of the path.
fn last_key(path: &[Step]) -> String {
    path.iter()
        .rev()
        .find_map(|p| match p {
            Step::Key(k) => Some(k.clone()),
            Step::Index(_) => None,
        })
        .unwrap_or_default()
}

fn numeric_leaves(v: &toml::Value, path: &mut Vec<Step>, out: &mut Vec<(Vec<Step>, toml::Value)>) {
    match v {
        toml::Value::Integer(_) | toml::Value::Float(_) => out.push((path.clone(), v.clone())),
        toml::Value::Table(t) => {
            for (k, x) in t {
                path.push(Step::Key(k.clone()));
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Step::Index(i));
                numeric_leaves(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn set_at(v: &mut toml::Value, path: &[Step], new: toml::Value) {
    match path.split_first() {
        None => *v = new,
        Some((Step::Key(k), rest)) => set_at(v.get_mut(k.as_str()).unwrap(), rest, new),
        Some((Step::Index(i), rest)) => set_at(v.get_mut(*i).unwrap(), rest, new),
    }
}

fn get_at<'a>(v: &'a toml::Value, path: &[Step]) -> Option<&'a toml::Value> {
    match path.split_first() {
        None => Some(v),
        Some((Step::Key(k), rest)) => get_at(v.get(k.as_str())?, rest),
        Some((Step::Index(i), rest)) => get_at(v.get(*i)?, rest),
    }
}

/// The nasty values for a leaf whose value is `orig`: floats for every leaf, and whole
/// numbers too (a file may write `12` for 12.0, and an integer leaf takes them).
fn nasty_values(orig: &toml::Value) -> Vec<toml::Value> {
    let o = match orig {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        _ => unreachable!(),
    };
    let mut v: Vec<toml::Value> = [
        -1.0,
        0.0,
        -0.0,
        5e-324,
        1e-300,
        1e300,
        -1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        o * 1e6,
        o * 1e-6,
        // Beyond the list asked for: f64's own edges.
        f64::MAX,
        -f64::MAX,
        f64::MIN_POSITIVE,
    ]
    .into_iter()
    .map(toml::Value::Float)
    .collect();
    v.extend(
        [0i64, -1, 1 << 62, i64::MIN]
            .into_iter()
            .map(toml::Value::Integer),
    );
    if let toml::Value::Integer(i) = orig {
        v.extend(
            [i.saturating_mul(1_000_000), i / 1_000_000]
                .into_iter()
                .map(toml::Value::Integer),
        );
    }
    v
}

fn shown(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f:e}"),
        other => other.to_string(),
    }
}

fn as_f64(v: &toml::Value) -> f64 {
    match v {
        toml::Value::Float(f) => *f,
        toml::Value::Integer(i) => *i as f64,
        _ => f64::NAN,
    }
}

/// Whether accepting `value` for `key` is accepting a value no robot has.
fn absurd(key: &str, value: f64) -> bool {
    let a = value.abs();
    let negative_allowed = key.ends_with("_deg");
    !value.is_finite() || a >= 1e15 || (a > 0.0 && a <= 1e-15) || (value < 0.0 && !negative_allowed)
}

/// A message names `key` when it quotes it; a robot that does not hang names the fields that
/// decide it (`DoesNotHang` names the rear arm's four, and every other mass and length enters
/// the sum it reports).
fn names_key(err: &RobotFileError, key: &str) -> bool {
    let text = err.to_string();
    if text.contains(key) {
        return true;
    }
    matches!(err, RobotFileError::Invalid(RobotError::DoesNotHang { .. }))
}

/// The main computations of the model on an accepted robot; the first symptom if any.
fn exercise(r: &Robot) -> Result<(), String> {
    let fin = |what: &str, x: f64| {
        if x.is_finite() {
            Ok(())
        } else {
            Err(format!("{what} = {x} (not finite)"))
        }
    };
    fin("total_mass", r.total_mass())?;
    let lerp = |lo: f64, hi: f64, t: f64| lo + (hi - lo) * t;
    let fractions = [0.0, 0.1, 0.5, 0.9, 1.0];
    let mut forearm: Vec<f64> = fractions
        .iter()
        .map(|&t| lerp(r.forearm_pitch_min, r.forearm_pitch_max, t))
        .collect();
    let mut rear: Vec<f64> = fractions
        .iter()
        .map(|&t| lerp(r.rear_pitch_min, r.rear_pitch_max, t))
        .collect();
    if r.forearm_pitch_min <= 0.0 && 0.0 <= r.forearm_pitch_max {
        forearm.push(0.0);
    }
    if r.rear_pitch_min <= 0.0 && 0.0 <= r.rear_pitch_max {
        rear.push(0.0);
    }
    for &th1 in &forearm {
        fin("box_distance", r.box_distance(th1))?;
        fin("box_line_angle", r.box_line_angle(th1))?;
        for &th5 in &rear {
            for wind in [0.0, 10.0, -10.0] {
                for (solver, result) in [
                    (
                        "static_equilibrium",
                        r.static_equilibrium(th1, th5, wind, 0.0, 0.0),
                    ),
                    (
                        "solve_offset_implicit",
                        r.solve_offset_implicit(th1, th5, wind, 0.0, 0.0),
                    ),
                ] {
                    let Ok(eq) = result else { continue };
                    let at = format!("{solver}(θ1 = {th1}, θ5 = {th5}, wind {wind} N)");
                    fin(&format!("{at}.body_offset"), eq.body_offset)?;
                    fin(&format!("{at}.body_tilt"), eq.pose.body_tilt)?;
                    fin(&format!("{at}.offset_stiffness"), eq.offset_stiffness)?;
                    fin(&format!("{at}.tilt_stiffness"), eq.tilt_stiffness)?;
                    fin(&format!("{at}.torques.residual"), eq.torques.residual)?;
                    fin(&format!("{at}.swing_angle"), eq.geometry.swing_angle)?;
                    fin(&format!("{at}.box_distance"), eq.geometry.box_distance)?;
                    // The kinematics of the same pose.
                    fin(&format!("{at}: body_offset(pose)"), r.body_offset(&eq.pose))?;
                    let c = r.centre_of_mass(&eq.pose);
                    fin(&format!("{at}: centre_of_mass.x"), c.x)?;
                    fin(&format!("{at}: centre_of_mass.y"), c.y)?;
                    if let Ok(g) = r.swing_geometry(th1, th5, eq.body_offset) {
                        fin(&format!("{at}: swing_geometry.body_tilt"), g.body_tilt)?;
                    }
                }
            }
        }
    }
    for &th5 in &rear {
        for wind in [0.0, 10.0, -10.0] {
            let at = format!("zero_offset_solution(θ5 = {th5}, wind {wind} N)");
            if let Ok(p) = r.forearm_pitch_for_zero_offset(th5, wind, 0.0, 0.0, 0.0) {
                fin(
                    &format!("forearm_pitch_for_zero_offset(θ5 = {th5}, wind {wind} N)"),
                    p,
                )?;
                if !(r.forearm_pitch_min..=r.forearm_pitch_max).contains(&p) {
                    return Err(format!("{at}: θ1* = {p} outside the joint limits"));
                }
            }
            if let Ok(s) = r.zero_offset_solution(th5, wind, 0.0, 0.0, 0.0) {
                fin(&format!("{at}.forearm_pitch"), s.forearm_pitch)?;
                fin(&format!("{at}.body_tilt"), s.body_tilt)?;
                fin(&format!("{at}.d_forearm_d_rear"), s.d_forearm_d_rear)?;
                fin(&format!("{at}.d_forearm_d_wind"), s.d_forearm_d_wind)?;
                fin(
                    &format!("{at}.d_forearm_d_friction"),
                    s.d_forearm_d_friction,
                )?;
            }
        }
    }
    // The robot written back out reads back.
    let text = r
        .to_toml_string()
        .map_err(|e| format!("to_toml_string failed: {e}"))?;
    Robot::from_toml_str(&text).map_err(|e| format!("written back out, refused: {e}"))?;
    Ok(())
}

thread_local! {
    /// Set on the threads that run cases: their panics are findings, reported at the end.
    static CASE_THREAD: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Panics on the case threads are caught and reported as findings: the panic hook keeps
/// their noise out of the output, and still reports any other thread's (another test's).
fn quiet_panics_on_case_threads() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !CASE_THREAD.with(|c| c.get()) {
            previous(info)
        }
    }));
}

/// Whether the file was accepted, and what went wrong in the case, if anything.
fn run_case(text: &str, key: &str, value: f64) -> (bool, Option<String>) {
    let outcome = catch_unwind(AssertUnwindSafe(|| match Robot::from_toml_str(text) {
        Err(e) => {
            if names_key(&e, key) {
                (false, None)
            } else {
                (false, Some(format!("refused without naming `{key}`: {e}")))
            }
        }
        Ok(r) => {
            let mut symptoms = Vec::new();
            if absurd(key, value) {
                symptoms.push("accepted a value no robot has".to_string());
            }
            if let Err(e) = exercise(&r) {
                symptoms.push(e);
            }
            (true, (!symptoms.is_empty()).then(|| symptoms.join("; ")))
        }
    }));
    match outcome {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "(no message)".into());
            (false, Some(format!("panic: {msg}")))
        }
    }
}

#[test]
fn every_numeric_key_of_the_robot_file_survives_nasty_values() {
    let start = Instant::now();
    let base_text = Robot::paper().to_toml_string().unwrap();
    let base: toml::Value = toml::from_str(&base_text).unwrap();
    assert_eq!(Robot::from_toml_str(&base_text).unwrap(), Robot::paper());
    let mut leaves = Vec::new();
    numeric_leaves(&base, &mut Vec::new(), &mut leaves);
    assert!(leaves.len() >= 20, "{} numeric keys", leaves.len());

    quiet_panics_on_case_threads();
    let mut failures = Vec::new();
    let mut cases = 0;
    let mut accepted = Vec::new();
    for (path, orig) in &leaves {
        let name = path_name(path);
        let key = last_key(path);
        for value in nasty_values(orig) {
            let mut edited = base.clone();
            set_at(&mut edited, path, value.clone());
            let text = toml::to_string(&edited).unwrap();
            // The file holds the value set (bit for bit; NaN as NaN).
            let back: toml::Value = toml::from_str(&text).unwrap();
            let got = get_at(&back, path).unwrap();
            assert!(
                match (got, &value) {
                    (toml::Value::Float(a), toml::Value::Float(b)) =>
                        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                    (a, b) => a == b,
                },
                "{name}: wrote {value:?}, read {got:?}"
            );
            cases += 1;
            let (tx, rx) = mpsc::channel();
            let (k, v) = (key.clone(), as_f64(&value));
            std::thread::spawn(move || {
                CASE_THREAD.with(|c| c.set(true));
                let _ = tx.send(run_case(&text, &k, v));
            });
            let symptom = match rx.recv_timeout(HANG_LIMIT) {
                Ok((taken, s)) => {
                    if taken {
                        accepted.push(format!("{name} = {}", shown(&value)));
                    }
                    s
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    Some(format!("hang: no answer within {} s", HANG_LIMIT.as_secs()))
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => Some("the case's thread died".into()),
            };
            if let Some(s) = symptom {
                failures.push(format!("{name} = {}: {s}", shown(&value)));
            }
        }
    }
    eprintln!(
        "field chaos (robot file): {} keys, {cases} cases, {} accepted ({}), {:.1} s",
        leaves.len(),
        accepted.len(),
        accepted.join(", "),
        start.elapsed().as_secs_f64()
    );
    assert!(
        failures.is_empty(),
        "{} findings:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
