//! The front door's examples (`examples/`) build and run, and say what they
//! should: the calibration from arrays improves the verification error
//! fivefold or better (to the bench's ~0.43 mm); the bench run prints
//! every code's row.

use crate::common::root;
use std::process::Command;

/// Runs `cargo run --release --example name` (built already by `cargo
/// test`, so this only links or reuses it) and returns its stdout.
fn example(name: &str) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "run",
            "--release",
            "--quiet",
            "--example",
            name,
            "--manifest-path",
        ])
        .arg(root().join("Cargo.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "example {name}: {}\n{stdout}{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn calibrate_arrays_calibrates() {
    let s = example("calibrate_arrays");
    let line = s
        .lines()
        .find(|l| l.starts_with("verification RMS"))
        .unwrap_or_else(|| panic!("{s}"));
    let mm: Vec<f64> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert_eq!(mm.len(), 2, "{line}");
    // 4.19 mm before, 0.434 after, on this seed: the bench's six_axis figure.
    assert!(mm[1] < 0.2 * mm[0] && mm[1] < 0.6, "{line}");
}

#[test]
fn bench_run_prints_the_table() {
    let s = example("bench_run");
    for code in ["00000", "00001", "00011", "11111"] {
        assert!(s.contains(&format!("code {code} (")), "{code}:\n{s}");
    }
}
