//! Exact first derivatives of the inverse dynamics with respect to (q, q̇, q̈), from the same
//! generic code evaluated on num-dual's static dual vectors (`DualSVec64`).

use super::kinematics::JointState;
use super::{inverse_dynamics, InverseDynamics};
use crate::model::{Model, NDOF};
use num_dual::DualSVec64;

/// Number of differentiation variables: q, q̇, q̈ of all 10 DOF.
pub const NVAR: usize = 3 * NDOF;

type D10 = DualSVec64<NDOF>;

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
/// Three 10-component dual-number passes of the same generic inverse dynamics give exact
/// partials: seeded on q, on q̇ and on q̈ in turn (the other two held constant). This is several
/// times faster than one 30-component pass, because most intermediate values then depend on
/// only one group (positions carry no q̇ or q̈ derivatives, velocities no q̈ derivatives).
pub fn inverse_dynamics_jacobian(
    model: &Model,
    state: &JointState<f64>,
    box_mass_kg: f64,
) -> IdJacobian {
    let pass = |group: usize| {
        let seed = |x: &[f64; NDOF], g: usize| -> [D10; NDOF] {
            std::array::from_fn(|i| {
                let d = D10::from_re(x[i]);
                if g == group {
                    d.derivative(i)
                } else {
                    d
                }
            })
        };
        let s = JointState {
            q: seed(&state.q, 0),
            qd: seed(&state.qd, 1),
            qdd: seed(&state.qdd, 2),
        };
        inverse_dynamics(model, &s, D10::from_re(box_mass_kg))
    };
    let r = [pass(0), pass(1), pass(2)];
    let join = |f: &dyn Fn(&InverseDynamics<D10>) -> &D10| {
        let mut row = [0.0; NVAR];
        for (g, rg) in r.iter().enumerate() {
            row[g * NDOF..(g + 1) * NDOF].copy_from_slice(&grad(f(rg)));
        }
        row
    };
    let a = &r[0];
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
        d_tau: std::array::from_fn(|i| join(&|x| &x.tau[i])),
        d_grf: [join(&|x| &x.grf.force_n[0]), join(&|x| &x.grf.force_n[1])],
        d_zmp: join(&|x| &x.grf.zmp_z_m),
    }
}
