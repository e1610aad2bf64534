//! `antisway optimize SPEC.toml [--out DIR] [--jobs N] [--seed S] [--train-samples N]
//! [--test-samples N] [--max-iterations N] [--controller FILE|NAME] [--set KEY=VALUE]…`:
//! tunes a controller's parameters over the spec's sampled scenarios (training set), reports
//! the result on a held-out set, and writes the tuned controller as a controller TOML file
//! (the format of `controllers/*.toml`) beside the spec that ran.

use std::path::PathBuf;

use antisway_control::ControllerConfig;
use antisway_sweep::optimize::{optimize, Outcome};
use antisway_sweep::sim_eval::SimController;
use antisway_sweep::tuning::{tuned_parameters, with_parameters};
use antisway_sweep::RunOptions;
use anyhow::{bail, Context};

use super::sweep::{controller_entry, SpecEdit};

#[derive(clap::Args)]
pub struct Args {
    /// A sweep spec with an `[optimize]` section (see docs/robustness.md).
    pub spec: PathBuf,
    /// Output directory (default: out/optimize-SPEC, SPEC the spec file's name): tuned_controller.toml, optimize.json.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = super::count::<usize>(1, super::sweep::MAX_JOBS as u64))]
    pub jobs: Option<usize>,
    /// No progress on stderr (a line at each new best and at least every tenth iteration).
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub overrides: Overrides,
}

/// What the command line puts in place of a spec's own settings.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct Overrides {
    /// Use this seed instead of the spec's `seed` (the training and the held-out scenarios
    /// both follow it).
    #[arg(long, value_parser = super::count::<u64>(0, super::TOML_MAX))]
    pub seed: Option<u64>,
    /// Tune on this many training scenarios instead of `optimize.train_samples`.
    #[arg(long, value_parser = super::count::<u64>(1, antisway_sweep::spec::MAX_SAMPLES))]
    pub train_samples: Option<u64>,
    /// Report on this many held-out scenarios instead of `optimize.test_samples`.
    #[arg(long, value_parser = super::count::<u64>(1, antisway_sweep::spec::MAX_SAMPLES))]
    pub test_samples: Option<u64>,
    /// At most this many Nelder–Mead iterations instead of `optimize.max_iterations`.
    #[arg(long, value_parser = super::count::<u64>(1, super::TOML_MAX))]
    pub max_iterations: Option<u64>,
    /// Tune this controller instead of `optimize.controller`: a controller file (relative
    /// to the current directory), a file shipped in controllers/ or a kind name.
    #[arg(long, value_name = "FILE|NAME")]
    pub controller: Option<String>,
    /// Set any key of the spec to a TOML value (repeatable), e.g.
    /// --set 'optimize.tune = ["pid.kp", "pid.kd"]'.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl Overrides {
    /// These settings as edits of the spec.
    pub fn edits(&self) -> anyhow::Result<Vec<SpecEdit>> {
        let mut edits = Vec::new();
        if let Some(seed) = self.seed {
            edits.push(SpecEdit::int(&["seed"], seed, "--seed")?);
        }
        let counts: [(&[&str], Option<u64>, &str); 3] = [
            (
                &["optimize", "train_samples"],
                self.train_samples,
                "--train-samples",
            ),
            (
                &["optimize", "test_samples"],
                self.test_samples,
                "--test-samples",
            ),
            (
                &["optimize", "max_iterations"],
                self.max_iterations,
                "--max-iterations",
            ),
        ];
        for (key, n, flag) in counts {
            if let Some(n) = n {
                edits.push(SpecEdit::int(key, n, flag)?);
            }
        }
        if let Some(c) = &self.controller {
            let entry = controller_entry(c, "--controller")?;
            edits.push(SpecEdit::new(
                &["optimize", "controller"],
                toml::Value::String(entry.clone()),
                format!("--controller {entry}"),
            ));
        }
        for s in &self.set {
            edits.push(SpecEdit::parse_set(s)?);
        }
        Ok(edits)
    }
}

fn tuned_file(
    config: &ControllerConfig,
    outcome: &Outcome,
    command: &str,
) -> anyhow::Result<String> {
    let mut text = String::new();
    text.push_str(&format!(
        "# Tuned by `{command}`: minimises the {} of peak |δ| over {} training scenarios\n",
        outcome.statistic.name(),
        outcome.train_samples
    ));
    text.push_str(&format!(
        "# (Nelder–Mead in log space, {} iterations, {} evaluations).\n",
        outcome.iterations, outcome.evaluations
    ));
    text.push_str(&format!(
        "# {} of peak |δ|: training {:.4} → {:.4} mm; held-out ({} scenarios) {:.4} → {:.4} mm.\n",
        outcome.statistic.name(),
        outcome.train_initial_mm,
        outcome.train_tuned_mm,
        outcome.test_samples,
        outcome.test_initial_mm,
        outcome.test_tuned_mm
    ));
    for ((n, a), b) in outcome
        .names
        .iter()
        .zip(&outcome.initial)
        .zip(&outcome.tuned)
    {
        text.push_str(&format!("# {n}: {a} → {b}\n"));
    }
    text.push_str(&toml::to_string(config)?);
    Ok(text)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    super::sweep::use_jobs(args.jobs)?;
    let edits = args.overrides.edits()?;
    // The sweep's own sample count and controllers are not what optimize runs (it draws
    // [optimize]'s training and held-out sets and tunes its controller): an edit of them was
    // accepted and changed nothing.
    if let Some(e) = edits.iter().find(|e| {
        matches!(
            e.key.first().map(String::as_str),
            Some("samples" | "controllers")
        )
    }) {
        bail!(
            "{}: optimize does not run the spec's `samples` or `controllers`; it draws \
             optimize.train_samples and optimize.test_samples and tunes optimize.controller \
             (--train-samples, --test-samples, --controller)",
            e.option
        );
    }
    let loaded = super::sweep::load_with(&args.spec, &edits, "antisway optimize")?;
    let settings = loaded.spec.optimize.clone().with_context(|| {
        format!(
            "{}: no [optimize] section; add one naming `controller`, `train_samples` and `test_samples`",
            args.spec.display()
        )
    })?;
    // A spec may serve both commands (its `samples` and `controllers` are required by the
    // format): say that this one does not run them.
    eprintln!(
        "note: {}: `samples` = {} and `controllers` are what `antisway sweep` of this spec runs; \
         optimize tunes optimize.controller on optimize.train_samples = {} and reports it on \
         optimize.test_samples = {}",
        args.spec.display(),
        loaded.spec.samples,
        settings.train_samples,
        settings.test_samples
    );
    let start = super::sweep::load_controller_as(
        &settings.controller,
        &loaded.base_dir,
        "`optimize.controller`",
    )?;
    // The names are checked before the schedule is tabulated (seconds), their start values
    // read after (the table does not change them).
    tuned_parameters(&start.config, &settings.tune).map_err(anyhow::Error::msg)?;
    // The spec's tabulated schedule serves every candidate (the tuned parameters scale the
    // schedule's inputs and outputs, not the table).
    let start = match loaded.spec.fuzzy_surface_grid {
        Some(grid) if start.config.kind.needs_schedule() => {
            let mut one = vec![(settings.controller.clone(), start)];
            super::sweep::compile_surfaces(&mut one, grid)?;
            one.pop().map(|(_, c)| c).context("the tuned controller")?
        }
        _ => start,
    };
    let (names, initial) =
        tuned_parameters(&start.config, &settings.tune).map_err(anyhow::Error::msg)?;
    let base = start.config.clone();
    // The delay-margin bound: each candidate's loops linearised on the base scenario first.
    let nominal = match settings.min_delay_margin_ms {
        Some(_) => Some(loaded.evaluator.base_model().map_err(anyhow::Error::msg)?),
        None => None,
    };
    let margin_of = |config: &antisway_control::ControllerConfig| -> Result<Option<f64>, String> {
        let Some(model) = nominal.as_ref() else {
            return Err("no base model: optimize.min_delay_margin_ms is not set".into());
        };
        let ctl = antisway_experiments::linear::linear_controller_with(
            config,
            model,
            start.engine.clone(),
            0.0,
            0.0,
        )
        .map_err(|e| e.to_string())?;
        antisway_experiments::linear::delay_margin(model, &ctl).map_err(|e| e.to_string())
    };
    let check = |config: &antisway_control::ControllerConfig| -> Result<(), String> {
        let Some(min) = settings.min_delay_margin_ms else {
            return Ok(());
        };
        match margin_of(config)? {
            Some(d) if d * 1e3 >= min => Ok(()),
            Some(d) => Err(format!(
                "delay margin {:.2} ms is below optimize.min_delay_margin_ms = {min}",
                d * 1e3
            )),
            None => Err("a loop is unstable (linear analysis)".into()),
        }
    };
    if let Some(min) = settings.min_delay_margin_ms {
        check(&base).map_err(|e| {
            anyhow::anyhow!(
                "optimize.min_delay_margin_ms = {min}: the initial controller fails it ({e}); start from a controller that meets it (`antisway analyze --controller …` shows its margins) or lower the bound"
            )
        })?;
    }
    let build = |x: &[f64]| -> Result<SimController, String> {
        let config = with_parameters(&base, &names, x)?;
        check(&config)?;
        Ok(SimController {
            config,
            ..start.clone()
        })
    };
    let options = RunOptions {
        jobs: args.jobs,
        progress: !args.quiet,
    };
    let stem = args
        .spec
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "spec".into());
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(format!("optimize-{stem}")));
    // Before the optimisation, so that an unusable --out does not waste it.
    antisway_sweep::run::make_out_dir(&out)?;
    let t0 = std::time::Instant::now();
    let outcome = optimize(
        &loaded.spec,
        &settings,
        &loaded.evaluator,
        &names,
        &initial,
        &build,
        options,
    )?;
    let wall = t0.elapsed().as_secs_f64();

    let mut tuned = with_parameters(&base, &names, &outcome.tuned).map_err(anyhow::Error::msg)?;
    tuned.label = Some(format!("tuned-{}", base.kind.name()));
    let mut command = format!("antisway optimize {}", args.spec.display());
    for e in &edits {
        command.push(' ');
        command.push_str(&e.option);
    }
    let file = out.join("tuned_controller.toml");
    std::fs::write(&file, tuned_file(&tuned, &outcome, &command)?)
        .with_context(|| format!("writing {}", file.display()))?;
    // The spec that ran, overrides and all: `antisway optimize DIR/spec.toml` repeats the run.
    let spec_file = out.join("spec.toml");
    std::fs::write(&spec_file, &loaded.text)
        .with_context(|| format!("writing {}", spec_file.display()))?;
    let report = out.join("optimize.json");
    std::fs::write(&report, serde_json::to_string_pretty(&outcome)? + "\n")
        .with_context(|| format!("writing {}", report.display()))?;

    let s = outcome.statistic.name();
    println!(
        "tuned {} ({} parameters) in {wall:.1} s: {} iterations, {} evaluations",
        base.display_name(),
        names.len(),
        outcome.iterations,
        outcome.evaluations
    );
    if outcome.failed_evaluations > 0 {
        eprintln!(
            "note: {} of the {} candidates could not run (an unstable or unbuildable controller, scored +∞)",
            outcome.failed_evaluations, outcome.evaluations
        );
    }
    if outcome.tuned == outcome.initial {
        eprintln!(
            "note: no candidate improved on the initial parameters, which are written unchanged{}",
            if outcome.failed_evaluations > 0 {
                format!(
                    "; a smaller optimize.initial_step (now {}) keeps the first candidates nearer to them",
                    settings.initial_step
                )
            } else {
                String::new()
            }
        );
    }
    println!("{:<28} {:>12} {:>12}", "parameter", "initial", "tuned");
    for ((n, a), b) in names.iter().zip(&outcome.initial).zip(&outcome.tuned) {
        println!("{n:<28} {a:>12.6} {b:>12.6}");
    }
    println!(
        "{s} of peak |δ|: training ({} scenarios) {:.4} → {:.4} mm; held-out ({} scenarios) {:.4} → {:.4} mm",
        outcome.train_samples,
        outcome.train_initial_mm,
        outcome.train_tuned_mm,
        outcome.test_samples,
        outcome.test_initial_mm,
        outcome.test_tuned_mm
    );
    println!(
        "held-out p99: {:.4} → {:.4} mm; limit-crossing rate {:.4} → {:.4}",
        outcome.test_initial.peak_offset_mm.p99,
        outcome.test_tuned.peak_offset_mm.p99,
        outcome.test_initial.limit_crossing_rate,
        outcome.test_tuned.limit_crossing_rate
    );
    if settings.min_delay_margin_ms.is_some() {
        let show = |c: &antisway_control::ControllerConfig| match margin_of(c) {
            Ok(Some(d)) => format!("{:.2} ms", d * 1e3),
            Ok(None) => "unstable".into(),
            Err(e) => e,
        };
        println!(
            "delay margin (smallest of the slip and stick loops, base scenario): {} → {}",
            show(&base),
            show(&tuned)
        );
    }
    println!(
        "wrote {}, {} and {}",
        file.display(),
        report.display(),
        spec_file.display()
    );
    Ok(())
}
