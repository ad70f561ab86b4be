//! Closed-form arm inverse kinematics: a posture of the six free joints (feet flat) whose grip
//! centre lies on a target, used for starting points of the posture predictor and of the motion
//! prediction.

use crate::dynamics::body_motion;
use crate::dynamics::feet_fixed::{self, NFREE};
use crate::model::{Dof, Model, SegmentId};

/// A posture (six free joints, feet flat) with the shoulder and elbow solved in closed form so
/// that the grip centre lies on `hand` (elbow flexed, pointing back), flexing the trunk further
/// while the target is out of the arm's reach. Returns `base` unchanged if no trunk flexion
/// within the joint range brings the target within reach.
pub fn reach_hand(model: &Model, base: [f64; 6], hand: [f64; 2]) -> [f64; 6] {
    let l1 = model.segment(SegmentId::UpperArm).length_m;
    let l2 = model.segment(SegmentId::Forearm).length_m;
    let (_, spine_max) = model.joint_limits[Dof::Spine.index()];
    let mut posture = base;
    let zero = [0.0; NFREE];
    while posture[0] <= spine_max {
        let s = feet_fixed::full_state(model, &posture, &zero, &zero);
        let m = body_motion(model, &s);
        let shoulder = m.distal(model, SegmentId::Spine).p;
        let psi_spine = m.segment(SegmentId::Spine).psi;
        let r = [hand[0] - shoulder[0], hand[1] - shoulder[1]];
        let d = r[0].hypot(r[1]);
        if d <= 0.97 * (l1 + l2) && d >= (l1 - l2).abs() + 1e-3 {
            let gamma = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2))
                .clamp(-1.0, 1.0)
                .acos();
            let alpha = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d))
                .clamp(-1.0, 1.0)
                .acos();
            let psi_ua = r[0].atan2(r[1]) + alpha;
            posture[1] = psi_ua - psi_spine - std::f64::consts::PI;
            posture[2] = -(std::f64::consts::PI - gamma);
            return posture;
        }
        posture[0] += 0.05;
    }
    base
}
