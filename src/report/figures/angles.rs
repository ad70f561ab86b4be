//! Joint angle profiles of the six strength-limited joints.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{legend, line, range, time_chart, time_range, titled, DrawResult, Key, WIDE};
use crate::report::render::Figure;

pub(super) struct AnglesFigure {
    pub(super) title: String,
    pub(super) t: Vec<f64>,
    pub(super) lines: Vec<(String, RGBColor, Vec<f64>)>,
}

impl Figure for AnglesFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = titled(root, &self.title)?;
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
