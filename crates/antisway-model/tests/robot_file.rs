//! Robot files: robots/paper.toml is Table 1, and every bad field is named.
use antisway_model::{Loads, Robot, RobotError, RobotFileError};

const PAPER: &str = include_str!("../../../robots/paper.toml");

#[test]
fn paper_file_equals_the_built_in_robot() {
    let r = Robot::from_toml_str(PAPER).unwrap();
    assert_eq!(r, Robot::paper());
    // Table 1, field by field.
    let table1 = [
        r.box_arm_length,
        r.rear_arm_centroid,
        r.rear_wheel_distance,
        r.forearm_length,
        r.forearm_centroid_from_line,
        r.line_radius,
        r.box_mass,
        r.forearm_mass,
        r.rear_arm_mass,
        r.rear_wheel_mass,
    ];
    assert_eq!(
        table1,
        [0.17, 0.33, 0.68, 0.61, 0.29, 0.01, 11.5, 12.3, 12.2, 2.5]
    );
    assert!(Robot::paper().validate().is_ok());
}

#[test]
fn a_robot_round_trips_through_its_file_text() {
    let mut r = Robot::paper();
    r.box_inertia = 0.21;
    r.forearm_wheel_mass = 0.7;
    let text = r.to_toml_string().unwrap();
    let back = Robot::from_toml_str(&text).unwrap();
    // Degrees ↔ radians may move the last bit of the limits.
    assert!((back.forearm_pitch_max - r.forearm_pitch_max).abs() < 1e-15);
    assert_eq!(back.box_inertia, 0.21);
    assert_eq!(back.forearm_wheel_mass, 0.7);
}

fn with(key: &str, value: &str) -> String {
    PAPER
        .lines()
        .map(|l| {
            if l.split('=').next().map(str::trim) == Some(key) {
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn invalid_field(text: &str) -> &'static str {
    match Robot::from_toml_str(text) {
        Err(RobotFileError::Invalid(RobotError::OutOfRange { field, .. })) => field,
        Err(RobotFileError::Invalid(RobotError::Order { field, .. })) => field,
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn every_bad_value_names_its_field() {
    for (key, value) in [
        ("box_mass", "-1.0"),
        ("forearm_mass", "0.0"),
        ("rear_arm_mass", "nan"),
        ("rear_wheel_mass", "inf"),
        ("forearm_wheel_mass", "-0.1"),
        ("box_arm_length", "0.0"),
        ("rear_arm_centroid", "-0.3"),
        ("rear_wheel_distance", "nan"),
        ("forearm_length", "-0.61"),
        ("line_radius", "0.0"),
        ("box_inertia", "-1.0"),
        ("forearm_inertia", "nan"),
        ("rear_arm_inertia", "-2.0"),
        ("gravity", "0.0"),
        ("box_wind_area", "-0.1"),
        ("forearm_pitch_min_deg", "-180.0"),
        ("rear_pitch_max_deg", "200.0"),
    ] {
        assert_eq!(invalid_field(&with(key, value)), key, "{key} = {value}");
    }
    // Ordered limits; a centroid beyond its link (l2 = l6 − l7 < 0).
    assert_eq!(
        invalid_field(&with("forearm_pitch_max_deg", "-70.0")),
        "forearm_pitch_max_deg"
    );
    assert_eq!(
        invalid_field(&with("forearm_centroid_from_line", "0.7")),
        "forearm_centroid_from_line"
    );
    let msg = Robot::from_toml_str(&with("box_mass", "-1.0"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("box_mass") && msg.contains("a positive mass within [1e-6, 100000] kg"),
        "{msg}"
    );
}

#[test]
fn absurd_but_finite_values_are_refused_naming_the_field_and_range() {
    // Each was "valid" before and printed inf (l8 = ∞ for box_arm_length = 1e300).
    for (key, value, range) in [
        ("box_arm_length", "1e300", "[1e-6, 100] m"),
        ("forearm_length", "101.0", "[1e-6, 100] m"),
        ("box_mass", "2e5", "[1e-6, 100000] kg"),
        ("rear_wheel_mass", "1e300", "[1e-6, 100000] kg"),
        ("box_inertia", "1e7", "[1e-12, 1000000] kg·m²"),
        ("gravity", "1e300", "[0.001, 100] m/s²"),
        ("box_wind_area", "1000.0", "[1e-6, 100] m²"),
        // Tiny positive values: 1/(m1·g) was infinite in a "valid" robot.
        ("box_mass", "1e-320", "[1e-6, 100000] kg"),
        ("gravity", "1e-320", "[0.001, 100] m/s²"),
        ("line_radius", "1e-9", "[1e-6, 100] m"),
        // The fields that may be 0 take 0 or a value above their floor, not 1e-320.
        (
            "forearm_wheel_mass",
            "1e-320",
            "0 or a mass within [1e-6, 100000] kg",
        ),
        (
            "rear_arm_inertia",
            "1e-320",
            "0 or a moment of inertia within [1e-12",
        ),
        (
            "box_wind_area",
            "1e-320",
            "0 or an area within [1e-6, 100] m²",
        ),
        ("box_inertia", "-1e-320", "0 or a moment of inertia"),
    ] {
        let msg = Robot::from_toml_str(&with(key, value))
            .unwrap_err()
            .to_string();
        assert!(msg.contains(key) && msg.contains(range), "{key}: {msg}");
        assert!(msg.len() < 200, "no 300-digit numbers: {msg}");
    }
    // The ceilings themselves are allowed (the paper robot's values are far below).
    let at_max = with("box_inertia", "1000000.0");
    assert!(Robot::from_toml_str(&at_max).is_ok());
    // So are the floors of the fields that may be 0, and 0 itself.
    for (key, value) in [
        ("forearm_wheel_mass", "1e-6"),
        ("box_inertia", "1e-12"),
        ("box_wind_area", "1e-6"),
        ("box_wind_area", "0.0"),
    ] {
        assert!(
            Robot::from_toml_str(&with(key, value)).is_ok(),
            "{key} = {value}"
        );
    }
}

#[test]
fn written_joint_limits_are_round_degrees() {
    // −60° → rad → deg gives −59.99999999999999 without the writer's rounding.
    let text = Robot::paper().to_toml_string().unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("forearm_pitch_min_deg"))
        .unwrap();
    assert_eq!(line.trim(), "forearm_pitch_min_deg = -60.0", "{text}");
    assert_eq!(Robot::from_toml_str(&text).unwrap(), Robot::paper());
}

#[test]
fn missing_unknown_and_mistyped_fields_are_parse_errors_naming_them() {
    let missing: String = PAPER
        .lines()
        .filter(|l| !l.starts_with("box_mass"))
        .collect::<Vec<_>>()
        .join("\n");
    let msg = Robot::from_toml_str(&missing).unwrap_err().to_string();
    assert!(msg.contains("box_mass"), "{msg}");
    let unknown = format!("{PAPER}\nbox_mas = 3.0\n");
    let msg = Robot::from_toml_str(&unknown).unwrap_err().to_string();
    assert!(msg.contains("box_mas"), "{msg}");
    let msg = Robot::from_toml_str(&with("line_radius", "\"thin\""))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("line_radius") || msg.contains("thin"), "{msg}");
}

#[test]
fn a_robot_that_cannot_hang_is_rejected() {
    // A long, heavy rear arm standing up above the line outweighs everything below it.
    let text = with("rear_wheel_mass", "20.0")
        .replace("rear_wheel_distance = 0.68", "rear_wheel_distance = 2.0");
    assert!(matches!(
        Robot::from_toml_str(&text),
        Err(RobotFileError::Invalid(RobotError::DoesNotHang { .. }))
    ));
}

#[test]
fn optional_fields_take_their_defaults() {
    let trimmed: String = PAPER
        .lines()
        .filter(|l| {
            !(l.starts_with("forearm_wheel_mass")
                || l.ends_with("_inertia = 0.0")
                || l.starts_with("gravity"))
        })
        .collect::<Vec<_>>()
        .join("\n");
    let r = Robot::from_toml_str(&trimmed).unwrap();
    assert_eq!(r.forearm_wheel_mass, 0.0);
    assert_eq!(r.gravity, antisway_model::STANDARD_GRAVITY);
}

/// The rear arm runs from A to its wheel G, so its centroid lies within l5 (as the forearm's
/// within l6).
#[test]
fn a_rear_arm_centroid_beyond_its_wheel_is_rejected() {
    let text = with("rear_arm_centroid", "0.9");
    let msg = Robot::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        msg.contains("rear_arm_centroid = 0.9 must be at most rear_wheel_distance = 0.68"),
        "{msg}"
    );
}

/// A 10 MB line is not echoed whole (the message was 10 MB long), whether it is an unknown
/// key's or a known key's value; the message still names the key and the line.
#[test]
fn a_huge_line_is_cut_in_the_message() {
    let pad = "y".repeat(10_000_000);
    for text in [
        format!("{PAPER}\npad = \"{pad}\"\n"),
        with("box_mass", &format!("\"{pad}\"")),
    ] {
        let msg = Robot::from_toml_str(&text).unwrap_err().to_string();
        assert!(msg.len() < 5000, "{} bytes", msg.len());
        assert!(msg.contains("more characters"), "{msg}");
        assert!(msg.contains("pad") || msg.contains("box_mass"), "{msg}");
    }
}

/// A whole number too large even for the TOML reader says what to write instead.
#[test]
fn an_overflowing_whole_number_says_what_to_write() {
    let msg = Robot::from_toml_str(&with("box_mass", &format!("1{}", "0".repeat(308))))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("overflowed") && msg.contains("decimal point"),
        "{msg}"
    );
    assert!(msg.len() < 1000, "{msg}");
}

/// A whole number too large for TOML is quoted as written (it came back as `1e20`, under a
/// caret 20 wide) and explained without Rust's `i128`.
#[test]
fn a_too_large_whole_number_is_quoted_and_explained() {
    let msg = Robot::from_toml_str(&with("box_mass", "99999999999999999999"))
        .unwrap_err()
        .to_string();
    assert!(msg.contains("box_mass = 99999999999999999999"), "{msg}");
    assert!(
        msg.contains("got integer `99999999999999999999`, too large"),
        "{msg}"
    );
    assert!(
        msg.contains("decimal point (99999999999999999999.0)") && !msg.contains("i128"),
        "{msg}"
    );
}

#[test]
fn duplicate_and_missing_keys_say_what_to_do() {
    let msg = Robot::from_toml_str(&format!("{PAPER}\nbox_mass = 3.0\n"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("already set above") && msg.contains("keep one"),
        "{msg}"
    );
    let missing: String = PAPER
        .lines()
        .filter(|l| !l.starts_with("rear_pitch_max_deg"))
        .collect::<Vec<_>>()
        .join("\n");
    let msg = Robot::from_toml_str(&missing).unwrap_err().to_string();
    assert!(
        msg.contains("add `rear_pitch_max_deg = …` (the upper θ5 limit, degrees)")
            && msg.contains("antisway robot default"),
        "{msg}"
    );
    let msg = Robot::from_toml_str("").unwrap_err().to_string();
    assert!(msg.contains("add `box_arm_length = …` (l1, m)"), "{msg}");
}

/// Joint limits are quoted as written in degrees, not after a degree → radian → degree trip
/// (1.7976931348623157e308 came back as …55e308, 179.99999999999 as 180.000000, and
/// 60.0000000001 against 60 as "60.000000 must be greater than 60.000000").
#[test]
fn joint_limit_messages_quote_the_degrees_as_written() {
    let msg = Robot::from_toml_str(&with("forearm_pitch_min_deg", "1.7976931348623157e308"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("forearm_pitch_min_deg = 1.7976931348623157e308 is not allowed"),
        "{msg}"
    );
    let msg = Robot::from_toml_str(&with("forearm_pitch_min_deg", "179.99999999999"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("forearm_pitch_max_deg = 60 must be greater than forearm_pitch_min_deg = 179.99999999999"),
        "{msg}"
    );
    let msg = Robot::from_toml_str(&with("rear_pitch_min_deg", "60.0000000001"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains(
            "rear_pitch_max_deg = 60 must be greater than rear_pitch_min_deg = 60.0000000001"
        ),
        "{msg}"
    );
    let msg = Robot::from_toml_str(&with("forearm_pitch_max_deg", "-70"))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains(
            "forearm_pitch_max_deg = -70 must be greater than forearm_pitch_min_deg = -60"
        ),
        "{msg}"
    );
}

/// A limit below the file's 1e-9° resolution is refused (1e-320° was valid, then shown as
/// 0.000° beside a refused 0°, and written back out as 0); 0 and 1e-9° are fine.
#[test]
fn a_joint_limit_below_the_file_resolution_is_refused() {
    for (key, value) in [
        ("forearm_pitch_min_deg", "1e-320"),
        ("forearm_pitch_max_deg", "-1e-10"),
        ("rear_pitch_min_deg", "5e-324"),
        ("rear_pitch_max_deg", "1e-10"),
    ] {
        let msg = Robot::from_toml_str(&with(key, value))
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with(key) && msg.contains("at least 1e-9°"),
            "{msg}"
        );
    }
    assert!(Robot::from_toml_str(&with("rear_pitch_max_deg", "0")).is_ok());
    assert!(Robot::from_toml_str(&with("rear_pitch_max_deg", "1e-9")).is_ok());
    // The same rule for a robot built in code (limits in radians).
    let mut r = Robot::paper();
    r.forearm_pitch_min = 1e-320;
    let msg = r.validate().unwrap_err().to_string();
    assert!(
        msg.starts_with("forearm_pitch_min_deg") && msg.contains("1e-9°"),
        "{msg}"
    );
    r.forearm_pitch_min = 70f64.to_radians();
    let msg = r.validate().unwrap_err().to_string();
    assert!(
        msg.contains("forearm_pitch_max_deg = 60 must be greater than forearm_pitch_min_deg = 70"),
        "{msg}"
    );
}

/// The joint limits in a statics message are shown as set, not rounded to 0.000°: a pitch
/// of 0° refused against "[0.000°, 60.000°]" read as a contradiction.
#[test]
fn statics_shows_the_joint_limits_as_set() {
    let mut r = Robot::paper();
    r.forearm_pitch_min = 1e-5f64.to_radians();
    let msg = r
        .static_equilibrium(0.0, 0.0, Loads::NONE)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("[1e-5°, 60°]"), "{msg}");
}
