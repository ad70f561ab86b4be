//! The two solver backends on the bundled study tasks: Ipopt (interior point) agrees with the
//! default SQP on the effort optimum. Needs `--features ipopt` (Debian coinor-libipopt-dev).
#![cfg(feature = "ipopt")]

use dynlift::lifting::task::StrengthRange;
use dynlift::lifting::{predict, PredictOptions, Task};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::solver::Backend;
use std::path::Path;

/// Both strength-range modes: with "clamp" Ipopt started at the SQP optimum stays there (to
/// 1e-4 in effort). With "enforce" (the default) the range rows make some optima degenerate
/// (s10: a joint at its valid range's edge and at its strength limit together); Ipopt's barrier
/// then leaves the SQP point and converges nearby (1.5e-4 higher on s10, measured 2026-12-15),
/// so there it must never find a lower effort than the SQP and stay within 1e-3.
#[test]
fn sqp_and_ipopt_reach_the_same_optimum_on_the_bundled_tasks() {
    for range in [StrengthRange::Clamp, StrengthRange::Enforce] {
        same_optimum(range);
    }
}

fn same_optimum(range: StrengthRange) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let (mut same_cold, mut n) = (0, 0);
    let stay = match range {
        StrengthRange::Clamp => 1e-4,
        StrengthRange::Enforce => 1e-3,
    };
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
        let rel = (at.effort - sqp.effort).abs() / sqp.effort;
        assert!(
            rel < stay && at.effort > sqp.effort * (1.0 - 1e-4),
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
