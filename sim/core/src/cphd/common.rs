//! What the reader and the writer share: the error type, the channel's name and the SRP
//! compensation.

use planner::Vec3;
use radar_model::{Complex32, SPEED_OF_LIGHT_MPS};
use std::f64::consts::TAU;
use std::path::PathBuf;

/// The one channel's identifier in files twin writes.
pub(super) const CHANNEL: &str = "1";

/// Why a CPHD file cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum CphdError {
    /// The header or a block's framing is wrong (not CPHD, truncated, garbage).
    #[error("{}: {reason}", file.display())]
    BadHeader {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// An XML element or a per-vector value is missing or wrong.
    #[error("{}: {field}: {reason}", file.display())]
    BadField {
        /// The file.
        file: PathBuf,
        /// The element path (`Data/SignalArrayFormat`) or PVP (`PVP/TxPos`, vector k).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// Valid CPHD that twin does not image (see the module docs for what it supports).
    #[error("{}: {field}: {reason} (twin reads FX-domain, single-channel CPHD 1.0.x; see the README)", file.display())]
    Unsupported {
        /// The file.
        file: PathBuf,
        /// The element.
        field: String,
        /// What it holds.
        reason: String,
    },
    /// Reading or writing the file failed.
    #[error("{}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl CphdError {
    /// True for bad input (everything but a failed write).
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, CphdError::Io { source, .. } if source.kind() != std::io::ErrorKind::NotFound)
    }
}

/// Two-way delay from Tx via the SRP to Rx (s).
pub(super) fn srp_delay_s(p_WTx: &Vec3, p_WRx: &Vec3, p_WSrp: &Vec3) -> f64 {
    ((p_WTx - p_WSrp).norm() + (p_WRx - p_WSrp).norm()) / SPEED_OF_LIGHT_MPS
}

/// `s · exp(+j 2π cycles)`, the rotation computed in f64 from the fractional cycles.
pub(super) fn rotate(s: Complex32, cycles: f64) -> Complex32 {
    let phase = TAU * (cycles - cycles.round());
    let (sin, cos) = phase.sin_cos();
    let (re, im) = (f64::from(s.re), f64::from(s.im));
    Complex32::new((re * cos - im * sin) as f32, (re * sin + im * cos) as f32)
}
