//! # sim-core
//!
//! The twin's core, with no physics engine, viewer, table format or command line in its
//! dependency tree: scene files ([`Scene`]), one named generator per purpose
//! ([`named_rng`]), the streaming [`Rig`] seam with the [`IdealRig`], the sensor models and
//! the pose estimator shared by the physics twin and the real arm, and the run pipeline's
//! computing part (scene → plan → rig → acquisition → image → metrics → numeric files).
//!
//! Data flows one way through the modules: `scene` → `plan` → `rig` → `imaging` →
//! `execute` → `files` → `recording` (a run folder or CPHD file read back) → `cphd` →
//! `replay` (a recording streamed through the seam).
#![allow(non_snake_case)] // frame-named variables such as `p_WTx`, `R_WH`

mod background;
mod calibration;
pub mod cphd;
pub mod drives;
mod error;
pub mod estimation;
mod execute;
mod files;
mod imaging;
pub mod npy;
mod output;
mod plan;
pub mod polarimetry;
mod progress;
mod rcs;
mod recording;
mod replay;
mod rig;
mod rng;
mod scene;
pub mod sensors;

pub use background::mean_echo;
pub use calibration::{apparent_rcs_m2, mirror_echo};
pub use cphd::read::read as read_cphd;
pub use cphd::write::write as write_cphd;
pub use error::RunError;
pub use execute::{
    ErrorStats, ExecuteOptions, LiveImage, PoseReport, RunProducts, acquire_planned,
    execute_planned, image_acquisition, inject_phase_center_error, phase_center_error, pose_report,
};
pub use files::{PHASE_CENTRES_FILE, image_json, pretty, stage_outputs, write_outputs};
pub use imaging::{
    FormedImage, RunningImage, form_image, form_image_rma, form_scene_image, image_grids,
    image_metrics, imaging_slab, imaging_walls, metric_objects, metrics_config, voxel_m,
};
pub use output::{MARKER, OutputError, Staging};
pub use plan::{
    PlanChecks, RobotPlan, RollFlip, echo_model, horn, plan_scene, plan_scene_interleaved,
    plan_scene_with, plan_scene_with_robot, robot_plan, roll_alternation, steering,
    stripmap_request, viewpoint_W, world_beamwidths_rad,
};
pub use progress::{NoProgress, Progress};
pub use rcs::{
    BoxRcs, LinkRcs, RCS_MAX_POINTS, RcsError, SlabCoefficients, SlabRequest, SphereRcs, box_rcs,
    link_rcs, slab_coefficients, sphere_rcs,
};
pub use recording::{Recording, RecordingError};
pub use replay::{ReplayError, ReplayRig, read_recording};
pub use rig::{
    Acquisition, Ending, IdealRig, PoseFeed, Pulse, PulsePose, PulseRecord, PulseStream,
    PulseTruth, Rig, RigError, SYNTH_CHUNK, StreamEnd, Synth, SynthStream, Telemetry,
    TelemetrySample, acquire, antennas, record,
};
pub use rng::{NamedRng, named_rng};
pub use scene::{
    AcquisitionSection, Algorithm, ArmSolver, BUILTIN_R17_URDF, Background, BoxObject,
    DEFAULT_ROUTE_SEGMENT_S, EncoderSide, ErrorsSection, HornModel, ImagingSection, ImagingWall,
    ImuSection, LinesKey, LinkObject, MAX_SENSOR_RATE_HZ, Material, Mode, ObjectKind,
    ObjectSection, ObjectTable, PointObject, Polarisation, ProfileKey, RadarSection, Scene,
    SceneError, SceneFile, SensorsSection, SphereObject, TargetSection, TransmissionModel,
    TwinCommand, TwinSection, VolumeSection,
};
