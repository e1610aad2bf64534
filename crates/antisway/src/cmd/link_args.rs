//! What the link commands (`board-sim`, `hil`, `pil`) share about where the other end is:
//! the `--udp` address and the `--port` device, with what is wrong said in words (the
//! standard library's "invalid socket address syntax" and the OS's "Not a typewriter" name
//! neither the option nor the form it wants).
use std::fs::OpenOptions;
use std::io::IsTerminal;
use std::net::SocketAddr;

use antisway_link::transport::SerialTransport;

/// `--udp`: an IP:PORT socket address, with what is wrong said in words.
pub fn udp_address(s: &str) -> Result<SocketAddr, String> {
    if let Ok(a) = s.parse() {
        return Ok(a);
    }
    let form =
        "expected IP:PORT, e.g. 127.0.0.1:9000 or [::1]:9000 (port 0–65535; 0 picks a free one)";
    let why = match s.rsplit_once(':') {
        None => "no port".to_string(),
        Some((_, port)) if port.parse::<u16>().is_err() => {
            if !port.is_empty() && port.bytes().all(|b| b.is_ascii_digit()) {
                format!("port {port} is beyond 65535")
            } else {
                format!("`{port}` is not a port number")
            }
        }
        Some((host, _)) => {
            format!("`{host}` is not an IP address (host names are not looked up: for localhost give 127.0.0.1)")
        }
    };
    Err(format!("{why}; {form}"))
}

/// `--port PATH`: why the path cannot be a serial device (a regular file would only get
/// the OS's "Not a typewriter"); `None`: it may be one (opening it says if it cannot).
fn not_a_serial_device(path: &str) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = match std::fs::metadata(path) {
        Ok(m) => m.file_type(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Some("no such device"),
        Err(_) => return None,
    };
    if t.is_char_device() {
        None
    } else if t.is_file() {
        Some("a regular file, not a serial device")
    } else if t.is_dir() {
        Some("a directory, not a serial device")
    } else if t.is_fifo() {
        Some("a named pipe, not a serial device")
    } else if t.is_socket() {
        Some("a socket, not a serial device")
    } else if t.is_block_device() {
        Some("a block device, not a serial device")
    } else {
        Some("not a serial device")
    }
}

/// The serial device of `--port`, saying so when the path is not one.
/// `hint` ends the refusal with what else this command offers (e.g. board-sim's `--pty`).
pub fn open_serial(path: &str, baud: u32, hint: &str) -> anyhow::Result<SerialTransport> {
    use std::os::unix::fs::OpenOptionsExt;
    let refuse = |kind: &str| {
        anyhow::anyhow!(
            "--port {path}: {kind}; give a serial line (/dev/ttyUSB0, \
             /dev/ttyACM0, /dev/ttyS0, …) or a pseudo-terminal (/dev/pts/N, e.g. one end of a \
             `socat -d -d pty,raw,echo=0 pty,raw,echo=0` pair){}{hint}",
            if hint.is_empty() { "" } else { ", " }
        )
    };
    if let Some(kind) = not_a_serial_device(path) {
        return Err(refuse(kind));
    }
    SerialTransport::open(path, baud).map_err(|e| {
        // A character device that is no terminal (/dev/null): only after the open failed,
        // so that a real line is opened once (opening toggles DTR, which resets some boards).
        let no_tty = OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
            .open(path)
            .is_ok_and(|f| !f.is_terminal());
        if no_tty {
            refuse("a character device that is not a terminal, not a serial device")
        } else {
            anyhow::Error::from(e)
        }
    })
}
