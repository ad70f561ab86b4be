//! The postures of a task written from a trial, fitted by inverse kinematics so that the task
//! can be solved: at the start, middle and end of the lift the model's posture must meet, at
//! rest, every constraint the optimisation enforces there that does not depend on strength —
//! joint limits, the hands (box) clear of the body's collision circles, the floor rows, the
//! static ZMP inside the foot — while staying inside the tracking band around the measured
//! angles and, at start and end, as close to the measured hands as that allows. The hand
//! targets of the task are the fitted postures' own hands (forward kinematics), so hand and
//! posture constraints agree exactly.
//!
//! Every row is computed by the lifting formulation itself
//! ([`LiftProblem::point_quantities`] at zero velocity and acceleration), so the fit and the
//! optimisation agree on what "clear" and "inside" mean. Where the band does not let a row be
//! met, the fit says which row blocks, at which posture and by how much ([`Blocking`]).

use crate::lifting::formulation::{Family, LiftProblem, STRENGTH_JOINTS};
use serde::Serialize;

/// Margin kept inside the joint limits and inside the posture tracking band, rad.
pub const FIT_MARGIN_RAD: f64 = 0.02;
/// Clearance kept beyond the collision distance, the foot circle and the floor (elbow, knee),
/// m.
pub const CLEARANCE_MARGIN_M: f64 = 0.01;
/// Margin kept inside the foot support region for the static ZMP, m.
pub const ZMP_MARGIN_M: f64 = 0.01;
/// Weight of the hand's distance from the measured hand against the joint-angle change (one
/// radian of change weighs as much as this many metres of hand shift, inverted), 1/m.
pub const HAND_WEIGHT_PER_M: f64 = 20.0;

/// The postures' names in task order.
pub const POSTURE_NAMES: [&str; 3] = ["start", "mid", "end"];

/// Postures and hand targets of a task made consistent through the model's forward kinematics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FittedPostures {
    /// Start, mid and end postures (spine … ankle, model sign), rad.
    pub q: [[f64; 6]; 3],
    /// Hand (grip) at start and end by forward kinematics of the fitted postures, `[z, y]`
    /// (z forward of the ankle, y above the floor), m.
    pub hands: [[f64; 2]; 2],
    /// Largest |fitted − measured| joint angle beyond the pelvis gauge, rad.
    pub max_change_rad: f64,
    /// The pelvis gauge δ of each posture, rad: spine and hip both moved by δ (the pelvis by
    /// −δ), which the markers cannot tell apart (see [`pelvis_gauge`]); 0 when the measured
    /// angles lie inside both ranges.
    pub pelvis_gauge_rad: [f64; 3],
    /// Distance of each fitted hand from the measured hand, m.
    pub hand_shift_m: [f64; 2],
    /// The rows the fit could not meet inside the band (empty when every posture meets them),
    /// worst first.
    pub blocking: Vec<Blocking>,
    /// Measured angles that lay outside what the task allows (the joint limits and, with
    /// `strength_range = "enforce"`, the strength surfaces' valid angle ranges), each with how
    /// far the fit moved it; empty when every measured angle lies inside.
    pub range_moves: Vec<RangeMove>,
}

/// A measured joint angle outside the range the task allows, and where the fit put it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RangeMove {
    /// Which posture: `start`, `mid` or `end`.
    pub posture: &'static str,
    /// The joint (`spine` … `ankle`).
    pub joint: &'static str,
    /// The measured angle (after the pelvis gauge), deg, model sign.
    pub measured_deg: f64,
    /// The fitted angle the task tracks, deg, model sign.
    pub fitted_deg: f64,
    /// The interval the fit keeps to (the range less [`FIT_MARGIN_RAD`]), deg, model sign.
    pub allowed_deg: [f64; 2],
    /// Which range bounds it on the measured side: `joint limit` or `strength surface's valid
    /// range`.
    pub range: &'static str,
}

impl RangeMove {
    /// |fitted − measured|, deg.
    pub fn moved_deg(&self) -> f64 {
        (self.fitted_deg - self.measured_deg).abs()
    }

    /// One line: `start knee: measured -3.1 deg lies outside the strength surface's valid range
    /// [1.1, 124.9] deg; tracked at 1.1 deg (moved 4.2 deg)`.
    pub fn statement(&self) -> String {
        format!(
            "{} {}: measured {:.1} deg lies outside the {} [{:.1}, {:.1}] deg; tracked at \
             {:.1} deg (moved {:.1} deg)",
            self.posture,
            self.joint,
            d1(self.measured_deg),
            self.range,
            d1(self.allowed_deg[0]),
            d1(self.allowed_deg[1]),
            d1(self.fitted_deg),
            d1(self.moved_deg())
        )
    }
}

/// Rounded to 0.1 for display, without a "-0.0".
fn d1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0 + 0.0
}

/// Where a bound of an allowed range comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Bound {
    JointLimit,
    StrengthRange,
}

impl Bound {
    fn name(self) -> &'static str {
        match self {
            Bound::JointLimit => "joint limit",
            Bound::StrengthRange => "strength surface's valid range",
        }
    }
}

/// The angle range of each tracked joint (spine … ankle, model sign, rad) the task allows at
/// rest, less [`FIT_MARGIN_RAD`]: the joint limits, intersected with the strength surfaces'
/// valid angle ranges where the problem enforces them (`strength_range = "enforce"`), with
/// which range sets each bound.
fn allowed_ranges(problem: &LiftProblem) -> [((f64, Bound), (f64, Bound)); 6] {
    std::array::from_fn(|j| {
        let (lo, hi) = problem.model.joint_limits[3 + j];
        let mut lo = (lo + FIT_MARGIN_RAD, Bound::JointLimit);
        let mut hi = (hi - FIT_MARGIN_RAD, Bound::JointLimit);
        if let Some(ranges) = &problem.strength_ranges {
            let (dof, _) = STRENGTH_JOINTS[j];
            let a = problem.model.joint_anatomy(dof).expect("body joint");
            let [fa, fb] = ranges[j].0;
            // flexion = sign·(q − neutral) ⇒ q = neutral + flexion·sign (sign = ±1).
            let (qa, qb) = (
                a.neutral_rad + fa * a.flexion_sign,
                a.neutral_rad + fb * a.flexion_sign,
            );
            let (qlo, qhi) = (qa.min(qb) + FIT_MARGIN_RAD, qa.max(qb) - FIT_MARGIN_RAD);
            if qlo > lo.0 {
                lo = (qlo, Bound::StrengthRange);
            }
            if qhi < hi.0 {
                hi = (qhi, Bound::StrengthRange);
            }
        }
        (lo, hi)
    })
}

/// A constraint a fitted posture cannot meet inside the tracking band.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Blocking {
    /// The constraint family, as the optimisation names it (`collision`, `floor`, `zmp`, …).
    pub family: Family,
    /// Which posture: `start`, `mid` or `end`.
    pub posture: &'static str,
    /// The row, e.g. `knee circle` or `elbow above the floor`.
    pub row: String,
    /// How far short the best posture in the band stays (m; for the margins see
    /// [`CLEARANCE_MARGIN_M`] and [`ZMP_MARGIN_M`]).
    pub shortfall_m: f64,
    /// What would lift the block, in the user's terms.
    pub hint: String,
}

impl Blocking {
    /// One line: `collision at the start (thigh_distal circle): 0.083 m short; …`.
    pub fn statement(&self) -> String {
        format!(
            "{} at the {} ({}): {:.3} m short even at the best posture within the tracking \
             band; {}",
            self.family.name(),
            self.posture,
            self.row,
            self.shortfall_m,
            self.hint
        )
    }
}

/// One static row of a posture: ≥ 0 when met with its margin, m.
struct Row {
    family: Family,
    name: String,
    value: f64,
}

/// Static rows at posture `q` (six joints): collision, floor and (`with_zmp`, for the postures
/// at rest: start and end) the static ZMP, each in metres, ≥ 0 when met with its margin.
fn static_rows(problem: &LiftProblem, q: &[f64; 6], with_zmp: bool) -> Vec<Row> {
    let zero = [0.0; 6];
    let p = problem.point_quantities::<f64>(q, &zero, &zero, 0.0);
    let mut rows = Vec::with_capacity(14);
    for (c, circle) in p.collision.iter().zip(&problem.model.collision_circles) {
        let clear = circle.radius_m + problem.box_radius_m;
        let d = (c + clear * clear).max(0.0).sqrt();
        rows.push(Row {
            family: Family::Collision,
            name: format!("{} circle", circle.centre.name),
            value: d - clear - CLEARANCE_MARGIN_M,
        });
    }
    rows.push(Row {
        family: Family::Floor,
        name: "box bottom above the floor".into(),
        value: p.floor[0],
    });
    rows.push(Row {
        family: Family::Floor,
        name: "elbow above the floor".into(),
        value: p.floor[1] - CLEARANCE_MARGIN_M,
    });
    rows.push(Row {
        family: Family::Floor,
        name: "knee above the floor".into(),
        value: p.floor[2] - CLEARANCE_MARGIN_M,
    });
    let r = 0.5
        * problem
            .model
            .segment(crate::model::SegmentId::HindFoot)
            .length_m;
    let d = (p.floor[3] + r * r).max(0.0).sqrt();
    rows.push(Row {
        family: Family::Floor,
        name: "hand clear of the foot".into(),
        value: d - r - CLEARANCE_MARGIN_M,
    });
    if !with_zmp {
        return rows;
    }
    let (heel, toe) = (problem.sole_ground[0][0], problem.sole_ground[2][0]);
    rows.push(Row {
        family: Family::Zmp,
        name: "static ZMP in front of the heel".into(),
        value: p.zmp - heel - ZMP_MARGIN_M,
    });
    rows.push(Row {
        family: Family::Zmp,
        name: "static ZMP behind the toe".into(),
        value: toe - ZMP_MARGIN_M - p.zmp,
    });
    rows
}

/// The model's hand (grip) at posture `q`, feet flat with the ankle at z = 0, `[z, y]`, m.
pub fn model_hand(problem: &LiftProblem, q: &[f64; 6]) -> [f64; 2] {
    let zero = [0.0; 6];
    problem.point_quantities::<f64>(q, &zero, &zero, 0.0).hand
}

/// Solve the symmetric positive definite 6×6 system `a x = b` (Cholesky); `None` if singular.
fn solve6(a: &[[f64; 6]; 6], b: &[f64; 6]) -> Option<[f64; 6]> {
    let mut l = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let s: f64 = a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                if s <= 0.0 {
                    return None;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let mut y = [0.0; 6];
    for i in 0..6 {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        x[i] = (y[i] - (i + 1..6).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

/// Fit one posture: minimise |q − measured|² + (w·|hand − target|)² + ρ·Σ min(0, row)² over
/// the box `lo ≤ q ≤ hi` by projected Levenberg–Marquardt, raising ρ until every row is met
/// (or ρ reaches its cap). Postures with a hand target (start, end) are at rest and also keep
/// the static ZMP inside the feet. With `with_rows` false: the angles and the hand only.
fn fit_one(
    problem: &LiftProblem,
    measured: &[f64; 6],
    target: Option<[f64; 2]>,
    lo: &[f64; 6],
    hi: &[f64; 6],
    with_rows: bool,
) -> [f64; 6] {
    let clamp = |q: &mut [f64; 6]| {
        for j in 0..6 {
            q[j] = q[j].clamp(lo[j], hi[j]);
        }
    };
    let residuals = |q: &[f64; 6], rho: f64| -> Vec<f64> {
        let mut r: Vec<f64> = (0..6).map(|j| q[j] - measured[j]).collect();
        if let Some(t) = target {
            let h = model_hand(problem, q);
            r.push(HAND_WEIGHT_PER_M * (h[0] - t[0]));
            r.push(HAND_WEIGHT_PER_M * (h[1] - t[1]));
        }
        if !with_rows {
            return r;
        }
        let s = rho.sqrt();
        r.extend(
            static_rows(problem, q, target.is_some())
                .iter()
                .map(|row| s * row.value.min(0.0)),
        );
        r
    };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut q = *measured;
    clamp(&mut q);
    for rho in [1e2, 1e4, 1e6, 1e8] {
        let mut lambda = 1e-3;
        let mut r = residuals(&q, rho);
        let mut c = cost(&r);
        for _ in 0..80 {
            // Jacobian by central differences.
            let d = 1e-7;
            let mut jac = vec![[0.0; 6]; r.len()];
            for j in 0..6 {
                let (mut a, mut b) = (q, q);
                a[j] += d;
                b[j] -= d;
                let (ra, rb) = (residuals(&a, rho), residuals(&b, rho));
                for (row, (x, y)) in jac.iter_mut().zip(ra.iter().zip(&rb)) {
                    row[j] = (x - y) / (2.0 * d);
                }
            }
            let mut jtj = [[0.0; 6]; 6];
            let mut jtr = [0.0; 6];
            for (row, ri) in jac.iter().zip(&r) {
                for a in 0..6 {
                    jtr[a] -= row[a] * ri;
                    for b in 0..6 {
                        jtj[a][b] += row[a] * row[b];
                    }
                }
            }
            let mut improved = false;
            while lambda < 1e10 {
                let mut m = jtj;
                for (a, row) in m.iter_mut().enumerate() {
                    row[a] += lambda * (1.0 + jtj[a][a]);
                }
                let Some(step) = solve6(&m, &jtr) else {
                    lambda *= 10.0;
                    continue;
                };
                let mut trial = q;
                for j in 0..6 {
                    trial[j] += step[j];
                }
                clamp(&mut trial);
                let rt = residuals(&trial, rho);
                let ct = cost(&rt);
                if ct < c {
                    let moved = (0..6).map(|j| (trial[j] - q[j]).abs()).fold(0.0, f64::max);
                    q = trial;
                    r = rt;
                    c = ct;
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = moved > 1e-12;
                    break;
                }
                lambda *= 4.0;
            }
            if !improved {
                break;
            }
        }
        if static_rows(problem, &q, target.is_some())
            .iter()
            .all(|row| row.value >= 0.0)
        {
            break;
        }
    }
    q
}

/// What would lift a block, in the user's terms.
fn hint_for(problem: &LiftProblem, row: &Row, q: &[f64; 6]) -> String {
    match row.family {
        Family::Collision => {
            // The largest box depth the best posture clears.
            let zero = [0.0; 6];
            let p = problem.point_quantities::<f64>(q, &zero, &zero, 0.0);
            let depth = p
                .collision
                .iter()
                .zip(&problem.model.collision_circles)
                .map(|(c, circle)| {
                    let clear = circle.radius_m + problem.box_radius_m;
                    let d = (c + clear * clear).max(0.0).sqrt();
                    2.0 * (d - circle.radius_m - CLEARANCE_MARGIN_M)
                })
                .fold(f64::INFINITY, f64::min);
            if depth > 0.0 {
                format!(
                    "the hands are too close to the body for a {:.2} m deep box (at most {:.2} m \
                     clears; give --box-depth), or the events are not at the lift (give \
                     --window)",
                    2.0 * problem.box_radius_m,
                    depth
                )
            } else {
                "the hands lie inside the body's outline in the sagittal plane (e.g. beside the \
                 thigh with no box held): check the events (--window) and the marker map"
                    .into()
            }
        }
        Family::Zmp => "the model's centre of mass lies outside the feet at rest: check the \
                        stature, the segment lengths and the heel and toe markers"
            .into(),
        _ => "check the events (--window) and the marker map".into(),
    }
}

/// Fit the task's postures to the measured ones and the measured hands (see the module
/// documentation). `problem` is the task's formulation (its model, box and strength); its own
/// postures and hand targets are not used. `tolerance_rad` is the task's tracking band.
pub fn fit_task_postures(
    problem: &LiftProblem,
    measured: [[f64; 6]; 3],
    measured_hands: [[f64; 2]; 2],
    tolerance_rad: f64,
) -> FittedPostures {
    let ranges = allowed_ranges(problem);
    let lim: [(f64, f64); 6] = std::array::from_fn(|j| (ranges[j].0 .0, ranges[j].1 .0));
    let mut range_moves = Vec::new();
    let band = (tolerance_rad - FIT_MARGIN_RAD).max(0.0);
    let mut out = measured;
    let mut blocking = Vec::new();
    let mut gauge_rad = [0.0; 3];
    for (k, measured_k) in measured.iter().enumerate() {
        // The pelvis gauge: markers fix the trunk and thigh angles (q1 + β, q4 + β), not β;
        // moving q1 and q4 together leaves every point of the body where it is. Move them the
        // least that puts both inside their ranges (none when they are).
        let delta = pelvis_gauge(measured_k[0], measured_k[3], lim[0], lim[3]);
        gauge_rad[k] = delta;
        let mut m = *measured_k;
        m[0] += delta;
        m[3] += delta;
        let m = &m;
        let mut lo = [0.0; 6];
        let mut hi = [0.0; 6];
        for j in 0..6 {
            let (a, b) = (lim[j].0.max(m[j] - band), lim[j].1.min(m[j] + band));
            // A measured angle farther outside the joint range than the band: the nearest
            // angle inside the range (the task then tracks that).
            (lo[j], hi[j]) = if a <= b {
                (a, b)
            } else if m[j] < lim[j].0 {
                (lim[j].0, lim[j].0)
            } else {
                (lim[j].1, lim[j].1)
            };
        }
        let target = match k {
            0 => Some(measured_hands[0]),
            2 => Some(measured_hands[1]),
            _ => None,
        };
        let q = fit_one(problem, m, target, &lo, &hi, true);
        out[k] = q;
        for j in 0..6 {
            let bound = if m[j] < lim[j].0 {
                ranges[j].0 .1
            } else if m[j] > lim[j].1 {
                ranges[j].1 .1
            } else {
                continue;
            };
            range_moves.push((k, j, bound, m[j]));
        }
        // The static ZMP is only a preference: at lift-off and placement the motion may
        // accelerate, which moves the ZMP; the percentile search judges it.
        for row in static_rows(problem, &q, false) {
            if row.value < -1e-6 {
                blocking.push(Blocking {
                    family: row.family,
                    posture: POSTURE_NAMES[k],
                    hint: hint_for(problem, &row, &q),
                    row: row.name,
                    shortfall_m: -row.value,
                });
            }
        }
        if blocking.iter().any(|b| b.posture == POSTURE_NAMES[k]) {
            // No posture of the band clears the rows: keep the one nearest the measured angles
            // and hands (a task written anyway, `--no-check`, stays faithful to the markers).
            out[k] = fit_one(problem, m, target, &lo, &hi, false);
        }
    }
    blocking.sort_by(|a, b| b.shortfall_m.total_cmp(&a.shortfall_m));
    let range_moves = range_moves
        .into_iter()
        .map(|(k, j, bound, m)| RangeMove {
            posture: POSTURE_NAMES[k],
            joint: STRENGTH_JOINTS[j].0.name(),
            measured_deg: m.to_degrees(),
            fitted_deg: out[k][j].to_degrees(),
            allowed_deg: [lim[j].0.to_degrees(), lim[j].1.to_degrees()],
            range: bound.name(),
        })
        .collect();
    let hands = [model_hand(problem, &out[0]), model_hand(problem, &out[2])];
    let shift = [0, 1]
        .map(|k| (hands[k][0] - measured_hands[k][0]).hypot(hands[k][1] - measured_hands[k][1]));
    let max_change_rad = (0..3)
        .flat_map(|i| (0..6).map(move |j| (i, j)))
        .map(|(i, j)| {
            let g = if j == 0 || j == 3 { gauge_rad[i] } else { 0.0 };
            (out[i][j] - measured[i][j] - g).abs()
        })
        .fold(0.0, f64::max);
    FittedPostures {
        q: out,
        hands,
        max_change_rad,
        hand_shift_m: shift,
        pelvis_gauge_rad: gauge_rad,
        blocking,
        range_moves,
    }
}

/// The smallest δ (rad) such that spine q1 + δ and hip q4 + δ both lie in their ranges
/// `(lo, hi)`; where no δ does, the one that leaves the smaller excursion (the middle of the
/// two feasible intervals).
pub fn pelvis_gauge(q1: f64, q4: f64, spine: (f64, f64), hip: (f64, f64)) -> f64 {
    let lo = (spine.0 - q1).max(hip.0 - q4);
    let hi = (spine.1 - q1).min(hip.1 - q4);
    if lo <= hi {
        0.0_f64.clamp(lo, hi)
    } else {
        0.5 * (lo + hi)
    }
}

/// Static strength at rest in a posture at strength z: the joints whose torque holding the
/// posture still (box held) lies outside their z-scaled limits, with the ratio
/// (τ − τ_L)/(τ_U − τ_L) (inside means 0 … 1).
pub fn static_strength_excess(problem: &LiftProblem, q: &[f64; 6], z: f64) -> Vec<(String, f64)> {
    let zero = [0.0; 6];
    let p = problem.point_quantities::<f64>(q, &zero, &zero, z);
    (0..STRENGTH_JOINTS.len())
        .filter_map(|k| {
            let r = p.strength_ratio(k);
            (!(0.0..=1.0).contains(&r)).then(|| (STRENGTH_JOINTS[k].0.name().to_string(), r))
        })
        .collect()
}
