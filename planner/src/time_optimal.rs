//! The time-optimal meander under the arm's own limits: a planner built from the robot
//! model, as Drake builds `InverseKinematics(plant)` (the model does not know its planner).
//!
//! Along the meander's path ([`crate::meander`]) with the mode's head orientation
//! `R_WH(p)` ([`crate::steering`]: fixed in stripmap, turning in spotlight and sliding),
//! the joints follow `q(s)` (IK seeded by continuity from [`FeasibilityConfig::seed_q`],
//! as [`check_plan`](crate::check_plan) does). With J the 6 × 6 head Jacobian in the base
//! frame B, `ω′` the head's angular velocity per unit arc length and `ω″` its derivative
//! ([`Pointing::omega_along`]; both 0 in stripmap):
//!
//! ```text
//! J q′ = R_BW [p′; ω′]        J q″ = R_BW [p″; ω″] − J̇(q′) q′
//! q̇ = q′ ṡ                    q̈ = q′ s̈ + q″ ṡ²
//! ```
//!
//! `J̇(q′) q′`, the change of J along q′, is a central difference of J at `q ± h q′`. Each
//! joint j then limits the time law by `|q′_j| √x ≤ μ v_j` and `|q′_j u + q″_j x| ≤ μ a_j`,
//! with the URDF speed limits v_j, the acceleration limits a_j of the feasibility check and
//! the margin μ = [`LIMIT_MARGIN`]; and ṡ never exceeds the cruise speed (Nyquist).
//!
//! With the drives known ([`FeasibilityConfig::drives`], as the feasibility check's torque
//! test has them), each joint's torque limits the law too. The rigid-link torques are
//! quadratic in ṡ and linear in s̈ along the path (the recursive Newton–Euler algorithm
//! `ID(q, q̇, q̈)` with gravity):
//!
//! ```text
//! τ = m u + c x + g,   g = ID(q, 0, 0),   m = ID(q, 0, q′) − g,   c = ID(q, q′, q″) − g
//! ```
//!
//! and the drive must give `|τ + J_a q̈ + b q̇| + τ_c ≤ f T_po(q̇)` (the check's model,
//! [`DriveLimit::required_nm`](crate::DriveLimit::required_nm), f its torque fraction). Taken
//! at the point's largest speed `v̂_j = |q′_j| √x_max` (the pull-out falls and the viscous
//! torque grows with speed, so this is conservative), with `L_j = f T_po(v̂_j) − τ_c − b v̂_j`
//! that is two rows a joint, the motion's share of the torque within the margin:
//! `±((m_j + J_a q′_j) u + (c_j + J_a q″_j) x) ≤ μ (L_j ∓ g_j)`. Where even rest would not fit
//! (`L_j < |g_j|`) the point's speed bound is lowered until it does, and where it does not
//! fit at rest either the plan is refused there. So a known payload slows the scan where the
//! drives need it, rather than failing the check. The margin covers the motion's share
//! only: where the drive's holding torque sets the speed bound, the plan asks the check's
//! own limit there, and the check (on its 10 ms grid, with finite differences) may still
//! refuse it.

use crate::dynamics::{DriveLimit, InverseDynamics};
use crate::feasibility::{FeasibilityConfig, FeasibilityError, checked_drives, joint_limits};
use crate::ik::{HeadTarget, IkTolerance, InverseKinematics};
use crate::meander::PathLimits;
use crate::path::HeadPath;
use crate::robot::Robot;
use crate::steering::Pointing;
use crate::stripmap::{Profile, Sampling};
use crate::topp::{PointLimits, Row};
use crate::{Plan, PlanError, StripmapRequest, Vec3};
use nalgebra::{Isometry3, Vector6};

/// Fraction of each joint's speed and acceleration limit the time law may use: room for
/// the arm's tracking lag and the feasibility check's finite differences.
pub const LIMIT_MARGIN: f64 = 0.9;

/// Plans time-optimal meanders for one arm (module docs).
pub struct TimeOptimalPlanner<'a> {
    robot: &'a Robot,
    ik: InverseKinematics<'a>,
    X_WB: Isometry3<f64>,
    velocity: Vec<f64>,
    accel: Vec<f64>,
    seed: Vec<f64>,
    tolerance: IkTolerance,
    torque: Option<TorqueLimits<'a>>,
}

/// The drives' torque limits of the time law (module docs).
struct TorqueLimits<'a> {
    id: InverseDynamics<'a>,
    drives: Vec<DriveLimit>,
    /// Gravity in the base frame B (m/s²).
    g_B: nalgebra::Vector3<f64>,
    /// The fraction of the pull-out a plan may ask for, f.
    fraction: f64,
    /// The joints' names, for errors.
    names: Vec<String>,
}

impl<'a> TimeOptimalPlanner<'a> {
    /// The planner for `robot` placed and limited as `cfg` says (the same limits the
    /// feasibility check applies).
    pub fn new(robot: &'a Robot, cfg: &FeasibilityConfig) -> Result<Self, FeasibilityError> {
        let (velocity, accel) = joint_limits(robot, cfg)?;
        let n = robot.dof();
        if n != 6 || robot.head.is_none() {
            return Err(FeasibilityError::InvalidInput {
                field: "robot".into(),
                reason: format!(
                    "time-optimal planning needs a head link and 6 actuated joints (5 axes and the head roll), not {n}"
                ),
            });
        }
        let seed = cfg.seed_q.clone().unwrap_or_else(|| vec![0.0; n]);
        if seed.len() != n {
            return Err(FeasibilityError::InvalidInput {
                field: "seed_q".into(),
                reason: format!("{} values for {n} joints", seed.len()),
            });
        }
        let torque = checked_drives(robot, cfg)?.map(|d| TorqueLimits {
            id: InverseDynamics::new(robot),
            drives: d.to_vec(),
            g_B: cfg.X_WB.rotation.inverse() * cfg.gravity_W,
            fraction: cfg.torque_fraction_limit,
            names: robot.actuated_joints().map(|j| j.name.clone()).collect(),
        });
        Ok(Self {
            robot,
            ik: InverseKinematics::new(robot),
            X_WB: cfg.X_WB,
            velocity,
            accel,
            seed,
            tolerance: cfg.ik_tolerance,
            torque,
        })
    }

    /// The time-optimal plan of `req` for this arm, in its mode (its `profile` is ignored).
    pub fn plan(&self, req: &StripmapRequest) -> Result<Plan, PlanError> {
        let req = StripmapRequest {
            profile: Profile::TimeOptimal,
            ..*req
        };
        let smp: Sampling = crate::stripmap::sampling(&req)?;
        let limits = ArmLimits {
            planner: self,
            pointing: Pointing::new(
                req.steering,
                &req.target_center_W,
                req.standoff_m,
                req.head_roll_rad,
            ),
        };
        crate::meander::time_optimal_plan(&req, &smp, &limits)
    }
}

/// The arm's limits along a path with the mode's head orientation.
struct ArmLimits<'p, 'a> {
    planner: &'p TimeOptimalPlanner<'a>,
    pointing: Pointing,
}

impl ArmLimits<'_, '_> {
    fn fail(p: &Vec3, reason: impl Into<String>) -> PlanError {
        PlanError::Arm {
            p_WH: [p.x, p.y, p.z],
            reason: reason.into(),
        }
    }

    /// q′ and q″ at joint values `q` for the path's p′ and p″ (W).
    fn derivatives(
        &self,
        q: &[f64],
        p: &Vec3,
        t_W: &Vec3,
        k_W: &Vec3,
    ) -> Result<(Vec<f64>, Vec<f64>), PlanError> {
        let robot = self.planner.robot;
        let R_BW = self.planner.X_WB.rotation.inverse();
        let jac = |q: &[f64]| {
            robot
                .jacobian(q)
                .map(|j| nalgebra::Matrix6::from_iterator(j.iter().copied()))
                .map_err(|e| Self::fail(p, e.to_string()))
        };
        let j = jac(q)?;
        let lu = j.lu();
        let (w1, w2) = self.pointing.omega_along(p, t_W, k_W);
        let rhs = |v: Vec3, w: Vec3| {
            let (v, w) = (R_BW * v, R_BW * w);
            Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z)
        };
        let qp = lu
            .solve(&rhs(*t_W, w1))
            .ok_or_else(|| Self::fail(p, "the head Jacobian is singular"))?;
        let h = 1e-6;
        let shifted = |sign: f64| -> Vec<f64> {
            q.iter()
                .zip(qp.iter())
                .map(|(a, b)| a + sign * h * b)
                .collect()
        };
        let jdot = (jac(&shifted(1.0))? - jac(&shifted(-1.0))?) / (2.0 * h);
        let qpp = lu
            .solve(&(rhs(*k_W, w2) - jdot * qp))
            .ok_or_else(|| Self::fail(p, "the head Jacobian is singular"))?;
        Ok((qp.iter().copied().collect(), qpp.iter().copied().collect()))
    }
}

impl TorqueLimits<'_> {
    /// The torque rows of one side of a grid point at `q` with the path's `q′`, `q″`, for
    /// speeds up to `x_max` (m²/s²); returns the speed bound, lowered where the drives could
    /// not hold the arm at the point's top speed (module docs).
    #[allow(clippy::needless_range_loop)] // one joint index across q′, q″, g, m, c, drives
    fn rows(
        &self,
        q: &[f64],
        qp: &[f64],
        qpp: &[f64],
        mut x_max: f64,
        rows: &mut Vec<Row>,
    ) -> Result<f64, String> {
        let n = q.len();
        let zero = vec![0.0; n];
        let id = |qd: &[f64], qdd: &[f64]| {
            self.id
                .torques(q, qd, qdd, &self.g_B)
                .map_err(|e| e.to_string())
        };
        let g = id(&zero, &zero)?;
        let m = id(&zero, qp)?;
        let c = id(qp, qpp)?;
        // The torque left for motion at speed x (m²/s²) on joint j, once gravity, friction
        // and the viscous drag at that speed are paid.
        let spare = |j: usize, x: f64| {
            let d = &self.drives[j];
            let v = qp[j].abs() * x.max(0.0).sqrt();
            self.fraction * d.pull_out_nm(v) - d.coulomb_nm - d.viscous_nms * v - g[j].abs()
        };
        for j in 0..n {
            if spare(j, x_max) < 0.0 {
                if spare(j, 0.0) < 0.0 {
                    return Err(format!(
                        "joint \"{}\"'s drive cannot hold the arm here even at rest: gravity \
                         and friction need {:.3} N·m, more than {} of its {:.3} N·m pull-out",
                        self.names[j],
                        g[j].abs() + self.drives[j].coulomb_nm,
                        self.fraction,
                        self.drives[j].stall_torque_nm
                    ));
                }
                // The spare torque falls with speed: bisect for the top speed that keeps it.
                let (mut lo, mut hi) = (0.0, x_max);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if spare(j, mid) >= 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                x_max = lo;
            }
        }
        for j in 0..n {
            let d = &self.drives[j];
            let (gj, mj, cj) = (g[j], m[j] - g[j], c[j] - g[j]);
            let (a, b) = (mj + d.armature_kgm2 * qp[j], cj + d.armature_kgm2 * qpp[j]);
            // |a u + b x + g| ≤ l, the motion's share with the margin: a u + b x within
            // μ [−(l + g), l − g] (both ends ≥ 0: l ≥ |g| at this speed bound).
            let l = spare(j, x_max) + gj.abs();
            rows.push(Row {
                a,
                b,
                c: LIMIT_MARGIN * (l - gj),
            });
            rows.push(Row {
                a: -a,
                b: -b,
                c: LIMIT_MARGIN * (l + gj),
            });
        }
        Ok(x_max)
    }
}

impl PathLimits for ArmLimits<'_, '_> {
    fn limits(
        &self,
        path: &HeadPath,
        grid: &[f64],
        v_cap_mps: f64,
    ) -> Result<Vec<PointLimits>, PlanError> {
        let pl = self.planner;
        let mut prev = pl.seed.clone();
        let mut out = Vec::with_capacity(grid.len());
        for &s in grid {
            let sides = path.sides(s);
            let (p, _, _) = sides[0];
            let target = HeadTarget::from_world(&pl.X_WB, &p, &self.pointing.R_WH(&p));
            let q = pl
                .ik
                .solve_checked(&target, &prev, &pl.tolerance)
                .map_err(|e| Self::fail(&p, e.to_string()))?;
            let mut x_max = v_cap_mps * v_cap_mps;
            let mut rows = Vec::new();
            // Both sides of a joint between pieces: the curvature, so q″, jumps there.
            for (_, t, k) in &sides {
                let (qp, qpp) = self.derivatives(&q, &p, t, k)?;
                for j in 0..qp.len() {
                    let v = LIMIT_MARGIN * pl.velocity[j];
                    if qp[j] != 0.0 {
                        x_max = x_max.min((v / qp[j]).powi(2));
                    }
                    let a = LIMIT_MARGIN * pl.accel[j];
                    rows.push(Row {
                        a: qp[j],
                        b: qpp[j],
                        c: a,
                    });
                    rows.push(Row {
                        a: -qp[j],
                        b: -qpp[j],
                        c: a,
                    });
                }
                if let Some(tl) = &pl.torque {
                    x_max = tl
                        .rows(&q, &qp, &qpp, x_max, &mut rows)
                        .map_err(|e| Self::fail(&p, e))?;
                }
            }
            out.push(PointLimits { x_max, rows });
            prev = q;
        }
        Ok(out)
    }
}
