//! The C ABI checked two ways: a C program compiled against include/antisway.h and linked
//! against the static library gives, step by step, the bits of the controller the simulator
//! builds from the same TOML; and a whole simulated crossing with the controller driven
//! through the C functions equals the native run bit for bit.
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use antisway_control::{Command as Cmd, Controller, Measurement};
use antisway_ffi::*;
use common::{expected_lines, expected_link_lines, link_args, model, native, repo};
#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

/// The static library cargo built for this test run (target/…/libantisway_ffi.a).
fn static_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let profile = deps.parent().unwrap();
    let direct = profile.join("libantisway_ffi.a");
    if direct.exists() {
        return direct;
    }
    // Otherwise the newest hashed one among the dependencies.
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(deps)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            n.starts_with("libantisway_ffi") && n.ends_with(".a")
        })
        .map(|p| (p.metadata().unwrap().modified().unwrap(), p))
        .collect();
    found.sort();
    found.pop().map(|(_, p)| p).unwrap_or_else(|| {
        panic!(
            "no libantisway_ffi.a in {} or {}",
            profile.display(),
            deps.display()
        )
    })
}

/// Compiles tests/c/closed_loop.c against the header and the static library (one program
/// per test: tests run in parallel).
fn compile_c_program(test: &str) -> TmpPath {
    compile_c("closed_loop.c", test)
}

/// Compiles tests/c/SOURCE against the header and the static library: the program, removed
/// when the test passes.
fn compile_c(source: &str, test: &str) -> TmpPath {
    let out = TmpPath::fresh("ffi", &format!("{}-{test}", source.trim_end_matches(".c")));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new("cc")
        .args([
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            "-Wall",
            "-Werror",
            "-I",
        ])
        .arg(dir.join("include"))
        .arg(dir.join("tests/c").join(source))
        .arg(static_library())
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&out)
        .status()
        .expect("a C compiler `cc` (Rust's linker on Linux)");
    assert!(status.success(), "cc failed");
    out
}

#[test]
fn a_c_program_steps_the_simulators_controllers_bit_for_bit() {
    let program = compile_c_program("steps");
    let m = model("paper-calm");
    let controllers = repo().join("controllers");
    let robot = repo().join("robots/paper.toml");
    let fis = controllers.join("paper_fuzzy_pid.fis");
    // (controller file, robot file, fuzzy file) as the C program is given them.
    let cases: [(&str, Option<&Path>, Option<&Path>); 6] = [
        ("paper_pid.toml", None, None),
        ("paper_fuzzy_pid.toml", None, None),
        ("paper_fuzzy_pid.toml", None, Some(&fis)),
        ("feedforward_fuzzy_pid.toml", Some(&robot), None),
        ("adrc.toml", None, None),
        ("none.toml", None, None),
    ];
    for (file, robot, fuzzy) in cases {
        let arg = |p: Option<&Path>| p.map_or("-".to_string(), |p| p.display().to_string());
        let run = Command::new(&program)
            .arg(controllers.join(file))
            .arg(arg(robot))
            .arg(arg(fuzzy))
            .output()
            .unwrap();
        let stdout = String::from_utf8(run.stdout).unwrap();
        assert!(run.status.success(), "{file}: {stdout}");
        let got: Vec<&str> = stdout.lines().collect();
        let want = expected_lines(native(file, &m).as_mut());
        assert_eq!(got.len(), want.len(), "{file}");
        for (k, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(g, w, "{file}, line {k}");
        }
        // The sequence exercises the faults and the reset: a NaN step answered with 0 rad/s.
        assert!(
            got[1501].starts_with("1500 0000000000000000 1"),
            "{file}: {}",
            got[1501]
        );
    }
}

#[test]
fn a_bad_description_is_an_error_naming_the_field() {
    let program = compile_c_program("errors");
    let dir = TmpPath::dir("ffi", "bad-description");
    for (text, says) in [
        ("kind = \"pid\"\n[pid]\nkp = \"fast\"\n", "controller_toml:"),
        ("kind = \"pid\"\n[pid]\nkq = 1.0\n", "unknown field `kq`"),
        (
            "kind = \"fuzzy-pid\"\n[fuzzy]\nfile = \"rules.fis\"\n",
            "pass its text as fuzzy_text",
        ),
        ("kind = \"pid\"\n[pid]\ndirection = 0.5\n", "direction"),
    ] {
        let f = dir.join("c.toml");
        std::fs::write(&f, text).unwrap();
        let run = Command::new(&program)
            .arg(&f)
            .args(["-", "-"])
            .output()
            .unwrap();
        let stdout = String::from_utf8(run.stdout).unwrap();
        assert_eq!(run.status.code(), Some(1), "{text}: {stdout}");
        assert!(
            stdout.starts_with("error: ") && stdout.contains(says),
            "{text}: {stdout}"
        );
    }
}

#[test]
fn errors_are_cut_at_a_character_boundary_and_null_arguments_are_refused() {
    let limits = AntiswayLimits {
        max_speed: 1.0,
        min_angle: -1.0,
        max_angle: 1.0,
    };
    let bad = c"kind = \"pid\"\n[pid]\nkp = \"θθθθθθθθ\"\n";
    for len in [0usize, 1, 2, 7, 12, 40] {
        let mut buf = vec![0x55u8 as std::ffi::c_char; 64];
        let c = unsafe {
            antisway_controller_new(
                bad.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0.001,
                limits,
                buf.as_mut_ptr(),
                len,
            )
        };
        assert!(c.is_null());
        if len == 0 {
            assert_eq!(buf[0], 0x55, "nothing written into an empty buffer");
            continue;
        }
        let bytes: Vec<u8> = buf.iter().map(|&b| b as u8).collect();
        let end = bytes.iter().position(|&b| b == 0).unwrap();
        assert!(end < len);
        assert!(std::str::from_utf8(&bytes[..end]).is_ok(), "len {len}");
    }
    let null = unsafe {
        antisway_controller_new(
            std::ptr::null(),
            std::ptr::null(),
            std::ptr::null(),
            0.001,
            limits,
            std::ptr::null_mut(),
            0,
        )
    };
    assert!(null.is_null());
    let pid = std::fs::read_to_string(repo().join("controllers/paper_pid.toml")).unwrap();
    let pid = std::ffi::CString::new(pid).unwrap();
    for (period, lim) in [
        (0.0, limits),
        (f64::NAN, limits),
        (
            0.001,
            AntiswayLimits {
                max_speed: -1.0,
                ..limits
            },
        ),
    ] {
        let mut buf = vec![0 as std::ffi::c_char; 256];
        let c = unsafe {
            antisway_controller_new(
                pid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                period,
                lim,
                buf.as_mut_ptr(),
                buf.len(),
            )
        };
        assert!(c.is_null());
        let msg = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
            .to_str()
            .unwrap();
        assert!(
            msg.starts_with("sample_period") || msg.starts_with("limits"),
            "{msg}"
        );
    }
}

/// A controller driven through the C functions, as the board's firmware drives it.
struct ThroughC(*mut AntiswayController);

impl Controller for ThroughC {
    fn step(&mut self, m: &Measurement) -> Cmd {
        let mut c = AntiswayCommand {
            forearm_speed: f64::NAN,
            fault: -1,
        };
        let rc = unsafe { antisway_controller_step(self.0, &AntiswayMeasurement::from(m), &mut c) };
        assert_eq!(rc, 0);
        let fault = match c.fault {
            0 => None,
            1 => Some(antisway_control::Fault::InvalidMeasurement),
            2 => Some(antisway_control::Fault::NonFiniteOutput),
            _ => Some(antisway_control::Fault::MissingPlan),
        };
        Cmd {
            forearm_speed: c.forearm_speed,
            fault,
        }
    }
    fn reset(&mut self) {
        unsafe { antisway_controller_reset(self.0) }
    }
}

impl Drop for ThroughC {
    fn drop(&mut self) {
        unsafe { antisway_controller_free(self.0) }
    }
}

#[test]
fn a_crossing_through_the_c_functions_is_the_native_crossing() {
    let m = model("paper-tail");
    for file in [
        "paper_pid.toml",
        "paper_fuzzy_pid.toml",
        "feedforward_fuzzy_pid.toml",
        "adrc.toml",
    ] {
        let text = std::fs::read_to_string(repo().join("controllers").join(file)).unwrap();
        let text = std::ffi::CString::new(text).unwrap();
        let lim = m.joint_limits();
        let limits = AntiswayLimits {
            max_speed: lim.max_speed,
            min_angle: lim.min_angle,
            max_angle: lim.max_angle,
        };
        let mut err = vec![0 as std::ffi::c_char; 256];
        let c = unsafe {
            antisway_controller_new(
                text.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                m.control_period,
                limits,
                err.as_mut_ptr(),
                err.len(),
            )
        };
        assert!(!c.is_null(), "{file}");
        let through = antisway_sim::run(&m, &mut ThroughC(c), false).summary;
        let direct = antisway_sim::run(&m, native(file, &m).as_mut(), false).summary;
        assert_eq!(
            through.peak_offset_mm.to_bits(),
            direct.peak_offset_mm.to_bits(),
            "{file}"
        );
        assert_eq!(
            through.std_offset_mm.to_bits(),
            direct.std_offset_mm.to_bits(),
            "{file}"
        );
        assert_eq!(through.counters, direct.counters, "{file}");
    }
}

/// The link functions: what a C board encodes is, byte for byte, what the host's codec
/// encodes for the same message (so `antisway hil` decodes it), and what the host sends the
/// board decodes in C; damaged frames are refused by name.
#[test]
fn a_c_board_speaks_the_hosts_link() {
    use antisway_link::{Message, Status};
    let program = compile_c("link.c", "link");
    let run = Command::new(&program).args(link_args()).output().unwrap();
    assert!(run.status.success());
    let out = String::from_utf8(run.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines, expected_link_lines());
    // And the host decodes the board's telemetry frame back to its fields.
    let t = lines[2].strip_prefix("telemetry ").unwrap();
    let bytes: Vec<u8> = (0..t.len() / 2)
        .map(|i| u8::from_str_radix(&t[2 * i..2 * i + 2], 16).unwrap())
        .collect();
    let f = antisway_link::decode(&bytes[..bytes.len() - 1]).unwrap();
    assert_eq!(f.seq, 3);
    match f.message {
        Message::Telemetry(t) => assert_eq!((t.swing_angle, t.status), (0.001, Status(2))),
        m => panic!("{m:?}"),
    }
}

/// The shared library cargo built for this test run (for Python's ctypes): in the profile's
/// directory or among the dependencies (where cargo leaves it unhashed).
fn shared_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let profile = deps.parent().unwrap();
    [
        profile.join("libantisway_ffi.so"),
        deps.join("libantisway_ffi.so"),
    ]
    .into_iter()
    .find(|p| p.exists())
    .unwrap_or_else(|| {
        panic!(
            "no libantisway_ffi.so in {} or {}",
            profile.display(),
            deps.display()
        )
    })
}

/// Python's ctypes binding (python/antisway_ctl.py) steps the controller to the same bits as
/// the simulator's, through the same measurements (Python floats are IEEE doubles and the
/// sequence uses + − × ÷ only).
#[test]
fn python_steps_the_simulators_controller_bit_for_bit() {
    let script = r#"
import struct, sys
sys.path.insert(0, sys.argv[1])
from antisway_ctl import Controller
c = Controller(open(sys.argv[2]).read(), 0.001, (1.0, -1.0471975511965976, 1.0471975511965976),
               library=sys.argv[3])
bits = lambda x: struct.unpack('<Q', struct.pack('<d', x))[0]
for k in range(4000):
    if k == 3000:
        c.reset()
    phase = k % 800
    tri = phase / 400.0 if phase < 400 else (800 - phase) / 400.0
    offset = 0.0004 * (tri - 0.5) + (0.0002 if k >= 2000 else 0.0)
    rate = (0.0004 if phase < 400 else -0.0004) / 0.4
    d = float('nan') if k == 1500 else offset
    speed, fault = c.step(k * 0.001, 0.001, d, rate, 0.0001 * (k % 1000), (0.00005 * k, 0.05))
    g = c.gains()
    code = {None: 0, 'invalid measurement': 1, 'non-finite output': 2, 'missing plan': 3}[fault]
    if g is None:
        print('%d %016x %d' % (k, bits(speed), code))
    else:
        print('%d %016x %d %016x %016x %016x' % (k, bits(speed), code, bits(g[0]), bits(g[1]), bits(g[2])))
try:
    Controller('kind = "pid"\n[pid]\nkq = 1.0\n', 0.001, (1.0, -1.0, 1.0), library=sys.argv[3])
except ValueError as e:
    print('error', e)
"#;
    let m = model("paper-calm");
    for file in ["paper_pid.toml", "paper_fuzzy_pid.toml"] {
        let out = Command::new("python3")
            .arg("-c")
            .arg(script)
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("python"))
            .arg(repo().join("controllers").join(file))
            .arg(shared_library())
            .output()
            .expect("python3");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8(out.stdout).unwrap();
        let got: Vec<&str> = stdout.lines().collect();
        let want = expected_lines(native(file, &m).as_mut());
        // (The C program's first line, the version, is not printed here; the error, last, may
        // take several lines.)
        assert!(got.len() > 4000, "{file}: {} lines", got.len());
        assert_eq!(want.len(), 4001, "{file}");
        for (k, (g, w)) in got.iter().zip(&want[1..]).enumerate() {
            assert_eq!(g, w, "{file}, step {k}");
        }
        let error = got[4000..].join("\n");
        assert!(
            error.starts_with("error controller_toml:") && error.contains("unknown field `kq`"),
            "{error}"
        );
    }
}

/// `antisway_link_decode` takes one frame, with or without its 0: two glued frames are
/// refused (the second was lost without a word), idle fill is EMPTY (it was a CRC error), and
/// `antisway_link_error` tells an unknown code from "no error".
#[test]
fn link_decode_takes_one_frame_and_names_idle_fill() {
    use antisway_ffi::link::*;
    use std::ffi::CStr;
    let mut buf = [0u8; 128];
    let n = unsafe { antisway_link_encode_heartbeat(7, 99, buf.as_mut_ptr(), buf.len()) };
    assert!(n > 0);
    let frame = buf[..n as usize].to_vec();
    let mut out = AntiswayLinkMessage::default();
    let decode = |bytes: &[u8], out: &mut AntiswayLinkMessage| unsafe {
        antisway_link_decode(bytes.as_ptr(), bytes.len(), out)
    };
    assert_eq!(decode(&frame, &mut out), 0);
    assert_eq!((out.kind, out.seq), (LINK_HEARTBEAT, 7));
    let mut two = frame.clone();
    two.extend_from_slice(&frame);
    assert_eq!(decode(&two, &mut out), LINK_BAD_COBS);
    assert_eq!(decode(&[0], &mut out), LINK_EMPTY);
    assert_eq!(decode(&[], &mut out), LINK_EMPTY);
    let text = |code| {
        unsafe { CStr::from_ptr(antisway_link_error(code)) }
            .to_str()
            .unwrap()
    };
    assert!(
        text(LINK_EMPTY).starts_with("empty frame"),
        "{}",
        text(LINK_EMPTY)
    );
    assert_eq!(text(0), "no error");
    assert_eq!(text(1), "not an ANTISWAY_LINK_* code");
    assert_eq!(text(-9), "not an ANTISWAY_LINK_* code");
}
