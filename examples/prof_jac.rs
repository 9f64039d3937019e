use calbench::identify::gauss_newton::LeastSquares;
use calbench::identify::problem::KinematicProblem;
use calbench::identify::registration::register;
use calbench::io::measurements::{Split, Units, read_csv};
use calbench::model::{KinematicModel, describe::load_robot, params::GroupSet};
use std::path::Path;
fn main() {
    let d = Path::new("../shared/data/kr150_synthetic");
    let poly = load_robot(&d.join("kr150_like.urdf"), None, None).unwrap();
    let m = read_csv(&d.join("six_axis_200.csv"), &poly, Units::default()).unwrap();
    let mut model = KinematicModel::from_polygon(poly);
    let ident = m.of(Split::Ident);
    let mut p = model.params.nominal();
    register(&mut model, &mut p, &ident).unwrap();
    let pb = KinematicProblem {
        model: &model,
        obs: &ident,
    };
    let free = model.params.selected(GroupSet::KINEMATIC);
    let mut jac = faer::Mat::zeros(0, 0);
    let mut res = vec![];
    for _ in 0..20000 {
        pb.jacobian(&p, &free, &mut jac, &mut res);
    }
}
