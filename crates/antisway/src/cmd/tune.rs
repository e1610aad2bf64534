//! `antisway tune`: the paper's section 5.1 on the simulated plant — the Ziegler–Nichols
//! ultimate-gain experiment, or Nelder–Mead on peak |δ| over the paper's cases.
use std::path::{Path, PathBuf};

use antisway_control::config::{ControllerConfig, ControllerKind};
use antisway_experiments::build_controller;
use antisway_experiments::reproduce::case_model;
use antisway_experiments::tune::{
    design_for_margins, optimise, ultimate_gain, MarginDesignOptions, OptimiseOptions,
    UltimateGainOptions,
};
use anyhow::Context;

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Method {
    /// Raise Kp of a P-only loop until sustained oscillation: Ku, Tu and the ZN PID gains.
    UltimateGain,
    /// Nelder–Mead on log Kp, Ki, Kd minimising the largest peak |δ| over the paper's cases.
    Optimize,
    /// PID gains designed on the linearised loop: the fastest worst-case closed-loop decay
    /// with every loop's delay and modulus margins kept above --min-delay-margin-ms and
    /// --min-modulus-margin; then simulated on the paper's cases.
    Margins,
}

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, value_enum, default_value = "ultimate-gain")]
    pub method: Method,
    /// Scenario: for the ultimate-gain experiment a built-in name (default paper-calm); for
    /// --method margins the plant to design on, a built-in name or a scenario file (default
    /// paper-tail).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Controller to start the optimisation from (default: the paper's PID): a controller
    /// file, the name of a file shipped in controllers/ or a kind, as in `simulate --controller`.
    #[arg(long, value_name = "FILE|NAME")]
    pub controller: Option<String>,
    /// Nelder–Mead iterations (at least 1: even the initial simplex moves the gains); default
    /// 60 for --method optimize, 200 for --method margins.
    #[arg(long, value_parser = super::count::<u64>(1, super::TOML_MAX))]
    pub max_iters: Option<u64>,
    /// Write the tuned controller as TOML (accepted by `reproduce --controller` and `simulate`).
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// --method margins: the least delay margin every loop must keep (ms; default 20).
    #[arg(long, allow_hyphen_values = true)]
    pub min_delay_margin_ms: Option<f64>,
    /// --method margins: the least modulus margin min |1 + L| every loop must keep (0 … 1;
    /// default 0.5).
    #[arg(long, allow_hyphen_values = true)]
    pub min_modulus_margin: Option<f64>,
}

impl Args {
    /// Options the chosen method does not read are refused by name (they were dropped).
    fn check_for_method(&self) -> anyhow::Result<()> {
        let given = [
            ("--scenario", self.scenario.is_some()),
            ("--controller", self.controller.is_some()),
            ("--max-iters", self.max_iters.is_some()),
            ("--min-delay-margin-ms", self.min_delay_margin_ms.is_some()),
            ("--min-modulus-margin", self.min_modulus_margin.is_some()),
        ];
        let (method, reads): (&str, &[&str]) = match self.method {
            Method::UltimateGain => ("ultimate-gain", &["--scenario"]),
            Method::Optimize => ("optimize", &["--controller", "--max-iters"]),
            Method::Margins => (
                "margins",
                &[
                    "--scenario",
                    "--controller",
                    "--max-iters",
                    "--min-delay-margin-ms",
                    "--min-modulus-margin",
                ],
            ),
        };
        if let Some((name, _)) = given.iter().find(|(n, g)| *g && !reads.contains(n)) {
            anyhow::bail!(
                "{name}: --method {method} does not use it (it reads {}); drop it or pick the method that does",
                if reads.is_empty() { "no option".to_string() } else { reads.join(", ") }
            );
        }
        // Before any work: a --write that cannot be written is found now.
        if let Some(p) = &self.write {
            if p.is_dir() {
                anyhow::bail!(
                    "--write {}: is a directory; name the file to write",
                    p.display()
                );
            }
            if let Some(dir) = p
                .parent()
                .filter(|d| !d.as_os_str().is_empty() && !d.is_dir())
            {
                anyhow::bail!(
                    "--write {}: the directory {} does not exist",
                    p.display(),
                    dir.display()
                );
            }
        }
        Ok(())
    }
}

fn write_config(path: &PathBuf, header: &str, c: &ControllerConfig) -> anyhow::Result<()> {
    let body = toml::to_string(c).context("serialising the controller")?;
    std::fs::write(path, format!("{header}\n{body}"))
        .with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    args.check_for_method()?;
    let max_iters = args.max_iters.unwrap_or(match args.method {
        Method::Margins => 200,
        _ => 60,
    });
    let min_delay_margin_ms = args.min_delay_margin_ms.unwrap_or(20.0);
    let min_modulus_margin = args.min_modulus_margin.unwrap_or(0.5);
    match args.method {
        Method::UltimateGain => {
            let opts = UltimateGainOptions {
                scenario: args.scenario.clone().unwrap_or_else(|| "paper-calm".into()),
                ..Default::default()
            };
            let r = ultimate_gain(&opts)?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "ultimate gain on `{}` (P only, plan frozen, released from {:.3} rad):",
                    opts.scenario, opts.initial_tilt
                );
                println!("  Ku = {:.4} rad/s per mm, Tu = {:.4} s", r.ku, r.tu_s);
                println!(
                    "  Ziegler–Nichols PID: Kp = {:.4}, Ki = {:.4}, Kd = {:.6} (paper's tuned: 0.3, 0.072, 0.0005)",
                    r.kp, r.ki, r.kd
                );
            }
            if let Some(p) = &args.write {
                let mut c = ControllerConfig::of_kind(ControllerKind::Pid);
                c.label = Some("pid (Ziegler–Nichols)".into());
                c.pid.kp = r.kp;
                c.pid.ki = r.ki;
                c.pid.kd = r.kd;
                write_config(
                    p,
                    &format!(
                        "# antisway tune --method ultimate-gain --scenario {}: Ku = {:.6}, Tu = {:.6} s",
                        opts.scenario, r.ku, r.tu_s
                    ),
                    &c,
                )?;
            }
        }
        Method::Margins => {
            let mut opts = MarginDesignOptions {
                min_delay_margin_s: min_delay_margin_ms * 1e-3,
                min_modulus_margin,
                max_iters,
                ..Default::default()
            };
            if let Some(name) = &args.scenario {
                let (s, file) = super::simulate::load_scenario_file(Some(name))?;
                super::simulate::note_rear_phase_only(&s, "tune --method margins");
                let base = file
                    .as_ref()
                    .and_then(|p| p.parent().map(Path::to_path_buf));
                opts.plant = Some(
                    super::simulate::build_model(&s, base.as_deref(), None)
                        .with_context(|| format!("--scenario {name}"))?,
                );
                opts.scenario = name.clone();
            }
            if let Some(e) = &args.controller {
                opts.start = super::controller_ref::resolve(e, Path::new("."), "--controller")?
                    .into_config_with_files_resolved();
                opts.base_dir = PathBuf::from(".");
            }
            let r = design_for_margins(&opts).map_err(|e| {
                anyhow::anyhow!(
                    "--method margins (--min-delay-margin-ms, --min-modulus-margin): {e}"
                )
            })?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "margin design on `{}` linearised at t = {:?} s (slip and stick), {} evaluations:",
                    opts.scenario, r.times, r.evaluations
                );
                for (name, w) in [("start", &r.start), ("designed", &r.designed)] {
                    println!(
                        "  {name:<9} worst decay rate {:.3} /s, delay margin {:.1} ms, modulus margin {:.3}",
                        w.decay_rate,
                        w.delay_margin_s * 1e3,
                        w.modulus_margin
                    );
                }
                println!(
                    "  bounds: delay margin ≥ {min_delay_margin_ms} ms, modulus margin ≥ {min_modulus_margin}"
                );
                println!("  Kp = {:.5}, Ki = {:.5}, Kd = {:.6}", r.kp, r.ki, r.kd);
                println!("  simulated peak |δ| (mm), start → designed:");
                for (case, a, b) in &r.peaks {
                    println!("    {case:<22} {a:>9.4} → {b:>9.4}");
                }
            }
            if let Some(p) = &args.write {
                let mut c = r.config.clone();
                c.label = Some(format!("{} (margin design)", opts.start.display_name()));
                write_config(
                    p,
                    &format!(
                        "# antisway tune --method margins --min-delay-margin-ms {} --min-modulus-margin {}: worst decay rate {:.6} /s, delay margin {:.3} ms, modulus margin {:.4}",
                        min_delay_margin_ms,
                        min_modulus_margin,
                        r.designed.decay_rate,
                        r.designed.delay_margin_s * 1e3,
                        r.designed.modulus_margin
                    ),
                    &c,
                )?;
            }
        }
        Method::Optimize => {
            let mut opts = OptimiseOptions {
                max_iters,
                ..Default::default()
            };
            if let Some(e) = &args.controller {
                // Its fuzzy file, if any, by a path that holds wherever the tuned file goes.
                opts.start = super::controller_ref::resolve(e, Path::new("."), "--controller")?
                    .into_config_with_files_resolved();
                opts.base_dir = PathBuf::from(".");
                // Build it once here so a bad value or a missing .fis names this entry.
                let model = case_model(&opts.cases[0])?;
                build_controller(&opts.start, &model, &opts.base_dir)
                    .with_context(|| format!("in {e}"))?;
            }
            let r = optimise(&opts)?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "Nelder–Mead on `{}` over {} cases (each also with the servo lag doubled): worst peak |δ| {:.4} mm → {:.4} mm ({} evaluations)",
                    opts.start.display_name(),
                    opts.cases.len(),
                    r.start_cost_mm,
                    r.cost_mm,
                    r.evaluations
                );
                println!("  Kp = {:.5}, Ki = {:.5}, Kd = {:.6}", r.kp, r.ki, r.kd);
            }
            if let Some(p) = &args.write {
                let mut c = r.config.clone();
                c.label = Some(format!("{} (tuned)", opts.start.display_name()));
                write_config(
                    p,
                    &format!(
                        "# antisway tune --method optimize --max-iters {}: worst peak {:.6} mm → {:.6} mm",
                        max_iters, r.start_cost_mm, r.cost_mm
                    ),
                    &c,
                )?;
            }
        }
    }
    Ok(())
}
