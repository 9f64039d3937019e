//! `bench simulate`: a simulated robot measured by theodolites, as a CSV.

use anyhow::{Result, bail};
use calbench::api;
use calbench::io::output_set::{check_writable, write_file};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct SimulateArgs {
    /// Scenario file (TOML): any bench scenario; `[poses]` and `[identify]`
    /// are not needed.
    pub(crate) scenario: PathBuf,
    /// Identification poses.
    #[arg(long, default_value_t = calbench::api::simulate::DEFAULT_POSES)]
    pub(crate) poses: usize,
    /// Verification poses (rows with split = verif).
    #[arg(long, default_value_t = 0)]
    pub(crate) verify_poses: usize,
    /// Which Monte-Carlo robot of the seed to simulate (robot r of `bench
    /// run`).
    #[arg(long, default_value_t = 0)]
    pub(crate) robot_index: u64,
    /// Old spelling of --robot-index (refused: --robot names a description
    /// file elsewhere).
    #[arg(long = "robot", hide = true)]
    pub(crate) old_robot: Option<String>,
    /// Old spelling of --verify-poses (refused: --verify names a CSV file
    /// elsewhere).
    #[arg(long = "verif", hide = true)]
    pub(crate) old_verif: Option<String>,
    /// Measuring session (1-based): the same robot, the instrument set up
    /// anew, other poses and noise (for `bench calibrate --data` per session).
    #[arg(long, default_value_t = 1)]
    pub(crate) session: u32,
    /// Seed (default: the scenario's `seed`).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Measure exactly this plan (`bench plan`'s poses.csv): its rows in
    /// order, via rows moved through, measure rows identification, verify
    /// rows verification (--poses and --verify-poses do not apply).
    #[arg(long)]
    pub(crate) poses_from: Option<PathBuf>,
    /// Length unit of --poses-from's prismatic joints: m or mm.
    #[arg(long, default_value = "m")]
    pub(crate) length_unit: String,
    /// Angle unit of --poses-from's revolute joints: rad or deg.
    #[arg(long, default_value = "rad")]
    pub(crate) angle_unit: String,
    /// Output CSV.
    #[arg(long)]
    pub(crate) out: PathBuf,
}

pub(crate) fn run_simulate(a: &SimulateArgs) -> Result<()> {
    if let Some(v) = &a.old_robot {
        bail!(
            "--robot {v}: simulate's robot is --robot-index {v} (--robot names a description file in calibrate and describe)"
        );
    }
    if let Some(v) = &a.old_verif {
        bail!(
            "--verif {v}: the verification pose count is --verify-poses {v} (--verify names a CSV file in calibrate and verify)"
        );
    }
    check_writable(&a.out, false)?;
    let d = match &a.poses_from {
        Some(plan) => {
            if a.session != 1 {
                bail!("--session with --poses-from: a plan is measured in one session");
            }
            let units = calbench::io::measurements::Units::parse(&a.length_unit, &a.angle_unit)?;
            api::simulate::simulate_plan(&a.scenario, plan, units, a.robot_index, a.seed)?
        }
        None => api::simulate(
            &a.scenario,
            a.poses,
            a.verify_poses,
            a.robot_index,
            a.session,
            a.seed,
        )?,
    };
    for m in &d.dropped {
        say!("warning: {m}: not used as a measurement");
    }
    let written = d.csv.lines().count() - 1;
    write_file(&a.out, &d.csv)?;
    out!(
        "{} (robot {}, seed {}): {} poses measured ({} dropped); wrote {}",
        a.scenario.display(),
        a.robot_index,
        d.seed,
        written,
        d.dropped.len(),
        a.out.display()
    );
    Ok(())
}
