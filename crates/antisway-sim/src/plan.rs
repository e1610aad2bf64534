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

/// The trapezoid's shortest speed ramp (s): 1 µs, the shortest control period a scenario
/// may have (`scenario::MAX_CONTROL_RATE`); a shorter ramp is a step no run resolves, and
/// below ≈ 1e-100 s its coefficients v/ramp² and v/ramp³ overflow.
pub const MIN_RAMP_TIME: f64 = 1e-6;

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
            // (A ramp of 1e-300 s passed `ramp > 0` and made v/ramp² infinite: θ5 was NaN.)
            if !(ramp >= MIN_RAMP_TIME && ramp <= 0.5 * tt) {
                return Err(SimError::invalid(
                    "plan.ramp_time",
                    format!(
                        "must be at least {} s (1 µs, the shortest control period) and at most half of every move ({} s), got {} s",
                        crate::readable_number(MIN_RAMP_TIME, None),
                        crate::readable_number(0.5 * tt, None),
                        crate::readable_number(ramp, None)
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

/// Smallest spacing of a trajectory CSV's times (s): the shortest control period (a 1 MHz
/// control rate). Closer samples made the spline's slopes overflow (two rows 1e-320 s apart
/// gave θ5 = ∞ and a message about NaN).
pub const MIN_CSV_SPACING: f64 = 1e-6;

/// Largest |rate| of a `rear_rate` column (rad/s): the servo speed ceiling
/// (`servo.max_speed`). A rate of 1e308 rad/s integrated to ∞.
pub const MAX_CSV_RATE: f64 = 1e3;

/// Reads a rear-arm trajectory from CSV text with a header `time,rear_pitch` (rad) or
/// `time,rear_rate` (rad/s). Times (s) must be finite, at least 0 (the run's start), at most
/// a year, and strictly increasing, at least [`MIN_CSV_SPACING`] apart; angles within ±π (no
/// robot's joint goes further), rates within ±[`MAX_CSV_RATE`]. Every other column is refused
/// (an unnamed one is allowed while it is empty: a trailing comma). Errors name the file's
/// line (the header is line 1; `#` comment lines and blank lines count) and column.
pub fn rear_trajectory_from_csv(
    text: &str,
    initial: f64,
) -> Result<(Trajectory, CsvQuantity), SimError> {
    let invalid = |msg: String| SimError::invalid("trajectory", msg);
    let num = |v: f64| antisway_model::Readable(v, None).to_string();
    if text.trim_start_matches('\u{feff}').trim().is_empty() {
        return Err(invalid(
            "the file is empty: it needs a header `time,rear_pitch` (s, rad) or `time,rear_rate` (s, rad/s) and at least two rows of numbers under it".into(),
        ));
    }
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| invalid(format!("cannot read the CSV header: {e}")))?
        .clone();
    // The csv reader counts neither `#` comment lines nor blank ones: its line L is the file's
    // L-th other line (a line numbered from 1).
    let counted: Vec<u64> = text
        .split('\n')
        .enumerate()
        .filter(|(_, l)| {
            let l = l.strip_suffix('\r').unwrap_or(l);
            !(l.is_empty() || l.starts_with('#'))
        })
        .map(|(n, _)| n as u64 + 1)
        .collect();
    let file_line = |l: u64| {
        l.checked_sub(1)
            .and_then(|k| counted.get(k as usize).copied())
            .unwrap_or(l)
    };
    let header_line = file_line(headers.position().map_or(1, |p| p.line()));
    let col = |name: &str| headers.iter().position(|h| h == name);
    let found = cut(&headers.iter().collect::<Vec<_>>().join(","), 200);
    if headers.iter().all(str::is_empty) && headers.len() <= 1 {
        return Err(invalid(
            "no header line: the file holds only comment (#) or blank lines; it needs a header `time,rear_pitch` (s, rad) or `time,rear_rate` (s, rad/s) and at least two rows of numbers under it".into(),
        ));
    }
    if let Some(twice) = headers.iter().enumerate().find_map(|(i, h)| {
        headers
            .iter()
            .take(i)
            .any(|g| g == h && !h.is_empty())
            .then_some(h)
    }) {
        return Err(invalid(format!(
            "the CSV header names `{}` twice (header: {found}); keep one such column",
            cut(twice, 60)
        )));
    }
    let t_col = col("time").ok_or_else(|| {
        invalid(format!(
            "the CSV header needs a `time` column (s), separated by commas; found: {found}"
        ))
    })?;
    let (v_col, q) = match (col("rear_pitch"), col("rear_rate")) {
        (Some(c), None) => (c, CsvQuantity::Angle),
        (None, Some(c)) => (c, CsvQuantity::Rate),
        (Some(_), Some(_)) => {
            return Err(invalid(
                "give either `rear_pitch` (rad) or `rear_rate` (rad/s), not both".into(),
            ))
        }
        (None, None) => {
            return Err(invalid(format!(
                "the CSV header needs a `rear_pitch` (rad) or `rear_rate` (rad/s) column; found: {found}"
            )))
        }
    };
    // A column the trajectory does not read would be silently ignored: refuse it. An
    // unnamed column (a trailing comma) is allowed while it stays empty.
    if let Some((c, h)) = headers
        .iter()
        .enumerate()
        .find(|&(c, h)| c != t_col && c != v_col && !h.is_empty())
    {
        return Err(invalid(format!(
            "line {header_line}, column {}: the column `{}` is not read (header: {found}); a trajectory CSV has `time` and one of `rear_pitch` / `rear_rate`: remove it",
            c + 1,
            cut(h, 60)
        )));
    }
    let (v_name, v_unit) = match q {
        CsvQuantity::Angle => ("rear_pitch", "rad"),
        CsvQuantity::Rate => ("rear_rate", "rad/s"),
    };
    let mut ts: Vec<f64> = vec![];
    let mut ys = vec![];
    let mut last_line = header_line;
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| {
            let line = file_line(e.position().map_or(i as u64 + 2, |p| p.line()));
            match e.kind() {
                csv::ErrorKind::UnequalLengths { len, .. } => invalid(format!(
                    "line {line}: {len} value(s), but the header has {} column(s) ({found}); give one value per column, separated by commas (a trailing comma adds one, and so does a decimal comma: write 0.5, not 0,5){}",
                    headers.len(),
                    if text.contains('"') {
                        "; a quote (\") left open takes in the lines after it"
                    } else {
                        ""
                    }
                )),
                _ => invalid(format!("line {line}: {e}")),
            }
        })?;
        let line = file_line(rec.position().map_or(i as u64 + 2, |p| p.line()));
        if let Some((c, s)) = rec
            .iter()
            .enumerate()
            .find(|&(c, s)| c != t_col && c != v_col && !s.is_empty())
        {
            return Err(invalid(format!(
                "line {line}, column {}: the value {:?} stands under an unnamed column (header: {found}); remove it",
                c + 1,
                cut(s, 60)
            )));
        }
        let get = |c: usize, name: &str, unit: &str| -> Result<f64, SimError> {
            let s = rec.get(c).unwrap_or("");
            let at = format!("line {line}, column {} (`{name}`)", c + 1);
            if s.is_empty() {
                return Err(invalid(format!(
                    "{at}: the value is missing; give a number ({unit})"
                )));
            }
            let v: f64 = s.parse().map_err(|_| {
                invalid(format!(
                    "{at}: {:?} is not a number; give a plain number in {unit}, such as 0.25",
                    cut(s, 60)
                ))
            })?;
            if !v.is_finite() {
                return Err(invalid(format!(
                    "{at}: must be a finite number ({unit}), got {}",
                    cut(s, 60)
                )));
            }
            Ok(v)
        };
        let t = get(t_col, "time", "s")?;
        let y = get(v_col, v_name, v_unit)?;
        let at = |c: usize, name: &str| format!("line {line}, column {} (`{name}`)", c + 1);
        if t < 0.0 {
            return Err(invalid(format!(
                "{}: time {} s is before the run starts; times are seconds from the run's start (t = 0): shift them to start at 0 or later",
                at(t_col, "time"),
                num(t)
            )));
        }
        if t > crate::scenario::MAX_TIME {
            return Err(invalid(format!(
                "{}: time {} s is beyond a year ({} s), longer than any run",
                at(t_col, "time"),
                num(t),
                num(crate::scenario::MAX_TIME)
            )));
        }
        if let Some(&last) = ts.last() {
            if t <= last {
                return Err(invalid(format!(
                    "{}: time {} s is not after line {last_line}'s {} s (times must increase strictly)",
                    at(t_col, "time"),
                    num(t),
                    num(last)
                )));
            }
            if t - last < MIN_CSV_SPACING {
                return Err(invalid(format!(
                    "{}: time {} s is only {} s after line {last_line}'s {} s; samples must be at least {} s apart (the shortest control period)",
                    at(t_col, "time"),
                    num(t),
                    num(t - last),
                    num(last),
                    num(MIN_CSV_SPACING)
                )));
            }
        }
        match q {
            CsvQuantity::Angle if y.abs() >= std::f64::consts::PI => {
                return Err(invalid(format!(
                    "{}: {} rad is beyond ±π rad (±180°), outside every robot's rear-pitch range; the column is in radians ({} degrees would be {} rad)",
                    at(v_col, v_name),
                    num(y),
                    num(y),
                    antisway_model::Readable(y.to_radians(), Some(4))
                )));
            }
            CsvQuantity::Rate if y.abs() > MAX_CSV_RATE => {
                return Err(invalid(format!(
                    "{}: {} rad/s is beyond ±{} rad/s, faster than any joint servo; the column is in rad/s ({} degrees/s would be {} rad/s)",
                    at(v_col, v_name),
                    num(y),
                    num(MAX_CSV_RATE),
                    num(y),
                    antisway_model::Readable(y.to_radians(), Some(4))
                )));
            }
            _ => {}
        }
        ts.push(t);
        ys.push(y);
        last_line = line;
    }
    if ts.len() < 2 {
        return Err(invalid(format!(
            "needs at least two rows of numbers under the header, found {}",
            ts.len()
        )));
    }
    let spline = Trajectory::cubic_spline(&ts, &ys)?;
    Ok(match q {
        CsvQuantity::Angle => (spline, q),
        CsvQuantity::Rate => (spline.integrated(initial), q),
    })
}

/// `s` cut to `max` characters for a message (a 10 MB value was quoted back whole).
fn cut(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        None => s.to_string(),
        Some((at, _)) => format!(
            "{}… ({} more characters)",
            &s[..at],
            s[at..].chars().count()
        ),
    }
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
    fn csv_errors_name_the_line() {
        let e = rear_trajectory_from_csv("time,rear_pitch\n0,0\n1,0.1\n1,0.2\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("line 4, column 1"), "{e}");
        let e = rear_trajectory_from_csv("time,rear_pitch\n0,0\n1,NaN\n", 0.0).unwrap_err();
        assert!(
            e.to_string().contains("line 3, column 2 (`rear_pitch`)"),
            "{e}"
        );
        let e = rear_trajectory_from_csv("t,rear_pitch\n0,0\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("time"), "{e}");
        let e = rear_trajectory_from_csv("time,rear_pitch,time\n0,0,1\n1,0,2\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("names `time` twice"), "{e}");
        let e = rear_trajectory_from_csv("time;rear_pitch\n0;0\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("found: time;rear_pitch"), "{e}");
        let e = rear_trajectory_from_csv("time,rear_pitch\n0,abc\n", 0.0).unwrap_err();
        assert!(e.to_string().contains("not a number"), "{e}");
    }

    fn csv_err(text: &str) -> String {
        rear_trajectory_from_csv(text, 0.0).unwrap_err().to_string()
    }

    /// Comment and blank lines count: the line named is the file's (it was the data row's
    /// index, two lines early here).
    #[test]
    fn csv_errors_count_comment_and_blank_lines() {
        let e = csv_err("time,rear_pitch\n0,0\n# a comment\n\n1,NaN\n");
        assert!(e.contains("line 5, column 2"), "{e}");
        let e = csv_err("time,rear_pitch\n0,0\n# c\n0,1\n");
        assert!(
            e.contains("line 4") && e.contains("after line 2's 0 s"),
            "{e}"
        );
    }

    /// A column the trajectory does not read is refused, not silently ignored; an empty
    /// unnamed one (a trailing comma) is allowed.
    #[test]
    fn csv_extra_columns_are_refused() {
        let e = csv_err("time,rear_pitch,extra\n0,0,5\n10,0.1,6\n");
        assert!(
            e.contains("`extra` is not read") && e.contains("column 3"),
            "{e}"
        );
        let e = csv_err("time,rear_pitch,\n0,0,\n10,0.1,7\n");
        assert!(
            e.contains("line 3, column 3") && e.contains("unnamed column"),
            "{e}"
        );
        assert!(rear_trajectory_from_csv("time,rear_pitch,\n0,0,\n10,0.1,\n", 0.0).is_ok());
        let e = csv_err("time,rear_pitch\n0,0,\n10,0.1,\n");
        assert!(
            e.contains("line 2: 3 value(s), but the header has 2"),
            "{e}"
        );
        assert!(!e.contains("record"), "{e}");
    }

    /// A 10 MB value, header or column name is not quoted back whole.
    #[test]
    fn csv_messages_cut_long_values() {
        let long = "z".repeat(10_000_000);
        for text in [
            format!("time,rear_pitch\n0,0\n10,{long}\n"),
            format!("time,{long}\n0,0\n"),
            format!("time,rear_pitch,{long}\n0,0,1\n"),
            format!("time,rear_pitch,\n0,0,{long}\n"),
        ] {
            let e = csv_err(&text);
            assert!(
                e.len() < 1000 && e.contains("more characters"),
                "{}",
                &e[..e.len().min(400)]
            );
        }
    }

    #[test]
    fn csv_empty_and_short_files_say_so() {
        assert!(csv_err("# x\n# y\n").contains("no header line"));
        let e = csv_err("time,rear_pitch\n\"0,0\n10,0.1\n");
        assert!(e.contains("a quote"), "{e}");
        assert!(csv_err("").contains("the file is empty"));
        assert!(csv_err("\u{feff}\n \n").contains("the file is empty"));
        let e = csv_err("time,rear_pitch\n");
        assert!(e.contains("found 0"), "{e}");
        let e = csv_err("time,rear_pitch\n0,0.1\n");
        assert!(e.contains("found 1"), "{e}");
        let e = csv_err("time,foo\n0,0\n1,0\n");
        assert!(e.contains("found: time,foo"), "{e}");
        let e = csv_err("time,rear_pitch\n0,0\n5,\n10,0.1\n");
        assert!(
            e.contains("line 3, column 2 (`rear_pitch`): the value is missing"),
            "{e}"
        );
    }

    /// Times before the run, beyond a year, or too close for a spline; angles beyond any
    /// joint (degrees, most likely); rates that integrate to ∞.
    #[test]
    fn csv_implausible_times_and_values_are_refused() {
        let e = csv_err("time,rear_pitch\n-5,0\n5,0.1\n");
        assert!(
            e.contains("line 2, column 1") && e.contains("before the run starts"),
            "{e}"
        );
        let e = csv_err("time,rear_pitch\n0,0\n1e308,0.1\n");
        assert!(
            e.contains("line 3") && e.contains("1e308 s is beyond a year"),
            "{e}"
        );
        let e = csv_err("time,rear_pitch\n0,0\n1e-320,0.1\n");
        assert!(
            e.contains("line 3") && e.contains("at least 1e-6 s apart"),
            "{e}"
        );
        let e = csv_err("time,rear_pitch\n0,0\n10,5\n20,0\n");
        assert!(
            e.contains("line 3, column 2 (`rear_pitch`): 5 rad is beyond ±π"),
            "{e}"
        );
        assert!(e.contains("5 degrees would be 0.0873 rad"), "{e}");
        let e = csv_err("time,rear_pitch\n0,0\n10,1e308\n");
        assert!(e.contains("1e308 rad"), "{e}");
        let e = csv_err("time,rear_rate\n0,0\n10,1e308\n20,0\n");
        assert!(
            e.contains("line 3, column 2 (`rear_rate`): 1e308 rad/s"),
            "{e}"
        );
        // At the ceilings: accepted, and the spline stays finite.
        let (tr, _) =
            rear_trajectory_from_csv("time,rear_rate\n0,-1000\n1e-6,1000\n3.2e7,0\n", 0.0).unwrap();
        let (lo, hi) = tr.range();
        assert!(lo.is_finite() && hi.is_finite());
        let (tr, _) =
            rear_trajectory_from_csv("time,rear_pitch\n0,-3.14\n1e-6,3.14\n", 0.0).unwrap();
        assert!(tr.range().1.is_finite());
    }
}
