//! Measurement CSV files (the `bench calibrate` format).
//!
//! Header row; joint columns named as the robot's joints or `q1..qn`; point
//! columns `x,y,z` (one point) or `x1,y1,z1,…,xk,yk,zk`; an optional `split`
//! column (`ident`/`verif`); optional `dir_<joint>` columns (−1, 0, 1: the
//! sign of the joint's last move before the pose, for the approach-direction
//! terms; where absent, the sign comes from the rows' order, the order in
//! which the poses were visited); other columns are ignored. An empty point cell
//! means that point was not measured at that pose (all three of its cells
//! empty). Joint values are in the angle unit (revolute) or length unit
//! (prismatic); points in the length unit.

use crate::error::{Error, Result};
use crate::identify::solve::problem::Observation;
use crate::model::approach::sequence_signs;
use crate::model::polygon::{JointKind, Polygon};
use nalgebra::Point3;
use std::path::Path;

pub use crate::units::Units;

/// Which set a row belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// Identification pose.
    Ident,
    /// Verification pose.
    Verif,
}

/// The rows of a measurement file.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    /// Every row, with its split (`Ident` where the file has no `split` column).
    pub rows: Vec<(Split, Observation)>,
    /// Number of measured points per pose (point columns).
    pub points: usize,
    /// The file's number `k` (its `x{k}, y{k}, z{k}` columns, 1-based) of
    /// each point, in order: `1..=points`, or those [`Measurements::keep_points`]
    /// kept.
    pub point_numbers: Vec<usize>,
    /// Whether the file has a `split` column.
    pub has_split: bool,
    /// The file's name as given (or what the rows came from), for messages.
    pub file: String,
    /// The file's units (messages quote joint values in them).
    pub units: Units,
}

impl Measurements {
    /// Keeps only the points `keep` (0-based, in that order) of every row.
    pub fn keep_points(&mut self, keep: &[usize]) {
        for (_, o) in &mut self.rows {
            o.points = keep.iter().map(|&k| o.points[k]).collect();
        }
        self.point_numbers = keep.iter().map(|&k| self.point_numbers[k]).collect();
        self.points = keep.len();
    }

    /// The observations of one split.
    pub fn of(&self, split: Split) -> Vec<Observation> {
        self.rows
            .iter()
            .filter(|(s, _)| *s == split)
            .map(|(_, o)| o.clone())
            .collect()
    }

    /// Every row's joint values within `robot`'s limits ([`check_limits`]),
    /// errors naming this file's line in its units.
    pub fn check_limits(&self, robot: &Polygon) -> Result<()> {
        let all: Vec<_> = self.rows.iter().map(|r| r.1.clone()).collect();
        check_limits(&all, robot, &self.file, self.units)
    }

    /// Keeps the points a selection `spec` names (1-based point numbers
    /// joined by commas, `1,3`; [`point_selection`]), `option` naming the
    /// setting in messages.
    pub fn select_points(&mut self, spec: &str, option: &str) -> Result<()> {
        let keep = point_selection(spec, self.points, &self.file, option)?;
        self.keep_points(&keep);
        Ok(())
    }

    /// The rows before file line `line` and those from it on, as two
    /// sessions named `file:2-(line−1)` and `file:line-last` (a step the
    /// report names, the robot bumped or the instrument moved, fitted as
    /// two set-ups). An error, naming `option`, when a side is empty or has
    /// fewer than 3 identification rows (a session registers its own
    /// measuring frame).
    pub fn split_at(&self, line: usize, option: &str) -> Result<[Measurements; 2]> {
        let file = &self.file;
        let (before, after): (Vec<_>, Vec<_>) =
            self.rows.iter().cloned().partition(|(_, o)| o.line < line);
        let last = self.rows.iter().map(|(_, o)| o.line).max().unwrap_or(0);
        if before.is_empty() || after.is_empty() {
            return Err(Error::Input(format!(
                "{option} {line}: {file} has its rows on lines {}–{last}, so one side of the split would be empty",
                self.rows.iter().map(|(_, o)| o.line).min().unwrap_or(0)
            )));
        }
        for (side, rows) in [("before", &before), ("from", &after)] {
            let ident = rows.iter().filter(|(s, _)| *s == Split::Ident).count();
            if ident < 3 {
                return Err(Error::Input(format!(
                    "{option} {line}: the session {side} line {line} has {ident} identification row(s) of {file}; a session needs at least 3 to register its measuring frame"
                )));
            }
        }
        let part = |rows, name: String| Measurements {
            rows,
            file: name,
            point_numbers: self.point_numbers.clone(),
            ..*self
        };
        Ok([
            part(before, format!("{file}:2-{}", line - 1)),
            part(after, format!("{file}:{line}-{last}")),
        ])
    }
}

/// A point selection `spec` (`1,3`: the file's 1-based point numbers) as
/// the 0-based indices of the chosen points, each within `count`, none
/// twice; `option` names the setting in messages, `file` the data.
pub fn point_selection(spec: &str, count: usize, file: &str, option: &str) -> Result<Vec<usize>> {
    let mut v = Vec::new();
    for t in spec.split(',').map(str::trim) {
        let Some(k) = t.parse::<usize>().ok().filter(|&k| k >= 1) else {
            return Err(Error::Option(format!(
                "{option} '{spec}': '{t}' is not a point number (1, 2, …)"
            )));
        };
        if k > count {
            return Err(Error::Option(format!(
                "{option} '{spec}': {file} has {count} measured points per pose, no point {k}"
            )));
        }
        if v.contains(&(k - 1)) {
            return Err(Error::Option(format!(
                "{option} '{spec}': point {k} is given twice"
            )));
        }
        v.push(k - 1);
    }
    Ok(v)
}

/// Joint values outside the description's limits (beyond a margin of 2 % of
/// the range, for read-back noise) are an error naming the file, line and
/// joint: a value there is a unit or column mistake, or a pose the robot
/// cannot reach. Encoder values are compared through the nominal gear:
/// `q_j = ratio_j · h_j + Σ coupling · h_motor` (a SCARA's ball-screw
/// spline moves joint 3 with motor 4, so its encoder column alone may leave
/// the joint's range while the joint does not).
pub fn check_limits(obs: &[Observation], robot: &Polygon, file: &str, units: Units) -> Result<()> {
    // Quoted in the file's units, rounded to 1e-6 of them.
    let tidy = |v: f64| (v * 1e6).round() / 1e6;
    for o in obs {
        for (j, (v, jt)) in o.q.iter().zip(&robot.joints).enumerate() {
            let Some([lo, hi]) = jt.limits else { continue };
            let coupled: f64 = robot
                .couplings
                .iter()
                .filter(|c| c.joint == j)
                .filter_map(|c| o.q.get(c.motor).map(|h| c.value * h))
                .sum();
            let q = v * jt.gear.ratio + coupled;
            let margin = 0.02 * (hi - lo);
            if q < lo - margin || q > hi + margin {
                let prismatic = jt.kind == crate::model::polygon::JointKind::Prismatic;
                let (qv, unit) = units.joint(prismatic, q);
                let (a, b) = (units.joint(prismatic, lo).0, units.joint(prismatic, hi).0);
                // Radians hold no revolute value beyond a few turns: a file
                // of degrees read as radians says so (only where a value is
                // out of limits anyway).
                let largest = obs
                    .iter()
                    .filter_map(|o| o.q.get(j))
                    .fold(0.0f64, |m, v| m.max(v.abs()));
                let hint = if !prismatic
                    && units.angle == 1.0
                    && largest > 2.0 * std::f64::consts::TAU
                {
                    format!(
                        "; joint {}'s values reach {} rad: they look like degrees (--angle-unit deg)",
                        jt.name,
                        tidy(largest)
                    )
                } else {
                    String::new()
                };
                return Err(Error::data(
                    file,
                    o.line,
                    format!(
                        "joint {} '{}' = {} {unit} is outside its limits [{}, {}] {unit} (--allow-outside-limits to accept){hint}",
                        j + 1,
                        jt.name,
                        tidy(qv),
                        tidy(a),
                        tidy(b)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A column read twice, or a joint given by name and by `q{i}`, is an
/// error: which copy counts would be a guess.
fn check_columns(header: &[String], robot: &Polygon, file: &str) -> Result<()> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let read = |h: &str| {
        let numbered = |p: &str| {
            h.strip_prefix(p)
                .is_some_and(|r| r.chars().all(|c| c.is_ascii_digit()))
        };
        robot.joints.iter().any(|j| j.name == h)
            || (numbered("q") && h.len() > 1)
            || ["x", "y", "z"].iter().any(|a| numbered(a))
            || h == "split"
            || h.starts_with("dir_")
    };
    for (i, h) in header.iter().enumerate() {
        if read(h)
            && let Some(j) = header[..i].iter().position(|g| g == h)
        {
            return Err(Error::data(
                file,
                1,
                format!(
                    "column '{h}' appears twice (columns {} and {})",
                    j + 1,
                    i + 1
                ),
            ));
        }
    }
    for (i, j) in robot.joints.iter().enumerate() {
        let alt = format!("q{}", i + 1);
        if j.name != alt && col(&j.name).is_some() && col(&alt).is_some() {
            return Err(Error::data(
                file,
                1,
                format!(
                    "joint {} is given twice: columns '{}' and '{alt}'",
                    i + 1,
                    j.name
                ),
            ));
        }
    }
    Ok(())
}

/// Line numbers of csv records from their byte offsets: the csv reader's own
/// line count is wrong with CRLF line ends (it reports the first data row as
/// line 1), and a record's offset can sit on the line end (or blank lines)
/// before it.
struct LineIndex<'a> {
    bytes: &'a [u8],
    newlines: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    fn new(text: &'a str) -> Self {
        let bytes = text.as_bytes();
        let newlines = (0..bytes.len()).filter(|&i| bytes[i] == b'\n').collect();
        LineIndex { bytes, newlines }
    }
    /// 1-based line of the record at `p` (0 if unknown).
    fn line(&self, p: Option<&csv::Position>) -> usize {
        p.map_or(0, |p| {
            let mut b = (p.byte() as usize).min(self.bytes.len());
            while b < self.bytes.len() && matches!(self.bytes[b], b'\r' | b'\n') {
                b += 1;
            }
            1 + self.newlines.partition_point(|&n| n < b)
        })
    }
}

/// Reads a measurement CSV for the joints of `robot`.
pub fn read_csv(path: &Path, robot: &Polygon, units: Units) -> Result<Measurements> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&file, e))?;
    parse_csv(&text, &file, robot, units)
}

/// Parses measurement CSV text; `file` names it in errors.
pub fn parse_csv(text: &str, file: &str, robot: &Polygon, units: Units) -> Result<Measurements> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| Error::data(file, 1, format!("cannot read the header: {e}")))?
        .iter()
        .map(|s| s.to_string())
        .collect();
    check_columns(&header, robot, file)?;
    let cols = Columns {
        joints: joint_columns(&header, robot, file)?,
        points: point_columns(&header, file)?,
        split: header.iter().position(|h| h == "split"),
        dirs: direction_columns(&header, robot, file)?,
    };
    let lines = LineIndex::new(text);
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            Error::data(
                file,
                lines.line(e.position()),
                format!("malformed row: {e}"),
            )
        })?;
        let line = lines.line(rec.position());
        rows.push(parse_row(&rec, line, &header, &cols, robot, units, file)?);
    }
    if rows.is_empty() {
        return Err(Error::data(file, 0, "no data rows".to_string()));
    }
    // Approach directions: a `dir_<joint>` column where the file has one,
    // else the sign of the joint's last move in the file's row order (the
    // order in which the poses were visited).
    let order = sequence_signs(rows.iter().map(|(_, o)| o.q.as_slice()));
    for ((_, o), d) in rows.iter_mut().zip(order) {
        for (a, d) in o.approach.iter_mut().zip(d) {
            if a.is_nan() {
                *a = d;
            }
        }
    }
    Ok(Measurements {
        rows,
        points: cols.points.len(),
        point_numbers: (1..=cols.points.len()).collect(),
        has_split: cols.split.is_some(),
        file: file.to_string(),
        units,
    })
}

/// Where the joint, point, split and approach-direction columns are.
struct Columns {
    joints: Vec<usize>,
    points: Vec<[usize; 3]>,
    split: Option<usize>,
    dirs: Vec<Option<usize>>,
}

/// The `dir_<joint>` (or `dir_q{i}`) column of every joint, if any: the
/// sign of the joint's last move before the pose (−1, 0, +1). A `dir_`
/// column that names no joint is an error.
fn direction_columns(header: &[String], robot: &Polygon, file: &str) -> Result<Vec<Option<usize>>> {
    let mut dirs = vec![None; robot.joints.len()];
    for (c, h) in header.iter().enumerate() {
        let Some(name) = h.strip_prefix("dir_") else {
            continue;
        };
        let j = robot
            .joints
            .iter()
            .enumerate()
            .position(|(i, j)| j.name == name || format!("q{}", i + 1) == name)
            .ok_or_else(|| {
                Error::data(
                    file,
                    1,
                    format!("column '{h}': no joint named '{name}' (a direction column is dir_<joint> or dir_q<i>)"),
                )
            })?;
        if let Some(c0) = dirs[j] {
            return Err(Error::data(
                file,
                1,
                format!(
                    "joint {} has two direction columns ('{}' and '{h}')",
                    j + 1,
                    header[c0]
                ),
            ));
        }
        dirs[j] = Some(c);
    }
    Ok(dirs)
}

/// The column of every joint (by name, else `q{i}`).
fn joint_columns(header: &[String], robot: &Polygon, file: &str) -> Result<Vec<usize>> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let n = robot.joints.len();
    let mut jcols = Vec::with_capacity(n);
    for (i, j) in robot.joints.iter().enumerate() {
        let alt = format!("q{}", i + 1);
        match col(&j.name).or_else(|| col(&alt)) {
            Some(c) => jcols.push(c),
            None => {
                return Err(Error::data(
                    file,
                    1,
                    format!(
                        "missing joint column '{}' (or '{alt}'): the robot has {n} joints",
                        j.name
                    ),
                ));
            }
        }
    }
    let extra = format!("q{}", n + 1);
    if col(&extra).is_some() {
        return Err(Error::data(
            file,
            1,
            format!("column '{extra}' but the robot has {n} joints"),
        ));
    }
    Ok(jcols)
}

/// The `x,y,z` columns of every measured point (`x,y,z` or `x1,y1,z1,…`).
fn point_columns(header: &[String], file: &str) -> Result<Vec<[usize; 3]>> {
    let col = |name: &str| header.iter().position(|h| h == name);
    let mut pcols: Vec<[usize; 3]> = Vec::new();
    let xyz = ["x", "y", "z"].map(&col);
    if xyz.iter().any(|c| c.is_some()) {
        match xyz {
            [Some(a), Some(b), Some(c)] => pcols.push([a, b, c]),
            _ => {
                return Err(Error::data(
                    file,
                    1,
                    "point columns x, y, z must all be present".to_string(),
                ));
            }
        }
        if col("x1").is_some() {
            return Err(Error::data(
                file,
                1,
                "use either x,y,z or x1,y1,z1,…, not both".to_string(),
            ));
        }
    } else {
        for k in 1.. {
            let names = ["x", "y", "z"].map(|a| format!("{a}{k}"));
            let cs = names.clone().map(|nm| col(&nm));
            if cs.iter().all(|c| c.is_none()) {
                break;
            }
            match cs {
                [Some(a), Some(b), Some(c)] => pcols.push([a, b, c]),
                _ => {
                    return Err(Error::data(
                        file,
                        1,
                        format!(
                            "point {k}: columns {} must all be present",
                            names.join(", ")
                        ),
                    ));
                }
            }
        }
    }
    if pcols.is_empty() {
        return Err(Error::data(
            file,
            1,
            "missing point columns: x,y,z or x1,y1,z1,…".to_string(),
        ));
    }
    Ok(pcols)
}

/// Largest measured coordinate accepted (m): beyond it a value is a unit or
/// column mistake, not a measurement.
pub const MAX_COORDINATE: f64 = 1e4;

/// A cell as quoted in an error: at most 80 characters.
fn quoted(s: &str) -> String {
    match s.char_indices().nth(80) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// One data row: its split and its observation in SI units.
fn parse_row(
    rec: &csv::StringRecord,
    line: usize,
    header: &[String],
    cols: &Columns,
    robot: &Polygon,
    units: Units,
    file: &str,
) -> Result<(Split, Observation)> {
    let (jcols, pcols, split_col) = (&cols.joints, &cols.points, cols.split);
    let n = jcols.len();
    let cell = |c: usize| rec.get(c).unwrap_or("");
    let number = |c: usize| -> Result<Option<f64>> {
        let s = cell(c);
        if s.is_empty() {
            return Ok(None);
        }
        let v: f64 = s.parse().map_err(|_| {
            Error::data(
                file,
                line,
                format!("column '{}': '{}' is not a number", header[c], quoted(s)),
            )
        })?;
        if !v.is_finite() {
            return Err(Error::data(
                file,
                line,
                format!("column '{}': '{}' is not finite", header[c], quoted(s)),
            ));
        }
        Ok(Some(v))
    };
    let mut q = Vec::with_capacity(n);
    for (i, &c) in jcols.iter().enumerate() {
        let v = number(c)?.ok_or_else(|| {
            Error::data(
                file,
                line,
                format!("column '{}': empty joint value", header[c]),
            )
        })?;
        q.push(match robot.joints[i].kind {
            JointKind::Revolute => v * units.angle,
            JointKind::Prismatic => v * units.length,
        });
    }
    let mut points = Vec::with_capacity(pcols.len());
    for (k, cs) in pcols.iter().enumerate() {
        let v = [number(cs[0])?, number(cs[1])?, number(cs[2])?];
        for (c, x) in cs.iter().zip(v) {
            if let Some(x) = x
                && (x * units.length).abs() > MAX_COORDINATE
            {
                return Err(Error::data(
                    file,
                    line,
                    format!(
                        "column '{}': {:.3e} m from the measuring frame's origin, beyond any measuring range (at most {MAX_COORDINATE} m)",
                        header[*c],
                        (x * units.length).abs()
                    ),
                ));
            }
        }
        points.push(match v {
            [Some(x), Some(y), Some(z)] => Some(Point3::new(x, y, z) * units.length),
            [None, None, None] => None,
            _ => {
                return Err(Error::data(
                    file,
                    line,
                    format!("point {}: some coordinates are empty, others not", k + 1),
                ));
            }
        });
    }
    let split = split_of(split_col.map(cell), line, file)?;
    let approach = directions(rec, line, header, &cols.dirs, file)?;
    Ok((
        split,
        Observation {
            q,
            points,
            line,
            approach,
        },
    ))
}

/// The split of a row from its `split` cell (`ident` without the column).
fn split_of(cell: Option<&str>, line: usize, file: &str) -> Result<Split> {
    match cell.map(str::to_ascii_lowercase).as_deref() {
        None | Some("ident") => Ok(Split::Ident),
        Some("verif") => Ok(Split::Verif),
        Some(o) => Err(Error::data(
            file,
            line,
            format!("column 'split': '{o}' is neither 'ident' nor 'verif'"),
        )),
    }
}

/// The `dir_<joint>` cells of a row (−1, 0, 1), NaN for a joint without a
/// direction column (filled in from the row order by [`parse_csv`]).
fn directions(
    rec: &csv::StringRecord,
    line: usize,
    header: &[String],
    dirs: &[Option<usize>],
    file: &str,
) -> Result<Vec<f64>> {
    dirs.iter()
        .map(|c| {
            let Some(c) = *c else { return Ok(f64::NAN) };
            let cell = rec.get(c).unwrap_or("");
            match cell.parse::<f64>() {
                Ok(v) if v == 1.0 || v == -1.0 || v == 0.0 => Ok(v),
                _ => Err(Error::data(
                    file,
                    line,
                    format!(
                        "column '{}': '{}' is not a move direction (-1, 0 or 1)",
                        header[c],
                        quoted(cell)
                    ),
                )),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot_toml::parse_toml;

    /// A finite but absurd coordinate is an error naming the line.
    #[test]
    fn absurd_coordinates_name_the_line() {
        let e = parse_csv(
            "a,b,x,y,z\n0,1,2,1e308,3\n",
            "d.csv",
            &robot(),
            Units::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("d.csv:2: column 'y': 1.000e308 m"), "{e}");
    }

    /// A bad cell is quoted, cut at 80 characters: a 2 MB cell gives a
    /// short error line.
    #[test]
    fn long_bad_cells_are_cut() {
        let cell = "z".repeat(2_000_000);
        let text = format!("a,b,x,y,z\n0,1,2,{cell},3\n");
        let e = parse_csv(&text, "d.csv", &robot(), Units::default())
            .unwrap_err()
            .to_string();
        assert!(e.len() < 200, "{} characters", e.len());
        assert!(e.starts_with("d.csv:2: column 'y': 'zzz"), "{e}");
        assert!(e.contains("…' is not a number"), "{e}");
    }

    fn robot() -> Polygon {
        parse_toml(&crate::test_support::rp(), "rp.toml").unwrap()
    }

    #[test]
    fn reads_units_points_and_split() {
        let text = "a,q2,x1,y1,z1,x2,y2,z2,split\n90,100,1,2,3,,,,ident\n0,0,1,2,3,4,5,6,verif\n";
        let units = Units::parse("mm", "deg").unwrap();
        let m = parse_csv(text, "d.csv", &robot(), units).unwrap();
        assert_eq!(m.points, 2);
        let id = m.of(Split::Ident);
        assert_eq!(id.len(), 1);
        assert!((id[0].q[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((id[0].q[1] - 0.1).abs() < 1e-15);
        assert_eq!(id[0].points[1], None);
        assert_eq!(
            m.of(Split::Verif)[0].points[1],
            Some(Point3::new(0.004, 0.005, 0.006))
        );
    }

    /// Approach directions: from the row order (0 first, a joint that did
    /// not move keeps its sign), or from a `dir_<joint>` column; a bad
    /// direction or an unknown joint is an error naming the column.
    #[test]
    fn approach_directions_from_order_or_columns() {
        let text = "a,q2,x,y,z\n0,0,1,2,3\n10,0,1,2,3\n5,0,1,2,3\n5,-1,1,2,3\n";
        let m = parse_csv(text, "d.csv", &robot(), Units::default()).unwrap();
        let d: Vec<Vec<f64>> = m.rows.iter().map(|r| r.1.approach.clone()).collect();
        assert_eq!(
            d,
            [[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [-1.0, -1.0]].map(|v| v.to_vec())
        );
        let text = "a,q2,x,y,z,dir_q2\n0,0,1,2,3,1\n10,0,1,2,3,-1\n";
        let m = parse_csv(text, "d.csv", &robot(), Units::default()).unwrap();
        assert_eq!(m.rows[0].1.approach, [0.0, 1.0]);
        assert_eq!(m.rows[1].1.approach, [1.0, -1.0]);
        let bad = "a,q2,x,y,z,dir_q2\n0,0,1,2,3,2\n";
        let e = parse_csv(bad, "d.csv", &robot(), Units::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("d.csv:2") && e.contains("'dir_q2': '2' is not a move direction"),
            "{e}"
        );
        let unknown = "a,q2,x,y,z,dir_zz\n0,0,1,2,3,1\n";
        let e = parse_csv(unknown, "d.csv", &robot(), Units::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("no joint named 'zz'"), "{e}");
    }

    #[test]
    fn line_numbers_are_right_with_crlf_line_ends() {
        let robot = Polygon {
            joints: vec![],
            ..Polygon::default()
        };
        for text in [
            "x,y,z\n1,2,3\n4,5,6\n",
            "x,y,z\r\n1,2,3\r\n4,5,6\r\n",
            "x,y,z\r\n\r\n1,2,3\r\n4,5,6",
        ] {
            let m = parse_csv(text, "f.csv", &robot, Units::default()).unwrap();
            let lines: Vec<usize> = m.rows.iter().map(|r| r.1.line).collect();
            let want = if text.contains("\r\n\r\n") {
                [3, 4]
            } else {
                [2, 3]
            };
            assert_eq!(lines, want, "{text:?}");
        }
        let e = parse_csv(
            "x,y,z\r\n1,2,3\r\n4,five,6\r\n",
            "f.csv",
            &robot,
            Units::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("f.csv:3:"), "{e}");
    }

    #[test]
    fn bad_files_name_file_line_and_column() {
        let cases = [
            (
                "a,x,y,z\n0,1,2,3\n",
                "d.csv:1: missing joint column 'b' (or 'q2')",
            ),
            (
                "a,b,x,y,z\n0,1,2,oops,3\n",
                "d.csv:2: column 'y': 'oops' is not a number",
            ),
            (
                "a,b,x,y,z\n0,1,2,NaN,3\n",
                "d.csv:2: column 'y': 'NaN' is not finite",
            ),
            (
                "q1,q2,q3,x,y,z\n0,1,2,3,4,5\n",
                "d.csv:1: column 'q3' but the robot has 2 joints",
            ),
            (
                "a,b,x,y\n0,1,2,3\n",
                "d.csv:1: point columns x, y, z must all be present",
            ),
            ("a,b,x,y,z\n0,1,2,3\n", "d.csv:2: malformed row"),
            (
                "a,b,x,y,z,split\n0,1,2,3,4,test\n",
                "d.csv:2: column 'split'",
            ),
        ];
        for (text, want) in cases {
            let e = parse_csv(text, "d.csv", &robot(), Units::default())
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(want), "got '{e}', want '{want}'");
            assert!(!e.contains('\n'), "one line: {e}");
        }
    }
}
