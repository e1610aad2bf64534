//! Names the writers accept read back unchanged; names a format cannot hold are refused with
//! `FileError::Unsupported`, naming the variable or term and the format's rule for names.
//! (`Name='x y'` and `Name='a=b#c'` were written to .fll files the reader refused.)

use antisway_fuzzy::{fis, fll, Engine, EngineSpec, FileError};

const SYSTEM: &str = "[System]\nName='s'\nType='sugeno'\nNumInputs=1\nNumOutputs=1\nNumRules=2\n\
    DefuzzMethod='wtaver'\n[Input1]\nName='x'\nRange=[-1 1]\nNumMFs=2\n\
    MF1='a':'trimf',[-1 -1 1]\nMF2='b':'trimf',[-1 1 1]\n[Output1]\nName='u'\nRange=[0 1]\n\
    NumMFs=2\nMF1='lo':'constant',[0]\nMF2='hi':'constant',[1]\n[Rules]\n1, 1 (1) : 1\n2, 2 (1) : 1\n";

#[derive(Clone, Copy, Debug)]
enum Slot {
    System,
    Input,
    InputTerm,
    Output,
    OutputTerm,
}

const SLOTS: [Slot; 5] = [
    Slot::System,
    Slot::Input,
    Slot::InputTerm,
    Slot::Output,
    Slot::OutputTerm,
];

fn slot(spec: &mut EngineSpec, s: Slot) -> &mut String {
    match s {
        Slot::System => &mut spec.name,
        Slot::Input => &mut spec.inputs[0].name,
        Slot::InputTerm => &mut spec.inputs[0].terms[0].name,
        Slot::Output => &mut spec.outputs[0].name,
        Slot::OutputTerm => &mut spec.outputs[0].terms[1].name,
    }
}

/// The engine with `name` in `s`, or `None` when the engine itself refuses it (a duplicate).
fn named(s: Slot, name: &str) -> Option<Engine> {
    let mut spec = fis::from_str(SYSTEM).unwrap().into_spec();
    *slot(&mut spec, s) = name.to_string();
    Engine::new(spec).ok()
}

type Write = fn(&Engine) -> Result<String, FileError>;
type Read = fn(&str) -> Result<Engine, FileError>;
const FORMATS: [(&str, Write, Read); 2] = [
    (".fis", fis::to_string, fis::from_str),
    (".fll", fll::to_string, fll::from_str),
];

/// Writes `name` in `s` as `format`: `Ok(())` if it was written and reads back unchanged (and
/// evaluates the same), `Err(message)` if the writer refused it. Anything else fails the test.
fn write_and_read(format: usize, s: Slot, name: &str) -> Option<Result<(), String>> {
    let engine = named(s, name)?;
    let (ext, write, read) = FORMATS[format];
    Some(match write(&engine) {
        Ok(text) => {
            let back = read(&text).unwrap_or_else(|e| {
                panic!("{ext} {s:?} {name:?}: written but not readable: {e}\n{text}")
            });
            let mut spec = back.into_spec();
            assert_eq!(slot(&mut spec, s), name, "{ext} {s:?}\n{text}");
            let again = Engine::new(spec).unwrap();
            for x in [-1.0, -0.3, 0.0, 0.8] {
                assert_eq!(again.eval(&[x]).unwrap(), engine.eval(&[x]).unwrap());
            }
            Ok(())
        }
        Err(e) => {
            assert!(matches!(e, FileError::Unsupported { .. }), "{e:?}");
            let message = e.to_string();
            let rule = if format == 0 {
                fis::NAME_RULE
            } else if matches!(s, Slot::System) {
                fll::LINE_NAME_RULE
            } else {
                fll::NAME_RULE
            };
            assert!(message.contains(rule), "{message}");
            assert!(
                message.contains(&format!("`{name}`")),
                "{ext} {s:?} {name:?}: {message}"
            );
            Err(message)
        }
    })
}

#[test]
fn every_written_name_reads_back_and_the_rest_are_refused() {
    let mut names: Vec<String> = [
        "", "x y", "a=b#c", "it's", "a:b", "then", "not", "very", "Is", " x", "x ", "x\ty", "x\ny",
        "x\ry", "é", "a(b)", "a-b", "a,b", "%x", "#x", "[x]", "x_1.5", "1", ".", "dKp",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // Every ASCII character inside a name, and alone.
    for c in (0u8..128).map(char::from) {
        names.push(format!("a{c}b"));
        names.push(c.to_string());
    }
    for format in 0..FORMATS.len() {
        for s in SLOTS {
            for name in &names {
                write_and_read(format, s, name);
            }
        }
    }
}

#[test]
fn fll_refuses_names_it_cannot_hold() {
    let fll_var = |name| write_and_read(1, Slot::Input, name).unwrap();
    let fll_term = |name| write_and_read(1, Slot::InputTerm, name).unwrap();
    for ok in ["x_1.5", "dKp", "NB", "e2", "Is"] {
        assert_eq!(fll_var(ok), Ok(()), "{ok}");
        assert_eq!(fll_term(ok), Ok(()), "{ok}");
    }
    let err = fll_var("x y").unwrap_err();
    assert!(
        err.starts_with("cannot write .fll: input `x y`: the name contains a space; a .fll"),
        "{err}"
    );
    assert!(fll_var("a=b#c")
        .unwrap_err()
        .contains("the name contains `=`"));
    assert!(fll_var("then")
        .unwrap_err()
        .contains("`then` is a word of the rule syntax"));
    let err = fll_term("it's").unwrap_err();
    assert!(
        err.starts_with("cannot write .fll: input `x`, term `it's`: the name contains `'`"),
        "{err}"
    );
    let err = write_and_read(1, Slot::OutputTerm, "not")
        .unwrap()
        .unwrap_err();
    assert!(err.contains("output `u`, term `not`"), "{err}");
    assert!(write_and_read(1, Slot::Output, "").unwrap().is_err());
    // The engine name is the rest of its line: spaces and `=` are fine, `#` is not.
    assert_eq!(write_and_read(1, Slot::System, "a = b"), Some(Ok(())));
    let err = write_and_read(1, Slot::System, "a=b#c")
        .unwrap()
        .unwrap_err();
    assert!(
        err.contains("the engine name `a=b#c`: the name contains `#`"),
        "{err}"
    );
}

#[test]
fn fis_refuses_quotes_line_breaks_and_colons_in_term_names() {
    for ok in ["x y", "a=b#c", "a:b", "%x", "é", "", " x "] {
        assert_eq!(write_and_read(0, Slot::Input, ok), Some(Ok(())), "{ok:?}");
    }
    let err = write_and_read(0, Slot::Input, "it's").unwrap().unwrap_err();
    assert!(
        err.starts_with("cannot write .fis: input `it's`: the name contains `'`; a .fis name"),
        "{err}"
    );
    let err = write_and_read(0, Slot::InputTerm, "a:b")
        .unwrap()
        .unwrap_err();
    assert!(
        err.contains("input `x`, term `a:b`: the name contains `:`"),
        "{err}"
    );
    assert!(write_and_read(0, Slot::Output, "u\nv").unwrap().is_err());
    assert!(write_and_read(0, Slot::System, "it's").unwrap().is_err());
}

/// What a .fll cannot carry is listed (the description was rewritten silently).
#[test]
fn fll_lists_what_it_leaves_out() {
    let mut spec = fis::from_str(SYSTEM).unwrap().into_spec();
    assert!(fll::unwritten(&Engine::new(spec.clone()).unwrap()).is_empty());
    spec.description = "two\nlines # and a hash".into();
    let engine = Engine::new(spec).unwrap();
    let notes = fll::unwritten(&engine);
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].contains("line breaks and `#` as spaces"),
        "{notes:?}"
    );
    let text = fll::to_string(&engine).unwrap();
    assert!(
        text.contains("  description: two lines   and a hash\n"),
        "{text}"
    );
    // A lone carriage return ends a line for the reader: it must not reach the file.
    let mut spec = engine.into_spec();
    spec.description = "a\rb".into();
    let text = fll::to_string(&Engine::new(spec).unwrap()).unwrap();
    assert!(fll::from_str(&text).is_ok(), "{text}");
}
