//! The physics twin rig: the R17 in rapier driven by stepper motors through the plan's
//! joint trajectory, read back by joint encoders and the head IMU, and a pose estimator
//! that tells the imager where the antennas were.
//!
//! # Loop (one physics step of `dt = 1/physics_hz`)
//! 1. Controller: the joint command `q_cmd(t)` is the checked joint trajectory of the plan
//!    (IK of the planned head pose, [`planner::check_plan`]) interpolated in time; each
//!    drive gets the step pulses that bring its count to `q_cmd` (the R17 controller ramps
//!    Cartesian moves and turns them into pulses the same way).
//! 2. Drives: [`Stepper::drive`] turns (count, q, q̇) into the torque law, solved by
//!    rapier ([`ArmSim::step_drives`]) with gravity, rotor inertia and damping.
//! 3. Sensors: encoders record the true joint angles; at the IMU rate the IMU samples the
//!    true specific force and rate of its link; at the encoder rate the estimator fuses
//!    forward kinematics of the encoder counts with the IMU ([`PoseEstimator`]).
//! 4. Radar: a pulse planned at `t_k` fires at `t_k + δ_k` (trigger jitter, Gaussian);
//!    the true head pose then gives the true Tx/Rx and the echo; the estimator's pose at the
//!    nominal `t_k` is what the rig reports.
//!
//! 5. Telemetry: every `physics_hz / TELEMETRY_HZ` steps the true and commanded joint
//!    angles, the drives' step counts, the latest encoder counts and the latest IMU sample
//!    are kept ([`Telemetry`], for the visual log). Recording reads no random stream, so
//!    the rest of the run is the same with or without it.
//!
//! Before the first pulse the arm settles for `settle_s` at the first trajectory sample.
//! Everything is single-threaded and seeded by named streams, so a run is deterministic;
//! echoes are synthesised afterwards in parallel, one noise stream per pulse.

use crate::arm::{ArmError, ArmJoint, ArmModel, ArmSim, JointDrive, LinkInertia};
use crate::estimation::{EstimatorSpec, PoseEstimator};
use crate::rig::{Acquisition, PulsePose, Rig, RigError, Telemetry, TelemetrySample, synthesize};
use crate::rng::named_rng;
use crate::sensors::encoder::{Encoder, EncoderSpec};
use crate::sensors::imu::{Imu, ImuSpec};
use crate::stepper::{Stepper, StepperSpec};
use nalgebra::{Isometry3, Matrix3, Vector3};
use planner::{HeadGeometry, JointKind, Plan, Robot};
use radar_model::{EchoModel, standard_normal};

/// Rate of the twin's [`Telemetry`] (Hz): 100 Hz resolves the arm's motion (its joint
/// trajectory is planned on a coarser grid) and the encoders' default rate, at about
/// 100 × (6 × 4 + 6) numbers per simulated second.
pub const TELEMETRY_HZ: f64 = 100.0;

/// Settings of the twin.
#[derive(Debug, Clone, PartialEq)]
pub struct TwinSpec {
    /// Physics rate (Hz).
    pub physics_hz: f64,
    /// Encoder read-out rate into the estimator (Hz).
    pub encoder_hz: f64,
    /// Time the arm settles at the start pose before the first pulse (s).
    pub settle_s: f64,
    /// Standard deviation of the radar trigger time (s).
    pub trigger_jitter_s: f64,
    /// One drive per actuated joint, in the order of q.
    pub steppers: Vec<StepperSpec>,
    /// One encoder per actuated joint.
    pub encoders: Vec<EncoderSpec>,
    /// The head IMU.
    pub imu: ImuSpec,
    /// Name of the IMU's link in the URDF.
    pub imu_link: String,
    /// Dry friction of each joint as a fraction of its effort limit (gears, bearings).
    pub joint_friction_fraction: f64,
    /// The estimator.
    pub estimator: EstimatorSpec,
    /// Calibration error of the link lengths (m, σ): see [`true_robot`].
    pub link_length_error_sigma_m: f64,
    /// Point mass at the head link's origin in the simulated arm only (kg).
    pub payload_kg: f64,
}

/// R17 drive figures (facts.md: steps per 90° on one unit; 1.8° motors at 8 microsteps,
/// so the gear ratio is steps per revolution / 1600). Holding torques are chosen so that the
/// pull-out at rest, G·T_h, equals the URDF effort limit. Rotor inertias: NEMA 17/23 class.
fn r17_stepper(steps_per_90deg: f64, effort_nm: f64) -> StepperSpec {
    let gear = 4.0 * steps_per_90deg / 1600.0;
    StepperSpec {
        full_steps_per_rev: 200,
        microsteps: 8,
        gear_ratio: gear,
        holding_torque_nm: effort_nm / gear,
        corner_speed_radps: 60.0,
        detent_torque_nm: 0.02 * effort_nm / gear,
        rotor_inertia_kgm2: if effort_nm / gear > 1.0 {
            3.0e-5
        } else {
            1.0e-5
        },
        damping_nms: 2.0e-3,
    }
}

impl TwinSpec {
    /// The defaults for `robot` with the scene's `[sensors]` and `[twin]` settings.
    pub fn for_scene(robot: &Robot, scene: &crate::Scene) -> Result<Self, crate::SceneError> {
        let mut spec = Self::r17_defaults(robot, scene.imu_spec()?);
        if let Some(e) = scene
            .spec
            .sensors
            .as_ref()
            .and_then(|s| s.encoders.as_ref())
        {
            for enc in &mut spec.encoders {
                enc.counts_per_rev = e.counts_per_rev.unwrap_or(enc.counts_per_rev);
                enc.noise_counts = e.noise_counts.unwrap_or(enc.noise_counts);
                enc.latency_s = e.latency_s.unwrap_or(enc.latency_s);
            }
            spec.encoder_hz = e.rate_hz.unwrap_or(spec.encoder_hz);
        }
        if let Some(t) = &scene.spec.twin {
            spec.physics_hz = t.physics_hz.unwrap_or(spec.physics_hz);
            spec.trigger_jitter_s = t.trigger_jitter_s.unwrap_or(spec.trigger_jitter_s);
            spec.settle_s = t.settle_s.unwrap_or(spec.settle_s);
            spec.link_length_error_sigma_m = t
                .link_length_error_sigma_m
                .unwrap_or(spec.link_length_error_sigma_m);
            spec.payload_kg = t.payload_kg.unwrap_or(spec.payload_kg);
        }
        Ok(spec)
    }

    /// Defaults for `robot` (the R17 URDF of this repository): drives from the R17's step
    /// counts, encoders of 40 000 counts per joint revolution with 10 ms latency, the
    /// given IMU, 50 µs trigger jitter.
    pub fn r17_defaults(robot: &Robot, imu: ImuSpec) -> Self {
        let steps = [9818.0, 18000.0, 9000.0, 3000.0, 3000.0, 3000.0];
        let steppers = robot
            .actuated_joints()
            .enumerate()
            .map(|(i, j)| {
                let effort = j.limits.map_or(10.0, |l| l.effort);
                r17_stepper(steps.get(i).copied().unwrap_or(3000.0), effort)
            })
            .collect();
        let encoders = robot
            .actuated_joints()
            .map(|_| EncoderSpec {
                counts_per_rev: 40_000.0,
                noise_counts: 0.0,
                latency_s: 0.0,
            })
            .collect();
        let estimator = EstimatorSpec {
            // The filter's process noise covers more than the accelerometer's white noise:
            // attitude error leaking gravity, vibration the 200 Hz samples alias. A floor
            // of 0.1 m/s²/√Hz keeps it from trusting its dead reckoning over the encoders
            // (suitcase pose error RMS: 0.59 mm without it, 0.17 mm with it).
            accel_noise_density: imu.accel.noise_density.max(0.1),
            accel_bias_random_walk: imu.accel.bias_random_walk,
            // Quantisation of 40 000 counts/rev at ~0.7 m reach: 0.7 · 2π/40000/√12 per
            // joint, a few joints adding: ~0.06 mm.
            encoder_position_sigma_m: 6e-5,
            attitude_time_constant_s: 0.5,
            gyro_bias_time_constant_s: 50.0,
        };
        Self {
            physics_hz: 1000.0,
            encoder_hz: 100.0,
            settle_s: 0.5,
            trigger_jitter_s: 50e-6,
            steppers,
            encoders,
            imu,
            imu_link: "imu_link".into(),
            // Assumed: 2 % of the effort limit, a typical gearbox loss at standstill.
            joint_friction_fraction: 0.02,
            estimator,
            link_length_error_sigma_m: 0.0,
            payload_kg: 0.0,
        }
    }
}

/// Where a named link sits: on which simulated body, and its pose in that body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyFrame {
    /// Body index in the [`ArmSim`] (0 = base).
    pub body: usize,
    /// Pose of the link in the body frame.
    pub X_ML: Isometry3<f64>,
}

/// Why a URDF cannot become a twin.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TwinModelError {
    /// Only serial chains of revolute joints (with fixed branches) are simulated.
    #[error("joint {joint}: {reason}")]
    Unsupported {
        /// The joint.
        joint: String,
        /// Why.
        reason: &'static str,
    },
    /// A link the twin needs is missing.
    #[error("the robot has no link named {0:?}")]
    MissingLink(String),
}

#[derive(Debug, Clone, Copy)]
struct Mass {
    m: f64,
    c: Vector3<f64>,
    i: Matrix3<f64>,
}

impl Mass {
    fn add(self, o: Mass) -> Mass {
        let m = self.m + o.m;
        if m <= 0.0 {
            return self;
        }
        let c = (self.c * self.m + o.c * o.m) / m;
        let shift = |x: &Mass| {
            let d = x.c - c;
            x.i + x.m * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        Mass {
            m,
            c,
            i: shift(&self) + shift(&o),
        }
    }
}

/// Build the rapier arm model of `robot` at base pose `X_WB`, lumping links on fixed joints
/// into their moving body, with the drives' rotor inertia as armature and dry friction of
/// `friction_fraction` × each joint's effort limit. Returns the model
/// and where each link sits (indexed like `robot.links`).
pub fn arm_model(
    robot: &Robot,
    X_WB: &Isometry3<f64>,
    steppers: &[StepperSpec],
    friction_fraction: f64,
) -> Result<(ArmModel, Vec<BodyFrame>), TwinModelError> {
    let mut frames = vec![
        BodyFrame {
            body: 0,
            X_ML: Isometry3::identity()
        };
        robot.links.len()
    ];
    let zero = Mass {
        m: 0.0,
        c: Vector3::zeros(),
        i: Matrix3::zeros(),
    };
    let mut masses = vec![zero];
    let mut joints: Vec<ArmJoint> = Vec::new();
    for j in &robot.joints {
        let pf = frames[j.parent];
        let X_MJ = pf.X_ML * j.X_PJ;
        match j.kind {
            JointKind::Fixed => {
                frames[j.child] = BodyFrame {
                    body: pf.body,
                    X_ML: X_MJ,
                };
            }
            JointKind::Revolute => {
                if pf.body != joints.len() {
                    return Err(TwinModelError::Unsupported {
                        joint: j.name.clone(),
                        reason: "the twin simulates serial chains only (this joint branches)",
                    });
                }
                let k = joints.len();
                let armature = steppers.get(k).map_or(0.0, StepperSpec::armature_kgm2);
                joints.push(ArmJoint {
                    name: j.name.clone(),
                    X_PJ: X_MJ,
                    axis_J: j.axis,
                    armature_kgm2: armature,
                    damping_nms: 0.0,
                    friction_nm: friction_fraction * j.limits.map_or(0.0, |l| l.effort),
                    child: LinkInertia {
                        name: robot.links[j.child].name.clone(),
                        mass_kg: 0.0,
                        com_L: Vector3::zeros(),
                        inertia_L: Matrix3::zeros(),
                    },
                });
                masses.push(zero);
                frames[j.child] = BodyFrame {
                    body: k + 1,
                    X_ML: Isometry3::identity(),
                };
            }
            _ => {
                return Err(TwinModelError::Unsupported {
                    joint: j.name.clone(),
                    reason: "only revolute and fixed joints are simulated",
                });
            }
        }
    }
    for (l, link) in robot.links.iter().enumerate() {
        let f = frames[l];
        let r = f.X_ML.rotation.to_rotation_matrix().into_inner();
        let add = Mass {
            m: link.mass_kg,
            c: (f.X_ML * nalgebra::Point3::from(link.p_LCm)).coords,
            i: r * link.I_LCm_L * r.transpose(),
        };
        masses[f.body] = masses[f.body].add(add);
    }
    for (k, j) in joints.iter_mut().enumerate() {
        let m = masses[k + 1];
        j.child.mass_kg = m.m.max(1e-6);
        j.child.com_L = m.c;
        // A floor on the inertia keeps massless leaf bodies well-posed.
        j.child.inertia_L = m.i + Matrix3::identity() * 1e-8;
    }
    Ok((
        ArmModel {
            X_WB: *X_WB,
            joints,
        },
        frames,
    ))
}

/// The arm as it really is, when it differs from the nominal `robot` that the planner and
/// the estimator use:
///
/// * **Link lengths**: every joint origin `p_PJ` (the offset of joint j in its parent
///   link, m) with a non-zero length becomes `p_PJ + δ_j p_PJ / |p_PJ|`, δ_j ~ N(0, σ²)
///   with σ = `link_length_error_sigma_m`, drawn from `named_rng(seed, "link-calibration",
///   j)` (j the URDF joint index). The rotations stay nominal. This is a length
///   calibration error of each link (a pure translation error of a joint origin along its
///   own offset); an error of a few tenths of a millimetre per joint is typical of an
///   uncalibrated arm.
/// * **Payload**: a point mass m = `payload_kg` at the head link's origin, lumped into the
///   head link: mass `m_h + m`, centre of mass `(m_h c_h + m · 0) / (m_h + m)`, inertia
///   about the new centre by the parallel-axis theorem (the point mass has none of its
///   own).
///
/// With both zero it returns `robot` unchanged.
pub fn true_robot(robot: &Robot, spec: &TwinSpec, seed: u64) -> Robot {
    let mut r = robot.clone();
    let sigma = spec.link_length_error_sigma_m;
    if sigma > 0.0 {
        for (j, joint) in r.joints.iter_mut().enumerate() {
            let mut rng = named_rng(seed, "link-calibration", j as u64);
            let t = joint.X_PJ.translation.vector;
            let len = t.norm();
            if len > 0.0 {
                let d = sigma * standard_normal(&mut rng);
                joint.X_PJ.translation.vector = t * ((len + d) / len);
            }
        }
    }
    let m = spec.payload_kg;
    if m > 0.0
        && let Some(h) = r.head
        && let Some(link) = r.links.get_mut(h)
    {
        let total = link.mass_kg + m;
        let c_new = link.p_LCm * (link.mass_kg / total);
        let shift = |mass: f64, d: Vector3<f64>| {
            mass * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        link.I_LCm_L = link.I_LCm_L + shift(link.mass_kg, link.p_LCm - c_new) + shift(m, -c_new);
        link.p_LCm = c_new;
        link.mass_kg = total;
    }
    r
}

/// The physics twin.
#[derive(Debug, Clone)]
pub struct TwinRig {
    /// The radar forward model.
    pub radar: EchoModel,
    /// Phase centres on the head.
    pub head: HeadGeometry,
    /// Rx horn turned 90° from Tx.
    pub cross_polarised: bool,
    /// Run seed.
    pub seed: u64,
    /// The arm and the checked trajectory.
    pub robot: crate::pipeline::RobotPlan,
    /// Twin settings.
    pub spec: TwinSpec,
}

fn interp_q(traj: &planner::JointTrajectory, t: f64) -> Vec<f64> {
    let s = &traj.samples;
    if s.is_empty() {
        return Vec::new();
    }
    let x = (t / traj.time_step_s).clamp(0.0, (s.len() - 1) as f64);
    let i = (x.floor() as usize).min(s.len().saturating_sub(2));
    let a = x - i as f64;
    let (q0, q1) = (&s[i].q, &s[(i + 1).min(s.len() - 1)].q);
    q0.iter().zip(q1).map(|(u, v)| u + a * (v - u)).collect()
}

struct TruePulse {
    t_s: f64,
    X_WH: Isometry3<f64>,
    est_X_WH: Isometry3<f64>,
}

impl Rig for TwinRig {
    fn name(&self) -> &str {
        "twin"
    }

    fn acquire(
        &mut self,
        plan: &Plan,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Acquisition, RigError> {
        let n_pulses = plan.pulse_list.len();
        if n_pulses == 0 {
            return Err(RigError::EmptyPlan);
        }
        let spec = &self.spec;
        let rp = &self.robot;
        let robot = &rp.robot;
        let physics = |e: String| RigError::Physics { reason: e };
        // The simulated arm is the true one; the estimator's kinematics and the head offset
        // from the IMU (X_IH) stay nominal.
        let real = true_robot(robot, spec, self.seed);
        let (model, frames) = arm_model(
            &real,
            &rp.config.X_WB,
            &spec.steppers,
            spec.joint_friction_fraction,
        )
        .map_err(|e| physics(e.to_string()))?;
        let (_, nominal_frames) = arm_model(
            robot,
            &rp.config.X_WB,
            &spec.steppers,
            spec.joint_friction_fraction,
        )
        .map_err(|e| physics(e.to_string()))?;
        let head_link = robot
            .head
            .ok_or_else(|| physics("the robot has no head link".into()))?;
        let imu_idx = robot
            .links
            .iter()
            .position(|l| l.name == spec.imu_link)
            .ok_or_else(|| physics(format!("no IMU link {:?}", spec.imu_link)))?;
        let (fh, fi) = (frames[head_link], frames[imu_idx]);
        let X_IH = nominal_frames[imu_idx].X_ML.inverse() * nominal_frames[head_link].X_ML;
        let dt = 1.0 / spec.physics_hz;
        let q_start = interp_q(&rp.trajectory, 0.0);
        let mut arm = ArmSim::new(
            model,
            &q_start,
            dt,
            Vector3::new(0.0, 0.0, -crate::sensors::imu::STANDARD_GRAVITY_MPS2),
        )
        .map_err(|e: ArmError| physics(e.to_string()))?;
        let mut drives: Vec<Stepper> = spec
            .steppers
            .iter()
            .zip(&q_start)
            .map(|(s, q)| Stepper::new(*s, *q))
            .collect();
        let mut encoders: Vec<Encoder> = spec.encoders.iter().map(|e| Encoder::new(*e)).collect();
        let mut rng_imu = named_rng(self.seed, "imu", 0);
        let mut rng_enc = named_rng(self.seed, "encoder", 0);
        let mut rng_jit = named_rng(self.seed, "trigger-jitter", 0);
        let mut imu = Imu::new(spec.imu.clone(), &mut rng_imu);
        let X_WI = |arm: &ArmSim| arm.X_WL(fi.body).map(|x| x * fi.X_ML);
        let X_WI0 = X_WI(&arm).ok_or_else(|| physics("no IMU body".into()))?;
        let mut est = PoseEstimator::new(
            spec.estimator,
            -spec.settle_s,
            X_WI0.translation.vector,
            X_WI0.rotation,
            1e-3,
            0.1,
        );
        let imu_every = (spec.physics_hz / spec.imu.rate_hz).round().max(1.0) as usize;
        let enc_every = (spec.physics_hz / spec.encoder_hz).round().max(1.0) as usize;
        let triggers: Vec<f64> = plan
            .pulse_list
            .iter()
            .map(|p| p.t_s + spec.trigger_jitter_s * standard_normal(&mut rng_jit))
            .collect();
        let t_end = plan.observation_time_s + 0.1;
        let steps = ((t_end + spec.settle_s) * spec.physics_hz).ceil() as usize;
        let tel_every = (spec.physics_hz / TELEMETRY_HZ).round().max(1.0) as usize;
        let mut telemetry = Telemetry {
            rate_hz: spec.physics_hz / tel_every as f64,
            joint_names: rp.trajectory.joint_names.clone(),
            samples: Vec::with_capacity(steps / tel_every + 1),
        };
        let mut last_counts: Vec<Option<i64>> = vec![None; encoders.len()];
        let mut last_imu = None;
        let mut next = 0usize;
        let mut truth: Vec<Option<TruePulse>> = (0..n_pulses).map(|_| None).collect();
        let mut prev_X_WH = arm.X_WL(fh.body).map(|x| x * fh.X_ML);
        let mut prev_v_I = Vector3::zeros();
        for k in 0..steps {
            let t0 = -spec.settle_s + k as f64 * dt;
            let t1 = t0 + dt;
            let q_cmd = interp_q(&rp.trajectory, t1.max(0.0));
            let q = arm.q();
            let qd = arm.qdot();
            let cmds: Vec<JointDrive> = drives
                .iter_mut()
                .enumerate()
                .map(|(j, d)| {
                    d.pulse_toward(q_cmd[j], 1_000_000);
                    d.drive(q[j], qd[j])
                })
                .collect();
            arm.step_drives(&cmds).map_err(|e| physics(e.to_string()))?;
            let q = arm.q();
            for (e, qj) in encoders.iter_mut().zip(&q) {
                e.record(t1, *qj);
            }
            // IMU: true specific force and rate at the IMU point.
            let X_WIt = X_WI(&arm).ok_or_else(|| physics("no IMU body".into()))?;
            let (v_M, w_M) = arm
                .velocity_WL(fi.body)
                .ok_or_else(|| physics("no IMU body".into()))?;
            let X_WM = arm
                .X_WL(fi.body)
                .ok_or_else(|| physics("no IMU body".into()))?;
            let r = X_WIt.translation.vector - X_WM.translation.vector;
            let v_I = v_M + w_M.cross(&r);
            let a_I = (v_I - prev_v_I) / dt;
            prev_v_I = v_I;
            if k % imu_every == 0 && k > 0 {
                let w_I = X_WIt.rotation.inverse_transform_vector(&w_M);
                let s = imu.sample(t1, &a_I, &X_WIt.rotation, &w_I, &mut rng_imu);
                est.predict(&s);
                last_imu = Some(s);
            }
            if k % enc_every == 0 {
                // Read in joint order: the noise stream is drawn in the same order as ever.
                let counts: Vec<Option<i64>> =
                    encoders.iter().map(|e| e.read(t1, &mut rng_enc)).collect();
                let q_enc: Vec<f64> = encoders
                    .iter()
                    .zip(&counts)
                    .map(|(e, c)| c.map_or(f64::NAN, |c| e.to_rad(c)))
                    .collect();
                last_counts = counts;
                let fk = robot.fk(&q_enc).map_err(|e| physics(e.to_string()))?;
                let X_WIe = rp.config.X_WB * fk[imu_idx];
                est.update_encoders(
                    &X_WIe.translation.vector,
                    &X_WIe.rotation,
                    enc_every as f64 * dt,
                );
                if !est.is_finite() {
                    return Err(physics(format!(
                        "the pose estimate went non-finite at t = {t1} s"
                    )));
                }
            }
            let X_WH = arm
                .X_WL(fh.body)
                .map(|x| x * fh.X_ML)
                .ok_or_else(|| physics("no head body".into()))?;
            // Pulses whose true trigger falls in (t0, t1]: interpolate the true pose.
            while next < n_pulses && triggers[next] <= t1 {
                let a = ((triggers[next] - t0) / dt).clamp(0.0, 1.0);
                let from = prev_X_WH.unwrap_or(X_WH);
                let X = from.lerp_slerp(&X_WH, a);
                let (p_WI, R_WI) = est.pose_at(plan.pulse_list[next].t_s);
                let est_X_WH = Isometry3::from_parts(p_WI.into(), R_WI) * X_IH;
                truth[next] = Some(TruePulse {
                    t_s: triggers[next],
                    X_WH: X,
                    est_X_WH,
                });
                next += 1;
                progress(next, n_pulses);
            }
            prev_X_WH = Some(X_WH);
            if k % tel_every == 0 {
                telemetry.samples.push(TelemetrySample {
                    t_s: t1,
                    q_rad: q.clone(),
                    q_cmd_rad: q_cmd.clone(),
                    steps: drives.iter().map(Stepper::steps).collect(),
                    encoder_counts: last_counts.clone(),
                    imu: last_imu,
                });
            }
        }
        let truth: Vec<TruePulse> = truth
            .into_iter()
            .enumerate()
            .map(|(i, t)| t.ok_or_else(|| physics(format!("pulse {i} never fired"))))
            .collect::<Result<_, _>>()?;
        let poses: Vec<PulsePose> = truth
            .iter()
            .zip(&plan.pulse_list)
            .map(|(tp, p)| PulsePose {
                t_fired_s: tp.t_s,
                t_stamp_s: p.t_s,
                X_true: tp.X_WH,
                X_measured: tp.est_X_WH,
            })
            .collect();
        // Progress was reported as the pulses fired.
        let mut acq = synthesize(
            self.name(),
            &self.radar,
            &self.head,
            self.cross_polarised,
            self.seed,
            &poses,
            &|_, _| {},
        )?;
        acq.telemetry = Some(telemetry);
        Ok(acq)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn r17() -> (Robot, TwinSpec) {
        let r = Robot::from_urdf_str(crate::scene::BUILTIN_R17_URDF).unwrap();
        let s = TwinSpec::r17_defaults(&r, ImuSpec::adis16448());
        (r, s)
    }

    #[test]
    fn without_errors_the_true_arm_is_the_nominal_one() {
        let (r, s) = r17();
        assert_eq!(true_robot(&r, &s, 3), r);
    }

    #[test]
    fn link_length_errors_move_joint_origins_along_their_offsets() {
        let (r, mut s) = r17();
        s.link_length_error_sigma_m = 1e-3;
        let t = true_robot(&r, &s, 3);
        assert_eq!(t, true_robot(&r, &s, 3), "same seed, same arm");
        assert_ne!(t, true_robot(&r, &s, 4), "another seed, another arm");
        let mut deltas = Vec::new();
        for (a, b) in r.joints.iter().zip(&t.joints) {
            assert_eq!(a.X_PJ.rotation, b.X_PJ.rotation, "{}", a.name);
            let (pa, pb) = (a.X_PJ.translation.vector, b.X_PJ.translation.vector);
            if pa.norm() == 0.0 {
                assert_eq!(pb, pa);
                continue;
            }
            // Parallel to the nominal offset (eps-scaled), length changed by δ.
            assert!(
                pa.cross(&pb).norm() <= 1e-12 * pa.norm() * pb.norm(),
                "{}",
                a.name
            );
            deltas.push(pb.norm() - pa.norm());
        }
        assert!(deltas.len() >= 5);
        // δ ~ N(0, (1 mm)²): every one within 5 σ, and not all zero.
        assert!(deltas.iter().all(|d| d.abs() < 5e-3), "{deltas:?}");
        assert!(deltas.iter().any(|d| d.abs() > 1e-6), "{deltas:?}");
    }

    #[test]
    fn a_payload_lumps_into_the_head_by_the_parallel_axis_theorem() {
        let (r, mut s) = r17();
        s.payload_kg = 0.7;
        let t = true_robot(&r, &s, 0);
        let h = r.head.unwrap();
        let (a, b) = (&r.links[h], &t.links[h]);
        let m = a.mass_kg + 0.7;
        assert!((b.mass_kg - m).abs() <= 1e-12 * m);
        let c = a.p_LCm * a.mass_kg / m;
        assert!((b.p_LCm - c).norm() <= 1e-12);
        // Inertia about the head origin O, two ways: the original body about O (the
        // payload at O adds nothing there) vs the lumped body shifted from its centre.
        let about_o = |i: &Matrix3<f64>, mass: f64, com: &Vector3<f64>| {
            i + mass * (Matrix3::identity() * com.norm_squared() - com * com.transpose())
        };
        let want = about_o(&a.I_LCm_L, a.mass_kg, &a.p_LCm);
        let got = about_o(&b.I_LCm_L, b.mass_kg, &b.p_LCm);
        assert!((want - got).norm() <= 1e-12 * want.norm().max(1e-9));
        // Other links are untouched.
        for (l, (x, y)) in r.links.iter().zip(&t.links).enumerate() {
            if l != h {
                assert_eq!(x, y);
            }
        }
    }
}
