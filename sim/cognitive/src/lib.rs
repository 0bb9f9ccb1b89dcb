//! The cognitive loop of the source paper (Brüggenwirth & Rial, *Robotic Control for
//! Cognitive UWB Radar*): Rasmussen's three layers around the streaming rig.
//!
//! - [`skill`]: the running image of a scan, range profiles, cheap measures on them;
//! - [`rule`]: detectors that turn an image into cues with positions and confidence
//!   (CFAR peaks), the scan's mean echo into a wall cue (depth, permittivity,
//!   thickness, loss), two co-polar images into a polarimetric cue (HH/VV);
//! - [`knowledge`]: the policy that turns cues into the next plan (a coarse survey, then a
//!   local scan per patch of cues, within a time budget and toward a resolution goal);
//! - [`adaptive`]: the loop that flies the plans on rigs the caller builds and records
//!   every decision (`decisions.json`).
//!
//! Files import one way: `skill` → `rule` → `knowledge` → `adaptive`.

#![allow(non_snake_case)] // Drake-style frame names: p_W (a point in the world frame W)

pub mod adaptive;
pub mod knowledge;
pub mod rule;
pub mod skill;

pub use adaptive::{
    Action, AdaptiveError, AdaptiveOptions, AdaptiveRun, Decision, Decisions, Detection,
    NoObserver, ObjectResult, Observer, RigFactory, Scan, final_objects, run_adaptive,
};
pub use knowledge::{LocalScan, Policy, PolicyOptions, WallSampling};
pub use rule::polarimetric::{PolarimetricCue, PolarimetricOptions, Shape, polarimetric_cue};
pub use rule::wall::{WallCue, WallOptions, wall_cue};
pub use rule::{CfarOptions, Cue, CueKind, cfar_peaks};
