//! The environment: wind force on the robot and the wheel–line friction limit, both as
//! functions of time that are fixed when the model is built (random parts are drawn
//! once from the scenario's seed and tabulated, so a step costs a table look-up).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A function of time sampled on a uniform grid, linearly interpolated, held at the ends.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    t0: f64,
    dt: f64,
    /// 1 / dt (a multiplication per look-up instead of a division).
    inv_dt: f64,
    values: Vec<f64>,
}

impl Table {
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.at_grid(self.grid(t))
    }

    /// t on the table's grid: (t − t0)/dt.
    #[inline(always)]
    fn grid(&self, t: f64) -> f64 {
        (t - self.t0) * self.inv_dt
    }

    /// A cursor for reading the table at times that mostly increase (see [`TableWalk`]).
    pub fn walk(&self) -> TableWalk<'_> {
        TableWalk {
            table: self,
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            base: 0.0,
            start: 0.0,
            rise: 0.0,
        }
    }

    /// The value at `x` on the grid.
    #[inline(always)]
    fn at_grid(&self, x: f64) -> f64 {
        match self.cell(x) {
            Ok((i, base)) => self.values[i] + (x - base) * (self.values[i + 1] - self.values[i]),
            Err(held) => held,
        }
    }

    /// The interval between grid points that `x` lies in, as its start i and i as f64; or,
    /// before the first point (and at it) or from the last one on, the value held there.
    #[inline(always)]
    fn cell(&self, x: f64) -> Result<(usize, f64), f64> {
        if x <= 0.0 {
            return Err(self.values[0]);
        }
        // x > 0 (or NaN): truncated through i64, as `x as usize` would (up to a saturation
        // far past the table's end), without the unsigned conversions' extra instructions.
        let k = x as i64;
        let i = k as usize;
        if i + 1 >= self.values.len() {
            return Err(*self.values.last().unwrap());
        }
        Ok((i, k as f64))
    }
}

/// [`Table::at`] at times that mostly increase, with the same operations: the last interval
/// between grid points is kept with its values, so that a time still inside it needs no
/// index, no bounds check and no integer conversion.
#[derive(Clone, Debug)]
pub struct TableWalk<'a> {
    table: &'a Table,
    /// The kept interval: x in [lo, hi) (lo > 0 for the first, where x ≤ 0 is held at the
    /// first value), its start i as f64, values[i] and values[i + 1] − values[i]. Empty
    /// (lo > hi) at first.
    lo: f64,
    hi: f64,
    base: f64,
    start: f64,
    rise: f64,
}

impl TableWalk<'_> {
    /// The table's value at t (the bits of [`Table::at`]).
    #[inline(always)]
    pub fn at(&mut self, t: f64) -> f64 {
        let x = self.table.grid(t);
        if x >= self.lo && x < self.hi {
            return self.start + (x - self.base) * self.rise;
        }
        self.move_to(x)
    }

    /// [`Table::at`] on the grid, keeping x's interval if it is between two grid points.
    #[inline]
    fn move_to(&mut self, x: f64) -> f64 {
        let (i, base) = match self.table.cell(x) {
            Ok(c) => c,
            Err(held) => return held,
        };
        let v = &self.table.values;
        self.base = base;
        self.lo = if i == 0 { f64::from_bits(1) } else { base };
        self.hi = base + 1.0;
        self.start = v[i];
        self.rise = v[i + 1] - v[i];
        self.start + (x - base) * self.rise
    }
}

/// A stationary Gauss–Markov (first-order, exponentially correlated) process with unit
/// variance, sampled exactly on a grid of spacing `dt` with correlation time `tau`.
fn gauss_markov(rng: &mut ChaCha8Rng, n: usize, dt: f64, tau: f64) -> Vec<f64> {
    let a = (-dt / tau).exp();
    let b = (1.0 - a * a).sqrt();
    let mut x: f64 = StandardNormal.sample(rng);
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        v.push(x);
        let w: f64 = StandardNormal.sample(rng);
        x = a * x + b * w;
    }
    v
}

/// Independent random streams for the parts of one scenario (same seed → same bits).
pub(crate) fn stream(seed: u64, which: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(which);
    r
}

/// Shape of the wind in time.
#[derive(Clone, Debug, PartialEq)]
pub enum WindShape {
    /// On from `start` for `duration` seconds with raised-cosine edges of `edge` seconds
    /// (0: a step, as the paper's Simulink source).
    Window {
        start: f64,
        duration: f64,
        edge: f64,
    },
    /// A fan's fan-shaped field crossed by the robot: speed ∝ cos²(π/2·(t − centre)/half_width)
    /// within ±half_width of `centre`, zero outside.
    Fan { centre: f64, half_width: f64 },
}

impl WindShape {
    /// Envelope of the wind speed in [0, 1].
    #[inline]
    pub fn speed_envelope(&self, t: f64) -> f64 {
        match *self {
            WindShape::Window {
                start,
                duration,
                edge,
            } => {
                let end = start + duration;
                if t < start || t >= end + edge {
                    0.0
                } else if edge > 0.0 && t < start + edge {
                    let s = (t - start) / edge;
                    // Force ∝ V²: the speed ramps with the square root of a raised cosine,
                    // so the *force* edge is the raised cosine.
                    (0.5 - 0.5 * (core::f64::consts::PI * s).cos()).sqrt()
                } else if t < end {
                    1.0
                } else {
                    let s = (t - end) / edge;
                    (0.5 + 0.5 * (core::f64::consts::PI * s).cos()).sqrt()
                }
            }
            WindShape::Fan { centre, half_width } => {
                let x = (t - centre) / half_width;
                if x.abs() >= 1.0 {
                    0.0
                } else {
                    (0.5 * core::f64::consts::PI * x).cos().powi(2)
                }
            }
        }
    }
}

/// The wind force on the robot (N, positive = tailwind, pushing the box towards +δ).
#[derive(Clone, Debug, PartialEq)]
pub struct Wind {
    /// +1 tail, −1 head, 0 none.
    pub sign: f64,
    pub shape: WindShape,
    /// Peak speed V (m/s) at envelope 1 (for a force given directly, V = √(2F/ρA)).
    pub speed: f64,
    /// ½ρA (kg/m) times the effective force factor.
    pub drag: f64,
    /// Turbulent speed fluctuation (m/s), already scaled by the intensity; None if off.
    pub turbulence: Option<Table>,
    /// Application point above the box centre along the box's up axis (m).
    pub height_above_box: f64,
    /// A discrete 1 − cos gust added to the speed: (amplitude m/s, start s, duration s).
    pub gust: Option<(f64, f64, f64)>,
}

impl Wind {
    pub fn none() -> Self {
        Wind {
            sign: 0.0,
            shape: WindShape::Window {
                start: 0.0,
                duration: 0.0,
                edge: 0.0,
            },
            speed: 0.0,
            drag: 0.0,
            turbulence: None,
            height_above_box: 0.0,
            gust: None,
        }
    }

    /// Builds the turbulence table: a Dryden longitudinal gust (first-order filter of
    /// white noise, correlation time L/V) with standard deviation `intensity`·V,
    /// sampled every 10 ms over `duration`.
    pub fn dryden(
        seed: u64,
        duration: f64,
        speed: f64,
        intensity: f64,
        length_scale: f64,
    ) -> Option<Table> {
        if intensity <= 0.0 || speed <= 0.0 {
            return None;
        }
        let dt = 0.01;
        let n = (duration / dt).ceil() as usize + 2;
        let tau = length_scale / speed;
        let mut rng = stream(seed, 1);
        let sigma = intensity * speed;
        let values = gauss_markov(&mut rng, n, dt, tau)
            .into_iter()
            .map(|x| sigma * x)
            .collect();
        Some(Table {
            t0: 0.0,
            dt,
            inv_dt: 1.0 / dt,
            values,
        })
    }

    /// A span (on, off) outside which the force is 0.0 at every t (t < on or t >= off):
    /// the window's envelope and the gust are both off there, by the same comparisons as
    /// [`Wind::force`]'s. The fan's field: (−∞, ∞), none known. (A NaN bound claims nothing.)
    pub fn calm_outside(&self) -> (f64, f64) {
        let (mut on, mut off) = match self.shape {
            WindShape::Window {
                start,
                duration,
                edge,
            } => (start, start + duration + edge),
            WindShape::Fan { .. } => return (f64::NEG_INFINITY, f64::INFINITY),
        };
        if let Some((_, t0, dur)) = self.gust {
            if t0 < on {
                on = t0;
            }
            if t0 + dur > off {
                off = t0 + dur;
            }
        }
        (on, off)
    }

    /// Force (N) at time t.
    #[inline(always)]
    pub fn force(&self, t: f64) -> f64 {
        self.force_by(t, |tb, t| tb.at(t))
    }

    /// [`Wind::force`] with the turbulence table read by `turbulence` (its value at t).
    #[inline(always)]
    pub fn force_by(&self, t: f64, turbulence: impl FnOnce(&Table, f64) -> f64) -> f64 {
        if self.sign == 0.0 {
            return 0.0;
        }
        let env = self.shape.speed_envelope(t);
        let mut v = 0.0;
        if env != 0.0 {
            v = self.speed;
            if let Some(tb) = &self.turbulence {
                v += turbulence(tb, t);
            }
            v *= env;
        }
        if let Some((a, t0, dur)) = self.gust {
            if t >= t0 && t < t0 + dur {
                v += 0.5 * a * (1.0 - (2.0 * core::f64::consts::PI * (t - t0) / dur).cos());
            }
        }
        if v == 0.0 {
            return 0.0;
        }
        self.sign * self.drag * v * v.abs()
    }
}

/// The wheel–line friction limit along the crossing.
#[derive(Clone, Debug, PartialEq)]
pub struct Friction {
    /// Static (breakaway) torque limit f_max·r (N·m), mean along the line.
    pub static_torque: f64,
    /// Kinetic (sliding) torque (N·m), scaled along the line like the static one.
    pub kinetic_torque: f64,
    /// Viscous torque per forearm angular slip rate (N·m·s/rad).
    pub viscous: f64,
    /// Multiplicative profile of the limit in time (the wheel's position along the line
    /// advances with the crossing); None: constant.
    pub profile: Option<Table>,
}

impl Friction {
    /// A seeded along-line profile: factor = exp(σ·ξ(x) − σ²/2) with ξ a unit Gauss–Markov
    /// process along the line of correlation length `length` (m), x = speed·t. The
    /// lognormal keeps the factor positive and its mean 1.
    pub fn profile(
        seed: u64,
        duration: f64,
        variation: f64,
        length: f64,
        speed: f64,
    ) -> Option<Table> {
        if variation <= 0.0 {
            return None;
        }
        let dx = length / 10.0;
        let dt = dx / speed;
        let n = (duration / dt).ceil() as usize + 2;
        let mut rng = stream(seed, 2);
        let values = gauss_markov(&mut rng, n, dx, length)
            .into_iter()
            .map(|x| (variation * x - 0.5 * variation * variation).exp())
            .collect();
        Some(Table {
            t0: 0.0,
            dt,
            inv_dt: 1.0 / dt,
            values,
        })
    }

    #[inline]
    pub fn factor(&self, t: f64) -> f64 {
        match &self.profile {
            Some(tb) => tb.at(t),
            None => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_is_a_step_or_a_smooth_ramp() {
        let s = WindShape::Window {
            start: 15.0,
            duration: 10.0,
            edge: 0.0,
        };
        assert_eq!(s.speed_envelope(14.999), 0.0);
        assert_eq!(s.speed_envelope(15.0), 1.0);
        assert_eq!(s.speed_envelope(24.999), 1.0);
        assert_eq!(s.speed_envelope(25.0), 0.0);
        let r = WindShape::Window {
            start: 15.0,
            duration: 10.0,
            edge: 1.0,
        };
        assert!((r.speed_envelope(15.5).powi(2) - 0.5).abs() < 1e-12);
        assert!((r.speed_envelope(25.5).powi(2) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn paper_fan_force_is_10_29_newton() {
        // Eq. 12 with V = 10 m/s, A = 0.168 m², ρ = 1.225 kg/m³.
        let w = Wind {
            sign: 1.0,
            shape: WindShape::Fan {
                centre: 20.0,
                half_width: 10.0,
            },
            speed: 10.0,
            drag: 0.5 * 1.225 * 0.168,
            turbulence: None,
            height_above_box: 0.0,
            gust: None,
        };
        assert!((w.force(20.0) - 10.29).abs() < 1e-9);
        // a 1 − cos gust of 2 m/s over 4 s from 40 s: peak at 42 s, 12 m/s → ½ρA·144
        let g = Wind {
            gust: Some((2.0, 40.0, 4.0)),
            shape: WindShape::Window {
                start: 0.0,
                duration: 100.0,
                edge: 0.0,
            },
            ..w.clone()
        };
        assert!((g.force(42.0) - 0.5 * 1.225 * 0.168 * 144.0).abs() < 1e-9);
        assert!((g.force(39.0) - 10.29).abs() < 1e-9);
        assert_eq!(w.force(31.0), 0.0);
    }

    #[test]
    fn turbulence_has_the_asked_intensity_and_is_seeded() {
        let a = Wind::dryden(7, 4000.0, 10.0, 0.1, 20.0).unwrap();
        let b = Wind::dryden(7, 4000.0, 10.0, 0.1, 20.0).unwrap();
        assert_eq!(a, b);
        let n = a.values.len() as f64;
        let mean = a.values.iter().sum::<f64>() / n;
        let sd = (a.values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        assert!((sd - 1.0).abs() < 0.1, "sd {sd}");
        let c = Wind::dryden(8, 4000.0, 10.0, 0.1, 20.0).unwrap();
        assert_ne!(a, c);
    }

    #[test]
    fn the_table_walk_gives_the_tables_bits() {
        let tb = Friction::profile(3, 2.0, 0.2, 0.05, 0.02).unwrap();
        let mut walk = tb.walk();
        let end = tb.t0 + tb.dt * (tb.values.len() - 1) as f64;
        // Increasing times (finer than the grid and across it), grid points, times before
        // and after the table, a step back and NaN.
        let mut ts: Vec<f64> = (0..4000).map(|k| -0.01 + k as f64 * 7.3e-4).collect();
        ts.extend((0..tb.values.len()).map(|i| tb.t0 + i as f64 * tb.dt));
        ts.extend([
            0.0,
            -0.0,
            1e-300,
            end,
            end + 1.0,
            0.3,
            0.1,
            f64::NAN,
            1e300,
            0.2,
        ]);
        for t in ts {
            assert_eq!(walk.at(t).to_bits(), tb.at(t).to_bits(), "t = {t}");
        }
    }

    #[test]
    fn friction_profile_has_mean_one() {
        let p = Friction::profile(3, 20000.0, 0.2, 0.05, 0.02).unwrap();
        let n = p.values.len() as f64;
        let mean = p.values.iter().sum::<f64>() / n;
        assert!((mean - 1.0).abs() < 0.02, "mean {mean}");
        assert!(p.values.iter().all(|&v| v > 0.0));
    }
}
