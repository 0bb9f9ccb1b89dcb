//! Pins the R17 kinematics: forward kinematics at known poses (hand-derived and from a
//! peer URDF library), the head Jacobian against finite differences, and IK round trips
//! on random reachable targets (analytic and damped least squares).
#![allow(non_snake_case, clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use planner::{HeadTarget, IkMethod, IkTolerance, InverseKinematics, KinematicsError, Robot};
use rand_chacha::ChaCha20Rng;
use rand_core::{Rng, SeedableRng};
use std::f64::consts::{FRAC_PI_2, PI};

/// The R17 URDF of this checkout. The runtime `CARGO_MANIFEST_DIR`: a test binary reused
/// from a shared target directory keeps the build path of the checkout that built it.
fn r17_path() -> std::path::PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(
            || env!("CARGO_MANIFEST_DIR").into(),
            std::path::PathBuf::from,
        )
        .join("../robots/r17/r17.urdf")
}

fn r17() -> Robot {
    Robot::from_urdf_file(r17_path()).unwrap()
}

fn pose_of(r: &Robot, q: &[f64], link: &str) -> Isometry3<f64> {
    r.fk(q).unwrap()[r.link_index(link).unwrap()]
}

fn uniform(rng: &mut ChaCha20Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

fn random_q(r: &Robot, rng: &mut ChaCha20Rng) -> Vec<f64> {
    (0..r.dof())
        .map(|i| {
            let l = r.limits(i).unwrap();
            uniform(rng, l.lower, l.upper)
        })
        .collect()
}

#[test]
fn structure() {
    let r = r17();
    let names: Vec<&str> = r.actuated_joints().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        ["waist", "shoulder", "elbow", "hand", "wrist", "head_roll"]
    );
    assert_eq!(r.links[0].name, "base_link");
    assert!(InverseKinematics::new(&r).is_analytic());
    assert_eq!(r.links[r.head.unwrap()].name, "radar_head");
}

/// Hand-derived from the URDF numbers: shoulder 0.355, arm 0.375 + 0.375, flange
/// (0, 0.024, 0.042) beyond the hand axis, H at (−0.135, 0, 0.09) from the flange turned by
/// Ry(π).
#[test]
fn fk_at_hand_derived_poses() {
    let r = r17();
    let z = 0.355 + 0.375 + 0.375 + 0.042 + 0.09;
    let home = pose_of(&r, &[0.0; 6], "radar_head");
    assert!((home.translation.vector - Vector3::new(-0.135, 0.024, z)).norm() < 1e-12);
    let Ry_pi = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), PI);
    assert!(home.rotation.angle_to(&Ry_pi) < 1e-12);
    // Shoulder forward by 90°: the arm horizontal along +x; Ry(π/2) maps (x, y, z) to
    // (z, y, −x) about the shoulder axis.
    let fwd = pose_of(&r, &[0.0, FRAC_PI_2, 0.0, 0.0, 0.0, 0.0], "radar_head");
    let want = Vector3::new(z - 0.355, 0.024, 0.355 + 0.135);
    assert!((fwd.translation.vector - want).norm() < 1e-12, "{fwd}");
    // Waist by 90°: the HOME point turned about z.
    let turned = pose_of(&r, &[FRAC_PI_2, 0.0, 0.0, 0.0, 0.0, 0.0], "radar_head");
    assert!((turned.translation.vector - Vector3::new(-0.024, -0.135, z)).norm() < 1e-12);
    // The scanning posture: tool axis down (pitches summing to π), wrist and head roll at 0:
    // boresight +x, upright (z_H up), H 0.135 m ahead of the flange and 0.09 m below it.
    let q = [0.0, 0.4, 1.6, PI - 2.0, 0.0, 0.0];
    let X_BH = pose_of(&r, &q, "radar_head");
    let X_BF = pose_of(&r, &q, "wrist_link");
    assert!(X_BH.rotation.angle() < 1e-12, "{X_BH}");
    let d = X_BH.translation.vector - X_BF.translation.vector;
    assert!((d - Vector3::new(0.135, 0.0, -0.09)).norm() < 1e-12, "{d}");
    // Rolling the 6th axis does not move H.
    let q6 = [0.0, 0.4, 1.6, PI - 2.0, 0.0, 1.0];
    let rolled = pose_of(&r, &q6, "radar_head");
    assert!((rolled.translation.vector - X_BH.translation.vector).norm() < 1e-12);
}

/// Reference values: yourdfpy 0.0.60 FK (`URDF.load(...).update_cfg(q)`,
/// `get_transform(link, "base_link")`) on robots/r17/r17.urdf, quaternions from scipy
/// with w ≥ 0. Generated once; the peer library is not a test dependency.
#[test]
fn fk_matches_yourdfpy() {
    let r = r17();
    #[allow(clippy::type_complexity)]
    let cases: [([f64; 6], &str, [f64; 3], [f64; 4]); 6] = [
        (
            [0.3, -0.4, 1.1, 0.9, -0.7, 0.5],
            "radar_head",
            [0.187419416415, 0.174133003755, 1.086569024261],
            [
                0.021639197910,
                -0.576504892234,
                0.502159340944,
                0.644212581875,
            ],
        ),
        (
            [0.3, -0.4, 1.1, 0.9, -0.7, 0.5],
            "tx_horn",
            [0.214297213935, 0.154343584442, 1.108613590115],
            [
                0.021639197910,
                -0.576504892234,
                0.502159340944,
                0.644212581875,
            ],
        ),
        (
            [0.3, -0.4, 1.1, 0.9, -0.7, 0.5],
            "forearm",
            [-0.139509581978, -0.043155370874, 0.700397872751],
            [
                -0.051242007975,
                0.339047434700,
                0.140378103905,
                0.928824569866,
            ],
        ),
        (
            [-1.2, 0.8, -0.6, 1.5, 2.4, -1.9],
            "radar_head",
            [0.104636796523, -0.454559372691, 0.868064110563],
            [
                0.355610741313,
                0.278274138331,
                -0.868651939730,
                0.203834031024,
            ],
        ),
        (
            [-1.2, 0.8, -0.6, 1.5, 2.4, -1.9],
            "imu_link",
            [0.133734791602, -0.477025278979, 0.966100276018],
            [
                0.355610741313,
                0.278274138331,
                -0.868651939730,
                0.203834031024,
            ],
        ),
        (
            [-1.2, 0.8, -0.6, 1.5, 2.4, -1.9],
            "wrist_link",
            [0.161934453356, -0.350287080445, 0.978378513935],
            [
                0.731632642671,
                -0.170692481750,
                0.372654515892,
                0.544707595539,
            ],
        ),
    ];
    for (q, link, t, xyzw) in cases {
        let X = pose_of(&r, &q, link);
        let want_q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            xyzw[3], xyzw[0], xyzw[1], xyzw[2],
        ));
        // The reference is printed to 12 decimals.
        assert!(
            (X.translation.vector - Vector3::from(t)).norm() < 2e-12,
            "{link} at {q:?}: {X}"
        );
        assert!(X.rotation.angle_to(&want_q) < 2e-12, "{link} at {q:?}: {X}");
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let r = r17();
    let mut rng = ChaCha20Rng::seed_from_u64(0x4a61_636f);
    for _ in 0..20 {
        let q = random_q(&r, &mut rng);
        let J = r.jacobian(&q).unwrap();
        let h = 1e-6;
        for i in 0..6 {
            let (mut a, mut b) = (q.clone(), q.clone());
            a[i] += h;
            b[i] -= h;
            let (Xa, Xb) = (r.head_pose(&a).unwrap(), r.head_pose(&b).unwrap());
            let v = (Xa.translation.vector - Xb.translation.vector) / (2.0 * h);
            let w = (Xa.rotation * Xb.rotation.inverse()).scaled_axis() / (2.0 * h);
            // Central differences: error O(h²) ≈ 1e-12 times the third derivative (≤ ~1 m).
            assert!((J.fixed_view::<3, 1>(0, i) - v).norm() < 1e-8, "joint {i}");
            assert!((J.fixed_view::<3, 1>(3, i) - w).norm() < 1e-8, "joint {i}");
        }
    }
}

#[test]
fn ik_round_trip_on_random_reachable_targets() {
    let r = r17();
    let tol = IkTolerance::default();
    let mut rng = ChaCha20Rng::seed_from_u64(0x696b_5f72);
    for n in 0..300 {
        // A pose the arm reaches inside its limits: FK of random joint values.
        let q_true = random_q(&r, &mut rng);
        let X = r.head_pose(&q_true).unwrap();
        let target = HeadTarget {
            p_BH: X.translation.vector,
            R_BH: X.rotation,
        };
        let seed = random_q(&r, &mut rng);
        let s = InverseKinematics::new(&r).solve(&target, &seed).unwrap();
        assert_eq!(s.method, IkMethod::Analytic, "case {n}");
        let q = InverseKinematics::new(&r)
            .solve_checked(&target, &seed, &tol)
            .unwrap();
        r.check_limits(&q).unwrap();
        let Y = r.head_pose(&q).unwrap();
        assert!(
            (Y.translation.vector - X.translation.vector).norm() < 1e-9,
            "case {n}"
        );
        assert!(Y.rotation.angle_to(&X.rotation) < 1e-9, "case {n}");
        // Seeded with the true solution, IK returns it (nearest branch).
        let back = InverseKinematics::new(&r).solve(&target, &q_true).unwrap();
        for (a, b) in back.q.iter().zip(&q_true) {
            assert!((a - b).abs() < 1e-7, "case {n}: {:?} vs {q_true:?}", back.q);
        }
    }
}

#[test]
fn damped_least_squares_converges_near_a_solution() {
    let r = r17();
    let mut rng = ChaCha20Rng::seed_from_u64(0x646c_735f);
    for n in 0..50 {
        let q_true = random_q(&r, &mut rng);
        let X = r.head_pose(&q_true).unwrap();
        let seed: Vec<f64> = q_true
            .iter()
            .map(|v| v + uniform(&mut rng, -0.2, 0.2))
            .collect();
        let s = InverseKinematics::new(&r).solve_dls(&X, &seed).unwrap();
        assert_eq!(s.method, IkMethod::DampedLeastSquares);
        assert!(
            s.position_error_m < 1e-9 && s.rotation_error_rad < 1e-9,
            "case {n}: {s:?}"
        );
        r.check_limits(&s.q).unwrap();
    }
}

#[test]
fn boresight_and_roll_targets() {
    let r = r17();
    let tol = IkTolerance::default();
    let mut rng = ChaCha20Rng::seed_from_u64(0x626f_7265);
    let posture = [0.0, 0.6, 1.5, PI - 2.1, 0.0, 0.0];
    for n in 0..200 {
        // Reachable by construction: a head pose near the scanning posture, described as
        // (position, boresight, roll about it).
        let q_true: Vec<f64> = posture
            .iter()
            .map(|v| v + uniform(&mut rng, -0.4, 0.4))
            .collect();
        let X = r.head_pose(&q_true).unwrap();
        let p = X.translation.vector;
        let d = X.rotation * Vector3::x();
        // Roll: the angle from the upright z₀ = d × (ẑ × d)/|ẑ × d| to z_H about d.
        let y0 = Vector3::z().cross(&d).normalize();
        let z0 = d.cross(&y0);
        let z_H = X.rotation * Vector3::z();
        let roll = z_H.dot(&-y0).atan2(z_H.dot(&z0));
        let t = HeadTarget::from_boresight(p, d * 3.0, roll).unwrap();
        assert!(t.R_BH.angle_to(&X.rotation) < 1e-12, "case {n}");
        let q = InverseKinematics::new(&r)
            .solve_checked(&t, &posture, &tol)
            .unwrap();
        let Y = r.head_pose(&q).unwrap();
        assert!((Y.translation.vector - p).norm() < 1e-9, "case {n}");
        assert!(Y.rotation.angle_to(&X.rotation) < 1e-9, "case {n}");
    }
}

#[test]
fn checked_variants_refuse() {
    let r = r17();
    let tol = IkTolerance::default();
    // Beyond the reach: 2 m in front of the base.
    let far = HeadTarget::from_boresight(Vector3::new(2.0, 0.0, 0.4), Vector3::x(), 0.0).unwrap();
    assert!(matches!(
        InverseKinematics::new(&r).solve_checked(&far, &[0.0; 6], &tol),
        Err(KinematicsError::Unreachable { position_error_m, .. }) if position_error_m > 0.5
    ));
    // H 0.135 m ahead of a flange point 5 cm from the waist axis at shoulder height, looking
    // along +x: for either tool direction the hand axis is 0.132 m above or below the
    // shoulder, so every branch folds the elbow by acos((0.141² − 2 · 0.375²)/(2 · 0.375²))
    // ≈ 158° > 120°.
    let t =
        HeadTarget::from_boresight(Vector3::new(0.185, 0.024, 0.355), Vector3::x(), 0.0).unwrap();
    let s = InverseKinematics::new(&r).solve(&t, &[0.0; 6]).unwrap();
    assert!(s.position_error_m < 1e-9, "{s:?}");
    match InverseKinematics::new(&r).solve_checked(&t, &[0.0; 6], &tol) {
        Err(KinematicsError::OutOfLimit {
            joint,
            value,
            upper,
            ..
        }) => {
            assert_eq!(joint, "elbow");
            assert!(
                value.abs() > upper && (value.abs() - 2.76).abs() < 0.01,
                "{value}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        r.fk_checked(&[0.0, 0.0, 2.5, 0.0, 0.0, 0.0]),
        Err(KinematicsError::OutOfLimit { ref joint, .. }) if joint == "elbow"
    ));
    assert!(matches!(
        r.fk(&[0.0; 5]),
        Err(KinematicsError::WrongJointCount {
            expected: 6,
            got: 5
        })
    ));
    assert!(matches!(
        r.fk(&[f64::NAN; 6]),
        Err(KinematicsError::NonFinite { .. })
    ));
    // A world target maps through the base pose.
    let X_WB = Isometry3::from_parts(
        Translation3::new(-0.27, 0.0, 0.19),
        UnitQuaternion::identity(),
    );
    let tw = HeadTarget::from_world(
        &X_WB,
        &Vector3::new(0.345, 0.0, 0.4),
        &UnitQuaternion::identity(),
    );
    assert!((tw.p_BH - Vector3::new(0.615, 0.0, 0.21)).norm() < 1e-12);
}
