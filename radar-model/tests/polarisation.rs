//! Pins the polarisation behaviour of the scattering model: a sphere does not depolarise
//! (co-polar VV = HH, cross-polar HV ≈ 0), and a rod scatters by the 2x2 matrix of the exact
//! conducting-cylinder series, sample by sample (co-polar ratio, no cross-polar at 0°, the
//! cross-polar return of a rod at 45°).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::UnitQuaternion;
use radar_model::cylinder::pec_cylinder_backscatter_2d;
use radar_model::{
    Antenna, Complex64, EchoModel, HornPattern, RadarScene, SPEED_OF_LIGHT_MPS, Scatterer, Vec3,
    Waveform,
};
use rand_chacha::ChaCha20Rng;
use rand_core::SeedableRng;

fn model(o: Scatterer) -> EchoModel {
    let p = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
    EchoModel {
        waveform: Waveform::new(8e9, 4e9, 128).unwrap(),
        tx_pattern: p,
        rx_pattern: p,
        scene: RadarScene {
            objects: vec![o],
            ..Default::default()
        },
        noise: None,
        receiver: Default::default(),
    }
}

/// Echo energy with the Tx E-field along `et` and the Rx along `er` (unit, ⊥ x).
fn energy(m: &EchoModel, et: Vec3, er: Vec3) -> f64 {
    let a = |e: Vec3| Antenna {
        p_WA: Vec3::zeros(),
        R_WA: UnitQuaternion::identity(),
        e_A: e,
    };
    let mut rng = ChaCha20Rng::seed_from_u64(0);
    m.echo(&a(et), &a(er), &mut rng)
        .unwrap()
        .iter()
        .map(|z| f64::from(z.norm_sqr()))
        .sum()
}

#[test]
fn a_sphere_does_not_depolarise() {
    let m = model(Scatterer::Sphere {
        name: "s".into(),
        center_W: Vec3::new(0.6, 0.0, 0.0),
        radius_m: 0.02,
    });
    let (v, h) = (Vec3::z(), Vec3::y());
    let vv = energy(&m, v, v);
    let hh = energy(&m, h, h);
    let hv = energy(&m, h, v);
    assert!((vv / hh - 1.0).abs() < 1e-6, "VV {vv} HH {hh}");
    assert!(hv < 1e-6 * vv, "HV {hv} vs VV {vv}");
}

/// The echo samples (f64) with the Tx E-field along `et` and the Rx along `er`.
fn samples(m: &EchoModel, et: Vec3, er: Vec3) -> Vec<Complex64> {
    let a = |e: Vec3| Antenna {
        p_WA: Vec3::zeros(),
        R_WA: UnitQuaternion::identity(),
        e_A: e,
    };
    let mut rng = ChaCha20Rng::seed_from_u64(0);
    m.echo(&a(et), &a(er), &mut rng)
        .unwrap()
        .iter()
        .map(|z| Complex64::new(f64::from(z.re), f64::from(z.im)))
        .collect()
}

#[test]
fn a_rod_scatters_by_the_exact_cylinder_series() {
    // Vertical rod (along z), radius 5 mm, 2 m away at broadside, 6-10 GHz (ka 0.63-1.05):
    // far enough that the horns' fields, transverse to each element's ray (Ludwig's
    // co-polar field), tilt by at most 1.4° along the rod (at 0.6 m, 4.8°: VV falls by
    // cos² of the tilt, HH/VV rises by about θ² averaged over the lit elements, 2e-3).
    // The 2x2 scattering matrix of every element is diag(F_TM, F_TE) in the rod's (u, v)
    // basis, so sample by sample HH / VV = F_TE / F_TM = -S_TE / S_TM (the exact series,
    // radar_model::cylinder, checked against scipy's Bessel functions in
    // tests/radar_link.rs), HV = 0 (the rod's symmetry), and a rod at 45° gives
    // HV = (F_TM - F_TE) / 2 against the vertical rod's VV = F_TM. Tolerance: the factors'
    // knot interpolation (1e-4) and the f32 samples.
    let (a, l) = (0.005, 0.1);
    let rod = |u: Vec3| {
        model(Scatterer::Link {
            name: "rod".into(),
            from_W: Vec3::new(2.0, 0.0, 0.0) - u * (l / 2.0),
            to_W: Vec3::new(2.0, 0.0, 0.0) + u * (l / 2.0),
            radius_m: a,
        })
    };
    let m = rod(Vec3::z());
    let (v, h) = (Vec3::z(), Vec3::y());
    let (vv, hh, hv) = (samples(&m, v, v), samples(&m, h, h), samples(&m, h, v));
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let hv45 = samples(&rod(Vec3::new(0.0, s, s)), h, v);
    let w = m.waveform;
    let peak = vv.iter().map(|z| z.norm()).fold(0.0, f64::max);
    for i in 0..w.samples {
        let ka = std::f64::consts::TAU * w.frequency_hz(i) / SPEED_OF_LIGHT_MPS * a;
        let (s_tm, s_te) = pec_cylinder_backscatter_2d(ka);
        let want = -s_te / s_tm;
        assert!(
            (hh[i] / vv[i] - want).norm() < 1e-3 * want.norm().max(1.0),
            "sample {i} (ka {ka:.3}): HH/VV {} vs F_TE/F_TM {want}",
            hh[i] / vv[i]
        );
        assert!(hv[i].norm() < 1e-6 * peak, "HV {} at sample {i}", hv[i]);
        let want45 = 0.5 * (1.0 - want);
        assert!(
            (hv45[i] / vv[i] - want45).norm() < 1e-3,
            "sample {i}: HV45/VV {} vs (F_TM - F_TE)/(2 F_TM) {want45}",
            hv45[i] / vv[i]
        );
    }
}
