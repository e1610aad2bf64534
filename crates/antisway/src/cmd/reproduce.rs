//! `antisway reproduce`: the paper's simulated and prototype-like study, every controller,
//! beside the paper's numbers; writes CSV, summary.json, figures and report.md.
use std::path::{Path, PathBuf};
use std::time::Instant;

use antisway_experiments::reproduce::{CaseScenarios, EditedCase};
use antisway_experiments::{
    build_controller, builtin_controllers, report, reproduce, ReproduceOptions,
};
use anyhow::{bail, Context};

#[derive(clap::Args)]
pub struct Args {
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Controllers to compare instead of the built-in set (none, PID, fuzzy PID variants,
    /// feedforward fuzzy PID, ADRC): controller files (TOML), names of files shipped in
    /// controllers/ or kind names, as in `simulate --controller`. Include `none` for the
    /// reduction column.
    #[arg(long = "controller", value_name = "FILE|NAME")]
    pub controllers: Vec<String>,
    /// Skip the figures (faster).
    #[arg(long)]
    pub no_figures: bool,
    /// Write every N-th control sample to runs/*.csv (1 = all 1 kHz samples; 10 = 100 Hz).
    #[arg(long, default_value_t = 10, value_parser = super::count::<u32>(1, u32::MAX as u64))]
    pub csv_every: u32,
    /// Set a key of every case's scenario to a TOML value before the study (repeat the
    /// option for several), e.g. --set friction.static_torque=1.5, --set
    /// robot.payload_mass=2.0 or --set robot.file=my_robot.toml (files are found from the
    /// current directory). The paper's columns stay the paper's; the report says so.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Every case's built-in scenario with the `--set` edits, and the files they name read.
fn edited_scenarios(opts: &ReproduceOptions, sets: &[String]) -> anyhow::Result<CaseScenarios> {
    if sets.is_empty() {
        return Ok(CaseScenarios::default());
    }
    for set in sets {
        let key = super::sweep::SpecEdit::key_path(set);
        let key: Vec<&str> = key.iter().map(String::as_str).collect();
        // The study runs its own controllers (--controller), never a scenario's [controller];
        // a forearm crossing is not one of the paper's cases (they were edited in and ignored).
        if matches!(key.as_slice(), ["controller", ..]) {
            bail!(
                "--set {}: reproduce compares its controllers (--controller FILE|NAME, repeatable), not a scenario's [controller]; give the controller with --controller",
                set.trim()
            );
        }
        if matches!(key.as_slice(), ["plan", "forearm_crossing", ..]) {
            bail!(
                "--set {}: the paper's cases are the rear arm's crossing; run a whole crossing with `antisway simulate` or `antisway sweep`",
                set.trim()
            );
        }
    }
    let cases = opts
        .cases
        .iter()
        .map(|c| {
            let text = antisway_sim::builtin::scenario_text(c.scenario)
                .with_context(|| format!("no built-in scenario `{}`", c.scenario))?;
            let source = format!("built-in scenario {}", c.scenario);
            let scenario = super::simulate::edit_scenario_text(text, &source, sets)?;
            let (robot, trajectory, _) = super::simulate::read_inputs(&scenario, None, None)
                .with_context(|| format!("in {source} with --set"))?;
            let edited = EditedCase {
                scenario_name: c.scenario,
                scenario,
                robot,
                trajectory,
            };
            Ok(edited)
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let scenarios = CaseScenarios::edited(sets.to_vec(), cases);
    // Build each case now, so that an edit a case cannot use is named before the study.
    for c in &opts.cases {
        scenarios
            .model(c)
            .with_context(|| format!("in built-in scenario {} with --set", c.scenario))?;
    }
    Ok(scenarios)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut opts = ReproduceOptions::default();
    opts.scenarios = edited_scenarios(&opts, &args.set)?;
    if !args.controllers.is_empty() {
        // Each controller's own fuzzy file is found from its directory, whichever it is.
        opts.controllers = args
            .controllers
            .iter()
            .map(|e| {
                super::controller_ref::resolve(e, Path::new("."), "--controller")
                    .map(|n| n.into_config_with_files_resolved())
            })
            .collect::<anyhow::Result<_>>()?;
        opts.base_dir = PathBuf::from(".");
        // Build each once here so a bad value is reported with the entry that holds it.
        let model = opts.scenarios.model(&opts.cases[0])?;
        for (c, e) in opts.controllers.iter().zip(&args.controllers) {
            build_controller(c, &model, &opts.base_dir).with_context(|| format!("in {e}"))?;
        }
    } else {
        opts.controllers = builtin_controllers();
    }
    // Fail before the study, not after it, when the output cannot be written.
    super::make_out_dir(&args.out)?;
    let rep = reproduce(&opts)?;
    let elapsed = start.elapsed().as_secs_f64();
    if let Some(note) = report::edits_note(&rep) {
        println!("{note}\n");
    }
    print!("{}", report::table_text(&rep));
    println!();
    for c in report::claims(&rep) {
        let status = match c.status {
            report::ClaimStatus::Fails => "FAILS".to_string(),
            s => s.name().to_string(),
        };
        println!("[{status}] {}", c.claim);
        if !c.detail.is_empty() {
            println!("       {}", c.detail);
        }
        if !c.unchecked.is_empty() {
            println!("       not checked: {}", c.unchecked);
        }
    }
    let path = report::write_all(
        &rep,
        &args.out,
        &opts.base_dir,
        !args.no_figures,
        args.csv_every as usize,
        elapsed,
    )?;
    println!(
        "\n{} runs in {:.2} s; wrote {} (and summary.json, claims.json, runs/*.csv{}) in {:.2} s total",
        rep.runs.len(),
        elapsed,
        path.display(),
        if args.no_figures { "" } else { ", figures/" },
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
