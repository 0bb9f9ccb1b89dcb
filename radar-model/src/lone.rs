//! One object alone in free space, far away: its monostatic backscatter computed by the
//! scene code itself, for checking the model against other codes (`twin radar rcs`, exact
//! series, full-wave solvers).
//!
//! Every figure here is an [`EchoModel`] with the object alone on the boresight of a
//! monostatic pair of 20° Gaussian horns at the origin, divided by the echo of a 1 m² point
//! at a reference point of the object: the object's complex `s = sqrt(σ)` (m, `σ = |s|²`,
//! `e^{+jωt}`) with the phase of the scattering itself. The line of sight may be turned by
//! an aspect angle `θ` about the world's y axis, away from the object's broadside (a link
//! along z) or face normal (a box's −x face): the pair looks along
//! `d = (cos θ, 0, sin θ)`. The two polarisations are then
//! - V: E in the plane of incidence (the x–z plane), `e = (−sin θ, 0, cos θ)`: along a link
//!   (TM), across a box face's edges parallel to y;
//! - H: E along y, normal to the plane of incidence: across a link (TE), along those edges.

use crate::antenna::{Antenna, HornPattern};
use crate::echo::EchoModel;
use crate::scene::{BoxMaterial, RadarScene, Scatterer};
use crate::{Complex64, RadarError, SPEED_OF_LIGHT_MPS, Vec3, Waveform};
use nalgebra::UnitQuaternion;

/// The model's far-field monostatic backscatter amplitude `s` (m, `σ = |s|²`, phase
/// referenced to the centre, `e^{+jωt}`) of a metal sphere of radius `radius_m` (m) at
/// each frequency of `waveform`, computed by the scene code itself: an [`EchoModel`] with
/// the sphere alone at range `R = max(10⁶ a, 1 m)` on the boresight of a monostatic pair,
/// divided by the echo of a 1 m² point at the sphere's centre. The finite range biases σ
/// by the near-field factor `(R / (R - a))² - 1 ≤ 2e-6`.
pub fn sphere_backscatter_model(
    radius_m: f64,
    waveform: &Waveform,
) -> Result<Vec<Complex64>, RadarError> {
    RadarError::require_positive("radius_m", radius_m)?;
    let c = Vec3::new((1e6 * radius_m).max(1.0), 0.0, 0.0);
    let sphere = Scatterer::Sphere {
        name: "sphere".into(),
        center_W: c,
        radius_m,
    };
    let look = Look::at_aspect(0.0);
    look.backscatter(waveform, sphere, &c, Vec3::z(), "sphere backscatter")
}

/// The model's far-field monostatic RCS σ (m²) of a metal sphere of radius `radius_m` (m)
/// at each frequency of `waveform`: `|s|²` of [`sphere_backscatter_model`], the same code
/// path as scenes.
pub fn sphere_rcs_m2(radius_m: f64, waveform: &Waveform) -> Result<Vec<f64>, RadarError> {
    Ok(sphere_backscatter_model(radius_m, waveform)?
        .iter()
        .map(|s| s.norm_sqr())
        .collect())
}

/// The model's far-field backscatter of a metal link (rod of radius `radius_m`, length
/// `length_m`, m, along z) seen `aspect_rad` (rad, |θ| < π/2) off broadside, at each
/// frequency of `waveform`, as complex `sqrt(σ)` (m) with E in the plane of the rod and the
/// line of sight (`[0]`, V, TM: along the rod at broadside) and across it (`[1]`, H, TE):
/// the echo of the rod alone, computed by the code that scenes use, over that of a 1 m²
/// point at the rod's front surface on the line of sight (so the phase is the scattering's
/// own). Far field: the rod is `200 L² / λ_min` away, where the quadratic phase over it is
/// below 0.004 rad. At broadside `|s|² = σ_2D 2 L² / λ`.
pub fn link_backscatter_model(
    radius_m: f64,
    length_m: f64,
    aspect_rad: f64,
    waveform: &Waveform,
) -> Result<[Vec<Complex64>; 2], RadarError> {
    for (name, value) in [("radius_m", radius_m), ("length_m", length_m)] {
        RadarError::require_positive(name, value)?;
    }
    let look = Look::checked(aspect_rad)?;
    let c = look.d_W * far_range_m(length_m, waveform).max(1e3 * radius_m);
    let rod = Scatterer::Link {
        name: "link".into(),
        from_W: c - Vec3::z() * (0.5 * length_m),
        to_W: c + Vec3::z() * (0.5 * length_m),
        radius_m,
    };
    let front = c - look.d_W * radius_m;
    look.pair(waveform, rod, &front, "link backscatter")
}

/// The model's far-field backscatter of a metal box of edges `size_m` (m, along world x, y,
/// z) seen on its −x face, `aspect_rad` (rad, |θ| < π/2) off the face's normal in the x–z
/// plane, at each frequency of `waveform`, as complex `sqrt(σ)` (m) for V (`[0]`) and H
/// (`[1]`, see the module docs), over a 1 m² point at the box's centre. Far field: the box
/// is `200 D² / λ_min` away, `D` its longest edge. A thin box is a plate.
pub fn box_backscatter_model(
    size_m: Vec3,
    aspect_rad: f64,
    waveform: &Waveform,
) -> Result<[Vec<Complex64>; 2], RadarError> {
    for (name, value) in [
        ("size_m.x", size_m.x),
        ("size_m.y", size_m.y),
        ("size_m.z", size_m.z),
    ] {
        RadarError::require_positive(name, value)?;
    }
    let look = Look::checked(aspect_rad)?;
    let c = look.d_W * far_range_m(size_m.max(), waveform);
    let plate = Scatterer::Box {
        name: "box".into(),
        center_W: c,
        size_m,
        material: BoxMaterial::Metal,
    };
    look.pair(waveform, plate, &c, "box backscatter")
}

/// Far-field range for an object of extent `extent_m` (m): `200 D² / λ_min`, where the
/// quadratic phase over it is below 0.004 rad.
fn far_range_m(extent_m: f64, waveform: &Waveform) -> f64 {
    let lambda_min =
        SPEED_OF_LIGHT_MPS / (waveform.start_frequency_hz + waveform.bandwidth_hz.max(0.0));
    200.0 * extent_m * extent_m / lambda_min
}

/// The monostatic pair's look: at the origin, boresight `d_W`, turned by the aspect angle
/// about world y.
struct Look {
    /// Boresight, the line of sight (unit, world).
    d_W: Vec3,
    /// The antenna frame: x_A along `d_W`, z_A in the x–z plane, y_A = world y.
    R_WA: UnitQuaternion<f64>,
}

impl Look {
    /// The look at aspect `aspect_rad` (rad); exactly the identity at 0.
    fn at_aspect(aspect_rad: f64) -> Look {
        let R_WA = UnitQuaternion::from_axis_angle(&Vec3::y_axis(), -aspect_rad);
        Look {
            d_W: R_WA * Vec3::x(),
            R_WA,
        }
    }

    /// [`Look::at_aspect`] for a finite `aspect_rad` with |θ| < π/2.
    fn checked(aspect_rad: f64) -> Result<Look, RadarError> {
        if aspect_rad.is_finite() && aspect_rad.abs() < std::f64::consts::FRAC_PI_2 {
            Ok(Look::at_aspect(aspect_rad))
        } else {
            Err(RadarError::OutOfRange {
                name: "aspect_rad",
                value: aspect_rad,
                reason: "must be finite with |θ| < π/2 (rad)",
            })
        }
    }

    /// V (E along z_A) and H (E along y_A) backscatter of `object` over a 1 m² point at
    /// `reference_W`.
    fn pair(
        &self,
        waveform: &Waveform,
        object: Scatterer,
        reference_W: &Vec3,
        what: &'static str,
    ) -> Result<[Vec<Complex64>; 2], RadarError> {
        let v = self.backscatter(waveform, object.clone(), reference_W, Vec3::z(), what)?;
        let h = self.backscatter(waveform, object, reference_W, Vec3::y(), what)?;
        Ok([v, h])
    }

    /// The noiseless echo of `object` alone over that of a 1 m² point at `reference_W` (m),
    /// per frequency of `waveform`, with E along `e_A` (antenna frame): the object's
    /// complex `sqrt(σ)` (m) referred to that point. `what` names a non-finite result.
    fn backscatter(
        &self,
        waveform: &Waveform,
        object: Scatterer,
        reference_W: &Vec3,
        e_A: Vec3,
        what: &'static str,
    ) -> Result<Vec<Complex64>, RadarError> {
        let pattern = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
        let model = |o: Scatterer| EchoModel {
            waveform: *waveform,
            tx_pattern: pattern,
            rx_pattern: pattern,
            scene: RadarScene {
                objects: vec![o],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let antenna = Antenna {
            p_WA: Vec3::zeros(),
            R_WA: self.R_WA,
            e_A,
        };
        let echo = model(object).noiseless_echo(&antenna, &antenna, None);
        let point = model(Scatterer::Point {
            name: "reference".into(),
            p_W: *reference_W,
            rcs_m2: 1.0,
        })
        .noiseless_echo(&antenna, &antenna, None);
        echo.iter()
            .zip(&point)
            .map(|(s, p)| {
                let r = s / p;
                if r.re.is_finite() && r.im.is_finite() {
                    Ok(r)
                } else {
                    Err(RadarError::NonFinite { what, pulse: 0 })
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::echo::sphere_ka;
    use crate::sphere_model_normalised;
    use std::f64::consts::PI;

    #[test]
    fn sphere_echo_path_reproduces_the_far_field_formula() {
        // The scene code (specular point, GO spreading, creeping path and J0 at γ = 0)
        // far away gives back S(ka) of `sphere_model_normalised`, across both branches
        // (a = 2 cm over 3-10 GHz: ka from 1.26 to 4.19).
        let a = 0.02;
        let w = Waveform::new(6.5e9, 7e9, 201).unwrap();
        let s = sphere_backscatter_model(a, &w).unwrap();
        for (n, s) in s.iter().enumerate() {
            let ka = sphere_ka(a, w.frequency_hz(n));
            let want = sphere_model_normalised(ka).unwrap() * (PI.sqrt() * a);
            assert!(
                (s - want).norm() < 1e-5 * want.norm(),
                "ka {ka}: {s} vs {want}"
            );
        }
        assert!(sphere_backscatter_model(0.0, &w).is_err());
        assert!(sphere_backscatter_model(f64::NAN, &w).is_err());
    }

    #[test]
    fn a_small_plate_is_physical_optics_at_normal_incidence_and_off_it() {
        // Physical optics of a flat rectangular plate, W along z (in the plane of
        // incidence) by H along y, turned θ about y (Knott, Shaeffer & Tuley 1993, eq. 5.35):
        // σ = 4π (W H)² cos²θ / λ² · sinc²(k W sin θ), sinc x = sin x / x; the same for V and
        // H, physical optics being blind to polarisation. Checked where sinc² ≥ 0.1 (near its
        // nulls the relative error of any model diverges). Measured: ≤ 1.0 % up to 30°. A
        // 10 µm plate: a 1 mm plate's thin faces add their own 1 %. (This test found waves
        // being left out one by one, which undid an axis' cancellation: +10-16 % at 10-13°.)
        let (w_m, h_m) = (0.03, 0.02);
        let wf = Waveform::new(8.0e9, 4.0e9, 9).unwrap();
        let mut checked = 0;
        for aspect_deg in [0.0f64, 5.0, 10.0, 12.0, 15.0, 20.0, 25.0, 30.0] {
            let t = aspect_deg.to_radians();
            let [v, h] = box_backscatter_model(Vec3::new(1e-5, h_m, w_m), t, &wf).unwrap();
            for n in 0..wf.samples {
                let f = wf.frequency_hz(n);
                let k = 2.0 * PI * f / SPEED_OF_LIGHT_MPS;
                let x = k * w_m * t.sin();
                let sinc = if x == 0.0 { 1.0 } else { x.sin() / x };
                if sinc * sinc < 0.1 {
                    continue;
                }
                let lambda = SPEED_OF_LIGHT_MPS / f;
                let po = 4.0 * PI * (w_m * h_m * t.cos() / lambda).powi(2) * sinc * sinc;
                for (pol, s) in [("V", v[n]), ("H", h[n])] {
                    let rel = s.norm_sqr() / po - 1.0;
                    assert!(
                        rel.abs() < 0.011,
                        "{aspect_deg}° {pol} at {f:e} Hz: σ {} vs PO {po} ({rel:+.4})",
                        s.norm_sqr()
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 100, "{checked}");
    }

    #[test]
    fn the_look_is_checked_and_exact_at_broadside() {
        let look = Look::at_aspect(0.0);
        assert_eq!(look.d_W, Vec3::x());
        assert_eq!(look.R_WA, UnitQuaternion::identity());
        let wf = Waveform::new(6.0e9, 4.0e9, 3).unwrap();
        for bad in [f64::NAN, PI / 2.0, -2.0, f64::INFINITY] {
            assert!(
                link_backscatter_model(0.006, 0.1, bad, &wf).is_err(),
                "{bad}"
            );
            assert!(
                box_backscatter_model(Vec3::repeat(0.05), bad, &wf).is_err(),
                "{bad}"
            );
        }
        assert!(box_backscatter_model(Vec3::new(0.0, 0.05, 0.05), 0.0, &wf).is_err());
    }
}
