//! Motion prediction and percentile search on the bundled example task (subject 5 of the
//! study): one effort-optimal solve from a cold start at a comfortably feasible z, one full
//! evaluation with exact derivatives, and the direct minimum-z percentile search.

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::{predict, Goal, Parameterisation, PredictOptions, Task};
use dynlift::percentile::study::run_study;
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::solver::Nlp;
use std::hint::black_box;
use std::path::Path;

#[path = "support/cpu_time.rs"]
mod cpu_time;
use cpu_time::cpu_time_of;

fn task() -> Task {
    Task::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml"))
        .expect("example task")
}

fn study_tasks() -> Vec<Task> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    (1..=19)
        .map(|i| Task::from_file(&dir.join(format!("s{i:02}.toml"))).expect("study task"))
        .collect()
}

fn bench(c: &mut Criterion) {
    let task = task();
    let options = PredictOptions::from_task(&task).expect("options");
    let p = predict(&task, 1.0, &options, None).expect("solve");
    eprintln!(
        "predict z=1: {:?}, {} iterations, {} evaluations, {} variables, {} constraints",
        p.status, p.iterations, p.evaluations, p.n_vars, p.n_cons
    );
    c.bench_function("predict_cold_z1", |b| {
        b.iter(|| predict(black_box(&task), 1.0, &options, None).expect("solve"))
    });
    let mut problem = problem_for_task(&task, Goal::Effort { z: 1.0 }).expect("problem");
    let mut x = problem.initial_guess(1.0);
    let mut grad = vec![0.0; x.len()];
    let mut k = 0u64;
    c.bench_function("evaluation_with_derivatives", |b| {
        b.iter(|| {
            // A new x each time so the cache never answers.
            k += 1;
            x[0] += 1e-12 * (k as f64);
            problem.gradient(black_box(&x), &mut grad);
        })
    });
    // The same in this thread's CPU time: on a loaded machine the wall-clock figure above
    // includes waiting for a core; this one does not.
    c.bench_function("evaluation_with_derivatives_cpu", |b| {
        b.iter_custom(|n| {
            cpu_time_of(n, || {
                k += 1;
                x[0] += 1e-12 * (k as f64);
                problem.gradient(black_box(&x), &mut grad);
            })
        })
    });
    // What one iteration of the dense SQP asks at an accepted point: the gradient and the
    // Jacobian values in one call, then the effort's Gauss–Newton matrix at the same x.
    let nnz = problem.shared_jacobian_structure().len();
    let n = x.len();
    let (mut jac, mut gn) = (vec![0.0; nnz], vec![0.0; n * n]);
    c.bench_function("iteration_derivatives_with_gauss_newton_cpu", |b| {
        b.iter_custom(|iters| {
            cpu_time_of(iters, || {
                k += 1;
                x[0] += 1e-12 * (k as f64);
                problem.evaluate_all(
                    black_box(&x),
                    dynlift::solver::Request::default()
                        .gradient(&mut grad)
                        .jacobian_values(&mut jac),
                );
                problem.objective_hessian_approximation(black_box(&x), &mut gn);
            })
        })
    });
    // The same in the paper formulation (all 10 DOF as splines, 31 directions per point).
    let mut paper_task = task.clone();
    paper_task.optimisation.formulation = Parameterisation::Paper;
    let mut paper = problem_for_task(&paper_task, Goal::Effort { z: 1.0 }).expect("paper problem");
    let mut xp = paper.initial_guess(1.0);
    let mut grad_p = vec![0.0; xp.len()];
    c.bench_function("evaluation_with_derivatives_paper_cpu", |b| {
        b.iter_custom(|n| {
            cpu_time_of(n, || {
                k += 1;
                xp[0] += 1e-12 * (k as f64);
                paper.gradient(black_box(&xp), &mut grad_p);
            })
        })
    });
    // The same evaluation by the reference path (dual numbers over every direction of the
    // generic code: the implementation before the fast path), for the old/new ratio.
    c.bench_function("evaluation_with_derivatives_reference", |b| {
        b.iter(|| {
            k += 1;
            x[0] += 1e-12 * (k as f64);
            black_box(problem.reference_evaluation(black_box(&x)));
        })
    });
    let settings = SearchSettings::for_task(&task, Method::Direct).expect("settings");
    let mut group = c.benchmark_group("percentile");
    group.sample_size(20);
    group.bench_function("direct_example", |b| {
        b.iter(|| find_percentile(black_box(&task), &settings).expect("search"))
    });
    // Every study task, one after the other: the per-task median is this time / 19.
    let study = study_tasks();
    group.sample_size(10);
    group.bench_function("direct_19_tasks_sequential", |b| {
        b.iter(|| {
            for t in &study {
                let s = SearchSettings::for_task(t, Method::Direct).expect("settings");
                black_box(find_percentile(t, &s).expect("search"));
            }
        })
    });
    // The whole study as `dynlift study` runs it: in parallel on both cores.
    group.bench_function("study_19_tasks_2_threads", |b| {
        b.iter(|| {
            let settings = |t: &Task| SearchSettings::for_task(t, Method::Direct);
            black_box(run_study(&study, &settings, 2, |_, _, _| {}).expect("study"))
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
