//! A motion of one parameterisation as a start of the other (issue #12: the certified search
//! draws one of its starts "from the other formulation").
//!
//! Both parameterisations share the B-spline basis and the zero-end-velocity map, so a motion
//! is its free numbers per spline DOF:
//! - `paper` → `reduced` is exact: the reduced formulation's six driven joints (DOF 3–8) are six
//!   of the paper formulation's ten spline DOF; their free numbers are copied.
//! - `reduced` → `paper` fits: the global DOF and the foot angle (DOF 0–2 and 9), which the
//!   reduced formulation computes in closed form from the six joints
//!   ([`crate::dynamics::feet_fixed::full_state`]), become splines fitted by least squares to
//!   that closed form on the time grid. The six driven joints are copied exactly. The result is
//!   a start, not the same motion: a spline cannot follow the closed form exactly, the paper
//!   formulation's foot-contact rows see the difference, and its solve removes it.

use super::problem::LiftProblem;
use super::task::Parameterisation;
use crate::dynamics::feet_fixed::{full_state, FIRST_FREE, NFREE};
use crate::error::{Error, Result};
use crate::solver::Nlp;

/// The other parameterisation.
pub fn other(p: Parameterisation) -> Parameterisation {
    match p {
        Parameterisation::Reduced => Parameterisation::Paper,
        Parameterisation::Paper => Parameterisation::Reduced,
    }
}

/// The motion `x` of problem `from` (its spline variables first; a trailing z is ignored) as a
/// design point of problem `to`, with z = `z` appended when `to` has a z variable. Both must
/// share the basis (control points and duration); see the module doc for what is exact.
pub fn map_motion(from: &LiftProblem, x: &[f64], to: &LiftProblem, z: f64) -> Result<Vec<f64>> {
    let nf = from.n_free_per_dof();
    if nf != to.n_free_per_dof() || (from.duration_s - to.duration_s).abs() > 1e-12 {
        return Err(Error::input(
            "start from the other formulation",
            "control points / duration",
            format!(
                "the two problems must share the spline basis: {} and {} free numbers per DOF, durations {} s and {} s",
                nf,
                to.n_free_per_dof(),
                from.duration_s,
                to.duration_s
            ),
        ));
    }
    let n_from = from.n_spline_dofs() * nf;
    if x.len() < n_from {
        return Err(Error::input(
            "start from the other formulation",
            "motion",
            format!(
                "{} numbers given, the problem has {n_from} spline variables",
                x.len()
            ),
        ));
    }
    // The free numbers of each of the ten DOF (rows), from whichever DOF `from` drives.
    let mut per_dof: Vec<Option<&[f64]>> = vec![None; crate::model::NDOF];
    for (k, &d) in from.spline_dofs.iter().enumerate() {
        per_dof[d] = Some(&x[k * nf..(k + 1) * nf]);
    }
    let mut out = Vec::with_capacity(to.n_vars());
    let needs_fit = to.spline_dofs.iter().any(|d| per_dof[*d].is_none());
    let fitted = if needs_fit {
        fit_closed_form(from, x)?
    } else {
        Vec::new()
    };
    for &d in &to.spline_dofs {
        match per_dof[d] {
            Some(free) => out.extend_from_slice(free),
            None => out.extend_from_slice(&fitted[d * nf..(d + 1) * nf]),
        }
    }
    if to.z_index().is_some() {
        out.push(z);
    }
    Ok(out)
}

/// The free numbers (per DOF, DOF-major over all ten) of splines fitted by least squares on
/// `from`'s time grid to the closed-form 10-DOF trajectory of its six driven joints
/// ([`full_state`] at each grid point, feet flat with the ankle at z = 0).
fn fit_closed_form(from: &LiftProblem, x: &[f64]) -> Result<Vec<f64>> {
    use crate::model::NDOF;
    let nf = from.n_free_per_dof();
    let n_ctrl = from.grid.n_ctrl();
    let ctrl = from.control_points(x);
    let k_points = from.n_points();
    // The design matrix over free numbers: basis values folded through the zero-end-velocity
    // map (control point i copies free number free_index(i)).
    let mut a = nalgebra::DMatrix::<f64>::zeros(k_points, nf);
    let mut b = nalgebra::DMatrix::<f64>::zeros(k_points, NDOF);
    let zero = [0.0; NFREE];
    for k in 0..k_points {
        let row = from.grid.row(k);
        for (j, i) in row.range().enumerate() {
            a[(k, from.zev.free_index(i))] += row.values[j];
        }
        let q6: [f64; NFREE] = std::array::from_fn(|j| {
            let k6 = from
                .spline_dofs
                .iter()
                .position(|&d| d == FIRST_FREE + j)
                .expect("both formulations drive the six joints");
            from.grid.eval(k, &ctrl[k6 * n_ctrl..(k6 + 1) * n_ctrl]).0
        });
        let q = full_state(&from.model, &q6, &zero, &zero).q;
        for d in 0..NDOF {
            b[(k, d)] = q[d];
        }
    }
    let fit = (a.transpose() * &a)
        .cholesky()
        .ok_or_else(|| {
            Error::input(
                "start from the other formulation",
                "grid",
                "too few grid points to fit the closed-form DOF".to_string(),
            )
        })?
        .solve(&(a.transpose() * b));
    let mut out = vec![0.0; NDOF * nf];
    for d in 0..NDOF {
        for f in 0..nf {
            out[d * nf + f] = fit[(f, d)];
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lifting::formulation::{problem_for_task, Goal};
    use crate::lifting::Task;

    fn task(formulation: Parameterisation) -> Task {
        let mut t = Task::from_file(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/task.toml"
        )))
        .unwrap();
        t.optimisation.formulation = formulation;
        t
    }

    #[test]
    fn paper_to_reduced_copies_the_six_joints_and_back_again_keeps_them() {
        let reduced = problem_for_task(&task(Parameterisation::Reduced), Goal::MinZ).unwrap();
        let paper = problem_for_task(&task(Parameterisation::Paper), Goal::MinZ).unwrap();
        let xr = reduced.initial_guess(0.3);
        let xp = map_motion(&reduced, &xr, &paper, 0.3).unwrap();
        assert_eq!(xp.len(), paper.n_vars());
        let back = map_motion(&paper, &xp, &reduced, 0.3).unwrap();
        assert_eq!(
            back, xr,
            "the six joints' free numbers and z survive the round trip"
        );
    }

    #[test]
    fn a_mapped_motion_keeps_the_feet_on_the_ground_within_millimetres() {
        let reduced = problem_for_task(&task(Parameterisation::Reduced), Goal::MinZ).unwrap();
        let paper = problem_for_task(&task(Parameterisation::Paper), Goal::MinZ).unwrap();
        // A non-trivial motion: the start with the interior free numbers perturbed.
        let mut xr = reduced.initial_guess(0.0);
        let nf = reduced.n_free_per_dof();
        for (i, v) in xr.iter_mut().enumerate().take(reduced.n_spline_dofs() * nf) {
            if i % nf != 0 && i % nf != nf - 1 {
                *v += 0.05 * ((i as f64) * 1.7).sin();
            }
        }
        let xp = map_motion(&reduced, &xr, &paper, 0.0).unwrap();
        let contact = paper
            .violations(&xp)
            .into_iter()
            .find(|(f, _)| *f == crate::lifting::Family::FootContact)
            .map(|(_, v)| v)
            .unwrap();
        // 1.5 mm measured (2026-12-15): the fit is a start, the paper solve closes the rest.
        assert!(contact < 0.005, "foot contact off by {contact} m");
    }

    #[test]
    fn problems_of_other_bases_are_refused() {
        let reduced = problem_for_task(&task(Parameterisation::Reduced), Goal::MinZ).unwrap();
        let mut t = task(Parameterisation::Paper);
        t.optimisation.control_points += 1;
        let paper = problem_for_task(&t, Goal::MinZ).unwrap();
        let e = map_motion(&reduced, &reduced.initial_guess(0.0), &paper, 0.0).unwrap_err();
        assert!(e.to_string().contains("share the spline basis"), "{e}");
    }
}
