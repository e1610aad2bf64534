//! Running a sweep in parallel, writing its directory, and merging shards.

use std::io::IsTerminal;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::aggregate::{aggregate, Aggregate};
use crate::error::SweepError;
use crate::evaluate::Evaluate;
use crate::record::{read_csv, write_csv, Header, Record};
use crate::sample::{draw, Sample};
use crate::seed::name_hash;
use crate::shard::Shard;
use crate::spec::SweepSpec;

/// How to run a sweep (none of this changes its results).
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// Worker threads; None uses all cores.
    pub jobs: Option<usize>,
    /// Report progress on stderr: a bar on a terminal, a line at each tenth elsewhere ([`Progress`]).
    pub progress: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            jobs: None,
            progress: true,
        }
    }
}

/// Runs `f` on a pool of `jobs` threads (or the global pool).
pub fn with_threads<T: Send>(
    jobs: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, SweepError> {
    match jobs {
        None => Ok(f()),
        Some(0) => Err(SweepError::ThreadPool("--jobs must be at least 1".into())),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(f))
            .map_err(|e| SweepError::ThreadPool(e.to_string())),
    }
}

/// Draws the samples with indices `range` of a sweep with seed `seed`.
pub fn draw_samples(spec: &SweepSpec, seed: u64, range: Range<u64>) -> Vec<Sample> {
    range.map(|i| draw(spec, seed, i)).collect()
}

/// The CSV header for a spec.
pub fn header(spec: &SweepSpec) -> Header {
    Header {
        parameters: spec.parameters.keys().cloned().collect(),
        phase_columns: false,
    }
}

/// Builds the scenario of every sample, in parallel.
pub fn prepare_samples<E: Evaluate>(
    evaluator: &E,
    samples: &[Sample],
    jobs: Option<usize>,
) -> Result<Vec<E::Scenario>, SweepError> {
    with_threads(jobs, || {
        samples
            .par_iter()
            .map(|s| {
                evaluator
                    .prepare(s)
                    .map_err(|message| SweepError::Scenario {
                        sample: s.index,
                        message,
                        values: s
                            .values
                            .iter()
                            .map(|(n, v)| format!("{n} = {}", crate::record::readable_value(v)))
                            .collect::<Vec<_>>()
                            .join(", "),
                    })
            })
            .collect::<Result<Vec<E::Scenario>, SweepError>>()
    })?
}

/// Draws and prepares the samples `range` of seed `seed`, 4 096 at a time, and discards
/// them: Err names the first sample that cannot be simulated.
pub fn check_samples<E: Evaluate>(
    evaluator: &E,
    spec: &SweepSpec,
    seed: u64,
    range: Range<u64>,
    jobs: Option<usize>,
) -> Result<(), SweepError> {
    let mut start = range.start;
    while start < range.end {
        let end = range.end.min(start + 4096);
        let all = draw_samples(spec, seed, start..end);
        prepare_samples(evaluator, &all, jobs)?;
        start = end;
    }
    Ok(())
}

/// Samples prepared at a time by [`run_samples`]: a prepared scenario holds its model, and
/// a model that has run keeps its tabulated inputs (about 1.6 MB for a 41 s crossing), so a
/// sweep of 10 000 samples prepared at once would hold 16 GB. 512 samples × the controllers
/// are still hundreds of jobs per batch for the threads to share.
pub const PREPARE_BATCH: usize = 512;

/// Runs every sample under every controller, in parallel; records come back sample-major,
/// in controller order, whatever the number of threads. Samples are prepared and run in
/// batches of [`PREPARE_BATCH`] so that memory does not grow with the sweep.
pub fn run_samples<E: Evaluate>(
    spec: &SweepSpec,
    evaluator: &E,
    controllers: &[(String, E::Controller)],
    samples: &[Sample],
    options: RunOptions,
) -> Result<Vec<Record>, SweepError> {
    let bar = progress_bar(samples.len() * controllers.len(), options.progress);
    let mut records = Vec::with_capacity(samples.len() * controllers.len());
    for batch in samples.chunks(PREPARE_BATCH) {
        let scenarios = prepare_samples(evaluator, batch, options.jobs)?;
        records.extend(run_jobs(
            spec,
            evaluator,
            controllers,
            batch,
            &scenarios,
            options,
            &bar,
        )?);
    }
    bar.finish();
    Ok(records)
}

/// [`run_samples`] on scenarios already prepared (`scenarios[i]` belongs to `samples[i]`).
pub fn run_prepared<E: Evaluate>(
    spec: &SweepSpec,
    evaluator: &E,
    controllers: &[(String, E::Controller)],
    samples: &[Sample],
    scenarios: &[E::Scenario],
    options: RunOptions,
) -> Result<Vec<Record>, SweepError> {
    let bar = progress_bar(samples.len() * controllers.len(), options.progress);
    let records = run_jobs(
        spec,
        evaluator,
        controllers,
        samples,
        scenarios,
        options,
        &bar,
    )?;
    bar.finish();
    Ok(records)
}

fn progress_bar(total: usize, progress: bool) -> Progress {
    Progress::new("sweep", total, progress, "runs")
}

/// Progress of a command that runs many crossings, on stderr. On a terminal it is a bar; on
/// anything else (a batch job's log under Slurm or GNU parallel, where a redrawn bar would be
/// noise and indicatif draws nothing) it is one line at each tenth of the work, so that a log
/// shows the sweep moving. Nothing at all when `enabled` is false (`--quiet`).
pub struct Progress {
    bar: ProgressBar,
    lines: Option<ProgressLines>,
}

/// The log-line form of [`Progress`].
struct ProgressLines {
    what: String,
    units: String,
    total: usize,
    done: AtomicUsize,
    start: Instant,
}

impl Progress {
    /// Progress over `total` `units` of work, reported as `what` in log lines.
    pub fn new(what: &str, total: usize, enabled: bool, units: &str) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = if enabled && terminal {
            ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        bar.set_style(
            ProgressStyle::with_template(&format!(
                "{{bar:40}} {{pos}}/{{len}} {units}, {{per_sec}}, eta {{eta}}"
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let lines = (enabled && !terminal && total > 0).then(|| ProgressLines {
            what: what.to_owned(),
            units: units.to_owned(),
            total,
            done: AtomicUsize::new(0),
            start: Instant::now(),
        });
        Progress { bar, lines }
    }

    /// One more unit done (from any thread).
    pub fn inc(&self) {
        self.bar.inc(1);
        if let Some(l) = &self.lines {
            let done = l.done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(line) = l.line_at(done, l.start.elapsed().as_secs_f64()) {
                eprintln!("{line}");
            }
        }
    }

    /// Clears the bar (the log lines stay).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl ProgressLines {
    /// The line to log when the `done`-th unit finishes after `elapsed` seconds: one as the
    /// work passes each tenth of `total`, none in between.
    fn line_at(&self, done: usize, elapsed: f64) -> Option<String> {
        let tenth = |n: usize| n.saturating_mul(10) / self.total;
        if done == 0 || done > self.total || tenth(done) == tenth(done - 1) {
            return None;
        }
        let rate = done as f64 / elapsed.max(1e-9);
        let left = (self.total - done) as f64 / rate;
        Some(format!(
            "{}: {done}/{} {} ({} %), {elapsed:.1} s, {rate:.0} {}/s, about {left:.0} s left",
            self.what,
            self.total,
            self.units,
            done * 100 / self.total,
            self.units
        ))
    }
}

/// Every (sample, controller) job of `samples`, in parallel, sample-major.
fn run_jobs<E: Evaluate>(
    spec: &SweepSpec,
    evaluator: &E,
    controllers: &[(String, E::Controller)],
    samples: &[Sample],
    scenarios: &[E::Scenario],
    options: RunOptions,
    bar: &Progress,
) -> Result<Vec<Record>, SweepError> {
    let nc = controllers.len();
    let total = samples.len() * nc;
    let run = || {
        (0..total)
            .into_par_iter()
            .map(|job| {
                let sample = &samples[job / nc];
                let (label, controller) = &controllers[job % nc];
                let err = |message: String| SweepError::Run {
                    sample: sample.index,
                    controller: label.clone(),
                    message,
                };
                let m = evaluator
                    .evaluate(&scenarios[job / nc], controller)
                    .map_err(err)?;
                if !m.is_finite() {
                    return Err(err(format!("the run gave a non-finite metric: {m:?}")));
                }
                bar.inc();
                Ok(Record::new(sample, label, &m, &spec.safety))
            })
            .collect::<Result<Vec<Record>, SweepError>>()
    };
    with_threads(options.jobs, run)?
}

/// `shard.json`: which slice of which sweep a directory holds.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShardManifest {
    pub shard: String,
    pub index: u64,
    pub count: u64,
    pub first_sample: u64,
    pub end_sample: u64,
    /// FNV-1a of the spec's text: shards of different specs must not be merged.
    pub spec_fnv64: String,
}

/// What a finished sweep directory holds.
#[derive(Debug)]
pub struct SweepResult {
    pub spec: SweepSpec,
    pub header: Header,
    pub records: Vec<Record>,
    /// Present for a whole (or merged) sweep, absent for a shard.
    pub aggregate: Option<Aggregate>,
    /// An earlier run's files removed from the output directory before this one wrote its
    /// own ([`earlier_outputs`]), for the caller to report.
    pub replaced: Vec<std::path::PathBuf>,
}

fn write_file(path: &Path, text: &str) -> Result<(), SweepError> {
    std::fs::write(path, text).map_err(|e| SweepError::io(path, e))
}

fn spec_fnv(text: &str) -> String {
    format!("{:016x}", name_hash(text))
}

/// Runs shard `shard` of a sweep and writes its directory: `samples.csv` and `spec.toml`,
/// plus `aggregate.json` for a whole sweep or `shard.json` for a slice.
pub fn sweep_to_dir<E: Evaluate>(
    spec_text: &str,
    spec: &SweepSpec,
    evaluator: &E,
    controllers: &[(String, E::Controller)],
    shard: Shard,
    options: RunOptions,
    out: &Path,
) -> Result<SweepResult, SweepError> {
    // A spec built in code (its fields are public) gets the checks a spec file gets.
    spec.validate(&evaluator.parameters())?;
    let range = shard.range(spec.samples);
    // Before the runs, so that an unusable --out does not waste them.
    make_out_dir(out)?;
    let replaced = remove_earlier_outputs(out)?;
    // Check every sample of the sweep (a shard: not only its own), so that a bad draw stops
    // the sweep, or all shards, at its start rather than hours into the runs: a whole sweep
    // used to prepare its samples batch by batch as it ran them, and fail on sample k.
    // Preparing costs ~1 % of running.
    check_samples(evaluator, spec, spec.seed, 0..spec.samples, options.jobs)?;
    let samples = draw_samples(spec, spec.seed, range.clone());
    let records = run_samples(spec, evaluator, controllers, &samples, options)?;
    let mut header = header(spec);
    header.phase_columns = records.iter().any(|r| r.phase_peaks_mm.is_some());
    write_csv(&out.join("samples.csv"), &header, &records)?;
    write_file(&out.join("spec.toml"), spec_text)?;
    let aggregate = if shard.count == 1 {
        let a = aggregate(spec, &records);
        write_aggregate(out, &a)?;
        Some(a)
    } else {
        let m = ShardManifest {
            shard: shard.to_string(),
            index: shard.index,
            count: shard.count,
            first_sample: range.start,
            end_sample: range.end,
            spec_fnv64: spec_fnv(spec_text),
        };
        let json =
            serde_json::to_string_pretty(&m).map_err(|e| SweepError::data(out, e.to_string()))?;
        write_file(&out.join("shard.json"), &(json + "\n"))?;
        None
    };
    Ok(SweepResult {
        spec: spec.clone(),
        header,
        records,
        aggregate,
        replaced,
    })
}

/// The files of an earlier sweep, shard or merge found in `dir`: the names this crate writes
/// there (`samples.csv`, `spec.toml`, `aggregate.json`, `shard.json` and the figures). A
/// run removes them before it writes its own, so that a directory holds one run's results:
/// an earlier shard's `shard.json` beside a whole sweep made `sweep merge` read the sweep as
/// that shard, and a figure a new sweep does not draw stayed from the old one.
pub fn earlier_outputs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut names: Vec<String> = ["samples.csv", "spec.toml", "aggregate.json", "shard.json"]
        .map(String::from)
        .into();
    for f in crate::figures::FIGURES {
        names.push(format!("{f}.png"));
        names.push(format!("{f}.svg"));
    }
    names
        .into_iter()
        .map(|n| dir.join(n))
        .filter(|p| p.is_file())
        .collect()
}

/// Removes [`earlier_outputs`] from `out`; returns what it removed.
fn remove_earlier_outputs(out: &Path) -> Result<Vec<std::path::PathBuf>, SweepError> {
    let found = earlier_outputs(out);
    for f in &found {
        std::fs::remove_file(f).map_err(|e| SweepError::io(f, e))?;
    }
    Ok(found)
}

/// Makes the output directory `out` (the `--out` option), or says why it cannot.
pub fn make_out_dir(out: &Path) -> Result<(), SweepError> {
    if out.exists() && !out.is_dir() {
        return Err(SweepError::data(
            out,
            "--out is a file, not a directory; name a directory (it is made if missing)",
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| {
        SweepError::data(
            out,
            format!(
                "cannot make the output directory (--out): {e}; name a directory that can be made"
            ),
        )
    })
}

fn write_aggregate(out: &Path, a: &Aggregate) -> Result<(), SweepError> {
    let json = serde_json::to_string_pretty(a).map_err(|e| SweepError::data(out, e.to_string()))?;
    write_file(&out.join("aggregate.json"), &(json + "\n"))
}

/// Merges shard directories (any order) into `out`, giving the same `samples.csv`,
/// `aggregate.json` and `spec.toml` as the unsharded sweep.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepResult, SweepError> {
    if dirs.is_empty() {
        return Err(SweepError::Merge(
            "name the shard directories to merge".into(),
        ));
    }
    // Writing into a shard's directory would overwrite the data being merged.
    if let Ok(o) = std::fs::canonicalize(out) {
        if let Some(d) = dirs
            .iter()
            .find(|d| std::fs::canonicalize(d).is_ok_and(|d| d == o))
        {
            return Err(SweepError::Merge(format!(
                "--out {} is one of the shard directories ({}); write the merged sweep elsewhere",
                out.display(),
                d.display()
            )));
        }
    }
    let mut parts = Vec::new();
    for d in dirs {
        let mpath = d.join("shard.json");
        if !d.is_dir() {
            return Err(SweepError::Merge(format!(
                "{} {}; name the directories the shards were written to",
                d.display(),
                if d.exists() {
                    "is a file, not a shard directory"
                } else {
                    "does not exist"
                }
            )));
        }
        if !mpath.is_file() {
            return Err(SweepError::Merge(format!(
                "{} is not a shard directory (it has no shard.json; `antisway sweep SPEC --shard K/N` writes one); name the directories the shards were written to",
                d.display()
            )));
        }
        let text = std::fs::read_to_string(&mpath).map_err(|e| SweepError::io(&mpath, e))?;
        let m: ShardManifest =
            serde_json::from_str(&text).map_err(|e| SweepError::data(&mpath, e.to_string()))?;
        m.check().map_err(|e| SweepError::data(&mpath, e))?;
        let spath = d.join("spec.toml");
        let spec_text = std::fs::read_to_string(&spath).map_err(|e| SweepError::io(&spath, e))?;
        if spec_fnv(&spec_text) != m.spec_fnv64 {
            return Err(SweepError::data(
                &spath,
                "spec.toml was changed after the shard ran",
            ));
        }
        let (header, records) = read_csv(&d.join("samples.csv"))?;
        parts.push((d.clone(), m, spec_text, header, records));
    }
    parts.sort_by_key(|p| p.1.index);
    let (first_dir, m0, spec_text, header, _) = &parts[0];
    let count = m0.count;
    for (d, m, t, h, _) in &parts {
        if m.count != count {
            return Err(SweepError::Merge(format!(
                "{} is shard {} but {} is shard {}: all shards must come from the same N",
                d.display(),
                m.shard,
                first_dir.display(),
                m0.shard
            )));
        }
        // (A shard's phase columns follow its runs; an empty shard has none.)
        if t != spec_text || h.parameters != header.parameters {
            return Err(SweepError::Merge(format!(
                "{} ran a different spec than {}{}",
                d.display(),
                first_dir.display(),
                first_difference(spec_text, t)
            )));
        }
    }
    let indices: Vec<u64> = parts.iter().map(|p| p.1.index).collect();
    if let Some(w) = indices.windows(2).find(|w| w[0] == w[1]) {
        return Err(SweepError::Merge(format!(
            "shard {}/{count} was given twice",
            w[0]
        )));
    }
    // (`indices` is sorted.) At most ten named: a count of 10⁵ would make a 1 MB message.
    let mut missing = (1..=count).filter(|k| indices.binary_search(k).is_err());
    let named: Vec<String> = missing
        .by_ref()
        .take(10)
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !named.is_empty() {
        let more = missing.count();
        return Err(SweepError::Merge(format!(
            "shards missing: {}{}",
            named.join(", "),
            if more > 0 {
                format!(", and {more} more")
            } else {
                String::new()
            }
        )));
    }
    let spec: SweepSpec = toml::from_str(spec_text)
        .map_err(|e| SweepError::data(first_dir.join("spec.toml"), e.to_string()))?;
    spec.validate(&header.parameters)?;
    let mut records = Vec::new();
    for (d, m, _, _, rs) in &parts {
        let shard = Shard {
            index: m.index,
            count,
        };
        let range = shard.range(spec.samples);
        let expected = (range.end - range.start) as usize * spec.controllers.len();
        if (m.first_sample, m.end_sample) != (range.start, range.end)
            || rs.len() != expected
            || rs.iter().any(|r| !range.contains(&r.sample))
        {
            return Err(SweepError::Merge(format!(
                "{} does not hold the whole of shard {} (expected {} runs of samples {}..{})",
                d.display(),
                m.shard,
                expected,
                range.start,
                range.end
            )));
        }
        check_shard_records(&spec, range, rs).map_err(|e| {
            SweepError::data(
                d.join("samples.csv"),
                format!("{e}; samples.csv was changed after the shard ran — run the shard again"),
            )
        })?;
        records.extend(rs.iter().cloned());
    }
    make_out_dir(out)?;
    let replaced = remove_earlier_outputs(out)?;
    let mut header = header.clone();
    header.phase_columns = records.iter().any(|r| r.phase_peaks_mm.is_some());
    write_csv(&out.join("samples.csv"), &header, &records)?;
    write_file(&out.join("spec.toml"), spec_text)?;
    let a = aggregate(&spec, &records);
    write_aggregate(out, &a)?;
    Ok(SweepResult {
        spec,
        header,
        records,
        aggregate: Some(a),
        replaced,
    })
}

impl ShardManifest {
    /// The manifest's numbers agree with each other and with its `K/N` label.
    fn check(&self) -> Result<(), String> {
        let label: Shard = self
            .shard
            .parse()
            .map_err(|e: crate::SpecError| format!("`shard`: {e}"))?;
        if (label.index, label.count) != (self.index, self.count) {
            return Err(format!(
                "`shard` says {} but `index`/`count` say {}/{}: the file was edited; run the shard again",
                self.shard, self.index, self.count
            ));
        }
        if self.first_sample > self.end_sample {
            return Err(format!(
                "`first_sample` {} lies after `end_sample` {}: the file was edited; run the shard again",
                self.first_sample, self.end_sample
            ));
        }
        Ok(())
    }
}

/// Where two specs' texts first differ, for the merge's "different spec" error.
fn first_difference(a: &str, b: &str) -> String {
    let (mut la, mut lb) = (a.lines(), b.lines());
    for n in 1.. {
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => continue,
            (None, None) => return String::new(),
            (x, y) => {
                return format!(
                    " (spec.toml line {n}: `{}` against `{}`)",
                    x.unwrap_or("(end of file)"),
                    y.unwrap_or("(end of file)")
                )
            }
        }
    }
    String::new()
}

/// A shard's rows are the ones its sweep writes: sample-major over `range` in the spec's
/// controller order, each with the parameters and seed its index draws, its limit flag
/// that of its metrics, and finite, non-negative metrics.
fn check_shard_records(
    spec: &SweepSpec,
    range: Range<u64>,
    records: &[Record],
) -> Result<(), String> {
    let nc = spec.controllers.len();
    let mut rows = records.iter();
    for index in range {
        let sample = draw(spec, spec.seed, index);
        let parameters: Vec<String> = sample
            .values
            .iter()
            .map(|(_, v)| crate::record::format_value(v))
            .collect();
        for controller in &spec.controllers {
            let Some(r) = rows.next() else {
                return Err(format!("sample {index} has fewer than {nc} rows"));
            };
            let at = format!("the row of sample {index}, controller `{controller}`");
            if r.sample != index || &r.controller != controller {
                return Err(format!(
                    "{at} should come next but sample {}, controller `{}` does (a row is repeated, missing, renamed or moved)",
                    r.sample, r.controller
                ));
            }
            if r.simulation_seed != sample.simulation_seed || r.parameters != parameters {
                return Err(format!(
                    "{at}: its seed or parameters are not those the spec draws for it"
                ));
            }
            let metrics = [
                r.peak_offset_mm,
                r.std_offset_mm,
                r.max_swing_angle_deg,
                r.peak_joint_speed_deg_s,
            ];
            let phases = r.phase_peaks_mm.unwrap_or([0.0; 2]);
            if metrics
                .iter()
                .chain(&phases)
                .any(|x| !(x.is_finite() && *x >= 0.0))
            {
                return Err(format!("{at}: a metric is negative or not finite"));
            }
            let crossed = r.peak_offset_mm > spec.safety.max_peak_offset_mm
                || spec
                    .safety
                    .max_swing_angle_deg
                    .is_some_and(|a| r.max_swing_angle_deg > a);
            if r.limit_crossed != crossed {
                return Err(format!(
                    "{at}: `limit_crossed` is {} but its peak {} mm and swing {}° against the spec's safety limits say {crossed}",
                    r.limit_crossed, r.peak_offset_mm, r.max_swing_angle_deg
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(total: usize) -> ProgressLines {
        ProgressLines {
            what: "sweep".into(),
            units: "runs".into(),
            total,
            done: AtomicUsize::new(0),
            start: Instant::now(),
        }
    }

    /// The units after which a log line is written, for `total` units.
    fn logged(total: usize) -> Vec<usize> {
        let l = lines(total);
        (0..=total + 1)
            .filter(|&n| l.line_at(n, 1.0).is_some())
            .collect()
    }

    #[test]
    fn a_log_line_at_each_tenth_and_at_the_end() {
        assert_eq!(
            logged(40),
            vec![4, 8, 12, 16, 20, 24, 28, 32, 36, 40],
            "one line per tenth of 40 runs"
        );
        // Fewer units than tenths: a line after every unit, the last at the end.
        assert_eq!(logged(3), vec![1, 2, 3]);
        assert_eq!(logged(1), vec![1]);
        // Not a multiple of 10: still ten lines, the last at the end.
        let l = logged(40_001);
        assert_eq!(l.len(), 10);
        assert_eq!(l.last(), Some(&40_001));
    }

    #[test]
    fn a_log_line_says_how_far_and_how_fast() {
        let l = lines(40_000);
        assert_eq!(
            l.line_at(4_000, 10.0).as_deref(),
            Some("sweep: 4000/40000 runs (10 %), 10.0 s, 400 runs/s, about 90 s left")
        );
        assert_eq!(
            l.line_at(40_000, 100.0).as_deref(),
            Some("sweep: 40000/40000 runs (100 %), 100.0 s, 400 runs/s, about 0 s left")
        );
    }
}
