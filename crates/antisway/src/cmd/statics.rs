//! `antisway statics`: the static moment balance (paper Eq. 6–11).
//!
//! - `--forearm-pitch DEG --rear-pitch DEG`: the rest pose (δ, β, φ, l8…l11, Eq. 7's terms);
//! - `--solve-forearm --rear-pitch DEG`: the forearm pitch θ1* that gives δ = 0;
//! - `--rear-sweep FROM:TO:STEP` instead of `--rear-pitch`: a markdown table over θ5, one
//!   column per `--wind-force` value (comma-separated).

use super::emit;
use antisway_model::{paper, Loads, Robot, StaticEquilibrium, ZeroOffsetSolution};
use anyhow::{bail, Context};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Forearm pitch θ1 (degrees). Required unless --solve-forearm.
    #[arg(long, allow_hyphen_values = true)]
    forearm_pitch: Option<f64>,
    /// Rear-arm pitch θ5 (degrees).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "rear_sweep")]
    rear_pitch: Option<f64>,
    /// Sweep θ5 over FROM:TO:STEP (degrees) and print a markdown table.
    #[arg(long, value_name = "FROM:TO:STEP", allow_hyphen_values = true)]
    rear_sweep: Option<String>,
    /// Solve for the forearm pitch θ1* that puts the box straight below the line (δ = 0).
    #[arg(long, conflicts_with = "forearm_pitch")]
    solve_forearm: bool,
    /// Horizontal wind force on the control box (N), positive = tailwind (pushes the box
    /// towards +δ). Several comma-separated values only with --rear-sweep.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    wind_force: Vec<f64>,
    /// Wind speed (m/s) instead of --wind-force: F = ½·ρ·A·V² (paper Eq. 12) with the
    /// robot's box_wind_area; signed like the force.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "wind_force")]
    wind_speed: Option<f64>,
    /// Air density ρ for --wind-speed (kg/m³; default the paper's 1.225).
    #[arg(long, allow_hyphen_values = true)]
    air_density: Option<f64>,
    /// Height of the wind's point of action below the box centre (m).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    wind_lever: f64,
    /// Friction torque of the line on the wheel (N·m), counter-clockwise positive: the
    /// paper's f_max·r, which holds back a rear-arm lean θ5 > 0 and a tailwind.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0.0)]
    friction_torque: f64,
    /// Starting guess for --solve-forearm (degrees; default 0°, or the middle of the
    /// forearm's joint limits if they exclude 0°).
    #[arg(long, allow_hyphen_values = true)]
    initial_guess: Option<f64>,
    /// Robot file (TOML); default: the paper's robot (Table 1).
    #[arg(long)]
    robot: Option<PathBuf>,
    /// Print JSON (SI units, keys carry the unit) instead of text.
    #[arg(long)]
    json: bool,
}

impl Args {
    /// The loads for a wind force (N): this command's friction torque and wind lever.
    fn loads(&self, wind_force: f64) -> Loads {
        Loads {
            wind_force,
            friction_torque: self.friction_torque,
            wind_lever: self.wind_lever,
        }
    }
}

fn finite(name: &str, v: f64) -> anyhow::Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        bail!("{name} must be a finite number (got {v})")
    }
}

fn parse_sweep(s: &str) -> anyhow::Result<Vec<f64>> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        bail!("--rear-sweep must be FROM:TO:STEP in degrees, e.g. 0:40:5 (got {s:?})");
    }
    let num = |p: &str, what: &str| -> anyhow::Result<f64> {
        let v: f64 = p
            .trim()
            .parse()
            .with_context(|| format!("--rear-sweep {what} {p:?} is not a number"))?;
        finite(&format!("--rear-sweep {what}"), v)
    };
    let (from, to, step) = (
        num(parts[0], "FROM")?,
        num(parts[1], "TO")?,
        num(parts[2], "STEP")?,
    );
    if step <= 0.0 || to < from {
        bail!("--rear-sweep needs FROM ≤ TO and STEP > 0 (got {s:?})");
    }
    let n = ((to - from) / step + 1e-9).floor() as usize;
    if n > 10_000 {
        bail!("--rear-sweep has {n} points; use a larger STEP (at most 10 000 points)");
    }
    Ok((0..=n).map(|i| from + step * i as f64).collect())
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let (robot, label) = super::robot::load(a.robot.as_deref())?;
    finite("--wind-lever", a.wind_lever)?;
    if a.wind_lever.abs() > antisway_model::MAX_LENGTH {
        bail!(
            "--wind-lever {} m: the wind's point of action must lie within {} m of the box centre (it is a length on the robot, in m)",
            antisway_sim::readable_number(a.wind_lever, None),
            antisway_model::MAX_LENGTH
        );
    }
    finite("--friction-torque", a.friction_torque)?;
    // Options only one mode reads are refused in the others (they were dropped unchecked).
    if a.air_density.is_some() && a.wind_speed.is_none() {
        bail!("--air-density: only --wind-speed uses it (F = ½ρAV²); a --wind-force is a force already");
    }
    if a.initial_guess.is_some() && !a.solve_forearm {
        bail!("--initial-guess: only --solve-forearm uses it (a starting θ1 for the solve)");
    }
    if let Some(g) = a.initial_guess {
        finite("--initial-guess", g)?;
        let guess = g.to_radians();
        if guess < robot.forearm_pitch_min || guess > robot.forearm_pitch_max {
            bail!(
                "--initial-guess = {}° is outside the forearm's joint limits [{:.3}°, {:.3}°]; \
                 give a starting θ1 within them (robot fields forearm_pitch_min_deg/forearm_pitch_max_deg)",
                antisway_sim::readable_number(g, None),
                robot.forearm_pitch_min.to_degrees(),
                robot.forearm_pitch_max.to_degrees()
            );
        }
    }
    let winds: Vec<f64> = match a.wind_speed {
        Some(v) => {
            finite("--wind-speed", v)?;
            let rho = a.air_density.unwrap_or(antisway_model::PAPER_AIR_DENSITY);
            finite("--air-density", rho)?;
            if rho < 0.0 {
                bail!("--air-density must be ≥ 0 kg/m³ (got {rho})");
            }
            vec![antisway_model::wind_force(rho, robot.box_wind_area, v)]
        }
        None => a
            .wind_force
            .iter()
            .map(|&f| finite("--wind-force", f))
            .collect::<anyhow::Result<_>>()?,
    };
    let forearm = match (a.solve_forearm, a.forearm_pitch) {
        (true, _) => None,
        (false, Some(t1)) => Some(finite("--forearm-pitch", t1)?.to_radians()),
        (false, None) => bail!("give --forearm-pitch DEG, or --solve-forearm to solve for it"),
    };
    if let Some(sweep) = &a.rear_sweep {
        let rear = parse_sweep(sweep)?;
        return sweep_table(&robot, &label, forearm, &rear, &winds, &a);
    }
    let Some(t5) = a.rear_pitch else {
        bail!("give --rear-pitch DEG (or --rear-sweep FROM:TO:STEP)");
    };
    let t5 = finite("--rear-pitch", t5)?.to_radians();
    if winds.len() != 1 {
        bail!("several --wind-force values need --rear-sweep; give one value");
    }
    let wind = winds[0];
    match forearm {
        Some(t1) => point(&robot, &label, t1, t5, wind, &a),
        None => solve(&robot, &label, t5, wind, &a),
    }
}

fn equilibrium_json(e: &StaticEquilibrium) -> serde_json::Value {
    let g = &e.geometry;
    let t = &e.torques;
    serde_json::json!({
        "forearm_pitch_rad": e.pose.forearm_pitch,
        "rear_pitch_rad": e.pose.rear_pitch,
        "body_offset_m": e.body_offset,
        "swing_angle_rad": g.swing_angle,
        "body_tilt_rad": g.body_tilt,
        "box_line_angle_rad": g.box_line_angle,
        "l8_box_distance_m": g.box_distance,
        "l9_forearm_lever_m": g.forearm_lever,
        "l10_rear_arm_lever_m": g.rear_arm_lever,
        "l11_rear_wheel_lever_m": g.rear_wheel_lever,
        "torques_nm": {
            "m1_box": t.box_gravity,
            "m2_forearm": t.forearm_gravity,
            "m3_rear_arm": t.rear_arm_gravity,
            "m5_rear_wheel": t.rear_wheel_gravity,
            "wind": t.wind,
            "friction": t.friction,
            "residual": t.residual,
        },
        "offset_stiffness_nm_per_m": e.offset_stiffness,
        "tilt_stiffness_nm_per_rad": e.tilt_stiffness,
    })
}

fn is_paper(r: &Robot) -> bool {
    *r == Robot::paper()
}

fn point(r: &Robot, label: &str, t1: f64, t5: f64, wind: f64, a: &Args) -> anyhow::Result<()> {
    let mut o = String::new();
    let e = r.static_equilibrium(t1, t5, a.loads(wind))?;
    let check = r.solve_offset_implicit(t1, t5, a.loads(wind))?;
    // The paper's own Eq. 11 route, for comparison: its unsigned arccos with this robot's
    // exact constants, and (for the Table 1 robot) its printed, rounded constants.
    // Eq. 11 puts the wind at the box centre: with a lever it answers another question.
    let comparable = a.wind_lever == 0.0 || wind == 0.0;
    let exact = paper::Eq11Constants::from_robot(r);
    let unsigned = paper::eq11_offset(&exact, false, t1, t5, wind, a.friction_torque)
        .ok()
        .filter(|_| comparable);
    let printed = if is_paper(r) && comparable {
        paper::printed_eq11_offset(t1, t5, wind, a.friction_torque).ok()
    } else {
        None
    };
    if a.json {
        let mut v = equilibrium_json(&e);
        v["robot"] = label.into();
        v["wind_force_n"] = wind.into();
        v["wind_lever_m"] = a.wind_lever.into();
        v["friction_torque_nm"] = a.friction_torque.into();
        v["eq9_bracketing_body_offset_m"] = check.body_offset.into();
        if let Some(p) = unsigned {
            v["paper_unsigned_arccos_body_offset_m"] = p.into();
        }
        if let Some(p) = printed {
            v["paper_printed_eq11_body_offset_m"] = p.into();
        }
        outln!(o, "{}", serde_json::to_string_pretty(&v)?);
        return emit(&o);
    }
    let g = &e.geometry;
    let t = &e.torques;
    outln!(o, "robot: {label}");
    outln!(
        o,
        "θ1 = {:.3}°, θ5 = {:.3}°, wind {:.3} N (tailwind +) at {:.3} m below the box centre, friction torque {:.4} N·m (counter-clockwise +)",
        t1.to_degrees(),
        t5.to_degrees(),
        wind,
        a.wind_lever,
        a.friction_torque
    );
    outln!(o);
    outln!(o, "rest pose (Eq. 6, signed)");
    outln!(
        o,
        "  body offset δ                {:>10.3} mm",
        e.body_offset * 1e3
    );
    outln!(
        o,
        "  swing angle β                {:>10.4} °",
        g.swing_angle.to_degrees()
    );
    if let Some(note) = large_swing_note(g.swing_angle) {
        outln!(o, "  note: {note}");
    }
    outln!(
        o,
        "  body tilt φ                  {:>10.4} °",
        g.body_tilt.to_degrees()
    );
    outln!(
        o,
        "  box–line angle γ (φ = γ − β) {:>10.4} °",
        g.box_line_angle.to_degrees()
    );
    outln!(
        o,
        "  l8  box centre → line        {:>10.3} mm",
        g.box_distance * 1e3
    );
    outln!(
        o,
        "  l9  forearm centroid lever   {:>10.3} mm",
        g.forearm_lever * 1e3
    );
    outln!(
        o,
        "  l10 rear-arm centroid lever  {:>10.3} mm",
        g.rear_arm_lever * 1e3
    );
    outln!(
        o,
        "  l11 rear-wheel lever         {:>10.3} mm",
        g.rear_wheel_lever * 1e3
    );
    outln!(o);
    outln!(o, "torques (Eq. 7: M3 + M5 + M_Fw = M_f + M1 + M2)");
    outln!(
        o,
        "  M1   = m1·g·δ                {:>10.4} N·m",
        t.box_gravity
    );
    outln!(
        o,
        "  M2   = m2·g·l9               {:>10.4} N·m",
        t.forearm_gravity
    );
    outln!(
        o,
        "  M3   = m3·g·l10              {:>10.4} N·m",
        t.rear_arm_gravity
    );
    outln!(
        o,
        "  M5   = m5·g·l11              {:>10.4} N·m",
        t.rear_wheel_gravity
    );
    outln!(o, "  M_Fw = F_w·l8·cos β (+ lever) {:>9.4} N·m", t.wind);
    outln!(o, "  M_f  (friction)              {:>10.4} N·m", t.friction);
    outln!(
        o,
        "  residual                     {:>10.2e} N·m",
        t.residual
    );
    outln!(o);
    outln!(
        o,
        "static stiffness dτ/dδ = {:.4} N·m/mm, −dτ/dφ = {:.2} N·m/rad",
        e.offset_stiffness * 1e-3,
        e.tilt_stiffness
    );
    outln!(
        o,
        "cross-check: Eq. 9 solved in δ by bracketing: δ = {:.6} mm",
        check.body_offset * 1e3
    );
    outln!(o, "for comparison, the paper's route (not used):");
    if !comparable {
        outln!(
            o,
            "  not shown: Eq. 11 has the wind at the box centre, and --wind-lever {} m moves it",
            a.wind_lever
        );
    }
    if let Some(p) = unsigned {
        outln!(
            o,
            "  Eq. 11 with its unsigned arccos (exact constants)         δ = {:.3} mm",
            p * 1e3
        );
    }
    if let Some(p) = printed {
        outln!(
            o,
            "  Eq. 11 as printed (rounded constants, unsigned arccos)   δ = {:.3} mm",
            p * 1e3
        );
    }
    emit(&o)
}

/// The solve's starting θ1 (rad): --initial-guess, else 0, else (limits excluding 0) the
/// middle of the forearm's joint limits.
fn initial_guess(r: &Robot, a: &Args) -> f64 {
    match a.initial_guess {
        Some(g) => g.to_radians(),
        None if (r.forearm_pitch_min..=r.forearm_pitch_max).contains(&0.0) => 0.0,
        None => 0.5 * (r.forearm_pitch_min + r.forearm_pitch_max),
    }
}

fn solve(r: &Robot, label: &str, t5: f64, wind: f64, a: &Args) -> anyhow::Result<()> {
    let mut o = String::new();
    let s: ZeroOffsetSolution = r.zero_offset_solution(t5, a.loads(wind), initial_guess(r, a))?;
    let e = r.static_equilibrium(s.forearm_pitch, t5, a.loads(wind))?;
    if a.json {
        let v = serde_json::json!({
            "robot": label,
            "rear_pitch_rad": t5,
            "wind_force_n": wind,
            "wind_lever_m": a.wind_lever,
            "friction_torque_nm": a.friction_torque,
            "forearm_pitch_rad": s.forearm_pitch,
            "body_tilt_rad": s.body_tilt,
            "d_forearm_d_rear": s.d_forearm_d_rear,
            "d_forearm_d_wind_rad_per_n": s.d_forearm_d_wind,
            "d_forearm_d_friction_rad_per_nm": s.d_forearm_d_friction,
            "iterations": s.iterations,
            "check_body_offset_m": e.body_offset,
            "equilibrium": equilibrium_json(&e),
        });
        outln!(o, "{}", serde_json::to_string_pretty(&v)?);
        return emit(&o);
    }
    outln!(o, "robot: {label}");
    outln!(
        o,
        "θ5 = {:.3}°, wind {:.3} N (tailwind +), friction torque {:.4} N·m (counter-clockwise +)",
        t5.to_degrees(),
        wind,
        a.friction_torque
    );
    outln!(o);
    outln!(o, "forearm pitch for zero body offset");
    outln!(
        o,
        "  θ1*                  {:>10.4} °",
        s.forearm_pitch.to_degrees()
    );
    outln!(
        o,
        "  body tilt φ there    {:>10.4} °",
        s.body_tilt.to_degrees()
    );
    outln!(
        o,
        "  dθ1*/dθ5             {:>10.5} (°/°)",
        s.d_forearm_d_rear
    );
    outln!(
        o,
        "  dθ1*/dF_w            {:>10.5} °/N",
        s.d_forearm_d_wind.to_degrees()
    );
    outln!(
        o,
        "  dθ1*/dM_f            {:>10.5} °/(N·m)",
        s.d_forearm_d_friction.to_degrees()
    );
    outln!(o, "  solver iterations    {:>10}", s.iterations);
    outln!(
        o,
        "  check: δ at θ1*      {:>10.2e} mm",
        e.body_offset * 1e3
    );
    emit(&o)
}

fn sweep_table(
    r: &Robot,
    label: &str,
    forearm: Option<f64>,
    rear: &[f64],
    winds: &[f64],
    a: &Args,
) -> anyhow::Result<()> {
    let mut o = String::new();
    let mut rows = Vec::with_capacity(rear.len());
    for &t5d in rear {
        let t5 = t5d.to_radians();
        let mut cells = Vec::with_capacity(winds.len());
        for &w in winds {
            let v = match forearm {
                Some(t1) => {
                    r.static_equilibrium(t1, t5, a.loads(w))
                        .with_context(|| format!("at θ5 = {t5d}°, wind {w} N"))?
                        .body_offset
                }
                None => r
                    .forearm_pitch_for_zero_offset(t5, a.loads(w), initial_guess(r, a))
                    .with_context(|| format!("at θ5 = {t5d}°, wind {w} N"))?,
            };
            cells.push(v);
        }
        rows.push((t5d, cells));
    }
    if a.json {
        let v = serde_json::json!({
            "robot": label,
            "quantity": if forearm.is_some() { "body_offset_m" } else { "forearm_pitch_for_zero_offset_rad" },
            "forearm_pitch_rad": forearm,
            "friction_torque_nm": a.friction_torque,
            "wind_forces_n": winds,
            "rows": rows.iter().map(|(t5, c)| serde_json::json!({"rear_pitch_deg": t5, "values": c})).collect::<Vec<_>>(),
        });
        outln!(o, "{}", serde_json::to_string_pretty(&v)?);
        return emit(&o);
    }
    let head: Vec<String> = winds
        .iter()
        .map(|w| match forearm {
            Some(_) => format!("δ (mm), F_w = {w} N"),
            None => format!("θ1* (°), F_w = {w} N"),
        })
        .collect();
    outln!(o, "| θ5 (°) | {} |", head.join(" | "));
    outln!(o, "|---:|{}", "---:|".repeat(winds.len()));
    for (t5d, cells) in rows {
        let c: Vec<String> = cells
            .iter()
            .map(|&v| match forearm {
                Some(_) => format!("{:.2}", v * 1e3),
                None => format!("{:.3}", v.to_degrees()),
            })
            .collect();
        outln!(o, "| {t5d} | {} |", c.join(" | "));
    }
    emit(&o)
}

/// A note for a rest pose with the box swung far out: a valid solution of the statics, but
/// of loads (wind, friction) no line robot meets in service.
fn large_swing_note(swing_angle: f64) -> Option<String> {
    (swing_angle.abs() > 60f64.to_radians()).then(|| {
        format!(
            "|β| = {:.1}° > 60°: the box hangs nearly level with the line; the given wind or \
             friction is far beyond service conditions (check --wind-force / --wind-speed \
             and --friction-torque)",
            swing_angle.abs().to_degrees()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::large_swing_note;

    #[test]
    fn a_box_swung_past_60_degrees_gets_a_note() {
        let note = large_swing_note(89.99f64.to_radians()).unwrap();
        assert!(note.contains("|β| = 90.0° > 60°"), "{note}");
        assert!(large_swing_note(-70f64.to_radians()).is_some());
        assert_eq!(large_swing_note(10f64.to_radians()), None);
    }
}
