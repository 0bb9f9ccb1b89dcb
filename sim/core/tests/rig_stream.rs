//! Pins the streaming Rig seam: a started rig yields its pulses in firing order, one per
//! planned pulse, the same pulses whatever the caller's pace; a stop keeps a valid partial
//! acquisition and says so; the batch helper is the drained stream; the pipeline's running
//! image (`LiveImage`) ends bit-identical to the final backprojection.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use sim_core::{
    Ending, ExecuteOptions, IdealRig, LiveImage, NoProgress, Rig, Scene, acquire, execute_planned,
    plan_scene_with_robot, record,
};
use std::path::Path;

/// A 6 x 4 cm area with one sphere: ~300 pulses, quick.
fn scene() -> Scene {
    let text = r#"name = "stream"
seed = 4

[radar]
center_frequency_hz = 8.0e9
bandwidth_hz = 4.0e9
prf_hz = 12.0
beamwidth_deg = [20.0, 20.0]
tx_rx_offset_m = 0.08
polarisation = "VV"
snr_db = 40.0

[acquisition]
mode = "stripmap"
standoff_m = 0.5
accel_time_s = 0.5

[target]
center_m = [0.85, 0.0, 0.40]
size_m = [0.06, 0.04]

[[objects]]
kind = "sphere"
name = "ball"
center_m = [0.85, 0.0, 0.40]
radius_m = 0.02
material = "metal"

[imaging]
algorithm = "backprojection"
window = "hann"
voxel_m = 0.005
"#;
    Scene::parse(Path::new("stream.toml"), text).unwrap()
}

#[test]
fn a_stream_delivers_every_planned_pulse_in_order_and_the_batch_helper_is_its_drain() {
    let s = scene();
    let (plan, _) = plan_scene_with_robot(&s).unwrap();
    let n = plan.pulse_list.len();
    assert!(
        n > sim_core::SYNTH_CHUNK,
        "{n} pulses: the test must span chunks"
    );
    let mut rig = IdealRig::for_scene(&s, &plan, 9).unwrap();
    let batch = acquire(&mut rig, &plan, &|_, _| {}).unwrap();
    assert_eq!(batch.pulses.len(), n);
    assert_eq!(batch.ending, Ending::Complete);

    let mut stream = rig.start(&plan, &|_, _| {}).unwrap();
    assert_eq!(stream.planned(), n);
    let mut k = 0;
    while let Some(p) = stream.next_pulse() {
        assert_eq!(p.index, k);
        assert_eq!(p.record, batch.pulses[k], "pulse {k}");
        assert_eq!(Some(&p.truth.unwrap()), batch.truth.as_ref().map(|t| &t[k]));
        assert_eq!(p.record.t_s, plan.pulse_list[k].t_s);
        k += 1;
    }
    assert_eq!(k, n);
    assert_eq!(stream.next_pulse(), None, "an ended stream stays ended");
    let end = stream.finish();
    assert_eq!(end.ending, Ending::Complete);
    assert!(end.telemetry.is_none(), "the ideal rig has no arm model");
}

#[test]
fn a_stop_keeps_the_pulses_before_it_and_reports_the_stop() {
    let s = scene();
    let (plan, _) = plan_scene_with_robot(&s).unwrap();
    let mut rig = IdealRig::for_scene(&s, &plan, 9).unwrap();
    let full = acquire(&mut rig, &plan, &|_, _| {}).unwrap();
    for stop_after in [1usize, 17, sim_core::SYNTH_CHUNK + 3] {
        let stream = rig.start(&plan, &|_, _| {}).unwrap();
        let mut seen = 0;
        let acq = record("ideal", stream, &mut |_| {
            seen += 1;
            seen < stop_after
        });
        assert_eq!(acq.pulses.len(), stop_after);
        assert_eq!(acq.pulses[..], full.pulses[..stop_after]);
        assert_eq!(acq.truth.as_ref().map(Vec::len), Some(stop_after));
        assert_eq!(acq.ending, Ending::Stopped);
        assert!(!acq.ending.is_complete());
        assert_eq!(
            acq.ending.stop_reason().as_deref(),
            Some("stopped on request")
        );
    }
    // Stopping after the last pulse is a complete acquisition.
    let stream = rig.start(&plan, &|_, _| {}).unwrap();
    let n = plan.pulse_list.len();
    let mut seen = 0;
    let acq = record("ideal", stream, &mut |_| {
        seen += 1;
        seen < n
    });
    assert_eq!(acq.ending, Ending::Complete);
    assert_eq!(acq.pulses.len(), n);
}

#[test]
fn progress_counts_the_pulses_delivered() {
    let s = scene();
    let (plan, _) = plan_scene_with_robot(&s).unwrap();
    let mut rig = IdealRig::for_scene(&s, &plan, 9).unwrap();
    let last = std::sync::Mutex::new((0usize, 0usize));
    let note = |d: usize, t: usize| {
        let mut l = last.lock().unwrap();
        assert!(d >= l.0, "progress went back from {} to {d}", l.0);
        *l = (d, t);
    };
    acquire(&mut rig, &plan, &note).unwrap();
    let n = plan.pulse_list.len();
    assert_eq!(*last.lock().unwrap(), (n, n));
}

#[test]
fn the_running_image_ends_bit_identical_to_the_final_image() {
    let s = scene();
    let (plan, robot) = plan_scene_with_robot(&s).unwrap();
    let n = plan.pulse_list.len();
    let mut updates: Vec<(usize, f64, Vec<f32>)> = Vec::new();
    let mut sink = |im: &sim_core::FormedImage, pulses: usize, t: f64| {
        updates.push((pulses, t, im.image.values.clone()));
    };
    let mut rig = IdealRig::for_scene(&s, &plan, 9).unwrap();
    let p = execute_planned(
        &s,
        plan.clone(),
        robot,
        &mut rig,
        ExecuteOptions {
            seed: 9,
            progress: &NoProgress,
            live: Some(LiveImage {
                every: 100,
                sink: &mut sink,
            }),
            stop_after_s: None,
        },
    )
    .unwrap();
    // Every 100 pulses, then once more with the rest.
    let counts: Vec<usize> = updates.iter().map(|u| u.0).collect();
    let want: Vec<usize> = (1..=n / 100)
        .map(|k| 100 * k)
        .chain((n % 100 != 0).then_some(n))
        .collect();
    assert_eq!(counts, want);
    for (c, t, _) in &updates {
        assert_eq!(*t, plan.pulse_list[c - 1].t_s);
    }
    let (_, _, last) = updates.last().unwrap();
    assert!(
        *last == p.formed.image.values,
        "the last running image is the final image"
    );
    // An earlier one is not (the check can fail).
    assert!(updates[0].2 != p.formed.image.values);
}
