//! Pins through-the-wall imaging end to end: a point behind a 5 cm concrete-like wall
//! (ε_r = 4) images at its true place with wall-aware backprojection (the wall's optical
//! path (n − 1) d = 5 cm would otherwise push it back), by range migration as well, and
//! scene files refuse bad walls.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

fn wall_scene(extra: &str) -> String {
    common::scene_toml(
        "wall",
        [0.1, 0.1],
        "permittivity = 1.0",
        &format!(
            r#"[[objects]]
kind = "wall"
name = "wall"
center_m = [0.575, 0.0, 0.40]
size_m = [0.05, 2.0, 2.0]
permittivity = 4.0
{extra}

[[objects]]
kind = "point"
name = "p"
center_m = [0.85, 0.01, 0.40]
rcs_m2 = 0.01"#
        ),
        r#"window = "hann"
voxel_m = 0.002
[imaging.volume]
center_m = [0.85, 0.01, 0.40]
size_m = [0.06, 0.06, 0.06]"#,
    )
}

#[test]
fn a_point_behind_a_wall_images_at_its_place() {
    point_behind_the_wall("backprojection");
}

/// Range migration removes the wall's delay as seen at the target centre (sim's
/// form_image_rma): exact for the point there.
#[test]
fn range_migration_images_a_point_behind_a_wall_at_its_place() {
    point_behind_the_wall("rma");
}

fn point_behind_the_wall(algorithm: &str) {
    let scene = wall_scene("").replace(
        "algorithm = \"backprojection\"",
        &format!("algorithm = \"{algorithm}\""),
    );
    let (m, plan, _) = common::image_scene(&scene);
    let o = &m.objects[0];
    let err = o.position_error_m.unwrap();
    let quarter = 0.25 * plan.cross_range_resolution_m[0];
    assert!(err < quarter, "position error {err} m behind the wall");
    // Range focus within a quarter of the range resolution: without the wall-aware delays
    // it would sit (n − 1) d = 5 cm deeper.
    let peak_x = o.peak_m.unwrap()[0];
    assert!(
        (peak_x - 0.85).abs() < 0.25 * plan.range_resolution_m,
        "peak at x = {peak_x}"
    );
}

#[test]
fn bad_walls_are_refused() {
    use std::path::Path;
    let parse = |t: &str| sim_core::Scene::parse(Path::new("w.toml"), t);
    let e = parse(&wall_scene("").replace("permittivity = 4.0", "permittivity = 0.5")).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("objects[0].permittivity"));
    let e = parse(&wall_scene("loss_tangent = -0.1")).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("objects[0].loss_tangent"));
    let e = parse(&wall_scene("radius_m = 0.1")).unwrap_err();
    assert!(e.to_string().contains("a wall takes no `radius_m`"), "{e}");
}

#[test]
fn a_plastic_shell_is_seen_through_its_front_wall() {
    // The suitcase's lid (3 mm polycarbonate) delays and attenuates the rays to what is
    // inside; its face echo stays the box's, so the derived wall does not reflect.
    let text = std::fs::read_to_string(common::repo().join("scenes/suitcase.toml")).unwrap();
    let s = sim_core::Scene::parse(std::path::Path::new("suitcase.toml"), &text).unwrap();
    let walls = s.walls();
    assert_eq!(walls.len(), 1);
    let w = &walls[0];
    assert_eq!(w.name, "shell");
    assert!(!w.reflects);
    assert!((w.thickness_m - 0.003).abs() < 1e-12);
    assert!((w.x_front_m - 0.73).abs() < 1e-12);
    let slab = sim_core::imaging_slab(&s).unwrap();
    assert!((slab.relative_permittivity - 2.8).abs() < 1e-12);
}

/// With a wall and a plastic shell in the scene, the imager compensates the one that
/// delays most ((n − 1) d: 5 cm for the wall, 2 mm for a 3 mm ε_r = 2.8 shell), whatever
/// their order in the file.
#[test]
fn the_imager_compensates_the_wall_that_delays_most() {
    use std::path::Path;
    let shell = r#"[[objects]]
kind = "box"
name = "shell"
center_m = [0.85, 0.0, 0.40]
size_m = [0.1, 0.3, 0.3]
material = "plastic"
permittivity = 2.8
wall_thickness_m = 0.003

"#;
    let text = wall_scene("").replacen("[[objects]]", &format!("{shell}[[objects]]"), 1);
    let scene = sim_core::Scene::parse(Path::new("w.toml"), &text).unwrap();
    assert_eq!(
        scene.walls().len(),
        2,
        "the wall and the shell's front wall"
    );
    let slab = sim_core::imaging_slab(&scene).unwrap();
    assert_eq!(slab.thickness_m, 0.05);
    assert_eq!(slab.relative_permittivity, 4.0);
}
