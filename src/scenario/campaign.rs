//! Campaigns: a base scenario and a grid of overrides, expanded into one
//! named scenario per cell of the grid (the Cartesian product of the listed
//! values, the first key varying slowest).
//!
//! ```toml
//! name = "instruments"           # optional: the file stem
//! base = "six_axis.toml"         # relative to the campaign file
//! [grid]
//! "measurement.sigma_arcsec" = [0.25, 0.5, 1, 2]
//! "poses.identification" = [30, 50, 100, 200]
//! ```
//!
//! A key is a dotted path into the scenario (`seed`, `truth.friction.a2`,
//! `measurement.stations.0.position` — a number indexes an array of
//! tables). Each cell's scenario text is the base with its values set, its
//! `name` set to the cell's name and its `robot` path rewritten to stay
//! valid from the cell's results directory, where it is written as
//! `scenario.toml` so the cell can be re-run alone.

use crate::error::{Error, Result};
use crate::scenario::check::bad;
use serde::{Deserialize, Serialize};
use std::path::{Component, Path, PathBuf};

/// The most cells a campaign may expand to.
pub const MAX_CELLS: usize = 10_000;

/// A read campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Name (`name`, else the file stem): `results/<name>/`.
    pub name: String,
    /// The campaign file.
    pub file: PathBuf,
    /// The base scenario file, resolved.
    pub base: PathBuf,
    /// The grid: keys and their values, in file order.
    pub grid: Vec<(String, Vec<toml::Value>)>,
}

/// One cell of a campaign.
#[derive(Debug, Clone)]
pub struct CampaignCell {
    /// Name: `c<k>_<key>-<value>_…` (the last segment of each key that
    /// takes more than one value).
    pub name: String,
    /// The grid values of this cell, as `(key, value)`.
    pub values: Vec<(String, toml::Value)>,
    /// The scenario text.
    pub text: String,
}

/// Whether the TOML `text` is a campaign (it has `base` and `[grid]`)
/// rather than a scenario.
pub fn is_campaign(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .is_ok_and(|t| t.contains_key("grid") && t.contains_key("base"))
}

fn desc(file: &str, m: impl Into<String>) -> Error {
    Error::description(file, m)
}

/// Reads a campaign file.
pub fn load(path: &Path) -> Result<Campaign> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(&file, e))?;
    let t: toml::Table = toml::from_str(&text)
        .map_err(|e| crate::model::robot_toml::toml_error(&text, &file, &e))?;
    for k in t.keys() {
        if !["name", "base", "grid"].contains(&k.as_str()) {
            return Err(bad(
                &file,
                k,
                "unknown key (a campaign has name, base and [grid])",
            ));
        }
    }
    let name = match t.get("name") {
        None => path
            .file_stem()
            .map_or("campaign".into(), |s| s.to_string_lossy().into_owned()),
        Some(toml::Value::String(s)) => s.clone(),
        Some(_) => return Err(bad(&file, "name", "must be a string")),
    };
    if name.is_empty() || name.contains(['/', '\\']) || name == "." || name == ".." {
        return Err(bad(
            &file,
            "name",
            format!("'{name}' cannot name a results directory"),
        ));
    }
    let Some(toml::Value::String(b)) = t.get("base") else {
        return Err(bad(&file, "base", "must be the path of the base scenario"));
    };
    // Lexically normalised, so the campaign's table names
    // `scenarios/scara.toml`, not `scenarios/campaigns/../scara.toml`.
    let base = normalise(&path.parent().unwrap_or(Path::new(".")).join(b));
    if !base.is_file() {
        return Err(bad(
            &file,
            "base",
            format!("no scenario file at {}", base.display()),
        ));
    }
    let Some(toml::Value::Table(g)) = t.get("grid") else {
        return Err(bad(
            &file,
            "grid",
            "must be a table of keys and value lists",
        ));
    };
    let mut grid = Vec::new();
    let mut cells = 1usize;
    for (k, v) in g {
        let key = format!("grid.\"{k}\"");
        let toml::Value::Array(values) = v else {
            return Err(bad(&file, &key, "must be a list of values"));
        };
        if values.is_empty() {
            return Err(bad(&file, &key, "lists no values"));
        }
        if k == "name" || k == "robot" {
            return Err(bad(
                &file,
                &key,
                "cannot be varied (a cell's name and robot path are set by the campaign)",
            ));
        }
        cells = cells.saturating_mul(values.len());
        grid.push((k.clone(), values.clone()));
    }
    if grid.is_empty() {
        return Err(bad(&file, "grid", "lists no keys"));
    }
    if cells > MAX_CELLS {
        return Err(bad(
            &file,
            "grid",
            format!("expands to {cells} cells, more than {MAX_CELLS}"),
        ));
    }
    Ok(Campaign {
        name,
        file: path.to_path_buf(),
        base,
        grid,
    })
}

/// `value` as part of a directory name.
fn label(v: &toml::Value) -> String {
    let s = match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Sets the dotted `key` of `t` to `v`; the tables on the way are created
/// where the base leaves them out (at their defaults).
fn set(t: &mut toml::Table, key: &str, v: toml::Value) -> std::result::Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    set_in(t, &parts, v)
}

fn set_in(t: &mut toml::Table, parts: &[&str], v: toml::Value) -> std::result::Result<(), String> {
    let (first, rest) = parts.split_first().ok_or("an empty key")?;
    if rest.is_empty() {
        t.insert(first.to_string(), v);
        return Ok(());
    }
    let next = t
        .entry(first.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    set_value(next, first, rest, v)
}

fn set_value(
    cur: &mut toml::Value,
    at: &str,
    parts: &[&str],
    v: toml::Value,
) -> std::result::Result<(), String> {
    match cur {
        toml::Value::Table(m) => set_in(m, parts, v),
        toml::Value::Array(a) => {
            let (first, rest) = parts.split_first().ok_or("an empty key")?;
            let n = a.len();
            let k = first
                .parse::<usize>()
                .ok()
                .filter(|&k| k < n)
                .ok_or_else(|| format!("'{first}' is not an index of the {n} entries of '{at}'"))?;
            if rest.is_empty() {
                a[k] = v;
                Ok(())
            } else {
                set_value(&mut a[k], first, rest, v)
            }
        }
        _ => Err(format!("'{at}' is a value, not a table")),
    }
}

/// `p` with `.` and `..` removed lexically (a leading `..` of a relative
/// path is kept).
pub fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                let last = out.components().next_back();
                if matches!(last, None | Some(Component::ParentDir)) {
                    out.push("..");
                } else {
                    out.pop();
                }
            }
            other => out.push(other),
        }
    }
    out
}

/// The path of `target` relative to the directory `from` (both absolute).
fn relative(target: &Path, from: &Path) -> PathBuf {
    let t: Vec<Component> = target.components().collect();
    let f: Vec<Component> = from.components().collect();
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

impl Campaign {
    /// The cells of the campaign, whose results go to `out/<cell name>/`.
    pub fn expand(&self, out: &Path, overrides: &Overrides) -> Result<Vec<CampaignCell>> {
        let file = self.file.display().to_string();
        let bfile = self.base.display().to_string();
        let text = std::fs::read_to_string(&self.base).map_err(|e| Error::io(&bfile, e))?;
        let base: toml::Table = toml::from_str(&text)
            .map_err(|e| crate::model::robot_toml::toml_error(&text, &bfile, &e))?;
        let robot = match base.get("robot") {
            Some(toml::Value::String(r)) => {
                let p = self.base.parent().unwrap_or(Path::new(".")).join(r);
                std::fs::canonicalize(&p)
                    .map_err(|e| bad(&bfile, "robot", format!("{}: {e}", p.display())))?
            }
            _ => {
                return Err(bad(
                    &bfile,
                    "robot",
                    "missing: the path of the robot description",
                ));
            }
        };
        let out_abs = normalise(
            &std::path::absolute(out).map_err(|e| Error::io(out.display().to_string(), e))?,
        );
        let n: usize = self.grid.iter().map(|(_, v)| v.len()).product();
        let width = (n - 1).to_string().len();
        let mut cells = Vec::with_capacity(n);
        for k in 0..n {
            // Mixed radix, the first key slowest.
            let mut rem = k;
            let mut idx = vec![0; self.grid.len()];
            for (j, (_, vals)) in self.grid.iter().enumerate().rev() {
                idx[j] = rem % vals.len();
                rem /= vals.len();
            }
            let values: Vec<(String, toml::Value)> = self
                .grid
                .iter()
                .zip(&idx)
                .map(|((key, vals), &i)| (key.clone(), vals[i].clone()))
                .collect();
            let mut name = format!("c{k:0width$}");
            // Keys with one value are the same for every cell: not named.
            let named = values
                .iter()
                .zip(&self.grid)
                .filter(|(_, (_, vals))| vals.len() > 1)
                .map(|(kv, _)| kv);
            for (key, v) in named {
                let last = key.rsplit('.').next().unwrap_or(key);
                name.push_str(&format!(
                    "_{}-{}",
                    label(&toml::Value::String(last.into())),
                    label(v)
                ));
            }
            let mut t = base.clone();
            for (key, v) in &values {
                set(&mut t, key, v.clone())
                    .map_err(|m| bad(&file, &format!("grid.\"{key}\""), m))?;
            }
            let forced = overrides.keys();
            for (key, v) in &forced {
                set(&mut t, key, v.clone()).map_err(|m| bad(&file, key, m))?;
            }
            t.insert("name".into(), toml::Value::String(name.clone()));
            let rel = relative(&robot, &out_abs.join(&name));
            t.insert(
                "robot".into(),
                toml::Value::String(rel.display().to_string()),
            );
            let pairs = |kv: &[(String, toml::Value)]| {
                kv.iter()
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let run_with = if forced.is_empty() {
                String::new()
            } else {
                format!("; run with{} ({})", overrides.flags(), pairs(&forced))
            };
            let header = format!(
                "# Cell {k} of campaign '{}' ({}): {} with {}{run_with}.\n",
                self.name,
                self.file.display(),
                self.base.display(),
                pairs(&values)
            );
            let body = toml::to_string(&t).map_err(|e| {
                desc(
                    &file,
                    format!("cell {name}: cannot write its scenario: {e}"),
                )
            })?;
            cells.push(CampaignCell {
                name,
                values,
                text: header + &body,
            });
        }
        Ok(cells)
    }
}

/// The command line's overrides of every cell of a run (`bench run
/// --robots/--plans/--select`): written into each cell's `scenario.toml`
/// (so it reproduces what ran) and into the campaign's reproduction
/// command.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Overrides {
    /// `--robots`: `monte_carlo.robots`.
    pub robots: Option<usize>,
    /// `--plans`: `monte_carlo.plans`.
    pub plans: Option<usize>,
    /// `--select`: `identify.select`.
    pub select: Option<String>,
}

impl Overrides {
    /// The scenario keys the overrides set, with their values.
    pub fn keys(&self) -> Vec<(String, toml::Value)> {
        let mut v = Vec::new();
        if let Some(r) = self.robots {
            v.push(("monte_carlo.robots".into(), toml::Value::Integer(r as i64)));
        }
        if let Some(p) = self.plans {
            v.push(("monte_carlo.plans".into(), toml::Value::Integer(p as i64)));
        }
        if let Some(s) = &self.select {
            v.push(("identify.select".into(), toml::Value::String(s.clone())));
        }
        v
    }

    /// The flags as typed (` --robots 2 --select rank`; empty without).
    pub fn flags(&self) -> String {
        let mut f = String::new();
        if let Some(r) = self.robots {
            f.push_str(&format!(" --robots {r}"));
        }
        if let Some(p) = self.plans {
            f.push_str(&format!(" --plans {p}"));
        }
        if let Some(s) = &self.select {
            f.push_str(&format!(" --select {s}"));
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dotted_keys_set_tables_and_arrays() {
        let mut t: toml::Table = toml::from_str(
            "seed = 1\n[measurement]\nsigma_arcsec = 0.5\n[[measurement.stations]]\nposition = [1.0, 2.0, 3.0]\n",
        )
        .unwrap();
        set(&mut t, "seed", toml::Value::Integer(7)).unwrap();
        set(&mut t, "measurement.sigma_arcsec", toml::Value::Float(2.0)).unwrap();
        set(
            &mut t,
            "measurement.stations.0.yaw_deg",
            toml::Value::Float(10.0),
        )
        .unwrap();
        set(&mut t, "poses.candidates", toml::Value::Integer(100)).unwrap();
        assert_eq!(t["seed"].as_integer(), Some(7));
        assert_eq!(t["measurement"]["sigma_arcsec"].as_float(), Some(2.0));
        assert_eq!(
            t["measurement"]["stations"][0]["yaw_deg"].as_float(),
            Some(10.0)
        );
        assert_eq!(t["poses"]["candidates"].as_integer(), Some(100));
        let e = set(
            &mut t,
            "measurement.stations.3.yaw_deg",
            toml::Value::Float(1.0),
        );
        assert!(e.unwrap_err().contains("not an index"));
        let e = set(&mut t, "seed.x", toml::Value::Float(1.0));
        assert!(e.unwrap_err().contains("is a value"));
    }

    #[test]
    fn relative_paths_climb_to_the_common_prefix() {
        assert_eq!(
            relative(Path::new("/a/b/robots/r.toml"), Path::new("/a/results/c/x")),
            PathBuf::from("../../../b/robots/r.toml")
        );
        assert_eq!(normalise(Path::new("/a/./b/../c")), PathBuf::from("/a/c"));
        assert_eq!(
            normalise(Path::new("../x/../../y")),
            PathBuf::from("../../y")
        );
        assert_eq!(
            normalise(Path::new("./robots/r.toml")),
            PathBuf::from("robots/r.toml")
        );
    }
}
