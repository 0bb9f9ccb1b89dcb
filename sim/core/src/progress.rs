//! Progress of the long steps of a run, for display only.

/// Where a long computation reports how far it got. Called from any thread, in any order;
/// nothing computed depends on it.
pub trait Progress: Sync {
    /// Step `label` ("acquire", "image", "slices", "runs") has done `done` of `total` units.
    fn update(&self, label: &'static str, done: u64, total: u64);
    /// Step `label` has finished.
    fn finish(&self, label: &'static str);
}

/// No display.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn update(&self, _: &'static str, _: u64, _: u64) {}
    fn finish(&self, _: &'static str) {}
}
