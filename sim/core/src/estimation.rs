//! Pose estimation of the radar head: joint encoders (through forward kinematics) fused
//! with the head IMU.
//!
//! # Filter (documented design)
//! *Attitude*: a complementary filter. The gyro propagates `R̂ ← R̂ · exp((ω̃ − b̂_g) Δt)`;
//! each encoder attitude `R_enc` pulls `R̂` toward itself by the fraction `Δt_enc / τ_att`
//! (geodesic interpolation), and the gyro bias estimate follows the residual rotation with
//! time constant `τ_b`. High frequencies come from the gyro, low ones from the encoders.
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
//! Update with each encoder-derived position of I, measurement noise `σ_enc` (m). The lever
//! arm's centripetal and Euler terms are neglected (the head does not rotate in stripmap;
//! at 0.1 rad/s and 5 cm they are below 5e-4 m/s², under the accelerometer noise).
//!
//! *Trigger times*: the head pose at a trigger time between IMU samples is propagated from
//! the last state with the last acceleration.

use crate::sensors::imu::{ImuSample, STANDARD_GRAVITY_MPS2};
use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};

type Mat9 = SMatrix<f64, 9, 9>;

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSpec {
    /// Accelerometer white noise density σ_a (m/s²/√Hz).
    pub accel_noise_density: f64,
    /// Accelerometer bias random walk σ_b (m/s³/√Hz).
    pub accel_bias_random_walk: f64,
    /// Standard deviation of an encoder-derived position (m).
    pub encoder_position_sigma_m: f64,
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
    /// uncertainty `sigma_p_m` (m) and accelerometer bias uncertainty `sigma_b` (m/s²).
    pub fn new(
        spec: EstimatorSpec,
        t_s: f64,
        p_WI: Vector3<f64>,
        R_WI: UnitQuaternion<f64>,
        sigma_p_m: f64,
        sigma_b: f64,
    ) -> Self {
        let mut x = SVector::<f64, 9>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&p_WI);
        let mut p = Mat9::zeros();
        for i in 0..3 {
            p[(i, i)] = sigma_p_m * sigma_p_m;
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

    /// Fuse an encoder-derived pose of I: position (m) and attitude, measured at the state
    /// time; `dt_enc_s` is the encoder sample interval (s).
    pub fn update_encoders(
        &mut self,
        p_WI: &Vector3<f64>,
        R_WI: &UnitQuaternion<f64>,
        dt_enc_s: f64,
    ) {
        let sigma = self.spec.encoder_position_sigma_m;
        self.update_encoders_sigma(p_WI, R_WI, dt_enc_s, sigma);
    }

    /// [`Self::update_encoders`] with the position's standard deviation `sigma_m` (m)
    /// instead of the settings' encoder sigma.
    pub fn update_encoders_sigma(
        &mut self,
        p_WI: &Vector3<f64>,
        R_WI: &UnitQuaternion<f64>,
        dt_enc_s: f64,
        sigma_m: f64,
    ) {
        // Position: Kalman update, H = [I 0 0].
        let s2 = sigma_m.powi(2);
        let hp = self.p.fixed_view::<3, 9>(0, 0).into_owned();
        let s =
            self.p.fixed_view::<3, 3>(0, 0).into_owned() + SMatrix::<f64, 3, 3>::identity() * s2;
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
        // A residual rotation err (rad) left over one encoder interval means the gyro ran
        // ahead by err/Δt; the bias estimate moves toward that at 1/τ_b.
        self.b_g -= err / self.spec.gyro_bias_time_constant_s;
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
}

impl ArmKinematics<'_> {
    /// The IMU point's pose X_WI for encoder `counts` read at `t_s` (forward kinematics).
    pub fn X_WI_of(
        &self,
        t_s: f64,
        counts: &[Option<i64>],
    ) -> Result<nalgebra::Isometry3<f64>, TrackError> {
        let q: Vec<f64> = counts
            .iter()
            .enumerate()
            .map(|(i, c)| c.map_or(f64::NAN, |c| (self.to_rad)(i, c)))
            .collect();
        let fk = self.robot.fk(&q).map_err(|e| TrackError::Kinematics {
            t_s,
            reason: e.to_string(),
        })?;
        let X_BI = fk
            .get(self.imu_link)
            .ok_or_else(|| TrackError::Kinematics {
                t_s,
                reason: format!("no link {}", self.imu_link),
            })?;
        Ok(self.X_WB * X_BI)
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
    /// A tracker starting from `est` over `arm`.
    pub fn new(est: PoseEstimator, arm: ArmKinematics<'a>) -> Self {
        Self { est, arm }
    }

    /// Take one reading.
    pub fn apply(&mut self, ev: &SensorEvent) -> Result<(), TrackError> {
        match ev {
            SensorEvent::Imu(s) => self.est.predict(s),
            SensorEvent::Encoders { t_s, counts, dt_s } => {
                let X_WI = self.arm.X_WI_of(*t_s, counts)?;
                let sigma = self.est.spec.encoder_position_sigma_m;
                self.fuse(*t_s, &X_WI.translation.vector, &X_WI, *dt_s, sigma)?;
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
        sigma_m: f64,
    ) -> Result<(), TrackError> {
        self.est
            .update_encoders_sigma(p_WI, &X_WI.rotation, dt_s, sigma_m);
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
    /// along the estimated velocity `v`, and fused with the variance
    /// `σ_enc² + (|v| σ_t)²`, the encoders' own and what the time stamp adds.
    pub fn apply_encoders_at(
        &mut self,
        t_s: f64,
        counts: &[Option<i64>],
        dt_s: f64,
        stamp_sigma_s: f64,
    ) -> Result<(), TrackError> {
        let X_WI = self.arm.X_WI_of(t_s, counts)?;
        let v = self.est.velocity();
        let lead = (t_s - self.est.time_s()).max(0.0);
        let p = X_WI.translation.vector - v * lead;
        let sigma = self
            .est
            .spec
            .encoder_position_sigma_m
            .hypot(v.norm() * stamp_sigma_s);
        self.fuse(t_s, &p, &X_WI, dt_s, sigma)
    }
}
