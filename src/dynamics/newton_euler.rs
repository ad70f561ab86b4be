//! Planar recursive Newton–Euler inverse dynamics: the fast path. Outward pass = forward
//! kinematics; inward pass accumulates each subtree's force and moment about its joint. Gives
//! the generalised forces of all 10 DOF with no ground contact (the three global ones are what
//! the ground must supply). A test checks it against the recursive Lagrangian of SPEC §3.

use super::kinematics::{BodyMotion, PointMotion};
use crate::model::{Model, SegmentId, NDOF, NSEG};
use crate::{Real, GRAVITY_M_S2};

/// Moment (about the positive axis) of force `f` applied at offset `r` from a point:
/// r_y·f_z − r_z·f_y. Positive = tends to rotate in the model's positive sense (up → forward).
#[inline]
pub fn moment<T: Real>(r: [T; 2], f: [T; 2]) -> T {
    r[1] * f[0] - r[0] * f[1]
}

#[inline]
fn sub<T: Real>(a: [T; 2], b: [T; 2]) -> [T; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

/// The two chains from their tips to the pelvis (children before parents), for the inward
/// pass.
pub(crate) const INWARD_CHAINS: [&[SegmentId]; 2] = [
    &[SegmentId::Forearm, SegmentId::UpperArm, SegmentId::Spine],
    &[
        SegmentId::ForeFoot,
        SegmentId::HindFoot,
        SegmentId::Shank,
        SegmentId::Thigh,
    ],
];

/// Force needed to give mass `m` acceleration `a` against gravity: m·(a − g), g = [0, −9.81].
#[inline]
fn inertial_force<T: Real>(m: T, a: [T; 2]) -> [T; 2] {
    [m * a[0], m * (a[1] + GRAVITY_M_S2)]
}

/// Generalised forces (N for z, y; N·m for the rest) that produce the motion with the box of
/// mass `box_mass_kg` held at the grip centre, and nothing touching the ground. `motion` comes
/// from [`super::kinematics::body_motion`].
pub fn generalized_forces<T: Real>(
    model: &Model,
    motion: &BodyMotion<T>,
    box_mass_kg: T,
) -> [T; NDOF] {
    let zero = T::from(0.0);
    // Per segment: force and moment about its proximal joint needed by the segment itself.
    let mut force = [[zero; 2]; NSEG];
    let mut torque = [zero; NSEG];
    for id in SegmentId::ALL {
        let k = id.index();
        let seg = model.segment(id);
        let sm = motion.segment(id);
        let c = sm.point(seg.com_along_m, seg.com_perp_m);
        let f = inertial_force(T::from(seg.mass_kg), c.a);
        force[k] = f;
        torque[k] = sm.psi_dd * seg.inertia_com_kg_m2 + moment(sub(c.p, sm.proximal.p), f);
    }
    // The box: a point mass at the grip centre.
    let hand: PointMotion<T> = motion.hand(model);
    let fa = SegmentId::Forearm.index();
    let f_box = inertial_force(box_mass_kg, hand.a);
    force[fa] = [force[fa][0] + f_box[0], force[fa][1] + f_box[1]];
    torque[fa] += moment(
        sub(hand.p, motion.segment(SegmentId::Forearm).proximal.p),
        f_box,
    );

    // Inward pass over each chain: add the child's subtree force and moment.
    for chain in INWARD_CHAINS {
        for w in chain.windows(2) {
            let (child, parent) = (w[0].index(), w[1].index());
            let r = sub(
                motion.segments[child].proximal.p,
                motion.segments[parent].proximal.p,
            );
            let fc = force[child];
            torque[parent] += torque[child] + moment(r, fc);
            force[parent] = [force[parent][0] + fc[0], force[parent][1] + fc[1]];
        }
    }
    let (sp, th) = (SegmentId::Spine.index(), SegmentId::Thigh.index());
    let mut tau = [zero; NDOF];
    tau[0] = force[sp][0] + force[th][0];
    tau[1] = force[sp][1] + force[th][1];
    // Spine, hip and β share the hip joint centre, so β carries both branches' moments.
    tau[2] = torque[sp] + torque[th];
    for id in SegmentId::ALL {
        tau[id.joint().index()] = torque[id.index()];
    }
    tau
}
