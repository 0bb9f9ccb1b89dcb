//! Acquisition → image → metrics: grids, backprojection and range migration of a scene.

use crate::error::RunError;
use crate::rig::Acquisition;
use crate::scene::{Algorithm, Scene, SceneError};
use planner::{Plan, Vec3};
use radar_model::metrics::{self, MetricObject, Metrics, MetricsConfig};
use radar_model::{
    BackprojectionPulse, Grid, GridAxis, Image, RadarError, RangeCompressor, WorldAxis, backproject,
};
use std::f64::consts::TAU;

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

/// Where each non-box object should image: its reference (a sphere's front, a link's front
/// line) seen from the middle of its synthetic aperture ([`crate::viewpoint_W`]: in
/// stripmap the aperture point straight in front of it).
pub fn metric_objects(scene: &Scene, plan: &Plan) -> Vec<MetricObject> {
    scene
        .scatterers()
        .into_iter()
        .filter_map(|(_, o)| {
            o.reference_seen_from(&crate::plan::viewpoint_W(plan, &o.anchor()))
                .map(|reference| MetricObject {
                    name: o.name().to_string(),
                    reference,
                })
        })
        .collect()
}

/// The metrics settings of a plan: the resolution cell is the finer cross-range
/// resolution, so an object's peak is looked for within a quarter of the sharpest cell (a
/// steered or arc plan resolves 2 cm across and 19 cm in height: a quarter of the coarser
/// would take a neighbour 5 cm away for the object's own peak). Equal for the shipped
/// stripmap scenes, whose beams are round.
pub fn metrics_config(plan: &Plan) -> MetricsConfig {
    MetricsConfig {
        resolution_cell_m: plan.cross_range_resolution_m[0].min(plan.cross_range_resolution_m[1]),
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

/// The walls as the imager assumes them: the slab of `[imaging.wall]` (laterally
/// unbounded, refracting only: an estimate has no face echo to model), none with
/// `[imaging] free_space = true`, else the scene's walls (`kind = "wall"` objects and the
/// front walls of dielectric shells).
pub fn imaging_walls(scene: &Scene) -> Vec<radar_model::Wall> {
    let im = &scene.spec.imaging;
    match (im.wall, im.free_space) {
        (Some(w), _) => vec![radar_model::Wall {
            name: "imaging wall".into(),
            x_front_m: w.x_front_m,
            thickness_m: w.thickness_m,
            center_yz_m: [0.0, 0.0],
            size_yz_m: [f64::INFINITY, f64::INFINITY],
            material: radar_model::media::Dielectric {
                permittivity: w.permittivity,
                loss_tangent: w.loss_tangent.unwrap_or(0.0),
            },
            reflects: false,
        }],
        (None, Some(true)) => Vec::new(),
        _ => scene.walls(),
    }
}

/// The slab the imager sees through: of [`imaging_walls`], the one that delays most,
/// largest `(sqrt(ε_r) - 1) d` (the broadside one-way excess path, m); the first such wall
/// on a tie. The others are not compensated: a thin shell behind a compensated wall shifts
/// the image by its own `(n - 1) d` in range (2 mm for the suitcase's 3 mm lid) and
/// defocuses by the angular variation of its excess `d (sqrt(n² - sin²θ) - cos θ)` (0.4 mm
/// over 30° for the lid), well under a range cell.
pub fn imaging_slab(scene: &Scene) -> Option<radar_model::Slab> {
    let excess = |w: &radar_model::Wall| (w.material.permittivity.sqrt() - 1.0) * w.thickness_m;
    imaging_walls(scene)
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
    let cleaned;
    let acq = match im.background {
        Some(crate::scene::Background::Mean) => {
            cleaned = crate::background::without_mean(acq);
            &cleaned
        }
        _ => acq,
    };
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

/// The running backprojection image of a scan on one grid, the way the scene images
/// (window, oversample, through the wall of [`imaging_slab`]), fed the measured pulses as
/// they arrive ([`radar_model::RunningBackprojection`]: bit-identical to imaging them all
/// at once). With `[imaging] algorithm = "rma"` it still backprojects: range migration
/// needs the whole lattice.
#[derive(Debug)]
pub struct RunningImage {
    inner: radar_model::RunningBackprojection,
    grid: Grid,
}

impl RunningImage {
    /// An empty image of `scene` on `grid` for pulses of `waveform`.
    pub fn new(
        scene: &Scene,
        waveform: radar_model::Waveform,
        grid: &Grid,
    ) -> Result<Self, RunError> {
        let im = &scene.spec.imaging;
        let compressor = RangeCompressor::new(waveform, im.window, im.oversample.unwrap_or(8));
        Ok(Self {
            inner: radar_model::RunningBackprojection::new(compressor, grid, imaging_slab(scene)),
            grid: grid.clone(),
        })
    }

    /// Add the next pulses (in firing order).
    pub fn add(&mut self, pulses: &[crate::rig::PulseRecord]) -> Result<(), RunError> {
        let bp: Vec<BackprojectionPulse<'_>> = pulses
            .iter()
            .map(|p| BackprojectionPulse {
                p_WTx: p.p_WTx,
                p_WRx: p.p_WRx,
                echo: &p.echo,
            })
            .collect();
        Ok(self.inner.add(&bp)?)
    }

    /// Pulses in the image.
    pub fn pulses(&self) -> usize {
        self.inner.pulses()
    }

    /// The image so far.
    pub fn formed(&self) -> FormedImage {
        FormedImage::from_complex(&self.grid, self.inner.image())
    }
}
