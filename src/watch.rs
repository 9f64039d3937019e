//! Watching long work from outside: a [`Watch`] hears every finished unit
//! of work (a robot of a run, a stage or robot of a study) and can ask the
//! work to stop. The work asks [`Watch::cancelled`] between units, so it
//! stops within one unit (one robot's simulation and calibrations), and
//! returns [`Error::Cancelled`] before writing anything. The command line
//! watches nothing (Ctrl-C ends its process; `--resume` picks up the
//! finished robots); the Python package reports progress and turns Ctrl-C
//! into a cancellation.

use crate::error::{Error, Result};

/// One finished unit of work: `done` of `total` units of `stage` of job
/// `job` (a scenario's name).
#[derive(Debug, Clone, Copy)]
pub struct Step<'a> {
    /// The job (scenario or study name).
    pub job: &'a str,
    /// What is being done (`robots`, `plan`, `identifiability`, …).
    pub stage: &'a str,
    /// Units of the stage finished so far.
    pub done: usize,
    /// Units of the stage.
    pub total: usize,
}

/// Hears progress and decides whether the work goes on. Called from the
/// worker threads, in any order within a stage.
pub trait Watch: Sync {
    /// A unit of work finished.
    fn step(&self, _step: Step<'_>) {}
    /// Whether the work should stop now (asked between units).
    fn cancelled(&self) -> bool {
        false
    }
    /// Returns once every step reported so far has been heard (a watcher
    /// that hears them on another thread answers after the last one), so
    /// that [`Watch::cancelled`] asked next includes what they decided:
    /// asked before anything is written.
    fn flush(&self) {}
}

/// Watches nothing: never cancels.
pub struct Unwatched;

impl Watch for Unwatched {}

/// `Err(Error::Cancelled)` naming `what` (where the work stopped) if `w`
/// asks the work to stop.
pub fn go_on(w: &dyn Watch, what: &str) -> Result<()> {
    if w.cancelled() {
        Err(Error::Cancelled(format!("stopped before {what}")))
    } else {
        Ok(())
    }
}
