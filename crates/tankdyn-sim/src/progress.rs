//! The one progress mechanism: the library reports simulated time and phases to a
//! [`Progress`]; a front end draws it (the CLI's bars, a Python callback). A stop request is a
//! shared flag ([`Stop`]) that every run checks between output samples.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// Receives the progress of one run.
pub trait Progress: Send {
    /// A new phase ("settling", "running", …).
    fn phase(&mut self, _message: &str) {}
    /// Simulated time `t` of `total` [s]; `real_time_factor` when known.
    fn update(&mut self, _t: f64, _total: f64, _real_time_factor: Option<f64>) {}
    /// The run is over (completed or not).
    fn finish(&mut self) {}
}

/// No progress reporting.
pub struct NoProgress;
impl Progress for NoProgress {}

/// Makes one [`Progress`] per job of a study (verify, sweep): a front end returns bars of a
/// multi-bar display.
pub trait ProgressFactory: Sync {
    fn job(&self, label: &str, total: f64) -> Box<dyn Progress>;
}

/// No progress reporting for any job.
pub struct NoProgressFactory;
impl ProgressFactory for NoProgressFactory {
    fn job(&self, _label: &str, _total: f64) -> Box<dyn Progress> {
        Box::new(NoProgress)
    }
}

/// A stop request shared between a front end (signal handler, Python's KeyboardInterrupt
/// check, an FMU's terminate) and the runs; cloning shares the flag.
#[derive(Debug, Clone, Default)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    pub fn new() -> Self {
        Self::default()
    }
    /// Asks every run that holds this flag to stop at its next output sample.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
    /// The shared flag itself (for a signal handler).
    pub fn flag(&self) -> Arc<AtomicBool> {
        self.0.clone()
    }
}
