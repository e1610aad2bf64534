//! `antisway board-sim`: an emulated control board with the simulated robot behind it.
//!
//! It runs the obstacle-crossing plant of a scenario in real time, one plant control
//! period per board tick, applies the host's forearm-speed commands through the
//! simulator's servo model, streams telemetry (β through the scenario's angle-sensor
//! model, θ1, θ5), and safe-stops by itself when commands stop. Faults can be injected.

use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use antisway_link::board::{self, BoardConfig, FaultConfig, Plant, Sensors};
use antisway_link::transport::{SerialTransport, Transport, UdpTransport};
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
    /// UDP address to listen on (port 0: any free port; the address is printed).
    #[arg(long, conflicts_with_all = ["port", "pty"])]
    pub udp: Option<SocketAddr>,
    /// Serial baud rate (ignored by pseudo-terminals).
    #[arg(long, allow_negative_numbers = true, default_value_t = 115_200)]
    pub baud: u32,
    /// Board tick rate (Hz) = the plant's control rate; match the host's --rate.
    #[arg(long, allow_negative_numbers = true, default_value_t = 100.0)]
    pub rate: f64,
    /// Send telemetry every N ticks.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub telemetry_every: u32,
    /// Watchdog: no valid command for this long (ms) → safe-stop.
    #[arg(long, allow_negative_numbers = true, default_value_t = 100.0)]
    pub watchdog_ms: f64,
    /// Fraction of a tick to wait for the command answering this tick's telemetry.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.8)]
    pub answer_budget: f64,
    /// Run this long (s of plant time) instead of the scenario's duration.
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Give up when no host has said hello within this time (s).
    #[arg(long, allow_negative_numbers = true)]
    pub wait_for_host: Option<f64>,
    /// Fault: drop this percentage of the frames sent.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub drop_pct: f64,
    /// Fault: flip one random bit in this percentage of the frames sent.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub corrupt_pct: f64,
    /// Fault: flip one random bit in this percentage of what the board receives.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub corrupt_rx_pct: f64,
    /// Fault: delay every frame sent by this much (ms).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub delay_ms: f64,
    /// Fault: at this plant time (s) go silent for --pause-ms.
    #[arg(long, allow_negative_numbers = true, requires = "pause_ms")]
    pub pause_at: Option<f64>,
    /// Fault: length of that silence (ms); needs --pause-at.
    #[arg(long, allow_negative_numbers = true, requires = "pause_at")]
    pub pause_ms: Option<f64>,
    /// Fault: from this plant time (s) on, send nothing at all.
    #[arg(long, allow_negative_numbers = true)]
    pub stop_answering_at: Option<f64>,
    /// Fault: speak this protocol version instead of the real one.
    #[arg(long, allow_negative_numbers = true)]
    pub protocol_version: Option<u8>,
    /// Seed of the fault generator.
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub seed: u64,
    /// Run the loop under SCHED_FIFO at this priority (1–99; needs root or CAP_SYS_NICE).
    #[arg(long, allow_negative_numbers = true)]
    pub realtime: Option<i32>,
    /// Per-tick CSV log (flushed every line).
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write the run's counts and timings as JSON here at the end.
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
    if !(rate.is_finite() && rate > 0.0 && rate <= 10_000.0) {
        bail!("--rate {rate}: the board tick rate must be within (0, 10000] Hz");
    }
    if s.integration.control_rate != rate {
        // One plant step per board tick: the board's rate is the plant's control rate.
        eprintln!(
            "board-sim: the scenario's integration.control_rate {} Hz is replaced by --rate {rate} Hz",
            s.integration.control_rate
        );
    }
    s.integration.control_rate = rate;
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            bail!("--duration {d}: must be a positive number of seconds");
        }
        s.duration = d;
    }
    let model = super::simulate::build_model(&s, base.as_deref(), None)?;
    let data = model.make_data();
    Ok(SimPlant { model, data })
}

use super::hil::{ms_within, start_loop};

/// A plant time (s) given on the command line: finite and ≥ 0.
fn plant_time(v: Option<f64>, name: &str) -> anyhow::Result<Option<f64>> {
    match v {
        Some(t) if !(t.is_finite() && t >= 0.0) => {
            bail!("--{name} {t}: must be a plant time ≥ 0 s")
        }
        _ => Ok(v),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    for (name, v) in [
        ("drop-pct", args.drop_pct),
        ("corrupt-pct", args.corrupt_pct),
        ("corrupt-rx-pct", args.corrupt_rx_pct),
    ] {
        if !(0.0..=100.0).contains(&v) {
            bail!("--{name} {v}: a percentage must be within 0–100");
        }
    }
    super::hil::check_baud(args.baud)?;
    if args.telemetry_every == 0 {
        bail!("--telemetry-every 0: telemetry must go out every 1 or more ticks");
    }
    if !(0.0..=0.95).contains(&args.answer_budget) {
        bail!(
            "--answer-budget {}: must be within 0–0.95 (a fraction of one tick)",
            args.answer_budget
        );
    }
    // The host answers each telemetry frame, so a watchdog shorter than the telemetry
    // period would trip between two timely commands (0 trips on the very first tick).
    let telemetry_period_ms = 1e3 * args.telemetry_every as f64 / args.rate;
    if args.rate.is_finite() && args.rate > 0.0 && args.watchdog_ms <= telemetry_period_ms {
        bail!(
            "--watchdog-ms {}: must be longer than one telemetry period ({telemetry_period_ms:.1} ms \
             = --telemetry-every {} at --rate {} Hz), at most {} ms",
            args.watchdog_ms,
            args.telemetry_every,
            args.rate,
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
            Some(w) => bail!("--wait-for-host {w}: must be within (0, 86400] seconds"),
            None => None,
        },
        answer_budget: args.answer_budget,
        faults,
    };
    config
        .validate()
        .map_err(|e| anyhow::anyhow!("board-sim: {e}"))?;

    // Keep the pty's slave end open for as long as we run (see SerialTransport::pty_pair).
    let mut _slave = None;
    let mut transport: Box<dyn Transport> = if let Some(p) = &args.port {
        Box::new(SerialTransport::open(p, args.baud)?)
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
    if let Some(p) = &args.summary {
        std::fs::write(p, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("writing {}", p.display()))?;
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
