//! Independent checks of the B-spline trajectories: a naive Cox–de Boor recursion, finite
//! differences, polynomial reproduction, end conditions and quadrature exactness.

use dynlift::motion::{
    quadrature_weights, uniform_grid, BSpline, BSplineBasis, GridBasis, ZeroEndVelocity,
};
use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, DualNum as _};

/// Textbook recursive Cox–de Boor definition (with 0/0 := 0), on the half-open spans and
/// with t = T assigned to the last span. Independent of the library's A2.3 implementation.
fn cox_de_boor(knots: &[f64], i: usize, p: usize, t: f64, t_end: f64) -> f64 {
    if p == 0 {
        let (a, b) = (knots[i], knots[i + 1]);
        let inside = (a <= t && t < b) || (t == t_end && b == t_end && a < b);
        return if inside { 1.0 } else { 0.0 };
    }
    let mut s = 0.0;
    let d1 = knots[i + p] - knots[i];
    if d1 > 0.0 {
        s += (t - knots[i]) / d1 * cox_de_boor(knots, i, p - 1, t, t_end);
    }
    let d2 = knots[i + p + 1] - knots[i + 1];
    if d2 > 0.0 {
        s += (knots[i + p + 1] - t) / d2 * cox_de_boor(knots, i + 1, p - 1, t, t_end);
    }
    s
}

fn all(basis: &BSplineBasis, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = basis.n_ctrl();
    let (mut v, mut a, mut b) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    basis.eval(t, &mut v, &mut a, &mut b);
    (v, a, b)
}

fn cases() -> Vec<BSplineBasis> {
    let mut out = Vec::new();
    for (p, n, t) in [
        (3, 4, 1.0),
        (3, 5, 1.3),
        (3, 8, 0.7),
        (2, 3, 2.0),
        (2, 6, 1.1),
        (4, 7, 1.5),
        (5, 9, 0.9),
    ] {
        out.push(BSplineBasis::new(p, n, t).unwrap());
    }
    out
}

fn sample_times(t_end: f64) -> Vec<f64> {
    (0..=97).map(|k| t_end * k as f64 / 97.0).collect()
}

#[test]
fn knot_vector_is_clamped_open_uniform() {
    let b = BSplineBasis::cubic(5, 2.0).unwrap();
    assert_eq!(b.knots(), &[0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 2.0]);
    let b = BSplineBasis::cubic(4, 1.0).unwrap();
    assert_eq!(b.knots(), &[0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0]);
}

#[test]
fn values_agree_with_naive_cox_de_boor() {
    for basis in cases() {
        for t in sample_times(basis.duration_s()) {
            let (v, _, _) = all(&basis, t);
            for (i, &vi) in v.iter().enumerate() {
                let naive = cox_de_boor(basis.knots(), i, basis.degree(), t, basis.duration_s());
                assert!(
                    (vi - naive).abs() < 1e-13,
                    "p={} i={i} t={t}",
                    basis.degree()
                );
            }
        }
    }
}

#[test]
fn partition_of_unity_and_its_derivatives() {
    for basis in cases() {
        for t in sample_times(basis.duration_s()) {
            let (v, a, b) = all(&basis, t);
            assert!((v.iter().sum::<f64>() - 1.0).abs() < 1e-14);
            let scale = 1.0 / basis.duration_s().powi(2);
            assert!(a.iter().sum::<f64>().abs() < 1e-11 * scale.sqrt() * 10.0);
            assert!(b.iter().sum::<f64>().abs() < 1e-10 * scale * 10.0);
            assert!(v.iter().all(|&x| x >= -1e-15));
        }
    }
}

#[test]
fn active_range_holds_every_nonzero_function() {
    for basis in cases() {
        for t in sample_times(basis.duration_s()) {
            let r = basis.active_range(t);
            assert_eq!(r.len(), basis.degree() + 1);
            for i in 0..basis.n_ctrl() {
                let naive = cox_de_boor(basis.knots(), i, basis.degree(), t, basis.duration_s());
                if !r.contains(&i) {
                    assert_eq!(naive, 0.0, "i={i} outside {r:?} but nonzero at t={t}");
                }
            }
        }
    }
}

#[test]
fn derivatives_match_central_finite_differences() {
    for basis in cases() {
        let t_end = basis.duration_s();
        let h = 1e-6 * t_end;
        // Stay clear of knots (where q̈ may jump) and of the ends.
        for k in 1..40 {
            let t = t_end * (k as f64 + 0.37) / 41.0;
            let (_, a, b) = all(&basis, t);
            let (vp, ap, _) = all(&basis, t + h);
            let (vm, am, _) = all(&basis, t - h);
            for i in 0..basis.n_ctrl() {
                let fd1 = (vp[i] - vm[i]) / (2.0 * h);
                let fd2 = (ap[i] - am[i]) / (2.0 * h);
                let s1 = 1.0 / t_end;
                assert!(
                    (a[i] - fd1).abs() < 1e-6 * s1,
                    "d1 p={} i={i}",
                    basis.degree()
                );
                assert!(
                    (b[i] - fd2).abs() < 1e-5 * s1 * s1,
                    "d2 p={} i={i} {} vs {}",
                    basis.degree(),
                    b[i],
                    fd2
                );
            }
        }
    }
}

#[test]
fn clamped_ends_interpolate_first_and_last_control_points() {
    for basis in cases() {
        let n = basis.n_ctrl();
        let ctrl: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 1.7).sin() + 0.3 * i as f64)
            .collect();
        let s = BSpline::new(basis.clone(), ctrl.clone()).unwrap();
        assert!((s.eval(0.0).0 - ctrl[0]).abs() < 1e-14);
        assert!((s.eval(basis.duration_s()).0 - ctrl[n - 1]).abs() < 1e-14);
    }
}

#[test]
fn end_velocity_zero_iff_end_control_points_equal() {
    for basis in cases() {
        let n = basis.n_ctrl();
        let t_end = basis.duration_s();
        let mut ctrl: Vec<f64> = (0..n).map(|i| 0.2 + (i as f64).cos()).collect();
        // Unequal ends: nonzero velocity at both ends.
        let s = BSpline::new(basis.clone(), ctrl.clone()).unwrap();
        assert!(s.eval(0.0).1.abs() > 1e-3);
        assert!(s.eval(t_end).1.abs() > 1e-3);
        // P1 = P0 only: start velocity zero, end velocity not.
        ctrl[1] = ctrl[0];
        let s = BSpline::new(basis.clone(), ctrl.clone()).unwrap();
        assert!(s.eval(0.0).1.abs() < 1e-12);
        assert!(s.eval(t_end).1.abs() > 1e-3);
        // And P_{n-2} = P_{n-1}: both zero (needs n ≥ 4 so the two pairs are disjoint).
        if n < 4 {
            continue;
        }
        ctrl[n - 2] = ctrl[n - 1];
        let s = BSpline::new(basis.clone(), ctrl).unwrap();
        assert!(s.eval(0.0).1.abs() < 1e-12);
        assert!(s.eval(t_end).1.abs() < 1e-12);
    }
}

#[test]
fn zero_end_velocity_map_and_its_transpose() {
    let z = ZeroEndVelocity::new(5).unwrap();
    assert_eq!(z.n_free(), 3);
    let mut ctrl = [0.0; 5];
    z.expand(&[1.0, 2.0, 3.0], &mut ctrl);
    assert_eq!(ctrl, [1.0, 1.0, 2.0, 3.0, 3.0]);
    let mut free = [0.0; 3];
    z.reduce(&ctrl, &mut free);
    assert_eq!(free, [1.0, 2.0, 3.0]);
    // fold is the transpose: <expand(f), g> == <f, fold(g)> for random f, g.
    let z8 = ZeroEndVelocity::new(8).unwrap();
    let f: Vec<f64> = (0..6).map(|i| (i as f64 * 0.9).sin()).collect();
    let g: Vec<f64> = (0..8).map(|i| (i as f64 * 1.3).cos()).collect();
    let mut c = vec![0.0; 8];
    z8.expand(&f, &mut c);
    let mut fg = vec![0.0; 6];
    z8.fold(&g, &mut fg);
    let lhs: f64 = c.iter().zip(&g).map(|(a, b)| a * b).sum();
    let rhs: f64 = f.iter().zip(&fg).map(|(a, b)| a * b).sum();
    assert!((lhs - rhs).abs() < 1e-14);
    // Several DOF; every expanded spline starts and ends at rest.
    let basis = BSplineBasis::cubic(5, 1.2).unwrap();
    let free = [0.1, 0.5, -0.3, 1.0, 2.0, 0.0];
    let mut ctrl = [0.0; 10];
    z.expand_dofs(&free, &mut ctrl);
    for d in 0..2 {
        let s = BSpline::new(basis.clone(), ctrl[d * 5..d * 5 + 5].to_vec()).unwrap();
        assert!(s.eval(0.0).1.abs() < 1e-13 && s.eval(1.2).1.abs() < 1e-13);
        assert!((s.eval(0.0).0 - free[3 * d]).abs() < 1e-14);
        assert!((s.eval(1.2).0 - free[3 * d + 2]).abs() < 1e-14);
    }
    assert!(ZeroEndVelocity::new(3).is_err());
}

/// Interpolating a polynomial of degree ≤ p at n_ctrl distinct times reproduces it exactly
/// everywhere, with its derivatives (the spline space contains all such polynomials).
#[test]
fn polynomials_up_to_the_degree_are_reproduced_exactly() {
    for basis in cases() {
        let n = basis.n_ctrl();
        let p = basis.degree();
        let t_end = basis.duration_s();
        let coef: Vec<f64> = (0..=p)
            .map(|j| 0.7 - 0.4 * j as f64 + 0.1 * (j * j) as f64)
            .collect();
        let poly = |t: f64| -> (f64, f64, f64) {
            let (mut v, mut d, mut dd) = (0.0, 0.0, 0.0);
            for (j, &c) in coef.iter().enumerate() {
                let jf = j as f64;
                v += c * t.powi(j as i32);
                if j >= 1 {
                    d += c * jf * t.powi(j as i32 - 1);
                }
                if j >= 2 {
                    dd += c * jf * (jf - 1.0) * t.powi(j as i32 - 2);
                }
            }
            (v, d, dd)
        };
        // Interpolation times (Chebyshev–like, distinct).
        let times: Vec<f64> = (0..n)
            .map(|k| 0.5 * t_end * (1.0 - (std::f64::consts::PI * k as f64 / (n - 1) as f64).cos()))
            .collect();
        let grid = GridBasis::with_basis(basis.clone(), &times).unwrap();
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut rhs = DVector::<f64>::zeros(n);
        for k in 0..n {
            let row = grid.row(k);
            for (j, i) in row.range().enumerate() {
                a[(k, i)] = row.values[j];
            }
            rhs[k] = poly(times[k]).0;
        }
        let ctrl = a.lu().solve(&rhs).expect("interpolation matrix is regular");
        let s = BSpline::new(basis.clone(), ctrl.iter().copied().collect()).unwrap();
        for t in sample_times(t_end) {
            let (q, qd, qdd) = s.eval(t);
            let (v, d, dd) = poly(t);
            assert!((q - v).abs() < 1e-11, "p={p} n={n} t={t}: {q} vs {v}");
            assert!((qd - d).abs() < 1e-9, "p={p} n={n} t={t}: {qd} vs {d}");
            assert!((qdd - dd).abs() < 1e-7, "p={p} n={n} t={t}: {qdd} vs {dd}");
        }
    }
}

#[test]
fn grid_eval_agrees_with_pointwise_eval_and_duals_give_the_row() {
    let times = uniform_grid(50, 1.4).unwrap();
    let grid = GridBasis::new(5, 1.4, &times).unwrap();
    let basis = grid.basis().clone();
    let ctrl = [0.3, -0.2, 1.1, 0.4, 0.9];
    let s = BSpline::new(basis, ctrl.to_vec()).unwrap();
    for (k, &t) in times.iter().enumerate() {
        let (q, qd, qdd) = grid.eval(k, &ctrl);
        let (a, b, c) = s.eval(t);
        assert!((q - a).abs() < 1e-14 && (qd - b).abs() < 1e-12 && (qdd - c).abs() < 1e-10);
        // d q / d P_i through dual numbers equals the basis row.
        let row = grid.row(k);
        for i in 0..5 {
            let dual: Vec<Dual64> = ctrl
                .iter()
                .enumerate()
                .map(|(j, &c)| {
                    if j == i {
                        Dual64::from(c).derivative()
                    } else {
                        Dual64::from(c)
                    }
                })
                .collect();
            let (dq, dqd, dqdd) = grid.eval(k, &dual);
            let expect = |s: &[f64]| {
                if row.range().contains(&i) {
                    s[i - row.first]
                } else {
                    0.0
                }
            };
            assert!((dq.eps - expect(row.values)).abs() < 1e-14);
            assert!((dqd.eps - expect(row.d1)).abs() < 1e-12);
            assert!((dqdd.eps - expect(row.d2)).abs() < 1e-10);
            assert!((dq.re - q).abs() < 1e-14);
        }
    }
    // Several DOF at once.
    let all_ctrl: Vec<f64> = (0..30).map(|i| (i as f64 * 0.37).sin()).collect();
    let (mut q, mut qd, mut qdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    grid.eval_dofs(17, &all_ctrl, &mut q, &mut qd, &mut qdd);
    for d in 0..6 {
        let (a, b, c) = grid.eval(17, &all_ctrl[d * 5..d * 5 + 5]);
        assert_eq!((q[d], qd[d], qdd[d]), (a, b, c));
    }
}

#[test]
fn uniform_grid_includes_both_ends() {
    let t = uniform_grid(7, 1.3).unwrap();
    assert_eq!(t.len(), 7);
    assert_eq!(t[0], 0.0);
    assert_eq!(t[6], 1.3);
    assert!(uniform_grid(1, 1.0).is_err());
    assert!(uniform_grid(5, 0.0).is_err());
}

#[test]
fn quadrature_is_exact_for_cubics_and_fourth_order() {
    let t_end = 1.7;
    let cubic = |t: f64| 0.4 - 1.2 * t + 0.8 * t * t + 0.9 * t * t * t;
    let exact =
        0.4 * t_end - 0.6 * t_end.powi(2) + 0.8 / 3.0 * t_end.powi(3) + 0.9 / 4.0 * t_end.powi(4);
    for n in 3..=52 {
        let t = uniform_grid(n, t_end).unwrap();
        let w = quadrature_weights(n, t_end).unwrap();
        let s: f64 = t.iter().zip(&w).map(|(&t, &w)| w * cubic(t)).sum();
        assert!((s - exact).abs() < 1e-12, "n={n}: {s} vs {exact}");
        assert!((w.iter().sum::<f64>() - t_end).abs() < 1e-13);
    }
    // Trapezoid for n = 2: exact for lines.
    let w = quadrature_weights(2, t_end).unwrap();
    assert!((w[0] * 1.0 + w[1] * (1.0 + t_end) - (t_end + 0.5 * t_end * t_end)).abs() < 1e-14);
    // Order 4 on a smooth integrand: observed order ln(e1/e2)/ln(h1/h2) ≈ 4, odd and even n.
    let f = |t: f64| (3.0 * t).sin() * t.exp();
    // ∫ e^t sin 3t dt = e^t (sin 3t − 3 cos 3t) / 10.
    let antider = |t: f64| t.exp() * ((3.0 * t).sin() - 3.0 * (3.0 * t).cos()) / 10.0;
    let exact = antider(t_end) - antider(0.0);
    let err = |n: usize| {
        let t = uniform_grid(n, t_end).unwrap();
        let w = quadrature_weights(n, t_end).unwrap();
        (t.iter().zip(&w).map(|(&t, &w)| w * f(t)).sum::<f64>() - exact).abs()
    };
    for (coarse, fine) in [(21, 41), (22, 44), (32, 64)] {
        let h_ratio = (fine - 1) as f64 / (coarse - 1) as f64;
        let order = (err(coarse) / err(fine)).ln() / h_ratio.ln();
        assert!(
            order > 3.6 && order < 4.4,
            "n={coarse}->{fine}: order {order}"
        );
    }
}

#[test]
fn bad_inputs_are_input_errors() {
    assert!(BSplineBasis::cubic(3, 1.0).unwrap_err().is_input());
    assert!(BSplineBasis::new(1, 5, 1.0).unwrap_err().is_input());
    assert!(BSplineBasis::new(9, 12, 1.0).unwrap_err().is_input());
    assert!(BSplineBasis::cubic(5, f64::NAN).unwrap_err().is_input());
    assert!(BSplineBasis::cubic(5, -1.0).unwrap_err().is_input());
    assert!(GridBasis::new(5, 1.0, &[0.0, 1.5]).unwrap_err().is_input());
    let b = BSplineBasis::cubic(5, 1.0).unwrap();
    assert!(BSpline::new(b, vec![0.0; 4]).unwrap_err().is_input());
}
