//! Pins the `twin` command line end to end through the real binary: `twin plan` prints the
//! paper's figures, `twin run` writes every output whole and readable, bad input exits 2
//! with a located error and writes nothing, and outputs are bit-identical across thread
//! counts.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{repo, twin};
use serde_json::Value;
use sim_core::npy;

#[test]
fn plan_json_shows_the_paper_figures() {
    // Source paper §III and facts.md: δr = 3.747 cm, δ = 5.37 cm, d = 8.82 cm,
    // Δx = 9.46 mm, Δy = 12.0 mm, v_max = 0.113 m/s, 43 slices x 12 s = 8.6 min, 6192 pulses.
    let out = twin()
        .current_dir(repo())
        .args(["plan", "scenes/paper.toml", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = |k: &str| j[k].as_f64().unwrap();
    let f2 = |k: &str, i: usize| j[k][i].as_f64().unwrap();
    assert!((f("range_resolution_m") - 0.03747).abs() < 1e-5);
    assert!((f2("cross_range_resolution_m", 0) - 0.0537).abs() < 1e-4);
    assert!((f2("cross_range_resolution_m", 1) - 0.0537).abs() < 1e-4);
    assert!((f2("scan_extension_m", 0) - 0.0882).abs() < 1e-4);
    assert!((f2("sample_spacing_m", 0) - 0.00946).abs() < 1e-5);
    assert!((f2("sample_spacing_m", 1) - 0.0120).abs() < 1e-4);
    assert!((f("v_max_mps") - 0.1135).abs() < 5e-4);
    assert_eq!(f("speed_mps"), 0.1);
    assert_eq!(f2("aperture_m", 0), 0.8);
    assert_eq!(j["slices"].as_u64(), Some(43));
    assert_eq!(j["pulses"].as_u64(), Some(6192));
    assert!((f("scan_time_s") / 60.0 - 8.6).abs() < 0.01);
    assert!(f("observation_time_s") >= f("scan_time_s"));
    // The table form prints the same figures.
    let out = twin()
        .current_dir(repo())
        .args(["plan", "scenes/paper.toml"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("3.75 cm") && text.contains("5.37 x 5.37 cm") && text.contains("6192"),
        "{text}"
    );
}

fn small_scene() -> String {
    common::scene_toml(
        "small",
        [0.2, 0.1],
        "",
        r#"[[objects]]
kind = "box"
name = "absorber"
center_m = [0.90, 0.0, 0.40]
size_m = [0.06, 0.3, 0.2]
material = "absorber"

[[objects]]
kind = "sphere"
name = "left"
center_m = [0.85, -0.05, 0.40]
radius_m = 0.02
material = "metal"

[[objects]]
kind = "link"
name = "rod"
from_m = [0.864, 0.02, 0.37]
to_m = [0.864, 0.02, 0.45]
radius_m = 0.005
material = "metal""#,
        "window = \"hann\"\nvoxel_m = 0.004",
    )
}

#[test]
fn run_writes_every_output_and_they_agree() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::write(dir.path(), "small.toml", &small_scene());
    let out_dir = dir.path().join("out");
    let out = twin()
        .args([
            "run",
            scene.to_str().unwrap(),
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
    for f in [
        "plan.json",
        "acquisition.json",
        "echoes.npy",
        "positions.npy",
        "truth_positions.npy",
        "image.npy",
        "image.json",
        "image.png",
        "metrics.json",
    ] {
        assert!(out_dir.join(f).is_file(), "missing {f}");
    }
    let plan: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("plan.json")).unwrap()).unwrap();
    let pulses = plan["pulses"].as_u64().unwrap() as usize;
    let (es, echoes) = npy::read::<radar_model::Complex32>(&out_dir.join("echoes.npy")).unwrap();
    assert_eq!(es[0], pulses);
    assert_eq!(echoes.len(), es[0] * es[1]);
    assert!(echoes.iter().all(|z| z.re.is_finite() && z.im.is_finite()));
    let (ps, pos) = npy::read::<f64>(&out_dir.join("positions.npy")).unwrap();
    assert_eq!(ps, vec![pulses, 3]);
    let (_, truth) = npy::read::<f64>(&out_dir.join("truth_positions.npy")).unwrap();
    assert_eq!(pos, truth, "the ideal rig measures the truth");
    // Positions lie on the aperture plane x = target x - R.
    assert!(pos.chunks(3).all(|p| (p[0] - 0.35).abs() < 1e-9));
    let meta: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("image.json")).unwrap()).unwrap();
    let (is, image) = npy::read::<f32>(&out_dir.join("image.npy")).unwrap();
    let shape: Vec<usize> = meta["shape"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(is, shape);
    assert_eq!(meta["axes"], serde_json::json!(["z", "y"]));
    assert_eq!(meta["fixed_m"]["x"].as_f64(), Some(0.85));
    assert_eq!(meta["origin_m"].as_array().unwrap().len(), 2);
    assert_eq!(meta["spacing_m"].as_array().unwrap().len(), 2);
    assert!(image.iter().all(|v| v.is_finite() && *v >= 0.0));
    // The brightest pixel sits near one of the objects, in image.json's coordinates.
    let (kmax, _) = image
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    let (r, c) = (kmax / shape[1], kmax % shape[1]);
    let z =
        meta["origin_m"][0].as_f64().unwrap() + r as f64 * meta["spacing_m"][0].as_f64().unwrap();
    let y =
        meta["origin_m"][1].as_f64().unwrap() + c as f64 * meta["spacing_m"][1].as_f64().unwrap();
    let near_left = ((y + 0.05).powi(2) + (z - 0.40).powi(2)).sqrt() < 0.02;
    let near_rod = (y - 0.02).abs() < 0.02 && (0.36..0.46).contains(&z);
    assert!(near_left || near_rod, "max at y={y} z={z}");
    let m: Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(
        m["objects"].as_array().unwrap().len(),
        2,
        "boxes are not metric objects"
    );
    let pair = &m["pairs"][0];
    for k in ["a", "b", "separation_m", "dip_db", "resolved"] {
        assert!(pair.get(k).is_some(), "pair lacks {k}");
    }
    assert!(m["entropy"].as_f64().unwrap() > 0.0);
    let png = std::fs::read(out_dir.join("image.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn same_seed_gives_identical_outputs_on_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::write(dir.path(), "small.toml", &small_scene());
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let o = dir.path().join(format!("out{threads}"));
        twin()
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "run",
                scene.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
                "--seed",
                "11",
            ])
            .assert()
            .success();
        outs.push(o);
    }
    for f in [
        "echoes.npy",
        "positions.npy",
        "image.npy",
        "metrics.json",
        "plan.json",
        "image.png",
    ] {
        let a = std::fs::read(outs[0].join(f)).unwrap();
        let b = std::fs::read(outs[1].join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // Another seed changes the noise.
    let o = dir.path().join("out3");
    twin()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
            "--seed",
            "12",
        ])
        .assert()
        .success();
    assert_ne!(
        std::fs::read(outs[0].join("echoes.npy")).unwrap(),
        std::fs::read(o.join("echoes.npy")).unwrap()
    );
}

#[test]
fn bad_input_exits_2_with_a_located_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let good = small_scene();
    let cases = [
        (
            "syntax",
            good.replace("name = \"small\"", "name = small\""),
            "small.toml:1:8: TOML syntax error",
        ),
        (
            "unknown key",
            good.replace("prf_hz = 12.0", "prf_hz = 12.0\nprf = 1"),
            "small.toml:8:1: radar.prf: unknown field",
        ),
        (
            "wrong type",
            good.replace("prf_hz = 12.0", "prf_hz = [12.0]"),
            "radar.prf_hz",
        ),
        (
            "negative",
            good.replace("radius_m = 0.02", "radius_m = -0.02"),
            "objects[1].radius_m: must be > 0",
        ),
        (
            "nan",
            good.replace("snr_db = 60.0", "snr_db = nan"),
            "radar.snr_db: must be a finite number",
        ),
        (
            "unlit",
            good.replace("[0.85, -0.05, 0.40]", "[0.85, -3.0, 0.40]"),
            "objects[1].center_m: `left` is inside the half-power beam of no pulse",
        ),
        (
            "behind",
            good.replace("[0.85, -0.05, 0.40]", "[0.2, -0.05, 0.40]"),
            "objects[1].center_m: `left` sits behind the radar",
        ),
        (
            "too fast",
            good.replace("accel_time_s = 0.5", "accel_time_s = 0.5\nspeed_mps = 1.0"),
            "acquisition.speed_mps: speed_mps = 1 m/s is above v_max",
        ),
    ];
    for (what, text, needle) in cases {
        let scene = common::write(dir.path(), "small.toml", &text);
        let out_dir = dir.path().join(format!("out-{}", what.replace(' ', "-")));
        for cmd in ["run", "plan"] {
            let mut args = vec![cmd, scene.to_str().unwrap()];
            if cmd == "run" {
                args.extend(["--out", out_dir.to_str().unwrap()]);
            }
            let out = twin().args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{what} ({cmd}): {err}");
            assert!(err.contains(needle), "{what} ({cmd}): {err}");
            assert!(err.contains("small.toml:"), "{what}: no file in {err}");
            assert!(!err.contains("panicked"), "{what}: {err}");
        }
        assert!(!out_dir.exists(), "{what}: output written");
    }
    // Nothing half-written: no staging folders left beside the outputs.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
        .collect();
    assert!(leftovers.is_empty());
    // A missing file is an input error too.
    let out = twin().args(["plan", "no/such.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.toml: cannot read"));
}

#[test]
fn a_failed_run_leaves_the_previous_outputs_alone() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::write(dir.path(), "small.toml", &small_scene());
    let out_dir = dir.path().join("out");
    let o = out_dir.to_str().unwrap();
    twin()
        .args(["run", scene.to_str().unwrap(), "--out", o])
        .assert()
        .success();
    let before = std::fs::read(out_dir.join("image.npy")).unwrap();
    let bad = common::write(
        dir.path(),
        "bad.toml",
        &small_scene().replace("snr_db = 60.0", "snr_db = nan"),
    );
    twin()
        .args(["run", bad.to_str().unwrap(), "--out", o])
        .assert()
        .code(2);
    assert_eq!(std::fs::read(out_dir.join("image.npy")).unwrap(), before);
    assert!(out_dir.join("metrics.json").is_file());
}

#[test]
fn run_refuses_to_replace_a_folder_it_did_not_write() {
    let dir = tempfile::tempdir().unwrap();
    let scene = common::write(dir.path(), "small.toml", &small_scene());
    let theirs = dir.path().join("precious");
    std::fs::create_dir(&theirs).unwrap();
    std::fs::write(theirs.join("thesis.tex"), "x").unwrap();
    let out = twin()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            theirs.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("was not written by twin"));
    assert!(theirs.join("thesis.tex").exists());
}

#[test]
fn bench_commands_print_their_figures() {
    let out = twin()
        .args([
            "bench", "imaging", "--voxels", "10,10,10", "--pulses", "50", "--bins", "64", "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["pixel_pulse_per_s"].as_f64().unwrap() > 0.0);
    let out = twin()
        .args([
            "bench",
            "imaging",
            "--algorithm",
            "rma",
            "--aperture",
            "8,8",
            "--bins",
            "64",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(j["voxels_per_s"].as_f64().unwrap() > 0.0);
    let out = twin()
        .args(["bench", "imaging", "--algorithm", "fft"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
