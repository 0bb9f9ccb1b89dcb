//! Pins the receiver (`radar_model::receiver`): the Tx–Rx leakage is `a_c exp(−j 2π f τ_c)`
//! over the straight path between the phase centres and moves with the head; an N-bit ADC's
//! error on a busy signal has the variance Δ²/12 of uniform quantisation, and a full-scale
//! tone comes out at SQNR = 6.02 N + 1.76 dB (Widrow & Kollár, *Quantization Noise*, 2008,
//! ch. 4); the converter clips at full scale; the oscillator's white-FM phase noise reaches a
//! target's echo as a phase error of variance 2π² h τ over its delay τ, independent across
//! samples, nested across delays, and needs a generator of its own.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::UnitQuaternion;
use radar_model::{
    Adc, Antenna, Complex64, EchoModel, HornPattern, NoiseSpec, PhaseNoise, RadarScene,
    ReceiverSpec, SPEED_OF_LIGHT_MPS, Scatterer, Vec3, Waveform,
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
            phase_noise: None,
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
            phase_noise: None,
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
            let m = model(
                4096,
                ReceiverSpec {
                    coupling: a_c,
                    adc,
                    phase_noise: None,
                },
                None,
            );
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
            phase_noise: None,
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

/// Sample variance and mean of `xs`.
fn moments(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n, mean)
}

#[test]
fn phase_noise_reaches_a_target_as_its_delay_times_two_pi_squared_h() {
    // L(100 kHz) = −40 dBc/Hz: h = 2 f₀² 10^{L/10} = 2e6 rad²·Hz, so a target at 0.5 m
    // and one at 2 m (τ = 2R/c) see phase errors of variance 2π² h τ = 0.13 and 0.53 rad²
    // (radar_model::receiver). The error is the echo's phase against the noiseless one's,
    // sample by sample, over 4 096 samples × 10 pulses (each its own phase generator): the
    // variance estimate's relative standard error is √(2/40 960) = 0.7 %, the band 4 %.
    let pn = PhaseNoise::new(-40.0, 1e5).unwrap();
    assert!((pn.h_rad2_hz() - 2e6).abs() < 1e-6);
    for range in [0.5, 2.0] {
        let mut m = model(4096, ReceiverSpec::default(), None);
        m.scene.objects = vec![Scatterer::Point {
            name: "target".into(),
            p_W: Vec3::new(range, 0.0, 0.0),
            rcs_m2: 1.0,
        }];
        let at = antenna(Vec3::zeros());
        let clean = echo(&m, &at, &at, 0);
        m.receiver.phase_noise = Some(pn);
        // The plain echo refuses a model with phase noise (it would have no generator).
        assert!(matches!(
            m.echo(&at, &at, &mut ChaCha20Rng::seed_from_u64(0)),
            Err(radar_model::RadarError::NeedsGenerator { .. })
        ));
        let mut errors = Vec::new();
        for pulse in 0..10 {
            let z = m
                .echo_with_phase_noise(
                    &at,
                    &at,
                    &mut ChaCha20Rng::seed_from_u64(0),
                    &mut ChaCha20Rng::seed_from_u64(100 + pulse),
                )
                .unwrap();
            for (a, b) in z.iter().zip(&clean) {
                let a = Complex64::new(f64::from(a.re), f64::from(a.im));
                errors.push((a / b).arg());
            }
        }
        let (var, mean) = moments(&errors);
        let want = pn.variance_rad2(2.0 * range / SPEED_OF_LIGHT_MPS);
        assert!(
            (var / want - 1.0).abs() < 0.04,
            "{range} m: {var} vs {want} rad²"
        );
        assert!(
            mean.abs() < 5.0 * (want / errors.len() as f64).sqrt(),
            "{mean}"
        );
        // Independent across samples: the lag-1 correlation within 5 standard errors of 0.
        let lag: f64 = errors
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (errors.len() as f64 * var);
        assert!(
            lag.abs() < 5.0 / (errors.len() as f64).sqrt(),
            "lag-1 {lag}"
        );
    }
}

#[test]
fn the_chain_nests_the_delays_and_the_settings_are_checked() {
    // ε(τ₂) − ε(τ₁) is the oscillator's phase change over (τ₁, τ₂]: independent of ε(τ₁),
    // variance 2π² h (τ₂ − τ₁); so Cov(ε₁, ε₂) = Var ε₁ (a Wiener process's increments).
    let pn = PhaseNoise::new(-60.0, 1e6).unwrap();
    let (t1, t2) = (3e-9, 8e-9);
    let mut rng = ChaCha20Rng::seed_from_u64(4);
    let mut chain = pn.chain(50_000);
    let e1 = chain.advance(t1, &mut rng).to_vec();
    let e2 = chain.advance(t2, &mut rng).to_vec();
    // Going back leaves the errors as they were.
    assert_eq!(chain.advance(t1, &mut rng), &e2[..]);
    let d: Vec<f64> = e2.iter().zip(&e1).map(|(b, a)| b - a).collect();
    let (v1, _) = moments(&e1);
    let (vd, _) = moments(&d);
    let cov = e1.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>() / e1.len() as f64;
    // 50 000 draws: relative standard error of a variance √(2/n) = 0.63 %, band 4 %.
    assert!((v1 / pn.variance_rad2(t1) - 1.0).abs() < 0.04, "{v1}");
    assert!((vd / pn.variance_rad2(t2 - t1) - 1.0).abs() < 0.04, "{vd}");
    assert!(
        cov.abs() < 5.0 * (v1 * vd / e1.len() as f64).sqrt(),
        "increments correlated: {cov}"
    );
    for (l, f) in [
        (0.0, 1e5),
        (f64::NAN, 1e5),
        (-80.0, 0.0),
        (-80.0, f64::INFINITY),
    ] {
        assert!(PhaseNoise::new(l, f).is_err(), "{l} dBc/Hz at {f} Hz");
    }
}

#[test]
fn through_the_echo_a_farther_target_carries_the_nearer_ones_phase_error_and_more() {
    // Two targets at 0.6 m and 1.5 m: the echo walks the chain out along the delays, so
    // the farther target's error is the nearer one's plus an independent increment of
    // variance 2π² h (τ₂ − τ₁) (radar_model::receiver). With the same phase generator, the
    // nearer target alone draws the same first step, so the two-target echo minus the
    // one-target echo is the farther target's term alone.
    let pn = PhaseNoise::new(-40.0, 1e5).unwrap();
    let at = antenna(Vec3::zeros());
    let point = |r: f64| Scatterer::Point {
        name: format!("at {r} m"),
        p_W: Vec3::new(r, 0.0, 0.0),
        rcs_m2: 1.0,
    };
    let with = |objects: Vec<Scatterer>, phase: bool| {
        let mut m = model(4096, ReceiverSpec::default(), None);
        m.scene.objects = objects;
        if phase {
            m.receiver.phase_noise = Some(pn);
        }
        m
    };
    let (near, far) = (
        with(vec![point(0.6)], true),
        with(vec![point(0.6), point(1.5)], true),
    );
    let clean = [
        echo(&with(vec![point(0.6)], false), &at, &at, 0),
        echo(&with(vec![point(1.5)], false), &at, &at, 0),
    ];
    let (mut e1, mut e2) = (Vec::new(), Vec::new());
    for pulse in 0..10 {
        let run = |m: &EchoModel| -> Vec<Complex64> {
            m.echo_with_phase_noise(
                &at,
                &at,
                &mut ChaCha20Rng::seed_from_u64(0),
                &mut ChaCha20Rng::seed_from_u64(500 + pulse),
            )
            .unwrap()
            .iter()
            .map(|z| Complex64::new(f64::from(z.re), f64::from(z.im)))
            .collect()
        };
        let (a, b) = (run(&near), run(&far));
        for n in 0..a.len() {
            e1.push((a[n] / clean[0][n]).arg());
            e2.push(((b[n] - a[n]) / clean[1][n]).arg());
        }
    }
    let d: Vec<f64> = e2.iter().zip(&e1).map(|(b, a)| b - a).collect();
    let (v1, _) = moments(&e1);
    let (vd, _) = moments(&d);
    let (t1, t2) = (1.2 / SPEED_OF_LIGHT_MPS, 3.0 / SPEED_OF_LIGHT_MPS);
    // 40 960 samples: a variance's relative standard error 0.7 %, band 4 %.
    assert!((v1 / pn.variance_rad2(t1) - 1.0).abs() < 0.04, "{v1}");
    assert!((vd / pn.variance_rad2(t2 - t1) - 1.0).abs() < 0.04, "{vd}");
    let cov = e1.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>() / e1.len() as f64;
    assert!(
        cov.abs() < 5.0 * (v1 * vd / e1.len() as f64).sqrt(),
        "the increment is correlated with the nearer error: {cov}"
    );
}
