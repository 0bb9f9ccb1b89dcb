//! The chirp and its range compression.
//!
//! # Signal model
//! The radar sweeps a linear FM chirp from `f_0 = f_c - B/2` to `f_0 + B` (Hz) and
//! dechirps it against the transmitted copy. A scatterer at two-way delay `τ` (s) then gives,
//! at fast time `t_n` inside the sweep, the beat sample
//!
//! ```text
//! s_n = a · exp(-j 2π (f_0 + K t_n) τ) · exp(+j π K τ²),    K = B / T  (Hz/s)
//! ```
//!
//! The last factor is the residual video phase. twin models the samples *after deskew*
//! (the standard correction that removes it), so `s_n = a(f_n) exp(-j 2π f_n τ)` with
//! `f_n = f_0 + n Δf`, `Δf = B / (N - 1)`: the dechirped chirp and a stepped-frequency sweep
//! give the same samples. This holds while the scatterer stays within one range cell during
//! a sweep (true at the arm's speeds of ~0.1 m/s) and the beat frequency `K τ` is inside
//! the receiver band (the sample count [`Waveform::samples`] is chosen for that).
//!
//! # Range compression
//! `p(τ) = Σ_n w_n s_n exp(+j 2π (f_n - f_0) τ) / Σ_n w_n`, evaluated by a zero-padded inverse
//! FFT on the grid `τ_m = m / (M Δf)`; a lone scatterer of amplitude `a` peaks at `|p| = a`.
//! The matched filter at delay `τ` is `exp(+j 2π f_0 τ) p(τ)`. The unambiguous two-way
//! delay is `1 / Δf`.

use crate::{Complex32, Complex64, RadarError, SPEED_OF_LIGHT_MPS};
use rustfft::{Fft, FftPlanner};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The sampled chirp: `samples` frequencies evenly spaced from `start_frequency_hz` over
/// `bandwidth_hz`, both ends included.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waveform {
    /// Lowest frequency of the sweep, f_0 (Hz).
    pub start_frequency_hz: f64,
    /// Swept bandwidth B (Hz).
    pub bandwidth_hz: f64,
    /// Number of dechirped samples N per pulse.
    pub samples: usize,
}

impl Waveform {
    /// A waveform centred on `center_frequency_hz` (Hz), checked: 0 < B < 2 f_c, N ≥ 2.
    pub fn new(
        center_frequency_hz: f64,
        bandwidth_hz: f64,
        samples: usize,
    ) -> Result<Self, RadarError> {
        RadarError::require_positive("center_frequency_hz", center_frequency_hz)?;
        if !(bandwidth_hz.is_finite()
            && bandwidth_hz > 0.0
            && bandwidth_hz < 2.0 * center_frequency_hz)
        {
            return Err(RadarError::OutOfRange {
                name: "bandwidth_hz",
                value: bandwidth_hz,
                reason: "must be > 0 and below twice the centre frequency",
            });
        }
        if samples < 2 {
            return Err(RadarError::OutOfRange {
                name: "samples",
                value: samples as f64,
                reason: "need at least 2 samples per pulse",
            });
        }
        Ok(Self {
            start_frequency_hz: center_frequency_hz - 0.5 * bandwidth_hz,
            bandwidth_hz,
            samples,
        })
    }

    /// The smallest sample count whose unambiguous two-way delay `1/Δf` covers
    /// `max_two_way_delay_s` twice over (a factor-2 guard), rounded up to a power of two.
    pub fn samples_for_delay(bandwidth_hz: f64, max_two_way_delay_s: f64) -> usize {
        // 1/Δf = (N-1)/B >= 2 τ_max  =>  N >= 2 B τ_max + 1
        let n = (2.0 * bandwidth_hz * max_two_way_delay_s + 1.0)
            .ceil()
            .max(16.0) as usize;
        n.next_power_of_two()
    }

    /// Centre frequency f_c = f_0 + B/2 (Hz).
    pub fn center_frequency_hz(&self) -> f64 {
        self.start_frequency_hz + 0.5 * self.bandwidth_hz
    }

    /// Frequency step Δf = B / (N - 1) (Hz).
    pub fn frequency_step_hz(&self) -> f64 {
        self.bandwidth_hz / (self.samples - 1) as f64
    }

    /// Frequency of sample `n`, f_n = f_0 + n Δf (Hz).
    pub fn frequency_hz(&self, n: usize) -> f64 {
        self.start_frequency_hz + n as f64 * self.frequency_step_hz()
    }

    /// All sample frequencies (Hz).
    pub fn frequencies_hz(&self) -> Vec<f64> {
        (0..self.samples).map(|n| self.frequency_hz(n)).collect()
    }

    /// Unambiguous two-way delay 1/Δf (s).
    pub fn unambiguous_delay_s(&self) -> f64 {
        1.0 / self.frequency_step_hz()
    }

    /// Unambiguous one-way range c / (2 Δf) (m).
    pub fn unambiguous_range_m(&self) -> f64 {
        SPEED_OF_LIGHT_MPS * self.unambiguous_delay_s() / 2.0
    }

    /// Wavelength at the centre frequency, λ_c = c / f_c (m).
    pub fn center_wavelength_m(&self) -> f64 {
        SPEED_OF_LIGHT_MPS / self.center_frequency_hz()
    }
}

/// Range (frequency-domain) window applied before compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    /// Rectangular: sinc response, 3 dB width 0.886 c/2B, PSLR -13.26 dB.
    None,
    /// Hann: 3 dB width 1.44 c/2B, PSLR -31.5 dB (Harris 1978, table 1).
    Hann,
    /// Taylor, n̄ = 4, -35 dB design sidelobe level.
    Taylor,
}

impl Window {
    /// Window weights w_n for `n` samples, n = 0..N-1 (dimensionless, peak ≈ 1).
    pub fn weights(self, n: usize) -> Vec<f64> {
        match self {
            Window::None => vec![1.0; n],
            Window::Hann => {
                // Symmetric Hann: w_n = 0.5 - 0.5 cos(2π n / (N-1)). End points are 0;
                // use the N+2 form so that all N samples carry weight.
                (0..n)
                    .map(|i| {
                        0.5 - 0.5 * (std::f64::consts::TAU * (i + 1) as f64 / (n + 1) as f64).cos()
                    })
                    .collect()
            }
            Window::Taylor => taylor_weights(n, 4, 35.0),
        }
    }
}

/// Taylor window with `nbar` nearly equal sidelobes at `sll_db` below the peak
/// (Carrara, Goodman & Majewski, *Spotlight SAR*, app. D; the form used by scipy).
fn taylor_weights(n: usize, nbar: usize, sll_db: f64) -> Vec<f64> {
    let b = 10f64.powf(sll_db / 20.0);
    let a = b.acosh() / std::f64::consts::PI;
    let nb = nbar as f64;
    let s2 = nb * nb / (a * a + (nb - 0.5) * (nb - 0.5));
    let fm: Vec<f64> = (1..nbar)
        .map(|m| {
            let mf = m as f64;
            let mut numer = 1.0;
            let mut denom = 1.0;
            for i in 1..nbar {
                let fi = i as f64;
                numer *= 1.0 - mf * mf / (s2 * (a * a + (fi - 0.5) * (fi - 0.5)));
                if i != m {
                    denom *= 1.0 - mf * mf / (fi * fi);
                }
            }
            let sign = if m % 2 == 1 { 1.0 } else { -1.0 };
            sign * numer / (2.0 * denom)
        })
        .collect();
    let w = |x: f64| -> f64 {
        1.0 + 2.0
            * fm.iter()
                .enumerate()
                .map(|(k, f)| f * (std::f64::consts::TAU * (k + 1) as f64 * x).cos())
                .sum::<f64>()
    };
    let mid = (n as f64 - 1.0) / 2.0;
    let scale = w(0.0);
    (0..n)
        .map(|i| w((i as f64 - mid) / n as f64) / scale)
        .collect()
}

/// A range-compressed pulse on the delay grid `τ_m = m · delay_step_s`, m = 0..len.
#[derive(Debug, Clone)]
pub struct RangeProfile {
    /// Delay step of the (upsampled) profile (s).
    pub delay_step_s: f64,
    /// Profile values p(τ_m), normalised so a lone scatterer of amplitude a peaks at a.
    pub values: Vec<Complex32>,
}

impl RangeProfile {
    /// p(τ) by linear interpolation between grid points; 0 outside the kept span.
    pub fn at(&self, delay_s: f64) -> Complex32 {
        let x = delay_s / self.delay_step_s;
        if x.is_nan() || x < 0.0 {
            return Complex32::new(0.0, 0.0);
        }
        let i = x.floor() as usize;
        if i + 1 >= self.values.len() {
            return Complex32::new(0.0, 0.0);
        }
        let t = (x - i as f64) as f32;
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }
}

/// Range compression by windowed, zero-padded inverse FFT (see the module docs).
pub struct RangeCompressor {
    waveform: Waveform,
    weights: Vec<f64>,
    weight_sum: f64,
    fft_len: usize,
    fft: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for RangeCompressor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RangeCompressor")
            .field("waveform", &self.waveform)
            .field("fft_len", &self.fft_len)
            .finish()
    }
}

impl RangeCompressor {
    /// A compressor for `waveform` with `window`, upsampled `oversample` times (≥ 1) beyond
    /// the next power of two of the sample count.
    pub fn new(waveform: Waveform, window: Window, oversample: usize) -> Self {
        let weights = window.weights(waveform.samples);
        let weight_sum = weights.iter().sum();
        let fft_len = waveform.samples.next_power_of_two() * oversample.max(1);
        let fft = FftPlanner::new().plan_fft_inverse(fft_len);
        Self {
            waveform,
            weights,
            weight_sum,
            fft_len,
            fft,
        }
    }

    /// The waveform this compressor expects.
    pub fn waveform(&self) -> &Waveform {
        &self.waveform
    }

    /// Delay step of the output grid, 1 / (M Δf) (s).
    pub fn delay_step_s(&self) -> f64 {
        1.0 / (self.fft_len as f64 * self.waveform.frequency_step_hz())
    }

    /// Compress one echo, keeping delays below `max_delay_s` (s), at least two bins.
    pub fn compress(&self, echo: &[Complex32], max_delay_s: f64) -> RangeProfile {
        let mut buf = vec![Complex64::new(0.0, 0.0); self.fft_len];
        for ((b, s), w) in buf.iter_mut().zip(echo).zip(&self.weights) {
            *b = Complex64::new(f64::from(s.re), f64::from(s.im)) * (*w / self.weight_sum);
        }
        self.fft.process(&mut buf);
        let step = self.delay_step_s();
        let keep = ((max_delay_s / step).ceil() as usize + 2).clamp(2, self.fft_len);
        RangeProfile {
            delay_step_s: step,
            values: buf[..keep]
                .iter()
                .map(|z| Complex32::new(z.re as f32, z.im as f32))
                .collect(),
        }
    }

    /// The window weights in use.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(w: &Waveform, delay: f64, amp: f64) -> Vec<Complex32> {
        (0..w.samples)
            .map(|n| {
                let ph = -std::f64::consts::TAU * w.frequency_hz(n) * delay;
                Complex32::new((amp * ph.cos()) as f32, (amp * ph.sin()) as f32)
            })
            .collect()
    }

    #[test]
    fn paper_band_and_steps() {
        let w = Waveform::new(8e9, 4e9, 257).unwrap();
        assert_eq!(w.start_frequency_hz, 6e9);
        assert!((w.frequency_hz(256) - 10e9).abs() < 1e-3);
        assert!((w.frequency_step_hz() - 15.625e6).abs() < 1e-6);
        assert!(Waveform::new(8e9, 17e9, 64).is_err());
        assert!(Waveform::new(f64::NAN, 1e9, 64).is_err());
    }

    #[test]
    fn compressed_peak_sits_at_the_delay_with_the_echo_amplitude() {
        let w = Waveform::new(8e9, 4e9, 256).unwrap();
        for window in [Window::None, Window::Hann, Window::Taylor] {
            let rc = RangeCompressor::new(w, window, 8);
            let delay = 3.3e-9;
            let p = rc.compress(&tone(&w, delay, 0.5), 10e-9);
            let (imax, vmax) = p
                .values
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.norm().total_cmp(&b.1.norm()))
                .unwrap();
            let t = imax as f64 * p.delay_step_s;
            assert!(
                (t - delay).abs() <= p.delay_step_s,
                "{window:?}: {t} vs {delay}"
            );
            // Linear interpolation on an 8x grid loses at most ~1 % at the peak.
            assert!(
                (vmax.norm() - 0.5).abs() < 0.01,
                "{window:?}: {}",
                vmax.norm()
            );
            // The matched filter phase at the true delay is zero.
            let mf = p.at(delay)
                * Complex32::from_polar(
                    1.0,
                    (std::f64::consts::TAU * w.start_frequency_hz * delay) as f32,
                );
            assert!(mf.arg().abs() < 0.02, "{window:?}: phase {}", mf.arg());
        }
    }

    #[test]
    fn taylor_weights_are_symmetric_and_tapered() {
        let w = taylor_weights(64, 4, 35.0);
        for i in 0..32 {
            assert!((w[i] - w[63 - i]).abs() < 1e-12);
        }
        assert!(w[0] < 0.5 && w[31] > 0.95);
    }
}
