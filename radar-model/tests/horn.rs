//! Pins the pyramidal horn (`HornPattern::pyramidal`) against aperture theory: its widths
//! are the textbook half-power constants (0.8859 λ/Θ E-plane, 1.1890 λ/Θ H-plane) for narrow
//! beams, its beam narrows as 1/f, its first sidelobes are the uniform and cosine
//! apertures' (−13.26 and −23.00 dB), its peak gain radiates 4π sr over the sphere, its
//! planes turn with the E-field; and the echo model carries the pattern across the band: a
//! point target's echo per frequency sample is the radar equation with the pattern at that
//! frequency, for the pyramidal horn, and the Gaussian's for the Gaussian beam.
#![allow(clippy::unwrap_used, clippy::expect_used, non_snake_case)]

use nalgebra::UnitQuaternion;
use radar_model::{
    Antenna, EchoModel, HornPattern, RadarScene, SPEED_OF_LIGHT_MPS, Scatterer, Vec3, Waveform,
};
use rand_chacha::ChaCha20Rng;
use rand_core::SeedableRng;
use std::f64::consts::PI;

/// The half-power points of sinc(x)² and of (cos x / (1 − (2x/π)²))², and the first
/// sidelobes of both (scipy.optimize.brentq and a 2e5-point scan of the patterns; Balanis,
/// *Antenna Theory*, 3rd ed., 2005, Table 12.1: 50.6 λ/b deg and 68.8 λ/a deg, −13.26 and
/// −23 dB).
const E_HALF_POWER_X: f64 = 1.391_557_378;
const H_HALF_POWER_X: f64 = 1.867_621_511;
const E_SIDELOBE_DB: f64 = -13.261;
const H_SIDELOBE_DB: f64 = -22.999;

fn dir(theta_h: f64, theta_v: f64) -> Vec3 {
    Vec3::new(1.0, theta_h.tan(), theta_v.tan()).normalize()
}

#[test]
fn narrow_horns_have_the_aperture_constants_and_narrow_with_frequency() {
    let f = 8e9;
    let lambda = SPEED_OF_LIGHT_MPS / f;
    let theta = 3f64.to_radians();
    let p = HornPattern::pyramidal(theta, theta, f).unwrap();
    let ap = p.aperture.unwrap();
    // sin(Θ/2) = 2 x_½ / (k w): w = x_½ λ / (π sin(Θ/2)); the obliquity (1 + cos θ)/2 at
    // 1.5° moves it by 1e-4.
    let want_b = E_HALF_POWER_X * lambda / (PI * (0.5 * theta).sin());
    let want_a = H_HALF_POWER_X * lambda / (PI * (0.5 * theta).sin());
    assert!(
        (ap.e_plane_m / want_b - 1.0).abs() < 1e-3,
        "{} vs {want_b}",
        ap.e_plane_m
    );
    assert!(
        (ap.h_plane_m / want_a - 1.0).abs() < 1e-3,
        "{} vs {want_a}",
        ap.h_plane_m
    );
    // Half power at half the beamwidth in each plane, at the design frequency (20° horn).
    let q = HornPattern::pyramidal(20f64.to_radians(), 30f64.to_radians(), f).unwrap();
    let g0 = q.gain(&Vec3::x());
    assert!((g0 / q.peak_gain() - 1.0).abs() < 1e-12);
    let h = q.gain(&dir(10f64.to_radians(), 0.0)) / g0;
    let v = q.gain(&dir(0.0, 15f64.to_radians())) / g0;
    assert!((h - 0.5).abs() < 1e-9 && (v - 0.5).abs() < 1e-9, "{h} {v}");
    // At 1.25 f the half-power angle of the narrow horn is 1/1.25 of it (small angles).
    let z = Vec3::z();
    let half = |fq: f64| {
        let (mut lo, mut hi) = (0.0, 0.1);
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            if p.gain_at(&dir(m, 0.0), &z, fq) / p.gain_at(&Vec3::x(), &z, fq) > 0.5 {
                lo = m;
            } else {
                hi = m;
            }
        }
        lo
    };
    let ratio = half(f) / half(1.25 * f);
    assert!((ratio - 1.25).abs() < 1e-3, "{ratio}");
    // The peak gain grows as f².
    let g = |fq: f64| p.gain_at(&Vec3::x(), &z, fq);
    assert!((g(1.25 * f) / g(f) - 1.5625).abs() < 1e-12);
}

#[test]
fn first_sidelobes_are_the_uniform_and_cosine_apertures() {
    // A 4° horn: its first sidelobes sit near 6° and 9°, where the obliquity factor
    // (1 + cos θ)/2 costs under 0.03 dB.
    let f = 8e9;
    let p = HornPattern::pyramidal(4f64.to_radians(), 4f64.to_radians(), f).unwrap();
    let g0 = p.gain(&Vec3::x());
    let sidelobe = |along: fn(f64) -> Vec3, from: f64, to: f64| {
        (0..20_000)
            .map(|i| from + (to - from) * i as f64 / 20_000.0)
            .map(|t| p.gain(&along(t)) / g0)
            .fold(0.0f64, f64::max)
    };
    let ap = p.aperture.unwrap();
    let lambda = SPEED_OF_LIGHT_MPS / f;
    // Between the first and second nulls: sin θ = λ/b .. 2λ/b (E), 1.5λ/a .. 2.5λ/a (H).
    let e = sidelobe(
        |t| Vec3::new(t.cos(), 0.0, t.sin()),
        (lambda / ap.e_plane_m).asin(),
        (2.0 * lambda / ap.e_plane_m).asin(),
    );
    let h = sidelobe(
        |t| Vec3::new(t.cos(), t.sin(), 0.0),
        (1.5 * lambda / ap.h_plane_m).asin(),
        (2.5 * lambda / ap.h_plane_m).asin(),
    );
    let (e_db, h_db) = (10.0 * e.log10(), 10.0 * h.log10());
    // The field's sign: negative in the first sidelobes (sinc and the cosine aperture's
    // factor change sign at their first nulls), positive on the axis.
    let z = Vec3::z();
    let first_e = 1.5 * lambda / ap.e_plane_m;
    let first_h = 2.0 * lambda / ap.h_plane_m;
    let t = first_e.asin();
    assert!(p.field_at(&Vec3::new(t.cos(), 0.0, t.sin()), &z, f) < 0.0);
    let t = first_h.asin();
    assert!(p.field_at(&Vec3::new(t.cos(), t.sin(), 0.0), &z, f) < 0.0);
    assert!(p.field_at(&Vec3::x(), &z, f) > 0.0);
    assert!((e_db - E_SIDELOBE_DB).abs() < 0.05, "E-plane {e_db} dB");
    assert!((h_db - H_SIDELOBE_DB).abs() < 0.05, "H-plane {h_db} dB");
}

#[test]
fn the_peak_gain_radiates_four_pi_over_the_sphere() {
    // ∫ G dΩ = 4π for a lossless antenna: the aperture's G_0 = 4π ε_ap a b / λ² with
    // ε_ap = 8/π² is exact in the large-aperture limit (Balanis §12.5.2); a 10° horn
    // (a ≈ 6.8 λ, b ≈ 5.1 λ) is within 2 % of it. Midpoint rule over the front
    // hemisphere in (θ, φ), 2 000 × 720 cells.
    let p = HornPattern::pyramidal(10f64.to_radians(), 10f64.to_radians(), 8e9).unwrap();
    let (nt, np) = (2000, 720);
    let mut total = 0.0;
    for i in 0..nt {
        let t = (i as f64 + 0.5) * 0.5 * PI / nt as f64;
        for j in 0..np {
            let ph = (j as f64 + 0.5) * 2.0 * PI / np as f64;
            let d = Vec3::new(t.cos(), t.sin() * ph.cos(), t.sin() * ph.sin());
            total += p.gain(&d) * t.sin();
        }
    }
    total *= (0.5 * PI / nt as f64) * (2.0 * PI / np as f64);
    let ratio = total / (4.0 * PI);
    assert!((ratio - 1.0).abs() < 0.02, "∫ G dΩ / 4π = {ratio}");
}

#[test]
fn the_planes_turn_with_the_e_field_and_the_gaussian_ignores_it() {
    let f = 8e9;
    let p = HornPattern::pyramidal(20f64.to_radians(), 30f64.to_radians(), f).unwrap();
    let d = dir(7f64.to_radians(), 0.0);
    let turned = Vec3::new(d.x, d.z, d.y);
    // A horn whose E-field is y has its E-plane horizontal: what the upright horn did
    // vertically it now does horizontally.
    let a = p.gain_at(&d, &Vec3::z(), f);
    let b = p.gain_at(&turned, &Vec3::y(), f);
    assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
    let g = HornPattern::gaussian(20f64.to_radians(), 30f64.to_radians());
    assert_eq!(g.gain_at(&d, &Vec3::y(), 2.0 * f), g.gain(&d));
    assert!(!g.varies_with_frequency() && p.varies_with_frequency());
    // Beamwidths a pyramidal horn cannot have are refused.
    let err = HornPattern::pyramidal(150f64.to_radians(), 0.3, f).unwrap_err();
    assert!(err.to_string().contains("horizontal"), "{err}");
}

#[test]
fn a_point_target_off_boresight_follows_the_pattern_at_every_frequency() {
    // Radar equation per sample: |s_n| = sqrt(G_t G_r)(f_n) (c / f_n) sqrt(σ) /
    // ((4π)^{3/2} R_t R_r), each horn's gain toward the target at f_n. The model takes the
    // pattern at 17 frequencies and linearly between: 5.8e-4 of exact at worst here (6-10 GHz,
    // the target 8° off boresight in both planes), plus the stored samples' f32 rounding.
    let w = Waveform::new(8e9, 4e9, 512).unwrap();
    let fc = w.center_frequency_hz();
    let pyr = HornPattern::pyramidal(20f64.to_radians(), 20f64.to_radians(), fc).unwrap();
    let gauss = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
    let t = Vec3::new(0.0, 0.04, 0.0);
    let r = Vec3::new(0.0, -0.04, 0.0);
    let p = Vec3::new(
        0.5,
        0.5 * 8f64.to_radians().tan(),
        0.5 * 8f64.to_radians().tan(),
    );
    let sigma: f64 = 0.01;
    let antenna = |p_WA: Vec3| Antenna {
        p_WA,
        R_WA: UnitQuaternion::identity(),
        e_A: Vec3::z(),
    };
    let (tx, rx) = (antenna(t), antenna(r));
    let mut swings = Vec::new();
    for pattern in [pyr, gauss] {
        let m = EchoModel {
            waveform: w,
            tx_pattern: pattern,
            rx_pattern: pattern,
            scene: RadarScene {
                objects: vec![Scatterer::Point {
                    p_W: p,
                    rcs_m2: sigma,
                    name: "target".into(),
                }],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let s = m
            .echo(&tx, &rx, &mut ChaCha20Rng::seed_from_u64(0))
            .unwrap();
        let (dt, rt) = tx.look(&p);
        let (dr, rr) = rx.look(&p);
        let mut worst = 0.0f64;
        let mut gains = Vec::new();
        for (n, z) in s.iter().enumerate() {
            let f = w.frequency_hz(n);
            let g = (pattern.gain_at(&dt, &tx.e_A, f) * pattern.gain_at(&dr, &rx.e_A, f)).sqrt();
            let on_axis = pattern.gain_at(&Vec3::x(), &tx.e_A, f);
            gains.push(g / on_axis);
            let want =
                g * (SPEED_OF_LIGHT_MPS / f) * sigma.sqrt() / ((4.0 * PI).powf(1.5) * rt * rr);
            worst = worst.max((f64::from(z.norm()) / want - 1.0).abs());
        }
        eprintln!("worst relative error {worst:.2e}");
        assert!(worst < 7e-4, "worst relative error {worst}");
        let (lo, hi) = gains
            .iter()
            .fold((f64::MAX, 0.0f64), |(l, h), g| (l.min(*g), h.max(*g)));
        swings.push(20.0 * (hi / lo).log10());
    }
    // Toward the target, the pyramidal horn's gain over its peak changes across the band
    // as its beam narrows (the check above is not vacuous); the Gaussian's does not.
    assert!(swings[0] > 3.0 && swings[1] < 1e-9, "{swings:?} dB");
}

/// Ludwig's third definition written with θ (off x_A) and φ (from e_A toward x_A × e_A)
/// in spherical coordinates: `(ĉ_co, ĉ_cross) = (cos φ θ̂ − sin φ φ̂, sin φ θ̂ + cos φ φ̂)` in
/// the basis (e_A, x_A × e_A, x_A).
fn ludwig3(theta: f64, phi: f64) -> (Vec3, Vec3) {
    let t_hat = Vec3::new(
        theta.cos() * phi.cos(),
        theta.cos() * phi.sin(),
        -theta.sin(),
    );
    let p_hat = Vec3::new(-phi.sin(), phi.cos(), 0.0);
    (
        t_hat * phi.cos() - p_hat * phi.sin(),
        t_hat * phi.sin() + p_hat * phi.cos(),
    )
}

/// The cross-polar model against Ludwig's definition and the E-field aperture's ratio
/// `sin φ cos φ (1 − cos θ) / (cos² φ + sin² φ cos θ)` (Balanis §12.5), written here in
/// angles: the unit vectors, the lobes' shape (scaled to the level at half the half-power
/// beamwidth in the diagonal plane), nothing in the principal planes, for both E-fields.
#[test]
fn the_cross_polar_lobes_are_ludwigs_third_definition() {
    let level_db = -25.0;
    let horn = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians())
        .with_cross_polar(level_db)
        .unwrap();
    let x = horn.cross_polar.unwrap();
    let shape = |t: f64, p: f64| {
        p.sin() * p.cos() * (1.0 - t.cos()) / (p.cos().powi(2) + p.sin().powi(2) * t.cos())
    };
    let t_ref = 10f64.to_radians();
    let kappa = 10f64.powf(level_db / 20.0) / shape(t_ref, std::f64::consts::FRAC_PI_4);
    for e_A in [Vec3::z(), Vec3::y()] {
        let h = Vec3::x().cross(&e_A);
        for theta_deg in [0.5, 5.0, 10.0, 25.0, 60.0] {
            for phi_deg in [0.0, 20.0, 45.0, 90.0, 135.0, 200.0, 315.0] {
                let (t, p) = (f64::to_radians(theta_deg), f64::to_radians(phi_deg));
                let d = e_A * (t.sin() * p.cos()) + h * (t.sin() * p.sin()) + Vec3::x() * t.cos();
                let (co, cross) = ludwig3(t, p);
                let to_frame = |v: Vec3| e_A * v.x + h * v.y + Vec3::x() * v.z;
                let (co, cross) = (to_frame(co), to_frame(cross));
                assert!((radar_model::CrossPolar::co_unit(&d, &e_A) - co).norm() < 1e-12);
                assert!((radar_model::CrossPolar::unit(&d, &e_A) - cross).norm() < 1e-12);
                let want = (kappa * shape(t, p)).clamp(-1.0, 1.0);
                let got = x.ratio(&d, &e_A);
                assert!(
                    (got - want).abs() < 1e-12,
                    "θ {theta_deg}° φ {phi_deg}°: {got} vs {want}"
                );
                let pol = horn.polarisation_A(&d, &e_A);
                assert!((pol - (co + cross * want)).norm() < 1e-12);
                assert!(pol.dot(&d).abs() < 1e-12, "transverse to the ray");
            }
        }
    }
    let diag = |t: f64| {
        let s = t.sin() / 2f64.sqrt();
        Vec3::new(t.cos(), s, s)
    };
    let at_ref = x.ratio(&diag(t_ref), &Vec3::z()).abs();
    assert!((20.0 * at_ref.log10() - level_db).abs() < 1e-9, "{at_ref}");
    // Toward grazing angles the shape grows without bound: capped at the co-polar field.
    assert_eq!(x.ratio(&diag(85f64.to_radians()), &Vec3::z()).abs(), 1.0);
    // Levels must be below the co-polar field; beamwidths finite and > 0.
    let g = HornPattern::gaussian(0.3, 0.3);
    assert!(g.with_cross_polar(0.0).is_err() && g.with_cross_polar(f64::NAN).is_err());
    assert!(
        HornPattern::gaussian(0.0, 0.3)
            .with_cross_polar(-20.0)
            .is_err()
    );
    assert_eq!(
        g.with_cross_polar(f64::NEG_INFINITY)
            .unwrap()
            .cross_polar
            .unwrap()
            .level,
        0.0
    );
}

/// A metal sphere on the horns' diagonal at the reference angle, seen by a co-located pair
/// (VV, and HV: the Rx turned 90°) with −25 dB horns: the cross channel is the sum of the
/// two horns' cross-polar fields, twice the level (−19.0 dB); in a principal plane the
/// cross channel is empty (Ludwig's co-polar fields of the two horns are orthogonal).
#[test]
fn a_sphere_shows_in_the_cross_channel_at_twice_the_horns_level() {
    let w = Waveform::new(8e9, 4e9, 32).unwrap();
    let level_db = -25.0;
    let horn = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians())
        .with_cross_polar(level_db)
        .unwrap();
    let echo_energy = |pattern: HornPattern, at: Vec3, e_r: Vec3| {
        let m = EchoModel {
            waveform: w,
            tx_pattern: pattern,
            rx_pattern: pattern,
            scene: RadarScene {
                objects: vec![Scatterer::Sphere {
                    name: "s".into(),
                    center_W: at,
                    radius_m: 0.03,
                }],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let a = |e_A: Vec3| Antenna {
            p_WA: Vec3::zeros(),
            R_WA: UnitQuaternion::identity(),
            e_A,
        };
        let s = m
            .echo(&a(Vec3::z()), &a(e_r), &mut ChaCha20Rng::seed_from_u64(0))
            .unwrap();
        s.iter().map(|z| f64::from(z.norm_sqr())).sum::<f64>()
    };
    let t = 10f64.to_radians();
    let r = 2.0;
    let diagonal = Vec3::new(t.cos(), t.sin() / 2f64.sqrt(), t.sin() / 2f64.sqrt()) * r;
    let ratio_db = |pattern, at| {
        10.0 * (echo_energy(pattern, at, Vec3::y()) / echo_energy(pattern, at, Vec3::z())).log10()
    };
    let want = level_db + 20.0 * 2f64.log10();
    let got = ratio_db(horn, diagonal);
    assert!(
        (got - want).abs() < 0.1,
        "HV/VV on the diagonal: {got:.3} dB vs {want:.3} dB"
    );
    let principal = Vec3::new(t.cos(), t.sin(), 0.0) * r;
    eprintln!(
        "HV/VV: diagonal {got:.4} dB (want {want:.4}), principal {:.1} dB",
        ratio_db(horn, principal)
    );
    assert!(
        ratio_db(horn, principal) < -100.0,
        "{}",
        ratio_db(horn, principal)
    );
}
