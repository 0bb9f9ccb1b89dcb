//! Pins the image-quality metrics against theory: 3 dB width, PSLR and ISLR of the ideal
//! responses of rectangular, Hann and Taylor spectra built synthetically, and of a point
//! target imaged through the real chain (echo model → range compression → backprojection)
//! with each window.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use radar_model::metrics::{self, CutInterpolation, MetricObject, Metrics, MetricsConfig};
use radar_model::{
    Antenna, BackprojectionPulse, Complex32, Complex64, EchoModel, Grid, GridAxis, HornPattern,
    Image, RadarScene, RangeCompressor, Reference, Scatterer, Vec3, Waveform, Window, WorldAxis,
    backproject,
};
use rand_core::SeedableRng;
use std::f64::consts::{PI, SQRT_2};

const C: f64 = 299_792_458.0;

fn sinc(u: f64) -> f64 {
    if u == 0.0 {
        1.0
    } else {
        (PI * u).sin() / (PI * u)
    }
}

/// Composite Simpson rule on [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// Bisection for the half-power point of a response falling from `r(0)` on [0, hi].
fn half_power_point(r: impl Fn(f64) -> f64, hi: f64) -> f64 {
    let peak = r(0.0);
    let (mut lo, mut hi) = (0.0, hi);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if r(mid) > peak / SQRT_2 {
            lo = mid
        } else {
            hi = mid
        }
    }
    lo
}

/// Largest value of `r` on [a, b] (dense search then golden section).
fn max_on(r: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let n = 2000;
    let (mut best_t, mut best) = (a, r(a));
    for i in 0..=n {
        let t = a + (b - a) * i as f64 / n as f64;
        if r(t) > best {
            best = r(t);
            best_t = t;
        }
    }
    let h = (b - a) / n as f64;
    let (mut lo, mut hi) = (best_t - h, best_t + h);
    for _ in 0..100 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if r(m1) < r(m2) { lo = m1 } else { hi = m2 }
    }
    best.max(r(0.5 * (lo + hi)))
}

/// One axis of a synthetic separable image: the response of `weights` (M tones across
/// the band) sampled `spc` samples per resolution cell, on `M · spc` samples (one full
/// period of the discrete spectrum, so the cut holds all of the sidelobe energy), centred
/// at the fractional sample `centre`, on a carrier of `carrier` rad/sample.
fn axis_response(weights: &[f64], spc: usize, centre: f64, carrier: f64) -> Vec<Complex64> {
    let m = weights.len();
    let n = m * spc;
    (0..n)
        .map(|i| {
            let x = i as f64 - centre;
            let z: Complex64 = weights
                .iter()
                .enumerate()
                .map(|(k, w)| {
                    let f = (k as f64 - 0.5 * (m - 1) as f64) / n as f64;
                    Complex64::from_polar(*w, 2.0 * PI * f * x)
                })
                .sum();
            z * Complex64::from_polar(1.0, carrier * x)
        })
        .collect()
}

/// A 2-D image with `y` (slow) and `x` (fast) responses, 1 mm voxels, and its object.
fn separable(
    y: &[Complex64],
    x: &[Complex64],
    cy: f64,
    cx: f64,
) -> (Image, Vec<Complex32>, MetricObject) {
    let d = 1e-3;
    let grid = Grid::new(
        vec![
            GridAxis {
                world: WorldAxis::Y,
                origin_m: -0.02,
                spacing_m: d,
                len: y.len(),
            },
            GridAxis {
                world: WorldAxis::X,
                origin_m: 0.3,
                spacing_m: d,
                len: x.len(),
            },
        ],
        vec![(WorldAxis::Z, 0.1)],
    )
    .unwrap();
    let z: Vec<Complex32> = y
        .iter()
        .flat_map(|a| x.iter().map(move |b| a * b))
        .map(|v| Complex32::new(v.re as f32, v.im as f32))
        .collect();
    let image = Image {
        grid,
        values: z.iter().map(|v| v.norm()).collect(),
    };
    let obj = MetricObject {
        name: "p".into(),
        reference: Reference::Point(Vec3::new(0.3 + cx * d, -0.02 + cy * d, 0.1)),
    };
    (image, z, obj)
}

fn hann_continuous(m: usize) -> Vec<f64> {
    // The continuous Hann window sampled at cell midpoints, so that its discrete response
    // tends to the continuous one (Harris 1978).
    (0..m)
        .map(|k| (PI * (k as f64 + 0.5) / m as f64).sin().powi(2))
        .collect()
}

/// Theory of the unweighted sinc: half-power width 0.8859 cells (sinc(u) = 1/√2), PSLR
/// -13.26 dB (first sidelobe, at u ≈ 1.43), and ISLR over an unbounded cut with the main
/// lobe between the nulls ±1: ∫_{-1}^{1} sinc² = 2 Si(2π)/π of a total of 1, so
/// ISLR = 10 log10(π / (2 Si(2π)) - 1) = -9.68 dB (Cumming & Wong 2005, §2.5).
fn sinc_theory() -> (f64, f64, f64) {
    let width = 2.0 * half_power_point(sinc, 0.9);
    let pslr = 20.0 * max_on(|u| sinc(u).abs(), 1.0, 2.0).log10();
    let si_2pi = simpson(|t| sinc(t / PI), 0.0, 2.0 * PI, 20_000);
    let islr = 10.0 * (PI / (2.0 * si_2pi) - 1.0).log10();
    (width, pslr, islr)
}

/// Theory of the continuous Hann window on [0, 1]: W(ν) = ½ sinc ν + ¼ sinc(ν−1) +
/// ¼ sinc(ν+1); total energy ∫ w² = 3/8 (Parseval), main lobe between the nulls ±2.
/// Width 1.44 cells and PSLR -31.5 dB (Harris 1978, table 1, which rounds it to -32).
fn hann_theory() -> (f64, f64, f64) {
    let w = |v: f64| 0.5 * sinc(v) + 0.25 * sinc(v - 1.0) + 0.25 * sinc(v + 1.0);
    let width = 2.0 * half_power_point(w, 1.4);
    let pslr = 20.0 * (max_on(|v| w(v).abs(), 2.0, 3.0) / w(0.0)).log10();
    let main = simpson(|v| w(v).powi(2), -2.0, 2.0, 20_000);
    let islr = 10.0 * ((3.0 / 8.0 - main) / main).log10();
    (width, pslr, islr)
}

fn cut(m: &Metrics, axis: &str) -> metrics::CutMetrics {
    m.objects[0].cuts[axis].clone()
}

#[test]
fn ideal_sinc_and_hann_match_theory() {
    // x: rectangular spectrum, 256 tones, 4 samples per cell (cell 4 mm), on a carrier of
    // 1.1 rad/sample; y: Hann, 32 tones, 3 samples per cell (3 mm). The peak sits between
    // samples on both axes.
    let (cx, cy) = (511.37, 47.71);
    let x = axis_response(&vec![1.0; 256], 4, cx, 1.1);
    let y = axis_response(&hann_continuous(32), 3, cy, -0.4);
    let (image, z, obj) = separable(&y, &x, cy, cx);
    let m = metrics::evaluate_complex(&image, &z, &[obj], &MetricsConfig::default()).unwrap();
    assert_eq!(m.interpolation, CutInterpolation::KaiserSinc);
    let o = &m.objects[0];
    assert!(
        o.position_error_m.unwrap() < 1e-6,
        "{:?}",
        o.position_error_m
    );

    let (w_t, pslr_t, islr_t) = sinc_theory();
    assert!(
        (w_t - 0.886).abs() < 1e-3 && (pslr_t + 13.26).abs() < 0.01,
        "{w_t} {pslr_t}"
    );
    assert!((islr_t + 9.68).abs() < 0.01, "{islr_t}");
    let c = cut(&m, "x");
    let cell = 4e-3;
    let w = c.width_3db_m.unwrap() / cell;
    println!(
        "sinc: width {w:.4} cells ({w_t:.4}), PSLR {:?} ({pslr_t:.3}), ISLR {:?} ({islr_t:.3})",
        c.pslr_db, c.islr_db
    );
    assert!(
        (w / w_t - 1.0).abs() < 0.01,
        "sinc width {w} cells vs {w_t}"
    );
    assert!(
        (c.pslr_db.unwrap() - pslr_t).abs() < 0.1,
        "sinc PSLR {:?}",
        c.pslr_db
    );
    assert!(
        (c.islr_db.unwrap() - islr_t).abs() < 0.1,
        "sinc ISLR {:?}",
        c.islr_db
    );
    assert!(c.mainlobe_from_nulls);
    for e in c.mainlobe_m.unwrap() {
        assert!((e / cell - 1.0).abs() < 0.01, "sinc null at {e} m");
    }
    assert_eq!(o.widths_3db_m["x"], c.width_3db_m);

    let (w_t, pslr_t, islr_t) = hann_theory();
    assert!(
        (w_t - 1.44).abs() < 2e-3 && (pslr_t + 31.47).abs() < 0.01,
        "{w_t} {pslr_t}"
    );
    let c = cut(&m, "y");
    let cell = 3e-3;
    let w = c.width_3db_m.unwrap() / cell;
    println!(
        "Hann: width {w:.4} cells ({w_t:.4}), PSLR {:?} ({pslr_t:.3}), ISLR {:?} ({islr_t:.3})",
        c.pslr_db, c.islr_db
    );
    assert!(
        (w / w_t - 1.0).abs() < 0.01,
        "Hann width {w} cells vs {w_t}"
    );
    assert!(
        (c.pslr_db.unwrap() - pslr_t).abs() < 0.1,
        "Hann PSLR {:?}",
        c.pslr_db
    );
    assert!(
        (c.islr_db.unwrap() - islr_t).abs() < 0.1,
        "Hann ISLR {:?} vs {islr_t}",
        c.islr_db
    );
    assert!(c.mainlobe_from_nulls);
    for e in c.mainlobe_m.unwrap() {
        assert!((e / cell / 2.0 - 1.0).abs() < 0.01, "Hann null at {e} m");
    }
}

#[test]
fn taylor_window_reaches_its_design_sidelobe_level() {
    // The project's Taylor window (n̄ = 4, -35 dB design; Carrara, Goodman & Majewski,
    // app. D). Theory: its discrete-time Fourier transform evaluated densely here; with
    // n̄ = 4 below the 2A² + 1/2 ≈ 5 that guarantees the design, the highest sidelobe
    // comes out within a few tenths of a dB of -35.
    let mtones = 64;
    let w = Window::Taylor.weights(mtones);
    let dtft = |u: f64| -> f64 {
        w.iter()
            .enumerate()
            .map(|(k, wk)| Complex64::from_polar(*wk, 2.0 * PI * (k as f64 - 31.5) * u / 64.0))
            .sum::<Complex64>()
            .norm()
    };
    let peak = dtft(0.0);
    let w_t = 2.0 * half_power_point(dtft, 1.5);
    // First null: the first minimum beyond the half-power point.
    let mut u = w_t / 2.0;
    while dtft(u + 1e-3) <= dtft(u) {
        u += 1e-3;
    }
    let pslr_t = 20.0 * (max_on(dtft, u, 12.0) / peak).log10();
    assert!((pslr_t + 35.0).abs() < 0.5, "Taylor theory PSLR {pslr_t}");

    let x = axis_response(&w, 4, 129.6, 0.3);
    let y = axis_response(&[1.0; 8], 4, 15.2, 0.0);
    let (image, z, obj) = separable(&y, &x, 15.2, 129.6);
    let m = metrics::evaluate_complex(&image, &z, &[obj], &MetricsConfig::default()).unwrap();
    let c = cut(&m, "x");
    let cell = 4e-3;
    let wm = c.width_3db_m.unwrap() / cell;
    println!(
        "Taylor: width {wm:.4} cells ({w_t:.4}), PSLR {:?} ({pslr_t:.3})",
        c.pslr_db
    );
    assert!((wm / w_t - 1.0).abs() < 0.01, "Taylor width {wm} vs {w_t}");
    assert!(
        (c.pslr_db.unwrap() - pslr_t).abs() < 0.1,
        "Taylor PSLR {:?} vs {pslr_t}",
        c.pslr_db
    );
    assert!(c.mainlobe_from_nulls);
}

#[test]
fn magnitude_only_fallback_on_a_well_sampled_sinc() {
    // Without the complex image the cut is a Keys cubic of |I|. At 8 samples per cell the
    // sinc's width and first sidelobe still come out right (|I| has cusps only at the
    // nulls, which the PSLR does not read).
    let x = axis_response(&vec![1.0; 64], 8, 255.3, 0.0);
    let y = axis_response(&[1.0; 8], 4, 15.6, 0.0);
    let (image, _, obj) = separable(&y, &x, 15.6, 255.3);
    let m = metrics::evaluate(&image, &[obj], &MetricsConfig::default());
    assert_eq!(m.interpolation, CutInterpolation::KeysCubic);
    let (w_t, pslr_t, _) = sinc_theory();
    let c = cut(&m, "x");
    let w = c.width_3db_m.unwrap() / 8e-3;
    println!(
        "sinc, magnitude only: width {w:.4} cells, PSLR {:?}",
        c.pslr_db
    );
    assert!((w / w_t - 1.0).abs() < 0.01, "width {w}");
    assert!(
        (c.pslr_db.unwrap() - pslr_t).abs() < 0.2,
        "PSLR {:?}",
        c.pslr_db
    );
}

/// Echoes of one point target at R = 0.5 m from a planar aperture (x = 0, ±0.1 m in y and
/// z, spacing λ_min/4, monostatic, 20° horns looking along +x).
struct Chain {
    waveform: Waveform,
    positions: Vec<Vec3>,
    echoes: Vec<Vec<Complex32>>,
    target: Vec3,
}

fn chain() -> Chain {
    let waveform = Waveform::new(8e9, 4e9, 64).unwrap();
    let horn = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
    let target = Vec3::new(0.5, 0.0013, -0.0008);
    let model = EchoModel {
        waveform,
        tx_pattern: horn,
        rx_pattern: horn,
        scene: RadarScene {
            objects: vec![Scatterer::Point {
                name: "p".into(),
                p_W: target,
                rcs_m2: 0.01,
            }],
            ..Default::default()
        },
        noise: None,
        receiver: Default::default(),
    };
    let step = C / 10e9 / 4.0;
    let n = (0.2 / step).floor() as usize + 1;
    let mut positions = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let h = 0.5 * (n - 1) as f64 * step;
            positions.push(Vec3::new(0.0, i as f64 * step - h, j as f64 * step - h));
        }
    }
    let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(1);
    let echoes = positions
        .iter()
        .map(|p| {
            let a = Antenna {
                p_WA: *p,
                R_WA: nalgebra::UnitQuaternion::identity(),
                e_A: Vec3::z(),
            };
            model.echo(&a, &a, &mut rng).unwrap()
        })
        .collect();
    Chain {
        waveform,
        positions,
        echoes,
        target,
    }
}

#[test]
fn point_target_through_the_chain_matches_window_theory() {
    let ch = chain();
    let wf = ch.waveform;
    let grid = Grid::new(
        vec![
            GridAxis::centered(WorldAxis::X, 0.5, 0.12, 0.002),
            GridAxis::centered(WorldAxis::Y, 0.0, 0.01, 0.002),
            GridAxis::centered(WorldAxis::Z, 0.0, 0.01, 0.002),
        ],
        vec![],
    )
    .unwrap();
    let pulses: Vec<BackprojectionPulse<'_>> = ch
        .positions
        .iter()
        .zip(&ch.echoes)
        .map(|(p, e)| BackprojectionPulse {
            p_WTx: *p,
            p_WRx: *p,
            echo: e,
        })
        .collect();
    let obj = MetricObject {
        name: "p".into(),
        reference: Reference::Point(ch.target),
    };
    let freqs = wf.frequencies_hz();
    let fc = wf.center_frequency_hz();
    let cell = C / (2.0 * wf.bandwidth_hz);
    for (window, k_w, pslr_book) in [
        (Window::None, 0.886, -13.26),
        (Window::Hann, 1.44, -31.47),
        (Window::Taylor, f64::NAN, -35.0),
    ] {
        let rc = RangeCompressor::new(wf, window, 64);
        let z = backproject(&rc, &pulses, &grid, &|_| {}).unwrap();
        let image = Image {
            grid: grid.clone(),
            values: z.iter().map(|v| v.norm()).collect(),
        };
        let m = metrics::evaluate_complex(
            &image,
            &z,
            std::slice::from_ref(&obj),
            &MetricsConfig::default(),
        )
        .unwrap();
        let o = &m.objects[0];
        let c = cut(&m, "x");
        // Theory of the range cut at broadside (backprojection docs): the transform of the
        // window times the echo's 1/f amplitude over the band, |Σ w_n (f_c/f_n)
        // exp(j 4π f_n u / c)|, evaluated directly.
        let w = window.weights(wf.samples);
        let theory = |u: f64| -> f64 {
            freqs
                .iter()
                .zip(&w)
                .map(|(f, wn)| Complex64::from_polar(wn * fc / f, 4.0 * PI * f * u / C))
                .sum::<Complex64>()
                .norm()
        };
        let w_t = 2.0 * half_power_point(theory, 1.5 * cell);
        let mut u = w_t / 2.0;
        while theory(u + 1e-5) <= theory(u) {
            u += 1e-5;
        }
        let pslr_t = 20.0 * (max_on(theory, u, 0.11) / theory(0.0)).log10();
        // Coherent gain: the ideal coherent sum at the target is Σ_k Σ_n w_n |s_kn| / Σ w
        // (every contribution phase-aligned), an upper bound of |I| by the triangle
        // inequality; the chain's refined peak reaches it within 0.5 % (64x profiles lose
        // ~0.1 % to linear interpolation; at 8x it is ~1.5 %).
        let wsum: f64 = w.iter().sum();
        let ideal: f64 = ch
            .echoes
            .iter()
            .map(|e| {
                e.iter()
                    .zip(&w)
                    .map(|(s, wn)| wn * f64::from(s.norm()))
                    .sum::<f64>()
                    / wsum
            })
            .sum();
        let wm = c.width_3db_m.unwrap();
        let pm = c.pslr_db.unwrap();
        println!(
            "{window:?}: width {:.4} cells (theory {:.4}), PSLR {pm:.2} dB (theory {pslr_t:.2}), \
             ISLR {:.2} dB, range error {:.2e} m, gain {:.4}",
            wm / cell,
            w_t / cell,
            c.islr_db.unwrap(),
            o.peak_m.unwrap()[0] - ch.target.x,
            o.peak_value.unwrap() / ideal,
        );
        // The range peak lands on the target (a 64x profile keeps backprojection's linear
        // interpolation from biasing it: at 8x the direct image itself peaks 0.5-0.7 mm
        // long).
        // (Cross-range the response is 5 cm wide on 2 mm voxels, flat to 1e-4 over a
        // millimetre, so its peak position is not pinned here.)
        let dx = o.peak_m.unwrap()[0] - ch.target.x;
        assert!(dx.abs() < 2e-5, "{window:?}: range peak {dx} m off");
        // The chain is not exactly the broadside theory: each pulse sees the target at its
        // own angle θ (up to 11° here), which stretches its range response by 1/cos θ
        // (≤ 1.9 %, less on the beam-weighted average): width within 2 %, PSLR within
        // 0.5 dB.
        assert!(
            (wm / w_t - 1.0).abs() < 0.02,
            "{window:?}: width {wm} vs {w_t}"
        );
        assert!(
            (pm - pslr_t).abs() < 0.5,
            "{window:?}: PSLR {pm} vs {pslr_t}"
        );
        // And the textbook values (Harris 1978, table 1; the Taylor design level): the
        // sampled window over N = 64 samples spans N Δf = B N/(N-1), the 1/f amplitude
        // tilts it, so allow 5 % and 1.5 dB.
        if k_w.is_finite() {
            assert!(
                ((wm / cell) / k_w - 1.0).abs() < 0.05,
                "{window:?}: {} cells",
                wm / cell
            );
        }
        assert!(
            (pm - pslr_book).abs() < 1.5,
            "{window:?}: PSLR {pm} vs book {pslr_book}"
        );
        let g = o.peak_value.unwrap() / ideal;
        assert!(g > 0.995 && g < 1.0 + 1e-4, "{window:?}: coherent gain {g}");
    }
}
