//! `antisway fis`: evaluate, convert and plot fuzzy inference systems (.fis / .fll).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use antisway_fuzzy::surface::MAX_GRID_POINTS;
use antisway_fuzzy::{fis, fll, CompiledSurface, Engine, NoRuleFired, OutOfRange, Sampling};
use antisway_plot::{save, LineChart, Series, Surface};
use anyhow::{bail, Context};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(clap::Subcommand)]
enum Sub {
    /// CSV on stdin (header = input names, e.g. `e,ec`) → CSV on stdout: the inputs, then
    /// every output, one row per input row.
    Eval(EvalArgs),
    /// Convert between MATLAB .fis and fuzzylite .fll (by file extension).
    Convert { input: PathBuf, output: PathBuf },
    /// Membership-function figures (paper Figs. 5–6) and control surfaces (Fig. 7), PNG + SVG.
    Plot {
        file: PathBuf,
        /// Output directory.
        #[arg(long, default_value = "out/fis")]
        out: PathBuf,
        /// Grid points per input for the surfaces (2 to 401; the figure is ~650 px wide).
        #[arg(long, default_value_t = 61)]
        grid: usize,
    },
    /// Tabulate a 2-input system for bilinear lookup and report its largest error.
    Compile {
        file: PathBuf,
        /// Grid points per input (2 to 4001).
        #[arg(long, default_value_t = 61)]
        grid: usize,
    },
}

#[derive(clap::Args)]
struct EvalArgs {
    file: PathBuf,
    /// Force a discretized centroid (and other area defuzzifiers) with N samples.
    #[arg(long, value_name = "N")]
    defuzz_resolution: Option<u32>,
    /// How --defuzz-resolution samples: matlab (N points incl. both ends, Σxμ/Σμ),
    /// fuzzylite (N midpoints), trapezoidal (scikit-fuzzy: linear interpolation).
    #[arg(long, default_value = "matlab", value_parser = ["matlab", "fuzzylite", "trapezoidal"])]
    sampling: String,
    /// Inputs outside a variable's range: clamp (default; reported on stderr), evaluate (as
    /// MATLAB does; reported), error.
    #[arg(long, value_parser = ["clamp", "evaluate", "error"])]
    out_of_range: Option<String>,
    /// When no rule fires: mid-range (default), default (the output's default value), error.
    #[arg(long, value_parser = ["mid-range", "default", "error"])]
    no_rule_fired: Option<String>,
}

/// Most `--defuzz-resolution` samples.
const MAX_DEFUZZ_RESOLUTION: u32 = 1_000_000;

/// Most `fis plot --grid` points per axis: the surface figure's plot area is about 650 px wide,
/// so finer grids add nothing visible, only memory and SVG size (one rectangle per cell).
const MAX_PLOT_GRID: usize = 401;

/// `--grid` must lie in 2..=max; checked before any file is read or memory allocated.
fn check_grid(grid: usize, max: usize) -> anyhow::Result<()> {
    if !(2..=max).contains(&grid) {
        bail!("--grid must be between 2 and {max} points per axis, got {grid}");
    }
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        Sub::Eval(a) => eval(a),
        Sub::Convert { input, output } => convert(&input, &output),
        Sub::Plot { file, out, grid } => plot(&file, &out, grid),
        Sub::Compile { file, grid } => compile(&file, grid),
    }
}

/// Reads a .fis or .fll file (chosen by extension).
pub fn load(path: &Path) -> anyhow::Result<Engine> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let engine = match ext {
        "fis" => fis::from_str(&text),
        "fll" => fll::from_str(&text),
        _ => bail!(
            "{}: unknown extension `.{ext}`; expected .fis (MATLAB) or .fll (fuzzylite)",
            path.display()
        ),
    };
    engine.with_context(|| format!("{}", path.display()))
}

fn eval(a: EvalArgs) -> anyhow::Result<()> {
    let mut engine = load(&a.file)?;
    if let Some(n) = a.defuzz_resolution {
        // MATLAB samples 101 points, fuzzylite 100; beyond a million a row takes ~10 ms and
        // nothing changes measurably (4e9 took 39 s per row).
        if !(2..=MAX_DEFUZZ_RESOLUTION).contains(&n) {
            bail!("--defuzz-resolution must be between 2 and {MAX_DEFUZZ_RESOLUTION}, got {n}");
        }
        let s = match a.sampling.as_str() {
            "matlab" => Sampling::Samples(n),
            "fuzzylite" => Sampling::Midpoints(n),
            _ => Sampling::Trapezoidal(n),
        };
        engine = engine.with_sampling(s)?;
    }
    let spec = engine.spec();
    let oor = match a.out_of_range.as_deref() {
        None => spec.out_of_range,
        Some("clamp") => OutOfRange::Clamp,
        Some("evaluate") => OutOfRange::Evaluate,
        Some(_) => OutOfRange::Error,
    };
    let nrf = match a.no_rule_fired.as_deref() {
        None => spec.no_rule_fired,
        Some("mid-range") => NoRuleFired::MidRange,
        Some("default") => NoRuleFired::DefaultValue,
        Some(_) => NoRuleFired::Error,
    };
    let mut engine = engine.with_policies(oor, nrf);
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .context("reading CSV from stdin")?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().context("reading the CSV header")?.clone();
    let columns = input_columns(&header, &engine)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let names: Vec<&str> = engine
        .inputs()
        .iter()
        .map(|v| v.name.as_str())
        .chain(engine.outputs().iter().map(|v| v.name.as_str()))
        .collect();
    writeln!(out, "{}", names.join(","))?;
    let mut inputs = vec![0.0; engine.inputs().len()];
    let mut outputs = vec![0.0; engine.outputs().len()];
    let (mut clamped_rows, mut defaulted_rows) = (0usize, 0usize);
    for (r, record) in reader.records().enumerate() {
        let row = r + 2; // 1-based, after the header line
        let record = record.with_context(|| format!("CSV row {row}"))?;
        for (k, &c) in columns.iter().enumerate() {
            let cell = record.get(c).unwrap_or("");
            inputs[k] = match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => bail!(
                    "row {row}, column `{}`: `{cell}` is not a finite number",
                    engine.inputs()[k].name
                ),
            };
        }
        let status = match engine.process(&inputs, &mut outputs) {
            Ok(status) => status,
            Err(e) => bail!("row {row}: {}", e.named(&engine)),
        };
        if status.inputs_out_of_range != 0 {
            clamped_rows += 1;
            if clamped_rows <= 5 {
                // The status has one bit per input only up to 63: look at the values.
                for (k, v) in engine.inputs().iter().enumerate() {
                    if inputs[k] < v.minimum || inputs[k] > v.maximum {
                        eprintln!(
                            "warning: row {row}: {} = {} is outside [{}, {}] ({})",
                            v.name,
                            number(inputs[k]),
                            number(v.minimum),
                            number(v.maximum),
                            if oor == OutOfRange::Clamp {
                                "clamped"
                            } else {
                                "evaluated as given"
                            }
                        );
                    }
                }
            }
        }
        if status.outputs_defaulted != 0 {
            defaulted_rows += 1;
            if defaulted_rows <= 5 {
                for (k, v) in engine.outputs().iter().enumerate() {
                    // One bit per output (at most MAX_OUTPUTS = 64).
                    if status.outputs_defaulted & (1u64 << k) != 0 {
                        // The engine never returns NaN: with no finite `default:` (fuzzylite's
                        // `default: nan`) the default policy falls back to mid-range; say so.
                        let used = match (nrf, v.default_value) {
                            (NoRuleFired::DefaultValue, Some(d)) => {
                                format!("its default {}", number(d))
                            }
                            (NoRuleFired::DefaultValue, None) => format!(
                                "mid-range {}, as it has no finite default",
                                number(v.mid_range())
                            ),
                            _ => format!("mid-range {}", number(v.mid_range())),
                        };
                        eprintln!(
                            "warning: row {row}: no rule fired for `{}`; used {used}",
                            v.name
                        );
                    }
                }
            }
        }
        let cells: Vec<String> = inputs
            .iter()
            .chain(outputs.iter())
            .map(|&v| number(v))
            .collect();
        writeln!(out, "{}", cells.join(","))?;
    }
    out.flush()?;
    if clamped_rows > 0 {
        eprintln!("warning: {clamped_rows} row(s) had inputs outside their ranges");
    }
    if defaulted_rows > 0 {
        eprintln!("warning: {defaulted_rows} row(s) had outputs from the no-rule-fired policy");
    }
    Ok(())
}

/// The column of each input in the CSV header: every input named exactly once, nothing else.
fn input_columns(header: &csv::StringRecord, engine: &Engine) -> anyhow::Result<Vec<usize>> {
    let joined = header.iter().collect::<Vec<_>>().join(",");
    for (c, h) in header.iter().enumerate() {
        if header.iter().take(c).any(|g| g == h) {
            bail!("the CSV header `{joined}` names `{h}` twice; name each input once");
        }
        if engine.input_index(h).is_none() {
            bail!("the CSV header names `{h}`, which is not an input of this system");
        }
    }
    let mut columns = Vec::with_capacity(engine.inputs().len());
    for v in engine.inputs() {
        match header.iter().position(|h| h == v.name) {
            Some(c) => columns.push(c),
            None => bail!(
                "the CSV header `{joined}` has no column `{}`; it must name every input: {}",
                v.name,
                engine
                    .inputs()
                    .iter()
                    .map(|v| v.name.as_str())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
        }
    }
    Ok(columns)
}

/// Shortest round-trip text; scientific notation for very small or large magnitudes.
fn number(v: f64) -> String {
    if v != 0.0 && (v.abs() < 1e-5 || v.abs() >= 1e15) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn convert(input: &Path, output: &Path) -> anyhow::Result<()> {
    let engine = load(input)?;
    let ext = output.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext == "fis" {
        // The .fis has no field for these: say so rather than drop them silently.
        for note in fis::unwritten(&engine) {
            eprintln!("warning: {}: {note}", output.display());
        }
    }
    let text = match ext {
        "fis" => fis::to_string(&engine),
        "fll" => fll::to_string(&engine),
        _ => bail!(
            "{}: unknown extension `.{ext}`; expected .fis or .fll",
            output.display()
        ),
    }
    .with_context(|| format!("converting {} to {}", input.display(), output.display()))?;
    std::fs::write(output, text).with_context(|| format!("writing {}", output.display()))?;
    eprintln!("wrote {}", output.display());
    Ok(())
}

fn sample_terms(terms: &[antisway_fuzzy::Term], lo: f64, hi: f64) -> Vec<Series> {
    let n = 400;
    terms
        .iter()
        .map(|t| {
            let pts = (0..=n)
                .map(|i| {
                    let x = lo + (hi - lo) * i as f64 / n as f64;
                    (x, t.membership.eval(x))
                })
                .collect();
            Series::line(t.name.clone(), pts)
        })
        .collect()
}

fn plot(file: &Path, out: &Path, grid: usize) -> anyhow::Result<()> {
    check_grid(grid, MAX_PLOT_GRID)?;
    let engine = load(file)?;
    // Fail on an unwritable --out before drawing anything (and with the OS error said once).
    std::fs::create_dir_all(out)
        .with_context(|| format!("creating directory {}", out.display()))?;
    let mut written = Vec::new();
    let mut files = super::FileNames::default();
    for (kind, vars) in [
        (
            "input",
            engine
                .inputs()
                .iter()
                .map(|v| (&v.name, v.minimum, v.maximum, &v.terms))
                .collect::<Vec<_>>(),
        ),
        (
            "output",
            engine
                .outputs()
                .iter()
                .map(|v| (&v.name, v.minimum, v.maximum, &v.terms))
                .collect(),
        ),
    ] {
        for (name, lo, hi, terms) in vars {
            // A Sugeno output's terms are values, not membership functions.
            if terms.iter().any(|t| {
                matches!(
                    t.membership,
                    antisway_fuzzy::Membership::Linear { .. }
                        | antisway_fuzzy::Membership::Constant { .. }
                )
            }) {
                eprintln!(
                    "note: {kind} `{name}` has Sugeno (constant or linear) terms; no membership figure"
                );
                continue;
            }
            let mut chart = LineChart::new(
                format!("Membership functions of {kind} {name}"),
                name.clone(),
                "membership μ",
            );
            chart.series = sample_terms(terms, lo, hi);
            chart.x_range = Some((lo, hi));
            chart.y_range = Some((0.0, 1.05));
            let file = files.name("mf_", name, kind);
            written.extend(save(&chart.into(), out.join(file))?);
        }
    }
    if engine.inputs().len() == 2 {
        let (ix, iy) = (&engine.inputs()[0], &engine.inputs()[1]);
        let xs: Vec<f64> = (0..grid)
            .map(|i| ix.minimum + (ix.maximum - ix.minimum) * i as f64 / (grid - 1) as f64)
            .collect();
        let ys: Vec<f64> = (0..grid)
            .map(|j| iy.minimum + (iy.maximum - iy.minimum) * j as f64 / (grid - 1) as f64)
            .collect();
        let mut z = vec![vec![vec![0.0; grid]; grid]; engine.outputs().len()];
        let mut scratch = engine.scratch();
        let mut o = vec![0.0; engine.outputs().len()];
        for (j, &y) in ys.iter().enumerate() {
            for (i, &x) in xs.iter().enumerate() {
                engine
                    .process_with(&mut scratch, &[x, y], &mut o)
                    .map_err(|e| anyhow::anyhow!("at ({x}, {y}): {}", e.named(&engine)))?;
                for (k, v) in o.iter().enumerate() {
                    z[k][j][i] = *v;
                }
            }
        }
        for (k, v) in engine.outputs().iter().enumerate() {
            let s = Surface {
                title: format!(
                    "Control surface of {} over ({}, {})",
                    v.name, ix.name, iy.name
                ),
                x_label: ix.name.clone(),
                y_label: iy.name.clone(),
                z_label: v.name.clone(),
                x: xs.clone(),
                y: ys.clone(),
                z: std::mem::take(&mut z[k]),
                overlay: Vec::new(),
                size: None,
            };
            let file = files.name("surface_", &v.name, "output");
            written.extend(save(&s.into(), out.join(file))?);
        }
    } else {
        eprintln!(
            "note: control surfaces need exactly 2 inputs; this system has {}",
            engine.inputs().len()
        );
    }
    for p in written {
        println!("{}", p.display());
    }
    Ok(())
}

fn compile(file: &Path, grid: usize) -> anyhow::Result<()> {
    check_grid(grid, MAX_GRID_POINTS)?;
    let engine = load(file)?;
    let surface = CompiledSurface::compile(&engine, grid, grid)?;
    let report = surface.max_error(&engine, 4)?;
    println!("output,max_abs_error,at_x,at_y,range_width,relative_to_range");
    for (k, v) in engine.outputs().iter().enumerate() {
        let w = v.maximum - v.minimum;
        let (x, y) = report.worst_at[k];
        println!(
            "{},{:.3e},{x},{y},{w},{:.3e}",
            v.name,
            report.max_abs_error[k],
            report.max_abs_error[k] / w
        );
    }
    eprintln!(
        "{grid}×{grid} grid, checked at {} points (4× finer)",
        report.points_checked
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_flags_are_bounded_before_any_allocation() {
        // 5e9 overflowed the table size in the library (a panic); 1e5 got plot OOM-killed.
        let err = check_grid(5_000_000_000, MAX_GRID_POINTS).unwrap_err();
        assert_eq!(
            err.to_string(),
            "--grid must be between 2 and 4001 points per axis, got 5000000000"
        );
        assert!(check_grid(100_000, MAX_PLOT_GRID).is_err());
        assert!(check_grid(1, MAX_PLOT_GRID).is_err());
        assert!(check_grid(MAX_PLOT_GRID, MAX_PLOT_GRID).is_ok());
        assert!(check_grid(2, MAX_GRID_POINTS).is_ok());
    }

    #[test]
    fn csv_headers_name_each_input_once() {
        let engine = fis::from_str(antisway_fuzzy::paper::PAPER_FIS).unwrap();
        let cols = |h: &[&str]| input_columns(&csv::StringRecord::from(h.to_vec()), &engine);
        assert_eq!(cols(&["ec", "e"]).unwrap(), vec![1, 0]);
        // `e,ec,e` silently ignored the third column before.
        let err = cols(&["e", "ec", "e"]).unwrap_err().to_string();
        assert_eq!(
            err,
            "the CSV header `e,ec,e` names `e` twice; name each input once"
        );
        assert!(cols(&["e"])
            .unwrap_err()
            .to_string()
            .contains("no column `ec`"));
        assert!(cols(&["e", "ec", "x"])
            .unwrap_err()
            .to_string()
            .contains("`x`"));
    }

    #[test]
    fn numbers_in_warnings_are_compact() {
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(-30.0), "-30");
        assert_eq!(number(0.25), "0.25");
    }

    /// A variable's name cannot send a figure outside --out (`/../../x` wrote two levels up),
    /// and a Sugeno output's constant terms get no membership figure (they drew flat lines).
    #[test]
    fn plot_keeps_its_files_in_out_and_skips_sugeno_outputs() {
        let dir = std::env::temp_dir().join(format!("antisway-fis-plot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = dir.join("a/b");
        std::fs::create_dir_all(&out).unwrap();
        let file = dir.join("s.fis");
        std::fs::write(
            &file,
            "[System]\nName='s'\nType='sugeno'\nNumInputs=1\nNumOutputs=1\nNumRules=2\n\
             DefuzzMethod='wtaver'\n\n[Input1]\nName='/../../ESCAPED'\nRange=[-1 1]\nNumMFs=2\n\
             MF1='a':'trimf',[-1 -1 1]\nMF2='b':'trimf',[-1 1 1]\n\n[Output1]\nName='u'\n\
             Range=[0 1]\nNumMFs=2\nMF1='lo':'constant',[0]\nMF2='hi':'constant',[1]\n\n\
             [Rules]\n1, 1 (1) : 1\n2, 2 (1) : 1\n",
        )
        .unwrap();
        plot(&file, &out, 11).unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["mf________ESCAPED.png", "mf________ESCAPED.svg"]);
        assert!(!dir.join("ESCAPED.png").exists() && !dir.join("a/ESCAPED.png").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn compile_refuses_a_huge_grid_without_reading_the_file() {
        let err = compile(Path::new("/nonexistent.fis"), 1_000_000).unwrap_err();
        assert!(err.to_string().starts_with("--grid must be"), "{err:#}");
        let err = plot(
            Path::new("/nonexistent.fis"),
            Path::new("/nonexistent"),
            100_000,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("--grid must be"), "{err:#}");
    }
}
