//! The measurement order of `plan::route` on the bundled scenarios'
//! planned identification poses: travel time of today's visiting order
//! (nearest neighbour in joint distance from the zero pose), of nearest
//! neighbour in travel time, of 2-opt + Or-opt after it, and after the via
//! rows that balance the approach directions (≥ 40 % of each joint's poses
//! from each side); equal joint speeds (1 rad/s, 1 m/s) where the
//! description gives none.
//!
//!     cargo run --release --example plan_route -- scenarios/six_axis.toml scenarios/scara.toml

use calbench::plan::route::{
    Row, approach_counts, balanced, improve, nearest_neighbour, path_time, travel_time,
};
use std::path::PathBuf;

fn main() -> calbench::Result<()> {
    for file in std::env::args().skip(1).map(PathBuf::from) {
        let sc = calbench::scenario::load(&file)?;
        let model = &sc.model;
        let sets = calbench::plan::sets::plan(&sc)?;
        let poses: Vec<Vec<f64>> = sets
            .identification
            .iter()
            .map(|h| model.nominal_joint_values(h))
            .collect();
        let n = model.chain.dof();
        let start = vec![0.0; n];
        let speeds: Vec<f64> = model
            .polygon
            .joints
            .iter()
            .map(|j| j.drive.map_or(1.0, |d| d[1]))
            .collect();
        let given: Vec<usize> = (0..poses.len()).collect();
        let nn = nearest_neighbour(&start, &poses, &speeds);
        let better = improve(&start, &poses, nn.clone(), &speeds, 50);
        let kinds: Vec<_> = model.polygon.joints.iter().map(|j| j.kind).collect();
        let limits: Vec<_> = model.polygon.joints.iter().map(|j| j.limits).collect();
        let before: Vec<Row> = better
            .iter()
            .map(|&i| Row {
                q: poses[i].clone(),
                pose: Some(i),
            })
            .collect();
        let rows = balanced(
            &start,
            &poses,
            &better,
            &kinds,
            &limits,
            &speeds,
            &|_, _, _| true,
        );
        let rq: Vec<&[f64]> = rows.iter().map(|r| &r.q[..]).collect();
        let t = |o: &[usize]| path_time(&start, &poses, o, &speeds);
        let tv = travel_time(&start, &rq, &speeds);
        println!(
            "{}: {} poses; travel today {:.1} s, nearest neighbour {:.1} s, improved {:.1} s ({:+.1} % of nearest neighbour), balanced {:.1} s with {} vias",
            sc.name,
            poses.len(),
            t(&given),
            t(&nn),
            t(&better),
            100.0 * (t(&better) / t(&nn) - 1.0),
            tv,
            rows.len() - poses.len()
        );
        let show = |r: &[Row]| -> String {
            approach_counts(&start, r)
                .iter()
                .map(|(u, d)| format!("{u}/{d}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "  up/down per joint: improved {}; balanced {}",
            show(&before),
            show(&rows)
        );
    }
    Ok(())
}
