//! Processor in the loop: one shipped controller runs on the emulated board (QEMU
//! `mps2-an386`, a Cortex-M4F) and the host's simulator runs the robot (`antisway pil`).
//! The two talk over the board's UART0 with the link's frames (docs/protocol.md): the host's
//! `Hello` resets the controller and is answered with the board's; each `ControllerInput` (a
//! control instant's measurement) is answered with a `ControllerOutput` (the command); a
//! `SafeStop` command ends the program. The controller is named by the program's first
//! argument, given by QEMU's semihosting: a label of `CASES` (e.g. `paper_pid.toml`), or a
//! directory of the host with the controller's files (`antisway pil --qemu` writes one).
//!
//!   qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
//!     -serial pty -semihosting-config enable=on,target=native,arg=pil,arg=paper_pid.toml \
//!     -kernel target/thumbv7em-none-eabihf/release/pil
#![no_std]
#![no_main]

extern crate alloc;

use antisway_board_m4::{case, init_heap, stop};
use antisway_control::{Controller, Fault, Measurement};
use antisway_ffi::{build_controller, AntiswayLimits};
use antisway_link::{
    encode, ControllerOutput, Frame, FrameDecoder, Message, Mode, Role, PROTOCOL_VERSION,
};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln, nr, syscall};

/// The CMSDK APB UART0 of the MPS2 boards (QEMU's first serial port).
mod uart {
    const BASE: usize = 0x4000_4000;
    const DATA: *mut u32 = BASE as *mut u32;
    const STATE: *mut u32 = (BASE + 0x04) as *mut u32;
    const CTRL: *mut u32 = (BASE + 0x08) as *mut u32;
    const INTCLEAR: *mut u32 = (BASE + 0x0C) as *mut u32;
    const BAUDDIV: *mut u32 = (BASE + 0x10) as *mut u32;
    const TX_FULL: u32 = 1 << 0;
    const RX_FULL: u32 = 1 << 1;
    /// CTRL: transmitter, receiver, receive interrupt.
    const TX_EN: u32 = 1 << 0;
    const RX_EN: u32 = 1 << 1;
    const RX_INT_EN: u32 = 1 << 3;
    /// The NVIC's set-enable and clear-pending registers; UART0's receive interrupt is IRQ 0.
    const NVIC_ISER0: *mut u32 = 0xE000_E100 as *mut u32;
    const NVIC_ICPR0: *mut u32 = 0xE000_E280 as *mut u32;
    const UART0_RX_IRQ: u32 = 1 << 0;

    /// Transmitter and receiver on (the divisor only has to be valid: QEMU does not pace).
    /// Interrupts stay masked (PRIMASK): the receive interrupt only wakes the core from `wfi`,
    /// so that waiting for a byte idles the core instead of spinning on STATE (which, under
    /// QEMU, also keeps the emulator from delivering the byte promptly).
    pub fn init() {
        cortex_m::interrupt::disable();
        // SAFETY: the UART's and the NVIC's registers, used by this program alone.
        unsafe {
            BAUDDIV.write_volatile(16);
            CTRL.write_volatile(TX_EN | RX_EN | RX_INT_EN);
            NVIC_ISER0.write_volatile(UART0_RX_IRQ);
        }
    }

    /// The next received byte, waiting for it.
    pub fn read() -> u8 {
        // SAFETY: as in `init`.
        unsafe {
            while STATE.read_volatile() & RX_FULL == 0 {
                cortex_m::asm::wfi();
            }
            let b = DATA.read_volatile() as u8;
            INTCLEAR.write_volatile(RX_FULL);
            NVIC_ICPR0.write_volatile(UART0_RX_IRQ);
            b
        }
    }

    pub fn write(bytes: &[u8]) {
        for &b in bytes {
            // SAFETY: as in `init`.
            unsafe {
                while STATE.read_volatile() & TX_FULL != 0 {}
                DATA.write_volatile(u32::from(b));
            }
        }
    }
}

/// The program's arguments as QEMU's semihosting gives them ("pil LABEL").
fn command_line(buf: &mut [u8]) -> &str {
    // SAFETY: the semihosting call writes at most `buf.len()` bytes, NUL-terminated.
    unsafe { syscall!(GET_CMDLINE, buf.as_mut_ptr(), buf.len() - 1) };
    let n = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    core::str::from_utf8(&buf[..n]).unwrap_or("")
}

fn fail(what: &str) -> ! {
    hprintln!("pil: {}", what);
    debug::exit(debug::EXIT_FAILURE);
    stop()
}

/// A sent frame, kept for sending again.
struct Sent {
    bytes: [u8; antisway_link::codec::MAX_ENCODED],
    len: usize,
}

/// Sends one frame of this side's sequence; returns it as sent.
fn send(seq: &mut u32, message: Message) -> Sent {
    *seq += 1;
    let mut bytes = [0u8; antisway_link::codec::MAX_ENCODED];
    match encode(&Frame::new(*seq, message), &mut bytes) {
        Ok(len) => {
            uart::write(&bytes[..len]);
            Sent { bytes, len }
        }
        Err(_) => fail("a frame did not encode"),
    }
}

/// The board's configuration from its arguments: "pil LABEL|DIR PERIOD MAX_SPEED MIN_ANGLE
/// MAX_ANGLE" (s, rad/s, rad), which `antisway pil --board-args` prints for a scenario.
fn configuration(line: &str) -> (&str, f64, AntiswayLimits) {
    let mut words = line.split_whitespace().skip(1);
    let label = words.next().unwrap_or("");
    let mut number = |what: &str| -> f64 {
        match words.next().map(str::parse::<f64>) {
            Some(Ok(x)) => x,
            _ => {
                hprintln!("pil: argument {} missing or not a number", what);
                fail("usage: pil LABEL|DIR PERIOD MAX_SPEED MIN_ANGLE MAX_ANGLE")
            }
        }
    };
    let period = number("PERIOD");
    let limits = AntiswayLimits {
        max_speed: number("MAX_SPEED"),
        min_angle: number("MIN_ANGLE"),
        max_angle: number("MAX_ANGLE"),
    };
    (label, period, limits)
}

/// A file of the host, read through semihosting (QEMU opens it from its own directory);
/// None if it cannot be opened or read.
fn host_file(path: &str) -> Option<alloc::string::String> {
    let mut name = alloc::vec::Vec::with_capacity(path.len() + 1);
    name.extend_from_slice(path.as_bytes());
    name.push(0);
    // SAFETY: SYS_OPEN reads the NUL-terminated name, SYS_FLEN/READ/CLOSE use the handle it
    // gave; READ writes at most `len` bytes into `text`.
    unsafe {
        let handle = syscall!(OPEN, name.as_ptr(), nr::open::R_BINARY, path.len()) as isize;
        if handle < 0 {
            return None;
        }
        let len = syscall!(FLEN, handle) as isize;
        let mut text = alloc::vec![0u8; len.max(0) as usize];
        let unread = if len < 0 {
            1
        } else {
            syscall!(READ, handle, text.as_mut_ptr(), text.len())
        };
        syscall!(CLOSE, handle);
        if unread != 0 {
            return None;
        }
        alloc::string::String::from_utf8(text).ok()
    }
}

/// The controller the first argument names: a label of `CASES` (built from the texts
/// compiled in), or a directory of the host holding `controller.toml` and, if the
/// controller needs them, `robot.toml` and `fuzzy.fis` or `fuzzy.fll` (what `antisway pil
/// --qemu` writes for any controller and scenario).
fn controller(
    label: &str,
    period: f64,
    limits: AntiswayLimits,
) -> Result<alloc::boxed::Box<dyn Controller + Send>, alloc::string::String> {
    let strip = |t: &'static str| t.trim_end_matches('\0');
    if let Some((_, controller, robot, fuzzy)) = case(label) {
        return build_controller(
            strip(controller),
            robot.map(strip),
            fuzzy.map(strip),
            period,
            limits,
        );
    }
    let Some(controller) = host_file(&alloc::format!("{label}/controller.toml")) else {
        fail("the first argument must name a shipped controller (a label of CASES) or a directory with controller.toml")
    };
    let robot = host_file(&alloc::format!("{label}/robot.toml"));
    let fuzzy = host_file(&alloc::format!("{label}/fuzzy.fis"))
        .or_else(|| host_file(&alloc::format!("{label}/fuzzy.fll")));
    build_controller(
        &controller,
        robot.as_deref(),
        fuzzy.as_deref(),
        period,
        limits,
    )
}

#[entry]
fn main() -> ! {
    init_heap();
    uart::init();
    let mut line = [0u8; 256];
    let (label, period, limits) = configuration(command_line(&mut line));
    let mut ctl = match controller(label, period, limits) {
        Ok(c) => c,
        Err(e) => {
            hprintln!("pil: {}: {}", label, e);
            fail("the controller did not build")
        }
    };
    hprintln!("pil: {} on UART0, waiting for the host", label);
    let mut decoder = FrameDecoder::new();
    let mut seq = 0u32;
    let mut steps = 0u64;
    // The last input stepped and the answer sent for it: the host sends an input again when
    // its answer did not arrive, and the board answers it again instead of stepping twice.
    let mut last: Option<(u32, Sent)> = None;
    loop {
        let Some(result) = decoder.push(uart::read()) else {
            continue;
        };
        // A damaged frame is dropped (the host sends it again); never acted on.
        let Ok(frame) = result else { continue };
        match frame.message {
            Message::Hello {
                role: Role::Host, ..
            } => {
                // A new session: a fresh controller, and its inputs' numbers start again.
                ctl.reset();
                last = None;
                send(
                    &mut seq,
                    Message::Hello {
                        protocol_version: PROTOCOL_VERSION,
                        role: Role::Board,
                    },
                );
            }
            Message::ControllerInput(_) if last.as_ref().is_some_and(|l| l.0 == frame.seq) => {
                if let Some((_, sent)) = &last {
                    uart::write(&sent.bytes[..sent.len]);
                }
            }
            Message::ControllerInput(input) => {
                let c = ctl.step(&Measurement::from(&input));
                steps += 1;
                let sent = send(
                    &mut seq,
                    Message::ControllerOutput(ControllerOutput {
                        forearm_speed: c.forearm_speed,
                        fault: Fault::code(c.fault),
                        input_seq: frame.seq,
                    }),
                );
                last = Some((frame.seq, sent));
            }
            Message::Command(cmd) if cmd.mode == Mode::SafeStop => {
                hprintln!("pil: {} steps, safe-stop: done", steps);
                debug::exit(debug::EXIT_SUCCESS);
                stop()
            }
            _ => {}
        }
    }
}
