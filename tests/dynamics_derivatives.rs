//! Exact derivatives (dual numbers) of torques, GRF and ZMP against central finite differences.

use dynlift::dynamics::derivatives::{inverse_dynamics_jacobian, NVAR};
use dynlift::dynamics::{inverse_dynamics, InverseDynamics, JointState};
use dynlift::model::{Model, SubjectSpec, NDOF};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn perturbed(s: &JointState<f64>, j: usize, h: f64) -> JointState<f64> {
    let mut p = *s;
    match j / NDOF {
        0 => p.q[j % NDOF] += h,
        1 => p.qd[j % NDOF] += h,
        _ => p.qdd[j % NDOF] += h,
    }
    p
}

/// The outputs compared: 10 torques, 2 GRF components, ZMP.
fn outputs(r: &InverseDynamics<f64>) -> [f64; NDOF + 3] {
    let mut o = [0.0; NDOF + 3];
    o[..NDOF].copy_from_slice(&r.tau);
    o[NDOF] = r.grf.force_n[0];
    o[NDOF + 1] = r.grf.force_n[1];
    o[NDOF + 2] = r.grf.zmp_z_m;
    o
}

#[test]
fn jacobian_matches_central_differences() {
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut checked = 0;
    for _ in 0..40 {
        // Near-standing states with moderate motion, so the feet stay loaded.
        let mut s = JointState::at_rest(model.standing_posture());
        for i in 0..NDOF {
            s.q[i] += rng.random_range(-0.5..0.5);
            s.qd[i] = rng.random_range(-2.0..2.0);
            s.qdd[i] = rng.random_range(-4.0..4.0);
        }
        let box_kg = rng.random_range(0.0..20.0);
        let jac = inverse_dynamics_jacobian(&model, &s, box_kg);
        let base = inverse_dynamics(&model, &s, box_kg);
        for (a, b) in outputs(&jac.values).iter().zip(outputs(&base)) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "value {a} vs {b}");
        }
        if base.grf.lifts_off {
            continue;
        }
        let h = 1e-6;
        for j in 0..NVAR {
            let plus = inverse_dynamics(&model, &perturbed(&s, j, h), box_kg);
            let minus = inverse_dynamics(&model, &perturbed(&s, j, -h), box_kg);
            // The MTP torque jumps where the ZMP crosses the MTP joint: skip that column.
            if plus.grf.part != minus.grf.part || plus.grf.lifts_off || minus.grf.lifts_off {
                continue;
            }
            let (op, om) = (outputs(&plus), outputs(&minus));
            let mut exact = [0.0; NDOF + 3];
            for (e, row) in exact.iter_mut().zip(&jac.d_tau) {
                *e = row[j];
            }
            exact[NDOF] = jac.d_grf[0][j];
            exact[NDOF + 1] = jac.d_grf[1][j];
            exact[NDOF + 2] = jac.d_zmp[j];
            for k in 0..NDOF + 3 {
                let fd = (op[k] - om[k]) / (2.0 * h);
                // Truncation O(h²) plus round-off O(ε·|f|/h).
                let tol = 1e-6 * (1.0 + exact[k].abs()) + 1e-14 * (1.0 + op[k].abs()) / h;
                assert!(
                    (fd - exact[k]).abs() <= tol,
                    "output {k} var {j}: exact {} vs fd {fd}",
                    exact[k]
                );
            }
        }
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} states checked");
}
