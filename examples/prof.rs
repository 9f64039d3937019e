use calbench::identify::gauss_newton::{GnOptions, identify, LeastSquares};
use calbench::identify::hfti::hfti;
use calbench::identify::problem::KinematicProblem;
use calbench::identify::registration::register;
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::{KinematicModel, describe::load_robot, params::GroupSet};
use std::path::Path;
use std::time::Instant;
fn main() {
    let d = Path::new("../shared/data/kr150_synthetic");
    let poly = load_robot(&d.join("kr150_like.urdf"), None, None).unwrap();
    let m = read_csv(&d.join("six_axis_200.csv"), &poly, Units::default()).unwrap();
    let mut model = KinematicModel::from_polygon(poly);
    let ident = m.of(Split::Ident);
    let mut p = model.params.nominal();
    let n = 200;
    let t = Instant::now();
    for _ in 0..n { let mut pp = p.clone(); let mut mm = model.clone(); register(&mut mm, &mut pp, &ident).unwrap(); }
    println!("register {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
    register(&mut model, &mut p, &ident).unwrap();
    let pb = KinematicProblem { model: &model, obs: &ident };
    let reg = model.params.registration();
    let free = model.params.selected(GroupSet::KINEMATIC);
    let t = Instant::now();
    let mut r = None;
    for _ in 0..n { r = Some(identify(&pb, &p, &reg, &GnOptions::default()).unwrap()); }
    let r = r.unwrap();
    println!("gn reg {:.1} us it {} ev {}", t.elapsed().as_secs_f64() * 1e6 / n as f64, r.iterations, r.evaluations);
    let p2 = r.p.clone();
    let t = Instant::now();
    let mut r = None;
    for _ in 0..n { r = Some(identify(&pb, &p2, &free, &GnOptions::default()).unwrap()); }
    let r = r.unwrap();
    println!("gn full {:.1} us it {} ev {}", t.elapsed().as_secs_f64() * 1e6 / n as f64, r.iterations, r.evaluations);
    let mut jac = faer::Mat::zeros(0,0); let mut res = vec![];
    let t = Instant::now();
    for _ in 0..n { pb.jacobian(&p2, &free, &mut jac, &mut res); }
    println!("jac {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
    let t = Instant::now();
    for _ in 0..n { pb.residuals(&p2, &mut res); }
    println!("res {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
    pb.jacobian(&p2, &free, &mut jac, &mut res);
    let t = Instant::now();
    for _ in 0..n { hfti(jac.as_ref(), &res, 1e-3).unwrap(); }
    println!("hfti {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
}
