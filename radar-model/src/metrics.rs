//! Image-quality metrics: where each object's peak landed, the shape of its response
//! (3 dB widths, PSLR, ISLR along each array axis), its coherent gain against a reference
//! image, whether neighbouring objects are resolved, and global sharpness (entropy,
//! contrast).
//!
//! # Inputs
//! A magnitude [`Image`] and, when available, the complex image it came from
//! ([`crate::backproject`]'s output, same grid): [`MetricsInput`]. Peaks, pairs, entropy
//! and contrast use the magnitude; cuts and peak values use the complex image if given,
//! else the magnitude.
//!
//! # Peaks
//! * **Peaks**: local maxima of the magnitude over the full 3^d − 1 neighbourhood that
//!   stand within `floor_db` of the image maximum; positions first refined by a parabola
//!   through the peak and its two neighbours along each axis.
//! * **Object peak**: the strongest peak within a quarter of a resolution cell of the
//!   object's reference (its specular point or line, [`crate::Reference`]), or failing
//!   that the nearest peak; distances are measured along the image's own axes only.
//! * **Band-limited refinement**: starting from the parabolic estimate, three sweeps of
//!   coordinate ascent: along each array axis k the interpolated `|I|` (below) is
//!   maximised over `[i_k − 1, i_k + 1]` (i the peak voxel) by a search on the 1/M grid
//!   followed by golden section to 1e-6 voxel. The result `x*` (fractional index) gives
//!   `peak_m`, `position_error_m`, `within_quarter_cell` and the peak value `I(x*)`.
//!
//! # Interpolation
//! * **Complex image** (`kaiser_sinc`): separable windowed sinc with the local carrier
//!   removed,
//!
//!   ```text
//!   I(x) = Σ_i Π_a w(x_a − i_a) · exp(j φ_a (x_a − i_a)) · I_i,
//!   w(u) = sinc(u) · I0(β sqrt(1 − (u/H)²)) / I0(β)  (|u| < H),   H = 16, β = 12,
//!   ```
//!
//!   weights normalised to unit sum (over the taps inside the image) and
//!   `φ_a = arg Σ_i I_{i+e_a} I_i*` (rad/sample) the carrier along axis a, estimated on the
//!   line through the peak voxel over ±H samples (in range it is `2 k_c Δ`). The
//!   interpolator is exact at the samples; for an image whose spectrum, once the carrier
//!   is removed, lies within ±0.38 of the sampling rate (at least 1.3 samples per
//!   resolution cell) its error is below 1e-5 of the peak (unit test
//!   `sinc_interpolator_is_accurate_to_0_38_of_the_sampling_rate`). Within H samples of an
//!   image edge the support shrinks symmetrically to the h samples available on each side
//!   (β scaled by h/H), so the kernel stays centred but is less accurate there.
//! * **Magnitude only** (`keys_cubic`): Keys cubic convolution (a = −1/2) of `|I|`, exact
//!   for quadratics. `|I|` is not band-limited (it has cusps at the nulls), so nulls come
//!   out shallower and PSLR/ISLR less exact unless the voxel is well below the resolution
//!   cell; pass the complex image when you have it.
//!
//! # Cuts, widths, PSLR, ISLR
//! Along each array axis k a cut through `x*`: `c(t) = |I(x* + (t − x*_k) e_k)|` sampled at
//! `t_j = x*_k + j/M` (M = `oversample`, 16 by default) over the whole axis, step
//! `h = Δ_k / M` (m). With `c_0 = c(x*_k)`:
//!
//! * **3 dB width** `δ = (t_r − t_l) Δ_k` (m) between the crossings of `c_0/√2` nearest
//!   to the peak, linear between fine samples (error O(h²)); `None` where the cut leaves
//!   the image first.
//! * **Main lobe**: from each 3 dB crossing outward to the first local minimum of the fine
//!   cut: the first null for a clean response (±1 cell for the sinc, ±2 for Hann).
//!   A side whose first minimum lies farther than `mainlobe_limit_widths · δ` (2.5 δ)
//!   from the peak (no clean null: a Gaussian cross-range cut) is bounded there instead,
//!   and a side that reaches the end of the cut is bounded by it; `mainlobe_from_nulls`
//!   says whether both bounds are minima.
//! * **Sidelobe region S**: the rest of the cut, within `sidelobe_extent_m` of the peak
//!   when set, less the fine samples closer to another object's peak (along the image
//!   axes) than the larger main-lobe half-extent, so that a neighbour's main lobe is not
//!   counted as a sidelobe.
//! * **PSLR** `= 20 log10(max_S c / c_0)` (dB) and **ISLR**
//!   `= 10 log10(Σ_S c² / Σ_main c²)` (dB; the uniform step cancels), the definitions of
//!   Cumming & Wong, *Digital Processing of SAR Data* (2005), §2.5, with the main lobe
//!   between the first nulls. For the unweighted sinc (the image of a rectangular
//!   spectrum): δ = 0.886 cells, PSLR = −13.26 dB and, over an unbounded cut,
//!   ISLR = 10 log10(π / (2 Si(2π)) − 1) = −9.68 dB; Hann: δ = 1.44 cells, PSLR −31.5 dB
//!   (Harris 1978, table 1). ISLR depends on the cut's extent: a finite cut
//!   misses the far sidelobe energy (for the sinc, 1/(π² T) of the total beyond ±T cells).
//!   Values are clamped at ±300 dB instead of ±∞.
//!
//! # Gain, pairs, sharpness
//! * **Peak gain** against a reference image (e.g. the ideal, noise-free run of the same
//!   scene): `G = I(x*) / I_ref(x*_ref)`, each the refined peak of the same object found
//!   the same way in its own image; `peak_gain_db = 20 log10 |G|` (the coherent gain loss
//!   when negative) and, if both images are complex, `peak_phase_rad = arg G`.
//! * **Pairs**: each object with its nearest other object, listed once. `dip_db` is the
//!   drop from the weaker of the two (sampled) peaks to the minimum along the straight
//!   line between them (multilinear magnitude); for a link, the peak used is the one that
//!   faces the partner (of the link's peaks within a quarter cell, the nearest to the
//!   partner's peak), so the dip is measured across the gap between the two objects
//!   (`peaks_m` reports both). A pair is **resolved** when the two
//!   objects have distinct peaks, each within a quarter of a resolution cell of its
//!   object, and the dip is at least 1 dB (about Rayleigh's criterion).
//! * **Entropy**: `H = −Σ p_i ln p_i`, `p_i = |I_i|² / Σ |I|²` (nats): lower is sharper.
//! * **Contrast**: `C = std(|I|²) / mean(|I|²)` (population std, dimensionless): 0 for a
//!   uniform image, 1 for fully developed speckle, `sqrt(N − 1)` for one bright voxel.
//!
//! Everything is computed in f64, sequentially within an object (objects in parallel,
//! collected in order), so results do not depend on the thread count.

use crate::{Complex32, Complex64, Image, Reference, Vec3};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::f64::consts::{PI, SQRT_2};
use std::sync::OnceLock;

/// An object to look for in the image.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricObject {
    /// Name (as in the scene).
    pub name: String,
    /// Where its image should be.
    pub reference: Reference,
}

/// Settings of [`evaluate`] and [`evaluate_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsConfig {
    /// Resolution cell used by the quarter-cell test (m, > 0).
    pub resolution_cell_m: f64,
    /// Peaks weaker than this below the image maximum are ignored (dB, < 0).
    pub floor_db: f64,
    /// Smallest dip that counts as resolved (dB).
    pub resolved_dip_db: f64,
    /// Fine samples per voxel along each cut, M (≥ 1; 16 by default).
    pub oversample: usize,
    /// A main-lobe side without a first minimum within this many 3 dB widths of the peak
    /// is bounded there (dimensionless, > 0; 2.5 by default).
    pub mainlobe_limit_widths: f64,
    /// Half-extent of the sidelobe region around the peak (m, > 0); `None`: the whole cut.
    pub sidelobe_extent_m: Option<f64>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            resolution_cell_m: 0.05,
            floor_db: -30.0,
            resolved_dip_db: 1.0,
            oversample: 16,
            mainlobe_limit_widths: 2.5,
            sidelobe_extent_m: None,
        }
    }
}

impl MetricsConfig {
    /// Check every field (see the field docs).
    pub fn validate(&self) -> Result<(), MetricsError> {
        let bad = |name: &'static str, value: f64, reason: &'static str| {
            Err(MetricsError::Config {
                name,
                value,
                reason,
            })
        };
        if !(self.resolution_cell_m.is_finite() && self.resolution_cell_m > 0.0) {
            return bad(
                "resolution_cell_m",
                self.resolution_cell_m,
                "must be finite and > 0",
            );
        }
        if !self.floor_db.is_finite() {
            return bad("floor_db", self.floor_db, "must be finite");
        }
        if !self.resolved_dip_db.is_finite() {
            return bad("resolved_dip_db", self.resolved_dip_db, "must be finite");
        }
        if self.oversample == 0 || self.oversample > 1024 {
            return bad(
                "oversample",
                self.oversample as f64,
                "must be between 1 and 1024",
            );
        }
        if !(self.mainlobe_limit_widths.is_finite() && self.mainlobe_limit_widths > 0.0) {
            return bad(
                "mainlobe_limit_widths",
                self.mainlobe_limit_widths,
                "must be finite and > 0",
            );
        }
        if let Some(e) = self.sidelobe_extent_m
            && !(e.is_finite() && e > 0.0)
        {
            return bad("sidelobe_extent_m", e, "must be finite and > 0");
        }
        Ok(())
    }

    /// This config with every invalid field replaced by its default.
    fn sanitized(&self) -> Self {
        let d = Self::default();
        let ok = |v: f64| v.is_finite() && v > 0.0;
        Self {
            resolution_cell_m: if ok(self.resolution_cell_m) {
                self.resolution_cell_m
            } else {
                d.resolution_cell_m
            },
            floor_db: if self.floor_db.is_finite() {
                self.floor_db
            } else {
                d.floor_db
            },
            resolved_dip_db: if self.resolved_dip_db.is_finite() {
                self.resolved_dip_db
            } else {
                d.resolved_dip_db
            },
            oversample: if (1..=1024).contains(&self.oversample) {
                self.oversample
            } else {
                d.oversample
            },
            mainlobe_limit_widths: if ok(self.mainlobe_limit_widths) {
                self.mainlobe_limit_widths
            } else {
                d.mainlobe_limit_widths
            },
            sidelobe_extent_m: self.sidelobe_extent_m.filter(|e| ok(*e)),
        }
    }
}

/// What can go wrong in [`evaluate_with`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// The complex values do not match the grid.
    #[error("{which} complex image has {got} values, its grid has {expected}")]
    ComplexLength {
        /// "image" or "reference".
        which: &'static str,
        /// Grid size.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The magnitude image does not match its grid.
    #[error("{which} image has {got} values, its grid has {expected}")]
    ImageLength {
        /// "image" or "reference".
        which: &'static str,
        /// Grid size.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{which} {what} value at flat index {index} is not finite")]
    NonFinite {
        /// "image" or "reference".
        which: &'static str,
        /// "magnitude" or "complex".
        what: &'static str,
        /// Flat (row-major) index.
        index: usize,
    },
    /// A setting is out of range.
    #[error("metrics setting {name} = {value} is out of range: {reason}")]
    Config {
        /// Field of [`MetricsConfig`].
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
}

/// An image to evaluate: its magnitude and, optionally, the complex values it came from.
#[derive(Debug, Clone, Copy)]
pub struct MetricsInput<'a> {
    /// Magnitude image (linear, `values[k] = |complex[k]|`).
    pub image: &'a Image,
    /// Complex image on the same grid, row-major (as [`crate::backproject`] returns it).
    pub complex: Option<&'a [Complex32]>,
}

impl<'a> MetricsInput<'a> {
    /// A magnitude-only input.
    pub fn magnitude(image: &'a Image) -> Self {
        Self {
            image,
            complex: None,
        }
    }

    /// A magnitude image with its complex values.
    pub fn complex(image: &'a Image, complex: &'a [Complex32]) -> Self {
        Self {
            image,
            complex: Some(complex),
        }
    }

    fn check(&self, which: &'static str) -> Result<(), MetricsError> {
        let n = self.image.grid.len();
        if self.image.values.len() != n {
            return Err(MetricsError::ImageLength {
                which,
                expected: n,
                got: self.image.values.len(),
            });
        }
        if let Some(index) = self.image.values.iter().position(|v| !v.is_finite()) {
            return Err(MetricsError::NonFinite {
                which,
                what: "magnitude",
                index,
            });
        }
        if let Some(c) = self.complex {
            if c.len() != n {
                return Err(MetricsError::ComplexLength {
                    which,
                    expected: n,
                    got: c.len(),
                });
            }
            if let Some(index) = c
                .iter()
                .position(|z| !(z.re.is_finite() && z.im.is_finite()))
            {
                return Err(MetricsError::NonFinite {
                    which,
                    what: "complex",
                    index,
                });
            }
        }
        Ok(())
    }
}

/// Which interpolator the cuts used (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CutInterpolation {
    /// Carrier-removed Kaiser-windowed sinc on the complex image.
    KaiserSinc,
    /// Keys cubic convolution on the magnitude.
    KeysCubic,
}

/// The response of one object along one array axis (see the module docs).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct CutMetrics {
    /// 3 dB (half-power) width (m); null where the cut leaves the image first.
    pub width_3db_m: Option<f64>,
    /// Peak-to-sidelobe ratio (dB, ≤ 0 for a clean response); null without a sidelobe
    /// region.
    pub pslr_db: Option<f64>,
    /// Integrated sidelobe ratio (dB); null without a sidelobe region.
    pub islr_db: Option<f64>,
    /// Main-lobe extent from the peak toward lower and higher index (m, both ≥ 0).
    pub mainlobe_m: Option<[f64; 2]>,
    /// True if both main-lobe bounds are first minima (nulls).
    pub mainlobe_from_nulls: bool,
}

/// What was found for one object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectMetrics {
    /// Object name.
    pub name: String,
    /// Refined peak position in the world frame (m); null if the image has no peak.
    pub peak_m: Option<[f64; 3]>,
    /// Sampled peak magnitude relative to the image maximum (dB).
    pub peak_db: Option<f64>,
    /// Distance from the peak to the object's reference, along the image axes (m).
    pub position_error_m: Option<f64>,
    /// True if the peak lies within a quarter of a resolution cell of the object.
    pub within_quarter_cell: bool,
    /// 3 dB width along each image axis ("x", "y", "z") through the peak (m): the same as
    /// `cuts[axis].width_3db_m`.
    pub widths_3db_m: BTreeMap<String, Option<f64>>,
    /// Interpolated magnitude at the refined peak, `|I(x*)|` (linear, image units).
    pub peak_value: Option<f64>,
    /// Response along each image axis ("x", "y", "z") through the refined peak.
    pub cuts: BTreeMap<String, CutMetrics>,
    /// Peak gain against the reference image, `20 log10 |G|` (dB); null without one.
    pub peak_gain_db: Option<f64>,
    /// Phase of the peak against the reference, `arg G` (rad, in (−π, π]); null unless
    /// both images are complex.
    pub peak_phase_rad: Option<f64>,
}

/// Two neighbouring objects.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairMetrics {
    /// First object.
    pub a: String,
    /// Second object.
    pub b: String,
    /// Distance between their references along the image axes (m).
    pub separation_m: f64,
    /// Drop from the weaker peak to the minimum between the peaks (dB); null without two
    /// distinct peaks.
    pub dip_db: Option<f64>,
    /// Resolved, as defined in the module docs.
    pub resolved: bool,
    /// The two peaks the dip was measured between (m): for a link, its peak that faces the
    /// partner.
    pub peaks_m: Option<[[f64; 3]; 2]>,
}

/// All metrics of one image.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Per object, in the order given.
    pub objects: Vec<ObjectMetrics>,
    /// Neighbouring pairs.
    pub pairs: Vec<PairMetrics>,
    /// Image entropy (nats).
    pub entropy: f64,
    /// Image contrast std(|I|²)/mean(|I|²) (dimensionless).
    pub contrast: f64,
    /// Largest magnitude in the image (linear, the 0 dB reference).
    pub max_value: f64,
    /// The resolution cell used (m).
    pub resolution_cell_m: f64,
    /// True if every pair is resolved and every object peak is within a quarter cell.
    pub all_resolved: bool,
    /// Interpolator used for the cuts and peak values.
    pub interpolation: CutInterpolation,
}

struct Peak {
    voxel: usize,
    pos: Vec3,
    /// Parabolic fractional index.
    frac: [f64; 3],
    value: f64,
}

fn neighbours(dims: &[usize], idx: &[usize; 3]) -> Vec<[usize; 3]> {
    let d = dims.len();
    let mut out = Vec::new();
    for code in 0..3usize.pow(d as u32) {
        let mut j = *idx;
        let mut c = code;
        let mut same = true;
        let mut ok = true;
        for k in 0..d {
            let step = (c % 3) as isize - 1;
            c /= 3;
            if step != 0 {
                same = false;
            }
            let v = idx[k] as isize + step;
            if v < 0 || v >= dims[k] as isize {
                ok = false;
            } else {
                j[k] = v as usize;
            }
        }
        if ok && !same {
            out.push(j);
        }
    }
    out
}

fn find_peaks(image: &Image, floor: f64) -> Vec<Peak> {
    let g = &image.grid;
    let dims = g.shape();
    let d = dims.len();
    let v = |j: &[usize]| f64::from(image.values[g.ravel(j)]);
    let mut peaks = Vec::new();
    for k in 0..g.len() {
        let val = f64::from(image.values[k]);
        if val < floor || val <= 0.0 {
            continue;
        }
        let idx = g.unravel(k);
        let is_max = neighbours(&dims, &idx).iter().all(|j| {
            let nv = v(&j[..d]);
            let nk = g.ravel(&j[..d]);
            nv < val || (nv == val && nk > k)
        });
        if !is_max {
            continue;
        }
        // Parabolic refinement per axis.
        let mut f = [0f64; 3];
        for k2 in 0..d {
            f[k2] = idx[k2] as f64;
            if idx[k2] == 0 || idx[k2] + 1 >= dims[k2] {
                continue;
            }
            let mut l = idx;
            l[k2] -= 1;
            let mut r = idx;
            r[k2] += 1;
            let (yl, yr) = (v(&l[..d]), v(&r[..d]));
            let den = yl - 2.0 * val + yr;
            if den < 0.0 {
                f[k2] += (0.5 * (yl - yr) / den).clamp(-0.5, 0.5);
            }
        }
        peaks.push(Peak {
            voxel: k,
            pos: g.position_f(&f[..d]),
            frac: f,
            value: val,
        });
    }
    peaks
}

// ---------------------------------------------------------------------------------------
// Interpolation.

/// Half-length H of the windowed sinc (taps per side).
const SINC_HALF: usize = 16;
/// Kaiser window shape β.
const KAISER_BETA: f64 = 12.0;
/// Table of the Kaiser window against s = (u/H)², s in [0, 1].
const KAISER_TABLE_LEN: usize = 4096;

/// Modified Bessel function of the first kind, order 0, by its power series
/// `Σ ((x/2)^k / k!)²` (converges for all x; used for x ≤ 12).
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let (mut term, mut sum, mut k) = (1.0f64, 1.0f64, 1.0f64);
    while term > 1e-17 * sum {
        term *= q / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// I0 by the polynomial approximations of Abramowitz & Stegun 9.8.1-9.8.2 (relative
/// error below 2e-7), for the shrunken kernels near the image edges.
fn bessel_i0_fast(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 3.75 {
        let t = (ax / 3.75).powi(2);
        1.0 + t
            * (3.515_622_9
                + t * (3.089_942_4
                    + t * (1.206_749_2 + t * (0.265_973_2 + t * (0.036_076_8 + t * 0.004_581_3)))))
    } else {
        let t = 3.75 / ax;
        let p = 0.398_942_28
            + t * (0.013_285_92
                + t * (0.002_253_19
                    + t * (-0.001_575_65
                        + t * (0.009_162_81
                            + t * (-0.020_577_06
                                + t * (0.026_355_37 + t * (-0.016_476_33 + t * 0.003_923_77)))))));
        p * ax.exp() / ax.sqrt()
    }
}

fn kaiser_table() -> &'static [f64] {
    static TABLE: OnceLock<Vec<f64>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let norm = bessel_i0(KAISER_BETA);
        (0..=KAISER_TABLE_LEN)
            .map(|i| {
                let s = i as f64 / KAISER_TABLE_LEN as f64;
                bessel_i0(KAISER_BETA * (1.0 - s).max(0.0).sqrt()) / norm
            })
            .collect()
    })
}

/// Kaiser window at u (samples): linear in the table over s = (u/H)², where the window is
/// analytic, so the table error is below 3e-7.
fn kaiser(u: f64) -> f64 {
    let s = (u / SINC_HALF as f64).powi(2);
    if s >= 1.0 {
        return 0.0;
    }
    let t = kaiser_table();
    let x = s * KAISER_TABLE_LEN as f64;
    let i = (x as usize).min(KAISER_TABLE_LEN - 1);
    let f = x - i as f64;
    t[i] * (1.0 - f) + t[i + 1] * f
}

/// Keys cubic convolution kernel, a = −1/2.
fn keys(u: f64) -> f64 {
    let a = -0.5;
    let x = u.abs();
    if x <= 1.0 {
        ((a + 2.0) * x - (a + 3.0)) * x * x + 1.0
    } else if x < 2.0 {
        ((a * x - 5.0 * a) * x + 8.0 * a) * x - 4.0 * a
    } else {
        0.0
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kernel {
    Sinc,
    Cubic,
}

impl Kernel {
    fn half(self) -> usize {
        match self {
            Kernel::Sinc => SINC_HALF,
            Kernel::Cubic => 2,
        }
    }

    /// Weights of the samples `first..first + out.len()` for position `x` on an axis whose
    /// usable samples are `lo..=hi` (x within [lo, hi]); normalised to unit sum. Near the
    /// ends the support shrinks symmetrically to the `h` samples available on each side
    /// (the sinc's Kaiser window scaled with it, the cubic becoming linear at h = 1), so
    /// the kernel stays centred on x.
    fn taps(self, x: f64, lo: usize, hi: usize, out: &mut Vec<f64>) -> usize {
        out.clear();
        let r = x.round();
        let nearest = (r.max(lo as f64) as usize).min(hi);
        if (x - r).abs() < 1e-9 || lo >= hi {
            out.push(1.0);
            return nearest;
        }
        let fl = (x.floor().max(lo as f64) as usize).min(hi - 1);
        let h = self.half().min(fl - lo + 1).min(hi - fl);
        let first = fl + 1 - h;
        let u0 = x - first as f64;
        match self {
            Kernel::Sinc => {
                // sin(π (x − i)) alternates in sign with i: one sine per position.
                let s0 = (PI * u0).sin();
                let beta = KAISER_BETA * h as f64 / SINC_HALF as f64;
                let norm = if h < SINC_HALF {
                    bessel_i0_fast(beta)
                } else {
                    1.0
                };
                for m in 0..2 * h {
                    let u = u0 - m as f64;
                    let s = if m % 2 == 0 { s0 } else { -s0 };
                    let win = if h == SINC_HALF {
                        kaiser(u)
                    } else {
                        let q = 1.0 - (u / h as f64).powi(2);
                        if q > 0.0 {
                            bessel_i0_fast(beta * q.sqrt()) / norm
                        } else {
                            0.0
                        }
                    };
                    out.push(s / (PI * u) * win);
                }
            }
            Kernel::Cubic => {
                for m in 0..2 * h {
                    let u = u0 - m as f64;
                    out.push(if h >= 2 { keys(u) } else { 1.0 - u.abs() });
                }
            }
        }
        let sum: f64 = out.iter().sum();
        if sum.abs() < 1e-12 {
            // Cannot happen for x inside [lo, hi]; fall back to the nearest sample.
            out.clear();
            out.push(1.0);
            return nearest;
        }
        out.iter_mut().for_each(|w| *w /= sum);
        first
    }
}

/// The image as the interpolator sees it.
struct Field<'a> {
    mag: &'a [f32],
    complex: Option<&'a [Complex32]>,
    shape: [usize; 3],
    strides: [usize; 3],
    d: usize,
    kernel: Kernel,
}

/// A line along one axis at fixed fractional coordinates in the others, carrier removed:
/// `values[i − start] = I(.., i, ..) · exp(−j φ (i − start))`.
struct Line {
    start: usize,
    phi: f64,
    values: Vec<Complex64>,
}

impl<'a> Field<'a> {
    fn new(input: &MetricsInput<'a>) -> Self {
        let g = &input.image.grid;
        let d = g.axes.len();
        let mut shape = [1usize; 3];
        for (k, a) in g.axes.iter().enumerate() {
            shape[k] = a.len;
        }
        let mut strides = [0usize; 3];
        let mut s = 1;
        for k in (0..d).rev() {
            strides[k] = s;
            s *= shape[k];
        }
        Self {
            mag: &input.image.values,
            complex: input.complex,
            shape,
            strides,
            d,
            kernel: if input.complex.is_some() {
                Kernel::Sinc
            } else {
                Kernel::Cubic
            },
        }
    }

    fn at(&self, k: usize) -> Complex64 {
        match self.complex {
            Some(c) => Complex64::new(f64::from(c[k].re), f64::from(c[k].im)),
            None => Complex64::new(f64::from(self.mag[k]), 0.0),
        }
    }

    /// Carrier per axis (rad/sample) estimated along the lines through `voxel`.
    fn carriers(&self, voxel: &[usize; 3]) -> [f64; 3] {
        let mut phi = [0.0; 3];
        if self.complex.is_none() {
            return phi;
        }
        let base: usize = (0..self.d).map(|a| voxel[a] * self.strides[a]).sum();
        for (k, p) in phi.iter_mut().enumerate().take(self.d) {
            let n = self.shape[k];
            let lo = voxel[k].saturating_sub(SINC_HALF);
            let hi = (voxel[k] + SINC_HALF).min(n - 1);
            let mut acc = Complex64::new(0.0, 0.0);
            for i in lo..hi {
                let a = self.at(base - voxel[k] * self.strides[k] + i * self.strides[k]);
                let b = self.at(base - voxel[k] * self.strides[k] + (i + 1) * self.strides[k]);
                acc += b * a.conj();
            }
            *p = if acc.norm() > 0.0 { acc.arg() } else { 0.0 };
        }
        phi
    }

    /// The line along `axis` through the fractional point `p`, samples `i0..=i1`.
    fn line(&self, p: &[f64; 3], axis: usize, phi: &[f64; 3], i0: usize, i1: usize) -> Line {
        let mut combos: Vec<(usize, Complex64)> = vec![(0, Complex64::new(1.0, 0.0))];
        let mut taps = Vec::new();
        for a in 0..self.d {
            if a == axis {
                continue;
            }
            let first = self.kernel.taps(p[a], 0, self.shape[a] - 1, &mut taps);
            let mut next = Vec::with_capacity(combos.len() * taps.len());
            for &(off, w) in &combos {
                for (m, &t) in taps.iter().enumerate() {
                    let i = first + m;
                    let c = Complex64::from_polar(t, phi[a] * (p[a] - i as f64));
                    next.push((off + i * self.strides[a], w * c));
                }
            }
            combos = next;
        }
        let values = (i0..=i1)
            .map(|i| {
                let base = i * self.strides[axis];
                let z: Complex64 = combos.iter().map(|&(off, w)| w * self.at(base + off)).sum();
                z * Complex64::from_polar(1.0, -phi[axis] * (i - i0) as f64)
            })
            .collect();
        Line {
            start: i0,
            phi: phi[axis],
            values,
        }
    }

    /// The interpolated value at `t` (index along the line's axis) from `line`.
    fn along(&self, line: &Line, t: f64, taps: &mut Vec<f64>) -> Complex64 {
        let hi = line.start + line.values.len() - 1;
        let first = self.kernel.taps(t, line.start, hi, taps);
        let z: Complex64 = taps
            .iter()
            .enumerate()
            .map(|(m, &w)| line.values[first - line.start + m] * w)
            .sum();
        z * Complex64::from_polar(1.0, line.phi * (t - line.start as f64))
    }

    /// A line along `axis` wide enough to interpolate anywhere in `[lo, hi]`.
    fn local_line(&self, p: &[f64; 3], axis: usize, phi: &[f64; 3], lo: f64, hi: f64) -> Line {
        let n = self.shape[axis];
        let h = self.kernel.half();
        let i0 = (lo.floor().max(0.0) as usize).saturating_sub(h);
        let i1 = ((hi.ceil().max(0.0) as usize) + h).min(n - 1);
        self.line(p, axis, phi, i0, i1)
    }

    /// Interpolated complex value at the fractional point `p`.
    fn value_at(&self, p: &[f64; 3], phi: &[f64; 3]) -> Complex64 {
        let line = self.local_line(p, 0, phi, p[0], p[0]);
        self.along(&line, p[0], &mut Vec::new())
    }

    /// Band-limited peak refinement (module docs), within ±1 voxel of `voxel`.
    fn refine(&self, start: [f64; 3], voxel: &[usize; 3], phi: &[f64; 3], os: usize) -> [f64; 3] {
        let mut p = start;
        let mut taps = Vec::new();
        for (k, pk) in p.iter_mut().enumerate().take(self.d) {
            let (lo, hi) = self.bracket(voxel, k);
            *pk = pk.clamp(lo, hi);
        }
        for _sweep in 0..3 {
            for k in 0..self.d {
                if self.shape[k] < 2 {
                    continue;
                }
                let (lo, hi) = self.bracket(voxel, k);
                let line = self.local_line(&p, k, phi, lo, hi);
                let mut f = |t: f64| self.along(&line, t, &mut taps).norm();
                // Grid search on the 1/M lattice, then golden section around the best.
                let steps = (((hi - lo) * os as f64).round() as usize).max(1);
                let mut best = (p[k], f(p[k]));
                for s in 0..=steps {
                    let t = lo + (hi - lo) * s as f64 / steps as f64;
                    let v = f(t);
                    if v > best.1 {
                        best = (t, v);
                    }
                }
                let h = (hi - lo) / steps as f64;
                let (mut a, mut b) = ((best.0 - h).max(lo), (best.0 + h).min(hi));
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let mut c = b - g * (b - a);
                let mut dd = a + g * (b - a);
                let (mut fc, mut fd) = (f(c), f(dd));
                while b - a > 1e-6 {
                    if fc >= fd {
                        b = dd;
                        dd = c;
                        fd = fc;
                        c = b - g * (b - a);
                        fc = f(c);
                    } else {
                        a = c;
                        c = dd;
                        fc = fd;
                        dd = a + g * (b - a);
                        fd = f(dd);
                    }
                }
                let t = 0.5 * (a + b);
                let v = f(t);
                p[k] = if v >= best.1 { t } else { best.0 };
            }
        }
        p
    }

    /// The refinement interval along axis k: `[i_k − 1, i_k + 1]` within the image.
    fn bracket(&self, voxel: &[usize; 3], k: usize) -> (f64, f64) {
        let lo = voxel[k].saturating_sub(1) as f64;
        let hi = (voxel[k] + 1).min(self.shape[k] - 1) as f64;
        (lo, hi)
    }

    /// The fine cut along `axis` through `p`: magnitudes at `t_j = p_axis + (j − j0)/os`
    /// over the whole axis, and j0.
    fn cut(&self, p: &[f64; 3], axis: usize, phi: &[f64; 3], os: usize) -> (Vec<f64>, usize) {
        let n = self.shape[axis];
        let x = p[axis];
        let osf = os as f64;
        let j0 = (x * osf + 1e-9).floor() as usize;
        let right = (((n - 1) as f64 - x) * osf + 1e-9).floor() as usize;
        let line = self.line(p, axis, phi, 0, n - 1);
        let half = self.kernel.half();
        // The weights depend only on the fractional part of t (period os in j) and on the
        // support h (smaller near the ends): cache them by (h, j mod os).
        let mut cache: Vec<Option<Vec<f64>>> = vec![None; (half + 1) * os];
        let mags = (0..=(j0 + right))
            .map(|j| {
                let t = (x + (j as f64 - j0 as f64) / osf).clamp(0.0, (n - 1) as f64);
                let r = t.round();
                if (t - r).abs() < 1e-9 {
                    return line.values[r as usize].norm();
                }
                let fl = (t.floor() as usize).min(n - 2);
                let h = half.min(fl + 1).min(n - 1 - fl);
                let w = cache[h * os + j % os].get_or_insert_with(|| {
                    let mut v = Vec::new();
                    self.kernel.taps(t, 0, n - 1, &mut v);
                    v
                });
                let first = fl + 1 - h;
                let z: Complex64 = w
                    .iter()
                    .enumerate()
                    .map(|(m, &wm)| line.values[first + m] * wm)
                    .sum();
                z.norm()
            })
            .collect();
        (mags, j0)
    }
}

/// Width, main lobe, PSLR and ISLR of one fine cut `m` with the peak at `j0` and step
/// `h_m` (m) (module docs). `other_d2[j]`: squared distance (m²) from fine sample j to the
/// nearest other object's peak, if there are other objects.
fn analyse_cut(
    m: &[f64],
    j0: usize,
    h_m: f64,
    other_d2: Option<&[f64]>,
    cfg: &MetricsConfig,
) -> CutMetrics {
    let mut out = CutMetrics::default();
    let n = m.len();
    let peak = m[j0];
    if !(peak > 0.0 && peak.is_finite()) {
        return out;
    }
    let half = peak / SQRT_2;
    // 3 dB crossings (fine-index units, fractional) and the first samples beyond them.
    let mut left = None;
    let mut j = j0;
    while j > 0 {
        let (a, b) = (m[j - 1], m[j]);
        if a < half {
            left = Some(((j - 1) as f64 + (half - a) / (b - a), j - 1));
            break;
        }
        j -= 1;
    }
    let mut right = None;
    let mut j = j0;
    while j + 1 < n {
        let (a, b) = (m[j], m[j + 1]);
        if b < half {
            right = Some((j as f64 + (a - half) / (a - b), j + 1));
            break;
        }
        j += 1;
    }
    let (Some((tl, jl3)), Some((tr, jr3))) = (left, right) else {
        return out;
    };
    let width = (tr - tl) * h_m;
    out.width_3db_m = Some(width);
    // Main-lobe bounds.
    let limit = (cfg.mainlobe_limit_widths * width / h_m).ceil() as usize;
    let mut nulls = true;
    let mut jr = jr3;
    while jr + 1 < n && m[jr + 1] <= m[jr] {
        jr += 1;
    }
    if jr + 1 >= n {
        nulls = false;
    }
    if jr - j0 > limit {
        jr = j0 + limit;
        nulls = false;
    }
    let mut jl = jl3;
    while jl > 0 && m[jl - 1] <= m[jl] {
        jl -= 1;
    }
    if jl == 0 {
        nulls = false;
    }
    if j0 - jl > limit {
        jl = j0 - limit;
        nulls = false;
    }
    out.mainlobe_m = Some([(j0 - jl) as f64 * h_m, (jr - j0) as f64 * h_m]);
    out.mainlobe_from_nulls = nulls;
    // Sidelobe region.
    let radius = (j0 - jl).max(jr - j0) as f64 * h_m;
    let extent = cfg.sidelobe_extent_m.map(|e| (e / h_m).floor() as usize);
    let in_s = |j: usize| {
        if (jl..=jr).contains(&j) {
            return false;
        }
        if let Some(e) = extent
            && j.abs_diff(j0) > e
        {
            return false;
        }
        other_d2.is_none_or(|d2| d2[j] >= radius * radius)
    };
    let main_e: f64 = m[jl..=jr].iter().map(|v| v * v).sum();
    let mut side_e = 0.0;
    let mut side_max = 0.0f64;
    let mut any = false;
    for (j, v) in m.iter().enumerate() {
        if in_s(j) {
            any = true;
            side_e += v * v;
            side_max = side_max.max(*v);
        }
    }
    if any && main_e > 0.0 {
        out.pslr_db = Some(db20(side_max / peak));
        out.islr_db = Some(db10(side_e / main_e));
    }
    out
}

/// 20 log10 of a ratio ≥ 0, clamped to ±300 dB.
fn db20(r: f64) -> f64 {
    if r > 0.0 {
        (20.0 * r.log10()).clamp(-300.0, 300.0)
    } else {
        -300.0
    }
}

/// 10 log10 of a ratio ≥ 0, clamped to ±300 dB.
fn db10(r: f64) -> f64 {
    if r > 0.0 {
        (10.0 * r.log10()).clamp(-300.0, 300.0)
    } else {
        -300.0
    }
}

/// Distance between two points along the masked axes (m).
fn masked_distance(a: &Vec3, b: &Vec3, mask: [bool; 3]) -> f64 {
    (0..3)
        .filter(|&k| mask[k])
        .map(|k| (a[k] - b[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Distance between two references along the masked axes (m).
pub fn reference_distance(a: &Reference, b: &Reference, mask: [bool; 3]) -> f64 {
    match (a, b) {
        (Reference::Point(p), r) | (r, Reference::Point(p)) => r.distance(p, mask),
        (Reference::Segment(a0, a1), r @ Reference::Segment(..)) => (0..=64)
            .map(|i| {
                let t = f64::from(i) / 64.0;
                r.distance(&(a0 + (a1 - a0) * t), mask)
            })
            .fold(f64::INFINITY, f64::min),
    }
}

/// Peaks of an image and the one chosen for each object (module docs).
fn choose<'p>(
    peaks: &'p [Peak],
    objects: &[MetricObject],
    mask: [bool; 3],
    quarter: f64,
) -> Vec<Option<&'p Peak>> {
    objects
        .iter()
        .map(|o| {
            let near = peaks
                .iter()
                .filter(|p| o.reference.distance(&p.pos, mask) <= quarter)
                .max_by(|p, q| p.value.total_cmp(&q.value));
            near.or_else(|| {
                peaks.iter().min_by(|p, q| {
                    o.reference
                        .distance(&p.pos, mask)
                        .total_cmp(&o.reference.distance(&q.pos, mask))
                })
            })
        })
        .collect()
}

/// A chosen peak after band-limited refinement.
#[derive(Debug, Clone, Copy)]
struct Refined {
    /// Fractional index x*.
    x: [f64; 3],
    /// Carrier per axis (rad/sample).
    phi: [f64; 3],
    /// Interpolated complex value I(x*).
    z: Complex64,
}

/// Refined position (fractional index) and complex value of each chosen peak.
fn refine_all(
    field: &Field<'_>,
    image: &Image,
    chosen: &[Option<&Peak>],
    os: usize,
) -> Vec<Option<Refined>> {
    chosen
        .par_iter()
        .map(|p| {
            p.map(|p| {
                let voxel = image.grid.unravel(p.voxel);
                let phi = field.carriers(&voxel);
                let x = field.refine(p.frac, &voxel, &phi, os);
                Refined {
                    x,
                    phi,
                    z: field.value_at(&x, &phi),
                }
            })
        })
        .collect()
}

/// Compute every metric of a magnitude `image` for `objects` (see the module docs); cuts
/// use Keys cubic interpolation of the magnitude. Non-finite magnitudes are read as 0 and
/// invalid settings as their defaults (use [`evaluate_with`] to have them reported).
pub fn evaluate(image: &Image, objects: &[MetricObject], cfg: &MetricsConfig) -> Metrics {
    let cfg = cfg.sanitized();
    if image.values.len() == image.grid.len() && image.values.iter().all(|v| v.is_finite()) {
        return evaluate_inner(&MetricsInput::magnitude(image), None, objects, &cfg);
    }
    let mut clean = image.clone();
    clean.values.resize(image.grid.len(), 0.0);
    clean
        .values
        .iter_mut()
        .filter(|v| !v.is_finite())
        .for_each(|v| *v = 0.0);
    evaluate_inner(&MetricsInput::magnitude(&clean), None, objects, &cfg)
}

/// [`evaluate`] with the complex image (`complex[k]` on `image.grid`, `|complex[k]|` =
/// `image.values[k]`): cuts and peak values use the carrier-removed windowed sinc.
pub fn evaluate_complex(
    image: &Image,
    complex: &[Complex32],
    objects: &[MetricObject],
    cfg: &MetricsConfig,
) -> Result<Metrics, MetricsError> {
    evaluate_with(&MetricsInput::complex(image, complex), None, objects, cfg)
}

/// Every metric of `input` for `objects`, with peak gains against `reference` when given
/// (see the module docs). Errors on inconsistent or non-finite inputs and bad settings.
pub fn evaluate_with(
    input: &MetricsInput<'_>,
    reference: Option<&MetricsInput<'_>>,
    objects: &[MetricObject],
    cfg: &MetricsConfig,
) -> Result<Metrics, MetricsError> {
    cfg.validate()?;
    input.check("image")?;
    if let Some(r) = reference {
        r.check("reference")?;
    }
    Ok(evaluate_inner(input, reference, objects, cfg))
}

fn evaluate_inner(
    input: &MetricsInput<'_>,
    reference: Option<&MetricsInput<'_>>,
    objects: &[MetricObject],
    cfg: &MetricsConfig,
) -> Metrics {
    let image = input.image;
    let g = &image.grid;
    let mask = g.mask();
    let max_value = f64::from(image.max());
    let floor = max_value * 10f64.powf(cfg.floor_db / 20.0);
    let peaks = find_peaks(image, floor);
    let quarter = 0.25 * cfg.resolution_cell_m;
    let d = g.axes.len();
    let os = cfg.oversample;
    let field = Field::new(input);

    // The strongest peak within a quarter cell of the object; failing that, the nearest.
    let chosen = choose(&peaks, objects, mask, quarter);
    let refined = refine_all(&field, image, &chosen, os);

    // The same object's refined peak value in the reference image.
    let ref_values: Vec<Option<Complex64>> = match reference {
        Some(r) => {
            let rg = &r.image.grid;
            let rmax = f64::from(r.image.max());
            let rpeaks = find_peaks(r.image, rmax * 10f64.powf(cfg.floor_db / 20.0));
            let rchosen = choose(&rpeaks, objects, rg.mask(), quarter);
            let rfield = Field::new(r);
            refine_all(&rfield, r.image, &rchosen, os)
                .into_iter()
                .map(|v| v.map(|r| r.z))
                .collect()
        }
        None => vec![None; objects.len()],
    };
    let both_complex = input.complex.is_some() && reference.is_some_and(|r| r.complex.is_some());

    let object_metrics: Vec<ObjectMetrics> = (0..objects.len())
        .into_par_iter()
        .map(|i| {
            let o = &objects[i];
            let mut widths = BTreeMap::new();
            let mut cuts = BTreeMap::new();
            let (Some(p), Some(Refined { x, phi, z })) = (chosen[i], refined[i]) else {
                return ObjectMetrics {
                    name: o.name.clone(),
                    peak_m: None,
                    peak_db: None,
                    position_error_m: None,
                    within_quarter_cell: false,
                    widths_3db_m: widths,
                    peak_value: None,
                    cuts,
                    peak_gain_db: None,
                    peak_phase_rad: None,
                };
            };
            // Other objects' distinct peaks (fractional indices), for the sidelobe mask.
            let others: Vec<[f64; 3]> = (0..objects.len())
                .filter(|&j| j != i)
                .filter_map(|j| match (chosen[j], refined[j]) {
                    (Some(q), Some(r)) if q.voxel != p.voxel => Some(r.x),
                    _ => None,
                })
                .collect();
            for (k, a) in g.axes.iter().enumerate() {
                let cm = if a.len >= 2 {
                    let (m, j0) = field.cut(&x, k, &phi, os);
                    let h_m = a.spacing_m / os as f64;
                    let d2: Option<Vec<f64>> = (!others.is_empty()).then(|| {
                        (0..m.len())
                            .map(|j| {
                                let t = x[k] + (j as f64 - j0 as f64) / os as f64;
                                others
                                    .iter()
                                    .map(|q| {
                                        (0..d)
                                            .map(|b| {
                                                let u = if b == k { t } else { x[b] };
                                                ((u - q[b]) * g.axes[b].spacing_m).powi(2)
                                            })
                                            .sum::<f64>()
                                    })
                                    .fold(f64::INFINITY, f64::min)
                            })
                            .collect()
                    });
                    analyse_cut(&m, j0, h_m, d2.as_deref(), cfg)
                } else {
                    CutMetrics::default()
                };
                widths.insert(a.world.name().to_string(), cm.width_3db_m);
                cuts.insert(a.world.name().to_string(), cm);
            }
            let pos = g.position_f(&x[..d]);
            let err = o.reference.distance(&pos, mask);
            let (gain_db, phase) = match ref_values[i] {
                Some(zr) if zr.norm() > 0.0 && z.norm() > 0.0 => {
                    let gz = z / zr;
                    (Some(db20(gz.norm())), both_complex.then(|| gz.arg()))
                }
                _ => (None, None),
            };
            ObjectMetrics {
                name: o.name.clone(),
                peak_m: Some([pos.x, pos.y, pos.z]),
                peak_db: Some(20.0 * (p.value / max_value).log10()),
                position_error_m: Some(err),
                within_quarter_cell: err <= quarter,
                widths_3db_m: widths,
                peak_value: Some(z.norm()),
                cuts,
                peak_gain_db: gain_db,
                peak_phase_rad: phase,
            }
        })
        .collect();

    // Nearest-neighbour pairs, each listed once, in order of first appearance.
    let mut pair_idx: Vec<(usize, usize)> = Vec::new();
    for i in 0..objects.len() {
        let nearest = (0..objects.len()).filter(|&j| j != i).min_by(|&j, &k| {
            reference_distance(&objects[i].reference, &objects[j].reference, mask).total_cmp(
                &reference_distance(&objects[i].reference, &objects[k].reference, mask),
            )
        });
        if let Some(j) = nearest {
            let key = (i.min(j), i.max(j));
            if !pair_idx.contains(&key) {
                pair_idx.push(key);
            }
        }
    }
    let pairs: Vec<PairMetrics> = pair_idx
        .iter()
        .map(|&(i, j)| {
            let sep = reference_distance(&objects[i].reference, &objects[j].reference, mask);
            // For a link (a segment), the peak that faces the partner: of its peaks within a
            // quarter cell of the link, the one nearest the partner's peak. The dip is then
            // measured across the gap between the two objects, not along the link.
            let facing = |own: usize, partner: Option<&Peak>| -> Option<&Peak> {
                match (&objects[own].reference, partner) {
                    (Reference::Segment(..), Some(q)) => peaks
                        .iter()
                        .filter(|p| objects[own].reference.distance(&p.pos, mask) <= quarter)
                        .min_by(|a, b| {
                            masked_distance(&a.pos, &q.pos, mask)
                                .total_cmp(&masked_distance(&b.pos, &q.pos, mask))
                        })
                        .or(chosen[own]),
                    _ => chosen[own],
                }
            };
            let pi = facing(i, chosen[j]);
            let pj = facing(j, pi);
            let pi = facing(i, pj);
            let used = match (pi, pj) {
                (Some(p), Some(q)) => {
                    Some([[p.pos.x, p.pos.y, p.pos.z], [q.pos.x, q.pos.y, q.pos.z]])
                }
                _ => None,
            };
            let dip = match (pi, pj) {
                (Some(p), Some(q)) if p.voxel != q.voxel => {
                    let ia = image.grid.index_of(&p.pos);
                    let ib = image.grid.index_of(&q.pos);
                    let steps = ((0..d).map(|k| (ia[k] - ib[k]).abs()).fold(0.0, f64::max) * 8.0)
                        .ceil()
                        .max(2.0) as usize;
                    let mut lo = f64::INFINITY;
                    for s in 0..=steps {
                        let t = s as f64 / steps as f64;
                        let x: Vec<f64> = (0..d).map(|k| ia[k] + (ib[k] - ia[k]) * t).collect();
                        if let Some(v) = image.interpolate(&x) {
                            lo = lo.min(v);
                        }
                    }
                    let weaker = p.value.min(q.value);
                    Some(if lo > 0.0 {
                        (20.0 * (weaker / lo).log10()).max(0.0)
                    } else {
                        f64::INFINITY
                    })
                }
                _ => None,
            };
            let resolved = dip.is_some_and(|v| v >= cfg.resolved_dip_db)
                && object_metrics[i].within_quarter_cell
                && object_metrics[j].within_quarter_cell;
            PairMetrics {
                a: objects[i].name.clone(),
                b: objects[j].name.clone(),
                separation_m: sep,
                dip_db: dip.map(|v| if v.is_finite() { v } else { 300.0 }),
                resolved,
                peaks_m: used,
            }
        })
        .collect();

    let (entropy, contrast) = sharpness(&image.values);
    let all_resolved =
        pairs.iter().all(|p| p.resolved) && object_metrics.iter().all(|o| o.within_quarter_cell);
    Metrics {
        objects: object_metrics,
        pairs,
        entropy,
        contrast,
        max_value,
        resolution_cell_m: cfg.resolution_cell_m,
        all_resolved,
        interpolation: match field.kernel {
            Kernel::Sinc => CutInterpolation::KaiserSinc,
            Kernel::Cubic => CutInterpolation::KeysCubic,
        },
    }
}

/// Entropy (nats) and contrast of a magnitude image (module docs), summed in index order.
pub fn sharpness(values: &[f32]) -> (f64, f64) {
    let n = values.len();
    let total: f64 = values.iter().map(|v| f64::from(*v).powi(2)).sum();
    if total.is_nan() || total <= 0.0 || n == 0 {
        return (0.0, 0.0);
    }
    let entropy = -values
        .iter()
        .map(|v| {
            let p = f64::from(*v).powi(2) / total;
            if p > 0.0 { p * p.ln() } else { 0.0 }
        })
        .sum::<f64>();
    let mean = total / n as f64;
    let var = values
        .iter()
        .map(|v| (f64::from(*v).powi(2) - mean).powi(2))
        .sum::<f64>()
        / n as f64;
    (entropy, var.sqrt() / mean)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Grid, GridAxis, WorldAxis};

    /// Two Gaussian blobs of 3 dB width `w` (m) a distance `sep` apart along y.
    fn two_blobs(sep: f64, w: f64) -> Image {
        let g = Grid::new(
            vec![
                GridAxis::centered(WorldAxis::Z, 0.0, 0.1, 0.002),
                GridAxis::centered(WorldAxis::Y, 0.0, 0.2, 0.002),
            ],
            vec![(WorldAxis::X, 1.0)],
        )
        .unwrap();
        // exp(-u²/(2σ²)) has 3 dB (power) full width 2σ sqrt(ln 2).
        let sigma = w / (2.0 * std::f64::consts::LN_2.sqrt());
        let values = (0..g.len())
            .map(|k| {
                let p = g.position(k);
                let f =
                    |y0: f64| (-((p.y - y0).powi(2) + p.z.powi(2)) / (2.0 * sigma * sigma)).exp();
                (f(-sep / 2.0) + f(sep / 2.0)) as f32
            })
            .collect();
        Image { grid: g, values }
    }

    fn objs(sep: f64) -> Vec<MetricObject> {
        vec![
            MetricObject {
                name: "a".into(),
                reference: Reference::Point(Vec3::new(1.0, -sep / 2.0, 0.0)),
            },
            MetricObject {
                name: "b".into(),
                reference: Reference::Point(Vec3::new(1.0, sep / 2.0, 0.0)),
            },
        ]
    }

    #[test]
    fn gaussian_width_and_dip_match_closed_forms() {
        // Two in-phase Gaussians (3 dB width 3.35 cm) 8 cm apart: the midpoint value is
        // 2 exp(-(d/2)²/(2σ²)), the peaks ≈ 1: dip = 11.2 dB by hand.
        let w = 0.0335;
        let sep = 0.08;
        let im = two_blobs(sep, w);
        let m = evaluate(&im, &objs(sep), &MetricsConfig::default());
        let sigma = w / (2.0 * std::f64::consts::LN_2.sqrt());
        let mid = 2.0 * (-(sep / 2.0).powi(2) / (2.0 * sigma * sigma)).exp();
        let peak = 1.0 + (-(sep).powi(2) / (2.0 * sigma * sigma)).exp();
        let dip = 20.0 * (peak / mid).log10();
        assert_eq!(m.pairs.len(), 1);
        let got = m.pairs[0].dip_db.unwrap();
        assert!((got - dip).abs() < 0.1, "dip {got} vs {dip}");
        assert!(m.pairs[0].resolved);
        for o in &m.objects {
            assert!(o.position_error_m.unwrap() < 5e-4);
            let wy = o.widths_3db_m["y"].unwrap();
            let wz = o.widths_3db_m["z"].unwrap();
            assert!((wz / w - 1.0).abs() < 0.01, "wz {wz}");
            assert!((wy / w - 1.0).abs() < 0.02, "wy {wy}");
        }
    }

    #[test]
    fn merged_blobs_are_not_resolved() {
        let sep = 0.02;
        let im = two_blobs(sep, 0.0335);
        let m = evaluate(&im, &objs(sep), &MetricsConfig::default());
        assert!(!m.pairs[0].resolved);
        assert!(!m.all_resolved);
    }

    #[test]
    fn entropy_of_a_single_bright_pixel_is_zero() {
        let mut im = two_blobs(0.08, 0.0335);
        im.values.iter_mut().for_each(|v| *v = 0.0);
        im.values[10] = 1.0;
        let m = evaluate(&im, &[], &MetricsConfig::default());
        assert_eq!(m.entropy, 0.0);
        // Uniform image: ln(N).
        im.values.iter_mut().for_each(|v| *v = 1.0);
        let m = evaluate(&im, &[], &MetricsConfig::default());
        let n = im.values.len() as f64;
        assert!((m.entropy - n.ln()).abs() < 1e-9 * n.ln());
    }

    #[test]
    fn bessel_i0_matches_tabulated_values() {
        // Abramowitz & Stegun table 9.8 / scipy.special.i0.
        for (x, want) in [
            (0.0, 1.0),
            (1.0, 1.266_065_877_752_008_2),
            (5.5, 42.694_645_151_847_79),
            (12.0, 18_948.925_349_296_31),
        ] {
            let got = bessel_i0(x);
            assert!((got / want - 1.0).abs() < 1e-14, "I0({x}) = {got}");
        }
        // The A&S polynomial form agrees with the series to its stated 1.9e-7.
        for i in 0..=120 {
            let x = f64::from(i) * 0.1;
            let (a, b) = (bessel_i0_fast(x), bessel_i0(x));
            assert!((a / b - 1.0).abs() < 2e-7, "I0({x}): {a} vs {b}");
        }
        // The table lookup agrees with the series between its nodes.
        for u in [0.3, 4.71, 11.2, 15.9] {
            let s: f64 = (u / SINC_HALF as f64) * (u / SINC_HALF as f64);
            let exact = bessel_i0(KAISER_BETA * (1.0 - s).sqrt()) / bessel_i0(KAISER_BETA);
            assert!((kaiser(u) - exact).abs() < 3e-7, "kaiser({u})");
        }
        assert_eq!(kaiser(16.0), 0.0);
    }

    #[test]
    fn keys_cubic_is_exact_for_quadratics() {
        // Keys (1981): the a = -1/2 kernel reproduces polynomials up to degree 2.
        let f = |x: f64| 0.3 - 1.7 * x + 0.25 * x * x;
        let mut taps = Vec::new();
        for x in [2.1, 5.5, 7.93] {
            let first = Kernel::Cubic.taps(x, 0, 20, &mut taps);
            let v: f64 = taps
                .iter()
                .enumerate()
                .map(|(m, w)| w * f((first + m) as f64))
                .sum();
            assert!((v - f(x)).abs() < 1e-12 * f(x).abs().max(1.0), "{x}: {v}");
        }
    }

    #[test]
    fn sinc_interpolator_is_accurate_to_0_38_of_the_sampling_rate() {
        // A sinc of 1.3 samples per cell (spectrum ±0.385 of the sampling rate around a
        // carrier of 2.2 rad/sample), evaluated between the samples of a 1-D complex image.
        let spc = 1.3;
        let n = 400;
        let c = 200.37;
        let carrier = 2.2;
        let sinc = |u: f64| {
            if u == 0.0 {
                1.0
            } else {
                (PI * u).sin() / (PI * u)
            }
        };
        let g = Grid::new(
            vec![GridAxis {
                world: WorldAxis::X,
                origin_m: 0.0,
                spacing_m: 1e-3,
                len: n,
            }],
            vec![(WorldAxis::Y, 0.0), (WorldAxis::Z, 0.0)],
        )
        .unwrap();
        let z: Vec<Complex32> = (0..n)
            .map(|i| {
                let x = i as f64;
                let v = Complex64::from_polar(sinc((x - c) / spc), carrier * x);
                Complex32::new(v.re as f32, v.im as f32)
            })
            .collect();
        let im = Image {
            grid: g,
            values: z.iter().map(|v| v.norm()).collect(),
        };
        let input = MetricsInput::complex(&im, &z);
        let field = Field::new(&input);
        let voxel = [200, 0, 0];
        let phi = field.carriers(&voxel);
        assert!((phi[0] - carrier).abs() < 1e-3, "carrier {}", phi[0]);
        let line = field.line(&[0.0; 3], 0, &phi, 0, n - 1);
        let mut taps = Vec::new();
        let mut worst = 0f64;
        for j in 0..2000 {
            let t = 100.0 + j as f64 * 0.1003;
            let got = field.along(&line, t, &mut taps);
            let want = Complex64::from_polar(sinc((t - c) / spc), carrier * t);
            worst = worst.max((got - want).norm());
        }
        // f32 storage limits the floor to ~1e-7; the kernel itself is good to ~5e-7.
        assert!(worst < 1e-5, "worst error {worst}");
    }

    #[test]
    fn gaussian_cut_has_no_nulls_and_is_bounded_at_2_5_widths() {
        let im = two_blobs(0.0, 0.0335);
        let objs = vec![MetricObject {
            name: "a".into(),
            reference: Reference::Point(Vec3::new(1.0, 0.0, 0.0)),
        }];
        let m = evaluate(&im, &objs, &MetricsConfig::default());
        let o = &m.objects[0];
        assert_eq!(m.interpolation, CutInterpolation::KeysCubic);
        let c = &o.cuts["y"];
        let w = c.width_3db_m.unwrap();
        // Peak doubled (sep = 0): one Gaussian of 3 dB width 3.35 cm; cubic on 2 mm.
        assert!((w / 0.0335 - 1.0).abs() < 2e-3, "width {w}");
        assert!(!c.mainlobe_from_nulls);
        let [l, r] = c.mainlobe_m.unwrap();
        assert!((l / (2.5 * w) - 1.0).abs() < 0.01 && (r / (2.5 * w) - 1.0).abs() < 0.01);
        // Outside ±2.5 δ the Gaussian is down 20 log10 exp(-4 ln2 · 2.5² / 2) = -75.3 dB.
        let want = 20.0 * (-2.0 * std::f64::consts::LN_2 * 6.25f64).exp().log10();
        assert!((c.pslr_db.unwrap() - want).abs() < 1.0, "{:?}", c.pslr_db);
        assert_eq!(o.widths_3db_m["y"], c.width_3db_m);
    }

    #[test]
    fn peak_gain_and_phase_against_a_reference() {
        let im = two_blobs(0.08, 0.0335);
        let z: Vec<Complex32> = im.values.iter().map(|v| Complex32::new(*v, 0.0)).collect();
        // Half the amplitude, turned by 0.3 rad: -6.02 dB and 0.3 rad.
        let rot = Complex32::from_polar(0.5, 0.3);
        let z2: Vec<Complex32> = z.iter().map(|v| v * rot).collect();
        let im2 = Image {
            grid: im.grid.clone(),
            values: z2.iter().map(|v| v.norm()).collect(),
        };
        let m = evaluate_with(
            &MetricsInput::complex(&im2, &z2),
            Some(&MetricsInput::complex(&im, &z)),
            &objs(0.08),
            &MetricsConfig::default(),
        )
        .unwrap();
        for o in &m.objects {
            let g = o.peak_gain_db.unwrap();
            assert!((g - 20.0 * 0.5f64.log10()).abs() < 1e-5, "{g}");
            assert!((o.peak_phase_rad.unwrap() - 0.3).abs() < 1e-6);
        }
        // Against a magnitude-only reference: gain but no phase.
        let m = evaluate_with(
            &MetricsInput::complex(&im2, &z2),
            Some(&MetricsInput::magnitude(&im)),
            &objs(0.08),
            &MetricsConfig::default(),
        )
        .unwrap();
        assert!(m.objects[0].peak_gain_db.is_some());
        assert!(m.objects[0].peak_phase_rad.is_none());
    }

    #[test]
    fn contrast_closed_forms() {
        // Uniform: 0. One bright voxel among N: sqrt(N - 1). Fully developed speckle
        // (circular Gaussian field, exponential intensity): 1.
        let mut im = two_blobs(0.08, 0.0335);
        let n = im.values.len() as f64;
        im.values.iter_mut().for_each(|v| *v = 2.0);
        assert!(evaluate(&im, &[], &MetricsConfig::default()).contrast.abs() < 1e-12);
        im.values.iter_mut().for_each(|v| *v = 0.0);
        im.values[7] = 3.0;
        let c = evaluate(&im, &[], &MetricsConfig::default()).contrast;
        assert!((c / (n - 1.0).sqrt() - 1.0).abs() < 1e-9, "{c}");
        use rand_chacha::rand_core::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        im.values
            .iter_mut()
            .for_each(|v| *v = crate::complex_gaussian(&mut rng, 1.0).norm() as f32);
        let c = evaluate(&im, &[], &MetricsConfig::default()).contrast;
        // N = 5151 samples: the estimate's std is about sqrt(2/N) ≈ 0.02 (4σ below).
        assert!((c - 1.0).abs() < 0.08, "speckle contrast {c}");
    }

    #[test]
    fn bad_inputs_are_errors() {
        let im = two_blobs(0.08, 0.0335);
        let z = vec![Complex32::new(1.0, 0.0); im.values.len() - 1];
        let cfg = MetricsConfig::default();
        assert!(matches!(
            evaluate_complex(&im, &z, &objs(0.08), &cfg),
            Err(MetricsError::ComplexLength { .. })
        ));
        let mut z = vec![Complex32::new(1.0, 0.0); im.values.len()];
        z[5].im = f32::NAN;
        assert!(matches!(
            evaluate_complex(&im, &z, &objs(0.08), &cfg),
            Err(MetricsError::NonFinite { index: 5, .. })
        ));
        let bad = MetricsConfig {
            oversample: 0,
            ..cfg
        };
        assert!(matches!(
            evaluate_with(&MetricsInput::magnitude(&im), None, &objs(0.08), &bad),
            Err(MetricsError::Config {
                name: "oversample",
                ..
            })
        ));
        // The infallible entry reads NaN as 0 and keeps every output finite.
        let mut im2 = im.clone();
        im2.values[3] = f32::NAN;
        let m = evaluate(&im2, &objs(0.08), &bad);
        assert!(m.entropy.is_finite() && m.contrast.is_finite());
        assert!(m.objects.iter().all(|o| o.peak_m.is_some()));
    }
}
