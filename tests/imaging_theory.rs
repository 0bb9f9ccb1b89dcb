//! Pins the imaging chain against theory: a point target images at its place with the
//! 3 dB widths derived in radar-model's backprojection docs, two equal targets 5 cm
//! and 8 cm apart separate as the two-way Gaussian beam predicts, and in stripmap,
//! spotlight and sliding the cross-range width is that of the angular spectrum each mode's
//! pointing gives the point.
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
    full_width_3db(cut, 0.1)
}

/// The 3 dB full width (m) of a cut symmetric about 0 and falling below 1/√2 of its peak
/// before `hi` (m), by bisection on its magnitude.
fn full_width_3db(cut: impl Fn(f64) -> f64, hi: f64) -> f64 {
    let peak = cut(0.0);
    let (mut lo, mut hi) = (0.0, hi);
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

/// Theory for any pointing (the backprojection docs' derivation, summed instead of
/// integrated in closed form): the image of a point at `p_t` along world axis `axis` (0, 1,
/// 2: x, y, z) is the Fourier
/// transform of its spatial-frequency support, one term per pulse and frequency,
/// `Σ_n Σ_f w_f a_f G_n / r_n² · exp(j 2 k_f u_n,a a)`, with `u_n` the unit vector from the
/// head to the point, `r_n` its distance (two-way spreading), `G_n` the horn's power gain
/// toward it with the head as the plan turns it (one factor per horn, so the voltage goes as
/// `G`), `a_f ∝ 1/f` a point's echo amplitude and `w_f` the range window. Returns the 3 dB
/// full width (m).
fn width_of_plan(
    plan: &planner::Plan,
    scene: &sim_core::Scene,
    p_t: planner::Vec3,
    axis: usize,
) -> f64 {
    let pattern = sim_core::horn(scene).unwrap();
    let wf = radar_model::Waveform::new(8e9, 4e9, 64).unwrap();
    let w = radar_model::Window::Hann.weights(wf.samples);
    let terms: Vec<(f64, f64)> = plan
        .pulse_list
        .iter()
        .flat_map(|q| {
            let d = p_t - q.p_WH;
            let (r, u) = (d.norm(), d.normalize());
            let g = pattern.gain(&plan.R_WH_at(&q.p_WH).inverse_transform_vector(&u));
            let w = &w;
            (0..wf.samples).map(move |n| {
                let f = wf.frequency_hz(n);
                (w[n] / f * g / (r * r), 2.0 * 2.0 * PI * f / C * u[axis])
            })
        })
        .collect();
    let cut = |y: f64| -> f64 {
        let (re, im) = terms.iter().fold((0.0, 0.0), |(re, im), &(a, k)| {
            (re + a * (k * y).cos(), im + a * (k * y).sin())
        });
        re.hypot(im)
    };
    full_width_3db(cut, 0.05)
}

/// A point at the target centre, seen over a 0.5 m line (the angle of
/// scenes/spotlight_pair.toml) in `mode`.
fn steered_point_scene(mode: &str) -> String {
    common::scene_toml(
        "steered_point",
        [0.1, 0.1],
        "aperture_m = [0.5, 0.05]",
        POINT,
        r#"window = "hann"
voxel_m = 0.001
[imaging.volume]
center_m = [0.85, 0.0, 0.40]
size_m = [0.06, 0.08, 0.06]"#,
    )
    .replace("mode = \"stripmap\"", mode)
}

const POINT: &str = r#"[[objects]]
kind = "point"
name = "p"
center_m = [0.85, 0.0, 0.40]
rcs_m2 = 0.01"#;

// Spotlight's cut is that of its whole line's angle (λ_c / (4 sin(Δθ/2)) = 2.1 cm is its
// Rayleigh figure; the 3 dB width of a line sampled evenly in y, denser in angle toward
// its ends, is ~0.75 of it), sliding's that of the beam stretched by ρ/(ρ − R), and both
// beat stripmap's beam-limited width over the same line. Measured: 3.39, 1.91 and 1.58 cm,
// each within 0.3 % of its sum; the bound, 3 %, leaves room for what the sum leaves out
// (the horns' 4 cm baseline, the image's interpolation between voxels).
#[test]
fn each_mode_images_a_point_with_the_width_of_its_angular_spectrum() {
    let mut widths = Vec::new();
    for mode in [
        "mode = \"stripmap\"",
        "mode = \"sliding\"\npivot_range_m = 1.0",
        "mode = \"spotlight\"",
    ] {
        let (m, plan, scene) = image_scene(&steered_point_scene(mode));
        let got = m.objects[0].widths_3db_m["y"].unwrap();
        let theory = width_of_plan(&plan, &scene, planner::Vec3::new(0.85, 0.0, 0.40), 1);
        assert!(
            (got / theory - 1.0).abs() < 0.03,
            "{}: y width {got} vs theory {theory} (resolution figure {})",
            plan.mode,
            plan.cross_range_resolution_m[0]
        );
        widths.push(got);
    }
    assert!(widths[2] < widths[1] && widths[1] < widths[0], "{widths:?}");
}

// The 3-D point-spread function of a cylinder of arcs (spanning 1 rad, 0.2 m of height)
// imaged as a volume: its 3 dB widths along x (range), y (across the arcs) and z (height)
// are each that of the angular spectrum the path gives the point, within 3 % (measured:
// 4.89 cm against 5.01 in range, 1.292 against 1.292 across, 4.50 against 4.48 in
// height; the sum's frequency weighting, a point's 1/f, is the model's, not the imager's
// interpolated range profile).
#[test]
fn a_cylinder_of_arcs_images_a_point_with_its_3d_spectrum() {
    let text = steered_point_scene("mode = \"cylinder\"")
        .replace("aperture_m = [0.5, 0.05]", "aperture_m = [0.5, 0.2]");
    let (m, plan, scene) = image_scene(&text);
    assert_eq!(plan.mode, "cylinder");
    assert!(plan.slices >= 4, "{} arcs", plan.slices);
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let got = m.objects[0].widths_3db_m[*name].unwrap();
        let theory = width_of_plan(&plan, &scene, planner::Vec3::new(0.85, 0.0, 0.40), axis);
        assert!(
            (got / theory - 1.0).abs() < 0.03,
            "{name}: width {got} vs theory {theory}"
        );
    }
}
