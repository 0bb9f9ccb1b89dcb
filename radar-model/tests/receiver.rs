//! Pins the receiver (`radar_model::receiver`): the Tx–Rx leakage is `a_c exp(−j 2π f τ_c)`
//! over the straight path between the phase centres and moves with the head; an N-bit ADC's
//! error on a busy signal has the variance Δ²/12 of uniform quantisation, and a full-scale
//! tone comes out at SQNR = 6.02 N + 1.76 dB (Widrow & Kollár, *Quantization Noise*, 2008,
//! ch. 4); the converter clips at full scale.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::UnitQuaternion;
use radar_model::{
    Adc, Antenna, Complex64, EchoModel, HornPattern, NoiseSpec, RadarScene, ReceiverSpec,
    SPEED_OF_LIGHT_MPS, Vec3, Waveform,
};
use rand_chacha::ChaCha20Rng;
use rand_core::SeedableRng;
use std::f64::consts::TAU;

fn antenna(p: Vec3) -> Antenna {
    Antenna {
        p_WA: p,
        R_WA: UnitQuaternion::identity(),
        e_A: Vec3::z(),
    }
}

/// An empty scene: only the receiver's own terms (and noise, if any) remain.
fn model(samples: usize, receiver: ReceiverSpec, noise: Option<NoiseSpec>) -> EchoModel {
    let p = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
    EchoModel {
        waveform: Waveform::new(8e9, 4e9, samples).unwrap(),
        tx_pattern: p,
        rx_pattern: p,
        scene: RadarScene::default(),
        noise,
        receiver,
    }
}

fn echo(m: &EchoModel, tx: &Antenna, rx: &Antenna, seed: u64) -> Vec<Complex64> {
    m.echo(tx, rx, &mut ChaCha20Rng::seed_from_u64(seed))
        .unwrap()
        .iter()
        .map(|z| Complex64::new(f64::from(z.re), f64::from(z.im)))
        .collect()
}

#[test]
fn the_leak_runs_straight_between_the_horns_and_moves_with_them() {
    let a_c = 10f64.powf(-40.0 / 20.0);
    let m = model(
        256,
        ReceiverSpec {
            coupling: a_c,
            adc: None,
        },
        None,
    );
    let (tx, rx) = (antenna(Vec3::zeros()), antenna(Vec3::new(0.0, 0.08, 0.0)));
    let e = echo(&m, &tx, &rx, 0);
    let tau = 0.08 / SPEED_OF_LIGHT_MPS;
    for (n, z) in e.iter().enumerate() {
        let want = Complex64::from_polar(a_c, -TAU * m.waveform.frequency_hz(n) * tau);
        // The stored samples are f32: a relative error of 2^-24 per component.
        assert!(
            (z - want).norm() <= 2.0 * f64::from(f32::EPSILON) * a_c,
            "{n}"
        );
    }
    // The head moved: the same leak.
    let shift = Vec3::new(0.3, -0.2, 0.5);
    let moved = echo(&m, &antenna(tx.p_WA + shift), &antenna(rx.p_WA + shift), 0);
    for (a, b) in e.iter().zip(&moved) {
        assert!((a - b).norm() <= 2.0 * f64::from(f32::EPSILON) * a_c);
    }
}

#[test]
fn an_adc_adds_uniform_error_and_a_full_scale_tone_meets_its_sqnr() {
    let (tx, rx) = (antenna(Vec3::zeros()), antenna(Vec3::new(0.0, 0.08, 0.0)));
    // Busy signal: thermal noise of σ per sample, 8 bits over ±4σ (Δ = σ/32). The same
    // noise stream with and without the converter: the difference is its error.
    let (sigma, bits) = (1e-3, 8);
    let adc = Adc::new(bits, 4.0 * sigma).unwrap();
    let noise = Some(NoiseSpec { sigma });
    let ideal = model(64, ReceiverSpec::default(), noise);
    let quantised = model(
        64,
        ReceiverSpec {
            coupling: 0.0,
            adc: Some(adc),
        },
        noise,
    );
    let (mut sum2, mut count) = (0.0, 0usize);
    for seed in 0..2000 {
        let a = echo(&ideal, &tx, &rx, seed);
        let b = echo(&quantised, &tx, &rx, seed);
        for (x, y) in a.iter().zip(&b) {
            let d = y - x;
            sum2 += d.re * d.re + d.im * d.im;
            count += 2;
        }
    }
    let var = sum2 / count as f64;
    let want = adc.step().powi(2) / 12.0;
    // 256 000 components: the variance of a uniform error is estimated to 0.18 % (1σ).
    assert!(
        (var / want - 1.0).abs() < 0.01,
        "error variance {var:e} vs Δ²/12 = {want:e}"
    );
    // A full-scale tone: the leak alone, 4096 samples, FS its amplitude.
    let a_c = 0.01;
    for bits in [6, 8, 12] {
        let tone = |adc| {
            let m = model(4096, ReceiverSpec { coupling: a_c, adc }, None);
            echo(&m, &tx, &antenna(Vec3::new(0.0, 0.0813, 0.0)), 0)
        };
        let clean = tone(None);
        let conv = tone(Some(Adc::new(bits, a_c).unwrap()));
        let err: f64 = clean
            .iter()
            .zip(&conv)
            .map(|(x, y)| (y - x).norm_sqr())
            .sum();
        let sqnr_db = 10.0 * (a_c * a_c * clean.len() as f64 / err).log10();
        let want = 6.02 * f64::from(bits) + 1.76;
        eprintln!("{bits} bits: SQNR {sqnr_db:.2} dB (theory {want:.2} dB)");
        assert!((sqnr_db - want).abs() < 0.3, "{bits} bits: {sqnr_db} dB");
    }
}

#[test]
fn the_converter_clips_at_full_scale() {
    let (tx, rx) = (antenna(Vec3::zeros()), antenna(Vec3::new(0.0, 0.08, 0.0)));
    let adc = Adc::new(4, 1e-3).unwrap();
    let m = model(
        64,
        ReceiverSpec {
            coupling: 1e-2,
            adc: Some(adc),
        },
        None,
    );
    let top = 1e-3 - 0.5 * adc.step();
    let e = echo(&m, &tx, &rx, 0);
    assert!(
        e.iter()
            .all(|z| z.re.abs() <= top * (1.0 + 1e-7) && z.im.abs() <= top * (1.0 + 1e-7))
    );
    assert!(e.iter().any(|z| (z.re.abs() - top).abs() < 1e-9));
}
