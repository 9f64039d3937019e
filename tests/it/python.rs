//! The Python package (`python/`): builds its wheel with maturin into the
//! same target directory (the library compiled once for both), installs it
//! into a virtual environment (`target/python-venv`, with numpy and pytest,
//! and Pinocchio when pip can install it) and runs `python/tests` with
//! pytest (skip reasons shown). Skips, saying why, when Python, its
//! `venv` module or the package index is missing; under `CI=true` those fail
//! instead.

use crate::common::root;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Skips (or, under CI, fails) with `why`.
fn unavailable(why: &str) {
    if std::env::var("CI").as_deref() == Ok("true") {
        panic!("python test: {why} (CI=true)");
    }
    eprintln!("python test skipped: {why}");
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{what}: {}\n{}{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

/// The virtual environment with maturin, numpy and pytest.
fn venv(dir: &Path) -> Result<PathBuf, String> {
    let py = dir.join("bin/python");
    if !py.is_file() {
        run(
            Command::new("python3").args(["-m", "venv"]).arg(dir),
            "python3 -m venv",
        )?;
    }
    let ready = Command::new(&py)
        .args(["-c", "import numpy, pytest, maturin"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ready {
        run(
            Command::new(&py).args([
                "-m",
                "pip",
                "install",
                "-q",
                "maturin>=1.16,<2",
                "numpy",
                "pytest",
            ]),
            "pip install maturin numpy pytest",
        )?;
    }
    // Pinocchio (PyPI `pin`, ~480 MB installed, ~17 s here) for the optional
    // comparison of the calibrated URDF; without it that test skips, saying why.
    let has_pin = Command::new(&py)
        .args(["-c", "import pinocchio"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_pin
        && let Err(e) = run(
            Command::new(&py).args(["-m", "pip", "install", "-q", "pin"]),
            "pip install pin",
        )
    {
        eprintln!("optional: {e}");
    }
    Ok(py)
}

#[test]
fn python_package() {
    let root = root();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let py = match venv(&target.join("python-venv")) {
        Ok(p) => p,
        Err(e) => return unavailable(&e),
    };
    let wheels = target.join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    let bin = py.parent().unwrap();
    run(
        Command::new(bin.join("maturin"))
            .args(["build", "--release", "--quiet", "-m"])
            .arg(root.join("python/Cargo.toml"))
            .arg("-o")
            .arg(&wheels)
            .env("CARGO_TARGET_DIR", &target),
        "maturin build",
    )
    .unwrap();
    let wheel = std::fs::read_dir(&wheels)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "whl"))
        .expect("a wheel");
    run(
        Command::new(&py)
            .args([
                "-m",
                "pip",
                "install",
                "-q",
                "--force-reinstall",
                "--no-deps",
            ])
            .arg(&wheel),
        "pip install the wheel",
    )
    .unwrap();
    let bench = PathBuf::from(env!("CARGO_BIN_EXE_bench"));
    let out = Command::new(&py)
        .args(["-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .env("CALBENCH_BIN", &bench)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{text}");
    assert!(out.status.success(), "pytest failed:\n{text}");
}
