//! The controllers of an experiment as linear loops (`antisway analyze`, and the "loop,
//! linearised" section of `antisway reproduce`'s report): a controller file → the PID law
//! `antisway-analysis` analyses, a fuzzy schedule's gains frozen at one point or over a grid.

use std::path::Path;

use antisway_analysis::{
    analyze, damping_study, DisturbanceObserver, LinearPid, Loop, LoopAnalysis,
};
use antisway_control::{
    ControllerConfig, ControllerKind, FuzzyPidSettings, GainSchedule, PidGains,
};
use antisway_sim::linear::Regime;
use antisway_sim::Model;
use serde::Serialize;

use crate::ExperimentError;

fn invalid(message: impl Into<String>) -> ExperimentError {
    ExperimentError::Invalid(message.into())
}

fn analysis_err(e: antisway_analysis::AnalysisError) -> ExperimentError {
    invalid(e.to_string())
}

/// Swing damping ratios of the damping study.
pub fn damping_grid() -> Vec<f64> {
    (0..=40).map(|k| 0.02 * k as f64).collect()
}

/// A PID-family controller as the analysis sees it.
pub struct LinearController {
    /// The law at the analysed gains.
    pub pid: LinearPid,
    /// A fuzzy PID's schedule and its settings (None for a PID).
    pub schedule: Option<(Box<dyn GainSchedule>, FuzzyPidSettings)>,
}

/// The analysed law in a line: the gains (Kp, Ki, Kd) and, with an observer, its ω_o and b0;
/// ADRC by its bandwidths.
pub fn describe_law(pid: &LinearPid) -> String {
    let g = pid.gains;
    // (In e-notation where fixed decimals would print hundreds of digits: kp = 1e300.)
    let n = |v: f64, d: usize| antisway_sim::readable_number(v, Some(d));
    let plain = |v: f64| antisway_sim::readable_number(v, None);
    match pid.observer {
        Some(o) if o.estimate_feedback != 0.0 => format!(
            "ADRC ω_c {} rad/s, ω_o {} rad/s, b0 {} m/rad",
            plain(o.estimate_feedback),
            plain(o.bandwidth),
            n(o.input_gain, 4)
        ),
        Some(o) => format!(
            "Kp {}, Ki {}, Kd {}; observer ω_o {} rad/s, b0 {} m/rad",
            n(g.kp, 4),
            n(g.ki, 4),
            n(g.kd, 5),
            plain(o.bandwidth),
            n(o.input_gain, 4)
        ),
        None => format!("Kp {}, Ki {}, Kd {}", n(g.kp, 4), n(g.ki, 4), n(g.kd, 5)),
    }
}

/// Whether `kind` is analysed: every controller with a feedback loop (the feedforward fuzzy
/// PID by its feedback and observer; its feedforward acts on the plan, which the
/// linearisation holds still), so all but `none`.
pub fn is_analysed(kind: ControllerKind) -> bool {
    kind != ControllerKind::None
}

/// `cfg` for `model`, a fuzzy PID's gains frozen at error `error` (mm) and error rate
/// `error_rate` (mm/s); its `fuzzy.file` is read relative to `base_dir`. The controller is
/// built once as the simulator would build it, so a bad setting is refused by name.
pub fn linear_controller(
    cfg: &ControllerConfig,
    model: &Model,
    base_dir: &Path,
    error: f64,
    error_rate: f64,
) -> Result<LinearController, ExperimentError> {
    let engine = crate::controllers::fuzzy_engine_of(cfg, base_dir)?;
    linear_controller_with(cfg, model, engine, error, error_rate)
}

/// As [`linear_controller`], with the fuzzy engine of `cfg.fuzzy.file` already read (`None`:
/// the built-in rules `cfg.fuzzy.rules`).
pub fn linear_controller_with(
    cfg: &ControllerConfig,
    model: &Model,
    engine: Option<antisway_fuzzy::Engine>,
    error: f64,
    error_rate: f64,
) -> Result<LinearController, ExperimentError> {
    if !is_analysed(cfg.kind) {
        return Err(invalid(format!(
            "`{}` has no feedback loop to analyse: pick pid, fuzzy-pid, feedforward-fuzzy-pid or adrc",
            cfg.kind.name()
        )));
    }
    antisway_control::config::build_for_robot(
        cfg,
        model.joint_limits(),
        model.control_period,
        &model.robot,
        0.0,
        engine.clone(),
    )
    .map_err(|e| ExperimentError::Controller {
        name: cfg.display_name().to_string(),
        message: e.to_string(),
    })?;
    let settings = cfg.pid.settings();
    // b0 as the controller builder finds it: the file's, else the robot model's.
    let b0 = |given: Option<f64>, field: &str| {
        given
            .or_else(|| antisway_control::config::kinematic_input_gain(&model.robot))
            .ok_or_else(|| {
                invalid(format!(
                    "{field}: b0 could not be computed from the robot; give it"
                ))
            })
    };
    let f = &cfg.feedforward;
    let observer = match cfg.kind {
        ControllerKind::FeedforwardFuzzyPid if f.observer_bandwidth > 0.0 => {
            Some(DisturbanceObserver {
                bandwidth: f.observer_bandwidth,
                input_gain: b0(f.input_gain, "feedforward.input_gain")?,
                estimate_feedback: 0.0,
            })
        }
        // ADRC: the observer and its law on the estimate, no PID.
        ControllerKind::Adrc => Some(DisturbanceObserver {
            bandwidth: cfg.adrc.observer_bandwidth,
            input_gain: b0(cfg.adrc.input_gain, "adrc.input_gain")?,
            estimate_feedback: cfg.adrc.controller_bandwidth,
        }),
        _ => None,
    };
    let with = |gains: PidGains| LinearPid {
        gains,
        settings,
        sensor_rate_filter_time: model.sensor.rate_filter_time,
        observer,
    };
    if cfg.kind == ControllerKind::Adrc {
        let none = PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
        };
        return Ok(LinearController {
            pid: with(none),
            schedule: None,
        });
    }
    if !cfg.kind.needs_schedule() {
        return Ok(LinearController {
            pid: with(cfg.pid.gains()),
            schedule: None,
        });
    }
    let mut schedule: Box<dyn GainSchedule> = Box::new(
        antisway_control::config::schedule_for(cfg, engine)
            .map_err(|e| invalid(format!("fuzzy: {e}")))?,
    );
    let fuzzy = cfg.fuzzy.settings(cfg.pid.gains(), cfg.kind);
    let gains = fuzzy
        .gains_at(schedule.as_mut(), error, error_rate)
        .ok_or_else(|| {
            invalid("the fuzzy schedule gives a non-finite gain at that error and error rate")
        })?;
    Ok(LinearController {
        pid: with(gains),
        schedule: Some((schedule, fuzzy)),
    })
}

/// The loops with a fuzzy PID's gains frozen at each point of a grid over its fuzzy inputs.
#[derive(Clone, Debug, Serialize)]
pub struct FrozenGainScan {
    pub points: usize,
    pub kp_range: (f64, f64),
    pub ki_range: (f64, f64),
    pub kd_range: (f64, f64),
    /// Grid points at which the slip / stick loop is stable.
    pub slip_stable: usize,
    pub stick_stable: usize,
    /// The grid in the controller's units (mm, mm/s: the fuzzy inputs over the input gains),
    /// and at each point (error-major: `loops[i * SCAN_POINTS + j]` is error `i`, rate `j`)
    /// the gains and the slowest closed-loop decay rate of the slip and stick loops
    /// (−ln max|z| / T, 1/s: positive decays, negative grows).
    pub errors: Vec<f64>,
    pub error_rates: Vec<f64>,
    pub loops: Vec<FrozenPoint>,
}

/// One point of a [`FrozenGainScan`].
#[derive(Clone, Copy, Debug, Serialize)]
pub struct FrozenPoint {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub slip_decay_rate: f64,
    pub stick_decay_rate: f64,
}

/// Fuzzy inputs per axis of [`frozen_gain_scan`].
pub const SCAN_POINTS: usize = 11;

/// The slip and stick loops at plan time `time` with the schedule's gains at each point of a
/// [`SCAN_POINTS`]² grid over its fuzzy input ranges; None for a PID.
pub fn frozen_gain_scan(
    model: &Model,
    time: f64,
    ctl: &mut LinearController,
) -> Result<Option<FrozenGainScan>, ExperimentError> {
    let Some((schedule, fuzzy)) = ctl.schedule.as_mut() else {
        return Ok(None);
    };
    let plants = [
        model.linearize(Regime::Slip, time)?,
        model.linearize(Regime::Stick, time)?,
    ];
    let (e0, e1) = fuzzy.error_range;
    let (r0, r1) = fuzzy.error_rate_range;
    let at = |a: f64, b: f64, k: usize| a + (b - a) * k as f64 / (SCAN_POINTS - 1) as f64;
    let mut scan = FrozenGainScan {
        points: 0,
        kp_range: (f64::INFINITY, f64::NEG_INFINITY),
        ki_range: (f64::INFINITY, f64::NEG_INFINITY),
        kd_range: (f64::INFINITY, f64::NEG_INFINITY),
        slip_stable: 0,
        stick_stable: 0,
        errors: (0..SCAN_POINTS)
            .map(|i| at(e0, e1, i) / fuzzy.error_gain)
            .collect(),
        error_rates: (0..SCAN_POINTS)
            .map(|j| at(r0, r1, j) / fuzzy.error_rate_gain)
            .collect(),
        loops: Vec::with_capacity(SCAN_POINTS * SCAN_POINTS),
    };
    let widen = |r: &mut (f64, f64), v: f64| *r = (r.0.min(v), r.1.max(v));
    for i in 0..SCAN_POINTS {
        for j in 0..SCAN_POINTS {
            // The grid is over the fuzzy inputs; the controller's e, ec are those over the
            // input gains.
            let (fe, fec) = (at(e0, e1, i), at(r0, r1, j));
            let g = fuzzy
                .gains_at(
                    schedule.as_mut(),
                    fe / fuzzy.error_gain,
                    fec / fuzzy.error_rate_gain,
                )
                .ok_or_else(|| invalid("the fuzzy schedule gives a non-finite gain"))?;
            widen(&mut scan.kp_range, g.kp);
            widen(&mut scan.ki_range, g.ki);
            widen(&mut scan.kd_range, g.kd);
            let frozen = LinearPid {
                gains: g,
                ..ctl.pid
            };
            let mut decay = [0.0; 2];
            for (k, p) in plants.iter().enumerate() {
                let (rate, stable) = decay_rate(model, p, &frozen)?;
                decay[k] = rate;
                if stable {
                    if k == 0 {
                        scan.slip_stable += 1;
                    } else {
                        scan.stick_stable += 1;
                    }
                }
            }
            scan.loops.push(FrozenPoint {
                kp: g.kp,
                ki: g.ki,
                kd: g.kd,
                slip_decay_rate: decay[0],
                stick_decay_rate: decay[1],
            });
            scan.points += 1;
        }
    }
    Ok(Some(scan))
}

/// The slowest closed-loop decay rate of `pid` on `plant` (−ln max|z| / T, 1/s: negative
/// grows) and whether the loop is stable.
fn decay_rate(
    model: &Model,
    plant: &antisway_sim::linear::LinearPlant,
    pid: &LinearPid,
) -> Result<(f64, bool), ExperimentError> {
    let l = Loop::new(
        plant,
        pid,
        model.control_period,
        model.sensor.latency_periods,
    )
    .map_err(analysis_err)?;
    let radius = l.poles().iter().map(|p| p.magnitude).fold(0.0, f64::max);
    Ok((-radius.ln() / model.control_period, radius < 1.0 - 1e-12))
}

/// The slip and stick loops over a grid of (Kp, Kd) with Ki and the rest of the law fixed:
/// where in the gain plane a PID-family law is stable at one operating point.
#[derive(Clone, Debug, Serialize)]
pub struct GainMap {
    /// The operating point: plan time (s) and θ1 (rad).
    pub time: f64,
    pub forearm_pitch: f64,
    /// The fixed integral gain.
    pub ki: f64,
    pub kp: Vec<f64>,
    pub kd: Vec<f64>,
    /// `slip[j][i]`, `stick[j][i]`: the slowest decay rate (1/s; negative: unstable) at
    /// (`kp[i]`, `kd[j]`).
    pub slip: Vec<Vec<f64>>,
    pub stick: Vec<Vec<f64>>,
}

/// Most grid points per axis of [`gain_map`].
pub const MAX_GAIN_MAP_POINTS: usize = 201;

/// [`GainMap`] of `pid` on `model` at plan time `time` with θ1 at `forearm_pitch`, over
/// `points` values of Kp in `kp_range` and of Kd in `kd_range` (both ends included).
pub fn gain_map(
    model: &Model,
    (time, forearm_pitch): (f64, f64),
    pid: &LinearPid,
    kp_range: (f64, f64),
    kd_range: (f64, f64),
    points: usize,
) -> Result<GainMap, ExperimentError> {
    if !(2..=MAX_GAIN_MAP_POINTS).contains(&points) {
        return Err(invalid(format!(
            "a gain map needs 2 to {MAX_GAIN_MAP_POINTS} points per axis, not {points}"
        )));
    }
    for (name, (a, b)) in [("Kp", kp_range), ("Kd", kd_range)] {
        if !(a.is_finite() && b.is_finite() && a < b) {
            return Err(invalid(format!(
                "the gain map's {name} range {a} … {b} must be finite and increasing"
            )));
        }
    }
    let axis = |(a, b): (f64, f64)| -> Vec<f64> {
        (0..points)
            .map(|k| a + (b - a) * k as f64 / (points - 1) as f64)
            .collect()
    };
    let (kp, kd) = (axis(kp_range), axis(kd_range));
    let slip_plant = model.linearize_pose(Regime::Slip, time, forearm_pitch)?;
    let stick_plant = model.linearize_pose(Regime::Stick, time, forearm_pitch)?;
    let mut slip = Vec::with_capacity(points);
    let mut stick = Vec::with_capacity(points);
    for &d in &kd {
        let mut rs = Vec::with_capacity(points);
        let mut rt = Vec::with_capacity(points);
        for &p in &kp {
            let law = LinearPid {
                gains: PidGains {
                    kp: p,
                    kd: d,
                    ..pid.gains
                },
                ..*pid
            };
            rs.push(decay_rate(model, &slip_plant, &law)?.0);
            rt.push(decay_rate(model, &stick_plant, &law)?.0);
        }
        slip.push(rs);
        stick.push(rt);
    }
    Ok(GainMap {
        time,
        forearm_pitch,
        ki: pid.gains.ki,
        kp,
        kd,
        slip,
        stick,
    })
}

/// Everything the analysis says about one controller at one operating point.
pub struct ControllerAnalysis {
    pub plants: Vec<antisway_sim::linear::LinearPlant>,
    /// Slip, then stick.
    pub loops: Vec<LoopAnalysis>,
    pub damping: Vec<antisway_analysis::DampingPoint>,
    /// The swing damping ratio above which the slip loop is stable.
    pub damping_boundary: Option<f64>,
    pub scan: Option<FrozenGainScan>,
}

/// Both loops of `ctl` on `model` at plan time `time`, the damping study and, for a fuzzy
/// PID, the frozen-gain scan.
pub fn analyze_controller(
    model: &Model,
    time: f64,
    ctl: &mut LinearController,
) -> Result<ControllerAnalysis, ExperimentError> {
    let (plants, loops) = both_loops(model, time, &ctl.pid)?.into_iter().unzip();
    let (damping, damping_boundary) =
        damping_study(model, time, &ctl.pid, &damping_grid()).map_err(analysis_err)?;
    let scan = frozen_gain_scan(model, time, ctl)?;
    Ok(ControllerAnalysis {
        plants,
        loops,
        damping,
        damping_boundary,
        scan,
    })
}

/// One line of the report's table: a controller's loop in one regime.
#[derive(Clone, Debug, Serialize)]
pub struct LoopRow {
    pub controller: String,
    pub regime: Regime,
    /// [`describe_law`].
    pub law: String,
    pub stable: bool,
    pub phase_margin_deg: Option<f64>,
    pub gain_crossover_hz: Option<f64>,
    pub gain_margin_db: Option<f64>,
    pub gain_reduction_margin_db: Option<f64>,
    pub delay_margin_s: Option<f64>,
    /// The swing damping ratio the slip loop needs (slip rows only).
    pub needs_damping_ratio: Option<f64>,
    /// A fuzzy PID's frozen-gain scan: points where this loop is stable, of all.
    pub frozen_stable: Option<(usize, usize)>,
}

/// The report's rows: every PID-family controller of `controllers` (fuzzy gains frozen at
/// e = ec = 0) on `model` at t = 0.
pub fn loop_rows(
    controllers: &[ControllerConfig],
    model: &Model,
    base_dir: &Path,
) -> Result<Vec<LoopRow>, ExperimentError> {
    let mut rows = Vec::new();
    for cfg in controllers.iter().filter(|c| is_analysed(c.kind)) {
        let mut ctl = linear_controller(cfg, model, base_dir, 0.0, 0.0)?;
        let a = analyze_controller(model, 0.0, &mut ctl)?;
        for l in &a.loops {
            let slip = l.regime == Regime::Slip;
            rows.push(LoopRow {
                controller: cfg.display_name().to_string(),
                regime: l.regime,
                law: describe_law(&ctl.pid),
                stable: l.stable,
                phase_margin_deg: l.margins.phase_margin_deg,
                gain_crossover_hz: l.margins.gain_crossover_hz,
                gain_margin_db: l.margins.gain_margin_db,
                gain_reduction_margin_db: l.margins.gain_reduction_margin_db,
                delay_margin_s: l.margins.delay_margin_s,
                needs_damping_ratio: if slip { a.damping_boundary } else { None },
                frozen_stable: a
                    .scan
                    .as_ref()
                    .map(|s| (if slip { s.slip_stable } else { s.stick_stable }, s.points)),
            });
        }
    }
    Ok(rows)
}

/// The smallest delay margin (s) of the slip and stick loops of `ctl` on `model` at t = 0;
/// `None` if a loop is unstable. A loop whose gain never crosses 0 dB has no finite delay
/// margin (+∞).
pub fn delay_margin(model: &Model, ctl: &LinearController) -> Result<Option<f64>, ExperimentError> {
    let mut worst = f64::INFINITY;
    for (_, a) in both_loops(model, 0.0, &ctl.pid)? {
        if !a.stable {
            return Ok(None);
        }
        if let Some(d) = a.margins.delay_margin_s {
            worst = worst.min(d);
        }
    }
    Ok(Some(worst))
}

/// The slip and the stick loop of `pid` on `model` at plan time `time`, analysed.
fn both_loops(
    model: &Model,
    time: f64,
    pid: &LinearPid,
) -> Result<Vec<(antisway_sim::linear::LinearPlant, LoopAnalysis)>, ExperimentError> {
    [Regime::Slip, Regime::Stick]
        .into_iter()
        .map(|regime| {
            let plant = model.linearize(regime, time)?;
            let l = Loop::new(
                &plant,
                pid,
                model.control_period,
                model.sensor.latency_periods,
            )
            .map_err(analysis_err)?;
            let a = analyze(&l, regime);
            Ok((plant, a))
        })
        .collect()
}

/// One loop of the analysis along a crossing, in brief.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct LoopBrief {
    pub stable: bool,
    /// max |z| over the closed-loop poles (below 1: stable).
    pub spectral_radius: f64,
    pub phase_margin_deg: Option<f64>,
    pub delay_margin_s: Option<f64>,
    pub gain_margin_db: Option<f64>,
    pub gain_reduction_margin_db: Option<f64>,
}

impl LoopBrief {
    fn of(a: &LoopAnalysis) -> Self {
        let m = &a.margins;
        LoopBrief {
            stable: a.stable,
            spectral_radius: a.spectral_radius,
            phase_margin_deg: m.phase_margin_deg,
            delay_margin_s: m.delay_margin_s,
            gain_margin_db: m.gain_margin_db,
            gain_reduction_margin_db: m.gain_reduction_margin_db,
        }
    }
}

/// The frozen-time loops at one instant of a simulated crossing.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AlongPoint {
    /// Plan time (s).
    pub time: f64,
    /// Where the run was then: θ1 and θ5 (rad), wind force (N), δ (m), the wheel's contact
    /// (0 stick, ±1 slip direction).
    pub forearm_pitch: f64,
    pub rear_pitch: f64,
    pub wind_force: f64,
    pub body_offset: f64,
    pub contact: i8,
    /// The forearm joint was at its speed or angle limit: the loop is open there, and the
    /// frozen linear loop does not describe that instant.
    pub at_limit: bool,
    /// The PID gains the controller used at that sample (a fuzzy PID's scheduled ones).
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// The slip plant's swing mode (Hz) at that pose.
    pub swing_mode_hz: f64,
    pub slip: LoopBrief,
    pub stick: LoopBrief,
}

impl AlongPoint {
    /// The loop of the regime the wheel was in at that instant.
    pub fn active(&self) -> &LoopBrief {
        if self.contact == 0 {
            &self.stick
        } else {
            &self.slip
        }
    }
}

/// A controller's loop analysed along a simulated crossing: at every `every` seconds the
/// plant is linearised at the run's pose (θ1 where the controller had moved it, θ5 and the
/// wind of the plan) and the law frozen at the gains it used then.
#[derive(Clone, Debug)]
pub struct AlongCrossing {
    pub summary: AlongSummary,
    pub points: Vec<AlongPoint>,
    /// The first unstable instant's frozen loops ([`AlongSummary::first_active_unstable_s`]).
    pub onset: Option<AlongPoint>,
    /// (time s, Kp, Kd) at every control instant the controller reported gains.
    pub gains_used: Vec<(f64, f64, f64)>,
}

/// What [`along_crossing`] found, in brief (also a line of `reproduce`'s table).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct AlongSummary {
    pub every_s: f64,
    pub instants: usize,
    /// The run's peak |δ| (mm).
    pub peak_offset_mm: f64,
    /// Instants where the slip, the stick and the active loop (the regime the wheel was in)
    /// is stable.
    pub slip_stable: usize,
    pub stick_stable: usize,
    pub active_stable: usize,
    /// Instants with the forearm joint at a limit ([`AlongPoint::at_limit`]).
    pub at_limit: usize,
    /// The first instant whose active loop is unstable (s), located to [`ONSET_RESOLUTION`]
    /// between the grid's last stable instant before its first unstable one and that one, and
    /// whether the joint was free of its limits then (the loop itself, not saturation, lost
    /// stability).
    pub first_active_unstable_s: Option<f64>,
    pub first_unstable_joint_free: Option<bool>,
    /// The least delay margin of each loop over the stable instants: (time s, margin s).
    pub least_slip_delay_margin: Option<(f64, f64)>,
    pub least_stick_delay_margin: Option<(f64, f64)>,
    /// The range of Kp the controller used at the instants.
    pub kp_range: (f64, f64),
}

/// How finely [`AlongSummary::first_active_unstable_s`] is located (s).
pub const ONSET_RESOLUTION: f64 = 0.01;

/// Smallest analysis interval along a crossing (s): finer is a frequency response per
/// control period, and the frozen-time view says nothing new below the swing's time scale.
pub const MIN_ALONG_INTERVAL: f64 = 0.01;

/// What is wrong with `every` as the interval of [`along_crossing`] on `model`, if anything.
pub fn along_interval_problem(model: &Model, every: f64) -> Option<String> {
    let duration = model.duration();
    (!(every.is_finite() && every >= MIN_ALONG_INTERVAL && every <= duration)).then(|| {
        format!(
            "{} s is not an analysis interval: give one from {MIN_ALONG_INTERVAL} s to the run's {duration:.3} s",
            antisway_sim::readable_number(every, None)
        )
    })
}

/// Simulates `model` with `controller` and analyses its loop along the crossing every
/// `every` seconds (see [`AlongCrossing`]). `law` is the controller's linear law
/// ([`linear_controller`]); at each instant its gains are replaced by those the controller
/// reported using then (a law without PID gains, ADRC, keeps `law`'s).
pub fn along_crossing(
    model: &Model,
    controller: &mut dyn antisway_control::Controller,
    law: &LinearPid,
    every: f64,
) -> Result<AlongCrossing, ExperimentError> {
    along_interval_problem(model, every).map_or(Ok(()), |m| Err(invalid(format!("every: {m}"))))?;
    let mut log = antisway_control::GainRecorder::new(controller);
    let run = antisway_sim::try_run(model, &mut log, true)?;
    let trace = run.trace.unwrap_or_default();
    let stride = ((every / model.control_period).round() as usize).max(1);
    let lim = model.joint_limits();
    let point_at = |k: usize| -> Result<AlongPoint, ExperimentError> {
        let s = &trace[k];
        let mut pid = *law;
        // The last instant has no step of its own: the gains of the one before.
        let used = log
            .gains
            .get(k.min(log.gains.len().saturating_sub(1)))
            .copied()
            .flatten();
        if let Some(g) = used {
            if !(g.kp.is_finite() && g.ki.is_finite() && g.kd.is_finite()) {
                return Err(invalid(format!(
                    "the controller used non-finite gains at t = {:.3} s: {g:?}",
                    s.time
                )));
            }
            pid.gains = g;
        }
        let mut briefs = Vec::with_capacity(2);
        let mut mode = f64::NAN;
        for regime in [Regime::Slip, Regime::Stick] {
            let plant = model.linearize_pose(regime, s.time, s.forearm_pitch)?;
            if regime == Regime::Slip {
                mode = plant.swing_mode() / std::f64::consts::TAU;
            }
            let l = Loop::new(
                &plant,
                &pid,
                model.control_period,
                model.sensor.latency_periods,
            )
            .map_err(analysis_err)?;
            briefs.push(LoopBrief::of(&analyze(&l, regime)));
        }
        let at_limit = s.forearm_speed_command.abs() >= lim.max_speed * (1.0 - 1e-9)
            || s.forearm_pitch <= lim.min_angle + 1e-6
            || s.forearm_pitch >= lim.max_angle - 1e-6;
        Ok(AlongPoint {
            time: s.time,
            at_limit,
            forearm_pitch: s.forearm_pitch,
            rear_pitch: s.rear_pitch,
            wind_force: s.wind_force,
            body_offset: s.body_offset,
            contact: s.contact,
            kp: pid.gains.kp,
            ki: pid.gains.ki,
            kd: pid.gains.kd,
            swing_mode_hz: mode,
            slip: briefs[0],
            stick: briefs[1],
        })
    };
    let grid: Vec<usize> = (0..trace.len()).step_by(stride).collect();
    let points = grid
        .iter()
        .map(|&k| point_at(k))
        .collect::<Result<Vec<_>, _>>()?;
    // The onset, located to ONSET_RESOLUTION between the last stable instant of the grid and
    // its first unstable one.
    let onset = match points.iter().position(|p| !p.active().stable) {
        None => None,
        Some(0) => Some(points[0]),
        Some(j) => {
            let fine = ((ONSET_RESOLUTION / model.control_period).round() as usize).max(1);
            let mut found = points[j];
            for k in (grid[j - 1] + fine..grid[j]).step_by(fine) {
                let p = point_at(k)?;
                if !p.active().stable {
                    found = p;
                    break;
                }
            }
            Some(found)
        }
    };
    let least = |pick: fn(&AlongPoint) -> &LoopBrief| {
        points
            .iter()
            .filter(|p| pick(p).stable)
            .filter_map(|p| pick(p).delay_margin_s.map(|d| (p.time, d)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    };
    let kp = points.iter().map(|p| p.kp);
    let kp_range = kp.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), k| {
        (lo.min(k), hi.max(k))
    });
    let summary = AlongSummary {
        every_s: stride as f64 * model.control_period,
        instants: points.len(),
        peak_offset_mm: run.summary.peak_offset_mm,
        slip_stable: points.iter().filter(|p| p.slip.stable).count(),
        stick_stable: points.iter().filter(|p| p.stick.stable).count(),
        active_stable: points.iter().filter(|p| p.active().stable).count(),
        at_limit: points.iter().filter(|p| p.at_limit).count(),
        first_active_unstable_s: onset.map(|p| p.time),
        first_unstable_joint_free: onset.map(|p| !p.at_limit),
        least_slip_delay_margin: least(|p| &p.slip),
        least_stick_delay_margin: least(|p| &p.stick),
        kp_range,
    };
    Ok(AlongCrossing {
        summary,
        onset,
        gains_used: trace
            .iter()
            .zip(&log.gains)
            .filter_map(|(s, g)| g.map(|g| (s.time, g.kp, g.kd)))
            .collect(),
        points,
    })
}

/// One line of the report's table along the crossings: a controller's [`AlongSummary`] on
/// one case.
#[derive(Clone, Debug, Serialize)]
pub struct AlongRow {
    /// The case's built-in scenario.
    pub case: String,
    pub controller: String,
    #[serde(flatten)]
    pub summary: AlongSummary,
}

/// Every PID-family controller of `controllers` along every case of `cases` (name, model),
/// analysed every `every` seconds; case-major, in parallel over the pairs.
pub fn along_rows(
    controllers: &[ControllerConfig],
    cases: &[(String, Model)],
    base_dir: &Path,
    every: f64,
) -> Result<Vec<AlongRow>, ExperimentError> {
    use rayon::prelude::*;
    let pairs: Vec<(&(String, Model), &ControllerConfig)> = cases
        .iter()
        .flat_map(|c| {
            controllers
                .iter()
                .filter(|k| is_analysed(k.kind))
                .map(move |k| (c, k))
        })
        .collect();
    pairs
        .par_iter()
        .map(|((case, model), cfg)| {
            let ctl = linear_controller(cfg, model, base_dir, 0.0, 0.0)?;
            let mut c = crate::controllers::build_controller(cfg, model, base_dir)?;
            let a = along_crossing(model, c.as_mut(), &ctl.pid, every)?;
            Ok(AlongRow {
                case: case.clone(),
                controller: cfg.display_name().to_string(),
                summary: a.summary,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calm() -> Model {
        let text = antisway_sim::builtin::scenario_text("paper-calm").unwrap();
        antisway_sim::Scenario::from_toml_str(text)
            .unwrap()
            .build()
            .unwrap()
    }

    /// The literature's ΔKd table makes Kd negative at the schedule's centre: frozen there the
    /// loop is unstable, as `reproduce` finds the controller diverging in every case.
    #[test]
    fn the_classic_kd_schedule_is_unstable_at_its_centre() {
        let model = calm();
        let mut cfg = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
        cfg.fuzzy.rules = "paper-classic-kd".into();
        let mut ctl = linear_controller(&cfg, &model, Path::new("."), 0.0, 0.0).unwrap();
        assert!(ctl.pid.gains.kd < 0.0, "{:?}", ctl.pid.gains);
        let a = analyze_controller(&model, 0.0, &mut ctl).unwrap();
        assert!(a.loops.iter().all(|l| !l.stable));
        // The printed tables keep the centre stable.
        let paper = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
        let mut ctl = linear_controller(&paper, &model, Path::new("."), 0.0, 0.0).unwrap();
        let a = analyze_controller(&model, 0.0, &mut ctl).unwrap();
        assert!(a.loops.iter().all(|l| l.stable));
        let scan = a.scan.unwrap();
        assert_eq!(scan.points, SCAN_POINTS * SCAN_POINTS);
        assert!(scan.kp_range.0 < 0.0 && scan.slip_stable < scan.points);
    }

    /// The feedforward fuzzy PID is analysed with its observer: three more controller states
    /// than the fuzzy PID it wraps.
    #[test]
    fn the_feedforward_controller_brings_its_observer() {
        let model = calm();
        let cfg = ControllerConfig::of_kind(ControllerKind::FeedforwardFuzzyPid);
        let ctl = linear_controller(&cfg, &model, Path::new("."), 0.0, 0.0).unwrap();
        let o = ctl.pid.observer.unwrap();
        assert_eq!(o.bandwidth, cfg.feedforward.observer_bandwidth);
        assert!((o.input_gain + 0.17).abs() < 1e-3, "b0 {}", o.input_gain);
        let plain = linear_controller(
            &ControllerConfig::of_kind(ControllerKind::FuzzyPid),
            &model,
            Path::new("."),
            0.0,
            0.0,
        )
        .unwrap();
        let states = |c: &LinearController| {
            antisway_analysis::pid_law(&c.pid, model.control_period)
                .unwrap()
                .b
                .len()
        };
        assert_eq!(states(&ctl), states(&plain) + 3);
    }

    #[test]
    fn adrc_is_its_observer_and_none_is_refused() {
        let model = calm();
        let cfg = ControllerConfig::of_kind(ControllerKind::None);
        let e = linear_controller(&cfg, &model, Path::new("."), 0.0, 0.0)
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("none") && e.contains("no feedback loop"), "{e}");
        // ADRC: the observer with its law, nothing of the PID.
        let cfg = ControllerConfig::of_kind(ControllerKind::Adrc);
        let ctl = linear_controller(&cfg, &model, Path::new("."), 0.0, 0.0).unwrap();
        let o = ctl.pid.observer.unwrap();
        assert_eq!(o.estimate_feedback, cfg.adrc.controller_bandwidth);
        assert_eq!(ctl.pid.gains.kp, 0.0);
    }

    /// Along the tailwind crossing, the paper's fuzzy PID holds a stable loop until the wind
    /// arrives (15 s) and loses it within half a second, before its joint saturates: the
    /// schedule takes Kd below zero as the offset grows (then Kp and, later, Ki) — the
    /// frozen-time view of its divergence. The
    /// paper's PID keeps its margins throughout, and its first instant is the point analysis.
    #[test]
    fn the_paper_fuzzy_pid_loses_its_loop_when_the_tailwind_arrives() {
        let text = antisway_sim::builtin::scenario_text("paper-tail").unwrap();
        let model = antisway_sim::Scenario::from_toml_str(text)
            .unwrap()
            .build()
            .unwrap();
        let dir = Path::new(".");
        let along = |cfg: &ControllerConfig, every: f64| {
            let ctl = linear_controller(cfg, &model, dir, 0.0, 0.0).unwrap();
            let mut c = crate::controllers::build_controller(cfg, &model, dir).unwrap();
            along_crossing(&model, c.as_mut(), &ctl.pid, every).unwrap()
        };
        let pid = ControllerConfig::of_kind(ControllerKind::Pid);
        let a = along(&pid, 0.5);
        assert_eq!(a.points.len(), 83);
        assert_eq!(a.summary.active_stable, a.points.len());
        assert_eq!(a.summary.kp_range, (pid.pid.kp, pid.pid.kp));
        let mut ctl = linear_controller(&pid, &model, dir, 0.0, 0.0).unwrap();
        let at0 = analyze_controller(&model, 0.0, &mut ctl).unwrap();
        assert_eq!(
            a.points[0].slip.delay_margin_s,
            at0.loops[0].margins.delay_margin_s
        );
        let fuzzy = along(&ControllerConfig::of_kind(ControllerKind::FuzzyPid), 0.25);
        let t = fuzzy.summary.first_active_unstable_s.unwrap();
        assert!(t > 15.0 && t < 17.0, "first unstable at {t} s");
        // The loop goes first, with the joint still free and Kd scheduled below zero; the
        // joint reaches its speed limit after.
        assert_eq!(fuzzy.summary.first_unstable_joint_free, Some(true));
        let first = fuzzy.onset.unwrap();
        assert!(first.kd < 0.0, "Kd {}", first.kd);
        // Located between the grid's instants, to 10 ms.
        assert!(fuzzy.points.iter().all(|p| p.time != t));
        assert!(fuzzy.points.iter().any(|p| p.time < t && p.time > t - 0.25));
        assert!(fuzzy.points.iter().any(|p| p.at_limit && p.time > t));
        assert!(fuzzy.points.iter().all(|p| !p.at_limit || p.time > t));
        assert!(
            fuzzy.summary.kp_range.0 < 0.0,
            "{:?}",
            fuzzy.summary.kp_range
        );
        assert!(fuzzy.summary.peak_offset_mm > 100.0);
        // The gain map at that instant agrees: unstable at the gains used, stable with Kd
        // back at its centre value.
        let mut law = linear_controller(
            &ControllerConfig::of_kind(ControllerKind::FuzzyPid),
            &model,
            dir,
            0.0,
            0.0,
        )
        .unwrap()
        .pid;
        law.gains = PidGains {
            kp: first.kp,
            ki: first.ki,
            kd: first.kd,
        };
        let map = gain_map(
            &model,
            (first.time, first.forearm_pitch),
            &law,
            (first.kp, first.kp + 0.01),
            (first.kd, 0.003),
            2,
        )
        .unwrap();
        let active = if first.contact == 0 {
            &map.stick
        } else {
            &map.slip
        };
        assert!(active[0][0] < 0.0, "{:?}", map);
        assert!(active[1][0] > 0.0, "{:?}", map);
        assert!(gain_map(
            &model,
            (t, first.forearm_pitch),
            &law,
            (0.0, 1.0),
            (0.0, 1.0),
            1
        )
        .is_err());
        assert!(gain_map(
            &model,
            (t, first.forearm_pitch),
            &law,
            (1.0, 0.0),
            (0.0, 1.0),
            3
        )
        .is_err());
        assert!(along_interval_problem(&model, 0.0).is_some());
        assert!(along_interval_problem(&model, 0.25).is_none());
    }
}
