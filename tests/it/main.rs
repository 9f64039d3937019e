//! The integration tests: one test binary, a module per theme, the shared
//! helpers and fixtures in `common`.

mod abb_irb120;
mod bench;
mod campaign;
mod cli_errors;
mod committed;
mod common;
mod docs;
mod examples;
mod faults;
mod identification;
mod init;
mod kr150;
mod layers;
mod measurement_plan;
mod nongeometric;
mod plan_cache;
mod python;
mod shards;
mod simulate;
mod slurm;
mod study;
mod tiago;
mod urdf_patch;
mod verify;
