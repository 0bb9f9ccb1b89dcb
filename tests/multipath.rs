//! Pins second-order paths end to end (`[radar] bounces = 2`, ideal rig, backprojection): a
//! metal sphere beside a metal wall images a ghost where image theory puts it, on the wall's
//! plane half-way to the sphere's mirror image, which a single-bounce run does not show.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::scene_toml;
use radar_model::Vec3;

/// The wall: a 1 cm metal plate whose face toward the sphere is the plane y = 6 cm, from
/// x = 0.45 to 1.05 m (the bounces toward the aperture land on it); the sphere (r = 1.5 cm) at the target centre (0.85, 0, 0.40).
const OBJECTS: &str = r#"[[objects]]
kind = "sphere"
name = "s"
center_m = [0.85, 0.0, 0.40]
radius_m = 0.015
material = "metal"

[[objects]]
kind = "box"
name = "wall"
center_m = [0.75, 0.065, 0.40]
size_m = [0.60, 0.01, 0.30]
material = "metal""#;

/// The image's peak within `radius` (m) of `at`, and where it is.
fn peak_near(image: &radar_model::Image, at: &Vec3, radius: f64) -> (f32, Vec3) {
    let mut best = (0.0f32, *at);
    for (k, v) in image.values.iter().enumerate() {
        let p = image.grid.position(k);
        if (p - at).norm() <= radius && *v > best.0 {
            best = (*v, p);
        }
    }
    best
}

/// The sphere's paths through the wall (Tx → sphere → wall → Rx and back) focus at the
/// midpoint of the sphere and its mirror image, y = 6 cm on the wall's plane (the two
/// foci's sum of distances is twice the distance to their midpoint to within 5 mm over
/// the aperture, 0.13 λ). Each path is at most as strong as the sphere's own echo (the
/// unfolded distance longer, the horns looking askance at the wall's hit: 60° beams here,
/// so that they see it), and the two add in phase over the part of the aperture in front
/// of the wall (y < 6 cm). Without second-order paths nothing images there (the wall's
/// face has no specular point on it for a radar beside it).
#[test]
fn a_sphere_beside_a_metal_wall_has_its_ghost_on_the_wall() {
    let toml = |bounces: u32| {
        scene_toml(
            "ghost",
            [0.2, 0.2],
            "",
            OBJECTS,
            "window = \"hann\"\nvoxel_m = 0.0025",
        )
        .replacen("[radar]\n", &format!("[radar]\nbounces = {bounces}\n"), 1)
        .replace(
            "beamwidth_deg = [20.0, 20.0]",
            "beamwidth_deg = [60.0, 60.0]",
        )
    };
    let sphere = Vec3::new(0.85, 0.0, 0.40);
    let ghost = Vec3::new(0.85, 0.06, 0.40);
    let run = |b| {
        let scene = sim_core::Scene::parse(std::path::Path::new("ghost.toml"), &toml(b)).unwrap();
        common::execute(&scene, sim_physics::RigKind::Ideal)
            .formed
            .image
    };
    let (one, two) = (run(1), run(2));
    let (s1, _) = peak_near(&one, &sphere, 0.01);
    let (s2, p_s2) = peak_near(&two, &sphere, 0.01);
    let (g1, _) = peak_near(&one, &ghost, 0.01);
    let (g2, p_g2) = peak_near(&two, &ghost, 0.015);
    eprintln!("sphere {s2:.3} at {p_s2:?}; ghost {g2:.3} at {p_g2:?}; single bounce there {g1:.3}");
    // On the wall's plane, to within half the ghost's resolution across y: its aperture is
    // the part in front of the wall, about 0.45 m, so λR/(2L) = 2.1 cm at 8 GHz and 0.5 m.
    assert!(
        (p_g2.y - ghost.y).abs() <= 0.0105 && (p_g2.z - ghost.z).abs() <= 0.0105,
        "the ghost images at {p_g2:?}, image theory puts it at {ghost:?}"
    );
    assert!((p_s2 - sphere).norm() <= 0.005, "the sphere at {p_s2:?}");
    // At most the two in-phase paths over the lit share of the aperture (y < 6 cm: 58 %)
    // give, 2 x 0.58 of the sphere's peak; at least a quarter of it.
    assert!(
        g2 >= 0.25 * s2 && g2 <= 1.17 * s2,
        "ghost {g2:.3}, sphere {s2:.3}"
    );
    // The single-bounce image has only the sphere's sidelobes there.
    assert!(
        g1 <= 0.25 * g2,
        "single bounce: {g1:.3} where the ghost is {g2:.3}"
    );
    assert!(
        (s1 / s2 - 1.0).abs() < 0.2,
        "the sphere itself: {s1:.3} vs {s2:.3}"
    );
}
