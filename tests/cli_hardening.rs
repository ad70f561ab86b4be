//! The binary as a hostile user meets it (issue #13): a closed or full standard output, input
//! files that are missing, directories or not text, task names that would leave the output
//! directory, duplicate names, a full disk, resume to the bit, ranges at and beyond their
//! bounds, a backend not compiled in, and the study policy (keep going, report every failure).

use std::path::{Path, PathBuf};
use std::process::Stdio;

mod common;
use common::{bin, example, fixture, root, run, stderr, stdout};

fn scratch(name: &str) -> PathBuf {
    common::scratch("hard", name)
}

fn copy_study_tasks(to: &Path, names: &[&str]) {
    for n in names {
        std::fs::copy(
            root().join(format!("data/studies/xiang2019/{n}.toml")),
            to.join(format!("{n}.toml")),
        )
        .unwrap();
    }
}

fn walk(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(d) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            }
            out.push(p);
        }
    }
    out
}

fn temporaries(d: &Path) -> Vec<PathBuf> {
    walk(d)
        .into_iter()
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains(".tmp-"))
        .collect()
}

/// Every command that prints, with arguments that make it print (each owns its scratch
/// output directory `d`).
fn printing_commands(d: &Path) -> Vec<Vec<String>> {
    let s = |x: &str| x.to_string();
    let p = |x: PathBuf| x.display().to_string();
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_study_tasks(&tasks, &["s03"]);
    // A result directory to report and export.
    let result = d.join("result");
    let o = run(&[
        "predict",
        &example(),
        "--z",
        "0.8",
        "--out",
        &p(result.clone()),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    vec![
        vec![s("model"), s("--stature"), s("1.8"), s("--mass"), s("80")],
        vec![
            s("inverse-dynamics"),
            s("--stature"),
            s("1.8"),
            s("--mass"),
            s("80"),
            s("--motion"),
            fixture("motion.csv"),
        ],
        vec![s("strength"), s("show")],
        vec![s("strength"), s("percentile"), s("0.5")],
        vec![s("strength"), s("z"), s("50")],
        vec![s("strength"), s("plot"), s("--out"), p(d.join("plot"))],
        vec![
            s("strength"),
            s("fit"),
            s("--data"),
            fixture("dyno.csv"),
            s("--joint"),
            s("knee"),
            s("--direction"),
            s("positive"),
            s("--out"),
            p(d.join("knee.toml")),
        ],
        vec![s("predict"), example(), s("--z"), s("0.8")],
        vec![s("percentile"), example(), s("--no-per-joint")],
        vec![s("capable"), example()],
        vec![
            s("max-weight"),
            example(),
            s("--z"),
            s("0"),
            s("--tolerance-n"),
            s("50"),
        ],
        vec![s("study"), p(tasks), s("--out"), p(d.join("study"))],
        vec![
            s("posture"),
            s("predict"),
            s("--stature"),
            s("1.8"),
            s("--mass"),
            s("80"),
            s("--hand"),
            s("y=0.07,z=0.42"),
            s("--strategy"),
            s("squat"),
        ],
        vec![
            s("posture"),
            s("from-markers"),
            root()
                .join("tests/fixtures/markers/lift.trc")
                .display()
                .to_string(),
            s("--events"),
            s("auto"),
        ],
        vec![s("niosh"), example()],
        vec![
            s("export"),
            s("opensim"),
            p(result.clone()),
            s("--out"),
            p(d.join("opensim")),
        ],
        vec![s("report"), p(result), s("--out"), p(d.join("report.html"))],
        vec![s("--help")],
    ]
}

#[test]
fn a_closed_or_full_stdout_ends_quietly_for_every_command() {
    let d = scratch("stdout");
    for args in printing_commands(&d) {
        // Closed pipe (`| head -0`): the read end is closed before anything is written.
        let mut child = bin()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{args:?} into a closed pipe: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!err.contains("error"), "{args:?}: {err}");
        // A full device: exit 1 with one line on stderr (progress lines of a study aside).
        if args[0] == "--help" {
            continue;
        }
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = bin()
            .args(&args)
            .stdout(Stdio::from(full))
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?} into /dev/full: {err}");
        let errors: Vec<&str> = err.lines().filter(|l| l.contains("error")).collect();
        assert_eq!(errors.len(), 1, "{args:?}: {err}");
        assert!(errors[0].contains("standard output"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn input_io_errors_exit_2_naming_the_file_once() {
    let d = scratch("inputs");
    let missing = d.join("nonexist.toml").display().to_string();
    let dir = d.display().to_string();
    let not_utf8 = fixture("not_utf8.toml");
    for (args, names) in [
        (vec!["percentile", missing.as_str()], "nonexist.toml"),
        (vec!["percentile", dir.as_str()], dir.as_str()),
        (vec!["percentile", not_utf8.as_str()], "not_utf8.toml"),
        (
            vec![
                "inverse-dynamics",
                "--stature",
                "1.8",
                "--mass",
                "80",
                "--motion",
                missing.as_str(),
            ],
            "nonexist.toml",
        ),
        (
            vec!["strength", "show", "--db", not_utf8.as_str()],
            "not_utf8.toml",
        ),
    ] {
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(names), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        // The OS message appears once.
        for m in ["No such file", "Is a directory"] {
            assert!(err.matches(m).count() <= 1, "{args:?}: {err}");
        }
        assert!(!err.contains("(os error 2): "), "{err}");
    }
    // A database that is a directory.
    let task = d.join("db_dir.toml");
    let text = std::fs::read_to_string(example())
        .unwrap()
        .replace("database = \"default-male\"", "database = \".\"");
    std::fs::write(&task, text).unwrap();
    let o = run(&["predict", task.to_str().unwrap(), "--z", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // --out naming a file.
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let f = file.display().to_string();
    for args in [
        vec!["predict", &example(), "--z", "0.8", "--out", &f],
        vec![
            "inverse-dynamics",
            "--stature",
            "1.8",
            "--mass",
            "80",
            "--motion",
            &fixture("motion.csv"),
            "--out",
            &f,
        ],
        vec!["strength", "plot", "--out", &f],
    ]
    .iter()
    .map(|v| v.iter().map(|s| s.to_string()).collect::<Vec<String>>())
    {
        let o = bin().args(&args).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("a-file") && err.contains("not a directory"),
            "{err}"
        );
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}

#[test]
fn task_names_that_leave_the_output_directory_are_refused() {
    let d = scratch("escape");
    for f in [
        "escape_dotdot.toml",
        "escape_absolute.toml",
        "escape_subdir.toml",
    ] {
        let o = run(&[
            "percentile",
            &fixture(f),
            "--out",
            d.join("out").to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{f}: {err}");
        assert!(err.contains(f) && err.contains("name"), "{err}");
        let o = run(&[
            "report",
            &fixture(f),
            "--out",
            d.join("r.html").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{f}: {}", stderr(&o));
    }
    // In a study, each is a broken task: reported, the others still run, nothing outside.
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_study_tasks(&tasks, &["s03"]);
    for f in [
        "escape_dotdot.toml",
        "escape_absolute.toml",
        "escape_subdir.toml",
    ] {
        std::fs::copy(fixture(f), tasks.join(f)).unwrap();
    }
    let out = d.join("study");
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for f in ["escape_dotdot", "escape_absolute", "escape_subdir"] {
        assert!(err.contains(f), "{f} not reported: {err}");
    }
    assert!(out.join("s03/motion.csv").is_file());
    assert!(!d.join("x").exists() && !out.join("sub").exists());
    assert!(!Path::new("/tmp/dynlift-escaped").exists());
}

#[test]
fn duplicate_task_names_in_a_study_name_both_files() {
    let d = scratch("dup");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    for f in ["dup_a.toml", "dup_b.toml"] {
        std::fs::copy(fixture(f), tasks.join(f)).unwrap();
    }
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("dup_a.toml") && err.contains("dup_b.toml"),
        "{err}"
    );
    assert!(!d.join("out/same").exists(), "solved before refusing");
}

#[test]
fn a_full_disk_reports_every_failed_task_and_leaves_no_partial_file() {
    let d = scratch("full");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_study_tasks(&tasks, &["s03", "s14"]);
    let out = d.join("out");
    // Every stick.svg fails half-way with ENOSPC (an injected write error).
    let o = bin()
        .args([
            "study",
            tasks.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .env("DYNLIFT_FAIL_WRITES_MATCHING", "stick.svg")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("s03") && err.contains("s14"), "{err}");
    assert!(
        err.contains("stick.svg") && err.contains("No space left"),
        "{err}"
    );
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    for t in ["s03", "s14"] {
        assert!(!out.join(t).join("stick.svg").exists(), "partial stick.svg");
        assert!(!out.join(t).join("result.json").exists(), "{t} cached");
    }
    // With room again, both are computed (nothing half-done is reused).
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("(0 reused"), "{}", stdout(&o));
    // A single file: the error names it, nothing is left.
    let o = bin()
        .args([
            "inverse-dynamics",
            "--stature",
            "1.8",
            "--mass",
            "80",
            "--motion",
            &fixture("motion.csv"),
            "--out",
            d.join("id").to_str().unwrap(),
        ])
        .env("DYNLIFT_FAIL_WRITES_MATCHING", "inverse_dynamics.csv")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("inverse_dynamics.csv") && !err.contains(".tmp-"),
        "{err}"
    );
    assert!(temporaries(&d.join("id")).is_empty());
    assert!(!d.join("id/inverse_dynamics.csv").exists());
}

#[test]
fn resumed_rows_equal_fresh_rows_to_the_bit() {
    let d = scratch("resume");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_study_tasks(&tasks, &["s06", "s08", "s13"]);
    let out = d.join("out");
    let study = || {
        let o = run(&[
            "study",
            tasks.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read_to_string(out.join("results.json")).unwrap()
    };
    let fresh = study();
    let reused = study();
    assert_eq!(fresh, reused, "reused rows differ from the fresh ones");
    // A run killed after s06 and s13: s08 is recomputed, the others reused, all identical
    // (time aside).
    std::fs::remove_file(out.join("s08/result.json")).unwrap();
    let resumed = study();
    let rows = |t: &str| -> Vec<serde_json::Value> {
        let mut v: Vec<serde_json::Value> = serde_json::from_str(t).unwrap();
        for r in &mut v {
            r.as_object_mut().unwrap().remove("time_ms");
        }
        v
    };
    assert_eq!(rows(&fresh), rows(&resumed));
}

#[test]
fn a_study_goes_on_past_a_broken_task_and_fail_fast_stops() {
    let d = scratch("policy");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_study_tasks(&tasks, &["s03"]);
    std::fs::write(tasks.join("a_bad.toml"), "[subject]\nstature_m = 9.0\n").unwrap();
    std::fs::write(tasks.join("z_bad.toml"), "not toml at all = = =").unwrap();
    let out = d.join("out");
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a_bad.toml") && err.contains("z_bad.toml"),
        "{err}"
    );
    assert!(err.contains("2 of 3 tasks failed"), "{err}");
    assert!(
        out.join("s03/motion.csv").is_file(),
        "the good task was not run"
    );
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert!(csv.contains("a_bad,") && csv.contains(",error,"), "{csv}");
    // --fail-fast: stops at the first broken file, before any solve.
    let out2 = d.join("out2");
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--fail-fast",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a_bad.toml") && !err.contains("z_bad.toml"),
        "{err}"
    );
    assert!(!out2.join("s03").exists());
}

#[test]
fn a_lock_of_a_reused_pid_is_taken_over_and_jobs_are_capped() {
    let d = scratch("lock");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_study_tasks(&tasks, &["s03"]);
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // This test's pid is alive, but with another start time it is another process.
    let me = std::process::id();
    let stat = std::fs::read_to_string(format!("/proc/{me}/stat")).unwrap();
    let start: u64 = stat[stat.rfind(')').unwrap() + 1..]
        .split_whitespace()
        .nth(19)
        .unwrap()
        .parse()
        .unwrap();
    std::fs::write(out.join(".dynlift.lock"), format!("{me} {start}")).unwrap();
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another dynlift process"));
    std::fs::write(out.join(".dynlift.lock"), format!("{me} {}", start + 7)).unwrap();
    let o = run(&[
        "study",
        tasks.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "100000",
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("--jobs 100000 is more than"), "{err}");
    assert!(!out.join(".dynlift.lock").exists());
}

#[test]
fn ranges_are_checked_at_and_beyond_their_bounds() {
    let d = scratch("ranges");
    let ex = example();
    // --percentile: (0, 100) exclusive and within z −3…5.
    for p in ["1e-300", "99.99999999999", "0", "100", "-5", "nan"] {
        let o = run(&["strength", "show", &format!("--percentile={p}")]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "--percentile {p}: {err}");
        assert!(
            err.contains("--percentile") && err.contains("0.135"),
            "{err}"
        );
        assert!(err.len() < 400, "{err}");
    }
    for p in ["0.2", "99.9999"] {
        let o = run(&["strength", "show", "--percentile", p]);
        assert_eq!(o.status.code(), Some(0), "--percentile {p}: {}", stderr(&o));
    }
    let o = run(&["predict", &ex, "--percentile", "1e-300"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    for z in ["-3.01", "5.01"] {
        let o = run(&["predict", &ex, &format!("--z={z}")]);
        assert_eq!(o.status.code(), Some(2), "--z {z}: {}", stderr(&o));
        let o = run(&["percentile", &ex, &format!("--z-low={z}")]);
        assert_eq!(o.status.code(), Some(2), "--z-low {z}: {}", stderr(&o));
    }
    // Frequency 0–60, in the task file and the flag.
    let o = run(&["niosh", &ex, "--frequency", "100"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("0–60"));
    let o = run(&["niosh", &ex, "--frequency", "60"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let task = d.join("freq.toml");
    let text = std::fs::read_to_string(&ex).unwrap();
    std::fs::write(
        &task,
        format!("{text}\n[niosh]\nfrequency_lifts_per_min = 1e9\n"),
    )
    .unwrap();
    let o = run(&["niosh", task.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("niosh.frequency_lifts_per_min") && err.contains("1e9"),
        "{err}"
    );
    // Mass: the task's range is strength show's.
    let o = run(&["strength", "show", "--mass", "250"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = run(&["strength", "show", "--mass", "250.1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // Joint angles in a motion CSV: radians, at most one turn.
    let motion = std::fs::read_to_string(fixture("motion.csv")).unwrap();
    for (bad, hint) in [("1e300", "±2π"), ("90", "degrees")] {
        let mut lines: Vec<String> = motion.lines().map(String::from).collect();
        let mut cells: Vec<String> = lines[3].split(',').map(String::from).collect();
        cells[7] = bad.to_string(); // hip
        lines[3] = cells.join(",");
        let f = d.join("angles.csv");
        std::fs::write(&f, lines.join("\n")).unwrap();
        let o = run(&[
            "inverse-dynamics",
            "--stature",
            "1.8",
            "--mass",
            "80",
            "--motion",
            f.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("line 4, column hip") && err.contains(hint),
            "{err}"
        );
    }
}

#[test]
fn oversized_csv_files_are_refused_before_reading() {
    let d = scratch("size");
    let big = d.join("big.csv");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(65_000_000).unwrap(); // sparse: no disk used
    let o = run(&[
        "inverse-dynamics",
        "--stature",
        "1.8",
        "--mass",
        "80",
        "--motion",
        big.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("big.csv") && err.contains("64 MB"), "{err}");
    let o = run(&[
        "strength",
        "fit",
        "--data",
        big.to_str().unwrap(),
        "--joint",
        "knee",
        "--direction",
        "positive",
        "--out",
        d.join("k.toml").to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("big.csv") && err.contains("16 MB"), "{err}");
}

#[test]
fn no_feasible_answer_exits_3_and_a_missing_level_names_both_flags() {
    let impossible = fixture("impossible.toml");
    for args in [
        vec!["percentile", impossible.as_str(), "--no-per-joint"],
        vec!["capable", impossible.as_str()],
    ] {
        let cmd = args[0];
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{cmd}: {err}");
        assert!(err.contains("impossible"), "{err}");
    }
    let o = run(&["max-weight", &fixture("too_fast.toml"), "--z", "-3"]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let o = run(&["max-weight", &example()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--z") && err.contains("--percentile"), "{err}");
}

#[test]
fn a_backend_not_compiled_in_says_how_to_build_it() {
    if cfg!(feature = "ipopt") {
        return;
    }
    let o = run(&["predict", &example(), "--z", "0", "--backend", "ipopt"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--features ipopt"), "{err}");
    let d = scratch("backend");
    let task = d.join("ipopt.toml");
    let text = std::fs::read_to_string(example()).unwrap();
    std::fs::write(
        &task,
        format!("{text}\n[optimisation]\nbackend = \"ipopt\"\n"),
    )
    .unwrap();
    let o = run(&["percentile", task.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("optimisation.backend") && err.contains("--features ipopt"),
        "{err}"
    );
}

#[test]
fn the_summary_is_typed_written_and_read_back() {
    let d = scratch("summary");
    let out = d.join("r");
    let o = run(&[
        "percentile",
        &example(),
        "--no-per-joint",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let path = out.join("summary.json");
    let s = dynlift::files::result_dir::Summary::read(&path).unwrap();
    assert!(s.extra.as_ref().unwrap().is_percentile_search());
    assert!(
        s.prediction.details.contains_key("x"),
        "the full prediction is kept"
    );
    // Written again, it reads back the same.
    let again = d.join("again.json");
    dynlift::files::atomic::write_json(&again, &s).unwrap();
    assert_eq!(
        dynlift::files::result_dir::Summary::read(&again).unwrap(),
        s
    );
    // A field the report needs is missing: an error naming the file, not a "?" in the page.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    v["prediction"].as_object_mut().unwrap().remove("effort");
    std::fs::write(&path, v.to_string()).unwrap();
    let o = run(&["report", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("summary.json") && err.contains("effort"),
        "{err}"
    );
}

/// `text` with every "<number> ms" (a wall time) replaced by "_ ms".
fn without_timings(text: &str) -> String {
    let mut out = String::new();
    for (i, piece) in text.split(" ms").enumerate() {
        if i > 0 {
            out.push_str(" ms");
        }
        let keep = piece.trim_end_matches(|c: char| c.is_ascii_digit() || c == '.');
        out.push_str(keep);
        if keep.len() != piece.len() {
            out.push('_');
        }
    }
    out
}

#[test]
fn a_task_report_writes_nothing_but_the_report() {
    let d = scratch("report");
    let tmp = d.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let (a, b) = (d.join("a.html"), d.join("b.html"));
    let o = bin()
        .args(["report", &example(), "--out", a.to_str().unwrap()])
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_dir(&tmp).unwrap().count(),
        0,
        "a temporary was written"
    );
    let kept = d.join("kept");
    let o = run(&[
        "report",
        &example(),
        "--results",
        kept.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(kept.join("summary.json").is_file());
    // The report made in memory is the one made from the written files (timings aside).
    let (a, b) = (
        std::fs::read_to_string(a).unwrap(),
        std::fs::read_to_string(b).unwrap(),
    );
    assert_eq!(without_timings(&a), without_timings(&b));
}

#[test]
fn a_fit_that_fails_on_absurd_torques_names_the_file() {
    let d = scratch("fit");
    let o = run(&[
        "strength",
        "fit",
        "--data",
        &fixture("absurd_torques.csv"),
        "--joint",
        "knee",
        "--direction",
        "positive",
        "--cv",
        "0.2",
        "--out",
        d.join("k.toml").to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("absurd_torques.csv") && err.contains("torque_nm"),
        "{err}"
    );
    assert!(!d.join("k.toml").exists());
}

/// #16: `predict` below the lift's z* says so in words (text, JSON and the exit-3 message),
/// not only the solver's status.
#[test]
fn predict_below_z_star_says_the_strength_is_too_low() {
    let ex = example();
    let (code, out, err) = common::dynlift(&["predict", &ex, "--z", "0.5"]);
    assert_eq!(code, 3, "{out}\n{err}");
    assert!(
        out.starts_with("z = 0.5 is below this lift's required z* = "),
        "{out}"
    );
    assert!(
        err.contains("z = 0.5 is below this lift's required z* = "),
        "{err}"
    );
    let (code, out, _) = common::dynlift(&["predict", &ex, "--z", "0.5", "--json"]);
    assert_eq!(code, 3);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["required_z"]["asked_z"], 0.5);
    let z_star = v["required_z"]["z_star"].as_f64().unwrap();
    assert!(z_star > 0.5, "{z_star}");
    assert_eq!(v["population"]["database"], "default-male");
}
