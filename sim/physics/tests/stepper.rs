//! Pins the stepper drive model: it follows step pulses with the lag the torque law gives,
//! and when overloaded beyond its pull-out torque it misses steps, which the joint encoder
//! shows as a deficit of whole electrical cycles (4 full steps).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use sim_core::named_rng;
use sim_core::sensors::encoder::{Encoder, EncoderSpec};
use sim_physics::stepper::{Stepper, StepperSpec};

fn spec() -> StepperSpec {
    StepperSpec {
        full_steps_per_rev: 200,
        microsteps: 8,
        gear_ratio: 30.0,
        holding_torque_nm: 0.5,
        corner_speed_radps: 60.0,
        detent_torque_nm: 0.02,
        rotor_inertia_kgm2: 8e-6,
        damping_nms: 2e-4,
    }
}

/// Drive a joint at constant speed `w` (rad/s) for `t` s against a load torque, reading an
/// encoder of 2^16 counts per joint revolution at 1 kHz. Returns (commanded, encoder) angles.
fn run(load_nm: f64, w: f64, t: f64) -> (f64, f64, Stepper) {
    let mut m = Stepper::new(spec(), 0.0);
    let mut enc = Encoder::new(EncoderSpec {
        counts_per_rev: 65536.0,
        noise_counts: 0.0,
        latency_s: 0.0,
    });
    let mut rng = named_rng(0, "encoder", 0);
    let dt = 1e-3;
    let n = (t / dt) as usize;
    for k in 0..n {
        let time = k as f64 * dt;
        m.pulse_toward(w * time, 1_000);
        m.advance(dt, load_nm, 0.02);
        assert!(m.is_finite());
        enc.record(time + dt, m.joint_angle_rad());
    }
    let q_enc = enc.to_rad(enc.read(t, &mut rng).unwrap());
    (m.commanded_joint_angle_rad(), q_enc, m)
}

#[test]
fn tracks_within_a_step_under_light_load() {
    let (cmd, enc, m) = run(-2.0, 0.2, 3.0);
    // Lag below a quarter of an electrical cycle at the joint (the torque-law bound).
    let cycle = 4.0 * std::f64::consts::TAU / (200.0 * m.spec().gear_ratio);
    assert!((cmd - enc).abs() < 0.25 * cycle, "lag {} rad", cmd - enc);
}

#[test]
fn overload_misses_steps_and_the_encoder_shows_it() {
    // Pull-out at the joint: G T_h = 15 N·m at rest; a 25 N·m load the drive cannot hold.
    let (cmd, enc, m) = run(-25.0, 0.2, 1.0);
    let cycle = 4.0 * std::f64::consts::TAU / (200.0 * m.spec().gear_ratio);
    let deficit = cmd - enc;
    assert!(
        deficit > 2.0 * cycle,
        "deficit {deficit} rad: no steps lost"
    );
    // The rotor ends at rest near an equilibrium only if it can; here it is dragged back:
    // the step count says one thing, the encoder another.
    assert!(m.commanded_joint_angle_rad() > 0.19);
}
