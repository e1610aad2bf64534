//! One module per subcommand: argument parsing and output formatting only.

// Before the modules: a `macro_rules!` is in scope for the modules declared after it.
/// Appends a line to the output buffer; `emit` prints it at once, so a closed pipe
/// (`antisway … | head`) ends the command quietly instead of panicking in `println!`.
macro_rules! outln {
    ($o:expr) => {
        $o.push('\n')
    };
    ($o:expr, $($t:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($o, $($t)*);
    }};
}

/// Writes the buffered output to stdout; a reader that went away is not an error.
pub(crate) fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}

pub mod analyze;
pub mod board_sim;
pub mod calibrate;
pub mod compare;
pub mod controller_ref;
pub mod fis;
pub mod hil;
pub mod link_args;
pub mod mjcf;
pub mod optimize;
pub mod pil;
pub mod reproduce;
pub mod robot;
pub mod scan;
pub mod simulate;
pub mod statics;
pub mod sweep;
pub mod tune;

/// A number for a message: e-notation where plain would print hundreds of digits (1e308)
/// or of zeros (1e-320), see `antisway_sim::readable_number`.
pub fn num(v: f64) -> String {
    antisway_sim::readable_number(v, None)
}

/// A clap value parser for a whole number from `min` to `max`, with one message for every
/// way to miss it — a negative number, a fraction, a word, a number beyond the range —
/// that names the range the command really takes (clap's own integer parsers answered
/// `-1` with "invalid digit" and gave each limit in its own integer type).
pub fn count<T>(
    min: u64,
    max: u64,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
{
    move |s: &str| {
        let expected = || format!("expected a whole number from {min} to {max}");
        match s.trim().parse::<i128>() {
            Ok(v) if v >= i128::from(min) && v <= i128::from(max) => {
                T::try_from(v as u64).map_err(|_| expected())
            }
            _ => Err(expected()),
        }
    }
}

/// The largest integer a TOML file holds: the limit of any count or seed an option writes
/// into a spec.
pub const TOML_MAX: u64 = i64::MAX as u64;

/// A controller's build error with the controller named once: the experiments' controller
/// errors already say "controller `NAME`: …" (a context adding it again said it twice),
/// other errors get the name added.
pub fn controller_error(
    cfg: &antisway_control::ControllerConfig,
) -> impl Fn(antisway_experiments::ExperimentError) -> anyhow::Error + '_ {
    move |e| match e {
        e @ antisway_experiments::ExperimentError::Controller { .. } => e.into(),
        e => anyhow::Error::new(e).context(format!("controller `{}`", cfg.display_name())),
    }
}

/// The files of one simulated run in its directory, and of a comparison of controllers.
pub const RUN_FILES: [&str; 4] = ["run.csv", "summary.json", "run.png", "run.svg"];
pub const COMPARISON_FILES: [&str; 4] =
    ["compare.csv", "compare.json", "compare.png", "compare.svg"];

/// Removes the files `names` of the other kind of output (`what`: whose they are) that an
/// earlier command left in `dir`, with a note: a directory holds one command's results (a
/// single run into a comparison's directory left the comparison's table and figure beside
/// it, describing other runs).
pub fn remove_earlier(dir: &std::path::Path, names: &[&str], what: &str) -> anyhow::Result<()> {
    let found: Vec<&str> = names
        .iter()
        .copied()
        .filter(|n| dir.join(n).is_file())
        .collect();
    for n in &found {
        let p = dir.join(n);
        std::fs::remove_file(&p).map_err(|e| anyhow::anyhow!("removing {}: {e}", p.display()))?;
    }
    if !found.is_empty() {
        eprintln!(
            "note: removed {what} {} from {} (an earlier command's; this one does not write them)",
            found.join(", "),
            dir.display()
        );
    }
    Ok(())
}

/// Before a single run is written into `dir`: removes an earlier comparison's table and
/// figures there ([`remove_earlier`]) and the run directories its table names, `dir/LABEL/`,
/// those that hold nothing but a run's files (a single run had left them beside its own).
pub fn remove_earlier_comparison(dir: &std::path::Path) -> anyhow::Result<()> {
    let table = dir.join(COMPARISON_FILES[0]);
    let mut removed = vec![];
    if table.is_file() {
        let labels: Vec<String> = csv::Reader::from_path(&table)
            .map(|mut r| {
                r.records()
                    .filter_map(|row| row.ok()?.get(0).map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        for label in labels {
            // A label is one path component (`compare::labels` makes them so).
            let plain =
                !label.is_empty() && label != "." && label != ".." && !label.contains(['/', '\\']);
            let d = dir.join(&label);
            if !plain || !d.is_dir() {
                continue;
            }
            let only_run_files = std::fs::read_dir(&d).is_ok_and(|entries| {
                entries.into_iter().all(|e| {
                    e.is_ok_and(|e| {
                        e.file_type().is_ok_and(|t| t.is_file())
                            && RUN_FILES.iter().any(|n| e.file_name() == *n)
                    })
                })
            });
            if only_run_files {
                std::fs::remove_dir_all(&d)
                    .map_err(|e| anyhow::anyhow!("removing {}: {e}", d.display()))?;
                removed.push(format!("{label}/"));
            }
        }
    }
    if !removed.is_empty() {
        eprintln!(
            "note: removed a comparison's run directories {} from {} (an earlier command's; this one does not write them)",
            removed.join(", "),
            dir.display()
        );
    }
    remove_earlier(dir, &COMPARISON_FILES, "a comparison's")
}

/// The text of the file `path`; `what` says what it should be ("a robot file: UTF-8
/// TOML"). A file that is not UTF-8 is named as not a text file (the OS said "stream did
/// not contain valid UTF-8").
pub fn read_text(path: &std::path::Path, what: &str) -> anyhow::Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::InvalidData {
            anyhow::anyhow!("{} is not a text file; {what}", path.display())
        } else {
            anyhow::anyhow!("reading {}: {e}", path.display())
        }
    })
}

/// Makes the output directory `dir` (and its parents), saying plainly when `dir` is a file
/// (the OS said only "File exists").
pub fn make_out_dir(dir: &std::path::Path) -> anyhow::Result<()> {
    if dir.exists() && !dir.is_dir() {
        anyhow::bail!(
            "--out {}: is a file, not a directory; name a directory (it is made if missing)",
            dir.display()
        );
    }
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))
}

/// Output files named after things a user wrote (a fuzzy variable's name, a controller's
/// label): each name as a file-name part that stays inside the output directory.
#[derive(Default)]
pub struct FileNames {
    used: std::collections::HashSet<String>,
}

impl FileNames {
    /// `prefix` + `name` with every character but letters, digits, `-` and `_` written as
    /// `_` (so `/`, `..` and spaces cannot leave or split the directory), made unique among
    /// this set's names by a `-2`, `-3`… Says on stderr when the name had to change.
    pub fn name(&mut self, prefix: &str, name: &str, what: &str) -> String {
        let part: String = name
            .chars()
            .map(|c| {
                if c.is_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        let base = format!("{prefix}{part}");
        let mut file = base.clone();
        let mut k = 1;
        while !self.used.insert(file.clone()) {
            k += 1;
            file = format!("{base}-{k}");
        }
        if part != name || k > 1 {
            eprintln!("note: {what} `{name}` is written as {file} (a file name of its own)");
        }
        file
    }
}

#[cfg(test)]
mod tests {
    use super::FileNames;

    #[test]
    fn names_stay_inside_the_directory_and_apart() {
        let mut f = FileNames::default();
        assert_eq!(f.name("mf_", "dKp", "input"), "mf_dKp");
        assert_eq!(f.name("mf_", "/../../x", "input"), "mf________x");
        assert_eq!(f.name("mf_", "a b", "input"), "mf_a_b");
        assert_eq!(f.name("mf_", "a/b", "input"), "mf_a_b-2");
        assert_eq!(f.name("mf_", "Δe", "input"), "mf_Δe");
    }
}
