//! The paper's printed numbers for the moment balance (Eq. 10–11), computed from a robot's
//! parameters, next to the values the paper prints — and the paper's Eq. 11 evaluated with
//! its rounded print, to show why the model never uses it.

use crate::math::{acos, asin, cos, sin, sqrt};
use crate::statics::StaticsError;
use crate::Robot;

/// One coefficient of Eq. 10–11: what it is, the formula in the paper's symbols, its value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficient {
    /// Where it appears and what it multiplies.
    pub role: &'static str,
    /// The formula in the paper's symbols.
    pub formula: &'static str,
    /// The value (SI: N, m, m², N·m, 1/N).
    pub value: f64,
    /// Decimals the paper prints.
    pub printed_decimals: u32,
}

/// Number of coefficients in [`coefficients`].
pub const COEFFICIENT_COUNT: usize = 14;

/// The values printed in the paper's Eq. 10–11, in the order of [`coefficients`].
pub const PRINTED: [f64; COEFFICIENT_COUNT] = [
    119.56,
    24.5,
    112.7,
    34.957,
    0.33,
    0.68,
    0.61,
    0.401,
    0.207,
    0.058,
    0.34,
    56.115,
    122.834,
    10.0 / 1127.0,
];

/// Eq. 10–11's coefficients computed from the robot's parameters.
pub fn coefficients(r: &Robot) -> [Coefficient; COEFFICIENT_COUNT] {
    let g = r.gravity;
    let (l1, l3, l5, l6, l7) = (
        r.box_arm_length,
        r.rear_arm_centroid,
        r.rear_wheel_distance,
        r.forearm_length,
        r.forearm_centroid_from_line,
    );
    let (m1, m2, m3, m5) = (
        r.box_mass,
        r.forearm_mass,
        r.rear_arm_mass,
        r.rear_wheel_mass,
    );
    let c = |role, formula, value, printed_decimals| Coefficient {
        role,
        formula,
        value,
        printed_decimals,
    };
    [
        c("Eq. 10: rear-arm weight", "m3·g", m3 * g, 2),
        c("Eq. 10: rear-wheel weight", "m5·g", m5 * g, 1),
        c("Eq. 10: box weight (× δ)", "m1·g", m1 * g, 1),
        c("Eq. 10: forearm moment", "m2·g·l7", m2 * g * l7, 3),
        c("Eq. 10: rear-arm centroid", "l3", l3, 2),
        c("Eq. 10: rear-wheel distance", "l5", l5, 2),
        c("Eq. 10: forearm length", "l6", l6, 2),
        c("Eq. 10: l8² constant", "l1² + l6²", l1 * l1 + l6 * l6, 3),
        c(
            "Eq. 10: l8² and arccos cos θ1 term",
            "2·l1·l6",
            2.0 * l1 * l6,
            3,
        ),
        c(
            "Eq. 10: arccos numerator constant",
            "2·l1²",
            2.0 * l1 * l1,
            3,
        ),
        c("Eq. 10: arccos denominator", "2·l1", 2.0 * l1, 2),
        c(
            "Eq. 11: sin(θ5 − φ) coefficient",
            "g·(m3·l3 + m5·l5)",
            g * (m3 * l3 + m5 * l5),
            3,
        ),
        c(
            "Eq. 11: sin(θ1 − φ) coefficient",
            "g·(l6·(m3 + m5) + m2·l7)",
            g * (l6 * (m3 + m5) + m2 * l7),
            3,
        ),
        c(
            "Eq. 11: leading factor 10/1127",
            "1/(m1·g)",
            1.0 / (m1 * g),
            6,
        ),
    ]
}

/// The numbers in Eq. 11's closed-up form:
/// m1·g·δ = rear·sin(θ5 − φ) − fore·sin(θ1 − φ) + F_w·l8·cos β − f_max·r, with
/// l8 = √(l8_const + l8_cos·cos θ1), φ = ±arccos((l8_cos·cos θ1 + num_const)/(den·l8)) − β.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eq11Constants {
    pub box_weight: f64,
    pub rear: f64,
    pub fore: f64,
    pub l8_const: f64,
    pub l8_cos: f64,
    pub num_const: f64,
    pub den: f64,
}

impl Eq11Constants {
    /// As printed in the paper (rounded).
    pub const PRINTED: Eq11Constants = Eq11Constants {
        box_weight: 112.7,
        rear: 56.115,
        fore: 122.834,
        l8_const: 0.401,
        l8_cos: 0.207,
        num_const: 0.058,
        den: 0.34,
    };

    /// Computed from a robot's parameters (unrounded).
    pub fn from_robot(r: &Robot) -> Self {
        let g = r.gravity;
        let (l1, l6) = (r.box_arm_length, r.forearm_length);
        Eq11Constants {
            box_weight: r.box_mass * g,
            rear: g
                * (r.rear_arm_mass * r.rear_arm_centroid
                    + r.rear_wheel_mass * r.rear_wheel_distance),
            fore: g
                * (l6 * (r.rear_arm_mass + r.rear_wheel_mass)
                    + r.forearm_mass * r.forearm_centroid_from_line),
            l8_const: l1 * l1 + l6 * l6,
            l8_cos: 2.0 * l1 * l6,
            num_const: 2.0 * l1 * l1,
            den: 2.0 * l1,
        }
    }
}

/// δ (m) from the paper's Eq. 11 (its cut-off tail restored as + F_w·l8·cos β − f_max·r),
/// solved by bisection, with the given constants and with the paper's unsigned arccos
/// (`signed_arccos = false`) or the sign of θ1 restored (`true`, which equals the model).
///
/// Not a model function: it exists to show the traps — the printed, rounded constants put
/// ≈ 9.8 mm of false offset at the symmetric pose, and the unsigned arccos takes the wrong
/// branch for θ1 < 0.
pub fn eq11_offset(
    c: &Eq11Constants,
    signed_arccos: bool,
    forearm_pitch: f64,
    rear_pitch: f64,
    wind_force: f64,
    friction_torque: f64,
) -> Result<f64, StaticsError> {
    for (quantity, value) in [
        ("forearm_pitch", forearm_pitch),
        ("rear_pitch", rear_pitch),
        ("wind_force", wind_force),
        ("friction_torque", friction_torque),
    ] {
        if !value.is_finite() {
            return Err(StaticsError::NonFinite { quantity, value });
        }
    }
    let c1 = cos(forearm_pitch);
    let l8 = sqrt(c.l8_const + c.l8_cos * c1);
    let arg = ((c.l8_cos * c1 + c.num_const) / (c.den * l8)).clamp(-1.0, 1.0);
    let mut gamma = acos(arg);
    if signed_arccos && forearm_pitch < 0.0 {
        gamma = -gamma;
    }
    // Residual m1·g·δ − (the rest), in N·m like the paper's Eq. 10.
    let residual = |delta: f64| {
        let beta = asin((delta / l8).clamp(-1.0, 1.0));
        let tilt = gamma - beta;
        let rhs = c.rear * sin(rear_pitch - tilt) - c.fore * sin(forearm_pitch - tilt)
            + wind_force * l8 * cos(beta)
            - friction_torque;
        c.box_weight * delta - rhs
    };
    let (mut lo, mut hi) = (-l8, l8);
    let (r_lo, r_hi) = (residual(lo), residual(hi));
    if (r_lo > 0.0) == (r_hi > 0.0) {
        return Err(StaticsError::NoBracket {
            residual_low: r_lo,
            residual_high: r_hi,
            box_distance: l8,
        });
    }
    let rising = r_lo < 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (residual(mid) < 0.0) == rising {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-15 {
            break;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// δ (m) from Eq. 11 exactly as printed: rounded constants and unsigned arccos.
pub fn printed_eq11_offset(
    forearm_pitch: f64,
    rear_pitch: f64,
    wind_force: f64,
    friction_torque: f64,
) -> Result<f64, StaticsError> {
    eq11_offset(
        &Eq11Constants::PRINTED,
        false,
        forearm_pitch,
        rear_pitch,
        wind_force,
        friction_torque,
    )
}
