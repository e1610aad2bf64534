//! A gain schedule tabulated once on a grid over the fuzzy PID's input domains, for sweeps.
//!
//! `antisway-fuzzy`'s `CompiledSurface` tabulates any fuzzy system the same way; this table is
//! specialised to what the fuzzy PID needs — three outputs stored together per node, the
//! inputs already saturated by the controller, no per-call status — so a step costs ~40
//! instructions instead of ~250 (`examples/step_instructions.rs`). It uses the same nodes
//! and the same bilinear formula, so on the same domains its values are the surface's, bit
//! for bit.
use alloc::sync::Arc;
use alloc::vec::Vec;

use crate::fuzzy_pid::{GainCorrection, GainSchedule};

/// Largest number of nodes along one axis of a [`GainTable`].
pub const MAX_GAIN_TABLE_POINTS: usize = 4097;

/// A table that cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainTableError {
    #[error("a gain table needs 2 to {MAX_GAIN_TABLE_POINTS} points per axis, got {0} × {1}")]
    Points(usize, usize),
    #[error("a gain table's input ranges must be finite with lo < hi")]
    Range,
    #[error("a gain table of this grid needs {expected} nodes, got {got}")]
    NodeCount { expected: usize, got: usize },
}

/// ΔKp, ΔKi, ΔKd on `ne` × `nec` evenly spaced (e, ec) nodes; bilinear in between.
#[derive(Clone, Debug, PartialEq)]
pub struct GainTable {
    e_min: f64,
    e_max: f64,
    ec_min: f64,
    ec_max: f64,
    inv_de: f64,
    inv_dec: f64,
    ne: usize,
    nec: usize,
    /// Row-major, e along a row: node (i, j) at `j * ne + i`.
    nodes: Vec<[f64; 3]>,
}

fn node(lo: f64, hi: f64, n: usize, i: usize) -> f64 {
    if i + 1 == n {
        hi
    } else {
        lo + (hi - lo) * i as f64 / (n - 1) as f64
    }
}

impl GainTable {
    /// Evaluates `schedule` on the grid over `error_range` × `error_rate_range` (the domains
    /// the fuzzy PID saturates its inputs to, so the table covers every input it can get).
    pub fn tabulate<S: GainSchedule + ?Sized>(
        schedule: &mut S,
        error_range: (f64, f64),
        error_rate_range: (f64, f64),
        ne: usize,
        nec: usize,
    ) -> Result<GainTable, GainTableError> {
        Self::check_grid(error_range, error_rate_range, ne, nec)?;
        let mut nodes = Vec::with_capacity(ne * nec);
        for j in 0..nec {
            for i in 0..ne {
                let (e, ec) = Self::node_inputs(error_range, error_rate_range, ne, nec, i, j);
                let c = schedule.corrections(e, ec);
                nodes.push([c.kp, c.ki, c.kd]);
            }
        }
        Self::from_nodes(error_range, error_rate_range, ne, nec, nodes)
    }

    fn check_grid(
        error_range: (f64, f64),
        error_rate_range: (f64, f64),
        ne: usize,
        nec: usize,
    ) -> Result<(), GainTableError> {
        let ok = |n: usize| (2..=MAX_GAIN_TABLE_POINTS).contains(&n);
        if !(ok(ne) && ok(nec)) {
            return Err(GainTableError::Points(ne, nec));
        }
        let range_ok = |(a, b): (f64, f64)| a.is_finite() && b.is_finite() && a < b;
        if !(range_ok(error_range) && range_ok(error_rate_range)) {
            return Err(GainTableError::Range);
        }
        Ok(())
    }

    /// The (e, ec) of node (i, j) of a grid (for callers that evaluate the nodes themselves,
    /// e.g. in parallel, and hand them to [`GainTable::from_nodes`]).
    pub fn node_inputs(
        error_range: (f64, f64),
        error_rate_range: (f64, f64),
        ne: usize,
        nec: usize,
        i: usize,
        j: usize,
    ) -> (f64, f64) {
        (
            node(error_range.0, error_range.1, ne, i),
            node(error_rate_range.0, error_rate_range.1, nec, j),
        )
    }

    /// A table from its node values (ΔKp, ΔKi, ΔKd at node (i, j) at `j * ne + i`).
    pub fn from_nodes(
        error_range: (f64, f64),
        error_rate_range: (f64, f64),
        ne: usize,
        nec: usize,
        nodes: Vec<[f64; 3]>,
    ) -> Result<GainTable, GainTableError> {
        Self::check_grid(error_range, error_rate_range, ne, nec)?;
        if nodes.len() != ne * nec {
            return Err(GainTableError::NodeCount {
                expected: ne * nec,
                got: nodes.len(),
            });
        }
        let ((e_min, e_max), (ec_min, ec_max)) = (error_range, error_rate_range);
        Ok(GainTable {
            e_min,
            e_max,
            ec_min,
            ec_max,
            inv_de: (ne - 1) as f64 / (e_max - e_min),
            inv_dec: (nec - 1) as f64 / (ec_max - ec_min),
            ne,
            nec,
            nodes,
        })
    }

    /// The input domains (e, ec) the table covers.
    pub fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        ((self.e_min, self.e_max), (self.ec_min, self.ec_max))
    }

    /// (points along e, points along ec).
    pub fn grid_size(&self) -> (usize, usize) {
        (self.ne, self.nec)
    }

    /// Bilinear interpolation; inputs outside the domains are taken at the nearest edge (the
    /// fuzzy PID has saturated them already); NaN or ±∞ in gives NaN out.
    #[inline]
    pub fn corrections(&self, error: f64, error_rate: f64) -> GainCorrection {
        if !(error.is_finite() && error_rate.is_finite()) {
            return GainCorrection {
                kp: f64::NAN,
                ki: f64::NAN,
                kd: f64::NAN,
            };
        }
        self.interpolate(error, error_rate)
    }

    /// [`GainTable::corrections`] at finite inputs; NaN in gives NaN out too, through the
    /// arithmetic (fx = NaN converts to cell 0, and NaN·x + y is NaN), so the fuzzy PID, whose
    /// saturated inputs are finite or NaN, needs no test before it.
    #[inline(always)]
    fn interpolate(&self, error: f64, error_rate: f64) -> GainCorrection {
        // (The ranges were checked ordered when the table was made.)
        let e = crate::saturate(error, self.e_min, self.e_max);
        let ec = crate::saturate(error_rate, self.ec_min, self.ec_max);
        self.interpolate_inside(e, ec)
    }

    /// True when the table's domains contain `error_range` × `error_rate_range`: inputs
    /// saturated to those need no saturation to the table's.
    pub(crate) fn covers(&self, error_range: (f64, f64), error_rate_range: (f64, f64)) -> bool {
        self.e_min <= error_range.0
            && error_range.1 <= self.e_max
            && self.ec_min <= error_rate_range.0
            && error_rate_range.1 <= self.ec_max
    }

    /// [`GainTable::interpolate`] at inputs inside the domains (or NaN), where its saturation
    /// changes nothing.
    #[inline(always)]
    fn interpolate_inside(&self, e: f64, ec: f64) -> GainCorrection {
        let fx = (e - self.e_min) * self.inv_de;
        let fy = (ec - self.ec_min) * self.inv_dec;
        // 0 ≤ fx ≤ ne − 1 ≤ 4096, so truncation is floor, and 32 bits convert faster.
        let i = (fx as u32 as usize).min(self.ne - 2);
        let j = (fy as u32 as usize).min(self.nec - 2);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let k = j * self.ne + i;
        // The cell's four corners: (i, j), (i + 1, j) and a row up, (i, j + 1), (i + 1, j + 1):
        // one range test, and one of the slice's length (always ≥ 4, ne ≥ 2).
        let [v00, v01, .., v10, v11] = self.nodes[k..k + self.ne + 2] else {
            unreachable!("a cell spans ne + 2 ≥ 4 nodes");
        };
        let lerp = |o: usize| {
            let a = v00[o] + tx * (v01[o] - v00[o]);
            let b = v10[o] + tx * (v11[o] - v10[o]);
            a + ty * (b - a)
        };
        GainCorrection {
            kp: lerp(0),
            ki: lerp(1),
            kd: lerp(2),
        }
    }

    /// Largest |table − exact| per output at the cell centres and edge midpoints (where
    /// bilinear errors peak; the nodes themselves are exact): 3·ne·nec evaluations.
    pub fn max_error<S: GainSchedule + ?Sized>(&self, exact: &mut S) -> GainCorrection {
        self.max_error_rows(exact, 0..self.check_rows())
    }

    /// Rows of the 2× finer grid [`GainTable::max_error`] checks on.
    pub fn check_rows(&self) -> usize {
        2 * self.nec - 1
    }

    /// [`GainTable::max_error`] over rows `rows` of the finer grid only (so the check can be
    /// split between threads; the maximum over all rows is the whole check).
    pub fn max_error_rows<S: GainSchedule + ?Sized>(
        &self,
        exact: &mut S,
        rows: core::ops::Range<usize>,
    ) -> GainCorrection {
        let mut worst = GainCorrection::default();
        let (me, mec) = (2 * self.ne - 1, 2 * self.nec - 1);
        for j in rows.start..rows.end.min(mec) {
            let ec = node(self.ec_min, self.ec_max, mec, j);
            for i in 0..me {
                if i % 2 == 0 && j % 2 == 0 {
                    continue;
                }
                let e = node(self.e_min, self.e_max, me, i);
                let (t, x) = (self.corrections(e, ec), exact.corrections(e, ec));
                worst.kp = worst.kp.max((t.kp - x.kp).abs());
                worst.ki = worst.ki.max((t.ki - x.ki).abs());
                worst.kd = worst.kd.max((t.kd - x.kd).abs());
            }
        }
        worst
    }
}

/// [`GainSchedule`] by a shared [`GainTable`].
#[derive(Clone, Debug)]
pub struct TableSchedule(pub Arc<GainTable>);

impl GainSchedule for TableSchedule {
    #[inline]
    fn corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        self.0.corrections(error, error_rate)
    }
    #[inline]
    fn saturated_corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        self.0.interpolate(error, error_rate)
    }
}

/// [`TableSchedule`] for a fuzzy PID whose input domains the table covers
/// ([`GainTable::covers`], checked when the controller is built): the inputs the fuzzy PID has
/// saturated are inside the table's domains already, so it skips the table's saturation (the
/// same bits: saturating a value inside the bounds returns it).
#[derive(Clone, Debug)]
pub(crate) struct CoveringTableSchedule(pub Arc<GainTable>);

impl GainSchedule for CoveringTableSchedule {
    #[inline]
    fn corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        self.0.corrections(error, error_rate)
    }
    #[inline]
    fn saturated_corrections(&mut self, error: f64, error_rate: f64) -> GainCorrection {
        self.0.interpolate_inside(error, error_rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A schedule that is bilinear in (e, ec) per output: the table reproduces it exactly
    /// (up to rounding) everywhere, and saturates outside the domains.
    struct Plane;
    impl GainSchedule for Plane {
        fn corrections(&mut self, e: f64, ec: f64) -> GainCorrection {
            GainCorrection {
                kp: 0.01 * e - 0.02 * ec + 0.001 * e * ec,
                ki: 0.5,
                kd: -0.003 * ec,
            }
        }
    }

    #[test]
    fn a_bilinear_schedule_is_reproduced_and_saturated() {
        let t = GainTable::tabulate(&mut Plane, (-30.0, 30.0), (-15.0, 15.0), 7, 5).unwrap();
        for (e, ec) in [(0.3, -1.7), (-29.0, 14.9), (12.5, 3.25)] {
            let (a, b) = (t.corrections(e, ec), Plane.corrections(e, ec));
            assert!((a.kp - b.kp).abs() < 1e-12, "{e} {ec}: {a:?} {b:?}");
            assert!((a.ki - b.ki).abs() < 1e-12);
            assert!((a.kd - b.kd).abs() < 1e-12);
        }
        assert_eq!(t.corrections(99.0, 0.0), t.corrections(30.0, 0.0));
        assert!(t.corrections(f64::NAN, 0.0).kp.is_nan());
        let err = t.max_error(&mut Plane);
        assert!(err.kp < 1e-12 && err.kd < 1e-12, "{err:?}");
    }

    /// The fuzzy PID's entry (no test for non-finite inputs) gives `corrections`' bits at
    /// finite inputs, edges and beyond included, and NaN for NaN in either input.
    #[test]
    fn saturated_corrections_are_corrections() {
        let t =
            Arc::new(GainTable::tabulate(&mut Plane, (-30.0, 30.0), (-15.0, 15.0), 7, 5).unwrap());
        let mut s = TableSchedule(t.clone());
        let bits = |c: GainCorrection| [c.kp.to_bits(), c.ki.to_bits(), c.kd.to_bits()];
        for e in [
            -31.0, -30.0, -29.9, -0.0, 0.0, 4.99, 5.0, 29.999, 30.0, 99.0,
        ] {
            for ec in [-15.0, -7.5, -1e-300, 0.0, 3.3, 15.0, 16.0] {
                let (a, b) = (s.saturated_corrections(e, ec), t.corrections(e, ec));
                assert_eq!(bits(a), bits(b), "{e} {ec}");
            }
        }
        // Inside the domains, the covering table's entry (no saturation) gives the same bits.
        let mut covering = CoveringTableSchedule(t.clone());
        assert!(t.covers((-30.0, 30.0), (-15.0, 15.0)));
        assert!(!t.covers((-31.0, 30.0), (-15.0, 15.0)));
        for e in [-30.0, -29.9, -0.0, 0.0, 4.99, 5.0, 29.999, 30.0] {
            for ec in [-15.0, -7.5, -1e-300, 0.0, 3.3, 15.0] {
                let (a, b) = (covering.saturated_corrections(e, ec), t.corrections(e, ec));
                assert_eq!(bits(a), bits(b), "{e} {ec}");
            }
        }
        for (e, ec) in [(f64::NAN, 0.0), (0.0, f64::NAN), (f64::NAN, f64::NAN)] {
            for c in [
                s.saturated_corrections(e, ec),
                covering.saturated_corrections(e, ec),
            ] {
                assert!(
                    c.kp.is_nan() && c.ki.is_nan() && c.kd.is_nan(),
                    "{e} {ec}: {c:?}"
                );
            }
        }
    }

    #[test]
    fn bad_tables_are_refused() {
        assert_eq!(
            GainTable::tabulate(&mut Plane, (-1.0, 1.0), (-1.0, 1.0), 1, 5),
            Err(GainTableError::Points(1, 5))
        );
        assert_eq!(
            GainTable::tabulate(&mut Plane, (1.0, 1.0), (-1.0, 1.0), 3, 3),
            Err(GainTableError::Range)
        );
        assert_eq!(
            GainTable::from_nodes((-1.0, 1.0), (-1.0, 1.0), 3, 3, alloc::vec![[0.0; 3]; 8]),
            Err(GainTableError::NodeCount {
                expected: 9,
                got: 8
            })
        );
    }
}
