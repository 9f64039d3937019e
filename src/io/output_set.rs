//! All-or-nothing outputs. A command writes its whole output set into a
//! fresh temporary directory beside the target and swaps it into place at
//! the end, so a failure part-way (a full disk, a name taken by a directory,
//! an interruption) leaves the previous set as it was, and two runs into the
//! same directory never mix their files. Entries of the old directory that
//! are not the command's own (e.g. `study/` inside `results/<name>/`) are
//! carried over into the new one.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A name beside `target` no other process or call uses:
/// `.{name}.{what}-{pid}-{nanos}-{counter}`.
fn unique_beside(target: &Path, what: &str) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    parent(target).join(format!(".{name}.{what}-{}-{nanos}-{n}", std::process::id()))
}

/// The directory `target` lives in (`.` for a bare name).
fn parent(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::io(path.display().to_string(), e)
}

/// Checks, before any work, that an output `target` (a directory set or a
/// file) can be written: its parent is created if needed and a probe
/// directory is made and removed beside it; an existing `target` must be of
/// the kind the command writes (`dir`).
pub fn check_writable(target: &Path, dir: bool) -> Result<()> {
    let p = parent(target);
    std::fs::create_dir_all(&p).map_err(|e| io(&p, e))?;
    if let Ok(m) = std::fs::metadata(target) {
        if dir && !m.is_dir() {
            return Err(Error::io(
                target.display().to_string(),
                std::io::Error::other("exists and is not a directory"),
            ));
        }
        if !dir && m.is_dir() {
            return Err(Error::io(
                target.display().to_string(),
                std::io::Error::other("is a directory, not a file"),
            ));
        }
    }
    let probe = unique_beside(target, "probe");
    std::fs::create_dir(&probe).map_err(|e| {
        Error::io(
            target.display().to_string(),
            std::io::Error::new(
                e.kind(),
                format!("cannot write the output here ({}: {e})", p.display()),
            ),
        )
    })?;
    std::fs::remove_dir(&probe).map_err(|e| io(&probe, e))
}

/// Removes a temporary directory or file, ignoring what is already gone.
fn remove(path: &Path) {
    if path.is_dir() {
        let _ = std::fs::remove_dir_all(path);
    } else {
        let _ = std::fs::remove_file(path);
    }
}

/// Writes `files` (name, content) into a fresh directory.
fn write_into(tmp: &Path, files: &[(String, String)]) -> Result<()> {
    std::fs::create_dir(tmp).map_err(|e| io(tmp, e))?;
    for (name, text) in files {
        let path = tmp.join(name);
        std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    }
    // The contents are on disk before the directory is swapped in.
    for (name, _) in files {
        let path = tmp.join(name);
        std::fs::File::open(&path)
            .and_then(|f| f.sync_all())
            .map_err(|e| io(&path, e))?;
    }
    Ok(())
}

/// Atomically exchanges two existing paths (Linux `renameat2`
/// `RENAME_EXCHANGE`); `false` where the system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> bool {
    use std::ffi::CString;
    use std::os::unix::ffi::OsStrExt;
    let (Ok(ca), Ok(cb)) = (
        CString::new(a.as_os_str().as_bytes()),
        CString::new(b.as_os_str().as_bytes()),
    ) else {
        return false;
    };
    // SAFETY: both are valid NUL-terminated paths; the call only renames.
    unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        ) == 0
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> bool {
    false
}

/// Replaces the directory `dir` by one holding exactly `files`, plus the
/// entries of the old `dir` whose names are neither in `files` nor in
/// `owned` (the command's other possible outputs, which are dropped so no
/// stale file of an earlier run with other options survives).
pub fn commit(dir: &Path, files: &[(String, String)], owned: &[&str]) -> Result<()> {
    check_writable(dir, true)?;
    let tmp = unique_beside(dir, "new");
    if let Err(e) = write_into(&tmp, files) {
        remove(&tmp);
        return Err(e);
    }
    if !dir.exists() {
        match std::fs::rename(&tmp, dir) {
            Ok(()) => return Ok(()),
            // Another run created it meanwhile: replace its set below.
            Err(_) if dir.is_dir() => {}
            Err(e) => {
                remove(&tmp);
                return Err(io(dir, e));
            }
        }
    }
    // `old` receives the previous set: swapped in one step where the system
    // can, else moved aside and replaced (a moment without `dir`).
    let old = if exchange(&tmp, dir) {
        tmp
    } else {
        let old = unique_beside(dir, "old");
        std::fs::rename(dir, &old).map_err(|e| {
            remove(&tmp);
            io(dir, e)
        })?;
        if let Err(e) = std::fs::rename(&tmp, dir) {
            let _ = std::fs::rename(&old, dir);
            remove(&tmp);
            return Err(io(dir, e));
        }
        old
    };
    carry_over(&old, dir, files, owned)?;
    std::fs::remove_dir_all(&old).map_err(|e| io(&old, e))
}

/// Moves the entries of `old` that are not this command's into `dir`.
fn carry_over(old: &Path, dir: &Path, files: &[(String, String)], owned: &[&str]) -> Result<()> {
    let entries = std::fs::read_dir(old).map_err(|e| io(old, e))?;
    for e in entries {
        let e = e.map_err(|e| io(old, e))?;
        let name = e.file_name().to_string_lossy().into_owned();
        let ours = files.iter().any(|f| f.0 == name) || owned.contains(&name.as_str());
        if !ours {
            let to = dir.join(&name);
            std::fs::rename(e.path(), &to).map_err(|err| io(&to, err))?;
        }
    }
    Ok(())
}

/// Writes one file atomically: a fresh temporary file beside it, synced,
/// then renamed over `path`; on failure the previous file is untouched and
/// the temporary removed.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    check_writable(path, false)?;
    let tmp = unique_beside(path, "new");
    let written = std::fs::write(&tmp, text)
        .and_then(|_| std::fs::File::open(&tmp).and_then(|f| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, path));
    written.map_err(|e| {
        remove(&tmp);
        io(path, e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn set(names: &[&str], text: &str) -> Vec<(String, String)> {
        names
            .iter()
            .map(|n| (n.to_string(), text.to_string()))
            .collect()
    }

    #[test]
    fn replaces_the_set_whole_and_keeps_foreign_entries() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        commit(&out, &set(&["a.md", "b.csv"], "1"), &["c.svg"]).unwrap();
        std::fs::create_dir(out.join("study")).unwrap();
        std::fs::write(out.join("study/x"), "kept").unwrap();
        std::fs::write(out.join("c.svg"), "stale").unwrap();
        commit(&out, &set(&["a.md"], "2"), &["b.csv", "c.svg"]).unwrap();
        assert_eq!(names(&out), ["a.md", "study"]);
        assert_eq!(std::fs::read_to_string(out.join("a.md")).unwrap(), "2");
        assert_eq!(
            std::fs::read_to_string(out.join("study/x")).unwrap(),
            "kept"
        );
        assert_eq!(names(tmp.path()), ["out"], "no temporary left");
    }

    /// A file that cannot be written (its name taken by a directory in the
    /// new set's way is impossible: the set is fresh; so the failure is a
    /// name that is not a file name) leaves the previous set and no temporary.
    #[test]
    fn a_failure_part_way_leaves_the_previous_set() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        commit(&out, &set(&["a.md"], "1"), &[]).unwrap();
        let bad = vec![
            ("a.md".to_string(), "2".to_string()),
            ("sub/b.md".to_string(), "2".to_string()),
        ];
        assert!(commit(&out, &bad, &[]).is_err());
        assert_eq!(std::fs::read_to_string(out.join("a.md")).unwrap(), "1");
        assert_eq!(names(tmp.path()), ["out"]);
    }

    #[test]
    fn a_file_in_the_way_is_an_error_before_work() {
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("f");
        std::fs::write(&f, "x").unwrap();
        let e = check_writable(&f, true).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        let e = write_file(tmp.path(), "x").unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        write_file(&f, "y").unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "y");
        assert_eq!(names(tmp.path()), ["f"]);
    }
}
