//! Ground reaction and zero-moment point (SPEC §3): the force and moment the ground must supply
//! so that the three global DOF need no actuator, applied to the foot at the ZMP.

use super::kinematics::BodyMotion;
use super::newton_euler::moment;
use crate::model::{Dof, Model, SegmentId, NDOF};
use crate::Real;

/// Which part of the foot the ground reaction acts on (only the MTP torque depends on it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FootPart {
    /// The ZMP lies behind the MTP joint: the GRF acts on the hind foot.
    HindFoot,
    /// The ZMP lies in front of the MTP joint: the GRF acts on the fore foot (toes).
    ForeFoot,
}

/// The resultant ground reaction on both feet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundReaction<T> {
    /// Horizontal (forward) and vertical force on the body, N.
    pub force_n: [T; 2],
    /// Zero-moment point on the ground line, forward position in the world frame, m. When the
    /// vertical force is not positive the ZMP does not exist; it is then reported at the hip's
    /// ground projection and `lifts_off` is set.
    pub zmp_z_m: T,
    /// The foot part the force acts on.
    pub part: FootPart,
    /// True when the vertical force is ≤ 0: the feet would leave the ground (infeasible).
    pub lifts_off: bool,
}

/// Smallest vertical force, N, for which a ZMP is computed.
pub const MIN_VERTICAL_GRF_N: f64 = 1e-9;

/// Given the no-contact generalised forces `tau_free`, compute the GRF and ZMP, and return the
/// joint torques with the GRF applied on the foot (the global entries become zero).
pub fn balance<T: Real>(
    model: &Model,
    motion: &BodyMotion<T>,
    tau_free: &[T; NDOF],
) -> ([T; NDOF], GroundReaction<T>) {
    let hip = motion.hip.p;
    let f = [tau_free[0], tau_free[1]];
    let lifts_off = f[1].re() <= MIN_VERTICAL_GRF_N;
    // The moment of F at (zmp, 0) about the hip must equal the β generalised force:
    // (0 − hip_y)·F_z − (zmp − hip_z)·F_y = τ_β.
    let zmp = if lifts_off {
        hip[0]
    } else {
        hip[0] - (tau_free[2] + hip[1] * f[0]) / f[1]
    };
    let mtp = motion
        .segment(SegmentId::HindFoot)
        .position(model.segment(SegmentId::HindFoot).length_m, 0.0);
    let part = if zmp.re() > mtp[0].re() {
        FootPart::ForeFoot
    } else {
        FootPart::HindFoot
    };
    let c = [zmp, T::from(0.0)];
    let mut tau = *tau_free;
    let about = |p: [T; 2]| moment([c[0] - p[0], c[1] - p[1]], f);
    tau[0] -= f[0];
    tau[1] -= f[1];
    tau[Dof::Beta.index()] -= about(hip);
    tau[Dof::Hip.index()] -= about(hip);
    tau[Dof::Knee.index()] -= about(motion.segment(SegmentId::Shank).proximal.p);
    tau[Dof::Ankle.index()] -= about(motion.segment(SegmentId::HindFoot).proximal.p);
    if part == FootPart::ForeFoot {
        tau[Dof::Mtp.index()] -= about(mtp);
    }
    (
        tau,
        GroundReaction {
            force_n: f,
            zmp_z_m: zmp,
            part,
            lifts_off,
        },
    )
}
