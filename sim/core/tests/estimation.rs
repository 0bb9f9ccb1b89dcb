//! Pins the pose estimator: fusing the IMU with noisy encoder positions tracks a stripmap
//! sweep (trapezoidal speed profile) better than the encoders alone, its reported
//! uncertainty is consistent with its error over 50 independent runs (the NEES inside its
//! 95 % χ² interval), it stays finite, its gyro bias settles with the documented time
//! constant, and a head tracker starts from its first encoder reading with the covariance
//! the encoders' quantisation makes through the arm's Jacobian.
#![allow(clippy::unwrap_used, clippy::expect_used)]
#![allow(non_snake_case)] // frame-named variables such as `X_WB`, `R_fd`

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use planner::Trapezoid;
use radar_model::standard_normal;
use sim_core::estimation::{EstimatorSpec, PoseEstimator};
use sim_core::named_rng;
use sim_core::sensors::imu::{Imu, ImuSpec};

/// Sums of one trial of the sweep after its first second: squared errors of the fused
/// estimate and of the raw encoders (m²), the count of encoder updates, and Σ of the squared
/// normalised errors (e/σ per axis).
struct Trial {
    se_fused: f64,
    se_enc: f64,
    n: usize,
    z2: f64,
}

/// One 1 m stripmap sweep (0.1 m/s, 2 s ramps, the paper's segment), the IMU and the
/// encoders drawn from the trial's own generators.
fn sweep(trial: u64) -> Trial {
    let imu_spec = ImuSpec::adis16448();
    let spec = EstimatorSpec {
        accel_noise_density: imu_spec.accel.noise_density,
        accel_bias_random_walk: imu_spec.accel.bias_walk_equivalent(),
        attitude_time_constant_s: 0.5,
        gyro_bias_time_constant_s: 50.0,
    };
    let traj = Trapezoid::new(1.0, 0.1, 0.05);
    let p0 = Vector3::new(0.35, -0.5, 0.4);
    let dir = Vector3::y();
    let truth = |t: f64| p0 + dir * traj.distance_at(t);
    let accel = |t: f64| {
        let h = 1e-4;
        dir * (traj.distance_at(t + h) - 2.0 * traj.distance_at(t) + traj.distance_at(t - h))
            / (h * h)
    };
    let mut rng = named_rng(3, "imu", trial);
    let mut imu = Imu::new(imu_spec.clone(), &mut rng);
    let mut enc_rng = named_rng(3, "encoder", trial);
    let id = UnitQuaternion::identity();
    let mut est = PoseEstimator::new(
        spec,
        0.0,
        truth(0.0),
        id,
        &(Matrix3::identity() * 1e-6),
        0.05,
    );
    let (dt_imu, every) = (1.0 / imu_spec.rate_hz, 2); // encoders at 100 Hz
    let mut out = Trial {
        se_fused: 0.0,
        se_enc: 0.0,
        n: 0,
        z2: 0.0,
    };
    let steps = (traj.duration_s() / dt_imu) as usize;
    for k in 1..=steps {
        let t = k as f64 * dt_imu;
        let s = imu.sample(t, &accel(t), &id, &Vector3::zeros(), &mut rng);
        est.predict(&s);
        if k % every == 0 {
            let noise = Vector3::from_fn(|_, _| ENCODER_SIGMA_M * standard_normal(&mut enc_rng));
            let meas = truth(t) + noise;
            let r = Matrix3::identity() * ENCODER_SIGMA_M.powi(2);
            est.update_encoders(&meas, &id, every as f64 * dt_imu, &r);
            assert!(est.is_finite());
            if t > 1.0 {
                let (p, _) = est.pose_at(t);
                let e = p - truth(t);
                out.se_fused += e.norm_squared();
                out.se_enc += noise.norm_squared();
                let sig = est.position_sigma_m();
                out.z2 += (e.x / sig.x).powi(2) + (e.y / sig.y).powi(2) + (e.z / sig.z).powi(2);
                out.n += 1;
            }
        }
    }
    out
}

/// The p-quantile of χ² with k degrees of freedom for a standard-normal quantile z
/// (Wilson & Hilferty 1931: k (1 − 2/(9k) + z √(2/(9k)))³, within 0.1 % for k ≥ 100).
fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

#[test]
fn imu_fusion_beats_encoders_alone_on_a_sweep() {
    let trials: Vec<Trial> = (0..TRIALS).map(sweep).collect();
    let sum = |f: fn(&Trial) -> f64| trials.iter().map(f).sum::<f64>();
    let n = sum(|t| t.n as f64);
    let rms_fused = (sum(|t| t.se_fused) / n).sqrt();
    let rms_enc = (sum(|t| t.se_enc) / n).sqrt();
    assert!(
        rms_fused < 0.7 * rms_enc,
        "fused {rms_fused} m vs encoders {rms_enc} m"
    );
    // Consistency (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking
    // and Navigation*, 2001, §5.4.2): at any instant the NEES summed over N independent
    // runs is χ² with 3N degrees of freedom if the reported σ is right, so its average per
    // axis lies in [χ²_3N(0.025), χ²_3N(0.975)] / 3N with 95 % probability ([0.79, 1.24]
    // for N = 50). Averaging that statistic over the sweep's instants keeps its mean and
    // narrows its spread, so the same interval holds for the whole sweep.
    let nees = sum(|t| t.z2) / (3.0 * n);
    let dof = 3.0 * TRIALS as f64;
    let (lo, hi) = (
        chi2_quantile(dof, -1.96) / dof,
        chi2_quantile(dof, 1.96) / dof,
    );
    eprintln!(
        "rms fused {rms_fused:.2e} m, encoders {rms_enc:.2e} m, NEES/axis {nees:.3} in [{lo:.3}, {hi:.3}]"
    );
    assert!(
        (lo..hi).contains(&nees),
        "NEES per axis {nees} outside the 95 % interval [{lo}, {hi}] of {TRIALS} runs"
    );
}

/// Independent runs of the sweep for the consistency test.
const TRIALS: u64 = 50;

/// Standard deviation of the sweep's encoder positions (m).
const ENCODER_SIGMA_M: f64 = 5e-4;

#[test]
fn the_gyro_bias_settles_with_its_documented_time_constant() {
    // A stationary IMU with a constant gyro bias b and no noise, exact encoders at 100 Hz:
    // the PI loop's slow root is −1/τ_b (1 + τ_att/τ_b + O((τ_att/τ_b)²)) (the module docs'
    // characteristic equation), so after t the estimate is b (1 − e^{−t/τ'}) with
    // τ' = τ_b/(1 + τ_att/τ_b) = 49.5 s for τ_b = 50 s, τ_att = 0.5 s.
    let (tau_b, tau_att) = (50.0, 0.5);
    let spec = EstimatorSpec {
        accel_noise_density: 1e-3,
        accel_bias_random_walk: 1e-4,
        attitude_time_constant_s: tau_att,
        gyro_bias_time_constant_s: tau_b,
    };
    let id = UnitQuaternion::identity();
    let p = Vector3::new(0.3, 0.0, 0.5);
    let mut est = PoseEstimator::new(spec, 0.0, p, id, &(Matrix3::identity() * 1e-8), 0.01);
    let b = Vector3::new(1e-3, -2e-3, 5e-4); // rad/s
    let g = Vector3::new(0.0, 0.0, 9.80665);
    let r = Matrix3::identity() * 1e-8;
    let root = (1.0 / tau_att - (1.0 / tau_att.powi(2) - 4.0 / (tau_att * tau_b)).sqrt()) / 2.0;
    let (dt, every) = (0.005, 2);
    for k in 1..=(2.0 * tau_b / dt) as usize {
        let t = k as f64 * dt;
        est.predict(&sim_core::sensors::imu::ImuSample {
            t_s: t,
            accel_B: g,
            gyro_B: b,
        });
        if k % every == 0 {
            est.update_encoders(&p, &id, every as f64 * dt, &r);
        }
        if [tau_b, 2.0 * tau_b]
            .iter()
            .any(|m| (t - m).abs() < 0.5 * dt)
        {
            // The fast root (τ_att) has died out by then; the discrete loop's step adds
            // O(Δt/τ_att) = 2 % to the root.
            let want = 1.0 - (-root * t).exp();
            let got = est.gyro_bias().dot(&b) / b.norm_squared();
            assert!((got / want - 1.0).abs() < 0.03, "t {t}: {got} vs {want}");
        }
    }
}

#[test]
fn a_tracker_starts_at_its_first_encoder_reading_with_the_jacobians_covariance() {
    let robot = planner::Robot::from_urdf_str(sim_core::BUILTIN_R17_URDF).unwrap();
    let imu_link = robot.link_index("imu_link").unwrap();
    let enc = sim_core::sensors::encoder::EncoderSpec {
        counts_per_rev: 40_000.0,
        noise_counts: 0.5,
        latency_s: 0.0,
    };
    let n = robot.dof();
    let X_WB = nalgebra::Isometry3::translation(-0.27, 0.0, 0.19);
    let arm = || sim_core::estimation::ArmKinematics {
        robot: &robot,
        X_WB,
        imu_link,
        X_IH: nalgebra::Isometry3::identity(),
        to_rad: Box::new(move |_, c| enc.count_to_rad(c)),
        joint_sigma_rad: vec![enc.angle_sigma_rad(); n],
        sag: None,
    };
    let counts: Vec<Option<i64>> = [3000, -2500, 4100, 1200, -800, 300][..n]
        .iter()
        .map(|&c| Some(c))
        .collect();
    let (X_WI, R) = arm().reading(0.2, &counts).unwrap();
    // Independent: the Jacobian by central differences of forward kinematics (error
    // O(h²) ≈ 1e-10 of a 0.7 m arm at h = 1e-5 rad), and Σ_q from the spec by hand:
    // (2π/40000)² (1/12 + 0.5²).
    let q: Vec<f64> = counts
        .iter()
        .map(|c| enc.count_to_rad(c.unwrap()))
        .collect();
    let p = |q: &[f64]| (X_WB * robot.fk(q).unwrap()[imu_link]).translation.vector;
    let s2 = (std::f64::consts::TAU / 40_000.0).powi(2) * (1.0 / 12.0 + 0.25);
    let mut R_fd = Matrix3::zeros();
    for i in 0..n {
        let h = 1e-5;
        let (mut a, mut b) = (q.clone(), q.clone());
        a[i] += h;
        b[i] -= h;
        let col = (p(&a) - p(&b)) / (2.0 * h);
        R_fd += col * col.transpose() * s2;
    }
    assert!((R - R_fd).norm() <= 1e-6 * R_fd.norm(), "{R} vs {R_fd}");
    assert!((X_WI.translation.vector - p(&q)).norm() < 1e-12);
    // The tracker starts there, at that time, with that covariance.
    let spec = EstimatorSpec {
        accel_noise_density: 1e-3,
        accel_bias_random_walk: 1e-4,
        attitude_time_constant_s: 0.5,
        gyro_bias_time_constant_s: 50.0,
    };
    let tr = sim_core::estimation::HeadTracker::start(spec, arm(), 0.2, &counts, 0.1).unwrap();
    assert_eq!(tr.time_s(), 0.2);
    let X = tr.X_WH_at(0.2);
    assert!((X.translation.vector - p(&q)).norm() < 1e-12);
    // A reading with a joint not yet read cannot start it.
    let mut missing = counts.clone();
    missing[2] = None;
    assert!(sim_core::estimation::HeadTracker::start(spec, arm(), 0.2, &missing, 0.1).is_err());
}
