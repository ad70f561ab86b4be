//! Writing an imported trial out: the motion CSV that `dynlift inverse-dynamics` reads, and a
//! task-file skeleton (postures, duration and hand positions at the lift's events) that
//! `dynlift::lifting::Task::from_file` reads.

pub use super::fit::{fit_task_postures, FittedPostures, FIT_MARGIN_RAD};
use super::{ImportedTrial, LiftEvents};
use crate::lifting::task::POSTURE_JOINTS;
use crate::lifting::Task;
use crate::model::{Model, SubjectSpec};
use crate::Result;
use std::fmt::Write as _;

/// The `#` lines at the top of the trial's motion CSV (where it came from; without their
/// `# `): written by `crate::api::capture::trial_motion_csv`.
pub fn motion_csv_comments(trial: &ImportedTrial) -> Vec<String> {
    vec![
        format!(
            "dynlift motion from markers: {} ({:?}, {} Hz, {} frames; file units {})",
            trial.source,
            trial.format,
            trial.rate_hz,
            trial.times_s.len(),
            trial.file_units.symbol()
        ),
        "pelvis rotation beta is assumed (not observable from one hip marker); see docs/POSTURE.md"
            .to_string(),
    ]
}

/// What a task skeleton needs besides the trial.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskSkeletonInputs {
    /// Task name.
    pub name: String,
    /// The subject (stature and mass from the user).
    pub subject: SubjectSpec,
    /// Box weight, N.
    pub box_weight_n: f64,
    /// Box depth, m.
    pub box_depth_m: f64,
}

/// Hand position `[z, y]` of a frame for a task file: z forward of that frame's ankle marker,
/// y above the lab floor, m.
pub fn hand_for_task(trial: &ImportedTrial, frame: usize) -> [f64; 2] {
    let grip = trial.postures[frame].grip;
    let ankle = trial.landmarks[frame].ankle;
    [grip[0] - ankle[0], grip[1]]
}

/// The subject of a task from the markers: stature and mass as given, and the segment
/// lengths the markers measure (spine hip → shoulder, upper arm, forearm to the grip, thigh,
/// shank, ankle height) where they lie in the allowed ranges; returns the spec and the lengths
/// left out (name, value, why).
pub fn subject_from_markers(
    trial: &ImportedTrial,
    subject: &SubjectSpec,
) -> (SubjectSpec, Vec<String>) {
    super::standing::subject_with_lengths(&trial.segment_lengths, subject)
}

/// A task written from a trial, with what was done to make it solvable.
#[derive(Clone, Debug)]
pub struct WrittenTask {
    /// The task file's text (TOML).
    pub text: String,
    /// The task as dynlift reads it back.
    pub task: Task,
    /// The postures and hands as fitted.
    pub fitted: FittedPostures,
    /// Marker lengths left out of `[subject.segments]`, with why.
    pub lengths_left_out: Vec<String>,
}

/// A task file (TOML text) from a trial and its events (see [`task_from_trial`]).
pub fn task_skeleton_toml(
    trial: &ImportedTrial,
    events: &LiftEvents,
    inputs: &TaskSkeletonInputs,
) -> Result<String> {
    Ok(task_from_trial(trial, events, inputs)?.text)
}

/// A task from a trial and one lift's events: the subject's segment lengths from the markers
/// as active `[subject.segments]` entries ([`subject_from_markers`]), postures at start, mid
/// and end fitted by [`fit_task_postures`] to the measured angles and hands, hand targets by
/// forward kinematics of the fitted postures (z from the ankle), the duration end − start,
/// box as given; read back with [`Task::from_toml_str`] before it is returned (a value out of
/// range is an input error naming the field).
pub fn task_from_trial(
    trial: &ImportedTrial,
    events: &LiftEvents,
    inputs: &TaskSkeletonInputs,
) -> Result<WrittenTask> {
    let (spec, lengths_left_out) = subject_from_markers(trial, &inputs.subject);
    let q6 = |f: usize| -> [f64; 6] { std::array::from_fn(|j| trial.postures[f].q[3 + j]) };
    let measured = [q6(events.start), q6(events.mid), q6(events.end)];
    let measured_hands = [
        hand_for_task(trial, events.start),
        hand_for_task(trial, events.end),
    ];
    let tolerance = 0.1;
    // The measured task first: its formulation (model, box, strength) is what the fit checks
    // the postures against.
    // The draft tracks the measured angles moved inside the joint ranges (the task reader
    // refuses angles outside them).
    let model = Model::new(&spec)?;
    let inside = measured.map(|q| {
        std::array::from_fn(|j| {
            let (lo, hi) = model.joint_limits[3 + j];
            q[j].clamp(lo, hi)
        })
    });
    let draft_fit = FittedPostures {
        q: inside,
        hands: measured_hands,
        max_change_rad: 0.0,
        pelvis_gauge_rad: [0.0; 3],
        hand_shift_m: [0.0; 2],
        blocking: Vec::new(),
        range_moves: Vec::new(),
    };
    let draft = render_task(
        trial,
        events,
        inputs,
        &spec,
        &lengths_left_out,
        &draft_fit,
        tolerance,
    );
    let draft_task = Task::from_toml_str(&draft, &format!("task from {}", trial.source))?;
    let problem = crate::lifting::formulation::problem_for_task(
        &draft_task,
        crate::lifting::formulation::Goal::Effort { z: 0.0 },
    )?;
    let fitted = fit_task_postures(&problem, measured, measured_hands, tolerance);
    let o = render_task(
        trial,
        events,
        inputs,
        &spec,
        &lengths_left_out,
        &fitted,
        tolerance,
    );
    let task = Task::from_toml_str(&o, &format!("task from {}", trial.source))?;
    Ok(WrittenTask {
        text: o,
        task,
        fitted,
        lengths_left_out,
    })
}

/// The task file's text for fitted postures and hands.
fn render_task(
    trial: &ImportedTrial,
    events: &LiftEvents,
    inputs: &TaskSkeletonInputs,
    spec: &SubjectSpec,
    lengths_left_out: &[String],
    fitted: &FittedPostures,
    tolerance: f64,
) -> String {
    let mut o = String::new();
    let w = &mut o;
    writeln!(
        w,
        "# Task from a marker trial by `dynlift posture from-markers --task-out`."
    )
    .unwrap();
    writeln!(
        w,
        "# Postures fitted to the measured angles and hands by inverse kinematics (largest \
         change {:.3} rad) so that at rest they clear the body, the floor and the feet; hand \
         targets are the fitted postures' own hands ({:.3} m and {:.3} m from the measured \
         hands). Check every value before use (docs/TASK_FORMAT.md).",
        fitted.max_change_rad, fitted.hand_shift_m[0], fitted.hand_shift_m[1]
    )
    .unwrap();
    if fitted.pelvis_gauge_rad.iter().any(|g| *g != 0.0) {
        writeln!(
            w,
            "# Spine and hip moved together by {:.3}, {:.3}, {:.3} rad (start, mid, end) into \
             their ranges: the markers fix the trunk and thigh angles, not the pelvis between \
             them (pelvis markers would; docs/MOTION_CAPTURE.md).",
            fitted.pelvis_gauge_rad[0], fitted.pelvis_gauge_rad[1], fitted.pelvis_gauge_rad[2]
        )
        .unwrap();
    }
    for m in &fitted.range_moves {
        writeln!(w, "# Moved: {}.", m.statement()).unwrap();
    }
    writeln!(w, "name = {:?}", inputs.name).unwrap();
    writeln!(
        w,
        "description = {:?}",
        format!(
            "Lift recorded in {} ({:?}, {} Hz): frames {}–{} (t = {:.3}–{:.3} s).",
            trial.source,
            trial.format,
            trial.rate_hz,
            trial.first_frame + events.start as i64,
            trial.first_frame + events.end as i64,
            events.start_s,
            events.end_s
        )
    )
    .unwrap();
    writeln!(w, "\n[subject]").unwrap();
    writeln!(
        w,
        "stature_m = {}\nmass_kg = {}",
        spec.stature_m, spec.mass_kg
    )
    .unwrap();
    let sex = match spec.sex {
        crate::model::Sex::Male => "male",
        crate::model::Sex::Female => "female",
    };
    writeln!(w, "sex = \"{sex}\"").unwrap();
    let g = &spec.segments;
    let lengths = [
        ("spine_length_m", g.spine_length_m),
        ("upper_arm_length_m", g.upper_arm_length_m),
        ("forearm_length_m", g.forearm_length_m),
        ("thigh_length_m", g.thigh_length_m),
        ("shank_length_m", g.shank_length_m),
        ("ankle_height_m", g.ankle_height_m),
    ];
    match &trial.standing {
        Some(s) => writeln!(
            w,
            "\n# Segment lengths from the markers of the static trial {s} (medians over its \
             still frames of marker distances; its standing offsets were subtracted from the \
             measured angles).\n[subject.segments]"
        ),
        None => writeln!(
            w,
            "\n# Segment lengths from the markers (medians over the trial of marker distances; \
             a static trial, --static, measures them standing still).\n[subject.segments]"
        ),
    }
    .unwrap();
    for (name, v) in lengths {
        if let Some(v) = v {
            writeln!(w, "{name} = {v:.5}").unwrap();
        }
    }
    for l in lengths_left_out {
        writeln!(w, "# left out: {l}").unwrap();
    }
    writeln!(w, "\n[box]").unwrap();
    writeln!(
        w,
        "weight_n = {}\ndepth_m = {}",
        inputs.box_weight_n, inputs.box_depth_m
    )
    .unwrap();
    let [h0, h1] = fitted.hands;
    writeln!(w, "\n[lift]").unwrap();
    writeln!(w, "duration_s = {:.4}", events.end_s - events.start_s).unwrap();
    writeln!(
        w,
        "hand_start = {{ z_m = {:.6}, y_m = {:.6} }}",
        h0[0], h0[1]
    )
    .unwrap();
    writeln!(w, "hand_end = {{ z_m = {:.6}, y_m = {:.6} }}", h1[0], h1[1]).unwrap();
    writeln!(w, "\n[postures]\ntolerance_rad = {tolerance}").unwrap();
    writeln!(
        w,
        "source = {:?}",
        format!(
            "Measured: joint angles from the markers of {} at frames {} (start), {} (mid), {} \
             (end), fitted to the measured hands within the tracking band; model sign, pelvis \
             rotation assumed 0 (dynlift posture from-markers).",
            trial.source,
            trial.first_frame + events.start as i64,
            trial.first_frame + events.mid as i64,
            trial.first_frame + events.end as i64
        )
    )
    .unwrap();
    for (k, table) in ["start", "mid", "end"].into_iter().enumerate() {
        writeln!(w, "\n[postures.{table}]").unwrap();
        for (j, d) in POSTURE_JOINTS.iter().enumerate() {
            writeln!(w, "{}_deg = {:.5}", d.name(), fitted.q[k][j].to_degrees()).unwrap();
        }
    }
    writeln!(w, "\n[strength]\ndatabase = \"default-male\"").unwrap();
    o
}
