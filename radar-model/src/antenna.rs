//! Horn antennas: pose, polarisation and gain pattern.
//!
//! # Frames
//! An antenna frame A has its origin at the phase centre, `x_A` along the boresight, `y_A`
//! horizontal and `z_A` vertical when the head is upright. Its E-field unit vector `e_A`
//! lies in the aperture plane (`y_A`–`z_A`).
//!
//! # Gain pattern
//! Two models ([`HornPattern::gaussian`], [`HornPattern::pyramidal`]); both take the
//! half-power (one-way, −3 dB) beamwidths `Θ_h`, `Θ_v` (rad) in the horizontal (`x_A`–`y_A`)
//! and vertical (`x_A`–`z_A`) planes of the upright horn at the centre frequency.
//!
//! **Gaussian** (the default): a main beam only, the same at every frequency,
//!
//! ```text
//! G(θ_h, θ_v) = G_0 · exp(-4 ln 2 · (θ_h²/Θ_h² + θ_v²/Θ_v²)),   θ_h = atan2(d_y, d_x),
//! θ_v = atan2(d_z, d_x),   G_0 = 16 ln 2 / (Θ_h Θ_v)
//! ```
//!
//! for a unit direction `d` in A with `d_x > 0`; zero behind the aperture. `G_0` makes the
//! pattern radiate 4π sr in the small-angle limit (20° × 20° → 19.6 dBi), as the source
//! paper's resolution formulas assume.
//!
//! **Pyramidal**: the far field of a pyramidal horn's aperture, `a` wide across the E-field
//! (H-plane, the TE₁₀ mode's cosine distribution) and `b` along it (E-plane, uniform), in
//! phase (a horn long against its aperture: the flare's quadratic phase error neglected),
//! each aperture element a Huygens source (Balanis, *Antenna Theory*, 3rd ed., 2005,
//! §12.5.2 and §13.4). With `k = 2π f / c`, `u_E = d·e_A` and `u_H = d·(x_A × e_A)` the
//! direction cosines along the E-field and across it:
//!
//! ```text
//! F(d, f) = (1 + d_x)/2 · sinc(k b u_E / 2) · cos(k a u_H / 2) / (1 − (k a u_H / π)²)
//! G(d, f) = G_0(f) F²,   G_0(f) = 4π ε_ap a b / λ²,   ε_ap = 8/π² (0.81)
//! ```
//!
//! The beam narrows as the frequency rises (`Θ ∝ λ` for narrow beams), the peak gain grows
//! as `f²`, and the sidelobes are the apertures' (−13.3 dB in the E-plane, −23.0 dB in the
//! H-plane, in the narrow-beam limit; the obliquity factor lowers them further off axis).
//! [`HornPattern::field_at`] keeps the field's sign (the odd sidelobes are negative).
//!
//! This is the *far* field, reached beyond `2 D² / λ` (D the aperture's diagonal): 0.87 m
//! at 8 GHz for a 20° horn, 1.09 m at 10 GHz. At the suitcase's 0.5 m the target stands in
//! the horn's radiating near field, where the nulls fill in and the beam is broader than
//! this model says; a near-field (Fresnel) aperture integral is not modelled. `a` and
//! `b` are chosen so that at the centre frequency the half-power beamwidths are the given
//! ones, the E-plane in the vertical plane (the Tx horn's E-field is `z_A`): for small
//! angles `b ≈ 0.886 λ_c / Θ_v`, `a ≈ 1.189 λ_c / Θ_h`. A horn turned for the other
//! polarisation (its `e_A = y_A`: the cross-polar Rx) turns its planes with it, so its
//! horizontal beamwidth is then Θ_v (the Gaussian beam keeps Θ_h, Θ_v whatever `e_A`).
//!
//! # Cross-polar radiation
//! An aperture of Huygens sources (E and H in the free-space ratio) radiates no cross-polar
//! field in Ludwig's third definition (Ludwig, IEEE Trans. AP-21, 1973); a real horn's
//! aperture field departs from it (its wave impedance is not η, the flare's phase, the
//! edges), and an aperture with `H = E / Z` radiates, with θ off boresight and φ from the
//! E-field (Balanis §12.5):
//!
//! ```text
//! E_cross / E_co = (1 − η/Z)/(1 + η/Z) · sin φ cos φ (1 − cos θ) / (cos² φ + sin² φ cos θ)
//! ```
//!
//! (the pure E-field aperture, Z → ∞, at its full strength): four lobes in the diagonal
//! planes, none in the principal planes or on boresight. [`HornPattern::with_cross_polar`]
//! keeps this shape for either pattern and scales it to a level (a horn's data-sheet
//! figure: the cross-polar field in the diagonal plane at half the half-power beamwidth;
//! data-sheet levels such as −25 dB exceed what this mechanism alone gives near boresight,
//! and real horns reach them through the flare's phase, higher modes and the edges, whose
//! cross-polar fields have the same four-lobe symmetry; the ratio is capped at 1 toward
//! grazing angles, where the shape grows without bound),
//! and [`HornPattern::polarisation_A`] radiates Ludwig's co-polar field `ĉ_co = cos φ θ̂ −
//! sin φ φ̂` (a Huygens source's, transverse to the ray; every horn radiates it, with or
//! without cross-polar lobes) plus `χ` times the cross-polar unit vector `ĉ = sin φ θ̂ +
//! cos φ φ̂`. A pair of such horns in the two polarisations, monostatic,
//! sees a sphere on the diagonal in the cross channel at twice the level (the two horns'
//! cross-polar fields add), and nothing in the principal planes.
use crate::Vec3;
use nalgebra::UnitQuaternion;

/// A horn's power pattern (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HornPattern {
    /// Half-power beamwidth in the horizontal plane `x_A`–`y_A`, Θ_h (rad), at the centre
    /// frequency.
    pub beamwidth_h_rad: f64,
    /// Half-power beamwidth in the vertical plane `x_A`–`z_A`, Θ_v (rad), at the centre
    /// frequency.
    pub beamwidth_v_rad: f64,
    /// The aperture behind the pattern: `None` for the Gaussian beam.
    pub aperture: Option<Aperture>,
    /// The cross-polar radiation, if modelled ([`HornPattern::with_cross_polar`]).
    pub cross_polar: Option<CrossPolar>,
}

/// A horn's cross-polar radiation (Ludwig's third definition), scaled to a level (see the
/// module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossPolar {
    /// The cross- over co-polar field ratio in the diagonal plane at `reference_rad` off
    /// boresight (linear, ≥ 0; 0: Ludwig's co-polar field alone).
    pub level: f64,
    /// The angle off boresight at which `level` holds (rad): half the mean half-power
    /// beamwidth.
    pub reference_rad: f64,
}

impl CrossPolar {
    /// The cross- over co-polar field ratio toward `d_A` (unit, antenna frame) for the
    /// E-field `e_A`: `κ u_E u_H (1 − d_x) / (u_E² + u_H² d_x)` with `u_E = d·e_A`, `u_H =
    /// d·(x_A × e_A)`, κ such that the diagonal plane (`u_E = u_H`) has `level` at
    /// `reference_rad`; 0 in the principal planes, on boresight and behind the aperture;
    /// at most 1 in size (the shape grows without bound toward grazing angles: the cross-
    /// polar field is capped at the co-polar one).
    pub fn ratio(&self, d_A: &Vec3, e_A: &Vec3) -> f64 {
        if d_A.x <= 0.0 {
            return 0.0;
        }
        let (u_e, u_h) = (d_A.dot(e_A), d_A.dot(&Vec3::x().cross(e_A)));
        let den = u_e * u_e + u_h * u_h * d_A.x;
        if den <= 1e-300 {
            return 0.0;
        }
        let c = self.reference_rad.cos();
        let kappa = self.level * (1.0 + c) / (1.0 - c);
        (kappa * u_e * u_h * (1.0 - d_A.x) / den).clamp(-1.0, 1.0)
    }

    /// Ludwig's third definition's co-polar unit vector toward `d_A` for the E-field `e_A`
    /// (antenna frame): `cos φ θ̂ − sin φ φ̂` (θ, φ as for [`Self::unit`]), the field of a
    /// Huygens source; `e_A` on boresight.
    pub fn co_unit(d_A: &Vec3, e_A: &Vec3) -> Vec3 {
        let h = Vec3::x().cross(e_A);
        let (u_e, u_h, c) = (d_A.dot(e_A), d_A.dot(&h), d_A.x);
        let s2 = u_e * u_e + u_h * u_h;
        if s2 <= 1e-300 {
            return *e_A;
        }
        e_A * ((c * u_e * u_e + u_h * u_h) / s2) + h * ((c - 1.0) * u_e * u_h / s2)
            - Vec3::x() * u_e
    }

    /// Ludwig's third definition's cross-polar unit vector toward `d_A` for the E-field
    /// `e_A` (antenna frame): `sin φ θ̂ + cos φ φ̂` with θ off `x_A` and φ from `e_A` toward
    /// `x_A × e_A`; `x_A × e_A` on boresight.
    pub fn unit(d_A: &Vec3, e_A: &Vec3) -> Vec3 {
        let h = Vec3::x().cross(e_A);
        let (u_e, u_h, c) = (d_A.dot(e_A), d_A.dot(&h), d_A.x);
        let s2 = u_e * u_e + u_h * u_h;
        if s2 <= 1e-300 {
            return h;
        }
        e_A * ((c - 1.0) * u_e * u_h / s2) + h * ((c * u_h * u_h + u_e * u_e) / s2)
            - Vec3::x() * u_h
    }
}

/// A pyramidal horn's in-phase aperture (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aperture {
    /// Width across the E-field, `a` (m): the H-plane's.
    pub h_plane_m: f64,
    /// Width along the E-field, `b` (m): the E-plane's.
    pub e_plane_m: f64,
    /// The frequency at which the beamwidths are given (Hz).
    pub design_frequency_hz: f64,
}

/// Aperture efficiency of a uniform (E-plane) by cosine (H-plane) aperture, 8/π².
const APERTURE_EFFICIENCY: f64 = 8.0 / (std::f64::consts::PI * std::f64::consts::PI);

/// Why a pyramidal horn cannot be made as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApertureError {
    /// A beamwidth outside 1-120°.
    #[error(
        "a pyramidal horn has half-power beamwidths of 1-120 degrees at its design frequency \
     (got {beamwidth_deg} degrees in the {plane} plane)"
    )]
    Beamwidth {
        /// "horizontal" or "vertical".
        plane: &'static str,
        /// The asked beamwidth (deg).
        beamwidth_deg: f64,
    },
    /// A design frequency that is not finite and > 0.
    #[error("a pyramidal horn's design frequency must be finite and > 0 (got {frequency_hz} Hz)")]
    Frequency {
        /// The asked frequency (Hz).
        frequency_hz: f64,
    },
}

impl HornPattern {
    /// The Gaussian beam of half-power beamwidths `Θ_h`, `Θ_v` (rad).
    pub fn gaussian(beamwidth_h_rad: f64, beamwidth_v_rad: f64) -> Self {
        Self {
            beamwidth_h_rad,
            beamwidth_v_rad,
            aperture: None,
            cross_polar: None,
        }
    }

    /// This pattern with cross-polar radiation of `level_db` (dB, < 0; −∞: Ludwig's
    /// co-polar field alone): the cross- over co-polar field in the diagonal plane at half
    /// the mean half-power beamwidth off boresight, `20 log10 χ` there. An error for a
    /// level that is not below 0 dB or a beamwidth that is not finite and > 0.
    pub fn with_cross_polar(self, level_db: f64) -> Result<Self, crate::RadarError> {
        if level_db.is_nan() || level_db >= 0.0 {
            return Err(crate::RadarError::OutOfRange {
                name: "cross_polar_db",
                value: level_db,
                reason: "must be < 0 dB",
            });
        }
        crate::RadarError::require_positive("beamwidth_h_rad", self.beamwidth_h_rad)?;
        crate::RadarError::require_positive("beamwidth_v_rad", self.beamwidth_v_rad)?;
        Ok(Self {
            cross_polar: Some(CrossPolar {
                level: 10f64.powf(level_db / 20.0),
                reference_rad: 0.25 * (self.beamwidth_h_rad + self.beamwidth_v_rad),
            }),
            ..self
        })
    }

    /// The polarisation radiated toward `d_A` (unit, antenna frame) by the E-field `e_A`
    /// (the co-polar magnitude is [`Self::field_at`]'s), in Ludwig's third definition:
    /// the co-polar unit vector `ĉ_co(d)` (a Huygens source's field, transverse to the ray)
    /// plus, where modelled, the scaled cross-polar lobes `χ(d) ĉ(d)` ([`CrossPolar`]).
    pub fn polarisation_A(&self, d_A: &Vec3, e_A: &Vec3) -> Vec3 {
        let co = CrossPolar::co_unit(d_A, e_A);
        match &self.cross_polar {
            None => co,
            Some(x) => co + CrossPolar::unit(d_A, e_A) * x.ratio(d_A, e_A),
        }
    }

    /// The pyramidal horn whose half-power beamwidths at `design_frequency_hz` are `Θ_h`
    /// (H-plane, horizontal) and `Θ_v` (E-plane, vertical), each 1-120°: the aperture widths
    /// solved from the exact one-way power pattern (bisection to 1e-12 relative).
    pub fn pyramidal(
        beamwidth_h_rad: f64,
        beamwidth_v_rad: f64,
        design_frequency_hz: f64,
    ) -> Result<Self, ApertureError> {
        if !(design_frequency_hz.is_finite() && design_frequency_hz > 0.0) {
            return Err(ApertureError::Frequency {
                frequency_hz: design_frequency_hz,
            });
        }
        let k = std::f64::consts::TAU * design_frequency_hz / crate::SPEED_OF_LIGHT_MPS;
        // The width w whose plane pattern is at half power at half the beamwidth: the
        // pattern at a fixed angle falls as w grows over the main lobe.
        let width = |theta: f64, plane: &'static str, f: fn(f64) -> f64| {
            let deg = theta.to_degrees();
            if !(1.0..=120.0).contains(&deg) {
                return Err(ApertureError::Beamwidth {
                    plane,
                    beamwidth_deg: deg,
                });
            }
            let (s, c) = (0.5 * theta).sin_cos();
            let power = |w: f64| (0.5 * (1.0 + c) * f(0.5 * k * w * s)).powi(2);
            // At w = 0 only the obliquity remains (≥ 0.5 up to 120°, so 0.5 lies above).
            let (mut lo, mut hi) = (0.0, 4.0 / (k * s));
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if power(mid) > 0.5 {
                    lo = mid;
                } else {
                    hi = mid;
                }
                if hi - lo <= 1e-12 * hi {
                    break;
                }
            }
            Ok(0.5 * (lo + hi))
        };
        let a = width(beamwidth_h_rad, "horizontal", h_plane)?;
        let b = width(beamwidth_v_rad, "vertical", e_plane)?;
        Ok(Self {
            beamwidth_h_rad,
            beamwidth_v_rad,
            aperture: Some(Aperture {
                h_plane_m: a,
                e_plane_m: b,
                design_frequency_hz,
            }),
            cross_polar: None,
        })
    }

    /// True when the pattern changes with frequency (the pyramidal horn).
    pub fn varies_with_frequency(&self) -> bool {
        self.aperture.is_some()
    }

    /// Peak gain G_0 (dimensionless power ratio): 16 ln 2 / (Θ_h Θ_v) for the Gaussian,
    /// 4π ε_ap a b / λ² at the design frequency for the pyramidal horn.
    pub fn peak_gain(&self) -> f64 {
        match &self.aperture {
            None => 16.0 * std::f64::consts::LN_2 / (self.beamwidth_h_rad * self.beamwidth_v_rad),
            Some(ap) => ap.peak_gain(ap.design_frequency_hz),
        }
    }

    /// Power gain toward the unit direction `d_A` (expressed in the antenna frame) of the
    /// upright horn (E-field `z_A`) at the centre frequency.
    pub fn gain(&self, d_A: &Vec3) -> f64 {
        match &self.aperture {
            None => self.gaussian_gain(d_A),
            Some(ap) => ap.gain(d_A, &Vec3::z(), ap.design_frequency_hz),
        }
    }

    /// Power gain toward `d_A` of the horn whose E-field is `e_A` (a unit vector in the
    /// aperture plane), at `frequency_hz`. The Gaussian beam ignores both.
    pub fn gain_at(&self, d_A: &Vec3, e_A: &Vec3, frequency_hz: f64) -> f64 {
        match &self.aperture {
            None => self.gaussian_gain(d_A),
            Some(ap) => ap.gain(d_A, e_A, frequency_hz),
        }
    }

    /// The far-field amplitude toward `d_A` (E-field `e_A`, at `frequency_hz`) with its
    /// sign: `√G_0 F` for the pyramidal horn (negative in its odd sidelobes), `√G` for the
    /// Gaussian beam; its square is [`Self::gain_at`].
    pub fn field_at(&self, d_A: &Vec3, e_A: &Vec3, frequency_hz: f64) -> f64 {
        match &self.aperture {
            None => self.gaussian_gain(d_A).sqrt(),
            Some(ap) => ap.field(d_A, e_A, frequency_hz),
        }
    }

    fn gaussian_gain(&self, d_A: &Vec3) -> f64 {
        if d_A.x <= 0.0 {
            return 0.0;
        }
        let th = d_A.y.atan2(d_A.x) / self.beamwidth_h_rad;
        let tv = d_A.z.atan2(d_A.x) / self.beamwidth_v_rad;
        self.peak_gain() * (-4.0 * std::f64::consts::LN_2 * (th * th + tv * tv)).exp()
    }

    /// True where the direction is inside the half-power beam in both planes.
    pub fn in_half_power_beam(&self, d_A: &Vec3) -> bool {
        d_A.x > 0.0
            && d_A.y.atan2(d_A.x).abs() <= 0.5 * self.beamwidth_h_rad
            && d_A.z.atan2(d_A.x).abs() <= 0.5 * self.beamwidth_v_rad
    }
}

impl Aperture {
    /// Peak gain 4π ε_ap a b / λ² at `frequency_hz`.
    pub fn peak_gain(&self, frequency_hz: f64) -> f64 {
        let lambda = crate::SPEED_OF_LIGHT_MPS / frequency_hz;
        2.0 * std::f64::consts::TAU * APERTURE_EFFICIENCY * self.h_plane_m * self.e_plane_m
            / (lambda * lambda)
    }

    /// Power gain toward `d_A` with the E-field along `e_A`, at `frequency_hz`.
    pub fn gain(&self, d_A: &Vec3, e_A: &Vec3, frequency_hz: f64) -> f64 {
        self.field(d_A, e_A, frequency_hz).powi(2)
    }

    /// The signed far-field amplitude `√G_0(f) F(d, f)` (module docs).
    pub fn field(&self, d_A: &Vec3, e_A: &Vec3, frequency_hz: f64) -> f64 {
        if d_A.x <= 0.0 {
            return 0.0;
        }
        let k = std::f64::consts::TAU * frequency_hz / crate::SPEED_OF_LIGHT_MPS;
        let u_e = d_A.dot(e_A);
        let u_h = d_A.dot(&Vec3::x().cross(e_A));
        let f = 0.5
            * (1.0 + d_A.x)
            * e_plane(0.5 * k * self.e_plane_m * u_e)
            * h_plane(0.5 * k * self.h_plane_m * u_h);
        self.peak_gain(frequency_hz).sqrt() * f
    }
}

/// The E-plane field factor sinc(x) = sin x / x of a uniform aperture.
fn e_plane(x: f64) -> f64 {
    if x.abs() < 1e-8 { 1.0 } else { x.sin() / x }
}

/// The H-plane field factor cos(x) / (1 − (2x/π)²) of a cosine aperture (π/4 at x = π/2).
fn h_plane(x: f64) -> f64 {
    let d = 1.0 - (2.0 * x / std::f64::consts::PI).powi(2);
    if d.abs() < 1e-9 {
        std::f64::consts::FRAC_PI_4
    } else {
        x.cos() / d
    }
}

/// One antenna at one instant: where its phase centre is, how it is turned, and its
/// polarisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Antenna {
    /// Phase centre A in the world frame, p_WA (m).
    pub p_WA: Vec3,
    /// Orientation of the antenna frame A in the world frame, R_WA.
    pub R_WA: UnitQuaternion<f64>,
    /// Unit E-field direction in the antenna frame, e_A (in the `y_A`–`z_A` plane).
    pub e_A: Vec3,
}

impl Antenna {
    /// Unit direction from the phase centre toward `p_WQ`, in the antenna frame, and the
    /// distance (m).
    pub fn look(&self, p_WQ: &Vec3) -> (Vec3, f64) {
        let d_W = p_WQ - self.p_WA;
        let r = d_W.norm();
        (self.R_WA.inverse_transform_vector(&(d_W / r)), r)
    }

    /// Boresight unit vector in the world frame.
    pub fn boresight_W(&self) -> Vec3 {
        self.R_WA * Vec3::x()
    }

    /// E-field unit vector in the world frame.
    pub fn e_W(&self) -> Vec3 {
        self.R_WA * self.e_A
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_power_at_half_beamwidth() {
        let p = HornPattern::gaussian(20f64.to_radians(), 30f64.to_radians());
        let g0 = p.gain(&Vec3::x());
        assert!((g0 - p.peak_gain()).abs() < 1e-12 * g0);
        // 20° × 20°: 16 ln2 / (0.349 rad)^2 = 91.0 → 19.6 dBi.
        let q = HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians());
        assert!((10.0 * q.peak_gain().log10() - 19.59).abs() < 0.01);
        let a = 10f64.to_radians();
        let d = Vec3::new(a.cos(), a.sin(), 0.0);
        assert!((p.gain(&d) / g0 - 0.5).abs() < 1e-12);
        let b = 15f64.to_radians();
        let d = Vec3::new(b.cos(), 0.0, b.sin());
        assert!((p.gain(&d) / g0 - 0.5).abs() < 1e-12);
        assert_eq!(p.gain(&-Vec3::x()), 0.0);
    }
}
