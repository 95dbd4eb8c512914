//! Progress of a long workflow, reported by the library and shown by whoever calls it (the
//! command line draws bars; a test or another program may ignore it).

/// Receives the stages of a workflow and their steps. Steps may arrive from several threads
/// at once.
pub trait Progress: Sync {
    /// A stage of `len` steps begins; the previous one, if any, has ended.
    fn begin(&self, stage: &str, len: usize);
    /// One step of the current stage is done.
    fn step(&self);
    /// The last stage has ended.
    fn end(&self);
}

/// Progress that nobody watches.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn begin(&self, _stage: &str, _len: usize) {}
    fn step(&self) {}
    fn end(&self) {}
}
