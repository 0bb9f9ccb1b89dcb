//! # sim-hw
//!
//! The hardware side of the [`Rig`](sim_core::Rig) seam, with no physics engine in its
//! tree: the ST Robotics R17 over RoboForth ([`roboforth`]: the subset of words the
//! adapter speaks and the replies it parses; [`port`]: a serial line or a TCP socket;
//! [`controller`]: one exchange at a time with a timeout), its settings ([`config`],
//! `--r17-config`), the radar and head-IMU device protocols ([`wire`] frames,
//! [`devices`]: the `RadarDevice` and `ImuDevice` traits and their TCP clients), and the
//! rig that flies a checked plan on the arm and streams its pulses ([`r17`]).
//!
//! Modules, bottom up: `roboforth`, `wire`, `config` → `port` → `controller`, `devices`
//! → `r17`. The virtual R17 that answers all three protocols from the physics twin lives
//! in `sim-physics` (it needs rapier); it uses [`roboforth`] and [`wire`] from here, so
//! the two sides cannot drift apart.
#![allow(non_snake_case)] // frame-named variables such as `p_WTx`, `R_WH`

pub mod config;
pub mod controller;
pub mod devices;
pub mod port;
pub mod r17;
pub mod roboforth;
pub mod wire;

pub use config::{ConfigError, R17Config};
pub use controller::{Controller, HwError};
pub use devices::{ImuDevice, RadarConfig, RadarDevice, Sweep, TcpImu, TcpRadar};
pub use port::{PortSpec, open_port};
pub use r17::{R17Rig, Route};
