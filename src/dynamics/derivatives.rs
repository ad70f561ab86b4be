//! Exact first derivatives of the inverse dynamics with respect to (q, q̇, q̈): by the
//! hand-derived tangents of the planar chain ([`super::chain_tangents`], the fast path), and
//! from the generic code evaluated on dense forward-mode dual numbers ([`super::dual::Fwd`],
//! the independent check).

use super::chain_tangents::ChainTangents;
use super::dual::Fwd;
use super::kinematics::{body_motion, JointState};
use super::{inverse_dynamics, inverse_dynamics_of_motion, InverseDynamics};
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

/// The workspace of [`inverse_dynamics_jacobian_in`]: the tangents along the 30 directions
/// (q, q̇, q̈ of the 10 DOF).
pub type IdTangents = ChainTangents<NDOF, NVAR>;

/// Joint torques, GRF and ZMP at `state` with their exact derivatives, box of `box_mass_kg` at
/// the grip: values by the generic f64 code, derivatives by the hand-derived tangents of the
/// planar chain (about 4× faster than the dual pass of [`inverse_dynamics_jacobian_dual`],
/// which tests/dynamics_derivatives.rs checks it against). Allocates its workspace; a hot loop
/// keeps one and calls [`inverse_dynamics_jacobian_in`].
pub fn inverse_dynamics_jacobian(
    model: &Model,
    state: &JointState<f64>,
    box_mass_kg: f64,
) -> IdJacobian {
    let mut ws = Box::new(IdTangents::new());
    ws.seed_identity();
    let values = inverse_dynamics_jacobian_in(model, state, box_mass_kg, &mut ws);
    IdJacobian {
        values,
        d_tau: ws.tau,
        d_grf: ws.grf,
        d_zmp: ws.zmp,
    }
}

/// [`inverse_dynamics_jacobian`] into a kept workspace `ws` (seeded once with
/// [`ChainTangents::seed_identity`]): returns the values; the derivatives are in `ws.tau`,
/// `ws.grf` and `ws.zmp`, column j as in [`IdJacobian`]. No allocation.
pub fn inverse_dynamics_jacobian_in(
    model: &Model,
    state: &JointState<f64>,
    box_mass_kg: f64,
    ws: &mut IdTangents,
) -> InverseDynamics<f64> {
    let motion = body_motion(model, state);
    let values = inverse_dynamics_of_motion(model, &motion, box_mass_kg);
    ws.compute(model, &motion, &values, box_mass_kg);
    values
}

/// Joint torques, GRF and ZMP at `state` with their exact derivatives, by the generic code on
/// dual numbers (the independent check of [`inverse_dynamics_jacobian`]).
///
/// One pass of the generic inverse dynamics on 30-direction dense duals (q, q̇, q̈ seeded)
/// gives exact partials. With num-dual's `DualSVec64` two passes (q; q̇ and q̈) measured
/// best, because its absent tangents cost nothing; a dense tangent costs the same zero or
/// not, so one pass that computes every value once is the cheaper one (BENCHMARKS.md).
pub fn inverse_dynamics_jacobian_dual(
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
