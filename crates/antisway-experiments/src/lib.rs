//! The paper's experiments on the simulated robot: `antisway reproduce` (the whole
//! simulated and prototype-like study, every controller, side by side with the paper's
//! own numbers, figures and a report) and `antisway tune` (Ziegler–Nichols ultimate
//! gain and Nelder–Mead tuning).
//!
//! This crate does the I/O the physics and control crates must not: it reads controller
//! files (and the .fis/.fll they name), writes CSV, JSON, figures and Markdown.
//! The paper's reported values live in [`paper`] as reference data with their source.

pub mod cases;
pub mod controllers;
pub mod figures;
pub mod linear;
pub mod paper;
pub mod report;
pub mod reproduce;
pub mod tune;

pub use cases::{Case, Study, WindCase};
pub use controllers::{build_controller, builtin_controllers, load_controller_file};
pub use reproduce::{reproduce, ReproduceOptions, Reproduction, RunRecord};

/// Anything that can go wrong in an experiment.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    // Transparent: the simulator's message once (a `{0}` with `#[from]` printed it twice
    // under anyhow's `{:#}`, as the message and again as its source).
    #[error(transparent)]
    Sim(#[from] antisway_sim::SimError),
    #[error("controller `{name}`: {message}")]
    Controller { name: String, message: String },
    #[error("{path}: {message}")]
    File { path: String, message: String },
    // The OS reason is the source, not in the message: anyhow's `{:#}` prints it once.
    #[error("writing {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("figure")]
    Plot(#[from] antisway_plot::PlotError),
    #[error("{0}")]
    Invalid(String),
}

pub(crate) fn io_err(
    path: &std::path::Path,
) -> impl FnOnce(std::io::Error) -> ExperimentError + '_ {
    move |source| ExperimentError::Io {
        path: path.display().to_string(),
        source,
    }
}
