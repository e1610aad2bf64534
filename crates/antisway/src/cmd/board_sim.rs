//! `antisway board-sim`: an emulated control board with the simulated robot behind it.
//!
//! It runs the obstacle-crossing plant of a scenario in real time, one plant control
//! period per board tick, applies the host's forearm-speed commands through the
//! simulator's servo model, streams telemetry (β through the scenario's angle-sensor
//! model, θ1, θ5), and safe-stops by itself when commands stop. Faults can be injected.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::num;
use antisway_link::board::{self, BoardConfig, FaultConfig, Plant, Sensors};
use antisway_link::transport::{SerialTransport, Transport, UdpTransport};
use antisway_sim::scenario::MAX_PERIODS;
use antisway_sim::{Data, Model};
use anyhow::{bail, Context};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario TOML file or built-in name (as `antisway simulate`); default paper-calm.
    #[arg(long)]
    pub scenario: Option<String>,
    /// Wind side replacing the scenario's (none, tail, head).
    #[arg(long)]
    pub wind: Option<String>,
    /// Set any key of the scenario to a TOML value before it is read (repeat the option for
    /// several), e.g. --set sensor.latency=0.002 (as `antisway simulate --set`).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Serial device to talk on (e.g. one end of a socat pty pair).
    #[arg(long, conflicts_with_all = ["pty", "udp"])]
    pub port: Option<String>,
    /// Create a pseudo-terminal and talk on its master end; the slave's path (the
    /// "device" a host opens with `antisway hil --port`) is printed on the first line.
    #[arg(long, conflicts_with_all = ["port", "udp"])]
    pub pty: bool,
    /// UDP address to listen on, IP:PORT (port 0: any free port; the address is printed).
    #[arg(long, value_name = "IP:PORT", value_parser = super::link_args::udp_address, conflicts_with_all = ["port", "pty"])]
    pub udp: Option<SocketAddr>,
    /// Serial baud rate of --port (default 115200); a pseudo-terminal or UDP has none.
    #[arg(long, value_parser = super::count::<u32>(0, u32::MAX as u64))]
    pub baud: Option<u32>,
    /// Board tick rate (Hz, 1–10000) = the plant's control rate; match the host's --rate.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Send telemetry every N ticks.
    #[arg(long, default_value_t = 1, value_parser = super::count::<u32>(1, u32::MAX as u64))]
    pub telemetry_every: u32,
    /// Watchdog: no valid command for this long (ms) → safe-stop.
    #[arg(long, default_value_t = 100.0)]
    pub watchdog_ms: f64,
    /// Fraction of a tick to wait for the command answering this tick's telemetry.
    #[arg(long, default_value_t = 0.8)]
    pub answer_budget: f64,
    /// Run this long (s of plant time) instead of the scenario's duration.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Give up when no host has said hello within this time (s).
    #[arg(long)]
    pub wait_for_host: Option<f64>,
    /// Fault: drop this percentage of the frames sent.
    #[arg(long, default_value_t = 0.0)]
    pub drop_pct: f64,
    /// Fault: flip one random bit in this percentage of the frames sent.
    #[arg(long, default_value_t = 0.0)]
    pub corrupt_pct: f64,
    /// Fault: flip one random bit in this percentage of what the board receives.
    #[arg(long, default_value_t = 0.0)]
    pub corrupt_rx_pct: f64,
    /// Fault: delay every frame sent by this much (ms).
    #[arg(long, default_value_t = 0.0)]
    pub delay_ms: f64,
    /// Fault: at this plant time (s) go silent for --pause-ms.
    #[arg(long, requires = "pause_ms")]
    pub pause_at: Option<f64>,
    /// Fault: length of that silence (ms); needs --pause-at.
    #[arg(long, requires = "pause_at")]
    pub pause_ms: Option<f64>,
    /// Fault: from this plant time (s) on, send nothing at all.
    #[arg(long)]
    pub stop_answering_at: Option<f64>,
    /// Fault: speak this protocol version instead of the real one.
    #[arg(long, value_parser = super::count::<u8>(0, u8::MAX as u64))]
    pub protocol_version: Option<u8>,
    /// Seed of the fault generator.
    #[arg(long, default_value_t = 1, value_parser = super::count::<u64>(0, u64::MAX))]
    pub seed: u64,
    /// Run the loop under SCHED_FIFO at this priority (1–99; needs root or CAP_SYS_NICE).
    #[arg(long)]
    pub realtime: Option<i32>,
    /// Per-tick CSV log (flushed every line).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write the run's counts and timings as JSON here at the end (the file is made before
    /// the run, and removed again if the run fails).
    #[arg(long)]
    pub summary: Option<PathBuf>,
}

/// The simulator's plant as the board's robot.
pub struct SimPlant {
    pub model: Model,
    pub data: Data,
}

impl Plant for SimPlant {
    fn time(&self) -> f64 {
        self.data.time
    }
    fn advance(&mut self, _dt: f64, forearm_speed: f64) {
        // The board ticks at the model's control rate, so one tick is one model step.
        self.model.step(&mut self.data, forearm_speed);
    }
    fn sensors(&mut self) -> Sensors {
        // β through the scenario's sensor model (noise, bias, quantisation, latency):
        // `measure` gives the upper computer's δ = l8·sin β, so β = asin(δ / l8).
        let m = self.model.measure(&mut self.data);
        let l8 = self.model.robot.box_distance(m.forearm_pitch);
        let o = self.model.observe(&self.data);
        let s = &self.model.servo;
        Sensors {
            swing_angle: (m.body_offset / l8).clamp(-1.0, 1.0).asin(),
            forearm_pitch: o.forearm_pitch,
            rear_pitch: o.rear_pitch,
            at_angle_limit: o.forearm_pitch <= s.min_angle || o.forearm_pitch >= s.max_angle,
        }
    }
    fn body_offset(&self) -> f64 {
        self.model.observe(&self.data).body_offset
    }
    fn finished(&self) -> bool {
        self.data.periods_done >= self.model.periods
    }
}

/// Builds the plant of a scenario for a board ticking at `rate` Hz.
pub fn sim_plant(
    scenario: Option<&str>,
    sets: &[String],
    wind: Option<&str>,
    rate: f64,
    duration: Option<f64>,
) -> anyhow::Result<SimPlant> {
    let (mut s, base) = super::simulate::load_scenario_with(scenario, sets)?;
    super::simulate::note_rear_phase_only(&s, "board-sim");
    super::simulate::apply_wind_override(&mut s, wind)?;
    check_rate(rate)?;
    if s.integration.control_rate != rate {
        // One plant step per board tick: the board's rate is the plant's control rate.
        eprintln!(
            "board-sim: the scenario's integration.control_rate {} Hz is replaced by --rate {} Hz",
            num(s.integration.control_rate),
            num(rate)
        );
    }
    s.integration.control_rate = rate;
    match duration {
        Some(d) => {
            check_duration(d, rate)?;
            s.duration = d;
        }
        // The scenario's own duration at the board's rate (the scenario's check would name
        // its key and integration.control_rate, which --rate replaced).
        None if s.duration.is_finite() && s.duration > 0.0 => {
            check_ticks(s.duration, rate).map_err(|(why, ticks)| {
                anyhow::anyhow!(
                    "the scenario's duration {} s {why}; give --duration {} (a whole number of \
                     ticks) or another --rate",
                    num(s.duration),
                    num(ticks / rate)
                )
            })?;
        }
        None => {}
    }
    let model = super::simulate::build_model(&s, base.as_deref(), None)?;
    let data = model.make_data();
    Ok(SimPlant { model, data })
}

use super::hil::{ms_within, start_loop};

/// The board's tick rate: what a host can follow (`hil --rate` takes 1–1000 Hz) up to
/// what the board loop allows (10 kHz).
fn check_rate(rate: f64) -> anyhow::Result<()> {
    if !(rate.is_finite() && (1.0..=10_000.0).contains(&rate)) {
        bail!(
            "--rate {}: the board tick rate must be within 1–10000 Hz (= the plant's control \
             rate; match the host's `antisway hil --rate`, 1–1000 Hz)",
            num(rate)
        );
    }
    Ok(())
}

/// Whether a run of `d` s is a whole number (≥ 1) of ticks at `rate`, as the scenario's
/// check judges it; `Err((why, nearest whole number of ticks ≥ 1))` if not.
fn check_ticks(d: f64, rate: f64) -> Result<(), (String, f64)> {
    let period = 1.0 / rate;
    let periods_f = d / period;
    let periods = periods_f.round();
    let tick = format!("{} s at --rate {} Hz", num(period), num(rate));
    if periods_f < 1.0 - 1e-6 {
        return Err((
            format!("is shorter than one control period (one board tick: {tick})"),
            1.0,
        ));
    }
    if periods > MAX_PERIODS {
        return Err((
            format!(
                "is {periods:.3e} control periods (board ticks of {tick}), more than the \
                 {MAX_PERIODS:.0e} allowed"
            ),
            MAX_PERIODS,
        ));
    }
    if (periods_f - periods).abs() > 1e-6 * periods.max(1.0) {
        return Err((
            format!("is not a whole number of control periods (board ticks of {tick})"),
            periods.max(1.0),
        ));
    }
    Ok(())
}

/// `--duration`: positive, and a whole number (≥ 1) of board ticks.
fn check_duration(d: f64, rate: f64) -> anyhow::Result<()> {
    if !(d.is_finite() && d > 0.0) {
        bail!(
            "--duration {}: must be a positive number of seconds",
            num(d)
        );
    }
    check_ticks(d, rate).map_err(|(why, ticks)| {
        anyhow::anyhow!(
            "--duration {} s {why}; use e.g. --duration {}",
            num(d),
            num(ticks / rate)
        )
    })
}

/// A plant time (s) given on the command line: finite and ≥ 0.
fn plant_time(v: Option<f64>, name: &str) -> anyhow::Result<Option<f64>> {
    match v {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            bail!("--{name} {}: must be a plant time ≥ 0 s", num(t))
        }
        _ => Ok(v),
    }
}

/// Refuses fault times that cannot fire in a run of `model`: the board offers frames
/// only at its ticks, t_k = start + k·T for k = 0…periods (the last carries the
/// "finished" telemetry), so a fault after the run's end, or a pause between two ticks,
/// would silently do nothing.
fn check_fault_times(
    model: &Model,
    rate: f64,
    duration_given: bool,
    faults: &FaultConfig,
) -> anyhow::Result<()> {
    let (start, period) = (model.start_time, model.control_period);
    let end = start + model.periods as f64 * period;
    // (Shown as periods / rate: 41.05, not the 41.050000000000004 of periods · T.)
    let shown_end = num(start + model.periods as f64 / rate);
    let run = if duration_given {
        "--duration"
    } else {
        "the scenario's duration; --duration sets another"
    };
    for (name, t, what) in [
        ("pause-at", faults.pause_at, "the pause"),
        (
            "stop-answering-at",
            faults.stop_answering_at,
            "the board's silence",
        ),
    ] {
        match t {
            Some(t) if t > end => bail!(
                "--{name} {}: the run ends at {} s of plant time ({run}), so {what} would never \
                 come; give a time within 0–{} s",
                num(t),
                shown_end,
                shown_end
            ),
            _ => {}
        }
    }
    if let Some(t) = faults.pause_at {
        // The first tick at or after t, judged as the board judges it (plant_time >= t).
        let mut k = ((t - start) / period).ceil().max(0.0);
        while k > 0.0 && start + (k - 1.0) * period >= t {
            k -= 1.0;
        }
        while start + k * period < t {
            k += 1.0;
        }
        if start + k * period >= t + faults.pause_for.as_secs_f64() {
            bail!(
                "--pause-at {} --pause-ms {}: the board sends only at its ticks (every {} s at \
                 --rate {} Hz) and none falls within that pause, so it would silence nothing; \
                 start it at a tick (e.g. --pause-at {}) or make --pause-ms reach past that tick",
                num(t),
                num(faults.pause_for.as_secs_f64() * 1e3),
                num(1.0 / rate),
                num(rate),
                num(start + k / rate)
            );
        }
    }
    Ok(())
}

/// The `--summary` file, made before the run so that a path that cannot be written is
/// said at once rather than after the whole crossing. The summary is written at the end;
/// if the run fails first, a file this run created is removed again, and one that
/// existed is left as it was (it is only truncated when the summary is written).
struct SummaryFile {
    path: PathBuf,
    file: Option<File>,
    created: bool,
}

impl SummaryFile {
    fn open(path: &Path) -> anyhow::Result<Self> {
        let cannot = || format!("--summary {}: cannot write the file", path.display());
        let (file, created) = match OpenOptions::new().write(true).create_new(true).open(path) {
            Ok(f) => (f, true),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => (
                OpenOptions::new()
                    .write(true)
                    .open(path)
                    .with_context(cannot)?,
                false,
            ),
            Err(e) => return Err(anyhow::Error::from(e).context(cannot())),
        };
        Ok(SummaryFile {
            path: path.to_path_buf(),
            file: Some(file),
            created,
        })
    }

    fn write(&mut self, text: &str) -> anyhow::Result<()> {
        let f = self.file.as_mut().expect("written once");
        f.set_len(0)
            .and_then(|_| f.write_all(text.as_bytes()))
            .and_then(|_| f.flush())
            .with_context(|| format!("writing {}", self.path.display()))?;
        self.file = None;
        Ok(())
    }
}

impl Drop for SummaryFile {
    fn drop(&mut self) {
        if self.file.take().is_some() && self.created {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    for (name, v) in [
        ("drop-pct", args.drop_pct),
        ("corrupt-pct", args.corrupt_pct),
        ("corrupt-rx-pct", args.corrupt_rx_pct),
    ] {
        if !(0.0..=100.0).contains(&v) {
            bail!("--{name} {}: a percentage must be within 0–100", num(v));
        }
    }
    if let Some(b) = args.baud {
        super::hil::check_baud(b)?;
        // The baud rate is a serial line's: it would be ignored without a word.
        if args.udp.is_some() {
            bail!("--baud {b} with --udp: UDP has no baud rate; drop --baud (it is for --port)");
        }
        if args.pty {
            bail!(
                "--baud {b} with --pty: a pseudo-terminal has no baud rate; drop --baud (it is \
                 for --port)"
            );
        }
    }
    let baud = args.baud.unwrap_or(115_200);
    check_rate(args.rate)?;
    // The watchdog (at most MAX_WATCHDOG_S) must outlast one telemetry period.
    let telemetry_period = args.telemetry_every as f64 / args.rate;
    if telemetry_period >= board::MAX_WATCHDOG_S {
        bail!(
            "--telemetry-every {}: one frame every {} s at --rate {} Hz, but the board's watchdog \
             (--watchdog-ms, at most {} ms) must outlast one telemetry period: at most {} ticks",
            args.telemetry_every,
            num(telemetry_period),
            num(args.rate),
            board::MAX_WATCHDOG_S * 1e3,
            (board::MAX_WATCHDOG_S * args.rate).ceil() - 1.0
        );
    }
    if !(0.0..=0.95).contains(&args.answer_budget) {
        bail!(
            "--answer-budget {}: must be within 0–0.95 (a fraction of one tick)",
            num(args.answer_budget)
        );
    }
    // The host answers each telemetry frame, so a watchdog shorter than the telemetry
    // period would trip between two timely commands (0 trips on the very first tick).
    let telemetry_period_ms = 1e3 * telemetry_period;
    if args.watchdog_ms <= telemetry_period_ms {
        bail!(
            "--watchdog-ms {}: must be longer than one telemetry period ({telemetry_period_ms:.1} ms \
             = --telemetry-every {} at --rate {} Hz), at most {} ms",
            num(args.watchdog_ms),
            args.telemetry_every,
            num(args.rate),
            board::MAX_WATCHDOG_S * 1e3
        );
    }
    let watchdog = ms_within(
        args.watchdog_ms,
        "watchdog-ms",
        0.0,
        false,
        board::MAX_WATCHDOG_S * 1e3,
    )?;
    let pause_for = match args.pause_ms {
        Some(p) => ms_within(p, "pause-ms", 0.0, false, 600_000.0)?,
        None => Duration::ZERO,
    };
    let mut plant = sim_plant(
        args.scenario.as_deref(),
        &args.set,
        args.wind.as_deref(),
        args.rate,
        args.duration,
    )?;
    let faults = FaultConfig {
        drop_pct: args.drop_pct,
        corrupt_pct: args.corrupt_pct,
        corrupt_rx_pct: args.corrupt_rx_pct,
        delay: ms_within(args.delay_ms, "delay-ms", 0.0, true, 10_000.0)?,
        pause_at: plant_time(args.pause_at, "pause-at")?,
        pause_for,
        stop_answering_at: plant_time(args.stop_answering_at, "stop-answering-at")?,
        protocol_version: args
            .protocol_version
            .unwrap_or(antisway_link::PROTOCOL_VERSION),
        seed: args.seed,
    };
    check_fault_times(&plant.model, args.rate, args.duration.is_some(), &faults)?;
    let config = BoardConfig {
        tick_rate_hz: args.rate,
        telemetry_every: args.telemetry_every,
        watchdog,
        max_forearm_speed: plant.model.servo.max_speed,
        duration: None,
        wait_for_host: match args.wait_for_host {
            Some(w) if w.is_finite() && w > 0.0 && w <= 86_400.0 => {
                Some(Duration::from_secs_f64(w))
            }
            Some(w) => bail!(
                "--wait-for-host {}: must be within (0, 86400] seconds",
                num(w)
            ),
            None => None,
        },
        answer_budget: args.answer_budget,
        faults,
    };
    config
        .validate()
        .map_err(|e| anyhow::anyhow!("board-sim: {e}"))?;
    let mut summary = args.summary.as_deref().map(SummaryFile::open).transpose()?;

    // Keep the pty's slave end open for as long as we run (see SerialTransport::pty_pair).
    let mut _slave = None;
    let mut transport: Box<dyn Transport> = if let Some(p) = &args.port {
        Box::new(super::link_args::open_serial(
            p,
            baud,
            "or let board-sim make one with --pty",
        )?)
    } else if args.pty {
        let (master, slave, path) = SerialTransport::pty_pair()?;
        _slave = Some(slave);
        println!("board-sim: serial port {path}");
        Box::new(master)
    } else if let Some(a) = args.udp {
        let t = UdpTransport::bind(a)?;
        println!("board-sim: udp {}", t.local_addr()?);
        Box::new(t)
    } else {
        bail!("board-sim: say where to listen: --pty, --port PATH or --udp ADDR");
    };
    std::io::stdout().flush()?;

    let (stop, mut log) = start_loop(args.realtime, args.log.as_deref())?;
    eprintln!(
        "board-sim: {} at {} Hz, watchdog {} ms, plant for {:.2} s; waiting for a host",
        transport.describe(),
        args.rate,
        args.watchdog_ms,
        plant.model.duration()
    );
    let report = board::run(
        transport.as_mut(),
        &mut plant,
        &config,
        log.as_mut().map(|l| l as &mut dyn Write),
        &stop,
    )?;
    if let Some(f) = summary.as_mut() {
        f.write(&serde_json::to_string_pretty(&report)?)?;
    }
    if report.role_refusals > 0 {
        eprintln!(
            "board-sim: WARNING: refused {} hello(s) from another board (role Board, not Host): \
             a board talks to a host; not answered",
            report.role_refusals
        );
    }
    for t in &report.watchdog_trips {
        eprintln!(
            "board-sim: watchdog: no valid command for {:.1} ms at t = {:.3} s → safe-stop",
            t.command_age_ms, t.board_time_s
        );
    }
    eprintln!(
        "board-sim: {} ticks ({:.2} s), sent {} frames (dropped {}, corrupted {}, silenced {}), \
         accepted {} commands (refused {}, bad frames {}), late answers {}, final mode {}{}",
        report.ticks,
        report.board_time_s,
        report.frames_sent,
        report.dropped,
        report.corrupted,
        report.silenced,
        report.commands_accepted,
        report.commands_rejected,
        report.rx.bad_frames,
        report.late_answers,
        report.final_mode.map_or("none", |m| m.label()),
        if report.finished {
            "; run finished, host told"
        } else {
            ""
        }
    );
    Ok(())
}
