//! Monte Carlo sweeps for antisway: how often does a controller let the robot swing beyond what
//! is safe, over all the conditions it will meet?
//!
//! - [`spec`]: `SPEC.toml` — base scenario, controllers, N, seed, distributions (uniform,
//!   normal, log-normal, choice) over scenario parameters, safety limits.
//! - [`seed`]: counter-based seeds: sample i's draws depend only on (seed, i), so results do
//!   not depend on the thread count or the shard; every controller sees the same samples
//!   and the same simulator noise (common random numbers).
//! - [`run`]: parallel runs (rayon) with a progress bar (indicatif), `samples.csv` +
//!   `aggregate.json`, `--shard K/N` and merging shards bit-identically.
//! - [`aggregate`] and [`paired`]: quantiles, limit-crossing rates, what drives the peak, and
//!   every pair of controllers compared sample by sample (sign test, median difference).
//! - [`optimize`]: tuning a controller's parameters over a training set of sampled
//!   scenarios (Nelder–Mead from argmin), reported on a held-out set; [`tuning`] names a
//!   real controller's parameters for it (`optimize.tune`), checks and writes them.
//!
//! The machinery is independent of the physics: it runs anything that implements
//! [`Evaluate`]. The binary plugs in the simulator of `antisway-sim`; [`toy`] is a toy
//! model for tests and benchmarks.

pub mod aggregate;
pub mod error;
pub mod evaluate;
pub mod figures;
pub mod optimize;
pub mod paired;
pub mod record;
pub mod run;
pub mod sample;
pub mod seed;
pub mod shard;
pub mod sim_eval;
pub mod spec;
pub mod toy;
pub mod tuning;
// The temporary-path guard of the integration tests (crates/antisway/tests/common), for
// the unit tests here too.
#[cfg(test)]
#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;

pub use aggregate::{Aggregate, ControllerAggregate, PhaseAggregate, Quantiles};
pub use error::{SpecError, SweepError};
pub use evaluate::{Evaluate, Metrics};
pub use record::{Header, Record};
pub use run::{merge, sweep_to_dir, RunOptions, SweepResult};
pub use sample::Sample;
pub use shard::Shard;
pub use spec::{Distribution, Statistic, SweepSpec, Value};
