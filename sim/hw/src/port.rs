//! Where the controller is: a serial device (19200 baud 8N1, the R17's default) or a TCP
//! socket (a serial-to-TCP bridge, or the virtual R17).

use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::path::PathBuf;
use std::time::Duration;

/// The R17 controller's serial settings: 19200 baud, 8 data bits, no parity, 1 stop bit.
pub const R17_BAUD: u32 = 19_200;

/// A controller address as `--rig r17:PORT` gives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PortSpec {
    /// A serial device (`/dev/ttyUSB0`, a pty).
    Serial(PathBuf),
    /// A TCP socket `host:port`.
    Tcp {
        /// Host name or address.
        host: String,
        /// Port.
        port: u16,
    },
}

impl PortSpec {
    /// Parse `tcp://HOST:PORT` or a device path; the reason when it is neither.
    pub fn parse(s: &str) -> Result<Self, String> {
        if let Some(rest) = s.strip_prefix("tcp://") {
            let (host, port) = rest
                .rsplit_once(':')
                .ok_or_else(|| format!("{s:?}: expected tcp://HOST:PORT"))?;
            let port: u16 = port
                .parse()
                .map_err(|_| format!("{s:?}: {port:?} is not a port number"))?;
            if host.is_empty() {
                return Err(format!("{s:?}: no host"));
            }
            return Ok(Self::Tcp {
                host: host.into(),
                port,
            });
        }
        if s.is_empty() {
            return Err("an empty port: expected a serial device or tcp://HOST:PORT".into());
        }
        Ok(Self::Serial(PathBuf::from(s)))
    }

    /// The same host at `port + offset` (the radar and IMU beside a TCP controller).
    pub fn beside(&self, offset: u16) -> Option<Self> {
        match self {
            Self::Tcp { host, port } => Some(Self::Tcp {
                host: host.clone(),
                port: port.checked_add(offset)?,
            }),
            Self::Serial(_) => None,
        }
    }
}

impl std::fmt::Display for PortSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Serial(p) => write!(f, "{}", p.display()),
            Self::Tcp { host, port } => write!(f, "tcp://{host}:{port}"),
        }
    }
}

/// A byte stream with a read timeout.
pub trait Port: Read + Write + Send {
    /// Set how long a read may wait.
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()>;
}

impl Port for TcpStream {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        TcpStream::set_read_timeout(self, Some(timeout.max(Duration::from_micros(1))))
    }
}

struct Serial(Box<dyn serialport::SerialPort>);

impl Read for Serial {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0.read(buf)
    }
}

impl Write for Serial {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}

impl Port for Serial {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.0.set_timeout(timeout).map_err(io::Error::other)
    }
}

/// Open a TCP connection to `host:port` within `timeout`.
pub fn connect_tcp(host: &str, port: u16, timeout: Duration) -> io::Result<TcpStream> {
    let mut last = io::Error::new(io::ErrorKind::NotFound, format!("{host}: no address"));
    for addr in (host, port).to_socket_addrs()? {
        match TcpStream::connect_timeout(&addr, timeout) {
            Ok(s) => {
                s.set_nodelay(true)?;
                return Ok(s);
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}

/// Open the controller's port.
pub fn open_port(spec: &PortSpec, timeout: Duration) -> io::Result<Box<dyn Port>> {
    match spec {
        PortSpec::Tcp { host, port } => Ok(Box::new(connect_tcp(host, *port, timeout)?)),
        PortSpec::Serial(path) => {
            let p = serialport::new(path.to_string_lossy(), R17_BAUD)
                .data_bits(serialport::DataBits::Eight)
                .parity(serialport::Parity::None)
                .stop_bits(serialport::StopBits::One)
                .flow_control(serialport::FlowControl::None)
                .timeout(timeout)
                .open()
                .map_err(io::Error::other)?;
            Ok(Box::new(Serial(p)))
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn ports_parse() {
        assert_eq!(
            PortSpec::parse("tcp://localhost:7000").unwrap(),
            PortSpec::Tcp {
                host: "localhost".into(),
                port: 7000
            }
        );
        assert_eq!(
            PortSpec::parse("/dev/ttyUSB0").unwrap(),
            PortSpec::Serial("/dev/ttyUSB0".into())
        );
        assert!(PortSpec::parse("tcp://localhost").is_err());
        assert!(PortSpec::parse("tcp://:7").is_err());
        assert!(PortSpec::parse("tcp://h:99999").is_err());
        let t = PortSpec::parse("tcp://h:7000").unwrap();
        assert_eq!(t.beside(2).unwrap().to_string(), "tcp://h:7002");
    }
}
