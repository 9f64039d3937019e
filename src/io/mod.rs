//! Input and output: measurement CSV files, reports, calibrated descriptions.

pub mod calibration_yaml;
pub mod measurements;
pub mod report;
pub mod urdf_patch;
