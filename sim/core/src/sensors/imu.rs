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
//! Kalibr convention, a white noise density `N` (unit/√Hz) gives discrete noise
//! `N / √Δt` per sample, and a bias random walk density `K` (unit/s/√Hz) a bias step
//! `K √Δt` per sample. The turn-on bias is drawn once per run with standard deviation `σ_0`.
//!
//! # Bias instability: a flat Allan floor
//! Data sheets quote the *in-run bias stability* `B` as the minimum of the Allan deviation,
//! the flicker floor between the white noise's −½ slope and the random walk's +½ slope.
//! Flicker noise has no finite-state model; twin approximates it over three decades by a bank
//! of [`BIAS_BANK`] first-order Gauss–Markov processes with correlation times
//! `T_j = τ_c / 10^j` (j = 0..3), each of steady-state deviation `q`, stepped exactly:
//! `x_{k+1} = φ_j x_k + q sqrt(1 − φ_j²) w_k`, `φ_j = exp(−Δt/T_j)` (Kasdin, *Proc. IEEE*
//! 83(5), 1995, §IV: a sum of first-order processes spaced a decade apart is flat to ±5 %).
//! The Allan variance of each is (IEEE Std 952-1997, §C; `u = τ/T`)
//!
//! ```text
//! σ²_GM(τ) = q² (T/τ)² (2u − 3 + 4e^−u − e^−2u)
//! ```
//!
//! and the triad's Allan variance is the sum `N²/τ + Σ_j σ²_GM,j(τ) + K² τ/3`
//! ([`TriadNoise::allan_deviation`]). `q` is solved so that the minimum of that curve is `B`
//! ([`TriadNoise::bank_sigma`]): `bias_instability` means what the data sheet means.
//!
//! # Defaults: the ADIS16448 data sheet
//! Gyro: angle random walk 0.66 °/√h (N = 1.920e-4 rad/s/√Hz), in-run bias stability
//! 14.5 °/h (B = 7.030e-5 rad/s). Accelerometer: velocity random walk 0.11 m/s/√h
//! (N = 1.833e-3 m/s²/√Hz), in-run bias stability 0.25 mg (B = 2.452e-3 m/s²). The data
//! sheet gives no rate random walk; `K = B / sqrt(10 τ_c / 3)` puts the curve's rise through
//! `B` at 10 τ_c, so the floor holds from tens of seconds to about 10⁴ s, as the data sheet's
//! Allan plots show, with `τ_c` = 1000 s. Turn-on biases, scale factors and misalignments
//! default to 0 (calibrated unit); set them to study a miscalibrated one.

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
    /// In-run bias stability B: the minimum of the Allan deviation (U), made by a bank of
    /// Gauss–Markov processes (module docs); 0 for none.
    pub bias_instability: f64,
    /// Longest correlation time τ_c of the bias bank (s); the others are τ_c/10, /100,
    /// /1000. 0 for no bank.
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
    /// ADIS16448 data-sheet defaults (see the module docs), at 200 Hz.
    pub fn adis16448() -> Self {
        let deg = std::f64::consts::PI / 180.0;
        let triad = |noise_density: f64, bias_instability: f64| {
            let bias_correlation_time_s: f64 = 1000.0;
            TriadNoise {
                noise_density,
                bias_random_walk: bias_instability / (10.0 * bias_correlation_time_s / 3.0).sqrt(),
                bias_instability,
                bias_correlation_time_s,
                turn_on_bias_sigma: 0.0,
                scale_factor: 0.0,
                misalignment_rad: [0.0; 3],
            }
        };
        Self {
            class: "ADIS16448 (data sheet: ARW 0.66 °/√h, VRW 0.11 m/s/√h, bias stability 14.5 °/h, 0.25 mg)".into(),
            rate_hz: 200.0,
            // 0.11 m/s/√h = 0.11/60 m/s²/√Hz; 0.25 mg.
            accel: triad(0.11 / 60.0, 0.25e-3 * STANDARD_GRAVITY_MPS2),
            // 0.66 °/√h = 0.66/60 °/s/√Hz; 14.5 °/h.
            gyro: triad(0.66 / 60.0 * deg, 14.5 / 3600.0 * deg),
        }
    }
}

/// Gauss–Markov processes in a bias bank (module docs).
pub const BIAS_BANK: usize = 4;

/// Allan variance of a first-order Gauss–Markov process of unit variance and correlation
/// time `T_s`, at averaging time `tau_s` (IEEE Std 952-1997, §C). For `u = τ/T` below 1e-3
/// the series `2u/3 − u²/2` avoids the cancellation of the closed form.
fn gm_allan_variance(T_s: f64, tau_s: f64) -> f64 {
    let u = tau_s / T_s;
    let f = if u < 1e-3 {
        u * u * u * (2.0 / 3.0 - 0.5 * u)
    } else {
        2.0 * u - 3.0 + 4.0 * (-u).exp() - (-2.0 * u).exp()
    };
    f / (u * u)
}

impl TriadNoise {
    /// Correlation times of the bias bank (s): τ_c, τ_c/10, τ_c/100, τ_c/1000.
    pub fn bank_times_s(&self) -> [f64; BIAS_BANK] {
        std::array::from_fn(|j| self.bias_correlation_time_s / 10f64.powi(j as i32))
    }

    fn has_bank(&self) -> bool {
        self.bias_instability > 0.0 && self.bias_correlation_time_s > 0.0
    }

    /// Allan deviation of one axis at averaging time `tau_s` (U), for bank deviation `q`.
    fn allan_deviation_with(&self, q: f64, tau_s: f64) -> f64 {
        let bank: f64 = match self.has_bank() {
            true => self
                .bank_times_s()
                .iter()
                .map(|&T| gm_allan_variance(T, tau_s))
                .sum(),
            false => 0.0,
        };
        (self.noise_density.powi(2) / tau_s
            + q * q * bank
            + self.bias_random_walk.powi(2) * tau_s / 3.0)
            .sqrt()
    }

    /// The theoretical Allan deviation of one axis at averaging time `tau_s` (U): white
    /// noise, the bias bank and the random walk (module docs). Scale factor, misalignment
    /// and turn-on bias do not show on a stationary record's Allan deviation.
    pub fn allan_deviation(&self, tau_s: f64) -> f64 {
        self.allan_deviation_with(self.bank_sigma(), tau_s)
    }

    /// The minimum of [`Self::allan_deviation_with`] over τ = 1 ms … 10⁷ s (48 points a
    /// decade, then refined by golden section).
    fn allan_minimum_with(&self, q: f64) -> f64 {
        let f = |lt: f64| self.allan_deviation_with(q, 10f64.powf(lt));
        let (lo, hi, n) = (-3.0, 7.0, 480);
        let at = |i: usize| lo + (hi - lo) * i as f64 / n as f64;
        let best = (0..=n)
            .min_by(|&a, &b| f(at(a)).total_cmp(&f(at(b))))
            .unwrap_or(0);
        let (mut a, mut b) = (at(best.saturating_sub(1)), at((best + 1).min(n)));
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..40 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if f(c) < f(d) {
                b = d;
            } else {
                a = c;
            }
        }
        f(0.5 * (a + b))
    }

    /// The minimum of the theoretical Allan deviation (U): `bias_instability` when the
    /// white noise and the random walk alone stay above it, else their own floor.
    pub fn allan_minimum(&self) -> f64 {
        self.allan_minimum_with(self.bank_sigma())
    }

    /// The floor the white noise and the random walk make without the bank (U): a
    /// `bias_instability` at or below it cannot be met.
    pub fn allan_minimum_without_bank(&self) -> f64 {
        self.allan_minimum_with(0.0)
    }

    /// Steady-state deviation q of each bank process (U), solved by bisection so that the
    /// Allan minimum is `bias_instability`; 0 without a bank or when the white noise and
    /// the random walk already reach that floor.
    pub fn bank_sigma(&self) -> f64 {
        let B = self.bias_instability;
        if !self.has_bank() || !B.is_finite() || self.allan_minimum_with(0.0) >= B {
            return 0.0;
        }
        // Each process alone peaks at 0.617 q (u = 1.89), so q = 2 B overshoots B.
        let (mut lo, mut hi) = (0.0, 2.0 * B / 0.617);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            match self.allan_minimum_with(m) < B {
                true => lo = m,
                false => hi = m,
            }
        }
        0.5 * (lo + hi)
    }

    /// The random walk that the bias follows over short horizons (U/s/√Hz): the walk K and
    /// each bank process's `q sqrt(2/T_j)`, added in power. An estimator that models the
    /// bias as a random walk takes this as its process noise.
    pub fn bias_walk_equivalent(&self) -> f64 {
        let q = self.bank_sigma();
        let bank: f64 = match self.has_bank() {
            true => self.bank_times_s().iter().map(|T| 2.0 * q * q / T).sum(),
            false => 0.0,
        };
        (self.bias_random_walk.powi(2) + bank).sqrt()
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
    /// The bank's states (U), its deviation q (U) and its correlation times (s).
    markov: [Vector3<f64>; BIAS_BANK],
    bank_sigma: f64,
    bank_times_s: [f64; BIAS_BANK],
    turn_on: Vector3<f64>,
}

impl TriadState {
    fn new(noise: TriadNoise, rng: &mut impl Rng) -> Self {
        let m = noise.misalignment_rad;
        let skew = Matrix3::new(0.0, -m[2], m[1], m[2], 0.0, -m[0], -m[1], m[0], 0.0);
        let shape = (Matrix3::identity() + skew) * (1.0 + noise.scale_factor);
        let turn_on = Vector3::from_fn(|_, _| noise.turn_on_bias_sigma * standard_normal(rng));
        let q = noise.bank_sigma();
        let markov = std::array::from_fn(|_| Vector3::from_fn(|_, _| q * standard_normal(rng)));
        Self {
            noise,
            shape,
            walk: Vector3::zeros(),
            markov,
            bank_sigma: q,
            bank_times_s: noise.bank_times_s(),
            turn_on,
        }
    }

    fn measure(&mut self, truth: &Vector3<f64>, dt: f64, rng: &mut impl Rng) -> Vector3<f64> {
        let n = &self.noise;
        let white = n.noise_density / dt.sqrt();
        let bank: Vector3<f64> = self.markov.iter().sum();
        let out = self.shape * truth
            + self.turn_on
            + self.walk
            + bank
            + Vector3::from_fn(|_, _| white * standard_normal(rng));
        let step = n.bias_random_walk * dt.sqrt();
        self.walk += Vector3::from_fn(|_, _| step * standard_normal(rng));
        if self.bank_sigma > 0.0 {
            for (x, T) in self.markov.iter_mut().zip(self.bank_times_s) {
                let phi = (-dt / T).exp();
                let s = self.bank_sigma * (1.0 - phi * phi).sqrt();
                *x = *x * phi + Vector3::from_fn(|_, _| s * standard_normal(rng));
            }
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
/// CSV with columns `t_s, ax, ay, az, gx, gy, gz` (m/s², rad/s), written row by row to `out`.
pub fn write_stationary_csv(
    spec: &ImuSpec,
    duration_s: f64,
    seed: u64,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let mut rng = crate::rng::named_rng(seed, "imu", 0);
    let mut imu = Imu::new(spec.clone(), &mut rng);
    let n = (duration_s * spec.rate_hz).round() as usize;
    writeln!(out, "t_s,ax,ay,az,gx,gy,gz")?;
    let (z, id) = (Vector3::zeros(), UnitQuaternion::identity());
    for k in 0..n {
        let t = k as f64 / spec.rate_hz;
        let s = imu.sample(t, &z, &id, &z, &mut rng);
        let (a, g) = (s.accel_B, s.gyro_B);
        writeln!(out, "{t},{},{},{},{},{},{}", a.x, a.y, a.z, g.x, g.y, g.z)?;
    }
    out.flush()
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
    fn gauss_markov_allan_variance_has_its_limits() {
        // u ≪ 1: a random walk of K² = 2/T, σ² = K² τ/3 = 2u/3; u ≫ 1: white noise of
        // density² 2T, σ² = 2T/τ = 2/u (IEEE Std 952, §C). Both with the next term's size.
        for u in [1e-6, 1e-4, 1e-2] {
            let g = gm_allan_variance(1.0, u);
            assert!((g / (2.0 * u / 3.0) - 1.0).abs() < u, "u {u}: {g}");
        }
        for u in [1e3, 1e5] {
            let g = gm_allan_variance(1.0, u);
            assert!((g / (2.0 / u) - 1.0).abs() < 2.0 / u, "u {u}: {g}");
        }
        // The series and the closed form meet at u = 1e-3 to within the closed form's
        // cancellation (≈ ε / u³ relative).
        let (a, b) = (
            gm_allan_variance(1.0, 1e-3 * (1.0 - 1e-12)),
            gm_allan_variance(1.0, 1e-3),
        );
        assert!(
            (a / b - 1.0).abs() < 10.0 * f64::EPSILON * 1e9,
            "{a} vs {b}"
        );
        // A lone process peaks at 0.6174 of its deviation at u = 1.893 (the bound
        // `bank_sigma` brackets with).
        let peak = (1..4000)
            .map(|i| gm_allan_variance(1.0, i as f64 * 1e-3).sqrt())
            .fold(0.0, f64::max);
        assert!((peak - 0.6174).abs() < 1e-4, "{peak}");
    }

    #[test]
    fn the_bank_makes_the_allan_minimum_the_bias_instability() {
        let spec = ImuSpec::adis16448();
        for t in [spec.accel, spec.gyro] {
            let B = t.bias_instability;
            assert!((t.allan_minimum() / B - 1.0).abs() < 1e-9, "{t:?}");
            assert!(t.allan_minimum_without_bank() < 0.5 * B);
            // The floor is flat: within 10 % of B from 40 s to 8000 s (Kasdin's ±5 %
            // ripple and the white noise's tail).
            for tau in [40.0, 100.0, 300.0, 1000.0, 3000.0, 8000.0] {
                let a = t.allan_deviation(tau);
                assert!(a >= B * (1.0 - 1e-9) && a < 1.10 * B, "τ {tau}: {a} vs {B}");
            }
        }
        // Asking for less than the white noise and the walk already give: no bank.
        let mut t = spec.gyro;
        t.bias_instability = 0.5 * t.allan_minimum_without_bank();
        assert_eq!(t.bank_sigma(), 0.0);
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
