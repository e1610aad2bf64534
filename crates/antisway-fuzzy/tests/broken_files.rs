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
        Err(FileError::Syntax { line, message }) => {
            let n = text.lines().count().max(1);
            assert!(
                line >= 1 && line <= n,
                "line {line} outside 1..={n}: {message}"
            );
            assert!(!message.is_empty());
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
