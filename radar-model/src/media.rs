//! Dielectric media: Fresnel coefficients, slabs (walls, plastic shells) and refracted ray
//! paths through them.
//!
//! # Material
//! A non-magnetic dielectric of relative permittivity `ε_r` and loss tangent `tan δ` has
//! the complex index `n = sqrt(ε_r (1 − j tan δ))` (engineering convention `e^{+jωt}`, so
//! a wave `e^{−j k_0 n s}` decays as `e^{−k_0 |Im n| s}` along its path s).
//!
//! # Interfaces (Born & Wolf §1.5; Balanis, *Advanced Engineering Electromagnetics* §5.3)
//! From medium 1 to 2 at incidence angle θ_i, `cos θ_t = sqrt(1 − (n_1/n_2)² sin² θ_i)`:
//!
//! ```text
//! r_TE = (n_1 cos θ_i − n_2 cos θ_t) / (n_1 cos θ_i + n_2 cos θ_t),   t_TE = 1 + r_TE
//! r_TM = (n_2 cos θ_i − n_1 cos θ_t) / (n_2 cos θ_i + n_1 cos θ_t),   t_TM = (n_1/n_2)(1 + r_TM)
//! ```
//!
//! (TE: E perpendicular to the plane of incidence; TM: E in it.)
//!
//! # Slab of thickness d in air (Airy sum of all internal reflections)
//! With `r = r_12`, `δ = k_0 n d cos θ_t` the one-way phase thickness:
//!
//! ```text
//! R = r (1 − e^{−2jδ}) / (1 − r² e^{−2jδ}),     T = (1 − r²) e^{−jδ} / (1 − r² e^{−2jδ})
//! ```
//!
//! `T` is referred to the slab's faces; a ray through it is delayed by its optical path.
//! For a lossless slab `|R|² + |T|² = 1`; at `d = λ/(2n)` (normal incidence) it is a
//! half-wave window, `R = 0`.
//!
//! # Refracted path through a slab
//! From A in front of the slab (distance `h_1` from the front face) to B behind it (`h_3`
//! from the back face), laterally `ρ` apart: the incidence angle θ solves
//! `(h_1 + h_3) tan θ + d tan θ_t = ρ` with Snell's law `sin θ = n sin θ_t` (real part of
//! n; low-loss). The left side grows monotonically in θ: Newton's method from the
//! straight-line angle, safeguarded by bisection, converges in a few steps. Path:
//! `L_air = (h_1 + h_3) / cos θ`, `L_slab = d / cos θ_t`, delay `(L_air + n L_slab)/c`.

use crate::{Complex64, Vec3};

/// A homogeneous, non-magnetic dielectric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dielectric {
    /// Relative permittivity ε_r (≥ 1).
    pub permittivity: f64,
    /// Loss tangent tan δ (≥ 0).
    pub loss_tangent: f64,
}

impl Dielectric {
    /// Complex refractive index n = sqrt(ε_r (1 − j tan δ)).
    pub fn index(&self) -> Complex64 {
        Complex64::new(self.permittivity, -self.permittivity * self.loss_tangent).sqrt()
    }
}

/// Polarisation relative to the plane of incidence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanePolarisation {
    /// E perpendicular to the plane of incidence (s).
    Te,
    /// E in the plane of incidence (p).
    Tm,
}

/// Reflection and transmission amplitude coefficients of one interface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fresnel {
    /// TE reflection.
    pub r_te: Complex64,
    /// TM reflection.
    pub r_tm: Complex64,
    /// TE transmission.
    pub t_te: Complex64,
    /// TM transmission.
    pub t_tm: Complex64,
    /// cos θ_t in medium 2.
    pub cos_t: Complex64,
}

/// Fresnel coefficients from index `n1` to `n2` at incidence angle `theta_i` (rad).
pub fn fresnel(n1: Complex64, n2: Complex64, theta_i: f64) -> Fresnel {
    let ci = Complex64::new(theta_i.cos(), 0.0);
    let si = theta_i.sin();
    let one = Complex64::new(1.0, 0.0);
    let ratio = n1 / n2;
    let mut cos_t = (one - ratio * ratio * si * si).sqrt();
    // Branch with a decaying (or outgoing) transmitted wave for e^{+jωt}: Im(n2 cos θ_t) ≤ 0.
    if (n2 * cos_t).im > 0.0 {
        cos_t = -cos_t;
    }
    let r_te = (n1 * ci - n2 * cos_t) / (n1 * ci + n2 * cos_t);
    let r_tm = (n2 * ci - n1 * cos_t) / (n2 * ci + n1 * cos_t);
    Fresnel {
        r_te,
        r_tm,
        t_te: one + r_te,
        t_tm: ratio * (one + r_tm),
        cos_t,
    }
}

/// Reflection R and transmission T of a slab of `material`, thickness `d_m` (m), in air,
/// at frequency `f_hz` (Hz) and incidence angle `theta_i` (rad) (module docs).
pub fn slab(
    material: &Dielectric,
    d_m: f64,
    f_hz: f64,
    theta_i: f64,
    pol: PlanePolarisation,
) -> (Complex64, Complex64) {
    let n = material.index();
    let air = Complex64::new(1.0, 0.0);
    let fr = fresnel(air, n, theta_i);
    let r = match pol {
        PlanePolarisation::Te => fr.r_te,
        PlanePolarisation::Tm => fr.r_tm,
    };
    let k0 = std::f64::consts::TAU * f_hz / crate::SPEED_OF_LIGHT_MPS;
    let delta = n * fr.cos_t * (k0 * d_m);
    let j = Complex64::new(0.0, 1.0);
    let e1 = (-j * delta).exp();
    let e2 = e1 * e1;
    let one = Complex64::new(1.0, 0.0);
    let den = one - r * r * e2;
    (r * (one - e2) / den, (one - r * r) * e1 / den)
}

/// A ray path from A through a planar slab to B.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlabPath {
    /// Incidence angle in air (rad).
    pub theta_i: f64,
    /// Refraction angle in the slab (rad).
    pub theta_t: f64,
    /// Length in air (m).
    pub air_m: f64,
    /// Length inside the slab (m).
    pub slab_m: f64,
    /// Where the ray enters the slab (m).
    pub entry_W: Vec3,
    /// Where it leaves (m).
    pub exit_W: Vec3,
}

impl SlabPath {
    /// Optical path length `L_air + n' L_slab` (m) for the real index `n_real`.
    pub fn optical_length_m(&self, n_real: f64) -> f64 {
        self.air_m + n_real * self.slab_m
    }

    /// The refracted path from `a` to `b` through the slab whose front face passes through
    /// `p_front` with unit normal `normal` pointing toward `a`, of thickness `d_m` (m) and
    /// real index `n_real` (≥ 1). `None` unless `a` is in front of the slab and `b` behind.
    pub fn solve(
        a: &Vec3,
        b: &Vec3,
        p_front: &Vec3,
        normal: &Vec3,
        d_m: f64,
        n_real: f64,
    ) -> Option<Self> {
        let h1 = (a - p_front).dot(normal);
        let h3 = -(b - p_front).dot(normal) - d_m;
        if !(h1 > 0.0 && h3 >= 0.0 && d_m > 0.0 && n_real >= 1.0) {
            return None;
        }
        let lateral = (b - a) - normal * (b - a).dot(normal);
        let rho = lateral.norm();
        let u = if rho > 0.0 {
            lateral / rho
        } else {
            Vec3::zeros()
        };
        // Newton on p = sin θ (θ the angle in air) from the straight line's, kept inside a
        // bisection bracket: the lateral reach ρ(p) = H p / sqrt(1 - p²) + d q / sqrt(1 - q²),
        // q = p / n, H = h1 + h3, grows monotonically in p; only square roots per step.
        let hh = h1 + h3;
        let reach = |p: f64| {
            let q = p / n_real;
            hh * p / (1.0 - p * p).sqrt() + d_m * q / (1.0 - q * q).sqrt()
        };
        let (mut lo, mut hi) = (0.0, 1.0 - 1e-15);
        let mut p = rho / rho.hypot(hh + d_m);
        if rho > 0.0 {
            for _ in 0..60 {
                let f = reach(p) - rho;
                if f < 0.0 {
                    lo = p;
                } else {
                    hi = p;
                }
                let q = p / n_real;
                let (c2, ct2) = (1.0 - p * p, 1.0 - q * q);
                let df = hh / (c2 * c2.sqrt()) + d_m / (n_real * ct2 * ct2.sqrt());
                let mut next = p - f / df;
                if !(next > lo && next < hi) {
                    next = 0.5 * (lo + hi);
                }
                if (next - p).abs() < 1e-16 {
                    p = next;
                    break;
                }
                p = next;
            }
        } else {
            p = 0.0;
        }
        let q = p / n_real;
        let (cos_i, cos_t) = ((1.0 - p * p).sqrt(), (1.0 - q * q).sqrt());
        let entry = a - normal * h1 + u * (h1 * p / cos_i);
        let exit = entry - normal * d_m + u * (d_m * q / cos_t);
        Some(Self {
            theta_i: p.asin(),
            theta_t: q.asin(),
            air_m: hh / cos_i,
            slab_m: d_m / cos_t,
            entry_W: entry,
            exit_W: exit,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(x: f64) -> Complex64 {
        Complex64::new(x, 0.0)
    }

    #[test]
    fn normal_incidence_is_the_textbook_fresnel() {
        // (1 − n)/(1 + n) for both polarisations at normal incidence (Born & Wolf 1.5.21).
        let f = fresnel(c(1.0), c(2.0), 0.0);
        assert!((f.r_te - c(-1.0 / 3.0)).norm() < 1e-15);
        assert!(
            (f.r_tm - c(1.0 / 3.0)).norm() < 1e-15,
            "TM sign convention: {:?}",
            f.r_tm
        );
        assert!((f.t_te - c(2.0 / 3.0)).norm() < 1e-15);
    }

    #[test]
    fn brewster_angle_kills_tm_reflection() {
        let n = 2.5f64;
        let f = fresnel(c(1.0), c(n), n.atan());
        assert!(f.r_tm.norm() < 1e-12, "{:?}", f.r_tm);
        assert!(f.r_te.norm() > 0.3);
    }

    #[test]
    fn energy_is_conserved_at_a_lossless_interface() {
        // |r|² + (n2 cos θt)/(n1 cos θi) |t|² = 1 (TE).
        let (n1, n2) = (1.0, 1.7);
        for deg in [0.0, 20.0, 45.0, 70.0] {
            let th = f64::to_radians(deg);
            let f = fresnel(c(n1), c(n2), th);
            let e = f.r_te.norm_sqr() + (n2 * f.cos_t.re) / (n1 * th.cos()) * f.t_te.norm_sqr();
            assert!((e - 1.0).abs() < 1e-12, "{deg}°: {e}");
        }
    }

    #[test]
    fn slab_identities() {
        let m = Dielectric {
            permittivity: 4.0,
            loss_tangent: 0.0,
        };
        let f = 3e9;
        let lambda = crate::SPEED_OF_LIGHT_MPS / f;
        // Lossless: |R|² + |T|² = 1 at any thickness and angle.
        for (d, deg) in [(0.01, 0.0), (0.1, 30.0), (0.237, 60.0)] {
            for pol in [PlanePolarisation::Te, PlanePolarisation::Tm] {
                let (r, t) = slab(&m, d, f, f64::to_radians(deg), pol);
                assert!((r.norm_sqr() + t.norm_sqr() - 1.0).abs() < 1e-12);
            }
        }
        // Half-wave window: d = λ/(2n) reflects nothing at normal incidence.
        let (r, t) = slab(&m, lambda / 4.0, f, 0.0, PlanePolarisation::Te);
        assert!(r.norm() < 1e-12 && (t.norm() - 1.0).abs() < 1e-12);
        // Quarter-wave: the strongest reflection, 2r/(1+r²) with r = (1−n)/(1+n) = −1/3.
        let (r, _) = slab(&m, lambda / 8.0, f, 0.0, PlanePolarisation::Te);
        assert!((r.norm() - 0.6).abs() < 1e-12, "{}", r.norm());
        // Losses: a lossy slab transmits less.
        let lossy = Dielectric {
            loss_tangent: 0.1,
            ..m
        };
        let (_, tl) = slab(&lossy, 0.1, f, 0.0, PlanePolarisation::Te);
        assert!(tl.norm() < 0.9);
    }

    #[test]
    fn refracted_path_obeys_snell_and_arrives() {
        let a = Vec3::new(0.0, 0.0, 0.0);
        let b = Vec3::new(1.5, 0.4, 0.1);
        let p_front = Vec3::new(0.6, 0.0, 0.0);
        let normal = Vec3::new(-1.0, 0.0, 0.0);
        let (d, n) = (0.2, 2.4);
        let p = SlabPath::solve(&a, &b, &p_front, &normal, d, n).unwrap();
        assert!((p.theta_i.sin() - n * p.theta_t.sin()).abs() < 1e-12);
        // The last air leg runs from the exit point to b at the incidence angle.
        let leg = b - p.exit_W;
        let cos = leg.normalize().dot(&-normal);
        assert!(
            (cos - p.theta_i.cos()).abs() < 1e-9,
            "{cos} vs {}",
            p.theta_i.cos()
        );
        let total = (p.entry_W - a).norm() + (p.exit_W - p.entry_W).norm() + leg.norm();
        assert!((total - (p.air_m + p.slab_m)).abs() < 1e-9);
        // n = 1: the straight line.
        let s = SlabPath::solve(&a, &b, &p_front, &normal, d, 1.0).unwrap();
        assert!((s.air_m + s.slab_m - (b - a).norm()).abs() < 1e-9);
        // B in front of the slab: no path.
        assert!(SlabPath::solve(&a, &Vec3::new(0.3, 0.0, 0.0), &p_front, &normal, d, n).is_none());
    }
}
