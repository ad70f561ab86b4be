//! The `reduced` formulation's closed-form kinematics (SPEC §5): with both feet flat and fixed
//! (ankle above z = 0, heel and MTP on the ground), the global DOF (z, y, β) and the foot angles
//! follow from the six spline-driven joints q1…q6. Written over the scalar type so derivatives
//! through it are exact.

use crate::dynamics::JointState;
use crate::model::{Model, NDOF};
use crate::Real;
use std::f64::consts::PI;

/// Number of spline-driven joints in the reduced formulation (spine, shoulder, elbow, hip, knee,
/// ankle = DOF 3…8).
pub const NFREE: usize = 6;
/// Index of the first free joint in the 10-DOF state.
pub const FIRST_FREE: usize = 3;

/// Index of the hip among the six free joints.
const HIP: usize = 3;
/// Index of the knee among the six free joints.
const KNEE: usize = 4;
/// Index of the ankle among the six free joints.
const ANKLE: usize = 5;

/// The shank and thigh of the fixed-foot leg: lengths (m), angles ψ (rad), rates (rad/s),
/// accelerations (rad/s²) and the angles' sines and cosines, shared by [`full_state`] and
/// [`state_tangents`].
struct Leg<T> {
    l_sh: f64,
    l_th: f64,
    w_sh: T,
    a_sh: T,
    psi_th: T,
    w_th: T,
    a_th: T,
    s_sh: T,
    c_sh: T,
    s_th: T,
    c_th: T,
}

#[inline]
fn leg<T: Real>(model: &Model, q: &[T; NFREE], qd: &[T; NFREE], qdd: &[T; NFREE]) -> Leg<T> {
    let phi = model.foot.flat_ankle_angle_rad;
    // Shank: ψ_hf = ψ_sh − π/2 + q6 with the hind foot fixed at ψ_hf = π/2 + φ.
    let psi_sh = -q[ANKLE] + (PI + phi);
    let psi_th = psi_sh - q[KNEE];
    let (s_sh, c_sh) = psi_sh.sin_cos();
    let (s_th, c_th) = psi_th.sin_cos();
    let w_sh = -qd[ANKLE];
    let a_sh = -qdd[ANKLE];
    Leg {
        l_sh: model.segment(crate::model::SegmentId::Shank).length_m,
        l_th: model.segment(crate::model::SegmentId::Thigh).length_m,
        w_sh,
        a_sh,
        psi_th,
        w_th: w_sh - qd[KNEE],
        a_th: a_sh - qdd[KNEE],
        s_sh,
        c_sh,
        s_th,
        c_th,
    }
}

/// The full 10-DOF state from the free joints' angles, velocities and accelerations (rad, rad/s,
/// rad/s²; order spine, shoulder, elbow, hip, knee, ankle), feet flat with the ankle at z = 0.
pub fn full_state<T: Real>(
    model: &Model,
    q: &[T; NFREE],
    qd: &[T; NFREE],
    qdd: &[T; NFREE],
) -> JointState<T> {
    full_state_of_leg(model, q, qd, qdd, &leg(model, q, qd, qdd))
}

/// [`full_state`] and [`state_tangents`] together, the leg's sines and cosines computed once
/// (the same values and tangents as the two calls, bit for bit).
pub fn full_state_and_tangents<const A: usize>(
    model: &Model,
    q: &[f64; NFREE],
    qd: &[f64; NFREE],
    qdd: &[f64; NFREE],
    dq: &mut [[f64; A]; NDOF],
    dqd: &mut [[f64; A]; NDOF],
    dqdd: &mut [[f64; A]; NDOF],
) -> JointState<f64> {
    let l = leg(model, q, qd, qdd);
    tangents_of_leg(&l, dq, dqd, dqdd);
    full_state_of_leg(model, q, qd, qdd, &l)
}

#[inline]
fn full_state_of_leg<T: Real>(
    model: &Model,
    q: &[T; NFREE],
    qd: &[T; NFREE],
    qdd: &[T; NFREE],
    leg: &Leg<T>,
) -> JointState<T> {
    let phi = model.foot.flat_ankle_angle_rad;
    let hip_j = HIP;
    let &Leg {
        l_sh,
        l_th,
        w_sh,
        a_sh,
        psi_th,
        w_th,
        a_th,
        s_sh,
        c_sh,
        s_th,
        c_th,
        ..
    } = leg;
    // hip = ankle − L_sh·d(ψ_sh) − L_th·d(ψ_th), d = [sin, cos], ḋ = ψ̇·[cos, −sin].
    let hip_z = -(s_sh * l_sh) - s_th * l_th;
    let hip_y = -(c_sh * l_sh) - c_th * l_th + model.foot.ankle_height_m;
    let v_z = -(c_sh * w_sh * l_sh) - c_th * w_th * l_th;
    let v_y = s_sh * w_sh * l_sh + s_th * w_th * l_th;
    let acc_z =
        -((c_sh * a_sh - s_sh * w_sh * w_sh) * l_sh) - (c_th * a_th - s_th * w_th * w_th) * l_th;
    let acc_y =
        (s_sh * a_sh + c_sh * w_sh * w_sh) * l_sh + (s_th * a_th + c_th * w_th * w_th) * l_th;
    let zero = T::from(0.0);
    let mut s = JointState {
        q: [zero; NDOF],
        qd: [zero; NDOF],
        qdd: [zero; NDOF],
    };
    s.q[0] = hip_z;
    s.q[1] = hip_y - model.hip_height_m;
    s.qd[0] = v_z;
    s.qd[1] = v_y;
    s.qdd[0] = acc_z;
    s.qdd[1] = acc_y;
    // Thigh: ψ_th = π + β + q4.
    s.q[2] = psi_th - q[hip_j] - PI;
    s.qd[2] = w_th - qd[hip_j];
    s.qdd[2] = a_th - qdd[hip_j];
    s.q[FIRST_FREE..FIRST_FREE + NFREE].copy_from_slice(q);
    s.qd[FIRST_FREE..FIRST_FREE + NFREE].copy_from_slice(qd);
    s.qdd[FIRST_FREE..FIRST_FREE + NFREE].copy_from_slice(qdd);
    // Toes flat: ψ_ff = ψ_hf + q7 = π/2 with ψ_hf = π/2 + φ.
    s.q[9] = T::from(-phi);
    s
}

/// The tangents of [`full_state`] in closed form, for the solve's derivative path. With the
/// `A` = 18 directions (q1…q6, then q̇1…q̇6, then q̈1…q̈6), writes the rows of the global DOF
/// (z, y, β: the only ones that depend on the state) of ∂q, ∂q̇, ∂q̈ of the 10-DOF state into
/// `dq`, `dqd`, `dqdd`, whole rows; [`seed_constant_tangents`] writes the other rows (the same
/// at every state) once. `q`, `qd`, `qdd` as for [`full_state`].
pub fn state_tangents<const A: usize>(
    model: &Model,
    q: &[f64; NFREE],
    qd: &[f64; NFREE],
    qdd: &[f64; NFREE],
    dq: &mut [[f64; A]; NDOF],
    dqd: &mut [[f64; A]; NDOF],
    dqdd: &mut [[f64; A]; NDOF],
) {
    tangents_of_leg(&leg(model, q, qd, qdd), dq, dqd, dqdd);
}

#[inline]
fn tangents_of_leg<const A: usize>(
    leg: &Leg<f64>,
    dq: &mut [[f64; A]; NDOF],
    dqd: &mut [[f64; A]; NDOF],
    dqdd: &mut [[f64; A]; NDOF],
) {
    assert_eq!(
        A,
        3 * NFREE,
        "the directions are (q, q̇, q̈) of the six free joints"
    );
    let n = NFREE;
    let (hip_j, knee_j, ankle_j) = (HIP, KNEE, ANKLE);
    let &Leg {
        l_sh,
        l_th,
        w_sh,
        a_sh,
        w_th,
        a_th,
        s_sh,
        c_sh,
        s_th,
        c_th,
        ..
    } = leg;
    // ∂ψ_sh = −e(ankle), ∂ψ_th = −e(ankle) − e(knee) in the q block; ψ̇ and ψ̈ likewise in the
    // q̇ and q̈ blocks. A row's tangent in one block from its coefficients on the shank's and
    // the thigh's angle (or rate) there:
    let put = |row: &mut [f64; A], block: usize, [k_sh, k_th]: [f64; 2]| {
        row[block * n + ankle_j] = -(k_sh + k_th);
        row[block * n + knee_j] = -k_th;
    };
    for rows in [&mut *dq, &mut *dqd, &mut *dqdd] {
        for row in &mut rows[..3] {
            *row = [0.0; A];
        }
    }
    // hip_z = −L_sh sin ψ_sh − L_th sin ψ_th; hip_y = −L_sh cos ψ_sh − L_th cos ψ_th + h.
    put(&mut dq[0], 0, [-(l_sh * c_sh), -(l_th * c_th)]);
    put(&mut dq[1], 0, [l_sh * s_sh, l_th * s_th]);
    // v_z = −Σ L cos ψ ψ̇; v_y = Σ L sin ψ ψ̇.
    put(&mut dqd[0], 0, [l_sh * s_sh * w_sh, l_th * s_th * w_th]);
    put(&mut dqd[0], 1, [-(l_sh * c_sh), -(l_th * c_th)]);
    put(&mut dqd[1], 0, [l_sh * c_sh * w_sh, l_th * c_th * w_th]);
    put(&mut dqd[1], 1, [l_sh * s_sh, l_th * s_th]);
    // a_z = −Σ L (cos ψ ψ̈ − sin ψ ψ̇²); a_y = Σ L (sin ψ ψ̈ + cos ψ ψ̇²).
    put(
        &mut dqdd[0],
        0,
        [
            l_sh * (s_sh * a_sh + c_sh * w_sh * w_sh),
            l_th * (s_th * a_th + c_th * w_th * w_th),
        ],
    );
    put(
        &mut dqdd[0],
        1,
        [2.0 * l_sh * s_sh * w_sh, 2.0 * l_th * s_th * w_th],
    );
    put(&mut dqdd[0], 2, [-(l_sh * c_sh), -(l_th * c_th)]);
    put(
        &mut dqdd[1],
        0,
        [
            l_sh * (c_sh * a_sh - s_sh * w_sh * w_sh),
            l_th * (c_th * a_th - s_th * w_th * w_th),
        ],
    );
    put(
        &mut dqdd[1],
        1,
        [2.0 * l_sh * c_sh * w_sh, 2.0 * l_th * c_th * w_th],
    );
    put(&mut dqdd[1], 2, [l_sh * s_sh, l_th * s_th]);
    // β = ψ_th − q_hip − π, in each block.
    for (block, rows) in [&mut *dq, &mut *dqd, &mut *dqdd].into_iter().enumerate() {
        put(&mut rows[2], block, [0.0, 1.0]);
        rows[2][block * n + hip_j] = -1.0;
    }
}

/// The rows of [`full_state`]'s tangents that do not depend on the state (directions as for
/// [`state_tangents`]): the free joints' unit vectors and the MTP's zeros.
pub fn seed_constant_tangents<const A: usize>(
    dq: &mut [[f64; A]; NDOF],
    dqd: &mut [[f64; A]; NDOF],
    dqdd: &mut [[f64; A]; NDOF],
) {
    assert_eq!(
        A,
        3 * NFREE,
        "the directions are (q, q̇, q̈) of the six free joints"
    );
    for (block, rows) in [dq, dqd, dqdd].into_iter().enumerate() {
        for (i, row) in rows.iter_mut().enumerate().skip(FIRST_FREE) {
            *row = [0.0; A];
            if i < FIRST_FREE + NFREE {
                row[block * NFREE + i - FIRST_FREE] = 1.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::kinematics::body_motion;
    use crate::model::{SegmentId, SubjectSpec};

    /// The combined call (the leg's sines and cosines once) gives the two separate calls'
    /// state and tangents bit for bit, on states from gentle to wild.
    #[test]
    fn full_state_and_tangents_equal_the_two_calls() {
        const A: usize = 18;
        let model = Model::new(&SubjectSpec::male(1.75, 75.0)).unwrap();
        let nan = [[f64::NAN; A]; NDOF];
        let (mut dq, mut dqd, mut dqdd) = (nan, nan, nan);
        let (mut eq, mut eqd, mut eqdd) = (nan, nan, nan);
        seed_constant_tangents(&mut dq, &mut dqd, &mut dqdd);
        seed_constant_tangents(&mut eq, &mut eqd, &mut eqdd);
        for case in 0..50 {
            let w = 0.1 + 0.3 * case as f64;
            let v = |k: f64| -> [f64; 6] {
                std::array::from_fn(|i| w * k * ((i as f64 + 1.0) * (case as f64 + k)).sin())
            };
            let (q, qd, qdd) = (v(0.5), v(2.0), v(5.0));
            let both = full_state_and_tangents(&model, &q, &qd, &qdd, &mut dq, &mut dqd, &mut dqdd);
            let state = full_state(&model, &q, &qd, &qdd);
            state_tangents(&model, &q, &qd, &qdd, &mut eq, &mut eqd, &mut eqdd);
            let bits = |a: &[f64], b: &[f64]| {
                a.iter()
                    .map(|x| x.to_bits())
                    .eq(b.iter().map(|x| x.to_bits()))
            };
            assert!(
                bits(&both.q, &state.q) && bits(&both.qd, &state.qd),
                "case {case}"
            );
            assert!(bits(&both.qdd, &state.qdd), "case {case}");
            for i in 0..NDOF {
                assert!(bits(&dq[i], &eq[i]), "case {case}: ∂q[{i}]");
                assert!(bits(&dqd[i], &eqd[i]), "case {case}: ∂q̇[{i}]");
                assert!(bits(&dqdd[i], &eqdd[i]), "case {case}: ∂q̈[{i}]");
            }
        }
    }

    #[test]
    fn feet_stay_flat_and_still() {
        let model = Model::new(&SubjectSpec::male(1.75, 75.0)).unwrap();
        let q: [f64; 6] = [0.6, -0.4, -0.8, -1.2, 1.4, 0.2];
        let qd: [f64; 6] = [0.5, -1.0, 0.7, 1.2, -0.9, 0.4];
        let qdd: [f64; 6] = [2.0, 1.0, -3.0, 0.5, 4.0, -2.0];
        let s = full_state(&model, &q, &qd, &qdd);
        let m = body_motion(&model, &s);
        for p in [
            m.landmark(&model.heel),
            m.distal(&model, SegmentId::HindFoot),
            m.distal(&model, SegmentId::ForeFoot),
        ] {
            assert!(p.p[1].abs() < 1e-12, "sole point off the ground: {:?}", p.p);
            for k in 0..2 {
                assert!(p.v[k].abs() < 1e-12 && p.a[k].abs() < 1e-12, "{p:?}");
            }
        }
        let ankle = m.segment(SegmentId::HindFoot).proximal;
        assert!(ankle.p[0].abs() < 1e-12);
        assert!((ankle.p[1] - model.foot.ankle_height_m).abs() < 1e-12);
    }
}
