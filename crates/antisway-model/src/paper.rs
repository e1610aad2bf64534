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

/// δ (m) from the paper's Eq. 11 exactly as printed: its rounded constants (0.401, 0.207,
/// 0.058, 0.34, 56.115, 122.834, 10/1127) and its unsigned arccos, with the cut-off tail
/// restored as + (F_w·l8·cos β − f_max·r)·10/1127. Solved for δ by bisection.
///
/// Not a model function: it exists to show the trap (≈ 9.8 mm of false offset at the
/// symmetric pose, and the wrong sign of φ's arccos part for θ1 < 0).
pub fn printed_eq11_offset(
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
    let l8 = sqrt(0.401 + 0.207 * c1);
    let arg = ((0.207 * c1 + 0.058) / (0.34 * l8)).clamp(-1.0, 1.0);
    let gamma = acos(arg);
    // Residual m1·g·δ − (the rest), in N·m like the paper's Eq. 10.
    let residual = |delta: f64| {
        let beta = asin((delta / l8).clamp(-1.0, 1.0));
        let tilt = gamma - beta;
        let rhs = 56.115 * sin(rear_pitch - tilt) - 122.834 * sin(forearm_pitch - tilt)
            + wind_force * l8 * cos(beta)
            - friction_torque;
        112.7 * delta - rhs
    };
    let (mut lo, mut hi) = (-l8, l8);
    let (r_lo, r_hi) = (residual(lo), residual(hi));
    if (r_lo > 0.0) == (r_hi > 0.0) {
        return Err(StaticsError::NoBracket {
            residual_low: r_lo,
            residual_high: r_hi,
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
