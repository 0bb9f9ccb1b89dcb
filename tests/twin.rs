//! Pins the physics twin end to end: `twin run scenes/suitcase.toml` runs the R17 in rapier
//! (the default rig when the scene has a [robot]), still resolves every object with the
//! default sensor noise, reports a non-zero pose error and the tracking error, and gives
//! bit-identical outputs with 1 and 2 rayon threads; the sensors sample on their own
//! clocks whatever the physics rate, and the pose error hardly depends on that rate;
//! `twin bench twin` splits its time into the arm and the replay over its recording.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ok, repo, small_robot_scene, twin, write};
use serde_json::Value;

#[test]
fn suitcase_through_the_twin_resolves_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let o = dir.path().join(format!("t{threads}"));
        let out = twin()
            .current_dir(repo())
            .env("RAYON_NUM_THREADS", threads)
            .args(["run", "scenes/suitcase.toml", "--out", o.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        outs.push(o);
    }
    let m: Value =
        serde_json::from_slice(&std::fs::read(outs[0].join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["rig"], "twin");
    for p in m["pairs"].as_array().unwrap() {
        assert_eq!(p["resolved"], Value::Bool(true), "{p}");
    }
    let pose = &m["pose"]["pose_error"];
    let rms = pose["rms_3d_m"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 0.005, "pose error RMS {rms} m");
    let track = m["pose"]["tracking_error"]["rms_3d_m"].as_f64().unwrap();
    assert!(track > 0.0 && track < 0.005, "tracking error RMS {track} m");
    // The imager was given the estimate, not the truth.
    assert_ne!(
        std::fs::read(outs[0].join("positions.npy")).unwrap(),
        std::fs::read(outs[0].join("truth_positions.npy")).unwrap()
    );
    for f in [
        "echoes.npy",
        "positions.npy",
        "truth_positions.npy",
        "image.npy",
        "metrics.json",
    ] {
        assert!(
            std::fs::read(outs[0].join(f)).unwrap() == std::fs::read(outs[1].join(f)).unwrap(),
            "{f} differs between 1 and 2 threads"
        );
    }
}

/// The IMU samples on its 200 Hz grid from the start of the settle and the encoders on
/// their 100 Hz grid, at 700 Hz physics (5 ms is 3.5 steps: every other IMU sample falls
/// inside a step and is interpolated) as at 1 kHz; the pose error (estimate − truth) then
/// depends on the physics rate only through the arm's motion. The tolerance: the
/// suitcase's pose error RMS moves by 7 % between 500 Hz and 1 kHz (BENCHMARKS.md,
/// physics rate).
#[test]
fn sensors_keep_their_own_clocks_whatever_the_physics_rate() {
    let mut pose_rms = Vec::new();
    for hz in [700.0, 1000.0] {
        let text = format!("{}\n[twin]\nphysics_hz = {hz}\n", small_robot_scene());
        let scene = sim_core::Scene::parse(&repo().join("small_robot.toml"), &text).unwrap();
        let p = sim_physics::execute(
            &scene,
            &sim_physics::SimOptions {
                rig: sim_physics::RigKind::Twin,
                ..Default::default()
            },
        )
        .unwrap();
        let robot = &p.robot.as_ref().unwrap().robot;
        let spec = sim_physics::TwinSpec::for_scene(robot, &scene).unwrap();
        let tel = p.acq.telemetry.as_ref().unwrap();
        let on_grid = |t: f64, rate: f64| {
            let n = (t + spec.settle_s) * rate;
            (n - n.round()).abs() < 1e-6
        };
        let mut imu_times = std::collections::BTreeSet::new();
        for s in &tel.samples {
            let imu = s
                .imu
                .expect("the IMU has sampled by the first telemetry sample");
            assert!(on_grid(imu.t_s, spec.imu.rate_hz), "IMU at {} s", imu.t_s);
            assert!(imu.t_s <= s.t_s + 1e-9);
            imu_times.insert(((imu.t_s + spec.settle_s) * spec.imu.rate_hz).round() as i64);
            // Telemetry (100 Hz) and encoder read-outs (100 Hz) share instants: the count
            // is that of the true angle then (no noise or latency by default).
            for (j, c) in s.encoder_counts.iter().enumerate() {
                let want = s.q_rad[j] * spec.encoders[j].counts_per_rev / std::f64::consts::TAU;
                let n = c.expect("read by the first telemetry sample") as f64;
                assert!(
                    (n - want).abs() <= 0.5 + 1e-9 * want.abs().max(1.0),
                    "joint {j}"
                );
            }
        }
        assert!(imu_times.len() > tel.samples.len() / 2);
        let rms = p.pose.pose_error.as_ref().unwrap().rms_3d_m;
        assert!(rms > 0.0 && rms.is_finite());
        pose_rms.push(rms);
    }
    let ratio = pose_rms[0] / pose_rms[1];
    assert!(
        (ratio - 1.0).abs() < 0.15,
        "pose error RMS {:?} m at 700 Hz and 1 kHz",
        pose_rms
    );
}

/// `twin bench twin --json` times the arm's simulation and the replay of the sensors,
/// estimator and echoes over its recording apart, and the whole (planning included) on its
/// own clock, so the parts fit inside the whole (no speed is pinned here: figures live in
/// BENCHMARKS.md).
#[test]
fn bench_twin_splits_the_arm_from_the_replay() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write(dir.path(), "small_robot.toml", &small_robot_scene());
    let out = twin()
        .args(["bench", "twin", scene.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    ok(&out);
    let b: Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = |k: &str| b[k].as_f64().unwrap_or_else(|| panic!("{k} in {b}"));
    assert!(f("arm_s") > 0.0 && f("replay_s") > 0.0);
    assert!(f("wall_s") >= f("arm_s") + f("replay_s"), "{b}");
    assert!(b["pulses"].as_u64().unwrap() > 0);
    assert_eq!(f("physics_hz"), 1000.0);
}
