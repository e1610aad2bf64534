//! Swing geometry (paper Eq. 6) and the moment balance about the line (Eq. 7–11),
//! derived from first principles, with its two solutions:
//!
//! - forward: the rest pose — body tilt φ and body offset δ — for given joint angles and
//!   [`Loads`] (wind force, friction torque, the wind's point of action)
//!   ([`Robot::static_equilibrium`]);
//! - inverse: the forearm pitch θ1* that puts the box straight below the line (δ = 0)
//!   for a given rear-arm pitch, wind and friction, with its sensitivities
//!   ([`Robot::forearm_pitch_for_zero_offset`], [`Robot::zero_offset_solution`]).
//!
//! ## The balance
//! Every position is the shape rotated by φ (see [`crate::kinematics`]). The mass-weighted
//! shape is, with uᵢ = (sin θᵢ, cos θᵢ) and ŷ = (0, 1),
//!
//! S(θ1, θ5) = Σ mᵢ sᵢ = −K1·u1 + K5·u5 − m1·l1·ŷ,
//! K1 = l6·(m1 + m3 + m5) + m2·l7,  K5 = m3·l3 + m5·l5
//!
//! (the forearm wheel m4 sits on the line and drops out). The net counter-clockwise torque
//! about the line at tilt φ is
//!
//! τ(φ) = −g·Σ mᵢ xᵢ + F_w·(y_B − lever·cos φ) + M_f
//!      = −g·[−K1 sin(θ1 − φ) + K5 sin(θ5 − φ) + m1 l1 sin φ]
//!        − F_w·[l6 cos(θ1 − φ) + (l1 + lever) cos φ] + M_f,
//!
//! where the wind force F_w is positive as a tailwind (pushing the box towards +δ, i.e. −x)
//! and the friction torque M_f that the line exerts on the wheel is positive
//! counter-clockwise — the sense of the paper's f_max·r in Eq. 8, resisting a leaning rear
//! arm (θ5 > 0) and a tailwind. Splitting m1's share out of K1 gives the paper's Eq. 11:
//! m1·g·δ = g·K5' sin(θ5 − φ) − g·K1' sin(θ1 − φ) + F_w·l8·cos β − M_f with
//! K1' = l6·(m3 + m5) + m2·l7 (122.834 / g) and K5' = K5 (56.115 / g).
//!
//! τ is a sinusoid in φ, τ = P cos φ + Q sin φ + M_f, so the forward problem has a closed
//! form: the stable rest tilt (dτ/dφ < 0) is φ = atan2(Q, P) + acos(−M_f / √(P² + Q²)).
//! The paper's own route — Eq. 9, implicit in δ — is solved by a bracketing root finder in
//! [`Robot::solve_offset_implicit`]; the two agree to rounding (tests).

use crate::kinematics::{Pose, Vec2};
use crate::math::{acos, asin, atan2, cos, fabs, hypot, sin, sqrt};
use crate::Robot;
use core::f64::consts::PI;

/// Why a static solution could not be given. Angles are reported in degrees and lengths in
/// millimetres in the messages; the fields are SI.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticsError {
    /// An input was NaN or infinite.
    #[error("{quantity} must be a finite number (got {})", crate::Readable(*.value, None))]
    NonFinite { quantity: &'static str, value: f64 },
    /// A joint angle lies outside the robot's joint limits.
    #[error(
        "{quantity} = {}° is outside the joint limits [{}°, {}°] (the robot's \
         {quantity}_min_deg / {quantity}_max_deg; give a robot file with wider limits to go further)",
        crate::Readable(.value.to_degrees(), Some(3)),
        crate::Readable(crate::validate::shown_degrees(*.min), None),
        crate::Readable(crate::validate::shown_degrees(*.max), None)
    )]
    OutOfRange {
        quantity: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// |δ| exceeds l8 (the box centre cannot be that far from the line's vertical): Eq. 6's
    /// arcsin is undefined.
    #[error(
        "body_offset = {} mm is beyond the box's distance from the line l8 = {:.3} mm (Eq. 6 needs |δ| ≤ l8)",
        crate::Readable(.body_offset * 1e3, Some(3)), .box_distance * 1e3
    )]
    OffsetBeyondReach { body_offset: f64, box_distance: f64 },
    /// The given friction torque is larger than any torque gravity and wind can produce:
    /// the robot would turn round the line, there is no rest pose.
    #[error(
        "no rest pose: |friction_torque| = {} N·m exceeds the largest restoring torque {} N·m",
        crate::Readable(*.friction_torque, Some(4)), crate::Readable(*.max_restoring, Some(4))
    )]
    NoEquilibrium {
        friction_torque: f64,
        max_restoring: f64,
    },
    /// A root finder did not converge.
    #[error("{solver} did not converge in {iterations} iterations (residual {residual:.3e} N·m)")]
    NoConvergence {
        solver: &'static str,
        iterations: usize,
        residual: f64,
    },
    /// No forearm pitch within the joint limits balances the robot with δ = 0: the net
    /// torque at zero offset has the same sign at both limits.
    #[error(
        "no forearm pitch in [{:.3}°, {:.3}°] gives zero body offset: the torque at zero offset is {} N·m at the lower limit and {} N·m at the upper (wind or rear-arm lean too large for the forearm's travel)",
        .min.to_degrees(), .max.to_degrees(),
        crate::Readable(*.residual_at_min, Some(4)), crate::Readable(*.residual_at_max, Some(4))
    )]
    ZeroOffsetOutOfReach {
        min: f64,
        max: f64,
        residual_at_min: f64,
        residual_at_max: f64,
    },
    /// The root finder in δ (paper Eq. 9) found no sign change over −l8 < δ < l8.
    #[error(
        "Eq. 9 has no root with the box below the line (residual {} N·m at δ → −l8, \
         {} N·m at δ → +l8; l8 = |OB| = {:.2} mm at this forearm_pitch): {}",
        crate::Readable(*.residual_low, Some(4)),
        crate::Readable(*.residual_high, Some(4)),
        .box_distance * 1e3,
        if *.box_distance < 1e-3 {
            "the box centre sits (almost) on the line, so gravity cannot hold it below; \
             choose another forearm_pitch or a robot whose box_arm_length differs from forearm_length"
        } else {
            "the wind or friction torque is larger than gravity's restoring torque; reduce them"
        }
    )]
    NoBracket {
        residual_low: f64,
        residual_high: f64,
        /// l8 (m) at the forearm pitch asked for.
        box_distance: f64,
    },
    /// The zero-offset pose found is an unstable equilibrium (the robot would tip over).
    #[error("the zero-offset pose at forearm_pitch = {:.3}° is an unstable equilibrium", .forearm_pitch.to_degrees())]
    Unstable { forearm_pitch: f64 },
}

/// The external loads of the statics (SI units): the wind on the control box and the
/// friction torque of the line on the wheel.
///
/// ```
/// use antisway_model::{Loads, Robot};
/// let r = Robot::paper();
/// let calm = r.static_equilibrium(0.0, 0.0, Loads::NONE).unwrap();
/// let tailwind = Loads { wind_force: 10.0, ..Loads::NONE };
/// let windy = r.static_equilibrium(0.0, 0.0, tailwind).unwrap();
/// assert!(calm.body_offset.abs() < 1e-15 && windy.body_offset > 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Loads {
    /// F_w (N): the wind force on the control box, positive as a tailwind (pushing the box
    /// towards +δ, i.e. −x).
    pub wind_force: f64,
    /// M_f (N·m): the friction torque the line exerts on the wheel, positive
    /// counter-clockwise — the sense of the paper's f_max·r in Eq. 8, resisting a leaning
    /// rear arm (θ5 > 0) and a tailwind.
    pub friction_torque: f64,
    /// Where the wind acts (m): this many metres below the box centre B, along the box's
    /// axis (0 = at the box centre, as the paper's Eq. 11 has it).
    pub wind_lever: f64,
}

impl Loads {
    /// No wind and no friction.
    pub const NONE: Loads = Loads {
        wind_force: 0.0,
        friction_torque: 0.0,
        wind_lever: 0.0,
    };

    /// A wind force F_w (N, tailwind +) at the box centre, and no friction.
    pub const fn wind(wind_force: f64) -> Loads {
        Loads {
            wind_force,
            ..Loads::NONE
        }
    }

    /// A friction torque M_f (N·m, counter-clockwise +), and no wind.
    pub const fn friction(friction_torque: f64) -> Loads {
        Loads {
            friction_torque,
            ..Loads::NONE
        }
    }

    /// All three loads finite; the error names the field that is not.
    pub fn check(&self) -> Result<(), StaticsError> {
        finite("wind_force", self.wind_force)?;
        finite("friction_torque", self.friction_torque)?;
        finite("wind_lever", self.wind_lever)
    }
}

/// The swing geometry of paper Eq. 6 (lengths in m, angles in rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SwingGeometry {
    /// β: angle of the line–box segment OB from the vertical, asin(δ / l8) (positive with δ).
    pub swing_angle: f64,
    /// φ: body tilt, counter-clockwise (φ = γ − β).
    pub body_tilt: f64,
    /// γ: signed angle at the box centre B from the box's up axis to the line O, clockwise
    /// positive; the paper's arccos((l1² + l8² − l6²)/(2·l1·l8)) is its magnitude.
    pub box_line_angle: f64,
    /// l8: box centre B to the line O.
    pub box_distance: f64,
    /// l9: forearm centroid C's distance from the line's vertical, positive on the box's side
    /// (l9 = l7 sin(θ1 − φ) = −x_C).
    pub forearm_lever: f64,
    /// l10: rear-arm centroid D's distance from the line's vertical, positive on the rear
    /// arm's side (l10 = l3 sin(θ5 − φ) − l6 sin(θ1 − φ) = x_D).
    pub rear_arm_lever: f64,
    /// l11: rear-arm wheel G's distance from the line's vertical (= x_G).
    pub rear_wheel_lever: f64,
}

/// The torque terms of the paper's Eq. 7 (N·m), each as the paper writes it, so that
/// M3 + M5 + M_Fw = M_f + M1 + M2 at rest. M1, M2 and M_f are counter-clockwise positive,
/// M3, M5 and M_Fw clockwise positive.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BalanceTorques {
    /// M1 = m1·g·δ (control box).
    pub box_gravity: f64,
    /// M2 = m2·g·l9 (forearm).
    pub forearm_gravity: f64,
    /// M3 = m3·g·l10 (rear arm).
    pub rear_arm_gravity: f64,
    /// M5 = m5·g·l11 (rear-arm wheel).
    pub rear_wheel_gravity: f64,
    /// M_Fw = F_w·(l8·cos β + lever·cos φ) (wind on the box).
    pub wind: f64,
    /// M_f: friction torque of the line on the wheel.
    pub friction: f64,
    /// Net counter-clockwise torque M1 + M2 + M_f − M3 − M5 − M_Fw (zero at rest).
    pub residual: f64,
}

/// The rest pose for given joint angles and loads.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StaticEquilibrium {
    /// Joint angles and the rest body tilt φ.
    pub pose: Pose,
    /// δ (m).
    pub body_offset: f64,
    /// Eq. 6 at the rest pose.
    pub geometry: SwingGeometry,
    /// Eq. 7's terms at the rest pose.
    pub torques: BalanceTorques,
    /// Static stiffness dτ/dδ (N·m per m of body offset) at fixed joints: the restoring
    /// torque per unit offset (positive = restoring).
    pub offset_stiffness: f64,
    /// −dτ/dφ (N·m/rad): the restoring torque per radian of body tilt (positive = stable).
    pub tilt_stiffness: f64,
}

/// θ1* for δ = 0 and how it moves with the rear-arm pitch and the loads.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ZeroOffsetSolution {
    /// θ1* (rad).
    pub forearm_pitch: f64,
    /// Body tilt at the zero-offset pose (rad): φ = γ(θ1*).
    pub body_tilt: f64,
    /// dθ1*/dθ5 (rad/rad); the feedforward rate is θ̇1* = (dθ1*/dθ5)·θ̇5.
    pub d_forearm_d_rear: f64,
    /// dθ1*/dF_w (rad/N).
    pub d_forearm_d_wind: f64,
    /// dθ1*/dM_f (rad/(N·m)).
    pub d_forearm_d_friction: f64,
    /// Newton iterations used (a bracketing fallback adds its own).
    pub iterations: usize,
}

/// Partial derivatives of the net torque τ(θ1, θ5, φ) (N·m per rad or per N).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct TorquePartials {
    value: f64,
    d_forearm: f64,
    d_rear: f64,
    d_tilt: f64,
    d_wind: f64,
}

/// Convergence tolerance on angles (rad) for the root finders.
const ANGLE_TOL: f64 = 1e-13;
/// Newton iterations before the bracketing fallback takes over.
const NEWTON_MAX: usize = 16;
/// Iterations of the safeguarded bracketing solver.
const BRACKET_MAX: usize = 200;

fn finite(quantity: &'static str, value: f64) -> Result<(), StaticsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(StaticsError::NonFinite { quantity, value })
    }
}

fn within(quantity: &'static str, value: f64, min: f64, max: f64) -> Result<(), StaticsError> {
    finite(quantity, value)?;
    if value < min || value > max {
        Err(StaticsError::OutOfRange {
            quantity,
            value,
            min,
            max,
        })
    } else {
        Ok(())
    }
}

/// Wraps an angle to (−π, π].
fn wrap(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// Safeguarded Newton on a bracket [lo, hi] with f(lo)·f(hi) ≤ 0: a Newton step is taken
/// when it stays inside the bracket, else bisection. `f` returns (value, derivative).
fn bracketed_newton(
    solver: &'static str,
    mut f: impl FnMut(f64) -> (f64, f64),
    mut lo: f64,
    mut hi: f64,
    f_lo: f64,
    x0: f64,
    tol: f64,
) -> Result<(f64, usize), StaticsError> {
    let rising = f_lo < 0.0;
    let mut x = if x0 > lo && x0 < hi {
        x0
    } else {
        0.5 * (lo + hi)
    };
    let mut last = (0.0, 0.0);
    for it in 1..=BRACKET_MAX {
        let (v, d) = f(x);
        last = (v, d);
        if v == 0.0 {
            return Ok((x, it));
        }
        if (v < 0.0) == rising {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - v / d;
        let next = if d != 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if fabs(next - x) <= tol || hi - lo <= tol {
            return Ok((next, it));
        }
        x = next;
    }
    Err(StaticsError::NoConvergence {
        solver,
        iterations: BRACKET_MAX,
        residual: last.0,
    })
}

impl Robot {
    /// l8 (m): box centre B to the line O at forearm pitch θ1 (Eq. 6, law of cosines in OAB:
    /// l8² = l1² + l6² − 2·l1·l6·cos(π − θ1)).
    pub fn box_distance(&self, forearm_pitch: f64) -> f64 {
        let (l1, l6) = (self.box_arm_length, self.forearm_length);
        sqrt(l1 * l1 + l6 * l6 + 2.0 * l1 * l6 * cos(forearm_pitch))
    }

    /// γ (rad): signed angle at B from the box's up axis to the line, clockwise positive
    /// (atan2 form). Eq. 6's arccos gives |γ| only, which is the wrong branch for θ1 < 0.
    pub fn box_line_angle(&self, forearm_pitch: f64) -> f64 {
        let (l1, l6) = (self.box_arm_length, self.forearm_length);
        atan2(l6 * sin(forearm_pitch), l1 + l6 * cos(forearm_pitch))
    }

    /// dγ/dθ1 = l6·(l6 + l1 cos θ1) / l8².
    fn box_line_angle_slope(&self, forearm_pitch: f64) -> f64 {
        let (l1, l6) = (self.box_arm_length, self.forearm_length);
        let l8 = self.box_distance(forearm_pitch);
        l6 * (l6 + l1 * cos(forearm_pitch)) / (l8 * l8)
    }

    /// Swing geometry (paper Eq. 6, signed): β, φ, l8, l9, l10, l11 from θ1, θ5 and δ.
    pub fn swing_geometry(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        body_offset: f64,
    ) -> Result<SwingGeometry, StaticsError> {
        finite("forearm_pitch", forearm_pitch)?;
        finite("rear_pitch", rear_pitch)?;
        finite("body_offset", body_offset)?;
        let l8 = self.box_distance(forearm_pitch);
        if fabs(body_offset) > l8 {
            return Err(StaticsError::OffsetBeyondReach {
                body_offset,
                box_distance: l8,
            });
        }
        let beta = asin(body_offset / l8);
        let gamma = self.box_line_angle(forearm_pitch);
        Ok(self.geometry_at(forearm_pitch, rear_pitch, gamma - beta, beta, gamma, l8))
    }

    fn geometry_at(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        body_tilt: f64,
        swing_angle: f64,
        box_line_angle: f64,
        box_distance: f64,
    ) -> SwingGeometry {
        let s1 = sin(forearm_pitch - body_tilt);
        let s5 = sin(rear_pitch - body_tilt);
        let l6 = self.forearm_length;
        SwingGeometry {
            swing_angle,
            body_tilt,
            box_line_angle,
            box_distance,
            forearm_lever: self.forearm_centroid_from_line * s1,
            rear_arm_lever: self.rear_arm_centroid * s5 - l6 * s1,
            rear_wheel_lever: self.rear_wheel_distance * s5 - l6 * s1,
        }
    }

    /// Eq. 7's torque terms for a geometry, body offset and loads.
    fn balance_torques(&self, g: &SwingGeometry, body_offset: f64, loads: Loads) -> BalanceTorques {
        let grav = self.gravity;
        let m1 = self.box_mass * grav * body_offset;
        let m2 = self.forearm_mass * grav * g.forearm_lever;
        let m3 = self.rear_arm_mass * grav * g.rear_arm_lever;
        let m5 = self.rear_wheel_mass * grav * g.rear_wheel_lever;
        let wind = loads.wind_force
            * (g.box_distance * cos(g.swing_angle) + loads.wind_lever * cos(g.body_tilt));
        BalanceTorques {
            box_gravity: m1,
            forearm_gravity: m2,
            rear_arm_gravity: m3,
            rear_wheel_gravity: m5,
            wind,
            friction: loads.friction_torque,
            residual: m1 + m2 + loads.friction_torque - m3 - m5 - wind,
        }
    }

    /// K1 = l6·(m1 + m3 + m5) + m2·l7 and K5 = m3·l3 + m5·l5 (kg·m).
    fn moment_constants(&self) -> (f64, f64) {
        let k1 = self.forearm_length * (self.box_mass + self.rear_arm_mass + self.rear_wheel_mass)
            + self.forearm_mass * self.forearm_centroid_from_line;
        let k5 = self.rear_arm_mass * self.rear_arm_centroid
            + self.rear_wheel_mass * self.rear_wheel_distance;
        (k1, k5)
    }

    /// Net counter-clockwise torque about the line and its partial derivatives.
    fn torque_partials(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        body_tilt: f64,
        loads: Loads,
    ) -> TorquePartials {
        let Loads {
            wind_force,
            friction_torque,
            wind_lever,
        } = loads;
        let (k1, k5) = self.moment_constants();
        let g = self.gravity;
        let (l1, l6) = (self.box_arm_length, self.forearm_length);
        let (s1, c1) = (
            sin(forearm_pitch - body_tilt),
            cos(forearm_pitch - body_tilt),
        );
        let (s5, c5) = (sin(rear_pitch - body_tilt), cos(rear_pitch - body_tilt));
        let (sp, cp) = (sin(body_tilt), cos(body_tilt));
        let box_arm = l1 + wind_lever;
        // Wind lever arm: −(height of the wind's point of action) = l6 cos(θ1−φ) + (l1+lever) cos φ.
        let wind_arm = l6 * c1 + box_arm * cp;
        TorquePartials {
            value: -g * (-k1 * s1 + k5 * s5 + self.box_mass * l1 * sp) - wind_force * wind_arm
                + friction_torque,
            d_forearm: g * k1 * c1 + wind_force * l6 * s1,
            d_rear: -g * k5 * c5,
            d_tilt: -g * (k1 * c1 - k5 * c5 + self.box_mass * l1 * cp)
                - wind_force * (l6 * s1 - box_arm * sp),
            d_wind: -wind_arm,
        }
    }

    /// Net counter-clockwise torque about the line (N·m) at a pose under wind and friction:
    /// gravity + wind + friction. Zero at rest.
    pub fn net_torque(&self, pose: &Pose, loads: Loads) -> f64 {
        self.torque_partials(pose.forearm_pitch, pose.rear_pitch, pose.body_tilt, loads)
            .value
    }

    /// The inputs of a forward statics solve: both joints within their limits, finite loads.
    fn check_pose_and_loads(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        loads: Loads,
    ) -> Result<(), StaticsError> {
        within(
            "forearm_pitch",
            forearm_pitch,
            self.forearm_pitch_min,
            self.forearm_pitch_max,
        )?;
        self.check_rear(rear_pitch)?;
        loads.check()
    }

    fn check_rear(&self, rear_pitch: f64) -> Result<(), StaticsError> {
        within(
            "rear_pitch",
            rear_pitch,
            self.rear_pitch_min,
            self.rear_pitch_max,
        )
    }

    /// The rest pose (forward statics): body tilt φ and body offset δ for forearm pitch θ1,
    /// rear-arm pitch θ5 (rad) and the [`Loads`]: wind force F_w (N, positive = tailwind)
    /// acting `wind_lever` metres below the box centre, and friction torque M_f (N·m,
    /// counter-clockwise positive, the paper's f_max·r). Closed form on the stable branch
    /// (dτ/dφ < 0).
    pub fn static_equilibrium(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        loads: Loads,
    ) -> Result<StaticEquilibrium, StaticsError> {
        self.check_pose_and_loads(forearm_pitch, rear_pitch, loads)?;
        // τ(φ) = P cos φ + Q sin φ + M_f, read off the partials at φ = 0 (τ − M_f = P) and
        // dτ/dφ at φ = 0 (= Q).
        let frictionless = Loads {
            friction_torque: 0.0,
            ..loads
        };
        let at0 = self.torque_partials(forearm_pitch, rear_pitch, 0.0, frictionless);
        let (p, q) = (at0.value, at0.d_tilt);
        let amplitude = hypot(p, q);
        if fabs(loads.friction_torque) >= amplitude || amplitude.is_nan() {
            return Err(StaticsError::NoEquilibrium {
                friction_torque: loads.friction_torque,
                max_restoring: amplitude,
            });
        }
        let body_tilt = wrap(atan2(q, p) + acos(-loads.friction_torque / amplitude));
        Ok(self.equilibrium_at(forearm_pitch, rear_pitch, body_tilt, loads))
    }

    fn equilibrium_at(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        body_tilt: f64,
        loads: Loads,
    ) -> StaticEquilibrium {
        let pose = Pose {
            forearm_pitch,
            rear_pitch,
            body_tilt,
        };
        let (l1, l6) = (self.box_arm_length, self.forearm_length);
        // δ = −x_B = l6 sin(θ1 − φ) − l1 sin φ.
        let body_offset = l6 * sin(forearm_pitch - body_tilt) - l1 * sin(body_tilt);
        let l8 = self.box_distance(forearm_pitch);
        let gamma = self.box_line_angle(forearm_pitch);
        let geometry = self.geometry_at(
            forearm_pitch,
            rear_pitch,
            body_tilt,
            wrap(gamma - body_tilt),
            gamma,
            l8,
        );
        let torques = self.balance_torques(&geometry, body_offset, loads);
        let tp = self.torque_partials(forearm_pitch, rear_pitch, body_tilt, loads);
        // dδ/dφ = −l6 cos(θ1 − φ) − l1 cos φ = y_B.
        let d_offset_d_tilt = -l6 * cos(forearm_pitch - body_tilt) - l1 * cos(body_tilt);
        StaticEquilibrium {
            pose,
            body_offset,
            geometry,
            torques,
            offset_stiffness: tp.d_tilt / d_offset_d_tilt,
            tilt_stiffness: -tp.d_tilt,
        }
    }

    /// The paper's route to δ: Eq. 9 (with the signed Eq. 6) is implicit in δ; this solves
    /// it with a safeguarded Newton on the bracket −l8 < δ < l8 (box below the line). Gives
    /// the same rest pose as [`Robot::static_equilibrium`], by a different path.
    pub fn solve_offset_implicit(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        loads: Loads,
    ) -> Result<StaticEquilibrium, StaticsError> {
        self.check_pose_and_loads(forearm_pitch, rear_pitch, loads)?;
        let l8 = self.box_distance(forearm_pitch);
        let gamma = self.box_line_angle(forearm_pitch);
        // Residual of Eq. 8 as a function of δ, and its derivative through φ = γ − asin(δ/l8).
        let residual = |delta: f64| -> (f64, f64) {
            let beta = asin(delta / l8);
            let tilt = gamma - beta;
            let g = self.geometry_at(forearm_pitch, rear_pitch, tilt, beta, gamma, l8);
            let t = self.balance_torques(&g, delta, loads);
            let tp = self.torque_partials(forearm_pitch, rear_pitch, tilt, loads);
            let d_tilt_d_delta = -1.0 / sqrt(l8 * l8 - delta * delta);
            (t.residual, tp.d_tilt * d_tilt_d_delta)
        };
        let edge = l8 * (1.0 - 1e-12);
        let (lo, hi) = (residual(-edge).0, residual(edge).0);
        if lo > 0.0 || hi < 0.0 {
            return Err(StaticsError::NoBracket {
                residual_low: lo,
                residual_high: hi,
                box_distance: l8,
            });
        }
        let (delta, _) =
            bracketed_newton("Eq. 9 offset solver", residual, -edge, edge, lo, 0.0, 1e-15)?;
        let tilt = gamma - asin(delta / l8);
        Ok(self.equilibrium_at(forearm_pitch, rear_pitch, tilt, loads))
    }

    /// Net torque at the zero-offset pose φ = γ(θ1) as a function of θ1, with its total
    /// derivative d/dθ1 and the partials it needs.
    fn zero_offset_residual(
        &self,
        forearm_pitch: f64,
        rear_pitch: f64,
        loads: Loads,
    ) -> (TorquePartials, f64, f64) {
        let tilt = self.box_line_angle(forearm_pitch);
        let tp = self.torque_partials(forearm_pitch, rear_pitch, tilt, loads);
        let total = tp.d_forearm + tp.d_tilt * self.box_line_angle_slope(forearm_pitch);
        (tp, total, tilt)
    }

    /// θ1* (rad): the forearm pitch that puts the box centre straight below the line (δ = 0)
    /// for rear-arm pitch θ5 (rad) and the [`Loads`]: wind force F_w (N, tailwind positive)
    /// acting `wind_lever` m below the box centre, and friction torque M_f (N·m,
    /// counter-clockwise positive).
    /// Warm-started Newton from `initial_guess` (pass the previous sample's θ1*) with exact
    /// derivatives, falling back to a bracketing search within the forearm's joint limits
    /// (a guess outside the limits starts from the nearer limit). No allocation; `no_std`.
    pub fn forearm_pitch_for_zero_offset(
        &self,
        rear_pitch: f64,
        loads: Loads,
        initial_guess: f64,
    ) -> Result<f64, StaticsError> {
        self.zero_offset_solution(rear_pitch, loads, initial_guess)
            .map(|s| s.forearm_pitch)
    }

    /// As [`Robot::forearm_pitch_for_zero_offset`], with the sensitivities of θ1*
    /// (implicit function theorem on τ(θ1, θ5, γ(θ1)) = 0).
    pub fn zero_offset_solution(
        &self,
        rear_pitch: f64,
        loads: Loads,
        initial_guess: f64,
    ) -> Result<ZeroOffsetSolution, StaticsError> {
        self.check_rear(rear_pitch)?;
        loads.check()?;
        finite("initial_guess", initial_guess)?;
        let (lo, hi) = (self.forearm_pitch_min, self.forearm_pitch_max);
        let f = |x: f64| {
            let (tp, d, _) = self.zero_offset_residual(x, rear_pitch, loads);
            (tp.value, d)
        };
        let mut x = initial_guess.clamp(lo, hi);
        let mut iterations = 0;
        let mut solved = None;
        // Newton, accepted only while it stays within the limits and keeps converging.
        let (mut v, mut d) = f(x);
        while iterations < NEWTON_MAX {
            iterations += 1;
            if d == 0.0 || !d.is_finite() {
                break;
            }
            let step = v / d;
            let next = x - step;
            if !(lo..=hi).contains(&next) {
                break;
            }
            let (nv, nd) = f(next);
            if fabs(nv) > fabs(v) && fabs(step) > 1e-9 {
                break;
            }
            x = next;
            (v, d) = (nv, nd);
            if fabs(step) <= ANGLE_TOL {
                solved = Some(x);
                break;
            }
        }
        let x = match solved {
            Some(x) => x,
            None => {
                let (v_lo, v_hi) = (f(lo).0, f(hi).0);
                if (v_lo > 0.0) == (v_hi > 0.0) {
                    return Err(StaticsError::ZeroOffsetOutOfReach {
                        min: lo,
                        max: hi,
                        residual_at_min: v_lo,
                        residual_at_max: v_hi,
                    });
                }
                let (root, its) =
                    bracketed_newton("zero-offset solver", f, lo, hi, v_lo, x, ANGLE_TOL)?;
                iterations += its;
                root
            }
        };
        let (tp, total, tilt) = self.zero_offset_residual(x, rear_pitch, loads);
        if tp.d_tilt >= 0.0 || tp.d_tilt.is_nan() {
            return Err(StaticsError::Unstable { forearm_pitch: x });
        }
        Ok(ZeroOffsetSolution {
            forearm_pitch: x,
            body_tilt: tilt,
            d_forearm_d_rear: -tp.d_rear / total,
            d_forearm_d_wind: -tp.d_wind / total,
            d_forearm_d_friction: -1.0 / total,
            iterations,
        })
    }

    /// Position of the control box centre B relative to the line (m) for a pose.
    pub fn box_centre(&self, pose: &Pose) -> Vec2 {
        self.centroids(pose).control_box
    }
}
