//! The small generic helpers of the bench: the thread pool its parallel
//! work runs on, the JSON every JSON output goes through, and the git
//! commit the outputs' metadata name.

use crate::error::{Error, Result};
use serde::Serialize;

/// A rayon pool of `threads` workers (the runs install their work on it, so
/// `--threads` bounds every parallel loop inside).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Threads(e.to_string()))
}

/// Pretty JSON of a serialisable value, newline-terminated: every file the
/// bench writes as JSON goes through here.
pub fn json<T: Serialize>(v: &T) -> Result<String> {
    serde_json::to_string_pretty(v)
        .map(|s| s + "\n")
        .map_err(|e| Error::Output(format!("JSON: {e}")))
}

/// The git commit of the source tree calbench was built from, `-dirty` if
/// its sources differ from it, `unknown` without git.
pub fn git_commit() -> String {
    let dir = env!("CARGO_MANIFEST_DIR");
    let out = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(dir)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match out(&["rev-parse", "HEAD"]) {
        Some(c) => {
            // Dirty if the inputs of a run differ from the commit (the
            // results directory itself does not count).
            let dirty = out(&[
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                "src",
                "scenarios",
                "Cargo.toml",
                "Cargo.lock",
            ])
            .is_some_and(|s| !s.is_empty());
            if dirty { format!("{c}-dirty") } else { c }
        }
        None => "unknown".into(),
    }
}

/// SHA-256 (lower-case hex) of `parts` joined by zero bytes.
pub fn sha256_hex(parts: &[&[u8]]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for (k, part) in parts.iter().enumerate() {
        if k > 0 {
            h.update([0u8]);
        }
        h.update(part);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}
