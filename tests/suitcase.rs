//! Pins the reference experiment: `twin run scenes/suitcase.toml` resolves every object of
//! the source paper's suitcase (each neighbouring pair, 5 cm apart at the closest) and
//! writes an image a person can read, with the Gaussian beam and through pyramidal horns
//! (`[radar] horn`, whose beam narrows across the band); and how the 5 cm sphere pair's
//! separation depends on the spheres' depths (honest physics, not a tuned point).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{repo, twin};
use serde_json::Value;

#[test]
fn suitcase_resolves_every_object() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("suitcase");
    let out = twin()
        .current_dir(repo())
        .args([
            "run",
            "scenes/suitcase.toml",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("metrics.json")).unwrap()).unwrap();
    let objects = m["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 5, "three spheres and two links");
    let cell = m["resolution_cell_m"].as_f64().unwrap();
    for o in objects {
        let e = o["position_error_m"].as_f64().unwrap();
        assert!(e <= 0.25 * cell, "{}: peak {e} m off", o["name"]);
    }
    let pairs = m["pairs"].as_array().unwrap();
    assert!(!pairs.is_empty());
    let closest = pairs
        .iter()
        .map(|p| p["separation_m"].as_f64().unwrap())
        .fold(1.0, f64::min);
    assert!(
        (closest - 0.05).abs() < 0.005,
        "closest pair {closest} m: the paper's 5 cm"
    );
    for p in pairs {
        assert_eq!(p["resolved"], Value::Bool(true), "{p}");
        assert!(p["dip_db"].as_f64().unwrap() >= 1.0);
    }
    let png = image::open(out_dir.join("image.png")).unwrap();
    assert!(png.width() >= 400 && png.height() >= 300);
}

/// The suitcase on the ideal rig through pyramidal horns of the same 20° at 8 GHz
/// (26° at 6 GHz, 16° at 10 GHz; radar-model/tests/horn.rs pins the pattern): every
/// object still lands within a quarter cell and every pair is resolved.
#[test]
fn suitcase_resolves_every_object_through_pyramidal_horns() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("scenes/suitcase.toml"))
        .unwrap()
        .replacen("[radar]\n", "[radar]\nhorn = \"pyramidal\"\n", 1);
    let scene = common::write(dir.path(), "horns.toml", &text);
    let out_dir = dir.path().join("out");
    let out = common::twin_run(&scene, &out_dir, &["--rig", "ideal"]);
    common::ok(&out);
    let m: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("metrics.json")).unwrap()).unwrap();
    let cell = m["resolution_cell_m"].as_f64().unwrap();
    let objects = m["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 5);
    for o in objects {
        let e = o["position_error_m"].as_f64().unwrap();
        assert!(e <= 0.25 * cell, "{}: peak {e} m off", o["name"]);
    }
    for p in m["pairs"].as_array().unwrap() {
        assert_eq!(p["resolved"], Value::Bool(true), "{p}");
    }
}

#[test]
fn the_5_cm_sphere_pair_depends_on_depth_as_physics_says() {
    // Two spheres 5 cm apart, below the paper's 5.4 cm limit: with their fronts at the same
    // depth they add in phase and the dip is marginal (facts.md: 0.3-1 dB for two points;
    // the spheres' creeping waves and moving specular points change it a little, so < 3 dB
    // here); with the fronts 4-16 mm apart in depth their echoes add with other phases
    // across the band and the pair is resolved. The scene puts sphere2's front 1 cm behind
    // sphere1's, where the dip is deepest.
    let text = std::fs::read_to_string(common::repo().join("scenes/suitcase.toml")).unwrap();
    let at = |x: f64| {
        let t = text.replace(
            "center_m = [0.85, -0.09, 0.48]",
            &format!("center_m = [{x}, -0.09, 0.48]"),
        );
        assert!(x == 0.85 || t != text, "sphere2 not found in the scene");
        let (m, _, _) = common::image_scene(&t);
        m.pairs
            .iter()
            .find(|p| {
                (p.a == "sphere1" && p.b == "sphere2") || (p.a == "sphere2" && p.b == "sphere1")
            })
            .cloned()
            .unwrap()
    };
    let same_depth = at(0.84);
    let design = at(0.85);
    // Both images show two distinct peaks (a missing dip, `None`, fails here: it would be
    // a merged pair, not a marginal one). Measured: 1.7 dB at the same depth, 14.4 dB in
    // the design.
    let dip = |p: &radar_model::metrics::PairMetrics| {
        p.dip_db
            .unwrap_or_else(|| panic!("no two distinct peaks: {p:?}"))
    };
    assert!(dip(&same_depth) < 3.0, "{same_depth:?}");
    assert!(dip(&design) > dip(&same_depth) + 6.0, "{design:?}");
    for x in [0.844, 0.847, 0.853, 0.856] {
        let p = at(x);
        assert!(p.resolved, "sphere2 at x = {x}: {p:?}");
    }
}
