//! The controllers on an emulated control board (QEMU `mps2-an386`, a Cortex-M4F).
//!
//! Does what a C firmware does with `include/antisway.h`: builds each shipped controller from
//! its TOML text (plus the robot file's and a `.fis` text where the desktop run reads files),
//! steps it through the measurement sequence of `crates/antisway-ffi/tests/c/closed_loop.c`
//! and prints, per step, the command's bits and fault and the gains in use — the C program's
//! lines — so that the host can compare them with the simulator's controllers bit for bit.
//! Each case ends with a `cost` line: the emulated instructions its 4 000 steps took (SysTick
//! under QEMU's `-icount shift=0`, calibrated by a loop of known length, see `calibrate`).
#![no_std]
#![no_main]

use core::ffi::{c_char, CStr};

use antisway_board_m4::{init_heap, stop, CASES};
use antisway_ffi::{
    antisway_controller_free, antisway_controller_gains, antisway_controller_new,
    antisway_controller_reset, antisway_controller_step, antisway_version, reference_measurement,
    AntiswayCommand, AntiswayLimits,
};
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

const STEPS: i32 = 4000;

/// SysTick's 24-bit down-counter.
const WRAP: u32 = 1 << 24;

/// SysTick ticks from `before` to now (the counter counts down and wraps at 2^24).
fn ticks_since(before: u32) -> u32 {
    before.wrapping_sub(SYST::get_current()) % WRAP
}

/// Emulated instructions per SysTick tick: a loop of exactly two instructions per pass
/// (`subs`, `bne`), timed.
fn calibrate() -> f64 {
    const PASSES: u32 = 1_000_000;
    let before = SYST::get_current();
    // SAFETY: a register-only countdown loop.
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) PASSES => _,
            options(nomem, nostack),
        );
    }
    (2 * PASSES) as f64 / ticks_since(before) as f64
}

fn ptr(text: Option<&str>) -> *const c_char {
    text.map_or(core::ptr::null(), |t| t.as_ptr().cast())
}

#[entry]
fn main() -> ! {
    init_heap();
    let mut peripherals = cortex_m::Peripherals::take().unwrap();
    let systick = &mut peripherals.SYST;
    systick.set_clock_source(SystClkSource::Core);
    systick.set_reload(WRAP - 1);
    systick.clear_current();
    systick.enable_counter();

    let per_tick = calibrate();
    hprintln!(
        "board mps2-an386 cortex-m4f instructions-per-tick {:.3}",
        per_tick
    );
    let limits = AntiswayLimits {
        max_speed: 1.0,
        min_angle: -1.047_197_551_196_597_6,
        max_angle: 1.047_197_551_196_597_6,
    };
    let mut error = [0u8; 512];
    for (label, controller, robot, fuzzy) in CASES {
        hprintln!("case {}", label);
        let before = SYST::get_current();
        // SAFETY: NUL-terminated texts, a writable error buffer of the length given.
        let c = unsafe {
            antisway_controller_new(
                ptr(Some(controller)),
                ptr(robot),
                ptr(fuzzy),
                0.001,
                limits,
                error.as_mut_ptr().cast(),
                error.len(),
            )
        };
        let build_ticks = ticks_since(before);
        if c.is_null() {
            let n = error.iter().position(|&b| b == 0).unwrap_or(error.len());
            hprintln!(
                "error: {}",
                core::str::from_utf8(&error[..n]).unwrap_or("?")
            );
            debug::exit(debug::EXIT_FAILURE);
        }
        // SAFETY: the library's static NUL-terminated version string.
        let version = unsafe { CStr::from_ptr(antisway_version()) };
        hprintln!("version {}", version.to_str().unwrap_or("?"));
        let mut step_ticks: u64 = 0;
        for k in 0..STEPS {
            // SAFETY: `c` is a live controller; the pointers are to locals.
            unsafe {
                if k == 3000 {
                    antisway_controller_reset(c);
                }
                let m = reference_measurement(k);
                let mut cmd = AntiswayCommand {
                    forearm_speed: 0.0,
                    fault: 0,
                };
                let before = SYST::get_current();
                let ok = antisway_controller_step(c, &m, &mut cmd);
                step_ticks += u64::from(ticks_since(before));
                if ok != 0 {
                    debug::exit(debug::EXIT_FAILURE);
                }
                let (mut kp, mut ki, mut kd) = (0.0, 0.0, 0.0);
                let speed = cmd.forearm_speed.to_bits();
                if antisway_controller_gains(c, &mut kp, &mut ki, &mut kd) != 0 {
                    hprintln!(
                        "{} {:016x} {} {:016x} {:016x} {:016x}",
                        k,
                        speed,
                        cmd.fault,
                        kp.to_bits(),
                        ki.to_bits(),
                        kd.to_bits()
                    );
                } else {
                    hprintln!("{} {:016x} {}", k, speed, cmd.fault);
                }
            }
        }
        // SAFETY: `c` came from antisway_controller_new and is freed once.
        unsafe { antisway_controller_free(c) };
        hprintln!(
            "cost {} build-instructions {:.0} instructions-per-step {:.0}",
            label,
            build_ticks as f64 * per_tick,
            step_ticks as f64 * per_tick / STEPS as f64
        );
    }
    hprintln!("done");
    debug::exit(debug::EXIT_SUCCESS);
    stop()
}
