//! `twin run --adaptive`: the cognitive loop (sim_cognitive) on the rig `--rig` names,
//! its scans written as run folders beside `decisions.json`, a top-level `metrics.json`
//! and one Rerun timeline of decisions and running images.

use crate::progress::Bars;
use crate::rigs::{RunRig, make_r17_rig, make_rig};
use crate::run::{RunOptions, out_dir_of};
use serde::Serialize;
use sim_cognitive::{
    AdaptiveError, AdaptiveOptions, AdaptiveRun, Decision, Observer, PolicyOptions, WallSampling,
    run_adaptive,
};
use sim_core::{FormedImage, RunError, Scene, Staging, pretty, stage_outputs};
use sim_viz::visual;
use std::path::PathBuf;

/// The adaptive run's decisions.
pub const DECISIONS_JSON: &str = "decisions.json";

/// `--wall-sampling`: [`sim_cognitive::WallSampling`] on the command line.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum WallSamplingArg {
    /// The beam rule in air, unchanged by the wall.
    #[default]
    Air,
    /// The paper's λ_min / sqrt(ε) rule.
    Medium,
}

impl From<WallSamplingArg> for WallSampling {
    fn from(a: WallSamplingArg) -> Self {
        match a {
            WallSamplingArg::Air => WallSampling::Air,
            WallSamplingArg::Medium => WallSampling::Medium,
        }
    }
}

/// Settings of `--adaptive`.
#[derive(Debug, Clone, Copy, Default)]
pub struct AdaptiveArgs {
    /// `--budget-s T`.
    pub budget_s: Option<f64>,
    /// `--goal-resolution-m R`.
    pub goal_resolution_m: Option<f64>,
    /// `--wall-sampling`.
    pub wall_sampling: WallSamplingArg,
    /// `--polarimetric`.
    pub polarimetric: bool,
    /// `--goal-snr-db DB`.
    pub goal_snr_db: Option<f64>,
}

/// The rigs an adaptive run can fly (a replay cannot: the loop decides where to scan).
enum LiveRig<'a> {
    Sim(crate::rigs::RigArg),
    R17(&'a sim_hw::PortSpec),
}

/// What the adaptive run reports.
pub struct AdaptiveSummary {
    /// Where the files are.
    pub out_dir: PathBuf,
    /// The run.
    pub run: AdaptiveRun,
}

/// The top-level `metrics.json` of an adaptive run.
#[derive(Debug, Clone, Serialize)]
struct AdaptiveMetrics<'a> {
    observation_time_s: f64,
    /// Each final image's metrics, as `twin run` writes them (also in its folder).
    images: Vec<ImageMetrics<'a>>,
    /// Each object of the scene (where the scene lists them) in the final image whose
    /// area holds it.
    objects: Vec<sim_cognitive::ObjectResult>,
}

#[derive(Debug, Clone, Serialize)]
struct ImageMetrics<'a> {
    scan: &'a str,
    /// True when the metrics are of the scan's combined image (the survey's pulses and
    /// its own: `<scan>-combined/`).
    combined: bool,
    metrics: &'a radar_model::metrics::Metrics,
}

/// Run the cognitive loop on `scene` and write its outputs.
pub fn run(
    scene: &Scene,
    opts: &RunOptions,
    args: AdaptiveArgs,
) -> anyhow::Result<AdaptiveSummary> {
    if scene.channels().len() > 1 {
        return Err(scene
            .error(
                "radar.polarisations",
                "--adaptive flies one channel: use a single-channel scene (polarisation = \"VV\", ...)",
            )
            .into());
    }
    let live = match &opts.rig {
        RunRig::Replay(p) => anyhow::bail!(crate::BadArgs(format!(
            "--adaptive decides where to scan next: it cannot replay a recording ({})",
            p.display()
        ))),
        RunRig::Sim(arg) => LiveRig::Sim(*arg),
        RunRig::R17(port) => LiveRig::R17(port),
    };
    let seed = opts.seed.unwrap_or_else(|| scene.seed());
    let staging = Staging::new(&out_dir_of(scene, opts)).map_err(RunError::from)?;
    let rrd = staging.path(visual::RRD_FILE);
    let rec = visual::open(&opts.visual, &rrd)?;
    if let Some(rec) = &rec {
        visual::log_setup(rec, scene)?;
    }
    let mut rigs = |s: &Scene,
                    plan: &planner::Plan,
                    robot: Option<&sim_core::RobotPlan>,
                    seed: u64|
     -> Result<Box<dyn sim_core::Rig>, RunError> {
        match live {
            LiveRig::Sim(arg) => make_rig(arg, s, plan, robot, seed),
            LiveRig::R17(port) => make_r17_rig(port, &opts.r17, s, plan, robot)
                .map(|r| Box::new(r) as Box<dyn sim_core::Rig>)
                .map_err(|e| {
                    RunError::Rig(sim_core::RigError::Hardware {
                        reason: e.to_string(),
                    })
                }),
        }
    };
    let bars = Bars::new(opts.progress);
    let mut observer = Visual {
        rec: rec.as_ref(),
        err: None,
    };
    let run = run_adaptive(
        scene,
        &mut rigs,
        &AdaptiveOptions {
            policy: PolicyOptions {
                budget_s: args.budget_s,
                goal_resolution_m: args.goal_resolution_m,
                live_every: opts
                    .live_image_every
                    .unwrap_or(PolicyOptions::default().live_every),
                wall_sampling: args.wall_sampling.into(),
                polarimetric: args.polarimetric,
                goal_snr_db: args.goal_snr_db,
                ..PolicyOptions::default()
            },
            seed,
            progress: &bars,
        },
        &mut observer,
    )
    .map_err(|e| match e {
        AdaptiveError::Survey(s) => anyhow::Error::from(s),
        AdaptiveError::Run {
            source: RunError::Scene(s),
            ..
        } => s.into(),
        other => anyhow::Error::from(other),
    })?;
    if let Some(e) = observer.err {
        return Err(e.into());
    }
    let scans = std::iter::once(&run.survey)
        .chain(&run.survey_free_space)
        .chain(&run.locals);
    for scan in scans {
        let combined = scan
            .combined
            .iter()
            .map(|c| (format!("{}-combined", scan.label), c));
        for (label, products) in
            std::iter::once((scan.label.clone(), &scan.products)).chain(combined)
        {
            let sub = Staging::new(&staging.path(&label)).map_err(RunError::from)?;
            stage_outputs(products, &sub)?;
            sim_viz::stage_pngs(&scan.scene, products, &sub)?;
            sub.commit().map_err(RunError::from)?;
        }
    }
    staging
        .write_text(DECISIONS_JSON, &pretty(&run.decisions))
        .map_err(RunError::from)?;
    let metrics = AdaptiveMetrics {
        observation_time_s: run.decisions.observation_time_s,
        images: run
            .locals
            .iter()
            .map(|s| ImageMetrics {
                scan: &s.label,
                combined: s.combined.is_some(),
                metrics: &s.combined.as_ref().unwrap_or(&s.products).metrics,
            })
            .collect(),
        objects: sim_cognitive::final_objects(&run)?,
    };
    staging
        .write_text("metrics.json", &pretty(&metrics))
        .map_err(RunError::from)?;
    if let Some(rec) = rec {
        visual::close(rec)?;
    }
    let out_dir = staging.commit().map_err(RunError::from)?;
    if let Some(reason) = run.fault.clone() {
        let pulses = std::iter::once(&run.survey)
            .chain(&run.locals)
            .map(|s| s.products.acq.pulses.len())
            .sum();
        return Err(crate::run::HardwareFault {
            reason,
            pulses,
            out_dir,
        }
        .into());
    }
    Ok(AdaptiveSummary { out_dir, run })
}

/// The visual log as the loop's observer: running images per scan and the decisions.
struct Visual<'a> {
    rec: Option<&'a visual::Recording>,
    err: Option<visual::VisualError>,
}

impl Observer for Visual<'_> {
    fn running_image(&mut self, label: &str, image: &FormedImage, pulses: usize, t_s: f64) {
        if let (Some(rec), None) = (self.rec, &self.err) {
            let entity = format!("adaptive/{label}/image");
            self.err = visual::log_image_at(rec, &entity, &image.image, pulses, t_s).err();
        }
    }

    fn decision(&mut self, d: &Decision) {
        if let (Some(rec), None) = (self.rec, &self.err) {
            let text = format!(
                "{:?} {}: {}",
                d.action,
                d.scan.as_deref().unwrap_or("-"),
                d.reason
            );
            self.err = visual::log_decision(rec, d.t_s, &text).err();
        }
    }
}
