//! `twin robot fk`: forward kinematics of a URDF at given joint values, as JSON or a table,
//! so that the kinematics can be checked against other URDF tools; `twin robot simulate`:
//! the twin's arm physics from a given state ([`sim_physics::free_motion`]), so that the
//! dynamics can be checked against other rigid-body codes.
//!
//! Every link frame is given relative to the URDF's root link: `translation_m` (m) and
//! `rotation_xyzw`, the unit quaternion (x, y, z, w) with w ≥ 0.
#![allow(non_snake_case)] // frame-named variables such as `X_BL`

use planner::Robot;
use serde_json::{Map, Value, json};
use std::path::{Path, PathBuf};

/// Bad input to `twin robot` (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum RobotCmdError {
    /// The URDF cannot be loaded.
    #[error("{}: {source}", path.display())]
    Urdf {
        /// The file.
        path: PathBuf,
        /// Why.
        source: planner::RobotError,
    },
    /// The joint values do not fit the robot.
    #[error("--joints: {0}")]
    Joints(String),
    /// A `twin robot simulate` option is out of range, or the URDF cannot be simulated.
    #[error("{0}")]
    Simulate(String),
}

fn load(urdf: &Path) -> Result<Robot, RobotCmdError> {
    Robot::from_urdf_file(urdf).map_err(|source| RobotCmdError::Urdf {
        path: urdf.to_path_buf(),
        source,
    })
}

/// Load `urdf` and simulate its arm as `opts` asks. Bad options and URDFs the twin cannot
/// simulate are [`RobotCmdError`]s (exit code 2); a simulation that fails is another error.
pub fn simulate(
    urdf: &Path,
    opts: &sim_physics::free_motion::FreeMotionOptions,
) -> anyhow::Result<sim_physics::free_motion::FreeMotion> {
    use sim_physics::free_motion::{FreeMotionError, free_motion};
    let robot = load(urdf)?;
    match free_motion(&robot, opts) {
        Ok(m) => Ok(m),
        Err(FreeMotionError::Invalid { name, reason }) => {
            let flag = match name {
                "torque" => "--torque-nm".to_string(),
                n => format!("--{}", n.replace('_', "-")),
            };
            Err(RobotCmdError::Simulate(format!("{flag}: {reason}")).into())
        }
        Err(FreeMotionError::Model(e)) => {
            Err(RobotCmdError::Simulate(format!("{}: {e}", urdf.display())).into())
        }
        Err(e @ FreeMotionError::Arm(_)) => Err(e.into()),
    }
}

/// Parse `q1,q2,...` (rad or m), every value finite.
pub fn parse_joints(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|t| {
            let t = t.trim();
            match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(format!("{t:?} is not finite")),
                Err(e) => Err(format!("{t:?}: {e}")),
            }
        })
        .collect()
}

/// One link frame.
pub struct LinkFrame {
    /// Link name.
    pub name: String,
    /// Origin in the root frame (m).
    pub translation_m: [f64; 3],
    /// Orientation in the root frame, quaternion (x, y, z, w), w ≥ 0.
    pub rotation_xyzw: [f64; 4],
}

/// FK of every link.
pub struct FkReport {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Root link name.
    pub root: String,
    /// (joint name, value) in tree order.
    pub joints: Vec<(String, f64)>,
    /// Links in tree order.
    pub links: Vec<LinkFrame>,
}

/// Load `urdf` and evaluate FK at `q`.
pub fn fk(urdf: &Path, q: &[f64]) -> Result<FkReport, RobotCmdError> {
    let robot = load(urdf)?;
    let names: Vec<String> = robot.actuated_joints().map(|j| j.name.clone()).collect();
    if q.len() != names.len() {
        return Err(RobotCmdError::Joints(format!(
            "{} values given, {} has {} actuated joints ({})",
            q.len(),
            urdf.display(),
            names.len(),
            names.join(", ")
        )));
    }
    let X = robot
        .fk(q)
        .map_err(|e| RobotCmdError::Joints(e.to_string()))?;
    let links = robot
        .links
        .iter()
        .zip(&X)
        .map(|(l, X_BL)| {
            let t = X_BL.translation.vector;
            let c = X_BL.rotation.coords;
            let s = if c.w < 0.0 { -1.0 } else { 1.0 };
            LinkFrame {
                name: l.name.clone(),
                translation_m: [t.x, t.y, t.z],
                rotation_xyzw: [s * c.x, s * c.y, s * c.z, s * c.w],
            }
        })
        .collect();
    Ok(FkReport {
        urdf: urdf.to_path_buf(),
        root: robot
            .links
            .first()
            .map_or(String::new(), |l| l.name.clone()),
        joints: names.into_iter().zip(q.iter().copied()).collect(),
        links,
    })
}

impl FkReport {
    /// `{"joints": {name: q}, "links": {name: {"translation_m": [..], "rotation_xyzw": [..]}}}`.
    pub fn json(&self) -> Value {
        let joints: Map<String, Value> = self
            .joints
            .iter()
            .map(|(n, v)| (n.clone(), json!(v)))
            .collect();
        let links: Map<String, Value> = self
            .links
            .iter()
            .map(|l| {
                (
                    l.name.clone(),
                    json!({"translation_m": l.translation_m, "rotation_xyzw": l.rotation_xyzw}),
                )
            })
            .collect();
        json!({"joints": joints, "links": links})
    }

    /// A readable table.
    pub fn table(&self) -> String {
        let mut s = format!(
            "forward kinematics of {}, frames relative to the root link \"{}\"\n\n",
            self.urdf.display(),
            self.root
        );
        s += &format!("  {:<16} {:>12}\n", "joint", "q (rad|m)");
        for (n, v) in &self.joints {
            s += &format!("  {n:<16} {v:>12.6}\n");
        }
        s += &format!(
            "\n  {:<16} {:>10} {:>10} {:>10}   {:>9} {:>9} {:>9} {:>9}\n",
            "link", "x (m)", "y (m)", "z (m)", "qx", "qy", "qz", "qw"
        );
        for l in &self.links {
            let [x, y, z] = l.translation_m;
            let [a, b, c, d] = l.rotation_xyzw;
            s += &format!(
                "  {:<16} {x:>10.6} {y:>10.6} {z:>10.6}   {a:>9.6} {b:>9.6} {c:>9.6} {d:>9.6}\n",
                l.name
            );
        }
        s
    }
}
