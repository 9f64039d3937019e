//! `bench study`: identifiability of every code, the pose-count and noise
//! sweeps on reused simulated states, and the parameter-spread diagnosis;
//! `study.json`, a Markdown report with the SVG figures, and CSVs.

use crate::error::Result;
use crate::identify::pipeline::calibrate;
use crate::identify::problem::Observation;
use crate::io::plots::{Series, heat_map, lines};
use crate::io::table::Table;
use crate::plan::sets::{plan_from, pools};
use crate::scenario::Scenario;
use crate::study::data::{RobotStates, simulate_robot, subset};
use crate::study::identifiability::{
    AtRobots, CodeIdentifiability, analyse, at_robots, measuring_sigma_um,
};
use crate::study::spread::{Spread, diagnose};
use crate::study::sweeps::{
    Measured, NoisePoint, PosePoint, measure_robot, noise_sweep, pose_sweep,
};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write;
use std::time::Instant;

/// One code's identifiability.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CodeEntry {
    /// At the nominal model on the scenario's selected poses.
    #[serde(flatten)]
    pub nominal: CodeIdentifiability,
    /// At the parameters identified on the study's robots.
    pub at_robots: AtRobots,
}

/// `study.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Monte-Carlo robots of the sweeps.
    pub robots: usize,
    /// The final code (the scenario's compensation code) of the sweeps.
    pub final_code: String,
    /// Predicted measuring noise per coordinate (µm).
    pub measuring_sigma_um: f64,
    /// Joints flagged by the spread diagnosis.
    pub flagged_joints: Vec<String>,
    /// Smallest D-optimal pose count whose mean verification error is within
    /// the target (null if none).
    pub recommended_poses: Option<usize>,
    /// The target (mm).
    pub target_mm: f64,
    /// Where the target comes from.
    pub target_from: String,
    /// Per code.
    pub codes: Vec<CodeEntry>,
    /// Pose-count sweep.
    pub pose_sweep: Vec<PosePoint>,
    /// Noise sweep.
    pub noise_sweep: Vec<NoisePoint>,
    /// Spread diagnosis.
    pub spread: Spread,
    /// How much of every code's error is the pose plan's (`None`: the pool
    /// holds fewer than two disjoint plans' worth of candidates).
    pub plan_sensitivity: Option<crate::study::plan_sensitivity::PlanSensitivity>,
    /// Wall time (s).
    pub wall_s: f64,
    /// Threads.
    pub threads: usize,
}

/// Every file `bench study` writes into its output directory.
pub const OUTPUTS: [&str; 11] = [
    "study.md",
    "study.json",
    "plan_sensitivity.csv",
    "identifiability.csv",
    "pose_sweep.csv",
    "noise_sweep.csv",
    "spread.csv",
    "pose_sweep.svg",
    "o1_sweep.svg",
    "noise_sweep.svg",
    "correlation.svg",
];

/// Runs the study of `sc` with `robots` robots on `threads` threads.
pub fn study(
    sc: &Scenario,
    robots: usize,
    target_mm: Option<f64>,
    threads: usize,
) -> Result<(Study, Vec<(String, String)>)> {
    let t0 = Instant::now();
    crate::helpers::thread_pool(threads)?.install(|| run(sc, robots, target_mm, threads, t0))
}

fn run(
    sc: &Scenario,
    robots: usize,
    target_mm: Option<f64>,
    threads: usize,
    t0: Instant,
) -> Result<(Study, Vec<(String, String)>)> {
    let pools = pools(sc)?;
    let (poses, chosen) = plan_from(sc, &pools)?;
    // 1. Identifiability at the nominal model.
    let nominal_obs: Vec<Observation> = chosen
        .iter()
        .map(|&i| pools.identification[i].clone())
        .collect();
    let sigma = measuring_sigma_um(sc, &nominal_obs);
    let (nominal, final_corr) = nominal_identifiability(sc, &nominal_obs, sigma)?;
    // 2. The robots' settled states, once.
    let states: Vec<RobotStates> = (0..robots as u64)
        .into_par_iter()
        .map(|r| simulate_robot(sc, &pools, sc.poses.verification, r))
        .collect::<Result<_>>()?;
    let measured: Vec<Measured> = states
        .par_iter()
        .map(|st| measure_robot(sc, st, &sc.cell.campaign(st.index), "study.noise.default"))
        .collect();
    // 3. Identifiability at the identified parameters of each robot.
    let codes = robots_identifiability(sc, &measured, &chosen, nominal, sigma);
    // 4. Sweeps and 5. the spread diagnosis.
    let pose = pose_sweep(sc, &pools, &measured)?;
    let noise = noise_sweep(sc, &states, &chosen);
    let plans = crate::study::plan_sensitivity::plan_sensitivity(sc, &pools, &measured)?;
    let spread = diagnose(sc, &poses, 0)?;
    let (recommended, target, from) = recommend(&pose, target_mm);
    let s = Study {
        scenario: sc.name.clone(),
        seed: sc.cell.seed,
        robots,
        final_code: sc.identify.compensation.code(),
        measuring_sigma_um: sigma,
        flagged_joints: spread.flagged_joints.clone(),
        recommended_poses: recommended,
        target_mm: target,
        target_from: from,
        codes,
        pose_sweep: pose,
        noise_sweep: noise,
        spread,
        plan_sensitivity: plans,
        wall_s: t0.elapsed().as_secs_f64(),
        threads,
    };
    let files = render(sc, &s, &final_corr)?;
    Ok((s, files))
}

/// The correlations of the final code's identified parameters (names,
/// matrix).
type Correlations = (Vec<String>, Vec<Vec<f64>>);

/// Identifiability of every code at the nominal model on the selected poses.
fn nominal_identifiability(
    sc: &Scenario,
    nominal_obs: &[Observation],
    sigma: f64,
) -> Result<(Vec<CodeIdentifiability>, Correlations)> {
    let p_nom = sc.model.params.nominal();
    let mut nominal = Vec::new();
    let mut final_corr = (Vec::new(), Vec::new());
    for &code in &sc.identify.codes {
        let (ci, ids, corr) = analyse(
            &sc.model,
            &p_nom,
            nominal_obs,
            code,
            sc.identify.rank_tolerance,
            sigma,
        )?;
        if code == sc.identify.compensation {
            final_corr = (
                ids.iter()
                    .map(|&i| sc.model.params.params[i].name.clone())
                    .collect(),
                corr,
            );
        }
        nominal.push(ci);
    }
    Ok((nominal, final_corr))
}

/// Identifiability at the identified parameters of each robot, per code.
fn robots_identifiability(
    sc: &Scenario,
    measured: &[Measured],
    chosen: &[usize],
    nominal: Vec<CodeIdentifiability>,
    sigma: f64,
) -> Vec<CodeEntry> {
    sc.identify
        .codes
        .iter()
        .zip(nominal)
        .map(|(&code, nominal)| {
            let per: Vec<CodeIdentifiability> = measured
                .par_iter()
                .filter_map(|m| {
                    let ident = subset(&m.pool, chosen);
                    let opts = sc.calibrate_options(code);
                    let cal = calibrate(sc.model.clone(), &ident, &[], &opts).ok()?;
                    analyse(
                        &cal.model,
                        &cal.p,
                        &cal.ident,
                        code,
                        sc.identify.rank_tolerance,
                        sigma,
                    )
                    .ok()
                    .map(|a| a.0)
                })
                .collect();
            CodeEntry {
                at_robots: at_robots(code, &per),
                nominal,
            }
        })
        .collect()
}

/// The recommended pose count: the smallest D-optimal count whose mean error
/// is within the target (`--target-mm`, else 1.1 × the sweep's best); with
/// the target and where it came from.
fn recommend(pose: &[PosePoint], target_mm: Option<f64>) -> (Option<usize>, f64, String) {
    let dopt: Vec<&PosePoint> = pose.iter().filter(|p| p.selection == "d-optimal").collect();
    let best = dopt
        .iter()
        .map(|p| p.accuracy.mean_mm)
        .fold(f64::INFINITY, f64::min);
    let (target, from) = match target_mm {
        Some(t) => (t, "--target-mm".to_string()),
        None => (
            1.1 * best,
            "1.1 × the smallest mean error of the sweep".to_string(),
        ),
    };
    let recommended = dopt
        .iter()
        .find(|p| p.accuracy.mean_mm <= target)
        .map(|p| p.poses);
    (recommended, target, from)
}

fn render(sc: &Scenario, s: &Study, corr: &Correlations) -> Result<Vec<(String, String)>> {
    let json = crate::helpers::json(s)?;
    let mut files = vec![
        ("study.md".to_string(), markdown(sc, s)),
        ("study.json".to_string(), json),
    ];
    files.extend(csv_files(s));
    files.extend(figures(s, corr)?);
    Ok(files)
}

/// The pose sweep's series of one selection.
fn sweep_series(s: &Study, sel: &str, label: &str, f: &dyn Fn(&PosePoint) -> f64) -> Series {
    Series {
        label: label.to_string(),
        points: s
            .pose_sweep
            .iter()
            .filter(|p| p.selection == sel)
            .map(|p| (p.poses as f64, f(p)))
            .collect(),
    }
}

/// The pose, O1 and noise sweeps and the correlation heat map.
fn figures(s: &Study, corr: &Correlations) -> Result<Vec<(String, String)>> {
    let pose_svg = lines(
        &format!(
            "{}: verification error vs identification poses (code {})",
            s.scenario, s.final_code
        ),
        "identification poses",
        "mean / p95 error (mm)",
        true,
        &[
            sweep_series(s, "d-optimal", "d-optimal mean", &|p| p.accuracy.mean_mm),
            sweep_series(s, "random", "random mean", &|p| p.accuracy.mean_mm),
            sweep_series(s, "d-optimal", "d-optimal p95", &|p| p.accuracy.p95_mm),
            sweep_series(s, "random", "random p95", &|p| p.accuracy.p95_mm),
        ],
    )?;
    let o1_svg = lines(
        &format!("{}: observability O1 vs identification poses", s.scenario),
        "identification poses",
        "O1",
        true,
        &[
            sweep_series(s, "d-optimal", "d-optimal", &|p| p.o1),
            sweep_series(s, "random", "random", &|p| p.o1),
        ],
    )?;
    let theo: Vec<&NoisePoint> = s
        .noise_sweep
        .iter()
        .filter(|p| p.instrument == "theodolites")
        .collect();
    let noise_series = |label: &str, f: &dyn Fn(&NoisePoint) -> f64| Series {
        label: label.into(),
        points: theo.iter().map(|p| (p.sigma_arcsec, f(p))).collect(),
    };
    let noise_svg = lines(
        &format!(
            "{}: accuracy vs theodolite angle noise (code {})",
            s.scenario, s.final_code
        ),
        "angle noise (arcsec)",
        "error (mm)",
        true,
        &[
            noise_series("verification mean", &|p| p.accuracy.mean_mm),
            noise_series("verification p95", &|p| p.accuracy.p95_mm),
            noise_series("measuring error", &|p| p.measurement_error_mm),
        ],
    )?;
    let corr_svg = heat_map(
        &format!(
            "{}: correlations of the identified parameters, code {}",
            s.scenario, s.final_code
        ),
        &corr.0,
        &corr.1,
    )?;
    Ok(vec![
        ("pose_sweep.svg".into(), pose_svg),
        ("o1_sweep.svg".into(), o1_svg),
        ("noise_sweep.svg".into(), noise_svg),
        ("correlation.svg".into(), corr_svg),
    ])
}

/// `identifiability.csv`, `plan_sensitivity.csv`, `pose_sweep.csv`,
/// `noise_sweep.csv`, `spread.csv`.
fn csv_files(s: &Study) -> Vec<(String, String)> {
    let (pose, noise) = sweep_tables(s);
    let spread = spread_table(
        s,
        &[
            "joint",
            "campaigns_mm",
            "parameters_mm",
            "codes_mm",
            "flagged",
        ],
        6,
        &|f| f.to_string(),
    );
    vec![
        ("identifiability.csv".into(), identifiability_table(s).csv()),
        ("plan_sensitivity.csv".into(), plan_table(s).csv()),
        ("pose_sweep.csv".into(), pose.csv()),
        ("noise_sweep.csv".into(), noise.csv()),
        ("spread.csv".into(), spread.csv()),
    ]
}

/// The plan-sensitivity table: per code, the plans' means and the shares of
/// the variance.
fn plan_table(s: &Study) -> Table {
    let mut plans = Table::new(&[
        "code",
        "plans",
        "plan_means_mm",
        "plan_sd_mm",
        "robot_sd_mm",
        "residual_sd_mm",
        "plan_share",
        "failed",
    ]);
    if let Some(p) = &s.plan_sensitivity {
        for c in &p.codes {
            plans.row(vec![
                c.code.clone(),
                p.plans.to_string(),
                c.plan_means_mm
                    .iter()
                    .map(|v| format!("{v:.6}"))
                    .collect::<Vec<_>>()
                    .join(" "),
                format!("{:.6}", c.plan_sd_mm),
                format!("{:.6}", c.robot_sd_mm),
                format!("{:.6}", c.residual_sd_mm),
                format!("{:.4}", c.plan_share),
                c.failed.to_string(),
            ]);
        }
    }
    plans
}

/// The identifiability table: per code, rank, condition and the
/// observability indices at the nominal robot, rank and condition over the
/// Monte-Carlo robots.
fn identifiability_table(s: &Study) -> Table {
    let mut ident = Table::new(&[
        "code",
        "parameters",
        "rank",
        "condition_number",
        "O1",
        "O2",
        "O3",
        "O4",
        "unidentifiable",
        "rank_min_robots",
        "rank_max_robots",
        "condition_max_robots",
    ]);
    for c in &s.codes {
        let n = &c.nominal;
        ident.row(vec![
            n.code.clone(),
            n.parameters.to_string(),
            n.rank.to_string(),
            format!("{:.6e}", n.condition_number),
            format!("{:.6e}", n.o1),
            format!("{:.6e}", n.o2),
            format!("{:.6e}", n.o3),
            format!("{:.6e}", n.o4),
            n.unidentifiable.join(" "),
            c.at_robots.rank_min.to_string(),
            c.at_robots.rank_max.to_string(),
            format!("{:.6e}", c.at_robots.condition_max),
        ]);
    }
    ident
}

/// The pose-count and noise sweeps' tables.
fn sweep_tables(s: &Study) -> (Table, Table) {
    let accuracy = |a: &crate::study::sweeps::Accuracy| {
        vec![
            format!("{:.6}", a.mean_mm),
            format!("{:.6}", a.p95_mm),
            format!("{:.6}", a.robot_mean_mm_min),
            format!("{:.6}", a.robot_mean_mm_max),
            a.failed.to_string(),
        ]
    };
    let tail = [
        "mean_mm",
        "p95_mm",
        "robot_mean_mm_min",
        "robot_mean_mm_max",
        "failed",
    ];
    let mut pose = Table::new(&[&["selection", "poses", "O1"][..], &tail].concat());
    for p in &s.pose_sweep {
        let head = vec![
            p.selection.clone(),
            p.poses.to_string(),
            format!("{:.6e}", p.o1),
        ];
        pose.row([head, accuracy(&p.accuracy)].concat());
    }
    let mut noise = Table::new(
        &[
            &["instrument", "sigma_arcsec", "measurement_error_mm"][..],
            &tail,
        ]
        .concat(),
    );
    for p in &s.noise_sweep {
        let head = vec![
            p.instrument.clone(),
            p.sigma_arcsec.to_string(),
            format!("{:.6}", p.measurement_error_mm),
        ];
        noise.row([head, accuracy(&p.accuracy)].concat());
    }
    (pose, noise)
}

/// `study.md`: the header, then one section per part of the study.
fn markdown(sc: &Scenario, s: &Study) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# {} — identifiability and planning study\n",
        s.scenario
    );
    let _ = writeln!(
        md,
        "`bench study {}`: {} Monte-Carlo robots (seed {}), final code `{}`, predicted measuring noise {:.1} µm per coordinate; wall time {:.1} s on {}.\n",
        sc.file.display(),
        s.robots,
        s.seed,
        s.final_code,
        s.measuring_sigma_um,
        s.wall_s,
        crate::io::count::count(s.threads, "thread", "threads")
    );
    let _ = writeln!(
        md,
        "**Flagged joints** (parameter spread far above the ~0.1 mm level): {}. **Recommended identification poses**: {} (smallest D-optimal count with a mean verification error ≤ {:.3} mm, {}).\n",
        if s.flagged_joints.is_empty() {
            "none".to_string()
        } else {
            s.flagged_joints.join(", ")
        },
        s.recommended_poses
            .map_or("none reaches the target".to_string(), |n| n.to_string()),
        s.target_mm,
        s.target_from
    );
    md_identifiability(&mut md, sc, s);
    md_sweeps(&mut md, s);
    md_plans(&mut md, s);
    md_spread(&mut md, s);
    md
}

/// The plan-sensitivity section of `study.md`.
fn md_plans(md: &mut String, s: &Study) {
    let Some(p) = &s.plan_sensitivity else {
        let _ = writeln!(
            md,
            "## Plan sensitivity\n\nNot measured: the identification pool holds fewer than two disjoint plans' worth of candidates.\n"
        );
        return;
    };
    let _ = writeln!(
        md,
        "## Plan sensitivity\n\n{} plans of {} D-optimal poses, each selected from its own disjoint part of the identification pool ({} candidates), identified on every study robot and verified on the same poses; a two-way ANOVA of the robots' mean errors separates the plan's scatter from the robots'. A code whose error depends on the plan absorbs an un-modelled effect differently in each plan: a bench table of it needs several plans (`monte_carlo.plans`).\n",
        p.plans, p.poses, p.pool_per_plan
    );
    let mut t = Table::new(&[
        "code",
        "plan means (mm)",
        "plan SD (mm)",
        "robot SD (mm)",
        "residual SD (mm)",
        "plans' share",
    ]);
    for c in &p.codes {
        t.row(vec![
            format!("`{}`", c.code),
            c.plan_means_mm
                .iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            format!("{:.4}", c.plan_sd_mm),
            format!("{:.4}", c.robot_sd_mm),
            format!("{:.4}", c.residual_sd_mm),
            format!("{:.0} %", 100.0 * c.plan_share),
        ]);
    }
    md.push_str(&t.markdown());
    md.push('\n');
}

/// The identifiability section of `study.md`.
fn md_identifiability(md: &mut String, sc: &Scenario, s: &Study) {
    let _ = writeln!(
        md,
        "## Identifiability ({} selected poses, nominal model; range over the robots' identified parameters)\n",
        sc.poses.identification
    );
    let mut t = Table::new(&[
        "code",
        "parameters",
        "rank",
        "condition",
        "O1",
        "O2",
        "O3",
        "O4",
        "rank at robots",
        "condition at robots",
        "unidentifiable",
    ]);
    for c in &s.codes {
        let n = &c.nominal;
        t.row(vec![
            format!("`{}`", n.code),
            n.parameters.to_string(),
            n.rank.to_string(),
            format!("{:.1}", n.condition_number),
            format!("{:.3e}", n.o1),
            format!("{:.3e}", n.o2),
            format!("{:.3e}", n.o3),
            format!("{:.3e}", n.o4),
            format!("{}–{}", c.at_robots.rank_min, c.at_robots.rank_max),
            format!(
                "{:.1}–{:.1}",
                c.at_robots.condition_min, c.at_robots.condition_max
            ),
            if n.unidentifiable.is_empty() {
                "—".to_string()
            } else {
                n.unidentifiable.join(", ")
            },
        ]);
    }
    md.push_str(&t.markdown());
    if let Some(c) = s.codes.iter().find(|c| c.nominal.code == s.final_code) {
        let _ = writeln!(
            md,
            "\nDependent combinations of code `{}` (null-space directions of the scaled Jacobian):\n",
            s.final_code
        );
        for d in &c.nominal.null_space {
            let _ = writeln!(md, "- {d}");
        }
        let mut worst: Vec<_> = c.nominal.predicted_std.iter().collect();
        worst.sort_by(|a, b| b.tcp_mm.total_cmp(&a.tcp_mm));
        let _ = writeln!(
            md,
            "\nLargest predicted standard deviations (TCP effect):\n"
        );
        for p in worst.iter().take(8) {
            let _ = writeln!(md, "- `{}`: {:.3e} ({:.4} mm)", p.name, p.std, p.tcp_mm);
        }
    }
    let _ = writeln!(md, "\n![correlations](correlation.svg)\n");
}

/// The pose-count and measuring-system sections of `study.md`.
fn md_sweeps(md: &mut String, s: &Study) {
    let _ = writeln!(md, "## Pose count\n");
    let mut t = Table::new(&[
        "selection",
        "poses",
        "O1",
        "mean (mm)",
        "p95 (mm)",
        "robot means (mm)",
    ]);
    for p in &s.pose_sweep {
        let a = &p.accuracy;
        t.row(vec![
            p.selection.clone(),
            p.poses.to_string(),
            format!("{:.4}", p.o1),
            format!("{:.3}", a.mean_mm),
            format!("{:.3}", a.p95_mm),
            format!("{:.3}–{:.3}", a.robot_mean_mm_min, a.robot_mean_mm_max),
        ]);
    }
    md.push_str(&t.markdown());
    let _ = writeln!(
        md,
        "\n![pose sweep](pose_sweep.svg)\n\n![O1](o1_sweep.svg)\n"
    );
    let _ = writeln!(md, "## Measuring system\n");
    let mut t = Table::new(&[
        "instrument",
        "angle noise (″)",
        "measuring error (mm)",
        "mean (mm)",
        "p95 (mm)",
    ]);
    for p in &s.noise_sweep {
        t.row(vec![
            p.instrument.clone(),
            p.sigma_arcsec.to_string(),
            format!("{:.4}", p.measurement_error_mm),
            format!("{:.3}", p.accuracy.mean_mm),
            format!("{:.3}", p.accuracy.p95_mm),
        ]);
    }
    md.push_str(&t.markdown());
    let _ = writeln!(md, "\n![noise sweep](noise_sweep.svg)\n");
}

/// The parameter-spread section of `study.md`.
fn md_spread(md: &mut String, s: &Study) {
    let _ = writeln!(
        md,
        "## Parameter spread (robot {}, code `{}`)\n",
        s.spread.robot, s.final_code
    );
    let _ = writeln!(
        md,
        "Campaigns: {} (directional ones end with a slow 0.05 rad approach from one side). Codes compared: {}. Per joint, the largest TCP effect (RMS over the poses) of the difference between two campaigns of its zero offset (re-identified with every other parameter at the reference campaign's model: the flag's measure) and of all its identified parameters, and between two codes on the same campaign; flagged above {} mm (twice the paper's ~0.1 mm level of a fully modelled robot).\n",
        s.spread.campaigns.join(", "),
        s.spread.codes.join(", "),
        s.spread.threshold_mm
    );
    let t = spread_table(
        s,
        &[
            "joint",
            "zero offset across campaigns (mm)",
            "all its parameters across campaigns (mm)",
            "across codes (mm)",
            "flagged",
        ],
        3,
        &|f| if f { "**yes**" } else { "no" }.to_string(),
    );
    md.push_str(&t.markdown());
}

/// The parameter-spread table (CSV and Markdown differ in their header,
/// digits and flag).
fn spread_table(s: &Study, header: &[&str], digits: usize, flag: &dyn Fn(bool) -> String) -> Table {
    let mut t = Table::new(header);
    for j in &s.spread.joints {
        t.row(vec![
            j.joint.clone(),
            format!("{:.digits$}", j.campaigns_mm),
            format!("{:.digits$}", j.parameters_mm),
            format!("{:.digits$}", j.codes_mm),
            flag(j.flagged),
        ]);
    }
    t
}
