#![no_main]
//! Any text: the fll parser returns an engine or an error with a line inside the text, and a
//! parsed engine evaluates without NaN.
use antisway_fuzzy::{fll, FileError};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match fll::from_str(text) {
        Ok(engine) => {
            let x: Vec<f64> = engine.inputs().iter().map(|v| v.minimum).collect();
            if let Ok((out, _)) = engine.eval(&x) {
                assert!(out.iter().all(|v| v.is_finite()));
            }
        }
        Err(FileError::Syntax { line, .. }) => assert!(line >= 1 && line <= text.lines().count().max(1)),
        Err(_) => {}
    }
});
