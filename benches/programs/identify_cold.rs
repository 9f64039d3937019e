//! Times the identification path of `bench calibrate` on the kr150 dataset
//! in one process — the first call (what a fresh `bench calibrate` pays)
//! and repeated calls — split into registration (Kabsch + base/tool
//! Gauss–Newton) and identification (rank analysis, iterations,
//! significance): `cargo run --release --example identify_cold [RUNS]`.

use calbench::identify::model_choice::significance::{Significance, fit_supported};
use calbench::identify::solve::fit::register_before;
use calbench::identify::solve::gauss_newton::GnOptions;
use calbench::identify::solve::problem::CalibrationProblem;
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::KinematicModel;
use calbench::model::params::GroupSet;
use calbench::model::robot_toml::load_robot;
use std::path::PathBuf;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::args().nth(1).map_or(Ok(5), |r| r.parse())?;
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/kr150_synthetic");
    let poly = load_robot(&d.join("kr150_like.urdf"), None, None)?;
    let m = read_csv(&d.join("six_axis_200.csv"), &poly, Units::default())?;
    let nominal = KinematicModel::from_polygon(poly);
    let ident = m.of(Split::Ident);
    let (gn, sig) = (GnOptions::default(), Significance::default());
    for k in 0..runs {
        let t0 = Instant::now();
        let (model, before) = register_before(&nominal, &ident, &gn)?;
        let t1 = Instant::now();
        let free = model.params.selected(GroupSet::KINEMATIC);
        let pi = CalibrationProblem::new(&model, &ident);
        let fit = fit_supported(&pi, &before.p, &free, &model.params.params, &gn, &sig)?;
        let t2 = Instant::now();
        println!(
            "call {k}: registration {:.3} ms, identification {:.3} ms (rank {}, {} iterations), total {:.3} ms",
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3,
            fit.gn.rank,
            fit.gn.iterations,
            (t2 - t0).as_secs_f64() * 1e3
        );
    }
    Ok(())
}
