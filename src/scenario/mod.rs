//! Scenario files: one schema ([`schema`]) read by `bench run`,
//! `bench study` and `bench simulate`. A scenario names a nominal robot, the
//! tolerances its true robots are drawn from, the simulation settings and the
//! measuring system (together: a virtual cell, [`crate::cell::CellSpec`]),
//! and, for the bench, the poses, the table rows and the Monte-Carlo size.
//! Every value is checked before any work starts; every error names the
//! file and the key.

pub mod campaign;
pub mod check;
pub mod procedure;
pub mod schema;
#[cfg(test)]
mod truth_tests;
pub mod world;

pub use procedure::{Identify, MAX_CANDIDATES, MAX_POSES, MAX_ROBOTS, PoseSelection, Poses};

use crate::cell::CellSpec;
use crate::error::{Error, Result};
use crate::identify::checks::outliers::OutlierMode;
use crate::identify::model_choice::significance::Significance;
use crate::identify::options::{CalibrateOptions, Select};
use crate::identify::solve::gauss_newton::GnOptions;
use crate::model::KinematicModel;
use crate::model::params::GroupSet;
use crate::model::polygon::Polygon;
use crate::model::robot_toml::{load_robot, toml_error};
use check::{bad, non_negative};
use schema::ScenarioToml;
use std::path::{Path, PathBuf};

/// A scenario read for its cell only (`bench simulate`): `[poses]` and
/// `[identify]` may be absent (they are checked when present).
pub struct CellScenario {
    /// Name (the `name` key, else the file stem).
    pub name: String,
    /// The scenario file.
    pub file: PathBuf,
    /// Robot, truth, simulation and measurement.
    pub cell: CellSpec,
    /// The nominal calibration model (what the controller knows).
    pub model: KinematicModel,
    /// SHA-256 of what the results depend on (see [`content_hash`]).
    pub content_hash: String,
    /// SHA-256 of the experiment without its seeds and counts (see
    /// [`design_hash`]).
    pub design_hash: String,
}

/// A validated bench scenario.
#[derive(Clone)]
pub struct Scenario {
    /// Name (the `name` key, else the file stem): `results/<name>/`.
    pub name: String,
    /// The scenario file.
    pub file: PathBuf,
    /// Robot, truth, simulation and measurement.
    pub cell: CellSpec,
    /// The nominal calibration model (what the controller and the
    /// identification know).
    pub model: KinematicModel,
    /// `[poses]`.
    pub poses: Poses,
    /// `[identify]` and `[monte_carlo]`.
    pub identify: Identify,
    /// SHA-256 of what the results depend on (see [`content_hash`]).
    pub content_hash: String,
    /// SHA-256 of the experiment without its seeds and counts (see
    /// [`design_hash`]): two runs of one design may be compared as samples.
    pub design_hash: String,
}

impl Scenario {
    /// The calibration options of a run of this scenario for `groups`.
    pub fn calibrate_options(&self, groups: GroupSet) -> CalibrateOptions {
        let i = &self.identify;
        CalibrateOptions {
            groups,
            gn: GnOptions {
                rank_tolerance: i.rank_tolerance,
                ..GnOptions::default()
            },
            select: i.select,
            significance: Significance {
                k: i.significance,
                ..Significance::default()
            },
            folds: i.folds,
            // The tables use neither: no outlier analysis, no diagnostics.
            outliers: OutlierMode::Off,
            diagnostics: false,
            // The code decides (approach terms with its approach bit), or
            // with `identify.approach = "auto"` the data.
            approach: if i.approach_auto {
                crate::identify::model_choice::approach::ApproachMode::Auto
            } else {
                crate::identify::model_choice::approach::ApproachMode::Off
            },
            ..CalibrateOptions::default()
        }
    }

    /// The scenario as planned for pose plan `plan` of its run: the same
    /// scenario with the planning seed [`crate::seeds::plan_seed`] (plan 0
    /// is the scenario itself). The content hash stays the run's; the plan
    /// cache keys on the planning seed as well.
    pub fn for_plan(&self, plan: usize) -> Scenario {
        let mut sc = self.clone();
        sc.poses.seed = crate::seeds::plan_seed(self.poses.seed, plan);
        sc
    }

    /// The plans a run of `robots` robots uses: `monte_carlo.plans`, at
    /// most one per robot.
    pub fn plans_for(&self, robots: usize) -> usize {
        self.identify.plans.min(robots).max(1)
    }

    /// Overrides the number of pose plans (`monte_carlo.plans`).
    pub fn set_plans(&mut self, plans: usize) {
        self.identify.plans = plans.max(1);
    }

    /// Overrides the model selection of every identification.
    pub fn set_select(&mut self, select: Select) {
        self.identify.select = select;
    }
}

/// The nominal robot named by key `robot`, relative to the scenario's
/// directory; a missing file names the scenario, the key and the resolved
/// path.
fn nominal_robot(path: &Path, file: &str, robot: &Path) -> Result<Polygon> {
    // Lexically, so a campaign cell's path resolves before its directory
    // exists.
    let resolved = campaign::normalise(&path.parent().unwrap_or(Path::new(".")).join(robot));
    load_robot(&resolved, None, None).map_err(|e| match e {
        Error::Io { error, .. } => bad(
            file,
            "robot",
            format!(
                "cannot read '{}' (resolved to {}): {error}",
                robot.display(),
                resolved.display()
            ),
        ),
        other => other,
    })
}

/// The `name` key or the file stem, usable as a directory name.
fn scenario_name(path: &Path, file: &str, t: &ScenarioToml) -> Result<String> {
    let name = t.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".into())
    });
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(bad(
            file,
            "name",
            format!("'{name}' cannot name a results directory"),
        ));
    }
    Ok(name)
}

/// The nominal robot with the truth's description appended as a second
/// robot's joints, for the hashes (a `truth.robot` file's content counts,
/// not its path); the nominal alone without one, so hashes stay as they were.
fn with_truth(cell: &CellSpec) -> Polygon {
    let mut p = cell.nominal.clone();
    if let Some(t) = &cell.truth_nominal {
        p.name = format!("{} / truth {}", p.name, t.name);
        p.joints.extend(t.joints.iter().cloned());
        p.tools.extend(t.tools.iter().cloned());
    }
    p
}

/// Reads a scenario file and validates its cell.
fn read(path: &Path) -> Result<(ScenarioToml, CellScenario)> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&file, e))?;
    read_text(path, &text)
}

/// Validates the scenario `text`, as if read from `path` (the robot path
/// resolves against its directory).
fn read_text(path: &Path, text: &str) -> Result<(ScenarioToml, CellScenario)> {
    let text = text.to_string();
    let file = path.display().to_string();
    let t: ScenarioToml = toml::from_str(&text).map_err(|e| toml_error(&text, &file, &e))?;
    let name = scenario_name(path, &file, &t)?;
    let mut nominal = nominal_robot(path, &file, &t.robot)?;
    if let Some(m) = t.payload_kg {
        let m = non_negative(&file, "payload_kg", m)?;
        match &mut nominal.payload {
            Some(b) => b.mass = m,
            None => {
                return Err(bad(
                    &file,
                    "payload_kg",
                    "the robot description has no [payload] (its centre of gravity) to scale",
                ));
            }
        }
    }
    let tolerances = world::tolerances(&file, &nominal, &t.truth)?;
    let truth_nominal = match &t.truth.robot {
        Some(r) => {
            let mut tr = nominal_robot(path, &file, r).map_err(|e| match e {
                Error::Description { .. } | Error::Io { .. } => {
                    bad(&file, "truth.robot", e.to_string())
                }
                other => other,
            })?;
            let same = tr.joints.len() == nominal.joints.len()
                && tr
                    .joints
                    .iter()
                    .zip(&nominal.joints)
                    .all(|(a, b)| a.name == b.name && a.kind == b.kind)
                && tr.tools.len() == nominal.tools.len();
            if !same {
                return Err(bad(
                    &file,
                    "truth.robot",
                    "its joints (names, types) and measured points must be the robot's",
                ));
            }
            if let (Some(m), Some(b)) = (t.payload_kg, &mut tr.payload) {
                b.mass = m;
            }
            Some(tr)
        }
        None => None,
    };
    let (settings, move_time, encoder_resolution) = world::simulation(
        &file,
        &t.simulation,
        tolerances.friction.iter().any(|f| *f > 0.0),
    )?;
    let measurement = world::measurement(&file, &t.measurement)?;
    let model = KinematicModel::new(nominal.clone(), &file)?;
    let cell = CellSpec {
        truth_nominal,
        nominal,
        seed: t.seed,
        measurement,
        tolerances,
        settings,
        move_time,
        encoder_resolution,
    };
    let sc = CellScenario {
        name,
        file: path.to_path_buf(),
        content_hash: content_hash(&text, &with_truth(&cell)),
        design_hash: design_hash(&text, &with_truth(&cell)),
        cell,
        model,
    };
    Ok((t, sc))
}

/// Reads and validates a scenario for its cell (`bench simulate`); the bench
/// sections are checked too when the file has them.
pub fn load_cell(path: &Path) -> Result<CellScenario> {
    let (t, sc) = read(path)?;
    if t.poses.is_some() && t.identify.is_some() {
        bench_parts(&sc, &t)?;
    }
    Ok(sc)
}

/// `[poses]`, `[identify]` and `[monte_carlo]` of a read scenario.
fn bench_parts(sc: &CellScenario, t: &ScenarioToml) -> Result<(Poses, Identify)> {
    let file = sc.file.display().to_string();
    let missing = |key: &str| {
        bad(
            &file,
            key,
            format!("missing: bench run and bench study need [{key}] (bench simulate does not)"),
        )
    };
    let i = t.identify.as_ref().ok_or_else(|| missing("identify"))?;
    let p = t.poses.as_ref().ok_or_else(|| missing("poses"))?;
    let id = procedure::identify(&file, i, &t.monte_carlo)?;
    let dir = sc.file.parent().unwrap_or(Path::new("."));
    let poses = procedure::poses(&file, p, &id, &sc.model, sc.cell.seed, dir)?;
    Ok((poses, id))
}

/// Reads and validates a bench scenario: everything a run needs is checked
/// here, before any work starts.
pub fn load(path: &Path) -> Result<Scenario> {
    let (t, sc) = read(path)?;
    bench_scenario(t, sc)
}

/// Validates the bench scenario `text` as if it were the file `path` (a
/// campaign's cell before its file is written beside its results).
pub fn load_text(path: &Path, text: &str) -> Result<Scenario> {
    let (t, sc) = read_text(path, text)?;
    bench_scenario(t, sc)
}

fn bench_scenario(t: ScenarioToml, sc: CellScenario) -> Result<Scenario> {
    let (poses, identify) = bench_parts(&sc, &t)?;
    // A pose file's poses are part of what the results depend on.
    let (content_hash, design_hash) = match &poses.fixed {
        Some(f) => {
            let bits: Vec<u8> = f
                .identification
                .iter()
                .chain(&f.verification)
                .flatten()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            (
                sha256_hex(&[sc.content_hash.as_bytes(), &bits]),
                sha256_hex(&[sc.design_hash.as_bytes(), &bits]),
            )
        }
        None => (sc.content_hash, sc.design_hash),
    };
    Ok(Scenario {
        name: sc.name,
        file: sc.file,
        cell: sc.cell,
        model: sc.model,
        poses,
        identify,
        content_hash,
        design_hash,
    })
}

/// SHA-256 (hex) of the scenario text and of the nominal robot it resolves
/// to, written as polygon TOML (so a robot file referenced by path, a URDF or
/// a `payload_kg` override count, and the file's own path does not): shards
/// and merges of one scenario must agree on it.
pub fn content_hash(text: &str, nominal: &crate::model::polygon::Polygon) -> String {
    let robot = crate::model::robot_toml::to_toml_string_exact(nominal);
    sha256_hex(&[text.as_bytes(), robot.as_bytes()])
}

/// SHA-256 (hex) of the experiment a scenario describes, without what
/// only draws another sample of it: the scenario's values (comments and key
/// order left out) less `seed`, `poses.seed`, `[monte_carlo]` and the
/// robot's path, and the nominal robot as in [`content_hash`]. `bench check` compares runs of one
/// design as samples, and refuses runs of another design.
pub fn design_hash(text: &str, nominal: &crate::model::polygon::Polygon) -> String {
    fn canonical(v: &toml::Value, out: &mut String) {
        match v {
            toml::Value::Table(t) => {
                let mut keys: Vec<&String> = t.keys().collect();
                keys.sort();
                out.push('{');
                for k in keys {
                    out.push_str(&format!("{k:?}="));
                    canonical(&t[k], out);
                    out.push(';');
                }
                out.push('}');
            }
            toml::Value::Array(a) => {
                out.push('[');
                for x in a {
                    canonical(x, out);
                    out.push(',');
                }
                out.push(']');
            }
            other => out.push_str(&other.to_string()),
        }
    }
    let mut canon = String::new();
    if let Ok(mut t) = text.parse::<toml::Table>() {
        t.remove("seed");
        t.remove("monte_carlo");
        // The robot is hashed by its content below, not by its path.
        t.remove("robot");
        if let Some(toml::Value::Table(p)) = t.get_mut("poses") {
            p.remove("seed");
        }
        canonical(&toml::Value::Table(t), &mut canon);
    } else {
        canon.push_str(text);
    }
    let robot = crate::model::robot_toml::to_toml_string_exact(nominal);
    sha256_hex(&[canon.as_bytes(), robot.as_bytes()])
}

pub use crate::helpers::sha256_hex;

#[cfg(test)]
mod tests {
    use super::schema::{
        BaseDegToml, IdentifyToml, MeasurementToml, MocapToml, MonteCarloToml, PosesToml,
        ScenarioToml, SimulationToml, StationToml, TrackerToml, TruthToml, WrongRatio, keys,
    };
    use std::collections::BTreeSet;

    /// The schema's keys, with the tables they are in.
    fn schema_keys() -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        let tables: [(&str, Vec<&str>); 7] = [
            ("truth", keys::of::<TruthToml>()),
            ("simulation", keys::of::<SimulationToml>()),
            ("measurement", keys::of::<MeasurementToml>()),
            ("poses", keys::of::<PosesToml>()),
            ("identify", keys::of::<IdentifyToml>()),
            ("monte_carlo", keys::of::<MonteCarloToml>()),
            ("", keys::of::<ScenarioToml>()),
        ];
        for (table, fields) in &tables {
            for f in fields {
                let sub = tables.iter().any(|(t, _)| t == f);
                if table.is_empty() && sub {
                    continue;
                }
                out.insert(if table.is_empty() {
                    f.to_string()
                } else {
                    format!("{table}.{f}")
                });
            }
        }
        out
    }

    /// The first cell of every row of the reference's scenario keys table
    /// (`docs/reference/scenario-keys.md`).
    fn readme_keys() -> Vec<String> {
        let readme = include_str!("../../docs/reference/scenario-keys.md");
        let table = readme
            .split("## The keys")
            .nth(1)
            .expect("docs/reference/scenario-keys.md has a keys section");
        table
            .lines()
            .filter_map(|l| l.strip_prefix("| `"))
            .filter_map(|l| l.split_once('`'))
            .map(|(k, _)| k.to_string())
            .collect()
    }

    /// Every key of the schema is in the reference's table exactly once and the
    /// table names no key the schema does not have; the nested tables' own
    /// fields are the ones the table's "unit" column lists.
    #[test]
    fn readme_documents_every_key_once() {
        let schema = schema_keys();
        let readme = readme_keys();
        let listed: BTreeSet<String> = readme.iter().cloned().collect();
        assert_eq!(listed.len(), readme.len(), "a key listed twice: {readme:?}");
        let missing: Vec<_> = schema.difference(&listed).collect();
        let extra: Vec<_> = listed.difference(&schema).collect();
        assert!(missing.is_empty(), "not in the reference: {missing:?}");
        assert!(
            extra.is_empty(),
            "in the reference, not in the schema: {extra:?}"
        );
        // The inline tables' fields, as the reference writes them.
        let text = include_str!("../../docs/reference/scenario-keys.md");
        for (key, fields) in [
            ("truth.wrong_ratio", keys::of::<WrongRatio>()),
            ("measurement.base", keys::of::<BaseDegToml>()),
            ("measurement.stations", keys::of::<StationToml>()),
            ("measurement.tracker", keys::of::<TrackerToml>()),
            ("measurement.mocap", keys::of::<MocapToml>()),
        ] {
            let row = text
                .lines()
                .find(|l| l.starts_with(&format!("| `{key}`")))
                .unwrap_or_else(|| panic!("no row {key}"));
            for f in fields {
                assert!(row.contains(f), "{key}: field '{f}' not in its row: {row}");
            }
        }
    }

    /// The design hash ignores what only draws another sample (seeds,
    /// counts), comments, key order and the robot's path; any other value
    /// changes it.
    #[test]
    fn the_design_hash_is_the_experiment_without_its_seeds() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let file = root.join("scenarios/scara.toml");
        let text = std::fs::read_to_string(&file).unwrap();
        let base = super::load_text(&file, &text).unwrap();
        let abs = format!(
            "robot = \"{}\"",
            root.join("scenarios/robots/scara.toml").display()
        );
        let same = text
            .replace("seed = 1991  ", "seed = 7  ")
            .replacen("seed = 1991", "seed = 8", 1)
            .replace("robots = 20", "robots = 3\n# a comment")
            .replace("robot = \"robots/scara.toml\"", &abs);
        assert!(same != text);
        let s = super::load_text(&file, &same).unwrap();
        assert_eq!(s.design_hash, base.design_hash);
        assert!(s.content_hash != base.content_hash);
        let other = text.replace("sigma_arcsec = 0.5", "sigma_arcsec = 1.0");
        let o = super::load_text(&file, &other).unwrap();
        assert!(o.design_hash != base.design_hash);
    }
}
