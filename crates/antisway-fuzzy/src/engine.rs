//! The engine: variables, rules, policies and the allocation-free evaluation.

use crate::defuzz::{self, Defuzzifier, Sampling};
use crate::math;
use crate::norm::{SNorm, TNorm};
use crate::term::{Compact, Membership, Term};
use alloc::boxed::Box;
use alloc::format;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

/// An input: a name, the range the designer meant it for, and its terms.
#[derive(Clone, Debug, PartialEq)]
pub struct InputVariable {
    pub name: String,
    pub minimum: f64,
    pub maximum: f64,
    pub terms: Vec<Term>,
}

/// An output: range, terms, how implied terms are aggregated, and the defuzzifier.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputVariable {
    pub name: String,
    pub minimum: f64,
    pub maximum: f64,
    pub terms: Vec<Term>,
    /// How the implied consequents of all rules are combined (MATLAB's AggMethod).
    pub aggregation: SNorm,
    pub defuzzifier: Defuzzifier,
    /// Used by [`NoRuleFired::DefaultValue`]; `None` means the middle of the range.
    pub default_value: Option<f64>,
}

impl InputVariable {
    pub fn new(name: impl Into<String>, minimum: f64, maximum: f64, terms: Vec<Term>) -> Self {
        InputVariable {
            name: name.into(),
            minimum,
            maximum,
            terms,
        }
    }
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == name)
    }
}

impl OutputVariable {
    /// A Mamdani output with maximum aggregation and the exact centroid.
    pub fn new(name: impl Into<String>, minimum: f64, maximum: f64, terms: Vec<Term>) -> Self {
        OutputVariable {
            name: name.into(),
            minimum,
            maximum,
            terms,
            aggregation: SNorm::Maximum,
            defuzzifier: Defuzzifier::Centroid(Sampling::Exact),
            default_value: None,
        }
    }
    pub fn term_index(&self, name: &str) -> Option<usize> {
        self.terms.iter().position(|t| t.name == name)
    }
    /// The middle of the range: the output when no rule fires under [`NoRuleFired::MidRange`].
    pub fn mid_range(&self) -> f64 {
        0.5 * (self.minimum + self.maximum)
    }
}

/// The "if" part of a rule.
#[derive(Clone, Debug, PartialEq)]
pub enum Antecedent {
    /// `input is term` (or `input is not term`: 1 − μ).
    Is {
        input: usize,
        term: usize,
        negated: bool,
    },
    And(Box<Antecedent>, Box<Antecedent>),
    Or(Box<Antecedent>, Box<Antecedent>),
}

impl Antecedent {
    pub fn is(input: usize, term: usize) -> Self {
        Antecedent::Is {
            input,
            term,
            negated: false,
        }
    }
    pub fn and(self, other: Antecedent) -> Self {
        Antecedent::And(Box::new(self), Box::new(other))
    }
    pub fn or(self, other: Antecedent) -> Self {
        Antecedent::Or(Box::new(self), Box::new(other))
    }

    fn degree(&self, memberships: &[f64], offsets: &[usize], and: TNorm, or: SNorm) -> f64 {
        match self {
            Antecedent::Is {
                input,
                term,
                negated,
            } => {
                let mu = memberships[offsets[*input] + *term];
                if *negated {
                    1.0 - mu
                } else {
                    mu
                }
            }
            Antecedent::And(a, b) => and.apply(
                a.degree(memberships, offsets, and, or),
                b.degree(memberships, offsets, and, or),
            ),
            Antecedent::Or(a, b) => or.apply(
                a.degree(memberships, offsets, and, or),
                b.degree(memberships, offsets, and, or),
            ),
        }
    }

    /// How many `input is term` leaves the tree has, counted without recursion (so that a
    /// tree too deep to walk recursively can still be measured and refused).
    pub fn leaf_count(&self) -> usize {
        let mut stack: Vec<&Antecedent> = vec![self];
        let mut n = 0;
        while let Some(a) = stack.pop() {
            match a {
                Antecedent::Is { .. } => n += 1,
                Antecedent::And(x, y) | Antecedent::Or(x, y) => {
                    stack.push(x);
                    stack.push(y);
                }
            }
        }
        n
    }

    fn visit(&self, f: &mut dyn FnMut(usize, usize)) {
        match self {
            Antecedent::Is { input, term, .. } => f(*input, *term),
            Antecedent::And(a, b) | Antecedent::Or(a, b) => {
                a.visit(f);
                b.visit(f);
            }
        }
    }
}

/// One part of a rule's "then": `output is term` (or `is not term`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Consequent {
    pub output: usize,
    pub term: usize,
    pub negated: bool,
}

/// `if antecedent then consequents with weight`.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    pub antecedent: Antecedent,
    pub consequents: Vec<Consequent>,
    /// Multiplies the firing strength (MATLAB's rule weight, fuzzylite's `with`).
    pub weight: f64,
}

/// Rules sharing their norms.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleBlock {
    pub name: String,
    pub conjunction: TNorm,
    pub disjunction: SNorm,
    /// How a rule's firing strength shapes its consequent term (fuzzylite's implication).
    pub implication: TNorm,
    pub rules: Vec<Rule>,
}

impl RuleBlock {
    /// Minimum/maximum/minimum, MATLAB's Mamdani defaults.
    pub fn new(rules: Vec<Rule>) -> Self {
        RuleBlock {
            name: String::new(),
            conjunction: TNorm::Minimum,
            disjunction: SNorm::Maximum,
            implication: TNorm::Minimum,
            rules,
        }
    }
}

/// What to do with an input outside its variable's range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OutOfRange {
    /// Clip to the range, as scikit-fuzzy does, and report it in [`Status`]. The default:
    /// a controller saturating at the edge sets is what a designer of the rule table expects.
    #[default]
    Clamp,
    /// Evaluate the value as given, as MATLAB does (it warns); reported in [`Status`].
    Evaluate,
    /// Refuse with [`EvalError::InputOutOfRange`].
    Error,
}

/// What an output is when no rule fires (or the aggregated shape has no area).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NoRuleFired {
    /// The middle of the output range, as MATLAB does. The default: for the paper's symmetric
    /// gain corrections it means "no correction".
    #[default]
    MidRange,
    /// The output's `default_value` (fuzzylite's `default:`), mid-range when it has none.
    DefaultValue,
    /// Refuse with [`EvalError::NoRuleFired`].
    Error,
}

/// Everything that defines an engine; [`Engine::new`] checks it and plans the evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct EngineSpec {
    pub name: String,
    pub description: String,
    pub inputs: Vec<InputVariable>,
    pub outputs: Vec<OutputVariable>,
    pub rule_blocks: Vec<RuleBlock>,
    pub out_of_range: OutOfRange,
    pub no_rule_fired: NoRuleFired,
    /// Rules whose firing strength is at or below this are ignored. 0 (MATLAB, scikit-fuzzy);
    /// fuzzylite uses 1e-6 (its `Op::isGt(degree, 0)` tolerance).
    pub activation_threshold: f64,
}

/// Most input variables an engine may have. A `.fis` rule names every input, so this also
/// bounds the length of its antecedent; far beyond any hand-written system.
pub const MAX_INPUTS: usize = 256;
/// Most output variables (each has its own bit in [`Status::outputs_defaulted`]).
pub const MAX_OUTPUTS: usize = 64;
/// Most `input is term` parts in one rule's antecedent. The antecedent is a binary tree that
/// evaluation, cloning, dropping and the file writers walk recursively; with at most this many
/// leaves it is at most this deep, which any thread's stack holds (a test walks a tree at the
/// limit on a 256 KiB stack).
pub const MAX_ANTECEDENT_TERMS: usize = 256;

/// A problem with an engine definition (found by [`Engine::new`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    #[error("engine has no {0}")]
    Empty(&'static str),
    #[error(
        "variable `{variable}`: range [{}, {}] must be finite with minimum < maximum (and a finite width)",
        crate::term::compact(.minimum),
        crate::term::compact(.maximum)
    )]
    BadRange {
        variable: String,
        minimum: f64,
        maximum: f64,
    },
    #[error("variable `{variable}`, term `{term}`: {reason}")]
    BadTerm {
        variable: String,
        term: String,
        reason: String,
    },
    #[error("rule {rule} of block {block}: {reason}")]
    BadRule {
        block: usize,
        rule: usize,
        reason: String,
    },
    /// A problem with an output as a whole, or with one of its terms in the light of its
    /// range (`term` names it; the reason says it too).
    #[error("output `{output}`: {reason}")]
    BadOutput {
        output: String,
        term: Option<String>,
        reason: String,
    },
    #[error("variable `{0}` has no terms; a variable needs at least one (is the file truncated?)")]
    NoTerms(String),
    /// More of something than the engine's fixed limits ([`MAX_INPUTS`], [`MAX_OUTPUTS`],
    /// [`MAX_ANTECEDENT_TERMS`]).
    #[error("{what}: {got} is more than the limit of {limit}")]
    TooMany {
        what: String,
        got: usize,
        limit: usize,
    },
    /// Two variables (inputs and outputs together) with one name: rules and CSV columns name
    /// variables, so names must be unique.
    #[error("two variables are named `{0}`; variable names (inputs and outputs together) must be unique")]
    DuplicateVariable(String),
    /// Every output would always come from the [`NoRuleFired`] policy: almost surely a
    /// truncated file, and a controller built from it would silently do nothing.
    #[error(
        "the system has no rules, so every output would be the no-rule-fired value; \
         add rules (is the file truncated?)"
    )]
    NoRules,
}

/// A problem with one evaluation. Outputs may be partly written when this is returned.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum EvalError {
    #[error("expected {expected} inputs, got {got}")]
    InputCount { expected: usize, got: usize },
    #[error("expected room for {expected} outputs, got {got}")]
    OutputCount { expected: usize, got: usize },
    #[error("input {index} is not a finite number")]
    NonFiniteInput { index: usize },
    #[error(
        "input {index} = {} is outside its range [{}, {}]",
        crate::term::compact(.value),
        crate::term::compact(.minimum),
        crate::term::compact(.maximum)
    )]
    InputOutOfRange {
        index: usize,
        value: f64,
        minimum: f64,
        maximum: f64,
    },
    #[error("no rule fired for output {output}")]
    NoRuleFired { output: usize },
    /// The defuzzifier's result overflowed (or became NaN); not a "no rule fired" case, and
    /// never replaced by a default. Load-time checks make this unreachable for ordinary
    /// systems; it remains as the last guard of "never NaN".
    #[error("output {output}: the defuzzified value is not a finite number (floating-point overflow in the output's range or terms)")]
    NonFiniteOutput { output: usize },
    #[error("the scratch memory was made by another engine (use this engine's `scratch()`)")]
    ForeignScratch,
}

impl EvalError {
    /// The same message with variables named rather than numbered (`input \`e\` = 100 …`
    /// instead of `input 0 = 100 …`); `engine` must be the one that returned the error.
    pub fn named<'a>(&'a self, engine: &'a Engine) -> NamedEvalError<'a> {
        NamedEvalError {
            error: self,
            engine,
        }
    }
}

/// [`EvalError`] displayed with the engine's variable names; see [`EvalError::named`].
pub struct NamedEvalError<'a> {
    error: &'a EvalError,
    engine: &'a Engine,
}

impl core::fmt::Display for NamedEvalError<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let input = |i: usize| self.engine.inputs().get(i).map(|v| v.name.as_str());
        match *self.error {
            EvalError::NonFiniteInput { index } => match input(index) {
                Some(name) => write!(f, "input `{name}` is not a finite number"),
                None => write!(f, "{}", self.error),
            },
            EvalError::InputOutOfRange {
                index,
                value,
                minimum,
                maximum,
            } => match input(index) {
                Some(name) => write!(
                    f,
                    "input `{name}` = {} is outside its range [{}, {}]",
                    Compact(value),
                    Compact(minimum),
                    Compact(maximum)
                ),
                None => write!(f, "{}", self.error),
            },
            EvalError::NoRuleFired { output } => match self.engine.outputs().get(output) {
                Some(v) => write!(f, "no rule fired for output `{}`", v.name),
                None => write!(f, "{}", self.error),
            },
            EvalError::NonFiniteOutput { output } => match self.engine.outputs().get(output) {
                Some(v) => write!(
                    f,
                    "output `{}`: the defuzzified value is not a finite number (floating-point overflow in the output's range or terms)",
                    v.name
                ),
                None => write!(f, "{}", self.error),
            },
            _ => write!(f, "{}", self.error),
        }
    }
}

/// What happened in one successful evaluation, beyond the numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Status {
    /// Bit i set: input i was outside its range (clamped or evaluated as given, per policy).
    /// Inputs beyond 63 share bit 63.
    pub inputs_out_of_range: u64,
    /// Bit o set: output o came from the [`NoRuleFired`] policy, not from the rules.
    pub outputs_defaulted: u64,
}

impl Status {
    /// Nothing was clamped and every output came from its rules.
    pub fn is_clean(&self) -> bool {
        self.inputs_out_of_range == 0 && self.outputs_defaulted == 0
    }
}

fn bit(i: usize) -> u64 {
    1u64 << i.min(63)
}

/// Working memory of one evaluation; sized once by [`Engine::scratch`].
#[derive(Clone, Debug, PartialEq)]
pub struct Scratch {
    inputs: Vec<f64>,
    memberships: Vec<f64>,
    /// Firing strength of every consequent of every rule (after weight and threshold).
    activations: Vec<f64>,
    /// Per output term: S-norm (maximum) of the activations naming it.
    term_degrees: Vec<f64>,
}

/// Precomputed piecewise-linear layout of an output (see [`crate::defuzz`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PlPlan {
    pub segments: Vec<PlSegment>,
    pub pieces: Vec<PlPiece>,
    pub implication: TNorm,
}

impl PlPlan {
    /// The aggregated membership at x from the stored lines (only the sets covering x's
    /// segment are looked at). At a segment boundary both neighbours count, which gives a
    /// vertical edge its top value, as the membership functions themselves do.
    pub(crate) fn value(&self, degrees: &[f64], x: f64) -> f64 {
        let segs = &self.segments;
        let (first, last) = match (segs.first(), segs.last()) {
            (Some(f), Some(l)) => (f, l),
            _ => return 0.0,
        };
        if x < first.x0 || x > last.x1 {
            return 0.0;
        }
        // Last segment starting at or before x.
        let k = segs.partition_point(|s| s.x0 <= x).saturating_sub(1);
        let mut v = self.segment_value(&segs[k], degrees, x);
        if k > 0 && x == segs[k].x0 {
            v = v.max(self.segment_value(&segs[k - 1], degrees, x));
        }
        v
    }

    #[inline]
    pub(crate) fn segment_value(&self, seg: &PlSegment, degrees: &[f64], x: f64) -> f64 {
        let clip = self.implication == TNorm::Minimum;
        let mut v = 0.0f64;
        let first = seg.first as usize;
        for p in &self.pieces[first..first + seg.count as usize] {
            let a = degrees[p.term as usize];
            if a > 0.0 {
                let l = p.slope * x + p.intercept;
                let g = if clip {
                    if l < a {
                        l
                    } else {
                        a
                    }
                } else {
                    a * l
                };
                if g > v {
                    v = g;
                }
            }
        }
        v
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlSegment {
    pub x0: f64,
    pub x1: f64,
    pub first: u32,
    pub count: u32,
    /// Exactly two pieces: the first rises from 0 at x0 to 1 at x1, the second falls from 1
    /// to 0 (neighbouring sets of a triangular partition), so a closed form applies.
    pub partition: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PlPiece {
    pub term: u32,
    pub slope: f64,
    pub intercept: f64,
}

/// Most terms overlapping one segment of an output the exact centroid handles.
pub(crate) const MAX_PIECES: usize = 8;

/// How each output's aggregated shape is evaluated.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct OutputPlan {
    /// Aggregation by maximum with one implication for all blocks: per-term degrees suffice.
    pub per_term: Option<TNorm>,
    /// Set when the exact closed form applies (per_term with min/product, linear terms).
    pub piecewise: Option<PlPlan>,
}

/// A checked, ready-to-evaluate fuzzy inference system.
///
/// Evaluation ([`Engine::process`] or [`Engine::process_with`]) allocates nothing and never
/// writes a NaN: see [`OutOfRange`] and [`NoRuleFired`] for the two policies.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    spec: EngineSpec,
    input_offsets: Vec<usize>,
    output_offsets: Vec<usize>,
    /// Per rule block, per rule: offset of its first consequent in `Scratch::activations`.
    consequent_offsets: Vec<Vec<usize>>,
    plans: Vec<OutputPlan>,
    /// The rules flattened for speed, when every antecedent is all-and or all-or.
    program: Option<RuleProgram>,
    /// The commonest shape (every rule `a and b` under the minimum, weight 1, at most four
    /// consequents, all outputs aggregated per term): a tight loop.
    min_pairs: Option<Vec<MinPair>>,
    /// Per input: evenly spaced Gaussians of one σ, evaluated with 3 `exp` instead of n.
    gauss_families: Vec<Option<GaussFamily>>,
    scratch_sizes: [usize; 3],
    scratch: Scratch,
}

impl Engine {
    /// Checks the definition (ranges, term parameters, rule indices) and plans the evaluation.
    pub fn new(spec: EngineSpec) -> Result<Engine, BuildError> {
        if spec.inputs.is_empty() {
            return Err(BuildError::Empty("input variables"));
        }
        if spec.outputs.is_empty() {
            return Err(BuildError::Empty("output variables"));
        }
        for (what, got, limit) in [
            ("input variables", spec.inputs.len(), MAX_INPUTS),
            ("output variables", spec.outputs.len(), MAX_OUTPUTS),
        ] {
            if got > limit {
                return Err(BuildError::TooMany {
                    what: what.into(),
                    got,
                    limit,
                });
            }
        }
        {
            let mut names: Vec<&str> = spec
                .inputs
                .iter()
                .map(|v| v.name.as_str())
                .chain(spec.outputs.iter().map(|v| v.name.as_str()))
                .collect();
            names.sort_unstable();
            if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
                return Err(BuildError::DuplicateVariable(w[0].into()));
            }
        }
        let check_range = |name: &str, lo: f64, hi: f64| {
            // The width must be finite too: [-1e308, 1e308] has an infinite one.
            if lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite() {
                Ok(())
            } else {
                Err(BuildError::BadRange {
                    variable: name.into(),
                    minimum: lo,
                    maximum: hi,
                })
            }
        };
        let check_terms = |name: &str, terms: &[Term], sugeno_ok: bool| {
            if terms.is_empty() {
                return Err(BuildError::NoTerms(name.into()));
            }
            for (k, t) in terms.iter().enumerate() {
                if terms[..k].iter().any(|u| u.name == t.name) {
                    return Err(BuildError::BadTerm {
                        variable: name.into(),
                        term: t.name.clone(),
                        reason: "a second term with this name; rules name terms, so a variable's term names must be unique".into(),
                    });
                }
                t.membership.validate().map_err(|r| BuildError::BadTerm {
                    variable: name.into(),
                    term: t.name.clone(),
                    reason: r.into(),
                })?;
                if !sugeno_ok && matches!(t.membership, Membership::Linear { .. }) {
                    return Err(BuildError::BadTerm {
                        variable: name.into(),
                        term: t.name.clone(),
                        reason:
                            "Linear terms are only allowed on Sugeno outputs (weighted average/sum)"
                                .into(),
                    });
                }
            }
            Ok(())
        };
        for v in &spec.inputs {
            check_range(&v.name, v.minimum, v.maximum)?;
            check_terms(&v.name, &v.terms, false)?;
        }
        for v in &spec.outputs {
            check_range(&v.name, v.minimum, v.maximum)?;
            check_terms(&v.name, &v.terms, v.defuzzifier.is_sugeno())?;
            if let Some(d) = v.default_value {
                if !d.is_finite() {
                    return Err(BuildError::BadOutput {
                        output: v.name.clone(),
                        term: None,
                        reason: "default value must be finite (NaN is never returned)".into(),
                    });
                }
            }
            if let Some(n) = v.defuzzifier.sampling().and_then(|s| s.points()) {
                if n < 2 {
                    return Err(BuildError::BadOutput {
                        output: v.name.clone(),
                        term: None,
                        reason: "defuzzifier resolution must be at least 2".into(),
                    });
                }
            }
            if v.defuzzifier.is_sugeno() {
                for t in &v.terms {
                    if !matches!(
                        t.membership,
                        Membership::Constant { .. } | Membership::Linear { .. }
                    ) {
                        return Err(BuildError::BadTerm {
                            variable: v.name.clone(),
                            term: t.name.clone(),
                            reason: format!(
                                "a weighted-average/weighted-sum (Sugeno) output's terms must be Constant or Linear, got {}",
                                t.membership.kind()
                            ),
                        });
                    }
                }
            } else {
                check_mamdani_output(v)?;
            }
            if v.defuzzifier.is_sugeno() {
                for t in &v.terms {
                    if let Membership::Linear { coefficients } = &t.membership {
                        if coefficients.len() != spec.inputs.len() + 1 {
                            return Err(BuildError::BadTerm {
                                variable: v.name.clone(),
                                term: t.name.clone(),
                                reason: format!(
                                    "a linear term needs {} coefficients (one per input, then the constant), got {}",
                                    spec.inputs.len() + 1,
                                    coefficients.len()
                                ),
                            });
                        }
                    }
                }
            }
        }
        if spec.rule_blocks.iter().all(|b| b.rules.is_empty()) {
            return Err(BuildError::NoRules);
        }
        if !(spec.activation_threshold >= 0.0 && spec.activation_threshold < 1.0) {
            return Err(BuildError::Empty(
                "valid activation threshold (need 0 <= t < 1)",
            ));
        }
        let mut input_offsets = Vec::with_capacity(spec.inputs.len());
        let mut n = 0;
        for v in &spec.inputs {
            input_offsets.push(n);
            n += v.terms.len();
        }
        let n_memberships = n;
        let mut output_offsets = Vec::with_capacity(spec.outputs.len());
        n = 0;
        for v in &spec.outputs {
            output_offsets.push(n);
            n += v.terms.len();
        }
        let n_output_terms = n;
        let mut consequent_offsets = Vec::with_capacity(spec.rule_blocks.len());
        let mut n_consequents = 0;
        for (bi, block) in spec.rule_blocks.iter().enumerate() {
            let mut offs = Vec::with_capacity(block.rules.len());
            for (ri, rule) in block.rules.iter().enumerate() {
                let bad = |reason: String| BuildError::BadRule {
                    block: bi + 1,
                    rule: ri + 1,
                    reason,
                };
                let leaves = rule.antecedent.leaf_count();
                if leaves > MAX_ANTECEDENT_TERMS {
                    return Err(BuildError::TooMany {
                        what: format!(
                            "rule {} of block {}: `input is term` parts in the antecedent",
                            ri + 1,
                            bi + 1
                        ),
                        got: leaves,
                        limit: MAX_ANTECEDENT_TERMS,
                    });
                }
                if !(rule.weight.is_finite() && (0.0..=1.0).contains(&rule.weight)) {
                    return Err(bad(format!("weight {} must be in [0, 1]", rule.weight)));
                }
                let mut problem = None;
                rule.antecedent.visit(&mut |i, t| {
                    if problem.is_none() {
                        match spec.inputs.get(i) {
                            None => problem = Some(format!("input {} does not exist", i + 1)),
                            Some(v) if t >= v.terms.len() => {
                                problem = Some(format!("input `{}` has no term {}", v.name, t + 1))
                            }
                            _ => {}
                        }
                    }
                });
                if let Some(p) = problem {
                    return Err(bad(p));
                }
                if rule.consequents.is_empty() {
                    return Err(bad("a rule needs at least one consequent".into()));
                }
                for c in &rule.consequents {
                    match spec.outputs.get(c.output) {
                        None => return Err(bad(format!("output {} does not exist", c.output + 1))),
                        Some(v) if c.term >= v.terms.len() => {
                            return Err(bad(format!(
                                "output `{}` has no term {}",
                                v.name,
                                c.term + 1
                            )))
                        }
                        _ => {}
                    }
                }
                offs.push(n_consequents);
                n_consequents += rule.consequents.len();
            }
            consequent_offsets.push(offs);
        }
        let plans: Vec<OutputPlan> = (0..spec.outputs.len())
            .map(|o| plan_output(&spec, o))
            .collect();
        let program = RuleProgram::build(&spec, &input_offsets, &output_offsets, &plans);
        let min_pairs = program
            .as_ref()
            .and_then(|p| MinPair::build(&spec, p, &plans));
        let gauss_families = spec
            .inputs
            .iter()
            .map(|v| GaussFamily::detect(&v.terms))
            .collect();
        let scratch = Scratch {
            inputs: vec![0.0; spec.inputs.len()],
            memberships: vec![0.0; n_memberships],
            activations: vec![0.0; n_consequents],
            term_degrees: vec![0.0; n_output_terms],
        };
        Ok(Engine {
            spec,
            input_offsets,
            output_offsets,
            consequent_offsets,
            program,
            min_pairs,
            gauss_families,
            plans,
            scratch_sizes: [n_memberships, n_consequents, n_output_terms],
            scratch,
        })
    }

    pub fn spec(&self) -> &EngineSpec {
        &self.spec
    }
    pub fn into_spec(self) -> EngineSpec {
        self.spec
    }
    pub fn name(&self) -> &str {
        &self.spec.name
    }
    pub fn inputs(&self) -> &[InputVariable] {
        &self.spec.inputs
    }
    pub fn outputs(&self) -> &[OutputVariable] {
        &self.spec.outputs
    }
    pub fn rule_blocks(&self) -> &[RuleBlock] {
        &self.spec.rule_blocks
    }
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.spec.inputs.iter().position(|v| v.name == name)
    }
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.spec.outputs.iter().position(|v| v.name == name)
    }

    /// The same engine with every output's defuzzifier sampling replaced (e.g. to compare the
    /// exact centroid with MATLAB's 101 points). Sugeno outputs are left alone.
    pub fn with_sampling(&self, sampling: Sampling) -> Result<Engine, BuildError> {
        let mut spec = self.spec.clone();
        for o in &mut spec.outputs {
            o.defuzzifier = o.defuzzifier.with_sampling(sampling);
        }
        Engine::new(spec)
    }

    /// The same engine under other policies.
    pub fn with_policies(&self, out_of_range: OutOfRange, no_rule_fired: NoRuleFired) -> Engine {
        let mut e = self.clone();
        e.spec.out_of_range = out_of_range;
        e.spec.no_rule_fired = no_rule_fired;
        e
    }

    /// Whether `Sampling::Exact` on output `o` uses the closed form (piecewise-linear terms,
    /// maximum aggregation, minimum or product implication) rather than quadrature.
    pub fn has_closed_form(&self, o: usize) -> bool {
        self.plans.get(o).is_some_and(|p| p.piecewise.is_some())
    }

    /// Working memory for [`Engine::process_with`] (the only allocation; do it once).
    pub fn scratch(&self) -> Scratch {
        self.scratch.clone()
    }

    /// Evaluates using the engine's own working memory: `inputs` in variable order, one
    /// value per output written to `outputs`. Allocation-free.
    pub fn process(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<Status, EvalError> {
        let mut scratch = core::mem::replace(&mut self.scratch, EMPTY_SCRATCH);
        let r = self.process_with(&mut scratch, inputs, outputs);
        self.scratch = scratch;
        r
    }

    /// Evaluates with caller-held working memory (for sharing one `&Engine` across threads).
    pub fn process_with(
        &self,
        scratch: &mut Scratch,
        inputs: &[f64],
        outputs: &mut [f64],
    ) -> Result<Status, EvalError> {
        let spec = &self.spec;
        if inputs.len() != spec.inputs.len() {
            return Err(EvalError::InputCount {
                expected: spec.inputs.len(),
                got: inputs.len(),
            });
        }
        if outputs.len() != spec.outputs.len() {
            return Err(EvalError::OutputCount {
                expected: spec.outputs.len(),
                got: outputs.len(),
            });
        }
        if scratch.memberships.len() != self.scratch_sizes[0]
            || scratch.activations.len() != self.scratch_sizes[1]
            || scratch.term_degrees.len() != self.scratch_sizes[2]
            || scratch.inputs.len() != spec.inputs.len()
        {
            return Err(EvalError::ForeignScratch);
        }
        let mut status = Status::default();
        for (i, (&x, v)) in inputs.iter().zip(&spec.inputs).enumerate() {
            if !x.is_finite() {
                return Err(EvalError::NonFiniteInput { index: i });
            }
            let mut x = x;
            if x < v.minimum || x > v.maximum {
                status.inputs_out_of_range |= bit(i);
                match spec.out_of_range {
                    OutOfRange::Clamp => x = x.clamp(v.minimum, v.maximum),
                    OutOfRange::Evaluate => {}
                    OutOfRange::Error => {
                        return Err(EvalError::InputOutOfRange {
                            index: i,
                            value: x,
                            minimum: v.minimum,
                            maximum: v.maximum,
                        })
                    }
                }
            }
            scratch.inputs[i] = x;
            let off = self.input_offsets[i];
            let mu = &mut scratch.memberships[off..off + v.terms.len()];
            match &self.gauss_families[i] {
                Some(g) => g.fill(x, mu),
                None => {
                    for (m, t) in mu.iter_mut().zip(&v.terms) {
                        *m = t.membership.eval(x);
                    }
                }
            }
        }
        // Fire the rules and collect per-term degrees where the aggregation allows it.
        for d in scratch.term_degrees.iter_mut() {
            *d = 0.0;
        }
        let threshold = spec.activation_threshold;
        if let Some(fast) = &self.min_pairs {
            let mu = &scratch.memberships;
            let td = &mut scratch.term_degrees;
            for r in fast {
                let (a, b) = (mu[r.leaves[0] as usize], mu[r.leaves[1] as usize]);
                let w = if a < b { a } else { b };
                let w = if w <= threshold { 0.0 } else { w };
                for &slot in &r.slots[..r.n as usize] {
                    let d = &mut td[slot as usize];
                    if w > *d {
                        *d = w;
                    }
                }
            }
        } else if let Some(prog) = &self.program {
            let mu = &scratch.memberships;
            for r in &prog.rules {
                let block = &spec.rule_blocks[r.block as usize];
                let leaves = &prog.leaves[r.leaves.0 as usize..r.leaves.1 as usize];
                let leaf = |l: u32| {
                    let m = mu[(l & LEAF_INDEX) as usize];
                    if l & LEAF_NEGATED != 0 {
                        1.0 - m
                    } else {
                        m
                    }
                };
                let mut d = leaf(leaves[0]);
                for &l in &leaves[1..] {
                    d = if r.or {
                        block.disjunction.apply(d, leaf(l))
                    } else {
                        block.conjunction.apply(d, leaf(l))
                    };
                }
                let mut w = r.weight * d;
                if w <= threshold || w.is_nan() {
                    w = 0.0;
                }
                for k in r.consequents.0 as usize..r.consequents.1 as usize {
                    scratch.activations[k] = w;
                    let slot = prog.slots[k];
                    if slot != NO_SLOT && w > scratch.term_degrees[slot as usize] {
                        scratch.term_degrees[slot as usize] = w;
                    }
                }
            }
        } else {
            for (bi, block) in spec.rule_blocks.iter().enumerate() {
                for (ri, rule) in block.rules.iter().enumerate() {
                    let mut w = rule.weight
                        * rule.antecedent.degree(
                            &scratch.memberships,
                            &self.input_offsets,
                            block.conjunction,
                            block.disjunction,
                        );
                    if w <= threshold || w.is_nan() {
                        w = 0.0;
                    }
                    let off = self.consequent_offsets[bi][ri];
                    for (k, c) in rule.consequents.iter().enumerate() {
                        scratch.activations[off + k] = w;
                        if self.plans[c.output].per_term.is_some() {
                            let slot =
                                &mut scratch.term_degrees[self.output_offsets[c.output] + c.term];
                            if w > *slot {
                                *slot = w;
                            }
                        }
                    }
                }
            }
        }
        // Defuzzify; write only when every output succeeded.
        let mut staged_defaults = 0u64;
        for o in 0..spec.outputs.len() {
            let value = defuzz::defuzzify(self, scratch, o);
            match value {
                Some(v) if v.is_finite() => outputs[o] = v,
                Some(_) => return Err(EvalError::NonFiniteOutput { output: o }),
                None => {
                    let var = &spec.outputs[o];
                    staged_defaults |= bit(o);
                    outputs[o] = match spec.no_rule_fired {
                        NoRuleFired::MidRange => var.mid_range(),
                        NoRuleFired::DefaultValue => var.default_value.unwrap_or(var.mid_range()),
                        NoRuleFired::Error => return Err(EvalError::NoRuleFired { output: o }),
                    };
                }
            }
        }
        status.outputs_defaulted = staged_defaults;
        Ok(status)
    }

    /// Convenience for tools and tests: evaluates into a new vector (allocates).
    pub fn eval(&self, inputs: &[f64]) -> Result<(alloc::vec::Vec<f64>, Status), EvalError> {
        let mut scratch = self.scratch();
        let mut out = vec![0.0; self.spec.outputs.len()];
        let status = self.process_with(&mut scratch, inputs, &mut out)?;
        Ok((out, status))
    }

    // ---- internals used by the defuzzifiers ----

    pub(crate) fn plan(&self, o: usize) -> &OutputPlan {
        &self.plans[o]
    }

    pub(crate) fn term_degrees<'a>(&self, scratch: &'a Scratch, o: usize) -> &'a [f64] {
        let off = self.output_offsets[o];
        &scratch.term_degrees[off..off + self.spec.outputs[o].terms.len()]
    }

    pub(crate) fn scratch_inputs<'a>(&self, scratch: &'a Scratch) -> &'a [f64] {
        &scratch.inputs
    }

    /// Calls `f(implication, degree, consequent)` for every fired consequent naming output `o`.
    pub(crate) fn for_each_activation(
        &self,
        scratch: &Scratch,
        o: usize,
        mut f: impl FnMut(TNorm, f64, &Consequent),
    ) {
        for (bi, block) in self.spec.rule_blocks.iter().enumerate() {
            for (ri, rule) in block.rules.iter().enumerate() {
                let off = self.consequent_offsets[bi][ri];
                for (k, c) in rule.consequents.iter().enumerate() {
                    let a = scratch.activations[off + k];
                    if c.output == o && a > 0.0 {
                        f(block.implication, a, c);
                    }
                }
            }
        }
    }

    /// The aggregated membership of output `o` at `x` for the current activations.
    pub(crate) fn aggregated(&self, scratch: &Scratch, o: usize, x: f64) -> f64 {
        let var = &self.spec.outputs[o];
        let plan = &self.plans[o];
        if let Some(pl) = &plan.piecewise {
            return pl.value(self.term_degrees(scratch, o), x);
        }
        if let Some(imp) = plan.per_term {
            let degrees = self.term_degrees(scratch, o);
            let mut acc = 0.0f64;
            for (t, &a) in var.terms.iter().zip(degrees) {
                if a > 0.0 {
                    let v = imp.apply(a, t.membership.eval(x));
                    if v > acc {
                        acc = v;
                    }
                }
            }
            acc
        } else {
            let mut acc = 0.0;
            self.for_each_activation(scratch, o, |imp, a, c| {
                let mu = var.terms[c.term].membership.eval(x);
                let mu = if c.negated { 1.0 - mu } else { mu };
                acc = var.aggregation.apply(acc, imp.apply(a, mu));
            });
            acc
        }
    }
}

/// A Mamdani output's range is where the defuzzifier integrates or searches: it must be
/// integrable in f64, and every term must reach into it with its peak.
fn check_mamdani_output(v: &OutputVariable) -> Result<(), BuildError> {
    let (lo, hi) = (v.minimum, v.maximum);
    let bad = |term: Option<&Term>, reason: String| BuildError::BadOutput {
        output: v.name.clone(),
        term: term.map(|t| t.name.clone()),
        reason,
    };
    // Moments are sums of width × position × μ terms (at most ~6 W M); keep them finite.
    let m = libm::fabs(lo).max(libm::fabs(hi));
    if !(16.0 * (hi - lo) * m).is_finite() {
        return Err(bad(None, format!(
            "range [{}, {}] is too wide for the defuzzifier in f64 (width × largest |bound| must stay below about 1e307); rescale the output",
            Compact(lo),
            Compact(hi)
        )));
    }
    for t in &v.terms {
        let Some((p0, p1)) = t.membership.core() else {
            // Monotone shapes (sigmoid, S, Z) and constants: the largest μ is at a range end.
            if t.membership.eval(lo) <= 0.0 && t.membership.eval(hi) <= 0.0 {
                return Err(bad(Some(t), format!(
                    "term `{}` is 0 over the whole range [{}, {}]; it could never contribute to the output",
                    t.name,
                    Compact(lo),
                    Compact(hi)
                )));
            }
            continue;
        };
        let x = if p1 < lo {
            lo
        } else if p0 > hi {
            hi
        } else {
            continue;
        };
        let peak = if p0 == p1 {
            format!("peaks at {}", Compact(p0))
        } else {
            format!("has its top over [{}, {}]", Compact(p0), Compact(p1))
        };
        let what = if t.membership.eval(x) <= 0.0 {
            "lies entirely outside"
        } else {
            "would be cut off by"
        };
        return Err(bad(Some(t), format!(
            "term `{}` {peak}, so it {what} the range [{}, {}]: the defuzzifier only looks inside the range, so the output could never reach that peak; widen the range to include every term's peak, or move the term",
            t.name,
            Compact(lo),
            Compact(hi)
        )));
    }
    Ok(())
}

const LEAF_NEGATED: u32 = 1 << 31;
const LEAF_INDEX: u32 = !LEAF_NEGATED;
const NO_SLOT: u32 = u32::MAX;

/// Flat rules: leaves are membership indices (top bit = `not`), slots are per-consequent
/// indices into the per-term degrees (or `NO_SLOT`).
#[derive(Clone, Debug, PartialEq)]
struct RuleProgram {
    rules: Vec<FlatRule>,
    leaves: Vec<u32>,
    slots: Vec<u32>,
}

#[derive(Clone, Debug, PartialEq)]
struct FlatRule {
    block: u32,
    or: bool,
    weight: f64,
    leaves: (u32, u32),
    consequents: (u32, u32),
}

impl RuleProgram {
    fn build(
        spec: &EngineSpec,
        input_offsets: &[usize],
        output_offsets: &[usize],
        plans: &[OutputPlan],
    ) -> Option<RuleProgram> {
        fn walk(a: &Antecedent, offs: &[usize], or: &mut Option<bool>, out: &mut Vec<u32>) -> bool {
            match a {
                Antecedent::Is {
                    input,
                    term,
                    negated,
                } => {
                    let idx = (offs[*input] + *term) as u32;
                    out.push(if *negated { idx | LEAF_NEGATED } else { idx });
                    true
                }
                Antecedent::And(x, y) | Antecedent::Or(x, y) => {
                    let is_or = matches!(a, Antecedent::Or(..));
                    if or.is_some_and(|o| o != is_or) {
                        return false;
                    }
                    *or = Some(is_or);
                    walk(x, offs, or, out) && walk(y, offs, or, out)
                }
            }
        }
        let mut p = RuleProgram {
            rules: Vec::new(),
            leaves: Vec::new(),
            slots: Vec::new(),
        };
        for (bi, block) in spec.rule_blocks.iter().enumerate() {
            for rule in &block.rules {
                let start = p.leaves.len() as u32;
                let mut or = None;
                if !walk(&rule.antecedent, input_offsets, &mut or, &mut p.leaves) {
                    return None;
                }
                let c0 = p.slots.len() as u32;
                for c in &rule.consequents {
                    p.slots.push(if plans[c.output].per_term.is_some() {
                        (output_offsets[c.output] + c.term) as u32
                    } else {
                        NO_SLOT
                    });
                }
                p.rules.push(FlatRule {
                    block: bi as u32,
                    or: or.unwrap_or(false),
                    weight: rule.weight,
                    leaves: (start, p.leaves.len() as u32),
                    consequents: (c0, p.slots.len() as u32),
                });
            }
        }
        Some(p)
    }
}

/// Gaussians with one σ and means m0 + k·h. With d = x − m_k the neighbour ratios are
/// μ_{k+1}/μ_k = exp((d·h − h²/2)/σ²) and μ_{k−1}/μ_k = exp((−d·h − h²/2)/σ²), and each ratio
/// changes by the constant exp(−h²/σ²) per step; starting from the nearest centre and walking
/// outwards keeps every factor ≤ 1 (no overflow), at a few ulps of extra rounding.
#[derive(Clone, Debug, PartialEq)]
struct GaussFamily {
    m0: f64,
    h: f64,
    inv_two_var: f64,
    step: f64,
    n: usize,
}

impl GaussFamily {
    fn detect(terms: &[Term]) -> Option<GaussFamily> {
        let mut params = terms.iter().map(|t| match t.membership {
            Membership::Gaussian { mean, sigma } => Some((mean, sigma)),
            _ => None,
        });
        let (m0, sigma) = params.next()??;
        let (m1, _) = match terms.get(1)?.membership {
            Membership::Gaussian { mean, sigma } => (mean, sigma),
            _ => return None,
        };
        let h = m1 - m0;
        let n = terms.len();
        if n < 3 || h <= 0.0 || h * h / (2.0 * sigma * sigma) > 30.0 {
            return None;
        }
        let tol = 1e-12 * h.abs().max(m0.abs()).max(1.0);
        for (k, t) in terms.iter().enumerate() {
            match t.membership {
                Membership::Gaussian { mean, sigma: s }
                    if s == sigma && (mean - (m0 + k as f64 * h)).abs() <= tol => {}
                _ => return None,
            }
        }
        let inv_two_var = 1.0 / (2.0 * sigma * sigma);
        Some(GaussFamily {
            m0,
            h,
            inv_two_var,
            step: math::exp(-2.0 * h * h * inv_two_var),
            n,
        })
    }

    #[inline]
    fn fill(&self, x: f64, mu: &mut [f64]) {
        let n = self.n;
        let fj = libm::round((x - self.m0) / self.h);
        let j = if fj <= 0.0 {
            0
        } else if fj >= (n - 1) as f64 {
            n - 1
        } else {
            fj as usize
        };
        let d = x - (self.m0 + j as f64 * self.h);
        let hh = 0.5 * self.h * self.h;
        mu[j] = math::exp(-d * d * self.inv_two_var);
        let mut r = math::exp(2.0 * (d * self.h - hh) * self.inv_two_var);
        for k in j..n - 1 {
            mu[k + 1] = mu[k] * r;
            r *= self.step;
        }
        let mut l = math::exp(2.0 * (-d * self.h - hh) * self.inv_two_var);
        for k in (1..=j).rev() {
            mu[k - 1] = mu[k] * l;
            l *= self.step;
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct MinPair {
    leaves: [u32; 2],
    slots: [u32; 4],
    n: u32,
}

impl MinPair {
    fn build(spec: &EngineSpec, p: &RuleProgram, plans: &[OutputPlan]) -> Option<Vec<MinPair>> {
        if plans.iter().any(|pl| pl.per_term.is_none()) {
            return None;
        }
        let mut out = Vec::with_capacity(p.rules.len());
        for r in &p.rules {
            let block = &spec.rule_blocks[r.block as usize];
            let leaves = &p.leaves[r.leaves.0 as usize..r.leaves.1 as usize];
            let slots = &p.slots[r.consequents.0 as usize..r.consequents.1 as usize];
            let plain = leaves.len() == 2 && leaves.iter().all(|l| l & LEAF_NEGATED == 0);
            if !plain
                || r.or
                || block.conjunction != TNorm::Minimum
                || r.weight != 1.0
                || slots.len() > 4
            {
                return None;
            }
            let mut s = [NO_SLOT; 4];
            s[..slots.len()].copy_from_slice(slots);
            out.push(MinPair {
                leaves: [leaves[0], leaves[1]],
                slots: s,
                n: slots.len() as u32,
            });
        }
        Some(out)
    }
}

const EMPTY_SCRATCH: Scratch = Scratch {
    inputs: Vec::new(),
    memberships: Vec::new(),
    activations: Vec::new(),
    term_degrees: Vec::new(),
};

fn plan_output(spec: &EngineSpec, o: usize) -> OutputPlan {
    let var = &spec.outputs[o];
    let negated = spec
        .rule_blocks
        .iter()
        .flat_map(|b| b.rules.iter())
        .flat_map(|r| r.consequents.iter())
        .any(|c| c.output == o && c.negated);
    let implications: Vec<TNorm> = spec.rule_blocks.iter().map(|b| b.implication).collect();
    let one_implication = implications.windows(2).all(|w| w[0] == w[1]);
    let per_term = if var.aggregation == SNorm::Maximum && one_implication && !negated {
        Some(implications.first().copied().unwrap_or(TNorm::Minimum))
    } else {
        None
    };
    let piecewise = match per_term {
        Some(imp @ (TNorm::Minimum | TNorm::AlgebraicProduct))
            if var.terms.iter().all(|t| t.membership.is_piecewise_linear()) =>
        {
            build_pl_plan(var, imp)
        }
        _ => None,
    };
    OutputPlan {
        per_term,
        piecewise,
    }
}

/// Splits the output range at every term corner; on each segment every term is linear.
fn build_pl_plan(var: &OutputVariable, implication: TNorm) -> Option<PlPlan> {
    let (lo, hi) = (var.minimum, var.maximum);
    let mut breaks: Vec<f64> = vec![lo, hi];
    for t in &var.terms {
        for c in t.membership.corners().into_iter().flatten() {
            if c > lo && c < hi {
                breaks.push(c);
            }
        }
    }
    breaks.sort_by(|a, b| a.total_cmp(b));
    breaks.dedup();
    let mut segments = Vec::new();
    let mut pieces = Vec::new();
    for w in breaks.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        if x1 <= x0 {
            continue;
        }
        let first = pieces.len() as u32;
        // Sample inside the segment so vertical edges at its ends do not matter.
        let (xa, xb) = (x0 + 0.25 * (x1 - x0), x0 + 0.75 * (x1 - x0));
        for (ti, t) in var.terms.iter().enumerate() {
            let (ya, yb) = (t.membership.eval(xa), t.membership.eval(xb));
            if ya == 0.0 && yb == 0.0 {
                continue;
            }
            let slope = (yb - ya) / (xb - xa);
            pieces.push(PlPiece {
                term: ti as u32,
                slope,
                intercept: ya - slope * xa,
            });
        }
        let count = pieces.len() as u32 - first;
        if count as usize > MAX_PIECES {
            return None;
        }
        let mut partition = false;
        if count == 2 {
            let f = first as usize;
            let ends = |p: &PlPiece| (p.slope * x0 + p.intercept, p.slope * x1 + p.intercept);
            let near = |a: f64, b: f64| (a - b).abs() <= 1e-12;
            let (a, b) = (ends(&pieces[f]), ends(&pieces[f + 1]));
            let rising = |e: (f64, f64)| near(e.0, 0.0) && near(e.1, 1.0);
            let falling = |e: (f64, f64)| near(e.0, 1.0) && near(e.1, 0.0);
            if rising(a) && falling(b) {
                partition = true;
            } else if falling(a) && rising(b) {
                pieces.swap(f, f + 1);
                partition = true;
            }
        }
        segments.push(PlSegment {
            x0,
            x1,
            first,
            count,
            partition,
        });
    }
    Some(PlPlan {
        segments,
        pieces,
        implication,
    })
}
