//! A controller named by the user — on a command line or in a sweep spec — the same way in
//! every command: a controller file (the format of `controllers/*.toml`), the name of a file
//! shipped in `controllers/` (with or without `.toml`), or a kind name with its paper defaults.

use std::path::{Path, PathBuf};

use antisway_control::{ControllerConfig, ControllerKind};
use antisway_experiments::controllers::{
    load_controller_file, parse_controller, shipped_controller_files,
};
use anyhow::bail;

/// A resolved controller reference.
pub struct NamedController {
    pub config: ControllerConfig,
    /// Where the controller's own relative file names (`fuzzy.file`) start: the directory
    /// of its file; `controllers/` for a shipped file; none for a kind.
    pub dir: Option<PathBuf>,
}

impl NamedController {
    /// Its settings with a relative `fuzzy.file` made absolute (from its directory), for
    /// callers that build several controllers from one base directory or write the settings
    /// elsewhere (`tune --write`). A file that does not exist is left relative to the current
    /// directory, for the build to report.
    pub fn into_config_with_files_resolved(self) -> ControllerConfig {
        let mut config = self.config;
        if let (Some(f), Some(dir)) = (&config.fuzzy.file, &self.dir) {
            if Path::new(f).is_relative() {
                let joined = dir.join(f);
                let path = std::fs::canonicalize(&joined).unwrap_or(joined);
                config.fuzzy.file = Some(path.display().to_string());
            }
        }
        config
    }

    /// The fuzzy engine its `fuzzy.file` names, read, if it has one and uses it.
    pub fn engine(&self) -> anyhow::Result<Option<antisway_fuzzy::Engine>> {
        let dir = self.dir.as_deref().unwrap_or(Path::new("."));
        Ok(antisway_experiments::controllers::fuzzy_engine_of(
            &self.config,
            dir,
        )?)
    }
}

/// Resolves `entry` (`what` names where it came from in an error, e.g. `--controller` or
/// `` `controllers` ``); a file name is relative to `base_dir`.
pub fn resolve(entry: &str, base_dir: &Path, what: &str) -> anyhow::Result<NamedController> {
    let p = Path::new(entry);
    let path = if p.is_relative() {
        base_dir.join(p)
    } else {
        p.to_path_buf()
    };
    if path.is_file() {
        // A rule base is not a controller: say how to use it (its text read as TOML gave a
        // parse error at some line of the rules).
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .and_then(antisway_fuzzy::FileFormat::of_extension);
        if ext.is_some() {
            bail!(
                "{what}: {} is a fuzzy rule base, not a controller: name it from a controller \
                 file's [fuzzy] section: `file = \"{}\"` under `kind = \"fuzzy-pid\"` (see \
                 controllers/paper_fuzzy_pid.toml)",
                path.display(),
                path.file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned())
            );
        }
        let config = load_controller_file(&path)?;
        if let Ok(text) = std::fs::read_to_string(&path) {
            for n in antisway_experiments::controllers::unread_as_written(&text, &config) {
                eprintln!("note: {}: {n}", path.display());
            }
        }
        let dir = path.parent().map(Path::to_path_buf);
        return Ok(NamedController { config, dir });
    }
    if let Some((n, t)) = shipped_controller_files()
        .find(|(n, _)| *n == entry || n.strip_suffix(".toml") == Some(entry))
    {
        return Ok(NamedController {
            config: parse_controller(n, t)?,
            dir: Some(PathBuf::from("controllers")),
        });
    }
    if let Some(kind) = ControllerKind::from_name(entry) {
        return Ok(NamedController {
            config: ControllerConfig::of_kind(kind),
            dir: None,
        });
    }
    let kinds: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
    let files: Vec<&str> = shipped_controller_files().map(|(n, _)| n).collect();
    let found = if path.is_dir() {
        "is a directory"
    } else {
        "not found"
    };
    bail!(
        "{what}: `{entry}` is not a file ({} {found}), a shipped controller ({}) or a kind ({})",
        path.display(),
        files.join(", "),
        kinds.join(", ")
    )
}
