//! Pins `twin sensors imu`: it writes the CSV others use to check the IMU noise (columns
//! t_s, ax..gz), prints the settings and their Allan theory, and the Allan deviation an
//! independent peer (Python allantools with numpy, provisioned by `common::peers` and
//! required) computes from it matches: at τ = 1 s the printed theory within 10 % on every
//! axis, and the defaults reproduce the ADIS16448 data sheet's Allan figures within 10 %.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::twin;
use serde_json::Value;

#[test]
fn imu_csv_and_settings() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("imu.csv");
    let out = twin()
        .args([
            "sensors",
            "imu",
            "--duration-s",
            "600",
            "--rate-hz",
            "100",
            "--seed",
            "3",
        ])
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let spec: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(spec["rate_hz"].as_f64(), Some(100.0));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t_s,ax,ay,az,gx,gy,gz"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 60_000);
    assert!(rows.iter().all(|r| r.len() == 7));
    // Stationary and level: gravity on +z. Over the first second the bias has walked by
    // about K·√1 s = 6e-3 m/s², the instability is 2.5e-3 and the mean of the white noise
    // 4e-3: 0.05 m/s² is over 5 σ.
    let mean_az = rows[..100].iter().map(|r| r[3]).sum::<f64>() / 100.0;
    assert!((mean_az - 9.80665).abs() < 0.05, "{mean_az}");

    // Peer check with allantools (overlapping ADEV, rate data).
    let Some(peers) = common::peers::python(&["numpy", "allantools"]) else {
        return;
    };
    let script = format!(
        "import numpy as np, allantools as at, json\n\
         d = np.loadtxt({:?}, delimiter=',', skiprows=1)\n\
         out = []\n\
         for c in range(1, 7):\n\
         \x20   t, ad, _, _ = at.oadev(d[:, c], rate=100.0, data_type='freq', taus=np.array([1.0]))\n\
         \x20   out.append(float(ad[0]))\n\
         print(json.dumps(out))\n",
        csv.to_str().unwrap()
    );
    let p = std::process::Command::new(&peers.python)
        .args(["-c", &script])
        .output()
        .unwrap();
    common::ok(&p);
    let ad: Vec<f64> = serde_json::from_slice(&p.stdout).unwrap();
    assert_eq!(ad.len(), 6, "one Allan deviation per axis");
    for (i, a) in ad.iter().enumerate() {
        let triad = if i < 3 { "accel" } else { "gyro" };
        let want = spec["allan_deviation"][triad]["at_1_s"].as_f64().unwrap();
        assert!(
            (a / want - 1.0).abs() < 0.10,
            "allantools axis {i}: {a} vs {want}"
        );
        if i >= 3 {
            let n = spec[triad]["noise_density"].as_f64().unwrap();
            assert!(
                (a / n - 1.0).abs() < 0.10,
                "allantools gyro {i}: {a} vs {n}"
            );
        }
    }
}

/// The ADIS16448 data sheet (Analog Devices, Rev. C): gyro angle random walk 0.66 °/√h and
/// in-run bias stability 14.5 °/h; accelerometer velocity random walk 0.11 m/s/√h and
/// in-run bias stability 0.25 mg. In SI: N (U/√Hz) and B (U).
const ADIS16448: [(&str, f64, f64); 2] = [
    ("accel", 0.11 / 60.0, 0.25e-3 * 9.80665),
    (
        "gyro",
        0.66 / 60.0 * std::f64::consts::PI / 180.0,
        14.5 / 3600.0 * std::f64::consts::PI / 180.0,
    ),
];

/// Record `duration_s` at `rate_hz` with the default settings and let allantools compute
/// the overlapping Allan deviation at `taus`, the three axes of each triad averaged in
/// variance: `[accel, gyro]` rows of one deviation per τ.
fn allantools_by_triad(
    dir: &std::path::Path,
    duration_s: f64,
    rate_hz: f64,
    taus: &[f64],
) -> Vec<Vec<f64>> {
    let csv = dir.join(format!("imu-{rate_hz}.csv"));
    let out = twin()
        .args(["sensors", "imu", "--seed", "4"])
        .args([
            "--duration-s",
            &duration_s.to_string(),
            "--rate-hz",
            &rate_hz.to_string(),
        ])
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    common::ok(&out);
    let peers = common::peers::python(&["numpy", "allantools"]).expect("the allantools peer");
    let code = "import numpy as np, allantools as at, json, sys\n\
         a = json.load(sys.stdin)\n\
         d = np.loadtxt(a['csv'], delimiter=',', skiprows=1)\n\
         taus = np.array(a['taus'])\n\
         out = []\n\
         for cols in ([1, 2, 3], [4, 5, 6]):\n\
         \x20   v = [at.oadev(d[:, c], rate=a['rate'], data_type='freq', taus=taus)[1] ** 2 for c in cols]\n\
         \x20   out.append([float(x) for x in np.sqrt(np.mean(v, axis=0))])\n\
         print(json.dumps(out))\n";
    let input = serde_json::json!({ "csv": csv, "taus": taus, "rate": rate_hz });
    serde_json::from_slice(&common::peers::run_python(&peers.python, code, &input)).unwrap()
}

#[test]
fn default_imu_reproduces_the_adis16448_data_sheet() {
    let dir = tempfile::tempdir().unwrap();
    // Random walks: the data sheet's N is the −½-slope line read at τ = 1 s (IEEE 952,
    // §C.1), fitted here at τ = 0.05 s where white noise is over 99 % of the variance. The
    // curve itself at 1 s is N only where the floor is far below it: the gyro's (4.5 %
    // above N); the accelerometer's floor (0.25 mg) is above its N·1 s^-½ (0.187 mg).
    let short = allantools_by_triad(dir.path(), 600.0, 200.0, &[0.05, 1.0]);
    // Bias stability: the minimum over octaves 1 s … 2048 s of a 10⁵ s record, where every
    // estimate rests on at least 48 independent clusters (±10 % at 1σ for the last, far
    // less averaged over 3 axes and overlaps); the floor spans ~40 s to 8000 s. Longer
    // octaves, from a dozen clusters, would bias the minimum low (seen: −7.6 % at 8192 s).
    let taus: Vec<f64> = (0..12).map(|k| 2f64.powi(k)).collect();
    let long = allantools_by_triad(dir.path(), 1e5, 2.0, &taus);
    for (i, (triad, n, b)) in ADIS16448.iter().enumerate() {
        let n_got = short[i][0] * 0.05f64.sqrt();
        let b_got = long[i].iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!(
            "{triad}: N {n_got:.4e} vs {n:.4e}, minimum {b_got:.4e} vs {b:.4e}, σ(1 s) {:.4e}",
            short[i][1]
        );
        assert!(
            (n_got / n - 1.0).abs() < 0.10,
            "{triad} random walk {n_got} vs {n}"
        );
        assert!(
            (b_got / b - 1.0).abs() < 0.10,
            "{triad} bias stability {b_got} vs {b}"
        );
        if *triad == "gyro" {
            let a1 = short[i][1];
            assert!((a1 / n - 1.0).abs() < 0.10, "gyro σ(1 s) {a1} vs {n}");
        }
    }
}

#[test]
fn bad_imu_arguments_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("imu.csv");
    for args in [
        vec!["--duration-s=-1"],
        vec!["--duration-s", "1", "--rate-hz", "0"],
        vec!["--duration-s", "nan"],
    ] {
        let out = twin()
            .args(["sensors", "imu"])
            .args(&args)
            .arg("--out")
            .arg(&csv)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("must be > 0"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
}
