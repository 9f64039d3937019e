//! Prints the settle step counts and the time per step of the bundled
//! simulation scenario (a diagnostic for results/PERFORMANCE.md).
//! `cargo run --release --example sim_steps`
use std::time::Instant;
fn main() -> anyhow::Result<()> {
    let l = calbench::simulate::load(std::path::Path::new("scenarios/simulate_six_axis.toml"))?;
    let truth =
        calbench::truth::sampler::sample(&l.nominal, &l.tolerances, &l.settings, l.seed(), 0);
    let mut sim = calbench::truth::sim::SimRobot::new(truth.spec)?;
    let mut total_steps = 0;
    let t = Instant::now();
    for k in 0..10 {
        let h: Vec<f64> = (0..6)
            .map(|j| 0.8 * ((k * 6 + j) as f64 * 1.7).sin())
            .collect();
        let s = sim.move_and_settle(&h, l.move_time)?;
        total_steps += s.steps + (l.move_time / l.settings.dt) as usize;
        println!("pose {k}: settle steps {}", s.steps);
    }
    let el = t.elapsed().as_secs_f64();
    println!(
        "{:.1} ms per pose, {:.1} µs per step",
        el * 100.0,
        el * 1e6 / total_steps as f64
    );
    Ok(())
}
