//! `bench plan` as a library call: the measurement plan of a scenario
//! ([`crate::plan::measurement`]) and its files, written all or nothing.

use crate::error::Result;
use crate::io::output_set::commit;
use crate::plan::measurement::{MeasurementPlan, PlanOptions, plan_measurement};
use crate::report::plan_files::{plan_md, poses_csv};
use crate::scenario::Scenario;
use crate::units::Units;
use std::path::Path;

pub use crate::plan::measurement::{DEFAULT_MARGIN_M, DEFAULT_ROBOTS};

/// The files `bench plan` writes.
pub const PLAN_OUTPUTS: [&str; 3] = ["poses.csv", "plan.md", "plan.svg"];

/// The plan of the scenario at `path`.
pub fn plan(path: &Path, o: &PlanOptions) -> Result<(Scenario, MeasurementPlan)> {
    let sc = crate::scenario::load(path)?;
    let p = plan_measurement(&sc, o)?;
    Ok((sc, p))
}

/// The command line `plan.md` names: the same from the command and from
/// Python for the same scenario path and options.
pub fn plan_command(scenario: &Path, o: &PlanOptions) -> String {
    format!(
        "bench plan {}{} --margin-m {} --robots {}{}",
        scenario.display(),
        o.poses.map_or(String::new(), |n| format!(" --poses {n}")),
        o.margin_m,
        o.robots,
        o.dwell_s
            .map_or(String::new(), |d| format!(" --dwell-s {d}"))
    )
}

/// The plan's files (file name → text).
pub fn plan_outputs(
    sc: &Scenario,
    plan: &MeasurementPlan,
    units: Units,
    command: &str,
) -> Result<Vec<(String, String)>> {
    Ok(vec![
        ("poses.csv".into(), poses_csv(sc, plan, units)),
        ("plan.md".into(), plan_md(sc, plan, units, command)),
        (
            "plan.svg".into(),
            crate::report::plan_figure::plan_svg(&sc.name, plan)?,
        ),
    ])
}

/// Writes the plan's files into `dir`, all or nothing.
pub fn write_plan(
    sc: &Scenario,
    plan: &MeasurementPlan,
    units: Units,
    command: &str,
    dir: &Path,
) -> Result<()> {
    commit(dir, &plan_outputs(sc, plan, units, command)?, &PLAN_OUTPUTS)
}
