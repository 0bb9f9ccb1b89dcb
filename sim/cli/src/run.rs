//! `twin run`: plan, rig, acquisition, image, metrics, files and the visual log.

use crate::progress::Bars;
use crate::rigs::{RunRig, load_replay, make_rig};
use planner::Plan;
use radar_model::metrics::Metrics;
use sim_core::{
    ExecuteOptions, FormedImage, LiveImage, PoseReport, RunError, Scene, Staging, execute_planned,
    plan_scene_with_robot, stage_outputs,
};
use sim_viz::visual::{self, VisualSinks};
use std::path::{Path, PathBuf};

/// Options of [`run`].
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (default `out/<scene name>`).
    pub out_dir: Option<PathBuf>,
    /// Seed (default: the scene's).
    pub seed: Option<u64>,
    /// The rig.
    pub rig: RunRig,
    /// Show progress bars on a terminal.
    pub progress: bool,
    /// Where the visual log goes: `twin run` writes [`visual::RRD_FILE`] into the output
    /// folder unless `--no-rrd`.
    pub visual: VisualSinks,
    /// Log the running image to the visual log every this many pulses.
    pub live_image_every: Option<usize>,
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

/// Run a scene end to end and write its outputs: the files are staged and moved into place
/// when every one is written.
pub fn run(scene: &Scene, opts: &RunOptions) -> anyhow::Result<RunSummary> {
    // A scene the planner refuses touches no file.
    let (plan, robot) = plan_scene_with_robot(scene)?;
    // A replay is read and checked whole before any file is touched; it keeps the seed
    // of the run it replays unless --seed says otherwise.
    let (mut rig, seed): (Box<dyn sim_core::Rig>, u64) = match &opts.rig {
        RunRig::Replay(path) => {
            let rec = load_replay(path, scene, &plan)?;
            let seed = opts.seed.or(rec.seed).unwrap_or_else(|| scene.seed());
            (Box::new(sim_core::ReplayRig::new(rec)), seed)
        }
        RunRig::Sim(arg) => {
            let seed = opts.seed.unwrap_or_else(|| scene.seed());
            (make_rig(*arg, scene, &plan, robot.as_ref(), seed)?, seed)
        }
    };
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scene.spec.name));
    let staging = Staging::new(&out_dir).map_err(RunError::from)?;
    // The recording lands with the other files (staged); streams need no staging. The
    // scene goes out at once, so a spawned or connected viewer shows it while the rig runs.
    let rrd = staging.path(visual::RRD_FILE);
    let rec = visual::open(&opts.visual, &rrd)?;
    if let Some(rec) = &rec {
        visual::log_setup(rec, scene)?;
    }
    let bars = Bars::new(opts.progress);
    let mut live_err = None;
    let mut sink = |im: &FormedImage, pulses: usize, t_s: f64| {
        if let (Some(rec), None) = (&rec, &live_err) {
            live_err = visual::log_live_image(rec, &im.image, pulses, t_s).err();
        }
    };
    let live = match (opts.live_image_every, &rec) {
        (Some(every), Some(_)) => Some(LiveImage {
            every,
            sink: &mut sink,
        }),
        _ => None,
    };
    let products = execute_planned(
        scene,
        plan,
        robot,
        rig.as_mut(),
        ExecuteOptions {
            seed,
            progress: &bars,
            live,
        },
    )?;
    if let Some(e) = live_err {
        return Err(e.into());
    }
    stage_outputs(&products, &staging)?;
    sim_viz::stage_pngs(scene, &products, &staging)?;
    if let Some(rec) = rec {
        visual::log_results(&rec, scene, &products)?;
        visual::close(rec)?;
    }
    let out_dir = staging.commit().map_err(RunError::from)?;
    Ok(RunSummary {
        out_dir,
        rig: products.acq.rig.clone(),
        plan: products.plan,
        metrics: products.metrics,
        pose: products.pose,
    })
}
