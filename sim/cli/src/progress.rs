//! Progress bars on the terminal (hidden when stderr is not one, or when disabled): the
//! binary's [`Progress`] for the pipeline and studies.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use sim_core::Progress;
use std::collections::BTreeMap;
use std::sync::Mutex;

/// A set of stacked progress bars, one per step label, made on the step's first update.
#[derive(Debug)]
pub struct Bars {
    multi: Option<MultiProgress>,
    bars: Mutex<BTreeMap<&'static str, ProgressBar>>,
}

impl Bars {
    /// Bars drawn on stderr if `enabled`.
    pub fn new(enabled: bool) -> Self {
        Self {
            multi: enabled.then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr())),
            bars: Mutex::new(BTreeMap::new()),
        }
    }

    /// A new bar named `what` counting to `len`.
    fn bar(&self, what: &str, len: u64) -> ProgressBar {
        match &self.multi {
            Some(m) => {
                let b = m.add(ProgressBar::new(len));
                if let Ok(style) = ProgressStyle::with_template(
                    "{msg:>8} [{bar:40.cyan/blue}] {percent:>3}% {pos}/{len} eta {eta}",
                ) {
                    b.set_style(style.progress_chars("=> "));
                }
                b.set_message(what.to_string());
                b
            }
            None => ProgressBar::hidden(),
        }
    }
}

impl Progress for Bars {
    fn update(&self, label: &'static str, done: u64, total: u64) {
        if self.multi.is_none() {
            return;
        }
        if let Ok(mut bars) = self.bars.lock() {
            let b = bars.entry(label).or_insert_with(|| self.bar(label, total));
            b.set_length(total);
            b.set_position(done);
        }
    }

    fn finish(&self, label: &'static str) {
        if let Ok(bars) = self.bars.lock()
            && let Some(b) = bars.get(label)
        {
            b.finish();
        }
    }
}
