//! The fixed data of one lifting optimisation (SPEC §5): [`LiftProblem`], what it minimises
//! ([`Goal`]), the constraint families ([`Family`]), its design variables (B-spline free numbers
//! of the spline-driven DOF and, for the minimum-z search, z), their bounds and starting points.
//!
//! The constraint rows are in [`super::rows`], their exact derivatives in
//! [`super::derivatives`], the [`crate::solver::Nlp`] implementation in [`super::nlp`].

use super::derivatives::{Evaluation, JacobianLayout, Workspace};
use super::nlp::SharedStructures;
use super::task::{Parameterisation, StrengthRange, Task};
use crate::dynamics::feet_fixed;
use crate::error::Result;
use crate::model::{Dof, Model, NDOF};
use crate::motion::{quadrature_weights, uniform_grid, GridBasis, ZeroEndVelocity};
use crate::posture::reach::reach_hand;
use crate::solver::Nlp;
use crate::strength::{BodySize, StrengthDb, StrengthJoint};
use std::sync::Arc;

/// The six strength-limited joints and their DOF.
pub const STRENGTH_JOINTS: [(Dof, StrengthJoint); 6] = [
    (Dof::Spine, StrengthJoint::Spine),
    (Dof::Shoulder, StrengthJoint::Shoulder),
    (Dof::Elbow, StrengthJoint::Elbow),
    (Dof::Hip, StrengthJoint::Hip),
    (Dof::Knee, StrengthJoint::Knee),
    (Dof::Ankle, StrengthJoint::Ankle),
];

/// The paper's collision rows per grid point (SPEC §5 item 5): the hand (box centre) clear of
/// each of the model's 7 collision circles by r_box + r_circle.
pub const COLLISION_ROWS: usize = 7;

/// Leg circles of the model (indices into `Model::collision_circles`) that the box, a
/// rectangle, must stay clear of: both thigh circles, the knee and both shank circles.
pub const BOX_LEG_CIRCLES: std::ops::Range<usize> = 2..7;

/// Physical-sense rows per grid point (SPEC §5 item 9, ours), in this order (names in
/// [`FLOOR_ROW_NAMES`]):
/// - 4 floor rows: box bottom (hand height − grip height), elbow and knee height above the
///   ground, m; squared hand distance to the foot's circle (centred half-way between ankle and
///   MTP joints, radius half their distance) minus its squared radius, m²;
/// - 5 + 3 box rows: the signed distance from the box (a level rectangle of the task's depth
///   and height, centred forward on the hands, its bottom `grip_height_m` below them) to each
///   leg circle ([`BOX_LEG_CIRCLES`]) and each foot circle (`Model::foot_circles`) minus the
///   circle's radius, m;
/// - 2 + 7 landmark rows: hip and shoulder joint height, and the lowest point of each body
///   collision circle, above the ground, m.
pub const FLOOR_ROWS: usize = 4 + 5 + 3 + 2 + 7;

/// Names of the [`FLOOR_ROWS`] physical-sense rows, in layout order (for reports).
pub const FLOOR_ROW_NAMES: [&str; FLOOR_ROWS] = [
    "box bottom above the floor",
    "elbow above the floor",
    "knee above the floor",
    "hand outside the foot",
    "box clear of the proximal thigh",
    "box clear of the distal thigh",
    "box clear of the knee",
    "box clear of the proximal shank",
    "box clear of the distal shank",
    "box clear of the ankle",
    "box clear of the instep",
    "box clear of the toes",
    "hip above the floor",
    "shoulder above the floor",
    "abdomen above the floor",
    "chest above the floor",
    "proximal thigh above the floor",
    "distal thigh above the floor",
    "knee circle above the floor",
    "proximal shank above the floor",
    "distal shank above the floor",
];

/// Strength-range rows per grid point with `strength_range = "enforce"`: anatomical angle and
/// flexion velocity of each of the six limited joints.
pub const STRENGTH_RANGE_ROWS: usize = 12;
/// Foot-contact rows per grid point of the paper formulation: heel z and y, MTP z and y, toe y.
pub const FOOT_CONTACT_ROWS: usize = 5;

/// Fixed normalising range of the MTP torque in the effort (the MTP has no strength data), N·m.
pub const MTP_NORMALISING_RANGE_NM: f64 = 100.0;
/// Smallest vertical ground reaction allowed (the feet must press on the ground), N.
pub const MIN_VERTICAL_GRF_N: f64 = 1.0;
/// Bounds of z when it is a design variable: above −3 every strength stays positive for CV up
/// to 0.33; 5 is the search bound of the percentile search.
pub const Z_BOUNDS: (f64, f64) = (-3.0, 5.0);
/// The z at which the strength of a joint whose limit is not enforced (`strength_mask` false,
/// as in each joint's own required z) is evaluated. Such a joint's strength still normalises
/// its term of the effort, which the minimum-z objective carries as a regulariser
/// ([`MIN_Z_EFFORT_WEIGHT`]); at the solve's own z, its range shrinks as z falls (to 1 % of the
/// median's at z = −3 for CV 0.33) and the effort grows a hundredfold, so the regulariser held
/// z up where nothing else did. Measured 2026-12-16 on the 19 study tasks: the knee's own z
/// ended at −2.94…−2.96 on every task (where 10⁻⁴·∂effort/∂z = −1) and reached the bound −3
/// with the weight at 10⁻⁶; at this fixed z the unlimited joints weigh the regulariser only.
pub const UNLIMITED_STRENGTH_Z: f64 = 0.0;
/// Weight of the effort in the minimum-z objective (keeps the problem well posed; too small to
/// move z* measurably).
pub const MIN_Z_EFFORT_WEIGHT: f64 = 1e-4;

/// What the optimisation minimises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Goal {
    /// The normalised dynamic effort at a fixed z-score.
    Effort {
        /// The strength z-score.
        z: f64,
    },
    /// The z-score itself (z is a design variable).
    MinZ,
}

/// A family of constraints, for reporting the largest violation of each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// q_L ≤ q(t) ≤ q_U.
    JointAngle,
    /// 0 ≤ (τ − τ_L)/(τ_U − τ_L) ≤ 1.
    Strength,
    /// ZMP inside the foot support region.
    Zmp,
    /// The vertical GRF stays positive.
    VerticalGrf,
    /// Hand (box) clear of the body's collision circles.
    Collision,
    /// Feet at their ground positions (paper formulation only).
    FootContact,
    /// Hand at the start and end positions.
    HandPosition,
    /// Posture tracking at t = 0, T/2, T.
    PostureTracking,
    /// Physical sense (SPEC §5 item 9): box bottom, elbow and knee at or above the floor, the
    /// hand outside the foot.
    Floor,
    /// Limited joints inside their strength surfaces' valid angle and velocity ranges (only
    /// with `optimisation.strength_range = "enforce"`).
    StrengthRange,
}

impl Family {
    /// All families in report order.
    pub const ALL: [Family; 10] = [
        Family::JointAngle,
        Family::Strength,
        Family::Zmp,
        Family::VerticalGrf,
        Family::Collision,
        Family::FootContact,
        Family::HandPosition,
        Family::PostureTracking,
        Family::Floor,
        Family::StrengthRange,
    ];

    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Family::JointAngle => "joint_angle",
            Family::Strength => "strength",
            Family::Zmp => "zmp",
            Family::VerticalGrf => "vertical_grf",
            Family::Collision => "collision",
            Family::FootContact => "foot_contact",
            Family::HandPosition => "hand_position",
            Family::PostureTracking => "posture_tracking",
            Family::Floor => "floor",
            Family::StrengthRange => "strength_range",
        }
    }
}

/// Fixed data of one lifting optimisation.
#[derive(Clone, Debug)]
pub struct LiftProblem {
    /// The subject's model.
    pub model: Model,
    /// The strength database.
    pub strength: StrengthDb,
    /// Body size for strength scaling.
    pub body: BodySize,
    /// Box mass, kg.
    pub box_mass_kg: f64,
    /// Collision radius of the box, m.
    pub box_radius_m: f64,
    /// Height of the grip (hands) above the box's bottom, m.
    pub box_grip_height_m: f64,
    /// Bottom-to-top size of the box, m (the box rows of [`FLOOR_ROWS`]).
    pub box_height_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Hand targets at start and end, `[z, y]`, m.
    pub hand_targets: [[f64; 2]; 2],
    /// Posture targets at t = 0, T/2, T for the six joints, rad.
    pub postures: [[Option<f64>; 6]; 3],
    /// Posture tracking tolerance, rad.
    pub tolerance_rad: f64,
    /// Parameterisation.
    pub formulation: Parameterisation,
    /// What is minimised.
    pub goal: Goal,
    /// Which of the six strength-limited joints have their limit enforced (all by default;
    /// the per-joint "required z" enforces one at a time).
    pub strength_mask: [bool; 6],
    /// Bounds of z when it is a design variable (default [`Z_BOUNDS`]; equal bounds turn the
    /// minimum-z problem into a feasibility problem at that z).
    pub z_bounds: (f64, f64),
    /// Feet contact tolerance of the paper formulation, m.
    pub contact_tolerance_m: f64,
    /// Valid (flexion angle, flexion velocity) ranges of the six limited joints, rad and rad/s
    /// (the intersection of both directions' surfaces), when the task enforces them as rows.
    pub strength_ranges: Option<[([f64; 2], [f64; 2]); 6]>,
    /// Sole points (heel, MTP, toe) of the flat feet with the ankle at z = 0, `[z, y]`, m.
    pub sole_ground: [[f64; 2]; 3],
    pub(super) grid: GridBasis,
    pub(super) weights: Vec<f64>,
    pub(super) zev: ZeroEndVelocity,
    /// DOF indices driven by splines (6 free joints, or all 10).
    pub(super) spline_dofs: Vec<usize>,
    /// Body joints whose angle limits are rows (DOF indices).
    pub(super) angle_dofs: Vec<usize>,
    pub(super) rows_per_point: usize,
    pub(super) n_cons: usize,
    pub(super) posture_rows: Vec<(usize, usize, f64)>, // (grid point, posture-joint index, target)
    pub(super) cache: Option<Evaluation>,
    /// Where every Jacobian entry goes (built once; rebuilt if the goal changes).
    pub(super) layout: JacobianLayout,
    /// Scratch of the derivative evaluation, reused from call to call.
    pub(super) workspace: Workspace,
    /// Jacobian structures shared with other problems (`super::nlp::SharedStructures`).
    pub(super) structures: Arc<SharedStructures>,
    /// Count of full evaluations (for reports).
    pub evaluations: usize,
}

impl LiftProblem {
    /// Set up the optimisation of `task` with its model and strength database.
    pub fn new(task: &Task, model: Model, strength: StrengthDb, goal: Goal) -> Result<Self> {
        let o = &task.optimisation;
        let times = uniform_grid(o.grid_points, task.lift.duration_s)?;
        let weights = quadrature_weights(o.grid_points, task.lift.duration_s)?;
        let grid = GridBasis::new(o.control_points, task.lift.duration_s, &times)?;
        let zev = ZeroEndVelocity::new(o.control_points)?;
        let (spline_dofs, angle_dofs): (Vec<usize>, Vec<usize>) = match o.formulation {
            Parameterisation::Reduced => ((3..9).collect(), (3..9).collect()),
            Parameterisation::Paper => ((0..NDOF).collect(), (3..NDOF).collect()),
        };
        let n_contact = if o.formulation == Parameterisation::Paper {
            FOOT_CONTACT_ROWS
        } else {
            0
        };
        let strength_ranges =
            (o.strength_range == StrengthRange::Enforce).then(|| valid_strength_ranges(&strength));
        let n_range = if strength_ranges.is_some() {
            STRENGTH_RANGE_ROWS
        } else {
            0
        };
        let rows_per_point = angle_dofs.len()
            + STRENGTH_JOINTS.len()
            + 2
            + COLLISION_ROWS
            + FLOOR_ROWS
            + n_range
            + n_contact;
        let mid = (o.grid_points - 1) / 2;
        let postures = [
            task.postures.start.angles_rad(),
            task.postures.mid.angles_rad(),
            task.postures.end.angles_rad(),
        ];
        let mut posture_rows = Vec::new();
        for (p, k) in [0, mid, o.grid_points - 1].into_iter().enumerate() {
            for (j, target) in postures[p].iter().enumerate() {
                if let Some(t) = target {
                    posture_rows.push((k, j, *t));
                }
            }
        }
        let n_cons = o.grid_points * rows_per_point + 4 + posture_rows.len();
        let body = BodySize {
            mass_kg: task.subject.mass_kg,
            stature_m: task.subject.stature_m,
        };
        let standing = model.standing_posture();
        let pts = crate::dynamics::body_points(&model, &standing);
        let sole_ground = [pts.heel, pts.mtp, pts.toe];
        let n_vars_spline = spline_dofs.len() * zev.n_free();
        let layout = JacobianLayout::new(
            &grid,
            &zev,
            spline_dofs.len(),
            rows_per_point,
            &posture_rows.iter().map(|&(k, _, _)| k).collect::<Vec<_>>(),
            matches!(goal, Goal::MinZ).then_some(n_vars_spline),
        );
        Ok(LiftProblem {
            body,
            box_mass_kg: task.box_mass_kg(),
            box_radius_m: 0.5 * task.box_.depth_m,
            box_grip_height_m: task.box_.grip_height_m,
            box_height_m: task.box_.height_m,
            duration_s: task.lift.duration_s,
            hand_targets: [
                [task.lift.hand_start.z_m, task.lift.hand_start.y_m],
                [task.lift.hand_end.z_m, task.lift.hand_end.y_m],
            ],
            postures,
            tolerance_rad: task.postures.tolerance_rad,
            formulation: o.formulation,
            goal,
            strength_mask: [true; 6],
            z_bounds: Z_BOUNDS,
            contact_tolerance_m: o.contact_tolerance_m,
            strength_ranges,
            sole_ground,
            grid,
            weights,
            zev,
            spline_dofs,
            angle_dofs,
            rows_per_point,
            n_cons,
            posture_rows,
            cache: None,
            layout,
            workspace: Workspace::default(),
            structures: Arc::default(),
            evaluations: 0,
            model,
            strength,
        })
    }

    /// The same problem with constraint points added at `extra_s` (s, within [0, T]): every
    /// per-point row also holds there, while the objective keeps the task's quadrature (the
    /// added points have zero weight), so the optimum moves only where a constraint between the
    /// grid points demanded it. The design variables mean the same in both problems (the spline
    /// is unchanged), so a point of one is a point of the other. Times within 1e-9 s of an
    /// existing point are not added. Errors: a time outside [0, T].
    pub fn with_constraint_times(&self, extra_s: &[f64]) -> Result<LiftProblem> {
        let mut times: Vec<(f64, Option<usize>)> = self
            .grid
            .times_s()
            .iter()
            .enumerate()
            .map(|(k, t)| (*t, Some(k)))
            .collect();
        for &t in extra_s {
            if !times.iter().any(|(s, _)| (s - t).abs() < 1e-9) {
                times.push((t, None));
            }
        }
        times.sort_by(|a, b| a.0.total_cmp(&b.0));
        let ts: Vec<f64> = times.iter().map(|t| t.0).collect();
        let grid = GridBasis::new(self.grid.n_ctrl(), self.duration_s, &ts)?;
        let mut new_index = vec![0; self.n_points()];
        let mut weights = vec![0.0; ts.len()];
        for (i, (_, old)) in times.iter().enumerate() {
            if let Some(k) = old {
                new_index[*k] = i;
                weights[i] = self.weights[*k];
            }
        }
        let posture_rows: Vec<_> = self
            .posture_rows
            .iter()
            .map(|&(k, j, t)| (new_index[k], j, t))
            .collect();
        let posture_points: Vec<usize> = posture_rows.iter().map(|&(k, _, _)| k).collect();
        let layout = JacobianLayout::new(
            &grid,
            &self.zev,
            self.n_spline_dofs(),
            self.rows_per_point,
            &posture_points,
            self.z_index(),
        );
        // Field by field rather than `self.clone()`: the grid, the layout, the evaluation cache
        // and the scratch are replaced, so copying them (the layout's per-point lists, the
        // cached values) would be wasted work.
        Ok(LiftProblem {
            model: self.model.clone(),
            strength: self.strength.clone(),
            body: self.body,
            box_mass_kg: self.box_mass_kg,
            box_radius_m: self.box_radius_m,
            box_grip_height_m: self.box_grip_height_m,
            box_height_m: self.box_height_m,
            duration_s: self.duration_s,
            hand_targets: self.hand_targets,
            postures: self.postures,
            tolerance_rad: self.tolerance_rad,
            formulation: self.formulation,
            goal: self.goal,
            strength_mask: self.strength_mask,
            z_bounds: self.z_bounds,
            contact_tolerance_m: self.contact_tolerance_m,
            strength_ranges: self.strength_ranges,
            sole_ground: self.sole_ground,
            n_cons: ts.len() * self.rows_per_point + 4 + posture_rows.len(),
            grid,
            weights,
            zev: self.zev,
            spline_dofs: self.spline_dofs.clone(),
            angle_dofs: self.angle_dofs.clone(),
            rows_per_point: self.rows_per_point,
            posture_rows,
            cache: None,
            layout,
            workspace: Workspace::default(),
            // Its own: a shape with these added points is seldom built twice.
            structures: Arc::default(),
            evaluations: 0,
        })
    }

    /// Tracked posture rows: (grid point, posture-joint index in [`POSTURE_JOINTS`](crate::lifting::task::POSTURE_JOINTS) order,
    /// target angle in rad).
    pub fn posture_rows(&self) -> &[(usize, usize, f64)] {
        &self.posture_rows
    }

    /// Body weight, N (scale of the vertical-GRF row).
    pub fn body_weight_n(&self) -> f64 {
        self.body.mass_kg * crate::GRAVITY_M_S2
    }

    /// Number of spline-driven DOF.
    pub fn n_spline_dofs(&self) -> usize {
        self.spline_dofs.len()
    }

    /// Free numbers per spline DOF (control points less the two fixed by zero end velocity).
    pub fn n_free_per_dof(&self) -> usize {
        self.zev.n_free()
    }

    /// Index of the z variable (minimum-z goal only).
    pub fn z_index(&self) -> Option<usize> {
        match self.goal {
            Goal::MinZ => Some(self.n_spline_dofs() * self.n_free_per_dof()),
            Goal::Effort { .. } => None,
        }
    }

    /// The z-score at design point x.
    pub fn z_at(&self, x: &[f64]) -> f64 {
        match self.goal {
            Goal::Effort { z } => z,
            Goal::MinZ => x[self.z_index().expect("min-z has a z variable")],
        }
    }

    /// The time grid, s.
    pub fn times_s(&self) -> &[f64] {
        self.grid.times_s()
    }

    /// Number of grid points.
    pub fn n_points(&self) -> usize {
        self.grid.n_points()
    }

    /// Full control points of every spline DOF (DOF-major) from design variables.
    pub fn control_points(&self, x: &[f64]) -> Vec<f64> {
        let nd = self.n_spline_dofs();
        let mut ctrl = vec![0.0; nd * self.grid.n_ctrl()];
        self.zev
            .expand_dofs(&x[..nd * self.n_free_per_dof()], &mut ctrl);
        ctrl
    }

    /// Design-variable bounds: spline DOF within joint limits widened by 0.5 rad (control
    /// points may leave the range the curve keeps), z within `z_bounds`.
    pub fn variable_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let nf = self.n_free_per_dof();
        let mut lo = Vec::with_capacity(self.n_vars());
        let mut hi = Vec::with_capacity(self.n_vars());
        for &d in &self.spline_dofs {
            let (l, h) = match d {
                0 | 1 => (-1.5, 1.5),
                2 => (-2.0, 2.0),
                _ => self.model.joint_limits[d],
            };
            for _ in 0..nf {
                lo.push(l - 0.5);
                hi.push(h + 0.5);
            }
        }
        if self.z_index().is_some() {
            lo.push(self.z_bounds.0);
            hi.push(self.z_bounds.1);
        }
        (lo, hi)
    }

    /// An initial design point: the tracked postures where given, otherwise a generic squat
    /// start and upright end whose arms are solved in closed form to put the hands on their
    /// targets (in front of the knees: the collision circles make the side of the legs the
    /// hands start on a topological choice the optimiser cannot undo); z at `z0` for the
    /// minimum-z goal.
    pub fn initial_guess(&self, z0: f64) -> Vec<f64> {
        let phi = self.model.foot.flat_ankle_angle_rad;
        // A generic lift: squatting start, upright end (rad, model sign); arms set below.
        let start = [0.7, -0.6, -0.3, -1.5, 1.8, phi - 0.35];
        let end = [0.0, -0.4, -0.6, 0.0, 0.0, phi];
        self.initial_guess_from(
            reach_hand(&self.model, start, self.hand_targets[0]),
            reach_hand(&self.model, end, self.hand_targets[1]),
            z0,
        )
    }

    /// An initial design point from given start and end postures (six joints, rad; e.g.
    /// predicted by the posture predictor), the middle posture half-way, tracked postures
    /// taking precedence where given.
    pub fn initial_guess_from(&self, start: [f64; 6], end: [f64; 6], z0: f64) -> Vec<f64> {
        let mut key = [start, start, end];
        key[1] = std::array::from_fn(|j| 0.5 * (key[0][j] + key[2][j]));
        for (p, posture) in key.iter_mut().enumerate() {
            for (j, v) in posture.iter_mut().enumerate() {
                if let Some(target) = self.postures[p][j] {
                    *v = target;
                }
            }
        }
        let nf = self.n_free_per_dof();
        let mut x = Vec::with_capacity(self.n_vars());
        // Free numbers per DOF: start, interior …, end. Interior numbers follow the middle
        // posture on a quadratic through (0, start), (½, mid), (1, end).
        let free_for = |start: f64, mid: f64, end: f64| -> Vec<f64> {
            (0..nf)
                .map(|f| {
                    if f == 0 {
                        start
                    } else if f == nf - 1 {
                        end
                    } else {
                        let s = f as f64 / (nf - 1) as f64;
                        let a = 2.0 * start - 4.0 * mid + 2.0 * end;
                        let b = -3.0 * start + 4.0 * mid - end;
                        a * s * s + b * s + start
                    }
                })
                .collect()
        };
        match self.formulation {
            Parameterisation::Reduced => {
                for ((s, m), e) in key[0].iter().zip(&key[1]).zip(&key[2]) {
                    x.extend(free_for(*s, *m, *e));
                }
            }
            Parameterisation::Paper => {
                let full = |p: usize| {
                    let zero = [0.0; 6];
                    feet_fixed::full_state(&self.model, &key[p], &zero, &zero).q
                };
                let (s, m, e) = (full(0), full(1), full(2));
                for d in 0..NDOF {
                    x.extend(free_for(s[d], m[d], e[d]));
                }
            }
        }
        if self.z_index().is_some() {
            x.push(z0);
        }
        x
    }
}

/// Each limited joint's valid (anatomical flexion angle, flexion velocity) ranges, rad and
/// rad/s: the intersection of both directions' surfaces' ranges, velocities converted from each
/// surface's own convention.
pub fn valid_strength_ranges(db: &StrengthDb) -> [([f64; 2], [f64; 2]); 6] {
    std::array::from_fn(|k| {
        let joint = STRENGTH_JOINTS[k].1;
        let mut angle = [f64::NEG_INFINITY, f64::INFINITY];
        let mut velocity = [f64::NEG_INFINITY, f64::INFINITY];
        for positive in [true, false] {
            let e = db.entry(joint, positive);
            angle[0] = angle[0].max(e.angle_range_rad[0]);
            angle[1] = angle[1].min(e.angle_range_rad[1]);
            // surface velocity = s · flexion velocity, s = ±1.
            let s = e.surface_velocity(1.0);
            let [a, b] = e.velocity_range_rad_s.map(|v| v * s);
            velocity[0] = velocity[0].max(a.min(b));
            velocity[1] = velocity[1].min(a.max(b));
        }
        (angle, velocity)
    })
}

/// Build the problem for a task, loading its strength database.
pub fn problem_for_task(task: &Task, goal: Goal) -> Result<LiftProblem> {
    let model = Model::new(&task.subject)?;
    let db = load_strength(task)?;
    LiftProblem::new(task, model, db, goal)
}

/// The task's strength database: a built-in name, or a file relative to the task file
/// (see [`crate::strength::load_database`]).
pub fn load_strength(task: &Task) -> Result<StrengthDb> {
    crate::strength::load_database(
        &task.strength.database,
        task.base_dir.as_deref(),
        &format!("task {}", task.name),
    )
}
