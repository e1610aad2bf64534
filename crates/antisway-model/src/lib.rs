//! The line robot's cross-section model (the paper's section 2–3, Eq. 1–11).
//!
//! This crate is the *model* in MuJoCo's sense: what the robot is (lengths, masses,
//! inertias, limits) and the pure functions of its configuration — centroid
//! positions, swing geometry, torques about the line, the swing inertia and the
//! momentum the moving arms carry. It holds no state and does no I/O, and builds
//! `no_std` so the model-based controllers can run on the robot's board.
//!
//! Frames and signs (see docs/model.md): origin O at the line, x horizontal, y up.
//! The robot hangs from the line at the forearm's wheel and rotates rigidly about
//! O by the body tilt φ (counter-clockwise positive). The forearm pitch θ1 and the
//! rear-arm pitch θ5 are measured from the control box's "up" axis, clockwise
//! positive, so a positive θ5 leans the rear arm to +x. The body offset δ is −x of
//! the box centre: positive when the box swings away from the leaning rear arm.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "serde")]
pub mod file;
pub mod kinematics;
mod math;
pub mod mirror;
pub mod motion;
pub mod paper;
pub mod statics;
mod validate;

/// A number for a message: plain (to `.1` decimals if given) when readable, in e-notation
/// when plain would print hundreds of digits (1e300) or of zeros (1e-320). Every crate's
/// messages show numbers through it (`antisway_sim::readable_number` is its `String` form).
#[derive(Clone, Copy, Debug)]
pub struct Readable(pub f64, pub Option<usize>);

impl core::fmt::Display for Readable {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let Readable(v, decimals) = *self;
        let a = fabs_of(v);
        let e = a != 0.0 && !(1e-4..1e6).contains(&a);
        match (e, decimals) {
            (true, None) => write!(f, "{v:e}"),
            (true, Some(d)) => write!(f, "{v:.d$e}"),
            (false, None) => write!(f, "{v}"),
            (false, Some(d)) => write!(f, "{v:.d$}"),
        }
    }
}

/// |v| (NaN stays NaN and prints as such), without libm.
fn fabs_of(v: f64) -> f64 {
    if v < 0.0 {
        -v
    } else {
        v
    }
}

#[cfg(feature = "serde")]
pub use file::RobotFile;
#[cfg(feature = "std")]
pub use file::{plain_toml_message, RobotFileError};
pub use kinematics::{Centroids, JointMotion, Pose, Vec2};
pub use motion::TiltMotion;
pub use statics::{
    BalanceTorques, Loads, StaticEquilibrium, StaticsError, SwingGeometry, ZeroOffsetSolution,
};
pub use validate::{
    RobotError, MAX_AREA, MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MIN_AREA, MIN_LENGTH,
};

/// Standard gravity as the paper uses it (its coefficient 119.56 = 12.2 kg · 9.8 m/s²).
pub const PAPER_GRAVITY: f64 = 9.8;

/// Standard gravity (m/s²), the default for robot files that do not state `gravity`.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Air density ρ (kg/m³) the paper assumes for its wind force (section 5.3).
pub const PAPER_AIR_DENSITY: f64 = 1.225;

/// Assumed θ1 travel of the paper's robot, ± (rad): 60°.
pub const PAPER_FOREARM_PITCH_LIMIT: f64 = 60.0 * core::f64::consts::PI / 180.0;

/// Assumed θ5 travel of the paper's robot, ± (rad): 60°.
pub const PAPER_REAR_PITCH_LIMIT: f64 = 60.0 * core::f64::consts::PI / 180.0;

/// Horizontal drag force on a flat area (paper Eq. 12): F = ½ ρ A V² (N), for air density
/// `air_density` (kg/m³), area `area` (m²) and wind speed `wind_speed` (m/s), signed like
/// the speed (positive = tailwind).
pub fn wind_force(air_density: f64, area: f64, wind_speed: f64) -> f64 {
    0.5 * air_density * area * wind_speed * crate::math::fabs(wind_speed)
}

/// What the robot is: the parameters of the cross-section model, SI units.
///
/// Paper symbols: l1 = `box_arm_length` (A→B), l3 = `rear_arm_centroid`, l5 =
/// `rear_wheel_distance`, l6 = `forearm_length` (A→O), l7 = `forearm_centroid_from_line`
/// (C→O; the paper's l2 = l6 − l7 is derived), r = `line_radius`, m1…m5 the masses.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// l1 (m): arm joint A to the control box centre B.
    pub box_arm_length: f64,
    /// l3 (m): arm joint A to the rear arm's centroid D.
    pub rear_arm_centroid: f64,
    /// l5 (m): arm joint A to the rear arm's wheel G.
    pub rear_wheel_distance: f64,
    /// l6 (m): arm joint A to the line O along the gripping forearm.
    pub forearm_length: f64,
    /// l7 (m): the forearm's centroid C to the line O.
    pub forearm_centroid_from_line: f64,
    /// r (m): radius of the line (lever of the wheel–line friction force).
    pub line_radius: f64,
    /// m1 (kg): control box.
    pub box_mass: f64,
    /// m2 (kg): forearm.
    pub forearm_mass: f64,
    /// m3 (kg): rear arm.
    pub rear_arm_mass: f64,
    /// m4 (kg): forearm wheel; it sits on the line, so it adds no torque about O.
    pub forearm_wheel_mass: f64,
    /// m5 (kg): rear-arm wheel.
    pub rear_wheel_mass: f64,
    /// Moments of inertia about each body's own centroid (kg·m²), in the cross-section plane.
    pub box_inertia: f64,
    pub forearm_inertia: f64,
    pub rear_arm_inertia: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
    /// θ1 limits (rad): the forearm pitch joint's travel, `forearm_pitch_min < forearm_pitch_max`.
    pub forearm_pitch_min: f64,
    pub forearm_pitch_max: f64,
    /// θ5 limits (rad): the rear-arm pitch joint's travel.
    pub rear_pitch_min: f64,
    pub rear_pitch_max: f64,
    /// A (m²): the control box's area facing the wind (the paper's section 5.3: 0.168 m²).
    pub box_wind_area: f64,
}

impl Robot {
    /// The paper's robot (Table 1), with point-mass links (the paper gives no inertias).
    pub fn paper() -> Self {
        Robot {
            box_arm_length: 0.17,
            rear_arm_centroid: 0.33,
            rear_wheel_distance: 0.68,
            forearm_length: 0.61,
            forearm_centroid_from_line: 0.29,
            line_radius: 0.01,
            box_mass: 11.5,
            forearm_mass: 12.3,
            rear_arm_mass: 12.2,
            forearm_wheel_mass: 0.0,
            rear_wheel_mass: 2.5,
            box_inertia: 0.0,
            forearm_inertia: 0.0,
            rear_arm_inertia: 0.0,
            gravity: PAPER_GRAVITY,
            // The paper states no joint limits: these are our assumptions (docs/model.md),
            // wide enough for the crossing's θ5 plan and the θ1 that balances it in ±10 N wind.
            forearm_pitch_min: -PAPER_FOREARM_PITCH_LIMIT,
            forearm_pitch_max: PAPER_FOREARM_PITCH_LIMIT,
            rear_pitch_min: -PAPER_REAR_PITCH_LIMIT,
            rear_pitch_max: PAPER_REAR_PITCH_LIMIT,
            box_wind_area: 0.168,
        }
    }

    /// l2 (m): arm joint A to the forearm's centroid C (the paper's l2 = l6 − l7).
    pub fn forearm_centroid_from_joint(&self) -> f64 {
        self.forearm_length - self.forearm_centroid_from_line
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.box_mass
            + self.forearm_mass
            + self.rear_arm_mass
            + self.forearm_wheel_mass
            + self.rear_wheel_mass
    }
}
