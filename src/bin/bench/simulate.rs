//! `bench simulate`: a simulated robot measured by theodolites, as a CSV.

use anyhow::Result;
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
    pub(crate) verif: usize,
    /// Which Monte-Carlo robot of the seed to simulate.
    #[arg(long, default_value_t = 0)]
    pub(crate) robot: u64,
    /// Measuring session (1-based): the same robot, the instrument set up
    /// anew, other poses and noise (for `bench calibrate --data` per session).
    #[arg(long, default_value_t = 1)]
    pub(crate) session: u32,
    /// Seed (default: the scenario's `seed`).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Output CSV.
    #[arg(long)]
    pub(crate) out: PathBuf,
}

pub(crate) fn run_simulate(a: &SimulateArgs) -> Result<()> {
    check_writable(&a.out, false)?;
    let d = api::simulate(&a.scenario, a.poses, a.verif, a.robot, a.session, a.seed)?;
    for m in &d.dropped {
        say!("warning: {m}: not used as a measurement");
    }
    let written = d.csv.lines().count() - 1;
    write_file(&a.out, &d.csv)?;
    out!(
        "{} (robot {}, seed {}): {} poses measured ({} dropped); wrote {}",
        a.scenario.display(),
        a.robot,
        d.seed,
        written,
        d.dropped.len(),
        a.out.display()
    );
    Ok(())
}
