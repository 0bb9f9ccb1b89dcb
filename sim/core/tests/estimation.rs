//! Pins the pose estimator: fusing the IMU with noisy encoder positions tracks a stripmap
//! sweep (trapezoidal speed profile) better than the encoders alone, its reported
//! uncertainty is consistent with its error, and it stays finite.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{UnitQuaternion, Vector3};
use planner::Trapezoid;
use radar_model::standard_normal;
use sim_core::estimation::{EstimatorSpec, PoseEstimator};
use sim_core::named_rng;
use sim_core::sensors::imu::{Imu, ImuSpec};

#[test]
fn imu_fusion_beats_encoders_alone_on_a_sweep() {
    let imu_spec = ImuSpec::adis16448();
    let spec = EstimatorSpec {
        accel_noise_density: imu_spec.accel.noise_density,
        accel_bias_random_walk: imu_spec.accel.bias_random_walk,
        encoder_position_sigma_m: 5e-4,
        attitude_time_constant_s: 0.5,
        gyro_bias_time_constant_s: 50.0,
    };
    // 0.1 m/s sweep along y with 2 s ramps over 1 m (the paper's segment).
    let traj = Trapezoid::new(1.0, 0.1, 0.05);
    let p0 = Vector3::new(0.35, -0.5, 0.4);
    let dir = Vector3::y();
    let truth = |t: f64| p0 + dir * traj.distance_at(t);
    let accel = |t: f64| {
        let h = 1e-4;
        dir * (traj.distance_at(t + h) - 2.0 * traj.distance_at(t) + traj.distance_at(t - h))
            / (h * h)
    };
    let mut rng = named_rng(3, "imu", 0);
    let mut imu = Imu::new(imu_spec.clone(), &mut rng);
    let mut enc_rng = named_rng(3, "encoder", 0);
    let id = UnitQuaternion::identity();
    let mut est = PoseEstimator::new(spec, 0.0, truth(0.0), id, 1e-3, 0.05);
    let (dt_imu, every) = (1.0 / imu_spec.rate_hz, 2); // encoders at 100 Hz
    let (mut se_fused, mut se_enc, mut n, mut z2) = (0.0, 0.0, 0usize, 0.0);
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
                se_fused += e.norm_squared();
                se_enc += noise.norm_squared();
                let sig = est.position_sigma_m();
                z2 += (e.x / sig.x).powi(2) + (e.y / sig.y).powi(2) + (e.z / sig.z).powi(2);
                n += 1;
            }
        }
    }
    let rms_fused = (se_fused / n as f64).sqrt();
    let rms_enc = (se_enc / n as f64).sqrt();
    assert!(
        rms_fused < 0.7 * rms_enc,
        "fused {rms_fused} m vs encoders {rms_enc} m"
    );
    // Consistency: mean squared normalised error per axis near 1 (χ² with 3 dof / 3).
    let nees = z2 / (3.0 * n as f64);
    eprintln!("rms fused {rms_fused:.2e} m, encoders {rms_enc:.2e} m, NEES/axis {nees:.2}");
    assert!((0.2..3.0).contains(&nees), "NEES per axis {nees}");
}
