//! Exact first derivatives of the inverse dynamics with respect to (q, q̇, q̈), from the same
//! generic code evaluated on dense forward-mode dual numbers ([`super::dual::Fwd`]).

use super::dual::Fwd;
use super::kinematics::JointState;
use super::{inverse_dynamics, InverseDynamics};
use crate::model::{Model, NDOF};

/// Number of differentiation variables: q, q̇, q̈ of all 10 DOF.
pub const NVAR: usize = 3 * NDOF;

type D30 = Fwd<NVAR>;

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

/// Joint torques, GRF and ZMP at `state` with their exact derivatives, box of `box_mass_kg` at
/// the grip.
///
/// One pass of the generic inverse dynamics on 30-direction dense duals (q, q̇, q̈ seeded)
/// gives exact partials. With num-dual's `DualSVec64` two passes (q; q̇ and q̈) measured
/// best, because its absent tangents cost nothing; a dense tangent costs the same zero or
/// not, so one pass that computes every value once is the cheaper one (BENCHMARKS.md).
pub fn inverse_dynamics_jacobian(
    model: &Model,
    state: &JointState<f64>,
    box_mass_kg: f64,
) -> IdJacobian {
    let seed = |x: &[f64; NDOF], base: usize| -> [D30; NDOF] {
        std::array::from_fn(|i| D30::variable(x[i], base + i))
    };
    let s = JointState {
        q: seed(&state.q, 0),
        qd: seed(&state.qd, NDOF),
        qdd: seed(&state.qdd, 2 * NDOF),
    };
    let a = inverse_dynamics(model, &s, D30::constant(box_mass_kg));
    let re = |x: &D30| x.re;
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
        d_tau: std::array::from_fn(|i| a.tau[i].eps),
        d_grf: [a.grf.force_n[0].eps, a.grf.force_n[1].eps],
        d_zmp: a.grf.zmp_z_m.eps,
    }
}
