//! `antisway fis`: evaluate, convert and plot fuzzy inference systems (.fis / .fll).

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use antisway_fuzzy::surface::{MAX_CHECK_POINTS, MAX_GRID_POINTS};
use antisway_fuzzy::{
    fis, fll, CheckPoints, CompiledSurface, Engine, FileFormat, NoRuleFired, OutOfRange,
    OutputVariable, Sampling,
};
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
    /// Force a discretized centroid (and other area defuzzifiers) with N samples. Refused for a
    /// system with no area defuzzifier (Sugeno: weighted average/sum have nothing to sample).
    #[arg(long, value_name = "N")]
    defuzz_resolution: Option<u32>,
    /// How --defuzz-resolution samples (only with it): matlab (default; N points incl. both
    /// ends, Σxμ/Σμ), fuzzylite (N midpoints), trapezoidal (scikit-fuzzy: linear interpolation).
    #[arg(long, value_parser = ["matlab", "fuzzylite", "trapezoidal"])]
    sampling: Option<String>,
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

/// The format of `path` by its extension; an error saying what is expected for a directory, a
/// name without an extension or another extension.
fn format_of(path: &Path) -> anyhow::Result<FileFormat> {
    const EXPECTED: &str = "a file name ending in .fis (MATLAB) or .fll (fuzzylite)";
    if path.is_dir() {
        bail!("{} is a directory; expected {EXPECTED}", path.display());
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy())
        .unwrap_or_default();
    if let Some(f) = FileFormat::of_extension(&ext) {
        return Ok(f);
    }
    if ext.is_empty() {
        bail!("{} has no extension; expected {EXPECTED}", path.display());
    }
    bail!(
        "{}: unknown extension `.{ext}`; expected {EXPECTED}",
        path.display()
    )
}

/// Reads a .fis or .fll file (chosen by extension).
pub fn load(path: &Path) -> anyhow::Result<Engine> {
    let format = format_of(path)?;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let engine = format.read(&text);
    engine.with_context(|| format!("{}", path.display()))
}

/// The sampling `--defuzz-resolution N` and `--sampling` ask for (`None` without them), with a
/// note when some outputs have nothing to sample. Options that would change nothing are refused:
/// `--sampling` alone, and `--defuzz-resolution` for a system without an area defuzzifier.
fn resolution(
    engine: &Engine,
    resolution: Option<u32>,
    sampling: Option<&str>,
) -> anyhow::Result<Option<(Sampling, Option<String>)>> {
    let n = match (resolution, sampling) {
        (None, None) => return Ok(None),
        (None, Some(s)) => bail!(
            "--sampling {s} needs --defuzz-resolution N: it says how the N samples are taken; \
             without --defuzz-resolution each output uses its file's defuzzifier as written"
        ),
        (Some(n), _) => n,
    };
    // MATLAB samples 101 points, fuzzylite 100; beyond a million a row takes ~10 ms and
    // nothing changes measurably (4e9 took 39 s per row).
    if !(2..=MAX_DEFUZZ_RESOLUTION).contains(&n) {
        bail!("--defuzz-resolution must be between 2 and {MAX_DEFUZZ_RESOLUTION}, got {n}");
    }
    let s = match sampling.unwrap_or("matlab") {
        "matlab" => Sampling::Samples(n),
        "fuzzylite" => Sampling::Midpoints(n),
        _ => Sampling::Trapezoidal(n),
    };
    let (area, weighted): (Vec<&OutputVariable>, Vec<&OutputVariable>) = engine
        .outputs()
        .iter()
        .partition(|v| v.defuzzifier.sampling().is_some());
    let weighted_list = weighted
        .iter()
        .map(|v| format!("`{}` uses {:?}", v.name, v.defuzzifier))
        .collect::<Vec<_>>()
        .join(", ");
    if area.is_empty() {
        bail!(
            "--defuzz-resolution {n}: this system has no area defuzzifier (centroid, bisector, \
             mom, som or lom) to sample: {weighted_list} (Sugeno: a weighted average or sum of \
             the rules' values, nothing to sample); remove --defuzz-resolution{}",
            if sampling.is_some() {
                " and --sampling"
            } else {
                ""
            }
        );
    }
    let note = (!weighted.is_empty()).then(|| {
        format!(
            "note: --defuzz-resolution {n} applies to {} only; {weighted_list} (Sugeno), which \
             has nothing to sample",
            area.iter()
                .map(|v| format!("`{}`", v.name))
                .collect::<Vec<_>>()
                .join(", ")
        )
    });
    Ok(Some((s, note)))
}

/// The value the no-rule-fired policy `nrf` gives output `v`, as messages say it.
fn fallback(nrf: NoRuleFired, v: &OutputVariable) -> String {
    // The engine never returns NaN: with no finite `default:` (fuzzylite's `default: nan`) the
    // default policy falls back to mid-range; say so.
    match (nrf, v.default_value) {
        (NoRuleFired::DefaultValue, Some(d)) => format!("its default {}", number(d)),
        (NoRuleFired::DefaultValue, None) => format!(
            "mid-range {}, as it has no finite default",
            number(v.mid_range())
        ),
        _ => format!("mid-range {}", number(v.mid_range())),
    }
}

/// One warning per output that had no rule fire at some of the `total` grid points (`what`
/// says which grid): how many, and the value used there.
fn no_rule_fired_warnings(
    engine: &Engine,
    counts: &[usize],
    total: usize,
    what: &str,
) -> Vec<String> {
    let nrf = engine.spec().no_rule_fired;
    engine
        .outputs()
        .iter()
        .zip(counts)
        .filter(|(_, &n)| n > 0)
        .map(|(v, &n)| {
            format!(
                "warning: no rule fired for `{}` at {n} of the {total} points of {what}; used {} there",
                v.name,
                fallback(nrf, v)
            )
        })
        .collect()
}

fn eval(a: EvalArgs) -> anyhow::Result<()> {
    let mut engine = load(&a.file)?;
    if let Some((s, note)) = resolution(&engine, a.defuzz_resolution, a.sampling.as_deref())? {
        if let Some(note) = note {
            eprintln!("{note}");
        }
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
    let engine = engine.with_policies(oor, nrf);
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .context("reading CSV from stdin")?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    eval_csv(engine, &text, &mut out, &mut |w| eprintln!("{w}"))?;
    out.flush()?;
    Ok(())
}

/// Evaluates the CSV `text` (header = input names) row by row into `out`, passing warnings to
/// `warn`. Errors and warnings name the line of `text` (blank lines, which csv skips, count).
fn eval_csv(
    mut engine: Engine,
    text: &str,
    out: &mut impl Write,
    warn: &mut impl FnMut(String),
) -> anyhow::Result<()> {
    let (oor, nrf) = (engine.spec().out_of_range, engine.spec().no_rule_fired);
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader.headers().context("reading the CSV header")?.clone();
    if header.is_empty() {
        bail!(
            "the CSV on stdin is empty: expected a header line naming the inputs ({}), then one \
             line of values per evaluation",
            input_names(&engine)
        );
    }
    let columns = input_columns(&header, &engine)?;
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
    let mut lines = Lines::new(text);
    for record in reader.records() {
        let record = record.map_err(|e| {
            let at = e.position().map_or(0, |p| lines.of(p.byte()));
            match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => anyhow::anyhow!(
                    "line {at}: {len} value(s), but the header has {expected_len} column(s); \
                     give one value per column"
                ),
                _ => anyhow::anyhow!("line {at}: {e}"),
            }
        })?;
        let line = record.position().map_or(0, |p| lines.of(p.byte()));
        for (k, &c) in columns.iter().enumerate() {
            let cell = record.get(c).unwrap_or("");
            inputs[k] = match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => bail!(
                    "line {line}, column `{}`: `{cell}` is not a finite number",
                    engine.inputs()[k].name
                ),
            };
        }
        let status = match engine.process(&inputs, &mut outputs) {
            Ok(status) => status,
            Err(e) => bail!("line {line}: {}", e.named(&engine)),
        };
        if status.inputs_out_of_range != 0 {
            clamped_rows += 1;
            if clamped_rows <= 5 {
                // The status has one bit per input only up to 63: look at the values.
                for (k, v) in engine.inputs().iter().enumerate() {
                    if inputs[k] < v.minimum || inputs[k] > v.maximum {
                        warn(format!(
                            "warning: line {line}: {} = {} is outside [{}, {}] ({})",
                            v.name,
                            number(inputs[k]),
                            number(v.minimum),
                            number(v.maximum),
                            if oor == OutOfRange::Clamp {
                                "clamped"
                            } else {
                                "evaluated as given"
                            }
                        ));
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
                        warn(format!(
                            "warning: line {line}: no rule fired for `{}`; used {}",
                            v.name,
                            fallback(nrf, v)
                        ));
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
    if clamped_rows > 0 {
        warn(format!(
            "warning: {clamped_rows} row(s) had inputs outside their ranges"
        ));
    }
    if defaulted_rows > 0 {
        warn(format!(
            "warning: {defaulted_rows} row(s) had outputs from the no-rule-fired policy"
        ));
    }
    Ok(())
}

/// Lines of the CSV text, counted as csv reads records in order.
///
/// csv's own `Position::line` (and `byte`) is where it started reading a record, before the
/// blank lines it skips, and it counts `\r\n` oddly: a row after blank lines was reported lines
/// too early.
struct Lines<'a> {
    text: &'a [u8],
    /// Bytes before this are counted...
    at: usize,
    /// ...and this is the 1-based line at `at`.
    line: u64,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            text: text.as_bytes(),
            at: 0,
            line: 1,
        }
    }

    /// The line on which the record csv started reading at `byte` begins (past blank lines).
    /// Positions come in order, so the whole text is counted once.
    fn of(&mut self, byte: u64) -> u64 {
        let t = self.text;
        let mut start = usize::try_from(byte).unwrap_or(usize::MAX).min(t.len());
        while start < t.len() && matches!(t[start], b'\r' | b'\n') {
            start += 1;
        }
        // `\r\n`, `\n` and a lone `\r` each end a line, as csv reads them.
        for i in self.at..start {
            if t[i] == b'\n' || (t[i] == b'\r' && t.get(i + 1) != Some(&b'\n')) {
                self.line += 1;
            }
        }
        self.at = self.at.max(start);
        self.line
    }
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
                input_names(engine)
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
    // The output's name first: a typo there should not wait for the input to be read.
    let format = format_of(output)?;
    let engine = load(input)?;
    let (notes, text) = match format {
        FileFormat::Fis => (fis::unwritten(&engine), fis::to_string(&engine)),
        FileFormat::Fll => (fll::unwritten(&engine), fll::to_string(&engine)),
    };
    let text =
        text.with_context(|| format!("converting {} to {}", input.display(), output.display()))?;
    // The format has no field for these: say so rather than drop them silently.
    for note in notes {
        eprintln!("warning: {}: {note}", output.display());
    }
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

/// A 2-input engine evaluated on `grid` × `grid` points for the surface figures.
struct SurfaceGrid {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// z[output][j][i] at (xs[i], ys[j]).
    z: Vec<Vec<Vec<f64>>>,
    /// Per output, the points whose value came from the no-rule-fired policy.
    no_rule_fired: Vec<usize>,
}

/// The engine's input names as a CSV header would list them (`e,ec`).
fn input_names(engine: &Engine) -> String {
    engine
        .inputs()
        .iter()
        .map(|v| v.name.as_str())
        .collect::<Vec<_>>()
        .join(",")
}

fn surface_grid(engine: &Engine, grid: usize) -> anyhow::Result<SurfaceGrid> {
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
    let mut no_rule_fired = vec![0usize; engine.outputs().len()];
    for (j, &y) in ys.iter().enumerate() {
        for (i, &x) in xs.iter().enumerate() {
            let status = engine
                .process_with(&mut scratch, &[x, y], &mut o)
                .map_err(|e| anyhow::anyhow!("at ({x}, {y}): {}", e.named(engine)))?;
            for (k, v) in o.iter().enumerate() {
                z[k][j][i] = *v;
                // One bit per output (at most MAX_OUTPUTS = 64).
                no_rule_fired[k] += usize::from(status.outputs_defaulted & (1u64 << k) != 0);
            }
        }
    }
    Ok(SurfaceGrid {
        xs,
        ys,
        z,
        no_rule_fired,
    })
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
        let SurfaceGrid {
            xs,
            ys,
            mut z,
            no_rule_fired,
        } = surface_grid(&engine, grid)?;
        let what = format!("the {grid}×{grid} surface grid");
        for w in no_rule_fired_warnings(&engine, &no_rule_fired, grid * grid, &what) {
            eprintln!("{w}");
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

/// Most evaluations `fis compile` does (table and check together) before it says up front that
/// it will take a while (about 2 s for the paper controller on one core).
const SLOW_EVALUATIONS: usize = 1 << 22;

fn compile(file: &Path, grid: usize) -> anyhow::Result<()> {
    check_grid(grid, MAX_GRID_POINTS)?;
    let engine = load(file)?;
    // 4× finer up to 1024 points per axis (the default 61 included), coarser above, so that
    // --grid 4001 checks 16 M points rather than 256 M (140 s, silent).
    let at = CheckPoints::within(grid, grid, MAX_CHECK_POINTS);
    let check_points = at.count(grid, grid).unwrap_or(usize::MAX);
    if engine.inputs().len() == 2 && grid * grid + check_points > SLOW_EVALUATIONS {
        eprintln!(
            "note: tabulating {grid}×{grid} = {} points, then checking at {check_points} more; \
             this takes a while",
            grid * grid
        );
    }
    let surface = CompiledSurface::compile(&engine, grid, grid)?;
    let what = format!("the {grid}×{grid} table");
    for w in no_rule_fired_warnings(&engine, surface.no_rule_fired(), grid * grid, &what) {
        eprintln!("{w}");
    }
    let report = surface.check(&engine, at)?;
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
    eprintln!("{}", checked_summary(grid, at, report.points_checked));
    Ok(())
}

/// What `fis compile` says it checked.
fn checked_summary(grid: usize, at: CheckPoints, points: usize) -> String {
    let finer = |r: usize| {
        CheckPoints::Refined(r)
            .count(grid, grid)
            .map_or("too many".into(), |n| n.to_string())
    };
    let how = match at {
        CheckPoints::Refined(4) => "4× finer".to_string(),
        CheckPoints::Refined(r) => format!(
            "{r}× finer: each cell's centre and edge midpoints; 4× finer would be {} points, \
             more than the check's limit of {MAX_CHECK_POINTS}",
            finer(4)
        ),
        CheckPoints::CellCentres => format!(
            "the centre of each cell; 2× finer (adding the edge midpoints) would be {} points, \
             more than the check's limit of {MAX_CHECK_POINTS}",
            finer(2)
        ),
    };
    format!("{grid}×{grid} grid, checked at {points} points ({how})")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tmp_path::TmpPath;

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
        let dir = TmpPath::fresh("fis", "plot");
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
    }

    /// /tmp/probe-b/gap2.fis: 2 inputs whose only terms cover [-1, -0.5].
    const GAP2_FIS: &str = "[System]\nName='g2'\nNumInputs=2\nNumOutputs=1\nNumRules=1\n\
        [Input1]\nName='x'\nRange=[-1 1]\nNumMFs=1\nMF1='a':'trimf',[-1 -1 -0.5]\n\
        [Input2]\nName='y'\nRange=[-1 1]\nNumMFs=1\nMF1='a':'trimf',[-1 -1 -0.5]\n\
        [Output1]\nName='u'\nRange=[0 1]\nNumMFs=1\nMF1='lo':'trimf',[0 0.5 1]\n\
        [Rules]\n1 1, 1 (1) : 1\n";

    /// /tmp/probe-b/sugeno.fis: one input `x`, a weighted-average output `u`.
    const SUGENO_FIS: &str = "[System]\nName='s'\nType='sugeno'\nNumInputs=1\nNumOutputs=1\n\
        NumRules=2\nDefuzzMethod='wtaver'\n[Input1]\nName='x'\nRange=[-1 1]\nNumMFs=2\n\
        MF1='a':'trimf',[-1 -1 1]\nMF2='b':'trimf',[-1 1 1]\n[Output1]\nName='u'\n\
        Range=[0 1]\nNumMFs=2\nMF1='lo':'constant',[0]\nMF2='hi':'constant',[1]\n[Rules]\n\
        1, 1 (1) : 1\n2, 2 (1) : 1\n";

    /// A fresh directory for the test `name`, removed when the test passes.
    fn temp_dir(name: &str) -> TmpPath {
        TmpPath::dir("fis", name)
    }

    /// `--grid 4001` checked 4× finer (256 M points, 140 s, silent). The check is now bounded
    /// and says what it covered; the default grid's report is unchanged.
    #[test]
    fn compile_checks_a_bounded_number_of_points_and_says_which() {
        let at = |g| CheckPoints::within(g, g, MAX_CHECK_POINTS);
        assert_eq!(at(61), CheckPoints::Refined(4));
        assert_eq!(
            checked_summary(61, at(61), 58081),
            "61×61 grid, checked at 58081 points (4× finer)"
        );
        let top = at(MAX_GRID_POINTS);
        assert_eq!(top, CheckPoints::CellCentres);
        let points = top.count(MAX_GRID_POINTS, MAX_GRID_POINTS).unwrap();
        assert!(points <= MAX_CHECK_POINTS, "{points}");
        assert_eq!(
            checked_summary(4001, top, points),
            "4001×4001 grid, checked at 16000000 points (the centre of each cell; 2× finer \
             (adding the edge midpoints) would be 64016001 points, more than the check's limit \
             of 16777216)"
        );
        let mid = at(1500);
        assert_eq!(mid, CheckPoints::Refined(2));
        assert!(checked_summary(1500, mid, 0).contains("2× finer: each cell's centre"));
    }

    /// `fis plot` and `fis compile` filled no-rule-fired regions with mid-range silently.
    #[test]
    fn plot_and_compile_count_the_points_where_no_rule_fired() {
        let engine = fis::from_str(GAP2_FIS).unwrap();
        let grid = surface_grid(&engine, 61).unwrap();
        assert_eq!(grid.no_rule_fired, [3496]);
        let warnings = no_rule_fired_warnings(
            &engine,
            &grid.no_rule_fired,
            61 * 61,
            "the 61×61 surface grid",
        );
        assert_eq!(
            warnings,
            [
                "warning: no rule fired for `u` at 3496 of the 3721 points of the 61×61 surface \
              grid; used mid-range 0.5 there"
            ]
        );
        let table = CompiledSurface::compile(&engine, 61, 61).unwrap();
        assert_eq!(table.no_rule_fired(), [3496]);
        // A .fll default is the value used, and said.
        let fll_engine = fll::from_str(
            &fll::to_string(&engine)
                .unwrap()
                .replace("default: nan", "default: 0.25"),
        )
        .unwrap();
        let w = no_rule_fired_warnings(&fll_engine, &[7], 9, "g");
        assert_eq!(
            w,
            ["warning: no rule fired for `u` at 7 of the 9 points of g; used its default 0.25 there"]
        );
        let paper = fis::from_str(antisway_fuzzy::paper::PAPER_FIS).unwrap();
        let grid = surface_grid(&paper, 11).unwrap();
        assert!(no_rule_fired_warnings(&paper, &grid.no_rule_fired, 121, "g").is_empty());
    }

    /// `--defuzz-resolution`/`--sampling` did nothing, silently, for a Sugeno system, and
    /// `--sampling` without `--defuzz-resolution` did nothing either.
    #[test]
    fn sampling_options_that_would_change_nothing_are_refused() {
        let paper = fis::from_str(antisway_fuzzy::paper::PAPER_FIS).unwrap();
        let err = resolution(&paper, None, Some("fuzzylite"))
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("--sampling fuzzylite needs --defuzz-resolution N"),
            "{err}"
        );
        assert_eq!(resolution(&paper, None, None).unwrap(), None);
        assert_eq!(
            resolution(&paper, Some(100), Some("fuzzylite")).unwrap(),
            Some((Sampling::Midpoints(100), None))
        );
        assert_eq!(
            resolution(&paper, Some(101), None).unwrap(),
            Some((Sampling::Samples(101), None))
        );
        assert!(resolution(&paper, Some(1), None).is_err());

        let sugeno = fis::from_str(SUGENO_FIS).unwrap();
        let err = resolution(&sugeno, Some(50), None).unwrap_err().to_string();
        assert!(
            err.starts_with("--defuzz-resolution 50: this system has no area defuzzifier"),
            "{err}"
        );
        assert!(err.contains("`u` uses WeightedAverage"), "{err}");
        assert!(err.ends_with("remove --defuzz-resolution"), "{err}");
        let err = resolution(&sugeno, Some(7), Some("trapezoidal"))
            .unwrap_err()
            .to_string();
        assert!(
            err.ends_with("remove --defuzz-resolution and --sampling"),
            "{err}"
        );

        // A .fll may mix them: the resolution applies where it can, and says where not.
        let mut spec = paper.clone().into_spec();
        spec.outputs[2].defuzzifier = antisway_fuzzy::Defuzzifier::WeightedAverage;
        spec.outputs[2].aggregation = antisway_fuzzy::SNorm::UnboundedSum;
        for t in &mut spec.outputs[2].terms {
            t.membership = antisway_fuzzy::Membership::Constant { value: 0.0 };
        }
        let mixed = Engine::new(spec).unwrap();
        let (s, note) = resolution(&mixed, Some(101), None).unwrap().unwrap();
        assert_eq!(s, Sampling::Samples(101));
        assert_eq!(
            note.unwrap(),
            "note: --defuzz-resolution 101 applies to `dKp`, `dKi` only; `dKd` uses \
             WeightedAverage (Sugeno), which has nothing to sample"
        );
    }

    fn eval_text(text: &str) -> (anyhow::Result<String>, Vec<String>) {
        let engine = fis::from_str(SUGENO_FIS).unwrap();
        let mut out = Vec::new();
        let mut warnings = Vec::new();
        let r = eval_csv(engine, text, &mut out, &mut |w| warnings.push(w));
        (r.map(|()| String::from_utf8(out).unwrap()), warnings)
    }

    /// Empty stdin said "the CSV header `` has no column `e`"; with blank lines, "row 3" was
    /// line 5 of the input.
    #[test]
    fn eval_messages_name_empty_input_and_the_input_line() {
        for empty in ["", "\n\n", "\r\n"] {
            let err = eval_text(empty).0.unwrap_err().to_string();
            assert_eq!(
                err,
                "the CSV on stdin is empty: expected a header line naming the inputs (x), then \
                 one line of values per evaluation"
            );
        }
        let err = eval_text("x\n0.5\n\n\nabc\n").0.unwrap_err().to_string();
        assert_eq!(err, "line 5, column `x`: `abc` is not a finite number");
        let err = eval_text("\nx\r\n\r\n0.5\r\n\r\nabc\r\n")
            .0
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("line 6,"), "{err}");
        let err = eval_text("x\n\n0.5\n\n0.1,2\n").0.unwrap_err().to_string();
        assert_eq!(
            err,
            "line 5: 2 value(s), but the header has 1 column(s); give one value per column"
        );
        let (out, warnings) = eval_text("x\n0.5\n\n5\n");
        assert_eq!(out.unwrap(), "x,u\n0.5,0.75\n5,1\n");
        assert_eq!(
            warnings,
            [
                "warning: line 4: x = 5 is outside [-1, 1] (clamped)",
                "warning: 1 row(s) had inputs outside their ranges"
            ]
        );
        let engine = fis::from_str(GAP2_FIS).unwrap();
        let mut warnings = Vec::new();
        eval_csv(engine, "x,y\n\n0,0\n", &mut Vec::new(), &mut |w| {
            warnings.push(w)
        })
        .unwrap();
        assert_eq!(
            warnings[0],
            "warning: line 3: no rule fired for `u`; used mid-range 0.5"
        );
    }

    /// `fis convert IN OUT` with OUT a directory or without an extension said "unknown
    /// extension `.`".
    #[test]
    fn file_names_without_a_format_say_what_is_expected() {
        let dir = temp_dir("names");
        let expected = "expected a file name ending in .fis (MATLAB) or .fll (fuzzylite)";
        let said = |p: &Path| format_of(p).unwrap_err().to_string();
        assert_eq!(
            said(&dir),
            format!("{} is a directory; {expected}", dir.display())
        );
        let bare = dir.join("noext");
        assert_eq!(
            said(&bare),
            format!("{} has no extension; {expected}", bare.display())
        );
        assert!(said(&dir.join("x.")).contains("has no extension"));
        assert!(said(&dir.join("x.txt")).contains("unknown extension `.txt`"));
        assert_eq!(format_of(&dir.join("x.fll")).unwrap(), FileFormat::Fll);
        assert_eq!(format_of(&dir.join("X.FIS")).unwrap(), FileFormat::Fis);
        // convert checks OUT before reading IN.
        let err = convert(Path::new("/nonexistent.fis"), &dir).unwrap_err();
        assert!(err.to_string().contains("is a directory"), "{err:#}");
    }

    /// `fis convert` wrote `InputVariable: x y`, which the .fll reader refuses.
    #[test]
    fn convert_refuses_names_the_target_cannot_hold_and_writes_nothing() {
        let dir = temp_dir("convert");
        let input = dir.join("space.fis");
        std::fs::write(&input, SUGENO_FIS.replace("Name='x'", "Name='x y'")).unwrap();
        let output = dir.join("space.fll");
        let err = format!("{:#}", convert(&input, &output).unwrap_err());
        assert!(
            err.contains("cannot write .fll: input `x y`: the name contains a space"),
            "{err}"
        );
        assert!(!output.exists());
        // Into a .fis it is fine, and reads back.
        let back = dir.join("back.fis");
        convert(&input, &back).unwrap();
        assert_eq!(load(&back).unwrap().inputs()[0].name, "x y");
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
