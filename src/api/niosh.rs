//! The revised NIOSH lifting equation of a task's lift.

use super::OptionNames;
use crate::error::{Error, Result};
use crate::lifting::task::check_frequency;
use crate::lifting::Task;
use crate::niosh::task::{niosh_task, work_duration_from_hours};
use crate::niosh::{Coupling, LiftEnd, NioshResult, NioshTask};
use serde::{Deserialize, Serialize};

/// A task and, optionally, work organisation replacing its `[niosh]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NioshRequest {
    /// The task.
    pub task: Task,
    /// Lifting frequency, lifts/min (0–60).
    #[serde(default)]
    pub frequency_lifts_per_min: Option<f64>,
    /// Work duration, h ((0, 8]).
    #[serde(default)]
    pub work_duration_h: Option<f64>,
    /// Hand-to-box coupling.
    #[serde(default)]
    pub coupling: Option<Coupling>,
}

/// The equation at the origin and the destination (`dynlift niosh --json`).
#[derive(Clone, Debug, Serialize)]
pub struct NioshResponse {
    /// Task name.
    pub task: String,
    /// The equation's inputs.
    pub input: NioshTask,
    /// At the origin (hand start).
    pub origin: NioshResult,
    /// At the destination (hand end).
    pub destination: NioshResult,
    /// The end with the lower RWL.
    pub governing: LiftEnd,
    /// RWL of the governing end, kg.
    pub rwl_kg: f64,
    /// Lifting index of the governing end (`None`: infinite, an RWL of 0).
    pub lifting_index: Option<f64>,
}

/// Check that a task's hands are where the NIOSH lifting equation can measure them: its
/// horizontal distance H is the hands' distance in front of the ankles, so both hand
/// positions need `z_m` ≥ 0. A task may hold its hands behind the ankle (`z_m` down to −1 m,
/// docs/TASK_FORMAT.md); the equation is then not defined and the error names `source` (the
/// task file), the field and why.
pub fn check_niosh_hands(task: &Task, source: &str) -> Result<()> {
    for (field, h) in [
        ("lift.hand_start.z_m", &task.lift.hand_start),
        ("lift.hand_end.z_m", &task.lift.hand_end),
    ] {
        if h.z_m < 0.0 {
            return Err(Error::input(
                source,
                field,
                format!(
                    "{} m is behind the ankle; the NIOSH lifting equation measures its \
                     horizontal distance H in front of the ankles and needs z_m ≥ 0 m (the \
                     task itself is valid: `dynlift percentile` takes it)",
                    crate::error::number(h.z_m)
                ),
            ));
        }
    }
    Ok(())
}

impl NioshRequest {
    /// Check the request's own options (`frequency_lifts_per_min`, `work_duration_h`), errors
    /// named by `names`.
    pub fn check_options(&self, names: OptionNames) -> Result<()> {
        self.task_with_options(names).map(|_| ())
    }

    /// The task with the request's work organisation in its `[niosh]` table; errors named by
    /// `names`.
    fn task_with_options(&self, names: OptionNames) -> Result<Task> {
        let mut task = self.task.clone();
        if let Some(f) = self.frequency_lifts_per_min {
            let (source, field) = names.of("--frequency", "frequency", "frequency_lifts_per_min");
            task.niosh.frequency_lifts_per_min = check_frequency(source, field, f)?;
        }
        if let Some(h) = self.work_duration_h {
            let (source, field) = names.of("--duration-h", "work_duration", "work_duration_h");
            task.niosh.work_duration = work_duration_from_hours(h, source, field)?;
        }
        if let Some(c) = self.coupling {
            task.niosh.coupling = c;
        }
        Ok(task)
    }
}

/// The revised NIOSH lifting equation of a task (work organisation from the request, else the
/// task's `[niosh]` table).
pub fn niosh(request: &NioshRequest) -> Result<NioshResponse> {
    check_niosh_hands(&request.task, &format!("task {}", request.task.name))?;
    let task = request.task_with_options(OptionNames::Flags)?;
    let input = niosh_task(&task);
    let r = crate::niosh::niosh_origin_destination(&input)?;
    let g = r.governing_result();
    Ok(NioshResponse {
        task: task.name.clone(),
        input,
        origin: r.origin,
        destination: r.destination,
        governing: r.governing,
        rwl_kg: g.rwl_kg,
        lifting_index: g.lifting_index.is_finite().then_some(g.lifting_index),
    })
}
