//! Pins the time-optimal planner (issue 13): on the suitcase the plan
//! observes within 15 % of the coverage lower bound (Nyquist lines × line length / v_max),
//! its schedule is within 5 % of TOPP-RA's (the `toppra` package, Pham & Pham 2018) on the
//! same joint path under the same limits there, on a small scene, on a spotlight line (the
//! head turning: IK with the turning boresight) and on generated scenes
//! (target size, standoff, band), and with torque-limited drives against TOPP-RA with
//! Pinocchio's inverse dynamics; it keeps every pulse spacing at or below Nyquist
//! on the aperture, `profile = "trapezoid"` keeps the paper's plan, and `twin plan --compare`
//! lists every mode and profile checked on the arm.
//!
//! The TOPP-RA comparisons need the `toppra` (and `pin`) Python packages, which
//! `common::peers` provisions; without them the tests fail, unless `TWIN_SKIP_PEERS` names
//! them (or is 1).
#![allow(clippy::unwrap_used, clippy::expect_used, non_snake_case)]

mod common;

use common::{repo, small_robot_scene};
use planner::{HeadTarget, InverseKinematics, Motion, time_optimal::LIMIT_MARGIN};

fn suitcase() -> sim_core::Scene {
    let path = repo().join("scenes/suitcase.toml");
    sim_core::Scene::parse(&path, &std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn small() -> sim_core::Scene {
    sim_core::Scene::parse(&repo().join("small_robot.toml"), &small_robot_scene()).unwrap()
}

/// scenes/spotlight_pair.toml: a spotlight line, the head turning as it goes.
fn spotlight_pair() -> sim_core::Scene {
    let path = repo().join("scenes/spotlight_pair.toml");
    sim_core::Scene::parse(&path, &std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// TOPP-RA over a joint path: a cubic spline through q(s) on the grid, the joints' speed
/// and acceleration limits, and one extra coordinate equal to s whose speed limit is the
/// cruise speed (the Nyquist cap on ṡ). Prints the duration (s).
const PY_TOPPRA: &str = r#"
import sys, json
import numpy as np
import toppra as ta
import toppra.constraint as constraint
import toppra.algorithm as algo
ta.setup_logging("WARNING")
d = json.load(sys.stdin)
ss = np.array(d["s"]); qs = np.array(d["q"])
qs = np.hstack([qs, ss[:, None]])
v = np.array(d["v"] + [d["v_cap"]]); a = np.array(d["a"] + [1e6])
path = ta.SplineInterpolator(ss, qs)
col = constraint.DiscretizationType.Collocation
pc_v = constraint.JointVelocityConstraint(np.stack([-v, v], axis=1))
pc_a = constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1), discretization_scheme=col)
inst = algo.TOPPRA([pc_v, pc_a], path, gridpoints=ss, parametrizer="ParametrizeConstAccel")
traj = inst.compute_trajectory(0, 0)
print(json.dumps({"duration": float(traj.duration)}))
"#;

/// The plan's joint path on its own grid (arc length s, m; q, rad), by IK seeded by
/// continuity as the planner does.
fn joint_path(plan: &planner::Plan, rp: &sim_core::RobotPlan) -> (Vec<f64>, Vec<Vec<f64>>) {
    let Motion::Timed(timed) = &plan.motion else {
        panic!("not a time-optimal plan: {}", plan.profile)
    };
    let ik = InverseKinematics::new(&rp.robot);
    let mut prev = vec![0.0; rp.robot.dof()];
    let mut q = Vec::new();
    for &s in &timed.law.s_m {
        let p = timed.path.point(s);
        let target = HeadTarget::from_world(&rp.config.X_WB, &p, &plan.R_WH_at(&p));
        prev = ik
            .solve_checked(&target, &prev, &rp.config.ik_tolerance)
            .unwrap();
        q.push(prev.clone());
    }
    (timed.law.s_m.clone(), q)
}

/// The joints' speed and acceleration limits the time law uses (rad/s, rad/s²).
fn joint_limits(rp: &sim_core::RobotPlan) -> (Vec<f64>, Vec<f64>) {
    let n = rp.robot.dof();
    let v: Vec<f64> = (0..n)
        .map(|i| LIMIT_MARGIN * rp.robot.limits(i).unwrap().velocity)
        .collect();
    // The feasibility check's default: velocity limit reached in DEFAULT_ACCEL_RAMP_S.
    let a: Vec<f64> = v
        .iter()
        .map(|v| v / planner::feasibility::DEFAULT_ACCEL_RAMP_S)
        .collect();
    (v, a)
}

/// The plan's duration and TOPP-RA's over the same joint path and limits (s).
fn against_toppra(scene: &sim_core::Scene, py: &std::path::Path) -> (f64, f64) {
    let (plan, robot) = sim_core::plan_scene_with_robot(scene).unwrap();
    let rp = robot.unwrap();
    let (s, q) = joint_path(&plan, &rp);
    let (v, a) = joint_limits(&rp);
    let input = serde_json::json!({
        "s": s, "q": q, "v": v, "a": a, "v_cap": plan.speed_mps,
    });
    let out = common::peers::run_python(py, PY_TOPPRA, &input);
    let r: serde_json::Value = serde_json::from_slice(&out).unwrap();
    (plan.observation_time_s, r["duration"].as_f64().unwrap())
}

#[test]
fn schedules_are_within_5_percent_of_toppra() {
    let Some(peers) = common::peers::python(&["toppra"]) else {
        return;
    };
    for (name, scene) in [
        ("suitcase", suitcase()),
        ("small", small()),
        ("spotlight_pair", spotlight_pair()),
    ] {
        let (ours, toppra) = against_toppra(&scene, &peers.python);
        eprintln!("{name}: ours {ours:.3} s, TOPP-RA {toppra:.3} s");
        assert!(
            (ours / toppra - 1.0).abs() < 0.05,
            "{name}: {ours} s vs TOPP-RA {toppra} s"
        );
    }
}

#[test]
fn the_suitcase_observes_within_15_percent_of_the_coverage_bound() {
    let (plan, robot) = sim_core::plan_scene_with_robot(&suitcase()).unwrap();
    assert!(robot.is_some());
    assert_eq!(plan.profile, "time-optimal");
    // The bound by hand: lines at the Nyquist pitch × aperture length / v_max (horizontal
    // lines; vertical ones are the other candidate).
    let lines = planner::rules::slice_count(plan.aperture_m[1], plan.sample_spacing_m[1]);
    let v_max = plan.sample_spacing_m[0] * plan.prf_hz;
    let horizontal = lines as f64 * plan.aperture_m[0] / v_max;
    assert!(plan.coverage_lower_bound_s <= horizontal * (1.0 + 1e-12));
    let ratio = plan.observation_time_s / plan.coverage_lower_bound_s;
    eprintln!(
        "suitcase: {:.1} s observed, bound {:.1} s, ratio {ratio:.3}",
        plan.observation_time_s, plan.coverage_lower_bound_s
    );
    assert!((1.0..1.15).contains(&ratio), "ratio {ratio}");
    assert!((plan.observation_time_ratio - ratio).abs() < 1e-12);
}

/// On the aperture every pair of consecutive pulses of a line is at most the Nyquist
/// spacing apart, and the lines are at most the Nyquist pitch apart.
#[test]
fn pulses_keep_the_nyquist_spacing_on_the_aperture() {
    for scene in [suitcase(), small()] {
        let (plan, _) = sim_core::plan_scene_with_robot(&scene).unwrap();
        let (along, across) = if plan.lines == "horizontal" {
            (0, 1)
        } else {
            (1, 0)
        };
        assert!(plan.pulse_spacing_m[across] <= plan.sample_spacing_m[across] * (1.0 + 1e-12));
        let c = plan.target_center_m;
        let half = [0.5 * plan.aperture_m[0], 0.5 * plan.aperture_m[1]];
        let inside = |p: &planner::Vec3| {
            (p.y - c[1]).abs() <= half[0] + 1e-9 && (p.z - c[2]).abs() <= half[1] + 1e-9
        };
        for w in plan.pulse_list.windows(2) {
            if w[0].segment == w[1].segment && inside(&w[0].p_WH) && inside(&w[1].p_WH) {
                let d = (w[1].p_WH - w[0].p_WH).norm();
                assert!(
                    d <= plan.sample_spacing_m[along] * (1.0 + 1e-9),
                    "pulses {} m apart at t = {} s",
                    d,
                    w[0].t_s
                );
            }
        }
    }
}

#[test]
fn the_trapezoid_profile_keeps_the_papers_plan() {
    let path = repo().join("scenes/paper.toml");
    let scene = sim_core::Scene::parse(&path, &std::fs::read_to_string(&path).unwrap()).unwrap();
    let plan = sim_core::plan_scene(&scene).unwrap();
    assert_eq!(plan.profile, "trapezoid");
    // The paper: 43 slices of 12 s, 8.6 min of scanning.
    assert_eq!(plan.slices, 43);
    assert!((plan.scan_time_s / 60.0 - 8.6).abs() < 0.01);
    // The same scene time-optimal (no robot: head acceleration v / accel_time_s) is faster.
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("profile = \"trapezoid\"", "profile = \"time-optimal\"");
    let fast = sim_core::plan_scene(&sim_core::Scene::parse(&path, &text).unwrap()).unwrap();
    assert_eq!(fast.profile, "time-optimal");
    assert!(fast.observation_time_s < plan.observation_time_s);
}

/// `twin plan SCENE --compare [--json]`: every mode with the trapezoid and both time-optimal
/// orientations, each checked on the arm, with the figures of the plans they are; a mode
/// the arm cannot fly is refused with the constraint named.
#[test]
fn plan_compare_lists_every_mode_and_profile_checked_on_the_arm() {
    let out = common::twin()
        .current_dir(repo())
        .args(["plan", "scenes/suitcase.toml", "--compare", "--json"])
        .output()
        .unwrap();
    common::ok(&out);
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = rows.as_array().unwrap();
    let key = |r: &serde_json::Value| {
        format!(
            "{} {} {}",
            r["mode"].as_str().unwrap(),
            r["profile"].as_str().unwrap(),
            r["lines"].as_str().unwrap()
        )
    };
    let keys: Vec<String> = rows.iter().map(key).collect();
    let mut want: Vec<String> = ["stripmap", "spotlight", "sliding"]
        .iter()
        .flat_map(|m| {
            [
                "trapezoid horizontal",
                "time-optimal horizontal",
                "time-optimal vertical",
            ]
            .map(|p| format!("{m} {p}"))
        })
        .collect();
    want.extend(["arc", "cylinder"].map(|m| format!("{m} time-optimal horizontal")));
    assert_eq!(keys, want);
    // The suitcase's 0.58 x 0.48 m aperture: a spotlight tilts the head past the hand's
    // limit near the top corners; a sliding one (twice the aperture) leaves the reach; arcs
    // aimed at the axis never light sphere1, 14 cm off it (15.8° off the boresight at
    // best, against the 20° horn's 10°).
    for r in &rows[3..9] {
        assert_eq!(r["feasible"], false, "{r}");
        let why = r["refusal"].as_str().unwrap();
        assert!(
            why.contains("cannot execute this plan") && why.contains(" at ["),
            "{why}"
        );
    }
    for r in &rows[9..] {
        assert_eq!(r["feasible"], false, "{r}");
        let why = r["refusal"].as_str().unwrap();
        assert!(
            why.contains("sphere1") && why.contains("half-power beam"),
            "{why}"
        );
    }
    // Each row is the plan itself: the default plan's observation time, and the arm's
    // check (the time law uses LIMIT_MARGIN = 90 % of the acceleration limits at most).
    let (plan, robot) = sim_core::plan_scene_with_robot(&suitcase()).unwrap();
    let best = &rows[1];
    assert_eq!(best["feasible"], true);
    assert_eq!(
        best["observation_time_s"].as_f64(),
        Some(plan.observation_time_s)
    );
    let peak = best["peak_acceleration_fraction"].as_f64().unwrap();
    assert_eq!(peak, robot.unwrap().trajectory.peak_acceleration_fraction);
    assert!(peak <= LIMIT_MARGIN * 1.02, "{peak}");
    let t = |r: &serde_json::Value| r["observation_time_s"].as_f64().unwrap();
    assert!(t(&rows[1]) < t(&rows[0]) && t(&rows[2]) < t(&rows[0]));
    // The table form names the columns and every candidate.
    let out = common::twin()
        .current_dir(repo())
        .args(["plan", "scenes/suitcase.toml", "--compare"])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("observation")
            && ["stripmap", "spotlight", "sliding"]
                .iter()
                .all(|m| text.matches(m).count() == 3)
            && text.contains("arc ")
            && text.contains("cylinder "),
        "{text}"
    );
}

/// Generated scenes around the suitcase: target sizes, standoffs and bands. Each that the
/// R17 can fly is within 5 % of TOPP-RA; the ones it cannot are refused with the arm's
/// reason (the planner names the point and the joint). Deterministic: a fixed grid, not
/// random draws.
#[test]
fn generated_scenes_are_within_5_percent_of_toppra_or_refused_with_a_reason() {
    let Some(peers) = common::peers::python(&["toppra"]) else {
        return;
    };
    let path = repo().join("scenes/suitcase.toml");
    let base = std::fs::read_to_string(&path).unwrap();
    let mut flown = 0;
    for (size, standoff, (fc, bw)) in [
        ("[0.30, 0.20]", "0.5", ("8.0e9", "4.0e9")),
        ("[0.20, 0.30]", "0.45", ("6.0e9", "4.0e9")),
        ("[0.40, 0.30]", "0.55", ("5.0e9", "3.0e9")),
        ("[0.25, 0.25]", "0.5", ("3.0e9", "2.0e9")),
        ("[0.60, 0.40]", "0.6", ("8.0e9", "4.0e9")),
    ] {
        let text = base
            .replace("size_m = [0.40, 0.30]", &format!("size_m = {size}"))
            .replace("standoff_m = 0.5", &format!("standoff_m = {standoff}"))
            .replace(
                "center_frequency_hz = 8.0e9",
                &format!("center_frequency_hz = {fc}"),
            )
            .replace("bandwidth_hz = 4.0e9", &format!("bandwidth_hz = {bw}"));
        let tag = format!("size {size}, R {standoff} m, fc {fc}, B {bw}");
        let Ok(scene) = sim_core::Scene::parse(&path, &text) else {
            panic!("{tag}: the generated scene does not parse");
        };
        match sim_core::plan_scene_with_robot(&scene) {
            Ok(_) => {
                let (ours, toppra) = against_toppra(&scene, &peers.python);
                eprintln!("{tag}: ours {ours:.2} s, TOPP-RA {toppra:.2} s");
                assert!(
                    (ours / toppra - 1.0).abs() < 0.05,
                    "{tag}: {ours} vs {toppra}"
                );
                flown += 1;
            }
            Err(e) => {
                eprintln!("{tag}: refused: {e}");
                assert!(
                    e.key
                        .as_deref()
                        .is_some_and(|k| k == "robot" || k.starts_with("objects")),
                    "{tag}: {e}"
                );
            }
        }
    }
    assert!(flown >= 3, "only {flown} generated scenes were reachable");
}

/// TOPP-RA with the joints' torques too: Pinocchio's RNEA on the same URDF, gravity in the
/// base frame, the limits as the time law applies them to flat drives (no pull-out fall,
/// friction or rotor: `τ − (1 − μ) g ∈ ±μ f T`, the margin μ on the motion's share).
const PY_TOPPRA_TORQUE: &str = r#"
import sys, json
import numpy as np
import pinocchio as pin
import toppra as ta
import toppra.constraint as constraint
import toppra.algorithm as algo
ta.setup_logging("WARNING")
d = json.load(sys.stdin)
model = pin.buildModelFromUrdf(d["urdf"])
model.gravity.linear = np.array(d["g_B"])
data = model.createData()
n = model.nv
mu = d["margin"]
ss = np.array(d["s"]); qs = np.array(d["q"])
qs = np.hstack([qs, ss[:, None]])
v = np.array(d["v"] + [d["v_cap"]]); a = np.array(d["a"] + [1e6])
def inv_dyn(q, qd, qdd):
    tau = pin.rnea(model, data, q[:n], qd[:n], qdd[:n]).copy()
    g = pin.rnea(model, data, q[:n], np.zeros(n), np.zeros(n)).copy()
    return np.append(tau - (1.0 - mu) * g, 0.0)
lim = np.array([mu * t for t in d["torque"]] + [1e9])
path = ta.SplineInterpolator(ss, qs)
col = constraint.DiscretizationType.Collocation
pc_v = constraint.JointVelocityConstraint(np.stack([-v, v], axis=1))
pc_a = constraint.JointAccelerationConstraint(np.stack([-a, a], axis=1), discretization_scheme=col)
pc_t = constraint.JointTorqueConstraint(inv_dyn, np.stack([-lim, lim], axis=1), np.zeros(n + 1), discretization_scheme=col)
inst = algo.TOPPRA([pc_v, pc_a, pc_t], path, gridpoints=ss, parametrizer="ParametrizeConstAccel")
traj = inst.compute_trajectory(0, 0)
names = [model.names[i] for i in range(1, model.njoints)]
print(json.dumps({"duration": float(traj.duration), "names": names}))
"#;

/// With drives that can barely move the arm (flat pull-out torques T_j = (1.05 × the
/// joint's largest holding torque along the path + δ) / f, no friction or rotor, so that
/// TOPP-RA's constant limits can say the same), the torque rows slow the plan (δ = 0.5 and
/// 0.2 N·m: the waist's motion has δ to itself), and the schedule stays within 5 % of
/// TOPP-RA's with Pinocchio's inverse dynamics of the same URDF over the same joint path.
#[test]
fn torque_limited_schedules_are_within_5_percent_of_toppra() {
    let Some(peers) = common::peers::python(&["toppra", "pin"]) else {
        return;
    };
    let scene = small();
    let (free, robot) = sim_core::plan_scene_with_robot(&scene).unwrap();
    let rp = robot.unwrap();
    let id = planner::InverseDynamics::new(&rp.robot);
    let g_B = rp.config.X_WB.rotation.inverse() * rp.config.gravity_W;
    let n = rp.robot.dof();
    let zero = vec![0.0; n];
    let mut hold = vec![0.0f64; n];
    for s in &rp.trajectory.samples {
        let g = id.torques(&s.q, &zero, &zero, &g_B).unwrap();
        for (h, g) in hold.iter_mut().zip(&g) {
            *h = h.max(g.abs());
        }
    }
    let f = rp.config.torque_fraction_limit;
    let (v, a) = joint_limits(&rp);
    let urdf = repo().join("robots/r17/r17.urdf");
    for spare in [0.5, 0.2] {
        let mut cfg = rp.config.clone();
        let drives: Vec<planner::DriveLimit> = hold
            .iter()
            .map(|h| planner::DriveLimit {
                stall_torque_nm: (1.05 * h + spare) / f,
                corner_speed_radps: 1e12,
                armature_kgm2: 0.0,
                viscous_nms: 0.0,
                coulomb_nm: 0.0,
            })
            .collect();
        cfg.drives = Some(drives.clone());
        let plan = planner::TimeOptimalPlanner::new(&rp.robot, &cfg)
            .unwrap()
            .plan(&sim_core::stripmap_request(&scene))
            .unwrap();
        let (s, q) = joint_path(&plan, &rp);
        let input = serde_json::json!({
            "urdf": urdf, "g_B": [g_B.x, g_B.y, g_B.z], "margin": LIMIT_MARGIN,
            "torque": drives.iter().map(|d| f * d.stall_torque_nm).collect::<Vec<_>>(),
            "s": s, "q": q, "v": v, "a": a, "v_cap": plan.speed_mps,
        });
        let out = common::peers::run_python(&peers.python, PY_TOPPRA_TORQUE, &input);
        let r: serde_json::Value = serde_json::from_slice(&out).unwrap();
        let names: Vec<String> = rp.robot.actuated_joints().map(|j| j.name.clone()).collect();
        assert_eq!(r["names"].as_array().unwrap().len(), n);
        for (ours, theirs) in names.iter().zip(r["names"].as_array().unwrap()) {
            assert_eq!(ours, theirs.as_str().unwrap(), "Pinocchio's joint order");
        }
        let (ours, toppra) = (plan.observation_time_s, r["duration"].as_f64().unwrap());
        eprintln!(
            "spare {spare} N·m: ours {ours:.3} s, TOPP-RA {toppra:.3} s (free drives {:.3} s)",
            free.observation_time_s
        );
        assert!(
            ours > 1.2 * free.observation_time_s,
            "the torque binds: {ours} s against {} s",
            free.observation_time_s
        );
        assert!(
            (ours / toppra - 1.0).abs() < 0.05,
            "spare {spare}: {ours} s vs TOPP-RA {toppra} s"
        );
    }
}
