//! Shared drawing pieces of the figures: time-series charts, colours, drawable ranges,
//! polylines that break at undrawable samples, and hand-drawn legends.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::report::font::FAMILY as F;
use crate::report::render::msg;

pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
pub(super) type DrawResult = std::result::Result<(), String>;

/// Sizes of a time-series chart (px and font points), so every figure's panels look alike.
#[derive(Clone, Copy)]
pub(super) struct ChartStyle {
    margin: u32,
    x_label_px: u32,
    y_label_px: u32,
    tick_font: u32,
    axis_font: u32,
    grid: u8,
}

/// A full-width time-series panel.
pub(super) const WIDE: ChartStyle = ChartStyle {
    margin: 15,
    x_label_px: 45,
    y_label_px: 60,
    tick_font: 14,
    axis_font: 15,
    grid: 245,
};
/// As [`WIDE`], with room for wider y tick labels (forces in N).
pub(super) const TALL_LABELS: ChartStyle = ChartStyle {
    y_label_px: 70,
    ..WIDE
};
/// One of several small panels.
pub(super) const PANEL: ChartStyle = ChartStyle {
    margin: 12,
    x_label_px: 40,
    y_label_px: 60,
    tick_font: 13,
    axis_font: 14,
    grid: 246,
};

/// A chart on `area` headed by `caption` (16 px), with `(margin, x label area, y label area)`
/// in px, over `x` and `y`.
pub(super) fn cartesian<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    (margin, x_label_px, y_label_px): (u32, u32, u32),
    x: (f64, f64),
    y: (f64, f64),
) -> std::result::Result<Chart<'a, DB>, String> {
    ChartBuilder::on(area)
        .margin(margin)
        .caption(caption, (F, 16))
        .x_label_area_size(x_label_px)
        .y_label_area_size(y_label_px)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(msg)
}

/// A chart with time (s) on x over `t` and `y_desc` on y over `y`, with a light grid: two
/// light lines between labelled ones (plotters' default of ten drew a grey texture, and made
/// nearly half of a torques figure's 200 kB of SVG: 126 kB with two).
pub(super) fn time_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    t: (f64, f64),
    y: (f64, f64),
    style: ChartStyle,
) -> std::result::Result<Chart<'a, DB>, String> {
    let mut chart = cartesian(
        area,
        caption,
        (style.margin, style.x_label_px, style.y_label_px),
        t,
        y,
    )?;
    let g = style.grid;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(g, g, g))
        .max_light_lines(2)
        .x_desc("time (s)")
        .y_desc(y_desc)
        .label_style((F, style.tick_font))
        .axis_desc_style((F, style.axis_font))
        .draw()
        .map_err(msg)?;
    Ok(chart)
}

/// Fill `root` white and head it with `title` (22 px); returns the area below the title.
pub(super) fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> std::result::Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(msg)?;
    root.titled(title, (F, 22)).map_err(msg)
}

/// Colours of the six strength-limited joints (Okabe–Ito, colour-blind safe; ankle dark grey).
pub(super) const JOINT_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(70, 70, 70),
];
pub(super) const BLUE: RGBColor = RGBColor(0, 114, 178);
pub(super) const ORANGE: RGBColor = RGBColor(230, 159, 0);
pub(super) const VERMILLION: RGBColor = RGBColor(213, 94, 0);
pub(super) const GREEN: RGBColor = RGBColor(0, 158, 115);
pub(super) const CIRCLE_BLUE: RGBColor = RGBColor(120, 170, 220);
pub(super) const GROUND: RGBColor = RGBColor(120, 95, 70);

/// Values beyond this magnitude are treated as not drawable.
pub(super) const HUGE: f64 = 1e9;

pub(super) fn drawable(v: f64) -> bool {
    v.is_finite() && v.abs() < HUGE
}

/// The range of the drawable values, padded by `pad` of its span (a unit-ish range if none
/// or all equal).
pub(super) fn range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| drawable(*v)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-9 * (1.0 + lo.abs()) {
        let d = 0.1 * lo.abs().max(1.0);
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

pub(super) fn time_range(t: &[f64]) -> (f64, f64) {
    let (lo, hi) = range(t.iter().copied(), 0.0);
    (lo, hi)
}

/// Split a polyline at undrawable points.
pub(super) fn paths(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for p in points {
        if drawable(p.0) && drawable(p.1) {
            cur.push(p);
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

pub(super) fn line<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    style: ShapeStyle,
) -> DrawResult {
    chart
        .draw_series(
            paths(points)
                .into_iter()
                .map(|p| PathElement::new(p, style)),
        )
        .map_err(msg)?;
    Ok(())
}

pub(super) fn dashed<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    style: ShapeStyle,
) -> DrawResult {
    for p in paths(points) {
        chart
            .draw_series(DashedLineSeries::new(p, 7, 5, style))
            .map_err(msg)?;
    }
    Ok(())
}

/// Polyline of a circle of radius `r` about `c` (data coordinates, so true size in metres).
pub(super) fn circle_path(c: [f64; 2], r: f64, dz: f64) -> Vec<(f64, f64)> {
    (0..=40)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 40.0;
            (c[0] + dz + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

/// How one legend entry is drawn.
pub(super) enum Key {
    Line(ShapeStyle),
    Dashed(ShapeStyle),
    Band(RGBAColor),
}

/// A legend drawn by hand into its own area (outside the plot), entries stacked from the top
/// or, when `across`, laid out in one row.
pub(super) fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Key)],
    across: bool,
) -> DrawResult {
    let style = TextStyle::from((F, 15).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (mut x, mut y) = (10i32, 20i32);
    for (text, key) in entries {
        match key {
            Key::Line(s) => area
                .draw(&PathElement::new(vec![(x, y), (x + 28, y)], *s))
                .map_err(msg)?,
            Key::Dashed(s) => {
                for (a, b) in [(0, 8), (12, 20), (24, 28)] {
                    area.draw(&PathElement::new(vec![(x + a, y), (x + b, y)], *s))
                        .map_err(msg)?;
                }
            }
            Key::Band(c) => area
                .draw(&Rectangle::new([(x, y - 7), (x + 28, y + 7)], c.filled()))
                .map_err(msg)?,
        }
        area.draw(&Text::new(text.clone(), (x + 36, y), style.clone()))
            .map_err(msg)?;
        if across {
            let w = area
                .estimate_text_size(text, &style)
                .map(|(w, _)| w as i32)
                .unwrap_or(8 * text.len() as i32);
            x += 36 + w + 30;
        } else {
            y += 26;
        }
    }
    Ok(())
}
