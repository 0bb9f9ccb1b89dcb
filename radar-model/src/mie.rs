//! Exact monostatic backscatter of a perfectly conducting sphere: the Mie series.
//!
//! # Series
//! For a perfectly conducting (PEC) sphere of radius `a` (m) at wavenumber `k = 2π f / c`
//! (rad/m), with `x = ka`, the Mie coefficients are (Bohren & Huffman, *Absorption and
//! Scattering of Light by Small Particles*, 1983, §4.4 with m → ∞; Ruck et al., *Radar
//! Cross Section Handbook*, 1970, §3.2.1)
//!
//! ```text
//! a_n = ψ_n'(x) / ξ_n'(x),    b_n = ψ_n(x) / ξ_n(x),    ξ_n = ψ_n + i Y_n
//! F   = Σ_{n=1}^{n_max} (n + ½) (-1)^n (a_n - b_n)
//! σ   = π a² · 4 |F|² / x²                                            (m²)
//! ```
//!
//! with the Riccati–Bessel functions `ψ_n(x) = x j_n(x)`, `Y_n(x) = x y_n(x)` (B&H write
//! `χ_n = -Y_n`), and `e^{-iωt}` time dependence inside the series.
//!
//! # Phase reference
//! twin uses `e^{+jωt}` (a path L gives `exp(-j k L)`, see [`crate::EchoModel`]), so the
//! series is conjugated. The returned *normalised backscatter amplitude* is
//!
//! ```text
//! S(ka) = j (2 / x) · conj(F),    σ = π a² |S|²,    s = √π a · S   (m)
//! ```
//!
//! referenced to the sphere's **centre**: the far-field monostatic echo of the sphere equals
//! that of a point scatterer at the centre with complex `sqrt(σ) = s`. The two limits fix
//! the constant `j` and are pinned by the tests:
//!
//! * Rayleigh (`ka ≪ 1`): `S → +3 (ka)²` (real, positive: the induced electric dipole
//!   4π a³ and magnetic dipole -2π a³ add in backscatter), `σ → 9 π a² (ka)⁴` (Ruck §3.2.1.1);
//! * optical (`ka ≫ 1`): `S → -e^{+2j ka} (1 + j / (2ka))`, the specular reflection (Γ = -1)
//!   from the front point, which lies `a` nearer than the centre, and `σ → π a²`.
//!
//! # Numerics
//! * Terms: at least `n_max = ⌈x + 4.05 x^{1/3} + 2⌉` (Wiscombe, *Appl. Opt.* 19, 1505,
//!   1980, made for about 1e-8), then on until `n (|a_n| + |b_n|)` is below `1e-17` of
//!   its value at n = 1 (terms past `n ≈ x` fall off faster than exponentially; at most 60
//!   more).
//! * `ψ_n` by Miller's downward recurrence `ψ_{n-1} = (2n+1)/x ψ_n - ψ_{n+1}` started at
//!   `n_max + 20 + 10 x^{1/3}` (stable for the minimal solution), rescaled against overflow
//!   and normalised on whichever of `ψ_0 = sin x`, `ψ_1 = sin x / x - cos x` is larger.
//! * `Y_n` by upward recurrence from `Y_0 = -cos x`, `Y_1 = -cos x / x - sin x` (stable
//!   for the dominant solution). Derivatives: `f_n' = f_{n-1} - n f_n / x`.
//! * The Wronskian `ψ_n Y_{n-1} - ψ_{n-1} Y_n = 1` checks both (unit test).
//! * Below `ka = 1e-4` the Rayleigh term `3 (ka)²` is returned (relative error
//!   `5 (ka)² / 54 < 1e-9`); above `ka = 1e5` the series is refused (10⁵ terms).

use crate::{Complex64, RadarError, SPEED_OF_LIGHT_MPS};
use std::f64::consts::{PI, TAU};

/// Below this `ka` the Rayleigh term is returned instead of the series.
pub const MIE_RAYLEIGH_KA: f64 = 1e-4;
/// Largest `ka` the series is evaluated for.
pub const MIE_MAX_KA: f64 = 1e5;

/// The exact monostatic backscatter of a PEC sphere at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereBackscatter {
    /// Electrical size ka (dimensionless).
    pub ka: f64,
    /// Complex backscatter amplitude s (m), `e^{+jωt}` convention, referenced to the centre
    /// (see the module docs): the far-field echo is that of a point at the centre with
    /// complex `sqrt(σ) = s`.
    pub amplitude_m: Complex64,
    /// Monostatic radar cross-section σ = |s|² (m²).
    pub rcs_m2: f64,
}

/// Terms summed past [`mie_terms`] at most.
const MIE_EXTRA_TERMS: usize = 60;

/// Wiscombe's (1980) number of series terms for size parameter `x`; the sum goes on past
/// it until the terms are below rounding.
pub fn mie_terms(x: f64) -> usize {
    (x + 4.05 * x.cbrt() + 2.0).ceil() as usize
}

/// The exact backscatter of a PEC sphere of radius `radius_m` (m) at `frequency_hz` (Hz).
pub fn pec_sphere_backscatter(
    radius_m: f64,
    frequency_hz: f64,
) -> Result<SphereBackscatter, RadarError> {
    RadarError::require_positive("radius_m", radius_m)?;
    RadarError::require_positive("frequency_hz", frequency_hz)?;
    let ka = TAU * frequency_hz / SPEED_OF_LIGHT_MPS * radius_m;
    let s = pec_sphere_backscatter_normalised(ka)? * (PI.sqrt() * radius_m);
    Ok(SphereBackscatter {
        ka,
        amplitude_m: s,
        rcs_m2: s.norm_sqr(),
    })
}

/// The normalised backscatter amplitude `S(ka)` of a PEC sphere (`σ = π a² |S|²`, phase
/// referenced to the centre, `e^{+jωt}`; see the module docs).
pub fn pec_sphere_backscatter_normalised(ka: f64) -> Result<Complex64, RadarError> {
    check_ka(ka)?;
    if ka < MIE_RAYLEIGH_KA {
        return Ok(Complex64::new(3.0 * ka * ka, 0.0));
    }
    let mut f = Complex64::new(0.0, 0.0);
    for (i, (a, b)) in coefficients(ka).iter().enumerate() {
        let n = i + 1;
        let term = (a - b) * (n as f64 + 0.5);
        f += if n % 2 == 0 { term } else { -term };
    }
    finite(Complex64::new(0.0, 2.0 / ka) * f.conj())
}

/// The normalised bistatic amplitudes `(S_⊥, S_∥)` of a PEC sphere near backscatter, for
/// the bistatic angle `gamma_rad` between the directions from the centre to Tx and to Rx
/// (scattering angle `θ = π - γ`), E perpendicular to / in the plane of Tx, Rx and the
/// centre. Same normalisation and phase reference as
/// [`pec_sphere_backscatter_normalised`], to which both reduce at γ = 0:
///
/// ```text
/// S_1(θ) = Σ (2n+1)/(n(n+1)) (a_n π_n + b_n τ_n),   S_2(θ) = Σ (2n+1)/(n(n+1)) (a_n τ_n + b_n π_n)
/// S_⊥ = -j (2/x) conj(S_1),   S_∥ = +j (2/x) conj(S_2)
/// ```
///
/// with the angular functions of Bohren & Huffman (4.46): `π_1 = 1`, `π_2 = 3μ`,
/// `π_n = ((2n-1) μ π_{n-1} - n π_{n-2}) / (n-1)`, `τ_n = n μ π_n - (n+1) π_{n-1}`, `μ = cos θ`.
/// The co-polar receive vector is the transmit one mirrored in the plane normal to the
/// bisector (what a specular reflection does), so that S_∥ stays continuous at γ = 0.
pub fn pec_sphere_bistatic_normalised(
    ka: f64,
    gamma_rad: f64,
) -> Result<(Complex64, Complex64), RadarError> {
    check_ka(ka)?;
    if !(gamma_rad.is_finite() && (0.0..=PI).contains(&gamma_rad)) {
        return Err(RadarError::OutOfRange {
            name: "gamma_rad",
            value: gamma_rad,
            reason: "the bistatic angle must be within [0, π]",
        });
    }
    let mu = -gamma_rad.cos();
    let (mut s1, mut s2) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    let (mut pi_prev, mut pi) = (0.0, 1.0);
    for (i, (a, b)) in coefficients(ka).iter().enumerate() {
        let n = (i + 1) as f64;
        if i > 0 {
            let next = ((2.0 * n - 1.0) * mu * pi - n * pi_prev) / (n - 1.0);
            pi_prev = pi;
            pi = next;
        }
        let tau = n * mu * pi - (n + 1.0) * pi_prev;
        let w = (2.0 * n + 1.0) / (n * (n + 1.0));
        s1 += (a * pi + b * tau) * w;
        s2 += (a * tau + b * pi) * w;
    }
    Ok((
        finite(Complex64::new(0.0, -2.0 / ka) * s1.conj())?,
        finite(Complex64::new(0.0, 2.0 / ka) * s2.conj())?,
    ))
}

fn check_ka(ka: f64) -> Result<(), RadarError> {
    if ka.is_finite() && ka > 0.0 && ka <= MIE_MAX_KA {
        Ok(())
    } else {
        Err(RadarError::OutOfRange {
            name: "ka",
            value: ka,
            reason: "the Mie series is evaluated for 0 < ka <= 1e5",
        })
    }
}

fn finite(s: Complex64) -> Result<Complex64, RadarError> {
    if s.re.is_finite() && s.im.is_finite() {
        Ok(s)
    } else {
        Err(RadarError::NonFinite {
            what: "Mie series",
            pulse: 0,
        })
    }
}

/// The Mie coefficients `(a_n, b_n)`, n = 1.., as many as the series needs (see the
/// module docs).
fn coefficients(x: f64) -> Vec<(Complex64, Complex64)> {
    let n_min = mie_terms(x);
    let n_cap = n_min + MIE_EXTRA_TERMS;
    let (psi, y) = riccati_bessel(x, n_cap);
    let mut out = Vec::with_capacity(n_min + 8);
    let mut first = 0.0;
    for n in 1..=n_cap {
        let nf = n as f64;
        let dpsi = psi[n - 1] - nf * psi[n] / x;
        let dy = y[n - 1] - nf * y[n] / x;
        let a = dpsi / Complex64::new(dpsi, dy);
        let b = psi[n] / Complex64::new(psi[n], y[n]);
        let size = a.norm() + b.norm();
        if n == 1 {
            first = size;
        }
        out.push((a, b));
        if n >= n_min && nf * size < 1e-17 * first {
            break;
        }
    }
    out
}

/// Riccati–Bessel functions `ψ_n(x) = x j_n(x)` and `Y_n(x) = x y_n(x)` for n = 0..=n_max
/// (see the module docs for the recurrences). `x > 0`.
pub(crate) fn riccati_bessel(x: f64, n_max: usize) -> (Vec<f64>, Vec<f64>) {
    let n_max = n_max.max(1);
    // ψ: Miller's algorithm, downward from well above n_max.
    let start = n_max + 20 + (10.0 * x.cbrt()).ceil() as usize;
    let mut f = vec![0.0; start + 2];
    f[start] = 1.0;
    for n in (1..=start).rev() {
        f[n - 1] = (2 * n + 1) as f64 / x * f[n] - f[n + 1];
        if f[n - 1].abs() > 1e250 {
            for v in &mut f[n - 1..] {
                *v *= 1e-250;
            }
        }
    }
    let (s, c) = x.sin_cos();
    let psi0 = s;
    let psi1 = s / x - c;
    let scale = if psi0.abs() >= psi1.abs() {
        psi0 / f[0]
    } else {
        psi1 / f[1]
    };
    let psi: Vec<f64> = f[..=n_max].iter().map(|v| v * scale).collect();
    // Y: upward (the dominant solution).
    let mut y = vec![0.0; n_max + 1];
    y[0] = -c;
    y[1] = -c / x - s;
    for n in 1..n_max {
        y[n + 1] = (2 * n + 1) as f64 / x * y[n] - y[n - 1];
    }
    (psi, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn riccati_bessel_closed_forms_and_wronskian() {
        // ψ_2 = (3/x² - 1) sin x - 3 cos x / x (DLMF 10.49.3), Y_2 likewise with
        // sin → -cos, cos → sin.
        for &x in &[0.3, 1.0, 2.7, 9.5, 40.0] {
            let (psi, y) = riccati_bessel(x, mie_terms(x));
            let (s, c) = f64::sin_cos(x);
            let psi2 = (3.0 / (x * x) - 1.0) * s - 3.0 * c / x;
            let y2 = -(3.0 / (x * x) - 1.0) * c - 3.0 * s / x;
            assert!((psi[2] - psi2).abs() < 1e-13 * (1.0 + psi2.abs()), "x {x}");
            assert!((y[2] - y2).abs() < 1e-13 * (1.0 + y2.abs()), "x {x}");
        }
        // ψ_n Y_{n-1} - ψ_{n-1} Y_n = 1 (DLMF 10.50.3 times x²) for every term used, far
        // into the evanescent orders n > x where upward recurrence for ψ would fail.
        for &x in &[1e-3, 0.05, 1.0, 3.3, 12.0, 75.0, 400.0, 3000.0] {
            let n_max = mie_terms(x);
            let (psi, y) = riccati_bessel(x, n_max);
            for n in 1..=n_max {
                let w = psi[n] * y[n - 1] - psi[n - 1] * y[n];
                let scale = (psi[n] * y[n - 1]).abs() + (psi[n - 1] * y[n]).abs();
                assert!(
                    (w - 1.0).abs() < 64.0 * f64::EPSILON * scale.max(1.0),
                    "x {x} n {n}: W = {w}"
                );
            }
        }
    }

    #[test]
    fn series_matches_arbitrary_precision_reference() {
        // S(ka) computed with mpmath 1.3 at 40 significant digits (Bessel functions of
        // half-integer order, the same series summed to n_max + 30): an independent peer.
        let reference = [
            (0.1, 0.029_972_262_089_396_2, -1.011_913_113_328_38e-5),
            (0.5, 0.726_705_258_852_566, -0.038_415_432_476_237_6),
            (1.0, 1.759_259_339_068_51, -0.736_595_629_061_11),
            (2.0, 0.016_858_180_714_193_1, 1.003_921_752_424_14),
            (3.0, -0.721_009_939_242_519, 0.030_167_795_198_522_4),
            (5.0, 0.934_423_619_357_116, 0.543_773_435_086_619),
            (8.0, 0.871_864_705_237_141, 0.416_577_043_554_005),
            (10.0, -0.403_835_071_903_554, -0.875_298_492_316_73),
            (20.0, 0.685_583_086_282_317, -0.704_509_211_794_975),
        ];
        for (ka, re, im) in reference {
            let s = pec_sphere_backscatter_normalised(ka).unwrap();
            let want = Complex64::new(re, im);
            assert!(
                (s - want).norm() < 1e-12 * want.norm(),
                "ka {ka}: {s} vs {want}"
            );
        }
    }

    #[test]
    fn rayleigh_limit() {
        // σ → 9 π a² (ka)⁴ (Ruck et al. 1970, §3.2.1.1), the amplitude real and positive;
        // the relative correction is O((ka)²).
        for &ka in &[2e-4, 1e-3, 1e-2, 3e-2] {
            let s = pec_sphere_backscatter_normalised(ka).unwrap();
            let rayleigh = 3.0 * ka * ka;
            assert!(
                (s.re / rayleigh - 1.0).abs() < 0.2 * ka * ka,
                "ka {ka}: {s}"
            );
            assert!(s.im.abs() < ka * rayleigh, "ka {ka}: {s}");
        }
        // The Rayleigh branch joins the series.
        let below = pec_sphere_backscatter_normalised(0.999_999 * MIE_RAYLEIGH_KA).unwrap();
        let above = pec_sphere_backscatter_normalised(1.000_001 * MIE_RAYLEIGH_KA).unwrap();
        assert!((below / above - 1.0).norm() < 1e-5);
    }

    #[test]
    fn optical_limit_is_the_specular_reflection() {
        // σ → π a²; S e^{-2jka} → -(1 + j/(2ka)): the front point (a nearer than the centre),
        // Γ = -1, plus the first curvature term. Creeping waves are e^{-27} down at ka = 2000.
        for &ka in &[500.0, 2000.0] {
            let s = pec_sphere_backscatter_normalised(ka).unwrap();
            assert!(
                (s.norm_sqr() - 1.0).abs() < 2.0 / ka,
                "ka {ka}: {}",
                s.norm_sqr()
            );
            let spec = s * Complex64::from_polar(1.0, -2.0 * ka);
            let corr = (spec + 1.0) * ka;
            assert!(
                (corr - Complex64::new(0.0, -0.5)).norm() < 0.01,
                "ka {ka}: {corr}"
            );
        }
    }

    #[test]
    fn first_resonance_peak() {
        // The classic curve (Ruck et al. 1970, fig. 3-3; Knott, Shaeffer & Tuley, *Radar
        // Cross Section*, 2004, §5): the first maximum, σ/πa² ≈ 3.65, sits just above ka = 1.
        let (ka_peak, peak) = (0..=400)
            .map(|i| {
                let ka = 0.8 + 0.001 * i as f64;
                (
                    ka,
                    pec_sphere_backscatter_normalised(ka).unwrap().norm_sqr(),
                )
            })
            .fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        assert!((peak - 3.65).abs() < 0.01, "peak {peak} at ka {ka_peak}");
        assert!((1.0..1.06).contains(&ka_peak), "peak at ka {ka_peak}");
    }

    #[test]
    fn enough_terms() {
        // Wiscombe's count is good to about 1e-11 here; the terms past it that the series
        // adds bring it to rounding: forty more change nothing.
        for &x in &[0.7, 4.0, 33.0, 250.0] {
            let n_max = mie_terms(x) + 30;
            let (psi, y) = riccati_bessel(x, n_max + 10);
            let s = pec_sphere_backscatter_normalised(x).unwrap();
            let sum = |n_end: usize| {
                let mut f = Complex64::new(0.0, 0.0);
                for n in 1..=n_end {
                    let nf = n as f64;
                    let dpsi = psi[n - 1] - nf * psi[n] / x;
                    let dy = y[n - 1] - nf * y[n] / x;
                    let t = (dpsi / Complex64::new(dpsi, dy)
                        - psi[n] / Complex64::new(psi[n], y[n]))
                        * (nf + 0.5);
                    f += if n % 2 == 0 { t } else { -t };
                }
                f
            };
            let (a, b) = (sum(n_max), sum(n_max + 10));
            assert!((a - b).norm() < 1e-15 * b.norm(), "x {x}");
            let exact = Complex64::new(0.0, 2.0 / x) * b.conj();
            assert!(
                (s - exact).norm() < 1e-14 * exact.norm(),
                "x {x}: {s} vs {exact}"
            );
        }
    }

    #[test]
    fn bistatic_reduces_to_backscatter_and_to_its_limits() {
        for &ka in &[0.3, 2.0, 7.5, 40.0] {
            let s = pec_sphere_backscatter_normalised(ka).unwrap();
            let (p, q) = pec_sphere_bistatic_normalised(ka, 0.0).unwrap();
            assert!((p - s).norm() < 1e-12 * s.norm(), "ka {ka}: {p} vs {s}");
            assert!((q - s).norm() < 1e-12 * s.norm(), "ka {ka}: {q} vs {s}");
        }
        // Rayleigh, bistatic: only n = 1 counts, a_1 → -2j x³/3, b_1 → j x³/3 (e^{-iωt};
        // the electric dipole 4π a³ and the magnetic one -2π a³), S_1 = (3/2)(a_1 + b_1 cos θ),
        // S_2 = (3/2)(a_1 cos θ + b_1) (Bohren & Huffman §4.4): with cos θ = -cos γ,
        // S_⊥ = x² (2 + cos γ) (the electric dipole radiates alike all round E) and
        // S_∥ = x² (1 + 2 cos γ).
        let x: f64 = 1e-3;
        for &g in &[0.3, 1.0, 2.0] {
            let (p, q) = pec_sphere_bistatic_normalised(x, g).unwrap();
            let (wp, wq) = (x * x * (2.0 + g.cos()), x * x * (1.0 + 2.0 * g.cos()));
            assert!((p - wp).norm() < 1e-5 * wp.abs(), "γ {g}: {p} vs {wp}");
            assert!((q - wq).norm() < 1e-5 * wq.abs(), "γ {g}: {q} vs {wq}");
        }
        // Optical, near backscatter: the specular point at the bisector, a cos(γ/2) in front
        // of the centre: S e^{-2jka cos(γ/2)} → -1 for both polarisations.
        for &g in &[0.2, 0.6] {
            let ka: f64 = 2000.0;
            let (p, q) = pec_sphere_bistatic_normalised(ka, g).unwrap();
            let r = Complex64::from_polar(1.0, -2.0 * ka * (0.5 * g).cos());
            assert!((p * r + 1.0).norm() < 0.01, "γ {g}: {}", p * r);
            assert!((q * r + 1.0).norm() < 0.01, "γ {g}: {}", q * r);
        }
        assert!(pec_sphere_bistatic_normalised(1.0, -0.1).is_err());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(pec_sphere_backscatter_normalised(0.0).is_err());
        assert!(pec_sphere_backscatter_normalised(f64::NAN).is_err());
        assert!(pec_sphere_backscatter_normalised(2e5).is_err());
        assert!(pec_sphere_backscatter(-1.0, 1e9).is_err());
        assert!(pec_sphere_backscatter(0.01, 0.0).is_err());
        let b = pec_sphere_backscatter(0.05, 9.5e9).unwrap();
        assert!((b.rcs_m2 - b.amplitude_m.norm_sqr()).abs() < 1e-18);
        assert!((b.ka - TAU * 9.5e9 / SPEED_OF_LIGHT_MPS * 0.05).abs() < 1e-12);
    }
}
