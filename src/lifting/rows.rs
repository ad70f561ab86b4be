//! The constraint rows and the objective of the lifting optimisation at the grid points, in
//! plain values (any scalar): the per-point quantities ([`PointQuantities`]: torques, strength
//! limits, GRF, ZMP, hand, collision and floor distances, effort), the row layout and bounds,
//! and the independent recomputation of every row behind the feasibility verdict.

use super::problem::{
    Family, Goal, LiftProblem, BOX_LEG_CIRCLES, COLLISION_ROWS, FLOOR_ROWS, FLOOR_ROW_NAMES,
    FOOT_CONTACT_ROWS, MIN_VERTICAL_GRF_N, MIN_Z_EFFORT_WEIGHT, MTP_NORMALISING_RANGE_NM,
    STRENGTH_JOINTS, UNLIMITED_STRENGTH_Z,
};
use super::task::{box_rectangle, Parameterisation, POSTURE_JOINTS};
use crate::dynamics::feet_fixed::{self, NFREE};
use crate::dynamics::{body_motion, inverse_dynamics_of_motion, JointState, SegmentPose};
use crate::error::Result;
use crate::model::{Dof, Landmark, SegmentId, NDOF, NSEG};
use crate::motion::GridBasis;
use crate::strength::TorqueLimits;
use crate::Real;

/// Signed distance from point `p` to the axis-aligned rectangle of centre `c` and half sizes
/// `half`, m (negative inside; any scalar). Outside the rectangle it is continuously
/// differentiable (the corner regions join the edge regions with matching slopes), so it can
/// serve as a constraint row; inside, it is the larger of the two (negative) edge gaps.
pub fn rectangle_distance<T: Real>(c: [T; 2], half: [f64; 2], p: [T; 2]) -> T {
    let gz = (p[0] - c[0]).abs() - half[0];
    let gy = (p[1] - c[1]).abs() - half[1];
    match (gz.re() > 0.0, gy.re() > 0.0) {
        (true, true) => (gz * gz + gy * gy).sqrt(),
        (true, false) => gz,
        (false, true) => gy,
        (false, false) => {
            if gz.re() > gy.re() {
                gz
            } else {
                gy
            }
        }
    }
}

/// Everything the constraints and the objective need at one time point, over a scalar.
#[derive(Clone, Copy, Debug)]
pub struct PointQuantities<T> {
    /// The full 10-DOF state.
    pub state: JointState<T>,
    /// Joint torques with the GRF applied, N·m (body joints) and residuals (global DOF).
    pub tau: [T; NDOF],
    /// Lower and upper strength limit of the six limited joints, N·m.
    pub limits: [(T, T); 6],
    /// Whether any strength surface was evaluated outside its valid range.
    pub strength_out_of_range: bool,
    /// GRF, horizontal and vertical, N.
    pub grf: [T; 2],
    /// ZMP, forward position, m.
    pub zmp: T,
    /// Grip centre, `[z, y]`, m.
    pub hand: [T; 2],
    /// Squared hand distance to each collision circle minus the squared clearance, m².
    pub collision: [T; COLLISION_ROWS],
    /// Physical-sense rows (≥ 0 when met): floor, box-to-leg and box-to-foot clearance and
    /// landmark heights, m or m² (see [`FLOOR_ROWS`] for the order and units).
    pub floor: [T; FLOOR_ROWS],
    /// Heel, MTP and toe `[z, y]` (for the paper formulation's contact constraints), m.
    pub sole: [[T; 2]; 3],
    /// The effort integrand Σ (τ/(τ_U − τ_L))² + (τ_MTP / range)².
    pub effort: T,
}

/// The positional quantities of one time point (see [`PointQuantities`] for their meaning).
#[derive(Clone, Copy, Debug)]
pub(super) struct Geometry<T> {
    pub(super) hand: [T; 2],
    pub(super) collision: [T; COLLISION_ROWS],
    pub(super) floor: [T; FLOOR_ROWS],
    pub(super) sole: [[T; 2]; 3],
}

impl<T: Real> PointQuantities<T> {
    /// Strength ratio (τ − τ_L)/(τ_U − τ_L) of the k-th strength-limited joint: 0 at the lower
    /// limit, 1 at the upper one.
    pub fn strength_ratio(&self, k: usize) -> T {
        let (lo, hi) = self.limits[k];
        (self.tau[STRENGTH_JOINTS[k].0.index()] - lo) / (hi - lo)
    }
}

impl LiftProblem {
    /// The full 10-DOF state from the spline DOF values at one time (any scalar).
    pub(super) fn full_state<T: Real>(&self, q: &[T], qd: &[T], qdd: &[T]) -> JointState<T> {
        match self.formulation {
            Parameterisation::Reduced => {
                let f = |v: &[T]| -> [T; NFREE] { std::array::from_fn(|i| v[i]) };
                feet_fixed::full_state(&self.model, &f(q), &f(qd), &f(qdd))
            }
            Parameterisation::Paper => JointState {
                q: std::array::from_fn(|i| q[i]),
                qd: std::array::from_fn(|i| qd[i]),
                qdd: std::array::from_fn(|i| qdd[i]),
            },
        }
    }

    /// Strength limits of the k-th limited joint ([`STRENGTH_JOINTS`]) at its model angle
    /// `q_rad` and velocity `qd_rad_s` and strength z-score `z` (any scalar).
    pub(super) fn strength_limits<T: Real>(
        &self,
        k: usize,
        q_rad: T,
        qd_rad_s: T,
        z: T,
    ) -> TorqueLimits<T> {
        // A joint whose limit is not enforced: at a fixed z (see UNLIMITED_STRENGTH_Z).
        let z = if self.strength_mask[k] {
            z
        } else {
            T::from(UNLIMITED_STRENGTH_Z)
        };
        let (dof, joint) = STRENGTH_JOINTS[k];
        let anatomy = self.model.joint_anatomy(dof).expect("body joint");
        self.strength.limits(
            joint,
            &self.body,
            anatomy.flexion_angle(q_rad),
            anatomy.flexion_velocity(qd_rad_s),
            z,
        )
    }

    /// [`Self::strength_limits`] in f64 with the derivatives of (lower, upper) w.r.t. the model
    /// angle, the model velocity and z, written out by hand
    /// ([`StrengthDb::limits_with_gradient`](crate::strength::StrengthDb::limits_with_gradient)).
    /// Returns (lower, upper, ∂lower, ∂upper), N·m and N·m per rad, per rad/s, per unit z.
    pub(super) fn strength_limits_with_gradient(
        &self,
        k: usize,
        q_rad: f64,
        qd_rad_s: f64,
        z: f64,
    ) -> (f64, f64, [f64; 3], [f64; 3]) {
        let limited = self.strength_mask[k];
        let z = if limited { z } else { UNLIMITED_STRENGTH_Z };
        let (dof, joint) = STRENGTH_JOINTS[k];
        let anatomy = self.model.joint_anatomy(dof).expect("body joint");
        let lim = self.strength.limits_with_gradient(
            joint,
            &self.body,
            anatomy.flexion_angle(q_rad),
            anatomy.flexion_velocity(qd_rad_s),
            z,
        );
        // Flexion angle and velocity are the model's times ±1 (plus a constant); an unlimited
        // joint's limits do not depend on the solve's z.
        let sign = anatomy.flexion_velocity(1.0);
        let model = |d: [f64; 3]| [d[0] * sign, d[1] * sign, if limited { d[2] } else { 0.0 }];
        (lim.lower, lim.upper, model(lim.d_lower), model(lim.d_upper))
    }

    /// The positional rows of one time point (any scalar): grip centre, collision and floor
    /// distances, sole points (they depend on the joint angles only).
    pub(super) fn geometry<T: Real>(&self, poses: &[SegmentPose<T>; NSEG]) -> Geometry<T> {
        let zero = T::from(0.0);
        let model = &self.model;
        // Joint centres are the proximal ends of the next segments (already computed).
        let joint = |id: SegmentId| poses[id.index()].proximal;
        let landmark = |lm: &Landmark| poses[lm.segment.index()].position(lm.along_m, lm.perp_m);
        let hand = poses[SegmentId::Forearm.index()]
            .position(model.segment(SegmentId::Forearm).length_m, 0.0);
        // The collision circles' centres: the collision, box and landmark rows all use them
        // (computed once; the box's leg circles are five of them).
        let centres: [[T; 2]; COLLISION_ROWS] =
            std::array::from_fn(|i| landmark(&model.collision_circles[i].centre));
        let mut collision = [zero; COLLISION_ROWS];
        for ((c, circle), &p) in collision
            .iter_mut()
            .zip(&model.collision_circles)
            .zip(&centres)
        {
            let (dz, dy) = (hand[0] - p[0], hand[1] - p[1]);
            let clear = circle.radius_m + self.box_radius_m;
            *c = dz * dz + dy * dy - clear * clear;
        }
        let ankle = joint(SegmentId::HindFoot);
        let mtp = joint(SegmentId::ForeFoot);
        let foot_c = [(ankle[0] + mtp[0]) * 0.5, (ankle[1] + mtp[1]) * 0.5];
        let foot_r2 = ((ankle[0] - mtp[0]) * (ankle[0] - mtp[0])
            + (ankle[1] - mtp[1]) * (ankle[1] - mtp[1]))
            * 0.25;
        let (fz, fy) = (hand[0] - foot_c[0], hand[1] - foot_c[1]);
        // The box: a level rectangle centred forward on the hands, its bottom the grip height
        // below them.
        let (centre, half) = box_rectangle(
            hand,
            2.0 * self.box_radius_m,
            self.box_height_m,
            self.box_grip_height_m,
        );
        let mut floor = [zero; FLOOR_ROWS];
        floor[0] = hand[1] - self.box_grip_height_m;
        floor[1] = joint(SegmentId::Forearm)[1];
        floor[2] = joint(SegmentId::Shank)[1];
        floor[3] = fz * fz + fy * fy - foot_r2;
        let mut r = 4;
        let leg_circles = model.collision_circles[BOX_LEG_CIRCLES]
            .iter()
            .zip(centres[BOX_LEG_CIRCLES].iter().copied());
        let foot_circles = model
            .foot_circles
            .iter()
            .map(|circle| (circle, landmark(&circle.centre)));
        for (circle, p) in leg_circles.chain(foot_circles) {
            floor[r] = rectangle_distance(centre, half, p) - circle.radius_m;
            r += 1;
        }
        floor[r] = joint(SegmentId::Thigh)[1];
        floor[r + 1] = joint(SegmentId::UpperArm)[1];
        r += 2;
        for (circle, p) in model.collision_circles.iter().zip(&centres) {
            floor[r] = p[1] - circle.radius_m;
            r += 1;
        }
        debug_assert_eq!(r, FLOOR_ROWS);
        let sole = [
            landmark(&model.heel),
            mtp,
            poses[SegmentId::ForeFoot.index()]
                .position(model.segment(SegmentId::ForeFoot).length_m, 0.0),
        ];
        Geometry {
            hand,
            collision,
            floor,
            sole,
        }
    }

    /// Per-point quantities from the spline DOF values at one time (any scalar).
    pub fn point_quantities<T: Real>(
        &self,
        q: &[T],
        qd: &[T],
        qdd: &[T],
        z: T,
    ) -> PointQuantities<T> {
        let state = self.full_state(q, qd, qdd);
        let motion = body_motion(&self.model, &state);
        let id = inverse_dynamics_of_motion(&self.model, &motion, T::from(self.box_mass_kg));
        let zero = T::from(0.0);
        let mut limits = [(zero, zero); 6];
        let mut out = false;
        let mut effort = zero;
        for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
            let i = dof.index();
            let lim = self.strength_limits(k, state.q[i], state.qd[i], z);
            out |= lim.out_of_range;
            limits[k] = (lim.lower, lim.upper);
            let r = id.tau[i] / (lim.upper - lim.lower);
            effort += r * r;
        }
        let m = id.tau[Dof::Mtp.index()] * (1.0 / MTP_NORMALISING_RANGE_NM);
        effort += m * m;
        let g = self.geometry(&motion.poses());
        PointQuantities {
            state,
            tau: id.tau,
            limits,
            strength_out_of_range: out,
            grf: id.grf.force_n,
            zmp: id.grf.zmp_z_m,
            hand: g.hand,
            collision: g.collision,
            floor: g.floor,
            sole: g.sole,
            effort,
        }
    }

    /// Constraint rows of one grid point, in layout order, written into `out`.
    pub(super) fn point_rows<T: Real>(&self, p: &PointQuantities<T>, out: &mut [T]) {
        let mut r = 0;
        for &i in &self.angle_dofs {
            out[r] = p.state.q[i];
            r += 1;
        }
        for k in 0..STRENGTH_JOINTS.len() {
            out[r] = p.strength_ratio(k);
            r += 1;
        }
        out[r] = p.zmp;
        // In body weights, so the row is scaled like the others.
        out[r + 1] = p.grf[1] * (1.0 / self.body_weight_n());
        r += 2;
        for c in p.collision {
            out[r] = c;
            r += 1;
        }
        for f in p.floor {
            out[r] = f;
            r += 1;
        }
        if self.strength_ranges.is_some() {
            for (dof, _) in STRENGTH_JOINTS {
                let a = self.model.joint_anatomy(dof).expect("body joint");
                out[r] = a.flexion_angle(p.state.q[dof.index()]);
                out[r + 1] = a.flexion_velocity(p.state.qd[dof.index()]);
                r += 2;
            }
        }
        if self.formulation == Parameterisation::Paper {
            out[r] = p.sole[0][0] - self.sole_ground[0][0];
            out[r + 1] = p.sole[0][1];
            out[r + 2] = p.sole[1][0] - self.sole_ground[1][0];
            out[r + 3] = p.sole[1][1];
            out[r + 4] = p.sole[2][1];
        }
    }

    /// A short name of each per-point row, in layout order (for reports: e.g. "hip angle",
    /// "hip strength", "hand clear of the abdomen", "box clear of the knee").
    pub fn point_row_names(&self) -> Vec<String> {
        let mut n = Vec::with_capacity(self.rows_per_point);
        for &i in &self.angle_dofs {
            n.push(format!("{} angle", crate::model::Dof::ALL[i].name()));
        }
        for (dof, _) in STRENGTH_JOINTS {
            n.push(format!("{} strength", dof.name()));
        }
        n.push("zmp inside the feet".into());
        n.push("vertical grf".into());
        for c in &self.model.collision_circles {
            n.push(format!(
                "hand clear of the {}",
                c.centre.name.replace('_', " ")
            ));
        }
        n.extend(FLOOR_ROW_NAMES.iter().map(|s| s.to_string()));
        if self.strength_ranges.is_some() {
            for (dof, _) in STRENGTH_JOINTS {
                n.push(format!("{} angle in the strength data's range", dof.name()));
                n.push(format!(
                    "{} velocity in the strength data's range",
                    dof.name()
                ));
            }
        }
        if self.formulation == Parameterisation::Paper {
            for r in ["heel z", "heel y", "mtp z", "mtp y", "toe y"] {
                n.push(format!("foot contact {r}"));
            }
        }
        debug_assert_eq!(n.len(), self.rows_per_point);
        n
    }

    /// The family and bounds of each per-point row.
    pub(super) fn point_row_bounds(&self) -> Vec<(Family, f64, f64)> {
        let mut b = Vec::with_capacity(self.rows_per_point);
        for &i in &self.angle_dofs {
            let (lo, hi) = self.model.joint_limits[i];
            b.push((Family::JointAngle, lo, hi));
        }
        for limited in self.strength_mask {
            if limited {
                b.push((Family::Strength, 0.0, 1.0));
            } else {
                b.push((Family::Strength, f64::NEG_INFINITY, f64::INFINITY));
            }
        }
        b.push((Family::Zmp, self.sole_ground[0][0], self.sole_ground[2][0]));
        b.push((
            Family::VerticalGrf,
            MIN_VERTICAL_GRF_N / self.body_weight_n(),
            f64::INFINITY,
        ));
        for _ in 0..COLLISION_ROWS {
            b.push((Family::Collision, 0.0, f64::INFINITY));
        }
        for _ in 0..FLOOR_ROWS {
            b.push((Family::Floor, 0.0, f64::INFINITY));
        }
        if let Some(ranges) = &self.strength_ranges {
            for (angle, velocity) in ranges {
                b.push((Family::StrengthRange, angle[0], angle[1]));
                b.push((Family::StrengthRange, velocity[0], velocity[1]));
            }
        }
        if self.formulation == Parameterisation::Paper {
            let t = self.contact_tolerance_m;
            for _ in 0..FOOT_CONTACT_ROWS {
                b.push((Family::FootContact, -t, t));
            }
        }
        b
    }

    /// Family, lower and upper bound of every constraint row.
    pub fn row_bounds(&self) -> Vec<(Family, f64, f64)> {
        let mut b = Vec::with_capacity(self.n_cons);
        self.for_each_row_bound(&self.point_row_bounds(), |_, fam, lo, hi| {
            b.push((fam, lo, hi))
        });
        b
    }

    /// `f(row, family, lower, upper)` for every constraint row in order, the per-point rows'
    /// from `per_point` ([`Self::point_row_bounds`]): the rows' bounds without a list of them.
    pub(super) fn for_each_row_bound(
        &self,
        per_point: &[(Family, f64, f64)],
        mut f: impl FnMut(usize, Family, f64, f64),
    ) {
        let mut row = 0;
        for _ in 0..self.n_points() {
            for &(fam, lo, hi) in per_point {
                f(row, fam, lo, hi);
                row += 1;
            }
        }
        for t in self.hand_targets {
            for v in t {
                f(row, Family::HandPosition, v, v);
                row += 1;
            }
        }
        for &(_, _, target) in &self.posture_rows {
            f(
                row,
                Family::PostureTracking,
                target - self.tolerance_rad,
                target + self.tolerance_rad,
            );
            row += 1;
        }
    }

    /// The spline DOF of posture joint `j` (index in [`POSTURE_JOINTS`] order): j itself in the
    /// reduced formulation, its model DOF (3 + j) in the paper's.
    pub(super) fn posture_spline_dof(&self, j: usize) -> usize {
        match self.formulation {
            Parameterisation::Reduced => j,
            Parameterisation::Paper => POSTURE_JOINTS[j].index(),
        }
    }

    /// Values at grid point k of the spline DOF (q, q̇, q̈) from control points.
    pub(super) fn spline_values(
        &self,
        k: usize,
        ctrl: &[f64],
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) {
        self.grid.eval_dofs(k, ctrl, q, qd, qdd);
    }

    /// Per-point quantities at every grid point for design point x (values only).
    pub fn evaluate_points(&self, x: &[f64]) -> Vec<PointQuantities<f64>> {
        let ctrl = self.control_points(x);
        let z = self.z_at(x);
        let nd = self.n_spline_dofs();
        let (mut q, mut qd, mut qdd) = (vec![0.0; nd], vec![0.0; nd], vec![0.0; nd]);
        (0..self.n_points())
            .map(|k| {
                self.spline_values(k, &ctrl, &mut q, &mut qd, &mut qdd);
                self.point_quantities(&q, &qd, &qdd, z)
            })
            .collect()
    }

    /// Per-point quantities at arbitrary times (for output and the dense feasibility check).
    pub fn quantities_at(&self, x: &[f64], times: &[f64]) -> Result<Vec<PointQuantities<f64>>> {
        let grid = GridBasis::new(self.grid.n_ctrl(), self.duration_s, times)?;
        let ctrl = self.control_points(x);
        let z = self.z_at(x);
        let nd = self.n_spline_dofs();
        let (mut q, mut qd, mut qdd) = (vec![0.0; nd], vec![0.0; nd], vec![0.0; nd]);
        Ok((0..times.len())
            .map(|k| {
                grid.eval_dofs(k, &ctrl, &mut q, &mut qd, &mut qdd);
                self.point_quantities(&q, &qd, &qdd, z)
            })
            .collect())
    }

    pub(super) fn objective_of(&self, effort_integral: f64, z: f64) -> f64 {
        match self.goal {
            Goal::Effort { .. } => effort_integral,
            Goal::MinZ => z + MIN_Z_EFFORT_WEIGHT * effort_integral,
        }
    }

    /// The largest violation of each constraint family at per-point quantities `points` on
    /// the problem's grid, plus hand and posture rows, recomputed from scratch (no solver data).
    pub fn violations(&self, x: &[f64]) -> Vec<(Family, f64)> {
        let (_, values) = self.values(x);
        let per_point = self.point_row_bounds();
        let mut worst: Vec<(Family, f64)> = Family::ALL.iter().map(|f| (*f, 0.0)).collect();
        self.for_each_row_bound(&per_point, |i, fam, lo, hi| {
            let v = values[i];
            let viol = if v.is_nan() {
                f64::INFINITY
            } else {
                (lo - v).max(v - hi).max(0.0)
            };
            let slot = worst
                .iter_mut()
                .find(|(f, _)| *f == fam)
                .expect("family listed");
            slot.1 = slot.1.max(viol);
        });
        worst
    }

    /// Objective and every constraint row at x, in plain f64 (no derivatives): the cheap path
    /// for line-search trial points, and the recomputation behind [`Self::violations`].
    pub fn values(&self, x: &[f64]) -> (f64, Vec<f64>) {
        let mut values = vec![0.0; self.n_cons];
        let f = self.values_into(x, &mut values);
        (f, values)
    }

    /// [`Self::values`] into `out` (length n_cons, every entry written): the objective is
    /// returned. One grid point at a time, straight into `out`: nothing is allocated for the
    /// points or the rows.
    pub fn values_into(&self, x: &[f64], out: &mut [f64]) -> f64 {
        assert_eq!(out.len(), self.n_cons, "constraint values buffer length");
        let ctrl = self.control_points(x);
        let z = self.z_at(x);
        let nd = self.n_spline_dofs();
        let (mut q, mut qd, mut qdd) = ([0.0; NDOF], [0.0; NDOF], [0.0; NDOF]);
        let (q, qd, qdd) = (&mut q[..nd], &mut qd[..nd], &mut qdd[..nd]);
        let rpp = self.rows_per_point;
        let last = self.n_points() - 1;
        let hand_base = self.n_points() * rpp;
        let mut effort_integral = 0.0;
        for (k, w) in (0..self.n_points()).zip(&self.weights) {
            self.spline_values(k, &ctrl, q, qd, qdd);
            let p = self.point_quantities(q, qd, qdd, z);
            self.point_rows(&p, &mut out[k * rpp..(k + 1) * rpp]);
            effort_integral += w * p.effort;
            if k == 0 {
                out[hand_base..hand_base + 2].copy_from_slice(&p.hand);
            }
            if k == last {
                out[hand_base + 2..hand_base + 4].copy_from_slice(&p.hand);
            }
            for (r, &(pk, j, _)) in self.posture_rows.iter().enumerate() {
                if pk == k {
                    let d = self.posture_spline_dof(j);
                    out[hand_base + 4 + r] = p.state.q[self.spline_dofs[d]];
                }
            }
        }
        self.objective_of(effort_integral, self.z_at(x))
    }
}
