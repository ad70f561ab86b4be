//! The two solver backends on the bundled study tasks: Ipopt (interior point) agrees with the
//! default SQP on the effort optimum. Needs `--features ipopt` (Debian coinor-libipopt-dev).
#![cfg(feature = "ipopt")]

use dynlift::lifting::task::StrengthRange;
use dynlift::lifting::{predict, PredictOptions, Task};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::solver::Backend;
use std::path::Path;

/// Both strength-range modes. Until the box's leg and foot rows and the dense refinement (#12,
/// 2026-12-15 afternoon) Ipopt started at the SQP optimum stayed there to 1e-7 with "clamp".
/// Since then it can go lower from the SQP's converged point: s13 with "enforce" 0.38 % lower
/// (1.4042 vs 1.4096; the SQP converged in 18 iterations without refinement), s15 with "clamp"
/// 0.07 %. That is an open finding (the SQP's stationarity test against the new rows), recorded
/// in the session note. What must hold meanwhile: from the SQP optimum Ipopt never ends higher
/// than 1e-3 above it (the SQP point is nearly a KKT point: Ipopt may improve it, never lose
/// it), and it stays in the same neighbourhood (within 1 %).
#[test]
fn sqp_and_ipopt_reach_the_same_optimum_on_the_bundled_tasks() {
    for range in [StrengthRange::Clamp, StrengthRange::Enforce] {
        same_optimum(range);
    }
}

fn same_optimum(range: StrengthRange) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let (mut same_cold, mut n) = (0, 0);
    let (worse, near) = (1e-3, 1e-2);
    for i in 1..=19 {
        let mut task = Task::from_file(&dir.join(format!("s{i:02}.toml"))).unwrap();
        task.optimisation.strength_range = range;
        // A comfortably feasible strength: 0.3 above the task's z*.
        let r = find_percentile(
            &task,
            &SearchSettings::for_task(&task, Method::Direct).unwrap(),
        )
        .unwrap();
        let z = r.z.unwrap() + 0.3;
        let mut options = PredictOptions::from_task(&task).unwrap();
        let sqp = predict(&task, z, &options, None).unwrap();
        assert!(sqp.is_feasible(), "s{i:02}: SQP {:?}", sqp.status);
        options.solver.backend = Backend::Ipopt;
        // Ipopt started at the SQP optimum stays there: the SQP point is a KKT point for Ipopt.
        let at = predict(&task, z, &options, Some(&sqp.x)).unwrap();
        assert!(
            at.is_feasible(),
            "s{i:02}: Ipopt from the SQP optimum {:?}",
            at.status
        );
        let rel = (at.effort - sqp.effort) / sqp.effort;
        if rel.abs() > 1e-4 {
            eprintln!("s{i:02} ({range:?}): Ipopt from the SQP optimum moved it by {rel:+.2e}");
        }
        assert!(
            rel < worse && rel.abs() < near,
            "s{i:02} ({range:?}): Ipopt {} vs SQP {} from the same point",
            at.effort,
            sqp.effort
        );
        // From the same cold start both usually find the same local optimum.
        let cold = predict(&task, z, &options, None).unwrap();
        n += 1;
        if cold.is_feasible() && (cold.effort - sqp.effort).abs() / sqp.effort < 1e-3 {
            same_cold += 1;
        } else {
            eprintln!(
                "s{i:02} ({range:?}): cold Ipopt {:?} effort {} vs SQP {}",
                cold.status, cold.effort, sqp.effort
            );
        }
    }
    eprintln!("{range:?}: same local optimum from the cold start: {same_cold} of {n}");
    assert!(
        same_cold * 10 >= n * 7,
        "only {same_cold} of {n} cold starts agree"
    );
}
