//! Progress reporting as a capability the stages receive, so the library never prints: the CLI
//! passes progress bars, tests and benchmarks pass [`Silent`].

/// Receives progress of one long-running task at a time.
pub trait Progress: Sync {
    /// A task starts; `total` is the number of units it will report up to.
    fn begin(&self, label: &str, total: u64);
    /// The task has done `done` units.
    fn set(&self, done: u64, message: &str);
    /// The task ended (finished or failed).
    fn finish(&self);
}

/// Reports nothing.
pub struct Silent;

impl Progress for Silent {
    fn begin(&self, _: &str, _: u64) {}
    fn set(&self, _: u64, _: &str) {}
    fn finish(&self) {}
}
