//! The radar and head-IMU TCP protocols, both ways (the adapter is the client; a lab's
//! bridge, `examples/radar_bridge.py`, or the virtual R17 is the server).
//!
//! # Radar (the controller's port + 1 by default)
//! Control lines, ASCII, `\n`-terminated, each answered by `OK` or `ERR <reason>`:
//! - `CONFIG <start_frequency_hz> <bandwidth_hz> <samples> <prf_hz>`: the band and
//!   the sweep; a radar that cannot deliver it answers `ERR`.
//! - `TRIGGERS <n>` then n lines `<t_s>`: arm the trigger at these times (s, on the scan's
//!   clock: 0 when the controller's `RUN` is acknowledged). Or `FREERUN`: sweep at the PRF
//!   from 0 until the scan ends.
//! - `START`: after `OK`, the radar sends sweeps as binary frames until the last trigger
//!   (or the end of the scan), then an end frame.
//!
//! A sweep frame, little-endian: `b"SWP1"`, `seq: u32`, `t_s: f64` (the sweep's time stamp
//! on the scan's clock), `n: u32`, `flags: u32` (bit 0: end of stream, with n = 0), then
//! `n` complex64 samples (`re: f32, im: f32`), one per frequency of the sweep.
//!
//! # Head IMU (the controller's port + 2 by default)
//! The client sends `START\n`; after `OK\n` the IMU sends one frame per sample: `b"IMU1"`,
//! `seq: u32`, `t_s: f64` (scan clock), specific force `f_B` (3 × f64, m/s²) and angular
//! rate `ω_B` (3 × f64, rad/s) in the IMU's body frame: 64 bytes.

use std::io::{self, Read, Write};

/// Magic of a sweep frame.
pub const SWEEP_MAGIC: &[u8; 4] = b"SWP1";
/// Magic of an IMU frame.
pub const IMU_MAGIC: &[u8; 4] = b"IMU1";
/// Bytes in a sweep frame's header.
pub const SWEEP_HEADER_BYTES: usize = 24;
/// Bytes in an IMU frame.
pub const IMU_FRAME_BYTES: usize = 64;
/// Most samples a sweep may carry (a frame header claiming more is garbage).
pub const MAX_SWEEP_SAMPLES: u32 = 1 << 20;
/// Flag of the end-of-stream frame.
pub const FLAG_END: u32 = 1;

/// One sweep frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepFrame {
    /// Sequence number: the trigger's index (0-based).
    pub seq: u32,
    /// Time stamp on the scan's clock (s).
    pub t_s: f64,
    /// The samples, one per frequency (V, arbitrary scale).
    pub samples: Vec<[f32; 2]>,
    /// True for the end-of-stream frame.
    pub end: bool,
}

/// One IMU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuFrame {
    /// Sequence number.
    pub seq: u32,
    /// Time stamp on the scan's clock (s).
    pub t_s: f64,
    /// Specific force in the IMU frame (m/s²).
    pub accel_B: [f64; 3],
    /// Angular rate in the IMU frame (rad/s).
    pub gyro_B: [f64; 3],
}

fn bad(reason: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, reason)
}

fn u32_at(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]])
}

fn f64_at(b: &[u8], i: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[i..i + 8]);
    f64::from_le_bytes(a)
}

/// Write a sweep frame.
pub fn write_sweep(w: &mut impl Write, f: &SweepFrame) -> io::Result<()> {
    let mut buf = Vec::with_capacity(SWEEP_HEADER_BYTES + 8 * f.samples.len());
    buf.extend_from_slice(SWEEP_MAGIC);
    buf.extend_from_slice(&f.seq.to_le_bytes());
    buf.extend_from_slice(&f.t_s.to_le_bytes());
    buf.extend_from_slice(&(f.samples.len() as u32).to_le_bytes());
    buf.extend_from_slice(&(if f.end { FLAG_END } else { 0 }).to_le_bytes());
    for [re, im] in &f.samples {
        buf.extend_from_slice(&re.to_le_bytes());
        buf.extend_from_slice(&im.to_le_bytes());
    }
    w.write_all(&buf)
}

/// Read a sweep frame; a bad magic, a sample count above [`MAX_SWEEP_SAMPLES`] or a
/// non-finite time stamp is `InvalidData`.
pub fn read_sweep(r: &mut impl Read) -> io::Result<SweepFrame> {
    let mut h = [0u8; SWEEP_HEADER_BYTES];
    r.read_exact(&mut h)?;
    if &h[..4] != SWEEP_MAGIC {
        return Err(bad(format!("sweep frame: bad magic {:02x?}", &h[..4])));
    }
    let (seq, t_s, n, flags) = (u32_at(&h, 4), f64_at(&h, 8), u32_at(&h, 16), u32_at(&h, 20));
    if n > MAX_SWEEP_SAMPLES {
        return Err(bad(format!("sweep frame {seq}: {n} samples")));
    }
    if !t_s.is_finite() {
        return Err(bad(format!("sweep frame {seq}: time stamp {t_s}")));
    }
    let mut body = vec![0u8; 8 * n as usize];
    r.read_exact(&mut body)?;
    let samples = body
        .chunks_exact(8)
        .map(|c| {
            [
                f32::from_le_bytes([c[0], c[1], c[2], c[3]]),
                f32::from_le_bytes([c[4], c[5], c[6], c[7]]),
            ]
        })
        .collect();
    Ok(SweepFrame {
        seq,
        t_s,
        samples,
        end: flags & FLAG_END != 0,
    })
}

/// Write an IMU frame.
pub fn write_imu(w: &mut impl Write, f: &ImuFrame) -> io::Result<()> {
    let mut buf = Vec::with_capacity(IMU_FRAME_BYTES);
    buf.extend_from_slice(IMU_MAGIC);
    buf.extend_from_slice(&f.seq.to_le_bytes());
    buf.extend_from_slice(&f.t_s.to_le_bytes());
    for v in f.accel_B.iter().chain(&f.gyro_B) {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    w.write_all(&buf)
}

/// Read an IMU frame; a bad magic or a non-finite value is `InvalidData`.
pub fn read_imu(r: &mut impl Read) -> io::Result<ImuFrame> {
    let mut b = [0u8; IMU_FRAME_BYTES];
    r.read_exact(&mut b)?;
    if &b[..4] != IMU_MAGIC {
        return Err(bad(format!("IMU frame: bad magic {:02x?}", &b[..4])));
    }
    let v = |k: usize| f64_at(&b, 16 + 8 * k);
    let f = ImuFrame {
        seq: u32_at(&b, 4),
        t_s: f64_at(&b, 8),
        accel_B: [v(0), v(1), v(2)],
        gyro_B: [v(3), v(4), v(5)],
    };
    let finite = f.t_s.is_finite() && f.accel_B.iter().chain(&f.gyro_B).all(|x| x.is_finite());
    if !finite {
        return Err(bad(format!("IMU frame {}: a non-finite value", f.seq)));
    }
    Ok(f)
}

/// Read one `\n`-terminated ASCII line (without the terminator), at most 256 bytes.
pub fn read_line(r: &mut impl Read) -> io::Result<String> {
    let mut line = Vec::new();
    let mut b = [0u8; 1];
    loop {
        r.read_exact(&mut b)?;
        match b[0] {
            b'\n' => break,
            b'\r' => {}
            c if line.len() < 256 => line.push(c),
            _ => return Err(bad("a control line longer than 256 bytes".into())),
        }
    }
    String::from_utf8(line).map_err(|_| bad("a control line that is not UTF-8".into()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn frames_round_trip_bit_for_bit() {
        let s = SweepFrame {
            seq: 7,
            t_s: 1.25,
            samples: vec![[1.5, -2.0], [f32::MIN_POSITIVE, 3.0]],
            end: false,
        };
        let mut buf = Vec::new();
        write_sweep(&mut buf, &s).unwrap();
        assert_eq!(buf.len(), SWEEP_HEADER_BYTES + 16);
        assert_eq!(read_sweep(&mut buf.as_slice()).unwrap(), s);
        let i = ImuFrame {
            seq: 3,
            t_s: -0.5,
            accel_B: [0.1, 0.2, 9.81],
            gyro_B: [1e-3, -2e-3, 3e-3],
        };
        let mut buf = Vec::new();
        write_imu(&mut buf, &i).unwrap();
        assert_eq!(buf.len(), IMU_FRAME_BYTES);
        assert_eq!(read_imu(&mut buf.as_slice()).unwrap(), i);
    }

    #[test]
    fn bad_frames_are_invalid_data() {
        let mut buf = b"SWPX".to_vec();
        buf.extend_from_slice(&[0u8; 20]);
        let e = read_sweep(&mut buf.as_slice()).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData);
        let mut buf = SWEEP_MAGIC.to_vec();
        buf.extend_from_slice(&0u32.to_le_bytes());
        buf.extend_from_slice(&0f64.to_le_bytes());
        buf.extend_from_slice(&u32::MAX.to_le_bytes());
        buf.extend_from_slice(&0u32.to_le_bytes());
        let e = read_sweep(&mut buf.as_slice()).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidData, "{e}");
    }
}
