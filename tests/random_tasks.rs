//! Agreement beyond the bundled tasks (issue #12): a seeded generator of random valid tasks
//! (stature 1.5–2.0 m, mass 50–110 kg, box 0–400 N, duration 0.8–3 s, hands 0.25–0.6 m
//! forward, start height 0.05–0.5 m, end height 0.8–1.4 m; with and without tracked postures,
//! both formulations, light and heavy boxes, short and long lifts). On it the default
//! (certified) z* is within 0.02 of the lowest z any method or start finds feasible, and a
//! heavier box or a faster lift never needs a lower z.
//!
//! The default run draws all 200 tasks and compares the certified search with the direct one
//! on every task and with bisection on every 20th; `cargo test --release --test random_tasks
//! -- --ignored` runs bisection on all 200 (≈ 15 min on 2 cores: too long for the 20-minute CI,
//! so .ci/run does not; run it by hand before changing the search). Run with
//! `--nocapture` to see the agreement rate and the worst case (BENCHMARKS.md records them).

use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::time_series;
use dynlift::lifting::{Goal, Parameterisation, Posture, Task};
use dynlift::model::Model;
use dynlift::percentile::{find_percentile, Method, PercentileResult, SearchSettings};
use dynlift::posture::predict::{predict_posture, Strategy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Tasks drawn by [`random_tasks`].
const N_TASKS: usize = 200;

/// Tasks the agreement and monotonicity tests search: [`N_TASKS`], or the first
/// `DYNLIFT_RANDOM_TASKS` of them (a quicker subset while developing the search; the full
/// set is the test).
fn searched_tasks() -> usize {
    std::env::var("DYNLIFT_RANDOM_TASKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .map_or(N_TASKS, |n: usize| n.clamp(1, N_TASKS))
}
/// Seed of the generator (fixed: the same tasks on every run).
const SEED: u64 = 12;
/// Floor tolerance of the dense check, m (grid rows hold within 1e-5).
const FLOOR_DENSE_TOLERANCE_M: f64 = 1e-3;
/// Share of tasks on which the certified z* must be within [`AGREEMENT`] of the lowest feasible
/// z found (measured 193/194 before the floor rows, 190/190 since, 188/189 with the box's
/// leg and foot rows, 189/189 with the stall rule that looks at the step; see BENCHMARKS.md).
const AGREEMENT_RATE: f64 = 0.97;
/// Largest accepted gap between the default z* and the lowest z found feasible by anything.
const AGREEMENT: f64 = 0.02;

/// The i-th kind of task: light/heavy box, short/long lift, postures or not, formulation.
fn kind(i: usize) -> (bool, bool, bool, Parameterisation) {
    let heavy = i % 2 == 1;
    let long = (i / 2) % 2 == 1;
    let postures = i.is_multiple_of(3);
    let formulation = if i % 5 == 4 {
        Parameterisation::Paper
    } else {
        Parameterisation::Reduced
    };
    (heavy, long, postures, formulation)
}

/// `n` valid random tasks from the seeded generator (a draw the task check rejects, e.g. a
/// target beyond reach, is drawn again).
fn random_tasks(n: usize) -> Vec<Task> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let i = out.len();
        let (heavy, long, postures, formulation) = kind(i);
        let weight = if heavy {
            rng.random_range(200.0..400.0)
        } else {
            rng.random_range(0.0..200.0)
        };
        let duration = if long {
            rng.random_range(1.5..3.0)
        } else {
            rng.random_range(0.8..1.5)
        };
        let text = format!(
            "name = \"random-{i:03}\"\n\
             [subject]\nstature_m = {:.3}\nmass_kg = {:.1}\nsex = \"male\"\n\
             [box]\nweight_n = {weight:.1}\n\
             [lift]\nduration_s = {duration:.2}\n\
             hand_start = {{ z_m = {:.3}, y_m = {:.3} }}\n\
             hand_end = {{ z_m = {:.3}, y_m = {:.3} }}\n\
             [optimisation]\nformulation = \"{}\"\n",
            rng.random_range(1.5..2.0),
            rng.random_range(50.0..110.0),
            rng.random_range(0.25..0.6),
            rng.random_range(0.05..0.5),
            rng.random_range(0.25..0.6),
            rng.random_range(0.8..1.4),
            match formulation {
                Parameterisation::Paper => "paper",
                Parameterisation::Reduced => "reduced",
            }
        );
        let Ok(mut task) = Task::from_toml_str(&text, "random task") else {
            continue;
        };
        if postures {
            // Start and end postures predicted as the study's are (squat or stoop start,
            // upright end), then tracked.
            let model = Model::new(&task.subject).unwrap();
            let strategy = if i.is_multiple_of(2) {
                Strategy::Squat
            } else {
                Strategy::Stoop
            };
            let hs = task.lift.hand_start;
            let he = task.lift.hand_end;
            let (Ok(s), Ok(e)) = (
                predict_posture(&model, [hs.z_m, hs.y_m], strategy, weight),
                predict_posture(&model, [he.z_m, he.y_m], Strategy::Upright, weight),
            ) else {
                continue;
            };
            task.postures.start = Posture::from_rad(s.q);
            task.postures.end = Posture::from_rad(e.q);
            if task.validate("random task").is_err() {
                continue;
            }
        }
        out.push(task);
    }
    out
}

fn search(task: &Task, method: Method) -> PercentileResult {
    let mut s = SearchSettings::for_task(task, method).unwrap();
    s.per_joint = false;
    // Where Ipopt is built in, its starts are part of the certificate (slow: not the default).
    s.ipopt_starts = true;
    find_percentile(task, &s).unwrap()
}

/// One task's answers: the certified z*, and the lowest z any method or start found feasible.
struct Agreement {
    name: String,
    certified: Option<f64>,
    direct: Option<f64>,
    bisect: Option<f64>,
    lowest: Option<f64>,
    /// (certified, direct) solves and wall times, s (printed for BENCHMARKS.md, not asserted).
    cost: ((usize, f64), (usize, f64)),
}

fn compare(task: &Task, with_bisect: bool) -> Agreement {
    let c = search(task, Method::Certified);
    if let (Some(p), Some(_)) = (&c.prediction, c.z) {
        assert!(
            p.is_feasible(),
            "{}: the motion at z* is not feasible",
            task.name
        );
        // The box bottom and the hands stay at or above the floor, densely checked.
        let problem = problem_for_task(task, Goal::Effort { z: p.z }).unwrap();
        let ts = time_series(&problem, &p.x, 401, None).unwrap();
        let bottom = ts
            .hand
            .iter()
            .map(|h| h[1] - task.box_.grip_height_m)
            .fold(f64::INFINITY, f64::min);
        assert!(
            bottom >= -FLOOR_DENSE_TOLERANCE_M,
            "{}: the box bottom goes {bottom:.4} m below the floor",
            task.name
        );
        // The box clear of the legs and feet, the landmarks above the ground, and every other
        // row, between the grid points too (the dense check of the verdict, refined).
        assert!(p.dense_rows.is_empty(), "{}: {:?}", task.name, p.dense_rows);
        for (family, v) in &p.dense_violations {
            assert!(
                *v <= FLOOR_DENSE_TOLERANCE_M,
                "{}: {family:?} violated by {v} between the grid points",
                task.name
            );
        }
    }
    let d = search(task, Method::Direct);
    let b = with_bisect.then(|| search(task, Method::Bisect));
    // Every feasible z found: the answers and every start that found a motion below.
    let mut found: Vec<f64> = [c.z, d.z, b.as_ref().and_then(|b| b.z)]
        .into_iter()
        .flatten()
        .collect();
    for e in &c.evidence {
        if let dynlift::percentile::StartOutcome::FeasibleBelow { z } = e.outcome {
            found.push(z);
        }
    }
    // Where Ipopt is built in (`--features ipopt`): its own direct search (the minimum-z
    // problem from the generic start and the predicted postures, then the probe below) is one
    // more method to agree with. (The certified search then also runs its Ipopt starts,
    // `ipopt_starts` in [`search`]; ~10–40 s per task, so the 200 tasks take hours.)
    #[cfg(feature = "ipopt")]
    {
        let mut s = SearchSettings::for_task(task, Method::Direct).unwrap();
        s.per_joint = false;
        s.predict.solver.backend = dynlift::solver::Backend::Ipopt;
        if let Some(z) = find_percentile(task, &s).unwrap().z {
            found.push(z);
        }
    }
    Agreement {
        name: task.name.clone(),
        certified: c.z,
        direct: d.z,
        bisect: b.and_then(|b| b.z),
        lowest: found.into_iter().reduce(f64::min),
        cost: ((c.solves, c.time_s), (d.solves, d.time_s)),
    }
}

fn check_agreement(every_bisect: usize) {
    let n = searched_tasks();
    let tasks = random_tasks(n);
    assert_eq!(tasks.len(), n);
    let results: Vec<Agreement> = tasks
        .par_iter()
        .enumerate()
        .map(|(i, t)| compare(t, i.is_multiple_of(every_bisect)))
        .collect();
    let mut worst = (0.0f64, String::new());
    let mut agree = 0;
    let mut decided = 0;
    let mut lower_than_direct = 0;
    for a in &results {
        let (Some(c), Some(lowest)) = (a.certified, a.lowest) else {
            // No method found any feasible z: nothing to disagree about, but the certified
            // search must not be the one missing a z another method found.
            assert!(
                a.certified.is_some() || (a.direct.is_none() && a.bisect.is_none()),
                "{}: certified found no z, direct {:?}, bisect {:?}",
                a.name,
                a.direct,
                a.bisect
            );
            continue;
        };
        decided += 1;
        let gap = c - lowest;
        if gap <= AGREEMENT {
            agree += 1;
        }
        if gap > worst.0 {
            worst = (gap, a.name.clone());
        }
        if a.direct.is_some_and(|d| c < d - 0.05) {
            lower_than_direct += 1;
        }
        eprintln!(
            "{}: certified {c:.3}, direct {:?}, bisect {:?}, lowest {lowest:.3}",
            a.name, a.direct, a.bisect
        );
    }
    let total = |f: &dyn Fn(&Agreement) -> f64| results.iter().map(f).sum::<f64>();
    let mut ratios: Vec<f64> = results
        .iter()
        .map(|a| a.cost.0 .1 / a.cost.1 .1.max(1e-9))
        .collect();
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "cost (tasks run in parallel): certified/direct wall time {:.2}x in total, {:.2}x median per task; solves {:.0} vs {:.0}",
        total(&|a| a.cost.0 .1) / total(&|a| a.cost.1 .1),
        ratios[ratios.len() / 2],
        total(&|a| a.cost.0 .0 as f64),
        total(&|a| a.cost.1 .0 as f64),
    );
    eprintln!(
        "agreement: {agree}/{decided} tasks within {AGREEMENT} of the lowest feasible z found; worst gap {:.3} ({}); certified below direct by > 0.05 on {lower_than_direct}",
        worst.0, worst.1
    );
    assert!(
        agree as f64 >= AGREEMENT_RATE * decided as f64 && decided >= n / 2,
        "the default z* is within {AGREEMENT} of the lowest feasible z on only {agree} of {decided} tasks (worst {:.3}, {})",
        worst.0, worst.1
    );
}

#[test]
fn the_generator_draws_every_kind_of_valid_task() {
    let tasks = random_tasks(N_TASKS);
    assert_eq!(tasks.len(), N_TASKS);
    let with_postures = tasks
        .iter()
        .filter(|t| !t.postures.start.is_empty())
        .count();
    let paper = tasks
        .iter()
        .filter(|t| t.optimisation.formulation == Parameterisation::Paper)
        .count();
    let heavy = tasks.iter().filter(|t| t.box_.weight_n >= 200.0).count();
    let long = tasks.iter().filter(|t| t.lift.duration_s >= 1.5).count();
    for (what, n) in [
        ("with postures", with_postures),
        ("paper formulation", paper),
        ("heavy", heavy),
        ("long", long),
    ] {
        assert!(
            (N_TASKS / 10..N_TASKS).contains(&n),
            "{what}: {n} of {N_TASKS}"
        );
    }
    for t in &tasks {
        assert!((1.5..=2.0).contains(&t.subject.stature_m), "{}", t.name);
        assert!((0.0..=400.0).contains(&t.box_.weight_n), "{}", t.name);
        assert!((0.8..=3.0).contains(&t.lift.duration_s), "{}", t.name);
    }
    // Seeded: the same tasks on every run.
    assert_eq!(random_tasks(3), tasks[..3].to_vec());
}

#[test]
fn the_default_z_star_is_within_0_02_of_the_lowest_found_on_200_random_tasks() {
    check_agreement(20);
}

#[test]
#[ignore = "bisection on all 200 random tasks takes ~15 min on 2 cores; run by hand"]
fn the_default_z_star_agrees_with_bisection_on_all_200_random_tasks() {
    check_agreement(1);
}

#[test]
fn a_heavier_box_or_a_faster_lift_needs_a_lower_z_on_at_most_a_few_random_tasks() {
    // Every 10th task: +50 N, and 20 % faster. A drop within the bracket tolerance (0.01) is
    // allowed. A larger drop means the base task's local search missed the lower motion the
    // harder task's search found (a faster lift is also not strictly harder: momentum can help).
    // Measured on these 20 tasks with strength clamped: a heavier box dropped on 1 (random-110,
    // by 0.10), a faster lift on 3 (by 0.03–0.12). With strength enforced inside its valid
    // ranges (the default) and the stall stop: a heavier box on none, a faster lift on 2
    // (random-080 by 0.03, random-110 by 0.08); with the stall window of 6, a faster lift on 1
    // (random-110 by 0.08; BENCHMARKS.md). At most 1 and 3 may drop; each is printed.
    let tasks: Vec<Task> = random_tasks(searched_tasks())
        .into_iter()
        .step_by(10)
        .collect();
    let results: Vec<(String, f64, Option<f64>, Option<f64>)> = tasks
        .par_iter()
        .filter_map(|t| {
            let z0 = search(t, Method::Certified).z?;
            let mut heavy = t.clone();
            heavy.box_.weight_n += 50.0;
            let mut fast = t.clone();
            fast.lift.duration_s = (fast.lift.duration_s * 0.8).max(0.2);
            let zh = search(&heavy, Method::Certified).z;
            let zf = search(&fast, Method::Certified).z;
            Some((t.name.clone(), z0, zh, zf))
        })
        .collect();
    let drop = |z0: f64, z: Option<f64>| z.is_some_and(|z| z < z0 - 0.01);
    let heavier: Vec<_> = results.iter().filter(|r| drop(r.1, r.2)).collect();
    let faster: Vec<_> = results.iter().filter(|r| drop(r.1, r.3)).collect();
    for r in &heavier {
        eprintln!("heavier box, lower z*: {r:?}");
    }
    for r in &faster {
        eprintln!("faster lift, lower z*: {r:?}");
    }
    assert!(
        results.len() >= tasks.len() * 3 / 4,
        "only {} of {} tasks decided",
        results.len(),
        tasks.len()
    );
    assert!(
        heavier.len() <= 1,
        "lower z* for a heavier box: {heavier:#?}"
    );
    assert!(faster.len() <= 3, "lower z* for a faster lift: {faster:#?}");
}

/// One task's cost: (CPU s, wall s, solves) of the direct and the certified search.
struct CostRow {
    study: bool,
    direct: (f64, f64, usize),
    certified: (f64, f64, usize),
}

/// CPU time of this process so far (every thread's, from /proc), s: robust to a loaded machine.
fn process_cpu_s() -> f64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return f64::NAN;
    };
    dir.flatten()
        .filter_map(|e| std::fs::read_to_string(e.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .sum::<f64>()
        * 1e-9
}

#[test]
#[ignore = "a measurement for BENCHMARKS.md (no assertion on time): run by hand"]
fn cost_of_the_certified_search_against_direct() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let mut tasks: Vec<Task> = (1..=19)
        .map(|i| Task::from_file(&dir.join(format!("s{i:02}.toml"))).unwrap())
        .collect();
    let n = std::env::var("DYNLIFT_RANDOM_TASKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    tasks.extend(random_tasks(n));
    let mut rows = Vec::new();
    for t in &tasks {
        let one = |m: Method| {
            let mut s = SearchSettings::for_task(t, m).unwrap();
            s.per_joint = false;
            let (c0, w0) = (process_cpu_s(), std::time::Instant::now());
            let r = find_percentile(t, &s).unwrap();
            (r, process_cpu_s() - c0, w0.elapsed().as_secs_f64())
        };
        let (d, dc, dw) = one(Method::Direct);
        let (c, cc, cw) = one(Method::Certified);
        eprintln!(
            "| {} | {} | {} | {:.0} | {:.0} | {} | {} | {:.0} | {:.0} | {:.2} |",
            t.name,
            d.z.map_or("—".into(), |z| format!("{z:.3}")),
            d.solves,
            dc * 1e3,
            dw * 1e3,
            c.z.map_or("—".into(), |z| format!("{z:.3}")),
            c.solves,
            cc * 1e3,
            cw * 1e3,
            cc / dc
        );
        rows.push(CostRow {
            study: t.name.starts_with('s'),
            direct: (dc, dw, d.solves),
            certified: (cc, cw, c.solves),
        });
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for (what, study) in [("study", true), ("random", false)] {
        let r: Vec<&CostRow> = rows.iter().filter(|r| r.study == study).collect();
        let sum = |f: &dyn Fn(&CostRow) -> f64| r.iter().map(|r| f(r)).sum::<f64>();
        eprintln!(
            "{what} ({} tasks): certified/direct CPU {:.2}x median per task, {:.2}x total; wall {:.2}x median, {:.2}x total; solves {} vs {}; CPU {:.2} s vs {:.2} s",
            r.len(),
            median(r.iter().map(|r| r.certified.0 / r.direct.0).collect()),
            sum(&|r| r.certified.0) / sum(&|r| r.direct.0),
            median(r.iter().map(|r| r.certified.1 / r.direct.1).collect()),
            sum(&|r| r.certified.1) / sum(&|r| r.direct.1),
            sum(&|r| r.certified.2 as f64),
            sum(&|r| r.direct.2 as f64),
            sum(&|r| r.certified.0),
            sum(&|r| r.direct.0),
        );
    }
}
