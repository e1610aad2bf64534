//! `antisway hil`: the upper computer against a real or emulated control board.
//!
//! The same controller objects as in simulation (built from the same settings), fed with
//! δ = l8(θ1)·sin β computed from the board's telemetry as the paper's upper computer
//! does. The robot geometry (l8), the joint limits and the δ-rate filter come from a
//! scenario (default paper-calm), so host and simulation agree; the delay margin printed
//! before the run is that of the scenario's plant linearised at its start (robot, friction,
//! damping, the rear arm's and the wind's values at t = 0, the sensor's latency). The
//! scenario's sensor noise, bias and quantisation and its seed are not used (the board's
//! own sensor measures β); a `--set` of them is noted.

use std::io::{IsTerminal, Write};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::num;
use antisway_control::config::build_for_robot;
use antisway_control::Controller;
use antisway_link::host::{self, HostConfig, Outcome, StatusLine};
use antisway_link::transport::{Transport, UdpTransport};
use antisway_link::Mode;
use antisway_sim::Model;
use anyhow::{bail, Context};

#[derive(clap::Args)]
pub struct Args {
    /// Serial device of the board (a USB/RS-232 adapter, or the path `board-sim --pty` printed).
    #[arg(long, conflicts_with = "udp")]
    pub port: Option<String>,
    /// UDP address of the board (IP:PORT).
    #[arg(long, value_name = "IP:PORT", value_parser = super::link_args::udp_address, conflicts_with = "port")]
    pub udp: Option<SocketAddr>,
    /// Serial baud rate (default 115200; only with --port).
    #[arg(long, value_parser = super::count::<u32>(0, u32::MAX as u64))]
    pub baud: Option<u32>,
    /// Controller: a kind with its default settings (none, pid, fuzzy-pid,
    /// feedforward-fuzzy-pid, adrc), a file shipped in controllers/ or a controller file.
    #[arg(
        long,
        value_name = "NAME|FILE",
        default_value = "fuzzy-pid",
        conflicts_with = "controller_file"
    )]
    pub controller: String,
    /// Controller settings file (as controllers/*.toml) instead of --controller.
    #[arg(long)]
    pub controller_file: Option<PathBuf>,
    /// Scenario giving the robot geometry, joint limits and δ-rate filter, and the plant of
    /// the delay margin printed before the run (default paper-calm).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Set any key of the scenario to a TOML value before it is read (repeat the option for
    /// several), e.g. --set robot.payload_mass=2.0 (as `antisway simulate --set`). The keys
    /// hil's own options replace (integration.control_rate: --rate; duration: --duration;
    /// controller: --controller) are refused.
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Control-loop rate (Hz), 1–1000; match the board's tick rate.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Stop after this long (s); default: until Ctrl-C or the board stops.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Telemetry older than this (ms) → command hold.
    #[arg(long, default_value_t = 30.0)]
    pub stale_ms: f64,
    /// Telemetry gone for this long (ms) → safe-stop and give up.
    #[arg(long, default_value_t = 2000.0)]
    pub link_lost_ms: f64,
    /// How long to wait for the board's hello (ms).
    #[arg(long, default_value_t = 2000.0)]
    pub hello_timeout_ms: f64,
    /// Blend-in time of the controller's output after a hold (ms).
    #[arg(long, default_value_t = 100.0)]
    pub resume_ramp_ms: f64,
    /// Safety monitor: largest |β| (degrees).
    #[arg(long, default_value_t = 20.0)]
    pub max_swing_deg: f64,
    /// Safety monitor: largest |δ| (mm).
    #[arg(long, default_value_t = 150.0)]
    pub max_offset_mm: f64,
    /// Run the loop under SCHED_FIFO at this priority (1–99; needs root or CAP_SYS_NICE).
    #[arg(long)]
    pub realtime: Option<i32>,
    /// Per-cycle CSV log (flushed every line, so a killed run keeps it).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write the run's outcome, counts and timings as JSON here at the end.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// No status line.
    #[arg(long)]
    pub quiet: bool,
}

/// The controller `--controller`/`--controller-file` name, built for `model`'s robot and
/// limits at `rate`, with the settings and the fuzzy engine it was built from.
fn build_controller(
    kind: &str,
    file: Option<&Path>,
    model: &Model,
    rate: f64,
) -> anyhow::Result<(
    Box<dyn Controller + Send>,
    antisway_control::ControllerConfig,
    Option<antisway_fuzzy::Engine>,
)> {
    let named = match file {
        Some(p) if p.is_dir() => bail!(
            "--controller-file {}: is a directory; name a controller file in it (e.g. controllers/paper_pid.toml)",
            p.display()
        ),
        Some(p) if !p.is_file() => {
            bail!("--controller-file {}: no such file", p.display())
        }
        Some(p) => super::controller_ref::resolve(
            &p.display().to_string(),
            Path::new("."),
            "--controller-file",
        )?,
        None => super::controller_ref::resolve(kind, Path::new("."), "--controller")?,
    };
    let engine = named.engine()?;
    let cfg = named.config;
    // Wind lever 0 (wind at the box centre) as the other callers of build_for_robot;
    // only the feedforward controller's balance uses it.
    let c = build_for_robot(
        &cfg,
        model.joint_limits(),
        1.0 / rate,
        &model.robot,
        0.0,
        engine.clone(),
    )
    .with_context(|| format!("building controller `{}`", cfg.kind.name()))?;
    Ok((c, cfg, engine))
}

/// The loop's delay margin (s) at `rate` on the scenario's plant (linear analysis, both
/// contact regimes): `Some(None)` if it is unstable there, `None` for a controller without
/// a feedback loop.
fn delay_margin_at(
    s: &antisway_sim::Scenario,
    base: Option<&Path>,
    rate: f64,
    cfg: &antisway_control::ControllerConfig,
    engine: Option<antisway_fuzzy::Engine>,
) -> anyhow::Result<Option<Option<f64>>> {
    if !antisway_experiments::linear::is_analysed(cfg.kind) {
        return Ok(None);
    }
    let mut at_rate = s.clone();
    at_rate.integration.control_rate = rate;
    let model = super::simulate::build_model(&at_rate, base, None)?;
    let ctl = antisway_experiments::linear::linear_controller_with(cfg, &model, engine, 0.0, 0.0)?;
    Ok(Some(antisway_experiments::linear::delay_margin(
        &model, &ctl,
    )?))
}

/// That `path` can be written (`option` names it in the error), checked without leaving a
/// file behind: a file that exists is opened for writing and kept, a new one is made and
/// removed again.
fn writable(path: &Path, option: &str) -> anyhow::Result<()> {
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .with_context(|| format!("{option} {}: cannot write the file", path.display()))?;
    if !existed {
        let _ = std::fs::remove_file(path);
    }
    Ok(())
}

pub(crate) fn check_baud(baud: u32) -> anyhow::Result<()> {
    if baud == 0 {
        bail!("--baud 0: must be a positive baud rate, e.g. 115200 (0 means hang up the line)");
    }
    Ok(())
}

/// A `--NAME` time in milliseconds within `lo`…`hi` (`lo` itself allowed only if
/// `lo_allowed`), as a Duration.
pub(crate) fn ms_within(
    v: f64,
    name: &str,
    lo: f64,
    lo_allowed: bool,
    hi: f64,
) -> anyhow::Result<Duration> {
    let ok = v.is_finite() && (v > lo || (lo_allowed && v == lo)) && v <= hi;
    // Huge and tiny values in e-notation, not 300 digits.
    let shown = antisway_sim::readable_number(v, None);
    if !ok {
        let open = if lo_allowed { '[' } else { '(' };
        bail!("--{name} {shown}: must be within {open}{lo}, {hi}] ms");
    }
    let d = Duration::from_secs_f64(v * 1e-3);
    // A positive time below a nanosecond is a zero Duration (it was then refused as "0 ms",
    // a value never given, without the option's name).
    if d.is_zero() && v > 0.0 {
        bail!("--{name} {shown}: shorter than the clock's 1 ns resolution; give at least 1e-6 ms");
    }
    Ok(d)
}

fn print_status(s: &StatusLine, tty: bool) {
    let mode = match s.mode {
        Mode::Run => "run",
        Mode::Hold => "HOLD",
        Mode::SafeStop => "SAFE-STOP",
    };
    let line = format!(
        "hil t={:7.2} s  δ={:+7.2} mm  ω={:+.4} rad/s  {:4}{}  rx {} (bad {})  tx {}",
        s.host_time_s,
        s.body_offset_m * 1e3,
        s.forearm_speed,
        mode,
        if s.stale { " stale" } else { "" },
        s.telemetry_accepted,
        s.bad_frames,
        s.frames_sent
    );
    if tty {
        eprint!("\r{line}\x1b[K");
    } else {
        eprintln!("{line}");
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    // What hil takes from its own options, not the scenario: such an edit changed nothing.
    for set in &args.set {
        let key = super::sweep::SpecEdit::key_path(set);
        let key: Vec<&str> = key.iter().map(String::as_str).collect();
        let instead = match key.as_slice() {
            ["integration", "control_rate"] => Some("--rate"),
            ["duration"] => Some("--duration"),
            ["controller", ..] => Some("--controller or --controller-file"),
            ["sensor", "noise_std" | "bias" | "quantisation"] | ["seed"] => {
                eprintln!(
                    "note: --set {}: hil does not use it (the board's own sensor measures β)",
                    set.trim()
                );
                None
            }
            _ => None,
        };
        if let Some(option) = instead {
            bail!(
                "--set {}: hil takes this from {option}, not from the scenario",
                set.trim()
            );
        }
    }
    let (s, base) = super::simulate::load_scenario_with(args.scenario.as_deref(), &args.set)?;
    super::simulate::note_rear_phase_only(&s, "hil");
    let model = super::simulate::build_model(&s, base.as_deref(), None)?;
    if !(args.rate.is_finite() && (1.0..=1000.0).contains(&args.rate)) {
        bail!("--rate {}: must be within 1–1000 Hz", num(args.rate));
    }
    let (mut controller, cfg, engine) = build_controller(
        &args.controller,
        args.controller_file.as_deref(),
        &model,
        args.rate,
    )?;
    // What the loop tolerates, before it runs: the delay margin at this rate on the
    // scenario's plant, against which the measured round trip is judged at the end.
    let margin = delay_margin_at(&s, base.as_deref(), args.rate, &cfg, engine)?;
    match margin {
        Some(Some(d)) => eprintln!(
            "hil: linear analysis at {} Hz on the scenario's plant: delay margin {:.1} ms (the smaller of the slip and stick loops; `antisway analyze`)",
            args.rate,
            d * 1e3
        ),
        Some(None) => eprintln!(
            "hil: WARNING: the linear analysis finds this controller's loop unstable at {} Hz on the scenario's plant (`antisway analyze` with integration.control_rate = {})",
            args.rate, args.rate
        ),
        None => {}
    }
    let period_ms = 1e3 / args.rate;
    if args.stale_ms <= period_ms {
        bail!(
            "--stale-ms {}: must be longer than one control period ({period_ms:.1} ms at \
             --rate {}), or every cycle finds the telemetry stale",
            num(args.stale_ms),
            args.rate
        );
    }
    let stale_after = ms_within(args.stale_ms, "stale-ms", 0.0, false, 60_000.0)?;
    if args.link_lost_ms <= args.stale_ms {
        bail!(
            "--link-lost-ms {} must exceed --stale-ms {}",
            num(args.link_lost_ms),
            num(args.stale_ms)
        );
    }
    if !(args.max_swing_deg > 0.0 && args.max_swing_deg < 90.0) {
        bail!(
            "--max-swing-deg {}: must be within (0, 90) degrees (the box hangs below the \
             line, so |β| < 90° and a larger limit would never trip)",
            num(args.max_swing_deg)
        );
    }
    if !(args.max_offset_mm.is_finite() && args.max_offset_mm > 0.0) {
        bail!(
            "--max-offset-mm {}: must be a positive number of mm",
            num(args.max_offset_mm)
        );
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            bail!(
                "--duration {}: must be a positive number of seconds",
                num(d)
            );
        }
    }
    let config = HostConfig {
        rate_hz: args.rate,
        duration: args.duration,
        rate_filter_time: model.sensor.rate_filter_time,
        stale_after,
        link_lost_after: ms_within(args.link_lost_ms, "link-lost-ms", 0.0, false, 600_000.0)?,
        hello_timeout: ms_within(
            args.hello_timeout_ms,
            "hello-timeout-ms",
            0.0,
            false,
            600_000.0,
        )?,
        resume_ramp: ms_within(args.resume_ramp_ms, "resume-ramp-ms", 0.0, true, 60_000.0)?,
        max_swing_angle: args.max_swing_deg.to_radians(),
        max_body_offset: args.max_offset_mm * 1e-3,
        // θ1 beyond the joint's limits by more than the servo can overshoot them (one
        // period at full speed, and 0.05 rad for the encoder) is an encoder fault.
        forearm_pitch_range: {
            let l = model.joint_limits();
            let margin = 0.05 + l.max_speed / args.rate;
            Some((l.min_angle - margin, l.max_angle + margin))
        },
    };
    config.validate().map_err(|e| anyhow::anyhow!("hil: {e}"))?;
    if let (Some(b), Some(_)) = (args.baud, args.udp) {
        bail!("--baud {b} with --udp: UDP has no baud rate; drop --baud (it is for --port)");
    }
    let baud = args.baud.unwrap_or(115_200);
    check_baud(baud)?;
    // The outputs before the board is reached (an unwritable --summary was found after the
    // run, and its error replaced the run's own outcome), and not one file for both.
    if let (Some(l), Some(s)) = (&args.log, &args.summary) {
        if l == s {
            bail!("--log and --summary both name {}: the summary would overwrite the log; give two files", l.display());
        }
    }
    if let Some(p) = &args.summary {
        writable(p, "--summary")?;
    }
    let mut transport: Box<dyn Transport> = match (&args.port, args.udp) {
        (Some(p), None) => Box::new(super::link_args::open_serial(p, baud, "")?),
        (None, Some(a)) => Box::new(UdpTransport::connect(a)?),
        _ => bail!("hil: say where the board is: --port PATH or --udp ADDR"),
    };
    let (stop, mut log) = start_loop(args.realtime, args.log.as_deref())?;
    let robot = model.robot.clone();
    let offset = move |swing: f64, forearm: f64| robot.box_distance(forearm) * swing.sin();
    let tty = std::io::stderr().is_terminal();
    let quiet = args.quiet;
    let mut last_plain = -1.0_f64;
    let rate = args.rate;
    let mut warned = false;
    let mut on_status = |s: &StatusLine| {
        // The board's rate, learnt from its telemetry's clock: say at once if it is not ours.
        if let Some(w) = s
            .board_telemetry_period_ms
            .and_then(|p| host::rate_mismatch(p, rate))
        {
            if !warned {
                warned = true;
                if tty && !quiet {
                    eprintln!();
                }
                eprintln!("hil: WARNING: {w}");
            }
        }
        if quiet {
            return;
        }
        // Off a terminal, one line a second is enough.
        if tty || s.host_time_s - last_plain >= 0.99 {
            last_plain = s.host_time_s;
            print_status(s, tty);
        }
    };
    eprintln!(
        "hil: {} at {} Hz, controller {}",
        transport.describe(),
        args.rate,
        args.controller_file
            .as_ref()
            .map_or(args.controller.clone(), |p| p.display().to_string())
    );
    let report = host::run(
        transport.as_mut(),
        controller.as_mut(),
        &offset,
        &config,
        log.as_mut().map(|l| l as &mut dyn Write),
        &stop,
        &mut on_status,
    )?;
    if tty && !quiet {
        eprintln!();
    }
    if let (false, Some(w)) = (warned, report.rate_mismatch(args.rate)) {
        eprintln!("hil: WARNING: {w}");
    }
    if report.controller_faults > 0 {
        eprintln!(
            "hil: WARNING: {} of the controller's {} steps gave a fault or a non-finite speed; ω = 0 was sent for them (controller_faults in --summary)",
            report.controller_faults, report.controller_steps
        );
    }
    let round_trip = report.command_round_trip;
    if let Some(Some(d)) = margin {
        if round_trip.count > 0 && round_trip.p99_ms > d * 1e3 {
            eprintln!(
                "hil: WARNING: the command round trip's p99 ({:.1} ms) exceeds the loop's delay margin ({:.1} ms): on the real plant, expect the swing to oscillate",
                round_trip.p99_ms,
                d * 1e3
            );
        }
    }
    if let Some(p) = &args.summary {
        let mut v = serde_json::to_value(&report)?;
        if let (serde_json::Value::Object(o), Some(m)) = (&mut v, margin) {
            o.insert(
                "delay_margin_ms".into(),
                serde_json::json!(m.map(|d| d * 1e3)),
            );
        }
        std::fs::write(p, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    eprintln!(
        "hil: {} cycles, {} telemetry frames accepted ({} bad, {} lost, {} out of range, {} \
         refused as repeated or old), {} frames sent, {} stale spells, peak |δ| {:.2} mm; loop \
         period p50 {:.3} / p99 {:.3} / max {:.3} ms",
        report.cycles,
        report.telemetry_accepted,
        report.rx.bad_frames,
        report.rx.lost,
        report.telemetry_out_of_range,
        report.rx.stale,
        report.frames_sent,
        report.stale_events,
        report.peak_body_offset_m * 1e3,
        report.loop_period.p50_ms,
        report.loop_period.p99_ms,
        report.loop_period.max_ms
    );
    for w in report.board_warnings() {
        eprintln!("hil: WARNING: {w}");
    }
    // A board that refused commands did not run the controller's loop: the run failed,
    // even if it went to its end (reported after any error of the outcome's own).
    let refused = report.board_refused_commands().then(|| {
        anyhow::anyhow!(
            "the board refused {} of the host's commands (see the warning above): the run is \
             not the controller's",
            report
                .board_faults
                .command_out_of_range
                .max(report.command_rejected_frames)
        )
    });
    let outcome = outcome_result(&report.outcome, &args, transport.describe());
    match (outcome, refused) {
        (Err(e), _) => Err(e),
        (Ok(()), Some(e)) => Err(e),
        (Ok(()), None) => Ok(()),
    }
}

/// What the loop's outcome means for the command: said on stderr, or the error.
fn outcome_result(outcome: &Outcome, args: &Args, transport: String) -> anyhow::Result<()> {
    match outcome {
        Outcome::Completed => Ok(()),
        Outcome::BoardFinished { board_time_s } => {
            eprintln!("hil: board finished its run at t = {board_time_s:.2} s (board clock)");
            Ok(())
        }
        Outcome::Interrupted => {
            eprintln!("hil: stopped by Ctrl-C; the board was told to safe-stop");
            Ok(())
        }
        Outcome::VersionRefused { board_version } => bail!(
            "the board speaks protocol version {board_version}, this host speaks version {}: \
             refusing to run (update the board's firmware or use a matching antisway)",
            antisway_link::PROTOCOL_VERSION
        ),
        Outcome::NoAnswer => bail!(
            "no hello from the board within {} ms on {}: check {} and that the board is running",
            args.hello_timeout_ms,
            transport,
            if args.udp.is_some() {
                "--udp"
            } else {
                "--port, the baud rate"
            }
        ),
        Outcome::PeerIsHost => bail!("{} ({transport})", antisway_link::PEER_IS_HOST),
        Outcome::LinkLost { silent_ms, refused } if refused.any() => bail!(
            "no usable telemetry for {silent_ms:.0} ms (--link-lost-ms {}): the board kept \
             sending but its frames were refused ({}): safe-stop sent",
            args.link_lost_ms,
            refused.describe()
        ),
        Outcome::LinkLost { silent_ms, .. } => bail!(
            "the board went silent for {silent_ms:.0} ms (--link-lost-ms {}): safe-stop sent",
            args.link_lost_ms
        ),
        Outcome::SafetyStop { reason } => bail!("safety monitor: {reason}: safe-stop sent"),
        Outcome::BoardSafeStopped { watchdog } => bail!(
            "the board is in safe-stop{}: restart the run",
            if *watchdog {
                " (its watchdog fired: commands arrived too late)"
            } else {
                ""
            }
        ),
    }
}

/// What both ends of the link do before their loop starts: real-time scheduling if asked,
/// a Ctrl-C flag the loop polls (so it can command safe-stop first), and the per-cycle log.
pub(super) fn start_loop(
    realtime: Option<i32>,
    log: Option<&Path>,
) -> anyhow::Result<(Arc<AtomicBool>, Option<std::io::BufWriter<std::fs::File>>)> {
    if let Some(p) = realtime {
        antisway_link::realtime::set_realtime_priority(p)
            .with_context(|| format!("--realtime {p}: could not switch to real-time scheduling"))?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let s2 = stop.clone();
    ctrlc::set_handler(move || s2.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C handler")?;
    let log = match log {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p)
                .with_context(|| format!("--log {}: cannot create the file", p.display()))?,
        )),
        None => None,
    };
    Ok((stop, log))
}
