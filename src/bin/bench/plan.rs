//! `bench plan`: the measurement plan to run on the real robot — the
//! scenario's poses in a short, balanced, clear order, and what this exact
//! plan predicts (`calbench::plan::measurement`).

use anyhow::Result;
use calbench::api::plan::{DEFAULT_MARGIN_M, DEFAULT_ROBOTS, plan, plan_command, write_plan};
use calbench::io::measurements::Units;
use calbench::io::output_set::check_writable;
use calbench::plan::measurement::{PlanOptions, RowKind};
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct PlanArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Output directory (poses.csv, plan.md, plan.svg).
    #[arg(long)]
    out: PathBuf,
    /// Identification poses (default: the scenario's `poses.identification`).
    #[arg(long)]
    poses: Option<usize>,
    /// Clearance kept from the link capsules and the floor at every pose and
    /// along every move (m).
    #[arg(long, default_value_t = DEFAULT_MARGIN_M)]
    margin_m: f64,
    /// Simulated robots of the prediction (at least 8).
    #[arg(long, default_value_t = DEFAULT_ROBOTS)]
    robots: usize,
    /// Seconds at each measured pose for the expected measuring time
    /// (default by instrument: theodolites 60, tracker 10, mocap 2).
    #[arg(long)]
    dwell_s: Option<f64>,
    /// Length unit of poses.csv's prismatic joints: m or mm.
    #[arg(long, default_value = "m")]
    length_unit: String,
    /// Angle unit of poses.csv's revolute joints: rad or deg.
    #[arg(long, default_value = "rad")]
    angle_unit: String,
}

pub(crate) fn run_plan(a: &PlanArgs) -> Result<()> {
    let units = Units::parse(&a.length_unit, &a.angle_unit)?;
    if let Some(d) = a.dwell_s
        && !(d.is_finite() && d >= 0.0)
    {
        anyhow::bail!("--dwell-s {d}: seconds ≥ 0");
    }
    check_writable(&a.out, true)?;
    let o = PlanOptions {
        poses: a.poses,
        margin_m: a.margin_m,
        robots: a.robots,
        dwell_s: a.dwell_s,
    };
    let (sc, p) = plan(&a.scenario, &o)?;
    let command = plan_command(&a.scenario, &o);
    write_plan(&sc, &p, units, &command, &a.out)?;
    let measured = p.rows.iter().filter(|r| r.kind == RowKind::Measure).count();
    println!(
        "{}: {measured} identification poses, {} via rows, {} verification poses; travel {:.1} s (nearest neighbour {:.1} s); {} dropped for the {} m margin",
        sc.name,
        p.rows.len() - measured - p.verification,
        p.verification,
        p.travel_ident_s,
        p.travel_nearest_s,
        p.dropped.len(),
        p.margin_m
    );
    for c in &p.codes {
        println!(
            "  {}: predicted {:.4} mm ({:.4}–{:.4}, {} robots)",
            c.code.code(),
            c.mean_mm,
            c.ci95_mm[0],
            c.ci95_mm[1],
            c.robots
        );
    }
    println!("wrote {}", a.out.display());
    Ok(())
}
