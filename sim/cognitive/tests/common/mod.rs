//! Helpers shared by the sim-cognitive contract tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

/// `scene`'s plan flown on the ideal rig, seed 3, imaged and measured.
pub fn fly_ideal(scene: &sim_core::Scene) -> sim_core::RunProducts {
    let (plan, robot) = sim_core::plan_scene_with_robot(scene).unwrap();
    let mut rig = sim_core::IdealRig::for_scene(scene, &plan, 3).unwrap();
    sim_core::execute_planned(
        scene,
        plan,
        robot,
        &mut rig,
        sim_core::ExecuteOptions {
            seed: 3,
            progress: &sim_core::NoProgress,
            live: None,
            stop_after_s: None,
        },
    )
    .unwrap()
}
