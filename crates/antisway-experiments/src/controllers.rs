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

/// Parses a controller description; the error names the file and the field.
pub fn parse_controller(name: &str, text: &str) -> Result<ControllerConfig, ExperimentError> {
    toml::from_str(text).map_err(|e| ExperimentError::File {
        path: name.to_string(),
        message: e.to_string(),
    })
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
    let err = |message: String| ExperimentError::File {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
    match path.extension().and_then(|e| e.to_str()) {
        Some("fis") => antisway_fuzzy::fis::from_str(&text).map_err(|e| err(e.to_string())),
        Some("fll") => antisway_fuzzy::fll::from_str(&text).map_err(|e| err(e.to_string())),
        _ => Err(err("expected a .fis or .fll file".into())),
    }
}

/// Builds `config` for `model`'s robot, joint limits and control period. A `fuzzy.file`
/// is read relative to `base_dir` (the directory of the controller file).
pub fn build_controller(
    config: &ControllerConfig,
    model: &Model,
    base_dir: &Path,
) -> Result<Box<dyn Controller + Send>, ExperimentError> {
    let engine = match &config.fuzzy.file {
        Some(f) if config.kind.needs_schedule() => Some(load_fuzzy_file(&base_dir.join(f))?),
        _ => None,
    };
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
