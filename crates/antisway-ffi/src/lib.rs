//! # antisway-ffi
//!
//! The C ABI of `antisway-control`, for control-board firmware written in C: the board runs
//! the very controller that was simulated, swept and tuned (the same Rust code, built as a
//! static library), described by the same TOML text as the files in `controllers/`. The
//! declarations are in `include/antisway.h`; `tests/c/closed_loop.c` is a C program that
//! uses them, and `tests/c_api.rs` checks that its commands equal the Rust controller's bit
//! for bit, and that a whole simulated crossing through this interface equals the native one.
//!
//! Why a hand-written header and not a generator: fourteen functions and five plain structs,
//! whose layout the tests pin (two C programs are compiled against the header and linked
//! against this library); a generator would be a build dependency for less than it checks.
//!
//! Builds:
//! - host (default, `std`): `cargo build -p antisway-ffi` → `target/debug/libantisway_ffi.a`,
//!   link with `-lm -lpthread -ldl`;
//! - bare metal: `cargo rustc -p antisway-ffi --no-default-features --features c-runtime
//!   --target thumbv7em-none-eabihf --release --crate-type staticlib` (the host's shared
//!   library, for Python's ctypes, has no meaning there); memory comes from the firmware's `malloc`,
//!   `calloc` and `free` (only while a controller is built) and a panic calls the firmware's
//!   `antisway_panic`, which must stop the joint and not return.
//!
//! [`link`] is the board's side of the host ↔ board link: the frames a C board exchanges with
//! `antisway hil`, by the host's own codec.
//!
//! Every function checks its pointers; nothing panics on bad input: a bad description is an
//! error message naming the field, an invalid measurement (NaN, ∞ or beyond any robot's) a zero command with its fault.
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

pub mod link;

use alloc::boxed::Box;
use alloc::format;
use alloc::string::{String, ToString};
use core::ffi::{c_char, CStr};

use antisway_control::config::build_for_robot;
use antisway_control::{Controller, ControllerConfig, Fault, JointLimits, Measurement};
use antisway_model::Robot;

/// `antisway_measurement` (include/antisway.h).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AntiswayMeasurement {
    pub time: f64,
    pub dt: f64,
    pub body_offset: f64,
    pub body_offset_rate: f64,
    pub forearm_pitch: f64,
    pub has_rear_pitch: i32,
    pub rear_pitch: f64,
    pub rear_rate: f64,
}

impl From<&AntiswayMeasurement> for Measurement {
    fn from(m: &AntiswayMeasurement) -> Self {
        Measurement {
            time: m.time,
            dt: m.dt,
            body_offset: m.body_offset,
            body_offset_rate: m.body_offset_rate,
            forearm_pitch: m.forearm_pitch,
            rear_pitch: (m.has_rear_pitch != 0).then_some((m.rear_pitch, m.rear_rate)),
        }
    }
}

impl From<&Measurement> for AntiswayMeasurement {
    fn from(m: &Measurement) -> Self {
        let (has, (p, r)) = match m.rear_pitch {
            Some(pr) => (1, pr),
            None => (0, (0.0, 0.0)),
        };
        AntiswayMeasurement {
            time: m.time,
            dt: m.dt,
            body_offset: m.body_offset,
            body_offset_rate: m.body_offset_rate,
            forearm_pitch: m.forearm_pitch,
            has_rear_pitch: has,
            rear_pitch: p,
            rear_rate: r,
        }
    }
}

/// `antisway_command`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AntiswayCommand {
    pub forearm_speed: f64,
    /// `ANTISWAY_FAULT_*`: 0 none, 1 invalid measurement, 2 non-finite output, 3 missing plan.
    pub fault: i32,
}

/// The k-th measurement of the fixed sequence that `tests/c/closed_loop.c` steps a controller
/// through: a triangle-wave offset with a step at k = 2000 and its difference rate, a NaN
/// offset at k = 1500, a slow forearm ramp and a planned rear arm, at 1 kHz. Made by + − × ÷ on
/// exact inputs only (the C program by the same operations), so that every build — host,
/// board, C — has the same numbers: for checking a build of the library on a board against
/// the host (firmware/board-m4, tests/board_m4.rs).
pub fn reference_measurement(k: i32) -> AntiswayMeasurement {
    let dt = 0.001;
    let phase = k % 800;
    let tri = if phase < 400 {
        phase as f64 / 400.0
    } else {
        (800 - phase) as f64 / 400.0
    };
    let offset = 0.0004 * (tri - 0.5) + if k >= 2000 { 0.0002 } else { 0.0 };
    let rate = if phase < 400 { 0.0004 } else { -0.0004 } / 0.4;
    AntiswayMeasurement {
        time: k as f64 * dt,
        dt,
        body_offset: if k == 1500 { f64::NAN } else { offset },
        body_offset_rate: rate,
        forearm_pitch: 0.0001 * (k % 1000) as f64,
        has_rear_pitch: 1,
        rear_pitch: 0.00005 * k as f64,
        rear_rate: 0.05,
    }
}

/// The `ANTISWAY_FAULT_*` code of a fault.
pub fn fault_code(f: Option<Fault>) -> i32 {
    i32::from(Fault::code(f))
}

/// `antisway_limits`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct AntiswayLimits {
    pub max_speed: f64,
    pub min_angle: f64,
    pub max_angle: f64,
}

/// `antisway_controller`: opaque to C.
pub struct AntiswayController {
    inner: Box<dyn Controller + Send>,
}

/// A NUL-terminated C string as UTF-8, `None` for NULL; `what` names it in the error.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
unsafe fn text<'a>(p: *const c_char, what: &str) -> Result<Option<&'a str>, String> {
    if p.is_null() {
        return Ok(None);
    }
    CStr::from_ptr(p)
        .to_str()
        .map(Some)
        .map_err(|e| format!("{what}: not UTF-8 ({e})"))
}

/// Builds the controller (the Rust side of `antisway_controller_new`).
pub fn build_controller(
    controller_toml: &str,
    robot_toml: Option<&str>,
    fuzzy_text: Option<&str>,
    sample_period: f64,
    limits: AntiswayLimits,
) -> Result<Box<dyn Controller + Send>, String> {
    let config: ControllerConfig =
        toml::from_str(controller_toml).map_err(|e| format!("controller_toml: {e}"))?;
    let robot = match robot_toml {
        None => Robot::paper(),
        Some(t) => {
            let file: antisway_model::file::RobotFile =
                toml::from_str(t).map_err(|e| format!("robot_toml: {e}"))?;
            file.to_robot().map_err(|e| format!("robot_toml: {e}"))?
        }
    };
    let engine = match fuzzy_text {
        None => None,
        // A .fis file starts with its [System] section; fuzzylite's .fll with `Engine:`.
        Some(t) if t.trim_start().starts_with('[') => {
            Some(antisway_fuzzy::fis::from_str(t).map_err(|e| format!("fuzzy_text (.fis): {e}"))?)
        }
        Some(t) => {
            Some(antisway_fuzzy::fll::from_str(t).map_err(|e| format!("fuzzy_text (.fll): {e}"))?)
        }
    };
    if engine.is_none() && config.fuzzy.file.is_some() && config.kind.needs_schedule() {
        return Err(format!(
            "controller_toml: `fuzzy.file` names {:?}, which a board cannot open: pass its text as fuzzy_text",
            config.fuzzy.file.as_deref().unwrap_or_default()
        ));
    }
    let (shortest, longest) = antisway_control::SAMPLE_PERIOD_RANGE;
    if !(sample_period >= shortest && sample_period <= longest) {
        return Err(format!(
            "sample_period: must be from {shortest:e} to {longest} s, got {sample_period:e}"
        ));
    }
    let limits = JointLimits {
        max_speed: limits.max_speed,
        min_angle: limits.min_angle,
        max_angle: limits.max_angle,
    };
    if !limits.is_valid() {
        return Err(
            "limits: need max_speed > 0 and finite min_angle < max_angle (rad/s, rad)".to_string(),
        );
    }
    build_for_robot(&config, limits, sample_period, &robot, 0.0, engine).map_err(|e| e.to_string())
}

/// Copies `msg` into the caller's buffer, NUL-terminated, cut at a character boundary.
///
/// # Safety
/// `buf` is NULL or points to at least `len` writable bytes.
unsafe fn write_error(buf: *mut c_char, len: usize, msg: &str) {
    if buf.is_null() || len == 0 {
        return;
    }
    let mut n = msg.len().min(len - 1);
    while !msg.is_char_boundary(n) {
        n -= 1;
    }
    core::ptr::copy_nonoverlapping(msg.as_ptr(), buf.cast::<u8>(), n);
    *buf.add(n) = 0;
}

/// See include/antisway.h.
///
/// # Safety
/// The string arguments are NULL or NUL-terminated; `error` is NULL or has `error_len`
/// writable bytes.
#[no_mangle]
pub unsafe extern "C" fn antisway_controller_new(
    controller_toml: *const c_char,
    robot_toml: *const c_char,
    fuzzy_text: *const c_char,
    sample_period: f64,
    limits: AntiswayLimits,
    error: *mut c_char,
    error_len: usize,
) -> *mut AntiswayController {
    let built = (|| {
        let c = text(controller_toml, "controller_toml")?
            .ok_or_else(|| "controller_toml: NULL (pass a controller's TOML text)".to_string())?;
        let r = text(robot_toml, "robot_toml")?;
        let f = text(fuzzy_text, "fuzzy_text")?;
        build_controller(c, r, f, sample_period, limits)
    })();
    match built {
        Ok(inner) => Box::into_raw(Box::new(AntiswayController { inner })),
        Err(msg) => {
            write_error(error, error_len, &msg);
            core::ptr::null_mut()
        }
    }
}

/// See include/antisway.h.
///
/// # Safety
/// `controller` comes from `antisway_controller_new` and is not freed; the other pointers
/// are NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn antisway_controller_step(
    controller: *mut AntiswayController,
    measurement: *const AntiswayMeasurement,
    command: *mut AntiswayCommand,
) -> i32 {
    if controller.is_null() || measurement.is_null() || command.is_null() {
        return -1;
    }
    let m = Measurement::from(&*measurement);
    let c = (*controller).inner.step(&m);
    *command = AntiswayCommand {
        forearm_speed: c.forearm_speed,
        fault: fault_code(c.fault),
    };
    0
}

/// See include/antisway.h.
///
/// # Safety
/// `controller` is NULL or comes from `antisway_controller_new` and is not freed.
#[no_mangle]
pub unsafe extern "C" fn antisway_controller_reset(controller: *mut AntiswayController) {
    if let Some(c) = controller.as_mut() {
        c.inner.reset();
    }
}

/// See include/antisway.h.
///
/// # Safety
/// `controller` is NULL or live; the output pointers are NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn antisway_controller_gains(
    controller: *const AntiswayController,
    kp: *mut f64,
    ki: *mut f64,
    kd: *mut f64,
) -> i32 {
    let Some(g) = controller.as_ref().and_then(|c| c.inner.gains_in_use()) else {
        return 0;
    };
    for (p, v) in [(kp, g.kp), (ki, g.ki), (kd, g.kd)] {
        if !p.is_null() {
            *p = v;
        }
    }
    1
}

/// See include/antisway.h.
///
/// # Safety
/// `controller` is NULL or comes from `antisway_controller_new` and is freed only once.
#[no_mangle]
pub unsafe extern "C" fn antisway_controller_free(controller: *mut AntiswayController) {
    if !controller.is_null() {
        drop(Box::from_raw(controller));
    }
}

/// See include/antisway.h.
#[no_mangle]
pub extern "C" fn antisway_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr() as *const c_char
}

/// The allocator and panic handler of a bare-metal static library: the firmware's C
/// runtime provides `malloc`, `calloc`, `free` and `antisway_panic`. (`calloc` is named
/// here, for zeroed blocks, because LLVM turns a `malloc` followed by zeroing into a call
/// of it anyway: firmware/board-m4's first link failed on exactly that.)
#[cfg(all(not(feature = "std"), feature = "c-runtime"))]
mod c_runtime {
    use core::alloc::{GlobalAlloc, Layout};

    extern "C" {
        fn malloc(size: usize) -> *mut u8;
        fn calloc(count: usize, size: usize) -> *mut u8;
        fn free(p: *mut u8);
        fn antisway_panic() -> !;
    }

    struct CAllocator;

    unsafe impl GlobalAlloc for CAllocator {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            // C's malloc aligns to 8 bytes on the boards' ABI (ARM EABI), enough for every
            // type the controllers hold (f64 at most); a stricter request is refused.
            if layout.align() > 8 {
                return core::ptr::null_mut();
            }
            malloc(layout.size())
        }
        unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
            if layout.align() > 8 {
                return core::ptr::null_mut();
            }
            calloc(1, layout.size())
        }
        unsafe fn dealloc(&self, p: *mut u8, _: Layout) {
            free(p)
        }
    }

    #[global_allocator]
    static ALLOCATOR: CAllocator = CAllocator;

    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        unsafe { antisway_panic() }
    }
}
