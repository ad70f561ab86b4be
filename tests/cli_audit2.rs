//! Findings of the second black-box audit of the release binary (session 19, helper audit19),
//! each as the command that showed it: a study report that silently dropped (or showed another
//! run's) task directories, and the others listed on each test.

use std::path::{Path, PathBuf};

mod common;
use common::{run, stderr};

fn scratch(name: &str) -> PathBuf {
    common::scratch("audit2", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A light lift without postures: its percentile search takes a fraction of a second.
fn light_task(name: &str, weight_n: f64, duration_s: f64) -> String {
    format!(
        "name = \"{name}\"\n[subject]\nstature_m = 1.75\nmass_kg = 75\n[box]\nweight_n = {weight_n}\n\
         [lift]\nduration_s = {duration_s}\nhand_start = {{ z_m = 0.40, y_m = 0.30 }}\n\
         hand_end = {{ z_m = 0.35, y_m = 0.90 }}\n"
    )
}

/// A study of two light tasks `a` and `b` in `dir/tasks`, written into `dir/out`.
fn two_task_study(dir: &Path) -> (PathBuf, PathBuf) {
    let tasks = dir.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    for n in ["a", "b"] {
        std::fs::write(tasks.join(format!("{n}.toml")), light_task(n, 100.0, 1.0)).unwrap();
    }
    let out = dir.join("out");
    let o = run(&["study", s(&tasks), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    (tasks, out)
}

/// `dynlift report STUDY_DIR` read each task directory with `.ok()`: one whose summary.json was
/// another task's was shown as this row's, one with a file missing or unreadable was shown as
/// "no prediction was written", exit 0. Now each is an input error naming the file.
#[test]
fn a_study_report_names_the_task_file_that_disagrees_with_its_row() {
    let dir = scratch("study-report");
    let (_, out) = two_task_study(&dir);
    let report = |out: &Path| run(&["report", s(out)]);
    let o = report(&out);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // Another task's summary.json.
    let case = dir.join("other-summary");
    copy_dir(&out, &case);
    std::fs::copy(case.join("b/summary.json"), case.join("a/summary.json")).unwrap();
    // This task's summary.json from another run: another z* than its row's.
    let case = dir.join("other-run");
    copy_dir(&out, &case);
    let path = case.join("a/summary.json");
    let mut summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let z = summary["extra"]["z"].as_f64().unwrap();
    summary["extra"]["z"] = serde_json::json!(z + 0.1);
    std::fs::write(&path, serde_json::to_string_pretty(&summary).unwrap()).unwrap();
    let o = report(&case);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a/summary.json") && err.contains("extra.z"),
        "{err}"
    );

    // A file missing, a file unreadable, the whole directory gone.
    for (name, spoil) in [
        (
            "missing",
            &(|d: &Path| std::fs::remove_file(d.join("a/torques.csv")).unwrap()) as &dyn Fn(&Path),
        ),
        ("garbled", &|d: &Path| {
            std::fs::write(d.join("a/motion.csv"), "garbage\n").unwrap()
        }),
        ("gone", &|d: &Path| {
            std::fs::remove_dir_all(d.join("a")).unwrap()
        }),
    ] {
        let case = dir.join(name);
        copy_dir(&out, &case);
        std::fs::remove_file(case.join("report.html")).unwrap();
        spoil(&case);
        let o = report(&case);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        let file = match name {
            "missing" => "a/torques.csv",
            "garbled" => "a/motion.csv",
            _ => "a/summary.json",
        };
        assert!(err.contains(file), "{name}: {err}");
        assert!(!case.join("report.html").exists(), "{name}");
    }
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// A study task whose search gave a motion and then, its file changed, gives none (here a box
/// too heavy to lift) kept the earlier run's summary.json, CSV files and figures: the study's
/// stick figure drew the old motion under "a: no result", `dynlift report OUT` showed its
/// figures beside the row "infeasible_at_upper_bound", exit 0. Now the run removes them (and a
/// directory left so by an older dynlift is recomputed, not reused, so that its run removes
/// them).
#[test]
fn a_study_task_that_no_longer_has_a_motion_keeps_no_files_of_the_one_it_had() {
    let dir = scratch("stale-files");
    let (tasks, out) = two_task_study(&dir);
    assert!(out.join("a/summary.json").exists());
    let sticks_before = std::fs::read_to_string(out.join("study_sticks.svg")).unwrap();
    // An older dynlift's leftover: keep a copy of the result files to put back afterwards.
    let keep = dir.join("keep");
    copy_dir(&out.join("a"), &keep);
    std::fs::write(tasks.join("a.toml"), light_task("a", 1000.0, 0.2)).unwrap();
    let o = run(&["study", s(&tasks), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let left: Vec<String> = std::fs::read_dir(out.join("a"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["result.json"], "only the cache entry is left");
    let sticks = std::fs::read_to_string(out.join("study_sticks.svg")).unwrap();
    let strokes = |svg: &str| svg.matches("<polyline").count();
    assert!(
        strokes(&sticks) < strokes(&sticks_before),
        "a's motion is not drawn"
    );
    let o = run(&["report", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The result files of a's first run put back beside its new cache entry: the report
    // names them, and the next run recomputes the task and removes them.
    for e in std::fs::read_dir(&keep).unwrap() {
        let e = e.unwrap();
        if e.file_name() != "result.json" {
            std::fs::copy(e.path(), out.join("a").join(e.file_name())).unwrap();
        }
    }
    let o = run(&["report", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("a/summary.json") && err.contains("extra.z"),
        "{err}"
    );
    let o = run(&["study", s(&tasks), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("(1 reused"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!out.join("a/summary.json").exists());
    let o = run(&["report", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// A result directory whose summary.json is of another task with the same sampling (a copy
/// mixed up: same duration and grid, so torques.csv and ground.csv still match motion.csv's
/// times) was exported and reported silently under the other task's name, subject and box:
/// `cp B/summary.json A/; dynlift export opensim A` wrote `B.mot` holding A's motion. Now the
/// motion is checked to be the summary task's (its span, and a feasible prediction's hands at
/// the task's hand positions), an input error naming summary.json.
#[test]
fn a_result_directory_whose_summary_is_another_tasks_is_refused() {
    let dir = scratch("mixed-summary");
    let other_hands = light_task("b", 100.0, 1.0).replace("z_m = 0.40", "z_m = 0.45");
    let other_duration = light_task("c", 100.0, 1.2);
    for (n, text) in [
        ("a", light_task("a", 100.0, 1.0)),
        ("b", other_hands),
        ("c", other_duration),
    ] {
        let task = dir.join(format!("{n}.toml"));
        std::fs::write(&task, text).unwrap();
        let o = run(&[
            "percentile",
            s(&task),
            "--no-per-joint",
            "--out",
            s(&dir.join(n)),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    }
    let a = dir.join("a");
    let o = run(&["export", "opensim", s(&a)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    for (other, field) in [("b", "task.lift.hand_start"), ("c", "task.lift.duration_s")] {
        std::fs::copy(dir.join(other).join("summary.json"), a.join("summary.json")).unwrap();
        for args in [
            vec!["export", "opensim", s(&a), "--out", s(&dir.join("mot"))],
            vec!["report", s(&a)],
        ] {
            let o = run(&args);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(
                err.contains("a/summary.json") && err.contains(field) && err.contains("motion.csv"),
                "{args:?}: {err}"
            );
        }
    }
    assert!(!dir.join("mot").exists(), "nothing exported");
}

/// A plain plate CSV (lab Z up, as the fixture trial) of body weight over `from_s`…`to_s` at
/// 100 Hz.
fn partial_plate(dir: &Path, name: &str, from_s: f64, to_s: f64) -> PathBuf {
    let mut text = String::from("time,fx,fy,fz\n");
    let n = ((to_s - from_s) / 0.01).round() as usize;
    for i in 0..=n {
        text += &format!("{:.3},0,0,784.8\n", from_s + i as f64 * 0.01);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// `dynlift analyze lift.trc --window 0.5..2 --plates plate.csv` with a plate file covering only
/// part of the trial compared the plates over the frames it covered, saying only "plates (26
/// frames)", and a lift it did not cover at all got "no frame of the lift has a loaded plate"
/// (the plate was not unloaded: it had no sample). Now the plate's coverage is warned about, the
/// lift's line says how many of its frames have no plate sample, and a lift without any sample
/// says so.
#[test]
fn analyze_says_when_the_plates_do_not_cover_the_lift() {
    let dir = scratch("partial-plate");
    let trial = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/markers/lift.trc");
    let analyze = |plate: &Path| {
        let o = run(&[
            "analyze",
            s(&trial),
            "--mass",
            "80",
            "--box-weight",
            "0",
            "--window",
            "0.5..2",
            "--plates",
            s(plate),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let out = analyze(&partial_plate(&dir, "first_second.csv", 0.0, 1.0));
    assert!(
        out.contains("plates (26 frames; 50 of the lift's 76 have no plate sample)"),
        "{out}"
    );
    assert!(
        out.contains("first_second.csv (plate 1): its samples span 0.000–1.000 s")
            && out.contains("80 of the trial's 131 frames have no plate sample"),
        "{out}"
    );
    let out = analyze(&partial_plate(&dir, "after.csv", 2.2, 2.3));
    assert!(
        out.contains("plates (0 frames): the plate files have no sample in the lift's 76 frames"),
        "{out}"
    );
    let out = analyze(&partial_plate(&dir, "all.csv", 0.0, 2.6));
    assert!(out.contains("plates (76 frames): "), "{out}");
    assert!(!out.contains("no plate sample"), "{out}");
}

/// `posture from-markers lift.trc --all-reps --task-out DIR` (an existing directory) wrote
/// `DIR_rep1.toml` beside the directory, and `--task-out DIR/` failed after the search with the
/// OS's "Not a directory" (os error 20). Now both are refused before any search, naming the
/// flag and what to give.
#[test]
fn a_task_out_that_names_a_directory_is_refused_before_any_search() {
    let dir = scratch("task-out-dir");
    let trial = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/markers/lift.trc");
    let existing = dir.join("tasks");
    std::fs::create_dir_all(&existing).unwrap();
    let missing = format!("{}/", dir.join("new").display());
    for (out, reps) in [
        (s(&existing), "--all-reps"),
        (s(&existing), "--rep=1"),
        (missing.as_str(), "--all-reps"),
        (missing.as_str(), "--rep=1"),
    ] {
        let o = run(&[
            "posture",
            "from-markers",
            s(&trial),
            reps,
            "--stature",
            "1.8",
            "--mass",
            "80",
            "--task-out",
            out,
            "--no-check",
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{out} {reps}: {err}");
        assert!(
            err.contains("--task-out") && err.contains("names a directory"),
            "{out} {reps}: {err}"
        );
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["tasks"], "nothing written beside the directory");
    assert_eq!(std::fs::read_dir(&existing).unwrap().count(), 0);
}

/// `dynlift report task.toml --out task.toml` replaced the task file with the HTML report (after
/// its search), and `report RESULT_DIR --out RESULT_DIR/summary.json` (or a study's
/// `results.json`) the file the report was read from, exit 0. Now an input error naming
/// `--out`, before any search; the files are kept.
#[test]
fn a_report_never_replaces_the_file_it_is_made_from() {
    let dir = scratch("report-over-input");
    let task = dir.join("a.toml");
    let text = light_task("a", 100.0, 1.0);
    std::fs::write(&task, &text).unwrap();
    let o = run(&[
        "report",
        s(&task),
        "--out",
        s(&dir.join(".").join("a.toml")),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--out") && err.contains("a file the report reads"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&task).unwrap(), text);

    let (_, out) = two_task_study(&dir);
    for victim in [
        out.join("a/summary.json"),
        out.join("results.json"),
        out.join("b/motion.csv"),
    ] {
        let input = if victim.ends_with("a/summary.json") {
            out.join("a")
        } else {
            out.clone()
        };
        let before = std::fs::read(&victim).unwrap();
        let o = run(&["report", s(&input), "--out", s(&victim)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", victim.display());
        assert!(err.contains("a file the report reads"), "{err}");
        assert_eq!(std::fs::read(&victim).unwrap(), before);
    }
    let o = run(&["report", s(&out.join("a")), "--out", s(&dir.join("a.html"))]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// `posture from-markers lift.trc --out lift.trc` (or `--task-out lift.trc`) replaced the lab's
/// trial with the motion CSV (the task file), exit 0. Now an input error naming the flag, before
/// any work; the trial is kept.
#[test]
fn from_markers_never_replaces_the_trial_it_reads() {
    let dir = scratch("over-trial");
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/markers/lift.trc");
    let trial = dir.join("lift.trc");
    std::fs::copy(&fixture, &trial).unwrap();
    let before = std::fs::read(&trial).unwrap();
    let same = dir.join(".").join("lift.trc");
    for (flag, extra) in [("--out", vec![]), ("--task-out", vec!["--no-check"])] {
        let mut args = vec![
            "posture",
            "from-markers",
            s(&trial),
            "--window",
            "0.5..2",
            "--stature",
            "1.8",
            "--mass",
            "80",
            flag,
            s(&same),
        ];
        args.extend(extra);
        let o = run(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{flag}: {err}");
        assert!(
            err.contains(flag) && err.contains("is the trial"),
            "{flag}: {err}"
        );
        assert_eq!(std::fs::read(&trial).unwrap(), before, "{flag}");
    }
}

/// `max-weight --percentile 90` stated its bracket at "z = 1.2815515655446004": every z of the
/// certainty line is now given to four places.
#[test]
fn the_max_weight_bracket_gives_its_z_to_four_places() {
    let o = run(&["max-weight", &common::example(), "--percentile", "90"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text.lines().nth(1).unwrap_or_default();
    assert!(line.contains("feasible at z = 1.2816 "), "{line}");
    assert!(!line.contains("1.28155"), "{line}");
}
