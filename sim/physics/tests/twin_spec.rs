//! Pins how a scene's `[sensors]` and `[twin]` settings reach the physics twin's spec.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use sim_core::Scene;
use std::path::Path;

const GOOD: &str = include_str!("../../../scenes/suitcase.toml");

#[test]
fn scene_sensor_and_twin_settings_reach_the_twin_spec() {
    let text = format!(
        "{GOOD}\n[sensors.encoders]\ncounts_per_rev = 4096.0\nlatency_s = 0.002\n[twin]\ntrigger_jitter_s = 1e-4\n"
    );
    let s = Scene::parse(Path::new("scenes/spec.toml"), &text).unwrap();
    let (_, robot) = sim_core::plan_scene_with_robot(&s).unwrap();
    let spec = sim_physics::TwinSpec::for_scene(&robot.unwrap().robot, &s).unwrap();
    assert!(
        spec.encoders
            .iter()
            .all(|e| e.counts_per_rev == 4096.0 && e.latency_s == 0.002)
    );
    assert_eq!(spec.trigger_jitter_s, 1e-4);
}
