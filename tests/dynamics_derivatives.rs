//! Exact derivatives of torques, GRF and ZMP: the hand-derived tangents of the planar chain
//! against the generic code on dual numbers and against central finite differences.

use dynlift::dynamics::derivatives::{
    inverse_dynamics_jacobian, inverse_dynamics_jacobian_dual, inverse_dynamics_jacobian_in,
    IdJacobian, IdTangents, NVAR,
};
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

/// Standing, each coordinate moved by up to ±`q_range`, velocities up to ±2·`scale`,
/// accelerations up to ±4·`scale`.
fn random_state(model: &Model, rng: &mut ChaCha8Rng, q_range: f64, scale: f64) -> JointState<f64> {
    let mut s = JointState::at_rest(model.standing_posture());
    for i in 0..NDOF {
        s.q[i] += rng.random_range(-q_range..q_range);
        s.qd[i] = rng.random_range(-2.0 * scale..2.0 * scale);
        s.qdd[i] = rng.random_range(-4.0 * scale..4.0 * scale);
    }
    s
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
        let s = random_state(&model, &mut rng, 0.5, 1.0);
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

/// The dense dual type's elementary functions against central differences.
#[test]
fn dense_dual_tangents_match_finite_differences() {
    use dynlift::dynamics::dual::Fwd;
    use num_dual::DualNum;
    type F = Fwd<2>;
    type Case = (&'static str, fn(F) -> F);
    let fs: [Case; 15] = [
        ("mul_div", |x| x * x / (x + 2.0)),
        ("sub_neg", |x| -(x - x * 3.0) * 0.5),
        ("recip", |x| x.recip()),
        ("powi", |x| x.powi(5)),
        ("powf", |x| x.powf(2.7)),
        ("sqrt", |x| x.sqrt()),
        ("exp", |x| x.exp()),
        ("ln", |x| x.ln()),
        ("sin", |x| x.sin()),
        ("cos", |x| x.cos()),
        ("sin_cos", |x| x.sin_cos().0 * x.sin_cos().1),
        ("tan", |x| x.tan()),
        ("atan2", |x| x.atan2(x * x + 1.0)),
        ("tanh", |x| x.tanh()),
        ("asin", |x| (x * 0.3).asin()),
    ];
    for (name, f) in fs {
        for x0 in [0.4, 1.3] {
            let y = f(F::variable(x0, 1));
            let h = 1e-6;
            let fd = (f(F::constant(x0 + h)).re - f(F::constant(x0 - h)).re) / (2.0 * h);
            assert!(
                (y.eps[1] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                "{name} at {x0}: {} vs {fd}",
                y.eps[1]
            );
            assert_eq!(y.eps[0], 0.0, "{name}: unseeded direction");
            assert_eq!(y.re, f(F::constant(x0)).re, "{name}: value");
        }
    }
}

/// The hand-derived Jacobian equals the one num-dual's `DualSVec64` gives from the generic code
/// (the first implementation), to round-off.
#[test]
fn jacobian_matches_num_dual() {
    use num_dual::DualSVec64;
    type D = DualSVec64<NVAR>;
    let model = Model::new(&SubjectSpec::male(1.70, 65.0)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20 {
        let s = random_state(&model, &mut rng, 0.5, 1.0);
        let box_kg = rng.random_range(0.0..20.0);
        let jac = inverse_dynamics_jacobian(&model, &s, box_kg);
        let seed = |x: &[f64; NDOF], base: usize| -> [D; NDOF] {
            std::array::from_fn(|i| D::from(x[i]).derivative(base + i))
        };
        let ds = JointState {
            q: seed(&s.q, 0),
            qd: seed(&s.qd, NDOF),
            qdd: seed(&s.qdd, 2 * NDOF),
        };
        let r = inverse_dynamics(&model, &ds, D::from(box_kg));
        let grad = |x: &D| -> [f64; NVAR] {
            x.eps
                .0
                .as_ref()
                .map_or([0.0; NVAR], |e| std::array::from_fn(|i| e[i]))
        };
        let mut pairs: Vec<([f64; NVAR], [f64; NVAR])> =
            (0..NDOF).map(|i| (jac.d_tau[i], grad(&r.tau[i]))).collect();
        pairs.push((jac.d_grf[0], grad(&r.grf.force_n[0])));
        pairs.push((jac.d_grf[1], grad(&r.grf.force_n[1])));
        pairs.push((jac.d_zmp, grad(&r.grf.zmp_z_m)));
        for (k, (a, b)) in pairs.iter().enumerate() {
            for (j, (x, y)) in a.iter().zip(b).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
                    "output {k} var {j}: {x} vs {y}"
                );
            }
        }
        for (a, b) in jac.values.tau.iter().zip(r.tau.map(|t| t.re)) {
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "value {a} vs {b}");
        }
    }
}

/// Every derivative of `a` equals that of `b` to round-off (relative 1e-11 of the column's
/// scale), and the values agree.
fn assert_same_jacobian(a: &IdJacobian, b: &IdJacobian, what: &str) {
    for (x, y) in outputs(&a.values).iter().zip(outputs(&b.values)) {
        assert!(
            (x - y).abs() <= 1e-12 * (1.0 + y.abs()),
            "{what}: value {x} vs {y}"
        );
    }
    assert_eq!(a.values.grf.part, b.values.grf.part, "{what}: foot part");
    assert_eq!(a.values.grf.lifts_off, b.values.grf.lifts_off, "{what}");
    let mut rows: Vec<(&[f64; NVAR], &[f64; NVAR])> = a.d_tau.iter().zip(b.d_tau.iter()).collect();
    rows.push((&a.d_grf[0], &b.d_grf[0]));
    rows.push((&a.d_grf[1], &b.d_grf[1]));
    rows.push((&a.d_zmp, &b.d_zmp));
    for (k, (ra, rb)) in rows.iter().enumerate() {
        let scale = rb.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        for j in 0..NVAR {
            assert!(
                (ra[j] - rb[j]).abs() <= 1e-11 * scale,
                "{what}: output {k} var {j}: hand {} vs dual {}",
                ra[j],
                rb[j]
            );
        }
    }
}

/// The hand-derived tangents (the fast path) against the generic code on the dense dual type,
/// on random states from gentle to wild: feet loaded or lifting off, the GRF on the hind foot
/// or on the toes, with and without a box; once with a fresh workspace and once with one
/// workspace kept across all states (the zero blocks must stay zero).
#[test]
fn hand_derived_jacobian_matches_the_dual_pass() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let mut kept = Box::new(IdTangents::new());
    kept.seed_identity();
    let (mut fore, mut hind, mut off) = (0, 0, 0);
    for (n, spec) in [
        SubjectSpec::male(1.808, 82.17),
        SubjectSpec {
            sex: dynlift::model::Sex::Female,
            ..SubjectSpec::male(1.60, 55.0)
        },
    ]
    .iter()
    .enumerate()
    {
        let model = Model::new(spec).unwrap();
        for case in 0..60 {
            let wild = 0.2 + 2.0 * (case % 4) as f64;
            let s = random_state(&model, &mut rng, 0.4 * wild, wild);
            let box_kg = if case % 5 == 0 {
                0.0
            } else {
                rng.random_range(0.0..25.0)
            };
            let dual = inverse_dynamics_jacobian_dual(&model, &s, box_kg);
            let hand = inverse_dynamics_jacobian(&model, &s, box_kg);
            let what = format!("subject {n} case {case}");
            assert_same_jacobian(&hand, &dual, &what);
            let values = inverse_dynamics_jacobian_in(&model, &s, box_kg, &mut kept);
            let reused = IdJacobian {
                values,
                d_tau: kept.tau,
                d_grf: kept.grf,
                d_zmp: kept.zmp,
            };
            assert_same_jacobian(&reused, &dual, &format!("{what}, kept workspace"));
            if dual.values.grf.lifts_off {
                off += 1;
            } else if dual.values.grf.part == dynlift::dynamics::FootPart::ForeFoot {
                fore += 1;
            } else {
                hind += 1;
            }
        }
    }
    // Every branch of the ground reaction was exercised.
    assert!(
        fore >= 5 && hind >= 5 && off >= 5,
        "fore {fore} hind {hind} off {off}"
    );
}

/// The reduced formulation's state tangents in closed form (the fast path) against the
/// generic feet-fixed closed form on 18-direction duals and against central differences, on
/// random free-joint states from gentle to wild, into one kept buffer (every row a state
/// changes is rewritten; the constant rows are seeded once).
#[test]
#[allow(clippy::needless_range_loop)]
fn feet_fixed_state_tangents_match_the_dual_closed_form() {
    use dynlift::dynamics::dual::Fwd;
    use dynlift::dynamics::feet_fixed::{full_state, seed_constant_tangents, state_tangents};
    const A: usize = 18;
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let model = Model::new(&SubjectSpec::male(1.75, 75.0)).unwrap();
    let (mut dq, mut dqd, mut dqdd) = ([[7.0; A]; NDOF], [[7.0; A]; NDOF], [[7.0; A]; NDOF]);
    seed_constant_tangents(&mut dq, &mut dqd, &mut dqdd);
    for case in 0..200 {
        let wild = 0.2 + 2.0 * (case % 4) as f64;
        let mut draw = |r: f64| -> [f64; 6] { std::array::from_fn(|_| rng.random_range(-r..r)) };
        let (q, qd, qdd) = (draw(0.5 * wild), draw(2.0 * wild), draw(4.0 * wild));
        state_tangents(&model, &q, &qd, &qdd, &mut dq, &mut dqd, &mut dqdd);
        let lift = |v: &[f64; 6], base: usize| -> [Fwd<A>; 6] {
            std::array::from_fn(|j| Fwd::<A>::variable(v[j], base + j))
        };
        let dual = full_state(&model, &lift(&q, 0), &lift(&qd, 6), &lift(&qdd, 12));
        for i in 0..NDOF {
            for (name, hand, d) in [
                ("q", &dq[i], &dual.q[i]),
                ("qd", &dqd[i], &dual.qd[i]),
                ("qdd", &dqdd[i], &dual.qdd[i]),
            ] {
                for j in 0..A {
                    assert!(
                        (hand[j] - d.eps[j]).abs() <= 1e-12 * (1.0 + d.eps[j].abs()),
                        "case {case}: ∂{name}[{i}]/∂{j}: hand {} vs dual {}",
                        hand[j],
                        d.eps[j]
                    );
                }
            }
        }
        // Central differences of the f64 closed form.
        let h = 1e-6;
        for j in 0..A {
            let moved = |sign: f64| {
                let (mut a, mut b, mut c) = (q, qd, qdd);
                [&mut a, &mut b, &mut c][j / 6][j % 6] += sign * h;
                full_state(&model, &a, &b, &c)
            };
            let (p, m) = (moved(1.0), moved(-1.0));
            for i in 0..NDOF {
                for (name, hand, fd) in [
                    ("q", dq[i][j], (p.q[i] - m.q[i]) / (2.0 * h)),
                    ("qd", dqd[i][j], (p.qd[i] - m.qd[i]) / (2.0 * h)),
                    ("qdd", dqdd[i][j], (p.qdd[i] - m.qdd[i]) / (2.0 * h)),
                ] {
                    assert!(
                        (hand - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
                        "case {case}: ∂{name}[{i}]/∂{j}: hand {hand} vs fd {fd}"
                    );
                }
            }
        }
    }
}
