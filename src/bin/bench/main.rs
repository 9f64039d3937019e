//! `bench`: the calbench command line.

use clap::{Parser, Subcommand};

/// `println!` that ends the process quietly when stdout is a closed pipe
/// (`bench calibrate … | head`), with the status a shell gives a process
/// killed by SIGPIPE (141), as Unix tools do; any other write error is one
/// line on stderr and status 1.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($t)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(141);
            }
            say!("error: writing to stdout: {e}");
            std::process::exit(1);
        }
    }};
}

/// `eprintln!` that never panics: a message that cannot be written to
/// stderr (a full disk, a closed pipe) is dropped, so the exit status stays
/// the command's own.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($t)*);
    }};
}

mod calibrate;
mod calibrate_summary;
mod check;
mod common;
mod describe;
mod init;
mod merge;
mod plan;
mod run;
mod run_summary;
mod simulate;
mod study;
mod verify;

/// calbench: a virtual robot calibration bench (Duelen & Schröer, 1991).
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a bench scenario: Monte-Carlo true robots, pose selection,
    /// identification of every code, verification, off-line compensation;
    /// writes the accuracy table, summary.json and histograms.
    Run(run::RunArgs),
    /// Study a scenario before measuring: identifiability of every code, the
    /// pose count and measuring noise needed, and the parameter-spread
    /// diagnosis of unmodelled or stochastic errors.
    Study(study::StudyArgs),
    /// Calibrate a robot on measured data: identify, verify, write a report and
    /// the calibrated robot description.
    Calibrate(Box<calibrate::CalibrateArgs>),
    /// Verify a calibrated robot on new data (another day): base frame and
    /// measured points re-registered, nothing else fitted; the calibrated and
    /// nominal errors and the drift test of every joint's zero offset.
    Verify(verify::VerifyArgs),
    /// Write the polygon-model TOML of a robot description (e.g. of a URDF, to
    /// add masses, gear data and stiffness to it).
    Describe(describe::DescribeArgs),
    /// Write a scenario for a robot description (URDF or TOML) that runs as
    /// written: scenario.toml and robot.toml with every derived value's
    /// source (tool point, link radii, masses, stiffness, tolerances, the
    /// instrument placed around the workspace).
    Init(init::InitArgs),
    /// Simulate a true robot measured by theodolites: writes a `calibrate` CSV.
    Simulate(simulate::SimulateArgs),
    /// Plan the measurement of the real robot: the scenario's poses in a
    /// short, balanced order clear of a margin (poses.csv), and what this
    /// exact plan predicts (plan.md).
    Plan(plan::PlanArgs),
    /// Merge the shards of a run (`bench run --shard I/N`) into the outputs
    /// of the single-process run.
    Merge(merge::MergeArgs),
    /// Compare a run's summary.json with a baseline (a Markdown diff table
    /// on stdout). Exit 0: no cell moved beyond its allowance; 1: a
    /// regression; 2: an error (bad input, a missing or unreadable file, a
    /// baseline of another scenario without --allow-other-scenario).
    Check(check::CheckArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => run::run_bench(a),
        Command::Study(a) => study::run_study(a),
        Command::Calibrate(a) => calibrate::run_calibrate(a),
        Command::Verify(a) => verify::run_verify(a),
        Command::Describe(a) => describe::run_describe(a),
        Command::Init(a) => init::run_init(a),
        Command::Simulate(a) => simulate::run_simulate(a),
        Command::Plan(a) => plan::run_plan(a),
        Command::Merge(a) => merge::run_merge(a),
        // Exit 1 is a regression; an error is 2, so that CI can tell them apart.
        Command::Check(a) => match check::run_check(a) {
            Ok(true) => Ok(()),
            Ok(false) => std::process::exit(1),
            Err(e) => {
                say!("error: {e:#}");
                std::process::exit(2);
            }
        },
    };
    if let Err(e) = result {
        say!("error: {e:#}");
        std::process::exit(1);
    }
}
