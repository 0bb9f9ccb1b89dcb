//! The wall cue: a strong planar interface in front of the target (a wall, a shell's
//! face), its depth, and the permittivity, thickness and loss of the slab it fronts, from
//! the delays and amplitudes of the slab's two faces.
//!
//! # Measurement
//! A plane parallel to the aperture returns the same echo at every pulse of a scan that
//! keeps the head's orientation, while the objects' echoes change range and phase from
//! pulse to pulse: the mean echo over the scan keeps the plane and averages the objects
//! down (by about the pulse count in power). Divided by the mean echo of a perfect mirror
//! at depth `x_ref` ([`sim_core::mirror_echo`], the system model's calibration), it is the
//! plane's reflection coefficient per frequency referred to `x_ref`.
//!
//! # Model: the Airy slab
//! A slab of index `n = sqrt(ε_r (1 − j tan δ))` and thickness `d` in air reflects
//!
//! ```text
//! R(f) = Γ (1 − e^{−2jδ}) / (1 − Γ² e^{−2jδ}) = Γ − (1 − Γ²) Γ e^{−2jδ} − (1 − Γ²) Γ³ e^{−4jδ} − …
//! Γ = (1 − n) / (1 + n),    δ = 2π f n d cos θ_t / c
//! ```
//!
//! ([`radar_model::media::slab`], TE at the geometry's incidence: the horns sit side by side
//! across their E-field, so the plane of incidence through Tx, Rx and the wall's normal is
//! perpendicular to E, and the echo model reflects it by R_TE). The front face returns `Γ` at its delay; the back face
//! `−(1 − Γ²) Γ` one optical thickness later (`2 n d / c`), weakened by the absorption
//! `|e^{−2jδ}|`; then the reverberations. So the faces' delays give the depth and the
//! optical thickness `n d`, the front face's amplitude gives `Γ` and so `n`, the back
//! face's amplitude the loss. All four are fitted at once,
//!
//! ```text
//! echo(f) / mirror(f; x_ref) ≈ e^{−4πj f Δx / c} R(f; ε_r, d, tan δ)
//! ```
//!
//! by least squares (Levenberg–Marquardt from the best few local minima of a grid in `n`,
//! `n d` and `tan δ`, the best fit kept) on Hann-windowed delay profiles of data and model
//! alike, over a gate (below);
//! `x_front = x_ref + Δx`. The calibration is redone at the new depth (the mirror's
//! spreading follows it) until `|Δx|` < 0.1 mm.
//!
//! # Gate
//! Only delays from two range cells before the front face (the first echo within 12 dB of
//! the strongest, at least two range cells past the antennas, clear of the Tx-Rx
//! coupling's main lobe: a wall nearer than that is not looked for) to `gate_end_x_m`
//! (where the caller's targets begin), with a cosine taper of two cells at each end, enter
//! the fit: reflections behind (absorber faces, the objects themselves) stay out. A gate
//! past the sweep's unambiguous delay gives no cue. Nothing within 6 dB of
//! `min_reflectance_db` in the gate ends the search before any fit.
//!
//! # When it is a wall
//! The fit is a cue when its front face reflects at least `min_reflectance_db`, its back
//! face's echo is within `back_face_floor_db` of the front's (two faces seen: a half-space
//! such as an absorber's face has only one), and the model explains the gated echo to
//! `max_misfit_db`.

use radar_model::media::{Dielectric, PlanePolarisation, slab};
use radar_model::{Complex64, SPEED_OF_LIGHT_MPS, Waveform, Window};
use rustfft::{Fft, FftPlanner};
use serde::Serialize;
use std::f64::consts::TAU;
use std::sync::Arc;

/// Settings of [`wall_cue`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallOptions {
    /// Weakest front-face reflection `20 log10 |Γ|` that counts (dB): −30 dB is a
    /// permittivity of 1.13.
    pub min_reflectance_db: f64,
    /// Weakest back-face echo relative to the front face's (dB).
    pub back_face_floor_db: f64,
    /// Largest misfit of the model, residual over gated echo energy (dB).
    pub max_misfit_db: f64,
    /// Largest relative permittivity searched.
    pub permittivity_max: f64,
}

impl Default for WallOptions {
    fn default() -> Self {
        Self {
            min_reflectance_db: -30.0,
            back_face_floor_db: -20.0,
            max_misfit_db: -20.0,
            permittivity_max: 25.0,
        }
    }
}

/// What the wall detector is given.
#[derive(Debug, Clone, Copy)]
pub struct WallData<'a> {
    /// The sweep.
    pub waveform: Waveform,
    /// Mean echo over the scan, one value per waveform frequency ([`sim_core::mean_echo`]).
    pub mean_echo: &'a [Complex64],
    /// x of the aperture (the phase centres' mean, m).
    pub x_aperture_m: f64,
    /// Distance between the Tx and Rx phase centres (m).
    pub baseline_m: f64,
    /// End of the gate (m, world x): where the objects begin.
    pub gate_end_x_m: f64,
}

impl<'a> WallData<'a> {
    /// The detector's data from `acq`'s pulses: their sweep, their mean echo `mean_echo`
    /// ([`sim_core::mean_echo`] of them), the mean x of their phase-centre mid-points and the
    /// mean Tx-Rx distance; the gate ending at `gate_end_x_m` (m, world x).
    pub fn of_acquisition(
        acq: &sim_core::Acquisition,
        mean_echo: &'a [Complex64],
        gate_end_x_m: f64,
    ) -> Self {
        let k = acq.pulses.len().max(1) as f64;
        let mean =
            |f: &dyn Fn(&sim_core::PulseRecord) -> f64| acq.pulses.iter().map(f).sum::<f64>() / k;
        Self {
            waveform: acq.waveform,
            mean_echo,
            x_aperture_m: mean(&|r| r.p_WMid().x),
            baseline_m: mean(&|r| (r.p_WTx - r.p_WRx).norm()),
            gate_end_x_m,
        }
    }
}

/// Why a wall cue fired: the fit and its quality.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WallEvidence {
    /// Front-face reflection `20 log10 |Γ|` at the centre frequency (dB).
    pub front_reflection_db: f64,
    /// Back-face echo relative to the front face's, `20 log10 |(1 − Γ²) e^{−2jδ}|` at the
    /// centre frequency and normal incidence (dB).
    pub back_face_db: f64,
    /// Residual energy over the gated echo energy (dB).
    pub misfit_db: f64,
    /// One-sigma uncertainty of the permittivity, from the fit's covariance with the
    /// residual as noise (independent samples: one per range cell of the gate).
    pub permittivity_sigma: f64,
    /// One-sigma uncertainty of the thickness (m), likewise.
    pub thickness_sigma_m: f64,
    /// The gate [from, to] (m, world x).
    pub gate_x_m: [f64; 2],
    /// Calibrations done (one per depth tried).
    pub calibrations: usize,
}

/// A wall in front of the target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WallCue {
    /// x of the face toward the radar (m).
    pub x_front_m: f64,
    /// Thickness (m).
    pub thickness_m: f64,
    /// Relative permittivity ε_r.
    pub permittivity: f64,
    /// Loss tangent tan δ.
    pub loss_tangent: f64,
    /// Front-face reflection above [`WallOptions::min_reflectance_db`] (dB).
    pub confidence_db: f64,
    /// The evidence.
    pub evidence: WallEvidence,
}

/// Parameters of the fit: ε_r, d (m), tan δ, Δx (m).
type Params = [f64; 4];

/// Most calibrations (depth updates) before the fit settles for the last depth.
const MAX_CALIBRATIONS: usize = 6;
/// Depth update below which the calibration is not redone (m).
const DEPTH_TOLERANCE_M: f64 = 1e-4;
/// Zero padding of the delay profiles.
const OVERSAMPLE: usize = 4;

/// The gated, windowed delay profiles of data and model.
struct Profiler {
    freqs_hz: Vec<f64>,
    window: Vec<f64>,
    fft: Arc<dyn Fft<f64>>,
    fft_forward: Arc<dyn Fft<f64>>,
    len: usize,
    /// Gate weights over the profile's samples `first..first + gate.len()`.
    first: usize,
    gate: Vec<f64>,
    /// Incidence angle at the front face (rad).
    theta_rad: f64,
}

impl Profiler {
    fn profile(&self, spectrum: &[Complex64]) -> Vec<Complex64> {
        let mut buf = vec![Complex64::new(0.0, 0.0); self.len];
        for ((b, z), w) in buf.iter_mut().zip(spectrum).zip(&self.window) {
            *b = z * *w;
        }
        self.fft.process(&mut buf);
        (0..self.gate.len())
            .map(|i| buf[(self.first + i) % self.len] * self.gate[i])
            .collect()
    }

    /// The spectrum passed through the gate (no window): its first `spectrum.len()` bins.
    fn gated_spectrum(&self, spectrum: &[Complex64]) -> Vec<Complex64> {
        let mut buf = vec![Complex64::new(0.0, 0.0); self.len];
        buf[..spectrum.len()].copy_from_slice(spectrum);
        self.fft.process(&mut buf);
        let mut gated = vec![Complex64::new(0.0, 0.0); self.len];
        for (i, g) in self.gate.iter().enumerate() {
            let m = (self.first + i) % self.len;
            gated[m] = buf[m] * *g;
        }
        self.fft_forward.process(&mut gated);
        gated[..spectrum.len()]
            .iter()
            .map(|z| z / self.len as f64)
            .collect()
    }

    /// The slab's reflection at `f` Hz for E across the plane of incidence (TE).
    fn slab_reflection(&self, eps: f64, d: f64, tan_d: f64, f: f64) -> Complex64 {
        let m = Dielectric {
            permittivity: eps,
            loss_tangent: tan_d,
        };
        slab(&m, d, f, self.theta_rad, PlanePolarisation::Te).0
    }

    fn model(&self, mirror: &[Complex64], p: &Params) -> Vec<Complex64> {
        let spectrum: Vec<Complex64> = self
            .freqs_hz
            .iter()
            .zip(mirror)
            .map(|(&f, c)| {
                let shift = Complex64::from_polar(1.0, -2.0 * TAU * f * p[3] / SPEED_OF_LIGHT_MPS);
                c * shift * self.slab_reflection(p[0], p[1], p[2], f)
            })
            .collect();
        self.profile(&spectrum)
    }
}

fn energy(v: &[Complex64]) -> f64 {
    v.iter().map(Complex64::norm_sqr).sum()
}

fn misfit(data: &[Complex64], model: &[Complex64]) -> f64 {
    data.iter()
        .zip(model)
        .map(|(a, b)| (a - b).norm_sqr())
        .sum()
}

/// Largest loss tangent fitted: wet concrete and brick stay below 0.3 in the band.
const LOSS_TANGENT_MAX: f64 = 0.5;

/// Keep parameters physical: ε_r in [1, max], d > 0, tan δ in [0, max].
fn clamp(p: Params, eps_max: f64) -> Params {
    [
        p[0].clamp(1.0, eps_max),
        p[1].max(1e-4),
        p[2].clamp(0.0, LOSS_TANGENT_MAX),
        p[3],
    ]
}

/// Levenberg–Marquardt on the complex residual, numeric Jacobian; returns the parameters,
/// the residual energy and `(JᵀJ)⁻¹`.
fn levenberg_marquardt(
    pr: &Profiler,
    mirror: &[Complex64],
    data: &[Complex64],
    start: Params,
    eps_max: f64,
) -> (Params, f64, Option<nalgebra::Matrix4<f64>>) {
    use nalgebra::{Matrix4, Vector4};
    let mut p = start;
    let mut cost = misfit(data, &pr.model(mirror, &p));
    let mut lambda: f64 = 1e-3;
    let steps = [1e-6, 1e-7, 1e-6, 1e-7];
    let mut jtj_last = None;
    for _ in 0..100 {
        let base = pr.model(mirror, &p);
        let cols: Vec<Vec<Complex64>> = (0..4)
            .map(|k| {
                let h = steps[k] * p[k].abs().max(1e-2);
                let (mut a, mut b) = (p, p);
                a[k] += h;
                b[k] -= h;
                let (ma, mb) = (pr.model(mirror, &a), pr.model(mirror, &b));
                ma.iter()
                    .zip(&mb)
                    .map(|(x, y)| (x - y) / (2.0 * h))
                    .collect()
            })
            .collect();
        let mut jtj = Matrix4::zeros();
        let mut jtr = Vector4::zeros();
        for i in 0..data.len() {
            let r = data[i] - base[i];
            for a in 0..4 {
                jtr[a] += (cols[a][i].conj() * r).re;
                for b in 0..4 {
                    jtj[(a, b)] += (cols[a][i].conj() * cols[b][i]).re;
                }
            }
        }
        jtj_last = jtj.try_inverse();
        let mut improved = false;
        for _ in 0..12 {
            let mut damped = jtj;
            for a in 0..4 {
                damped[(a, a)] *= 1.0 + lambda;
            }
            let Some(step) = damped.lu().solve(&jtr) else {
                lambda *= 10.0;
                continue;
            };
            let trial = clamp(
                [
                    p[0] + step[0],
                    p[1] + step[1],
                    p[2] + step[2],
                    p[3] + step[3],
                ],
                eps_max,
            );
            let c = misfit(data, &pr.model(mirror, &trial));
            if c < cost {
                let rel = (cost - c) / cost.max(f64::MIN_POSITIVE);
                p = trial;
                cost = c;
                lambda = (lambda * 0.3).max(1e-9);
                improved = rel > 1e-10;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (p, cost, jtj_last)
}

/// Most starts of the fit.
const STARTS: usize = 6;

/// Starts of the fit: the best points of a grid in n, n d and tan δ by the magnitude of the
/// calibrated, gated reflection `|R_m(f)|` (which the depth offset does not change) over the
/// band's interior (the gate smears two of its own bandwidths at each band edge), the best
/// per n and then the [`STARTS`] best of those local minima in n (the interior alone can
/// leave a thin dense slab and a thick light one alike); each with the depth offset that
/// best matches the complex reflection, within two range cells.
fn grid_starts(
    pr: &Profiler,
    reflection: &[Complex64],
    opts: &WallOptions,
    optical_max_m: f64,
    cell_m: f64,
) -> Vec<Params> {
    let edge = (2 * pr.len)
        .div_ceil(pr.gate.len().max(1))
        .min(reflection.len() / 4);
    let inner = edge..reflection.len() - edge;
    let mags: Vec<f64> = reflection[inner.clone()].iter().map(|z| z.norm()).collect();
    let freqs = &pr.freqs_hz[inner.clone()];
    let n_max = opts.permittivity_max.sqrt();
    let (n_steps, o_step) = (80usize, cell_m / 32.0);
    let o_steps = ((optical_max_m / o_step).ceil() as usize).max(2);
    let per_n: Vec<(f64, Params)> = (0..n_steps)
        .map(|i| {
            let n = 1.02 * (n_max / 1.02).powf(i as f64 / (n_steps - 1) as f64);
            let mut best = (f64::INFINITY, [n * n, o_step / n, 0.0, 0.0]);
            for j in 1..=o_steps {
                let d = j as f64 * o_step / n;
                for tan_d in [0.0, 0.02, 0.05, 0.1] {
                    let c: f64 = freqs
                        .iter()
                        .zip(&mags)
                        .map(|(&f, m)| (m - pr.slab_reflection(n * n, d, tan_d, f).norm()).powi(2))
                        .sum();
                    if c < best.0 {
                        best = (c, [n * n, d, tan_d, 0.0]);
                    }
                }
            }
            best
        })
        .collect();
    let mut minima: Vec<(f64, Params)> = (0..n_steps)
        .filter(|&i| {
            (i == 0 || per_n[i].0 <= per_n[i - 1].0)
                && (i + 1 == n_steps || per_n[i].0 <= per_n[i + 1].0)
        })
        .map(|i| per_n[i])
        .collect();
    minima.sort_by(|a, b| a.0.total_cmp(&b.0));
    minima
        .into_iter()
        .take(STARTS)
        .map(|(_, mut p)| {
            p[3] = best_offset(pr, reflection, inner.clone(), &p, cell_m);
            p
        })
        .collect()
}

/// The depth offset Δx (m, within ±2 range cells) whose shift best matches the model
/// `p` to the reflection over the bins `inner`: the largest `Re Σ R_m conj(R) e^{+4πj f Δx / c}`.
fn best_offset(
    pr: &Profiler,
    reflection: &[Complex64],
    inner: std::ops::Range<usize>,
    p: &Params,
    cell_m: f64,
) -> f64 {
    let freqs = &pr.freqs_hz[inner.clone()];
    let r: Vec<Complex64> = freqs
        .iter()
        .map(|&f| pr.slab_reflection(p[0], p[1], p[2], f))
        .collect();
    let mut best = (f64::NEG_INFINITY, 0.0);
    for k in -160..=160 {
        let dx = k as f64 * cell_m / 80.0;
        let score: f64 = freqs
            .iter()
            .zip(&reflection[inner.clone()])
            .zip(&r)
            .map(|((&f, m), r)| {
                let shift = Complex64::from_polar(1.0, 2.0 * TAU * f * dx / SPEED_OF_LIGHT_MPS);
                (m * r.conj() * shift).re
            })
            .sum();
        if score > best.0 {
            best = (score, dx);
        }
    }
    best.1
}

/// Mirror depth x (m) of a two-way delay τ (s) for antennas `b` m apart at `x_ap`.
fn x_of_delay(tau_s: f64, x_ap: f64, b: f64) -> Option<f64> {
    let half = 0.5 * SPEED_OF_LIGHT_MPS * tau_s;
    (half > 0.5 * b).then(|| x_ap + (half * half - 0.25 * b * b).sqrt())
}

/// Two-way delay (s) of a mirror at depth `x` (m).
fn delay_of_x(x: f64, x_ap: f64, b: f64) -> f64 {
    2.0 * ((x - x_ap).powi(2) + 0.25 * b * b).sqrt() / SPEED_OF_LIGHT_MPS
}

/// A fit of the slab model: its parameters at the final depth, residual energy and
/// `(JᵀJ)⁻¹`.
struct Fit {
    p: Params,
    x_front_m: f64,
    cost: f64,
    cov: Option<nalgebra::Matrix4<f64>>,
    calibrations: usize,
}

/// The Hann-windowed delay profiler of `data`, ungated (`first` 0, gate of ones).
fn profiler(w: &Waveform, n: usize) -> Profiler {
    let len = OVERSAMPLE * n;
    let mut planner = FftPlanner::new();
    Profiler {
        freqs_hz: (0..n).map(|k| w.frequency_hz(k)).collect(),
        window: Window::Hann.weights(n),
        fft: planner.plan_fft_inverse(len),
        fft_forward: planner.plan_fft_forward(len),
        len,
        first: 0,
        gate: vec![1.0; len],
        theta_rad: 0.0,
    }
}

/// The front face's profile sample: the first local maximum within 12 dB of the strongest
/// echo between two range cells past the antennas (clear of the Tx-Rx coupling's main
/// lobe) and `m_end` (a weak front face's back-face echo can be as strong).
fn front_face(
    full: &[Complex64],
    m_end: usize,
    dt: f64,
    data: &WallData<'_>,
    cell_m: f64,
) -> Option<usize> {
    let (x_ap, b) = (data.x_aperture_m, data.baseline_m);
    let ahead =
        |m: &usize| x_of_delay(*m as f64 * dt, x_ap, b).is_some_and(|x| x > x_ap + 2.0 * cell_m);
    let strongest = (0..m_end)
        .filter(ahead)
        .map(|m| full[m].norm())
        .max_by(f64::total_cmp)?;
    (1..m_end).filter(ahead).find(|&m| {
        let a = full[m].norm();
        a >= 0.25 * strongest && a >= full[m - 1].norm() && a >= full[m + 1].norm()
    })
}

/// The gate over profile samples `m0..m_end`: ones, with a cosine taper of two range
/// cells' worth of samples at each end.
fn gate(span: usize, taper: usize) -> Vec<f64> {
    (0..span)
        .map(|i| {
            let e = i.min(span - 1 - i) as f64 / taper.max(1) as f64;
            if e >= 1.0 {
                1.0
            } else {
                0.5 - 0.5 * (std::f64::consts::PI * e).cos()
            }
        })
        .collect()
}

/// Fit the slab to the gated profile `gated`, redoing the calibration at each new depth
/// from `x_ref` (module docs).
fn fit<E>(
    pr: &mut Profiler,
    data: &WallData<'_>,
    gated: &[Complex64],
    mut x_ref: f64,
    mirror: &mut dyn FnMut(f64) -> Result<Vec<Complex64>, E>,
    opts: &WallOptions,
    cell_m: f64,
) -> Result<Option<Fit>, E> {
    let n = pr.freqs_hz.len();
    let optical_max_m = (data.gate_end_x_m - x_ref).max(cell_m);
    let mut start: Option<Params> = None;
    let mut calibrations = 0;
    loop {
        pr.theta_rad = (0.5 * data.baseline_m / (x_ref - data.x_aperture_m)).atan();
        let cal = mirror(x_ref)?;
        calibrations += 1;
        let from = match start {
            Some(q) => vec![q],
            None => {
                let spectrum = pr.gated_spectrum(&data.mean_echo[..n]);
                // Nothing near a reflection of `min_reflectance_db` in the gate: no wall.
                let (d, c) = (peak_of(gated), peak_of(&pr.profile(&cal)));
                if d.is_nan()
                    || c.is_nan()
                    || d <= 0.0
                    || c <= 0.0
                    || 20.0 * (d / c).log10() < opts.min_reflectance_db - 6.0
                {
                    return Ok(None);
                }
                let reflection: Vec<Complex64> =
                    spectrum.iter().zip(&cal).map(|(s, c)| s / c).collect();
                grid_starts(pr, &reflection, opts, optical_max_m, cell_m)
            }
        };
        let fits = from
            .into_iter()
            .map(|q| levenberg_marquardt(pr, &cal, gated, q, opts.permittivity_max));
        let Some((q, cost, cov)) = fits.min_by(|a, b| a.1.total_cmp(&b.1)) else {
            return Ok(None);
        };
        x_ref += q[3];
        start = Some([q[0], q[1], q[2], 0.0]);
        if q[3].abs() < DEPTH_TOLERANCE_M || calibrations >= MAX_CALIBRATIONS {
            return Ok(Some(Fit {
                p: q,
                x_front_m: x_ref,
                cost,
                cov,
                calibrations,
            }));
        }
    }
}

/// The largest magnitude of a profile.
fn peak_of(v: &[Complex64]) -> f64 {
    v.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// The evidence of fit `f` on the gated profile `gated` (module docs).
fn evidence(f: &Fit, gated: &[Complex64], fc_hz: f64, gate_x_m: [f64; 2]) -> WallEvidence {
    let one = Complex64::new(1.0, 0.0);
    let idx = Dielectric {
        permittivity: f.p[0],
        loss_tangent: f.p[2],
    }
    .index();
    let gamma = (one - idx) / (one + idx);
    // At normal incidence and the centre frequency.
    let delta = idx * (TAU * fc_hz / SPEED_OF_LIGHT_MPS * f.p[1]);
    let back = (one - gamma * gamma) * (Complex64::new(0.0, -2.0) * delta).exp();
    let samples = gated.len() as f64 / OVERSAMPLE as f64;
    let sigma2 = f.cost / (2.0 * samples - 4.0).max(1.0);
    let sd = |k: usize| {
        f.cov
            .map_or(f64::NAN, |c| (sigma2 * c[(k, k)]).max(0.0).sqrt())
    };
    WallEvidence {
        front_reflection_db: 20.0 * gamma.norm().log10(),
        back_face_db: 20.0 * back.norm().log10(),
        misfit_db: 10.0 * (f.cost / energy(gated)).max(1e-30).log10(),
        permittivity_sigma: sd(0),
        thickness_sigma_m: sd(1),
        gate_x_m,
        calibrations: f.calibrations,
    }
}

/// Find a wall in `data` (module docs). `mirror(x)` is the calibration: the mean echo of a
/// perfect mirror at depth `x` over the same pulses. `Ok(None)`: no plane echo in front of
/// the gate's end passes the tests (or the gate's end lies past the sweep's unambiguous
/// delay, or the data are too short to tell).
pub fn wall_cue<E>(
    data: &WallData<'_>,
    mirror: &mut dyn FnMut(f64) -> Result<Vec<Complex64>, E>,
    opts: &WallOptions,
) -> Result<Option<WallCue>, E> {
    let w = data.waveform;
    let n = w.samples.min(data.mean_echo.len());
    if n < 8 {
        return Ok(None);
    }
    let mut pr = profiler(&w, n);
    let dt = 1.0 / (pr.len as f64 * w.frequency_step_hz());
    let (x_ap, b) = (data.x_aperture_m, data.baseline_m);
    let cell_m = SPEED_OF_LIGHT_MPS / (2.0 * w.bandwidth_hz);
    let end_delay = delay_of_x(data.gate_end_x_m, x_ap, b);
    if end_delay >= w.unambiguous_delay_s() {
        return Ok(None);
    }
    let m_end = ((end_delay / dt).floor() as usize).min(pr.len - 1);
    let full = pr.profile(&data.mean_echo[..n]);
    let Some(peak) = front_face(&full, m_end, dt, data, cell_m) else {
        return Ok(None);
    };
    let Some(x_ref) = x_of_delay(peak as f64 * dt, x_ap, b) else {
        return Ok(None);
    };
    // The gate: two cells before the front face to the gate's end.
    let x0 = x_ref - 2.0 * cell_m;
    let m0 = (delay_of_x(x0.max(x_ap), x_ap, b) / dt).floor() as usize;
    if m_end <= m0 + 4 {
        return Ok(None);
    }
    pr.first = m0;
    pr.gate = gate(
        m_end - m0,
        (2.0 * cell_m / SPEED_OF_LIGHT_MPS / dt).round() as usize,
    );
    let gated = pr.profile(&data.mean_echo[..n]);
    let e = energy(&gated);
    if e.is_nan() || e <= 0.0 {
        return Ok(None);
    }
    let Some(f) = fit(&mut pr, data, &gated, x_ref, mirror, opts, cell_m)? else {
        return Ok(None);
    };
    let ev = evidence(&f, &gated, w.center_frequency_hz(), [x0, data.gate_end_x_m]);
    let n_re = Dielectric {
        permittivity: f.p[0],
        loss_tangent: f.p[2],
    }
    .index()
    .re;
    let is_wall = ev.front_reflection_db >= opts.min_reflectance_db
        && ev.back_face_db >= opts.back_face_floor_db
        && ev.misfit_db <= opts.max_misfit_db
        && f.x_front_m + n_re * f.p[1] < data.gate_end_x_m - cell_m
        // A fit that ends on a bound explains the echo by something else than a slab.
        && f.p[2] < 0.99 * LOSS_TANGENT_MAX
        && f.p[0] < 0.99 * opts.permittivity_max;
    Ok(is_wall.then(|| WallCue {
        x_front_m: f.x_front_m,
        thickness_m: f.p[1],
        permittivity: f.p[0],
        loss_tangent: f.p[2],
        confidence_db: ev.front_reflection_db - opts.min_reflectance_db,
        evidence: ev,
    }))
}
