//! `none`: the uncontrolled robot — the forearm pitch joint holds its angle.
use crate::{Command, Controller, Fault, Measurement};

/// Holds θ1: always commands ω = 0 (the paper's "without anti-swing control").
#[derive(Clone, Copy, Debug, Default)]
pub struct Hold;

impl Controller for Hold {
    fn step(&mut self, m: &Measurement) -> Command {
        Command {
            forearm_speed: 0.0,
            fault: if m.is_valid() {
                None
            } else {
                Some(Fault::InvalidMeasurement)
            },
        }
    }
    fn reset(&mut self) {}
}
