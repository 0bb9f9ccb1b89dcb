//! The numeric files of a run (.npy, .json), staged and moved into place whole.

use crate::error::RunError;
use crate::execute::RunProducts;
use crate::npy;
use crate::output::{OutputError, Staging};
use radar_model::Image;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The measured Tx and Rx phase centres of a run: float64 (pulses, 2, 3), `[k, 0]` Tx and
/// `[k, 1]` Rx of pulse k, world frame (m); `positions.npy` is their mid-point.
pub const PHASE_CENTRES_FILE: &str = "phase_centres.npy";

#[derive(Serialize)]
struct ImageJson<'a> {
    shape: Vec<usize>,
    axes: Vec<&'static str>,
    origin_m: Vec<f64>,
    spacing_m: Vec<f64>,
    fixed_m: std::collections::BTreeMap<&'static str, f64>,
    values: &'a str,
    max_value: f64,
}

/// `image.json`: the grid of an image array (shape, world axes, origin and spacing in m).
pub fn image_json(image: &Image) -> String {
    let g = &image.grid;
    let j = ImageJson {
        shape: g.shape(),
        axes: g.axes.iter().map(|a| a.world.name()).collect(),
        origin_m: g.axes.iter().map(|a| a.origin_m).collect(),
        spacing_m: g.axes.iter().map(|a| a.spacing_m).collect(),
        fixed_m: g.fixed.iter().map(|(w, v)| (w.name(), *v)).collect(),
        values: "linear magnitude of the complex backprojection image (float32, C order)",
        max_value: f64::from(image.max()),
    };
    serde_json::to_string_pretty(&j).unwrap_or_default()
}

#[derive(Serialize)]
struct AcquisitionJson<'a> {
    rig: &'a str,
    pulses: usize,
    samples: usize,
    start_frequency_hz: f64,
    bandwidth_hz: f64,
    frequency_step_hz: f64,
    unambiguous_range_m: f64,
    knows_truth: bool,
    seed: u64,
    times_s: Vec<f64>,
    echoes: &'a str,
    positions: &'a str,
    /// Present (and false) only when the rig stopped before the plan's last pulse.
    #[serde(skip_serializing_if = "Option::is_none")]
    complete: Option<bool>,
    /// Why the acquisition stopped early (only with `complete: false`).
    #[serde(skip_serializing_if = "Option::is_none")]
    stop_reason: Option<String>,
}

/// `STEM.npy` and `STEM.json` of an image.
fn write_image_arrays(staging: &Staging, stem: &str, image: &Image) -> Result<(), RunError> {
    let p = staging.path(&format!("{stem}.npy"));
    npy::write(&p, &image.grid.shape(), &image.values)
        .map_err(|source| OutputError::Io { path: p, source })?;
    staging.write_text(&format!("{stem}.json"), &image_json(image))?;
    Ok(())
}

/// Write a run's files into `out_dir` (staged, then moved into place at once); returns
/// the folder. Numeric files only: the PNGs and the visual log come from `sim-viz`.
pub fn write_outputs(products: &RunProducts, out_dir: &Path) -> Result<PathBuf, RunError> {
    let staging = Staging::new(out_dir)?;
    stage_outputs(products, &staging)?;
    Ok(staging.commit()?)
}

/// Write a run's numeric files (.npy, .json) into a staging folder (committed by the
/// caller).
pub fn stage_outputs(products: &RunProducts, staging: &Staging) -> Result<(), RunError> {
    let RunProducts {
        seed,
        plan,
        acq,
        formed,
        slices,
        metrics,
        pose,
        ..
    } = products;
    let seed = *seed;
    let image = &formed.image;

    // Files.
    staging.write_text("plan.json", &pretty(plan))?;
    let pulses = acq.pulses.len();
    let samples = acq.waveform.samples;
    let echoes: Vec<radar_model::Complex32> = acq
        .pulses
        .iter()
        .flat_map(|p| p.echo.iter().copied())
        .collect();
    let p = staging.path("echoes.npy");
    npy::write(&p, &[pulses, samples], &echoes)
        .map_err(|source| OutputError::Io { path: p, source })?;
    let pos: Vec<f64> = acq
        .pulses
        .iter()
        .flat_map(|p| {
            let m = p.p_WMid();
            [m.x, m.y, m.z]
        })
        .collect();
    let p = staging.path("positions.npy");
    npy::write(&p, &[pulses, 3], &pos).map_err(|source| OutputError::Io { path: p, source })?;
    // Both phase centres, which the imager uses (the mid-point alone cannot be replayed).
    let centres: Vec<f64> = acq
        .pulses
        .iter()
        .flat_map(|p| [p.p_WTx, p.p_WRx])
        .flat_map(|c| [c.x, c.y, c.z])
        .collect();
    let p = staging.path(PHASE_CENTRES_FILE);
    npy::write(&p, &[pulses, 2, 3], &centres)
        .map_err(|source| OutputError::Io { path: p, source })?;
    if let Some(truth) = &acq.truth {
        let tp: Vec<f64> = truth
            .iter()
            .flat_map(|t| {
                let m = t.p_WMid();
                [m.x, m.y, m.z]
            })
            .collect();
        let p = staging.path("truth_positions.npy");
        npy::write(&p, &[pulses, 3], &tp).map_err(|source| OutputError::Io { path: p, source })?;
    }
    let aj = AcquisitionJson {
        rig: &acq.rig,
        pulses,
        samples,
        start_frequency_hz: acq.waveform.start_frequency_hz,
        bandwidth_hz: acq.waveform.bandwidth_hz,
        frequency_step_hz: acq.waveform.frequency_step_hz(),
        unambiguous_range_m: acq.waveform.unambiguous_range_m(),
        knows_truth: acq.truth.is_some(),
        seed,
        times_s: acq.pulses.iter().map(|p| p.t_s).collect(),
        echoes: "echoes.npy: complex64 (pulses, samples); sample n is at start_frequency_hz + n * frequency_step_hz (dechirped, deskewed)",
        positions: "positions.npy / truth_positions.npy: float64 (pulses, 3), world-frame mid-point of the Tx and Rx phase centres (m), as measured / true",
        complete: (!acq.ending.is_complete()).then_some(false),
        stop_reason: acq.ending.stop_reason(),
    };
    staging.write_text("acquisition.json", &pretty(&aj))?;
    write_image_arrays(staging, "image", image)?;
    if let Some(si) = slices {
        write_image_arrays(staging, "slices", si)?;
    }
    let mut mj = serde_json::to_value(metrics).unwrap_or(serde_json::Value::Null);
    if let (Some(obj), Ok(p)) = (mj.as_object_mut(), serde_json::to_value(pose)) {
        obj.insert("rig".into(), serde_json::Value::String(acq.rig.clone()));
        obj.insert("pose".into(), p);
    }
    staging.write_text("metrics.json", &pretty(&mj))?;
    Ok(())
}

/// Pretty JSON of a value. Our types hold only numbers, strings and containers, which
/// serde_json always encodes (a non-finite float becomes `null`).
pub fn pretty<T: Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
