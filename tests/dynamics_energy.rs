//! Power balance: on a smooth motion with no external force doing work (no ground contact,
//! the box moving with the hands), the power of the generalised forces equals the rate of
//! change of kinetic + potential energy. dE/dt is exact: the motion is an analytic function of
//! time evaluated on dual numbers in t.

use dynlift::dynamics::energy::energy;
use dynlift::dynamics::{inverse_dynamics, JointState};
use dynlift::model::{Model, SubjectSpec, NDOF};
use dynlift::Real;
use num_dual::Dual64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// q_i(t) = a_i + b_i sin(ω_i t + φ_i) and its time derivatives, over any scalar.
struct Motion {
    a: [f64; NDOF],
    b: [f64; NDOF],
    w: [f64; NDOF],
    phi: [f64; NDOF],
}

impl Motion {
    fn state<T: Real>(&self, t: T) -> JointState<T> {
        let mut s = JointState::at_rest([T::from(0.0); NDOF]);
        for i in 0..NDOF {
            let arg = t * self.w[i] + self.phi[i];
            let (sn, cs) = arg.sin_cos();
            s.q[i] = sn * self.b[i] + self.a[i];
            s.qd[i] = cs * (self.b[i] * self.w[i]);
            s.qdd[i] = sn * (-self.b[i] * self.w[i] * self.w[i]);
        }
        s
    }
}

#[test]
fn power_of_generalised_forces_equals_rate_of_energy() {
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for trial in 0..20 {
        let m = Motion {
            a: std::array::from_fn(|_| rng.random_range(-1.0..1.0)),
            b: std::array::from_fn(|_| rng.random_range(0.1..0.8)),
            w: std::array::from_fn(|_| rng.random_range(0.5..6.0)),
            phi: std::array::from_fn(|_| rng.random_range(0.0..6.0)),
        };
        let box_kg = rng.random_range(0.0..25.0);
        for k in 0..10 {
            let t = 0.1 * k as f64;
            let e = energy(
                &model,
                &m.state(Dual64::from(t).derivative()),
                Dual64::from(box_kg),
            );
            let de_dt = e.total_j().eps;
            let s = m.state(t);
            let id = inverse_dynamics(&model, &s, box_kg);
            let power: f64 = (0..NDOF).map(|i| id.tau_free[i] * s.qd[i]).sum();
            let scale = 1.0
                + (0..NDOF)
                    .map(|i| (id.tau_free[i] * s.qd[i]).abs())
                    .sum::<f64>();
            assert!(
                (power - de_dt).abs() <= 1e-10 * scale,
                "trial {trial} t {t}: power {power} vs dE/dt {de_dt}"
            );
        }
    }
}

#[test]
fn energy_at_rest_is_weight_times_com_height() {
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let q = model.standing_posture();
    let e = energy(&model, &JointState::at_rest(q), 0.0);
    let com = dynlift::dynamics::kinematics::center_of_mass(&model, &q);
    assert_eq!(e.kinetic_j, 0.0);
    let expected = model.total_mass_kg() * dynlift::GRAVITY_M_S2 * com[1];
    assert!((e.potential_j - expected).abs() < 1e-9 * expected);
}
