//! Rendering: every table (Markdown and CSV through [`table::Table`]), plot,
//! histogram and output description the bench writes — the calibration's
//! output set (`report.md`, `report.json`, `calibrated.urdf`,
//! `calibration.yaml`, …), `bench verify`'s and several sessions' reports,
//! a run's tables and histograms, a campaign's table, `bench check`'s diff
//! and a study's files. The computing modules (`identify`, `bench`,
//! `study`) return data and never import this one.

pub mod calibration;
pub mod calibration_yaml;
pub mod campaign_table;
pub mod check_table;
pub mod failed_calibration;
pub mod histogram;
pub mod init_files;
pub mod plan_figure;
pub mod plan_files;
pub mod plots;
pub mod run_files;
pub mod run_table;
pub mod sessions;
pub mod study_files;
pub mod table;
pub mod urdf_patch;
pub mod verification;
