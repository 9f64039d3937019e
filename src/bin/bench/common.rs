//! Flags and checks shared by several subcommands.

use crate::calibrate::CalibrateArgs;
use anyhow::{Context, Result, bail};
use calbench::model::polygon::PolyTool;
use calbench::model::robot_toml::load_robot;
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
    pub(crate) fn load(&self) -> Result<calbench::model::polygon::Polygon> {
        Ok(load_robot(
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

/// A description with one measured point stands for all the data's points;
/// otherwise the counts must agree.
pub(crate) fn match_points(
    poly: &mut calbench::model::polygon::Polygon,
    points: usize,
    a: &CalibrateArgs,
) -> Result<()> {
    if poly.tools.len() != points {
        if poly.tools.len() == 1 {
            let t = poly.tools[0].clone();
            poly.tools = (1..=points)
                .map(|k| PolyTool {
                    name: format!("point{k}"),
                    point: t.point,
                })
                .collect();
        } else {
            bail!(
                "{}: the robot describes {} measured points (key 'tool'), {} has {} per pose",
                a.robot.robot.display(),
                poly.tools.len(),
                a.data[0].display(),
                points
            );
        }
    }
    Ok(())
}
