//! The `Rig` seam: where simulation and hardware meet.
//!
//! A rig executes a [`Plan`]: it moves the radar head along it, fires the radar at each
//! planned pulse time, and returns per pulse the timestamp, where it *measured* the Tx and
//! Rx phase centres to be, the antenna orientation, and the raw echo. The imager sees only
//! that ([`Acquisition::pulses`]). A rig that knows the truth (a simulation) also returns it
//! ([`Acquisition::truth`]); real hardware returns `None` rather than inventing it.

use crate::rng::named_rng;
use nalgebra::{Isometry3, UnitQuaternion};
use planner::{HeadGeometry, Plan, Vec3};
use radar_model::{Antenna, Complex32, EchoModel, RadarError, Waveform};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// One recorded pulse, as the rig measured it.
#[derive(Debug, Clone, PartialEq)]
pub struct PulseRecord {
    /// Trigger time (s, from the first planned pulse).
    pub t_s: f64,
    /// Measured Tx phase centre (m).
    pub p_WTx: Vec3,
    /// Measured Rx phase centre (m).
    pub p_WRx: Vec3,
    /// Measured head orientation R_WH.
    pub R_WH: UnitQuaternion<f64>,
    /// Raw echo: dechirped samples, one per waveform frequency.
    pub echo: Vec<Complex32>,
}

impl PulseRecord {
    /// Mid-point of the two phase centres (m).
    pub fn p_WMid(&self) -> Vec3 {
        0.5 * (self.p_WTx + self.p_WRx)
    }
}

/// Where the antennas really were at a pulse (simulation only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseTruth {
    /// True trigger time (s).
    pub t_s: f64,
    /// True Tx phase centre (m).
    pub p_WTx: Vec3,
    /// True Rx phase centre (m).
    pub p_WRx: Vec3,
    /// True head orientation.
    pub R_WH: UnitQuaternion<f64>,
}

impl PulseTruth {
    /// Mid-point of the two phase centres (m).
    pub fn p_WMid(&self) -> Vec3 {
        0.5 * (self.p_WTx + self.p_WRx)
    }
}

/// What a rig returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Acquisition {
    /// Which rig recorded it.
    pub rig: String,
    /// The radar's sampled chirp.
    pub waveform: Waveform,
    /// Every pulse, in firing order.
    pub pulses: Vec<PulseRecord>,
    /// The truth per pulse, where the rig knows it.
    pub truth: Option<Vec<PulseTruth>>,
    /// What the arm's drives and sensors did, decimated (the physics twin only; `None`
    /// for rigs without an arm model, such as [`IdealRig`]).
    pub telemetry: Option<Telemetry>,
}

/// The arm's state over a run, sampled every `1 / rate_hz` of simulated time: enough to
/// replay and plot the run (the visual log), far less than the physics steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Telemetry {
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Actuated joint names, the order of every per-joint vector.
    pub joint_names: Vec<String>,
    /// The samples, in time order.
    pub samples: Vec<TelemetrySample>,
}

/// One telemetry sample, taken at the end of a physics step.
#[derive(Debug, Clone, PartialEq)]
pub struct TelemetrySample {
    /// Time (s, from the first planned pulse; negative while the arm settles).
    pub t_s: f64,
    /// True joint angles (rad).
    pub q_rad: Vec<f64>,
    /// Commanded joint angles, the trajectory interpolated at `t_s` (rad).
    pub q_cmd_rad: Vec<f64>,
    /// Step count of each drive (microsteps since start, signed).
    pub steps: Vec<i64>,
    /// The latest count read from each encoder (counts; `None` before its first reading).
    pub encoder_counts: Vec<Option<i64>>,
    /// The latest IMU sample (`None` before the first one).
    pub imu: Option<crate::sensors::imu::ImuSample>,
}

/// Why an acquisition failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigError {
    /// The radar model failed on a pulse.
    #[error("pulse {pulse}: {source}")]
    Radar {
        /// Pulse index.
        pulse: usize,
        /// The cause.
        source: RadarError,
    },
    /// The plan has no pulses.
    #[error("the plan has no pulses")]
    EmptyPlan,
    /// The physics twin failed (a non-finite state, a model it cannot simulate).
    #[error("physics twin: {reason}")]
    Physics {
        /// What happened.
        reason: String,
    },
}

/// Something that can execute a plan and record echoes: the ideal rig, the physics twin,
/// the real R17.
pub trait Rig {
    /// Short name ("ideal", "twin", "r17").
    fn name(&self) -> &str;

    /// Execute `plan`. `progress(done, total)` is called as pulses complete (from any
    /// thread, in any order; only for display).
    fn acquire(
        &mut self,
        plan: &Plan,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Acquisition, RigError>;
}

/// The ideal rig: the head is exactly where the plan says at exactly the planned time,
/// and the rig measures that exactly. No physics, no noise but the radar's own. Useful as
/// the reference every other rig is compared against.
#[derive(Debug, Clone)]
pub struct IdealRig {
    /// The radar forward model (scene, antennas, waveform, noise).
    pub radar: EchoModel,
    /// Where the phase centres sit on the head.
    pub head: HeadGeometry,
    /// True if the Rx horn is turned 90° from the Tx horn (cross-polarised).
    pub cross_polarised: bool,
    /// Run seed: pulse k's noise comes from `named_rng(seed, "radar-noise", k)`.
    pub seed: u64,
}

/// The two antennas for a head pose.
pub fn antennas(
    head: &HeadGeometry,
    p_WH: &Vec3,
    R_WH: &UnitQuaternion<f64>,
    cross_polarised: bool,
) -> (Antenna, Antenna) {
    let tx = Antenna {
        p_WA: head.p_WTx(p_WH, R_WH),
        R_WA: *R_WH,
        e_A: Vec3::z(),
    };
    let rx = Antenna {
        p_WA: head.p_WRx(p_WH, R_WH),
        R_WA: *R_WH,
        e_A: if cross_polarised {
            Vec3::y()
        } else {
            Vec3::z()
        },
    };
    (tx, rx)
}

/// One pulse to synthesise: when it fired and where the head really was, and what the rig
/// reports (its time stamp and measured head pose).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PulsePose {
    /// True trigger time (s).
    pub t_fired_s: f64,
    /// Reported time stamp (s).
    pub t_stamp_s: f64,
    /// True head pose X_WH.
    pub X_true: Isometry3<f64>,
    /// Measured head pose.
    pub X_measured: Isometry3<f64>,
}

/// Echoes for every pulse from the true antenna poses (in parallel; pulse k's noise from
/// `named_rng(seed, "radar-noise", k)`, so the result does not depend on the thread count),
/// with the measured poses as what the imager sees. `progress(done, total)` per pulse.
pub(crate) fn synthesize(
    rig: &str,
    radar: &EchoModel,
    head: &HeadGeometry,
    cross_polarised: bool,
    seed: u64,
    poses: &[PulsePose],
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Acquisition, RigError> {
    let total = poses.len();
    let done = AtomicUsize::new(0);
    let records: Result<Vec<(PulseRecord, PulseTruth)>, RigError> = poses
        .par_iter()
        .enumerate()
        .map(|(k, pp)| {
            let R = pp.X_true.rotation;
            let (tx, rx) = antennas(head, &pp.X_true.translation.vector, &R, cross_polarised);
            let mut rng = named_rng(seed, "radar-noise", k as u64);
            let echo = radar
                .echo(&tx, &rx, &mut rng)
                .map_err(|source| RigError::Radar { pulse: k, source })?;
            let (pm, Rm) = (pp.X_measured.translation.vector, pp.X_measured.rotation);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            Ok((
                PulseRecord {
                    t_s: pp.t_stamp_s,
                    p_WTx: head.p_WTx(&pm, &Rm),
                    p_WRx: head.p_WRx(&pm, &Rm),
                    R_WH: Rm,
                    echo,
                },
                PulseTruth {
                    t_s: pp.t_fired_s,
                    p_WTx: tx.p_WA,
                    p_WRx: rx.p_WA,
                    R_WH: R,
                },
            ))
        })
        .collect();
    let (pulses, truth): (Vec<_>, Vec<_>) = records?.into_iter().unzip();
    Ok(Acquisition {
        rig: rig.to_string(),
        waveform: radar.waveform,
        pulses,
        truth: Some(truth),
        telemetry: None,
    })
}

impl Rig for IdealRig {
    fn name(&self) -> &str {
        "ideal"
    }

    fn acquire(
        &mut self,
        plan: &Plan,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Acquisition, RigError> {
        if plan.pulse_list.is_empty() {
            return Err(RigError::EmptyPlan);
        }
        let R_WH = plan.R_WH();
        let poses: Vec<PulsePose> = plan
            .pulse_list
            .iter()
            .map(|p| {
                let X = Isometry3::from_parts(p.p_WH.into(), R_WH);
                PulsePose {
                    t_fired_s: p.t_s,
                    t_stamp_s: p.t_s,
                    X_true: X,
                    X_measured: X,
                }
            })
            .collect();
        synthesize(
            self.name(),
            &self.radar,
            &self.head,
            self.cross_polarised,
            self.seed,
            &poses,
            progress,
        )
    }
}
