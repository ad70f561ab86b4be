//! Times the max-weight searches (issue #14) on `examples/task.toml` and the 19 study tasks,
//! each once per method at the worker's z-score `DYNLIFT_Z` (default 0), and prints one table
//! row per task: the weight, solves, wall and CPU (this thread) time of each method and their
//! difference; then the medians. BENCHMARKS.md ("max-weight (#14)") records the output.
//! `DYNLIFT_METHODS` picks the methods (comma-separated, default `secant,bisect`).
//!
//!     cargo run --release --example time_max_weight
//!     DYNLIFT_METHODS=secant cargo run --release --example time_max_weight

use dynlift::lifting::Task;
use dynlift::percentile::{max_weight, MaxWeightMethod, MaxWeightSettings};
use std::path::Path;
use std::time::Instant;

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// CPU time of the calling thread, s (Linux: /proc/thread-self/schedstat, ns); NaN elsewhere.
fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let z: f64 = std::env::var("DYNLIFT_Z")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0);
    let all = [MaxWeightMethod::Secant, MaxWeightMethod::Bisect];
    let methods: Vec<MaxWeightMethod> = match std::env::var("DYNLIFT_METHODS") {
        Ok(list) => all
            .into_iter()
            .filter(|m| list.split(',').any(|n| n.trim() == m.name()))
            .collect(),
        Err(_) => all.to_vec(),
    };
    let mut files = vec![root.join("examples/task.toml")];
    files.extend((1..=19).map(|i| root.join(format!("data/studies/xiang2019/s{i:02}.toml"))));
    print!("| task (z = {z}) |");
    for m in &methods {
        print!(" {} N | solves | wall ms | CPU ms |", m.name());
    }
    if methods.len() == 2 {
        print!(" ΔW N |");
    }
    println!();
    println!(
        "|---|{}{}",
        "---|---|---|---|".repeat(methods.len()),
        if methods.len() == 2 { "---|" } else { "" }
    );
    // Per method: wall and CPU ms and solves over the study tasks (the example apart).
    let mut study: Vec<[Vec<f64>; 3]> = vec![Default::default(); methods.len()];
    let mut gaps = Vec::new();
    for (i, file) in files.iter().enumerate() {
        let task = Task::from_file(file)?;
        print!("| {} |", task.name);
        let mut weights = Vec::new();
        for (k, m) in methods.iter().enumerate() {
            let settings = MaxWeightSettings::for_task(&task, z)?.with_method(*m);
            let (wall, cpu) = (Instant::now(), thread_cpu_s());
            let r = max_weight(&task, &settings)?;
            let (wall, cpu) = (wall.elapsed().as_secs_f64(), thread_cpu_s() - cpu);
            weights.push(r.max_weight_n);
            if i > 0 {
                study[k][0].push(wall * 1e3);
                study[k][1].push(cpu * 1e3);
                study[k][2].push(r.solves as f64);
            }
            print!(
                " {} | {} | {:.0} | {:.0} |",
                r.max_weight_n.map_or("—".into(), |w| format!("{w:.2}")),
                r.solves,
                wall * 1e3,
                cpu * 1e3
            );
        }
        if let [Some(a), Some(b)] = weights[..] {
            print!(" {:+.2} |", a - b);
            if i > 0 {
                gaps.push((a - b).abs());
            }
        } else if methods.len() == 2 {
            print!(" |");
        }
        println!();
    }
    for (k, m) in methods.iter().enumerate() {
        println!(
            "{} on the 19 study tasks: median {:.0} ms wall, {:.0} ms CPU, {} solves",
            m.name(),
            median(&study[k][0]),
            median(&study[k][1]),
            median(&study[k][2])
        );
    }
    if !gaps.is_empty() {
        println!(
            "|secant − bisect| on the study tasks: median {:.2} N, largest {:.2} N",
            median(&gaps),
            gaps.iter().copied().fold(0.0, f64::max)
        );
    }
    Ok(())
}
