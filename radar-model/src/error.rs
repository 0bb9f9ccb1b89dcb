//! Errors of the radar model.

/// What can go wrong in the radar model. Each variant names the offending quantity.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RadarError {
    /// A parameter is out of its valid range.
    #[error("{name} = {value} is out of range: {reason}")]
    OutOfRange {
        /// Parameter name, e.g. `bandwidth_hz`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// The echo length does not match the waveform.
    #[error("echo of pulse {pulse} has {got} samples, the waveform has {expected}")]
    EchoLength {
        /// Pulse index.
        pulse: usize,
        /// Samples expected.
        expected: usize,
        /// Samples found.
        got: usize,
    },
    /// A grid is malformed.
    #[error("invalid image grid: {reason}")]
    Grid {
        /// Why.
        reason: String,
    },
    /// A random process of the model was asked for without its generator.
    #[error("{what} draws from a generator of its own: use {use_instead}")]
    NeedsGenerator {
        /// The process, e.g. `phase noise`.
        what: &'static str,
        /// The call that takes its generator.
        use_instead: &'static str,
    },
    /// A computed value went non-finite (NaN or infinite).
    #[error("non-finite {what} at pulse {pulse}")]
    NonFinite {
        /// What went non-finite.
        what: &'static str,
        /// Pulse index.
        pulse: usize,
    },
}

impl RadarError {
    /// `Ok` when `value` is finite and > 0; else [`RadarError::OutOfRange`] naming it,
    /// "must be finite and > 0".
    pub(crate) fn require_positive(name: &'static str, value: f64) -> Result<(), Self> {
        if value.is_finite() && value > 0.0 {
            return Ok(());
        }
        Err(Self::OutOfRange {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}
