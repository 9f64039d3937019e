//! How to calibrate: the options of one calibration ([`CalibrateOptions`],
//! the selection policy [`Select`]) and, apart from them, where its data
//! came from ([`DataOrigin`]). The user-facing settings and their defaults
//! are `api::settings::CalibrateSettings`, which build these.

use crate::error::{Error, Result};
use crate::identify::checks::outliers::OutlierMode;
use crate::identify::model_choice::approach::ApproachMode;
use crate::identify::model_choice::cross_validation::DEFAULT_K_GRID;
use crate::identify::model_choice::significance::Significance;
use crate::identify::solve::gauss_newton::GnOptions;
use crate::model::params::GroupSet;

/// How much model the data support (docs/guide/calibrate.md, "Model selection").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Select {
    /// Every numerically identifiable parameter (`--rank-tolerance` only).
    Rank,
    /// The statistically supported rank (the default).
    Significance,
    /// Cross-validated choice among group codes and significance factors.
    Cv,
    /// Prior-informed identification, the prior's weight from the evidence
    /// (`crate::identify::model_choice::map`).
    Map,
}

impl Select {
    /// Parses `rank`, `significance` or `cv`.
    pub fn parse(s: &str) -> Result<Select> {
        match s {
            "rank" => Ok(Select::Rank),
            "significance" => Ok(Select::Significance),
            "cv" => Ok(Select::Cv),
            "map" => Ok(Select::Map),
            _ => Err(Error::Option(format!(
                "selection '{s}': expected rank, significance, cv or map"
            ))),
        }
    }
    /// The name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Select::Rank => "rank",
            Select::Significance => "significance",
            Select::Cv => "cv",
            Select::Map => "map",
        }
    }
}

/// Options of a calibration.
#[derive(Debug, Clone)]
pub struct CalibrateOptions {
    /// Groups to identify (the base frame and tool points are always fitted).
    pub groups: GroupSet,
    /// Gauss–Newton options.
    pub gn: GnOptions,
    /// Correlations above this absolute value are reported.
    pub correlation_threshold: f64,
    /// Model selection policy.
    pub select: Select,
    /// Significance rule (its `k` is the factor of `Select::Significance`).
    pub significance: Significance,
    /// Codes among which `Select::Cv` chooses (empty: `groups` only).
    pub cv_groups: Vec<GroupSet>,
    /// `--groups auto`: the codes among which the evidence chooses
    /// (`crate::identify::model_choice::evidence_choice`); empty: `groups` is used.
    pub auto_groups: Vec<GroupSet>,
    /// Significance factors among which `Select::Cv` chooses.
    pub k_grid: Vec<f64>,
    /// Cross-validation folds.
    pub folds: usize,
    /// Seed of the fold assignment.
    pub cv_seed: u64,
    /// Outlier analysis.
    pub outliers: OutlierMode,
    /// Studentized-residual threshold of the outlier analysis.
    pub outlier_threshold: f64,
    /// Whether to compute the residual diagnostics.
    pub diagnostics: bool,
    /// Which joints get an approach-direction (lost-motion) term, unless the
    /// approach group is in `groups` (then every joint).
    pub approach: ApproachMode,
}

/// Default number of cross-validation folds (`--folds`).
pub const DEFAULT_FOLDS: usize = 5;

/// The procedure's options for the kinematic code with the defaults of
/// every number (the same constants as `api::CalibrateSettings::default`);
/// a user's calibration — groups chosen by the evidence on one session —
/// is `CalibrateSettings::default().options(…)`, whose context rule this
/// fixed code does not apply.
impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            groups: GroupSet::KINEMATIC,
            gn: GnOptions::default(),
            correlation_threshold: 0.95,
            select: Select::Significance,
            significance: Significance::default(),
            cv_groups: Vec::new(),
            auto_groups: Vec::new(),
            k_grid: DEFAULT_K_GRID.to_vec(),
            folds: DEFAULT_FOLDS,
            cv_seed: 0,
            outliers: OutlierMode::Report,
            outlier_threshold: crate::identify::checks::outliers::OUTLIER_THRESHOLD,
            diagnostics: true,
            approach: ApproachMode::Auto,
        }
    }
}

impl CalibrateOptions {
    /// The significance rule of a fixed code: `k = 0` with `Select::Rank`
    /// (every numerically identifiable parameter), else `significance`.
    pub fn supported_significance(&self) -> Significance {
        match self.select {
            Select::Rank => Significance {
                k: 0.0,
                ..self.significance
            },
            _ => self.significance,
        }
    }
}

/// Where a calibration's data came from: the report and its messages name
/// it (kept apart from the [`CalibrateOptions`], which say how to
/// calibrate, not what).
#[derive(Debug, Clone)]
pub struct DataOrigin {
    /// Name of the identification data (the report's `data`, outlier
    /// listings, step messages).
    pub source: String,
    /// Where the verification observations came from, in order: runs of
    /// (count, file name); observations beyond them are from `source`.
    pub verify_files: Vec<(usize, String)>,
    /// Units of the data files: warnings quote joint values in them.
    pub units: crate::units::Units,
}

impl Default for DataOrigin {
    fn default() -> Self {
        DataOrigin {
            source: "data".into(),
            verify_files: Vec::new(),
            units: crate::units::Units::default(),
        }
    }
}
