//! Settle accuracy against cost on a bench scenario's first true robot: 40
//! random motor targets simulated with the scenario's settings and with a
//! reference (the same dt, settle speed 1e-11); prints the time per pose and
//! the largest and mean TCP difference to the reference.
//! `--ref-dt S` runs the reference with its own time step instead.
//! `cargo run --release --example settle_check -- scenarios/six_axis.toml [--settle V] [--dt S] [--move S] [--ref-dt S] [--static V] [--ref-static V] [--no-friction] [--planned] [--each]`
use std::time::Instant;

/// Per pose time (ms), the TCPs, settle steps per pose and the joint positions.
type Run = (f64, Vec<nalgebra::Point3<f64>>, usize, Vec<Vec<f64>>);
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenarios/six_axis.toml", |s| s.as_str());
    let sc = calbench::scenario::load(std::path::Path::new(path))?;
    // --planned: the bench's own planned poses (identification in visiting
    // order, then verification) instead of 40 large random jumps.
    let targets: Vec<Vec<f64>> = if args.iter().any(|a| a == "--planned") {
        let sets = calbench::plan::sets::plan(&sc)?;
        sets.identification
            .iter()
            .chain(&sets.verification)
            .map(|h| sc.cell.quantised(h))
            .collect()
    } else {
        (0..40)
            .map(|k| {
                (0..sc.cell.nominal.joints.len())
                    .map(|j| 0.8 * ((k * 7 + j) as f64 * 1.37).sin())
                    .collect()
            })
            .collect()
    };
    let mut l = sc.cell;
    let mut ref_dt = None;
    let mut ref_static = 0.0;
    // --no-friction: the truth without stick-slip.
    if args.iter().any(|a| a == "--no-friction") {
        l.tolerances.friction.clear();
    }
    for w in args.windows(2) {
        match w[0].as_str() {
            "--dt" => l.settings.dt = w[1].parse()?,
            "--move" => l.move_time = w[1].parse()?,
            "--settle" => l.settings.settle_speed = w[1].parse()?,
            "--ref-dt" => ref_dt = Some(w[1].parse::<f64>()?),
            "--static" => l.settings.static_below = w[1].parse()?,
            "--ref-static" => ref_static = w[1].parse()?,
            _ => {}
        }
    }
    let run = |settings: &calbench::truth::sampler::SimSettings| -> anyhow::Result<Run> {
        let truth =
            calbench::truth::sampler::sample(&l.nominal, &l.tolerances, settings, l.seed, 0);
        let mut sim = calbench::truth::sim::SimRobot::new(truth.spec)?;
        let t = Instant::now();
        let mut out = Vec::new();
        let mut steps = 0;
        let mut qs = Vec::new();
        for h in &targets {
            let s = sim.move_and_settle(h, l.move_time)?;
            steps += s.steps;
            out.push(s.tools[0]);
            qs.push(s.q);
        }
        Ok((
            t.elapsed().as_secs_f64() * 1e3 / targets.len() as f64,
            out,
            steps / targets.len(),
            qs,
        ))
    };
    let mut reference = l.settings;
    reference.settle_speed = 1e-11;
    reference.static_below = ref_static;
    reference.max_steps = 400_000;
    if let Some(dt) = ref_dt {
        reference.dt = dt;
    }
    let (tr, xr, sr, qr) = run(&reference)?;
    let (t, x, s, q) = run(&l.settings)?;
    let d: Vec<f64> = x.iter().zip(&xr).map(|(a, b)| (a - b).norm()).collect();
    if args.iter().any(|a| a == "--each") {
        for (k, e) in d.iter().enumerate() {
            let dq: Vec<String> = q[k]
                .iter()
                .zip(&qr[k])
                .map(|(a, b)| format!("{:9.1e}", a - b))
                .collect();
            println!("pose {k:2}: {e:.3e} m, joints {}", dq.join(" "));
        }
    }
    println!(
        "settle {:e}: {t:.2} ms/pose ({s} settle steps; reference {tr:.2} ms, {sr} steps); TCP vs reference: max {:.3e} m, mean {:.3e} m",
        l.settings.settle_speed,
        d.iter().cloned().fold(0.0, f64::max),
        d.iter().sum::<f64>() / d.len() as f64
    );
    Ok(())
}
