use calbench::calibrate::{CalibrateOptions, calibrate};
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::{KinematicModel, describe::load_robot};
use std::path::Path;
fn main() {
    let d = Path::new("../shared/data/kr150_synthetic");
    let poly = load_robot(&d.join("kr150_like.urdf"), None, None).unwrap();
    let m = read_csv(&d.join("six_axis_200.csv"), &poly, Units::default()).unwrap();
    let model = KinematicModel::from_polygon(poly);
    for p in &model.params.params {
        print!("{}={:.4} ", p.name, p.nominal);
    }
    println!();
    let c = calibrate(
        model,
        &m.of(Split::Ident),
        &m.of(Split::Verif),
        &CalibrateOptions::default(),
    )
    .unwrap();
    let r = &c.report;
    println!(
        "rank {} unid {:?} cond {:.1} term {:?} it {}",
        r.rank, r.unidentifiable, r.condition_number, r.termination, r.iterations
    );
    for e in &r.rank_spectrum {
        print!("{}:{:.3e} ", e.name, e.r_diag);
    }
    println!();
    println!("{:?}", r.identification);
    println!("{:?}", r.verification);
    println!("{:?}", r.timing);
}
