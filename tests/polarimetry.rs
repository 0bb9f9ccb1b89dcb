//! Pins polarimetric acquisitions through `twin run` and `twin plan`: `[radar]
//! polarisations` flies one pass per channel, each a complete run folder of its
//! single-channel scene; a horizontal and a vertical wire show their orientation in HH vs
//! VV, a sphere does not; `pauli.npy` and `image_pauli.png` hold the Pauli decomposition;
//! the moves between passes and the interleaving check follow the arm's limits; channel
//! keys that cannot work are refused by key (exit code 2).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ok, read_json as json, repo, twin, twin_run, write};

/// A horizontal and a vertical thin wire (1 mm radius, 10 cm) and a 1 cm sphere in three
/// channels.
fn wires_scene() -> String {
    common::scene_toml(
        "wires",
        [0.30, 0.16],
        "",
        r#"[[objects]]
kind = "link"
name = "horizontal"
from_m = [0.85, -0.13, 0.44]
to_m = [0.85, -0.03, 0.44]
radius_m = 0.001
material = "metal"

[[objects]]
kind = "link"
name = "vertical"
from_m = [0.85, 0.08, 0.33]
to_m = [0.85, 0.08, 0.43]
radius_m = 0.001
material = "metal"

[[objects]]
kind = "sphere"
name = "sphere"
center_m = [0.86, 0.0, 0.36]
radius_m = 0.01
material = "metal""#,
        "window = \"hann\"\nvoxel_m = 0.0025",
    )
    .replace(
        "polarisation = \"VV\"",
        "polarisations = [\"VV\", \"HH\", \"HV\"]",
    )
}

// A thin wire scatters with E along it (TM) far more than across it (TE): by the exact
// series of a conducting cylinder (facts.md; scipy: Σ (−1)ⁿ Jₙ/H⁽²⁾ₙ against the primed
// one) TE/TM = −23.6, −19.3, −15.9 dB at 6, 8, 10 GHz for a = 1 mm. So HH/VV must be
// about +16 dB or more for the horizontal wire and as much below 0 for the vertical one;
// 12 dB leaves room for the neighbours' sidelobes at each peak. A sphere is the same seen
// in any co-polar channel (rotation about the line of sight) but for the pair's bistatic
// angle, which the head's roll turns with it (γ = 0.16 rad: O(γ²), 2.5 % in power,
// 0.11 dB): alone, |HH/VV| within 0.15 dB; beside the wires, whose sidelobes at its place
// differ by their ±16-20 dB between the channels, within 1 dB.
#[test]
fn channels_show_the_wires_orientation_and_not_the_spheres() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write(tmp.path(), "wires.toml", &wires_scene());
    let out = tmp.path().join("out");
    let o = twin_run(&scene, &out, &["--rig", "ideal"]);
    ok(&o);
    let pol = json(&out.join("polarimetry.json"));
    let passes = pol["passes"].as_array().unwrap();
    assert_eq!(passes.len(), 3);
    let mut total = 0.0;
    for (p, (ch, roll, cross)) in passes.iter().zip([
        ("VV", 0.0, false),
        ("HH", std::f64::consts::FRAC_PI_2, false),
        ("HV", std::f64::consts::FRAC_PI_2, true),
    ]) {
        assert_eq!(p["channel"], ch);
        assert_eq!(p["head_roll_rad"].as_f64(), Some(roll));
        assert_eq!(p["cross_polarised"], cross);
        // Each pass is a whole run folder of its channel: its plan rolls the head.
        let dir = out.join(ch);
        for f in [
            "plan.json",
            "acquisition.json",
            "metrics.json",
            "image.npy",
            "echoes.npy",
        ] {
            assert!(dir.join(f).exists(), "{ch}/{f}");
        }
        let plan = json(&dir.join("plan.json"));
        assert_eq!(plan["head_roll_rad"].as_f64(), Some(roll));
        assert_eq!(plan["pointing"]["roll_rad"].as_f64(), Some(roll));
        total += plan["observation_time_s"].as_f64().unwrap();
    }
    let moves: f64 = pol["transition_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .sum();
    assert!(moves > 0.0);
    let observed = pol["observation_time_s"].as_f64().unwrap();
    assert!((observed - (total + moves)).abs() < 1e-9 * observed);
    let ratio = |name: &str| -> f64 {
        pol["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["name"] == name)
            .unwrap()["hh_over_vv_db"]
            .as_f64()
            .unwrap()
    };
    eprintln!(
        "HH/VV: horizontal wire {:+.2} dB, vertical {:+.2} dB, sphere {:+.2} dB",
        ratio("horizontal"),
        ratio("vertical"),
        ratio("sphere")
    );
    assert!(ratio("horizontal") >= 12.0, "{}", ratio("horizontal"));
    assert!(ratio("vertical") <= -12.0, "{}", ratio("vertical"));
    assert!(ratio("sphere").abs() < 1.0, "{}", ratio("sphere"));
    let alone = wires_scene()
        .split("[[objects]]")
        .enumerate()
        .filter(|(i, part)| *i == 0 || part.contains("kind = \"sphere\""))
        .map(|(_, part)| part)
        .collect::<Vec<_>>()
        .join("[[objects]]");
    let scene = write(tmp.path(), "sphere.toml", &alone);
    let out_alone = tmp.path().join("alone");
    ok(&twin_run(&scene, &out_alone, &["--rig", "ideal"]));
    let pol_alone = json(&out_alone.join("polarimetry.json"));
    let objects = pol_alone["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 1);
    let sphere_alone = objects[0]["hh_over_vv_db"].as_f64().unwrap();
    eprintln!("HH/VV: the sphere alone {sphere_alone:+.3} dB");
    assert!(sphere_alone.abs() < 0.15, "{sphere_alone}");

    // The Pauli planes on the passes' grid: (3, image shape), and their span is the
    // channels' (|HH|² + |VV|² + 2|HV|² per voxel, Lee & Pottier 2009 eq. 3.63) within f32
    // rounding.
    let (shape, pauli) = sim_core::npy::read::<f32>(&out.join("pauli.npy")).unwrap();
    let image: serde_json::Value = json(&out.join("VV/image.json"));
    let image_shape: Vec<usize> = image["shape"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(shape[0], 3);
    assert_eq!(&shape[1..], image_shape.as_slice());
    let n = pauli.len() / 3;
    let (_, vv) = sim_core::npy::read::<f32>(&out.join("VV/image.npy")).unwrap();
    let (_, hh) = sim_core::npy::read::<f32>(&out.join("HH/image.npy")).unwrap();
    let (_, hv) = sim_core::npy::read::<f32>(&out.join("HV/image.npy")).unwrap();
    for k in (0..n).step_by(97) {
        let span = hh[k].powi(2) + vv[k].powi(2) + 2.0 * hv[k].powi(2);
        let got = pauli[k].powi(2) + pauli[n + k].powi(2) + pauli[2 * n + k].powi(2);
        assert!(
            (got - span).abs() <= 1e-5 * span.max(1e-12),
            "{k}: {got} vs {span}"
        );
    }
    assert!(out.join("image_pauli.png").exists());
}

// The R17's head roll: 2 rad/s, and 4 rad/s² (velocity / 0.5 s, robots/r17/ASSUMPTIONS.md);
// a π/2 roll from rest to rest takes π/4 + 0.5 = 1.285 s, against 1/12 s between pulses:
// no interleaving. The move between passes is the arm's slowest joint, at least that roll.
#[test]
fn passes_on_the_arm_time_their_moves_and_refuse_interleaving() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("scenes/spotlight_pair.toml"))
        .unwrap()
        .replace("polarisation = \"VV\"", "polarisations = [\"VV\", \"HH\"]");
    let scene = write(tmp.path(), "pair.toml", &text);
    let plan = common::plan_json(&scene);
    let flip = std::f64::consts::FRAC_PI_4 + 0.5;
    let i = &plan["interleave"];
    assert!(
        (i["roll_flip_s"].as_f64().unwrap() - flip).abs() < 1e-12,
        "{i}"
    );
    assert_eq!(i["possible"], false);
    let t = plan["transition_s"][0].as_f64().unwrap();
    assert!(t >= flip - 1e-12, "move {t} s");
    let passes = plan["passes"].as_array().unwrap();
    assert_eq!(passes[1]["channel"], "HH");
    let out = tmp.path().join("out");
    ok(&twin_run(&scene, &out, &[]));
    let pol = json(&out.join("polarimetry.json"));
    assert_eq!(pol["transition_s"][0].as_f64(), Some(t));
    assert_eq!(json(&out.join("HH/acquisition.json"))["rig"], "twin");
}

#[test]
fn channel_keys_that_cannot_work_are_refused_by_key() {
    let tmp = tempfile::tempdir().unwrap();
    let base = wires_scene();
    common::assert_plan_refused(
        tmp.path(),
        &[
            (
                base.replace(
                    "polarisations = [",
                    "polarisation = \"VV\"\npolarisations = [",
                ),
                "radar.polarisations",
            ),
            (
                base.replace(
                    "polarisations = [\"VV\", \"HH\", \"HV\"]",
                    "polarisations = []",
                ),
                "radar.polarisations",
            ),
            (
                base.replace("[\"VV\", \"HH\", \"HV\"]", "[\"VV\", \"HH\", \"VV\"]"),
                "radar.polarisations",
            ),
            (
                base.replace("polarisations = [\"VV\", \"HH\", \"HV\"]\n", ""),
                "radar",
            ),
        ],
    );
    // A study and a replay run one channel.
    let scene = write(tmp.path(), "wires.toml", &base);
    let o = twin()
        .args(["mc"])
        .arg(&scene)
        .args(["--runs", "1", "--quiet", "--out"])
        .arg(tmp.path().join("mc"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("radar.polarisations"));
    let o = twin_run(&scene, &tmp.path().join("r"), &["--rig", "replay:nowhere"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("radar.polarisations"));
}
