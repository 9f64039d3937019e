//! The calibration settings as a user gives them — the flags of `bench
//! calibrate`, the keywords of the Python `calibrate` — with their defaults
//! defined once, here: `bench calibrate --help` shows them
//! (`default_value_t = CalibrateSettings::default().…`), the Python
//! package reads them (`calibrate_defaults`), and tests on both sides check
//! that they agree. [`CalibrateSettings::options`] checks them and turns
//! them into the procedure's [`CalibrateOptions`], with the one context
//! rule: groups `auto` on one session, `kinematic` with several sessions or
//! `select = cv`.

use crate::error::{Error, Result};
use crate::identify::checks::outliers::OutlierMode;
use crate::identify::model_choice::approach::ApproachMode;
use crate::identify::model_choice::evidence_choice::DEFAULT_CANDIDATES;
use crate::identify::model_choice::significance::{DEFAULT_K, Significance, ToleranceSize};
use crate::identify::options::{CalibrateOptions, Select};
use crate::identify::solve::gauss_newton::GnOptions;
use crate::io::measurements::Units;
use crate::model::params::{GroupSet, TCP_SCALE};
use serde::{Deserialize, Serialize};

pub use crate::identify::checks::outliers::OUTLIER_THRESHOLD as DEFAULT_OUTLIER_THRESHOLD;
pub use crate::identify::model_choice::significance::{
    DEFAULT_PLAUSIBLE_DEG, DEFAULT_PLAUSIBLE_MM,
};
pub use crate::identify::options::DEFAULT_FOLDS;

/// Whether joint values outside the description's limits are an error
/// (`bench calibrate` without `--allow-outside-limits`) or accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Limits {
    /// A value beyond the limits (and a 2 % margin) is an error naming its line.
    Check,
    /// Accepted.
    Allow,
}

/// How a setting is named in messages: a command-line flag
/// (`--rank-tolerance`) or a keyword (`rank_tolerance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Naming {
    /// `--rank-tolerance`.
    #[default]
    Flags,
    /// `rank_tolerance`.
    Keywords,
}

/// The settings of one calibration, as given (docs/guide/calibrate.md, "What `bench
/// calibrate` does"; every field's default is the command line's).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrateSettings {
    /// Groups: names, a bit code, `auto`, or (with `select = cv`) a list of
    /// codes; `None`: `auto`, or `kinematic` with several sessions or `cv`.
    pub groups: Option<String>,
    /// Codes among which `auto` chooses, comma-separated.
    pub auto_groups: String,
    /// `rank`, `significance`, `cv` or `map`.
    pub select: String,
    /// Significance factor `k`.
    pub significance: f64,
    /// Known noise per coordinate (mm); `None`: estimated.
    pub sigma_mm: Option<f64>,
    /// Cross-validation folds.
    pub folds: usize,
    /// Codes among which `cv` chooses.
    pub cv_groups: Option<String>,
    /// Approach-direction terms: `auto`, `off`, `all` or joint names.
    pub approach: String,
    /// Gross errors: `report`, `reject` or `off`.
    pub outliers: String,
    /// Studentized-residual threshold.
    pub outlier_threshold: f64,
    /// Largest plausible angular correction (deg).
    pub plausible_deg: f64,
    /// Largest plausible length correction (mm).
    pub plausible_mm: f64,
    /// Pseudo-rank tolerance on |R_jj| (µm per scale unit).
    pub rank_tolerance: f64,
    /// Length unit of the data files: `m` or `mm` (values inside are SI).
    pub length_unit: String,
    /// Angle unit of the data files: `rad` or `deg`.
    pub angle_unit: String,
    /// Root of `calibrated.urdf` (URDF robots): `robot` (the file's own root
    /// link) or `measuring` (a `measuring_frame` link above it).
    pub urdf_root: String,
    /// Accept joint values outside the description's limits.
    pub allow_outside_limits: bool,
    /// Measured points to use, 1-based, comma-separated; `None`: all.
    pub points: Option<String>,
    /// With sessions: the same measured points in every session.
    pub shared_points: bool,
    /// With sessions: `offsets` gives every session beyond the first its own
    /// joint zero offsets.
    pub per_session: Option<String>,
    /// Split the one data file at this line (the header is line 1) into two
    /// sessions.
    pub split_at: Option<usize>,
    /// How the settings are named in messages.
    pub naming: Naming,
}

impl Default for CalibrateSettings {
    fn default() -> Self {
        CalibrateSettings {
            groups: None,
            auto_groups: DEFAULT_CANDIDATES.join(","),
            select: "significance".into(),
            significance: DEFAULT_K,
            sigma_mm: None,
            folds: DEFAULT_FOLDS,
            cv_groups: None,
            approach: "auto".into(),
            outliers: "report".into(),
            outlier_threshold: DEFAULT_OUTLIER_THRESHOLD,
            plausible_deg: DEFAULT_PLAUSIBLE_DEG,
            plausible_mm: DEFAULT_PLAUSIBLE_MM,
            rank_tolerance: GnOptions::default().rank_tolerance,
            length_unit: "m".into(),
            angle_unit: "rad".into(),
            urdf_root: "robot".into(),
            allow_outside_limits: false,
            points: None,
            shared_points: false,
            per_session: None,
            split_at: None,
            naming: Naming::Flags,
        }
    }
}

impl Naming {
    /// The name of setting `key` (`rank_tolerance`): `--rank-tolerance` or
    /// `rank_tolerance`.
    pub fn name(self, key: &str) -> String {
        match self {
            Naming::Flags => format!("--{}", key.replace('_', "-")),
            Naming::Keywords => key.to_string(),
        }
    }
}

impl CalibrateSettings {
    /// A setting's name in messages.
    pub fn name(&self, key: &str) -> String {
        self.naming.name(key)
    }

    /// The data files' units.
    pub fn units(&self) -> Result<Units> {
        Units::parse(&self.length_unit, &self.angle_unit)
    }

    /// Whether joint values outside the limits are an error.
    pub fn limits(&self) -> Limits {
        if self.allow_outside_limits {
            Limits::Allow
        } else {
            Limits::Check
        }
    }

    /// Whether `calibrated.urdf` is rooted at the measuring frame.
    pub fn measuring_root(&self) -> Result<bool> {
        parse_urdf_root(&self.urdf_root)
    }

    /// The settings that need several sessions unset: an error naming the
    /// first that is set.
    pub fn one_session(&self) -> Result<()> {
        if self.shared_points {
            return bad(format!(
                "{} needs several {} files (sessions)",
                self.name("shared_points"),
                self.name("data")
            ));
        }
        if self.per_session.is_some() {
            return bad(format!(
                "{} needs several sessions ({} twice, or {})",
                self.name("per_session"),
                self.name("data"),
                self.name("split_at")
            ));
        }
        Ok(())
    }

    /// `per_session`: whether every session beyond the first has its own
    /// joint zero offsets.
    pub fn per_session_offsets(&self) -> Result<bool> {
        match self.per_session.as_deref() {
            None => Ok(false),
            Some("offsets") => Ok(true),
            Some(v) => bad(format!(
                "{} '{v}': the one per-session choice is 'offsets' (each session its own joint zero offsets)",
                self.name("per_session")
            )),
        }
    }

    /// The groups setting, or its default: `auto` on one session,
    /// `kinematic` with several (the pooled fit's evidence is not computed)
    /// or with `select = cv` (which chooses among the cv groups itself).
    pub fn groups_or_default(&self, sessions: bool) -> &str {
        match &self.groups {
            Some(g) => g.as_str(),
            None if sessions || self.select.trim() == "cv" => "kinematic",
            None => "auto",
        }
    }

    /// The checked options, on one session or several; `joints` (the robot's joint names) resolve `approach`, which
    /// stays `auto` without them (a front end that checks the settings before
    /// loading the robot parses it later).
    pub fn options(&self, joints: Option<&[String]>, sessions: bool) -> Result<CalibrateOptions> {
        let g = self.group_choice(sessions)?;
        let (select, sigma, plausible) = self.checked_numbers()?;
        let cv_groups = self.cv_choice(&g, select)?;
        let approach = match joints {
            Some(j) => ApproachMode::parse(&self.approach, j).map_err(Error::Option)?,
            None => ApproachMode::Auto,
        };
        Ok(CalibrateOptions {
            groups: g.groups,
            gn: GnOptions {
                rank_tolerance: self.rank_tolerance,
                ..GnOptions::default()
            },
            select,
            significance: Significance {
                k: self.significance,
                sigma,
                tolerance: plausible,
            },
            cv_groups,
            auto_groups: g.auto_groups,
            folds: self.folds,
            outliers: OutlierMode::parse(&self.outliers)?,
            outlier_threshold: self.outlier_threshold,
            approach,
            ..CalibrateOptions::default()
        })
    }

    /// The groups setting read: `auto` (with its candidates), a list of bit
    /// codes (`select = cv, groups = 00001,00101,00111`: the codes
    /// cross-validation chooses among; names stay one group set), or one
    /// group set.
    fn group_choice(&self, sessions: bool) -> Result<GroupChoice<'_>> {
        let arg = self.groups_or_default(sessions);
        let code_list: Vec<&str> = arg.split(',').map(str::trim).collect();
        let is_code_list = code_list.len() > 1
            && code_list
                .iter()
                .all(|c| !c.is_empty() && c.chars().all(|ch| ch == '0' || ch == '1'));
        let auto = arg.trim() == "auto";
        let auto_groups = if auto {
            parse_codes(&self.auto_groups)
                .map_err(|e| Error::Option(format!("{}: {e}", self.name("auto_groups"))))?
        } else {
            Vec::new()
        };
        let groups = if auto {
            auto_groups[0]
        } else if is_code_list {
            GroupSet::parse(code_list[0])?
        } else {
            GroupSet::parse(arg)?
        };
        Ok(GroupChoice {
            arg,
            auto,
            is_code_list,
            groups,
            auto_groups,
        })
    }

    /// The numeric settings checked: the selection method, the known noise
    /// (in TCP-scaled units) and the plausible corrections (SI).
    fn checked_numbers(&self) -> Result<(Select, Option<f64>, ToleranceSize)> {
        if !(self.rank_tolerance.is_finite() && self.rank_tolerance > 0.0) {
            return bad(format!(
                "{} must be a positive number",
                self.name("rank_tolerance")
            ));
        }
        let select = Select::parse(&self.select)?;
        let positive = |v: f64, key: &str| -> Result<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                bad(format!(
                    "{} must be a positive number, got {v}",
                    self.name(key)
                ))
            }
        };
        if !(self.significance.is_finite() && self.significance >= 0.0) {
            return bad(format!(
                "{} must be a number ≥ 0, got {}",
                self.name("significance"),
                self.significance
            ));
        }
        let sigma = match self.sigma_mm {
            Some(v) => Some(positive(v, "sigma_mm")? * 1e-3 / TCP_SCALE),
            None => None,
        };
        let plausible = ToleranceSize {
            angle: positive(self.plausible_deg, "plausible_deg")?.to_radians(),
            length: positive(self.plausible_mm, "plausible_mm")? * 1e-3,
        };
        positive(self.outlier_threshold, "outlier_threshold")?;
        if self.folds < 2 {
            return bad(format!(
                "{} must be at least 2, got {}",
                self.name("folds"),
                self.folds
            ));
        }
        Ok((select, sigma, plausible))
    }

    /// The codes cross-validation chooses among (empty unless `select =
    /// cv`), given once — in `groups` or in `cv_groups` — and never with
    /// `groups = auto`.
    fn cv_choice(&self, g: &GroupChoice<'_>, select: Select) -> Result<Vec<GroupSet>> {
        let cv_list = match (&self.cv_groups, g.is_code_list) {
            (Some(_), true) => {
                return bad(format!(
                    "give the codes to choose among once: {} or {}",
                    self.name("groups"),
                    self.name("cv_groups")
                ));
            }
            (Some(list), false) => Some(list.as_str()),
            (None, true) => Some(g.arg),
            (None, false) => None,
        };
        let cv_groups = match cv_list {
            Some(list) => parse_codes(list)?,
            None => Vec::new(),
        };
        if g.auto && select == Select::Cv {
            return bad(format!(
                "{g} auto chooses the groups by the evidence and {s} cv by cross-validation: give {g} a code (and {c} the codes to choose among), or another {s}",
                g = self.name("groups"),
                s = self.name("select"),
                c = self.name("cv_groups")
            ));
        }
        if g.is_code_list && select != Select::Cv {
            return bad(format!(
                "{} '{}': several codes need {} cv (one code, or group names joined by commas, otherwise)",
                self.name("groups"),
                g.arg,
                self.name("select")
            ));
        }
        if !cv_groups.is_empty() && select != Select::Cv {
            return bad(format!(
                "{} needs {} cv",
                self.name("cv_groups"),
                self.name("select")
            ));
        }
        Ok(cv_groups)
    }
}

/// The root of `calibrated.urdf` (`--urdf-root`): `robot` (the file's own
/// root link: drops into a TF tree) or `measuring` (a `measuring_frame`
/// link above it, the registered base between them).
pub fn parse_urdf_root(s: &str) -> Result<bool> {
    match s {
        "robot" => Ok(false),
        "measuring" => Ok(true),
        o => Err(Error::Option(format!(
            "--urdf-root '{o}': use robot (the file's own root, default) or measuring (a measuring_frame link above it)"
        ))),
    }
}

/// The groups setting as read by [`CalibrateSettings::options`].
struct GroupChoice<'a> {
    /// The setting, or its default.
    arg: &'a str,
    auto: bool,
    is_code_list: bool,
    /// The code fitted first (the first candidate with `auto`).
    groups: GroupSet,
    /// The candidates of `auto`.
    auto_groups: Vec<GroupSet>,
}

/// An option error.
fn bad<T>(m: String) -> Result<T> {
    Err(Error::Option(m))
}

/// Comma-separated bit codes.
fn parse_codes(list: &str) -> Result<Vec<GroupSet>> {
    list.split(',')
        .map(|c| GroupSet::parse(c.trim()))
        .collect::<Result<Vec<_>>>()
        .map_err(|e| Error::Option(format!("codes '{list}': {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_command_lines_and_names_follow_the_front_end() {
        let j = vec!["j1".to_string()];
        let o = CalibrateSettings::default()
            .options(Some(&j), false)
            .unwrap();
        assert_eq!(o.auto_groups.len(), DEFAULT_CANDIDATES.len());
        assert_eq!(o.select, Select::Significance);
        assert_eq!(o.folds, DEFAULT_FOLDS);
        let s = CalibrateSettings::default()
            .options(Some(&j), true)
            .unwrap();
        assert!(s.auto_groups.is_empty() && s.groups == GroupSet::KINEMATIC);
        let bad = CalibrateSettings {
            rank_tolerance: -1.0,
            ..CalibrateSettings::default()
        };
        let e = bad.options(Some(&j), false).unwrap_err().to_string();
        assert_eq!(e, "--rank-tolerance must be a positive number");
        let kw = CalibrateSettings {
            naming: Naming::Keywords,
            ..bad
        };
        let e = kw.options(Some(&j), false).unwrap_err().to_string();
        assert_eq!(e, "rank_tolerance must be a positive number");
        let parsed: CalibrateSettings =
            serde_json::from_str(r#"{"groups": "00101", "naming": "keywords"}"#).unwrap();
        assert_eq!(parsed.groups.as_deref(), Some("00101"));
        assert!(serde_json::from_str::<CalibrateSettings>(r#"{"grups": "1"}"#).is_err());
    }
}
