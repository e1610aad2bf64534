//! Docs that quote the code's numbers: a test computes a number with the library, formats it
//! at the precision the doc prints, and checks that the doc says it. When the code's result
//! moves, the test names the doc, the quote it expected and what the doc says there instead,
//! so the doc is updated with the new number rather than left stale.

use std::path::{Path, PathBuf};

/// The workspace's root (this crate is `crates/antisway-testkit`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("the testkit crate sits two levels below the workspace root")
        .to_path_buf()
}

/// One doc, its text with every run of whitespace made one space (lines wrap anywhere), and
/// the quotes it was found not to hold.
///
/// A `Doc` dropped without [`Doc::finish`] still fails on a missing quote, so a test that
/// forgets to finish cannot pass on a stale doc.
pub struct Doc {
    path: String,
    text: String,
    checked: usize,
    missing: Vec<String>,
    finished: bool,
}

impl Doc {
    /// The doc at `path`, relative to the workspace root (`"README.md"`, `"docs/model.md"`).
    pub fn open(path: &str) -> Doc {
        let full = workspace_root().join(path);
        let raw = std::fs::read_to_string(&full)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", full.display()));
        Doc {
            path: path.to_string(),
            text: squeeze(&raw),
            checked: 0,
            missing: Vec::new(),
            finished: false,
        }
    }

    /// Checks that the doc says `quote` (whitespace squeezed as in the doc); a missing quote is
    /// recorded, with what the doc says after the longest start of it that it does hold.
    pub fn says(&mut self, quote: &str) -> &mut Self {
        self.checked += 1;
        let q = squeeze(quote);
        if !self.text.contains(&q) {
            self.missing.push(self.miss(&q));
        }
        self
    }

    /// How many quotes were checked, found or not.
    pub fn checked(&self) -> usize {
        self.checked
    }

    /// Panics listing every quote the doc did not hold; if it held them all, says how many
    /// on stderr (seen with `-- --nocapture`).
    pub fn finish(mut self) {
        self.finished = true;
        self.report();
    }

    fn report(&self) {
        if self.missing.is_empty() {
            let plural = if self.checked == 1 { "" } else { "s" };
            eprintln!(
                "{}: {} quote{plural} checked, all found",
                self.path, self.checked
            );
        }
        assert!(
            self.missing.is_empty(),
            "{} of {} quotes are not in {} (update the doc with the code's numbers):\n{}",
            self.missing.len(),
            self.checked,
            self.path,
            self.missing.join("\n")
        );
    }

    fn miss(&self, q: &str) -> String {
        // The longest start of the quote the doc holds, cut at a character boundary.
        let mut best = None;
        for (i, _) in q.char_indices().skip(1) {
            match self.text.find(&q[..i]) {
                Some(at) => best = Some((i, at)),
                None => break,
            }
        }
        match best {
            Some((n, at)) if n >= 8 => {
                let rest = &self.text[at + n..];
                let shown: String = rest.chars().take(q[n..].chars().count() + 20).collect();
                format!("- expected \"{q}\"\n  the doc has \"{}{shown}\"", &q[..n])
            }
            _ => format!("- expected \"{q}\" (no start of it found)"),
        }
    }
}

impl Drop for Doc {
    fn drop(&mut self) {
        // Not a second panic while a test is already failing.
        if !self.finished && !std::thread::panicking() {
            self.report();
        }
    }
}

// How the docs print numbers, shared by every docs-quote test.

/// A whole number with its thousands set apart by a space, as the docs write counts: 1 681,
/// 100 000.
pub fn grouped(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, d) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(d);
    }
    out
}

/// `text` with every hyphen-minus made the typographic minus the docs' prose uses (−0.71);
/// one right after an `e` is an exponent's sign as Rust writes it (1.2e-6) and is kept.
pub fn with_minus_signs(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut previous = ' ';
    for c in text.chars() {
        out.push(if c == '-' && previous != 'e' {
            '−'
        } else {
            c
        });
        previous = c;
    }
    out
}

/// An exponent in superscript digits: −26 → ⁻²⁶.
pub fn superscript(exponent: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    exponent
        .to_string()
        .chars()
        .map(|c| c.to_digit(10).map_or('⁻', |d| DIGITS[d as usize]))
        .collect()
}

/// A power of ten as the docs write it: 10⁸ (panics if `x` is not one).
pub fn power_of_ten(x: f64) -> String {
    let e = x.log10().round() as i32;
    assert_eq!(10f64.powi(e), x, "{x} is not a power of ten");
    format!("10{}", superscript(e as i64))
}

fn squeeze(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc(text: &str) -> Doc {
        Doc {
            path: "test.md".into(),
            text: squeeze(text),
            checked: 0,
            missing: Vec::new(),
            finished: false,
        }
    }

    #[test]
    fn a_quote_wrapped_across_lines_is_found() {
        let mut d = doc("The peak is 49.31\n  mm without wind.");
        d.says("peak is 49.31 mm without");
        assert_eq!(d.checked(), 1);
        d.finish();
    }

    #[test]
    fn a_stale_number_is_shown_beside_the_expected_one() {
        let mut d = doc("The peak is 49.30 mm without wind.");
        d.says("The peak is 49.31 mm");
        let msg = d.missing[0].clone();
        assert!(msg.contains("expected \"The peak is 49.31 mm\""), "{msg}");
        assert!(msg.contains("the doc has \"The peak is 49.30 mm"), "{msg}");
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| d.finish()));
        assert!(r.is_err());
    }

    #[test]
    fn numbers_are_printed_as_the_docs_write_them() {
        assert_eq!(grouped(257), "257");
        assert_eq!(grouped(1681), "1 681");
        assert_eq!(grouped(490_670), "490 670");
        assert_eq!(grouped(1_000_000), "1 000 000");
        assert_eq!(with_minus_signs("-0.71 / -3.09e-18"), "−0.71 / −3.09e-18");
        assert_eq!(superscript(-26), "⁻²⁶");
        assert_eq!(power_of_ten(1e8), "10⁸");
        assert_eq!(power_of_ten(1e-6), "10⁻⁶");
        let r = std::panic::catch_unwind(|| power_of_ten(2e8));
        assert!(r.is_err());
    }

    #[test]
    fn a_doc_dropped_unfinished_still_fails_on_a_missing_quote() {
        let r = std::panic::catch_unwind(|| {
            let mut d = doc("The peak is 49.30 mm.");
            d.says("49.31 mm");
        });
        assert!(r.is_err());
        let mut d = doc("The peak is 49.31 mm.");
        d.says("49.31 mm");
    }

    #[test]
    fn the_root_holds_the_workspace_manifest() {
        assert!(workspace_root().join("Cargo.toml").is_file());
        assert!(workspace_root().join("README.md").is_file());
    }
}
