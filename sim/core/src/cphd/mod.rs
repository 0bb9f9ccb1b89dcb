//! NGA CPHD 1.0.1 (Compensated Phase History Data) files of an acquisition: written by
//! `twin export cphd RUN_DIR --out FILE.cphd` ([`write`]), read by
//! `twin run SCENE --rig replay:FILE.cphd` ([`read`]). No CPHD crate exists; the layout
//! is [`layout`]'s, the XML follows the CPHD 1.0.1 XML schema (`CPHD_schema_V1.0.1`) and
//! is what sarpy's `sarpy.io.phase_history` and sarkit parse.
//!
//! # Coordinates
//! CPHD positions are ECF (Earth-centred, Earth-fixed, m). twin's data are near-field lab
//! data in its world frame W (m, z up); the file carries W's coordinates unchanged in the
//! ECF fields, and a file read back is taken to be in W too. The geodetic fields the
//! schema requires (`IARP/LLH`, `ImageAreaCornerPoints`) hold 0 (no Earth position).
//!
//! # What [`write`] writes
//! One channel (`"1"`), FX domain, SGN = -1, one vector per pulse in firing order,
//! `NumSamples` = the waveform's samples, `CF8` samples, no support arrays, no
//! compression. The signal is *compensated to the SRP* as the format defines: vector k's
//! sample n is `echo[k][n] · exp(+j 2π f_n τ_k)`, `f_n = SC0 + n SCSS`,
//! `τ_k = (|TxPos - SRP| + |RcvPos - SRP|) / c`, so a scatterer at the SRP has zero phase
//! and the phase of one at two-way delay τ is `SGN · f_n · (τ - τ_k)` cycles.
//!
//! | PVP (offset, words) | value |
//! |---|---|
//! | `TxTime` (0, 1) | the pulse's time stamp `times_s` (s from the first planned pulse) |
//! | `TxPos` (1, 3), `RcvPos` (8, 3) | measured Tx and Rx phase centres (`phase_centres.npy`, m) |
//! | `TxVel` (4, 3), `RcvVel` (11, 3) | their velocities by differences over the time stamps (m/s) |
//! | `RcvTime` (7, 1) | `TxTime + τ_k` (s) |
//! | `SRPPos` (14, 3) | the target centre (`plan.json` `target_center_m`), the same for all vectors |
//! | `aFDOP` (17, 1) | `-(ṙ_Tx + ṙ_Rx) / c`, ṙ the range rate to the SRP |
//! | `aFRR1`, `aFRR2` (18, 19) | 0 (the standard allows zero for all vectors) |
//! | `FX1`, `FX2` (20, 21) | first and last sample frequency (Hz) |
//! | `TOA1`, `TOA2` (22, 23) | `-τ_k`, `1/SCSS - τ_k`: the absolute delays 0..1/SCSS the samples hold, as ΔTOA (s) |
//! | `TDTropoSRP` (24, 1) | 0 (lab air) |
//! | `SC0`, `SCSS` (25, 26) | `start_frequency_hz`, `frequency_step_hz` (Hz) |
//! | `SIGNAL` (27, 1, I8) | 1 |
//!
//! XML: `CollectionID` (`CollectorName` = the rig, `CoreName` = the run folder's name,
//! MONOSTATIC, STRIPMAP, UNCLASSIFIED; `Parameter`s `twin.seed`, and for a partial
//! acquisition `twin.complete` = false and `twin.stop_reason`), `Global` (FX, SGN -1,
//! `CollectionStart` 1970-01-01T00:00:00Z as the time origin since runs keep no absolute
//! time, `TxTime1`/`TxTime2` the first and last time stamps clamped at 0, `FxBand`,
//! `TOASwath`), `SceneCoordinates` (IARP = SRP, planar surface with `uIAX` = world y and
//! `uIAY` = world z, `ImageArea` ± half the target size), `Data`, `Channel` (FX fixed, SRP
//! fixed, TOA not fixed, polarisation UNSPECIFIED, `FxC`, `FxBW`, `TOASaved` = 1/SCSS),
//! `PVP` (the table), `Dwell` (constant COD time = the reference vector's time, dwell =
//! the time span) and `ReferenceGeometry` (SRP; monostatic at the middle vector, the
//! mid-point of its phase centres: slant and ground range, Doppler cone, graze, incidence,
//! azimuth and slope angles computed with world z as up and world +y as north, clamped
//! into the schema's ranges; twist and layover angles are not modelled and written as 0).
//! That block is informative: twin's reader does not use it.
//!
//! # What [`read`] supports
//! CPHD 1.0.x (`CPHD/1.0`, `CPHD/1.0.1` headers); one channel; `DomainType` FX; SGN ±1;
//! `SignalArrayFormat` CF8, CI4 or CI2 (scaled by the `AmpSF` PVP when present);
//! no `SignalCompressionID`; any PVP layout the XML describes, of which `TxTime`,
//! `TxPos`, `RcvPos`, `SRPPos`, `SC0` and `SCSS` are used; every vector's `SIGNAL` (if
//! present) = 1; the same `SC0` and `SCSS` (within 1e-9 relative) and at least 2 samples
//! in every vector; finite values. Positions are taken as twin world coordinates (m),
//! TxTime as the pulse time stamp, the signal is de-compensated from each vector's SRP
//! (the inverse of the above; SGN = +1 is conjugated first), the waveform is
//! `SC0`, `SCSS · (NumSamples - 1)`. Support arrays, antenna patterns, TxRcv, noise levels
//! and the reference geometry are ignored. Anything else is refused with the file, the
//! element and the reason ([`CphdError`]).

mod layout;
mod read;
mod write;
mod xml_out;

pub use read::read;
pub use write::write;

use planner::Vec3;
use radar_model::{Complex32, SPEED_OF_LIGHT_MPS};
use std::f64::consts::TAU;
use std::path::PathBuf;

/// The one channel's identifier in files twin writes.
const CHANNEL: &str = "1";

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
fn srp_delay_s(p_WTx: &Vec3, p_WRx: &Vec3, p_WSrp: &Vec3) -> f64 {
    ((p_WTx - p_WSrp).norm() + (p_WRx - p_WSrp).norm()) / SPEED_OF_LIGHT_MPS
}

/// `s · exp(+j 2π cycles)`, the rotation computed in f64 from the fractional cycles.
fn rotate(s: Complex32, cycles: f64) -> Complex32 {
    let phase = TAU * (cycles - cycles.round());
    let (sin, cos) = phase.sin_cos();
    let (re, im) = (f64::from(s.re), f64::from(s.im));
    Complex32::new((re * cos - im * sin) as f32, (re * sin + im * cos) as f32)
}
