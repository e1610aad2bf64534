//! Checks that a robot description makes physical and geometric sense before any model
//! function uses it: every error names the field (as spelled in the robot file) and the
//! allowed range.

use crate::Robot;
use core::f64::consts::PI;

/// A number as people read it: huge or tiny magnitudes in e-notation (1e300, not 300 digits).
struct Shown(f64);

impl core::fmt::Display for Shown {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let a = libm::fabs(self.0);
        if a.is_finite() && (a >= 1e9 || (a > 0.0 && a < 1e-6)) {
            write!(f, "{:e}", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// What is wrong with a robot description.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// A field is NaN, infinite, or outside its allowed range.
    #[error("{field} = {} is not allowed: it must be {allowed}", Shown(*.value))]
    OutOfRange {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// Two fields are in the wrong order (a limit pair, or a centroid beyond its link).
    #[error("{field} = {} must be {relation} {other_field} = {}", Shown(*.value), Shown(*.other_value))]
    Order {
        field: &'static str,
        value: f64,
        relation: &'static str,
        other_field: &'static str,
        other_value: f64,
    },
    /// The robot would not hang below the line at the symmetric pose (θ1 = θ5 = 0): its
    /// centre of mass lies at or above the line, so the rest pose is not a hanging one.
    #[error("the centre of mass at the symmetric pose is {height:.4} m above the line: the rear arm (rear_arm_mass, rear_arm_centroid, rear_wheel_mass, rear_wheel_distance) outweighs the box and forearm; the robot cannot hang from the line")]
    DoesNotHang { height: f64 },
}

/// Plausibility ceilings: far beyond any line robot, yet small enough that the model's
/// sums and products stay finite (a 1e300 m arm would make l8 infinite).
pub const MAX_LENGTH: f64 = 100.0;
/// Largest mass of one link (kg).
pub const MAX_MASS: f64 = 1e5;
/// Largest moment of inertia of one link (kg·m²).
pub const MAX_INERTIA: f64 = 1e6;
/// Largest gravity (m/s²): ten times the Earth's.
pub const MAX_GRAVITY: f64 = 100.0;
/// Largest wind area of the box (m²).
pub const MAX_AREA: f64 = 100.0;
/// Plausibility floors of the values that must be positive: below them no line robot is
/// described (a unit slip, more likely), and the model's quotients overflow (a box_mass of
/// 1e-320 kg made 1/(m1·g) infinite in a "valid" robot).
pub const MIN_LENGTH: f64 = 1e-6;
/// Smallest mass of one link (kg): a milligram.
pub const MIN_MASS: f64 = 1e-6;
/// Smallest gravity (m/s²).
pub const MIN_GRAVITY: f64 = 1e-3;
/// Smallest non-zero moment of inertia of one link (kg·m²): a milligram a millimetre from
/// its axis. The fields that may be 0 take 0 or at least their floor: 1e-320 was a "valid"
/// inertia, a value no file means and subnormal in every product it enters.
pub const MIN_INERTIA: f64 = 1e-12;
/// Smallest non-zero wind area of the box (m²): a square millimetre.
pub const MIN_AREA: f64 = 1e-6;

/// `value` finite, at least `min` (> 0) or, when `zero_allowed`, exactly 0, and at most
/// `max`.
fn within(
    field: &'static str,
    value: f64,
    zero_allowed: bool,
    min: f64,
    max: f64,
    allowed: &'static str,
) -> Result<(), RobotError> {
    let low_ok = value >= min || (zero_allowed && value == 0.0);
    if value.is_finite() && low_ok && value <= max {
        Ok(())
    } else {
        Err(RobotError::OutOfRange {
            field,
            value,
            allowed,
        })
    }
}

/// Smallest non-zero joint limit (degrees): the robot file's resolution (a file's limits are
/// written rounded to it). 1e-320° was a "valid" limit that `statics` then showed as
/// "0.000° is outside the joint limits [0.000°, 60.000°]", and that a robot written back out
/// turned into 0.
pub const MIN_LIMIT_DEG: f64 = 1e-9;

const LIMIT_ALLOWED: &str =
    "a finite angle strictly between -180° and 180° (the file gives degrees)";
const LIMIT_TINY: &str =
    "0 or an angle of at least 1e-9° in size, the robot file's resolution (write 0 for a limit at the symmetric pose)";

/// Radians as degrees for a message: rounded to 1e-9° (−60° comes back from radians as
/// −59.99999999999999°), as they are when written to a robot file.
pub(crate) fn shown_degrees(rad: f64) -> f64 {
    let d = rad.to_degrees();
    if d.is_finite() && libm::fabs(d) < 1e6 {
        libm::round(d * 1e9) / 1e9
    } else {
        d
    }
}

/// A joint-limit pair in (−180°, 180°) with min < max. The open interval keeps l8 > 0 for
/// the forearm (Eq. 6 is then defined for every reachable θ1) and the angles unambiguous.
fn limits(
    min_field: &'static str,
    min: f64,
    max_field: &'static str,
    max: f64,
) -> Result<(), RobotError> {
    limit_pair(
        (min_field, min, shown_degrees(min)),
        (max_field, max, shown_degrees(max)),
    )
}

/// [`limits`] on a robot file's degrees, so that the messages quote them as written (not
/// 1.7976931348623155e308 for 1.7976931348623157e308, nor "60.000000 must be greater than
/// 60.000000" for 60.0000000001 against 60).
#[cfg(feature = "serde")]
pub(crate) fn degree_limits(
    min_field: &'static str,
    min: f64,
    max_field: &'static str,
    max: f64,
) -> Result<(), RobotError> {
    limit_pair(
        (min_field, min.to_radians(), min),
        (max_field, max.to_radians(), max),
    )
}

/// The checks of [`limits`] on (field, radians, degrees as the message shows them): judged
/// in radians (the model's), quoted in the degrees given. (`to_radians` is monotone, so
/// radians in order mean degrees in order.)
fn limit_pair(
    (min_field, min, min_shown): (&'static str, f64, f64),
    (max_field, max, max_shown): (&'static str, f64, f64),
) -> Result<(), RobotError> {
    for (field, value, shown) in [(min_field, min, min_shown), (max_field, max, max_shown)] {
        let allowed = if !(value.is_finite() && value > -PI && value < PI) {
            LIMIT_ALLOWED
        } else if (value != 0.0 && libm::fabs(value) < MIN_LIMIT_DEG.to_radians())
            || (shown != 0.0 && libm::fabs(shown) < MIN_LIMIT_DEG)
        {
            // (In both units: 5e-324° is 0 rad.)
            LIMIT_TINY
        } else {
            continue;
        };
        return Err(RobotError::OutOfRange {
            field,
            value: shown,
            allowed,
        });
    }
    if min < max {
        Ok(())
    } else {
        Err(RobotError::Order {
            field: max_field,
            value: max_shown,
            relation: "greater than",
            other_field: min_field,
            other_value: min_shown,
        })
    }
}

impl Robot {
    /// Checks every field. Angles in the errors are in degrees, as in the robot file.
    pub fn validate(&self) -> Result<(), RobotError> {
        const LEN: &str = "a positive length within [1e-6, 100] m";
        const MASS: &str = "a positive mass within [1e-6, 100000] kg";
        let length = |f, v| within(f, v, false, MIN_LENGTH, MAX_LENGTH, LEN);
        let mass = |f, v| within(f, v, false, MIN_MASS, MAX_MASS, MASS);
        length("box_arm_length", self.box_arm_length)?;
        length("rear_arm_centroid", self.rear_arm_centroid)?;
        length("rear_wheel_distance", self.rear_wheel_distance)?;
        length("forearm_length", self.forearm_length)?;
        length(
            "forearm_centroid_from_line",
            self.forearm_centroid_from_line,
        )?;
        if self.forearm_centroid_from_line > self.forearm_length {
            // l2 = l6 − l7 must not be negative: the centroid lies on the forearm.
            return Err(RobotError::Order {
                field: "forearm_centroid_from_line",
                value: self.forearm_centroid_from_line,
                relation: "at most",
                other_field: "forearm_length",
                other_value: self.forearm_length,
            });
        }
        if self.rear_arm_centroid > self.rear_wheel_distance {
            // The rear arm runs from A to its wheel G: its centroid D lies on it (l3 ≤ l5).
            return Err(RobotError::Order {
                field: "rear_arm_centroid",
                value: self.rear_arm_centroid,
                relation: "at most",
                other_field: "rear_wheel_distance",
                other_value: self.rear_wheel_distance,
            });
        }
        length("line_radius", self.line_radius)?;
        mass("box_mass", self.box_mass)?;
        mass("forearm_mass", self.forearm_mass)?;
        mass("rear_arm_mass", self.rear_arm_mass)?;
        mass("rear_wheel_mass", self.rear_wheel_mass)?;
        within(
            "forearm_wheel_mass",
            self.forearm_wheel_mass,
            true,
            MIN_MASS,
            MAX_MASS,
            "0 or a mass within [1e-6, 100000] kg",
        )?;
        const INERTIA: &str = "0 or a moment of inertia within [1e-12, 1000000] kg·m²";
        let inertia = |f, v| within(f, v, true, MIN_INERTIA, MAX_INERTIA, INERTIA);
        inertia("box_inertia", self.box_inertia)?;
        inertia("forearm_inertia", self.forearm_inertia)?;
        inertia("rear_arm_inertia", self.rear_arm_inertia)?;
        within(
            "gravity",
            self.gravity,
            false,
            MIN_GRAVITY,
            MAX_GRAVITY,
            "a positive acceleration within [0.001, 100] m/s²",
        )?;
        within(
            "box_wind_area",
            self.box_wind_area,
            true,
            MIN_AREA,
            MAX_AREA,
            "0 or an area within [1e-6, 100] m²",
        )?;
        limits(
            "forearm_pitch_min_deg",
            self.forearm_pitch_min,
            "forearm_pitch_max_deg",
            self.forearm_pitch_max,
        )?;
        limits(
            "rear_pitch_min_deg",
            self.rear_pitch_min,
            "rear_pitch_max_deg",
            self.rear_pitch_max,
        )?;
        // Mass-weighted height of the shape at θ1 = θ5 = 0: −K1 + K5 − m1·l1 (see statics).
        let (l1, l6) = (self.box_arm_length, self.forearm_length);
        let hanging = -l6 * (self.box_mass + self.rear_arm_mass + self.rear_wheel_mass)
            - self.forearm_mass * self.forearm_centroid_from_line
            + self.rear_arm_mass * self.rear_arm_centroid
            + self.rear_wheel_mass * self.rear_wheel_distance
            - self.box_mass * l1;
        if hanging >= 0.0 {
            return Err(RobotError::DoesNotHang {
                height: hanging / self.total_mass(),
            });
        }
        Ok(())
    }
}
