//! The cells of a campaign side by side: per cell its grid values, the mean
//! verification error of the final (compensation) code with its standard
//! error over the robots and bootstrap 95 % interval, the uncalibrated mean,
//! and the positioning error after compensation — `campaign.md`,
//! `campaign.csv` and `campaign.svg` (the final mean against the first grid
//! key, one line per combination of the others, 95 % intervals as bars).

use crate::bench::table::Summary;
use crate::error::{Error, Result};
use crate::report::plots;
use crate::report::table::Table;
use crate::scenario::campaign::{Campaign, CampaignCell};
use plotters::prelude::*;

/// Every file a campaign writes into its directory (besides the cells').
pub const OUTPUTS: [&str; 3] = ["campaign.md", "campaign.csv", "campaign.svg"];

/// A grid value for a table cell (no commas: arrays are space-separated).
fn value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.replace(',', ";"),
        other => other.to_string().replace(", ", " ").replace(',', " "),
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("".into(), |v| format!("{v:.6}"))
}

/// The final row (the compensation code) of a summary.
fn final_row(s: &Summary) -> Option<&crate::bench::table::Row> {
    s.rows.iter().find(|r| r.code == s.compensation.code)
}

/// The campaign table (one row per cell).
fn table(c: &Campaign, cells: &[(CampaignCell, Summary)]) -> Table {
    let mut head: Vec<String> = vec!["cell".into()];
    head.extend(c.grid.iter().map(|(k, _)| k.clone()));
    head.extend(
        [
            "code",
            "mean_mm",
            "mean_se_mm",
            "mean_ci95_lo_mm",
            "mean_ci95_hi_mm",
            "p95_mm",
            "uncalibrated_mean_mm",
            "compensated_mean_mm",
            "compensated_se_mm",
            "robots",
        ]
        .map(String::from),
    );
    let refs: Vec<&str> = head.iter().map(String::as_str).collect();
    let mut t = Table::new(&refs);
    for (cell, s) in cells {
        let mut row: Vec<String> = vec![cell.name.clone()];
        row.extend(cell.values.iter().map(|(_, v)| value(v)));
        let f = final_row(s);
        let u = f.map(|r| &r.uncertainty);
        let ci = u.and_then(|u| u.mean_ci95_mm);
        row.extend([
            s.compensation.code.clone(),
            opt(f.map(|r| r.mean_mm)),
            opt(u.and_then(|u| u.mean_se_mm)),
            opt(ci.map(|c| c[0])),
            opt(ci.map(|c| c[1])),
            opt(f.map(|r| r.p95_mm)),
            format!("{:.6}", s.uncalibrated.mean_mm),
            format!("{:.6}", s.compensation.after_mean_mm),
            opt(s.compensation.uncertainty.mean_se_mm),
            s.robots.to_string(),
        ]);
        t.row(row);
    }
    t
}

/// `campaign.md`, `campaign.csv`, `campaign.svg`.
/// `flags` are the command line's overrides (` --robots 2`), part of the
/// reproduction command.
pub fn render(
    c: &Campaign,
    cells: &[(CampaignCell, Summary)],
    flags: &str,
) -> Result<Vec<(String, String)>> {
    let t = table(c, cells);
    let mut md = format!(
        "# Campaign {} — {} cells\n\n`bench run {}{flags}`: base scenario `{}`, grid {}. Per cell the final code's mean verification error over every robot's points, its standard error over the robots (± SE) and bootstrap 95 % interval; the cells' own tables are in their directories, with the scenario that reproduces each alone (`scenario.toml`). Cells with the same seed share their true robots (common random numbers), so the difference between two such cells is known far better than either cell's SE suggests.\n\n",
        c.name,
        cells.len(),
        c.file.display(),
        c.base.display(),
        c.grid
            .iter()
            .map(|(k, v)| format!(
                "`{k}` ∈ [{}]",
                v.iter().map(value).collect::<Vec<_>>().join(", ")
            ))
            .collect::<Vec<_>>()
            .join(" × ")
    );
    md.push_str(&t.markdown());
    Ok(vec![
        ("campaign.md".into(), md),
        ("campaign.csv".into(), t.csv()),
        ("campaign.svg".into(), svg(c, cells)?),
    ])
}

/// The plotted lines: cells sharing the values of keys 1.. (cells are in
/// grid order, the first key slowest, so line `k` holds cells k, k + m, …),
/// named by the keys that take more than one value.
fn series(c: &Campaign, cells: &[(CampaignCell, Summary)], m: usize) -> Vec<(String, Vec<Point>)> {
    let nx = c.grid[0].1.len();
    (0..m)
        .map(|k| {
            // Keys with one value are the same for every line: not named.
            let name = cells[k].0.values[1..]
                .iter()
                .zip(&c.grid[1..])
                .filter(|(_, (_, vals))| vals.len() > 1)
                .map(|((key, v), _)| format!("{} = {}", key, value(v)))
                .collect::<Vec<_>>()
                .join(", ");
            let pts = (0..nx)
                .filter_map(|i| {
                    let s = &cells[i * m + k].1;
                    let r = final_row(s)?;
                    let ci = r.uncertainty.mean_ci95_mm.unwrap_or([r.mean_mm, r.mean_mm]);
                    Some((i, r.mean_mm, ci))
                })
                .collect();
            (name, pts)
        })
        .collect()
}

/// A plotted cell: x index, mean and its 95 % interval (mm).
type Point = (usize, f64, [f64; 2]);

/// The final mean against the first grid key, one line per combination of
/// the other keys, with the bootstrap 95 % intervals as bars.
fn svg(c: &Campaign, cells: &[(CampaignCell, Summary)]) -> Result<String> {
    let (key0, xs) = &c.grid[0];
    let nx = xs.len();
    let m = cells.len() / nx.max(1);
    let series = series(c, cells, m);
    let top = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.2[1]))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-3);
    let code = cells
        .first()
        .map_or(String::new(), |(_, s)| s.compensation.code.clone());
    let mut out = String::new();
    {
        // The legend (one line per value of the other keys) in a column
        // right of the data.
        let named = series.iter().any(|(n, _)| !n.is_empty());
        let width = 800 + if named { plots::LEGEND_W } else { 0 };
        let full = SVGBackend::with_string(&mut out, (width, 480)).into_drawing_area();
        let err = |e: String| Error::Output(format!("campaign SVG: {e}"));
        full.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (root, side) = full.split_horizontally(800);
        let colours: Vec<RGBColor> = (0..series.len())
            .map(|k| plots::PALETTE[k % plots::PALETTE.len()])
            .collect();
        if named {
            let entries: Vec<plots::Series> = series
                .iter()
                .map(|(n, _)| plots::Series::new(n.clone(), Vec::new()))
                .collect();
            plots::legend(&side, &entries, &colours)?;
        }
        let labels: Vec<String> = xs.iter().map(value).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{}: mean error of code {code} (95 % interval)", c.name),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5..(nx as f64 - 0.5), 0.0..top * 1.1)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(key0.as_str())
            .y_desc("mean verification error (mm)")
            .x_labels(nx)
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            })
            .disable_x_mesh()
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (k, (_, pts)) in series.iter().enumerate() {
            let colour = colours[k];
            // Offset the series a little so their bars do not overlap.
            let dx = if m > 1 {
                (k as f64 / (m - 1) as f64 - 0.5) * 0.3
            } else {
                0.0
            };
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|&(i, y, _)| (i as f64 + dx, y)),
                    colour.stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?;
            chart
                .draw_series(pts.iter().map(|&(i, y, ci)| {
                    ErrorBar::new_vertical(i as f64 + dx, ci[0], y, ci[1], colour.filled(), 8)
                }))
                .map_err(|e| err(e.to_string()))?;
        }
        full.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(out)
}
