//! Writing a calibration's outputs: `report.json`, `report.md`,
//! `calibrated.toml` and (for purely kinematic models) `calibrated.urdf`.
//! Everything is rendered in memory first, so that a failure leaves no
//! partial output.

use crate::error::Result;
use crate::identify::model_choice::cross_validation::Selection;
use crate::identify::pipeline::Calibration;
use crate::identify::report::Report;
use crate::identify::solve::problem::CalibrationProblem;
use crate::identify::stats::ErrorStats;
use crate::model::robot_toml::to_toml_string;
use crate::model::urdf::to_urdf_string;
use crate::report::calibration_yaml::calibration_yaml;
use crate::report::plots::{Panel, Series, lines, small_multiples};
use crate::report::table::Table;
use crate::report::urdf_patch::{OriginChange, patch_urdf};
use std::fmt::Write;

/// The URDF a calibration's model was built from, to be patched.
#[derive(Debug, Clone)]
pub struct UrdfSource {
    /// The file's text.
    pub text: String,
    /// Its path (messages).
    pub file: String,
    /// `--root`, if given.
    pub root: Option<String>,
    /// `--tip`, if given.
    pub tip: Option<String>,
}

/// The rendered output files of a calibration: (file name, contents). With
/// the source URDF, `calibrated.urdf` is that file with the identified
/// geometry folded into its joint origins (any code: the geometry part);
/// without it, a bare chain, for purely kinematic models only. Either is
/// rooted at the robot's root link, or with `measuring_root` (`--urdf-root
/// measuring`) at a `measuring_frame` link above it, the registered base
/// between them (by default the base is in `calibration.yaml` only).
pub fn render(
    cal: &Calibration,
    urdf: Option<&UrdfSource>,
    measuring_root: bool,
) -> Result<Vec<(String, String)>> {
    let json = crate::helpers::json(&cal.report)?;
    let poly = cal.model.to_polygon(&cal.p);
    let header = format!(
        "Calibrated by calbench {} (code {}, groups {}).\nUnits: m, rad; joint axes and points at the zero position in the robot frame;\n[base] is the robot frame in the measuring frame.",
        cal.report.version,
        cal.report.code,
        cal.report.groups.join(", ")
    );
    let mut files = vec![
        ("report.json".to_string(), json),
        ("report.md".to_string(), markdown(&cal.report)),
        (
            "calibrated.toml".to_string(),
            to_toml_string(&poly, &header),
        ),
    ];
    files.push(("residuals.csv".to_string(), residuals_csv(cal)));
    files.push(("poses.csv".to_string(), poses_csv(cal)));
    let sel = &cal.report.selection;
    if !sel.candidates.is_empty() {
        files.push(("selection.csv".to_string(), selection_csv(sel)));
        files.push((
            "selection.svg".to_string(),
            selection_svg(sel, file_name(&cal.report.data))?,
        ));
    }
    if !cal.report.diagnostics.joint_trend.is_empty() {
        files.push(("joint_trend.svg".to_string(), joint_trend_svg(cal)?));
    }
    // A URDF holds geometry only; the rest goes to calibration.yaml.
    if let Some(u) = urdf {
        let (text, changes) = patch_urdf(
            &u.text,
            &u.file,
            u.root.as_deref(),
            u.tip.as_deref(),
            &cal.model,
            &cal.p,
            measuring_root,
        )?;
        files.push(("calibrated.urdf".to_string(), text));
        // report.md says which origins of the file changed, and how.
        if let Some(md) = files.iter_mut().find(|f| f.0 == "report.md") {
            md.1.push_str(&origin_changes_md(&u.file, &changes));
        }
    } else if cal.report.purely_kinematic {
        files.push((
            "calibrated.urdf".to_string(),
            to_urdf_string(&cal.model, &cal.p, measuring_root),
        ));
    }
    files.push((
        "calibration.yaml".to_string(),
        calibration_yaml(&cal.model, &cal.p, &cal.report.code),
    ));
    Ok(files)
}

/// `selection.csv`: one row per candidate of the cross-validation.
pub fn selection_csv(sel: &Selection) -> String {
    let mut s = String::from("candidate,groups,k,rank,cv_rms_mm,cv_se_mm,failed_folds,chosen\n");
    for c in &sel.candidates {
        let _ = writeln!(
            s,
            "{},{},{},{},{:.6},{:.6},{},{}",
            c.name,
            c.groups,
            c.k,
            c.rank,
            c.cv_rms_mm,
            c.cv_se_mm,
            c.failed_folds,
            c.name == sel.chosen
        );
    }
    s
}

/// The `calibrated.urdf` section of `report.md`: every `<origin>` of the
/// source URDF the calibration changed, before and after, and where the
/// parameters went.
fn origin_changes_md(file: &str, changes: &[OriginChange]) -> String {
    let mut s = format!(
        "\n## calibrated.urdf: origins changed\n\n`{file}` with the identified geometry folded into its joints' `<origin>`s (each `axis` kept; values the calibration did not move are written as the file had them). A joint's parameters describe the step from its axis to the next one's, so they move the origins of the joints after it: a joint's own origin can stay as written while its parameters were identified. Other joints, links, meshes, inertials, limits and transmissions are unchanged.\n\n"
    );
    if changes.is_empty() {
        s.push_str("No origin changed.\n");
        return s;
    }
    let mut t = Table::new(&[
        "joint",
        "xyz before (m)",
        "xyz after (m)",
        "rpy before (rad)",
        "rpy after (rad)",
    ]);
    let v = |a: [f64; 3]| {
        a.iter()
            .map(|x| crate::model::urdf::urdf_number(*x))
            .collect::<Vec<_>>()
            .join(" ")
    };
    for c in changes {
        t.row(vec![
            format!("`{}`", c.joint),
            v(c.xyz.0),
            v(c.xyz.1),
            v(c.rpy.0),
            v(c.rpy.1),
        ]);
    }
    s.push_str(&t.markdown());
    s
}

/// The last component of a data file's name (figure titles).
fn file_name(data: &str) -> &str {
    std::path::Path::new(data)
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or(data)
}

/// `selection.svg`: cross-validated RMS (and, dashed in its colour, its
/// mean + one standard error) against the significance factor, one pair of
/// lines per group code; k = 0 (the numerical rank only) is drawn at a
/// stand-in position left of the others and labelled `0`.
fn selection_svg(sel: &Selection, data: &str) -> Result<String> {
    let mut series = Vec::new();
    let mut codes: Vec<&str> = sel.candidates.iter().map(|c| c.groups.as_str()).collect();
    codes.dedup();
    let smallest = sel
        .candidates
        .iter()
        .map(|c| c.k)
        .filter(|&k| k > 0.0)
        .fold(f64::INFINITY, f64::min);
    let zero_at = if smallest.is_finite() {
        smallest / 4.0
    } else {
        0.1
    };
    for code in codes {
        let of: Vec<_> = sel.candidates.iter().filter(|c| c.groups == code).collect();
        let x = |k: f64| if k > 0.0 { k } else { zero_at };
        series.push(Series::new(
            format!("{code} CV RMS"),
            of.iter().map(|c| (x(c.k), c.cv_rms_mm)).collect(),
        ));
        series.push(Series {
            paired: true,
            ..Series::new(
                format!("{code} + 1 SE"),
                of.iter()
                    .map(|c| (x(c.k), c.cv_rms_mm + c.cv_se_mm))
                    .collect(),
            )
        });
    }
    lines(
        &format!("Cross-validation on {data}: chosen {}", sel.chosen),
        "significance factor k (0: numerical rank only)",
        "held-out prediction RMS (mm)",
        true,
        &series,
        &[(zero_at, "0")],
    )
}

/// `joint_trend.svg`: the error norm against every joint's value, one panel
/// per joint in its own unit (rad or m), the identification poses' range
/// shaded, each bin's point count above it.
fn joint_trend_svg(cal: &Calibration) -> Result<String> {
    let r = &cal.report;
    let joints = &cal.model.chain.joints;
    let panels: Vec<Panel> = r
        .diagnostics
        .joint_trend
        .iter()
        .map(|t| {
            let j = joints.iter().position(|j| j.name == t.joint);
            let prismatic =
                j.is_some_and(|j| joints[j].kind == crate::model::polygon::JointKind::Prismatic);
            let shade = j.and_then(|j| {
                let (lo, hi) = cal
                    .ident
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), o| {
                        (lo.min(o.q[j]), hi.max(o.q[j]))
                    });
                (lo <= hi).then_some((lo, hi))
            });
            Panel {
                title: t.joint.clone(),
                x_desc: format!("joint value ({})", if prismatic { "m" } else { "rad" }),
                shade,
                points: t
                    .bins
                    .iter()
                    .filter(|b| b.n > 0)
                    .map(|b| (0.5 * (b.from + b.to), b.mean_mm, b.n))
                    .collect(),
            }
        })
        .collect();
    small_multiples(
        &format!(
            "{}: error norm against joint value ({} poses), identified on {}",
            r.robot,
            r.diagnostics.evaluated,
            file_name(&r.data)
        ),
        "Shaded: the identification poses' range of the joint (outside it the model extrapolates). Above each point: the measured points in its bin.",
        "mean error norm (mm)",
        &panels,
        4,
    )
}

/// Per measured point, the error before and after calibration (mm):
/// `set,line,point,before_mm,after_mm,ex_mm,ey_mm,ez_mm` (e = predicted − measured, after).
pub fn residuals_csv(cal: &Calibration) -> String {
    let mut s = String::from("set,line,point,before_mm,after_mm,ex_mm,ey_mm,ez_mm\n");
    for (set, obs) in [("ident", &cal.ident), ("verif", &cal.verif)] {
        let mut before = Vec::new();
        let mut after = Vec::new();
        // One problem per set: its static loads are computed once for both.
        let pb = CalibrationProblem::new(&cal.model, obs);
        pb.residuals_m(&cal.p_before, &mut before);
        pb.residuals_m(&cal.p, &mut after);
        let mut row = 0;
        for o in obs.iter() {
            for (k, m) in o.points.iter().enumerate() {
                if m.is_none() {
                    continue;
                }
                let b = &before[row..row + 3];
                let a = &after[row..row + 3];
                let norm = |v: &[f64]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * 1e3;
                let _ = writeln!(
                    s,
                    "{set},{},{},{:.6},{:.6},{:.6},{:.6},{:.6}",
                    o.line,
                    cal.point_numbers.get(k).copied().unwrap_or(k + 1),
                    norm(b),
                    norm(a),
                    a[0] * 1e3,
                    a[1] * 1e3,
                    a[2] * 1e3
                );
                row += 3;
            }
        }
    }
    s
}

/// The calibration's poses as the data gave them, in SI (rad, m), one row
/// per pose with its set: `line,<joint>…,split` — what `bench init
/// --truth-from` measures the simulated robots at (`poses.file`).
pub fn poses_csv(cal: &Calibration) -> String {
    let names: Vec<&str> = cal
        .model
        .polygon
        .joints
        .iter()
        .map(|j| j.name.as_str())
        .collect();
    let mut s = format!("line,{},split\n", names.join(","));
    for (set, obs) in [("ident", &cal.ident), ("verif", &cal.verif)] {
        for o in obs {
            let q: Vec<String> = o.q.iter().map(|v| format!("{v:.12}")).collect();
            let _ = writeln!(s, "{},{},{set}", o.line, q.join(","));
        }
    }
    s
}

/// Every file `bench calibrate` may write: [`render`]'s set varies with the
/// options (`selection.*` only with cv, `calibrated.urdf` only for URDF input
/// or a kinematic model), so a re-run into the same directory removes what it
/// did not write again rather than leave an earlier run's file beside the
/// new set.
pub const CALIBRATE_OUTPUTS: [&str; 10] = [
    "report.json",
    "poses.csv",
    "report.md",
    "calibrated.toml",
    "calibrated.urdf",
    "calibration.yaml",
    "residuals.csv",
    "selection.csv",
    "selection.svg",
    "joint_trend.svg",
];

fn stats_row(t: &mut Table, label: &str, e: &ErrorStats) {
    t.row(vec![
        label.to_string(),
        e.poses.to_string(),
        e.points.to_string(),
        format!("{:.4}", e.rms_mm),
        format!("{:.4}", e.mean_mm),
        format!("{:.4}", e.std_mm),
        format!("{:.4}", e.max_mm),
        format!("{:.4}", e.p95_mm),
    ]);
}

/// The identifiability section: rank, condition, unidentifiable and
/// correlated parameters.
fn identifiability_section(s: &mut String, r: &Report) {
    let _ = writeln!(s, "## Identifiability\n");
    let _ = writeln!(
        s,
        "Pseudo-rank {} (tolerance {:e} on |R_jj| of the scaled Jacobian); condition number of the scaled Jacobian of the identified parameters {:.1}.\n",
        r.rank, r.rank_tolerance, r.condition_number
    );
    if r.unidentifiable.is_empty() {
        let _ = writeln!(s, "All selected parameters are identifiable.\n");
    } else {
        let _ = writeln!(
            s,
            "Unidentifiable (kept at their start values): {}.\n",
            r.unidentifiable
                .iter()
                .map(|n| format!("`{n}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if !r.correlations.is_empty() {
        let _ = writeln!(s, "Strongly correlated pairs (|r| > 0.95):\n");
        for c in &r.correlations {
            let _ = writeln!(s, "- `{}` – `{}`: {:.4}", c.a, c.b, c.r);
        }
        let _ = writeln!(s);
    }
}

/// The parameter table.
fn parameters_section(s: &mut String, r: &Report) {
    let _ = writeln!(s, "## Parameters (m, rad)\n");
    let mut t = Table::new(&[
        "name",
        "group",
        "nominal",
        "value",
        "std",
        "t",
        "identified",
    ]);
    for p in &r.parameters {
        t.row(vec![
            format!("`{}`", p.name),
            p.group.to_string(),
            format!("{:.9}", p.nominal),
            format!("{:.9}", p.value),
            p.std
                .map(|v| format!("{v:.3e}"))
                .unwrap_or_else(|| "–".into()),
            p.t.map(|v| format!("{v:.2}")).unwrap_or_else(|| "–".into()),
            match (p.identified, p.dropped) {
                (true, _) => "yes",
                (false, Some("not_significant")) => "no (not significant)",
                (false, Some(_)) => "no (numerical rank)",
                (false, None) => "no",
            }
            .to_string(),
        ]);
    }
    s.push_str(&t.markdown());
}

/// The outlier table, when there are outliers.
fn outliers_section(s: &mut String, r: &Report) {
    if !r.outliers.is_empty() {
        let _ = writeln!(
            s,
            "## Outliers (|studentized residual| > {})\n",
            r.outlier_threshold
        );
        let mut t = Table::new(&[
            "file",
            "line",
            "point",
            "studentized",
            "residual (mm)",
            "removed",
        ]);
        for o in &r.outliers {
            t.row(vec![
                o.file.to_string(),
                o.line.to_string(),
                o.point.to_string(),
                format!("{:.2}", o.studentized),
                format!("{:.4}", o.residual_mm),
                if o.removed { "yes" } else { "no" }.to_string(),
            ]);
        }
        s.push_str(&t.markdown());
        let _ = writeln!(s);
    }
}

/// The model selection, outlier and residual-diagnostics sections.
fn selection_and_diagnostics(s: &mut String, r: &Report) {
    let sel = &r.selection;
    let _ = writeln!(
        s,
        "## Model selection\n\nMethod `{}`: chosen `{}` — {}. Noise used: σ = {:.4} mm per coordinate ({}).\n",
        sel.method,
        sel.chosen,
        sel.reason,
        r.sigma_hat_mm,
        if r.sigma_estimated {
            "estimated from the residuals"
        } else {
            "given"
        }
    );
    if !sel.candidates.is_empty() {
        let mut t = Table::new(&[
            "candidate",
            "groups",
            "k",
            "parameters",
            "CV RMS (mm)",
            "SE (mm)",
            "failed folds",
        ]);
        for c in &sel.candidates {
            t.row(vec![
                format!("`{}`", c.name),
                c.groups.to_string(),
                c.k.to_string(),
                format!("{:.1}", c.rank),
                format!("{:.4}", c.cv_rms_mm),
                format!("{:.4}", c.cv_se_mm),
                c.failed_folds.to_string(),
            ]);
        }
        s.push_str(&t.markdown());
        let _ = writeln!(s, "\n![cross-validation](selection.svg)\n");
    }
    let dropped: Vec<String> = r
        .parameters
        .iter()
        .filter(|p| p.dropped == Some("not_significant"))
        .map(|p| format!("`{}`", p.name))
        .collect();
    if !dropped.is_empty() {
        let _ = writeln!(
            s,
            "Not significant (kept at their start values): {}.\n",
            dropped.join(", ")
        );
    }
    outliers_section(s, r);
    let d = &r.diagnostics;
    if !d.previous_move.is_empty() {
        let _ = writeln!(
            s,
            "## Residual diagnostics ({} poses)\n\nPrevious-move effect (a joint stopping behind the direction of the move that reached the pose; flagged above {} standard errors and {} of the residual RMS per coordinate, {:.4} mm):\n",
            d.evaluated,
            crate::identify::checks::diagnostics::PREVIOUS_MOVE_FACTOR,
            crate::identify::checks::diagnostics::PREVIOUS_MOVE_SHARE,
            d.previous_move.first().map_or(0.0, |m| m.residual_mm)
        );
        let mut t = Table::new(&[
            "joint",
            "lag",
            "effect (mm)",
            "noise (mm)",
            "poses",
            "flagged",
        ]);
        for m in &d.previous_move {
            t.row(vec![
                m.joint.to_string(),
                format!("{:.3e}", m.lag),
                format!("{:.4}", m.effect_mm),
                format!("{:.4}", m.noise_mm),
                m.poses.to_string(),
                if m.flagged { "**yes**" } else { "no" }.to_string(),
            ]);
        }
        s.push_str(&t.markdown());
        let _ = writeln!(s, "\n![error against joint value](joint_trend.svg)\n");
    }
}

/// The Markdown report.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Calibration report: {}\n", r.robot);
    let _ = writeln!(
        s,
        "calbench {} · code `{}` ({}) · termination `{}` after {} iterations · identification {:.2} ms\n",
        r.version,
        r.code,
        r.groups.join(", "),
        serde_json::to_string(&r.termination)
            .unwrap_or_default()
            .trim_matches('"'),
        r.iterations,
        r.timing.identify_ms
    );
    let _ = writeln!(
        s,
        "## Accuracy (3-D error norm of every measured point, mm)\n"
    );
    let mut t = Table::new(&["set", "poses", "points", "RMS", "mean", "std", "max", "p95"]);
    stats_row(&mut t, "identification, before", &r.identification.before);
    let id = &r.identification;
    t.row(vec![
        "identification, after".into(),
        id.poses.to_string(),
        id.points.to_string(),
        format!("{:.4}", id.rms_mm),
        format!("{:.4}", id.mean_mm),
        format!("{:.4}", id.std_mm),
        format!("{:.4}", id.max_mm),
        format!("{:.4}", id.p95_mm),
    ]);
    if let Some(v) = &r.verification {
        stats_row(&mut t, "verification, before", &v.before);
        stats_row(&mut t, "verification, after", &v.after);
    }
    s.push_str(&t.markdown());
    let _ = writeln!(
        s,
        "\n\"Before\" is the nominal model with only the base frame and the measured points fitted. Estimated measurement noise σ = {:.4} mm per coordinate.\n",
        id.sigma_mm
    );
    identifiability_section(&mut s, r);
    selection_and_diagnostics(&mut s, r);
    for w in &r.warnings {
        let _ = writeln!(s, "> warning ({}): {}\n", w.kind, w.message);
    }
    for w in &r.model_notes {
        let _ = writeln!(s, "> model: {w}\n");
    }
    for b in r.backlash_excluded.iter().filter(|b| b.poses > 0) {
        let _ = writeln!(
            s,
            "> backlash: {} of {} identification poses load joint '{}' below the threshold and do not inform its backlash\n",
            b.poses, r.identification.poses, b.joint
        );
    }
    if !r.purely_kinematic {
        let _ = writeln!(
            s,
            "The calibrated model is not purely kinematic: the gear, elasticity, eccentricity, backlash and approach-direction corrections cannot live in a URDF origin. They are in calibration.yaml (per joint) and calibrated.toml (every group); calibrated.urdf, when written (URDF input), holds the geometry only.\n"
        );
    }
    parameters_section(&mut s, r);
    let b = &r.base_frame;
    let _ = writeln!(
        s,
        "\nRobot frame in the measuring frame: xyz = [{:.6}, {:.6}, {:.6}] m, rpy = [{:.6}, {:.6}, {:.6}] rad.",
        b.xyz[0], b.xyz[1], b.xyz[2], b.rpy[0], b.rpy[1], b.rpy[2]
    );
    s
}
