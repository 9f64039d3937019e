//! `bench describe`: the polygon-model TOML of a robot description.

use crate::common::RobotArgs;
use anyhow::Result;
use calbench::io::output_set::{check_writable, write_file};
use calbench::model::KinematicModel;
use calbench::model::robot_toml::to_toml_string;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct DescribeArgs {
    #[command(flatten)]
    pub(crate) robot: RobotArgs,
    /// Output TOML file.
    #[arg(long)]
    pub(crate) out: PathBuf,
}

pub(crate) fn run_describe(a: &DescribeArgs) -> Result<()> {
    check_writable(&a.out, false)?;
    let poly = a.robot.load()?;
    let model = KinematicModel::new(poly, &a.robot.robot.display().to_string())?;
    let header = format!(
        "Polygon model of {} (calbench {}).\nUnits: m, rad; joint axes and points at the zero position in the robot frame.",
        a.robot.robot.display(),
        env!("CARGO_PKG_VERSION")
    );
    let text = to_toml_string(&model.polygon, &header);
    write_file(&a.out, &text)?;
    out!(
        "{}: {}, {}, {}; wrote {}",
        model.polygon.name,
        calbench::io::count::count(model.chain.dof(), "joint", "joints"),
        calbench::io::count::count(model.chain.tools.len(), "measured point", "measured points"),
        calbench::io::count::count(model.chain.beams.len(), "beam", "beams"),
        a.out.display()
    );
    for n in &model.notes {
        out!("note: {n}");
    }
    Ok(())
}
