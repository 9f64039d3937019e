//! The bench scenario (`bench run SCENARIO`): the simulation scenario's
//! robot, truth, simulation and measurement tables plus the poses, the codes
//! to identify and the Monte-Carlo size. Unknown keys are errors; every
//! error names the file, the key and the problem. The README lists every key
//! with its unit and default.

use crate::calibrate::{CalibrateOptions, Select};
use crate::error::{Error, Result};
use crate::identify::gauss_newton::GnOptions;
use crate::identify::outliers::OutlierMode;
use crate::identify::significance::{DEFAULT_K, Significance};
use crate::model::KinematicModel;
use crate::model::describe::toml_error;
use crate::model::params::GroupSet;
use crate::simulate::{
    Loaded, MeasurementToml, Parts, SimulationToml, TruthToml, load_parts, positive,
};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `[poses]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PosesToml {
    identification: usize,
    verification: usize,
    selection: Option<String>,
    candidates: Option<usize>,
    floor_z: Option<f64>,
    select_for: Option<String>,
}

/// `[identify]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct IdentifyToml {
    codes: Vec<String>,
    compensation: Option<String>,
    rank_tolerance: Option<f64>,
    select: Option<String>,
    significance: Option<f64>,
    folds: Option<usize>,
}

/// `[monte_carlo]`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct MonteCarloToml {
    robots: Option<usize>,
}

/// The file's schema.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct BenchToml {
    name: Option<String>,
    robot: PathBuf,
    seed: u64,
    payload_kg: Option<f64>,
    #[serde(default)]
    truth: TruthToml,
    #[serde(default)]
    simulation: SimulationToml,
    measurement: MeasurementToml,
    poses: PosesToml,
    identify: IdentifyToml,
    #[serde(default)]
    monte_carlo: MonteCarloToml,
}

/// Most identification or verification poses a scenario may ask for.
pub const MAX_POSES: usize = 100_000;

/// Most random configurations a candidate pool may draw.
pub const MAX_CANDIDATES: usize = 10_000_000;

/// How identification poses are chosen from the candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// Greedy + exchange maximising `det(J_sᵀ J_s)` (DESIGN §3).
    DOptimal,
    /// The first candidates drawn.
    Random,
}

impl Selection {
    /// The scenario-file name.
    pub fn name(self) -> &'static str {
        match self {
            Selection::DOptimal => "d-optimal",
            Selection::Random => "random",
        }
    }
}

/// A validated bench scenario.
pub struct Scenario {
    /// Name (the `name` key, else the file stem): `results/<name>/`.
    pub name: String,
    /// The scenario file.
    pub file: PathBuf,
    /// Robot, truth, simulation and measurement.
    pub loaded: Loaded,
    /// The nominal calibration model (what the controller and the
    /// identification know).
    pub model: KinematicModel,
    /// Identification poses per robot.
    pub identification: usize,
    /// Verification poses per robot.
    pub verification: usize,
    /// Selection method.
    pub selection: Selection,
    /// Random configurations drawn for each candidate pool.
    pub candidates: usize,
    /// Floor height in the robot frame (m).
    pub floor_z: f64,
    /// The groups whose parameters the pose selection optimises.
    pub select_for: GroupSet,
    /// One table row per code, in file order.
    pub codes: Vec<GroupSet>,
    /// The code used for off-line compensation.
    pub compensation: GroupSet,
    /// Pseudo-rank tolerance of the identification.
    pub rank_tolerance: f64,
    /// Model selection of every identification (`identify.select`).
    pub select: Select,
    /// Significance factor `k` (`identify.significance`).
    pub significance: f64,
    /// Cross-validation folds (`identify.folds`).
    pub folds: usize,
    /// Monte-Carlo robots.
    pub robots: usize,
}

impl Scenario {
    /// The calibration options of a run of this scenario for `groups`.
    pub fn calibrate_options(&self, groups: GroupSet) -> CalibrateOptions {
        CalibrateOptions {
            groups,
            gn: GnOptions {
                rank_tolerance: self.rank_tolerance,
                ..GnOptions::default()
            },
            select: self.select,
            significance: Significance {
                k: self.significance,
                ..Significance::default()
            },
            folds: self.folds,
            // The tables use neither: no outlier analysis, no diagnostics.
            outliers: OutlierMode::Off,
            diagnostics: false,
            ..CalibrateOptions::default()
        }
    }
}

/// Upper bounds on the pose and candidate counts, so that a typo fails at
/// once instead of filling memory.
fn check_counts(file: &str, p: &PosesToml, candidates: usize) -> Result<()> {
    for (key, v) in [
        ("poses.identification", p.identification),
        ("poses.verification", p.verification),
    ] {
        if v > MAX_POSES {
            return Err(Error::description(
                file,
                format!("key '{key}': {v} poses, at most {MAX_POSES}"),
            ));
        }
    }
    if candidates > MAX_CANDIDATES {
        return Err(Error::description(
            file,
            format!(
                "key 'poses.candidates': {candidates} configurations, at most {MAX_CANDIDATES}"
            ),
        ));
    }
    Ok(())
}

/// `monte_carlo.robots` (default 20), at least one.
fn monte_carlo_robots(file: &str, m: &MonteCarloToml) -> Result<usize> {
    let robots = m.robots.unwrap_or(20);
    if robots == 0 {
        return Err(Error::description(
            file,
            "key 'monte_carlo.robots': at least one robot",
        ));
    }
    Ok(robots)
}

/// `identify.select`, `identify.significance`, `identify.folds`, checked.
fn selection_settings(
    file: &str,
    i: &IdentifyToml,
    identification: usize,
) -> Result<(Select, f64, usize)> {
    let select = match &i.select {
        Some(v) => Select::parse(v).map_err(|_| {
            Error::description(
                file,
                format!("key 'identify.select': '{v}' is not rank, significance or cv"),
            )
        })?,
        None => Select::Significance,
    };
    let significance = i.significance.unwrap_or(DEFAULT_K);
    if !(significance.is_finite() && significance >= 0.0) {
        return Err(Error::description(
            file,
            "key 'identify.significance': must be a number ≥ 0",
        ));
    }
    let folds = i.folds.unwrap_or(5);
    if folds < 2 || folds > identification {
        return Err(Error::description(
            file,
            format!(
                "key 'identify.folds': {folds} folds, 2 to poses.identification = {} needed",
                identification
            ),
        ));
    }
    Ok((select, significance, folds))
}

fn code(file: &str, key: &str, s: &str) -> Result<GroupSet> {
    GroupSet::parse(s).map_err(|e| {
        let m = e.to_string();
        let m = m
            .split_once(": ")
            .map(|(_, r)| r.to_string())
            .unwrap_or(m)
            .replace("--groups ", "");
        Error::description(file, format!("key '{key}': {m}"))
    })
}

/// Reads and validates a bench scenario: everything a run needs is checked
/// here, before any work starts.
pub fn load(path: &Path) -> Result<Scenario> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&file, e))?;
    let t: BenchToml = toml::from_str(&text).map_err(|e| toml_error(&text, &file, &e))?;
    let mut loaded = load_parts(&Parts {
        file: path,
        robot: &t.robot,
        seed: t.seed,
        robot_index: 0,
        truth: &t.truth,
        simulation: &t.simulation,
        measurement: &t.measurement,
    })?;
    if let Some(m) = t.payload_kg {
        let m = positive(&file, "payload_kg", m)?;
        match &mut loaded.nominal.payload {
            Some(b) => b.mass = m,
            None => {
                return Err(Error::description(
                    &file,
                    "key 'payload_kg': the robot description has no [payload] (its centre of gravity) to scale",
                ));
            }
        }
    }
    let model = KinematicModel::new(loaded.nominal.clone(), &file)?;
    let p = &t.poses;
    if p.identification == 0 {
        return Err(Error::description(
            &file,
            "key 'poses.identification': at least one pose is needed",
        ));
    }
    if p.verification == 0 {
        return Err(Error::description(
            &file,
            "key 'poses.verification': at least one pose is needed",
        ));
    }
    let selection = match p.selection.as_deref().unwrap_or("d-optimal") {
        "d-optimal" => Selection::DOptimal,
        "random" => Selection::Random,
        other => {
            return Err(Error::description(
                &file,
                format!("key 'poses.selection': '{other}' is not 'd-optimal' or 'random'"),
            ));
        }
    };
    let candidates = p
        .candidates
        .unwrap_or(5 * (p.identification + p.verification).max(200));
    check_counts(&file, p, candidates)?;
    if candidates < p.identification.max(p.verification) {
        return Err(Error::description(
            &file,
            format!(
                "key 'poses.candidates': {candidates} random configurations cannot give {} poses",
                p.identification.max(p.verification)
            ),
        ));
    }
    let floor_z = p.floor_z.unwrap_or(0.0);
    if !floor_z.is_finite() {
        return Err(Error::description(
            &file,
            "key 'poses.floor_z': not a finite number",
        ));
    }
    let i = &t.identify;
    if i.codes.is_empty() {
        return Err(Error::description(
            &file,
            "key 'identify.codes': give at least one code",
        ));
    }
    let codes = i
        .codes
        .iter()
        .enumerate()
        .map(|(k, c)| code(&file, &format!("identify.codes[{k}]"), c))
        .collect::<Result<Vec<_>>>()?;
    for (k, c) in codes.iter().enumerate() {
        if codes[..k].contains(c) {
            return Err(Error::description(
                &file,
                format!("key 'identify.codes[{k}]': code {} appears twice", c.code()),
            ));
        }
    }
    let compensation = match &i.compensation {
        Some(c) => code(&file, "identify.compensation", c)?,
        None => *codes.last().unwrap_or(&GroupSet::KINEMATIC),
    };
    if !codes.contains(&compensation) {
        return Err(Error::description(
            &file,
            format!(
                "key 'identify.compensation': code {} is not one of identify.codes",
                compensation.code()
            ),
        ));
    }
    let select_for = match &p.select_for {
        Some(c) => code(&file, "poses.select_for", c)?,
        None => codes.iter().fold(GroupSet(0), |a, c| GroupSet(a.0 | c.0)),
    };
    let rank_tolerance = i.rank_tolerance.unwrap_or(1e-3);
    if !(rank_tolerance.is_finite() && rank_tolerance > 0.0) {
        return Err(Error::description(
            &file,
            "key 'identify.rank_tolerance': must be a positive number",
        ));
    }
    let (select, significance, folds) = selection_settings(&file, i, p.identification)?;
    let robots = monte_carlo_robots(&file, &t.monte_carlo)?;
    let name = t.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".into())
    });
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(Error::description(
            &file,
            format!("key 'name': '{name}' cannot name a results directory"),
        ));
    }
    Ok(Scenario {
        name,
        file: path.to_path_buf(),
        loaded,
        model,
        identification: p.identification,
        verification: p.verification,
        selection,
        candidates,
        floor_z,
        select_for,
        codes,
        compensation,
        rank_tolerance,
        select,
        significance,
        folds,
        robots,
    })
}
