//! Ray tracing of the scene's opaque objects with parry3d: which rays are shadowed.
//!
//! Every opaque object of a [`RadarScene`] becomes a parry3d shape in the world frame W:
//! a metal sphere a [`Ball`], a metal link a [`Capsule`] (the cylinder with its
//! hemispherical ends: the caps add at most one radius of shadow at the link's ends), a
//! metal or absorber box an axis-aligned [`Cuboid`]. Plastic boxes and walls do not
//! shadow: they are crossed (see [`crate::media`]). The shapes' bounding boxes go into a
//! parry3d [`Bvh`] so that a query costs `O(log n)` in the number of objects, not `O(n)`.
//!
//! # Shadow rule
//! The straight segment `a → b` (m), with length `L`, is blocked by a shape when it passes
//! deeper than `ε = 1 µm` into it: when it meets the shape shrunk by `ε` (ball and capsule
//! radii, cuboid half-extents less `ε`) somewhere in `(ε, L − ε)`. Touching or running
//! along a face, grazing a sphere, or ending on a surface (a scatterer resting on an
//! absorber face, a specular point on a box face) does not block. A sphere or link that
//! contains an end point, to within `ε`, is the scatterer itself and never blocks its own
//! rays. The chord is found from two solid ray casts, `a → b` and `b → a`: for a convex
//! shape the segment is inside exactly over `[t_in, L − t_out]`.
//!
//! Delays do not depend on this module: it only decides which contributions exist, from
//! the same geometry at every pulse, so it cannot make delays jitter across the aperture.

use crate::{RadarScene, Scatterer, Vec3};
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry3d_f64::query::Ray;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Shape};

/// Length tolerance of the shadow rule (m).
const EPS_M: f64 = 1e-6;

#[derive(Debug, Clone)]
enum OccluderShape {
    Ball(Ball),
    Capsule(Capsule),
    Cuboid(Cuboid),
}

#[derive(Debug, Clone)]
struct Occluder {
    pose: Pose,
    shape: OccluderShape,
    /// A scatterer whose own rays start or end on it (spheres, links): never blocks a
    /// segment with an end point on or in it.
    is_scatterer: bool,
}

impl Occluder {
    fn shape(&self) -> &dyn Shape {
        match &self.shape {
            OccluderShape::Ball(s) => s,
            OccluderShape::Capsule(s) => s,
            OccluderShape::Cuboid(s) => s,
        }
    }

    /// Distance from `p` to the object's surface (m): 0 inside. (The stored shape is
    /// shrunk by [`EPS_M`].)
    fn distance_to(&self, p: Vector) -> f64 {
        (self.shape().distance_to_point(&self.pose, p, true) - EPS_M).max(0.0)
    }

    /// True if the segment a → b (length `len` > 0, m) passes deeper than [`EPS_M`] into
    /// the object (module docs).
    fn blocks(&self, a: Vector, b: Vector, len: f64) -> bool {
        if self.is_scatterer && (self.distance_to(a) <= EPS_M || self.distance_to(b) <= EPS_M) {
            return false;
        }
        let shape = self.shape();
        let fwd = Ray::new(a, b - a);
        let Some(t_in) = shape.cast_ray(&self.pose, &fwd, 1.0, true) else {
            return false;
        };
        let back = Ray::new(b, a - b);
        let Some(t_out) = shape.cast_ray(&self.pose, &back, 1.0, true) else {
            return false;
        };
        let eps = EPS_M / len;
        let (s0, s1) = (t_in.max(eps), (1.0 - t_out).min(1.0 - eps));
        s1 > s0
    }
}

fn v(p: &Vec3) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// The opaque objects of a scene as parry3d shapes in a bounding-volume hierarchy (see the
/// module docs). Build once per scene geometry and query many rays.
#[derive(Debug, Clone)]
pub struct Occluders {
    occluders: Vec<Occluder>,
    bvh: Bvh,
}

impl Occluders {
    /// The opaque objects of `scene`: metal spheres and links, metal and absorber boxes.
    /// Objects thinner than 2 µm cannot be entered deeper than 1 µm and do not shadow.
    pub fn new(scene: &RadarScene) -> Self {
        let shrink = |x: f64| (x - EPS_M).max(0.0);
        let mut occluders = Vec::new();
        for o in &scene.objects {
            let occ = match o {
                Scatterer::Sphere {
                    center_W, radius_m, ..
                } => Occluder {
                    pose: Pose::from_translation(v(center_W)),
                    shape: OccluderShape::Ball(Ball::new(shrink(*radius_m))),
                    is_scatterer: true,
                },
                Scatterer::Link {
                    from_W,
                    to_W,
                    radius_m,
                    ..
                } => Occluder {
                    pose: Pose::IDENTITY,
                    shape: OccluderShape::Capsule(Capsule::new(
                        v(from_W),
                        v(to_W),
                        shrink(*radius_m),
                    )),
                    is_scatterer: true,
                },
                Scatterer::Box {
                    center_W,
                    size_m,
                    material,
                    ..
                } if material.is_opaque() => Occluder {
                    pose: Pose::from_translation(v(center_W)),
                    shape: OccluderShape::Cuboid(Cuboid::new(v(&(0.5 * size_m).map(shrink)))),
                    is_scatterer: false,
                },
                Scatterer::Box { .. } | Scatterer::Point { .. } => continue,
            };
            occluders.push(occ);
        }
        let leaves: Vec<Aabb> = occluders
            .iter()
            .map(|o| o.shape().compute_aabb(&o.pose))
            .collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::default(), &leaves);
        Self { occluders, bvh }
    }

    /// Number of opaque objects.
    pub fn len(&self) -> usize {
        self.occluders.len()
    }

    /// True when nothing in the scene shadows.
    pub fn is_empty(&self) -> bool {
        self.occluders.is_empty()
    }

    /// True if the straight segment from `a_W` to `b_W` (m) passes through no opaque
    /// object (the shadow rule of the module docs).
    pub fn line_of_sight(&self, a_W: &Vec3, b_W: &Vec3) -> bool {
        let len = (b_W - a_W).norm();
        if self.occluders.is_empty() || len.is_nan() || len <= EPS_M {
            return true;
        }
        let (a, b) = (v(a_W), v(b_W));
        let ray = Ray::new(a, b - a);
        // The BVH prunes by bounding box; a leaf answers 0 when its shape blocks, which
        // ends the search at once (nothing can be closer than 0).
        let hit = self.bvh.cast_ray(&ray, 1.0, |leaf, _| {
            let o = self.occluders.get(leaf as usize)?;
            o.blocks(a, b, len).then_some(0.0)
        });
        hit.is_none()
    }

    /// The objects that block `a_W → b_W`, by a linear scan without the hierarchy.
    #[cfg(test)]
    pub(crate) fn blockers(&self, a_W: &Vec3, b_W: &Vec3) -> Vec<usize> {
        let len = (b_W - a_W).norm();
        (0..self.occluders.len())
            .filter(|&i| self.occluders[i].blocks(v(a_W), v(b_W), len))
            .collect()
    }
}

// Line of sight lives with the tracer, so the scene model does not know it.
impl RadarScene {
    /// True if the straight segment from `a` to `b` (m) passes through no opaque object:
    /// metal or absorber boxes, metal spheres and metal links (rays are shadowed by what
    /// stands in front). Touching a surface does not block, and a sphere or link that
    /// contains an end point is the scatterer itself, not an obstacle. Traced with parry3d
    /// ([`Occluders`]); build those once when asking many rays of one scene.
    pub fn line_of_sight(&self, a: &Vec3, b: &Vec3) -> bool {
        Occluders::new(self).line_of_sight(a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BoxMaterial;

    fn sphere(c: [f64; 3], r: f64) -> Scatterer {
        Scatterer::Sphere {
            name: "s".into(),
            center_W: Vec3::from(c),
            radius_m: r,
        }
    }

    fn scene(objects: Vec<Scatterer>) -> Occluders {
        Occluders::new(&RadarScene {
            objects,
            ..Default::default()
        })
    }

    #[test]
    fn sphere_in_front_shadows_what_is_behind() {
        let o = scene(vec![sphere([0.5, 0.0, 0.0], 0.02)]);
        let (a, b) = (Vec3::zeros(), Vec3::new(1.0, 0.0, 0.0));
        assert!(!o.line_of_sight(&a, &b));
        // Passing 1 mm beside it.
        assert!(o.line_of_sight(&a, &Vec3::new(1.0, 0.042, 0.0)));
        // A ray ending on the sphere's own surface is its own echo.
        assert!(o.line_of_sight(&a, &Vec3::new(0.48, 0.0, 0.0)));
    }

    #[test]
    fn absorber_face_does_not_hide_what_rests_on_it() {
        let o = scene(vec![Scatterer::Box {
            name: "absorber".into(),
            center_W: Vec3::new(0.6, 0.0, 0.0),
            size_m: Vec3::new(0.2, 0.4, 0.4),
            material: BoxMaterial::Absorber {
                reflectivity_db: -30.0,
            },
        }]);
        let a = Vec3::zeros();
        // A point on the front face (x = 0.5) is seen; one 1 cm inside is not.
        assert!(o.line_of_sight(&a, &Vec3::new(0.5, 0.05, 0.0)));
        assert!(!o.line_of_sight(&a, &Vec3::new(0.51, 0.05, 0.0)));
        // Grazing along the top face does not block.
        assert!(o.line_of_sight(&Vec3::new(0.4, 0.0, 0.2), &Vec3::new(0.8, 0.0, 0.2)));
    }

    #[test]
    fn plastic_boxes_and_points_do_not_shadow() {
        let o = scene(vec![
            Scatterer::Box {
                name: "shell".into(),
                center_W: Vec3::new(0.5, 0.0, 0.0),
                size_m: Vec3::new(0.2, 0.2, 0.2),
                material: BoxMaterial::Dielectric {
                    permittivity: 2.8,
                    loss_tangent: 0.0,
                    wall_thickness_m: None,
                },
            },
            Scatterer::Point {
                name: "p".into(),
                p_W: Vec3::new(0.3, 0.0, 0.0),
                rcs_m2: 1.0,
            },
        ]);
        assert!(o.is_empty());
        assert!(o.line_of_sight(&Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0)));
    }
}
