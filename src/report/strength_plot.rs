//! Plots of a strength database's surfaces: for each joint and direction a heat map of peak
//! torque over the valid (angle, velocity) range and torque–angle slices at fixed velocities,
//! as SVG and PNG. Text uses the bundled font (see [`super::font`]) unless the caller gives one.
//! (Moved here from `strength::plot`: the science modules know no files; `report` draws.)

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::font;
use super::render::{write_svg_png, Figure};
use crate::strength::{BodySize, DirectionStrength, StrengthDb};
use crate::{Result, GRAVITY_M_S2};

const FONT_CANDIDATES: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// A sans-serif font file on this machine, if one of the usual paths exists. Plotting no
/// longer needs one (the font is bundled); kept for callers that want a system font.
pub fn find_system_font() -> Option<PathBuf> {
    FONT_CANDIDATES
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

fn colour(t: f64) -> RGBColor {
    // A perceptually ordered ramp (dark blue → teal → yellow), t in 0…1.
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let t = t.clamp(0.0, 1.0);
    let k = STOPS.iter().position(|s| s.0 >= t).unwrap_or(4).max(1);
    let (t0, c0) = STOPS[k - 1];
    let (t1, c1) = STOPS[k];
    let f = (t - t0) / (t1 - t0);
    let mix = |i: usize| (c0[i] + f * (c1[i] - c0[i])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// Write `<joint>_<direction>.svg` and `.png` for every entry of `db` into `out_dir`, for
/// `body`, z = 0. Returns the files written. `font` is the bytes of a TTF/OTF font that
/// replaces the default (bundled DejaVu Sans, or `$DYNLIFT_FONT`); `None` keeps the default.
pub fn plot_database(
    db: &StrengthDb,
    body: &BodySize,
    out_dir: &Path,
    font: Option<Vec<u8>>,
) -> Result<Vec<PathBuf>> {
    match font {
        Some(bytes) => font::use_font_bytes(bytes, "--font")?,
        None => font::ensure_font()?,
    }
    let mut written = Vec::new();
    for e in db.entries() {
        let stem = format!("{}_{}", e.joint.name(), e.direction.name());
        let fig = SurfaceFigure { db, e, body };
        written.extend(write_svg_png(out_dir, &stem, &fig)?);
    }
    Ok(written)
}

struct SurfaceFigure<'a> {
    db: &'a StrengthDb,
    e: &'a DirectionStrength,
    body: &'a BodySize,
}

impl Figure for SurfaceFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 480)
    }
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        draw(root, self.db, self.e, self.body)
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    db: &StrengthDb,
    e: &DirectionStrength,
    body: &BodySize,
) -> std::result::Result<(), String> {
    let err = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(err)?;
    let scale = db.body_scaling.ratio(body);
    let m_g_h = body.mass_kg * GRAVITY_M_S2 * body.stature_m;
    // Grid in anatomical flexion angle and flexion velocity (the surface's own velocity range
    // mapped to flexion velocity).
    let [q0, q1] = e.angle_range_rad;
    let v_flex = |w: f64| e.surface_velocity(w); // the map is its own inverse
    let (va, vb) = (
        v_flex(e.velocity_range_rad_s[0]),
        v_flex(e.velocity_range_rad_s[1]),
    );
    let (v0, v1) = (va.min(vb), va.max(vb));
    let (nq, nv) = (80usize, 60usize);
    let value = |q: f64, v: f64| e.peak_torque(q, v, scale, m_g_h).0;
    let mut tmax: f64 = 1e-9;
    for i in 0..=nq {
        for k in 0..=nv {
            let q = q0 + (q1 - q0) * i as f64 / nq as f64;
            let v = v0 + (v1 - v0) * k as f64 / nv as f64;
            tmax = tmax.max(value(q, v));
        }
    }
    let title = format!(
        "{} {} (model {}), {} surface, {:.0} kg / {:.2} m, z = 0; both sides for bilateral joints",
        e.joint,
        e.direction,
        if e.model_sign > 0.0 { "+" } else { "−" },
        e.surface.kind_name(),
        body.mass_kg,
        body.stature_m
    );
    let root = root.titled(&title, ("sans-serif", 18)).map_err(err)?;
    let (left, right) = root.split_horizontally(560);
    let (heat, bar) = left.split_horizontally(480);
    {
        let mut chart = ChartBuilder::on(&heat)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .caption("peak torque (N·m)", ("sans-serif", 15))
            .build_cartesian_2d(q0.to_degrees()..q1.to_degrees(), v0..v1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("anatomical flexion angle (deg)")
            .y_desc("flexion velocity (rad/s)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        let (dq, dv) = ((q1 - q0) / nq as f64, (v1 - v0) / nv as f64);
        chart
            .draw_series((0..nq).flat_map(|i| {
                (0..nv).map(move |k| {
                    let q = q0 + dq * (i as f64 + 0.5);
                    let v = v0 + dv * (k as f64 + 0.5);
                    let c = colour(value(q, v) / tmax);
                    Rectangle::new(
                        [
                            ((q - 0.5 * dq).to_degrees(), v - 0.5 * dv),
                            ((q + 0.5 * dq).to_degrees(), v + 0.5 * dv),
                        ],
                        c.filled(),
                    )
                })
            }))
            .map_err(err)?;
    }
    {
        let mut chart = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(50)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..1.0, 0.0..tmax)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let n = 100;
        chart
            .draw_series((0..n).map(|i| {
                let a = tmax * i as f64 / n as f64;
                let b = tmax * (i + 1) as f64 / n as f64;
                Rectangle::new(
                    [(0.0, a), (1.0, b)],
                    colour((a + b) / (2.0 * tmax)).filled(),
                )
            }))
            .map_err(err)?;
    }
    {
        let mut chart = ChartBuilder::on(&right)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .caption("slices at fixed flexion velocity", ("sans-serif", 15))
            .build_cartesian_2d(q0.to_degrees()..q1.to_degrees(), 0.0..tmax * 1.05)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("anatomical flexion angle (deg)")
            .y_desc("peak torque (N·m)")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        let velocities = [-4.0, -2.0, 0.0, 2.0, 4.0];
        for (idx, &v) in velocities.iter().enumerate() {
            if v < v0 - 1e-9 || v > v1 + 1e-9 {
                continue;
            }
            let c = Palette99::pick(idx).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    (0..=nq).map(|i| {
                        let q = q0 + (q1 - q0) * i as f64 / nq as f64;
                        (q.to_degrees(), value(q, v))
                    }),
                    c.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("{v:+.0} rad/s"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}
