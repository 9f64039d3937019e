//! Input and output: measurement CSV files, reports, calibrated descriptions.

pub mod calibration_yaml;
pub mod count;
pub mod dataset_csv;
pub mod measurements;
pub mod output_lock;
pub mod output_set;
pub mod plots;
pub mod report;
pub mod sessions_report;
pub mod table;
pub mod urdf_patch;
pub mod verify_report;
