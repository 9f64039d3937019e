//! SVG figures (plotters): line plots (the study's sweeps, the calibration's
//! joint trends) and the correlation heat map.

use crate::error::{Error, Result};
use plotters::prelude::*;

fn err(e: impl std::fmt::Display) -> Error {
    Error::Output(format!("SVG: {e}"))
}

/// One line of a plot: a label and its `(x, y)` points.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points, in x order.
    pub points: Vec<(f64, f64)>,
}

/// A line plot with a logarithmic or linear x axis and a linear y axis from 0.
pub fn lines(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    log_x: bool,
    series: &[Series],
) -> Result<String> {
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
        (a.0.min(x), a.1.max(x))
    });
    if !(x0.is_finite() && x1.is_finite()) {
        (x0, x1) = (1.0, 2.0);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let y1 = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.1;
    let colors = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (800, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut b = ChartBuilder::on(&root);
        b.caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_label_formatter(&|v| format!("{v}"))
                    .x_desc(x_desc)
                    .y_desc(y_desc)
                    .draw()
                    .map_err(err)?;
                for (i, s) in series.iter().enumerate() {
                    let c = colors[i % colors.len()];
                    chart
                        .draw_series(LineSeries::new(
                            s.points.iter().copied().filter(|p| p.1.is_finite()),
                            c.stroke_width(2),
                        ))
                        .map_err(err)?
                        .label(s.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                    chart
                        .draw_series(
                            s.points
                                .iter()
                                .filter(|p| p.1.is_finite())
                                .map(|&p| Circle::new(p, 3, c.filled())),
                        )
                        .map_err(err)?;
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }};
        }
        if log_x {
            // Every x value of the data is labelled (plotters' own key points
            // on a log axis are only the powers and their multiples).
            let mut keys: Vec<f64> = series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0))
                .collect();
            keys.sort_by(f64::total_cmp);
            // Labels closer than 8 % (on the log axis) would overlap: the
            // first of them stands for the others.
            keys.dedup_by(|b, a| *b < *a * 1.08);
            draw!(
                b.build_cartesian_2d(
                    (x0 * 0.9..x1 * 1.1).log_scale().with_key_points(keys),
                    0.0..y1
                )
                .map_err(err)?
            );
        } else {
            draw!(b.build_cartesian_2d(x0..x1, 0.0..y1).map_err(err)?);
        }
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// The order in which parameters are shown: registration of the base
/// first, then joint by joint (its geometry, gear, compliance and beams in
/// the model's order of kinds), the measured points last.
pub fn grouped_order(names: &[String]) -> Vec<usize> {
    const KINDS: [&str; 20] = [
        "x",
        "y",
        "z",
        "rz",
        "ry",
        "rx",
        "theta",
        "d",
        "a",
        "alpha",
        "beta",
        "s",
        "ratio",
        "coupling",
        "ecc_cos",
        "ecc_sin",
        "compliance",
        "backlash",
        "k_xy",
        "k_z",
    ];
    let key = |name: &str| {
        let head = name.split('.').next().unwrap_or("");
        let (group, joint) = match head {
            "base" => (0, 0),
            "tool" => (2, 0),
            j => (
                1,
                j.strip_prefix('j')
                    .and_then(|n| n.parse().ok())
                    .unwrap_or(0),
            ),
        };
        let last = name.rsplit('.').next().unwrap_or("");
        let kind = KINDS
            .iter()
            .position(|k| last == *k || (*k == "coupling" && last.starts_with(k)))
            .unwrap_or(KINDS.len());
        // A beam (`j2.s.k_xy`) after the joint's own parameters; the
        // measured points one by one (`tool.r1.x`, `.y`, `.z`, then `r2`).
        let beam = name.matches('.').count() > 1 && group == 1;
        let point = if group == 2 {
            name.split('.').nth(1).unwrap_or("").to_string()
        } else {
            String::new()
        };
        (group, joint, point, beam, kind, name.to_string())
    };
    let mut order: Vec<usize> = (0..names.len()).collect();
    order.sort_by_key(|&i| key(&names[i]));
    order
}

/// The colour of a correlation `v` in [−1, 1]: blue −1, white 0, red +1.
fn corr_colour(v: f64) -> RGBColor {
    let v = v.clamp(-1.0, 1.0);
    let (r, g, b) = if v >= 0.0 {
        (255.0, 255.0 * (1.0 - v), 255.0 * (1.0 - v))
    } else {
        (255.0 * (1.0 + v), 255.0 * (1.0 + v), 255.0)
    };
    RGBColor(r as u8, g as u8, b as u8)
}

/// A heat map of a symmetric matrix with entries in [−1, 1] (blue −1, white
/// 0, red +1) with its colour scale, the parameters `names` grouped by
/// joint and kind ([`grouped_order`]).
pub fn heat_map(title: &str, names: &[String], m: &[Vec<f64>]) -> Result<String> {
    let order = grouped_order(names);
    let names: Vec<String> = order.iter().map(|&i| names[i].clone()).collect();
    let m: Vec<Vec<f64>> = order
        .iter()
        .map(|&i| order.iter().map(|&j| m[i][j]).collect())
        .collect();
    let n = names.len().max(1);
    let cell = (720 / n).clamp(6, 24) as u32;
    let label = 110u32;
    let scale_w = 90u32;
    let size = (
        label + cell * n as u32 + 20 + scale_w,
        label + cell * n as u32 + 50,
    );
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        root.draw(&Text::new(title.to_string(), (10, 10), ("sans-serif", 16)))
            .map_err(err)?;
        let font = ("sans-serif", (cell as f64 * 0.8).clamp(6.0, 12.0));
        for (i, row) in m.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                let x = (label + j as u32 * cell) as i32;
                let y = (label + i as u32 * cell) as i32;
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell as i32, y + cell as i32)],
                    corr_colour(v).filled(),
                ))
                .map_err(err)?;
            }
        }
        for (i, name) in names.iter().enumerate() {
            let y = (label + i as u32 * cell) as i32;
            root.draw(&Text::new(name.clone(), (4, y), font))
                .map_err(err)?;
            let x = (label + i as u32 * cell) as i32;
            root.draw(&Text::new(
                name.clone(),
                (x, 30),
                font.into_font().transform(FontTransform::Rotate90),
            ))
            .map_err(err)?;
        }
        colour_scale(&root, (label + cell * n as u32 + 30) as i32, label as i32)?;
        root.present().map_err(err)?;
    }
    Ok(out)
}

/// The colour scale of [`heat_map`]: a bar from +1 (top) to −1 at `(x, y)`,
/// labelled −1, −0.5, 0, 0.5, +1.
fn colour_scale<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    x: i32,
    y: i32,
) -> Result<()> {
    let steps = 40;
    let h = 6;
    root.draw(&Text::new("r", (x, y - 18), ("sans-serif", 12)))
        .map_err(err)?;
    for k in 0..steps {
        let v = 1.0 - 2.0 * (k as f64 + 0.5) / steps as f64;
        let top = y + k * h;
        root.draw(&Rectangle::new(
            [(x, top), (x + 18, top + h)],
            corr_colour(v).filled(),
        ))
        .map_err(err)?;
    }
    root.draw(&Rectangle::new([(x, y), (x + 18, y + steps * h)], BLACK))
        .map_err(err)?;
    for (v, label) in [
        (1.0, "+1"),
        (0.5, "0.5"),
        (0.0, "0"),
        (-0.5, "−0.5"),
        (-1.0, "−1"),
    ] {
        let ty = y + ((1.0 - v) / 2.0 * (steps * h) as f64) as i32;
        root.draw(&Text::new(label, (x + 24, ty - 6), ("sans-serif", 12)))
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_render() {
        let s = lines(
            "t",
            "x",
            "y",
            true,
            &[Series {
                label: "a".into(),
                points: vec![(20.0, 1.0), (50.0, 0.5), (200.0, 0.3)],
            }],
        )
        .unwrap();
        assert!(s.contains("<svg") && s.contains("<polyline"), "{s}");
        let h = heat_map(
            "c",
            &["a".into(), "b".into()],
            &[vec![1.0, -0.5], vec![-0.5, 1.0]],
        )
        .unwrap();
        // Background, 4 cells, 40 scale steps and the scale's frame.
        assert_eq!(h.matches("<rect").count(), 46, "{h}");
        assert!(h.contains("+1") && h.contains("−0.5"), "scale labels: {h}");
    }

    #[test]
    fn parameters_are_grouped_by_joint_then_kind() {
        let names: Vec<String> = [
            "j2.compliance",
            "tool.tcp.x",
            "j10.theta",
            "j2.theta",
            "base.x",
            "j2.s.k_xy",
            "j2.coupling3",
            "j1.d",
            "tool.r2.x",
            "tool.tcp.y",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let sorted: Vec<&str> = grouped_order(&names)
            .iter()
            .map(|&i| names[i].as_str())
            .collect();
        assert_eq!(
            sorted,
            [
                "base.x",
                "j1.d",
                "j2.theta",
                "j2.coupling3",
                "j2.compliance",
                "j2.s.k_xy",
                "j10.theta",
                "tool.r2.x",
                "tool.tcp.x",
                "tool.tcp.y"
            ]
        );
    }
}
