//! The fuzzy engine as a [`GainSchedule`]: any 2-input, 3-output system (the paper's
//! built-in one, or a .fis/.fll file) evaluated allocation-free every sample.
use alloc::string::String;
use antisway_fuzzy::paper::{fuzzy_pid, DkdTable};
use antisway_fuzzy::Engine;

use crate::fuzzy_pid::{GainCorrection, GainSchedule};

/// A fuzzy system that cannot serve as the gain schedule.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScheduleError {
    #[error("fuzzy rules `{0}` are not built in (known: \"paper\", \"paper-classic-kd\")")]
    UnknownRules(String),
    #[error("the gain schedule needs 2 inputs (e, ec) and 3 outputs (ΔKp, ΔKi, ΔKd); the system has {inputs} inputs and {outputs} outputs")]
    Shape { inputs: usize, outputs: usize },
    /// Inputs and outputs are matched by name, never by position.
    #[error("the gain schedule's {what} must be named {expected} (in any order); the system's are named {found}")]
    Names {
        what: &'static str,
        expected: &'static str,
        found: String,
    },
    /// The controller saturates e and ec to its domains; the system would clamp them again to
    /// its own ranges (or evaluate them outside), so the two must agree.
    #[error("input `{input}` of the fuzzy system has range [{}, {}], but `{field}` is [{}, {}]: the controller saturates {input} to `{field}` and the system would then clamp it again to its own range; make them equal (set `{field}` to the system's range, and scale {input} into it with `{gain}`)", .file.0, .file.1, .config.0, .config.1)]
    Domain {
        input: &'static str,
        field: &'static str,
        gain: &'static str,
        file: (f64, f64),
        config: (f64, f64),
    },
}

/// Names of the schedule's inputs (e, ec) and outputs (ΔKp, ΔKi, ΔKd), as in
/// `controllers/paper_fuzzy_pid.fis`.
pub const SCHEDULE_INPUTS: [&str; 2] = ["e", "ec"];
pub const SCHEDULE_OUTPUTS: [&str; 3] = ["dKp", "dKi", "dKd"];

/// [`GainSchedule`] by a fuzzy [`Engine`] with inputs named `e`, `ec` and outputs named `dKp`,
/// `dKi`, `dKd` ([`SCHEDULE_INPUTS`], [`SCHEDULE_OUTPUTS`]), in any order: they are matched by
/// name. Evaluation errors cannot happen with finite inputs of the right count; should one
/// occur the corrections are NaN, which the fuzzy PID turns into a fault and ω = 0.
#[derive(Clone, Debug)]
pub struct EngineSchedule {
    engine: Engine,
    /// Engine input index of e and of ec.
    inputs: [usize; 2],
    /// Engine output index of ΔKp, ΔKi and ΔKd.
    outputs: [usize; 3],
}

fn names<'a>(it: impl Iterator<Item = &'a str>) -> String {
    let v: alloc::vec::Vec<alloc::string::String> = it.map(|n| alloc::format!("`{n}`")).collect();
    v.join(", ")
}

impl EngineSchedule {
    pub fn new(engine: Engine) -> Result<Self, ScheduleError> {
        let (inputs, outputs) = (engine.inputs().len(), engine.outputs().len());
        if inputs != 2 || outputs != 3 {
            return Err(ScheduleError::Shape { inputs, outputs });
        }
        let find_in = |n: &str| engine.input_index(n);
        let find_out = |n: &str| engine.output_index(n);
        let (Some(e), Some(ec)) = (find_in(SCHEDULE_INPUTS[0]), find_in(SCHEDULE_INPUTS[1])) else {
            return Err(ScheduleError::Names {
                what: "inputs",
                expected: "`e` and `ec`",
                found: names(engine.inputs().iter().map(|v| v.name.as_str())),
            });
        };
        let (Some(p), Some(i), Some(d)) = (
            find_out(SCHEDULE_OUTPUTS[0]),
            find_out(SCHEDULE_OUTPUTS[1]),
            find_out(SCHEDULE_OUTPUTS[2]),
        ) else {
            return Err(ScheduleError::Names {
                what: "outputs",
                expected: "`dKp`, `dKi` and `dKd`",
                found: names(engine.outputs().iter().map(|v| v.name.as_str())),
            });
        };
        Ok(EngineSchedule {
            engine,
            inputs: [e, ec],
            outputs: [p, i, d],
        })
    }

    /// Refuses a system whose e / ec ranges differ from the controller's saturation domains
    /// `error_range` / `error_rate_range` (beyond 1e-9 of their widths): either the system would
    /// clamp inputs the controller passes (a narrower range), or part of its rule table could
    /// never be reached (a wider one). Both are set-up mistakes, usually of units.
    pub fn check_domains(
        &self,
        error_range: (f64, f64),
        error_rate_range: (f64, f64),
    ) -> Result<(), ScheduleError> {
        let cases = [
            ("e", "fuzzy.error_range", "fuzzy.error_gain", error_range),
            (
                "ec",
                "fuzzy.error_rate_range",
                "fuzzy.error_rate_gain",
                error_rate_range,
            ),
        ];
        for ((input, field, gain, config), &k) in cases.into_iter().zip(&self.inputs) {
            let v = &self.engine.inputs()[k];
            let tol = 1e-9 * (v.maximum - v.minimum);
            let close = |a: f64, b: f64| (a - b).abs() <= tol;
            if !(close(v.minimum, config.0) && close(v.maximum, config.1)) {
                return Err(ScheduleError::Domain {
                    input,
                    field,
                    gain,
                    file: (v.minimum, v.maximum),
                    config,
                });
            }
        }
        Ok(())
    }

    /// A built-in rule base: "paper" (Tables 2–4 as printed, Table 4 being a copy of
    /// Table 2) or "paper-classic-kd" (the literature's ΔKd table).
    pub fn builtin(name: &str) -> Result<Self, ScheduleError> {
        let table = match name {
            "paper" => DkdTable::AsPrinted,
            "paper-classic-kd" => DkdTable::Classic,
            _ => return Err(ScheduleError::UnknownRules(String::from(name))),
        };
        Self::new(fuzzy_pid(table))
    }

    pub fn engine(&self) -> &Engine {
        &self.engine
    }
}

impl GainSchedule for EngineSchedule {
    fn corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        let mut x = [0.0; 2];
        x[self.inputs[0]] = error;
        x[self.inputs[1]] = error_rate;
        let mut out = [0.0; 3];
        match self.engine.process(&x, &mut out) {
            Ok(_) => GainCorrection {
                kp: out[self.outputs[0]],
                ki: out[self.outputs[1]],
                kd: out[self.outputs[2]],
            },
            Err(_) => GainCorrection {
                kp: f64::NAN,
                ki: f64::NAN,
                kd: f64::NAN,
            },
        }
    }
}

/// [`GainSchedule`] by a compiled surface (a bilinear table of a fuzzy system, see
/// `antisway_fuzzy::surface`): ~100× cheaper per sample than the exact engine, at the
/// table's stated error. Shared (`Arc`) so many controllers of a sweep reuse one table.
#[derive(Clone, Debug)]
pub struct SurfaceSchedule(pub alloc::sync::Arc<antisway_fuzzy::surface::CompiledSurface>);

impl GainSchedule for SurfaceSchedule {
    #[inline]
    fn corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        let mut out = [0.0; 3];
        match self.0.process(error, error_rate, &mut out) {
            Ok(_) => GainCorrection {
                kp: out[0],
                ki: out[1],
                kd: out[2],
            },
            // As the exact schedule does: NaN corrections become a fault and ω = 0.
            Err(_) => GainCorrection {
                kp: f64::NAN,
                ki: f64::NAN,
                kd: f64::NAN,
            },
        }
    }
}
