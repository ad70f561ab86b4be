//! Ground reaction force and the zero-moment point against the foot support region.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    dashed, drawable, legend, line, range, time_chart, time_range, titled, DrawResult, Key, BLUE,
    GREEN, ORANGE, TALL_LABELS, VERMILLION,
};
use crate::report::render::{msg, Figure};

pub(super) struct GrfFigure {
    pub(super) title: String,
    pub(super) t: Vec<f64>,
    pub(super) grf: Vec<[f64; 2]>,
    pub(super) zmp: Vec<f64>,
    pub(super) fsr: (f64, f64),
    pub(super) body_weight_n: f64,
}

impl Figure for GrfFigure {
    fn size(&self) -> (u32, u32) {
        (1200, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = titled(root, &self.title)?;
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
