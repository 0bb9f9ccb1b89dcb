//! Exact backscatter of a perfectly conducting circular cylinder: the 2-D series for E along
//! the axis (TM) and across it (TE), and the normalised factors the echo model gives links.
//!
//! # Series
//! A plane wave at normal incidence on an infinite PEC cylinder of radius `a` (m) at
//! wavenumber `k` (rad/m), `x = ka`, `e^{+jωt}` (a path L gives `exp(-j k L)`, as in
//! [`crate::EchoModel`]), scatters back (Balanis, *Advanced Engineering Electromagnetics*,
//! 1989, ch. 11; Ruck et al., *Radar Cross Section Handbook*, 1970, ch. 4)
//!
//! ```text
//! S_TM(x) = Σ_{n≥0} ε_n (-1)^n J_n(x) / H_n(x),     S_TE(x) = Σ_{n≥0} ε_n (-1)^n J_n'(x) / H_n'(x)
//! σ_2D    = (4 / k) |S|²                                                         (m)
//! ```
//!
//! with `H_n = J_n - j Y_n` (the outgoing Hankel function of the second kind), `ε_0 = 1`,
//! `ε_n = 2`: the TM series scatters `E_z`, the TE series `H_z`, and the backscattered
//! field is `∓ E_0 sqrt(2 / (π k ρ)) e^{-jkρ} e^{+jπ/4} S` (upper sign TM).
//!
//! # Normalised factors
//! Geometric optics (the wave reflected at the front line of the cylinder, focal distance
//! a/2, Γ = -1 for E and +1 for H) gives `S_GO = sqrt(π x / 4) e^{+j(2x - π/4)}` for TM and
//! `-S_GO` for TE. The factors the echo model multiplies a physical-optics link element by
//! are the series over this limit, with the sign of the PEC mirror for the co-polar E field:
//!
//! ```text
//! F_TM(x) = -S_TM(x) / S_GO(x),     F_TE(x) = S_TE(x) / S_GO(x),     F → -1 as x → ∞
//! ```
//!
//! referenced to the front surface point (the `e^{2jx}` in `S_GO` is the path from the axis
//! to the surface and back). Their size is the exact echo width over the optical one,
//! `|F|² = σ_2D / (π a)`; their phase is what the series adds to the mirror's. At x = 1
//! (a 12 mm rod at 8 GHz) `|F_TE / F_TM|² = -0.53 dB` and `arg(F_TE / F_TM) = 32°`; thin
//! wires (x ≪ 1) return almost only TM, `|F_TE / F_TM|² = -27 dB` at x = 0.1.
//!
//! # Numerics
//! Terms `n ≤ ⌈x + 4 x^{1/3} + 10⌉` (Wiscombe, *Appl. Opt.* 19, 1505, 1980, with margin):
//! beyond, `J_n / H_n ~ (x/2)^{2n} / (n! (n-1)!)` is below 1e-16 of the leading term for
//! every x. `J_n` from `libm::jn` (musl's, accurate for all n and x); `Y_n` by the upward
//! recurrence `Y_{n+1} = (2n / x) Y_n - Y_{n-1}` from `libm::y0`, `y1` (stable upward);
//! derivatives `C_n' = (C_{n-1} - C_{n+1}) / 2`, `C_0' = -C_1`.

use crate::{Complex64, SPEED_OF_LIGHT_MPS};
use std::f64::consts::{FRAC_PI_4, PI, TAU};

/// The 2-D backscatter series `(S_TM, S_TE)` of a PEC cylinder at `x = ka` (module docs).
/// NaN for `x ≤ 0` or a non-finite `x`.
pub fn pec_cylinder_backscatter_2d(x: f64) -> (Complex64, Complex64) {
    let nan = Complex64::new(f64::NAN, f64::NAN);
    if !(x > 0.0 && x.is_finite()) {
        return (nan, nan);
    }
    let n_max = (x + 4.0 * x.cbrt() + 10.0).ceil() as usize;
    // J_n and Y_n for n = 0..=n_max + 1 (one more for the derivatives).
    let j: Vec<f64> = (0..=n_max + 1).map(|n| libm::jn(n as i32, x)).collect();
    let mut y = vec![libm::y0(x), libm::y1(x)];
    for n in 1..=n_max {
        let next = (2.0 * n as f64 / x) * y[n] - y[n - 1];
        y.push(next);
    }
    let d = |c: &[f64], n: usize| {
        if n == 0 {
            -c[1]
        } else {
            0.5 * (c[n - 1] - c[n + 1])
        }
    };
    let (mut tm, mut te) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    for n in 0..=n_max {
        let w = if n == 0 { 1.0 } else { 2.0 } * if n % 2 == 0 { 1.0 } else { -1.0 };
        tm += ratio(j[n], y[n]) * w;
        te += ratio(d(&j, n), d(&y, n)) * w;
    }
    (tm, te)
}

/// `J / (J - jY)`, zero where `Y` has overflowed (the term is then far below rounding).
fn ratio(j: f64, y: f64) -> Complex64 {
    if y.is_finite() {
        Complex64::new(j, 0.0) / Complex64::new(j, -y)
    } else {
        Complex64::new(0.0, 0.0)
    }
}

/// The optical limit `S_GO = sqrt(π x / 4) e^{+j(2x - π/4)}` of the TM series (module docs).
pub fn pec_cylinder_optical_2d(x: f64) -> Complex64 {
    Complex64::from_polar((PI * x / 4.0).sqrt(), 2.0 * x - FRAC_PI_4)
}

/// The normalised factors `(F_TM, F_TE)` at `x = ka`: the exact series over the optical
/// limit, both → -1 for a thick cylinder (module docs). NaN for `x ≤ 0`.
pub fn pec_cylinder_factors(x: f64) -> (Complex64, Complex64) {
    let (tm, te) = pec_cylinder_backscatter_2d(x);
    let go = pec_cylinder_optical_2d(x);
    (-tm / go, te / go)
}

/// ka = 2π f a / c for radius `a` (m) at `f` (Hz).
pub(crate) fn cylinder_ka(a: f64, f: f64) -> f64 {
    TAU * f * a / SPEED_OF_LIGHT_MPS
}

#[cfg(test)]
mod tests {
    use super::*;

    // Optical limit: both factors → -1 with the first Luneberg-Kline term of the reflected
    // field, F_TM = -(1 - j 5/(16x)), F_TE = -(1 + j 11/(16x)) (Keller, J. Opt. Soc. Am.
    // 52, 116, 1962; the cylinder's counterpart of the sphere's j/(2x)), to O(1/x²).
    #[test]
    fn thick_cylinders_are_mirrors() {
        for x in [50.0, 200.0, 1000.0] {
            let (tm, te) = pec_cylinder_factors(x);
            let want_tm = -Complex64::new(1.0, -5.0 / (16.0 * x));
            let want_te = -Complex64::new(1.0, 11.0 / (16.0 * x));
            let tol = 2.0 / (x * x);
            assert!((tm - want_tm).norm() < tol, "x {x}: F_TM {tm} vs {want_tm}");
            assert!((te - want_te).norm() < tol, "x {x}: F_TE {te} vs {want_te}");
        }
    }

    // Thin wire (x ≪ 1), from the small-argument forms J_0 ≈ 1, Y_0 ≈ (2/π)(ln(x/2) + γ),
    // J_1 ≈ x/2, Y_1 ≈ -2/(πx) (A&S 9.1.7-9.1.11): the TM series is its n = 0 term,
    // S_TM → 1 / (1 - j (2/π)(ln(x/2) + γ)); TE starts at x², its n = 0 term
    // (-J_1)/(-J_1 + j Y_1) → -j π x²/4 and its n = 1 term -2 J_1'/H_1' → -j π x²/2, so
    // S_TE → -j (3π/4) x². Both to relative O(x² ln x).
    #[test]
    fn thin_wires_return_along_their_axis() {
        const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
        for x in [1e-4, 1e-3] {
            let (tm, te) = pec_cylinder_backscatter_2d(x);
            let want_tm = Complex64::new(1.0, 0.0)
                / Complex64::new(1.0, -(2.0 / PI) * ((x / 2.0).ln() + EULER_GAMMA));
            assert!(
                (tm / want_tm - 1.0).norm() < 1e-5,
                "x {x}: {tm} vs {want_tm}"
            );
            let want_te = Complex64::new(0.0, -0.75 * PI * x * x);
            assert!(
                (te / want_te - 1.0).norm() < 1e-5,
                "x {x}: {te} vs {want_te}"
            );
        }
    }

    // Bad electrical sizes give NaN, never a panic.
    #[test]
    fn bad_sizes_are_nan() {
        for x in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let (tm, te) = pec_cylinder_factors(x);
            assert!(tm.re.is_nan() && te.re.is_nan());
        }
    }
}
