//! Anti-swing controllers for the line robot: they read the body offset δ and command
//! the forearm pitch-joint speed ω (the paper's section 4).
//!
//! No I/O and no `std`: the same code runs in the simulator, in the host loop of
//! `antisway hil`, and on the robot's control board. Units are SI throughout
//! (m, m/s, rad, rad/s, s); a controller that was tuned in other units (the paper's
//! gains take δ in mm) converts inside and says so in its docs.
#![cfg_attr(not(feature = "std"), no_std)]

/// What a controller sees at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Time since the controller was started (s).
    pub time: f64,
    /// Sample period: time since the previous call (s).
    pub dt: f64,
    /// Body offset δ (m): horizontal distance of the control box's centre from the
    /// vertical plane of the line; positive away from the side the rear arm leans to.
    pub body_offset: f64,
    /// Rate of the body offset dδ/dt (m/s), as estimated by the sensing chain.
    pub body_offset_rate: f64,
    /// Measured forearm pitch θ1 (rad).
    pub forearm_pitch: f64,
    /// Planned rear-arm pitch θ5 (rad) and its rate (rad/s), when the plan is known.
    pub rear_pitch: Option<(f64, f64)>,
}

/// Why a controller's output is not its normal law.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// A measurement was NaN or infinite; the command was set to zero.
    NonFiniteMeasurement,
}

/// What a controller asks of the forearm pitch joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Forearm pitch-joint speed ω (rad/s), already within the joint's limits.
    pub forearm_speed: f64,
    /// Set when the output is a fallback rather than the control law.
    pub fault: Option<Fault>,
}

/// The forearm pitch joint's limits, which every controller honours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Largest |ω| (rad/s).
    pub max_speed: f64,
    /// Smallest and largest θ1 (rad).
    pub min_angle: f64,
    pub max_angle: f64,
}

/// One controller interface for all: simulator, host loop and board.
pub trait Controller {
    /// One control step. Must never return a NaN speed.
    fn step(&mut self, m: &Measurement) -> Command;
    /// Back to the initial state (integrators, filters, schedules).
    fn reset(&mut self);
}
