//! Flags and checks shared by several subcommands.

use anyhow::Result;
use std::path::PathBuf;

/// Worker threads ([`calbench::api::run::threads`]), the warning on stderr.
pub(crate) fn threads(requested: Option<usize>) -> Result<usize> {
    Ok(calbench::api::run::threads(requested, &|m| say!("{m}"))?)
}

/// Turns the plan cache on (from the environment) unless `off`.
pub(crate) fn plan_cache(off: bool) {
    calbench::plan::cache::enable_from_env(!off);
}

/// The robot description arguments shared by the commands.
#[derive(clap::Args)]
pub(crate) struct RobotArgs {
    /// Robot description: a polygon-model TOML or a URDF.
    #[arg(long)]
    pub(crate) robot: PathBuf,
    /// URDF root link of the measured chain (default: the URDF's root).
    #[arg(long)]
    pub(crate) root: Option<String>,
    /// URDF tip link (default: the only leaf of a serial robot).
    #[arg(long)]
    pub(crate) tip: Option<String>,
}
