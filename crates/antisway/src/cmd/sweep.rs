//! `antisway sweep SPEC.toml [--out DIR] [--jobs N] [--shard K/N] [--samples N] [--seed S]
//! [--controller FILE]… [--set KEY=VALUE]…` and
//! `antisway sweep merge DIR… --out DIR`: Monte Carlo sweeps over scenario parameters.

use std::path::{Path, PathBuf};

use antisway_model::Robot;
use antisway_sim::{builtin, rear_trajectory_from_csv, Scenario, Trajectory};
use antisway_sweep::sim_eval::{SimController, SimEvaluator};
use antisway_sweep::{Aggregate, Evaluate, RunOptions, Shard, SweepResult, SweepSpec};
use anyhow::{bail, Context};

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct Args {
    #[command(subcommand)]
    pub merge: Option<Merge>,
    /// The sweep specification (format: docs/robustness.md).
    #[arg(required = true)]
    pub spec: Option<PathBuf>,
    /// Output directory (default: out/sweep-SPEC, SPEC the spec file's name, and .../shard-K-of-N for a shard).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_parser = super::count::<usize>(1, super::sweep::MAX_JOBS as u64))]
    pub jobs: Option<usize>,
    /// Run only slice K of N (1-based), for batch schedulers; combine with `sweep merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// No progress on stderr (a bar on a terminal, otherwise a line at each tenth of the runs).
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub overrides: Overrides,
}

/// What the command line puts in place of a spec's own settings.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct Overrides {
    /// Run this many samples instead of the spec's `samples` (the first N of the same
    /// draws: sample k is the same whatever N).
    #[arg(long, value_parser = super::count::<u64>(1, antisway_sweep::spec::MAX_SAMPLES))]
    pub samples: Option<u64>,
    /// Use this seed instead of the spec's `seed`.
    #[arg(long, value_parser = super::count::<u64>(0, super::TOML_MAX))]
    pub seed: Option<u64>,
    /// Compare these controllers instead of the spec's `controllers` (repeat the option for
    /// several): a controller file (relative to the current directory), a file shipped in
    /// controllers/ or a kind name, as in a spec.
    #[arg(long = "controller", value_name = "FILE|NAME")]
    pub controllers: Vec<String>,
    /// Set any key of the spec to a TOML value (repeat the option for several), e.g.
    /// --set 'parameters.sensor_noise = { dist = "constant", value = 0.0 }' or
    /// --set safety.max_peak_offset_mm=3.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl Overrides {
    /// These settings as edits of a sweep spec.
    pub fn edits(&self) -> anyhow::Result<Vec<SpecEdit>> {
        let mut edits = Vec::new();
        if let Some(n) = self.samples {
            edits.push(SpecEdit::int(&["samples"], n, "--samples")?);
        }
        if let Some(seed) = self.seed {
            edits.push(SpecEdit::int(&["seed"], seed, "--seed")?);
        }
        if !self.controllers.is_empty() {
            let entries = self
                .controllers
                .iter()
                .map(|c| controller_entry(c, "--controller"))
                .collect::<anyhow::Result<Vec<String>>>()?;
            edits.push(SpecEdit::new(
                &["controllers"],
                toml::Value::Array(entries.iter().cloned().map(toml::Value::String).collect()),
                format!("--controller {}", entries.join(" --controller ")),
            ));
        }
        for s in &self.set {
            edits.push(SpecEdit::parse_set(s)?);
        }
        Ok(edits)
    }
}

/// One command-line setting put in place of a spec's own: the key's path in the spec
/// (`["optimize", "train_samples"]`), its new value, and the option as it reads.
pub struct SpecEdit {
    pub key: Vec<String>,
    pub value: toml::Value,
    pub option: String,
    /// Whether missing tables on the key's path are made (`--set`), or are an error naming
    /// the section (an option such as `--train-samples` needs the spec's `[optimize]`).
    pub create: bool,
}

/// Most dotted parts a `--set` key may have (a scenario's or a spec's keys are a few deep).
pub const MAX_KEY_PARTS: usize = 32;

impl SpecEdit {
    /// `key` set to `value` by `option`; the key's tables must exist.
    pub fn new(key: &[&str], value: toml::Value, option: String) -> SpecEdit {
        SpecEdit {
            key: key.iter().map(|k| k.to_string()).collect(),
            value,
            option,
            create: false,
        }
    }

    /// An integer setting from option `flag`.
    pub fn int(key: &[&str], x: u64, flag: &str) -> anyhow::Result<SpecEdit> {
        let v = i64::try_from(x)
            .map_err(|_| anyhow::anyhow!("{flag}: {x} is too large (at most {})", i64::MAX))?;
        Ok(SpecEdit::new(
            key,
            toml::Value::Integer(v),
            format!("{flag} {x}"),
        ))
    }

    /// `--set KEY=VALUE`: any key of the spec (dotted, parts bare or "quoted", as in TOML)
    /// set to a TOML value, e.g. `parameters.sensor_noise = { dist = "constant", value = 0.0 }`.
    pub fn parse_set(arg: &str) -> anyhow::Result<SpecEdit> {
        Self::parse_set_for(
            arg,
            "--set 'parameters.sensor_noise = { dist = \"constant\", value = 0.0 }'",
        )
    }

    /// [`SpecEdit::parse_set`] for any TOML document; a malformed `arg` is answered with
    /// `example`, an option that works on that kind of document.
    /// The key of a `KEY=VALUE` as `--set` reads it (`"wind".force` is `["wind", "force"]`),
    /// for the checks that refuse some keys before the edit is made; if it does not parse, the
    /// text before `=` split at dots (the edit itself then reports the error).
    pub fn key_path(arg: &str) -> Vec<String> {
        SpecEdit::parse_set_for(arg, "")
            .map(|e| e.key)
            .unwrap_or_else(|_| {
                let key = arg.split('=').next().unwrap_or("").trim();
                key.split('.').map(String::from).collect()
            })
    }

    pub fn parse_set_for(arg: &str, example: &str) -> anyhow::Result<SpecEdit> {
        // (A long argument said by its start: a 60 KB key was echoed whole.)
        let said = if arg.chars().count() > 100 {
            let start: String = arg.chars().take(60).collect();
            format!("{start}… ({} bytes)", arg.len())
        } else {
            arg.to_string()
        };
        let fail = |why: String| {
            anyhow::anyhow!(
                "--set {said}: {why}; write KEY=VALUE with a TOML value, e.g. {example}"
            )
        };
        let bare = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
        let mut key = Vec::new();
        let mut rest = arg.trim_start();
        loop {
            let part;
            // A key part in quotes as TOML writes one: "basic" (without escapes here) or
            // 'literal' (which has none).
            if let Some((q, mark)) = rest
                .strip_prefix('"')
                .map(|q| (q, '"'))
                .or_else(|| rest.strip_prefix('\'').map(|q| (q, '\'')))
            {
                let end = q
                    .find(mark)
                    .ok_or_else(|| fail("a quoted key part is not closed".into()))?;
                part = &q[..end];
                if mark == '"' && part.contains('\\') {
                    return Err(fail(
                        "a quoted key part with a `\\` escape is not read here; write the part without one".into(),
                    ));
                }
                rest = &q[end + 1..];
            } else {
                let end = rest.find(|c: char| !bare(c)).unwrap_or(rest.len());
                if end == 0 {
                    return Err(fail("expected a key before `=`".into()));
                }
                part = &rest[..end];
                rest = &rest[end..];
            }
            key.push(part.to_string());
            if key.len() > MAX_KEY_PARTS {
                // One nested table per part: tens of thousands overflowed the stack when the
                // edited document was written out (the TOML reader caps its files' depth).
                return Err(fail(format!(
                    "a key of more than {MAX_KEY_PARTS} dotted parts is no key of any section"
                )));
            }
            rest = rest.trim_start();
            if let Some(r) = rest.strip_prefix('.') {
                rest = r.trim_start();
            } else if let Some(r) = rest.strip_prefix('=') {
                rest = r;
                break;
            } else {
                return Err(fail("expected `.` or `=` after the key".into()));
            }
        }
        let text = rest.trim();
        if text.is_empty() {
            return Err(fail("no value after `=`".into()));
        }
        let table: toml::Table = toml::from_str(&format!("value = {text}")).map_err(|e| {
            if e.message().contains("too large") {
                // (The reader said "u64 value was too large".)
                return fail(format!(
                    "{text} is beyond TOML's whole numbers (at most {}); write a smaller one, or a number with a decimal point",
                    i64::MAX
                ));
            }
            fail(format!(
                "the value is not TOML ({}; a string needs quotes, e.g. side=\"tail\")",
                e.message()
            ))
        })?;
        match (table.len(), table.get("value")) {
            (1, Some(v)) => Ok(SpecEdit {
                key,
                value: v.clone(),
                option: format!("--set {}", arg.trim()),
                create: true,
            }),
            _ => Err(fail("the value is more than one TOML value".into())),
        }
    }
}

/// A controller named on the command line: a file there is relative to the current
/// directory, not to the spec, so it goes into the spec as an absolute path (relative to the
/// spec's `base_dir` if it lies under it, see [`edit_spec`]); a shipped file or a kind name
/// as it is.
pub fn controller_entry(c: &str, flag: &str) -> anyhow::Result<String> {
    let p = Path::new(c);
    if p.is_file() {
        return std::fs::canonicalize(p)
            .with_context(|| format!("{flag} {c}"))
            .map(|a| a.display().to_string());
    }
    // A shipped file or a kind as it is; anything else is a file that is not here (left
    // relative, it was silently looked for in the spec's directory instead).
    let shipped = antisway_experiments::controllers::shipped_controller_files()
        .any(|(n, _)| n == c || n.strip_suffix(".toml") == Some(c));
    if shipped || antisway_control::ControllerKind::from_name(c).is_some() {
        return Ok(c.to_string());
    }
    // (The same message as `simulate --controller`'s.)
    super::controller_ref::resolve(c, Path::new("."), flag).map(|_| c.to_string())
}

/// The spec's text with `edits` in place, for `command`. The result is the spec that runs:
/// written to DIR/spec.toml (and, for a sweep, hashed into a shard's manifest, so shards of
/// one overridden sweep merge and shards of different ones do not). It names the spec's
/// own directory as `base_dir`, so that it runs from wherever it is written; a file an edit
/// names under that directory is written relative to it. Unchanged without edits.
pub fn edit_spec(
    text: &str,
    spec_path: &Path,
    edits: &[SpecEdit],
    command: &str,
) -> anyhow::Result<String> {
    if edits.is_empty() {
        return Ok(text.to_string());
    }
    let mut table: toml::Table =
        toml::from_str(text).with_context(|| format!("in {}", spec_path.display()))?;
    let base = base_dir(spec_path, table.get("base_dir").and_then(|v| v.as_str()));
    let base = std::fs::canonicalize(&base).with_context(|| {
        format!(
            "in {}: `base_dir`: the directory {} (the spec's relative file names start there)",
            spec_path.display(),
            base.display()
        )
    })?;
    table.insert(
        "base_dir".into(),
        toml::Value::String(base.display().to_string()),
    );
    let source = spec_path.display().to_string();
    for e in edits {
        refuse_dropped_keys(&table, e, &source)?;
    }
    set_keys(&mut table, edits, &source, |v| under_base(&base, v))?;
    let body = toml::to_string(&table).context("writing the overridden spec")?;
    let said: Vec<&str> = edits.iter().map(|e| e.option.as_str()).collect();
    // The spec's own path, however it was spelled on the command line: the text is a
    // shard's identity (hashed into shard.json), so shards of one sweep must write the same.
    let named = std::fs::canonicalize(spec_path).unwrap_or_else(|_| spec_path.to_path_buf());
    Ok(format!(
        "# {} with {} ({command}'s command-line overrides)\n{body}",
        named.display(),
        said.join(" ")
    ))
}

/// Reads a TOML document (`text`, from `source`) with the command line's `edits` in: `edit`
/// writes the text with some of the edits in, `read` reads a text, and `toml_message` is the
/// TOML reader's own message if a text does not deserialise (None if it does). When the edited
/// text does not deserialise, the error must not quote the rewritten text's lines, which are
/// nowhere in the user's file: a document that fails without the edits is reported with its
/// own line numbers, and otherwise the error is the TOML message for the first edit after
/// which it fails, named by its option. Other errors (a value's check) are as `read` says.
pub fn read_edited<T>(
    source: &str,
    text: &str,
    edits: &[SpecEdit],
    edit: impl Fn(&[SpecEdit]) -> anyhow::Result<String>,
    read: impl Fn(&str) -> anyhow::Result<T>,
    toml_message: impl Fn(&str) -> Option<String>,
) -> anyhow::Result<T> {
    let all = edit(edits)?;
    let err = match read(&all) {
        Ok(t) => return Ok(t),
        Err(e) => e,
    };
    if edits.is_empty() {
        return Err(err.context(format!("in {source}")));
    }
    if toml_message(&all).is_some() {
        if let Err(own) = read(text) {
            return Err(own.context(format!("in {source}")));
        }
        for k in 1..=edits.len() {
            if let Some(message) = toml_message(&edit(&edits[..k])?) {
                bail!("in {source}: {}: {message}", edits[k - 1].option);
            }
        }
    }
    let said: Vec<&str> = edits.iter().map(|e| e.option.as_str()).collect();
    Err(err.context(format!("in {source} with {}", said.join(" "))))
}

/// `--set SECTION={…}` puts its table in place of the document's whole section, so the keys
/// of the section that the table leaves out were dropped, their defaults taken, without a
/// word (`--set 'robot={payload_mass=1}'` lost the calibrated inertias): refused, naming
/// them and the dotted form that sets one key. A sweep parameter's distribution (a table
/// with `dist`) is one value, which a new distribution replaces whole, as it should.
pub fn refuse_dropped_keys(
    table: &toml::Table,
    edit: &SpecEdit,
    source: &str,
) -> anyhow::Result<()> {
    let toml::Value::Table(new) = &edit.value else {
        return Ok(());
    };
    let mut old = table;
    for part in &edit.key {
        match old.get(part) {
            Some(toml::Value::Table(sub)) => old = sub,
            _ => return Ok(()),
        }
    }
    if old.contains_key("dist") {
        return Ok(());
    }
    let key = edit.key.join(".");
    let mut dropped = Vec::new();
    missing_keys(old, new, &key, &mut dropped);
    if dropped.is_empty() {
        return Ok(());
    }
    let example = match new.iter().next() {
        Some((k, v)) => format!("--set {key}.{k}={v}"),
        None => format!("--set {key}.KEY=VALUE"),
    };
    let shown = dropped.len().min(4);
    let more = match dropped.len() - shown {
        0 => String::new(),
        n => format!(" and {n} more"),
    };
    anyhow::bail!(
        "{}: a table replaces the whole [{key}] of {source}, and would drop its {}{more} \
         (as if never written); set the keys you mean one at a time, e.g. {example}",
        edit.option,
        dropped[..shown].join(", ")
    )
}

/// The keys of `old` (dotted, after `prefix`) that `new` does not have, into `out`.
fn missing_keys(old: &toml::Table, new: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in old {
        let key = format!("{prefix}.{k}");
        match (v, new.get(k)) {
            (_, None) => out.push(key),
            // (A distribution is one value: see `refuse_dropped_keys`.)
            (toml::Value::Table(o), Some(toml::Value::Table(n))) if !o.contains_key("dist") => {
                missing_keys(o, n, &key, out)
            }
            _ => {}
        }
    }
}

/// Puts every edit's value (through `value`) at its key in `table`, a TOML document read
/// from `source` (named in the errors): the key's sections are made if the edit may make
/// them (`--set`), else a missing one is an error naming it.
pub fn set_keys(
    table: &mut toml::Table,
    edits: &[SpecEdit],
    source: &str,
    value: impl Fn(&toml::Value) -> toml::Value,
) -> anyhow::Result<()> {
    // One key set twice: the last one won without a word (and both were listed as applied).
    // So did a key and a key inside it (`robot={…}` and `robot.payload_mass`).
    for (i, e) in edits.iter().enumerate() {
        if let Some(first) = edits[..i].iter().find(|f| f.key == e.key) {
            bail!(
                "{} and {} set the same key `{}`: give each key once",
                first.option,
                e.option,
                e.key.join(".")
            );
        }
        // (A key inside one set to a plain value is refused below, as inside any value.)
        let holds = |outer: &SpecEdit, inner: &SpecEdit| {
            outer.value.is_table() && inner.key.starts_with(&outer.key)
        };
        if let Some(first) = edits[..i].iter().find(|f| holds(f, e) || holds(e, f)) {
            let inner = if first.key.len() > e.key.len() {
                first
            } else {
                e
            };
            bail!(
                "{} and {} both set `{}`, a key inside the other's table: give each key once",
                first.option,
                e.option,
                inner.key.join("."),
            );
        }
    }
    for e in edits {
        let (last, parents) = e.key.split_last().context("an empty key")?;
        let mut t = &mut *table;
        for p in parents {
            if e.create && !t.contains_key(p) {
                t.insert(p.clone(), toml::Value::Table(toml::Table::new()));
            }
            t = match t.get_mut(p) {
                Some(toml::Value::Table(sub)) => sub,
                Some(_) => bail!("{}: `{p}` in {source} is a value, not a section", e.option),
                None => bail!("{}: {source} has no [{p}] section to override", e.option),
            };
        }
        t.insert(last.clone(), value(&e.value));
    }
    Ok(())
}

/// `value` with every string in it that names a file under `base` by its absolute path
/// (a controller file from the command line, see [`controller_entry`]) written relative to
/// `base`: the spec finds it either way, and its label is then the one the spec's own
/// entry for that file would have.
fn under_base(base: &Path, value: &toml::Value) -> toml::Value {
    match value {
        toml::Value::String(s) => match Path::new(s).strip_prefix(base) {
            Ok(rel) if Path::new(s).is_absolute() && Path::new(s).is_file() => {
                toml::Value::String(rel.display().to_string())
            }
            _ => value.clone(),
        },
        toml::Value::Array(a) => {
            toml::Value::Array(a.iter().map(|v| under_base(base, v)).collect())
        }
        _ => value.clone(),
    }
}

/// The directory a spec's relative file names start from: its `base_dir` (relative to the
/// spec's directory) or that directory itself.
pub fn base_dir(spec_path: &Path, base_dir: Option<&str>) -> PathBuf {
    // A bare file name's parent is "": the current directory.
    let spec_dir = match spec_path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    match base_dir {
        Some(b) => resolve(&spec_dir, b),
        None => spec_dir,
    }
}

#[derive(clap::Subcommand)]
pub enum Merge {
    /// Combine the shard directories of one sweep into the unsharded result (bit-identical).
    Merge {
        /// Shard directories (any order; all N of them).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where to write the merged sweep.
        #[arg(long)]
        out: PathBuf,
    },
}

/// A parsed spec with its base scenario and controllers, ready to run.
pub struct Loaded {
    pub text: String,
    pub spec: SweepSpec,
    pub evaluator: SimEvaluator,
    pub controllers: Vec<(String, SimController)>,
    /// Where the spec's relative file names start (see [`SweepSpec::base_dir`]).
    pub base_dir: PathBuf,
}

fn resolve(base_dir: &Path, f: &str) -> PathBuf {
    let p = PathBuf::from(f);
    if p.is_relative() {
        base_dir.join(p)
    } else {
        p
    }
}

/// The base scenario: a built-in name or a file relative to the spec; returns it with the
/// directory its own relative paths start from.
fn load_base(name: &str, spec_dir: &Path) -> anyhow::Result<(Scenario, PathBuf)> {
    let path = resolve(spec_dir, name);
    if path.is_file() {
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let s = Scenario::from_toml_str(&text).with_context(|| format!("in {}", path.display()))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        return Ok((s, dir));
    }
    match builtin::scenario_text(name) {
        Some(t) => Ok((
            Scenario::from_toml_str(t).context("built-in scenario")?,
            spec_dir.to_path_buf(),
        )),
        None => {
            let names: Vec<&str> = builtin::SCENARIOS.iter().map(|(n, _)| *n).collect();
            bail!(
                "`scenario`: no file {} and no built-in scenario `{name}` (built-in: {})",
                path.display(),
                names.join(", ")
            )
        }
    }
}

fn robot_and_trajectory(s: &Scenario, dir: &Path) -> anyhow::Result<(Robot, Option<Trajectory>)> {
    let robot = match &s.robot.file {
        Some(f) => {
            let p = resolve(dir, f);
            let text = std::fs::read_to_string(&p)
                .with_context(|| format!("reading robot file {}", p.display()))?;
            Robot::from_toml_str(&text).with_context(|| format!("in {}", p.display()))?
        }
        None => Robot::paper(),
    };
    let traj = match &s.plan.trajectory {
        Some(f) => {
            let p = resolve(dir, f);
            let text = std::fs::read_to_string(&p)
                .with_context(|| format!("reading trajectory {}", p.display()))?;
            let (t, _) = rear_trajectory_from_csv(&text, s.plan.initial_rear_pitch)
                .with_context(|| format!("in {}", p.display()))?;
            Some(t)
        }
        None => None,
    };
    Ok((robot, traj))
}

/// A controller of a spec: a controller TOML file (relative to the spec), a file shipped in
/// `controllers/` (e.g. `paper_fuzzy_pid.toml`), or a kind name with its paper defaults.
pub fn load_controller(entry: &str, spec_dir: &Path) -> anyhow::Result<SimController> {
    load_controller_as(entry, spec_dir, "`controllers`")
}

/// [`load_controller`] of the spec's key `key` (e.g. "`optimize.controller`"), which its
/// errors name.
pub fn load_controller_as(
    entry: &str,
    spec_dir: &Path,
    key: &str,
) -> anyhow::Result<SimController> {
    let named = super::controller_ref::resolve(entry, spec_dir, key)?;
    let engine = named.engine()?;
    Ok(SimController {
        config: named.config,
        engine,
        table: None,
    })
}

/// Switches the fuzzy controllers to tabulated schedules (each distinct table built once)
/// and says how far each is from its engine.
pub fn compile_surfaces(
    controllers: &mut [(String, SimController)],
    grid: usize,
) -> anyhow::Result<()> {
    let mut sims: Vec<SimController> = controllers.iter().map(|(_, c)| c.clone()).collect();
    let reports = antisway_sweep::sim_eval::tabulate_schedules(&mut sims, grid)
        .map_err(|e| anyhow::anyhow!("`fuzzy_surface_grid`: {e}"))?;
    for ((label, c), (sim, report)) in controllers.iter_mut().zip(sims.into_iter().zip(reports)) {
        *c = sim;
        if let Some(err) = report {
            eprintln!(
                "{label}: fuzzy schedule tabulated on {grid} × {grid} points; largest error vs the exact engine: ΔKp {:.2e}, ΔKi {:.2e}, ΔKd {:.2e}",
                err[0], err[1], err[2]
            );
        }
    }
    Ok(())
}

/// Reads and checks a spec, its base scenario and its controllers, with `edits` (the
/// command line's overrides of `command`) in place of the spec's own settings.
pub fn load_with(spec_path: &Path, edits: &[SpecEdit], command: &str) -> anyhow::Result<Loaded> {
    let text = std::fs::read_to_string(spec_path)
        .with_context(|| format!("reading {}", spec_path.display()))?;
    let own = text;
    // Parse once without the parameter check to find the base scenario, then check fully.
    let (text, loose) = read_edited(
        &spec_path.display().to_string(),
        &own,
        edits,
        |e| edit_spec(&own, spec_path, e, command),
        |t| Ok((t.to_string(), SweepSpec::parse_unchecked(t)?)),
        |t| {
            toml::from_str::<SweepSpec>(t)
                .err()
                .map(|e| antisway_model::plain_toml_message(e.message()))
        },
    )?;
    let base_dir = base_dir(spec_path, loose.base_dir.as_deref());
    if loose.base_dir.is_some() && !base_dir.is_dir() {
        bail!(
            "in {}: `base_dir`: {} is not a directory (relative to the spec's own directory); name the directory the spec's relative file names start from, or remove the key",
            spec_path.display(),
            base_dir.display()
        );
    }
    let (base, scenario_dir) = load_base(&loose.scenario, &base_dir)?;
    let (robot, traj) = robot_and_trajectory(&base, &scenario_dir)?;
    let evaluator = SimEvaluator::new(base, robot, traj)
        .map_err(|e| anyhow::anyhow!("`scenario = \"{}\"`: {e}", loose.scenario))?;
    let spec = SweepSpec::from_toml(&text, &evaluator.parameters())
        .with_context(|| format!("in {}", spec_path.display()))?;
    evaluator
        .check_spec(&spec)
        .map_err(|e| anyhow::anyhow!("in {}: {e}", spec_path.display()))?;
    let mut controllers = spec
        .controllers
        .iter()
        .map(|c| Ok((c.clone(), load_controller(c, &base_dir)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    // Two spellings of one controller (`none.toml` and `none`) ran it twice. (Controllers
    // reading a fuzzy file are compared by their settings only, so they are left alone.)
    for (i, (a, ca)) in controllers.iter().enumerate() {
        if let Some((b, _)) = controllers[..i]
            .iter()
            .find(|(_, cb)| cb.config == ca.config && cb.engine.is_none() && ca.engine.is_none())
        {
            anyhow::bail!(
                "in {}: `controllers`: `{b}` and `{a}` are the same controller (the same kind and settings); list it once",
                spec_path.display()
            );
        }
    }
    if let Some(grid) = spec.fuzzy_surface_grid {
        let scheduled = controllers
            .iter()
            .any(|(_, c)| c.config.kind.needs_schedule());
        if !scheduled && command == "antisway sweep" {
            // (It was passed over without a word.)
            eprintln!(
                "note: {}: `fuzzy_surface_grid` is not used: no controller of this sweep schedules its gains from a fuzzy system",
                spec_path.display()
            );
        }
        compile_surfaces(&mut controllers, grid)?;
    }
    Ok(Loaded {
        text,
        spec,
        evaluator,
        controllers,
        base_dir,
    })
}

/// Prints the per-controller table of an aggregate.
pub fn print_table(a: &Aggregate) {
    // The label column fits the longest label (a controller file's path can be long).
    let w = a
        .controllers
        .iter()
        .map(|c| c.controller.chars().count())
        .max()
        .unwrap_or(0)
        .max(28);
    println!(
        "{:<w$} {:>6} {:>9} {:>9} {:>9} {:>9} {:>9}  limit-crossing rate (95 % CI), limit {} mm",
        "controller",
        "runs",
        "p50 mm",
        "p90 mm",
        "p95 mm",
        "p99 mm",
        "max mm",
        super::num(a.safety.max_peak_offset_mm)
    );
    for c in &a.controllers {
        let q = &c.peak_offset_mm;
        println!(
            "{:<w$} {:>6} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3}  {:.4} [{:.4}, {:.4}]",
            c.controller,
            c.runs,
            q.p50,
            q.p90,
            q.p95,
            q.p99,
            q.max,
            c.limit_crossing_rate,
            c.limit_crossing_rate_ci95[0],
            c.limit_crossing_rate_ci95[1]
        );
    }
    // What drives each controller's peak, strongest first (aggregate.json has them all).
    if a.controllers
        .iter()
        .any(|c| !c.peak_offset_rank_correlation.is_empty())
    {
        let runs = a.controllers.iter().map(|c| c.runs).max().unwrap_or(0);
        println!(
            "what drives peak |δ| (Spearman's ρ with each sampled parameter, strongest three; \
             |ρ| below about {:.2} = 2/√{runs} is noise):",
            2.0 / (runs.max(1) as f64).sqrt()
        );
        for c in &a.controllers {
            let top: Vec<String> = c
                .strongest_correlations()
                .iter()
                .take(3)
                .map(|(n, rho)| format!("{n} {rho:+.2}"))
                .collect();
            println!("  {:<w$} {}", c.controller, top.join(", "));
        }
    }
    print_paired(a, w);
    // A whole crossing: which arm's crossing gave the peak (samples.csv has each run's).
    if a.controllers.iter().any(|c| c.phases.is_some()) {
        println!("each arm's crossing (p50 / p99 of peak |δ|, mm; runs peaking in the forearm's):");
        for c in &a.controllers {
            if let Some(p) = &c.phases {
                println!(
                    "  {:<w$} rear arm's {:.3} / {:.3}, forearm's {:.3} / {:.3}; {} of {}",
                    c.controller,
                    p.rear_phase_peak_offset_mm.p50,
                    p.rear_phase_peak_offset_mm.p99,
                    p.forearm_phase_peak_offset_mm.p50,
                    p.forearm_phase_peak_offset_mm.p99,
                    p.runs_peaking_in_forearm_phase,
                    c.runs
                );
            }
        }
    }
    // Said on screen, not only in the files: such runs' metrics are less exact.
    for c in &a.controllers {
        if c.runs_with_unresolved_events > 0 {
            println!(
                "warning: {} of {} runs of {} had friction events the simulator could not all locate \
                 (samples.csv column unresolved_events); their metrics are less exact",
                c.runs_with_unresolved_events, c.runs, c.controller
            );
        }
    }
}

/// Each controller against the one with the lowest p99 of peak |δ|, sample by sample
/// (aggregate.json's `paired` has every pair).
fn print_paired(a: &Aggregate, w: usize) {
    let Some(best) = a
        .controllers
        .iter()
        .min_by(|x, y| x.peak_offset_mm.p99.total_cmp(&y.peak_offset_mm.p99))
    else {
        return;
    };
    if a.paired.is_empty() {
        return;
    }
    println!(
        "sample by sample against {} (the lowest p99; same scenarios and noise): lower in, \
         median of the difference in peak |δ| [95 % CI] mm, sign test p",
        best.controller
    );
    for c in a
        .controllers
        .iter()
        .filter(|c| c.controller != best.controller)
    {
        // The pair as (c, best), turned round if it was stored as (best, c).
        let Some(p) = a.paired.iter().find_map(|p| {
            if p.controller == c.controller && p.against == best.controller {
                Some((
                    p.lower,
                    p.median_difference_mm,
                    p.median_difference_ci95_mm,
                    p,
                ))
            } else if p.controller == best.controller && p.against == c.controller {
                let ci = p.median_difference_ci95_mm.map(|[lo, hi]| [-hi, -lo]);
                Some((p.higher, -p.median_difference_mm, ci, p))
            } else {
                None
            }
        }) else {
            continue;
        };
        let (lower, median, ci, pair) = p;
        let ci = ci.map_or("–".to_string(), |[lo, hi]| {
            format!("[{lo:+.3}, {hi:+.3}]")
        });
        let pv = if pair.sign_test_p < 1e-16 {
            "< 1e-16".to_string()
        } else {
            format!("{:.2e}", pair.sign_test_p)
        };
        println!(
            "  {:<w$} lower in {lower} of {}, {median:+.3} {ci}, p {pv}",
            c.controller, pair.samples
        );
    }
}

/// The figures, then a note naming the earlier run's files that were removed from `out`
/// and not written again (an old shard's shard.json, a figure this sweep does not draw).
fn figures(result: &SweepResult, out: &Path) -> anyhow::Result<()> {
    if result.aggregate.is_some() {
        antisway_sweep::figures::write(result, out)?;
    }
    let gone: Vec<String> = result
        .replaced
        .iter()
        .filter(|p| !p.exists())
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    if !gone.is_empty() {
        eprintln!(
            "note: removed an earlier run's {} from {} (this run does not write them; a directory holds one run's results)",
            gone.join(", "),
            out.display()
        );
    }
    Ok(())
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(Merge::Merge { dirs, out }) = args.merge {
        let result = antisway_sweep::merge(&dirs, &out)?;
        figures(&result, &out)?;
        if let Some(a) = &result.aggregate {
            print_table(a);
        }
        println!("merged {} shards into {}", dirs.len(), out.display());
        return Ok(());
    }
    let spec_path = args
        .spec
        .context("name the sweep spec: antisway sweep SPEC.toml")?;
    use_jobs(args.jobs)?;
    let shard = match &args.shard {
        Some(s) => s.parse::<Shard>()?,
        None => Shard::WHOLE,
    };
    let loaded = load_with(&spec_path, &args.overrides.edits()?, "antisway sweep")?;
    if loaded.spec.optimize.is_some() {
        // A spec may serve both commands; say which part this one runs.
        eprintln!(
            "note: {}: its [optimize] section is read by `antisway optimize`; this sweep runs `samples` = {} of each of `controllers`",
            spec_path.display(),
            loaded.spec.samples
        );
    }
    let stem = spec_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    let out = match (&args.out, shard.count) {
        (Some(o), _) => o.clone(),
        (None, 1) => PathBuf::from("out").join(format!("sweep-{stem}")),
        (None, _) => PathBuf::from("out")
            .join(format!("sweep-{stem}"))
            .join(format!("shard-{}-of-{}", shard.index, shard.count)),
    };
    let options = RunOptions {
        jobs: args.jobs,
        progress: !args.quiet,
    };
    let range = shard.range(loaded.spec.samples);
    if range.is_empty() {
        eprintln!(
            "note: shard {shard} has no samples (N = {} exceeds samples = {}); writing an empty shard",
            shard.count, loaded.spec.samples
        );
    }
    let runs = (range.end - range.start) * loaded.controllers.len() as u64;
    let t0 = std::time::Instant::now();
    let result = antisway_sweep::sweep_to_dir(
        &loaded.text,
        &loaded.spec,
        &loaded.evaluator,
        &loaded.controllers,
        shard,
        options,
        &out,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    eprintln!(
        "{runs} runs ({} samples × {} controllers) in {wall:.2} s: {:.0} runs/s on {} threads",
        range.end - range.start,
        loaded.controllers.len(),
        runs as f64 / wall.max(1e-9),
        args.jobs.unwrap_or_else(rayon_threads)
    );
    figures(&result, &out)?;
    match &result.aggregate {
        Some(a) => {
            print_table(a);
            println!("wrote {}/samples.csv, aggregate.json and figures", out.display());
        }
        None => println!(
            "wrote shard {shard} (samples {}..{}) to {}; combine all shards with `antisway sweep merge DIR… --out DIR`",
            range.start,
            range.end,
            out.display()
        ),
    }
    Ok(())
}

/// Most worker threads `--jobs` may ask for (its parser refuses more, and 0).
pub const MAX_JOBS: usize = 1024;

/// Applies `--jobs N` to every parallel step of the command (the fuzzy tables built while
/// loading as well as the runs); N is from 1 to [`MAX_JOBS`], as `--jobs` parses it.
pub fn use_jobs(jobs: Option<usize>) -> anyhow::Result<()> {
    let Some(n) = jobs else {
        return Ok(());
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| anyhow::anyhow!("--jobs {n}: cannot start the thread pool: {e}"))
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}
