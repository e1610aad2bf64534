//! `antisway calibrate`: fits the unstated plant parameters to the paper's uncontrolled
//! peaks and writes them, with the residuals, into the built-in scenario files.

use std::path::PathBuf;

use antisway_sim::calibrate::{calibrate, Report};
use antisway_sim::Scenario;
use anyhow::Context;

const FILES: [&str; 5] = [
    "paper-calm",
    "paper-tail",
    "paper-head",
    "paper-prototype-calm",
    "paper-prototype-fans",
];

#[derive(clap::Args)]
pub struct Args {
    /// Directory holding the paper-*.toml scenarios to calibrate (and rewrite).
    #[arg(long, default_value = "scenarios")]
    pub scenarios: PathBuf,
    /// Damping ratio ζ of the swing mode to set (the paper's PID gains need 0.2–0.25).
    #[arg(long, default_value_t = 0.22, allow_hyphen_values = true)]
    pub zeta: f64,
    /// Print the fit without rewriting the files.
    #[arg(long)]
    pub dry_run: bool,
    /// Also write the report as JSON here.
    #[arg(long)]
    pub report: Option<PathBuf>,
}

/// Replaces the value of `key = …` inside `[section]` of a TOML text, keeping comments
/// (the line's own trailing one too: the values are numbers, so a `#` after the `=` starts
/// a comment) and the text's line endings (CRLF stays CRLF).
fn set_value(text: &str, section: &str, key: &str, value: f64) -> anyhow::Result<String> {
    let mut out = String::with_capacity(text.len());
    let mut cur = String::new();
    let mut done = false;
    for raw in text.split_inclusive('\n') {
        let (line, ending) = match raw.strip_suffix("\r\n") {
            Some(l) => (l, "\r\n"),
            None => match raw.strip_suffix('\n') {
                Some(l) => (l, "\n"),
                None => (raw, ""),
            },
        };
        let t = line.trim();
        if t.starts_with('[') {
            // `[swing]  # a comment` names the section `swing`.
            let header = t.split('#').next().unwrap_or("").trim();
            cur = header
                .trim_matches(|c| c == '[' || c == ']')
                .trim()
                .to_string();
        }
        if cur == section && !done && t.split('=').next().map(str::trim) == Some(key) {
            let comment = line
                .split_once('=')
                .and_then(|(_, v)| v.find('#').map(|i| v[i..].trim_end()))
                .map_or(String::new(), |c| format!("  {c}"));
            let ending = if ending.is_empty() { "\n" } else { ending };
            out += &format!("{key} = {value:?}{comment}{ending}");
            done = true;
        } else {
            out += line;
            out += if ending.is_empty() { "\n" } else { ending };
        }
    }
    anyhow::ensure!(done, "no `{key}` in [{section}] to update");
    Ok(out)
}

/// `text` without its `[calibration]` section: the header and every line up to the next
/// section header, wherever the section is (the sections after it stay).
fn without_calibration(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut inside = false;
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with('[') {
            inside = t.starts_with("[calibration]") || t.starts_with("[calibration.");
        }
        if !inside {
            out.push_str(line);
        }
    }
    out
}

/// The scenario text with the fitted values set and its `[calibration]` section replaced
/// by `block`, at the end. Idempotent: the blank lines before the end are dropped, so a
/// rerun with the same fit gives the same file.
fn rewrite(text: &str, s: &Scenario, block: &str) -> anyhow::Result<String> {
    let body = without_calibration(text);
    // A CRLF file stays CRLF, the new lines included.
    let newline = if text.contains("\r\n") { "\r\n" } else { "\n" };
    let mut t = body.trim_end().to_string();
    t.push_str(newline);
    t = set_value(&t, "plan", "rear_pitch_peak", s.plan.rear_pitch_peak)?;
    t = set_value(&t, "swing", "damping", s.swing.damping)?;
    t = set_value(&t, "wind", "height_above_box", s.wind.height_above_box)?;
    t += &block.replace('\n', newline);
    Ok(t)
}

fn calibration_block(rep: &Report, name: &str, zeta: f64) -> String {
    let mut b = String::from(
        "\n[calibration]\n# Written by `antisway calibrate` (do not edit by hand; rerun it).\n",
    );
    b += &format!("command = \"antisway calibrate --zeta {zeta}\"\n");
    if let Some(r) = rep.residuals.iter().find(|r| r.scenario == name) {
        b += &format!(
            "target_peak_mm = {:?}\nachieved_peak_mm = {:.4}\nresidual_percent = {:.4}\n",
            r.target_mm, r.achieved_mm, r.residual_percent
        );
    }
    let group = if name.contains("prototype") {
        "prototype"
    } else {
        "simulation"
    };
    let fitted: Vec<String> = rep
        .fitted
        .iter()
        .filter(|f| f.scenario_group == group || f.scenario_group == "all")
        .map(|f| {
            format!(
                "\"{} = {:.6} {} ({})\"",
                f.field,
                f.value,
                f.unit,
                f.how.replace('"', "'")
            )
        })
        .collect();
    b += &format!("fitted = [\n  {},\n]\n", fitted.join(",\n  "));
    b
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // (A ζ of 1e-320 passed and was written into every scenario with its 320 digits.)
    anyhow::ensure!(
        args.zeta.is_finite() && (0.001..1.0).contains(&args.zeta),
        "--zeta {}: the swing mode's damping ratio must be within [0.001, 1) (the paper's PID needs 0.2–0.25)",
        antisway_sim::readable_number(args.zeta, None)
    );
    let mut texts = vec![];
    let mut sc = vec![];
    for f in FILES {
        let p = args.scenarios.join(format!("{f}.toml"));
        let t = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        let parsed = Scenario::from_toml_str(&t).with_context(|| format!("in {}", p.display()))?;
        // Validate each file up front so an error names it.
        parsed
            .build()
            .with_context(|| format!("in {}", p.display()))?;
        sc.push(parsed);
        texts.push((p, t));
    }
    let mut arr: [Scenario; 5] = sc
        .try_into()
        .map_err(|_| anyhow::anyhow!("five scenarios"))?;
    let rep = calibrate(&mut arr, args.zeta)?;
    println!("fitted:");
    for f in &rep.fitted {
        println!(
            "  [{}] {} = {:.6} {}  — {}",
            f.scenario_group, f.field, f.value, f.unit, f.how
        );
    }
    println!("residuals (uncontrolled peak |δ|):");
    for r in &rep.residuals {
        println!(
            "  {:22} target {:6.2} mm  achieved {:8.4} mm  residual {:+.3} %",
            r.scenario, r.target_mm, r.achieved_mm, r.residual_percent
        );
    }
    println!("notes:");
    for n in &rep.notes {
        println!("  - {n}");
    }
    if let Some(p) = &args.report {
        std::fs::write(p, serde_json::to_string_pretty(&rep)?)
            .with_context(|| format!("--report {}: writing the fit's report", p.display()))?;
    }
    if args.dry_run {
        return Ok(());
    }
    // Every file rewritten before any is written, so that one that cannot be leaves the
    // set as it was rather than half calibrated.
    let mut rewritten = Vec::with_capacity(texts.len());
    for ((path, text), s) in texts.iter().zip(arr.iter()) {
        let t = rewrite(text, s, &calibration_block(&rep, &s.name, args.zeta))
            .with_context(|| format!("rewriting {} (no file was written)", path.display()))?;
        // The rewritten file must still describe the calibrated scenario exactly.
        let back =
            Scenario::from_toml_str(&t).with_context(|| format!("rewriting {}", path.display()))?;
        // Everything but the calibration record: a rewrite that lost a section (it cut the
        // text at `[calibration]`, dropping any section after it) or a value is refused.
        let without_record = |x: &Scenario| Scenario {
            calibration: toml::Table::new(),
            ..x.clone()
        };
        anyhow::ensure!(
            without_record(&back) == without_record(s),
            "rewriting {} did not round-trip (no file was written)",
            path.display()
        );
        rewritten.push((path, t));
    }
    for (path, t) in rewritten {
        std::fs::write(path, t).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rewriting_twice_gives_the_same_file() {
        let text = include_str!("../../../../scenarios/paper-calm.toml");
        let mut s = Scenario::from_toml_str(text).unwrap();
        s.swing.damping = 12.5;
        let block = "\n[calibration]\nachieved_peak_mm = 1.0\n";
        let once = rewrite(text, &s, block).unwrap();
        let twice = rewrite(&once, &s, block).unwrap();
        assert_eq!(once, twice);
        assert!(once.contains("damping = 12.5\n"), "{once}");
        // Exactly one blank line before the section, however many the input had.
        assert!(once.contains("\"none\"\n\n[calibration]"), "{once}");
        let padded = once.replace("\n\n[calibration]", "\n\n\n\n[calibration]");
        assert_eq!(rewrite(&padded, &s, block).unwrap(), once);
    }

    /// A `[calibration]` section before other sections is replaced without them: the rewrite
    /// cut the file at the section, so `[sensor]` and everything after it were lost.
    #[test]
    fn sections_after_the_calibration_record_are_kept() {
        let text = include_str!("../../../../scenarios/paper-calm.toml");
        let at = text.find("\n[calibration]").unwrap();
        let (head, record) = text.split_at(at);
        let sensor = head
            .find("\n[sensor]")
            .expect("paper-calm has a [sensor] section");
        let moved = format!("{}{record}\n{}", &head[..sensor], &head[sensor..]);
        let s = Scenario::from_toml_str(&moved).unwrap();
        let block = "\n[calibration]\nachieved_peak_mm = 1.0\n";
        let once = rewrite(&moved, &s, block).unwrap();
        let back = Scenario::from_toml_str(&once).unwrap();
        assert_eq!(back.sensor, s.sensor);
        assert_eq!(back.servo, s.servo);
        assert_eq!(back.controller, s.controller);
        assert!(once.contains("[sensor]") && once.ends_with(block), "{once}");
        assert_eq!(once.matches("[calibration]").count(), 1, "{once}");
        assert_eq!(rewrite(&once, &s, block).unwrap(), once);
    }

    /// The rewritten line keeps its comment, and a CRLF file stays CRLF (both were lost).
    #[test]
    fn a_rewritten_line_keeps_its_comment_and_line_ending() {
        let text = "[swing]\r\ndamping = 1.0   # N·m·s/rad, fitted\r\nother = 2\r\n";
        let t = set_value(text, "swing", "damping", 2.5).unwrap();
        assert_eq!(
            t,
            "[swing]\r\ndamping = 2.5  # N·m·s/rad, fitted\r\nother = 2\r\n"
        );
        let t = set_value("[swing]\ndamping = 1.0\n", "swing", "damping", 2.5).unwrap();
        assert_eq!(t, "[swing]\ndamping = 2.5\n");
        // A whole scenario in CRLF: every line of the rewrite ends in CRLF, twice over.
        let crlf = include_str!("../../../../scenarios/paper-calm.toml").replace('\n', "\r\n");
        let s = Scenario::from_toml_str(&crlf).unwrap();
        let once = rewrite(&crlf, &s, "\n[calibration]\nachieved_peak_mm = 1.0\n").unwrap();
        assert!(!once.replace("\r\n", "").contains('\n'), "{once:?}");
        let twice = rewrite(&once, &s, "\n[calibration]\nachieved_peak_mm = 1.0\n").unwrap();
        assert_eq!(once, twice);
    }

    /// A section header may carry a comment; a missing key is named.
    #[test]
    fn a_commented_section_header_is_still_its_section() {
        let text = "[swing]  # the swing mode\ndamping = 1.0\n";
        let t = set_value(text, "swing", "damping", 2.5).unwrap();
        assert!(t.contains("damping = 2.5\n"), "{t}");
        let e = set_value(text, "wind", "height_above_box", 0.1).unwrap_err();
        assert_eq!(e.to_string(), "no `height_above_box` in [wind] to update");
    }
}
