//! # antisway-fuzzy
//!
//! A fuzzy inference engine (Mamdani and Sugeno) for the paper's fuzzy-PID gain scheduler and
//! for anyone's own design, file-compatible with MATLAB's `.fis` and fuzzylite's `.fll`.
//!
//! Why its own engine: it must run inside a 1 kHz control loop on the robot's board
//! (`no_std` + `alloc`, `libm` for `exp`), allocate nothing per evaluation, never return NaN,
//! and integrate triangle outputs exactly. No existing Rust crate does all of that.
//!
//! Vocabulary follows fuzzylite: an [`Engine`] has [`InputVariable`]s and [`OutputVariable`]s
//! with ranges and [`Term`]s; [`RuleBlock`]s carry the conjunction/disjunction norms and the
//! implication; each output has an aggregation S-norm and a [`Defuzzifier`].
//!
//! ## Evaluation contract (stable)
//! ```
//! use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
//! let mut engine = fuzzy_pid(DkdTable::AsPrinted);
//! let mut gains = [0.0; 3]; // dKp, dKi, dKd
//! let status = engine.process(&[12.0, -3.0], &mut gains).unwrap(); // e (mm), ec (mm/s)
//! assert!(status.is_clean());
//! assert!(gains[0] < 0.0 && gains[0] > -0.6);
//! ```
//! - [`Engine::process`]`(&mut self, inputs, outputs)` and [`Engine::process_with`]`(&self,
//!   &mut Scratch, inputs, outputs)` allocate nothing and return a [`Status`] or an
//!   [`EvalError`] (wrong slice lengths, a NaN/∞ input, or a policy set to `Error`).
//! - Inputs outside a range: [`OutOfRange`] (default `Clamp`, as scikit-fuzzy; `Evaluate` as
//!   MATLAB; `Error`). Always reported in [`Status::inputs_out_of_range`].
//! - Nothing fired: [`NoRuleFired`] (default `MidRange`, as MATLAB; `DefaultValue`, `Error`).
//!   Reported in [`Status::outputs_defaulted`]. No output is ever NaN.
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

pub mod defuzz;
pub mod engine;
pub mod fis;
pub mod fll;
mod math;
pub mod norm;
pub mod paper;
pub mod surface;
pub mod term;

pub use defuzz::{Defuzzifier, Sampling};
pub use engine::{
    Antecedent, BuildError, Consequent, Engine, EngineSpec, EvalError, InputVariable,
    NamedEvalError, NoRuleFired, OutOfRange, OutputVariable, Rule, RuleBlock, Scratch, Status,
    MAX_ANTECEDENT_TERMS, MAX_INPUTS, MAX_OUTPUTS,
};
pub use norm::{SNorm, TNorm};
pub use surface::{CompiledSurface, SurfaceError, SurfaceErrorReport};
pub use term::{Compact, Membership, Term};

/// The lines of a file's text for both readers: a leading UTF-8 byte-order mark is skipped,
/// and `\r\n`, `\n` and a lone `\r` (old Mac line endings) all end a line.
pub(crate) fn text_lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = Some(text.strip_prefix('\u{feff}').unwrap_or(text));
    core::iter::from_fn(move || {
        let r = rest?;
        match r.find(['\r', '\n']) {
            None => {
                rest = None;
                (!r.is_empty()).then_some(r)
            }
            Some(i) => {
                let skip = if r[i..].starts_with("\r\n") { 2 } else { 1 };
                rest = Some(&r[i + skip..]);
                Some(&r[..i])
            }
        }
    })
}

/// A problem reading or writing a `.fis` or `.fll` file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FileError {
    /// The text does not follow the format; `line` is 1-based.
    #[error("line {line}: {message}")]
    Syntax {
        line: usize,
        message: alloc::string::String,
    },
    /// The file parsed but describes an unusable engine. (`transparent`: the message is the
    /// [`BuildError`]'s, said once — not again as this error's source.)
    #[error(transparent)]
    Invalid(#[from] BuildError),
    /// The engine uses something the target format cannot express.
    #[error("cannot write {format}: {message}")]
    Unsupported {
        format: &'static str,
        message: alloc::string::String,
    },
}
