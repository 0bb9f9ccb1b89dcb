//! The arm as a rapier multibody: a serial chain of revolute joints on a fixed base,
//! driven by joint torques, under gravity, with rotor inertia (armature), viscous damping
//! and dry (Coulomb) friction per joint (rapier's per-dof `frictionloss`, as in MuJoCo).
//!
//! Frames: the base link B is fixed at `X_WB`; joint i sits at `X_PJ` in its parent link
//! P and turns its child link C about the unit axis `a_J` (expressed in J = C at q = 0), as
//! in URDF: `X_PC(q) = X_PJ · Rot(a_J, q)`. rapier's revolute coordinate is the angle about
//! the joint frame's x axis, so each joint frame is rotated by `R_align` (x → a_J) on both
//! sides: `local_frame1 = X_PJ · R_align`, `local_frame2 = R_align`.
//!
//! Joint torques are applied as equal and opposite body torques `±τ a_W` on child and
//! parent: through rapier's `Jᵀ f` mapping they give exactly the generalised force τ on
//! that joint and nothing on the others.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix as RMat, Pose, Rotation as RRot, Vector as RVec};
use rapier3d_f64::prelude::*;

/// Mass properties of one link, in its own frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkInertia {
    /// Link name.
    pub name: String,
    /// Mass (kg, > 0).
    pub mass_kg: f64,
    /// Centre of mass in the link frame (m).
    pub com_L: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the link frame (kg·m²).
    pub inertia_L: Matrix3<f64>,
}

/// One revolute joint and the link it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmJoint {
    /// Joint name.
    pub name: String,
    /// Joint frame in the parent link frame at q = 0.
    pub X_PJ: Isometry3<f64>,
    /// Rotation axis in the joint frame (unit).
    pub axis_J: Unit<Vector3<f64>>,
    /// Reflected rotor inertia added on the joint coordinate (kg·m²).
    pub armature_kgm2: f64,
    /// Viscous damping (N·m·s/rad).
    pub damping_nms: f64,
    /// Dry (Coulomb) friction: the largest torque friction can exert (N·m).
    pub friction_nm: f64,
    /// The drive train between the rotor and the link: `None` rigid (the rotor's inertia
    /// is `armature_kgm2` on the joint), else a two-mass transmission (the rotor its own
    /// coordinate, `armature_kgm2` its inertia; only the reduced solver simulates it).
    pub transmission: Option<Transmission>,
    /// The child link.
    pub child: LinkInertia,
}

/// A compliant transmission between a drive's rotor and its link, in joint-side units
/// (the rotor angle θ as the joint angle it commands, θ_rotor / G): the belt or gear
/// torque on the link is `k φ(θ − q) + c (θ̇ − q̇)` while the teeth touch, with the
/// dead-band `φ(δ) = δ − sign(δ) β/2` for `|δ| > β/2` and no torque at all inside it
/// (backlash β: the whole play).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transmission {
    /// Torsional stiffness at the joint, `k` (N·m/rad, > 0).
    pub stiffness_nm_per_rad: f64,
    /// Damping of the belt or gear mesh at the joint, `c` (N·m·s/rad, ≥ 0).
    pub damping_nms: f64,
    /// Backlash: the whole play at the joint, `β` (rad, ≥ 0).
    pub backlash_rad: f64,
}

impl Transmission {
    /// Half the play (rad).
    pub fn half_play_rad(&self) -> f64 {
        0.5 * self.backlash_rad
    }

    /// The transmitted deflection `φ(δ)` of a wind-up `δ = θ − q` (rad), and whether the
    /// teeth touch.
    pub fn engaged(&self, delta_rad: f64) -> (f64, bool) {
        let e = self.half_play_rad();
        if delta_rad > e {
            (delta_rad - e, true)
        } else if delta_rad < -e {
            (delta_rad + e, true)
        } else {
            (0.0, false)
        }
    }

    /// Why the figures are unusable, if they are.
    pub fn invalid(&self) -> Option<&'static str> {
        if !(self.stiffness_nm_per_rad.is_finite() && self.stiffness_nm_per_rad > 0.0) {
            return Some("stiffness must be finite and > 0");
        }
        if !(self.damping_nms.is_finite() && self.damping_nms >= 0.0) {
            return Some("damping must be finite and >= 0");
        }
        if !(self.backlash_rad.is_finite() && self.backlash_rad >= 0.0) {
            return Some("backlash must be finite and >= 0");
        }
        None
    }
}

/// A serial arm.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmModel {
    /// Pose of the base link in W.
    pub X_WB: Isometry3<f64>,
    /// Joints from the base outward.
    pub joints: Vec<ArmJoint>,
}

impl ArmModel {
    /// Check that the arm can be simulated from joint angles `q0` (rad): one per joint,
    /// every link of positive mass.
    pub fn check(&self, q0: &[f64]) -> Result<(), ArmError> {
        if q0.len() != self.joints.len() {
            return Err(ArmError::Arity {
                expected: self.joints.len(),
                got: q0.len(),
            });
        }
        if let Some((j, why)) = self
            .joints
            .iter()
            .find_map(|j| Some((j, j.transmission?.invalid()?)))
        {
            return Err(ArmError::BadLink {
                link: j.child.name.clone(),
                reason: format!("the transmission of joint {}: {why}", j.name),
            });
        }
        if let Some(j) = self.joints.iter().find(|j| {
            j.transmission.is_some() && !(j.armature_kgm2.is_finite() && j.armature_kgm2 > 0.0)
        }) {
            return Err(ArmError::BadLink {
                link: j.child.name.clone(),
                reason: format!(
                    "joint {}: a two-mass transmission needs a rotor inertia (armature) > 0",
                    j.name
                ),
            });
        }
        match self
            .joints
            .iter()
            .map(|j| &j.child)
            .find(|c| !(c.mass_kg.is_finite() && c.mass_kg > 0.0))
        {
            Some(c) => Err(ArmError::BadLink {
                link: c.name.clone(),
                reason: format!("mass {} kg must be > 0", c.mass_kg),
            }),
            None => Ok(()),
        }
    }
}

/// Why the arm simulation stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// rapier refused a joint.
    #[error("joint {joint}: rapier could not attach it to its parent")]
    Attach {
        /// The joint.
        joint: String,
    },
    /// The state went non-finite.
    #[error("the arm state went non-finite at t = {t_s} s (joint {joint})")]
    NonFinite {
        /// Simulated time (s).
        t_s: f64,
        /// First joint with a non-finite coordinate.
        joint: String,
    },
    /// Wrong number of torques or angles.
    #[error("expected {expected} joint values, got {got}")]
    Arity {
        /// Joints of the arm.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A model value is not usable.
    #[error("link {link}: {reason}")]
    BadLink {
        /// The link.
        link: String,
        /// Why.
        reason: String,
    },
}

fn rv(v: &Vector3<f64>) -> RVec {
    RVec::new(v.x, v.y, v.z)
}

fn nv(v: RVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn rq(q: &UnitQuaternion<f64>) -> RRot {
    RRot::from_xyzw(q.i, q.j, q.k, q.w)
}

fn nq(q: RRot) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

fn rpose(x: &Isometry3<f64>) -> Pose {
    Pose::from_parts(rv(&x.translation.vector), rq(&x.rotation))
}

fn npose(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(nv(p.translation)), nq(p.rotation))
}

/// What drives one joint during a step: an implicit spring–damper solved by rapier's
/// joint motor (stable at any stiffness) plus an explicit torque.
///
/// Joint torque: `k (q_t − q) + d (q̇_t − q̇) + τ` (N·m).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointDrive {
    /// Spring stiffness k (N·m/rad, ≥ 0).
    pub stiffness_nm_per_rad: f64,
    /// Spring target q_t (rad).
    pub target_q_rad: f64,
    /// Damping d (N·m·s/rad, ≥ 0).
    pub damping_nms: f64,
    /// Damping target q̇_t (rad/s).
    pub target_qdot_radps: f64,
    /// Explicit torque τ (N·m).
    pub torque_nm: f64,
}

impl JointDrive {
    /// A pure explicit torque (N·m).
    pub fn torque(torque_nm: f64) -> Self {
        Self {
            torque_nm,
            ..Self::default()
        }
    }

    /// True if every value is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.stiffness_nm_per_rad,
            self.target_q_rad,
            self.damping_nms,
            self.target_qdot_radps,
            self.torque_nm,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}

/// A drive law: `law(t, q, q̇, out)` fills one drive per joint for the (sub-)step that ends
/// `t` (s) after the step's start, from that (sub-)step's starting state (rad, rad/s).
pub type DriveLaw<'a> = dyn FnMut(f64, &[f64], &[f64], &mut [JointDrive]) + 'a;

/// The arm in simulation.
pub struct ArmSim {
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    joints: Vec<MultibodyJointHandle>,
    model: ArmModel,
    t_s: f64,
    /// Joint angles (rad) and speeds (rad/s), read from rapier after each change.
    q: Vec<f64>,
    qdot: Vec<f64>,
}

impl std::fmt::Debug for ArmSim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmSim")
            .field("joints", &self.model.joints.len())
            .field("t_s", &self.t_s)
            .finish()
    }
}

impl ArmSim {
    /// Build the multibody at joint angles `q0` (rad) with time step `dt_s` (s) and
    /// gravity `g_W` (m/s²).
    pub fn new(
        model: ArmModel,
        q0: &[f64],
        dt_s: f64,
        g_W: Vector3<f64>,
    ) -> Result<Self, ArmError> {
        model.check(q0)?;
        if let Some(j) = model.joints.iter().find(|j| j.transmission.is_some()) {
            return Err(ArmError::BadLink {
                link: j.child.name.clone(),
                reason: format!(
                    "joint {}: rapier's multibody simulates rigid drive trains only (a two-mass \
                     transmission needs the reduced solver)",
                    j.name
                ),
            });
        }
        let mut world = PhysicsWorld::new();
        world.gravity = rv(&g_W);
        world.integration_parameters.dt = dt_s;
        // rapier re-solves the multibody dynamics at every solver iteration (substep).
        // Without contacts, one iteration solves the joint motors exactly enough: the
        // pendulum period and the stepper lag tests pin the result at this setting.
        world.integration_parameters.num_solver_iterations = 1;
        let base = world
            .bodies
            .insert(RigidBodyBuilder::fixed().pose(rpose(&model.X_WB)));
        let mut bodies = vec![base];
        let mut joints = Vec::new();
        let mut X_WP = model.X_WB;
        for j in &model.joints {
            let c = &j.child;
            let X_WC = X_WP * j.X_PJ;
            let i = c.inertia_L;
            let inertia = RMat::from_cols(
                RVec::new(i[(0, 0)], i[(1, 0)], i[(2, 0)]),
                RVec::new(i[(0, 1)], i[(1, 1)], i[(2, 1)]),
                RVec::new(i[(0, 2)], i[(1, 2)], i[(2, 2)]),
            );
            let mp = MassProperties::with_inertia_matrix(rv(&c.com_L), c.mass_kg, inertia);
            let body = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .pose(rpose(&X_WC))
                    .additional_mass_properties(mp)
                    .can_sleep(false),
            );
            let align =
                UnitQuaternion::rotation_between(&Vector3::x(), &j.axis_J).unwrap_or_else(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
                });
            let frame1 = j.X_PJ * Isometry3::from_parts(Translation3::identity(), align);
            let frame2 = Isometry3::from_parts(Translation3::identity(), align);
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(rpose(&frame1))
                .local_frame2(rpose(&frame2))
                .build();
            let parent = *bodies.last().ok_or_else(|| ArmError::Attach {
                joint: j.name.clone(),
            })?;
            let h = world
                .multibody_joints
                .insert(parent, body, joint, true)
                .ok_or_else(|| ArmError::Attach {
                    joint: j.name.clone(),
                })?;
            bodies.push(body);
            joints.push(h);
            X_WP = X_WC;
        }
        let mut sim = Self {
            world,
            bodies,
            joints,
            model,
            t_s: 0.0,
            q: Vec::new(),
            qdot: Vec::new(),
        };
        sim.configure(q0)?;
        sim.read_state();
        Ok(sim)
    }

    /// Set armature and damping, and move the joints to `q0` (rad).
    fn configure(&mut self, q0: &[f64]) -> Result<(), ArmError> {
        let Some(&first) = self.joints.first() else {
            return Ok(());
        };
        let Some((mb, _)) = self.world.multibody_joints.get_mut(first) else {
            return Err(ArmError::Attach {
                joint: self.model.joints[0].name.clone(),
            });
        };
        let ndofs = mb.ndofs();
        let dofs: Vec<Option<usize>> = (0..self.model.joints.len())
            .map(|k| mb.link(k + 1).map(|l| l.assembly_id()))
            .collect();
        let mut disp = vec![0.0; ndofs];
        for (k, j) in self.model.joints.iter().enumerate() {
            // Link k+1 of the multibody (link 0 is the fixed root); one dof each.
            if let Some(dof) = dofs[k].filter(|d| *d < ndofs) {
                disp[dof] = q0[k];
                mb.armature_mut()[dof] = j.armature_kgm2;
                mb.damping_mut()[dof] = j.damping_nms;
                mb.frictions_mut()[dof] = j.friction_nm;
            }
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&self.world.bodies, true);
        mb.update_rigid_bodies(&mut self.world.bodies, true);
        Ok(())
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.model.joints.len()
    }

    /// True for an arm without joints.
    pub fn is_empty(&self) -> bool {
        self.model.joints.is_empty()
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The step (s).
    pub fn dt_s(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// Joint angles (rad).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint speeds (rad/s).
    pub fn qdot(&self) -> &[f64] {
        &self.qdot
    }

    /// Read the joint coordinates and speeds out of rapier (NaN for a joint it lost).
    fn read_state(&mut self) {
        let mbs = &self.world.multibody_joints;
        let link = |h: &MultibodyJointHandle| {
            mbs.get(*h)
                .and_then(|(mb, link)| mb.link(link).map(|l| (mb, l)))
        };
        self.q.clear();
        self.q.extend(
            self.joints
                .iter()
                .map(|h| link(h).map_or(f64::NAN, |(_, l)| l.joint().coords()[3])),
        );
        self.qdot.clear();
        self.qdot.extend(
            self.joints
                .iter()
                .map(|h| link(h).map_or(f64::NAN, |(mb, l)| mb.joint_velocity(l)[0])),
        );
    }

    /// Pose of link `k` in W (0: the base; k ≥ 1: the child of joint k-1).
    pub fn X_WL(&self, k: usize) -> Option<Isometry3<f64>> {
        let h = self.bodies.get(k)?;
        self.world.bodies.get(*h).map(|b| npose(b.position()))
    }

    /// Linear velocity of link k's frame origin (m/s) and angular velocity (rad/s), in W.
    pub fn velocity_WL(&self, k: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let h = self.bodies.get(k)?;
        let b = self.world.bodies.get(*h)?;
        let p = b.position().translation;
        Some((nv(b.velocity_at_point(p)), nv(b.angvel())))
    }

    /// Set the joint speeds (rad/s), one per joint.
    pub fn set_qdot(&mut self, qdot: &[f64]) -> Result<(), ArmError> {
        if qdot.len() != self.joints.len() {
            return Err(ArmError::Arity {
                expected: self.joints.len(),
                got: qdot.len(),
            });
        }
        for (h, v) in self.joints.iter().zip(qdot) {
            if let Some((mb, link)) = self.world.multibody_joints.get_mut(*h)
                && let Some(id) = mb.link(link).map(|l| l.assembly_id())
            {
                mb.generalized_velocity_mut()[id] = *v;
            }
        }
        self.read_state();
        Ok(())
    }

    /// Advance one step, the drives from `law`, asked once for the whole step (rapier
    /// solves its joint motors once per step).
    pub fn step_law(&mut self, law: &mut DriveLaw<'_>) -> Result<(), ArmError> {
        let mut drives = vec![JointDrive::default(); self.len()];
        law(self.dt_s(), self.q(), self.qdot(), &mut drives);
        self.step_drives(&drives)
    }

    /// Advance one step with a drive per joint.
    pub fn step_drives(&mut self, drives: &[JointDrive]) -> Result<(), ArmError> {
        if drives.len() != self.joints.len() {
            return Err(ArmError::Arity {
                expected: self.joints.len(),
                got: drives.len(),
            });
        }
        if let Some(i) = drives.iter().position(|d| !d.is_finite()) {
            return Err(ArmError::NonFinite {
                t_s: self.t_s,
                joint: self.model.joints[i].name.clone(),
            });
        }
        for (h, d) in self.joints.iter().zip(drives) {
            if let Some((mb, link)) = self.world.multibody_joints.get_mut(*h)
                && let Some(l) = mb.link_mut(link)
            {
                let data = &mut l.joint.data;
                data.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
                data.set_motor(
                    JointAxis::AngX,
                    d.target_q_rad,
                    d.target_qdot_radps,
                    d.stiffness_nm_per_rad.max(0.0),
                    d.damping_nms.max(0.0),
                );
                // No spring and no damper: no motor at all (rapier would otherwise solve
                // it as a rigid velocity constraint).
                let active = d.stiffness_nm_per_rad > 0.0 || d.damping_nms > 0.0;
                data.set_motor_max_force(JointAxis::AngX, if active { Real::MAX } else { 0.0 });
            }
        }
        for h in &self.bodies {
            if let Some(b) = self.world.bodies.get_mut(*h) {
                b.reset_torques(false);
            }
        }
        for (k, d) in drives.iter().enumerate() {
            let t = d.torque_nm;
            let (parent, child) = (self.bodies[k], self.bodies[k + 1]);
            let axis_W = self
                .world
                .bodies
                .get(child)
                .map(|b| nq(b.position().rotation) * self.model.joints[k].axis_J.into_inner())
                .unwrap_or_else(Vector3::zeros);
            if let Some(b) = self.world.bodies.get_mut(child) {
                b.add_torque(rv(&(axis_W * t)), true);
            }
            if let Some(b) = self.world.bodies.get_mut(parent) {
                b.add_torque(rv(&(-axis_W * t)), true);
            }
        }
        self.world.step();
        let dt = self.world.integration_parameters.dt;
        self.t_s += dt;
        self.read_state();
        if let Some(i) = self.q.iter().position(|v| !v.is_finite()) {
            return Err(ArmError::NonFinite {
                t_s: self.t_s,
                joint: self.model.joints[i].name.clone(),
            });
        }
        Ok(())
    }
}
