//! Pins shadowing in the forward model: an object hidden behind a metal sphere or a metal
//! rod returns nothing, one beside it returns its full echo, and a scatterer never shadows
//! itself; a box face follows the same rule over its Fresnel zone (a plate behind an absorber
//! adds nothing, one partly behind it is dimmed by the share of its zone hidden).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::UnitQuaternion;
use radar_model::{
    Antenna, BoxMaterial, EchoModel, HornPattern, RadarScene, Scatterer, Vec3, Waveform,
};
use rand_chacha::ChaCha20Rng;
use rand_core::SeedableRng;

fn echo(objects: Vec<Scatterer>) -> Vec<f64> {
    let p = HornPattern {
        beamwidth_h_rad: 20f64.to_radians(),
        beamwidth_v_rad: 20f64.to_radians(),
    };
    let m = EchoModel {
        waveform: Waveform::new(8e9, 4e9, 64).unwrap(),
        tx_pattern: p,
        rx_pattern: p,
        scene: RadarScene {
            objects,
            ..Default::default()
        },
        noise: None,
    };
    let a = Antenna {
        p_WA: Vec3::zeros(),
        R_WA: UnitQuaternion::identity(),
        e_A: Vec3::z(),
    };
    let mut rng = ChaCha20Rng::seed_from_u64(0);
    m.echo(&a, &a, &mut rng)
        .unwrap()
        .iter()
        .map(|z| f64::from(z.re) + f64::from(z.im))
        .collect()
}

fn sphere(name: &str, c: Vec3, r: f64) -> Scatterer {
    Scatterer::Sphere {
        name: name.into(),
        center_W: c,
        radius_m: r,
    }
}

fn point(c: Vec3) -> Scatterer {
    Scatterer::Point {
        name: "p".into(),
        p_W: c,
        rcs_m2: 0.01,
    }
}

#[test]
fn a_point_behind_a_sphere_is_hidden_and_beside_it_is_not() {
    let front = sphere("front", Vec3::new(0.5, 0.0, 0.0), 0.05);
    let alone = echo(vec![front.clone()]);
    let behind = echo(vec![front.clone(), point(Vec3::new(0.8, 0.0, 0.0))]);
    assert_eq!(alone, behind, "the hidden point must add nothing");
    let beside = echo(vec![front, point(Vec3::new(0.8, 0.1, 0.0))]);
    let p_only = echo(vec![point(Vec3::new(0.8, 0.1, 0.0))]);
    for ((b, a), p) in beside.iter().zip(&alone).zip(&p_only) {
        assert!((b - a - p).abs() <= 1e-6 * (a.abs() + p.abs()) + 1e-12);
    }
}

#[test]
fn a_rod_shadows_what_is_straight_behind_it() {
    let rod = Scatterer::Link {
        name: "rod".into(),
        from_W: Vec3::new(0.5, 0.0, -0.1),
        to_W: Vec3::new(0.5, 0.0, 0.1),
        radius_m: 0.01,
    };
    let alone = echo(vec![rod.clone()]);
    let behind = echo(vec![rod, point(Vec3::new(0.9, 0.0, 0.0))]);
    assert_eq!(alone, behind);
    // A sphere is never hidden by itself (specular point, creeping wave through its centre).
    assert!(
        echo(vec![sphere("s", Vec3::new(0.6, 0.0, 0.0), 0.02)])
            .iter()
            .any(|v| v.abs() > 0.0)
    );
}

fn plate(name: &str, x: f64, y: f64, side: f64, material: BoxMaterial) -> Scatterer {
    Scatterer::Box {
        name: name.into(),
        center_W: Vec3::new(x, y, 0.0),
        size_m: Vec3::new(0.002, side, side),
        material,
    }
}

#[test]
fn a_plate_behind_an_absorber_is_hidden_and_a_partly_hidden_one_is_dimmed() {
    // A 30 cm metal plate 0.8 m away, facing the radar, and a -20 dB absorber slab at 0.6 m.
    // Box faces obey the same shadow rule as every contribution: the face's first Fresnel
    // zone (F = sqrt(λ_c R_t R_r / (R_t + R_r)) = 12.2 cm here) is probed at its specular
    // point and ±F/2 along both face axes, each probe 1/5 of the face's echo when both legs
    // are clear.
    let metal = BoxMaterial::Metal;
    let absorber = BoxMaterial::Absorber {
        reflectivity_db: -20.0,
    };
    let plate_m = plate("plate", 0.8, 0.0, 0.3, metal);
    // Fully hidden: the slab (40 cm) covers every ray to the plate's Fresnel zone, so the
    // plate adds nothing (before, +13 to +19 dB of echo energy).
    let slab = plate("slab", 0.6, 0.0, 0.4, absorber);
    assert_eq!(
        echo(vec![slab.clone()]),
        echo(vec![slab, plate_m.clone()]),
        "a hidden plate must add nothing"
    );
    // Partly hidden: a slab whose edge casts its shadow F/4 off the specular point (its edge
    // at y = 2.3 cm) hides the probe at +F/2 (that ray crosses the slab's plane at y = 4.6 cm)
    // and no other: the plate's echo is 4/5 of its echo alone.
    let f = (0.0375 * 0.8 * 0.8 / 1.6f64).sqrt();
    let edge = 0.6 / 0.8 * (f / 4.0);
    let slab = plate("slab", 0.6, edge + 0.2, 0.4, absorber);
    let alone = echo(vec![plate_m.clone()]);
    let slab_only = echo(vec![slab.clone()]);
    let both = echo(vec![slab, plate_m]);
    let peak = alone.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..alone.len() {
        let plate_part = both[i] - slab_only[i];
        assert!(
            (plate_part - 0.8 * alone[i]).abs() < 1e-5 * peak,
            "sample {i}: {plate_part} vs 4/5 of {}",
            alone[i]
        );
    }
}
