//! The swing linearised about an operating point: the plant a control engineer analyses.
//!
//! The simulator's equation of motion (module [`crate::dynamics`]) is non-smooth: the wheel
//! sticks or slips. Between friction events it is smooth, so there are two linear plants,
//! one per contact regime, from the forearm pitch-joint speed command ω (rad/s) to the body
//! offset δ (m):
//!
//! - **slip**: the wheel slides on the line (kinetic friction, a constant torque, drops out
//!   of a linearisation); the body swings about the line like a damped pendulum, driven by the
//!   moving forearm. States: ψ (the forearm's absolute angle), L (the angular momentum about
//!   the line), θ1 and, with a servo lag, θ̇1.
//! - **stick**: the wheel is held; ψ is fixed and δ follows θ1 kinematically. States: θ1
//!   and, with a servo lag, θ̇1.
//!
//! The operating point is the start pose of the model's forearm (θ1 = its initial pitch),
//! the rear arm held still at its planned pitch at the chosen time, and the wind force of
//! that time; the body tilt is the equilibrium where gravity and wind balance. The Jacobians
//! are taken by central differences of the same formulas the simulator integrates, so the
//! linear plant is the simulator's, not a second derivation of it.
//!
//! Continuous time, SI units; no I/O.

use crate::dynamics::{JointState, Joints, SwingCoefficients};
use crate::sim::Model;
use crate::SimError;

/// Which contact regime the plant is linearised in (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Regime {
    Slip,
    Stick,
}

impl Regime {
    pub fn name(self) -> &'static str {
        match self {
            Regime::Slip => "slip",
            Regime::Stick => "stick",
        }
    }
}

/// A continuous-time linear plant ẋ = A x + B ω, δ − δ* = C x about an operating point.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LinearPlant {
    pub regime: Regime,
    /// The time of the plan the operating point is taken at (s).
    pub time: f64,
    /// Operating point: θ1, θ5 (rad), wind force (N), body tilt φ (rad), δ* (m).
    pub forearm_pitch: f64,
    pub rear_pitch: f64,
    pub wind_force: f64,
    pub body_tilt: f64,
    pub body_offset: f64,
    /// Names of the states, in order (deviations from the operating point).
    pub states: Vec<&'static str>,
    /// A (n × n, row-major), B (n), C (n).
    pub a: Vec<Vec<f64>>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    /// Swing inertia J about the line (kg·m²).
    pub swing_inertia: f64,
    /// Gravity-and-wind stiffness k = −dτ/dφ (N·m/rad) at the operating point.
    pub swing_stiffness: f64,
    /// Viscous damping on the swing, swing damping + viscous friction (N·m·s/rad).
    pub swing_damping: f64,
    /// ∂δ/∂θ1 with the wheel held (m/rad): the stick plant's gain.
    pub offset_per_pitch: f64,
    /// ∂δ/∂φ (m/rad): how the body tilt moves δ.
    pub offset_per_tilt: f64,
    /// Servo speed-lag time constant (s); 0 means θ̇1 = ω.
    pub servo_time_constant: f64,
}

impl LinearPlant {
    /// The undamped swing mode √(k/J) (rad/s).
    pub fn swing_mode(&self) -> f64 {
        (self.swing_stiffness / self.swing_inertia).sqrt()
    }

    /// The swing mode's damping ratio c / (2√(kJ)).
    pub fn swing_damping_ratio(&self) -> f64 {
        self.swing_damping / (2.0 * (self.swing_stiffness * self.swing_inertia).sqrt())
    }
}

impl Model {
    /// The plant linearised in `regime` about the operating point at plan time `time` (see
    /// the module docs). Errors name what is wrong: a time outside the run, or a pose whose
    /// gravity and wind give no equilibrium (a zero or non-finite torque amplitude).
    pub fn linearize(&self, regime: Regime, time: f64) -> Result<LinearPlant, SimError> {
        self.linearize_pose(regime, time, self.initial_forearm_pitch)
    }

    /// As [`Model::linearize`], with the gripping arm's pitch θ1 at `forearm_pitch` (rad)
    /// instead of its start pitch: the frozen-time plant of a run at `time`, with θ1 where
    /// the controller had moved it (see `antisway-experiments`' analysis along a crossing).
    pub fn linearize_pose(
        &self,
        regime: Regime,
        time: f64,
        forearm_pitch: f64,
    ) -> Result<LinearPlant, SimError> {
        if !forearm_pitch.is_finite() {
            return Err(SimError::invalid(
                "forearm_pitch",
                format!(
                    "{} rad is not a pitch: give a finite angle",
                    crate::readable_number(forearm_pitch, None)
                ),
            ));
        }
        let end = self.start_time + self.duration();
        if !(time.is_finite() && time >= self.start_time && time <= end) {
            return Err(SimError::invalid(
                "time",
                format!(
                    "{} s is outside the run ({:.3} s to {end:.3} s): pick a time of the crossing",
                    crate::readable_number(time, None),
                    self.start_time
                ),
            ));
        }
        let mut hint = 0;
        let rear = self.rear_plan.eval(time, &mut hint);
        let theta1 = forearm_pitch;
        let theta5 = rear.angle;
        let force = self.wind.force(time);
        let height = self.wind.height_above_box;
        let co = &self.coeffs;
        let joints = |angle: f64, rate: f64, accel: f64| {
            Joints::new(
                JointState { angle, rate, accel },
                JointState {
                    angle: theta5,
                    rate: 0.0,
                    accel: 0.0,
                },
            )
        };
        // Gravity + wind torque is P·cos φ + Q·sin φ (the terms of `Model::stage_rhs`):
        // zero at φ = atan2(Q, P) ± π/2, of which + π/2 is the stable (hanging) one.
        let j0 = joints(theta1, 0.0, 0.0);
        let (_, _, sx, sy) = co.stage_terms(&j0);
        let (bx, by) = co.box_shape_from(j0.sin1, j0.cos1);
        let g = self.robot.gravity;
        let p = -g * sx + force * (by + height);
        let q = g * sy + force * bx;
        let amplitude = p.hypot(q);
        if !(amplitude.is_finite() && amplitude > 0.0) {
            return Err(SimError::invalid(
                "robot",
                "gravity and wind give no restoring torque at this pose (zero or non-finite): check the masses and the wind force",
            ));
        }
        let mut tilt = q.atan2(p) + core::f64::consts::FRAC_PI_2;
        // The same equilibrium nearest the model's start tilt (φ is an angle).
        let turns = ((self.initial_body_tilt - tilt) / core::f64::consts::TAU).round();
        tilt += turns * core::f64::consts::TAU;
        let psi0 = tilt - theta1;
        let damping = self.friction.viscous + self.damping;
        let tau = self.servo.time_constant;
        let lag = tau > 0.0;

        let offset = |psi: f64, th1: f64| -> f64 {
            let (s1, c1) = th1.sin_cos();
            let (x, y) = co.box_shape_from(s1, c1);
            let (s, c) = (psi + th1).sin_cos();
            SwingCoefficients::offset_of(x, y, s, c)
        };
        // Slip: ẋ of x = [ψ, L, θ1, (θ̇1)] under the command ω.
        let slip_rhs = |x: &[f64], w: f64| -> Vec<f64> {
            let (psi, l, th1) = (x[0], x[1], x[2]);
            let (rate, accel) = if lag {
                (x[3], (w - x[3]) / tau)
            } else {
                (w, 0.0)
            };
            let j = joints(th1, rate, accel);
            let (inertia, momentum, sx, sy) = co.stage_terms(&j);
            let (bx, by) = co.box_shape_from(j.sin1, j.cos1);
            let (s, c) = (psi + th1).sin_cos();
            let psidot = (l - momentum) / inertia - rate;
            let torque = co.gravity_of(sx, sy, s, c)
                + SwingCoefficients::wind_of(bx, by + height, s, c, force)
                - damping * psidot;
            let mut dx = vec![psidot, torque, rate];
            if lag {
                dx.push(accel);
            }
            dx
        };
        // Stick: ẋ of x = [θ1, (θ̇1)].
        let stick_rhs = |x: &[f64], w: f64| -> Vec<f64> {
            if lag {
                vec![x[1], (w - x[1]) / tau]
            } else {
                vec![w]
            }
        };
        type Rhs<'r> = &'r dyn Fn(&[f64], f64) -> Vec<f64>;
        type Output<'o> = Box<dyn Fn(&[f64]) -> f64 + 'o>;
        let (states, x0, rhs, out): (Vec<&'static str>, Vec<f64>, Rhs, Output) = match regime {
            Regime::Slip => {
                let mut names = vec![
                    "forearm angle ψ (rad)",
                    "momentum L (kg·m²/s)",
                    "forearm pitch θ1 (rad)",
                ];
                let mut x0 = vec![psi0, 0.0, theta1];
                if lag {
                    names.push("forearm pitch rate θ̇1 (rad/s)");
                    x0.push(0.0);
                }
                (names, x0, &slip_rhs, Box::new(move |x| offset(x[0], x[2])))
            }
            Regime::Stick => {
                let mut names = vec!["forearm pitch θ1 (rad)"];
                let mut x0 = vec![theta1];
                if lag {
                    names.push("forearm pitch rate θ̇1 (rad/s)");
                    x0.push(0.0);
                }
                (names, x0, &stick_rhs, Box::new(move |x| offset(psi0, x[0])))
            }
        };
        let n = x0.len();
        // Central differences; the formulas are smooth, so 1e-6 leaves errors near 1e-12.
        let h = 1e-6;
        let mut a = vec![vec![0.0; n]; n];
        let mut c = vec![0.0; n];
        for k in 0..n {
            let (mut up, mut down) = (x0.clone(), x0.clone());
            up[k] += h;
            down[k] -= h;
            let (fu, fd) = (rhs(&up, 0.0), rhs(&down, 0.0));
            for (i, row) in a.iter_mut().enumerate() {
                row[k] = (fu[i] - fd[i]) / (2.0 * h);
            }
            c[k] = (out(&up) - out(&down)) / (2.0 * h);
        }
        let (fu, fd) = (rhs(&x0, h), rhs(&x0, -h));
        let b: Vec<f64> = (0..n).map(|i| (fu[i] - fd[i]) / (2.0 * h)).collect();
        let finite = a
            .iter()
            .flatten()
            .chain(&b)
            .chain(&c)
            .all(|v| v.is_finite());
        if !finite {
            return Err(SimError::invalid(
                "robot",
                "the linearised swing has non-finite coefficients at this pose: check the robot's masses and lengths",
            ));
        }
        let swing_inertia = co.stage_terms(&j0).0;
        Ok(LinearPlant {
            regime,
            time,
            forearm_pitch: theta1,
            rear_pitch: theta5,
            wind_force: force,
            body_tilt: tilt,
            body_offset: offset(psi0, theta1),
            states,
            a,
            b,
            c,
            swing_inertia,
            swing_stiffness: amplitude,
            swing_damping: damping,
            offset_per_pitch: (offset(psi0, theta1 + h) - offset(psi0, theta1 - h)) / (2.0 * h),
            offset_per_tilt: (offset(psi0 + h, theta1) - offset(psi0 - h, theta1)) / (2.0 * h),
            servo_time_constant: tau,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{builtin, Scenario};
    use antisway_model::Loads;

    fn model(name: &str) -> Model {
        let text = builtin::scenario_text(name).unwrap();
        Scenario::from_toml_str(text).unwrap().build().unwrap()
    }

    /// The slip plant's stiffness, inertia and damping are the ones `antisway calibrate`
    /// fitted the swing damping with (paper-calm's file: ζ = 0.22 of the 0.624 Hz mode).
    #[test]
    fn the_slip_plant_has_the_calibrated_swing_mode() {
        let m = model("paper-calm");
        let p = m.linearize(Regime::Slip, 0.0).unwrap();
        let (k, j) = m.swing_stiffness_and_inertia();
        assert!(
            (p.swing_stiffness - k).abs() < 1e-6 * k,
            "{} vs {k}",
            p.swing_stiffness
        );
        assert!((p.swing_inertia - j).abs() < 1e-12 * j);
        assert!((p.swing_damping_ratio() - 0.22).abs() < 1e-9);
        let hz = p.swing_mode() / core::f64::consts::TAU;
        assert!((hz - 0.624).abs() < 5e-4, "{hz} Hz");
        // No wind, the paper's start pose: hanging straight, δ* = 0.
        assert!(p.body_offset.abs() < 1e-12 && p.body_tilt.abs() < 1e-12);
        assert_eq!(p.states.len(), 4);
    }

    /// With the joints still, the swing rows are those of J·φ̈ = −k·φ − c·φ̇.
    #[test]
    fn the_swing_rows_are_a_damped_pendulum() {
        let m = model("paper-calm");
        let p = m.linearize(Regime::Slip, 0.0).unwrap();
        let (k, j, c) = (p.swing_stiffness, p.swing_inertia, p.swing_damping);
        // ψ̇ = L/J, L̇ = −k·ψ − c·ψ̇ (θ1 still).
        assert!((p.a[0][1] - 1.0 / j).abs() < 1e-9);
        assert!((p.a[1][0] + k).abs() < 1e-6 * k);
        assert!((p.a[1][1] + c / j).abs() < 1e-6 * c / j);
        // With the wheel held, δ follows θ1 alone.
        let s = m.linearize(Regime::Stick, 0.0).unwrap();
        assert!((s.c[0] - s.offset_per_pitch).abs() < 1e-9 && s.c[1] == 0.0);
        assert!(s.offset_per_pitch != 0.0);
        println!(
            "∂δ/∂θ1 {} m/rad, ∂δ/∂φ {} m/rad",
            s.offset_per_pitch, p.offset_per_tilt
        );
        // The servo: θ̈1 = (ω − θ̇1)/τ.
        let tau = p.servo_time_constant;
        assert!((s.b[1] - 1.0 / tau).abs() < 1e-6 / tau && s.b[0] == 0.0);
    }

    /// A wind moves the equilibrium: δ* has the sign of the force (tail = +δ).
    #[test]
    fn wind_moves_the_operating_point() {
        let m = model("paper-tail");
        let calm = m.linearize(Regime::Slip, 10.0).unwrap();
        let windy = m.linearize(Regime::Slip, 20.0).unwrap();
        assert_eq!(calm.wind_force, 0.0);
        assert!(windy.wind_force > 0.0);
        assert!(
            windy.body_offset > calm.body_offset + 1e-3,
            "{} {}",
            windy.body_offset,
            calm.body_offset
        );
    }

    /// The slip plant's stiffness is the robot model's static one (an independent path:
    /// `antisway_model`'s closed-form statics): ≈ 0.20 N·m per mm of δ on the paper's robot.
    #[test]
    fn the_stiffness_is_the_statics_one() {
        let m = model("paper-calm");
        let p = m.linearize(Regime::Slip, 0.0).unwrap();
        let rest = m.robot.static_equilibrium(0.0, 0.0, Loads::NONE).unwrap();
        assert!((p.swing_stiffness - rest.tilt_stiffness).abs() < 1e-6 * p.swing_stiffness);
        let per_mm = p.swing_stiffness / p.offset_per_tilt.abs() * 1e-3;
        assert!(
            (per_mm - rest.offset_stiffness.abs() * 1e-3).abs() < 1e-6,
            "{per_mm}"
        );
        assert!((per_mm - 0.198).abs() < 0.001, "{per_mm} N·m per mm");
    }

    /// With θ1 moved, the plant is the statics' at that pose (stiffness, rest offset), the
    /// wheel-held gain changes with it, and the start pose gives `linearize` exactly.
    #[test]
    fn a_moved_forearm_is_the_statics_pose() {
        let m = model("paper-calm");
        let start = m.linearize(Regime::Slip, 0.0).unwrap();
        let same = m
            .linearize_pose(Regime::Slip, 0.0, m.initial_forearm_pitch)
            .unwrap();
        assert_eq!(start.a, same.a);
        let pitch = m.initial_forearm_pitch + 0.1;
        let p = m.linearize_pose(Regime::Slip, 0.0, pitch).unwrap();
        assert_eq!(p.forearm_pitch, pitch);
        let rest = m
            .robot
            .static_equilibrium(pitch, p.rear_pitch, Loads::NONE)
            .unwrap();
        assert!((p.swing_stiffness - rest.tilt_stiffness).abs() < 1e-6 * p.swing_stiffness);
        assert!(
            (p.body_offset - rest.body_offset).abs() < 1e-9,
            "{} vs {}",
            p.body_offset,
            rest.body_offset
        );
        assert!(p.body_offset.abs() > 1e-3);
        let held = |q: f64| {
            m.linearize_pose(Regime::Stick, 0.0, q)
                .unwrap()
                .offset_per_pitch
        };
        assert!((held(pitch) - held(m.initial_forearm_pitch)).abs() > 1e-4);
        let e = m
            .linearize_pose(Regime::Stick, 0.0, f64::NAN)
            .unwrap_err()
            .to_string();
        assert!(e.contains("forearm_pitch"), "{e}");
    }

    #[test]
    fn a_time_outside_the_run_is_refused() {
        let m = model("paper-calm");
        for t in [-1.0, 1e3, f64::NAN] {
            let e = m.linearize(Regime::Slip, t).unwrap_err().to_string();
            assert!(e.contains("time"), "{e}");
        }
    }
}
