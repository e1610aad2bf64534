//! MATLAB Fuzzy Logic Toolbox `.fis` files (text format: `[System]`, `[InputN]`, `[OutputN]`,
//! `[Rules]`).
//!
//! Reading: `DefuzzMethod='centroid'` (and the other area methods) become the *exact* form;
//! MATLAB's own 101 samples are `engine.with_sampling(Sampling::Samples(101))`. The file has
//! no out-of-range policy: the engine gets the crate default ([`OutOfRange::Clamp`]), where
//! MATLAB evaluates as given ([`OutOfRange::Evaluate`]).
//!
//! Writing: only what MATLAB can express (its norms `min`, `prod`, `max`, `probor`, `sum`; one
//! rule block; one aggregation and defuzzifier for all outputs; flat rules that are all-AND or
//! all-OR); anything else is an [`FileError::Unsupported`] naming the field.

use crate::defuzz::{Defuzzifier, Sampling};
use crate::engine::{
    Antecedent, Consequent, Engine, EngineSpec, InputVariable, NoRuleFired, OutOfRange,
    OutputVariable, Rule, RuleBlock, MAX_INPUTS, MAX_OUTPUTS,
};
use crate::norm::{SNorm, TNorm};
use crate::term::{Membership, Term};
use crate::{FileError, Places, VariablePlace};
use alloc::format;
use alloc::string::{String, ToString};
use alloc::vec;
use alloc::vec::Vec;
use core::fmt::Write;

fn syntax(line: usize, message: impl Into<String>) -> FileError {
    FileError::Syntax {
        line,
        message: message.into(),
    }
}

fn unquote(line: usize, key: &str, v: &str) -> Result<String, FileError> {
    let v = v.trim();
    if v.len() >= 2 && v.starts_with('\'') && v.ends_with('\'') {
        Ok(v[1..v.len() - 1].to_string())
    } else {
        Err(syntax(
            line,
            format!("{key}: expected a quoted string like '{key}', got `{v}`"),
        ))
    }
}

fn parse_number(line: usize, what: &str, s: &str) -> Result<f64, FileError> {
    let t = s.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(syntax(
            line,
            format!("{what}: expected a finite number, got `{t}`"),
        )),
    }
}

fn parse_count(line: usize, what: &str, s: &str) -> Result<usize, FileError> {
    let t = s.trim();
    t.parse::<usize>()
        .map_err(|_| syntax(line, format!("{what}: expected a whole number, got `{t}`")))
}

fn parse_array(line: usize, what: &str, s: &str) -> Result<Vec<f64>, FileError> {
    let t = s.trim();
    if !(t.starts_with('[') && t.ends_with(']')) {
        return Err(syntax(
            line,
            format!("{what}: expected numbers in brackets like [0 1], got `{t}`"),
        ));
    }
    t[1..t.len() - 1]
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|p| !p.is_empty())
        .map(|p| parse_number(line, what, p))
        .collect()
}

/// MATLAB's parameter order → [`Membership`].
fn membership_from_matlab(line: usize, kind: &str, p: &[f64]) -> Result<Membership, FileError> {
    let need = |n: usize| {
        if p.len() == n {
            Ok(())
        } else {
            Err(syntax(
                line,
                format!("'{kind}' needs {n} parameters, got {}", p.len()),
            ))
        }
    };
    let m = match kind {
        "trimf" => {
            need(3)?;
            Membership::Triangle { a: p[0], b: p[1], c: p[2] }
        }
        "trapmf" => {
            need(4)?;
            Membership::Trapezoid { a: p[0], b: p[1], c: p[2], d: p[3] }
        }
        "gaussmf" => {
            need(2)?;
            Membership::Gaussian { sigma: p[0], mean: p[1] }
        }
        "gauss2mf" => {
            need(4)?;
            Membership::Gaussian2 {
                sigma_left: p[0],
                mean_left: p[1],
                sigma_right: p[2],
                mean_right: p[3],
            }
        }
        "gbellmf" => {
            need(3)?;
            Membership::Bell { width: p[0], slope: p[1], center: p[2] }
        }
        "sigmf" => {
            need(2)?;
            Membership::Sigmoid { slope: p[0], inflection: p[1] }
        }
        "smf" => {
            need(2)?;
            Membership::SShape { start: p[0], end: p[1] }
        }
        "zmf" => {
            need(2)?;
            Membership::ZShape { start: p[0], end: p[1] }
        }
        "pimf" => {
            need(4)?;
            Membership::PiShape { a: p[0], b: p[1], c: p[2], d: p[3] }
        }
        "constant" => {
            need(1)?;
            Membership::Constant { value: p[0] }
        }
        "linear" => Membership::Linear { coefficients: p.to_vec() },
        other => {
            return Err(syntax(
                line,
                format!(
                    "membership type '{other}' is not supported; expected one of trimf, trapmf, gaussmf, \
                     gauss2mf, gbellmf, sigmf, smf, zmf, pimf, constant, linear"
                ),
            ))
        }
    };
    m.validate().map_err(|r| {
        syntax(
            line,
            format!("{r}, got '{kind}' {}", crate::term::bracketed(p)),
        )
    })?;
    Ok(m)
}

fn membership_to_matlab(m: &Membership) -> (&'static str, Vec<f64>) {
    match m {
        Membership::Triangle { a, b, c } => ("trimf", vec![*a, *b, *c]),
        Membership::Trapezoid { a, b, c, d } => ("trapmf", vec![*a, *b, *c, *d]),
        Membership::Gaussian { mean, sigma } => ("gaussmf", vec![*sigma, *mean]),
        Membership::Gaussian2 {
            mean_left,
            sigma_left,
            mean_right,
            sigma_right,
        } => (
            "gauss2mf",
            vec![*sigma_left, *mean_left, *sigma_right, *mean_right],
        ),
        Membership::Bell {
            center,
            width,
            slope,
        } => ("gbellmf", vec![*width, *slope, *center]),
        Membership::Sigmoid { inflection, slope } => ("sigmf", vec![*slope, *inflection]),
        Membership::SShape { start, end } => ("smf", vec![*start, *end]),
        Membership::ZShape { start, end } => ("zmf", vec![*start, *end]),
        Membership::PiShape { a, b, c, d } => ("pimf", vec![*a, *b, *c, *d]),
        Membership::Constant { value } => ("constant", vec![*value]),
        Membership::Linear { coefficients } => ("linear", coefficients.clone()),
    }
}

fn tnorm_from_matlab(line: usize, key: &str, v: &str) -> Result<TNorm, FileError> {
    match v {
        "min" => Ok(TNorm::Minimum),
        "prod" => Ok(TNorm::AlgebraicProduct),
        other => Err(syntax(
            line,
            format!("{key}: expected 'min' or 'prod', got '{other}'"),
        )),
    }
}

fn snorm_from_matlab(line: usize, key: &str, v: &str, sum_ok: bool) -> Result<SNorm, FileError> {
    match v {
        "max" => Ok(SNorm::Maximum),
        "probor" => Ok(SNorm::AlgebraicSum),
        "sum" if sum_ok => Ok(SNorm::UnboundedSum),
        other => Err(syntax(
            line,
            format!(
                "{key}: expected 'max', 'probor'{}, got '{other}'",
                if sum_ok { " or 'sum'" } else { "" }
            ),
        )),
    }
}

#[derive(Default)]
struct VarDraft {
    line: usize,
    name: Option<String>,
    /// `(line, min, max)`.
    range: Option<(usize, f64, f64)>,
    num_mfs: Option<(usize, usize)>,
    mfs: Vec<(usize, usize, Term)>,
}

enum Section {
    None,
    System,
    Input(usize),
    Output(usize),
    Rules,
}

/// Reads a `.fis` file's text.
pub fn from_str(text: &str) -> Result<Engine, FileError> {
    let mut section = Section::None;
    let mut name = String::new();
    let mut kind: Option<(usize, String)> = None;
    let mut counts: [Option<(usize, usize)>; 3] = [None; 3];
    let mut methods: [Option<(usize, String)>; 5] = Default::default();
    let mut inputs: Vec<VarDraft> = Vec::new();
    let mut outputs: Vec<VarDraft> = Vec::new();
    let mut rule_lines: Vec<(usize, &str)> = Vec::new();
    let mut seen_system = false;

    for (i, raw) in crate::text_lines(text).enumerate() {
        let ln = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('%') || line.starts_with('#') {
            continue;
        }
        if line.starts_with('[') {
            let head = line
                .strip_suffix(']')
                .map(|h| &h[1..])
                .ok_or_else(|| syntax(ln, format!("section header `{line}` must end with ]")))?;
            let numbered = |prefix: &str,
                            list: &mut Vec<VarDraft>|
             -> Result<Option<usize>, FileError> {
                if let Some(n) = head.strip_prefix(prefix) {
                    let k = parse_count(ln, head, n)?;
                    let limit = if prefix == "Input" {
                        MAX_INPUTS
                    } else {
                        MAX_OUTPUTS
                    };
                    if k > limit && k == list.len() + 1 {
                        return Err(syntax(
                                ln,
                                format!("[{head}]: more than {limit} {prefix}s; antisway allows at most {limit}"),
                            ));
                    }
                    if k != list.len() + 1 {
                        return Err(syntax(
                            ln,
                            format!("expected [{prefix}{}] here, got [{head}]", list.len() + 1),
                        ));
                    }
                    list.push(VarDraft {
                        line: ln,
                        ..Default::default()
                    });
                    Ok(Some(k - 1))
                } else {
                    Ok(None)
                }
            };
            section = if head == "System" {
                if seen_system {
                    return Err(syntax(ln, "a second [System] section"));
                }
                seen_system = true;
                Section::System
            } else if head == "Rules" {
                Section::Rules
            } else if let Some(k) = numbered("Input", &mut inputs)? {
                Section::Input(k)
            } else if let Some(k) = numbered("Output", &mut outputs)? {
                Section::Output(k)
            } else {
                return Err(syntax(
                    ln,
                    format!("unknown section [{head}]; expected [System], [InputN], [OutputN] or [Rules]"),
                ));
            };
            continue;
        }
        match section {
            Section::None => {
                return Err(syntax(
                    ln,
                    "expected a section header such as [System] before any setting",
                ))
            }
            Section::Rules => rule_lines.push((ln, line)),
            Section::System => {
                let (key, value) = line
                    .split_once('=')
                    .ok_or_else(|| syntax(ln, format!("expected Key=Value, got `{line}`")))?;
                let key = key.trim();
                match key {
                    "Name" => name = unquote(ln, key, value)?,
                    "Type" => kind = Some((ln, unquote(ln, key, value)?)),
                    "Version" => {}
                    "NumInputs" => counts[0] = Some((ln, parse_count(ln, key, value)?)),
                    "NumOutputs" => counts[1] = Some((ln, parse_count(ln, key, value)?)),
                    "NumRules" => counts[2] = Some((ln, parse_count(ln, key, value)?)),
                    "AndMethod" => methods[0] = Some((ln, unquote(ln, key, value)?)),
                    "OrMethod" => methods[1] = Some((ln, unquote(ln, key, value)?)),
                    "ImpMethod" => methods[2] = Some((ln, unquote(ln, key, value)?)),
                    "AggMethod" => methods[3] = Some((ln, unquote(ln, key, value)?)),
                    "DefuzzMethod" => methods[4] = Some((ln, unquote(ln, key, value)?)),
                    other => {
                        return Err(syntax(
                            ln,
                            format!(
                                "unknown [System] key `{other}`; expected Name, Type, Version, NumInputs, \
                                 NumOutputs, NumRules, AndMethod, OrMethod, ImpMethod, AggMethod, DefuzzMethod"
                            ),
                        ))
                    }
                }
            }
            Section::Input(k) | Section::Output(k) => {
                let is_input = matches!(section, Section::Input(_));
                let draft = if is_input {
                    &mut inputs[k]
                } else {
                    &mut outputs[k]
                };
                let (key, value) = line
                    .split_once('=')
                    .ok_or_else(|| syntax(ln, format!("expected Key=Value, got `{line}`")))?;
                let key = key.trim();
                if key == "Name" {
                    draft.name = Some(unquote(ln, key, value)?);
                } else if key == "Range" {
                    let r = parse_array(ln, key, value)?;
                    if r.len() != 2 || r[0] >= r[1] {
                        return Err(syntax(
                            ln,
                            format!(
                                "Range: expected [min max] with min < max, got {}",
                                value.trim()
                            ),
                        ));
                    }
                    draft.range = Some((ln, r[0], r[1]));
                } else if key == "NumMFs" {
                    draft.num_mfs = Some((ln, parse_count(ln, key, value)?));
                } else if let Some(n) = key.strip_prefix("MF") {
                    let idx = parse_count(ln, key, n)?;
                    // 'name':'type',[params]
                    let (lhs, params) = value.rsplit_once(',').ok_or_else(|| {
                        syntax(
                            ln,
                            format!(
                                "{key}: expected 'name':'type',[params], got `{}`",
                                value.trim()
                            ),
                        )
                    })?;
                    let (tname, tkind) = lhs.split_once(':').ok_or_else(|| {
                        syntax(
                            ln,
                            format!("{key}: expected 'name':'type' before the parameters"),
                        )
                    })?;
                    let tname = unquote(ln, "MF name", tname)?;
                    let tkind = unquote(ln, "MF type", tkind)?;
                    let p = parse_array(ln, key, params)?;
                    let m = membership_from_matlab(ln, &tkind, &p)?;
                    if m.eq(&Membership::Linear {
                        coefficients: Vec::new(),
                    }) {
                        return Err(syntax(ln, "linear MF needs coefficients"));
                    }
                    draft.mfs.push((ln, idx, Term::new(tname, m)));
                } else {
                    return Err(syntax(
                        ln,
                        format!("unknown key `{key}`; expected Name, Range, NumMFs or MFn"),
                    ));
                }
            }
        }
    }
    if !seen_system {
        return Err(syntax(
            crate::text_lines(text).count().max(1),
            "missing [System] section",
        ));
    }
    let method = |i: usize, default: &str| -> (usize, String) {
        methods[i].clone().unwrap_or((0, default.to_string()))
    };
    let (tl, type_name) = kind.unwrap_or((0, "mamdani".into()));
    let sugeno = match type_name.as_str() {
        "mamdani" => false,
        "sugeno" => true,
        other => {
            return Err(syntax(
                tl,
                format!("Type: expected 'mamdani' or 'sugeno', got '{other}'"),
            ))
        }
    };
    let (l, m) = method(0, "min");
    let conjunction = tnorm_from_matlab(l, "AndMethod", &m)?;
    let (l, m) = method(1, "max");
    let disjunction = snorm_from_matlab(l, "OrMethod", &m, false)?;
    let (l, m) = method(2, if sugeno { "prod" } else { "min" });
    let implication = tnorm_from_matlab(l, "ImpMethod", &m)?;
    let (l, m) = method(3, if sugeno { "sum" } else { "max" });
    let aggregation = snorm_from_matlab(l, "AggMethod", &m, true)?;
    let (l, m) = method(4, if sugeno { "wtaver" } else { "centroid" });
    let defuzzifier = match (m.as_str(), sugeno) {
        ("centroid", false) => Defuzzifier::Centroid(Sampling::Exact),
        ("bisector", false) => Defuzzifier::Bisector(Sampling::Exact),
        ("mom", false) => Defuzzifier::MeanOfMaximum(Sampling::Exact),
        ("som", false) => Defuzzifier::SmallestOfMaximum(Sampling::Exact),
        ("lom", false) => Defuzzifier::LargestOfMaximum(Sampling::Exact),
        ("wtaver", true) => Defuzzifier::WeightedAverage,
        ("wtsum", true) => Defuzzifier::WeightedSum,
        (other, false) => {
            return Err(syntax(
                l,
                format!("DefuzzMethod: expected centroid, bisector, mom, som or lom for a mamdani system, got '{other}'"),
            ))
        }
        (other, true) => {
            return Err(syntax(
                l,
                format!("DefuzzMethod: expected wtaver or wtsum for a sugeno system, got '{other}'"),
            ))
        }
    };
    for (c, what, have) in [
        (counts[0], "NumInputs", inputs.len()),
        (counts[1], "NumOutputs", outputs.len()),
        (counts[2], "NumRules", rule_lines.len()),
    ] {
        if let Some((l, n)) = c {
            if n != have {
                return Err(syntax(l, format!("{what}={n} but the file has {have}")));
            }
        }
    }
    let finish = |d: VarDraft,
                  what: &str,
                  k: usize|
     -> Result<(String, f64, f64, Vec<Term>, VariablePlace), FileError> {
        let name = d
            .name
            .ok_or_else(|| syntax(d.line, format!("[{what}{}] has no Name=", k + 1)))?;
        let (range_line, lo, hi) = d
            .range
            .ok_or_else(|| syntax(d.line, format!("[{what}{}] has no Range=", k + 1)))?;
        if let Some((l, n)) = d.num_mfs {
            if n != d.mfs.len() {
                return Err(syntax(
                    l,
                    format!("NumMFs={n} but [{what}{}] lists {}", k + 1, d.mfs.len()),
                ));
            }
        }
        let mut place = VariablePlace {
            name: name.clone(),
            header: d.line,
            range: range_line,
            terms: Vec::with_capacity(d.mfs.len()),
        };
        let mut terms: Vec<Term> = Vec::with_capacity(d.mfs.len());
        for (j, (l, idx, t)) in d.mfs.into_iter().enumerate() {
            if idx != j + 1 {
                return Err(syntax(l, format!("expected MF{} here, got MF{idx}", j + 1)));
            }
            if let Some(first) = terms.iter().position(|u| u.name == t.name) {
                return Err(syntax(
                        l,
                        format!(
                            "MF{idx} '{}': [{what}{}] already has an MF with this name (MF{}); rules and tools name MFs, so names must be unique",
                            t.name,
                            k + 1,
                            first + 1
                        ),
                    ));
            }
            if what == "Output"
                && sugeno
                && !matches!(
                    t.membership,
                    Membership::Constant { .. } | Membership::Linear { .. }
                )
            {
                return Err(syntax(
                        l,
                        format!(
                            "MF{idx} '{}': a sugeno output's MFs must be 'constant' or 'linear' (as MATLAB requires), got '{}'",
                            t.name,
                            membership_to_matlab(&t.membership).0
                        ),
                    ));
            }
            place.terms.push((t.name.clone(), l));
            terms.push(t);
        }
        Ok((name, lo, hi, terms, place))
    };
    let n_inputs = inputs.len();
    let mut places = Places::default();
    let mut in_vars = Vec::new();
    let mut names: Vec<(String, usize)> = Vec::new();
    let mut unique = |name: &str, line: usize| -> Result<(), FileError> {
        if let Some((_, first)) = names.iter().find(|(n, _)| n == name) {
            return Err(syntax(
                line,
                format!(
                    "a second variable named '{name}' (the first is at line {first}); variable names (inputs and outputs together) must be unique"
                ),
            ));
        }
        names.push((name.to_string(), line));
        Ok(())
    };
    for (k, d) in inputs.into_iter().enumerate() {
        let line = d.line;
        let (name, lo, hi, terms, place) = finish(d, "Input", k)?;
        places.variables.push(place);
        unique(&name, line)?;
        if terms
            .iter()
            .any(|t| matches!(t.membership, Membership::Linear { .. }))
        {
            return Err(syntax(
                line,
                "linear MFs are only allowed on sugeno outputs",
            ));
        }
        in_vars.push(InputVariable::new(name, lo, hi, terms));
    }
    let mut out_vars = Vec::new();
    for (k, d) in outputs.into_iter().enumerate() {
        let line = d.line;
        let (name, lo, hi, terms, place) = finish(d, "Output", k)?;
        places.variables.push(place);
        unique(&name, line)?;
        let mut v = OutputVariable::new(name, lo, hi, terms);
        // MATLAB's Sugeno output is the rule-by-rule weighted average whatever AggMethod says.
        v.aggregation = if sugeno {
            SNorm::UnboundedSum
        } else {
            aggregation
        };
        v.defuzzifier = defuzzifier;
        out_vars.push(v);
    }
    let mut rules = Vec::with_capacity(rule_lines.len());
    for &(l, line) in &rule_lines {
        rules.push(parse_rule(l, line, &in_vars, &out_vars, n_inputs)?);
    }
    places
        .rules
        .push(rule_lines.iter().map(|&(l, _)| l).collect());
    let spec = EngineSpec {
        name,
        description: String::new(),
        inputs: in_vars,
        outputs: out_vars,
        rule_blocks: vec![RuleBlock {
            name: String::new(),
            conjunction,
            disjunction,
            implication,
            rules,
        }],
        out_of_range: OutOfRange::Clamp,
        no_rule_fired: NoRuleFired::MidRange,
        activation_threshold: 0.0,
    };
    places.build(spec)
}

/// `a1 a2 ..., c1 c2 ... (weight) : connection`
fn parse_rule(
    ln: usize,
    line: &str,
    inputs: &[InputVariable],
    outputs: &[OutputVariable],
    n_inputs: usize,
) -> Result<Rule, FileError> {
    let expected = "expected `in1 in2 ..., out1 out2 ... (weight) : 1|2`";
    let (body, conn) = line
        .split_once(':')
        .ok_or_else(|| syntax(ln, format!("rule: missing `: connection`; {expected}")))?;
    let or = match conn.trim() {
        "1" => false,
        "2" => true,
        other => {
            return Err(syntax(
                ln,
                format!("rule connection must be 1 (and) or 2 (or), got `{other}`"),
            ))
        }
    };
    let (indices, weight) = body
        .split_once('(')
        .ok_or_else(|| syntax(ln, format!("rule: missing `(weight)`; {expected}")))?;
    let weight = weight
        .trim()
        .strip_suffix(')')
        .ok_or_else(|| syntax(ln, format!("rule: `(weight)` is not closed; {expected}")))?;
    let weight = parse_number(ln, "rule weight", weight)?;
    if !(0.0..=1.0).contains(&weight) {
        return Err(syntax(
            ln,
            format!("rule weight must be in [0, 1], got {weight}"),
        ));
    }
    let ints = |s: &str| -> Result<Vec<i64>, FileError> {
        s.split(|c: char| c.is_whitespace() || c == ',')
            .filter(|p| !p.is_empty())
            .map(|p| {
                p.parse::<i64>().map_err(|_| {
                    syntax(ln, format!("rule: expected a membership index, got `{p}`"))
                })
            })
            .collect()
    };
    let (ante, cons) = match indices.split_once(',') {
        Some((a, c)) => (ints(a)?, ints(c)?),
        None => {
            let all = ints(indices)?;
            if all.len() < n_inputs {
                return Err(syntax(ln, format!("rule: {expected}")));
            }
            let (a, c) = all.split_at(n_inputs);
            (a.to_vec(), c.to_vec())
        }
    };
    if ante.len() != inputs.len() {
        return Err(syntax(
            ln,
            format!(
                "rule has {} antecedent indices, expected {} (one per input)",
                ante.len(),
                inputs.len()
            ),
        ));
    }
    if cons.len() != outputs.len() {
        return Err(syntax(
            ln,
            format!(
                "rule has {} consequent indices, expected {} (one per output)",
                cons.len(),
                outputs.len()
            ),
        ));
    }
    let mut antecedent: Option<Antecedent> = None;
    for (i, &a) in ante.iter().enumerate() {
        if a == 0 {
            continue;
        }
        let t = a.unsigned_abs() as usize;
        if t > inputs[i].terms.len() {
            return Err(syntax(
                ln,
                format!(
                    "input `{}` has {} MFs, rule names MF {a}",
                    inputs[i].name,
                    inputs[i].terms.len()
                ),
            ));
        }
        let leaf = Antecedent::Is {
            input: i,
            term: t - 1,
            negated: a < 0,
        };
        antecedent = Some(match antecedent {
            None => leaf,
            Some(prev) if or => prev.or(leaf),
            Some(prev) => prev.and(leaf),
        });
    }
    let antecedent =
        antecedent.ok_or_else(|| syntax(ln, "rule has no antecedent (all indices 0)"))?;
    let mut consequents = Vec::new();
    for (o, &c) in cons.iter().enumerate() {
        if c == 0 {
            continue;
        }
        let t = c.unsigned_abs() as usize;
        if t > outputs[o].terms.len() {
            return Err(syntax(
                ln,
                format!(
                    "output `{}` has {} MFs, rule names MF {c}",
                    outputs[o].name,
                    outputs[o].terms.len()
                ),
            ));
        }
        consequents.push(Consequent {
            output: o,
            term: t - 1,
            negated: c < 0,
        });
    }
    if consequents.is_empty() {
        return Err(syntax(ln, "rule has no consequent (all output indices 0)"));
    }
    Ok(Rule {
        antecedent,
        consequents,
        weight,
    })
}

fn fmt_array(v: &[f64]) -> String {
    let mut s = String::from("[");
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = write!(s, "{x}");
    }
    s.push(']');
    s
}

fn unsupported(message: String) -> FileError {
    FileError::Unsupported {
        format: ".fis",
        message,
    }
}

/// Flattens an all-AND or all-OR antecedent into one index per input.
fn flatten(a: &Antecedent, n_inputs: usize) -> Result<(Vec<i64>, Option<bool>), FileError> {
    fn walk(a: &Antecedent, out: &mut Vec<i64>, conn: &mut Option<bool>) -> Result<(), FileError> {
        match a {
            Antecedent::Is {
                input,
                term,
                negated,
            } => {
                if out[*input] != 0 {
                    return Err(unsupported("a rule names the same input twice".into()));
                }
                let t = *term as i64 + 1;
                out[*input] = if *negated { -t } else { t };
                Ok(())
            }
            Antecedent::And(x, y) | Antecedent::Or(x, y) => {
                let is_or = matches!(a, Antecedent::Or(..));
                match conn {
                    Some(c) if *c != is_or => {
                        return Err(unsupported(
                            "a rule mixes `and` and `or`; MATLAB rules are all-and or all-or"
                                .into(),
                        ))
                    }
                    _ => *conn = Some(is_or),
                }
                walk(x, out, conn)?;
                walk(y, out, conn)
            }
        }
    }
    let mut out = vec![0i64; n_inputs];
    let mut conn = None;
    walk(a, &mut out, &mut conn)?;
    Ok((out, conn))
}

fn tnorm_to_matlab(t: TNorm, key: &str) -> Result<&'static str, FileError> {
    match t {
        TNorm::Minimum => Ok("min"),
        TNorm::AlgebraicProduct => Ok("prod"),
        other => Err(unsupported(format!(
            "{key}: MATLAB has no {}",
            other.name()
        ))),
    }
}

fn snorm_to_matlab(s: SNorm, key: &str, sum_ok: bool) -> Result<&'static str, FileError> {
    match s {
        SNorm::Maximum => Ok("max"),
        SNorm::AlgebraicSum => Ok("probor"),
        SNorm::UnboundedSum if sum_ok => Ok("sum"),
        other => Err(unsupported(format!(
            "{key}: MATLAB has no {}",
            other.name()
        ))),
    }
}

/// What [`to_string`] cannot carry into a `.fis` although the engine has it (the format has no
/// field for it), one sentence each; empty when the file says everything. `antisway fis
/// convert` prints these as warnings.
pub fn unwritten(engine: &Engine) -> Vec<String> {
    let spec = engine.spec();
    let mut notes = Vec::new();
    match spec.out_of_range {
        OutOfRange::Clamp => {}
        OutOfRange::Evaluate => notes.push(
            "inputs are evaluated outside their ranges (`.fll` `lock-range: false`); a .fis has no such field: MATLAB evaluates as given, but antisway reads a .fis with inputs clamped to their ranges".to_string(),
        ),
        OutOfRange::Error => notes.push(
            "the out-of-range policy Error has no .fis field; antisway reads a .fis with inputs clamped to their ranges".to_string(),
        ),
    }
    if spec.no_rule_fired != NoRuleFired::MidRange {
        for v in &spec.outputs {
            if let (NoRuleFired::DefaultValue, Some(d)) = (spec.no_rule_fired, v.default_value) {
                if d != v.mid_range() {
                    notes.push(format!(
                        "output `{}`: `default: {d}` has no .fis field; MATLAB and antisway use the mid-range {} when no rule fires",
                        v.name,
                        v.mid_range()
                    ));
                }
            }
        }
        if spec.no_rule_fired == NoRuleFired::Error {
            notes.push(
                "the no-rule-fired policy Error has no .fis field; a .fis uses the mid-range"
                    .to_string(),
            );
        }
    }
    if spec.activation_threshold != 0.0 {
        notes.push(format!(
            "the activation threshold {} has no .fis field; a .fis fires every rule with strength above 0",
            spec.activation_threshold
        ));
    }
    if !spec.description.is_empty() {
        notes.push("the description has no .fis field and is left out".to_string());
    }
    for b in spec.rule_blocks.iter().filter(|b| !b.name.is_empty()) {
        notes.push(format!(
            "the rule block name `{}` has no .fis field and is left out",
            b.name
        ));
    }
    notes
}

/// The rule for names [`to_string`] writes, said in its refusals.
pub const NAME_RULE: &str = "a .fis name is written between single quotes (Name='...', MFn='name':'type',[...]) \
     with no escapes, so it cannot contain `'` or a line break, and a term (MF) name cannot contain `:`";

/// Why `name` breaks [`NAME_RULE`], if it does.
fn name_problem(name: &str, term: bool) -> Option<String> {
    name.chars()
        .find(|&c| matches!(c, '\'' | '\n' | '\r') || (term && c == ':'))
        .map(|c| format!("the name contains {}", crate::fll::shown(c)))
}

/// The first name of `spec` that [`NAME_RULE`] refuses, as an [`FileError::Unsupported`].
fn check_names(spec: &EngineSpec) -> Result<(), FileError> {
    let refuse = |what: String, why: String| {
        Err(unsupported(format!(
            "{what}: {why}; {NAME_RULE}. Rename it in the source file"
        )))
    };
    if let Some(why) = name_problem(&spec.name, false) {
        return refuse(format!("the system name `{}`", spec.name), why);
    }
    let inputs = spec.inputs.iter().map(|v| ("input", &v.name, &v.terms));
    let outputs = spec.outputs.iter().map(|v| ("output", &v.name, &v.terms));
    for (kind, name, terms) in inputs.chain(outputs) {
        if let Some(why) = name_problem(name, false) {
            return refuse(format!("{kind} `{name}`"), why);
        }
        for t in terms {
            if let Some(why) = name_problem(&t.name, true) {
                return refuse(format!("{kind} `{name}`, term `{}`", t.name), why);
            }
        }
    }
    Ok(())
}

/// Writes an engine as `.fis` text (numbers in shortest round-trip form). Names the format
/// cannot hold ([`NAME_RULE`]) are refused; what it has no field for is left out, and
/// [`unwritten`] lists it.
pub fn to_string(engine: &Engine) -> Result<String, FileError> {
    let spec: &EngineSpec = engine.spec();
    check_names(spec)?;
    if spec.rule_blocks.len() > 1 {
        return Err(unsupported(format!(
            "{} rule blocks; MATLAB has one",
            spec.rule_blocks.len()
        )));
    }
    let block = spec.rule_blocks.first();
    let first = &spec.outputs[0];
    for o in &spec.outputs {
        if o.aggregation != first.aggregation || o.defuzzifier != first.defuzzifier {
            return Err(unsupported(format!(
                "output `{}` has its own aggregation/defuzzifier; MATLAB has one for all outputs",
                o.name
            )));
        }
    }
    let sugeno = first.defuzzifier.is_sugeno();
    let defuzz = match first.defuzzifier {
        Defuzzifier::Centroid(_) => "centroid",
        Defuzzifier::Bisector(_) => "bisector",
        Defuzzifier::MeanOfMaximum(_) => "mom",
        Defuzzifier::SmallestOfMaximum(_) => "som",
        Defuzzifier::LargestOfMaximum(_) => "lom",
        Defuzzifier::WeightedAverage => "wtaver",
        Defuzzifier::WeightedSum => "wtsum",
    };
    let (and, or, imp) = match block {
        Some(b) => (b.conjunction, b.disjunction, b.implication),
        None => (TNorm::Minimum, SNorm::Maximum, TNorm::Minimum),
    };
    let n_rules = block.map_or(0, |b| b.rules.len());
    let mut s = String::new();
    let _ = writeln!(s, "[System]");
    let _ = writeln!(s, "Name='{}'", spec.name);
    let _ = writeln!(s, "Type='{}'", if sugeno { "sugeno" } else { "mamdani" });
    let _ = writeln!(s, "Version=2.0");
    let _ = writeln!(s, "NumInputs={}", spec.inputs.len());
    let _ = writeln!(s, "NumOutputs={}", spec.outputs.len());
    let _ = writeln!(s, "NumRules={n_rules}");
    let _ = writeln!(s, "AndMethod='{}'", tnorm_to_matlab(and, "AndMethod")?);
    let _ = writeln!(s, "OrMethod='{}'", snorm_to_matlab(or, "OrMethod", false)?);
    let _ = writeln!(s, "ImpMethod='{}'", tnorm_to_matlab(imp, "ImpMethod")?);
    let _ = writeln!(
        s,
        "AggMethod='{}'",
        snorm_to_matlab(first.aggregation, "AggMethod", true)?
    );
    let _ = writeln!(s, "DefuzzMethod='{defuzz}'");
    let var = |s: &mut String, head: String, name: &str, lo: f64, hi: f64, terms: &[Term]| {
        let _ = writeln!(s, "\n[{head}]");
        let _ = writeln!(s, "Name='{name}'");
        let _ = writeln!(s, "Range={}", fmt_array(&[lo, hi]));
        let _ = writeln!(s, "NumMFs={}", terms.len());
        for (j, t) in terms.iter().enumerate() {
            let (kind, p) = membership_to_matlab(&t.membership);
            let _ = writeln!(s, "MF{}='{}':'{kind}',{}", j + 1, t.name, fmt_array(&p));
        }
    };
    for (i, v) in spec.inputs.iter().enumerate() {
        var(
            &mut s,
            format!("Input{}", i + 1),
            &v.name,
            v.minimum,
            v.maximum,
            &v.terms,
        );
    }
    for (i, v) in spec.outputs.iter().enumerate() {
        var(
            &mut s,
            format!("Output{}", i + 1),
            &v.name,
            v.minimum,
            v.maximum,
            &v.terms,
        );
    }
    let _ = writeln!(s, "\n[Rules]");
    if let Some(b) = block {
        for r in &b.rules {
            let (ante, conn) = flatten(&r.antecedent, spec.inputs.len())?;
            let mut cons = vec![0i64; spec.outputs.len()];
            for c in &r.consequents {
                if cons[c.output] != 0 {
                    return Err(unsupported("a rule names the same output twice".into()));
                }
                let t = c.term as i64 + 1;
                cons[c.output] = if c.negated { -t } else { t };
            }
            let join = |v: &[i64]| {
                v.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            let _ = writeln!(
                s,
                "{}, {} ({}) : {}",
                join(&ante),
                join(&cons),
                r.weight,
                if conn == Some(true) { 2 } else { 1 }
            );
        }
    }
    Ok(s)
}
