//! Exact first derivatives of the inverse dynamics with respect to (q, q̇, q̈), from the same
//! generic code evaluated on num-dual's static dual vectors (`DualSVec64`).

use super::kinematics::JointState;
use super::{inverse_dynamics, InverseDynamics};
use crate::model::{Model, NDOF};
use num_dual::DualSVec64;

/// Number of differentiation variables: q, q̇, q̈ of all 10 DOF.
pub const NVAR: usize = 3 * NDOF;

type D10 = DualSVec64<NDOF>;
type D20 = DualSVec64<{ 2 * NDOF }>;

/// Inverse dynamics values and their Jacobian. Column j of every derivative is ∂/∂q_j for
/// j < 10, ∂/∂q̇_{j−10} for 10 ≤ j < 20 and ∂/∂q̈_{j−20} for j ≥ 20 (DOF in `Dof::ALL` order).
#[derive(Clone, Debug, PartialEq)]
pub struct IdJacobian {
    /// The values (torques with the GRF applied, no-contact forces, GRF, ZMP).
    pub values: InverseDynamics<f64>,
    /// ∂τ/∂(q, q̇, q̈) of the balanced generalised forces `values.tau`, N or N·m per unit.
    pub d_tau: [[f64; NVAR]; NDOF],
    /// ∂(horizontal, vertical GRF)/∂(q, q̇, q̈).
    pub d_grf: [[f64; NVAR]; 2],
    /// ∂ZMP/∂(q, q̇, q̈).
    pub d_zmp: [f64; NVAR],
}

fn grad<const N: usize>(x: &DualSVec64<N>) -> [f64; N] {
    match &x.eps.0 {
        Some(v) => std::array::from_fn(|i| v[i]),
        None => [0.0; N],
    }
}

/// Joint torques, GRF and ZMP at `state` with their exact derivatives, box of `box_mass_kg` at
/// the grip.
///
/// Two dual-number passes of the same generic inverse dynamics give exact partials: one with
/// 10 directions seeded on q, one with 20 seeded on (q̇, q̈) (q held constant). Splitting off q
/// pays because positions then carry no derivatives in the second pass; sharing one pass for
/// q̇ and q̈ saves a second evaluation of every value (sines and cosines included). It measured
/// faster than one 30-direction pass and than three 10-direction passes (BENCHMARKS.md).
pub fn inverse_dynamics_jacobian(
    model: &Model,
    state: &JointState<f64>,
    box_mass_kg: f64,
) -> IdJacobian {
    let lift = |x: &[f64; NDOF], base: Option<usize>| -> [D20; NDOF] {
        std::array::from_fn(|i| {
            let d = D20::from_re(x[i]);
            match base {
                Some(b) => d.derivative(b + i),
                None => d,
            }
        })
    };
    let s = JointState {
        q: std::array::from_fn(|i| D10::from_re(state.q[i]).derivative(i)),
        qd: std::array::from_fn(|i| D10::from_re(state.qd[i])),
        qdd: std::array::from_fn(|i| D10::from_re(state.qdd[i])),
    };
    let a = inverse_dynamics(model, &s, D10::from_re(box_mass_kg));
    let s = JointState {
        q: lift(&state.q, None),
        qd: lift(&state.qd, Some(0)),
        qdd: lift(&state.qdd, Some(NDOF)),
    };
    let b = inverse_dynamics(model, &s, D20::from_re(box_mass_kg));
    let join = |x: &D10, y: &D20| {
        let mut row = [0.0; NVAR];
        row[..NDOF].copy_from_slice(&grad(x));
        row[NDOF..].copy_from_slice(&grad(y));
        row
    };
    let re = |x: &D10| x.re;
    IdJacobian {
        values: InverseDynamics {
            tau: std::array::from_fn(|i| re(&a.tau[i])),
            tau_free: std::array::from_fn(|i| re(&a.tau_free[i])),
            grf: super::GroundReaction {
                force_n: [re(&a.grf.force_n[0]), re(&a.grf.force_n[1])],
                zmp_z_m: re(&a.grf.zmp_z_m),
                part: a.grf.part,
                lifts_off: a.grf.lifts_off,
            },
        },
        d_tau: std::array::from_fn(|i| join(&a.tau[i], &b.tau[i])),
        d_grf: [
            join(&a.grf.force_n[0], &b.grf.force_n[0]),
            join(&a.grf.force_n[1], &b.grf.force_n[1]),
        ],
        d_zmp: join(&a.grf.zmp_z_m, &b.grf.zmp_z_m),
    }
}
