//! A toy model with the shape of the real simulator's interface, for tests and benchmarks of
//! the sweep machinery itself (it is not physics: the real model is `antisway-sim`).

use crate::evaluate::{Evaluate, Metrics};
use crate::sample::Sample;
use crate::seed;

/// Peak offset grows with friction torque and wind force, shrinks with the controller's gain,
/// and carries a seeded "turbulence" term so that the simulation seed matters.
pub struct ToyModel;

/// The toy's controller: one gain (≥ 0) and one feedforward weight.
#[derive(Clone, Copy, Debug)]
pub struct ToyController {
    pub gain: f64,
    pub feedforward: f64,
}

impl Evaluate for ToyModel {
    type Scenario = Sample;
    type Controller = ToyController;

    fn parameters(&self) -> Vec<String> {
        [
            "static_friction_torque",
            "wind_speed",
            "wind_side",
            "payload_mass",
        ]
        .map(String::from)
        .to_vec()
    }

    fn prepare(&self, s: &Sample) -> Result<Sample, String> {
        let friction = s.number("static_friction_torque")?.unwrap_or(1.0);
        if friction < 0.0 {
            return Err(format!(
                "static_friction_torque must be ≥ 0 N·m, got {friction}"
            ));
        }
        Ok(s.clone())
    }

    fn evaluate(&self, s: &Sample, c: &ToyController) -> Result<Metrics, String> {
        let friction = s.number("static_friction_torque")?.unwrap_or(1.0);
        let wind_speed = s.number("wind_speed")?.unwrap_or(0.0);
        let payload = s.number("payload_mass")?.unwrap_or(0.0);
        if friction < 0.0 {
            return Err(format!(
                "static_friction_torque must be ≥ 0 N·m, got {friction}"
            ));
        }
        let side = match s.get("wind_side") {
            None => 1.0,
            Some(crate::spec::Value::Text(t)) if t == "tail" => 1.0,
            Some(crate::spec::Value::Text(t)) if t == "head" => -1.0,
            Some(v) => return Err(format!("wind_side must be \"tail\" or \"head\", got {v:?}")),
        };
        let wind_force = 0.5 * 1.225 * 0.168 * wind_speed * wind_speed * side;
        let turbulence = (seed::mix64(s.simulation_seed) >> 11) as f64 / (1u64 << 53) as f64;
        // Feedforward cancels the plan's part (the friction term here) best at weight 1.
        let plan = 0.04 * friction * (1.0 - c.feedforward).abs() + 0.002 * payload;
        let peak =
            (plan + 0.004 * wind_force.abs() + 0.001 * turbulence) / (1.0 + c.gain) + 1e-4 * c.gain;
        Ok(Metrics {
            peak_offset: peak,
            std_offset: peak / 3.0,
            max_swing_angle: (peak / 0.3).asin(),
            slip_events: (friction * 3.0) as u64,
            peak_joint_speed: 0.1 * c.gain,
            unresolved_events: 0,
            phase_peaks: None,
        })
    }
}
