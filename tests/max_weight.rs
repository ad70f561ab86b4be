//! The max-weight search (issue #14): the default root-find on z*(W) − z (`secant`) against the
//! bisection on the weight (`bisect`) on study and random tasks, the answer's evidence (a
//! motion feasible by dynlift's own check at the answer, the infeasible weight just above),
//! the edges of the weight range, and bad input.

use dynlift::lifting::predict::{checked_point, PredictOptions, TaskProblems};
use dynlift::lifting::{Goal, Task};
use dynlift::percentile::{max_weight, MaxWeightMethod, MaxWeightResult, MaxWeightSettings};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::path::Path;

mod common;

/// Width of the final bracket the agreement test asks both searches for, N.
const TOLERANCE_N: f64 = 0.5;

fn study(name: &str) -> Task {
    Task::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/studies/xiang2019")
            .join(name),
    )
    .unwrap()
}

fn example_task() -> Task {
    Task::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml")).unwrap()
}

/// `n` random valid tasks (seeded: the same on every run): stature 1.6–1.95 m, mass 55–105 kg,
/// box 20–300 N, duration 0.9–2.5 s, hands 0.3–0.55 m forward, from 0.05–0.4 m up to
/// 0.8–1.3 m, no tracked postures. A draw the task check rejects is drawn again.
fn random_tasks(n: usize) -> Vec<Task> {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut out = Vec::new();
    while out.len() < n {
        let text = format!(
            "name = \"random-weight-{}\"\n\
             [subject]\nstature_m = {:.3}\nmass_kg = {:.1}\nsex = \"male\"\n\
             [box]\nweight_n = {:.1}\n\
             [lift]\nduration_s = {:.2}\n\
             hand_start = {{ z_m = {:.3}, y_m = {:.3} }}\n\
             hand_end = {{ z_m = {:.3}, y_m = {:.3} }}\n",
            out.len(),
            rng.random_range(1.6..1.95),
            rng.random_range(55.0..105.0),
            rng.random_range(20.0..300.0),
            rng.random_range(0.9..2.5),
            rng.random_range(0.3..0.55),
            rng.random_range(0.05..0.4),
            rng.random_range(0.3..0.55),
            rng.random_range(0.8..1.3),
        );
        if let Ok(task) = Task::from_toml_str(&text, "random task") {
            out.push(task);
        }
    }
    out
}

fn search(task: &Task, z: f64, method: MaxWeightMethod) -> MaxWeightResult {
    let settings = MaxWeightSettings::for_task(task, z)
        .unwrap()
        .with_weights(1000.0, TOLERANCE_N)
        .unwrap()
        .with_method(method);
    max_weight(task, &settings).unwrap()
}

/// The answer's own evidence: its motion passes dynlift's check again, on a problem built
/// afresh at the answer's weight and z; the bracket's infeasible end lies above it within the
/// tolerance; every probe's verdict is on the right side of the answer.
fn assert_evidence(task: &Task, r: &MaxWeightResult) {
    let w = r.max_weight_n.expect("a feasible weight");
    let p = r.prediction.as_ref().expect("a motion at the answer");
    assert!(p.is_feasible(), "{}: {:?}", task.name, p.status);
    let mut t = task.clone();
    t.box_.weight_n = w;
    let problem = TaskProblems::new(&t)
        .unwrap()
        .problem(Goal::Effort { z: r.z })
        .unwrap();
    let options = PredictOptions::from_task(&t).unwrap();
    let again = checked_point(&problem, p.x.clone(), &options);
    assert!(
        again.is_feasible(),
        "{}: the motion at {w} N fails dynlift's check at z = {}: {:?}",
        task.name,
        r.z,
        again.violations
    );
    let b = r.bracket.as_ref().expect("a bracket");
    assert_eq!(b.feasible_n, w);
    if let Some(hi) = b.infeasible_n {
        assert!(
            hi > w && hi - w <= TOLERANCE_N + 1e-9,
            "{}: bracket [{w}, {hi}]",
            task.name
        );
        if let Some(zs) = b.infeasible_z_star {
            assert!(zs > r.z, "{}: z*({hi}) = {zs} at z = {}", task.name, r.z);
        }
    }
    for probe in &r.probes {
        if probe.feasible {
            assert!(probe.weight_n <= w, "{}: {probe:?} above {w}", task.name);
        } else if let Some(hi) = b.infeasible_n {
            assert!(probe.weight_n >= hi, "{}: {probe:?} below {hi}", task.name);
        }
        if let (true, Some(zs)) = (r.method == MaxWeightMethod::Secant, probe.z_star) {
            assert_eq!(probe.feasible, zs <= r.z, "{}: {probe:?}", task.name);
        }
    }
    assert!(r.solves >= r.probes.len(), "{}", task.name);
}

/// One agreement case: task, z, the secant's and the bisection's weight (N) and solves.
type Row = (String, f64, Option<f64>, Option<f64>, usize, usize);

#[test]
fn secant_and_bisection_agree_on_study_and_random_tasks() {
    let mut cases: Vec<(Task, f64)> = ["s01.toml", "s05.toml", "s09.toml", "s13.toml", "s18.toml"]
        .iter()
        .map(|n| (study(n), 0.0))
        .collect();
    cases.extend(random_tasks(4).into_iter().zip([0.0, 0.5, -0.5, 1.0]));
    let rows: Vec<Row> = cases
        .par_iter()
        .map(|(task, z)| {
            let secant = search(task, *z, MaxWeightMethod::Secant);
            let bisect = search(task, *z, MaxWeightMethod::Bisect);
            if secant.max_weight_n.is_some() {
                assert_evidence(task, &secant);
            }
            if bisect.max_weight_n.is_some() {
                assert_evidence(task, &bisect);
            }
            (
                task.name.clone(),
                *z,
                secant.max_weight_n,
                bisect.max_weight_n,
                secant.solves,
                bisect.solves,
            )
        })
        .collect();
    for (name, z, a, b, sa, sb) in &rows {
        println!("{name} z = {z}: secant {a:?} N ({sa} solves), bisect {b:?} N ({sb} solves)");
    }
    for (name, z, a, b, _, _) in &rows {
        match (a, b) {
            (Some(a), Some(b)) => assert!(
                (a - b).abs() <= TOLERANCE_N,
                "{name} at z = {z}: secant {a} N, bisect {b} N"
            ),
            (None, None) => {}
            _ => panic!("{name} at z = {z}: secant {a:?}, bisect {b:?}"),
        }
    }
    assert!(
        rows.iter().filter(|r| r.2.is_some()).count() >= 7,
        "most cases have a feasible weight: {rows:?}"
    );
}

#[test]
fn the_heaviest_box_grows_with_strength_and_its_own_task_is_inside() {
    let task = example_task();
    let w: Vec<f64> = [-0.5, 0.0, 1.0]
        .iter()
        .map(|z| {
            let r = search(&task, *z, MaxWeightMethod::Secant);
            assert_evidence(&task, &r);
            assert!(r.effort_optimal, "z = {z}: {}", r.certainty);
            r.max_weight_n.unwrap()
        })
        .collect();
    assert!(w[0] < w[1] && w[1] < w[2], "{w:?}");
    // The task's own 233.73 N needs z* ≈ 0.74: lighter at z = 0, heavier at z = 1.
    assert!(
        w[1] < task.box_.weight_n && w[2] > task.box_.weight_n,
        "{w:?}"
    );
}

/// random-016 of tests/random_tasks.rs (a 1.50 m, 104.8 kg man, 136 N, 1.22 s): the minimum-z
/// solve from its one start puts the task's own box at z = −1.396, the certified percentile
/// search at z* = −1.605.
const RANDOM_016: &str = r#"
name = "random-016"
[subject]
stature_m = 1.501
mass_kg = 104.8
sex = "male"
[box]
weight_n = 136.0
depth_m = 0.3
height_m = 0.25
[lift]
duration_s = 1.22
hand_start = { z_m = 0.331, y_m = 0.155 }
hand_end = { z_m = 0.291, y_m = 0.845 }
"#;

#[test]
fn above_the_tasks_own_percentile_the_heaviest_box_is_at_least_the_tasks_own() {
    // Before: max-weight at z* + 0.1 gave 104.9 N for this 136 N task (9 of 58 random tasks
    // had the task's own box above their answer); the secant's own-weight probe is now decided
    // by the certified search `percentile` runs.
    let task = Task::from_toml_str(RANDOM_016, "random-016").unwrap();
    let settings = dynlift::percentile::SearchSettings::for_task(
        &task,
        dynlift::percentile::Method::Certified,
    )
    .unwrap();
    let p = dynlift::percentile::find_percentile(&task, &settings).unwrap();
    let z_star = p.z.expect("random-016 has a z*");
    let r = search(&task, z_star + 0.1, MaxWeightMethod::Secant);
    let w = r.max_weight_n.expect("a heaviest box");
    assert!(
        w >= task.box_.weight_n,
        "at z = z* + 0.1 = {:.3} the heaviest box is {w:.1} N, below the task's own {} N",
        z_star + 0.1,
        task.box_.weight_n
    );
    let own = &r.probes[0];
    assert_eq!(own.weight_n, task.box_.weight_n);
    assert!(own.certified && own.feasible, "{own:?}");
    assert!(
        (own.z_star.unwrap() - z_star).abs() < 1e-9,
        "{own:?} against z* {z_star}"
    );
    assert_evidence(&task, &r);
}

#[test]
fn a_feasible_top_of_the_range_is_the_answer_without_an_infeasible_end() {
    let task = example_task();
    let settings = MaxWeightSettings::for_task(&task, 0.0)
        .unwrap()
        .with_weights(60.0, TOLERANCE_N)
        .unwrap();
    let r = max_weight(&task, &settings).unwrap();
    assert_eq!(r.max_weight_n, Some(60.0));
    let b = r.bracket.unwrap();
    assert_eq!(b.infeasible_n, None);
    assert!(r.prediction.unwrap().is_feasible());
    assert!(
        r.certainty.contains("top of the search range"),
        "{}",
        r.certainty
    );
}

#[test]
fn no_weight_when_not_even_the_empty_handed_lift_is_possible() {
    // The example needs z ≈ −1.09 without a box: at z = −3 nothing is feasible, and both
    // searches say so with what blocks the lift.
    let task = example_task();
    for method in [MaxWeightMethod::Secant, MaxWeightMethod::Bisect] {
        let r = search(&task, -3.0, method);
        assert_eq!(r.max_weight_n, None, "{method:?}");
        assert!(r.bracket.is_none());
        let (family, violation) = r.blocking_without_box.expect("what blocks the lift");
        assert!(violation > 0.0, "{method:?}: {family:?} {violation}");
        assert!(
            r.certainty.contains("even without a box"),
            "{}",
            r.certainty
        );
    }
}

#[test]
fn bad_input_is_refused_with_the_field_and_its_range() {
    let task = example_task();
    let e = MaxWeightSettings::for_task(&task, 0.0)
        .unwrap()
        .with_weights(1000.0, 0.0)
        .unwrap_err();
    assert!(e.is_input() && e.to_string().contains("tolerance_n"), "{e}");
    let (code, _, err) = common::dynlift(&[
        "max-weight",
        &common::example(),
        "--z",
        "0",
        "--method",
        "golden",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("secant") && err.contains("bisect"), "{err}");
    // The web app's request: the method by name, the default when left out, others refused.
    let base = serde_json::json!({ "task": task, "z": 0.0 });
    let r: dynlift::api::MaxWeightRequest = serde_json::from_value(base.clone()).unwrap();
    assert_eq!(r.method, MaxWeightMethod::Secant);
    let mut v = base.clone();
    v["method"] = "bisect".into();
    let r: dynlift::api::MaxWeightRequest = serde_json::from_value(v).unwrap();
    assert_eq!(r.method, MaxWeightMethod::Bisect);
    let mut v = base;
    v["method"] = "golden".into();
    assert!(serde_json::from_value::<dynlift::api::MaxWeightRequest>(v).is_err());
}

#[test]
fn a_search_cancelled_from_another_thread_returns_cancelled() {
    // Cancelled (from another thread) before its first probe, each search answers
    // `Err(Cancelled)`, never a partial answer; the API's cancellable call too. (A cancel
    // inside a running solve: the unit test `a_search_cancelled_inside_a_solve_stops_there`.)
    use dynlift::percentile::Cancel;
    let task = example_task();
    for method in [MaxWeightMethod::Secant, MaxWeightMethod::Bisect] {
        let cancel = Cancel::new();
        let settings = MaxWeightSettings::for_task(&task, 0.0)
            .unwrap()
            .with_method(method)
            .with_cancel(cancel.clone());
        let other = cancel.clone();
        std::thread::spawn(move || other.cancel()).join().unwrap();
        match max_weight(&task, &settings) {
            Err(dynlift::error::Error::Cancelled) => {}
            r => panic!("{method:?}: not cancelled: {r:?}"),
        }
        let request = dynlift::api::MaxWeightRequest {
            task: task.clone(),
            z: 0.0,
            max_n: 1000.0,
            tolerance_n: TOLERANCE_N,
            method,
        };
        assert!(matches!(
            dynlift::api::max_weight_cancellable(&request, &cancel),
            Err(dynlift::error::Error::Cancelled)
        ));
        let fresh = dynlift::api::max_weight_cancellable(&request, &Cancel::new()).unwrap();
        assert!(fresh.max_weight_n.is_some(), "{method:?}");
    }
}
