//! `antisway board-sim` option checks: each bad value is refused before a port is opened,
//! naming the option and the fix. Every run listens on `--udp 127.0.0.1:0` with a short
//! `--wait-for-host`, so a value that is (wrongly) accepted ends in "no host said hello"
//! within a fraction of a second instead of leaving a board waiting.
mod common;
use common::antisway;

const UDP: [&str; 4] = ["--udp", "127.0.0.1:0", "--wait-for-host", "0.3"];

/// `board-sim --udp 127.0.0.1:0 --wait-for-host 0.3 ARGS…`: (success, stdout, stderr).
fn board_sim(args: &[&str]) -> (bool, String, String) {
    let mut all = vec!["board-sim"];
    all.extend_from_slice(&UDP);
    all.extend_from_slice(args);
    antisway(&all)
}

/// `args` are refused before the board listens (no "board-sim: udp ADDR" line), with a
/// message holding every one of `want`; returns the message.
fn refused(args: &[&str], want: &[&str]) -> String {
    let (ok, out, err) = board_sim(args);
    assert!(!ok, "{args:?} was accepted: {err}");
    assert!(
        !out.contains("udp"),
        "{args:?} opened the port first: {out}"
    );
    assert!(!err.contains("no host said hello"), "{args:?}: {err}");
    for w in want {
        assert!(err.contains(w), "{args:?}: no {w:?} in: {err}");
    }
    err
}

/// `args` pass every check: the board listens and gives up for want of a host.
fn accepted(args: &[&str]) {
    let (ok, out, err) = board_sim(args);
    assert!(
        !ok && out.contains("board-sim: udp"),
        "{args:?}: {out}{err}"
    );
    assert!(err.contains("no host said hello"), "{args:?}: {err}");
}

#[test]
fn fault_times_after_the_run_are_refused() {
    for args in [
        &["--pause-at", "1e9", "--pause-ms", "10"][..],
        &["--pause-at", "1e308", "--pause-ms", "10"],
        &["--stop-answering-at", "1e9"],
    ] {
        let err = refused(args, &[args[0], "41.05 s", "the scenario's duration"]);
        assert!(err.contains(&format!("{} {}:", args[0], args[1])), "{err}");
    }
    refused(
        &["--duration", "2", "--stop-answering-at", "3"],
        &["--stop-answering-at 3", "ends at 2 s", "(--duration)"],
    );
    // A pause that no tick falls into (ticks every 10 ms at 100 Hz) silences nothing.
    refused(
        &["--rate", "100", "--pause-at", "1.003", "--pause-ms", "5"],
        &["--pause-at 1.003 --pause-ms 5", "--pause-at 1.01"],
    );
    // At the very end the pause still silences the "finished" telemetry; one that
    // reaches the next tick silences that tick.
    accepted(&["--pause-at", "41.05", "--pause-ms", "10"]);
    accepted(&["--rate", "100", "--pause-at", "1.003", "--pause-ms", "8"]);
}

#[test]
fn a_duration_under_one_tick_or_between_ticks_names_the_option() {
    // Shorter than one control period, however short (1e-320 ran 0 periods).
    for d in ["1e-320", "1e-6", "0.004"] {
        let err = refused(
            &["--duration", d],
            &[
                &format!("--duration {d} s is shorter than one control period"),
                "0.01 s at --rate 100 Hz",
                "use e.g. --duration 0.01",
            ],
        );
        assert!(!err.contains("`duration`"), "{err}");
    }
    // Between two whole numbers of ticks: a suggestion that is itself accepted.
    let err = refused(
        &["--duration", "0.015"],
        &[
            "--duration 0.015 s is not a whole number of control periods",
            "use e.g. --duration 0.02",
        ],
    );
    assert!(
        !err.contains("`duration`") && !err.contains("e.g. 0 s"),
        "{err}"
    );
    refused(
        &["--duration", "1e300"],
        &["--duration 1e300 s", "1e8", "use e.g. --duration 1e6"],
    );
    // The scenario's own 41.05 s at a rate it is no whole number of ticks of.
    refused(
        &["--rate", "7", "--watchdog-ms", "200"],
        &[
            "the scenario's duration 41.05 s",
            "--rate 7 Hz",
            "--duration 41",
        ],
    );
}

#[test]
fn an_unwritable_summary_is_refused_before_the_run() {
    refused(
        &["--summary", "/proc/x/summary.json"],
        &["--summary /proc/x/summary.json"],
    );
    // A run that fails (no host) leaves no summary it made behind, and an existing one
    // as it was.
    let d = common::fresh_tmp("board-sim-cli", "summary");
    std::fs::create_dir_all(&d).unwrap();
    let new = d.join("new.json");
    let (ok, _, err) = board_sim(&["--summary", new.to_str().unwrap()]);
    assert!(!ok && err.contains("no host said hello"), "{err}");
    assert!(!new.exists(), "a failed run left {}", new.display());
    let old = d.join("old.json");
    std::fs::write(&old, "{\"before\": true}").unwrap();
    let (ok, _, err) = board_sim(&["--summary", old.to_str().unwrap()]);
    assert!(!ok && err.contains("no host said hello"), "{err}");
    assert_eq!(std::fs::read_to_string(&old).unwrap(), "{\"before\": true}");
}

#[test]
fn a_baud_rate_without_a_serial_line_is_refused() {
    for b in ["1", "4294967295", "115200"] {
        refused(
            &["--baud", b],
            &[&format!("--baud {b} with --udp"), "drop --baud"],
        );
    }
    let (ok, _, err) = antisway(&["board-sim", "--pty", "--baud", "9600"]);
    assert!(!ok && err.contains("--baud 9600 with --pty"), "{err}");
    // --baud 0 is still named as such.
    let (ok, _, err) = antisway(&["board-sim", "--pty", "--baud", "0"]);
    assert!(
        !ok && err.contains("--baud 0: must be a positive baud rate"),
        "{err}"
    );
}

#[test]
fn the_rate_and_telemetry_period_are_checked_before_the_watchdog() {
    for r in ["0.001", "1e-320", "0.5", "1e308", "20000"] {
        let err = refused(&["--rate", r], &[&format!("--rate {r}:"), "1–10000 Hz"]);
        assert!(
            !err.contains("--watchdog-ms") && !err.contains("inf"),
            "{err}"
        );
    }
    let err = refused(
        &["--telemetry-every", "4294967295"],
        &[
            "--telemetry-every 4294967295:",
            "4.294967295e7 s",
            "at most 5999 ticks",
        ],
    );
    assert!(!err.contains("--watchdog-ms 100:"), "{err}");
    // When the watchdog is what is too short, it is named.
    refused(
        &["--telemetry-every", "20"],
        &["--watchdog-ms 100: must be longer than one telemetry period (200.0 ms"],
    );
}

#[test]
fn a_port_or_address_that_cannot_be_one_says_what_is_expected() {
    let d = common::fresh_tmp("board-sim-cli", "port");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("not-a-tty");
    std::fs::write(&file, "").unwrap();
    for (p, what) in [
        (
            file.to_str().unwrap(),
            "a regular file, not a serial device",
        ),
        ("/dev/null", "a character device that is not a terminal"),
        (d.to_str().unwrap(), "a directory, not a serial device"),
    ] {
        let (ok, out, err) = antisway(&["board-sim", "--port", p, "--wait-for-host", "0.3"]);
        assert!(!ok && out.is_empty(), "{p}: {out}{err}");
        assert!(
            err.contains(&format!("--port {p}: {what}")) && err.contains("/dev/pts/N"),
            "{p}: {err}"
        );
        assert!(!err.contains("typewriter"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&d);
    for (a, why) in [
        ("localhost:0", "`localhost` is not an IP address"),
        ("0.0.0.0:99999", "port 99999 is beyond 65535"),
        ("127.0.0.1", "no port"),
    ] {
        let (ok, _, err) = antisway(&["board-sim", "--udp", a, "--wait-for-host", "0.3"]);
        assert!(!ok, "{a}: {err}");
        assert!(
            err.contains("--udp")
                && err.contains(why)
                && err.contains("IP:PORT, e.g. 127.0.0.1:9000"),
            "{a}: {err}"
        );
    }
}

#[test]
fn huge_and_tiny_numbers_are_written_in_e_notation() {
    for (args, want) in [
        (&["--corrupt-pct", "1e308"][..], "--corrupt-pct 1e308:"),
        (&["--drop-pct=-1e-320"], "--drop-pct -1e-320:"),
        (&["--rate", "1e-320"], "--rate 1e-320:"),
        (&["--watchdog-ms=-1e308"], "--watchdog-ms -1e308:"),
        (&["--answer-budget", "1e300"], "--answer-budget 1e300:"),
        (
            &["--stop-answering-at=-1e300"],
            "--stop-answering-at -1e300:",
        ),
    ] {
        let err = refused(args, &[want]);
        assert!(
            err.lines().all(|l| l.len() < 400),
            "{args:?}: a line of hundreds of digits: {err}"
        );
    }
    let (ok, _, err) = antisway(&[
        "board-sim",
        "--udp",
        "127.0.0.1:0",
        "--wait-for-host",
        "1e300",
    ]);
    assert!(!ok && err.contains("--wait-for-host 1e300:"), "{err}");
}

/// The host side (`hil`, `pil`) says the same of a --port that is no serial device and a
/// --udp that is no IP:PORT (the OS's "Not a typewriter"; "invalid socket address syntax").
#[test]
fn the_hosts_say_what_port_and_address_they_expect_too() {
    let d = common::fresh_tmp("board-sim-cli", "host-port");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("not-a-tty");
    std::fs::write(&file, "").unwrap();
    let f = file.to_str().unwrap();
    for cmd in ["hil", "pil"] {
        let (ok, _, err) = antisway(&[cmd, "--port", f]);
        assert!(!ok, "{cmd}: {err}");
        assert!(
            err.contains(&format!("--port {f}: a regular file, not a serial device"))
                && !err.contains("typewriter"),
            "{cmd}: {err}"
        );
    }
    let (ok, _, err) = antisway(&["hil", "--udp", "localhost:9000"]);
    assert!(
        !ok && err.contains("`localhost` is not an IP address"),
        "{err}"
    );
}

/// pil's own options: --firmware needs --qemu (it was ignored), --board-args takes no run's
/// options (they were ignored), a --timeout-ms beyond ten minutes is refused (extra digits
/// waited forever on a silent board), and --out is made before the board is reached.
#[test]
fn pil_refuses_what_it_would_ignore_or_wait_forever_on() {
    for (args, says) in [
        (
            &["pil", "--firmware", "x.elf", "--port", "/dev/null"][..],
            "--qemu",
        ),
        (
            &["pil", "--board-args", "--controller", "bogus"][..],
            "--controller: --board-args only prints",
        ),
        (
            &[
                "pil",
                "--port",
                "/dev/null",
                "--timeout-ms",
                "18446744073709551615",
            ][..],
            "at most 600000 ms",
        ),
        (
            &[
                "pil",
                "--port",
                "/nonexistent",
                "--out",
                "/proc/antisway-pil",
            ][..],
            "creating /proc/antisway-pil",
        ),
    ] {
        let (ok, _, err) = antisway(args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
    }
}

/// hil's own options: --baud with --udp is refused (it was ignored, and the no-hello message
/// then blamed the baud rate), one file for --log and --summary is refused, an unwritable
/// --summary is found before the board is reached (its error replaced the run's outcome), a
/// sub-nanosecond timeout is named (it became "hello timeout 0 ms"), and huge numbers are in
/// e-notation.
#[test]
fn hil_refuses_what_it_would_ignore_and_checks_its_outputs_first() {
    let d = common::fresh_tmp("board-sim-cli", "hil-options");
    std::fs::create_dir_all(&d).unwrap();
    let same = d.join("same.csv");
    let same = same.to_str().unwrap();
    let host = [
        "hil",
        "--udp",
        "127.0.0.1:9",
        "--hello-timeout-ms",
        "200",
        "--quiet",
    ];
    for (extra, says) in [
        (&["--baud", "9600"][..], "--baud 9600 with --udp"),
        (
            &["--log", same, "--summary", same][..],
            "--log and --summary both name",
        ),
        (
            &["--summary", "/proc/antisway-hil.json"][..],
            "--summary /proc/antisway-hil.json: cannot write",
        ),
        (&["--stale-ms", "1e-320"][..], "1e-320"),
        (
            &["--rate", "1e308"][..],
            "--rate 1e308: must be within 1–1000 Hz",
        ),
        (
            &["--resume-ramp-ms", "1e-7"][..],
            "--resume-ramp-ms 1e-7: shorter than the clock's 1 ns resolution",
        ),
    ] {
        let mut args = host.to_vec();
        args.extend_from_slice(extra);
        let (ok, _, err) = antisway(&args);
        assert!(!ok && err.contains(says), "{extra:?}: {err}");
        assert!(err.len() < 600, "{err}");
    }
    // Without the bad options: the board is not there, and the message does not blame a baud
    // rate on UDP.
    let (ok, _, err) = antisway(&host);
    assert!(
        !ok && err.contains("check --udp and") && !err.contains("baud"),
        "{err}"
    );
}

/// hil refuses --set of what its own options give (the edits were accepted and changed
/// nothing: `--set integration.control_rate=200` still ran at --rate's 100 Hz).
#[test]
fn hil_refuses_scenario_edits_its_options_replace() {
    for (set, says) in [
        ("integration.control_rate=200", "from --rate"),
        ("duration=1", "from --duration"),
        ("controller.kind=\"adrc\"", "from --controller"),
    ] {
        let (ok, _, err) = antisway(&["hil", "--udp", "127.0.0.1:9", "--set", set]);
        assert!(!ok && err.contains(says), "{set}: {err}");
    }
    let (ok, _, err) = antisway(&[
        "hil",
        "--udp",
        "127.0.0.1:9",
        "--controller-file",
        "controllers",
    ]);
    assert!(
        !ok && err.contains("--controller-file controllers: is a directory"),
        "{err}"
    );
    // What hil does not use at all is noted (the board's own sensor measures β); the run
    // goes on (here to no board, which fails after the note).
    for set in ["sensor.noise_std=0.001", "seed=3", "sensor.'bias'=0.01"] {
        let (_, _, err) = antisway(&[
            "hil",
            "--udp",
            "127.0.0.1:9",
            "--hello-timeout-ms",
            "50",
            "--set",
            set,
        ]);
        assert!(
            err.contains(&format!(
                "note: --set {set}: hil does not use it (the board's own sensor measures β)"
            )),
            "{set}: {err}"
        );
    }
}
