//! # sim
//!
//! The twin's wiring: scene files ([`Scene`]), the [`Rig`] seam and its implementations
//! ([`IdealRig`]), the run pipeline ([`run`]), outputs, the visual log ([`visual`]), and the
//! `twin` command line.
//!
//! The only crate that knows both the planner and the radar model.
#![allow(non_snake_case)] // frame-named variables such as `p_WTx`, `R_WH`

pub mod arm;
pub mod bench;
pub mod estimation;
pub mod mc;
pub mod npy;
mod output;
mod pipeline;
pub mod plot;
mod progress;
pub mod radar_cmd;
pub mod raster;
mod rig;
mod rng;
mod scene;
pub mod sensors;
pub mod stepper;
pub mod twin;
pub mod visual;

pub use output::{MARKER, OutputError, Staging};
pub use pipeline::{
    ExecuteOptions, FormedImage, RigKind, RobotPlan, RunError, RunOptions, RunProducts, RunSummary,
    echo_model, execute, execute_planned, form_image, form_image_rma, form_scene_image,
    image_grids, image_metrics, imaging_slab, inject_phase_center_error, metric_objects,
    metrics_config, plan_scene, plan_scene_with_robot, pretty, robot_plan, run, stage_outputs,
    stripmap_request, voxel_m, write_image_png, write_outputs,
};
pub use radar_cmd::{RcsError, SphereRcs, sphere_rcs};
pub use rig::{
    Acquisition, IdealRig, PulseRecord, PulseTruth, Rig, RigError, Telemetry, TelemetrySample,
    antennas,
};
pub use rng::named_rng;
pub use scene::{
    AcquisitionSection, Algorithm, BoxObject, ErrorsSection, ImagingSection, ImuSection,
    LinkObject, Material, Mode, ObjectKind, ObjectSection, ObjectTable, PointObject, Polarisation,
    RadarSection, Scene, SceneError, SceneFile, SensorsSection, SphereObject, TargetSection,
    TwinSection, VolumeSection,
};
