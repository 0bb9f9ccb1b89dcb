//! The rule layer: detectors that turn the running image into cues with positions and
//! confidence.
//!
//! # CFAR peaks
//! Cell-averaging CFAR on the image power `P = |I|²`: a cell under test is compared with
//! the mean power `μ̂` of the training cells in a square ring around it (a guard ring of a
//! resolution cell keeps the object's own main lobe out of `μ̂`). For complex Gaussian
//! background the power is exponential and `N` independent training cells give the
//! false-alarm probability of the threshold `α μ̂`
//!
//! ```text
//! Pfa = (1 + α/N)^(−N)     ⇔     α = N (Pfa^(−1/N) − 1)
//! ```
//!
//! (Richards, *Fundamentals of Radar Signal Processing*, 2nd ed., eq. 6.102). An image
//! sampled finer than its resolution has correlated cells: `N` is then the number of
//! independent cells the ring covers (ring area over the resolution cell's), which makes
//! the threshold honest for the background's real degrees of freedom. A detection is a
//! local maximum (in its 3ⁿ neighbourhood) above the threshold; detections closer than a
//! resolution cell are one cue, the strongest.

pub mod polarimetric;
pub mod wall;

use radar_model::Image;
use serde::Serialize;

/// What a cue says is there.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CueKind {
    /// A peak above the CFAR threshold: something that scatters.
    CfarPeak,
}

/// What a detector found, where, and how sure it is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cue {
    /// What kind of cue.
    pub kind: CueKind,
    /// Where (m, world frame): the detecting cell, refined by a parabola per axis.
    pub p_W_m: [f64; 3],
    /// How far above its threshold (dB): 0 at the threshold.
    pub confidence_db: f64,
    /// The evidence.
    pub evidence: CfarEvidence,
}

/// Why a CFAR cue fired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CfarEvidence {
    /// Power of the cell, relative to the image's maximum power (dB).
    pub power_db: f64,
    /// Training mean over the image's maximum power (dB).
    pub background_db: f64,
    /// Threshold over the image's maximum power (dB).
    pub threshold_db: f64,
    /// Signal to background, `P / μ̂` (dB).
    pub snr_db: f64,
    /// Independent training cells the threshold assumes.
    pub training_cells: f64,
    /// The false-alarm probability per independent cell the threshold was set for.
    pub pfa: f64,
}

/// Settings of [`cfar_peaks`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CfarOptions {
    /// False-alarm probability per independent cell.
    pub pfa: f64,
    /// Resolution cell of the image (m): the guard ring's half-width, the correlation
    /// length of its cells and the merge distance of detections.
    pub resolution_m: f64,
    /// Width of the training ring beyond the guard (m).
    pub training_m: f64,
}

/// The CA-CFAR threshold multiplier `α = N (Pfa^(−1/N) − 1)` for `n` independent training
/// cells (module docs).
pub fn ca_cfar_alpha(n: f64, pfa: f64) -> f64 {
    n * (pfa.powf(-1.0 / n) - 1.0)
}

/// The false-alarm probability `(1 + α/N)^(−N)` of CA-CFAR with multiplier `alpha` and
/// `n` independent training cells.
pub fn ca_cfar_pfa(n: f64, alpha: f64) -> f64 {
    (1.0 + alpha / n).powf(-n)
}

/// Cell-averaging CFAR peaks of `image` (module docs), strongest first; ties in index
/// order.
pub fn cfar_peaks(image: &Image, opts: &CfarOptions) -> Vec<Cue> {
    let grid = &image.grid;
    let shape = grid.shape();
    let dims = shape.len();
    let spacing: Vec<f64> = grid.axes.iter().map(|a| a.spacing_m).collect();
    let cells = |m: f64, k: usize| (m / spacing[k]).ceil().max(1.0) as isize;
    let guard: Vec<isize> = (0..dims).map(|k| cells(opts.resolution_m, k)).collect();
    let outer: Vec<isize> = (0..dims)
        .map(|k| guard[k] + cells(opts.training_m, k))
        .collect();
    // Independent cells per image cell: one resolution cell holds this many.
    let per_res: f64 = (0..dims)
        .map(|k| (opts.resolution_m / spacing[k]).max(1.0))
        .product();
    let power: Vec<f64> = image.values.iter().map(|v| f64::from(*v).powi(2)).collect();
    let max_p = power.iter().copied().fold(0.0, f64::max);
    if max_p <= 0.0 || !max_p.is_finite() {
        return Vec::new();
    }
    let mut found: Vec<(usize, f64, f64, f64)> = Vec::new();
    for (k, &p) in power.iter().enumerate() {
        let idx = grid.unravel(k);
        if !is_local_max(&power, &shape, &idx[..dims], p) {
            continue;
        }
        let (sum, count) = ring_sum(&power, &shape, &idx[..dims], &guard, &outer);
        if count == 0 {
            continue;
        }
        let mean = sum / count as f64;
        let n = (count as f64 / per_res).max(1.0);
        let alpha = ca_cfar_alpha(n, opts.pfa);
        if p > alpha * mean {
            found.push((k, p, mean, n));
        }
    }
    found.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut cues: Vec<Cue> = Vec::new();
    let db = |x: f64| 10.0 * x.log10();
    for (k, p, mean, n) in found {
        let p_W = refined_position(image, &power, k);
        if cues.iter().any(|c| {
            let q = c.p_W_m;
            ((q[0] - p_W.x).powi(2) + (q[1] - p_W.y).powi(2) + (q[2] - p_W.z).powi(2)).sqrt()
                < opts.resolution_m
        }) {
            continue;
        }
        let alpha = ca_cfar_alpha(n, opts.pfa);
        cues.push(Cue {
            kind: CueKind::CfarPeak,
            p_W_m: [p_W.x, p_W.y, p_W.z],
            confidence_db: db(p / (alpha * mean)),
            evidence: CfarEvidence {
                power_db: db(p / max_p),
                background_db: db(mean / max_p),
                threshold_db: db(alpha * mean / max_p),
                snr_db: db(p / mean),
                training_cells: n,
                pfa: opts.pfa,
            },
        });
    }
    cues
}

/// The position of cell `k` refined per axis by the parabola through the magnitudes of
/// the cell and its two neighbours, `δ = (a₋ − a₊) / (2 (a₋ − 2a₀ + a₊))` cells (at most
/// half a cell; none at the image's edge).
fn refined_position(image: &Image, power: &[f64], k: usize) -> planner::Vec3 {
    let grid = &image.grid;
    let shape = grid.shape();
    let idx = grid.unravel(k);
    let mut f: Vec<f64> = idx[..shape.len()].iter().map(|&i| i as f64).collect();
    for (axis, &n) in shape.iter().enumerate() {
        let i = idx[axis];
        if i == 0 || i + 1 >= n {
            continue;
        }
        let at = |j: usize| {
            let mut c = idx;
            c[axis] = j;
            power[grid.ravel(&c[..shape.len()])].sqrt()
        };
        let (a, b, c) = (at(i - 1), at(i), at(i + 1));
        let den = a - 2.0 * b + c;
        if den < 0.0 {
            f[axis] += (0.5 * (a - c) / den).clamp(-0.5, 0.5);
        }
    }
    grid.position_f(&f)
}

/// True when no neighbour (in the 3ⁿ block) has more power, and no earlier neighbour the
/// same (one cell per plateau).
fn is_local_max(power: &[f64], shape: &[usize], idx: &[usize], p: f64) -> bool {
    let mut ok = true;
    for_each_offset(
        shape,
        idx,
        &vec![1; idx.len()],
        &vec![0; idx.len()],
        |j, earlier| {
            let q = power[j];
            if q > p || (q == p && earlier) {
                ok = false;
            }
        },
    );
    ok
}

/// Sum and count of the cells with Chebyshev index distance in `(guard, outer]` per axis
/// (the square ring), inside the image.
fn ring_sum(
    power: &[f64],
    shape: &[usize],
    idx: &[usize],
    guard: &[isize],
    outer: &[isize],
) -> (f64, usize) {
    let mut sum = 0.0;
    let mut count = 0;
    for_each_offset(shape, idx, outer, guard, |j, _| {
        sum += power[j];
        count += 1;
    });
    (sum, count)
}

/// Visit the cells at offsets `d` from `idx` with `|d_k| ≤ outer_k` for every axis and
/// `|d_k| > inner_k` for at least one (the centre excluded), in index order, inside the
/// image; `f(flat index, whether it comes before idx)`.
fn for_each_offset(
    shape: &[usize],
    idx: &[usize],
    outer: &[isize],
    inner: &[isize],
    mut f: impl FnMut(usize, bool),
) {
    let dims = shape.len();
    let lo: Vec<isize> = (0..dims)
        .map(|k| (idx[k] as isize - outer[k]).max(0))
        .collect();
    let hi: Vec<isize> = (0..dims)
        .map(|k| (idx[k] as isize + outer[k]).min(shape[k] as isize - 1))
        .collect();
    let mut cur = lo.clone();
    let flat = |c: &[isize]| {
        c.iter()
            .zip(shape)
            .fold(0usize, |a, (&i, &n)| a * n + i as usize)
    };
    let centre = flat(&idx.iter().map(|&i| i as isize).collect::<Vec<_>>());
    loop {
        let outside_inner = (0..dims).any(|k| (cur[k] - idx[k] as isize).abs() > inner[k]);
        if outside_inner {
            let j = flat(&cur);
            f(j, j < centre);
        }
        // Next index, last axis fastest.
        let mut k = dims;
        loop {
            if k == 0 {
                return;
            }
            k -= 1;
            if cur[k] < hi[k] {
                cur[k] += 1;
                break;
            }
            cur[k] = lo[k];
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    // Richards eq. 6.102 inverted and back: α(N, Pfa) gives Pfa again, and for large N
    // it tends to the known-mean threshold −ln Pfa.
    #[test]
    fn alpha_and_pfa_are_inverse() {
        for n in [4.0, 16.0, 64.0, 500.0] {
            for pfa in [1e-2, 1e-4, 1e-6] {
                let a = ca_cfar_alpha(n, pfa);
                let back = ca_cfar_pfa(n, a);
                assert!((back / pfa - 1.0).abs() < 1e-12, "{n} {pfa}");
            }
        }
        let a = ca_cfar_alpha(1e7, 1e-6);
        assert!((a / -(1e-6f64).ln() - 1.0).abs() < 1e-5);
    }

    #[test]
    fn ring_visits_the_square_ring_inside_the_image() {
        let shape = [7, 9];
        let mut seen = Vec::new();
        for_each_offset(&shape, &[3, 4], &[2, 2], &[1, 1], |j, _| seen.push(j));
        // 5x5 block minus the 3x3 guard block.
        assert_eq!(seen.len(), 25 - 9);
        let mut corner = Vec::new();
        for_each_offset(&shape, &[0, 0], &[2, 2], &[1, 1], |j, _| corner.push(j));
        // The 3x3 block at the corner minus its 2x2 guard part.
        assert_eq!(corner.len(), 9 - 4);
    }
}
