//! Range migration (omega-k) imaging for a uniform planar aperture.
//!
//! The frequency-domain imager of Lopez-Sanchez & Fortuny-Guasch, "3-D radar imaging using
//! range migration techniques", IEEE Trans. Antennas Propag. 48(5), 728-737, 2000, for
//! the stripmap geometry of twin: the antenna pair scans a regular
//! `n_z × n_y` lattice in the plane `x = x_a`, looking along +x. It is a cross-check of
//! [`crate::backproject`] and a fast path where the aperture is a full regular lattice.
//!
//! # Model
//! Each pulse at lattice point `M = (x_a, y_0 + j Δy, z_0 + i Δz)` (m) records the deskewed
//! samples `s(M, k_n) = Σ_t a_t exp(-j k_n L_t)` at wavenumbers `k_n = 2π f_n / c` (rad/m),
//! `L_t = |p_t - Tx| + |Rx - p_t|` the two-way path (m).
//!
//! 1. **Common-offset correction.** The omega-k kernel is monostatic (`L = 2R`, `R` from the
//!    mid-point M). With Tx and Rx a baseline apart, `L - 2R ≈ (b² - (b·û)²)/R` (b = half
//!    the Tx-Rx vector, û the look direction); for the 4 cm half-baseline at 0.5 m this is
//!    3.2 mm, about 0.7 rad at 10 GHz, so it is corrected: each pulse is multiplied by
//!    `exp(+j k_n Δ)`, `Δ = |p_ref - Tx| + |Rx - p_ref| - 2 |p_ref - M|`, exact for a point at
//!    the reference `p_ref` (the centre of the output box, `x_ref = (x_min + x_max)/2`).
//!    Elsewhere the residual is `|Δ(p) - Δ(p_ref)| ≲ b² |R(p) - R(p_ref)| / R²` plus
//!    `b² |sin²θ(p) - sin²θ(p_ref)| / R` along the baseline: for b = 4 cm, R = 0.5 m and a
//!    point 5 cm and 6° away, ≲ 0.4 mm of path (< 0.1 rad at 10 GHz).
//!    The range window `w_n / Σ w` ([`crate::Window`]) is applied in the same step.
//! 2. **Range gate.** Each pulse is transformed to two-way path (inverse FFT over the N
//!    samples, bins of `c / (N Δf)`), paths outside `[2(R_near - g), 2(R_far + g)]` are
//!    zeroed (`R_near`, `R_far` from the lattice point to the output box, `g` = 8 range
//!    cells `c / 2B`) and the rest transformed back. What survives images at
//!    `x ∈ [x_lo, x_hi]` (`x ≤ R`, and `x ≥ R cos θ_max`), so the Stolt grid below need span
//!    only `X = x_hi - x_lo` around `x_mf = (x_lo + x_hi)/2` instead of the unambiguous range
//!    `c / (2Δf)` (38 m for 1024 samples over 4 GHz, against ~1 m here). When `X` would not
//!    be shorter, the data are not gated and `X = c / (2Δf)`, `x_mf = x_ref`.
//! 3. **Aperture FFT.** A 2-D FFT over the lattice (zero-padded to twice its size, so the
//!    image does not wrap) gives `S(k_y, k_z, k)`, `k_y = 2π q / (P_y Δy)` (rad/m). By
//!    stationary phase (the plane-wave decomposition of the spherical wave),
//!    `FT_{y,z}[exp(-j 2k R)] ∝ exp(-j k_x (x_t - x_a) - j k_y (y_t - y_0) - j k_z (z_t - z_0))`
//!    with the dispersion relation `k_x = sqrt(4k² - k_y² - k_z²)` (evanescent parts, where
//!    `4k² < k_y² + k_z²`, are dropped).
//! 4. **Matched filter** to the window's centre: multiply by `exp(+j k_x (x_mf - x_a))`, which
//!    leaves `exp(-j k_x (x_t - x_mf))`, slowly varying in k for targets in the window. The
//!    aperture FFT of a point has magnitude `|H| = 4π k d / (k_x² Δy Δz)` (2-D stationary
//!    phase, `d` the target range); multiplying by `|H| · k_x / (2k) = 2π d / (k_x Δy Δz)`
//!    (with `d = x_ref - x_a`), and by `Δk_x / (2Δk)` for the Stolt grid's step, makes the
//!    k-space weights those of the exact matched filter sampled uniformly in k, i.e. of
//!    backprojection, so the two have the same scale
//!    (`Σ_pulses` of compressed peaks) and the same point-spread function. Spatial
//!    frequencies beyond the largest angle θ_max under which a lattice point sees the
//!    output box (`|k_⊥| > 2k sin θ_max`) hold only truncation leakage and are zeroed.
//! 5. **Stolt interpolation** from the uniform k samples to a uniform grid
//!    `k_x,m = m Δk_x`, `Δk_x = 2π / X`: the sample at `k = sqrt(k_x² + k_y² + k_z²)/2` is read by
//!    an 8-tap Lanczos (a = 4) interpolator in the sample index; zero outside the band.
//! 6. **Inverse 3-D FFT** over `(k_x, k_y, k_z)` gives the image at
//!    `x = x_mf + p Δx` with `Δx = X / M_x ≤ x_spacing_m`, periodic over X, and at `y = y_0 + q Δy / U`, `z = z_0 + r Δz / U`
//!    with `U` the cross-range upsampling (zeros inserted at high `|k_y|`, `|k_z|`).
//!
//! # Validity
//! * The aperture must sample the spatial frequencies of the scene: `Δy, Δz ≤ λ_min / (4 sin θ_max)`
//!   with θ_max the largest angle from a lattice point to a target it sees (λ_min/4 = 7.5 mm
//!   for full angles at 10 GHz), else the spectrum aliases into grating lobes.
//! * Targets must lie within the waveform's unambiguous range; scatterers outside the box
//!   that survive some pulses' gates at very oblique angles could fold into the window,
//!   but the angular cut of step 4 removes those beyond θ_max.
//! * Scale and widths match backprojection's where stationary phase holds; away from the
//!   reference range the RMA/BP amplitude ratio is `(x_ref - x_a) / d` (±8 % for ±4 cm at
//!   0.5 m), since `|H| ∝ d` and the weight uses `x_ref - x_a`.
//! * The aperture's edges are not tapered: their diffraction (edge waves of the truncated
//!   aperture FFT) biases RMA peaks by up to ~0.05 of the range resolution (1-2.5 mm for
//!   a 4 GHz band) for targets off the reference range or off the aperture centre, where
//!   backprojection is exact (measured on the scene of tests/rma.rs, whose contract allows
//!   one voxel).
//!
//! # Cost
//! Two FFTs of N per pulse for the gate, the aperture FFT over `4 n_y n_z` points for each of
//! the N samples (memory: `16 · 4 n_y n_z N` bytes, 236 MB for 60 × 60 × 1024), per aperture
//! frequency an 8-tap Stolt read and an FFT of `M_x = X / Δx` points, and the cross-range
//! inverse FFTs of the kept range bins. Measured (`sim::bench::imaging_rma`, 2 threads), a
//! 60 × 60 lattice onto 119 × 119 × 43 voxels: 0.18 s with 64 samples per pulse and 0.67 s
//! with 1024 (3.3 s before the gate of step 2); the fast backprojection of the same voxels
//! and pulses takes ~1.2 s.

//! The output is a [`ComplexImage`] on a [`Grid`] with axes `[z, y, x]` (x fastest), covering
//! the aperture's extent in y and z and `[x_min, x_max]` in range.

use crate::{
    BackprojectionPulse, Complex32, Complex64, Grid, GridAxis, Image, RadarError,
    SPEED_OF_LIGHT_MPS, Vec3, Waveform, Window, WorldAxis,
};
use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

/// A regular lattice of aperture positions (pulse mid-points) in the plane `x = x_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarAperture {
    /// x of the aperture plane, x_a (m).
    pub x_m: f64,
    /// y of lattice column 0 (m).
    pub y0_m: f64,
    /// z of lattice row 0 (m).
    pub z0_m: f64,
    /// Column spacing Δy (m, > 0).
    pub dy_m: f64,
    /// Row spacing Δz (m, > 0).
    pub dz_m: f64,
    /// Columns (positions along y, ≥ 1).
    pub ny: usize,
    /// Rows (positions along z, ≥ 1).
    pub nz: usize,
}

/// Settings of [`range_migration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmaOptions {
    /// Range window applied over the band.
    pub window: Window,
    /// Nearest range of the output box (m, > x_a).
    pub x_min_m: f64,
    /// Farthest range of the output box (m, > x_min; x_max - x_min below the unambiguous
    /// range c / (2Δf)).
    pub x_max_m: f64,
    /// Largest acceptable range step of the output (m, > 0): the step used is the
    /// unambiguous range divided by the FFT length, at most this.
    pub x_spacing_m: f64,
    /// Cross-range upsampling U ≥ 1: output steps Δy/U and Δz/U.
    pub cross_upsample: usize,
}

/// A complex image on a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ComplexImage {
    /// The lattice.
    pub grid: Grid,
    /// Values in the grid's row-major order.
    pub values: Vec<Complex32>,
}

impl ComplexImage {
    /// The magnitude image.
    pub fn magnitude(&self) -> Image {
        Image {
            grid: self.grid.clone(),
            values: self.values.iter().map(|z| z.norm()).collect(),
        }
    }
}

fn bad(name: &'static str, value: f64, reason: &'static str) -> RadarError {
    RadarError::OutOfRange {
        name,
        value,
        reason,
    }
}

fn check_options(wf: &Waveform, ap: &PlanarAperture, opts: &RmaOptions) -> Result<(), RadarError> {
    let pos = |name, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(bad(name, v, "must be finite and > 0"))
        }
    };
    pos("dy_m", ap.dy_m)?;
    pos("dz_m", ap.dz_m)?;
    pos("x_spacing_m", opts.x_spacing_m)?;
    for (name, v) in [("x_m", ap.x_m), ("y0_m", ap.y0_m), ("z0_m", ap.z0_m)] {
        if !v.is_finite() {
            return Err(bad(name, v, "must be finite"));
        }
    }
    if wf.samples < 2 {
        return Err(bad(
            "samples",
            wf.samples as f64,
            "need at least 2 samples per pulse",
        ));
    }
    if ap.ny == 0 || ap.nz == 0 {
        return Err(bad(
            "aperture size",
            (ap.ny * ap.nz) as f64,
            "the lattice needs at least one row and one column",
        ));
    }
    if opts.cross_upsample == 0 {
        return Err(bad("cross_upsample", 0.0, "must be at least 1"));
    }
    if !(opts.x_min_m.is_finite() && opts.x_min_m > ap.x_m) {
        return Err(bad(
            "x_min_m",
            opts.x_min_m,
            "must lie in front of the aperture (> x_m)",
        ));
    }
    let span = opts.x_max_m - opts.x_min_m;
    if !(span.is_finite() && span > 0.0 && span < wf.unambiguous_range_m()) {
        return Err(bad(
            "x_max_m",
            opts.x_max_m,
            "must exceed x_min_m by less than the unambiguous range c / (2Δf)",
        ));
    }
    Ok(())
}

/// Half-width of the range gate beyond the output box, in range resolution cells c/(2B).
const GATE_CELLS: f64 = 8.0;

/// Lanczos kernel, a = 4: sinc(x) sinc(x/4) for |x| < 4.
fn lanczos4(x: f64) -> f64 {
    if x.abs() >= 4.0 {
        0.0
    } else if x.abs() < 1e-12 {
        1.0
    } else {
        let px = PI * x;
        4.0 * px.sin() * (px / 4.0).sin() / (px * px)
    }
}

/// Signed FFT frequency index of bin `q` of `n`: 0, 1, …, ⌈n/2⌉-1, -⌊n/2⌋, …, -1.
fn signed(q: usize, n: usize) -> i64 {
    if q < n.div_ceil(2) {
        q as i64
    } else {
        q as i64 - n as i64
    }
}

/// In-place FFT of every line of a 3-D array `a[i0][i1][i2]` (shape `dims`) along `axis`.
fn fft_axis(a: &mut [Complex64], dims: [usize; 3], axis: usize, fft: &Arc<dyn Fft<f64>>) {
    let [n0, n1, n2] = dims;
    match axis {
        2 => a.par_chunks_mut(n2).for_each(|line| fft.process(line)),
        1 => a.par_chunks_mut(n1 * n2).for_each(|plane| {
            let mut line = vec![Complex64::new(0.0, 0.0); n1];
            for i2 in 0..n2 {
                for (i1, l) in line.iter_mut().enumerate() {
                    *l = plane[i1 * n2 + i2];
                }
                fft.process(&mut line);
                for (i1, l) in line.iter().enumerate() {
                    plane[i1 * n2 + i2] = *l;
                }
            }
        }),
        _ => {
            // Lines along axis 0 are strided by n1·n2: gather columns block by block.
            let stride = n1 * n2;
            let cols: Vec<Vec<Complex64>> = (0..stride)
                .into_par_iter()
                .map(|c| {
                    let mut line: Vec<Complex64> = (0..n0).map(|i0| a[i0 * stride + c]).collect();
                    fft.process(&mut line);
                    line
                })
                .collect();
            for (c, line) in cols.iter().enumerate() {
                for (i0, v) in line.iter().enumerate() {
                    a[i0 * stride + c] = *v;
                }
            }
        }
    }
}

/// Image `pulses`, recorded on the lattice `aperture` with `waveform`, by range migration
/// (see the module docs). Each lattice point must hold exactly one pulse, whose Tx/Rx
/// mid-point lies within 1 % of a step of the point.
pub fn range_migration(
    waveform: &Waveform,
    aperture: &PlanarAperture,
    pulses: &[BackprojectionPulse<'_>],
    opts: &RmaOptions,
) -> Result<ComplexImage, RadarError> {
    let offsets = vec![0.0; aperture.nz];
    range_migration_rows(waveform, aperture, &offsets, pulses, opts)
}

/// [`range_migration`] for a lattice whose rows are shifted along y: row `i` holds its
/// pulses at `y0 + δ_i + j Δy` (`δ_i = row_offsets_m[i]`, |δ_i| ≤ Δy), as a meander scan
/// leaves them when the return sweeps' pulses do not fall on the outward sweeps'. The
/// shift is undone exactly for a band-limited aperture signal, in the aperture spectrum:
/// by the shift theorem the row's y-transform is multiplied by `exp(-j k_y δ_i)`, which
/// is the transform the row would have had on the common lattice `y0 + j Δy` (the signal
/// must be sampled above Nyquist along y, as the sampling rule of the plan ensures;
/// the finite row still diffracts at its ends as any aperture edge does).
pub fn range_migration_rows(
    waveform: &Waveform,
    aperture: &PlanarAperture,
    row_offsets_m: &[f64],
    pulses: &[BackprojectionPulse<'_>],
    opts: &RmaOptions,
) -> Result<ComplexImage, RadarError> {
    let wf = waveform;
    let ap = aperture;
    check_options(wf, ap, opts)?;
    if row_offsets_m.len() != ap.nz {
        return Err(RadarError::Grid {
            reason: format!(
                "{} row offsets for an aperture of {} rows",
                row_offsets_m.len(),
                ap.nz
            ),
        });
    }
    if let Some(d) = row_offsets_m
        .iter()
        .find(|d| !(d.is_finite() && d.abs() <= ap.dy_m))
    {
        return Err(bad(
            "row_offsets_m",
            *d,
            "must be finite and at most one column step",
        ));
    }
    let n = wf.samples;
    let (ny, nz) = (ap.ny, ap.nz);
    // Which pulse sits on which lattice point.
    let mut cell: Vec<Option<usize>> = vec![None; ny * nz];
    for (k, p) in pulses.iter().enumerate() {
        if p.echo.len() != n {
            return Err(RadarError::EchoLength {
                pulse: k,
                expected: n,
                got: p.echo.len(),
            });
        }
        let m = 0.5 * (p.p_WTx + p.p_WRx);
        let fi = (m.z - ap.z0_m) / ap.dz_m;
        let i = fi.round();
        let row_offset = if i >= 0.0 && i < nz as f64 {
            row_offsets_m[i as usize]
        } else {
            0.0
        };
        let fj = (m.y - ap.y0_m - row_offset) / ap.dy_m;
        let j = fj.round();
        let tol = 0.01;
        let off_plane = (m.x - ap.x_m).abs() > tol * ap.dy_m.min(ap.dz_m);
        if !(fj.is_finite() && fi.is_finite())
            || off_plane
            || (fj - j).abs() > tol
            || (fi - i).abs() > tol
            || j < 0.0
            || i < 0.0
            || j >= ny as f64
            || i >= nz as f64
        {
            return Err(RadarError::Grid {
                reason: format!(
                    "pulse {k}: Tx/Rx mid-point ({:.4}, {:.4}, {:.4}) m is not on the aperture lattice",
                    m.x, m.y, m.z
                ),
            });
        }
        let c = &mut cell[i as usize * ny + j as usize];
        if c.is_some() {
            return Err(RadarError::Grid {
                reason: format!("pulse {k}: a second pulse on lattice point ({i}, {j})"),
            });
        }
        *c = Some(k);
    }
    if let Some(c) = cell.iter().position(|c| c.is_none()) {
        return Err(RadarError::Grid {
            reason: format!(
                "aperture lattice point ({}, {}) has no pulse",
                c / ny,
                c % ny
            ),
        });
    }

    // Padded aperture (no wrap-around of the image in y, z).
    let pad = |m: usize| if m == 1 { 1 } else { 2 * m };
    let (py, pz) = (pad(ny), pad(nz));
    let x_ref = 0.5 * (opts.x_min_m + opts.x_max_m);
    let p_ref = Vec3::new(
        x_ref,
        ap.y0_m + 0.5 * (ny - 1) as f64 * ap.dy_m,
        ap.z0_m + 0.5 * (nz - 1) as f64 * ap.dz_m,
    );
    let w = opts.window.weights(n);
    let wsum: f64 = w.iter().sum();
    let ks: Vec<f64> = (0..n)
        .map(|i| TAU * wf.frequency_hz(i) / SPEED_OF_LIGHT_MPS)
        .collect();
    let dk = TAU * wf.frequency_step_hz() / SPEED_OF_LIGHT_MPS;

    // 1. Window and common-offset correction; cube a[iz][iy][n] of shape (pz, py, n).
    let mut a = vec![Complex64::new(0.0, 0.0); pz * py * n];
    for i in 0..nz {
        for j in 0..ny {
            let Some(Some(k)) = cell.get(i * ny + j) else {
                continue;
            };
            let p = &pulses[*k];
            let m = 0.5 * (p.p_WTx + p.p_WRx);
            let delta =
                (p_ref - p.p_WTx).norm() + (p.p_WRx - p_ref).norm() - 2.0 * (p_ref - m).norm();
            let row = &mut a[(i * py + j) * n..(i * py + j + 1) * n];
            for (((o, s), wn), k) in row.iter_mut().zip(p.echo).zip(&w).zip(&ks) {
                let z = Complex64::new(f64::from(s.re), f64::from(s.im));
                *o = z * Complex64::from_polar(wn / wsum, k * delta);
            }
        }
    }

    // 2. Range gate: keep, per pulse, two-way paths within GATE_CELLS resolution cells of
    // the output box, so the Stolt grid need only span that window, not the unambiguous
    // range.
    let mut planner = FftPlanner::<f64>::new();
    let margin = GATE_CELLS * SPEED_OF_LIGHT_MPS / (2.0 * wf.bandwidth_hz);
    let box_lo = Vec3::new(opts.x_min_m, ap.y0_m, ap.z0_m);
    let box_hi = Vec3::new(
        opts.x_max_m,
        ap.y0_m + (ny - 1) as f64 * ap.dy_m,
        ap.z0_m + (nz - 1) as f64 * ap.dz_m,
    );
    // Largest angle from any lattice point to any point of the output box.
    let lateral = (box_hi.y - box_lo.y).hypot(box_hi.z - box_lo.z);
    let sin_max = (lateral / lateral.hypot(opts.x_min_m - ap.x_m)).min(1.0);
    let cos_max = (1.0 - sin_max * sin_max).sqrt();
    let lattice = |i: usize, j: usize| {
        Vec3::new(
            ap.x_m,
            ap.y0_m + row_offsets_m[i] + j as f64 * ap.dy_m,
            ap.z0_m + i as f64 * ap.dz_m,
        )
    };
    let near = |m: &Vec3| (m - m.sup(&box_lo).inf(&box_hi)).norm();
    let far = |m: &Vec3| {
        Vec3::new(
            (m.x - box_lo.x).abs().max((m.x - box_hi.x).abs()),
            (m.y - box_lo.y).abs().max((m.y - box_hi.y).abs()),
            (m.z - box_lo.z).abs().max((m.z - box_hi.z).abs()),
        )
        .norm()
    };
    let (mut r_near, mut r_far) = (f64::INFINITY, 0.0f64);
    for i in 0..nz {
        for j in 0..ny {
            let m = lattice(i, j);
            r_near = r_near.min(near(&m));
            r_far = r_far.max(far(&m));
        }
    }
    // What survives the gate images at x in [x_lo, x_hi] (x ≥ R cos θ_max, x ≤ R).
    let x_lo = (opts.x_min_m - margin).min(ap.x_m + (r_near - margin).max(0.0) * cos_max);
    let x_hi = ap.x_m + r_far + margin;
    let x_full = wf.unambiguous_range_m();
    let gated = x_hi - x_lo < x_full;
    if gated {
        let fwd = planner.plan_fft_forward(n);
        let inv = planner.plan_fft_inverse(n);
        let path_step = SPEED_OF_LIGHT_MPS / (n as f64 * wf.frequency_step_hz());
        a.par_chunks_mut(py * n).enumerate().for_each(|(i, plane)| {
            if i >= nz {
                return;
            }
            for (j, row) in plane.chunks_mut(n).take(ny).enumerate() {
                let m = lattice(i, j);
                let (lo, hi) = (2.0 * (near(&m) - margin), 2.0 * (far(&m) + margin));
                inv.process(row);
                for (b, v) in row.iter_mut().enumerate() {
                    let l = b as f64 * path_step;
                    if !(lo..=hi).contains(&l) {
                        *v = Complex64::new(0.0, 0.0);
                    }
                }
                fwd.process(row);
                for v in row.iter_mut() {
                    *v /= n as f64;
                }
            }
        });
    }
    // The MF reference and the Stolt grid's range window.
    let (x_mf, x_window) = if gated {
        (0.5 * (x_lo + x_hi), x_hi - x_lo)
    } else {
        (x_ref, x_full)
    };

    // 3. 2-D FFT over the aperture; rows shifted along y are moved onto the common lattice
    // in between (shift theorem).
    fft_axis(&mut a, [pz, py, n], 1, &planner.plan_fft_forward(py));
    let kyf = TAU / (py as f64 * ap.dy_m);
    a.par_chunks_mut(py * n)
        .zip(row_offsets_m.par_iter())
        .for_each(|(plane, d)| {
            if *d == 0.0 {
                return;
            }
            for (qy, line) in plane.chunks_mut(n).enumerate() {
                let rot = Complex64::from_polar(1.0, -kyf * signed(qy, py) as f64 * d);
                for v in line.iter_mut() {
                    *v *= rot;
                }
            }
        });
    fft_axis(&mut a, [pz, py, n], 0, &planner.plan_fft_forward(pz));

    // 4-5. Matched filter and Stolt interpolation onto k_x,m = m Δk_x, then the inverse
    // FFT in x, per aperture spatial frequency; keep only the output range samples.
    let dkx = TAU / x_window;
    let k_max = ks[n - 1];
    let mx_data = (2.0 * k_max / dkx).ceil() as usize + 1;
    let mx = mx_data.max((x_window / opts.x_spacing_m).ceil() as usize);
    let dx = x_window / mx as f64;
    // Output range samples p with x = x_mf + p Δx, p from p_lo to p_hi (signed).
    let p_lo = ((opts.x_min_m - x_mf) / dx).floor() as i64;
    let p_hi = ((opts.x_max_m - x_mf) / dx).ceil() as i64;
    let nx = (p_hi - p_lo + 1) as usize;
    let ifft_x = planner.plan_fft_inverse(mx);
    let kzf = TAU / (pz as f64 * ap.dz_m);
    let range = x_mf - ap.x_m;
    // The weight of step 3; Δk_x / (2Δk) turns the sum over m into BP's sum over n.
    let amp = TAU * (x_ref - ap.x_m) / (ap.dy_m * ap.dz_m) * dkx / (2.0 * dk);
    // b[qz][qy][ix], ix over the kept range samples.
    let b: Vec<Complex64> = (0..pz * py)
        .into_par_iter()
        .flat_map_iter(|col| {
            let (qz, qy) = (col / py, col % py);
            let ky = kyf * signed(qy, py) as f64;
            let kz = kzf * signed(qz, pz) as f64;
            let kt2 = ky * ky + kz * kz;
            let src = &a[col * n..(col + 1) * n];
            let mf: Vec<Complex64> = src
                .iter()
                .zip(&ks)
                .map(|(s, k)| {
                    let q = 4.0 * k * k - kt2;
                    if q > 0.0 {
                        let kx = q.sqrt();
                        // Stationary-phase amplitude and Jacobian (module docs, step 4);
                        // zero beyond the largest angle the geometry allows.
                        let g = if kt2.sqrt() <= 2.0 * k * sin_max {
                            amp / kx
                        } else {
                            0.0
                        };
                        s * Complex64::from_polar(g, kx * range)
                    } else {
                        Complex64::new(0.0, 0.0)
                    }
                })
                .collect();
            let mut line = vec![Complex64::new(0.0, 0.0); mx];
            for (m, l) in line.iter_mut().enumerate().take(mx_data) {
                let kx = m as f64 * dkx;
                let k = 0.5 * (kx * kx + kt2).sqrt();
                let f = (k - ks[0]) / dk;
                if !(0.0..=(n - 1) as f64).contains(&f) {
                    continue;
                }
                let i0 = f.floor() as i64;
                // Weights normalised to sum 1 (samples past the band are zeros).
                let mut acc = Complex64::new(0.0, 0.0);
                let mut wsum = 0.0;
                for t in (i0 - 3)..=(i0 + 4) {
                    let wt = lanczos4(f - t as f64);
                    wsum += wt;
                    if let Some(v) = usize::try_from(t).ok().and_then(|t| mf.get(t)) {
                        acc += v * wt;
                    }
                }
                *l = acc / wsum;
            }
            ifft_x.process(&mut line);
            (p_lo..=p_hi).map(move |p| line[p.rem_euclid(mx as i64) as usize])
        })
        .collect();

    // 6. Cross-range: zero-insert to U × the padded size, inverse FFT in y and z, and crop
    // to the aperture's extent.
    let u = opts.cross_upsample;
    let (qy_n, qz_n) = (u * py, u * pz);
    let place = |q: usize, p: usize, qn: usize| {
        let s = signed(q, p);
        if s >= 0 {
            s as usize
        } else {
            (qn as i64 + s) as usize
        }
    };
    let mut c = vec![Complex64::new(0.0, 0.0); qz_n * qy_n * nx];
    for qz in 0..pz {
        for qy in 0..py {
            let dst = (place(qz, pz, qz_n) * qy_n + place(qy, py, qy_n)) * nx;
            let srco = (qz * py + qy) * nx;
            c[dst..dst + nx].copy_from_slice(&b[srco..srco + nx]);
        }
    }
    fft_axis(&mut c, [qz_n, qy_n, nx], 1, &planner.plan_fft_inverse(qy_n));
    fft_axis(&mut c, [qz_n, qy_n, nx], 0, &planner.plan_fft_inverse(qz_n));
    let out_ny = (ny - 1) * u + 1;
    let out_nz = (nz - 1) * u + 1;
    let scale = 1.0 / (py * pz) as f64;
    let mut values = Vec::with_capacity(out_nz * out_ny * nx);
    for iz in 0..out_nz {
        for iy in 0..out_ny {
            let o = (iz * qy_n + iy) * nx;
            values.extend(
                c[o..o + nx]
                    .iter()
                    .map(|z| Complex32::new((z.re * scale) as f32, (z.im * scale) as f32)),
            );
        }
    }
    if values
        .iter()
        .any(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(RadarError::NonFinite {
            what: "range-migration image value",
            pulse: 0,
        });
    }
    let grid = Grid::new(
        vec![
            GridAxis {
                world: WorldAxis::Z,
                origin_m: ap.z0_m,
                spacing_m: ap.dz_m / u as f64,
                len: out_nz,
            },
            GridAxis {
                world: WorldAxis::Y,
                origin_m: ap.y0_m,
                spacing_m: ap.dy_m / u as f64,
                len: out_ny,
            },
            GridAxis {
                world: WorldAxis::X,
                origin_m: x_mf + p_lo as f64 * dx,
                spacing_m: dx,
                len: nx,
            },
        ],
        vec![],
    )?;
    Ok(ComplexImage { grid, values })
}

/// Move a pulse recorded with its phase centres at `pulse.p_WTx`, `pulse.p_WRx` onto
/// nearby positions `p_WTx_to`, `p_WRx_to` (m): first-order motion compensation to the
/// reference point `p_ref` (m),
///
/// `s'(k_n) = s(k_n) exp(+j k_n (L(p_ref) - L'(p_ref)))`, `k_n = 2π f_n / c` (rad/m),
///
/// with `L` the two-way path from the recorded centres (through `slab` when given: the
/// exact refracted optical path of [`crate::Slab::optical_path_m`]) and `L'` the
/// free-space two-way path from the new ones. It is exact for a point at `p_ref`; for a
/// point p elsewhere the residual path error is
/// `(L(p) - L'(p)) - (L(p_ref) - L'(p_ref)) ≈ δ · (û_p - û_ref)` per leg for a move δ
/// (û the unit look directions), e.g. ≤ 0.2 mm for a 0.3 mm move and targets within 40°
/// of each other; through a slab of thickness d and index n, the slab's excess
/// `d (sqrt(n² - sin²θ) - cos θ)` per leg is removed as at `p_ref`, leaving
/// `≈ d (1 - 1/n) |sin²θ_p - sin²θ_ref| / 2` per leg (3 µm for a 3 mm lid of ε_r = 2.8).
pub fn motion_compensate(
    waveform: &Waveform,
    pulse: &BackprojectionPulse<'_>,
    p_WTx_to: &Vec3,
    p_WRx_to: &Vec3,
    p_ref: &Vec3,
    slab: Option<&crate::Slab>,
) -> Vec<Complex32> {
    let leg = |a: &Vec3| match slab {
        Some(sl) => sl.optical_path_m(a, p_ref),
        None => (p_ref - a).norm(),
    };
    let delta = leg(&pulse.p_WTx) + leg(&pulse.p_WRx)
        - (p_ref - p_WTx_to).norm()
        - (p_ref - p_WRx_to).norm();
    pulse
        .echo
        .iter()
        .enumerate()
        .map(|(n, s)| {
            let k = TAU * waveform.frequency_hz(n) / SPEED_OF_LIGHT_MPS;
            let z = Complex64::new(f64::from(s.re), f64::from(s.im))
                * Complex64::from_polar(1.0, k * delta);
            Complex32::new(z.re as f32, z.im as f32)
        })
        .collect()
}

/// Sample a complex image at the voxels of `grid`, by separable 8-tap Lanczos (a = 4)
/// interpolation with the range carrier removed: along x, samples are weighed with
/// `exp(-j κ (x_s - x_v))`, κ = `carrier_rad_per_m` (2 k_c for a two-way image whose
/// phase turns as `exp(+j 2 k_c x)`), so that what is interpolated is the slowly varying
/// envelope. Accurate to ~1e-3 where the image is sampled at ≥ 4× its (demodulated)
/// bandwidth in every direction. Every voxel needs 4 samples on each side in every
/// direction of the image's lattice; a voxel outside is an error.
pub fn resample_onto(
    image: &ComplexImage,
    grid: &Grid,
    carrier_rad_per_m: f64,
) -> Result<Vec<Complex32>, RadarError> {
    let g = &image.grid;
    let [az, ay, ax] = match g.axes.as_slice() {
        [z, y, x]
            if z.world == WorldAxis::Z && y.world == WorldAxis::Y && x.world == WorldAxis::X =>
        {
            [*z, *y, *x]
        }
        _ => {
            return Err(RadarError::Grid {
                reason: "resample_onto needs an image with axes [z, y, x]".into(),
            });
        }
    };
    let taps = |axis: &GridAxis, c: f64| -> Option<(usize, [f64; 8])> {
        let f = (c - axis.origin_m) / axis.spacing_m;
        let i0 = f.floor() as i64 - 3;
        if !(f.is_finite() && i0 >= 0 && (i0 + 7) < axis.len as i64) {
            return None;
        }
        let mut w = [0.0; 8];
        let mut sum = 0.0;
        for (t, wt) in w.iter_mut().enumerate() {
            *wt = lanczos4(f - (i0 + t as i64) as f64);
            sum += *wt;
        }
        for wt in &mut w {
            *wt /= sum;
        }
        Some((i0 as usize, w))
    };
    let (ny, nx) = (ay.len, ax.len);
    (0..grid.len())
        .into_par_iter()
        .map(|k| {
            let p = grid.position(k);
            let (Some((z0, wz)), Some((y0, wy)), Some((x0, wx))) =
                (taps(&az, p.z), taps(&ay, p.y), taps(&ax, p.x))
            else {
                return Err(RadarError::Grid {
                    reason: format!(
                        "voxel ({:.4}, {:.4}, {:.4}) m lies outside the interpolation support of the image",
                        p.x, p.y, p.z
                    ),
                });
            };
            let rot: [Complex64; 8] = std::array::from_fn(|t| {
                let xs = ax.coord(x0 + t);
                Complex64::from_polar(wx[t], -carrier_rad_per_m * (xs - p.x))
            });
            let mut acc = Complex64::new(0.0, 0.0);
            for (tz, wzt) in wz.iter().enumerate() {
                for (ty, wyt) in wy.iter().enumerate() {
                    let o = ((z0 + tz) * ny + (y0 + ty)) * nx + x0;
                    let line = &image.values[o..o + 8];
                    let mut l = Complex64::new(0.0, 0.0);
                    for (v, r) in line.iter().zip(&rot) {
                        l += Complex64::new(f64::from(v.re), f64::from(v.im)) * r;
                    }
                    acc += l * (wzt * wyt);
                }
            }
            Ok(Complex32::new(acc.re as f32, acc.im as f32))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanczos_interpolates_a_slow_tone() {
        // A tone at 5 % of the sample rate, read between samples, to 1e-3 (normalised
        // 8-tap Lanczos).
        let v: Vec<f64> = (0..64).map(|i| (0.05 * TAU * i as f64).cos()).collect();
        for x in [20.25, 31.5, 40.9] {
            let i0 = f64::floor(x) as i64;
            let taps = (i0 - 3)..=(i0 + 4);
            let wsum: f64 = taps.clone().map(|t| lanczos4(x - t as f64)).sum();
            let s: f64 = taps
                .map(|t| v[t as usize] * lanczos4(x - t as f64))
                .sum::<f64>()
                / wsum;
            assert!((s - (0.05 * TAU * x).cos()).abs() < 1e-3, "{x}: {s}");
        }
        assert_eq!(signed(5, 8), -3);
        assert_eq!(signed(3, 8), 3);
        assert_eq!(signed(2, 5), 2);
        assert_eq!(signed(3, 5), -2);
    }
}
