//! Joint torques against their dynamic and static strength limits, active limits shaded.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    dashed, drawable, legend, line, range, time_chart, time_range, titled, DrawResult, Key, BLUE,
    PANEL, VERMILLION,
};
use crate::lifting::predict::ActiveLimit;
use crate::report::render::{msg, Figure};

pub(super) struct TorquePanel {
    pub(super) label: String,
    pub(super) tau: Vec<f64>,
    pub(super) dynamic: Vec<(f64, f64)>,
    pub(super) static_limits: Option<Vec<(f64, f64)>>,
    pub(super) active: Vec<ActiveLimit>,
}

pub(super) struct TorquesFigure {
    pub(super) title: String,
    pub(super) t: Vec<f64>,
    pub(super) panels: Vec<TorquePanel>,
}

pub(super) const ACTIVE: RGBColor = RGBColor(240, 120, 40);

impl Figure for TorquesFigure {
    fn size(&self) -> (u32, u32) {
        (1500, 930)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let root = titled(root, &self.title)?;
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
