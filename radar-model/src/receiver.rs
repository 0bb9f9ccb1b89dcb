//! The receiver behind the antennas: direct leakage from the Tx horn into the Rx horn, and
//! the analogue-to-digital converter.
//!
//! Amplitudes are in the echo model's unit: the voltage ratio to the transmitted wave,
//! `√(P_r / P_t)` (a 1 m² target at range R returns `√G_t G_r λ / ((4π)^1.5 R²)`,
//! [`crate::EchoModel::reference_amplitude`]).
//!
//! # Tx–Rx coupling
//! Two horns side by side leak into each other: a wave of amplitude `a_c` (the isolation
//! `20 log10 a_c`, typically −30 to −50 dB for open horns a few centimetres apart) over
//! the straight path between the two phase centres, `τ_c = |p_Tx − p_Rx| / c`, so each
//! dechirped sample gains `a_c exp(−j 2π f_n τ_c)` (the same phase convention as every
//! scatterer's). It moves with the head, not with the scene: it is the same at every pulse,
//! so a background removed as the scan's mean echo (`[imaging] background = "mean"`) takes it
//! out.
//!
//! # ADC
//! An `N`-bit mid-rise converter on each of I and Q spanning `[−FS, FS]`: step
//! `Δ = 2 FS / 2^N`, levels at `(k + ½) Δ`, inputs beyond the span clipped to the outer
//! levels. On a signal that crosses many steps the error is uniform, variance `Δ²/12` per
//! component (Widrow & Kollár, *Quantization Noise*, 2008, ch. 4), so a full-scale tone on
//! one component has `SQNR = 6.02 N + 1.76 dB`.
//!
//! # Phase noise
//! The oscillator that makes the chirp also demodulates it, so what the dechirped echo of a
//! contribution delayed by τ carries is the oscillator's phase change over τ,
//! `ε(t) = φ(t) − φ(t − τ)` (the range correlation of phase noise). In the oscillator's
//! white-FM region the phase noise falls as `1/f²`: one-sided `S_φ(f) = h / f²` (rad²/Hz),
//! the data sheet's single-sideband `L(f) = S_φ(f) / 2`, so `h = 2 f₀² 10^{L(f₀)/10}` from
//! `L(f₀)` at an offset f₀. φ is then a Wiener process:
//!
//! ```text
//! Var[φ(t) − φ(t − τ)] = ∫₀^∞ S_φ(f) · 4 sin²(π f τ) df = 2π² h τ     (rad²)
//! ```
//!
//! (`∫₀^∞ sin²(a x)/x² dx = π a / 2`, Gradshteyn & Ryzhik 3.821.9). The model takes the samples of a sweep
//! to lie further apart in time than any τ of the scene (a sweep lasts milliseconds at the
//! PRF of a few hertz, τ is nanoseconds; the waveform itself has no time axis), so their ε
//! are independent; the contributions of one sample share the
//! oscillator's path back from the sample's instant, so, sorted by delay, each adds an
//! independent increment of variance `2π² h (τ_k − τ_{k−1})` to the one before
//! ([`PhaseNoise::chain`]). At the scanner's ranges this is small: L = −80 dBc/Hz at
//! 100 kHz gives 4.9 mrad RMS at τ = 6 ns (the suitcase's 0.9 m there and back).

use crate::{Complex64, RadarError};
use rand_core::Rng;

/// The receiver's impairments (module docs); the default has none.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReceiverSpec {
    /// Amplitude of the direct Tx→Rx leakage `a_c` (voltage ratio to the transmitted
    /// wave, ≥ 0); 0 (or anything not > 0): none.
    pub coupling: f64,
    /// The converter; `None`: ideal (f32 samples).
    pub adc: Option<Adc>,
    /// The oscillator's phase noise; `None`: none.
    pub phase_noise: Option<PhaseNoise>,
}

/// The oscillator's phase noise in its white-FM (`1/f²`) region (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseNoise {
    /// `h` of `S_φ(f) = h / f²` (rad²·Hz).
    h: f64,
}

impl PhaseNoise {
    /// From the single-sideband phase noise `L` (dBc/Hz, finite) at offset `offset_hz`
    /// (> 0): `h = 2 f₀² 10^{L/10}`.
    pub fn new(dbc_per_hz: f64, offset_hz: f64) -> Result<Self, RadarError> {
        if !(dbc_per_hz.is_finite() && dbc_per_hz < 0.0) {
            return Err(RadarError::OutOfRange {
                name: "phase_noise_dbc_hz",
                value: dbc_per_hz,
                reason: "must be finite and < 0",
            });
        }
        RadarError::require_positive("phase_noise_offset_hz", offset_hz)?;
        Ok(Self {
            h: 2.0 * offset_hz * offset_hz * 10f64.powf(dbc_per_hz / 10.0),
        })
    }

    /// `h` of `S_φ(f) = h / f²` (rad²·Hz).
    pub fn h_rad2_hz(&self) -> f64 {
        self.h
    }

    /// Variance of the phase change over a delay τ (s): `2π² h τ` (rad²).
    pub fn variance_rad2(&self, delay_s: f64) -> f64 {
        2.0 * std::f64::consts::PI * std::f64::consts::PI * self.h * delay_s.max(0.0)
    }

    /// A fresh chain for one sweep of `samples` samples (see [`PhaseChain`]).
    pub fn chain(&self, samples: usize) -> PhaseChain {
        PhaseChain {
            noise: *self,
            epsilon: vec![0.0; samples],
            delay_s: 0.0,
        }
    }
}

/// One sweep's phase errors, walked out along the delays in increasing order: after
/// [`PhaseChain::advance`] to τ, `epsilon[n]` is sample n's `φ(t_n) − φ(t_n − τ)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseChain {
    noise: PhaseNoise,
    epsilon: Vec<f64>,
    delay_s: f64,
}

impl PhaseChain {
    /// Walk every sample's error from the last delay to `delay_s` (s; a smaller delay than
    /// the last leaves them as they are: callers go in increasing order).
    pub fn advance(&mut self, delay_s: f64, rng: &mut impl Rng) -> &[f64] {
        if delay_s > self.delay_s {
            let sigma = self.noise.variance_rad2(delay_s - self.delay_s).sqrt();
            for e in &mut self.epsilon {
                *e += sigma * crate::noise::standard_normal(rng);
            }
            self.delay_s = delay_s;
        }
        &self.epsilon
    }
}

/// An `bits`-bit mid-rise ADC on I and Q (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adc {
    /// Resolution (bits, 1..=24).
    bits: u32,
    /// Full scale `FS` of each component (the echo's unit, > 0).
    full_scale: f64,
}

/// Largest ADC resolution taken (bits): beyond it the f32 samples resolve less.
pub const MAX_ADC_BITS: u32 = 24;

impl Adc {
    /// The converter, checked: 1..=24 bits, a finite full scale > 0.
    pub fn new(bits: u32, full_scale: f64) -> Result<Self, RadarError> {
        if !(1..=MAX_ADC_BITS).contains(&bits) {
            return Err(RadarError::OutOfRange {
                name: "adc_bits",
                value: f64::from(bits),
                reason: "must be 1..=24",
            });
        }
        RadarError::require_positive("adc_full_scale", full_scale)?;
        Ok(Self { bits, full_scale })
    }

    /// Resolution (bits).
    pub fn bits(&self) -> u32 {
        self.bits
    }

    /// Full scale of each component (the echo's unit).
    pub fn full_scale(&self) -> f64 {
        self.full_scale
    }

    /// The step `Δ = 2 FS / 2^N`.
    pub fn step(&self) -> f64 {
        2.0 * self.full_scale / f64::from(1u32 << self.bits.min(MAX_ADC_BITS))
    }

    /// One component converted: the nearest level `(k + ½) Δ`, clipped to the span.
    pub fn convert(&self, x: f64) -> f64 {
        let d = self.step();
        let top = self.full_scale - 0.5 * d;
        ((x / d).floor() * d + 0.5 * d).clamp(-top, top)
    }

    /// Both components of `z` converted.
    pub fn convert_iq(&self, z: Complex64) -> Complex64 {
        Complex64::new(self.convert(z.re), self.convert(z.im))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_sit_at_half_steps_and_the_span_clips() {
        let a = Adc::new(3, 1.0).unwrap();
        assert_eq!(a.step(), 0.25);
        assert_eq!(a.convert(0.01), 0.125);
        assert_eq!(a.convert(-0.01), -0.125);
        assert_eq!(a.convert(0.3), 0.375);
        assert_eq!(a.convert(5.0), 0.875);
        assert_eq!(a.convert(-5.0), -0.875);
        assert!(Adc::new(0, 1.0).is_err() && Adc::new(25, 1.0).is_err());
        assert!(Adc::new(8, 0.0).is_err() && Adc::new(8, f64::NAN).is_err());
    }
}
