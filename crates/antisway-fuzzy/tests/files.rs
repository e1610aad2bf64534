use antisway_fuzzy::paper::{fuzzy_pid, DkdTable, PAPER_CLASSIC_DKD_FIS, PAPER_FIS};
use antisway_fuzzy::{fis, fll, BuildError, Engine, FileError};

fn probe(engine: &Engine) -> Vec<f64> {
    let mut out = Vec::new();
    for i in 0..=8 {
        for j in 0..=8 {
            let x = [-30.0 + 7.5 * i as f64 + 0.3, -15.0 + 3.75 * j as f64 - 0.2];
            let x = [x[0].clamp(-30.0, 30.0), x[1].clamp(-15.0, 15.0)];
            out.extend(engine.eval(&x).unwrap().0);
        }
    }
    out
}

#[test]
fn shipped_fis_is_the_built_in_controller() {
    let a = fis::from_str(PAPER_FIS).unwrap();
    let b = fuzzy_pid(DkdTable::AsPrinted);
    assert_eq!(probe(&a), probe(&b));
    let c = fis::from_str(PAPER_CLASSIC_DKD_FIS).unwrap();
    assert_eq!(probe(&c), probe(&fuzzy_pid(DkdTable::Classic)));
    assert_ne!(probe(&a), probe(&c));
}

#[test]
fn shipped_files_are_current() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../controllers/");
    for (dkd, stem) in [
        (DkdTable::AsPrinted, "paper_fuzzy_pid"),
        (DkdTable::Classic, "paper_fuzzy_pid_classic_dkd"),
    ] {
        let e = fuzzy_pid(dkd);
        let fis_text = std::fs::read_to_string(format!("{dir}{stem}.fis")).unwrap();
        let fll_text = std::fs::read_to_string(format!("{dir}{stem}.fll")).unwrap();
        assert_eq!(
            fis_text,
            fis::to_string(&e).unwrap(),
            "regenerate with the write_controllers example"
        );
        assert_eq!(
            fll_text,
            fll::to_string(&e).unwrap(),
            "regenerate with the write_controllers example"
        );
    }
}

#[test]
fn round_trips_give_identical_outputs() {
    let e = fuzzy_pid(DkdTable::Classic);
    let reference = probe(&e);
    let via_fis = fis::from_str(&fis::to_string(&e).unwrap()).unwrap();
    assert_eq!(probe(&via_fis), reference);
    let via_fll = fll::from_str(&fll::to_string(&e).unwrap()).unwrap();
    assert_eq!(probe(&via_fll), reference);
    let via_both = fis::from_str(
        &fis::to_string(&fll::from_str(&fll::to_string(&via_fis).unwrap()).unwrap()).unwrap(),
    )
    .unwrap();
    assert_eq!(probe(&via_both), reference);
}

/// 1-based line of the first line containing `needle`.
fn line_containing(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

fn line_of(e: FileError) -> usize {
    match e {
        FileError::Syntax { line, .. } => line,
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn fis_errors_name_the_line() {
    let bad = PAPER_FIS.replace(
        "MF3='NS':'gaussmf',[4.2466090014400955 -10]",
        "MF3='NS':'gaussmf',[4.24 -10 3]",
    );
    let err = fis::from_str(&bad).unwrap_err();
    assert!(err.to_string().contains("needs 2 parameters"), "{err}");
    assert_eq!(line_of(err), line_containing(&bad, "[4.24 -10 3]"));
    let bad = PAPER_FIS.replace("Range=[-15 15]", "Range=[15 -15]");
    assert_eq!(
        line_of(fis::from_str(&bad).unwrap_err()),
        line_containing(&bad, "Range=[15 -15]")
    );
    let bad = PAPER_FIS.replacen("1 1, 7 1 7 (1) : 1", "1 9, 7 1 7 (1) : 1", 1);
    let err = fis::from_str(&bad).unwrap_err();
    assert!(err.to_string().contains("has 7 MFs"), "{err}");
    let bad = PAPER_FIS.replace("NumRules=49", "NumRules=48");
    assert_eq!(
        line_of(fis::from_str(&bad).unwrap_err()),
        line_containing(&bad, "NumRules=48")
    );
}

#[test]
fn fll_errors_name_the_line() {
    let text = fll::to_string(&fuzzy_pid(DkdTable::AsPrinted)).unwrap();
    let bad = text.replacen("term: NB Gaussian -30", "term: NB Gausian -30", 1);
    let err = fll::from_str(&bad).unwrap_err();
    assert!(err.to_string().contains("Gausian"), "{err}");
    assert_eq!(line_of(err), line_containing(&bad, "Gausian"));
    let bad = text.replacen("then dKp is PB", "then dKp is XX", 1);
    let err = fll::from_str(&bad).unwrap_err();
    assert!(err.to_string().contains("no term `XX`"), "{err}");
}

/// A file written by pyfuzzylite's own FllExporter (tools/fuzzy_reference.py --export) reads
/// back as the same controller; fuzzylite rounds numbers to 3 decimals (σ = 4.247), so the
/// outputs agree with the built-in controller only to about 1e-4.
#[test]
fn reads_what_fuzzylite_writes() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/paper_fuzzy_pid.pyfuzzylite_export.fll"
    ))
    .unwrap();
    let theirs = fll::from_str(&text).unwrap();
    assert_eq!(theirs.rule_blocks()[0].rules.len(), 49);
    assert_eq!(
        theirs.outputs()[0].defuzzifier,
        antisway_fuzzy::Defuzzifier::Centroid(antisway_fuzzy::Sampling::Midpoints(100))
    );
    let ours = fuzzy_pid(DkdTable::AsPrinted)
        .with_sampling(antisway_fuzzy::Sampling::Midpoints(100))
        .unwrap();
    let (a, b) = (probe(&theirs), probe(&ours));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst > 0.0 && worst < 1e-3, "worst {worst}");
}

/// A .fll cut inside its last variable (QA: the message was printed twice, with an empty term
/// name and no line).
#[test]
fn fll_variable_without_terms_names_its_line_once() {
    let text = fll::to_string(&fuzzy_pid(DkdTable::AsPrinted)).unwrap();
    let cut = text.find("OutputVariable: dKd").unwrap();
    let end = cut + text[cut..].find("term:").unwrap();
    let bad = &text[..end];
    let err = fll::from_str(bad).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("OutputVariable `dKd` has no `term:` lines"),
        "{msg}"
    );
    assert_eq!(msg.matches("needs at least one").count(), 1, "{msg}");
    assert_eq!(line_of(err), line_containing(bad, "OutputVariable: dKd"));
}

/// A file without rules is refused at load (it used to evaluate every row to the mid-range 0).
#[test]
fn files_without_rules_are_refused() {
    let text = fll::to_string(&fuzzy_pid(DkdTable::AsPrinted)).unwrap();
    let bad = &text[..text.find("rule:").unwrap()];
    let err = fll::from_str(bad).unwrap_err();
    assert_eq!(err, FileError::Invalid(BuildError::NoRules));
    assert!(err.to_string().contains("no rules"), "{err}");
    let start = PAPER_FIS.find("[Rules]").unwrap();
    let bad = PAPER_FIS[..start].replace("NumRules=49", "NumRules=0");
    let err = fis::from_str(&bad).unwrap_err();
    assert!(err.to_string().contains("no rules"), "{err}");
}

/// `FileError::Invalid` (and `InvalidAt`) says its `BuildError` once: it is not also the
/// error's source, which anyhow's `{:#}` would print again.
#[test]
fn invalid_file_errors_have_no_repeated_source() {
    let err = FileError::Invalid(BuildError::NoRules);
    assert!(std::error::Error::source(&err).is_none());
    assert_eq!(err.to_string(), BuildError::NoRules.to_string());
    let err = FileError::InvalidAt {
        line: 7,
        error: BuildError::NoTerms("x".into()),
    };
    assert!(std::error::Error::source(&err).is_none());
    assert_eq!(
        err.to_string(),
        format!("line 7: {}", BuildError::NoTerms("x".into()))
    );
}

/// The line and message of a file that parses but does not build.
fn invalid_at(r: Result<Engine, FileError>) -> (usize, String) {
    match r {
        Err(e @ FileError::InvalidAt { line, .. }) => (line, e.to_string()),
        Err(other) => panic!("expected an error placed on a line, got {other:?}"),
        Ok(_) => panic!("expected an error, got an engine"),
    }
}

/// `r` is an error placed on line `line` whose message says each of `says`.
fn assert_placed(r: Result<Engine, FileError>, line: usize, says: &[&str]) {
    let (at, msg) = invalid_at(r);
    assert_eq!(at, line, "{msg}");
    assert!(msg.starts_with(&format!("line {line}: ")), "{msg}");
    for s in says {
        assert!(msg.contains(s), "{msg} (wanted {s:?})");
    }
}

/// A small .fis whose input and output share term names (its line numbers are listed below).
const SMALL_FIS: &str = "[System]
Name='t'
Type='mamdani'
NumInputs=1
NumOutputs=1
NumRules=1

[Input1]
Name='x'
Range=[-1 1]
NumMFs=2
MF1='a':'trimf',[-1 -1 1]
MF2='b':'trimf',[-1 1 1]

[Output1]
Name='u'
Range=[0 0.1]
NumMFs=2
MF1='a':'trimf',[0 0 0.1]
MF2='b':'trimf',[0 0.1 0.1]

[Rules]
1, 2 (1) : 1
";
// [Input1] is line 8, its Range line 10, MF2 line 13; [Output1] line 15, Range 17, MF2 20.

/// QA: "output `u`: term `b` peaks at 0.5 ..." named no line; errors of a .fis that parses but
/// does not build now name the line of the range, term or variable they are about.
#[test]
fn fis_build_errors_name_the_line() {
    assert!(fis::from_str(SMALL_FIS).is_ok());
    // A term whose peak is outside its output's range: the term's line (not the input's
    // term of the same name, line 13).
    let bad = SMALL_FIS.replace("MF2='b':'trimf',[0 0.1 0.1]", "MF2='b':'trimf',[-1 0.5 1]");
    assert_placed(
        fis::from_str(&bad),
        20,
        &["output `u`: term `b` peaks at 0.5, so it would be cut off by the range [0, 0.1]"],
    );
    // A range with an infinite width: the variable's Range line.
    let bad = SMALL_FIS.replace("Range=[-1 1]", "Range=[-1e308 1e308]");
    assert_placed(
        fis::from_str(&bad),
        10,
        &["variable `x`: range [-1e308, 1e308] must be finite"],
    );
    // An output error naming no term: the output's Range line.
    let bad = SMALL_FIS.replace("Range=[0 0.1]", "Range=[-1e155 1e155]");
    assert_placed(fis::from_str(&bad), 17, &["output `u`: range", "too wide"]);
    // A linear term with the wrong number of coefficients: its MF line.
    let bad = SMALL_FIS
        .replace("Type='mamdani'", "Type='sugeno'")
        .replace("MF1='a':'trimf',[0 0 0.1]", "MF1='a':'constant',[0]")
        .replace("MF2='b':'trimf',[0 0.1 0.1]", "MF2='b':'linear',[1 2 3]");
    assert_placed(
        fis::from_str(&bad),
        20,
        &["term `b`: a linear term needs 2 coefficients"],
    );
    // A variable without MFs: its section header.
    let start = SMALL_FIS.find("MF1='a':'trimf',[0 0 0.1]").unwrap();
    let bad = SMALL_FIS[..start]
        .replace("NumRules=1", "NumRules=0")
        .replace("Range=[0 0.1]\nNumMFs=2", "Range=[0 0.1]\nNumMFs=0");
    assert_placed(fis::from_str(&bad), 15, &["variable `u` has no terms"]);
    // Two variables of one name: the second one's header (a syntax error, found while
    // reading).
    let bad = SMALL_FIS.replace("Name='u'", "Name='x'");
    let err = fis::from_str(&bad).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("line 15: a second variable named 'x' (the first is at line 8)"),
        "{err}"
    );
    assert_eq!(line_of(err), 15);
    // What names no variable, term or rule keeps its message without a line.
    let start = SMALL_FIS.find("1, 2 (1) : 1").unwrap();
    let bad = SMALL_FIS[..start].replace("NumRules=1", "NumRules=0");
    assert_eq!(
        fis::from_str(&bad).unwrap_err(),
        FileError::Invalid(BuildError::NoRules)
    );
}

/// A small .fll whose input and output share term names (its line numbers are listed below).
const SMALL_FLL: &str = "Engine: t
InputVariable: x
  enabled: true
  range: -1 1
  lock-range: true
  term: a Triangle -1 -1 1
  term: b Triangle -1 1 1
OutputVariable: u
  enabled: true
  range: 0 0.1
  lock-range: false
  aggregation: Maximum
  defuzzifier: Centroid
  default: nan
  term: a Triangle 0 0 0.1
  term: b Triangle 0 0.1 0.1
RuleBlock: r
  conjunction: Minimum
  disjunction: Maximum
  implication: Minimum
  rule: if x is b then u is b
";
// InputVariable: x is line 2, its range line 4, term b line 7; OutputVariable: u line 8,
// range 10, term b line 16.

#[test]
fn fll_build_errors_name_the_line() {
    assert!(fll::from_str(SMALL_FLL).is_ok());
    let bad = SMALL_FLL.replace("term: b Triangle 0 0.1 0.1", "term: b Triangle -1 0.5 1");
    assert_placed(
        fll::from_str(&bad),
        16,
        &["output `u`: term `b` peaks at 0.5, so it would be cut off by the range [0, 0.1]"],
    );
    let bad = SMALL_FLL.replace("range: -1 1", "range: -1e308 1e308");
    assert_placed(
        fll::from_str(&bad),
        4,
        &["variable `x`: range [-1e308, 1e308] must be finite"],
    );
    let bad = SMALL_FLL.replace("range: 0 0.1", "range: -1e155 1e155");
    assert_placed(fll::from_str(&bad), 10, &["output `u`: range", "too wide"]);
    // A Linear term on an input: its term line.
    let bad = SMALL_FLL.replace("term: b Triangle -1 1 1", "term: b Linear 1 0");
    assert_placed(
        fll::from_str(&bad),
        7,
        &["variable `x`, term `b`: Linear terms are only allowed"],
    );
    let bad = SMALL_FLL.replace("OutputVariable: u", "OutputVariable: x");
    let err = fll::from_str(&bad).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("line 8: a second variable named `x` (the first is at line 2)"),
        "{err}"
    );
    assert_eq!(line_of(err), 8);
}

/// QA: the messages named the rule but not the values given.
#[test]
fn fis_messages_quote_the_values_given() {
    let bad = PAPER_FIS.replace("Range=[-30 30]", "Range=[30 -30]");
    let err = fis::from_str(&bad).unwrap_err().to_string();
    assert!(err.contains("min < max, got [30 -30]"), "{err}");
    let bad = PAPER_FIS.replacen("1 1, 7 1 7 (1) : 1", "1 1, 7 1 -9 (1) : 1", 1);
    let err = fis::from_str(&bad).unwrap_err().to_string();
    assert!(err.contains("has 7 MFs, rule names MF -9"), "{err}");
    let bad = PAPER_FIS.replacen(
        "MF1='NB':'trimf',[-0.8 -0.6 -0.4]",
        "MF1='NB':'trimf',[1 0 2]",
        1,
    );
    let err = fis::from_str(&bad).unwrap_err().to_string();
    assert!(
        err.contains("a <= b <= c and a < c, got 'trimf' [1 0 2]"),
        "{err}"
    );
}

#[test]
fn fll_misspelt_section_gets_a_suggestion() {
    let text = fll::to_string(&fuzzy_pid(DkdTable::AsPrinted)).unwrap();
    let bad = text.replacen("InputVariable: ec", "InputVaraible: ec", 1);
    let err = fll::from_str(&bad).unwrap_err();
    assert!(
        err.to_string().contains("did you mean `InputVariable:`?"),
        "{err}"
    );
    assert_eq!(line_of(err), line_containing(&bad, "InputVaraible"));
}
