//! Pins the acquisition modes' contract: spotlight and sliding fly the same meander as a
//! stripmap plan over the same aperture (only the pointing differs); every pulse's
//! boresight passes through the target centre (spotlight) or the pivot (sliding) with the
//! baseline rolled as the polarisation says; the resolution reported is
//! λ_c / (4 sin(Δθ/2)) of the angle the target is seen over; sliding stretches the default
//! aperture by ρ / (ρ − R); a pivot not beyond the target is refused by its name.
#![allow(non_snake_case, clippy::unwrap_used, clippy::expect_used)]

use planner::{Plan, PlanError, Profile, Steering, StripmapRequest, Vec3, plan_stripmap};
use std::f64::consts::FRAC_PI_2;

mod common;

const C: f64 = 299_792_458.0;

/// scenes/spotlight_pair.toml without its arm: the suitcase's radar and standoff, a
/// 0.20 x 0.10 m target seen over a 0.5 x 0.05 m aperture.
fn pair_request(steering: Steering, profile: Profile, roll: f64) -> StripmapRequest {
    StripmapRequest {
        target_size_m: [0.20, 0.10],
        aperture_m: Some([0.5, 0.05]),
        profile,
        steering,
        ..common::suitcase_request(roll)
    }
}

fn modes() -> [Steering; 2] {
    [
        Steering::Spotlight,
        Steering::Sliding { pivot_range_m: 1.1 },
    ]
}

/// The aim point of a plan: the target centre, or the pivot ρ beyond the aperture plane.
fn aim(p: &Plan, steering: Steering) -> Vec3 {
    let c = Vec3::from(p.target_center_m);
    match steering {
        Steering::Sliding { pivot_range_m } => c + Vec3::x() * (pivot_range_m - p.standoff_m),
        _ => c,
    }
}

#[test]
fn steering_changes_the_pointing_and_nothing_else() {
    for profile in [Profile::Trapezoid, Profile::TimeOptimal] {
        let strip = plan_stripmap(&pair_request(Steering::Stripmap, profile, 0.0)).unwrap();
        for m in modes() {
            let p = plan_stripmap(&pair_request(m, profile, 0.0)).unwrap();
            assert_eq!(p.mode, m.name());
            assert_eq!(p.pulse_list, strip.pulse_list, "{m:?} {profile:?}");
            assert_eq!(p.sample_spacing_m, strip.sample_spacing_m);
            assert_eq!(p.observation_time_s, strip.observation_time_s);
        }
    }
}

#[test]
fn every_boresight_passes_through_the_aim_with_the_roll_kept() {
    for m in modes() {
        for roll in [0.0, FRAC_PI_2, 0.3] {
            let p = plan_stripmap(&pair_request(m, Profile::TimeOptimal, roll)).unwrap();
            let a = aim(&p, m);
            for q in &p.pulse_list {
                let R = p.R_WH_at(&q.p_WH);
                let d = R * Vec3::x();
                let want = (a - q.p_WH).normalize();
                assert!((d - want).norm() < 1e-12, "{m:?}: {d} vs {want}");
                // The baseline y_H is rolled by `roll` from the horizontal ẑ × d.
                let y0 = Vec3::z().cross(&d).normalize();
                let y = R * Vec3::y();
                assert!(y.dot(&d).abs() < 1e-12);
                assert!((y.dot(&y0) - roll.cos()).abs() < 1e-12, "{m:?} roll {roll}");
                assert!((y.dot(&d.cross(&y0)) - roll.sin()).abs() < 1e-12);
            }
        }
    }
}

// Carrara, Goodman & Majewski (1995) eq. 2.37 and facts.md: a 0.5 m line at R = 0.5 m
// gives λ_c / (4 sin(atan(0.5))) = 2.096 cm at 8 GHz; sliding sees a point over
// Θ ρ / (ρ − R) (Mittermayer et al. 2003), capped by the aperture's own angle.
#[test]
fn resolution_is_that_of_the_angle_the_target_is_seen_over() {
    let lc = C / 8e9;
    let th = 20f64.to_radians();
    let spot = plan_stripmap(&pair_request(
        Steering::Spotlight,
        Profile::TimeOptimal,
        0.0,
    ))
    .unwrap();
    assert!((spot.cross_range_resolution_m[0] - 0.020_96).abs() < 5e-5);
    let rho = 1.1;
    let slide = plan_stripmap(&pair_request(
        Steering::Sliding { pivot_range_m: rho },
        Profile::TimeOptimal,
        0.0,
    ))
    .unwrap();
    for k in 0..2 {
        let L = spot.aperture_m[k];
        let line = 2.0 * (0.5 * L / 0.5).atan();
        assert!((spot.angular_aperture_rad[k] - line).abs() < 1e-12);
        let want = lc / (4.0 * (0.5 * line).sin());
        assert!((spot.cross_range_resolution_m[k] - want).abs() < 1e-12 * want);
        let dth = (th * rho / (rho - 0.5)).min(line);
        assert!((slide.angular_aperture_rad[k] - dth).abs() < 1e-12);
        let want = lc / (4.0 * (0.5 * dth).sin());
        assert!((slide.cross_range_resolution_m[k] - want).abs() < 1e-12 * want);
    }
    assert_eq!(slide.pivot_range_m, Some(rho));
    assert_eq!(spot.pivot_range_m, None);
}

#[test]
fn sliding_stretches_the_default_aperture() {
    for rho in [0.75, 1.0, 2.0] {
        let req = StripmapRequest {
            aperture_m: None,
            ..pair_request(
                Steering::Sliding { pivot_range_m: rho },
                Profile::TimeOptimal,
                0.0,
            )
        };
        let p = plan_stripmap(&req).unwrap();
        let ext = 0.5 * 10f64.to_radians().tan();
        let stretch = rho / (rho - 0.5);
        assert!((p.aperture_m[0] - (0.20 + 2.0 * ext) * stretch).abs() < 1e-12);
        assert!((p.aperture_m[1] - (0.10 + 2.0 * ext) * stretch).abs() < 1e-12);
        // A point of the target is seen over the stretched beam, Θ ρ / (ρ − R).
        let want = (20f64.to_radians() * stretch).min(2.0 * (0.5 * p.aperture_m[0] / 0.5).atan());
        assert!((p.angular_aperture_rad[0] - want).abs() < 1e-12);
    }
}

#[test]
fn a_pivot_short_of_the_target_is_refused_by_name() {
    for rho in [0.5, 0.2, f64::NAN, f64::INFINITY] {
        let e = plan_stripmap(&pair_request(
            Steering::Sliding { pivot_range_m: rho },
            Profile::TimeOptimal,
            0.0,
        ))
        .unwrap_err();
        assert!(
            matches!(
                e,
                PlanError::OutOfRange {
                    name: "pivot_range_m",
                    ..
                }
            ),
            "{rho}: {e}"
        );
    }
}
