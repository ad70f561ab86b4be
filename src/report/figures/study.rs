//! Study figures: each subject's z-score (percentile on the right axis) and each subject's
//! stick diagram as small multiples on one scale.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::chart::{drawable, range, titled, DrawResult, BLUE};
use super::stick::{draw_stick, equal_aspect_chart, frame_extent, ground, shade, PanelPad};
use super::StudyFigureRow;
use crate::report::font::FAMILY as F;
use crate::report::render::{msg, Figure};
use crate::strength::percentile_from_z;

pub(super) struct StudyZFigure<'a> {
    pub(super) rows: &'a [StudyFigureRow],
}

impl Figure for StudyZFigure<'_> {
    fn size(&self) -> (u32, u32) {
        ((260 + 110 * self.rows.len()).clamp(700, 2400) as u32, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = titled(root, "strength z-score per subject")?;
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
                        format!("{z:.3} ({:.1} %)", percentile_from_z(*z)),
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

pub(super) struct StudySticksFigure<'a> {
    pub(super) rows: &'a [StudyFigureRow],
}

pub(super) const CELL: (u32, u32) = (320, 470);

/// Each subject's panel.
const SMALL_MULTIPLE: PanelPad = PanelPad {
    margin: 8,
    x_label: 35,
    y_label: 45,
    caption: 28,
};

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
        let root = titled(
            root,
            "predicted lifts (light → dark: start → end; one scale)",
        )?;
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
                Some(z) => format!("{}: z* = {z:.3} ({:.1} %)", row.label, percentile_from_z(z)),
                None => format!("{}: no result", row.label),
            };
            let (mut chart, z, y) =
                equal_aspect_chart(&area, &caption, zr, (y_floor, yr.1), SMALL_MULTIPLE)?;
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
