//! Independent references the radar-model contract tests share.
#![allow(dead_code)]

use radar_model::Complex64;

/// Born & Wolf (1.5.20)-(1.5.21) from air into index n (complex, n = sqrt(ε_r (1 − j tan δ))
/// for e^{+jωt}): (r_TE, r_TM) with r_TM = (n cos θ − cos θ_t)/(n cos θ + cos θ_t).
pub fn fresnel(n: Complex64, theta: f64) -> (Complex64, Complex64) {
    let ci = Complex64::new(theta.cos(), 0.0);
    let mut ct = (Complex64::new(1.0, 0.0) - (theta.sin() / n).powi(2)).sqrt();
    if (n * ct).im > 0.0 {
        ct = -ct;
    }
    ((ci - n * ct) / (ci + n * ct), (n * ci - ct) / (n * ci + ct))
}
