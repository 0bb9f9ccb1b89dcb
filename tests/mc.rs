//! Pins `twin mc` (Monte-Carlo studies): the phase-centre validation study follows the
//! coherent-loss law exp(-(4πσ/λc)²) within 1 dB; a study's rows (wall time aside) are the
//! same with 1 and 2 threads, sharded and merged, and after resuming a cut-off study;
//! results.parquet holds the CSV's rows (pyarrow as the peer reader, provisioned by
//! `common::peers` and required); link-length errors raise the pose error and a payload
//! the tracking error of the twin; runs that share the arm (only sensor settings vary)
//! simulate it once and give the rows of runs made alone; a failed run is a row; bad input
//! exits 2 naming the key and the value.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{ok, twin, write};
use std::path::{Path, PathBuf};

/// A point target on an ideal rig, scanned slowly (0.03 m/s: 891 pulses, ~4x the
/// along-track Nyquist density) so that the ~200 pulses that see it average the injected
/// phase errors well.
fn point_scene(dir: &Path) -> PathBuf {
    let toml = common::scene_toml(
        "mc_point",
        [0.04, 0.04],
        "speed_mps = 0.03",
        common::POINT_AT_CENTER,
        "window = \"hann\"\nvoxel_m = 0.002",
    );
    write(dir, "point.toml", &toml)
}

/// The same target carried by the R17 twin (suitcase geometry, short scan).
fn robot_scene(dir: &Path) -> PathBuf {
    let toml = common::scene_toml(
        "mc_robot",
        [0.04, 0.04],
        "",
        common::POINT_AT_CENTER,
        r#"window = "hann"
voxel_m = 0.002

[robot]
base_m = [-0.27, 0.0, 0.19]
allowed_contacts = [["base_link", "robot_table"]]

[[obstacles]]
name = "robot_table"
center_m = [-0.27, 0.0, 0.095]
size_m = [0.30, 0.30, 0.19]"#,
    )
    // The common scene ramps in 0.5 s, too hard for the shoulder on this short scan.
    .replace("accel_time_s = 0.5", "accel_time_s = 1.0");
    write(dir, "robot.toml", &toml)
}

fn mc(args: &[&str], threads: &str) -> std::process::Output {
    twin()
        .env("RAYON_NUM_THREADS", threads)
        .arg("mc")
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap()
}

/// The table as (header, rows); each row is its fields without the last (`wall_s`, the
/// one measured column). None of these tests' rows holds a quoted comma.
fn rows(dir: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    assert_eq!(header.last().map(String::as_str), Some("wall_s"));
    let rows = lines
        .map(|l| {
            let mut f: Vec<String> = l.split(',').map(String::from).collect();
            assert_eq!(f.len(), header.len(), "{l}");
            f.pop();
            f
        })
        .collect();
    (header, rows)
}

fn col(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap()
}

const C: f64 = 299_792_458.0;

/// Validation study. Theory (sim_core::inject_phase_center_error docs): each measured phase
/// centre is off by e_k, i.i.d. N(0, σ²) per world axis; for a scatterer along the unit
/// line of sight u the two-way path error is 2 u·e_k (Tx and Rx legs, bistatic angle
/// ~9°: cos 4.6° = 0.997), u·e_k ~ N(0, σ²), so the phase error at λ has std
/// σ_φ = 4πσ/λ and the coherent sum keeps E[exp(jφ)] = exp(−σ_φ²/2) of its amplitude:
/// peak power gain exp(−(4πσ/λc)²), i.e. 10 log10 of that in dB (the column is
/// 20 log10 |G|, G the amplitude gain against the ideal noise-free image). Narrowband
/// at λc = c/8 GHz; across 6-10 GHz the exponent's mean over the band is 1 + (B/fc)²/12
/// = 1.02 times larger (< 0.4 dB at the largest σ checked).
///
/// Where the target is lost: the sum of N_eff independently phased pulses keeps an
/// incoherent residue of power (1 − e^{−σ_φ²})/N_eff, so the measured gain levels off at
/// the floor 1/N_eff. The floor is measured here at σ = 15 mm (σ_φ = 5 rad, fully
/// incoherent; ≈ −25 dB for this scan, N_eff ≈ 300); the law is checked for every σ whose
/// predicted loss stays 10 dB above the floor (there the residue moves the gain by
/// < 0.5 dB), and beyond, at σ = 10 mm, the gain must sit at the floor, far above the
/// law. Four runs per σ (independent draws) are averaged in amplitude.
#[test]
fn peak_gain_follows_the_coherent_loss_law_until_the_target_is_lost() {
    let dir = tempfile::tempdir().unwrap();
    let scene = point_scene(dir.path());
    let out = dir.path().join("study");
    let sigmas = [0.0, 0.001, 0.002, 0.003, 0.004, 0.005, 0.006, 0.010, 0.015];
    let list = sigmas.map(|s| s.to_string()).join(",");
    let runs = (4 * sigmas.len()).to_string();
    let o = mc(
        &[
            scene.to_str().unwrap(),
            "--rig",
            "ideal",
            "--runs",
            &runs,
            "--seed",
            "11",
            "--vary",
            &format!("errors.phase_center_sigma_m={list}"),
            "--out",
            out.to_str().unwrap(),
        ],
        "2",
    );
    ok(&o);
    let (h, r) = rows(&out);
    assert_eq!(r.len(), 4 * sigmas.len());
    let (ks, kg, kp) = (
        col(&h, "errors.phase_center_sigma_m"),
        col(&h, "peak_gain_db_mean"),
        col(&h, "pose_error_rms_m"),
    );
    // Each object has its own columns; with one object they are the aggregates.
    let (kgo, kpo) = (col(&h, "peak_gain_db.p"), col(&h, "position_error_m.p"));
    for x in &r {
        assert_eq!(x[kgo], x[kg], "per-object gain column");
        assert_eq!(x[kpo], x[col(&h, "position_error_max_m")]);
    }
    let lambda = C / 8e9;
    let gains = |s: f64| -> Vec<f64> {
        r.iter()
            .filter(|x| x[ks].parse::<f64>().unwrap() == s)
            .map(|x| x[kg].parse::<f64>().unwrap())
            .collect()
    };
    let mean_amp_db = |g: &[f64]| {
        20.0 * (g.iter().map(|d| 10f64.powf(d / 20.0)).sum::<f64>() / g.len() as f64).log10()
    };
    let g15 = gains(0.015);
    let floor_db =
        10.0 * (g15.iter().map(|d| 10f64.powf(d / 10.0)).sum::<f64>() / g15.len() as f64).log10();
    assert!(floor_db < -18.0, "incoherent floor {floor_db:.1} dB");
    let law = |s: f64| {
        10.0 * (-(4.0 * std::f64::consts::PI * s / lambda).powi(2))
            .exp()
            .log10()
    };
    let mut checked = 0;
    for s in sigmas {
        let g = gains(s);
        assert_eq!(g.len(), 4);
        let (got, want) = (mean_amp_db(&g), law(s));
        if want >= floor_db + 10.0 {
            assert!(
                (got - want).abs() < 1.0,
                "sigma {s} m: peak gain {got:.2} dB, theory {want:.2} dB (floor {floor_db:.1} dB)"
            );
            checked += 1;
        }
        // The injected error is the pose error: RMS of a 3-D N(0, σ² I) vector is √3 σ.
        for x in r.iter().filter(|x| x[ks].parse::<f64>().unwrap() == s) {
            let p: f64 = x[kp].parse().unwrap();
            assert!(
                (p - 3f64.sqrt() * s).abs() <= 0.1 * s + 1e-12,
                "pose RMS {p} for sigma {s}"
            );
        }
    }
    assert!(
        checked >= 6,
        "the law is checked from 0 to 5 mm at least ({checked} sigmas)"
    );
    let lost = mean_amp_db(&gains(0.010));
    assert!(
        lost > law(0.010) + 10.0 && (lost - floor_db).abs() < 3.0,
        "at 10 mm the target is lost: gain {lost:.1} dB at the floor {floor_db:.1} dB"
    );
    // The study's summary and plots are there, and parse.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["ok"], 4 * sigmas.len());
    let curve = summary["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["metric"] == "peak_gain_db_mean")
        .unwrap();
    assert_eq!(curve["points"].as_array().unwrap().len(), sigmas.len());
    let png = image::open(out.join("plot_peak_gain_db_mean.png")).unwrap();
    assert!(png.width() >= 800 && png.height() >= 500);
}

/// Determinism and bookkeeping: 1 vs 2 threads, 2 shards merged vs unsharded, a study cut
/// off mid-row and resumed; the Parquet table holds the same rows (pyarrow, when
/// installed: `.ci/run` installs it).
#[test]
fn rows_do_not_depend_on_threads_shards_or_resuming() {
    let dir = tempfile::tempdir().unwrap();
    let scene = point_scene(dir.path());
    let s = scene.to_str().unwrap();
    let study = |name: &str, extra: &[&str], threads: &str| -> PathBuf {
        let out = dir.path().join(name);
        let mut args = vec![
            s,
            "--rig",
            "ideal",
            "--runs",
            "6",
            "--vary",
            "errors.phase_center_sigma_m=0..0.004",
        ];
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        args.extend_from_slice(extra);
        ok(&mc(&args, threads));
        out
    };
    let one = study("t1", &[], "1");
    let two = study("t2", &[], "2");
    let (h, r1) = rows(&one);
    let (_, r2) = rows(&two);
    assert_eq!(r1.len(), 6);
    assert_eq!(r1, r2, "1 vs 2 threads");
    // Draws differ run to run.
    let ks = col(&h, "errors.phase_center_sigma_m");
    assert_ne!(r1[0][ks], r1[1][ks]);

    let a = study("s0", &["--shard", "0/2"], "2");
    let b = study("s1", &["--shard", "1/2"], "1");
    assert_eq!(rows(&a).1.len(), 3);
    let merged = dir.path().join("merged");
    let o = twin()
        .args(["mc", "merge"])
        .args([&a, &b])
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(rows(&merged).1, r1, "sharded and merged vs unsharded");

    // Cut a finished study after two rows and half of the third, then resume it.
    let cut = study("cut", &[], "2");
    let csv = cut.join("results.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let keep: Vec<&str> = text.lines().take(3).collect();
    let third = text.lines().nth(3).unwrap();
    std::fs::write(
        &csv,
        format!("{}\n{}", keep.join("\n"), &third[..third.len() / 2]),
    )
    .unwrap();
    let o = mc(
        &[
            s,
            "--rig",
            "ideal",
            "--runs",
            "6",
            "--vary",
            "errors.phase_center_sigma_m=0..0.004",
            "--out",
            cut.to_str().unwrap(),
            "--resume",
        ],
        "2",
    );
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("4 run now"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(rows(&cut).1, r1, "resumed vs uninterrupted");
    // Without --resume a study folder is not overwritten.
    let o = mc(&[s, "--rig", "ideal", "--out", cut.to_str().unwrap()], "1");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));

    // Parquet: the same rows, read by an independent reader.
    let py = r#"
import sys, csv, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1] + "/results.parquet").to_pydict()
rows = list(csv.DictReader(open(sys.argv[1] + "/results.csv")))
assert len(rows) == len(t["run"]), (len(rows), len(t["run"]))
for i, r in enumerate(rows):
    for k, v in r.items():
        p = t[k][i]
        if v == "":
            assert p is None or p == "", (k, i, p)
        elif isinstance(p, float):
            assert p == float(v), (k, i, p, v)
        elif isinstance(p, int):
            assert p == int(v), (k, i, p, v)
        else:
            assert p == v, (k, i, p, v)
print("ok", len(rows))
"#;
    if let Some(peers) = common::peers::python(&["pyarrow"]) {
        let o = std::process::Command::new(&peers.python)
            .args(["-c", py, merged.to_str().unwrap()])
            .output()
            .unwrap();
        ok(&o);
        assert!(String::from_utf8_lossy(&o.stdout).starts_with("ok "));
    }
}

/// The twin's new error sources act where they should: a 2 mm (σ) link-length calibration
/// error is unknown to the estimator, so it shows in the pose error (estimate − truth),
/// adding to the links' sag on their belts that motor-side encoders do not see (~0.6 mm,
/// tests/twin.rs) in quadrature; a 3 kg payload loads the steppers and the belts, so the
/// arm tracks the plan worse (truth − plan).
#[test]
fn link_calibration_raises_pose_error_and_payload_raises_tracking_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = robot_scene(dir.path());
    let out = dir.path().join("study");
    let o = mc(
        &[
            scene.to_str().unwrap(),
            "--vary",
            "twin.link_length_error_sigma_m=0,0.002",
            "--vary",
            "twin.payload_kg=0,3",
            "--out",
            out.to_str().unwrap(),
        ],
        "2",
    );
    ok(&o);
    let (h, r) = rows(&out);
    assert_eq!(r.len(), 4, "the grid: (0,0), (0,3), (2mm,0), (2mm,3)");
    let (kp, kt, ks) = (
        col(&h, "pose_error_rms_m"),
        col(&h, "tracking_error_rms_m"),
        col(&h, "status"),
    );
    let v = |i: usize, k: usize| -> f64 { r[i][k].parse().unwrap() };
    assert!(r.iter().all(|x| x[ks] == "ok"));
    let added = (v(2, kp).powi(2) - v(0, kp).powi(2)).max(0.0).sqrt();
    assert!(
        v(2, kp) > 2.0 * v(0, kp) && added > 5e-4,
        "pose error {} vs {}: a 2 mm calibration error adds > 0.5 mm",
        v(2, kp),
        v(0, kp)
    );
    assert!(
        v(1, kt) > 1.5 * v(0, kt),
        "tracking error {} vs {}",
        v(1, kt),
        v(0, kt)
    );
}

/// The twin's arm is simulated once per distinct arm: a study varying only sensor settings
/// shares one recording, a grid over the payload one per value, random payloads or
/// per-run link errors none. Sharing changes no row: each run of a shared study equals the
/// same run made alone (`--shard i/N` with one run per shard), with 2 threads.
#[test]
fn runs_that_share_the_arm_simulate_it_once_and_match_runs_made_alone() {
    let dir = tempfile::tempdir().unwrap();
    let scene = robot_scene(dir.path());
    let s = scene.to_str().unwrap();
    let shared = |vary: &[&str], runs: usize| -> usize {
        let vary: Vec<String> = vary.iter().map(|v| v.to_string()).collect();
        let study = sim_mc::Study::new(
            &scene,
            &vary,
            Some(runs),
            Some(3),
            sim_physics::RigKind::Auto,
        )
        .unwrap();
        let pending: Vec<usize> = (0..runs).collect();
        let p = study.prepare(&pending).unwrap();
        p.arm_cache.map_or(0, |c| c.len())
    };
    let sensors = [
        "sensors.imu.accel_noise_density_mps2_rthz=0.001,0.02",
        "twin.trigger_jitter_s=0..1e-4",
    ];
    assert_eq!(shared(&sensors, 4), 1);
    assert_eq!(shared(&["twin.payload_kg=0,2"], 4), 2);
    assert_eq!(shared(&["twin.payload_kg=0..2"], 4), 0);
    assert_eq!(shared(&["twin.link_length_error_sigma_m=0.001"], 4), 0);
    assert_eq!(shared(&sensors, 1), 0, "a lone run keeps nothing");

    let study = |name: &str, extra: &[&str]| -> (PathBuf, String) {
        let out = dir.path().join(name);
        let mut args = vec![s, "--runs", "4", "--seed", "3"];
        for v in sensors {
            args.extend_from_slice(&["--vary", v]);
        }
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        args.extend_from_slice(extra);
        let o = mc(&args, "2");
        ok(&o);
        (out, String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let (out, said) = study("together", &[]);
    assert!(said.contains("shared between runs: 1"), "{said}");
    let (h, together) = rows(&out);
    assert_eq!(together.len(), 4);
    let (ks, kr) = (col(&h, "status"), col(&h, "run"));
    assert!(together.iter().all(|r| r[ks] == "ok"), "{together:?}");
    for i in 0..4 {
        let shard = format!("{i}/4");
        let (out, said) = study(&format!("alone{i}"), &["--shard", &shard]);
        assert!(!said.contains("shared between runs"), "{said}");
        let (_, alone) = rows(&out);
        assert_eq!(alone.len(), 1);
        let run = together.iter().find(|r| r[kr] == i.to_string()).unwrap();
        assert_eq!(&alone[0], run, "run {i} shared vs alone");
    }
}

#[test]
fn a_failed_run_is_a_row_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let scene = point_scene(dir.path());
    let study =
        sim_mc::Study::new(&scene, &[], Some(1), Some(1), sim_physics::RigKind::Ideal).unwrap();
    let mut prepared = study.prepare(&[0]).unwrap();
    prepared.plan.pulse_list.clear();
    let row = study.run(0, &prepared);
    let schema = study.schema();
    let line = schema.line(&row);
    assert!(line.contains(",error,"), "{line}");
    assert!(line.contains("no pulses"), "{line}");
    assert_eq!(row.len(), schema.columns.len());
}

#[test]
fn list_keys_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let scene = point_scene(dir.path());
    let s = scene.to_str().unwrap();
    let o = mc(&[s, "--list-keys"], "1");
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    for key in [
        "sensors.imu.gyro_noise_density_radps_rthz",
        "sensors.imu.accel_bias_random_walk_mps3_rthz",
        "sensors.encoders.counts_per_rev",
        "twin.trigger_jitter_s",
        "twin.link_length_error_sigma_m",
        "twin.payload_kg",
        "errors.phase_center_sigma_m",
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{key} ")))
            .unwrap_or_else(|| panic!("{key} missing:\n{text}"));
        let f: Vec<&str> = line.split(' ').collect();
        assert_eq!(f.len(), 3, "KEY DEFAULT UNIT: {line}");
        assert!(f[1].parse::<f64>().is_ok(), "{line}");
    }
    assert!(text.contains("twin.trigger_jitter_s 5e-5 s"), "{text}");
    for (arg, want) in [
        (
            "sensors.encoders.noise_counts=1,-2",
            "sensors.encoders.noise_counts = -2",
        ),
        ("radar.snr_db=3", "radar.snr_db"),
        ("twin.payload_kg=2..1", "empty"),
    ] {
        let out = dir.path().join("bad");
        let o = mc(&[s, "--vary", arg, "--out", out.to_str().unwrap()], "1");
        assert_eq!(o.status.code(), Some(2), "{arg}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(want), "{arg}: {e}");
        assert!(!out.exists(), "nothing written for bad input");
    }
    let o = mc(&[s, "--shard", "2/2"], "1");
    assert_eq!(o.status.code(), Some(2));
}

/// A study killed (SIGKILL) while it runs, then resumed, has the rows of one that ran
/// through.
#[test]
fn a_killed_study_resumes_to_the_same_rows() {
    let dir = tempfile::tempdir().unwrap();
    let scene = robot_scene(dir.path());
    let args = |out: &Path| -> Vec<String> {
        [
            "mc",
            scene.to_str().unwrap(),
            "--runs",
            "10",
            "--vary",
            "twin.trigger_jitter_s=0..1e-4",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]
        .map(String::from)
        .to_vec()
    };
    let full = dir.path().join("full");
    ok(&twin().args(args(&full)).output().unwrap());
    let killed = dir.path().join("killed");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(args(&killed))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = killed.join("results.csv");
    let t0 = std::time::Instant::now();
    loop {
        let n = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if n >= 3 || t0.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // Complete rows (a killed writer may leave half a line).
    let before = std::fs::read_to_string(&csv).unwrap().matches('\n').count() - 1;
    assert!((2..10).contains(&before), "killed after {before} rows");
    let mut a = args(&killed);
    a.push("--resume".into());
    ok(&twin().args(a).output().unwrap());
    assert_eq!(rows(&killed).1, rows(&full).1);
}
