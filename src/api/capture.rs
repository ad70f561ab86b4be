//! A lab's trial: the tasks written from its lifts (`dynlift posture from-markers`), each
//! checked solvable before it is written, and the measured lift's own answer
//! (`dynlift analyze`).

use crate::capture::analysis::LiftAnalysis;
use crate::capture::export::WrittenTask;
use crate::capture::fit::{static_strength_excess, Blocking, RangeMove};
use crate::capture::segments::MarkerSegmentLengths;
use crate::capture::{LiftEvents, LiftSignal, MarkerFormat};
use crate::error::Result;
use crate::lifting::formulation::{problem_for_task, Family, Goal};
use crate::percentile::{find_percentile, Method, SearchSettings, SearchStatus};
use serde::Serialize;
use std::collections::BTreeMap;

/// Whether a task written from a trial can be solved, with the evidence.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskCheck {
    /// True when `dynlift percentile` finds a feasible motion at some z of its search range
    /// (checked by dynlift's own feasibility check).
    pub solvable: bool,
    /// The z* that search found (its default method; `None` if unsolvable).
    pub z: Option<f64>,
    /// 100·Φ(z*), %.
    pub percentile: Option<f64>,
    /// The constraint family that blocks, when unsolvable.
    pub blocking: Option<Family>,
    /// Why it blocks, in one line (empty when solvable).
    pub reason: String,
    /// Rows the posture fit could not meet (see [`crate::capture::fit`]).
    pub posture_blocks: Vec<Blocking>,
    /// Largest change of a tracked angle by the posture fit, rad.
    pub max_posture_change_rad: f64,
    /// Distance of the start and end hand targets from the measured hands, m.
    pub hand_shift_m: [f64; 2],
    /// Optimisations the check ran.
    pub solves: usize,
}

/// Check a task written from a trial: the posture fit's blocks first (a kinematic constraint
/// no posture in the tracking band meets, e.g. a collision of the box with the legs); then
/// the percentile search `dynlift percentile` runs by default (per-joint z off). Unsolvable
/// at the search's upper bound, the blocking constraint is named: the strength of the joints
/// that cannot even hold the start or end posture still at that z, else the family the search
/// left violated.
pub fn check_written_task(written: &WrittenTask) -> Result<TaskCheck> {
    let f = &written.fitted;
    let mut check = TaskCheck {
        solvable: false,
        z: None,
        percentile: None,
        blocking: None,
        reason: String::new(),
        posture_blocks: f.blocking.clone(),
        max_posture_change_rad: f.max_change_rad,
        hand_shift_m: f.hand_shift_m,
        solves: 0,
    };
    if let Some(b) = f.blocking.first() {
        check.blocking = Some(b.family);
        check.reason = b.statement();
        return Ok(check);
    }
    let task = &written.task;
    let settings = SearchSettings::for_task(task, Method::default())?;
    let r = find_percentile(task, &settings)?;
    check.solves = r.solves;
    match &r.status {
        SearchStatus::Found | SearchStatus::FeasibleAtLowerBound => {
            check.solvable = true;
            check.z = r.z;
            check.percentile = r.percentile;
        }
        SearchStatus::InfeasibleAtUpperBound {
            blocking,
            violation,
        } => {
            let z = settings.z_high;
            let problem = problem_for_task(task, Goal::Effort { z })?;
            let weak: Vec<String> = [("start", 0usize), ("end", 2)]
                .iter()
                .flat_map(|(name, k)| {
                    static_strength_excess(&problem, &f.q[*k], z)
                        .into_iter()
                        .map(move |(joint, _)| format!("{joint} at the {name}"))
                })
                .collect();
            if weak.is_empty() {
                check.blocking = Some(*blocking);
                check.reason = format!(
                    "no motion found even at z = {z} (the top of the search range): {} is \
                     violated by {violation:.3e} there; the start, middle and end postures \
                     each meet every kinematic constraint at rest, so it is the motion between \
                     them (or its strength) that no start of the search made feasible",
                    blocking.name()
                );
            } else {
                check.blocking = Some(Family::Strength);
                check.reason = format!(
                    "strength: even at z = {z} (the top of the search range) the {} cannot \
                     hold the posture still with a {:.1} N box",
                    weak.join(", "),
                    task.box_.weight_n
                );
            }
        }
        SearchStatus::Failed { reason } => {
            check.reason = format!("the percentile search failed: {reason}");
        }
    }
    Ok(check)
}

/// Control points per joint tried, in order, by [`make_solvable`]: the default 5 (one free
/// interior point per joint once the end velocities are zero), then 7 and 9, which let the
/// motion follow a measured one more closely (SPEC §5 makes the count configurable).
pub const CONTROL_POINTS_TRIED: [usize; 3] = [5, 7, 9];

/// Check a written task ([`check_written_task`]); where the percentile search finds no motion
/// with the default control points but the postures are consistent, try more
/// ([`CONTROL_POINTS_TRIED`]) and write the count that solves it into the task
/// (`[optimisation] control_points`, with a comment); as a last resort, the middle posture
/// untracked (SPEC §5: a missing posture is simply not tracked), with a comment. Returns the task as it is to be written
/// and its check (the last one tried when none solves it).
pub fn make_solvable(written: WrittenTask) -> Result<(WrittenTask, TaskCheck)> {
    let mut check = check_written_task(&written)?;
    if check.solvable || !check.posture_blocks.is_empty() {
        return Ok((written, check));
    }
    let mut solves = check.solves;
    let attempts = CONTROL_POINTS_TRIED[1..]
        .iter()
        .map(|n| (*n, true))
        .chain(std::iter::once((CONTROL_POINTS_TRIED[1], false)));
    for (n, with_mid) in attempts {
        let mut more = written.clone();
        if !with_mid {
            more.text = without_mid_posture(&more.text);
        }
        more.text.push_str(&format!(
            "\n# `dynlift percentile` found no motion with the default {} control points per joint \
             (one free interior point each){}; {n} let the motion follow the measured one.\n\
             [optimisation]\ncontrol_points = {n}\n",
            CONTROL_POINTS_TRIED[0],
            if with_mid {
                ""
            } else {
                " nor with more while tracking the middle posture"
            }
        ));
        more.task = crate::lifting::Task::from_toml_str(&more.text, &more.task.name)?;
        let c = check_written_task(&more)?;
        solves += c.solves;
        check = c;
        check.solves = solves;
        if check.solvable {
            return Ok((more, check));
        }
    }
    Ok((written, check))
}

/// The task text without its `[postures.mid]` table (a comment says why): the middle of a
/// measured lift is a moving posture, which the model may not be able to balance within the
/// tracking band where the person's own body differs from the model.
fn without_mid_posture(text: &str) -> String {
    let Some(a) = text.find("\n[postures.mid]\n") else {
        return text.to_string();
    };
    let b = text[a + 1..].find("\n[").map_or(text.len(), |k| a + 1 + k);
    format!(
        "{}\n# [postures.mid] not tracked: with it no motion was found at any z searched; the \
         start and end postures and hands are.{}",
        &text[..a],
        &text[b..]
    )
}

/// One event of a trial, as reported by `posture from-markers`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialEvent {
    /// Frame number as the file counts it.
    pub frame: i64,
    /// Time, s.
    pub time_s: f64,
    /// The model's ten coordinates (z, y m; β, q1…q7 rad).
    pub coordinates: [f64; 10],
    /// Hand `[z, y]`: z forward of the ankle, y above the floor, m.
    pub hand_m: [f64; 2],
    /// The six tracked joints' angles, deg (model sign).
    pub angles_deg: BTreeMap<String, f64>,
}

/// Start, mid and end of one lift.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrialLift {
    /// Repetition (1-based).
    pub rep: usize,
    /// Start (lift-off).
    pub start: TrialEvent,
    /// Halfway in time.
    pub mid: TrialEvent,
    /// End (placement).
    pub end: TrialEvent,
}

/// A task file written (or refused) for one lift.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskFileReport {
    /// Repetition (1-based).
    pub rep: usize,
    /// The file.
    pub path: String,
    /// Whether it was written.
    pub written: bool,
    /// The solvability check (`None` with `--no-check`).
    pub check: Option<TaskCheck>,
    /// Measured angles outside the ranges the task allows (joint limits, strength surfaces'
    /// valid ranges) and how far the posture fit moved each (see
    /// [`crate::capture::fit::RangeMove`]).
    pub range_moves: Vec<RangeMove>,
}

/// What `dynlift posture from-markers --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FromMarkersReport {
    /// The marker file.
    pub source: String,
    /// Its format.
    pub format: MarkerFormat,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Frames.
    pub frames: usize,
    /// Number of the first frame as the file counts it.
    pub first_frame: i64,
    /// Length unit of the file.
    pub file_units: &'static str,
    /// Stature used, m.
    pub stature_m: f64,
    /// Where it came from ("given", "estimated from the markers" or "estimated from the
    /// static trial").
    pub stature_source: String,
    /// The static (standing) trial whose segment lengths and standing offsets were used
    /// (`--static`), if any (absent from the JSON when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_trial: Option<String>,
    /// Landmark → marker name used.
    pub markers_used: BTreeMap<String, String>,
    /// Unit vector pointing up, in the lab's axes.
    pub up: [f64; 3],
    /// Unit vector pointing forward, in the lab's axes.
    pub forward: [f64; 3],
    /// The chosen repetition's events.
    pub events: Option<TrialLift>,
    /// What the lifts were found from.
    pub lift_signal: Option<LiftSignal>,
    /// Every lift found.
    pub lifts: Vec<TrialLift>,
    /// Segment lengths from the markers, m.
    pub segment_lengths_m: MarkerSegmentLengths,
    /// Gaps filled.
    pub gaps_filled: usize,
    /// Things the user should know.
    pub warnings: Vec<String>,
    /// The motion CSV written, if any.
    pub motion_csv: Option<String>,
    /// Task files written (or refused), with their checks.
    pub task_files: Vec<TaskFileReport>,
}

/// The events of one lift, as [`TrialLift`].
pub fn trial_lift(trial: &crate::capture::ImportedTrial, rep: usize, l: &LiftEvents) -> TrialLift {
    let at = |i: usize| {
        let p = &trial.postures[i];
        TrialEvent {
            frame: trial.first_frame + i as i64,
            time_s: trial.times_s[i],
            coordinates: p.q,
            hand_m: crate::capture::export::hand_for_task(trial, i),
            angles_deg: crate::lifting::task::POSTURE_JOINTS
                .iter()
                .map(|d| (d.name().to_string(), p.q[d.index()].to_degrees()))
                .collect(),
        }
    };
    TrialLift {
        rep,
        start: at(l.start),
        mid: at(l.mid),
        end: at(l.end),
    }
}

/// One repetition's analysis.
#[derive(Clone, Debug, Serialize)]
pub struct AnalyzedRepetition {
    /// Repetition (1-based).
    pub rep: usize,
    /// Its analysis.
    pub analysis: LiftAnalysis,
}

/// The `format` field of [`AnalyzeReport`].
pub const ANALYZE_FORMAT: &str = "dynlift-analyze";

/// What `dynlift analyze --json` prints (and writes as analysis.json).
#[derive(Clone, Debug, Serialize)]
pub struct AnalyzeReport {
    /// Always [`ANALYZE_FORMAT`].
    pub format: &'static str,
    /// Format version (1).
    pub version: u32,
    /// The marker file.
    pub source: String,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Frames.
    pub frames: usize,
    /// Stature used, m.
    pub stature_m: f64,
    /// Where it came from.
    pub stature_source: String,
    /// The static (standing) trial whose segment lengths built the model and whose standing
    /// offsets were subtracted (`--static`), if any (absent from the JSON when none, as in
    /// `dynlift serve`'s answer, which takes no static trial).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub static_trial: Option<String>,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Box weight, N.
    pub box_weight_n: f64,
    /// Strength database's name.
    pub strength_database: String,
    /// What the lifts were found from.
    pub lift_signal: Option<LiftSignal>,
    /// Every lift found, `[start, end]` s.
    pub lifts_found: Vec<[f64; 2]>,
    /// One analysis per repetition asked for.
    pub repetitions: Vec<AnalyzedRepetition>,
    /// Things the user should know.
    pub warnings: Vec<String>,
    /// Figures written.
    pub figures: Vec<String>,
}

/// A trial's coordinates as a motion CSV (`dynlift posture from-markers --out`): `#` lines
/// saying where it came from, then `time_s` and the ten coordinates per frame, m and rad,
/// model sign, readable by `dynlift inverse-dynamics` (docs/MODEL.md).
pub fn trial_motion_csv(trial: &crate::capture::ImportedTrial) -> String {
    let q: Vec<_> = trial.postures.iter().map(|p| p.q).collect();
    crate::files::motion_csv::format_coordinates_csv(
        &crate::capture::export::motion_csv_comments(trial),
        &trial.times_s,
        &q,
    )
}

/// The measured lift's own answer (`dynlift analyze`, and `/api/analyze` of `dynlift serve`)
/// for an imported trial: each repetition in `reps` (1-based; `None`: every lift found)
/// analysed with `model` and `db` under a box of `box_weight_n` N held from each lift's start
/// to its end, and compared with the force plates in `plates` (each file's plates with its
/// warnings, in the order given; low-pass filtered at `cutoff_hz` when given), put into the
/// trial's frame. The report's `figures` is empty: a caller that draws them fills it in.
#[allow(clippy::too_many_arguments)]
pub fn analyze_trial(
    trial: &crate::capture::ImportedTrial,
    model: &crate::model::Model,
    stature_source: &str,
    db: &crate::strength::StrengthDb,
    plates: Vec<(Vec<crate::capture::plates::ForcePlateSeries>, Vec<String>)>,
    cutoff_hz: Option<f64>,
    box_weight_n: f64,
    reps: Option<&[usize]>,
) -> Result<AnalyzeReport> {
    use crate::capture::analysis::{analyse_lift, LoadSchedule, MeasuredMotion};
    let mut warnings = trial.warnings.clone();
    let planar = if plates.is_empty() {
        None
    } else {
        let mut all = Vec::new();
        for (p, w) in plates {
            all.extend(p);
            warnings.extend(w);
        }
        let planar =
            crate::capture::plates::plates_in_frame(&all, &trial.frame, &trial.times_s, cutoff_hz)?;
        warnings.extend(planar.warnings.clone());
        Some(planar)
    };
    let q: Vec<[f64; 10]> = trial.postures.iter().map(|p| p.q).collect();
    let motion = MeasuredMotion::from_coordinates(&trial.times_s, &q);
    let box_mass_kg = box_weight_n / crate::GRAVITY_M_S2;
    let all: Vec<usize> = (1..=trial.lifts.len()).collect();
    let mut repetitions = Vec::new();
    for &rep in reps.unwrap_or(&all) {
        let Some(l) = rep.checked_sub(1).and_then(|i| trial.lifts.get(i)) else {
            return Err(crate::Error::input(
                &trial.source,
                "rep",
                format!(
                    "repetition {rep} does not exist: {} lift(s) found",
                    trial.lifts.len()
                ),
            ));
        };
        let load = LoadSchedule {
            box_mass_kg,
            on_s: l.start_s,
            off_s: l.end_s,
        };
        repetitions.push(AnalyzedRepetition {
            rep,
            analysis: analyse_lift(model, db, &motion, (l.start, l.end), load, planar.as_ref()),
        });
    }
    Ok(AnalyzeReport {
        format: ANALYZE_FORMAT,
        version: 1,
        source: trial.source.clone(),
        rate_hz: trial.rate_hz,
        frames: trial.times_s.len(),
        stature_m: model.subject.stature_m,
        stature_source: stature_source.to_string(),
        static_trial: trial.standing.clone(),
        mass_kg: model.subject.mass_kg,
        box_weight_n,
        strength_database: db.name.clone(),
        lift_signal: trial.lift_signal,
        lifts_found: trial.lifts.iter().map(|l| [l.start_s, l.end_s]).collect(),
        repetitions,
        warnings,
        figures: Vec::new(),
    })
}
