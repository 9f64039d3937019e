//! `bench run`: bad scenarios are refused before any work starts, runs are
//! bit-identical for any thread count, an interrupted run leaves no result
//! file, and a reduced Monte-Carlo of both bundled scenarios reproduces the
//! paper's accuracy ratios within the bands of docs/DESIGN.md §10.

use crate::common;
use crate::common::root;

use common::bench;
use std::path::Path;

/// The bundled scenario `name` with its robot path made absolute and the
/// `(from, to)` line edits applied, written into `dir`.
fn scenario(dir: &Path, name: &str, edits: &[(&str, &str)]) -> String {
    let text = std::fs::read_to_string(root().join("scenarios").join(format!("{name}.toml")))
        .unwrap()
        .replace(
            &format!("robot = \"robots/{name}.toml\""),
            &format!(
                "robot = \"{}\"",
                root()
                    .join("scenarios/robots")
                    .join(format!("{name}.toml"))
                    .display()
            ),
        );
    let mut text = text;
    for (from, to) in edits {
        assert!(text.contains(from), "edit '{from}' does not apply");
        text = text.replacen(from, to, 1);
    }
    let p = dir.join(format!("{name}_edited.toml"));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A bad scenario: what it is, its edits, the key the error must name.
type Case = (
    &'static str,
    Vec<(&'static str, &'static str)>,
    &'static str,
);

/// Each bad scenario is a one-line error naming the file and the key, before
/// any robot is simulated (no output directory is created).
#[test]
fn bad_scenarios_are_refused_before_work() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cases: Vec<Case> = vec![
        (
            "unknown key",
            vec![("[poses]\n", "[poses]\nidentifcation_poses = 3\n")],
            "identifcation_poses",
        ),
        (
            "code naming no group",
            vec![("\"00000\", \"00001\",", "\"00000\", \"00021\",")],
            "identify.codes[1]",
        ),
        (
            "approach neither off nor auto",
            vec![("[identify]\n", "[identify]\napproach = \"sometimes\"\n")],
            "identify.approach",
        ),
        (
            "code too long",
            vec![("\"00000\", \"00001\",", "\"00000\", \"10000001\",")],
            "identify.codes[1]",
        ),
        (
            "more verification poses than candidates",
            vec![("verification = 100", "verification = 1400")],
            "poses.verification",
        ),
        (
            "a station that sees nothing (inside the rotating column)",
            vec![("position = [4.5, 3.5, 1.6]", "position = [0.1, 0.0, 0.675]")],
            "measurement.stations[1]",
        ),
        (
            "negative noise",
            vec![("sigma_arcsec = 0.5", "sigma_arcsec = -0.5")],
            "measurement.sigma_arcsec",
        ),
        (
            "compensation code not in the table",
            vec![("compensation = \"01111\"", "compensation = \"01011\"")],
            "identify.compensation",
        ),
        (
            "zero robots",
            vec![("robots = 20", "robots = 0")],
            "monte_carlo.robots",
        ),
        (
            "negative static-settle speed",
            vec![("static_below = 1e9", "static_below = -1.0")],
            "simulation.static_below",
        ),
        (
            "unknown selection policy",
            vec![(
                "compensation = \"01111\"",
                "compensation = \"01111\"\nselect = \"magic\"",
            )],
            "identify.select",
        ),
        (
            "negative significance factor",
            vec![(
                "compensation = \"01111\"",
                "compensation = \"01111\"\nsignificance = -1.0",
            )],
            "identify.significance",
        ),
        (
            "a settle speed of zero (never reached)",
            vec![("settle_speed = 1e-9", "settle_speed = 0.0")],
            "simulation.settle_speed",
        ),
        (
            "no settle steps",
            vec![("max_steps = 20000", "max_steps = 0")],
            "simulation.max_steps",
        ),
        (
            "a billion poses",
            vec![("identification = 200", "identification = 1000000000")],
            "poses.identification",
        ),
        (
            "two billion candidates",
            vec![("candidates = 1500", "candidates = 2000000000")],
            "poses.candidates",
        ),
        (
            "one fold",
            vec![(
                "compensation = \"01111\"",
                "compensation = \"01111\"\nfolds = 1",
            )],
            "identify.folds",
        ),
        (
            "negative survey error",
            vec![("setup_error_mm = 0.01", "setup_error_mm = -5.0")],
            "measurement.setup_error_mm",
        ),
        (
            "NaN survey angle",
            vec![("setup_error_arcsec = 1.0", "setup_error_arcsec = nan")],
            "measurement.setup_error_arcsec",
        ),
        (
            "negative link radius",
            vec![("link_radius = 0.15", "link_radius = -1.0")],
            "measurement.link_radius",
        ),
        (
            "a true ratio of zero",
            vec![(
                "static_ratio = 1.5",
                "static_ratio = 1.5\nwrong_ratio = { joint = \"a2\", relative = -1.0 }",
            )],
            "truth.wrong_ratio.relative",
        ),
        (
            "a NaN wrong ratio",
            vec![(
                "static_ratio = 1.5",
                "static_ratio = 1.5\nwrong_ratio = { joint = \"a2\", relative = nan }",
            )],
            "truth.wrong_ratio.relative",
        ),
        (
            "static friction below kinetic",
            vec![("static_ratio = 1.5", "static_ratio = 0.5")],
            "truth.static_ratio",
        ),
        (
            "NaN station position",
            vec![("position = [4.5, -3.5, 1.6]", "position = [nan, -3.5, 1.6]")],
            "measurement.stations[0].position",
        ),
        (
            "infinite station yaw",
            vec![("yaw_deg = 140.0", "yaw_deg = inf")],
            "measurement.stations[0].yaw_deg",
        ),
        (
            "NaN base",
            vec![(
                "base = { xyz = [0.0, 0.0, 0.0]",
                "base = { xyz = [0.0, nan, 0.0]",
            )],
            "measurement.base.xyz",
        ),
        (
            "coincident stations",
            vec![("position = [4.5, 3.5, 1.6]", "position = [4.5, -3.5, 1.6]")],
            "measurement.stations[1].position",
        ),
        (
            "a floor above the robot",
            vec![("floor_z = 0.0", "floor_z = 10.0")],
            "poses.floor_z",
        ),
        (
            "one identification pose",
            vec![("identification = 200", "identification = 1")],
            "poses.identification",
        ),
        (
            "negative payload",
            vec![("seed = 1991", "seed = 1991\npayload_kg = -1.0")],
            "payload_kg",
        ),
    ];
    for (what, edits, key) in cases {
        let sc = scenario(d, "six_axis", &edits);
        let out = d.join("out");
        let t = std::time::Instant::now();
        let (ok, _, err) = bench(&["run", &sc, "--quiet", "--out", out.to_str().unwrap()]);
        assert!(!ok, "{what}: accepted");
        let line = err.lines().find(|l| l.starts_with("error:")).unwrap_or("");
        assert!(
            line.contains("six_axis_edited.toml") && line.contains(key),
            "{what}: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(!out.exists(), "{what}: output written");
        eprintln!("{what}: {line} ({:.1} s)", t.elapsed().as_secs_f64());
    }
}

/// A small run: 3 robots, 40 identification and 20 verification poses.
fn small(d: &Path) -> String {
    scenario(
        d,
        "six_axis",
        &[
            ("identification = 200", "identification = 40"),
            ("verification = 100", "verification = 20"),
            ("candidates = 1500", "candidates = 400"),
            ("robots = 20", "robots = 3"),
        ],
    )
}

/// The same seed gives bit-identical rows with 1 and 2 threads.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = small(tmp.path());
    let mut rows = Vec::new();
    for threads in ["1", "2"] {
        let out = tmp.path().join(format!("t{threads}"));
        let (ok, stdout, err) = bench(&[
            "run",
            &sc,
            "--quiet",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{err}");
        let s = summary(&out);
        assert_eq!(s["threads"].as_u64().unwrap().to_string(), threads);
        // Counts in words: "1 thread", "3 robots".
        let md = std::fs::read_to_string(out.join("table.md")).unwrap();
        let want = if threads == "1" {
            "on 1 thread"
        } else {
            "on 2 threads"
        };
        assert!(stdout.contains(want) && md.contains(want), "{stdout}");
        assert!(!stdout.contains("1 threads") && !md.contains("1 threads"));
        assert!(stdout.contains("3 robots ×") && md.contains("3 Monte-Carlo robots"));
        // Robots spread over plans: 3 robots, at most one plan each.
        assert_eq!(s["plans"], 3);
        rows.push((
            s["rows"].clone(),
            s["compensation"].clone(),
            std::fs::read_to_string(out.join("robots.csv")).unwrap(),
        ));
    }
    assert_eq!(rows[0], rows[1]);
}

/// Every output file is there and `summary.json` has its documented keys; an
/// interrupted run leaves no result file behind.
#[test]
fn outputs_and_interruption() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = small(tmp.path());
    let out = tmp.path().join("out");
    let (ok, stdout, err) = bench(&["run", &sc, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(stdout.contains("| `01111` |"), "{stdout}");
    for f in [
        "table.md",
        "table.csv",
        "summary.json",
        "histogram.txt",
        "histogram.svg",
        "robots.csv",
        "metadata.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    let s = summary(&out);
    for k in [
        "scenario",
        "seed",
        "robots",
        "identification_poses",
        "verification_poses",
        "rows",
        "compensation",
        "wall_s",
        "threads",
    ] {
        assert!(!s[k].is_null(), "summary.json: no '{k}'");
    }
    let rows = s["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8);
    for k in [
        "code",
        "groups",
        "mean_mm",
        "std_mm",
        "max_mm",
        "p95_mm",
        "frac_below_0_5mm",
        "frac_below_1mm",
        "ratio_to_uncalibrated",
        "robot_mean_mm_min",
        "robot_mean_mm_max",
    ] {
        assert!(!rows[1][k].is_null(), "row: no '{k}'");
    }
    assert_eq!(rows[0]["code"], "00000");
    assert!((rows[0]["ratio_to_uncalibrated"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    for k in ["code", "before_mean_mm", "after_mean_mm", "after_max_mm"] {
        assert!(!s["compensation"][k].is_null(), "compensation: no '{k}'");
    }
    let csv = std::fs::read_to_string(out.join("table.csv")).unwrap();
    assert_eq!(csv.lines().count(), 9);
    let hist = std::fs::read_to_string(out.join("histogram.txt")).unwrap();
    let counted: usize = hist
        .lines()
        .filter(|l| l.contains(" mm "))
        .filter_map(|l| l.split_whitespace().nth(3)?.parse::<usize>().ok())
        .sum();
    // The histogram is of the final model (the compensation code, 01111).
    assert_eq!(rows[6]["code"], "01111");
    assert_eq!(
        counted as u64,
        rows[6]["points"].as_u64().unwrap(),
        "{hist}"
    );

    // Interrupted after some robots have finished (a line on stderr per
    // robot without a terminal): the previous set in `out` is untouched,
    // nothing half-written, no temporary left beside it.
    let before: Vec<(String, Vec<u8>)> = listing(&out);
    common::kill_after_robots(
        &[
            "run",
            &sc,
            "--robots",
            "200",
            "--out",
            out.to_str().unwrap(),
        ],
        3,
    );
    assert_eq!(listing(&out), before, "the previous set changed");
    let beside: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    // A killed run leaves its lock file (released by the kernel; the next
    // run into `out` takes it and removes it), nothing else.
    assert_eq!(beside, [".out.lock"], "temporaries left: {beside:?}");
    let (ok, _, err) = bench(&["run", &sc, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(!tmp.path().join(".out.lock").exists());
}

/// `bench check` of the run in `out` against the committed `results/<name>`:
/// robot by robot (its `robots.csv` pairs every robot by its truth and plan
/// hashes), and with `--exact` every cell equal within 1e-9 relative, so any
/// change to the numbers is seen here, not only one that leaves the paper's
/// bands; another Monte-Carlo sample (seed 77, the same plans) pairs no
/// robot, falls back to the Holm-adjusted Welch tests (`bench::check`) and
/// passes them, as it does against the bare `summary.json`.
fn check_against_committed(tmp: &Path, name: &str, out: &Path) {
    let dir = root().join(format!("results/{name}"));
    let check = |run: &Path, base: &Path, extra: &[&str]| {
        let mut args = vec![
            "check",
            run.to_str().unwrap(),
            "--baseline",
            base.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        bench(&args)
    };
    let (ok, json, err) = check(out, &dir, &["--json"]);
    assert!(ok, "results/{name} moved, robot by robot:\n{json}{err}");
    let o: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(o["comparison"], "paired", "{json}");
    assert_eq!(o["pairing"]["paired"], 20, "{json}");
    let (ok, table, err) = check(out, &dir.join("summary.json"), &["--exact"]);
    assert!(ok, "results/{name} moved beyond 1e-9:\n{table}{err}");
    let sc77 = scenario(tmp, name, &[("seed = 1991\n", "seed = 77\n")]);
    let out77 = tmp.join("out77");
    let (ok, _, err) = bench(&["run", &sc77, "--quiet", "--out", out77.to_str().unwrap()]);
    assert!(ok, "{err}");
    let (ok, table, err) = check(&out77, &dir.join("summary.json"), &[]);
    eprintln!("seed 77 against results/{name}:\n{table}");
    assert!(
        ok,
        "seed 77 moved beyond the Monte-Carlo noise:\n{table}{err}"
    );
    let (ok, table, err) = check(&out77, &dir, &[]);
    assert!(ok, "{table}{err}");
    assert!(
        table.contains("0 of 20 baseline robots paired (20 robots drew another truth")
            && table.contains("compared as two samples"),
        "{table}"
    );
    let (ok, _, err) = check(&out77, &dir, &["--exact"]);
    assert!(
        !ok && err.contains("--exact compares the same sample, but")
            && err.contains("seed: 77 ≠ 1991"),
        "{err}"
    );
}

/// The copy of run directory `from` in `to` with `edit` applied to every
/// robot's row of `robots.csv` (the columns by name) and to `summary.json`.
fn edited_run(
    from: &Path,
    to: &Path,
    edit: impl Fn(usize, &mut std::collections::BTreeMap<String, String>),
    summary_edit: impl Fn(&mut serde_json::Value),
) {
    std::fs::create_dir_all(to).unwrap();
    for f in std::fs::read_dir(from).unwrap() {
        let f = f.unwrap().path();
        std::fs::copy(&f, to.join(f.file_name().unwrap())).unwrap();
    }
    let text = std::fs::read_to_string(from.join("robots.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut out = head.join(",") + "\n";
    for (i, l) in lines.enumerate() {
        let mut row: std::collections::BTreeMap<String, String> = head
            .iter()
            .cloned()
            .zip(l.split(',').map(String::from))
            .collect();
        edit(i, &mut row);
        out += &(head
            .iter()
            .map(|h| row[h].clone())
            .collect::<Vec<_>>()
            .join(",")
            + "\n");
    }
    std::fs::write(to.join("robots.csv"), out).unwrap();
    let mut s = summary(from);
    summary_edit(&mut s);
    std::fs::write(
        to.join("summary.json"),
        serde_json::to_string_pretty(&s).unwrap(),
    )
    .unwrap();
}

/// A CI-sized paired check (8 robots, one per plan): the same robots made
/// 10 % worse after compensation, each by its own amount (9–11 % of its
/// mean), fail the check; (With 4 robots the test could not: Holm over the
/// 41 cells at α = 1 % on 3 degrees of freedom needs t > 20.8.)
/// 0.5 % worse is inside the practical tolerance; unchanged passes; robots
/// whose truth changed are named, and with none left to pair the check
/// falls back to the two-sample test. The regression is injected into a
/// copy of the outputs here, never into the program.
#[test]
fn a_paired_check_finds_a_ten_percent_regression_of_the_same_robots() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = scenario(
        tmp.path(),
        "six_axis",
        &[
            ("identification = 200", "identification = 40"),
            ("verification = 100", "verification = 20"),
            ("candidates = 1500", "candidates = 400"),
            ("robots = 20", "robots = 8"),
        ],
    );
    let base = tmp.path().join("base");
    let (ok, _, err) = bench(&["run", &sc, "--quiet", "--out", base.to_str().unwrap()]);
    assert!(ok, "{err}");
    let check = |run: &Path| {
        let (ok, json, err) = bench(&[
            "check",
            run.to_str().unwrap(),
            "--baseline",
            base.to_str().unwrap(),
            "--json",
        ]);
        assert!(err.is_empty() || ok || !json.is_empty(), "{err}");
        (
            ok,
            serde_json::from_str::<serde_json::Value>(&json).unwrap(),
        )
    };
    let (ok, o) = check(&base);
    assert!(
        ok && o["comparison"] == "paired" && o["pairing"]["paired"] == 8,
        "{o}"
    );
    let worse = |to: &str, by: f64| {
        let to = tmp.path().join(to);
        let factor = move |i: usize| 1.0 + by * (0.9 + 0.2 * (i as f64) / 7.0);
        edited_run(
            &base,
            &to,
            |i, row| {
                let v: f64 = row["compensated_mean_mm"].parse().unwrap();
                row.insert(
                    "compensated_mean_mm".into(),
                    format!("{:.6}", v * factor(i)),
                );
            },
            |s| {
                let c = &mut s["compensation"]["after_mean_mm"];
                *c = serde_json::json!(c.as_f64().unwrap() * (1.0 + by));
            },
        );
        to
    };
    let (ok, o) = check(&worse("ten", 0.10));
    assert!(!ok, "{o}");
    let moved: Vec<String> = o["cells"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["regression"] == true)
        .map(|c| {
            format!(
                "{}/{}",
                c["row"].as_str().unwrap(),
                c["cell"].as_str().unwrap()
            )
        })
        .collect();
    assert_eq!(moved, ["compensation/after_mean_mm"], "{o}");
    let comp = o["cells"].as_array().unwrap().last().unwrap();
    assert_eq!(comp["paired_robots"], 8);
    let (ok, o) = check(&worse("half", 0.005));
    assert!(ok, "0.5 % is inside the 1 % tolerance: {o}");
    // One robot drew another truth: three pair, and the check says why.
    let other = tmp.path().join("other");
    edited_run(
        &base,
        &other,
        |i, row| {
            if i == 2 {
                row.insert("truth_hash".into(), "0000000000000000".into());
            }
        },
        |_| {},
    );
    let (ok, o) = check(&other);
    assert!(ok && o["pairing"]["paired"] == 7, "{o}");
    assert!(
        o["pairing"]["why"][0]
            .as_str()
            .unwrap()
            .contains("1 robots drew another truth"),
        "{o}"
    );
    let none = tmp.path().join("none");
    edited_run(
        &base,
        &none,
        |_, row| {
            row.insert("plan_hash".into(), "ffffffffffffffff".into());
        },
        |_| {},
    );
    let (ok, o) = check(&none);
    assert!(ok && o["comparison"] == "two_sample", "{o}");
    // --update on a directory takes the run's files, robots included.
    let copy = tmp.path().join("copy");
    edited_run(&base, &copy, |_, _| {}, |_| {});
    let ten = tmp.path().join("ten");
    let (ok, _, err) = bench(&[
        "check",
        ten.to_str().unwrap(),
        "--baseline",
        copy.to_str().unwrap(),
        "--update",
    ]);
    assert!(ok, "{err}");
    for f in ["robots.csv", "summary.json", "table.md"] {
        assert_eq!(
            std::fs::read(copy.join(f)).unwrap(),
            std::fs::read(ten.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(
        o["notes"]
            .to_string()
            .contains("0 of 8 baseline robots paired (8 robots visited other poses"),
        "{o}"
    );
}

/// Every file of `dir` (sorted) with its bytes.
fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn row<'a>(s: &'a serde_json::Value, code: &str) -> &'a serde_json::Value {
    s["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["code"] == code)
        .unwrap_or_else(|| panic!("no row {code}"))
}

fn within(what: &str, v: f64, target: f64, band: f64) {
    eprintln!("{what}: {v:.3} (target {target} ± {band})");
    assert!(
        (v - target).abs() <= band,
        "{what}: {v:.4} not in {target} ± {band}"
    );
}

/// The default Monte-Carlo run of the 6-axis scenario (20 robots, ~20 s on
/// two cores; the committed `results/six_axis` is its output): the paper's
/// ratios within docs/DESIGN.md §10's bands. Fewer robots are not enough: the first
/// four alone put the joint-elasticity ratio at the band's edge (0.096).
#[test]
fn six_axis_table_reproduces_the_paper() {
    let tmp = tempfile::tempdir().unwrap();
    // The bundled file itself: its content hash is the committed run's, so
    // `--exact` compares the same sample.
    let sc = root().join("scenarios/six_axis.toml").display().to_string();
    let out = tmp.path().join("out");
    let (ok, _, err) = bench(&["run", &sc, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let s = summary(&out);
    within(
        "kinematic ratio",
        row(&s, "00001")["ratio_to_uncalibrated"].as_f64().unwrap(),
        0.20,
        0.05,
    );
    within(
        "+ joint elasticity ratio",
        row(&s, "00101")["ratio_to_uncalibrated"].as_f64().unwrap(),
        0.12,
        0.03,
    );
    let last = row(&s, "11111");
    within(
        "final mean (mm)",
        last["mean_mm"].as_f64().unwrap(),
        0.40,
        0.08,
    );
    assert!(last["frac_below_1mm"].as_f64().unwrap() >= 0.95);
    // Eccentricity: no significant gain on top of the full elastic model.
    let without = row(&s, "01111")["mean_mm"].as_f64().unwrap();
    let with = last["mean_mm"].as_f64().unwrap();
    assert!(
        (without - with).abs() < 0.05 * without,
        "{without} vs {with}"
    );
    let c = &s["compensation"];
    within(
        "compensation / prediction",
        c["after_mean_mm"].as_f64().unwrap() / c["predicted_mean_mm"].as_f64().unwrap(),
        1.0,
        0.2,
    );
    check_against_committed(tmp.path(), "six_axis", &out);
}

/// The default Monte-Carlo run of the SCARA scenario (20 robots, ~3 s).
#[test]
fn scara_table_reproduces_the_paper() {
    let tmp = tempfile::tempdir().unwrap();
    // The bundled file itself: its content hash is the committed run's, so
    // `--exact` compares the same sample.
    let sc = root().join("scenarios/scara.toml").display().to_string();
    let out = tmp.path().join("out");
    let (ok, _, err) = bench(&["run", &sc, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(ok, "{err}");
    let s = summary(&out);
    within(
        "kinematic ratio",
        row(&s, "00001")["ratio_to_uncalibrated"].as_f64().unwrap(),
        0.30,
        0.07,
    );
    within(
        "+ transmission ratio",
        row(&s, "00011")["ratio_to_uncalibrated"].as_f64().unwrap(),
        0.10,
        0.03,
    );
    within(
        "final mean (mm)",
        row(&s, "00011")["mean_mm"].as_f64().unwrap(),
        0.27,
        0.06,
    );
    // Elasticity brings no gain.
    let base = row(&s, "00011")["mean_mm"].as_f64().unwrap();
    let elastic = row(&s, "00111")["mean_mm"].as_f64().unwrap();
    assert!((base - elastic).abs() < 0.05 * base, "{base} vs {elastic}");
    let c = &s["compensation"];
    within(
        "compensation / prediction",
        c["after_mean_mm"].as_f64().unwrap() / c["predicted_mean_mm"].as_f64().unwrap(),
        1.0,
        0.2,
    );
    check_against_committed(tmp.path(), "scara", &out);
}

/// A wrong robot path names the scenario, the key and the resolved path,
/// once; the simulation and thread-count bounds hold before any work.
#[test]
fn paths_counts_and_threads_are_checked_first() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = std::fs::read_to_string(root().join("scenarios/six_axis.toml")).unwrap();
    let bad = d.join("bad_robot.toml");
    std::fs::write(&bad, text.replace("robots/six_axis.toml", "robots/x.toml")).unwrap();
    let out = d.join("out");
    let (ok, _, err) = bench(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let line = err.lines().find(|l| l.starts_with("error:")).unwrap_or("");
    assert!(!ok, "{err}");
    assert!(
        line.contains("bad_robot.toml: key 'robot'")
            && line.contains(&d.join("robots/x.toml").display().to_string()),
        "{err}"
    );
    assert_eq!(line.matches("No such file").count(), 1, "{line}");
    let sc = root().join("scenarios/six_axis.toml");
    let csv = d.join("x.csv");
    for (args, want) in [
        (vec!["--poses", "18446744073709551615"], "--poses"),
        (
            vec!["--poses", "3", "--verify-poses", "18446744073709551615"],
            "--verify-poses",
        ),
        (vec!["--poses", "0"], "--poses"),
    ] {
        let mut a = vec![
            "simulate",
            sc.to_str().unwrap(),
            "--out",
            csv.to_str().unwrap(),
        ];
        a.extend(args);
        let (ok, _, err) = bench(&a);
        assert!(
            !ok && err.contains(want) && !err.contains("panicked"),
            "{err}"
        );
        assert!(!csv.exists());
    }
    // More threads than cores: capped, with a warning, same results.
    let small = small(d);
    let (ok, _, err) = bench(&[
        "run",
        &small,
        "--quiet",
        "--robots",
        "1",
        "--threads",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("capped at the"), "{err}");
    // An output path taken by a file: an error before any work.
    let file = d.join("taken");
    std::fs::write(&file, "x").unwrap();
    let (ok, _, err) = bench(&["run", &small, "--quiet", "--out", file.to_str().unwrap()]);
    assert!(!ok && err.contains("not a directory"), "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

/// Approach-direction terms in the bench (`scenarios/scara_approach.toml`,
/// `scara_no_lost_motion.toml`, 4 robots): on the SCARA whose truth has
/// lost motion (3′ backlash, friction stopping the joints in their dead
/// bands) every robot's 00011 fit chooses terms and its error falls by
/// almost half against the bundled scenario's 00011; on the same robot
/// without lost motion the terms change nothing.
#[test]
fn approach_terms_pay_where_the_truth_has_lost_motion() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let out = tmp.path().join(name);
        let scenario = root().join(format!("scenarios/{name}.toml"));
        let (ok, _, stderr) = bench(&[
            "run",
            scenario.to_str().unwrap(),
            "--robots",
            "4",
            "--quiet",
            "--no-plan-cache",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(ok, "{stderr}");
        summary(&out)
    };
    let row = |s: &serde_json::Value, code: &str| -> (f64, u64) {
        let r = s["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["code"] == code)
            .unwrap()
            .clone();
        (
            r["mean_mm"].as_f64().unwrap(),
            r["rank_min"].as_u64().unwrap(),
        )
    };
    let plain = row(&run("scara"), "00011");
    let lost = run("scara_approach");
    let (auto, rank) = row(&lost, "00011");
    assert!(
        auto < 0.75 * plain.0,
        "00011 {auto} mm with terms, {} without",
        plain.0
    );
    assert!(rank > plain.1, "every robot chooses a term: rank {rank}");
    let (all, _) = row(&lost, "1000011");
    assert!(
        (all - auto).abs() < 0.02 * auto,
        "auto {auto}, all joints {all}"
    );
    let none = run("scara_no_lost_motion");
    let (a0, r0) = row(&none, "00011");
    let (all0, _) = row(&none, "1000011");
    assert!(
        (all0 - a0).abs() < 0.02 * a0,
        "no lost motion: {a0} vs {all0} mm"
    );
    assert_eq!(r0, plain.1, "some robot takes no term");
    assert!(
        a0 < 0.2 * plain.0,
        "the SCARA's 00011 error is its lost motion"
    );
}

/// Two runs into one `--out` at the same time: the second stops at once,
/// naming the output and the other writer, and writes nothing; the first is
/// not disturbed.
#[test]
fn a_second_run_into_the_same_output_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let sc = small(tmp.path());
    let out = tmp.path().join("shared");
    let mut first = common::command()
        .args([
            "run",
            &sc,
            "--robots",
            "200",
            "--out",
            out.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = first.stderr.take().unwrap();
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(stderr));
    // Once a robot is done the first run holds its lock.
    assert!(lines.any(|l| l.unwrap().contains("done")));
    let (ok, _, err) = bench(&["run", &sc, "--quiet", "--out", out.to_str().unwrap()]);
    assert!(!ok, "the second run was not refused");
    assert!(
        err.contains("another bench is writing") && err.contains("shared"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    first.kill().unwrap();
    let _ = first.wait();
    assert!(!out.exists(), "the refused run wrote {out:?}");
}

/// Stops after `after` finished robots, counting what it hears.
struct StopAfter {
    after: usize,
    heard: std::sync::atomic::AtomicUsize,
}

impl calbench::api::Watch for StopAfter {
    fn step(&self, s: calbench::api::Step<'_>) {
        assert_eq!((s.job, s.stage), ("scara", "robots"));
        self.heard.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    }
    fn cancelled(&self) -> bool {
        self.heard.load(std::sync::atomic::Ordering::SeqCst) >= self.after
    }
}

#[test]
fn a_watched_run_hears_every_robot_and_a_cancelled_one_writes_nothing() {
    use calbench::api::{RunSettings, run_watched};
    let tmp = tempfile::tempdir().unwrap();
    let scen = vec![root().join("scenarios/scara.toml")];
    let settings = |out: &str, resume| RunSettings {
        robots: Some(12),
        threads: Some(1),
        out: Some(tmp.path().join(out)),
        quiet: true,
        resume,
        ..RunSettings::default()
    };
    // Heard: every robot once.
    let all = StopAfter {
        after: usize::MAX,
        heard: 0.into(),
    };
    run_watched(&scen, &settings("whole", false), &|_| (), &all).unwrap();
    assert_eq!(all.heard.into_inner(), 12);
    // Cancelled after two robots: Cancelled, no output, no progress.
    let stop = StopAfter {
        after: 2,
        heard: 0.into(),
    };
    let e = run_watched(&scen, &settings("cut", false), &|_| (), &stop)
        .err()
        .expect("a cancelled run is an error");
    assert!(
        matches!(e, calbench::Error::Cancelled(_)),
        "{e}: not Cancelled"
    );
    assert_eq!(stop.heard.into_inner(), 2, "one thread stops at once");
    let left: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(left, ["whole"], "a cancelled run leaves nothing");
    // With resume its two robots stay, and the resumed run is the whole one.
    let stop = StopAfter {
        after: 2,
        heard: 0.into(),
    };
    assert!(run_watched(&scen, &settings("cut", true), &|_| (), &stop).is_err());
    let kept = std::fs::read_dir(tmp.path().join("cut.partial"))
        .unwrap()
        .filter(|e| {
            let n = e.as_ref().unwrap().file_name();
            n.to_string_lossy().starts_with("robot-")
        })
        .count();
    assert_eq!(kept, 2);
    calbench::api::run(&scen, &settings("cut", true), &|_| ()).unwrap();
    common::assert_same_outputs(&tmp.path().join("whole"), &tmp.path().join("cut"));
}
