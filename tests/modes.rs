//! Pins the acquisition modes end to end through `twin run` on the physics twin: the two
//! equal spheres 5 cm apart of scenes/spotlight_pair.toml, which a 20° stripmap merges,
//! resolve in spotlight (>= 3 dB dip), in sliding, on one arc and on a cylinder of arcs; the twin flies the turning head with
//! today's pose error; the plan reports each mode's resolution; scenes/through_wall.toml
//! images in sliding mode; mode keys that cannot work are refused by key with exit code 2.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ok, repo, twin};
use std::path::Path;

/// `twin run` of `scenes/spotlight_pair.toml` with its `mode` line replaced by `mode`, on
/// the default rig (the twin: the scene has a robot); metrics.json and plan.json.
fn run_pair(dir: &Path, mode: &str) -> (serde_json::Value, serde_json::Value) {
    let text = std::fs::read_to_string(repo().join("scenes/spotlight_pair.toml")).unwrap();
    // Joint-side encoders: the pose error is then the encoders' quantisation, not the
    // links' sag on their belts (which motor-side encoders do not see, tests/twin.rs).
    let edited =
        text.replace("mode = \"spotlight\"", mode) + "\n[sensors.encoders]\nside = \"joint\"\n";
    assert!(
        text.contains("mode = \"spotlight\""),
        "the scene's mode line moved"
    );
    let scene = common::write(dir, "pair.toml", &edited);
    let out = dir.join("out");
    let o = common::twin_run(&scene, &out, &[]);
    ok(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("twin rig"), "{stdout}");
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(out.join(f)).unwrap()).unwrap()
    };
    (read("metrics.json"), read("plan.json"))
}

fn dip(metrics: &serde_json::Value) -> (f64, bool) {
    let p = &metrics["pairs"][0];
    (p["dip_db"].as_f64().unwrap_or(0.0), p["resolved"] == true)
}

// The figures: stripmap's beam limit λ_c / 2Θ = 5.37 cm, spotlight's λ_c / (4 sin(Δθ/2))
// with Δθ = 2 atan(0.25 / 0.5): 2.10 cm (facts.md: "about 2 cm"), sliding (ρ = 2R)
// Δθ = 2Θ: 2.74 cm; arcs spanning 1 rad: 1.96 cm. Measured dips on the twin: 0.9, 17.9,
// 23.0, 28.5 (arc) and 19.3 dB (cylinder). The pose error, with joint-side encoders, is
// the twin's as in stripmap: encoder quantisation through the head Jacobian (tests/twin.rs),
// about 0.05 mm RMS; a turning head must not add to it.
#[test]
fn spotlight_and_sliding_separate_the_pair_that_stripmap_merges() {
    let tmp = tempfile::tempdir().unwrap();
    let lc = 299_792_458.0 / 8e9;
    let mut figures = Vec::new();
    for (mode, resolved, figure) in [
        (
            "mode = \"stripmap\"",
            false,
            lc / (2.0 * 20f64.to_radians()),
        ),
        (
            "mode = \"spotlight\"",
            true,
            lc / (4.0 * (0.25f64 / 0.5).atan().sin()),
        ),
        (
            "mode = \"sliding\"",
            true,
            lc / (4.0 * 20f64.to_radians().sin()),
        ),
        // The scene's 0.5 m of aperture as arc length at R = 0.5 m: a span of 1 rad.
        ("mode = \"arc\"", true, lc / (4.0 * 0.5f64.sin())),
        ("mode = \"cylinder\"", true, lc / (4.0 * 0.5f64.sin())),
    ] {
        let dir = tmp.path().join(&mode[8..mode.len() - 1]);
        std::fs::create_dir_all(&dir).unwrap();
        let (metrics, plan) = run_pair(&dir, mode);
        let got = plan["cross_range_resolution_m"][0].as_f64().unwrap();
        assert!(
            (got / figure - 1.0).abs() < 1e-9,
            "{mode}: {got} vs {figure}"
        );
        let (db, ok) = dip(&metrics);
        if resolved {
            assert!(ok && db >= 3.0, "{mode}: dip {db} dB");
        } else {
            assert!(!ok && db < 1.0, "{mode}: dip {db} dB");
        }
        let rms = metrics["pose"]["pose_error"]["rms_3d_m"].as_f64().unwrap();
        assert!(rms < 0.06e-3, "{mode}: pose error {rms} m");
        figures.push(got);
    }
    assert!(figures[1] < 0.05 && figures[0] > 0.05, "{figures:?}");
}

#[test]
fn through_the_wall_images_in_sliding_mode() {
    let tmp = tempfile::tempdir().unwrap();
    let o = twin()
        .current_dir(repo())
        .args([
            "run",
            "scenes/through_wall.toml",
            "--quiet",
            "--no-rrd",
            "--out",
        ])
        .arg(tmp.path())
        .output()
        .unwrap();
    ok(&o);
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("plan.json")).unwrap()).unwrap();
    assert_eq!(plan["mode"], "sliding");
    assert_eq!(plan["pivot_range_m"].as_f64(), Some(1.8));
    // Θ ρ / (ρ − R) = 30° · 1.8 / 1.2 = 45°.
    let dth = plan["angular_aperture_rad"][0].as_f64().unwrap();
    assert!((dth - 45f64.to_radians()).abs() < 1e-12, "{dth}");
    let metrics: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["all_resolved"], true);
    for o in metrics["objects"].as_array().unwrap() {
        assert_eq!(o["within_quarter_cell"], true, "{o}");
    }
}

/// A mode key that cannot work names its key and line, exit code 2.
#[test]
fn impossible_mode_keys_are_refused_by_key() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(repo().join("scenes/spotlight_pair.toml")).unwrap();
    common::assert_plan_refused(
        tmp.path(),
        &[
            (
                base.replace(
                    "mode = \"spotlight\"",
                    "mode = \"spotlight\"\npivot_range_m = 1.0",
                ),
                "acquisition.pivot_range_m",
            ),
            (
                base.replace(
                    "mode = \"spotlight\"",
                    "mode = \"sliding\"\npivot_range_m = 0.4",
                ),
                "acquisition.pivot_range_m",
            ),
            (
                base.replace("algorithm = \"backprojection\"", "algorithm = \"rma\""),
                "imaging.algorithm",
            ),
            (
                base.replace("mode = \"spotlight\"", "mode = \"circular\""),
                "acquisition.mode",
            ),
        ],
    );
}
