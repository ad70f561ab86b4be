//! The two solver backends on the bundled study tasks: Ipopt (interior point) agrees with the
//! default SQP on the effort optimum. Needs `--features ipopt` (Debian coinor-libipopt-dev).
#![cfg(feature = "ipopt")]

use dynlift::lifting::{predict, PredictOptions, Task};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::solver::Backend;
use std::path::Path;

#[test]
fn sqp_and_ipopt_reach_the_same_optimum_on_the_bundled_tasks() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let (mut same_cold, mut n) = (0, 0);
    for i in 1..=19 {
        let task = Task::from_file(&dir.join(format!("s{i:02}.toml"))).unwrap();
        // A comfortably feasible strength: 0.3 above the task's z*.
        let r = find_percentile(&task, &SearchSettings::for_task(&task, Method::Direct).unwrap()).unwrap();
        let z = r.z.unwrap() + 0.3;
        let mut options = PredictOptions::from_task(&task).unwrap();
        let sqp = predict(&task, z, &options, None).unwrap();
        assert!(sqp.is_feasible(), "s{i:02}: SQP {:?}", sqp.status);
        options.solver.backend = Backend::Ipopt;
        // Ipopt started at the SQP optimum stays there: the SQP point is a KKT point for Ipopt.
        let at = predict(&task, z, &options, Some(&sqp.x)).unwrap();
        assert!(at.is_feasible(), "s{i:02}: Ipopt from the SQP optimum {:?}", at.status);
        let rel = (at.effort - sqp.effort).abs() / sqp.effort;
        assert!(rel < 1e-4, "s{i:02}: Ipopt {} vs SQP {} from the same point", at.effort, sqp.effort);
        // From the same cold start both usually find the same local optimum.
        let cold = predict(&task, z, &options, None).unwrap();
        n += 1;
        if cold.is_feasible() && (cold.effort - sqp.effort).abs() / sqp.effort < 1e-3 {
            same_cold += 1;
        } else {
            eprintln!("s{i:02}: cold Ipopt {:?} effort {} vs SQP {}", cold.status, cold.effort, sqp.effort);
        }
    }
    eprintln!("same local optimum from the cold start: {same_cold} of {n}");
    assert!(same_cold * 10 >= n * 7, "only {same_cold} of {n} cold starts agree");
}
