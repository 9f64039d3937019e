//! Input and output: measurement CSV files, reports, calibrated descriptions.

pub mod measurements;
pub mod report;
