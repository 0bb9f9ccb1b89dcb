//! Inverse kinematics of the head frame: "phase centre at p, boresight along d,
//! polarisation roll ψ".
//!
//! # Target
//! A [`HeadTarget`] is a full head pose `X_BH` in the robot's root frame B. From a
//! boresight `d` and a roll `ψ` it is built as `R_BH = [d, y₀, z₀] · Rx(ψ)` with
//! `y₀ = (ẑ × d)/|ẑ × d|`, `z₀ = d × y₀` (the "upright" head: baseline horizontal, z_H up;
//! for `d = +x`, `R_BH = Rx(ψ)`, the stripmap plan's convention). When `d ∥ ẑ` the
//! reference is `y₀ = ŷ`.
//!
//! # Analytic solution (the R17 layout)
//! When the chain from the root to H is, with `C_k` constant transforms,
//!
//! ```text
//! X_BH = C0 Rz(q1) T(0,0,h) Ry(q2) T(0,0,L2) Ry(q3) T(0,0,L3) Ry(q4) T(0,o,w) Rz(q5 + γ5)
//!           T(e,0,dh) Rx(α) Rx(q6) C6,      C0 = T(t0) Rz(γ0),  C6 = T(c,0,0) Rx(β)
//! ```
//!
//! (waist; three parallel pitch axes; wrist roll; head roll about the boresight), the
//! inverse is closed form. Let `X6 = C0⁻¹ X_BH C6⁻¹`, `d = R6 x̂` and `p' = p6 − e d`:
//!
//! - waist: `p'` lies at lateral offset `o` from the arm plane, so
//!   `q1 = atan2(p'y, p'x) − atan2(o, ρ)`, `ρ = ±√(p'x² + p'y² − o²)` (front and back);
//! - pitch sum: the tool axis `z5 = (c1 s234, s1 s234, c234)` must be ⊥ d:
//!   `q234 = atan2(−dz, c1 dx + s1 dy)` or that + π (tool down or up);
//! - shoulder and elbow: planar two-link to the hand pitch axis
//!   `(X4, Z4) = (ρ − s234 (w + dh), u_z − h − c234 (w + dh))`, `u = Rz(q1)ᵀ p'`:
//!   `cos q3 = (X4² + Z4² − L2² − L3²)/(2 L2 L3)`, `q3 = ±acos`,
//!   `q2 = atan2(X4, Z4) − atan2(L3 sin q3, L2 + L3 cos q3)`, `q4 = q234 − q2 − q3`;
//! - wrist roll: `Rz(q5 + γ5) x̂ = Ry(q234)ᵀ Rz(q1)ᵀ d`;
//! - head roll: `Rx(α + q6) = (Rz(q1) Ry(q234) Rz(q5 + γ5))ᵀ R6`.
//!
//! That is up to eight branches; each angle is shifted by 2π k into its limits where it
//! can be, and the branch inside the limits closest to the seed wins (continuity along a
//! trajectory). Every solution is verified by forward kinematics.
//!
//! # Damped least squares (any other robot, and the fallback)
//! `Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e`, `e = [p* − p; ℓ log(R* Rᵀ)]` with ℓ = 0.2 m weighting
//! orientation against position, λ adapted (halved on progress, ×4 on a worse step), each
//! step clamped to the joint limits (so the result is always inside them) and to 0.2 rad.
//! It converges to the nearest local optimum: a residual above the tolerance means
//! unreachable from that seed.

use crate::KinematicsError;
use crate::robot::{JointKind, Robot};
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Desired head pose in the robot's root frame B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadTarget {
    /// Head origin (mid-point of the phase centres) in B (m).
    pub p_BH: Vector3<f64>,
    /// Head orientation in B.
    pub R_BH: UnitQuaternion<f64>,
}

impl HeadTarget {
    /// Target from a position (m), a boresight direction (any length > 0) and the roll
    /// about it (rad), all in B (see the module docs for the reference roll).
    pub fn from_boresight(
        p_BH: Vector3<f64>,
        boresight_B: Vector3<f64>,
        roll_rad: f64,
    ) -> Result<Self, KinematicsError> {
        let n = boresight_B.norm();
        if !(n.is_finite() && roll_rad.is_finite() && p_BH.iter().all(|v| v.is_finite())) {
            return Err(KinematicsError::NonFinite {
                what: "head target".into(),
            });
        }
        if n == 0.0 {
            return Err(KinematicsError::ZeroBoresight);
        }
        let R = crate::steering::R_W_upright(&boresight_B, roll_rad);
        Ok(Self { p_BH, R_BH: R })
    }

    /// Target for a head pose given in the world W, with the robot base at `X_WB`.
    pub fn from_world(
        X_WB: &Isometry3<f64>,
        p_WH: &Vector3<f64>,
        R_WH: &UnitQuaternion<f64>,
    ) -> Self {
        let X_BH = X_WB.inverse() * Isometry3::from_parts(Translation3::from(*p_WH), *R_WH);
        Self {
            p_BH: X_BH.translation.vector,
            R_BH: X_BH.rotation,
        }
    }

    /// The pose `X_BH`.
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.p_BH), self.R_BH)
    }
}

/// Which solver produced a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IkMethod {
    /// Closed form (the R17 layout).
    Analytic,
    /// Damped least squares.
    DampedLeastSquares,
}

/// An IK answer, possibly outside the limits or off the target (see [`InverseKinematics::solve`]).
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint values, in the order of q (rad or m).
    pub q: Vec<f64>,
    /// Distance from the reached to the requested head origin (m).
    pub position_error_m: f64,
    /// Angle between the reached and the requested head orientation (rad).
    pub rotation_error_rad: f64,
    /// Solver used.
    pub method: IkMethod,
}

/// When an IK solution counts as on target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkTolerance {
    /// Largest position error (m).
    pub position_m: f64,
    /// Largest orientation error (rad).
    pub rotation_rad: f64,
}

impl Default for IkTolerance {
    /// 1 µm and 1 µrad: far below anything the radar sees (λ/4 ≈ 7 mm at 10 GHz).
    fn default() -> Self {
        Self {
            position_m: 1e-6,
            rotation_rad: 1e-6,
        }
    }
}

/// The constants of the analytic layout (module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ArmGeometry {
    C0: Isometry3<f64>,
    h: f64,
    L2: f64,
    L3: f64,
    o: f64,
    w: f64,
    e: f64,
    dh: f64,
    gamma5: f64,
    alpha: f64,
    C6: Isometry3<f64>,
}

const GEOM_TOL: f64 = 1e-9;

fn rot_about(R: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> bool {
    (R * axis - axis).norm() < GEOM_TOL
}

fn pure(X: &Isometry3<f64>) -> bool {
    X.rotation.angle() < GEOM_TOL
}

impl ArmGeometry {
    /// Recognise the layout, or `None`.
    pub(crate) fn extract(robot: &Robot) -> Option<Self> {
        let head = robot.head?;
        let mut path = Vec::new();
        let mut l = head;
        while let Some(j) = robot.links[l].parent_joint {
            path.push(j);
            l = robot.joints[j].parent;
        }
        path.reverse();
        let on_path: Vec<usize> = path
            .iter()
            .copied()
            .filter(|&j| robot.joints[j].dof.is_some())
            .collect();
        if robot.dof() != 6 || on_path != robot.actuated {
            return None;
        }
        if robot
            .actuated_joints()
            .any(|j| j.kind != JointKind::Revolute)
        {
            return None;
        }
        // C[k]: constant transform before actuated joint k (k = 0..6), C[6]: after the last.
        let mut C = vec![Isometry3::identity(); 7];
        let mut k = 0;
        for &j in &path {
            let jt = &robot.joints[j];
            C[k] *= jt.X_PJ;
            if jt.dof.is_some() {
                k += 1;
            }
        }
        let axes: Vec<Vector3<f64>> = robot
            .actuated_joints()
            .map(|j| j.axis.into_inner())
            .collect();
        let want = [
            Vector3::z(),
            Vector3::y(),
            Vector3::y(),
            Vector3::y(),
            Vector3::z(),
            Vector3::x(),
        ];
        if axes
            .iter()
            .zip(&want)
            .any(|(a, w)| (a - w).norm() > GEOM_TOL)
        {
            return None;
        }
        let t = |i: usize| C[i].translation.vector;
        // C5 = Rz(γ5) T(e, 0, dh) Rx(α): a turn about the wrist roll axis is a shift of q5.
        let bx = C[5].rotation * Vector3::x();
        if bx.z.abs() > GEOM_TOL {
            return None;
        }
        let gamma5 = bx.y.atan2(bx.x);
        let C5 = Isometry3::rotation(Vector3::z() * -gamma5) * C[5];
        let t5 = C5.translation.vector;
        let ok = rot_about(&C[0].rotation, &Vector3::z())
            && pure(&C[1])
            && t(1).xy().norm() < GEOM_TOL
            && pure(&C[2])
            && t(2).xy().norm() < GEOM_TOL
            && t(2).z > 0.0
            && pure(&C[3])
            && t(3).xy().norm() < GEOM_TOL
            && t(3).z > 0.0
            && pure(&C[4])
            && t(4).x.abs() < GEOM_TOL
            && rot_about(&C5.rotation, &Vector3::x())
            && t5.y.abs() < GEOM_TOL
            && rot_about(&C[6].rotation, &Vector3::x())
            && t(6).yz().norm() < GEOM_TOL;
        if !ok {
            return None;
        }
        let r5 = C5.rotation * Vector3::y();
        Some(Self {
            C0: C[0],
            h: t(1).z,
            L2: t(2).z,
            L3: t(3).z,
            o: t(4).y,
            w: t(4).z,
            e: t5.x,
            dh: t5.z,
            gamma5,
            alpha: r5.z.atan2(r5.y),
            C6: C[6],
        })
    }

    /// All closed-form branches for `X_BH` (joint angles not yet wrapped).
    fn solve(&self, X_BH: &Isometry3<f64>, seed: &[f64]) -> Vec<[f64; 6]> {
        let X6 = self.C0.inverse() * X_BH * self.C6.inverse();
        let R6 = X6.rotation;
        let d = R6 * Vector3::x();
        let pp = X6.translation.vector - self.e * d;
        let r2 = pp.x * pp.x + pp.y * pp.y - self.o * self.o;
        let mut out = Vec::new();
        if r2 < 0.0 {
            return out;
        }
        let wp = self.w + self.dh;
        let seed234 = seed.get(1..4).map_or(0.0, |s| s.iter().sum());
        for rho in [r2.sqrt(), -r2.sqrt()] {
            let q1 = if pp.xy().norm() < 1e-12 {
                seed.first().copied().unwrap_or(0.0)
            } else {
                pp.y.atan2(pp.x) - self.o.atan2(rho)
            };
            let (s1, c1) = q1.sin_cos();
            let a = c1 * d.x + s1 * d.y;
            let q234s = if a.hypot(d.z) < 1e-12 {
                vec![seed234]
            } else {
                vec![(-d.z).atan2(a), d.z.atan2(-a)]
            };
            let u = Vector3::new(c1 * pp.x + s1 * pp.y, -s1 * pp.x + c1 * pp.y, pp.z);
            for q234 in q234s {
                let (s234, c234) = q234.sin_cos();
                let x4 = u.x - s234 * wp;
                let z4 = u.z - self.h - c234 * wp;
                let c3 = (x4 * x4 + z4 * z4 - self.L2 * self.L2 - self.L3 * self.L3)
                    / (2.0 * self.L2 * self.L3);
                if !(-1.0 - 1e-12..=1.0 + 1e-12).contains(&c3) {
                    continue;
                }
                let base3 = c3.clamp(-1.0, 1.0).acos();
                let Rz1 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q1);
                let Ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), q234);
                let v = (Rz1 * Ry).inverse() * d;
                let q5 = v.y.atan2(v.x);
                let R5 = Rz1 * Ry * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q5);
                let M = (R5 * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha))
                    .inverse()
                    * R6;
                let m = M.to_rotation_matrix();
                let q6 = m[(2, 1)].atan2(m[(1, 1)]);
                for q3 in [base3, -base3] {
                    let q2 =
                        x4.atan2(z4) - (self.L3 * q3.sin()).atan2(self.L2 + self.L3 * q3.cos());
                    let q4 = q234 - q2 - q3;
                    out.push([q1, q2, q3, q4, q5 - self.gamma5, q6]);
                }
                if base3 == 0.0 {
                    out.pop();
                }
            }
        }
        out
    }
}

/// Shift `v` by whole turns: inside `[lo, hi]` and nearest `reference` when possible,
/// else as near the interval as possible.
fn wrap_into(v: f64, reference: f64, lo: f64, hi: f64) -> f64 {
    let mut best = v;
    let mut best_key = (f64::INFINITY, f64::INFINITY);
    for k in -3..=3 {
        let c = v + 2.0 * PI * f64::from(k);
        let viol = (lo - c).max(0.0) + (c - hi).max(0.0);
        let key = (viol, (c - reference).abs());
        if key < best_key {
            best_key = key;
            best = c;
        }
    }
    best
}

fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        (a.rotation.inverse() * b.rotation).angle(),
    )
}

impl Robot {
    fn violation(&self, q: &[f64]) -> f64 {
        q.iter()
            .enumerate()
            .map(|(i, &v)| {
                self.limits(i)
                    .map_or(0.0, |l| (l.lower - v).max(0.0) + (v - l.upper).max(0.0))
            })
            .sum()
    }

    fn clamp(&self, q: &mut [f64]) {
        for (i, v) in q.iter_mut().enumerate() {
            if let Some(l) = self.limits(i) {
                *v = v.clamp(l.lower, l.upper);
            }
        }
    }

    fn check_ik_input(&self, target: &HeadTarget, seed: &[f64]) -> Result<(), KinematicsError> {
        if self.head.is_none() {
            return Err(KinematicsError::NoHeadLink);
        }
        if seed.len() != self.dof() {
            return Err(KinematicsError::WrongJointCount {
                expected: self.dof(),
                got: seed.len(),
            });
        }
        let finite = target.p_BH.iter().all(|v| v.is_finite())
            && target.R_BH.coords.iter().all(|v| v.is_finite())
            && seed.iter().all(|v| v.is_finite());
        if finite {
            Ok(())
        } else {
            Err(KinematicsError::NonFinite {
                what: "IK target or seed".into(),
            })
        }
    }
}

/// The inverse kinematics of a robot: a solver object built from the model (as Drake's
/// `InverseKinematics(plant)`), so that the model does not know its solvers. Building it
/// recognises the analytic R17 layout once (module docs); without it, every solve is damped
/// least squares.
#[derive(Debug, Clone)]
pub struct InverseKinematics<'a> {
    robot: &'a Robot,
    analytic: Option<ArmGeometry>,
}

impl<'a> InverseKinematics<'a> {
    /// The IK of `robot` (its head link as set when it was loaded).
    pub fn new(robot: &'a Robot) -> Self {
        Self {
            robot,
            analytic: ArmGeometry::extract(robot),
        }
    }

    /// The robot it solves for.
    pub fn robot(&self) -> &'a Robot {
        self.robot
    }

    /// Whether the analytic IK applies (the R17 layout; else damped least squares).
    pub fn is_analytic(&self) -> bool {
        self.analytic.is_some()
    }

    /// Inverse kinematics for the head pose `target`, preferring the solution nearest
    /// `seed` (rad or m, in the order of q).
    ///
    /// Returns, in this order of preference: a solution inside the limits and on target
    /// (1 µm, 1 µrad); else the exact analytic solution nearest the limits (outside them);
    /// else the damped-least-squares optimum inside the limits (off target). Errors only
    /// for bad input. See [`InverseKinematics::solve_checked`] for a verdict.
    pub fn solve(&self, target: &HeadTarget, seed: &[f64]) -> Result<IkSolution, KinematicsError> {
        self.robot.check_ik_input(target, seed)?;
        let tol = IkTolerance::default();
        let X_t = target.pose();
        let mut exact_outside: Option<IkSolution> = None;
        if let Some(g) = &self.analytic {
            let mut best: Option<(f64, f64, Vec<f64>)> = None;
            for c in g.solve(&X_t, seed) {
                let q: Vec<f64> = c
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        let (lo, hi) = self
                            .robot
                            .limits(i)
                            .map_or((-PI, PI), |l| (l.lower, l.upper));
                        wrap_into(v, seed[i], lo, hi)
                    })
                    .collect();
                let viol = self.robot.violation(&q);
                let dist: f64 = q.iter().zip(seed).map(|(a, b)| (a - b) * (a - b)).sum();
                if best
                    .as_ref()
                    .is_none_or(|(bv, bd, _)| (viol, dist) < (*bv, *bd))
                {
                    best = Some((viol, dist, q));
                }
            }
            if let Some((viol, _, q)) = best {
                let (pe, re) = pose_error(&self.robot.head_pose(&q)?, &X_t);
                let sol = IkSolution {
                    q,
                    position_error_m: pe,
                    rotation_error_rad: re,
                    method: IkMethod::Analytic,
                };
                if pe <= tol.position_m && re <= tol.rotation_rad {
                    if viol == 0.0 {
                        return Ok(sol);
                    }
                    exact_outside = Some(sol);
                }
            }
        }
        let dls = self.solve_dls(&X_t, seed)?;
        let on_target =
            dls.position_error_m <= tol.position_m && dls.rotation_error_rad <= tol.rotation_rad;
        Ok(match exact_outside {
            Some(s) if !on_target => s,
            _ => dls,
        })
    }

    /// Like [`InverseKinematics::solve`], but a solution outside the limits is `OutOfLimit` (the first
    /// such joint) and one off target by more than `tol` is `Unreachable`.
    pub fn solve_checked(
        &self,
        target: &HeadTarget,
        seed: &[f64],
        tol: &IkTolerance,
    ) -> Result<Vec<f64>, KinematicsError> {
        let s = self.solve(target, seed)?;
        if s.position_error_m > tol.position_m || s.rotation_error_rad > tol.rotation_rad {
            return Err(KinematicsError::Unreachable {
                position_error_m: s.position_error_m,
                rotation_error_rad: s.rotation_error_rad,
            });
        }
        self.robot.check_limits(&s.q)?;
        Ok(s.q)
    }

    /// Damped least squares from `seed`, inside the limits (module docs).
    pub fn solve_dls(
        &self,
        X_t: &Isometry3<f64>,
        seed: &[f64],
    ) -> Result<IkSolution, KinematicsError> {
        const ELL: f64 = 0.2;
        let n = self.robot.dof();
        let mut q = seed.to_vec();
        self.robot.clamp(&mut q);
        let err = |q: &[f64]| -> Result<(DVector<f64>, f64), KinematicsError> {
            let X = self.robot.head_pose(q)?;
            let ep = X_t.translation.vector - X.translation.vector;
            let er = (X_t.rotation * X.rotation.inverse()).scaled_axis() * ELL;
            let e = DVector::from_iterator(6, ep.iter().chain(er.iter()).copied());
            let norm = e.norm();
            Ok((e, norm))
        };
        let (mut e, mut en) = err(&q)?;
        let mut lambda = 1e-2;
        for _ in 0..500 {
            if en < 1e-12 {
                break;
            }
            let mut J = self.robot.jacobian(&q)?;
            for r in 3..6 {
                for c in 0..n {
                    J[(r, c)] *= ELL;
                }
            }
            let JJt = &J * J.transpose();
            let A = JJt + DMatrix::identity(6, 6) * (lambda * lambda);
            let Some(y) = A.lu().solve(&e) else {
                lambda *= 4.0;
                continue;
            };
            let mut dq = J.transpose() * y;
            let m = dq.amax();
            if m > 0.2 {
                dq *= 0.2 / m;
            }
            let mut q_new: Vec<f64> = q.iter().zip(dq.iter()).map(|(a, b)| a + b).collect();
            self.robot.clamp(&mut q_new);
            let (e_new, en_new) = err(&q_new)?;
            if en_new < en {
                q = q_new;
                e = e_new;
                en = en_new;
                lambda = (lambda * 0.5).max(1e-9);
            } else {
                lambda *= 4.0;
                if lambda > 1e3 {
                    break;
                }
            }
        }
        let (pe, re) = pose_error(&self.robot.head_pose(&q)?, X_t);
        Ok(IkSolution {
            q,
            position_error_m: pe,
            rotation_error_rad: re,
            method: IkMethod::DampedLeastSquares,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_prefers_limits_then_reference() {
        assert!((wrap_into(2.5 * PI, 0.0, -PI, PI) - 0.5 * PI).abs() < 1e-12);
        assert!((wrap_into(0.1, 2.0 * PI, -10.0, 10.0) - (0.1 + 2.0 * PI)).abs() < 1e-12);
        // Outside every shift: the one closest to the interval.
        assert!((wrap_into(3.0, 0.0, -0.5, 0.5) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn upright_target_along_x_is_a_pure_roll() {
        let t =
            HeadTarget::from_boresight(Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0), 0.3).unwrap();
        let want = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3);
        assert!(t.R_BH.angle_to(&want) < 1e-15);
        assert!(matches!(
            HeadTarget::from_boresight(Vector3::zeros(), Vector3::zeros(), 0.0),
            Err(KinematicsError::ZeroBoresight)
        ));
    }
}
