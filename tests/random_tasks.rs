//! Agreement beyond the bundled tasks (issue #12): a seeded generator of random valid tasks
//! (stature 1.5–2.0 m, mass 50–110 kg, box 0–400 N, duration 0.8–3 s, hands 0.25–0.6 m
//! forward, start height 0.05–0.5 m, end height 0.8–1.4 m; with and without tracked postures,
//! both formulations, light and heavy boxes, short and long lifts). On it the default
//! (certified) z* is within 0.02 of the lowest z any method or start finds feasible, and a
//! heavier box or a faster lift never needs a lower z.
//!
//! The default run draws all 200 tasks and compares the certified search with the direct one
//! on every task, with bisection on every 20th, and the motion at z* with the effort optima
//! from the named starts on every 20th. The same run is compared with the stored per-task
//! reference, tests/fixtures/random_tasks_reference.json (each task's certified z* and the
//! lowest z anything has found: bisection on all 200, Ipopt from several starts; see
//! [`reference`]): a task whose certified z* rises more than 0.02 above its lowest known z
//! fails, and every task whose z* moved is printed. `DYNLIFT_UPDATE_RANDOM_REFERENCE=1`
//! regenerates it.
//!
//! `cargo test --release --test random_tasks the_default_z_star_agrees_with_bisection --
//! --ignored` runs bisection on all 200 (≈ 4 min on 2 cores on 2026-12-17, .ci/run runs it;
//! ≈ 55 min under load when the search was slower; `DYNLIFT_RANDOM_TASKS=A..B` runs a range). With
//! `--features ipopt`, an ignored test runs Ipopt from six starts on every 7th task. Run with
//! `--nocapture` to see the agreement rate and the worst case (BENCHMARKS.md records them).
//! Every change of the search has been measured on the default seed's tasks; to check it on
//! tasks nobody tuned it for, draw others with `DYNLIFT_RANDOM_SEED=N` (the agreement is then
//! asserted against what the same run finds; the stored reference holds the default seed's
//! tasks and is not compared).

use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::time_series;
use dynlift::lifting::{Goal, Parameterisation, Posture, Task};
use dynlift::model::Model;
use dynlift::percentile::{find_percentile, Method, PercentileResult, SearchSettings};
use dynlift::posture::predict::{predict_posture, Strategy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

mod common;
use common::effort::effort_from_named_starts;

/// Tasks drawn by [`random_tasks`].
const N_TASKS: usize = 200;

/// Tasks the agreement and monotonicity tests search, by index: all [`N_TASKS`]; or, with
/// `DYNLIFT_RANDOM_TASKS=N`, the first N of them (a quicker subset while developing the
/// search); or, with `DYNLIFT_RANDOM_TASKS=A..B`, random-A … random-(B−1) (the generator still
/// draws from the start, so these are the same tasks as in the full run: for running the slow
/// ignored tests a range at a time). The full set is the test.
fn searched_range() -> std::ops::Range<usize> {
    let Ok(v) = std::env::var("DYNLIFT_RANDOM_TASKS") else {
        return 0..N_TASKS;
    };
    let parse = |s: &str| -> usize {
        s.trim().parse().unwrap_or_else(|_| {
            panic!("DYNLIFT_RANDOM_TASKS={v:?}: expected N or A..B with 0 ≤ A < B ≤ {N_TASKS}")
        })
    };
    let (a, b) = match v.split_once("..") {
        Some((a, b)) => (parse(a), parse(b)),
        None => (0, parse(&v)),
    };
    let (a, b) = (a.min(N_TASKS - 1), b.clamp(1, N_TASKS));
    assert!(a < b, "DYNLIFT_RANDOM_TASKS={v:?}: empty range");
    a..b
}

/// The tasks of [`searched_range`], with their indices.
fn searched_tasks() -> Vec<(usize, Task)> {
    let r = searched_range();
    random_tasks(r.end)
        .into_iter()
        .enumerate()
        .skip(r.start)
        .collect()
}
/// Seed of the generator (fixed: the same tasks on every run).
const SEED: u64 = 12;

/// The generator's seed for this run: [`SEED`], or `DYNLIFT_RANDOM_SEED=N` for tasks no change
/// was tuned on (every session's measurements use the default seed's tasks). With another seed
/// the agreement is still asserted, against what the same run finds, but not against the
/// stored reference, which holds the default seed's tasks.
fn seed() -> u64 {
    match std::env::var("DYNLIFT_RANDOM_SEED") {
        Err(_) => SEED,
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("DYNLIFT_RANDOM_SEED={v:?}: expected an unsigned integer")),
    }
}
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

/// `n` valid random tasks from the generator, seeded by [`seed`] (a draw the task check rejects, e.g. a
/// target beyond reach, is drawn again).
fn random_tasks(n: usize) -> Vec<Task> {
    random_tasks_from(seed(), n)
}

/// `n` valid random tasks drawn from `seed`.
fn random_tasks_from(seed: u64, n: usize) -> Vec<Task> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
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
    /// The task's index in the generator's order (random-`index`).
    index: usize,
    name: String,
    formulation: Parameterisation,
    certified: Option<f64>,
    direct: Option<f64>,
    bisect: Option<f64>,
    /// Every feasible z found, and by what (`certified`, `direct`, `bisect`, `start <name>`,
    /// `ipopt direct`).
    found: Vec<(f64, String)>,
    /// (certified, direct) solves and wall times, s (printed for BENCHMARKS.md, not asserted).
    cost: ((usize, f64), (usize, f64)),
    /// Where checked: the effort of the reported motion at its z, and the effort optima at the
    /// same z from each named start ([`effort_from_named_starts`]).
    effort: Option<EffortCheck>,
}

/// The reported motion's effort against effort solves from the named starts at the same z.
struct EffortCheck {
    /// z of the reported motion (z*, or just above it: see `Search::effort_at`).
    z: f64,
    /// Its effort.
    reported: f64,
    /// (start, effort) of every named start whose effort solve our check calls feasible.
    starts: Vec<(String, f64)>,
}

impl EffortCheck {
    /// The lowest effort of the named starts, and which, if below the reported one.
    fn best_start(&self) -> Option<(&str, f64)> {
        self.starts
            .iter()
            .filter(|(_, e)| *e < self.reported)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(n, e)| (n.as_str(), *e))
    }
}

impl Agreement {
    /// The lowest feasible z found, and by what.
    fn lowest(&self) -> Option<(f64, &str)> {
        self.found
            .iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(z, by)| (*z, by.as_str()))
    }
}

/// With `DYNLIFT_PRINT_EVIDENCE` set, one JSON line per search: the task, its z*, solves and
/// every start's evidence (for measuring which starts decide z*; BENCHMARKS.md).
fn print_evidence(task: &Task, r: &PercentileResult) {
    if std::env::var_os("DYNLIFT_PRINT_EVIDENCE").is_none() {
        return;
    }
    let line = serde_json::json!({
        "task": task.name,
        "z": r.z,
        "solves": r.solves,
        "evidence": r.evidence,
    });
    eprintln!("EVIDENCE {line}");
}

fn compare(index: usize, task: &Task, with_bisect: bool, with_effort: bool) -> Agreement {
    let c = search(task, Method::Certified);
    print_evidence(task, &c);
    let effort = c
        .prediction
        .as_ref()
        .filter(|p| with_effort && c.z.is_some() && p.is_feasible())
        .map(|p| EffortCheck {
            z: p.z,
            reported: p.effort,
            starts: effort_from_named_starts(task, p.z, None),
        });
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
    let mut found: Vec<(f64, String)> = [
        (c.z, "certified"),
        (d.z, "direct"),
        (b.as_ref().and_then(|b| b.z), "bisect"),
    ]
    .into_iter()
    .filter_map(|(z, by)| z.map(|z| (z, by.to_string())))
    .collect();
    for e in &c.evidence {
        if let dynlift::percentile::StartOutcome::FeasibleBelow { z } = e.outcome {
            found.push((z, format!("start {}", e.start)));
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
            found.push((z, "ipopt direct".into()));
        }
    }
    let a = Agreement {
        index,
        name: task.name.clone(),
        formulation: task.optimisation.formulation,
        certified: c.z,
        direct: d.z,
        bisect: b.and_then(|b| b.z),
        found,
        cost: ((c.solves, c.time_s), (d.solves, d.time_s)),
        effort,
    };
    // Printed as each task ends (a long run stopped part-way keeps what it found).
    eprintln!(
        "{}: certified {:?}, direct {:?}, bisect {:?}, lowest {:?}",
        a.name,
        a.certified,
        a.direct,
        a.bisect,
        a.lowest()
    );
    a
}

/// Largest accepted relative amount by which an effort solve from a named start at the
/// reported motion's z may beat the reported motion's effort (see [`check_effort`]).
const EFFORT_TOLERANCE: f64 = 1e-3;

/// Issue #12: "the predicted motion at z* is the best effort optimum of the starts tried". The
/// certified search solves the effort problem at z* from its minimum-z point, from the earlier
/// best motions and (with Ipopt) cold; not from the named starts. So this checks the effort
/// optima from the named starts (generic, squat, stoop, mixed, free) at the same z: none may be
/// lower than the reported motion's effort by more than [`EFFORT_TOLERANCE`] (relative).
/// Measured 2026-12-15 on every 20th random task (9 decided): on 5 the reported motion is the
/// lowest (within 1e-6); a named start is lower on random-000 (2e-6), random-100 (5.7e-5),
/// random-180 (9.5e-5) and random-120 (4e-4: 1.52985 against the reported 1.53046): within the
/// tolerance, but strictly the claim does not hold. On tasks of other seeds it fails:
/// measured 2026-12-17 (`DYNLIFT_RANDOM_SEED`, BENCHMARKS.md "Tasks nobody tuned for"), 3 of 8
/// checked tasks of seed 7 and 2 of 8 of seed 99 have a named start's optimum 1.2e-3–7.5e-3
/// lower (seed 2026: 0 of 10).
fn check_effort(results: &[Agreement]) {
    let mut checked = 0;
    let mut lower = Vec::new();
    let mut beyond = Vec::new();
    for a in results {
        let Some(e) = &a.effort else { continue };
        checked += 1;
        let Some((start, best)) = e.best_start() else {
            continue;
        };
        let rel = (e.reported - best) / e.reported;
        let line = format!(
            "{} at z = {:.4}: reported effort {:.6}, from `{start}` {best:.6} ({:.2e} lower)",
            a.name, e.z, e.reported, rel
        );
        if rel > 1e-6 {
            lower.push(line.clone());
        }
        if rel > EFFORT_TOLERANCE {
            beyond.push(line);
        }
    }
    for l in &lower {
        eprintln!("effort: {l}");
    }
    eprintln!(
        "effort at z*: {checked} tasks checked; a named start found a lower effort optimum (by > 1e-6 relative) on {}, by more than {EFFORT_TOLERANCE} on {}",
        lower.len(),
        beyond.len()
    );
    assert!(
        beyond.is_empty(),
        "the motion at z* is not the best effort optimum of the named starts:\n{}",
        beyond.join("\n")
    );
}

fn check_agreement(every_bisect: usize, every_effort: usize) {
    let tasks = searched_tasks();
    let n = tasks.len();
    let results: Vec<Agreement> = tasks
        .par_iter()
        .map(|(i, t)| {
            compare(
                *i,
                t,
                i.is_multiple_of(every_bisect),
                i.is_multiple_of(every_effort),
            )
        })
        .collect();
    let mut worst = (0.0f64, "none".to_string());
    let mut agree = 0;
    let mut decided = 0;
    let mut lower_than_direct = 0;
    for a in &results {
        let (Some(c), Some((lowest, by))) = (a.certified, a.lowest()) else {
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
            worst = (
                gap,
                format!("{}: certified {c:.3}, {by} {lowest:.3}", a.name),
            );
        }
        if a.direct.is_some_and(|d| c < d - 0.05) {
            lower_than_direct += 1;
        }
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
    // Against the stored reference (the lowest z known from earlier runs), from the same run;
    // it holds the default seed's tasks only.
    let rises = if seed() == SEED {
        reference::Reference::load_or_update(&results, true).check(&results)
    } else {
        eprintln!(
            "seed {} (not the default {SEED}): no comparison with the stored reference",
            seed()
        );
        Vec::new()
    };
    assert!(
        agree as f64 >= AGREEMENT_RATE * decided as f64 && decided >= n / 2,
        "the default z* is within {AGREEMENT} of the lowest feasible z on only {agree} of {decided} tasks (worst {:.3}, {})",
        worst.0, worst.1
    );
    check_effort(&results);
    assert!(
        rises.is_empty(),
        "the certified z* rose more than {AGREEMENT} above the stored lowest known z (tests/fixtures/random_tasks_reference.json) on {} task(s):\n{}",
        rises.len(),
        rises.join("\n")
    );
}

/// The stored per-task reference, tests/fixtures/random_tasks_reference.json: each task's
/// certified z* and the lowest z any method or start has found feasible (this run's and every
/// earlier recorded run's: the bisection on all 200 tasks, the Ipopt starts). A merge that
/// raises a task's certified z* more than [`AGREEMENT`] above its lowest known z fails the
/// agreement tests, even when the same run found nothing lower (the agreement rate alone
/// cannot see that: it compares only with what the same run found).
///
/// Regenerate with `DYNLIFT_UPDATE_RANDOM_REFERENCE=1` (the run's tasks: certified z* replaced,
/// the lowest known z lowered to this run's where it is lower, never raised) or
/// `DYNLIFT_UPDATE_RANDOM_REFERENCE=fresh` (the lowest known z from this run alone, for after a
/// change that makes every task harder on purpose, e.g. new constraint rows). Tasks outside the
/// run (`DYNLIFT_RANDOM_TASKS`) are left as stored.
mod reference {
    use super::{Agreement, AGREEMENT};
    use dynlift::lifting::Parameterisation;
    use serde::{Deserialize, Serialize};
    use std::path::PathBuf;

    /// A rise of the certified z* this small above its stored value is round-off (a known miss,
    /// already more than [`AGREEMENT`] above the lowest known z, may move this much).
    pub const ROUND_OFF: f64 = 0.005;
    /// A certified z* that moved less than this is not printed as moved.
    const PRINT_MOVE: f64 = 1e-4;

    /// One task of the reference.
    #[derive(Clone, Debug, Serialize, Deserialize)]
    pub struct Entry {
        /// Index in the generator's order.
        pub index: usize,
        /// Task name (random-`index`).
        pub name: String,
        /// `reduced` or `paper`.
        pub formulation: String,
        /// The certified (default) z* of the run that stored it; `null`: infeasible up to
        /// z = 5.
        pub certified_z: Option<f64>,
        /// The lowest z any method or start has found feasible; `null`: none.
        pub lowest_z: Option<f64>,
        /// What found it (`certified`, `direct`, `bisect`, `start <name>`, `ipopt …`).
        pub lowest_by: Option<String>,
    }

    /// The stored file.
    #[derive(Clone, Debug, Serialize, Deserialize)]
    pub struct Reference {
        /// What the file is and how to regenerate it.
        pub about: String,
        /// The generator's seed.
        pub seed: u64,
        /// One entry per task, by index.
        pub tasks: Vec<Entry>,
    }

    pub fn path() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/random_tasks_reference.json")
    }

    fn formulation_name(f: Parameterisation) -> &'static str {
        match f {
            Parameterisation::Paper => "paper",
            Parameterisation::Reduced => "reduced",
        }
    }

    impl Reference {
        /// The stored reference, or an empty one when there is none yet.
        pub fn load() -> Option<Reference> {
            let text = std::fs::read_to_string(path()).ok()?;
            Some(serde_json::from_str(&text).unwrap_or_else(|e| {
                panic!("{}: not a random-task reference: {e}", path().display())
            }))
        }

        /// The stored reference; first updated from `results` and written back when
        /// `DYNLIFT_UPDATE_RANDOM_REFERENCE` is set (`update_certified`: the run's certified z*
        /// replace the stored ones; else only the lowest known z can fall).
        pub fn load_or_update(results: &[Agreement], update_certified: bool) -> Reference {
            let mode = std::env::var("DYNLIFT_UPDATE_RANDOM_REFERENCE").ok();
            let stored = Reference::load();
            let Some(mode) = mode else {
                return stored.unwrap_or_else(|| {
                    panic!(
                        "{} is missing: make it with DYNLIFT_UPDATE_RANDOM_REFERENCE=fresh cargo test --release --test random_tasks",
                        path().display()
                    )
                });
            };
            let fresh = mode == "fresh";
            let mut r = stored.unwrap_or(Reference {
                about: String::new(),
                seed: super::SEED,
                tasks: Vec::new(),
            });
            r.about = "Per-task reference of tests/random_tasks.rs (issue #12): each random task's certified z* and the lowest z any method or start found feasible (certified, direct, bisection on all 200, the certification's starts, Ipopt from several starts). Regenerate with DYNLIFT_UPDATE_RANDOM_REFERENCE=1 (lowest z only falls) or =fresh (lowest z from the run alone).".into();
            assert_eq!(
                r.seed,
                super::SEED,
                "the reference was made with another seed"
            );
            for a in results {
                let lowest = a.lowest();
                let pos = r.tasks.iter().position(|e| e.index == a.index);
                let e = match pos {
                    Some(p) => &mut r.tasks[p],
                    None => {
                        r.tasks.push(Entry {
                            index: a.index,
                            name: a.name.clone(),
                            formulation: formulation_name(a.formulation).into(),
                            certified_z: a.certified,
                            lowest_z: None,
                            lowest_by: None,
                        });
                        r.tasks.last_mut().unwrap()
                    }
                };
                assert_eq!(
                    e.name, a.name,
                    "the reference's task {} is another task",
                    a.index
                );
                if update_certified {
                    e.certified_z = a.certified;
                }
                if fresh {
                    e.lowest_z = None;
                    e.lowest_by = None;
                }
                if let Some((z, by)) = lowest {
                    if e.lowest_z.is_none_or(|l| z < l) {
                        e.lowest_z = Some(z);
                        e.lowest_by = Some(by.to_string());
                    }
                }
            }
            r.tasks.sort_by_key(|e| e.index);
            std::fs::create_dir_all(path().parent().unwrap()).unwrap();
            std::fs::write(path(), serde_json::to_string_pretty(&r).unwrap() + "\n").unwrap();
            eprintln!(
                "reference: {} written ({} tasks)",
                path().display(),
                r.tasks.len()
            );
            r
        }

        /// Compare the run with the stored reference: print every task whose certified z*
        /// moved (up or down, old and new) or whose lowest known z the run beat; return one
        /// line per task whose certified z* rose more than [`AGREEMENT`] above its lowest known
        /// z (a stored known miss: more than [`ROUND_OFF`] above its stored z*), or lost its z*.
        pub fn check(&self, results: &[Agreement]) -> Vec<String> {
            let mut rises = Vec::new();
            let (mut moved_up, mut moved_down, mut compared) = (0, 0, 0);
            for a in results {
                let Some(e) = self.tasks.iter().find(|e| e.index == a.index) else {
                    eprintln!("reference: {} is not in the reference", a.name);
                    continue;
                };
                compared += 1;
                let fmt =
                    |z: Option<f64>| z.map_or("infeasible".to_string(), |z| format!("{z:.4}"));
                let moved = match (e.certified_z, a.certified) {
                    (Some(o), Some(n)) => (n - o).abs() > PRINT_MOVE,
                    (None, None) => false,
                    _ => true,
                };
                if moved {
                    let up = match (e.certified_z, a.certified) {
                        (Some(o), Some(n)) => n > o,
                        (_, None) => true,
                        (None, Some(_)) => false,
                    };
                    if up {
                        moved_up += 1;
                    } else {
                        moved_down += 1;
                    }
                    eprintln!(
                        "reference: {} certified z* moved {}: {} → {} (lowest known {}, by {})",
                        a.name,
                        if up { "up" } else { "down" },
                        fmt(e.certified_z),
                        fmt(a.certified),
                        fmt(e.lowest_z),
                        e.lowest_by.as_deref().unwrap_or("—")
                    );
                }
                if let (Some((z, by)), Some(l)) = (a.lowest(), e.lowest_z) {
                    if z < l - PRINT_MOVE {
                        eprintln!(
                            "reference: {} this run found {z:.4} ({by}), below the lowest known {l:.4}: update the reference (DYNLIFT_UPDATE_RANDOM_REFERENCE=1)",
                            a.name
                        );
                    }
                }
                let Some(l) = e.lowest_z else { continue };
                let known_miss = e.certified_z.is_some_and(|o| o > l + AGREEMENT);
                let limit = if known_miss {
                    e.certified_z.unwrap() + ROUND_OFF
                } else {
                    l + AGREEMENT
                };
                match a.certified {
                    None => rises.push(format!(
                        "{}: no certified z* now (stored {}), lowest known {l:.4} ({})",
                        a.name,
                        fmt(e.certified_z),
                        e.lowest_by.as_deref().unwrap_or("—")
                    )),
                    Some(c) if c > limit => rises.push(format!(
                        "{}: certified z* {c:.4} (stored {}), lowest known {l:.4} ({}){}",
                        a.name,
                        fmt(e.certified_z),
                        e.lowest_by.as_deref().unwrap_or("—"),
                        if known_miss {
                            ", a stored known miss that got worse"
                        } else {
                            ""
                        }
                    )),
                    Some(_) => {}
                }
            }
            let misses: Vec<String> = self
                .tasks
                .iter()
                .filter(|e| results.iter().any(|a| a.index == e.index))
                .filter_map(|e| match (e.certified_z, e.lowest_z) {
                    (Some(c), Some(l)) if c > l + AGREEMENT => {
                        Some(format!("{} ({c:.3} vs {l:.3})", e.name))
                    }
                    _ => None,
                })
                .collect();
            eprintln!(
                "reference: {compared} tasks compared; certified z* moved up on {moved_up}, down on {moved_down}; {} rose beyond the limit; stored known misses: {}",
                rises.len(),
                if misses.is_empty() { "none".to_string() } else { misses.join(", ") }
            );
            rises
        }
    }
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
    check_agreement(20, 20);
}

#[test]
#[ignore = "bisection on all 200 random tasks: ~4 min on 2 cores (2026-12-17; ~55 min under load before); run by hand"]
fn the_default_z_star_agrees_with_bisection_on_all_200_random_tasks() {
    check_agreement(1, 20);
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
    let tasks: Vec<Task> = searched_tasks()
        .into_iter()
        .filter(|(i, _)| i.is_multiple_of(10))
        .map(|(_, t)| t)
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
        print_evidence(t, &c);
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

/// Every how many random tasks the Ipopt comparison takes one (random-000, random-007, …,
/// random-196: 29 tasks, every kind represented since 7 is prime to the kinds' periods 2, 3,
/// 4 and 5).
#[cfg(feature = "ipopt")]
const IPOPT_EVERY: usize = 7;

/// Issue #12: the Ipopt backend from several starts on a subset of the random tasks. For each
/// task (every [`IPOPT_EVERY`]th of [`searched_range`]) the default (certified, SQP, no Ipopt
/// starts) z* is compared with the minimum-z problem solved by Ipopt from the named starts
/// (generic, squat, stoop, mixed, free; z starting at 2 as the direct search's) and from the
/// default's own best motion (z starting at the default's z*), each end point judged by
/// dynlift's own check (a capped end point too). The lowest feasible z found is merged into the
/// stored reference with `DYNLIFT_UPDATE_RANDOM_REFERENCE=1`.
#[cfg(feature = "ipopt")]
#[test]
#[ignore = "Ipopt from six starts on 29 random tasks: tens of minutes on 2 cores; run by hand (--features ipopt)"]
fn ipopt_from_several_starts_finds_no_z_below_the_default_on_every_7th_random_task() {
    use dynlift::lifting::predict::{
        checked_point, named_start, solve_problem, PredictionStatus, TaskProblems, NAMED_STARTS,
    };
    use dynlift::solver::Backend;
    let tasks: Vec<(usize, Task)> = searched_tasks()
        .into_iter()
        .filter(|(i, _)| i.is_multiple_of(IPOPT_EVERY))
        .collect();
    let results: Vec<Agreement> = tasks
        .par_iter()
        .map(|(index, task)| {
            let mut s = SearchSettings::for_task(task, Method::Certified).unwrap();
            s.per_joint = false;
            let began = std::time::Instant::now();
            let c = find_percentile(task, &s).unwrap();
            let default_s = began.elapsed().as_secs_f64();
            let mut found: Vec<(f64, String)> =
                c.z.map(|z| (z, "certified".into())).into_iter().collect();
            let problems = TaskProblems::new(task).unwrap();
            let mut options = s.predict.clone();
            options.solver.backend = Backend::Ipopt;
            let mut starts: Vec<(String, Vec<f64>)> = Vec::new();
            for name in NAMED_STARTS {
                let problem = problems.problem(Goal::MinZ).unwrap();
                if let Ok(x) = named_start(&problem, name, 2.0) {
                    starts.push((name.to_string(), x));
                }
            }
            if let (Some(z), false) = (c.z, c.neighbour_x.is_empty()) {
                starts.push((
                    "default's motion".into(),
                    c.neighbour_x.iter().copied().chain([z]).collect(),
                ));
            }
            let began = std::time::Instant::now();
            let mut lines = Vec::new();
            for (name, x0) in &starts {
                let mut problem = problems.problem(Goal::MinZ).unwrap();
                let mut p = solve_problem(&mut problem, x0, &options);
                if p.status == PredictionStatus::Capped {
                    p = checked_point(&problem, p.x, &options);
                }
                lines.push(format!(
                    "{name}: {} ({})",
                    if p.is_feasible() {
                        format!("{:.6}", p.z)
                    } else {
                        "infeasible".into()
                    },
                    p.solver_status
                ));
                if p.is_feasible() {
                    found.push((p.z, format!("ipopt start {name}")));
                }
            }
            eprintln!(
                "{}: default {:?} ({default_s:.1} s); Ipopt ({:.1} s): {}",
                task.name,
                c.z,
                began.elapsed().as_secs_f64(),
                lines.join("; ")
            );
            Agreement {
                index: *index,
                name: task.name.clone(),
                formulation: task.optimisation.formulation,
                certified: c.z,
                direct: None,
                bisect: None,
                found,
                cost: ((c.solves, c.time_s), (0, 0.0)),
                effort: None,
            }
        })
        .collect();
    let mut agree = 0;
    let mut decided = 0;
    let mut worst = (0.0f64, "none".to_string());
    for a in &results {
        let (Some(c), Some((lowest, by))) = (a.certified, a.lowest()) else {
            assert!(
                a.certified.is_some() || a.found.is_empty(),
                "{}: the default found no z*, Ipopt found {:?}",
                a.name,
                a.found
            );
            continue;
        };
        decided += 1;
        let gap = c - lowest;
        if gap <= AGREEMENT {
            agree += 1;
        }
        if gap > worst.0 {
            worst = (gap, format!("{}: default {c:.4}, {by} {lowest:.4}", a.name));
        }
    }
    eprintln!(
        "Ipopt from several starts: {agree}/{decided} tasks with the default within {AGREEMENT} of the lowest feasible z found; worst gap {:.3} ({})",
        worst.0, worst.1
    );
    if seed() == SEED {
        reference::Reference::load_or_update(&results, false).check(&results);
    }
    assert!(
        agree as f64 >= AGREEMENT_RATE * decided as f64 && decided >= tasks.len() / 2,
        "Ipopt found a z more than {AGREEMENT} below the default on {} of {decided} tasks (worst {:.3}, {})",
        decided - agree,
        worst.0,
        worst.1
    );
}

/// Writes the tasks of [`searched_range`] as task files into `DYNLIFT_RANDOM_TASKS_DIR`
/// (`random-NNN.toml`), to reproduce one with the command line (`dynlift percentile FILE`);
/// each file is read back and must be the same task.
#[test]
#[ignore = "writes task files for reproducing a task by hand: DYNLIFT_RANDOM_TASKS_DIR=DIR"]
fn write_the_random_tasks_as_task_files() {
    let dir = std::path::PathBuf::from(
        std::env::var("DYNLIFT_RANDOM_TASKS_DIR").expect("DYNLIFT_RANDOM_TASKS_DIR=DIR"),
    );
    std::fs::create_dir_all(&dir).unwrap();
    for (_, t) in searched_tasks() {
        let path = dir.join(format!("{}.toml", t.name));
        std::fs::write(&path, toml::to_string(&t).unwrap()).unwrap();
        let mut back = Task::from_file(&path).unwrap();
        back.base_dir = None;
        assert_eq!(back, t, "{}", path.display());
        eprintln!("{}", path.display());
    }
}

/// The reference check itself, on made-up rows (no search): a rise of more than 0.02 above the
/// lowest known z fails, a round-off move does not, a lost z* fails, a stored known miss may
/// move by round-off only.
#[test]
fn the_reference_check_catches_a_rise_and_tolerates_round_off() {
    use reference::{Entry, Reference};
    let entry = |index: usize, certified: Option<f64>, lowest: Option<f64>| Entry {
        index,
        name: format!("random-{index:03}"),
        formulation: "reduced".into(),
        certified_z: certified,
        lowest_z: lowest,
        lowest_by: Some("bisect".into()),
    };
    let row = |index: usize, certified: Option<f64>| Agreement {
        index,
        name: format!("random-{index:03}"),
        formulation: Parameterisation::Reduced,
        certified,
        direct: certified,
        bisect: None,
        found: certified
            .map(|z| (z, "certified".to_string()))
            .into_iter()
            .collect(),
        cost: ((0, 0.0), (0, 0.0)),
        effort: None,
    };
    let reference = Reference {
        about: String::new(),
        seed: SEED,
        tasks: vec![
            entry(0, Some(-1.0), Some(-1.01)),
            entry(1, Some(0.5), Some(0.5)),
            entry(2, Some(0.5), Some(0.5)),
            entry(3, None, None),
            entry(4, Some(-1.0), Some(-1.1)),
            entry(5, Some(-1.0), Some(-1.1)),
        ],
    };
    let rises = reference.check(&[
        row(0, Some(-1.005)), // round-off above the stored z*, within 0.02 of the lowest
        row(1, Some(0.53)),   // 0.03 above the lowest known: a rise
        row(2, None),         // lost its z*
        row(3, Some(1.0)),    // newly decided: a move down, not a rise
        row(4, Some(-0.997)), // a known miss moving by round-off
        row(5, Some(-0.99)),  // a known miss getting worse
    ]);
    let names: Vec<&str> = rises.iter().map(|r| &r[..10]).collect();
    assert_eq!(
        names,
        ["random-001", "random-002", "random-005"],
        "{rises:#?}"
    );
}

/// random-139 (paper formulation) is where a hard certification cap made z* fragile: after a
/// change in the evaluation's round-off its `free` and `stoop` starts ended at the 50-iteration
/// cap with a small strength violation, and z* rose from −1.1035 to −0.9879; continued from
/// their end points (src/percentile/certified.rs, `CERTIFY_MAX_ITERATIONS`) they converge. This
/// pins the answer, not a solver path: the certified z* stays at or below its stored value
/// within [`AGREEMENT`]. (The continuation itself is tested apart from any task's iteration
/// count in tests/certified.rs.)
#[test]
fn the_certified_z_star_of_random_139_stays_at_or_below_its_stored_value() {
    let task = random_tasks_from(SEED, 140).pop().unwrap();
    assert_eq!(task.name, "random-139");
    let stored = reference::Reference::load()
        .expect("the stored reference")
        .tasks[139]
        .certified_z
        .expect("random-139 has a z*");
    let mut settings = SearchSettings::for_task(&task, Method::Certified).unwrap();
    settings.per_joint = false;
    let r = find_percentile(&task, &settings).unwrap();
    let z = r.z.expect("random-139 has a z*");
    assert!(
        z <= stored + AGREEMENT,
        "random-139: certified z* {z:.4} above its stored {stored:.4} + {AGREEMENT}: {:#?}",
        r.evidence
    );
    assert!(r.prediction.is_some_and(|p| p.is_feasible()));
}
