//! Histograms of error norms: text (like the paper's Fig. 5 and 6) and SVG
//! (plotters).

use crate::error::{Error, Result};
use plotters::prelude::*;
use std::fmt::Write;

/// The bin of `v`: `floor(v / width)`, with a 1e-9 nudge so a value written
/// as a bin edge (0.3 with bins of 0.1) falls in the bin it opens.
fn bin_of(v: f64, width: f64) -> usize {
    (v / width + 1e-9).floor().max(0.0) as usize
}

/// Bin counts of `values` in bins `[i w, (i + 1) w)` from 0 (the last bin
/// holds the maximum).
pub fn bins(values: &[f64], width: f64) -> Vec<usize> {
    let max = values.iter().copied().fold(0.0, f64::max);
    let n = bin_of(max, width) + 1;
    let mut c = vec![0; n];
    for &v in values {
        let b = bin_of(v, width).min(n - 1);
        c[b] += 1;
    }
    c
}

/// A bin width that gives 10–40 bins: 0.05, 0.1, 0.2, 0.5 mm, …
pub fn bin_width(values: &[f64]) -> f64 {
    let max = values.iter().copied().fold(0.0, f64::max);
    for w in [0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0] {
        if max / w <= 40.0 {
            return w;
        }
    }
    10.0
}

/// The histogram as text: one line per bin, `[lo, hi) count bar`, the bar
/// scaled to at most 60 characters.
pub fn text(title: &str, values: &[f64], width: f64) -> String {
    let c = bins(values, width);
    let top = c.iter().copied().max().unwrap_or(0).max(1);
    let mut s = format!(
        "{title}\n{} error norms, bins of {width} mm\n\n",
        values.len()
    );
    for (i, &n) in c.iter().enumerate() {
        let bar = "#".repeat((n * 60).div_ceil(top));
        let _ = writeln!(
            s,
            "{:6.2}–{:6.2} mm {:5} {bar}",
            i as f64 * width,
            (i + 1) as f64 * width,
            n
        );
    }
    s
}

/// The histogram as an SVG document.
pub fn svg(title: &str, values: &[f64], width: f64) -> Result<String> {
    let c = bins(values, width);
    let top = c.iter().copied().max().unwrap_or(0).max(1) as f64;
    let xmax = c.len() as f64 * width;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (800, 480)).into_drawing_area();
        let err = |e: String| Error::Output(format!("histogram SVG: {e}"));
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..xmax, 0.0..top * 1.05)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("error norm (mm)")
            .y_desc("points")
            .disable_x_mesh()
            .draw()
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(c.iter().enumerate().map(|(i, &n)| {
                let x0 = i as f64 * width;
                Rectangle::new(
                    [(x0, 0.0), (x0 + width * 0.95, n as f64)],
                    BLUE.mix(0.6).filled(),
                )
            }))
            .map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_count_every_value_once() {
        let v = [0.0, 0.05, 0.1, 0.15, 0.31, 0.3];
        let c = bins(&v, 0.1);
        assert_eq!(c, vec![2, 2, 0, 2]);
        assert_eq!(c.iter().sum::<usize>(), v.len());
        let t = text("t", &v, 0.1);
        assert!(t.contains("0.30–  0.40 mm     2"), "{t}");
        let s = svg("t", &v, 0.1).unwrap();
        assert!(s.starts_with("<svg") && s.contains("<rect"), "{s}");
    }
}
