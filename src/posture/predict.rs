//! Posture prediction without motion capture: a statically balanced posture that puts the hands
//! (grip centre, where the box is held) on a target, chosen by a small optimisation, as
//! 3DSSPP's posture prediction does from hand positions.
//!
//! Variables: the six free joints q1…q6 (spine, shoulder, elbow, hip, knee, ankle; rad, model
//! sign) with the feet flat and the ankle at z = 0 ([`full_state`], zero velocities).
//!
//! ```text
//! minimise   Σ_j w_j (q_j − r_j)²  +  w_τ Σ_j (τ_j / τ_ref)²        (τ_ref = 0.1·M·g·H)
//! subject to hand(q) = target                                      (2 rows)
//!            heel_z + m ≤ ZMP(q) ≤ toe_z − m                        (1 row, static, with the box)
//!            |hand − c_k|² ≥ (r_box + r_k)²  for the 7 body circles (7 rows, r_box = depth/2)
//!            q_L ≤ q ≤ q_U                                          (joint limits)
//! ```
//!
//! r is the strategy's reference posture ([`Strategy::reference_flexion_deg`]), τ the static
//! joint torques with the box at the hands. Default weights ([`PostureOptions::default`]):
//! w = 1 rad⁻² for spine, hip, knee and ankle, 0.1 rad⁻² for shoulder and elbow (the arms are
//! mostly fixed by the hand target), w_τ = 0.02 (a tie-breaker: larger values let the effort term fold the
//! trunk down to unload the hip when the box is heavy), margin m = 0.01 m. The problem is solved with
//! our SQP ([`crate::solver::solve`]) from a few deterministic starts whose arms are solved in
//! closed form ([`reach_hand`]) so that the hands start in front of the knees (the collision
//! circles make the side of the legs a topological choice the optimiser cannot undo); the
//! feasible result of least objective is returned. Derivatives are exact (dual numbers).

use super::reach::reach_hand;
use crate::dynamics::feet_fixed::{full_state, NFREE};
use crate::dynamics::kinematics::body_motion;
use crate::dynamics::{body_points, inverse_dynamics};
use crate::error::check_range;
use crate::model::{Dof, Model, SegmentId, NDOF};
use crate::solver::{solve, Nlp, SolveStatus, SolverSettings};
use crate::{Error, Real, Result, GRAVITY_M_S2};
use num_dual::DualSVec64;
use serde::Serialize;

/// Number of constraint rows: hand (2), ZMP (1), collision (7).
const NCONS: usize = 10;

/// How the person reaches the hand target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// Squat: large ankle dorsiflexion and knee flexion, small spine flexion.
    Squat,
    /// Stoop: large spine and hip flexion, knees nearly straight.
    Stoop,
    /// Between squat and stoop (large spine and knee flexion).
    Mixed,
    /// Standing upright, e.g. the end of a lift with the box at a table.
    Upright,
}

impl Strategy {
    /// All strategies.
    pub const ALL: [Strategy; 4] = [
        Strategy::Squat,
        Strategy::Stoop,
        Strategy::Mixed,
        Strategy::Upright,
    ];

    /// Lowercase name ("squat", "stoop", "mixed", "upright").
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Squat => "squat",
            Strategy::Stoop => "stoop",
            Strategy::Mixed => "mixed",
            Strategy::Upright => "upright",
        }
    }

    /// The strategy with this [`Strategy::name`].
    pub fn parse(text: &str) -> Option<Strategy> {
        Strategy::ALL
            .into_iter()
            .find(|s| s.name() == text.to_ascii_lowercase())
    }

    /// Reference posture as anatomical flexion angles, deg, in the order spine flexion,
    /// shoulder flexion, elbow flexion, hip flexion, knee flexion, ankle dorsiflexion.
    /// Squat and stoop are typical floor-lift postures (trunk inclination from vertical is
    /// dorsiflexion − knee flexion plus hip and spine flexion: 45° squat, 125° stoop); mixed is
    /// their mean; upright is quiet standing. The arms' reference (hanging, elbows straight) has a small weight: the hand
    /// target fixes them.
    pub fn reference_flexion_deg(self) -> [f64; 6] {
        match self {
            Strategy::Squat => [35.0, 0.0, 0.0, 100.0, 110.0, 20.0],
            Strategy::Stoop => [75.0, 0.0, 0.0, 60.0, 15.0, 5.0],
            Strategy::Mixed => [55.0, 0.0, 0.0, 80.0, 62.5, 12.5],
            Strategy::Upright => [0.0; 6],
        }
    }

    /// The reference posture in model coordinates (rad, model sign) for this subject.
    pub fn reference(self, model: &Model) -> [f64; NFREE] {
        let flex = self.reference_flexion_deg();
        std::array::from_fn(|j| {
            let a = model
                .joint_anatomy(Dof::DRIVEN[j])
                .expect("posture joints are body joints");
            // flexion = sign·(q − neutral)  ⇒  q = neutral + flexion / sign (sign = ±1).
            a.neutral_rad + flex[j].to_radians() * a.flexion_sign
        })
    }
}

/// Settings of the posture optimisation (see the module doc for the problem).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PostureOptions {
    /// Front-to-back box size, m; the collision radius is half of it (default 0.30).
    pub box_depth_m: f64,
    /// The ZMP must stay this far inside heel and toe, m (default 0.01).
    pub zmp_margin_m: f64,
    /// Weights w_j of the squared deviation from the reference, rad⁻², order spine, shoulder,
    /// elbow, hip, knee, ankle (default 1, 0.1, 0.1, 1, 1, 1).
    pub deviation_weights: [f64; NFREE],
    /// Weight w_τ of the static effort Σ (τ_j / τ_ref)², τ_ref = 0.1·M·g·H (default 0.02).
    pub effort_weight: f64,
    /// Iteration cap of each SQP solve (default 200).
    pub max_iterations: usize,
}

impl Default for PostureOptions {
    fn default() -> Self {
        PostureOptions {
            box_depth_m: 0.30,
            zmp_margin_m: 0.01,
            deviation_weights: [1.0, 0.1, 0.1, 1.0, 1.0, 1.0],
            effort_weight: 0.02,
            max_iterations: 200,
        }
    }
}

/// Constraints of a posture re-evaluated from scratch at the returned angles (forward
/// kinematics and static inverse dynamics, not solver data).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PostureChecks {
    /// Distance of the hand from the target, m.
    pub hand_error_m: f64,
    /// Smallest distance of the ZMP from heel or toe, m (negative: outside the FSR).
    pub zmp_inside_m: f64,
    /// Smallest hand distance to a collision circle minus the clearance r_box + r_circle, m
    /// (negative: the box overlaps the body).
    pub collision_clearance_m: f64,
    /// Name of the collision circle nearest the box.
    pub nearest_circle: &'static str,
    /// Largest excursion of a joint beyond its limit, rad (0 = within limits).
    pub joint_limit_excess_rad: f64,
    /// All constraints met (hand within 1 mm, ZMP inside by the margin − 1 mm, clearance ≥
    /// −1 mm, limits within 1e-6 rad).
    pub satisfied: bool,
}

/// A predicted posture.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PosturePrediction {
    /// The strategy asked for.
    pub strategy: Strategy,
    /// Spine, shoulder, elbow, hip, knee, ankle, rad, model sign.
    pub q: [f64; NFREE],
    /// All ten coordinates (z, y, β, q1…q7; m, rad) with the feet flat, ankle at z = 0.
    pub coordinates: [f64; NDOF],
    /// Anatomical flexion angles of the six joints, deg (ankle: dorsiflexion).
    pub flexion_deg: [f64; NFREE],
    /// Trunk inclination from vertical (β + q1), deg, forward positive.
    pub trunk_inclination_deg: f64,
    /// Hand (grip centre) `[z, y]`, m.
    pub hand: [f64; 2],
    /// The hand target `[z, y]`, m.
    pub target: [f64; 2],
    /// Static ZMP (with the box), forward of the ankle, m.
    pub zmp_z_m: f64,
    /// Foot support region (heel z, toe z), m.
    pub fsr: (f64, f64),
    /// Static joint torques of the six joints, N·m, model sign (both sides).
    pub joint_torques_n_m: [f64; NFREE],
    /// Objective value (deviation + effort).
    pub objective: f64,
    /// Its deviation part Σ w_j (q_j − r_j)².
    pub deviation: f64,
    /// Its effort part w_τ Σ (τ_j/τ_ref)².
    pub effort: f64,
    /// The solver's status word for the chosen start.
    pub status: String,
    /// Which start gave the result (0-based), how many were tried and how many were feasible.
    pub start_index: usize,
    /// Number of starts tried.
    pub starts_tried: usize,
    /// Number of starts that ended feasible.
    pub starts_feasible: usize,
    /// Independent re-check of every constraint.
    pub checks: PostureChecks,
}

/// Predict a posture with the default [`PostureOptions`]. `hand_target` is `[z, y]`: z
/// forward of the ankle, y up from the ground, m; `box_weight_n` the box held at the hands, N.
pub fn predict_posture(
    model: &Model,
    hand_target: [f64; 2],
    strategy: Strategy,
    box_weight_n: f64,
) -> Result<PosturePrediction> {
    predict_posture_with(
        model,
        hand_target,
        strategy,
        box_weight_n,
        &PostureOptions::default(),
    )
}

/// [`predict_posture`] with explicit options. Errors: a target out of range or beyond reach,
/// or no start reaching a feasible posture (the error names the constraint that failed).
pub fn predict_posture_with(
    model: &Model,
    hand_target: [f64; 2],
    strategy: Strategy,
    box_weight_n: f64,
    options: &PostureOptions,
) -> Result<PosturePrediction> {
    let source = "posture prediction";
    check_range(source, "hand z", hand_target[0], -1.0, 1.5, "m")?;
    check_range(source, "hand y", hand_target[1], 0.0, 2.5, "m")?;
    check_range(source, "box weight", box_weight_n, 0.0, 1000.0, "N")?;
    check_range(source, "box depth", options.box_depth_m, 0.0, 1.0, "m")?;
    check_range(source, "ZMP margin", options.zmp_margin_m, 0.0, 0.1, "m")?;
    let seg = |id| model.segment(id).length_m;
    let reach = seg(SegmentId::Shank)
        + seg(SegmentId::Thigh)
        + seg(SegmentId::Spine)
        + seg(SegmentId::UpperArm)
        + seg(SegmentId::Forearm);
    let d = hand_target[0].hypot(hand_target[1] - model.foot.ankle_height_m);
    if d > reach {
        return Err(Error::input(
            source,
            "hand target",
            format!(
                "the target is {d:.3} m from the ankle, beyond this subject's reach of {reach:.3} m"
            ),
        ));
    }

    let mut problem = PostureProblem::new(model, hand_target, strategy, box_weight_n, options);
    let settings = SolverSettings {
        max_iterations: options.max_iterations,
        ..SolverSettings::default()
    };
    let starts = problem.starts();
    let mut best: Option<(usize, crate::solver::Solution, PostureChecks)> = None;
    let mut least_violating: Option<(f64, PostureChecks, [f64; NFREE])> = None;
    let mut feasible = 0;
    for (k, x0) in starts.iter().enumerate() {
        let sol = solve(&mut problem, x0, &settings);
        let q: [f64; NFREE] = std::array::from_fn(|j| sol.x[j]);
        let checks = problem.check(&q);
        if sol.status.is_converged() && checks.satisfied {
            feasible += 1;
            if best.as_ref().is_none_or(|b| sol.objective < b.1.objective) {
                best = Some((k, sol, checks));
            }
        } else {
            let v = if sol.max_constraint_violation.is_finite() {
                sol.max_constraint_violation
            } else {
                f64::INFINITY
            };
            if least_violating.as_ref().is_none_or(|l| v < l.0) {
                least_violating = Some((v, checks, q));
            }
        }
    }
    let Some((start_index, sol, checks)) = best else {
        let (_, c, _) = least_violating.expect("at least one start");
        return Err(infeasible_error(
            &c,
            hand_target,
            strategy,
            options.zmp_margin_m,
        ));
    };
    let q: [f64; NFREE] = std::array::from_fn(|j| sol.x[j]);
    let e = problem.evaluate_f64(&q);
    let full = full_state(model, &q, &[0.0; NFREE], &[0.0; NFREE]).q;
    let flexion_deg = std::array::from_fn(|j| {
        let a = model.joint_anatomy(Dof::DRIVEN[j]).expect("body joint");
        a.flexion_angle(q[j]).to_degrees()
    });
    Ok(PosturePrediction {
        strategy,
        q,
        coordinates: full,
        flexion_deg,
        trunk_inclination_deg: (full[2] + full[3]).to_degrees(),
        hand: e.hand,
        target: hand_target,
        zmp_z_m: e.zmp,
        fsr: problem.fsr,
        joint_torques_n_m: e.tau,
        objective: e.deviation + e.effort,
        deviation: e.deviation,
        effort: e.effort,
        status: match &sol.status {
            SolveStatus::Converged => "converged".to_string(),
            other => format!("{other:?}"),
        },
        start_index,
        starts_tried: starts.len(),
        starts_feasible: feasible,
        checks,
    })
}

/// The error for a target no start could meet, naming the constraint left violated.
fn infeasible_error(c: &PostureChecks, target: [f64; 2], strategy: Strategy, margin: f64) -> Error {
    let what = format!(
        "hand target z = {:.3} m, y = {:.3} m with strategy {}",
        target[0],
        target[1],
        strategy.name()
    );
    let (field, message) = if c.hand_error_m > 1e-3 {
        (
            "hand position",
            format!(
                "{what}: out of reach; the closest balanced posture found leaves the hand {:.3} m from the target",
                c.hand_error_m
            ),
        )
    } else if c.zmp_inside_m < margin - 1e-3 {
        (
            "ZMP",
            format!(
                "{what}: cannot be held in balance; the ZMP stays {:.3} m from the edge of the foot support region (needs ≥ {margin:.3} m inside)",
                c.zmp_inside_m
            ),
        )
    } else if c.collision_clearance_m < -1e-3 {
        (
            "collision",
            format!(
                "{what}: the box would overlap the body at the {} circle by {:.3} m",
                c.nearest_circle, -c.collision_clearance_m
            ),
        )
    } else {
        (
            "solver",
            format!("{what}: no start converged to a posture meeting all constraints"),
        )
    };
    Error::input("posture prediction", field, message)
}

/// Values at one posture (any scalar).
struct Eval<T> {
    hand: [T; 2],
    zmp: T,
    tau: [T; NFREE],
    collision: [T; 7],
    deviation: T,
    effort: T,
}

/// The posture NLP.
struct PostureProblem<'a> {
    model: &'a Model,
    target: [f64; 2],
    strategy: Strategy,
    reference: [f64; NFREE],
    box_mass_kg: f64,
    box_radius_m: f64,
    options: PostureOptions,
    torque_ref_n_m: f64,
    fsr: (f64, f64),
    bounds: [(f64, f64); NFREE],
    /// Last evaluation with derivatives.
    cache: Option<Derivatives>,
}

/// Gradient and dense Jacobian at `x`.
struct Derivatives {
    x: Vec<f64>,
    gradient: [f64; NFREE],
    jacobian: [[f64; NFREE]; NCONS],
}

impl<'a> PostureProblem<'a> {
    fn new(
        model: &'a Model,
        target: [f64; 2],
        strategy: Strategy,
        box_weight_n: f64,
        options: &PostureOptions,
    ) -> Self {
        let zero = [0.0; NFREE];
        let standing = full_state(model, &strategy.reference(model), &zero, &zero);
        let p = body_points(model, &standing.q);
        PostureProblem {
            model,
            target,
            strategy,
            reference: strategy.reference(model),
            box_mass_kg: box_weight_n / GRAVITY_M_S2,
            box_radius_m: 0.5 * options.box_depth_m,
            options: *options,
            torque_ref_n_m: 0.1 * model.total_mass_kg() * GRAVITY_M_S2 * model.subject.stature_m,
            // Heel and toe do not move with the feet flat and fixed.
            fsr: (p.heel[0], p.toe[0]),
            bounds: std::array::from_fn(|j| model.joint_limits[Dof::DRIVEN[j].index()]),
            cache: None,
        }
    }

    fn evaluate<T: Real>(&self, q: &[T; NFREE]) -> Eval<T> {
        let zero = T::from(0.0);
        let state = full_state(self.model, q, &[zero; NFREE], &[zero; NFREE]);
        let motion = body_motion(self.model, &state);
        let id = inverse_dynamics(self.model, &state, T::from(self.box_mass_kg));
        let hand = motion.hand(self.model).p;
        let mut collision = [zero; 7];
        for (c, circle) in collision.iter_mut().zip(&self.model.collision_circles) {
            let p = motion.landmark(&circle.centre).p;
            let (dz, dy) = (hand[0] - p[0], hand[1] - p[1]);
            let clear = circle.radius_m + self.box_radius_m;
            *c = dz * dz + dy * dy - clear * clear;
        }
        let tau: [T; NFREE] = std::array::from_fn(|j| id.tau[Dof::DRIVEN[j].index()]);
        let mut deviation = zero;
        let mut effort = zero;
        for j in 0..NFREE {
            let dq = q[j] - self.reference[j];
            deviation += dq * dq * self.options.deviation_weights[j];
            let t = tau[j] * (1.0 / self.torque_ref_n_m);
            effort += t * t;
        }
        Eval {
            hand,
            zmp: id.grf.zmp_z_m,
            tau,
            collision,
            deviation,
            effort: effort * self.options.effort_weight,
        }
    }

    fn evaluate_f64(&self, q: &[f64; NFREE]) -> Eval<f64> {
        self.evaluate(q)
    }

    fn rows<T: Real>(&self, e: &Eval<T>) -> [T; NCONS] {
        let mut c = [T::from(0.0); NCONS];
        c[0] = e.hand[0] - self.target[0];
        c[1] = e.hand[1] - self.target[1];
        c[2] = e.zmp;
        c[3..].copy_from_slice(&e.collision);
        c
    }

    fn derivatives(&mut self, x: &[f64]) {
        if self.cache.as_ref().is_some_and(|c| c.x == x) {
            return;
        }
        type D = DualSVec64<NFREE>;
        let q: [D; NFREE] = std::array::from_fn(|j| D::from(x[j]).derivative(j));
        let e = self.evaluate(&q);
        let rows = self.rows(&e);
        let grad_of = |v: &D| -> [f64; NFREE] {
            match v.eps.0.as_ref() {
                Some(eps) => std::array::from_fn(|j| eps[j]),
                None => [0.0; NFREE],
            }
        };
        let f = e.deviation + e.effort;
        self.cache = Some(Derivatives {
            x: x.to_vec(),
            gradient: grad_of(&f),
            jacobian: std::array::from_fn(|i| grad_of(&rows[i])),
        });
    }

    /// Deterministic starts: the reference and three variations (deeper knees, more trunk,
    /// less trunk with more hip), clipped into the limits, arms solved to reach the target.
    fn starts(&self) -> Vec<Vec<f64>> {
        let r = self.reference;
        let deg = f64::to_radians;
        // Model-sign steps: spine + = flexion, hip − = flexion, knee + = flexion,
        // ankle − = dorsiflexion.
        let variations: [[f64; NFREE]; 4] = match self.strategy {
            Strategy::Upright => [
                [0.0; 6],
                [deg(10.0), 0.0, 0.0, 0.0, deg(5.0), -deg(3.0)],
                [deg(20.0), 0.0, 0.0, -deg(10.0), deg(10.0), -deg(5.0)],
                [-deg(5.0), 0.0, 0.0, 0.0, 0.0, 0.0],
            ],
            _ => [
                [0.0; 6],
                [0.0, 0.0, 0.0, -deg(15.0), deg(20.0), -deg(5.0)],
                [deg(15.0), 0.0, 0.0, -deg(10.0), 0.0, 0.0],
                [-deg(15.0), 0.0, 0.0, -deg(15.0), deg(10.0), -deg(5.0)],
            ],
        };
        variations
            .iter()
            .map(|v| {
                let base: [f64; NFREE] = std::array::from_fn(|j| {
                    let (lo, hi) = self.bounds[j];
                    (r[j] + v[j]).clamp(lo, hi)
                });
                let mut s = reach_hand(self.model, base, self.target);
                for (j, x) in s.iter_mut().enumerate() {
                    let (lo, hi) = self.bounds[j];
                    *x = x.clamp(lo, hi);
                }
                s.to_vec()
            })
            .collect()
    }

    /// Every constraint recomputed at `q` from forward kinematics and static inverse dynamics.
    fn check(&self, q: &[f64; NFREE]) -> PostureChecks {
        let zero = [0.0; NFREE];
        let state = full_state(self.model, q, &zero, &zero);
        let p = body_points(self.model, &state.q);
        let id = inverse_dynamics(self.model, &state, self.box_mass_kg);
        let motion = body_motion(self.model, &state);
        let hand_error_m = (p.hand[0] - self.target[0]).hypot(p.hand[1] - self.target[1]);
        let zmp = id.grf.zmp_z_m;
        let zmp_inside_m = if id.grf.lifts_off {
            f64::NEG_INFINITY
        } else {
            (zmp - p.heel[0]).min(p.toe[0] - zmp)
        };
        let mut collision_clearance_m = f64::INFINITY;
        let mut nearest_circle = "";
        for circle in &self.model.collision_circles {
            let c = motion.landmark(&circle.centre).p;
            let gap =
                (p.hand[0] - c[0]).hypot(p.hand[1] - c[1]) - circle.radius_m - self.box_radius_m;
            if gap < collision_clearance_m {
                collision_clearance_m = gap;
                nearest_circle = circle.centre.name;
            }
        }
        let joint_limit_excess_rad = (0..NFREE)
            .map(|j| {
                let (lo, hi) = self.bounds[j];
                (lo - q[j]).max(q[j] - hi).max(0.0)
            })
            .fold(0.0, f64::max);
        let satisfied = hand_error_m <= 1e-3
            && zmp_inside_m >= self.options.zmp_margin_m - 1e-3
            && collision_clearance_m >= -1e-3
            && joint_limit_excess_rad <= 1e-6;
        PostureChecks {
            hand_error_m,
            zmp_inside_m,
            collision_clearance_m,
            nearest_circle,
            joint_limit_excess_rad,
            satisfied,
        }
    }
}

impl Nlp for PostureProblem<'_> {
    fn n_vars(&self) -> usize {
        NFREE
    }
    fn n_cons(&self) -> usize {
        NCONS
    }
    fn var_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for j in 0..NFREE {
            (lower[j], upper[j]) = self.bounds[j];
        }
    }
    fn con_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let m = self.options.zmp_margin_m;
        lower[..2].fill(0.0);
        upper[..2].fill(0.0);
        lower[2] = self.fsr.0 + m;
        upper[2] = self.fsr.1 - m;
        lower[3..].fill(0.0);
        upper[3..].fill(f64::INFINITY);
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        let q: [f64; NFREE] = std::array::from_fn(|j| x[j]);
        let e = self.evaluate_f64(&q);
        e.deviation + e.effort
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        self.derivatives(x);
        let c = self.cache.as_ref().expect("just computed");
        grad.copy_from_slice(&c.gradient);
    }
    fn constraints(&mut self, x: &[f64], c: &mut [f64]) {
        let q: [f64; NFREE] = std::array::from_fn(|j| x[j]);
        let e = self.evaluate_f64(&q);
        c.copy_from_slice(&self.rows(&e));
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..NCONS)
            .flat_map(|i| (0..NFREE).map(move |j| (i, j)))
            .collect()
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) {
        self.derivatives(x);
        let c = self.cache.as_ref().expect("just computed");
        for i in 0..NCONS {
            values[i * NFREE..(i + 1) * NFREE].copy_from_slice(&c.jacobian[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::SubjectSpec;
    use crate::solver::check_derivatives;

    #[test]
    fn exact_derivatives_match_finite_differences() {
        let model = Model::new(&SubjectSpec::male(1.75, 75.0)).unwrap();
        for strategy in Strategy::ALL {
            let mut p = PostureProblem::new(
                &model,
                [0.45, 0.1],
                strategy,
                200.0,
                &PostureOptions::default(),
            );
            for x in p.starts() {
                let c = check_derivatives(&mut p, &x, 1e-6);
                assert!(
                    c.max_gradient_rel_error < 1e-5 && c.max_jacobian_rel_error < 1e-5,
                    "{strategy:?}: {c:?}"
                );
            }
        }
    }
}
