//! The heaviest box a worker of a given strength can lift in a task: a bisection on the box
//! weight, each weight solved for its effort-optimal motion at the worker's z.

use crate::error::Result;
use crate::lifting::formulation::Z_BOUNDS;
use crate::lifting::formulation::{Family, Goal};
use crate::lifting::predict::{
    solve_problem, solve_with_starts, PredictOptions, Prediction, TaskProblems,
};
use crate::lifting::Task;
use serde::Serialize;
use std::time::Instant;

/// Settings of a max-weight search ([`max_weight`]).
#[derive(Clone, Debug)]
pub struct MaxWeightSettings {
    /// The worker's z-score (within [`Z_BOUNDS`]).
    pub z: f64,
    /// Upper end of the bisection on the box weight, N (1 to
    /// [`crate::lifting::task::MAX_BOX_WEIGHT_N`]; default the latter).
    pub max_weight_n: f64,
    /// Bisection tolerance on the weight, N (0.01 to 100; default 0.5).
    pub tolerance_n: f64,
    /// Options of each solve.
    pub predict: PredictOptions,
}

impl MaxWeightSettings {
    /// Defaults for a task at z-score `z` (its solver settings), checked.
    pub fn for_task(task: &Task, z: f64) -> Result<Self> {
        MaxWeightSettings {
            z,
            max_weight_n: crate::lifting::task::MAX_BOX_WEIGHT_N,
            tolerance_n: 0.5,
            predict: PredictOptions::from_task(task)?,
        }
        .validated()
    }

    /// These settings with the weight range's upper end and the tolerance, checked.
    pub fn with_weights(mut self, max_weight_n: f64, tolerance_n: f64) -> Result<Self> {
        self.max_weight_n = max_weight_n;
        self.tolerance_n = tolerance_n;
        self.validated()
    }

    /// The settings if they are valid; otherwise an error naming the field and its range.
    pub fn validated(self) -> Result<Self> {
        use crate::error::check_range;
        let source = "max-weight search";
        check_range(source, "z", self.z, Z_BOUNDS.0, Z_BOUNDS.1, "")?;
        let top = crate::lifting::task::MAX_BOX_WEIGHT_N;
        check_range(source, "max_weight_n", self.max_weight_n, 1.0, top, "N")?;
        check_range(source, "tolerance_n", self.tolerance_n, 0.01, 100.0, "N")?;
        Ok(self)
    }
}

/// The heaviest box (N) a worker of z-score `settings.z` can lift in the task, by bisection on
/// the box weight between 0 and `settings.max_weight_n` to `settings.tolerance_n`, with the
/// motion at that weight. Each weight is warm-started from the heaviest feasible motion so far;
/// the model and strength database are built once.
pub fn max_weight(task: &Task, settings: &MaxWeightSettings) -> Result<MaxWeightResult> {
    let settings = settings.clone().validated()?;
    let (z, options) = (settings.z, &settings.predict);
    let start = Instant::now();
    let problems = TaskProblems::new(task)?;
    let mut solves = 0;
    let mut at = |w: f64, warm: Option<&[f64]>| -> Result<Prediction> {
        let mut t = task.clone();
        t.box_.weight_n = w;
        let mut problem = problems.problem_with(&t, Goal::Effort { z })?;
        let p = solve_with_starts(&mut problem, None, z, options);
        solves += p.starts_tried;
        if p.is_feasible() {
            return Ok(p);
        }
        if let Some(w) = warm {
            solves += 1;
            let q = solve_problem(&mut problem, w, options);
            if q.is_feasible() {
                return Ok(q);
            }
        }
        Ok(p)
    };
    let zero = at(0.0, None)?;
    if !zero.is_feasible() {
        let (blocking, violation) = zero.worst_violation();
        return Ok(MaxWeightResult {
            z,
            max_weight_n: None,
            blocking_without_box: Some((blocking, violation)),
            solves,
            time_s: start.elapsed().as_secs_f64(),
            prediction: Some(zero),
        });
    }
    let (mut lo, mut hi) = (0.0, settings.max_weight_n);
    let mut best = zero;
    let top = at(hi, Some(&best.x))?;
    if top.is_feasible() {
        return Ok(MaxWeightResult {
            z,
            max_weight_n: Some(hi),
            blocking_without_box: None,
            solves,
            time_s: start.elapsed().as_secs_f64(),
            prediction: Some(top),
        });
    }
    while hi - lo > settings.tolerance_n {
        let mid = 0.5 * (lo + hi);
        let p = at(mid, Some(&best.x))?;
        if p.is_feasible() {
            lo = mid;
            best = p;
        } else {
            hi = mid;
        }
    }
    Ok(MaxWeightResult {
        z,
        max_weight_n: Some(lo),
        blocking_without_box: None,
        solves,
        time_s: start.elapsed().as_secs_f64(),
        prediction: Some(best),
    })
}

/// Result of [`max_weight`].
#[derive(Clone, Debug, Serialize)]
pub struct MaxWeightResult {
    /// The z-score asked about.
    pub z: f64,
    /// Heaviest feasible box weight, N (`None`: not even an empty-handed lift is feasible).
    pub max_weight_n: Option<f64>,
    /// When even the lift without a box is infeasible: the most violated constraint family.
    pub blocking_without_box: Option<(Family, f64)>,
    /// Optimisations run.
    pub solves: usize,
    /// Wall time, s.
    pub time_s: f64,
    /// The motion at the heaviest feasible weight.
    pub prediction: Option<Prediction>,
}
