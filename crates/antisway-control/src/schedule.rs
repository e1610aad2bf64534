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
}

/// [`GainSchedule`] by a fuzzy [`Engine`]: inputs in order (e, ec), outputs in order
/// (ΔKp, ΔKi, ΔKd). Evaluation errors cannot happen with finite inputs of the right
/// count; should one occur the corrections are NaN, which the fuzzy PID turns into a
/// fault and ω = 0.
#[derive(Clone, Debug)]
pub struct EngineSchedule {
    engine: Engine,
}

impl EngineSchedule {
    pub fn new(engine: Engine) -> Result<Self, ScheduleError> {
        let (inputs, outputs) = (engine.inputs().len(), engine.outputs().len());
        if inputs != 2 || outputs != 3 {
            return Err(ScheduleError::Shape { inputs, outputs });
        }
        Ok(EngineSchedule { engine })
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
        let mut out = [0.0; 3];
        match self.engine.process(&[error, error_rate], &mut out) {
            Ok(_) => GainCorrection {
                kp: out[0],
                ki: out[1],
                kd: out[2],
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
