//! The revised NIOSH lifting equation's inputs for a dynlift task, so that the equation's answer
//! can be shown beside dynlift's strength-based one.
//!
//! Mapping (one symmetric two-handed lift from the task's start to its end hand position):
//! - H (horizontal location) = the hand's forward distance `z_m` in cm. NIOSH measures H from the
//!   midpoint between the ankles to the hands' midpoint; dynlift's hands are given forward of
//!   the ankle joint, and both feet are the one sagittal ankle point, so the two agree.
//! - V (vertical location) = the hand height `y_m` above the floor, in cm.
//! - D (vertical travel) = |V_end − V_start|, the same at origin and destination.
//! - Origin = `hand_start`, destination = `hand_end`; the load is the box mass, kg.
//! - Frequency, work duration, coupling and asymmetry come from the task's `[niosh]` table.

use crate::lifting::Task;
use crate::niosh::{niosh_origin_destination, HandLocation, NioshOriginDestination, NioshTask};
use crate::Result;
use serde::Serialize;

/// The NIOSH inputs of `task` (H and V in cm from its hand positions, load in kg, work
/// organisation from its `[niosh]` table).
pub fn niosh_task(task: &Task) -> NioshTask {
    let n = &task.niosh;
    let at = |h: &crate::lifting::task::HandPosition| HandLocation {
        horizontal_cm: 100.0 * h.z_m,
        vertical_cm: 100.0 * h.y_m,
        asymmetry_deg: n.asymmetry_deg,
    };
    NioshTask {
        load_kg: task.box_mass_kg(),
        origin: at(&task.lift.hand_start),
        destination: at(&task.lift.hand_end),
        frequency_lifts_per_min: n.frequency_lifts_per_min,
        work_duration: n.work_duration,
        coupling: n.coupling,
    }
}

/// The NIOSH lifting equation at the origin and the destination of `task`'s lift.
pub fn niosh_for_task(task: &Task) -> Result<NioshOriginDestination> {
    niosh_origin_destination(&niosh_task(task))
}

/// A task's NIOSH inputs and the equation's answer at both ends: what a report shows beside
/// the strength answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TaskNiosh {
    /// The equation's inputs ([`niosh_task`]).
    pub input: NioshTask,
    /// The equation at the origin and the destination.
    pub result: NioshOriginDestination,
}

/// [`TaskNiosh`] of `task`.
pub fn task_niosh(task: &Task) -> Result<TaskNiosh> {
    let input = niosh_task(task);
    let result = niosh_origin_destination(&input)?;
    Ok(TaskNiosh { input, result })
}

/// The NIOSH work-duration category of `hours` of continuous lifting: ≤ 1 h short, ≤ 2 h
/// moderate, ≤ 8 h long (the equation covers no longer shifts). `source` and `field` name the
/// value in errors (e.g. `--duration-h`, `work_duration`).
pub fn work_duration_from_hours(
    hours: f64,
    source: &str,
    field: &str,
) -> Result<crate::niosh::WorkDuration> {
    use crate::niosh::WorkDuration;
    if !(hours.is_finite() && hours > 0.0 && hours <= 8.0) {
        return Err(crate::Error::input(
            source,
            field,
            format!("{hours} h is outside (0, 8] h, the work durations the NIOSH equation covers"),
        ));
    }
    Ok(if hours <= 1.0 {
        WorkDuration::Short
    } else if hours <= 2.0 {
        WorkDuration::Moderate
    } else {
        WorkDuration::Long
    })
}
