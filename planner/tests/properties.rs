//! Pins the planner's contract as properties over generated requests (proptest, a fixed
//! seed: the same cases every run): for any target size, standoff, band, beam and mode,
//! without an arm (head acceleration v / t_a), a plan is made or refused by a named input;
//! a made plan never beats its coverage bound, keeps consecutive pulses on its lines within
//! the Nyquist spacing it reports (in metres on the aperture, in angle on arcs), and points
//! every boresight as its mode says, the baseline level.
#![allow(non_snake_case, clippy::unwrap_used, clippy::expect_used)]

use planner::{PlanError, Profile, SarSpec, Steering, StripmapRequest, Vec3, plan_stripmap};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const C: f64 = 299_792_458.0;

fn steering(k: usize, rho_over_r: f64, r: f64) -> Steering {
    match k {
        0 => Steering::Stripmap,
        1 => Steering::Spotlight,
        2 => Steering::Sliding {
            pivot_range_m: rho_over_r * r,
        },
        3 => Steering::Arc,
        _ => Steering::Cylinder,
    }
}

#[allow(clippy::too_many_arguments)]
fn request(
    fc: f64,
    bw_frac: f64,
    theta_deg: f64,
    r: f64,
    d: [f64; 2],
    mode: usize,
    rho_over_r: f64,
    roll: f64,
) -> StripmapRequest {
    StripmapRequest {
        sar: SarSpec {
            center_frequency_hz: fc,
            bandwidth_hz: bw_frac * fc,
            prf_hz: 12.0,
            beamwidth_rad: [theta_deg.to_radians(), (theta_deg + 5.0).to_radians()],
        },
        target_center_W: Vec3::new(0.9, 0.05, 0.45),
        target_size_m: d,
        standoff_m: r,
        speed_mps: None,
        accel_time_s: 0.5,
        aperture_m: None,
        permittivity: 1.0,
        head_roll_rad: roll,
        profile: Profile::TimeOptimal,
        lines: None,
        steering: steering(mode, rho_over_r, r),
        spacing_floor_db: None,
    }
}

proptest! {
    #![proptest_config(Config {
        cases: 64,
        rng_seed: RngSeed::Fixed(13),
        failure_persistence: None,
        ..Config::default()
    })]

    #[test]
    fn every_mode_keeps_its_sampling_and_pointing(
        fc in 3e9..8e9f64,
        bw_frac in 0.2..0.6f64,
        theta_deg in 15.0..35.0f64,
        r in 0.3..0.8f64,
        d0 in 0.05..0.4f64,
        d1 in 0.02..0.2f64,
        mode in 0usize..5,
        rho_over_r in 1.5..4.0f64,
        roll in prop::sample::select(vec![0.0, std::f64::consts::FRAC_PI_2]),
    ) {
        let req = request(fc, bw_frac, theta_deg, r, [d0, d1], mode, rho_over_r, roll);
        let p = match plan_stripmap(&req) {
            Ok(p) => p,
            Err(PlanError::OutOfRange { name, .. }) if !name.is_empty() => return Ok(()),
            Err(PlanError::TooLarge { .. }) => return Ok(()),
            Err(e) => panic!("{req:?}: {e}"),
        };
        prop_assert!(p.observation_time_s >= p.coverage_lower_bound_s * (1.0 - 1e-12));
        prop_assert!(p.speed_mps <= p.v_max_mps * (1.0 + 1e-12));
        let c = req.target_center_W;
        let circular = req.steering.is_circular();
        let heights: Vec<f64> = p.segments.iter().map(|s| s.start_m[2]).collect();
        for w in p.pulse_list.windows(2) {
            let on_line = |q: &planner::PlannedPulse| {
                if circular {
                    let d = q.p_WH - c;
                    heights.iter().any(|h| (q.p_WH.z - h).abs() < 1e-9)
                        && (d.x.hypot(d.y) - r).abs() < 1e-9
                } else {
                    let half = [0.5 * p.aperture_m[0], 0.5 * p.aperture_m[1]];
                    (q.p_WH.y - c.y).abs() <= half[0] + 1e-9
                        && (q.p_WH.z - c.z).abs() <= half[1] + 1e-9
                }
            };
            if w[0].segment == w[1].segment && on_line(&w[0]) && on_line(&w[1]) {
                let step = (w[1].p_WH - w[0].p_WH).norm();
                let along = if p.lines == "horizontal" { 0 } else { 1 };
                // On an arc the chord is shorter than the arc: the spacing is R Δφ.
                prop_assert!(
                    step <= p.sample_spacing_m[along] * (1.0 + 1e-9),
                    "{} pulses {step} m apart, Nyquist {}", p.mode, p.sample_spacing_m[along]
                );
            }
        }
        for q in p.pulse_list.iter().step_by(7) {
            let R = p.R_WH_at(&q.p_WH);
            let d = R * Vec3::x();
            let aim = match req.steering {
                Steering::Stripmap => None,
                Steering::Spotlight => Some(c),
                Steering::Sliding { pivot_range_m } => Some(c + Vec3::x() * (pivot_range_m - r)),
                Steering::Arc | Steering::Cylinder => Some(Vec3::new(c.x, c.y, q.p_WH.z)),
            };
            let want = aim.map_or(Vec3::x(), |a| (a - q.p_WH).normalize());
            prop_assert!((d - want).norm() < 1e-12, "{}: boresight {d} vs {want}", p.mode);
            // The baseline y_H is level for roll 0, in the vertical plane of d for π/2.
            let y = R * Vec3::y();
            let level = Vec3::z().cross(&d).normalize();
            prop_assert!((y.dot(&level) - roll.cos()).abs() < 1e-12);
        }
        let lc = C / fc;
        if !matches!(req.steering, Steering::Stripmap) {
            let want = lc / (4.0 * (0.5 * p.angular_aperture_rad[0]).sin());
            prop_assert!((p.cross_range_resolution_m[0] / want - 1.0).abs() < 1e-12);
        }
    }
}
