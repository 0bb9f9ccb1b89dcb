//! The skill layer: the running image of a scan, range profiles, and cheap measures on
//! them that the rules and the policy read.

use radar_model::{Complex32, Image, RangeCompressor};
use serde::Serialize;

/// Cheap measures of an image (of the pulses so far).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageMeasures {
    /// Pulses in the image.
    pub pulses: usize,
    /// Time stamp of the last one (s, the scan's clock).
    pub t_s: f64,
    /// Shannon entropy of the normalised power (nats): low for a few bright points,
    /// `ln(cells)` for a flat image.
    pub entropy: f64,
    /// Peak power over the median power of the image (dB): the brightest point's signal to
    /// the background.
    pub peak_to_median_db: f64,
}

/// The measures of `image` made of `pulses` pulses, the last at `t_s`.
pub fn measure(image: &Image, pulses: usize, t_s: f64) -> ImageMeasures {
    let (entropy, _) = radar_model::metrics::sharpness(&image.values);
    ImageMeasures {
        pulses,
        t_s,
        entropy,
        peak_to_median_db: peak_to_median_db(&image.values),
    }
}

/// Peak power over the median power (dB) of magnitudes `values`; 0 for an empty or
/// all-zero image.
pub fn peak_to_median_db(values: &[f32]) -> f64 {
    let mut p: Vec<f64> = values.iter().map(|v| f64::from(*v).powi(2)).collect();
    if p.is_empty() {
        return 0.0;
    }
    p.sort_by(f64::total_cmp);
    let median = p[p.len() / 2];
    let peak = p[p.len() - 1];
    if median > 0.0 && peak > 0.0 {
        10.0 * (peak / median).log10()
    } else {
        0.0
    }
}

/// Signal to background of a region (dB): the peak power of the cells within `radius_m` of
/// `p_W` over the median power of the cells outside `2 radius_m` (the background the
/// region stands out from). `None` when either set is empty or the background is zero.
pub fn region_snr_db(image: &Image, p_W: [f64; 3], radius_m: f64) -> Option<f64> {
    let mut inside = 0.0f64;
    let mut outside = Vec::new();
    let mut any_inside = false;
    for (k, v) in image.values.iter().enumerate() {
        let q = image.grid.position(k);
        let d = ((q.x - p_W[0]).powi(2) + (q.y - p_W[1]).powi(2) + (q.z - p_W[2]).powi(2)).sqrt();
        let p = f64::from(*v).powi(2);
        if d <= radius_m {
            inside = inside.max(p);
            any_inside = true;
        } else if d > 2.0 * radius_m {
            outside.push(p);
        }
    }
    if !any_inside || outside.is_empty() {
        return None;
    }
    outside.sort_by(f64::total_cmp);
    let median = outside[outside.len() / 2];
    (median > 0.0 && inside > 0.0).then(|| 10.0 * (inside / median).log10())
}

/// The range profile of one echo (magnitude per delay bin up to `max_delay_s`) and the
/// delay step (s).
pub fn range_profile(
    compressor: &RangeCompressor,
    echo: &[Complex32],
    max_delay_s: f64,
) -> (Vec<f32>, f64) {
    let prof = compressor.compress(echo, max_delay_s);
    (
        prof.values.iter().map(|z| z.norm()).collect(),
        prof.delay_step_s,
    )
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use radar_model::{Grid, GridAxis, WorldAxis};

    fn image(values: Vec<f32>) -> Image {
        let n = values.len();
        Image {
            grid: Grid::new(
                vec![GridAxis {
                    world: WorldAxis::Y,
                    origin_m: 0.0,
                    spacing_m: 0.01,
                    len: n,
                }],
                vec![(WorldAxis::X, 1.0), (WorldAxis::Z, 0.0)],
            )
            .unwrap(),
            values,
        }
    }

    // One bright cell in a flat background of 1: peak power 100² over median 1 = 40 dB,
    // and the region around it has the same; entropy of a flat image is ln(n).
    #[test]
    fn measures_of_known_images() {
        let mut v = vec![1.0f32; 101];
        v[50] = 100.0;
        let im = image(v);
        assert!((peak_to_median_db(&im.values) - 40.0).abs() < 1e-9);
        let snr = region_snr_db(&im, [1.0, 0.5, 0.0], 0.015).unwrap();
        assert!((snr - 40.0).abs() < 1e-9);
        let flat = image(vec![2.0; 64]);
        let m = measure(&flat, 3, 0.5);
        assert!((m.entropy - 64f64.ln()).abs() < 1e-12);
        assert_eq!(m.peak_to_median_db, 0.0);
    }
}
