//! fuzzylite `.fll` files (fuzzylite 6/7, pyfuzzylite 8).
//!
//! Mapping choices, all reversible by the writer:
//! - `defuzzifier: Centroid 100` is [`Sampling::Midpoints`]`(100)`, exactly fuzzylite's rule;
//!   `Centroid` with no resolution is read as [`Sampling::Exact`] (fuzzylite would use its
//!   default 1000 midpoints, within ~1e-6 of exact) and the exact form is written that way.
//! - Inputs' `lock-range: true` is [`OutOfRange::Clamp`], `false` is [`OutOfRange::Evaluate`]
//!   (fuzzylite's behaviour); antisway has one policy for all inputs, so mixed values are refused.
//! - `default: nan` means "no default" ([`NoRuleFired`] decides; never NaN).
//! - `not` in a consequent is refused: fuzzylite applies it to the firing strength, MATLAB to
//!   the membership function; antisway only has the MATLAB meaning.
//! - `and` binds tighter than `or`; parentheses group, at most [`MAX_NESTING`] deep, and an
//!   antecedent has at most [`MAX_ANTECEDENT_TERMS`] `input is term` parts.
//! - `conjunction: none` / `disjunction: none` refuse rules that use `and` / `or`;
//!   `implication: none` refuses rules naming a Mamdani output (fuzzylite fails on them too).
//! - An output's `lock-range: true` is accepted for Mamdani outputs (their value always lies in
//!   the range) and refused for WeightedAverage/WeightedSum ones (antisway does not clamp them).

use crate::defuzz::{Defuzzifier, Sampling};
use crate::engine::{
    Antecedent, Consequent, Engine, EngineSpec, InputVariable, NoRuleFired, OutOfRange,
    OutputVariable, Rule, RuleBlock, MAX_ANTECEDENT_TERMS, MAX_INPUTS, MAX_OUTPUTS,
};
use crate::norm::{SNorm, TNorm};
use crate::term::{Membership, Term};
use crate::{FileError, Places, VariablePlace};
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::fmt::Write;

/// Most levels of parentheses in a rule's antecedent (the reader is recursive).
pub const MAX_NESTING: usize = 64;

fn syntax(line: usize, message: impl Into<String>) -> FileError {
    FileError::Syntax {
        line,
        message: message.into(),
    }
}

fn number(line: usize, what: &str, s: &str) -> Result<f64, FileError> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(syntax(
            line,
            format!("{what}: expected a finite number, got `{s}`"),
        )),
    }
}

fn boolean(line: usize, key: &str, v: &str) -> Result<bool, FileError> {
    match v {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(syntax(
            line,
            format!("{key}: expected true or false, got `{other}`"),
        )),
    }
}

const TERM_TYPES: &str = "Triangle, Trapezoid, Gaussian, GaussianProduct, Bell, Sigmoid, SShape, ZShape, PiShape, Constant, Linear";

fn parse_term(line: usize, value: &str) -> Result<Term, FileError> {
    let mut parts = value.split_whitespace();
    let name = parts
        .next()
        .ok_or_else(|| syntax(line, "term: expected `term: NAME Type parameters...`"))?;
    let kind = parts.next().ok_or_else(|| {
        syntax(
            line,
            format!("term `{name}`: expected a type ({TERM_TYPES})"),
        )
    })?;
    let p: Vec<f64> = parts
        .map(|s| number(line, "term parameter", s))
        .collect::<Result<_, _>>()?;
    // fuzzylite allows a trailing height; antisway only has height 1.
    let take = |n: usize| -> Result<&[f64], FileError> {
        if p.len() == n || (p.len() == n + 1 && p[n] == 1.0) {
            Ok(&p[..n])
        } else if p.len() == n + 1 {
            Err(syntax(
                line,
                format!("term `{name}`: a height other than 1 is not supported"),
            ))
        } else {
            Err(syntax(
                line,
                format!(
                    "term `{name}`: {kind} needs {n} parameters, got {}",
                    p.len()
                ),
            ))
        }
    };
    let m = match kind {
        "Triangle" => {
            let q = take(3)?;
            Membership::Triangle {
                a: q[0],
                b: q[1],
                c: q[2],
            }
        }
        "Trapezoid" => {
            let q = take(4)?;
            Membership::Trapezoid {
                a: q[0],
                b: q[1],
                c: q[2],
                d: q[3],
            }
        }
        "Gaussian" => {
            let q = take(2)?;
            Membership::Gaussian {
                mean: q[0],
                sigma: q[1],
            }
        }
        "GaussianProduct" => {
            let q = take(4)?;
            Membership::Gaussian2 {
                mean_left: q[0],
                sigma_left: q[1],
                mean_right: q[2],
                sigma_right: q[3],
            }
        }
        "Bell" => {
            let q = take(3)?;
            Membership::Bell {
                center: q[0],
                width: q[1],
                slope: q[2],
            }
        }
        "Sigmoid" => {
            let q = take(2)?;
            Membership::Sigmoid {
                inflection: q[0],
                slope: q[1],
            }
        }
        "SShape" => {
            let q = take(2)?;
            Membership::SShape {
                start: q[0],
                end: q[1],
            }
        }
        "ZShape" => {
            let q = take(2)?;
            Membership::ZShape {
                start: q[0],
                end: q[1],
            }
        }
        "PiShape" => {
            let q = take(4)?;
            Membership::PiShape {
                a: q[0],
                b: q[1],
                c: q[2],
                d: q[3],
            }
        }
        "Constant" => {
            let q = take(1)?;
            Membership::Constant { value: q[0] }
        }
        "Linear" => {
            if p.is_empty() {
                return Err(syntax(
                    line,
                    format!("term `{name}`: Linear needs coefficients"),
                ));
            }
            Membership::Linear {
                coefficients: p.clone(),
            }
        }
        other => {
            return Err(syntax(
                line,
                format!(
                    "term `{name}`: type `{other}` is not supported; expected one of {TERM_TYPES}"
                ),
            ))
        }
    };
    m.validate().map_err(|r| {
        syntax(
            line,
            format!("term `{name}`: {r}, got {}", crate::term::bracketed(&p)),
        )
    })?;
    Ok(Term::new(name, m))
}

fn term_to_fll(t: &Term) -> String {
    let p: Vec<f64> = match &t.membership {
        Membership::Triangle { a, b, c } => alloc::vec![*a, *b, *c],
        Membership::Trapezoid { a, b, c, d } => alloc::vec![*a, *b, *c, *d],
        Membership::Gaussian { mean, sigma } => alloc::vec![*mean, *sigma],
        Membership::Gaussian2 {
            mean_left,
            sigma_left,
            mean_right,
            sigma_right,
        } => alloc::vec![*mean_left, *sigma_left, *mean_right, *sigma_right],
        Membership::Bell {
            center,
            width,
            slope,
        } => alloc::vec![*center, *width, *slope],
        Membership::Sigmoid { inflection, slope } => alloc::vec![*inflection, *slope],
        Membership::SShape { start, end } | Membership::ZShape { start, end } => {
            alloc::vec![*start, *end]
        }
        Membership::PiShape { a, b, c, d } => alloc::vec![*a, *b, *c, *d],
        Membership::Constant { value } => alloc::vec![*value],
        Membership::Linear { coefficients } => coefficients.clone(),
    };
    let mut s = format!("{} {}", t.name, t.membership.kind());
    for x in p {
        let _ = write!(s, " {x}");
    }
    s
}

struct VarDraft {
    line: usize,
    name: String,
    /// `(line, min, max)`.
    range: Option<(usize, f64, f64)>,
    lock_range: bool,
    /// Line of a `lock-range: true`.
    lock_line: Option<usize>,
    terms: Vec<Term>,
    term_lines: Vec<usize>,
    aggregation: Option<SNorm>,
    aggregation_none: bool,
    defuzzifier: Option<Defuzzifier>,
    default_value: Option<f64>,
}

/// A rule block being read; a norm is `Err(line)` for an explicit `none` on that line.
struct BlockDraft {
    name: String,
    conjunction: Result<TNorm, usize>,
    disjunction: Result<SNorm, usize>,
    implication: Result<TNorm, usize>,
    rules: Vec<(usize, String)>,
}

enum Section {
    None,
    Engine,
    Input,
    Output,
    Block,
}

fn tnorm(line: usize, key: &str, v: &str) -> Result<Option<TNorm>, FileError> {
    if v == "none" {
        return Ok(None);
    }
    TNorm::from_name(v).map(Some).ok_or_else(|| {
        let names: Vec<&str> = TNorm::ALL.iter().map(|t| t.name()).collect();
        syntax(
            line,
            format!(
                "{key}: unknown T-norm `{v}`; expected none or one of {}",
                names.join(", ")
            ),
        )
    })
}

fn snorm(line: usize, key: &str, v: &str) -> Result<Option<SNorm>, FileError> {
    if v == "none" {
        return Ok(None);
    }
    SNorm::from_name(v).map(Some).ok_or_else(|| {
        let names: Vec<&str> = SNorm::ALL.iter().map(|t| t.name()).collect();
        syntax(
            line,
            format!(
                "{key}: unknown S-norm `{v}`; expected none or one of {}",
                names.join(", ")
            ),
        )
    })
}

fn defuzzifier(line: usize, v: &str) -> Result<Defuzzifier, FileError> {
    let mut parts = v.split_whitespace();
    let name = parts.next().unwrap_or("");
    let arg = parts.next();
    if let Some(extra) = parts.next() {
        return Err(syntax(line, format!("defuzzifier: unexpected `{extra}`")));
    }
    let sampling = |arg: Option<&str>| -> Result<Sampling, FileError> {
        match arg {
            None => Ok(Sampling::Exact),
            Some(a) => {
                let n: u32 = a.parse().map_err(|_| {
                    syntax(
                        line,
                        format!("defuzzifier: resolution must be a whole number, got `{a}`"),
                    )
                })?;
                if n < 2 {
                    return Err(syntax(line, "defuzzifier: resolution must be at least 2"));
                }
                Ok(Sampling::Midpoints(n))
            }
        }
    };
    let sugeno_kind = |arg: Option<&str>| -> Result<(), FileError> {
        match arg {
            None | Some("Automatic") | Some("TakagiSugeno") => Ok(()),
            Some(other) => Err(syntax(
                line,
                format!("defuzzifier: {name} type `{other}` is not supported (only TakagiSugeno/Automatic)"),
            )),
        }
    };
    Ok(match name {
        "Centroid" => Defuzzifier::Centroid(sampling(arg)?),
        "Bisector" => Defuzzifier::Bisector(sampling(arg)?),
        "SmallestOfMaximum" => Defuzzifier::SmallestOfMaximum(sampling(arg)?),
        "MeanOfMaximum" => Defuzzifier::MeanOfMaximum(sampling(arg)?),
        "LargestOfMaximum" => Defuzzifier::LargestOfMaximum(sampling(arg)?),
        "WeightedAverage" => {
            sugeno_kind(arg)?;
            Defuzzifier::WeightedAverage
        }
        "WeightedSum" => {
            sugeno_kind(arg)?;
            Defuzzifier::WeightedSum
        }
        other => {
            return Err(syntax(
                line,
                format!(
                "defuzzifier: unknown `{other}`; expected Centroid, Bisector, SmallestOfMaximum, \
                     MeanOfMaximum, LargestOfMaximum, WeightedAverage or WeightedSum"
            ),
            ))
        }
    })
}

/// Reads a `.fll` file's text.
pub fn from_str(text: &str) -> Result<Engine, FileError> {
    let mut section = Section::None;
    let mut name = String::new();
    let mut description = String::new();
    let mut inputs: Vec<VarDraft> = Vec::new();
    let mut outputs: Vec<VarDraft> = Vec::new();
    let mut blocks: Vec<BlockDraft> = Vec::new();
    let mut seen_engine = false;
    for (i, raw) in crate::text_lines(text).enumerate() {
        let ln = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (key, value) = line
            .split_once(':')
            .map(|(k, v)| (k.trim(), v.trim()))
            .ok_or_else(|| syntax(ln, format!("expected `key: value`, got `{line}`")))?;
        let new_var = |value: &str| VarDraft {
            line: ln,
            name: value.to_string(),
            range: None,
            lock_range: false,
            lock_line: None,
            terms: Vec::new(),
            term_lines: Vec::new(),
            aggregation: None,
            aggregation_none: false,
            defuzzifier: None,
            default_value: None,
        };
        match key {
            "Engine" => {
                if seen_engine {
                    return Err(syntax(ln, "a second `Engine:`"));
                }
                seen_engine = true;
                name = value.to_string();
                section = Section::Engine;
                continue;
            }
            "InputVariable" | "OutputVariable" => {
                if value.is_empty() || value.contains(char::is_whitespace) {
                    return Err(syntax(
                        ln,
                        format!("{key}: expected one word as the name, got `{value}`"),
                    ));
                }
                if let Some(first) = inputs.iter().chain(&outputs).find(|v| v.name == value) {
                    return Err(syntax(
                        ln,
                        format!(
                            "a second variable named `{value}` (the first is at line {}); variable names (inputs and outputs together) must be unique",
                            first.line
                        ),
                    ));
                }
                let (count, limit) = if key == "InputVariable" {
                    (inputs.len(), MAX_INPUTS)
                } else {
                    (outputs.len(), MAX_OUTPUTS)
                };
                if count == limit {
                    return Err(syntax(
                        ln,
                        format!(
                            "{key}: more than {limit} of them; antisway allows at most {limit}"
                        ),
                    ));
                }
                if key == "InputVariable" {
                    inputs.push(new_var(value));
                    section = Section::Input;
                } else {
                    outputs.push(new_var(value));
                    section = Section::Output;
                }
                continue;
            }
            "RuleBlock" => {
                blocks.push(BlockDraft {
                    name: value.to_string(),
                    conjunction: Ok(TNorm::Minimum),
                    disjunction: Ok(SNorm::Maximum),
                    implication: Ok(TNorm::Minimum),
                    rules: Vec::new(),
                });
                section = Section::Block;
                continue;
            }
            _ => {
                // A misspelt section header would otherwise be "an unknown input key".
                if let Some(near) = SECTIONS.iter().find(|s| edit_distance(key, s) <= 2) {
                    return Err(syntax(
                        ln,
                        format!("unknown key `{key}`; did you mean `{near}:`?"),
                    ));
                }
            }
        }
        match section {
            Section::None => return Err(syntax(ln, format!("`{key}:` before `Engine:`"))),
            Section::Engine => match key {
                "description" => description = value.to_string(),
                other => {
                    return Err(syntax(
                        ln,
                        format!("unknown engine key `{other}`; expected description, InputVariable, OutputVariable or RuleBlock"),
                    ))
                }
            },
            Section::Input | Section::Output => {
                let is_output = matches!(section, Section::Output);
                let v = if is_output { outputs.last_mut() } else { inputs.last_mut() }.expect("section has a variable");
                match key {
                    "description" => {}
                    "enabled" => {
                        if !boolean(ln, key, value)? {
                            return Err(syntax(ln, "enabled: false is not supported (remove the variable instead)"));
                        }
                    }
                    "range" => {
                        let p: Vec<&str> = value.split_whitespace().collect();
                        if p.len() != 2 {
                            return Err(syntax(ln, "range: expected `range: MIN MAX`"));
                        }
                        let (lo, hi) = (number(ln, "range", p[0])?, number(ln, "range", p[1])?);
                        if lo >= hi {
                            return Err(syntax(ln, format!("range: minimum {lo} must be below maximum {hi}")));
                        }
                        v.range = Some((ln, lo, hi));
                    }
                    "lock-range" => {
                        v.lock_range = boolean(ln, key, value)?;
                        v.lock_line = v.lock_range.then_some(ln);
                    }
                    "term" => {
                        let t = parse_term(ln, value)?;
                        if let Some(k) = v.terms.iter().position(|u| u.name == t.name) {
                            return Err(syntax(
                                ln,
                                format!(
                                    "term `{}`: `{}` already has a term with this name (line {}); term names must be unique",
                                    t.name, v.name, v.term_lines[k]
                                ),
                            ));
                        }
                        v.terms.push(t);
                        v.term_lines.push(ln);
                    }
                    "aggregation" if is_output => {
                        v.aggregation = snorm(ln, key, value)?;
                        v.aggregation_none = v.aggregation.is_none();
                    }
                    "defuzzifier" if is_output => v.defuzzifier = Some(defuzzifier(ln, value)?),
                    "default" if is_output => {
                        v.default_value = if value == "nan" || value == "NaN" {
                            None
                        } else {
                            Some(number(ln, "default", value)?)
                        }
                    }
                    "lock-previous" if is_output => {
                        if boolean(ln, key, value)? {
                            return Err(syntax(ln, "lock-previous: true is not supported (the engine keeps no state)"));
                        }
                    }
                    other => {
                        return Err(syntax(
                            ln,
                            if is_output {
                                format!("unknown output key `{other}`; expected description, enabled, range, lock-range, aggregation, defuzzifier, default, lock-previous or term")
                            } else {
                                format!("unknown input key `{other}`; expected description, enabled, range, lock-range or term")
                            },
                        ))
                    }
                }
            }
            Section::Block => {
                let b = blocks.last_mut().expect("section has a block");
                match key {
                    "description" => {}
                    "enabled" => {
                        if !boolean(ln, key, value)? {
                            return Err(syntax(ln, "enabled: false is not supported for rule blocks"));
                        }
                    }
                    "conjunction" => b.conjunction = tnorm(ln, key, value)?.ok_or(ln),
                    "disjunction" => b.disjunction = snorm(ln, key, value)?.ok_or(ln),
                    "implication" => b.implication = tnorm(ln, key, value)?.ok_or(ln),
                    "activation" => {
                        if value != "General" && value != "none" {
                            return Err(syntax(ln, format!("activation: only General is supported, got `{value}`")));
                        }
                    }
                    "rule" => b.rules.push((ln, value.to_string())),
                    other => {
                        return Err(syntax(
                            ln,
                            format!("unknown rule block key `{other}`; expected description, enabled, conjunction, disjunction, implication, activation or rule"),
                        ))
                    }
                }
            }
        }
    }
    if !seen_engine {
        return Err(syntax(1, "expected `Engine: NAME` first"));
    }
    let locks: Vec<bool> = inputs.iter().map(|v| v.lock_range).collect();
    let out_of_range = if locks.iter().all(|&l| l) {
        OutOfRange::Clamp
    } else if locks.iter().all(|&l| !l) {
        OutOfRange::Evaluate
    } else {
        let v = inputs
            .iter()
            .find(|v| v.lock_range != locks[0])
            .expect("mixed");
        return Err(syntax(
            v.line,
            "inputs mix lock-range true and false; antisway applies one out-of-range policy to all inputs",
        ));
    };
    let mut places = Places::default();
    let mut in_vars = Vec::new();
    for v in inputs {
        let (range_line, lo, hi) = v
            .range
            .ok_or_else(|| syntax(v.line, format!("input `{}` has no `range:`", v.name)))?;
        no_terms(&v, "InputVariable")?;
        places.variables.push(place(&v, range_line));
        in_vars.push(InputVariable::new(v.name, lo, hi, v.terms));
    }
    let mut out_vars = Vec::new();
    for v in outputs {
        let (range_line, lo, hi) = v
            .range
            .ok_or_else(|| syntax(v.line, format!("output `{}` has no `range:`", v.name)))?;
        no_terms(&v, "OutputVariable")?;
        places.variables.push(place(&v, range_line));
        let d = v
            .defuzzifier
            .ok_or_else(|| syntax(v.line, format!("output `{}` has no `defuzzifier:`", v.name)))?;
        let aggregation = match (v.aggregation, d.is_sugeno()) {
            (Some(a), _) => a,
            (None, true) => SNorm::UnboundedSum,
            (None, false) => {
                return Err(syntax(
                    v.line,
                    format!(
                        "output `{}` needs an `aggregation:` S-norm (e.g. Maximum)",
                        v.name
                    ),
                ))
            }
        };
        if d.is_sugeno() {
            if let Some(l) = v.lock_line {
                return Err(syntax(
                    l,
                    format!(
                        "output `{}`: lock-range: true (clamp the output to its range) is not supported for a WeightedAverage/WeightedSum output, whose value can leave the range; remove it or set false",
                        v.name
                    ),
                ));
            }
            for (t, &l) in v.terms.iter().zip(&v.term_lines) {
                if !matches!(
                    t.membership,
                    Membership::Constant { .. } | Membership::Linear { .. }
                ) {
                    return Err(syntax(
                        l,
                        format!(
                            "term `{}`: output `{}` has a weighted (Takagi-Sugeno) defuzzifier, whose terms must be Constant or Linear, got {} (Tsukamoto is not supported; use Centroid for such terms)",
                            t.name,
                            v.name,
                            t.membership.kind()
                        ),
                    ));
                }
            }
        }
        let mut o = OutputVariable::new(v.name, lo, hi, v.terms);
        o.aggregation = aggregation;
        o.defuzzifier = d;
        o.default_value = v.default_value;
        out_vars.push(o);
    }
    let mut rule_blocks = Vec::new();
    for b in blocks {
        places.rules.push(b.rules.iter().map(|&(l, _)| l).collect());
        let mut rules = Vec::new();
        for (ln, text) in &b.rules {
            let rule = parse_rule(*ln, text, &in_vars, &out_vars)?;
            let (and, or) = connectives(&rule.antecedent);
            for (used, none_at, word, key) in [
                (and, b.conjunction.err(), "and", "conjunction"),
                (or, b.disjunction.err(), "or", "disjunction"),
            ] {
                if let (true, Some(l)) = (used, none_at) {
                    return Err(syntax(
                        *ln,
                        format!("rule uses `{word}`, but its rule block says `{key}: none` (line {l}); give a norm such as {}", if word == "and" { "Minimum" } else { "Maximum" }),
                    ));
                }
            }
            if let Err(l) = b.implication {
                if let Some(c) = rule
                    .consequents
                    .iter()
                    .find(|c| !out_vars[c.output].defuzzifier.is_sugeno())
                {
                    return Err(syntax(
                        *ln,
                        format!(
                            "rule names output `{}`, which is not weighted (Sugeno) and needs an implication, but its rule block says `implication: none` (line {l}); give a T-norm such as Minimum",
                            out_vars[c.output].name
                        ),
                    ));
                }
            }
            rules.push(rule);
        }
        // An unused `none` is inert: the norm is never applied.
        rule_blocks.push(RuleBlock {
            name: b.name,
            conjunction: b.conjunction.unwrap_or(TNorm::Minimum),
            disjunction: b.disjunction.unwrap_or(SNorm::Maximum),
            implication: b.implication.unwrap_or(TNorm::Minimum),
            rules,
        });
    }
    let spec = EngineSpec {
        name,
        description,
        inputs: in_vars,
        outputs: out_vars,
        rule_blocks,
        out_of_range,
        no_rule_fired: NoRuleFired::DefaultValue,
        activation_threshold: 0.0,
    };
    places.build(spec)
}

/// Where a variable's header, range and terms are, for [`Places`].
fn place(v: &VarDraft, range_line: usize) -> VariablePlace {
    VariablePlace {
        name: v.name.clone(),
        header: v.line,
        range: range_line,
        terms: v
            .terms
            .iter()
            .zip(&v.term_lines)
            .map(|(t, &l)| (t.name.clone(), l))
            .collect(),
    }
}

/// Whether an antecedent uses `and` and `or` (without recursion).
fn connectives(a: &Antecedent) -> (bool, bool) {
    let (mut and, mut or) = (false, false);
    let mut stack = alloc::vec![a];
    while let Some(a) = stack.pop() {
        match a {
            Antecedent::Is { .. } => {}
            Antecedent::And(x, y) | Antecedent::Or(x, y) => {
                if matches!(a, Antecedent::And(..)) {
                    and = true;
                } else {
                    or = true;
                }
                stack.push(x);
                stack.push(y);
            }
        }
    }
    (and, or)
}

const SECTIONS: [&str; 4] = ["Engine", "InputVariable", "OutputVariable", "RuleBlock"];

/// Levenshtein distance (case-insensitive), for "did you mean" hints.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().map(|c| c.to_ascii_lowercase()).collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().map(|c| c.to_ascii_lowercase()).enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (diag + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            diag = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// A variable without `term:` lines, reported at its `InputVariable:`/`OutputVariable:` line.
fn no_terms(v: &VarDraft, key: &str) -> Result<(), FileError> {
    if v.terms.is_empty() {
        return Err(syntax(
            v.line,
            format!(
                "{key} `{}` has no `term:` lines; a variable needs at least one (is the file truncated?)",
                v.name
            ),
        ));
    }
    Ok(())
}

fn tokens(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    for word in s.split_whitespace() {
        let mut rest = word;
        while !rest.is_empty() {
            if let Some(r) = rest.strip_prefix('(') {
                out.push("(");
                rest = r;
            } else if let Some(pos) = rest.find(['(', ')']) {
                if pos > 0 {
                    out.push(&rest[..pos]);
                    rest = &rest[pos..];
                } else {
                    out.push(")");
                    rest = &rest[1..];
                }
            } else {
                out.push(rest);
                rest = "";
            }
        }
    }
    out
}

struct RuleParser<'a> {
    line: usize,
    toks: Vec<&'a str>,
    pos: usize,
    inputs: &'a [InputVariable],
    /// Open parentheses around the current position (at most [`MAX_NESTING`]).
    depth: usize,
    /// `input is term` parts read so far (at most [`MAX_ANTECEDENT_TERMS`]).
    leaves: usize,
}

impl<'a> RuleParser<'a> {
    fn peek(&self) -> Option<&'a str> {
        self.toks.get(self.pos).copied()
    }
    fn next(&mut self, expected: &str) -> Result<&'a str, FileError> {
        let t = self
            .peek()
            .ok_or_else(|| syntax(self.line, format!("rule ends early: expected {expected}")))?;
        self.pos += 1;
        Ok(t)
    }
    fn expr(&mut self) -> Result<Antecedent, FileError> {
        let mut left = self.conj()?;
        while self.peek() == Some("or") {
            self.pos += 1;
            left = left.or(self.conj()?);
        }
        Ok(left)
    }
    fn conj(&mut self) -> Result<Antecedent, FileError> {
        let mut left = self.atom()?;
        while self.peek() == Some("and") {
            self.pos += 1;
            left = left.and(self.atom()?);
        }
        Ok(left)
    }
    fn atom(&mut self) -> Result<Antecedent, FileError> {
        let t = self.next("an input name or (")?;
        if t == "(" {
            self.depth += 1;
            if self.depth > MAX_NESTING {
                return Err(syntax(
                    self.line,
                    format!("rule: parentheses nested more than {MAX_NESTING} deep; antisway allows at most {MAX_NESTING} levels"),
                ));
            }
            let e = self.expr()?;
            self.depth -= 1;
            let close = self.next(")")?;
            if close != ")" {
                return Err(syntax(
                    self.line,
                    format!("rule: expected ) , got `{close}`"),
                ));
            }
            return Ok(e);
        }
        self.leaves += 1;
        if self.leaves > MAX_ANTECEDENT_TERMS {
            return Err(syntax(
                self.line,
                format!("rule: more than {MAX_ANTECEDENT_TERMS} `input is term` parts in one antecedent; antisway allows at most {MAX_ANTECEDENT_TERMS} (split the rule)"),
            ));
        }
        let input = self
            .inputs
            .iter()
            .position(|v| v.name == t)
            .ok_or_else(|| syntax(self.line, format!("rule: `{t}` is not an input variable")))?;
        let is = self.next("is")?;
        if is != "is" {
            return Err(syntax(
                self.line,
                format!("rule: expected `is` after `{t}`, got `{is}`"),
            ));
        }
        let mut term = self.next("a term name")?;
        let mut negated = false;
        if term == "not" {
            negated = true;
            term = self.next("a term name")?;
        }
        let var = &self.inputs[input];
        let k = var.term_index(term).ok_or_else(|| {
            syntax(
                self.line,
                format!("rule: input `{}` has no term `{term}` (hedges other than `not` are not supported)", var.name),
            )
        })?;
        Ok(Antecedent::Is {
            input,
            term: k,
            negated,
        })
    }
}

fn parse_rule(
    line: usize,
    text: &str,
    inputs: &[InputVariable],
    outputs: &[OutputVariable],
) -> Result<Rule, FileError> {
    let toks = tokens(text);
    if toks.first() != Some(&"if") {
        return Err(syntax(line, "rule: expected `if ... then ...`"));
    }
    let mut p = RuleParser {
        line,
        toks,
        pos: 1,
        inputs,
        depth: 0,
        leaves: 0,
    };
    let antecedent = p.expr()?;
    let then = p.next("then")?;
    if then != "then" {
        return Err(syntax(
            line,
            format!("rule: expected `then` or and/or, got `{then}`"),
        ));
    }
    let mut consequents = Vec::new();
    let mut weight = 1.0;
    loop {
        let name = p.next("an output name")?;
        let o = outputs
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| syntax(line, format!("rule: `{name}` is not an output variable")))?;
        let is = p.next("is")?;
        if is != "is" {
            return Err(syntax(
                line,
                format!("rule: expected `is` after `{name}`, got `{is}`"),
            ));
        }
        let term = p.next("a term name")?;
        if term == "not" {
            return Err(syntax(line, "rule: `not` in a consequent is not supported (its meaning differs between fuzzylite and MATLAB)"));
        }
        let k = outputs[o]
            .term_index(term)
            .ok_or_else(|| syntax(line, format!("rule: output `{name}` has no term `{term}`")))?;
        consequents.push(Consequent {
            output: o,
            term: k,
            negated: false,
        });
        match p.peek() {
            None => break,
            Some("and") => p.pos += 1,
            Some("with") => {
                p.pos += 1;
                let w = p.next("a weight")?;
                weight = number(line, "rule weight", w)?;
                if !(0.0..=1.0).contains(&weight) {
                    return Err(syntax(
                        line,
                        format!("rule weight must be in [0, 1], got {weight}"),
                    ));
                }
                if let Some(extra) = p.peek() {
                    return Err(syntax(
                        line,
                        format!("rule: unexpected `{extra}` after the weight"),
                    ));
                }
                break;
            }
            Some(other) => {
                return Err(syntax(
                    line,
                    format!("rule: expected and/with or the end, got `{other}`"),
                ))
            }
        }
    }
    Ok(Rule {
        antecedent,
        consequents,
        weight,
    })
}

fn antecedent_to_fll(a: &Antecedent, inputs: &[InputVariable], s: &mut String, parent_and: bool) {
    match a {
        Antecedent::Is {
            input,
            term,
            negated,
        } => {
            let v = &inputs[*input];
            let _ = write!(
                s,
                "{} is {}{}",
                v.name,
                if *negated { "not " } else { "" },
                v.terms[*term].name
            );
        }
        Antecedent::And(x, y) => {
            antecedent_to_fll(x, inputs, s, true);
            s.push_str(" and ");
            antecedent_to_fll(y, inputs, s, true);
        }
        Antecedent::Or(x, y) => {
            if parent_and {
                s.push('(');
            }
            antecedent_to_fll(x, inputs, s, false);
            s.push_str(" or ");
            antecedent_to_fll(y, inputs, s, false);
            if parent_and {
                s.push(')');
            }
        }
    }
}

fn unsupported(message: String) -> FileError {
    FileError::Unsupported {
        format: ".fll",
        message,
    }
}

/// Words of fuzzylite's rule syntax and its hedges: a variable or term of that name would be
/// read as the word (`x is not` is a negation waiting for its term).
pub const RULE_WORDS: [&str; 12] = [
    "if",
    "is",
    "then",
    "and",
    "or",
    "with",
    "not",
    "any",
    "extremely",
    "seldom",
    "somewhat",
    "very",
];

/// The rule for variable and term names [`to_string`] writes, said in its refusals.
pub const NAME_RULE: &str = "a .fll variable or term name is one word of ASCII letters, digits, `_` and `.` \
     (fuzzylite's rule: its reader drops other characters, and rules split at spaces, `(`, `)` and `#`) \
     and not a word of the rule syntax (if, is, then, and, or, with, not, any, extremely, seldom, somewhat, very)";

/// The rule for the engine's and rule blocks' names (the rest of their line).
pub const LINE_NAME_RULE: &str =
    "a .fll engine or rule block name is the rest of its line: no line break, no `#` \
     (it starts a comment) and no leading or trailing space (the reader trims it)";

/// Why `name` breaks [`NAME_RULE`], if it does.
fn name_problem(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("the name is empty".into());
    }
    if let Some(c) = name
        .chars()
        .find(|&c| !(c.is_ascii_alphanumeric() || c == '_' || c == '.'))
    {
        return Some(format!("the name contains {}", shown(c)));
    }
    RULE_WORDS
        .contains(&name)
        .then(|| format!("`{name}` is a word of the rule syntax"))
}

/// Why an engine or rule block name breaks [`LINE_NAME_RULE`], if it does.
fn line_name_problem(name: &str) -> Option<String> {
    if let Some(c) = name.chars().find(|&c| matches!(c, '\n' | '\r' | '#')) {
        return Some(format!("the name contains {}", shown(c)));
    }
    (name.trim() != name).then(|| "the name has a leading or trailing space".into())
}

/// A character for a message: quoted, or named when it is invisible.
pub(crate) fn shown(c: char) -> String {
    match c {
        ' ' => "a space".into(),
        '\t' => "a tab".into(),
        '\n' | '\r' => "a line break".into(),
        c if c.is_control() || c.is_whitespace() => format!("the character U+{:04X}", c as u32),
        '`' => "a backquote".into(),
        c => format!("`{c}`"),
    }
}

/// Every variable and term name of `spec` that [`NAME_RULE`] (or, for the engine and rule
/// blocks, [`LINE_NAME_RULE`]) refuses: the first one, as an [`FileError::Unsupported`].
fn check_names(spec: &EngineSpec) -> Result<(), FileError> {
    let refuse = |what: String, why: String, rule: &str| {
        Err(unsupported(format!(
            "{what}: {why}; {rule}. Rename it in the source file"
        )))
    };
    if let Some(why) = line_name_problem(&spec.name) {
        return refuse(
            format!("the engine name `{}`", spec.name),
            why,
            LINE_NAME_RULE,
        );
    }
    let inputs = spec.inputs.iter().map(|v| ("input", &v.name, &v.terms));
    let outputs = spec.outputs.iter().map(|v| ("output", &v.name, &v.terms));
    for (kind, name, terms) in inputs.chain(outputs) {
        if let Some(why) = name_problem(name) {
            return refuse(format!("{kind} `{name}`"), why, NAME_RULE);
        }
        for t in terms {
            if let Some(why) = name_problem(&t.name) {
                return refuse(
                    format!("{kind} `{name}`, term `{}`", t.name),
                    why,
                    NAME_RULE,
                );
            }
        }
    }
    for (k, b) in spec.rule_blocks.iter().enumerate() {
        if let Some(why) = line_name_problem(&b.name) {
            return refuse(
                format!("rule block {} `{}`", k + 1, b.name),
                why,
                LINE_NAME_RULE,
            );
        }
    }
    Ok(())
}

/// How [`to_string`] writes the description: one line (`#` would start a comment), trimmed as
/// the reader trims it.
fn written_description(d: &str) -> String {
    d.replace(['\n', '\r', '#'], " ").trim().to_string()
}

/// What [`to_string`] cannot carry into a `.fll` although the engine has it, one sentence each;
/// empty when the file says everything. `antisway fis convert` prints these as warnings.
pub fn unwritten(engine: &Engine) -> Vec<String> {
    let spec = engine.spec();
    let mut notes = Vec::new();
    if written_description(&spec.description) != spec.description {
        notes.push(
            "the description is written as one line, with its line breaks and `#` as spaces (a .fll value is one line; `#` starts a comment)"
                .to_string(),
        );
    }
    if spec.activation_threshold != 0.0 {
        notes.push(format!(
            "the activation threshold {} is not written (`activation: General`); the .fll fires every rule with strength above 0",
            spec.activation_threshold
        ));
    }
    match spec.no_rule_fired {
        NoRuleFired::DefaultValue => {}
        NoRuleFired::MidRange => {
            for v in &spec.outputs {
                if let Some(d) = v.default_value.filter(|&d| d != v.mid_range()) {
                    notes.push(format!(
                        "output `{}`: the engine uses the mid-range {} when no rule fires, but a .fll uses its `default: {d}`",
                        v.name,
                        v.mid_range()
                    ));
                }
            }
        }
        NoRuleFired::Error => notes.push(
            "the no-rule-fired policy Error has no .fll field; a .fll uses each output's `default:` (the mid-range when it is nan)"
                .to_string(),
        ),
    }
    notes
}

/// Writes an engine as `.fll` text (numbers in shortest round-trip form). Names the format
/// cannot hold ([`NAME_RULE`], [`LINE_NAME_RULE`]) are refused; what it has no field for is
/// left out, and [`unwritten`] lists it.
pub fn to_string(engine: &Engine) -> Result<String, FileError> {
    let spec = engine.spec();
    check_names(spec)?;
    let mut s = String::new();
    let _ = writeln!(s, "Engine: {}", spec.name);
    let description = written_description(&spec.description);
    if !description.is_empty() {
        let _ = writeln!(s, "  description: {description}");
    }
    let lock = match spec.out_of_range {
        OutOfRange::Clamp => true,
        OutOfRange::Evaluate => false,
        OutOfRange::Error => {
            return Err(unsupported(
                "the out-of-range policy Error has no fuzzylite equivalent".into(),
            ))
        }
    };
    for v in &spec.inputs {
        let _ = writeln!(s, "InputVariable: {}", v.name);
        let _ = writeln!(s, "  enabled: true");
        let _ = writeln!(s, "  range: {} {}", v.minimum, v.maximum);
        let _ = writeln!(s, "  lock-range: {lock}");
        for t in &v.terms {
            let _ = writeln!(s, "  term: {}", term_to_fll(t));
        }
    }
    for v in &spec.outputs {
        let _ = writeln!(s, "OutputVariable: {}", v.name);
        let _ = writeln!(s, "  enabled: true");
        let _ = writeln!(s, "  range: {} {}", v.minimum, v.maximum);
        let _ = writeln!(s, "  lock-range: false");
        let agg = if v.defuzzifier.is_sugeno() && v.aggregation == SNorm::UnboundedSum {
            "none"
        } else {
            v.aggregation.name()
        };
        let _ = writeln!(s, "  aggregation: {agg}");
        let sampling = |samp: Sampling| -> Result<String, FileError> {
            match samp {
                Sampling::Exact => Ok(String::new()),
                Sampling::Midpoints(n) => Ok(format!(" {n}")),
                other => Err(unsupported(format!(
                    "output `{}`: sampling {other:?} has no fuzzylite equivalent (use Exact or Midpoints)",
                    v.name
                ))),
            }
        };
        let d = match v.defuzzifier {
            Defuzzifier::Centroid(x) => format!("Centroid{}", sampling(x)?),
            Defuzzifier::Bisector(x) => format!("Bisector{}", sampling(x)?),
            Defuzzifier::SmallestOfMaximum(x) => format!("SmallestOfMaximum{}", sampling(x)?),
            Defuzzifier::MeanOfMaximum(x) => format!("MeanOfMaximum{}", sampling(x)?),
            Defuzzifier::LargestOfMaximum(x) => format!("LargestOfMaximum{}", sampling(x)?),
            Defuzzifier::WeightedAverage => "WeightedAverage TakagiSugeno".into(),
            Defuzzifier::WeightedSum => "WeightedSum TakagiSugeno".into(),
        };
        let _ = writeln!(s, "  defuzzifier: {d}");
        match v.default_value {
            Some(x) => {
                let _ = writeln!(s, "  default: {x}");
            }
            None => {
                let _ = writeln!(s, "  default: nan");
            }
        }
        let _ = writeln!(s, "  lock-previous: false");
        for t in &v.terms {
            let _ = writeln!(s, "  term: {}", term_to_fll(t));
        }
    }
    for b in &spec.rule_blocks {
        let _ = writeln!(s, "RuleBlock: {}", b.name);
        let _ = writeln!(s, "  enabled: true");
        let _ = writeln!(s, "  conjunction: {}", b.conjunction.name());
        let _ = writeln!(s, "  disjunction: {}", b.disjunction.name());
        let _ = writeln!(s, "  implication: {}", b.implication.name());
        let _ = writeln!(s, "  activation: General");
        for r in &b.rules {
            let mut line = String::from("if ");
            antecedent_to_fll(&r.antecedent, &spec.inputs, &mut line, false);
            line.push_str(" then ");
            for (k, c) in r.consequents.iter().enumerate() {
                if c.negated {
                    return Err(unsupported(
                        "a negated consequent (fuzzylite's `not` means something else)".into(),
                    ));
                }
                if k > 0 {
                    line.push_str(" and ");
                }
                let v = &spec.outputs[c.output];
                let _ = write!(line, "{} is {}", v.name, v.terms[c.term].name);
            }
            if r.weight != 1.0 {
                let _ = write!(line, " with {}", r.weight);
            }
            let _ = writeln!(s, "  rule: {line}");
        }
    }
    Ok(s)
}
