//! Exact first derivatives of the inverse dynamics with respect to (q, q̇, q̈), from the same
//! generic code evaluated on 30-component dual numbers (num-dual's `DualSVec64<30>`).

use super::kinematics::JointState;
use super::{inverse_dynamics, InverseDynamics};
use crate::model::{Model, NDOF};
use num_dual::DualSVec64;

/// Number of differentiation variables: q, q̇, q̈ of all 10 DOF.
pub const NVAR: usize = 3 * NDOF;

type D30 = DualSVec64<NVAR>;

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

fn grad(x: &D30) -> [f64; NVAR] {
    match &x.eps.0 {
        Some(v) => std::array::from_fn(|i| v[i]),
        None => [0.0; NVAR],
    }
}

/// Joint torques, GRF and ZMP at `state` with their exact derivatives, box of `box_mass_kg` at
/// the grip.
pub fn inverse_dynamics_jacobian(
    model: &Model,
    state: &JointState<f64>,
    box_mass_kg: f64,
) -> IdJacobian {
    let var = |x: f64, i: usize| D30::from_re(x).derivative(i);
    let dual = JointState {
        q: std::array::from_fn(|i| var(state.q[i], i)),
        qd: std::array::from_fn(|i| var(state.qd[i], NDOF + i)),
        qdd: std::array::from_fn(|i| var(state.qdd[i], 2 * NDOF + i)),
    };
    let r = inverse_dynamics(model, &dual, D30::from(box_mass_kg));
    let re = |x: &D30| x.re;
    IdJacobian {
        values: InverseDynamics {
            tau: std::array::from_fn(|i| re(&r.tau[i])),
            tau_free: std::array::from_fn(|i| re(&r.tau_free[i])),
            grf: super::GroundReaction {
                force_n: [re(&r.grf.force_n[0]), re(&r.grf.force_n[1])],
                zmp_z_m: re(&r.grf.zmp_z_m),
                part: r.grf.part,
                lifts_off: r.grf.lifts_off,
            },
        },
        d_tau: std::array::from_fn(|i| grad(&r.tau[i])),
        d_grf: [grad(&r.grf.force_n[0]), grad(&r.grf.force_n[1])],
        d_zmp: grad(&r.grf.zmp_z_m),
    }
}
