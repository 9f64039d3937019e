//! `[poses]`, `[identify]` and `[monte_carlo]`: what a bench run plans,
//! identifies and repeats. Checked before any work starts.

use crate::error::Result;
use crate::identify::model_choice::significance::SCENARIO_DEFAULT_K;
use crate::identify::options::Select;
use crate::model::KinematicModel;
use crate::model::params::GroupSet;
use crate::scenario::check::{bad, finite};
use crate::scenario::schema::{IdentifyToml, MonteCarloToml, PosesToml};

/// Most identification or verification poses a scenario may ask for.
pub const MAX_POSES: usize = 100_000;

/// Most random configurations a candidate pool may draw.
pub const MAX_CANDIDATES: usize = 10_000_000;

/// Most Monte-Carlo robots of one scenario.
pub const MAX_ROBOTS: usize = 1_000_000;

/// Pose plans per run when `monte_carlo.plans` is not given.
pub const DEFAULT_PLANS: usize = 1;

/// How identification poses are chosen from the candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseSelection {
    /// Greedy + exchange maximising `det(J_sᵀ J_s)` (docs/DESIGN.md §3).
    DOptimal,
    /// The first candidates drawn.
    Random,
}

impl PoseSelection {
    /// The scenario-file name.
    pub fn name(self) -> &'static str {
        match self {
            PoseSelection::DOptimal => "d-optimal",
            PoseSelection::Random => "random",
        }
    }
}

/// Poses given by a file (`poses.file`) instead of planned: motor values
/// (the nominal gear's inverse of the file's joint values), in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedPoses {
    /// The file (for messages).
    pub file: String,
    /// Identification poses.
    pub identification: Vec<Vec<f64>>,
    /// Verification poses.
    pub verification: Vec<Vec<f64>>,
}

/// Reads a pose file: a header naming the robot's joints (and optionally
/// `split`, `ident` or `verif`, default `ident`), one pose per row, joint
/// values in rad and m; other columns are ignored.
fn read_pose_file(
    file: &str,
    path: &std::path::Path,
    model: &KinematicModel,
) -> Result<FixedPoses> {
    let f = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| bad(file, "poses.file", format!("{f}: {e}")))?;
    parse_pose_file(file, &f, &text, model)
}

/// The pose file `f` of the text `text` (as `poses.file` reads it), named by
/// the scenario `file`'s key `poses.file` in errors.
pub fn parse_pose_file(
    file: &str,
    f: &str,
    text: &str,
    model: &KinematicModel,
) -> Result<FixedPoses> {
    let key = |m: String| bad(file, "poses.file", format!("{f}: {m}"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| key("empty".into()))?
        .split(',')
        .map(str::trim)
        .collect();
    let cols: Vec<usize> = model
        .chain
        .joints
        .iter()
        .map(|j| {
            header
                .iter()
                .position(|h| *h == j.name)
                .ok_or_else(|| key(format!("no column '{}'", j.name)))
        })
        .collect::<Result<_>>()?;
    let split = header.iter().position(|h| *h == "split");
    let mut out = FixedPoses {
        file: f.to_string(),
        identification: Vec::new(),
        verification: Vec::new(),
    };
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let q: Vec<f64> = cols
            .iter()
            .map(|&c| {
                cells
                    .get(c)
                    .and_then(|v| v.parse::<f64>().ok())
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        key(format!(
                            "line {}: column '{}' is not a number",
                            i + 2,
                            header[c]
                        ))
                    })
            })
            .collect::<Result<_>>()?;
        let h = model
            .nominal_motor_values(&q)
            .ok_or_else(|| key(format!("line {}: no motor values", i + 2)))?;
        match split.and_then(|s| cells.get(s).copied()).unwrap_or("ident") {
            "ident" | "" => out.identification.push(h),
            "verif" => out.verification.push(h),
            other => {
                return Err(key(format!(
                    "line {}: split '{other}' is not ident or verif",
                    i + 2
                )));
            }
        }
    }
    Ok(out)
}

/// The validated `[poses]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Poses {
    /// Identification poses per robot.
    pub identification: usize,
    /// Verification poses per robot.
    pub verification: usize,
    /// Pose selection method.
    pub selection: PoseSelection,
    /// Random configurations drawn for each candidate pool.
    pub candidates: usize,
    /// Floor height in the robot frame (m).
    pub floor_z: f64,
    /// The groups whose parameters the pose selection optimises.
    pub select_for: GroupSet,
    /// Seed of the planning (candidates, selection, station checks): the
    /// experiment's design, apart from the Monte-Carlo sample.
    pub seed: u64,
    /// Poses from `poses.file`, measured as given instead of planned.
    pub fixed: Option<FixedPoses>,
}

/// The validated `[identify]` and `[monte_carlo]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Identify {
    /// One table row per code, in file order.
    pub codes: Vec<GroupSet>,
    /// The code used for off-line compensation.
    pub compensation: GroupSet,
    /// Pseudo-rank tolerance of the identification.
    pub rank_tolerance: f64,
    /// Model selection of every identification.
    pub select: Select,
    /// Significance factor `k`.
    pub significance: f64,
    /// Cross-validation folds.
    pub folds: usize,
    /// Whether codes without the approach bit choose approach-direction
    /// terms by the data (`auto`) or take none (`off`, the default).
    pub approach_auto: bool,
    /// Monte-Carlo robots.
    pub robots: usize,
    /// Independent pose plans the robots are spread over (robot `r` uses
    /// plan `r mod plans`; see [`crate::seeds::plan_seed`]).
    pub plans: usize,
}

/// A code of key `key`.
fn code(file: &str, key: &str, s: &str) -> Result<GroupSet> {
    GroupSet::parse(s).map_err(|e| {
        let m = e.to_string();
        let m = m
            .split_once(": ")
            .map(|(_, r)| r.to_string())
            .unwrap_or(m)
            .replace("--groups ", "");
        bad(file, key, m)
    })
}

/// A count in `1..=max`.
fn count(file: &str, key: &str, v: usize, max: usize, what: &str) -> Result<usize> {
    if v == 0 || v > max {
        return Err(bad(
            file,
            key,
            format!("{v} {what}: 1 to {max} are possible"),
        ));
    }
    Ok(v)
}

/// `[identify]` and `[monte_carlo]`.
pub fn identify(file: &str, i: &IdentifyToml, m: &MonteCarloToml) -> Result<Identify> {
    if i.codes.is_empty() {
        return Err(bad(file, "identify.codes", "give at least one code"));
    }
    let codes = i
        .codes
        .iter()
        .enumerate()
        .map(|(k, c)| code(file, &format!("identify.codes[{k}]"), c))
        .collect::<Result<Vec<_>>>()?;
    for (k, c) in codes.iter().enumerate() {
        if codes[..k].contains(c) {
            return Err(bad(
                file,
                &format!("identify.codes[{k}]"),
                format!("code {} appears twice", c.code()),
            ));
        }
    }
    let compensation = match &i.compensation {
        Some(c) => code(file, "identify.compensation", c)?,
        None => *codes.last().unwrap_or(&GroupSet::KINEMATIC),
    };
    if !codes.contains(&compensation) {
        return Err(bad(
            file,
            "identify.compensation",
            format!("code {} is not one of identify.codes", compensation.code()),
        ));
    }
    let rank_tolerance = i.rank_tolerance.unwrap_or(1e-3);
    if !(rank_tolerance.is_finite() && rank_tolerance > 0.0) {
        return Err(bad(
            file,
            "identify.rank_tolerance",
            format!("must be a finite number > 0, got {rank_tolerance}"),
        ));
    }
    let select = match &i.select {
        Some(v) => Select::parse(v).map_err(|_| {
            bad(
                file,
                "identify.select",
                format!("'{v}' is not rank, significance, cv or map"),
            )
        })?,
        None => Select::Significance,
    };
    let significance = i.significance.unwrap_or(SCENARIO_DEFAULT_K);
    if !(significance.is_finite() && significance >= 0.0) {
        return Err(bad(
            file,
            "identify.significance",
            format!("must be a finite number ≥ 0, got {significance}"),
        ));
    }
    let robots = count(
        file,
        "monte_carlo.robots",
        m.robots.unwrap_or(20),
        MAX_ROBOTS,
        "robots",
    )?;
    let plans = count(
        file,
        "monte_carlo.plans",
        m.plans.unwrap_or(DEFAULT_PLANS),
        MAX_ROBOTS,
        "plans",
    )?;
    let approach_auto = match i.approach.as_deref() {
        None | Some("off") => false,
        Some("auto") => true,
        Some(v) => {
            return Err(bad(
                file,
                "identify.approach",
                format!("'{v}' is neither off nor auto"),
            ));
        }
    };
    Ok(Identify {
        codes,
        compensation,
        rank_tolerance,
        select,
        significance,
        folds: i.folds.unwrap_or(5),
        approach_auto,
        robots,
        plans,
    })
}

/// `[poses]`, against the identification settings and the model: enough
/// identification poses for the largest code's parameters, folds within the
/// poses, counts within their bounds.
pub fn poses(
    file: &str,
    p: &PosesToml,
    id: &Identify,
    model: &KinematicModel,
    seed: u64,
    dir: &std::path::Path,
) -> Result<Poses> {
    let fixed = match &p.file {
        Some(f) => {
            let fp = read_pose_file(
                file,
                &crate::scenario::campaign::normalise(&dir.join(f)),
                model,
            )?;
            for (key, want, got) in [
                (
                    "poses.identification",
                    p.identification,
                    fp.identification.len(),
                ),
                ("poses.verification", p.verification, fp.verification.len()),
            ] {
                if want != got {
                    return Err(bad(
                        file,
                        key,
                        format!("{want}, but poses.file {} has {got} such rows", fp.file),
                    ));
                }
            }
            Some(fp)
        }
        None => None,
    };
    let identification = count(
        file,
        "poses.identification",
        p.identification,
        MAX_POSES,
        "poses",
    )?;
    let verification = count(
        file,
        "poses.verification",
        p.verification,
        MAX_POSES,
        "poses",
    )?;
    let selection = match p.selection.as_deref().unwrap_or("d-optimal") {
        "d-optimal" => PoseSelection::DOptimal,
        "random" => PoseSelection::Random,
        other => {
            return Err(bad(
                file,
                "poses.selection",
                format!("'{other}' is not 'd-optimal' or 'random'"),
            ));
        }
    };
    let wanted = identification.max(verification);
    let candidates = match p.candidates {
        Some(c) => c,
        // Both counts are at most MAX_POSES: no overflow.
        None => 5 * (identification + verification).max(200),
    };
    if candidates > MAX_CANDIDATES {
        return Err(bad(
            file,
            "poses.candidates",
            format!("{candidates} configurations, at most {MAX_CANDIDATES}"),
        ));
    }
    if candidates < wanted {
        return Err(bad(
            file,
            "poses.candidates",
            format!("{candidates} random configurations cannot give {wanted} poses"),
        ));
    }
    let floor_z = finite(file, "poses.floor_z", p.floor_z.unwrap_or(0.0))?;
    let select_for = match &p.select_for {
        Some(c) => code(file, "poses.select_for", c)?,
        None => id
            .codes
            .iter()
            .fold(GroupSet(0), |a, c| GroupSet(a.0 | c.0)),
    };
    // Every code's parameters (with the registration) need as many residuals.
    let points = model.chain.tools.len().max(1);
    for (k, c) in id.codes.iter().enumerate() {
        let n = model.params.selected(*c).len();
        if 3 * points * identification < n {
            return Err(bad(
                file,
                "poses.identification",
                format!(
                    "{identification} poses give {} coordinates, fewer than the {n} parameters of identify.codes[{k}] = {}",
                    3 * points * identification,
                    c.code()
                ),
            ));
        }
    }
    if id.folds < 2 || id.folds > identification {
        return Err(bad(
            file,
            "identify.folds",
            format!(
                "{} folds, 2 to poses.identification = {identification} needed",
                id.folds
            ),
        ));
    }
    Ok(Poses {
        seed: p.seed.unwrap_or(seed),
        identification,
        verification,
        selection,
        candidates,
        floor_z,
        select_for,
        fixed,
    })
}
