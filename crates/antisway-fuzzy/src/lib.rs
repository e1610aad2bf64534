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

/// The two file formats, as a file name's extension tells them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileFormat {
    /// MATLAB's `.fis`.
    Fis,
    /// fuzzylite's `.fll`.
    Fll,
}

impl FileFormat {
    /// The format of a file name's extension (`fis`/`fll`, any case: MATLAB on Windows writes
    /// `.FIS` as readily as `.fis`); `None` for any other.
    pub fn of_extension(ext: &str) -> Option<Self> {
        if ext.eq_ignore_ascii_case("fis") {
            Some(FileFormat::Fis)
        } else if ext.eq_ignore_ascii_case("fll") {
            Some(FileFormat::Fll)
        } else {
            None
        }
    }

    /// Reads `text` in this format.
    pub fn read(self, text: &str) -> Result<Engine, FileError> {
        match self {
            FileFormat::Fis => fis::from_str(text),
            FileFormat::Fll => fll::from_str(text),
        }
    }
}

pub use defuzz::{Defuzzifier, Sampling};
pub use engine::{
    Antecedent, BuildError, Consequent, Engine, EngineSpec, EvalError, InputVariable,
    NamedEvalError, NoRuleFired, OutOfRange, OutputVariable, Rule, RuleBlock, Scratch, Status,
    MAX_ANTECEDENT_TERMS, MAX_INPUTS, MAX_OUTPUTS,
};
pub use norm::{SNorm, TNorm};
pub use surface::{CheckPoints, CompiledSurface, SurfaceError, SurfaceErrorReport};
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
    /// As [`FileError::Invalid`], at the 1-based `line` where the offending variable, term or
    /// rule is written (a range error at the range, a term error at the term, a variable error
    /// at its header). Not the error's source either, for the same reason.
    #[error("line {line}: {error}")]
    InvalidAt { line: usize, error: BuildError },
    /// The engine uses something the target format cannot express.
    #[error("cannot write {format}: {message}")]
    Unsupported {
        format: &'static str,
        message: alloc::string::String,
    },
}

/// Where a reader found each variable, term and rule, so that a [`BuildError`] from
/// [`Engine::new`] can name the line it is about ([`FileError::InvalidAt`]).
#[derive(Default)]
pub(crate) struct Places {
    /// Inputs, then outputs, in file order.
    pub variables: alloc::vec::Vec<VariablePlace>,
    /// Per rule block, the line of each rule.
    pub rules: alloc::vec::Vec<alloc::vec::Vec<usize>>,
}

pub(crate) struct VariablePlace {
    pub name: alloc::string::String,
    /// The `[InputN]`/`[OutputN]` or `InputVariable:`/`OutputVariable:` line.
    pub header: usize,
    /// The `Range=` or `range:` line.
    pub range: usize,
    /// Each term's name and line.
    pub terms: alloc::vec::Vec<(alloc::string::String, usize)>,
}

impl Places {
    /// [`Engine::new`], with its error placed on a line where possible.
    pub(crate) fn build(&self, spec: EngineSpec) -> Result<Engine, FileError> {
        Engine::new(spec).map_err(|error| match self.line_of(&error) {
            Some(line) => FileError::InvalidAt { line, error },
            None => FileError::Invalid(error),
        })
    }

    fn line_of(&self, error: &BuildError) -> Option<usize> {
        // The last variable of a name: for a duplicate, the second one.
        let var = |name: &str| self.variables.iter().rev().find(|v| v.name == name);
        let term = |v: &VariablePlace, name: &str| {
            v.terms.iter().find(|(t, _)| t == name).map(|&(_, l)| l)
        };
        match error {
            BuildError::BadRange { variable, .. } => var(variable).map(|v| v.range),
            BuildError::BadTerm {
                variable, term: t, ..
            } => term(var(variable)?, t),
            BuildError::BadOutput {
                output, term: t, ..
            } => {
                let v = var(output)?;
                match t {
                    Some(t) => term(v, t),
                    None => Some(v.range),
                }
            }
            BuildError::NoTerms(name) | BuildError::DuplicateVariable(name) => {
                var(name).map(|v| v.header)
            }
            BuildError::BadRule { block, rule, .. } => self
                .rules
                .get(block.checked_sub(1)?)?
                .get(rule.checked_sub(1)?)
                .copied(),
            BuildError::Empty(_) | BuildError::TooMany { .. } | BuildError::NoRules => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both formats by their extension in any case, nothing else.
    #[test]
    fn formats_are_told_by_their_extension_in_any_case() {
        assert_eq!(FileFormat::of_extension("fis"), Some(FileFormat::Fis));
        assert_eq!(FileFormat::of_extension("FIS"), Some(FileFormat::Fis));
        assert_eq!(FileFormat::of_extension("Fll"), Some(FileFormat::Fll));
        assert_eq!(FileFormat::of_extension("toml"), None);
        assert_eq!(FileFormat::of_extension(""), None);
    }
    use alloc::string::ToString;
    use alloc::vec;

    /// The placements no reader reaches (it refuses these while reading, or they cannot occur
    /// in a file) still pick the right line.
    #[test]
    fn errors_the_readers_refuse_earlier_are_placed_too() {
        let var = |name: &str, header| VariablePlace {
            name: name.to_string(),
            header,
            range: header + 1,
            terms: vec![("A".to_string(), header + 2)],
        };
        let places = Places {
            variables: vec![var("x", 1), var("y", 10), var("x", 20)],
            rules: vec![vec![30, 31], vec![40]],
        };
        let at = |e: BuildError| places.line_of(&e);
        assert_eq!(at(BuildError::DuplicateVariable("x".into())), Some(20));
        assert_eq!(at(BuildError::NoTerms("y".into())), Some(10));
        let rule = |block, rule| BuildError::BadRule {
            block,
            rule,
            reason: "r".into(),
        };
        assert_eq!(at(rule(1, 2)), Some(31));
        assert_eq!(at(rule(2, 1)), Some(40));
        assert_eq!(at(rule(2, 2)), None);
        assert_eq!(at(rule(0, 0)), None);
        let term = |t: &str| BuildError::BadTerm {
            variable: "y".into(),
            term: t.into(),
            reason: "r".into(),
        };
        assert_eq!(at(term("A")), Some(12));
        assert_eq!(at(term("B")), None);
        assert_eq!(at(BuildError::NoTerms("z".into())), None);
        assert_eq!(at(BuildError::NoRules), None);
    }
}
