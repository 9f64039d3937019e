//! Input and output: measurement CSV files, reports.
