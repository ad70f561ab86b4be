//! Study figures: each subject's z-score (percentile on the right axis) and each subject's
//! stick diagram as small multiples on one scale.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::chart::{drawable, range, titled, DrawResult, BLUE};
use super::stick::{draw_stick, equal_aspect_chart, frame_extent, ground, shade, PanelPad};
use super::StudyFigureRow;
use crate::report::font::FAMILY as F;
use crate::report::render::{draw_on_bitmap, msg, Figure};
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
        let scale = self.scale();
        for (row, area) in self.rows.iter().zip(self.panels(root)?) {
            self.draw_panel(&area, row, scale)?;
        }
        Ok(())
    }

    /// The same pixels as [`Figure::draw`] on one bitmap, with each row of panels drawn on its
    /// own band of `rgb` in parallel: the title and the panels' places are laid out on the
    /// whole bitmap first, and each panel is then drawn on a band backend at the same pixel
    /// offsets (plotters maps coordinates by integer offsets, so the pixels are the same; the
    /// study's `study_sticks.png` is 1600×1920 and was the serial tail of `dynlift study`, #14).
    fn draw_rgb(&self, rgb: &mut [u8]) -> DrawResult {
        use rayon::prelude::*;
        let (w, h) = self.size();
        let rects: Vec<((i32, i32), (u32, u32))> = {
            let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
            let rects = self
                .panels(&root)?
                .iter()
                .take(self.rows.len())
                .map(|a| (a.get_base_pixel(), a.dim_in_pixel()))
                .collect();
            root.present().map_err(msg)?;
            rects
        };
        // Each band: its first pixel row, its height and its panels; the bands in order and
        // apart, or the figure is drawn on the whole bitmap.
        let mut bands: Vec<(usize, usize, Vec<usize>)> = Vec::new();
        for (k, &((_, y), (_, ph))) in rects.iter().enumerate() {
            let (y, ph) = (y.max(0) as usize, ph as usize);
            match bands.last_mut() {
                Some(b) if b.0 == y && b.1 == ph => b.2.push(k),
                _ => bands.push((y, ph, vec![k])),
            }
        }
        let ordered = bands.windows(2).all(|b| b[0].0 + b[0].1 <= b[1].0)
            && bands.last().is_none_or(|b| b.0 + b.1 <= h as usize);
        if !ordered {
            return draw_on_bitmap(self, rgb);
        }
        let row_bytes = w as usize * 3;
        let mut slices = Vec::with_capacity(bands.len());
        let mut rest: &mut [u8] = rgb;
        let mut at = 0;
        for (y, ph, panels) in &bands {
            let (_, tail) = std::mem::take(&mut rest).split_at_mut((y - at) * row_bytes);
            let (band, tail) = tail.split_at_mut(ph * row_bytes);
            rest = tail;
            at = y + ph;
            slices.push((band, *ph, panels));
        }
        let scale = self.scale();
        slices
            .into_par_iter()
            .map(|(band, ph, panels)| -> DrawResult {
                let root = BitMapBackend::with_buffer(band, (w, ph as u32)).into_drawing_area();
                for &k in panels {
                    let ((x, _), (pw, _)) = rects[k];
                    let area = root.clone().shrink((x, 0), (pw, ph as u32));
                    self.draw_panel(&area, &self.rows[k], scale)?;
                }
                root.present().map_err(msg)
            })
            .collect::<Result<Vec<()>, String>>()?;
        Ok(())
    }
}

/// The one scale of every panel: z range, y range and the floor drawn below y = 0, m.
#[derive(Clone, Copy)]
struct SticksScale {
    zr: (f64, f64),
    yr: (f64, f64),
    y_floor: f64,
}

impl StudySticksFigure<'_> {
    fn scale(&self) -> SticksScale {
        let pts: Vec<[f64; 2]> = self
            .rows
            .iter()
            .flat_map(|row| row.stick_frames.iter().flat_map(frame_extent))
            .collect();
        let zr = range(pts.iter().map(|p| p[0]), 0.06);
        let yr = range(pts.iter().map(|p| p[1]).chain([0.0]), 0.04);
        let y_floor = -0.05 * (yr.1 - yr.0).max(0.5);
        SticksScale { zr, yr, y_floor }
    }

    /// The white page with the title, and each subject's panel area on it (row by row).
    fn panels<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<DrawingArea<DB, Shift>>, String> {
        let root = titled(
            root,
            "predicted lifts (light → dark: start → end; one scale)",
        )?;
        let c = self.cols();
        let r = self.rows.len().div_ceil(c).max(1);
        Ok(root.split_evenly((r, c)))
    }

    /// One subject's panel.
    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        row: &StudyFigureRow,
        scale: SticksScale,
    ) -> DrawResult {
        let SticksScale { zr, yr, y_floor } = scale;
        let caption = match row.z.filter(|z| drawable(*z)) {
            Some(z) => format!("{}: z* = {z:.3} ({:.1} %)", row.label, percentile_from_z(z)),
            None => format!("{}: no result", row.label),
        };
        let (mut chart, z, y) =
            equal_aspect_chart(area, &caption, zr, (y_floor, yr.1), SMALL_MULTIPLE)?;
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
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::BodyPoints;
    use crate::report::figures::BodyPointsFrame;
    use crate::report::HeldBox;

    /// A crouched-to-upright stick figure, `k` of `n` snapshots, shifted by `dz` m.
    fn frame(k: usize, n: usize, dz: f64) -> BodyPointsFrame {
        let s = k as f64 / (n - 1) as f64;
        let p = |z: f64, y: f64| [z + dz, y];
        BodyPointsFrame {
            t_s: s,
            points: BodyPoints {
                hip: p(-0.1 + 0.05 * s, 0.6 + 0.3 * s),
                shoulder: p(0.2 - 0.2 * s, 1.0 + 0.45 * s),
                elbow: p(0.3 - 0.1 * s, 0.8 + 0.4 * s),
                hand: p(0.42, 0.1 + 0.9 * s),
                knee: p(0.2 - 0.15 * s, 0.35 + 0.15 * s),
                ankle: p(0.0, 0.08),
                mtp: p(0.15, 0.0),
                toe: p(0.2, 0.0),
                heel: p(-0.05, 0.0),
            },
            held_box: HeldBox::NONE,
        }
    }

    fn rows(count: usize) -> Vec<StudyFigureRow> {
        (0..count)
            .map(|i| StudyFigureRow {
                label: format!("S{i}"),
                z: (i != 2).then_some(0.1 * i as f64 - 0.5),
                stick_frames: if i == 3 {
                    Vec::new()
                } else {
                    (0..7).map(|k| frame(k, 7, 0.01 * i as f64)).collect()
                },
            })
            .collect()
    }

    /// The panels drawn band by band in parallel give the pixels of the whole figure drawn on
    /// one bitmap (the trait's default), for a full grid, a short last row and one panel.
    #[test]
    fn banded_sticks_png_has_the_pixels_of_one_bitmap() {
        crate::report::font::ensure_font().unwrap();
        for count in [19, 7, 5, 1] {
            let rows = rows(count);
            let fig = StudySticksFigure { rows: &rows };
            let (w, h) = fig.size();
            let mut whole = vec![0u8; w as usize * h as usize * 3];
            draw_on_bitmap(&fig, &mut whole).unwrap();
            let mut banded = vec![0u8; whole.len()];
            fig.draw_rgb(&mut banded).unwrap();
            let differing = whole.iter().zip(&banded).filter(|(a, b)| a != b).count();
            assert_eq!(differing, 0, "{count} panels: {differing} bytes differ");
            // Something was drawn beyond the white page.
            assert!(banded.iter().filter(|&&v| v < 128).count() > 1000);
        }
    }
}
