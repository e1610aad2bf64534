//! The paper's fuzzy-PID gain scheduler (section 4.2, Figs. 5–7, Tables 2–4), built in.
//!
//! Inputs, in this order: `e` (body-offset error, **mm**, range [−30, 30]) and `ec` (its rate,
//! **mm/s**, range [−15, 15]); outputs, in this order: `dKp` ∈ [−0.6, 0.6], `dKi` ∈ [−0.18, 0.18],
//! `dKd` ∈ [−0.06, 0.06]. The engine works in the paper's units because its ranges are the
//! paper's; callers in SI convert (δ in m × 1000).
//!
//! Sets: 7 evenly spaced (NB, NM, NS, ZO, PS, PM, PB) with step h = (hi − lo)/6 and centres
//! lo + k·h, as MATLAB's designer lays them out. Inputs are Gaussians with
//! σ = (h/2)/√(2 ln 2) (neighbours cross at μ = 0.5); outputs are triangles [c − h, c, c + h].
//! Min/max/min, maximum aggregation, exact centroid. The rule tables are documented in
//! `docs/fuzzy.md`; [`DkdTable`] picks Table 4 as printed (a copy of Table 2) or the classic one.

use crate::defuzz::{Defuzzifier, Sampling};
use crate::engine::{
    Antecedent, Consequent, Engine, EngineSpec, InputVariable, NoRuleFired, OutOfRange,
    OutputVariable, Rule, RuleBlock,
};
use crate::math;
use crate::term::{Membership, Term};
use alloc::format;
use alloc::vec::Vec;

/// Names of the seven sets, index 0..6.
pub const SET_NAMES: [&str; 7] = ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"];

const NB: u8 = 0;
const NM: u8 = 1;
const NS: u8 = 2;
const ZO: u8 = 3;
const PS: u8 = 4;
const PM: u8 = 5;
const PB: u8 = 6;

/// Rows e = NB..PB, columns ec = NB..PB: the set of the output.
pub type RuleTable = [[u8; 7]; 7];

/// Table 2 (ΔKp), as printed.
pub const TABLE_DKP: RuleTable = [
    [PB, PB, PM, PM, PS, ZO, ZO],
    [PB, PB, PM, PS, PS, ZO, NS],
    [PM, PM, PM, PS, ZO, NS, NS],
    [PM, PM, PS, ZO, NS, NM, NM],
    [PS, PS, ZO, NS, NS, NM, NM],
    [PS, ZO, NS, NM, NM, NM, NB],
    [ZO, ZO, NM, NM, NM, NB, NB],
];

/// Table 3 (ΔKi), as printed. Differs from the classic table in one cell: (e = PS, ec = ZO)
/// is ZO here, PS in the classic table.
pub const TABLE_DKI: RuleTable = [
    [NB, NB, NM, NM, NS, ZO, ZO],
    [NB, NB, NM, NS, NS, ZO, ZO],
    [NB, NM, NS, NS, ZO, PS, PS],
    [NM, NM, NS, ZO, PS, PM, PM],
    [NM, NS, ZO, ZO, PS, PM, PB],
    [ZO, ZO, PS, PS, PM, PB, PB],
    [ZO, ZO, PS, PM, PM, PB, PB],
];

/// Table 4 (ΔKd) as printed: a cell-for-cell copy of Table 2.
pub const TABLE_DKD_PRINTED: RuleTable = TABLE_DKP;

/// The commonly published fuzzy-PID ΔKd table.
pub const TABLE_DKD_CLASSIC: RuleTable = [
    [PS, NS, NB, NB, NB, NM, PS],
    [PS, NS, NB, NM, NM, NS, ZO],
    [ZO, NS, NM, NM, NS, NS, ZO],
    [ZO, NS, NS, NS, NS, NS, ZO],
    [ZO, ZO, ZO, ZO, ZO, ZO, ZO],
    [PB, NS, PS, PS, PS, PS, PB],
    [PB, PM, PM, PM, PS, PS, PB],
];

/// Which ΔKd rule table the controller uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DkdTable {
    /// Table 4 exactly as printed (identical to Table 2): faithful to the paper. The default.
    #[default]
    AsPrinted,
    /// The classic ΔKd table of the fuzzy-PID literature.
    Classic,
}

impl DkdTable {
    pub fn table(self) -> &'static RuleTable {
        match self {
            DkdTable::AsPrinted => &TABLE_DKD_PRINTED,
            DkdTable::Classic => &TABLE_DKD_CLASSIC,
        }
    }
}

/// Variable ranges as (name, lo, hi, step numerator, step denominator): step h = num/den so
/// that centres k·num/den are the correctly rounded decimals (0.6, not 0.6000000000000001).
const INPUTS: [(&str, f64, f64, f64, f64); 2] =
    [("e", -30.0, 30.0, 10.0, 1.0), ("ec", -15.0, 15.0, 5.0, 1.0)];
const OUTPUTS: [(&str, f64, f64, f64, f64); 3] = [
    ("dKp", -0.6, 0.6, 2.0, 10.0),
    ("dKi", -0.18, 0.18, 6.0, 100.0),
    ("dKd", -0.06, 0.06, 2.0, 100.0),
];

/// σ of a Gaussian whose neighbours h apart cross at μ = 0.5.
pub fn half_crossing_sigma(h: f64) -> f64 {
    (0.5 * h) / math::sqrt(2.0 * math::ln(2.0))
}

/// The paper's controller with the chosen ΔKd table.
pub fn fuzzy_pid(dkd: DkdTable) -> Engine {
    let inputs = INPUTS
        .iter()
        .map(|&(name, lo, hi, num, den)| {
            let sigma = half_crossing_sigma(num / den);
            let terms = (0..7)
                .map(|k| {
                    let mean = ((k as f64 - 3.0) * num) / den;
                    Term::new(SET_NAMES[k], Membership::Gaussian { mean, sigma })
                })
                .collect();
            InputVariable::new(name, lo, hi, terms)
        })
        .collect();
    let outputs = OUTPUTS
        .iter()
        .map(|&(name, lo, hi, num, den)| {
            let terms = (0..7)
                .map(|k| {
                    let at = |j: f64| ((k as f64 - 3.0 + j) * num) / den;
                    Term::new(
                        SET_NAMES[k],
                        Membership::Triangle {
                            a: at(-1.0),
                            b: at(0.0),
                            c: at(1.0),
                        },
                    )
                })
                .collect();
            let mut v = OutputVariable::new(name, lo, hi, terms);
            v.defuzzifier = Defuzzifier::Centroid(Sampling::Exact);
            v
        })
        .collect();
    let tables = [&TABLE_DKP, &TABLE_DKI, dkd.table()];
    let mut rules = Vec::with_capacity(49);
    for (e, ec) in (0..7).flat_map(|e| (0..7).map(move |ec| (e, ec))) {
        rules.push(Rule {
            antecedent: Antecedent::is(0, e).and(Antecedent::is(1, ec)),
            consequents: tables
                .iter()
                .enumerate()
                .map(|(o, table)| Consequent {
                    output: o,
                    term: table[e][ec] as usize,
                    negated: false,
                })
                .collect(),
            weight: 1.0,
        });
    }
    let spec = EngineSpec {
        name: match dkd {
            DkdTable::AsPrinted => "paper_fuzzy_pid".into(),
            DkdTable::Classic => "paper_fuzzy_pid_classic_dkd".into(),
        },
        description: format!(
            "Fuzzy PID gain scheduler of the paper (section 4.2, Tables 2-4; dKd table: {dkd:?})"
        ),
        inputs,
        outputs,
        rule_blocks: alloc::vec![RuleBlock::new(rules)],
        out_of_range: OutOfRange::Clamp,
        no_rule_fired: NoRuleFired::MidRange,
        activation_threshold: 0.0,
    };
    Engine::new(spec).expect("the built-in paper controller is valid")
}

/// `controllers/paper_fuzzy_pid.fis` (Table 4 as printed), compiled in.
pub const PAPER_FIS: &str = include_str!("../../../controllers/paper_fuzzy_pid.fis");
/// `controllers/paper_fuzzy_pid_classic_dkd.fis` (classic ΔKd table), compiled in.
pub const PAPER_CLASSIC_DKD_FIS: &str =
    include_str!("../../../controllers/paper_fuzzy_pid_classic_dkd.fis");
