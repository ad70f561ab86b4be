//! `/api/motion`: the sampled motion of a prediction (body points, torques against their
//! limits, GRF, ZMP, foot support) for the page's animation and plots. The same sampling as
//! the CLI's result files (`dynlift predict --out`): four samples per grid interval.

use crate::dynamics::kinematics::body_points;
use crate::error::{Error, Result};
use crate::lifting::formulation::{problem_for_task, STRENGTH_JOINTS};
use crate::lifting::predict::time_series;
use crate::lifting::task::check_z;
use crate::lifting::{Goal, Task};
use crate::solver::Nlp;
use crate::strength::StrengthDb;
use crate::GRAVITY_M_S2;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// A prediction to sample: its task, z and decision variables (`prediction.z`, `prediction.x`
/// of a `/api/percentile` or `/api/predict` answer).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionRequest {
    /// The task (checked).
    pub task: Task,
    /// The strength z-score the motion was predicted at (−3 to 5).
    pub z: f64,
    /// The prediction's decision variables (as many as the task's formulation has).
    pub x: Vec<f64>,
}

/// `[z, y]` pairs, m.
fn pair(p: [f64; 2]) -> Value {
    json!([p[0], p[1]])
}

/// The sampled motion as JSON: `t` (s); `body` (per sample: hip, shoulder, elbow, hand, knee,
/// ankle, mtp, toe, heel as `[z, y]`, m); `grf_n` (`[horizontal, vertical]`, N); `zmp_m`;
/// `foot_support_m` (`[heel, toe]`, m); `joints` (per strength-limited joint: its torque and
/// the dynamic and static limits at z, N·m); the box and the body weight, N.
pub fn motion(request: &MotionRequest) -> Result<Value> {
    let z = check_z("request", "z", request.z)?;
    let task = &request.task;
    let problem = problem_for_task(task, Goal::Effort { z })?;
    let n_vars = problem.n_vars();
    if request.x.len() != n_vars {
        return Err(Error::input(
            "request",
            "x",
            format!(
                "{} values; this task's motion has {n_vars} (the `x` of its prediction)",
                request.x.len()
            ),
        ));
    }
    if let Some(i) = request.x.iter().position(|v| !v.is_finite()) {
        return Err(Error::input(
            "request",
            format!("x[{i}]"),
            "not a finite number",
        ));
    }
    // A prediction's variables lie within the problem's bounds (the solver keeps them there);
    // values beyond them (e.g. 1e308) would be sampled into a motion of NaN, answered as
    // nulls.
    let (mut lower, mut upper) = (vec![0.0; n_vars], vec![0.0; n_vars]);
    problem.var_bounds(&mut lower, &mut upper);
    let outside = |v: f64, lo: f64, hi: f64| {
        let slack = |b: f64| 1e-6 * (1.0 + if b.is_finite() { b.abs() } else { 0.0 });
        v < lo - slack(lo) || v > hi + slack(hi)
    };
    for (i, &v) in request.x.iter().enumerate() {
        if outside(v, lower[i], upper[i]) {
            return Err(Error::input(
                "request",
                format!("x[{i}]"),
                format!(
                    "{} is outside the allowed range {}–{} (the bounds of this task's motion \
                     variables: the `x` of its prediction)",
                    crate::error::number(v),
                    crate::error::number(lower[i]),
                    crate::error::number(upper[i])
                ),
            ));
        }
    }
    let n = (problem.n_points() - 1) * 4 + 1;
    let static_db = StrengthDb::builtin("static-male").ok();
    let s = time_series(&problem, &request.x, n, static_db.as_ref())?;
    let model = &problem.model;
    let body: Vec<Value> =
        s.q.iter()
            .map(|q| {
                let b = body_points(model, q);
                json!({
                    "hip": pair(b.hip), "shoulder": pair(b.shoulder), "elbow": pair(b.elbow),
                    "hand": pair(b.hand), "knee": pair(b.knee), "ankle": pair(b.ankle),
                    "mtp": pair(b.mtp), "toe": pair(b.toe), "heel": pair(b.heel),
                })
            })
            .collect();
    let joints: Vec<Value> = STRENGTH_JOINTS
        .iter()
        .enumerate()
        .map(|(k, (dof, _))| {
            let positive = model
                .joint_anatomy(*dof)
                .map(|a| a.positive.to_string())
                .unwrap_or_default();
            json!({
                "joint": dof.name(),
                "positive": positive,
                "torque_n_m": s.tau.iter().map(|t| t[dof.index()]).collect::<Vec<_>>(),
                "lower_n_m": s.dynamic_limits.iter().map(|l| l[k].0).collect::<Vec<_>>(),
                "upper_n_m": s.dynamic_limits.iter().map(|l| l[k].1).collect::<Vec<_>>(),
                "static_lower_n_m": s.static_limits.as_ref().map(|v| v.iter().map(|l| l[k].0).collect::<Vec<_>>()),
                "static_upper_n_m": s.static_limits.as_ref().map(|v| v.iter().map(|l| l[k].1).collect::<Vec<_>>()),
            })
        })
        .collect();
    Ok(json!({
        "task": task.name,
        "z": z,
        "t": s.t,
        "body": body,
        "hand": s.hand.iter().copied().map(pair).collect::<Vec<_>>(),
        "grf_n": s.grf.iter().copied().map(pair).collect::<Vec<_>>(),
        "zmp_m": s.zmp,
        "foot_support_m": [s.fsr.0, s.fsr.1],
        "joints": joints,
        "box": {
            "depth_m": task.box_.depth_m,
            "height_m": task.box_.height_m,
            "grip_height_m": task.box_.grip_height_m,
            "weight_n": task.box_.weight_n,
        },
        "body_weight_n": model.total_mass_kg() * GRAVITY_M_S2,
    }))
}
