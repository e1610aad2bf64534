//! `antisway simulate`: one obstacle crossing → DIR/run.csv, DIR/summary.json (and a plot).

use std::path::{Path, PathBuf};

use antisway_control::{ControllerConfig, ControllerKind, GainRecorder, PidGains};
use antisway_model::Robot;
use antisway_sim::scenario::WindSide;
use antisway_sim::{
    builtin, rear_trajectory_from_csv, run_crossing, Crossing, CrossingResult, Model, RunResult,
    Scenario, SimError, Trajectory,
};
use anyhow::{bail, Context};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario TOML file, or the name of a built-in scenario (paper-calm, paper-tail,
    /// paper-head, paper-prototype-calm, paper-prototype-fans, full-crossing). Default:
    /// paper-calm. A scenario with [plan.forearm_crossing] runs the whole crossing (the
    /// rear arm, then the forearm).
    pub scenario: Option<String>,
    /// Controller replacing the scenario's `[controller]`: a controller file (as
    /// controllers/*.toml, e.g. one `antisway optimize` wrote), a file shipped in
    /// controllers/ (paper_pid.toml, …) or a kind with its default settings (none, pid,
    /// fuzzy-pid, feedforward-fuzzy-pid, adrc). Repeat it to compare controllers on the same
    /// crossing: each run goes to DIR/LABEL/, and DIR/compare.csv, compare.json and
    /// compare.png|svg put them side by side.
    #[arg(long, value_name = "FILE|NAME")]
    pub controller: Vec<String>,
    /// Wind side replacing the scenario's (none, tail, head); tail/head without a force or
    /// speed in the scenario use the paper's 10 N.
    #[arg(long)]
    pub wind: Option<String>,
    /// CSV of the rear-arm pitch (`time,rear_pitch` in s, rad; or `time,rear_rate` in s,
    /// rad/s) replacing the built-in plan.
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Set any key of the scenario to a TOML value before it is read (repeat the option for
    /// several), e.g. --set sensor.latency=0.002 or --set 'wind.force = 6.0'. One key at a
    /// time: a table for a whole section must keep every key the section has.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/simulate")]
    pub out: PathBuf,
}

/// Reads a scenario from a file or the built-in set, with the command line's `--set` edits
/// (see [`load_scenario_file_with`]); also returns the file's directory (for resolving the
/// files it names), None for a built-in scenario.
pub fn load_scenario_with(
    arg: Option<&str>,
    sets: &[String],
) -> anyhow::Result<(Scenario, Option<PathBuf>)> {
    let (s, file) = load_scenario_file_with(arg, sets)?;
    Ok((s, file.and_then(|p| p.parent().map(Path::to_path_buf))))
}

/// A command's scenario argument and `--set` edits, read ([`load_scenario_file_with`]): the
/// scenario, how errors name it ([`scenario_label`]) and its file's directory, where the
/// files it names are (None for a built-in scenario).
pub fn load_given_scenario(
    arg: Option<&str>,
    sets: &[String],
) -> anyhow::Result<(Scenario, String, Option<PathBuf>)> {
    let (s, file) = load_scenario_file_with(arg, sets)?;
    for note in s.beyond_the_run() {
        eprintln!("note: {note}");
    }
    let label = scenario_label(file.as_deref(), arg, sets);
    let dir = file.and_then(|p| p.parent().map(Path::to_path_buf));
    Ok((s, label, dir))
}

/// Tells the user that `command` runs only the rear arm's crossing of a scenario that also
/// has the forearm's (nothing a user gave is ignored silently).
pub fn note_rear_phase_only(s: &Scenario, command: &str) {
    if s.plan.forearm_crossing.is_some() {
        eprintln!(
            "note: this scenario also has the forearm's crossing ([plan.forearm_crossing]); \
             `antisway {command}` runs the rear arm's crossing only (`antisway simulate` and \
             `antisway sweep` run both)"
        );
    }
}

/// How errors name the scenario a command runs: its file or built-in name, and the
/// `--set` edits made to it.
pub fn scenario_label(file: Option<&Path>, arg: Option<&str>, sets: &[String]) -> String {
    let mut label = match file {
        Some(f) => f.display().to_string(),
        None => format!("built-in scenario {}", arg.unwrap_or("paper-calm")),
    };
    for s in sets {
        label.push_str(&format!(" --set {}", s.trim()));
    }
    label
}

/// Reads a scenario from a file or the built-in set; also returns the file's own path.
pub fn load_scenario_file(arg: Option<&str>) -> anyhow::Result<(Scenario, Option<PathBuf>)> {
    load_scenario_file_with(arg, &[])
}

/// As [`load_scenario_file`], with the command line's `--set KEY=VALUE` edits (any key of
/// the scenario TOML, dotted, set to a TOML value) put into the scenario before it is read,
/// so that the scenario's own checks name a value it cannot use. An edited scenario's name
/// says so (in the report, the figures' titles and summary.json).
pub fn load_scenario_file_with(
    arg: Option<&str>,
    sets: &[String],
) -> anyhow::Result<(Scenario, Option<PathBuf>)> {
    let name = arg.unwrap_or("paper-calm");
    let path = Path::new(name);
    let (text, file, source) = if path.exists() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        note_if_empty(path, &text);
        (text, Some(path.to_path_buf()), path.display().to_string())
    } else {
        match builtin::scenario_text(name) {
            Some(t) => (t.to_string(), None, format!("built-in scenario {name}")),
            None => {
                let names: Vec<&str> = builtin::SCENARIOS.iter().map(|(n, _)| *n).collect();
                bail!(
                    "no scenario file `{name}` and no built-in scenario of that name (built-in: {})",
                    names.join(", ")
                )
            }
        }
    };
    Ok((edit_scenario_text(&text, &source, sets)?, file))
}

/// Tells the user that a scenario file sets nothing (empty, or only comments), so that every
/// field takes its default: an empty file is valid TOML, but almost surely not what was meant
/// (the defaults are not a calibrated paper scenario).
fn note_if_empty(path: &Path, text: &str) {
    // Once per process: `scan` reads its scenario again at every value.
    static NOTED: std::sync::Once = std::sync::Once::new();
    if toml::from_str::<toml::Table>(text).is_ok_and(|t| t.is_empty()) {
        NOTED.call_once(|| {
            let names: Vec<&str> = builtin::SCENARIOS.iter().map(|(n, _)| *n).collect();
            eprintln!(
                "note: {} sets nothing (it is empty or only comments), so every field takes \
                 its default, which is not one of the calibrated paper scenarios (built-in: {})",
                path.display(),
                names.join(", ")
            );
        });
    }
}

/// A scenario's TOML text (from `source`, as errors name it) read with the command line's
/// `--set KEY=VALUE` edits put in first; an edited scenario's name says so.
pub fn edit_scenario_text(text: &str, source: &str, sets: &[String]) -> anyhow::Result<Scenario> {
    if sets.is_empty() {
        return Scenario::from_toml_str(text).with_context(|| format!("in {source}"));
    }
    let edits = sets
        .iter()
        .map(|a| super::sweep::SpecEdit::parse_set_for(a, "--set sensor.latency=0.002"))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let table: toml::Table = toml::from_str(text).with_context(|| format!("in {source}"))?;
    for e in &edits {
        super::sweep::refuse_dropped_keys(&table, e, source)?;
    }
    let mut s = super::sweep::read_edited(
        source,
        text,
        &edits,
        |e| {
            let mut t = table.clone();
            super::sweep::set_keys(&mut t, e, source, Clone::clone)?;
            toml::to_string(&t).context("writing the edited scenario")
        },
        |t| Ok(Scenario::from_toml_str(t)?),
        |t| {
            toml::from_str::<Scenario>(t)
                .err()
                .map(|e| antisway_model::plain_toml_message(e.message()))
        },
    )?;
    let base_name = if s.name.is_empty() {
        "scenario".to_string()
    } else {
        s.name.clone()
    };
    let said: Vec<&str> = edits.iter().map(|e| e.option.as_str()).collect();
    s.name = format!("{base_name} ({})", said.join(" "));
    Ok(s)
}

/// The robot file and trajectory CSV the scenario names (relative to the scenario's
/// directory) or the one given on the command line, read: the base robot, the θ5
/// trajectory and the CSV's path.
pub fn read_inputs(
    s: &Scenario,
    base_dir: Option<&Path>,
    trajectory: Option<&Path>,
) -> anyhow::Result<(Robot, Option<Trajectory>, Option<PathBuf>)> {
    let resolve = |f: &str| -> PathBuf {
        let p = PathBuf::from(f);
        match base_dir {
            Some(d) if p.is_relative() => d.join(p),
            _ => p,
        }
    };
    let robot = match &s.robot.file {
        Some(f) => {
            let p = resolve(f);
            let text = super::read_text(&p, "`robot.file` names a robot file: UTF-8 TOML")?;
            Robot::from_toml_str(&text).with_context(|| format!("in {}", p.display()))?
        }
        None => Robot::paper(),
    };
    let traj_path = match (trajectory, &s.plan.trajectory) {
        (Some(p), _) => Some(p.to_path_buf()),
        (None, Some(f)) => Some(resolve(f)),
        (None, None) => None,
    };
    let traj = match &traj_path {
        Some(p) => {
            let text = super::read_text(p, "a trajectory is a UTF-8 CSV file")?;
            let (t, _) = rear_trajectory_from_csv(&text, s.plan.initial_rear_pitch)
                .with_context(|| format!("in {}", p.display()))?;
            Some(t)
        }
        None => None,
    };
    Ok((robot, traj, traj_path))
}

/// A trajectory the robot cannot follow is the CSV's fault: name it.
fn name_trajectory(e: SimError, traj_path: &Option<PathBuf>, on_cli: bool) -> anyhow::Error {
    match (&e, traj_path) {
        (SimError::Invalid { field, .. }, Some(p)) if field == "plan.trajectory" => {
            let from = if on_cli {
                "--trajectory"
            } else {
                "plan.trajectory ="
            };
            anyhow::Error::new(e).context(format!("{from} {}", p.display()))
        }
        _ => e.into(),
    }
}

/// Builds the model, reading the robot file and trajectory CSV the scenario names
/// (relative to the scenario's directory) or the one given on the command line.
pub fn build_model(
    s: &Scenario,
    base_dir: Option<&Path>,
    trajectory: Option<&Path>,
) -> anyhow::Result<Model> {
    let (robot, traj, traj_path) = read_inputs(s, base_dir, trajectory)?;
    // A command that runs the rear arm's phase only still refuses a bad forearm phase: a
    // value given is checked whether or not it is used.
    if s.plan.forearm_crossing.is_some() {
        s.build_crossing_with(&robot, traj.clone())
            .map_err(|e| name_trajectory(e, &traj_path, trajectory.is_some()))?;
    }
    s.build_with(&robot, traj)
        .map_err(|e| name_trajectory(e, &traj_path, trajectory.is_some()))
}

/// Builds both phases of a whole crossing (the scenario has `[plan.forearm_crossing]`),
/// reading files as [`build_model`].
pub fn build_crossing(
    s: &Scenario,
    base_dir: Option<&Path>,
    trajectory: Option<&Path>,
) -> anyhow::Result<Crossing> {
    let (robot, traj, traj_path) = read_inputs(s, base_dir, trajectory)?;
    s.build_crossing_with(&robot, traj)
        .map_err(|e| name_trajectory(e, &traj_path, trajectory.is_some()))
}

/// The controller the scenario (or `--controller`, resolved as
/// [`super::controller_ref::resolve`] does, from the current directory) describes, and the
/// directory its relative `fuzzy.file` starts from if not the scenario's.
pub fn controller_config(
    s: &Scenario,
    entry: Option<&str>,
) -> anyhow::Result<(ControllerConfig, Option<PathBuf>)> {
    if let Some(e) = entry {
        let named = super::controller_ref::resolve(e, Path::new("."), "--controller")?;
        return Ok((named.config, named.dir));
    }
    if s.controller.is_empty() {
        return Ok((ControllerConfig::of_kind(ControllerKind::None), None));
    }
    let text = toml::to_string(&s.controller)?;
    let cfg = toml::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "scenario [controller]: {}",
            antisway_model::plain_toml_message(e.message())
        )
    })?;
    antisway_experiments::controllers::check_as_written(&text, &cfg)
        .map_err(|e| anyhow::anyhow!("scenario [controller]: {e}"))?;
    for n in antisway_experiments::controllers::unread_as_written(&text, &cfg) {
        eprintln!("note: scenario [controller]: {n}");
    }
    Ok((cfg, None))
}

/// Notes a `--set` of the sensor's rate filter when no controller of the run reads the rate
/// it filters (the PID family's default `pid.rate_source = "difference"` differences δ itself).
pub fn note_unread_sensor_rate(sets: &[String], controllers: &[&ControllerConfig]) {
    if controllers.iter().any(|c| c.reads_sensor_rate()) {
        return;
    }
    for set in sets {
        if super::sweep::SpecEdit::key_path(set) == ["sensor", "rate_filter_time"] {
            eprintln!(
                "note: --set {}: not used here (no controller of this run reads the sensor's dδ/dt: that takes pid.rate_source = \"measured\")",
                set.trim()
            );
        }
    }
}

/// Runs the crossing with the controller `cfg` describes (built for the model's robot,
/// limits and rate; a `fuzzy.file` is read relative to `base_dir`).
/// The run, and the PID gains the controller used at each control instant (`None` for a
/// law without PID gains; the last instant, which has no step, repeats the one before).
pub fn simulate(
    model: &Model,
    cfg: &ControllerConfig,
    base_dir: &Path,
) -> anyhow::Result<(RunResult, Vec<Option<PidGains>>)> {
    let ctl = antisway_experiments::controllers::build_controller(cfg, model, base_dir)?;
    let mut rec = GainRecorder::new(ctl);
    let r = antisway_sim::try_run(model, &mut rec, true)?;
    let mut gains = rec.gains;
    if let Some(&last) = gains.last() {
        gains.push(last);
    }
    Ok((r, gains))
}

pub fn apply_wind_override(s: &mut Scenario, wind: Option<&str>) -> anyhow::Result<()> {
    if let Some(w) = wind {
        s.wind.side = match w {
            "none" => WindSide::None,
            "tail" => WindSide::Tail,
            "head" => WindSide::Head,
            _ => bail!("--wind {w}: expected none, tail or head"),
        };
        if s.wind.side != WindSide::None && s.wind.force.is_none() && s.wind.speed.is_none() {
            s.wind.force = Some(10.0);
        }
    }
    Ok(())
}

/// DIR/run.csv and DIR/summary.json; with `gains` reported (a PID-family controller),
/// run.csv ends with the columns kp, ki, kd: the gains used at each instant.
pub fn write_run(
    dir: &Path,
    s: &Scenario,
    cfg: &ControllerConfig,
    r: &RunResult,
    gains: &[Option<PidGains>],
) -> anyhow::Result<()> {
    super::make_out_dir(dir)?;
    super::remove_earlier_comparison(dir)?;
    let mut w = csv::Writer::from_path(dir.join("run.csv"))?;
    let with_gains = gains.iter().any(Option::is_some);
    let mut header = vec![
        "time_s",
        "body_offset_m",
        "measured_offset_m",
        "swing_angle_rad",
        "forearm_pitch_rad",
        "rear_pitch_rad",
        "forearm_speed_command_rad_s",
        "wind_force_n",
        "friction_torque_nm",
        "contact",
    ];
    if with_gains {
        header.extend(["kp", "ki", "kd"]);
    }
    w.write_record(&header)?;
    for (k, x) in r.trace.as_deref().unwrap_or(&[]).iter().enumerate() {
        let mut row = vec![
            format!("{:.3}", x.time),
            format!("{:.9e}", x.body_offset),
            format!("{:.9e}", x.measured_offset),
            format!("{:.9e}", x.swing_angle),
            format!("{:.9e}", x.forearm_pitch),
            format!("{:.9e}", x.rear_pitch),
            format!("{:.9e}", x.forearm_speed_command),
            format!("{:.6e}", x.wind_force),
            format!("{:.6e}", x.friction_torque),
            contact_label(x.contact).to_string(),
        ];
        if with_gains {
            let g = gains.get(k).copied().flatten();
            row.extend(gain_cells(g.map(|g| (g.kp, g.ki, g.kd))));
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    let summary = serde_json::json!({
        "peak_offset_mm": r.summary.peak_offset_mm,
        "min_offset_mm": r.summary.min_offset_mm,
        "max_offset_mm": r.summary.max_offset_mm,
        "std_offset_mm": r.summary.std_offset_mm,
        "details": r.summary,
        "controller": cfg,
        "scenario": s,
    });
    write_summary(dir, &summary)
}

/// run.csv's kp, ki, kd cells: the gains in use, or empty for a law without PID gains.
fn gain_cells(gains: Option<(f64, f64, f64)>) -> [String; 3] {
    match gains {
        Some((kp, ki, kd)) => [kp, ki, kd].map(|v| format!("{v:.9e}")),
        None => Default::default(),
    }
}

/// run.csv's contact column: stick, or the slip direction.
fn contact_label(code: i8) -> &'static str {
    match code {
        0 => "stick",
        1 => "slip+",
        _ => "slip-",
    }
}

/// DIR/summary.json.
fn write_summary(dir: &Path, summary: &serde_json::Value) -> anyhow::Result<()> {
    let path = dir.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(summary)?)
        .with_context(|| format!("writing {}", path.display()))
}

/// δ (mm), θ1 and θ5 (°) against time, stacked: DIR/run.png and DIR/run.svg.
/// With `gains` that change along the run (a fuzzy PID's schedule), Kp and Kd panels too.
pub fn plot_run(
    dir: &Path,
    title: &str,
    r: &RunResult,
    gains: &[Option<PidGains>],
) -> anyhow::Result<()> {
    use antisway_plot::{Panel, Series, Stacked};
    let tr = r.trace.as_deref().unwrap_or(&[]);
    // Every 10th control instant is plenty for a 1000-pixel-wide figure.
    let pts = |f: &dyn Fn(&antisway_sim::Sample) -> f64| -> Vec<(f64, f64)> {
        tr.iter().step_by(10).map(|x| (x.time, f(x))).collect()
    };
    let fig = Stacked {
        x_log: false,
        title: title.to_string(),
        x_label: "time (s)".into(),
        panels: vec![
            Panel::new("body offset δ (mm)").with(Series::line("δ", pts(&|x| x.body_offset * 1e3))),
            Panel::new("forearm pitch θ1 (°)")
                .with(Series::line("θ1", pts(&|x| x.forearm_pitch.to_degrees()))),
            Panel::new("rear-arm pitch θ5 (°)")
                .with(Series::line("θ5", pts(&|x| x.rear_pitch.to_degrees()))),
        ],
        size: None,
    };
    let mut fig = fig;
    let first = gains.first().copied().flatten();
    if first.is_some() && gains.iter().any(|g| *g != first) {
        let series = |pick: fn(&PidGains) -> f64| -> Vec<(f64, f64)> {
            tr.iter()
                .zip(gains)
                .step_by(10)
                .filter_map(|(x, g)| g.as_ref().map(|g| (x.time, pick(g))))
                .collect()
        };
        fig.panels
            .push(Panel::new("Kp used (rad/s per mm)").with(Series::line("Kp", series(|g| g.kp))));
        fig.panels.push(
            Panel::new("Kd used (rad/s per mm/s)").with(Series::line("Kd", series(|g| g.kd))),
        );
    }
    antisway_plot::save(&fig.into(), dir.join("run"))?;
    Ok(())
}

/// run.csv and summary.json of a whole crossing (both phases, physical quantities).
pub fn write_crossing(
    dir: &Path,
    s: &Scenario,
    cfg: &ControllerConfig,
    r: &CrossingResult,
) -> anyhow::Result<()> {
    super::make_out_dir(dir)?;
    super::remove_earlier_comparison(dir)?;
    let mut w = csv::Writer::from_path(dir.join("run.csv"))?;
    let trace = r.trace.as_deref().unwrap_or(&[]);
    let with_gains = trace.iter().any(|x| x.gains.is_some());
    let mut header = vec![
        "time_s",
        "phase",
        "gripping_arm",
        "body_offset_m",
        "measured_offset_m",
        "swing_angle_rad",
        "forearm_pitch_rad",
        "rear_pitch_rad",
        "gripping_pitch_speed_command_rad_s",
        "wind_force_n",
        "friction_torque_nm",
        "contact",
    ];
    if with_gains {
        header.extend(["kp", "ki", "kd"]);
    }
    w.write_record(&header)?;
    for x in trace {
        let mut row = vec![
            format!("{:.3}", x.time),
            x.phase.to_string(),
            x.gripping_arm.name().to_string(),
            format!("{:.9e}", x.body_offset),
            format!("{:.9e}", x.measured_offset),
            format!("{:.9e}", x.swing_angle),
            format!("{:.9e}", x.forearm_pitch),
            format!("{:.9e}", x.rear_pitch),
            format!("{:.9e}", x.pitch_speed_command),
            format!("{:.6e}", x.wind_force),
            format!("{:.6e}", x.friction_torque),
            contact_label(x.contact).to_string(),
        ];
        if with_gains {
            row.extend(gain_cells(x.gains));
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    let sm = &r.summary;
    let summary = serde_json::json!({
        "peak_offset_mm": sm.whole.peak_offset_mm,
        "min_offset_mm": sm.whole.min_offset_mm,
        "max_offset_mm": sm.whole.max_offset_mm,
        "std_offset_mm": sm.whole.std_offset_mm,
        "details": sm.whole,
        "phases": {
            "rear_arm_crossing": sm.rear_phase,
            "forearm_crossing": sm.forearm_phase,
        },
        "switch": sm.switch,
        "notes": sm.notes,
        "controller": cfg,
        "scenario": s,
    });
    write_summary(dir, &summary)
}

/// δ (mm), θ1 and θ5 (°) of a whole crossing against time, one line per phase.
pub fn plot_crossing(dir: &Path, title: &str, r: &CrossingResult) -> anyhow::Result<()> {
    use antisway_plot::{Panel, Series, Stacked};
    let tr = r.trace.as_deref().unwrap_or(&[]);
    let pts = |phase: u8, f: &dyn Fn(&antisway_sim::CrossingSample) -> f64| -> Vec<(f64, f64)> {
        tr.iter()
            .filter(|x| x.phase == phase)
            .step_by(10)
            .map(|x| (x.time, f(x)))
            .collect()
    };
    let panel = |label: &str, sym: &str, f: &dyn Fn(&antisway_sim::CrossingSample) -> f64| {
        Panel::new(label)
            .with(Series::line(format!("{sym}, rear arm crosses"), pts(1, f)))
            .with(Series::line(format!("{sym}, forearm crosses"), pts(2, f)))
    };
    let fig = Stacked {
        x_log: false,
        title: title.to_string(),
        x_label: "time (s)".into(),
        panels: vec![
            panel("body offset δ (mm)", "δ", &|x| x.body_offset * 1e3),
            panel("forearm pitch θ1 (°)", "θ1", &|x| {
                x.forearm_pitch.to_degrees()
            }),
            panel("rear-arm pitch θ5 (°)", "θ5", &|x| {
                x.rear_pitch.to_degrees()
            }),
        ],
        size: None,
    };
    antisway_plot::save(&fig.into(), dir.join("run"))?;
    Ok(())
}

/// Notes on a run's plan: a trajectory that does not cover the run, or a run that ends
/// before the plan does. `model` is the run's, or for a whole crossing (`whole`) its rear
/// arm's phase.
pub fn note_plan(args: &Args, s: &Scenario, model: &Model, whole: bool) {
    let (run, ends) = if whole {
        (
            "the rear arm's phase",
            "the switch aligns θ5 to θ1 wherever it is",
        )
    } else {
        ("the run", "lengthen duration to see the whole crossing")
    };
    if args.trajectory.is_some() || s.plan.trajectory.is_some() {
        let (t0, t1) = model.rear_plan.time_span();
        if t0 > 0.0 || t1 < model.duration() {
            let of = if whole {
                "of the rear arm's phase "
            } else {
                "of "
            };
            println!(
                "note: the trajectory covers {t0} … {t1} s {of}0 … {:.3} s; θ5 is held at its first / last value outside",
                model.duration()
            );
        }
        // (Rows past the run's end were dropped without a word.)
        if t1 > model.duration() {
            println!(
                "note: the trajectory runs to {t1} s, past {run}'s end at {:.3} s: its rows after that are not run; lengthen duration to run them",
                model.duration()
            );
        }
    } else if s.plan.return_end > model.duration() {
        println!(
            "note: {run} (duration = {} s) ends before the rear-arm plan does (plan.return_end = {} s); {ends}",
            model.duration(),
            s.plan.return_end
        );
    }
}

/// `simulate` for a scenario with `[plan.forearm_crossing]`: both arms cross.
fn run_whole_crossing(
    args: &Args,
    s: &Scenario,
    cfg: &ControllerConfig,
    base: Option<&Path>,
    controller_dir: Option<&Path>,
    label: &str,
) -> anyhow::Result<()> {
    let crossing = build_crossing(s, base, args.trajectory.as_deref())
        .with_context(|| format!("in {label}"))?;
    let m1 = &crossing.rear_phase;
    note_plan(args, s, m1, true);
    let mut ctl = antisway_experiments::controllers::build_controller(
        cfg,
        m1,
        controller_dir.unwrap_or(Path::new(".")),
    )
    .with_context(|| format!("in {label}"))?;
    let r = run_crossing(&crossing, &mut ctl, true).with_context(|| format!("in {label}"))?;
    write_crossing(&args.out, s, cfg, &r)?;
    let name = if s.name.is_empty() {
        "scenario"
    } else {
        &s.name
    };
    plot_crossing(
        &args.out,
        &format!("{name} — controller {}", cfg.display_name()),
        &r,
    )?;
    let sm = &r.summary;
    for n in &sm.notes {
        println!("note: {n}");
    }
    println!(
        "{name}: controller {}, whole crossing peak |δ| {:.3} mm at {:.2} s (min {:.3}, max {:.3}, std {:.3} mm)",
        cfg.display_name(),
        sm.whole.peak_offset_mm,
        sm.whole.peak_time_s,
        sm.whole.min_offset_mm,
        sm.whole.max_offset_mm,
        sm.whole.std_offset_mm
    );
    for (what, p) in [
        ("rear arm crosses (forearm grips)", &sm.rear_phase),
        ("forearm crosses (rear arm grips)", &sm.forearm_phase),
    ] {
        println!(
            "  {what}: peak |δ| {:.3} mm at {:.2} s (min {:.3}, max {:.3} mm)",
            p.peak_offset_mm, p.peak_time_s, p.min_offset_mm, p.max_offset_mm
        );
    }
    let sw = &sm.switch;
    println!(
        "  switch at {:.2} s: δ {:.4} → {:.4} mm, θ5 aligned {:.3}° → θ1 = {:.3}°, swing rate dropped {:.2e} rad/s",
        sw.time,
        sw.body_offset_before * 1e3,
        sw.body_offset_after * 1e3,
        sw.rear_pitch_before.to_degrees(),
        sw.forearm_pitch.to_degrees(),
        sw.slip_rate_before
    );
    report_control(
        cfg.kind,
        sm.whole.controller_faults,
        sm.whole.samples,
        sm.whole.peak_gripping_pitch_speed,
        "the gripping arm's pitch joint",
    );
    report_end(
        sm.whole.max_swing_angle,
        &sm.whole.counters,
        "the gripping arms' hard stops (both phases)",
        &args.out,
    );
    Ok(())
}

/// The warnings and the files line that end a run's report; `stops` names the hard stops
/// that were counted.
fn report_end(max_swing_angle: f64, c: &antisway_sim::Counters, stops: &str, out: &Path) {
    // Beyond ~60° the box is nearly level with the line: a real robot would hit the line
    // or its stops first, so the numbers no longer describe a crossing.
    if max_swing_angle > 60f64.to_radians() {
        println!(
            "warning: the control box swung to |β| = {:.1}° (beyond 60°, box nearly level with the line); the swing model is not meant for this — check wind.force / wind.speed / wind.turbulence_intensity",
            max_swing_angle.to_degrees()
        );
    }
    if c.speed_saturations > 0 || c.angle_limit_hits > 0 {
        println!(
            "servo: speed command at or beyond the speed limit in {} control periods, {stops} hit {} times",
            c.speed_saturations, c.angle_limit_hits
        );
    }
    if c.unresolved_events > 0 {
        println!(
            "warning: {} plant steps had friction events beyond the event budget",
            c.unresolved_events
        );
    }
    println!(
        "wrote {0}/run.csv, {0}/summary.json, {0}/run.png, {0}/run.svg",
        out.display()
    );
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (mut s, label, base) = load_given_scenario(args.scenario.as_deref(), &args.set)?;
    apply_wind_override(&mut s, args.wind.as_deref())?;
    // An edit of a key this run does not read changed nothing: say so.
    let trajectory = args.trajectory.is_some() || s.plan.trajectory.is_some();
    for set in &args.set {
        let key = super::sweep::SpecEdit::key_path(set);
        if let Some(why) = s.unread_key(&key, trajectory) {
            eprintln!("note: --set {}: not used here ({why})", set.trim());
        }
    }
    if let Some(w) = &args.wind {
        // The run is no longer the named scenario: say so in stdout and summary.json.
        let base_name = if s.name.is_empty() {
            "scenario"
        } else {
            &s.name
        };
        s.name = format!("{base_name}, wind {w} (override)");
    }
    if args.controller.len() > 1 {
        return super::compare::run(&args, &s, base.as_deref(), &label);
    }
    let (cfg, controller_dir) = controller_config(&s, args.controller.first().map(String::as_str))
        .with_context(|| format!("in {label}"))?;
    // A controller file's own relative names start at its directory, a scenario's
    // [controller] ones at the scenario's.
    let controller_dir = controller_dir.or_else(|| base.clone());
    note_unread_sensor_rate(&args.set, &[&cfg]);
    if s.plan.forearm_crossing.is_some() {
        return run_whole_crossing(
            &args,
            &s,
            &cfg,
            base.as_deref(),
            controller_dir.as_deref(),
            &label,
        );
    }
    let model = build_model(&s, base.as_deref(), args.trajectory.as_deref())
        .with_context(|| format!("in {label}"))?;
    note_plan(&args, &s, &model, false);
    let (r, gains) = simulate(
        &model,
        &cfg,
        controller_dir.as_deref().unwrap_or(Path::new(".")),
    )
    .with_context(|| format!("in {label}"))?;
    write_run(&args.out, &s, &cfg, &r, &gains)?;
    let title = format!(
        "{} — controller {}",
        if s.name.is_empty() {
            "scenario"
        } else {
            &s.name
        },
        cfg.display_name()
    );
    plot_run(&args.out, &title, &r, &gains)?;
    let sm = &r.summary;
    println!(
        "{}: controller {}, peak |δ| {:.2} mm at {:.2} s (min {:.2}, max {:.2}, std {:.2} mm)",
        if s.name.is_empty() {
            "scenario"
        } else {
            &s.name
        },
        cfg.display_name(),
        sm.peak_offset_mm,
        sm.peak_time_s,
        sm.min_offset_mm,
        sm.max_offset_mm,
        sm.std_offset_mm
    );
    report_control(
        cfg.kind,
        sm.controller_faults,
        sm.samples,
        sm.peak_forearm_speed,
        "the forearm pitch joint (θ1)",
    );
    report_end(sm.max_swing_angle, &sm.counters, "θ1 hard stop", &args.out);
    Ok(())
}

/// Warnings when the controller did not control: control periods without a valid command
/// (a non-finite output or measurement halts the joint, and was counted only in
/// summary.json), or a controller whose output was zero throughout (a scale of 1e-320 turned
/// control off without a word).
pub fn report_control(
    kind: ControllerKind,
    faults: usize,
    samples: usize,
    peak_joint_speed: f64,
    joint: &str,
) {
    if let Some(w) = control_warning(kind, faults, samples, peak_joint_speed, joint) {
        println!("warning: {w}");
    }
}

fn control_warning(
    kind: ControllerKind,
    faults: usize,
    samples: usize,
    peak_joint_speed: f64,
    joint: &str,
) -> Option<String> {
    if kind == ControllerKind::None {
        None
    } else if faults > 0 {
        Some(format!(
            "the controller gave no valid command in {faults} of {samples} control periods (a non-finite output or measurement: the joint was halted there) — check its gains and scales"
        ))
    } else if peak_joint_speed == 0.0 {
        Some(format!(
            "the controller never moved {joint}: its command was zero throughout — check its gains and scales (e.g. pid.offset_scale, pid.speed_scale, adrc.input_gain)"
        ))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tmp_path::TmpPath;

    /// A run that was not controlled says so: faults first, then a joint that never moved;
    /// an uncontrolled run and a working one say nothing.
    #[test]
    fn a_run_the_controller_did_not_control_is_warned_of() {
        let w = |kind, faults, speed| control_warning(kind, faults, 41_051, speed, "θ1");
        assert!(w(ControllerKind::Pid, 34_045, 0.3)
            .unwrap()
            .contains("no valid command in 34045 of 41051 control periods"));
        assert!(w(ControllerKind::Adrc, 0, 0.0)
            .unwrap()
            .contains("never moved θ1"));
        assert_eq!(w(ControllerKind::None, 0, 0.0), None);
        assert_eq!(w(ControllerKind::Pid, 0, 0.02), None);
    }

    #[test]
    fn full_crossing_writes_both_phases_in_physical_columns() {
        let out = TmpPath::fresh("simulate", "full-crossing");
        let args = Args {
            scenario: Some("full-crossing".into()),
            controller: vec!["pid".into()],
            wind: None,
            trajectory: None,
            set: vec![],
            out: out.to_path_buf(),
        };
        run(args).unwrap();
        let csv = std::fs::read_to_string(out.join("run.csv")).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        assert!(
            header.starts_with("time_s,phase,gripping_arm,body_offset_m"),
            "{header}"
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 2 * 41050 + 2);
        assert!(rows[0].starts_with("0.000,1,forearm,"));
        assert!(rows.last().unwrap().starts_with("82.100,2,rear,"));
        // The PID's gains on every row of both phases.
        assert!(header.ends_with(",contact,kp,ki,kd"), "{header}");
        assert!(rows
            .iter()
            .all(|r| r.ends_with(",3.000000000e-1,7.200000000e-2,5.000000000e-4")));
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let whole = j["peak_offset_mm"].as_f64().unwrap();
        let p1 = j["phases"]["rear_arm_crossing"]["peak_offset_mm"]
            .as_f64()
            .unwrap();
        let p2 = j["phases"]["forearm_crossing"]["peak_offset_mm"]
            .as_f64()
            .unwrap();
        assert_eq!(whole, p1.max(p2));
        assert!(j["switch"]["forearm_pitch"].as_f64().unwrap() > 0.0);
        assert!(out.join("run.png").exists() && out.join("run.svg").exists());
    }

    #[test]
    fn a_bad_forearm_crossing_file_names_the_field() {
        let dir = TmpPath::dir("simulate", "bad-crossing");
        let text = builtin::scenario_text("full-crossing").unwrap().replace(
            "rise_end = 22.0\nreturn_end = 35.0\nduration",
            "rise_end = 2.0\nreturn_end = 35.0\nduration",
        );
        let file = dir.join("bad.toml");
        std::fs::write(&file, text).unwrap();
        let args = Args {
            scenario: Some(file.display().to_string()),
            controller: vec![],
            wind: None,
            trajectory: None,
            set: vec![],
            out: dir.join("out"),
        };
        let e = format!("{:#}", run(args).unwrap_err());
        assert!(
            e.contains("plan.forearm_crossing.rise_end") && e.contains("bad.toml"),
            "{e}"
        );
    }
}
