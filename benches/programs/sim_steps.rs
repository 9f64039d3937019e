//! Prints the settle step counts and the time per step of the bundled
//! scenario, or of the scenario given first (a diagnostic for results/PERFORMANCE.md).
//! `cargo run --release --example sim_steps`
use std::time::Instant;
fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .filter(|a| !a.starts_with("--"))
        .unwrap_or_else(|| "scenarios/six_axis.toml".into());
    let mut l = calbench::scenario::load_cell(std::path::Path::new(&path))?.cell;
    // --rigid: no link compliance; --no-friction: no stick-slip.
    if std::env::args().any(|a| a == "--rigid") {
        l.tolerances.link_ei.clear();
    }
    if std::env::args().any(|a| a == "--no-friction") {
        l.tolerances.friction.clear();
    }
    if std::env::args().any(|a| a == "--no-backlash") {
        l.tolerances.backlash = 0.0;
    }
    // --dt S, --move S and --settle V override the scenario's step, move time and settle speed.
    let args: Vec<String> = std::env::args().collect();
    for w in args.windows(2) {
        match w[0].as_str() {
            "--dt" => l.settings.dt = w[1].parse()?,
            "--move" => l.move_time = w[1].parse()?,
            "--settle" => l.settings.settle_speed = w[1].parse()?,
            _ => {}
        }
    }
    let truth = calbench::truth::sampler::sample(&l.nominal, &l.tolerances, &l.settings, l.seed, 0);
    let mut sim = calbench::truth::sim::SimRobot::new(truth.spec)?;
    let mut total_steps = 0;
    let mut last = Vec::new();
    let t = Instant::now();
    for k in 0..10 {
        let h: Vec<f64> = (0..6)
            .map(|j| 0.8 * ((k * 6 + j) as f64 * 1.7).sin())
            .collect();
        let s = sim.move_and_settle(&h, l.move_time)?;
        total_steps += s.steps + (l.move_time / l.settings.dt) as usize;
        last = s.tools.clone();
    }
    let el = t.elapsed().as_secs_f64();
    let tcp = last.first().copied().unwrap_or_default();
    println!(
        "{:.2} ms per pose, {:.1} µs per step, last TCP [{:.10}, {:.10}, {:.10}]",
        el * 100.0,
        el * 1e6 / total_steps as f64,
        tcp.x,
        tcp.y,
        tcp.z
    );
    Ok(())
}
