use calbench::identify::gauss_newton::{GnOptions, LeastSquares, identify};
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
    for _ in 0..n {
        let mut pp = p.clone();
        let mut mm = model.clone();
        register(&mut mm, &mut pp, &ident).unwrap();
    }
    println!(
        "register {:.1} us",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    register(&mut model, &mut p, &ident).unwrap();
    let pb = KinematicProblem {
        model: &model,
        obs: &ident,
    };
    let reg = model.params.registration();
    let free = model.params.selected(GroupSet::KINEMATIC);
    let t = Instant::now();
    let mut r = None;
    for _ in 0..n {
        r = Some(identify(&pb, &p, &reg, &GnOptions::default()).unwrap());
    }
    let r = r.unwrap();
    println!(
        "gn reg {:.1} us it {} ev {}",
        t.elapsed().as_secs_f64() * 1e6 / n as f64,
        r.iterations,
        r.evaluations
    );
    let p2 = r.p.clone();
    let t = Instant::now();
    let mut r = None;
    for _ in 0..n {
        r = Some(identify(&pb, &p2, &free, &GnOptions::default()).unwrap());
    }
    let r = r.unwrap();
    println!(
        "gn full {:.1} us it {} ev {}",
        t.elapsed().as_secs_f64() * 1e6 / n as f64,
        r.iterations,
        r.evaluations
    );
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = vec![];
    let t = Instant::now();
    for _ in 0..n {
        pb.jacobian(&p2, &free, &mut jac, &mut res);
    }
    println!("jac {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
    let t = Instant::now();
    for _ in 0..n {
        pb.residuals(&p2, &mut res);
    }
    println!("res {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
    pb.jacobian(&p2, &free, &mut jac, &mut res);
    let t = Instant::now();
    for _ in 0..n {
        hfti(jac.as_ref(), &res, 1e-3).unwrap();
    }
    println!("hfti {:.1} us", t.elapsed().as_secs_f64() * 1e6 / n as f64);
    let t = Instant::now();
    for _ in 0..n {
        calbench::identify::hfti::hfti_direct(jac.as_ref(), &res, 1e-3).unwrap();
    }
    println!(
        "hfti direct {:.1} us",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let j2 = faer::Mat::<f64>::from_fn(jac.nrows(), 27, |i, j| jac[(i, j)]);
    let t = Instant::now();
    for _ in 0..n {
        calbench::identify::hfti::hfti(j2.as_ref(), &res, 1e-3).unwrap();
    }
    println!(
        "hfti 27 cols {:.1} us",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let j3 = faer::Mat::<f64>::from_fn(jac.nrows(), 30, |i, j| {
        ((i * 31 + j * 17) as f64 * 0.37).sin()
    });
    let t = Instant::now();
    for _ in 0..n {
        calbench::identify::hfti::hfti(j3.as_ref(), &res, 1e-3).unwrap();
    }
    println!(
        "hfti synthetic {:.1} us",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let j4 = faer::Mat::<f64>::from_fn(jac.nrows(), 30, |i, j| {
        jac[(i, j)] + 1e-2 * ((i * 31 + j * 17) as f64 * 0.37).sin()
    });
    let t = Instant::now();
    for _ in 0..n {
        calbench::identify::hfti::hfti(j4.as_ref(), &res, 1e-3).unwrap();
    }
    println!(
        "hfti real+noise {:.1} us",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    #[allow(deprecated)]
    unsafe {
        std::arch::x86_64::_mm_setcsr(std::arch::x86_64::_mm_getcsr() | 0x8040);
    }
    let t = Instant::now();
    for _ in 0..n {
        calbench::identify::hfti::hfti(jac.as_ref(), &res, 1e-3).unwrap();
    }
    println!(
        "hfti real FTZ {:.1} us",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
    let mut mx = 0.0f64;
    let mut mn = f64::INFINITY;
    let mut zeros = 0;
    for j in 0..30 {
        for i in 0..jac.nrows() {
            let v = jac[(i, j)].abs();
            if v == 0.0 {
                zeros += 1
            } else {
                mn = mn.min(v);
                mx = mx.max(v);
            }
        }
    }
    println!("min {mn:e} max {mx:e} zeros {zeros}");
}
#[allow(dead_code)]
fn unused() {}
