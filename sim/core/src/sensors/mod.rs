//! Sensors of the twin: joint encoders, the IMU on the radar head, and the Allan deviation
//! used to check noise models.

pub mod allan;
pub mod encoder;
pub mod imu;
