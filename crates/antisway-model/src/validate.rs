//! Checks that a robot description makes physical and geometric sense before any model
//! function uses it: every error names the field (as spelled in the robot file) and the
//! allowed range.

use crate::Robot;
use core::f64::consts::PI;

/// What is wrong with a robot description.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// A field is NaN, infinite, or outside its allowed range.
    #[error("{field} = {value} is not allowed: it must be {allowed}")]
    OutOfRange {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// Two fields are in the wrong order (a limit pair, or a centroid beyond its link).
    #[error("{field} = {value:.6} must be {relation} {other_field} = {other_value:.6}")]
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

fn positive(field: &'static str, value: f64, unit: &'static str) -> Result<(), RobotError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(RobotError::OutOfRange {
            field,
            value,
            allowed: unit,
        })
    }
}

fn non_negative(field: &'static str, value: f64, unit: &'static str) -> Result<(), RobotError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(RobotError::OutOfRange {
            field,
            value,
            allowed: unit,
        })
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
    const ALLOWED: &str = "a finite angle strictly between -180° and 180° (the file gives degrees)";
    for (field, value) in [(min_field, min), (max_field, max)] {
        if !(value.is_finite() && value > -PI && value < PI) {
            return Err(RobotError::OutOfRange {
                field,
                value: value.to_degrees(),
                allowed: ALLOWED,
            });
        }
    }
    if min < max {
        Ok(())
    } else {
        Err(RobotError::Order {
            field: max_field,
            value: max.to_degrees(),
            relation: "greater than",
            other_field: min_field,
            other_value: min.to_degrees(),
        })
    }
}

impl Robot {
    /// Checks every field. Angles in the errors are in degrees, as in the robot file.
    pub fn validate(&self) -> Result<(), RobotError> {
        const LEN: &str = "a positive finite length in metres";
        const MASS: &str = "a positive finite mass in kg";
        positive("box_arm_length", self.box_arm_length, LEN)?;
        positive("rear_arm_centroid", self.rear_arm_centroid, LEN)?;
        positive("rear_wheel_distance", self.rear_wheel_distance, LEN)?;
        positive("forearm_length", self.forearm_length, LEN)?;
        positive(
            "forearm_centroid_from_line",
            self.forearm_centroid_from_line,
            LEN,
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
        positive("line_radius", self.line_radius, LEN)?;
        positive("box_mass", self.box_mass, MASS)?;
        positive("forearm_mass", self.forearm_mass, MASS)?;
        positive("rear_arm_mass", self.rear_arm_mass, MASS)?;
        positive("rear_wheel_mass", self.rear_wheel_mass, MASS)?;
        non_negative(
            "forearm_wheel_mass",
            self.forearm_wheel_mass,
            "a finite mass ≥ 0 kg",
        )?;
        const INERTIA: &str = "a finite moment of inertia ≥ 0 kg·m²";
        non_negative("box_inertia", self.box_inertia, INERTIA)?;
        non_negative("forearm_inertia", self.forearm_inertia, INERTIA)?;
        non_negative("rear_arm_inertia", self.rear_arm_inertia, INERTIA)?;
        positive(
            "gravity",
            self.gravity,
            "a positive finite acceleration in m/s²",
        )?;
        non_negative("box_wind_area", self.box_wind_area, "a finite area ≥ 0 m²")?;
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
