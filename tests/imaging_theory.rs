//! Pins the imaging chain against theory: a point target images at its place with the
//! 3 dB widths derived in radar-model's backprojection docs, and two equal targets 5 cm
//! and 8 cm apart separate as the two-way Gaussian beam predicts.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::image_scene;
use std::f64::consts::{LN_2, PI, SQRT_2};

const C: f64 = 299_792_458.0;

/// Theory (backprojection module docs): with Gaussian horns of half-power beamwidth Θ the
/// cross-range cut at frequency f is exp(-s² u²/2), s = k Θ / sqrt(2 ln 2). Across the
/// band the cut is Σ_n w_n a_n exp(-s_n² u²/2) (window w, echo amplitude a ∝ 1/f); its
/// 3 dB full width, found here by bisection. Narrowband it is (√2 ln 2/π) λ/Θ.
fn cross_range_width_theory(theta: f64, window: radar_model::Window) -> f64 {
    let wf = radar_model::Waveform::new(8e9, 4e9, 64).unwrap();
    let w = window.weights(wf.samples);
    let cut = |u: f64| -> f64 {
        (0..wf.samples)
            .map(|n| {
                let f = wf.frequency_hz(n);
                let s = 2.0 * PI * f / C * theta / (2.0 * LN_2).sqrt();
                w[n] / f * (-s * s * u * u / 2.0).exp()
            })
            .sum()
    };
    let peak = cut(0.0);
    let (mut lo, mut hi) = (0.0, 0.1);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if cut(mid) > peak / SQRT_2 {
            lo = mid
        } else {
            hi = mid
        }
    }
    2.0 * lo
}

fn point_scene(window: &str) -> String {
    // Aperture: target + 2 R tan(Θ) per side, wide enough that the two-way beam is down
    // 24 dB at its edge, so truncation does not widen the cut.
    let ext = 0.5 * 20f64.to_radians().tan();
    common::scene_toml(
        "point",
        [0.1, 0.1],
        &format!("aperture_m = [{a}, {a}]", a = 0.1 + 2.0 * ext),
        r#"[[objects]]
kind = "point"
name = "p"
center_m = [0.85, 0.01, 0.405]
rcs_m2 = 0.01"#,
        &format!(
            r#"window = "{window}"
voxel_m = 0.0015
[imaging.volume]
center_m = [0.85, 0.01, 0.405]
size_m = [0.08, 0.09, 0.09]"#
        ),
    )
}

fn check_point(window: &str, k_range: f64, w: radar_model::Window) {
    let (m, plan, _) = image_scene(&point_scene(window));
    let o = &m.objects[0];
    let err = o.position_error_m.unwrap();
    let quarter = 0.25 * plan.cross_range_resolution_m[0];
    assert!(
        err < quarter,
        "{window}: position error {err} m > {quarter} m"
    );
    // Range: K_w c / 2B (K_w = 0.886 none, 1.44 Hann: Harris 1978, table 1).
    let wr = o.widths_3db_m["x"].unwrap();
    let wr_theory = k_range * C / (2.0 * 4e9);
    assert!(
        (wr / wr_theory - 1.0).abs() < 0.15,
        "{window}: range width {wr} vs {wr_theory}"
    );
    let wc = cross_range_width_theory(20f64.to_radians(), w);
    // The narrowband closed form (√2 ln 2/π) λ_c/Θ = 3.35 cm (facts.md: "about 3 cm") is
    // within a few per cent of the band-integrated width.
    let closed = SQRT_2 * LN_2 / PI * C / 8e9 / 20f64.to_radians();
    for axis in ["y", "z"] {
        let got = o.widths_3db_m[axis].unwrap();
        assert!(
            (got / wc - 1.0).abs() < 0.15,
            "{window}: {axis} width {got} vs theory {wc}"
        );
        assert!(
            (got / closed - 1.0).abs() < 0.15,
            "{window}: {axis} width {got} vs {closed}"
        );
    }
}

#[test]
fn point_target_unweighted() {
    check_point("none", 0.886, radar_model::Window::None);
}

#[test]
fn point_target_hann() {
    check_point("hann", 1.44, radar_model::Window::Hann);
}

fn pair_scene(sep: f64) -> String {
    common::scene_toml(
        "pair",
        [0.2, 0.1],
        "",
        &format!(
            r#"[[objects]]
kind = "point"
name = "a"
center_m = [0.85, {}, 0.40]
rcs_m2 = 0.01

[[objects]]
kind = "point"
name = "b"
center_m = [0.85, {}, 0.40]
rcs_m2 = 0.01"#,
            -sep / 2.0,
            sep / 2.0
        ),
        "window = \"hann\"\nvoxel_m = 0.002",
    )
}

#[test]
fn equal_targets_5_cm_apart_give_two_peaks() {
    // facts.md: with 20° horns two equal points 5 cm apart at one range dip 0.3-1 dB;
    // the paper's 5.4 cm is the limit. Two distinct peaks, each near its target.
    let (m, plan, _) = image_scene(&pair_scene(0.05));
    let p = &m.pairs[0];
    let dip = p.dip_db.expect("two distinct peaks");
    assert!(dip > 0.0 && dip < 3.0, "dip {dip}");
    let quarter = 0.25 * plan.cross_range_resolution_m[0];
    for o in &m.objects {
        assert!(
            o.position_error_m.unwrap() < quarter,
            "{}: {:?}",
            o.name,
            o.position_error_m
        );
    }
}

#[test]
fn equal_targets_8_cm_apart_dip_3_db() {
    // Gaussian cut (3.35 cm wide): midpoint of two in-phase points 8 cm apart is
    // 2 exp(-(4 cm)²/2σ²) = 0.28 of a peak: about 11 dB, at least 3 dB required.
    let (m, _, _) = image_scene(&pair_scene(0.08));
    let p = &m.pairs[0];
    assert!(p.resolved);
    assert!(p.dip_db.unwrap() >= 3.0, "dip {:?}", p.dip_db);
}
