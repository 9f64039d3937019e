//! Generates `scenarios/data/six_axis_demo.csv`: measurements of a "true" robot
//! drawn from `scenarios/robots/six_axis_kinematic.toml` with manufacturing
//! tolerances (lengths N(0, 0.5 mm), angles and joint offsets N(0, 0.05°)),
//! seen from a measuring frame 2.6 m away turned 35°, with N(0, 20 µm)
//! measurement noise per coordinate and a few unmeasured reflectors. 200
//! identification and 100 verification poses. Deterministic (ChaCha8, seed 1991).
//!
//! `cargo run --release --example make_demo_data`

use calbench::model::KinematicModel;
use calbench::model::params::Quantity;
use calbench::model::robot_toml::load_robot;
use calbench::model::transform::Frame;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::fmt::Write;
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let poly = load_robot(
        Path::new("scenarios/robots/six_axis_kinematic.toml"),
        None,
        None,
    )?;
    let mut truth = KinematicModel::from_polygon(poly);
    truth.chain.base_pre = Frame::from_xyz_rpy([2.6, -0.4, 0.1], [0.0, 0.0, 35f64.to_radians()]);
    let mut rng = ChaCha8Rng::seed_from_u64(1991);
    let mut p = truth.params.nominal();
    for (v, q) in p.iter_mut().zip(&truth.params.params) {
        let s = match q.quantity {
            Quantity::Length => 0.5e-3,
            Quantity::Angle => 0.05f64.to_radians(),
        };
        *v += Normal::new(0.0, s)?.sample(&mut rng);
    }
    let noise = Normal::new(0.0, 20e-6)?;
    let mut s = String::from("j1,j2,j3,j4,j5,j6,x1,y1,z1,x2,y2,z2,split\n");
    for i in 0..300 {
        let q: Vec<f64> = truth
            .chain
            .joints
            .iter()
            .map(|j| {
                let [lo, hi] = j.limits.unwrap_or([-3.0, 3.0]);
                rng.random_range(lo..hi)
            })
            .collect();
        for v in &q {
            write!(s, "{v:.9},")?;
        }
        for k in 0..2 {
            if rng.random_range(0.0..1.0) < 0.03 {
                s.push_str(",,,");
                continue;
            }
            let x = truth.chain.point(&p, &q, k);
            for c in [x.x, x.y, x.z] {
                write!(s, "{:.7},", c + noise.sample(&mut rng))?;
            }
        }
        s.push_str(if i < 200 { "ident\n" } else { "verif\n" });
    }
    std::fs::write("scenarios/data/six_axis_demo.csv", s)?;
    println!("wrote scenarios/data/six_axis_demo.csv");
    Ok(())
}
