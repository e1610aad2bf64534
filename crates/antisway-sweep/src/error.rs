//! Errors of the sweep machinery. Each names the field or file and says how to fix it.

use std::path::PathBuf;

/// A spec that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SpecError {
    #[error("cannot read the spec: {0}")]
    Parse(String),
    #[error("`{field}`: {message}")]
    Invalid { field: String, message: String },
    #[error(
        "`parameters.{name}`: unknown parameter; the scenario's sampled parameters are: {known}"
    )]
    UnknownParameter { name: String, known: String },
    #[error("--shard `{given}`: {message}")]
    Shard { given: String, message: String },
}

impl SpecError {
    pub(crate) fn invalid(field: &str, message: &str) -> SpecError {
        SpecError::Invalid {
            field: field.to_string(),
            message: message.to_string(),
        }
    }
}

/// Anything that stops a sweep, a merge or an optimisation.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Spec(#[from] SpecError),
    #[error("sample {sample}, controller `{controller}`: {message}")]
    Run {
        sample: u64,
        controller: String,
        message: String,
    },
    #[error("sample {sample}: the sampled scenario cannot be simulated: {message} (sampled {values}); bound the spec's distributions so they cannot draw such values (e.g. `min = 0.0` on a normal)")]
    Scenario {
        sample: u64,
        message: String,
        values: String,
    },
    #[error("{path}: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: {message}")]
    Data { path: PathBuf, message: String },
    #[error("merge: {0}")]
    Merge(String),
    #[error("optimize: {0}")]
    Optimize(String),
    #[error("cannot start the thread pool: {0}")]
    ThreadPool(String),
}

impl SweepError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: std::io::Error) -> SweepError {
        SweepError::Io {
            path: path.into(),
            error,
        }
    }
    pub(crate) fn data(path: impl Into<PathBuf>, message: impl Into<String>) -> SweepError {
        SweepError::Data {
            path: path.into(),
            message: message.into(),
        }
    }
}
