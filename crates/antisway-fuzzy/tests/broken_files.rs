//! Broken-file generator for both parsers: start from the shipped controller files, damage
//! them (cut, splice, duplicate, replace tokens, insert junk) and require an Ok engine or a
//! clean error whose line number lies inside the file — never a panic.
use antisway_fuzzy::paper::PAPER_FIS;
use antisway_fuzzy::{fis, fll, FileError};
use proptest::prelude::*;

fn fll_text() -> String {
    fll::to_string(&fis::from_str(PAPER_FIS).unwrap()).unwrap()
}

#[derive(Debug, Clone)]
enum Damage {
    Truncate(usize),
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceToken(usize, usize, String),
    InsertJunk(usize, String),
}

fn damage() -> impl Strategy<Value = Damage> {
    let junk = prop_oneof![
        Just("".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just("'".to_string()),
        Just(":".to_string()),
        Just("=".to_string()),
        Just("(".to_string()),
        Just(")".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-1e309".to_string()),
        Just("0".to_string()),
        Just("-0".to_string()),
        Just("99999999999999999999".to_string()),
        Just("not".to_string()),
        Just("and".to_string()),
        Just("or".to_string()),
        Just("term:".to_string()),
        Just("[Input3]".to_string()),
        Just("RuleBlock:".to_string()),
        Just("MF9='x':'trimf',[1 0 2]".to_string()),
        "[ -~]{0,12}".prop_map(|s| s),
        "\\PC{0,4}".prop_map(|s| s),
    ];
    prop_oneof![
        (0usize..20_000).prop_map(Damage::Truncate),
        (0usize..200).prop_map(Damage::DeleteLine),
        (0usize..200).prop_map(Damage::DuplicateLine),
        (0usize..200, 0usize..200).prop_map(|(a, b)| Damage::SwapLines(a, b)),
        (0usize..200, 0usize..12, junk.clone()).prop_map(|(l, t, s)| Damage::ReplaceToken(l, t, s)),
        (0usize..200, junk).prop_map(|(l, s)| Damage::InsertJunk(l, s)),
    ]
}

fn apply(text: &str, ds: &[Damage]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for d in ds {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match d {
            Damage::Truncate(k) => {
                let joined = lines.join("\n");
                let mut cut = (*k).min(joined.len());
                while !joined.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = joined[..cut].lines().map(str::to_string).collect();
            }
            Damage::DeleteLine(i) => {
                lines.remove(i % n);
            }
            Damage::DuplicateLine(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Damage::SwapLines(a, b) => lines.swap(a % n, b % n),
            Damage::ReplaceToken(i, t, s) => {
                let l = &lines[i % n];
                let mut toks: Vec<&str> = l.split(' ').collect();
                let k = t % toks.len();
                toks[k] = s;
                lines[i % n] = toks.join(" ");
            }
            Damage::InsertJunk(i, s) => {
                let l = &mut lines[i % n];
                let mut at = (s.len() * 7 + i) % (l.len() + 1);
                while !l.is_char_boundary(at) {
                    at -= 1;
                }
                l.insert_str(at, s);
            }
        }
    }
    lines.join("\n")
}

fn check(result: Result<antisway_fuzzy::Engine, FileError>, text: &str) {
    match result {
        Ok(engine) => {
            // Whatever parsed must evaluate without NaN at a few points.
            let mut s = engine.scratch();
            let mut out = vec![0.0; engine.outputs().len()];
            let mut x: Vec<f64> = engine
                .inputs()
                .iter()
                .map(|v| 0.5 * (v.minimum + v.maximum))
                .collect();
            for k in 0..3 {
                for (i, v) in engine.inputs().iter().enumerate() {
                    x[i] = v.minimum + (v.maximum - v.minimum) * k as f64 / 2.0;
                }
                if engine.process_with(&mut s, &x, &mut out).is_ok() {
                    assert!(out.iter().all(|v| v.is_finite()), "NaN output from\n{text}");
                }
            }
        }
        Err(e @ (FileError::Syntax { line, .. } | FileError::InvalidAt { line, .. })) => {
            // The readers end lines at \r\n, \n and a lone \r.
            let n = text
                .replace("\r\n", "\n")
                .replace('\r', "\n")
                .lines()
                .count()
                .max(1);
            assert!(line >= 1 && line <= n, "line {line} outside 1..={n}: {e}");
            assert!(!e.to_string().is_empty());
        }
        Err(other) => assert!(!other.to_string().is_empty()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn damaged_fis_never_panics(ds in proptest::collection::vec(damage(), 1..4)) {
        let text = apply(PAPER_FIS, &ds);
        check(fis::from_str(&text), &text);
    }

    #[test]
    fn damaged_fll_never_panics(ds in proptest::collection::vec(damage(), 1..4)) {
        let text = apply(&fll_text(), &ds);
        check(fll::from_str(&text), &text);
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        check(fis::from_str(&text), &text);
        check(fll::from_str(&text), &text);
    }
}

// ---- Files a prober wrote to break the readers (each was accepted or crashed before) ----

use antisway_fuzzy::{
    Antecedent, BuildError, Consequent, Defuzzifier, Engine, EngineSpec, EvalError, InputVariable,
    Membership, NoRuleFired, OutOfRange, OutputVariable, Rule, RuleBlock, Term,
    MAX_ANTECEDENT_TERMS, MAX_INPUTS,
};

/// A one-input, one-output .fll with the given rule block lines and output settings.
fn small_fll(output: &str, block: &str) -> String {
    format!(
        "Engine: s\nInputVariable: x\n  range: -1 1\n  lock-range: true\n  term: N Triangle -2 -1 1\n  term: P Triangle -1 1 2\n\
         OutputVariable: y\n  range: -1 1\n{output}RuleBlock: b\n{block}"
    )
}

const MAMDANI_Y: &str = "  aggregation: Maximum\n  defuzzifier: Centroid\n  term: LO Triangle -1 -0.5 0\n  term: HI Triangle 0 0.5 1\n";

fn syntax_error(r: Result<Engine, FileError>) -> (usize, String) {
    match r {
        Err(FileError::Syntax { line, message }) => (line, message),
        Err(other) => panic!("expected a syntax error, got {other}"),
        Ok(_) => panic!("expected a syntax error, got an engine"),
    }
}

#[test]
fn deep_parentheses_are_refused_with_the_line_and_the_limit() {
    let rule = |depth: usize| {
        format!(
            "  rule: if {}x is N{} then y is LO\n",
            "(".repeat(depth),
            ")".repeat(depth)
        )
    };
    // 20 000 levels overflowed the stack (SIGABRT) before.
    let text = small_fll(MAMDANI_Y, &rule(20_000));
    let (line, msg) = syntax_error(fll::from_str(&text));
    assert_eq!(line, text.lines().count());
    assert!(msg.contains(&fll::MAX_NESTING.to_string()), "{msg}");
    assert!(msg.contains("nested"), "{msg}");
    let ok = small_fll(MAMDANI_Y, &rule(fll::MAX_NESTING));
    assert!(fll::from_str(&ok).is_ok());
    let over = small_fll(MAMDANI_Y, &rule(fll::MAX_NESTING + 1));
    assert!(fll::from_str(&over).is_err());
}

#[test]
fn long_antecedents_are_refused_with_the_line_and_the_limit() {
    let rule = |n: usize, conn: &str| {
        let parts = vec!["x is N"; n].join(&format!(" {conn} "));
        format!("  rule: if {parts} then y is LO\n")
    };
    for conn in ["and", "or"] {
        // 200 000 parts made a tree whose evaluation and drop overflowed the stack.
        let text = small_fll(MAMDANI_Y, &rule(200_000, conn));
        let (line, msg) = syntax_error(fll::from_str(&text));
        assert_eq!(line, text.lines().count());
        assert!(msg.contains(&MAX_ANTECEDENT_TERMS.to_string()), "{msg}");
        assert!(fll::from_str(&small_fll(MAMDANI_Y, &rule(MAX_ANTECEDENT_TERMS, conn))).is_ok());
        assert!(
            fll::from_str(&small_fll(MAMDANI_Y, &rule(MAX_ANTECEDENT_TERMS + 1, conn))).is_err()
        );
    }
}

/// A .fis with `n` inputs (one triangle each) and one rule naming all of them.
fn wide_fis(n: usize) -> String {
    let mut s =
        format!("[System]\nName='w'\nType='mamdani'\nNumInputs={n}\nNumOutputs=1\nNumRules=1\n");
    for i in 1..=n {
        s +=
            &format!("[Input{i}]\nName='x{i}'\nRange=[-1 1]\nNumMFs=1\nMF1='A':'trimf',[-1 0 1]\n");
    }
    s += "[Output1]\nName='y'\nRange=[-1 1]\nNumMFs=1\nMF1='A':'trimf',[-1 0 1]\n[Rules]\n";
    s += &format!("{}, 1 (1) : 1\n", vec!["1"; n].join(" "));
    s
}

#[test]
fn too_many_inputs_are_refused_at_the_first_one_too_many() {
    let text = wide_fis(MAX_INPUTS + 3);
    let (line, msg) = syntax_error(fis::from_str(&text));
    let header = format!("[Input{}]", MAX_INPUTS + 1);
    assert_eq!(text.lines().nth(line - 1), Some(header.as_str()), "{msg}");
    assert!(msg.contains(&MAX_INPUTS.to_string()), "{msg}");
    // Built in code, the engine refuses it as well.
    let spec = EngineSpec {
        inputs: (0..=MAX_INPUTS)
            .map(|i| {
                let t = Term::new(
                    "A",
                    Membership::Triangle {
                        a: -1.0,
                        b: 0.0,
                        c: 1.0,
                    },
                );
                InputVariable::new(format!("x{i}"), -1.0, 1.0, vec![t])
            })
            .collect(),
        ..fis::from_str(&wide_fis(2)).unwrap().into_spec()
    };
    assert!(matches!(
        Engine::new(spec),
        Err(BuildError::TooMany {
            limit: MAX_INPUTS,
            ..
        })
    ));
}

#[test]
fn rules_at_the_limits_fit_a_small_stack() {
    // Everything that walks an antecedent recursively (build, evaluation, clone, comparison,
    // drop, both writers) on the deepest trees the readers accept, on a 256 KiB stack.
    let mixed = {
        let parts = vec!["x is N"; MAX_ANTECEDENT_TERMS - 1].join(" and ");
        small_fll(
            MAMDANI_Y,
            &format!("  rule: if x is P or {parts} then y is LO\n"),
        )
    };
    let wide = wide_fis(MAX_INPUTS);
    std::thread::Builder::new()
        .stack_size(256 * 1024)
        .spawn(move || {
            for (engine, n) in [
                (fll::from_str(&mixed).unwrap(), 1),
                (fis::from_str(&wide).unwrap(), MAX_INPUTS),
            ] {
                let (out, _) = engine.eval(&vec![0.0; n]).unwrap();
                assert!(out[0].is_finite());
                let copy = engine.clone();
                assert_eq!(copy, engine);
                let again = fll::from_str(&fll::to_string(&copy).unwrap()).unwrap();
                assert_eq!(again.eval(&vec![0.0; n]).unwrap().0, out);
                if n > 1 {
                    let again = fis::from_str(&fis::to_string(&copy).unwrap()).unwrap();
                    assert_eq!(again.eval(&vec![0.0; n]).unwrap().0, out);
                }
                drop(copy);
            }
        })
        .unwrap()
        .join()
        .unwrap();
}

#[test]
fn a_deep_tree_built_in_code_is_refused_without_walking_it_recursively() {
    let mut a = Antecedent::is(0, 0);
    for _ in 0..MAX_ANTECEDENT_TERMS {
        a = a.and(Antecedent::is(0, 0));
    }
    let mut spec = fis::from_str(&wide_fis(1)).unwrap().into_spec();
    spec.rule_blocks[0].rules[0].antecedent = a;
    match Engine::new(spec) {
        Err(BuildError::TooMany { got, limit, what }) => {
            assert_eq!(
                (got, limit),
                (MAX_ANTECEDENT_TERMS + 1, MAX_ANTECEDENT_TERMS)
            );
            assert!(what.contains("rule 1 of block 1"), "{what}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn sugeno_outputs_with_membership_shapes_are_refused() {
    let text = PAPER_FIS
        .replace("Type='mamdani'", "Type='sugeno'")
        .replace("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'")
        .replace("ImpMethod='min'", "ImpMethod='prod'")
        .replace("AggMethod='max'", "AggMethod='sum'");
    let (line, msg) = syntax_error(fis::from_str(&text));
    assert!(
        text.lines().nth(line - 1).unwrap().contains("trimf"),
        "{msg}"
    );
    assert!(
        msg.contains("'constant' or 'linear'") && msg.contains("'NB'"),
        "{msg}"
    );

    let fll_text = small_fll(
        "  defuzzifier: WeightedAverage\n  term: LO Triangle -1 -0.5 0\n  term: HI Triangle 0 0.5 1\n",
        "  rule: if x is N then y is LO\n",
    );
    let (line, msg) = syntax_error(fll::from_str(&fll_text));
    assert_eq!(
        fll_text.lines().nth(line - 1),
        Some("  term: LO Triangle -1 -0.5 0")
    );
    assert!(
        msg.contains("Constant or Linear") && msg.contains("`y`"),
        "{msg}"
    );

    // Built in code: the engine refuses it.
    let mut spec = fll::from_str(&small_fll(MAMDANI_Y, "  rule: if x is N then y is LO\n"))
        .unwrap()
        .into_spec();
    spec.outputs[0].defuzzifier = Defuzzifier::WeightedAverage;
    assert!(matches!(Engine::new(spec), Err(BuildError::BadTerm { .. })));
}

#[test]
fn gaussians_whose_variance_underflows_are_refused() {
    // σ = 1e-200: σ² = 0 and every μ was NaN, reported as "no rule fired".
    for sigma in ["1e-200", "1e200"] {
        let text = PAPER_FIS.replacen("[4.2466090014400955 -30]", &format!("[{sigma} -30]"), 1);
        let (line, msg) = syntax_error(fis::from_str(&text));
        assert!(text.lines().nth(line - 1).unwrap().contains(sigma), "{msg}");
        assert!(msg.contains("sigma"), "{msg}");
    }
    assert!(
        fis::from_str(&PAPER_FIS.replacen("[4.2466090014400955 -30]", "[1e-100 -30]", 1)).is_ok()
    );
}

#[test]
fn output_ranges_must_be_integrable_and_hold_every_peak() {
    let range = |r: &str| PAPER_FIS.replacen("Range=[-0.6 0.6]", &format!("Range={r}"), 1);
    for (r, says) in [
        ("[-1e308 1e308]", "finite width"),
        ("[-1e155 1e155]", "too wide"),
        ("[10 20]", "entirely outside"),
        ("[-0.1 0.1]", "entirely outside"),
        ("[-0.5 0.7]", "cut off"),
    ] {
        let err = fis::from_str(&range(r)).unwrap_err().to_string();
        assert!(err.contains(says) && err.contains("`dKp`"), "{r}: {err}");
        assert!(!err.contains("000000000000"), "numbers are compact: {err}");
    }
    // The shipped end triangles reach past the range, but peak at its ends: accepted.
    assert!(fis::from_str(&range("[-0.6 0.6]")).is_ok());
    assert!(fis::from_str(&range("[-1e150 1e150]")).is_ok());
}

#[test]
fn an_overflowing_result_is_its_own_error_not_no_rule_fired() {
    let t = |v| Term::new("A", Membership::Constant { value: v });
    let mut y = OutputVariable::new(
        "y",
        -1.0,
        1.0,
        vec![
            t(1e308),
            Term::new("B", Membership::Constant { value: 1e308 }),
        ],
    );
    y.defuzzifier = Defuzzifier::WeightedSum;
    y.aggregation = antisway_fuzzy::SNorm::UnboundedSum;
    let x = InputVariable::new(
        "x",
        -1.0,
        1.0,
        vec![Term::new("A", Membership::Constant { value: 1.0 })],
    );
    let rule = |term| Rule {
        antecedent: Antecedent::is(0, 0),
        consequents: vec![Consequent {
            output: 0,
            term,
            negated: false,
        }],
        weight: 1.0,
    };
    let engine = Engine::new(EngineSpec {
        name: "overflow".into(),
        description: String::new(),
        inputs: vec![x],
        outputs: vec![y],
        rule_blocks: vec![RuleBlock::new(vec![rule(0), rule(1)])],
        out_of_range: OutOfRange::Clamp,
        no_rule_fired: NoRuleFired::MidRange,
        activation_threshold: 0.0,
    })
    .unwrap();
    let err = engine.eval(&[0.0]).unwrap_err();
    assert_eq!(err, EvalError::NonFiniteOutput { output: 0 });
    let named = err.named(&engine).to_string();
    assert!(
        named.contains("`y`") && named.contains("not a finite number"),
        "{named}"
    );
    assert!(!named.contains("no rule fired"));
}

#[test]
fn duplicate_names_are_refused_naming_the_duplicate() {
    let text = PAPER_FIS.replacen("Name='ec'", "Name='e'", 1);
    let (line, msg) = syntax_error(fis::from_str(&text));
    assert_eq!(text.lines().nth(line - 1), Some("[Input2]"));
    assert!(msg.contains("'e'"), "{msg}");
    let text = PAPER_FIS.replacen("MF2='NM'", "MF2='NB'", 1);
    let (line, msg) = syntax_error(fis::from_str(&text));
    assert!(
        text.lines().nth(line - 1).unwrap().starts_with("MF2='NB'"),
        "{msg}"
    );
    assert!(msg.contains("'NB'") && msg.contains("MF1"), "{msg}");

    let fll_text = fll_text();
    let text = fll_text.replacen("InputVariable: ec", "InputVariable: e", 1);
    let (line, msg) = syntax_error(fll::from_str(&text));
    assert_eq!(text.lines().nth(line - 1), Some("InputVariable: e"));
    assert!(msg.contains("`e`") && msg.contains("line 2"), "{msg}");
    let text = fll_text.replacen("term: NM", "term: NB", 1);
    let (line, msg) = syntax_error(fll::from_str(&text));
    assert!(
        text.lines()
            .nth(line - 1)
            .unwrap()
            .contains("term: NB Gaussian -20"),
        "{msg}"
    );
    assert!(msg.contains("`NB`"), "{msg}");
}

#[test]
fn fis_writer_lists_what_a_fis_cannot_hold() {
    let text = small_fll(
        &format!("  default: 0.75\n{MAMDANI_Y}"),
        "  rule: if x is N then y is LO\n",
    )
    .replace("lock-range: true", "lock-range: false");
    let engine = fll::from_str(&text).unwrap();
    let notes = fis::unwritten(&engine);
    assert_eq!(notes.len(), 3, "{notes:?}");
    assert!(notes[0].contains("lock-range: false"), "{notes:?}");
    assert!(
        notes[1].contains("default: 0.75") && notes[1].contains("`y`"),
        "{notes:?}"
    );
    // A .fis has one unnamed rule block.
    assert!(notes[2].contains("rule block name `b`"), "{notes:?}");
    // Nothing lost from the shipped .fis.
    assert!(fis::unwritten(&fis::from_str(PAPER_FIS).unwrap()).is_empty());
}

#[test]
fn fll_norms_and_locks_that_would_be_ignored_are_refused() {
    let rule = "  rule: if x is N and x is P then y is LO\n";
    for (block, says) in [
        ("  conjunction: none\n", "conjunction: none"),
        (
            "  conjunction: Minimum\n  implication: none\n",
            "implication: none",
        ),
    ] {
        let text = small_fll(MAMDANI_Y, &format!("{block}{rule}"));
        let (line, msg) = syntax_error(fll::from_str(&text));
        assert_eq!(line, text.lines().count(), "{msg}");
        assert!(msg.contains(says), "{msg}");
    }
    let or_rule = "  disjunction: none\n  rule: if x is N or x is P then y is LO\n";
    assert!(fll::from_str(&small_fll(MAMDANI_Y, or_rule)).is_err());
    // An unused `none` is harmless.
    assert!(fll::from_str(&small_fll(
        MAMDANI_Y,
        "  disjunction: none\n  rule: if x is N then y is LO\n"
    ))
    .is_ok());

    let sugeno = "  aggregation: none\n  defuzzifier: WeightedAverage\n  term: LO Constant -5\n  term: HI Constant 5\n";
    let block = "  implication: none\n  rule: if x is N then y is LO\n";
    assert!(fll::from_str(&small_fll(sugeno, block)).is_ok());
    let locked = small_fll(&format!("  lock-range: true\n{sugeno}"), block);
    let (line, msg) = syntax_error(fll::from_str(&locked));
    assert_eq!(locked.lines().nth(line - 1), Some("  lock-range: true"));
    assert!(msg.contains("`y`"), "{msg}");
    // A Mamdani output's value is always inside its range: lock-range: true is accepted.
    assert!(fll::from_str(&small_fll(
        &format!("  lock-range: true\n{MAMDANI_Y}"),
        rule
    ))
    .is_ok());
}

#[test]
fn byte_order_marks_and_old_mac_line_endings_are_read() {
    let paper = fis::from_str(PAPER_FIS).unwrap();
    let at = [12.0, -3.0];
    let want = paper.eval(&at).unwrap().0;
    for text in [
        format!("\u{feff}{PAPER_FIS}"),
        PAPER_FIS.replace('\n', "\r"),
        PAPER_FIS.replace('\n', "\r\n"),
    ] {
        assert_eq!(fis::from_str(&text).unwrap().eval(&at).unwrap().0, want);
    }
    let fll_text = fll_text();
    for text in [format!("\u{feff}{fll_text}"), fll_text.replace('\n', "\r")] {
        assert_eq!(fll::from_str(&text).unwrap().eval(&at).unwrap().0, want);
    }
    // Line numbers count lone CRs as line ends.
    let broken = PAPER_FIS
        .replace('\n', "\r")
        .replacen("NumMFs=7", "NumMFs=x", 1);
    let (line, _) = syntax_error(fis::from_str(&broken));
    assert_eq!(PAPER_FIS.lines().nth(line - 1), Some("NumMFs=7"));
}

#[test]
fn huge_numbers_in_messages_are_compact() {
    let engine = fis::from_str(PAPER_FIS)
        .unwrap()
        .with_policies(OutOfRange::Error, NoRuleFired::MidRange);
    let err = engine.eval(&[1e300, 0.0]).unwrap_err();
    assert_eq!(
        err.named(&engine).to_string(),
        "input `e` = 1e300 is outside its range [-30, 30]"
    );
    assert_eq!(
        err.to_string(),
        "input 0 = 1e300 is outside its range [-30, 30]"
    );
}
