//! The identification report (the `report.json` schema, documented in docs/reference/outputs.md).

use crate::identify::checks::diagnostics::Diagnostics;
use crate::identify::checks::outliers::Outlier;
use crate::identify::checks::warnings::Warning;
use crate::identify::model_choice::cross_validation::Selection;
use crate::identify::solve::gauss_newton::Termination;
use crate::identify::stats::ErrorStats;
use serde::Serialize;

/// One parameter of the report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ParamReport {
    /// Stable name.
    pub name: String,
    /// Group name.
    pub group: String,
    /// Nominal value (SI: m, rad). Base entries are corrections of
    /// `base_frame`'s registration and have nominal 0.
    pub nominal: f64,
    /// Value after identification (SI).
    pub value: f64,
    /// Standard deviation (SI), for identified parameters.
    pub std: Option<f64>,
    /// Whether the parameter was identified.
    pub identified: bool,
    /// Model-based scale (SI change per µm of TCP effect).
    pub scale: f64,
    /// `(value − nominal) / std`; null when not identified.
    pub t: Option<f64>,
    /// Why a selected parameter was not identified: `numerical` (the rank
    /// analysis), `not_significant` (the significance rule), or null.
    pub dropped: Option<&'static str>,
}

/// A strongly correlated pair of identified parameters.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Correlation {
    /// First parameter.
    pub a: String,
    /// Second parameter.
    pub b: String,
    /// Correlation coefficient.
    pub r: f64,
}

/// Statistics of the identification residuals.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResidualReport {
    /// Poses used.
    pub poses: usize,
    /// Measured points used.
    pub points: usize,
    /// RMS error norm (mm).
    pub rms_mm: f64,
    /// Mean error norm (mm).
    pub mean_mm: f64,
    /// Largest error norm (mm).
    pub max_mm: f64,
    /// Standard deviation of the error norms (mm).
    pub std_mm: f64,
    /// 95th percentile (mm).
    pub p95_mm: f64,
    /// Estimated measurement noise per coordinate, `‖r‖ / √(m − k)` (mm).
    pub sigma_mm: f64,
    /// Before identification (base and tool points fitted only).
    pub before: ErrorStats,
}

impl ResidualReport {
    /// The report of `poses` poses with statistics `s` after identification,
    /// noise `sigma_mm` and the statistics `before` it.
    pub fn new(poses: usize, s: &ErrorStats, sigma_mm: f64, before: ErrorStats) -> Self {
        ResidualReport {
            poses,
            points: s.points,
            rms_mm: s.rms_mm,
            mean_mm: s.mean_mm,
            max_mm: s.max_mm,
            std_mm: s.std_mm,
            p95_mm: s.p95_mm,
            sigma_mm,
            before,
        }
    }
}

/// Verification statistics before and after calibration.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct VerificationReport {
    /// Nominal model with only the base frame and tool points fitted.
    pub before: ErrorStats,
    /// Calibrated model.
    pub after: ErrorStats,
}

/// Timing of the run.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Timing {
    /// Registration plus identification, milliseconds (the sum of the next
    /// three).
    pub identify_ms: f64,
    /// Registration: Kabsch start and the Gauss–Newton fit of the base frame
    /// and the measured points (the before model), ms.
    pub registration_ms: f64,
    /// The identification's rank analysis: first Jacobian and HFTI, ms.
    pub rank_analysis_ms: f64,
    /// The identification's iterations and significance refits, ms.
    pub iterations_ms: f64,
    /// After the fit: covariance, SVD condition number, verification and
    /// identification statistics, warnings and residual diagnostics, ms.
    pub statistics_ms: f64,
    /// Model selection by cross-validation (ms; 0 unless `cv`).
    pub selection_ms: f64,
    /// Outlier analysis and refits (ms).
    pub outliers_ms: f64,
}

/// The base frame (robot frame in the measuring frame) after calibration.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BaseFrame {
    /// Translation (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy: [f64; 3],
}

impl BaseFrame {
    /// The translation and roll-pitch-yaw of `frame`.
    pub fn of(frame: &crate::model::transform::Frame) -> Self {
        Self {
            xyz: frame.origin.coords.into(),
            rpy: frame.rpy(),
        }
    }
}

/// One entry of the rank analysis.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RankEntry {
    /// Parameter, in pivot order.
    pub name: String,
    /// `|R_jj|` of the pivoted QR of the scaled Jacobian.
    pub r_diag: f64,
}

/// The identification report.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Report {
    /// calbench version.
    pub version: String,
    /// Robot name.
    pub robot: String,
    /// The identification data's name (its file, or what the rows came
    /// from).
    pub data: String,
    /// Table code of the identified groups (e.g. `00001`).
    pub code: String,
    /// Names of the identified groups.
    pub groups: Vec<String>,
    /// Every parameter.
    pub parameters: Vec<ParamReport>,
    /// Pseudo-rank of the scaled Jacobian of the free parameters.
    pub rank: usize,
    /// Free parameters found unidentifiable (kept at their start values).
    pub unidentifiable: Vec<String>,
    /// Condition number of the scaled Jacobian of the identified parameters.
    pub condition_number: f64,
    /// Pseudo-rank tolerance used.
    pub rank_tolerance: f64,
    /// Rank analysis spectrum in pivot order.
    pub rank_spectrum: Vec<RankEntry>,
    /// Why the iteration stopped.
    pub termination: Termination,
    /// Whether the termination means convergence.
    pub converged: bool,
    /// Gauss–Newton iterations.
    pub iterations: usize,
    /// Pairs of identified parameters with |correlation| above 0.95.
    pub correlations: Vec<Correlation>,
    /// Identification residual statistics.
    pub identification: ResidualReport,
    /// Verification statistics, if verification poses were given.
    pub verification: Option<VerificationReport>,
    /// The identified robot frame in the measuring frame.
    pub base_frame: BaseFrame,
    /// Timing.
    pub timing: Timing,
    /// Warnings (e.g. a joint form that should be switched at the identified values).
    pub warnings: Vec<Warning>,
    /// Noise per measured coordinate used by the significance rule and the
    /// standard deviations (mm): estimated, or given by `--sigma-mm`.
    pub sigma_hat_mm: f64,
    /// Whether `sigma_hat_mm` was estimated from the residuals.
    pub sigma_estimated: bool,
    /// The significance factor `k` of the final model (0: numerical rank).
    pub significance: f64,
    /// How the model was chosen.
    pub selection: Selection,
    /// Which joints got an approach-direction (lost-motion) term, and why.
    pub approach: crate::identify::model_choice::approach::ApproachSelection,
    /// The prior's weight and the determined parameters, with `--select map`.
    pub map: Option<crate::identify::model_choice::map::MapSummary>,
    /// The most likely step inside the identification file and whether it
    /// is one (`None` with too few poses).
    pub step: Option<crate::identify::checks::step::StepTest>,
    /// Flagged measured points (studentized residual above the threshold).
    pub outliers: Vec<Outlier>,
    /// Studentized-residual threshold of the outlier analysis.
    pub outlier_threshold: f64,
    /// Residual diagnostics (previous-move effect, joint trends).
    pub diagnostics: Diagnostics,
    /// Notes of the model generation (e.g. beams along rotary axes).
    pub model_notes: Vec<String>,
    /// For every joint whose backlash is identified: how many identification
    /// poses had a load below the threshold, so that the sign of the load is
    /// undefined and the pose does not inform that joint's backlash.
    pub backlash_excluded: Vec<BacklashExclusion>,
    /// Whether the calibrated model is purely kinematic (then
    /// `calibrated.urdf` is written).
    pub purely_kinematic: bool,
    /// Per joint, the range of its values over the identification and
    /// verification poses (SI: rad, m): the workspace the data cover
    /// (`bench init --truth-from` plans in it).
    pub joint_ranges: Vec<JointRange>,
}

/// The range of one joint's values in the data.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct JointRange {
    /// Joint name.
    pub joint: String,
    /// Smallest value (rad, m).
    pub min: f64,
    /// Largest value (rad, m).
    pub max: f64,
}

/// The joints' ranges over `obs` (motor values as the data give them).
pub fn joint_ranges(
    names: &[String],
    obs: &[&[crate::identify::solve::problem::Observation]],
) -> Vec<JointRange> {
    names
        .iter()
        .enumerate()
        .map(|(j, n)| {
            let vals = obs
                .iter()
                .flat_map(|o| o.iter())
                .filter_map(|o| o.q.get(j).copied());
            let (min, max) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            JointRange {
                joint: n.clone(),
                min,
                max,
            }
        })
        .collect()
}

/// Poses excluded from one joint's backlash identification.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BacklashExclusion {
    /// Joint name.
    pub joint: String,
    /// Identification poses with `|F| <` threshold.
    pub poses: usize,
}
