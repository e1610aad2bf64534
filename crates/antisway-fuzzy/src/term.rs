//! Membership functions ("terms" in fuzzylite's vocabulary).
//!
//! Parameter order follows fuzzylite (e.g. `Gaussian { mean, sigma }`); the MATLAB `.fis`
//! reader/writer translates MATLAB's orders (`gaussmf [sigma c]`, `gbellmf [a b c]`, ...).

use crate::math;
use alloc::string::String;
use alloc::vec::Vec;

/// A membership function μ(x) ∈ [0, 1] (Sugeno `Constant`/`Linear` give a crisp value instead).
#[derive(Clone, Debug, PartialEq)]
pub enum Membership {
    /// Triangle with feet `a`, `c` and peak `b` (MATLAB `trimf [a b c]`).
    Triangle { a: f64, b: f64, c: f64 },
    /// Trapezoid with feet `a`, `d` and shoulders `b`, `c` (MATLAB `trapmf [a b c d]`).
    Trapezoid { a: f64, b: f64, c: f64, d: f64 },
    /// exp(−(x − mean)² / (2 σ²)) (MATLAB `gaussmf [sigma mean]`).
    Gaussian { mean: f64, sigma: f64 },
    /// Left Gaussian flank below `mean_left`, 1 between, right flank above `mean_right`
    /// (MATLAB `gauss2mf [sigma_left mean_left sigma_right mean_right]`, fuzzylite `GaussianProduct`).
    Gaussian2 {
        mean_left: f64,
        sigma_left: f64,
        mean_right: f64,
        sigma_right: f64,
    },
    /// Generalized bell 1 / (1 + |(x − center)/width|^(2·slope)) (MATLAB `gbellmf [width slope center]`).
    Bell { center: f64, width: f64, slope: f64 },
    /// 1 / (1 + exp(−slope·(x − inflection))) (MATLAB `sigmf [slope inflection]`).
    Sigmoid { inflection: f64, slope: f64 },
    /// Smooth step from 0 at `start` to 1 at `end` (MATLAB `smf [start end]`).
    SShape { start: f64, end: f64 },
    /// Smooth step from 1 at `start` to 0 at `end` (MATLAB `zmf [start end]`).
    ZShape { start: f64, end: f64 },
    /// S-shape rising over [a, b] times Z-shape falling over [c, d] (MATLAB `pimf [a b c d]`).
    PiShape { a: f64, b: f64, c: f64, d: f64 },
    /// Sugeno constant output (also a flat membership in Mamdani systems).
    Constant { value: f64 },
    /// Sugeno linear output: Σ `coefficients[i]`·`input[i]` + `coefficients[n]` (constant last).
    Linear { coefficients: Vec<f64> },
}

/// A named membership function of a variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Term {
    pub name: String,
    pub membership: Membership,
}

impl Term {
    pub fn new(name: impl Into<String>, membership: Membership) -> Self {
        Term {
            name: name.into(),
            membership,
        }
    }
}

fn s_shape(x: f64, start: f64, end: f64) -> f64 {
    if start >= end {
        // Degenerate: a step at the midpoint (MATLAB's smf behaves the same way).
        return if x >= 0.5 * (start + end) { 1.0 } else { 0.0 };
    }
    let mid = 0.5 * (start + end);
    if x <= start {
        0.0
    } else if x <= mid {
        let t = (x - start) / (end - start);
        2.0 * t * t
    } else if x < end {
        let t = (x - end) / (end - start);
        1.0 - 2.0 * t * t
    } else {
        1.0
    }
}

impl Membership {
    /// μ(x). For `Linear` this returns NaN-free 0: a linear term needs the inputs, see
    /// [`Membership::crisp_value`].
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            Membership::Triangle { a, b, c } => {
                if x < a || x > c {
                    0.0
                } else if x == b {
                    1.0
                } else if x < b {
                    (x - a) / (b - a)
                } else {
                    (c - x) / (c - b)
                }
            }
            Membership::Trapezoid { a, b, c, d } => {
                if x < a || x > d {
                    0.0
                } else if x < b {
                    (x - a) / (b - a)
                } else if x <= c {
                    1.0
                } else if x < d {
                    (d - x) / (d - c)
                } else {
                    0.0
                }
            }
            Membership::Gaussian { mean, sigma } => {
                let z = x - mean;
                math::exp(-(z * z) / (2.0 * sigma * sigma))
            }
            Membership::Gaussian2 {
                mean_left,
                sigma_left,
                mean_right,
                sigma_right,
            } => {
                let left = if x < mean_left {
                    let z = x - mean_left;
                    math::exp(-(z * z) / (2.0 * sigma_left * sigma_left))
                } else {
                    1.0
                };
                let right = if x > mean_right {
                    let z = x - mean_right;
                    math::exp(-(z * z) / (2.0 * sigma_right * sigma_right))
                } else {
                    1.0
                };
                left * right
            }
            Membership::Bell {
                center,
                width,
                slope,
            } => 1.0 / (1.0 + math::pow(math::abs((x - center) / width), 2.0 * slope)),
            Membership::Sigmoid { inflection, slope } => {
                1.0 / (1.0 + math::exp(-slope * (x - inflection)))
            }
            Membership::SShape { start, end } => s_shape(x, start, end),
            Membership::ZShape { start, end } => 1.0 - s_shape(x, start, end),
            Membership::PiShape { a, b, c, d } => s_shape(x, a, b) * (1.0 - s_shape(x, c, d)),
            Membership::Constant { value } => value,
            Membership::Linear { .. } => 0.0,
        }
    }

    /// The crisp value of a Sugeno term given the (clamped) inputs. [`crate::Engine::new`]
    /// refuses other shapes on Sugeno outputs; for them this is μ(0), meaningless.
    pub fn crisp_value(&self, inputs: &[f64]) -> f64 {
        match self {
            Membership::Constant { value } => *value,
            Membership::Linear { coefficients } => {
                let n = inputs.len().min(coefficients.len());
                let mut z = coefficients.get(inputs.len()).copied().unwrap_or(0.0);
                for i in 0..n {
                    z += coefficients[i] * inputs[i];
                }
                z
            }
            other => other.eval(0.0),
        }
    }

    /// Piecewise linear with corners at [`Membership::corners`]: the exact centroid applies.
    pub fn is_piecewise_linear(&self) -> bool {
        matches!(
            self,
            Membership::Triangle { .. }
                | Membership::Trapezoid { .. }
                | Membership::Constant { .. }
        )
    }

    /// The x positions where a piecewise-linear term changes slope (empty otherwise).
    pub fn corners(&self) -> [Option<f64>; 4] {
        match *self {
            Membership::Triangle { a, b, c } => [Some(a), Some(b), Some(c), None],
            Membership::Trapezoid { a, b, c, d } => [Some(a), Some(b), Some(c), Some(d)],
            _ => [None; 4],
        }
    }

    /// Where μ = 1 (the peak, or the top of a trapezoid-like shape), for shapes that have a
    /// bounded one; `None` for monotone shapes (sigmoid, S, Z) and Sugeno terms.
    pub fn core(&self) -> Option<(f64, f64)> {
        let span = |a: f64, b: f64| Some((a.min(b), a.max(b)));
        match *self {
            Membership::Triangle { b, .. } => Some((b, b)),
            Membership::Trapezoid { b, c, .. } => span(b, c),
            Membership::Gaussian { mean, .. } => Some((mean, mean)),
            Membership::Gaussian2 {
                mean_left,
                mean_right,
                ..
            } => span(mean_left, mean_right),
            Membership::Bell { center, .. } => Some((center, center)),
            Membership::PiShape { b, c, .. } => span(b, c),
            Membership::Sigmoid { .. }
            | Membership::SShape { .. }
            | Membership::ZShape { .. }
            | Membership::Constant { .. }
            | Membership::Linear { .. } => None,
        }
    }

    /// The MATLAB-style name of the shape (also used in error messages).
    pub fn kind(&self) -> &'static str {
        match self {
            Membership::Triangle { .. } => "Triangle",
            Membership::Trapezoid { .. } => "Trapezoid",
            Membership::Gaussian { .. } => "Gaussian",
            Membership::Gaussian2 { .. } => "GaussianProduct",
            Membership::Bell { .. } => "Bell",
            Membership::Sigmoid { .. } => "Sigmoid",
            Membership::SShape { .. } => "SShape",
            Membership::ZShape { .. } => "ZShape",
            Membership::PiShape { .. } => "PiShape",
            Membership::Constant { .. } => "Constant",
            Membership::Linear { .. } => "Linear",
        }
    }

    /// Checks the parameters describe a usable shape; returns what is wrong otherwise.
    pub fn validate(&self) -> Result<(), &'static str> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            Membership::Triangle { a, b, c } => {
                if !finite(&[a, b, c]) {
                    Err("triangle parameters must be finite")
                } else if !(a <= b && b <= c) || a == c {
                    Err("triangle needs a <= b <= c and a < c")
                } else {
                    Ok(())
                }
            }
            Membership::Trapezoid { a, b, c, d } => {
                if !finite(&[a, b, c, d]) {
                    Err("trapezoid parameters must be finite")
                } else if !(a <= b && b <= c && c <= d) || a == d {
                    Err("trapezoid needs a <= b <= c <= d and a < d")
                } else {
                    Ok(())
                }
            }
            Membership::Gaussian { mean, sigma } => {
                if !finite(&[mean, sigma]) || sigma <= 0.0 {
                    Err("gaussian needs a finite mean and sigma > 0")
                } else if !variance_ok(sigma) {
                    Err(SIGMA_SCALE)
                } else {
                    Ok(())
                }
            }
            Membership::Gaussian2 {
                mean_left,
                sigma_left,
                mean_right,
                sigma_right,
            } => {
                if !finite(&[mean_left, sigma_left, mean_right, sigma_right])
                    || sigma_left <= 0.0
                    || sigma_right <= 0.0
                {
                    Err("gaussian2 needs finite means and sigmas > 0")
                } else if !(variance_ok(sigma_left) && variance_ok(sigma_right)) {
                    Err(SIGMA_SCALE)
                } else {
                    Ok(())
                }
            }
            Membership::Bell {
                center,
                width,
                slope,
            } => {
                if !finite(&[center, width, slope]) || width == 0.0 {
                    Err("bell needs finite parameters and width != 0")
                } else {
                    Ok(())
                }
            }
            Membership::Sigmoid { inflection, slope } => {
                if finite(&[inflection, slope]) {
                    Ok(())
                } else {
                    Err("sigmoid parameters must be finite")
                }
            }
            Membership::SShape { start, end } | Membership::ZShape { start, end } => {
                if finite(&[start, end]) {
                    Ok(())
                } else {
                    Err("S/Z shape parameters must be finite")
                }
            }
            Membership::PiShape { a, b, c, d } => {
                if finite(&[a, b, c, d]) {
                    Ok(())
                } else {
                    Err("pi shape parameters must be finite")
                }
            }
            Membership::Constant { value } => {
                if value.is_finite() {
                    Ok(())
                } else {
                    Err("constant must be finite")
                }
            }
            Membership::Linear { ref coefficients } => {
                if finite(coefficients) {
                    Ok(())
                } else {
                    Err("linear coefficients must be finite")
                }
            }
        }
    }
}

/// 2σ² is what μ divides by: it must be a normal, finite f64 (σ = 1e-200 squares to 0 and
/// every μ would be NaN).
fn variance_ok(sigma: f64) -> bool {
    (2.0 * sigma * sigma).is_normal()
}

const SIGMA_SCALE: &str =
    "gaussian sigma must be between about 1e-154 and 1e154 in size (2·sigma² must be a normal f64: smaller underflows to 0, larger overflows)";

/// A number for messages: shortest round-trip form, scientific notation for very large or
/// small magnitudes (so 1e300 is not printed as 301 digits).
#[derive(Clone, Copy, Debug)]
pub struct Compact(pub f64);

impl core::fmt::Display for Compact {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let v = self.0;
        if v != 0.0 && v.is_finite() && (libm::fabs(v) < 1e-5 || libm::fabs(v) >= 1e15) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// [`Compact`] of a field, for `thiserror` messages.
pub(crate) fn compact(v: &f64) -> Compact {
    Compact(*v)
}

/// `[a b c]`: parameters as a file gave them, for error messages.
pub(crate) fn bracketed(p: &[f64]) -> alloc::string::String {
    let mut s = alloc::string::String::from("[");
    for (i, v) in p.iter().enumerate() {
        if i > 0 {
            s.push(' ');
        }
        let _ = core::fmt::Write::write_fmt(&mut s, format_args!("{}", Compact(*v)));
    }
    s.push(']');
    s
}
