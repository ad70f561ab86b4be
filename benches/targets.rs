//! Every end-to-end speed target of issue #14 in one run, old binary against new.
//!
//! `cargo bench --bench targets` runs the freshly built `dynlift` on the bundled study and the
//! example task and prints a Markdown table. With `DYNLIFT_BASELINE=/path/to/old/dynlift` it
//! runs that binary too, alternating old and new task by task so that both see the same load,
//! and gives the ratios: the "before/after table from one run" the issue asks for.
//!
//! Each figure is the median over the study's 19 tasks of the best of `DYNLIFT_TARGET_REPS`
//! (default 3) repetitions. Two clocks are reported: the library's own `time_s` /
//! `solve_time_s` from `--json` (wall time inside the search or the solve, without process
//! start), and the process's CPU time (user + system, from `getrusage(RUSAGE_CHILDREN)`;
//! includes start-up, reading the task and the strength database). The percentile and predict
//! rows run on one core (`RAYON_NUM_THREADS=1`: the certified search's starts would otherwise
//! run on every core, and the targets are per core), except the row marked "all cores", which
//! is the wall time `dynlift serve` and the CLI answer in; `max-weight` and `dynlift study` use
//! every core, so their rows give wall time.
//!
//! The evaluation and inverse-dynamics targets are criterion benches of their own
//! (`cargo bench --bench lifting`, `--bench dynamics`); this file covers the commands.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

#[repr(C)]
struct Timeval {
    tv_sec: i64,
    tv_usec: i64,
}

#[repr(C)]
struct Rusage {
    utime: Timeval,
    stime: Timeval,
    rest: [i64; 14],
}

extern "C" {
    fn getrusage(who: i32, usage: *mut Rusage) -> i32;
}

/// Linux's RUSAGE_CHILDREN: the CPU time of every waited-for child.
const RUSAGE_CHILDREN: i32 = -1;

/// User + system CPU time of all children waited for so far.
fn children_cpu() -> Duration {
    let mut r = Rusage {
        utime: Timeval {
            tv_sec: 0,
            tv_usec: 0,
        },
        stime: Timeval {
            tv_sec: 0,
            tv_usec: 0,
        },
        rest: [0; 14],
    };
    // SAFETY: getrusage writes one struct rusage (144 bytes on x86-64 Linux) to the pointer.
    let rc = unsafe { getrusage(RUSAGE_CHILDREN, &mut r) };
    assert_eq!(rc, 0, "getrusage(RUSAGE_CHILDREN) failed");
    let us = |t: &Timeval| t.tv_sec as u64 * 1_000_000 + t.tv_usec as u64;
    Duration::from_micros(us(&r.utime) + us(&r.stime))
}

/// One run of a command: its wall time, its CPU time and its JSON output (if any).
struct Run {
    wall: f64,
    cpu: f64,
    json: Option<serde_json::Value>,
}

fn run(bin: &Path, args: &[&str], one_core: bool) -> Run {
    let cpu0 = children_cpu();
    let t0 = Instant::now();
    let mut command = Command::new(bin);
    if one_core {
        command.env("RAYON_NUM_THREADS", "1");
    }
    let out = command
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", bin.display()));
    let wall = t0.elapsed().as_secs_f64();
    let cpu = (children_cpu() - cpu0).as_secs_f64();
    assert!(
        out.status.success(),
        "{} {:?} failed: {}",
        bin.display(),
        args,
        String::from_utf8_lossy(&out.stderr)
    );
    let json = serde_json::from_slice(&out.stdout).ok();
    Run { wall, cpu, json }
}

/// A number at a JSON path such as `prediction.solve_time_s`.
fn field(json: &serde_json::Value, path: &str) -> f64 {
    let mut v = json;
    for key in path.split('.') {
        v = &v[key];
    }
    v.as_f64()
        .unwrap_or_else(|| panic!("no number at {path} in the JSON output"))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Per binary, per task: the best (smallest) of the repetitions of (library time, CPU time).
struct Row {
    name: &'static str,
    target: &'static str,
    /// For each binary: (median library time s, median CPU s, max library time s, median solves).
    results: Vec<(f64, f64, f64, f64)>,
}

/// Runs `args(task)` on every task for every binary, alternating binaries per task; on one
/// core (`RAYON_NUM_THREADS=1`) when `one_core`.
fn per_task(
    bins: &[PathBuf],
    tasks: &[PathBuf],
    reps: usize,
    one_core: bool,
    args: impl Fn(&str) -> Vec<String>,
    time_field: &str,
    solves_field: Option<&str>,
) -> Vec<(f64, f64, f64, f64)> {
    let mut lib = vec![Vec::new(); bins.len()];
    let mut cpu = vec![Vec::new(); bins.len()];
    let mut solves = vec![Vec::new(); bins.len()];
    for task in tasks {
        let a = args(task.to_str().unwrap());
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let mut best = vec![(f64::INFINITY, f64::INFINITY, 0.0); bins.len()];
        for _ in 0..reps {
            for (b, bin) in bins.iter().enumerate() {
                let r = run(bin, &a, one_core);
                let json = r.json.expect("--json output");
                let t = field(&json, time_field);
                let s = solves_field.map_or(0.0, |f| field(&json, f));
                best[b].0 = best[b].0.min(t);
                best[b].1 = best[b].1.min(r.cpu);
                best[b].2 = s;
            }
        }
        for b in 0..bins.len() {
            lib[b].push(best[b].0);
            cpu[b].push(best[b].1);
            solves[b].push(best[b].2);
        }
    }
    (0..bins.len())
        .map(|b| {
            let max = lib[b].iter().cloned().fold(0.0, f64::max);
            (
                median(lib[b].clone()),
                median(cpu[b].clone()),
                max,
                median(solves[b].clone()),
            )
        })
        .collect()
}

fn main() {
    // `cargo bench` passes `--bench` and filters; this harness takes none.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let new = PathBuf::from(env!("CARGO_BIN_EXE_dynlift"));
    let mut bins = Vec::new();
    let mut labels = Vec::new();
    if let Ok(old) = std::env::var("DYNLIFT_BASELINE") {
        bins.push(PathBuf::from(&old));
        labels.push(format!("old ({old})"));
    }
    bins.push(new);
    labels.push("new (this build)".to_string());
    let reps: usize = std::env::var("DYNLIFT_TARGET_REPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let study = root.join("data/studies/xiang2019");
    let mut tasks: Vec<PathBuf> = std::fs::read_dir(&study)
        .expect("the bundled study")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    tasks.sort();
    let example = root.join("examples/task.toml");
    let example = [example];

    let mut rows = Vec::new();
    let s = |v: &[&str], t: &str| {
        let mut a: Vec<String> = v.iter().map(|x| x.to_string()).collect();
        a.insert(1, t.to_string());
        a
    };
    eprintln!("certified percentile, study tasks …");
    rows.push(Row {
        name: "certified percentile (default), per study task, with the per-joint z, one core",
        target: "≤ 10 ms",
        results: per_task(
            &bins,
            &tasks,
            reps,
            true,
            |t| s(&["percentile", "--json"], t),
            "time_s",
            Some("solves"),
        ),
    });
    rows.push(Row {
        name: "certified percentile, per study task, `--no-per-joint`, one core",
        target: "≤ 10 ms",
        results: per_task(
            &bins,
            &tasks,
            reps,
            true,
            |t| s(&["percentile", "--json", "--no-per-joint"], t),
            "time_s",
            Some("solves"),
        ),
    });
    rows.push(Row {
        name: "the same on all cores (wall: what the CLI and `dynlift serve` answer in)",
        target: "—",
        results: per_task(
            &bins,
            &tasks,
            reps,
            false,
            |t| s(&["percentile", "--json", "--no-per-joint"], t),
            "time_s",
            Some("solves"),
        ),
    });
    eprintln!("direct percentile, study tasks …");
    rows.push(Row {
        name:
            "direct percentile, per study task, `--no-per-joint` (for the certified/direct ratio)",
        target: "—",
        results: per_task(
            &bins,
            &tasks,
            reps,
            true,
            |t| {
                s(
                    &[
                        "percentile",
                        "--json",
                        "--no-per-joint",
                        "--method",
                        "direct",
                    ],
                    t,
                )
            },
            "time_s",
            Some("solves"),
        ),
    });
    eprintln!("one effort solve at z = 2, study tasks …");
    rows.push(Row {
        name: "one effort solve at z = 2 from the default start, per study task (`predict --z 2`)",
        target: "≤ 3 ms",
        results: per_task(
            &bins,
            &tasks,
            reps,
            true,
            |t| s(&["predict", "--json", "--z", "2"], t),
            "solve_time_s",
            Some("iterations"),
        ),
    });
    eprintln!("max-weight, example task …");
    rows.push(Row {
        name: "`max-weight --z 0`, example task",
        target: "≤ 100 ms",
        results: per_task(
            &bins,
            &example,
            reps.min(2),
            false,
            |t| s(&["max-weight", "--json", "--z", "0"], t),
            "time_s",
            Some("solves"),
        ),
    });

    // Start-up alone (a command that does no science), and `posture predict` (no `time_s` in
    // its JSON: process CPU minus the start-up's).
    let startup: Vec<f64> = bins
        .iter()
        .map(|b| {
            (0..5)
                .map(|_| run(b, &["strength", "percentile", "0.5"], true).cpu)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    let posture: Vec<f64> = bins
        .iter()
        .map(|b| {
            let a = [
                "posture",
                "predict",
                "--stature",
                "1.75",
                "--mass",
                "75",
                "--hand",
                "y=0.30,z=0.40",
                "--strategy",
                "squat",
                "--json",
            ];
            (0..5)
                .map(|_| run(b, &a, true).cpu)
                .fold(f64::INFINITY, f64::min)
        })
        .collect();

    // The default study into empty directories (wall, every core, figures included).
    eprintln!("the study …");
    let mut study_wall = vec![f64::INFINITY; bins.len()];
    let mut study_cpu = vec![f64::INFINITY; bins.len()];
    let tmp = std::env::temp_dir().join(format!("dynlift-targets-{}", std::process::id()));
    for rep in 0..reps {
        for (b, bin) in bins.iter().enumerate() {
            let out = tmp.join(format!("{b}-{rep}"));
            let r = run(bin, &["study", "--out", out.to_str().unwrap()], false);
            study_wall[b] = study_wall[b].min(r.wall);
            study_cpu[b] = study_cpu[b].min(r.cpu);
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);

    let ms = |s: f64| format!("{:.1} ms", s * 1e3);
    println!();
    println!(
        "Binaries: {}. Best of {reps} repetitions per task, then the median over tasks.",
        labels.join(" / ")
    );
    println!();
    let head: Vec<String> = labels
        .iter()
        .map(|l| l.split(' ').next().unwrap().to_string())
        .collect();
    print!("| what | target |");
    for h in &head {
        print!(" {h}: median (max) in the library; process CPU; solves |");
    }
    if bins.len() == 2 {
        print!(" old/new |");
    }
    println!();
    print!("|---|---|");
    for _ in &head {
        print!("---|");
    }
    if bins.len() == 2 {
        print!("---|");
    }
    println!();
    for row in &rows {
        print!("| {} | {} |", row.name, row.target);
        for r in &row.results {
            print!(" {} ({}); {}; {} |", ms(r.0), ms(r.2), ms(r.1), r.3);
        }
        if bins.len() == 2 {
            print!(" {:.2}× |", row.results[0].0 / row.results[1].0);
        }
        println!();
    }
    print!("| `posture predict`, process CPU minus start-up | ≤ 1 ms |");
    for (p, s0) in posture.iter().zip(&startup) {
        print!(" {} (start-up {}) |", ms((p - s0).max(0.0)), ms(*s0));
    }
    if bins.len() == 2 {
        print!(" |");
    }
    println!();
    print!("| `dynlift study` into an empty directory, wall (CPU), all cores | ≤ 0.3 s |");
    for (w, c) in study_wall.iter().zip(&study_cpu) {
        print!(" {} ({}) |", ms(*w), ms(*c));
    }
    if bins.len() == 2 {
        print!(" {:.2}× |", study_wall[0] / study_wall[1]);
    }
    println!();
    if bins.len() == 2 {
        let cert = &rows[1].results;
        let direct = &rows[2].results;
        println!();
        println!(
            "certified/direct (no per-joint), median library time: old {:.2}×, new {:.2}×",
            cert[0].0 / direct[0].0,
            cert[1].0 / direct[1].0
        );
    }
}
