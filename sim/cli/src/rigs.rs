//! `--rig`: the rig a run uses, chosen here, outside the pipeline, which only sees
//! `&mut dyn Rig`.

use planner::Plan;
use sim_core::{Recording, Rig, RobotPlan, RunError, Scene};
use sim_hw::{PortSpec, R17Config, R17Rig};
use sim_physics::RigKind;
use std::path::PathBuf;

/// The simulated `--rig` values (`twin run` and `twin mc`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum RigArg {
    /// The physics twin when the scene has a `[robot]`, else the ideal rig.
    #[default]
    Auto,
    /// The physics twin: the arm in rapier, steppers, encoders, IMU, pose estimation.
    Twin,
    /// Exact kinematic following of the plan, no physics, no pose noise.
    Ideal,
}

impl RigArg {
    /// The simulated rig it names.
    pub fn kind(self) -> RigKind {
        match self {
            RigArg::Auto => RigKind::Auto,
            RigArg::Twin => RigKind::Twin,
            RigArg::Ideal => RigKind::Ideal,
        }
    }
}

/// `twin run --rig`: a simulated rig, `replay:PATH` (a run folder or a CPHD file) or
/// `r17:PORT` (the real arm, or the virtual R17).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunRig {
    /// A simulated rig.
    Sim(RigArg),
    /// Replay the recording at this path.
    Replay(PathBuf),
    /// The R17 on this port.
    R17(PortSpec),
}

/// How `--rig r17:PORT` talks to the arm.
#[derive(Debug, Clone, Default)]
pub struct R17Options {
    /// `--r17-config FILE.toml`.
    pub config: Option<PathBuf>,
    /// `--r17-time-scale K`: the controller's clock runs K times faster (a virtual R17's
    /// `--time-scale`); timeouts shrink with it.
    pub time_scale: f64,
    /// `--home`: calibrate and home at start-up.
    pub home: bool,
}

/// Parse `--rig` of `twin run`: `auto`, `twin`, `ideal`, `replay:PATH` or `r17:PORT`.
pub fn parse_run_rig(s: &str) -> Result<RunRig, String> {
    if let Some(port) = s.strip_prefix("r17:") {
        return PortSpec::parse(port).map(RunRig::R17);
    }
    if let Some(path) = s.strip_prefix("replay:") {
        if path.is_empty() {
            return Err(
                "replay: needs a path, e.g. replay:out/suitcase or replay:scan.cphd".into(),
            );
        }
        return Ok(RunRig::Replay(PathBuf::from(path)));
    }
    <RigArg as clap::ValueEnum>::from_str(s, false)
        .map(RunRig::Sim)
        .map_err(|_| {
            format!(
                "{s:?}: expected auto, twin, ideal, replay:PATH (a run folder or a .cphd file) or r17:PORT (a serial device or tcp://HOST:PORT)"
            )
        })
}

/// Build the simulated rig `arg` names for `scene` and its `plan`, seeded `seed`.
pub fn make_rig(
    arg: RigArg,
    scene: &Scene,
    plan: &Plan,
    robot: Option<&RobotPlan>,
    seed: u64,
) -> Result<Box<dyn Rig>, RunError> {
    sim_physics::build_rig(arg.kind(), scene, plan, robot, seed, None)
}

/// Read the recording at `path` and check it against `scene` and its `plan`.
pub fn load_replay(
    path: &std::path::Path,
    scene: &Scene,
    plan: &Plan,
) -> anyhow::Result<Recording> {
    let rec = sim_core::read_recording(path)?;
    rec.check_scene(scene, plan)?;
    Ok(rec)
}

/// The R17 rig for `scene` and its checked plan, on `port`.
pub fn make_r17_rig(
    port: &PortSpec,
    opts: &R17Options,
    scene: &Scene,
    plan: &Plan,
    robot: Option<&RobotPlan>,
) -> anyhow::Result<R17Rig> {
    let robot = robot.ok_or_else(|| {
        scene.error(
            "robot",
            "--rig r17 flies the plan checked on the scene's [robot]: add one",
        )
    })?;
    let config = R17Config::read_or_default(opts.config.as_deref())?;
    let spec = sim_physics::TwinSpec::for_scene(&robot.robot, scene)?;
    let sag = spec.sag_model(&robot.robot, &robot.config.X_WB);
    Ok(R17Rig {
        port: port.clone(),
        config,
        time_scale: opts.time_scale,
        home: opts.home,
        robot: robot.clone(),
        estimator: spec.estimator,
        imu_link: spec.imu_link,
        head: scene.head_geometry(),
        waveform: sim_core::echo_model(scene, plan)?.waveform,
        prf_hz: plan.prf_hz,
        sag,
    })
}
