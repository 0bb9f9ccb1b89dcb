//! # radar-model
//!
//! The UWB radar forward model and imagers of twin. It knows antenna poses and scene
//! geometry, never robots, rapier or rerun.
//!
//! Data flow: [`Waveform`] (the chirp, as dechirped samples over the band) +
//! [`HornPattern`] + [`RadarScene`] → [`EchoModel::echo`] (one raw echo per pulse) →
//! [`RangeCompressor`] → [`backproject`] onto a [`Grid`] → [`Image`] (and its complex values)
//! → [`metrics::evaluate`] / [`metrics::evaluate_complex`] / [`metrics::evaluate_with`].
//! [`range_migration`] is the frequency-domain (omega-k) imager for a full regular planar
//! aperture, a cross-check and fast path.
//!
//! Units are SI throughout: metres, seconds, hertz, radians; amplitudes are voltage ratios
//! (the square root of received over transmitted power). Frames follow Drake's notation:
//! `p_WA` is point A in the world frame W, `R_WA` the rotation of frame A in W.
#![allow(non_snake_case)] // frame-named variables such as `p_WTx`, `R_WH`

mod antenna;
mod backprojection;
pub mod cylinder;
mod echo;
mod error;
pub mod fresnel_integrals;
mod grid;
mod lone;
pub mod media;
pub mod metrics;
pub mod mie;
mod multipath;
mod noise;
mod raycast;
pub mod receiver;
mod rma;
mod scene;
mod waveform;

pub use antenna::{Antenna, Aperture, ApertureError, CrossPolar, HornPattern};
pub use backprojection::{
    BackprojectionPulse, RunningBackprojection, SIMD_CAP_VAR, Slab, backproject,
    backproject_reference, backproject_reference_voxels, backproject_reference_voxels_through,
    backproject_through, backproject_voxels, backproject_voxels_through, backprojection_simd,
    poly_sin_cos,
};
pub use echo::{
    EchoModel, NoiseSpec, SPHERE_RAY_MIN_KA, sphere_creeping_factor, sphere_model_normalised,
    sphere_specular_factor,
};
pub use error::RadarError;
pub use grid::{Grid, GridAxis, Image, WorldAxis};
pub use lone::{
    box_backscatter_model, link_backscatter_model, sphere_backscatter_model, sphere_rcs_m2,
};
pub use noise::{complex_gaussian, standard_normal};
pub use raycast::Occluders;
pub use receiver::{Adc, PhaseChain, PhaseNoise, ReceiverSpec};
pub use rma::{
    ComplexImage, PlanarAperture, RmaOptions, motion_compensate, range_migration,
    range_migration_rows, resample_onto,
};
pub use scene::{Bounces, BoxMaterial, FaceOptics, RadarScene, Reference, Scatterer, Wall};
pub use waveform::{RangeCompressor, RangeProfile, Waveform, Window};

/// Complex sample type of echoes and images (f32 storage, as written to `.npy`).
pub type Complex32 = rustfft::num_complex::Complex<f32>;
/// Complex type used for phase-exact arithmetic.
pub type Complex64 = rustfft::num_complex::Complex<f64>;
/// 3-vector in metres (f64).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Speed of light in vacuum, c (m/s), exact by the SI definition.
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
