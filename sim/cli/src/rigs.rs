//! `--rig`: the rig a run uses, chosen here, outside the pipeline, which only sees
//! `&mut dyn Rig`.

use planner::Plan;
use sim_core::{Rig, RobotPlan, RunError, Scene};
use sim_physics::RigKind;

/// The `--rig` values.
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

/// Build the rig `arg` names for `scene` and its `plan`, seeded `seed`.
pub fn make_rig(
    arg: RigArg,
    scene: &Scene,
    plan: &Plan,
    robot: Option<&RobotPlan>,
    seed: u64,
) -> Result<Box<dyn Rig>, RunError> {
    sim_physics::build_rig(arg.kind(), scene, plan, robot, seed, None)
}
