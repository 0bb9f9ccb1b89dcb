//! Where the boresight points while the head moves: the acquisition modes over a planar
//! aperture.
//!
//! Every mode flies the same meander over the aperture plane `x = x_target − R`; they
//! differ in the boresight law:
//!
//! - **stripmap**: fixed along +x; a point is seen while it is inside the beam, over the
//!   angle Θ (the beamwidth), so `δ = λ_c / (2Θ)` (the paper's eqs. 4-5);
//! - **spotlight**: through the target centre from every head position; the point is seen
//!   over the whole angular aperture `Δθ = 2 atan(L / 2R)` of the line, and
//!   `δ = λ_c / (4 sin(Δθ/2))` (Carrara, Goodman & Majewski, *Spotlight Synthetic Aperture
//!   Radar*, 1995, eq. 2.37; facts.md);
//! - **sliding** (sliding spotlight): through a pivot `ρ > R` beyond the aperture plane on
//!   the line through the target centre. The beam's centre crosses the target plane at
//!   `(1 − R/ρ)` of the head's speed, so a point stays in the beam while the head covers
//!   `ρ/(ρ − R)` times the stripmap's illuminated length: `Δθ = Θ ρ/(ρ − R)` (Mittermayer,
//!   Lord & Börner, "Sliding spotlight SAR processing for TerraSAR-X", EUSAR 2003, the
//!   footprint-velocity factor), and an aperture of `(D + 2 R tan(Θ/2)) ρ/(ρ − R)` gives
//!   every point of the target extent D that angle. ρ → ∞ is stripmap, ρ = R spotlight.
//!
//! Two modes leave the plane (the paper's future work, "non-linear trajectories around a
//! target"): the head flies horizontal arcs of radius R about the vertical axis through the
//! target centre, its boresight level and on the axis:
//!
//! - **arc**: one arc at the target centre's height; the target is seen over the arc's
//!   span Δφ, `δ = λ_c / (4 sin(Δφ/2))` across (the spotlight rule, exact for a circle);
//! - **cylinder**: arcs at several heights, a vertical Nyquist pitch apart, for 3-D imaging;
//!   vertically the beam stays level, so the height resolution follows stripmap's rule.
//!
//! Along an arc the sampling rule is one of angle: a point at distance ρ from the axis
//! changes its two-way path by at most `2 R ρ / (R − ρ)` per radian of φ, so pulses must be
//! at most `Δφ = λ_min (R − ρ) / (4 R ρ)` apart ([`crate::rules::arc_nyquist_spacing_m`]:
//! the circular-SAR rule `λ_min / 4ρ` of Soumekh, *Synthetic Aperture Radar Signal
//! Processing*, 1999, §5, with the near-field factor).
//!
//! The head frame follows [`R_W_upright`]: the baseline stays horizontal while the
//! boresight turns, rolled by the polarisation's head roll about the boresight.

use crate::Vec3;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use serde::Serialize;

/// The acquisition mode: how the boresight is steered along the aperture.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Steering {
    /// Boresight fixed along +x.
    #[default]
    Stripmap,
    /// Boresight through the target centre.
    Spotlight,
    /// Boresight through a pivot beyond the target centre.
    Sliding {
        /// Distance ρ from the aperture plane to the pivot, along +x (m, > the standoff).
        pivot_range_m: f64,
    },
    /// One horizontal arc about the target's vertical axis, the boresight level on it.
    Arc,
    /// Horizontal arcs at several heights, the boresight level on the axis.
    Cylinder,
}

impl Steering {
    /// "stripmap", "spotlight" or "sliding".
    pub fn name(self) -> &'static str {
        match self {
            Steering::Stripmap => "stripmap",
            Steering::Spotlight => "spotlight",
            Steering::Sliding { .. } => "sliding",
            Steering::Arc => "arc",
            Steering::Cylinder => "cylinder",
        }
    }

    /// True for the modes that fly arcs about the target's axis.
    pub fn is_circular(self) -> bool {
        matches!(self, Steering::Arc | Steering::Cylinder)
    }
}

/// The head orientation `R_WH` of a boresight direction `boresight_W` (any length > 0)
/// rolled by `roll_rad` about it: `R = [d, y₀, z₀] · Rx(roll)` with `y₀ = ẑ × d / |ẑ × d|`
/// (the baseline horizontal) and `z₀ = d × y₀`; `y₀ = ŷ` when `d ∥ ẑ`. For `d = +x` this is
/// `Rx(roll)`.
pub fn R_W_upright(boresight_W: &Vec3, roll_rad: f64) -> UnitQuaternion<f64> {
    let d = boresight_W.normalize();
    let c = Vec3::z().cross(&d);
    let y0 = if c.norm() > 1e-9 {
        c.normalize()
    } else {
        Vec3::y()
    };
    let z0 = d.cross(&y0);
    let R0 = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[d, y0, z0]));
    UnitQuaternion::from_rotation_matrix(&R0)
        * UnitQuaternion::from_axis_angle(&Vec3::x_axis(), roll_rad)
}

/// The boresight law of a plan: a fixed direction, or through an aim point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pointing {
    /// The point every boresight passes through, in W (m); `None`: fixed along +x.
    pub aim_m: Option<[f64; 3]>,
    /// True when the aim point rises and falls with the head (the arc modes): the boresight
    /// stays level, on the vertical axis through `aim_m`.
    pub level: bool,
    /// Head roll about the boresight (rad).
    pub roll_rad: f64,
}

/// Steps of the finite differences of [`Pointing::omega_along`] (m).
const H_INNER_M: f64 = 1e-5;
const H_OUTER_M: f64 = 1e-4;

impl Pointing {
    /// The pointing of `steering` for an aperture at range `standoff_m` (m) in front of
    /// `target_center_W` (m, W).
    pub fn new(steering: Steering, target_center_W: &Vec3, standoff_m: f64, roll_rad: f64) -> Self {
        let aim = match steering {
            Steering::Stripmap => None,
            Steering::Spotlight => Some(*target_center_W),
            Steering::Sliding { pivot_range_m } => {
                Some(target_center_W + Vec3::x() * (pivot_range_m - standoff_m))
            }
            Steering::Arc | Steering::Cylinder => Some(*target_center_W),
        };
        Self {
            aim_m: aim.map(Into::into),
            level: steering.is_circular(),
            roll_rad,
        }
    }

    /// The boresight at head position `p_WH` (unit, W); +x for a head at the aim point
    /// itself (no plan puts it there: the aim lies beyond the aperture plane).
    pub fn boresight_W(&self, p_WH: &Vec3) -> Vec3 {
        match self.aim_m {
            None => Vec3::x(),
            Some(a) => {
                let mut a = Vec3::from(a);
                if self.level {
                    a.z = p_WH.z;
                }
                (a - p_WH).try_normalize(1e-12).unwrap_or_else(Vec3::x)
            }
        }
    }

    /// The head orientation at head position `p_WH` (m, W).
    pub fn R_WH(&self, p_WH: &Vec3) -> UnitQuaternion<f64> {
        R_W_upright(&self.boresight_W(p_WH), self.roll_rad)
    }

    /// `A(p) v`: the head's angular velocity in W (rad/s) when it moves at `v` (m/s) through
    /// `p`, a central difference `log(R(p + h v̂) R(p − h v̂)ᵀ) |v| / 2h` (steps of `h`
    /// whatever |v|: a half-turn's curvature vector is long).
    fn omega(&self, p: &Vec3, v: &Vec3) -> Vec3 {
        let n = v.norm();
        if n == 0.0 {
            return Vec3::zeros();
        }
        let (h, u) = (H_INNER_M, v / n);
        let dR = self.R_WH(&(p + u * h)) * self.R_WH(&(p - u * h)).inverse();
        dR.scaled_axis() * (n / (2.0 * h))
    }

    /// Along a path through `p` with unit tangent `t` and curvature vector `k` (W): the
    /// angular velocity per unit arc length `ω′ = A(p) t` (rad/m) and its derivative
    /// `ω″ = (∇_t A) t + A k` (rad/m²). Zero for a fixed boresight.
    pub fn omega_along(&self, p: &Vec3, t: &Vec3, k: &Vec3) -> (Vec3, Vec3) {
        if self.aim_m.is_none() {
            return (Vec3::zeros(), Vec3::zeros());
        }
        let e = H_OUTER_M;
        let w1 = self.omega(p, t);
        let grad = (self.omega(&(p + t * e), t) - self.omega(&(p - t * e), t)) / (2.0 * e);
        (w1, grad + self.omega(p, k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upright_is_roll_about_x_for_a_forward_boresight() {
        let R = R_W_upright(&Vec3::x(), 0.3);
        let e = R.angle_to(&UnitQuaternion::from_axis_angle(&Vec3::x_axis(), 0.3));
        assert!(e < 1e-15, "{e}");
    }

    #[test]
    fn spotlight_points_at_the_target_with_a_horizontal_baseline() {
        let c = Vec3::new(0.9, 0.1, 0.4);
        let p = Pointing::new(Steering::Spotlight, &c, 0.5, 0.0);
        let head = Vec3::new(0.4, -0.2, 0.55);
        let R = p.R_WH(&head);
        let d = R * Vec3::x();
        assert!((d - (c - head).normalize()).norm() < 1e-15);
        assert!((R * Vec3::y()).z.abs() < 1e-15, "baseline not horizontal");
        assert!((R * Vec3::z()).z > 0.0, "head upside down");
    }

    #[test]
    fn sliding_pivot_lies_beyond_the_target() {
        let c = Vec3::new(0.9, 0.0, 0.4);
        let p = Pointing::new(Steering::Sliding { pivot_range_m: 1.0 }, &c, 0.5, 0.0);
        assert_eq!(p.aim_m, Some([1.4, 0.0, 0.4]));
    }

    // ω′ against a plain central difference of R along a straight line, and ω″ against a
    // second difference of the rotation along a circle (where A k matters). The
    // tolerances scale with the difference steps: O(h²) truncation, O(ε/h) round-off.
    #[test]
    fn angular_rates_match_differences_of_the_rotation() {
        let c = Vec3::new(0.9, 0.0, 0.4);
        let p = Pointing::new(Steering::Spotlight, &c, 0.5, 0.2);
        let (r, w0) = (0.05, 0.7);
        let at = |s: f64| {
            let a = w0 + s / r;
            Vec3::new(0.4, r * a.cos(), 0.4 + r * a.sin())
        };
        let s = 0.0;
        let t = Vec3::new(0.0, -w0.sin(), w0.cos());
        let k = Vec3::new(0.0, -w0.cos(), -w0.sin()) / r;
        let (w1, w2) = p.omega_along(&at(s), &t, &k);
        let h = 1e-4;
        let rate =
            |s: f64| (p.R_WH(&at(s + h)) * p.R_WH(&at(s - h)).inverse()).scaled_axis() / (2.0 * h);
        let w1_ref = rate(s);
        assert!((w1 - w1_ref).norm() < 1e-6 * w1_ref.norm(), "{w1} {w1_ref}");
        let g = 1e-3;
        let w2_ref = (rate(s + g) - rate(s - g)) / (2.0 * g);
        assert!((w2 - w2_ref).norm() < 1e-4 * w2_ref.norm(), "{w2} {w2_ref}");
    }

    #[test]
    fn a_fixed_boresight_does_not_turn() {
        let p = Pointing::new(Steering::Stripmap, &Vec3::new(0.9, 0.0, 0.4), 0.5, 0.0);
        let (a, b) = p.omega_along(&Vec3::zeros(), &Vec3::y(), &Vec3::z());
        assert_eq!((a, b), (Vec3::zeros(), Vec3::zeros()));
    }
}
