//! The paper's reported results — reference data, not outputs of this program.
//!
//! Source: the seed paper, *Research on the Anti-Swing Control Methods of Dual-Arm
//! Wheeled Inspection Robots for High-Voltage Transmission Lines* (2023), section 5.2
//! (simulation, Fig. 10–11 and the text beside them) and section 5.3 (prototype,
//! Fig. 16–17), as gathered in `/work/shared/notes/paper-results.md`. All offsets in mm.
//! The paper ran its controllers without wind and with tailwind (simulation) or fans
//! (prototype) only; it gives no controlled headwind numbers.
use crate::cases::{Study, WindCase};
use serde::Serialize;

/// One reported cell. `None` where the paper does not give the number.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PaperCell {
    pub min_offset_mm: Option<f64>,
    pub max_offset_mm: Option<f64>,
    pub peak_offset_mm: f64,
    pub std_offset_mm: Option<f64>,
    /// The paper's own "reduced by … % compared with the uncontrolled condition".
    pub reduction_pct: Option<f64>,
}

/// Which of the paper's controllers a cell belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperController {
    None,
    Pid,
    FuzzyPid,
}

const fn peak(p: f64) -> PaperCell {
    PaperCell {
        min_offset_mm: None,
        max_offset_mm: None,
        peak_offset_mm: p,
        std_offset_mm: None,
        reduction_pct: None,
    }
}

const fn full(min: f64, max: f64, p: f64, std: f64, red: f64) -> PaperCell {
    PaperCell {
        min_offset_mm: Some(min),
        max_offset_mm: Some(max),
        peak_offset_mm: p,
        std_offset_mm: Some(std),
        reduction_pct: Some(red),
    }
}

/// The paper's number for a cell, if it reports one.
pub fn paper_cell(study: Study, wind: WindCase, controller: PaperController) -> Option<PaperCell> {
    use PaperController as C;
    use Study::*;
    use WindCase::*;
    Some(match (study, wind, controller) {
        // Section 5.2, Fig. 10: no control.
        (Simulation, None, C::None) => peak(49.31),
        (Simulation, Tail, C::None) => peak(58.51),
        (Simulation, Head, C::None) => peak(39.92),
        // Section 5.2, Fig. 11a–d.
        (Simulation, None, C::Pid) => full(-0.36, 0.19, 0.36, 0.19, 99.27),
        (Simulation, None, C::FuzzyPid) => full(-0.22, 0.15, 0.22, 0.13, 99.55),
        (Simulation, Tail, C::Pid) => full(-2.02, 1.86, 2.02, 0.33, 96.55),
        (Simulation, Tail, C::FuzzyPid) => full(-1.54, 1.38, 1.54, 0.22, 97.37),
        // Section 5.3, Fig. 15–17.
        (Prototype, None, C::None) => peak(57.13),
        (Prototype, Fans, C::None) => peak(74.90),
        (Prototype, None, C::Pid) => full(-2.44, 2.40, 2.44, 0.62, 95.73),
        (Prototype, None, C::FuzzyPid) => full(-1.96, 1.98, 1.98, 0.58, 96.53),
        (Prototype, Fans, C::Pid) => full(-2.39, 3.06, 3.06, 0.66, 95.87),
        (Prototype, Fans, C::FuzzyPid) => full(-2.04, 2.23, 2.23, 0.61, 97.02),
        _ => return Option::None,
    })
}
