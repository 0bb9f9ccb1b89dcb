//! Echo synthesis: the raw (dechirped, deskewed) samples of one pulse.
//!
//! # Model
//! Each object gives one or more *specular contributions* `c`, each a path
//! `Tx → p_c → Rx` of length `L_c` (m) with a voltage amplitude `a_c(f)`:
//!
//! ```text
//! s_n = Σ_c a_c(f_n) · P_c · Γ_c(f_n) · exp(-j 2π f_n L_c / c) + n_n
//! ```
//!
//! with `P_c` the polarisation factor, `Γ_c` the reflection coefficient and `n_n` thermal
//! noise. The amplitude follows the radar equation, as a voltage ratio:
//!
//! ```text
//! point-like:  a = sqrt(G_t G_r) · λ · sqrt(σ) / ((4π)^{3/2} R_t R_r)
//! mirror face: a = sqrt(G_t G_r) · λ / (4π D),   D = |Rx - Tx'| (Tx' = Tx mirrored)
//! ```
//!
//! with the gains taken toward `p_c` from each antenna (two-way, common-offset geometry:
//! Tx and Rx apart, each with its own direction and distance), and `e_t`, `e_r` below the
//! polarisations the horns radiate toward it ([`HornPattern::polarisation_A`]: Ludwig's
//! co-polar field, transverse to the ray, plus any cross-polar lobes).
//!
//! * **Point**: σ given, isotropic, no depolarisation (`P = e_r · e_t`).
//! * **Sphere** (metal, radius a): two rays, each phase-exact per frequency
//!   (`x = ka = 2π f a / c`), for `x ≥ 2`; below, the exact series (see [`crate::mie`]):
//!   - *Specular*: at the bistatic specular point (where the normal n bisects the
//!     directions to Tx and Rx, found by fixed-point iteration), with the exact
//!     geometric-optics spreading of a spherical wave reflected by a sphere (Coddington's
//!     focal lengths `a cos θ / 2` in the plane of incidence and `a / (2 cos θ)` across it,
//!     θ the angle of incidence, `d_t`, `d_r` the distances from the point to Tx and Rx)
//!     and the PEC mirror's polarisation (tangential E flipped, normal E kept):
//!
//!     ```text
//!     sqrt(σ_eff) = sqrt(4π) d_t d_r / sqrt((d_t + d_r + 2 d_t d_r / (a cos θ)) (d_t + d_r + 2 d_t d_r cos θ / a))
//!     Γ(f) = -(1 + j / (2x)),    P = e_r · e_t - 2 (n · e_t)(n · e_r)
//!     ```
//!
//!     `σ_eff → π a²` in the far field (`d ≫ a`); at `d = 0.5 m`, `a = 25 mm` the near
//!     field takes 5 % off the amplitude. The factor `1 + j/(2x)` is the first curvature
//!     term of the specular part of the Mie series (checked against it at ka = 500, 2000).
//!   - *Creeping wave*: launched at the shadow boundary, it travels round the back of the
//!     sphere and leaves toward Rx. Path `L = sqrt(R_t² - a²) + sqrt(R_r² - a²) +
//!     a (2π - acos(a/R_t) - acos(a/R_r))` (R: distances from the centre; far-field
//!     monostatic `2R + πa`, i.e. `(π + 2) a` behind the specular return), amplitude as a
//!     point at the centre with `sqrt(σ) = √π a · C(x)`. `C` is the residue series of the
//!     Watson-transformed Mie series (Watson 1918; Nussenzveig 1965; Ruck et al. 1970
//!     §3.2.1.3), one mode of each kind, monostatic:
//!
//!     ```text
//!     C(x) = Σ_s C_s,   C_s = -(m / x) ν_s D_s exp(-jπ (ν_s - x)),   m = (x/2)^{1/3},   e^{+jωt}
//!     magnetic: ν = x + m τ + τ²/(60 m) + 3/(20 m τ),  τ = e^{-jπ/3} β_1,  D = e^{+j2π/3} / (β_1 Ai(-β_1)²)
//!     electric: ν = x + m τ + τ²/(60 m),               τ = e^{-jπ/3} α_1,  D = e^{-jπ/3} / Ai'(-α_1)²
//!     ```
//!
//!     with `Ai'(-β_1) = 0`, `Ai(-α_1) = 0` (A&S table 10.13). ν are the poles of the
//!     Mie coefficients `a_n`, `b_n` continued to complex order `ν = n + ½` (zeros of
//!     `ξ_ν'(x)` and `ξ_ν(x)`, see [`crate::mie`]), from the transition-region expansion
//!     of the Hankel functions (A&S 9.3.23 and its derivative) to first order beyond
//!     Fock's; the residues are Fock's, evaluated at these poles. `Im ν < 0` is the
//!     attenuation (nepers per radian travelled), `Re ν > x` the slower phase velocity.
//!     Multiple circuits (`e^{-2jπν}`, 0.3 % at x = 3) are dropped.
//!
//!     Bistatic (angle γ between the directions from the centre to Tx and Rx), the ring of
//!     exit points gives the near-backward law of the angular functions of [`crate::mie`],
//!     `π_n(-cos γ) ≈ (-1)^{n+1} n(n+1)/2 [J0(νγ) + J2(νγ)]`,
//!     `τ_n(-cos γ) ≈ (-1)^n n(n+1)/2 [J0(νγ) - J2(νγ)]` (Hilb's formula for the Legendre
//!     functions near θ = π, ν = n + ½), taken at the poles:
//!
//!     ```text
//!     Σ_s C_s [(J0(ν_s γ) ± J2(ν_s γ)) P_⊥ + (J0(ν_s γ) ∓ J2(ν_s γ)) P_∥]     (upper signs: magnetic)
//!     P_⊥ = (e_t · u)(e_r · u),   P_∥ = e_r · e_t - 2 (b · e_t)(b · e_r) - P_⊥
//!     ```
//!
//!     u the normal of the plane of Tx, Rx and the centre, b the bisector at the centre.
//!   - Against the Mie series (far field, `radar-model/tests/forward_model.rs`), error in
//!     σ, monostatic: ≤ 0.33 dB for 3 ≤ ka < 5, ≤ 0.16 dB for 5 ≤ ka < 8, ≤ 0.06 dB above
//!     ka = 8, 0.8 dB at ka = 2; bistatic up to γ = 0.5 rad, both polarisations: ≤ 0.32 dB
//!     for ka ≥ 3 (the suitcase scene has γ ≈ 0.16).
//!   - `ka < 2` (radius below λ/π): one point-like contribution at the centre with the
//!     exact bistatic Mie amplitudes, `S_⊥ P_⊥ + S_∥ P_∥`
//!     ([`crate::mie::pec_sphere_bistatic_normalised`]), the far-field law.
//! * **Link** (metal rod, radius a, length L): physical optics along the specular line,
//!   scaled by the exact series of an infinite conducting cylinder. The axis is cut into
//!   elements `ds ≤ λ_min / 8`; element k sits at the surface point facing the bisector of
//!   the Tx and Rx directions, with `sqrt(σ_k) = sqrt(k a cos θ_k) ds` (θ_k: angle between
//!   the bisector and the rod's broadside plane). Summed coherently, the elements give the
//!   physical-optics law `σ(θ) = k a L² cos θ · sinc²(k L sin θ)`, i.e. the broadside RCS
//!   2π a L²/λ, falling off away from broadside, and near field comes out right. Each
//!   element's echo is then multiplied, per frequency, by the 2x2 scattering matrix of the
//!   cylinder in its (u, v) basis, u the axis, v ⊥ u across the line of sight:
//!
//!   ```text
//!   P Γ(f) = (e_r·u)(e_t·u) F_TM(ka) + (e_r·v)(e_t·v) F_TE(ka)
//!   ```
//!
//!   with `F` the exact 2-D series over its optical limit ([`crate::cylinder`]; `|F|² =
//!   σ_2D / (π a)`, both → -1 for a thick rod), so at broadside the element sum is the exact
//!   2-D echo width times the finite-length factor `2 L² / λ` (Knott, Shaeffer & Tuley, *Radar Cross Section*, 1993, ch. 5),
//!   and HH, VV, HV and VH all come from the one matrix (a rod at 45° depolarises by
//!   `(F_TM − F_TE)/2`). The bistatic angle is taken at the bisector (the monostatic-bistatic
//!   equivalence, exact to O(γ²): γ ≈ 0.16 rad in the suitcase). End caps and end
//!   diffraction beyond physical optics are not modelled; the element sum's end points
//!   are the rod's physical-optics end waves (off broadside, where no element is
//!   specular, the rod images as its two ends, `tests/forward_model.rs`). Against gprMax's
//!   full wave (`tests/fullwave.rs`) the suitcase's rod is within 0.98 dB (TM) and 1.20 dB
//!   (TE) at broadside over 6-10 GHz; 14° off it the full wave's ends are up to 13 dB
//!   stronger than the model's (3.7 % of the broadside RCS).
//! * **Box faces**: each face that both antennas see reflects as a mirror (image source);
//!   its specular point p lies in the face's plane, and the face's physical optics over
//!   its Fresnel zone `F = sqrt(λ_c R_t R_r / (R_t + R_r))` scales the image's field: per
//!   in-plane axis the exact paraxial plate `T = [Φ*(√2 hi/F) − Φ*(√2 lo/F)] / (1 − j)`
//!   ([`crate::fresnel_integrals`]; 1 on a face much larger than F, 1/2 with p on an
//!   edge, `j A/F²` over both axes on a face much smaller than F: the far-field plate
//!   `σ = 4πA²/λ²` with its quarter-cycle lead).
//!
//!   *Edge waves* (`RadarScene::faces` = [`crate::FaceOptics::EdgeWaves`], the default):
//!   with A&S 7.3.9-10, `T = G + c(u_lo) e^{−jπu_lo²/2} − c(u_hi) e^{−jπu_hi²/2}` exactly,
//!   `G = (sgn u_hi − sgn u_lo)/2` the geometric reflection, `u = √2 x/F` each edge's
//!   Fresnel variable and `c` [`crate::fresnel_integrals::edge_wave`], smooth. The
//!   product of the two axes' sums is nine waves, each a contribution of its own at its own
//!   point: the specular point (where it lies on the face), each edge's point nearest it,
//!   each corner; each with its own exact path (so `e^{−jπu²/2}` is the path's, and over
//!   the band each edge images where it is), its point's shadows, and `c` per frequency
//!   (u ∝ √f). Far out of the specular zone an edge's wave is the physical-optics
//!   integral's end point, `a(x)/(jkΦ'(x))`: the paraxial `c` is corrected by
//!   `(x/ρ)/Φ'(x) · a(x)/a(p)` (the exact path's slope, the obliquity over both legs'
//!   lengths), and the horns' gain is taken at the wave's point, both per axis by the
//!   weight `u²/(1 + u²)` where the specular point lies on the face along that axis (within
//!   the zone the waves interfere as one return, whose gain is the specular point's),
//!   wholly where it lies off it (the face's field is then its edges' end points). An edge folding concavely into another face (a corner) has no
//!   wave: the fold's double bounce goes on past it. Against the physical-optics
//!   integral of a plate by quadrature (`tests/faces.rs`): within 0.02-2.3 % of the
//!   band's largest |T| for a 3 cm plate at 1.5 m, on boresight and 7.6° off specular,
//!   and a 20 x 10 cm plate at 0.5 m (the edges' beat) under a wide beam, where the smooth
//!   law is 57-139 % off; under a 20° beam 0.17 % and 7.8 % for the small plate, but
//!   17-28 % for the large one at 0.5 m, where the beam is narrower than the Fresnel zone
//!   and weighs each zone (no gain taken at the waves' points gives that; the smooth law
//!   is 63-65 % off there). Second-order paths keep the smooth law, and a face's first-order return takes
//!   it with `FaceOptics::Smooth`: one return at p scaled per axis by
//!   `[erf(√π hi/F) − erf(√π lo/F)] / 2` (its three limits, with its slope in frequency in
//!   the contribution's power law; no phase, no ripple; a face narrower than its Fresnel
//!   zone seen off its specular direction is then under-estimated, −37 dB at 7.6° for the
//!   3 cm plate). PTD's fringe waves (the wedge's exact edge diffraction beyond physical
//!   optics) and the links' end waves are not modelled: against gprMax's full wave
//!   (`tests/fullwave.rs`) a 5 cm plate 26.6° off its normal, where physical optics keeps
//!   a sidelobe null at 6.5-7 GHz, is 18-19 dB above the model there in V and in H (on the
//!   scale of its facing RCS the model is within 4.5 %). A face is left out when the bound
//!   of its nine waves' sum at f_c is below 1e-4, a wave only when below 1e-6: along an
//!   axis narrower than the zone the axis' waves nearly cancel, and leaving them out one
//!   by one undid that (a plate's 1 mm side face made a 3 cm plate 10-16 % too bright at
//!   10-13° off its normal).
//!
//!   The face is dimmed by the share of its zone (at each wave's point) which the opaque
//!   boxes standing between it and either
//!   antenna shadow (each box's shadow on the face plane a rectangle dimming by the smooth
//!   law, so a shadow edge dims the face as the face's own edge would under that law; a
//!   shadow edge sends no wave of its own). The shadows of spheres and links on faces (a
//!   few per cent of a Fresnel zone) are not modelled. Metal Γ = -1;
//!   absorber |Γ|² = `reflectivity_db`; plastic and dielectric: the Fresnel coefficients
//!   of [`crate::media`] at the face's incidence angle θ, with loss (`n = sqrt(ε_r (1 − j
//!   tan δ))`), of the half-space or, for a shell wall of thickness d, of the Airy slab,
//!   for both polarisations of the plane of incidence, weighted by the antennas' E-fields
//!   along them: `P Γ = (e_t·s)(e_r·s) R_TE(θ) + (e_t·p_i)(e_r·p_r) R_TM(θ)`, s the normal
//!   of the plane of incidence, `p_i`, `p_r` the in-plane directions of the incident and
//!   reflected E (Born & Wolf's convention; at normal incidence `R_TM = −R_TE` and this is
//!   `e_r·e_t R_TE`), the E-fields taken transverse to each antenna's ray (a horn looking
//!   askance at a face radiates no field along the ray). A TM-polarised wave at the
//!   Brewster angle is not reflected. Metal and absorber faces take the same weights with
//!   R_TE = −1, R_TM = 1 (the image dipole), times their Γ.
//! * **Occlusion** (shadowing): a point-like contribution whose straight Tx or Rx ray
//!   passes through an opaque object — a metal or absorber box, a metal sphere, a metal
//!   link — is dropped, so what stands behind another object is hidden. The rays are
//!   traced with parry3d against the scene's shapes in a bounding-volume hierarchy,
//!   built once per pulse ([`crate::Occluders`]). Diffraction into the shadow is not modelled. A plastic
//!   shell's wall facing the radar acts as a (non-reflecting) wall for what lies inside
//!   (below); its side walls do not delay.
//! * **Walls** ([`crate::Wall`], slabs normal to world x): the front face reflects as a
//!   box face does, with the lossy Airy slab coefficients of [`crate::media::slab`] for TE
//!   and TM weighted by the antennas' E-fields along them. A point-like contribution whose Tx or Rx leg crosses
//!   the wall follows the refracted ray ([`crate::media::SlabPath`], Snell): its path is
//!   the optical length `L_air + Re(n) L_slab` and each crossing multiplies the echo by
//!   the slab transmission with its phase thickness removed (interface losses, internal
//!   multiple reflections, absorption). TE and TM are averaged (they differ by < 4 % in
//!   amplitude up to 20° incidence for ε_r ≤ 4); the spreading keeps the straight-line
//!   distances (the refraction's change of the ray-tube divergence is not modelled).
//!
//! * **Second-order paths** (`RadarScene::bounces` = [`crate::Bounces::Two`]): every
//!   contribution above is built once more with the Rx replaced by its image in each box
//!   face (`Tx → q → face → Rx`, q any object or another face), and with the Tx replaced by
//!   its image (`Tx → face → q → Rx`, q an object: the face-face paths are counted once),
//!   by the image method ([`crate::multipath`]): the unfolded path's spreading, gains,
//!   polarisation and delays are the first-order model's; the bounce's hit point must lie
//!   on the face (the same Fresnel-zone edge taper), both real legs in sight, and the face
//!   reflects by its own law (metal, absorber, Fresnel per polarisation). Object-object
//!   paths of points and metal spheres, `Tx → q₁ → q₂ → Rx`, follow the ray tube of
//!   geometrical optics through both specular points (in [`crate::multipath`]); links
//!   (physical-optics elements, not rays) and creeping waves take no part in them. A
//!   wall's front face is a mirror too, by its lossy slab's law (a leg that ends on it
//!   does not pass through the wall, so no wall refracts it).
//!
//! Noise: circular complex Gaussian per sample with `E|n|² = σ_n²` ([`NoiseSpec`]).

use crate::antenna::{Antenna, HornPattern};
use crate::cylinder::{cylinder_ka, pec_cylinder_factors};
use crate::fresnel_integrals::{edge_wave, face_taper, sgn};
use crate::media::{Dielectric, PlanePolarisation, SlabPath, fresnel, slab};
use crate::mie::{pec_sphere_backscatter_normalised, pec_sphere_bistatic_normalised};
use crate::multipath::{
    self, Face, FaceLaw, MirrorHit, Node, Pair, Side, radiated, sphere_specular_point,
};
use crate::noise::complex_gaussian;
use crate::raycast::Occluders;
use crate::receiver::ReceiverSpec;
use crate::scene::{Bounces, FaceOptics, RadarScene, Scatterer};
use crate::{Complex32, Complex64, RadarError, SPEED_OF_LIGHT_MPS, Vec3, Waveform};
use rand_core::Rng;
use std::f64::consts::{PI, TAU};

/// Thermal noise per raw sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSpec {
    /// RMS of the complex noise per sample, sqrt(E|n|²) (voltage ratio).
    pub sigma: f64,
}

impl NoiseSpec {
    /// The noise that gives `snr_db` to a reference echo of amplitude `reference_amplitude`
    /// after compressing `samples` samples with a rectangular window:
    /// `SNR = N a_ref² / σ_n²`, so `σ_n = a_ref sqrt(N) / 10^(snr_db/20)`.
    pub fn from_snr_db(snr_db: f64, reference_amplitude: f64, samples: usize) -> Self {
        Self {
            sigma: reference_amplitude * (samples as f64).sqrt() / 10f64.powf(snr_db / 20.0),
        }
    }
}

/// Reflection law of one contribution.
#[derive(Debug, Clone, Copy)]
enum Reflection {
    /// Frequency-independent real coefficient.
    Constant(f64),
    /// A dielectric face (a wall's, a shell's or a block's) at incidence `theta` (rad): a slab
    /// of `material` and thickness `d` (m), or the half-space when `d` is `None`, with
    /// the angle-dependent, lossy Fresnel coefficients of both polarisations weighted by the
    /// antennas' E-fields along them, `w_te R_TE − w_tm R_TM` (see [`face_weights`]; at
    /// normal incidence `R_TM = −R_TE` in the convention of [`crate::media`]).
    Face {
        material: Dielectric,
        d: Option<f64>,
        theta: f64,
        w_te: f64,
        w_tm: f64,
    },
    /// Sphere of radius `a` (m), specular ray: [`sphere_specular_factor`] for
    /// ka ≥ [`SPHERE_RAY_MIN_KA`], else 0.
    SphereSpecular { a: f64 },
    /// Sphere creeping wave at bistatic angle `gamma` (rad) with polarisation factors
    /// `p_perp`, `p_par` ([`creeping_bistatic`]) for ka ≥ [`SPHERE_RAY_MIN_KA`], else 0.
    SphereCreeping {
        a: f64,
        gamma: f64,
        p_perp: f64,
        p_par: f64,
    },
    /// Link (PEC cylinder of radius `a`, m) element: `w_tm F_TM + w_te F_TE`, the exact
    /// series factors of [`crate::cylinder::pec_cylinder_factors`] weighted by the
    /// polarisation along (`w_tm = (e_r·u)(e_t·u)`) and across (`w_te = (e_r·v)(e_t·v)`) the
    /// axis: one row of the element's 2x2 scattering matrix in the antennas' basis.
    Cylinder { a: f64, w_tm: f64, w_te: f64 },
    /// Small sphere at its centre: the exact bistatic Mie amplitudes `S_⊥ P_⊥ + S_∥ P_∥`
    /// at bistatic angle `gamma` (rad) for ka < [`SPHERE_RAY_MIN_KA`], else 0.
    SphereMie {
        a: f64,
        gamma: f64,
        p_perp: f64,
        p_par: f64,
    },
}

/// Largest spacing (Hz) of the knots at which [`Reflection::fill`] evaluates the sphere's
/// creeping-wave and small-sphere Mie factors exactly; in between, cubic Lagrange
/// interpolation in frequency. The factors are smooth on the scale of the band (their
/// propagation phase is in the contribution's path), so the interpolation error is
/// about `h⁴ |d⁴F/df⁴| / 128` for knots h apart: below 1e-4 of max |F| (−80 dB, far below
/// the model's own error against the Mie series) for h ≤ 260 MHz, a 6 cm sphere at 4-8 GHz
/// being the worst case tested.
const KNOT_STEP_HZ: f64 = 260e6;

/// Samples between knots: the most that keeps them within [`KNOT_STEP_HZ`] (≥ 1).
fn knot_spacing(w: &Waveform) -> usize {
    let k = (KNOT_STEP_HZ / w.frequency_step_hz()).floor();
    if k.is_finite() && k >= 1.0 {
        (k as usize).min(1 << 16)
    } else {
        1
    }
}

/// Largest turn (rad) of a cylinder factor's creeping-wave phase between two knots: with
/// cubic interpolation, an error of about `0.3⁴ / 128 = 6e-5` of the creeping wave's size.
const CYLINDER_KNOT_PHASE_RAD: f64 = 0.3;

/// Largest knot spacing of the cylinder factors relative to the frequency: thin rods' factors
/// vary on the scale of f itself (`ln(ka)/sqrt(ka)`), so cubic interpolation errs by about
/// `0.1⁴ / 128` relative.
const CYLINDER_KNOT_RELATIVE: f64 = 0.1;

/// The knot samples for `n` samples `k` apart: 0, k, 2k, ... and the last sample.
fn knots(n: usize, k: usize) -> Vec<usize> {
    (0..n)
        .step_by(k.max(1))
        .chain((n > 0 && !(n - 1).is_multiple_of(k.max(1))).then_some(n - 1))
        .collect()
}

/// Cubic Lagrange interpolation of the values `vals` at the sample indices `knots` onto
/// every sample of `out` (the 4 knots around each sample, shifted inwards at the ends);
/// with fewer than 4 knots, the nearest knot's value.
fn interpolate_knots(knots: &[usize], vals: &[Complex64], out: &mut [Complex64]) {
    for (i, o) in out.iter_mut().enumerate() {
        let seg = knots.partition_point(|&k| k <= i).saturating_sub(1);
        if knots.len() < 4 {
            *o = vals[seg.min(vals.len() - 1)];
            continue;
        }
        let j0 = seg.saturating_sub(1).min(knots.len() - 4);
        let xs = &knots[j0..j0 + 4];
        let x = i as f64;
        let mut acc = Complex64::new(0.0, 0.0);
        for a in 0..4 {
            let mut l = 1.0;
            for b in 0..4 {
                if a != b {
                    l *= (x - xs[b] as f64) / (xs[a] as f64 - xs[b] as f64);
                }
            }
            acc += vals[j0 + a] * l;
        }
        *o = acc;
    }
}

/// `[F_TM, F_TE]` of a PEC cylinder of radius `a` (m) at every sample of `w`
/// ([`crate::cylinder::pec_cylinder_factors`]), exact at knots and interpolated between.
/// The factors are smooth in frequency (the surface path carries the propagation phase) on
/// two scales: the creeping wave inside the series turns their phase by about
/// `(π + 2) Δ(ka)` (its extra path round the back), and thin rods vary like `ln(ka)/sqrt(ka)`.
/// Knots are at most [`KNOT_STEP_HZ`], [`CYLINDER_KNOT_PHASE_RAD`] of the creeping phase and
/// [`CYLINDER_KNOT_RELATIVE`] of the frequency apart.
fn cylinder_tables(a: f64, w: &Waveform) -> [Vec<Complex64>; 2] {
    let n = w.samples;
    let exact = |i: usize| pec_cylinder_factors(cylinder_ka(a, w.frequency_hz(i)));
    let step_hz = KNOT_STEP_HZ
        .min(CYLINDER_KNOT_PHASE_RAD * SPEED_OF_LIGHT_MPS / (TAU * (PI + 2.0) * a.abs()));
    let df = w.frequency_step_hz();
    let mut at = vec![0];
    while let Some(&i) = at.last() {
        if i + 1 >= n {
            break;
        }
        let h = step_hz.min(CYLINDER_KNOT_RELATIVE * w.frequency_hz(i)) / df;
        let h = if h.is_finite() && h >= 1.0 {
            h as usize
        } else {
            1
        };
        at.push((i + h).min(n - 1));
    }
    if at.len() < 4 || at.len() * 2 > n {
        let (tm, te): (Vec<_>, Vec<_>) = (0..n).map(exact).unzip();
        return [tm, te];
    }
    let (tm_k, te_k): (Vec<_>, Vec<_>) = at.iter().map(|&i| exact(i)).unzip();
    let zero = Complex64::new(0.0, 0.0);
    let (mut tm, mut te) = (vec![zero; n], vec![zero; n]);
    interpolate_knots(&at, &tm_k, &mut tm);
    interpolate_knots(&at, &te_k, &mut te);
    [tm, te]
}

/// Re-anchor complex recurrences every this many samples (rounding drift ~1e-15 per step).
const ANCHOR: usize = 32;

/// Frequencies across the band at which a pattern that changes with frequency is evaluated
/// exactly (linear between them; [`EchoModel::noiseless_echo`]).
const PATTERN_NODES: usize = 17;

impl Reflection {
    /// The coefficient at every sample frequency of `w`, into `out` (length `w.samples`):
    /// what [`Reflection::at`] gives, computed with fewer transcendental functions
    /// (recurrences for the slab's phase, knots for the sphere factors).
    fn fill(&self, w: &Waveform, out: &mut [Complex64]) {
        let k = knot_spacing(w);
        match *self {
            Reflection::Constant(g) => out.fill(Complex64::new(g, 0.0)),
            Reflection::Face { d: None, .. } => out.fill(self.at(w.start_frequency_hz)),
            Reflection::Face {
                material,
                d: Some(d),
                theta,
                w_te,
                w_tm,
            } => {
                // R_x = r_x (1 − e) / (1 − r_x² e), e = e^{−2jδ}, δ = k0 n cos θ_t d ∝ f.
                let fr = fresnel(Complex64::new(1.0, 0.0), material.index(), theta);
                let delta_per_hz = material.index() * fr.cos_t * (TAU * d / SPEED_OF_LIGHT_MPS);
                let j = Complex64::new(0.0, 1.0);
                let e_at = |f: f64| (-2.0 * j * delta_per_hz * f).exp();
                let step = e_at(w.frequency_step_hz());
                let one = Complex64::new(1.0, 0.0);
                let slab = |r: Complex64, e: Complex64| r * (one - e) / (one - r * r * e);
                let mut e = one;
                for (i, o) in out.iter_mut().enumerate() {
                    if i % ANCHOR == 0 {
                        e = e_at(w.frequency_hz(i));
                    }
                    *o = slab(fr.r_te, e) * w_te - slab(fr.r_tm, e) * w_tm;
                    e *= step;
                }
            }
            Reflection::Cylinder { a, w_tm, w_te } => {
                let [tm, te] = cylinder_tables(a, w);
                for ((o, tm), te) in out.iter_mut().zip(&tm).zip(&te) {
                    *o = tm * w_tm + te * w_te;
                }
            }
            // Knots only where the band lies on one side of the switch between the ray
            // and Mie models (a jump in frequency that no interpolation may cross).
            Reflection::SphereCreeping { a, .. } | Reflection::SphereMie { a, .. }
                if k > 1
                    && out.len() > 3 * k
                    && (sphere_ka(a, w.start_frequency_hz) >= SPHERE_RAY_MIN_KA)
                        == (sphere_ka(a, w.frequency_hz(out.len() - 1)) >= SPHERE_RAY_MIN_KA) =>
            {
                let knots = knots(out.len(), k);
                let vals: Vec<Complex64> =
                    knots.iter().map(|&i| self.at(w.frequency_hz(i))).collect();
                interpolate_knots(&knots, &vals, out);
            }
            _ => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = self.at(w.frequency_hz(i));
                }
            }
        }
    }

    fn at(&self, f: f64) -> Complex64 {
        match *self {
            Reflection::Constant(g) => Complex64::new(g, 0.0),
            Reflection::Face {
                material,
                d,
                theta,
                w_te,
                w_tm,
            } => {
                let (r_te, r_tm) = match d {
                    Some(d) => (
                        slab(&material, d, f, theta, PlanePolarisation::Te).0,
                        slab(&material, d, f, theta, PlanePolarisation::Tm).0,
                    ),
                    None => {
                        let fr = fresnel(Complex64::new(1.0, 0.0), material.index(), theta);
                        (fr.r_te, fr.r_tm)
                    }
                };
                r_te * w_te - r_tm * w_tm
            }
            Reflection::Cylinder { a, w_tm, w_te } => {
                let (tm, te) = pec_cylinder_factors(cylinder_ka(a, f));
                tm * w_tm + te * w_te
            }
            Reflection::SphereSpecular { a } => {
                let ka = sphere_ka(a, f);
                if ka >= SPHERE_RAY_MIN_KA {
                    sphere_specular_factor(ka)
                } else {
                    Complex64::new(0.0, 0.0)
                }
            }
            Reflection::SphereCreeping {
                a,
                gamma,
                p_perp,
                p_par,
            } => {
                let ka = sphere_ka(a, f);
                if ka >= SPHERE_RAY_MIN_KA {
                    creeping_bistatic(ka, gamma, p_perp, p_par)
                } else {
                    Complex64::new(0.0, 0.0)
                }
            }
            Reflection::SphereMie {
                a,
                gamma,
                p_perp,
                p_par,
            } => {
                let ka = sphere_ka(a, f);
                if ka < SPHERE_RAY_MIN_KA {
                    // Only bad radii (≤ 0, NaN) fail here; the NaN is caught as a
                    // non-finite echo sample.
                    pec_sphere_bistatic_normalised(ka, gamma)
                        .map_or(Complex64::new(f64::NAN, f64::NAN), |(perp, par)| {
                            perp * p_perp + par * p_par
                        })
                } else {
                    Complex64::new(0.0, 0.0)
                }
            }
        }
    }
}

/// Below this electrical size ka the sphere is modelled by its exact Mie amplitude at the
/// centre instead of the specular and creeping rays (see the module docs).
pub const SPHERE_RAY_MIN_KA: f64 = 2.0;

/// First zero of Ai'(-x), β_1 (A&S table 10.13; DLMF table 9.9.1).
const AIRY_BETA_1: f64 = 1.018_792_971_647_471;
/// Ai(-β_1) (A&S table 10.13).
const AIRY_AI_AT_BETA_1: f64 = 0.535_656_656_015_700;
/// First zero of Ai(-x), α_1 (A&S table 10.13).
const AIRY_ALPHA_1: f64 = 2.338_107_410_459_767;
/// Ai'(-α_1) (A&S table 10.13).
const AIRY_DAI_AT_ALPHA_1: f64 = 0.701_210_822_720_691;

/// ka = 2π f a / c for radius `a` (m) at `f` (Hz).
pub(crate) fn sphere_ka(a: f64, f: f64) -> f64 {
    TAU * f * a / SPEED_OF_LIGHT_MPS
}

/// Reflection factor of the sphere's specular ray, `-(1 + j / (2 ka))` (dimensionless):
/// Γ = -1 with the first curvature term of the Mie series' specular part.
pub fn sphere_specular_factor(ka: f64) -> Complex64 {
    -Complex64::new(1.0, 0.5 / ka)
}

/// The creeping-wave factor `C(ka)` (dimensionless, `e^{+jωt}`): the creeping return of a
/// sphere, monostatic and in the far field, is that of a point at the centre with
/// `sqrt(σ) = √π a C(ka)` delayed by the path `2R + πa` (see the module docs for the
/// formula and its validity). Meaningful for ka ≳ 1.
pub fn sphere_creeping_factor(ka: f64) -> Complex64 {
    let [(magnetic, _), (electric, _)] = creeping_modes(ka);
    magnetic + electric
}

/// The two creeping modes `(C_s, ν_s)`, magnetic then electric (module docs).
fn creeping_modes(ka: f64) -> [(Complex64, Complex64); 2] {
    let m = (0.5 * ka).cbrt();
    let rot = Complex64::from_polar(1.0, -PI / 3.0);
    let minus_j_pi = Complex64::new(0.0, -PI);
    let mode = |tau: Complex64, extra: Complex64, d: Complex64| {
        let nu = tau * m + tau * tau / (60.0 * m) + extra + ka;
        (nu * d * (minus_j_pi * (nu - ka)).exp() * (-m / ka), nu)
    };
    let tau_m = rot * AIRY_BETA_1;
    [
        mode(
            tau_m,
            3.0 / (20.0 * m * tau_m),
            Complex64::from_polar(
                1.0 / (AIRY_BETA_1 * AIRY_AI_AT_BETA_1 * AIRY_AI_AT_BETA_1),
                2.0 * PI / 3.0,
            ),
        ),
        mode(
            rot * AIRY_ALPHA_1,
            Complex64::new(0.0, 0.0),
            Complex64::from_polar(1.0 / (AIRY_DAI_AT_ALPHA_1 * AIRY_DAI_AT_ALPHA_1), -PI / 3.0),
        ),
    ]
}

/// The creeping factor at bistatic angle `gamma` (rad) for the polarisation factors
/// `p_perp` (E across the plane of Tx, Rx and the centre) and `p_par` (in it):
/// `Σ_s C_s [(J0(ν_s γ) ± J2(ν_s γ)) P_⊥ + (J0 ∓ J2) P_∥]`, upper signs magnetic.
fn creeping_bistatic(ka: f64, gamma: f64, p_perp: f64, p_par: f64) -> Complex64 {
    let [(cm, nm), (ce, ne)] = creeping_modes(ka);
    let (j0m, j2m) = (bessel_j(0, nm * gamma), bessel_j(2, nm * gamma));
    let (j0e, j2e) = (bessel_j(0, ne * gamma), bessel_j(2, ne * gamma));
    cm * ((j0m + j2m) * p_perp + (j0m - j2m) * p_par)
        + ce * ((j0e - j2e) * p_perp + (j0e + j2e) * p_par)
}

/// The model's normalised far-field monostatic backscatter amplitude of a metal sphere,
/// `S = s / (√π a)` referenced to the centre (`σ = π a² |S|²`, `e^{+jωt}`), to compare
/// with [`crate::mie::pec_sphere_backscatter_normalised`]: for ka ≥
/// [`SPHERE_RAY_MIN_KA`] the specular ray `Γ e^{+2jka}` plus the creeping ray
/// `C e^{-jπka}`, below it the Mie series itself.
pub fn sphere_model_normalised(ka: f64) -> Result<Complex64, RadarError> {
    RadarError::require_positive("ka", ka)?;
    if ka < SPHERE_RAY_MIN_KA {
        return pec_sphere_backscatter_normalised(ka);
    }
    Ok(
        sphere_specular_factor(ka) * Complex64::from_polar(1.0, 2.0 * ka)
            + sphere_creeping_factor(ka) * Complex64::from_polar(1.0, -PI * ka),
    )
}

/// Bessel function `J_n(z)` of complex argument with `Re z ≥ 0`, `|Im z|` of order 1: the
/// power series (DLMF 10.2.2) for `|z| ≤ 20` (cancellation: absolute error about
/// `1e-16 e^{|z|} / (2π|z|)`, 4e-10 at |z| = 20), else Hankel's expansion (A&S 9.2.5,
/// 9.2.9-10) to the (8z)^{-9} term (error below 2e-11 at |z| = 20).
fn bessel_j(n: u32, z: Complex64) -> Complex64 {
    let nf = f64::from(n);
    let z_abs = z.norm();
    if z_abs <= 20.0 {
        let q = -z * z * 0.25;
        let mut term = (z * 0.5).powu(n) / (1..=n).map(f64::from).product::<f64>();
        let mut sum = term;
        for k in 1..200 {
            let kf = f64::from(k);
            term = term * q / (kf * (kf + nf));
            sum += term;
            // |term| < 1e-17 |sum|, compared squared (no square roots in the loop).
            if term.norm_sqr() < 1e-34 * sum.norm_sqr() && kf > 0.5 * z_abs {
                break;
            }
        }
        sum
    } else {
        let mu = 4.0 * nf * nf;
        let (mut p, mut q) = (Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0));
        let mut term = Complex64::new(1.0, 0.0);
        for k in 1..=9u32 {
            let kf = f64::from(k);
            let odd = 2.0 * kf - 1.0;
            term = term * (mu - odd * odd) / (kf * 8.0 * z);
            // P takes the even terms, Q the odd ones, with alternating signs.
            match k % 4 {
                1 => q += term,
                2 => p -= term,
                3 => q -= term,
                _ => p += term,
            }
        }
        let chi = z - (0.5 * nf + 0.25) * PI;
        (Complex64::new(2.0 / PI, 0.0) / z).sqrt() * (p * chi.cos() - q * chi.sin())
    }
}

/// How a box face reflects `pair`'s path at `p` (m): the polarisation factor on the
/// amplitude and the reflection per frequency. A metal face: the image dipole's
/// polarisation, −(w_te + w_tm) with the −1 in Γ; a dielectric one: the lossy Fresnel law
/// of both polarisations at the incidence there.
fn face_reflection(pair: &Pair, p: &Vec3, face: &Face) -> (f64, Reflection) {
    let (theta, w_te, w_tm) = face_weights(pair, p, &face.normal);
    match face.law {
        FaceLaw::Constant(g) => (w_te + w_tm, Reflection::Constant(g)),
        FaceLaw::Dielectric { material, d } => (
            1.0,
            Reflection::Face {
                material,
                d,
                theta,
                w_te,
                w_tm,
            },
        ),
    }
}

/// The co-polar factor of a mirror reflection in the plane normal to the unit vector `n`:
/// `e_r · (e_t - 2 (n·e_t) n)` (a PEC reflects the tangential E with Γ = -1 and keeps the
/// normal part; the -1 is in Γ).
fn mirror_polarisation(e_t: &Vec3, e_r: &Vec3, n: &Vec3) -> f64 {
    e_r.dot(e_t) - 2.0 * n.dot(e_t) * n.dot(e_r)
}

/// One specular path.
#[derive(Debug, Clone)]
struct Contribution {
    /// Tx → p → Rx path length (m).
    path_m: f64,
    /// Amplitude at the centre frequency, including gains, spreading and polarisation.
    amp_c: f64,
    /// `a(f) = amp_c (f / f_c)^freq_exponent`.
    freq_exponent: f64,
    reflection: Reflection,
    /// The mirror's reflection on a second-order path's bounce off a face (`None`: no
    /// mirror), a factor on `reflection`.
    bounce: Option<Reflection>,
    /// A face's wave of its physical optics (`None`: not one), a factor on `reflection`.
    edge: Option<EdgeWave>,
    /// Wall passages of the legs: (material, thickness m, incidence angle rad).
    transits: Vec<Transit>,
    /// Where the path meets the real antennas, and which of its legs walls may refract.
    ends: Ends,
}

/// One wave of a box face's physical optics (module docs, "Edge waves"): the product over
/// the face's two in-plane axes of each axis' term, its geometric reflection or one of its
/// edges' waves ([`edge_wave`], whose Fresnel variable grows as `√f`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct EdgeWave {
    /// Per axis, the edge's Fresnel variable at the centre frequency, `u = √2 x / F` (`x`
    /// the edge's offset from the specular point, m; `F` the Fresnel radius), or NaN for
    /// the axis' geometric term.
    u_c: [f64; 2],
    /// The product of the axes' signs and geometric factors: an upper edge's wave enters
    /// with −1, a lower one's with +1, a geometric term with `(sgn u_hi − sgn u_lo)/2`.
    sign: f64,
}

impl EdgeWave {
    /// True when some axis' term is an edge's (the factor changes with frequency).
    fn has_edge(&self) -> bool {
        self.u_c.iter().any(|u| !u.is_nan())
    }

    /// Its factor at every sample of `w`, multiplied into `out`, each axis' edge wave
    /// from the pulse's `tables`.
    fn multiply_into(&self, w: &Waveform, out: &mut [Complex64], tables: &mut EdgeTables) {
        for o in out.iter_mut() {
            *o *= self.sign;
        }
        for u in self.u_c.iter().filter(|u| !u.is_nan()) {
            for (o, e) in out.iter_mut().zip(tables.table(w, *u)) {
                *o *= e;
            }
        }
    }
}

/// One pulse's edge waves per sample, by their Fresnel variable at the centre frequency: an
/// edge's wave enters its own and two corners' contributions, and is computed once.
#[derive(Debug, Default)]
struct EdgeTables {
    /// (`u_c`'s bits, [`edge_wave`]`(u_c √(f/f_c))` per sample).
    tables: Vec<(u64, Vec<Complex64>)>,
}

impl EdgeTables {
    /// The table of `u_c`: exact at the knots of [`knot_spacing`], cubic between (it is
    /// smooth in `√f`).
    fn table(&mut self, w: &Waveform, u_c: f64) -> &[Complex64] {
        let key = u_c.to_bits();
        let i = match self.tables.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let fc = w.center_frequency_hz();
                let knots = knots(w.samples, knot_spacing(w));
                let vals: Vec<Complex64> = knots
                    .iter()
                    .map(|&i| edge_wave(u_c * (w.frequency_hz(i) / fc).sqrt()))
                    .collect();
                let mut t = vec![Complex64::new(0.0, 0.0); w.samples];
                interpolate_knots(&knots, &vals, &mut t);
                self.tables.push((key, t));
                self.tables.len() - 1
            }
        };
        &self.tables[i].1
    }
}

/// Where a path meets the real antennas' rays.
#[derive(Debug, Clone, Copy)]
struct Ends {
    /// Where the horns' patterns were evaluated for `amp_c` (m), the Tx's and the Rx's: the
    /// scatter point, or a mirror's hit point. A pattern that changes with frequency is
    /// re-evaluated there across the band.
    look_tx: Vec3,
    look_rx: Vec3,
    /// The straight segments that walls between them refract and delay (m): the Tx's leg
    /// (antenna first), a mirror's inner leg, the Rx's leg (antenna first). None for a
    /// wall's own face.
    legs: [Option<(Vec3, Vec3)>; 3],
}

impl Ends {
    /// A scatter point `p` (m) seen straight from the antennas at `t` and `r`.
    fn direct(t: &Vec3, r: &Vec3, p: &Vec3) -> Self {
        Self {
            look_tx: *p,
            look_rx: *p,
            legs: [Some((*t, *p)), None, Some((*r, *p))],
        }
    }

    /// The scatter point `q` (m) of `pair`'s path, one leg bouncing off a mirror at `hit`.
    fn of(pair: &Pair, q: &Vec3, hit: Option<&(Side, MirrorHit)>) -> Self {
        let (t, r) = (pair.real_tx.p_WA, pair.real_rx.p_WA);
        match hit {
            None => Self::direct(&t, &r, q),
            Some((Side::Tx, h)) => Self {
                look_tx: h.at,
                look_rx: *q,
                legs: [Some((t, h.at)), Some((h.at, *q)), Some((r, *q))],
            },
            Some((Side::Rx, h)) => Self {
                look_tx: *q,
                look_rx: h.at,
                legs: [Some((t, *q)), Some((*q, h.at)), Some((r, h.at))],
            },
        }
    }

    /// A wall's face at `p`: no leg refracts.
    fn unrefracted(p: &Vec3) -> Self {
        Self {
            look_tx: *p,
            look_rx: *p,
            legs: [None; 3],
        }
    }
}

impl Reflection {
    /// A mirror's reflection ([`crate::multipath`]).
    fn of_mirror(h: &MirrorHit) -> Self {
        match h.law {
            FaceLaw::Constant(g) => Reflection::Constant(g),
            FaceLaw::Dielectric { material, d } => Reflection::Face {
                material,
                d,
                theta: h.theta,
                w_te: h.w_te,
                w_tm: h.w_tm,
            },
        }
    }
}

/// The forward model: scene + antennas + waveform → raw echoes.
#[derive(Debug, Clone)]
pub struct EchoModel {
    /// The sampled chirp.
    pub waveform: Waveform,
    /// Transmit horn pattern.
    pub tx_pattern: HornPattern,
    /// Receive horn pattern.
    pub rx_pattern: HornPattern,
    /// The scene.
    pub scene: RadarScene,
    /// Thermal noise (`None`: noiseless).
    pub noise: Option<NoiseSpec>,
    /// Tx–Rx coupling and the ADC ([`crate::receiver`]; the default: neither).
    pub receiver: ReceiverSpec,
}

/// One pass through a wall, with what does not depend on frequency computed once: the
/// interface coefficients (TE, TM), and the one-way phase thickness per hertz.
#[derive(Debug, Clone, Copy)]
struct Transit {
    r_te: Complex64,
    r_tm: Complex64,
    /// δ / f = 2π n d cos θ_t / c (complex for a lossy wall) (s).
    delta_per_hz: Complex64,
}

impl Transit {
    fn new(m: &Dielectric, d: f64, theta_i: f64) -> Self {
        let fr = crate::media::fresnel(Complex64::new(1.0, 0.0), m.index(), theta_i);
        Self {
            r_te: fr.r_te,
            r_tm: fr.r_tm,
            delta_per_hz: m.index() * fr.cos_t * (TAU * d / SPEED_OF_LIGHT_MPS),
        }
    }

    /// Transmission of the pass beyond its optical path at `f` (Hz): the Airy slab
    /// transmission `(1 − r²) e^{−jδ} / (1 − r² e^{−2jδ})` (mean of TE and TM, see
    /// [`crate::media::slab`]) with its real phase thickness `Re δ` removed, since the ray's
    /// optical path already carries the propagation phase; what is left is the interface
    /// loss, the multiple-reflection ripple and the absorption.
    #[cfg(test)]
    fn at(&self, f: f64) -> Complex64 {
        let delta = self.delta_per_hz * f;
        let j = Complex64::new(0.0, 1.0);
        let e2 = (-2.0 * j * delta).exp();
        let rest = (-j * Complex64::new(0.0, delta.im)).exp(); // e^{−jδ} · e^{+j Re δ}
        let one = Complex64::new(1.0, 0.0);
        let t = |r: Complex64| (one - r * r) * rest / (one - r * r * e2);
        0.5 * (t(self.r_te) + t(self.r_tm))
    }

    /// Multiply `out` (one value per sample of `w`) by [`Transit::at`] at each sample
    /// frequency; `e^{−2jδ}` and the absorption `e^{Im δ}` follow by recurrence in the
    /// sample index, re-anchored every [`ANCHOR`] samples.
    fn multiply_into(&self, w: &Waveform, out: &mut [Complex64]) {
        let j = Complex64::new(0.0, 1.0);
        let e2_at = |f: f64| (-2.0 * j * self.delta_per_hz * f).exp();
        // e^{−jδ} e^{+j Re δ} = e^{Im δ} (real).
        let rest_at = |f: f64| (self.delta_per_hz.im * f).exp();
        let df = w.frequency_step_hz();
        let (e2_step, rest_step) = (e2_at(df), rest_at(df));
        let one = Complex64::new(1.0, 0.0);
        let (r2_te, r2_tm) = (self.r_te * self.r_te, self.r_tm * self.r_tm);
        let (a_te, a_tm) = (one - r2_te, one - r2_tm);
        let (mut e2, mut rest) = (one, 1.0);
        for (i, o) in out.iter_mut().enumerate() {
            if i % ANCHOR == 0 {
                let f = w.frequency_hz(i);
                e2 = e2_at(f);
                rest = rest_at(f);
            }
            let t = 0.5 * rest * (a_te / (one - r2_te * e2) + a_tm / (one - r2_tm * e2));
            *o *= t;
            e2 *= e2_step;
            rest *= rest_step;
        }
    }
}

/// The incidence angle (rad) at a face of outward normal `nrm` of the ray from `tx` to the
/// specular point `p` (m), and the antennas' weights on the two polarisations of its plane
/// of incidence. With `k_i` the incident direction (Tx → p), `k_r` the reflected one
/// (p → Rx; the two and the normal are coplanar), `s = (n × k_i)/|n × k_i|` and the
/// in-plane unit vectors `p_i = s × k_i`, `p_r = s × k_r` (Born & Wolf's convention, in
/// which `r_TM = −r_TE` at normal incidence), and the antennas' E-fields taken transverse
/// to their rays (`ê_t ∝ e_t − (e_t·k_i) k_i`, `ê_r ∝ e_r − (e_r·k_r) k_r`: a horn looking
/// askance at the face radiates no field along the ray): the received field is
/// `(ê_t·s)(ê_r·s) R_TE + (ê_t·p_i)(ê_r·p_r) R_TM`, so `w_te = (ê_t·s)(ê_r·s)` and
/// `w_tm = −(ê_t·p_i)(ê_r·p_r)`. A perfect mirror (`R_TE = −1`, `R_TM = 1`) gives
/// `−(w_te + w_tm)`, the image dipole's field. At normal incidence no plane is defined;
/// the two share `ê_r·ê_t` equally (then `R_TM = −R_TE`: `ê_r·ê_t R_TE` either way).
fn face_weights(pair: &Pair, p: &Vec3, nrm: &Vec3) -> (f64, f64, f64) {
    let (tx, rx) = (&pair.tx, &pair.rx);
    let k_i = (p - tx.p_WA).normalize();
    let k_r = (rx.p_WA - p).normalize();
    let cos_i = k_i.dot(nrm).abs().min(1.0);
    let transverse = |e: Vec3, k: &Vec3| {
        let t = e - k * e.dot(k);
        if t.norm() > 1e-12 { t.normalize() } else { t }
    };
    let (e_t, e_r) = (
        transverse(pair.pol_tx(p), &k_i),
        transverse(pair.pol_rx(p), &k_r),
    );
    let s = nrm.cross(&k_i);
    if s.norm() < 1e-9 {
        let co = e_r.dot(&e_t);
        return (cos_i.acos(), 0.5 * co, 0.5 * co);
    }
    let s = s.normalize();
    let (p_i, p_r) = (s.cross(&k_i), s.cross(&k_r));
    let w_te = e_t.dot(&s) * e_r.dot(&s);
    let w_tm = -(e_t.dot(&p_i) * e_r.dot(&p_r));
    (cos_i.acos(), w_te, w_tm)
}

/// The share of a face's first Fresnel zone (radius `fresnel`, m, about the specular point
/// `p` on the face plane normal to world `axis`) that the opaque boxes `blockers` (centre,
/// edge lengths, m) leave lit for both antennas `t` and `r`. A box standing wholly between
/// an antenna and the face plane casts a shadow on the plane, taken as the bounding
/// rectangle of its corners' central projections from the antenna; the rectangle covers
/// the share of the zone the law of the face's own edges gives it
/// ([`crate::fresnel_integrals::face_taper`] per axis, so a shadow edge dims the face as the
/// face's edge there would; `1 −` that share lit); shadows of several boxes multiply, and
/// the worse antenna counts. 1 when nothing blocks. With the lit share's slope
/// `d ln / d ln f`, as the face's own taper has one.
fn fresnel_zone_lit(
    blockers: &[(Vec3, Vec3)],
    t: &Vec3,
    r: &Vec3,
    p: &Vec3,
    axis: usize,
    fresnel: f64,
) -> (f64, f64) {
    let plane = p[axis];
    let lit_from = |a: &Vec3| -> (f64, f64) {
        let (mut lit, mut slope) = (1.0, 0.0);
        for (c, size) in blockers {
            let (lo_a, hi_a) = (c[axis] - 0.5 * size[axis], c[axis] + 0.5 * size[axis]);
            // Wholly between the antenna and the plane (strictly: what rests on the face
            // does not shadow it).
            let (near, far) = (a[axis].min(plane), a[axis].max(plane));
            if !(lo_a > near && hi_a < far) {
                continue;
            }
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for k in 0..8 {
                let h = |bit: usize| if k & bit != 0 { 0.5 } else { -0.5 };
                let corner = c + size.component_mul(&Vec3::new(h(1), h(2), h(4)));
                let q = a + (corner - a) * ((plane - a[axis]) / (corner[axis] - a[axis]));
                for m in 0..3 {
                    lo[m] = lo[m].min(q[m]);
                    hi[m] = hi[m].max(q[m]);
                }
            }
            let (mut covered, mut dc) = (1.0, 0.0);
            for m in (0..3).filter(|&m| m != axis) {
                let (c, e) = face_taper(lo[m] - p[m], hi[m] - p[m], fresnel);
                covered *= c;
                dc += e;
            }
            let covered = covered.clamp(0.0, 1.0);
            lit *= 1.0 - covered;
            // d ln(1 − c)/d ln f = −c (d ln c/d ln f) / (1 − c).
            if covered < 1.0 {
                slope -= covered * dc / (1.0 - covered);
            }
        }
        (lit, slope)
    };
    let (a, b) = (lit_from(t), lit_from(r));
    if a.0 <= b.0 { a } else { b }
}

/// One sweep's phase-noise chain with its generator, behind one object (the echo's core
/// takes no generator type).
pub(crate) trait PhaseWalk {
    /// Every sample's phase error walked out to `delay_s` ([`crate::PhaseChain::advance`]).
    fn advance(&mut self, delay_s: f64) -> &[f64];
}

struct Walk<'a, R: Rng> {
    chain: crate::PhaseChain,
    rng: &'a mut R,
}

impl<R: Rng> PhaseWalk for Walk<'_, R> {
    fn advance(&mut self, delay_s: f64) -> &[f64] {
        self.chain.advance(delay_s, self.rng)
    }
}

impl EchoModel {
    /// Amplitude of a 1 m² point scatterer on boresight at range `range_m` seen by a
    /// monostatic pair with this model's patterns at the centre frequency:
    /// `a_ref = sqrt(G_t G_r) λ_c / ((4π)^{3/2} R²)`.
    pub fn reference_amplitude(&self, range_m: f64) -> f64 {
        let g = (self.tx_pattern.peak_gain() * self.rx_pattern.peak_gain()).sqrt();
        g * self.waveform.center_wavelength_m() / ((4.0 * PI).powf(1.5) * range_m * range_m)
    }

    /// The raw echo of one pulse fired from `tx` and received at `rx`. Noise is drawn
    /// from `rng` when the model has noise.
    ///
    /// A model with phase noise needs its own generator for it: [`Self::echo_with_phase_noise`].
    pub fn echo<R: Rng>(
        &self,
        tx: &Antenna,
        rx: &Antenna,
        rng: &mut R,
    ) -> Result<Vec<Complex32>, RadarError> {
        if self.receiver.phase_noise.is_some() {
            return Err(RadarError::NeedsGenerator {
                what: "phase noise",
                use_instead: "EchoModel::echo_with_phase_noise",
            });
        }
        self.echo_inner(tx, rx, rng, None)
    }

    /// [`Self::echo`] with the oscillator's phase noise ([`crate::receiver`]) drawn from
    /// `phase_rng` (thermal noise from `rng`); without phase noise in the model, `phase_rng`
    /// is not used.
    pub fn echo_with_phase_noise(
        &self,
        tx: &Antenna,
        rx: &Antenna,
        rng: &mut impl Rng,
        phase_rng: &mut impl Rng,
    ) -> Result<Vec<Complex32>, RadarError> {
        let mut walk = self.receiver.phase_noise.map(|p| Walk {
            chain: p.chain(self.waveform.samples),
            rng: phase_rng,
        });
        self.echo_inner(tx, rx, rng, walk.as_mut().map(|w| w as &mut dyn PhaseWalk))
    }

    fn echo_inner(
        &self,
        tx: &Antenna,
        rx: &Antenna,
        rng: &mut impl Rng,
        mut phase: Option<&mut dyn PhaseWalk>,
    ) -> Result<Vec<Complex32>, RadarError> {
        // The leakage over the straight path between the phase centres (crate::receiver),
        // the shortest delay of all: first along the phase-noise chain.
        let mut leak = Vec::new();
        if self.receiver.coupling > 0.0 {
            let d = (tx.p_WA - rx.p_WA).norm();
            let k = -TAU * d / SPEED_OF_LIGHT_MPS;
            let eps = phase
                .as_mut()
                .map(|w| w.advance(d / SPEED_OF_LIGHT_MPS).to_vec());
            leak = (0..self.waveform.samples)
                .map(|n| {
                    let f = self.waveform.frequency_hz(n);
                    let phi = match &eps {
                        Some(e) => k * f + e[n],
                        None => k * f,
                    };
                    Complex64::from_polar(self.receiver.coupling, phi)
                })
                .collect();
        }
        let mut out = self.noiseless_echo(tx, rx, phase);
        for (s, l) in out.iter_mut().zip(&leak) {
            *s += l;
        }
        if let Some(noise) = self.noise {
            for s in &mut out {
                *s += complex_gaussian(rng, noise.sigma);
            }
        }
        if let Some(adc) = self.receiver.adc {
            for s in &mut out {
                *s = adc.convert_iq(*s);
            }
        }
        out.iter()
            .map(|z| {
                if z.re.is_finite() && z.im.is_finite() {
                    Ok(Complex32::new(z.re as f32, z.im as f32))
                } else {
                    Err(RadarError::NonFinite {
                        what: "echo sample",
                        pulse: 0,
                    })
                }
            })
            .collect()
    }

    /// The two horns' far-field amplitudes toward the antenna-frame directions `dt`, `dr` at
    /// `f_hz`, multiplied with their signs (`±sqrt(G_t G_r)`: a pyramidal horn's odd
    /// sidelobes flip the echo's sign).
    fn two_way_gain(&self, tx: &Antenna, rx: &Antenna, dt: &Vec3, dr: &Vec3, f_hz: f64) -> f64 {
        self.tx_pattern.field_at(dt, &tx.e_A, f_hz) * self.rx_pattern.field_at(dr, &rx.e_A, f_hz)
    }

    /// Per sample, the two-way gain toward `ends` (the Tx's toward `look_tx`, the Rx's
    /// toward `look_rx`) over its value at the centre frequency, into
    /// `out`: evaluated exactly at [`PATTERN_NODES`] frequencies across the band and
    /// linearly between them (the patterns change smoothly with frequency; the error is
    /// pinned in the tests). False, `out` untouched, when neither pattern changes with
    /// frequency or the centre's gain is 0.
    fn pattern_ratio(&self, tx: &Antenna, rx: &Antenna, ends: &Ends, out: &mut [f64]) -> bool {
        if out.is_empty()
            || !(self.tx_pattern.varies_with_frequency() || self.rx_pattern.varies_with_frequency())
        {
            return false;
        }
        let w = &self.waveform;
        let (dt, _) = tx.look(&ends.look_tx);
        let (dr, _) = rx.look(&ends.look_rx);
        let g_c = self.two_way_gain(tx, rx, &dt, &dr, w.center_frequency_hz());
        if g_c.is_nan() || g_c == 0.0 {
            return false;
        }
        let n = out.len();
        let nodes = PATTERN_NODES.min(n.max(2));
        let mut at = [0.0; PATTERN_NODES];
        let (f_first, f_last) = (w.frequency_hz(0), w.frequency_hz(n.saturating_sub(1)));
        for (k, a) in at.iter_mut().enumerate().take(nodes) {
            let f = f_first + (f_last - f_first) * k as f64 / (nodes - 1) as f64;
            *a = self.two_way_gain(tx, rx, &dt, &dr, f) / g_c;
        }
        for (i, o) in out.iter_mut().enumerate() {
            let x = i as f64 * (nodes - 1) as f64 / (n - 1).max(1) as f64;
            let k = (x.floor() as usize).min(nodes - 2);
            let t = x - k as f64;
            *o = at[k] + t * (at[k + 1] - at[k]);
        }
        true
    }

    /// The noiseless echo in f64, before rounding to the stored f32 samples; with `phase`,
    /// each contribution carries the oscillator's phase change over its delay, walked out
    /// along the chain in increasing delay.
    pub(crate) fn noiseless_echo(
        &self,
        tx: &Antenna,
        rx: &Antenna,
        mut phase: Option<&mut dyn PhaseWalk>,
    ) -> Vec<Complex64> {
        let mut contributions = self.contributions(tx, rx);
        if phase.is_some() {
            contributions.sort_by(|a, b| a.path_m.total_cmp(&b.path_m));
        }
        let w = &self.waveform;
        let fc = w.center_frequency_hz();
        let mut out = vec![Complex64::new(0.0, 0.0); w.samples];
        let mut factor = vec![Complex64::new(0.0, 0.0); w.samples];
        // A mirror's reflection per sample, for second-order paths.
        let bounced = contributions.iter().any(|c| c.bounce.is_some());
        let mut mirror = vec![Complex64::new(0.0, 0.0); if bounced { w.samples } else { 0 }];
        let mut edge_tables = EdgeTables::default();
        // The per-sample pattern ratio, only where a pattern changes with frequency.
        let varies =
            self.tx_pattern.varies_with_frequency() || self.rx_pattern.varies_with_frequency();
        let mut ratio = vec![0.0; if varies { w.samples } else { 0 }];
        // (f_n / f_c)^e per distinct exponent e, computed once per pulse.
        let mut spreads: Vec<(f64, Vec<f64>)> = Vec::new();
        let mut cylinders: Vec<(f64, [Vec<Complex64>; 2])> = Vec::new();
        for c in &contributions {
            if !spreads.iter().any(|(e, _)| *e == c.freq_exponent) {
                let e = c.freq_exponent;
                let table = (0..w.samples)
                    .map(|n| (w.frequency_hz(n) / fc).powf(e))
                    .collect();
                spreads.push((e, table));
            }
        }
        for c in &contributions {
            let spread = spreads
                .iter()
                .find(|(e, _)| *e == c.freq_exponent)
                .map_or(&[][..], |(_, t)| &t[..]);
            // Everything but the propagation phase and the spreading, per sample.
            match c.reflection {
                // One table pair per link radius and pulse, shared by its elements.
                Reflection::Cylinder { a, w_tm, w_te } => {
                    let [tm, te] = match cylinders.iter().position(|(r, _)| *r == a) {
                        Some(i) => &cylinders[i].1,
                        None => {
                            cylinders.push((a, cylinder_tables(a, w)));
                            &cylinders[cylinders.len() - 1].1
                        }
                    };
                    for ((o, tm), te) in factor.iter_mut().zip(tm).zip(te) {
                        *o = tm * w_tm + te * w_te;
                    }
                }
                r => r.fill(w, &mut factor),
            }
            if let Some(b) = &c.bounce {
                b.fill(w, &mut mirror);
                for (o, m) in factor.iter_mut().zip(&mirror) {
                    *o *= m;
                }
            }
            if let Some(e) = &c.edge {
                e.multiply_into(w, &mut factor, &mut edge_tables);
            }
            for t in &c.transits {
                t.multiply_into(w, &mut factor);
            }
            if self.pattern_ratio(tx, rx, &c.ends, &mut ratio) {
                for (o, r) in factor.iter_mut().zip(&ratio) {
                    *o *= r;
                }
            }
            if let Some(walk) = phase.as_mut() {
                let eps = walk.advance(c.path_m / SPEED_OF_LIGHT_MPS);
                for (g, e) in factor.iter_mut().zip(eps) {
                    *g *= Complex64::from_polar(1.0, *e);
                }
            }
            // exp(-j 2π f_n L / c) by recurrence in n, re-anchored every ANCHOR samples.
            let k0 = -TAU * c.path_m / SPEED_OF_LIGHT_MPS;
            let step = Complex64::from_polar(1.0, k0 * w.frequency_step_hz());
            let mut ph = Complex64::new(1.0, 0.0);
            for (n, ((s, g), sp)) in out.iter_mut().zip(&factor).zip(spread).enumerate() {
                if n % ANCHOR == 0 {
                    ph = Complex64::from_polar(1.0, k0 * w.frequency_hz(n));
                }
                *s += ph * g * (c.amp_c * sp);
                ph *= step;
            }
        }
        out
    }

    /// Two-way delay (s) of the farthest contribution of this pulse, for sizing the range
    /// profile.
    pub fn max_delay_s(&self, tx: &Antenna, rx: &Antenna) -> f64 {
        self.contributions(tx, rx)
            .iter()
            .map(|c| c.path_m / SPEED_OF_LIGHT_MPS)
            .fold(0.0, f64::max)
    }

    /// Amplitude factor of a point-like contribution at `p` (m) with sqrt(σ) = `sqrt_rcs`
    /// at the centre frequency, seen by `pair` (its image antenna's leg bouncing off its
    /// mirror, [`crate::multipath`]); `None` if hidden or if that leg misses the mirror.
    fn point_like(&self, sight: &Sight, pair: &Pair, p: &Vec3, sqrt_rcs: f64) -> Option<Lit> {
        let (occ, lambda) = (&sight.occ, self.waveform.center_wavelength_m());
        // The mirror's leg first: most points miss it, before any ray is traced.
        let hit = match pair.via {
            Some((side, _)) => {
                let other = match side {
                    Side::Tx => Side::Rx,
                    Side::Rx => Side::Tx,
                };
                let hit = pair.leg(occ, side, p, None, lambda)?;
                pair.leg(occ, other, p, None, lambda)?;
                hit.map(|h| (side, h))
            }
            None => {
                pair.leg(occ, Side::Tx, p, None, lambda)?;
                pair.leg(occ, Side::Rx, p, None, lambda)?;
                None
            }
        };
        let (tx, rx) = (&pair.tx, &pair.rx);
        let (dt, rt) = tx.look(p);
        let (dr, rr) = rx.look(p);
        let g = self.two_way_gain(tx, rx, &dt, &dr, self.waveform.center_frequency_hz());
        if g == 0.0 {
            return None;
        }
        let (taper, taper_slope) = hit.map_or((1.0, 0.0), |(_, h)| (h.taper, h.taper_slope));
        Some(Lit {
            amp: g * lambda * sqrt_rcs / ((4.0 * PI).powf(1.5) * rt * rr) * taper,
            taper_slope,
            ends: Ends::of(pair, p, hit.as_ref()),
            bounce: hit.map(|(_, h)| Reflection::of_mirror(&h)),
        })
    }

    fn contributions(&self, tx: &Antenna, rx: &Antenna) -> Vec<Contribution> {
        let sight = Sight {
            occ: Occluders::new(&self.scene),
            blockers: self.blockers(),
            faces: self.faces(),
        };
        let patterns = [&self.tx_pattern, &self.rx_pattern];
        let mut out = self.object_contributions(&sight, &Pair::direct(tx, rx, patterns));
        if self.scene.bounces == Bounces::Two {
            // Second order: every first-order path once more to the image of the Rx, and
            // of the Tx, in each face (crate::multipath).
            let boxes = self.bounding_boxes();
            let walls = self.scene.walls.iter().filter(|w| w.reflects);
            let mirrors: Vec<Face> = sight
                .faces
                .iter()
                .cloned()
                .chain(walls.map(multipath::wall_face))
                .collect();
            for face in &mirrors {
                // Only a face with something in front of it can be a mirror.
                let in_front = boxes.iter().any(|(lo, hi)| {
                    let far =
                        Vec3::from_fn(|k, _| if face.normal[k] > 0.0 { hi[k] } else { lo[k] });
                    face.height(&far) > 0.0
                });
                if !in_front {
                    continue;
                }
                for side in [Side::Rx, Side::Tx] {
                    if let Some(pair) = Pair::via(tx, rx, patterns, side, face) {
                        out.extend(self.object_contributions(&sight, &pair));
                        if face.object != multipath::WALL_FACE {
                            self.wall_faces(&sight, &pair, &mut out);
                        }
                    }
                }
            }
            self.object_pairs(&sight, tx, rx, &mut out);
        }
        self.wall_faces(&sight, &Pair::direct(tx, rx, patterns), &mut out);
        self.through_walls(&mut out);
        out
    }

    /// The object-object paths `Tx → q₁ → q₂ → Rx` of points and metal spheres (ka ≥
    /// [`SPHERE_RAY_MIN_KA`] across the band), both orders ([`crate::multipath`]).
    fn object_pairs(&self, sight: &Sight, tx: &Antenna, rx: &Antenna, out: &mut Vec<Contribution>) {
        let ka_min = |a: f64| sphere_ka(a, self.waveform.start_frequency_hz);
        let nodes: Vec<(Node, Reflection)> = self
            .scene
            .objects
            .iter()
            .filter_map(|o| match o {
                Scatterer::Point { p_W, rcs_m2, .. } => Some((
                    Node::Point {
                        p: *p_W,
                        sqrt_rcs: rcs_m2.sqrt(),
                    },
                    Reflection::Constant(1.0),
                )),
                Scatterer::Sphere {
                    center_W, radius_m, ..
                } if ka_min(*radius_m) >= SPHERE_RAY_MIN_KA => Some((
                    Node::Sphere {
                        c: *center_W,
                        a: *radius_m,
                    },
                    Reflection::SphereSpecular { a: *radius_m },
                )),
                _ => None,
            })
            .collect();
        let (T, R) = (tx.p_WA, rx.p_WA);
        let lambda = self.waveform.center_wavelength_m();
        let lambda_max = SPEED_OF_LIGHT_MPS / self.waveform.start_frequency_hz;
        for (i, (first, r1)) in nodes.iter().enumerate() {
            for (j, (second, r2)) in nodes.iter().enumerate() {
                if i == j {
                    continue;
                }
                let Some(path) = first.path_to(second, &T, &R) else {
                    continue;
                };
                let (p1, p2) = (path.p1, path.p2);
                // Rays between the objects need room: a leg shorter than the longest
                // wavelength (two spheres nearly touching) is the objects' near field.
                if (p2 - p1).norm() < lambda_max {
                    continue;
                }
                if !(sight.occ.line_of_sight(&T, &p1)
                    && sight.occ.line_of_sight(&p1, &p2)
                    && sight.occ.line_of_sight(&p2, &R))
                {
                    continue;
                }
                let (dt, _) = tx.look(&p1);
                let (dr, _) = rx.look(&p2);
                let g = self.two_way_gain(tx, rx, &dt, &dr, self.waveform.center_frequency_hz());
                let pol = radiated(rx, &self.rx_pattern, &p2)
                    .dot(&(path.mirror * radiated(tx, &self.tx_pattern, &p1)));
                if g == 0.0 || pol == 0.0 {
                    continue;
                }
                out.push(Contribution {
                    path_m: path.length_m,
                    amp_c: g * lambda * path.amp / (4.0 * PI) * pol,
                    freq_exponent: -1.0,
                    reflection: *r1,
                    edge: None,
                    bounce: Some(*r2),
                    ends: Ends {
                        look_tx: p1,
                        look_rx: p2,
                        legs: [Some((T, p1)), Some((p1, p2)), Some((R, p2))],
                    },
                    transits: Vec::new(),
                });
            }
        }
    }

    /// Each object's axis-aligned bounding box (lowest and highest corner, m).
    fn bounding_boxes(&self) -> Vec<(Vec3, Vec3)> {
        self.scene
            .objects
            .iter()
            .map(|o| match o {
                Scatterer::Point { p_W, .. } => (*p_W, *p_W),
                Scatterer::Sphere {
                    center_W, radius_m, ..
                } => (
                    center_W - Vec3::repeat(*radius_m),
                    center_W + Vec3::repeat(*radius_m),
                ),
                Scatterer::Link {
                    from_W,
                    to_W,
                    radius_m,
                    ..
                } => (
                    from_W.inf(to_W) - Vec3::repeat(*radius_m),
                    from_W.sup(to_W) + Vec3::repeat(*radius_m),
                ),
                Scatterer::Box {
                    center_W, size_m, ..
                } => (center_W - 0.5 * size_m, center_W + 0.5 * size_m),
            })
            .collect()
    }

    /// Every box face of the scene: its outer faces, and a shell's inner ones.
    fn faces(&self) -> Vec<Face> {
        let mut out = Vec::new();
        for (i, o) in self.scene.objects.iter().enumerate() {
            if let Scatterer::Box {
                center_W,
                size_m,
                material,
                ..
            } = o
            {
                out.extend(multipath::box_faces(i, center_W, size_m, *material));
            }
        }
        out
    }

    /// Front-face reflections of the walls: mirrors with the slab's reflection coefficient.
    /// On a second-order `pair` (a box face's image of the Rx), the wall's face is the
    /// path's first bounce: `Tx → wall → face → Rx`, the order a box face would give
    /// through the scene's objects.
    fn wall_faces(&self, sight: &Sight, pair: &Pair, out: &mut Vec<Contribution>) {
        for w in self.scene.walls.iter().filter(|w| w.reflects) {
            let face = multipath::wall_face(w);
            if !pair.builds_face(&face) {
                continue;
            }
            if let Some(hit) = self.face(sight, pair, &face) {
                let (theta, w_te, w_tm) = face_weights(pair, &hit.point, &face.normal);
                out.push(Contribution {
                    path_m: hit.path_m,
                    amp_c: hit.amp,
                    freq_exponent: hit.freq_exponent,
                    reflection: Reflection::Face {
                        material: w.material,
                        d: Some(w.thickness_m),
                        theta,
                        w_te,
                        w_tm,
                    },
                    edge: None,
                    bounce: hit.mirror.map(|(_, h)| Reflection::of_mirror(&h)),
                    ends: Ends::unrefracted(&hit.point),
                    transits: Vec::new(),
                });
            }
        }
    }

    /// Legs of point-like contributions that cross a wall: refracted (Snell), delayed by the
    /// optical path, and weighted by the slab's transmission. A mirror's inner leg may
    /// cross either way.
    fn through_walls(&self, out: &mut [Contribution]) {
        if self.scene.walls.is_empty() {
            return;
        }
        for c in out.iter_mut() {
            for w in &self.scene.walls {
                let front = Vec3::new(w.x_front_m, 0.0, 0.0);
                let n_real = w.material.index().re;
                let solve = |a: &Vec3, b: &Vec3| {
                    SlabPath::solve(a, b, &front, &-Vec3::x(), w.thickness_m, n_real)
                };
                for (i, leg) in c.ends.legs.iter().enumerate() {
                    let Some((a, b)) = leg else { continue };
                    let Some(leg) = solve(a, b).or_else(|| (i == 1).then(|| solve(b, a)).flatten())
                    else {
                        continue;
                    };
                    if !(w.covers(&leg.entry_W) && w.covers(&leg.exit_W)) {
                        continue;
                    }
                    c.path_m += leg.optical_length_m(n_real) - (b - a).norm();
                    c.transits
                        .push(Transit::new(&w.material, w.thickness_m, leg.theta_i));
                }
            }
        }
    }

    /// The first-order contributions of every object for `pair` (a second-order path's
    /// pair leaves out what [`Pair::builds_face`] excludes).
    fn object_contributions(&self, sight: &Sight, pair: &Pair) -> Vec<Contribution> {
        let mut out = Vec::new();
        let lambda_c = self.waveform.center_wavelength_m();
        let lambda_min =
            SPEED_OF_LIGHT_MPS / (self.waveform.start_frequency_hz + self.waveform.bandwidth_hz);
        let (tx, rx) = (&pair.tx, &pair.rx);
        let (T, R) = (tx.p_WA, rx.p_WA);
        let path = |p: &Vec3| (p - T).norm() + (R - p).norm();
        for (index, o) in self.scene.objects.iter().enumerate() {
            match o {
                Scatterer::Point { p_W, rcs_m2, .. } => {
                    let co = pair.pol_rx(p_W).dot(&pair.pol_tx(p_W));
                    if let Some(lit) = self.point_like(sight, pair, p_W, rcs_m2.sqrt()) {
                        out.push(lit.contribution(path(p_W), co, Reflection::Constant(1.0), -1.0));
                    }
                }
                Scatterer::Sphere {
                    center_W, radius_m, ..
                } => self.sphere(sight, pair, center_W, *radius_m, &mut out),
                Scatterer::Link {
                    from_W,
                    to_W,
                    radius_m,
                    ..
                } => {
                    let len = (to_W - from_W).norm();
                    let u = (to_W - from_W) / len;
                    let n_el = ((len / (lambda_min / 8.0)).ceil() as usize).max(1);
                    let ds = len / n_el as f64;
                    let k_c = TAU / lambda_c;
                    for i in 0..n_el {
                        let c = from_W + u * ((i as f64 + 0.5) * ds);
                        let bis = (T - c).normalize() + (R - c).normalize();
                        let perp = bis - u * bis.dot(&u);
                        if perp.norm() < 1e-12 {
                            continue;
                        }
                        let nrm = perp.normalize();
                        let cos_theta = nrm.dot(&bis.normalize()).abs();
                        let p = c + nrm * *radius_m;
                        let v = u.cross(&nrm);
                        let sqrt_rcs = (k_c * radius_m * cos_theta).sqrt() * ds;
                        if let Some(lit) = self.point_like(sight, pair, &p, sqrt_rcs) {
                            let (et, er) = (pair.pol_tx(&p), pair.pol_rx(&p));
                            let cylinder = Reflection::Cylinder {
                                a: *radius_m,
                                w_tm: er.dot(&u) * et.dot(&u),
                                w_te: er.dot(&v) * et.dot(&v),
                            };
                            out.push(lit.contribution(path(&p), 1.0, cylinder, -0.5));
                        }
                    }
                }
                Scatterer::Box { .. } => {
                    for face in sight.faces.iter().filter(|f| f.object == index) {
                        if pair.builds_face(face) {
                            self.box_face(sight, pair, face, &mut out);
                        }
                    }
                }
            }
        }
        out
    }

    /// The mirror contribution of one box face: an outer face or, for a hollow shell, the
    /// inner face of one of its walls (seen from outside through the wall in front: the
    /// back wall's inside reflects again; their legs cross the front wall like any point
    /// inside, see [`Self::through_walls`]).
    fn box_face(&self, sight: &Sight, pair: &Pair, face: &Face, out: &mut Vec<Contribution>) {
        if pair.via.is_none() && self.scene.faces == FaceOptics::EdgeWaves {
            return self.face_waves(sight, pair, face, out);
        }
        let Some(hit) = self.face(sight, pair, face) else {
            return;
        };
        let (pol, reflection) = face_reflection(pair, &hit.point, face);
        let amp_c = hit.amp * pol;
        out.push(Contribution {
            path_m: hit.path_m,
            amp_c,
            freq_exponent: hit.freq_exponent,
            reflection,
            bounce: hit.mirror.map(|(_, h)| Reflection::of_mirror(&h)),
            edge: None,
            // A face inside a shell is seen through its wall.
            ends: Ends::of(pair, &hit.point, hit.mirror.as_ref()),
            transits: Vec::new(),
        });
    }

    /// A box face's first-order return as its physical optics' waves (module docs, "Edge
    /// waves"): per in-plane axis its geometric term (where the specular point lies on
    /// the face) and its two edges' waves, and every product of one term per axis as a
    /// contribution at its own point: the specular point, each edge's point nearest it
    /// (its offset along the other axis kept), each corner. Each wave's path is its point's
    /// own, its gain and shadows are its point's, its amplitude the image source's times
    /// the wave's factor; a wave below 1e-4 of the image's field is left out.
    fn face_waves(&self, sight: &Sight, pair: &Pair, face: &Face, out: &mut Vec<Contribution>) {
        let lambda_c = self.waveform.center_wavelength_m();
        let (tx, rx) = (&pair.tx, &pair.rx);
        let (T, R) = (tx.p_WA, rx.p_WA);
        let (fc, nrm) = (&face.center, &face.normal);
        let Some(Specular {
            p,
            rt,
            rr,
            image_m,
            fresnel,
        }) = Specular::of(face, &T, &R, lambda_c)
        else {
            return;
        };
        let image = lambda_c / (4.0 * PI * image_m);
        let (pol, reflection) = face_reflection(pair, &p, face);
        let axes = [(face.axis + 1) % 3, (face.axis + 2) % 3];
        let rho = rt * rr / (rt + rr);
        let weight = |q: &Vec3| {
            let (a, b) = (T - q, R - q);
            0.5 * (nrm.dot(&a) / a.norm() + nrm.dot(&b) / b.norm()) / (a.norm() * b.norm())
        };
        let w_p = weight(&p);
        // How far out of the specular Fresnel zone an edge of a face holding the specular
        // point lies, `u²/(1 + u²)`: 0 within it (there the face's waves interfere as one
        // return, whose amplitude is the specular point's), 1 far out (there an edge's wave
        // is the physical-optics integral's end point, with the amplitude there).
        let far = |u: f64| u * u / (1.0 + u * u);
        // An edge's end point `a(x) / (jk Φ'(x))` for the path Φ and the integrand's weight a
        // (obliquity over both legs' lengths) is the paraxial one (Φ' = x/ρ, a = a(p)) times
        // `(x/ρ) / Φ'(x) · a(x)/a(p)`: taken in as far as the edge is out.
        let beyond_paraxial = |k: usize, x: f64, out: f64| {
            let mut q = p;
            q[k] += x;
            let dphi = (q[k] - T[k]) / (q - T).norm() + (q[k] - R[k]) / (q - R).norm();
            match (x / rho) / dphi {
                r if r.is_finite() && r > 0.0 => 1.0 + out * (r * weight(&q) / w_p - 1.0),
                _ => 1.0,
            }
        };
        // An edge where the face meets another in a concave fold has no wave of its own:
        // the fold's double bounce goes on past it (a right-angled corner's images leave
        // no diffraction).
        let fold = |k: usize, side: f64| {
            let mut at = face.center;
            at[k] += side * 0.5 * face.size[k];
            sight
                .faces
                .iter()
                .any(|o| o != face && face.sees(o) && face.folds_into(o, k, &at))
        };
        let edge = |k: usize, side: f64| if fold(k, side) { 0.0 } else { 1.0 };
        // Per axis, its geometric term and its two edges': (offset from p, m; u at f_c or
        // NaN; sign or geometric factor; how far out the term's edge is, for the gain).
        let s = std::f64::consts::SQRT_2 / fresnel;
        let terms = axes.map(|k| {
            let lo = fc[k] - 0.5 * face.size[k] - p[k];
            let hi = fc[k] + 0.5 * face.size[k] - p[k];
            // With the specular point off the face along the axis the face's field there is
            // its edges' end points alone (all out).
            let out = |u: f64| if sgn(hi) == sgn(lo) { 1.0 } else { far(u) };
            let (ul, uh) = (s * lo, s * hi);
            [
                (0.0, f64::NAN, 0.5 * (sgn(hi) - sgn(lo)), 0.0),
                (
                    lo,
                    ul,
                    edge(k, -1.0) * beyond_paraxial(k, lo, out(ul)),
                    out(ul),
                ),
                (
                    hi,
                    uh,
                    -edge(k, 1.0) * beyond_paraxial(k, hi, out(uh)),
                    out(uh),
                ),
            ]
        });
        // Each axis' terms by their size at f_c. Within an axis they may nearly cancel (an
        // axis narrower than the zone), so the face is judged whole: it is left out when the
        // bound of its nine waves' sum is below 1e-4, and a wave only when it is below
        // 1e-6 (what leaving it out can do to the sum).
        let size = terms.map(|t| {
            t.map(|(_, u, sign, _)| {
                (sign * if u.is_nan() { 1.0 } else { edge_wave(u).norm() }).abs()
            })
        });
        let bound: f64 = size.iter().map(|s| s.iter().sum::<f64>()).product();
        if bound.is_nan() || bound < 1e-4 {
            return;
        }
        let f_c = self.waveform.center_frequency_hz();
        let gain = |q: &Vec3| self.two_way_gain(tx, rx, &tx.look(q).0, &rx.look(q).0, f_c);
        for (ia, (xa, ua, sa, oa)) in terms[0].into_iter().enumerate() {
            for (ib, (xb, ub, sb, ob)) in terms[1].into_iter().enumerate() {
                let wave = EdgeWave {
                    u_c: [ua, ub],
                    sign: sa * sb,
                };
                let size = size[0][ia] * size[1][ib];
                if size < 1e-6 {
                    continue;
                }
                let mut q = p;
                q[axes[0]] += xa;
                q[axes[1]] += xb;
                let (lit, lit_slope) =
                    fresnel_zone_lit(&sight.blockers, &T, &R, &q, face.axis, fresnel);
                if (lit * size).is_nan() || lit * size < 1e-6 {
                    continue;
                }
                // The horns' gain at the wave's point taken in per axis as far as that
                // axis' edge is out of the zone: the specular point's along an axis whose
                // edge lies within it, the edge's far out. Per axis, so that the waves of
                // an axis narrower than the zone (which interfere as one) share one gain.
                let mut at = p;
                at[axes[0]] += oa * xa;
                at[axes[1]] += ob * xb;
                let g = gain(&at);
                if g.is_nan() || g <= 0.0 {
                    continue;
                }
                out.push(Contribution {
                    path_m: (q - T).norm() + (R - q).norm(),
                    amp_c: lit * g * image * pol,
                    freq_exponent: -1.0 + lit_slope,
                    reflection,
                    bounce: None,
                    edge: (wave.has_edge() || wave.sign != 1.0).then_some(wave),
                    ends: Ends::of(pair, &q, None),
                    transits: Vec::new(),
                });
            }
        }
    }

    /// The contributions of a metal sphere (centre `c`, radius `a`, m): specular and
    /// creeping rays where ka ≥ [`SPHERE_RAY_MIN_KA`] somewhere in the band, the Mie point
    /// where ka is below it (see the module docs). None when an antenna is inside it.
    fn sphere(&self, sight: &Sight, pair: &Pair, c: &Vec3, a: f64, out: &mut Vec<Contribution>) {
        let (T, R) = (pair.tx.p_WA, pair.rx.p_WA);
        let (rt, rr) = ((T - c).norm(), (R - c).norm());
        if !(rt > a && rr > a) {
            return;
        }
        let w = &self.waveform;
        let ka_lo = sphere_ka(a, w.start_frequency_hz);
        let ka_hi = sphere_ka(a, w.start_frequency_hz + w.bandwidth_hz);
        if ka_hi >= SPHERE_RAY_MIN_KA {
            let p = sphere_specular_point(c, a, &T, &R);
            let (dt, dr) = ((T - p).norm(), (R - p).norm());
            let cos_i = (p - c).dot(&(T - p)) / (a * dt);
            if cos_i > 1e-12 {
                // Exact geometric-optics spreading (Coddington focal lengths a cos θ / 2 and
                // a / (2 cos θ)); → √π a in the far field.
                let s = dt + dr;
                let sqrt_rcs = (4.0 * PI).sqrt() * dt * dr
                    / ((s + 2.0 * dt * dr / (a * cos_i)) * (s + 2.0 * dt * dr * cos_i / a)).sqrt();
                if let Some(lit) = self.point_like(sight, pair, &p, sqrt_rcs) {
                    let pol =
                        mirror_polarisation(&pair.pol_tx(&p), &pair.pol_rx(&p), &((p - c) / a));
                    out.push(lit.contribution(
                        dt + dr,
                        pol,
                        Reflection::SphereSpecular { a },
                        -1.0,
                    ));
                }
            }
        }
        let Some(lit) = self.point_like(sight, pair, c, PI.sqrt() * a) else {
            return;
        };
        let (e_t, e_r) = (pair.pol_tx(c), pair.pol_rx(c));
        // Polarisation of the rays through the centre: the mirror in the bisector plane,
        // split across (⊥) and along (∥) the plane of Tx, Rx and the centre.
        let (ut, ur) = ((T - c) / rt, (R - c) / rr);
        let cross = ut.cross(&ur);
        let bisector = (ut + ur).try_normalize(1e-12).unwrap_or(ut);
        let p_mirror = mirror_polarisation(&e_t, &e_r, &bisector);
        let p_perp = cross
            .try_normalize(1e-12)
            .map_or(0.0, |n| n.dot(&e_t) * n.dot(&e_r));
        let gamma = cross.norm().atan2(ut.dot(&ur));
        if ka_hi >= SPHERE_RAY_MIN_KA {
            let path = (rt * rt - a * a).sqrt()
                + (rr * rr - a * a).sqrt()
                + a * (TAU - (a / rt).acos() - (a / rr).acos());
            let creeping = Reflection::SphereCreeping {
                a,
                gamma,
                p_perp,
                p_par: p_mirror - p_perp,
            };
            out.push(lit.contribution(path, 1.0, creeping, -1.0));
        }
        if ka_lo < SPHERE_RAY_MIN_KA {
            let mie = Reflection::SphereMie {
                a,
                gamma,
                p_perp,
                p_par: p_mirror - p_perp,
            };
            out.push(lit.contribution(rt + rr, 1.0, mie, -1.0));
        }
    }

    /// The scene's opaque boxes (centre, edge lengths, m): what may shadow a face (a box's
    /// own faces lie on its surface, which [`fresnel_zone_lit`] does not count as between).
    fn blockers(&self) -> Vec<(Vec3, Vec3)> {
        self.scene
            .objects
            .iter()
            .filter_map(|o| match o {
                Scatterer::Box {
                    center_W,
                    size_m,
                    material,
                    ..
                } if material.is_opaque() => Some((*center_W, *size_m)),
                _ => None,
            })
            .collect()
    }

    /// Mirror return of `face` for `pair` (the image method: the Tx mirrored in the face's
    /// plane), or `None` where the specular point is off the face, shadowed, or out of the
    /// beams; on a second-order path, also where its other leg misses `pair`'s mirror.
    fn face(&self, sight: &Sight, pair: &Pair, face: &Face) -> Option<FaceHit> {
        let lambda_c = self.waveform.center_wavelength_m();
        let (tx, rx) = (&pair.tx, &pair.rx);
        let (T, R) = (tx.p_WA, rx.p_WA);
        let Specular {
            p,
            fresnel,
            image_m: dist,
            ..
        } = Specular::of(face, &T, &R, lambda_c)?;
        let mirror = pair.via.map(|(_, m)| {
            (
                m,
                face.fold_order(m, &pair.real_tx.p_WA, &pair.real_rx.p_WA),
            )
        });
        let (mut taper, taper_slope) = face.taper(&p, fresnel, mirror, None);
        // The other leg's bounce off the pair's mirror; the shadows on this face are cast
        // from where its rays come: the antennas, or that bounce.
        let hit = match pair.via {
            None => None,
            Some((side, _)) => Some((side, pair.leg(&sight.occ, side, &p, Some(face), lambda_c)??)),
        };
        let (from_t, from_r) = match hit {
            Some((Side::Tx, h)) => (h.at, R),
            Some((Side::Rx, h)) => (T, h.at),
            None => (T, R),
        };
        let mut mirror_slope = 0.0;
        if let Some((_, h)) = hit {
            taper *= h.taper;
            mirror_slope = h.taper_slope;
        }
        let (lit, lit_slope) =
            fresnel_zone_lit(&sight.blockers, &from_t, &from_r, &p, face.axis, fresnel);
        taper *= lit;
        if taper.is_nan() || taper < 1e-4 {
            return None;
        }
        let (dt, _) = tx.look(&p);
        let (dr, _) = rx.look(&p);
        let g = self.two_way_gain(tx, rx, &dt, &dr, self.waveform.center_frequency_hz());
        if g == 0.0 {
            return None;
        }
        Some(FaceHit {
            path_m: dist,
            amp: taper * g * lambda_c / (4.0 * PI * dist),
            freq_exponent: -1.0 + taper_slope + mirror_slope + lit_slope,
            point: p,
            mirror: hit,
        })
    }
}

/// Where a face's mirror reflects the path from `t` to `r` (the image method).
struct Specular {
    /// The specular point on the face's plane (m).
    p: Vec3,
    /// Its distances from `t` and from `r` (m).
    rt: f64,
    rr: f64,
    /// The image path's length `|r − t'|` (m, `t'` the mirrored `t`).
    image_m: f64,
    /// The Fresnel radius `√(λ_c r_t r_r / (r_t + r_r))` there (m).
    fresnel: f64,
}

impl Specular {
    /// The reflection of `face` for ends `t` and `r` (m) at the wavelength `lambda_c` (m);
    /// `None` with either end on or behind the face's plane.
    fn of(face: &Face, t: &Vec3, r: &Vec3, lambda_c: f64) -> Option<Self> {
        let (fc, nrm) = (&face.center, &face.normal);
        let (ht, hr) = ((t - fc).dot(nrm), (r - fc).dot(nrm));
        if ht <= 0.0 || hr <= 0.0 {
            return None;
        }
        let t_img = t - nrm * (2.0 * ht);
        let d = r - t_img;
        let p = t_img + d * ((fc - t_img).dot(nrm) / d.dot(nrm));
        let (rt, rr) = ((p - t).norm(), (r - p).norm());
        Some(Self {
            p,
            rt,
            rr,
            image_m: d.norm(),
            fresnel: (lambda_c * rt * rr / (rt + rr)).sqrt(),
        })
    }
}

/// What one pulse's contributions share: the shadow rays' hierarchy, the opaque boxes that
/// shadow faces, and every box face (mirrors and first-order reflectors alike).
struct Sight {
    occ: Occluders,
    /// Centre and edge lengths of each opaque box (m).
    blockers: Vec<(Vec3, Vec3)>,
    faces: Vec<Face>,
}

/// A face's mirror return ([`EchoModel::face`]).
struct FaceHit {
    /// Tx → face → Rx path length (m).
    path_m: f64,
    /// Amplitude at f_c without Γ and polarisation.
    amp: f64,
    /// `a(f) ∝ f^freq_exponent`: the image source's `1/f` and the face's own physical
    /// optics (its slope in frequency, [`crate::fresnel_integrals::face_taper`]).
    freq_exponent: f64,
    /// The specular point (m).
    point: Vec3,
    /// The pair's mirror on the other leg, on a second-order path.
    mirror: Option<(Side, MirrorHit)>,
}

/// A point-like contribution's amplitude and ends ([`EchoModel::point_like`]).
struct Lit {
    /// Amplitude at f_c without polarisation and Γ (voltage ratio).
    amp: f64,
    /// The slope `d ln / d ln f` of the mirror's edge taper in `amp`, on a second-order
    /// path (0 without a mirror): added to each contribution's power law.
    taper_slope: f64,
    ends: Ends,
    /// The mirror's reflection, on a second-order path.
    bounce: Option<Reflection>,
}

impl Lit {
    /// The contribution over path `path_m` (m) with amplitude `amp · pol` at f_c.
    fn contribution(
        &self,
        path_m: f64,
        pol: f64,
        reflection: Reflection,
        freq_exponent: f64,
    ) -> Contribution {
        Contribution {
            path_m,
            amp_c: self.amp * pol,
            freq_exponent: freq_exponent + self.taper_slope,
            reflection,
            edge: None,
            bounce: self.bounce,
            ends: self.ends,
            transits: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BoxMaterial;
    use nalgebra::UnitQuaternion;
    use rand_chacha::ChaCha20Rng;
    use rand_core::SeedableRng;

    /// The per-band fast paths (recurrences, knots) against the per-frequency formulas, on
    /// bands from 5 to 1024 samples: every coefficient within 1e-4 of its largest magnitude
    /// over the band (the sphere knots' interpolation, `KNOT_SPACING`; the recurrences are
    /// exact to 1e-12).
    #[test]
    fn band_fills_match_the_per_frequency_formulas() {
        let reflections = [
            Reflection::Constant(-0.3),
            Reflection::Face {
                material: Dielectric {
                    permittivity: 2.8,
                    loss_tangent: 0.0,
                },
                d: Some(0.003),
                theta: 0.0,
                w_te: 0.5,
                w_tm: 0.5,
            },
            Reflection::Face {
                material: Dielectric {
                    permittivity: 4.0,
                    loss_tangent: 0.02,
                },
                d: Some(0.06),
                theta: 0.2,
                w_te: 0.7,
                w_tm: 0.3,
            },
            Reflection::Face {
                material: Dielectric {
                    permittivity: 2.8,
                    loss_tangent: 0.01,
                },
                d: None,
                theta: 0.9,
                w_te: 0.1,
                w_tm: -0.4,
            },
            Reflection::SphereSpecular { a: 0.02 },
            Reflection::SphereCreeping {
                a: 0.02,
                gamma: 0.16,
                p_perp: 0.9,
                p_par: 0.1,
            },
            Reflection::SphereCreeping {
                a: 0.06,
                gamma: 0.3,
                p_perp: 0.2,
                p_par: 0.7,
            },
            Reflection::SphereMie {
                a: 0.008,
                gamma: 0.16,
                p_perp: 0.9,
                p_par: 0.1,
            },
            Reflection::Cylinder {
                a: 0.006,
                w_tm: 0.8,
                w_te: -0.3,
            },
            Reflection::Cylinder {
                a: 0.04,
                w_tm: 0.1,
                w_te: 0.9,
            },
        ];
        let transits = [
            Transit::new(
                &Dielectric {
                    permittivity: 2.8,
                    loss_tangent: 0.01,
                },
                0.003,
                0.3,
            ),
            Transit::new(
                &Dielectric {
                    permittivity: 4.0,
                    loss_tangent: 0.05,
                },
                0.06,
                0.1,
            ),
        ];
        for (fc, b, n) in [
            (6e9, 4e9, 64),
            (3e9, 4e9, 1024),
            (6.5e9, 7e9, 5),
            (8e9, 4e9, 12),
            (8e9, 4e9, 13),
        ] {
            let w = Waveform::new(fc, b, n).unwrap();
            let mut out = vec![Complex64::new(0.0, 0.0); n];
            for r in &reflections {
                r.fill(&w, &mut out);
                let scale = (0..n)
                    .map(|i| r.at(w.frequency_hz(i)).norm())
                    .fold(0.0, f64::max)
                    .max(1e-300);
                for (i, o) in out.iter().enumerate() {
                    let want = r.at(w.frequency_hz(i));
                    assert!(
                        (o - want).norm() <= 1e-4 * scale,
                        "{r:?} at sample {i} of {n}: {o} vs {want}"
                    );
                }
            }
            for t in &transits {
                out.fill(Complex64::new(1.0, 0.0));
                t.multiply_into(&w, &mut out);
                for (i, o) in out.iter().enumerate() {
                    let want = t.at(w.frequency_hz(i));
                    assert!((o - want).norm() <= 1e-12, "{t:?} at {i}: {o} vs {want}");
                }
            }
        }
    }

    fn antenna(p: Vec3) -> Antenna {
        Antenna {
            p_WA: p,
            R_WA: UnitQuaternion::identity(),
            e_A: Vec3::z(),
        }
    }

    fn pattern() -> HornPattern {
        HornPattern::gaussian(20f64.to_radians(), 20f64.to_radians())
    }

    /// Ai(z) and Ai'(z) by their Maclaurin series (A&S 10.4.2-10.4.5), for |z| ≲ 5.
    fn airy(z: f64) -> (f64, f64) {
        let (c1, c2) = (0.355_028_053_887_817_2, 0.258_819_403_792_806_8);
        let (mut f, mut g, mut df, mut dg) = (0.0, 0.0, 0.0, 0.0);
        let (mut tf, mut tg) = (1.0, z);
        for k in 0..60 {
            let k3 = 3.0 * k as f64;
            f += tf;
            g += tg;
            if k > 0 {
                df += k3 * tf / z;
            }
            dg += (k3 + 1.0) * tg / z;
            tf *= z * z * z / ((k3 + 2.0) * (k3 + 3.0));
            tg *= z * z * z / ((k3 + 3.0) * (k3 + 4.0));
        }
        (c1 * f - c2 * g, c1 * df - c2 * dg)
    }

    #[test]
    fn airy_constants_are_the_tabulated_zeros_and_values() {
        let (ai, dai) = airy(-AIRY_ALPHA_1);
        assert!(ai.abs() < 1e-13, "Ai(-α1) = {ai}");
        assert!((dai - AIRY_DAI_AT_ALPHA_1).abs() < 1e-13, "{dai}");
        let (ai, dai) = airy(-AIRY_BETA_1);
        assert!(dai.abs() < 1e-13, "Ai'(-β1) = {dai}");
        assert!((ai - AIRY_AI_AT_BETA_1).abs() < 1e-13, "{ai}");
    }

    #[test]
    fn complex_bessel_matches_bessels_integral() {
        // J_n(z) = (1/2π) ∫_0^{2π} cos(n t - z sin t) dt (DLMF 10.9.2), for complex z; the
        // trapezoid rule on this periodic integrand converges geometrically (800 points
        // are exact to rounding for |z| ≤ 60, |Im z| ≤ 2), across both branches.
        for n in [0u32, 2] {
            for i in 0..=60 {
                for im in [0.0, -0.4, -1.5] {
                    let z = Complex64::new(0.5 * i as f64 + 0.013, im);
                    let k = 800;
                    let mut sum = Complex64::new(0.0, 0.0);
                    for j in 0..k {
                        let t = TAU * j as f64 / k as f64;
                        sum += (-(z * t.sin()) + f64::from(n) * t).cos();
                    }
                    let want = sum / k as f64;
                    let got = bessel_j(n, z);
                    assert!((got - want).norm() < 2e-9, "J{n}({z}) = {got} vs {want}");
                }
            }
        }
        assert_eq!(
            bessel_j(0, Complex64::new(0.0, 0.0)),
            Complex64::new(1.0, 0.0)
        );
        assert_eq!(
            bessel_j(2, Complex64::new(0.0, 0.0)),
            Complex64::new(0.0, 0.0)
        );
    }

    #[test]
    fn sphere_near_field_specular_is_geometric_optics_and_creeping_trails_it() {
        // Monostatic, antenna at d = 0.475 m from the front of a 25 mm sphere: GO gives
        // |E_r| = a / (2 d R) (R = d + a), i.e. sqrt(σ_eff) = √π a d / R, and the creeping
        // ray's path exceeds the specular one by (π + 2) a + a²/R to first order in a/R.
        let (a, d) = (0.025, 0.475);
        let r = d + a;
        let m = EchoModel {
            waveform: Waveform::new(8e9, 4e9, 64).unwrap(),
            tx_pattern: pattern(),
            rx_pattern: pattern(),
            scene: RadarScene {
                objects: vec![Scatterer::Sphere {
                    name: "s".into(),
                    center_W: Vec3::new(r, 0.0, 0.0),
                    radius_m: a,
                }],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let ant = Antenna {
            e_A: Vec3::z(),
            ..antenna(Vec3::zeros())
        };
        let c = m.contributions(&ant, &ant);
        assert_eq!(c.len(), 2, "ka = 4.2-6.3: specular and creeping only");
        let g = pattern().peak_gain();
        let lambda = m.waveform.center_wavelength_m();
        let go = g * lambda * PI.sqrt() * a * (d / r) / ((4.0 * PI).powf(1.5) * d * d);
        assert!(
            (c[0].amp_c / go - 1.0).abs() < 1e-12,
            "{} vs {go}",
            c[0].amp_c
        );
        assert!((c[0].path_m - 2.0 * d).abs() < 1e-12);
        let extra = c[1].path_m - c[0].path_m;
        let want = (PI + 2.0) * a + a * a / r;
        assert!(
            (extra - want).abs() < 3.0 * a * (a / r).powi(2),
            "{extra} vs {want}"
        );
    }

    #[test]
    fn specular_point_obeys_the_reflection_law() {
        let c = Vec3::new(0.5, 0.03, -0.02);
        let (t, r) = (Vec3::new(0.0, -0.05, 0.0), Vec3::new(0.0, 0.05, 0.01));
        let p = sphere_specular_point(&c, 0.02, &t, &r);
        assert!(((p - c).norm() - 0.02).abs() < 1e-15);
        let n = (p - c).normalize();
        let ut = (t - p).normalize();
        let ur = (r - p).normalize();
        // Equal angles and coplanarity: n ∥ ut + ur.
        assert!((n - (ut + ur).normalize()).norm() < 1e-12);
    }

    #[test]
    fn link_broadside_rcs_matches_physical_optics() {
        // A 10 cm rod of radius 5 mm, 3 m away at broadside, E along it: far-field
        // σ = σ_2D 2 L² / λ (Knott, Shaeffer & Tuley, Radar Cross Section, 1993, ch. 5; its
        // physical-optics form 2π a L² / λ for σ_2D = π a). The element sum must
        // reproduce it within 0.3 dB (residual: near-field curvature L²/(λR) ≈ 0.09).
        let w = Waveform::new(8e9, 4e9, 256).unwrap();
        let (a, l, range) = (0.005, 0.1, 3.0);
        let link = Scatterer::Link {
            name: "l".into(),
            from_W: Vec3::new(range, -l / 2.0, 0.0),
            to_W: Vec3::new(range, l / 2.0, 0.0),
            radius_m: a,
        };
        let point = Scatterer::Point {
            name: "p".into(),
            p_W: Vec3::new(range - a, 0.0, 0.0),
            rcs_m2: 1.0,
        };
        let m = |o: Scatterer| EchoModel {
            waveform: w,
            tx_pattern: pattern(),
            rx_pattern: pattern(),
            scene: RadarScene {
                objects: vec![o],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let tx = Antenna {
            e_A: Vec3::y(),
            ..antenna(Vec3::zeros())
        };
        let mut rng = ChaCha20Rng::seed_from_u64(0);
        let n = w.samples / 2; // near f_c
        let e_link = m(link).echo(&tx, &tx, &mut rng).unwrap()[n].norm();
        let e_point = m(point).echo(&tx, &tx, &mut rng).unwrap()[n].norm();
        let lambda = SPEED_OF_LIGHT_MPS / w.frequency_hz(n);
        let sigma = f64::from(e_link / e_point).powi(2);
        // σ = σ_2D · 2 L² / λ with the exact echo width σ_2D = (4/k)|S_TM|² (E along the
        // rod): 0.98 dB above physical optics' π a at ka = 0.84.
        let k = TAU / lambda;
        let (s_tm, _) = crate::cylinder::pec_cylinder_backscatter_2d(k * a);
        let expected = 4.0 / k * s_tm.norm_sqr() * 2.0 * l * l / lambda;
        let err_db = 10.0 * (sigma / expected).log10();
        assert!(err_db.abs() < 0.3, "{sigma} vs {expected} ({err_db} dB)");
    }

    #[test]
    fn absorber_hides_what_is_behind_it() {
        let w = Waveform::new(8e9, 4e9, 128).unwrap();
        let sphere = Scatterer::Sphere {
            name: "s".into(),
            center_W: Vec3::new(1.0, 0.0, 0.0),
            radius_m: 0.02,
        };
        let wall = Scatterer::Box {
            name: "a".into(),
            center_W: Vec3::new(0.5, 0.0, 0.0),
            size_m: Vec3::new(0.05, 1.0, 1.0),
            material: BoxMaterial::Absorber {
                reflectivity_db: -300.0,
            },
        };
        let mut m = EchoModel {
            waveform: w,
            tx_pattern: pattern(),
            rx_pattern: pattern(),
            scene: RadarScene {
                objects: vec![sphere],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let a = antenna(Vec3::zeros());
        let mut rng = ChaCha20Rng::seed_from_u64(0);
        let seen = m.echo(&a, &a, &mut rng).unwrap();
        assert!(seen.iter().all(|z| z.norm() > 0.0));
        m.scene.objects.push(wall);
        let hidden = m.echo(&a, &a, &mut rng).unwrap();
        assert!(hidden.iter().all(|z| z.norm() < 1e-12));
    }

    #[test]
    fn metal_plate_mirror_amplitude_is_friis_with_image_distance() {
        // A large metal plate 1 m away: image source at 2 m, a = G λ / (4π 2 m) on boresight.
        let w = Waveform::new(8e9, 4e9, 64).unwrap();
        let plate = Scatterer::Box {
            name: "plate".into(),
            center_W: Vec3::new(1.05, 0.0, 0.0),
            size_m: Vec3::new(0.1, 4.0, 4.0),
            material: BoxMaterial::Metal,
        };
        let m = EchoModel {
            waveform: w,
            tx_pattern: pattern(),
            rx_pattern: pattern(),
            scene: RadarScene {
                objects: vec![plate],
                ..Default::default()
            },
            noise: None,
            receiver: Default::default(),
        };
        let a = antenna(Vec3::zeros());
        let mut rng = ChaCha20Rng::seed_from_u64(0);
        let e = m.echo(&a, &a, &mut rng).unwrap();
        let lambda0 = SPEED_OF_LIGHT_MPS / w.frequency_hz(0);
        // The 4 m plate's physical optics about its specular point (1, 0, 0), per axis:
        // edges at ±2 m, 14.6 Fresnel radii (√(λ_c · 0.5 m) = 0.137 m) away: 1 to 1e-12.
        let fresnel = (w.center_wavelength_m() * 0.5).sqrt();
        let (t, slope) = face_taper(-2.0, 2.0, fresnel);
        let po = t * t * (w.frequency_hz(0) / w.center_frequency_hz()).powf(2.0 * slope);
        assert!((po - 1.0).abs() < 1e-9, "{po}");
        let expected = pattern().peak_gain() * lambda0 / (4.0 * PI * 2.0) * po;
        assert!((f64::from(e[0].norm()) / expected - 1.0).abs() < 1e-3);
        // Phase: -2π f (2 m)/c, times Γ = -1.
        let ph = Complex64::from_polar(-1.0, -TAU * w.frequency_hz(0) * 2.0 / SPEED_OF_LIGHT_MPS);
        let got = Complex64::new(f64::from(e[0].re), f64::from(e[0].im));
        assert!((got / got.norm() - ph).norm() < 1e-3);
    }

    #[test]
    fn noise_power_matches_the_snr_definition() {
        let w = Waveform::new(8e9, 4e9, 256).unwrap();
        let mut m = EchoModel {
            waveform: w,
            tx_pattern: pattern(),
            rx_pattern: pattern(),
            scene: RadarScene::default(),
            noise: None,
            receiver: Default::default(),
        };
        let a_ref = m.reference_amplitude(0.5);
        m.noise = Some(NoiseSpec::from_snr_db(20.0, a_ref, w.samples));
        let a = antenna(Vec3::zeros());
        let mut rng = ChaCha20Rng::seed_from_u64(3);
        let mut p = 0.0;
        let trials = 200;
        for _ in 0..trials {
            p += m
                .echo(&a, &a, &mut rng)
                .unwrap()
                .iter()
                .map(|z| f64::from(z.norm_sqr()))
                .sum::<f64>();
        }
        let sigma2 = p / (trials * w.samples) as f64;
        // N a_ref² / σ² = 100 within the sampling error of 51200 draws (~0.5 %).
        let snr = w.samples as f64 * a_ref * a_ref / sigma2;
        assert!((snr / 100.0 - 1.0).abs() < 0.03, "snr {snr}");
    }
}
