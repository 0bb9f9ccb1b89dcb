//! Time-domain backprojection.
//!
//! For each voxel `v` at `p_WV`:
//!
//! ```text
//! I(v) = Σ_k exp(+j 2π f_0 τ_k(v)) · p_k(τ_k(v)),   τ_k(v) = (|p_WV - p_WTx,k| + |p_WRx,k - p_WV|) / c
//! ```
//!
//! with `p_k` the range profile of pulse k ([`crate::RangeCompressor`], referred to the start
//! frequency `f_0`), read (demodulated to the centre frequency, below) by linear
//! interpolation on its upsampled delay grid `τ_m = m Δτ` and zero beyond the kept span.
//! [`backproject`] images a [`Grid`], [`backproject_voxels`] any list of voxels (a 2-D
//! slice, a 3-D box, scattered points); [`backproject_through`] and
//! [`backproject_voxels_through`] do the same with the delays of a dielectric wall;
//! [`backproject_reference`] is the exact matched filter in f64, the truth the fast imager
//! is tested against.
//!
//! # How the fast imager computes it
//! * **Tables, per pulse (f64, stored f32).** The profile is first demodulated to the
//!   centre frequency `f_c`: `q(τ) = exp(-j 2π (f_c - f_0) τ) p(τ)` carries the band as
//!   `[-B/2, B/2]` instead of `[0, B]`, so linear interpolation, whose error grows with the
//!   square of the frequency, errs far less (below), and `I(v) = Σ_k exp(+j 2π f_c τ) q_k(τ)`
//!   is the same sum. Write `τ = (i + ½ + u) Δτ` with `i` the bin and `u ∈ [-½, ½]` the
//!   offset from the bin centre. Then, exactly,
//!
//!   ```text
//!   exp(j 2π f_c τ) · q(τ) = exp(j φ u) · (m_i + u d_i),   φ = 2π f_c Δτ (rad)
//!   m_i = e_i (q_i + q_{i+1}) / 2,   d_i = e_i (q_{i+1} - q_i),   e_i = exp(j 2π f_c (i + ½) Δτ)
//!   ```
//!
//!   so the large phase `2π f_c τ` (hundreds of rad) is reduced by the bin index itself, in
//!   f64, and the per-voxel work is one table load, two FMAs for the interpolation and a
//!   sin/cos of the small angle `φ u`, `|φ u| ≤ φ/2`. With `Δτ ≈ 1/(U B)` (upsampling U),
//!   `φ/2 ≤ π/4` once `U ≥ 4 f_c / B` (8 for the 6-10 GHz sweep, the default); then that
//!   sin/cos is the polynomial [`poly_sin_cos`] uses on its reduced argument, with no
//!   further reduction, and otherwise the full [`poly_sin_cos`].
//! * **Geometry, per pulse and tile (f64 → f32).** The image is cut into tiles of 512
//!   voxels: compact 8 × 8 × 8 or 16 × 32 blocks of a grid, runs of 512 of a voxel list.
//!   Voxel positions are stored relative to the tile's first voxel, in f32 (structure of
//!   arrays); the antenna positions relative to the same origin are formed in f64 and
//!   rounded once. Distances are then f32 with relative error ~6e-8: at 0.5 m that is
//!   3e-8 m, a phase error of ~1e-5 rad at 10 GHz.
//! * **Accumulation (f32).** Each voxel sums its pulses in index order in f32; tiles are
//!   shared out by rayon. The tiling does not depend on the thread count, so neither does
//!   any bit of the image.
//! * **SIMD.** The build targets baseline x86-64; the tile kernel is dispatched at run time
//!   (crate `pulp`, safe code) to AVX-512 or AVX2+FMA code when the CPU has them
//!   ([`backprojection_simd`] says which). For each tile and pulse the span of bins the
//!   tile can reach is bounded from the tile's bounding box (nearest and farthest points
//!   from each antenna, plus a bin of margin, plus the slab's extra path if there is one);
//!   when it is at most 32 bins, the table window
//!   is loaded into registers once and every voxel's entry is picked in registers
//!   (`vpermi2ps` with AVX-512, `vpermps` and blends with AVX2), with the next pulses'
//!   windows prefetched; otherwise (large tiles, high upsampling) the auto-vectorised loop
//!   gathers from memory. All paths do
//!   the same arithmetic (to the last bit but for the bin rounding at exact integers);
//!   results may differ in the last bits between machines with and without FMA, never
//!   between thread counts.
//!
//! # Through a slab
//! With a dielectric [`Slab`] (faces normal to x, thickness d, index `n = sqrt(ε_r)`, the
//! antennas in front) the one-way delay to a voxel behind or inside it is the optical
//! length of the refracted ray. For a ray leaving the antenna at angle θ to the normal,
//!
//! ```text
//! L(θ) = ρ sin θ + (D - d_V) cos θ + d_V sqrt(n² - sin²θ)     (m)
//! ```
//!
//! (ρ the lateral and D the normal distance to the voxel, `d_V ≤ d` the slab thickness
//! before it) equals the optical path `D_air / cos θ + n d_V / cos θ_slab` at the Snell
//! angle and is stationary there (Fermat). Evaluated at the straight line's angle θ_0,
//! `L ≈ R + d_V (sqrt(n² - sin²θ_0) - cos θ_0)`, with an error of second order in the ray's
//! bending: ≤ 2e-5 m (4e-3 rad at 10 GHz) for d ≤ 1 cm, ε_r ≤ 4 at 0.4 m and up to 37°,
//! against the exact ray of [`Slab::optical_path_m`] (tested). At broadside the extra path
//! is `(n - 1) d` each way, so an image formed without the slab puts what is behind it
//! `(n - 1) d` too deep. Cost: two divisions and two square roots more per voxel-pulse.
//!
//! # Accuracy against the exact matched filter
//! Linear interpolation of a profile component at frequency `f` (relative to the centre,
//! `|f| ≤ B/2` after the demodulation) has error `-t(1-t)/2 · (2π f Δτ)² q` at fraction `t`
//! of a bin; averaged over `t` its power is `θ⁴/120` of the signal with `θ = 2π f Δτ`. So
//! the signal-to-error ratio is
//!
//! ```text
//! SER = 10 log10( 120 Σ_n w_n² / Σ_n w_n² (2π (f_n - f_c) Δτ)⁴ )      (dB)
//! ```
//!
//! for window weights `w_n`: with a Hann window, 55 dB for `U = 8`, 79 dB for `U = 32` and
//! 91 dB for `U = 64` (N = 64 to 1024 samples). Referred to the start frequency, as before
//! the demodulation, the same sum with `f_n - f_0` gives 36, 60 and 72 dB: the demodulation
//! is worth 19.5 dB, or the same accuracy at 0.32 times the upsampling and table memory. The f32 arithmetic adds
//! errors near -100 dB. So the interpolation, not the arithmetic, sets the agreement with
//! [`backproject_reference`]: choose `U` for the fidelity you need. Pinned in
//! tests/backprojection.rs against that formula.
//!
//! # Point-spread function (derivation for the tests)
//! For a point at range R, the image near it is the Fourier transform of the data's
//! support in wavenumber space, weighted by the window in frequency and by the two-way
//! antenna pattern in angle. In range (along the look direction) the cut is the transform
//! of the window over the band: 3 dB width `K_w c / (2B)`, `K_w` = 0.886 (none), 1.44 (Hann).
//! In cross-range, the spatial frequency is `k_u = 2k sin θ` for a pulse seen at angle θ;
//! with the Gaussian horns of [`crate::HornPattern`], the received voltage goes as
//! `G(θ) = exp(-4 ln 2 θ²/Θ²)` (both horns), so the weight in `k_u` is Gaussian with
//! `s² = k² Θ² / (2 ln 2)` and the image cut is `exp(-s² u² / 2)`: its 3 dB (power) width is
//!
//! ```text
//! δ_u,3dB = 2 sqrt(ln 2) / s = (√2 ln 2 / π) · λ / Θ ≈ 0.312 λ / Θ
//! ```
//!
//! (3.35 cm for 20° at 8 GHz) as long as the aperture is wide enough not to truncate the
//! beam. The paper's `λ/(2Θ)` (5.37 cm) is the limit of resolving two points, not the width.

use crate::{Complex32, Complex64, Grid, RadarError, RangeCompressor, SPEED_OF_LIGHT_MPS, Vec3};
use rayon::prelude::*;
use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, FRAC_PI_4, TAU};
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One pulse as the imager sees it: where the rig says the phase centres were, and the raw
/// echo.
#[derive(Debug, Clone, Copy)]
pub struct BackprojectionPulse<'a> {
    /// Transmit phase centre (m).
    pub p_WTx: Vec3,
    /// Receive phase centre (m).
    pub p_WRx: Vec3,
    /// Raw echo samples (one per waveform frequency).
    pub echo: &'a [Complex32],
}

/// A dielectric slab (a wall, the face of a case) between the antennas and the voxels
/// behind it: faces normal to x at `x_front_m` and `x_front_m + thickness_m`, every antenna
/// in front (x < `x_front_m`), air on both sides. See the module docs ("Through a slab").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slab {
    /// x of the face toward the antennas (m).
    pub x_front_m: f64,
    /// Thickness d (m, > 0).
    pub thickness_m: f64,
    /// Relative permittivity ε_r (≥ 1, lossless); refractive index n = sqrt(ε_r).
    pub relative_permittivity: f64,
}

impl Slab {
    fn check(&self) -> Result<(), RadarError> {
        if !self.x_front_m.is_finite() {
            return Err(RadarError::OutOfRange {
                name: "slab x_front_m",
                value: self.x_front_m,
                reason: "must be finite",
            });
        }
        RadarError::require_positive("slab thickness_m", self.thickness_m)?;
        if !(self.relative_permittivity.is_finite() && self.relative_permittivity >= 1.0) {
            return Err(RadarError::OutOfRange {
                name: "slab relative_permittivity",
                value: self.relative_permittivity,
                reason: "must be finite and >= 1",
            });
        }
        Ok(())
    }

    /// Normal distances (m) from an antenna at `x_A` to a voxel at `x_V` in air and in the
    /// slab.
    fn split(&self, x_A: f64, x_V: f64) -> (f64, f64) {
        let back = self.x_front_m + self.thickness_m;
        let in_slab = (x_V - self.x_front_m).clamp(0.0, self.thickness_m);
        let in_air = (x_V.min(self.x_front_m) - x_A).abs() + (x_V - back).max(0.0);
        (in_air, in_slab)
    }

    /// Exact one-way optical path (m) from an antenna at `p_WA` (in front of the slab) to a
    /// voxel at `p_WV`: the ray obeying Snell's law, `sin θ_air = n sin θ_slab`, found by
    /// bisection on `p = sin θ_air` of `ρ = D_air tan θ_air + d_V tan θ_slab` (ρ the lateral
    /// distance, `D_air`, `d_V` the normal distances in air and in the slab); then
    /// `L = D_air / cos θ_air + n d_V / cos θ_slab`.
    pub fn optical_path_m(&self, p_WA: &Vec3, p_WV: &Vec3) -> f64 {
        let n = self.relative_permittivity.sqrt();
        let (d_air, d_v) = self.split(p_WA.x, p_WV.x);
        let rho = (p_WV.y - p_WA.y).hypot(p_WV.z - p_WA.z);
        if d_v == 0.0 {
            return d_air.hypot(rho);
        }
        if rho == 0.0 {
            return d_air + n * d_v;
        }
        let lateral = |p: f64| {
            let q = p / n;
            d_air * p / (1.0 - p * p).sqrt() + d_v * q / (1.0 - q * q).sqrt()
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if lateral(mid) > rho {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let p = 0.5 * (lo + hi);
        let q = p / n;
        d_air / (1.0 - p * p).sqrt() + n * d_v / (1.0 - q * q).sqrt()
    }

    /// The fast imager's one-way optical path (m): the straight-line distance R plus
    /// `d_V (sqrt(n² - sin²θ) - cos θ)`, θ the straight line's angle to the slab normal
    /// (module docs).
    pub fn optical_path_approx_m(&self, p_WA: &Vec3, p_WV: &Vec3) -> f64 {
        let (_, d_v) = self.split(p_WA.x, p_WV.x);
        let r = (p_WV - p_WA).norm();
        let c = if r > 0.0 {
            (p_WV.x - p_WA.x).abs() / r
        } else {
            1.0
        };
        r + d_v * ((self.relative_permittivity - 1.0 + c * c).sqrt() - c)
    }

    /// Largest extra one-way path the slab can add, `d sqrt(n² - 1)` (m, grazing).
    fn max_extra_m(&self) -> f64 {
        self.thickness_m * (self.relative_permittivity - 1.0).sqrt()
    }
}

/// Voxels per tile of the fast imager: coordinates and accumulators of a tile take
/// `5 × 4 × TILE` bytes (10 KiB), well inside L1 alongside a pulse's table.
const TILE: usize = 512;

/// Longest table the index arithmetic supports (bins): the bin is found by adding
/// `1.5 · 2²³` in f32, exact below 2²².
const MAX_TABLE: usize = 1 << 21;

/// `1.5 · 2²³`: adding it to `|x| < 2²²` in f32 rounds x to the nearest integer, which is
/// then the low mantissa bits.
const ROUND_MAGIC: f32 = 12_582_912.0;

fn check(pulses: &[BackprojectionPulse<'_>], n: usize) -> Result<(), RadarError> {
    for (k, p) in pulses.iter().enumerate() {
        if p.echo.len() != n {
            return Err(RadarError::EchoLength {
                pulse: k,
                expected: n,
                got: p.echo.len(),
            });
        }
        if !(p.p_WTx.iter().all(|v| v.is_finite()) && p.p_WRx.iter().all(|v| v.is_finite())) {
            return Err(RadarError::NonFinite {
                what: "antenna position",
                pulse: k,
            });
        }
    }
    Ok(())
}

/// A valid slab with every antenna in front of it.
fn check_slab(slab: &Slab, pulses: &[BackprojectionPulse<'_>]) -> Result<(), RadarError> {
    slab.check()?;
    if let Some(k) = pulses
        .iter()
        .position(|p| p.p_WTx.x >= slab.x_front_m || p.p_WRx.x >= slab.x_front_m)
    {
        return Err(RadarError::OutOfRange {
            name: "pulse with an antenna behind the slab's front face (index)",
            value: k as f64,
            reason: "every antenna must be at x < x_front_m",
        });
    }
    Ok(())
}

/// Largest two-way delay from any pulse to any of `voxels` (s): the delay is convex in the
/// voxel position, so its maximum over the voxels' bounding box is at a corner.
fn max_delay(pulses: &[BackprojectionPulse<'_>], voxels: &[Vec3]) -> f64 {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for v in voxels {
        lo = lo.inf(v);
        hi = hi.sup(v);
    }
    let corners: Vec<Vec3> = (0..8)
        .map(|c| {
            Vec3::new(
                if c & 1 == 1 { hi.x } else { lo.x },
                if c & 2 == 2 { hi.y } else { lo.y },
                if c & 4 == 4 { hi.z } else { lo.z },
            )
        })
        .collect();
    pulses
        .iter()
        .flat_map(|p| {
            corners
                .iter()
                .map(move |c| ((c - p.p_WTx).norm() + (p.p_WRx - c).norm()) / SPEED_OF_LIGHT_MPS)
        })
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------------------
// sin/cos by polynomial

/// `a·b + c`, fused (one rounding) when `FMA`, else two roundings. Both are portable: the
/// fused form is `f32::mul_add`, which is correctly rounded on every machine (hardware FMA
/// where the dispatched kernel has it).
#[inline(always)]
fn fmadd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// (sin r, cos r) for `|r| ≤ π/4` (rad): the Cephes single-precision polynomials
/// (S. L. Moshier, Cephes Math Library, `sinf.c` / `cosf.c`), degree 7 for sin and 8 for
/// cos, fitted on `[-π/4, π/4]`; Cephes quotes a peak error of about 1.2e-7, the contract
/// test checks 1e-6.
#[inline(always)]
fn sin_cos_reduced<const FMA: bool>(r: f32) -> (f32, f32) {
    let z = r * r;
    let s = fmadd::<FMA>(
        fmadd::<FMA>(
            fmadd::<FMA>(-1.951_529_6e-4, z, 8.332_161e-3),
            z,
            -1.666_665_5e-1,
        ) * z,
        r,
        r,
    );
    let c = fmadd::<FMA>(
        fmadd::<FMA>(
            fmadd::<FMA>(2.443_315_7e-5, z, -1.388_731_6e-3),
            z,
            4.166_664_6e-2,
        ) * z,
        z,
        fmadd::<FMA>(-0.5, z, 1.0),
    );
    (s, c)
}

/// (sin x, cos x) for any finite `x` (rad), as the fast imager computes them: reduction
/// by the nearest multiple of π/2 in f64 (exact to ~|x|·1e-16 rad), then the polynomials of
/// the reduced argument `|r| ≤ π/4` in f32. Error below 1e-6 for `|x| ≤ 1e4` (tested);
/// NaN for a non-finite `x`.
pub fn poly_sin_cos(x: f64) -> (f32, f32) {
    let n = (x * FRAC_2_PI).round();
    let r = (x - n * FRAC_PI_2) as f32;
    let (s, c) = sin_cos_reduced::<true>(r);
    if !n.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    // n is finite and |n| < 2^53 here; its value mod 4 picks the quadrant.
    match (n.rem_euclid(4.0)) as u8 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

// ---------------------------------------------------------------------------------------
// The fast imager

/// Lanes of the in-register lookup (AVX-512: 16 f32).
#[cfg(target_arch = "x86_64")]
const LANES: usize = 16;

/// Table entries one in-register lookup can reach (two 16-lane registers).
const WINDOW: usize = 32;

/// How many pulses ahead the AVX-512 kernel asks for table lines.
#[cfg(target_arch = "x86_64")]
const PREFETCH_AHEAD: usize = 2;

/// One pulse ready for the kernel: phase centres and the interpolation table.
struct PulseTable {
    p_WTx: Vec3,
    p_WRx: Vec3,
    /// Table entries `m_i, d_i` (see the module docs), the last one zero.
    len: usize,
    /// The entries as four arrays of `soa_len` (Re m, Im m, Re d, Im d), zero-padded past
    /// `len` so that a window of [`WINDOW`] entries fits from any bin.
    soa: Vec<f32>,
    soa_len: usize,
}

/// Quantities shared by all pulses.
#[derive(Clone, Copy)]
struct KernelParams {
    /// Table bins per metre of two-way path, 1 / (c Δτ) (1/m).
    bins_per_m: f64,
    /// Phase step per bin φ = 2π f_0 Δτ (rad).
    phi: f32,
    /// φ/2 ≤ π/4: the small-angle sin/cos needs no reduction.
    small_angle: bool,
    /// The slab, if any.
    slab: Option<Slab>,
}

/// A slab as the kernels use it, relative to a tile origin.
#[derive(Clone, Copy)]
struct SlabF32 {
    /// x of the front face relative to the tile origin (m).
    x_front: f32,
    /// Thickness (m).
    d: f32,
    /// n² - 1 = ε_r - 1.
    n2m1: f32,
}

impl SlabF32 {
    #[inline(always)]
    fn new(k: &KernelParams, origin: &Vec3) -> Self {
        match k.slab {
            Some(s) => Self {
                x_front: (s.x_front_m - origin.x) as f32,
                d: s.thickness_m as f32,
                n2m1: (s.relative_permittivity - 1.0) as f32,
            },
            None => Self {
                x_front: 0.0,
                d: 0.0,
                n2m1: 0.0,
            },
        }
    }
}

/// Distances below this (m) count as zero in the slab's cos θ = |Δx| / R.
const TINY_M: f32 = 1e-9;

fn pulse_table(
    compressor: &RangeCompressor,
    p: &BackprojectionPulse<'_>,
    max_delay_s: f64,
) -> Result<PulseTable, RadarError> {
    let prof = compressor.compress(p.echo, max_delay_s);
    let wf = compressor.waveform();
    let (f0, fc) = (wf.start_frequency_hz, wf.center_frequency_hz());
    let v = &prof.values;
    if v.len() > MAX_TABLE {
        return Err(RadarError::OutOfRange {
            name: "range profile length",
            value: v.len() as f64,
            reason: "the fast imager supports at most 2^21 delay bins per pulse",
        });
    }
    let z = |c: Complex32| Complex64::new(f64::from(c.re), f64::from(c.im));
    let len = v.len();
    let soa_len = len + WINDOW;
    let mut soa = vec![0f32; 4 * soa_len];
    let step = prof.delay_step_s;
    // The profile demodulated to the centre frequency, q_i = e^{-j2π(f_c - f_0) τ_i} p_i.
    let q = |i: usize| z(v[i]) * Complex64::from_polar(1.0, -TAU * (fc - f0) * i as f64 * step);
    for i in 0..len.saturating_sub(1) {
        let e = Complex64::from_polar(1.0, TAU * fc * (i as f64 + 0.5) * step);
        let (q0, q1) = (q(i), q(i + 1));
        let m = e * (q0 + q1) * 0.5;
        let d = e * (q1 - q0);
        for (c, x) in [m.re, m.im, d.re, d.im].into_iter().enumerate() {
            soa[c * soa_len + i] = x as f32;
        }
    }
    Ok(PulseTable {
        p_WTx: p.p_WTx,
        p_WRx: p.p_WRx,
        len,
        soa,
        soa_len,
    })
}

/// Voxels of one tile relative to its origin (m, f32), padded to [`TILE`] with the origin.
struct TileGeometry {
    origin: Vec3,
    x: [f32; TILE],
    y: [f32; TILE],
    z: [f32; TILE],
    /// Bounding box of the voxels, relative to `origin` (m) (read by the AVX-512 kernel).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    lo: Vec3,
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    hi: Vec3,
}

impl TileGeometry {
    fn new(voxels: &[Vec3]) -> Self {
        let origin = voxels.first().copied().unwrap_or_else(Vec3::zeros);
        let mut g = Self {
            origin,
            x: [0.0; TILE],
            y: [0.0; TILE],
            z: [0.0; TILE],
            lo: Vec3::zeros(),
            hi: Vec3::zeros(),
        };
        for (k, v) in voxels.iter().take(TILE).enumerate() {
            let d = v - origin;
            g.lo = g.lo.inf(&d);
            g.hi = g.hi.sup(&d);
            g.x[k] = d.x as f32;
            g.y[k] = d.y as f32;
            g.z[k] = d.z as f32;
        }
        g
    }

    /// First bin of a [`WINDOW`]-entry span of the table that holds the bin of every voxel
    /// of the tile, if there is one. Bounds from the box: the nearest and farthest points
    /// of the box from each antenna, with one bin of margin for f32 rounding.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn window(&self, t: &PulseTable, k: KernelParams) -> Option<usize> {
        let a = t.p_WTx - self.origin;
        let b = t.p_WRx - self.origin;
        let near = |p: &Vec3| (p - p.sup(&self.lo).inf(&self.hi)).norm();
        let far = |p: &Vec3| {
            Vec3::new(
                (p.x - self.lo.x).abs().max((p.x - self.hi.x).abs()),
                (p.y - self.lo.y).abs().max((p.y - self.hi.y).abs()),
                (p.z - self.lo.z).abs().max((p.z - self.hi.z).abs()),
            )
            .norm()
        };
        // The slab adds d_V (sqrt(n² - sin²θ) - cos θ), increasing in d_V and θ: from
        // d_V,min (n - 1) at θ = 0 to d_V,max f(θ_max), cos θ_max ≥ (x gap) / (far distance).
        let (extra_lo, extra_hi) = match k.slab {
            None => (0.0, 0.0),
            Some(sl) => {
                let xf = sl.x_front_m - self.origin.x;
                let n2 = sl.relative_permittivity;
                let dv = |x: f64| (x - xf).clamp(0.0, sl.thickness_m);
                let f = |p: &Vec3| {
                    let c = ((self.lo.x - p.x).max(0.0) / far(p).max(f64::MIN_POSITIVE)).min(1.0);
                    (n2 - 1.0 + c * c).sqrt() - c
                };
                let lo = 2.0 * dv(self.lo.x) * (n2.sqrt() - 1.0);
                (lo, dv(self.hi.x) * (f(&a) + f(&b)))
            }
        };
        let lo = ((near(&a) + near(&b) + extra_lo) * k.bins_per_m).floor() - 1.0;
        let hi = ((far(&a) + far(&b) + extra_hi) * k.bins_per_m).floor() + 1.0;
        let w0 = lo.max(0.0);
        let last = (t.len - 1) as f64;
        // Past `last`, x is clamped onto the zero entry `last`.
        (hi.min(last) - w0 < WINDOW as f64).then_some(w0 as usize)
    }
}

/// Per-tile accumulators.
type Acc = [f32; TILE];

/// Add one pulse to a tile's accumulators (the portable inner loop, auto-vectorised; see
/// the module docs).
#[inline(always)]
fn accumulate_pulse<const FMA: bool, const SMALL: bool, const SLAB: bool>(
    g: &TileGeometry,
    t: &PulseTable,
    k: KernelParams,
    acc_re: &mut Acc,
    acc_im: &mut Acc,
) {
    let sl = SlabF32::new(&k, &g.origin);
    let a = t.p_WTx - g.origin;
    let b = t.p_WRx - g.origin;
    let (ax, ay, az) = (a.x as f32, a.y as f32, a.z as f32);
    let (bx, by, bz) = (b.x as f32, b.y as f32, b.z as f32);
    let n = t.soa_len;
    let (Some(mr), Some(mi), Some(dr), Some(di)) = (
        t.soa.get(..n),
        t.soa.get(n..2 * n),
        t.soa.get(2 * n..3 * n),
        t.soa.get(3 * n..4 * n),
    ) else {
        return;
    };
    // Every array has length n > last, so the loads need no checks in the loop.
    let Some(last) = t.len.min(n).checked_sub(1) else {
        return;
    };
    // Past the last real bin, x lands on the zero entry.
    let x_max = last as f32 + 0.25;
    let magic_bits = ROUND_MAGIC.to_bits();
    let s = k.bins_per_m as f32;
    let phi = k.phi;
    for j in 0..TILE {
        let (vx, vy, vz) = (g.x[j], g.y[j], g.z[j]);
        let (dx, dy, dz) = (vx - ax, vy - ay, vz - az);
        let (ex, ey, ez) = (vx - bx, vy - by, vz - bz);
        let r1 = fmadd::<FMA>(dx, dx, fmadd::<FMA>(dy, dy, dz * dz)).sqrt();
        let r2 = fmadd::<FMA>(ex, ex, fmadd::<FMA>(ey, ey, ez * ez)).sqrt();
        let mut path = r1 + r2;
        if SLAB {
            // d_V (sqrt(n² - 1 + cos²θ) - cos θ) for each antenna (module docs).
            let dv = vx - sl.x_front;
            let dv = if dv > 0.0 { dv } else { 0.0 };
            let dv = if dv < sl.d { dv } else { sl.d };
            let c1 = dx.abs() / if r1 > TINY_M { r1 } else { TINY_M };
            let c2 = ex.abs() / if r2 > TINY_M { r2 } else { TINY_M };
            let e1 = fmadd::<FMA>(c1, c1, sl.n2m1).sqrt() - c1;
            let e2 = fmadd::<FMA>(c2, c2, sl.n2m1).sqrt() - c2;
            path = fmadd::<FMA>(dv, e1 + e2, path);
        }
        let x = path * s;
        let x = if x < x_max { x } else { x_max };
        // i = round(x - ½) = floor(x) but at exact integers; u = x - i - ½ ∈ [-½, ½].
        let y = (x - 0.5) + ROUND_MAGIC;
        let i = y.to_bits().wrapping_sub(magic_bits) as usize;
        let u = (x - (y - ROUND_MAGIC)) - 0.5;
        let i = i.min(last);
        let pr = fmadd::<FMA>(u, dr[i], mr[i]);
        let pi = fmadd::<FMA>(u, di[i], mi[i]);
        let (sn, cs) = if SMALL {
            sin_cos_reduced::<FMA>(u * phi)
        } else {
            poly_sin_cos(f64::from(u * phi))
        };
        acc_re[j] = fmadd::<FMA>(pr, cs, fmadd::<FMA>(-pi, sn, acc_re[j]));
        acc_im[j] = fmadd::<FMA>(pr, sn, fmadd::<FMA>(pi, cs, acc_im[j]));
    }
}

/// The AVX-512 kernel: the same arithmetic as [`accumulate_pulse`], with the table lookup
/// done in registers (`vpermi2ps` over a [`WINDOW`]-entry span) instead of by gathers.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{Acc, KernelParams, LANES, PulseTable, SlabF32, TINY_M, TileGeometry, WINDOW};
    use pulp::bytemuck::cast;
    use pulp::x86::V4;
    use std::arch::x86_64::__m512;

    /// 16 floats of `s` from `o` (zeros if out of range, which the callers rule out).
    #[inline(always)]
    fn load(s: &[f32], o: usize) -> __m512 {
        let a: [f32; LANES] = s
            .get(o..o + LANES)
            .and_then(|w| w.try_into().ok())
            .unwrap_or([0.0; LANES]);
        cast(a)
    }

    /// Ask for the cache lines of a pulse's table window (a hint; never faults).
    #[inline(always)]
    pub(super) fn prefetch_window(simd: V4, t: &PulseTable, w0: usize) {
        for c in 0..4 {
            let base = c * t.soa_len + w0;
            for o in [0, LANES, WINDOW - 1] {
                let p = t.soa.as_ptr().wrapping_add(base + o);
                simd.sse
                    ._mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
            }
        }
    }

    /// Add one pulse to a tile whose bins all lie in `[w0, w0 + WINDOW)`.
    #[inline(always)]
    pub(super) fn accumulate_pulse_window<const SLAB: bool>(
        simd: V4,
        g: &TileGeometry,
        t: &PulseTable,
        w0: usize,
        k: KernelParams,
        acc_re: &mut Acc,
        acc_im: &mut Acc,
    ) {
        let f = simd.avx512f;
        let sl = SlabF32::new(&k, &g.origin);
        let (xf, sd, n2m1) = (
            f._mm512_set1_ps(sl.x_front),
            f._mm512_set1_ps(sl.d),
            f._mm512_set1_ps(sl.n2m1),
        );
        let (zero, tiny) = (f._mm512_set1_ps(0.0), f._mm512_set1_ps(TINY_M));
        let a = t.p_WTx - g.origin;
        let b = t.p_WRx - g.origin;
        let sp = |x: f64| f._mm512_set1_ps(x as f32);
        let (ax, ay, az) = (sp(a.x), sp(a.y), sp(a.z));
        let (bx, by, bz) = (sp(b.x), sp(b.y), sp(b.z));
        let n = t.soa_len;
        let tab: [__m512; 8] =
            std::array::from_fn(|j| load(&t.soa, (j / 2) * n + w0 + (j % 2) * LANES));
        let last = (t.len - 1) as f32;
        let x_max = f._mm512_set1_ps(last + 0.25);
        let s = sp(k.bins_per_m);
        let phi = f._mm512_set1_ps(k.phi);
        let half = f._mm512_set1_ps(0.5);
        let one = f._mm512_set1_ps(1.0);
        let w0v = f._mm512_set1_epi32(w0 as i32);
        let (s0, s1, s2) = (
            f._mm512_set1_ps(-1.951_529_6e-4),
            f._mm512_set1_ps(8.332_161e-3),
            f._mm512_set1_ps(-1.666_665_5e-1),
        );
        let (c0, c1, c2) = (
            f._mm512_set1_ps(2.443_315_7e-5),
            f._mm512_set1_ps(-1.388_731_6e-3),
            f._mm512_set1_ps(4.166_664_6e-2),
        );
        let voxels = g.x.as_chunks::<LANES>().0.iter();
        let voxels = voxels
            .zip(g.y.as_chunks::<LANES>().0)
            .zip(g.z.as_chunks::<LANES>().0);
        let accs = acc_re.as_chunks_mut::<LANES>().0.iter_mut();
        let accs = accs.zip(acc_im.as_chunks_mut::<LANES>().0);
        for (((vx, vy), vz), (re, im)) in voxels.zip(accs) {
            let (vx, vy, vz): (__m512, __m512, __m512) = (cast(*vx), cast(*vy), cast(*vz));
            let (dx, dy, dz) = (
                f._mm512_sub_ps(vx, ax),
                f._mm512_sub_ps(vy, ay),
                f._mm512_sub_ps(vz, az),
            );
            let (ex, ey, ez) = (
                f._mm512_sub_ps(vx, bx),
                f._mm512_sub_ps(vy, by),
                f._mm512_sub_ps(vz, bz),
            );
            let r1 = f._mm512_sqrt_ps(f._mm512_fmadd_ps(
                dx,
                dx,
                f._mm512_fmadd_ps(dy, dy, f._mm512_mul_ps(dz, dz)),
            ));
            let r2 = f._mm512_sqrt_ps(f._mm512_fmadd_ps(
                ex,
                ex,
                f._mm512_fmadd_ps(ey, ey, f._mm512_mul_ps(ez, ez)),
            ));
            let mut path = f._mm512_add_ps(r1, r2);
            if SLAB {
                let dv = f._mm512_min_ps(f._mm512_max_ps(f._mm512_sub_ps(vx, xf), zero), sd);
                let c1 = f._mm512_div_ps(f._mm512_abs_ps(dx), f._mm512_max_ps(r1, tiny));
                let c2 = f._mm512_div_ps(f._mm512_abs_ps(ex), f._mm512_max_ps(r2, tiny));
                let e1 = f._mm512_sub_ps(f._mm512_sqrt_ps(f._mm512_fmadd_ps(c1, c1, n2m1)), c1);
                let e2 = f._mm512_sub_ps(f._mm512_sqrt_ps(f._mm512_fmadd_ps(c2, c2, n2m1)), c2);
                path = f._mm512_fmadd_ps(dv, f._mm512_add_ps(e1, e2), path);
            }
            let x = f._mm512_min_ps(f._mm512_mul_ps(path, s), x_max);
            let fl = f._mm512_roundscale_ps::<0x09>(x);
            let u = f._mm512_sub_ps(f._mm512_sub_ps(x, fl), half);
            // In [0, WINDOW) by the choice of w0 (`TileGeometry::window`); vpermi2ps reads
            // only the low 5 bits, so even a wrong index could not reach outside the table.
            let i = f._mm512_sub_epi32(f._mm512_cvttps_epi32(fl), w0v);
            let mr = f._mm512_permutex2var_ps(tab[0], i, tab[1]);
            let mi = f._mm512_permutex2var_ps(tab[2], i, tab[3]);
            let dr = f._mm512_permutex2var_ps(tab[4], i, tab[5]);
            let di = f._mm512_permutex2var_ps(tab[6], i, tab[7]);
            let pr = f._mm512_fmadd_ps(u, dr, mr);
            let pi = f._mm512_fmadd_ps(u, di, mi);
            let w = f._mm512_mul_ps(u, phi);
            let z = f._mm512_mul_ps(w, w);
            let ps = f._mm512_mul_ps(f._mm512_fmadd_ps(f._mm512_fmadd_ps(s0, z, s1), z, s2), z);
            let sn = f._mm512_fmadd_ps(ps, w, w);
            let pc = f._mm512_mul_ps(f._mm512_fmadd_ps(f._mm512_fmadd_ps(c0, z, c1), z, c2), z);
            let cs = f._mm512_fmadd_ps(pc, z, f._mm512_fnmadd_ps(half, z, one));
            let are: __m512 = cast(*re);
            let aim: __m512 = cast(*im);
            *re = cast(f._mm512_fmadd_ps(pr, cs, f._mm512_fnmadd_ps(pi, sn, are)));
            *im = cast(f._mm512_fmadd_ps(pr, sn, f._mm512_fmadd_ps(pi, cs, aim)));
        }
    }
}

/// The AVX2+FMA kernel: the same arithmetic as [`accumulate_pulse`], 8 lanes, with the
/// table lookup over a [`WINDOW`]-entry span done by `vpermps` and blends in registers.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Acc, KernelParams, PulseTable, SlabF32, TINY_M, TileGeometry, WINDOW};
    use pulp::bytemuck::cast;
    use pulp::x86::V3;
    use std::arch::x86_64::__m256;

    const L8: usize = 8;

    /// 8 floats of `s` from `o` (zeros if out of range, which the callers rule out).
    #[inline(always)]
    fn load(s: &[f32], o: usize) -> __m256 {
        let a: [f32; L8] = s
            .get(o..o + L8)
            .and_then(|w| w.try_into().ok())
            .unwrap_or([0.0; L8]);
        cast(a)
    }

    /// Ask for the cache lines of a pulse's table window (a hint; never faults).
    #[inline(always)]
    pub(super) fn prefetch_window(simd: V3, t: &PulseTable, w0: usize) {
        for c in 0..4 {
            let base = c * t.soa_len + w0;
            for o in [0, 16, WINDOW - 1] {
                let p = t.soa.as_ptr().wrapping_add(base + o);
                simd.sse
                    ._mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
            }
        }
    }

    /// Add one pulse to a tile whose bins all lie in `[w0, w0 + WINDOW)`.
    #[inline(always)]
    pub(super) fn accumulate_pulse_window<const SLAB: bool>(
        simd: V3,
        g: &TileGeometry,
        t: &PulseTable,
        w0: usize,
        k: KernelParams,
        acc_re: &mut Acc,
        acc_im: &mut Acc,
    ) {
        let (x, y, m) = (simd.avx, simd.avx2, simd.fma);
        let sl = SlabF32::new(&k, &g.origin);
        let (xf, sd, n2m1) = (
            x._mm256_set1_ps(sl.x_front),
            x._mm256_set1_ps(sl.d),
            x._mm256_set1_ps(sl.n2m1),
        );
        let (zero, tiny, sign) = (
            x._mm256_set1_ps(0.0),
            x._mm256_set1_ps(TINY_M),
            x._mm256_set1_ps(-0.0),
        );
        let a = t.p_WTx - g.origin;
        let b = t.p_WRx - g.origin;
        let sp = |v: f64| x._mm256_set1_ps(v as f32);
        let (ax, ay, az) = (sp(a.x), sp(a.y), sp(a.z));
        let (bx, by, bz) = (sp(b.x), sp(b.y), sp(b.z));
        let n = t.soa_len;
        // tab[4 c + q]: entries 8q..8q+8 of the window for component c.
        let tab: [__m256; 16] =
            std::array::from_fn(|j| load(&t.soa, (j / 4) * n + w0 + (j % 4) * L8));
        let last = (t.len - 1) as f32;
        let x_max = x._mm256_set1_ps(last + 0.25);
        let s = sp(k.bins_per_m);
        let phi = x._mm256_set1_ps(k.phi);
        let half = x._mm256_set1_ps(0.5);
        let one = x._mm256_set1_ps(1.0);
        let w0v = x._mm256_set1_epi32(w0 as i32);
        let (s0, s1, s2) = (
            x._mm256_set1_ps(-1.951_529_6e-4),
            x._mm256_set1_ps(8.332_161e-3),
            x._mm256_set1_ps(-1.666_665_5e-1),
        );
        let (c0, c1, c2) = (
            x._mm256_set1_ps(2.443_315_7e-5),
            x._mm256_set1_ps(-1.388_731_6e-3),
            x._mm256_set1_ps(4.166_664_6e-2),
        );
        let voxels = g.x.as_chunks::<L8>().0.iter();
        let voxels = voxels
            .zip(g.y.as_chunks::<L8>().0)
            .zip(g.z.as_chunks::<L8>().0);
        let accs = acc_re.as_chunks_mut::<L8>().0.iter_mut();
        let accs = accs.zip(acc_im.as_chunks_mut::<L8>().0);
        for (((vx, vy), vz), (re, im)) in voxels.zip(accs) {
            let (vx, vy, vz): (__m256, __m256, __m256) = (cast(*vx), cast(*vy), cast(*vz));
            let (dx, dy, dz) = (
                x._mm256_sub_ps(vx, ax),
                x._mm256_sub_ps(vy, ay),
                x._mm256_sub_ps(vz, az),
            );
            let (ex, ey, ez) = (
                x._mm256_sub_ps(vx, bx),
                x._mm256_sub_ps(vy, by),
                x._mm256_sub_ps(vz, bz),
            );
            let r1 = x._mm256_sqrt_ps(m._mm256_fmadd_ps(
                dx,
                dx,
                m._mm256_fmadd_ps(dy, dy, x._mm256_mul_ps(dz, dz)),
            ));
            let r2 = x._mm256_sqrt_ps(m._mm256_fmadd_ps(
                ex,
                ex,
                m._mm256_fmadd_ps(ey, ey, x._mm256_mul_ps(ez, ez)),
            ));
            let mut path = x._mm256_add_ps(r1, r2);
            if SLAB {
                let dv = x._mm256_min_ps(x._mm256_max_ps(x._mm256_sub_ps(vx, xf), zero), sd);
                let c1 = x._mm256_div_ps(x._mm256_andnot_ps(sign, dx), x._mm256_max_ps(r1, tiny));
                let c2 = x._mm256_div_ps(x._mm256_andnot_ps(sign, ex), x._mm256_max_ps(r2, tiny));
                let e1 = x._mm256_sub_ps(x._mm256_sqrt_ps(m._mm256_fmadd_ps(c1, c1, n2m1)), c1);
                let e2 = x._mm256_sub_ps(x._mm256_sqrt_ps(m._mm256_fmadd_ps(c2, c2, n2m1)), c2);
                path = m._mm256_fmadd_ps(dv, x._mm256_add_ps(e1, e2), path);
            }
            let xb = x._mm256_min_ps(x._mm256_mul_ps(path, s), x_max);
            let fl = x._mm256_floor_ps(xb);
            let u = x._mm256_sub_ps(x._mm256_sub_ps(xb, fl), half);
            // In [0, WINDOW) by the choice of w0; vpermps reads the low 3 bits and the
            // blends bits 3 and 4, so even a wrong index could not reach outside the table.
            let i = y._mm256_sub_epi32(x._mm256_cvttps_epi32(fl), w0v);
            let b3 = x._mm256_castsi256_ps(y._mm256_slli_epi32::<28>(i));
            let b4 = x._mm256_castsi256_ps(y._mm256_slli_epi32::<27>(i));
            let pick = |c: usize| {
                let p: [__m256; 4] =
                    std::array::from_fn(|q| y._mm256_permutevar8x32_ps(tab[4 * c + q], i));
                let lo = x._mm256_blendv_ps(p[0], p[1], b3);
                let hi = x._mm256_blendv_ps(p[2], p[3], b3);
                x._mm256_blendv_ps(lo, hi, b4)
            };
            let (mr, mi, dr, di) = (pick(0), pick(1), pick(2), pick(3));
            let pr = m._mm256_fmadd_ps(u, dr, mr);
            let pi = m._mm256_fmadd_ps(u, di, mi);
            let w = x._mm256_mul_ps(u, phi);
            let z = x._mm256_mul_ps(w, w);
            let ps = x._mm256_mul_ps(m._mm256_fmadd_ps(m._mm256_fmadd_ps(s0, z, s1), z, s2), z);
            let sn = m._mm256_fmadd_ps(ps, w, w);
            let pc = x._mm256_mul_ps(m._mm256_fmadd_ps(m._mm256_fmadd_ps(c0, z, c1), z, c2), z);
            let cs = m._mm256_fmadd_ps(pc, z, m._mm256_fnmadd_ps(half, z, one));
            let are: __m256 = cast(*re);
            let aim: __m256 = cast(*im);
            *re = cast(m._mm256_fmadd_ps(pr, cs, m._mm256_fnmadd_ps(pi, sn, are)));
            *im = cast(m._mm256_fmadd_ps(pr, sn, m._mm256_fmadd_ps(pi, cs, aim)));
        }
    }
}

#[inline(always)]
fn tile_kernel<const FMA: bool, const SMALL: bool, const SLAB: bool>(
    g: &TileGeometry,
    tables: &[PulseTable],
    k: KernelParams,
    acc_re: &mut Acc,
    acc_im: &mut Acc,
) {
    for t in tables {
        accumulate_pulse::<FMA, SMALL, SLAB>(g, t, k, acc_re, acc_im);
    }
}

/// One tile's work: geometry, pulses, parameters and the accumulators.
struct TileOp<'a, const SMALL: bool, const SLAB: bool> {
    g: &'a TileGeometry,
    tables: &'a [PulseTable],
    k: KernelParams,
    acc_re: &'a mut Acc,
    acc_im: &'a mut Acc,
}

/// As a `pulp` operation, the tile kernel is compiled (inlined) inside the target-feature
/// function `pulp` picks at run time.
impl<const SMALL: bool, const SLAB: bool> pulp::WithSimd for TileOp<'_, SMALL, SLAB> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        tile_kernel::<true, SMALL, SLAB>(self.g, self.tables, self.k, self.acc_re, self.acc_im);
    }
}

/// The AVX-512 tile kernel: per pulse, the in-register lookup where the tile's delays span
/// at most [`WINDOW`] bins, else the portable loop (with gathers).
#[cfg(target_arch = "x86_64")]
struct TileOpV4<'a, const SLAB: bool> {
    simd: pulp::x86::V4,
    op: TileOp<'a, true, SLAB>,
}

#[cfg(target_arch = "x86_64")]
impl<const SLAB: bool> pulp::WithSimd for TileOpV4<'_, SLAB> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let TileOp {
            g,
            tables,
            k,
            acc_re,
            acc_im,
        } = self.op;
        let windows: Vec<Option<usize>> = tables.iter().map(|t| g.window(t, k)).collect();
        for (n, (t, w)) in tables.iter().zip(&windows).enumerate() {
            if let (Some(ahead), Some(Some(wa))) = (
                tables.get(n + PREFETCH_AHEAD),
                windows.get(n + PREFETCH_AHEAD),
            ) {
                avx512::prefetch_window(self.simd, ahead, *wa);
            }
            match w {
                Some(w0) => {
                    avx512::accumulate_pulse_window::<SLAB>(self.simd, g, t, *w0, k, acc_re, acc_im)
                }
                None => accumulate_pulse::<true, true, SLAB>(g, t, k, acc_re, acc_im),
            }
        }
    }
}

/// The AVX2 tile kernel: as [`TileOpV4`], with the 8-lane in-register lookup.
#[cfg(target_arch = "x86_64")]
struct TileOpV3<'a, const SLAB: bool> {
    simd: pulp::x86::V3,
    op: TileOp<'a, true, SLAB>,
}

#[cfg(target_arch = "x86_64")]
impl<const SLAB: bool> pulp::WithSimd for TileOpV3<'_, SLAB> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        let TileOp {
            g,
            tables,
            k,
            acc_re,
            acc_im,
        } = self.op;
        let windows: Vec<Option<usize>> = tables.iter().map(|t| g.window(t, k)).collect();
        for (n, (t, w)) in tables.iter().zip(&windows).enumerate() {
            if let (Some(ahead), Some(Some(wa))) = (
                tables.get(n + PREFETCH_AHEAD),
                windows.get(n + PREFETCH_AHEAD),
            ) {
                avx2::prefetch_window(self.simd, ahead, *wa);
            }
            match w {
                Some(w0) => {
                    avx2::accumulate_pulse_window::<SLAB>(self.simd, g, t, *w0, k, acc_re, acc_im)
                }
                None => accumulate_pulse::<true, true, SLAB>(g, t, k, acc_re, acc_im),
            }
        }
    }
}

/// Run one tile with the best SIMD the CPU has.
fn run_tile<const SMALL: bool, const SLAB: bool>(arch: pulp::Arch, op: TileOp<'_, SMALL, SLAB>) {
    #[cfg(target_arch = "x86_64")]
    if let (pulp::Arch::V4(simd), true) = (arch, SMALL) {
        let op = TileOp::<true, SLAB> {
            g: op.g,
            tables: op.tables,
            k: op.k,
            acc_re: op.acc_re,
            acc_im: op.acc_im,
        };
        return pulp::Simd::vectorize(simd, TileOpV4 { simd, op });
    }
    #[cfg(target_arch = "x86_64")]
    if let (pulp::Arch::V3(simd), true) = (arch, SMALL) {
        let op = TileOp::<true, SLAB> {
            g: op.g,
            tables: op.tables,
            k: op.k,
            acc_re: op.acc_re,
            acc_im: op.acc_im,
        };
        return pulp::Simd::vectorize(simd, TileOpV3 { simd, op });
    }
    if matches!(arch, pulp::Arch::Scalar) {
        tile_kernel::<false, SMALL, SLAB>(op.g, op.tables, op.k, op.acc_re, op.acc_im)
    } else {
        arch.dispatch(op)
    }
}

/// Image one tile of at most [`TILE`] voxels.
fn image_tile(
    arch: pulp::Arch,
    voxels: &[Vec3],
    tables: &[PulseTable],
    k: KernelParams,
    from: &[Complex32],
) -> Vec<Complex32> {
    let g = TileGeometry::new(voxels);
    let mut acc_re = [0f32; TILE];
    let mut acc_im = [0f32; TILE];
    for ((re, im), z) in acc_re.iter_mut().zip(acc_im.iter_mut()).zip(from) {
        (*re, *im) = (z.re, z.im);
    }
    macro_rules! op {
        () => {
            TileOp {
                g: &g,
                tables,
                k,
                acc_re: &mut acc_re,
                acc_im: &mut acc_im,
            }
        };
    }
    match (k.small_angle, k.slab.is_some()) {
        (true, false) => run_tile::<true, false>(arch, op!()),
        (true, true) => run_tile::<true, true>(arch, op!()),
        (false, false) => run_tile::<false, false>(arch, op!()),
        (false, true) => run_tile::<false, true>(arch, op!()),
    }
    acc_re
        .iter()
        .zip(&acc_im)
        .take(voxels.len())
        .map(|(&re, &im)| Complex32::new(re, im))
        .collect()
}

/// The environment variable that caps the imager's instruction set: `avx2` (or
/// `avx2+fma`) keeps an AVX-512 machine on the AVX2+FMA path, `scalar` on the portable one;
/// unset (or anything else) lets the CPU decide. It exists so that one machine can measure
/// and pin the path another machine takes (the CI machine has AVX2 but no AVX-512).
pub const SIMD_CAP_VAR: &str = "TWIN_SIMD";

/// The best instruction set of this CPU, capped by [`SIMD_CAP_VAR`]; read once.
fn kernel_arch() -> pulp::Arch {
    static ARCH: std::sync::OnceLock<pulp::Arch> = std::sync::OnceLock::new();
    *ARCH.get_or_init(|| {
        let best = pulp::Arch::new();
        match std::env::var(SIMD_CAP_VAR).as_deref() {
            Ok("scalar") => pulp::Arch::Scalar,
            #[cfg(target_arch = "x86_64")]
            Ok("avx2" | "avx2+fma") => match (best, pulp::x86::V3::try_new()) {
                (pulp::Arch::V4(_), Some(v3)) => pulp::Arch::V3(v3),
                _ => best,
            },
            _ => best,
        }
    })
}

/// The instruction set the fast imager uses on this CPU (capped by [`SIMD_CAP_VAR`]): `"avx512"` (in-register table
/// lookup, 16 lanes), `"avx2+fma"` (in-register lookup, 8 lanes), `"simd"` (another
/// architecture's vector unit, auto-vectorised) or `"scalar"`.
pub fn backprojection_simd() -> &'static str {
    let arch = kernel_arch();
    #[cfg(target_arch = "x86_64")]
    if let pulp::Arch::V4(_) = arch {
        return "avx512";
    }
    if matches!(arch, pulp::Arch::Scalar) {
        "scalar"
    } else if cfg!(target_arch = "x86_64") {
        "avx2+fma"
    } else {
        "simd"
    }
}

/// Backproject `pulses` onto `grid` (see the module docs); the image is in the grid's
/// row-major order. `progress` is called with the number of voxels finished so far, from
/// worker threads.
pub fn backproject(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    grid: &Grid,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Complex32>, RadarError> {
    image_grid(compressor, pulses, grid, None, progress)
}

/// [`backproject`] with the delays of a dielectric [`Slab`] between the antennas and the
/// voxels behind it (module docs, "Through a slab").
pub fn backproject_through(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    grid: &Grid,
    slab: &Slab,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Complex32>, RadarError> {
    image_grid(compressor, pulses, grid, Some(slab), progress)
}

fn image_grid(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    grid: &Grid,
    slab: Option<&Slab>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Complex32>, RadarError> {
    let (order, voxels, tiles) = tiled_voxels(grid);
    let mut acc = vec![Complex32::new(0.0, 0.0); voxels.len()];
    image_tiles(
        compressor,
        pulses,
        &voxels,
        &tiles,
        slab,
        kernel_arch(),
        progress,
        &mut acc,
    )?;
    Ok(unshuffle(&order, &acc))
}

/// The voxels of `grid` in compact blocks of TILE (8 × 8 × 8, 16 × 32 or 512), so that
/// each tile sees a narrow span of delays per pulse: the row-major index of each voxel in
/// that order, the voxel positions, and the tiles.
fn tiled_voxels(grid: &Grid) -> (Vec<usize>, Vec<Vec3>, Vec<Range<usize>>) {
    let (order, tiles) = block_order(grid);
    let dims = grid.axes.len();
    let voxels: Vec<Vec3> = order
        .par_iter()
        .map(|&k| {
            let i = grid.unravel(k);
            grid.position_f(&[i[0] as f64, i[1] as f64, i[2] as f64][..dims])
        })
        .collect();
    (order, voxels, tiles)
}

/// Values in tile order put back in row-major order.
fn unshuffle(order: &[usize], values: &[Complex32]) -> Vec<Complex32> {
    let mut out = vec![Complex32::new(0.0, 0.0); values.len()];
    for (&k, v) in order.iter().zip(values) {
        out[k] = *v;
    }
    out
}

/// A backprojection image that takes its pulses in batches, as a rig delivers them: the
/// running image of a scan (`twin run --live-image-every N`, a cognitive loop's view).
///
/// Backprojection is a sum over pulses, `I(v) = Σ_k s_k(τ_k(v))`, and the fast imager sums
/// each voxel's pulses in index order in f32 (module docs). The running image keeps those
/// f32 accumulators between batches and continues the same sums, so after batches
/// `B_1, …, B_m` it is bit-identical to [`backproject`] (or [`backproject_through`]) of
/// their concatenation at once, whatever the batch sizes.
#[derive(Debug)]
pub struct RunningBackprojection {
    compressor: RangeCompressor,
    slab: Option<Slab>,
    order: Vec<usize>,
    voxels: Vec<Vec3>,
    tiles: Vec<Range<usize>>,
    acc: Vec<Complex32>,
    pulses: usize,
}

impl RunningBackprojection {
    /// An empty image on `grid` (through `slab`, if any).
    pub fn new(compressor: RangeCompressor, grid: &Grid, slab: Option<Slab>) -> Self {
        let (order, voxels, tiles) = tiled_voxels(grid);
        let acc = vec![Complex32::new(0.0, 0.0); voxels.len()];
        Self {
            compressor,
            slab,
            order,
            voxels,
            tiles,
            acc,
            pulses: 0,
        }
    }

    /// Add a batch of pulses (the next ones in firing order). On an error the image is
    /// unchanged.
    pub fn add(&mut self, pulses: &[BackprojectionPulse<'_>]) -> Result<(), RadarError> {
        if pulses.is_empty() {
            return Ok(());
        }
        let mut acc = self.acc.clone();
        image_tiles(
            &self.compressor,
            pulses,
            &self.voxels,
            &self.tiles,
            self.slab.as_ref(),
            kernel_arch(),
            &|_| {},
            &mut acc,
        )?;
        self.acc = acc;
        self.pulses += pulses.len();
        Ok(())
    }

    /// Pulses summed so far.
    pub fn pulses(&self) -> usize {
        self.pulses
    }

    /// The image so far, in the grid's row-major order.
    pub fn image(&self) -> Vec<Complex32> {
        unshuffle(&self.order, &self.acc)
    }
}

/// Flat indices of `grid` grouped in blocks of [`TILE`] voxels (fewer at the edges),
/// blocks in row-major order and voxels row-major inside each block; and the blocks, as
/// ranges of that order.
fn block_order(grid: &Grid) -> (Vec<usize>, Vec<Range<usize>>) {
    let shape = grid.shape();
    let dims = shape.len();
    let block: [usize; 3] = match dims {
        1 => [TILE, 1, 1],
        2 => [16, 32, 1],
        _ => [8, 8, 8],
    };
    let nb: Vec<usize> = (0..dims).map(|d| shape[d].div_ceil(block[d])).collect();
    let nblocks: usize = nb.iter().product();
    let mut order = Vec::with_capacity(grid.len());
    let mut tiles = Vec::with_capacity(nblocks);
    for bi in 0..nblocks {
        let first = order.len();
        // First voxel and end of the block, last axis fastest.
        let mut rem = bi;
        let mut b0 = [0usize; 3];
        let mut b1 = [1usize; 3];
        for d in (0..dims).rev() {
            b0[d] = (rem % nb[d]) * block[d];
            b1[d] = (b0[d] + block[d]).min(shape[d]);
            rem /= nb[d];
        }
        for i in b0[0]..b1[0] {
            for j in b0[1]..b1[1].max(b0[1] + 1) {
                for l in b0[2]..b1[2].max(b0[2] + 1) {
                    order.push(grid.ravel(&[i, j, l][..dims]));
                }
            }
        }
        tiles.push(first..order.len());
    }
    (order, tiles)
}

/// Backproject `pulses` onto any list of voxel positions `p_WV` (m), one complex value per
/// voxel in the same order (see the module docs). Each run of 512 consecutive voxels is a
/// tile, so lists whose runs are compact in space run fastest (a grid is best imaged by
/// [`backproject`], which visits it in compact blocks). `progress` is called with the
/// number of voxels finished so far, from worker threads.
pub fn backproject_voxels(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Complex32>, RadarError> {
    image_list(compressor, pulses, voxels, None, progress)
}

/// [`backproject_voxels`] through a dielectric [`Slab`] (module docs, "Through a slab").
pub fn backproject_voxels_through(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
    slab: &Slab,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Complex32>, RadarError> {
    image_list(compressor, pulses, voxels, Some(slab), progress)
}

fn image_list(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
    slab: Option<&Slab>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Complex32>, RadarError> {
    let tiles: Vec<Range<usize>> = (0..voxels.len())
        .step_by(TILE)
        .map(|a| a..(a + TILE).min(voxels.len()))
        .collect();
    let mut acc = vec![Complex32::new(0.0, 0.0); voxels.len()];
    image_tiles(
        compressor,
        pulses,
        voxels,
        &tiles,
        slab,
        kernel_arch(),
        progress,
        &mut acc,
    )?;
    Ok(acc)
}

/// The fast imager on `voxels` cut into `tiles` (ranges of at most [`TILE`] voxels that
/// cover the list in order), adding each voxel's sum over `pulses` to its value in `acc`
/// (same order as `voxels`).
#[allow(clippy::too_many_arguments)]
fn image_tiles(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
    tiles: &[Range<usize>],
    slab: Option<&Slab>,
    arch: pulp::Arch,
    progress: &(dyn Fn(usize) + Sync),
    acc: &mut [Complex32],
) -> Result<(), RadarError> {
    let wf = *compressor.waveform();
    check(pulses, wf.samples)?;
    if let Some(k) = voxels.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(RadarError::OutOfRange {
            name: "voxel position",
            value: k as f64,
            reason: "voxel positions must be finite (value: index of the first bad voxel)",
        });
    }
    if voxels.is_empty() {
        return Ok(());
    }
    if acc.len() != voxels.len() {
        return Err(RadarError::Grid {
            reason: format!("{} accumulators for {} voxels", acc.len(), voxels.len()),
        });
    }
    if let Some(sl) = slab {
        check_slab(sl, pulses)?;
    }
    let extra_s = slab.map_or(0.0, |sl| 2.0 * sl.max_extra_m() / SPEED_OF_LIGHT_MPS);
    let max_delay_s = (max_delay(pulses, voxels) + extra_s) * 1.01;
    let tables: Vec<PulseTable> = pulses
        .par_iter()
        .map(|p| pulse_table(compressor, p, max_delay_s))
        .collect::<Result<_, _>>()?;
    let step = compressor.delay_step_s();
    let phi = TAU * wf.center_frequency_hz() * step;
    let k = KernelParams {
        bins_per_m: 1.0 / (SPEED_OF_LIGHT_MPS * step),
        phi: phi as f32,
        small_angle: 0.5 * phi <= FRAC_PI_4,
        slab: slab.copied(),
    };
    let done = AtomicUsize::new(0);
    let init: &[Complex32] = acc;
    let parts: Vec<Vec<Complex32>> = tiles
        .par_iter()
        .map(|r| {
            let chunk = voxels.get(r.clone()).unwrap_or(&[]);
            let from = init.get(r.clone()).unwrap_or(&[]);
            let out = image_tile(arch, chunk, &tables, k, from);
            progress(done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len());
            out
        })
        .collect();
    let out: Vec<Complex32> = parts.into_iter().flatten().collect();
    if out.len() != voxels.len() || out.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(RadarError::NonFinite {
            what: "image value",
            pulse: 0,
        });
    }
    acc.copy_from_slice(&out);
    Ok(())
}

/// The exact matched filter, for checking [`backproject`]: per voxel and pulse, the sum
/// over every frequency sample `Σ_n w_n s_n exp(+j 2π f_n τ) / Σ_n w_n`, all in f64.
/// O(voxels × pulses × samples): for tests and small grids only.
pub fn backproject_reference(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    grid: &Grid,
) -> Result<Vec<Complex64>, RadarError> {
    let voxels: Vec<Vec3> = (0..grid.len()).map(|k| grid.position(k)).collect();
    backproject_reference_voxels(compressor, pulses, &voxels)
}

/// [`backproject_reference`] on any list of voxel positions `p_WV` (m).
pub fn backproject_reference_voxels(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
) -> Result<Vec<Complex64>, RadarError> {
    reference(compressor, pulses, voxels, None)
}

/// [`backproject_reference_voxels`] through a [`Slab`], with the exact (Snell) optical
/// paths of [`Slab::optical_path_m`].
pub fn backproject_reference_voxels_through(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
    slab: &Slab,
) -> Result<Vec<Complex64>, RadarError> {
    check_slab(slab, pulses)?;
    reference(compressor, pulses, voxels, Some(slab))
}

fn reference(
    compressor: &RangeCompressor,
    pulses: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
    slab: Option<&Slab>,
) -> Result<Vec<Complex64>, RadarError> {
    let wf = *compressor.waveform();
    check(pulses, wf.samples)?;
    let w = compressor.weights();
    let wsum: f64 = w.iter().sum();
    let freqs = wf.frequencies_hz();
    Ok(voxels
        .par_iter()
        .map(|v| {
            let mut acc = Complex64::new(0.0, 0.0);
            for p in pulses {
                let path = match slab {
                    Some(s) => s.optical_path_m(&p.p_WTx, v) + s.optical_path_m(&p.p_WRx, v),
                    None => (v - p.p_WTx).norm() + (p.p_WRx - v).norm(),
                };
                let tau = path / SPEED_OF_LIGHT_MPS;
                for ((s, f), wn) in p.echo.iter().zip(&freqs).zip(w) {
                    let z = Complex64::new(f64::from(s.re), f64::from(s.im));
                    acc += z * Complex64::from_polar(wn / wsum, TAU * f * tau);
                }
            }
            acc
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every code path (AVX-512 window and gathers, AVX2+FMA, baseline without FMA) gives
    /// the same image to f32 rounding, with and without a slab.
    #[test]
    fn all_instruction_sets_agree() {
        let wf = crate::Waveform::new(8e9, 4e9, 64).unwrap();
        let rc = RangeCompressor::new(wf, crate::Window::Hann, 8);
        let q = Vec3::new(0.5, 0.01, -0.02);
        let acq: Vec<(Vec3, Vec<Complex32>)> = (0..49)
            .map(|k| {
                let m = Vec3::new(
                    0.0,
                    -0.12 + 0.04 * (k % 7) as f64,
                    -0.12 + 0.04 * (k / 7) as f64,
                );
                let l = 2.0 * (q - m).norm() + 0.003;
                let echo = (0..64)
                    .map(|n| {
                        Complex32::from_polar(
                            1.0,
                            -(TAU * wf.frequency_hz(n) * l / SPEED_OF_LIGHT_MPS) as f32,
                        )
                    })
                    .collect();
                (m, echo)
            })
            .collect();
        let ps: Vec<BackprojectionPulse<'_>> = acq
            .iter()
            .map(|(m, e)| BackprojectionPulse {
                p_WTx: m - Vec3::new(0.0, 0.04, 0.0),
                p_WRx: m + Vec3::new(0.0, 0.04, 0.0),
                echo: e,
            })
            .collect();
        // Compact tiles (window path) and a scattered list (gathers).
        let mut voxels: Vec<Vec3> = (0..1000)
            .map(|k| {
                q + Vec3::new((k % 10) as f64, ((k / 10) % 10) as f64, (k / 100) as f64) * 0.002
            })
            .collect();
        let n = voxels.len();
        for k in 0..n {
            voxels.swap(k, (k * 7919) % n);
        }
        let tiles: Vec<Range<usize>> = [0..512, 512..1000].into();
        let wall = Slab {
            x_front_m: 0.45,
            thickness_m: 0.01,
            relative_permittivity: 3.0,
        };
        let mut arches = vec![pulp::Arch::new(), pulp::Arch::Scalar];
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            arches.push(pulp::Arch::V3(v3));
        }
        for slab in [None, Some(&wall)] {
            let run = |list: &[Vec3], tiles: &[Range<usize>], arch| {
                let mut acc = vec![Complex32::new(0.0, 0.0); list.len()];
                image_tiles(&rc, &ps, list, tiles, slab, arch, &|_| {}, &mut acc).unwrap();
                acc
            };
            let sorted: Vec<Vec3> = {
                let mut v = voxels.clone();
                v.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
                v
            };
            for list in [&voxels, &sorted] {
                let best = run(list, &tiles, arches[0]);
                for &arch in &arches[1..] {
                    let other = run(list, &tiles, arch);
                    let (mut s, mut e) = (0.0f64, 0.0f64);
                    for (a, b) in best.iter().zip(&other) {
                        s += f64::from(a.norm_sqr());
                        e += f64::from((a - b).norm_sqr());
                    }
                    let ser = 10.0 * (s / e.max(1e-300)).log10();
                    assert!(ser > 100.0, "slab {}: SER {ser:.1} dB", slab.is_some());
                }
            }
        }
    }

    #[test]
    fn reduced_polynomials_without_fma_stay_within_1e_6() {
        // The kernel runs without FMA on CPUs lacking it; check that form too.
        let n = 10_000;
        for k in 0..=n {
            let r =
                -std::f32::consts::FRAC_PI_4 + k as f32 * std::f32::consts::FRAC_PI_2 / n as f32;
            let (s, c) = sin_cos_reduced::<false>(r);
            let r = f64::from(r);
            assert!((f64::from(s) - r.sin()).abs() < 1e-6, "sin {r}");
            assert!((f64::from(c) - r.cos()).abs() < 1e-6, "cos {r}");
        }
    }

    #[test]
    fn table_reproduces_the_interpolated_matched_filter() {
        // exp(jφu)(m_i + u d_i) must equal exp(j2πf_cτ) lerp(q)(τ) (module docs).
        let wf = crate::Waveform::new(8e9, 4e9, 64).unwrap();
        let rc = RangeCompressor::new(wf, crate::Window::Hann, 8);
        let echo: Vec<Complex32> = (0..64)
            .map(|n| Complex32::from_polar(1.0, -(TAU * wf.frequency_hz(n) * 2.1e-9) as f32))
            .collect();
        let p = BackprojectionPulse {
            p_WTx: Vec3::zeros(),
            p_WRx: Vec3::zeros(),
            echo: &echo,
        };
        let t = pulse_table(&rc, &p, 4e-9).unwrap();
        let prof = rc.compress(&echo, 4e-9);
        let step = prof.delay_step_s;
        let (f0, fc) = (wf.start_frequency_hz, wf.center_frequency_hz());
        let phi = TAU * fc * step;
        // The demodulated profile q at the grid points, linearly interpolated.
        let q = |i: usize| {
            let p = prof.values[i];
            Complex64::new(f64::from(p.re), f64::from(p.im))
                * Complex64::from_polar(1.0, -TAU * (fc - f0) * i as f64 * step)
        };
        for tau in [1.0e-9, 2.1e-9, 2.1003e-9, 3.3e-9] {
            let x = tau / step;
            let i = x.floor() as usize;
            let u = x - i as f64 - 0.5;
            let n = t.soa_len;
            let e: [f32; 4] = std::array::from_fn(|c| t.soa[c * n + i]);
            let v = Complex64::from_polar(1.0, phi * u)
                * Complex64::new(
                    f64::from(e[0]) + u * f64::from(e[2]),
                    f64::from(e[1]) + u * f64::from(e[3]),
                );
            let t_frac = x - i as f64;
            let want = Complex64::from_polar(1.0, TAU * fc * tau)
                * (q(i) * (1.0 - t_frac) + q(i + 1) * t_frac);
            assert!((v - want).norm() < 1e-6, "{tau}: {v} vs {want}");
        }
        let n = t.soa_len;
        assert!((0..4).all(|c| {
            t.soa[c * n + t.len - 1..(c + 1) * n]
                .iter()
                .all(|&x| x == 0.0)
        }));
    }
}
