//! # sim-viz
//!
//! Pictures of a run, from its products: the visual log as a Rerun recording (`run.rrd`,
//! a spawned or connected viewer; [`visual`]), image PNGs in dB with axes in metres, a
//! colour bar and object markers ([`png`]), and the line plots of studies ([`plot`]).
//! Nothing here computes what a run measures.
#![allow(non_snake_case)] // frame-named variables such as `p_WTx`, `R_WH`

pub mod plot;
pub mod png;
pub mod raster;
pub mod visual;

pub use png::{PNG_DYNAMIC_RANGE_DB, stage_pngs, write_image_png};
