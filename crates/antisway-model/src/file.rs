//! Robot description files (TOML): the same names as [`Robot`]'s fields, SI units, except
//! the joint limits, which are in degrees (`*_deg`) because people write them.
//!
//! Besides being finite and positive, every value must be plausible for a robot that
//! hangs from a power line (see [`Robot::validate`]): lengths at most 100 m, masses at
//! most 1e5 kg, inertias at most 1e6 kg·m², gravity at most 100 m/s², box wind area at
//! most 100 m² ([`crate::MAX_LENGTH`] …). Beyond those the model's products overflow to ∞.
//!
//! Parsing needs the `std` feature (the `toml` crate); the serde form [`RobotFile`] itself
//! is `no_std`.

use crate::{Robot, STANDARD_GRAVITY};
use serde::{Deserialize, Serialize};

/// A robot file as written. Optional fields default to the values noted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// l1 (m).
    pub box_arm_length: f64,
    /// l3 (m).
    pub rear_arm_centroid: f64,
    /// l5 (m).
    pub rear_wheel_distance: f64,
    /// l6 (m).
    pub forearm_length: f64,
    /// l7 (m).
    pub forearm_centroid_from_line: f64,
    /// r (m).
    pub line_radius: f64,
    /// m1 (kg).
    pub box_mass: f64,
    /// m2 (kg).
    pub forearm_mass: f64,
    /// m3 (kg).
    pub rear_arm_mass: f64,
    /// m4 (kg), default 0: it sits on the line and adds no torque about it.
    #[serde(default)]
    pub forearm_wheel_mass: f64,
    /// m5 (kg).
    pub rear_wheel_mass: f64,
    /// Link inertias about their own centroids (kg·m²), default 0 (point masses).
    #[serde(default)]
    pub box_inertia: f64,
    #[serde(default)]
    pub forearm_inertia: f64,
    #[serde(default)]
    pub rear_arm_inertia: f64,
    /// g (m/s²), default standard gravity 9.80665.
    #[serde(default = "standard_gravity")]
    pub gravity: f64,
    /// θ1 limits (degrees).
    pub forearm_pitch_min_deg: f64,
    pub forearm_pitch_max_deg: f64,
    /// θ5 limits (degrees).
    pub rear_pitch_min_deg: f64,
    pub rear_pitch_max_deg: f64,
    /// A (m²): the box's area facing the wind.
    pub box_wind_area: f64,
}

/// What each required field of a robot file is, for the message that says it is missing.
#[cfg(feature = "std")]
const FIELD_MEANINGS: [(&str, &str); 15] = [
    ("box_arm_length", "l1, m"),
    ("rear_arm_centroid", "l3, m"),
    ("rear_wheel_distance", "l5, m"),
    ("forearm_length", "l6, m"),
    ("forearm_centroid_from_line", "l7, m"),
    ("line_radius", "r, m"),
    ("box_mass", "m1, kg"),
    ("forearm_mass", "m2, kg"),
    ("rear_arm_mass", "m3, kg"),
    ("rear_wheel_mass", "m5, kg"),
    ("forearm_pitch_min_deg", "the lower θ1 limit, degrees"),
    ("forearm_pitch_max_deg", "the upper θ1 limit, degrees"),
    ("rear_pitch_min_deg", "the lower θ5 limit, degrees"),
    ("rear_pitch_max_deg", "the upper θ5 limit, degrees"),
    ("box_wind_area", "A, the box's area facing the wind, m²"),
];

/// Radians as the file's degrees, rounded to 1e-9° so that −60° does not come back as
/// −59.99999999999999 from the degree → radian → degree round trip (1e-9° is 2e-11 rad,
/// far below any joint encoder).
fn file_degrees(rad: f64) -> f64 {
    libm::round(rad.to_degrees() * 1e9) / 1e9
}

fn standard_gravity() -> f64 {
    STANDARD_GRAVITY
}

impl From<&Robot> for RobotFile {
    fn from(r: &Robot) -> Self {
        RobotFile {
            box_arm_length: r.box_arm_length,
            rear_arm_centroid: r.rear_arm_centroid,
            rear_wheel_distance: r.rear_wheel_distance,
            forearm_length: r.forearm_length,
            forearm_centroid_from_line: r.forearm_centroid_from_line,
            line_radius: r.line_radius,
            box_mass: r.box_mass,
            forearm_mass: r.forearm_mass,
            rear_arm_mass: r.rear_arm_mass,
            forearm_wheel_mass: r.forearm_wheel_mass,
            rear_wheel_mass: r.rear_wheel_mass,
            box_inertia: r.box_inertia,
            forearm_inertia: r.forearm_inertia,
            rear_arm_inertia: r.rear_arm_inertia,
            gravity: r.gravity,
            forearm_pitch_min_deg: file_degrees(r.forearm_pitch_min),
            forearm_pitch_max_deg: file_degrees(r.forearm_pitch_max),
            rear_pitch_min_deg: file_degrees(r.rear_pitch_min),
            rear_pitch_max_deg: file_degrees(r.rear_pitch_max),
            box_wind_area: r.box_wind_area,
        }
    }
}

impl RobotFile {
    /// The robot this file describes, validated.
    pub fn to_robot(&self) -> Result<Robot, crate::RobotError> {
        // The limits in the file's degrees first, so that a message quotes them as written.
        crate::validate::degree_limits(
            "forearm_pitch_min_deg",
            self.forearm_pitch_min_deg,
            "forearm_pitch_max_deg",
            self.forearm_pitch_max_deg,
        )?;
        crate::validate::degree_limits(
            "rear_pitch_min_deg",
            self.rear_pitch_min_deg,
            "rear_pitch_max_deg",
            self.rear_pitch_max_deg,
        )?;
        let r = Robot {
            box_arm_length: self.box_arm_length,
            rear_arm_centroid: self.rear_arm_centroid,
            rear_wheel_distance: self.rear_wheel_distance,
            forearm_length: self.forearm_length,
            forearm_centroid_from_line: self.forearm_centroid_from_line,
            line_radius: self.line_radius,
            box_mass: self.box_mass,
            forearm_mass: self.forearm_mass,
            rear_arm_mass: self.rear_arm_mass,
            forearm_wheel_mass: self.forearm_wheel_mass,
            rear_wheel_mass: self.rear_wheel_mass,
            box_inertia: self.box_inertia,
            forearm_inertia: self.forearm_inertia,
            rear_arm_inertia: self.rear_arm_inertia,
            gravity: self.gravity,
            forearm_pitch_min: self.forearm_pitch_min_deg.to_radians(),
            forearm_pitch_max: self.forearm_pitch_max_deg.to_radians(),
            rear_pitch_min: self.rear_pitch_min_deg.to_radians(),
            rear_pitch_max: self.rear_pitch_max_deg.to_radians(),
            box_wind_area: self.box_wind_area,
        };
        r.validate()?;
        Ok(r)
    }
}

/// Why a robot file could not be used.
#[cfg(feature = "std")]
#[derive(Debug, thiserror::Error)]
pub enum RobotFileError {
    /// Not valid TOML, a missing or misspelt field, or a value of the wrong type (the TOML
    /// reader's message in plain words, see [`plain_toml_message`]).
    #[error("{0}")]
    Parse(String),
    /// Parsed, but a value is out of range.
    #[error(transparent)]
    Invalid(#[from] crate::RobotError),
}

#[cfg(feature = "std")]
impl Robot {
    /// Parses and validates a robot file's text (no I/O: the caller reads the file).
    pub fn from_toml_str(text: &str) -> Result<Robot, RobotFileError> {
        let file: RobotFile = toml::from_str(text).map_err(|e| {
            let mut msg = plain_toml_message(&e.to_string());
            let missing = e
                .message()
                .strip_prefix("missing field `")
                .and_then(|rest| rest.split('`').next());
            if let Some(field) = missing {
                let what = FIELD_MEANINGS
                    .iter()
                    .find(|(f, _)| *f == field)
                    .map_or("", |(_, w)| w);
                msg.push_str(&format!(
                    "\nadd `{field} = …` ({what}); `antisway robot default` prints a complete robot file (the paper's) to start from"
                ));
            }
            RobotFileError::Parse(msg)
        })?;
        Ok(file.to_robot()?)
    }

    /// The robot as robot-file text.
    pub fn to_toml_string(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(&RobotFile::from(self))
    }
}

/// The TOML reader's message with serde's Rust vocabulary in plain words, for every file
/// format of antisway (robot, scenario, controller, sweep spec): "invalid type: string "x",
/// expected f64" becomes "expected a number, got string "x"", `u64`/`usize` become "a whole
/// number ≥ 0", an enum's "wanted string or table" says a word in quotes is wanted, a whole
/// number too large for TOML says so (not "as i128"), and a number serde wrote out in hundreds
/// of digits (1e308) is written in e-notation. The position lines the reader adds are kept,
/// quoting the file as written, but cut to [`MAX_SNIPPET_CHARS`] (a 10 MB line was echoed
/// whole); a message line is cut to [`MAX_MESSAGE_CHARS`].
#[cfg(feature = "std")]
pub fn plain_toml_message(msg: &str) -> String {
    const WHOLE: [(&str, &str); 8] = [
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected usize", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u8", "expected a whole number ≥ 0"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
    ];
    let mut out = String::with_capacity(msg.len().min(4 * MAX_MESSAGE_CHARS));
    for (i, line) in msg.lines().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        if is_snippet_line(line) {
            out.push_str(&cut(line, MAX_SNIPPET_CHARS));
            continue;
        }
        let mut l = shorten_long_numbers(line);
        // "invalid value: integer `-1`, expected u64" reads as the wrong type does.
        if let Some(rest) = l
            .strip_prefix("invalid type: ")
            .or_else(|| l.strip_prefix("invalid value: "))
        {
            if let Some((got, wanted)) = rest.rsplit_once(", expected ") {
                let wanted = format!("expected {wanted}");
                let plain = WHOLE
                    .iter()
                    .find(|(w, _)| *w == wanted)
                    .map_or(wanted.clone(), |(_, p)| p.to_string());
                let mut got = got
                    .replace("sequence", "an array")
                    .replace("map", "a table");
                if let Some(int) = got.strip_suffix(" as i128") {
                    let digits = int.rsplit('`').nth(1).unwrap_or("");
                    let fix = if plain == "expected a number" {
                        format!(": write it with a decimal point ({digits}.0) or in e-notation")
                    } else {
                        String::new()
                    };
                    got = format!("{int}, too large a whole number (TOML's are at most 9223372036854775807 in size){fix}");
                }
                l = format!("{plain}, got {got}");
            }
        }
        // A word outside an enum's choices: the choices follow in serde's message.
        if l.contains("unknown variant `") {
            l = l.replace("unknown variant `", "unknown value `");
        }
        if l.contains("wanted string or table") {
            l = l.replace(
                "wanted string or table",
                "expected a word in quotes (one of the choices this key takes, e.g. side = \"tail\")",
            );
        }
        if l == "integer number overflowed" {
            l = "integer number overflowed: TOML's whole numbers are at most 9223372036854775807 in size; write a number with a decimal point or in e-notation (1e20)".into();
        }
        if l == "duplicate key" {
            l = "duplicate key: this key is already set above in the same table; keep one".into();
        }
        out.push_str(&cut(&l, MAX_MESSAGE_CHARS));
    }
    out
}

/// Longest quoted line of the file in a TOML message (characters).
#[cfg(feature = "std")]
pub const MAX_SNIPPET_CHARS: usize = 160;

/// Longest line of a TOML message's own words (characters): room for the list of a file's
/// keys, not for a 10 MB value quoted back.
#[cfg(feature = "std")]
pub const MAX_MESSAGE_CHARS: usize = 2000;

/// A line of the reader's quote of the file: `  |`, `7 | box_mass = "x"`, `  |    ^^^`.
#[cfg(feature = "std")]
fn is_snippet_line(line: &str) -> bool {
    line.trim_start()
        .trim_start_matches(|c: char| c.is_ascii_digit())
        .trim_start()
        .starts_with('|')
}

/// `line` cut to `max` characters, saying how many more there were.
#[cfg(feature = "std")]
fn cut(line: &str, max: usize) -> String {
    match line.char_indices().nth(max) {
        None => line.to_string(),
        Some((at, _)) => {
            let more = line[at..].chars().count();
            format!("{}… ({more} more characters)", &line[..at])
        }
    }
}

/// A run of 20 or more digits (with its fraction) as a number in e-notation.
#[cfg(feature = "std")]
fn shorten_long_numbers(line: &str) -> String {
    let b = line.as_bytes();
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                i += 1;
            }
            let run = &line[start..i];
            let digits = run.bytes().filter(u8::is_ascii_digit).count();
            // A whole number serde quotes (`integer `…` as i128`) stays as written: at most
            // 39 digits, and the user's own.
            let quoted_integer = out.ends_with("integer `") || out.ends_with("integer `-");
            match run.parse::<f64>() {
                Ok(v) if digits >= 20 && !quoted_integer => {
                    out.push_str(&crate::Readable(v, None).to_string())
                }
                _ => out.push_str(run),
            }
        } else {
            let c = line[i..].chars().next().unwrap_or(' ');
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

#[cfg(all(test, feature = "std"))]
mod message_tests {
    use super::plain_toml_message;

    #[test]
    fn serde_words_become_plain_ones() {
        let m = plain_toml_message("TOML parse error at line 3, column 9\n  |\n3 | mass = \"x\"\n  |        ^^^\ninvalid type: string \"x\", expected f64");
        assert!(m.ends_with("expected a number, got string \"x\""), "{m}");
        assert!(m.starts_with("TOML parse error at line 3"), "{m}");
        let m = plain_toml_message("invalid value: integer `-1`, expected u64");
        assert_eq!(m, "expected a whole number ≥ 0, got integer `-1`");
        let m = plain_toml_message("invalid type: sequence, expected usize");
        assert_eq!(m, "expected a whole number ≥ 0, got an array");
        let big = format!("invalid type: floating point `{}`, expected u64", 1e308);
        let m = plain_toml_message(&big);
        assert_eq!(m, "expected a whole number ≥ 0, got floating point `1e308`");
        assert!(plain_toml_message("wanted string or table").contains("a word in quotes"));
        assert_eq!(
            plain_toml_message("unknown variant `tial`, expected one of `none`, `tail`, `head`"),
            "unknown value `tial`, expected one of `none`, `tail`, `head`"
        );
        // Short numbers and other messages stay as they are.
        assert_eq!(plain_toml_message("line 12: 3.25 m"), "line 12: 3.25 m");
    }
}
