//! Exact first derivatives of the lifting optimisation's objective and constraints, the fast
//! path the solve uses.
//!
//! At every grid point the 10-DOF state and its tangents come from the generic feet-fixed
//! closed form on dense dual numbers ([`crate::dynamics::dual::Fwd`], three directions per
//! spline DOF, seeded in (q, q̇, q̈): 18 in the reduced formulation, 30 in the paper's); the
//! kinematics, inverse dynamics and ground reaction tangents come from the hand-derived
//! [`ChainTangents`] (values from the f64 code), and the positional rows from N-direction duals
//! built from the segment tangents. The derivatives are then chained through the B-spline basis
//! rows (the same at every evaluation, folded onto the free numbers once) to the design
//! variables. What makes it faster than the reference path (BENCHMARKS.md):
//! - hand-derived tangents, in place in a kept workspace: no dual arithmetic or large dual
//!   structs for the chain; the one-pass dual path (`SINGLE_PASS`, `HAND_TANGENTS` = false)
//!   and the earlier split into a q pass and a (q̇, q̈) pass remain for comparison;
//! - the chain through the basis knows which blocks each row depends on (positions: q alone)
//!   and runs fixed-size loops per number of free numbers;
//! - the strength surfaces depend on one joint's (angle, velocity) and z: they are evaluated
//!   once per point with three-direction duals, and the strength ratios and the effort are
//!   chained by hand (quotient rule) to the 3·nd + 1 directions;
//! - z is not a dual direction of the dynamics (nothing there depends on it);
//! - the Jacobian layout (columns of each point, the basis-row-to-free-number map, the offset
//!   of every row's entries) is built once per problem (`JacobianLayout`), and the
//!   evaluation writes into buffers kept from call to call: no allocation per point or call.
//!
//! [`super::reference`] keeps the first implementation (every output through duals over
//! every direction); tests/lifting.rs checks both against each other and against finite
//! differences.

use super::problem::{Goal, LiftProblem, MIN_Z_EFFORT_WEIGHT, MTP_NORMALISING_RANGE_NM};
use super::problem::{BOX_LEG_CIRCLES, COLLISION_ROWS, FLOOR_ROWS, STRENGTH_JOINTS};
use super::task::box_rectangle;
use super::task::Parameterisation;
use crate::dynamics::chain_tangents::ChainTangents;
use crate::dynamics::dual::Fwd;
use crate::dynamics::feet_fixed;
use crate::dynamics::{body_motion, inverse_dynamics_of_motion, BodyMotion, JointState};
use crate::model::{CollisionCircle, Dof, Landmark, SegmentId, NDOF};
use crate::motion::{GridBasis, ZeroEndVelocity};

/// Largest number of derivative directions per point: (q, q̇, q̈) of 10 DOF and z.
const MAX_NDER: usize = 3 * NDOF + 1;

/// Constraint values and Jacobian values at the last x (kept: its buffers are reused).
#[derive(Clone, Debug, Default)]
pub(super) struct Evaluation {
    pub(super) x: Vec<f64>,
    pub(super) objective: f64,
    pub(super) gradient: Vec<f64>,
    pub(super) cons: Vec<f64>,
    /// The Jacobian values at x when `jac_held` (else a buffer kept for the next evaluation
    /// into the cache: [`LiftProblem::jacobian_into`] writes straight into its caller's).
    pub(super) jac: Vec<f64>,
    pub(super) jac_held: bool,
    /// Derivatives of the effort's residuals at every grid point w.r.t. (q, q̇, q̈, z), point
    /// by point: `resid[(k·EFFORT_RESIDUALS + j)·nder..]` for residual j of point k (r_j =
    /// τ_j/(τU,j − τL,j) of the six limited joints, then τ_MTP/range), when `resid_held`. Kept
    /// by every full evaluation of an effort problem (and of a minimum-z problem once asked for
    /// its Gauss–Newton matrix), so that the matrix at x is assembled from them when asked,
    /// without evaluating again.
    pub(super) resid: Vec<f64>,
    pub(super) resid_held: bool,
    /// The effort's Gauss–Newton matrix 2·Σ_k w_k·Σ_j ∇r_kj·∇r_kjᵀ at x (dense n × n,
    /// row-major) when `gn_held` (see [`LiftProblem::gauss_newton_into`]).
    pub(super) gn: Vec<f64>,
    pub(super) gn_held: bool,
}

/// Where the Jacobian entries of one grid point's rows go, and how its basis row maps to them.
#[derive(Clone, Debug)]
pub(super) struct PointLayout {
    /// Free numbers per spline DOF this point depends on.
    count: usize,
    /// The grid row's basis values and 1st and 2nd time derivatives folded onto the point's
    /// free numbers (the zero-end-velocity map copies one free number into two control points
    /// at each end): ∂(q, q̇, q̈)/∂(free number f) of any spline DOF, f in `0..count`.
    basis: Vec<[f64; 3]>,
    /// The same, transposed (values, 1st, 2nd derivatives) and padded with zeros, when the
    /// point has at most four free numbers per DOF (always, for the cubic basis: a row spans
    /// four control points): the chain then runs a fixed-size loop per count.
    basis_t: Option<[[f64; 4]; 3]>,
    /// Design-variable index of each local column: DOF-major free numbers, then z.
    cols: Vec<usize>,
    /// Offset in the Jacobian values of this point's first per-point row.
    offset: usize,
    /// For each local column j, the end of the run of consecutive design-variable columns
    /// that holds it (`cols[j..run_end[j]]` ascend by one): the Gauss–Newton assembly adds a
    /// run as one slice.
    run_end: Vec<usize>,
}

/// The sparsity of the Jacobian, built once per problem: per-point columns and offsets, the
/// offsets of the hand and posture rows, and the number of entries.
#[derive(Clone, Debug)]
pub(super) struct JacobianLayout {
    /// Whether z is a design variable (the layout depends on the goal).
    has_z: bool,
    points: Vec<PointLayout>,
    /// Offsets of the four hand rows (start z, y; end z, y).
    hand_offsets: [usize; 4],
    /// Offset of each posture row.
    posture_offsets: Vec<usize>,
    nnz: usize,
}

impl JacobianLayout {
    /// The layout of a problem with `nd` spline DOF on `grid`, `rows_per_point` rows per grid
    /// point, posture rows at grid points `posture_points`, and z a variable at `z_index`.
    pub(super) fn new(
        grid: &GridBasis,
        zev: &ZeroEndVelocity,
        nd: usize,
        rows_per_point: usize,
        posture_points: &[usize],
        z_index: Option<usize>,
    ) -> Self {
        let nf = zev.n_free();
        let mut offset = 0;
        let points: Vec<PointLayout> = (0..grid.n_points())
            .map(|k| {
                let r = grid.row(k).range();
                let f_lo = zev.free_index(r.start);
                let f_hi = zev.free_index(r.end - 1);
                let count = f_hi - f_lo + 1;
                let row = grid.row(k);
                let mut basis = vec![[0.0; 3]; count];
                for (a, i) in r.enumerate() {
                    let b = &mut basis[zev.free_index(i) - f_lo];
                    b[0] += row.values[a];
                    b[1] += row.d1[a];
                    b[2] += row.d2[a];
                }
                let mut cols = Vec::with_capacity(nd * count + 1);
                for d in 0..nd {
                    cols.extend((f_lo..=f_hi).map(|f| d * nf + f));
                }
                cols.extend(z_index);
                let basis_t = (count <= 4).then(|| {
                    std::array::from_fn(|o| {
                        std::array::from_fn(|f| if f < count { basis[f][o] } else { 0.0 })
                    })
                });
                let mut run_end = vec![cols.len(); cols.len()];
                for j in (0..cols.len().saturating_sub(1)).rev() {
                    if cols[j + 1] != cols[j] + 1 {
                        run_end[j] = j + 1;
                    } else {
                        run_end[j] = run_end[j + 1];
                    }
                }
                let p = PointLayout {
                    count,
                    basis_t,
                    basis,
                    cols,
                    offset,
                    run_end,
                };
                offset += rows_per_point * p.cols.len();
                p
            })
            .collect();
        let last = points.len() - 1;
        let mut hand_offsets = [0; 4];
        for (h, k) in [0, 0, last, last].into_iter().enumerate() {
            hand_offsets[h] = offset;
            offset += points[k].cols.len();
        }
        let posture_offsets = posture_points
            .iter()
            .map(|&k| {
                let o = offset;
                offset += points[k].cols.len();
                o
            })
            .collect();
        JacobianLayout {
            has_z: z_index.is_some(),
            points,
            hand_offsets,
            posture_offsets,
            nnz: offset,
        }
    }

    /// The design-variable columns of each grid point's entries, in point order: with the rows
    /// per point and the posture rows' points, all that [`Self::structure`] depends on.
    pub(super) fn point_columns(&self) -> impl ExactSizeIterator<Item = &[usize]> + '_ {
        self.points.iter().map(|p| &p.cols[..])
    }

    /// Number of Jacobian entries.
    pub(super) fn nnz(&self) -> usize {
        self.nnz
    }

    /// The (row, column) of every entry, in the order of the values.
    pub(super) fn structure(
        &self,
        rows_per_point: usize,
        posture_points: &[usize],
    ) -> Vec<(usize, usize)> {
        let mut s = Vec::with_capacity(self.nnz);
        let mut row = 0;
        for p in &self.points {
            for _ in 0..rows_per_point {
                s.extend(p.cols.iter().map(|&c| (row, c)));
                row += 1;
            }
        }
        let last = self.points.len() - 1;
        for k in [0, 0, last, last]
            .into_iter()
            .chain(posture_points.iter().copied())
        {
            s.extend(self.points[k].cols.iter().map(|&c| (row, c)));
            row += 1;
        }
        s
    }
}

/// Scratch of the derivative evaluation, kept between calls.
#[derive(Clone, Debug, Default)]
pub(super) struct Workspace {
    ctrl: Vec<f64>,
    /// Values of every output of the current point: the per-point rows, the effort, hand z, y.
    values: Vec<f64>,
    /// Derivatives of output o w.r.t. (q, q̇, q̈, z): `grads[o * nder..(o + 1) * nder]`.
    grads: Vec<f64>,
    /// Derivatives of the intermediate quantities: torques of the six limited joints and the
    /// MTP, then q and q̇ of the six limited joints (same layout as `grads`).
    aux: Vec<f64>,
    /// One chained row (local columns).
    buf: Vec<f64>,
    /// Which blocks of (q, q̇, q̈) each output of a point depends on (per-point rows, effort,
    /// hand z, y), for the chain through the basis.
    kinds: Vec<Depends>,
    /// Hand-derived chain tangents of the reduced (6 DOF) and paper (10 DOF) formulations.
    tangents6: Option<Box<ChainTangents<6, 18>>>,
    tangents10: Option<Box<ChainTangents<10, 30>>>,
    /// Whether the full evaluations of a minimum-z problem keep the effort's residuals'
    /// derivatives too (set by its first [`LiftProblem::gauss_newton_into`]; the solver asks
    /// for the matrix of effort problems only, whose evaluations always keep them).
    min_z_resid: bool,
}

/// Residuals per grid point in the effort (six strength-limited joints and the MTP).
const EFFORT_RESIDUALS: usize = 7;

/// What a per-point output depends on: its derivative blocks that can be nonzero.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Depends {
    /// q, q̇ and q̈ (and z).
    All,
    /// q alone (positions, angles).
    Q,
    /// q̇ alone (the flexion velocities).
    Qd,
}

/// Where a formulation's chain tangents live in the [`Workspace`], and how its 10-DOF state
/// tangents are seeded.
trait TangentSlot<const N: usize, const A: usize> {
    fn slot(ws: &mut Workspace) -> &mut Option<Box<ChainTangents<N, A>>>;
    /// A new workspace with the state tangents that are the same at every point written.
    fn new_tangents() -> Box<ChainTangents<N, A>>;
    /// The 10-DOF state, and the state tangents that vary from point to point in closed form.
    fn state_and_tangents(
        problem: &LiftProblem,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        tan: &mut ChainTangents<N, A>,
    ) -> JointState<f64>;
}
impl TangentSlot<6, 18> for Workspace {
    fn slot(ws: &mut Workspace) -> &mut Option<Box<ChainTangents<6, 18>>> {
        &mut ws.tangents6
    }
    fn new_tangents() -> Box<ChainTangents<6, 18>> {
        let mut t = Box::new(ChainTangents::new());
        feet_fixed::seed_constant_tangents(&mut t.dq, &mut t.dqd, &mut t.dqdd);
        t
    }
    fn state_and_tangents(
        problem: &LiftProblem,
        q: &[f64; 6],
        qd: &[f64; 6],
        qdd: &[f64; 6],
        tan: &mut ChainTangents<6, 18>,
    ) -> JointState<f64> {
        // The reduced formulation: the feet-fixed closed form and its tangents (the leg's
        // sines and cosines once for both).
        let ChainTangents { dq, dqd, dqdd, .. } = tan;
        feet_fixed::full_state_and_tangents(&problem.model, q, qd, qdd, dq, dqd, dqdd)
    }
}
impl TangentSlot<10, 30> for Workspace {
    fn slot(ws: &mut Workspace) -> &mut Option<Box<ChainTangents<10, 30>>> {
        &mut ws.tangents10
    }
    fn new_tangents() -> Box<ChainTangents<10, 30>> {
        // The paper formulation: the spline DOF are the 10 DOF.
        let mut t = Box::new(ChainTangents::new());
        t.seed_identity();
        t
    }
    fn state_and_tangents(
        problem: &LiftProblem,
        q: &[f64; 10],
        qd: &[f64; 10],
        qdd: &[f64; 10],
        _: &mut ChainTangents<10, 30>,
    ) -> JointState<f64> {
        // The identity tangents are seeded once (`new_tangents`).
        problem.full_state(q, qd, qdd)
    }
}

/// Intermediate quantities tracked per point (see [`Workspace::aux`]).
const AUX_TAU: usize = 0;
const AUX_Q: usize = 7;
const AUX_QD: usize = 13;
const N_AUX: usize = 19;

/// Whether q̇ and q̈ share one dual pass of 2·N directions (else one pass each; the two
/// measured within noise of each other on 2026-12-15, the shared pass slightly ahead).
const MERGED_VELOCITY_PASS: bool = true;

/// Whether one dual pass of 3·N directions (q, q̇, q̈ together) replaces the q pass and the
/// q̇/q̈ pass (values and sines computed once; positions then carry 3·N tangents, not N).
const SINGLE_PASS: bool = true;

/// Whether the kinematics and inverse dynamics take the hand-derived tangents
/// ([`ChainTangents`]) instead of a dual pass (the dual passes remain for comparison and as
/// the check: tests/lifting.rs).
const HAND_TANGENTS: bool = true;

/// Whether the 10-DOF state's tangents come from the generic feet-fixed closed form on
/// 3·N-direction duals (the earlier path, kept for comparison) instead of its hand-derived
/// tangents ([`feet_fixed::state_tangents`]; the paper formulation's are the identity).
const STATE_DUALS: bool = false;

/// Whether the strength surfaces' derivatives come from three-direction duals of the generic
/// code (the earlier path, kept for comparison) instead of their hand-derived form
/// ([`crate::strength::StrengthDb::limits_with_gradient`]).
const STRENGTH_DUALS: bool = false;

/// Which inputs a dual pass seeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Seed {
    /// q: directions 0..N.
    Q,
    /// q̇: directions 0..N.
    Qd,
    /// q̈: directions 0..N.
    Qdd,
    /// q̇ then q̈: directions 0..2·N.
    QdQdd,
    /// q, q̇ then q̈: directions 0..3·N.
    All,
}

/// Where a pass writes: the outputs' values and derivatives, and the aux quantities'.
struct Sinks<'a> {
    nder: usize,
    values: &'a mut [f64],
    grads: &'a mut [f64],
    aux: &'a mut [f64],
    aux_vals: &'a mut [f64; N_AUX],
}

impl Sinks<'_> {
    /// The outputs' values and derivatives, the aux quantities' derivatives and values.
    fn parts(&mut self) -> (&mut [f64], &mut [f64], &mut [f64], &mut [f64; N_AUX]) {
        (self.values, self.grads, self.aux, self.aux_vals)
    }
}

/// Row offsets inside one grid point's rows (layout of [`LiftProblem::point_rows`]).
struct RowOffsets {
    strength: usize,
    zmp: usize,
    grf: usize,
    collision: usize,
    floor: usize,
    range: Option<usize>,
    sole: Option<usize>,
}

impl LiftProblem {
    /// The spline DOF (index into the N of a pass) of the k-th strength-limited joint: its q,
    /// q̇ and q̈ are directions `j`, N + `j`, 2N + `j`.
    #[inline]
    fn strength_spline_dof(&self, k: usize) -> usize {
        let i = STRENGTH_JOINTS[k].0.index();
        match self.formulation {
            Parameterisation::Reduced => i - feet_fixed::FIRST_FREE,
            Parameterisation::Paper => i,
        }
    }

    fn row_offsets(&self) -> RowOffsets {
        let strength = self.angle_dofs.len();
        let zmp = strength + STRENGTH_JOINTS.len();
        let collision = zmp + 2;
        let floor = collision + 7;
        let after_floor = floor + FLOOR_ROWS;
        let range = self.strength_ranges.is_some().then_some(after_floor);
        let sole = (self.formulation == Parameterisation::Paper)
            .then_some(after_floor + if range.is_some() { 12 } else { 0 });
        RowOffsets {
            strength,
            zmp,
            grf: zmp + 1,
            collision,
            floor,
            range,
            sole,
        }
    }

    /// The layout for the current goal (the stored one unless the goal changed since).
    pub(super) fn layout_is_current(&self) -> bool {
        self.layout.has_z == self.z_index().is_some()
    }

    /// Grid points of the posture rows, in row order.
    pub(super) fn posture_points(&self) -> Vec<usize> {
        self.posture_rows.iter().map(|&(k, _, _)| k).collect()
    }

    /// Rebuild the Jacobian layout (after a change of goal).
    pub(super) fn build_layout(&self) -> JacobianLayout {
        JacobianLayout::new(
            &self.grid,
            &self.zev,
            self.n_spline_dofs(),
            self.rows_per_point,
            &self.posture_points(),
            self.z_index(),
        )
    }

    /// The Jacobian's (row, column) entries.
    pub(super) fn structure(&self) -> Vec<(usize, usize)> {
        let postures = self.posture_points();
        if self.layout_is_current() {
            self.layout.structure(self.rows_per_point, &postures)
        } else {
            self.build_layout()
                .structure(self.rows_per_point, &postures)
        }
    }

    /// Full evaluation with exact derivatives at x (cached; the objective, gradient and
    /// constraint values are then in the cache, the Jacobian values too unless an earlier
    /// [`Self::jacobian_into`] at the same x wrote them elsewhere).
    pub(super) fn evaluate(&mut self, x: &[f64]) {
        if self.cache.as_ref().is_some_and(|c| c.x == x) {
            return;
        }
        self.evaluate_to(x, None);
    }

    /// The Jacobian values at x into `out` (structure order), from the cache when it holds
    /// them, else by a full evaluation that writes them into `out` directly (no copy of the
    /// cache's, ≈ 240 kB on the study tasks) and caches the rest.
    pub(super) fn jacobian_into(&mut self, x: &[f64], out: &mut [f64]) {
        if let Some(c) = self.cache.as_ref().filter(|c| c.x == x && c.jac_held) {
            out.copy_from_slice(&c.jac);
            return;
        }
        self.evaluate_to(x, Some(out));
    }

    /// The effort's Gauss–Newton matrix G = 2·Σ_k w_k·Σ_j ∇r_kj·∇r_kjᵀ at x (residuals
    /// r = τ/(τU − τL) of the six limited joints and τ_MTP/range at every grid point, w_k the
    /// quadrature weights) into `out` (dense n × n, row-major), in the effort's units per
    /// variable². Assembled (≈ 3.5·ncols² products per residual and grid point) from the
    /// residuals' derivatives that the full evaluation at x kept, so a solver that asks for it
    /// after the derivatives at the same x costs no second evaluation; held by the cache until
    /// the next evaluation.
    pub(super) fn gauss_newton_into(&mut self, x: &[f64], out: &mut [f64]) {
        if !self
            .cache
            .as_ref()
            .is_some_and(|c| c.x == x && c.resid_held)
        {
            self.workspace.min_z_resid = true;
            self.evaluate_to(x, None);
        }
        let mut c = self.cache.take().expect("evaluated");
        if !c.gn_held {
            let mut buf = std::mem::take(&mut self.workspace.buf);
            match self.formulation {
                Parameterisation::Reduced => self.assemble_gauss_newton::<6>(&mut c, &mut buf),
                Parameterisation::Paper => self.assemble_gauss_newton::<10>(&mut c, &mut buf),
            }
            self.workspace.buf = buf;
            c.gn_held = true;
        }
        out.copy_from_slice(&c.gn);
        self.cache = Some(c);
    }

    /// The Gauss–Newton matrix of [`Self::gauss_newton_into`] into `eval.gn` from the
    /// residuals' derivatives in `eval.resid`: at each grid point, each residual's derivatives
    /// chained to the point's columns, 2w·(∇r)(∇r)ᵀ added to the upper triangle (the columns
    /// ascend, so every product sits at (min, max)), points and residuals in order; then
    /// mirrored. `buf`: scratch.
    fn assemble_gauss_newton<const N: usize>(&self, eval: &mut Evaluation, buf: &mut Vec<f64>) {
        let nder = 3 * N + 1;
        let n = eval.x.len();
        eval.gn.clear();
        eval.gn.resize(n * n, 0.0);
        const R: usize = EFFORT_RESIDUALS;
        for (k, p) in self.layout.points.iter().enumerate() {
            let w = self.weights[k];
            let m = p.cols.len();
            // The point's residuals chained to its columns: residual r in `buf[r·m..]`.
            buf.resize(R * m, 0.0);
            for (r, out) in buf.chunks_exact_mut(m).enumerate() {
                let o = (k * R + r) * nder;
                self.chain::<N>(p, &eval.resid[o..o + nder], out);
            }
            let g: [&[f64]; R] = std::array::from_fn(|r| &buf[r * m..(r + 1) * m]);
            for (i, &ci) in p.cols.iter().enumerate() {
                let s: [f64; R] = std::array::from_fn(|r| 2.0 * w * g[r][i]);
                let row = &mut eval.gn[ci * n..(ci + 1) * n];
                // Columns i.. in runs of consecutive design variables, each entry taking the
                // residuals' products in order (the sums of adding one residual's matrix
                // after the other, bit for bit).
                let mut j = i;
                while j < m {
                    let end = p.run_end[j];
                    let c0 = p.cols[j];
                    for (t, e) in row[c0..c0 + (end - j)].iter_mut().enumerate() {
                        let mut acc = *e;
                        for r in 0..R {
                            acc += s[r] * g[r][j + t];
                        }
                        *e = acc;
                    }
                    j = end;
                }
            }
        }
        for i in 0..n {
            for j in 0..i {
                eval.gn[i * n + j] = eval.gn[j * n + i];
            }
        }
    }

    /// A full evaluation at x into the cache, the Jacobian values into `jac` (or the cache's
    /// own buffer when `None`).
    fn evaluate_to(&mut self, x: &[f64], jac: Option<&mut [f64]>) {
        self.evaluations += 1;
        if !self.layout_is_current() {
            self.layout = self.build_layout();
        }
        let mut eval = self.cache.take().unwrap_or_default();
        let mut ws = std::mem::take(&mut self.workspace);
        let mut own = std::mem::take(&mut eval.jac);
        let held = jac.is_none();
        let out = match jac {
            Some(j) => j,
            None => {
                // Every entry is written by the evaluation: no zeroing (a 300 kB memset per
                // evaluation on the study tasks).
                own.resize(self.layout.nnz(), 0.0);
                &mut own[..]
            }
        };
        assert_eq!(
            out.len(),
            self.layout.nnz(),
            "Jacobian values buffer length"
        );
        match self.formulation {
            Parameterisation::Reduced => {
                self.evaluate_into::<6, 12, 18>(x, &mut ws, &mut eval, out)
            }
            Parameterisation::Paper => self.evaluate_into::<10, 20, 30>(x, &mut ws, &mut eval, out),
        }
        eval.jac = own;
        eval.jac_held = held;
        self.workspace = ws;
        self.cache = Some(eval);
    }

    /// The evaluation at x into `eval`, N = number of spline DOF.
    fn evaluate_into<const N: usize, const W: usize, const A: usize>(
        &self,
        x: &[f64],
        ws: &mut Workspace,
        eval: &mut Evaluation,
        jac: &mut [f64],
    ) where
        Workspace: TangentSlot<N, A>,
    {
        let nd = N;
        debug_assert_eq!(nd, self.n_spline_dofs());
        let nder = 3 * nd + 1;
        let rpp = self.rows_per_point;
        let n_out = rpp + 3;
        let layout = &self.layout;
        let z = self.z_at(x);
        ws.ctrl.resize(nd * self.grid.n_ctrl(), 0.0);
        self.zev
            .expand_dofs(&x[..nd * self.n_free_per_dof()], &mut ws.ctrl);
        ws.values.resize(n_out, 0.0);
        // Zeroed when their size changes; between points only the entries an output can have
        // are rewritten (see `point_derivatives`).
        for (buf, len) in [(&mut ws.grads, n_out * nder), (&mut ws.aux, N_AUX * nder)] {
            if buf.len() != len {
                buf.clear();
                buf.resize(len, 0.0);
            }
        }
        eval.x.clear();
        eval.x.extend_from_slice(x);
        eval.gradient.clear();
        eval.gradient.resize(x.len(), 0.0);
        // The Gauss–Newton matrix is assembled when asked, from the residuals' derivatives
        // kept here (`gauss_newton_into`).
        eval.gn_held = false;
        let per_point = EFFORT_RESIDUALS * nder;
        let keep_resid = matches!(self.goal, Goal::Effort { .. }) || ws.min_z_resid;
        eval.resid_held = keep_resid;
        eval.resid.resize(
            if keep_resid {
                self.n_points() * per_point
            } else {
                0
            },
            0.0,
        );
        // Every constraint value and Jacobian entry is written below: no zeroing.
        eval.cons.resize(self.n_cons, 0.0);
        let offsets = self.row_offsets();
        self.output_kinds(&offsets, &mut ws.kinds);
        let mut tangents = <Workspace as TangentSlot<N, A>>::slot(ws)
            .take()
            .unwrap_or_else(<Workspace as TangentSlot<N, A>>::new_tangents);
        let mut effort_integral = 0.0;
        let (mut q, mut qd, mut qdd) = ([0.0; N], [0.0; N], [0.0; N]);
        let last = self.n_points() - 1;
        for k in 0..self.n_points() {
            self.grid.eval_dofs(k, &ws.ctrl, &mut q, &mut qd, &mut qdd);
            let resid = eval.resid.get_mut(k * per_point..(k + 1) * per_point);
            self.point_derivatives::<N, W, A>(&q, &qd, &qdd, z, &offsets, ws, &mut tangents, resid);
            let p = &layout.points[k];
            let ncols = p.cols.len();
            // Objective (effort is output rpp).
            let w = self.weights[k];
            effort_integral += w * ws.values[rpp];
            ws.buf.resize(ncols, 0.0);
            self.chain::<N>(p, &ws.grads[rpp * nder..(rpp + 1) * nder], &mut ws.buf);
            for (c, g) in p.cols.iter().zip(&ws.buf) {
                eval.gradient[*c] += w * g;
            }
            eval.cons[k * rpp..(k + 1) * rpp].copy_from_slice(&ws.values[..rpp]);
            self.chain_rows::<N>(
                p,
                &ws.kinds[..rpp],
                &ws.grads[..rpp * nder],
                &mut jac[p.offset..p.offset + rpp * ncols],
            );
            let hand_base = self.n_points() * rpp;
            for (h, hk) in [0, 0, last, last].into_iter().enumerate() {
                if hk == k {
                    let out = rpp + 1 + h % 2;
                    eval.cons[hand_base + h] = ws.values[out];
                    let o = layout.hand_offsets[h];
                    self.chain_kind::<N>(
                        p,
                        Depends::Q,
                        &ws.grads[out * nder..(out + 1) * nder],
                        &mut jac[o..o + ncols],
                    );
                }
            }
            for (r, &(pk, j, _)) in self.posture_rows.iter().enumerate() {
                if pk == k {
                    let d = self.posture_spline_dof(j);
                    eval.cons[hand_base + 4 + r] = q[d];
                    let mut g = [0.0; MAX_NDER];
                    g[d] = 1.0;
                    let o = layout.posture_offsets[r];
                    self.chain_kind::<N>(p, Depends::Q, &g[..nder], &mut jac[o..o + ncols]);
                }
            }
        }
        *<Workspace as TangentSlot<N, A>>::slot(ws) = Some(tangents);
        eval.objective = self.objective_of(effort_integral, z);
        if let Goal::MinZ = self.goal {
            for g in eval.gradient.iter_mut() {
                *g *= MIN_Z_EFFORT_WEIGHT;
            }
            eval.gradient[self.z_index().expect("min-z")] += 1.0;
        }
    }

    /// Values and derivatives w.r.t. (q, q̇, q̈, z) of every output of one grid point into
    /// `ws.values` and `ws.grads` (layout of [`Workspace`]), the effort's residuals' derivatives
    /// into `resid` if given (layout of one point's [`Evaluation::resid`]). N = spline DOF,
    /// W = 2·N.
    #[allow(clippy::too_many_arguments)]
    fn point_derivatives<const N: usize, const W: usize, const A: usize>(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        z: f64,
        offsets: &RowOffsets,
        ws: &mut Workspace,
        tangents: &mut ChainTangents<N, A>,
        mut resid: Option<&mut [f64]>,
    ) where
        Workspace: TangentSlot<N, A>,
    {
        let nd = N;
        let nder = 3 * nd + 1;
        let rpp = self.rows_per_point;
        let Workspace {
            values, grads, aux, ..
        } = ws;
        // The hand-derived pass rewrites, at every point, every derivative entry `chain_kind`
        // reads (an output's z entry, when it does not depend on z, is never written and stays
        // zero); the dual passes write only the blocks they seed.
        if !HAND_TANGENTS {
            grads.fill(0.0);
            aux.fill(0.0);
        }
        // Values of the aux quantities (from the q pass).
        let mut aux_vals = [0.0; N_AUX];
        let mut sinks = Sinks {
            nder,
            values,
            grads,
            aux,
            aux_vals: &mut aux_vals,
        };
        // One pass of 3·N directions; or (split) a q pass of N directions, then q̇ and q̈
        // together, 2·N directions written contiguously after the q block.
        if HAND_TANGENTS {
            self.tangent_pass::<N, A>(q, qd, qdd, offsets, &mut sinks, tangents);
        } else if SINGLE_PASS {
            self.pass::<N, A>(q, qd, qdd, Seed::All, offsets, &mut sinks);
        } else if MERGED_VELOCITY_PASS {
            self.pass::<N, N>(q, qd, qdd, Seed::Q, offsets, &mut sinks);
            self.pass::<N, W>(q, qd, qdd, Seed::QdQdd, offsets, &mut sinks);
        } else {
            self.pass::<N, N>(q, qd, qdd, Seed::Q, offsets, &mut sinks);
            self.pass::<N, N>(q, qd, qdd, Seed::Qd, offsets, &mut sinks);
            self.pass::<N, N>(q, qd, qdd, Seed::Qdd, offsets, &mut sinks);
        }
        let (values, grads, aux, aux_vals) = sinks.parts();
        let aux_vals = *aux_vals;
        // Strength ratios and the effort: the surfaces by three-direction duals in (model
        // angle, model velocity, z) of each joint, chained by hand to the nder directions.
        type D3 = Fwd<3>;
        let zi = 3 * nd;
        let value = |_: &[f64], s: usize| aux_vals[s];
        let mut effort = 0.0;
        let mut d_effort = [0.0; MAX_NDER];
        for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
            let tau = value(aux, AUX_TAU + k);
            let (q_k, qd_k) = (value(aux, AUX_Q + k), value(aux, AUX_QD + k));
            let (lo, hi, dlo, dhi) = if STRENGTH_DUALS {
                let lim = self.strength_limits(
                    k,
                    D3::variable(q_k, 0),
                    D3::variable(qd_k, 1),
                    D3::variable(z, 2),
                );
                (lim.lower.re, lim.upper.re, lim.lower.eps, lim.upper.eps)
            } else {
                self.strength_limits_with_gradient(k, q_k, qd_k, z)
            };
            let range = hi - lo;
            let ratio = (tau - lo) / (hi - lo);
            let r = tau / (hi - lo);
            effort += r * r;
            let o = offsets.strength + k;
            values[o] = ratio;
            let gt = AUX_TAU + k;
            // ∂ratio = (∂τ − ∂lo − ratio·∂range)/range, ∂(r²) = 2r(∂τ − r·∂range)/range, with
            // ∂lo and ∂range through the joint's (q, q̇): the coefficients once, no division
            // per direction.
            let inv = 1.0 / range;
            let (k_q, k_qd) = (dhi[0] - dlo[0], dhi[1] - dlo[1]);
            let (g_q, g_qd) = ((dlo[0] + ratio * k_q) * inv, (dlo[1] + ratio * k_qd) * inv);
            let e_tau = 2.0 * r * inv;
            let (e_q, e_qd) = (e_tau * r * k_q, e_tau * r * k_qd);
            // The joint's q and q̇ are spline DOF: their tangents are the unit vectors of
            // directions `jq` and N + `jq`, so the products with them are ±0 everywhere
            // else (the same sums as with their whole tangent rows, to the sign of a zero).
            let jq = self.strength_spline_dof(k);
            // The torque's tangents: in place in the chain tangents on the hand-derived path
            // (no copy into `aux`), else the dual pass's `aux` row.
            let t_row: &[f64] = if HAND_TANGENTS {
                &tangents.tau[dof.index()][..zi]
            } else {
                &aux[gt * nder..gt * nder + zi]
            };
            let g_row = &mut grads[o * nder..o * nder + zi];
            let (e_jq, e_jqd) = (d_effort[jq], d_effort[N + jq]);
            for j in 0..zi {
                let d_tau = t_row[j];
                g_row[j] = d_tau * inv;
                d_effort[j] += e_tau * d_tau;
            }
            g_row[jq] = t_row[jq] * inv - g_q;
            g_row[N + jq] = t_row[N + jq] * inv - g_qd;
            d_effort[jq] = e_jq + (e_tau * t_row[jq] - e_q);
            d_effort[N + jq] = e_jqd + (e_tau * t_row[N + jq] - e_qd);
            let d_range_z = dhi[2] - dlo[2];
            grads[o * nder + zi] = (-dlo[2] - ratio * d_range_z) / range;
            d_effort[zi] += 2.0 * r * (-r * d_range_z) / range;
            if let Some(resid) = resid.as_deref_mut() {
                // ∂r = (∂τ − r·∂range)/range (the Gauss–Newton matrix's residuals).
                let dr = &mut resid[k * nder..(k + 1) * nder];
                for (d, &t) in dr[..zi].iter_mut().zip(t_row) {
                    *d = t * inv;
                }
                dr[jq] = (t_row[jq] - r * k_q) * inv;
                dr[N + jq] = (t_row[N + jq] - r * k_qd) * inv;
                dr[zi] = -r * d_range_z * inv;
            }
        }
        let scale = 1.0 / MTP_NORMALISING_RANGE_NM;
        let m = value(aux, AUX_TAU + 6) * scale;
        effort += m * m;
        let mtp_row: &[f64] = if HAND_TANGENTS {
            &tangents.tau[Dof::Mtp.index()][..zi]
        } else {
            &aux[(AUX_TAU + 6) * nder..(AUX_TAU + 6) * nder + zi]
        };
        for j in 0..zi {
            d_effort[j] += 2.0 * m * scale * mtp_row[j];
        }
        if let Some(resid) = resid {
            let dr = &mut resid[6 * nder..7 * nder];
            for (d, &t) in dr[..zi].iter_mut().zip(mtp_row) {
                *d = t * scale;
            }
            dr[zi] = 0.0;
        }
        values[rpp] = effort;
        grads[rpp * nder..(rpp + 1) * nder].copy_from_slice(&d_effort[..nder]);
    }

    /// One dual-number pass of the generic per-point code with M directions seeded as `seed`
    /// says; records this pass's derivatives (and, in the q pass, the values) of every output.
    fn pass<const N: usize, const M: usize>(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        seed: Seed,
        offsets: &RowOffsets,
        sinks: &mut Sinks<'_>,
    ) {
        type D<const M: usize> = Fwd<M>;
        let lift = |v: &[f64; N], at: Option<usize>| -> [D<M>; N] {
            std::array::from_fn(|j| match at {
                Some(base) => D::<M>::variable(v[j], base + j),
                None => D::<M>::constant(v[j]),
            })
        };
        let (dq, dqd, dqdd) = match seed {
            Seed::Q => (lift(q, Some(0)), lift(qd, None), lift(qdd, None)),
            Seed::Qd => (lift(q, None), lift(qd, Some(0)), lift(qdd, None)),
            Seed::Qdd => (lift(q, None), lift(qd, None), lift(qdd, Some(0))),
            Seed::QdQdd => (lift(q, None), lift(qd, Some(0)), lift(qdd, Some(N))),
            Seed::All => (lift(q, Some(0)), lift(qd, Some(N)), lift(qdd, Some(2 * N))),
        };
        // Where this pass's directions go in a gradient of 3·N + 1.
        let base = match seed {
            Seed::Q | Seed::All => 0,
            Seed::Qd | Seed::QdQdd => N,
            Seed::Qdd => 2 * N,
        };
        let first = seed == Seed::Q || seed == Seed::All;
        let state = self.full_state(&dq, &dqd, &dqdd);
        let motion = body_motion(&self.model, &state);
        let id = inverse_dynamics_of_motion(&self.model, &motion, D::<M>::from(self.box_mass_kg));
        let nder = sinks.nder;
        let put = |dst: &mut [f64], vals: Option<&mut [f64]>, o: usize, v: &D<M>| {
            if let Some(vals) = vals {
                vals[o] = v.re;
            }
            dst[o * nder + base..o * nder + base + M].copy_from_slice(&v.eps);
        };
        let (values, grads, aux, aux_vals) = sinks.parts();
        macro_rules! row {
            ($o:expr, $v:expr) => {
                put(grads, first.then_some(&mut values[..]), $o, &$v)
            };
        }
        macro_rules! track {
            ($o:expr, $v:expr) => {
                put(aux, first.then_some(&mut aux_vals[..]), $o, &$v)
            };
        }
        let rpp = self.rows_per_point;
        for (r, &i) in self.angle_dofs.iter().enumerate() {
            row!(r, state.q[i]);
        }
        row!(offsets.zmp, id.grf.zmp_z_m);
        // In body weights, so the row is scaled like the others.
        row!(
            offsets.grf,
            id.grf.force_n[1] * (1.0 / self.body_weight_n())
        );
        for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
            let i = dof.index();
            track!(AUX_TAU + k, id.tau[i]);
            track!(AUX_Q + k, state.q[i]);
            track!(AUX_QD + k, state.qd[i]);
        }
        track!(AUX_TAU + 6, id.tau[Dof::Mtp.index()]);
        if let Some(r0) = offsets.range {
            for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
                let a = self.model.joint_anatomy(*dof).expect("body joint");
                row!(r0 + 2 * k, a.flexion_angle(state.q[dof.index()]));
                row!(r0 + 2 * k + 1, a.flexion_velocity(state.qd[dof.index()]));
            }
        }
        if first {
            // Positions depend on q only: the positional rows need the q pass alone.
            let g = self.geometry(&motion.poses());
            for (c, v) in g.collision.iter().enumerate() {
                row!(offsets.collision + c, *v);
            }
            for (f, v) in g.floor.iter().enumerate() {
                row!(offsets.floor + f, *v);
            }
            row!(rpp + 1, g.hand[0]);
            row!(rpp + 2, g.hand[1]);
            if let Some(s0) = offsets.sole {
                row!(s0, g.sole[0][0] - self.sole_ground[0][0]);
                row!(s0 + 1, g.sole[0][1]);
                row!(s0 + 2, g.sole[1][0] - self.sole_ground[1][0]);
                row!(s0 + 3, g.sole[1][1]);
                row!(s0 + 4, g.sole[2][1]);
            }
        }
    }

    /// Which derivative blocks each output of a point can have nonzero (layout of
    /// [`Self::point_rows`], then the effort and hand z, y).
    fn output_kinds(&self, offsets: &RowOffsets, kinds: &mut Vec<Depends>) {
        let rpp = self.rows_per_point;
        kinds.clear();
        kinds.resize(rpp + 3, Depends::All);
        // Joint angles, collision and physical-sense rows, hand and sole points: positions.
        for k in &mut kinds[..offsets.strength] {
            *k = Depends::Q;
        }
        for k in &mut kinds[offsets.collision..offsets.floor + FLOOR_ROWS] {
            *k = Depends::Q;
        }
        if let Some(r0) = offsets.range {
            for j in 0..STRENGTH_JOINTS.len() {
                kinds[r0 + 2 * j] = Depends::Q;
                kinds[r0 + 2 * j + 1] = Depends::Qd;
            }
        }
        if let Some(s0) = offsets.sole {
            for k in &mut kinds[s0..s0 + 5] {
                *k = Depends::Q;
            }
        }
        kinds[rpp + 1] = Depends::Q;
        kinds[rpp + 2] = Depends::Q;
    }

    /// The outputs of one point from the hand-derived chain tangents: the 10-DOF state and
    /// its tangents by the generic code on 3·N-direction duals (the feet-fixed closed form, or
    /// the identity), the values by the f64 code, the kinematics and inverse-dynamics tangents
    /// by [`ChainTangents`] (in place, no dual arithmetic), and the positional rows on
    /// N-direction duals built from the segment tangents (positions depend on q alone).
    fn tangent_pass<const N: usize, const A: usize>(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        offsets: &RowOffsets,
        sinks: &mut Sinks<'_>,
        tan: &mut ChainTangents<N, A>,
    ) where
        Workspace: TangentSlot<N, A>,
    {
        let state = if STATE_DUALS {
            let lift = |v: &[f64; N], base: usize| -> [Fwd<A>; N] {
                std::array::from_fn(|j| Fwd::<A>::variable(v[j], base + j))
            };
            let ds = self.full_state(&lift(q, 0), &lift(qd, N), &lift(qdd, 2 * N));
            for i in 0..NDOF {
                tan.dq[i] = ds.q[i].eps;
                tan.dqd[i] = ds.qd[i].eps;
                tan.dqdd[i] = ds.qdd[i].eps;
            }
            self.full_state(q, qd, qdd)
        } else {
            <Workspace as TangentSlot<N, A>>::state_and_tangents(self, q, qd, qdd, tan)
        };
        let motion = body_motion(&self.model, &state);
        let id = inverse_dynamics_of_motion(&self.model, &motion, self.box_mass_kg);
        tan.compute(&self.model, &motion, &id, self.box_mass_kg);
        let nder = sinks.nder;
        let (values, grads, _, aux_vals) = sinks.parts();
        let put = |dst: &mut [f64], vals: &mut [f64], o: usize, v: f64, d: &[f64; A]| {
            put_row(dst, vals, nder, o, v, d)
        };
        for (r, &i) in self.angle_dofs.iter().enumerate() {
            put(grads, values, r, state.q[i], &tan.dq[i]);
        }
        put(grads, values, offsets.zmp, id.grf.zmp_z_m, &tan.zmp);
        // In body weights, so the row is scaled like the others.
        let per_weight = 1.0 / self.body_weight_n();
        let d_grf: [f64; A] = tan.grf[1].map(|x| x * per_weight);
        put(
            grads,
            values,
            offsets.grf,
            id.grf.force_n[1] * per_weight,
            &d_grf,
        );
        for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
            let i = dof.index();
            // The torques' tangents stay in `tan.tau` (the strength chain reads them there);
            // the q and q̇ tangents are unit vectors (the chain knows where their one is):
            // only the values are kept.
            aux_vals[AUX_TAU + k] = id.tau[i];
            aux_vals[AUX_Q + k] = state.q[i];
            aux_vals[AUX_QD + k] = state.qd[i];
        }
        aux_vals[AUX_TAU + 6] = id.tau[Dof::Mtp.index()];
        if let Some(r0) = offsets.range {
            for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
                let a = self.model.joint_anatomy(*dof).expect("body joint");
                let i = dof.index();
                // Flexion angle and velocity are affine in q and q̇: (q − q₀)·sign, q̇·sign.
                let sign = a.flexion_velocity(1.0);
                let d_angle: [f64; A] = tan.dq[i].map(|x| x * sign);
                let d_velocity: [f64; A] = tan.dqd[i].map(|x| x * sign);
                put(
                    grads,
                    values,
                    r0 + 2 * k,
                    a.flexion_angle(state.q[i]),
                    &d_angle,
                );
                put(
                    grads,
                    values,
                    r0 + 2 * k + 1,
                    a.flexion_velocity(state.qd[i]),
                    &d_velocity,
                );
            }
        }
        self.positional_rows(&motion, tan, offsets, nder, grads, values);
    }

    /// The positional rows (collision, floor, box, hand, sole) of one point: values by the
    /// f64 geometry, derivatives (q block, the first N entries of each row) in closed form
    /// from the segment tangents. A landmark at offset r from its segment's proximal joint
    /// moves as ∂p = ∂p₀ + r⊥·∂ψ (r⊥ = [r_y, −r_z]); each row is then chained by hand
    /// (squares, the box's distance). Every operation is the one the N-direction duals of
    /// [`Self::geometry`] perform on the derivative parts, in their order (no values
    /// recomputed, no temporaries), so the derivatives are theirs bit for bit
    /// (`positional_rows_equal_the_dual_geometry_bit_for_bit`).
    fn positional_rows<const N: usize, const A: usize>(
        &self,
        motion: &BodyMotion<f64>,
        tan: &ChainTangents<N, A>,
        offsets: &RowOffsets,
        nder: usize,
        grads: &mut [f64],
        values: &mut [f64],
    ) {
        type Tan<const N: usize> = [[f64; N]; 2];
        let model = &self.model;
        let g = self.geometry(&motion.poses());
        let joint = |sid: SegmentId| -> Tan<N> {
            let dp = tan.proximal_position(sid);
            std::array::from_fn(|x| std::array::from_fn(|i| dp[x][i]))
        };
        // In the operations of `SegmentPose::position` on duals (∂sin ψ = cos ψ·∂ψ, ∂cos ψ =
        // −sin ψ·∂ψ), so the derivatives equal the generic path's bit for bit.
        let point = |sid: SegmentId, along: f64, perp: f64| -> Tan<N> {
            let (s, c) = motion.segments[sid.index()].sin_cos_psi;
            let (dp, dpsi) = (tan.proximal_position(sid), tan.psi(sid));
            let mut out = [[0.0; N]; 2];
            for i in 0..N {
                let (ds, dc) = (c * dpsi[i], -(s * dpsi[i]));
                out[0][i] = dp[0][i] + (ds * along + dc * perp);
                out[1][i] = dp[1][i] + (dc * along - ds * perp);
            }
            out
        };
        let landmark = |lm: &Landmark| point(lm.segment, lm.along_m, lm.perp_m);
        let mut row = |o: usize, v: f64, d: &[f64; N]| put_row(grads, values, nder, o, v, d);
        let fa = SegmentId::Forearm;
        let d_hand = point(fa, model.segment(fa).length_m, 0.0);
        let hand = g.hand;
        let d_centres: [Tan<N>; COLLISION_ROWS] =
            std::array::from_fn(|i| landmark(&model.collision_circles[i].centre));
        // The same centres' values as `geometry` computes.
        let centre_value =
            |lm: &Landmark| motion.segments[lm.segment.index()].position(lm.along_m, lm.perp_m);
        for (c, circle) in model.collision_circles.iter().enumerate() {
            let p = centre_value(&circle.centre);
            let (dz, dy) = (hand[0] - p[0], hand[1] - p[1]);
            let dc = &d_centres[c];
            // ∂(x²) = 2·x·∂x, as the dual product ∂x·x + ∂x·x rounds.
            let d: [f64; N] = std::array::from_fn(|i| {
                let (ddz, ddy) = (d_hand[0][i] - dc[0][i], d_hand[1][i] - dc[1][i]);
                2.0 * (ddz * dz) + 2.0 * (ddy * dy)
            });
            row(offsets.collision + c, g.collision[c], &d);
        }
        let fl = offsets.floor;
        row(fl, g.floor[0], &d_hand[1]);
        row(fl + 1, g.floor[1], &joint(SegmentId::Forearm)[1]);
        row(fl + 2, g.floor[2], &joint(SegmentId::Shank)[1]);
        // Hand inside the foot's circle: (h − (a + m)/2)² − |a − m|²/4.
        let (ankle, mtp) = (
            motion.segment(SegmentId::HindFoot).proximal.p,
            motion.segment(SegmentId::ForeFoot).proximal.p,
        );
        let (d_ankle, d_mtp) = (joint(SegmentId::HindFoot), joint(SegmentId::ForeFoot));
        let f = [
            hand[0] - (ankle[0] + mtp[0]) * 0.5,
            hand[1] - (ankle[1] + mtp[1]) * 0.5,
        ];
        let am = [ankle[0] - mtp[0], ankle[1] - mtp[1]];
        let d_foot: [f64; N] = std::array::from_fn(|i| {
            let df = |x: usize| d_hand[x][i] - (d_ankle[x][i] + d_mtp[x][i]) * 0.5;
            let dam = |x: usize| d_ankle[x][i] - d_mtp[x][i];
            let d_r2 = (2.0 * (dam(0) * am[0]) + 2.0 * (dam(1) * am[1])) * 0.25;
            (2.0 * (df(0) * f[0]) + 2.0 * (df(1) * f[1])) - d_r2
        });
        row(fl + 3, g.floor[3], &d_foot);
        // The box's distance to the leg circles and the foot circles (its centre moves with
        // the hands).
        let (centre, half) = box_rectangle(
            hand,
            2.0 * self.box_radius_m,
            self.box_height_m,
            self.box_grip_height_m,
        );
        let mut r = 4;
        let leg_circles = model.collision_circles[BOX_LEG_CIRCLES]
            .iter()
            .zip(&d_centres[BOX_LEG_CIRCLES]);
        let foot_circles: [(&CollisionCircle, Tan<N>); 3] = std::array::from_fn(|i| {
            (
                &model.foot_circles[i],
                landmark(&model.foot_circles[i].centre),
            )
        });
        for (circle, dp) in leg_circles.chain(foot_circles.iter().map(|(c, d)| (*c, d))) {
            let p = centre_value(&circle.centre);
            let d = rectangle_distance_tangent(centre, half, p, &d_hand, dp);
            row(fl + r, g.floor[r], &d);
            r += 1;
        }
        row(fl + r, g.floor[r], &joint(SegmentId::Thigh)[1]);
        row(fl + r + 1, g.floor[r + 1], &joint(SegmentId::UpperArm)[1]);
        r += 2;
        for dc in &d_centres {
            row(fl + r, g.floor[r], &dc[1]);
            r += 1;
        }
        debug_assert_eq!(r, FLOOR_ROWS);
        let rpp = self.rows_per_point;
        row(rpp + 1, hand[0], &d_hand[0]);
        row(rpp + 2, hand[1], &d_hand[1]);
        if let Some(s0) = offsets.sole {
            let ff = SegmentId::ForeFoot;
            let d_heel = landmark(&model.heel);
            let d_tip = point(ff, model.segment(ff).length_m, 0.0);
            row(s0, g.sole[0][0] - self.sole_ground[0][0], &d_heel[0]);
            row(s0 + 1, g.sole[0][1], &d_heel[1]);
            row(s0 + 2, g.sole[1][0] - self.sole_ground[1][0], &d_mtp[0]);
            row(s0 + 3, g.sole[1][1], &d_mtp[1]);
            row(s0 + 4, g.sole[2][1], &d_tip[1]);
        }
    }

    /// [`Self::chain`] for an output that depends on the `kind` blocks alone (the others are
    /// zero, or stale and not read): one product per entry instead of three.
    #[inline]
    fn chain_kind<const N: usize>(
        &self,
        p: &PointLayout,
        kind: Depends,
        grad: &[f64],
        out: &mut [f64],
    ) {
        let count = p.count;
        match (&p.basis_t, count) {
            (Some(bt), 4) => chain_fixed::<N, 4>(bt, kind, grad, out),
            (Some(bt), 3) => chain_fixed::<N, 3>(bt, kind, grad, out),
            (Some(bt), 2) => chain_fixed::<N, 2>(bt, kind, grad, out),
            _ => {
                let (gq, rest) = grad.split_at(N);
                let (gqd, rest) = rest.split_at(N);
                let gqdd = &rest[..N];
                for d in 0..N {
                    let dst = &mut out[d * count..(d + 1) * count];
                    let (a, b, c) = (gq[d], gqd[d], gqdd[d]);
                    for (o, w) in dst.iter_mut().zip(&p.basis) {
                        *o = match kind {
                            Depends::All => a * w[0] + b * w[1] + c * w[2],
                            Depends::Q => a * w[0],
                            Depends::Qd => b * w[1],
                        };
                    }
                }
            }
        }
        if self.layout.has_z {
            out[N * count] = grad[3 * N];
        }
    }

    /// [`Self::chain_kind`] for the consecutive rows of one point (`kinds[r]`, derivatives
    /// `grads[r·nder..]`, Jacobian entries `out[r·ncols..]`), choosing the fixed-size loop once
    /// per point instead of once per row.
    fn chain_rows<const N: usize>(
        &self,
        p: &PointLayout,
        kinds: &[Depends],
        grads: &[f64],
        out: &mut [f64],
    ) {
        let nder = 3 * N + 1;
        let ncols = p.cols.len();
        let has_z = self.layout.has_z;
        let rows = kinds
            .iter()
            .zip(grads.chunks_exact(nder))
            .zip(out.chunks_exact_mut(ncols));
        macro_rules! fixed {
            ($c:literal, $bt:expr) => {
                for ((&kind, grad), out) in rows {
                    chain_fixed::<N, $c>($bt, kind, grad, out);
                    if has_z {
                        out[N * $c] = grad[3 * N];
                    }
                }
            };
        }
        match (&p.basis_t, p.count) {
            (Some(bt), 4) => fixed!(4, bt),
            (Some(bt), 3) => fixed!(3, bt),
            (Some(bt), 2) => fixed!(2, bt),
            _ => {
                for ((&kind, grad), out) in rows {
                    self.chain_kind::<N>(p, kind, grad, out);
                }
            }
        }
    }

    /// Chain the derivatives of a per-point value w.r.t. (q, q̇, q̈) of the spline DOF and z
    /// (`grad`, length 3·nd + 1) through the folded basis row of its grid point (`p`) to the
    /// point's local columns (`out`, overwritten).
    #[inline]
    fn chain<const N: usize>(&self, p: &PointLayout, grad: &[f64], out: &mut [f64]) {
        self.chain_kind::<N>(p, Depends::All, grad, out)
    }
}

/// Output `o`'s value `v` into `vals` and its derivatives `d` into the first M entries of its
/// row of `dst` (rows of `nder`): a copy of known length, no call to memcpy.
#[inline(always)]
fn put_row<const M: usize>(
    dst: &mut [f64],
    vals: &mut [f64],
    nder: usize,
    o: usize,
    v: f64,
    d: &[f64; M],
) {
    vals[o] = v;
    let row: &mut [f64; M] = (&mut dst[o * nder..o * nder + M])
        .try_into()
        .expect("a row holds M entries");
    *row = *d;
}

/// [`LiftProblem::chain_kind`] for a point with `C` free numbers per DOF (`bt`: the basis
/// transposed, zero-padded to four), the z column excluded.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn chain_fixed<const N: usize, const C: usize>(
    bt: &[[f64; 4]; 3],
    kind: Depends,
    grad: &[f64],
    out: &mut [f64],
) {
    let gq: &[f64] = &grad[..N];
    let gqd: &[f64] = &grad[N..2 * N];
    let gqdd: &[f64] = &grad[2 * N..3 * N];
    let out = &mut out[..N * C];
    let (b0, b1, b2) = (&bt[0], &bt[1], &bt[2]);
    match kind {
        Depends::All => {
            for d in 0..N {
                let (a, b, c) = (gq[d], gqd[d], gqdd[d]);
                for f in 0..C {
                    out[C * d + f] = a * b0[f] + b * b1[f] + c * b2[f];
                }
            }
        }
        Depends::Q => {
            for d in 0..N {
                let a = gq[d];
                for f in 0..C {
                    out[C * d + f] = a * b0[f];
                }
            }
        }
        Depends::Qd => {
            for d in 0..N {
                let b = gqd[d];
                for f in 0..C {
                    out[C * d + f] = b * b1[f];
                }
            }
        }
    }
}

/// ∂/∂(directions) of [`super::rows::rectangle_distance`] (the box centred at `c`, half sizes
/// `half`, point `p`) from the tangents of the centre (`dc`) and the point (`dp`), in the same
/// cases as the distance (|x|' = ±1 by the sign bit) and in the operations of the dual numbers
/// (the same derivatives bit for bit).
#[inline]
fn rectangle_distance_tangent<const N: usize>(
    c: [f64; 2],
    half: [f64; 2],
    p: [f64; 2],
    dc: &[[f64; N]; 2],
    dp: &[[f64; N]; 2],
) -> [f64; N] {
    let (ez, ey) = (p[0] - c[0], p[1] - c[1]);
    let (gz, gy) = (ez.abs() - half[0], ey.abs() - half[1]);
    let sign = |e: f64| if e.is_sign_positive() { 1.0 } else { -1.0 };
    let (sz, sy) = (sign(ez), sign(ey));
    let dgz = |i: usize| sz * (dp[0][i] - dc[0][i]);
    let dgy = |i: usize| sy * (dp[1][i] - dc[1][i]);
    match (gz > 0.0, gy > 0.0) {
        (true, true) => {
            // The dual sqrt's chain factor √v·(1/v)·½.
            let v = gz * gz + gy * gy;
            let f1 = v.sqrt() * v.recip() * 0.5;
            std::array::from_fn(|i| (2.0 * (dgz(i) * gz) + 2.0 * (dgy(i) * gy)) * f1)
        }
        (true, false) => std::array::from_fn(dgz),
        (false, true) => std::array::from_fn(dgy),
        (false, false) => {
            if gz > gy {
                std::array::from_fn(dgz)
            } else {
                std::array::from_fn(dgy)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::SegmentPose;
    use crate::lifting::formulation::problem_for_task;
    use crate::lifting::Task;
    use crate::model::NSEG;

    /// The positional rows of one point by the generic geometry on N-direction duals built
    /// from the segment tangents (the path before the closed form): rows (offset, value,
    /// derivatives).
    fn dual_rows<const N: usize, const A: usize>(
        p: &LiftProblem,
        motion: &BodyMotion<f64>,
        tan: &ChainTangents<N, A>,
        offsets: &RowOffsets,
    ) -> Vec<(usize, f64, [f64; N])> {
        let poses: [SegmentPose<Fwd<N>>; NSEG] = std::array::from_fn(|k| {
            let sid = SegmentId::ALL[k];
            let (s, c) = motion.segments[k].sin_cos_psi;
            let (dpsi, dp) = (tan.psi(sid), tan.proximal_position(sid));
            let pr = motion.segments[k].proximal.p;
            SegmentPose {
                sin_cos_psi: (
                    Fwd {
                        re: s,
                        eps: std::array::from_fn(|i| c * dpsi[i]),
                    },
                    Fwd {
                        re: c,
                        eps: std::array::from_fn(|i| -(s * dpsi[i])),
                    },
                ),
                proximal: std::array::from_fn(|x| Fwd {
                    re: pr[x],
                    eps: std::array::from_fn(|i| dp[x][i]),
                }),
            }
        });
        let g = p.geometry(&poses);
        let mut rows = Vec::new();
        for (c, v) in g.collision.iter().enumerate() {
            rows.push((offsets.collision + c, v.re, v.eps));
        }
        for (f, v) in g.floor.iter().enumerate() {
            rows.push((offsets.floor + f, v.re, v.eps));
        }
        let rpp = p.rows_per_point;
        rows.push((rpp + 1, g.hand[0].re, g.hand[0].eps));
        rows.push((rpp + 2, g.hand[1].re, g.hand[1].eps));
        if let Some(s0) = offsets.sole {
            let sole = [
                g.sole[0][0] - p.sole_ground[0][0],
                g.sole[0][1],
                g.sole[1][0] - p.sole_ground[1][0],
                g.sole[1][1],
                g.sole[2][1],
            ];
            for (r, v) in sole.iter().enumerate() {
                rows.push((s0 + r, v.re, v.eps));
            }
        }
        rows
    }

    fn check<const N: usize, const A: usize>(p: &LiftProblem, x: &[f64])
    where
        Workspace: TangentSlot<N, A>,
    {
        let nder = 3 * N + 1;
        let n_out = p.rows_per_point + 3;
        let offsets = p.row_offsets();
        let mut ctrl = vec![0.0; N * p.grid.n_ctrl()];
        p.zev.expand_dofs(&x[..N * p.n_free_per_dof()], &mut ctrl);
        let mut tan = <Workspace as TangentSlot<N, A>>::new_tangents();
        let (mut q, mut qd, mut qdd) = ([0.0; N], [0.0; N], [0.0; N]);
        let mut compared = 0;
        for k in 0..p.n_points() {
            p.grid.eval_dofs(k, &ctrl, &mut q, &mut qd, &mut qdd);
            let state =
                <Workspace as TangentSlot<N, A>>::state_and_tangents(p, &q, &qd, &qdd, &mut tan);
            let motion = body_motion(&p.model, &state);
            let id = inverse_dynamics_of_motion(&p.model, &motion, p.box_mass_kg);
            tan.compute(&p.model, &motion, &id, p.box_mass_kg);
            let (mut values, mut grads) = (vec![f64::NAN; n_out], vec![f64::NAN; n_out * nder]);
            p.positional_rows(&motion, &tan, &offsets, nder, &mut grads, &mut values);
            for (o, v, d) in dual_rows(p, &motion, &tan, &offsets) {
                assert_eq!(values[o].to_bits(), v.to_bits(), "point {k} row {o} value");
                for i in 0..N {
                    assert_eq!(
                        grads[o * nder + i].to_bits(),
                        d[i].to_bits(),
                        "point {k} row {o} direction {i}: {} vs {}",
                        grads[o * nder + i],
                        d[i]
                    );
                }
                compared += 1;
            }
        }
        let sole_rows = if offsets.sole.is_some() { 5 } else { 0 };
        let rows = COLLISION_ROWS + FLOOR_ROWS + 2 + sole_rows;
        assert_eq!(compared, rows * p.n_points(), "rows compared");
    }

    /// The Gauss–Newton matrix assembled when asked (blocked by runs of consecutive columns,
    /// the residuals of a point together) equals, bit for bit, the plain sum that adds each
    /// residual's 2w·(∇r)(∇r)ᵀ entry by entry, point after point (the assembly inside the
    /// evaluation before), with all columns of a point consecutive (5 control points) and not
    /// (9: four free numbers of six per DOF), with and without the z column; asked after the
    /// derivatives at the same x, it costs no evaluation.
    #[test]
    fn the_blocked_gauss_newton_assembly_equals_the_plain_sum_bit_for_bit() {
        use crate::solver::{Nlp, Request};
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        for control_points in [5, 9] {
            for goal in [Goal::Effort { z: 0.5 }, Goal::MinZ] {
                let mut task = Task::from_file(&path).expect("example task");
                task.optimisation.control_points = control_points;
                let mut p = problem_for_task(&task, goal).expect("problem");
                let mut x = p.initial_guess(0.5);
                for (i, v) in x.iter_mut().enumerate() {
                    *v += 0.03 * ((i as f64) * 1.3).sin();
                }
                let n = x.len();
                let nnz = p.shared_jacobian_structure().len();
                let (mut g, mut j) = (vec![0.0; n], vec![0.0; nnz]);
                p.evaluate_all(
                    &x,
                    Request::default().gradient(&mut g).jacobian_values(&mut j),
                );
                assert_eq!(p.evaluations, 1);
                let mut gn = vec![f64::NAN; n * n];
                p.gauss_newton_into(&x, &mut gn);
                // An effort problem's evaluation kept the residuals; a minimum-z problem's
                // keeps them from its first request on.
                let first = if goal == Goal::MinZ { 2 } else { 1 };
                assert_eq!(p.evaluations, first, "assembled from the kept residuals");
                if goal == Goal::MinZ {
                    x[0] += 1e-9;
                    p.evaluate_all(
                        &x,
                        Request::default().gradient(&mut g).jacobian_values(&mut j),
                    );
                    p.gauss_newton_into(&x, &mut gn);
                    assert_eq!(p.evaluations, 3, "kept from the first request on");
                }
                let eval = p.cache.as_ref().expect("cached");
                let nder = 3 * p.n_spline_dofs() + 1;
                let mut plain = vec![0.0; n * n];
                let mut buf = Vec::new();
                let mut split = false;
                for (k, pl) in p.layout.points.iter().enumerate() {
                    split |= pl.run_end[0] < pl.cols.len();
                    let w = p.weights[k];
                    buf.resize(pl.cols.len(), 0.0);
                    for r in 0..EFFORT_RESIDUALS {
                        let o = (k * EFFORT_RESIDUALS + r) * nder;
                        let d = &eval.resid[o..o + nder];
                        match p.formulation {
                            Parameterisation::Reduced => p.chain::<6>(pl, d, &mut buf),
                            Parameterisation::Paper => p.chain::<10>(pl, d, &mut buf),
                        }
                        for (i, (&ci, &gi)) in pl.cols.iter().zip(&buf).enumerate() {
                            let s = 2.0 * w * gi;
                            for (&cj, &gj) in pl.cols[i..].iter().zip(&buf[i..]) {
                                plain[ci * n + cj] += s * gj;
                            }
                        }
                    }
                }
                for a in 0..n {
                    for b in 0..a {
                        plain[a * n + b] = plain[b * n + a];
                    }
                }
                assert_eq!(split, control_points == 9, "runs of columns split");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&gn), bits(&plain), "{control_points} {goal:?}");
                assert!(plain.iter().any(|v| *v != 0.0));
                // A fresh problem asked for it first (one evaluation, into its own cache).
                let mut fresh = problem_for_task(&task, goal).expect("problem");
                let mut again = vec![f64::NAN; n * n];
                fresh.gauss_newton_into(&x, &mut again);
                assert_eq!(fresh.evaluations, 1);
                assert_eq!(bits(&again), bits(&gn));
            }
        }
    }

    /// The closed-form positional rows equal the N-direction duals of the generic geometry
    /// bit for bit (values and derivatives), in both formulations, at the initial guess and
    /// at perturbed motions (the box's distance then takes its other cases too).
    #[test]
    fn positional_rows_equal_the_dual_geometry_bit_for_bit() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
            let mut task = Task::from_file(&path).expect("example task");
            task.optimisation.formulation = formulation;
            let p = problem_for_task(&task, Goal::Effort { z: 0.5 }).expect("problem");
            for amplitude in [0.0, 0.05, 0.6] {
                let mut x = p.initial_guess(0.5);
                for (i, v) in x.iter_mut().enumerate() {
                    *v += amplitude * ((i as f64) * 1.7).sin();
                }
                match formulation {
                    Parameterisation::Reduced => check::<6, 18>(&p, &x),
                    Parameterisation::Paper => check::<10, 30>(&p, &x),
                }
            }
        }
    }
}
