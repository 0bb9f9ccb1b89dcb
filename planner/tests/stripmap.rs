//! Pins the stripmap planner's contract over many requests: the planned sampling never
//! breaks the Nyquist rules it reports, the meander covers the aperture with slices no
//! wider than Δy, pulses fire on the PRF clock in time order, and the continuous
//! trajectory is continuous and follows the trapezoid limits; the time-optimal meander
//! (head acceleration limit v / t_a per axis) keeps the same sampling rules on its lines,
//! stays continuous inside its speed and acceleration limits, never beats the coverage
//! bound and is faster than the trapezoids.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use planner::{Profile, SarSpec, Steering, StripmapRequest, Vec3, plan_stripmap};

fn requests() -> Vec<StripmapRequest> {
    let mut out = Vec::new();
    for (fc, bw) in [(3e9, 2e9), (8e9, 4e9), (6e9, 4e9)] {
        for theta_deg in [15.0, 20.0, 30.0] {
            for (r, d) in [(0.5, [0.4, 0.3]), (0.8, [0.2, 0.2]), (0.3, [0.5, 0.1])] {
                for speed in [None, Some(0.05)] {
                    out.push(StripmapRequest {
                        sar: SarSpec {
                            center_frequency_hz: fc,
                            bandwidth_hz: bw,
                            prf_hz: 12.0,
                            beamwidth_rad: [
                                f64::to_radians(theta_deg),
                                f64::to_radians(theta_deg + 5.0),
                            ],
                        },
                        target_center_W: Vec3::new(1.0, 0.1, 0.5),
                        target_size_m: d,
                        standoff_m: r,
                        speed_mps: speed,
                        accel_time_s: 1.0,
                        aperture_m: None,
                        permittivity: 1.0,
                        head_roll_rad: 0.0,
                        profile: Profile::Trapezoid,
                        lines: None,
                        steering: Steering::Stripmap,
                        spacing_floor_db: None,
                    });
                }
            }
        }
    }
    out
}

#[test]
fn every_plan_keeps_its_own_rules() {
    for req in requests() {
        let Ok(p) = plan_stripmap(&req) else {
            // A fixed 0.05 m/s may exceed v_max at long wavelengths: that must be the reason.
            assert!(req.speed_mps.is_some());
            continue;
        };
        let tag = format!("{req:?}");
        // Sampling: along-track spacing at cruise ≤ Δx, slice pitch ≤ Δy, v ≤ v_max.
        assert!(p.speed_mps <= p.v_max_mps, "{tag}");
        assert!(
            p.pulse_spacing_m[0] <= p.sample_spacing_m[0] * (1.0 + 1e-12),
            "{tag}"
        );
        assert!(
            p.pulse_spacing_m[1] <= p.sample_spacing_m[1] * (1.0 + 1e-12),
            "{tag}"
        );
        // Default aperture: target + 2 R tan(Θ/2) per axis.
        for k in 0..2 {
            let want = req.target_size_m[k]
                + 2.0 * req.standoff_m * (0.5 * req.sar.beamwidth_rad[k]).tan();
            assert!((p.aperture_m[k] - want).abs() < 1e-12, "{tag}");
        }
        // Slices cover the vertical aperture, bottom to top, in the plane x = x_t - R.
        let z0 = p.segments.first().unwrap().start_m[2];
        let z1 = p.segments.last().unwrap().start_m[2];
        assert!((z1 - z0 - p.aperture_m[1]).abs() < 1e-9, "{tag}");
        for s in &p.segments {
            assert!((s.start_m[0] - (1.0 - req.standoff_m)).abs() < 1e-12);
            // Each segment spans the aperture plus the two ramps.
            let len = (Vec3::from(s.end_m) - Vec3::from(s.start_m)).norm();
            assert!((len - (p.aperture_m[0] + p.speed_mps * p.accel_time_s)).abs() < 1e-9);
        }
        // Pulses: on the PRF clock, increasing, on their segments.
        let tick = 1.0 / p.prf_hz;
        for w in p.pulse_list.windows(2) {
            assert!(w[1].t_s > w[0].t_s);
            let k = w[1].t_s / tick;
            assert!(
                (k - k.round()).abs() < 1e-6,
                "{tag}: pulse off the PRF clock"
            );
        }
        assert_eq!(p.pulses, p.pulse_list.len());
        // The continuous trajectory: no jumps, speed ≤ cruise, acceleration ≤ v/t_a.
        let dt = 0.01;
        let mut prev = p.head_position_at(0.0);
        let mut prev_v = 0.0;
        let mut t = dt;
        while t < p.observation_time_s {
            let x = p.head_position_at(t);
            let v = (x - prev).norm() / dt;
            assert!(
                v <= p.speed_mps * (1.0 + 1e-6) + 1e-9,
                "{tag}: speed {v} at {t}"
            );
            assert!(
                // Mean speeds over successive intervals of a trapezoid differ by at most a·dt.
                (v - prev_v).abs() / dt <= p.accel_mps2 * (1.0 + 1e-6),
                "{tag}: accel at {t}"
            );
            prev = x;
            prev_v = v;
            t += dt;
        }
        // The lower bound is a bound.
        assert!(p.observation_time_lower_bound_s <= p.observation_time_s);
    }
}

#[test]
fn dielectric_media_tighten_the_sampling() {
    let mut req = requests()[0];
    let air = plan_stripmap(&req).unwrap();
    req.permittivity = 4.0;
    let wall = plan_stripmap(&req).unwrap();
    assert!((air.sample_spacing_m[0] / wall.sample_spacing_m[0] - 2.0).abs() < 1e-12);
    assert!(wall.slices > air.slices);
    assert!(wall.v_max_mps < air.v_max_mps);
}

#[test]
fn every_time_optimal_plan_keeps_its_limits_and_beats_the_trapezoids() {
    for req in requests() {
        let req = StripmapRequest {
            profile: Profile::TimeOptimal,
            ..req
        };
        let Ok(p) = plan_stripmap(&req) else {
            assert!(req.speed_mps.is_some());
            continue;
        };
        let tag = format!("{req:?}");
        let (along, across) = if p.lines == "horizontal" {
            (0, 1)
        } else {
            (1, 0)
        };
        assert!(p.speed_mps <= p.v_max_mps, "{tag}");
        assert!(p.pulse_spacing_m[along] <= p.sample_spacing_m[along] * (1.0 + 1e-12));
        assert!(p.pulse_spacing_m[across] <= p.sample_spacing_m[across] * (1.0 + 1e-12));
        assert!(p.observation_time_s >= p.coverage_lower_bound_s, "{tag}");
        let trapezoids = plan_stripmap(&StripmapRequest {
            profile: Profile::Trapezoid,
            ..req
        })
        .unwrap();
        assert!(
            p.observation_time_s < trapezoids.observation_time_s,
            "{tag}"
        );
        // Continuous, speed ≤ cruise and acceleration ≤ v / t_a on each axis (the law's
        // collocation allows a small excess between its grid points: 2 %).
        let a_max = trapezoids.speed_mps / req.accel_time_s;
        let dt = 0.005;
        let (mut prev, mut prev_v) = (p.head_position_at(0.0), Vec3::zeros());
        let mut t = dt;
        while t < p.observation_time_s {
            let x = p.head_position_at(t);
            let v = (x - prev) / dt;
            assert!(
                v.norm() <= p.speed_mps * (1.0 + 1e-6) + 1e-9,
                "{tag}: speed at {t}"
            );
            let a = (v - prev_v) / dt;
            let at = match &p.motion {
                planner::Motion::Timed(tp) => tp.path.locate(tp.law.s_at(t)),
                _ => None,
            };
            assert!(
                a.amax() <= 1.02 * a_max + 1e-9,
                "{tag}: acceleration {a:?} > {a_max} at {t} (piece, s: {at:?})",
            );
            (prev, prev_v) = (x, v);
            t += dt;
        }
    }
}
