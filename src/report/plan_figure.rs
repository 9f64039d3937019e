//! `plan.svg`: a measurement plan seen from above and from the side — the
//! measured points, the path between them (vias included), the robot's
//! base and the instrument.

use crate::error::{Error, Result};
use crate::plan::measurement::{MeasurementPlan, RowKind};
use crate::report::plots::PALETTE;
use plotters::prelude::*;

fn err(e: impl std::fmt::Display) -> Error {
    Error::Output(format!("SVG: {e}"))
}

/// One view: which coordinates (0 x, 1 y, 2 z) go across and up.
struct View {
    title: &'static str,
    across: usize,
    up: usize,
    names: (&'static str, &'static str),
}

/// `plan.svg` of `plan` for scenario `name`.
pub fn plan_svg(name: &str, plan: &MeasurementPlan) -> Result<String> {
    let views = [
        View {
            title: "from above",
            across: 0,
            up: 1,
            names: ("x (m)", "y (m)"),
        },
        View {
            title: "from the side",
            across: 0,
            up: 2,
            names: ("x (m)", "z (m)"),
        },
    ];
    let mut all: Vec<nalgebra::Point3<f64>> = plan.rows.iter().map(|r| r.point).collect();
    all.extend(plan.instrument.iter().copied());
    all.push(plan.base);
    let range = |c: usize| {
        let (lo, hi) = all
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[c]), b.max(p[c]))
            });
        let pad = 0.08 * (hi - lo).max(0.1);
        (lo - pad, hi + pad)
    };
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (1200, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(
                &format!(
                    "{name}: measurement plan ({} poses, {} vias, {} verification; path in run order)",
                    plan.rows.iter().filter(|r| r.kind == RowKind::Measure).count(),
                    plan.rows.iter().filter(|r| r.kind == RowKind::Via).count(),
                    plan.verification
                ),
                ("sans-serif", 18),
            )
            .map_err(err)?;
        let panels = root.split_evenly((1, 2));
        for (panel, v) in panels.iter().zip(&views) {
            let (x0, x1) = range(v.across);
            let (y0, y1) = range(v.up);
            // Equal scales across and up: the wider range decides, with a
            // third more room above the data for the legend.
            let span = 1.35 * (x1 - x0).max(y1 - y0);
            let cx = 0.5 * (x0 + x1);
            let cy = y0 + 0.5 * span;
            let mut chart = ChartBuilder::on(panel)
                .caption(v.title, ("sans-serif", 16))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(
                    cx - 0.5 * span..cx + 0.5 * span,
                    cy - 0.5 * span..cy + 0.5 * span,
                )
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(v.names.0)
                .y_desc(v.names.1)
                .light_line_style(WHITE)
                .draw()
                .map_err(err)?;
            let xy = |p: &nalgebra::Point3<f64>| (p[v.across], p[v.up]);
            let path: Vec<(f64, f64)> = plan.rows.iter().map(|r| xy(&r.point)).collect();
            chart
                .draw_series(LineSeries::new(
                    path,
                    RGBColor(190, 190, 190).stroke_width(1),
                ))
                .map_err(err)?
                .label("path")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], RGBColor(190, 190, 190))
                });
            for (kind, colour, label) in [
                (RowKind::Measure, PALETTE[0], "identification pose"),
                (RowKind::Verify, PALETTE[2], "verification pose"),
                (RowKind::Via, PALETTE[1], "via"),
            ] {
                let pts: Vec<(f64, f64)> = plan
                    .rows
                    .iter()
                    .filter(|r| r.kind == kind)
                    .map(|r| xy(&r.point))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, colour.filled())))
                    .map_err(err)?
                    .label(label)
                    .legend(move |(x, y)| Circle::new((x + 8, y), 4, colour.filled()));
            }
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    xy(&plan.base),
                    8,
                    BLACK.filled(),
                )))
                .map_err(err)?
                .label("robot base")
                .legend(|(x, y)| TriangleMarker::new((x + 8, y), 6, BLACK.filled()));
            if !plan.instrument.is_empty() {
                chart
                    .draw_series(plan.instrument.iter().map(|p| {
                        Rectangle::new(
                            [
                                (xy(p).0 - 0.02 * span, xy(p).1 - 0.02 * span),
                                (xy(p).0 + 0.02 * span, xy(p).1 + 0.02 * span),
                            ],
                            PALETTE[3].filled(),
                        )
                    }))
                    .map_err(err)?
                    .label("instrument")
                    .legend(|(x, y)| {
                        Rectangle::new([(x + 2, y - 5), (x + 12, y + 5)], PALETTE[3].filled())
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(out)
}
