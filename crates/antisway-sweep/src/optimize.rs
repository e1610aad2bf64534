//! Tuning a controller's parameters over a training set of sampled scenarios.
//!
//! The objective is a statistic (default p95) of peak |δ| over the training scenarios, all run
//! with the same samples and seeds at every evaluation (common random numbers), so it is a
//! deterministic function of the parameters and Nelder–Mead (argmin) can minimise it. The
//! parameters are tuned in log space around their initial values — each stays positive and a
//! step means the same relative change for a gain of 0.3 and one of 0.0005 — and the result is
//! reported on held-out scenarios from another seed stream.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Executor, State, KV};
use argmin::solver::neldermead::NelderMead;
use serde::{Deserialize, Serialize};

use crate::aggregate::{aggregate, quantile_sorted, ControllerAggregate};
use crate::error::SweepError;
use crate::evaluate::Evaluate;
use crate::run::{
    check_samples, draw_samples, prepare_samples, run_prepared, run_samples, RunOptions,
};
use crate::sample::Sample;
use crate::seed::held_out_seed;
use crate::spec::{OptimizeSpec, Statistic, SweepSpec};

/// The statistic `stat` of a set of values (mm); None for an empty set.
pub fn statistic(values: &[f64], stat: Statistic) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    match stat.quantile() {
        Some(q) => {
            let mut v = values.to_vec();
            v.sort_by(f64::total_cmp);
            quantile_sorted(&v, q)
        }
        None => {
            let mut v = values.to_vec();
            v.sort_by(f64::total_cmp);
            Some(v.iter().sum::<f64>() / v.len() as f64)
        }
    }
}

/// What an optimisation found.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Outcome {
    pub statistic: Statistic,
    pub names: Vec<String>,
    pub initial: Vec<f64>,
    pub tuned: Vec<f64>,
    /// The statistic of peak |δ| (mm) over the training set, before and after.
    pub train_initial_mm: f64,
    pub train_tuned_mm: f64,
    /// The same over the held-out set.
    pub test_initial_mm: f64,
    pub test_tuned_mm: f64,
    /// Held-out statistics of the initial and the tuned controller.
    pub test_initial: ControllerAggregate,
    pub test_tuned: ControllerAggregate,
    pub evaluations: u64,
    /// Evaluations whose candidate could not be built or did not run (counted as +∞).
    #[serde(default)]
    pub failed_evaluations: u64,
    pub iterations: u64,
    pub train_samples: u64,
    pub test_samples: u64,
}

struct Objective<'a, E: Evaluate, B> {
    spec: &'a SweepSpec,
    evaluator: &'a E,
    build: &'a B,
    initial: &'a [f64],
    samples: &'a [Sample],
    scenarios: &'a [E::Scenario],
    statistic: Statistic,
    options: RunOptions,
    evaluations: Arc<AtomicU64>,
    failed: AtomicU64,
}

impl<E, B> Objective<'_, E, B>
where
    E: Evaluate,
    B: Fn(&[f64]) -> Result<E::Controller, String>,
{
    fn values(&self, x: &[f64]) -> Vec<f64> {
        self.initial
            .iter()
            .zip(x)
            .map(|(v0, xi)| v0 * xi.exp())
            .collect()
    }

    /// The statistic over the training set; +∞ where the controller cannot be built or a run
    /// fails (an unstable gain set), so the simplex moves away from it.
    fn value(&self, values: &[f64]) -> f64 {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let fail = || {
            self.failed.fetch_add(1, Ordering::Relaxed);
            f64::INFINITY
        };
        let Ok(c) = (self.build)(values) else {
            return fail();
        };
        let controllers = [("candidate".to_string(), c)];
        match run_prepared(
            self.spec,
            self.evaluator,
            &controllers,
            self.samples,
            self.scenarios,
            self.options,
        ) {
            Ok(records) => {
                let peaks: Vec<f64> = records.iter().map(|r| r.peak_offset_mm).collect();
                statistic(&peaks, self.statistic).unwrap_or_else(fail)
            }
            Err(_) => fail(),
        }
    }
}

impl<E, B> CostFunction for &Objective<'_, E, B>
where
    E: Evaluate,
    B: Fn(&[f64]) -> Result<E::Controller, String>,
{
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.value(&self.values(x)))
    }
}

/// The tuning's progress on stderr (when [`RunOptions::progress`]): a line at each new best and
/// at least every tenth iteration, so that a long `optimize` shows it is moving.
struct ProgressLog {
    statistic: &'static str,
    initial_mm: f64,
    max_iterations: u64,
    evaluations: Arc<AtomicU64>,
    start: Instant,
    last_best: f64,
}

impl ProgressLog {
    /// The line after `iteration` iterations (1 for the first) with the best cost so far
    /// `best_mm`, if one is due.
    fn line(
        &mut self,
        iteration: u64,
        best_mm: f64,
        evaluations: u64,
        elapsed: f64,
    ) -> Option<String> {
        let improved = best_mm < self.last_best;
        if !(improved || iteration % 10 == 0) {
            return None;
        }
        self.last_best = self.last_best.min(best_mm);
        Some(format!(
            "optimize: iteration {iteration}/{}, best {} {best_mm:.4} mm on the training set (initial {:.4} mm), {evaluations} evaluations, {elapsed:.1} s",
            self.max_iterations, self.statistic, self.initial_mm
        ))
    }
}

impl<I: State<Float = f64>> Observe<I> for ProgressLog {
    fn observe_iter(&mut self, state: &I, _kv: &KV) -> Result<(), argmin::core::Error> {
        let evaluations = self.evaluations.load(Ordering::Relaxed);
        let elapsed = self.start.elapsed().as_secs_f64();
        if let Some(line) = self.line(
            state.get_iter() + 1,
            state.get_best_cost(),
            evaluations,
            elapsed,
        ) {
            eprintln!("{line}");
        }
        Ok(())
    }
}

/// Tunes the parameters `names` (starting at `initial`, all > 0) of the controller that
/// `build` makes from them.
pub fn optimize<E, B>(
    spec: &SweepSpec,
    settings: &OptimizeSpec,
    evaluator: &E,
    names: &[String],
    initial: &[f64],
    build: &B,
    options: RunOptions,
) -> Result<Outcome, SweepError>
where
    E: Evaluate,
    B: Fn(&[f64]) -> Result<E::Controller, String>,
{
    // A spec or settings built in code (their fields are public) get a spec file's checks.
    spec.validate(&evaluator.parameters())?;
    settings.validate()?;
    if names.is_empty() || names.len() != initial.len() {
        return Err(SweepError::Optimize(
            "name at least one parameter to tune, each with an initial value".into(),
        ));
    }
    for (n, v) in names.iter().zip(initial) {
        if !(v.is_finite() && *v > 0.0) {
            return Err(SweepError::Optimize(format!(
                "parameter `{n}` starts at {v}: tuning works in log space and needs a positive initial value"
            )));
        }
    }
    let train = draw_samples(spec, spec.seed, 0..settings.train_samples);
    let test = draw_samples(spec, held_out_seed(spec.seed), 0..settings.test_samples);
    let train_scenarios = prepare_samples(evaluator, &train, options.jobs)?;
    // The held-out set runs after the tuning: a bad draw in it must stop the command now,
    // not after hours of tuning.
    check_samples(
        evaluator,
        spec,
        held_out_seed(spec.seed),
        0..settings.test_samples,
        options.jobs,
    )
    .map_err(|e| match e {
        // Its indices are those of the held-out seed stream, not the training set's.
        SweepError::Scenario { .. } => SweepError::Optimize(format!(
            "held-out set (optimize.test_samples, a seed stream of its own): {e}"
        )),
        e => e,
    })?;
    let objective = Objective {
        spec,
        evaluator,
        build,
        initial,
        samples: &train,
        scenarios: &train_scenarios,
        statistic: settings.statistic,
        options: RunOptions {
            progress: false,
            ..options
        },
        evaluations: Arc::new(AtomicU64::new(0)),
        failed: AtomicU64::new(0),
    };
    let train_initial_mm = objective.value(initial);
    if !train_initial_mm.is_finite() {
        return Err(SweepError::Optimize(
            "the initial controller already fails on the training set; start from parameters that run".into(),
        ));
    }
    let n = names.len();
    let mut simplex = vec![vec![0.0; n]];
    for i in 0..n {
        let mut v = vec![0.0; n];
        v[i] = settings.initial_step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-4)
        .map_err(|e| SweepError::Optimize(e.to_string()))?;
    let max_iters = settings.max_iterations;
    let mut executor = Executor::new(&objective, solver).configure(|s| s.max_iters(max_iters));
    if options.progress {
        executor = executor.add_observer(
            ProgressLog {
                statistic: settings.statistic.name(),
                initial_mm: train_initial_mm,
                max_iterations: max_iters,
                evaluations: Arc::clone(&objective.evaluations),
                start: Instant::now(),
                last_best: f64::INFINITY,
            },
            ObserverMode::Always,
        );
    }
    let result = executor
        .run()
        .map_err(|e| SweepError::Optimize(e.to_string()))?;
    let state = result.state();
    let best_x = state
        .get_best_param()
        .cloned()
        .ok_or_else(|| SweepError::Optimize("Nelder–Mead returned no point".into()))?;
    let iterations = state.get_iter();
    let mut tuned = objective.values(&best_x);
    let mut train_tuned_mm = objective.value(&tuned);
    // Never report a "tuned" controller that is worse than where it started.
    if train_tuned_mm > train_initial_mm {
        tuned = initial.to_vec();
        train_tuned_mm = train_initial_mm;
    }
    let evaluations = objective.evaluations.load(Ordering::Relaxed);
    let failed_evaluations = objective.failed.load(Ordering::Relaxed);

    let c0 = build(initial).map_err(SweepError::Optimize)?;
    let c1 = build(&tuned).map_err(SweepError::Optimize)?;
    let controllers = [("initial".to_string(), c0), ("tuned".to_string(), c1)];
    let mut test_spec = spec.clone();
    test_spec.controllers = vec!["initial".into(), "tuned".into()];
    test_spec.samples = settings.test_samples;
    test_spec.seed = held_out_seed(spec.seed);
    // The held-out set takes seconds: no progress of its own in the tuning's log.
    let quiet = RunOptions {
        progress: false,
        ..options
    };
    let records = run_samples(&test_spec, evaluator, &controllers, &test, quiet)?;
    let stat_of = |label: &str| {
        let v: Vec<f64> = records
            .iter()
            .filter(|r| r.controller == label)
            .map(|r| r.peak_offset_mm)
            .collect();
        statistic(&v, settings.statistic).unwrap_or(f64::NAN)
    };
    let agg = aggregate(&test_spec, &records);
    let [test_initial, test_tuned]: [ControllerAggregate; 2] = agg
        .controllers
        .try_into()
        .map_err(|_| SweepError::Optimize("held-out aggregate is incomplete".into()))?;
    Ok(Outcome {
        statistic: settings.statistic,
        names: names.to_vec(),
        initial: initial.to_vec(),
        tuned,
        train_initial_mm,
        train_tuned_mm,
        test_initial_mm: stat_of("initial"),
        test_tuned_mm: stat_of("tuned"),
        test_initial,
        test_tuned,
        evaluations,
        failed_evaluations,
        iterations,
        train_samples: settings.train_samples,
        test_samples: settings.test_samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_progress_log_writes_at_each_new_best_and_every_tenth_iteration() {
        let mut log = ProgressLog {
            statistic: "p95",
            initial_mm: 2.5,
            max_iterations: 30,
            evaluations: Arc::new(AtomicU64::new(0)),
            start: Instant::now(),
            last_best: f64::INFINITY,
        };
        assert_eq!(
            log.line(1, 2.0, 4, 1.25).as_deref(),
            Some("optimize: iteration 1/30, best p95 2.0000 mm on the training set (initial 2.5000 mm), 4 evaluations, 1.2 s")
        );
        // No better: nothing until the tenth iteration.
        assert_eq!(log.line(2, 2.0, 6, 2.0), None);
        assert!(log.line(10, 2.0, 20, 9.0).is_some());
        // Better: a line at once.
        assert!(log.line(11, 1.5, 22, 10.0).is_some());
        assert_eq!(log.line(12, 1.5, 24, 11.0), None);
    }
}
