//! Pins the path from a meander scan to a range-migration image on arbitrary voxels: rows
//! shifted along y are imaged as on the common lattice (shift theorem), first-order motion
//! compensation is exact at its reference point (in free space and through a slab), and
//! RMA interpolated onto a backprojection grid agrees with backprojection of the raw,
//! jittered pulses on that grid (peaks, scale, image).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use radar_model::{
    BackprojectionPulse, Complex32, Complex64, Grid, GridAxis, PlanarAperture, RangeCompressor,
    RmaOptions, SPEED_OF_LIGHT_MPS, Slab, Vec3, Waveform, Window, WorldAxis, backproject,
    motion_compensate, range_migration_rows, resample_onto,
};
use rand_chacha::ChaCha20Rng;
use rand_core::{Rng, SeedableRng};
use std::f64::consts::TAU;

const TARGETS: [([f64; 3], f64); 3] = [
    ([0.50, 0.0, 0.0], 1.0),
    ([0.50, 0.045, -0.03], 0.8),
    ([0.50, -0.05, 0.04], 0.6),
];

/// 21 rows × 21 columns `dy` apart in y, 1 cm in z, centred on the axis; odd rows shifted
/// by `shift` Δy, as a meander's return sweeps leave them. The aperture must sample the
/// scene, Δy ≤ λ_min/(4 sin θ_max) (rma module docs): 2.6 cm for the 1 cm lattice (θ_max
/// 17°), 2.0 cm for the 2 cm one (22°).
fn aperture_with(dy: f64, shift: f64) -> (PlanarAperture, Vec<f64>) {
    let ap = PlanarAperture {
        x_m: 0.0,
        y0_m: -10.0 * dy,
        z0_m: -0.1,
        dy_m: dy,
        dz_m: 0.01,
        ny: 21,
        nz: 21,
    };
    let offsets = (0..ap.nz)
        .map(|i| if i % 2 == 1 { shift * ap.dy_m } else { 0.0 })
        .collect();
    (ap, offsets)
}

fn aperture() -> (PlanarAperture, Vec<f64>) {
    aperture_with(0.01, 0.37)
}

fn tone_echo(
    wf: &Waveform,
    tx: &Vec3,
    rx: &Vec3,
    path: impl Fn(&Vec3, &Vec3) -> f64,
) -> Vec<Complex32> {
    (0..wf.samples)
        .map(|n| {
            let f = wf.frequency_hz(n);
            let z: Complex64 = TARGETS
                .iter()
                .map(|(q, a)| {
                    let q = Vec3::from(*q);
                    let l = path(tx, &q) + path(rx, &q);
                    Complex64::from_polar(*a, -TAU * f * l / SPEED_OF_LIGHT_MPS)
                })
                .sum();
            Complex32::new(z.re as f32, z.im as f32)
        })
        .collect()
}

struct Recorded {
    /// Where the pulse was recorded (m).
    tx: Vec3,
    rx: Vec3,
    /// Its lattice point's Tx and Rx (m).
    tx_lat: Vec3,
    rx_lat: Vec3,
    echo: Vec<Complex32>,
}

/// Pulses recorded up to `jitter_m` (uniform per axis) away from their lattice points.
fn acquisition(
    wf: &Waveform,
    jitter_m: f64,
    (ap, off): &(PlanarAperture, Vec<f64>),
) -> Vec<Recorded> {
    let mut rng = ChaCha20Rng::seed_from_u64(5);
    let mut u = move || ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
    let b = Vec3::new(0.0, 0.04, 0.0);
    let mut out = Vec::new();
    for (i, d) in off.iter().enumerate().take(ap.nz) {
        for j in 0..ap.ny {
            let m = Vec3::new(
                ap.x_m,
                ap.y0_m + d + j as f64 * ap.dy_m,
                ap.z0_m + i as f64 * ap.dz_m,
            );
            let e = Vec3::new(u(), u(), u()) * jitter_m;
            let (tx, rx) = (m + e - b, m + e + b);
            let echo = tone_echo(wf, &tx, &rx, |a, q| (q - a).norm());
            out.push(Recorded {
                tx,
                rx,
                tx_lat: m - b,
                rx_lat: m + b,
                echo,
            });
        }
    }
    out
}

fn ser_db(reference: &[Complex32], test: &[Complex32]) -> f64 {
    let (mut s, mut e) = (0.0, 0.0);
    for (r, t) in reference.iter().zip(test) {
        s += f64::from(r.norm_sqr());
        e += f64::from((r - t).norm_sqr());
    }
    10.0 * (s / e).log10()
}

#[test]
fn motion_compensation_is_exact_at_its_reference_point() {
    let wf = Waveform::new(8e9, 4e9, 256).unwrap();
    let q = Vec3::new(0.5, 0.02, -0.01);
    let one = |tx: &Vec3, rx: &Vec3, path: &dyn Fn(&Vec3) -> f64| -> Vec<Complex32> {
        (0..wf.samples)
            .map(|n| {
                let k = TAU * wf.frequency_hz(n) / SPEED_OF_LIGHT_MPS;
                let z = Complex64::from_polar(1.0, -k * (path(tx) + path(rx)));
                Complex32::new(z.re as f32, z.im as f32)
            })
            .collect()
    };
    let (tx, rx) = (
        Vec3::new(0.0003, -0.0395, 0.0002),
        Vec3::new(0.0003, 0.0405, 0.0002),
    );
    let (tx0, rx0) = (Vec3::new(0.0, -0.04, 0.0), Vec3::new(0.0, 0.04, 0.0));
    let free = |a: &Vec3| (q - a).norm();
    let want = one(&tx0, &rx0, &free);
    // Free space.
    let rec = one(&tx, &rx, &free);
    let p = BackprojectionPulse {
        p_WTx: tx,
        p_WRx: rx,
        echo: &rec,
    };
    let got = motion_compensate(&wf, &p, &tx0, &rx0, &q, None);
    // f32 samples of unit tones: ~1e-7 rounding, 40 rad of phase → ~1e-6.
    assert!(ser_db(&want, &got) > 100.0, "{}", ser_db(&want, &got));
    // Through a slab: recorded through it, compensated to free space.
    let slab = Slab {
        x_front_m: 0.3,
        thickness_m: 0.02,
        relative_permittivity: 4.0,
    };
    let through = |a: &Vec3| slab.optical_path_m(a, &q);
    let rec = one(&tx, &rx, &through);
    let p = BackprojectionPulse {
        p_WTx: tx,
        p_WRx: rx,
        echo: &rec,
    };
    let got = motion_compensate(&wf, &p, &tx0, &rx0, &q, Some(&slab));
    assert!(ser_db(&want, &got) > 100.0, "{}", ser_db(&want, &got));
}

/// The pipeline's path (sim::form_image_rma): motion-compensate jittered pulses onto the
/// shifted-row lattice, range-migrate, interpolate onto a backprojection slice; compared
/// with backprojection of the raw pulses from where they were recorded.
#[test]
fn rma_on_the_voxels_agrees_with_backprojection_of_the_raw_pulses() {
    let wf = Waveform::new(8e9, 4e9, 128).unwrap();
    let (ap, off) = aperture();
    let acq = acquisition(&wf, 0.0003, &(ap, off.clone()));
    let p_ref = Vec3::new(0.5, 0.0, 0.0);
    let moved: Vec<Vec<Complex32>> = acq
        .iter()
        .map(|r| {
            let p = BackprojectionPulse {
                p_WTx: r.tx,
                p_WRx: r.rx,
                echo: &r.echo,
            };
            motion_compensate(&wf, &p, &r.tx_lat, &r.rx_lat, &p_ref, None)
        })
        .collect();
    let lattice: Vec<BackprojectionPulse<'_>> = acq
        .iter()
        .zip(&moved)
        .map(|(r, e)| BackprojectionPulse {
            p_WTx: r.tx_lat,
            p_WRx: r.rx_lat,
            echo: e,
        })
        .collect();
    let lambda_min = SPEED_OF_LIGHT_MPS / 10e9;
    let opts = RmaOptions {
        window: Window::Hann,
        x_min_m: 0.46,
        x_max_m: 0.54,
        x_spacing_m: lambda_min / 8.0,
        cross_upsample: 3,
    };
    let rma = range_migration_rows(&wf, &ap, &off, &lattice, &opts).unwrap();
    // A slice at the targets' range, on a 2.5 mm grid that is not the RMA's lattice.
    let grid = Grid::new(
        vec![
            GridAxis::centered(WorldAxis::Z, 0.0013, 0.07, 0.0025),
            GridAxis::centered(WorldAxis::Y, -0.0007, 0.07, 0.0025),
        ],
        vec![(WorldAxis::X, 0.5)],
    )
    .unwrap();
    let kc = TAU / wf.center_wavelength_m();
    let on_grid = resample_onto(&rma, &grid, 2.0 * kc).unwrap();
    let raw: Vec<BackprojectionPulse<'_>> = acq
        .iter()
        .map(|r| BackprojectionPulse {
            p_WTx: r.tx,
            p_WRx: r.rx,
            echo: &r.echo,
        })
        .collect();
    let rc = RangeCompressor::new(wf, Window::Hann, 64);
    let bp = backproject(&rc, &raw, &grid, &|_| {}).unwrap();
    let mag = |v: &[Complex32]| -> Vec<f64> { v.iter().map(|z| f64::from(z.norm())).collect() };
    let (mr, mb) = (mag(&on_grid), mag(&bp));
    let peak = |m: &[f64], q: Vec3| {
        (0..grid.len())
            .filter(|&k| (grid.position(k) - q).norm() < 0.015)
            .max_by(|&a, &b| m[a].total_cmp(&m[b]))
            .unwrap()
    };
    for (q, _) in TARGETS {
        let q = Vec3::from(q);
        let (kr, kb) = (peak(&mr, q), peak(&mb, q));
        let d = (grid.position(kr) - grid.position(kb)).norm();
        // Same voxel, or a neighbour (2.5 mm, a tenth of the 3.4 cm cross-range cell).
        assert!(d <= 0.0025 * 1.5, "target {q:?}: RMA peak {d} m from BP's");
        // Same scale: (x_ref - x_a)/d = 1 for targets at the reference range (rma docs),
        // within 5 %.
        let ratio = mr[kr] / mb[kb];
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "target {q:?}: RMA/BP peak {ratio:.3}"
        );
    }
    // The whole slice: magnitudes agree to better than 20 dB signal-to-error.
    let (mut s, mut e) = (0.0, 0.0);
    for (a, b) in mr.iter().zip(&mb) {
        s += b * b;
        e += (a - b) * (a - b);
    }
    let ser = 10.0 * (s / e).log10();
    eprintln!("RMA vs BP magnitude SER {ser:.1} dB");
    assert!(ser > 20.0, "RMA vs BP magnitude SER {ser:.1} dB");
}

/// Ignoring the rows' shift (imaging the shifted data as if on the common lattice) must
/// visibly spoil the image (ghosts from the alternating rows): the shift-theorem step is
/// what keeps it.
#[test]
fn the_row_shift_matters() {
    let wf = Waveform::new(8e9, 4e9, 64).unwrap();
    // Half a column shift on the 2 cm lattice: up to 2 k sin θ δ = 1.8 rad at 10 GHz.
    let (ap, off) = aperture_with(0.02, 0.5);
    let acq = acquisition(&wf, 0.0, &(ap, off.clone()));
    let ps: Vec<BackprojectionPulse<'_>> = acq
        .iter()
        .map(|r| BackprojectionPulse {
            p_WTx: r.tx,
            p_WRx: r.rx,
            echo: &r.echo,
        })
        .collect();
    let opts = RmaOptions {
        window: Window::Hann,
        x_min_m: 0.46,
        x_max_m: 0.54,
        x_spacing_m: 0.00375,
        cross_upsample: 2,
    };
    let good = range_migration_rows(&wf, &ap, &off, &ps, &opts).unwrap();
    // The same echoes, told they sit on the common lattice.
    let lied: Vec<BackprojectionPulse<'_>> = ps
        .iter()
        .zip(0..)
        .map(|(p, k)| {
            let d = Vec3::new(0.0, off[k / ap.ny], 0.0);
            BackprojectionPulse {
                p_WTx: p.p_WTx - d,
                p_WRx: p.p_WRx - d,
                echo: p.echo,
            }
        })
        .collect();
    let zeros = vec![0.0; ap.nz];
    let bad = range_migration_rows(&wf, &ap, &zeros, &lied, &opts).unwrap();
    // Against backprojection of the pulses where they were (exact), on the RMA's voxels.
    let rc = RangeCompressor::new(wf, Window::Hann, 64);
    let bp = backproject(&rc, &ps, &good.grid, &|_| {}).unwrap();
    let ser = |v: &[Complex32]| {
        let (mut s, mut e) = (0.0, 0.0);
        for (a, b) in v.iter().zip(&bp) {
            let (a, b) = (f64::from(a.norm()), f64::from(b.norm()));
            s += b * b;
            e += (a - b) * (a - b);
        }
        10.0 * (s / e).log10()
    };
    let (g, b) = (ser(&good.values), ser(&bad.values));
    eprintln!("RMA vs BP magnitude SER: shift undone {g:.1} dB, ignored {b:.1} dB");
    assert!(
        g > 15.0 && b < g - 10.0,
        "shift undone {g:.1} dB, ignored {b:.1} dB"
    );
}
