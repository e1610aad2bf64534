//! The obstacle-crossing simulator: it stands in for the paper's Adams/Simulink model
//! (section 5.1–5.2) and its prototype (5.3).
//!
//! The robot hangs from the line at the forearm's wheel and rotates about the line (the
//! swing); the rear-arm pitch θ5 follows the crossing plan and the forearm pitch θ1
//! follows the controller's speed command through a servo. The swing obeys
//! dL/dt = τ_gravity + τ_wind + τ_friction − c·ψ̇ with L = J(θ)·φ̇ + h(θ, θ̇) the angular
//! momentum about the line (Lagrange's equation for the one free coordinate, the joints'
//! reaction included exactly), and the wheel–line contact sticks or slips (see
//! docs/simulator.md). Model (fixed) and data (state) are kept apart, MuJoCo-style:
//! [`Model::make_data`], [`Model::step`] (one control period), [`Model::observe`],
//! [`Model::measure`], and the convenience [`run`].
//!
//! No I/O here: scenario text, trajectory CSV text and robot files are read by the caller.

pub mod builtin;
pub mod calibrate;
pub mod crossing;
pub mod dynamics;
pub mod env;
pub mod linear;
pub mod mjcf;
pub mod plan;
pub mod scenario;
pub mod sim;

pub use crossing::{
    run_crossing, Crossing, CrossingResult, CrossingSample, CrossingSummary, ForearmPlan,
    GrippingArm, PhaseSummary, SwitchReport,
};
pub use plan::{rear_trajectory_from_csv, Trajectory};
pub use scenario::{readable as readable_number, Scenario};
pub use sim::{
    run, try_run, Contact, Counters, Data, Model, Observation, RunResult, Sample, Sensor, Servo,
    Summary, MAX_RECORDED_SAMPLES,
};

/// Marks the branch it is called in as rare (the stable stand-in for `std::hint::cold_path`,
/// which is newer than this crate's minimum Rust): LLVM then lays out the hot loops, and
/// gives out their registers, for the other way.
#[cold]
#[inline(never)]
pub(crate) fn rare() {}

/// What can go wrong building a model.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("scenario: {0}")]
    Parse(String),
    #[error("`{field}`: {message}")]
    Invalid { field: String, message: String },
    /// The plant's state became NaN or infinite: some parameter is beyond what the
    /// simulation's f64 arithmetic holds (the run's statistics would be meaningless).
    #[error("{0}")]
    Diverged(String),
}

impl SimError {
    /// [`SimError::Diverged`], saying when if the run's recorded (time s, δ m) rows hold
    /// the first control instant with a non-finite δ (none given: "during the run").
    pub fn diverged(rows: impl IntoIterator<Item = (f64, f64)>) -> Self {
        let time = rows
            .into_iter()
            .find(|(_, offset)| !offset.is_finite())
            .map(|(t, _)| t);
        let when = match time {
            Some(t) => format!("at t = {t:.3} s (the first control instant with a non-finite δ)"),
            None => "during the run".to_string(),
        };
        SimError::Diverged(format!(
            "the plant's state became NaN or infinite {when}: a parameter is beyond what the \
             simulation's f64 arithmetic holds — look for a huge force, mass or coefficient in \
             the scenario (or its --set edits)"
        ))
    }
    pub fn invalid(field: &str, message: impl Into<String>) -> Self {
        SimError::Invalid {
            field: field.to_string(),
            message: message.into(),
        }
    }
}
