//! `bench describe`: the polygon-model TOML of a robot description.

use crate::common::RobotArgs;
use anyhow::Result;
use calbench::api::Robot;
use calbench::io::output_set::{check_writable, write_file};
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
    let robot = Robot::load(
        &a.robot.robot,
        a.robot.root.as_deref(),
        a.robot.tip.as_deref(),
    )?;
    write_file(&a.out, &robot.toml_string())?;
    let model = &robot.model;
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
