//! Radiometric calibrations from the system model: what a known reference (a 1 m² point,
//! a perfect plane mirror) would have given at the measured pulse poses of an acquisition,
//! synthesised noise-free by the scene's echo model. Images and echoes divided by them read
//! in physical units (m², reflection coefficients) whatever the sampling, range and horns.
//! On hardware the same references are measured (a calibration sphere, a metal plate).

use crate::background::{mean_echo, subtract};
use crate::error::RunError;
use crate::imaging::{imaging_slab, imaging_walls};
use crate::rig::Acquisition;
use crate::scene::Scene;
use planner::{Plan, Vec3};
use radar_model::{BackprojectionPulse, Complex32, Complex64, RangeCompressor};

/// The noise-free echo of `scene_W` (the objects and walls of the reference) at every
/// measured pulse pose of `acq`, co-polar (both horns along their z), with the scene's
/// radar and horns.
fn reference_echoes(
    scene: &Scene,
    plan: &Plan,
    acq: &Acquisition,
    scene_W: radar_model::RadarScene,
) -> Result<Vec<Vec<Complex32>>, RunError> {
    let mut model = crate::plan::echo_model(scene, plan)?;
    model.scene = scene_W;
    model.noise = None;
    model.receiver.phase_noise = None;
    let mut rng = crate::rng::named_rng(0, "calibration", 0);
    let echoes = acq
        .pulses
        .iter()
        .map(|p| {
            let ant = |p_WA: Vec3| radar_model::Antenna {
                p_WA,
                R_WA: p.R_WH,
                e_A: Vec3::z(),
            };
            model.echo(&ant(p.p_WTx), &ant(p.p_WRx), &mut rng)
        })
        .collect::<Result<_, _>>()?;
    Ok(echoes)
}

/// The apparent radar cross-section (m²) of the image's response at `p_W` (m, world):
/// `σ = (|I(p_W)| / |I₁(p_W)|)²`, where `I₁` is the image at `p_W` of an isotropic 1 m²
/// point target there (behind the scene's walls), synthesised noise-free by the scene's
/// echo model at every measured pulse pose of `acq` and imaged the way the scene images
/// (window, oversample, wall, background removal). This calibrates images radiometrically: it does not depend
/// on how densely or how far the aperture was sampled, so scans sampled differently
/// compare (a sphere of radius a tends to π a² in the optical limit). `value` is
/// `|I(p_W)|`. A reference that images to zero (no pulse sees `p_W`) gives 0.
pub fn apparent_rcs_m2(
    scene: &Scene,
    plan: &Plan,
    acq: &Acquisition,
    p_W: &Vec3,
    value: f64,
) -> Result<f64, RunError> {
    // The walls stay: the calibration target sits behind them as the object does, behind
    // the walls the imager assumes (an estimate where `[imaging.wall]` gives one).
    let reference = radar_model::RadarScene {
        objects: vec![radar_model::Scatterer::Point {
            name: "calibration".into(),
            p_W: *p_W,
            rcs_m2: 1.0,
        }],
        walls: imaging_walls(scene),
        ..Default::default()
    };
    let mut echoes = reference_echoes(scene, plan, acq, reference)?;
    if scene.spec.imaging.background == Some(crate::scene::Background::Mean) {
        let mean = mean_echo(echoes.iter().map(Vec::as_slice));
        for e in &mut echoes {
            *e = subtract(e, &mean);
        }
    }
    let pulses: Vec<BackprojectionPulse<'_>> = acq
        .pulses
        .iter()
        .zip(&echoes)
        .map(|(p, e)| BackprojectionPulse {
            p_WTx: p.p_WTx,
            p_WRx: p.p_WRx,
            echo: e,
        })
        .collect();
    let im = &scene.spec.imaging;
    let compressor = RangeCompressor::new(acq.waveform, im.window, im.oversample.unwrap_or(8));
    let one = match imaging_slab(scene) {
        Some(slab) => {
            radar_model::backproject_voxels_through(&compressor, &pulses, &[*p_W], &slab, &|_| {})?
        }
        None => radar_model::backproject_voxels(&compressor, &pulses, &[*p_W], &|_| {})?,
    };
    let unit = f64::from(one.first().map_or(0.0, |z| z.norm()));
    Ok(if unit > 0.0 {
        (value / unit).powi(2)
    } else {
        0.0
    })
}

/// Lateral extent of the calibration mirror (m): far wider than any beam footprint, so
/// its edges (tapered over a Fresnel zone) do not show.
const MIRROR_EXTENT_M: f64 = 100.0;

/// The mean over `acq`'s pulses (in pulse order) of the echo of a perfect plane mirror,
/// reflection coefficient +1, facing the radar at `x_front_m` (m, world x) and wider than
/// any beam: per waveform frequency, the echo a wall's front face would give if it
/// reflected everything. A wall's mean echo divided by it is the wall's reflection
/// coefficient referred to `x_front_m` (the rule layer's wall cue). Synthesised by the
/// scene's echo model at the measured poses, without noise; on hardware, a metal plate's
/// echo with its sign flipped.
pub fn mirror_echo(
    scene: &Scene,
    plan: &Plan,
    acq: &Acquisition,
    x_front_m: f64,
) -> Result<Vec<Complex64>, RunError> {
    let n = acq.pulses.len().max(1) as f64;
    let c = acq.pulses.iter().fold(Vec3::zeros(), |s, p| s + p.p_WMid()) / n;
    let plate = radar_model::Scatterer::Box {
        name: "calibration mirror".into(),
        center_W: Vec3::new(x_front_m + 0.5, c.y, c.z),
        size_m: Vec3::new(1.0, MIRROR_EXTENT_M, MIRROR_EXTENT_M),
        material: radar_model::BoxMaterial::Metal,
    };
    let reference = radar_model::RadarScene {
        objects: vec![plate],
        ..Default::default()
    };
    let echoes = reference_echoes(scene, plan, acq, reference)?;
    // Metal reflects with Γ = −1: the sign flips it to the +1 mirror.
    Ok(mean_echo(echoes.iter().map(Vec::as_slice))
        .into_iter()
        .map(|z| -z)
        .collect())
}
