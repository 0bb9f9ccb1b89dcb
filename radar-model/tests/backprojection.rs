//! Pins the fast backprojection imager against double-precision truth: the exact f64
//! matched filter (signal-to-error ratio ≥ 60 dB), an f64 evaluation of the same
//! interpolated matched filter (≥ 80 dB, so the f32 kernel adds no error of its own),
//! bit-identical images for 1 and 2 threads, the polynomial sin/cos to 1e-6 rad, and
//! imaging through a dielectric slab against exact Snell rays, and the running image (pulses
//! added in batches) bit-identical to the image of all pulses at once.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use radar_model::{
    BackprojectionPulse, Complex32, Complex64, Grid, GridAxis, RadarError, RangeCompressor,
    RunningBackprojection, SPEED_OF_LIGHT_MPS, Slab, Vec3, Waveform, Window, WorldAxis,
    backproject, backproject_reference, backproject_reference_voxels,
    backproject_reference_voxels_through, backproject_through, backproject_voxels, poly_sin_cos,
};
use std::f64::consts::TAU;

/// Point scatterers (position m, amplitude) in front of the aperture at x = 0.
fn targets() -> Vec<(Vec3, f64)> {
    vec![
        (Vec3::new(0.50, 0.010, -0.004), 1.0),
        (Vec3::new(0.52, -0.030, 0.020), 0.6),
        (Vec3::new(0.47, 0.025, 0.030), 0.3),
    ]
}

/// A 9 × 9 planar aperture at x = 0 over ±0.15 m, Tx and Rx 8 cm apart in y, and the
/// deskewed echoes of `targets()` as sums of tones `a exp(-j 2π f_n τ)` (waveform module
/// docs).
fn acquisition(wf: &Waveform) -> Vec<(Vec3, Vec3, Vec<Complex32>)> {
    let mut out = Vec::new();
    for iz in 0..9 {
        for iy in 0..9 {
            let p = Vec3::new(0.0, -0.15 + 0.0375 * iy as f64, -0.15 + 0.0375 * iz as f64);
            let tx = p - Vec3::new(0.0, 0.04, 0.0);
            let rx = p + Vec3::new(0.0, 0.04, 0.0);
            let echo = (0..wf.samples)
                .map(|n| {
                    let f = wf.frequency_hz(n);
                    let z: Complex64 = targets()
                        .iter()
                        .map(|(q, a)| {
                            let tau = ((q - tx).norm() + (rx - q).norm()) / SPEED_OF_LIGHT_MPS;
                            Complex64::from_polar(*a, -TAU * f * tau)
                        })
                        .sum();
                    Complex32::new(z.re as f32, z.im as f32)
                })
                .collect();
            out.push((tx, rx, echo));
        }
    }
    out
}

fn pulses(acq: &[(Vec3, Vec3, Vec<Complex32>)]) -> Vec<BackprojectionPulse<'_>> {
    acq.iter()
        .map(|(tx, rx, e)| BackprojectionPulse {
            p_WTx: *tx,
            p_WRx: *rx,
            echo: e,
        })
        .collect()
}

fn waveform() -> Waveform {
    Waveform::new(8e9, 4e9, 64).unwrap()
}

/// A 3-D box (z, y, x) of `n` voxels per side at `step` m around the first target.
fn box_grid(n: usize, step: f64) -> Grid {
    let c = targets()[0].0;
    let half = 0.5 * step * (n - 1) as f64;
    let ax = |w, c: f64| GridAxis {
        world: w,
        origin_m: c - half,
        spacing_m: step,
        len: n,
    };
    Grid::new(
        vec![
            ax(WorldAxis::Z, c.z),
            ax(WorldAxis::Y, c.y),
            ax(WorldAxis::X, c.x),
        ],
        vec![],
    )
    .unwrap()
}

/// A 2-D slice (z, y) at the first target's range, `n` × `n` pixels at `step` m.
fn slice_grid(n: usize, step: f64) -> Grid {
    let c = targets()[0].0;
    let half = 0.5 * step * (n - 1) as f64;
    Grid::new(
        vec![
            GridAxis {
                world: WorldAxis::Z,
                origin_m: c.z - half,
                spacing_m: step,
                len: n,
            },
            GridAxis {
                world: WorldAxis::Y,
                origin_m: c.y - half,
                spacing_m: step,
                len: n,
            },
        ],
        vec![(WorldAxis::X, c.x)],
    )
    .unwrap()
}

/// Signal-to-error ratio 10 log10(Σ|ref|² / Σ|fast - ref|²) (dB).
fn ser_db(fast: &[Complex32], truth: &[Complex64]) -> f64 {
    assert_eq!(fast.len(), truth.len());
    let (mut s, mut e) = (0.0, 0.0);
    for (a, b) in fast.iter().zip(truth) {
        let a = Complex64::new(f64::from(a.re), f64::from(a.im));
        s += b.norm_sqr();
        e += (a - b).norm_sqr();
    }
    10.0 * (s / e).log10()
}

/// The fast imager's own semantics in f64: Σ_k exp(+j 2π f_c τ) · q_k(τ), with q_k the
/// profile demodulated to the centre frequency, q(τ_i) = exp(-j 2π (f_c - f_0) τ_i) p(τ_i),
/// read by linear interpolation of the upsampled grid (backprojection module docs).
fn interpolated_reference(
    rc: &RangeCompressor,
    ps: &[BackprojectionPulse<'_>],
    voxels: &[Vec3],
) -> Vec<Complex64> {
    let (f0, fc) = (
        rc.waveform().start_frequency_hz,
        rc.waveform().center_frequency_hz(),
    );
    let profiles: Vec<_> = ps.iter().map(|p| rc.compress(p.echo, 10e-9)).collect();
    voxels
        .iter()
        .map(|v| {
            ps.iter()
                .zip(&profiles)
                .map(|(p, prof)| {
                    let tau = ((v - p.p_WTx).norm() + (p.p_WRx - v).norm()) / SPEED_OF_LIGHT_MPS;
                    let x = tau / prof.delay_step_s;
                    let i = x.floor() as usize;
                    let t = x - i as f64;
                    let q = |i: usize| {
                        let c = prof.values[i];
                        Complex64::new(f64::from(c.re), f64::from(c.im))
                            * Complex64::from_polar(
                                1.0,
                                -TAU * (fc - f0) * i as f64 * prof.delay_step_s,
                            )
                    };
                    let s = q(i) * (1.0 - t) + q(i + 1) * t;
                    Complex64::from_polar(1.0, TAU * fc * tau) * s
                })
                .sum()
        })
        .collect()
}

fn positions(g: &Grid) -> Vec<Vec3> {
    (0..g.len()).map(|k| g.position(k)).collect()
}

/// Theory (backprojection module docs): with 64x upsampling, linear interpolation of the
/// demodulated profile costs about 91 dB of signal-to-error against the exact matched
/// filter; the contract is 60 dB.
#[test]
fn fast_imager_matches_the_exact_matched_filter_to_60_db() {
    let wf = waveform();
    let acq = acquisition(&wf);
    let ps = pulses(&acq);
    let rc = RangeCompressor::new(wf, Window::Hann, 64);
    // Fine grids keep each tile inside one in-register table window, coarse ones do not:
    // both code paths are compared with the truth.
    for (name, grid) in [
        ("3-D box, 1 mm", box_grid(12, 0.001)),
        ("3-D box, 5 mm", box_grid(12, 0.005)),
        ("2-D slice, 1 mm", slice_grid(25, 0.001)),
        ("2-D slice, 4 mm", slice_grid(25, 0.004)),
    ] {
        let fast = backproject(&rc, &ps, &grid, &|_| {}).unwrap();
        let truth = backproject_reference(&rc, &ps, &grid).unwrap();
        let ser = ser_db(&fast, &truth);
        assert!(ser >= 60.0, "{name}: SER {ser:.1} dB");
    }
}

/// The signal-to-error ratio of linear interpolation after demodulating to the centre
/// frequency (backprojection module docs): 10 log10(120 Σ w² / Σ w² (2π (f_n − f_c) Δτ)⁴).
fn interpolation_ser_db(rc: &RangeCompressor, f_ref: f64) -> f64 {
    let wf = rc.waveform();
    let dt = rc.delay_step_s();
    let (mut s, mut e) = (0.0, 0.0);
    for (n, w) in rc.weights().iter().enumerate() {
        let th = TAU * (wf.frequency_hz(n) - f_ref) * dt;
        s += w * w;
        e += w * w * th.powi(4);
    }
    10.0 * (120.0 * s / e).log10()
}

/// At the default 8x upsampling, against the exact matched filter: the interpolation of the
/// demodulated profile errs by the theory's 55 dB (36 dB had it been referred to the start
/// frequency, as the imager once did: the comparison shows the demodulation's worth). The
/// image's error spreads over the targets' delays as the formula's average does; bound:
/// within 2 dB of it (−2 dB: 37 % more error power; measured below).
#[test]
fn at_8x_the_interpolation_error_is_the_demodulated_theorys() {
    let wf = waveform();
    let acq = acquisition(&wf);
    let ps = pulses(&acq);
    let rc = RangeCompressor::new(wf, Window::Hann, 8);
    let theory = interpolation_ser_db(&rc, wf.center_frequency_hz());
    let undemodulated = interpolation_ser_db(&rc, wf.start_frequency_hz);
    assert!(theory - undemodulated > 15.0, "{theory} vs {undemodulated}");
    for (name, grid) in [
        ("3-D box, 2 mm", box_grid(12, 0.002)),
        ("2-D slice, 3 mm", slice_grid(33, 0.003)),
    ] {
        let fast = backproject(&rc, &ps, &grid, &|_| {}).unwrap();
        let truth = backproject_reference(&rc, &ps, &grid).unwrap();
        let ser = ser_db(&fast, &truth);
        eprintln!(
            "{name}: SER {ser:.1} dB, theory {theory:.1} dB (start-referenced {undemodulated:.1} dB)"
        );
        assert!(
            (ser - theory).abs() < 2.0,
            "{name}: SER {ser:.1} dB vs {theory:.1} dB"
        );
    }
}

/// At the default 8x upsampling the interpolation itself differs from the exact filter
/// by ~55 dB (module docs), so compare with the same interpolation done in f64: what
/// remains is the fast kernel's own error (f32 geometry and accumulation, the polynomial
/// sin/cos), expected near -100 dB.
#[test]
fn fast_imager_adds_no_error_to_the_interpolated_matched_filter() {
    let wf = waveform();
    let acq = acquisition(&wf);
    let ps = pulses(&acq);
    let rc = RangeCompressor::new(wf, Window::Hann, 8);
    for (name, grid) in [
        ("3-D box, 2 mm", box_grid(12, 0.002)),
        ("3-D box, 8 mm", box_grid(12, 0.008)),
        ("2-D slice, 3 mm", slice_grid(33, 0.003)),
    ] {
        let fast = backproject(&rc, &ps, &grid, &|_| {}).unwrap();
        let truth = interpolated_reference(&rc, &ps, &positions(&grid));
        let ser = ser_db(&fast, &truth);
        assert!(ser >= 80.0, "{name}: SER {ser:.1} dB");
    }
    // A voxel list in scattered order (tiles spread over the whole box): the gather path.
    let g = box_grid(12, 0.008);
    let mut voxels = positions(&g);
    let n = voxels.len();
    for k in 0..n {
        voxels.swap(k, (k * 7919) % n);
    }
    let fast = backproject_voxels(&rc, &ps, &voxels, &|_| {}).unwrap();
    let truth = interpolated_reference(&rc, &ps, &voxels);
    let ser = ser_db(&fast, &truth);
    assert!(ser >= 80.0, "scattered voxels: SER {ser:.1} dB");
    // And the list form of the exact reference is the grid form.
    let a = backproject_reference(&rc, &ps, &g).unwrap();
    let b = backproject_reference_voxels(&rc, &ps, &positions(&g)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn image_is_bit_identical_for_one_and_two_threads() {
    let wf = waveform();
    let acq = acquisition(&wf);
    let ps = pulses(&acq);
    let rc = RangeCompressor::new(wf, Window::Hann, 8);
    for grid in [box_grid(20, 0.003), slice_grid(40, 0.003)] {
        let run = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| backproject(&rc, &ps, &grid, &|_| {}).unwrap())
        };
        let bits = |v: Vec<Complex32>| -> Vec<(u32, u32)> {
            v.iter().map(|z| (z.re.to_bits(), z.im.to_bits())).collect()
        };
        let (one, two) = (bits(run(1)), bits(run(2)));
        assert_eq!(one, two);
        assert!(one.iter().any(|&(re, im)| re != 0 || im != 0));
        let through = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(|| backproject_through(&rc, &ps, &grid, &slab(), &|_| {}).unwrap())
        };
        assert_eq!(bits(through(1)), bits(through(2)));
    }
}

/// Absolute error of the polynomial sin/cos against f64 `sin_cos`, as a phase error
/// |arg(c + j s) - x| and a magnitude error |1 - |c + j s||, both ≤ 1e-6.
#[test]
fn polynomial_sin_cos_is_accurate_to_1e_6_rad_up_to_1e4_rad() {
    let mut worst: f64 = 0.0;
    let n = 2_000_000;
    for k in 0..=n {
        // Dense near 0, and every quadrant boundary crossed many times up to 1e4 rad.
        let x = -1e4 + 2e4 * k as f64 / n as f64 + 1e-3 * (k % 7) as f64;
        let (s, c) = poly_sin_cos(x);
        let (s, c) = (f64::from(s), f64::from(c));
        let (sx, cx) = x.sin_cos();
        let phase = (s * cx - c * sx).atan2(c * cx + s * sx).abs();
        let mag = (1.0 - s.hypot(c)).abs();
        worst = worst.max(phase).max(mag);
        assert!(
            phase <= 1e-6 && mag <= 1e-6,
            "x = {x}: phase {phase:e}, magnitude {mag:e}"
        );
    }
    // Exactly at multiples of π/4, where the reduced argument is largest.
    for q in -40..=40 {
        let x = q as f64 * std::f64::consts::FRAC_PI_4;
        let (s, c) = poly_sin_cos(x);
        assert!((f64::from(s) - x.sin()).abs() <= 1e-6 && (f64::from(c) - x.cos()).abs() <= 1e-6);
    }
    assert!(worst > 0.0);
    let (s, c) = poly_sin_cos(f64::NAN);
    assert!(s.is_nan() && c.is_nan());
}

#[test]
fn bad_input_is_an_error() {
    let wf = waveform();
    let acq = acquisition(&wf);
    let mut ps = pulses(&acq);
    let rc = RangeCompressor::new(wf, Window::Hann, 8);
    let short = vec![Complex32::new(0.0, 0.0); 3];
    ps[4].echo = &short;
    let e = backproject(&rc, &ps, &slice_grid(5, 0.01), &|_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            RadarError::EchoLength {
                pulse: 4,
                expected: 64,
                got: 3
            }
        ),
        "{e}"
    );
    let ps = pulses(&acq);
    let e = backproject_voxels(&rc, &ps, &[Vec3::new(0.5, f64::NAN, 0.0)], &|_| {}).unwrap_err();
    assert!(matches!(e, RadarError::OutOfRange { .. }), "{e}");
    assert!(
        backproject_voxels(&rc, &ps, &[], &|_| {})
            .unwrap()
            .is_empty()
    );
}

/// Backprojection is a sum over pulses and each voxel sums in pulse order: batches of any
/// size give the bit-identical image, with and without a slab, on 2-D and 3-D grids.
#[test]
fn running_image_in_batches_is_bit_identical_to_all_pulses_at_once() {
    let wf = waveform();
    let rc = RangeCompressor::new(wf, Window::Hann, 8);
    for through in [None, Some(slab())] {
        let acq = match &through {
            Some(s) => acquisition_through(&wf, s),
            None => acquisition(&wf),
        };
        let ps = pulses(&acq);
        for grid in [box_grid(9, 0.004), slice_grid(21, 0.003)] {
            let whole = match &through {
                Some(s) => backproject_through(&rc, &ps, &grid, s, &|_| {}).unwrap(),
                None => backproject(&rc, &ps, &grid, &|_| {}).unwrap(),
            };
            for batch in [1, 7, 40, ps.len()] {
                let mut run = RunningBackprojection::new(
                    RangeCompressor::new(wf, Window::Hann, 8),
                    &grid,
                    through,
                );
                assert_eq!(run.pulses(), 0);
                assert!(run.image().iter().all(|z| z.norm() == 0.0));
                for b in ps.chunks(batch) {
                    run.add(b).unwrap();
                }
                run.add(&[]).unwrap();
                assert_eq!(run.pulses(), ps.len());
                assert!(run.image() == whole, "batch {batch}, slab {through:?}");
            }
            // Half the pulses is a different (weaker) image: the comparison above can fail.
            let mut half = RunningBackprojection::new(
                RangeCompressor::new(wf, Window::Hann, 8),
                &grid,
                through,
            );
            half.add(&ps[..ps.len() / 2]).unwrap();
            assert!(half.image() != whole);
        }
    }
    // A bad batch leaves the image as it was.
    let acq = acquisition(&wf);
    let ps = pulses(&acq);
    let grid = slice_grid(11, 0.003);
    let mut run =
        RunningBackprojection::new(RangeCompressor::new(wf, Window::Hann, 8), &grid, None);
    run.add(&ps[..3]).unwrap();
    let before = run.image();
    let short = [Complex32::new(1.0, 0.0); 3];
    let bad = [BackprojectionPulse {
        p_WTx: ps[3].p_WTx,
        p_WRx: ps[3].p_WRx,
        echo: &short,
    }];
    assert!(matches!(run.add(&bad), Err(RadarError::EchoLength { .. })));
    assert_eq!(run.pulses(), 3);
    assert!(run.image() == before);
}

/// A 1 cm slab of ε_r = 4 (n = 2) with its front face at x = 0.40 m, between the aperture
/// and the targets.
fn slab() -> Slab {
    Slab {
        x_front_m: 0.40,
        thickness_m: 0.01,
        relative_permittivity: 4.0,
    }
}

/// Theory (backprojection module docs, "Through a slab"): the imager's path is the Fermat
/// functional at the straight-line angle, second order in the ray's bending.
#[test]
fn slab_path_approximation_matches_the_snell_ray() {
    let s = slab();
    let a = Vec3::new(0.0, 0.0, 0.0);
    let mut worst: f64 = 0.0;
    for x in [0.401, 0.405, 0.41, 0.45, 0.6] {
        for rho in [0.0, 0.02, 0.1, 0.2, 0.3] {
            let v = Vec3::new(x, 0.6 * rho, -0.8 * rho);
            let exact = s.optical_path_m(&a, &v);
            let approx = s.optical_path_approx_m(&a, &v);
            worst = worst.max((exact - approx).abs());
            // Fermat: the straight line through the slab is never shorter optically.
            let r = v.norm();
            let d_v = (x - 0.40).min(0.01);
            let straight = r + (2.0 - 1.0) * d_v * r / x;
            assert!(exact <= straight + 1e-12, "x {x} rho {rho}");
            assert!(exact >= r, "x {x} rho {rho}");
        }
    }
    assert!(worst <= 2e-5, "worst path error {worst:e} m");
    // At broadside both are R + (n - 1) d, and without a contrast both are R.
    let v = Vec3::new(0.5, 0.0, 0.0);
    assert!((s.optical_path_m(&a, &v) - 0.51).abs() < 1e-12);
    assert!((s.optical_path_approx_m(&a, &v) - 0.51).abs() < 1e-12);
    let air = Slab {
        relative_permittivity: 1.0,
        ..s
    };
    let v = Vec3::new(0.5, 0.1, 0.2);
    assert!((air.optical_path_m(&a, &v) - v.norm()).abs() < 1e-9);
    assert!((air.optical_path_approx_m(&a, &v) - v.norm()).abs() < 1e-12);
}

/// Echoes of `targets()` seen through `slab()`, with the exact Snell paths.
fn acquisition_through(wf: &Waveform, s: &Slab) -> Vec<(Vec3, Vec3, Vec<Complex32>)> {
    acquisition(wf)
        .into_iter()
        .map(|(tx, rx, _)| {
            let echo = (0..wf.samples)
                .map(|n| {
                    let f = wf.frequency_hz(n);
                    let z: Complex64 = targets()
                        .iter()
                        .map(|(q, a)| {
                            let l = s.optical_path_m(&tx, q) + s.optical_path_m(&rx, q);
                            Complex64::from_polar(*a, -TAU * f * l / SPEED_OF_LIGHT_MPS)
                        })
                        .sum();
                    Complex32::new(z.re as f32, z.im as f32)
                })
                .collect();
            (tx, rx, echo)
        })
        .collect()
}

#[test]
fn imaging_through_a_slab_matches_the_exact_rays_and_puts_targets_in_place() {
    let wf = waveform();
    let s = slab();
    let acq = acquisition_through(&wf, &s);
    let ps = pulses(&acq);
    // Against the exact-ray matched filter: interpolation (72 dB at 64x) and the path
    // approximation (≤ 4e-3 rad, mostly far less) together stay above 60 dB.
    let rc = RangeCompressor::new(wf, Window::Hann, 64);
    // 1 mm: each tile inside one in-register table window; 2 and 4 mm: gathers.
    for grid in [
        box_grid(12, 0.001),
        box_grid(12, 0.002),
        slice_grid(25, 0.004),
    ] {
        let fast = backproject_through(&rc, &ps, &grid, &s, &|_| {}).unwrap();
        let truth = backproject_reference_voxels_through(&rc, &ps, &positions(&grid), &s).unwrap();
        let ser = ser_db(&fast, &truth);
        assert!(ser >= 60.0, "through slab: SER {ser:.1} dB");
    }
    // A range cut through the strongest target: through the slab the peak is where the
    // same targets without a slab image (the cut's peak is pulled ~1 mm off the target by
    // the other two); ignoring the slab puts it (n - 1) d = 1 cm deeper (module docs).
    let rc = RangeCompressor::new(wf, Window::Hann, 8);
    let q = targets()[0].0;
    let cut = Grid::new(
        vec![GridAxis {
            world: WorldAxis::X,
            origin_m: q.x - 0.02,
            spacing_m: 0.0005,
            len: 81,
        }],
        vec![(WorldAxis::Y, q.y), (WorldAxis::Z, q.z)],
    )
    .unwrap();
    let peak = |v: Vec<Complex32>| -> f64 {
        let m: Vec<f64> = v.iter().map(|z| f64::from(z.norm())).collect();
        let i = (1..m.len() - 1)
            .max_by(|&a, &b| m[a].total_cmp(&m[b]))
            .unwrap();
        let (a, b, c) = (m[i - 1], m[i], m[i + 1]);
        cut.axes[0].coord_f(i as f64 + 0.5 * (a - c) / (a - 2.0 * b + c))
    };
    let free = acquisition(&wf);
    let plain = peak(backproject(&rc, &pulses(&free), &cut, &|_| {}).unwrap());
    let with = peak(backproject_through(&rc, &ps, &cut, &s, &|_| {}).unwrap());
    let without = peak(backproject(&rc, &ps, &cut, &|_| {}).unwrap());
    assert!(
        (with - plain).abs() < 0.001,
        "through the slab the peak is at {with} m, without a slab at {plain} m"
    );
    let shift = without - plain;
    assert!(
        (shift / 0.01 - 1.0).abs() < 0.15,
        "ignoring the slab moves the peak {shift} m"
    );
    // Antennas behind the slab's face are an error.
    let behind = Slab {
        x_front_m: -0.01,
        ..s
    };
    assert!(backproject_through(&rc, &ps, &cut, &behind, &|_| {}).is_err());
    let thin = Slab {
        thickness_m: 0.0,
        ..s
    };
    assert!(backproject_through(&rc, &ps, &cut, &thin, &|_| {}).is_err());
}
