//! The documents stay true to the code and to each other: every named
//! reference (`docs/guide/calibrate.md, "Model selection"`, `README,
//! "Scenario keys"`, `docs/DESIGN.md §3.2`) names a section that exists,
//! every relative Markdown link and every `docs/….md` path resolves, and
//! the output keys a run and a calibration write are the ones
//! `docs/reference/outputs.md` lists.

use crate::common::{bench, dataset, root};
use std::collections::BTreeSet;
use std::path::PathBuf;

/// The repository's text files that may hold references: sources, tests,
/// the Python package, documents, results, scenarios and tools.
fn text_files() -> Vec<PathBuf> {
    let root = root();
    let mut out = vec![root.join("README.md")];
    let mut stack: Vec<PathBuf> = [
        "src",
        "tests",
        "python",
        "docs",
        "results",
        "scenarios",
        "tools",
        "benches",
        "examples",
        "deploy",
    ]
    .iter()
    .map(|d| root.join(d))
    .collect();
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if p.is_dir() {
                if !name.starts_with('.') && name != "target" && name != "__pycache__" {
                    stack.push(p);
                }
            } else if [".rs", ".py", ".pyi", ".md", ".toml", ".sh"]
                .iter()
                .any(|x| name.ends_with(x))
            {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A document's anchors: its headings and the bold lead-ins of its
/// paragraphs (`**Measured points are named by one rule**`), without
/// Markdown's backticks and stars.
fn anchors(doc: &str) -> Vec<String> {
    let clean = |s: &str| s.replace(['`', '*'], "").trim().to_string();
    let mut out = Vec::new();
    for l in doc.lines() {
        if l.starts_with('#') {
            out.push(clean(l.trim_start_matches('#')));
        } else if let Some(rest) = l.strip_prefix("**")
            && let Some((bold, _)) = rest.split_once("**")
        {
            out.push(clean(bold));
        }
    }
    out
}

/// Comment markers and line breaks folded away, so a reference wrapped over
/// two comment lines reads as one.
fn unwrapped(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for l in text.lines() {
        let t = l.trim_start();
        let t = ["//!", "///", "//", "#"]
            .iter()
            .find_map(|m| t.strip_prefix(m))
            .unwrap_or(t);
        s.push_str(t.trim());
        s.push(' ');
    }
    s
}

#[test]
fn every_named_reference_and_link_resolves() {
    let root = root();
    let reference =
        regex_lite(r#"(README|docs/[A-Za-z0-9_./-]+\.md)(?:'s)?,?\s+\\?["“]([^"”\\]+)\\?["”]"#);
    let path_ref = regex_lite(r"docs/[A-Za-z0-9_/-]+\.md");
    let design = regex_lite(r"DESIGN\.md §(\d+(?:\.\d+)?)");
    let link = regex_lite(r"\]\(([^)#:\s]+)(#[^)]*)?\)");
    let design_text = std::fs::read_to_string(root.join("docs/DESIGN.md")).unwrap();
    let mut bad = Vec::new();
    let mut checked = 0;
    for f in text_files() {
        let Ok(raw) = std::fs::read_to_string(&f) else {
            continue;
        };
        let rel = f.strip_prefix(&root).unwrap().display().to_string();
        let text = unwrapped(&raw);
        for c in reference.captures_iter(&text) {
            let doc = if &c[1] == "README" {
                "README.md"
            } else {
                &c[1]
            };
            let title = c[2].replace(['`', '*'], "");
            let title = title.trim();
            let ok = std::fs::read_to_string(root.join(doc))
                .is_ok_and(|d| anchors(&d).iter().any(|a| a.contains(title)));
            checked += 1;
            if !ok {
                bad.push(format!("{rel}: {doc}, \"{title}\": no such section"));
            }
        }
        for m in path_ref.find_iter(&raw) {
            checked += 1;
            if !root.join(m.as_str()).is_file() {
                bad.push(format!("{rel}: {} does not exist", m.as_str()));
            }
        }
        for c in design.captures_iter(&text) {
            let n = &c[1];
            let ok = design_text.lines().any(|l| {
                l.strip_prefix("## ")
                    .or_else(|| l.strip_prefix("### "))
                    .is_some_and(|h| {
                        h.starts_with(&format!("{n} ")) || h.starts_with(&format!("{n}. "))
                    })
            });
            checked += 1;
            if !ok {
                bad.push(format!("{rel}: docs/DESIGN.md §{n}: no such section"));
            }
        }
        if rel.ends_with(".md") {
            let base = f.parent().unwrap();
            for c in link.captures_iter(&raw) {
                let target = &c[1];
                if target.starts_with("http") {
                    continue;
                }
                checked += 1;
                if !base.join(target).exists() {
                    bad.push(format!("{rel}: link {target} does not resolve"));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{} dangling:\n{}",
        bad.len(),
        bad.join("\n")
    );
    assert!(
        checked > 50,
        "only {checked} references found: the patterns broke"
    );
}

/// The backticked names of a Markdown section (from its heading to the next
/// heading of its level or above).
fn documented_keys(doc: &str, heading: &str) -> BTreeSet<String> {
    let start = doc.find(heading).unwrap_or_else(|| panic!("no {heading}"));
    let level = heading.chars().take_while(|&c| c == '#').count();
    let rest = &doc[start + heading.len()..];
    let end = rest
        .lines()
        .scan(0usize, |pos, l| {
            let here = *pos;
            *pos += l.len() + 1;
            Some((here, l))
        })
        .find(|(_, l)| {
            let n = l.chars().take_while(|&c| c == '#').count();
            n > 0 && n <= level
        })
        .map_or(rest.len(), |(p, _)| p);
    let section = &rest[..end];
    let mut keys = BTreeSet::new();
    for chunk in section.split('`').skip(1).step_by(2) {
        for k in chunk.split(|c: char| !(c.is_alphanumeric() || c == '_')) {
            if !k.is_empty() {
                keys.insert(k.to_string());
            }
        }
    }
    keys
}

/// Every key of `v` (and, through `nested`, of its named objects and the
/// first element of its named arrays) is in `keys`.
fn undocumented(v: &serde_json::Value, nested: &[&str], keys: &BTreeSet<String>) -> Vec<String> {
    let mut missing = Vec::new();
    let obj = v.as_object().unwrap();
    for (k, x) in obj {
        if !keys.contains(k) {
            missing.push(k.clone());
        }
        if nested.contains(&k.as_str()) {
            let inner = match x {
                serde_json::Value::Array(a) => a.first(),
                o @ serde_json::Value::Object(_) => Some(o),
                _ => None,
            };
            if let Some(serde_json::Value::Object(m)) = inner {
                for kk in m.keys().filter(|kk| !keys.contains(*kk)) {
                    missing.push(format!("{k}.{kk}"));
                }
            }
        }
    }
    missing
}

#[test]
fn the_output_keys_are_the_references() {
    let root = root();
    let doc = std::fs::read_to_string(root.join("docs/reference/outputs.md")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let (ok, _, err) = bench(&[
        "run",
        root.join("scenarios/scara.toml").to_str().unwrap(),
        "--robots",
        "2",
        "--quiet",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let keys = documented_keys(&doc, "## `bench run`");
    let missing = undocumented(&summary, &["rows", "compensation", "uncalibrated"], &keys);
    assert!(
        missing.is_empty(),
        "summary.json keys not in docs/reference/outputs.md: {missing:?}"
    );
    let Some(k) = dataset("kr150_synthetic") else {
        return;
    };
    let cal = tmp.path().join("cal");
    let (ok, _, err) = bench(&[
        "calibrate",
        "--robot",
        k.join("kr150_like.urdf").to_str().unwrap(),
        "--data",
        k.join("six_axis_200.csv").to_str().unwrap(),
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(cal.join("report.json")).unwrap()).unwrap();
    let keys = documented_keys(&doc, "## `bench calibrate`");
    let missing = undocumented(
        &report,
        &[
            "parameters",
            "identification",
            "selection",
            "timing",
            "diagnostics",
        ],
        &keys,
    );
    assert!(
        missing.is_empty(),
        "report.json keys not in docs/reference/outputs.md: {missing:?}"
    );
}

/// A pattern of this file (a literal: a panic is a bug of the test).
fn regex_lite(p: &str) -> regex::Regex {
    regex::Regex::new(p).unwrap()
}
