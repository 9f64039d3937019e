//! One writer per output: `bench run` (whose progress directory
//! `OUT.partial` two runs would share) first takes an exclusive lock on
//! `.OUT.lock` beside its output (an advisory `flock`, released
//! when the process ends, however it ends), so a second command into the
//! same `OUT` stops before any work with "another bench is writing OUT"
//! instead of failing half-way in the other's temporary files. The lock
//! file is removed when the lock is dropped; a lock taken on a file that
//! another process removed meanwhile is taken again on the new one.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::path::{Path, PathBuf};

/// A held output lock; dropping it releases and removes it.
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    _file: File,
}

/// `.NAME.lock` in the directory of `target`.
pub fn lock_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    dir.join(format!(".{name}.lock"))
}

#[cfg(unix)]
fn same_file(f: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.ino() == b.ino() && a.dev() == b.dev(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &File, path: &Path) -> bool {
    path.exists()
}

/// Takes the lock of output `target` (its directory must exist: call
/// [`crate::io::output_set::check_writable`] first), or says who holds it.
pub fn lock_output(target: &Path) -> Result<OutputLock> {
    let path = lock_path(target);
    let io = |e: std::io::Error| Error::io(path.display().to_string(), e);
    loop {
        let file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(Error::Option(format!(
                    "another bench is writing {} (it holds {}): wait for it to finish, or give another output",
                    target.display(),
                    path.display()
                )));
            }
            Err(TryLockError::Error(e)) => return Err(io(e)),
        }
        // The holder before us may have removed the file after we opened
        // it: then our lock is on a file nobody else can see.
        if same_file(&file, &path) {
            return Ok(OutputLock { path, _file: file });
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_of_one_output_is_refused_until_the_first_is_dropped() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("run");
        let a = lock_output(&out).unwrap();
        assert!(lock_path(&out).is_file());
        let e = lock_output(&out).unwrap_err().to_string();
        assert!(
            e.contains("another bench is writing") && e.contains("run"),
            "{e}"
        );
        // Another output is free.
        let _b = lock_output(&t.path().join("other")).unwrap();
        drop(a);
        assert!(!lock_path(&out).exists());
        let _c = lock_output(&out).unwrap();
    }
}
