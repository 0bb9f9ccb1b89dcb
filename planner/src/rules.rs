//! The source paper's sampling and resolution rules (Brüggenwirth & Rial, *Robotic Control
//! for Cognitive UWB Radar*, §III), one function each, SI units.

use crate::SPEED_OF_LIGHT_MPS;

/// Range resolution `δ_r = c / (2B)` (m) for bandwidth `B` (Hz). Eq. (1).
pub fn range_resolution_m(bandwidth_hz: f64) -> f64 {
    SPEED_OF_LIGHT_MPS / (2.0 * bandwidth_hz)
}

/// Wavelength `λ = c / (f sqrt(ε_r))` (m) at frequency `f` (Hz) in a medium of relative
/// permittivity `ε_r` (1 for air).
pub fn wavelength_m(frequency_hz: f64, permittivity: f64) -> f64 {
    SPEED_OF_LIGHT_MPS / (frequency_hz * permittivity.sqrt())
}

/// Aperture-limited cross-range resolution `δ = R λ_c / (2 l)` (m): range `R` (m), centre
/// wavelength `λ_c` (m), synthetic aperture length `l` (m) over which the target is seen.
/// Eqs. (2)-(3).
pub fn cross_range_resolution_aperture_m(range_m: f64, wavelength_m: f64, aperture_m: f64) -> f64 {
    range_m * wavelength_m / (2.0 * aperture_m)
}

/// Beam-limited cross-range resolution `δ = λ_c / (2Θ)` (m) for beamwidth `Θ` (rad).
/// Eqs. (4)-(5).
pub fn cross_range_resolution_beam_m(wavelength_m: f64, beamwidth_rad: f64) -> f64 {
    wavelength_m / (2.0 * beamwidth_rad)
}

/// The length of track over which a point at range `R` stays inside a beam of width `Θ`:
/// `2 R tan(Θ/2)` (m).
pub fn illuminated_length_m(range_m: f64, beamwidth_rad: f64) -> f64 {
    2.0 * scan_extension_m(range_m, beamwidth_rad)
}

/// Scan extension per side, `d = R tan(Θ/2)` (m). Eqs. (6)-(7).
pub fn scan_extension_m(range_m: f64, beamwidth_rad: f64) -> f64 {
    range_m * (0.5 * beamwidth_rad).tan()
}

/// Nyquist sample spacing `Δ ≤ (λ_min/2) sqrt((L + D)²/4 + R²) / (L + D)` (m) for aperture
/// length `L`, target extent `D` and range `R` (m). Eqs. (8)-(9), after Fortuny (2002).
pub fn nyquist_spacing_m(
    wavelength_min_m: f64,
    aperture_m: f64,
    target_m: f64,
    range_m: f64,
) -> f64 {
    let s = aperture_m + target_m;
    0.5 * wavelength_min_m * (0.25 * s * s + range_m * range_m).sqrt() / s
}

/// Largest sensor speed that keeps the along-track spacing at `Δ` (m) for the pulse
/// repetition frequency (Hz): `v_max = Δ · PRF` (m/s).
pub fn max_speed_mps(spacing_m: f64, prf_hz: f64) -> f64 {
    spacing_m * prf_hz
}

/// Angular aperture `Δθ = 2 atan(L / 2R)` (rad) of a line of length `L` (m) seen from a
/// point at range `R` (m) in front of its middle: what a spotlight sees the target over.
pub fn angular_aperture_rad(aperture_m: f64, range_m: f64) -> f64 {
    2.0 * (0.5 * aperture_m / range_m).atan()
}

/// Spotlight cross-range resolution `δ = λ_c / (4 sin(Δθ/2))` (m) for an angular aperture
/// `Δθ` (rad) seen from the target. Carrara, Goodman & Majewski, *Spotlight Synthetic
/// Aperture Radar* (1995), eq. 2.37; for small Δθ it is the beam rule `λ_c / (2Δθ)`.
pub fn cross_range_resolution_spotlight_m(wavelength_m: f64, angular_aperture_rad: f64) -> f64 {
    wavelength_m / (4.0 * (0.5 * angular_aperture_rad).sin())
}

/// Angle over which a sliding-spotlight beam of width `Θ` (rad), turning about a pivot at
/// `ρ` (m) beyond the aperture, sees a point at range `R` (m): `Θ ρ / (ρ − R)` (rad), the
/// stripmap angle stretched by the inverse footprint-velocity factor `1 − R/ρ`
/// (Mittermayer, Lord & Börner, EUSAR 2003). Infinite at `ρ = R` (spotlight).
pub fn sliding_angular_aperture_rad(beamwidth_rad: f64, range_m: f64, pivot_range_m: f64) -> f64 {
    beamwidth_rad * pivot_range_m / (pivot_range_m - range_m)
}

/// Largest spacing along an arc of radius `R` (m) about a target of radius `ρ` (m, < R)
/// at the arc's centre: `R Δφ` with `Δφ = λ_min (R − ρ) / (4 R ρ)` (m), i.e.
/// `λ_min (R − ρ) / 4ρ`. A point at distance ρ from the axis changes its two-way path by at
/// most `2 R ρ / (R − ρ)` per radian of arc; half a wavelength of phase per sample is
/// Nyquist. The far-field limit `Δφ = λ_min / 4ρ` is the circular-SAR rule (Soumekh 1999,
/// §5).
pub fn arc_nyquist_spacing_m(wavelength_min_m: f64, radius_m: f64, target_radius_m: f64) -> f64 {
    wavelength_min_m * (radius_m - target_radius_m) / (4.0 * target_radius_m)
}

/// Half-angle (rad) out to which a Gaussian horn pair of half-power width `Θ` (rad) stays
/// within `floor_db` (dB, > 0) of boresight in two-way echo power. One horn's power pattern
/// is `G(θ) = 2^-(2θ/Θ)²`; the echo's power goes as `G²`, i.e. `−6.02 (2θ/Θ)²` dB, so
/// `θ_e = (Θ/2) sqrt(floor_db / 6.02)`: 10.0° for the half-power half-angle of a 20° horn at
/// 6.02 dB, 22.3° at 30 dB; at most 90°.
pub fn beam_extent_half_angle_rad(beamwidth_rad: f64, floor_db: f64) -> f64 {
    (0.5 * beamwidth_rad * (floor_db / (20.0 * 2f64.log10())).sqrt())
        .min(std::f64::consts::FRAC_PI_2)
}

/// Beam-limited Nyquist spacing `Δ ≤ λ_min / (4 sin θ_e)` (m): a point seen at angle `θ`
/// from the track has a two-way phase history of spatial frequency `2k sin θ` (rad/m)
/// along it; points inside the beam's extent `|θ| ≤ θ_e` fill `|k_u| ≤ 4π sin θ_e / λ_min`,
/// and sampling at `Δ` replicates that band every `2π / Δ`, so the replicas (grating
/// lobes) stay clear of it when `2π/Δ ≥ 8π sin θ_e / λ_min`. Everything the horns light
/// within `floor_db` of boresight ([`beam_extent_half_angle_rad`]) images alias-free,
/// whatever the target extent; the paper's eqs. (8)-(9) ([`nyquist_spacing_m`]) bound the
/// angle by the geometry of aperture and target instead, so they are the tighter rule
/// for a wide aperture and the looser one for a small patch inside a wide beam.
pub fn beam_nyquist_spacing_m(wavelength_min_m: f64, extent_half_angle_rad: f64) -> f64 {
    wavelength_min_m / (4.0 * extent_half_angle_rad.sin())
}

/// Number of height slices that cover a vertical aperture `L_y` (m) with pitch no wider
/// than `Δ_y` (m): `ceil(L_y / Δ_y) + 1` (both edges scanned).
pub fn slice_count(aperture_m: f64, spacing_m: f64) -> usize {
    // Saturating: absurd inputs give usize::MAX, which the planner then refuses.
    ((aperture_m / spacing_m - 1e-9).ceil().max(0.0) as usize).saturating_add(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    // The paper's worked example (§III, facts.md): 8 GHz, 4 GHz, 20°, R = 0.5 m,
    // D = 0.5 x 0.3 m, L = 0.8 x 0.5 m, PRF 12 Hz.
    #[test]
    fn paper_figures() {
        let theta = 20f64.to_radians();
        assert!((range_resolution_m(4e9) - 0.03747).abs() < 5e-6);
        let lc = wavelength_m(8e9, 1.0);
        assert!((cross_range_resolution_beam_m(lc, theta) - 0.0537).abs() < 5e-5);
        assert!((scan_extension_m(0.5, theta) - 0.0882).abs() < 5e-5);
        let lmin = wavelength_m(10e9, 1.0);
        let dx = nyquist_spacing_m(lmin, 0.8, 0.5, 0.5);
        let dy = nyquist_spacing_m(lmin, 0.5, 0.3, 0.5);
        assert!((dx - 0.00946).abs() < 5e-6, "{dx}");
        assert!((dy - 0.0120).abs() < 5e-5, "{dy}");
        assert!((max_speed_mps(dx, 12.0) - 0.1135).abs() < 5e-4);
        assert_eq!(slice_count(0.5, dy), 43);
        // Aperture-limited: l = 0.5..1.3 R matches range resolution from 8 to 3 GHz.
        let l8 = 0.5 * lc / (2.0 * range_resolution_m(4e9));
        assert!((l8 / 0.5 - 0.5).abs() < 0.01);
        let l3 = 0.5 * wavelength_m(3e9, 1.0) / (2.0 * range_resolution_m(4e9));
        assert!((l3 / 0.5 - 1.33).abs() < 0.01);
    }

    // The beam-extent rule: at the one-horn half-power level (3.01 dB each way, 6.02 dB
    // two-way) the extent is the half-power half-angle; 20° horns at 10 GHz and a 30 dB
    // floor give θ_e = 10° sqrt(30 / 6.0206) = 22.32°, Δ = 0.029979 / (4 sin θ_e) = 19.73 mm.
    #[test]
    fn beam_extent_figures() {
        let th = 20f64.to_radians();
        let half = beam_extent_half_angle_rad(th, 20.0 * 2f64.log10());
        assert!((half - 0.5 * th).abs() < 1e-15 * th);
        let e = beam_extent_half_angle_rad(th, 30.0);
        assert!((e.to_degrees() - 22.322).abs() < 1e-3, "{}", e.to_degrees());
        let d = beam_nyquist_spacing_m(wavelength_m(10e9, 1.0), e);
        assert!((d - 0.019_73).abs() < 1e-5, "{d}");
        // The two rules cross: for the paper's wide aperture eqs. (8)-(9) are tighter, for
        // a 5 cm patch with its own aperture the beam rule is.
        let lmin = wavelength_m(10e9, 1.0);
        assert!(nyquist_spacing_m(lmin, 0.8, 0.5, 0.5) < d);
        assert!(nyquist_spacing_m(lmin, 0.23, 0.05, 0.5) > d);
    }

    // facts.md: a 0.5 m line at R = 0.5 m gives about 2 cm at 8 GHz (λ/4 / sin(atan(0.5))
    // = 2.096 cm); the small-angle limit is the beam rule; ρ → ∞ is stripmap.
    #[test]
    fn spotlight_and_sliding_figures() {
        let lc = wavelength_m(8e9, 1.0);
        let dth = angular_aperture_rad(0.5, 0.5);
        assert!((dth - 2.0 * 0.5f64.atan()).abs() < 1e-15);
        let d = cross_range_resolution_spotlight_m(lc, dth);
        assert!((d - 0.020_96).abs() < 5e-5, "{d}");
        let small = 1e-3;
        let ratio = cross_range_resolution_spotlight_m(lc, small)
            / cross_range_resolution_beam_m(lc, small);
        assert!((ratio - 1.0).abs() < 1e-6);
        let th = 20f64.to_radians();
        assert!((sliding_angular_aperture_rad(th, 0.5, 1.0) - 2.0 * th).abs() < 1e-15);
        assert!((sliding_angular_aperture_rad(th, 0.5, 1e12) - th).abs() < 1e-12);
    }

    #[test]
    fn dielectric_shrinks_the_spacing() {
        let a = nyquist_spacing_m(wavelength_m(10e9, 1.0), 0.8, 0.5, 0.5);
        let b = nyquist_spacing_m(wavelength_m(10e9, 4.0), 0.8, 0.5, 0.5);
        assert!((a / b - 2.0).abs() < 1e-12);
    }
}
