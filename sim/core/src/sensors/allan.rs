//! Overlapping Allan deviation (IEEE Std 952-1997, annex C).
//!
//! For samples `y_k` at interval `τ_0` (s) of a rate signal (rad/s, m/s²), with
//! `θ_k = τ_0 Σ_{i<k} y_i` the integrated signal and `τ = m τ_0`:
//!
//! ```text
//! σ²(τ) = Σ_{k=0}^{N-2m} (θ_{k+2m} - 2 θ_{k+m} + θ_k)² / (2 τ² (N - 2m + 1))
//! ```
//!
//! For white rate noise of density `N_d` (unit/√Hz) `σ(τ) = N_d / √τ`, so at τ = 1 s it
//! equals the density; a bias random walk of density `K` adds `K sqrt(τ/3)`.

/// Overlapping Allan deviation of `samples` taken every `tau0_s` (s), at `τ = m τ_0` for
/// each `m` in `ms`; `None` where fewer than 2m+1 samples exist.
pub fn overlapping_adev(samples: &[f64], tau0_s: f64, ms: &[usize]) -> Vec<Option<f64>> {
    let mut theta = Vec::with_capacity(samples.len() + 1);
    theta.push(0.0);
    let mut acc = 0.0;
    for y in samples {
        acc += y * tau0_s;
        theta.push(acc);
    }
    let n = theta.len();
    ms.iter()
        .map(|&m| {
            if m == 0 || n < 2 * m + 1 {
                return None;
            }
            let tau = m as f64 * tau0_s;
            let count = n - 2 * m;
            let sum: f64 = (0..count)
                .map(|k| {
                    let d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
                    d * d
                })
                .sum();
            Some((sum / (2.0 * tau * tau * count as f64)).sqrt())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::named_rng;
    use radar_model::standard_normal;

    #[test]
    fn white_noise_falls_as_one_over_sqrt_tau() {
        // White noise of density N sampled at f_s has per-sample σ = N sqrt(f_s): theory
        // σ_A(τ) = N / sqrt(τ). 400 s at 100 Hz: relative estimator error ≈ 1/sqrt(N/m) ≲ 5 %.
        let (nd, fs) = (0.01, 100.0f64);
        let mut rng = named_rng(1, "allan-test", 0);
        let y: Vec<f64> = (0..40_000)
            .map(|_| nd * fs.sqrt() * standard_normal(&mut rng))
            .collect();
        let ad = overlapping_adev(&y, 1.0 / fs, &[10, 100, 1000]);
        for (a, tau) in ad.iter().zip([0.1, 1.0, 10.0]) {
            let want = nd / f64::sqrt(tau);
            let got = a.unwrap();
            assert!((got / want - 1.0).abs() < 0.1, "τ = {tau}: {got} vs {want}");
        }
        assert!(overlapping_adev(&y, 0.01, &[30_000])[0].is_none());
    }

    #[test]
    fn a_constant_has_zero_deviation_and_a_ramp_a_known_one() {
        let y = vec![3.0; 100];
        assert!(overlapping_adev(&y, 0.1, &[5])[0].unwrap() < 1e-12);
        // Linear drift y = D t: σ_A(τ) = D τ / √2 (IEEE 952, table C.1).
        let d = 0.5;
        let y: Vec<f64> = (0..1000).map(|k| d * k as f64 * 0.01).collect();
        let got = overlapping_adev(&y, 0.01, &[100])[0].unwrap();
        assert!(
            (got / (d * 1.0 / std::f64::consts::SQRT_2) - 1.0).abs() < 1e-6,
            "{got}"
        );
    }
}
