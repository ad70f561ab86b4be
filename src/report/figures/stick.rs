//! The stick figure of a prediction: all snapshots overlaid, and a film strip of the
//! snapshots side by side with the collision circles; its pieces also draw the study's sticks.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::chart::{
    cartesian, circle_path, drawable, line, range, titled, Chart, DrawResult, BLUE, CIRCLE_BLUE,
    GROUND,
};
use super::BodyPointsFrame;
use crate::dynamics::BodyPoints;
use crate::report::font::FAMILY as F;
use crate::report::render::{msg, Figure};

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
pub(super) fn head(p: &BodyPoints) -> Option<([f64; 2], f64)> {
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
pub(super) fn frame_extent(f: &BodyPointsFrame) -> Vec<[f64; 2]> {
    let p = &f.points;
    let mut v = vec![
        p.hip, p.shoulder, p.elbow, p.hand, p.knee, p.ankle, p.mtp, p.toe, p.heel,
    ];
    if let Some((c, r)) = head(p) {
        v.push([c[0] - r, c[1] + r]);
        v.push([c[0] + r, c[1] - r]);
    }
    if let Some(corners) = f.box_corners() {
        v.extend(corners);
    }
    v
}

/// Draw one stick figure shifted forward by `dz`, m.
pub(super) fn draw_stick<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    f: &BodyPointsFrame,
    dz: f64,
    colour: RGBColor,
    width: u32,
) -> DrawResult {
    let p = &f.points;
    let at = |a: [f64; 2]| (a[0] + dz, a[1]);
    let style = colour.stroke_width(width);
    if let Some([lo, _, hi, _]) = f.box_corners() {
        let (z0, z1, y0, y1) = (lo[0] + dz, hi[0] + dz, lo[1], hi[1]);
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
pub(super) fn shade(k: usize, n: usize) -> RGBColor {
    let f = if n > 1 {
        k as f64 / (n - 1) as f64
    } else {
        1.0
    };
    let v = (190.0 * (1.0 - f)).round() as u8;
    RGBColor(v, v, v)
}

pub(super) fn ground<DB: DrawingBackend>(
    chart: &mut Chart<DB>,
    z: (f64, f64),
    y0: f64,
) -> DrawResult {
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

pub(super) struct StickFigure {
    pub(super) title: String,
    pub(super) frames: Vec<BodyPointsFrame>,
    pub(super) circles: Vec<Vec<([f64; 2], f64)>>,
    pub(super) hand_path: Vec<(f64, f64)>,
}

/// The stick figure's geometry: both panels share one scale (px per metre), chosen so that the
/// overlay and the film strip fill [`STICK_WIDTH_PX`]; the height follows.
pub(super) struct StickLayout {
    zr: (f64, f64),
    ys: (f64, f64),
    y_floor: f64,
    slot_m: f64,
    left_px: u32,
    size: (u32, u32),
}

pub(super) const STICK_WIDTH_PX: u32 = 1700;
/// Pixels around a panel's plot: y labels + margins (horizontal); title, caption, x labels and
/// margins (vertical).
pub(super) const PANEL_PAD: (u32, u32) = (75, 125);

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

/// A stick panel's chart and the `(z, y)` ranges it shows, m.
pub(super) type PanelChart<'a, DB> = (Chart<'a, DB>, (f64, f64), (f64, f64));

/// Pixel sizes around an equal-aspect panel's plot: margin, x and y label areas, and the
/// caption's height (its font is 16 px).
#[derive(Clone, Copy)]
pub(super) struct PanelPad {
    pub(super) margin: u32,
    pub(super) x_label: u32,
    pub(super) y_label: u32,
    pub(super) caption: u32,
}

/// The stick figure's panels.
const STICK_PANEL: PanelPad = PanelPad {
    margin: 10,
    x_label: 45,
    y_label: 55,
    caption: 30,
};

/// An equal-aspect panel on `area` (the stick figure's and the study's small multiples): its
/// caption, and the `(z, y)` ranges, m, widened so that one metre has the same length on both
/// axes; returns the chart and the ranges it shows.
pub(super) fn equal_aspect_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    z: (f64, f64),
    y: (f64, f64),
    pad: PanelPad,
) -> Result<PanelChart<'a, DB>, String> {
    let (w, h) = plot_px(
        area.dim_in_pixel(),
        pad.y_label,
        pad.x_label,
        pad.caption,
        pad.margin,
    );
    let (z, y) = equal_aspect(z, y, w, h);
    let chart = cartesian(area, caption, (pad.margin, pad.x_label, pad.y_label), z, y)?;
    Ok((chart, z, y))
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
        let root = titled(root, &self.title)?;
        let (left, right) = root.split_horizontally(left_px);
        let n = self.frames.len();

        // Overlay of all snapshots.
        {
            let (mut chart, z, y) =
                equal_aspect_chart(&left, "overlaid (light → dark)", zr, ys, STICK_PANEL)?;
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
            let (mut chart, z, _) = equal_aspect_chart(
                &right,
                "in time (blue: collision circles of the body, and of the box: radius depth/2 at the hands)",
                strip,
                ys,
                STICK_PANEL,
            )?;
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
