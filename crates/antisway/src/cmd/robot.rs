//! `antisway robot check FILE`: validate a robot description and print what follows from it.
//! Also the robot loader that every `--robot FILE` option uses ([`load`]).

use super::emit;
use antisway_model::{paper, JointMotion, Loads, Robot};
use anyhow::Context;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: RobotCommand,
}

#[derive(clap::Subcommand)]
enum RobotCommand {
    /// Validate a robot file (TOML) and print its parameters and derived quantities.
    Check {
        /// The robot file, e.g. robots/paper.toml.
        file: PathBuf,
        /// Print JSON (SI units) instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Print the built-in robot (the paper's Table 1) as robot-file text.
    Default,
}

/// The robot from `--robot FILE`, or the paper's robot when no file is given; with a label
/// saying which.
pub fn load(path: Option<&Path>) -> anyhow::Result<(Robot, String)> {
    match path {
        None => Ok((Robot::paper(), "built-in paper robot (Table 1)".into())),
        Some(p) => {
            let text = super::read_text(
                p,
                "a robot file is UTF-8 TOML (`antisway robot default` writes one)",
            )?;
            let robot = Robot::from_toml_str(&text)
                .with_context(|| format!("{} is not a usable robot file", p.display()))?;
            Ok((robot, p.display().to_string()))
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        RobotCommand::Check { file, json } => check(&file, json),
        RobotCommand::Default => emit(&Robot::paper().to_toml_string()?),
    }
}

/// Quantities that follow from the parameters (SI).
struct Derived {
    forearm_centroid_from_joint: f64,
    total_mass: f64,
    box_distance_range: (f64, f64),
    centre_of_mass_height: f64,
    swing_inertia: f64,
    tilt_stiffness: f64,
    offset_stiffness: f64,
    small_swing_frequency: f64,
    wind_force_10ms: f64,
    offset_per_10n: f64,
}

/// The pose the derived quantities are taken at: the symmetric one (θ1 = θ5 = 0), or the
/// joint limit nearest to it where the limits exclude 0 (a valid robot was refused with
/// "forearm_pitch = 0° is outside the joint limits").
fn rest_pose(r: &Robot) -> (f64, f64) {
    (
        0.0f64.clamp(r.forearm_pitch_min, r.forearm_pitch_max),
        0.0f64.clamp(r.rear_pitch_min, r.rear_pitch_max),
    )
}

fn derive(r: &Robot) -> anyhow::Result<Derived> {
    let (t1, t5) = rest_pose(r);
    let rest = r.static_equilibrium(t1, t5, Loads::NONE)?;
    let windy = r.static_equilibrium(t1, t5, Loads::wind(10.0))?;
    let swing_inertia = r.swing_inertia(&JointMotion {
        forearm_pitch: t1,
        rear_pitch: t5,
        ..JointMotion::default()
    });
    // l8 is monotone in |θ1|: its extremes over the limits are at 0 and the farther limit.
    let far = r.forearm_pitch_min.abs().max(r.forearm_pitch_max.abs());
    let zero_inside = r.forearm_pitch_min <= 0.0 && r.forearm_pitch_max >= 0.0;
    let near = if zero_inside {
        0.0
    } else {
        r.forearm_pitch_min.abs().min(r.forearm_pitch_max.abs())
    };
    Ok(Derived {
        forearm_centroid_from_joint: r.forearm_centroid_from_joint(),
        total_mass: r.total_mass(),
        box_distance_range: (r.box_distance(far), r.box_distance(near)),
        centre_of_mass_height: r.centre_of_mass(&rest.pose).y,
        swing_inertia,
        tilt_stiffness: rest.tilt_stiffness,
        offset_stiffness: rest.offset_stiffness,
        small_swing_frequency: (rest.tilt_stiffness / swing_inertia).sqrt()
            / (2.0 * std::f64::consts::PI),
        wind_force_10ms: antisway_model::wind_force(
            antisway_model::PAPER_AIR_DENSITY,
            r.box_wind_area,
            10.0,
        ),
        offset_per_10n: windy.body_offset,
    })
}

/// A note when a robot file leaves out `gravity`: the default (standard gravity) is not
/// the 9.8 m/s² of the paper's coefficients, which a user copying them may expect.
fn gravity_default_note(text: &str) -> Option<String> {
    let table: toml::Table = toml::from_str(text).ok()?;
    (!table.contains_key("gravity")).then(|| {
        format!(
            "(gravity not in the file: the default {} m/s² is used; the paper's robot, \
             robots/paper.toml, states gravity = {})",
            antisway_model::STANDARD_GRAVITY,
            antisway_model::PAPER_GRAVITY
        )
    })
}

fn check(file: &Path, json: bool) -> anyhow::Result<()> {
    let mut o = String::new();
    let (r, label) = load(Some(file))?;
    let d = derive(&r)?;
    let coeffs = paper::coefficients(&r);
    if json {
        let out = serde_json::json!({
            "file": label,
            "valid": true,
            "robot": antisway_model::RobotFile::from(&r),
            "derived": {
                "forearm_centroid_from_joint_m": d.forearm_centroid_from_joint,
                "total_mass_kg": d.total_mass,
                "box_distance_min_m": d.box_distance_range.0,
                "box_distance_max_m": d.box_distance_range.1,
                "centre_of_mass_height_m": d.centre_of_mass_height,
                "swing_inertia_kg_m2": d.swing_inertia,
                "tilt_stiffness_nm_per_rad": d.tilt_stiffness,
                "offset_stiffness_nm_per_m": d.offset_stiffness,
                "small_swing_frequency_hz": d.small_swing_frequency,
                "wind_force_at_10_m_per_s_n": d.wind_force_10ms,
                "body_offset_for_10_n_tailwind_m": d.offset_per_10n,
            },
            "eq10_coefficients": coeffs.iter().map(|c| serde_json::json!({
                "role": c.role, "formula": c.formula, "value": c.value
            })).collect::<Vec<_>>(),
        });
        outln!(o, "{}", serde_json::to_string_pretty(&out)?);
        return emit(&o);
    }
    outln!(o, "{label}: valid robot");
    outln!(o);
    outln!(o, "parameters (paper symbol, code name, value)");
    let rows: [(&str, &str, f64, &str); 15] = [
        ("l1", "box_arm_length", r.box_arm_length, "m"),
        ("l3", "rear_arm_centroid", r.rear_arm_centroid, "m"),
        ("l5", "rear_wheel_distance", r.rear_wheel_distance, "m"),
        ("l6", "forearm_length", r.forearm_length, "m"),
        (
            "l7",
            "forearm_centroid_from_line",
            r.forearm_centroid_from_line,
            "m",
        ),
        ("r", "line_radius", r.line_radius, "m"),
        ("m1", "box_mass", r.box_mass, "kg"),
        ("m2", "forearm_mass", r.forearm_mass, "kg"),
        ("m3", "rear_arm_mass", r.rear_arm_mass, "kg"),
        ("m4", "forearm_wheel_mass", r.forearm_wheel_mass, "kg"),
        ("m5", "rear_wheel_mass", r.rear_wheel_mass, "kg"),
        ("I_B", "box_inertia", r.box_inertia, "kg·m²"),
        ("I_C", "forearm_inertia", r.forearm_inertia, "kg·m²"),
        ("I_D", "rear_arm_inertia", r.rear_arm_inertia, "kg·m²"),
        ("g", "gravity", r.gravity, "m/s²"),
    ];
    for (sym, name, v, unit) in rows {
        outln!(o, "  {sym:<4} {name:<28} {v:>10.4} {unit}");
    }
    if let Some(note) = std::fs::read_to_string(file)
        .ok()
        .and_then(|t| gravity_default_note(&t))
    {
        outln!(o, "  {note}");
    }
    outln!(
        o,
        "  θ1   forearm_pitch limits         [{:.1}°, {:.1}°]",
        r.forearm_pitch_min.to_degrees(),
        r.forearm_pitch_max.to_degrees()
    );
    outln!(
        o,
        "  θ5   rear_pitch limits            [{:.1}°, {:.1}°]",
        r.rear_pitch_min.to_degrees(),
        r.rear_pitch_max.to_degrees()
    );
    outln!(
        o,
        "  A    box_wind_area                {:>10.4} m²",
        r.box_wind_area
    );
    outln!(o);
    outln!(o, "derived");
    let (t1, t5) = rest_pose(&r);
    if (t1, t5) != (0.0, 0.0) {
        outln!(
            o,
            "  (the joint limits exclude the symmetric pose: \"symmetric\" below is θ1 = {:.1}°, θ5 = {:.1}°, the limits nearest to it)",
            t1.to_degrees(),
            t5.to_degrees()
        );
    }
    outln!(
        o,
        "  l2 = l6 − l7 (A → forearm centroid)          {:.4} m",
        d.forearm_centroid_from_joint
    );
    outln!(
        o,
        "  total mass                                   {:.3} kg",
        d.total_mass
    );
    outln!(
        o,
        "  l8 (box centre → line) over the θ1 limits    {:.1} … {:.1} mm",
        d.box_distance_range.0 * 1e3,
        d.box_distance_range.1 * 1e3
    );
    outln!(
        o,
        "  centre of mass at the symmetric pose         {:.1} mm below the line",
        -d.centre_of_mass_height * 1e3
    );
    outln!(
        o,
        "  swing inertia about the line (symmetric)     {:.3} kg·m²",
        d.swing_inertia
    );
    outln!(
        o,
        "  tilt stiffness −dτ/dφ (symmetric)            {:.2} N·m/rad",
        d.tilt_stiffness
    );
    outln!(
        o,
        "  offset stiffness dτ/dδ (symmetric)           {:.4} N·m/mm",
        d.offset_stiffness * 1e-3
    );
    outln!(
        o,
        "  small-swing frequency, no friction           {:.3} Hz",
        d.small_swing_frequency
    );
    outln!(
        o,
        "  wind force at 10 m/s (Eq. 12, ρ = 1.225)     {:.2} N",
        d.wind_force_10ms
    );
    outln!(
        o,
        "  body offset from a 10 N tailwind (θ = 0)     {:.2} mm",
        d.offset_per_10n * 1e3
    );
    outln!(o);
    outln!(o, "Eq. 10–11 coefficients from these parameters");
    for c in coeffs {
        outln!(o, "  {:<40} {:<26} {:>12.6}", c.role, c.formula, c.value);
    }
    emit(&o)
}

#[cfg(test)]
mod tests {
    use super::gravity_default_note;

    #[test]
    fn a_missing_gravity_is_pointed_out() {
        let note = gravity_default_note("box_mass = 1.0\n").unwrap();
        assert!(note.contains("9.80665") && note.contains("9.8"), "{note}");
        assert_eq!(
            gravity_default_note("gravity = 9.8\nbox_mass = 1.0\n"),
            None
        );
    }
}
