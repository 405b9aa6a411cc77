//! Where the main job reports what it is doing.

/// Where the main job reports what it is doing; implemented by the example
/// with progress bars. Every method has an empty default.
pub trait Progress: Sync {
    /// A stage starts; `total` units of work (0 when unknown).
    fn start(&self, _stage: &str, _total: u64) {}
    /// `n` more units of the current stage are done (any thread).
    fn advance(&self, _n: u64) {}
    /// The current stage is over.
    fn finish(&self) {}
}

/// No progress reports.
pub struct Quiet;
impl Progress for Quiet {}
