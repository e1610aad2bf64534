//! The sweep's [`Evaluate`] for the real simulator (`antisway-sim`) and controllers
//! (`antisway-control`).
//!
//! A spec samples scenario fields either by a friendly name (below) or by the field's dotted
//! path in the scenario TOML (e.g. `wind.edge`, `swing.damping`); the sampled values are
//! written into the base scenario's TOML form and the scenario is re-read, so the simulator's
//! own validation names any value it cannot use.

use std::sync::{Arc, OnceLock};

use antisway_control::config::{build_for_robot, kinematic_input_gain};
use antisway_control::{
    build_tabulated, BalanceTable, Controller, ControllerConfig, ControllerKind, EngineSchedule,
    GainCorrection, GainSchedule, GainTable, SharedTables, DEFAULT_BALANCE_TABLE_POINTS,
};
use antisway_fuzzy::Engine;
use antisway_model::Robot;
use antisway_sim::{Model, Scenario, Trajectory};
use rayon::prelude::*;

use crate::evaluate::{Evaluate, Metrics};
use crate::record::readable_value;
use crate::sample::Sample;
use crate::spec::{Distribution, SweepSpec, Value};

/// Friendly parameter names: (name, dotted scenario path, unit and meaning).
pub const ALIASES: [(&str, &str, &str); 14] = [
    ("static_friction_torque", "friction.static_torque", "N·m, mean static limit f_max·r along the line (the kinetic torque keeps the base scenario's ratio to it)"),
    ("friction_variation", "friction.variation", "standard deviation of the log of the along-line friction factor"),
    ("wind_speed", "wind.speed", "m/s, turned into force by F = ½ρAV² (replaces wind.force)"),
    ("wind_force", "wind.force", "N (replaces wind.speed)"),
    ("wind_side", "wind.side", "\"none\" | \"tail\" | \"head\""),
    ("wind_start", "wind.start", "s"),
    ("wind_duration", "wind.duration", "s"),
    (
        "gust_intensity",
        "wind.gust_amplitude",
        "m/s, amplitude A of the 1 − cos gust on top of the wind speed",
    ),
    ("gust_start", "wind.gust_start", "s"),
    ("gust_duration", "wind.gust_duration", "s"),
    ("turbulence_intensity", "wind.turbulence_intensity", "σ_u / V of the Dryden turbulence"),
    ("payload_mass", "robot.payload_mass", "kg carried at the control box centre"),
    ("sensor_noise", "sensor.noise_std", "rad, standard deviation of the angle sensor's noise"),
    ("sensor_bias", "sensor.bias", "rad, the angle sensor's bias"),
];

/// The simulator as a sweep model.
pub struct SimEvaluator {
    base: Scenario,
    base_table: toml::Table,
    robot: Robot,
    /// The robot the controllers' inverse statics use: the base scenario's, not a sample's
    /// (a controller does not know the payload it carries).
    nominal_robot: Robot,
    /// b0 of the nominal robot, for the observers.
    input_gain: Option<f64>,
    /// The nominal robot's zero-load inverse statics, tabulated on first use by a
    /// tabulated feedforward controller and shared by all its runs.
    balance_table: OnceLock<Option<Arc<BalanceTable>>>,
    rear_trajectory: Option<Trajectory>,
    known: Vec<String>,
}

/// A controller of a sweep: its description and, when it names a `.fis`/`.fll` file, the
/// fuzzy engine read from it (by the caller, which has a file system).
#[derive(Clone, Debug)]
pub struct SimController {
    pub config: ControllerConfig,
    pub engine: Option<Engine>,
    /// When set, the fuzzy schedule is this table (bilinear interpolation) instead of the
    /// exact engine, and a feedforward controller's inverse statics are tabulated too
    /// ([`BalanceTable`]): a step ~15× (fuzzy) to ~20× (feedforward) cheaper, at the tables'
    /// stated errors (`docs/performance.md`).
    pub table: Option<Arc<GainTable>>,
}

impl SimController {
    /// The kind's paper defaults.
    pub fn of_kind(kind: ControllerKind) -> SimController {
        SimController {
            config: ControllerConfig::of_kind(kind),
            engine: None,
            table: None,
        }
    }

    /// The fuzzy engine this controller schedules its gains with (None for non-fuzzy kinds).
    pub fn schedule_engine(&self) -> Result<Option<Engine>, String> {
        if !self.config.kind.needs_schedule() {
            return Ok(None);
        }
        match &self.engine {
            Some(e) => Ok(Some(e.clone())),
            None => antisway_control::EngineSchedule::builtin(&self.config.fuzzy.rules)
                .map(|s| Some(s.engine().clone()))
                .map_err(|e| format!("controller `fuzzy.rules`: {e}")),
        }
    }

    /// Switches a fuzzy controller to a `grid` × `grid` table of its schedule; returns the
    /// table's largest error on each output (ΔKp, ΔKi, ΔKd) against the exact engine, at the
    /// cell centres and edge midpoints (where bilinear errors peak).
    pub fn compile_surface(&mut self, grid: usize) -> Result<Option<Vec<f64>>, String> {
        Ok(tabulate_schedules(std::slice::from_mut(self), grid)?
            .pop()
            .flatten())
    }
}

/// Switches every fuzzy controller to a `grid` × `grid` table of its schedule, building
/// each distinct table once (controllers with the same engine and input domains share it);
/// returns per controller the table's largest error on ΔKp, ΔKi, ΔKd (None without a
/// schedule).
pub fn tabulate_schedules(
    controllers: &mut [SimController],
    grid: usize,
) -> Result<Vec<Option<Vec<f64>>>, String> {
    type Key = (Engine, [f64; 2], [f64; 2]);
    let mut built: Vec<(Key, Arc<GainTable>, Vec<f64>)> = Vec::new();
    let mut reports = Vec::with_capacity(controllers.len());
    for c in controllers.iter_mut() {
        let Some(engine) = c.schedule_engine()? else {
            reports.push(None);
            continue;
        };
        let f = &c.config.fuzzy;
        let key = (engine, f.error_range, f.error_rate_range);
        let found = built.iter().find(|(k, _, _)| *k == key);
        let (table, report) = match found {
            Some((_, t, r)) => (t.clone(), r.clone()),
            None => {
                let exact = antisway_control::config::schedule_for(&c.config, Some(key.0.clone()))
                    .map_err(|e| format!("controller `fuzzy`: {e}"))?;
                let t = parallel_gain_table(&exact, f.error_range, f.error_rate_range, grid)?;
                let err = parallel_max_error(&t, &exact);
                let r = vec![err.kp, err.ki, err.kd];
                let t = Arc::new(t);
                built.push((key, t.clone(), r.clone()));
                (t, r)
            }
        };
        c.table = Some(table);
        reports.push(Some(report));
    }
    Ok(reports)
}

/// [`GainTable::tabulate`] with the rows of nodes evaluated in parallel (rayon; one engine
/// per task): the same table, bit for bit.
pub fn parallel_gain_table(
    exact: &EngineSchedule,
    error_range: [f64; 2],
    error_rate_range: [f64; 2],
    grid: usize,
) -> Result<GainTable, String> {
    let (er, ecr) = (
        (error_range[0], error_range[1]),
        (error_rate_range[0], error_rate_range[1]),
    );
    // Bad grids and ranges are refused before any evaluation.
    GainTable::from_nodes(er, ecr, grid, grid, vec![[0.0; 3]; grid * grid])
        .map_err(|e| format!("controller `fuzzy`: {e}"))?;
    let rows: Vec<Vec<[f64; 3]>> = (0..grid)
        .into_par_iter()
        .map_init(
            || exact.clone(),
            |engine, j| {
                (0..grid)
                    .map(|i| {
                        let (e, ec) = GainTable::node_inputs(er, ecr, grid, grid, i, j);
                        let c = engine.corrections(e, ec);
                        [c.kp, c.ki, c.kd]
                    })
                    .collect()
            },
        )
        .collect();
    GainTable::from_nodes(er, ecr, grid, grid, rows.concat())
        .map_err(|e| format!("controller `fuzzy`: {e}"))
}

/// [`GainTable::max_error`] with the rows of the check split between threads.
pub fn parallel_max_error(table: &GainTable, exact: &EngineSchedule) -> GainCorrection {
    (0..table.check_rows())
        .into_par_iter()
        .map_init(
            || exact.clone(),
            |engine, j| table.max_error_rows(engine, j..j + 1),
        )
        .reduce(GainCorrection::default, |a, b| GainCorrection {
            kp: a.kp.max(b.kp),
            ki: a.ki.max(b.ki),
            kd: a.kd.max(b.kd),
        })
}

fn leaf_paths(prefix: &str, t: &toml::Table, out: &mut Vec<String>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => leaf_paths(&path, sub, out),
            toml::Value::Float(_)
            | toml::Value::Integer(_)
            | toml::Value::String(_)
            | toml::Value::Boolean(_) => out.push(path),
            _ => {}
        }
    }
}

impl SimEvaluator {
    /// A model around a base scenario, its base robot (the paper's or a robot file's) and an
    /// optional θ5 trajectory from a CSV (both read by the caller).
    pub fn new(
        base: Scenario,
        robot: Robot,
        rear_trajectory: Option<Trajectory>,
    ) -> Result<SimEvaluator, String> {
        let base_table = toml::Table::try_from(&base).map_err(|e| format!("base scenario: {e}"))?;
        let mut known: Vec<String> = ALIASES.iter().map(|a| a.0.to_string()).collect();
        let mut paths = Vec::new();
        leaf_paths("", &base_table, &mut paths);
        // Optional fields absent from the base scenario can still be sampled.
        for extra in ["wind.speed", "wind.force"] {
            if !paths.iter().any(|p| p == extra) {
                paths.push(extra.into());
            }
        }
        // The seed is the sweep's to set (per sample), the controller section is not the plant.
        paths.retain(|p| {
            p != "seed" && !p.starts_with("controller.") && !p.starts_with("calibration.")
        });
        paths.sort();
        known.extend(paths);
        // Fail early, on the base scenario, rather than on every sample.
        base.build_with(&robot, rear_trajectory.clone())
            .map_err(|e| format!("base scenario: {e}"))?;
        let nominal_robot = base
            .robot(&robot)
            .map_err(|e| format!("base scenario: {e}"))?;
        Ok(SimEvaluator {
            input_gain: kinematic_input_gain(&nominal_robot),
            nominal_robot,
            balance_table: OnceLock::new(),
            base,
            base_table,
            robot,
            rear_trajectory,
            known,
        })
    }

    /// The base scenario.
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// The base scenario's model (of the rear arm's crossing, for a whole crossing): the
    /// nominal plant, e.g. for a linear analysis of a candidate controller.
    pub fn base_model(&self) -> Result<Model, String> {
        self.base
            .build_with(&self.robot, self.rear_trajectory.clone())
            .map_err(|e| format!("base scenario: {e}"))
    }

    /// Spec checks that need the base scenario: a sampled wind speed with no wind side would
    /// silently do nothing.
    pub fn check_spec(&self, spec: &SweepSpec) -> Result<(), String> {
        let p = &spec.parameters;
        let windy = ["wind_speed", "wind_force", "wind.speed", "wind.force"]
            .iter()
            .any(|k| p.contains_key(*k));
        let side_sampled = p.contains_key("wind_side") || p.contains_key("wind.side");
        if windy && !side_sampled && self.base.wind.side == antisway_sim::scenario::WindSide::None {
            return Err(
                "a wind speed or force is sampled but the base scenario's wind.side is \"none\", so it would have no effect: sample `wind_side` or use a windy base scenario".into(),
            );
        }
        for a in ALIASES {
            if p.contains_key(a.0) && p.contains_key(a.1) {
                return Err(format!(
                    "`{}` and `{}` are the same field: sample it once",
                    a.0, a.1
                ));
            }
        }
        self.check_reach(spec)?;
        if (p.contains_key("wind_speed") || p.contains_key("wind.speed"))
            && (p.contains_key("wind_force") || p.contains_key("wind.force"))
        {
            return Err("sample either the wind speed or the wind force, not both".into());
        }
        Ok(())
    }

    /// Every value a distribution can draw must be usable, before any run starts (a sweep
    /// used to stop on the first sample that drew an unusable value, possibly hours in, and
    /// a short sweep passed a spec that a long one would fail). Each parameter is tried at
    /// the ends of its reach (see [`reach`]) and at one inner point, with every other
    /// sampled parameter at its central value, so that parameters which only work together
    /// (a sampled side with a sampled speed) are tried together.
    fn check_reach(&self, spec: &SweepSpec) -> Result<(), String> {
        let p = &spec.parameters;
        let central: Vec<(String, Value)> = p
            .iter()
            .map(|(name, d)| (name.clone(), reach(d)[0].0.clone()))
            .collect();
        let probe = |values: Vec<(String, Value)>| {
            self.prepare(&Sample {
                index: 0,
                simulation_seed: 0,
                values,
            })
            .map(|_| ())
        };
        if let Err(together) = probe(central.clone()) {
            // Blame a parameter whose central value fails on its own, else the combination;
            // named with the keys it comes from (`mean`, the middle of `low` and `high`).
            for ((name, v), dist) in central.iter().zip(p.values()) {
                if let Err(e) = probe(vec![(name.clone(), v.clone())]) {
                    let how = &reach(dist)[0].1;
                    return Err(format!(
                        "`parameters.{name}`: its central value {} ({how}) cannot be used: {e}",
                        readable_value(v)
                    ));
                }
            }
            let said: Vec<String> = central
                .iter()
                .map(|(n, v)| format!("{n} = {}", readable_value(v)))
                .collect();
            return Err(format!(
                "the sampled parameters at their central values ({}) cannot be used together: {together}",
                said.join(", ")
            ));
        }
        for (i, (name, dist)) in p.iter().enumerate() {
            for (v, how) in reach(dist).into_iter().skip(1) {
                let mut values = central.clone();
                values[i].1 = v.clone();
                let Err(e) = probe(values.clone()) else {
                    continue;
                };
                // Uniform draws stay below `high`: the largest value below it is what counts.
                if let (Distribution::Uniform { high, .. }, Value::Number(x)) = (dist, &v) {
                    if x == high {
                        values[i].1 = Value::Number(next_below(*high));
                        if probe(values).is_ok() {
                            continue;
                        }
                    }
                }
                let fix = match dist {
                    Distribution::Normal { .. } => {
                        "; bound it with `min` and `max` (redrawn, never clamped) within what the scenario accepts"
                    }
                    Distribution::LogNormal { .. } => {
                        "; choose mu and sigma so that e^(mu ± 6 sigma) stays within what the scenario accepts, or use a uniform"
                    }
                    Distribution::Uniform { .. } => {
                        "; choose `low` and `high` within what the scenario accepts"
                    }
                    Distribution::Choice { .. } => "; list only values the scenario accepts",
                    Distribution::Constant { .. } => "",
                };
                return Err(format!(
                    "`parameters.{name}`: it can draw {} ({how}), which cannot be used: {e}{fix}",
                    readable_value(&v)
                ));
            }
        }
        Ok(())
    }

    /// The scenario of a sample (sampled values written in, seed set).
    pub fn scenario(&self, sample: &Sample) -> Result<Scenario, String> {
        let mut t = self.base_table.clone();
        for (name, value) in &sample.values {
            let path = ALIASES
                .iter()
                .find(|a| a.0 == name)
                .map(|a| a.1)
                .unwrap_or(name);
            set_path(&mut t, path, value).map_err(|e| format!("parameter `{name}`: {e}"))?;
            match path {
                "wind.speed" => remove_path(&mut t, "wind.force"),
                "wind.force" => remove_path(&mut t, "wind.speed"),
                "friction.static_torque" if name == "static_friction_torque" => {
                    // Keep the base kinetic/static ratio so kinetic never exceeds static.
                    let b = &self.base.friction;
                    if b.static_torque > 0.0 {
                        if let Value::Number(x) = value {
                            let kinetic = x * b.kinetic_torque / b.static_torque;
                            set_path(&mut t, "friction.kinetic_torque", &Value::Number(kinetic))?;
                        }
                    }
                }
                _ => {}
            }
        }
        let mut s: Scenario = toml::Value::Table(t).try_into().map_err(|e| {
            let plain = antisway_model::plain_toml_message(&e.to_string());
            format!(
                "sampled scenario: {}",
                plain.split('\n').collect::<Vec<_>>().join(" ")
            )
        })?;
        s.seed = sample.simulation_seed;
        Ok(s)
    }
}

fn set_path(t: &mut toml::Table, path: &str, value: &Value) -> Result<(), String> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().ok_or("empty parameter path")?;
    let mut cur = t;
    for p in parts {
        cur = match cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        {
            toml::Value::Table(sub) => sub,
            _ => return Err(format!("`{p}` is not a section of the scenario")),
        };
    }
    let new = match (cur.get(last), value) {
        (Some(toml::Value::Integer(_)), Value::Number(x)) => {
            if x.fract() != 0.0 || x.abs() > 9.0e15 {
                return Err(format!(
                    "must be a whole number, got {x}; sample it with `choice`"
                ));
            }
            toml::Value::Integer(*x as i64)
        }
        (Some(toml::Value::Boolean(_)), Value::Number(x)) => toml::Value::Boolean(*x != 0.0),
        (Some(toml::Value::String(_)), Value::Number(x)) => {
            return Err(format!("must be a word, got the number {x}"));
        }
        (Some(toml::Value::Float(_)) | None, Value::Number(x)) => toml::Value::Float(*x),
        (Some(_), Value::Number(_)) => return Err("is not a single number in the scenario".into()),
        (_, Value::Text(s)) => toml::Value::String(s.clone()),
    };
    cur.insert(last.to_string(), new);
    Ok(())
}

fn remove_path(t: &mut toml::Table, path: &str) {
    if let Some((section, key)) = path.split_once('.') {
        if let Some(toml::Value::Table(sub)) = t.get_mut(section) {
            sub.remove(key);
        }
    }
}

/// A sample's model, ready to run.
pub struct SimScenario {
    /// The rear arm's crossing: the whole run unless `crossing` is set. Controllers are
    /// built for its joint limits and control period.
    pub model: Model,
    /// A whole crossing (the base scenario has `[plan.forearm_crossing]`): then a run is
    /// both arms' crossings with one controller, and the metrics are over both.
    pub crossing: Option<antisway_sim::Crossing>,
}

impl SimEvaluator {
    /// The robot the controllers' inverse statics and observers use: the base scenario's,
    /// not a sample's (a controller does not know the payload it carries).
    pub fn nominal_robot(&self) -> &Robot {
        &self.nominal_robot
    }

    /// The controller a config describes, for this model. Like `antisway reproduce`, the
    /// inverse statics take the wind at the box centre (lever 0); unlike it, they use the
    /// base scenario's robot, since a controller does not know a sample's payload. A
    /// tabulated controller is built from the shared tables (nothing solved or allocated
    /// beyond the controller itself).
    pub fn controller(
        &self,
        s: &SimScenario,
        c: &SimController,
    ) -> Result<Box<dyn Controller + Send>, String> {
        let name = || c.config.display_name().to_string();
        if let (Some(table), true) = (&c.table, c.config.kind.needs_schedule()) {
            let balance = if c.config.kind == ControllerKind::FeedforwardFuzzyPid {
                let t = self.balance_table.get_or_init(|| {
                    BalanceTable::for_robot(&self.nominal_robot, 0.0, DEFAULT_BALANCE_TABLE_POINTS)
                        .map(Arc::new)
                });
                Some(t.clone().ok_or_else(|| {
                    format!(
                        "controller `{}`: the robot's rear-pitch range cannot be tabulated",
                        name()
                    )
                })?)
            } else {
                None
            };
            let tables = SharedTables {
                gains: Some(table.clone()),
                balance,
            };
            return build_tabulated(
                &c.config,
                s.model.joint_limits(),
                s.model.control_period,
                &tables,
                self.input_gain,
            )
            .map_err(|e| format!("controller `{}`: {e}", name()));
        }
        build_for_robot(
            &c.config,
            s.model.joint_limits(),
            s.model.control_period,
            &self.nominal_robot,
            0.0,
            c.engine.clone(),
        )
        .map_err(|e| format!("controller `{}`: {e}", name()))
    }
}

/// Runs a whole crossing (`antisway_sim::run`, nothing recorded) and takes the sweep's
/// metrics from its summary. The summary reports δ in mm; the metrics are SI, so peak and
/// standard deviation of δ go through ×10⁻³ (the sweep's CSV writes them ×10³ again, which
/// can move the last of the 17 digits).
pub fn crossing_metrics(model: &Model, controller: &mut dyn Controller) -> Metrics {
    let s = antisway_sim::run(model, controller, false).summary;
    Metrics {
        peak_offset: s.peak_offset_mm * 1e-3,
        std_offset: s.std_offset_mm * 1e-3,
        max_swing_angle: s.max_swing_angle,
        slip_events: s.counters.breakaways as u64,
        peak_joint_speed: s.peak_forearm_speed,
        unresolved_events: s.counters.unresolved_events as u64,
        phase_peaks: None,
    }
}

/// [`crossing_metrics`] of a whole crossing (both arms, one controller), from
/// `antisway_sim::run_crossing`'s summary over both phases; the peak joint speed is the
/// gripping arm's pitch joint's (the forearm's, then the rear arm's).
pub fn whole_crossing_metrics(
    crossing: &antisway_sim::Crossing,
    controller: &mut dyn Controller,
) -> Result<Metrics, String> {
    let r = antisway_sim::run_crossing(crossing, controller, false).map_err(|e| e.to_string())?;
    let phases = [
        r.summary.rear_phase.peak_offset_mm * 1e-3,
        r.summary.forearm_phase.peak_offset_mm * 1e-3,
    ];
    let s = r.summary.whole;
    Ok(Metrics {
        peak_offset: s.peak_offset_mm * 1e-3,
        std_offset: s.std_offset_mm * 1e-3,
        max_swing_angle: s.max_swing_angle,
        slip_events: s.counters.breakaways as u64,
        peak_joint_speed: s.peak_gripping_pitch_speed,
        unresolved_events: s.counters.unresolved_events as u64,
        phase_peaks: Some(phases),
    })
}

impl Evaluate for SimEvaluator {
    type Scenario = SimScenario;
    type Controller = SimController;

    fn parameters(&self) -> Vec<String> {
        self.known.clone()
    }

    fn prepare(&self, sample: &Sample) -> Result<SimScenario, String> {
        let s = self.scenario(sample)?;
        if s.plan.forearm_crossing.is_some() {
            let crossing = s
                .build_crossing_with(&self.robot, self.rear_trajectory.clone())
                .map_err(|e| e.to_string())?;
            return Ok(SimScenario {
                model: crossing.rear_phase.clone(),
                crossing: Some(crossing),
            });
        }
        let model = s
            .build_with(&self.robot, self.rear_trajectory.clone())
            .map_err(|e| e.to_string())?;
        Ok(SimScenario {
            model,
            crossing: None,
        })
    }

    fn evaluate(&self, s: &SimScenario, c: &SimController) -> Result<Metrics, String> {
        let mut controller = self.controller(s, c)?;
        match &s.crossing {
            Some(crossing) => whole_crossing_metrics(crossing, controller.as_mut()),
            None => {
                let m = crossing_metrics(&s.model, controller.as_mut());
                // A diverged run's δ statistics are NaN (antisway_sim::Summary::diverged).
                if m.peak_offset.is_nan() {
                    return Err(antisway_sim::SimError::diverged([]).to_string());
                }
                Ok(m)
            }
        }
    }
}

/// The largest f64 below finite `x` (`f64::next_down`, newer than the crate's MSRV).
fn next_below(x: f64) -> f64 {
    if x == 0.0 {
        -f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() - 1)
    } else {
        f64::from_bits(x.to_bits() + 1)
    }
}

/// How far a normal's or log-normal's unbounded tail is checked, in standard deviations:
/// a draw lies beyond 6 σ once in 10⁹ (and a sweep's actual draws are all checked anyway).
pub const REACH_SIGMAS: f64 = 6.0;

/// The values a distribution is checked at: its central value first, then the ends of
/// what it can draw and, for a uniform, one inner point that is not a whole number (a
/// whole-number field would refuse most draws), each with how it is reached.
pub fn reach(d: &Distribution) -> Vec<(Value, String)> {
    let n = Value::Number;
    let k = REACH_SIGMAS;
    match d {
        Distribution::Constant { value } => vec![(value.clone(), "`value`".into())],
        Distribution::Uniform { low, high } => vec![
            (
                n(low + 0.5 * (high - low)),
                "the middle of `low` and `high`".into(),
            ),
            (n(*low), "`low`".into()),
            (n(*high), "`high`".into()),
            (
                n(low + 0.381_966_011_250_105_1 * (high - low)),
                "a draw between `low` and `high`".into(),
            ),
        ],
        Distribution::Normal {
            mean,
            std,
            min,
            max,
        } => {
            let lo = min.unwrap_or(mean - k * std);
            let hi = max.unwrap_or(mean + k * std);
            let end = |bound: &Option<f64>, name: &str, sign: &str| match bound {
                Some(_) => format!("`{name}`"),
                None => format!("mean {sign} {k} std, with no `{name}` set"),
            };
            let central = mean.clamp(lo, hi);
            // (The mean, or the bound it lies beyond.)
            let said = if central == *mean {
                "`mean`"
            } else if central == lo {
                "`min`, above `mean`"
            } else {
                "`max`, below `mean`"
            };
            vec![
                (n(central), said.into()),
                (n(lo), end(min, "min", "−")),
                (n(hi), end(max, "max", "+")),
            ]
        }
        Distribution::LogNormal { mu, sigma } => vec![
            (n(mu.exp()), "the median e^`mu`".into()),
            (n((mu - k * sigma).exp()), format!("e^(mu − {k} sigma)")),
            (n((mu + k * sigma).exp()), format!("e^(mu + {k} sigma)")),
        ],
        Distribution::Choice { values, weights } => {
            let first = weights
                .as_ref()
                .and_then(|w| w.iter().position(|x| *x > 0.0))
                .unwrap_or(0);
            let said = match weights {
                Some(_) => "the first of `values` with a weight above 0",
                None => "the first of `values`",
            };
            let mut out = vec![(values[first].clone(), said.to_string())];
            out.extend(
                values
                    .iter()
                    .map(|v| (v.clone(), "a listed value".to_string())),
            );
            out
        }
    }
}
