//! `twin radar ...`: figures of the radar model on its own, for checking it against other
//! codes.
//!
//! `twin radar rcs` prints the model's monostatic RCS of a metal sphere, a metal link (a
//! rod, at broadside or an aspect angle off it, E in and across the plane of the rod and the
//! line of sight) or a metal box (a plate when thin, seen on a face at an aspect angle off
//! its normal), computed by the scattering code that scenes use
//! ([`radar_model::sphere_rcs_m2`], [`radar_model::link_backscatter_model`],
//! [`radar_model::box_backscatter_model`]: an echo model with the object alone far away,
//! over a 1 m² point), at `N` frequencies evenly spaced from F1 to F2, both ends included. `twin radar slab` prints the reflection and
//! transmission of a dielectric slab in air ([`radar_model::media::slab`], what walls and
//! shells use) at an incidence angle, for both polarisations.

use radar_model::media::{Dielectric, PlanePolarisation, slab};
use radar_model::{
    Complex64, RadarError, Vec3, Waveform, box_backscatter_model, link_backscatter_model,
    sphere_rcs_m2,
};
use serde::Serialize;

/// Most frequency points `twin radar rcs` computes in one call.
pub const RCS_MAX_POINTS: usize = 1_000_000;

/// What can go wrong in `twin radar rcs`.
#[derive(Debug, thiserror::Error)]
pub enum RcsError {
    /// A command-line argument is out of range (bad input: exit code 2).
    #[error("{flag} {value}: {reason}")]
    BadArgument {
        /// The flag, e.g. `--sphere-radius-m`.
        flag: &'static str,
        /// The value given, as printed.
        value: String,
        /// What is required.
        reason: &'static str,
    },
    /// The radar model failed (e.g. a value went non-finite).
    #[error("radar model: {0}")]
    Model(#[from] RadarError),
}

impl RcsError {
    /// True for bad input (as opposed to a failure of the model).
    pub fn is_bad_input(&self) -> bool {
        matches!(self, RcsError::BadArgument { .. })
    }
}

/// The model's monostatic RCS of a metal sphere over frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SphereRcs {
    /// Frequencies (Hz), evenly spaced, both ends included.
    pub frequency_hz: Vec<f64>,
    /// Monostatic RCS σ at each frequency (m²).
    pub rcs_m2: Vec<f64>,
}

/// The model's backscatter of a metal link over frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkRcs {
    /// Frequencies (Hz), evenly spaced, both ends included.
    pub frequency_hz: Vec<f64>,
    /// Monostatic RCS with E in the plane of the rod and the line of sight (TM: along the
    /// rod at broadside) at each frequency (m²).
    pub rcs_tm_m2: Vec<f64>,
    /// Monostatic RCS with E across that plane (TE) at each frequency (m²).
    pub rcs_te_m2: Vec<f64>,
    /// Phase of the TE echo over the TM echo, `arg(s_TE / s_TM)` in (-π, π] (rad): the
    /// co-polar phase difference HH − VV of a vertical rod.
    pub phase_te_minus_tm_rad: Vec<f64>,
}

/// The model's monostatic RCS of a metal sphere of radius `radius_m` (m) at `points`
/// frequencies from `f_start_hz` to `f_stop_hz` (Hz). Checks 0 < a, 0 < F1 < F2 (all
/// finite) and 2 ≤ N ≤ [`RCS_MAX_POINTS`].
pub fn sphere_rcs(
    radius_m: f64,
    f_start_hz: f64,
    f_stop_hz: f64,
    points: usize,
) -> Result<SphereRcs, RcsError> {
    check_length("--sphere-radius-m", radius_m)?;
    let waveform = band(f_start_hz, f_stop_hz, points)?;
    let rcs_m2 = sphere_rcs_m2(radius_m, &waveform)?;
    Ok(SphereRcs {
        frequency_hz: waveform.frequencies_hz(),
        rcs_m2,
    })
}

/// The model's far-field backscatter of a metal link of radius `radius_m` and length
/// `length_m` (m), seen `aspect_deg` (deg) off broadside, at `points` frequencies from
/// `f_start_hz` to `f_stop_hz` (Hz), E in and across the plane of the rod and the line of
/// sight. Checks as [`sphere_rcs`] does, 0 < L and |θ| < 90°.
pub fn link_rcs(
    radius_m: f64,
    length_m: f64,
    aspect_deg: f64,
    f_start_hz: f64,
    f_stop_hz: f64,
    points: usize,
) -> Result<LinkRcs, RcsError> {
    check_length("--link-radius-m", radius_m)?;
    check_length("--link-length-m", length_m)?;
    let aspect_rad = check_aspect(aspect_deg)?;
    let waveform = band(f_start_hz, f_stop_hz, points)?;
    let [tm, te] = link_backscatter_model(radius_m, length_m, aspect_rad, &waveform)?;
    let (rcs_tm_m2, rcs_te_m2, phase_te_minus_tm_rad) = rcs_pair(&tm, &te);
    Ok(LinkRcs {
        frequency_hz: waveform.frequencies_hz(),
        rcs_tm_m2,
        rcs_te_m2,
        phase_te_minus_tm_rad,
    })
}

/// The model's backscatter of a metal box over frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxRcs {
    /// Frequencies (Hz), evenly spaced, both ends included.
    pub frequency_hz: Vec<f64>,
    /// Monostatic RCS with E in the plane of incidence (V: the world x–z plane, across the
    /// face's edges along y) at each frequency (m²).
    pub rcs_v_m2: Vec<f64>,
    /// Monostatic RCS with E normal to it (H: along y) at each frequency (m²).
    pub rcs_h_m2: Vec<f64>,
    /// Phase of the H echo over the V echo, `arg(s_H / s_V)` in (-π, π] (rad).
    pub phase_h_minus_v_rad: Vec<f64>,
}

/// The model's far-field backscatter of a metal box of edges `size_m` (m, along x, y, z)
/// seen on its −x face `aspect_deg` (deg) off the face's normal, turned about y, at
/// `points` frequencies from `f_start_hz` to `f_stop_hz` (Hz), V and H. Checks as
/// [`sphere_rcs`] does, every edge > 0 and |θ| < 90°.
pub fn box_rcs(
    size_m: [f64; 3],
    aspect_deg: f64,
    f_start_hz: f64,
    f_stop_hz: f64,
    points: usize,
) -> Result<BoxRcs, RcsError> {
    for v in size_m {
        check_length("--box-m", v)?;
    }
    let aspect_rad = check_aspect(aspect_deg)?;
    let waveform = band(f_start_hz, f_stop_hz, points)?;
    let [v, h] = box_backscatter_model(Vec3::from(size_m), aspect_rad, &waveform)?;
    let (rcs_v_m2, rcs_h_m2, phase_h_minus_v_rad) = rcs_pair(&v, &h);
    Ok(BoxRcs {
        frequency_hz: waveform.frequencies_hz(),
        rcs_v_m2,
        rcs_h_m2,
        phase_h_minus_v_rad,
    })
}

/// Two polarisations' complex `sqrt(σ)` (m) as their RCS `|a|²`, `|b|²` (m²) and the phase
/// of `b` over `a`, `arg(b / a)` (rad).
fn rcs_pair(a: &[Complex64], b: &[Complex64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (
        a.iter().map(|s| s.norm_sqr()).collect(),
        b.iter().map(|s| s.norm_sqr()).collect(),
        b.iter().zip(a).map(|(y, x)| (y / x).arg()).collect(),
    )
}

/// The aspect flag's value (deg) in radians: finite with |θ| < 90°.
fn check_aspect(aspect_deg: f64) -> Result<f64, RcsError> {
    if aspect_deg.is_finite() && aspect_deg.abs() < 90.0 {
        Ok(aspect_deg.to_radians())
    } else {
        Err(bad(
            "--aspect-deg",
            aspect_deg.to_string(),
            "must be finite with |θ| < 90 (deg)",
        ))
    }
}

/// Reflection and transmission of a slab in air over frequency, both polarisations, as
/// `[re, im]` pairs: `R` at the front face, `T` from the front face to the back (the
/// convention of [`radar_model::media`]: TE is E perpendicular to the plane of incidence,
/// TM is E in it, with Born & Wolf's sign for the TM reflection, `r_TM = +(n−1)/(n+1)` at
/// normal incidence).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlabCoefficients {
    /// Frequencies (Hz), evenly spaced, both ends included.
    pub frequency_hz: Vec<f64>,
    /// TE reflection `[re, im]`.
    pub r_te: Vec<[f64; 2]>,
    /// TM reflection `[re, im]`.
    pub r_tm: Vec<[f64; 2]>,
    /// TE transmission `[re, im]`.
    pub t_te: Vec<[f64; 2]>,
    /// TM transmission `[re, im]`.
    pub t_tm: Vec<[f64; 2]>,
}

/// What [`slab_coefficients`] is asked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlabRequest {
    /// Relative permittivity ε_r (≥ 1).
    pub permittivity: f64,
    /// Loss tangent tan δ (≥ 0).
    pub loss_tangent: f64,
    /// Thickness (m, > 0).
    pub thickness_m: f64,
    /// Incidence angle from the normal (deg, 0 ≤ θ < 90).
    pub incidence_deg: f64,
}

/// The slab's coefficients at `points` frequencies from `f_start_hz` to `f_stop_hz` (Hz).
/// Checks every value (bad input names its flag).
pub fn slab_coefficients(
    req: &SlabRequest,
    f_start_hz: f64,
    f_stop_hz: f64,
    points: usize,
) -> Result<SlabCoefficients, RcsError> {
    let p = req.permittivity;
    if !(p.is_finite() && p >= 1.0) {
        return Err(bad(
            "--permittivity",
            p.to_string(),
            "must be finite and >= 1",
        ));
    }
    let tan_d = req.loss_tangent;
    if !(tan_d.is_finite() && tan_d >= 0.0) {
        return Err(bad(
            "--loss-tangent",
            tan_d.to_string(),
            "must be finite and >= 0",
        ));
    }
    check_length("--thickness-m", req.thickness_m)?;
    let a = req.incidence_deg;
    if !(a.is_finite() && (0.0..90.0).contains(&a)) {
        return Err(bad(
            "--incidence-deg",
            a.to_string(),
            "must be in [0, 90) (deg)",
        ));
    }
    let w = band(f_start_hz, f_stop_hz, points)?;
    let m = Dielectric {
        permittivity: p,
        loss_tangent: tan_d,
    };
    let pair = |z: Complex64| [z.re, z.im];
    let f = w.frequencies_hz();
    let at = |pol| -> Vec<(Complex64, Complex64)> {
        f.iter()
            .map(|&f| slab(&m, req.thickness_m, f, a.to_radians(), pol))
            .collect()
    };
    let (te, tm) = (at(PlanePolarisation::Te), at(PlanePolarisation::Tm));
    Ok(SlabCoefficients {
        r_te: te.iter().map(|(r, _)| pair(*r)).collect(),
        r_tm: tm.iter().map(|(r, _)| pair(*r)).collect(),
        t_te: te.iter().map(|(_, t)| pair(*t)).collect(),
        t_tm: tm.iter().map(|(_, t)| pair(*t)).collect(),
        frequency_hz: f,
    })
}

fn bad(flag: &'static str, value: String, reason: &'static str) -> RcsError {
    RcsError::BadArgument {
        flag,
        value,
        reason,
    }
}

/// A length flag's value: finite and > 0.
fn check_length(flag: &'static str, value_m: f64) -> Result<(), RcsError> {
    if value_m.is_finite() && value_m > 0.0 {
        Ok(())
    } else {
        Err(bad(
            flag,
            value_m.to_string(),
            "must be a finite length > 0 (m)",
        ))
    }
}

/// The band of `points` frequencies from `f_start_hz` to `f_stop_hz` (Hz), checked.
fn band(f_start_hz: f64, f_stop_hz: f64, points: usize) -> Result<Waveform, RcsError> {
    if !(f_start_hz.is_finite() && f_start_hz > 0.0) {
        return Err(bad(
            "--f-start-hz",
            f_start_hz.to_string(),
            "the start frequency must be finite and > 0 (Hz)",
        ));
    }
    if !(f_stop_hz.is_finite() && f_stop_hz > f_start_hz) {
        return Err(bad(
            "--f-stop-hz",
            f_stop_hz.to_string(),
            "the stop frequency must be finite and above --f-start-hz (Hz)",
        ));
    }
    if !(2..=RCS_MAX_POINTS).contains(&points) {
        return Err(bad(
            "--points",
            points.to_string(),
            "need at least 2 and at most 1000000 frequency points",
        ));
    }
    Ok(Waveform {
        start_frequency_hz: f_start_hz,
        bandwidth_hz: f_stop_hz - f_start_hz,
        samples: points,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_checked() {
        assert!(sphere_rcs(0.02, 3e9, 10e9, 8).is_ok());
        for (a, f1, f2, n) in [
            (0.0, 3e9, 10e9, 8),
            (-0.02, 3e9, 10e9, 8),
            (f64::NAN, 3e9, 10e9, 8),
            (0.02, 0.0, 10e9, 8),
            (0.02, 3e9, 3e9, 8),
            (0.02, 3e9, f64::INFINITY, 8),
            (0.02, 3e9, 10e9, 1),
            (0.02, 3e9, 10e9, RCS_MAX_POINTS + 1),
        ] {
            let e = sphere_rcs(a, f1, f2, n).unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
        assert!(link_rcs(0.006, 0.1, 0.0, 3e9, 10e9, 8).is_ok());
        assert!(box_rcs([0.001, 0.05, 0.05], 26.57, 3e9, 10e9, 8).is_ok());
        for aspect in [90.0, -90.0, f64::NAN, 1e9] {
            let e = link_rcs(0.006, 0.1, aspect, 3e9, 10e9, 8).unwrap_err();
            assert!(e.is_bad_input(), "{e}");
            let e = box_rcs([0.001, 0.05, 0.05], aspect, 3e9, 10e9, 8).unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
        for size in [
            [0.0, 0.05, 0.05],
            [0.001, -0.05, 0.05],
            [0.001, 0.05, f64::NAN],
        ] {
            let e = box_rcs(size, 0.0, 3e9, 10e9, 8).unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
        let good = SlabRequest {
            permittivity: 4.0,
            loss_tangent: 0.02,
            thickness_m: 0.06,
            incidence_deg: 30.0,
        };
        assert!(slab_coefficients(&good, 3e9, 10e9, 8).is_ok());
        for req in [
            SlabRequest {
                permittivity: 0.5,
                ..good
            },
            SlabRequest {
                loss_tangent: -0.1,
                ..good
            },
            SlabRequest {
                thickness_m: 0.0,
                ..good
            },
            SlabRequest {
                incidence_deg: 90.0,
                ..good
            },
        ] {
            let e = slab_coefficients(&req, 3e9, 10e9, 8).unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
        for (a, l) in [(0.0, 0.1), (0.006, -0.1), (0.006, f64::NAN)] {
            let e = link_rcs(a, l, 0.0, 3e9, 10e9, 8).unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
    }

    #[test]
    fn frequencies_span_the_band_and_rcs_is_the_library_value() {
        let r = sphere_rcs(0.025, 3e9, 10e9, 15).unwrap();
        assert_eq!(r.frequency_hz.len(), 15);
        assert_eq!(r.frequency_hz[0], 3e9);
        assert!((r.frequency_hz[14] - 10e9).abs() < 1e-3);
        let w = Waveform::new(6.5e9, 7e9, 15).unwrap();
        let lib = sphere_rcs_m2(0.025, &w).unwrap();
        for (a, b) in r.rcs_m2.iter().zip(&lib) {
            assert!((a / b - 1.0).abs() < 1e-9);
        }
    }
}
