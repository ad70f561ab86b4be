//! The static (standing) calibration trial (`--static FILE`): the subject stands still,
//! upright, legs straight, arms hanging straight at the sides, feet flat — the model's standing
//! posture ([`Model::standing_posture`]). From it:
//!
//! - **Segment lengths** (the medians of the marker distances over the still frames), which
//!   replace the dynamic trial's (where the markers slide over moving joints) and, through
//!   [`subject_with_lengths`], the stature-based lengths of the model itself;
//! - **the stature**, when not given, from the standing hip height (thigh + shank + ankle
//!   height) as for a dynamic trial, but measured while still;
//! - **posture offsets**: the coordinates the markers give in the standing posture minus the
//!   model's standing coordinates. Where both markers of a line ride on one rigid segment —
//!   the sole (heel and toe markers) and the pelvis (ASIS and PSIS, when mapped) — the
//!   standing offset is the constant slope of that line against the segment and is
//!   subtracted from every frame of the dynamic trial. The other lines join markers on two
//!   segments (the knee marker rides on the thigh, the ankle marker on the shank), so their
//!   error turns with the joint between them: their standing offsets are reported
//!   ([`StandingCalibration::standing_offsets`]), not subtracted (on generated trials with
//!   markers 1–3 cm off the joint centres, subtracting them made the angles of a lift worse).
//!
//! The trial must be still: a landmark whose 95th-percentile distance from its median
//! position exceeds [`MAX_STANDING_SPREAD_M`] is an input error naming it; and it must last at
//! least [`MIN_STANDING_DURATION_S`].

use super::import::ImportedTrial;
use super::segments::MarkerSegmentLengths;
use super::Landmark;
use crate::error::{Error, Result};
use crate::model::{Dof, Model, SubjectSpec, NDOF};
use serde::Serialize;

/// Shortest static trial, s (first to last frame): a shorter one cannot show that the subject
/// stood still (one frame passes the stillness check trivially). Static trials are typically
/// 1–5 s.
pub const MIN_STANDING_DURATION_S: f64 = 0.5;
/// Largest 95th-percentile distance of a landmark from its median position over a standing
/// trial, m: beyond it the subject was not standing still.
pub const MAX_STANDING_SPREAD_M: f64 = 0.05;
/// A standing offset larger than this (rad) is warned about: the subject probably did not
/// stand as asked (upright, legs straight, arms hanging straight), or a marker is mislabelled.
pub const LARGE_OFFSET_RAD: f64 = 0.3;

/// What a standing calibration trial gives (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StandingCalibration {
    /// The static trial's file.
    pub source: String,
    /// Frames used.
    pub frames: usize,
    /// Segment lengths measured standing, m.
    pub segment_lengths: MarkerSegmentLengths,
    /// Median coordinates from the markers standing minus the model's standing coordinates
    /// (z, y m; β, q1 … q7 rad; β only with pelvis markers).
    pub standing_offsets: [f64; NDOF],
    /// What [`apply_standing`] subtracts from every frame of a dynamic trial (z, y m; β,
    /// q1 … q7 rad): the standing slope of the lines two markers on one rigid segment define
    /// — the sole (heel, toe: ankle and MTP) and, with pelvis markers, the pelvis (β, with
    /// spine and hip) — and nothing for the lines whose two markers ride on different segments
    /// (see the module documentation).
    pub posture_offsets: [f64; NDOF],
    /// Largest landmark spread over the trial (95th percentile distance from its median), m.
    pub max_spread_m: f64,
    /// Things the user should know.
    pub warnings: Vec<String>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Calibrate from a standing trial imported with `model`'s constants (any events ignored).
/// `pelvis_markers`: whether β was read from ASIS/PSIS markers (else β is not calibrated).
pub fn calibrate_standing(
    standing: &ImportedTrial,
    model: &Model,
    pelvis_markers: bool,
) -> Result<StandingCalibration> {
    let n = standing.postures.len();
    if n == 0 {
        return Err(Error::input(
            &standing.source,
            "static trial",
            "has no frames",
        ));
    }
    // Stillness and medians need the subject standing for a while (one frame passes the
    // stillness check trivially).
    let span = match (standing.times_s.first(), standing.times_s.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    if span.is_nan() || span < MIN_STANDING_DURATION_S {
        return Err(Error::input(
            &standing.source,
            "static trial",
            format!(
                "{n} frame{} over {span:.3} s; at least {MIN_STANDING_DURATION_S} s of standing \
                 still is needed to judge the stillness and take the medians",
                if n == 1 { "" } else { "s" }
            ),
        ));
    }
    // Stillness, on the planar landmarks.
    let mut max_spread: f64 = 0.0;
    type Point = fn(&super::PlanarLandmarks) -> [f64; 2];
    let points: [(Landmark, Point); 8] = [
        (Landmark::Shoulder, |p| p.shoulder),
        (Landmark::Elbow, |p| p.elbow),
        (Landmark::Wrist, |p| p.wrist),
        (Landmark::Hip, |p| p.hip),
        (Landmark::Knee, |p| p.knee),
        (Landmark::Ankle, |p| p.ankle),
        (Landmark::Heel, |p| p.heel),
        (Landmark::Toe, |p| p.toe),
    ];
    for (landmark, get) in points {
        let pts: Vec<[f64; 2]> = standing.landmarks.iter().map(get).collect();
        let m = [
            median(pts.iter().map(|p| p[0]).collect()),
            median(pts.iter().map(|p| p[1]).collect()),
        ];
        let mut d: Vec<f64> = pts
            .iter()
            .map(|p| (p[0] - m[0]).hypot(p[1] - m[1]))
            .collect();
        d.sort_by(f64::total_cmp);
        let p95 = d[((0.95 * (n - 1) as f64).round() as usize).min(n - 1)];
        if p95 > MAX_STANDING_SPREAD_M {
            return Err(Error::input(
                &standing.source,
                "static trial",
                format!(
                    "the {} marker moves by {p95:.3} m (95th percentile distance from its \
                     median position; at most {MAX_STANDING_SPREAD_M} m): a static trial is \
                     the subject standing still, upright, legs straight, arms hanging",
                    landmark.key()
                ),
            ));
        }
        max_spread = max_spread.max(p95);
    }
    let reference = model.standing_posture();
    let mut standing_offsets = [0.0; NDOF];
    let mut warnings = Vec::new();
    for (k, offset) in standing_offsets.iter_mut().enumerate() {
        if k == Dof::Beta.index() && !pelvis_markers {
            continue;
        }
        *offset = median(standing.postures.iter().map(|p| p.q[k]).collect()) - reference[k];
        if k >= 2 && offset.abs() > LARGE_OFFSET_RAD {
            warnings.push(format!(
                "{}: the {} angle standing is {:.2} rad from the model's standing posture \
                 (more than {LARGE_OFFSET_RAD}); was the subject upright, legs straight, arms \
                 hanging straight? Is the marker map right?",
                standing.source,
                Dof::ALL[k].name(),
                *offset
            ));
        }
    }
    // What is subtracted: the lines of two markers on one rigid segment only. The sole line
    // (heel, toe) read δ too steep turns q7 by −δ and q6 by +δ, so δ = −Δq7: q6 += Δq7,
    // q7 −= Δq7. The pelvis line (PSIS → ASIS): β −= Δβ, which moves spine and hip (q1 =
    // ψ_trunk − β, q4 = ψ_thigh − π − β) by +Δβ.
    let mut posture_offsets = [0.0; NDOF];
    let foot = standing_offsets[Dof::Mtp.index()];
    posture_offsets[Dof::Ankle.index()] = -foot;
    posture_offsets[Dof::Mtp.index()] = foot;
    let beta = standing_offsets[Dof::Beta.index()];
    posture_offsets[Dof::Beta.index()] = beta;
    posture_offsets[Dof::Spine.index()] = -beta;
    posture_offsets[Dof::Hip.index()] = -beta;
    Ok(StandingCalibration {
        source: standing.source.clone(),
        frames: n,
        segment_lengths: standing.segment_lengths,
        standing_offsets,
        posture_offsets,
        max_spread_m: max_spread,
        warnings,
    })
}

/// Apply a standing calibration to a dynamic trial: its segment lengths become the standing
/// ones and the standing offsets are subtracted from every frame's coordinates (the grip, a
/// measured point, stays as measured).
pub fn apply_standing(trial: &mut ImportedTrial, calibration: &StandingCalibration) {
    trial.segment_lengths = calibration.segment_lengths;
    for p in &mut trial.postures {
        for (q, o) in p.q.iter_mut().zip(&calibration.posture_offsets) {
            *q -= o;
        }
    }
    trial.warnings.extend(calibration.warnings.iter().cloned());
    trial.standing = Some(calibration.source.clone());
}

/// The subject with the segment lengths the markers measure (spine hip → shoulder, upper arm,
/// forearm to the grip, thigh, shank, ankle height) where they lie in the allowed ranges;
/// returns the spec and the lengths left out (name, value, why).
pub fn subject_with_lengths(
    lengths: &MarkerSegmentLengths,
    subject: &SubjectSpec,
) -> (SubjectSpec, Vec<String>) {
    let share = super::angles::WRIST_TO_GRIP_SHARE_OF_FOREARM_LINK;
    let mut spec = *subject;
    let mut left_out = Vec::new();
    let candidates: [(&str, Option<f64>); 6] = [
        ("spine_length_m", lengths.spine_m),
        ("upper_arm_length_m", lengths.upper_arm_m),
        (
            "forearm_length_m",
            lengths.forearm_to_wrist_m.map(|f| f / (1.0 - share)),
        ),
        ("thigh_length_m", lengths.thigh_m),
        ("shank_length_m", lengths.shank_m),
        ("ankle_height_m", lengths.ankle_height_m),
    ];
    for (name, v) in candidates {
        let Some(v) = v else { continue };
        let mut trial_spec = spec;
        let s = &mut trial_spec.segments;
        match name {
            "spine_length_m" => s.spine_length_m = Some(v),
            "upper_arm_length_m" => s.upper_arm_length_m = Some(v),
            "forearm_length_m" => s.forearm_length_m = Some(v),
            "thigh_length_m" => s.thigh_length_m = Some(v),
            "shank_length_m" => s.shank_length_m = Some(v),
            _ => s.ankle_height_m = Some(v),
        }
        match trial_spec
            .validate("markers")
            .and_then(|_| Model::new(&trial_spec).map(|_| ()))
        {
            Ok(()) => spec = trial_spec,
            Err(e) => left_out.push(format!("{name} = {v:.4}: {e}")),
        }
    }
    (spec, left_out)
}
