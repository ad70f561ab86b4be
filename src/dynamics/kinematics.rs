//! Planar forward kinematics: positions, velocities and accelerations of joints, segment COMs
//! and landmarks from (q, q̇, q̈), written once over the scalar type.
//!
//! Planar vectors are `[z, y]` (forward, up). A segment's absolute angle ψ is measured from
//! straight up in the model's positive sense (up → forward); its direction is
//! d(ψ) = [sin ψ, cos ψ] and its in-plane normal n(ψ) = d(ψ + π/2) = [cos ψ, −sin ψ]. These
//! follow from the DH table of SPEC §2 (a test checks them against the 4×4 DH product).

use crate::model::{Dof, Landmark, Model, SegmentId, NDOF, NSEG};
use crate::Real;
use std::f64::consts::{FRAC_PI_2, PI};

/// Joint coordinates, velocities and accelerations of all 10 DOF (m, m/s, m/s² for z and y;
/// rad, rad/s, rad/s² for the rest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState<T> {
    /// Coordinates, in [`Dof::ALL`] order.
    pub q: [T; NDOF],
    /// Velocities.
    pub qd: [T; NDOF],
    /// Accelerations.
    pub qdd: [T; NDOF],
}

impl<T: Real> JointState<T> {
    /// A state at rest at coordinates `q`.
    pub fn at_rest(q: [T; NDOF]) -> Self {
        let zero = T::from(0.0);
        JointState {
            q,
            qd: [zero; NDOF],
            qdd: [zero; NDOF],
        }
    }
}

/// Position, velocity and acceleration of a point, `[z, y]`, m, m/s, m/s².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointMotion<T> {
    /// Position.
    pub p: [T; 2],
    /// Velocity.
    pub v: [T; 2],
    /// Acceleration.
    pub a: [T; 2],
}

/// Angle, angular velocity and acceleration of a segment and the motion of its proximal joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentMotion<T> {
    /// Absolute angle ψ from straight up, rad.
    pub psi: T,
    /// ψ̇, rad/s.
    pub psi_d: T,
    /// ψ̈, rad/s².
    pub psi_dd: T,
    /// sin ψ and cos ψ, computed once (every point on the segment needs them).
    pub sin_cos_psi: (T, T),
    /// The proximal joint.
    pub proximal: PointMotion<T>,
}

/// Motion of the whole body: the pelvis (hip joint centre) and every segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyMotion<T> {
    /// Hip joint centre (the root: spine, hip and β share it).
    pub hip: PointMotion<T>,
    /// Segments in [`SegmentId::ALL`] order.
    pub segments: [SegmentMotion<T>; NSEG],
}

/// Direction d(ψ) = [sin ψ, cos ψ] of a segment at absolute angle ψ.
#[inline]
pub fn direction<T: Real>(psi: T) -> [T; 2] {
    let (s, c) = psi.sin_cos();
    [s, c]
}

impl<T: Real> SegmentMotion<T> {
    /// Position only (`[z, y]`, m) of the point at (`along`, `perp`) from the proximal joint:
    /// the `p` of [`Self::point`], bit for bit, without the velocity and acceleration work.
    #[inline]
    pub fn position(&self, along: f64, perp: f64) -> [T; 2] {
        self.pose().position(along, perp)
    }

    /// Motion of the point `along` m down the segment's axis (perp = 0, e.g. the distal joint):
    /// [`Self::point`] with the perpendicular terms dropped (the same values: they are exact
    /// zeros there).
    #[inline]
    pub fn axial_point(&self, along: f64) -> PointMotion<T> {
        let (s, c) = self.sin_cos_psi;
        // r = along·d, r⊥ = along·n with d = [s, c], n = [c, −s].
        self.moving([s * along, c * along], [c * along, -(s * along)])
    }

    /// Motion of the point at offset `r` from the proximal joint, `t` = ∂r/∂ψ: ṙ = ψ̇·t,
    /// r̈ = ψ̈·t − ψ̇²·r.
    #[inline]
    fn moving(&self, r: [T; 2], t: [T; 2]) -> PointMotion<T> {
        let w = self.psi_d;
        let w2 = w * w;
        let pr = &self.proximal;
        PointMotion {
            p: [pr.p[0] + r[0], pr.p[1] + r[1]],
            v: [pr.v[0] + t[0] * w, pr.v[1] + t[1] * w],
            a: [
                pr.a[0] + t[0] * self.psi_dd - r[0] * w2,
                pr.a[1] + t[1] * self.psi_dd - r[1] * w2,
            ],
        }
    }

    /// Motion of a point fixed on the segment at (`along`, `perp`) from its proximal joint, m.
    #[inline]
    pub fn point(&self, along: f64, perp: f64) -> PointMotion<T> {
        let (s, c) = self.sin_cos_psi;
        // r = along·d + perp·n with d = [s, c], n = [c, −s]; ṙ = ψ̇·(along·n − perp·d);
        // r̈ = ψ̈·(along·n − perp·d) − ψ̇²·r.
        self.moving(
            [s * along + c * perp, c * along - s * perp],
            [c * along - s * perp, -(s * along) - c * perp],
        )
    }

    /// The segment's pose alone (sin/cos of ψ and the proximal joint position).
    #[inline]
    pub fn pose(&self) -> SegmentPose<T> {
        SegmentPose {
            sin_cos_psi: self.sin_cos_psi,
            proximal: self.proximal.p,
        }
    }
}

/// A segment's pose: what positions on it need (no velocities or accelerations).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentPose<T> {
    /// sin ψ and cos ψ of the absolute angle.
    pub sin_cos_psi: (T, T),
    /// Proximal joint position, `[z, y]`, m.
    pub proximal: [T; 2],
}

impl<T: Real> SegmentPose<T> {
    /// Position (`[z, y]`, m) of the point at (`along`, `perp`) from the proximal joint: the
    /// same arithmetic as [`SegmentMotion::position`].
    #[inline]
    pub fn position(&self, along: f64, perp: f64) -> [T; 2] {
        let (s, c) = self.sin_cos_psi;
        let pr = &self.proximal;
        [
            pr[0] + (s * along + c * perp),
            pr[1] + (c * along - s * perp),
        ]
    }
}

impl<T: Real> BodyMotion<T> {
    /// Every segment's pose, in [`SegmentId::ALL`] order.
    #[inline]
    pub fn poses(&self) -> [SegmentPose<T>; NSEG] {
        self.segments.map(|s| s.pose())
    }

    /// Segment motion by id.
    #[inline]
    pub fn segment(&self, id: SegmentId) -> &SegmentMotion<T> {
        &self.segments[id.index()]
    }

    /// Motion of a landmark.
    #[inline]
    pub fn landmark(&self, lm: &Landmark) -> PointMotion<T> {
        self.segment(lm.segment).point(lm.along_m, lm.perp_m)
    }

    /// Motion of a segment's distal joint (its length along the segment).
    #[inline]
    pub fn distal(&self, model: &Model, id: SegmentId) -> PointMotion<T> {
        self.segment(id).axial_point(model.segment(id).length_m)
    }

    /// Position of a landmark, `[z, y]`, m (the `p` of [`Self::landmark`]).
    #[inline]
    pub fn landmark_position(&self, lm: &Landmark) -> [T; 2] {
        self.segment(lm.segment).position(lm.along_m, lm.perp_m)
    }

    /// Motion of a segment's centre of mass.
    #[inline]
    pub fn com(&self, model: &Model, id: SegmentId) -> PointMotion<T> {
        let s = model.segment(id);
        self.segment(id).point(s.com_along_m, s.com_perp_m)
    }

    /// The grip centre (end of the forearm link), where the box is held.
    #[inline]
    pub fn hand(&self, model: &Model) -> PointMotion<T> {
        self.distal(model, SegmentId::Forearm)
    }
}

/// Forward kinematics of the whole body at a state.
pub fn body_motion<T: Real>(model: &Model, state: &JointState<T>) -> BodyMotion<T> {
    let (q, qd, qdd) = (&state.q, &state.qd, &state.qdd);
    let i = |d: Dof| d.index();
    let hip = PointMotion {
        p: [q[0], q[1] + model.hip_height_m],
        v: [qd[0], qd[1]],
        a: [qdd[0], qdd[1]],
    };
    let beta = i(Dof::Beta);
    // Each segment from its parent (the previous one, or the pelvis frame), built in place:
    // no placeholder array to fill and overwrite (those copies were a tenth of the dual
    // passes' time, BENCHMARKS.md).
    let seg = |id: SegmentId, parent: Option<&SegmentMotion<T>>, offset: f64| {
        let j = id.joint().index();
        let (base, base_d, base_dd, proximal) = match parent {
            None => (q[beta] + FRAC_PI_2, qd[beta], qdd[beta], hip),
            Some(ps) => {
                let l = model.segment(id.parent().expect("has a parent")).length_m;
                (ps.psi, ps.psi_d, ps.psi_dd, ps.axial_point(l))
            }
        };
        let psi = base + offset + q[j];
        SegmentMotion {
            psi,
            sin_cos_psi: psi.sin_cos(),
            psi_d: base_d + qd[j],
            psi_dd: base_dd + qdd[j],
            proximal,
        }
    };
    // ψ of each segment = parent ψ + DH θ offset + q, with the pelvis frame's x axis pointing
    // forward (ψ = π/2 + β).
    let spine = seg(SegmentId::Spine, None, -FRAC_PI_2);
    let upper_arm = seg(SegmentId::UpperArm, Some(&spine), PI);
    let forearm = seg(SegmentId::Forearm, Some(&upper_arm), 0.0);
    let thigh = seg(SegmentId::Thigh, None, FRAC_PI_2);
    let shank = seg(SegmentId::Shank, Some(&thigh), 0.0);
    let hind_foot = seg(SegmentId::HindFoot, Some(&shank), -FRAC_PI_2);
    let fore_foot = seg(SegmentId::ForeFoot, Some(&hind_foot), 0.0);
    // In SegmentId::ALL order.
    let segments = [
        spine, upper_arm, forearm, thigh, shank, hind_foot, fore_foot,
    ];
    BodyMotion { hip, segments }
}

/// Positions of the named body points at coordinates `q` (no velocities needed), `[z, y]`, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPoints {
    /// Hip joint centre.
    pub hip: [f64; 2],
    /// Shoulder joint centre.
    pub shoulder: [f64; 2],
    /// Elbow joint centre.
    pub elbow: [f64; 2],
    /// Grip centre.
    pub hand: [f64; 2],
    /// Knee joint centre.
    pub knee: [f64; 2],
    /// Ankle joint centre.
    pub ankle: [f64; 2],
    /// Metatarsophalangeal joint (on the sole).
    pub mtp: [f64; 2],
    /// Toe tip.
    pub toe: [f64; 2],
    /// Heel (on the sole).
    pub heel: [f64; 2],
}

/// Positions of the body's joints and landmarks at coordinates `q`.
pub fn body_points(model: &Model, q: &[f64; NDOF]) -> BodyPoints {
    let m = body_motion(model, &JointState::at_rest(*q));
    let d = |id| m.distal(model, id).p;
    BodyPoints {
        hip: m.hip.p,
        shoulder: d(SegmentId::Spine),
        elbow: d(SegmentId::UpperArm),
        hand: d(SegmentId::Forearm),
        knee: d(SegmentId::Thigh),
        ankle: d(SegmentId::Shank),
        mtp: d(SegmentId::HindFoot),
        toe: d(SegmentId::ForeFoot),
        heel: m.landmark(&model.heel).p,
    }
}

/// Whole-body centre of mass, `[z, y]`, m (box excluded).
pub fn center_of_mass(model: &Model, q: &[f64; NDOF]) -> [f64; 2] {
    let m = body_motion(model, &JointState::at_rest(*q));
    let mut acc = [0.0; 2];
    let mut total = 0.0;
    for id in SegmentId::ALL {
        let mass = model.segment(id).mass_kg;
        let c = m.com(model, id).p;
        acc[0] += mass * c[0];
        acc[1] += mass * c[1];
        total += mass;
    }
    [acc[0] / total, acc[1] / total]
}
