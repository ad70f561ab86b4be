//! Determinism: the same inputs give bit-identical results across runs and thread counts — the
//! percentile search repeated, the study with one and two worker threads, and the binary's
//! results.csv (all but the wall-time column).

use dynlift::lifting::Task;
use dynlift::percentile::study::{run_study, StudyRow};
use dynlift::percentile::{find_percentile, Method, PercentileResult, SearchSettings};
use std::path::{Path, PathBuf};
use std::process::Command;

fn study_task(name: &str) -> Task {
    Task::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/studies/xiang2019")
            .join(format!("{name}.toml")),
    )
    .unwrap()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Everything of a result that must not depend on the run (not the wall time).
fn fingerprint(r: &PercentileResult) -> (Option<u64>, String, usize, Vec<u64>, Vec<u64>) {
    let p = r.prediction.as_ref();
    (
        r.z.map(f64::to_bits),
        format!("{:?}", r.status),
        r.solves,
        p.map(|p| bits(&p.x)).unwrap_or_default(),
        p.map(|p| p.violations.iter().map(|v| v.1.to_bits()).collect())
            .unwrap_or_default(),
    )
}

#[test]
fn the_percentile_search_repeats_bit_for_bit() {
    for name in ["s01", "s05"] {
        let task = study_task(name);
        let settings = SearchSettings::for_task(&task, Method::Direct).unwrap();
        let a = find_percentile(&task, &settings).unwrap();
        let b = find_percentile(&task, &settings).unwrap();
        assert!(a.z.is_some(), "{name}: {:?}", a.status);
        assert!(a.prediction.is_some(), "{name}: no prediction");
        assert_eq!(fingerprint(&a), fingerprint(&b), "{name}: runs differ");
    }
}

fn without_timing(row: &StudyRow) -> String {
    format!(
        "{:?}",
        StudyRow {
            time_ms: 0.0,
            ..row.clone()
        }
    )
}

#[test]
fn the_study_is_the_same_on_one_and_two_threads() {
    let tasks: Vec<Task> = ["s01", "s02", "s03"].map(study_task).to_vec();
    let settings = |t: &Task| SearchSettings::for_task(t, Method::Direct);
    let one = run_study(&tasks, &settings, 1, |_, _, _| {}).unwrap();
    let two = run_study(&tasks, &settings, 2, |_, _, _| {}).unwrap();
    assert_eq!(one.len(), tasks.len());
    for ((r1, p1), (r2, p2)) in one.iter().zip(&two) {
        assert_eq!(r1.task, r2.task, "rows out of order");
        assert!(r1.error.is_none(), "{}: {:?}", r1.task, r1.error);
        assert_eq!(without_timing(r1), without_timing(r2), "{}", r1.task);
        let (p1, p2) = (p1.as_ref().unwrap(), p2.as_ref().unwrap());
        assert_eq!(fingerprint(p1), fingerprint(p2), "{}", r1.task);
    }
}

fn scratch(tag: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("dynlift-determinism-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// results.csv with the `time_ms` column removed (it is the only one that may differ).
fn results_without_time(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let t = header
        .iter()
        .position(|h| *h == "time_ms")
        .expect("a time_ms column");
    assert_eq!(t, header.len() - 1, "time_ms is expected last");
    std::iter::once(header[..t].join(","))
        .chain(lines.map(|l| {
            let (head, _time) = l.rsplit_once(',').unwrap();
            head.to_string()
        }))
        .collect()
}

#[test]
fn the_binary_writes_the_same_results_with_one_and_two_jobs() {
    let tasks = scratch("tasks");
    for name in ["s01", "s02"] {
        std::fs::copy(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("data/studies/xiang2019")
                .join(format!("{name}.toml")),
            tasks.join(format!("{name}.toml")),
        )
        .unwrap();
    }
    let mut outs = Vec::new();
    for jobs in ["1", "2"] {
        let out = scratch(&format!("out-{jobs}"));
        let status = Command::new(env!("CARGO_BIN_EXE_dynlift"))
            .args(["study"])
            .arg(&tasks)
            .arg("--out")
            .arg(&out)
            .args(["--jobs", jobs])
            .output()
            .unwrap();
        assert!(
            status.status.success(),
            "jobs {jobs}: {}",
            String::from_utf8_lossy(&status.stderr)
        );
        outs.push(out);
    }
    let a = results_without_time(&outs[0].join("results.csv"));
    let b = results_without_time(&outs[1].join("results.csv"));
    assert_eq!(a.len(), 3, "{a:?}");
    assert_eq!(a, b);
    // The per-task motion files too (they carry no timing).
    for name in ["s01", "s02"] {
        for file in ["motion.csv", "torques.csv", "ground.csv"] {
            let (pa, pb) = (outs[0].join(name).join(file), outs[1].join(name).join(file));
            if pa.exists() {
                assert_eq!(
                    std::fs::read(&pa).unwrap(),
                    std::fs::read(&pb).unwrap(),
                    "{name}/{file}"
                );
            }
        }
    }
}
