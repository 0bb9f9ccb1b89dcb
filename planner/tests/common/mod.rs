//! Shared requests of the planner's contract tests.
#![allow(dead_code)]

use nalgebra::Vector3;
use planner::{Profile, SarSpec, Steering, StripmapRequest};

/// scenes/suitcase.toml: 8 GHz, 4 GHz, PRF 12 Hz, 20° horns, target [0.845, 0, 0.40] of
/// 0.40 x 0.30 m at R = 0.5 m, 2 s ramps, default speed and aperture.
pub fn suitcase_request(head_roll_rad: f64) -> StripmapRequest {
    StripmapRequest {
        sar: SarSpec {
            center_frequency_hz: 8e9,
            bandwidth_hz: 4e9,
            prf_hz: 12.0,
            beamwidth_rad: [20f64.to_radians(); 2],
        },
        target_center_W: Vector3::new(0.845, 0.0, 0.40),
        target_size_m: [0.40, 0.30],
        standoff_m: 0.5,
        speed_mps: None,
        accel_time_s: 2.0,
        aperture_m: None,
        permittivity: 1.0,
        head_roll_rad,
        profile: Profile::Trapezoid,
        lines: None,
        steering: Steering::Stripmap,
        spacing_floor_db: None,
    }
}
