//! `dynlift study` as a user runs it: results reused when up to date, a killed run leaves only
//! complete files and resumes, and a second process cannot write into the same directory.

use std::path::{Path, PathBuf};

mod common;
use common::bin;

fn scratch(name: &str) -> PathBuf {
    common::scratch("study", name)
}

fn study_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019")
}

fn copy_tasks(to: &Path, names: &[&str]) {
    for n in names {
        std::fs::copy(
            study_dir().join(format!("{n}.toml")),
            to.join(format!("{n}.toml")),
        )
        .unwrap();
    }
}

#[test]
fn results_are_reused_until_forced() {
    let d = scratch("reuse");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_tasks(&tasks, &["s03", "s14"]);
    let out = d.join("out");
    let run = |extra: &[&str]| {
        let o = bin()
            .arg("study")
            .arg(&tasks)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    assert!(run(&[]).contains("(0 reused"));
    assert!(run(&[]).contains("(2 reused"));
    // A result file cut short (as a power cut may leave it: the study writes without an
    // fsync per file) makes its task recomputed, not reused; a file removed likewise.
    let torques = out.join("s03/torques.svg");
    let full = std::fs::read(&torques).unwrap();
    std::fs::write(&torques, &full[..full.len() / 2]).unwrap();
    std::fs::remove_file(out.join("s14/motion.csv")).unwrap();
    assert!(run(&[]).contains("(0 reused"));
    assert_eq!(std::fs::read(&torques).unwrap().len(), full.len());
    assert!(run(&[]).contains("(2 reused"));
    assert!(run(&["--force"]).contains("(0 reused"));
    for f in [
        "results.csv",
        "results.json",
        "study_z.svg",
        "study_sticks.png",
        "s03/motion.csv",
        "s03/torques.svg",
        "s14/summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(!out.join(".dynlift.lock").exists(), "lock left behind");
}

#[test]
fn a_killed_study_leaves_complete_files_and_resumes() {
    let d = scratch("kill");
    let out = d.join("out");
    let mut child = bin()
        .arg("study")
        .arg(study_dir())
        .arg("--out")
        .arg(&out)
        .args(["--jobs", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(400));
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    // Every finished task has a complete, parseable result; its files are complete.
    let mut finished = 0;
    for i in 1..=19 {
        let tdir = out.join(format!("s{i:02}"));
        if let Ok(text) = std::fs::read_to_string(tdir.join("result.json")) {
            let _: serde_json::Value = serde_json::from_str(&text).expect("complete JSON");
            let motion = std::fs::read_to_string(tdir.join("motion.csv")).unwrap();
            assert!(motion.ends_with('\n') && motion.lines().count() > 10);
            finished += 1;
        }
    }
    // The resumed run reuses what finished, and leaves no temporary file or lock.
    let o = run_study_to_the_end(&out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("({finished} reused")),
        "{finished} finished before the kill; {stdout}"
    );
    let mut leftovers = Vec::new();
    for e in walk(&out) {
        let n = e.file_name().unwrap().to_string_lossy().into_owned();
        if n.contains(".tmp-") || n == ".dynlift.lock" {
            leftovers.push(e);
        }
    }
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_second_process_cannot_write_the_same_output() {
    let d = scratch("lock");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_tasks(&tasks, &["s03"]);
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // A live owner: this test process.
    std::fs::write(out.join(".dynlift.lock"), std::process::id().to_string()).unwrap();
    let o = study(&tasks, &out);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("another dynlift process"));
    // A stale lock (no such process) is taken over.
    std::fs::write(out.join(".dynlift.lock"), "4000000000").unwrap();
    let o = study(&tasks, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_bad_task_file_is_reported_with_exit_2() {
    let d = scratch("bad");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_tasks(&tasks, &["s03"]);
    std::fs::write(
        tasks.join("s99.toml"),
        "[subject]\nstature_m = 9.0\nmass_kg = 80.0\n",
    )
    .unwrap();
    let o = study(&tasks, d.join("out"));
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("s99.toml"), "{err}");
}

/// `study --db FILE` reads FILE relative to the working directory, as `percentile --db` does
/// (it was looked up beside each task file: "nor a file (tasks/mydb.toml)"), and a `--db` that
/// is neither a file nor a built-in name exits 2 before any work, with nothing written (it
/// exited 1 after writing the results files, every task an error row).
#[test]
fn study_db_is_relative_to_the_working_directory_and_checked_first() {
    let d = scratch("db");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_tasks(&tasks, &["s14"]);
    let db = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/strength/static-male.toml");
    std::fs::copy(&db, d.join("mydb.toml")).unwrap();
    let run = |out: &str, db: &str| {
        bin()
            .current_dir(&d)
            .args(["study", "tasks", "--out", out, "--db", db])
            .output()
            .unwrap()
    };
    let o = run("out1", "mydb.toml");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let results = std::fs::read_to_string(d.join("out1/results.json")).unwrap();
    let rows: serde_json::Value = serde_json::from_str(&results).unwrap();
    assert!(
        rows[0]["error"].is_null() && rows[0]["z"].is_f64(),
        "{results}"
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let absolute = std::fs::canonicalize(d.join("mydb.toml")).unwrap();
    assert!(
        stdout.contains(&format!("database {}", absolute.display())),
        "{stdout}"
    );
    for bad in ["nosuch", "tasks"] {
        let o = run("out2", bad);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--db"), "{bad}: {err}");
        assert!(
            !d.join("out2").exists(),
            "{bad}: the study wrote its output"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A task file whose own `strength.database` does not exist is a broken task file (exit 2,
/// named, the other tasks solved), as `dynlift percentile` treats it; it was an error row
/// found while solving, and the study exited 1 as for a full disk.
#[test]
fn a_task_whose_database_is_missing_is_a_bad_task_file() {
    let d = scratch("task-db");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    copy_tasks(&tasks, &["s14"]);
    let text = std::fs::read_to_string(study_dir().join("s03.toml")).unwrap();
    let t: toml::Table = toml::from_str(&text).unwrap();
    assert!(t.contains_key("strength"), "s03.toml has no [strength]");
    let bad: String = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("database") {
                "database = \"nosuch.toml\"".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(bad.contains("nosuch.toml"));
    std::fs::write(tasks.join("s03.toml"), bad).unwrap();
    let o = study(&tasks, d.join("out"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("s03.toml") && err.contains("nosuch.toml"),
        "{err}"
    );
    assert!(d.join("out/s14/summary.json").exists(), "{err}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `dynlift study TASKS --out OUT`, its output.
fn study(
    tasks: impl AsRef<std::ffi::OsStr>,
    out: impl AsRef<std::ffi::OsStr>,
) -> std::process::Output {
    bin()
        .arg("study")
        .arg(tasks)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

/// Run the bundled study into `out` until it finishes; it must succeed.
fn run_study_to_the_end(out: &Path) -> std::process::Output {
    let o = study(study_dir(), out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

fn walk(d: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(d) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// A file a killed run left under its final name is complete: a PNG ends with its IEND chunk,
/// an SVG with `</svg>`, JSON parses, CSV and HTML end with a newline or their closing tag.
fn assert_complete(p: &Path) {
    let bytes = std::fs::read(p).unwrap();
    let name = p.display();
    match p.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "png" => assert!(
            bytes.len() > 12 && &bytes[bytes.len() - 8..bytes.len() - 4] == b"IEND",
            "{name}: PNG without its IEND chunk"
        ),
        "svg" => assert!(
            String::from_utf8_lossy(&bytes)
                .trim_end()
                .ends_with("</svg>"),
            "{name}: truncated SVG"
        ),
        "json" => {
            serde_json::from_slice::<serde_json::Value>(&bytes)
                .unwrap_or_else(|e| panic!("{name}: incomplete JSON: {e}"));
        }
        "csv" => assert!(bytes.ends_with(b"\n"), "{name}: truncated CSV"),
        "html" => assert!(
            String::from_utf8_lossy(&bytes)
                .trim_end()
                .ends_with("</html>"),
            "{name}: truncated HTML"
        ),
        _ => {}
    }
}

#[test]
fn kills_at_random_moments_leave_only_complete_files_and_the_run_finishes() {
    let d = scratch("random-kills");
    let out = d.join("out");
    // Seeded moments (a small LCG), so a failure can be replayed: 6 kills of one output
    // directory, each run resuming the last, 30–1500 ms after its start.
    let mut state: u64 = 20261215;
    for round in 0..6 {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay_ms = 30 + (state >> 33) % 1470;
        let mut child = bin()
            .arg("study")
            .arg(study_dir())
            .arg("--out")
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        child.kill().unwrap(); // SIGKILL: no chance to clean up
        child.wait().unwrap();
        for f in walk(&out) {
            let n = f.file_name().unwrap().to_string_lossy().into_owned();
            if n.contains(".tmp-") || n == ".dynlift.lock" {
                continue; // a killed run's temporaries: the next run removes them
            }
            assert_complete(&f);
        }
        eprintln!("round {round}: killed after {delay_ms} ms");
    }
    // The last run finishes, every file is complete, and nothing temporary is left.
    run_study_to_the_end(&out);
    let files = walk(&out);
    for f in &files {
        let n = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !n.contains(".tmp-") && n != ".dynlift.lock",
            "left over: {f:?}"
        );
        assert_complete(f);
    }
    for i in 1..=19 {
        assert!(
            out.join(format!("s{i:02}/result.json")).is_file(),
            "s{i:02} missing after the final run"
        );
    }
}
