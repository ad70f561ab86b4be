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

mod angles;
pub mod capture;
mod chart;
mod grf;
mod stick;
mod study;
mod torques;

use super::render::{write_svg_png, FigureSink};
use crate::dynamics::body_series::BodySeries;
use crate::dynamics::BodyPoints;
use crate::lifting::predict::{ActiveLimit, TimeSeries};
use crate::strength::StrengthJoint;
use crate::{Error, Result};
use angles::AnglesFigure;
use chart::JOINT_COLOURS;
use grf::GrfFigure;
use stick::StickFigure;
use study::{StudySticksFigure, StudyZFigure};
use torques::{TorquePanel, TorquesFigure};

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

/// The title of a prediction's figures: the search's z* (when there is one) and the z the motion
/// was computed at (`motion_z`), both to three places as the text output prints them, so the
/// text, the report and the figures show one z (#12).
pub fn figure_title(task_name: &str, motion_z: f64, z_star: Option<f64>) -> String {
    match z_star {
        Some(z) if (z - motion_z).abs() >= 5e-4 => {
            format!("{task_name}: z* = {z:.3}; motion at z = {motion_z:.3}")
        }
        Some(z) => format!("{task_name}: z* = {z:.3}"),
        None => format!("{task_name}: motion at z = {motion_z:.3}"),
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
    // The two figures are drawn in parallel.
    let (z, sticks) = rayon::join(
        || write_svg_png(dir, "study_z", &StudyZFigure { rows }),
        || write_svg_png(dir, "study_sticks", &StudySticksFigure { rows }),
    );
    let mut written = z?;
    written.extend(sticks?);
    Ok(written)
}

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
