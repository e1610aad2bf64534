//! Joint trajectories: piecewise polynomials of degree ≤ 5 with exact derivatives.
//!
//! The built-in crossing plan uses minimum-jerk (quintic) moves: position, rate and
//! acceleration are continuous (C²) and the rate and acceleration are zero at both
//! ends of every move. A user trajectory (CSV) is a natural cubic spline (C², like
//! Adams' CUBSPL) through the given samples — of the angle itself, or of the rate,
//! which is then integrated exactly (the angle is a quartic per segment).

use crate::dynamics::JointState;
use crate::SimError;

/// A piecewise polynomial y(t) = Σ cₖ (t − tᵢ)ᵏ on [tᵢ, tᵢ₊₁]; constant outside the knots.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    knots: Vec<f64>,
    coeffs: Vec<[f64; 6]>,
}

/// Which stage times a table was made on: start time and control period (as bits), plant
/// steps per period, periods.
pub(crate) type GridKey = (u64, u64, usize, usize);

/// θ5, θ̇5, θ̈5, sin θ5, cos θ5 at a run's stage times.
pub(crate) type RearTable = std::sync::Arc<Vec<[f64; 5]>>;

/// The last few tables made, by trajectory and grid. A sweep builds one model per sample,
/// each with its own copy of the same plan: they all share one table. A table is a pure
/// function of its trajectory and grid, so which thread made it does not change a bit.
static REAR_TABLES: std::sync::Mutex<Vec<(Trajectory, GridKey, RearTable)>> =
    std::sync::Mutex::new(Vec::new());

/// Tables kept (≈ 3.3 MB each for a 41 s run at 1 kHz).
const REAR_TABLES_KEPT: usize = 4;

impl Trajectory {
    /// This trajectory's table on the grid `key`: a kept one, or made by `build` (which
    /// must be a function of the trajectory and `key` alone, as `sim::Schedule`'s is). Out of
    /// line, like `Schedule::build`, so that a profile shows its cost under its name.
    #[inline(never)]
    pub(crate) fn table(&self, key: GridKey, build: impl FnOnce() -> Vec<[f64; 5]>) -> RearTable {
        if let Ok(kept) = REAR_TABLES.lock() {
            if let Some((_, _, t)) = kept.iter().find(|(tr, k, _)| *k == key && tr == self) {
                return t.clone();
            }
        }
        let t = std::sync::Arc::new(build());
        if let Ok(mut kept) = REAR_TABLES.lock() {
            if !kept.iter().any(|(tr, k, _)| *k == key && tr == self) {
                if kept.len() >= REAR_TABLES_KEPT {
                    kept.remove(0);
                }
                kept.push((self.clone(), key, t.clone()));
            }
        }
        t
    }
}

impl Trajectory {
    /// Holds `value` for all time.
    pub fn constant(value: f64) -> Self {
        Trajectory {
            knots: vec![0.0, 1.0],
            coeffs: vec![[value, 0.0, 0.0, 0.0, 0.0, 0.0]],
        }
    }

    /// A sequence of minimum-jerk moves: `(start, end, target)` each, in time order,
    /// starting from `initial`. Between moves the angle is held.
    pub fn moves(initial: f64, moves: &[(f64, f64, f64)]) -> Result<Self, SimError> {
        let mut knots = vec![];
        let mut coeffs = vec![];
        let mut y = initial;
        for (i, &(t0, t1, target)) in moves.iter().enumerate() {
            begin_move(i, (t0, t1, target), y, &mut knots, &mut coeffs)?;
            let d = target - y;
            let tt = t1 - t0;
            coeffs.push([
                y,
                0.0,
                0.0,
                10.0 * d / tt.powi(3),
                -15.0 * d / tt.powi(4),
                6.0 * d / tt.powi(5),
            ]);
            knots.push(t1);
            y = target;
        }
        if knots.is_empty() {
            return Ok(Self::constant(initial));
        }
        Ok(Trajectory { knots, coeffs })
    }

    /// A sequence of moves `(start, end, target)` with a trapezoidal speed profile whose
    /// corners are smoothed over `ramp` seconds (speed follows 3s² − 2s³ on each ramp), so
    /// the angle is C²: the shape of joint speed data as the paper feeds Adams' CUBSPL.
    pub fn trapezoid_moves(
        initial: f64,
        moves: &[(f64, f64, f64)],
        ramp: f64,
    ) -> Result<Self, SimError> {
        let mut knots: Vec<f64> = vec![];
        let mut coeffs = vec![];
        let mut y = initial;
        for (i, &(t0, t1, target)) in moves.iter().enumerate() {
            begin_move(i, (t0, t1, target), y, &mut knots, &mut coeffs)?;
            let tt = t1 - t0;
            if !(ramp > 0.0 && ramp <= 0.5 * tt) {
                return Err(SimError::invalid(
                    "plan.ramp_time",
                    format!(
                        "must be > 0 and at most half of every move ({} s), got {ramp} s",
                        0.5 * tt
                    ),
                ));
            }
            let v = (target - y) / (tt - ramp);
            let (c3, c4) = (v / (ramp * ramp), -v / (2.0 * ramp * ramp * ramp));
            // speed-up ramp
            coeffs.push([y, 0.0, 0.0, c3, c4, 0.0]);
            knots.push(t0 + ramp);
            let ya = y + 0.5 * v * ramp;
            if tt > 2.0 * ramp {
                coeffs.push([ya, v, 0.0, 0.0, 0.0, 0.0]);
                knots.push(t1 - ramp);
            }
            let yb = ya + v * (tt - 2.0 * ramp);
            // slow-down ramp
            coeffs.push([yb, v, 0.0, -c3, -c4, 0.0]);
            knots.push(t1);
            y = target;
        }
        if knots.is_empty() {
            return Ok(Self::constant(initial));
        }
        Ok(Trajectory { knots, coeffs })
    }

    /// Natural cubic spline through (tᵢ, yᵢ). Times must be strictly increasing.
    pub fn cubic_spline(t: &[f64], y: &[f64]) -> Result<Self, SimError> {
        let n = t.len();
        if n < 2 || y.len() != n {
            return Err(SimError::invalid(
                "trajectory",
                "needs at least two samples",
            ));
        }
        let mut m = vec![0.0; n]; // second derivatives
        if n > 2 {
            // Thomas algorithm on the tridiagonal system for interior second derivatives.
            let mut cp = vec![0.0; n];
            let mut dp = vec![0.0; n];
            for i in 1..n - 1 {
                let h0 = t[i] - t[i - 1];
                let h1 = t[i + 1] - t[i];
                let a = h0;
                let b = 2.0 * (h0 + h1);
                let c = h1;
                let r = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
                let denom = b - a * cp[i - 1];
                cp[i] = c / denom;
                dp[i] = (r - a * dp[i - 1]) / denom;
            }
            for i in (1..n - 1).rev() {
                m[i] = dp[i] - cp[i] * m[i + 1];
            }
        }
        let mut coeffs = Vec::with_capacity(n - 1);
        for i in 0..n - 1 {
            let h = t[i + 1] - t[i];
            let b = (y[i + 1] - y[i]) / h - h * (2.0 * m[i] + m[i + 1]) / 6.0;
            coeffs.push([y[i], b, m[i] / 2.0, (m[i + 1] - m[i]) / (6.0 * h), 0.0, 0.0]);
        }
        Ok(Trajectory {
            knots: t.to_vec(),
            coeffs,
        })
    }

    /// The exact integral of this trajectory from its first knot, plus `initial`
    /// (for trajectories given as rates). Outside the knots the rate is taken as zero.
    pub fn integrated(&self, initial: f64) -> Self {
        let mut acc = initial;
        let mut coeffs = Vec::with_capacity(self.coeffs.len());
        for (i, c) in self.coeffs.iter().enumerate() {
            let mut ic = [acc, 0.0, 0.0, 0.0, 0.0, 0.0];
            for k in 0..5 {
                ic[k + 1] = c[k] / (k as f64 + 1.0);
            }
            let h = self.knots[i + 1] - self.knots[i];
            acc = poly(&ic, h).0;
            coeffs.push(ic);
        }
        Trajectory {
            knots: self.knots.clone(),
            coeffs,
        }
    }

    /// Angle, rate and acceleration at `t`. `hint` caches the segment index between calls.
    #[inline(always)]
    pub fn eval(&self, t: f64, hint: &mut usize) -> JointState {
        // The common case inline (the event searches call this a few times per event): `t`
        // strictly inside the hinted segment, where `eval_anywhere` gives the same numbers.
        let i = *hint;
        if i + 1 < self.knots.len() && self.knots[i] < t && t < self.knots[i + 1] {
            if let Some(c) = self.coeffs.get(i) {
                let (v, d1, d2) = poly(c, t - self.knots[i]);
                return JointState {
                    angle: v,
                    rate: d1,
                    accel: d2,
                };
            }
        }
        self.eval_anywhere(t, hint)
    }

    /// [`Trajectory::eval`] at any `t`: the ends held, the segment searched if not hinted.
    #[inline(never)]
    fn eval_anywhere(&self, t: f64, hint: &mut usize) -> JointState {
        let n = self.coeffs.len();
        if t <= self.knots[0] {
            return JointState {
                angle: self.coeffs[0][0],
                rate: 0.0,
                accel: 0.0,
            };
        }
        if t >= self.knots[n] {
            let (v, _, _) = poly(&self.coeffs[n - 1], self.knots[n] - self.knots[n - 1]);
            return JointState {
                angle: v,
                rate: 0.0,
                accel: 0.0,
            };
        }
        let mut i = (*hint).min(n - 1);
        if !(self.knots[i] <= t && t < self.knots[i + 1]) {
            if i + 1 < n && self.knots[i + 1] <= t && t < self.knots[i + 2] {
                i += 1;
            } else {
                // binary search: knots[i] <= t < knots[i+1] (saturating: a NaN t, which a
                // run whose state went non-finite asks for, finds no knot and takes the first
                // piece instead of overflowing)
                i = self.knots.partition_point(|&k| k <= t).saturating_sub(1);
                i = i.min(n - 1);
            }
            *hint = i;
        }
        let (v, d1, d2) = poly(&self.coeffs[i], t - self.knots[i]);
        JointState {
            angle: v,
            rate: d1,
            accel: d2,
        }
    }

    /// First and last knot (s).
    pub fn time_span(&self) -> (f64, f64) {
        (self.knots[0], *self.knots.last().unwrap())
    }

    /// Largest and smallest value (sampled at 1000 points per segment).
    pub fn range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (i, c) in self.coeffs.iter().enumerate() {
            let h = self.knots[i + 1] - self.knots[i];
            for k in 0..=1000 {
                let v = poly(c, h * k as f64 / 1000.0).0;
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }

    /// First sampled time (s) at which the value leaves [lo, hi], with that value
    /// (same 1000 points per segment as [`Trajectory::range`]).
    pub fn first_outside(&self, lo: f64, hi: f64) -> Option<(f64, f64)> {
        for (i, c) in self.coeffs.iter().enumerate() {
            let h = self.knots[i + 1] - self.knots[i];
            for k in 0..=1000 {
                let u = h * k as f64 / 1000.0;
                let v = poly(c, u).0;
                if !(lo..=hi).contains(&v) {
                    return Some((self.knots[i] + u, v));
                }
            }
        }
        None
    }
}

/// Value, first and second derivative of Σ cₖ uᵏ (Horner).
#[inline]
/// Checks move `i` of a plan (finite, start < end, after the previous move) and opens it:
/// the first knot, or a hold at `y` from the previous move's end to this one's start.
fn begin_move(
    i: usize,
    (t0, t1, target): (f64, f64, f64),
    y: f64,
    knots: &mut Vec<f64>,
    coeffs: &mut Vec<[f64; 6]>,
) -> Result<(), SimError> {
    if !(t0.is_finite() && t1.is_finite() && target.is_finite()) {
        return Err(SimError::invalid(
            "plan",
            format!("move {i}: times and target must be finite"),
        ));
    }
    let last = knots.last().copied().unwrap_or(f64::NEG_INFINITY);
    if t1 <= t0 || t0 < last {
        return Err(SimError::invalid(
            "plan",
            format!("move {i}: needs start < end and no overlap with the previous move (start {t0} s, end {t1} s)"),
        ));
    }
    if knots.is_empty() {
        knots.push(t0);
    } else if t0 > last {
        coeffs.push([y, 0.0, 0.0, 0.0, 0.0, 0.0]);
        knots.push(t0);
    }
    Ok(())
}

fn poly(c: &[f64; 6], u: f64) -> (f64, f64, f64) {
    let v = c[0] + u * (c[1] + u * (c[2] + u * (c[3] + u * (c[4] + u * c[5]))));
    let d1 = c[1] + u * (2.0 * c[2] + u * (3.0 * c[3] + u * (4.0 * c[4] + u * 5.0 * c[5])));
    let d2 = 2.0 * c[2] + u * (6.0 * c[3] + u * (12.0 * c[4] + u * 20.0 * c[5]));
    (v, d1, d2)
}

/// What a trajectory CSV gives for the rear-arm pitch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CsvQuantity {
    /// Column `rear_pitch` (rad).
    Angle,
    /// Column `rear_rate` (rad/s), integrated from `initial` rad.
    Rate,
}

/// Reads a rear-arm trajectory from CSV text with a header `time,rear_pitch` (rad) or
/// `time,rear_rate` (rad/s). Times (s) must be finite and strictly increasing.
pub fn rear_trajectory_from_csv(
    text: &str,
    initial: f64,
) -> Result<(Trajectory, CsvQuantity), SimError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| SimError::invalid("trajectory", format!("cannot read the CSV header: {e}")))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let found = headers.iter().collect::<Vec<_>>().join(",");
    if let Some(twice) = headers
        .iter()
        .enumerate()
        .find_map(|(i, h)| headers.iter().take(i).any(|g| g == h).then_some(h))
    {
        return Err(SimError::invalid(
            "trajectory",
            format!("the CSV header names `{twice}` twice (header: {found}); keep one such column"),
        ));
    }
    let t_col = col("time").ok_or_else(|| {
        SimError::invalid(
            "trajectory",
            format!(
                "the CSV header needs a `time` column (s), separated by commas; found: {found}"
            ),
        )
    })?;
    let (v_col, q) = match (col("rear_pitch"), col("rear_rate")) {
        (Some(c), None) => (c, CsvQuantity::Angle),
        (None, Some(c)) => (c, CsvQuantity::Rate),
        (Some(_), Some(_)) => {
            return Err(SimError::invalid(
                "trajectory",
                "give either `rear_pitch` (rad) or `rear_rate` (rad/s), not both",
            ))
        }
        (None, None) => {
            return Err(SimError::invalid(
                "trajectory",
                "the CSV header needs a `rear_pitch` (rad) or `rear_rate` (rad/s) column",
            ))
        }
    };
    let mut ts = vec![];
    let mut ys = vec![];
    for (i, rec) in rdr.records().enumerate() {
        // Row numbers as a spreadsheet shows them: the header is row 1.
        let row = i + 2;
        let rec = rec.map_err(|e| SimError::invalid("trajectory", format!("row {row}: {e}")))?;
        let get = |c: usize, name: &str| -> Result<f64, SimError> {
            let s = rec.get(c).unwrap_or("");
            let v: f64 = s.parse().map_err(|_| {
                SimError::invalid(
                    "trajectory",
                    format!("row {row}: `{name}` = {s:?} is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(SimError::invalid(
                    "trajectory",
                    format!("row {row}: `{name}` must be finite, got {s}"),
                ));
            }
            Ok(v)
        };
        let t = get(t_col, "time")?;
        let y = get(v_col, headers.get(v_col).unwrap_or(""))?;
        if let Some(&last) = ts.last() {
            if t <= last {
                return Err(SimError::invalid(
                    "trajectory",
                    format!("row {row}: time {t} s is not after the previous row's {last} s (times must increase strictly)"),
                ));
            }
        }
        ts.push(t);
        ys.push(y);
    }
    if ts.len() < 2 {
        return Err(SimError::invalid(
            "trajectory",
            "needs at least two data rows",
        ));
    }
    let spline = Trajectory::cubic_spline(&ts, &ys)?;
    Ok(match q {
        CsvQuantity::Angle => (spline, q),
        CsvQuantity::Rate => (spline.integrated(initial), q),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NaN time (asked for by a run whose state went non-finite) gives a value, not an
    /// overflow panic in the segment search, whatever segment the hint points at.
    #[test]
    fn a_nan_time_does_not_panic() {
        let tr = Trajectory::moves(0.0, &[(5.0, 22.0, 0.2), (22.0, 35.0, 0.0)]).unwrap();
        for mut hint in [0, 1, 3, 1000] {
            let _ = tr.eval(f64::NAN, &mut hint);
        }
    }

    #[test]
    fn minimum_jerk_move_is_c2_and_reaches_target() {
        let tr = Trajectory::moves(0.0, &[(5.0, 22.0, 0.2), (22.0, 35.0, 0.0)]).unwrap();
        let mut h = 0;
        let at = |t: f64, h: &mut usize| tr.eval(t, h);
        assert!((at(22.0, &mut h).angle - 0.2).abs() < 1e-12);
        assert_eq!(at(1.0, &mut h).angle, 0.0);
        assert!(at(40.0, &mut h).angle.abs() < 1e-12);
        for &k in &[5.0, 22.0, 35.0] {
            let a = at(k - 1e-9, &mut h);
            let b = at(k + 1e-9, &mut h);
            assert!((a.rate - b.rate).abs() < 1e-8 && (a.accel - b.accel).abs() < 1e-6);
        }
        // derivatives are exact: compare with central differences
        let e = 1e-5;
        let d = (at(10.0 + e, &mut h).angle - at(10.0 - e, &mut h).angle) / (2.0 * e);
        assert!((d - at(10.0, &mut h).rate).abs() < 1e-9);
        let d2 = (at(10.0 + e, &mut h).rate - at(10.0 - e, &mut h).rate) / (2.0 * e);
        assert!((d2 - at(10.0, &mut h).accel).abs() < 1e-8);
    }

    #[test]
    fn trapezoid_move_is_c2_and_reaches_target() {
        let tr =
            Trajectory::trapezoid_moves(0.0, &[(5.0, 22.0, 0.2), (22.0, 35.0, 0.0)], 1.0).unwrap();
        let mut h = 0;
        assert!((tr.eval(22.0, &mut h).angle - 0.2).abs() < 1e-12);
        assert!(tr.eval(40.0, &mut h).angle.abs() < 1e-12);
        // cruise speed 0.2 rad / 16 s
        assert!((tr.eval(12.0, &mut h).rate - 0.0125).abs() < 1e-12);
        for &k in &[5.0, 6.0, 21.0, 22.0, 23.0, 34.0, 35.0] {
            let a = tr.eval(k - 1e-9, &mut h);
            let b = tr.eval(k + 1e-9, &mut h);
            assert!((a.angle - b.angle).abs() < 1e-9, "{k}");
            assert!(
                (a.rate - b.rate).abs() < 1e-8 && (a.accel - b.accel).abs() < 1e-6,
                "{k}"
            );
        }
        assert!(Trajectory::trapezoid_moves(0.0, &[(5.0, 6.0, 0.2)], 0.6).is_err());
    }

    #[test]
    fn spline_interpolates_and_is_c2() {
        let t = [0.0, 1.0, 2.5, 3.0, 5.0];
        let y = [0.0, 0.3, -0.1, 0.2, 0.0];
        let s = Trajectory::cubic_spline(&t, &y).unwrap();
        let mut h = 0;
        for i in 0..t.len() - 1 {
            assert!((s.eval(t[i], &mut h).angle - y[i]).abs() < 1e-12);
        }
        let a = s.eval(2.5 - 1e-9, &mut h);
        let b = s.eval(2.5 + 1e-9, &mut h);
        assert!((a.rate - b.rate).abs() < 1e-7 && (a.accel - b.accel).abs() < 1e-6);
    }

    #[test]
    fn rate_csv_integrates_exactly() {
        // constant rate 0.1 rad/s for 2 s → 0.2 rad
        let (tr, q) =
            rear_trajectory_from_csv("time,rear_rate\n0,0.1\n1,0.1\n2,0.1\n", 0.0).unwrap();
        assert_eq!(q, CsvQuantity::Rate);
        let mut h = 0;
        assert!((tr.eval(1.5, &mut h).angle - 0.15).abs() < 1e-12);
        assert!((tr.eval(3.0, &mut h).angle - 0.2).abs() < 1e-12);
    }

    #[test]
    fn csv_errors_name_the_row() {
        let e = rear_trajectory_from_csv("time,rear_pitch\n0,0\n1,0.1\n1,0.2\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("row 4"), "{e}");
        let e = rear_trajectory_from_csv("time,rear_pitch\n0,0\n1,NaN\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("row 3"), "{e}");
        let e = rear_trajectory_from_csv("t,rear_pitch\n0,0\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("time"), "{e}");
        let e = rear_trajectory_from_csv("time,rear_pitch,time\n0,0,1\n1,0,2\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("names `time` twice"), "{e}");
        let e = rear_trajectory_from_csv("time;rear_pitch\n0;0\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("found: time;rear_pitch"), "{e}");
        let e = rear_trajectory_from_csv("time,rear_pitch\n0,abc\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("not a number"), "{e}");
    }
}
