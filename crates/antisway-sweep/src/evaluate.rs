//! What the sweep needs from a simulator: run one sampled scenario under one controller.

use crate::sample::Sample;

/// The metrics of one crossing, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// Peak |δ| over the run (m).
    pub peak_offset: f64,
    /// Standard deviation of δ over the run (m).
    pub std_offset: f64,
    /// Largest |β| (rad).
    pub max_swing_angle: f64,
    /// Number of stick → slip transitions of the wheel on the line.
    pub slip_events: u64,
    /// Largest |ω| of the forearm pitch joint (rad/s).
    pub peak_joint_speed: f64,
    /// Plant steps whose friction events the simulator could not all locate (its event
    /// budget ran out; 0 in a healthy run): a run to look at before trusting it.
    pub unresolved_events: u64,
    /// For a whole crossing (both arms): peak |δ| over the rear arm's crossing and over the
    /// forearm's (m), which says which arm's crossing gave the peak. None for one phase.
    pub phase_peaks: Option<[f64; 2]>,
}

impl Metrics {
    /// Whether every metric is a finite number (a NaN would poison every statistic).
    pub fn is_finite(&self) -> bool {
        self.peak_offset.is_finite()
            && self.std_offset.is_finite()
            && self.max_swing_angle.is_finite()
            && self.peak_joint_speed.is_finite()
            && self
                .phase_peaks
                .is_none_or(|p| p.iter().all(|x| x.is_finite()))
    }
}

/// A model that runs one sampled scenario with one controller.
///
/// `prepare` turns a sample into whatever the model runs (done once per sample, shared by all
/// controllers); `Controller` is whatever the model needs to build a controller (a kind and its
/// parameters) — the sweep only passes both through. Implementations must be deterministic:
/// the same sample and controller give the same metrics, bit for bit.
pub trait Evaluate: Sync {
    type Scenario: Send + Sync;
    type Controller: Sync;

    /// The parameter names a spec may sample (for validation and error messages).
    fn parameters(&self) -> Vec<String>;

    /// Builds the scenario of a sample. `sample.simulation_seed` must seed the model's own
    /// random processes. An Err names the parameter that cannot be used.
    fn prepare(&self, sample: &Sample) -> Result<Self::Scenario, String>;

    /// Runs one crossing.
    fn evaluate(
        &self,
        scenario: &Self::Scenario,
        controller: &Self::Controller,
    ) -> Result<Metrics, String>;
}
