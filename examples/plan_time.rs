//! Times the pose planning of a scenario (both candidate pools and the
//! D-optimal selection), the fixed cost of every run, study, campaign cell
//! and shard: `cargo run --release --example plan_time -- SCENARIO [RUNS]`.
//! Prints each run's wall time and the median, and checks that every run
//! planned the same poses.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: plan_time SCENARIO [RUNS]")?;
    let runs: usize = args.next().map_or(Ok(5), |r| r.parse())?;
    let sc = calbench::scenario::load(std::path::Path::new(&path))?;
    let mut times = Vec::new();
    let mut first = None;
    for k in 0..runs {
        let t0 = std::time::Instant::now();
        let poses = calbench::plan::sets::plan(&sc)?;
        let t = t0.elapsed().as_secs_f64();
        println!("run {k}: {t:.3} s");
        times.push(t);
        match &first {
            None => first = Some(poses),
            Some(p) if *p != poses => return Err("the plans differ between runs".into()),
            Some(_) => {}
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "median of {runs}: {:.3} s ({} threads)",
        times[runs / 2],
        rayon::current_num_threads()
    );
    Ok(())
}
