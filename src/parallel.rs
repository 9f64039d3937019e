//! The thread pools of the bench's parallel work.

use crate::error::{Error, Result};

/// A rayon pool of `threads` workers (the runs install their work on it, so
/// `--threads` bounds every parallel loop inside).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Threads(e.to_string()))
}
