//! The fast planar Newton–Euler against the DH recursive Lagrangian reference (SPEC §3), and the
//! balance of the global DOF once the GRF is applied at the ZMP.

use dynlift::dynamics::recursive_lagrangian::inverse_dynamics_rl;
use dynlift::dynamics::{inverse_dynamics, JointState};
use dynlift::model::{Model, SubjectSpec, NDOF};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_state(rng: &mut ChaCha8Rng) -> JointState<f64> {
    let mut s = JointState::at_rest([0.0; NDOF]);
    for i in 0..NDOF {
        let (q, qd, qdd) = if i < 2 {
            (0.3, 1.0, 5.0)
        } else {
            (1.6, 4.0, 30.0)
        };
        s.q[i] = rng.random_range(-q..q);
        s.qd[i] = rng.random_range(-qd..qd);
        s.qdd[i] = rng.random_range(-qdd..qdd);
    }
    s
}

fn assert_close(a: &[f64; NDOF], b: &[f64; NDOF], what: &str, case: usize) {
    let scale = 1.0 + a.iter().chain(b).fold(0.0_f64, |m, x| m.max(x.abs()));
    for i in 0..NDOF {
        assert!(
            (a[i] - b[i]).abs() <= 1e-9 * scale,
            "case {case} {what}[{i}]: NE {} vs RL {} (scale {scale})",
            a[i],
            b[i]
        );
    }
}

#[test]
fn newton_euler_equals_recursive_lagrangian_on_random_states() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let models = [
        Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap(),
        Model::new(&SubjectSpec::male(1.55, 48.0)).unwrap(),
    ];
    let mut balanced_cases = 0;
    for case in 0..400 {
        let model = &models[case % 2];
        let s = random_state(&mut rng);
        let box_kg = rng.random_range(0.0..40.0);
        let ne = inverse_dynamics(model, &s, box_kg);
        let rl = inverse_dynamics_rl(model, &s, box_kg);
        assert_close(&ne.tau_free, &rl.tau_free, "tau_free", case);
        assert_eq!(ne.grf.lifts_off, rl.grf.lifts_off, "case {case}");
        if !ne.grf.lifts_off {
            assert_eq!(ne.grf.part, rl.grf.part, "case {case}");
            assert_close(&ne.tau, &rl.tau, "tau", case);
            let z = ne.grf.zmp_z_m;
            assert!(
                (z - rl.grf.zmp_z_m).abs() <= 1e-9 * (1.0 + z.abs()),
                "case {case}"
            );
            balanced_cases += 1;
        }
    }
    assert!(
        balanced_cases >= 100,
        "only {balanced_cases} states with foot contact"
    );
}

#[test]
fn global_dof_are_balanced_after_the_grf_is_applied() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let mut checked = 0;
    for _ in 0..300 {
        let s = random_state(&mut rng);
        let box_kg = rng.random_range(0.0..30.0);
        let ne = inverse_dynamics(&model, &s, box_kg);
        if ne.grf.lifts_off {
            continue;
        }
        let rl = inverse_dynamics_rl(&model, &s, box_kg);
        // Round-off relative to the size of the forces the ground cancelled.
        let scale = 1.0 + ne.tau_free[..3].iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for i in 0..3 {
            assert!(
                ne.tau[i].abs() <= 1e-11 * scale,
                "NE residual {i}: {}",
                ne.tau[i]
            );
            assert!(
                rl.tau[i].abs() <= 1e-11 * scale,
                "RL residual {i}: {}",
                rl.tau[i]
            );
        }
        checked += 1;
    }
    assert!(checked >= 100);
}
