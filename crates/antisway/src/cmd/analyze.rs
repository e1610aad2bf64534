//! `antisway analyze`: the anti-swing loop linearised — margins, closed-loop poles, the swing
//! damping it relies on — with Bode and Nyquist figures (DIR/analysis.json, DIR/*.png|svg).

use std::path::{Path, PathBuf};

use super::num;
use antisway_analysis::{bode, DampingPoint, FrequencyPoint, LinearPid, LoopAnalysis};
use antisway_control::{ControllerConfig, ControllerKind};
use antisway_experiments::controllers::build_controller;
use antisway_experiments::linear::{
    along_crossing, along_interval_problem, analyze_controller, describe_law, is_analysed,
    linear_controller, AlongCrossing, AlongPoint, ControllerAnalysis, FrozenGainScan, FrozenPoint,
    LoopBrief,
};
use antisway_plot::{LineChart, Panel, Series, Stacked, Surface};
use antisway_sim::linear::LinearPlant;
use anyhow::{bail, Context};

use super::simulate::{build_model, controller_config, load_given_scenario, note_rear_phase_only};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario TOML file or built-in scenario name (default paper-calm): the robot, the
    /// swing damping, the servo, the sensor's latency and the control rate.
    pub scenario: Option<String>,
    /// Controller to analyse (file, shipped name or kind; default: the scenario's, or the
    /// paper's PID if the scenario has none): pid, fuzzy-pid with its gains frozen at one
    /// point of the schedule (--error, --error-rate), feedforward-fuzzy-pid (its feedback and
    /// disturbance observer; the plan is held still) or adrc.
    #[arg(long, value_name = "FILE|NAME")]
    pub controller: Option<String>,
    /// Plan time of the operating point (s): the moving arm's pitch and the wind force then
    /// (default: the start of the phase).
    #[arg(long)]
    pub time: Option<f64>,
    /// Which arm's crossing: `rear` (the rear arm crosses, the forearm grips: the paper's
    /// phase) or `forearm` (the robot hangs from the rear wheel and the rear arm's pitch joint
    /// is controlled; needs a scenario with `[plan.forearm_crossing]`, e.g. full-crossing).
    #[arg(long, default_value = "rear")]
    pub phase: String,
    /// Kp replacing the controller's (rad/s per mm; a fuzzy PID's base gain Kp0).
    #[arg(long, allow_hyphen_values = true)]
    pub kp: Option<f64>,
    /// Ki replacing the controller's (rad/s per mm·s).
    #[arg(long, allow_hyphen_values = true)]
    pub ki: Option<f64>,
    /// Kd replacing the controller's (rad/s per mm/s).
    #[arg(long, allow_hyphen_values = true)]
    pub kd: Option<f64>,
    /// The error e (mm) at which a fuzzy PID's gains are frozen (default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub error: Option<f64>,
    /// The error rate ec (mm/s) at which a fuzzy PID's gains are frozen (default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub error_rate: Option<f64>,
    /// Also simulate the crossing with the controller and analyse its loop along it: at every
    /// --every seconds the plant at the run's pose (θ1 where the controller moved it) and the
    /// gains the controller used then (DIR/along.csv, DIR/along.png|svg).
    #[arg(long)]
    pub along: bool,
    /// The interval of the analysis along the crossing (s; with --along).
    #[arg(
        long,
        value_name = "SECONDS",
        requires = "along",
        default_value_t = 0.25,
        allow_hyphen_values = true
    )]
    pub every: f64,
    /// Set any key of the scenario to a TOML value before it is read (repeat the option for
    /// several), e.g. --set sensor.latency=0.002 (as `antisway simulate --set`).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out/analyze")]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (s, label, base) = load_given_scenario(args.scenario.as_deref(), &args.set)?;
    let model = match args.phase.as_str() {
        "rear" => {
            note_rear_phase_only(&s, "analyze");
            build_model(&s, base.as_deref(), None).with_context(|| format!("in {label}"))?
        }
        "forearm" => {
            if s.plan.forearm_crossing.is_none() {
                bail!("--phase forearm: {label} has no [plan.forearm_crossing] (try the built-in full-crossing)");
            }
            let crossing = super::simulate::build_crossing(&s, base.as_deref(), None)
                .with_context(|| format!("in {label}"))?;
            // Both arms aligned at the forearm's start pitch, as after a crossing that ends
            // where it began; the analysis finds the body's equilibrium tilt itself.
            let aligned = crossing.rear_phase.initial_forearm_pitch;
            crossing
                .forearm_phase_at(aligned, 0.0)
                .with_context(|| format!("in {label}"))?
        }
        other => bail!("--phase {other}: expected rear or forearm"),
    };
    let time = args.time.unwrap_or(model.start_time);
    if args.along {
        if let Some(m) = along_interval_problem(&model, args.every) {
            bail!("--every: {m}");
        }
    }
    let (mut cfg, controller_dir) =
        controller_config(&s, args.controller.as_deref()).with_context(|| format!("in {label}"))?;
    if cfg.kind == ControllerKind::None && args.controller.is_none() {
        println!("note: the scenario has no controller; analysing the paper's PID (choose one with --controller)");
        cfg = ControllerConfig::of_kind(ControllerKind::Pid);
    }
    let controller_dir = controller_dir.or(base.clone());
    if !is_analysed(cfg.kind) {
        bail!(
            "--controller: `{}` has no feedback loop to analyse: pick pid, fuzzy-pid, feedforward-fuzzy-pid or adrc",
            cfg.kind.name()
        );
    }
    for (name, v) in [("--kp", args.kp), ("--ki", args.ki), ("--kd", args.kd)] {
        if v.is_some_and(|x| !x.is_finite()) {
            bail!("{name}: a gain must be a finite number");
        }
    }
    for (name, v) in [("--error", args.error), ("--error-rate", args.error_rate)] {
        if v.is_some_and(|x| !x.is_finite()) {
            bail!("{name}: must be a finite number");
        }
        if v.is_some() && !cfg.kind.needs_schedule() {
            bail!(
                "{name}: only a fuzzy PID's gains depend on the error; `{}` has none to freeze",
                cfg.kind.name()
            );
        }
    }
    if cfg.kind == ControllerKind::Adrc {
        for (name, v) in [("--kp", args.kp), ("--ki", args.ki), ("--kd", args.kd)] {
            if v.is_some() {
                bail!("{name}: adrc has no PID gains (its [adrc] section sets controller_bandwidth and observer_bandwidth)");
            }
        }
    }
    let (error, error_rate) = (args.error.unwrap_or(0.0), args.error_rate.unwrap_or(0.0));
    // The schedule holds its edge's gains beyond its ranges (as the controller does): say so
    // rather than report gains "at" a value they are not of.
    let f = &cfg.fuzzy;
    for (name, v, gain, range, unit) in [
        ("--error", args.error, f.error_gain, f.error_range, "mm"),
        (
            "--error-rate",
            args.error_rate,
            f.error_rate_gain,
            f.error_rate_range,
            "mm/s",
        ),
    ] {
        if let Some(v) = v.filter(|&v| !(range[0]..=range[1]).contains(&(v * gain))) {
            eprintln!(
                "note: {name} {} {unit} is outside the schedule's range [{}, {}] (× {} = {}): the gains are those at its edge, as the controller's would be",
                num(v),
                num(range[0]),
                num(range[1]),
                num(gain),
                num(v * gain)
            );
        }
    }
    if let Some(k) = args.kp {
        cfg.pid.kp = k;
    }
    if let Some(k) = args.ki {
        cfg.pid.ki = k;
    }
    if let Some(k) = args.kd {
        cfg.pid.kd = k;
    }
    let mut ctl = linear_controller(
        &cfg,
        &model,
        controller_dir.as_deref().unwrap_or(Path::new(".")),
        error,
        error_rate,
    )
    .map_err(super::controller_error(&cfg))?;
    // A time outside the run is the option's fault: say so.
    model
        .linearize(antisway_sim::linear::Regime::Slip, time)
        .map_err(|e| match e {
            // (The option is named once: the model calls it `time`.)
            antisway_sim::SimError::Invalid { message, .. } => anyhow::anyhow!("--time: {message}"),
            e => anyhow::anyhow!("--time: {e}"),
        })?;
    let a = analyze_controller(&model, time, &mut ctl)?;
    let pid = ctl.pid;
    let gains = pid.gains;
    let fuzzy = ctl.schedule.is_some();
    let period = model.control_period;
    let delay = model.sensor.latency_periods;
    let name = if s.name.is_empty() {
        "scenario"
    } else {
        &s.name
    };
    print_report(name, &args, time, &cfg, &pid, &a);
    super::make_out_dir(&args.out)?;
    let json = serde_json::json!({
        "scenario": name,
        "time_s": time,
        "phase": args.phase,
        "controller": cfg,
        "law": describe_law(&pid),
        "gains": { "kp": gains.kp, "ki": gains.ki, "kd": gains.kd },
        "fuzzy_point": fuzzy.then(|| serde_json::json!({
            "error": error, "error_rate": error_rate
        })),
        "control_period_s": period,
        "sensor_latency_periods": delay,
        "plants": a.plants,
        "loops": a.loops,
        "damping_study": { "points": a.damping, "stable_above_damping_ratio": a.damping_boundary },
        "frozen_gain_scan": a.scan,
    });
    let path = args.out.join("analysis.json");
    std::fs::write(&path, serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("writing {}", path.display()))?;
    let title = format!("{name}, {} (t = {time:.3} s)", cfg.display_name());
    write_figures(
        &args.out,
        &title,
        period,
        &a.plants,
        &a.loops,
        &a.damping,
        a.damping_boundary,
    )?;
    let mut written = "analysis.json, loop_bode, plant_bode, nyquist, damping".to_string();
    if let Some(scan) = &a.scan {
        write_scan_figures(&args.out, cfg.display_name(), scan)?;
        written.push_str(", frozen_gains_slip, frozen_gains_stick");
    }
    if args.along {
        let mut controller = build_controller(
            &cfg,
            &model,
            controller_dir.as_deref().unwrap_or(Path::new(".")),
        )
        .map_err(super::controller_error(&cfg))?;
        let along =
            along_crossing(&model, controller.as_mut(), &pid, args.every).context("--along")?;
        print_along(&along);
        let label = format!("{name}, {}", cfg.display_name());
        write_along(&args.out, &label, &along)?;
        written.push_str(", along.csv, along.json, along");
        if along.summary.kp_range.0 != along.summary.kp_range.1 {
            write_gain_maps(&args.out, &label, &model, &pid, &along)?;
            written.push_str(", gain_map_slip, gain_map_stick");
        }
    }
    println!("wrote {}: {written} (.png, .svg)", args.out.display());
    Ok(())
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "none".into())
}

fn print_report(
    name: &str,
    args: &Args,
    time: f64,
    cfg: &ControllerConfig,
    pid: &LinearPid,
    a: &ControllerAnalysis,
) {
    let (plants, loops, study) = (&a.plants, &a.loops, &a.damping);
    let (boundary, scan): (Option<f64>, Option<&FrozenGainScan>) =
        (a.damping_boundary, a.scan.as_ref());
    let frozen = if cfg.kind.needs_schedule() {
        format!(
            " (frozen at e = {} mm, ec = {} mm/s)",
            num(args.error.unwrap_or(0.0)),
            num(args.error_rate.unwrap_or(0.0))
        )
    } else {
        String::new()
    };
    // The simulator's "forearm" is the gripping arm: the rear arm in the forearm's crossing.
    let (phase, gripping, moving) = if args.phase == "forearm" {
        (
            " (the forearm's crossing: the rear arm grips, its pitch joint controlled)",
            "θ5",
            "θ1",
        )
    } else {
        ("", "θ1", "θ5")
    };
    println!(
        "{name}{phase} at t = {time:.3} s, controller {}: {}{frozen}",
        cfg.display_name(),
        describe_law(pid)
    );
    let p = &plants[0];
    println!(
        "operating point: {gripping} {:.3}°, {moving} {:.3}°, wind {:.2} N, body tilt {:.4}°, δ* {:.3} mm",
        p.forearm_pitch.to_degrees(),
        p.rear_pitch.to_degrees(),
        p.wind_force,
        p.body_tilt.to_degrees(),
        p.body_offset * 1e3
    );
    println!(
        "swing: J {:.3} kg·m², k {:.2} N·m/rad ({:.3} N·m per mm of δ), mode {:.3} Hz, damping ratio {:.3}",
        p.swing_inertia,
        p.swing_stiffness,
        p.swing_stiffness / (p.offset_per_tilt.abs() * 1e3),
        p.swing_mode() / std::f64::consts::TAU,
        p.swing_damping_ratio()
    );
    println!(
        "gains of δ: ∂δ/∂{gripping} (wheel held) {:.1} mm/rad, ∂δ/∂φ {:.1} mm/rad; servo lag {:.1} ms",
        p.offset_per_pitch * 1e3,
        p.offset_per_tilt * 1e3,
        p.servo_time_constant * 1e3
    );
    println!(
        "{:<6} {:<7} {:>20} {:>38} {:>13} {:>18}  least-damped pole",
        "loop", "stable", "phase margin", "gain margin", "delay margin", "modulus margin"
    );
    for a in loops {
        let m = &a.margins;
        let pm = match (m.phase_margin_deg, m.gain_crossover_hz) {
            (Some(pm), Some(hz)) => format!("{pm:.1}° at {hz:.3} Hz"),
            _ => "none".into(),
        };
        let one = |db: Option<f64>, hz: Option<f64>| match (db, hz) {
            (Some(db), Some(hz)) => Some(format!("{db:+.1} dB at {hz:.2} Hz")),
            _ => None,
        };
        let gm = [
            one(m.gain_margin_db, m.phase_crossover_hz),
            one(m.gain_reduction_margin_db, m.gain_reduction_crossover_hz),
        ]
        .into_iter()
        .flatten()
        .collect::<Vec<_>>()
        .join(", ");
        let gm = if gm.is_empty() { "none".into() } else { gm };
        let dm = opt(m.delay_margin_s, |s| format!("{:.1} ms", s * 1e3));
        let mm = format!(
            "{} at {:.3} Hz",
            antisway_sim::readable_number(m.modulus_margin, Some(3)),
            m.modulus_margin_hz
        );
        // The oscillatory pole with the least damping, else the slowest one.
        let least = a
            .poles
            .iter()
            .filter(|p| p.frequency_hz > 0.0 && p.frequency_hz.is_finite())
            .min_by(|x, y| x.damping_ratio.total_cmp(&y.damping_ratio))
            .or(a.poles.first());
        let lp = least
            .map(|p| {
                let z = antisway_sim::readable_number(p.magnitude, Some(5));
                if p.damping_ratio.is_finite() {
                    format!(
                        "{:.3} Hz, ζ {:.3}, |z| {z}",
                        p.frequency_hz, p.damping_ratio
                    )
                } else {
                    // z = 1 (s = 0: an integrator, ζ undefined) or z = 0 (a pure delay).
                    format!("a pole at z = {z} (ζ undefined)")
                }
            })
            .unwrap_or_default();
        println!(
            "{:<6} {:<7} {:>20} {:>38} {:>13} {:>18}  {}",
            a.regime.name(),
            if a.stable { "yes" } else { "NO" },
            pm,
            gm,
            dm,
            mm,
            lp
        );
    }
    let noise: Vec<String> = loops
        .iter()
        .map(|a| match a.noise {
            Some(g) => format!(
                "{} std δ {:.3}× its σ, std ω {:.3} rad/s per mm of σ",
                a.regime.name(),
                g.body_offset,
                g.forearm_speed * 1e-3
            ),
            None => format!("{} unbounded (unstable)", a.regime.name()),
        })
        .collect();
    println!(
        "white noise σ on the measured δ (an angle sensor's σ_β × {:.0} mm): {}",
        plants[0].offset_per_tilt.abs() * 1e3,
        noise.join("; ")
    );
    for a in loops.iter().filter(|a| a.margins.gain_crossovers > 1) {
        println!(
            "note: the {} loop's gain crosses 0 dB {} times (a resonance); its phase margin is the crossover closest to −180°, and the poles, not the margins, decide stability",
            a.regime.name(),
            a.margins.gain_crossovers
        );
    }
    let calibrated = p.swing_damping_ratio();
    match boundary {
        Some(b) => println!(
            "damping study (slip): these gains need a swing damping ratio above {b:.3} (the scenario's is {calibrated:.3})"
        ),
        None if study.iter().all(|d| d.stable) => println!(
            "damping study (slip): stable at every damping ratio from 0 to {:.2}",
            study.last().map(|d| d.damping_ratio).unwrap_or(0.0)
        ),
        None => println!(
            "damping study (slip): no single stability boundary between damping ratio 0 and {:.2} (stable at {} of {} points)",
            study.last().map(|d| d.damping_ratio).unwrap_or(0.0),
            study.iter().filter(|d| d.stable).count(),
            study.len()
        ),
    }
    if let Some(sc) = scan {
        println!(
            "frozen gains over the schedule's {}-point input grid: Kp {:.4}…{:.4}, Ki {:.4}…{:.4}, Kd {:.5}…{:.5}; slip loop stable at {} and stick loop at {} of {} points",
            sc.points,
            sc.kp_range.0,
            sc.kp_range.1,
            sc.ki_range.0,
            sc.ki_range.1,
            sc.kd_range.0,
            sc.kd_range.1,
            sc.slip_stable,
            sc.stick_stable,
            sc.points
        );
    }
}

/// Phase in degrees along the frequency grid without 360° jumps.
fn unwrapped(values: impl Iterator<Item = num_complex::Complex64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for v in values {
        let mut ph = v.arg().to_degrees();
        if let Some(&last) = out.last() {
            ph += 360.0 * ((last - ph) / 360.0).round();
        }
        out.push(ph);
    }
    out
}

#[allow(clippy::too_many_arguments)]
fn write_figures(
    dir: &Path,
    title: &str,
    period: f64,
    plants: &[LinearPlant],
    loops: &[LoopAnalysis],
    study: &[DampingPoint],
    boundary: Option<f64>,
) -> anyhow::Result<()> {
    let r = &loops[0].frequency_response;
    let (lo, hi) = (r[0].hz, r[r.len() - 1].hz);
    // Loop.
    let (mut gain, mut phase) = bode_panels(
        ("loop gain |L| (dB)", "loop phase ∠L (°)"),
        loops,
        &|p| p.loop_value(),
    );
    gain = gain.with(Series::dashed("0 dB", vec![(lo, 0.0), (hi, 0.0)]));
    phase = phase.with(Series::dashed("−180°", vec![(lo, -180.0), (hi, -180.0)]));
    let fig = bode_figure(format!("Loop L = −K·P — {title}"), gain, phase);
    antisway_plot::save(&fig.into(), dir.join("loop_bode"))?;
    // Plant, from ω (rad/s) to δ (mm).
    let (gain, phase) = bode_panels(
        ("plant gain |P| (dB, mm per rad/s)", "plant phase ∠P (°)"),
        loops,
        &|p| p.plant_value() * 1e3,
    );
    let fig = bode_figure(
        format!("Plant P: forearm pitch speed ω → body offset δ — {title}"),
        gain,
        phase,
    );
    antisway_plot::save(&fig.into(), dir.join("plant_bode"))?;
    // Nyquist, positive frequencies, near −1.
    let mut ny = LineChart::new(
        format!("Nyquist plot of L (positive frequencies) — {title}"),
        "Re L",
        "Im L",
    );
    for a in loops {
        let pts: Vec<(f64, f64)> = a
            .frequency_response
            .iter()
            .map(|p| p.loop_value())
            .filter(|v| v.norm() < 4.0)
            .map(|v| (v.re, v.im))
            .collect();
        ny = ny.with(Series::line(a.regime.name(), pts));
    }
    let circle: Vec<(f64, f64)> = (0..=120)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 120.0;
            (t.cos(), t.sin())
        })
        .collect();
    ny = ny
        .with(Series::dashed("unit circle", circle))
        .with(Series::points("−1", vec![(-1.0, 0.0)]));
    ny.x_range = Some((-3.0, 1.5));
    ny.y_range = Some((-2.5, 2.5));
    ny.size = Some((900, 800));
    antisway_plot::save(&ny.into(), dir.join("nyquist"))?;
    // Damping study.
    let pm: Vec<(f64, f64)> = study
        .iter()
        .filter_map(|d| d.phase_margin_deg.map(|m| (d.damping_ratio, m)))
        .collect();
    let decay: Vec<(f64, f64)> = study
        .iter()
        .map(|d| (d.damping_ratio, -d.spectral_radius.ln() / period))
        .collect();
    let mut decay_panel = Panel::new("slowest closed-loop decay rate (1/s)")
        .with(Series::line("−ln max|z| / T", decay))
        .with(Series::dashed(
            "stability limit",
            vec![
                (0.0, 0.0),
                (study.last().map(|d| d.damping_ratio).unwrap_or(1.0), 0.0),
            ],
        ));
    let calibrated = plants[0].swing_damping_ratio();
    let mut pm_panel = Panel::new("phase margin (°)")
        .with(Series::line("slip loop", pm))
        .with(Series::dashed(
            "0°",
            vec![
                (0.0, 0.0),
                (study.last().map(|d| d.damping_ratio).unwrap_or(1.0), 0.0),
            ],
        ));
    for panel in [&mut pm_panel, &mut decay_panel] {
        let (y0, y1) = y_span(&panel.series);
        panel.series.push(Series::dashed(
            format!("scenario's ζ = {calibrated:.3}"),
            vec![(calibrated, y0), (calibrated, y1)],
        ));
        if let Some(b) = boundary {
            panel.series.push(Series::dashed(
                format!("stable above ζ = {b:.3}"),
                vec![(b, y0), (b, y1)],
            ));
        }
    }
    let fig = Stacked {
        title: format!("The slip loop against the swing's damping ratio — {title}"),
        x_label: "swing damping ratio ζ".into(),
        x_log: false,
        panels: vec![pm_panel, decay_panel],
        size: None,
    };
    antisway_plot::save(&fig.into(), dir.join("damping"))?;
    Ok(())
}

/// The frozen-gain scan as two heat maps (slip and stick): the slowest closed-loop decay
/// rate over the schedule's inputs, negative where the frozen loop is unstable.
fn write_scan_figures(dir: &Path, controller: &str, scan: &FrozenGainScan) -> anyhow::Result<()> {
    let n = scan.error_rates.len();
    for (name, pick) in [
        (
            "slip",
            (|p: &FrozenPoint| p.slip_decay_rate) as fn(&FrozenPoint) -> f64,
        ),
        ("stick", |p: &FrozenPoint| p.stick_decay_rate),
    ] {
        // z[j][i]: error i, error rate j; the scan is error-major.
        let z = (0..n)
            .map(|j| {
                (0..scan.errors.len())
                    .map(|i| pick(&scan.loops[i * n + j]))
                    .collect()
            })
            .collect();
        let fig = Surface {
            title: format!(
                "{controller}, {name} loop at frozen gains: slowest decay rate (< 0: unstable)"
            ),
            x_label: "error e (mm)".into(),
            y_label: "error rate ec (mm/s)".into(),
            z_label: "decay rate (1/s)".into(),
            x: scan.errors.clone(),
            y: scan.error_rates.clone(),
            z,
            overlay: Vec::new(),
            size: None,
        };
        antisway_plot::save(&fig.into(), dir.join(format!("frozen_gains_{name}")))?;
    }
    Ok(())
}

/// A Bode figure: gain over phase on a log frequency axis.
fn bode_figure(title: String, gain: Panel, phase: Panel) -> Stacked {
    Stacked {
        title,
        x_label: "frequency (Hz)".into(),
        x_log: true,
        panels: vec![gain, phase],
        size: None,
    }
}

/// Gain (dB) and unwrapped phase (°) panels of `value` of each loop's response.
fn bode_panels(
    (gain_label, phase_label): (&str, &str),
    loops: &[LoopAnalysis],
    value: &dyn Fn(&FrequencyPoint) -> num_complex::Complex64,
) -> (Panel, Panel) {
    let (mut gain, mut phase) = (Panel::new(gain_label), Panel::new(phase_label));
    for a in loops {
        let r = &a.frequency_response;
        let g = r.iter().map(|p| (p.hz, bode(value(p)).0)).collect();
        let ph = unwrapped(r.iter().map(value));
        gain = gain.with(Series::line(a.regime.name(), g));
        phase = phase.with(Series::line(
            a.regime.name(),
            r.iter().map(|p| p.hz).zip(ph).collect(),
        ));
    }
    (gain, phase)
}

fn y_span(series: &[Series]) -> (f64, f64) {
    let ys = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite());
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if lo <= hi {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

fn print_along(a: &AlongCrossing) {
    let n = a.points.len();
    println!(
        "along the crossing ({n} instants every {:.3} s of the simulated run, peak |δ| {:.2} mm; each loop frozen at that instant's pose and gains):",
        a.summary.every_s, a.summary.peak_offset_mm
    );
    println!(
        "  stable at: slip loop {} of {n}, stick loop {} of {n}, the loop of the regime the wheel was in {} of {n}",
        a.summary.slip_stable, a.summary.stick_stable, a.summary.active_stable
    );
    if a.summary.at_limit > 0 {
        println!(
            "  {} instants with the forearm joint at its speed or angle limit (the loop is open there; the frozen loop does not describe them)",
            a.summary.at_limit
        );
    }
    if a.summary.kp_range.0 != a.summary.kp_range.1 {
        println!(
            "  Kp used: {:.4} … {:.4} rad/s per mm",
            a.summary.kp_range.0, a.summary.kp_range.1
        );
    }
    for (name, least) in [
        ("slip", a.summary.least_slip_delay_margin),
        ("stick", a.summary.least_stick_delay_margin),
    ] {
        if let Some((t, d)) = least {
            println!(
                "  least {name} delay margin (stable instants): {:.1} ms at t = {t:.2} s",
                d * 1e3
            );
        }
    }
    match a.summary.first_active_unstable_s {
        Some(t) => println!(
            "  first instant whose active loop is unstable: t = {t:.2} s{}",
            if a.summary.first_unstable_joint_free == Some(true) {
                " (the joint free of its limits: the loop itself lost stability)"
            } else {
                " (the joint at a limit)"
            }
        ),
        None => println!("  the active loop is stable at every instant"),
    }
}

fn write_along(dir: &Path, title: &str, a: &AlongCrossing) -> anyhow::Result<()> {
    use std::fmt::Write as _;
    let mut csv = String::from("time_s,forearm_pitch_deg,rear_pitch_deg,wind_force_n,body_offset_mm,contact,at_limit,kp,ki,kd,swing_mode_hz");
    for r in ["slip", "stick"] {
        write!(
            csv,
            ",{r}_stable,{r}_spectral_radius,{r}_phase_margin_deg,{r}_delay_margin_ms,{r}_gain_margin_db,{r}_gain_reduction_margin_db"
        )?;
    }
    csv.push('\n');
    let o = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for p in &a.points {
        write!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            p.time,
            p.forearm_pitch.to_degrees(),
            p.rear_pitch.to_degrees(),
            p.wind_force,
            p.body_offset * 1e3,
            p.contact,
            p.at_limit as u8,
            p.kp,
            p.ki,
            p.kd,
            p.swing_mode_hz
        )?;
        for b in [&p.slip, &p.stick] {
            write!(
                csv,
                ",{},{},{},{},{},{}",
                b.stable as u8,
                b.spectral_radius,
                o(b.phase_margin_deg),
                o(b.delay_margin_s.map(|d| d * 1e3)),
                o(b.gain_margin_db),
                o(b.gain_reduction_margin_db)
            )?;
        }
        csv.push('\n');
    }
    let path = dir.join("along.csv");
    std::fs::write(&path, csv).with_context(|| format!("writing {}", path.display()))?;
    let summary = serde_json::json!({
        "every_s": a.summary.every_s,
        "instants": a.points.len(),
        "peak_offset_mm": a.summary.peak_offset_mm,
        "slip_stable": a.summary.slip_stable,
        "stick_stable": a.summary.stick_stable,
        "active_stable": a.summary.active_stable,
        "at_limit": a.summary.at_limit,
        "first_active_unstable_s": a.summary.first_active_unstable_s,
        "first_unstable_joint_free": a.summary.first_unstable_joint_free,
        "least_slip_delay_margin": a.summary.least_slip_delay_margin.map(|(t, d)| serde_json::json!({"time_s": t, "margin_ms": d * 1e3})),
        "least_stick_delay_margin": a.summary.least_stick_delay_margin.map(|(t, d)| serde_json::json!({"time_s": t, "margin_ms": d * 1e3})),
        "kp_range": a.summary.kp_range,
    });
    let path = dir.join("along.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", path.display()))?;
    // δ, Kp, and each loop's margins (stable instants) with its unstable instants marked.
    let mut offset = Panel::new("body offset δ (mm), the simulated run").with(Series::line(
        "δ",
        a.points
            .iter()
            .map(|p| (p.time, p.body_offset * 1e3))
            .collect(),
    ));
    let limited: Vec<(f64, f64)> = a
        .points
        .iter()
        .filter(|p| p.at_limit)
        .map(|p| (p.time, p.body_offset * 1e3))
        .collect();
    if !limited.is_empty() {
        offset = offset.with(Series::points("forearm joint at a limit", limited));
    }
    let end = a.points.last().map_or(1.0, |p| p.time);
    let gain = |label: &str, name: &str, pick: fn(&AlongPoint) -> f64| {
        Panel::new(label)
            .with(Series::line(
                name,
                a.points.iter().map(|p| (p.time, pick(p))).collect(),
            ))
            .with(Series::dashed("0", vec![(0.0, 0.0), (end, 0.0)]))
    };
    let margin_panel = |label: &str, pick: fn(&LoopBrief) -> Option<f64>| {
        let mut panel = Panel::new(label);
        for (name, side) in [
            ("slip", (|p| &p.slip) as fn(&AlongPoint) -> &LoopBrief),
            ("stick", |p| &p.stick),
        ] {
            let stable: Vec<(f64, f64)> = a
                .points
                .iter()
                .filter(|p| side(p).stable)
                .filter_map(|p| pick(side(p)).map(|v| (p.time, v)))
                .collect();
            let unstable: Vec<(f64, f64)> = a
                .points
                .iter()
                .filter(|p| !side(p).stable)
                .map(|p| (p.time, 0.0))
                .collect();
            panel = panel.with(Series::points(format!("{name} loop"), stable));
            if !unstable.is_empty() {
                panel = panel.with(Series::points(
                    format!("{name} loop unstable (at 0)"),
                    unstable,
                ));
            }
        }
        panel
    };
    let delay = margin_panel("delay margin (ms)", |b| b.delay_margin_s.map(|d| d * 1e3));
    let phase = margin_panel("phase margin (°)", |b| b.phase_margin_deg);
    let mut panels = vec![offset];
    if a.summary.kp_range.0 != a.summary.kp_range.1 {
        panels.push(gain("Kp used (rad/s per mm)", "Kp", |p| p.kp));
        panels.push(gain("Kd used (rad/s per mm/s)", "Kd", |p| p.kd));
    }
    panels.extend([phase, delay]);
    let fig = Stacked {
        title: format!("The loop along the crossing (frozen at each instant) — {title}"),
        x_label: "time (s)".into(),
        x_log: false,
        panels,
        size: None,
    };
    antisway_plot::save(&fig.into(), dir.join("along"))?;
    Ok(())
}

/// Grid points per axis of the gain maps.
const GAIN_MAP_POINTS: usize = 61;
/// The colour scale's bound on the gain maps' decay rate (1/s).
const MAP_CLIP: f64 = 5.0;

/// A scheduled law's stability in the (Kp, Kd) plane at the first unstable instant of the run
/// (else its first instant), Ki as it was then, with the gains it used up to that instant (the
/// whole run if none) drawn over it. The decay rate is drawn clipped to ±c, c the largest
/// decay rate of the map (at most [`MAP_CLIP`]), so that the stability boundary (0) sits
/// mid-scale.
fn write_gain_maps(
    dir: &Path,
    label: &str,
    model: &antisway_sim::Model,
    pid: &LinearPid,
    a: &AlongCrossing,
) -> anyhow::Result<()> {
    let at = a.onset.unwrap_or(a.points[0]);
    let span = |pick: fn(&AlongPoint) -> f64| {
        let (lo, hi) = a
            .points
            .iter()
            .map(pick)
            .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let pad = 0.15 * (hi - lo).max(1e-6);
        (lo - pad, hi + pad)
    };
    let law = LinearPid {
        gains: antisway_control::PidGains {
            kp: at.kp,
            ki: at.ki,
            kd: at.kd,
        },
        ..*pid
    };
    let map = antisway_experiments::linear::gain_map(
        model,
        (at.time, at.forearm_pitch),
        &law,
        span(|p| p.kp),
        span(|p| p.kd),
        GAIN_MAP_POINTS,
    )?;
    // The gains' path at every control instant, up to the first unstable one.
    let until = a.onset.map_or(f64::INFINITY, |o| o.time);
    let path: Vec<(f64, f64)> = a
        .gains_used
        .iter()
        .filter(|g| g.0 <= until)
        .map(|g| (g.1, g.2))
        .collect();
    let mut overlay = vec![Series::line(
        match a.onset {
            Some(o) => format!("gains used up to {:.2} s", o.time),
            None => "gains used".to_string(),
        },
        path,
    )];
    if let Some(o) = a.onset {
        overlay.push(Series::points(
            format!("first unstable instant, {:.2} s", o.time),
            vec![(o.kp, o.kd)],
        ));
    }
    for (name, z) in [("slip", &map.slip), ("stick", &map.stick)] {
        let top = z.iter().flatten().copied().fold(0.0f64, f64::max);
        let clip = if top > 0.0 {
            top.min(MAP_CLIP)
        } else {
            MAP_CLIP
        };
        let fig = Surface {
            title: format!(
                "{label}, {name} loop at t = {:.2} s (Ki {:.4}): decay rate over (Kp, Kd)",
                map.time, map.ki
            ),
            x_label: "Kp (rad/s per mm)".into(),
            y_label: "Kd (rad/s per mm/s)".into(),
            z_label: format!("slowest decay rate (1/s; < 0 unstable; clipped to ±{clip:.2})"),
            x: map.kp.clone(),
            y: map.kd.clone(),
            z: z.iter()
                .map(|row| row.iter().map(|v| v.clamp(-clip, clip)).collect())
                .collect(),
            overlay: overlay.clone(),
            size: None,
        };
        antisway_plot::save(&fig.into(), dir.join(format!("gain_map_{name}")))?;
    }
    Ok(())
}
