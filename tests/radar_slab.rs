//! Pins `twin radar slab` (the slab coefficients the model's walls and shells use) end to end
//! against an independent numpy code, the characteristic-matrix method of thin films (Born &
//! Wolf, *Principles of Optics*, §1.6.2), at oblique incidence, with loss, for both
//! polarisations; the table; bad arguments exit 2.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::twin;
use serde_json::Value;

fn slab(eps: f64, tan_d: f64, d: f64, deg: f64) -> Value {
    let out = twin()
        .args(["radar", "slab", "--permittivity", &eps.to_string()])
        .args(["--loss-tangent", &tan_d.to_string()])
        .args(["--thickness-m", &d.to_string()])
        .args(["--incidence-deg", &deg.to_string()])
        .args([
            "--f-start-hz",
            "1e9",
            "--f-stop-hz",
            "12e9",
            "--points",
            "45",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The characteristic matrix of a homogeneous film (Born & Wolf §1.6.2-1.6.3), written for
/// e^{+jωt} (B&W's e^{−iωt} conjugated): with β = k0 n d cos θ_t and p = n cos θ_t (TE) or
/// q = cos θ_t / n (TM), M = [[cos β, j sin β / p], [j p sin β, cos β]]; with air on both
/// sides (p_0 = q_0 = cos θ_i), r = ((m11 + m12 p0) p0 − (m21 + m22 p0)) / D and
/// t = 2 p0 / D, D = (m11 + m12 p0) p0 + (m21 + m22 p0). With q, B&W's TM r is in their
/// Fresnel sign convention (1.5.21: +(n−1)/(n+1) at normal incidence), the one of
/// radar_model::media. Reads {"eps", "tan", "d", "deg", "f"}; prints
/// [[r_te], [r_tm], [t_te], [t_tm]] as [re, im] pairs.
const PY_SLAB: &str = r#"
import sys, json
import numpy as np
d = json.load(sys.stdin)
n = np.sqrt(complex(d["eps"], -d["eps"] * d["tan"]))
th = np.radians(d["deg"])
ci, si = np.cos(th), np.sin(th)
ct = np.sqrt(1 - (si / n) ** 2)
if (n * ct).imag > 0:
    ct = -ct
out = [[], [], [], []]
for f in d["f"]:
    k0 = 2 * np.pi * f / 299792458.0
    beta = k0 * n * d["d"] * ct
    for pol in ("te", "tm"):
        p = n * ct if pol == "te" else ct / n
        p0 = ci
        m11, m12, m21, m22 = np.cos(beta), 1j * np.sin(beta) / p, 1j * p * np.sin(beta), np.cos(beta)
        den = (m11 + m12 * p0) * p0 + (m21 + m22 * p0)
        r = ((m11 + m12 * p0) * p0 - (m21 + m22 * p0)) / den
        t = 2 * p0 / den
        i = 0 if pol == "te" else 1
        out[i].append([r.real, r.imag]); out[i + 2].append([t.real, t.imag])
print(json.dumps(out))
"#;

// A 6 cm brick-like wall (ε_r 4, tan δ 0.02) and a 3 mm lossy plastic shell wall, from normal
// incidence through Brewster's angle (63.4° for ε_r = 4) to grazing 80°, 1-12 GHz. The model's
// Airy sum and the matrix method are two exact forms of the same boundary-value problem, so
// they agree to rounding: 1e-12.
#[test]
fn agrees_with_the_characteristic_matrix_method_in_numpy() {
    let Some(peers) = common::peers::python(&["numpy"]) else {
        return;
    };
    let brewster = 2f64.atan().to_degrees();
    for (eps, tan_d, d) in [(4.0, 0.02, 0.06), (2.8, 0.01, 0.003)] {
        for deg in [0.0, 30.0, brewster, 80.0] {
            let j = slab(eps, tan_d, d, deg);
            let f: Vec<f64> = j["frequency_hz"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let input = serde_json::json!({"eps": eps, "tan": tan_d, "d": d, "deg": deg, "f": f});
            let out = common::peers::run_python(&peers.python, PY_SLAB, &input);
            let peer: [Vec<[f64; 2]>; 4] = serde_json::from_slice(&out).unwrap();
            for (k, key) in ["r_te", "r_tm", "t_te", "t_tm"].iter().enumerate() {
                let ours: Vec<[f64; 2]> = serde_json::from_value(j[*key].clone()).unwrap();
                for (i, (a, b)) in ours.iter().zip(&peer[k]).enumerate() {
                    let err = (a[0] - b[0]).hypot(a[1] - b[1]);
                    assert!(
                        err < 1e-12,
                        "ε {eps} θ {deg:.1}° {key} at {} Hz: {a:?} vs numpy {b:?}",
                        f[i]
                    );
                }
            }
        }
    }
    // Brewster: the lossless interface reflects no TM wave at atan(n), so neither does the
    // slab (the Airy sum is proportional to r), at every frequency.
    let j = slab(4.0, 0.0, 0.06, brewster);
    let r: Vec<[f64; 2]> = serde_json::from_value(j["r_tm"].clone()).unwrap();
    assert!(r.iter().all(|z| z[0].hypot(z[1]) < 1e-12), "{r:?}");
}

#[test]
fn table_and_bad_arguments() {
    let out = twin()
        .args([
            "radar",
            "slab",
            "--permittivity",
            "4",
            "--thickness-m",
            "0.06",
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
        text.contains("ε_r = 4") && text.contains("|R_TE| dB"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 2 + 5, "{text}");
    for (flag, value) in [
        ("--permittivity", "0.5"),
        ("--loss-tangent", "-1"),
        ("--thickness-m", "0"),
        ("--incidence-deg", "90"),
    ] {
        let mut args = vec![
            ("--permittivity", "4"),
            ("--loss-tangent", "0"),
            ("--thickness-m", "0.06"),
            ("--incidence-deg", "10"),
        ];
        for a in &mut args {
            if a.0 == flag {
                a.1 = value;
            }
        }
        let band = [
            "--f-start-hz",
            "6e9",
            "--f-stop-hz",
            "10e9",
            "--points",
            "5",
        ];
        let all: Vec<&str> = ["radar", "slab"]
            .into_iter()
            .chain(args.iter().flat_map(|(k, v)| [*k, *v]))
            .chain(band)
            .collect();
        common::assert_refused(&all, flag);
    }
}
