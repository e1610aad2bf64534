//! `antisway pil`: processor in the loop — the controller runs on the control board (a real
//! one, or firmware/board-m4's on QEMU) and the simulator runs the robot here, in lockstep
//! over the serial link (antisway_link::pil). The outputs are `simulate`'s; with
//! `--controller` naming what the board runs, the same crossing is also simulated with that
//! controller here and the two are compared.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use antisway_control::{ControllerConfig, ControllerKind};
use antisway_link::pil::BoardController;
use anyhow::{bail, Context};

use super::simulate::{
    build_model, controller_config, load_given_scenario, note_rear_phase_only, plot_run, simulate,
    write_run,
};

#[derive(clap::Args)]
pub struct Args {
    /// Scenario TOML file or built-in scenario name (default paper-calm); its rear-arm
    /// crossing is run.
    pub scenario: Option<String>,
    /// Serial device of the board (a USB/RS-232 adapter, or the pseudo-terminal QEMU's
    /// `-serial pty` printed).
    #[arg(long, required_unless_present_any = ["board_args", "qemu"], conflicts_with = "qemu")]
    pub port: Option<String>,
    /// Run the board on QEMU instead: the firmware `--firmware` names, on the emulated
    /// Cortex-M4F, with the controller `--controller` names (any controller file, shipped
    /// file or kind; default: the scenario's own), this scenario's robot, period and joint
    /// limits — handed to the firmware as files it reads through semihosting.
    #[arg(long)]
    pub qemu: bool,
    /// The firmware `--qemu` runs: firmware/board-m4's `pil` (the default: where `cargo build
    /// --release --bin pil` in firmware/board-m4 puts it), or the C one
    /// (`firmware/c-m4/run.sh --build firmware/c-m4/pil.c` prints its path).
    /// (No clap default, so that `requires = "qemu"` holds: clap's `requires` does not see a
    /// defaulted value, and --firmware without --qemu ran on without a word.)
    #[arg(long, value_name = "ELF", requires = "qemu")]
    pub firmware: Option<PathBuf>,
    /// Serial baud rate (positive).
    #[arg(long, default_value_t = 115_200, value_parser = super::count::<u32>(0, u32::MAX as u64))]
    pub baud: u32,
    /// What the board runs (a controller file, a shipped one or a kind), to simulate the
    /// same crossing with it here and compare; also recorded in summary.json. With `--qemu`
    /// it is what the emulated board is given to run (default: the scenario's controller).
    #[arg(long, value_name = "FILE|NAME")]
    pub controller: Option<String>,
    /// How long to wait for each of the board's answers (ms).
    #[arg(long, default_value_t = 2000, value_parser = super::count::<u64>(0, u64::MAX))]
    pub timeout_ms: u64,
    /// Send a frame again when its answer has not come for this long (ms): a frame lost or
    /// damaged on the line costs a retry, not the run (the board answers a repeated input
    /// from its last answer, without stepping again).
    #[arg(long, default_value_t = 100, value_parser = super::count::<u64>(0, u64::MAX))]
    pub retry_ms: u64,
    /// Set any key of the scenario to a TOML value before it is read (as `simulate --set`).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print the board's configuration for this scenario — sample period (s), speed limit
    /// (rad/s), angle limits (rad) — as firmware/board-m4's `pil` takes it, and exit.
    #[arg(long)]
    pub board_args: bool,
    /// Output directory.
    #[arg(long, default_value = "out/pil")]
    pub out: PathBuf,
}

/// Where `cargo build --release --bin pil` in firmware/board-m4 puts the firmware.
const DEFAULT_ELF: &str = "firmware/board-m4/target/thumbv7em-none-eabihf/release/pil";

/// What a `pil` firmware prints once its controller is built and it listens on its UART
/// (firmware/board-m4's `pil` and firmware/c-m4/pil.c both do).
const READY_LINE: &str = "waiting for the host";

/// How long `--qemu` waits for the firmware's [`READY_LINE`] before it says so and tries the
/// serial port anyway: building a tabulated controller takes the emulated board 1–2 s of its
/// time, more of a loaded host's, and the host's hello timeout (`--timeout-ms`) is for the
/// link, not for the board's start-up.
const READY_WAIT: Duration = Duration::from_secs(120);

/// The emulated board: QEMU running the firmware, its serial port, and a thread that shows
/// what the board prints.
struct Qemu {
    /// Shared with the Ctrl-C handler, which stops it ([`clean_up_on_interrupt`]).
    child: Arc<Mutex<Child>>,
    port: String,
    echo: Option<std::thread::JoinHandle<()>>,
    /// Told once when the firmware prints [`READY_LINE`]; closed when QEMU's output ends.
    ready: std::sync::mpsc::Receiver<()>,
}

impl Qemu {
    /// Starts `elf` with the firmware's arguments and waits for QEMU to name the pty.
    fn start(elf: &Path, words: &[String]) -> anyhow::Result<Qemu> {
        if !elf.exists() {
            bail!(
                "--firmware {}: no firmware there; build it: cd firmware/board-m4 && cargo build --release --bin pil",
                elf.display()
            );
        }
        let mut semihosting = String::from("enable=on,target=native,arg=pil");
        for w in words {
            semihosting.push_str(&format!(",arg={w}"));
        }
        let mut child = Command::new("qemu-system-arm")
            .args(["-cpu", "cortex-m4", "-machine", "mps2-an386", "-nographic"])
            .args(["-monitor", "none", "-serial", "pty", "-semihosting-config"])
            .arg(&semihosting)
            .arg("-kernel")
            .arg(elf)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .spawn()
            .context(
                "--qemu: starting qemu-system-arm (Debian: apt-get install qemu-system-arm)",
            )?;
        let mut lines = BufReader::new(child.stdout.take().expect("piped")).lines();
        let port = lines.by_ref().map_while(Result::ok).find_map(|l| {
            l.split_whitespace()
                .find(|w| w.starts_with("/dev/pts/"))
                .map(str::to_string)
        });
        let Some(port) = port else {
            let _ = child.kill();
            let _ = child.wait();
            bail!("--qemu: QEMU ended without opening the board's serial port");
        };
        let (said_ready, ready) = std::sync::mpsc::channel();
        let echo = std::thread::spawn(move || {
            for l in lines.map_while(Result::ok) {
                eprintln!("board: {l}");
                if l.contains(READY_LINE) {
                    let _ = said_ready.send(());
                }
            }
        });
        let child = Arc::new(Mutex::new(child));
        if let Ok(mut left) = LEFT_ON_INTERRUPT.lock() {
            left.qemu = Some(child.clone());
        }
        Ok(Qemu {
            child,
            port,
            echo: Some(echo),
            ready,
        })
    }

    /// Waits until the firmware says it listens ([`READY_LINE`]), so that the host's hello
    /// does not time out while the board still builds its controller. A firmware that ends
    /// first is an error (what it printed is above); one that never says it is noted, and the
    /// serial port tried anyway.
    fn wait_until_ready(&self) -> anyhow::Result<()> {
        use std::sync::mpsc::RecvTimeoutError;
        match self.ready.recv_timeout(READY_WAIT) {
            Ok(()) => Ok(()),
            Err(RecvTimeoutError::Disconnected) => {
                let status = lock(&self.child).wait()?;
                bail!("--qemu: the board's firmware ended ({status}) before it listened for the host (its output is above)")
            }
            Err(RecvTimeoutError::Timeout) => {
                eprintln!(
                    "note: --qemu: the firmware has not printed \"{READY_LINE}\" in {} s; trying its serial port anyway",
                    READY_WAIT.as_secs()
                );
                Ok(())
            }
        }
    }

    /// Waits for the firmware to end (it does on the host's safe-stop), at most 10 s.
    fn finish(mut self) -> anyhow::Result<()> {
        for _ in 0..1000 {
            let ended = lock(&self.child).try_wait()?;
            if let Some(status) = ended {
                if let Some(e) = self.echo.take() {
                    let _ = e.join();
                }
                if !status.success() {
                    bail!("--qemu: the board's firmware ended with {status}");
                }
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        bail!("--qemu: the board did not end after the safe-stop")
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        // On any early return the emulator must not outlive the command.
        stop(&mut lock(&self.child));
    }
}

/// The child, even if a thread panicked while holding it (it is only ever stopped then).
fn lock(child: &Mutex<Child>) -> std::sync::MutexGuard<'_, Child> {
    child.lock().unwrap_or_else(|e| e.into_inner())
}

/// Stops the emulator if it is still running.
fn stop(child: &mut Child) {
    if let Ok(None) = child.try_wait() {
        let _ = child.kill();
        let _ = child.wait();
    }
}

/// What a Ctrl-C must not leave behind: the emulator and the board's temporary files (the
/// signal used to end the command with both still there).
#[derive(Default)]
struct LeftOnInterrupt {
    dir: Option<PathBuf>,
    qemu: Option<Arc<Mutex<Child>>>,
}

/// Set by the Ctrl-C handler before it stops the emulator. Stopping it breaks the serial
/// exchange, and the main thread, seeing that error, must leave the ending to the handler
/// (it used to race it and end with status 1 and a serial error instead of 130).
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

static LEFT_ON_INTERRUPT: Mutex<LeftOnInterrupt> = Mutex::new(LeftOnInterrupt {
    dir: None,
    qemu: None,
});

/// On Ctrl-C (SIGINT): stops the emulator, removes the board's files and ends the command
/// with status 130, as a shell reports an interrupted command.
fn clean_up_on_interrupt() -> anyhow::Result<()> {
    ctrlc::set_handler(|| {
        INTERRUPTED.store(true, Ordering::SeqCst);
        let left =
            std::mem::take(&mut *LEFT_ON_INTERRUPT.lock().unwrap_or_else(|e| e.into_inner()));
        if let Some(q) = &left.qemu {
            stop(&mut lock(q));
        }
        if let Some(dir) = &left.dir {
            let _ = std::fs::remove_dir_all(dir);
        }
        eprintln!("pil: interrupted; the emulated board is stopped and its files removed");
        std::process::exit(130);
    })
    .context("--qemu: installing the Ctrl-C handler")
}
/// `--timeout-ms`, `--retry-ms` and `--baud` as the exchange can use them.
/// Longest wait for one of the board's answers (ms): ten minutes, as hil's hello timeout (a
/// few extra digits waited forever, silently, on a board that had stopped).
const MAX_TIMEOUT_MS: u64 = 600_000;

fn check_link_args(args: &Args) -> anyhow::Result<(Duration, Duration)> {
    super::hil::check_baud(args.baud)?;
    if args.timeout_ms == 0 {
        bail!("--timeout-ms 0: the board needs a positive time to answer (default 2000 ms)");
    }
    if args.timeout_ms > MAX_TIMEOUT_MS {
        bail!(
            "--timeout-ms {}: at most {MAX_TIMEOUT_MS} ms (ten minutes) per answer",
            args.timeout_ms
        );
    }
    if args.retry_ms == 0 {
        bail!(
            "--retry-ms 0: must be a positive interval, shorter than --timeout-ms (default 100 ms)"
        );
    }
    if args.retry_ms >= args.timeout_ms {
        bail!(
            "--retry-ms {} is not shorter than --timeout-ms {}: a lost frame would never be sent \
             again; give a shorter --retry-ms (default 100) or a longer --timeout-ms",
            args.retry_ms,
            args.timeout_ms
        );
    }
    Ok((
        Duration::from_millis(args.timeout_ms),
        Duration::from_millis(args.retry_ms),
    ))
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let r = run_until_done(args);
    if r.is_err() && INTERRUPTED.load(Ordering::SeqCst) {
        // The error is the interrupt's doing: the handler ends the process with 130.
        loop {
            std::thread::park();
        }
    }
    r
}

fn run_until_done(args: Args) -> anyhow::Result<()> {
    let (timeout, retry) = check_link_args(&args)?;
    // --board-args only prints the board's configuration: every option of a run is refused
    // beside it (they were accepted and ignored).
    if args.board_args {
        let given = [
            ("--port", args.port.is_some()),
            ("--qemu", args.qemu),
            ("--firmware", args.firmware.is_some()),
            ("--controller", args.controller.is_some()),
        ];
        if let Some((name, _)) = given.iter().find(|(_, g)| *g) {
            bail!("{name}: --board-args only prints the board's configuration for the scenario and exits; drop one of them");
        }
    }
    if args.qemu {
        let elf = args.firmware.as_deref().unwrap_or(Path::new(DEFAULT_ELF));
        if elf.is_dir() {
            bail!(
                "--firmware {}: is a directory; give the firmware's ELF file",
                elf.display()
            );
        }
    }
    // Before the crossing: an --out that cannot be made fails now, not after the board ran.
    if !args.board_args {
        super::make_out_dir(&args.out)?;
    }
    let (s, label, base) = load_given_scenario(args.scenario.as_deref(), &args.set)?;
    note_rear_phase_only(&s, "pil");
    let model = build_model(&s, base.as_deref(), None).with_context(|| format!("in {label}"))?;
    let limits = model.joint_limits();
    if args.board_args {
        // Rust prints the shortest text that reads back as the same f64: the board's
        // controller gets the simulator's very numbers.
        println!(
            "{:?} {:?} {:?} {:?}",
            model.control_period, limits.max_speed, limits.min_angle, limits.max_angle
        );
        return Ok(());
    }
    let named = match &args.controller {
        Some(c) => Some(super::controller_ref::resolve(
            c,
            Path::new("."),
            "--controller",
        )?),
        None => None,
    };
    // The emulated board runs `--controller`, or else the scenario's own controller.
    let named = match (args.qemu, named) {
        (true, None) => {
            let (config, dir) =
                controller_config(&s, None).with_context(|| format!("in {label}"))?;
            Some(super::controller_ref::NamedController {
                config,
                dir: dir.or_else(|| base.clone()),
            })
        }
        (_, n) => n,
    };
    let files =
        BoardFiles(std::env::temp_dir().join(format!("antisway-pil-{}", std::process::id())));
    if args.qemu {
        if let Ok(mut left) = LEFT_ON_INTERRUPT.lock() {
            left.dir = Some(files.0.clone());
        }
        clean_up_on_interrupt()?;
    }
    let firmware = args
        .firmware
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_ELF));
    let qemu = match (args.qemu.then_some(&firmware), &named) {
        (None, _) | (_, None) => None,
        (Some(elf), Some(named)) => {
            // QEMU's semihosting arguments are split at commas.
            let dir = files.0.display().to_string();
            if dir.contains(',') || dir.contains(char::is_whitespace) {
                bail!("--qemu: the temporary directory {dir} has a comma or a space in its path, which QEMU's semihosting arguments cannot carry; set TMPDIR to another");
            }
            write_board_files(&files.0, named, &model.robot)?;
            let words = [
                dir,
                format!("{:?}", model.control_period),
                format!("{:?}", limits.max_speed),
                format!("{:?}", limits.min_angle),
                format!("{:?}", limits.max_angle),
            ];
            Some(Qemu::start(elf, &words)?)
        }
    };
    let port = match (&qemu, args.port.as_deref()) {
        (Some(q), _) => {
            q.wait_until_ready()?;
            q.port.clone()
        }
        (None, Some(p)) => p.to_string(),
        (None, None) => {
            bail!("--port: the board's serial device is needed (or --qemu, --board-args)")
        }
    };
    let port = port.as_str();
    let transport = super::link_args::open_serial(port, args.baud, "or --qemu")?;
    // The joint refuses a speed beyond its limit, as a board refuses one (docs/protocol.md).
    let mut board = BoardController::connect_with_retry(Box::new(transport), timeout, retry)
        .with_context(|| format!("opening a session with the board on {port}"))?
        .with_speed_limit(limits.max_speed);
    eprintln!(
        "board on {port}: the crossing in lockstep, {} control instants (period {} s, \
         speed limit {} rad/s, angles [{}, {}] rad — the board's controller must use these)",
        model.periods + 1,
        model.control_period,
        limits.max_speed,
        limits.min_angle,
        limits.max_angle
    );
    let r = antisway_sim::try_run(&model, &mut board, true)?;
    let stats = board.stats().clone();
    if let Some(e) = board.error() {
        bail!(
            "{e} — after {} control instants; the run is incomplete, nothing was written",
            stats.steps
        );
    }
    board.finish().context("ending the session (safe-stop)")?;
    if let Some(q) = qemu {
        q.finish()?;
    }
    let rt = stats.round_trip();
    println!(
        "board: {} steps answered, round trip p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; {} bad and {} stray frames, {} sent again",
        stats.steps,
        rt.p50_ms,
        rt.p99_ms,
        rt.max_ms,
        stats.bad_frames,
        stats.stray_frames,
        stats.retransmissions
    );
    // summary.json records what the board was said to run (or that it is unknown here).
    let cfg = match &named {
        Some(n) => n.config.clone(),
        None => {
            let mut c = ControllerConfig::of_kind(ControllerKind::None);
            c.label = Some("on the board (unknown here)".into());
            c
        }
    };
    let gains = vec![None; r.trace.as_ref().map_or(0, Vec::len)];
    write_run(&args.out, &s, &cfg, &r, &gains)?;
    // The exchange's own account beside the run's (`board` in summary.json).
    let refused = stats.first_refused.map(|f| {
        format!(
            "the board's controller commanded {} speed(s) beyond the joint's limit {} rad/s \
             (first: input {} at t = {} s, ω = {} rad/s); each was refused and the joint kept \
             the previous command, as a board refuses such a command — the run is not the \
             board controller's (build it with the limits --board-args prints)",
            stats.refused_outputs, limits.max_speed, f.input_seq, f.time, f.forearm_speed
        )
    });
    let summary_path = args.out.join("summary.json");
    let mut summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&summary_path)
            .with_context(|| format!("reading {}", summary_path.display()))?,
    )?;
    if let serde_json::Value::Object(o) = &mut summary {
        o.insert(
            "board".into(),
            serde_json::json!({
                "steps": stats.steps,
                "bad_frames": stats.bad_frames,
                "stray_frames": stats.stray_frames,
                "retransmissions": stats.retransmissions,
                "round_trip": rt,
                "refused_outputs": stats.refused_outputs,
                "first_refused": stats.first_refused.map(|f| serde_json::json!({
                    "input_seq": f.input_seq,
                    "time_s": f.time,
                    "forearm_speed_rad_s": f.forearm_speed,
                })),
            }),
        );
    }
    std::fs::write(&summary_path, serde_json::to_string_pretty(&summary)?)
        .with_context(|| format!("writing {}", summary_path.display()))?;
    if let Some(w) = &refused {
        eprintln!("pil: WARNING: {w}");
    }
    let name = if s.name.is_empty() {
        "scenario"
    } else {
        &s.name
    };
    plot_run(
        &args.out,
        &format!("{name} — controller on the board"),
        &r,
        &gains,
    )?;
    let sm = &r.summary;
    println!(
        "{name}: controller on the board, peak |δ| {:.6} mm at {:.3} s (std {:.6} mm); written to {}",
        sm.peak_offset_mm,
        sm.peak_time_s,
        sm.std_offset_mm,
        args.out.display()
    );
    if let Some(n) = named {
        let dir = n.dir.unwrap_or_else(|| PathBuf::from("."));
        let (offline, _) = simulate(&model, &n.config, &dir)?;
        let (a, b) = (
            r.trace.as_deref().unwrap_or(&[]),
            offline.trace.as_deref().unwrap_or(&[]),
        );
        let worst = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x.body_offset - y.body_offset).abs())
            .fold(0.0f64, f64::max);
        let same = a.len() == b.len()
            && a.iter().zip(b).all(|(x, y)| {
                x.body_offset.to_bits() == y.body_offset.to_bits()
                    && x.forearm_speed_command.to_bits() == y.forearm_speed_command.to_bits()
            });
        println!(
            "against the simulation of {} here: peak |δ| {:.6} mm; largest |Δδ| {:.3e} m over the run{}",
            n.config.display_name(),
            offline.summary.peak_offset_mm,
            worst,
            if same {
                " — δ and ω identical to the bit"
            } else {
                ""
            }
        );
    }
    if stats.refused_outputs > 0 {
        bail!(
            "the board's controller commanded {} speed(s) beyond the joint's limit (see the \
             warning above); the run was written to {} but is not the board controller's",
            stats.refused_outputs,
            args.out.display()
        );
    }
    Ok(())
}

/// The directory of the emulated board's files, removed when the run ends (or fails).
struct BoardFiles(PathBuf);

impl Drop for BoardFiles {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The files the emulated board builds its controller from (the `pil DIR …` form of
/// firmware/board-m4's `pil` and of firmware/c-m4/pil.c, read through semihosting):
/// `controller.toml` (the settings, its fuzzy file's name taken out), `fuzzy.fis` or
/// `fuzzy.fll` (that file's text, if the controller schedules its gains from one) and
/// `robot.toml` (the scenario's robot, which the feedforward designs invert).
fn write_board_files(
    dir: &Path,
    named: &super::controller_ref::NamedController,
    robot: &antisway_model::Robot,
) -> anyhow::Result<()> {
    super::make_out_dir(dir)?;
    let mut config = named.config.clone();
    if config.kind.needs_schedule() {
        if let Some(f) = config.fuzzy.file.take() {
            let path = named.dir.as_deref().unwrap_or(Path::new(".")).join(&f);
            let text = std::fs::read_to_string(&path).with_context(|| {
                format!("reading the controller's fuzzy.file {}", path.display())
            })?;
            let format = path
                .extension()
                .and_then(|e| e.to_str())
                .and_then(antisway_fuzzy::FileFormat::of_extension);
            let ext = if format == Some(antisway_fuzzy::FileFormat::Fll) {
                "fll"
            } else {
                "fis"
            };
            let to = dir.join(format!("fuzzy.{ext}"));
            std::fs::write(&to, text).with_context(|| format!("writing {}", to.display()))?;
        }
    }
    let text = toml::to_string(&config).context("writing the controller's settings")?;
    let to = dir.join("controller.toml");
    std::fs::write(&to, text).with_context(|| format!("writing {}", to.display()))?;
    let text = toml::to_string(&antisway_model::RobotFile::from(robot))
        .context("writing the scenario's robot")?;
    let to = dir.join("robot.toml");
    std::fs::write(&to, text).with_context(|| format!("writing {}", to.display()))?;
    Ok(())
}
