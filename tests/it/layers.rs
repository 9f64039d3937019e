//! The layers of `src/` (docs/DESIGN.md §8): `tools/layers.py` finds no
//! import from a module to one above it. Skips, saying why, without
//! `python3`; under `CI=true` that fails instead.

use crate::common::root;
use std::process::Command;

#[test]
fn modules_import_only_downwards() {
    let out = match Command::new("python3")
        .arg(root().join("tools/layers.py"))
        .arg(root().join("src"))
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "python3: {e} (CI=true)"
            );
            eprintln!("layers test skipped: python3: {e}");
            return;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "imports against the layers:\n{text}");
    assert!(text.contains("0 imports against the layers"), "{text}");
}
