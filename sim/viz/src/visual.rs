//! The visual log of a run: everything [`sim_core::execute_planned`] produced, as a Rerun recording
//! (`run.rrd` in the output folder, a spawned viewer, or a viewer already running).
//!
//! # What is logged, where
//! All geometry is in the world frame W (z up, metres; `world` carries
//! `ViewCoordinates::RIGHT_HAND_Z_UP`). Two timelines: `sim_time` (duration, s from the
//! first planned pulse; negative while the arm settles) and `pulse` (sequence, the index of
//! the latest pulse at or before that time, 0 before the first). Everything that varies
//! sets both explicitly; the rest is static.
//!
//! | entity | what | when |
//! | --- | --- | --- |
//! | `world/scene/{objects,obstacles,walls}/NAME` | boxes, spheres (ellipsoids), links (capsules) | static |
//! | `world/robot/LINK` | pose `X_WL = X_WB · FK(q)` of each link, its URDF visuals as children | at ≤ [`ARM_HZ`] |
//! | `world/paths/{planned,true,estimated}` | the phase-centre mid-point paths | static |
//! | `world/head/{planned,true,estimated}` | where the phase centre is at this pulse | per pulse |
//! | `world/beam` | the half-power beam: 4 edges from the head and the footprint rectangle at the standoff | per pulse |
//! | `world/image` | voxels of the main image above [`VOLUME_THRESHOLD_DB`], coloured by dB | static |
//! | `world/objects` | where each object should image (the metrics' references) | static |
//! | `telemetry/{q,q_cmd,tracking_error,steps,encoder_counts}` | per joint (rad, rad, rad, microsteps, counts) | telemetry rate |
//! | `telemetry/imu/{accel,gyro}` | specific force (m/s²), rate (rad/s), body frame | telemetry rate |
//! | `pulses/{pose_error,tracking_error}` | estimated − true, true − planned (m; x, y, z, norm) | per pulse |
//! | `radar/echoes` | range-compressed echoes, dB, range bins (rows, near at top) × pulses (columns), the occupied span only | static |
//! | `radar/echoes/cursor` | the column of the current pulse | per pulse |
//! | `radar/range_profile` | the current pulse's range profile: dB above the −[`ECHO_FLOOR_DB`] floor vs range (m) | per pulse |
//! | `image/NAME` | SAR image planes (dB, viridis over [`IMAGE_DYNAMIC_RANGE_DB`]), objects as markers | static |
//! | `image/live` | the running image while the scan runs (`twin run --live-image-every N`): the main grid's planes over the pulses so far, each dB re its own maximum | every N pulses |
//! | `text/{plan,metrics}` | the plan and the metrics, as Markdown | static |
//!
//! # The numbers shown
//! - Range profile of pulse k: `p_k(τ)` from [`RangeCompressor`] (the imaging window,
//!   2× zero padding), at range `r = c τ / 2` (the Tx-Rx offset is ignored: a display
//!   axis, ±b/2 at most), in dB re the largest |p| of the run, floored at −[`ECHO_FLOOR_DB`].
//!   The echo image keeps the bins whose peak over the run is within [`ECHO_CROP_DB`] of
//!   the maximum (and 8 bins either side) and repeats each bin vertically (≤ 16×) so that
//!   it is at most 3 times wider than high: a display choice; the range profile shows all
//!   bins.
//! - Image dB: `20 log10(|I| / max |I|)`; the voxels shown in 3-D are those within
//!   [`VOLUME_THRESHOLD_DB`] of the maximum, at most [`MAX_VOLUME_POINTS`] of them (the
//!   strongest).
//! - The beam drawn is the gate of [`radar_model::HornPattern::in_half_power_beam`]:
//!   `|atan(y_H/x_H)| ≤ Θ_h/2`, `|atan(z_H/x_H)| ≤ Θ_v/2`: its four corner rays, drawn to
//!   where they meet the target's plane (x = x_target over a planar aperture, whatever the
//!   boresight's tilt; the plane through the target centre facing the head on an arc). With
//!   the boresight along +x that is the rectangle `±R tan(Θ_h/2) × ±R tan(Θ_v/2)`.
//! - The arm is drawn from the twin's telemetry (true joint angles); without telemetry
//!   (the ideal rig), from the planned joint trajectory.
//!
//! Geometry goes to Rerun as f32 (about 0.1 µm at 1 m): display only, no result is read
//! back from the recording.

use crate::raster::colormap;
use nalgebra::{Isometry3, UnitQuaternion};
use planner::{Geometry, Vec3};
use radar_model::{Grid, Image, RangeCompressor, SPEED_OF_LIGHT_MPS, Scatterer, metrics};
use rerun::blueprint as bp;
use rerun::external::re_uri;
use rerun::sink::{FileSink, GrpcSink, LogSink};
use rerun::{
    BarChart, Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, FillMode, Image as RrImage,
    LineStrips2D, LineStrips3D, Points2D, Points3D, Quaternion, RecordingStream,
    RecordingStreamBuilder, Scalars, SeriesLines, TextDocument, TimeColumn, Transform3D,
    ViewCoordinates,
};
use sim_core::{Acquisition, RunProducts, Scene, Telemetry, pretty};
use std::path::Path;

/// Name of the recording file in a run's output folder.
pub const RRD_FILE: &str = "run.rrd";
/// The visual log's stream (what [`open`] gives), for callers that hold one.
pub type Recording = RecordingStream;
/// Rerun application id of twin recordings.
pub const APP_ID: &str = "twin";
/// The simulated-time timeline (duration).
pub const TIMELINE_TIME: &str = "sim_time";
/// The pulse-index timeline (sequence).
pub const TIMELINE_PULSE: &str = "pulse";
/// Largest rate at which the arm's pose is logged (Hz): smooth to the eye, and it keeps the
/// recording small (the telemetry itself is plotted at its own rate).
pub const ARM_HZ: f64 = 25.0;
/// Colour range of the SAR image planes below the maximum (dB).
pub const IMAGE_DYNAMIC_RANGE_DB: f32 = 30.0;
/// Voxels shown as 3-D points: within this much of the image maximum (dB).
pub const VOLUME_THRESHOLD_DB: f32 = 20.0;
/// At most this many voxels are shown as points (the strongest).
pub const MAX_VOLUME_POINTS: usize = 200_000;
/// Floor of the echo image and range profiles below the run's maximum (dB).
pub const ECHO_FLOOR_DB: f32 = 60.0;
/// Colour range of the echo image below the run's maximum (dB).
pub const ECHO_DYNAMIC_RANGE_DB: f32 = 40.0;
/// The echo image shows the range bins whose peak over the run is within this much of the
/// maximum (dB), with 8 bins on either side.
pub const ECHO_CROP_DB: f32 = 20.0;
/// Bins kept on either side of the occupied range span.
const ECHO_MARGIN_BINS: usize = 8;
/// Each range bin is repeated vertically (at most [`ECHO_MAX_STRETCH`] times) until the
/// echo image is at most this many times wider than high.
const ECHO_MAX_ASPECT: usize = 3;
/// Largest vertical repetition of a range bin in the echo image.
const ECHO_MAX_STRETCH: usize = 16;
/// A 3-D image whose slowest axis has at most this many planes is shown plane by plane;
/// a larger one (a volume) as maximum projections.
const MAX_PLANES: usize = 16;

/// Why the visual log failed.
#[derive(Debug, thiserror::Error)]
pub enum VisualError {
    /// Opening a sink (file, viewer) failed.
    #[error("rerun sink {sink}: {reason}")]
    Sink {
        /// Which sink (file path, `spawn`, a URL).
        sink: String,
        /// The cause.
        reason: String,
    },
    /// Logging an entity failed.
    #[error("rerun: logging {entity}: {reason}")]
    Log {
        /// The entity path.
        entity: String,
        /// The cause.
        reason: String,
    },
}

/// Where the visual log goes. Any combination; all off means no log.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct VisualSinks {
    /// Write [`RRD_FILE`] into the run's output folder.
    pub file: bool,
    /// Spawn a Rerun viewer (the `rerun` executable on `PATH`) and stream to it.
    pub spawn: bool,
    /// Stream to a running viewer at this URL (e.g. `rerun+http://127.0.0.1:9876/proxy`).
    pub connect: Option<String>,
}

impl VisualSinks {
    /// The default of `twin run`: the file only.
    pub fn file_only() -> Self {
        Self {
            file: true,
            ..Self::default()
        }
    }

    /// True if nothing is to be logged.
    pub fn is_empty(&self) -> bool {
        !self.file && !self.spawn && self.connect.is_none()
    }
}

fn sink_err(sink: &str) -> impl FnOnce(String) -> VisualError + '_ {
    move |reason| VisualError::Sink {
        sink: sink.to_string(),
        reason,
    }
}

/// Open a recording stream to the chosen sinks (`file` is the path of the file sink, used
/// when `sinks.file`), with the twin's blueprint. `None` when no sink is chosen.
pub fn open(sinks: &VisualSinks, file: &Path) -> Result<Option<RecordingStream>, VisualError> {
    if sinks.is_empty() {
        return Ok(None);
    }
    let mut out: Vec<Box<dyn LogSink>> = Vec::new();
    if sinks.file {
        let name = file.display().to_string();
        out.push(Box::new(
            FileSink::new(file).map_err(|e| sink_err(&name)(e.to_string()))?,
        ));
    }
    let mut urls: Vec<(String, String)> = Vec::new();
    if sinks.spawn {
        let info = rerun::spawn(&rerun::SpawnOptions::default())
            .map_err(|e| sink_err("spawn")(e.to_string()))?;
        urls.push((
            "spawn".into(),
            format!("rerun+http://127.0.0.1:{}/proxy", info.port),
        ));
    }
    if let Some(u) = &sinks.connect {
        urls.push((u.clone(), u.clone()));
    }
    for (name, url) in urls {
        let uri = match url.parse::<re_uri::RedapUri>() {
            Ok(re_uri::RedapUri::Proxy(uri)) => uri,
            Ok(_) => {
                return Err(sink_err(&name)(
                    "not a proxy URL (expected rerun+http://HOST:PORT/proxy)".into(),
                ));
            }
            Err(e) => return Err(sink_err(&name)(e.to_string())),
        };
        out.push(Box::new(GrpcSink::new(uri)));
    }
    let rec = RecordingStreamBuilder::new(APP_ID)
        .with_blueprint(blueprint())
        .set_sinks(out)
        .map_err(|e| sink_err("recording")(e.to_string()))?;
    Ok(Some(rec))
}

/// Finish a recording: wait until every sink has taken all data (the file is complete).
pub fn close(rec: RecordingStream) -> Result<(), VisualError> {
    rec.flush_blocking()
        .map_err(|e| sink_err("flush")(e.to_string()))?;
    drop(rec);
    Ok(())
}

/// Log a run and write it to `path` (a `.rrd` file).
pub fn write_rrd(path: &Path, scene: &Scene, products: &RunProducts) -> Result<(), VisualError> {
    if let Some(rec) = open(&VisualSinks::file_only(), path)? {
        log_run(&rec, scene, products)?;
        close(rec)?;
    }
    Ok(())
}

/// The layout: the 3-D world on the left; images, series and text in tabs on the right.
pub fn blueprint() -> bp::Blueprint {
    let world = bp::Spatial3DView::new("world").with_origin("/world");
    let images = bp::Tabs::new([
        bp::Spatial2DView::new("SAR image")
            .with_origin("/image")
            .into(),
        bp::Spatial2DView::new("echoes (range x pulse)")
            .with_origin("/radar/echoes")
            .into(),
        bp::BarChartView::new("range profile")
            .with_origin("/radar/range_profile")
            .into(),
    ]);
    let series = bp::Tabs::new([
        bp::TimeSeriesView::new("joints q, q_cmd (rad)")
            .with_contents(["/telemetry/q", "/telemetry/q_cmd"])
            .into(),
        bp::TimeSeriesView::new("joint tracking error (rad)")
            .with_origin("/telemetry/tracking_error")
            .into(),
        bp::TimeSeriesView::new("pose error per pulse (m)")
            .with_origin("/pulses")
            .into(),
        bp::TimeSeriesView::new("steps, encoder counts")
            .with_contents(["/telemetry/steps", "/telemetry/encoder_counts"])
            .into(),
        bp::TimeSeriesView::new("IMU")
            .with_origin("/telemetry/imu")
            .into(),
    ]);
    let text = bp::Tabs::new([
        bp::TextDocumentView::new("metrics")
            .with_origin("/text/metrics")
            .into(),
        bp::TextDocumentView::new("plan")
            .with_origin("/text/plan")
            .into(),
    ]);
    let right = bp::Vertical::new([images.into(), series.into(), text.into()])
        .with_row_shares([0.45, 0.35, 0.2]);
    // Simulated time plays at 10x: a suitcase scan (6 min) replays in 40 s.
    bp::Blueprint::new(
        bp::Horizontal::new([world.into(), right.into()]).with_column_shares([0.55, 0.45]),
    )
    .with_time_panel(
        bp::TimePanel::new()
            .with_timeline(TIMELINE_TIME)
            .with_playback_speed(10.0),
    )
}

/// A logging call's error, with its entity.
fn lg<E: std::fmt::Display>(entity: &str) -> impl FnOnce(E) -> VisualError + '_ {
    move |e| VisualError::Log {
        entity: entity.to_string(),
        reason: e.to_string(),
    }
}

fn f3(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quat(q: &UnitQuaternion<f64>) -> Quaternion {
    let c = q.coords;
    Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

/// An entity path part from a name: letters, digits, `_` and `-` kept, the rest `_`.
fn part(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn static_log<A: rerun::AsComponents + ?Sized>(
    rec: &RecordingStream,
    entity: &str,
    a: &A,
) -> Result<(), VisualError> {
    rec.log_static(entity, a).map_err(lg(entity))
}

/// The two time columns of rows at times `t_s` (s).
fn time_columns(t_s: &[f64], pulse_times_s: &[f64]) -> [TimeColumn; 2] {
    [
        TimeColumn::new_duration_secs(TIMELINE_TIME, t_s.iter().copied()),
        TimeColumn::new_sequence(
            TIMELINE_PULSE,
            t_s.iter().map(|t| pulse_at(pulse_times_s, *t)),
        ),
    ]
}

/// Index of the latest pulse at or before `t_s` (0 before the first).
fn pulse_at(pulse_times_s: &[f64], t_s: f64) -> i64 {
    pulse_times_s
        .partition_point(|p| *p <= t_s)
        .saturating_sub(1) as i64
}

/// Rows of `n` scalars each, with their series names, as columns.
fn send_series(
    rec: &RecordingStream,
    entity: &str,
    names: &[String],
    t_s: &[f64],
    pulse_times_s: &[f64],
    values: Vec<f64>,
) -> Result<(), VisualError> {
    if t_s.is_empty() || names.is_empty() {
        return Ok(());
    }
    static_log(
        rec,
        entity,
        &SeriesLines::new().with_names(names.iter().cloned()),
    )?;
    let cols = Scalars::new(values)
        .columns(std::iter::repeat_n(names.len(), t_s.len()))
        .map_err(lg(entity))?;
    rec.send_columns(entity, time_columns(t_s, pulse_times_s), cols)
        .map_err(lg(entity))
}

/// Log everything a run produced (see the module docs for the entities):
/// [`log_setup`] then [`log_results`].
pub fn log_run(
    rec: &RecordingStream,
    scene: &Scene,
    products: &RunProducts,
) -> Result<(), VisualError> {
    log_setup(rec, scene)?;
    log_results(rec, scene, products)
}

/// What is known before the rig runs: the world frame (z up) and the scene's shapes.
pub fn log_setup(rec: &RecordingStream, scene: &Scene) -> Result<(), VisualError> {
    static_log(rec, "world", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    log_scene(rec, scene)
}

/// What the run produced: plan and metrics text, the arm, telemetry, paths and beam,
/// echoes, images.
pub fn log_results(
    rec: &RecordingStream,
    scene: &Scene,
    products: &RunProducts,
) -> Result<(), VisualError> {
    log_text(rec, scene, products)?;
    let pulse_times: Vec<f64> = products.acq.pulses.iter().map(|p| p.t_s).collect();
    log_robot(rec, products, &pulse_times)?;
    if let Some(tel) = &products.acq.telemetry {
        log_telemetry(rec, tel, &pulse_times)?;
    }
    log_paths(rec, scene, products, &pulse_times)?;
    log_echoes(rec, scene, &products.acq)?;
    log_images(rec, products)?;
    Ok(())
}

fn log_scene(rec: &RecordingStream, scene: &Scene) -> Result<(), VisualError> {
    for (_, o) in scene.scatterers() {
        let e = format!("world/scene/objects/{}", part(o.name()));
        match &o {
            Scatterer::Point { p_W, .. } => static_log(
                rec,
                &e,
                &Points3D::new([f3(p_W)])
                    .with_radii([0.004])
                    .with_labels([o.name()])
                    .with_colors([Color::from_rgb(255, 200, 60)]),
            )?,
            Scatterer::Sphere {
                center_W, radius_m, ..
            } => static_log(
                rec,
                &e,
                &Ellipsoids3D::from_centers_and_radii([f3(center_W)], [*radius_m as f32])
                    .with_fill_mode(FillMode::Solid)
                    .with_colors([Color::from_rgb(200, 200, 210)])
                    .with_labels([o.name()]),
            )?,
            Scatterer::Link {
                from_W,
                to_W,
                radius_m,
                ..
            } => {
                let d = to_W - from_W;
                let R = UnitQuaternion::rotation_between(&Vec3::z(), &d).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)
                });
                static_log(
                    rec,
                    &e,
                    &Capsules3D::from_lengths_and_radii([d.norm() as f32], [*radius_m as f32])
                        .with_translations([f3(from_W)])
                        .with_quaternions([quat(&R)])
                        .with_fill_mode(FillMode::Solid)
                        .with_colors([Color::from_rgb(200, 200, 210)])
                        .with_labels([o.name()]),
                )?;
            }
            Scatterer::Box {
                center_W,
                size_m,
                material,
                ..
            } => {
                let (color, fill) = match material {
                    radar_model::BoxMaterial::Metal => {
                        (Color::from_rgb(190, 190, 200), FillMode::Solid)
                    }
                    radar_model::BoxMaterial::Absorber { .. } => {
                        (Color::from_rgb(60, 60, 70), FillMode::Solid)
                    }
                    radar_model::BoxMaterial::Dielectric { .. } => (
                        Color::from_unmultiplied_rgba(120, 170, 255, 90),
                        FillMode::MajorWireframe,
                    ),
                };
                static_log(
                    rec,
                    &e,
                    &Boxes3D::from_centers_and_sizes([f3(center_W)], [f3(size_m)])
                        .with_colors([color])
                        .with_fill_mode(fill)
                        .with_labels([o.name()]),
                )?;
            }
        }
    }
    for o in &scene.spec.obstacles {
        let e = format!("world/scene/obstacles/{}", part(&o.name));
        let c = o.center_m.map(|v| v as f32);
        let s = o.size_m.map(|v| v as f32);
        static_log(
            rec,
            &e,
            &Boxes3D::from_centers_and_sizes([c], [s])
                .with_colors([Color::from_unmultiplied_rgba(150, 120, 90, 255)])
                .with_fill_mode(FillMode::MajorWireframe)
                .with_labels([o.name.as_str()]),
        )?;
    }
    for w in scene.walls() {
        let e = format!("world/scene/walls/{}", part(&w.name));
        let t = w.thickness_m;
        let c = [w.x_front_m + 0.5 * t, w.center_yz_m[0], w.center_yz_m[1]].map(|v| v as f32);
        let s = [t, w.size_yz_m[0], w.size_yz_m[1]].map(|v| v as f32);
        static_log(
            rec,
            &e,
            &Boxes3D::from_centers_and_sizes([c], [s])
                .with_colors([Color::from_unmultiplied_rgba(200, 150, 120, 120)])
                .with_fill_mode(FillMode::Solid)
                .with_labels([w.name.as_str()]),
        )?;
    }
    Ok(())
}

/// The arm: static visuals under each link's entity, the link poses over time.
fn log_robot(
    rec: &RecordingStream,
    products: &RunProducts,
    pulse_times: &[f64],
) -> Result<(), VisualError> {
    let Some(rp) = &products.robot else {
        return Ok(());
    };
    let robot = &rp.robot;
    let links: Vec<String> = robot
        .links
        .iter()
        .map(|l| format!("world/robot/{}", part(&l.name)))
        .collect();
    for (l, link) in robot.links.iter().enumerate() {
        for (k, v) in link.visuals.iter().enumerate() {
            let e = format!("{}/visual_{k}", links[l]);
            let color = Color::from_rgb(230, 120, 40);
            let X = Transform3D::from_translation(f3(&v.X_LG.translation.vector))
                .with_quaternion(quat(&v.X_LG.rotation));
            static_log(rec, &e, &X)?;
            match &v.geometry {
                Geometry::Box { size_m } => static_log(
                    rec,
                    &e,
                    &Boxes3D::from_sizes([size_m.map(|s| s as f32)])
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid),
                )?,
                Geometry::Cylinder { radius_m, length_m } => static_log(
                    rec,
                    &e,
                    &Cylinders3D::from_lengths_and_radii([*length_m as f32], [*radius_m as f32])
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid),
                )?,
                Geometry::Capsule { radius_m, length_m } => static_log(
                    rec,
                    &e,
                    // Rerun's capsule runs from 0 to +length along z; URDF's is centred.
                    &Capsules3D::from_lengths_and_radii([*length_m as f32], [*radius_m as f32])
                        .with_translations([[0.0, 0.0, -0.5 * *length_m as f32]])
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid),
                )?,
                Geometry::Sphere { radius_m } => static_log(
                    rec,
                    &e,
                    &Ellipsoids3D::from_radii([*radius_m as f32])
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid),
                )?,
                // Meshes are not drawn (the R17 model has none).
                Geometry::Mesh { .. } => {}
            }
        }
    }
    // Joint angles over time: the twin's true ones, else the plan's.
    let (times, qs): (Vec<f64>, Vec<&[f64]>) = match &products.acq.telemetry {
        Some(tel) if !tel.samples.is_empty() => {
            let every = (tel.rate_hz / ARM_HZ).ceil().max(1.0) as usize;
            tel.samples
                .iter()
                .step_by(every)
                .map(|s| (s.t_s, s.q_rad.as_slice()))
                .unzip()
        }
        _ => {
            let tr = &rp.trajectory;
            let every = (1.0 / (tr.time_step_s * ARM_HZ)).ceil().max(1.0) as usize;
            tr.samples
                .iter()
                .enumerate()
                .step_by(every)
                .map(|(k, s)| (k as f64 * tr.time_step_s, s.q.as_slice()))
                .unzip()
        }
    };
    let mut poses: Vec<Vec<Isometry3<f64>>> = vec![Vec::with_capacity(times.len()); links.len()];
    for q in &qs {
        let X_BL = robot.fk(q).map_err(lg("world/robot"))?;
        for (l, X) in X_BL.iter().enumerate() {
            if let Some(p) = poses.get_mut(l) {
                p.push(rp.config.X_WB * X);
            }
        }
    }
    for (e, p) in links.iter().zip(&poses) {
        let cols = Transform3D::update_fields()
            .with_many_translation(p.iter().map(|X| f3(&X.translation.vector)))
            .with_many_quaternion(p.iter().map(|X| quat(&X.rotation)))
            .columns_of_unit_batches()
            .map_err(lg(e))?;
        rec.send_columns(e.as_str(), time_columns(&times, pulse_times), cols)
            .map_err(lg(e))?;
    }
    Ok(())
}

/// `a − b`, element by element.
fn minus(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn log_telemetry(
    rec: &RecordingStream,
    tel: &Telemetry,
    pulse_times: &[f64],
) -> Result<(), VisualError> {
    let names = &tel.joint_names;
    let t: Vec<f64> = tel.samples.iter().map(|s| s.t_s).collect();
    let flat = |f: &dyn Fn(&sim_core::TelemetrySample) -> Vec<f64>| -> Vec<f64> {
        tel.samples.iter().flat_map(f).collect()
    };
    send_series(
        rec,
        "telemetry/q",
        names,
        &t,
        pulse_times,
        flat(&|s| s.q_rad.clone()),
    )?;
    // The belts' wind-up (rotor − link), where the drive trains are two-mass.
    if tel.samples.iter().any(|s| s.motor_q_rad != s.q_rad) {
        send_series(
            rec,
            "telemetry/belt_windup",
            names,
            &t,
            pulse_times,
            flat(&|s| minus(&s.motor_q_rad, &s.q_rad)),
        )?;
    }
    let cmd_names: Vec<String> = names.iter().map(|n| format!("{n} cmd")).collect();
    send_series(
        rec,
        "telemetry/q_cmd",
        &cmd_names,
        &t,
        pulse_times,
        flat(&|s| s.q_cmd_rad.clone()),
    )?;
    send_series(
        rec,
        "telemetry/tracking_error",
        names,
        &t,
        pulse_times,
        flat(&|s| minus(&s.q_cmd_rad, &s.q_rad)),
    )?;
    send_series(
        rec,
        "telemetry/steps",
        names,
        &t,
        pulse_times,
        flat(&|s| s.steps.iter().map(|&n| n as f64).collect()),
    )?;
    // Encoder counts and IMU samples only where they exist (from the first reading on).
    let enc: Vec<_> = tel
        .samples
        .iter()
        .filter_map(|s| {
            let c: Option<Vec<f64>> = s
                .encoder_counts
                .iter()
                .map(|c| c.map(|n| n as f64))
                .collect();
            c.map(|c| (s.t_s, c))
        })
        .collect();
    let enc_names: Vec<String> = names.iter().map(|n| format!("{n} counts")).collect();
    send_series(
        rec,
        "telemetry/encoder_counts",
        &enc_names,
        &enc.iter().map(|(t, _)| *t).collect::<Vec<_>>(),
        pulse_times,
        enc.into_iter().flat_map(|(_, c)| c).collect(),
    )?;
    let imu: Vec<_> = tel
        .samples
        .iter()
        .filter_map(|s| s.imu.map(|i| (s.t_s, i)))
        .collect();
    let ti: Vec<f64> = imu.iter().map(|(t, _)| *t).collect();
    let xyz = |u: &str| -> Vec<String> {
        ["x", "y", "z"]
            .iter()
            .map(|a| format!("{a} ({u})"))
            .collect()
    };
    send_series(
        rec,
        "telemetry/imu/accel",
        &xyz("m/s²"),
        &ti,
        pulse_times,
        imu.iter()
            .flat_map(|(_, i)| i.accel_B.iter().copied().collect::<Vec<_>>())
            .collect(),
    )?;
    send_series(
        rec,
        "telemetry/imu/gyro",
        &xyz("rad/s"),
        &ti,
        pulse_times,
        imu.iter()
            .flat_map(|(_, i)| i.gyro_B.iter().copied().collect::<Vec<_>>())
            .collect(),
    )?;
    Ok(())
}

/// Paths, head markers, beam, and the per-pulse pose errors.
fn log_paths(
    rec: &RecordingStream,
    scene: &Scene,
    products: &RunProducts,
    pulse_times: &[f64],
) -> Result<(), VisualError> {
    let acq = &products.acq;
    let planned: Vec<Vec3> = products.plan.pulse_list.iter().map(|p| p.p_WH).collect();
    let estimated: Vec<Vec3> = acq.pulses.iter().map(|p| p.p_WMid()).collect();
    let truth: Option<Vec<Vec3>> = acq
        .truth
        .as_ref()
        .map(|t| t.iter().map(|t| t.p_WMid()).collect());
    let paths: Vec<(&str, &[Vec3], Color)> = [
        Some((
            "planned",
            planned.as_slice(),
            Color::from_rgb(120, 120, 255),
        )),
        truth
            .as_deref()
            .map(|t| ("true", t, Color::from_rgb(60, 220, 90))),
        Some((
            "estimated",
            estimated.as_slice(),
            Color::from_rgb(255, 90, 90),
        )),
    ]
    .into_iter()
    .flatten()
    .collect();
    for (name, p, color) in &paths {
        static_log(
            rec,
            &format!("world/paths/{name}"),
            &LineStrips3D::new([p.iter().map(f3).collect::<Vec<_>>()])
                .with_colors([*color])
                .with_radii([0.0005]),
        )?;
        let e = format!("world/head/{name}");
        let cols = Points3D::update_fields()
            .with_positions(p.iter().map(f3))
            .columns_of_unit_batches()
            .map_err(lg(&e))?;
        static_log(
            rec,
            &e,
            &Points3D::update_fields()
                .with_colors([*color])
                .with_radii([0.004]),
        )?;
        let n = p.len().min(pulse_times.len());
        rec.send_columns(
            e.as_str(),
            time_columns(&pulse_times[..n], pulse_times),
            cols,
        )
        .map_err(lg(&e))?;
    }
    // Errors per pulse: estimated − true, true − planned (m).
    let names: Vec<String> = ["x", "y", "z", "norm"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let err = |a: &[Vec3], b: &[Vec3]| -> Vec<f64> {
        a.iter()
            .zip(b)
            .flat_map(|(a, b)| {
                let d = a - b;
                [d.x, d.y, d.z, d.norm()]
            })
            .collect()
    };
    if let Some(t) = &truth {
        let n = t.len().min(pulse_times.len());
        send_series(
            rec,
            "pulses/pose_error",
            &names,
            &pulse_times[..n],
            pulse_times,
            err(&estimated[..n], &t[..n]),
        )?;
        let n = n.min(planned.len());
        send_series(
            rec,
            "pulses/tracking_error",
            &names,
            &pulse_times[..n],
            pulse_times,
            err(&t[..n], &planned[..n]),
        )?;
    }
    // The beam from the true head pose (as measured where there is no truth): its
    // half-power corners where they meet the target's plane, x = x_target over a planar
    // aperture (the boresight may be tilted: spotlight, sliding), the plane through the
    // target centre facing the head on an arc.
    let [bw_h, bw_v] = scene.spec.radar.beamwidth_deg.map(f64::to_radians);
    let (th, tv) = ((0.5 * bw_h).tan(), (0.5 * bw_v).tan());
    let plan = &products.plan;
    let c_W = Vec3::from(plan.target_center_m);
    let poses: Vec<(Vec3, UnitQuaternion<f64>)> = match &acq.truth {
        Some(t) => t.iter().map(|t| (t.p_WMid(), t.R_WH)).collect(),
        None => acq.pulses.iter().map(|p| (p.p_WMid(), p.R_WH)).collect(),
    };
    let mut strips: Vec<Vec<[f32; 3]>> = Vec::with_capacity(5 * poses.len());
    for (p, R_WH) in &poses {
        let n = match plan.pointing.level {
            true => R_WH * Vec3::x(),
            false => Vec3::x(),
        };
        let corner = |a: f64, b: f64| {
            let ray = R_WH * Vec3::new(1.0, a * th, b * tv);
            // A corner ray that misses the plane ahead is drawn at the standoff.
            let t = match ray.dot(&n) {
                d if d > 1e-9 => (c_W - p).dot(&n) / d,
                _ => plan.standoff_m,
            };
            p + ray * t
        };
        let c = [
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
        ];
        for q in &c {
            strips.push(vec![f3(p), f3(q)]);
        }
        strips.push(c.iter().chain(c.first()).map(f3).collect());
    }
    let e = "world/beam";
    static_log(
        rec,
        e,
        &LineStrips3D::update_fields()
            .with_colors([Color::from_unmultiplied_rgba(255, 220, 80, 200)])
            .with_radii([0.0008]),
    )?;
    let n = poses.len().min(pulse_times.len());
    let cols = LineStrips3D::update_fields()
        .with_strips(strips)
        .columns(std::iter::repeat_n(5, n))
        .map_err(lg(e))?;
    rec.send_columns(e, time_columns(&pulse_times[..n], pulse_times), cols)
        .map_err(lg(e))
}

/// The echo image (range x pulse), a cursor on it, and the range profile per pulse.
fn log_echoes(rec: &RecordingStream, scene: &Scene, acq: &Acquisition) -> Result<(), VisualError> {
    if acq.pulses.is_empty() {
        return Ok(());
    }
    let rc = RangeCompressor::new(acq.waveform, scene.spec.imaging.window, 2);
    let profiles: Vec<Vec<f32>> = acq
        .pulses
        .iter()
        .map(|p| {
            rc.compress(&p.echo, acq.waveform.unambiguous_delay_s())
                .values
                .iter()
                .map(|z| z.norm())
                .collect()
        })
        .collect();
    let bins = profiles.iter().map(Vec::len).min().unwrap_or(0);
    let max = profiles
        .iter()
        .flatten()
        .fold(0f32, |m, v| m.max(*v))
        .max(f32::MIN_POSITIVE);
    let db = |v: f32| (20.0 * (v.max(f32::MIN_POSITIVE) / max).log10()).max(-ECHO_FLOOR_DB);
    let np = profiles.len();
    // The image shows the occupied range span, each bin drawn `stretch` pixels high.
    let peak_db = |b: usize| {
        profiles
            .iter()
            .map(|p| db(p[b]))
            .fold(-ECHO_FLOOR_DB, f32::max)
    };
    let occupied: Vec<usize> = (0..bins).filter(|&b| peak_db(b) >= -ECHO_CROP_DB).collect();
    let first = occupied
        .first()
        .map_or(0, |b| b.saturating_sub(ECHO_MARGIN_BINS));
    let last = occupied
        .last()
        .map_or(bins, |b| (b + ECHO_MARGIN_BINS + 1).min(bins));
    let shown = last - first;
    let stretch = (np / (ECHO_MAX_ASPECT * shown.max(1))).clamp(1, ECHO_MAX_STRETCH);
    let mut rgb = Vec::with_capacity(3 * np * shown * stretch);
    for b in first..last {
        let row: Vec<u8> = profiles
            .iter()
            .flat_map(|p| colormap(db(p[b]), -ECHO_DYNAMIC_RANGE_DB, 0.0).0)
            .collect();
        for _ in 0..stretch {
            rgb.extend_from_slice(&row);
        }
    }
    let e = "radar/echoes";
    let height = shown * stretch;
    static_log(
        rec,
        e,
        &RrImage::from_rgb24(rgb, [np as u32, height as u32]),
    )?;
    let step_m = 0.5 * SPEED_OF_LIGHT_MPS * rc.delay_step_s();
    let pulse_times: Vec<f64> = acq.pulses.iter().map(|p| p.t_s).collect();
    let ec = "radar/echoes/cursor";
    static_log(
        rec,
        ec,
        &LineStrips2D::update_fields()
            .with_colors([Color::from_rgb(255, 255, 255)])
            .with_radii([0.5]),
    )?;
    let cursor = LineStrips2D::update_fields()
        .with_strips((0..np).map(|k| [[k as f32 + 0.5, 0.0], [k as f32 + 0.5, height as f32]]))
        .columns_of_unit_batches()
        .map_err(lg(ec))?;
    rec.send_columns(ec, time_columns(&pulse_times, &pulse_times), cursor)
        .map_err(lg(ec))?;
    let er = "radar/range_profile";
    static_log(
        rec,
        er,
        &BarChart::update_fields()
            .with_abscissa((0..bins).map(|b| b as f64 * step_m).collect::<Vec<f64>>())
            .with_widths(std::iter::repeat_n(step_m as f32, bins))
            .with_color(Color::from_rgb(255, 200, 60)),
    )?;
    let values = profiles.iter().map(|p| {
        p[..bins]
            .iter()
            .map(|v| db(*v) + ECHO_FLOOR_DB)
            .collect::<Vec<f32>>()
    });
    let cols = BarChart::update_fields()
        .with_many_values(values)
        .columns_of_unit_batches()
        .map_err(lg(er))?;
    rec.send_columns(er, time_columns(&pulse_times, &pulse_times), cols)
        .map_err(lg(er))
}

/// One displayed plane of an image: name, values (row-major, rows top to bottom),
/// rows, cols, and how to map a world point to (col, row).
struct Plane {
    name: String,
    values: Vec<f32>,
    rows: usize,
    cols: usize,
    /// World axis index and (origin, spacing, len) of the vertical and horizontal axes.
    v: (usize, f64, f64, usize),
    h: (usize, f64, f64, usize),
}

impl Plane {
    fn pixel(&self, p: &Vec3) -> [f32; 2] {
        let (vi, vo, vs, vl) = self.v;
        let (hi, ho, hs, _) = self.h;
        let col = (p[hi] - ho) / hs + 0.5;
        // Rows are flipped so the vertical coordinate grows upward.
        let row = (vl as f64 - 1.0) - (p[vi] - vo) / vs + 0.5;
        [col as f32, row as f32]
    }
}

/// The 2-D planes of an image: itself (2-D), each plane along the slowest axis (a few
/// slices), or the maximum projections along the two slowest axes (a volume).
fn planes(stem: &str, image: &Image) -> Vec<Plane> {
    let g: &Grid = &image.grid;
    let shape = g.shape();
    let plane = |name: String, vals: &dyn Fn(usize, usize) -> f32, va: usize, ha: usize| {
        let (a_v, a_h) = (&g.axes[va], &g.axes[ha]);
        let (rows, cols) = (a_v.len, a_h.len);
        let mut values = Vec::with_capacity(rows * cols);
        for r in (0..rows).rev() {
            for c in 0..cols {
                values.push(vals(r, c));
            }
        }
        Plane {
            name,
            values,
            rows,
            cols,
            v: (a_v.world.index(), a_v.origin_m, a_v.spacing_m, rows),
            h: (a_h.world.index(), a_h.origin_m, a_h.spacing_m, cols),
        }
    };
    let at = |idx: [usize; 3]| -> f32 {
        image
            .values
            .get(g.ravel(&idx[..shape.len()]))
            .copied()
            .unwrap_or(0.0)
    };
    match shape.len() {
        2 => vec![plane(stem.to_string(), &|r, c| at([r, c, 0]), 0, 1)],
        3 if shape[0] <= MAX_PLANES => (0..shape[0])
            .map(|k| {
                let name = format!("{stem}/{}{k}", g.axes[0].world.name());
                plane(name, &|r, c| at([k, r, c]), 1, 2)
            })
            .collect(),
        3 => {
            let proj = |drop: usize| {
                let keep: Vec<usize> = (0..3).filter(|&a| a != drop).collect();
                let name = format!("{stem}/max_over_{}", g.axes[drop].world.name());
                plane(
                    name,
                    &|r, c| {
                        (0..shape[drop])
                            .map(|d| {
                                let mut idx = [0usize; 3];
                                idx[keep[0]] = r;
                                idx[keep[1]] = c;
                                idx[drop] = d;
                                at(idx)
                            })
                            .fold(0f32, f32::max)
                    },
                    keep[0],
                    keep[1],
                )
            };
            vec![proj(0), proj(1)]
        }
        _ => Vec::new(),
    }
}

/// Log the running image of the first `pulses` pulses, the last stamped `t_s` (s), to
/// `image/live` on both timelines: the viewer shows the image build up as the scan runs.
pub fn log_live_image(
    rec: &RecordingStream,
    image: &Image,
    pulses: usize,
    t_s: f64,
) -> Result<(), VisualError> {
    log_image_at(rec, "image/live", image, pulses, t_s)
}

/// A decision of the cognitive loop at `t_s` (s, the adaptive run's clock) on
/// `adaptive/decisions`, a text log.
pub fn log_decision(rec: &RecordingStream, t_s: f64, text: &str) -> Result<(), VisualError> {
    rec.set_duration_secs(TIMELINE_TIME, t_s);
    let out = rec
        .log("adaptive/decisions", &rerun::TextLog::new(text))
        .map_err(lg("adaptive/decisions"));
    rec.reset_time();
    out
}

/// An image's planes under `entity` at `t_s` (s) after `pulses` pulses, in dB below its
/// peak: the running image of `twin run` and of each scan of `twin run --adaptive`.
pub fn log_image_at(
    rec: &RecordingStream,
    entity: &str,
    image: &Image,
    pulses: usize,
    t_s: f64,
) -> Result<(), VisualError> {
    rec.set_duration_secs(TIMELINE_TIME, t_s);
    rec.set_time_sequence(TIMELINE_PULSE, pulses.saturating_sub(1) as i64);
    let max = image.max().max(f32::MIN_POSITIVE);
    let mut out = Ok(());
    for p in planes(entity, image) {
        out = rec
            .log(p.name.as_str(), &plane_image(&p, max))
            .map_err(lg(&p.name));
        if out.is_err() {
            break;
        }
    }
    rec.reset_time();
    out
}

/// An image plane in dB below `max` (the whole image's peak), viridis over
/// [`IMAGE_DYNAMIC_RANGE_DB`].
fn plane_image(p: &Plane, max: f32) -> RrImage {
    let rgb: Vec<u8> = p
        .values
        .iter()
        .flat_map(|v| {
            let db = 20.0 * (v.max(f32::MIN_POSITIVE) / max).log10();
            colormap(db, -IMAGE_DYNAMIC_RANGE_DB, 0.0).0
        })
        .collect();
    RrImage::from_rgb24(rgb, [p.cols as u32, p.rows as u32])
}

fn log_images(rec: &RecordingStream, products: &RunProducts) -> Result<(), VisualError> {
    let markers = products.object_markers();
    let main = &products.formed.image;
    let mut all = vec![("image/main", main)];
    if let Some(s) = &products.slices {
        all.push(("image/slices", s));
    }
    for (stem, image) in all {
        let max = image.max().max(f32::MIN_POSITIVE);
        for p in planes(stem, image) {
            static_log(rec, &p.name, &plane_image(&p, max))?;
            let e = format!("{}/objects", p.name);
            static_log(
                rec,
                &e,
                &Points2D::new(markers.iter().map(|(q, _)| p.pixel(q)))
                    .with_labels(markers.iter().map(|(_, n)| n.as_str()))
                    .with_colors([Color::from_rgb(255, 255, 255)])
                    .with_radii([1.5]),
            )?;
        }
    }
    // The main image in 3-D: the strongest voxels as coloured points.
    let max = main.max().max(f32::MIN_POSITIVE);
    let floor = max * 10f32.powf(-VOLUME_THRESHOLD_DB / 20.0);
    let mut strong: Vec<(usize, f32)> = main
        .values
        .iter()
        .enumerate()
        .filter(|(_, v)| **v >= floor)
        .map(|(k, v)| (k, *v))
        .collect();
    strong.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    strong.truncate(MAX_VOLUME_POINTS);
    let voxel = main
        .grid
        .axes
        .iter()
        .map(|a| a.spacing_m)
        .fold(f64::INFINITY, f64::min);
    let e = "world/image";
    static_log(
        rec,
        e,
        &Points3D::new(strong.iter().map(|(k, _)| f3(&main.grid.position(*k))))
            .with_colors(strong.iter().map(|(_, v)| {
                let db = 20.0 * (v / max).log10();
                let c = colormap(db, -VOLUME_THRESHOLD_DB, 0.0).0;
                Color::from_rgb(c[0], c[1], c[2])
            }))
            .with_radii([(0.5 * voxel) as f32]),
    )?;
    static_log(
        rec,
        "world/objects",
        &Points3D::new(markers.iter().map(|(q, _)| f3(q)))
            .with_labels(markers.iter().map(|(_, n)| n.as_str()))
            .with_colors([Color::from_rgb(255, 60, 200)])
            .with_radii([0.003]),
    )?;
    Ok(())
}

fn log_text(
    rec: &RecordingStream,
    scene: &Scene,
    products: &RunProducts,
) -> Result<(), VisualError> {
    let p = &products.plan;
    let plan_md = format!(
        "# Plan of `{}`\n\n| | |\n|---|---|\n| pulses | {} |\n| slices | {} |\n| standoff R | {:.3} m |\n| speed | {:.4} m/s (max {:.4}) |\n| aperture | {:.3} × {:.3} m |\n| range resolution | {:.4} m |\n| cross-range resolution | {:.4} × {:.4} m |\n| observation time | {:.1} s |\n| rig | {} (seed {}) |\n\n```json\n{}\n```\n",
        scene.spec.name,
        p.pulses,
        p.slices,
        p.standoff_m,
        p.speed_mps,
        p.v_max_mps,
        p.aperture_m[0],
        p.aperture_m[1],
        p.range_resolution_m,
        p.cross_range_resolution_m[0],
        p.cross_range_resolution_m[1],
        p.observation_time_s,
        products.acq.rig,
        products.seed,
        pretty(p)
    );
    static_log(rec, "text/plan", &TextDocument::from_markdown(plan_md))?;
    let m: &metrics::Metrics = &products.metrics;
    let mut md = format!(
        "# Metrics\n\nall resolved: **{}**, entropy {:.3}, contrast {:.3}\n\n| object | peak error (mm) | within ¼ cell |\n|---|---|---|\n",
        m.all_resolved, m.entropy, m.contrast
    );
    for o in &m.objects {
        md.push_str(&format!(
            "| {} | {} | {} |\n",
            o.name,
            o.position_error_m
                .map_or("-".into(), |e| format!("{:.2}", e * 1e3)),
            o.within_quarter_cell
        ));
    }
    md.push_str(&format!(
        "\n## Pose\n\n```json\n{}\n```\n\n## All metrics\n\n```json\n{}\n```\n",
        pretty(&products.pose),
        pretty(m)
    ));
    static_log(rec, "text/metrics", &TextDocument::from_markdown(md))
}

#[cfg(test)]
mod tests {
    use super::*;
    use radar_model::{GridAxis, WorldAxis};

    fn axis(world: WorldAxis, origin_m: f64, len: usize) -> GridAxis {
        GridAxis {
            world,
            origin_m,
            spacing_m: 0.01,
            len,
        }
    }

    /// An image whose value at a voxel encodes its index, so every plane can be checked.
    fn image(axes: Vec<GridAxis>) -> Image {
        let grid = Grid::new(axes, vec![]).unwrap();
        let values = (0..grid.len()).map(|k| k as f32).collect();
        Image { grid, values }
    }

    #[test]
    fn a_slice_is_shown_z_up_and_markers_land_on_their_voxel() {
        // (z, y) slice: 3 rows of z, 4 columns of y.
        let im = Image {
            grid: Grid::new(
                vec![axis(WorldAxis::Z, 0.3, 3), axis(WorldAxis::Y, -0.02, 4)],
                vec![(WorldAxis::X, 0.8)],
            )
            .unwrap(),
            values: (0..12).map(|k| k as f32).collect(),
        };
        let p = planes("image/main", &im);
        assert_eq!(p.len(), 1);
        let p = &p[0];
        assert_eq!((p.rows, p.cols), (3, 4));
        // The top row is the highest z (grid row 2).
        assert_eq!(&p.values[..4], &[8.0, 9.0, 10.0, 11.0]);
        assert_eq!(&p.values[8..], &[0.0, 1.0, 2.0, 3.0]);
        // Voxel (z index 2, y index 1) is displayed at row 0, column 1: pixel centre (1.5, 0.5).
        let q = im.grid.position(im.grid.ravel(&[2, 1]));
        let px = p.pixel(&q);
        assert!(
            (px[0] - 1.5).abs() < 1e-5 && (px[1] - 0.5).abs() < 1e-5,
            "{px:?}"
        );
    }

    #[test]
    fn few_slices_are_shown_one_by_one_and_a_volume_as_projections() {
        let slices = image(vec![
            axis(WorldAxis::X, 0.8, 2),
            axis(WorldAxis::Z, 0.3, 3),
            axis(WorldAxis::Y, 0.0, 4),
        ]);
        let p = planes("image/slices", &slices);
        assert_eq!(p.len(), 2);
        assert_eq!(p[1].name, "image/slices/x1");
        // Plane 1, top row: grid (1, 2, 0..4) = 12 + 8 + c.
        assert_eq!(&p[1].values[..4], &[20.0, 21.0, 22.0, 23.0]);

        let n = MAX_PLANES + 1;
        let vol = image(vec![
            axis(WorldAxis::Z, 0.3, n),
            axis(WorldAxis::Y, 0.0, 2),
            axis(WorldAxis::X, 0.8, 3),
        ]);
        let p = planes("image/main", &vol);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].name, "image/main/max_over_z");
        assert_eq!((p[0].rows, p[0].cols), (2, 3));
        // Values grow with the index, so the maximum over z is at z = n - 1:
        // (n - 1) * 6 + y * 3 + x; the top row is y = 1.
        let top = (n - 1) as f32 * 6.0 + 3.0;
        assert_eq!(&p[0].values[..3], &[top, top + 1.0, top + 2.0]);
        // Over y: rows z (top = n - 1), columns x, max at y = 1.
        assert_eq!(p[1].name, "image/main/max_over_y");
        assert_eq!((p[1].rows, p[1].cols), (n, 3));
        assert_eq!(&p[1].values[..3], &[top, top + 1.0, top + 2.0]);
    }

    #[test]
    fn pulse_index_is_the_latest_pulse_at_or_before() {
        let t = [0.0, 0.5, 1.0];
        assert_eq!(pulse_at(&t, -0.3), 0);
        assert_eq!(pulse_at(&t, 0.0), 0);
        assert_eq!(pulse_at(&t, 0.49), 0);
        assert_eq!(pulse_at(&t, 0.5), 1);
        assert_eq!(pulse_at(&t, 7.0), 2);
        assert_eq!(part("a b/c"), "a_b_c");
    }
}
