//! `antisway`: the command-line tool. A thin layer: each subcommand parses its
//! arguments (module `cmd::*`) and calls into the library crates, which do the work.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

mod cmd;
// The integration tests' temporary-path guard, for the unit tests of `cmd::*` too.
#[cfg(test)]
#[path = "../tests/common/tmp_path.rs"]
mod tmp_path;

#[derive(Parser)]
#[command(
    name = "antisway",
    version,
    about = "Anti-swing control for dual-arm wheeled line-inspection robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the paper's experiments side by side with its numbers (the main job).
    Reproduce(cmd::reproduce::Args),
    /// Simulate one obstacle crossing.
    Simulate(cmd::simulate::Args),
    /// Fit the unstated plant parameters to the paper's uncontrolled peaks.
    Calibrate(cmd::calibrate::Args),
    /// Tune a controller (Ziegler–Nichols ultimate gain or optimisation).
    Tune(cmd::tune::Args),
    /// Static moment balance: body offset from joint angles, or the forearm pitch for zero offset.
    Statics(cmd::statics::Args),
    /// Robot description files.
    Robot(cmd::robot::Args),
    /// Fuzzy inference systems: evaluate, convert, plot.
    Fis(cmd::fis::Args),
    /// Emulate the control board and the robot behind a serial port or UDP socket.
    BoardSim(cmd::board_sim::Args),
    /// Run a controller against a (real or emulated) control board.
    Hil(cmd::hil::Args),
    /// Processor in the loop: the controller on the board, the simulated robot here, in lockstep.
    Pil(cmd::pil::Args),
    /// Monte Carlo sweep over scenario parameters.
    Sweep(cmd::sweep::Args),
    /// Tune a controller over a set of sampled scenarios.
    Optimize(cmd::optimize::Args),
    /// The loop linearised: margins, closed-loop poles, the swing damping it needs; Bode and Nyquist.
    Analyze(cmd::analyze::Args),
    /// The scenario's robot, friction and damping as a MuJoCo model (MJCF), for a cross-check.
    Mjcf(cmd::mjcf::Args),
    /// One scenario key (or two, on a grid) stepped through values, every controller at each.
    Scan(cmd::scan::Args),
}

/// The command line with negative numbers taken as values everywhere (`--wind-speed -3`,
/// `--samples -1`): each option's own check then names what is wrong with the number.
/// Without it clap read `-1` as an unknown option and advised `-- -1`, which does not
/// give an option a value.
fn command_line() -> clap::Command {
    fn negatives_as_values(c: clap::Command) -> clap::Command {
        c.allow_negative_numbers(true)
            .mut_subcommands(negatives_as_values)
    }
    negatives_as_values(Cli::command())
}

fn main() {
    restore_default_sigpipe();
    let cli = Cli::from_arg_matches(&command_line().get_matches()).unwrap_or_else(|e| e.exit());
    let result = match cli.command {
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Calibrate(a) => cmd::calibrate::run(a),
        Command::Tune(a) => cmd::tune::run(a),
        Command::Statics(a) => cmd::statics::run(a),
        Command::Robot(a) => cmd::robot::run(a),
        Command::Fis(a) => cmd::fis::run(a),
        Command::BoardSim(a) => cmd::board_sim::run(a),
        Command::Hil(a) => cmd::hil::run(a),
        Command::Pil(a) => cmd::pil::run(a),
        Command::Sweep(a) => cmd::sweep::run(a),
        Command::Optimize(a) => cmd::optimize::run(a),
        Command::Analyze(a) => cmd::analyze::run(a),
        Command::Mjcf(a) => cmd::mjcf::run(a),
        Command::Scan(a) => cmd::scan::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

/// Rust ignores SIGPIPE, so `println!` panics when the reader of a pipe goes away
/// (`antisway fis eval … | head`). A command-line tool should end quietly instead, as
/// Unix tools do: restore the default action.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
