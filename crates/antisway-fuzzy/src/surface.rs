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
        let mut scratch = engine.scratch();
        for j in 0..ny {
            let y = grid(iy.minimum, iy.maximum, ny, j);
            for i in 0..nx {
                let x = grid(ix.minimum, ix.maximum, nx, i);
                let k = (j * nx + i) * outputs;
                engine.process_with(&mut scratch, &[x, y], &mut values[k..k + outputs])?;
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
        })
    }

    pub fn grid_size(&self) -> (usize, usize) {
        (self.nx, self.ny)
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
    /// and edge midpoints, where bilinear errors peak, are included).
    pub fn max_error(
        &self,
        engine: &Engine,
        refine: usize,
    ) -> Result<SurfaceErrorReport, SurfaceError> {
        let refine = refine.max(2);
        let (nx, ny) = (self.nx, self.ny);
        let fine = |n: usize| (n - 1).checked_mul(refine)?.checked_add(1);
        let (mx, my, points) = match (fine(nx), fine(ny)) {
            (Some(mx), Some(my)) => match mx.checked_mul(my) {
                Some(points) => (mx, my, points),
                None => return Err(SurfaceError::CheckTooLarge { nx, ny, refine }),
            },
            _ => return Err(SurfaceError::CheckTooLarge { nx, ny, refine }),
        };
        let mut worst = vec![0.0f64; self.outputs];
        let mut at = vec![(self.x_min, self.y_min); self.outputs];
        let mut scratch = engine.scratch();
        let mut exact = vec![0.0; self.outputs];
        let mut approx = vec![0.0; self.outputs];
        for j in 0..my {
            let y = grid(self.y_min, self.y_max, my, j);
            for i in 0..mx {
                let x = grid(self.x_min, self.x_max, mx, i);
                engine.process_with(&mut scratch, &[x, y], &mut exact)?;
                self.process(x, y, &mut approx)?;
                for o in 0..self.outputs {
                    let e = libm::fabs(exact[o] - approx[o]);
                    if e > worst[o] {
                        worst[o] = e;
                        at[o] = (x, y);
                    }
                }
            }
        }
        Ok(SurfaceErrorReport {
            max_abs_error: worst,
            worst_at: at,
            points_checked: points,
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
}
