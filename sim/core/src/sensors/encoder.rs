//! Incremental joint encoders: quantisation to counts, optional noise and latency.
//!
//! The count is `round(q · CPR / 2π + n)` of the joint angle `q` (rad) one latency ago, with
//! `CPR` counts per joint revolution (after gearing) and `n` Gaussian noise in counts. The
//! reading in radians is `count · 2π / CPR`: its quantisation error is uniform in
//! ±π/CPR, standard deviation `2π / (CPR √12)`.

use radar_model::standard_normal;
use rand_core::Rng;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Settings of one encoder.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EncoderSpec {
    /// Counts per joint revolution, after gearing (counts/rev).
    pub counts_per_rev: f64,
    /// Standard deviation of additive noise (counts; 0 for none).
    #[serde(default)]
    pub noise_counts: f64,
    /// Delay between the shaft angle and the reported count (s).
    #[serde(default)]
    pub latency_s: f64,
}

impl EncoderSpec {
    /// Radians per count.
    pub fn resolution_rad(&self) -> f64 {
        std::f64::consts::TAU / self.counts_per_rev
    }

    /// Standard deviation of the angle an encoder reports (rad): quantisation's
    /// resolution/√12 and the count noise, added in power.
    pub fn angle_sigma_rad(&self) -> f64 {
        let r = self.resolution_rad();
        (r * r / 12.0 + (self.noise_counts * r).powi(2)).sqrt()
    }

    /// A count in radians.
    pub fn count_to_rad(&self, count: i64) -> f64 {
        count as f64 * self.resolution_rad()
    }
}

/// An encoder in operation: it remembers recent angles for its latency.
#[derive(Debug, Clone)]
pub struct Encoder {
    spec: EncoderSpec,
    history: VecDeque<(f64, f64)>,
}

impl Encoder {
    /// A new encoder.
    pub fn new(spec: EncoderSpec) -> Self {
        Self {
            spec,
            history: VecDeque::new(),
        }
    }

    /// The settings.
    pub fn spec(&self) -> &EncoderSpec {
        &self.spec
    }

    /// Record the true joint angle `q_rad` at time `t_s` (call in increasing time).
    pub fn record(&mut self, t_s: f64, q_rad: f64) {
        self.history.push_back((t_s, q_rad));
        // Keep what the latency needs, plus two older samples: a read-out may come at any
        // time up to one record interval before `t_s`, and still interpolates.
        while self.history.len() > 3 && self.history[2].0 <= t_s - self.spec.latency_s {
            self.history.pop_front();
        }
    }

    /// The count reported at time `t_s`: the angle at `t_s - latency` (linearly
    /// interpolated between recorded samples), quantised, with noise from `rng`.
    pub fn read(&self, t_s: f64, rng: &mut impl Rng) -> Option<i64> {
        let t = t_s - self.spec.latency_s;
        let q = interpolate(&self.history, t)?;
        let mut c = q * self.spec.counts_per_rev / std::f64::consts::TAU;
        if self.spec.noise_counts > 0.0 {
            c += self.spec.noise_counts * standard_normal(rng);
        }
        Some(c.round() as i64)
    }

    /// A count in radians.
    pub fn to_rad(&self, count: i64) -> f64 {
        self.spec.count_to_rad(count)
    }
}

fn interpolate(h: &VecDeque<(f64, f64)>, t: f64) -> Option<f64> {
    let first = h.front()?;
    if t <= first.0 {
        return Some(first.1);
    }
    for w in h.iter().zip(h.iter().skip(1)) {
        let ((t0, q0), (t1, q1)) = w;
        if t <= *t1 {
            let a = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
            return Some(q0 + a * (q1 - q0));
        }
    }
    h.back().map(|b| b.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::named_rng;

    #[test]
    fn quantisation_error_is_uniform_within_half_a_count() {
        let spec = EncoderSpec {
            counts_per_rev: 4096.0,
            noise_counts: 0.0,
            latency_s: 0.0,
        };
        let mut e = Encoder::new(spec);
        let mut rng = named_rng(0, "enc", 0);
        let n = 20_000;
        let mut sq = 0.0;
        for k in 0..n {
            let q = 0.001234 * k as f64;
            e.record(k as f64, q);
            let err = e.to_rad(e.read(k as f64, &mut rng).unwrap()) - q;
            assert!(err.abs() <= 0.5 * spec.resolution_rad() + 1e-12);
            sq += err * err;
        }
        // Uniform on ±Δ/2: RMS Δ/√12.
        let rms = (sq / n as f64).sqrt();
        let want = spec.resolution_rad() / 12f64.sqrt();
        assert!((rms / want - 1.0).abs() < 0.03, "{rms} vs {want}");
    }

    #[test]
    fn latency_delays_the_reading() {
        let spec = EncoderSpec {
            counts_per_rev: 1e6,
            noise_counts: 0.0,
            latency_s: 0.01,
        };
        let mut e = Encoder::new(spec);
        let mut rng = named_rng(0, "enc", 0);
        for k in 0..=100 {
            let t = k as f64 * 0.001;
            e.record(t, 2.0 * t); // 2 rad/s
        }
        let q = e.to_rad(e.read(0.1, &mut rng).unwrap());
        assert!((q - 2.0 * 0.09).abs() < 2.0 * spec.resolution_rad(), "{q}");
    }
}
