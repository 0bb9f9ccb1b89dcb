//! Background removal before imaging (`[imaging] background = "mean"`): the scan's mean
//! echo subtracted from every pulse (see [`crate::Background`]).

use crate::rig::{Acquisition, PulseRecord};
use radar_model::{Complex32, Complex64};

/// The mean of echoes, per sample, summed in order (samples a shorter echo lacks count
/// as 0).
pub fn mean_echo<'a>(echoes: impl IntoIterator<Item = &'a [Complex32]>) -> Vec<Complex64> {
    let mut sum: Vec<Complex64> = Vec::new();
    let mut n = 0usize;
    for e in echoes {
        if sum.len() < e.len() {
            sum.resize(e.len(), Complex64::new(0.0, 0.0));
        }
        for (s, z) in sum.iter_mut().zip(e) {
            *s += Complex64::new(f64::from(z.re), f64::from(z.im));
        }
        n += 1;
    }
    let n = n.max(1) as f64;
    sum.into_iter().map(|s| s / n).collect()
}

/// `echo − mean`, sample by sample.
pub(crate) fn subtract(echo: &[Complex32], mean: &[Complex64]) -> Vec<Complex32> {
    let zero = Complex64::new(0.0, 0.0);
    echo.iter()
        .zip(mean.iter().chain(std::iter::repeat(&zero)))
        .map(|(z, m)| Complex32::new(z.re - m.re as f32, z.im - m.im as f32))
        .collect()
}

/// The echoes less their mean over the pulses, with the pulses' poses; no truth or
/// telemetry (imaging reads neither).
pub(crate) fn without_mean(acq: &Acquisition) -> Acquisition {
    let mean = mean_echo(acq.pulses.iter().map(|p| p.echo.as_slice()));
    let pulses = acq
        .pulses
        .iter()
        .map(|p| PulseRecord {
            echo: subtract(&p.echo, &mean),
            ..p.clone()
        })
        .collect();
    Acquisition {
        rig: acq.rig.clone(),
        waveform: acq.waveform,
        pulses,
        truth: None,
        telemetry: None,
        ending: acq.ending.clone(),
    }
}
