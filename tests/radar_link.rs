//! Pins `twin radar rcs --link-radius-m A --link-length-m L` end to end against the exact
//! 2-D series of a conducting cylinder computed with scipy's Bessel functions (a required
//! peer, provisioned by `common::peers`): the broadside RCS with E along (TM) and across (TE)
//! the rod, and their phase difference, over the band; the link's and a box's tables; bad
//! arguments (a box's edges, an aspect) exit 2.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::twin;
use serde_json::Value;

/// `twin radar rcs --link-radius-m a --link-length-m l ... --json`.
fn link_rcs(a: f64, l: f64, f1: f64, f2: f64, n: usize) -> Value {
    let out = twin()
        .args(["radar", "rcs", "--link-radius-m", &a.to_string()])
        .args(["--link-length-m", &l.to_string()])
        .args([
            "--f-start-hz",
            &f1.to_string(),
            "--f-stop-hz",
            &f2.to_string(),
        ])
        .args(["--points", &n.to_string(), "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn list(j: &Value, k: &str) -> Vec<f64> {
    j[k].as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The infinite PEC cylinder's backscatter (Balanis 1989 ch. 11; Ruck et al. 1970 ch. 4) with
/// scipy: S_TM = Σ ε_n (−1)^n J_n/H_n⁽²⁾, S_TE the same with J_n', H_n⁽²⁾' (scipy's jvp,
/// h2vp), echo width σ_2D = (4/k)|S|², times the far-field finite-length factor 2L²/λ at
/// broadside (Knott, Shaeffer & Tuley 1993 ch. 5). The co-polar phase of the E fields,
/// arg(E_TE/E_TM) = arg(−S_TE/S_TM) (the TE series scatters H, whose backscattered E is
/// reversed relative to TM's). Reads {"a", "l", "f"}; prints [σ_TM], [σ_TE], [phase].
const PY_CYLINDER: &str = r#"
import sys, json
import numpy as np
from scipy.special import jv, jvp, hankel2, h2vp
d = json.load(sys.stdin)
a, l = d["a"], d["l"]
tm, te, ph = [], [], []
for f in d["f"]:
    k = 2 * np.pi * f / 299792458.0
    x = k * a
    n = np.arange(0, int(x + 4 * x ** (1 / 3) + 20))
    e = np.where(n == 0, 1.0, 2.0) * (-1.0) ** n
    s_tm = np.sum(e * jv(n, x) / hankel2(n, x))
    s_te = np.sum(e * jvp(n, x) / h2vp(n, x))
    lam = 2 * np.pi / k
    tm.append(4 / k * abs(s_tm) ** 2 * 2 * l * l / lam)
    te.append(4 / k * abs(s_te) ** 2 * 2 * l * l / lam)
    ph.append(float(np.angle(-s_te / s_tm)))
print(json.dumps([tm, te, ph]))
"#;

// Rods from a thin wire to a thick bar (ka 0.06 to 8): the model is physical optics along the
// rod times the exact series (radar_model::cylinder), so at broadside in the far field it
// must be the series times 2L²/λ. Bounds: the factors' knot interpolation, 1e-4 of the
// factor (radar_model::echo's band-fill test), is 0.0009 dB and 1e-4 rad; the element sum's
// far-field residual at 200 L²/λ is smaller and the f64 echo ratio exact. Measured: 1e-4 dB. The figures of the suitcase's 12 mm links at 8 GHz
// from this series: TE/TM = −0.56 dB, 32°.
#[test]
fn agrees_with_the_exact_cylinder_series_in_scipy() {
    let Some(peers) = common::peers::python(&["numpy", "scipy"]) else {
        return;
    };
    for (a, l) in [(0.001, 0.1), (0.006, 0.1), (0.02, 0.2), (0.04, 0.3)] {
        let j = link_rcs(a, l, 3e9, 10e9, 57);
        let f = list(&j, "frequency_hz");
        let input = serde_json::json!({ "a": a, "l": l, "f": f });
        let out = common::peers::run_python(&peers.python, PY_CYLINDER, &input);
        let peer: [Vec<f64>; 3] = serde_json::from_slice(&out).unwrap();
        let (tm, te, ph) = (
            list(&j, "rcs_tm_m2"),
            list(&j, "rcs_te_m2"),
            list(&j, "phase_te_minus_tm_rad"),
        );
        let (mut worst_db, mut worst_deg): (f64, f64) = (0.0, 0.0);
        for i in 0..f.len() {
            let d_tm = 10.0 * (tm[i] / peer[0][i]).log10();
            let d_te = 10.0 * (te[i] / peer[1][i]).log10();
            let d_ph = (ph[i] - peer[2][i] + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            assert!(
                d_tm.abs() < 1e-3 && d_te.abs() < 1e-3 && d_ph.abs() < 1e-4,
                "a {a} f {}: TM {d_tm:+.3} dB, TE {d_te:+.3} dB, phase {:+.2}°",
                f[i],
                d_ph.to_degrees()
            );
            worst_db = worst_db.max(d_tm.abs()).max(d_te.abs());
            worst_deg = worst_deg.max(d_ph.abs().to_degrees());
        }
        eprintln!("a = {a} m: worst |model − scipy| {worst_db:.4} dB, {worst_deg:.3}°");
    }
}

#[test]
fn table_and_bad_arguments() {
    let out = twin()
        .args([
            "radar",
            "rcs",
            "--link-radius-m",
            "0.006",
            "--link-length-m",
            "0.1",
        ])
        .args([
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
        text.contains("a = 6.00 mm") && text.contains("TE/TM (dB)"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 2 + 5, "{text}");
    let out = twin()
        .args(["radar", "rcs", "--box-m", "0.001", "0.05", "0.05"])
        .args(["--aspect-deg", "20", "--f-start-hz", "6e9"])
        .args(["--f-stop-hz", "10e9", "--points", "5"])
        .output()
        .unwrap();
    common::ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("20° off its normal") && text.contains("H/V (dB)"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 2 + 5, "{text}");
    for (args, needle) in [
        (
            &["--link-radius-m", "-0.006", "--link-length-m", "0.1"][..],
            "--link-radius-m",
        ),
        (
            &["--link-radius-m", "0.006", "--link-length-m", "0"][..],
            "--link-length-m",
        ),
        // A link needs its length; one object at a time.
        (&["--link-radius-m", "0.006"][..], "--link-length-m"),
        (
            &[
                "--sphere-radius-m",
                "0.02",
                "--link-radius-m",
                "0.006",
                "--link-length-m",
                "0.1",
            ][..],
            "--sphere-radius-m",
        ),
        // A box takes three edges, each > 0; an aspect is |θ| < 90° and not a sphere's.
        (&["--box-m", "0.001", "0.05"][..], "--box-m"),
        (&["--box-m", "0.001", "0", "0.05"][..], "--box-m"),
        (
            &["--box-m", "0.001", "0.05", "0.05", "--aspect-deg", "90"][..],
            "--aspect-deg",
        ),
        (
            &[
                "--link-radius-m",
                "0.006",
                "--link-length-m",
                "0.1",
                "--aspect-deg",
                "nan",
            ][..],
            "--aspect-deg",
        ),
        (
            &["--sphere-radius-m", "0.02", "--aspect-deg", "5"][..],
            "--aspect-deg",
        ),
        (
            &[
                "--box-m",
                "0.001",
                "0.05",
                "0.05",
                "--link-radius-m",
                "0.006",
                "--link-length-m",
                "0.1",
            ][..],
            "--box-m",
        ),
    ] {
        let band = [
            "--f-start-hz",
            "6e9",
            "--f-stop-hz",
            "10e9",
            "--points",
            "5",
        ];
        let all: Vec<&str> = ["radar", "rcs"]
            .iter()
            .chain(args)
            .chain(&band)
            .copied()
            .collect();
        common::assert_refused(&all, needle);
    }
}
