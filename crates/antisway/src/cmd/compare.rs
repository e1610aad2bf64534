//! `antisway simulate SCENARIO --controller A --controller B …`: the same crossing with each
//! controller → DIR/LABEL/{run.csv, summary.json, run.png, run.svg} per controller (as a
//! single `simulate` writes them), and side by side DIR/compare.csv, DIR/compare.json and
//! the figure DIR/compare.png|svg (δ, θ1 and the speed command of every controller).

use std::path::{Path, PathBuf};

use antisway_control::ControllerConfig;
use antisway_sim::{run_crossing, Counters, Scenario};
use anyhow::Context;
use serde::Serialize;

use super::simulate::{
    build_crossing, build_model, controller_config, note_plan, plot_crossing, plot_run, simulate,
    write_crossing, write_run, Args,
};

/// The figures of one crossing that `simulate`'s comparison and `scan` report (for a
/// two-phase scenario, the whole crossing's).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RunFigures {
    pub peak_offset_mm: f64,
    pub peak_time_s: f64,
    pub min_offset_mm: f64,
    pub max_offset_mm: f64,
    pub std_offset_mm: f64,
    pub final_offset_mm: f64,
    /// Largest |θ̇| of the gripping arm's pitch joint (rad/s) and |β| (°).
    pub peak_pitch_speed_rad_s: f64,
    pub max_swing_angle_deg: f64,
    pub controller_faults: usize,
    pub counters: Counters,
}

impl From<&antisway_sim::Summary> for RunFigures {
    fn from(s: &antisway_sim::Summary) -> Self {
        RunFigures {
            peak_offset_mm: s.peak_offset_mm,
            peak_time_s: s.peak_time_s,
            min_offset_mm: s.min_offset_mm,
            max_offset_mm: s.max_offset_mm,
            std_offset_mm: s.std_offset_mm,
            final_offset_mm: s.final_offset_mm,
            peak_pitch_speed_rad_s: s.peak_forearm_speed,
            max_swing_angle_deg: s.max_swing_angle.to_degrees(),
            controller_faults: s.controller_faults,
            counters: s.counters,
        }
    }
}

impl From<&antisway_sim::PhaseSummary> for RunFigures {
    fn from(s: &antisway_sim::PhaseSummary) -> Self {
        RunFigures {
            peak_offset_mm: s.peak_offset_mm,
            peak_time_s: s.peak_time_s,
            min_offset_mm: s.min_offset_mm,
            max_offset_mm: s.max_offset_mm,
            std_offset_mm: s.std_offset_mm,
            final_offset_mm: s.final_offset_mm,
            peak_pitch_speed_rad_s: s.peak_gripping_pitch_speed,
            max_swing_angle_deg: s.max_swing_angle.to_degrees(),
            controller_faults: s.controller_faults,
            counters: s.counters,
        }
    }
}

impl RunFigures {
    /// The CSV columns of [`RunFigures::cells`].
    pub const HEADER: [&'static str; 13] = [
        "peak_offset_mm",
        "peak_time_s",
        "min_offset_mm",
        "max_offset_mm",
        "std_offset_mm",
        "final_offset_mm",
        "peak_pitch_speed_rad_s",
        "max_swing_angle_deg",
        "controller_faults",
        "speed_saturations",
        "angle_limit_hits",
        "breakaways",
        "sticks",
    ];

    /// The figures as CSV cells (mm to 1 nm, s to 1 ms).
    pub fn cells(&self) -> Vec<String> {
        let c = &self.counters;
        vec![
            format!("{:.6}", self.peak_offset_mm),
            format!("{:.3}", self.peak_time_s),
            format!("{:.6}", self.min_offset_mm),
            format!("{:.6}", self.max_offset_mm),
            format!("{:.6}", self.std_offset_mm),
            format!("{:.6}", self.final_offset_mm),
            format!("{:.6}", self.peak_pitch_speed_rad_s),
            format!("{:.6}", self.max_swing_angle_deg),
            self.controller_faults.to_string(),
            c.speed_saturations.to_string(),
            c.angle_limit_hits.to_string(),
            c.breakaways.to_string(),
            c.sticks.to_string(),
        ]
    }
}

/// One controller's run on the compared crossing.
#[derive(Clone, Debug, Serialize)]
pub struct ComparedRun {
    /// Its directory under DIR and its name in the figure (the entry as given, made unique).
    pub label: String,
    /// The controller as its file or kind names it.
    pub controller: String,
    #[serde(flatten)]
    pub figures: RunFigures,
    /// (t (s), δ (m), θ1 (rad), speed command (rad/s)) at every control instant, for the figure.
    #[serde(skip)]
    trace: Vec<[f64; 4]>,
}

/// Directory names for the entries: the file stem or kind name, characters outside
/// `[A-Za-z0-9_.-]` replaced by `_`, and `-2`, `-3` … after a name already taken.
pub fn labels(entries: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(entries.len());
    for e in entries {
        let stem = Path::new(e)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| e.clone());
        let clean: String = stem
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "_.-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let clean = if clean.is_empty() {
            "controller".to_string()
        } else {
            clean
        };
        let mut name = clean.clone();
        let mut k = 2;
        while out.contains(&name) {
            name = format!("{clean}-{k}");
            k += 1;
        }
        out.push(name);
    }
    out
}

/// Runs the crossing of `s` with every `--controller` of `args`; `base` is the scenario's
/// directory, `label` names the scenario in errors.
pub fn run(args: &Args, s: &Scenario, base: Option<&Path>, label: &str) -> anyhow::Result<()> {
    let names = labels(&args.controller);
    let mut controllers: Vec<(ControllerConfig, PathBuf)> = Vec::new();
    for e in &args.controller {
        let (cfg, dir) = controller_config(s, Some(e)).with_context(|| format!("in {label}"))?;
        let dir = dir
            .or_else(|| base.map(Path::to_path_buf))
            .unwrap_or_else(|| PathBuf::from("."));
        controllers.push((cfg, dir));
    }
    let cfgs: Vec<&ControllerConfig> = controllers.iter().map(|(c, _)| c).collect();
    super::simulate::note_unread_sensor_rate(&args.set, &cfgs);
    let scenario_name = if s.name.is_empty() {
        "scenario"
    } else {
        &s.name
    };
    let runs = if s.plan.forearm_crossing.is_some() {
        let crossing = build_crossing(s, base, args.trajectory.as_deref())
            .with_context(|| format!("in {label}"))?;
        note_plan(args, s, &crossing.rear_phase, true);
        let each = |((cfg, dir), name): (&(ControllerConfig, PathBuf), &String)| {
            let mut ctl = antisway_experiments::controllers::build_controller(
                cfg,
                &crossing.rear_phase,
                dir,
            )?;
            let r = run_crossing(&crossing, &mut ctl, true)
                .with_context(|| format!("in {label}, controller {name}"))?;
            let out = args.out.join(name);
            write_crossing(&out, s, cfg, &r)?;
            let title = format!("{scenario_name} — controller {}", cfg.display_name());
            plot_crossing(&out, &title, &r)?;
            anyhow::Ok(ComparedRun {
                label: name.clone(),
                controller: cfg.display_name().to_string(),
                figures: RunFigures::from(&r.summary.whole),
                trace: r
                    .trace
                    .as_deref()
                    .unwrap_or(&[])
                    .iter()
                    .map(|x| {
                        [
                            x.time,
                            x.body_offset,
                            x.forearm_pitch,
                            x.pitch_speed_command,
                        ]
                    })
                    .collect(),
            })
        };
        in_parallel(&controllers, &names, each)?
    } else {
        let model = build_model(s, base, args.trajectory.as_deref())
            .with_context(|| format!("in {label}"))?;
        note_plan(args, s, &model, false);
        let each = |((cfg, dir), name): (&(ControllerConfig, PathBuf), &String)| {
            let (r, gains) = simulate(&model, cfg, dir)
                .with_context(|| format!("in {label}, controller {name}"))?;
            let out = args.out.join(name);
            write_run(&out, s, cfg, &r, &gains)?;
            let title = format!("{scenario_name} — controller {}", cfg.display_name());
            plot_run(&out, &title, &r, &gains)?;
            anyhow::Ok(ComparedRun {
                label: name.clone(),
                controller: cfg.display_name().to_string(),
                figures: RunFigures::from(&r.summary),
                trace: r
                    .trace
                    .as_deref()
                    .unwrap_or(&[])
                    .iter()
                    .map(|x| {
                        [
                            x.time,
                            x.body_offset,
                            x.forearm_pitch,
                            x.forearm_speed_command,
                        ]
                    })
                    .collect(),
            })
        };
        in_parallel(&controllers, &names, each)?
    };
    write_comparison(&args.out, s, &runs)?;
    plot_comparison(&args.out, scenario_name, &runs)?;
    print_comparison(scenario_name, &runs, &args.out);
    Ok(())
}

/// `each` of the controllers (with its directory name) on all cores; the runs in the
/// order given, and the error of the first one that failed in that order.
fn in_parallel<F>(
    controllers: &[(ControllerConfig, PathBuf)],
    names: &[String],
    each: F,
) -> anyhow::Result<Vec<ComparedRun>>
where
    F: Fn((&(ControllerConfig, PathBuf), &String)) -> anyhow::Result<ComparedRun> + Sync + Send,
{
    use rayon::prelude::*;
    let results: Vec<anyhow::Result<ComparedRun>> =
        controllers.par_iter().zip(names).map(each).collect();
    results.into_iter().collect()
}

/// DIR/compare.csv (one row per controller) and DIR/compare.json (the rows and the scenario).
fn write_comparison(dir: &Path, s: &Scenario, runs: &[ComparedRun]) -> anyhow::Result<()> {
    super::make_out_dir(dir)?;
    super::remove_earlier(dir, &super::RUN_FILES, "a single run's")?;
    let path = dir.join("compare.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let mut header = vec!["label", "controller"];
    header.extend(RunFigures::HEADER);
    w.write_record(&header)?;
    for r in runs {
        let mut row = vec![r.label.clone(), r.controller.clone()];
        row.extend(r.figures.cells());
        w.write_record(&row)?;
    }
    w.flush()?;
    let json = serde_json::json!({ "runs": runs, "scenario": s });
    let path = dir.join("compare.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", path.display()))
}

/// δ (mm), θ1 (°) and the speed command (rad/s) of every controller, stacked:
/// DIR/compare.png and DIR/compare.svg.
fn plot_comparison(dir: &Path, scenario_name: &str, runs: &[ComparedRun]) -> anyhow::Result<()> {
    use antisway_plot::{Panel, Series, Stacked};
    let panel = |y_label: &str, pick: &dyn Fn(&[f64; 4]) -> f64| {
        let mut p = Panel::new(y_label);
        for r in runs {
            // Every 10th control instant is plenty for a 1000-pixel-wide figure.
            let pts = r
                .trace
                .iter()
                .step_by(10)
                .map(|x| (x[0], pick(x)))
                .collect();
            p = p.with(Series::line(r.label.clone(), pts));
        }
        p
    };
    let fig = Stacked {
        x_log: false,
        title: format!("{scenario_name} — controllers compared"),
        x_label: "time (s)".into(),
        panels: vec![
            panel("body offset δ (mm)", &|x| x[1] * 1e3),
            panel("forearm pitch θ1 (°)", &|x| x[2].to_degrees()),
            panel("pitch speed command ω (rad/s)", &|x| x[3]),
        ],
        size: None,
    };
    antisway_plot::save(&fig.into(), dir.join("compare"))?;
    Ok(())
}

fn print_comparison(scenario_name: &str, runs: &[ComparedRun], out: &Path) {
    println!(
        "{scenario_name}: {} controllers on the same crossing",
        runs.len()
    );
    let width = runs
        .iter()
        .map(|r| r.label.len())
        .max()
        .unwrap_or(0)
        .max(10);
    println!(
        "  {:<width$}  {:>10}  {:>8}  {:>9}  {:>9}  {:>9}  {:>11}  {:>10}",
        "controller", "peak |δ|", "at (s)", "min δ", "max δ", "std δ", "peak |ω|", "breakaways"
    );
    println!(
        "  {:<width$}  {:>10}  {:>8}  {:>9}  {:>9}  {:>9}  {:>11}  {:>10}",
        "", "(mm)", "", "(mm)", "(mm)", "(mm)", "(rad/s)", ""
    );
    for r in runs {
        let f = &r.figures;
        println!(
            "  {:<width$}  {:>10.3}  {:>8.2}  {:>9.3}  {:>9.3}  {:>9.3}  {:>11.4}  {:>10}",
            r.label,
            f.peak_offset_mm,
            f.peak_time_s,
            f.min_offset_mm,
            f.max_offset_mm,
            f.std_offset_mm,
            f.peak_pitch_speed_rad_s,
            f.counters.breakaways
        );
        if f.controller_faults > 0 {
            println!(
                "  {:<width$}  controller faults: {} steps",
                "", f.controller_faults
            );
        }
    }
    println!(
        "wrote {0}/compare.csv, {0}/compare.json, {0}/compare.png, {0}/compare.svg and each controller's run in {0}/LABEL/",
        out.display()
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_stems_made_unique_and_safe() {
        let e: Vec<String> = [
            "pid",
            "controllers/paper_pid.toml",
            "pid",
            "my ctl.toml",
            "pid",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        assert_eq!(labels(&e), ["pid", "paper_pid", "pid-2", "my_ctl", "pid-3"]);
    }
}
