//! Pins the rule layer's wall cue on slab scenes with known answers: over a range of
//! permittivities and thicknesses, a wall in front of a sphere on absorber is found at its
//! depth with its permittivity, thickness and loss; a scene with no wall, or with a single
//! dielectric face (a half-space, no back face), gives no cue.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use sim_cognitive::rule::wall::{WallCue, WallData, WallOptions, wall_cue};

/// What stands in front of the sphere.
enum Front {
    Nothing,
    /// A wall of ε_r, thickness (m) and tan δ, its front face at x = 0.5 m.
    Wall(f64, f64, f64),
    /// A solid dielectric block of ε_r from x = 0.5 m to 1.0 m: one face in the gate.
    Block(f64),
}

/// A through-the-wall scene at 3 GHz (2 GHz band, 30° horns, 60 dB SNR): the aperture
/// plane at x = 0.3 m, a 4 cm metal sphere at x = 1.2 m on an absorber slab behind it,
/// and `front` between them.
fn scene_text(front: &Front) -> String {
    let mut s = String::from(
        r#"name = "slab"
seed = 5
[radar]
center_frequency_hz = 3.0e9
bandwidth_hz = 2.0e9
prf_hz = 12.0
beamwidth_deg = [30.0, 30.0]
tx_rx_offset_m = 0.08
polarisation = "VV"
snr_db = 60.0
[acquisition]
mode = "stripmap"
standoff_m = 0.9
accel_time_s = 1.0
aperture_m = [0.30, 0.10]
[imaging]
algorithm = "backprojection"
window = "hann"
voxel_m = 0.01
[target]
center_m = [1.2, 0.0, 0.40]
size_m = [0.10, 0.10]
[[objects]]
kind = "sphere"
name = "s"
center_m = [1.20, 0.0, 0.40]
radius_m = 0.04
material = "metal"
[[objects]]
kind = "box"
name = "absorber"
center_m = [1.45, 0.0, 0.40]
size_m = [0.2, 2.0, 2.0]
material = "absorber"
reflectivity_db = -25.0
"#,
    );
    match *front {
        Front::Nothing => {}
        Front::Wall(eps, d, tan_d) => {
            s += &format!(
                "[[objects]]\nkind = \"wall\"\nname = \"wall\"\ncenter_m = [{}, 0.0, 0.40]\nsize_m = [{d}, 3.0, 2.0]\npermittivity = {eps}\nloss_tangent = {tan_d}\n",
                0.5 + 0.5 * d
            );
        }
        Front::Block(eps) => {
            s += &format!(
                "[[objects]]\nkind = \"box\"\nname = \"block\"\ncenter_m = [0.75, 0.0, 0.40]\nsize_m = [0.5, 3.0, 2.0]\nmaterial = \"dielectric\"\npermittivity = {eps}\n"
            );
        }
    }
    s
}

/// Fly the scene's plan on the ideal rig and look for a wall in its mean echo, the gate
/// ending two range cells (c / 2B = 7.5 cm) before the sphere.
fn cue_of(front: &Front) -> Option<WallCue> {
    let text = scene_text(front);
    let scene = sim_core::Scene::parse(std::path::Path::new("slab.toml"), &text).unwrap();
    let p = common::fly_ideal(&scene);
    let acq = &p.acq;
    let mean = sim_core::mean_echo(acq.pulses.iter().map(|r| r.echo.as_slice()));
    let data = WallData::of_acquisition(acq, &mean, 1.2 - 2.0 * 0.075);
    wall_cue(
        &data,
        &mut |x| sim_core::mirror_echo(&scene, &p.plan, acq, x),
        &WallOptions::default(),
    )
    .unwrap()
}

// The twin's wall echo is the Airy slab the estimator inverts (the same physics, at the
// same incidence), so what is left is the mean echo's residue of the sphere and the
// absorber behind the gate and the 60 dB noise averaged over the pulses: over these 16
// slabs the fit recovered ε_r and d to 0.05 % (worst measured), the depth to 2 µm and
// tan δ to 6e-4. The issue's goal is 10 %; the bounds here are 0.2 %, 20 µm and 1e-3.
#[test]
fn wall_permittivity_and_thickness_on_slab_scenes() {
    for eps in [2.5, 4.0, 6.5, 9.0] {
        for d in [0.02, 0.04, 0.06, 0.10] {
            let c = cue_of(&Front::Wall(eps, d, 0.02))
                .unwrap_or_else(|| panic!("no wall found for eps {eps}, d {d}"));
            let what = format!("eps {eps}, d {d}: {c:?}");
            eprintln!(
                "eps {eps} d {d}: eps {:+.4} %, d {:+.4} %, depth {:+.2} um, tan {:+.1e}",
                100.0 * (c.permittivity / eps - 1.0),
                100.0 * (c.thickness_m / d - 1.0),
                1e6 * (c.x_front_m - 0.5),
                c.loss_tangent - 0.02
            );
            assert!((c.permittivity / eps - 1.0).abs() < 2e-3, "{what}");
            assert!((c.thickness_m / d - 1.0).abs() < 2e-3, "{what}");
            assert!((c.x_front_m - 0.5).abs() < 2e-5, "{what}");
            assert!((c.loss_tangent - 0.02).abs() < 1e-3, "{what}");
            assert!(c.evidence.misfit_db < -40.0, "{what}");
        }
    }
}

// A lossless wall and a lossy one: the back face's amplitude carries the loss.
#[test]
fn wall_loss_from_the_back_face() {
    for tan_d in [0.0, 0.1] {
        let c = cue_of(&Front::Wall(4.0, 0.06, tan_d)).unwrap();
        assert!(
            (c.loss_tangent - tan_d).abs() < 2e-3,
            "tan d {tan_d}: {c:?}"
        );
        assert!(
            (c.permittivity / 4.0 - 1.0).abs() < 5e-3,
            "tan d {tan_d}: {c:?}"
        );
    }
}

#[test]
fn no_wall_no_cue() {
    let c = cue_of(&Front::Nothing);
    assert!(c.is_none(), "{c:?}");
}

// One face and nothing behind it in the gate: no back face, no wall.
#[test]
fn a_single_face_is_not_a_wall() {
    let c = cue_of(&Front::Block(4.0));
    assert!(c.is_none(), "{c:?}");
}
