//! Pins the forward model's phase stability across the aperture: as the antenna pair moves
//! in 0.25 mm steps, the echo phase of every kind of contribution (point, sphere specular
//! and creeping wave, link, box face, a point seen through a refracting wall, through a
//! plastic shell's front wall) follows the smooth geometric curve, with no pulse-to-pulse
//! jitter (the known failure of ray tracers that breaks focusing).
#![allow(clippy::unwrap_used, clippy::expect_used, non_snake_case)]

use nalgebra::UnitQuaternion;
use radar_model::media::Dielectric;
use radar_model::{
    Antenna, BoxMaterial, Complex64, EchoModel, HornPattern, RadarScene, Scatterer, Vec3, Wall,
    Waveform,
};
use rand_chacha::ChaCha20Rng;
use rand_core::SeedableRng;
use std::f64::consts::{PI, TAU};

const STEP_M: f64 = 0.000_25;

fn antenna(p: Vec3) -> Antenna {
    Antenna {
        p_WA: p,
        R_WA: UnitQuaternion::identity(),
        e_A: Vec3::new(0.0, 0.0, 1.0),
    }
}

/// Unwrapped phase (rad) of the echo sample at 8 GHz as the pair (Tx, Rx 8 cm apart in y)
/// moves along y over ±6 cm at x = 0, z = 0.02.
fn phase_track(scene: RadarScene) -> Vec<f64> {
    // 8-12 GHz in 4 samples: sample 0 is 8 GHz.
    let w = Waveform::new(8e9, 4e9, 4).unwrap();
    let m = EchoModel {
        waveform: w,
        tx_pattern: HornPattern::gaussian(40f64.to_radians(), 40f64.to_radians()),
        rx_pattern: HornPattern::gaussian(40f64.to_radians(), 40f64.to_radians()),
        scene,
        noise: None,
        receiver: Default::default(),
    };
    let n = (0.12 / STEP_M) as usize + 1;
    let mut out: Vec<f64> = Vec::with_capacity(n);
    for i in 0..n {
        let y = -0.06 + i as f64 * STEP_M;
        let tx = antenna(Vec3::new(0.0, y - 0.04, 0.02));
        let rx = antenna(Vec3::new(0.0, y + 0.04, 0.02));
        let e = m
            .echo(&tx, &rx, &mut ChaCha20Rng::seed_from_u64(0))
            .unwrap();
        let z = Complex64::new(f64::from(e[0].re), f64::from(e[0].im));
        assert!(z.norm() > 0.0, "no echo at y = {y}");
        let mut ph = z.arg();
        if let Some(prev) = out.last() {
            ph += TAU * ((prev - ph) / TAU).round();
        }
        out.push(ph);
    }
    out
}

/// Largest |second difference| of the track (rad). For a smooth path L(y) it is
/// `k L''(y) h²`; for the geometry here `L'' ≲ 2/R` (R ≈ 0.45 m), so with k = 168 rad/m
/// and h = 0.25 mm it is ≲ 5e-5 rad; a delay that jumps by δ between pulses shows as
/// `k δ` (1.7e-4 rad for a 1 µm jump).
fn roughness(track: &[f64]) -> f64 {
    track
        .windows(3)
        .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
        .fold(0.0, f64::max)
}

/// `min_span`: how much the phase must change over the track (rad): the geometry's.
fn check(name: &str, objects: Vec<Scatterer>, walls: Vec<Wall>, min_span: f64) {
    let t = phase_track(RadarScene {
        objects,
        walls,
        ..Default::default()
    });
    let r = roughness(&t);
    eprintln!("{name}: max second difference {r:.2e} rad");
    // Two interfering contributions (sphere specular + creeping) may bend the phase more
    // than one path, but smoothly: the bound is 4× a single path's k (2/R) h² with f32
    // echo rounding (~1e-7 relative) on top.
    let k = TAU * 8e9 / radar_model::SPEED_OF_LIGHT_MPS;
    let bound = 4.0 * k * (2.0 / 0.45) * STEP_M * STEP_M + 1e-5;
    assert!(
        r < bound,
        "{name}: phase second difference {r:.2e} rad > {bound:.2e} (jitter)"
    );
    // And the track is not flat where the path really changes over the aperture.
    let span = t.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - t.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(span >= min_span, "{name}: phase span {span} rad");
}

#[test]
fn every_contribution_is_phase_stable_across_the_aperture() {
    let c = Vec3::new(0.45, 0.01, 0.0);
    check(
        "point",
        vec![Scatterer::Point {
            name: "p".into(),
            p_W: c,
            rcs_m2: 0.01,
        }],
        vec![],
        PI / 4.0,
    );
    check(
        "sphere",
        vec![Scatterer::Sphere {
            name: "s".into(),
            center_W: c,
            radius_m: 0.02,
        }],
        vec![],
        PI / 4.0,
    );
    check(
        "link",
        vec![Scatterer::Link {
            name: "l".into(),
            from_W: c + Vec3::new(0.0, 0.0, -0.04),
            to_W: c + Vec3::new(0.0, 0.03, 0.04),
            radius_m: 0.005,
        }],
        vec![],
        PI / 4.0,
    );
    check(
        "metal box face",
        vec![Scatterer::Box {
            name: "b".into(),
            center_W: Vec3::new(0.55, 0.0, 0.0),
            size_m: Vec3::new(0.1, 0.4, 0.4),
            material: BoxMaterial::Metal,
        }],
        vec![],
        // A face normal to x mirrors the pair at a fixed two-way path as it moves along
        // y: the phase must stay put.
        0.0,
    );
    let wall = Wall {
        name: "w".into(),
        x_front_m: 0.2,
        thickness_m: 0.05,
        center_yz_m: [0.0, 0.0],
        size_yz_m: [2.0, 2.0],
        material: Dielectric {
            permittivity: 4.0,
            loss_tangent: 0.01,
        },
        reflects: false,
    };
    check(
        "point behind a wall",
        vec![Scatterer::Point {
            name: "p".into(),
            p_W: c,
            rcs_m2: 0.01,
        }],
        vec![wall],
        PI / 4.0,
    );
    // The shell's front wall as the scene builder gives it (a non-reflecting wall; the
    // shell's own face reflections are the box-face case above).
    check(
        "sphere behind a plastic shell's front wall",
        vec![Scatterer::Sphere {
            name: "s".into(),
            center_W: c + Vec3::new(0.02, 0.0, 0.0),
            radius_m: 0.02,
        }],
        vec![Wall {
            name: "shell front".into(),
            x_front_m: 0.35,
            thickness_m: 0.004,
            center_yz_m: [0.0, 0.0],
            size_yz_m: [0.4, 0.4],
            material: Dielectric {
                permittivity: 2.8,
                loss_tangent: 0.01,
            },
            reflects: false,
        }],
        PI / 4.0,
    );
}
