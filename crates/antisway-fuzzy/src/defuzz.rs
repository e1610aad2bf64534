//! Defuzzifiers: from the aggregated fuzzy set of an output to one number.
//!
//! ## Exact centroid
//! When an output's terms are piecewise linear (triangles, trapezoids), the aggregation is the
//! maximum and the implication the minimum or product, the aggregated set is piecewise linear.
//! The range is split at every term corner once (when the engine is built); at evaluation each
//! segment is split again where a clipped term reaches its firing strength, and the upper
//! envelope of the (now linear) pieces is walked crossing by crossing. Area and first moment of
//! each linear piece are integrated in closed form, so there is no resolution error. Other
//! shapes fall back to adaptive Simpson quadrature ([`ADAPTIVE_TOLERANCE`]).
//!
//! ## Sampled centroids (parity with other tools)
//! - [`Sampling::Samples`]`(n)`: n points including both ends, Σxμ/Σμ — MATLAB (n = 101).
//! - [`Sampling::Midpoints`]`(n)`: n interval midpoints, Σxμ/Σμ — fuzzylite (`Centroid 100`).
//! - [`Sampling::Trapezoidal`]`(n)`: exact centroid of the straight-line interpolation through
//!   n points including both ends — scikit-fuzzy's `defuzz(..., 'centroid')` on its universe.

use crate::engine::{Engine, PlPlan, Scratch, MAX_PIECES};
use crate::norm::{SNorm, TNorm};

/// "Exact" on shapes that are not piecewise linear: adaptive Simpson quadrature of area and
/// moment, started on this many equal pieces of the range ...
pub const ADAPTIVE_START_PIECES: u32 = 64;
/// ... and refined until the Richardson estimate of each piece's error is below this fraction
/// of the range (absolute, in units of μ·x).
pub const ADAPTIVE_TOLERANCE: f64 = 1e-13;

/// Adaptive Simpson on (∫f, ∫x·f) over [a, b]; no allocation, depth-limited recursion.
#[allow(clippy::too_many_arguments)]
fn adaptive_simpson(
    f: &impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    tol: f64,
    depth: u32,
) -> (f64, f64) {
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let w = b - a;
    let whole = (
        w / 6.0 * (fa + 4.0 * fm + fb),
        w / 6.0 * (a * fa + 4.0 * m * fm + b * fb),
    );
    let left = (
        w / 12.0 * (fa + 4.0 * flm + fm),
        w / 12.0 * (a * fa + 4.0 * lm * flm + m * fm),
    );
    let right = (
        w / 12.0 * (fm + 4.0 * frm + fb),
        w / 12.0 * (m * fm + 4.0 * rm * frm + b * fb),
    );
    let area = left.0 + right.0;
    let moment = left.1 + right.1;
    let err = libm::fabs(area - whole.0).max(libm::fabs(moment - whole.1) / (1.0 + libm::fabs(m)));
    if depth == 0 || err <= 15.0 * tol {
        return (
            area + (area - whole.0) / 15.0,
            moment + (moment - whole.1) / 15.0,
        );
    }
    let l = adaptive_simpson(f, a, m, fa, flm, fm, 0.5 * tol, depth - 1);
    let r = adaptive_simpson(f, m, b, fm, frm, fb, 0.5 * tol, depth - 1);
    (l.0 + r.0, l.1 + r.1)
}
/// Samples used for "exact" bisector/maxima on shapes that are not piecewise linear.
pub const FALLBACK_SAMPLES: u32 = 10_001;

/// How the aggregated shape is integrated or searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sampling {
    /// Closed form (see the module docs).
    Exact,
    /// n points including both ends of the range (MATLAB: 101).
    Samples(u32),
    /// n midpoints of n equal intervals (fuzzylite: 100 in files, 1000 by default in code).
    Midpoints(u32),
    /// Linear interpolation through n points including both ends (scikit-fuzzy).
    Trapezoidal(u32),
}

impl Sampling {
    pub fn points(self) -> Option<u32> {
        match self {
            Sampling::Exact => None,
            Sampling::Samples(n) | Sampling::Midpoints(n) | Sampling::Trapezoidal(n) => Some(n),
        }
    }
}

/// How an output's aggregated set becomes a crisp value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Defuzzifier {
    Centroid(Sampling),
    /// The x splitting the area in two halves.
    Bisector(Sampling),
    SmallestOfMaximum(Sampling),
    /// (smallest + largest of maximum) / 2, as fuzzylite defines it.
    MeanOfMaximum(Sampling),
    LargestOfMaximum(Sampling),
    /// Sugeno: Σ wᵢ zᵢ / Σ wᵢ over fired rules.
    WeightedAverage,
    /// Sugeno: Σ wᵢ zᵢ over fired rules.
    WeightedSum,
}

impl Defuzzifier {
    pub fn is_sugeno(self) -> bool {
        matches!(
            self,
            Defuzzifier::WeightedAverage | Defuzzifier::WeightedSum
        )
    }
    pub fn sampling(self) -> Option<Sampling> {
        match self {
            Defuzzifier::Centroid(s)
            | Defuzzifier::Bisector(s)
            | Defuzzifier::SmallestOfMaximum(s)
            | Defuzzifier::MeanOfMaximum(s)
            | Defuzzifier::LargestOfMaximum(s) => Some(s),
            _ => None,
        }
    }
    pub fn with_sampling(self, s: Sampling) -> Defuzzifier {
        match self {
            Defuzzifier::Centroid(_) => Defuzzifier::Centroid(s),
            Defuzzifier::Bisector(_) => Defuzzifier::Bisector(s),
            Defuzzifier::SmallestOfMaximum(_) => Defuzzifier::SmallestOfMaximum(s),
            Defuzzifier::MeanOfMaximum(_) => Defuzzifier::MeanOfMaximum(s),
            Defuzzifier::LargestOfMaximum(_) => Defuzzifier::LargestOfMaximum(s),
            other => other,
        }
    }
}

/// Integral and first moment of linear pieces.
#[derive(Default)]
struct Moments {
    area: f64,
    moment: f64,
}

impl Moments {
    /// Accumulates 2·area and 6·moment (the constant factors are applied once, at the end).
    #[inline]
    fn add(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        let w = x1 - x0;
        self.area += w * (y0 + y1);
        self.moment += w * (y0 * (2.0 * x0 + x1) + y1 * (x0 + 2.0 * x1));
    }
    fn area(&self) -> f64 {
        0.5 * self.area
    }
    fn centroid(&self) -> Option<f64> {
        if self.area > 0.0 {
            Some(self.moment / (3.0 * self.area))
        } else {
            None
        }
    }
}

/// Calls `f(x0, y0, x1, y1)` for consecutive linear pieces of the aggregated set, left to right.
fn visit_piecewise(plan: &PlPlan, degrees: &[f64], f: &mut impl FnMut(f64, f64, f64, f64)) {
    let clip = plan.implication == TNorm::Minimum;
    // Per active piece: the term's line (slope, intercept) and its firing strength.
    let mut line = [(0.0f64, 0.0f64); MAX_PIECES];
    let mut alpha = [0.0f64; MAX_PIECES];
    for seg in &plan.segments {
        let first = seg.first as usize;
        if seg.partition {
            let a = degrees[plan.pieces[first].term as usize];
            let b = degrees[plan.pieces[first + 1].term as usize];
            partition_segment(seg.x0, seg.x1, a, b, clip, f);
            continue;
        }
        let mut n = 0;
        for p in &plan.pieces[first..first + seg.count as usize] {
            let a = degrees[p.term as usize];
            if a > 0.0 {
                line[n] = if clip {
                    (p.slope, p.intercept)
                } else {
                    (a * p.slope, a * p.intercept)
                };
                alpha[n] = a;
                n += 1;
            }
        }
        if n == 0 {
            f(seg.x0, 0.0, seg.x1, 0.0);
            continue;
        }
        if n <= 2 {
            small_segment(seg.x0, seg.x1, &line[..n], &alpha[..n], clip, f);
            continue;
        }
        // Cut where a clipped piece reaches its firing strength: pieces are linear in between.
        let mut cuts = [0.0f64; MAX_PIECES + 2];
        cuts[0] = seg.x0;
        let mut m = 1;
        if clip {
            for k in 0..n {
                let (sl, ic) = line[k];
                if sl != 0.0 {
                    let xc = (alpha[k] - ic) / sl;
                    if xc > seg.x0 && xc < seg.x1 {
                        // Insertion keeps the cuts sorted (there are at most n of them).
                        let mut at = m;
                        while at > 1 && cuts[at - 1] > xc {
                            cuts[at] = cuts[at - 1];
                            at -= 1;
                        }
                        cuts[at] = xc;
                        m += 1;
                    }
                }
            }
        }
        cuts[m] = seg.x1;
        m += 1;
        // On each sub-interval every piece is one straight line: the term's own line, or its
        // clip level where the line is above it. Index n is the zero line.
        let mut lines = [(0.0f64, 0.0f64); MAX_PIECES + 1];
        for w in 0..m - 1 {
            let (a, b) = (cuts[w], cuts[w + 1]);
            if b <= a {
                continue;
            }
            let mid = 0.5 * (a + b);
            for k in 0..n {
                let (sl, ic) = line[k];
                lines[k] = if clip && sl * mid + ic >= alpha[k] {
                    (0.0, alpha[k])
                } else {
                    (sl, ic)
                };
            }
            lines[n] = (0.0, 0.0);
            walk_envelope(&lines[..=n], a, b, f);
        }
    }
}

/// A segment shared by a set rising 0 → 1 (firing strength `a`) and one falling 1 → 0 (`b`).
/// In u = (x − x0)/w the envelope is min(b, 1 − u) left of the crossing u* and min(a, u) right
/// of it (the difference of the two is non-decreasing, so they cross once): with clipping
/// u* = ½ when both exceed ½, else u* = b (b ≤ a) or 1 − a (a < b). With the product
/// implication the lines b(1 − u) and a·u cross at b/(a + b).
#[inline]
fn partition_segment(
    x0: f64,
    x1: f64,
    a: f64,
    b: f64,
    clip: bool,
    f: &mut impl FnMut(f64, f64, f64, f64),
) {
    let w = x1 - x0;
    let x = |u: f64| x0 + w * u;
    if !clip {
        if a + b <= 0.0 {
            f(x0, 0.0, x1, 0.0);
            return;
        }
        let us = b / (a + b);
        if us > 0.0 {
            f(x0, b, x(us), b * (1.0 - us));
        }
        if us < 1.0 {
            f(x(us), a * us, x1, a);
        }
        return;
    }
    let us = if a >= 0.5 && b >= 0.5 {
        0.5
    } else if b <= a {
        b
    } else {
        1.0 - a
    };
    // Left: plateau b up to the kink 1 − b, then the falling line 1 − u.
    let kf = 1.0 - b;
    if kf >= us {
        if us > 0.0 {
            f(x0, b, x(us), b);
        }
    } else {
        if kf > 0.0 {
            f(x0, b, x(kf), b);
        }
        let k0 = kf.max(0.0);
        f(x(k0), 1.0 - k0, x(us), 1.0 - us);
    }
    // Right: the rising line u up to the kink a, then plateau a.
    let kg = a;
    if kg <= us {
        if us < 1.0 {
            f(x(us), a, x1, a);
        }
    } else {
        let k1 = kg.min(1.0);
        f(x(us), us, x(k1), k1);
        if k1 < 1.0 {
            f(x(k1), a, x1, a);
        }
    }
}

/// One or two pieces (the usual case: neighbouring sets of a partition). Every kink of
/// max(min(α₁, l₁), min(α₂, l₂)) is where l₁ = α₁, l₂ = α₂, l₁ = l₂, l₁ = α₂ or l₂ = α₁, so the
/// set is straight between those points (fewer for the product implication, whose lines arrive
/// pre-scaled).
#[inline]
fn small_segment(
    x0: f64,
    x1: f64,
    line: &[(f64, f64)],
    alpha: &[f64],
    clip: bool,
    f: &mut impl FnMut(f64, f64, f64, f64),
) {
    let mut pts = [0.0f64; 7];
    let mut m = 0;
    let mut push = |x: f64| {
        if x > x0 && x < x1 {
            // Insertion keeps the points sorted.
            let mut at = m;
            while at > 0 && pts[at - 1] > x {
                pts[at] = pts[at - 1];
                at -= 1;
            }
            pts[at] = x;
            m += 1;
        }
    };
    if clip {
        for (&(sl, ic), &a) in line.iter().zip(alpha) {
            if sl != 0.0 {
                push((a - ic) / sl);
            }
        }
    }
    if line.len() == 2 {
        let ((s1, c1), (s2, c2)) = (line[0], line[1]);
        if s1 != s2 {
            push((c2 - c1) / (s1 - s2));
        }
        if clip {
            if s1 != 0.0 {
                push((alpha[1] - c1) / s1);
            }
            if s2 != 0.0 {
                push((alpha[0] - c2) / s2);
            }
        }
    }
    let env = |x: f64| {
        let mut v = 0.0f64;
        for (&(sl, ic), &a) in line.iter().zip(alpha) {
            let l = sl * x + ic;
            let g = if clip && l > a { a } else { l };
            if g > v {
                v = g;
            }
        }
        v
    };
    let (mut xp, mut yp) = (x0, env(x0));
    for &x in pts[..m].iter().chain(core::iter::once(&x1)) {
        let y = env(x);
        if x > xp {
            f(xp, yp, x, y);
        }
        xp = x;
        yp = y;
    }
}

/// Values of μ this close count as equal when choosing the line that leads the envelope.
const ENVELOPE_TIE: f64 = 1e-12;

/// Emits the upper envelope of straight lines `(slope, intercept)` over [a, b], crossing by
/// crossing.
#[inline]
fn walk_envelope(lines: &[(f64, f64)], a: f64, b: f64, f: &mut impl FnMut(f64, f64, f64, f64)) {
    let at = |k: usize, x: f64| lines[k].0 * x + lines[k].1;
    let mut cur = 0;
    let mut best_y = at(0, a);
    for k in 1..lines.len() {
        let y = at(k, a);
        if y > best_y {
            cur = k;
            best_y = y;
        }
    }
    let mut x = a;
    loop {
        // A steeper line level with the current one (to rounding) takes over right here:
        // crossings at x itself are otherwise lost to rounding.
        let yc = at(cur, x);
        let mut steeper = cur;
        for k in 0..lines.len() {
            if lines[k].0 > lines[steeper].0 && at(k, x) >= yc - ENVELOPE_TIE {
                steeper = k;
            }
        }
        cur = steeper;
        let (sc, ic) = lines[cur];
        let mut next_x = b;
        let mut next = usize::MAX;
        for (k, &(sk, ik)) in lines.iter().enumerate() {
            if sk > sc {
                let xc = (ic - ik) / (sk - sc);
                if xc > x && xc < next_x {
                    next_x = xc;
                    next = k;
                }
            }
        }
        let (y0, y1) = (sc * x + ic, sc * next_x + ic);
        f(x, y0.max(0.0), next_x, y1.max(0.0));
        if next == usize::MAX {
            break;
        }
        x = next_x;
        cur = next;
    }
}

/// Calls `f(x, μ(x))` at the sample points, in increasing x.
fn for_each_sample(
    engine: &Engine,
    scratch: &Scratch,
    o: usize,
    n: u32,
    xs: impl Fn(u32) -> f64,
    mut f: impl FnMut(f64, f64),
) {
    if let Some(plan) = &engine.plan(o).piecewise {
        let degrees = engine.term_degrees(scratch, o);
        let clip = plan.implication == TNorm::Minimum;
        let segs = &plan.segments;
        let mut i = 0;
        for (k, seg) in segs.iter().enumerate() {
            // The lines of the sets that fired on this segment, once per segment.
            let mut line = [(0.0f64, 0.0f64, 0.0f64); MAX_PIECES];
            let mut m = 0;
            let first = seg.first as usize;
            for p in &plan.pieces[first..first + seg.count as usize] {
                let a = degrees[p.term as usize];
                if a > 0.0 {
                    line[m] = if clip {
                        (p.slope, p.intercept, a)
                    } else {
                        (a * p.slope, a * p.intercept, f64::INFINITY)
                    };
                    m += 1;
                }
            }
            let line = &line[..m];
            while i < n {
                let x = xs(i);
                if x > seg.x1 {
                    break;
                }
                let y = if x == seg.x1 && k + 1 < segs.len() {
                    plan.value(degrees, x) // a boundary belongs to both neighbours
                } else {
                    let mut v = 0.0f64;
                    for &(sl, ic, a) in line {
                        let l = sl * x + ic;
                        let g = if l < a { l } else { a };
                        if g > v {
                            v = g;
                        }
                    }
                    v
                };
                f(x, y);
                i += 1;
            }
        }
        while i < n {
            f(xs(i), 0.0);
            i += 1;
        }
    } else {
        for i in 0..n {
            let x = xs(i);
            f(x, engine.aggregated(scratch, o, x));
        }
    }
}

fn sample_x(lo: f64, hi: f64, n: u32, i: u32) -> f64 {
    if i + 1 == n {
        hi
    } else {
        lo + f64::from(i) * ((hi - lo) / f64::from(n - 1))
    }
}

/// Linear pieces through n samples (scikit-fuzzy's view of the set).
fn visit_samples(
    engine: &Engine,
    scratch: &Scratch,
    o: usize,
    n: u32,
    f: &mut impl FnMut(f64, f64, f64, f64),
) {
    let var = &engine.outputs()[o];
    let (lo, hi) = (var.minimum, var.maximum);
    let mut prev: Option<(f64, f64)> = None;
    for_each_sample(
        engine,
        scratch,
        o,
        n,
        |i| sample_x(lo, hi, n, i),
        |x, y| {
            if let Some((x0, y0)) = prev {
                f(x0, y0, x, y);
            }
            prev = Some((x, y));
        },
    );
}

/// Visits linear pieces for an "exact or trapezoidal" request.
fn visit_linear(
    engine: &Engine,
    scratch: &Scratch,
    o: usize,
    sampling: Sampling,
    f: &mut impl FnMut(f64, f64, f64, f64),
) {
    match (sampling, &engine.plan(o).piecewise) {
        (Sampling::Exact, Some(plan)) => visit_piecewise(plan, engine.term_degrees(scratch, o), f),
        (Sampling::Trapezoidal(n), _) => visit_samples(engine, scratch, o, n, f),
        _ => visit_samples(engine, scratch, o, FALLBACK_SAMPLES, f),
    }
}

/// Points and weights of a discrete sampling (MATLAB or fuzzylite style).
fn discrete_points(lo: f64, hi: f64, s: Sampling) -> (u32, impl Fn(u32) -> f64) {
    let (n, mid) = match s {
        Sampling::Midpoints(n) => (n, true),
        Sampling::Samples(n) => (n, false),
        _ => unreachable!("only discrete samplings"),
    };
    let dx_mid = (hi - lo) / f64::from(n);
    (n, move |i: u32| {
        if mid {
            lo + (f64::from(i) + 0.5) * dx_mid
        } else {
            sample_x(lo, hi, n, i)
        }
    })
}

fn centroid(engine: &Engine, scratch: &Scratch, o: usize, s: Sampling) -> Option<f64> {
    let var = &engine.outputs()[o];
    let (lo, hi) = (var.minimum, var.maximum);
    match s {
        Sampling::Samples(_) | Sampling::Midpoints(_) => {
            let (n, xs) = discrete_points(lo, hi, s);
            let (mut sum, mut moment) = (0.0, 0.0);
            for_each_sample(engine, scratch, o, n, xs, |x, y| {
                sum += y;
                moment += x * y;
            });
            if sum > 0.0 {
                Some(moment / sum)
            } else {
                None
            }
        }
        Sampling::Exact if engine.plan(o).piecewise.is_none() => {
            let f = |x: f64| engine.aggregated(scratch, o, x);
            let pieces = ADAPTIVE_START_PIECES;
            let h = (hi - lo) / f64::from(pieces);
            let tol = ADAPTIVE_TOLERANCE * (hi - lo) / f64::from(pieces);
            let (mut area, mut moment) = (0.0, 0.0);
            for k in 0..pieces {
                let a = lo + f64::from(k) * h;
                let b = if k + 1 == pieces { hi } else { a + h };
                let (fa, fm, fb) = (f(a), f(0.5 * (a + b)), f(b));
                let (ar, mo) = adaptive_simpson(&f, a, b, fa, fm, fb, tol, 48);
                area += ar;
                moment += mo;
            }
            if area > 0.0 {
                Some(moment / area)
            } else {
                None
            }
        }
        _ => {
            let mut m = Moments::default();
            visit_linear(engine, scratch, o, s, &mut |x0, y0, x1, y1| {
                m.add(x0, y0, x1, y1)
            });
            m.centroid()
        }
    }
}

fn bisector(engine: &Engine, scratch: &Scratch, o: usize, s: Sampling) -> Option<f64> {
    let var = &engine.outputs()[o];
    let (lo, hi) = (var.minimum, var.maximum);
    match s {
        Sampling::Samples(n) => {
            // MATLAB: first sample where the running sum reaches half the total.
            let mut total = 0.0;
            for i in 0..n {
                total += engine.aggregated(scratch, o, sample_x(lo, hi, n, i));
            }
            if total <= 0.0 {
                return None;
            }
            let mut run = 0.0;
            for i in 0..n {
                let x = sample_x(lo, hi, n, i);
                run += engine.aggregated(scratch, o, x);
                if run >= 0.5 * total {
                    return Some(x);
                }
            }
            Some(hi)
        }
        Sampling::Midpoints(n) => {
            // fuzzylite: grow areas from both ends until they meet.
            let dx = (hi - lo) / f64::from(n);
            let (mut left, mut right) = (0u32, 0u32);
            let (mut left_area, mut right_area) = (0.0, 0.0);
            let (mut x_left, mut x_right) = (lo, hi);
            for _ in 0..n {
                if left_area <= right_area {
                    x_left = lo + (f64::from(left) + 0.5) * dx;
                    left_area += engine.aggregated(scratch, o, x_left);
                    left += 1;
                } else {
                    x_right = hi - (f64::from(right) + 0.5) * dx;
                    right_area += engine.aggregated(scratch, o, x_right);
                    right += 1;
                }
            }
            let total = left_area + right_area;
            if total > 0.0 {
                Some((left_area * x_right + right_area * x_left) / total)
            } else {
                None
            }
        }
        _ => {
            let mut m = Moments::default();
            visit_linear(engine, scratch, o, s, &mut |x0, y0, x1, y1| {
                m.add(x0, y0, x1, y1)
            });
            if m.area() <= 0.0 {
                return None;
            }
            let half = 0.5 * m.area();
            let mut run = 0.0;
            let mut found = None;
            visit_linear(engine, scratch, o, s, &mut |x0, y0, x1, y1| {
                if found.is_some() {
                    return;
                }
                let w = x1 - x0;
                let piece = 0.5 * w * (y0 + y1);
                if run + piece >= half && piece > 0.0 {
                    // Solve y0·u + (y1 − y0)/(2w)·u² = rest for u in [0, w].
                    let rest = half - run;
                    let k = (y1 - y0) / w;
                    let u = if libm::fabs(k) < 1e-300 {
                        rest / y0
                    } else {
                        let disc = (y0 * y0 + 2.0 * k * rest).max(0.0);
                        (-y0 + libm::sqrt(disc)) / k
                    };
                    found = Some(x0 + u.clamp(0.0, w));
                }
                run += piece;
            });
            found.or(Some(hi))
        }
    }
}

#[derive(Clone, Copy)]
enum Which {
    Smallest,
    Mean,
    Largest,
}

fn maxima(engine: &Engine, scratch: &Scratch, o: usize, s: Sampling, which: Which) -> Option<f64> {
    let var = &engine.outputs()[o];
    let (lo, hi) = (var.minimum, var.maximum);
    let mut ymax = 0.0f64;
    let (mut xs, mut xl) = (lo, lo);
    let mut consider = |x: f64, y: f64| {
        if y > ymax {
            ymax = y;
            xs = x;
            xl = x;
        } else if y == ymax && y > 0.0 {
            xl = x;
        }
    };
    match s {
        Sampling::Samples(_) | Sampling::Midpoints(_) => {
            let (n, pts) = discrete_points(lo, hi, s);
            for i in 0..n {
                let x = pts(i);
                consider(x, engine.aggregated(scratch, o, x));
            }
        }
        _ => visit_linear(engine, scratch, o, s, &mut |x0, y0, x1, y1| {
            consider(x0, y0);
            consider(x1, y1);
        }),
    }
    if ymax <= 0.0 {
        return None;
    }
    Some(match which {
        Which::Smallest => xs,
        Which::Largest => xl,
        Which::Mean => 0.5 * (xs + xl),
    })
}

fn sugeno(engine: &Engine, scratch: &Scratch, o: usize, average: bool) -> Option<f64> {
    let var = &engine.outputs()[o];
    let inputs = engine.scratch_inputs(scratch);
    let (mut wz, mut w) = (0.0, 0.0);
    if var.aggregation == SNorm::UnboundedSum {
        // Rule by rule (MATLAB; fuzzylite with `aggregation: none`).
        engine.for_each_activation(scratch, o, |_, a, c| {
            wz += a * var.terms[c.term].membership.crisp_value(inputs);
            w += a;
        });
    } else {
        // fuzzylite: degrees of the same term are first combined by the aggregation.
        for (t, term) in var.terms.iter().enumerate() {
            let mut a = 0.0;
            engine.for_each_activation(scratch, o, |_, d, c| {
                if c.term == t {
                    a = var.aggregation.apply(a, d);
                }
            });
            if a > 0.0 {
                wz += a * term.membership.crisp_value(inputs);
                w += a;
            }
        }
    }
    if w <= 0.0 {
        None
    } else if average {
        Some(wz / w)
    } else {
        Some(wz)
    }
}

/// The crisp value of output `o`, or `None` when nothing fired (the policy decides then).
pub(crate) fn defuzzify(engine: &Engine, scratch: &Scratch, o: usize) -> Option<f64> {
    match engine.outputs()[o].defuzzifier {
        Defuzzifier::WeightedAverage => sugeno(engine, scratch, o, true),
        Defuzzifier::WeightedSum => sugeno(engine, scratch, o, false),
        Defuzzifier::Centroid(s) => centroid(engine, scratch, o, s),
        Defuzzifier::Bisector(s) => bisector(engine, scratch, o, s),
        Defuzzifier::SmallestOfMaximum(s) => maxima(engine, scratch, o, s, Which::Smallest),
        Defuzzifier::MeanOfMaximum(s) => maxima(engine, scratch, o, s, Which::Mean),
        Defuzzifier::LargestOfMaximum(s) => maxima(engine, scratch, o, s, Which::Largest),
    }
}
