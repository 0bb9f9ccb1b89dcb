//! The arm in reduced (joint) coordinates: a multibody solver of its own for a serial chain
//! of revolute joints, the drives coupled exactly through the chain's mass matrix.
//!
//! # Equations
//! ```text
//! M(q) q̈ + b(q, q̇) = τ_drive(q, q̇) − β q̇ + τ_friction          (N·m)
//! ```
//! - `b`, the Coriolis, centrifugal and gravity forces, by the recursive Newton–Euler
//!   algorithm at q̈ = 0 with gravity as an upward base acceleration (Featherstone, *Rigid
//!   Body Dynamics Algorithms*, 2008, §5.3), in world coordinates;
//! - `M`, by the composite-rigid-body algorithm (§6.2), plus each joint's armature (the
//!   rotor inertia reflected through its gear) on the diagonal;
//! - the drives `k (q_t − q) + d (q̇_t − q̇) + τ` ([`JointDrive`]) and the joint damping
//!   β taken implicitly by the linearised trapezoidal rule, with `K = diag k`,
//!   `D = diag (d + β)`, `f₀` the net generalised force at a (sub-)step's start:
//!
//!   ```text
//!   (M + h/2 D + h²/4 K) Δv = h f₀ − h²/2 K v₀ + λ,   v₁ = v₀ + Δv,   q₁ = q₀ + h (v₀ + v₁)/2
//!   ```
//!
//!   For a linear oscillator this is the trapezoidal rule itself: no numerical damping
//!   (its amplification factor has modulus 1 at every `ω h`), a frequency error of
//!   `(ω h)²/12`, second-order accurate. A drive's 40–90 Hz mode rings as long as its
//!   physical damping lets it, where a backward-Euler step damps it;
//! - `M` and `b` once per physics step, at its ends: a predictor step with those of the
//!   start places the end, then the step is flown again in sub-steps with `M` and `b`
//!   interpolated linearly between the start and the predicted end (second order overall,
//!   [`ReducedArm::step_with`]); the drive law (the stepper's sine law, the controller's
//!   step count) is evaluated at every sub-step (`[twin] drive_hz`), so the stiff drive is
//!   resolved at the sub-step while the chain is solved at the physics step;
//! - dry (Coulomb) friction as step impulses `λ_j ∈ [−h F_j, h F_j]`, solved exactly on
//!   `A⁻¹` (the chain's coupling included) by an active set, so that a joint whose
//!   friction can hold it ends the step at rest.
//!
//! # Two-mass drive trains
//! A joint with a [`Transmission`](crate::arm::Transmission) has a rotor of its own, angle θ
//! and speed w in joint units (the rotor's over the gear ratio), inertia `J_r` (the
//! joint's armature, then left out of M), joined to the link by the belt or gear mesh:
//!
//! ```text
//! J_r θ̈ = τ_drive(θ, w) − f_s        M q̈ + b = f_s − β q̇ + τ_friction
//! f_s = k_t φ(θ − q) + c_t (w − q̇)    (φ: the wind-up beyond the play, 0 inside it)
//! ```
//!
//! The drive law sees the rotor (the stepper's teeth turn with it) and a motor-side
//! encoder reads θ. Each sub-step linearises the mesh at its start (`k_s = k_t`, `c_s =
//! c_t` while the teeth touch, both 0 in the play) and takes the same trapezoidal rule on
//! both masses; the rotor's row `a_r Δw − e Δq̇ = r_r` (`a_r = J_r + h/2 (d + c_s) + h²/4
//! (k + k_s)`, `e = h/2 c_s + h²/4 k_s`) is diagonal, so it is eliminated into the link's
//! system exactly (`A_jj −= e²/a_r`, `rhs_j += e r_r/a_r`, then `Δw = (r_r + e Δq̇)/a_r`):
//! the chain's system stays n × n. A new arm with transmissions starts with its links at
//! their static sag under gravity (`k_t φ = g(q)`), the rotors where they were placed.
//!
//! Frames as in [`crate::arm`]: `X_PC(q) = X_PJ · Rot(a_J, q)`; the link frame's origin is
//! its joint's origin `o`.

use crate::arm::{ArmError, ArmModel, DriveLaw, JointDrive};
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// Fixed-point rounds of a new arm's sag onto its drive trains at most.
const SAG_ROUNDS: usize = 50;

/// A new arm's links are at rest on their drive trains when a round moves them less (rad).
const SAG_TOLERANCE_RAD: f64 = 1e-13;

/// Rounds of the friction active set at most (each moves one joint to or from its bound;
/// a few suffice for six joints).
const FRICTION_ROUNDS: usize = 64;

/// One link's kinematics at the present `q`, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LinkKin {
    /// Link pose `X_WC`.
    X_WC: Isometry3<f64>,
    /// Joint axis (unit).
    a_W: Vector3<f64>,
    /// Joint origin (m), the link frame's origin.
    o_W: Vector3<f64>,
    /// Centre of mass (m).
    c_W: Vector3<f64>,
    /// Inertia about the centre of mass (kg·m²).
    I_W: Matrix3<f64>,
    /// Mass (kg).
    m: f64,
}

/// The arm in reduced coordinates.
#[derive(Debug, Clone)]
pub struct ReducedArm {
    model: ArmModel,
    g_W: Vector3<f64>,
    dt_s: f64,
    t_s: f64,
    /// Joint angles (rad) and speeds (rad/s).
    q: Vec<f64>,
    qdot: Vec<f64>,
    /// The drives' rotor angles and speeds in joint units (rad, rad/s): the motor side of
    /// a two-mass transmission, `q` and `q̇` themselves on a rigid joint.
    theta: Vec<f64>,
    theta_dot: Vec<f64>,
    /// Per joint, its child link at `q`.
    kin: Vec<LinkKin>,
    /// Sub-steps of the drive law per step ([`ArmDynamics::step_law`](crate::dynamics::ArmDynamics::step_law)).
    substeps: usize,
    /// The friction's buffers and the active set of the last sub-step (see `friction`).
    friction: FrictionScratch,
    /// Buffers the step reuses (no allocation per step).
    scratch: Scratch,
    rigid: Rigid,
}

/// The step's working storage, sized for the arm once.
#[derive(Debug, Clone)]
struct Scratch {
    /// The state at the step's start.
    q0: Vec<f64>,
    v0: Vec<f64>,
    theta0: Vec<f64>,
    w0: Vec<f64>,
    /// Per joint with a transmission, the rotor's row after elimination: `a_r Δw − e Δv =
    /// r_r` as `(r_r, e, a_r)` (see `sub_steps`).
    rotor: Vec<(f64, f64, f64)>,
    /// A sub-step's drives.
    drives: Vec<JointDrive>,
    /// A sub-step's system matrix, right-hand side and `A⁻¹`.
    A: DMatrix<f64>,
    rhs: DVector<f64>,
    W: DMatrix<f64>,
    /// A sub-step's bias forces.
    b: DVector<f64>,
}

/// The rigid-body terms over a step: at its start (`M0`, `b0`) and their change to its
/// predicted end (`dM`, `db`), with the inverse dynamics' buffers.
#[derive(Debug, Clone)]
struct Rigid {
    M0: DMatrix<f64>,
    b0: DVector<f64>,
    dM: DMatrix<f64>,
    db: DVector<f64>,
    F: Vec<Vector3<f64>>,
    N: Vec<Vector3<f64>>,
    tau: Vec<f64>,
    zeros: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            q0: vec![0.0; n],
            v0: vec![0.0; n],
            theta0: vec![0.0; n],
            w0: vec![0.0; n],
            rotor: vec![(0.0, 0.0, 1.0); n],
            drives: vec![JointDrive::default(); n],
            A: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
            W: DMatrix::zeros(n, n),
            b: DVector::zeros(n),
        }
    }

    /// Solve `A Δv = rhs` in place of `rhs` and, with `inverse`, put `A⁻¹` in `W` (the
    /// friction's), by Cholesky. Chains of up to six joints (the R17) take [`Spd6`], on the
    /// stack with fixed loop bounds; longer ones nalgebra's dynamic factor. False when `A`
    /// is not positive definite.
    fn solve(&mut self, inverse: bool) -> bool {
        let n = self.A.nrows();
        if n <= 6 {
            let Some(f) = Spd6::factor(|i, j| self.A[(i, j)], n) else {
                return false;
            };
            let mut x = [0.0; 6];
            x[..n].copy_from_slice(self.rhs.as_slice());
            f.solve(&mut x);
            self.rhs.as_mut_slice().copy_from_slice(&x[..n]);
            if inverse {
                let w = f.inverse();
                for (j, mut col) in self.W.column_iter_mut().enumerate() {
                    for (i, x) in col.iter_mut().enumerate() {
                        *x = w[i][j];
                    }
                }
            }
            return true;
        }
        // The factor takes A's storage and gives it back (no allocation).
        let Some(chol) = nalgebra::Cholesky::new(std::mem::take(&mut self.A)) else {
            self.A = DMatrix::zeros(n, n);
            return false;
        };
        chol.solve_mut(&mut self.rhs);
        if inverse {
            self.W.fill_with_identity();
            chol.solve_mut(&mut self.W);
        }
        self.A = chol.unpack_dirty();
        true
    }
}

/// The Cholesky factor `A = L Lᵀ` of a symmetric positive definite matrix of order
/// `n ≤ 6`, padded to 6 × 6 with the identity: the padding's rows and columns are exact
/// zeros off the diagonal, so they add exact zeros to every sum and the real block's
/// factor, solutions and inverse are the bits they would be unpadded. Fixed bounds let the
/// compiler unroll the loops (the sub-step's solve and friction inverse, ~1.7 million a
/// suitcase scan).
#[derive(Debug, Clone, Copy)]
struct Spd6 {
    /// `L`, lower triangle (row, column).
    l: [[f64; 6]; 6],
    /// `1 / L_ii`.
    inv_diag: [f64; 6],
}

// Index loops: the triangular algorithms read rows and columns of the same matrix at once.
#[allow(clippy::needless_range_loop)]
impl Spd6 {
    /// Factor the matrix whose entry (i, j) is `a(i, j)` for i, j < n (the lower triangle
    /// is read); `None` when a pivot is not above 0.
    fn factor(a: impl Fn(usize, usize) -> f64, n: usize) -> Option<Self> {
        let mut l = [[0.0; 6]; 6];
        let mut inv_diag = [0.0; 6];
        for i in 0..6 {
            for j in 0..=i {
                l[i][j] = match (i < n, i == j) {
                    (true, _) => a(i, j),
                    (false, true) => 1.0,
                    (false, false) => 0.0,
                };
            }
        }
        for j in 0..6 {
            let mut d = l[j][j];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let d = d.sqrt();
            l[j][j] = d;
            inv_diag[j] = 1.0 / d;
            for i in j + 1..6 {
                let mut s = l[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s * inv_diag[j];
            }
        }
        Some(Self { l, inv_diag })
    }

    /// Solve `A x = b` in place of `b` (`L y = b`, then `Lᵀ x = y`).
    fn solve(&self, b: &mut [f64; 6]) {
        let l = &self.l;
        for i in 0..6 {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * b[k];
            }
            b[i] = s * self.inv_diag[i];
        }
        for i in (0..6).rev() {
            let mut s = b[i];
            for k in i + 1..6 {
                s -= l[k][i] * b[k];
            }
            b[i] = s * self.inv_diag[i];
        }
    }

    /// `A⁻¹ = L⁻ᵀ L⁻¹`, from `L⁻¹` by forward substitution.
    fn inverse(&self) -> [[f64; 6]; 6] {
        let l = &self.l;
        let mut li = [[0.0; 6]; 6];
        for j in 0..6 {
            li[j][j] = self.inv_diag[j];
            for i in j + 1..6 {
                let mut s = 0.0;
                for k in j..i {
                    s -= l[i][k] * li[k][j];
                }
                li[i][j] = s * self.inv_diag[i];
            }
        }
        let mut w = [[0.0; 6]; 6];
        for i in 0..6 {
            for j in 0..=i {
                let mut s = 0.0;
                for k in i..6 {
                    s += li[k][i] * li[k][j];
                }
                w[i][j] = s;
                w[j][i] = s;
            }
        }
        w
    }
}

impl Rigid {
    fn new(n: usize) -> Self {
        Self {
            M0: DMatrix::zeros(n, n),
            b0: DVector::zeros(n),
            dM: DMatrix::zeros(n, n),
            db: DVector::zeros(n),
            F: vec![Vector3::zeros(); n],
            N: vec![Vector3::zeros(); n],
            tau: vec![0.0; n],
            zeros: vec![0.0; n],
        }
    }

    /// Fill `A` and `b` with the terms at fraction `a` of the step: `M0 + a dM`,
    /// `b0 + a db`, or the start's throughout in the predictor.
    fn at(&self, predictor: bool, a: f64, A: &mut DMatrix<f64>, b: &mut DVector<f64>) {
        if predictor {
            A.copy_from(&self.M0);
            b.copy_from(&self.b0);
        } else {
            A.zip_zip_apply(&self.M0, &self.dM, |x, m0, d| *x = m0 + d * a);
            b.zip_zip_apply(&self.b0, &self.db, |x, b0, d| *x = b0 + d * a);
        }
    }
}

/// `|d|² 1 − d dᵀ`: the parallel-axis shift of a unit mass by `d` (m²).
fn shift(d: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * d.norm_squared() - d * d.transpose()
}

impl ReducedArm {
    /// The arm at joint angles `q0` (rad), at rest, stepping `dt_s` (s) under gravity
    /// `g_W` (m/s²).
    pub fn new(
        model: ArmModel,
        q0: &[f64],
        dt_s: f64,
        g_W: Vector3<f64>,
    ) -> Result<Self, ArmError> {
        model.check(q0)?;
        let n = q0.len();
        let mut arm = Self {
            model,
            g_W,
            dt_s,
            t_s: 0.0,
            q: q0.to_vec(),
            qdot: vec![0.0; n],
            theta: q0.to_vec(),
            theta_dot: vec![0.0; n],
            kin: Vec::with_capacity(n),
            substeps: 1,
            friction: FrictionScratch::default(),
            scratch: Scratch::new(n),
            rigid: Rigid::new(n),
        };
        arm.update_kinematics();
        arm.sag_to_rest()?;
        Ok(arm)
    }

    /// With transmissions, move the links (not the rotors) to their static equilibrium
    /// under gravity: `k φ(θ − q) = g(q)`, i.e. `q = θ − g(q)/k − sign(g) β/2`, by
    /// fixed-point rounds (the sag is small beside the lever arms, so each round shrinks
    /// the error by about the sag's relative size) until the links move less than
    /// [`SAG_TOLERANCE_RAD`]; belts too soft to carry the arm so are refused.
    fn sag_to_rest(&mut self) -> Result<(), ArmError> {
        if self.model.joints.iter().all(|j| j.transmission.is_none()) {
            return Ok(());
        }
        let zeros = vec![0.0; self.q.len()];
        for _ in 0..SAG_ROUNDS {
            let before = self.q.clone();
            let g = self.inverse_dynamics(&zeros, &zeros);
            for (j, jt) in self.model.joints.iter().enumerate() {
                if let Some(t) = jt.transmission {
                    let sag = sim_core::drives::belt_sag_rad(
                        g[j],
                        t.stiffness_nm_per_rad,
                        t.half_play_rad(),
                    );
                    self.q[j] = self.theta[j] - sag;
                }
            }
            self.update_kinematics();
            let moved = self
                .q
                .iter()
                .zip(&before)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            if moved < SAG_TOLERANCE_RAD {
                return Ok(());
            }
        }
        let j = &self.model.joints[0];
        Err(ArmError::BadLink {
            link: j.child.name.clone(),
            reason: format!(
                "the links find no rest on their drive trains under gravity in {SAG_ROUNDS} \
                 rounds: the belts are too soft to carry the arm"
            ),
        })
    }

    /// Recompute every link's pose, axis, centre of mass and world inertia at `q`.
    fn update_kinematics(&mut self) {
        self.kin.clear();
        let mut X_WP = self.model.X_WB;
        for (j, q) in self.model.joints.iter().zip(&self.q) {
            let X_WJ = X_WP * j.X_PJ;
            let X_WC = X_WJ
                * Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&j.axis_J, *q),
                );
            let R = X_WC.rotation.to_rotation_matrix();
            let R = R.matrix();
            self.kin.push(LinkKin {
                X_WC,
                a_W: X_WC.rotation * j.axis_J.into_inner(),
                o_W: X_WC.translation.vector,
                c_W: (X_WC * nalgebra::Point3::from(j.child.com_L)).coords,
                I_W: R * j.child.inertia_L * R.transpose(),
                m: j.child.mass_kg,
            });
            X_WP = X_WC;
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True for an arm without joints.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Sub-steps of the drive law per step (≥ 1).
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Set the sub-steps of the drive law per step (at least 1).
    pub fn set_substeps(&mut self, substeps: usize) {
        self.substeps = substeps.max(1);
    }

    /// Joint angles (rad).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Joint speeds (rad/s).
    pub fn qdot(&self) -> &[f64] {
        &self.qdot
    }

    /// The drives' rotor angles in joint units (rad): where a motor-side encoder reads
    /// each joint (the joint angle itself on a rigid drive train).
    pub fn motor_q(&self) -> &[f64] {
        &self.theta
    }

    /// The rotors' speeds in joint units (rad/s).
    pub fn motor_qdot(&self) -> &[f64] {
        &self.theta_dot
    }

    /// Pose of link `k` in W (0: the base; k ≥ 1: the child of joint k-1).
    pub fn X_WL(&self, k: usize) -> Option<Isometry3<f64>> {
        match k {
            0 => Some(self.model.X_WB),
            _ => self.kin.get(k - 1).map(|l| l.X_WC),
        }
    }

    /// Linear velocity of link k's frame origin (m/s) and angular velocity (rad/s), in W.
    pub fn velocity_WL(&self, k: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        if k > self.kin.len() {
            return None;
        }
        let (mut v, mut w) = (Vector3::zeros(), Vector3::zeros());
        let mut o_prev = self.model.X_WB.translation.vector;
        for (l, qd) in self.kin.iter().zip(&self.qdot).take(k) {
            v += w.cross(&(l.o_W - o_prev));
            w += l.a_W * *qd;
            o_prev = l.o_W;
        }
        Some((v, w))
    }

    /// Set the joint speeds (rad/s), one per joint (on a two-mass joint the link's; its
    /// rotor keeps its own speed).
    pub fn set_qdot(&mut self, qdot: &[f64]) -> Result<(), ArmError> {
        if qdot.len() != self.q.len() {
            return Err(ArmError::Arity {
                expected: self.q.len(),
                got: qdot.len(),
            });
        }
        self.qdot.copy_from_slice(qdot);
        self.mirror_rigid();
        Ok(())
    }

    /// On the joints without a transmission the rotor is the joint.
    fn mirror_rigid(&mut self) {
        for (j, jt) in self.model.joints.iter().enumerate() {
            if jt.transmission.is_none() {
                self.theta[j] = self.q[j];
                self.theta_dot[j] = self.qdot[j];
            }
        }
    }

    /// Inverse dynamics at the present `q`: the joint torques (N·m) that give the chain,
    /// moving at `qd` (rad/s), the accelerations `qdd` (rad/s²) under gravity, without
    /// armature, damping or friction (recursive Newton–Euler, world coordinates).
    pub fn inverse_dynamics(&self, qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        let n = self.kin.len();
        let (mut F, mut N) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
        let mut tau = vec![0.0; n];
        self.inverse_dynamics_into(qd, qdd, &mut F, &mut N, &mut tau);
        tau
    }

    /// [`Self::inverse_dynamics`] into `tau`, with the links' forces and moments in `F`
    /// and `N` (each one per joint).
    fn inverse_dynamics_into(
        &self,
        qd: &[f64],
        qdd: &[f64],
        F: &mut [Vector3<f64>],
        N: &mut [Vector3<f64>],
        tau: &mut [f64],
    ) {
        let n = self.kin.len();
        // Forward: the motion of each link, gravity as the base accelerating at −g.
        let (mut w, mut dw) = (Vector3::zeros(), Vector3::zeros());
        let mut a_o = -self.g_W;
        let mut o_prev = self.model.X_WB.translation.vector;
        for (k, l) in self.kin.iter().enumerate() {
            let d = l.o_W - o_prev;
            a_o += dw.cross(&d) + w.cross(&w.cross(&d));
            dw += w.cross(&l.a_W) * qd[k] + l.a_W * qdd[k];
            w += l.a_W * qd[k];
            let r = l.c_W - l.o_W;
            let a_c = a_o + dw.cross(&r) + w.cross(&w.cross(&r));
            F[k] = a_c * l.m;
            N[k] = l.I_W * dw + w.cross(&(l.I_W * w));
            o_prev = l.o_W;
        }
        // Backward: force and moment about each joint's origin from its link outward.
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        let mut o_next: Option<Vector3<f64>> = None;
        for k in (0..n).rev() {
            let l = &self.kin[k];
            if let Some(o1) = o_next {
                m += (o1 - l.o_W).cross(&f);
            }
            m += N[k] + (l.c_W - l.o_W).cross(&F[k]);
            f += F[k];
            tau[k] = l.a_W.dot(&m);
            o_next = Some(l.o_W);
        }
    }

    /// The joint-space mass matrix at the present `q` (kg·m²), the armature of the rigid
    /// drive trains included (composite-rigid-body algorithm: `M_ij = a_i · L_i` for i ≤ j, `L_i` the angular
    /// momentum about joint i's origin of the links from j outward turning at unit rate
    /// about joint j).
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let n = self.kin.len();
        let mut M = DMatrix::zeros(n, n);
        self.mass_matrix_into(&mut M);
        M
    }

    /// [`Self::mass_matrix`] into `M` (n × n; every entry written).
    fn mass_matrix_into(&self, M: &mut DMatrix<f64>) {
        let n = self.kin.len();
        let (mut mc, mut cc, mut Ic) = (0.0, Vector3::zeros(), Matrix3::zeros());
        for j in (0..n).rev() {
            let l = &self.kin[j];
            let m = mc + l.m;
            let c = (cc * mc + l.c_W * l.m) / m;
            Ic = Ic + shift(&(cc - c)) * mc + l.I_W + shift(&(l.c_W - c)) * l.m;
            (mc, cc) = (m, c);
            let p = l.a_W.cross(&(cc - l.o_W)) * mc;
            let h = Ic * l.a_W;
            for i in 0..=j {
                let li = &self.kin[i];
                let v = li.a_W.dot(&(h + (cc - li.o_W).cross(&p)));
                M[(i, j)] = v;
                M[(j, i)] = v;
            }
            let jt = &self.model.joints[j];
            if jt.transmission.is_none() {
                M[(j, j)] += jt.armature_kgm2;
            }
        }
    }

    /// Kinetic plus gravitational potential energy (J, potential zero at the world
    /// origin), armature included, with the rotors of the transmissions and the elastic
    /// energy of their wind-up `½ k φ²`.
    pub fn energy_j(&self) -> f64 {
        let v = DVector::from_column_slice(&self.qdot);
        let kinetic = 0.5 * v.dot(&(self.mass_matrix() * &v));
        let potential: f64 = self.kin.iter().map(|l| -l.m * self.g_W.dot(&l.c_W)).sum();
        let drive_trains: f64 = (self.model.joints.iter().enumerate())
            .filter_map(|(j, jt)| {
                let t = jt.transmission?;
                let (phi, _) = t.engaged(self.theta[j] - self.q[j]);
                Some(
                    0.5 * jt.armature_kgm2 * self.theta_dot[j].powi(2)
                        + 0.5 * t.stiffness_nm_per_rad * phi * phi,
                )
            })
            .sum();
        kinetic + potential + drive_trains
    }

    /// Advance one step with a drive per joint, held over the step.
    pub fn step_drives(&mut self, drives: &[JointDrive]) -> Result<(), ArmError> {
        if drives.len() != self.q.len() {
            return Err(ArmError::Arity {
                expected: self.q.len(),
                got: drives.len(),
            });
        }
        self.step_with(1, &mut |_, _, _, out| out.copy_from_slice(drives))
    }

    /// Advance one step in [`Self::substeps`] sub-steps, the drives from `law`
    /// ([`Self::step_with`]).
    pub fn step_law(&mut self, law: &mut DriveLaw<'_>) -> Result<(), ArmError> {
        self.step_with(self.substeps, law)
    }

    /// Advance one step of `dt_s` in `substeps` equal sub-steps, the drives re-evaluated at
    /// each: `law(t, q, q̇, out)` fills one drive per joint for the sub-step that ends `t`
    /// (s) after the step's start, at the sub-step's starting state; it is called once more
    /// for the predictor (`t` = the step) and must give the same drive for the same
    /// arguments.
    ///
    /// The rigid-body terms (`M`, `b`) are computed at the step's ends only: a predictor
    /// (one linearised trapezoidal step with those of the start) places the end, the
    /// corrector pass interpolates them linearly between the start and the predicted end,
    /// which keeps the step second-order accurate; each of its sub-steps is the linearised
    /// trapezoidal rule of the module docs, with friction. The stiff drive law is thus
    /// resolved at `substeps / dt_s` while the chain is solved at `1 / dt_s`.
    pub fn step_with(&mut self, substeps: usize, law: &mut DriveLaw<'_>) -> Result<(), ArmError> {
        let mut rg = std::mem::replace(&mut self.rigid, Rigid::new(0));
        let mut sc = std::mem::replace(&mut self.scratch, Scratch::new(0));
        let r = self.step_in(substeps, law, &mut rg, &mut sc);
        (self.rigid, self.scratch) = (rg, sc);
        r
    }

    /// [`Self::step_with`] in the buffers `rg` and `sc`.
    fn step_in(
        &mut self,
        substeps: usize,
        law: &mut DriveLaw<'_>,
        rg: &mut Rigid,
        sc: &mut Scratch,
    ) -> Result<(), ArmError> {
        sc.q0.copy_from_slice(&self.q);
        sc.v0.copy_from_slice(&self.qdot);
        sc.theta0.copy_from_slice(&self.theta);
        sc.w0.copy_from_slice(&self.theta_dot);
        self.mass_matrix_into(&mut rg.M0);
        self.bias_into(rg, false);
        // The predictor only places the step's end for M and b, which the drives' small
        // vibration hardly moves: one sub-step, no friction.
        self.sub_steps(1, rg, true, law, sc)?;
        self.update_kinematics();
        self.mass_matrix_into(&mut rg.dM);
        rg.dM -= &rg.M0;
        self.bias_into(rg, true);
        self.q.copy_from_slice(&sc.q0);
        self.qdot.copy_from_slice(&sc.v0);
        self.theta.copy_from_slice(&sc.theta0);
        self.theta_dot.copy_from_slice(&sc.w0);
        self.sub_steps(substeps, rg, false, law, sc)?;
        self.t_s += self.dt_s;
        self.update_kinematics();
        Ok(())
    }

    /// The bias forces `b(q, q̇)` at the present state (N·m): into `rg.b0`, or with
    /// `change` as the change from it into `rg.db`.
    fn bias_into(&self, rg: &mut Rigid, change: bool) {
        let Rigid {
            F, N, tau, zeros, ..
        } = rg;
        self.inverse_dynamics_into(&self.qdot, zeros, F, N, tau);
        for (j, t) in rg.tau.iter().enumerate() {
            match change {
                false => rg.b0[j] = *t,
                true => rg.db[j] = *t - rg.b0[j],
            }
        }
    }

    /// `substeps` sub-steps from the present state (not updating the kinematics), the
    /// rigid-body terms at each sub-step's middle from `rg` (the start's in the
    /// `predictor`, interpolated over the step else), friction but in the predictor.
    fn sub_steps(
        &mut self,
        substeps: usize,
        rg: &Rigid,
        predictor: bool,
        law: &mut DriveLaw<'_>,
        sc: &mut Scratch,
    ) -> Result<(), ArmError> {
        let n = self.q.len();
        let m = substeps.max(1);
        let hs = self.dt_s / m as f64;
        for i in 0..m {
            rg.at(predictor, (i as f64 + 0.5) / m as f64, &mut sc.A, &mut sc.b);
            let drives = &mut sc.drives;
            law((i + 1) as f64 * hs, &self.theta, &self.theta_dot, drives);
            if let Some(j) = drives.iter().position(|d| !d.is_finite()) {
                return Err(self.non_finite(j));
            }
            let (A, rhs, b) = (&mut sc.A, &mut sc.rhs, &sc.b);
            for (j, (d, jt)) in drives.iter().zip(&self.model.joints).enumerate() {
                let (q, v) = (self.q[j], self.qdot[j]);
                let k = d.stiffness_nm_per_rad.max(0.0);
                let c = d.damping_nms.max(0.0);
                let beta = jt.damping_nms;
                let Some(t) = jt.transmission else {
                    let f = k * (d.target_q_rad - q) + c * (d.target_qdot_radps - v) - beta * v
                        + d.torque_nm
                        - b[j];
                    A[(j, j)] += 0.5 * hs * (c + beta) + 0.25 * hs * hs * k;
                    rhs[j] = hs * f - 0.5 * hs * hs * k * v;
                    continue;
                };
                // Two masses: the drive on the rotor (θ, w), the transmission between it
                // and the link, linearised at the sub-step's start (engaged or in the play).
                let (th, w) = (self.theta[j], self.theta_dot[j]);
                let (phi, touch) = t.engaged(th - q);
                let (ks, cs) = match touch {
                    true => (t.stiffness_nm_per_rad, t.damping_nms),
                    false => (0.0, 0.0),
                };
                let f_s = t.stiffness_nm_per_rad * phi + cs * (w - v);
                let f_r =
                    k * (d.target_q_rad - th) + c * (d.target_qdot_radps - w) + d.torque_nm - f_s;
                let a_r = jt.armature_kgm2 + 0.5 * hs * (c + cs) + 0.25 * hs * hs * (k + ks);
                let e = 0.5 * hs * cs + 0.25 * hs * hs * ks;
                let r_r = hs * f_r - 0.5 * hs * hs * ((k + ks) * w - ks * v);
                sc.rotor[j] = (r_r, e, a_r);
                // The rotor's row eliminated into the link's (Schur complement).
                A[(j, j)] += 0.5 * hs * (cs + beta) + 0.25 * hs * hs * ks - e * e / a_r;
                rhs[j] =
                    hs * (f_s - beta * v - b[j]) - 0.5 * hs * hs * ks * (v - w) + e * r_r / a_r;
            }
            if !sc.solve(!predictor) {
                return Err(self.non_finite(0));
            }
            let mut dv = std::mem::take(&mut sc.rhs);
            if !predictor {
                self.friction(sc.W.as_slice(), hs, &mut dv);
            }
            for j in 0..n {
                let v1 = self.qdot[j] + dv[j];
                self.q[j] += 0.5 * hs * (self.qdot[j] + v1);
                self.qdot[j] = v1;
                if self.model.joints[j].transmission.is_some() {
                    let (r_r, e, a_r) = sc.rotor[j];
                    let w1 = self.theta_dot[j] + (r_r + e * dv[j]) / a_r;
                    self.theta[j] += 0.5 * hs * (self.theta_dot[j] + w1);
                    self.theta_dot[j] = w1;
                } else {
                    self.theta[j] = self.q[j];
                    self.theta_dot[j] = v1;
                }
            }
            sc.rhs = dv;
            if let Some(j) = (0..n).find(|&j| {
                !(self.q[j].is_finite()
                    && self.qdot[j].is_finite()
                    && self.theta[j].is_finite()
                    && self.theta_dot[j].is_finite())
            }) {
                return Err(self.non_finite(j));
            }
        }
        Ok(())
    }

    /// The state went non-finite (or the mass matrix singular) at joint `i`.
    fn non_finite(&self, i: usize) -> ArmError {
        ArmError::NonFinite {
            t_s: self.t_s,
            joint: self
                .model
                .joints
                .get(i)
                .map(|j| j.name.clone())
                .unwrap_or_default(),
        }
    }

    /// Dry friction: impulses `λ_j ∈ [−h F_j, h F_j]` added to `dv = W (rhs + λ)`
    /// (`W = A⁻¹`) so that each joint either ends the step at rest (`u_j + (W λ)_j = 0`, `u`
    /// the end speeds without friction, its impulse inside the bound) or slides with its
    /// impulse at the bound against its end speed. That is the optimum of the box-bounded
    /// quadratic `½ λᵀ W λ + uᵀ λ`, unique as `W` is positive definite; found exactly by an
    /// active set (the joints at a bound), one joint moved in or out per round. `W` is
    /// symmetric, n × n in either order (exactly for the six-joint factor; for longer
    /// chains nalgebra's `A⁻¹` is symmetric to rounding, and it is read row by row).
    fn friction(&mut self, W: &[f64], h: f64, dv: &mut DVector<f64>) {
        let n = self.q.len();
        let mut fs = std::mem::take(&mut self.friction);
        fs.resize(n);
        let FrictionScratch {
            bound,
            u,
            at,
            lambda,
            w_lambda,
            held,
            ws,
            rhs,
        } = &mut fs;
        let mut any = false;
        for (b, j) in bound.iter_mut().zip(&self.model.joints) {
            *b = h * j.friction_nm.max(0.0);
            any |= *b > 0.0;
        }
        if !any {
            self.friction = fs;
            return;
        }
        for j in 0..n {
            u[j] = self.qdot[j] + dv[j];
            // Frictionless joints sit at a zero bound.
            if bound[j] == 0.0 {
                at[j] = 1;
            }
        }
        // Round-off margins: an end speed or an impulse this close to its limit is at it.
        let speed_tol = 1e-12 * u.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
        let impulse_tol = 1e-12 * bound.iter().fold(0.0f64, |m, b| m.max(*b));
        // `at[j]`: ±1 at the bound ±b_j, 0 held (solved). The search starts from the last
        // sub-step's set (joints keep sticking or sliding from one sub-step to the next),
        // which changes only how fast it ends, not where: the optimum is unique.
        let mut solved = false;
        for _ in 0..FRICTION_ROUNDS {
            let mut m = 0;
            for j in 0..n {
                lambda[j] = f64::from(at[j]) * bound[j];
                if at[j] == 0 {
                    held[m] = j;
                    m += 1;
                }
            }
            // The held joints' impulses: W_SS λ_S = −(u_S + W_SN λ_N) (λ_S is 0 here).
            for a in 0..m {
                let i = held[a];
                let row = &W[i * n..(i + 1) * n];
                let pushed: f64 = row.iter().zip(lambda.iter()).map(|(w, l)| w * l).sum();
                rhs[a] = -(u[i] + pushed);
                for c in 0..m {
                    ws[a * m + c] = row[held[c]];
                }
            }
            if !cholesky_solve(&mut ws[..m * m], m, &mut rhs[..m]) {
                break;
            }
            for a in 0..m {
                lambda[held[a]] = rhs[a];
            }
            // A held joint that needs more than its bound slides: the worst first (the
            // last of equals).
            let mut over: Option<(usize, f64)> = None;
            for &j in &held[..m] {
                let e = lambda[j].abs() - bound[j];
                if e > impulse_tol && over.is_none_or(|(_, w)| e >= w) {
                    over = Some((j, e));
                }
            }
            if let Some((j, _)) = over {
                at[j] = if lambda[j].is_sign_negative() { -1 } else { 1 };
                continue;
            }
            // A sliding joint whose bound impulse would reverse it is held instead.
            mat_vec(W, lambda, w_lambda);
            let mut reversed: Option<(usize, f64)> = None;
            for j in 0..n {
                if bound[j] > 0.0 && at[j] != 0 {
                    let e = f64::from(at[j]) * (u[j] + w_lambda[j]);
                    if e > speed_tol && reversed.is_none_or(|(_, w)| e >= w) {
                        reversed = Some((j, e));
                    }
                }
            }
            match reversed {
                Some((j, _)) => at[j] = 0,
                None => {
                    solved = true;
                    break;
                }
            }
        }
        if !solved {
            mat_vec(W, lambda, w_lambda);
        }
        for i in 0..n {
            dv[i] += w_lambda[i];
        }
        self.friction = fs;
    }
}

/// `out = W x` for a square row-major `W`.
fn mat_vec(W: &[f64], x: &[f64], out: &mut [f64]) {
    let n = x.len();
    for (o, row) in out.iter_mut().zip(W.chunks_exact(n)) {
        *o = row.iter().zip(x).map(|(w, v)| w * v).sum();
    }
}

/// The friction's working storage (see `ReducedArm::friction`), kept between sub-steps:
/// `at` is the last sub-step's active set, where the next search starts.
#[derive(Debug, Clone, Default)]
struct FrictionScratch {
    /// Per joint, the impulse bound `h F_j` (N·m·s).
    bound: Vec<f64>,
    /// Per joint, the end speed without friction (rad/s).
    u: Vec<f64>,
    /// Per joint, ±1 at the bound, 0 held.
    at: Vec<i8>,
    /// Per joint, the impulse (N·m·s), and `W λ` (rad/s).
    lambda: Vec<f64>,
    w_lambda: Vec<f64>,
    /// The held joints, and their system `W_SS` (row-major) and right-hand side.
    held: Vec<usize>,
    ws: Vec<f64>,
    rhs: Vec<f64>,
}

impl FrictionScratch {
    /// Sized for `n` joints (a new arm's joints start held).
    fn resize(&mut self, n: usize) {
        if self.bound.len() == n {
            return;
        }
        *self = Self {
            bound: vec![0.0; n],
            u: vec![0.0; n],
            at: vec![0; n],
            lambda: vec![0.0; n],
            w_lambda: vec![0.0; n],
            held: vec![0; n],
            ws: vec![0.0; n * n],
            rhs: vec![0.0; n],
        };
    }
}

/// Solve `a x = b` in place of `b` for a symmetric positive definite `m × m` matrix `a`
/// (row-major; overwritten by its Cholesky factor `L`, `a = L Lᵀ`, in the lower triangle).
/// False when `a` is not positive definite (a pivot not above 0).
#[allow(clippy::needless_range_loop)] // the triangular algorithm's rows and columns
fn cholesky_solve(a: &mut [f64], m: usize, b: &mut [f64]) -> bool {
    for j in 0..m {
        let d = a[j * m + j] - (0..j).map(|k| a[j * m + k] * a[j * m + k]).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let s = a[i * m + j] - (0..j).map(|k| a[i * m + k] * a[j * m + k]).sum::<f64>();
            a[i * m + j] = s / d;
        }
    }
    for i in 0..m {
        b[i] = (b[i] - (0..i).map(|k| a[i * m + k] * b[k]).sum::<f64>()) / a[i * m + i];
    }
    for i in (0..m).rev() {
        b[i] = (b[i] - (i + 1..m).map(|k| a[k * m + i] * b[k]).sum::<f64>()) / a[i * m + i];
    }
    true
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::dynamics::ArmDynamics;
    use crate::twin::{TwinSpec, arm_model};
    use planner::Robot;
    use sim_core::sensors::imu::{ImuSpec, STANDARD_GRAVITY_MPS2};

    fn r17(q: &[f64], friction: f64) -> ReducedArm {
        let r = Robot::from_urdf_str(sim_core::BUILTIN_R17_URDF).unwrap();
        let spec = TwinSpec::r17_defaults(&r, ImuSpec::adis16448());
        let (model, _) = arm_model(&r, &Isometry3::identity(), &spec.steppers, friction).unwrap();
        ReducedArm::new(
            model,
            q,
            1e-3,
            Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2),
        )
        .unwrap()
    }

    const Q: [f64; 6] = [0.4, -0.7, 1.1, 0.3, -0.5, 0.9];
    const QD: [f64; 6] = [0.5, -0.3, 0.8, -1.2, 0.6, 2.0];

    #[test]
    fn newton_euler_less_its_bias_is_the_mass_matrix_times_the_acceleration() {
        // ID(q, q̇, q̈) − ID(q, q̇, 0) = M(q) q̈ exactly (two algorithms, one identity);
        // eps-scaled: a few ulps of the largest term.
        let mut arm = r17(&Q, 0.0);
        for j in &mut arm.model.joints {
            j.armature_kgm2 = 0.0;
        }
        let M = arm.mass_matrix();
        for k in 0..6 {
            let mut qdd = [0.0; 6];
            qdd[k] = 1.0;
            let a = arm.inverse_dynamics(&QD, &qdd);
            let b = arm.inverse_dynamics(&QD, &[0.0; 6]);
            let scale = a.iter().chain(&b).fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..6 {
                let err = (a[i] - b[i] - M[(i, k)]).abs();
                assert!(err < 64.0 * f64::EPSILON * scale, "M[{i},{k}]: {err:e}");
            }
        }
        // Symmetric positive definite.
        assert!((M.clone() - M.transpose()).abs().max() < 16.0 * f64::EPSILON * M.abs().max());
        assert!(M.cholesky().is_some());
    }

    #[test]
    fn the_mass_matrix_is_the_kinetic_energy_of_the_links() {
        // ½ q̇ᵀ M q̇ = Σ ½ m |v_c|² + ½ ωᵀ I ω over the links, the speeds from the link
        // velocities (an independent path: velocity_WL's recursion).
        let mut arm = r17(&Q, 0.0);
        for j in &mut arm.model.joints {
            j.armature_kgm2 = 0.0;
        }
        arm.set_qdot(&QD).unwrap();
        let v = DVector::from_column_slice(&QD);
        let from_m = 0.5 * v.dot(&(arm.mass_matrix() * &v));
        let mut direct = 0.0;
        for (k, l) in arm.kin.iter().enumerate() {
            let (v_o, w) = arm.velocity_WL(k + 1).unwrap();
            let v_c = v_o + w.cross(&(l.c_W - l.o_W));
            direct += 0.5 * l.m * v_c.norm_squared() + 0.5 * w.dot(&(l.I_W * w));
        }
        assert!(
            (from_m - direct).abs() < 64.0 * f64::EPSILON * direct,
            "{from_m} {direct}"
        );
    }

    #[test]
    fn the_passive_arm_keeps_its_energy_to_second_order_in_the_step() {
        // No damping, friction or armature: the energy drift of a 0.5 s swing falls 4x
        // per halved step (second order) and is small.
        let drift = |dt: f64| {
            let mut arm = r17(&Q, 0.0);
            for j in &mut arm.model.joints {
                j.armature_kgm2 = 0.0;
                j.damping_nms = 0.0;
            }
            arm.dt_s = dt;
            arm.set_qdot(&QD).unwrap();
            let e0 = arm.energy_j();
            let steps = (0.5 / dt).round() as usize;
            let mut worst = 0.0f64;
            for _ in 0..steps {
                arm.step(&[0.0; 6]).unwrap();
                worst = worst.max((arm.energy_j() - e0).abs());
            }
            worst
        };
        let (coarse, fine) = (drift(1e-3), drift(5e-4));
        let ratio = coarse / fine;
        eprintln!("energy drift {coarse:e} J at 1 ms, {fine:e} J at 0.5 ms");
        assert!(
            (3.2..4.8).contains(&ratio),
            "{coarse:e} J / {fine:e} J = {ratio}"
        );
    }

    #[test]
    fn a_stiff_drive_rings_without_numerical_damping() {
        // One joint on a spring k: the trapezoidal rule keeps the oscillator's energy
        // (amplification modulus 1) where backward Euler would lose a fraction 1 − 1/(1 +
        // (ωh)²) per step. The R17's elbow on k = 3e4 N·m/rad, other joints locked stiff.
        let mut arm = r17(&Q0, 0.0);
        for j in &mut arm.model.joints {
            j.damping_nms = 0.0;
        }
        arm.g_W = Vector3::zeros();
        let k = 3e4;
        const Q0: [f64; 6] = [0.0, 0.3, 0.6, 0.0, 0.4, 0.0];
        let hold: Vec<JointDrive> = Q0
            .iter()
            .map(|q| JointDrive {
                stiffness_nm_per_rad: k,
                target_q_rad: *q,
                ..JointDrive::default()
            })
            .collect();
        arm.q[2] += 1e-3;
        arm.update_kinematics();
        let spring = |arm: &ReducedArm| {
            let v = DVector::from_column_slice(&arm.qdot);
            0.5 * v.dot(&(arm.mass_matrix() * &v))
                + arm
                    .q
                    .iter()
                    .zip(Q0)
                    .map(|(q, t)| 0.5 * k * (q - t).powi(2))
                    .sum::<f64>()
        };
        let e0 = spring(&arm);
        let mut lo = f64::INFINITY;
        for _ in 0..2000 {
            arm.step_drives(&hold).unwrap();
            lo = lo.min(spring(&arm) / e0);
        }
        // Over 2 s of ringing at tens of Hz (hundreds of periods): the energy stays
        // within 1 % (the nonlinear chain's O(h²) error), where backward Euler at ωh ≈ 0.3
        // would have lost all but e^-180 of it.
        eprintln!("energy kept: at least {lo} of its start");
        assert!(lo > 0.99, "energy fell to {lo} of its start");
    }

    /// One joint about the vertical (gravity exerts no torque on it), inertia I, dry
    /// friction F, a constant torque τ: below F it stays at rest exactly; above, it
    /// accelerates at (τ − F)/I, which the trapezoidal step integrates exactly (constant
    /// acceleration), so the speed after t is (τ − F) t / I to rounding.
    #[test]
    fn dry_friction_holds_below_its_bound_and_slides_above_it() {
        let (inertia, friction) = (0.2, 1.5);
        let model = turntable_model(inertia, 0.0, friction, None);
        let g = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2);
        for (tau, want) in [(1.0, 0.0), (-1.4, 0.0), (2.5, (2.5 - friction) / inertia)] {
            let mut arm = ReducedArm::new(model.clone(), &[0.0], 1e-3, g).unwrap();
            for _ in 0..500 {
                arm.step(&[tau]).unwrap();
            }
            let v = arm.qdot()[0];
            assert!(
                (v - want * 0.5).abs() <= 1e-12 * want.abs().max(1.0),
                "τ {tau}: {v}"
            );
        }
    }

    /// A turntable joint about the vertical (gravity exerts no torque on it): a disc of
    /// inertia `j_l` about the axis, armature (or rotor) `j_r`, dry friction `friction`,
    /// and its drive train.
    fn turntable_model(
        j_l: f64,
        j_r: f64,
        friction: f64,
        transmission: Option<crate::arm::Transmission>,
    ) -> ArmModel {
        use crate::arm::{ArmJoint, LinkInertia};
        ArmModel {
            X_WB: Isometry3::identity(),
            joints: vec![ArmJoint {
                name: "turntable".into(),
                X_PJ: Isometry3::identity(),
                axis_J: Vector3::z_axis(),
                armature_kgm2: j_r,
                damping_nms: 0.0,
                friction_nm: friction,
                transmission,
                child: LinkInertia {
                    name: "disc".into(),
                    mass_kg: 1.0,
                    com_L: Vector3::zeros(),
                    inertia_L: Matrix3::from_diagonal(&Vector3::new(0.1, 0.1, j_l)),
                },
            }],
        }
    }

    /// The turntable at rest at 0, link `j_l`, rotor `j_r` on the transmission `t`.
    fn turntable(j_l: f64, j_r: f64, t: crate::arm::Transmission) -> ReducedArm {
        let g = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2);
        ReducedArm::new(turntable_model(j_l, j_r, 0.0, Some(t)), &[0.0], 1e-3, g).unwrap()
    }

    fn spring_drive(k: f64) -> JointDrive {
        JointDrive {
            stiffness_nm_per_rad: k,
            ..JointDrive::default()
        }
    }

    #[test]
    fn a_two_mass_drive_train_rings_in_its_two_modes() {
        // Rotor J_r on a drive spring k_d, link J_l on the mesh k_t: M ẍ = −K x with
        // M = diag(J_r, J_l), K = [[k_d + k_t, −k_t], [−k_t, k_t]]. Exact: the modes of
        // M^-½ K M^-½. The trapezoidal rule's only error is its phase, ω t (ωh)²/12 per
        // mode (no amplitude error on a linear system), which bounds the state error; and
        // it is second order (the error falls 4x per halved sub-step).
        let (j_l, j_r, k_t, k_d): (f64, f64, f64, f64) = (0.05, 0.02, 2000.0, 5000.0);
        let t = crate::arm::Transmission {
            stiffness_nm_per_rad: k_t,
            damping_nms: 0.0,
            backlash_rad: 0.0,
        };
        let (x0, t_end) = (1e-3, 0.2);
        let m_half = nalgebra::Matrix2::new(j_r.sqrt(), 0.0, 0.0, j_l.sqrt());
        let m_half_inv = m_half.try_inverse().unwrap();
        let K = nalgebra::Matrix2::new(k_d + k_t, -k_t, -k_t, k_t);
        let eig = (m_half_inv * K * m_half_inv).symmetric_eigen();
        let y0 = m_half * nalgebra::Vector2::new(0.0, x0);
        let modes: Vec<(f64, nalgebra::Vector2<f64>)> = (0..2)
            .map(|i| {
                let u = eig.eigenvectors.column(i).into_owned();
                (eig.eigenvalues[i].sqrt(), m_half_inv * u * u.dot(&y0))
            })
            .collect();
        let exact = |t: f64| {
            modes.iter().fold(nalgebra::Vector2::zeros(), |x, (w, a)| {
                x + a * (w * t).cos()
            })
        };
        let run = |substeps: usize| {
            let mut arm = turntable(j_l, j_r, t);
            arm.q[0] = x0;
            let steps = (t_end / arm.dt_s).round() as usize;
            for _ in 0..steps {
                arm.step_with(substeps, &mut |_, _, _, out| out[0] = spring_drive(k_d))
                    .unwrap();
            }
            let h = arm.dt_s / substeps as f64;
            let want = exact(arm.time_s());
            let err = ((arm.theta[0] - want[0]).powi(2) + (arm.q[0] - want[1]).powi(2)).sqrt();
            let bound: f64 = modes
                .iter()
                .map(|(w, a)| a.norm() * w * t_end * (w * h).powi(2) / 12.0)
                .sum();
            (err, bound)
        };
        let (e8, b8) = run(8);
        let (e16, b16) = run(16);
        eprintln!("two-mass error {e8:e} (bound {b8:e}) at 8, {e16:e} (bound {b16:e}) at 16");
        assert!(e8 <= 1.2 * b8 && e16 <= 1.2 * b16);
        assert!((3.2..4.8).contains(&(e8 / e16)), "{e8:e} / {e16:e}");
    }

    #[test]
    fn in_the_play_the_link_flies_free_and_its_bounce_keeps_the_energy() {
        // Backlash 2e-3 rad: a link started at 0.05 rad/s in the middle of the play feels
        // nothing until it has crossed half of it (0.02 s): no force at all, so it moves
        // at constant speed and the held rotor does not move. Then it meets the teeth and
        // comes back. The mesh is linearised at each sub-step's start, so its entry and
        // exit each change the energy by at most ½ k_t (v h)² (the penetration of one
        // sub-step); in contact the trapezoidal rule keeps a linear system's energy.
        let (j_l, j_r, k_t, k_d, v0) = (0.05, 0.02, 2000.0, 1e4, 0.05);
        let t = crate::arm::Transmission {
            stiffness_nm_per_rad: k_t,
            damping_nms: 0.0,
            backlash_rad: 2e-3,
        };
        let mut arm = turntable(j_l, j_r, t);
        arm.set_qdot(&[v0]).unwrap();
        let energy = |a: &ReducedArm| a.energy_j() + 0.5 * k_d * a.theta[0].powi(2);
        let e0 = energy(&arm);
        let substeps = 8;
        let mut vmin = f64::INFINITY;
        for k in 1..=100 {
            arm.step_with(substeps, &mut |_, _, _, out| out[0] = spring_drive(k_d))
                .unwrap();
            if k == 15 {
                let t = arm.time_s();
                assert!(
                    (arm.q[0] - v0 * t).abs() <= 1e-15,
                    "{} vs {}",
                    arm.q[0],
                    v0 * t
                );
                assert_eq!(
                    (arm.theta[0], arm.theta_dot[0], arm.qdot[0]),
                    (0.0, 0.0, v0)
                );
            }
            vmin = vmin.min(arm.qdot[0]);
        }
        let h = arm.dt_s / substeps as f64;
        let drift = (energy(&arm) - e0).abs();
        let bound = 2.0 * 0.5 * k_t * (v0 * h).powi(2);
        eprintln!("bounce: slowest {vmin} rad/s, energy change {drift:e} J (bound {bound:e})");
        assert!(vmin < -0.5 * v0, "the link did not come back: {vmin}");
        assert!(drift <= 1.2 * bound, "{drift:e} J > {bound:e} J");
    }

    #[test]
    fn an_arm_on_transmissions_starts_at_its_static_sag_and_stays_there() {
        // Each link sits where its mesh carries its gravity torque, k φ(θ − q) = g(q); with
        // each rotor given exactly that torque, nothing moves.
        let mut arm = r17(&Q, 0.0);
        for j in &mut arm.model.joints {
            j.transmission = Some(crate::arm::Transmission {
                stiffness_nm_per_rad: 2e4,
                damping_nms: 5.0,
                backlash_rad: 2e-4,
            });
        }
        arm.q.copy_from_slice(&Q);
        arm.theta.copy_from_slice(&Q);
        arm.update_kinematics();
        arm.sag_to_rest().unwrap();
        let g = arm.inverse_dynamics(&[0.0; 6], &[0.0; 6]);
        for j in 0..6 {
            let t = arm.model.joints[j].transmission.unwrap();
            let (phi, _) = t.engaged(arm.theta[j] - arm.q[j]);
            let carried = t.stiffness_nm_per_rad * phi;
            assert!(
                (carried - g[j]).abs() <= 1e-9 * g[j].abs().max(1e-3),
                "joint {j}"
            );
            assert_eq!(arm.theta[j], Q[j]);
        }
        assert!(
            (arm.q[1] - Q[1]).abs() > 1e-4,
            "the shoulder sags: {}",
            arm.q[1] - Q[1]
        );
        for _ in 0..200 {
            arm.step_with(8, &mut |_, _, _, out| {
                for (o, gj) in out.iter_mut().zip(&g) {
                    *o = JointDrive::torque(*gj);
                }
            })
            .unwrap();
        }
        let fastest = arm
            .qdot
            .iter()
            .chain(&arm.theta_dot)
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(fastest < 1e-9, "{fastest} rad/s");
    }

    #[test]
    fn the_padded_six_by_six_factor_solves_and_inverts_every_order_up_to_six() {
        // A = B Bᵀ + n·1 (symmetric positive definite), orders 1..=6: A x = b and A A⁻¹ = 1
        // to a few ulps of the entries' scale (Higham, *Accuracy and Stability of Numerical
        // Algorithms*, 2002, §10.1: backward error O(n ε) |L||Lᵀ|), and the same answers
        // as nalgebra's dynamic Cholesky to that tolerance.
        for n in 1..=6 {
            let b = DMatrix::from_fn(n, n, |i, j| ((3 * i + 7 * j + 1) as f64 * 0.37).sin());
            let a = &b * b.transpose() + DMatrix::identity(n, n) * n as f64;
            let rhs = DVector::from_fn(n, |i, _| (i as f64 + 0.5).cos());
            let f = Spd6::factor(|i, j| a[(i, j)], n).unwrap();
            let mut x = [0.0; 6];
            x[..n].copy_from_slice(rhs.as_slice());
            f.solve(&mut x);
            let x = DVector::from_column_slice(&x[..n]);
            let scale = a.amax() * x.amax();
            let tol = 16.0 * n as f64 * f64::EPSILON;
            assert!(
                (&a * &x - &rhs).amax() <= tol * scale,
                "order {n}: residual"
            );
            let want = a.clone().cholesky().unwrap().solve(&rhs);
            assert!(
                (&x - want).amax() <= tol * x.amax() * 10.0,
                "order {n}: vs nalgebra"
            );
            let w = f.inverse();
            let w = DMatrix::from_fn(n, n, |i, j| w[i][j]);
            let eye = &a * &w;
            let wscale = a.amax() * w.amax();
            assert!(
                (eye - DMatrix::identity(n, n)).amax() <= tol * wscale,
                "order {n}: A A⁻¹"
            );
        }
        // Not positive definite: a zero pivot and a negative one.
        assert!(Spd6::factor(|_, _| 0.0, 3).is_none());
        assert!(Spd6::factor(|i, j| if i == j { -1.0 } else { 0.0 }, 2).is_none());
    }
}
