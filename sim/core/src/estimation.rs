//! Pose estimation of the radar head: joint encoders (through forward kinematics) fused
//! with the head IMU.
//!
//! # Filter (documented design)
//! *Attitude*: a complementary filter. The gyro propagates `R̂ ← R̂ · exp((ω̃ − b̂_g) Δt)`;
//! each encoder attitude `R_enc` pulls `R̂` toward itself by the fraction `Δt_enc / τ_att`
//! (geodesic interpolation), and the gyro bias estimate follows the residual rotation with
//! time constant `τ_b`. High frequencies come from the gyro, low ones from the encoders.
//! As a loop this is Mahony's PI filter: with the attitude error `e` (rad) the correction
//! rate is `e/τ_att` and the bias rate `−e/(τ_att τ_b)`, so the error obeys
//! `s² + s/τ_att + 1/(τ_att τ_b) = 0`, whose slow root is `−1/τ_b (1 + O(τ_att/τ_b))`: the
//! bias estimate settles with time constant τ_b, the attitude with τ_att.
//!
//! *Position*: a linear Kalman filter on the IMU point I with state `x = [p_WI, v_WI, b_a]`
//! (m, m/s, m/s²). Prediction at the IMU rate with `a_W = R̂ (f̃ − b_a) + g_W`:
//!
//! ```text
//! p ← p + v Δt + ½ a_W Δt²,   v ← v + a_W Δt,   b_a ← b_a
//! Q = σ_a² [Δt³/3, Δt²/2; Δt²/2, Δt] ⊗ I₃  (p, v),   Q_bb = σ_b² Δt I₃
//! ```
//!
//! with `σ_a`, `σ_b` the accelerometer's white noise and bias random walk densities.
//! Update with each encoder-derived position of I, measurement covariance
//! `R = R_WB J_p Σ_q J_pᵀ R_WBᵀ` (m²): the joints' angle variances `Σ_q` (quantisation and
//! noise of the encoders in force) through the IMU point's positional Jacobian `J_p` at the
//! reading ([`ArmKinematics::reading`]). The filter starts at the first encoder reading,
//! with that reading's position, attitude and covariance ([`HeadTracker::start`]). The lever
//! arm's centripetal and Euler terms are neglected (the head does not rotate in stripmap;
//! at 0.1 rad/s and 5 cm they are below 5e-4 m/s², under the accelerometer noise).
//!
//! *Trigger times*: the head pose at a trigger time between IMU samples is propagated from
//! the last state with the last acceleration.

use crate::sensors::imu::{ImuSample, STANDARD_GRAVITY_MPS2};
use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector3};

type Mat9 = SMatrix<f64, 9, 9>;

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSpec {
    /// Accelerometer white noise density σ_a (m/s²/√Hz).
    pub accel_noise_density: f64,
    /// Accelerometer bias random walk σ_b (m/s³/√Hz).
    pub accel_bias_random_walk: f64,
    /// Time constant with which the attitude follows the encoders (s).
    pub attitude_time_constant_s: f64,
    /// Time constant of the gyro bias estimate (s).
    pub gyro_bias_time_constant_s: f64,
}

/// The estimator's state.
#[derive(Debug, Clone)]
pub struct PoseEstimator {
    spec: EstimatorSpec,
    t_s: f64,
    x: SVector<f64, 9>,
    p: Mat9,
    R_WI: UnitQuaternion<f64>,
    b_g: Vector3<f64>,
    last_a_W: Vector3<f64>,
    last_w_I: Vector3<f64>,
}

impl PoseEstimator {
    /// Start at rest at `p_WI` with attitude `R_WI`, at time `t_s`, with initial position
    /// covariance `P_p` (m²) and accelerometer bias uncertainty `sigma_b` (m/s²); the
    /// velocity starts at 0 ± 1 mm/s.
    pub fn new(
        spec: EstimatorSpec,
        t_s: f64,
        p_WI: Vector3<f64>,
        R_WI: UnitQuaternion<f64>,
        P_p: &Matrix3<f64>,
        sigma_b: f64,
    ) -> Self {
        let mut x = SVector::<f64, 9>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&p_WI);
        let mut p = Mat9::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(P_p);
        for i in 0..3 {
            p[(3 + i, 3 + i)] = 1e-6;
            p[(6 + i, 6 + i)] = sigma_b * sigma_b;
        }
        Self {
            spec,
            t_s,
            x,
            p,
            R_WI,
            b_g: Vector3::zeros(),
            last_a_W: Vector3::zeros(),
            last_w_I: Vector3::zeros(),
        }
    }

    /// Time of the state (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Propagate with one IMU sample taken at `imu.t_s` (≥ the state time).
    pub fn predict(&mut self, imu: &ImuSample) {
        let dt = imu.t_s - self.t_s;
        if dt <= 0.0 {
            return;
        }
        let w = imu.gyro_B - self.b_g;
        self.R_WI *= UnitQuaternion::from_scaled_axis(w * dt);
        let b_a = self.x.fixed_rows::<3>(6).into_owned();
        let g_W = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2);
        let a_W = self.R_WI * (imu.accel_B - b_a) + g_W;
        let mut f = Mat9::identity();
        let r = self.R_WI.to_rotation_matrix().into_inner();
        for i in 0..3 {
            f[(i, 3 + i)] = dt;
        }
        f.fixed_view_mut::<3, 3>(0, 6)
            .copy_from(&(-0.5 * dt * dt * r));
        f.fixed_view_mut::<3, 3>(3, 6).copy_from(&(-dt * r));
        let p0 = self.x.fixed_rows::<3>(0).into_owned();
        let v0 = self.x.fixed_rows::<3>(3).into_owned();
        self.x
            .fixed_rows_mut::<3>(0)
            .copy_from(&(p0 + v0 * dt + 0.5 * a_W * dt * dt));
        self.x.fixed_rows_mut::<3>(3).copy_from(&(v0 + a_W * dt));
        let qa = self.spec.accel_noise_density.powi(2);
        let qb = self.spec.accel_bias_random_walk.powi(2);
        let mut q = Mat9::zeros();
        for i in 0..3 {
            q[(i, i)] = qa * dt.powi(3) / 3.0;
            q[(i, 3 + i)] = qa * dt * dt / 2.0;
            q[(3 + i, i)] = qa * dt * dt / 2.0;
            q[(3 + i, 3 + i)] = qa * dt;
            q[(6 + i, 6 + i)] = qb * dt;
        }
        self.p = f * self.p * f.transpose() + q;
        self.t_s = imu.t_s;
        self.last_a_W = a_W;
        self.last_w_I = w;
    }

    /// Fuse an encoder-derived pose of I, measured at the state time: position (m) with
    /// covariance `R_p` (m²) and attitude; `dt_enc_s` is the encoder sample interval (s).
    pub fn update_encoders(
        &mut self,
        p_WI: &Vector3<f64>,
        R_WI: &UnitQuaternion<f64>,
        dt_enc_s: f64,
        R_p: &Matrix3<f64>,
    ) {
        // Position: Kalman update, H = [I 0 0].
        let hp = self.p.fixed_view::<3, 9>(0, 0).into_owned();
        let s = self.p.fixed_view::<3, 3>(0, 0).into_owned() + R_p;
        if let Some(s_inv) = s.try_inverse() {
            let k = hp.transpose() * s_inv;
            let innov = p_WI - self.x.fixed_rows::<3>(0);
            self.x += k * innov;
            self.p = (Mat9::identity() - k * SMatrix::<f64, 3, 9>::identity()) * self.p;
            self.p = 0.5 * (self.p + self.p.transpose());
        }
        // Attitude: complementary pull toward the encoders, and the gyro bias from it.
        let alpha = (dt_enc_s / self.spec.attitude_time_constant_s).clamp(0.0, 1.0);
        let err = (self.R_WI.inverse() * R_WI).scaled_axis();
        self.R_WI *= UnitQuaternion::from_scaled_axis(err * alpha);
        // The integral arm of the PI loop (module docs): ḃ = −e/(τ_att τ_b).
        self.b_g -= err * (alpha / self.spec.gyro_bias_time_constant_s);
    }

    /// Estimated position (m) and attitude of I at time `t_s` (propagated from the state).
    pub fn pose_at(&self, t_s: f64) -> (Vector3<f64>, UnitQuaternion<f64>) {
        let dt = t_s - self.t_s;
        let p = self.x.fixed_rows::<3>(0)
            + self.x.fixed_rows::<3>(3) * dt
            + 0.5 * self.last_a_W * dt * dt;
        let r = self.R_WI * UnitQuaternion::from_scaled_axis(self.last_w_I * dt);
        (p, r)
    }

    /// Estimated gyro bias (rad/s, in I).
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.b_g
    }

    /// Estimated velocity of I (m/s).
    pub fn velocity(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(3).into_owned()
    }

    /// Standard deviation of the position estimate per axis (m).
    pub fn position_sigma_m(&self) -> Vector3<f64> {
        Vector3::new(
            self.p[(0, 0)].sqrt(),
            self.p[(1, 1)].sqrt(),
            self.p[(2, 2)].sqrt(),
        )
    }

    /// True while the state is finite.
    pub fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite()) && self.p.iter().all(|v| v.is_finite())
    }
}

/// One reading as the head tracker takes it, in time order.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorEvent {
    /// An IMU sample.
    Imu(ImuSample),
    /// A read-out of every joint encoder.
    Encoders {
        /// Time of the read-out (s).
        t_s: f64,
        /// One count per actuated joint (counts; `None` before an encoder's first reading).
        counts: Vec<Option<i64>>,
        /// Interval since the previous read-out (s): how far the attitude is pulled.
        dt_s: f64,
    },
}

/// Why the head tracker stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrackError {
    /// Forward kinematics of an encoder read-out failed.
    #[error("forward kinematics of the encoder read-out at t = {t_s} s: {reason}")]
    Kinematics {
        /// Time of the read-out (s).
        t_s: f64,
        /// What failed.
        reason: String,
    },
    /// The estimate is no longer finite.
    #[error("the pose estimate went non-finite at t = {t_s} s")]
    NonFinite {
        /// Time of the read-out that made it so (s).
        t_s: f64,
    },
}

/// Converts an encoder count of joint `i` to its joint angle (rad).
pub type CountsToRad<'a> = Box<dyn Fn(usize, i64) -> f64 + Send + 'a>;

/// How encoder counts become the IMU's pose: forward kinematics of the nominal arm
/// standing at `X_WB`, the IMU on link `imu_link`, the head at `X_IH` from it.
pub struct ArmKinematics<'a> {
    /// The nominal arm.
    pub robot: &'a planner::Robot,
    /// Where it stands (the base in W).
    pub X_WB: nalgebra::Isometry3<f64>,
    /// The IMU's link (index into the robot's links).
    pub imu_link: usize,
    /// The head relative to the IMU.
    pub X_IH: nalgebra::Isometry3<f64>,
    /// Encoder counts of joint `i` to its angle (rad).
    pub to_rad: CountsToRad<'a>,
    /// Standard deviation of each joint's encoder angle (rad): quantisation and noise of
    /// the encoders in force (e.g. [`crate::sensors::encoder::EncoderSpec::angle_sigma_rad`]).
    pub joint_sigma_rad: Vec<f64>,
    /// The drive trains' sag under gravity, when the encoders read the motors and the
    /// estimator knows the belts: `None` takes the encoders' angles as the links'.
    pub sag: Option<SagModel>,
}

/// An elastostatic model of compliant drive trains read by motor-side encoders: each link
/// hangs below its rotor by what its belt carries, `s_j = b_j(q)/k_j + sign(b_j) β_j/2`
/// (b the holding torque of the rigid links, Newton–Euler at rest, [`planner::dynamics`]),
/// so the links stand at `q = θ − s(q)`, found by fixed-point rounds from the encoders'
/// θ (each shrinks the error by about the sag's relative size, ~10⁻³).
#[derive(Debug, Clone, PartialEq)]
pub struct SagModel {
    /// Each joint's drive-train stiffness at the joint, `k` (N·m/rad).
    pub stiffness_nm_per_rad: Vec<f64>,
    /// Each joint's half play, `β/2` (rad).
    pub half_play_rad: Vec<f64>,
    /// Gravity in the base frame B (m/s²).
    pub gravity_B: Vector3<f64>,
}

impl SagModel {
    /// Fixed-point rounds of [`SagModel::links`].
    const ROUNDS: usize = 3;

    /// The links' angles (rad) for the rotors' `theta` (rad) on `robot`.
    pub fn links(&self, robot: &planner::Robot, theta: &[f64]) -> Result<Vec<f64>, String> {
        let n = theta.len();
        if self.stiffness_nm_per_rad.len() != n || self.half_play_rad.len() != n {
            return Err(format!(
                "a sag model of {} joints for {n}",
                self.stiffness_nm_per_rad.len()
            ));
        }
        let id = planner::dynamics::InverseDynamics::new(robot);
        let zeros = vec![0.0; n];
        let mut q = theta.to_vec();
        for _ in 0..Self::ROUNDS {
            let b = id
                .torques(&q, &zeros, &zeros, &self.gravity_B)
                .map_err(|e| e.to_string())?;
            for j in 0..n {
                let sag = crate::drives::belt_sag_rad(
                    b[j],
                    self.stiffness_nm_per_rad[j],
                    self.half_play_rad[j],
                );
                q[j] = theta[j] - sag;
            }
        }
        Ok(q)
    }
}

impl ArmKinematics<'_> {
    /// The IMU point's pose X_WI for encoder `counts` read at `t_s` (forward kinematics),
    /// and the covariance of its position in W (m²): `R_WB J_p Σ_q J_pᵀ R_WBᵀ` with the
    /// positional Jacobian of the IMU's origin at the reading.
    pub fn reading(
        &self,
        t_s: f64,
        counts: &[Option<i64>],
    ) -> Result<(nalgebra::Isometry3<f64>, Matrix3<f64>), TrackError> {
        let kin = |reason: String| TrackError::Kinematics { t_s, reason };
        let q: Vec<f64> = counts
            .iter()
            .enumerate()
            .map(|(i, c)| c.map_or(f64::NAN, |c| (self.to_rad)(i, c)))
            .collect();
        let q = match &self.sag {
            Some(sag) if q.iter().all(|v| v.is_finite()) => {
                sag.links(self.robot, &q).map_err(kin)?
            }
            _ => q,
        };
        let X = self.robot.fk(&q).map_err(|e| kin(e.to_string()))?;
        let X_BI = X
            .get(self.imu_link)
            .ok_or_else(|| kin(format!("no link {}", self.imu_link)))?;
        if self.joint_sigma_rad.len() != q.len() {
            return Err(kin(format!(
                "{} encoder sigmas for {} joints",
                self.joint_sigma_rad.len(),
                q.len()
            )));
        }
        let J = self
            .robot
            .point_jacobian(&X, self.imu_link, &X_BI.translation.vector);
        let Jp = J.fixed_rows::<3>(0);
        let sq =
            nalgebra::DVector::from_iterator(q.len(), self.joint_sigma_rad.iter().map(|s| s * s));
        let R_B = Jp * nalgebra::DMatrix::from_diagonal(&sq) * Jp.transpose();
        let R_WB = self.X_WB.rotation.to_rotation_matrix().into_inner();
        let R_B = Matrix3::from_iterator(R_B.iter().copied());
        Ok((self.X_WB * X_BI, R_WB * R_B * R_WB.transpose()))
    }
}

/// The radar head's pose from the joint encoders and the head IMU: the [`PoseEstimator`]
/// on the IMU point, the encoders through [`ArmKinematics`], and the fixed offset from the
/// IMU to the head. The physics twin and the real R17 both feed it ([`SensorEvent`]s in
/// time order), so the imager is told the same kind of estimate on either.
pub struct HeadTracker<'a> {
    est: PoseEstimator,
    arm: ArmKinematics<'a>,
}

impl<'a> HeadTracker<'a> {
    /// A tracker over `arm` that starts at its first encoder reading, `counts` at `t_s`:
    /// at rest, at that reading's pose, with its position covariance, and an accelerometer
    /// bias uncertainty `sigma_b` (m/s²).
    pub fn start(
        spec: EstimatorSpec,
        arm: ArmKinematics<'a>,
        t_s: f64,
        counts: &[Option<i64>],
        sigma_b: f64,
    ) -> Result<Self, TrackError> {
        let (X_WI, R_p) = arm.reading(t_s, counts)?;
        let est = PoseEstimator::new(
            spec,
            t_s,
            X_WI.translation.vector,
            X_WI.rotation,
            &R_p,
            sigma_b,
        );
        match est.is_finite() {
            true => Ok(Self { est, arm }),
            false => Err(TrackError::NonFinite { t_s }),
        }
    }

    /// Take one reading (an IMU sample before the state time is ignored).
    pub fn apply(&mut self, ev: &SensorEvent) -> Result<(), TrackError> {
        match ev {
            SensorEvent::Imu(s) => self.est.predict(s),
            SensorEvent::Encoders { t_s, counts, dt_s } => {
                let (X_WI, R_p) = self.arm.reading(*t_s, counts)?;
                self.fuse(*t_s, &X_WI.translation.vector, &X_WI, *dt_s, &R_p)?;
            }
        }
        Ok(())
    }

    fn fuse(
        &mut self,
        t_s: f64,
        p_WI: &Vector3<f64>,
        X_WI: &nalgebra::Isometry3<f64>,
        dt_s: f64,
        R_p: &Matrix3<f64>,
    ) -> Result<(), TrackError> {
        self.est.update_encoders(p_WI, &X_WI.rotation, dt_s, R_p);
        match self.est.is_finite() {
            true => Ok(()),
            false => Err(TrackError::NonFinite { t_s }),
        }
    }

    /// The estimated head pose X_WH at `t_s` (propagated from the latest state).
    pub fn X_WH_at(&self, t_s: f64) -> nalgebra::Isometry3<f64> {
        let (p_WI, R_WI) = self.est.pose_at(t_s);
        nalgebra::Isometry3::from_parts(p_WI.into(), R_WI) * self.arm.X_IH
    }

    /// Time of the latest IMU sample taken (s): the estimator's state time.
    pub fn time_s(&self) -> f64 {
        self.est.time_s()
    }

    /// Take an encoder read-out made at `t_s`, at or after the state time (a controller
    /// polled between IMU samples), whose time stamp is uncertain by `stamp_sigma_s` (s;
    /// half the exchange that fetched it): the position is moved back to the state time
    /// along the estimated velocity `v`, and fused with the covariance `R + σ_t² v vᵀ`, the
    /// encoders' own and what the time stamp adds along the motion.
    pub fn apply_encoders_at(
        &mut self,
        t_s: f64,
        counts: &[Option<i64>],
        dt_s: f64,
        stamp_sigma_s: f64,
    ) -> Result<(), TrackError> {
        let (X_WI, R_p) = self.arm.reading(t_s, counts)?;
        let v = self.est.velocity();
        let lead = (t_s - self.est.time_s()).max(0.0);
        let p = X_WI.translation.vector - v * lead;
        let R = R_p + v * v.transpose() * stamp_sigma_s.powi(2);
        self.fuse(t_s, &p, &X_WI, dt_s, &R)
    }
}
