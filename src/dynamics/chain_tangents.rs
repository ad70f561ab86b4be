//! Hand-derived tangents of the planar chain: the exact first derivatives of the kinematics,
//! the Newton–Euler generalised forces and the ground reaction (GRF, ZMP, balanced torques)
//! along `A` = 3·N directions, computed in place into a reused workspace, no allocation.
//!
//! The directions are in three blocks: 0..N the coordinates, N..2N the velocities, 2N..3N the
//! accelerations of whatever the caller seeds (the 10 DOF for the ID Jacobian, the spline DOF
//! of the lifting problem). Positions depend on the first block only, velocities on the first
//! two: their loops stop there, and the unused blocks stay zero (the workspace starts zeroed
//! and they are never written).
//!
//! For a vector e fixed on a segment at absolute angle ψ, ∂e/∂ψ = e⊥ = [e_y, −e_z]. A point at
//! offset r from its segment's proximal joint moves as p = p₀ + r, v = v₀ + ψ̇·r⊥,
//! a = a₀ + ψ̈·r⊥ − ψ̇²·r, so
//! - ∂p = ∂p₀ + r⊥·∂ψ,
//! - ∂v = ∂v₀ − ψ̇·r·∂ψ + r⊥·∂ψ̇,
//! - ∂a = ∂a₀ − (ψ̈·r + ψ̇²·r⊥)·∂ψ − 2ψ̇·r·∂ψ̇ + r⊥·∂ψ̈.
//!
//! Values come from the generic f64 code (the caller's [`BodyMotion`] and
//! [`InverseDynamics`]); only the tangents are computed here. The generic code on dual numbers
//! ([`super::derivatives::inverse_dynamics_jacobian_dual`]) is the independent check
//! (tests/dynamics_derivatives.rs, tests/lifting.rs).

// The tangent loops index several arrays by one direction index, as the formulas read.
#![allow(clippy::needless_range_loop)]

use super::ground::FootPart;
use super::kinematics::{BodyMotion, SegmentMotion};
use super::newton_euler::INWARD_CHAINS;
use super::InverseDynamics;
use crate::model::{Dof, Model, SegmentId, NDOF, NSEG};
use crate::GRAVITY_M_S2;

/// Tangents of a moving point: position (first block), velocity (first two), acceleration.
#[derive(Clone, Copy, Debug)]
struct PointTangents<const A: usize> {
    p: [[f64; A]; 2],
    v: [[f64; A]; 2],
    a: [[f64; A]; 2],
}

impl<const A: usize> PointTangents<A> {
    const ZERO: Self = PointTangents {
        p: [[0.0; A]; 2],
        v: [[0.0; A]; 2],
        a: [[0.0; A]; 2],
    };
}

/// The workspace and result of the hand-derived tangents: fill the state tangents
/// ([`Self::dq`], [`Self::dqd`], [`Self::dqdd`]), call [`Self::compute`], read [`Self::tau`],
/// [`Self::grf`], [`Self::zmp`] and the segment tangents. `N` seeded inputs, `A` = 3·N.
#[derive(Clone, Debug)]
pub struct ChainTangents<const N: usize, const A: usize> {
    /// ∂q_i/∂(directions) of the 10-DOF state (first block only), m or rad per unit.
    pub dq: [[f64; A]; NDOF],
    /// ∂q̇_i/∂(directions) (first two blocks).
    pub dqd: [[f64; A]; NDOF],
    /// ∂q̈_i/∂(directions) (all blocks).
    pub dqdd: [[f64; A]; NDOF],
    psi: [[f64; A]; NSEG],
    psi_d: [[f64; A]; NSEG],
    psi_dd: [[f64; A]; NSEG],
    hip: PointTangents<A>,
    proximal: [PointTangents<A>; NSEG],
    force: [[[f64; A]; 2]; NSEG],
    force_value: [[f64; 2]; NSEG],
    torque: [[f64; A]; NSEG],
    torque_value: [f64; NSEG],
    /// ∂τ/∂(directions) of the balanced generalised forces (`InverseDynamics::tau`).
    pub tau: [[f64; A]; NDOF],
    /// ∂(horizontal, vertical GRF)/∂(directions), N per unit.
    pub grf: [[f64; A]; 2],
    /// ∂ZMP/∂(directions), m per unit.
    pub zmp: [f64; A],
}

impl<const N: usize, const A: usize> Default for ChainTangents<N, A> {
    fn default() -> Self {
        Self::new()
    }
}

/// y[..n] += a·x[..n].
#[inline(always)]
fn axpy<const A: usize>(y: &mut [f64; A], a: f64, x: &[f64; A], n: usize) {
    for i in 0..n {
        y[i] += a * x[i];
    }
}

impl<const N: usize, const A: usize> ChainTangents<N, A> {
    /// A zeroed workspace.
    pub fn new() -> Self {
        assert_eq!(A, 3 * N, "A must be 3·N");
        let z = [0.0; A];
        ChainTangents {
            dq: [z; NDOF],
            dqd: [z; NDOF],
            dqdd: [z; NDOF],
            psi: [z; NSEG],
            psi_d: [z; NSEG],
            psi_dd: [z; NSEG],
            hip: PointTangents::ZERO,
            proximal: [PointTangents::ZERO; NSEG],
            force: [[z; 2]; NSEG],
            force_value: [[0.0; 2]; NSEG],
            torque: [z; NSEG],
            torque_value: [0.0; NSEG],
            tau: [z; NDOF],
            grf: [z; 2],
            zmp: z,
        }
    }

    /// The 10 DOF themselves as the directions (N = 10): q_i is direction i, q̇_i 10 + i,
    /// q̈_i 20 + i.
    pub fn seed_identity(&mut self) {
        assert_eq!(N, NDOF, "identity seeds need N = 10");
        for i in 0..NDOF {
            self.dq[i] = [0.0; A];
            self.dqd[i] = [0.0; A];
            self.dqdd[i] = [0.0; A];
            self.dq[i][i] = 1.0;
            self.dqd[i][N + i] = 1.0;
            self.dqdd[i][2 * N + i] = 1.0;
        }
    }

    /// ∂ψ/∂(directions) of a segment's absolute angle (first block).
    pub fn psi(&self, id: SegmentId) -> &[f64; A] {
        &self.psi[id.index()]
    }

    /// ∂(proximal joint position `[z, y]`)/∂(directions) of a segment (first block).
    pub fn proximal_position(&self, id: SegmentId) -> &[[f64; A]; 2] {
        &self.proximal[id.index()].p
    }

    /// Tangents of the whole chain at the state whose values gave `motion` and `id` (from
    /// [`super::kinematics::body_motion`] and [`super::inverse_dynamics_of_motion`] with the
    /// same `box_mass_kg`) and whose tangents are in `dq`, `dqd`, `dqdd`.
    pub fn compute(
        &mut self,
        model: &Model,
        motion: &BodyMotion<f64>,
        id: &InverseDynamics<f64>,
        box_mass_kg: f64,
    ) {
        self.kinematics(model, motion);
        self.generalized_forces(model, motion, box_mass_kg);
        self.balance(model, motion, id);
    }

    fn kinematics(&mut self, model: &Model, motion: &BodyMotion<f64>) {
        let (n1, n2) = (N, 2 * N);
        for c in 0..2 {
            self.hip.p[c][..n1].copy_from_slice(&self.dq[c][..n1]);
            self.hip.v[c][..n2].copy_from_slice(&self.dqd[c][..n2]);
            self.hip.a[c] = self.dqdd[c];
        }
        let beta = Dof::Beta.index();
        for sid in SegmentId::ALL {
            let k = sid.index();
            let j = sid.joint().index();
            // ψ = (parent's ψ, or β) + q_joint, and its rates; read in place (no copies).
            match sid.parent() {
                None => {
                    for i in 0..n1 {
                        self.psi[k][i] = self.dq[beta][i] + self.dq[j][i];
                    }
                    for i in 0..n2 {
                        self.psi_d[k][i] = self.dqd[beta][i] + self.dqd[j][i];
                    }
                    for i in 0..A {
                        self.psi_dd[k][i] = self.dqdd[beta][i] + self.dqdd[j][i];
                    }
                }
                Some(p) => {
                    let pk = p.index();
                    for i in 0..n1 {
                        self.psi[k][i] = self.psi[pk][i] + self.dq[j][i];
                    }
                    for i in 0..n2 {
                        self.psi_d[k][i] = self.psi_d[pk][i] + self.dqd[j][i];
                    }
                    for i in 0..A {
                        self.psi_dd[k][i] = self.psi_dd[pk][i] + self.dqdd[j][i];
                    }
                }
            }
            match sid.parent() {
                None => self.proximal[k] = self.hip,
                Some(p) => {
                    let pk = p.index();
                    let l = model.segment(p).length_m;
                    let (before, after) = self.proximal.split_at_mut(k);
                    point_tangents::<N, A>(
                        &motion.segments[pk],
                        [l, 0.0],
                        [&self.psi[pk], &self.psi_d[pk], &self.psi_dd[pk]],
                        &before[pk],
                        &mut after[0],
                    );
                }
            }
        }
    }

    /// Add a point mass `mass_kg` at (`along`, `perp`) on segment `k` with rotational inertia
    /// `inertia_kg_m2` to the segment's force and moment about its proximal joint (`INIT`:
    /// the tangents are written, not added to: the segment's first mass).
    fn add_mass<const INIT: bool>(
        &mut self,
        motion: &BodyMotion<f64>,
        k: usize,
        (along, perp): (f64, f64),
        mass_kg: f64,
        inertia_kg_m2: f64,
    ) {
        let sm = &motion.segments[k];
        let (s, c) = sm.sin_cos_psi;
        let r = [s * along + c * perp, c * along - s * perp];
        let t = [r[1], -r[0]];
        let (w, wd) = (sm.psi_d, sm.psi_dd);
        let pr = &sm.proximal;
        let acc = [
            pr.a[0] + t[0] * wd - r[0] * w * w,
            pr.a[1] + t[1] * wd - r[1] * w * w,
        ];
        let f = [mass_kg * acc[0], mass_kg * (acc[1] + GRAVITY_M_S2)];
        self.force_value[k][0] += f[0];
        self.force_value[k][1] += f[1];
        self.torque_value[k] += wd * inertia_kg_m2 + r[1] * f[0] - r[0] * f[1];
        let (psi, psi_d, psi_dd) = (&self.psi[k], &self.psi_d[k], &self.psi_dd[k]);
        let pa = &self.proximal[k].a;
        // ∂f = m·∂a; ∂(moment) = I·∂ψ̈ + r_y ∂f_z − r_z ∂f_y + (f_z t_y − f_y t_z)·∂ψ: one
        // fused loop per block (∂ψ is zero past the first block, ∂ψ̇ past the second), no
        // temporary.
        let cq = [-(r[0] * wd + t[0] * w * w), -(r[1] * wd + t[1] * w * w)];
        let cqd = [-2.0 * w * r[0], -2.0 * w * r[1]];
        let cpsi = f[0] * t[1] - f[1] * t[0];
        let (force, torque) = (&mut self.force[k], &mut self.torque[k]);
        let [force_z, force_y] = force;
        let m = mass_kg;
        let put = |slot: &mut f64, v: f64| {
            if INIT {
                *slot = v;
            } else {
                *slot += v;
            }
        };
        for i in 0..N {
            let d0 = m * (pa[0][i] + cq[0] * psi[i] + cqd[0] * psi_d[i] + t[0] * psi_dd[i]);
            let d1 = m * (pa[1][i] + cq[1] * psi[i] + cqd[1] * psi_d[i] + t[1] * psi_dd[i]);
            put(&mut force_z[i], d0);
            put(&mut force_y[i], d1);
            put(
                &mut torque[i],
                inertia_kg_m2 * psi_dd[i] + r[1] * d0 - r[0] * d1 + cpsi * psi[i],
            );
        }
        for i in N..2 * N {
            let d0 = m * (pa[0][i] + cqd[0] * psi_d[i] + t[0] * psi_dd[i]);
            let d1 = m * (pa[1][i] + cqd[1] * psi_d[i] + t[1] * psi_dd[i]);
            put(&mut force_z[i], d0);
            put(&mut force_y[i], d1);
            put(
                &mut torque[i],
                inertia_kg_m2 * psi_dd[i] + r[1] * d0 - r[0] * d1,
            );
        }
        for i in 2 * N..A {
            let d0 = m * (pa[0][i] + t[0] * psi_dd[i]);
            let d1 = m * (pa[1][i] + t[1] * psi_dd[i]);
            put(&mut force_z[i], d0);
            put(&mut force_y[i], d1);
            put(
                &mut torque[i],
                inertia_kg_m2 * psi_dd[i] + r[1] * d0 - r[0] * d1,
            );
        }
    }

    fn generalized_forces(&mut self, model: &Model, motion: &BodyMotion<f64>, box_mass_kg: f64) {
        for k in 0..NSEG {
            self.force_value[k] = [0.0; 2];
            self.torque_value[k] = 0.0;
        }
        // Each segment's own mass writes its force and moment tangents (no zeroing first).
        for sid in SegmentId::ALL {
            let s = model.segment(sid);
            self.add_mass::<true>(
                motion,
                sid.index(),
                (s.com_along_m, s.com_perp_m),
                s.mass_kg,
                s.inertia_com_kg_m2,
            );
        }
        let fa = SegmentId::Forearm;
        let l = model.segment(fa).length_m;
        self.add_mass::<false>(motion, fa.index(), (l, 0.0), box_mass_kg, 0.0);
        for chain in INWARD_CHAINS {
            for w in chain.windows(2) {
                let (child, parent) = (w[0].index(), w[1].index());
                let (cp, pp) = (
                    motion.segments[child].proximal.p,
                    motion.segments[parent].proximal.p,
                );
                let r = [cp[0] - pp[0], cp[1] - pp[1]];
                let fc = self.force_value[child];
                self.torque_value[parent] += self.torque_value[child] + r[1] * fc[0] - r[0] * fc[1];
                self.force_value[parent][0] += fc[0];
                self.force_value[parent][1] += fc[1];
                // Parents precede children in `SegmentId::ALL`.
                let (lo, hi) = self.torque.split_at_mut(child);
                let (tp, tc) = (&mut lo[parent], &hi[0]);
                let (flo, fhi) = self.force.split_at_mut(child);
                let (fp, dfc) = (&mut flo[parent], &fhi[0]);
                // The moment arm r moves with the coordinates only (first block).
                let (pc, ppp) = (&self.proximal[child].p, &self.proximal[parent].p);
                for i in 0..N {
                    tp[i] += tc[i] + r[1] * dfc[0][i] - r[0] * dfc[1][i]
                        + (fc[0] * (pc[1][i] - ppp[1][i]) - fc[1] * (pc[0][i] - ppp[0][i]));
                    fp[0][i] += dfc[0][i];
                    fp[1][i] += dfc[1][i];
                }
                for i in N..A {
                    tp[i] += tc[i] + r[1] * dfc[0][i] - r[0] * dfc[1][i];
                    fp[0][i] += dfc[0][i];
                    fp[1][i] += dfc[1][i];
                }
            }
        }
        let (sp, th) = (SegmentId::Spine.index(), SegmentId::Thigh.index());
        for i in 0..A {
            self.tau[0][i] = self.force[sp][0][i] + self.force[th][0][i];
            self.tau[1][i] = self.force[sp][1][i] + self.force[th][1][i];
            self.tau[2][i] = self.torque[sp][i] + self.torque[th][i];
        }
        for sid in SegmentId::ALL {
            self.tau[sid.joint().index()] = self.torque[sid.index()];
        }
    }

    /// From the free generalised forces (in `tau`) to the GRF, ZMP and balanced torques.
    fn balance(&mut self, model: &Model, motion: &BodyMotion<f64>, id: &InverseDynamics<f64>) {
        let f = [id.tau_free[0], id.tau_free[1]];
        self.grf = [self.tau[0], self.tau[1]];
        let hip = motion.hip.p;
        let dhip = self.hip.p;
        let zmp = id.grf.zmp_z_m;
        if id.grf.lifts_off {
            self.zmp = dhip[0];
        } else {
            // zmp = hip_z − num/f_y, num = τ_β + hip_y·f_z.
            let num = id.tau_free[2] + hip[1] * f[0];
            let ratio = num / f[1];
            for i in 0..A {
                let dnum = self.tau[2][i] + dhip[1][i] * f[0] + hip[1] * self.grf[0][i];
                self.zmp[i] = dhip[0][i] - (dnum - ratio * self.grf[1][i]) / f[1];
            }
        }
        // about(p) = (0 − p_y)·f_z − (zmp − p_z)·f_y, subtracted from the joints between the
        // hip and the foot part the GRF acts on.
        let hf = SegmentId::HindFoot;
        let (s, c) = motion.segments[hf.index()].sin_cos_psi;
        let l_hf = model.segment(hf).length_m;
        let mtp = motion.segment(hf).position(l_hf, 0.0);
        let mut dmtp = self.proximal[hf.index()].p;
        axpy(&mut dmtp[0], c * l_hf, &self.psi[hf.index()], N);
        axpy(&mut dmtp[1], -(s * l_hf), &self.psi[hf.index()], N);
        let shank = SegmentId::Shank.index();
        let grf = &self.grf;
        let dzmp = &self.zmp;
        let subtract_about = |t: &mut [f64; A], p: [f64; 2], dp: &[[f64; A]; 2]| {
            for i in 0..A {
                let d_about = -dp[1][i] * f[0]
                    - p[1] * grf[0][i]
                    - (dzmp[i] - dp[0][i]) * f[1]
                    - (zmp - p[0]) * grf[1][i];
                t[i] -= d_about;
            }
        };
        let tau = &mut self.tau;
        subtract_about(&mut tau[Dof::Beta.index()], hip, &dhip);
        subtract_about(&mut tau[Dof::Hip.index()], hip, &dhip);
        subtract_about(
            &mut tau[Dof::Knee.index()],
            motion.segments[shank].proximal.p,
            &self.proximal[shank].p,
        );
        subtract_about(
            &mut tau[Dof::Ankle.index()],
            motion.segments[hf.index()].proximal.p,
            &self.proximal[hf.index()].p,
        );
        if id.grf.part == FootPart::ForeFoot {
            subtract_about(&mut tau[Dof::Mtp.index()], mtp, &dmtp);
        }
        self.tau[0] = [0.0; A];
        self.tau[1] = [0.0; A];
    }
}

/// Tangents of the point at `offset` = (along, perp) from the proximal joint of the segment
/// with values `sm`, angle tangents `dpsi` = (∂ψ, ∂ψ̇, ∂ψ̈) and proximal-joint tangents `pr`,
/// into `out` (see the module doc for the formulas).
#[inline]
fn point_tangents<const N: usize, const A: usize>(
    sm: &SegmentMotion<f64>,
    [along, perp]: [f64; 2],
    [psi, psi_d, psi_dd]: [&[f64; A]; 3],
    pr: &PointTangents<A>,
    out: &mut PointTangents<A>,
) {
    let (s, c) = sm.sin_cos_psi;
    let r = [s * along + c * perp, c * along - s * perp];
    let t = [r[1], -r[0]];
    let (w, wd) = (sm.psi_d, sm.psi_dd);
    // Per block: ∂ψ is zero past the first, ∂ψ̇ past the second (never written there).
    for x in 0..2 {
        for i in 0..N {
            out.p[x][i] = pr.p[x][i] + t[x] * psi[i];
        }
        let vq = -(w * r[x]);
        for i in 0..N {
            out.v[x][i] = pr.v[x][i] + vq * psi[i] + t[x] * psi_d[i];
        }
        for i in N..2 * N {
            out.v[x][i] = pr.v[x][i] + t[x] * psi_d[i];
        }
        let cq = -(r[x] * wd + t[x] * w * w);
        let cqd = -2.0 * w * r[x];
        for i in 0..N {
            out.a[x][i] = pr.a[x][i] + cq * psi[i] + cqd * psi_d[i] + t[x] * psi_dd[i];
        }
        for i in N..2 * N {
            out.a[x][i] = pr.a[x][i] + cqd * psi_d[i] + t[x] * psi_dd[i];
        }
        for i in 2 * N..A {
            out.a[x][i] = pr.a[x][i] + t[x] * psi_dd[i];
        }
    }
}
