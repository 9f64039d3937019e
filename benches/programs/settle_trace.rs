//! How the bench scenario's first true robot settles after a move: the
//! largest generalised speed every 5 steps and which degree of freedom it is
//! (0–5 … the joints and link hinges in the multibody's order).
//! `cargo run --release --example settle_trace -- scenarios/six_axis.toml`
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenarios/six_axis.toml", |s| s.as_str());
    let sc = calbench::scenario::load(std::path::Path::new(path))?;
    let l = &sc.cell;
    let truth = calbench::truth::sampler::sample(&l.nominal, &l.tolerances, &l.settings, l.seed, 0);
    let mut sim = calbench::truth::sim::SimRobot::new(truth.spec)?;
    sim.move_and_settle(&[0.3, -1.0, 0.4, 0.5, 0.6, 0.2], l.move_time)?;
    sim.move_to(&[-0.3, -0.6, 0.9, 0.2, 0.3, 0.1], l.move_time)?;
    for k in 0..300 {
        if k % 5 == 0 {
            let v = sim.speeds();
            let (i, m) = v.iter().enumerate().fold((0, 0.0f64), |a, (i, x)| {
                if x.abs() > a.1 { (i, x.abs()) } else { a }
            });
            let joints: Vec<String> = v.iter().map(|x| format!("{x:9.1e}")).collect();
            println!("step {k:4}: max {m:.2e} (dof {i}) {}", joints.join(" "));
            if m < 1e-9 {
                break;
            }
        }
        sim.step()?;
    }
    Ok(())
}
