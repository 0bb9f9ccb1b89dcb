//! Pins `twin sensors imu`: it writes the CSV others use to check the IMU noise (columns
//! t_s, ax..gz), prints the settings, and the Allan deviation an independent peer (Python
//! allantools with numpy, provisioned by `common::peers` and required) computes from it
//! at τ = 1 s matches the printed settings: the gyro noise density within 10 %, and every
//! axis the IEEE 952 sum sqrt(N² + K²/3) within 10 %.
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
        let t = &spec[if i < 3 { "accel" } else { "gyro" }];
        let f = |k: &str| t[k].as_f64().unwrap();
        let k_gm = f("bias_instability") * (2.0 / f("bias_correlation_time_s")).sqrt();
        let want = (f("noise_density").powi(2)
            + (f("bias_random_walk").powi(2) + k_gm * k_gm) / 3.0)
            .sqrt();
        assert!(
            (a / want - 1.0).abs() < 0.10,
            "allantools axis {i}: {a} vs {want}"
        );
        if i >= 3 {
            let n = f("noise_density");
            assert!(
                (a / n - 1.0).abs() < 0.10,
                "allantools gyro {i}: {a} vs {n}"
            );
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
