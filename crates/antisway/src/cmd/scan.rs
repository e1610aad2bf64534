//! `antisway scan [SCENARIO] --param KEY=VALUES [--param KEY2=VALUES] --controller C…
//! [--set KEY=VALUE]… [--out DIR]`: one scenario key (or two, on their grid) stepped through
//! values, the crossing simulated at each with every controller → DIR/scan.csv, DIR/scan.json
//! and figures: for one key DIR/scan.png|svg (peak and std of δ against the value, one line per
//! controller), for two a map of peak |δ| over the grid per controller (DIR/scan_LABEL.png|svg).
//! The deterministic companion of `antisway sweep`: how a design's peak moves with one or two
//! parameters, every other one held.

use std::path::{Path, PathBuf};

use antisway_control::ControllerConfig;
use antisway_sim::{run_crossing, try_run};
use anyhow::Context;
use rayon::prelude::*;
use serde::Serialize;

use super::compare::RunFigures;
use super::simulate::{
    build_crossing, build_model, controller_config, load_given_scenario, load_scenario_file_with,
};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario TOML file or built-in scenario name (default paper-calm).
    pub scenario: Option<String>,
    /// The key to step and its values: `KEY=START:STOP:STEP` (numbers, both ends included) or
    /// `KEY=V1,V2,…` (TOML values), e.g. `friction.static_torque=1.0:2.0:0.25`,
    /// `sensor.latency=0,0.005,0.01,0.02` or `wind.side="none","tail","head"`.
    /// Give it twice for a grid of two keys (the first one's values vary slowest).
    #[arg(long, value_name = "KEY=VALUES", required = true)]
    pub param: Vec<String>,
    /// A controller to run at every value (file, shipped name or kind; repeat for several).
    /// Default: the scenario's own `[controller]`, edited like the rest of it (so
    /// `--set 'controller.kind="pid"' --param controller.pid.kp=0.1:0.6:0.1` scans a gain).
    #[arg(long, value_name = "FILE|NAME")]
    pub controller: Vec<String>,
    /// Set any other key of the scenario first (repeatable), as `antisway simulate --set`.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/scan")]
    pub out: PathBuf,
    /// No progress on stderr (a bar on a terminal, otherwise a line at each tenth of the values).
    #[arg(long)]
    pub quiet: bool,
}

/// Most values a scan steps through (each one a crossing per controller).
pub const MAX_SCAN_VALUES: usize = 10_000;

/// The key and its values (as TOML text for `--set`, and as numbers for the figure when
/// they are numbers).
fn parse_param(arg: &str) -> anyhow::Result<(String, Vec<String>)> {
    let fail = |why: &str| {
        anyhow::anyhow!(
            "--param {arg}: {why}; write KEY=START:STOP:STEP or KEY=V1,V2,…, e.g. --param sensor.latency=0:0.03:0.005"
        )
    };
    let (key, values) = arg.split_once('=').ok_or_else(|| fail("no `=`"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(fail("no key before `=`"));
    }
    let values = values.trim();
    let parts: Vec<&str> = values.split(':').map(str::trim).collect();
    if parts.len() == 3 {
        let num = |s: &str, what: &str| -> anyhow::Result<f64> {
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| fail(&format!("{what} `{s}` is not a finite number")))
        };
        let (a, b, h) = (
            num(parts[0], "START")?,
            num(parts[1], "STOP")?,
            num(parts[2], "STEP")?,
        );
        if h <= 0.0 {
            return Err(fail("STEP must be > 0"));
        }
        if b < a {
            return Err(fail("STOP must be ≥ START"));
        }
        let n = ((b - a) / h + 1e-9).floor() + 1.0;
        if n > MAX_SCAN_VALUES as f64 {
            return Err(fail(&format!(
                "{n} values; a scan takes at most {MAX_SCAN_VALUES}"
            )));
        }
        let last = a + (n - 1.0) * h;
        if (b - last).abs() > 1e-9 * h {
            eprintln!(
                "note: --param {arg}: STOP − START is not a whole number of steps, so the last \
                 value is {last} (STOP {b} is left out)"
            );
        }
        // Each value from its index (no accumulated rounding), written with as many decimals
        // as the range was (0:0.3:0.1 gives 0.3, not 0.30000000000000004); a range written in
        // e-notation to 12 significant digits (1e-13:5e-13:1e-13 was rounded to 12 decimals,
        // all zeros).
        let scientific = parts.iter().any(|p| p.contains(['e', 'E']));
        // A range of whole numbers stays whole (`seed=0:2:1` wrote 0.0, which an integer key
        // refuses); a float key reads a whole number as well.
        let whole = !scientific && !parts.iter().any(|p| p.contains('.'));
        let decimals = parts
            .iter()
            .map(|p| p.split_once('.').map_or(0, |(_, f)| f.len()))
            .max()
            .unwrap_or(0)
            .max(usize::from(!whole));
        let vals = (0..n as usize)
            .map(|i| {
                let v = a + i as f64 * h;
                if scientific {
                    significant(v)
                } else {
                    format!("{v:.decimals$}")
                }
            })
            .collect();
        return Ok((key.to_string(), vals));
    }
    // A range is three numbers; `1:2` would reach TOML as a time of day.
    if parts.len() > 1 && !values.contains(['"', '\'']) {
        return Err(fail(&format!(
            "a range is START:STOP:STEP, three numbers; `{values}` has {}",
            parts.len()
        )));
    }
    let vals: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
    if vals.iter().all(|v| v.is_empty()) {
        return Err(fail("no values after `=`"));
    }
    if vals.iter().any(|v| v.is_empty()) {
        return Err(fail("an empty value between commas"));
    }
    if vals.len() > MAX_SCAN_VALUES {
        return Err(fail(&format!(
            "a scan takes at most {MAX_SCAN_VALUES} values"
        )));
    }
    Ok((key.to_string(), vals))
}

/// `v` to 12 significant digits in e-notation, trailing zeros dropped (3e-13, 1.5e2): TOML
/// reads it back as the number meant, without the last bits of the range's arithmetic.
fn significant(v: f64) -> String {
    let s = format!("{v:.11e}");
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
        }
        _ => s,
    }
}

/// One crossing of the scan.
#[derive(Clone, Debug, Serialize)]
pub struct ScanRow {
    /// The keys' values as written into the scenario (TOML), and as numbers where they are.
    pub values: Vec<String>,
    pub value_numbers: Vec<Option<f64>>,
    pub controller: String,
    #[serde(flatten)]
    pub figures: RunFigures,
}

/// The grid of a scan: every combination of the keys' values, the first key slowest.
fn grid(params: &[(String, Vec<String>)]) -> Vec<Vec<String>> {
    let mut points: Vec<Vec<String>> = vec![vec![]];
    for (_, values) in params {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(v.clone());
                    q
                })
            })
            .collect();
    }
    points
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.param.len() > 2 {
        anyhow::bail!(
            "--param given {} times: a scan steps one key, or two on a grid",
            args.param.len()
        );
    }
    let params = args
        .param
        .iter()
        .map(|p| parse_param(p))
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Keys compared as `--set` reads them (`"friction".static_torque` is friction.static_torque).
    let key_path = |k: &str| super::sweep::SpecEdit::key_path(&format!("{k}=0"));
    if params.len() == 2 && key_path(&params[0].0) == key_path(&params[1].0) {
        anyhow::bail!(
            "--param names `{}` twice: give two different keys",
            params[0].0
        );
    }
    // Counted before the grid is made (10 000 × 10 000 points exhausted the memory first).
    let count = params.iter().map(|(_, v)| v.len()).product::<usize>();
    if count > MAX_SCAN_VALUES {
        anyhow::bail!("--param: {count} grid points; a scan takes at most {MAX_SCAN_VALUES}");
    }
    let points = grid(&params);
    // The scenario's [controller] is what `--param controller.…` edits: with --controller
    // it does not run, and the edit would change nothing.
    if !args.controller.is_empty() {
        if let Some((k, _)) = params
            .iter()
            .find(|(k, _)| key_path(k).first().map(String::as_str) == Some("controller"))
        {
            anyhow::bail!(
                "--param {k}: edits the scenario's [controller], which --controller replaces: \
                 drop --controller to scan the scenario's own controller"
            );
        }
    }
    if let Some((k, _)) = params
        .iter()
        .find(|(k, _)| key_path(k).first().map(String::as_str) == Some("calibration"))
    {
        anyhow::bail!(
            "--param {k}: [calibration] is calibrate's record of its fit, which no run reads; \
             scan the fitted fields themselves (e.g. swing.damping)"
        );
    }
    // Before the runs: an unwritable --out is found now, not after them.
    super::make_out_dir(&args.out)?;
    let keys: Vec<&str> = params.iter().map(|(k, _)| k.as_str()).collect();
    // The scenario as given (with --set) first: its own errors come before the scan's.
    let (s0, label, base) = load_given_scenario(args.scenario.as_deref(), &args.set)?;
    let entries: Vec<Option<&str>> = if args.controller.is_empty() {
        vec![None]
    } else {
        args.controller.iter().map(|c| Some(c.as_str())).collect()
    };
    // Named as `simulate` names compared runs: the kind or the file's stem, made unique.
    let labels = super::compare::labels(&args.controller);
    let mut controllers: Vec<(String, ControllerConfig, PathBuf)> = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let (cfg, dir) = controller_config(&s0, *e).with_context(|| format!("in {label}"))?;
        let dir = dir
            .or_else(|| base.clone())
            .unwrap_or_else(|| PathBuf::from("."));
        let name = labels
            .get(i)
            .cloned()
            .unwrap_or_else(|| cfg.display_name().to_string());
        controllers.push((name, cfg, dir));
    }
    // The values in parallel (rayon, all cores), the rows in the values' order; the first
    // failing value's error, in that order, is the one reported.
    let at_value = |point: &Vec<String>| -> anyhow::Result<Vec<ScanRow>> {
        let mut rows = Vec::with_capacity(controllers.len());
        let mut sets = args.set.clone();
        let here: Vec<String> = keys
            .iter()
            .zip(point)
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        sets.extend(here.iter().cloned());
        let (s, _) = load_scenario_file_with(args.scenario.as_deref(), &sets)
            .with_context(|| format!("--param {}", here.join(", ")))?;
        let at = || format!("in {label}, {}", here.join(", "));
        let numbers: Vec<Option<f64>> = point.iter().map(|v| v.parse::<f64>().ok()).collect();
        // Without --controller the scenario's own [controller] runs, as edited at this value:
        // `--param controller.pid.kp=…` scans a gain.
        let own;
        let here: &[(String, ControllerConfig, PathBuf)] = if args.controller.is_empty() {
            let (cfg, dir) = controller_config(&s, None).with_context(at)?;
            let dir = dir
                .or_else(|| base.clone())
                .unwrap_or_else(|| PathBuf::from("."));
            own = [(controllers[0].0.clone(), cfg, dir)];
            &own
        } else {
            &controllers
        };
        for (name, cfg, dir) in here {
            let figures = if s.plan.forearm_crossing.is_some() {
                let crossing = build_crossing(&s, base.as_deref(), None).with_context(at)?;
                let mut ctl = antisway_experiments::controllers::build_controller(
                    cfg,
                    &crossing.rear_phase,
                    dir,
                )?;
                let r = run_crossing(&crossing, &mut ctl, false).with_context(at)?;
                RunFigures::from(&r.summary.whole)
            } else {
                let model = build_model(&s, base.as_deref(), None).with_context(at)?;
                let mut ctl =
                    antisway_experiments::controllers::build_controller(cfg, &model, dir)?;
                RunFigures::from(
                    &try_run(&model, ctl.as_mut(), false)
                        .with_context(at)?
                        .summary,
                )
            };
            rows.push(ScanRow {
                values: point.clone(),
                value_numbers: numbers.clone(),
                controller: name.clone(),
                figures,
            });
        }
        Ok(rows)
    };
    let bar = antisway_sweep::run::Progress::new("scan", points.len(), !args.quiet, "values");
    let per_value: Vec<anyhow::Result<Vec<ScanRow>>> = points
        .par_iter()
        .map(|point| {
            let rows = at_value(point);
            bar.inc();
            rows
        })
        .collect();
    bar.finish();
    let mut rows = Vec::with_capacity(points.len() * controllers.len());
    for r in per_value {
        rows.extend(r?);
    }
    write_scan(&args.out, &keys, &s0, &rows)?;
    let names: Vec<&str> = controllers.iter().map(|(n, _, _)| n.as_str()).collect();
    if params.len() == 1 {
        plot_scan(&args.out, keys[0], &s0.name, &names, &rows)?;
        print_scan(keys[0], &names, &params[0].1, &rows, &args.out);
    } else {
        plot_maps(&args.out, &params, &s0.name, &names, &rows)?;
        print_maps(&params, &names, &rows, &args.out);
    }
    Ok(())
}

fn write_scan(
    dir: &Path,
    keys: &[&str],
    s: &antisway_sim::Scenario,
    rows: &[ScanRow],
) -> anyhow::Result<()> {
    super::make_out_dir(dir)?;
    let path = dir.join("scan.csv");
    let mut w =
        csv::Writer::from_path(&path).with_context(|| format!("writing {}", path.display()))?;
    let mut header = keys.to_vec();
    header.push("controller");
    header.extend(RunFigures::HEADER);
    w.write_record(&header)?;
    for r in rows {
        let mut row = r.values.clone();
        row.push(r.controller.clone());
        row.extend(r.figures.cells());
        w.write_record(&row)?;
    }
    w.flush()?;
    let json = serde_json::json!({ "params": keys, "rows": rows, "scenario": s });
    let path = dir.join("scan.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", path.display()))
}

/// Peak and std of δ against the value, one line per controller (numeric values only; a
/// scan of words is plotted against their index).
fn plot_scan(
    dir: &Path,
    key: &str,
    scenario: &str,
    names: &[&str],
    rows: &[ScanRow],
) -> anyhow::Result<()> {
    use antisway_plot::{Panel, Series, Stacked};
    let numeric = rows.iter().all(|r| r.value_numbers[0].is_some());
    let mut values: Vec<&str> = Vec::new();
    for r in rows {
        if !values.contains(&r.values[0].as_str()) {
            values.push(&r.values[0]);
        }
    }
    let x = |r: &ScanRow| {
        if numeric {
            r.value_numbers[0].unwrap_or(f64::NAN)
        } else {
            values.iter().position(|v| *v == r.values[0]).unwrap_or(0) as f64
        }
    };
    let panel = |y: &str, pick: fn(&ScanRow) -> f64| {
        let mut p = Panel::new(y);
        for n in names {
            let pts = rows
                .iter()
                .filter(|r| r.controller == *n)
                .map(|r| (x(r), pick(r)))
                .collect();
            p = p.with(Series::line(n.to_string(), pts));
        }
        p
    };
    let x_label = if numeric {
        format!("{key} (the scenario file's units: SI)")
    } else {
        format!("{key} ({})", values.join(", "))
    };
    let fig = Stacked {
        x_log: false,
        title: format!(
            "{} — peak and std of δ against {key}",
            if scenario.is_empty() {
                "scenario"
            } else {
                scenario
            }
        ),
        x_label,
        panels: vec![
            panel("peak |δ| (mm)", |r| r.figures.peak_offset_mm),
            panel("std δ (mm)", |r| r.figures.std_offset_mm),
        ],
        size: None,
    };
    antisway_plot::save(&fig.into(), dir.join("scan"))?;
    Ok(())
}

fn print_scan(key: &str, names: &[&str], values: &[String], rows: &[ScanRow], out: &Path) {
    println!(
        "peak |δ| (mm) against {key}, {} values × {} controllers:",
        values.len(),
        names.len()
    );
    let w0 = values
        .iter()
        .map(|v| v.len())
        .max()
        .unwrap_or(0)
        .max(key.len());
    let widths: Vec<usize> = names.iter().map(|n| n.len().max(10)).collect();
    let mut head = format!("  {key:<w0$}");
    for (n, w) in names.iter().zip(&widths) {
        head.push_str(&format!("  {n:>w$}"));
    }
    println!("{head}");
    for v in values {
        let mut line = format!("  {v:<w0$}");
        for (n, w) in names.iter().zip(&widths) {
            match rows
                .iter()
                .find(|r| &r.values[0] == v && r.controller == *n)
            {
                Some(r) => line.push_str(&format!("  {:>w$.3}", r.figures.peak_offset_mm)),
                None => line.push_str(&format!("  {:>w$}", "—")),
            }
        }
        println!("{line}");
    }
    println!(
        "wrote {0}/scan.csv, {0}/scan.json, {0}/scan.png, {0}/scan.svg",
        out.display()
    );
}

/// The grid axis of a key: its values as numbers, or their indices for words (and the label
/// that says which word is which).
fn axis(key: &str, values: &[String]) -> (Vec<f64>, String) {
    let numbers: Option<Vec<f64>> = values.iter().map(|v| v.parse::<f64>().ok()).collect();
    match numbers {
        Some(n) if n.windows(2).all(|w| w[0] < w[1]) => {
            (n, format!("{key} (the scenario file's units: SI)"))
        }
        _ => (
            (0..values.len()).map(|i| i as f64).collect(),
            format!("{key} ({})", values.join(", ")),
        ),
    }
}

/// For a two-key scan: peak |δ| over the grid, one map per controller (DIR/scan_LABEL.png|svg).
fn plot_maps(
    dir: &Path,
    params: &[(String, Vec<String>)],
    scenario: &str,
    names: &[&str],
    rows: &[ScanRow],
) -> anyhow::Result<()> {
    let (x, x_label) = axis(&params[0].0, &params[0].1);
    let (y, y_label) = axis(&params[1].0, &params[1].1);
    let mut files = super::FileNames::default();
    for n in names {
        let z: Vec<Vec<f64>> = params[1]
            .1
            .iter()
            .map(|b| {
                params[0]
                    .1
                    .iter()
                    .map(|a| {
                        rows.iter()
                            .find(|r| r.controller == *n && r.values[0] == *a && r.values[1] == *b)
                            .map_or(f64::NAN, |r| r.figures.peak_offset_mm)
                    })
                    .collect()
            })
            .collect();
        let fig = antisway_plot::Surface {
            title: format!(
                "{} — peak |δ| (mm), controller {n}",
                if scenario.is_empty() {
                    "scenario"
                } else {
                    scenario
                }
            ),
            x_label: x_label.clone(),
            y_label: y_label.clone(),
            z_label: "peak |δ| (mm)".into(),
            x: x.clone(),
            y: y.clone(),
            z,
            overlay: vec![],
            size: None,
        };
        let file = files.name("scan_", n, "controller");
        antisway_plot::save(&fig.into(), dir.join(file))?;
    }
    Ok(())
}

/// For a two-key scan: per controller, peak |δ| (mm) with the first key down, the second across.
fn print_maps(params: &[(String, Vec<String>)], names: &[&str], rows: &[ScanRow], out: &Path) {
    let ((k1, v1), (k2, v2)) = (&params[0], &params[1]);
    println!(
        "peak |δ| (mm) over {k1} × {k2}, {} × {} values × {} controllers:",
        v1.len(),
        v2.len(),
        names.len()
    );
    let w0 = v1.iter().map(|v| v.len()).max().unwrap_or(0).max(k1.len());
    let w: Vec<usize> = v2.iter().map(|v| v.len().max(9)).collect();
    for n in names {
        println!("  {n}: {k1} down, {k2} across");
        let mut head = format!("    {:<w0$}", "");
        for (v, w) in v2.iter().zip(&w) {
            head.push_str(&format!("  {v:>w$}"));
        }
        println!("{head}");
        for a in v1 {
            let mut line = format!("    {a:<w0$}");
            for (b, w) in v2.iter().zip(&w) {
                match rows
                    .iter()
                    .find(|r| r.controller == *n && &r.values[0] == a && &r.values[1] == b)
                {
                    Some(r) => line.push_str(&format!("  {:>w$.3}", r.figures.peak_offset_mm)),
                    None => line.push_str(&format!("  {:>w$}", "—")),
                }
            }
            println!("{line}");
        }
    }
    println!(
        "wrote {0}/scan.csv, {0}/scan.json and {0}/scan_LABEL.png|svg (one map per controller)",
        out.display()
    );
}

/// A scan needs at least one value; the parser is checked here (the CLI tests run the rest).
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_lists_parse_and_bad_ones_are_named() {
        let (k, v) = parse_param("friction.static_torque=0.5:2.0:0.25").unwrap();
        assert_eq!(k, "friction.static_torque");
        assert_eq!(v, ["0.50", "0.75", "1.00", "1.25", "1.50", "1.75", "2.00"]);
        // Written with the range's decimals, both ends included.
        let (_, v) = parse_param("x=0:0.3:0.1").unwrap();
        assert_eq!(v, ["0.0", "0.1", "0.2", "0.3"]);
        let (_, v) = parse_param("x=1:3:1").unwrap();
        assert_eq!(v, ["1", "2", "3"]);
        let (_, v) = parse_param("x=1.0:3:1").unwrap();
        assert_eq!(v, ["1.0", "2.0", "3.0"]);
        let (_, v) = parse_param("wind.side=\"none\", \"tail\"").unwrap();
        assert_eq!(v, ["\"none\"", "\"tail\""]);
        let g = grid(&[
            ("a".into(), vec!["1".into(), "2".into()]),
            ("b".into(), vec!["x".into(), "y".into(), "z".into()]),
        ]);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], ["1", "x"]);
        assert_eq!(g[2], ["1", "z"]);
        assert_eq!(g[3], ["2", "x"]);
        for (bad, says) in [
            ("x", "no `=`"),
            ("=1", "no key"),
            ("x=1:0:0.1", "STOP must be ≥ START"),
            ("x=0:1:0", "STEP must be > 0"),
            ("x=0:1:nan", "not a finite number"),
            ("x=0:1e9:1e-3", "at most"),
            ("x=", "no values"),
            // An empty entry was dropped without a word; `1:2` reached TOML as a time.
            ("x=1,,2", "an empty value between commas"),
            (
                "x=1:2",
                "a range is START:STOP:STEP, three numbers; `1:2` has 2",
            ),
            ("x=1:2:3:4", "has 4"),
        ] {
            let e = parse_param(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
        // A range in e-notation keeps its values (12 decimals made 1e-13 … 5e-13 all 0).
        let (_, v) = parse_param("swing.damping=1e-13:5e-13:1e-13").unwrap();
        assert_eq!(v, ["1e-13", "2e-13", "3e-13", "4e-13", "5e-13"]);
        let (_, v) = parse_param("x=1.5e2:3e2:7.5e1").unwrap();
        assert_eq!(v, ["1.5e2", "2.25e2", "3e2"]);
        // A string may hold a colon.
        let (_, v) = parse_param("name=\"a:b\"").unwrap();
        assert_eq!(v, ["\"a:b\""]);
    }
}
