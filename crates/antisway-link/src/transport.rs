//! Byte transports between host and board, behind one trait: a serial port (a real
//! USB/RS-232 line, or a pseudo-terminal in tests) and UDP (boards on a network, and
//! loopback tests). Both carry the COBS-framed byte stream of [`crate::codec`]; a UDP
//! datagram holds whole frames, so the same stream decoder serves both.

use serialport::SerialPort;
use std::io::{self, Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

/// Why a transport failed.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// The serial port could not be opened or configured.
    #[error("serial port {path}: {source}")]
    Serial {
        /// The port's path.
        path: String,
        /// What the OS said.
        #[source]
        source: serialport::Error,
    },
    /// Reading or writing failed.
    #[error("{what}: {source}")]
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
}

impl SerialTransport {
    /// Opens the serial port at `path` (8N1, no flow control, raw).
    pub fn open(path: &str, baud_rate: u32) -> Result<Self, TransportError> {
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
        })
    }

    /// Wraps an already open port, e.g. the master end of a pseudo-terminal pair.
    pub fn from_port(port: serialport::TTYPort, name: String) -> Self {
        SerialTransport { port, name }
    }

    /// Creates a pseudo-terminal pair: returns the transport on the master end, the slave
    /// end (keep it open: with no slave open the master reads fail) and the slave's path
    /// for the other process to open as if it were a serial device.
    pub fn pty_pair() -> Result<(Self, serialport::TTYPort, String), TransportError> {
        let (master, mut slave) =
            serialport::TTYPort::pair().map_err(|source| TransportError::Serial {
                path: "pseudo-terminal pair".to_string(),
                source,
            })?;
        // The other process must be able to open the slave too.
        slave
            .set_exclusive(false)
            .map_err(|source| TransportError::Serial {
                path: "pseudo-terminal slave".to_string(),
                source,
            })?;
        let path = slave
            .name()
            .ok_or_else(|| TransportError::Io {
                what: "pseudo-terminal slave has no name",
                source: io::Error::other("ptsname failed"),
            })?
            .to_string();
        let name = format!("pty master (slave {path})");
        Ok((SerialTransport::from_port(master, name), slave, path))
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, bytes: &[u8]) -> Result<(), TransportError> {
        self.port.write_all(bytes).map_err(io_err("serial write"))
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
            Err(e) => Err(TransportError::Io {
                what: "serial read",
                source: e,
            }),
        }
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
    last_timeout: Option<Duration>,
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
        Ok(UdpTransport {
            socket,
            peer: Some(board),
            learn_peer: false,
            last_timeout: None,
        })
    }

    /// Board side: listens at `addr` (port 0: any free port, see [`Self::local_addr`]).
    pub fn bind(addr: SocketAddr) -> Result<Self, TransportError> {
        let socket = UdpSocket::bind(addr).map_err(io_err("udp bind"))?;
        Ok(UdpTransport {
            socket,
            peer: None,
            learn_peer: true,
            last_timeout: None,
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
        if self.last_timeout != Some(timeout) {
            if timeout.is_zero() {
                self.socket
                    .set_nonblocking(true)
                    .map_err(io_err("udp set non-blocking"))?;
            } else {
                self.socket
                    .set_nonblocking(false)
                    .map_err(io_err("udp set blocking"))?;
                self.socket
                    .set_read_timeout(Some(timeout))
                    .map_err(io_err("udp set timeout"))?;
            }
            self.last_timeout = Some(timeout);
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

    fn describe(&self) -> String {
        match (self.socket.local_addr(), self.peer) {
            (Ok(l), Some(p)) => format!("udp {l} -> {p}"),
            (Ok(l), None) => format!("udp {l} (waiting for a host)"),
            _ => "udp".to_string(),
        }
    }
}
