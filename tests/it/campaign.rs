//! Several scenarios in one process and campaigns: each scenario's outputs
//! are exactly what its own `bench run` writes; a campaign expands to named
//! cells whose `scenario.toml` reproduces each alone, and puts them side by
//! side in campaign.md / .csv / .svg; bad campaigns are one-line errors
//! before any work.

use crate::common;
use crate::common::root;
use common::{assert_same_outputs as same, bench, run_ok as run, s};
use std::path::{Path, PathBuf};

/// The SCARA scenario with another seed (same name), robot path absolute.
fn other_scara(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/scara.toml"))
        .unwrap()
        .replace(
            "robot = \"robots/scara.toml\"",
            &format!(
                "robot = \"{}\"",
                root().join("scenarios/robots/scara.toml").display()
            ),
        )
        .replacen("seed = 1991", "seed = 5", 1);
    assert!(text.contains("seed = 5"));
    let p = dir.join("scara_b.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn several_scenarios_write_what_each_writes_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let a = root().join("scenarios/six_axis.toml");
    let b = root().join("scenarios/scara.toml");
    let both = tmp.path().join("both");
    run(&[
        "run",
        s(&a),
        s(&b),
        "--robots",
        "3",
        "--quiet",
        "--out",
        s(&both),
    ]);
    for (sc, name) in [(&a, "six_axis"), (&b, "scara")] {
        let alone = tmp.path().join(format!("alone_{name}"));
        run(&["run", s(sc), "--robots", "3", "--quiet", "--out", s(&alone)]);
        same(&both.join(name), &alone);
    }
    // Two scenarios of one name would write into one directory.
    let c = other_scara(tmp.path());
    let (ok, _, err) = bench(&["run", s(&b), s(&c), "--out", s(&tmp.path().join("x"))]);
    assert!(
        !ok && err.contains("two scenarios would write into"),
        "{err}"
    );
}

#[test]
fn a_campaign_expands_into_cells_that_reproduce_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let c = tmp.path().join("noise.toml");
    std::fs::write(
        &c,
        format!(
            "base = \"{}\"\n[grid]\n\"measurement.sigma_arcsec\" = [0.5, 4.0]\n\"poses.identification\" = [40]\n",
            root().join("scenarios/scara.toml").display()
        ),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let stdout = run(&["run", s(&c), "--robots", "3", "--quiet", "--out", s(&out)]);
    assert!(stdout.contains("campaign noise: 2 cells"), "{stdout}");
    let csv = std::fs::read_to_string(out.join("campaign.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(
        lines[0].starts_with(
            "cell,measurement.sigma_arcsec,poses.identification,code,mean_mm,mean_se_mm"
        )
    );
    assert!(lines[1].starts_with("c0_sigma_arcsec-0.5,0.5,40,"), "{csv}");
    assert!(lines[2].starts_with("c1_sigma_arcsec-4.0,4.0,40,"), "{csv}");
    let md = std::fs::read_to_string(out.join("campaign.md")).unwrap();
    assert!(md.contains("| c1_sigma_arcsec-4.0 | 4.0 | 40 |"), "{md}");
    let svg = std::fs::read_to_string(out.join("campaign.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("measurement.sigma_arcsec"));
    // Each cell is a bench run of its own scenario.toml.
    let cell = out.join("c1_sigma_arcsec-4.0");
    let text = std::fs::read_to_string(cell.join("scenario.toml")).unwrap();
    assert!(
        text.contains("sigma_arcsec = 4.0") && text.contains("identification = 40"),
        "{text}"
    );
    // It says what ran: the --robots 3 of the command line is in the cell's
    // scenario (and its header) and in the campaign's reproduction command,
    // so the cell reproduces alone without the flag.
    assert!(
        text.contains("\nrobots = 3\n")
            && text.lines().next().unwrap().contains("run with --robots 3"),
        "{text}"
    );
    assert!(
        md.contains(&format!("`bench run {} --robots 3`", s(&c))),
        "{md}"
    );
    let alone = tmp.path().join("alone");
    run(&[
        "run",
        s(&cell.join("scenario.toml")),
        "--quiet",
        "--out",
        s(&alone),
    ]);
    same(&cell, &alone);
    // The noise enters the measurements: the two cells differ.
    let t0 = std::fs::read(out.join("c0_sigma_arcsec-0.5/table.csv")).unwrap();
    assert_ne!(t0, std::fs::read(cell.join("table.csv")).unwrap());
}

#[test]
fn bad_campaigns_are_refused_before_work() {
    let tmp = tempfile::tempdir().unwrap();
    let base = root().join("scenarios/scara.toml");
    let cases: [(&str, &str); 6] = [
        (
            "[grid]\n\"seed\" = [1]\nextra = 1\n",
            "key 'grid.\"extra\"': must be a list",
        ),
        (
            "colour = 1\n[grid]\n\"seed\" = [1]\n",
            "key 'colour': unknown key",
        ),
        ("[grid]\n\"seed\" = []\n", "lists no values"),
        ("[grid]\n\"seed.x\" = [1]\n", "'seed' is a value"),
        ("[grid]\n\"name\" = [\"a\"]\n", "cannot be varied"),
        (
            "[grid]\n\"measurement.sigma_arcsecs\" = [1.0]\n",
            "sigma_arcsecs",
        ),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let c = tmp.path().join(format!("bad{k}.toml"));
        std::fs::write(&c, format!("base = \"{}\"\n{body}", base.display())).unwrap();
        let out = tmp.path().join(format!("out{k}"));
        let (ok, _, err) = bench(&["run", s(&c), "--robots", "2", "--out", s(&out)]);
        assert!(!ok && err.contains(want), "{body}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out.exists(), "{body}: output written");
    }
}
