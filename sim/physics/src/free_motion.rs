//! The twin's arm physics on its own, for checks by other rigid-body codes
//! (`twin robot simulate`): a URDF's arm from a state `(q₀, q̇₀)` under gravity −z and
//! constant joint torques, stepped by the same solver the twin flies scans with
//! ([`crate::dynamics`]).
//!
//! With the drives off the drive trains are detached: no rotor inertia (armature), no
//! viscous damping, no friction, so the joints are passive and the motion is the URDF's
//! rigid-body dynamics alone, `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ`, what Pinocchio's ABA or
//! MuJoCo integrate from the same file. With the drives on, each joint carries its R17
//! stepper ([`TwinSpec::r17_defaults`]) energised and holding the step nearest `q₀`, with
//! its rotor inertia, damping and friction: the arm the twin scans with, at rest.

use crate::arm::{ArmError, JointDrive};
use crate::dynamics::{ArmDynamics, ArmSolver, build_arm};
use crate::stepper::Stepper;
use crate::twin::{TwinModelError, TwinSpec, arm_model};
use nalgebra::{Isometry3, Vector3};
use planner::Robot;
use serde::Serialize;
use sim_core::sensors::imu::{ImuSpec, STANDARD_GRAVITY_MPS2};

/// Most steps one simulation records (10 million: 2 h at 1 kHz, ~1 GB of output).
pub const MAX_STEPS: f64 = 1e7;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct FreeMotionOptions {
    /// Initial joint angles (rad), one per actuated joint in URDF order.
    pub q0_rad: Vec<f64>,
    /// Initial joint speeds (rad/s).
    pub qd0_radps: Vec<f64>,
    /// Constant joint torques (N·m); empty for none.
    pub torque_nm: Vec<f64>,
    /// Drive trains attached (module docs).
    pub drives: bool,
    /// Simulated time (s, > 0).
    pub duration_s: f64,
    /// Physics rate (Hz, > 0): one step of 1/rate_hz each.
    pub rate_hz: f64,
    /// The multibody solver.
    pub solver: ArmSolver,
}

/// The simulated motion: one row per step, the initial state first.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeMotion {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Joint angles (rad), rows in time, columns the actuated joints in URDF order.
    pub q_rad: Vec<Vec<f64>>,
    /// Joint speeds (rad/s), laid out like `q_rad`.
    pub qd_radps: Vec<Vec<f64>>,
}

/// Why a free motion cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FreeMotionError {
    /// An option is out of range.
    #[error("{name}: {reason}")]
    Invalid {
        /// The option (`q0`, `qd0`, `torque`, `duration_s`, `rate_hz`).
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The URDF cannot become a simulated arm.
    #[error(transparent)]
    Model(#[from] TwinModelError),
    /// The simulation failed.
    #[error(transparent)]
    Arm(#[from] ArmError),
}

fn invalid(name: &'static str, reason: String) -> FreeMotionError {
    FreeMotionError::Invalid { name, reason }
}

impl FreeMotionOptions {
    fn check(&self, dof: usize) -> Result<usize, FreeMotionError> {
        for (name, v, may_be_empty) in [
            ("q0", &self.q0_rad, false),
            ("qd0", &self.qd0_radps, false),
            ("torque", &self.torque_nm, true),
        ] {
            if !(v.len() == dof || may_be_empty && v.is_empty()) {
                return Err(invalid(
                    name,
                    format!("{} values for {dof} actuated joints", v.len()),
                ));
            }
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(invalid(name, format!("must be finite (got {x})")));
            }
        }
        let steps = self.duration_s * self.rate_hz;
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(invalid(
                "duration_s",
                format!("must be > 0 (got {})", self.duration_s),
            ));
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && steps <= MAX_STEPS) {
            return Err(invalid(
                "rate_hz",
                format!(
                    "must be > 0 and give at most {MAX_STEPS} steps (got {} Hz for {} s)",
                    self.rate_hz, self.duration_s
                ),
            ));
        }
        Ok((steps - 1e-9).ceil().max(1.0) as usize)
    }
}

/// Simulate `robot` (its root link fixed at the world origin) as `opts` asks.
pub fn free_motion(robot: &Robot, opts: &FreeMotionOptions) -> Result<FreeMotion, FreeMotionError> {
    let steps = opts.check(robot.dof())?;
    let spec = TwinSpec::r17_defaults(robot, ImuSpec::adis16448());
    let friction = if opts.drives {
        spec.joint_friction_fraction
    } else {
        0.0
    };
    let (mut model, _) = arm_model(robot, &Isometry3::identity(), &spec.steppers, friction)?;
    if !opts.drives {
        for j in &mut model.joints {
            j.armature_kgm2 = 0.0;
            j.damping_nms = 0.0;
            j.friction_nm = 0.0;
        }
    }
    let g_W = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2);
    let dt = 1.0 / opts.rate_hz;
    let mut arm = build_arm(opts.solver, model, &opts.q0_rad, dt, g_W, spec.drive_hz)?;
    arm.set_qdot(&opts.qd0_radps)?;
    let mut steppers: Vec<Stepper> = match opts.drives {
        true => spec
            .steppers
            .iter()
            .zip(&opts.q0_rad)
            .map(|(s, q)| Stepper::new(*s, *q))
            .collect(),
        false => Vec::new(),
    };
    let tau = |j: usize| opts.torque_nm.get(j).copied().unwrap_or(0.0);
    let mut out = FreeMotion {
        t_s: Vec::with_capacity(steps + 1),
        q_rad: Vec::with_capacity(steps + 1),
        qd_radps: Vec::with_capacity(steps + 1),
    };
    let record = |arm: &dyn ArmDynamics, out: &mut FreeMotion| {
        out.t_s.push(arm.time_s());
        out.q_rad.push(arm.q().to_vec());
        out.qd_radps.push(arm.qdot().to_vec());
    };
    record(arm.as_ref(), &mut out);
    let mut cmds: Vec<JointDrive> = Vec::with_capacity(robot.dof());
    for _ in 0..steps {
        cmds.clear();
        for j in 0..robot.dof() {
            let mut d = match steppers.get_mut(j) {
                Some(s) => s.drive(arm.q()[j], arm.qdot()[j]),
                None => JointDrive::default(),
            };
            d.torque_nm += tau(j);
            cmds.push(d);
        }
        // The drives held over the step at the step's start (the torques are constant).
        arm.step_drives(&cmds)?;
        record(arm.as_ref(), &mut out);
    }
    Ok(out)
}
