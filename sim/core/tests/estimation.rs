//! Pins the pose estimator: fusing the IMU with noisy encoder positions tracks a stripmap
//! sweep (trapezoidal speed profile) better than the encoders alone, its reported
//! uncertainty is consistent with its error over 50 independent runs (the NEES inside its
//! 95 % χ² interval), and it stays finite.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{UnitQuaternion, Vector3};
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
        accel_bias_random_walk: imu_spec.accel.bias_random_walk,
        encoder_position_sigma_m: 5e-4,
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
    let mut est = PoseEstimator::new(spec, 0.0, truth(0.0), id, 1e-3, 0.05);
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
            let noise = Vector3::from_fn(|_, _| {
                spec.encoder_position_sigma_m * standard_normal(&mut enc_rng)
            });
            let meas = truth(t) + noise;
            est.update_encoders(&meas, &id, every as f64 * dt_imu);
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
