//! Figures of a motion prediction and of a study, like the paper's (SPEC §8): stick-figure
//! snapshots, joint angle profiles, ground reaction and ZMP, joint torques against their
//! dynamic and static strength limits with the active limits shaded, and per-subject z-scores
//! with small-multiple stick diagrams. Each is written as SVG and PNG by the same drawing code.
//!
//! Drawing choices:
//! - Angles and torques are in the model's sign with the anatomical name of the positive
//!   direction in the legend (e.g. "hip (+ extension)"); angles are measured from the
//!   anatomical neutral posture (the ankle from the flat foot), in degrees.
//! - The box is a square of side `box_depth_m` whose bottom edge is centred on the hand (grip)
//!   point: the hands hold it from below, as at handles near the bottom. The optimisation
//!   itself treats the box as a circle of radius depth/2 centred on the hand; the stick figure
//!   draws that clearance circle with the body's collision circles in the snapshot strip.
//! - The head is drawn as a circle beyond the shoulder along the trunk, for legibility only
//!   (the model has no separate head segment).
//! - Non-finite samples are skipped (lines break there); empty inputs are input errors.

use std::path::{Path, PathBuf};

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::font::FAMILY as F;
use super::render::{msg, write_svg_png, Figure, FigureSink};
use crate::dynamics::body_series::BodySeries;
use crate::dynamics::BodyPoints;
use crate::lifting::predict::{ActiveLimit, TimeSeries};
use crate::strength::{percentile_from_z, StrengthJoint};
use crate::{Error, Result};

/// Number of snapshots in the stick figures.
pub const STICK_FRAMES: usize = 7;

/// A stick-figure snapshot: the body's joint points at one instant and the box held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPointsFrame {
    /// Time of the snapshot, s.
    pub t_s: f64,
    /// Joint and landmark positions, `[z, y]`, m.
    pub points: BodyPoints,
    /// Front-to-back depth of the box, drawn as a square of this side on the hands (0: no box), m.
    pub box_depth_m: f64,
}

/// One subject of a study figure.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyFigureRow {
    /// Subject label, e.g. "S5".
    pub label: String,
    /// The subject's strength z-score (`None`: no result, drawn as "n/a").
    pub z: Option<f64>,
    /// Snapshots of the subject's predicted lift (e.g. from [`stick_frames`]).
    pub stick_frames: Vec<BodyPointsFrame>,
}

/// `count` evenly spaced snapshots (first and last sample included) of a motion sampled at
/// times `t_s` (s) with the body `body` drawn at each sample.
pub fn stick_frames(
    t_s: &[f64],
    body: &BodySeries,
    box_depth_m: f64,
    count: usize,
) -> Vec<BodyPointsFrame> {
    frame_indices(t_s.len().min(body.points.len()), count)
        .into_iter()
        .map(|i| BodyPointsFrame {
            t_s: t_s[i],
            points: body.points[i],
            box_depth_m,
        })
        .collect()
}

/// Write the figures of one motion prediction into `dir` (created if missing): `stick`,
/// `angles`, `grf` and `torques`, each `.svg` and `.png`. `body` is the body at every sample
/// of `series` ([`crate::dynamics::body_series`]), `active` are the spans where a strength
/// limit binds (shaded in `torques`), `box_depth_m` the box's front-to-back depth, m, and
/// `title` heads every figure. Returns the files written.
pub fn write_prediction_figures(
    dir: &Path,
    series: &TimeSeries,
    body: &BodySeries,
    active: &[ActiveLimit],
    box_depth_m: f64,
    title: &str,
) -> Result<Vec<PathBuf>> {
    let mut sink = FigureSink::Files(dir, Vec::new());
    draw_prediction_figures(&mut sink, series, body, active, box_depth_m, title)?;
    match sink {
        FigureSink::Files(_, written) => Ok(written),
        FigureSink::Svg(_) => unreachable!("a file sink stays one"),
    }
}

/// The same figures as [`write_prediction_figures`], as (stem, SVG text) pairs, without
/// writing anything.
pub fn prediction_figures_svg(
    series: &TimeSeries,
    body: &BodySeries,
    active: &[ActiveLimit],
    box_depth_m: f64,
    title: &str,
) -> Result<Vec<(String, String)>> {
    let mut sink = FigureSink::Svg(Vec::new());
    draw_prediction_figures(&mut sink, series, body, active, box_depth_m, title)?;
    match sink {
        FigureSink::Svg(figures) => Ok(figures),
        FigureSink::Files(..) => unreachable!("an SVG sink stays one"),
    }
}

fn draw_prediction_figures(
    sink: &mut FigureSink<'_>,
    series: &TimeSeries,
    body: &BodySeries,
    active: &[ActiveLimit],
    box_depth_m: f64,
    title: &str,
) -> Result<()> {
    let n = check_series(series, body)?;
    if !(box_depth_m.is_finite() && (0.0..=2.0).contains(&box_depth_m)) {
        return Err(Error::input(
            "figures",
            "box_depth_m",
            format!("{box_depth_m} m is outside 0–2 m"),
        ));
    }

    let frames = stick_frames(&series.t, body, box_depth_m, STICK_FRAMES);
    let circles = frame_indices(n, STICK_FRAMES)
        .into_iter()
        .map(|i| {
            let mut c = body.circles[i].clone();
            if box_depth_m > 0.0 {
                c.push((body.points[i].hand, 0.5 * box_depth_m));
            }
            c
        })
        .collect();
    let stick = StickFigure {
        title: title.to_string(),
        frames,
        circles,
        hand_path: series.hand.iter().map(|h| (h[0], h[1])).collect(),
    };
    sink.emit("stick", &stick)?;

    let angles = AnglesFigure {
        title: title.to_string(),
        t: series.t.clone(),
        lines: StrengthJoint::ALL
            .iter()
            .enumerate()
            .map(|(k, j)| {
                let i = j.dof().index();
                let deg = body.angles_deg.iter().map(|a| a[i]).collect();
                (body.labels[i].clone(), JOINT_COLOURS[k], deg)
            })
            .collect(),
    };
    sink.emit("angles", &angles)?;

    let grf = GrfFigure {
        title: title.to_string(),
        t: series.t.clone(),
        grf: series.grf.clone(),
        zmp: series.zmp.clone(),
        fsr: series.fsr,
        body_weight_n: body.body_weight_n,
    };
    sink.emit("grf", &grf)?;

    let torques = TorquesFigure {
        title: title.to_string(),
        panels: StrengthJoint::ALL
            .iter()
            .enumerate()
            .map(|(k, j)| TorquePanel {
                label: body.labels[j.dof().index()].clone(),
                tau: series.tau.iter().map(|t| t[j.dof().index()]).collect(),
                dynamic: series.dynamic_limits.iter().map(|l| l[k]).collect(),
                static_limits: series
                    .static_limits
                    .as_ref()
                    .map(|s| s.iter().map(|l| l[k]).collect()),
                active: active
                    .iter()
                    .filter(|a| a.joint == j.name())
                    .cloned()
                    .collect(),
            })
            .collect(),
        t: series.t.clone(),
    };
    sink.emit("torques", &torques)?;
    Ok(())
}

/// Write the figures of a study into `dir` (created if missing): `study_z` (each subject's
/// z-score, percentile on the right axis) and `study_sticks` (each subject's stick diagram,
/// small multiples on one scale), each `.svg` and `.png`. Returns the files written.
pub fn write_study_figure(dir: &Path, rows: &[StudyFigureRow]) -> Result<Vec<PathBuf>> {
    if rows.is_empty() {
        return Err(Error::input("study", "rows", "no subjects to draw"));
    }
    let mut written = Vec::new();
    written.extend(write_svg_png(dir, "study_z", &StudyZFigure { rows })?);
    written.extend(write_svg_png(
        dir,
        "study_sticks",
        &StudySticksFigure { rows },
    )?);
    Ok(written)
}

// ---------------------------------------------------------------------------------------------
// Helpers

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
type DrawResult = std::result::Result<(), String>;

/// Sizes of a time-series chart (px and font points), so every figure's panels look alike.
#[derive(Clone, Copy)]
struct ChartStyle {
    margin: u32,
    x_label_px: u32,
    y_label_px: u32,
    tick_font: u32,
    axis_font: u32,
    grid: u8,
}

/// A full-width time-series panel.
const WIDE: ChartStyle = ChartStyle {
    margin: 15,
    x_label_px: 45,
    y_label_px: 60,
    tick_font: 14,
    axis_font: 15,
    grid: 245,
};
/// As [`WIDE`], with room for wider y tick labels (forces in N).
const TALL_LABELS: ChartStyle = ChartStyle {
    y_label_px: 70,
    ..WIDE
};
/// One of several small panels.
const PANEL: ChartStyle = ChartStyle {
    margin: 12,
    x_label_px: 40,
    y_label_px: 60,
    tick_font: 13,
    axis_font: 14,
    grid: 246,
};

/// A chart with time (s) on x over `t` and `y_desc` on y over `y`, with a light grid.
fn time_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    t: (f64, f64),
    y: (f64, f64),
    style: ChartStyle,
) -> std::result::Result<Chart<'a, DB>, String> {
    let mut chart = ChartBuilder::on(area)
        .margin(style.margin)
        .caption(caption, (F, 16))
        .x_label_area_size(style.x_label_px)
        .y_label_area_size(style.y_label_px)
        .build_cartesian_2d(t.0..t.1, y.0..y.1)
        .map_err(msg)?;
    let g = style.grid;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(g, g, g))
        .x_desc("time (s)")
        .y_desc(y_desc)
        .label_style((F, style.tick_font))
        .axis_desc_style((F, style.axis_font))
        .draw()
        .map_err(msg)?;
    Ok(chart)
}

/// Colours of the six strength-limited joints (Okabe–Ito, colour-blind safe; ankle dark grey).
const JOINT_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(70, 70, 70),
];
const BLUE: RGBColor = RGBColor(0, 114, 178);
const ORANGE: RGBColor = RGBColor(230, 159, 0);
const VERMILLION: RGBColor = RGBColor(213, 94, 0);
const GREEN: RGBColor = RGBColor(0, 158, 115);
const CIRCLE_BLUE: RGBColor = RGBColor(120, 170, 220);
const GROUND: RGBColor = RGBColor(120, 95, 70);

fn check_series(s: &TimeSeries, body: &BodySeries) -> Result<usize> {
    let n = s.t.len();
    if n == 0 {
        return Err(Error::input(
            "time series",
            "t",
            "no samples: nothing to draw",
        ));
    }
    let mut lens = vec![
        ("q", s.q.len()),
        ("tau", s.tau.len()),
        ("dynamic_limits", s.dynamic_limits.len()),
        ("grf", s.grf.len()),
        ("zmp", s.zmp.len()),
        ("hand", s.hand.len()),
        ("body points", body.points.len()),
        ("body circles", body.circles.len()),
        ("body angles", body.angles_deg.len()),
    ];
    if let Some(st) = &s.static_limits {
        lens.push(("static_limits", st.len()));
    }
    for (field, len) in lens {
        if len != n {
            return Err(Error::input(
                "time series",
                field,
                format!("{len} samples; expected {n}, one per time in t"),
            ));
        }
    }
    Ok(n)
}

/// Up to `count` evenly spaced sample indices of `n` samples, first and last included.
fn frame_indices(n: usize, count: usize) -> Vec<usize> {
    if n == 0 || count == 0 {
        return Vec::new();
    }
    if n == 1 || count == 1 {
        return vec![0];
    }
    let mut idx: Vec<usize> = (0..count)
        .map(|k| ((k as f64) * (n - 1) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    idx.dedup();
    idx
}

/// Values beyond this magnitude are treated as not drawable.
const HUGE: f64 = 1e9;

fn drawable(v: f64) -> bool {
    v.is_finite() && v.abs() < HUGE
}

/// The range of the drawable values, padded by `pad` of its span (a unit-ish range if none
/// or all equal).
fn range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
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

fn time_range(t: &[f64]) -> (f64, f64) {
    let (lo, hi) = range(t.iter().copied(), 0.0);
    (lo, hi)
}

/// Split a polyline at undrawable points.
fn paths(points: impl IntoIterator<Item = (f64, f64)>) -> Vec<Vec<(f64, f64)>> {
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

fn line<DB: DrawingBackend>(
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

fn dashed<DB: DrawingBackend>(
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
fn circle_path(c: [f64; 2], r: f64, dz: f64) -> Vec<(f64, f64)> {
    (0..=40)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 40.0;
            (c[0] + dz + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

/// How one legend entry is drawn.
enum Key {
    Line(ShapeStyle),
    Dashed(ShapeStyle),
    Band(RGBAColor),
}

/// A legend drawn by hand into its own area (outside the plot), entries stacked from the top
/// or, when `across`, laid out in one row.
fn legend<DB: DrawingBackend>(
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

/// Widen `(z, y)` ranges so that one metre has the same length on both axes in a plot of
/// `w_px` × `h_px`; the ground (bottom of `y`) stays where it is.
fn equal_aspect(z: (f64, f64), y: (f64, f64), w_px: f64, h_px: f64) -> ((f64, f64), (f64, f64)) {
    let (zw, yh) = ((z.1 - z.0).max(1e-6), (y.1 - y.0).max(1e-6));
    let scale = (w_px.max(1.0) / zw).min(h_px.max(1.0) / yh);
    let (nzw, nyh) = (w_px.max(1.0) / scale, h_px.max(1.0) / scale);
    let zc = 0.5 * (z.0 + z.1);
    ((zc - 0.5 * nzw, zc + 0.5 * nzw), (y.0, y.0 + nyh))
}

/// Head circle (centre, radius) beyond the shoulder along the trunk, sized from the trunk.
fn head(p: &BodyPoints) -> Option<([f64; 2], f64)> {
    let u = [p.shoulder[0] - p.hip[0], p.shoulder[1] - p.hip[1]];
    let l = (u[0] * u[0] + u[1] * u[1]).sqrt();
    if !(l.is_finite() && l > 1e-6) {
        return None;
    }
    let r = 0.2 * l;
    let s = (r + 0.12 * l) / l;
    Some(([p.shoulder[0] + s * u[0], p.shoulder[1] + s * u[1]], r))
}

/// Every point a stick frame draws (for ranges).
fn frame_extent(f: &BodyPointsFrame) -> Vec<[f64; 2]> {
    let p = &f.points;
    let mut v = vec![
        p.hip, p.shoulder, p.elbow, p.hand, p.knee, p.ankle, p.mtp, p.toe, p.heel,
    ];
    if let Some((c, r)) = head(p) {
        v.push([c[0] - r, c[1] + r]);
        v.push([c[0] + r, c[1] - r]);
    }
    if f.box_depth_m > 0.0 {
        let d = f.box_depth_m;
        v.push([p.hand[0] - 0.5 * d, p.hand[1] + d]);
        v.push([p.hand[0] + 0.5 * d, p.hand[1]]);
    }
    v
}

/// Draw one stick figure shifted forward by `dz`, m.
fn draw_stick<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    f: &BodyPointsFrame,
    dz: f64,
    colour: RGBColor,
    width: u32,
) -> DrawResult {
    let p = &f.points;
    let at = |a: [f64; 2]| (a[0] + dz, a[1]);
    let style = colour.stroke_width(width);
    if f.box_depth_m > 0.0 && drawable(p.hand[0]) && drawable(p.hand[1]) {
        let d = f.box_depth_m;
        let (z0, z1, y0, y1) = (
            p.hand[0] + dz - 0.5 * d,
            p.hand[0] + dz + 0.5 * d,
            p.hand[1],
            p.hand[1] + d,
        );
        chart
            .draw_series([
                Rectangle::new([(z0, y0), (z1, y1)], colour.mix(0.12).filled()),
                Rectangle::new([(z0, y0), (z1, y1)], colour.stroke_width(1)),
            ])
            .map_err(msg)?;
    }
    // Foot: toe → MTP → heel → ankle → MTP (the hind foot as a triangle), then leg and trunk,
    // then the arm.
    line(chart, [p.toe, p.mtp, p.heel, p.ankle, p.mtp].map(at), style)?;
    line(chart, [p.ankle, p.knee, p.hip, p.shoulder].map(at), style)?;
    line(chart, [p.shoulder, p.elbow, p.hand].map(at), style)?;
    if let Some((c, r)) = head(p) {
        line(chart, circle_path(c, r, dz), style)?;
    }
    let joints = [p.shoulder, p.elbow, p.hand, p.hip, p.knee, p.ankle, p.mtp];
    chart
        .draw_series(
            joints
                .iter()
                .map(|&a| at(a))
                .filter(|a| drawable(a.0) && drawable(a.1))
                .map(|a| Circle::new(a, width + 1, colour.filled())),
        )
        .map_err(msg)?;
    Ok(())
}

/// Grey level of snapshot `k` of `n`: light (early) → black (late).
fn shade(k: usize, n: usize) -> RGBColor {
    let f = if n > 1 {
        k as f64 / (n - 1) as f64
    } else {
        1.0
    };
    let v = (190.0 * (1.0 - f)).round() as u8;
    RGBColor(v, v, v)
}

fn ground<DB: DrawingBackend>(chart: &mut Chart<DB>, z: (f64, f64), y0: f64) -> DrawResult {
    chart
        .draw_series([
            Rectangle::new([(z.0, y0), (z.1, 0.0)], RGBColor(235, 228, 218).filled()),
            Rectangle::new([(z.0, 0.0), (z.1, 0.0)], GROUND.stroke_width(2)),
        ])
        .map_err(msg)?;
    Ok(())
}

/// The plotting-area size of a chart built on `area` with the given label areas and margin.
fn plot_px(
    area_dim: (u32, u32),
    y_label: u32,
    x_label: u32,
    caption: u32,
    margin: u32,
) -> (f64, f64) {
    (
        area_dim.0.saturating_sub(y_label + 2 * margin) as f64,
        area_dim.1.saturating_sub(x_label + caption + 2 * margin) as f64,
    )
}

// ---------------------------------------------------------------------------------------------
// Stick figure

struct StickFigure {
    title: String,
    frames: Vec<BodyPointsFrame>,
    circles: Vec<Vec<([f64; 2], f64)>>,
    hand_path: Vec<(f64, f64)>,
}

/// The stick figure's geometry: both panels share one scale (px per metre), chosen so that the
/// overlay and the film strip fill [`STICK_WIDTH_PX`]; the height follows.
struct StickLayout {
    zr: (f64, f64),
    ys: (f64, f64),
    y_floor: f64,
    slot_m: f64,
    left_px: u32,
    size: (u32, u32),
}

const STICK_WIDTH_PX: u32 = 1700;
/// Pixels around a panel's plot: y labels + margins (horizontal); title, caption, x labels and
/// margins (vertical).
const PANEL_PAD: (u32, u32) = (75, 125);

impl StickFigure {
    fn layout(&self) -> StickLayout {
        let pts: Vec<[f64; 2]> = self.frames.iter().flat_map(frame_extent).collect();
        let zr = range(pts.iter().map(|p| p[0]), 0.08);
        let yr = range(pts.iter().map(|p| p[1]).chain([0.0]), 0.04);
        let y_floor = -0.06 * (yr.1 - yr.0).max(0.5);
        let ys = (y_floor - 0.12, yr.1);
        let slot_m = zr.1 - zr.0 + 0.1;
        let strip_m = slot_m * self.frames.len().max(1) as f64 - 0.1;
        let plot_w = STICK_WIDTH_PX.saturating_sub(2 * PANEL_PAD.0) as f64;
        let scale = plot_w / (zr.1 - zr.0 + strip_m);
        let left_px = ((zr.1 - zr.0) * scale).round() as u32 + PANEL_PAD.0;
        let h = ((ys.1 - ys.0) * scale).round().clamp(200.0, 1200.0) as u32 + PANEL_PAD.1;
        StickLayout {
            zr,
            ys,
            y_floor,
            slot_m,
            left_px,
            size: (STICK_WIDTH_PX, h),
        }
    }
}

impl Figure for StickFigure {
    fn size(&self) -> (u32, u32) {
        self.layout().size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let StickLayout {
            zr,
            ys,
            y_floor,
            slot_m,
            left_px,
            ..
        } = self.layout();
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, (F, 22)).map_err(msg)?;
        let (left, right) = root.split_horizontally(left_px);
        let n = self.frames.len();

        // Overlay of all snapshots.
        {
            let (w, h) = plot_px(left.dim_in_pixel(), 55, 45, 30, 10);
            let (z, y) = equal_aspect(zr, ys, w, h);
            let mut chart = ChartBuilder::on(&left)
                .margin(10)
                .caption("overlaid (light → dark)", (F, 16))
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(z.0..z.1, y.0..y.1)
                .map_err(msg)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(235, 235, 235))
                .x_labels(4)
                .y_labels(8)
                .x_desc("forward, z (m)")
                .y_desc("height, y (m)")
                .label_style((F, 14))
                .axis_desc_style((F, 15))
                .draw()
                .map_err(msg)?;
            ground(&mut chart, z, y.0)?;
            line(
                &mut chart,
                self.hand_path.iter().copied(),
                BLUE.stroke_width(1),
            )?;
            for (k, f) in self.frames.iter().enumerate() {
                let last = k + 1 == n;
                draw_stick(&mut chart, f, 0.0, shade(k, n), if last { 3 } else { 2 })?;
            }
        }

        // Film strip: the snapshots side by side on the same scale, with collision circles.
        {
            let strip = (zr.0, zr.0 + slot_m * n.max(1) as f64 - 0.1);
            let (w, h) = plot_px(right.dim_in_pixel(), 55, 45, 30, 10);
            let (z, y) = equal_aspect(strip, ys, w, h);
            let mut chart = ChartBuilder::on(&right)
                .margin(10)
                .caption(
                    "in time (blue: collision circles of the body, and of the box: radius depth/2 at the hands)",
                    (F, 16),
                )
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(z.0..z.1, y.0..y.1)
                .map_err(msg)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_desc("height, y (m)")
                .label_style((F, 14))
                .axis_desc_style((F, 15))
                .draw()
                .map_err(msg)?;
            ground(&mut chart, z, y_floor)?;
            let label = TextStyle::from((F, 15).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
            for (k, f) in self.frames.iter().enumerate() {
                let dz = slot_m * k as f64;
                if let Some(cs) = self.circles.get(k) {
                    for (c, r) in cs {
                        line(
                            &mut chart,
                            circle_path(*c, *r, dz),
                            CIRCLE_BLUE.stroke_width(1),
                        )?;
                    }
                }
                draw_stick(&mut chart, f, dz, BLACK, 2)?;
                let zc = 0.5 * (zr.0 + zr.1) + dz;
                if drawable(f.t_s) {
                    chart
                        .draw_series([Text::new(
                            format!("t = {:.2} s", f.t_s),
                            (zc, y_floor - 0.02),
                            label.clone(),
                        )])
                        .map_err(msg)?;
                }
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Joint angles

struct AnglesFigure {
    title: String,
    t: Vec<f64>,
    lines: Vec<(String, RGBColor, Vec<f64>)>,
}

impl Figure for AnglesFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, (F, 22)).map_err(msg)?;
        let (plot, side) = root.split_horizontally(930);
        let (t0, t1) = time_range(&self.t);
        let (y0, y1) = range(self.lines.iter().flat_map(|l| l.2.iter().copied()), 0.05);
        let mut chart = time_chart(
            &plot,
            "joint angles (model sign; 0 = anatomical neutral, ankle: flat foot)",
            "joint angle (deg)",
            (t0, t1),
            (y0, y1),
            WIDE,
        )?;
        line(
            &mut chart,
            [(t0, 0.0), (t1, 0.0)],
            RGBColor(160, 160, 160).stroke_width(1),
        )?;
        let mut keys = Vec::new();
        for (label, colour, values) in &self.lines {
            let style = colour.stroke_width(3);
            line(
                &mut chart,
                self.t.iter().copied().zip(values.iter().copied()),
                style,
            )?;
            keys.push((label.clone(), Key::Line(style)));
        }
        let side = side.margin(60, 0, 0, 0);
        legend(&side, &keys, false)
    }
}

// ---------------------------------------------------------------------------------------------
// Ground reaction and ZMP

struct GrfFigure {
    title: String,
    t: Vec<f64>,
    grf: Vec<[f64; 2]>,
    zmp: Vec<f64>,
    fsr: (f64, f64),
    body_weight_n: f64,
}

impl Figure for GrfFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, (F, 22)).map_err(msg)?;
        let (top, bottom) = root.split_vertically(420);
        let (t0, t1) = time_range(&self.t);

        let (top_plot, top_side) = top.split_horizontally(900);
        let (y0, y1) = range(
            self.grf
                .iter()
                .flat_map(|g| [g[0], g[1]])
                .chain([0.0, self.body_weight_n]),
            0.06,
        );
        let mut chart = time_chart(
            &top_plot,
            "ground reaction force (both feet)",
            "force (N)",
            (t0, t1),
            (y0, y1),
            TALL_LABELS,
        )?;
        let grey = RGBColor(120, 120, 120).stroke_width(2);
        dashed(
            &mut chart,
            [(t0, self.body_weight_n), (t1, self.body_weight_n)],
            grey,
        )?;
        line(
            &mut chart,
            [(t0, 0.0), (t1, 0.0)],
            RGBColor(170, 170, 170).stroke_width(1),
        )?;
        let v = BLUE.stroke_width(3);
        let h = ORANGE.stroke_width(3);
        line(
            &mut chart,
            self.t.iter().copied().zip(self.grf.iter().map(|g| g[1])),
            v,
        )?;
        line(
            &mut chart,
            self.t.iter().copied().zip(self.grf.iter().map(|g| g[0])),
            h,
        )?;
        legend(
            &top_side.margin(60, 0, 0, 0),
            &[
                ("vertical (+ up)".to_string(), Key::Line(v)),
                ("horizontal (+ forward)".to_string(), Key::Line(h)),
                (
                    format!("body weight ({:.0} N)", self.body_weight_n),
                    Key::Dashed(grey),
                ),
            ],
            false,
        )?;

        let (bottom_plot, bottom_side) = bottom.split_horizontally(900);
        let (heel, toe) = self.fsr;
        let (y0, y1) = range(self.zmp.iter().copied().chain([heel, toe]), 0.12);
        let mut chart = time_chart(
            &bottom_plot,
            "zero-moment point and foot support region",
            "forward position, z (m)",
            (t0, t1),
            (y0, y1),
            TALL_LABELS,
        )?;
        let band = GREEN.mix(0.18);
        if drawable(heel) && drawable(toe) {
            chart
                .draw_series([Rectangle::new([(t0, heel), (t1, toe)], band.filled())])
                .map_err(msg)?;
        }
        let edge = GREEN.stroke_width(1);
        dashed(&mut chart, [(t0, heel), (t1, heel)], edge)?;
        dashed(&mut chart, [(t0, toe), (t1, toe)], edge)?;
        let z = VERMILLION.stroke_width(3);
        line(
            &mut chart,
            self.t.iter().copied().zip(self.zmp.iter().copied()),
            z,
        )?;
        legend(
            &bottom_side.margin(60, 0, 0, 0),
            &[
                ("ZMP".to_string(), Key::Line(z)),
                (
                    format!("foot support ({heel:.3} … {toe:.3} m)"),
                    Key::Band(band),
                ),
                ("heel, toe".to_string(), Key::Dashed(edge)),
            ],
            false,
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Joint torques and strength limits

struct TorquePanel {
    label: String,
    tau: Vec<f64>,
    dynamic: Vec<(f64, f64)>,
    static_limits: Option<Vec<(f64, f64)>>,
    active: Vec<ActiveLimit>,
}

struct TorquesFigure {
    title: String,
    t: Vec<f64>,
    panels: Vec<TorquePanel>,
}

const ACTIVE: RGBColor = RGBColor(240, 120, 40);

impl Figure for TorquesFigure {
    fn size(&self) -> (u32, u32) {
        (1500, 930)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(msg)?;
        let root = root.titled(&self.title, (F, 22)).map_err(msg)?;
        let (h_px, _) = (root.dim_in_pixel().1, ());
        let (grid, bottom) = root.split_vertically(h_px.saturating_sub(45));
        let (t0, t1) = time_range(&self.t);
        let min_span = 0.005 * (t1 - t0);
        let torque = BLACK.stroke_width(2);
        let upper = VERMILLION.stroke_width(2);
        let lower = BLUE.stroke_width(2);
        let upper_s = VERMILLION.mix(0.8).stroke_width(1);
        let lower_s = BLUE.mix(0.8).stroke_width(1);
        let shade = ACTIVE.mix(0.28);
        for (panel, area) in self.panels.iter().zip(grid.split_evenly((2, 3))) {
            let statics = panel.static_limits.iter().flatten();
            let (y0, y1) = range(
                panel
                    .tau
                    .iter()
                    .copied()
                    .chain(panel.dynamic.iter().flat_map(|l| [l.0, l.1]))
                    .chain(statics.flat_map(|l| [l.0, l.1]))
                    .chain([0.0]),
                0.05,
            );
            let mut caption = panel.label.clone();
            for (i, a) in panel.active.iter().enumerate() {
                if i == 2 {
                    caption.push_str(", …");
                    break;
                }
                caption.push_str(&format!(
                    "{} {} active {:.2}–{:.2} s",
                    if i == 0 { ":" } else { "," },
                    a.limit,
                    a.start_s,
                    a.end_s
                ));
            }
            let mut chart = time_chart(&area, &caption, "torque (N·m)", (t0, t1), (y0, y1), PANEL)?;
            chart
                .draw_series(
                    panel
                        .active
                        .iter()
                        .filter(|a| drawable(a.start_s) && drawable(a.end_s))
                        .map(|a| {
                            let (s, e) = (a.start_s.min(a.end_s), a.start_s.max(a.end_s));
                            let pad = 0.5 * (min_span - (e - s)).max(0.0);
                            Rectangle::new([(s - pad, y0), (e + pad, y1)], shade.filled())
                        }),
                )
                .map_err(msg)?;
            line(
                &mut chart,
                [(t0, 0.0), (t1, 0.0)],
                RGBColor(170, 170, 170).stroke_width(1),
            )?;
            let t = || self.t.iter().copied();
            if let Some(st) = &panel.static_limits {
                dashed(&mut chart, t().zip(st.iter().map(|l| l.1)), upper_s)?;
                dashed(&mut chart, t().zip(st.iter().map(|l| l.0)), lower_s)?;
            }
            line(
                &mut chart,
                t().zip(panel.dynamic.iter().map(|l| l.1)),
                upper,
            )?;
            line(
                &mut chart,
                t().zip(panel.dynamic.iter().map(|l| l.0)),
                lower,
            )?;
            line(&mut chart, t().zip(panel.tau.iter().copied()), torque)?;
        }
        let mut keys = vec![
            ("joint torque".to_string(), Key::Line(torque)),
            ("dynamic limit, upper (+)".to_string(), Key::Line(upper)),
            ("dynamic limit, lower (−)".to_string(), Key::Line(lower)),
        ];
        if self.panels.iter().any(|p| p.static_limits.is_some()) {
            keys.push(("static limits".to_string(), Key::Dashed(upper_s)));
        }
        keys.push(("active limit".to_string(), Key::Band(shade)));
        legend(&bottom.margin(0, 0, 70, 0), &keys, true)
    }
}

// ---------------------------------------------------------------------------------------------
// Study figures

struct StudyZFigure<'a> {
    rows: &'a [StudyFigureRow],
}

impl Figure for StudyZFigure<'_> {
    fn size(&self) -> (u32, u32) {
        ((260 + 110 * self.rows.len()).clamp(700, 2400) as u32, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(msg)?;
        let root = root
            .titled("strength z-score per subject", (F, 22))
            .map_err(msg)?;
        let n = self.rows.len();
        let xr = (-0.5, n as f64 - 0.5);
        let zs: Vec<Option<f64>> = self
            .rows
            .iter()
            .map(|r| r.z.filter(|z| drawable(*z)))
            .collect();
        let (y0, y1) = range(zs.iter().flatten().copied().chain([0.0, 1.0, -1.0]), 0.15);
        let labels: Vec<String> = self.rows.iter().map(|r| r.label.clone()).collect();
        let mut chart = ChartBuilder::on(&root)
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .right_y_label_area_size(80)
            .build_cartesian_2d(xr.0..xr.1, y0..y1)
            .map_err(msg)?
            .set_secondary_coord(xr.0..xr.1, y0..y1);
        // Subjects sit at x = 0, 1, …; only integer ticks get a label.
        let fmt_x = |v: &f64| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(RGBColor(245, 245, 245))
            .x_labels(n)
            .x_label_formatter(&fmt_x)
            .x_desc("subject")
            .y_desc("z-score")
            .label_style((F, 14))
            .axis_desc_style((F, 15))
            .draw()
            .map_err(msg)?;
        let fmt_p = |z: &f64| format!("{:.1}", percentile_from_z(*z));
        chart
            .configure_secondary_axes()
            .y_label_formatter(&fmt_p)
            .y_desc("percentile (%)")
            .label_style((F, 14))
            .axis_desc_style((F, 15))
            .draw()
            .map_err(msg)?;
        chart
            .draw_series([PathElement::new(
                vec![(xr.0, 0.0), (xr.1, 0.0)],
                RGBColor(120, 120, 120).stroke_width(1),
            )])
            .map_err(msg)?;
        chart
            .draw_series(zs.iter().enumerate().filter_map(|(i, z)| {
                z.map(|z| {
                    let x = i as f64;
                    Rectangle::new([(x - 0.33, 0.0), (x + 0.33, z)], BLUE.mix(0.85).filled())
                })
            }))
            .map_err(msg)?;
        let above = TextStyle::from((F, 14).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom));
        let below = TextStyle::from((F, 14).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        chart
            .draw_series(zs.iter().enumerate().map(|(i, z)| {
                let at = i as f64;
                match z {
                    Some(z) => Text::new(
                        format!("{z:.2} ({:.0} %)", percentile_from_z(*z)),
                        (at, *z + if *z >= 0.0 { 0.02 } else { -0.02 } * (y1 - y0)),
                        if *z >= 0.0 {
                            above.clone()
                        } else {
                            below.clone()
                        },
                    ),
                    None => Text::new("n/a".to_string(), (at, 0.02 * (y1 - y0)), above.clone()),
                }
            }))
            .map_err(msg)?;
        Ok(())
    }
}

struct StudySticksFigure<'a> {
    rows: &'a [StudyFigureRow],
}

const CELL: (u32, u32) = (320, 470);

impl StudySticksFigure<'_> {
    fn cols(&self) -> usize {
        self.rows.len().clamp(1, 5)
    }
}

impl Figure for StudySticksFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let c = self.cols();
        let r = self.rows.len().div_ceil(c).max(1);
        (CELL.0 * c as u32, CELL.1 * r as u32 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(msg)?;
        let root = root
            .titled(
                "predicted lifts (light → dark: start → end; one scale)",
                (F, 22),
            )
            .map_err(msg)?;
        let c = self.cols();
        let r = self.rows.len().div_ceil(c).max(1);
        let pts: Vec<[f64; 2]> = self
            .rows
            .iter()
            .flat_map(|row| row.stick_frames.iter().flat_map(frame_extent))
            .collect();
        let zr = range(pts.iter().map(|p| p[0]), 0.06);
        let yr = range(pts.iter().map(|p| p[1]).chain([0.0]), 0.04);
        let y_floor = -0.05 * (yr.1 - yr.0).max(0.5);
        for (row, area) in self.rows.iter().zip(root.split_evenly((r, c))) {
            let caption = match row.z.filter(|z| drawable(*z)) {
                Some(z) => format!("{}: z = {z:.2} ({:.0} %)", row.label, percentile_from_z(z)),
                None => format!("{}: no result", row.label),
            };
            let (w, h) = plot_px(area.dim_in_pixel(), 45, 35, 28, 8);
            let (z, y) = equal_aspect(zr, (y_floor, yr.1), w, h);
            let mut chart = ChartBuilder::on(&area)
                .margin(8)
                .caption(caption, (F, 16))
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(z.0..z.1, y.0..y.1)
                .map_err(msg)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(4)
                .y_labels(6)
                .x_desc("z (m)")
                .y_desc("y (m)")
                .label_style((F, 12))
                .axis_desc_style((F, 13))
                .draw()
                .map_err(msg)?;
            ground(&mut chart, z, y.0)?;
            let n = row.stick_frames.len();
            for (k, f) in row.stick_frames.iter().enumerate() {
                draw_stick(&mut chart, f, 0.0, shade(k, n), 2)?;
            }
        }
        Ok(())
    }
}
