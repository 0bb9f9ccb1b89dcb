//! Pins the acquisition modes' contract: spotlight and sliding fly the same meander as a
//! stripmap plan over the same aperture (only the pointing differs); every pulse's
//! boresight passes through the target centre (spotlight) or the pivot (sliding) with the
//! baseline rolled as the polarisation says; the resolution reported is
//! λ_c / (4 sin(Δθ/2)) of the angle the target is seen over; sliding stretches the default
//! aperture by ρ / (ρ − R); a pivot not beyond the target is refused by its name; the arc
//! modes fly level arcs R about the target's axis, looking at it, within the angular
//! Nyquist rule, and refuse vertical lines, trapezoids and a target wider than their circle.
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
    // A spotlight images the beam's footprint about the centre, 2R tan(Θ/2).
    let footprint = 2.0 * 0.5 * 10f64.to_radians().tan();
    assert!((spot.imaged_area_m[0] - footprint).abs() < 1e-12);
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
        // The stretch is exactly what sweeps the whole beam over the whole target.
        assert!(
            (p.imaged_area_m[0] - 0.20).abs() < 1e-12,
            "{:?}",
            p.imaged_area_m
        );
        assert!(
            (p.imaged_area_m[1] - 0.10).abs() < 1e-12,
            "{:?}",
            p.imaged_area_m
        );
        // A point of the target is seen over the stretched beam, Θ ρ / (ρ − R).
        let want = (20f64.to_radians() * stretch).min(2.0 * (0.5 * p.aperture_m[0] / 0.5).atan());
        assert!((p.angular_aperture_rad[0] - want).abs() < 1e-12);
    }
}

#[test]
fn a_pivot_short_of_the_target_is_refused_by_name() {
    for rho in [0.5, 0.2, f64::NAN, f64::INFINITY, 600.0] {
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

/// The arc modes: arcs of radius R about the vertical axis through the target centre.
fn arc_request(steering: Steering, height_m: f64) -> StripmapRequest {
    StripmapRequest {
        aperture_m: Some([0.5, height_m]),
        ..pair_request(steering, Profile::TimeOptimal, 0.0)
    }
}

// Every pulse on an arc is R from the axis, level, looking at it; consecutive pulses on
// one arc are at most Δφ = λ_min (R − ρ)/(4 R ρ) apart (rules::arc_nyquist_spacing_m:
// the two-way path of a point ρ from the axis changes by at most 2Rρ/(R − ρ) per radian);
// the arcs are a vertical Nyquist pitch apart; one arc flies at the centre's height.
#[test]
fn arcs_circle_the_axis_looking_at_it_within_the_angular_nyquist_rule() {
    let c = Vec3::new(0.845, 0.0, 0.40);
    let lmin = C / 10e9;
    let dphi = lmin * (0.5 - 0.10) / (4.0 * 0.5 * 0.10);
    for (m, height) in [(Steering::Arc, 0.05), (Steering::Cylinder, 0.2)] {
        let p = plan_stripmap(&arc_request(m, height)).unwrap();
        assert_eq!(p.mode, m.name());
        let heights: Vec<f64> = p.segments.iter().map(|s| s.start_m[2]).collect();
        match m {
            Steering::Arc => assert_eq!(heights, [0.40]),
            _ => {
                assert!(heights.len() >= 2);
                let pitch = (heights[1] - heights[0]).abs();
                assert!(
                    pitch <= p.sample_spacing_m[1] * (1.0 + 1e-12),
                    "pitch {pitch}"
                );
            }
        }
        let mut on_arc = Vec::new();
        for q in &p.pulse_list {
            let r = q.p_WH - c;
            let rho = r.x.hypot(r.y);
            if heights.iter().any(|h| (q.p_WH.z - h).abs() < 1e-9) && (rho - 0.5).abs() < 1e-9 {
                on_arc.push(q);
            }
            let d = p.R_WH_at(&q.p_WH) * Vec3::x();
            let want = Vec3::new(-r.x, -r.y, 0.0).normalize();
            assert!((d - want).norm() < 1e-12, "{m:?}: boresight {d}");
        }
        assert!(on_arc.len() > p.pulse_list.len() / 2, "{m:?}");
        for w in on_arc.windows(2) {
            if (w[0].p_WH.z - w[1].p_WH.z).abs() < 1e-9 {
                let angle = ((w[1].p_WH - c).y.atan2(-(w[1].p_WH - c).x)
                    - (w[0].p_WH - c).y.atan2(-(w[0].p_WH - c).x))
                .abs();
                assert!(angle <= dphi * (1.0 + 1e-9), "{m:?}: {angle} > {dphi}");
            }
        }
        // Across: the spotlight rule of the arcs' span, here 0.5 m / 0.5 m = 1 rad.
        assert!((p.angular_aperture_rad[0] - 1.0).abs() < 1e-12);
        let want = C / 8e9 / (4.0 * 0.5f64.sin());
        assert!((p.cross_range_resolution_m[0] - want).abs() < 1e-12 * want);
    }
}

#[test]
fn arc_modes_refuse_what_they_cannot_fly_by_name() {
    let e = |req: StripmapRequest| match plan_stripmap(&req).unwrap_err() {
        PlanError::OutOfRange { name, .. } => name,
        e => panic!("{e}"),
    };
    let base = arc_request(Steering::Cylinder, 0.2);
    let vertical = StripmapRequest {
        lines: Some(planner::LineAxis::Vertical),
        ..base
    };
    assert_eq!(e(vertical), "lines");
    let trapezoid = StripmapRequest {
        profile: Profile::Trapezoid,
        ..base
    };
    assert_eq!(e(trapezoid), "profile");
    let wide = StripmapRequest {
        target_size_m: [1.2, 0.1],
        ..base
    };
    assert_eq!(e(wide), "target_size_m[0]");
}
