//! Byte transports between host and board, behind one trait: a serial port (a real
//! USB/RS-232 line, or a pseudo-terminal in tests) and UDP (boards on a network, and
//! loopback tests). Both carry the COBS-framed byte stream of [`crate::codec`]; a UDP
//! datagram holds whole frames, so the same stream decoder serves both, ended at each
//! datagram's boundary ([`Transport::datagrams`]).

use serialport::SerialPort;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

/// Why a transport failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The serial port could not be opened or configured.
    #[error("serial port {path}")]
    Serial {
        /// The port's path.
        path: String,
        /// What the OS said.
        #[source]
        source: serialport::Error,
    },
    /// Reading or writing failed.
    #[error("{what}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// What the OS said.
        #[source]
        source: io::Error,
    },
    /// A UDP board has not heard from a host yet, so it does not know where to send.
    #[error("no peer yet: a UDP board answers only after it has heard from a host")]
    NoPeer,
}

/// A byte pipe to the other side.
pub trait Transport: Send {
    /// Sends bytes (whole frames).
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError>;
    /// Receives what has arrived, waiting at most `timeout` for the first byte;
    /// `Ok(0)` when nothing came.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError>;
    /// Whether `send` can deliver yet (a UDP board learns its peer from the first datagram).
    fn has_peer(&self) -> bool {
        true
    }
    /// Whether each `recv` returns exactly one datagram of whole frames (UDP) rather than
    /// a piece of a byte stream (serial): the receiver then ends the datagram with
    /// [`crate::codec::FrameDecoder::end_of_datagram`], so an unterminated stray datagram
    /// cannot spoil the next one.
    fn datagrams(&self) -> bool {
        false
    }
    /// Frames dropped because the output buffer was full.
    fn tx_dropped(&self) -> u64 {
        0
    }
    /// Says what this is, for logs ("serial /dev/ttyUSB0 @ 115200", "udp 127.0.0.1:5000").
    fn describe(&self) -> String;
}

fn io_err(what: &'static str) -> impl FnOnce(io::Error) -> TransportError {
    move |source| TransportError::Io { what, source }
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

/// A serial port (or one end of a pseudo-terminal).
pub struct SerialTransport {
    port: serialport::TTYPort,
    name: String,
    /// The master end of a pseudo-terminal: a hang-up there means "no host has the
    /// slave open right now", not a broken device.
    pty_master: bool,
    /// Frames not sent because the output buffer was full.
    pub tx_dropped: u64,
}

impl SerialTransport {
    /// Opens the serial port at `path` (8N1, no flow control, raw).
    pub fn open(path: &str, baud_rate: u32) -> Result<Self, TransportError> {
        if baud_rate == 0 {
            // B0 is not a speed: it hangs the line up.
            return Err(TransportError::Serial {
                path: path.to_string(),
                source: serialport::Error::new(
                    serialport::ErrorKind::InvalidInput,
                    "baud rate 0: must be positive (0 means hang up the line)",
                ),
            });
        }
        let port = serialport::new(path, baud_rate)
            .timeout(Duration::from_millis(1))
            .open_native()
            .map_err(|source| TransportError::Serial {
                path: path.to_string(),
                source,
            })?;
        Ok(SerialTransport {
            port,
            name: format!("serial {path} @ {baud_rate} baud"),
            pty_master: false,
            tx_dropped: 0,
        })
    }

    /// Wraps an already open port, e.g. the master end of a pseudo-terminal pair.
    pub fn from_port(port: serialport::TTYPort, name: String) -> Self {
        SerialTransport {
            port,
            name,
            pty_master: false,
            tx_dropped: 0,
        }
    }

    /// Creates a pseudo-terminal pair: returns the transport on the master end, the slave
    /// end (keep it open: with no slave open the master reads fail) and the slave's path
    /// for the other process to open as if it were a serial device.
    pub fn pty_pair() -> Result<(Self, serialport::TTYPort, String), TransportError> {
        let (master, slave) =
            serialport::TTYPort::pair().map_err(|source| TransportError::Serial {
                path: "pseudo-terminal pair".to_string(),
                source,
            })?;
        // The slave is opened without TIOCEXCL or flock, so another process can open it
        // by path (and take the exclusive lock itself, as a host does).
        let path = slave
            .name()
            .ok_or_else(|| TransportError::Io {
                what: "pseudo-terminal slave has no name",
                source: io::Error::other("ptsname failed"),
            })?
            .to_string();
        let name = format!("pty master (slave {path})");
        let mut t = SerialTransport::from_port(master, name);
        t.pty_master = true;
        Ok((t, slave, path))
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        // Never block a real-time loop on a full output buffer (nobody reading the other
        // end of a pty, a saturated line): the frame is dropped, as on a lossy link; the
        // receiver's sequence numbers count it, and a partly written frame is refused
        // there by its CRC and resynchronised at the next zero.
        self.port
            .set_timeout(Duration::ZERO)
            .map_err(|source| TransportError::Serial {
                path: self.name.clone(),
                source,
            })?;
        match self.port.write_all(bytes) {
            Ok(()) => Ok(()),
            Err(e) if is_timeout(&e) => {
                self.tx_dropped += 1;
                Ok(())
            }
            Err(e) => Err(TransportError::Io {
                what: "serial write",
                source: e,
            }),
        }
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        self.port
            .set_timeout(timeout)
            .map_err(|source| TransportError::Serial {
                path: self.name.clone(),
                source,
            })?;
        match self.port.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if is_timeout(&e) => Ok(0),
            Err(e) if self.pty_master && e.kind() == io::ErrorKind::BrokenPipe => {
                std::thread::sleep(timeout);
                Ok(0)
            }
            Err(e) => Err(TransportError::Io {
                what: "serial read",
                source: e,
            }),
        }
    }

    fn tx_dropped(&self) -> u64 {
        self.tx_dropped
    }

    fn describe(&self) -> String {
        self.name.clone()
    }
}

/// UDP: a host sends to a fixed board address; a board answers whoever spoke last.
pub struct UdpTransport {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    learn_peer: bool,
}

/// Waits until `fd` is readable or `timeout` passes. ppoll, not SO_RCVTIMEO: the socket
/// timeout counts in scheduler ticks (4 ms here), far too coarse for a 1 kHz loop.
fn wait_readable(fd: std::os::fd::BorrowedFd<'_>, timeout: Duration) -> io::Result<bool> {
    use nix::poll::{ppoll, PollFd, PollFlags};
    let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
    let spec = nix::sys::time::TimeSpec::from_duration(timeout);
    match ppoll(&mut fds, Some(spec), None) {
        Ok(n) => Ok(n > 0),
        Err(nix::errno::Errno::EINTR) => Ok(false),
        Err(e) => Err(io::Error::from(e)),
    }
}

impl UdpTransport {
    /// Host side: an ephemeral local port talking to the board at `board`.
    pub fn connect(board: SocketAddr) -> Result<Self, TransportError> {
        let local: SocketAddr = if board.is_ipv4() {
            "0.0.0.0:0".parse().expect("literal address")
        } else {
            "[::]:0".parse().expect("literal address")
        };
        let socket = UdpSocket::bind(local).map_err(io_err("udp bind"))?;
        socket
            .set_nonblocking(true)
            .map_err(io_err("udp set non-blocking"))?;
        Ok(UdpTransport {
            socket,
            peer: Some(board),
            learn_peer: false,
        })
    }

    /// Board side: listens at `addr` (port 0: any free port, see [`Self::local_addr`]).
    pub fn bind(addr: SocketAddr) -> Result<Self, TransportError> {
        let socket = UdpSocket::bind(addr).map_err(io_err("udp bind"))?;
        socket
            .set_nonblocking(true)
            .map_err(io_err("udp set non-blocking"))?;
        Ok(UdpTransport {
            socket,
            peer: None,
            learn_peer: true,
        })
    }

    /// The bound local address.
    pub fn local_addr(&self) -> Result<SocketAddr, TransportError> {
        self.socket
            .local_addr()
            .map_err(io_err("udp local address"))
    }
}

impl Transport for UdpTransport {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        let peer = self.peer.ok_or(TransportError::NoPeer)?;
        match self.socket.send_to(bytes, peer) {
            Ok(_) => Ok(()),
            // A host not yet (or no longer) listening: the datagram is lost, as on a network.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(TransportError::Io {
                what: "udp send",
                source: e,
            }),
        }
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, TransportError> {
        use std::os::fd::AsFd;
        if !timeout.is_zero()
            && !wait_readable(self.socket.as_fd(), timeout).map_err(io_err("udp poll"))?
        {
            return Ok(0);
        }
        match self.socket.recv_from(buf) {
            Ok((n, from)) => {
                if self.learn_peer {
                    self.peer = Some(from);
                } else if Some(from) != self.peer {
                    // Not from our board: ignore rather than mix streams.
                    return Ok(0);
                }
                Ok(n)
            }
            Err(e) if is_timeout(&e) || e.kind() == io::ErrorKind::ConnectionRefused => Ok(0),
            Err(e) => Err(TransportError::Io {
                what: "udp receive",
                source: e,
            }),
        }
    }

    fn has_peer(&self) -> bool {
        self.peer.is_some()
    }

    fn datagrams(&self) -> bool {
        true
    }

    fn describe(&self) -> String {
        match (self.socket.local_addr(), self.peer) {
            (Ok(l), Some(p)) => format!("udp {l} -> {p}"),
            (Ok(l), None) => format!("udp {l} (waiting for a host)"),
            _ => "udp".to_string(),
        }
    }
}
