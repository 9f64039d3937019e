//! Repeatability of the simulated robot of a bench scenario: the pose P is
//! approached alternately from two other poses A and B; prints the TCP at P
//! each time (a diagnostic of stick-slip and backlash history dependence).
//! `cargo run --release --example repeat -- scenarios/six_axis.toml [--no-friction] [--no-backlash]`
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenarios/six_axis.toml", |s| s.as_str());
    let mut sc = calbench::scenario::load(std::path::Path::new(path))?;
    let l = &mut sc.cell;
    if args.iter().any(|a| a == "--no-friction") {
        l.tolerances.friction.clear();
    }
    if args.iter().any(|a| a == "--no-backlash") {
        l.tolerances.backlash = 0.0;
    }
    let truth = calbench::truth::sampler::sample(&l.nominal, &l.tolerances, &l.settings, l.seed, 0);
    let mut sim = calbench::truth::sim::SimRobot::new(truth.spec)?;
    let p = [0.3, -1.0, 0.4, 0.5, 0.6, 0.2];
    let a = [-0.3, -0.6, 0.9, 0.2, 0.3, 0.1];
    let b = [0.6, -1.4, 0.1, 0.7, 0.9, 0.4];
    let mut first = None;
    for k in 0..8 {
        let from = if k % 2 == 0 { a } else { b };
        sim.move_and_settle(&from, l.move_time)?;
        let s = sim.move_and_settle(&p, l.move_time)?;
        let x = s.tools[0];
        let f = *first.get_or_insert(x);
        println!(
            "from {}: TCP moved {:8.4} mm from the first visit, q2 {:.7}, steps {}",
            if k % 2 == 0 { "A" } else { "B" },
            (x - f).norm() * 1e3,
            s.q[1],
            s.steps
        );
    }
    Ok(())
}
