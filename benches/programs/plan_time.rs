//! Times the pose planning of a scenario (both candidate pools and the
//! D-optimal selection), the fixed cost of every run, study, campaign cell
//! and shard: `cargo run --release --example plan_time -- SCENARIO [RUNS]`.
//! Prints each run's wall time (pools, selection, total) and the medians,
//! and checks that every run planned the same poses. With
//! `CALBENCH_PLAN_CACHE=DIR` the selection goes through the plan cache there
//! (the first run fills it, the others read it).

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: plan_time SCENARIO [RUNS]")?;
    let runs: usize = args.next().map_or(Ok(5), |r| r.parse())?;
    if runs == 0 {
        return Err("RUNS must be at least 1".into());
    }
    let sc = calbench::scenario::load(std::path::Path::new(&path))?;
    if std::env::var_os("CALBENCH_PLAN_CACHE").is_some() {
        calbench::plan::cache::enable(calbench::plan::cache::dir_from_env(|k| {
            std::env::var(k).ok()
        }));
    }
    let mut times: [Vec<f64>; 3] = Default::default();
    let mut first = None;
    for k in 0..runs {
        let t0 = std::time::Instant::now();
        let pools = calbench::plan::sets::pools(&sc)?;
        let t1 = std::time::Instant::now();
        let (poses, _) = calbench::plan::sets::plan_from(&sc, &pools)?;
        let t2 = std::time::Instant::now();
        let split = [t1 - t0, t2 - t1, t2 - t0].map(|d| d.as_secs_f64());
        println!(
            "run {k}: pools {:.3} s, selection {:.3} s, total {:.3} s",
            split[0], split[1], split[2]
        );
        for (t, s) in times.iter_mut().zip(split) {
            t.push(s);
        }
        match &first {
            None => first = Some(poses),
            Some(p) if *p != poses => return Err("the plans differ between runs".into()),
            Some(_) => {}
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let [a, b, c] = &mut times;
    if let Some(p) = &first {
        use sha2::Digest;
        let text = serde_json::to_string(p)?;
        let digest = sha2::Sha256::digest(text.as_bytes());
        let hex: String = digest.iter().take(8).map(|b| format!("{b:02x}")).collect();
        println!("plan sha256 {hex}…, O1 {:.6e}", p.o1);
    }
    println!(
        "median of {runs}: pools {:.3} s, selection {:.3} s, total {:.3} s ({} threads)",
        median(a),
        median(b),
        median(c),
        rayon::current_num_threads()
    );
    Ok(())
}
