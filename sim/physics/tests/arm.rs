//! Pins both arm solvers (rapier's multibody and the reduced-coordinate one, through
//! `dynamics::build_arm`) against mechanics: a one-link pendulum swings with period
//! 2π sqrt(L/g) (small amplitude) within 1 %, a holding torque balances gravity, a stepper
//! holds with the torque law's lag or slips, dry friction holds or slips, and a non-finite
//! state stops the simulation with an error.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use nalgebra::{Isometry3, Matrix3, Vector3};
use sim_physics::arm::{ArmJoint, ArmModel, LinkInertia};
use sim_physics::dynamics::{ArmDynamics, ArmSolver, build_arm};

const SOLVERS: [ArmSolver; 2] = [ArmSolver::Rapier, ArmSolver::Reduced];

/// `model` at `q0` under gravity −z of `g` (m/s²), 1 kHz, with `solver`.
fn arm(solver: ArmSolver, model: ArmModel, q0: f64, g: f64) -> Box<dyn ArmDynamics> {
    build_arm(
        solver,
        model,
        &[q0],
        1e-3,
        Vector3::new(0.0, 0.0, -g),
        8000.0,
    )
    .unwrap()
}

fn pendulum(l: f64) -> ArmModel {
    ArmModel {
        X_WB: Isometry3::identity(),
        joints: vec![ArmJoint {
            name: "pivot".into(),
            X_PJ: Isometry3::translation(0.0, 0.0, 1.0),
            axis_J: Vector3::y_axis(),
            armature_kgm2: 0.0,
            damping_nms: 0.0,
            friction_nm: 0.0,
            transmission: None,
            child: LinkInertia {
                name: "bob".into(),
                mass_kg: 1.0,
                com_L: Vector3::new(0.0, 0.0, -l),
                inertia_L: Matrix3::identity() * 1e-9,
            },
        }],
    }
}

/// The mean period (s) of a free swing of joint 0 over `duration_s` (s) of 1 ms steps,
/// from its downward zero crossings (each interpolated linearly within its step).
fn swing_period(sim: &mut dyn ArmDynamics, duration_s: f64) -> f64 {
    let mut crossings = Vec::new();
    let mut prev = sim.q()[0];
    while sim.time_s() < duration_s {
        sim.step(&[0.0]).unwrap();
        let q = sim.q()[0];
        if prev > 0.0 && q <= 0.0 {
            crossings.push(sim.time_s() - 1e-3 * q / (q - prev));
        }
        prev = q;
    }
    assert!(crossings.len() >= 6, "{crossings:?}");
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn pendulum_period_matches_theory() {
    for solver in SOLVERS {
        pendulum_period_with(solver);
    }
}

fn pendulum_period_with(solver: ArmSolver) {
    let (l, g) = (0.5, 9.80665);
    let theta0: f64 = 0.05;
    let mut sim = arm(solver, pendulum(l), theta0, g);
    // Period of a simple pendulum with the finite-amplitude correction (1 + θ0²/16).
    let want = std::f64::consts::TAU * (l / g).sqrt() * (1.0 + theta0 * theta0 / 16.0);
    let period = swing_period(sim.as_mut(), 10.0 * want);
    eprintln!("{solver:?}: period {period} s, theory {want} s");
    assert!(
        (period / want - 1.0).abs() < 0.01,
        "{solver:?}: period {period} s vs {want} s"
    );
    // The bob hangs below the pivot: link frame at the pivot, COM 0.5 m down.
    let x = sim.X_WL(1).unwrap();
    assert!((x.translation.vector - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-9);
}

#[test]
fn holding_torque_balances_gravity() {
    // At θ = 90° the bob is level: holding it needs τ = m g L (sign: about +y).
    let (l, g) = (0.5, 9.80665);
    let q0 = std::f64::consts::FRAC_PI_2;
    for solver in SOLVERS {
        let mut sim = arm(solver, pendulum(l), q0, g);
        // Rot_y(+90°) takes the bob (0, 0, -L) to (-L, 0, 0); gravity's torque about the
        // pivot is r × F = (-L, 0, 0) × (0, 0, -m g) = (0, -m g L, 0): holding needs +m g L.
        for _ in 0..200 {
            sim.step(&[g * l]).unwrap();
        }
        assert!((sim.q()[0] - q0).abs() < 1e-6, "{solver:?}: {}", sim.q()[0]);
    }
}

#[test]
fn non_finite_torque_is_an_error_not_nan() {
    for solver in SOLVERS {
        let mut sim = arm(solver, pendulum(0.5), 0.1, 9.8);
        let r = (0..5).try_for_each(|_| sim.step(&[f64::NAN]));
        assert!(r.is_err(), "{solver:?}");
    }
}

#[test]
fn a_stepper_driven_pendulum_holds_and_slips() {
    for solver in SOLVERS {
        stepper_pendulum_with(solver);
    }
}

fn stepper_pendulum_with(solver: ArmSolver) {
    // The stepper torque law applied through the solver: a 0.5 m, 1 kg pendulum held level
    // needs m g L = 4.9 N·m; a drive of G T_h = 30 × 0.5 = 15 N·m holds it with the lag
    // sin(N_r G Δq) = τ/(G T_h); a 0.1 N·m motor (G T_h = 3 N·m) cannot, and falls.
    use sim_physics::stepper::{Stepper, StepperSpec};
    let spec = |t_h: f64| StepperSpec {
        full_steps_per_rev: 200,
        microsteps: 8,
        gear_ratio: 30.0,
        holding_torque_nm: t_h,
        corner_speed_radps: 60.0,
        detent_torque_nm: 0.0,
        rotor_inertia_kgm2: 8e-6,
        damping_nms: 2e-3,
    };
    let g = 9.80665;
    let q0 = std::f64::consts::FRAC_PI_2;
    for (t_h, holds) in [(0.5, true), (0.1, false)] {
        let s = spec(t_h);
        let mut model = pendulum(0.5);
        model.joints[0].armature_kgm2 = s.armature_kgm2();
        // 1 kHz physics: the drive's spring is implicit, so this is stable although
        // dt·ω_n ≈ 0.3 and the explicit torque law would blow up here.
        let mut sim = arm(solver, model, q0, g);
        let mut drive = Stepper::new(s, q0);
        for _ in 0..4000 {
            let d = drive.drive(sim.q()[0], sim.qdot()[0]);
            sim.step_drives(&[d]).unwrap();
        }
        let lag = sim.q()[0] - drive.commanded_joint_angle_rad();
        if holds {
            // Static lag from the torque law: sin(N_r G Δq) = -m g L / (G T_h).
            let want = (-(g * 0.5) / (30.0 * t_h)).asin() / (50.0 * 30.0);
            assert!(
                (lag - want).abs() < 0.05 * want.abs(),
                "{solver:?}: lag {lag} vs {want}"
            );
        } else {
            assert!(
                lag < -0.5,
                "{solver:?}: an overloaded drive must lose the load: lag {lag}"
            );
        }
    }
}

#[test]
fn a_one_link_urdf_pendulum_swings_with_the_textbook_period() {
    // A URDF pendulum through the same path as the R17 (planner::Robot → twin::arm_model →
    // rapier): a 1 kg bob 0.4 m below a horizontal pivot; small-amplitude period
    // 2π sqrt(L/g) (1 + θ0²/16) within 1 %.
    let urdf = r#"<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="bob">
    <inertial><origin xyz="0 0 -0.4" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <joint name="pivot" type="revolute">
    <parent link="base"/><child link="bob"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" velocity="10" effort="10"/>
  </joint>
</robot>"#;
    let robot = planner::Robot::from_urdf_str(urdf).unwrap();
    let (model, _) = sim_physics::arm_model(&robot, &Isometry3::identity(), &[], 0.0).unwrap();
    let (l, g, theta0): (f64, f64, f64) = (0.4, 9.80665, 0.04);
    let want = std::f64::consts::TAU * (l / g).sqrt() * (1.0 + theta0 * theta0 / 16.0);
    for solver in SOLVERS {
        let mut sim = arm(solver, model.clone(), theta0, g);
        let period = swing_period(sim.as_mut(), 8.0 * want);
        assert!(
            (period / want - 1.0).abs() < 0.01,
            "{solver:?}: period {period} s vs {want} s"
        );
    }
}

#[test]
fn dry_friction_holds_below_its_limit_and_slips_above() {
    // Held at θ0 = 0.3 rad, gravity pulls with m g L sin θ0 = 1.45 N·m (m = 1 kg, L = 0.5 m).
    let (l, g, q0) = (0.5, 9.80665, 0.3f64);
    let pull = g * l * q0.sin();
    let cases = [(1.2 * pull, true), (0.5 * pull, false)];
    for (solver, (friction, holds)) in SOLVERS.iter().flat_map(|s| cases.map(|c| (*s, c))) {
        let mut model = pendulum(l);
        model.joints[0].friction_nm = friction;
        let mut sim = arm(solver, model, q0, g);
        for _ in 0..500 {
            sim.step(&[0.0]).unwrap();
        }
        let moved = (sim.q()[0] - q0).abs();
        if holds {
            assert!(
                moved < 1e-3,
                "{solver:?}: friction {friction} N·m should hold: moved {moved} rad"
            );
        } else {
            assert!(
                moved > 0.05,
                "{solver:?}: friction {friction} N·m should slip: moved {moved} rad"
            );
        }
    }
}
