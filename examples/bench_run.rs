//! A Monte-Carlo bench run through the front door (`calbench::api::run`):
//! the bundled SCARA scenario with 4 robots into a temporary directory, then
//! its accuracy table read from the returned summary — what `bench run
//! scenarios/scara.toml --robots 4` prints, as data.
//!
//!     cargo run --release --example bench_run

use calbench::api::{self, RunSettings};
use calbench::bench::jobs::Done;
use std::path::Path;

fn main() -> calbench::Result<()> {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/scara.toml");
    let out = std::env::temp_dir().join(format!("calbench_example_{}", std::process::id()));
    let settings = RunSettings {
        robots: Some(4),
        out: Some(out.clone()),
        quiet: true,
        ..RunSettings::default()
    };
    let run = api::run(&[scenario], &settings, &|m| eprintln!("{m}"))?;
    let Done::Run(r) = &run.done[0] else {
        unreachable!("not a shard")
    };
    let s = &r.summary;
    println!(
        "{}: {} robots, uncalibrated mean {:.3} mm",
        s.scenario, s.robots, s.uncalibrated.mean_mm
    );
    for row in &s.rows {
        println!(
            "code {} ({}): mean {:.3} mm, p95 {:.3} mm",
            row.code,
            row.groups.join("+"),
            row.mean_mm,
            row.p95_mm
        );
    }
    println!("outputs in {}", out.display());
    std::fs::remove_dir_all(&out).ok();
    Ok(())
}
