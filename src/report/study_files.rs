//! The files of a study (`bench study`): `study.md`, the CSV tables and
//! the SVG figures, rendered from the study's data.

use crate::error::Result;
use crate::report::plots::{Series, heat_map, lines};
use crate::report::table::Table;
use crate::scenario::Scenario;
use crate::study::run::{Correlations, Study};
use crate::study::sweeps::{NoisePoint, PosePoint};
use std::fmt::Write;

/// Every file `bench study` writes into its output directory.
pub const OUTPUTS: [&str; 12] = [
    "study.md",
    "study.json",
    "plan_sensitivity.csv",
    "identifiability.csv",
    "pose_sweep.csv",
    "noise_sweep.csv",
    "spread.csv",
    "absorption.csv",
    "pose_sweep.svg",
    "o1_sweep.svg",
    "noise_sweep.svg",
    "correlation.svg",
];

/// Every file of the study of `sc`.
pub fn render(sc: &Scenario, s: &Study) -> Result<Vec<(String, String)>> {
    let corr = &s.final_correlations;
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
        paired: false,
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
            Series {
                paired: true,
                ..sweep_series(s, "d-optimal", "d-optimal p95", &|p| p.accuracy.p95_mm)
            },
            sweep_series(s, "random", "random mean", &|p| p.accuracy.mean_mm),
            Series {
                paired: true,
                ..sweep_series(s, "random", "random p95", &|p| p.accuracy.p95_mm)
            },
        ],
        &[],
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
        &[],
    )?;
    let theo: Vec<&NoisePoint> = s
        .noise_sweep
        .iter()
        .filter(|p| p.instrument == "theodolites")
        .collect();
    let noise_series = |label: &str, f: &dyn Fn(&NoisePoint) -> f64| {
        Series::new(label, theo.iter().map(|p| (p.sigma_arcsec, f(p))).collect())
    };
    // Every row of noise_sweep.csv in the plot: an instrument without an
    // angle noise (the laser tracker) as level lines across the sweep.
    let span = theo
        .iter()
        .map(|p| p.sigma_arcsec)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let mut others: Vec<Series> = Vec::new();
    for p in s
        .noise_sweep
        .iter()
        .filter(|p| p.instrument != "theodolites")
    {
        if span.0.is_finite() {
            others.push(Series::new(
                format!("{}: verification mean", p.instrument),
                vec![(span.0, p.accuracy.mean_mm), (span.1, p.accuracy.mean_mm)],
            ));
            others.push(Series {
                paired: true,
                ..Series::new(
                    format!("{}: verification p95", p.instrument),
                    vec![(span.0, p.accuracy.p95_mm), (span.1, p.accuracy.p95_mm)],
                )
            });
        }
    }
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
            Series {
                paired: true,
                ..noise_series("verification p95", &|p| p.accuracy.p95_mm)
            },
            noise_series("measuring error", &|p| p.measurement_error_mm),
        ]
        .into_iter()
        .chain(others)
        .collect::<Vec<_>>(),
        &[],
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
/// `noise_sweep.csv`, `spread.csv`, `absorption.csv`.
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
        ("absorption.csv".into(), absorption_table(s).csv()),
    ]
}

/// The absorption table: per group and truth, the paired gain.
fn absorption_table(s: &Study) -> Table {
    let mut t = Table::new(&[
        "group", "with", "without", "truth", "gain_pct", "se_pct", "robots", "absorbs",
    ]);
    for g in &s.absorption.groups {
        for x in &g.gains {
            t.row(vec![
                g.group.clone(),
                g.with.clone(),
                g.without.clone(),
                x.truth.clone(),
                format!("{:.4}", x.gain_pct),
                x.se_pct.map_or(String::new(), |v| format!("{v:.4}")),
                x.robots.to_string(),
                g.absorbs.map_or(String::new(), |e| e.key().to_string()),
            ]);
        }
    }
    t
}

/// The absorption section of `study.md`.
fn md_absorption(md: &mut String, s: &Study) {
    let a = &s.absorption;
    if !a.analysed {
        let _ = writeln!(
            md,
            "## What the groups' gains absorb

Not analysed: with {} robots the analysis's verdict (the largest of several paired differences judged at two standard errors) names an effect that has no part in a gain too often to be read (about 25 % of studies at 4 robots, 13 % at 12; `study::absorption::MIN_ROBOTS`). It runs with {} robots or more (`--robots {}`), or when asked (`--absorption`).
",
            s.robots,
            crate::study::absorption::MIN_ROBOTS,
            crate::study::absorption::MIN_ROBOTS
        );
        return;
    }
    if a.groups.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## What the groups' gains absorb

Each non-kinematic group `G` of the codes: the gain of the final code with `G` over it without `G` (per robot `1 − ē_with / ē_without` of the mean verification errors; mean ± standard error over the {} robots), on the truth as drawn and with each true effect the scenario draws switched off (the same draws scaled to zero). An effect whose removal takes most of a gain (more than two standard errors of the paired difference, at least half the gain) is what the group absorbs.
",
        s.robots
    );
    let mut header = vec!["group".to_string(), "codes".to_string(), "all".to_string()];
    header.extend(a.effects.iter().map(|e| format!("{} off", e.key())));
    let mut t = Table::new(&header.iter().map(String::as_str).collect::<Vec<_>>());
    let fmt = |x: &crate::study::absorption::Gain| match x.se_pct {
        Some(se) => format!("{:.1} ± {:.1} %", x.gain_pct, se),
        None => format!("{:.1} %", x.gain_pct),
    };
    for g in &a.groups {
        let mut cells = vec![g.group.clone(), format!("`{}` / `{}`", g.with, g.without)];
        cells.extend(g.gains.iter().map(fmt));
        // Effects not switched off: nothing to explain (see below).
        cells.resize(header.len(), "—".into());
        t.row(cells);
    }
    let _ = writeln!(md, "{}", t.markdown());
    if !a.switched_off && !a.effects.is_empty() {
        let _ = writeln!(
            md,
            "No group's gain on the truth as drawn stands out (at least {} % and two standard errors) over these {} robots, so the effects were not switched off (—): there is nothing to explain. A study of more robots (`--robots 12`) can tell a smaller gain apart.\n",
            crate::study::absorption::MIN_GAIN_PCT,
            s.robots
        );
    }
    for g in &a.groups {
        let _ = writeln!(md, "- {}", g.finding);
    }
    let _ = writeln!(md);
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

/// A cell over the robots' analyses: empty where none was analysed.
fn robots_cell(a: &crate::study::identifiability::AtRobots, text: String) -> String {
    if a.robots == 0 { String::new() } else { text }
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
            robots_cell(&c.at_robots, c.at_robots.rank_min.to_string()),
            robots_cell(&c.at_robots, c.at_robots.rank_max.to_string()),
            robots_cell(&c.at_robots, format!("{:.6e}", c.at_robots.condition_max)),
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
        "`bench study {} --robots {}{} --select {}`: {} Monte-Carlo robots (seed {}), final code `{}`, predicted measuring noise {:.1} µm per coordinate; wall time {:.1} s on {}.\n",
        sc.file.display(),
        s.robots,
        if s.target_from == "--target-mm" {
            format!(" --target-mm {}", s.target_mm)
        } else {
            String::new()
        },
        sc.identify.select.name(),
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
    md_absorption(&mut md, s);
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
            robots_cell(
                &c.at_robots,
                format!("{}–{}", c.at_robots.rank_min, c.at_robots.rank_max),
            ),
            robots_cell(
                &c.at_robots,
                format!(
                    "{:.1}–{:.1}{}",
                    c.at_robots.condition_min,
                    c.at_robots.condition_max,
                    if c.at_robots.failed > 0 {
                        format!(" ({} failed)", c.at_robots.failed)
                    } else {
                        String::new()
                    }
                ),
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
            "\nLargest predicted standard deviations (in the parameter's SI unit, and their TCP effect):\n"
        );
        for p in worst.iter().take(8) {
            let unit = sc
                .model
                .params
                .params
                .iter()
                .find(|q| q.name == p.name)
                .map_or("(SI)", |q| {
                    crate::identify::checks::plausibility::unit_of(&sc.model, q)
                });
            let _ = writeln!(
                md,
                "- `{}`: {:.3e} {unit} ({:.4} mm)",
                p.name, p.std, p.tcp_mm
            );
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::GroupSet;
    use crate::study::identifiability::at_robots;

    /// With every robot's analysis failed the ranges are empty cells, not
    /// `−inf`, and the failures are counted.
    #[test]
    fn no_analysed_robot_leaves_the_cells_empty() {
        let a = at_robots(GroupSet(1), &[], 4);
        assert_eq!((a.robots, a.failed), (0, 4));
        assert_eq!(robots_cell(&a, format!("{:.6e}", a.condition_max)), "");
    }
}
