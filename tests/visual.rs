//! Pins the visual log (issue 5): `twin run` writes `run.rrd` into the output folder that
//! the Rerun 0.36.3 CLI verifies and that holds the arm, scene, paths, beam, telemetry,
//! echoes, images and text on the `sim_time` and `pulse` timelines; `--no-rrd` writes none;
//! a bad `--connect` URL is refused and leaves no output folder; the recording's content is
//! the same whatever the thread count (`rerun rrd compare`). Also pins the twin's
//! telemetry against the sensor models it samples.
//!
//! The recording checks need the `rerun` CLI of rerun-sdk 0.36.3, which `common::peers`
//! provisions. Without it they fail, unless `TWIN_SKIP_PEERS` names `rerun` (or is 1).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{repo, small_robot_scene, twin, write};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// The `rerun` CLI 0.36.3 of the test peers, or `None` when `TWIN_SKIP_PEERS` opts out
/// (else a failing test saying what is missing).
fn rerun_cli() -> Option<&'static Path> {
    common::peers::python(&["rerun"]).map(|p| p.rerun.as_path())
}

/// Rows per entity path in `rerun rrd print` output (summed over chunks).
fn rows_per_entity(print: &str) -> BTreeMap<String, usize> {
    let mut rows = BTreeMap::new();
    for line in print.lines().filter(|l| l.starts_with("Chunk(")) {
        // "Chunk(id) with N rows (S) - /entity - data columns: [...]"
        let n: usize = line
            .split(" with ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap();
        let entity = line.split(" - ").nth(1).unwrap().to_string();
        *rows.entry(entity).or_insert(0) += n;
    }
    rows
}

fn run_small(dir: &Path, extra: &[&str]) -> std::process::Output {
    let scene = write(dir, "small_robot.toml", &small_robot_scene());
    let out = dir.join("out");
    twin()
        .current_dir(repo())
        .args(["run", scene.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn run_rrd_verifies_and_holds_every_view() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_small(dir.path(), &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rrd = dir.path().join("out").join("run.rrd");
    assert!(rrd.metadata().unwrap().len() > 0, "no run.rrd");
    let Some(cli) = rerun_cli() else { return };

    let v = Command::new(cli)
        .args(["rrd", "verify"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(
        v.status.success(),
        "rerun rrd verify failed:\n{}{}",
        String::from_utf8_lossy(&v.stdout),
        String::from_utf8_lossy(&v.stderr)
    );

    let p = Command::new(cli)
        .args(["rrd", "print"])
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    let text = String::from_utf8_lossy(&p.stdout);
    let rows = rows_per_entity(&text);

    // What the run had, from its own files.
    let acq: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/acquisition.json")).unwrap())
            .unwrap();
    let pulses = acq["pulses"].as_u64().unwrap() as usize;
    let robot = planner::Robot::from_urdf_file(repo().join("robots/r17/r17.urdf")).unwrap();

    let mut expected: Vec<String> = [
        "/world",
        "/world/scene/objects/ball",
        "/world/scene/objects/rod",
        "/world/scene/obstacles/robot_table",
        "/world/paths/planned",
        "/world/paths/true",
        "/world/paths/estimated",
        "/world/head/planned",
        "/world/head/true",
        "/world/head/estimated",
        "/world/beam",
        "/world/image",
        "/world/objects",
        "/telemetry/q",
        "/telemetry/belt_windup",
        "/telemetry/q_cmd",
        "/telemetry/tracking_error",
        "/telemetry/steps",
        "/telemetry/encoder_counts",
        "/telemetry/imu/accel",
        "/telemetry/imu/gyro",
        "/pulses/pose_error",
        "/pulses/tracking_error",
        "/radar/echoes",
        "/radar/echoes/cursor",
        "/radar/range_profile",
        "/image/main",
        "/image/main/objects",
        "/text/plan",
        "/text/metrics",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for l in &robot.links {
        expected.push(format!("/world/robot/{}", l.name));
    }
    let missing: Vec<&String> = expected.iter().filter(|e| !rows.contains_key(*e)).collect();
    assert!(
        missing.is_empty(),
        "missing entities {missing:?}\nfound {:?}",
        rows.keys()
    );
    // Every link with a visual in the URDF has its shape logged.
    for l in robot.links.iter().filter(|l| !l.visuals.is_empty()) {
        let e = format!("/world/robot/{}/visual_0", l.name);
        assert!(rows.contains_key(&e), "no visual for {}", l.name);
    }

    // One row per pulse for the per-pulse entities (plus the static style row where one is
    // logged).
    for (e, style) in [
        ("/world/head/true", 1),
        ("/world/beam", 1),
        ("/pulses/pose_error", 1),
        ("/radar/range_profile", 1),
    ] {
        assert_eq!(rows[e], pulses + style, "{e}");
    }
    // The twin's telemetry at 100 Hz over the settle (0.5 s), the observation and 0.1 s.
    let plan: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/plan.json")).unwrap()).unwrap();
    let t_total = plan["observation_time_s"].as_f64().unwrap() + 0.1 + 0.5;
    let q_rows = rows["/telemetry/q"] - 1;
    assert!(
        (q_rows as f64 - 100.0 * t_total).abs() <= 2.0,
        "{q_rows} telemetry rows for {t_total} s"
    );

    // Both timelines are on the temporal chunks.
    let vv = Command::new(cli)
        .args(["rrd", "print", "-vv", "--entity", "/telemetry/q"])
        .arg(&rrd)
        .output()
        .unwrap();
    let headers = String::from_utf8_lossy(&vv.stdout);
    for timeline in ["sim_time", "pulse"] {
        assert!(
            headers.contains(timeline),
            "no {timeline} timeline:\n{headers}"
        );
    }
    // The blueprint is in the file.
    assert!(text.contains("Blueprint"), "no blueprint store");
}

/// `rerun rrd compare --unordered a b` (the Rerun CLI's own content comparison: it ignores row
/// and chunk ids, `log_time` and the order of chunks, which the SDK's batcher decides).
fn rrd_compare(rerun: &Path, a: &Path, b: &Path) -> std::process::Output {
    Command::new(rerun)
        .args(["rrd", "compare", "--unordered"])
        .arg(a)
        .arg(b)
        .output()
        .unwrap()
}

#[test]
fn run_rrd_content_does_not_depend_on_the_thread_count() {
    let Some(rerun) = rerun_cli() else { return };
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, threads: &str, seed: &str| {
        let d = dir.path().join(name);
        std::fs::create_dir(&d).unwrap();
        let scene = write(&d, "small_robot.toml", &small_robot_scene());
        let out = twin()
            .current_dir(repo())
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "run",
                scene.to_str().unwrap(),
                "--quiet",
                "--seed",
                seed,
                "--out",
            ])
            .arg(d.join("out"))
            .output()
            .unwrap();
        common::ok(&out);
        d.join("out/run.rrd")
    };
    let one = run("one", "1", "7");
    let two = run("two", "2", "7");
    let same = rrd_compare(rerun, &one, &two);
    assert!(
        same.status.success(),
        "run.rrd differs between 1 and 2 threads:\n{}",
        String::from_utf8_lossy(&same.stderr)
    );
    // The comparison can fail: another seed gives other noise, so other echoes.
    let other = run("other", "2", "8");
    assert!(
        !rrd_compare(rerun, &one, &other).status.success(),
        "rerun rrd compare found runs with seeds 7 and 8 equal"
    );
}

#[test]
fn no_rrd_writes_none_and_a_bad_url_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = run_small(dir.path(), &["--no-rrd"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let o = dir.path().join("out");
    assert!(o.join("image.npy").exists() && !o.join("run.rrd").exists());

    let dir = tempfile::tempdir().unwrap();
    let out = run_small(dir.path(), &["--connect", "http://127.0.0.1:1/not-a-proxy"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("rerun"), "{err}");
    assert!(
        !dir.path().join("out").exists(),
        "a failed run left its folder"
    );
}

#[test]
fn twin_telemetry_samples_the_sensor_models() {
    let scene =
        sim_core::Scene::parse(&repo().join("small_robot.toml"), &small_robot_scene()).unwrap();
    let opts = sim_physics::SimOptions {
        rig: sim_physics::RigKind::Twin,
        ..Default::default()
    };
    let p = sim_physics::execute(&scene, &opts).unwrap();
    let tel = p
        .acq
        .telemetry
        .as_ref()
        .expect("the twin records telemetry");
    assert_eq!(tel.rate_hz, sim_physics::TELEMETRY_HZ);
    assert_eq!(tel.joint_names.len(), 6);
    let robot = &p.robot.as_ref().unwrap().robot;
    let spec = sim_physics::TwinSpec::for_scene(robot, &scene).unwrap();
    // Samples every 1/100 s from the start of the settle on, the first 1/100 s in.
    let dt = 1.0 / tel.rate_hz;
    for w in tel.samples.windows(2) {
        let step = w[1].t_s - w[0].t_s;
        assert!(
            (step - dt).abs() <= 1e-9 * w[1].t_s.abs().max(1.0),
            "{step}"
        );
    }
    assert!((tel.samples[0].t_s + spec.settle_s - dt).abs() < 1e-12);
    for s in &tel.samples {
        for j in 0..6 {
            // The drive pulses to round(q_cmd / step) every physics step (sim_physics::stepper).
            let step = spec.steppers[j].step_angle_joint_rad();
            let e = s.steps[j] as f64 * step - s.q_cmd_rad[j];
            assert!(e.abs() <= 0.5 * step * (1.0 + 1e-9), "joint {j}: {e} rad");
            // Encoders read at the same instant (their 100 Hz clock starts with the
            // settle too), with no noise or latency by default: the count is
            // round(θ CPR / 2π) of the true rotor angle θ in joint units (motor-side
            // encoders on the default two-mass drive trains; sim_core::sensors::encoder).
            let cpr = spec.encoders[j].counts_per_rev;
            // (The encoder interpolates its history, exact to a few ulps.)
            let c = s.motor_q_rad[j] * cpr / std::f64::consts::TAU;
            let n = s.encoder_counts[j].expect("read at every sample") as f64;
            assert!(
                (n - c).abs() <= 0.5 + 1e-9 * c.abs().max(1.0),
                "joint {j} at {} s: {n} counts for {c}",
                s.t_s
            );
            // The arm follows within a fraction of a degree.
            assert!((s.q_cmd_rad[j] - s.q_rad[j]).abs() < 0.01, "joint {j} lags");
        }
    }
    // The IMU: at rest during the settle it measures gravity, 9.81 m/s² (± its noise:
    // ADIS16448-class white noise ~0.2 m/s² per sample at 200 Hz, turn-on bias ~0.2 m/s²).
    let rest: Vec<_> = tel.samples.iter().filter(|s| s.t_s < -0.1).collect();
    // (The IMU samples at 200 Hz from the start of the settle: twice before the first.)
    assert!(rest.iter().all(|s| s.imu.is_some()));
    let g = sim_core::sensors::imu::STANDARD_GRAVITY_MPS2;
    let mean: f64 = rest
        .iter()
        .map(|s| s.imu.unwrap().accel_B.norm())
        .sum::<f64>()
        / rest.len() as f64;
    assert!((mean - g).abs() < 0.5, "|a| at rest {mean} m/s²");

    // The ideal rig has no arm model, so no telemetry.
    let ideal = sim_physics::execute(
        &scene,
        &sim_physics::SimOptions {
            rig: sim_physics::RigKind::Ideal,
            ..opts
        },
    )
    .unwrap();
    assert!(ideal.acq.telemetry.is_none());
}
