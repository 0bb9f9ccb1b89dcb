//! The polarimetric cue: HH against VV at a detection, which tells elongated metal (links,
//! wires) from compact objects.
//!
//! A body symmetric about the line of sight (a sphere, a compact blob) backscatters every
//! linear polarisation alike: `HH = VV`. A conducting rod scatters by the 2x2 matrix
//! `S = F_TM u uᵀ + F_TE v vᵀ` (u its axis, `v ⊥ u` across the line of sight; the exact
//! cylinder series of `radar_model::cylinder`), and a thin one returns far less across its
//! axis than along it (`|F_TE / F_TM|² = −27 dB` at ka = 0.1, −10.6 dB at 0.3, −0.5 dB at
//! ka = 1, where thick rods scatter nearly alike). With `ρ = F_TE / F_TM`, a rod at angle ψ
//! from the horizontal gives
//!
//! ```text
//! HH ∝ cos²ψ + ρ sin²ψ,    VV ∝ sin²ψ + ρ cos²ψ
//! ```
//!
//! so a horizontal rod has `σ_HH / σ_VV = 1/|ρ|²`, a vertical one `|ρ|²`. The cue compares the
//! apparent RCS (m², [`sim_core::apparent_rcs_m2`]: calibrated, so the two passes' images
//! compare whatever their sampling) of the peak at the detection in the two co-polar
//! images: `ratio_db = 10 log10(σ_HH / σ_VV)`; `|ratio_db| ≥ threshold_db` is elongated
//! (horizontal when HH is the stronger), else compact. A rod near 45° gives `HH ≈ VV` and
//! reads compact: only the cross-polar channel, `HV ∝ (1 − ρ) sin ψ cos ψ`, would tell it;
//! and a rod thicker than about λ/6 (ka ≳ 1) reads compact at any angle.

use serde::Serialize;

/// Settings of [`polarimetric_cue`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarimetricOptions {
    /// Smallest |HH/VV| that reads elongated (dB). 3 dB is a rod with |ρ| = 0.71 (ka ≈ 0.55):
    /// twice the power in one co-polar channel, three times the ±1 dB the apparent RCS of a
    /// compact body differs between two images.
    pub threshold_db: f64,
}

impl Default for PolarimetricOptions {
    fn default() -> Self {
        Self { threshold_db: 3.0 }
    }
}

/// What the ratio says the object is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// HH ≈ VV: a sphere, a compact body (or a rod near 45°).
    Compact,
    /// HH stronger: elongated along the horizontal.
    ElongatedHorizontal,
    /// VV stronger: elongated along the vertical.
    ElongatedVertical,
}

/// The polarimetric cue of one detection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolarimetricCue {
    /// Apparent RCS of the peak in the HH image (m²).
    pub hh_rcs_m2: f64,
    /// Apparent RCS of the peak in the VV image (m²).
    pub vv_rcs_m2: f64,
    /// `10 log10(σ_HH / σ_VV)` (dB).
    pub ratio_db: f64,
    /// What it says.
    pub shape: Shape,
    /// `|ratio_db|` over the threshold (dB): positive reads elongated, negative compact;
    /// the larger its size, the surer.
    pub confidence_db: f64,
    /// The channel ("HH" or "VV") in whose image nothing stood within a resolution cell of
    /// the detection: its figure is that image's floor there, an upper bound, so the ratio
    /// is a bound (the object is at least this elongated). `None`: both measured.
    pub floor_in: Option<String>,
}

/// The cue of apparent RCS `hh_rcs_m2` and `vv_rcs_m2` (m²) at one detection; `None` when
/// either is not positive (the object is not in one of the images).
pub fn polarimetric_cue(
    hh_rcs_m2: f64,
    vv_rcs_m2: f64,
    opts: &PolarimetricOptions,
) -> Option<PolarimetricCue> {
    if !(hh_rcs_m2 > 0.0 && vv_rcs_m2 > 0.0 && hh_rcs_m2.is_finite() && vv_rcs_m2.is_finite()) {
        return None;
    }
    let ratio_db = 10.0 * (hh_rcs_m2 / vv_rcs_m2).log10();
    let shape = match ratio_db {
        r if r >= opts.threshold_db => Shape::ElongatedHorizontal,
        r if r <= -opts.threshold_db => Shape::ElongatedVertical,
        _ => Shape::Compact,
    };
    Some(PolarimetricCue {
        hh_rcs_m2,
        vv_rcs_m2,
        ratio_db,
        shape,
        confidence_db: ratio_db.abs() - opts.threshold_db,
        floor_in: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    // A rod with |ρ| = 0.5: 1/|ρ|² = 6.02 dB horizontal,
    // −6.02 dB vertical; equal channels are compact; a missing channel gives no cue.
    #[test]
    fn ratios_of_known_bodies() {
        let o = PolarimetricOptions::default();
        let h = polarimetric_cue(1.0, 0.25, &o).unwrap();
        assert_eq!(h.shape, Shape::ElongatedHorizontal);
        assert!((h.ratio_db - 6.0206).abs() < 1e-4);
        assert!((h.confidence_db - 3.0206).abs() < 1e-4);
        let v = polarimetric_cue(0.25, 1.0, &o).unwrap();
        assert_eq!(v.shape, Shape::ElongatedVertical);
        let c = polarimetric_cue(1.2e-3, 1.0e-3, &o).unwrap();
        assert_eq!(c.shape, Shape::Compact);
        assert!(c.confidence_db < 0.0);
        assert!(polarimetric_cue(0.0, 1.0, &o).is_none());
        assert!(polarimetric_cue(f64::NAN, 1.0, &o).is_none());
    }
}
