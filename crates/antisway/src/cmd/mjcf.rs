//! `antisway mjcf [SCENARIO] [--set KEY=VALUE]… [--out FILE.xml]`: the scenario's robot,
//! friction and damping as a MuJoCo model (see `antisway_sim::mjcf`), for a cross-check of
//! the swing in another engine (`tools/mujoco_crosscheck.py`).

use std::path::PathBuf;

use anyhow::Context;

use super::simulate::{build_model, load_given_scenario};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario TOML file or built-in scenario name (default paper-calm).
    pub scenario: Option<String>,
    /// Set any key of the scenario to a TOML value before it is read (repeatable), as
    /// `antisway simulate --set`.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// The MJCF file to write.
    #[arg(long, default_value = "out/robot.xml")]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (s, label, base) = load_given_scenario(args.scenario.as_deref(), &args.set)?;
    super::simulate::note_rear_phase_only(&s, "mjcf");
    let model = build_model(&s, base.as_deref(), None).with_context(|| format!("in {label}"))?;
    // The MJCF holds no controller, but a scenario's [controller] must still be one.
    super::simulate::controller_config(&s, None).with_context(|| format!("in {label}"))?;
    let name = if s.name.is_empty() {
        "antisway robot"
    } else {
        &s.name
    };
    // What MuJoCo's model cannot hold is said, not dropped silently.
    if model.friction.profile.is_some() {
        println!(
            "note: the friction level varies along the line here (friction.variation = {}); MuJoCo's frictionloss is constant: the mean static torque {} N·m is written",
            s.friction.variation, model.friction.static_torque
        );
    }
    if model.friction.kinetic_torque != model.friction.static_torque {
        println!(
            "note: MuJoCo's dry friction has one level: frictionloss is the static torque {} N·m (kinetic {} N·m here)",
            model.friction.static_torque, model.friction.kinetic_torque
        );
    }
    if model.wind.sign != 0.0 {
        println!(
            "note: MJCF has no wind: the scenario's force acts at the site wind_point ({} m above the box centre), where tools/mujoco_crosscheck.py applies run.csv's wind_force_n",
            model.wind.height_above_box
        );
    }
    let text = antisway_sim::mjcf::mjcf(&model, name);
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(&args.out, text).with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "wrote {} (MuJoCo model of {name}: hinges swing, forearm_pitch, rear_pitch; swing frictionloss {} N·m, damping {} N·m·s/rad)",
        args.out.display(),
        model.friction.static_torque,
        model.damping + model.friction.viscous
    );
    Ok(())
}
