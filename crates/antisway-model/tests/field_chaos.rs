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
use antisway_model::{Loads, Robot, RobotError, RobotFileError};
use antisway_testkit::{edits, nasty_values, numeric_leaves, run_cases, Edit, Findings};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Longest a single case may take before it is reported as a hang.
const HANG_LIMIT: Duration = Duration::from_secs(20);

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
                        r.static_equilibrium(th1, th5, Loads::wind(wind)),
                    ),
                    (
                        "solve_offset_implicit",
                        r.solve_offset_implicit(th1, th5, Loads::wind(wind)),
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
            if let Ok(p) = r.forearm_pitch_for_zero_offset(th5, Loads::wind(wind), 0.0) {
                fin(
                    &format!("forearm_pitch_for_zero_offset(θ5 = {th5}, wind {wind} N)"),
                    p,
                )?;
                if !(r.forearm_pitch_min..=r.forearm_pitch_max).contains(&p) {
                    return Err(format!("{at}: θ1* = {p} outside the joint limits"));
                }
            }
            if let Ok(s) = r.zero_offset_solution(th5, Loads::wind(wind), 0.0) {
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

/// Whether the file was accepted, and what went wrong in the case, if anything.
fn run_case(text: &str, key: &str, value: f64) -> (bool, Option<String>) {
    match Robot::from_toml_str(text) {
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
    }
}

#[test]
fn every_numeric_key_of_the_robot_file_survives_nasty_values() {
    let start = Instant::now();
    let base_text = Robot::paper().to_toml_string().unwrap();
    let base: toml::Value = toml::from_str(&base_text).unwrap();
    assert_eq!(Robot::from_toml_str(&base_text).unwrap(), Robot::paper());
    let leaves = numeric_leaves(&base);
    assert!(leaves.len() >= 20, "{} numeric keys", leaves.len());
    let cases = Arc::new(edits("robot file", &base, &leaves, nasty_values));

    // A message should name the last table key of the path (the line's key).
    let run = run_cases(cases.clone(), HANG_LIMIT, |c: &Edit| {
        run_case(&c.text, &c.path.last_key(), c.value.as_f64())
    });
    let mut findings = Findings::new();
    let mut accepted = Vec::new();
    for (c, ending) in cases.iter().zip(run.endings) {
        let label = format!("{} = {}", c.path, c.value);
        // A panic, a hang: not accepted, a finding.
        let (taken, symptom) = ending.outcome().unwrap_or_else(|e| (false, Some(e)));
        if taken {
            accepted.push(label.clone());
        }
        if let Some(s) = symptom {
            findings.note(&label, s);
        }
    }
    eprintln!(
        "field chaos (robot file): {} keys, {} cases, {} accepted ({}), {:.1} s",
        leaves.len(),
        cases.len(),
        accepted.len(),
        accepted.join(", "),
        start.elapsed().as_secs_f64()
    );
    findings.assert_none();
}
