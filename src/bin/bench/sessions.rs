//! `bench calibrate --data a.csv --data b.csv`: one robot measured in
//! several sessions (`calbench::identify::sessions`).

use crate::calibrate::{CalibrateArgs, calibrate_options};
use crate::common::point_selection;
use anyhow::{Context, Result, bail};
use calbench::identify::pipeline::Select;
use calbench::identify::sessions::{Session, calibrate_sessions};
use calbench::io::measurements::{Split, Units, check_limits, read_csv};
use calbench::io::output_set::{check_writable, commit};
use calbench::report::sessions::{SESSIONS_OUTPUTS, render_sessions};

/// The sessions' measurements with their names: one per --data file, or
/// the one file split at --split-at into the rows before the line and the
/// rows from it on.
fn inputs(
    a: &CalibrateArgs,
    poly: &calbench::model::polygon::Polygon,
    units: Units,
) -> Result<Vec<(String, calbench::io::measurements::Measurements)>> {
    let Some(line) = a.split_at else {
        return a
            .data
            .iter()
            .map(|d| Ok((d.display().to_string(), read_csv(d, poly, units)?)))
            .collect();
    };
    if a.data.len() != 1 {
        bail!(
            "--split-at splits one --data file into two sessions: give one file, not {}",
            a.data.len()
        );
    }
    let file = a.data[0].display().to_string();
    let m = read_csv(&a.data[0], poly, units)?;
    let (before, after): (Vec<_>, Vec<_>) =
        m.rows.iter().cloned().partition(|(_, o)| o.line < line);
    let last = m.rows.iter().map(|(_, o)| o.line).max().unwrap_or(0);
    if before.is_empty() || after.is_empty() {
        bail!(
            "--split-at {line}: {file} has its rows on lines {}–{last}, so one side of the split would be empty",
            m.rows.iter().map(|(_, o)| o.line).min().unwrap_or(0)
        );
    }
    // A session registers its own measuring frame: too few identification
    // rows on one side cannot (name the option and the rows, not the maths).
    for (side, rows) in [("before", &before), ("from", &after)] {
        let ident = rows.iter().filter(|(s, _)| *s == Split::Ident).count();
        if ident < 3 {
            bail!(
                "--split-at {line}: the session {side} line {line} has {ident} identification row(s) of {file}; a session needs at least 3 to register its measuring frame"
            );
        }
    }
    let part = |rows| calbench::io::measurements::Measurements {
        rows,
        points: m.points,
        point_numbers: m.point_numbers.clone(),
        has_split: m.has_split,
        file: m.file.clone(),
        units: m.units,
    };
    Ok(vec![
        (format!("{file}:2-{}", line - 1), part(before)),
        (format!("{file}:{line}-{last}"), part(after)),
    ])
}

/// `--per-session offsets`: every session beyond the first with its own
/// joint zero offsets.
fn per_session_offsets(a: &CalibrateArgs) -> Result<bool> {
    match a.per_session.as_deref() {
        None => Ok(false),
        Some("offsets") => Ok(true),
        Some(v) => bail!(
            "--per-session '{v}': the one per-session choice is 'offsets' (each session its own joint zero offsets)"
        ),
    }
}

pub(crate) fn run_sessions(a: &CalibrateArgs) -> Result<()> {
    if a.groups().trim() == "auto" {
        bail!(
            "--groups auto: with several sessions the evidence of the pooled fit is not computed; give a code (--groups 00101), chosen e.g. by `--groups auto` on one session"
        );
    }
    let opts = calibrate_options(a)?;
    if matches!(opts.select, Select::Cv | Select::Map) {
        bail!(
            "--select {} is not available with several --data files (sessions)",
            opts.select.name()
        );
    }
    if a.verify.is_some() {
        bail!(
            "--verify with several --data files: give each session's verification poses as rows with split = verif in its file"
        );
    }
    // The outlier analysis of one file is not done across sessions: say so
    // rather than ignore the option.
    if a.outliers == "reject" {
        bail!(
            "--outliers reject is not available with several sessions (the sessions' residuals are not analysed for outliers): calibrate each session's file alone with --outliers report to find them"
        );
    }
    // Checked before the files are read and split.
    per_session_offsets(a)?;
    // The same file twice (or a copy of it) counts every pose twice
    // (--split-at takes one file: its own check says so).
    let contents: Vec<Option<Vec<u8>>> = a.data.iter().map(|d| std::fs::read(d).ok()).collect();
    for (i, d) in a.data.iter().enumerate().filter(|_| a.split_at.is_none()) {
        let canon = |p: &std::path::Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
        if let Some(k) = a.data[..i].iter().enumerate().position(|(k, e)| {
            canon(e) == canon(d) || (contents[k].is_some() && contents[k] == contents[i])
        }) {
            bail!(
                "--data {}: the same data as session {} (sessions {} and {}): every pose would count twice",
                d.display(),
                k + 1,
                k + 1,
                i + 1
            );
        }
    }
    let units = Units::parse(&a.length_unit, &a.angle_unit)?;
    check_writable(&a.out, true)?;
    let robot = a.robot.load()?;
    let poly = robot.polygon();
    let mut sessions = Vec::new();
    let mut points: Option<Vec<usize>> = None;
    let inputs = inputs(a, &poly, units)?;
    let names: Vec<String> = inputs.iter().map(|(n, _)| n.clone()).collect();
    for (name, mut m) in inputs {
        let name = &name;
        if let Some(s) = &a.points {
            m.keep_points(&point_selection(s, m.points, name)?);
        }
        match &points {
            None => points = Some(m.point_numbers.clone()),
            Some(n) if n.len() != m.points => bail!(
                "{name}: {} measured points per pose, {} has {}",
                m.points,
                names[0],
                n.len()
            ),
            _ => {}
        }
        if !a.allow_outside_limits {
            let all: Vec<_> = m.rows.iter().map(|r| r.1.clone()).collect();
            check_limits(&all, &poly, name, m.units)?;
        }
        sessions.push(Session {
            ident: m.of(Split::Ident),
            verif: m.of(Split::Verif),
        });
    }
    let model = robot
        .with_points(&points.unwrap_or_else(|| vec![1]), &names[0])?
        .model;
    let sig = match opts.select {
        Select::Rank => calbench::identify::significance::Significance {
            k: 0.0,
            ..opts.significance
        },
        _ => opts.significance,
    };
    let cal = calibrate_sessions(
        &model,
        &sessions,
        !a.shared_points,
        per_session_offsets(a)?,
        opts.groups,
        &opts.gn,
        &sig,
    )
    .with_context(|| format!("calibrating on {} sessions", sessions.len()))?;
    let report = cal.report(&names);
    let files = render_sessions(&cal, &report, &opts.groups.code())?;
    commit(&a.out, &files, &SESSIONS_OUTPUTS)?;
    out!(
        "{}: code {} on {} sessions — rank {}, noise {:.4} mm",
        report.robot,
        opts.groups.code(),
        report.sessions.len(),
        report.rank,
        report.sigma_hat_mm
    );
    for (k, s) in report.sessions.iter().enumerate() {
        let v = s.verification.map_or(String::new(), |v| {
            format!(", verification RMS {:.4} mm ({} poses)", v.rms_mm, v.poses)
        });
        out!(
            "session {} ({}): identification RMS {:.4} mm ({} poses){v}",
            k + 1,
            s.data,
            s.identification.rms_mm,
            s.identification.poses
        );
    }
    if let Some(v) = report.pooled_verification {
        out!(
            "verification, sessions pooled: RMS {:.4} mm, max {:.4}",
            v.rms_mm,
            v.max_mm
        );
    }
    out!("wrote {}", a.out.display());
    Ok(())
}
