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
    /// Drawn dashed in the previous series' colour (a curve and its bound).
    pub paired: bool,
}

impl Series {
    /// A series of its own colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            paired: false,
        }
    }
}

/// Ten colours a reader tells apart (Tableau 10), in order.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of every series: the next of [`PALETTE`], or the previous
/// one's for a paired series.
fn colours(series: &[Series]) -> Vec<RGBColor> {
    let mut out = Vec::with_capacity(series.len());
    let mut next = 0;
    for s in series {
        if s.paired && !out.is_empty() {
            let c = out[out.len() - 1];
            out.push(c);
        } else {
            out.push(PALETTE[next % PALETTE.len()]);
            next += 1;
        }
    }
    out
}

/// Width (px) of the legend column right of a plot.
pub const LEGEND_W: u32 = 210;

/// The legend in its own column (outside the data): a line (dashed for a
/// paired series) and the label per series.
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    series: &[Series],
    colours: &[RGBColor],
) -> Result<()> {
    for (i, (s, &c)) in series.iter().zip(colours).enumerate() {
        let y = 60 + 20 * i as i32;
        if s.paired {
            for k in 0..3 {
                area.draw(&PathElement::new(
                    vec![(4 + 8 * k, y), (9 + 8 * k, y)],
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            }
        } else {
            area.draw(&PathElement::new(vec![(4, y), (26, y)], c.stroke_width(2)))
                .map_err(err)?;
        }
        area.draw(&Text::new(
            s.label.clone(),
            (32, y - 7),
            ("sans-serif", 12).into_font(),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// A line plot with a logarithmic or linear x axis and a linear y axis from
/// 0; the legend in a column right of the data. `x_names` label x values
/// by name instead of their number (k = 0 drawn at a stand-in position on
/// a log axis is labelled `0`, not the stand-in).
pub fn lines(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    log_x: bool,
    series: &[Series],
    x_names: &[(f64, &str)],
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
    let colours = colours(series);
    let name_of = |v: f64| {
        x_names
            .iter()
            .find(|(x, _)| (x - v).abs() <= 1e-9 * x.abs().max(1e-300))
            .map(|(_, n)| n.to_string())
            .unwrap_or_else(|| format!("{v}"))
    };
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (800 + LEGEND_W, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (plot, side) = root.split_horizontally(800);
        legend(&side, series, &colours)?;
        let mut b = ChartBuilder::on(&plot);
        b.caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60);
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_label_formatter(&|v| name_of(*v))
                    .x_desc(x_desc)
                    .y_desc(y_desc)
                    .draw()
                    .map_err(err)?;
                for (s, &c) in series.iter().zip(&colours) {
                    let pts = s.points.iter().copied().filter(|p| p.1.is_finite());
                    if s.paired {
                        chart
                            .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2)))
                            .map_err(err)?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                            .map_err(err)?;
                    }
                    chart
                        .draw_series(
                            s.points
                                .iter()
                                .filter(|p| p.1.is_finite())
                                .map(|&p| Circle::new(p, 3, c.filled())),
                        )
                        .map_err(err)?;
                }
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

/// One panel of a small-multiples figure: its title, x axis label, the x
/// range to shade (e.g. the identification poses' range of the joint) and
/// its points `(x, y, count)`, each labelled with its count.
pub struct Panel {
    /// The panel's title (a joint's name).
    pub title: String,
    /// The x axis label, with its unit.
    pub x_desc: String,
    /// The x range shaded behind the data.
    pub shade: Option<(f64, f64)>,
    /// `(x, y, count)` per point.
    pub points: Vec<(f64, f64, usize)>,
}

/// Small multiples: one line plot per panel, each with its own x axis and
/// unit, all sharing the y axis (from 0), in rows of `cols` panels; a note
/// under the title says what the shading and the numbers are.
pub fn small_multiples(
    title: &str,
    note: &str,
    y_desc: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<String> {
    let cols = cols.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(cols).max(1);
    let (w, h) = (330 * cols as u32, 70 + 250 * rows as u32);
    let y1 = panels
        .iter()
        .flat_map(|p| p.points.iter().map(|q| q.1))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        .max(1e-9)
        * 1.2;
    let shade = RGBColor(31, 119, 180).mix(0.12);
    let line = PALETTE[0];
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        root.draw(&Text::new(
            title.to_string(),
            (12, 8),
            ("sans-serif", 18).into_font(),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            note.to_string(),
            (12, 34),
            ("sans-serif", 12).into_font(),
        ))
        .map_err(err)?;
        let body = root.margin(56, 0, 0, 0);
        for (p, area) in panels.iter().zip(body.split_evenly((rows, cols))) {
            let xs = p
                .points
                .iter()
                .map(|q| q.0)
                .chain(p.shade.into_iter().flat_map(|(a, b)| [a, b]));
            let (mut x0, mut x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
                (a.0.min(x), a.1.max(x))
            });
            if !(x0.is_finite() && x1.is_finite()) {
                (x0, x1) = (0.0, 1.0);
            }
            let pad = 0.05 * (x1 - x0).max(1e-9);
            (x0, x1) = (x0 - pad, x1 + pad);
            let mut chart = ChartBuilder::on(&area)
                .caption(&p.title, ("sans-serif", 14))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(x0..x1, 0.0..y1)
                .map_err(err)?;
            if let Some((a, b)) = p.shade {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, 0.0), (b, y1)],
                        shade.filled(),
                    )))
                    .map_err(err)?;
            }
            chart
                .configure_mesh()
                .x_labels(5)
                .y_labels(5)
                .x_desc(p.x_desc.as_str())
                .y_desc(y_desc)
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    p.points.iter().map(|&(x, y, _)| (x, y)),
                    line.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(
                    p.points
                        .iter()
                        .map(|&(x, y, _)| Circle::new((x, y), 3, line.filled())),
                )
                .map_err(err)?;
            chart
                .draw_series(p.points.iter().map(|&(x, y, n)| {
                    EmptyElement::at((x, y))
                        + Text::new(
                            n.to_string(),
                            (-4, -16),
                            ("sans-serif", 10).into_font().color(&BLACK.mix(0.6)),
                        )
                }))
                .map_err(err)?;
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
                paired: false,
                label: "a".into(),
                points: vec![(20.0, 1.0), (50.0, 0.5), (200.0, 0.3)],
            }],
            &[],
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

    /// The x coordinate of the `<text>` element holding `label`.
    fn text_x(svg: &str, label: &str) -> f64 {
        let end = svg.find(&format!(">\n{label}\n<")).expect(label);
        let start = svg[..end].rfind("<text").unwrap();
        let tag = &svg[start..end];
        let x = tag.split("x=\"").nth(1).unwrap().split('"').next().unwrap();
        x.parse().unwrap()
    }

    #[test]
    fn legends_stand_outside_the_data_and_pairs_share_a_colour() {
        let s = lines(
            "t",
            "x",
            "y",
            true,
            &[
                Series::new("mean", vec![(0.025, 1.0), (1.0, 0.5)]),
                Series {
                    paired: true,
                    ..Series::new("p95", vec![(0.025, 2.0), (1.0, 1.0)])
                },
                Series::new("other", vec![(0.025, 3.0), (1.0, 2.0)]),
            ],
            &[(0.025, "0")],
        )
        .unwrap();
        // The plot is 800 px wide; the legend column starts there.
        for label in ["mean", "p95", "other"] {
            assert!(text_x(&s, label) > 800.0, "{label}");
        }
        let c = colours(&[
            Series::new("a", vec![]),
            Series {
                paired: true,
                ..Series::new("b", vec![])
            },
            Series::new("c", vec![]),
        ]);
        assert_eq!(c[0], c[1]);
        assert_ne!(c[1], c[2]);
        // Ten series, ten colours.
        let many: Vec<Series> = (0..10)
            .map(|i| Series::new(format!("{i}"), vec![]))
            .collect();
        let c = colours(&many);
        for i in 0..10 {
            for j in 0..i {
                assert_ne!(c[i], c[j], "{i} {j}");
            }
        }
        // The stand-in position of k = 0 is labelled 0.
        assert!(s.contains(">\n0\n<"), "no label 0");
    }

    #[test]
    fn small_multiples_draw_one_panel_per_joint_with_counts() {
        let panel = |name: &str| Panel {
            title: name.into(),
            x_desc: "joint value (rad)".into(),
            shade: Some((0.0, 1.0)),
            points: vec![(0.2, 1.0, 17), (0.8, 2.0, 23)],
        };
        let s = small_multiples(
            "title",
            "note",
            "mm",
            &[panel("j1"), panel("j2"), panel("j3")],
            2,
        )
        .unwrap();
        for t in ["j1", "j2", "j3", ">\n17\n<", ">\n23\n<", "note"] {
            assert!(s.contains(t), "{t}");
        }
        assert_eq!(s.matches(">\n17\n<").count(), 3);
    }
}
