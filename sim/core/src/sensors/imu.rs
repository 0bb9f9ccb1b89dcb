//! The IMU on the radar head: a 3-axis accelerometer and a 3-axis gyroscope.
//!
//! # Measurement model (per axis triad, body frame B of the IMU)
//!
//! ```text
//! f̃_B = (I + M_a)(1 + s_a) f_B + b_a + n_a,     f_B = R_WBᵀ (a_W − g_W)   (m/s²)
//! ω̃_B = (I + M_g)(1 + s_g) ω_B + b_g + n_g                                (rad/s)
//! ```
//!
//! with `g_W = (0, 0, −9.80665)` m/s², scale-factor errors `s` (dimensionless), small
//! misalignments `M` (skew-symmetric, rad), white noise `n` and bias `b`. Following the
//! Kalibr convention, a white noise density `σ` (unit/√Hz) gives discrete noise
//! `σ / √Δt` per sample, and a bias random walk density `σ_b` (unit/s/√Hz) a bias step
//! `σ_b √Δt` per sample. Bias instability is a first-order Gauss–Markov process with
//! steady-state standard deviation `σ_bi` and correlation time `τ_c`:
//! `b_{k+1} = φ b_k + σ_bi sqrt(1 − φ²) w_k`, `φ = exp(−Δt/τ_c)`. The turn-on bias is drawn
//! once per run with standard deviation `σ_0`.
//!
//! # Defaults: an ADIS16448-class MEMS IMU
//! The values of the public Gazebo/RotorS IMU plugin for the ADIS16448 (also in
//! facts.md): gyro noise 2·35/3600 °/s/√Hz = 3.394e-4 rad/s/√Hz, gyro bias walk
//! 3.8785e-5 rad/s²/√Hz, gyro bias correlation time 1000 s; accel noise 4e-3 m/s²/√Hz,
//! accel bias walk 6e-3 m/s³/√Hz, accel correlation time 300 s. Bias instability from the
//! ADIS16448 data sheet class: 14.5 °/h (7.0e-5 rad/s) and 0.25 mg (2.45e-3 m/s²).
//! Turn-on biases, scale factors and misalignments default to 0 (calibrated unit); set them
//! to study a miscalibrated one.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use radar_model::standard_normal;
use rand_core::Rng;
use serde::{Deserialize, Serialize};

/// Standard gravity (m/s²), exact by definition (CGPM 1901).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// Noise settings of one sensor triad (accelerometer or gyroscope). Units: `U` is m/s² for
/// the accelerometer and rad/s for the gyroscope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TriadNoise {
    /// White noise density (U/√Hz).
    pub noise_density: f64,
    /// Bias random walk density (U/s/√Hz).
    pub bias_random_walk: f64,
    /// Bias instability: steady-state standard deviation of the Gauss–Markov bias (U).
    pub bias_instability: f64,
    /// Correlation time of the Gauss–Markov bias (s).
    pub bias_correlation_time_s: f64,
    /// Standard deviation of the turn-on bias (U).
    #[serde(default)]
    pub turn_on_bias_sigma: f64,
    /// Scale-factor error (dimensionless, e.g. 1e-3 for 1000 ppm).
    #[serde(default)]
    pub scale_factor: f64,
    /// Misalignment angles about x, y, z (rad).
    #[serde(default)]
    pub misalignment_rad: [f64; 3],
}

/// Settings of the IMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSpec {
    /// Name of the part class these numbers stand for.
    #[serde(default = "default_class")]
    pub class: String,
    /// Output rate (Hz).
    pub rate_hz: f64,
    /// Accelerometer (U = m/s²).
    pub accel: TriadNoise,
    /// Gyroscope (U = rad/s).
    pub gyro: TriadNoise,
}

fn default_class() -> String {
    "custom".into()
}

impl ImuSpec {
    /// ADIS16448-class defaults (see the module docs), at 200 Hz.
    pub fn adis16448() -> Self {
        Self {
            class: "ADIS16448 (Gazebo/RotorS plugin values)".into(),
            rate_hz: 200.0,
            accel: TriadNoise {
                noise_density: 4.0e-3,
                bias_random_walk: 6.0e-3,
                bias_instability: 2.45e-3,
                bias_correlation_time_s: 300.0,
                turn_on_bias_sigma: 0.0,
                scale_factor: 0.0,
                misalignment_rad: [0.0; 3],
            },
            gyro: TriadNoise {
                noise_density: 2.0 * 35.0 / 3600.0 * std::f64::consts::PI / 180.0,
                bias_random_walk: 3.8785e-5,
                bias_instability: 7.0e-5,
                bias_correlation_time_s: 1000.0,
                turn_on_bias_sigma: 0.0,
                scale_factor: 0.0,
                misalignment_rad: [0.0; 3],
            },
        }
    }
}

/// One IMU output sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time (s).
    pub t_s: f64,
    /// Measured specific force in B (m/s²).
    pub accel_B: Vector3<f64>,
    /// Measured angular rate of B in W, expressed in B (rad/s).
    pub gyro_B: Vector3<f64>,
}

#[derive(Debug, Clone)]
struct TriadState {
    noise: TriadNoise,
    shape: Matrix3<f64>,
    walk: Vector3<f64>,
    markov: Vector3<f64>,
    turn_on: Vector3<f64>,
}

impl TriadState {
    fn new(noise: TriadNoise, rng: &mut impl Rng) -> Self {
        let m = noise.misalignment_rad;
        let skew = Matrix3::new(0.0, -m[2], m[1], m[2], 0.0, -m[0], -m[1], m[0], 0.0);
        let shape = (Matrix3::identity() + skew) * (1.0 + noise.scale_factor);
        let turn_on = Vector3::from_fn(|_, _| noise.turn_on_bias_sigma * standard_normal(rng));
        let markov = Vector3::from_fn(|_, _| noise.bias_instability * standard_normal(rng));
        Self {
            noise,
            shape,
            walk: Vector3::zeros(),
            markov,
            turn_on,
        }
    }

    fn measure(&mut self, truth: &Vector3<f64>, dt: f64, rng: &mut impl Rng) -> Vector3<f64> {
        let n = &self.noise;
        let white = n.noise_density / dt.sqrt();
        let out = self.shape * truth
            + self.turn_on
            + self.walk
            + self.markov
            + Vector3::from_fn(|_, _| white * standard_normal(rng));
        let step = n.bias_random_walk * dt.sqrt();
        self.walk += Vector3::from_fn(|_, _| step * standard_normal(rng));
        if n.bias_correlation_time_s > 0.0 && n.bias_instability > 0.0 {
            let phi = (-dt / n.bias_correlation_time_s).exp();
            let s = n.bias_instability * (1.0 - phi * phi).sqrt();
            self.markov = self.markov * phi + Vector3::from_fn(|_, _| s * standard_normal(rng));
        }
        out
    }
}

/// An IMU in operation, with its own bias states.
#[derive(Debug, Clone)]
pub struct Imu {
    spec: ImuSpec,
    accel: TriadState,
    gyro: TriadState,
}

impl Imu {
    /// A new IMU; the turn-on biases and initial Gauss–Markov states are drawn from `rng`.
    pub fn new(spec: ImuSpec, rng: &mut impl Rng) -> Self {
        let accel = TriadState::new(spec.accel, rng);
        let gyro = TriadState::new(spec.gyro, rng);
        Self { spec, accel, gyro }
    }

    /// The settings.
    pub fn spec(&self) -> &ImuSpec {
        &self.spec
    }

    /// One sample at `t_s` from the true motion of B: acceleration of its origin `a_W`
    /// (m/s²), orientation `R_WB`, angular rate `w_B` (rad/s, in B). Advances the biases by
    /// one output period.
    pub fn sample(
        &mut self,
        t_s: f64,
        a_W: &Vector3<f64>,
        R_WB: &UnitQuaternion<f64>,
        w_B: &Vector3<f64>,
        rng: &mut impl Rng,
    ) -> ImuSample {
        let dt = 1.0 / self.spec.rate_hz;
        let g_W = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_MPS2);
        let f_B = R_WB.inverse_transform_vector(&(a_W - g_W));
        ImuSample {
            t_s,
            accel_B: self.accel.measure(&f_B, dt, rng),
            gyro_B: self.gyro.measure(w_B, dt, rng),
        }
    }
}

/// The motion an integrating IMU senses over one sample interval of `T_s` (s): the
/// velocity increment and the attitude increment (Δv, Δθ) divided by `T_s`. MEMS IMUs
/// with decimation filters report this to first order, and it does not alias vibration
/// above the output rate.
///
/// From the body's attitude and velocity at the interval's start (`R_WB0`, `v_WB0`) and
/// end (`R_WB1`, `v_WB1`) it returns the mean acceleration and the mean body rate
///
/// ```text
/// ā_W = (v_WB1 − v_WB0) / T        (m/s², in W)
/// ω̄_B = log(R_WB0ᵀ R_WB1) / T      (rad/s, in B)
/// ```
///
/// exact for constant acceleration and for rotation at a constant rate about a fixed axis.
/// Feed them to [`Imu::sample`] with the attitude at the interval's end.
pub fn interval_motion(
    R_WB0: &UnitQuaternion<f64>,
    v_WB0: &Vector3<f64>,
    R_WB1: &UnitQuaternion<f64>,
    v_WB1: &Vector3<f64>,
    T_s: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    (
        (v_WB1 - v_WB0) / T_s,
        (R_WB0.inverse() * R_WB1).scaled_axis() / T_s,
    )
}

/// Record a stationary, level IMU for `duration_s` (s) at its rate, seeded by `seed`, as
/// CSV with columns `t_s, ax, ay, az, gx, gy, gz` (m/s², rad/s).
pub fn stationary_csv(spec: &ImuSpec, duration_s: f64, seed: u64) -> String {
    let mut rng = crate::rng::named_rng(seed, "imu", 0);
    let mut imu = Imu::new(spec.clone(), &mut rng);
    let n = (duration_s * spec.rate_hz).round() as usize;
    let mut out = String::with_capacity(n * 120 + 32);
    out.push_str("t_s,ax,ay,az,gx,gy,gz\n");
    let (z, id) = (Vector3::zeros(), UnitQuaternion::identity());
    for k in 0..n {
        let t = k as f64 / spec.rate_hz;
        let s = imu.sample(t, &z, &id, &z, &mut rng);
        let (a, g) = (s.accel_B, s.gyro_B);
        out.push_str(&format!(
            "{t},{},{},{},{},{},{}\n",
            a.x, a.y, a.z, g.x, g.y, g.z
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::named_rng;

    #[test]
    fn interval_motion_is_exact_for_constant_acceleration_and_rate() {
        let T = 0.005;
        let a_W = Vector3::new(0.3, -1.2, 2.5);
        let w_B = Vector3::new(0.2, -0.1, 0.4);
        let R0 = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let R1 = R0 * UnitQuaternion::from_scaled_axis(w_B * T);
        let v0 = Vector3::new(0.1, 0.0, -0.05);
        let (a, w) = interval_motion(&R0, &v0, &R1, &(v0 + a_W * T), T);
        // Tolerances: a few ulps of the inputs, divided by T.
        assert!((a - a_W).norm() <= 8.0 * f64::EPSILON * (v0.norm() + a_W.norm() * T) / T);
        assert!((w - w_B).norm() <= 64.0 * f64::EPSILON / T, "{w} vs {w_B}");
    }

    #[test]
    fn a_level_imu_at_rest_reads_gravity_up() {
        let mut spec = ImuSpec::adis16448();
        spec.accel = TriadNoise {
            noise_density: 0.0,
            bias_random_walk: 0.0,
            bias_instability: 0.0,
            ..spec.accel
        };
        let mut rng = named_rng(0, "imu", 0);
        let mut imu = Imu::new(spec, &mut rng);
        let s = imu.sample(
            0.0,
            &Vector3::zeros(),
            &UnitQuaternion::identity(),
            &Vector3::zeros(),
            &mut rng,
        );
        assert!((s.accel_B - Vector3::new(0.0, 0.0, STANDARD_GRAVITY_MPS2)).norm() < 1e-12);
        // Rolled 90° about x: R_WBᵀ (0, 0, g) = (0, g, 0).
        let r = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let s = imu.sample(0.0, &Vector3::zeros(), &r, &Vector3::zeros(), &mut rng);
        assert!((s.accel_B - Vector3::new(0.0, STANDARD_GRAVITY_MPS2, 0.0)).norm() < 1e-9);
    }
}
