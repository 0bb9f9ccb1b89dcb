//! The arm's solver seen from the twin: one trait over the two multibody solvers
//! ([`ArmSim`], rapier's multibody; [`ReducedArm`], reduced coordinates), chosen per scene
//! by `[twin] solver` ([`ArmSolver`]).

pub use crate::arm::DriveLaw;
use crate::arm::{ArmError, ArmModel, ArmSim, JointDrive};
use crate::reduced::ReducedArm;
use nalgebra::{Isometry3, Vector3};
pub use sim_core::ArmSolver;

/// A simulated serial arm: its state, its links' motion, one step at a time.
pub trait ArmDynamics {
    /// Simulated time (s).
    fn time_s(&self) -> f64;
    /// Joint angles (rad).
    fn q(&self) -> &[f64];
    /// Joint speeds (rad/s).
    fn qdot(&self) -> &[f64];
    /// The drives' rotor angles in joint units (rad): the motor side of a two-mass
    /// transmission, the joint angle on a rigid drive train.
    fn motor_q(&self) -> &[f64] {
        self.q()
    }
    /// Pose of link `k` in W (0: the base; k ≥ 1: the child of joint k-1).
    fn X_WL(&self, k: usize) -> Option<Isometry3<f64>>;
    /// Linear velocity of link k's frame origin (m/s) and angular velocity (rad/s), in W.
    fn velocity_WL(&self, k: usize) -> Option<(Vector3<f64>, Vector3<f64>)>;
    /// Set the joint speeds (rad/s), one per joint.
    fn set_qdot(&mut self, qdot: &[f64]) -> Result<(), ArmError>;
    /// Advance one step with a drive per joint.
    fn step_drives(&mut self, drives: &[JointDrive]) -> Result<(), ArmError>;
    /// Advance one step with joint torques `tau` (N·m).
    fn step(&mut self, tau: &[f64]) -> Result<(), ArmError> {
        let drives: Vec<JointDrive> = tau.iter().map(|t| JointDrive::torque(*t)).collect();
        self.step_drives(&drives)
    }
    /// Advance one step, the drives from `law(t, q, q̇, out)`: one drive per joint for the
    /// (sub-)step that ends `t` (s) after the step's start, at that (sub-)step's starting
    /// state. rapier's arm asks once (t = the step), the reduced arm once per sub-step
    /// (twice: predictor and corrector, [`ReducedArm::step_with`]).
    fn step_law(&mut self, law: &mut DriveLaw<'_>) -> Result<(), ArmError>;
}

/// The reduced arm's default drive rate (Hz, `[twin] drive_hz`): each physics step is cut
/// into `ceil(drive_hz / physics_hz)` sub-steps for the drive law. At 8 kHz the suitcase's
/// figures no longer move with the physics rate from 0.5 to 8 kHz (BENCHMARKS.md).
pub const DRIVE_RATE_HZ: f64 = 8000.0;

macro_rules! delegate {
    ($t:ty $(, $extra:ident)*) => {
        impl ArmDynamics for $t {
            fn time_s(&self) -> f64 {
                <$t>::time_s(self)
            }
            fn q(&self) -> &[f64] {
                <$t>::q(self)
            }
            fn qdot(&self) -> &[f64] {
                <$t>::qdot(self)
            }
            fn X_WL(&self, k: usize) -> Option<Isometry3<f64>> {
                <$t>::X_WL(self, k)
            }
            fn velocity_WL(&self, k: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
                <$t>::velocity_WL(self, k)
            }
            fn set_qdot(&mut self, qdot: &[f64]) -> Result<(), ArmError> {
                <$t>::set_qdot(self, qdot)
            }
            fn step_drives(&mut self, drives: &[JointDrive]) -> Result<(), ArmError> {
                <$t>::step_drives(self, drives)
            }
            fn step_law(&mut self, law: &mut DriveLaw<'_>) -> Result<(), ArmError> {
                <$t>::step_law(self, law)
            }
            $(fn $extra(&self) -> &[f64] {
                <$t>::$extra(self)
            })*
        }
    };
}

delegate!(ArmSim);
delegate!(ReducedArm, motor_q);

/// The arm `model` at joint angles `q0` (rad), at rest, stepping `dt_s` (s) under gravity
/// `g_W` (m/s²), simulated by `solver`; the reduced arm evaluates its drives at `drive_hz`
/// (Hz) or faster.
pub fn build_arm(
    solver: ArmSolver,
    model: ArmModel,
    q0: &[f64],
    dt_s: f64,
    g_W: Vector3<f64>,
    drive_hz: f64,
) -> Result<Box<dyn ArmDynamics>, ArmError> {
    Ok(match solver {
        ArmSolver::Rapier => Box::new(ArmSim::new(model, q0, dt_s, g_W)?),
        ArmSolver::Reduced => {
            let mut arm = ReducedArm::new(model, q0, dt_s, g_W)?;
            arm.set_substeps((drive_hz * dt_s - 1e-9).ceil().max(1.0) as usize);
            Box::new(arm)
        }
    })
}
