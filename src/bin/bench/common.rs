//! Flags and checks shared by several subcommands.

use anyhow::{Context, Result, bail};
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

impl RobotArgs {
    pub(crate) fn load(&self) -> Result<calbench::api::Robot> {
        Ok(calbench::api::Robot::load(
            &self.robot,
            self.root.as_deref(),
            self.tip.as_deref(),
        )?)
    }
}

/// `--points 1,3`: the 0-based indices of the chosen points, each within
/// the file's `count`.
pub(crate) fn point_selection(s: &str, count: usize, file: &str) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    for t in s.split(',').map(str::trim) {
        let k: usize =
            t.parse().ok().filter(|&k| k >= 1).with_context(|| {
                format!("--points '{s}': '{t}' is not a point number (1, 2, …)")
            })?;
        if k > count {
            bail!("--points '{s}': {file} has {count} measured points per pose, no point {k}");
        }
        if v.contains(&(k - 1)) {
            bail!("--points '{s}': point {k} is given twice");
        }
        v.push(k - 1);
    }
    Ok(v)
}
