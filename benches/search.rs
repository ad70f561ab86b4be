//! The certified percentile search (issue #14 "The search"): on the example task (study
//! subject 5) against the direct search, and on all 19 study tasks one after the other on one
//! thread (the per-task mean is that time / 19). BENCHMARKS.md records the figures; the
//! per-task times and solves come from `examples/time_searches.rs`.
//!
//!     cargo bench --bench search -- --warm-up-time 1 --measurement-time 3

use criterion::{criterion_group, criterion_main, Criterion};
use dynlift::lifting::Task;
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use std::hint::black_box;
use std::path::Path;

fn study_tasks() -> Vec<Task> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    (1..=19)
        .map(|i| Task::from_file(&dir.join(format!("s{i:02}.toml"))).expect("study task"))
        .collect()
}

fn settings(task: &Task, method: Method) -> SearchSettings {
    SearchSettings::for_task(task, method)
        .expect("settings")
        .with_per_joint(false)
}

fn bench(c: &mut Criterion) {
    let study = study_tasks();
    // One thread: the certification's starts run in parallel otherwise (#14 asks for one core).
    let one_core = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let s05 = &study[4];
    let mut group = c.benchmark_group("search");
    group.sample_size(10);
    for method in [Method::Certified, Method::Direct] {
        let s = settings(s05, method);
        let r = one_core.install(|| find_percentile(s05, &s).expect("search"));
        eprintln!("{} s05: z* {:?}, {} solves", method.name(), r.z, r.solves);
        group.bench_function(format!("{}_s05_one_core", method.name()), |b| {
            b.iter(|| one_core.install(|| find_percentile(black_box(s05), &s).expect("search")))
        });
    }
    let all: Vec<SearchSettings> = study
        .iter()
        .map(|t| settings(t, Method::Certified))
        .collect();
    group.bench_function("certified_19_tasks_one_core", |b| {
        b.iter(|| {
            one_core.install(|| {
                for (t, s) in study.iter().zip(&all) {
                    black_box(find_percentile(t, s).expect("search"));
                }
            })
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
