//! The controllers of the study (the TOML files in `controllers/`, compiled in) and the
//! std-side factory that reads the .fis/.fll file a controller may name.
use std::path::Path;

use antisway_control::config::{build_for_robot, ControllerConfig};
use antisway_control::Controller;
use antisway_sim::Model;

use crate::ExperimentError;

/// (file name, text) of the controllers `reproduce` compares, in table order.
pub const BUILTIN_CONTROLLER_FILES: [(&str, &str); 7] = [
    ("none.toml", include_str!("../../../controllers/none.toml")),
    (
        "paper_pid.toml",
        include_str!("../../../controllers/paper_pid.toml"),
    ),
    (
        "paper_fuzzy_pid.toml",
        include_str!("../../../controllers/paper_fuzzy_pid.toml"),
    ),
    (
        "paper_fuzzy_pid_nonnegative.toml",
        include_str!("../../../controllers/paper_fuzzy_pid_nonnegative.toml"),
    ),
    (
        "paper_fuzzy_pid_classic_kd.toml",
        include_str!("../../../controllers/paper_fuzzy_pid_classic_kd.toml"),
    ),
    (
        "feedforward_fuzzy_pid.toml",
        include_str!("../../../controllers/feedforward_fuzzy_pid.toml"),
    ),
    ("adrc.toml", include_str!("../../../controllers/adrc.toml")),
];

/// (file name, text) of the shipped controllers `reproduce` does not compare by default:
/// the fuzzy PIDs on tabulated schedules, for a control board (docs/firmware.md).
pub const TABULATED_CONTROLLER_FILES: [(&str, &str); 2] = [
    (
        "paper_fuzzy_pid_table.toml",
        include_str!("../../../controllers/paper_fuzzy_pid_table.toml"),
    ),
    (
        "feedforward_fuzzy_pid_table.toml",
        include_str!("../../../controllers/feedforward_fuzzy_pid_table.toml"),
    ),
];

/// Every controller file shipped in controllers/, by name: those `reproduce` compares,
/// then the tabulated ones.
pub fn shipped_controller_files() -> impl Iterator<Item = (&'static str, &'static str)> {
    BUILTIN_CONTROLLER_FILES
        .iter()
        .chain(&TABULATED_CONTROLLER_FILES)
        .copied()
}

/// Parses a controller description; the error names the file and the field.
pub fn parse_controller(name: &str, text: &str) -> Result<ControllerConfig, ExperimentError> {
    let err = |message: String| ExperimentError::File {
        path: name.to_string(),
        message,
    };
    let config: ControllerConfig = toml::from_str(text).map_err(|e| err(e.to_string()))?;
    check_as_written(text, &config).map_err(err)?;
    Ok(config)
}

/// `config`, read from `text`, holds everything written there: every entry of its arrays
/// (serde takes a fixed-size array's first entries and drops the rest without a word).
/// (`fuzzy.rules` beside `fuzzy.file` is refused by the config's own reader.)
pub fn check_as_written(text: &str, config: &ControllerConfig) -> Result<(), String> {
    let raw: toml::Value = toml::from_str(text).map_err(|e| e.to_string())?;
    if let Ok(read) = toml::Value::try_from(config) {
        if let Some((field, given, taken)) =
            antisway_sim::scenario::extra_array_entries(&raw, &read, "")
        {
            return Err(format!(
                "`{field}` has {given} entries but takes {taken}; remove the extra ones"
            ));
        }
    }
    Ok(())
}

/// Values `text` writes that the law `config` describes does not read, one sentence each
/// (for a caller to show as notes: an edit of them changes nothing).
pub fn unread_as_written(text: &str, config: &ControllerConfig) -> Vec<String> {
    let Ok(raw) = toml::from_str::<toml::Value>(text) else {
        return vec![];
    };
    let written = |section: &str, key: &str| {
        raw.get(section)
            .and_then(|s| s.get(key))
            .is_some_and(|_| config.kind.sections().contains(&section))
    };
    let mut out = vec![];
    // (A file that writes the default, as the shipped paper_pid.toml does, changes nothing
    // either way.)
    let default = antisway_control::config::PidConfig::default();
    if written("pid", "tracking_time")
        && config.pid.tracking_time != default.tracking_time
        && !config.reads_tracking_time()
    {
        out.push(format!(
            "pid.tracking_time = {} s is not read: it is back-calculation's tracking time, and pid.anti_windup is \"conditional-integration\" (the default)",
            config.pid.tracking_time
        ));
    }
    out
}

/// The built-in controllers, in table order.
pub fn builtin_controllers() -> Vec<ControllerConfig> {
    BUILTIN_CONTROLLER_FILES
        .iter()
        .map(|(n, t)| parse_controller(n, t).expect("shipped controller files parse (tested)"))
        .collect()
}

/// Reads a controller TOML file.
pub fn load_controller_file(path: &Path) -> Result<ControllerConfig, ExperimentError> {
    let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_controller(&path.display().to_string(), &text)
}

/// Reads a .fis or .fll file (by extension).
pub fn load_fuzzy_file(path: &Path) -> Result<antisway_fuzzy::Engine, ExperimentError> {
    load_fuzzy_text(path).map_err(|message| ExperimentError::File {
        path: path.display().to_string(),
        message,
    })
}

/// The fuzzy engine `config.fuzzy.file` names (relative to `base_dir`, the controller
/// file's directory), read, if the controller's kind schedules its gains from one; an error
/// names the controller, the key and the path tried (it gave only the OS's words).
pub fn fuzzy_engine_of(
    config: &ControllerConfig,
    base_dir: &Path,
) -> Result<Option<antisway_fuzzy::Engine>, ExperimentError> {
    let Some(f) = config
        .fuzzy
        .file
        .as_ref()
        .filter(|_| config.kind.needs_schedule())
    else {
        return Ok(None);
    };
    let path = base_dir.join(f);
    load_fuzzy_text(&path)
        .map(Some)
        .map_err(|e| ExperimentError::Controller {
            name: config.display_name().to_string(),
            message: format!(
                "`fuzzy.file` = \"{f}\": {}: {e}; give the .fis or .fll file's name, relative to the controller file",
                path.display()
            ),
        })
}

fn load_fuzzy_text(path: &Path) -> Result<antisway_fuzzy::Engine, String> {
    let text = std::fs::read_to_string(path).map_err(|e| match e.kind() {
        // (The OS said "No such file or directory (os error 2)".)
        std::io::ErrorKind::NotFound => "no such file".to_string(),
        std::io::ErrorKind::InvalidData => "not a text file (a .fis or .fll file is text)".into(),
        _ => e.to_string(),
    })?;
    let format = path
        .extension()
        .and_then(|e| e.to_str())
        .and_then(antisway_fuzzy::FileFormat::of_extension);
    match format {
        Some(f) => f.read(&text).map_err(|e| e.to_string()),
        None => Err("expected a .fis or .fll file".into()),
    }
}

/// What a fuzzy PID's schedule did over a run: how often the scheduled gains
/// Kp0 + ΔKp, Ki0 + ΔKi, Kd0 + ΔKd were negative, and their smallest values.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct ScheduleStats {
    pub samples: u64,
    pub negative_kp_samples: u64,
    pub negative_kd_samples: u64,
    pub min_kp: f64,
    pub min_kd: f64,
}

/// Where a recording schedule writes its statistics.
pub type SharedStats = std::sync::Arc<std::sync::Mutex<ScheduleStats>>;

/// A schedule that records [`ScheduleStats`] while passing the corrections through.
struct Recording<S> {
    inner: S,
    base: antisway_control::PidGains,
    stats: SharedStats,
}

impl<S: antisway_control::GainSchedule> antisway_control::GainSchedule for Recording<S> {
    fn corrections(&mut self, e: f64, ec: f64) -> antisway_control::GainCorrection {
        let c = self.inner.corrections(e, ec);
        if let Ok(mut s) = self.stats.lock() {
            let (kp, kd) = (self.base.kp + c.kp, self.base.kd + c.kd);
            if s.samples == 0 {
                s.min_kp = kp;
                s.min_kd = kd;
            }
            s.samples += 1;
            s.negative_kp_samples += (kp < 0.0) as u64;
            s.negative_kd_samples += (kd < 0.0) as u64;
            s.min_kp = s.min_kp.min(kp);
            s.min_kd = s.min_kd.min(kd);
        }
        c
    }
}

/// As [`build_controller`], and for the fuzzy-PID kinds a handle on the schedule's
/// statistics (the corrections the controller received; before any flooring at 0).
pub fn build_controller_recording(
    config: &ControllerConfig,
    model: &Model,
    base_dir: &Path,
) -> Result<(Box<dyn Controller + Send>, Option<SharedStats>), ExperimentError> {
    use antisway_control::config::{build, kinematic_input_gain, BuildParts, ControllerKind};
    // A tabulated schedule is evaluated only while it is built: nothing to record in the run
    // (and tabulated inverse statics are built by `build_controller`).
    let tabulated = config.fuzzy.table_grid.is_some() || config.feedforward.table_points.is_some();
    if !config.kind.needs_schedule() || tabulated {
        return Ok((build_controller(config, model, base_dir)?, None));
    }
    let err = |message: String| ExperimentError::Controller {
        name: config.display_name().to_string(),
        message,
    };
    let engine = fuzzy_engine_of(config, base_dir)?;
    let schedule =
        antisway_control::config::schedule_for(config, engine).map_err(|e| err(e.to_string()))?;
    let stats = std::sync::Arc::new(std::sync::Mutex::new(ScheduleStats::default()));
    let parts = BuildParts {
        schedule: Some(Box::new(Recording {
            inner: schedule,
            base: config.pid.gains(),
            stats: stats.clone(),
        })),
        balance: (config.kind == ControllerKind::FeedforwardFuzzyPid).then(|| {
            Box::new(antisway_control::ModelBalance::new(
                model.robot.clone(),
                0.0,
            )) as Box<dyn antisway_control::BalancePose + Send>
        }),
        input_gain: kinematic_input_gain(&model.robot),
    };
    let c = build(config, model.joint_limits(), model.control_period, parts)
        .map_err(|e| err(e.to_string()))?;
    Ok((c, Some(stats)))
}

/// Builds `config` for `model`'s robot, joint limits and control period. A `fuzzy.file`
/// is read relative to `base_dir` (the directory of the controller file).
pub fn build_controller(
    config: &ControllerConfig,
    model: &Model,
    base_dir: &Path,
) -> Result<Box<dyn Controller + Send>, ExperimentError> {
    let engine = fuzzy_engine_of(config, base_dir)?;
    build_for_robot(
        config,
        model.joint_limits(),
        model.control_period,
        &model.robot,
        0.0,
        engine,
    )
    .map_err(|e| ExperimentError::Controller {
        name: config.display_name().to_string(),
        message: e.to_string(),
    })
}
