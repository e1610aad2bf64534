//! `antisway tune`: the paper's section 5.1 on the simulated plant.
//!
//! - **Ultimate gain** (Ziegler–Nichols, the paper's "critical proportion" method): a P-only
//!   loop on the crossing's calm scenario with the plan frozen and the robot released from a
//!   small body tilt; Kp is raised (bisection on log Kp) until the oscillation no longer
//!   decays — Ku — and Tu is the period of that oscillation. The classic ZN PID gains follow:
//!   Kp = 0.6 Ku, Ki = 1.2 Ku/Tu, Kd = 0.075 Ku·Tu.
//! - **Optimisation**: Nelder–Mead (argmin) on log Kp, log Ki, log Kd minimising the largest
//!   peak |δ| over the paper's five cases, starting from the paper's gains. Peak |δ| alone
//!   rewards gains beyond the ultimate gain (the speed limit turns the instability into a
//!   tiny fast limit cycle), so every case is also run with the servo's lag doubled — a
//!   plant the tuned loop must survive — and the worst of all counts.
use antisway_control::config::{ControllerConfig, ControllerKind};
use antisway_sim::{builtin, run, Model, Scenario};
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use serde::Serialize;

use crate::cases::{Case, PAPER_CASES};
use crate::controllers::build_controller;
use crate::reproduce::case_model;
use crate::ExperimentError;

/// Settings of the ultimate-gain experiment.
#[derive(Clone, Debug)]
pub struct UltimateGainOptions {
    /// Built-in scenario to run it on.
    pub scenario: String,
    /// Initial body tilt that excites the loop (rad).
    pub initial_tilt: f64,
    /// Length of each trial (s).
    pub duration: f64,
    /// Kp search bracket (rad/s per mm).
    pub kp_range: (f64, f64),
    /// Bisection steps on log Kp.
    pub iterations: usize,
}

impl Default for UltimateGainOptions {
    fn default() -> Self {
        UltimateGainOptions {
            scenario: "paper-calm".into(),
            initial_tilt: 0.01,
            duration: 4.0,
            kp_range: (0.01, 100.0),
            iterations: 24,
        }
    }
}

/// One P-only trial.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Trial {
    pub kp: f64,
    /// Oscillation amplitude of δ in the last quarter of the trial (m).
    pub amplitude: f64,
    /// That amplitude over the one in the quarter before it (≥ 1: not decaying).
    pub amplitude_ratio: f64,
    /// Mean period of the oscillation late in the trial (s); NaN when it has died out.
    pub period_s: f64,
}

/// What the ultimate-gain experiment found.
#[derive(Clone, Debug, Serialize)]
pub struct UltimateGain {
    pub ku: f64,
    pub tu_s: f64,
    /// Classic Ziegler–Nichols PID gains from Ku, Tu (rad/s per mm, per mm·s, per mm/s).
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub trials: Vec<Trial>,
}

fn trial_model(opts: &UltimateGainOptions) -> Result<Model, ExperimentError> {
    let text = builtin::scenario_text(&opts.scenario).ok_or_else(|| {
        ExperimentError::Invalid(format!(
            "--scenario {}: the ultimate-gain experiment takes a built-in scenario name only \
             (not a file; known: {})",
            opts.scenario,
            builtin::SCENARIOS.map(|(n, _)| n).join(", ")
        ))
    })?;
    let mut s = Scenario::from_toml_str(text)?;
    s.plan.rear_pitch_peak = 0.0;
    s.wind.side = antisway_sim::scenario::WindSide::None;
    s.swing.initial_body_tilt = opts.initial_tilt;
    s.duration = opts.duration;
    Ok(s.build()?)
}

/// Runs one P-only trial: amplitude of δ about its final mean in the last quarter of the
/// trial over that in the third quarter, and the period from zero crossings.
pub fn p_only_trial(model: &Model, kp: f64) -> Result<Trial, ExperimentError> {
    let mut cfg = ControllerConfig::of_kind(ControllerKind::Pid);
    cfg.pid.kp = kp;
    cfg.pid.ki = 0.0;
    cfg.pid.kd = 0.0;
    let mut ctl = build_controller(&cfg, model, std::path::Path::new("."))?;
    let r = antisway_sim::try_run(model, ctl.as_mut(), true)?;
    let tr = r.trace.unwrap_or_default();
    let n = tr.len();
    let (q2, q3) = (n / 2..3 * n / 4, 3 * n / 4..n);
    let mean = tr[q3.clone()].iter().map(|s| s.body_offset).sum::<f64>() / q3.len() as f64;
    let amp = |r: std::ops::Range<usize>| {
        tr[r]
            .iter()
            .map(|s| (s.body_offset - mean).abs())
            .fold(0.0, f64::max)
    };
    let (a_early, a_late) = (amp(q2), amp(q3.clone()));
    let ratio = if a_early > 0.0 { a_late / a_early } else { 0.0 };
    let late = &tr[q3];
    let crossings: Vec<f64> = late
        .windows(2)
        .filter(|w| (w[0].body_offset - mean) * (w[1].body_offset - mean) < 0.0)
        .map(|w| w[1].time)
        .collect();
    let period = if crossings.len() >= 3 && a_late > 1e-7 {
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
    } else {
        f64::NAN
    };
    Ok(Trial {
        kp,
        amplitude: a_late,
        amplitude_ratio: ratio,
        period_s: period,
    })
}

/// The ultimate-gain experiment.
pub fn ultimate_gain(opts: &UltimateGainOptions) -> Result<UltimateGain, ExperimentError> {
    let model = trial_model(opts)?;
    let (mut lo, mut hi) = opts.kp_range;
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Err(ExperimentError::Invalid(
            "kp range must be 0 < lo < hi".into(),
        ));
    }
    let mut trials = Vec::new();
    // Sustained: a real oscillation (≥ 1 µm, with a period) that keeps ≥ 80 % of its
    // amplitude from one quarter of the trial to the next. Above Ku the speed limit turns
    // the growing oscillation into a limit cycle whose ratio settles near 1 from below;
    // below Ku the release transient has decayed to rounding noise by then.
    let sustained =
        |t: &Trial| t.amplitude >= 1e-6 && t.period_s.is_finite() && t.amplitude_ratio >= 0.8;
    let t_lo = p_only_trial(&model, lo)?;
    let t_hi = p_only_trial(&model, hi)?;
    trials.push(t_lo);
    trials.push(t_hi);
    if sustained(&t_lo) {
        return Err(ExperimentError::Invalid(format!(
            "already oscillating at Kp = {lo}: lower the bracket"
        )));
    }
    if !sustained(&t_hi) {
        return Err(ExperimentError::Invalid(format!(
            "no sustained oscillation up to Kp = {hi}: raise the bracket"
        )));
    }
    let mut at_hi = t_hi;
    for _ in 0..opts.iterations {
        let mid = (lo * hi).sqrt();
        let t = p_only_trial(&model, mid)?;
        trials.push(t);
        if sustained(&t) {
            hi = mid;
            at_hi = t;
        } else {
            lo = mid;
        }
    }
    let ku = hi;
    let tu = at_hi.period_s;
    if !tu.is_finite() {
        return Err(ExperimentError::Invalid(
            "the oscillation at Ku has no measurable period".into(),
        ));
    }
    Ok(UltimateGain {
        ku,
        tu_s: tu,
        kp: 0.6 * ku,
        ki: 1.2 * ku / tu,
        kd: 0.075 * ku * tu,
        trials,
    })
}

/// Settings of the optimisation.
#[derive(Clone, Debug)]
pub struct OptimiseOptions {
    /// The controller to tune (its `pid` gains, the base gains of a fuzzy PID).
    pub start: ControllerConfig,
    pub cases: Vec<Case>,
    pub max_iters: u64,
    pub base_dir: std::path::PathBuf,
    /// Each case is also run with the servo time constant multiplied by this (1 = off).
    pub robustness_lag_factor: f64,
}

impl Default for OptimiseOptions {
    fn default() -> Self {
        OptimiseOptions {
            start: ControllerConfig::of_kind(ControllerKind::Pid),
            cases: PAPER_CASES.to_vec(),
            max_iters: 60,
            robustness_lag_factor: 2.0,
            base_dir: "controllers".into(),
        }
    }
}

/// What the optimisation found.
#[derive(Clone, Debug, Serialize)]
pub struct Optimised {
    pub start_cost_mm: f64,
    pub cost_mm: f64,
    pub evaluations: u64,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// The tuned controller, ready to write as TOML.
    #[serde(skip)]
    pub config: ControllerConfig,
}

/// `start` with the gains e^x (x = log Kp, log Ki, log Kd).
fn with_log_gains(start: &ControllerConfig, x: &[f64]) -> ControllerConfig {
    let mut c = start.clone();
    c.pid.kp = x[0].exp();
    c.pid.ki = x[1].exp();
    c.pid.kd = x[2].exp();
    c
}

/// Nelder–Mead's initial simplex on log gains: the start and each log gain moved by ln 2.
fn log_gain_simplex(g: &antisway_control::config::PidConfig) -> Vec<Vec<f64>> {
    let x0 = vec![g.kp.ln(), g.ki.ln(), g.kd.ln()];
    let mut simplex = vec![x0.clone()];
    for i in 0..3 {
        let mut x = x0.clone();
        x[i] += std::f64::consts::LN_2;
        simplex.push(x);
    }
    simplex
}

struct PeakCost {
    models: Vec<Model>,
    evaluations: std::sync::atomic::AtomicU64,
    start: ControllerConfig,
    base_dir: std::path::PathBuf,
}

impl PeakCost {
    fn config(&self, x: &[f64]) -> ControllerConfig {
        with_log_gains(&self.start, x)
    }
    /// Largest peak |δ| (mm) over the cases.
    fn peak(&self, c: &ControllerConfig) -> Result<f64, ExperimentError> {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut worst: f64 = 0.0;
        for m in &self.models {
            let mut ctl = build_controller(c, m, &self.base_dir)?;
            // A diverged run's peak is NaN, which f64::max would drop: it is refused instead.
            let peak = antisway_sim::try_run(m, &mut ctl, false)?
                .summary
                .peak_offset_mm;
            worst = worst.max(peak);
        }
        Ok(worst)
    }
}

impl CostFunction for PeakCost {
    type Param = Vec<f64>;
    type Output = f64;
    /// A candidate whose controller cannot be built (its gains overflow: the simplex
    /// doubles them) or whose run diverges is infinitely bad. (argmin's Nelder–Mead panics
    /// on an error from here; the start's errors are reported before the search.)
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.peak(&self.config(x)).unwrap_or(f64::INFINITY))
    }
}

/// Nelder–Mead on (log Kp, log Ki, log Kd), cost = the largest peak |δ| over the cases.
/// Refuses kinds without PID gains (their result would be the start, relabelled "tuned")
/// and `max_iters = 0` (argmin would still return the best initial-simplex vertex).
pub fn optimise(opts: &OptimiseOptions) -> Result<Optimised, ExperimentError> {
    let kind = opts.start.kind;
    if !kind.uses_pid_gains() {
        let tunable: Vec<&str> = ControllerKind::ALL
            .into_iter()
            .filter(|k| k.uses_pid_gains())
            .map(|k| k.name())
            .collect();
        return Err(ExperimentError::Invalid(format!(
            "controller `{}` is of kind `{}`, which has no PID gains: this optimisation tunes \
             pid.kp, pid.ki, pid.kd of kinds {}{}",
            opts.start.display_name(),
            kind.name(),
            tunable.join(", "),
            if kind == ControllerKind::Adrc {
                " (ADRC's bandwidths: `antisway optimize` with \
                 tune = [\"adrc.controller_bandwidth\", \"adrc.observer_bandwidth\"])"
            } else {
                " (`none` has nothing to tune)"
            }
        )));
    }
    if opts.max_iters == 0 {
        return Err(ExperimentError::Invalid(
            "max iterations = 0: Nelder–Mead needs at least 1 (its initial simplex alone \
             already moves the gains)"
                .into(),
        ));
    }
    let g = &opts.start.pid;
    for (name, v) in [("kp", g.kp), ("ki", g.ki), ("kd", g.kd)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(ExperimentError::Invalid(format!(
                "pid.{name} = {v}: the optimisation works on log gains and needs a positive start"
            )));
        }
    }
    let f = opts.robustness_lag_factor;
    if !(f.is_finite() && f >= 1.0) {
        return Err(ExperimentError::Invalid(format!(
            "robustness lag factor {f}: must be ≥ 1"
        )));
    }
    let mut models = opts
        .cases
        .iter()
        .map(case_model)
        .collect::<Result<Vec<_>, _>>()?;
    if f > 1.0 {
        let slower: Vec<Model> = models
            .iter()
            .map(|m| {
                let mut m = m.clone();
                m.servo.time_constant *= f;
                m
            })
            .collect();
        models.extend(slower);
    }
    let cost = PeakCost {
        evaluations: 0.into(),
        models,
        start: opts.start.clone(),
        base_dir: opts.base_dir.clone(),
    };
    let start_cost = cost.peak(&opts.start)?;
    let solver = NelderMead::new(log_gain_simplex(g))
        .with_sd_tolerance(1e-4)
        .map_err(|e| ExperimentError::Invalid(e.to_string()))?;
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(opts.max_iters))
        .run()
        .map_err(|e| ExperimentError::Invalid(format!("optimisation: {e}")))?;
    let state = res.state();
    let best = state
        .best_param
        .clone()
        .ok_or_else(|| ExperimentError::Invalid("optimisation found no point".into()))?;
    let config = res
        .problem
        .problem
        .as_ref()
        .map(|p| p.config(&best))
        .ok_or_else(|| ExperimentError::Invalid("optimisation lost its problem".into()))?;
    let evaluations = res.problem.problem.as_ref().map_or(0, |p| {
        p.evaluations.load(std::sync::atomic::Ordering::Relaxed)
    });
    Ok(Optimised {
        start_cost_mm: start_cost,
        cost_mm: state.best_cost,
        evaluations,
        kp: config.pid.kp,
        ki: config.pid.ki,
        kd: config.pid.kd,
        config,
    })
}

/// Largest delay margin the margin design may be asked to keep (s).
pub const MAX_DELAY_MARGIN_S: f64 = 1.0;

/// Settings of the margin-constrained linear design ([`design_for_margins`]).
#[derive(Clone, Debug)]
pub struct MarginDesignOptions {
    /// The PID to start from (its settings are kept; only Kp, Ki, Kd move).
    pub start: ControllerConfig,
    /// Built-in scenario whose plant is linearised (its name in reports)…
    pub scenario: String,
    /// …or this model instead (a scenario file the caller built).
    pub plant: Option<Model>,
    /// Plan times of the operating points (s); those beyond the run's end are replaced by the
    /// end.
    pub times: Vec<f64>,
    /// Bounds every loop (slip and stick, at every operating point) must meet.
    pub min_delay_margin_s: f64,
    pub min_modulus_margin: f64,
    pub max_iters: u64,
    /// For the check of the result in simulation: the paper's cases (with `plant`, that
    /// plant's crossing instead).
    pub cases: Vec<Case>,
    pub base_dir: std::path::PathBuf,
}

impl Default for MarginDesignOptions {
    fn default() -> Self {
        MarginDesignOptions {
            start: ControllerConfig::of_kind(ControllerKind::Pid),
            scenario: "paper-tail".into(),
            plant: None,
            // The plan's start, the rear arm rising, the wind (15–25 s), the return, the end.
            times: vec![0.0, 10.0, 20.0, 30.0, 41.05],
            min_delay_margin_s: 0.020,
            min_modulus_margin: 0.5,
            max_iters: 200,
            cases: PAPER_CASES.to_vec(),
            base_dir: "controllers".into(),
        }
    }
}

/// The worst of a law's loops over the operating points.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct WorstLoop {
    /// The slowest closed-loop decay rate −ln max|z| / T (1/s; negative: unstable).
    pub decay_rate: f64,
    pub delay_margin_s: f64,
    pub modulus_margin: f64,
}

/// What the margin-constrained design found, and how it does in simulation.
#[derive(Clone, Debug, Serialize)]
pub struct MarginDesign {
    /// The operating points' plan times (s).
    pub times: Vec<f64>,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub start: WorstLoop,
    pub designed: WorstLoop,
    pub evaluations: u64,
    /// Peak |δ| (mm) of the start and the designed PID in each of the cases, simulated.
    pub peaks: Vec<(String, f64, f64)>,
    #[serde(skip)]
    pub config: ControllerConfig,
}

struct MarginCost {
    model: Model,
    plants: Vec<antisway_sim::linear::LinearPlant>,
    start: ControllerConfig,
    min_delay_margin_s: f64,
    min_modulus_margin: f64,
    evaluations: std::sync::atomic::AtomicU64,
}

impl MarginCost {
    fn config(&self, x: &[f64]) -> ControllerConfig {
        with_log_gains(&self.start, x)
    }

    fn worst(&self, c: &ControllerConfig) -> Result<WorstLoop, ExperimentError> {
        self.evaluations
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let law =
            crate::linear::linear_controller(c, &self.model, std::path::Path::new("."), 0.0, 0.0)?
                .pid;
        let mut w = WorstLoop {
            decay_rate: f64::INFINITY,
            delay_margin_s: f64::INFINITY,
            modulus_margin: f64::INFINITY,
        };
        for p in &self.plants {
            let l = antisway_analysis::Loop::new(
                p,
                &law,
                self.model.control_period,
                self.model.sensor.latency_periods,
            )
            .map_err(|e| ExperimentError::Invalid(e.to_string()))?;
            let a = antisway_analysis::analyze(&l, p.regime);
            w.decay_rate = w
                .decay_rate
                .min(-a.spectral_radius.ln() / self.model.control_period);
            // No gain crossover: no finite delay margin (the loop tolerates any delay).
            if let Some(d) = a.margins.delay_margin_s {
                w.delay_margin_s = w.delay_margin_s.min(d);
            }
            w.modulus_margin = w.modulus_margin.min(a.margins.modulus_margin);
        }
        Ok(w)
    }

    /// −(worst decay rate), or +∞ where a bound is missed (Nelder–Mead minimises).
    fn cost_of(&self, w: &WorstLoop) -> f64 {
        if w.decay_rate > 0.0
            && w.delay_margin_s >= self.min_delay_margin_s
            && w.modulus_margin >= self.min_modulus_margin
        {
            -w.decay_rate
        } else {
            f64::INFINITY
        }
    }
}

impl CostFunction for MarginCost {
    type Param = Vec<f64>;
    type Output = f64;
    /// A candidate whose loop cannot be analysed (its gains overflow the loop's matrix) is
    /// infinitely bad, as in [`PeakCost`]'s.
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self
            .worst(&self.config(x))
            .map_or(f64::INFINITY, |w| self.cost_of(&w)))
    }
}

/// PID gains designed on the linearised loop: Nelder–Mead on (log Kp, log Ki, log Kd)
/// maximising the slowest closed-loop decay rate over both contact regimes at every
/// operating point, with every loop's delay margin and modulus margin kept at or above the
/// bounds; the result is then simulated on the paper's cases beside the start. Only the
/// `pid` kind (a fuzzy PID's schedule moves its gains away from any one design point).
pub fn design_for_margins(opts: &MarginDesignOptions) -> Result<MarginDesign, ExperimentError> {
    if opts.start.kind != ControllerKind::Pid {
        return Err(ExperimentError::Invalid(format!(
            "controller `{}` is of kind `{}`: the margin design tunes a fixed-gain `pid` (a fuzzy PID's schedule moves its gains away from any one design point; `antisway optimize` tunes those over sampled scenarios)",
            opts.start.display_name(),
            opts.start.kind.name()
        )));
    }
    if opts.max_iters == 0 {
        return Err(ExperimentError::Invalid(
            "max iterations = 0: Nelder–Mead needs at least 1".into(),
        ));
    }
    for (name, v) in [
        ("minimum delay margin", opts.min_delay_margin_s),
        ("minimum modulus margin", opts.min_modulus_margin),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ExperimentError::Invalid(format!(
                "{name} {}: must be a positive number",
                antisway_sim::readable_number(v, None)
            )));
        }
    }
    // A loop that must tolerate more delay than a whole crossing lasts has no design: the
    // bound is a slip of the unit (it is in ms on the command line).
    if opts.min_delay_margin_s > MAX_DELAY_MARGIN_S {
        return Err(ExperimentError::Invalid(format!(
            "minimum delay margin {} ms: at most {} ms (more than a second of loop delay is no design bound; is the value in µs?)",
            antisway_sim::readable_number(opts.min_delay_margin_s * 1e3, None),
            MAX_DELAY_MARGIN_S * 1e3
        )));
    }
    if opts.min_modulus_margin >= 1.0 {
        return Err(ExperimentError::Invalid(format!(
            "minimum modulus margin {}: must be below 1 (min |1 + L| of a loop with any gain at all is below 1)",
            opts.min_modulus_margin
        )));
    }
    let g = &opts.start.pid;
    for (name, v) in [("kp", g.kp), ("ki", g.ki), ("kd", g.kd)] {
        if !(v > 0.0 && v.is_finite()) {
            return Err(ExperimentError::Invalid(format!(
                "pid.{name} = {}: the design works on log gains and needs a positive start",
                antisway_sim::readable_number(v, None)
            )));
        }
    }
    let model = match &opts.plant {
        Some(m) => m.clone(),
        None => {
            let text = builtin::scenario_text(&opts.scenario).ok_or_else(|| {
                ExperimentError::Invalid(format!("no built-in scenario `{}`", opts.scenario))
            })?;
            Scenario::from_toml_str(text)?.build()?
        }
    };
    if opts.times.is_empty() {
        return Err(ExperimentError::Invalid(
            "the design needs at least one operating point".into(),
        ));
    }
    let end = model.start_time + model.duration();
    let mut times: Vec<f64> = opts.times.iter().map(|&t| t.min(end)).collect();
    times.dedup();
    let mut plants = Vec::new();
    for &t in &times {
        for regime in [
            antisway_sim::linear::Regime::Slip,
            antisway_sim::linear::Regime::Stick,
        ] {
            plants.push(model.linearize(regime, t)?);
        }
    }
    let cost = MarginCost {
        model,
        plants,
        start: opts.start.clone(),
        min_delay_margin_s: opts.min_delay_margin_s,
        min_modulus_margin: opts.min_modulus_margin,
        evaluations: 0.into(),
    };
    let start = cost.worst(&opts.start)?;
    if !cost.cost_of(&start).is_finite() {
        return Err(ExperimentError::Invalid(format!(
            "the start `{}` misses a bound (worst decay rate {:.3}/s, delay margin {:.1} ms, modulus margin {:.3}; bounds {:.1} ms, {:.3}): start from gains that meet them (`antisway analyze` shows a law's margins) or relax the bounds",
            opts.start.display_name(),
            start.decay_rate,
            start.delay_margin_s * 1e3,
            start.modulus_margin,
            opts.min_delay_margin_s * 1e3,
            opts.min_modulus_margin
        )));
    }
    let solver = NelderMead::new(log_gain_simplex(g))
        .with_sd_tolerance(1e-6)
        .map_err(|e| ExperimentError::Invalid(e.to_string()))?;
    let res = Executor::new(cost, solver)
        .configure(|s| s.max_iters(opts.max_iters))
        .run()
        .map_err(|e| ExperimentError::Invalid(format!("design: {e}")))?;
    let best = res
        .state()
        .best_param
        .clone()
        .ok_or_else(|| ExperimentError::Invalid("the design found no point".into()))?;
    let problem = res
        .problem
        .problem
        .as_ref()
        .ok_or_else(|| ExperimentError::Invalid("the design lost its problem".into()))?;
    let config = problem.config(&best);
    let designed = problem.worst(&config)?;
    let evaluations = problem
        .evaluations
        .load(std::sync::atomic::Ordering::Relaxed);
    let checks: Vec<(String, Model)> = match &opts.plant {
        Some(m) => vec![(opts.scenario.clone(), m.clone())],
        None => opts
            .cases
            .iter()
            .map(|c| Ok((c.scenario.to_string(), case_model(c)?)))
            .collect::<Result<_, ExperimentError>>()?,
    };
    let mut peaks = Vec::new();
    for (name, m) in &checks {
        let peak = |c: &ControllerConfig| -> Result<f64, ExperimentError> {
            let mut ctl = build_controller(c, m, &opts.base_dir)?;
            Ok(run(m, &mut ctl, false).summary.peak_offset_mm)
        };
        peaks.push((name.clone(), peak(&opts.start)?, peak(&config)?));
    }
    Ok(MarginDesign {
        times,
        kp: config.pid.kp,
        ki: config.pid.ki,
        kd: config.pid.kd,
        start,
        designed,
        evaluations,
        peaks,
        config,
    })
}
