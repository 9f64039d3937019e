//! The parameter-spread diagnosis alone (`bench study`'s §5.2 part) of a
//! scenario's robot 0: `cargo run --release --example spread -- scenarios/six_axis.toml [--no-friction]`
fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .map_or("scenarios/six_axis.toml", |s| s.as_str());
    let mut sc = calbench::scenario::load(std::path::Path::new(path))?;
    if args.iter().any(|a| a == "--no-friction") {
        sc.cell.tolerances.friction.clear();
    }
    let poses = calbench::plan::sets::plan(&sc)?;
    let s = calbench::study::spread::diagnose(&sc, &poses, 0)?;
    for j in &s.joints {
        println!(
            "{}: offsets across campaigns {:.3} mm, all parameters {:.3} mm, codes {:.3} mm{}",
            j.joint,
            j.campaigns_mm,
            j.parameters_mm,
            j.codes_mm,
            if j.flagged { "  FLAGGED" } else { "" }
        );
    }
    Ok(())
}
