//! Scene → plan → acquisition → image → metrics → files.

use crate::npy;
use crate::output::{OutputError, Staging};
use crate::raster::{self, Heatmap, RasterError};
use crate::rig::{Acquisition, IdealRig, Rig, RigError};
use crate::scene::{Algorithm, Scene, SceneError};
use planner::{HeadGeometry, Plan, PlanError, SarSpec, StripmapRequest, Vec3, plan_stripmap};
use radar_model::metrics::{self, MetricObject, Metrics, MetricsConfig};
use radar_model::{
    BackprojectionPulse, EchoModel, Grid, GridAxis, HornPattern, Image, NoiseSpec, RadarError,
    RadarScene, RangeCompressor, SPEED_OF_LIGHT_MPS, Scatterer, Waveform, WorldAxis, backproject,
};
use serde::Serialize;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene is invalid (exit code 2).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The rig failed.
    #[error("acquisition failed: {0}")]
    Rig(#[from] RigError),
    /// Imaging failed.
    #[error("imaging failed: {0}")]
    Radar(#[from] RadarError),
    /// Writing the outputs failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The metrics could not be computed.
    #[error("image metrics failed: {0}")]
    Metrics(String),
    /// The visual log (Rerun) failed; nothing is written.
    #[error(transparent)]
    Visual(#[from] crate::visual::VisualError),
    /// Rendering a PNG failed.
    #[error("rendering {file}: {source}")]
    Raster {
        /// The file.
        file: String,
        /// The cause.
        source: RasterError,
    },
}

/// Which rig runs the plan.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum RigKind {
    /// The physics twin when the scene has a `[robot]`, else the ideal rig.
    #[default]
    Auto,
    /// The physics twin: the arm in rapier, steppers, encoders, IMU, pose estimation.
    Twin,
    /// Exact kinematic following of the plan, no physics, no pose noise.
    Ideal,
}

/// Options of [`run`].
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (default `out/<scene name>`).
    pub out_dir: Option<PathBuf>,
    /// Seed (default: the scene's).
    pub seed: Option<u64>,
    /// The rig.
    pub rig: RigKind,
    /// Show progress bars on a terminal.
    pub progress: bool,
    /// Where the visual log goes ([`crate::visual`]): `twin run` writes
    /// [`crate::visual::RRD_FILE`] into the output folder unless `--no-rrd`.
    pub visual: crate::visual::VisualSinks,
}

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Where the files are.
    pub out_dir: PathBuf,
    /// The plan.
    pub plan: Plan,
    /// Image metrics.
    pub metrics: Metrics,
    /// Name of the rig that ran.
    pub rig: String,
    /// Pose and tracking errors.
    pub pose: PoseReport,
}

/// The planner request of a scene.
pub fn stripmap_request(scene: &Scene) -> StripmapRequest {
    let s = &scene.spec;
    StripmapRequest {
        sar: SarSpec {
            center_frequency_hz: s.radar.center_frequency_hz,
            bandwidth_hz: s.radar.bandwidth_hz,
            prf_hz: s.radar.prf_hz,
            beamwidth_rad: world_beamwidths_rad(scene),
        },
        target_center_W: s.target.center_m.into(),
        target_size_m: s.target.size_m,
        standoff_m: s.acquisition.standoff_m,
        speed_mps: s.acquisition.speed_mps,
        accel_time_s: s.acquisition.accel_time_s,
        aperture_m: s.acquisition.aperture_m,
        permittivity: s.acquisition.permittivity.unwrap_or(1.0),
        head_roll_rad: s.radar.polarisation.head_roll_rad(),
    }
}

/// The beamwidths along world y and world z (rad). `beamwidth_deg` is given with the head
/// upright; a head rolled by 90° (H transmit) swaps them.
pub fn world_beamwidths_rad(scene: &Scene) -> [f64; 2] {
    let b = scene.spec.radar.beamwidth_deg;
    let roll = scene.spec.radar.polarisation.head_roll_rad();
    if roll.sin().abs() > 0.5 {
        [b[1].to_radians(), b[0].to_radians()]
    } else {
        [b[0].to_radians(), b[1].to_radians()]
    }
}

/// The horn pattern of the scene (beamwidths as given, in the head frame).
pub fn horn(scene: &Scene) -> HornPattern {
    HornPattern {
        beamwidth_h_rad: scene.spec.radar.beamwidth_deg[0].to_radians(),
        beamwidth_v_rad: scene.spec.radar.beamwidth_deg[1].to_radians(),
    }
}

/// The 8 corners of an axis-aligned box (m).
fn box_corners(center: &Vec3, size: &Vec3) -> impl Iterator<Item = Vec3> {
    let (c, s) = (*center, *size);
    (0..8).map(move |k| {
        let h = |bit: usize| if k & bit != 0 { 0.5 } else { -0.5 };
        c + s.component_mul(&Vec3::new(h(1), h(2), h(4)))
    })
}

/// Plan the scene's acquisition and check it against the scene: every object in front of
/// the radar and inside the half-power beam of at least one pulse.
///
/// This checks the radar side only; [`plan_scene_with_robot`] adds the arm.
pub fn plan_scene(scene: &Scene) -> Result<Plan, SceneError> {
    let plan = plan_stripmap(&stripmap_request(scene)).map_err(|e| match &e {
        PlanError::SpeedAboveMax { .. } => scene.error("acquisition.speed_mps", e.to_string()),
        PlanError::TooLarge { .. } => scene.error(
            "acquisition",
            format!("{e}: check prf_hz, the frequencies and the aperture"),
        ),
        PlanError::OutOfRange { name, .. } => {
            let key = match *name {
                "standoff_m" | "accel_time_s" | "permittivity" => format!("acquisition.{name}"),
                n if n.starts_with("aperture_m") => format!("acquisition.{n}"),
                n if n.starts_with("target") => format!("target.{}", &n[7..]),
                n => format!("radar.{n}"),
            };
            scene.error(&key, e.to_string())
        }
    })?;
    let pattern = horn(scene);
    let R_WH = plan.R_WH();
    let boresight = R_WH * Vec3::x();
    let all: Vec<(String, Scatterer)> = scene.scatterers();
    let radar_scene = RadarScene {
        objects: all.iter().map(|(_, o)| o.clone()).collect(),
        ..Default::default()
    };
    for (key, o) in &all {
        // The key that places the object, for the error's line.
        let place = match o {
            Scatterer::Link { .. } => format!("{key}.from_m"),
            _ => format!("{key}.center_m"),
        };
        let mut probes = vec![o.anchor()];
        match o {
            Scatterer::Link { from_W, to_W, .. } => probes.extend([*from_W, *to_W]),
            Scatterer::Box {
                center_W, size_m, ..
            } => {
                probes.extend(box_corners(center_W, size_m));
            }
            _ => {}
        }
        let in_front = plan
            .pulse_list
            .iter()
            .any(|p| probes.iter().any(|q| (q - p.p_WH).dot(&boresight) > 0.0));
        if !in_front {
            return Err(scene.error(
                &place,
                format!(
                    "`{}` sits behind the radar (the aperture plane is x = {:.3} m, looking along +x)",
                    o.name(),
                    plan.segments.first().map_or(0.0, |s| s.start_m[0])
                ),
            ));
        }
        let in_beam = |p_WH: &Vec3, q: &Vec3| {
            let d_H = R_WH.inverse_transform_vector(&(q - p_WH).normalize());
            pattern.in_half_power_beam(&d_H)
        };
        let lit = plan
            .pulse_list
            .iter()
            .any(|p| probes.iter().any(|q| in_beam(&p.p_WH, q)));
        if !lit {
            return Err(scene.error(
                &place,
                format!(
                    "`{}` is inside the half-power beam of no pulse of the scan; move it into the target area or widen the aperture",
                    o.name()
                ),
            ));
        }
        // Point-like objects must also be in sight: not hidden inside or behind an opaque
        // box for every pulse. Their reference point (a sphere's front) is what the radar
        // sees.
        let seen = match o.reference_seen_from(&(o.anchor() - boresight * plan.standoff_m)) {
            Some(radar_model::Reference::Point(p)) => vec![p],
            Some(radar_model::Reference::Segment(a, b)) => vec![a, b, 0.5 * (a + b)],
            None => Vec::new(),
        };
        if !seen.is_empty()
            && !plan.pulse_list.iter().any(|p| {
                seen.iter()
                    .any(|q| in_beam(&p.p_WH, q) && radar_scene.line_of_sight(&p.p_WH, q))
            })
        {
            return Err(scene.error(
                &place,
                format!(
                    "`{}` is hidden from every pulse by an opaque box (absorber or metal) in front of it",
                    o.name()
                ),
            ));
        }
    }
    Ok(plan)
}

/// [`plan_scene`] and, when the scene has a `[robot]`, the robot's check of the plan.
pub fn plan_scene_with_robot(scene: &Scene) -> Result<(Plan, Option<RobotPlan>), SceneError> {
    let plan = plan_scene(scene)?;
    let robot = robot_plan(scene, &plan)?;
    Ok((plan, robot))
}

/// The robot side of a plan: the arm model, where it stands, and the joint trajectory that
/// executes the plan.
#[derive(Debug, Clone)]
pub struct RobotPlan {
    /// The arm.
    pub robot: planner::Robot,
    /// Where it stands and the settings of the check.
    pub config: planner::FeasibilityConfig,
    /// The checked joint trajectory (shared: every run of a study reads the same one).
    pub trajectory: std::sync::Arc<planner::JointTrajectory>,
    /// Everything the arm must not touch.
    pub obstacles: Vec<planner::Obstacle>,
}

/// Check the plan against the scene's robot (`[robot]`): reachable, inside joint limits
/// and speeds, collision-free with a margin. `None` when the scene has no robot.
pub fn robot_plan(scene: &Scene, plan: &Plan) -> Result<Option<RobotPlan>, SceneError> {
    let Some(urdf) = scene.urdf() else {
        return Ok(None);
    };
    let (origin, text) = urdf?;
    let Some(r) = scene.spec.robot.as_ref() else {
        return Ok(None);
    };
    let robot = planner::Robot::from_urdf_str(&text)
        .map_err(|e| scene.error("robot.urdf", format!("{origin}: {e}")))?;
    let mut obstacles: Vec<planner::Obstacle> = Vec::new();
    for (_, o) in scene.scatterers() {
        match &o {
            Scatterer::Sphere {
                name,
                center_W,
                radius_m,
            } => obstacles.push(planner::Obstacle::sphere(
                name,
                (*center_W).into(),
                *radius_m,
            )),
            Scatterer::Link {
                name,
                from_W,
                to_W,
                radius_m,
            } => obstacles.push(planner::Obstacle::capsule(
                name,
                (*from_W).into(),
                (*to_W).into(),
                *radius_m,
            )),
            Scatterer::Box {
                name,
                center_W,
                size_m,
                ..
            } => obstacles.push(planner::Obstacle::cuboid(
                name,
                (*center_W).into(),
                (*size_m).into(),
            )),
            Scatterer::Point { .. } => {}
        }
    }
    for o in &scene.spec.obstacles {
        obstacles.push(planner::Obstacle::cuboid(&o.name, o.center_m, o.size_m));
    }
    for w in scene.walls() {
        let t = w.thickness_m;
        obstacles.push(planner::Obstacle::cuboid(
            &w.name,
            [w.x_front_m + 0.5 * t, w.center_yz_m[0], w.center_yz_m[1]],
            [t, w.size_yz_m[0], w.size_yz_m[1]],
        ));
    }
    let config = planner::FeasibilityConfig {
        X_WB: nalgebra::Isometry3::new(
            Vec3::from(r.base_m),
            Vec3::z() * r.base_yaw_deg.to_radians(),
        ),
        safety_margin_m: r.safety_margin_m.unwrap_or(0.01),
        allowed_contacts: r
            .allowed_contacts
            .iter()
            .map(|[a, b]| (a.clone(), b.clone()))
            .collect(),
        ..planner::FeasibilityConfig::default()
    };
    let trajectory = planner::check_plan(&robot, plan, &obstacles, &config).map_err(|e| {
        scene.error(
            "robot",
            format!("the {} cannot execute this plan: {e}", robot_name(&origin)),
        )
    })?;
    Ok(Some(RobotPlan {
        robot,
        config,
        trajectory: std::sync::Arc::new(trajectory),
        obstacles,
    }))
}

fn robot_name(origin: &str) -> String {
    format!("robot ({origin})")
}

/// The radar forward model of the scene for this plan: the sample count covers the
/// farthest object from the farthest aperture point twice over unless the scene sets it.
pub fn echo_model(scene: &Scene, plan: &Plan) -> Result<EchoModel, SceneError> {
    let r = &scene.spec.radar;
    let objects: Vec<Scatterer> = scene.scatterers().into_iter().map(|(_, o)| o).collect();
    let mut far: Vec<Vec3> = Vec::new();
    for o in &objects {
        match o {
            Scatterer::Point { p_W, .. } => far.push(*p_W),
            Scatterer::Sphere {
                center_W, radius_m, ..
            } => far.push(center_W + Vec3::repeat(*radius_m)),
            Scatterer::Link { from_W, to_W, .. } => far.extend([*from_W, *to_W]),
            Scatterer::Box {
                center_W, size_m, ..
            } => {
                far.extend(box_corners(center_W, size_m));
            }
        }
    }
    let ends: Vec<Vec3> = plan
        .segments
        .iter()
        .flat_map(|s| [Vec3::from(s.start_m), Vec3::from(s.end_m)])
        .collect();
    let d_max = far
        .iter()
        .flat_map(|q| ends.iter().map(move |e| (q - e).norm()))
        .fold(0.0, f64::max);
    // A wall adds (n − 1) d of optical path each way for what lies behind it.
    let wall_extra: f64 = scene
        .walls()
        .iter()
        .map(|w| 2.0 * (w.material.index().re - 1.0) * w.thickness_m)
        .sum();
    let tau_max = (2.0 * d_max + r.tx_rx_offset_m + wall_extra) / SPEED_OF_LIGHT_MPS;
    let needed = Waveform::samples_for_delay(r.bandwidth_hz, tau_max);
    let samples = match r.samples {
        Some(n) => {
            let w = Waveform::new(r.center_frequency_hz, r.bandwidth_hz, n)
                .map_err(|e| scene.error("radar.samples", e.to_string()))?;
            if w.unambiguous_delay_s() < tau_max {
                return Err(scene.error(
                    "radar.samples",
                    format!(
                        "{n} samples leave {:.3} m unambiguous, the scene reaches {:.3} m: use at least {needed}",
                        w.unambiguous_range_m(),
                        0.5 * tau_max * SPEED_OF_LIGHT_MPS
                    ),
                ));
            }
            n
        }
        None => needed,
    };
    let waveform = Waveform::new(r.center_frequency_hz, r.bandwidth_hz, samples)
        .map_err(|e| scene.error("radar", e.to_string()))?;
    let pattern = horn(scene);
    let mut model = EchoModel {
        waveform,
        tx_pattern: pattern,
        rx_pattern: pattern,
        scene: RadarScene {
            objects,
            walls: scene.walls(),
        },
        noise: None,
    };
    let a_ref = model.reference_amplitude(plan.standoff_m);
    model.noise = Some(NoiseSpec::from_snr_db(r.snr_db, a_ref, samples));
    Ok(model)
}

/// Voxel edge of the scene (m): as set, else λ_c / 8.
pub fn voxel_m(scene: &Scene, plan: &Plan) -> f64 {
    scene
        .spec
        .imaging
        .voxel_m
        .unwrap_or(plan.wavelength_center_m / 8.0)
}

/// The image grids of a scene: the main image (volume if given, else the slices) and the
/// slices when both are asked for.
pub fn image_grids(scene: &Scene, plan: &Plan) -> Result<(Grid, Option<Grid>), SceneError> {
    let im = &scene.spec.imaging;
    let t = &scene.spec.target;
    let v = voxel_m(scene, plan);
    let margin = plan.cross_range_resolution_m[0].max(plan.cross_range_resolution_m[1]);
    let slices = |offs: &[f64]| -> Result<Grid, SceneError> {
        let z = GridAxis::centered(WorldAxis::Z, t.center_m[2], 0.5 * t.size_m[1] + margin, v);
        let y = GridAxis::centered(WorldAxis::Y, t.center_m[1], 0.5 * t.size_m[0] + margin, v);
        let g = if offs.len() == 1 {
            Grid::new(vec![z, y], vec![(WorldAxis::X, t.center_m[0] + offs[0])])
        } else {
            let x = GridAxis {
                world: WorldAxis::X,
                origin_m: t.center_m[0] + offs[0],
                spacing_m: offs[1] - offs[0],
                len: offs.len(),
            };
            Grid::new(vec![x, z, y], vec![])
        };
        g.map_err(|e| scene.error("imaging.slice_offsets_m", e.to_string()))
    };
    let offs = im.slice_offsets_m.clone();
    let limit = 50_000_000usize;
    let check = |g: Grid, key: &str| -> Result<Grid, SceneError> {
        if g.len() > limit {
            Err(scene.error(
                key,
                format!(
                    "{} voxels exceed the limit of {limit}; use a larger imaging.voxel_m",
                    g.len()
                ),
            ))
        } else {
            Ok(g)
        }
    };
    match &im.volume {
        Some(vol) => {
            let c = vol.center_m.unwrap_or(t.center_m);
            let g = Grid::new(
                vec![
                    GridAxis::centered(WorldAxis::Z, c[2], 0.5 * vol.size_m[2], v),
                    GridAxis::centered(WorldAxis::Y, c[1], 0.5 * vol.size_m[1], v),
                    GridAxis::centered(WorldAxis::X, c[0], 0.5 * vol.size_m[0], v),
                ],
                vec![],
            )
            .map_err(|e| scene.error("imaging.volume", e.to_string()))?;
            let extra = match offs {
                Some(o) => Some(check(slices(&o)?, "imaging.slice_offsets_m")?),
                None => None,
            };
            Ok((check(g, "imaging.volume")?, extra))
        }
        None => Ok((
            check(
                slices(&offs.unwrap_or_else(|| vec![0.0]))?,
                "imaging.slice_offsets_m",
            )?,
            None,
        )),
    }
}

/// Where each non-box object should image. In stripmap every object is seen broadside-on
/// from the aperture point straight in front of it (its own synthetic aperture is centred
/// there), so its reference is taken from that viewpoint: a sphere's front, a link's
/// front line.
pub fn metric_objects(scene: &Scene, plan: &Plan) -> Vec<MetricObject> {
    let boresight = plan.R_WH() * Vec3::x();
    scene
        .scatterers()
        .into_iter()
        .filter_map(|(_, o)| {
            let p_WV = o.anchor() - boresight * plan.standoff_m;
            o.reference_seen_from(&p_WV).map(|reference| MetricObject {
                name: o.name().to_string(),
                reference,
            })
        })
        .collect()
}

/// The metrics settings of a plan: the resolution cell is the coarser cross-range
/// resolution.
pub fn metrics_config(plan: &Plan) -> MetricsConfig {
    MetricsConfig {
        resolution_cell_m: plan.cross_range_resolution_m[0].max(plan.cross_range_resolution_m[1]),
        ..MetricsConfig::default()
    }
}

/// An image and the complex values it is the magnitude of.
#[derive(Debug, Clone)]
pub struct FormedImage {
    /// Magnitude on the grid.
    pub image: Image,
    /// The complex image values, same order.
    pub complex: Vec<radar_model::Complex32>,
}

impl FormedImage {
    /// The image of complex values `complex` on `grid` (row-major), with its magnitude.
    pub fn from_complex(grid: &Grid, complex: Vec<radar_model::Complex32>) -> Self {
        Self {
            image: Image {
                grid: grid.clone(),
                values: complex.iter().map(|z| z.norm()).collect(),
            },
            complex,
        }
    }
}

/// The slab the imager sees through: of the scene's walls (and plastic shells' front
/// walls), the one that delays most, largest `(sqrt(ε_r) - 1) d` (the broadside one-way
/// excess path, m); the first such wall on a tie. The others are not compensated: a
/// thin shell behind a compensated wall shifts the image by its own `(n - 1) d` in range
/// (2 mm for the suitcase's 3 mm lid) and defocuses by the angular variation of its excess
/// `d (sqrt(n² - sin²θ) - cos θ)` (0.4 mm over 30° for the lid), well under a range cell.
pub fn imaging_slab(scene: &Scene) -> Option<radar_model::Slab> {
    let excess = |w: &radar_model::Wall| (w.material.permittivity.sqrt() - 1.0) * w.thickness_m;
    scene
        .walls()
        .iter()
        .fold(None::<&radar_model::Wall>, |best, w| match best {
            Some(b) if excess(b) >= excess(w) => Some(b),
            _ => Some(w),
        })
        .map(|w| radar_model::Slab {
            x_front_m: w.x_front_m,
            thickness_m: w.thickness_m,
            relative_permittivity: w.material.permittivity,
        })
}

/// Form an image from an acquisition on `grid`; with a `slab`, delays of voxels behind it
/// follow the refracted path (wall-aware backprojection).
pub fn form_image(
    acq: &Acquisition,
    window: radar_model::Window,
    oversample: usize,
    grid: &Grid,
    slab: Option<&radar_model::Slab>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<FormedImage, RadarError> {
    let compressor = RangeCompressor::new(acq.waveform, window, oversample);
    let pulses: Vec<BackprojectionPulse<'_>> = acq
        .pulses
        .iter()
        .map(|p| BackprojectionPulse {
            p_WTx: p.p_WTx,
            p_WRx: p.p_WRx,
            echo: &p.echo,
        })
        .collect();
    let complex = match slab {
        Some(sl) => radar_model::backproject_through(&compressor, &pulses, grid, sl, progress)?,
        None => backproject(&compressor, &pulses, grid, progress)?,
    };
    Ok(FormedImage::from_complex(grid, complex))
}

/// Range-migration imaging of a stripmap acquisition onto `grid`
/// (`[imaging] algorithm = "rma"`).
///
/// 1. **Lattice.** Range migration needs one pulse per point of a regular lattice in a
///    plane `x = x_a`. The plan's constant-speed pulses (the trapezoids' cruise, which
///    spans the aperture) are uniform along y in each slice with step `Δy = v / PRF`,
///    and the slices are `Δz` apart; the return sweeps' pulses need not fall on the
///    outward sweeps', so slice `i` sits at `y0 + δ_i + j Δy` with `0 ≤ δ_i < Δy`, undone
///    in the aperture spectrum ([`radar_model::range_migration_rows`]). The lattice keeps
///    the columns every slice covers; ramp pulses are not used.
/// 2. **Motion compensation.** Each pulse is moved from its *measured* phase centres to
///    its planned lattice point (the measured Tx–Rx baseline kept) by the first-order
///    correction at the target centre ([`radar_model::motion_compensate`]; through the
///    scene's first wall, that wall's delay is removed as seen at the target centre).
/// 3. **Omega-k** on a box covering the grid with 4 interpolation samples to spare,
///    range step `λ_min / 8`, cross-range step `Δy / 3`, `Δz / 3`.
/// 4. **Interpolation** onto the grid's voxels ([`radar_model::resample_onto`], carrier
///    `2 k_c` removed), so both algorithms give images on the same voxels, comparable by
///    the same metrics.
pub fn form_image_rma(
    acq: &Acquisition,
    plan: &Plan,
    window: radar_model::Window,
    grid: &Grid,
    slab: Option<&radar_model::Slab>,
) -> Result<FormedImage, RunError> {
    let grid_err = |reason: String| RunError::Radar(RadarError::Grid { reason });
    if acq.pulses.len() != plan.pulse_list.len() {
        return Err(grid_err(format!(
            "range migration needs one recorded pulse per planned pulse: {} recorded, {} planned",
            acq.pulses.len(),
            plan.pulse_list.len()
        )));
    }
    let dy = plan.pulse_spacing_m[0];
    let dz = plan.pulse_spacing_m[1];
    let cruise = |k: usize| {
        plan.pulse_list
            .get(k)
            .is_some_and(|p| p.v_WH.norm() >= plan.speed_mps * (1.0 - 1e-9))
    };
    // Per slice: the cruise pulses sorted along +y.
    let mut rows: Vec<Vec<usize>> = Vec::with_capacity(plan.segments.len());
    for seg in &plan.segments {
        let mut r: Vec<usize> = (seg.first_pulse..seg.first_pulse + seg.pulses)
            .filter(|&k| cruise(k))
            .collect();
        r.sort_by(|&a, &b| {
            plan.pulse_list[a]
                .p_WH
                .y
                .total_cmp(&plan.pulse_list[b].p_WH.y)
        });
        if r.len() < 2 {
            return Err(grid_err(format!(
                "slice {}: fewer than 2 constant-speed pulses; range migration needs a regular lattice",
                seg.index
            )));
        }
        rows.push(r);
    }
    let y_of = |k: usize| plan.pulse_list[k].p_WH.y;
    let tol = 1e-6 * dy;
    let y0 = rows
        .iter()
        .map(|r| y_of(r[0]))
        .fold(f64::NEG_INFINITY, f64::max);
    let y_end = rows
        .iter()
        .map(|r| y_of(r[r.len() - 1]))
        .fold(f64::INFINITY, f64::min);
    let mut first = Vec::with_capacity(rows.len());
    let mut offsets = Vec::with_capacity(rows.len());
    let mut ny = usize::MAX;
    for r in &rows {
        let f = r
            .iter()
            .position(|&k| y_of(k) >= y0 - tol)
            .unwrap_or(r.len());
        let Some(&k0) = r.get(f) else {
            return Err(grid_err("the slices share no stretch of aperture".into()));
        };
        let d = (y_of(k0) - y0).max(0.0);
        let n = ((y_end - y0 - d) / dy + 1e-6).floor() as i64 + 1;
        ny = ny.min(usize::try_from(n).unwrap_or(0)).min(r.len() - f);
        first.push(f);
        offsets.push(d);
    }
    if ny < 2 {
        return Err(grid_err(
            "the slices share fewer than 2 lattice columns".into(),
        ));
    }
    let x_a = plan.pulse_list[rows[0][0]].p_WH.x;
    let z0 = plan.pulse_list[rows[0][0]].p_WH.z;
    let nz = rows.len();
    let p_ref = Vec3::from(plan.target_center_m);
    // Move each lattice pulse onto its planned point.
    let mut echoes: Vec<Vec<radar_model::Complex32>> = Vec::with_capacity(nz * ny);
    let mut centres: Vec<(Vec3, Vec3)> = Vec::with_capacity(nz * ny);
    for (i, r) in rows.iter().enumerate() {
        for j in 0..ny {
            let k = r[first[i] + j];
            let rec = &acq.pulses[k];
            let p_lat = Vec3::new(x_a, y0 + offsets[i] + j as f64 * dy, z0 + i as f64 * dz);
            if (plan.pulse_list[k].p_WH - p_lat).norm() > 1e-6 * dy {
                return Err(grid_err(format!(
                    "pulse {k}: its planned position is not on the lattice (non-uniform cruise?)"
                )));
            }
            let mid = rec.p_WMid();
            let (tx, rx) = (p_lat + (rec.p_WTx - mid), p_lat + (rec.p_WRx - mid));
            let pulse = BackprojectionPulse {
                p_WTx: rec.p_WTx,
                p_WRx: rec.p_WRx,
                echo: &rec.echo,
            };
            echoes.push(radar_model::motion_compensate(
                &acq.waveform,
                &pulse,
                &tx,
                &rx,
                &p_ref,
                slab,
            ));
            centres.push((tx, rx));
        }
    }
    let pulses: Vec<BackprojectionPulse<'_>> = centres
        .iter()
        .zip(&echoes)
        .map(|((tx, rx), e)| BackprojectionPulse {
            p_WTx: *tx,
            p_WRx: *rx,
            echo: e,
        })
        .collect();
    let aperture = radar_model::PlanarAperture {
        x_m: x_a,
        y0_m: y0,
        z0_m: z0,
        dy_m: dy,
        dz_m: if nz > 1 { dz } else { dy },
        ny,
        nz,
    };
    let lambda_min = plan.wavelength_min_m;
    let dx = lambda_min / 8.0;
    let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in [0, grid.len().saturating_sub(1)] {
        let p = grid.position(k);
        x_lo = x_lo.min(p.x);
        x_hi = x_hi.max(p.x);
    }
    let spare = 6.0 * dx;
    let opts = radar_model::RmaOptions {
        window,
        x_min_m: x_lo - spare,
        x_max_m: x_hi + spare,
        x_spacing_m: dx,
        cross_upsample: 3,
    };
    let rma =
        radar_model::range_migration_rows(&acq.waveform, &aperture, &offsets, &pulses, &opts)?;
    let kc = TAU / acq.waveform.center_wavelength_m();
    let complex = radar_model::resample_onto(&rma, grid, 2.0 * kc)?;
    Ok(FormedImage::from_complex(grid, complex))
}

/// Image an acquisition of `scene` on `grid` the way the scene asks (`[imaging]`
/// algorithm, window, oversample; through the wall of [`imaging_slab`]). `progress`
/// counts voxels done (backprojection only).
pub fn form_scene_image(
    scene: &Scene,
    acq: &Acquisition,
    plan: &Plan,
    grid: &Grid,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<FormedImage, RunError> {
    let im = &scene.spec.imaging;
    let slab = imaging_slab(scene);
    match im.algorithm {
        Algorithm::Backprojection => Ok(form_image(
            acq,
            im.window,
            im.oversample.unwrap_or(8),
            grid,
            slab.as_ref(),
            progress,
        )?),
        Algorithm::Rma => form_image_rma(acq, plan, im.window, grid, slab.as_ref()),
    }
}

/// Image metrics of a formed image, from its complex values.
pub fn image_metrics(
    formed: &FormedImage,
    objects: &[MetricObject],
    cfg: &MetricsConfig,
) -> Result<Metrics, RunError> {
    metrics::evaluate_complex(&formed.image, &formed.complex, objects, cfg)
        .map_err(|e| RunError::Metrics(e.to_string()))
}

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

fn image_json(image: &Image) -> String {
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

/// PNG markers: (horizontal m, vertical m, label).
type Markers = Vec<(f64, f64, String)>;

/// Dynamic range shown in image PNGs (dB).
const PNG_DYNAMIC_RANGE_DB: f32 = 30.0;

fn to_db(v: &[f32], max: f32) -> Vec<f32> {
    v.iter()
        .map(|x| 20.0 * (x.max(f32::MIN_POSITIVE) / max).log10())
        .collect()
}

/// A projection of a 3-D image: max over `drop` (array axis index), keeping the other two
/// in order.
fn max_projection(image: &Image, drop: usize) -> (Vec<f32>, [usize; 2]) {
    let g = &image.grid;
    let keep: Vec<usize> = (0..3).filter(|&k| k != drop).collect();
    let shape = g.shape();
    let (r, c) = (shape[keep[0]], shape[keep[1]]);
    let mut out = vec![0f32; r * c];
    for (k, v) in image.values.iter().enumerate() {
        let idx = g.unravel(k);
        let o = idx[keep[0]] * c + idx[keep[1]];
        out[o] = out[o].max(*v);
    }
    (out, [keep[0], keep[1]])
}

/// Render an image as PNG: a 2-D image as it is; a 3-D one as maximum projections.
pub fn write_image_png(
    image: &Image,
    markers: &[(Vec3, String)],
    title: &str,
    path: &Path,
) -> Result<(), RasterError> {
    let g = &image.grid;
    let max = image.max().max(f32::MIN_POSITIVE);
    let range = (-PNG_DYNAMIC_RANGE_DB, 0.0);
    let label = |a: &GridAxis| format!("{} [m]", a.world.name());
    let extent = |a: &GridAxis| (a.coord(0), a.coord(a.len.saturating_sub(1)));
    let mk = |hw: WorldAxis, vw: WorldAxis| -> Markers {
        markers
            .iter()
            .map(|(p, n)| (p[hw.index()], p[vw.index()], n.clone()))
            .collect()
    };
    if g.axes.len() == 2 {
        let (v_ax, h_ax) = (&g.axes[0], &g.axes[1]);
        let db = to_db(&image.values, max);
        let m = mk(h_ax.world, v_ax.world);
        let (hl, vl) = (label(h_ax), label(v_ax));
        return raster::save_png(
            &[Heatmap {
                values_db: &db,
                rows: v_ax.len,
                cols: h_ax.len,
                h_range_m: extent(h_ax),
                v_range_m: extent(v_ax),
                h_label: &hl,
                v_label: &vl,
                title,
                db_range: range,
                markers: &m,
            }],
            path,
        );
    }
    // 3-D: project along the slowest axis and along the middle one.
    let views: Vec<(Vec<f32>, [usize; 2], String)> = [0usize, 1]
        .iter()
        .filter(|_| g.axes.len() == 3)
        .map(|&drop| {
            let (v, keep) = max_projection(image, drop);
            let t = format!("{title}: max over {}", g.axes[drop].world.name());
            (to_db(&v, max), keep, t)
        })
        .collect();
    let labels: Vec<(String, String, Markers)> = views
        .iter()
        .map(|(_, keep, _)| {
            let (va, ha) = (&g.axes[keep[0]], &g.axes[keep[1]]);
            (label(ha), label(va), mk(ha.world, va.world))
        })
        .collect();
    let panels: Vec<Heatmap<'_>> = views
        .iter()
        .zip(&labels)
        .map(|((db, keep, t), (hl, vl, m))| {
            let (va, ha) = (&g.axes[keep[0]], &g.axes[keep[1]]);
            Heatmap {
                values_db: db,
                rows: va.len,
                cols: ha.len,
                h_range_m: extent(ha),
                v_range_m: extent(va),
                h_label: hl,
                v_label: vl,
                title: t,
                db_range: range,
                markers: m,
            }
        })
        .collect();
    raster::save_png(&panels, path)
}

fn write_image_files(
    staging: &Staging,
    stem: &str,
    image: &Image,
    markers: &[(Vec3, String)],
    title: &str,
) -> Result<(), RunError> {
    let p = staging.path(&format!("{stem}.npy"));
    npy::write(&p, &image.grid.shape(), &image.values)
        .map_err(|source| OutputError::Io { path: p, source })?;
    staging.write_text(&format!("{stem}.json"), &image_json(image))?;
    let file = format!("{stem}.png");
    write_image_png(image, markers, title, &staging.path(&file))
        .map_err(|source| RunError::Raster { file, source })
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
}

/// Everything a run produced, before any file is written: what [`write_outputs`] writes,
/// what the visual log shows and what a Monte-Carlo study reduces.
#[derive(Debug, Clone)]
pub struct RunProducts {
    /// The seed the rig used.
    pub seed: u64,
    /// The plan.
    pub plan: Plan,
    /// The robot side of the plan, when the scene has a `[robot]`.
    pub robot: Option<RobotPlan>,
    /// What the rig recorded (and the truth, where it knows it).
    pub acq: Acquisition,
    /// The main image.
    pub formed: FormedImage,
    /// The extra slices image (`[imaging] slices`), if any.
    pub slices: Option<Image>,
    /// The objects the metrics looked at.
    pub objects: Vec<MetricObject>,
    /// Image metrics.
    pub metrics: Metrics,
    /// Pose and tracking errors.
    pub pose: PoseReport,
}

/// Options of [`execute`].
#[derive(Debug, Clone, Default)]
pub struct ExecuteOptions {
    /// Seed (default: the scene's).
    pub seed: Option<u64>,
    /// The rig.
    pub rig: RigKind,
    /// Show progress bars on a terminal.
    pub progress: bool,
    /// Arm recordings shared with other runs (a Monte-Carlo study); `None` simulates the
    /// arm for this run alone.
    pub arm_cache: Option<std::sync::Arc<crate::twin::ArmCache>>,
}

/// Run a scene end to end and write its outputs.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<RunSummary, RunError> {
    // A scene the planner refuses touches no file.
    let (plan, robot) = plan_scene_with_robot(scene)?;
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scene.spec.name));
    let staging = Staging::new(&out_dir)?;
    // The recording lands with the other files (staged); streams need no staging. The
    // scene goes out at once, so a spawned or connected viewer shows it while the rig runs.
    let rrd = staging.path(crate::visual::RRD_FILE);
    let rec = crate::visual::open(&opts.visual, &rrd)?;
    if let Some(rec) = &rec {
        crate::visual::log_setup(rec, scene)?;
    }
    let products = execute_planned(
        scene,
        plan,
        robot,
        &ExecuteOptions {
            seed: opts.seed,
            rig: opts.rig,
            progress: opts.progress,
            arm_cache: None,
        },
    )?;
    stage_outputs(scene, &products, &staging)?;
    if let Some(rec) = rec {
        crate::visual::log_results(&rec, scene, &products)?;
        crate::visual::close(rec)?;
    }
    let out_dir = staging.commit()?;
    Ok(RunSummary {
        out_dir,
        rig: products.acq.rig.clone(),
        plan: products.plan,
        metrics: products.metrics,
        pose: products.pose,
    })
}

/// Plan, acquire, image and evaluate a scene; writes nothing.
pub fn execute(scene: &Scene, opts: &ExecuteOptions) -> Result<RunProducts, RunError> {
    let (plan, robot) = plan_scene_with_robot(scene)?;
    execute_planned(scene, plan, robot, opts)
}

/// [`execute`] with the plan and the robot's check of it already made by
/// [`plan_scene_with_robot`], for the scene or for one that differs from it only in
/// settings the plan does not read (`[sensors]`, `[twin]`, `[errors]`): a Monte-Carlo
/// study plans once and runs many.
pub fn execute_planned(
    scene: &Scene,
    plan: Plan,
    robot: Option<RobotPlan>,
    opts: &ExecuteOptions,
) -> Result<RunProducts, RunError> {
    let model = echo_model(scene, &plan)?;
    let (grid, extra_slices) = image_grids(scene, &plan)?;
    let seed = opts.seed.unwrap_or_else(|| scene.seed());
    let sp = &scene.spec;
    let head = HeadGeometry {
        tx_rx_offset_m: sp.radar.tx_rx_offset_m,
    };
    let cross_polarised = sp.radar.polarisation.is_cross();
    let kind = match (opts.rig, &robot) {
        (RigKind::Auto, Some(_)) => RigKind::Twin,
        (RigKind::Auto, None) => RigKind::Ideal,
        (k, _) => k,
    };
    let mut rig: Box<dyn Rig> = match (kind, &robot) {
        (RigKind::Twin, Some(robot)) => {
            let spec = crate::twin::TwinSpec::for_scene(&robot.robot, scene)?;
            Box::new(crate::twin::TwinRig {
                radar: model,
                head,
                cross_polarised,
                seed,
                robot: robot.clone(),
                spec,
                arm_cache: opts.arm_cache.clone(),
            })
        }
        (RigKind::Twin, None) => {
            return Err(RunError::Scene(scene.error(
                "robot",
                "--rig twin needs a [robot] section in the scene (or use --rig ideal)",
            )));
        }
        _ => Box::new(IdealRig {
            radar: model,
            head,
            cross_polarised,
            seed,
        }),
    };

    let bars = crate::progress::Bars::new(opts.progress);
    let bar = bars.bar("acquire", plan.pulse_list.len() as u64);
    let mut acq = rig.acquire(&plan, &|done, _| bar.set_position(done as u64))?;
    bar.finish();
    let sigma = sp
        .errors
        .as_ref()
        .and_then(|e| e.phase_center_sigma_m)
        .unwrap_or(0.0);
    inject_phase_center_error(&mut acq, sigma, seed);

    let image_on = |g: &Grid, label: &'static str| -> Result<FormedImage, RunError> {
        let bar = bars.bar(label, g.len() as u64);
        let im = form_scene_image(scene, &acq, &plan, g, &|d| bar.set_position(d as u64))?;
        bar.finish();
        Ok(im)
    };
    let formed = image_on(&grid, "image")?;
    let slices = match &extra_slices {
        Some(g) => Some(image_on(g, "slices")?.image),
        None => None,
    };

    let objects = metric_objects(scene, &plan);
    let metrics = image_metrics(&formed, &objects, &metrics_config(&plan))?;
    let pose = pose_report(&acq, &plan);
    Ok(RunProducts {
        seed,
        plan,
        robot,
        acq,
        formed,
        slices,
        objects,
        metrics,
        pose,
    })
}

/// Add the scene's phase-centre error (`[errors] phase_center_sigma_m`, σ in m) to the
/// *measured* positions of an acquisition: pulse k's two measured phase centres move
/// together by e_k, whose three world components are i.i.d. N(0, σ²) from
/// `named_rng(seed, "phase-centre-error", k)`. The truth and the echoes are untouched, so
/// the imager focuses with a position error of exactly e_k. σ = 0 changes nothing.
///
/// For a scatterer seen along the unit line of sight u (Tx and Rx directions nearly
/// equal), the two-way path error is ≈ 2 u·e_k, with u·e_k ~ N(0, σ²) for any u; at
/// wavenumber k = 2π/λ the phase error is 4π u·e_k / λ of standard deviation
/// σ_φ = 4πσ/λ. The coherent sum over many pulses keeps the mean phasor
/// E[exp(jφ)] = exp(−σ_φ²/2) of its amplitude, i.e. a peak power loss of
/// exp(−(4πσ/λ)²) (valid for σ well below the range resolution, and while the loss stays
/// above the incoherent floor of ~1/N_pulses).
pub fn inject_phase_center_error(acq: &mut Acquisition, sigma_m: f64, seed: u64) {
    if sigma_m <= 0.0 {
        return;
    }
    for (k, p) in acq.pulses.iter_mut().enumerate() {
        let mut rng = crate::rng::named_rng(seed, "phase-centre-error", k as u64);
        let e = Vec3::new(
            radar_model::standard_normal(&mut rng),
            radar_model::standard_normal(&mut rng),
            radar_model::standard_normal(&mut rng),
        ) * sigma_m;
        p.p_WTx += e;
        p.p_WRx += e;
    }
}

/// Write a run's files into `out_dir` (staged, then moved into place at once); returns
/// the folder. No visual log (see [`crate::visual::write_rrd`]).
pub fn write_outputs(
    scene: &Scene,
    products: &RunProducts,
    out_dir: &Path,
) -> Result<PathBuf, RunError> {
    let staging = Staging::new(out_dir)?;
    stage_outputs(scene, products, &staging)?;
    Ok(staging.commit()?)
}

/// Write a run's files into a staging folder (committed by the caller).
pub fn stage_outputs(
    scene: &Scene,
    products: &RunProducts,
    staging: &Staging,
) -> Result<(), RunError> {
    let RunProducts {
        seed,
        plan,
        acq,
        formed,
        slices,
        objects,
        metrics,
        pose,
        ..
    } = products;
    let seed = *seed;
    let sp = &scene.spec;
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
    };
    staging.write_text("acquisition.json", &pretty(&aj))?;
    let markers: Vec<(Vec3, String)> = objects
        .iter()
        .map(|o| {
            let p = match o.reference {
                radar_model::Reference::Point(p) => p,
                radar_model::Reference::Segment(a, b) => 0.5 * (a + b),
            };
            (p, o.name.clone())
        })
        .collect();
    let title = format!("{} ({} dB)", sp.name, PNG_DYNAMIC_RANGE_DB);
    write_image_files(staging, "image", image, &markers, &title)?;
    if let Some(si) = slices {
        write_image_files(
            staging,
            "slices",
            si,
            &markers,
            &format!("{} slices", sp.name),
        )?;
    }
    let mut mj = serde_json::to_value(metrics).unwrap_or(serde_json::Value::Null);
    if let (Some(obj), Ok(p)) = (mj.as_object_mut(), serde_json::to_value(pose)) {
        obj.insert("rig".into(), serde_json::Value::String(acq.rig.clone()));
        obj.insert("pose".into(), p);
    }
    staging.write_text("metrics.json", &pretty(&mj))?;
    Ok(())
}

/// RMS and largest absolute error per world axis (m), and the RMS of the 3-D error.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorStats {
    /// RMS per axis x, y, z (m).
    pub rms_m: [f64; 3],
    /// Largest |error| per axis (m).
    pub max_m: [f64; 3],
    /// RMS of the error's length (m).
    pub rms_3d_m: f64,
}

impl ErrorStats {
    fn of(errs: &[Vec3]) -> Option<Self> {
        if errs.is_empty() {
            return None;
        }
        let n = errs.len() as f64;
        let mut rms = [0.0; 3];
        let mut max = [0.0f64; 3];
        for e in errs {
            for k in 0..3 {
                rms[k] += e[k] * e[k];
                max[k] = max[k].max(e[k].abs());
            }
        }
        let total = rms.iter().sum::<f64>();
        Some(Self {
            rms_m: rms.map(|v| (v / n).sqrt()),
            max_m: max,
            rms_3d_m: (total / n).sqrt(),
        })
    }
}

/// Pose figures of an acquisition: estimated vs true phase-centre mid-point (what the
/// imager was told vs where the antennas were) and true vs planned (how well the arm
/// tracked the plan).
#[derive(Debug, Clone, Serialize)]
pub struct PoseReport {
    /// Estimated − true mid-point of the phase centres; null when the rig knows no truth.
    pub pose_error: Option<ErrorStats>,
    /// True − planned mid-point; null when the rig knows no truth.
    pub tracking_error: Option<ErrorStats>,
}

/// The pose report of an acquisition against its plan.
pub fn pose_report(acq: &Acquisition, plan: &Plan) -> PoseReport {
    let Some(truth) = &acq.truth else {
        return PoseReport {
            pose_error: None,
            tracking_error: None,
        };
    };
    let pose: Vec<Vec3> = acq
        .pulses
        .iter()
        .zip(truth)
        .map(|(m, t)| m.p_WMid() - t.p_WMid())
        .collect();
    let track: Vec<Vec3> = truth
        .iter()
        .zip(&plan.pulse_list)
        .map(|(t, p)| t.p_WMid() - p.p_WH)
        .collect();
    PoseReport {
        pose_error: ErrorStats::of(&pose),
        tracking_error: ErrorStats::of(&track),
    }
}

/// Pretty JSON of a value. Our types hold only numbers, strings and containers, which
/// serde_json always encodes (a non-finite float becomes `null`).
pub fn pretty<T: Serialize>(v: &T) -> String {
    serde_json::to_string_pretty(v).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}
