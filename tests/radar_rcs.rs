//! Pins `twin radar rcs` end to end through the real binary: the JSON shape
//! `{"frequency_hz": [..], "rcs_m2": [..]}`, the optical limit σ → π a² at high ka, the
//! readable table, bad arguments exiting 2 with a message naming the flag, and agreement
//! with an independent Mie code in numpy (a required peer, provisioned by
//! `common::peers`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::twin;
use serde_json::Value;
use std::f64::consts::{PI, TAU};

const C: f64 = 299_792_458.0;

/// Runs `twin radar rcs ... --json` and returns (frequencies, σ).
fn rcs(a: f64, f1: f64, f2: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let out = twin()
        .args([
            "radar",
            "rcs",
            "--sphere-radius-m",
            &a.to_string(),
            "--f-start-hz",
            &f1.to_string(),
            "--f-stop-hz",
            &f2.to_string(),
            "--points",
            &n.to_string(),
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
    let obj = j.as_object().unwrap();
    let mut keys: Vec<&String> = obj.keys().collect();
    keys.sort();
    assert_eq!(keys, ["frequency_hz", "rcs_m2"], "{j}");
    let list = |k: &str| -> Vec<f64> {
        j[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    (list("frequency_hz"), list("rcs_m2"))
}

#[test]
fn json_shape_and_optical_limit() {
    let (f, s) = rcs(0.5, 3e9, 10e9, 36);
    assert_eq!(f.len(), 36);
    assert_eq!(s.len(), 36);
    assert_eq!(f[0], 3e9);
    assert!((f[35] - 10e9).abs() < 1.0);
    assert!(f.windows(2).all(|w| (w[1] - w[0] - 0.2e9).abs() < 1.0));
    // σ → π a²: the ripple about it is the creeping wave's beat with the specular return,
    // of relative amplitude about 3.4 (ka/2)^{1/3} e^{-2.77 (ka/2)^{1/3}} (Fock's leading
    // mode, see radar-model's echo docs): ±0.08 dB at ka = 31, ±0.015 dB at ka = 63.
    let worst_db = |a: f64, s: &[f64]| {
        s.iter()
            .map(|s| (10.0 * (s / (PI * a * a)).log10()).abs())
            .fold(0.0, f64::max)
    };
    let near = worst_db(0.5, &s); // ka = 31-105
    let (_, s) = rcs(1.0, 3e9, 10e9, 36); // ka = 63-210
    let far = worst_db(1.0, &s);
    assert!(
        near < 0.1 && far < 0.03 && far < near,
        "{near} dB, {far} dB"
    );
    // Smaller sphere, ka = 3.1-10.5: the resonance ripple of about ±1 dB shows.
    let (_, s) = rcs(0.05, 3e9, 10e9, 141);
    let pa2 = PI * 0.05 * 0.05;
    let db: Vec<f64> = s.iter().map(|s| 10.0 * (s / pa2).log10()).collect();
    let (lo, hi) = db
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), d| (l.min(*d), h.max(*d)));
    assert!(
        lo < -1.0 && hi > 0.5 && hi < 2.0 && lo > -3.0,
        "ripple {lo} .. {hi} dB"
    );
}

#[test]
fn table_without_json() {
    let out = twin()
        .args([
            "radar",
            "rcs",
            "--sphere-radius-m",
            "0.025",
            "--f-start-hz",
            "6e9",
            "--f-stop-hz",
            "10e9",
            "--points",
            "5",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("a = 25.00 mm") && text.contains("σ/πa² (dB)"),
        "{text}"
    );
    // Header, column names and one line per frequency.
    assert_eq!(text.lines().count(), 2 + 5, "{text}");
    assert!(text.contains("10.0000"), "{text}");
}

#[test]
fn bad_arguments_exit_2_with_a_message() {
    let cases: [(&[&str], &str); 6] = [
        (&["-0.02", "3e9", "10e9", "8"], "--sphere-radius-m"),
        (&["0", "3e9", "10e9", "8"], "--sphere-radius-m"),
        (&["0.02", "-3e9", "10e9", "8"], "--f-start-hz"),
        (&["0.02", "10e9", "3e9", "8"], "--f-stop-hz"),
        (&["0.02", "3e9", "10e9", "1"], "--points"),
        (&["0.02", "3e9", "NaN", "8"], "--f-stop-hz"),
    ];
    for (v, flag) in cases {
        common::assert_refused(
            &[
                "radar",
                "rcs",
                "--sphere-radius-m",
                v[0],
                "--f-start-hz",
                v[1],
                "--f-stop-hz",
                v[2],
                "--points",
                v[3],
                "--json",
            ],
            flag,
        );
    }
    // A missing argument is clap's bad input, also 2.
    let out = twin()
        .args(["radar", "rcs", "--sphere-radius-m", "0.02"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Bohren & Huffman's BHMIE recurrences (upward, appendix A of their book) for a perfect
/// conductor, in numpy: an implementation independent of radar_model::mie (which recurs
/// downward). Prints σ/πa² for each frequency read from stdin.
const PY_MIE: &str = r#"
import sys, json
import numpy as np
d = json.load(sys.stdin)
a = d["a"]; out = []
for f in d["f"]:
    x = 2 * np.pi * f * a / 299792458.0
    nstop = int(x + 4.05 * x ** (1 / 3) + 2) + 8
    psi0, psi1 = np.cos(x), np.sin(x)
    chi0, chi1 = -np.sin(x), np.cos(x)
    xi1 = complex(psi1, -chi1)
    s = 0j
    for n in range(1, nstop + 1):
        psi = (2 * n - 1) * psi1 / x - psi0
        chi = (2 * n - 1) * chi1 / x - chi0
        xi = complex(psi, -chi)
        an = (n * psi / x - psi1) / (n * xi / x - xi1)
        bn = psi / xi
        s += (2 * n + 1) * (-1) ** n * (an - bn)
        psi0, psi1, chi0, chi1, xi1 = psi1, psi, chi1, chi, xi
    out.append(abs(s) ** 2 / x ** 2)
print(json.dumps(out))
"#;

#[test]
fn agrees_with_an_independent_mie_code_in_numpy() {
    let Some(peers) = common::peers::python(&["numpy"]) else {
        return;
    };
    for a in [0.02, 0.05, 0.1] {
        let (f, s) = rcs(a, 3e9, 10e9, 71);
        let input = serde_json::json!({ "a": a, "f": f });
        let out = common::peers::run_python(&peers.python, PY_MIE, &input);
        let mie: Vec<f64> = serde_json::from_slice(&out).unwrap();
        let pa2 = PI * a * a;
        let mut worst: f64 = 0.0;
        for ((f, s), m) in f.iter().zip(&s).zip(&mie) {
            let ka = TAU * f * a / C;
            let err = 10.0 * (s / pa2 / m).log10();
            // The model's stated accuracy per band (radar_model::echo docs, pinned against
            // radar_model::mie in radar-model/tests/forward_model.rs); below ka = 2 the
            // model is the series, so this independent code must agree to round-off.
            let bound = if ka < 2.0 {
                1e-3
            } else if ka < 3.0 {
                0.95
            } else if ka < 5.0 {
                0.4
            } else if ka < 8.0 {
                0.19
            } else {
                0.075
            };
            assert!(err.abs() < bound, "a {a} f {f} ka {ka}: {err} dB");
            worst = worst.max(err.abs());
        }
        eprintln!("a = {a} m: worst |model - numpy Mie| = {worst:.3} dB");
    }
}
