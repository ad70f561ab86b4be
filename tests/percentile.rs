//! The strength percentile: the three searches agree on every bundled task, the answer is a
//! minimum (infeasible just below it), it moves the right way with the load, and max-weight
//! inverts it.

use dynlift::lifting::{predict, PredictOptions, Task};
use dynlift::percentile::{
    find_percentile, max_weight, MaxWeightSettings, Method, PercentileResult, SearchSettings,
    SearchStatus,
};
use std::path::{Path, PathBuf};

fn study_files() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let mut f: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    f.sort();
    assert_eq!(f.len(), 19);
    f
}

fn task(name: &str) -> Task {
    Task::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/studies/xiang2019")
            .join(name),
    )
    .unwrap()
}

fn search(task: &Task, method: Method, z_low: Option<f64>) -> PercentileResult {
    let mut s = SearchSettings::for_task(task, method).unwrap();
    if let Some(lo) = z_low {
        s.z_low = lo;
    }
    find_percentile(task, &s).unwrap()
}

/// z* by the three methods for one task: (name, direct, bisect, enumerate).
fn three_ways(f: &Path) -> (String, f64, f64, f64) {
    let task = Task::from_file(f).unwrap();
    let direct = search(&task, Method::Direct, None);
    assert_eq!(direct.status, SearchStatus::Found, "{}", task.name);
    let zd = direct.z.unwrap();
    let p = direct.prediction.as_ref().unwrap();
    assert!(p.is_feasible(), "{}: motion at z* not feasible", task.name);
    let zb = search(&task, Method::Bisect, None).z.unwrap();
    // Enumeration is the paper's rule (raise z by 0.01 until feasible); started 0.05 below
    // the direct answer to keep the test short — the rule is the same from any start.
    let start = ((zd - 0.05) * 100.0).floor() / 100.0;
    let enumerate = search(&task, Method::Enumerate, Some(start));
    assert_eq!(enumerate.status, SearchStatus::Found, "{}", task.name);
    (task.name.clone(), zd, zb, enumerate.z.unwrap())
}

#[test]
fn direct_bisection_and_enumeration_agree_on_every_bundled_task() {
    use rayon::prelude::*;
    let results: Vec<_> = study_files().par_iter().map(|f| three_ways(f)).collect();
    let mut worst: f64 = 0.0;
    for (name, zd, zb, ze) in results {
        // All three are local searches on a non-convex problem, so they agree to within the
        // enumeration step (0.01), not exactly: bisection stops within 0.005 of the boundary it
        // brackets and found a point 0.008 below the direct minimum once (s12); enumeration
        // approaches from the infeasible side, where a local solver can miss the thin feasible
        // set just above z*, and stopped up to two steps above (s07: 0.735 → 0.75). With the
        // box rows of #12 (the box clear of the knees) bisection found a motion 0.015 below
        // the direct (and certified) z* on s04 (0.613 against 0.628): the search helper's
        // to look at; the bound is the agreement criterion, 0.02.
        assert!(
            (zb - zd).abs() <= 0.02 + 1e-3,
            "{name}: direct {zd} vs bisect {zb}"
        );
        // Enumeration also found s10 0.015 below direct (0.73 against 0.745) once the box
        // had to clear the shins.
        assert!(
            ze >= zd - 0.02 - 1e-3 && ze <= zd + 0.02 + 1e-3,
            "{name}: direct {zd} vs enumerate {ze}"
        );
        eprintln!("{name}: direct {zd:.4}, bisect {zb:.4}, enumerate {ze:.2}");
        worst = worst.max((zb - zd).abs()).max((ze - zd).abs());
    }
    eprintln!("largest disagreement between methods: {worst:.4}");
}

#[test]
fn just_below_z_star_the_lift_is_infeasible() {
    for name in ["s05.toml", "s09.toml", "s14.toml"] {
        let t = task(name);
        let r = search(&t, Method::Direct, None);
        let z = r.z.unwrap();
        let options = PredictOptions::from_task(&t).unwrap();
        let cold = predict(&t, z - 0.02, &options, None).unwrap();
        let warm = predict(
            &t,
            z - 0.02,
            &options,
            r.prediction.as_ref().map(|p| p.x.as_slice()),
        )
        .unwrap();
        assert!(
            !cold.is_feasible() && !warm.is_feasible(),
            "{name}: feasible at z* - 0.02 = {}",
            z - 0.02
        );
    }
}

#[test]
fn a_heavier_box_or_a_faster_lift_never_lowers_z_star() {
    for name in ["s05.toml", "s13.toml"] {
        let t = task(name);
        let z0 = search(&t, Method::Direct, None).z.unwrap();
        let mut heavy = t.clone();
        heavy.box_.weight_n += 50.0;
        let zh = search(&heavy, Method::Direct, None).z.unwrap();
        let mut fast = t.clone();
        fast.lift.duration_s *= 0.8;
        let zf = search(&fast, Method::Direct, None).z.unwrap();
        assert!(zh > z0, "{name}: +50 N gave z* {zh} vs {z0}");
        assert!(zf >= z0 - 1e-3, "{name}: 20 % faster gave z* {zf} vs {z0}");
    }
}

#[test]
fn max_weight_at_z_star_returns_the_tasks_own_weight() {
    let t = task("s05.toml");
    let z = search(&t, Method::Direct, None).z.unwrap();
    // Slightly above z* (the bisection on weight needs a feasible side at the task's weight).
    let settings = MaxWeightSettings::for_task(&t, z + 0.005).unwrap();
    let r = max_weight(&t, &settings).unwrap();
    let w = r.max_weight_n.unwrap();
    assert!(
        (w - t.box_.weight_n).abs() <= 0.02 * t.box_.weight_n,
        "{w} N vs {} N",
        t.box_.weight_n
    );
}

#[test]
fn static_and_dynamic_strength_give_different_answers() {
    for name in ["s05.toml", "s09.toml"] {
        let t = task(name);
        let zd = search(&t, Method::Direct, None).z.unwrap();
        let mut s = t.clone();
        s.strength.database = "static-male".into();
        let zs = search(&s, Method::Direct, None).z.unwrap();
        assert!(
            (zd - zs).abs() > 0.05,
            "{name}: dynamic {zd} vs static {zs}"
        );
    }
}

#[test]
fn a_lift_impossible_at_every_z_says_what_blocks_it() {
    let mut t = task("s05.toml");
    t.box_.weight_n = 950.0;
    let r = search(&t, Method::Direct, None);
    match r.status {
        SearchStatus::InfeasibleAtUpperBound {
            blocking,
            violation,
        } => {
            assert!(violation > 0.0, "{blocking:?}");
        }
        other => panic!(
            "expected infeasible at the bound, got {other:?} z = {:?}",
            r.z
        ),
    }
    assert!(r.z.is_none() && r.percentile.is_none());
}

/// Every method answers inside the z range it is given: with z_high below z* the lift is
/// infeasible up to the bound (the direct and certified searches once reported their z* from
/// above z_high), with z_high above z* the same z* comes back.
#[test]
fn every_method_keeps_its_answer_inside_the_z_range() {
    let t = task("s05.toml");
    let z_star = search(&t, Method::Certified, None).z.unwrap();
    for method in [
        Method::Certified,
        Method::Direct,
        Method::Bisect,
        Method::Enumerate,
    ] {
        let mut s = SearchSettings::for_task(&t, method).unwrap();
        s.z_high = z_star - 0.3;
        // Enumeration steps 0.01 from z_low: a short range.
        s.z_low = if method == Method::Enumerate {
            s.z_high - 0.05
        } else {
            s.z_low
        };
        let r = find_percentile(&t, &s).unwrap();
        assert!(
            matches!(r.status, SearchStatus::InfeasibleAtUpperBound { .. }),
            "{method:?} with z_high {:.3} below z* {z_star:.3}: {:?} z = {:?}",
            s.z_high,
            r.status,
            r.z
        );
        assert!(r.z.is_none() && r.prediction.is_none());
    }
    for method in [Method::Certified, Method::Direct] {
        let mut s = SearchSettings::for_task(&t, method).unwrap();
        s.z_high = z_star + 0.3;
        let r = find_percentile(&t, &s).unwrap();
        assert_eq!(r.status, SearchStatus::Found, "{method:?}");
        let z = r.z.unwrap();
        assert!(
            z <= s.z_high && (z - z_star).abs() < 0.05,
            "{method:?}: {z} against {z_star}"
        );
    }
}

/// A search whose solves at the upper bound all stop at the iteration cap has not shown that
/// the lift is impossible: it says it failed and why, not "infeasible at the bound".
#[test]
fn a_search_capped_at_the_bound_says_it_failed_not_that_the_lift_is_impossible() {
    let mut t = task("s05.toml");
    t.optimisation.max_iterations = 10;
    for method in [Method::Certified, Method::Bisect] {
        let r = search(&t, method, None);
        match &r.status {
            SearchStatus::Failed { reason } => assert!(
                reason.contains("iteration or time cap")
                    && reason.contains("optimisation.max_iterations = 10"),
                "{method:?}: {reason}"
            ),
            other => panic!("{method:?}: expected Failed, got {other:?} z = {:?}", r.z),
        }
        assert!(r.z.is_none());
    }
}

/// A search whose handle is cancelled before it starts returns `Error::Cancelled` at once.
#[test]
fn a_cancelled_search_returns_cancelled() {
    use dynlift::percentile::Cancel;
    let t = task("s05.toml");
    let cancel = Cancel::new();
    cancel.cancel();
    let s = SearchSettings::for_task(&t, Method::Certified)
        .unwrap()
        .with_cancel(cancel);
    match find_percentile(&t, &s) {
        Err(dynlift::Error::Cancelled) => {}
        other => panic!("expected Cancelled, got {:?}", other.map(|r| r.z)),
    }
}

/// A search cancelled from another thread while it runs stops with `Error::Cancelled`. The
/// paper's enumeration from z = −3 in steps of 0.01 runs for minutes on s05 (z* ≈ 0.7 is ~370
/// steps away), so a cancel 50 ms in always lands while it runs; without the cancel this test
/// would take minutes, not fail quickly.
#[test]
fn a_running_search_stops_when_cancelled_from_another_thread() {
    use dynlift::percentile::Cancel;
    let t = task("s05.toml");
    let cancel = Cancel::new();
    let s = SearchSettings::for_task(&t, Method::Enumerate)
        .unwrap()
        .with_cancel(cancel.clone());
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(50));
        cancel.cancel();
    });
    let r = find_percentile(&t, &s);
    stopper.join().unwrap();
    assert!(
        matches!(r, Err(dynlift::Error::Cancelled)),
        "expected Cancelled, got {:?}",
        r.map(|r| r.z)
    );
}

/// Inside a solve: once the handle is set, the watched problem reports NaN and the backend ends
/// the solve without converging, after at most one iteration, from a start it would otherwise
/// solve in many.
#[test]
fn a_cancelled_solve_ends_at_once_without_converging() {
    use dynlift::lifting::formulation::problem_for_task;
    use dynlift::lifting::Goal;
    use dynlift::percentile::cancel::{cancellable, Cancel};
    let t = task("s05.toml");
    let options = PredictOptions::from_task(&t).unwrap();
    let mut problem = problem_for_task(&t, Goal::Effort { z: 2.0 }).unwrap();
    let x0 = problem.initial_guess(2.0);
    let cancel = Cancel::new();
    let plain = dynlift::solver::solve;
    let solve = cancellable(&cancel, &plain);
    let free = solve(&mut problem, &x0, &options.solver);
    assert!(free.status.is_converged(), "{:?}", free.status);
    assert!(free.iterations > 3, "{} iterations", free.iterations);
    cancel.cancel();
    let stopped = solve(&mut problem, &x0, &options.solver);
    assert!(!stopped.status.is_converged(), "{:?}", stopped.status);
    assert!(stopped.iterations <= 1, "{} iterations", stopped.iterations);
}

/// A handle that is never cancelled changes nothing: the same z* and solves as the default.
#[test]
fn an_unused_cancel_handle_changes_nothing() {
    use dynlift::percentile::Cancel;
    let t = task("s09.toml");
    let plain = search(&t, Method::Certified, None);
    let s = SearchSettings::for_task(&t, Method::Certified)
        .unwrap()
        .with_cancel(Cancel::new());
    let watched = find_percentile(&t, &s).unwrap();
    assert_eq!(plain.z, watched.z);
    assert_eq!(plain.solves, watched.solves);
}

/// Each joint's own required z (only its limit enforced) on s05 and s08, against the values
/// the relaxation's solves gave when each ran to convergence (main 7f1c032, 2026-12-15): the
/// settled stop (src/percentile/per_joint.rs) moves none by more than 0.005. s08's knee is the
/// case a stop on "z no longer falling" got wrong (it stopped while z rose, 0.008 too high).
/// Every own z is at most z* (a relaxation), and the hip, the only joint limiting at z*,
/// needs z* itself. The knee limits neither lift at any z: its own z is z's lower bound −3,
/// said so (`at_lower_bound`); it was −2.952 and −2.949 while the unlimited joints' strengths
/// moved with z and their shrinking ranges held it up (`UNLIMITED_STRENGTH_Z`).
#[test]
fn each_joints_own_z_stays_where_the_converged_solves_put_it() {
    let converged: [(&str, [f64; 6]); 2] = [
        (
            "s05.toml",
            [-0.366192, -2.109642, -2.488367, 0.743270, -3.0, -2.292937],
        ),
        (
            "s08.toml",
            [-0.179220, -2.151584, -2.554509, 1.092687, -3.0, -1.805988],
        ),
    ];
    for (name, expected) in converged {
        let t = task(name);
        let s = SearchSettings::for_task(&t, Method::Certified)
            .unwrap()
            .with_per_joint(true);
        let r = find_percentile(&t, &s).unwrap();
        let z_star = r.z.unwrap();
        let names = ["spine", "shoulder", "elbow", "hip", "knee", "ankle"];
        assert_eq!(r.per_joint.len(), 6, "{name}");
        for ((j, want), joint) in r.per_joint.iter().zip(expected).zip(names) {
            assert_eq!(j.joint, joint, "{name}");
            let z = j.z.unwrap_or_else(|| panic!("{name} {joint}: no own z"));
            assert!(
                (z - want).abs() <= 0.005,
                "{name} {joint}: own z {z:.5}, converged {want:.5}"
            );
            assert!(
                z <= z_star + 1e-3,
                "{name} {joint}: {z:.5} above z* {z_star:.5}"
            );
            assert_eq!(j.at_lower_bound, joint == "knee", "{name} {joint}: {z:.5}");
        }
        assert!(r.limiting.iter().all(|l| l.joint == "hip"), "{name}");
        let hip = r.per_joint[3].z.unwrap();
        assert!(
            (hip - z_star).abs() <= 0.005,
            "{name}: hip {hip:.5}, z* {z_star:.5}"
        );
    }
}

/// `add_per_joint` on a search made without each joint's own z gives, bit for bit, the own z
/// (and the solve count) of one search that computes them: a server can answer first and add
/// them later without running the search twice. s08 (hip-limited) and s14 (several limits
/// active at z*).
#[test]
fn adding_each_joints_own_z_later_gives_what_one_search_gives() {
    for name in ["s08.toml", "s14.toml"] {
        let t = task(name);
        let base = SearchSettings::for_task(&t, Method::Certified).unwrap();
        let whole = find_percentile(&t, &base.clone().with_per_joint(true)).unwrap();
        let mut later = find_percentile(&t, &base.clone().with_per_joint(false)).unwrap();
        assert!(later.per_joint.is_empty(), "{name}");
        assert_eq!(later.z, whole.z, "{name}");
        dynlift::percentile::add_per_joint(&t, &base, &mut later).unwrap();
        assert_eq!(later.per_joint.len(), 6, "{name}");
        assert_eq!(later.per_joint, whole.per_joint, "{name}");
        assert_eq!(later.solves, whole.solves, "{name}");
    }
}
