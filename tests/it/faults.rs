//! Faults injected part-way through writing outputs: a full disk (a small
//! tmpfs; needs root, skipped saying so otherwise) leaves the previous output
//! set intact and no temporary file; a directory where an output file was
//! is replaced with the rest of the set.

use crate::common;
use crate::common::root;

use std::path::{Path, PathBuf};

/// A tmpfs of `kb` KiB mounted at `dir`, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, kb: usize) -> Option<Tmpfs> {
        Tmpfs::mount_with(dir, &format!("size={kb}k"))
    }

    fn mount_with(dir: &Path, options: &str) -> Option<Tmpfs> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", options, "tmpfs"])
            .arg(dir)
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// `bench simulate` of the bundled six-axis scenario: `poses` poses into `csv`.
fn simulate(poses: &str, csv: &Path) -> (bool, String, String) {
    let sc = root().join("scenarios/six_axis.toml");
    common::bench(&[
        "simulate",
        sc.to_str().unwrap(),
        "--poses",
        poses,
        "--out",
        csv.to_str().unwrap(),
    ])
}

/// `bench calibrate` of the bundled six-axis robot on `csv` with `code`.
fn calibrate(csv: &Path, code: &str, out: &Path) -> (bool, String, String) {
    let robot = root().join("scenarios/robots/six_axis.toml");
    common::bench(&[
        "calibrate",
        "--robot",
        robot.to_str().unwrap(),
        "--data",
        csv.to_str().unwrap(),
        "--groups",
        code,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_full_disk_leaves_the_previous_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("small");
    let Some(_fs) = Tmpfs::mount(&mnt, 160) else {
        eprintln!("SKIPPED: cannot mount a tmpfs here (needs root and mount rights)");
        return;
    };
    let csv = mnt.join("sim.csv");
    // A small data set fits; a large one does not.
    let (ok, _, err) = simulate("20", &csv);
    assert!(ok, "{err}");
    let previous = std::fs::read(&csv).unwrap();
    let (ok, _, err) = simulate("1500", &csv);
    assert!(!ok, "a 1500-pose CSV (≈ 200 KiB) fitted into 160 KiB");
    assert!(
        err.contains("sim.csv") && !err.contains("panicked"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        previous,
        "the previous CSV changed"
    );
    assert_eq!(names(&mnt), ["sim.csv"], "a temporary was left");
    // A calibration's output set (≈ 90 KiB): the first fits, a second one
    // into the same directory does not (the old set still occupies the disk
    // while the new one is written beside it).
    let out = mnt.join("cal");
    let cal = |out: &Path| calibrate(&csv, "00001", out);
    let (ok, _, err) = cal(&out);
    assert!(ok, "{err}");
    let before: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();
    let (ok, _, err) = cal(&out);
    assert!(!ok, "two calibration sets fitted into 160 KiB");
    assert!(
        err.contains("No space") && !err.contains("panicked"),
        "{err}"
    );
    let after: Vec<(String, Vec<u8>)> = names(&out)
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(out.join(&n)).unwrap()))
        .collect();
    assert_eq!(after, before, "the previous set changed");
    assert_eq!(names(&mnt), ["cal", "sim.csv"], "a temporary was left");
}

/// An output file's name taken by a directory in the previous set: the new
/// set replaces the old one whole.
#[test]
fn a_directory_in_the_way_is_replaced_with_the_set() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("sim.csv");
    let (ok, _, err) = simulate("30", &csv);
    assert!(ok, "{err}");
    let out = tmp.path().join("cal");
    std::fs::create_dir_all(out.join("report.md")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (ok, _, err) = calibrate(&csv, "00001", &out);
    assert!(ok, "{err}");
    assert!(out.join("report.md").is_file());
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(names(tmp.path()), ["cal", "sim.csv"]);
}

/// Two calibrations into one directory at the same time: both finish, and
/// the directory holds one of the two sets whole (the report's code in
/// report.json and report.md agree), no temporary left.
#[test]
fn two_runs_into_one_directory_do_not_mix() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("sim.csv");
    let (ok, _, err) = simulate("40", &csv);
    assert!(ok, "{err}");
    let out = tmp.path().join("cal");
    for _ in 0..3 {
        let (a, b) = std::thread::scope(|s| {
            let a = s.spawn(|| calibrate(&csv, "00001", &out));
            let b = s.spawn(|| calibrate(&csv, "00101", &out));
            (a.join().unwrap(), b.join().unwrap())
        });
        for (ok, _, err) in [&a, &b] {
            assert!(ok, "{err}");
        }
        let r = common::report(&out);
        let code = r["code"].as_str().unwrap().to_string();
        let md = std::fs::read_to_string(out.join("report.md")).unwrap();
        assert!(
            md.contains(&format!("code `{code}`")),
            "mixed set: json {code}"
        );
        assert_eq!(
            names(tmp.path()),
            ["cal", "sim.csv"],
            "a temporary was left"
        );
    }
}

/// An output in a directory that cannot be written (a read-only mount, so
/// the test holds for root too) is refused before any work, naming the
/// output path and the directory.
#[test]
fn an_unwritable_output_directory_names_the_output() {
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("ro");
    let Some(_fs) = Tmpfs::mount_with(&mnt, "size=64k,ro") else {
        eprintln!("SKIPPED: cannot mount a tmpfs here (needs root and mount rights)");
        return;
    };
    let csv = tmp.path().join("d.csv");
    let (ok, _, stderr) = simulate("30", &csv);
    assert!(ok, "{stderr}");
    let out = mnt.join("out");
    let (ok, _, stderr) = calibrate(&csv, "00001", &out);
    assert!(!ok, "{stderr}");
    let want = format!(
        "{}: cannot write the output here ({}:",
        out.display(),
        mnt.display()
    );
    assert!(stderr.contains(&want), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
