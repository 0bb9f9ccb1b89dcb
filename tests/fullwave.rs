//! Pins the radar model's far-field RCS (`twin radar rcs`, the scene code's own echo of one
//! object far away) against full-wave FDTD by gprMax (a required peer,
//! `tests/peers/gprmax_rcs.py`: a total-field/scattered-field plane wave and a
//! near-to-far-field transform): the suitcase's 6 mm x 10 cm link at broadside and 14° off
//! it with E in (TM) and across (TE) the plane of the rod and the line of sight, and a
//! 5 x 5 cm plate at normal incidence and 26.6° off it, V and H, over 6-10 GHz.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::twin;
use serde_json::{Value, json};

/// The band's nine frequencies, 6 to 10 GHz (Hz).
fn band() -> Vec<f64> {
    (0..9).map(|i| 6e9 + 0.5e9 * i as f64).collect()
}

fn list(j: &Value, k: &str) -> Vec<f64> {
    j[k].as_array()
        .unwrap_or_else(|| panic!("no {k} in {j}"))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// gprMax's `[σ_V, σ_H]` (m²) per frequency of [`band`] for `object` (the peer's JSON).
fn gprmax(mut object: Value) -> Option<[Vec<f64>; 2]> {
    let peers = common::peers::python(&["numpy", "h5py", "gprMax"])?;
    object["frequencies_hz"] = json!(band());
    object["time_window_s"] = json!(6e-9);
    let out =
        common::peers::run_python(&peers.python, include_str!("peers/gprmax_rcs.py"), &object);
    let j: Value = serde_json::from_slice(&out).unwrap();
    let f = list(&j, "frequency_hz");
    for (a, b) in f.iter().zip(band()) {
        // gprMax keeps its frequencies in single precision.
        assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
    }
    Some([list(&j, "rcs_v_m2"), list(&j, "rcs_h_m2")])
}

/// `twin radar rcs <object args> --aspect-deg θ` over [`band`], as JSON.
fn model(object: &[&str], aspect_deg: f64) -> Value {
    let out = twin()
        .args(["radar", "rcs"])
        .args(object)
        .args(["--aspect-deg", &aspect_deg.to_string()])
        .args([
            "--f-start-hz",
            "6e9",
            "--f-stop-hz",
            "10e9",
            "--points",
            "9",
        ])
        .arg("--json")
        .output()
        .unwrap();
    common::ok(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

fn db(x: f64) -> f64 {
    10.0 * x.log10()
}

/// Largest |model − peer| in dB over the band, printed per frequency under `what`.
fn worst_db(what: &str, model: &[f64], peer: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for ((f, m), p) in band().iter().zip(model).zip(peer) {
        let d = db(m / p);
        eprintln!(
            "{what} {:.1} GHz: model {m:.4e}, gprMax {p:.4e} m² ({d:+.2} dB)",
            f / 1e9
        );
        worst = worst.max(d.abs());
    }
    worst
}

#[test]
fn the_suitcase_link_follows_full_wave_fdtd_in_both_polarisations() {
    // The rod of scenes/suitcase.toml (a = 6 mm, L = 10 cm; ka 0.75-1.26, L 2-3.3 λ) at
    // broadside. gprMax at 0.75 mm cells (8 per radius): its TM RCS moves by ≤ 1 % from
    // 1 mm cells, its TE by 0.5-7 % (the staircased circle; session-20 runs). The model is
    // the exact 2-D series of a conducting cylinder times the finite-length factor
    // 2L²/λ: measured against gprMax, TM within 0.98 dB (the full wave ripples with
    // frequency about it, the rod's end-reflected currents, which the model has not), TE
    // within 1.20 dB (low at 6 GHz, high at 10), and the TE/TM ratio within 1.01 dB (the
    // invented polarisation factor before issue 16 put it 6 dB off at 8 GHz). Bounds: the
    // measured + 20 %.
    let Some([tm, te]) = gprmax(json!({
        "object": "link", "radius_m": 0.006, "length_m": 0.1, "dl_m": 0.75e-3, "m": [1, 0, 0]
    })) else {
        return;
    };
    let j = model(&["--link-radius-m", "0.006", "--link-length-m", "0.1"], 0.0);
    let (m_tm, m_te) = (list(&j, "rcs_tm_m2"), list(&j, "rcs_te_m2"));
    let w_tm = worst_db("link TM", &m_tm, &tm);
    let w_te = worst_db("link TE", &m_te, &te);
    let ratio =
        |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x / y).collect() };
    let w_ratio = worst_db("link TE/TM", &ratio(&m_te, &m_tm), &ratio(&te, &tm));
    eprintln!("worst: TM {w_tm:.2} dB, TE {w_te:.2} dB, TE/TM {w_ratio:.2} dB");
    assert!(w_tm < 1.15, "TM off full wave by {w_tm:.2} dB");
    assert!(w_te < 1.4, "TE off full wave by {w_te:.2} dB");
    assert!(w_ratio < 1.25, "TE/TM off full wave by {w_ratio:.2} dB");

    // 14.04° off broadside (gprMax's exact direction (4, 0, 1), 1 mm cells), where no
    // element of the rod is specular: the model's rod is its two ends' physical-optics
    // waves, and the full wave's ends (their fringes, the end caps, the currents'
    // reflections) are up to 13 dB stronger. On the scale of the rod's broadside echo,
    // |σ_model − σ_gprMax| / σ_gprMax(broadside), measured ≤ 3.73 % (TM), 3.58 % (TE).
    let Some([tm14, te14]) = gprmax(json!({
        "object": "link", "radius_m": 0.006, "length_m": 0.1, "dl_m": 1e-3, "m": [4, 0, 1]
    })) else {
        return;
    };
    let j = model(
        &["--link-radius-m", "0.006", "--link-length-m", "0.1"],
        0.25f64.atan().to_degrees(),
    );
    let mut worst = [0.0f64; 2];
    for (w, (pol, m, p, p0)) in worst.iter_mut().zip([
        ("TM", list(&j, "rcs_tm_m2"), tm14, &tm),
        ("TE", list(&j, "rcs_te_m2"), te14, &te),
    ]) {
        worst_db(&format!("link 14.04° {pol}"), &m, &p);
        for i in 0..m.len() {
            *w = w.max((m[i] - p[i]).abs() / p0[i]);
        }
    }
    eprintln!(
        "14.04° off broadside: worst TM {:.2} %, TE {:.2} % of the broadside σ",
        100.0 * worst[0],
        100.0 * worst[1]
    );
    assert!(worst[0] < 0.045, "TM 14° off by {:.2} %", 100.0 * worst[0]);
    assert!(worst[1] < 0.043, "TE 14° off by {:.2} %", 100.0 * worst[1]);
}

#[test]
fn a_plate_follows_full_wave_fdtd_on_its_specular_lobe_and_off_it_to_its_scale() {
    // A 50 x 50 x 1 mm PEC plate on gprMax's 1 mm grid (its faces on grid planes: no
    // staircase), facing the plane wave and 26.57° off (gprMax's exact discrete direction
    // (2, 0, 1)). Facing it the model (physical optics' edge waves) is within 1.18 dB of the
    // full wave over the band ( a 1-1.7 λ plate, whose edges ring about PO). Off it, on the
    // sidelobes, physical optics is blind to polarisation and keeps the sinc's null at
    // 6.5-7 GHz, which the full wave fills (V 19 dB and H 18 dB above the model there;
    // PTD's fringe waves are not modelled): what is pinned is the error on the scale of the
    // plate's own specular echo, |σ_model − σ_gprMax| / σ_gprMax(facing), measured ≤ 4.5 %
    // (V at 6 GHz). Bounds: the measured + 20 %.
    let plate = || json!({"object": "plate", "size_m": [0.001, 0.05, 0.05], "dl_m": 1e-3});
    let mut facing = plate();
    facing["m"] = json!([1, 0, 0]);
    let Some([v0, h0]) = gprmax(facing) else {
        return;
    };
    let args = ["--box-m", "0.001", "0.05", "0.05"];
    let j = model(&args, 0.0);
    let w0 = worst_db("plate facing V", &list(&j, "rcs_v_m2"), &v0).max(worst_db(
        "plate facing H",
        &list(&j, "rcs_h_m2"),
        &h0,
    ));
    eprintln!("facing: worst {w0:.2} dB");
    assert!(
        w0 < 1.4,
        "plate facing the wave off full wave by {w0:.2} dB"
    );

    let mut off = plate();
    off["m"] = json!([2, 0, 1]);
    let Some([v, h]) = gprmax(off) else {
        return;
    };
    let j = model(&args, 0.5f64.atan().to_degrees());
    let mut worst = 0.0f64;
    for (pol, m, p) in [
        ("V", list(&j, "rcs_v_m2"), v),
        ("H", list(&j, "rcs_h_m2"), h),
    ] {
        worst_db(&format!("plate 26.57° {pol}"), &m, &p);
        for i in 0..m.len() {
            worst = worst.max((m[i] - p[i]).abs() / v0[i]);
        }
    }
    eprintln!(
        "26.57° off: worst error {:.2} % of the facing σ",
        100.0 * worst
    );
    assert!(
        worst < 0.054,
        "off the specular lobe by {:.2} % of the plate's σ",
        100.0 * worst
    );
}
