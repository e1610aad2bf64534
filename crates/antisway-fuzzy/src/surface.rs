//! Compiled surface: a two-input engine tabulated once on a grid, then evaluated by bilinear
//! interpolation (a few nanoseconds, no `exp`), with its worst error against the exact engine
//! measured, not assumed.

use crate::engine::{Engine, EvalError, Status};
use alloc::vec;
use alloc::vec::Vec;

/// Most grid points per axis [`CompiledSurface::compile`] accepts (as the sweep spec's grids):
/// finer tables gain nothing, since the error falls only as 1/N (see docs/fuzzy.md).
pub const MAX_GRID_POINTS: usize = 4001;

/// Most table values (grid points × outputs) [`CompiledSurface::compile`] allocates: 2²⁶
/// values = 512 MiB, enough for 3 outputs on a 4001 × 4001 grid.
pub const MAX_TABLE_VALUES: usize = 1 << 26;
const _: () = assert!(MAX_GRID_POINTS * MAX_GRID_POINTS * 3 <= MAX_TABLE_VALUES);

/// Most points [`CheckPoints::within`] picks for a check with this budget: 2²⁴ ≈ 16.8 M
/// evaluations, about as many as compiling the largest table (4001² ≈ 16 M). A 4× finer check
/// of that table would be 256 M points (140 s for the paper controller).
pub const MAX_CHECK_POINTS: usize = 1 << 24;
// The cell centres of the largest table fit: a check never has to drop to fewer points.
const _: () = assert!((MAX_GRID_POINTS - 1) * (MAX_GRID_POINTS - 1) <= MAX_CHECK_POINTS);

/// Where [`CompiledSurface::check`] compares the table with the exact engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CheckPoints {
    /// Every point of a grid `r` times finer than the table (`r` ≥ 2). For even `r` that
    /// includes each cell's centre and edge midpoints, where bilinear errors peak, besides the
    /// nodes (where the table is exact by construction).
    Refined(usize),
    /// The centre of every cell: one point per cell, between the nodes in both directions.
    CellCentres,
}

impl CheckPoints {
    /// How many points this check evaluates on an `nx` × `ny` table (`None` if that overflows
    /// a `usize`).
    pub fn count(self, nx: usize, ny: usize) -> Option<usize> {
        match self {
            CheckPoints::Refined(r) => {
                let fine = |n: usize| n.checked_sub(1)?.checked_mul(r.max(2))?.checked_add(1);
                fine(nx)?.checked_mul(fine(ny)?)
            }
            CheckPoints::CellCentres => nx.checked_sub(1)?.checked_mul(ny.checked_sub(1)?),
        }
    }

    /// The densest of a 4× finer grid, a 2× finer grid and the cell centres that has at most
    /// `max_points` points on an `nx` × `ny` table; the cell centres when even they exceed it,
    /// since a check must look between the nodes (at the nodes the error is 0 by construction).
    pub fn within(nx: usize, ny: usize, max_points: usize) -> CheckPoints {
        [CheckPoints::Refined(4), CheckPoints::Refined(2)]
            .into_iter()
            .find(|c| c.count(nx, ny).is_some_and(|n| n <= max_points))
            .unwrap_or(CheckPoints::CellCentres)
    }
}

/// A tabulated two-input engine.
#[derive(Clone, Debug, PartialEq)]
pub struct CompiledSurface {
    x_min: f64,
    x_max: f64,
    y_min: f64,
    y_max: f64,
    nx: usize,
    ny: usize,
    inv_dx: f64,
    inv_dy: f64,
    outputs: usize,
    /// values[(j·nx + i)·outputs + o]
    values: Vec<f64>,
    /// Per output, the grid points whose value came from the no-rule-fired policy.
    defaulted: Vec<usize>,
}

/// Why a surface could not be compiled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    #[error("a compiled surface needs an engine with exactly 2 inputs, this one has {0}")]
    NotTwoInputs(usize),
    #[error("a compiled surface needs at least 2 × 2 grid points, got {0} × {1}")]
    GridTooSmall(usize, usize),
    #[error(
        "a {nx} × {ny} grid is too large: at most {MAX_GRID_POINTS} points per axis and \
         {MAX_TABLE_VALUES} table values in all (this engine has {outputs} outputs)"
    )]
    GridTooLarge {
        nx: usize,
        ny: usize,
        outputs: usize,
    },
    #[error("checking a {nx} × {ny} table {refine}× finer needs more points than fit in a usize")]
    CheckTooLarge { nx: usize, ny: usize, refine: usize },
    #[error("evaluating the engine on the grid: {0}")]
    Eval(EvalError),
}

// By hand rather than `#[from]`, which would also make the EvalError this error's `source`,
// and error reporters (anyhow's `{:#}`) would print its message twice.
impl From<EvalError> for SurfaceError {
    fn from(e: EvalError) -> Self {
        SurfaceError::Eval(e)
    }
}

/// Largest |surface − engine| per output found by [`CompiledSurface::max_error`].
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceErrorReport {
    pub max_abs_error: Vec<f64>,
    /// Where the largest error of each output was found (x, y).
    pub worst_at: Vec<(f64, f64)>,
    pub points_checked: usize,
    /// Where the check looked.
    pub checked: CheckPoints,
}

impl CompiledSurface {
    /// Tabulates `engine` on `nx` × `ny` evenly spaced points covering both input ranges.
    /// Each axis needs 2 to [`MAX_GRID_POINTS`] points, and the table at most
    /// [`MAX_TABLE_VALUES`] values; anything else is an error before anything is allocated.
    pub fn compile(engine: &Engine, nx: usize, ny: usize) -> Result<Self, SurfaceError> {
        if engine.inputs().len() != 2 {
            return Err(SurfaceError::NotTwoInputs(engine.inputs().len()));
        }
        if nx < 2 || ny < 2 {
            return Err(SurfaceError::GridTooSmall(nx, ny));
        }
        let (ix, iy) = (&engine.inputs()[0], &engine.inputs()[1]);
        let outputs = engine.outputs().len();
        let too_large = SurfaceError::GridTooLarge { nx, ny, outputs };
        if nx > MAX_GRID_POINTS || ny > MAX_GRID_POINTS {
            return Err(too_large);
        }
        let len = match (nx * ny).checked_mul(outputs) {
            Some(len) if len <= MAX_TABLE_VALUES => len,
            _ => return Err(too_large),
        };
        let mut values = vec![0.0; len];
        let mut defaulted = vec![0usize; outputs];
        let mut scratch = engine.scratch();
        for j in 0..ny {
            let y = grid(iy.minimum, iy.maximum, ny, j);
            for i in 0..nx {
                let x = grid(ix.minimum, ix.maximum, nx, i);
                let k = (j * nx + i) * outputs;
                let status =
                    engine.process_with(&mut scratch, &[x, y], &mut values[k..k + outputs])?;
                if status.outputs_defaulted != 0 {
                    // One bit per output (at most MAX_OUTPUTS = 64).
                    for (o, n) in defaulted.iter_mut().enumerate() {
                        *n += usize::from(status.outputs_defaulted & (1u64 << o) != 0);
                    }
                }
            }
        }
        Ok(CompiledSurface {
            x_min: ix.minimum,
            x_max: ix.maximum,
            y_min: iy.minimum,
            y_max: iy.maximum,
            nx,
            ny,
            inv_dx: (nx - 1) as f64 / (ix.maximum - ix.minimum),
            inv_dy: (ny - 1) as f64 / (iy.maximum - iy.minimum),
            outputs,
            values,
            defaulted,
        })
    }

    pub fn grid_size(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Per output, how many of the nx × ny grid points hold the engine's no-rule-fired value
    /// ([`crate::NoRuleFired`]) rather than one its rules gave; the table interpolates those
    /// values like any other.
    pub fn no_rule_fired(&self) -> &[usize] {
        &self.defaulted
    }

    /// Bilinear interpolation. Inputs outside the grid are clamped to it and reported; a NaN
    /// input is an error. Allocation-free.
    #[inline]
    pub fn process(&self, x: f64, y: f64, outputs: &mut [f64]) -> Result<Status, EvalError> {
        if outputs.len() != self.outputs {
            return Err(EvalError::OutputCount {
                expected: self.outputs,
                got: outputs.len(),
            });
        }
        if !x.is_finite() {
            return Err(EvalError::NonFiniteInput { index: 0 });
        }
        if !y.is_finite() {
            return Err(EvalError::NonFiniteInput { index: 1 });
        }
        let mut status = Status::default();
        if x < self.x_min || x > self.x_max {
            status.inputs_out_of_range |= 1;
        }
        if y < self.y_min || y > self.y_max {
            status.inputs_out_of_range |= 2;
        }
        let fx = (x.clamp(self.x_min, self.x_max) - self.x_min) * self.inv_dx;
        let fy = (y.clamp(self.y_min, self.y_max) - self.y_min) * self.inv_dy;
        let i = (libm::floor(fx) as usize).min(self.nx - 2);
        let j = (libm::floor(fy) as usize).min(self.ny - 2);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let n = self.outputs;
        let k00 = (j * self.nx + i) * n;
        let k01 = k00 + n;
        let k10 = k00 + self.nx * n;
        let k11 = k10 + n;
        let v = &self.values;
        for (o, out) in outputs.iter_mut().enumerate() {
            let a = v[k00 + o] + tx * (v[k01 + o] - v[k00 + o]);
            let b = v[k10 + o] + tx * (v[k11 + o] - v[k10 + o]);
            *out = a + ty * (b - a);
        }
        Ok(status)
    }

    /// Compares with `engine` on a grid `refine` times finer than the table (so cell centres
    /// and edge midpoints, where bilinear errors peak, are included): [`CompiledSurface::check`]
    /// with [`CheckPoints::Refined`]`(refine)`, `refine` at least 2.
    pub fn max_error(
        &self,
        engine: &Engine,
        refine: usize,
    ) -> Result<SurfaceErrorReport, SurfaceError> {
        self.check(engine, CheckPoints::Refined(refine.max(2)))
    }

    /// Compares with `engine` at the points `at` names ([`CheckPoints::within`] picks the
    /// densest within a budget of evaluations).
    pub fn check(
        &self,
        engine: &Engine,
        at: CheckPoints,
    ) -> Result<SurfaceErrorReport, SurfaceError> {
        let (nx, ny) = (self.nx, self.ny);
        let at = match at {
            CheckPoints::Refined(r) => CheckPoints::Refined(r.max(2)),
            c => c,
        };
        let (mx, my, points) = match at {
            CheckPoints::Refined(refine) => {
                let fine = |n: usize| (n - 1).checked_mul(refine)?.checked_add(1);
                match (fine(nx), fine(ny)) {
                    (Some(mx), Some(my)) => match mx.checked_mul(my) {
                        Some(points) => (mx, my, points),
                        None => return Err(SurfaceError::CheckTooLarge { nx, ny, refine }),
                    },
                    _ => return Err(SurfaceError::CheckTooLarge { nx, ny, refine }),
                }
            }
            // nx, ny ≤ MAX_GRID_POINTS: no overflow.
            CheckPoints::CellCentres => (nx - 1, ny - 1, (nx - 1) * (ny - 1)),
        };
        // The i-th check coordinate of `m` along an axis of `n` table points.
        let coordinate = |lo: f64, hi: f64, n: usize, m: usize, i: usize| match at {
            CheckPoints::Refined(_) => grid(lo, hi, m, i),
            CheckPoints::CellCentres => lo + (hi - lo) * (i as f64 + 0.5) / (n - 1) as f64,
        };
        let mut worst = vec![0.0f64; self.outputs];
        let mut worst_at = vec![(self.x_min, self.y_min); self.outputs];
        let mut scratch = engine.scratch();
        let mut exact = vec![0.0; self.outputs];
        let mut approx = vec![0.0; self.outputs];
        for j in 0..my {
            let y = coordinate(self.y_min, self.y_max, ny, my, j);
            for i in 0..mx {
                let x = coordinate(self.x_min, self.x_max, nx, mx, i);
                engine.process_with(&mut scratch, &[x, y], &mut exact)?;
                self.process(x, y, &mut approx)?;
                for o in 0..self.outputs {
                    let e = libm::fabs(exact[o] - approx[o]);
                    if e > worst[o] {
                        worst[o] = e;
                        worst_at[o] = (x, y);
                    }
                }
            }
        }
        Ok(SurfaceErrorReport {
            max_abs_error: worst,
            worst_at,
            points_checked: points,
            checked: at,
        })
    }
}

fn grid(lo: f64, hi: f64, n: usize, i: usize) -> f64 {
    if i + 1 == n {
        hi
    } else {
        lo + (hi - lo) * i as f64 / (n - 1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::{fuzzy_pid, DkdTable};

    #[test]
    fn grids_outside_the_bounds_are_errors_not_allocations() {
        let engine = fuzzy_pid(DkdTable::AsPrinted);
        assert_eq!(
            CompiledSurface::compile(&engine, 1, 61),
            Err(SurfaceError::GridTooSmall(1, 61))
        );
        // 5e9 × 5e9 × 3 overflowed the size multiplication before (a panic).
        for (nx, ny) in [
            (5_000_000_000, 5_000_000_000),
            (usize::MAX, usize::MAX),
            (MAX_GRID_POINTS + 1, 2),
            (2, 1_000_000),
        ] {
            assert_eq!(
                CompiledSurface::compile(&engine, nx, ny),
                Err(SurfaceError::GridTooLarge { nx, ny, outputs: 3 }),
                "{nx} × {ny}"
            );
        }
        let msg = CompiledSurface::compile(&engine, 5000, 5000)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("at most 4001 points per axis"), "{msg}");
    }

    #[test]
    fn an_overflowing_check_grid_is_an_error() {
        let engine = fuzzy_pid(DkdTable::AsPrinted);
        let surface = CompiledSurface::compile(&engine, 3, 3).unwrap();
        assert_eq!(
            surface.max_error(&engine, usize::MAX),
            Err(SurfaceError::CheckTooLarge {
                nx: 3,
                ny: 3,
                refine: usize::MAX
            })
        );
        assert_eq!(surface.max_error(&engine, 2).unwrap().points_checked, 25);
    }

    /// `fis compile --grid 4001` checked 4× finer: 256 M points, 140 s with no output. The
    /// check now stays within a budget, coarsening to 2× and then to the cell centres, and
    /// never to the nodes alone (where the error is 0 by construction).
    #[test]
    fn the_check_stays_within_its_budget_and_between_the_nodes() {
        let pick = |n: usize| CheckPoints::within(n, n, MAX_CHECK_POINTS);
        assert_eq!(pick(61), CheckPoints::Refined(4)); // the default grid: as before
        assert_eq!(pick(1024), CheckPoints::Refined(4));
        assert_eq!(pick(1025), CheckPoints::Refined(2));
        assert_eq!(pick(2048), CheckPoints::Refined(2));
        assert_eq!(pick(2049), CheckPoints::CellCentres);
        assert_eq!(pick(MAX_GRID_POINTS), CheckPoints::CellCentres);
        for n in [2, 61, 1024, 1025, 2048, 2049, MAX_GRID_POINTS] {
            assert!(pick(n).count(n, n).unwrap() <= MAX_CHECK_POINTS, "{n}");
        }
        assert_eq!(
            CheckPoints::Refined(4).count(MAX_GRID_POINTS, MAX_GRID_POINTS),
            Some(256_032_001)
        );
        assert_eq!(CheckPoints::CellCentres.count(4001, 4001), Some(16_000_000));
        // Even a budget of 1 still looks between the nodes.
        assert_eq!(CheckPoints::within(3, 3, 1), CheckPoints::CellCentres);

        let engine = fuzzy_pid(DkdTable::AsPrinted);
        let surface = CompiledSurface::compile(&engine, 5, 5).unwrap();
        let centres = surface.check(&engine, CheckPoints::CellCentres).unwrap();
        assert_eq!(centres.points_checked, 16);
        assert_eq!(centres.checked, CheckPoints::CellCentres);
        let (ix, iy) = (&engine.inputs()[0], &engine.inputs()[1]);
        let (dx, dy) = (
            (ix.maximum - ix.minimum) / 4.0,
            (iy.maximum - iy.minimum) / 4.0,
        );
        for (o, &(x, y)) in centres.worst_at.iter().enumerate() {
            assert!(centres.max_abs_error[o] > 0.0, "output {o}");
            // A cell centre: half a cell from the nodes in both directions.
            let (fx, fy) = ((x - ix.minimum) / dx, (y - iy.minimum) / dy);
            assert!((fx - fx.floor() - 0.5).abs() < 1e-9, "x = {x}");
            assert!((fy - fy.floor() - 0.5).abs() < 1e-9, "y = {y}");
        }
        let fine = surface.max_error(&engine, 4).unwrap();
        assert_eq!(fine.checked, CheckPoints::Refined(4));
        assert_eq!(fine.points_checked, 17 * 17);
        assert_eq!(
            surface.max_error(&engine, 1).unwrap().checked,
            CheckPoints::Refined(2)
        );
    }

    /// `fis compile` and `fis plot` filled regions where no rule fires silently; the compiled
    /// table now counts them per output.
    #[test]
    fn compile_counts_the_points_where_no_rule_fired() {
        // x, y in [-1, 1] with one term each covering [-1, -0.5]: u fires only there.
        let engine = crate::fis::from_str(
            "[System]\nName='g2'\nNumInputs=2\nNumOutputs=1\nNumRules=1\n\
             [Input1]\nName='x'\nRange=[-1 1]\nNumMFs=1\nMF1='a':'trimf',[-1 -1 -0.5]\n\
             [Input2]\nName='y'\nRange=[-1 1]\nNumMFs=1\nMF1='a':'trimf',[-1 -1 -0.5]\n\
             [Output1]\nName='u'\nRange=[0 1]\nNumMFs=1\nMF1='lo':'trimf',[0 0.5 1]\n\
             [Rules]\n1 1, 1 (1) : 1\n",
        )
        .unwrap();
        let surface = CompiledSurface::compile(&engine, 9, 9).unwrap();
        // Nodes at -1, -0.75, -0.5, ...: only x, y ∈ {-1, -0.75} fire (μ(-0.5) = 0).
        assert_eq!(surface.no_rule_fired(), &[81 - 4]);
        let paper = fuzzy_pid(DkdTable::AsPrinted);
        let full = CompiledSurface::compile(&paper, 5, 5).unwrap();
        assert_eq!(full.no_rule_fired(), &[0, 0, 0]);
    }
}
