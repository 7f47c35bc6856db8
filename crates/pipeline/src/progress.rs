//! Progress reporting from the library: only the CLI draws bars.

/// Receives the progress of a run's stages.
pub trait Progress: Sync {
    /// A stage with `total` work items begins.
    fn start(&self, stage: &str, total: u64);
    /// `n` more items are done.
    fn advance(&self, n: u64);
    /// The current stage is over.
    fn finish(&self);
}

/// Progress that goes nowhere.
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
}
