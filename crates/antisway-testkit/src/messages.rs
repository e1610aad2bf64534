//! What a refusal's message must be: named, readable, and free of NaN the file does not hold.

use crate::values::Number;

/// Digits in a row beyond which a number in a message is unreadable (f64's 17 significant
/// digits, with room for a plain integer part; 1e300 written out is 301).
pub const MAX_DIGITS: usize = 24;

/// Whether a line of a message is the TOML reader's quote of the file's own text (`3 | samples
/// = …` and the `^^^` under it): its digits are the file's as its author wrote them (a case
/// writes 1e300 out in 301 digits), not the message's.
fn quotes_the_file(line: &str) -> bool {
    let t = line
        .trim_start()
        .trim_start_matches(|c: char| c.is_ascii_digit());
    t.trim_start().starts_with('|')
}

/// The longest run of digits in `message`, the TOML reader's quotes of the file left out.
pub fn longest_digits(message: &str) -> usize {
    message
        .lines()
        .filter(|l| !quotes_the_file(l))
        .flat_map(|l| l.split(|c: char| !c.is_ascii_digit()))
        .map(str::len)
        .max()
        .unwrap_or(0)
}

/// What is wrong with `message`, a refusal of a file whose field was set to `value`, if
/// anything: it must contain one of `names` (the field's dotted path, its last key), show no
/// number of more than [`MAX_DIGITS`] digits, and no NaN unless `value` is one (a NaN the
/// user did not give is arithmetic gone wrong before the check).
pub fn refusal_fault(message: &str, names: [&str; 2], value: Number) -> Option<String> {
    if !names.iter().any(|n| message.contains(n)) {
        return Some(format!("without naming `{}`", names[0]));
    }
    let digits = longest_digits(message);
    if digits > MAX_DIGITS {
        return Some(format!(
            "with a number of {digits} digits (unreadable; use e-notation)"
        ));
    }
    let nan_given = matches!(value, Number::Float(v) if v.is_nan());
    if !nan_given && message.contains("NaN") {
        return Some("with a NaN the file does not hold".into());
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_must_name_the_field_readably() {
        let v = Number::Float(1e300);
        let ok = "`wind.force`: must be at most 1e6 N, got 1e300";
        assert_eq!(refusal_fault(ok, ["wind.force", "force"], v), None);
        assert!(refusal_fault(ok, ["wind.area", "area"], v).is_some());
        let long = format!("`wind.force`: got {}", "1".repeat(301));
        assert!(refusal_fault(&long, ["wind.force", "force"], v).is_some());
        // The TOML reader quoting the file's own line is the user's text, not the message's.
        let quoted = format!(
            "`samples`: expected an integer\n3 | samples = {}\n  | ^^^",
            "9".repeat(301)
        );
        assert_eq!(refusal_fault(&quoted, ["samples", "samples"], v), None);
        let nan = "`wind.force`: got NaN";
        assert!(refusal_fault(nan, ["wind.force", "force"], v).is_some());
        assert_eq!(
            refusal_fault(nan, ["wind.force", "force"], Number::Float(f64::NAN)),
            None
        );
    }
}
