//! `--rig`: the rig a run uses, chosen here, outside the pipeline, which only sees
//! `&mut dyn Rig`.

use planner::Plan;
use sim_core::{Recording, Rig, RobotPlan, RunError, Scene};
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

/// `twin run --rig`: a simulated rig, or `replay:PATH` (a run folder or a CPHD file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunRig {
    /// A simulated rig.
    Sim(RigArg),
    /// Replay the recording at this path.
    Replay(PathBuf),
}

/// Parse `--rig` of `twin run`: `auto`, `twin`, `ideal` or `replay:PATH`.
pub fn parse_run_rig(s: &str) -> Result<RunRig, String> {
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
                "{s:?}: expected auto, twin, ideal or replay:PATH (a run folder or a .cphd file)"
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
