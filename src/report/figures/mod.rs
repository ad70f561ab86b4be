//! Figures of a motion prediction and of a study, like the paper's (SPEC §8): stick-figure
//! snapshots, joint angle profiles, ground reaction and ZMP, joint torques against their
//! dynamic and static strength limits with the active limits shaded, and per-subject z-scores
//! with small-multiple stick diagrams. A prediction's figures are SVG; the two study figures
//! SVG and PNG (README), both by the same drawing code.
//!
//! Drawing choices:
//! - Angles and torques are in the model's sign with the anatomical name of the positive
//!   direction in the legend (e.g. "hip (+ extension)"); angles are measured from the
//!   anatomical neutral posture (the ankle from the flat foot), in degrees.
//! - The box is the rectangle the constraint rows hold ([`HeldBox`]): the task's depth
//!   front-to-back and height bottom-to-top, centred forward on the hand (grip) point, its
//!   bottom the grip height below it (0: the hands under the box). The paper's collision rows
//!   also keep the hand depth/2 clear of each body circle; the snapshot strip draws that
//!   clearance circle with the body's collision circles.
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

use super::font;
use super::held_box::HeldBox;
use super::render::{render_svg, write_svg_png};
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
    /// The box held at the hands ([`HeldBox::NONE`]: no box).
    pub held_box: HeldBox,
}

impl BodyPointsFrame {
    /// The corners of the box as drawn (back bottom, front bottom, front top, back top), `[z, y]`,
    /// m; `None` when there is no box or the hand is not drawable (not finite or beyond 1e9 m).
    pub fn box_corners(&self) -> Option<[[f64; 2]; 4]> {
        let hand = self.points.hand;
        (self.held_box.is_drawn() && hand.iter().all(|&v| chart::drawable(v)))
            .then(|| self.held_box.corners_at(hand))
    }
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
/// times `t_s` (s) with the body `body` drawn at each sample, holding `held_box`.
pub fn stick_frames(
    t_s: &[f64],
    body: &BodySeries,
    held_box: HeldBox,
    count: usize,
) -> Vec<BodyPointsFrame> {
    frame_indices(t_s.len().min(body.points.len()), count)
        .into_iter()
        .map(|i| BodyPointsFrame {
            t_s: t_s[i],
            points: body.points[i],
            held_box,
        })
        .collect()
}

/// Write the figures of one motion prediction into `dir` (created if missing): `stick`,
/// `angles`, `grf` and `torques`, each as `.svg` (vector: the report inlines them and any
/// browser shows them; a PNG of each cost about ten times the SVG's drawing, #14). `body` is
/// the body at every sample of `series` ([`crate::dynamics::body_series`]), `active` are the
/// spans where a strength limit binds (shaded in `torques`), `held_box` the box at the hands,
/// and `title` heads every figure ([`figure_title`]). Returns the files written.
pub fn write_prediction_figures(
    dir: &Path,
    series: &TimeSeries,
    body: &BodySeries,
    active: &[ActiveLimit],
    held_box: HeldBox,
    title: &str,
) -> Result<Vec<PathBuf>> {
    let figures = prediction_figures_svg(series, body, active, held_box, title)?;
    write_svgs(dir, &figures)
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
    held_box: HeldBox,
    title: &str,
) -> Result<Vec<(String, String)>> {
    font::ensure_font()?;
    let n = check_series(series, body)?;
    held_box.check("figures")?;
    let f = PredictionFigures::new(n, series, body, active, held_box, title);
    Ok(vec![
        ("stick".into(), render_svg("stick.svg", &f.stick)?),
        ("angles".into(), render_svg("angles.svg", &f.angles)?),
        ("grf".into(), render_svg("grf.svg", &f.grf)?),
        ("torques".into(), render_svg("torques.svg", &f.torques)?),
    ])
}

/// The four figures of a prediction, ready to draw.
struct PredictionFigures {
    stick: StickFigure,
    angles: AnglesFigure,
    grf: GrfFigure,
    torques: TorquesFigure,
}

impl PredictionFigures {
    /// The figures of `n` checked samples of `series` and `body`.
    fn new(
        n: usize,
        series: &TimeSeries,
        body: &BodySeries,
        active: &[ActiveLimit],
        held_box: HeldBox,
        title: &str,
    ) -> PredictionFigures {
        let frames = stick_frames(&series.t, body, held_box, STICK_FRAMES);
        let circles = frame_indices(n, STICK_FRAMES)
            .into_iter()
            .map(|i| {
                let mut c = body.circles[i].clone();
                if held_box.is_drawn() {
                    c.push((body.points[i].hand, 0.5 * held_box.depth_m));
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

        let grf = GrfFigure {
            title: title.to_string(),
            t: series.t.clone(),
            grf: series.grf.clone(),
            zmp: series.zmp.clone(),
            fsr: series.fsr,
            body_weight_n: body.body_weight_n,
        };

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
        PredictionFigures {
            stick,
            angles,
            grf,
            torques,
        }
    }
}

/// Write each `(stem, SVG text)` of `figures` as `dir/<stem>.svg` (`dir` created if missing);
/// returns the paths written.
fn write_svgs(dir: &Path, figures: &[(String, String)]) -> Result<Vec<PathBuf>> {
    crate::files::atomic::create_dir(dir)?;
    figures
        .iter()
        .map(|(stem, svg)| {
            let path = dir.join(format!("{stem}.svg"));
            crate::files::write_atomic(&path, svg.as_bytes())?;
            Ok(path)
        })
        .collect()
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
