//! Runs the paper's study: every controller on every case, in parallel.
use std::path::PathBuf;

use antisway_control::config::{ControllerConfig, ControllerKind};
use antisway_model::Robot;
use antisway_sim::{builtin, try_run, Model, Sample, Scenario, Summary, Trajectory};
use rayon::prelude::*;

use crate::cases::{Case, PAPER_CASES};
use crate::controllers::{
    build_controller, build_controller_recording, builtin_controllers, ScheduleStats,
};
use crate::paper::{paper_cell, PaperCell, PaperController};
use crate::ExperimentError;

/// What to run.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// Controllers in table order; one of kind `none` gives the reduction baseline.
    pub controllers: Vec<ControllerConfig>,
    /// Where a controller's `fuzzy.file` is looked up.
    pub base_dir: PathBuf,
    pub cases: Vec<Case>,
    /// The cases' scenarios: the built-in ones unless `reproduce --set` edited them.
    pub scenarios: CaseScenarios,
    /// Keep every run's time series (for CSV and figures).
    pub record: bool,
}

impl Default for ReproduceOptions {
    fn default() -> Self {
        ReproduceOptions {
            controllers: builtin_controllers(),
            base_dir: PathBuf::from("controllers"),
            cases: PAPER_CASES.to_vec(),
            scenarios: CaseScenarios::default(),
            record: true,
        }
    }
}

/// One case's scenario as edited, with the robot and rear-arm trajectory its files gave
/// (the caller reads them: this crate does not know where the user's files are).
#[derive(Clone, Debug)]
pub struct EditedCase {
    /// The built-in scenario's name (`Case::scenario`).
    pub scenario_name: &'static str,
    pub scenario: Scenario,
    pub robot: Robot,
    pub trajectory: Option<Trajectory>,
}

/// The scenario of every case of the study: the built-in one, or the one the user's
/// edits (`reproduce --set KEY=VALUE`) made of it. Every part of the study — the table,
/// the sensor-noise and units checks, the linearised loops — runs on these, so an edit
/// reaches all of it.
#[derive(Clone, Debug, Default)]
pub struct CaseScenarios {
    /// The edits as the user wrote them (`--set …`), for the report; empty: built-in.
    pub edits: Vec<String>,
    cases: Vec<EditedCase>,
}

impl CaseScenarios {
    /// The edited scenarios; `edits` says in the report how they were made.
    pub fn edited(edits: Vec<String>, cases: Vec<EditedCase>) -> Self {
        CaseScenarios { edits, cases }
    }

    /// True when the study runs on the built-in scenarios as shipped.
    pub fn is_builtin(&self) -> bool {
        self.edits.is_empty() && self.cases.is_empty()
    }

    /// The model of a case.
    pub fn model(&self, case: &Case) -> Result<Model, ExperimentError> {
        self.model_with(case, |_| {})
    }

    /// The model of a case with `change` made to its scenario first (the noise check).
    pub fn model_with(
        &self,
        case: &Case,
        change: impl FnOnce(&mut Scenario),
    ) -> Result<Model, ExperimentError> {
        match self.cases.iter().find(|e| e.scenario_name == case.scenario) {
            Some(e) => {
                let mut s = e.scenario.clone();
                change(&mut s);
                Ok(s.build_with(&e.robot, e.trajectory.clone())?)
            }
            None => {
                let text = builtin::scenario_text(case.scenario).ok_or_else(|| {
                    ExperimentError::Invalid(format!("no built-in scenario `{}`", case.scenario))
                })?;
                let mut s = Scenario::from_toml_str(text)?;
                change(&mut s);
                Ok(s.build()?)
            }
        }
    }
}

/// One controller on one case.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub case: Case,
    pub controller: ControllerConfig,
    pub summary: Summary,
    pub trace: Option<Vec<Sample>>,
    /// 100·(1 − peak / peak without control) for the same case; `None` without a baseline.
    pub reduction_pct: Option<f64>,
    /// The paper's reported cell for the same study, wind and controller kind.
    pub paper: Option<PaperCell>,
    /// For fuzzy-PID kinds: what the gain schedule did.
    pub schedule: Option<ScheduleStats>,
}

impl RunRecord {
    pub fn label(&self) -> &str {
        self.controller.display_name()
    }
}

/// All runs, in case-major, controller-minor order.
#[derive(Clone, Debug)]
pub struct Reproduction {
    pub runs: Vec<RunRecord>,
    pub controllers: Vec<ControllerConfig>,
    pub cases: Vec<Case>,
    /// The scenarios the cases ran on (built-in, or edited).
    pub scenarios: CaseScenarios,
}

impl Reproduction {
    /// The run of a case by controller label.
    pub fn find(&self, case: &Case, label: &str) -> Option<&RunRecord> {
        self.runs
            .iter()
            .find(|r| r.case == *case && r.label() == label)
    }
    /// The first run of a case with a controller of `kind`.
    pub fn find_kind(&self, case: &Case, kind: ControllerKind) -> Option<&RunRecord> {
        self.runs
            .iter()
            .find(|r| r.case == *case && r.controller.kind == kind)
    }
}

/// The model of a built-in scenario.
pub fn case_model(case: &Case) -> Result<Model, ExperimentError> {
    CaseScenarios::default().model(case)
}

/// One run of a case: a plant whose state became NaN or infinite (an edited scenario beyond
/// f64's range) is an error naming the case and the controller, not a row of NaN.
fn run_case(
    model: &Model,
    ctl: &mut Box<dyn antisway_control::Controller + Send>,
    record: bool,
    case: &Case,
    config: &ControllerConfig,
) -> Result<antisway_sim::RunResult, ExperimentError> {
    try_run(model, ctl.as_mut(), record).map_err(|e| {
        ExperimentError::Invalid(format!(
            "built-in scenario {} with controller {}: {e}",
            case.scenario,
            config.display_name()
        ))
    })
}

fn paper_controller(kind: ControllerKind) -> Option<PaperController> {
    match kind {
        ControllerKind::None => Some(PaperController::None),
        ControllerKind::Pid => Some(PaperController::Pid),
        ControllerKind::FuzzyPid => Some(PaperController::FuzzyPid),
        _ => None,
    }
}

/// Runs the study.
pub fn reproduce(opts: &ReproduceOptions) -> Result<Reproduction, ExperimentError> {
    let mut labels = std::collections::HashSet::new();
    for c in &opts.controllers {
        if !labels.insert(c.display_name().to_string()) {
            return Err(ExperimentError::Invalid(format!(
                "two controllers are labelled `{}`: give one a different `label`",
                c.display_name()
            )));
        }
    }
    let models: Vec<Model> = opts
        .cases
        .iter()
        .map(|c| opts.scenarios.model(c))
        .collect::<Result<_, _>>()?;
    // Build every controller once up front so a bad file fails before any run.
    for (m, _) in models.iter().zip(&opts.cases).take(1) {
        for c in &opts.controllers {
            build_controller(c, m, &opts.base_dir)?;
        }
    }
    let jobs: Vec<(usize, usize)> = (0..opts.cases.len())
        .flat_map(|i| (0..opts.controllers.len()).map(move |j| (i, j)))
        .collect();
    let results: Vec<Result<RunRecord, ExperimentError>> = jobs
        .par_iter()
        .map(|&(i, j)| {
            let case = opts.cases[i];
            let config = &opts.controllers[j];
            let model = &models[i];
            let (mut ctl, stats) = build_controller_recording(config, model, &opts.base_dir)?;
            let r = run_case(model, &mut ctl, opts.record, &case, config)?;
            let schedule = stats.and_then(|s| s.lock().ok().map(|s| *s));
            Ok(RunRecord {
                schedule,
                case,
                controller: config.clone(),
                summary: r.summary,
                trace: r.trace,
                reduction_pct: None,
                paper: paper_controller(config.kind)
                    .and_then(|p| paper_cell(case.study, case.wind, p)),
            })
        })
        .collect();
    let mut runs: Vec<RunRecord> = results.into_iter().collect::<Result<_, _>>()?;
    for i in 0..runs.len() {
        let base = runs
            .iter()
            .find(|r| r.case == runs[i].case && r.controller.kind == ControllerKind::None)
            .map(|r| r.summary.peak_offset_mm)
            // No swing to cut (a run shorter than the plan's first motion): no reduction,
            // rather than the NaN of 0/0 that the claims then read.
            .filter(|&b| b > 0.0);
        if runs[i].controller.kind != ControllerKind::None {
            runs[i].reduction_pct =
                base.map(|b| 100.0 * (1.0 - runs[i].summary.peak_offset_mm / b));
        }
    }
    Ok(Reproduction {
        runs,
        controllers: opts.controllers.clone(),
        cases: opts.cases.clone(),
        scenarios: opts.scenarios.clone(),
    })
}

/// One row of the units check: the paper's PID gains read with ω in deg/s instead of rad/s.
#[derive(Clone, Debug, serde::Serialize)]
pub struct UnitsRow {
    pub study: &'static str,
    pub wind: &'static str,
    pub controller: String,
    pub omega_unit: &'static str,
    pub peak_offset_mm: f64,
    pub paper_peak_offset_mm: Option<f64>,
}

/// Runs the paper's PID (and any other PID/fuzzy-PID in `controllers`) on the simulation
/// cells with the output read as rad/s and as deg/s (`speed_scale` = π/180).
pub fn units_check(
    controllers: &[ControllerConfig],
    scenarios: &CaseScenarios,
    base_dir: &std::path::Path,
) -> Result<Vec<UnitsRow>, ExperimentError> {
    let mut rows = Vec::new();
    let cases: Vec<Case> = PAPER_CASES
        .iter()
        .copied()
        .filter(|c| {
            c.study == crate::cases::Study::Simulation && c.wind != crate::cases::WindCase::Head
        })
        .collect();
    for case in &cases {
        let model = scenarios.model(case)?;
        for c in controllers.iter().filter(|c| c.kind == ControllerKind::Pid) {
            for (unit, scale) in [("rad/s", 1.0), ("deg/s", std::f64::consts::PI / 180.0)] {
                let mut cfg = c.clone();
                cfg.pid.speed_scale = c.pid.speed_scale * scale;
                let mut ctl = build_controller(&cfg, &model, base_dir)?;
                let r = run_case(&model, &mut ctl, false, case, &cfg)?;
                rows.push(UnitsRow {
                    study: case.study.name(),
                    wind: case.wind.name(),
                    controller: c.display_name().to_string(),
                    omega_unit: unit,
                    peak_offset_mm: r.summary.peak_offset_mm,
                    paper_peak_offset_mm: paper_cell(case.study, case.wind, PaperController::Pid)
                        .map(|p| p.peak_offset_mm),
                });
            }
        }
    }
    Ok(rows)
}

/// The extreme scheduled gains Kp0 + ΔKp etc. over the fuzzy domains (61 × 61 grid):
/// ([min Kp, min Ki, min Kd], [max Kp, max Ki, max Kd]).
pub fn scheduled_gain_range(
    engine: &antisway_fuzzy::Engine,
    base: [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let (e, ec) = (&engine.inputs()[0], &engine.inputs()[1]);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let n = 61;
    for i in 0..n {
        for j in 0..n {
            let x = e.minimum + (e.maximum - e.minimum) * i as f64 / (n - 1) as f64;
            let y = ec.minimum + (ec.maximum - ec.minimum) * j as f64 / (n - 1) as f64;
            if let Ok((out, _)) = engine.eval(&[x, y]) {
                for k in 0..3 {
                    lo[k] = lo[k].min(base[k] + out[k]);
                    hi[k] = hi[k].max(base[k] + out[k]);
                }
            }
        }
    }
    (lo, hi)
}

/// One row of the sensor-noise check.
#[derive(Clone, Debug, serde::Serialize)]
pub struct NoiseRow {
    pub study: &'static str,
    pub wind: &'static str,
    pub controller: String,
    /// Standard deviation of the angle sensor's white noise on β (deg).
    pub noise_std_deg: f64,
    /// Sensor latency (s).
    pub latency_s: f64,
    /// Peak of the *true* |δ| (mm).
    pub peak_offset_mm: f64,
    /// When the peak happened (s).
    pub peak_time_s: f64,
    pub std_offset_mm: f64,
}

/// The angle-sensor imperfections of the noise check: σβ = 0.01° white noise and 2 ms
/// latency (seeded by the scenario's seed), on top of the ideal default.
pub const NOISE_STD_DEG: f64 = 0.01;
pub const NOISE_LATENCY_S: f64 = 0.002;

/// Reruns the tailwind and fan cells with a noisy, delayed angle sensor, for every
/// controller that kept the swing in hand on the ideal sensor.
pub fn noise_check(
    rep: &Reproduction,
    base_dir: &std::path::Path,
) -> Result<Vec<NoiseRow>, ExperimentError> {
    let mut rows = Vec::new();
    for case in rep.cases.iter().filter(|c| {
        matches!(
            c.wind,
            crate::cases::WindCase::Tail | crate::cases::WindCase::Fans
        )
    }) {
        let model = rep.scenarios.model_with(case, |s| {
            s.sensor.noise_std = NOISE_STD_DEG.to_radians();
            s.sensor.latency = NOISE_LATENCY_S;
        })?;
        let none_peak = rep
            .find_kind(case, ControllerKind::None)
            .map_or(f64::INFINITY, |r| r.summary.peak_offset_mm);
        let stable: Vec<&RunRecord> = rep
            .runs
            .iter()
            .filter(|r| {
                r.case == *case
                    && r.controller.kind != ControllerKind::None
                    && r.summary.peak_offset_mm < 0.2 * none_peak
            })
            .collect();
        let out: Vec<Result<NoiseRow, ExperimentError>> = stable
            .par_iter()
            .map(|r| {
                let mut ctl = build_controller(&r.controller, &model, base_dir)?;
                let out = run_case(&model, &mut ctl, false, case, &r.controller)?;
                Ok(NoiseRow {
                    study: case.study.name(),
                    wind: case.wind.name(),
                    controller: r.label().to_string(),
                    noise_std_deg: NOISE_STD_DEG,
                    latency_s: NOISE_LATENCY_S,
                    peak_offset_mm: out.summary.peak_offset_mm,
                    peak_time_s: out.summary.peak_time_s,
                    std_offset_mm: out.summary.std_offset_mm,
                })
            })
            .collect();
        for row in out {
            rows.push(row?);
        }
    }
    Ok(rows)
}
