//! One RoboForth exchange at a time: send a command, read its reply within a timeout, and
//! turn every way it can go wrong into a [`HwError`] that names the command.

use crate::port::Port;
use crate::roboforth::{Reply, ReplyError, parse_reply};
use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

/// A hardware fault: every one ends a scan in the safe stop (exit code 3).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HwError {
    /// The port could not be opened or connected.
    #[error("cannot open {port}: {reason}")]
    Open {
        /// The port.
        port: String,
        /// Why.
        reason: String,
    },
    /// No complete reply within the timeout.
    #[error("the controller did not answer {command:?} within {timeout_s} s")]
    Timeout {
        /// The command.
        command: String,
        /// The timeout (s, controller time).
        timeout_s: f64,
    },
    /// The controller answered with an error.
    #[error("the controller refused {command:?}: {reply}")]
    ErrorReply {
        /// The command.
        command: String,
        /// Its reply.
        reply: String,
    },
    /// Bytes that are not a reply.
    #[error("garbled reply to {command:?}: {reason}")]
    Garbage {
        /// The command.
        command: String,
        /// What was wrong.
        reason: String,
    },
    /// The connection closed or failed.
    #[error("the controller disconnected during {command:?}: {reason}")]
    Disconnected {
        /// The command.
        command: String,
        /// The I/O error.
        reason: String,
    },
    /// A reply that parsed but does not say what it must.
    #[error("unexpected reply to {command:?}: {reason}")]
    Unexpected {
        /// The command.
        command: String,
        /// Why.
        reason: String,
    },
    /// A command would take a joint outside its soft limits.
    #[error(
        "{what}: joint {joint} to {value_deg:.3} deg, outside its soft limits [{lower_deg}, {upper_deg}] deg"
    )]
    OutOfLimit {
        /// What was about to be sent.
        what: String,
        /// The joint.
        joint: String,
        /// The value (deg).
        value_deg: f64,
        /// Lower limit (deg).
        lower_deg: f64,
        /// Upper limit (deg).
        upper_deg: f64,
    },
    /// A joint's motor and encoder counts disagree (missed steps).
    #[error(
        "missed steps on {joint} at t = {t_s:.2} s: motor {motor} and encoder {encoder} counts differ by {diff:.0} (limit {limit})"
    )]
    MissedSteps {
        /// The joint.
        joint: String,
        /// Scan time (s).
        t_s: f64,
        /// Motor counts.
        motor: i64,
        /// Encoder counts in motor units.
        encoder: i64,
        /// Their difference (motor counts).
        diff: f64,
        /// The configured limit.
        limit: f64,
    },
    /// A move outlasted its planned time.
    #[error(
        "{what} still moving after {elapsed_s:.2} s (planned {planned_s:.2} s, allowed {allowed_s:.2} s)"
    )]
    Overrun {
        /// The move.
        what: String,
        /// Its planned time (s).
        planned_s: f64,
        /// Time allowed (s).
        allowed_s: f64,
        /// Time elapsed (s).
        elapsed_s: f64,
    },
    /// The radar or the IMU failed.
    #[error("{device}: {reason}")]
    Device {
        /// "radar" or "IMU".
        device: &'static str,
        /// Why.
        reason: String,
    },
    /// The plan cannot be flown on this arm (before anything moved).
    #[error("the plan cannot be flown: {reason}")]
    Plan {
        /// Why.
        reason: String,
    },
}

/// The controller at the end of a port.
pub struct Controller {
    port: Box<dyn Port>,
    buf: Vec<u8>,
    /// Timeout of each exchange (wall time).
    pub reply_timeout: Duration,
    /// Every command sent and whether it succeeded, in order (for the log).
    pub log: Vec<(String, bool)>,
    /// The controller's clock runs this many times faster than the wall (timeouts are
    /// reported in controller seconds).
    pub time_scale: f64,
}

impl Controller {
    /// A controller on `port`, answering within `reply_timeout`.
    pub fn new(port: Box<dyn Port>, reply_timeout: Duration) -> Self {
        Self {
            port,
            buf: Vec::new(),
            reply_timeout,
            log: Vec::new(),
            time_scale: 1.0,
        }
    }

    /// Send `command` and read its reply within the reply timeout.
    pub fn exchange(&mut self, command: &str) -> Result<Reply, HwError> {
        self.exchange_within(command, self.reply_timeout)
    }

    /// Send `command` and read its reply within `timeout`; an error reply is an error.
    pub fn exchange_within(&mut self, command: &str, timeout: Duration) -> Result<Reply, HwError> {
        let r = self.exchange_raw(command, timeout, self.time_scale);
        self.log.push((command.to_string(), r.is_ok()));
        r
    }

    /// [`Self::exchange_within`] with a timeout in wall time that the time scale does not
    /// shrink (calibration, homing, the start of a route, which a virtual controller spends
    /// simulating).
    pub fn exchange_wall(&mut self, command: &str, timeout: Duration) -> Result<Reply, HwError> {
        let r = self.exchange_raw(command, timeout, 1.0);
        self.log.push((command.to_string(), r.is_ok()));
        r
    }

    fn exchange_raw(
        &mut self,
        command: &str,
        timeout: Duration,
        report_scale: f64,
    ) -> Result<Reply, HwError> {
        let gone = |e: std::io::Error| HwError::Disconnected {
            command: command.into(),
            reason: e.to_string(),
        };
        // Bytes left over from an earlier reply are stale.
        self.buf.clear();
        self.port
            .write_all(format!("{command}\r").as_bytes())
            .and_then(|_| self.port.flush())
            .map_err(gone)?;
        let deadline = Instant::now() + timeout;
        let mut chunk = [0u8; 1024];
        loop {
            match parse_reply(&self.buf, command) {
                // A late reply to an earlier command (it does not echo this one): skip.
                Ok(Some((reply, used))) if !reply.echoed => {
                    self.buf.drain(..used);
                    continue;
                }
                Ok(Some((reply, used))) => {
                    self.buf.drain(..used);
                    return match reply.ok {
                        true => Ok(reply),
                        false => Err(HwError::ErrorReply {
                            command: command.into(),
                            reply: reply.lines.join(" | "),
                        }),
                    };
                }
                Ok(None) => {}
                Err(e @ (ReplyError::Garbage { .. } | ReplyError::TooLong)) => {
                    return Err(HwError::Garbage {
                        command: command.into(),
                        reason: e.to_string(),
                    });
                }
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(HwError::Timeout {
                    command: command.into(),
                    timeout_s: timeout.as_secs_f64() * report_scale,
                });
            }
            self.port.set_read_timeout(left).map_err(gone)?;
            match self.port.read(&mut chunk) {
                Ok(0) => return Err(gone(std::io::Error::from(ErrorKind::UnexpectedEof))),
                Ok(n) => self.buf.extend_from_slice(&chunk[..n]),
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) => return Err(gone(e)),
            }
        }
    }
}
