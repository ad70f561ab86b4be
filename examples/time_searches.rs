//! Times the three z* searches on every bundled task once each and prints the per-task times
//! (BENCHMARKS.md records the output). Enumeration runs the paper's rule from z = -3 in steps
//! of 0.01, on the first `DYNLIFT_ENUMERATE_TASKS` tasks (default 2; it takes minutes per
//! task).
//!
//!     cargo run --release --example time_searches

use dynlift::lifting::Task;
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use std::path::Path;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let enumerate_tasks: usize = std::env::var("DYNLIFT_ENUMERATE_TASKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2);
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    let mut solves = [Vec::new(), Vec::new(), Vec::new()];
    println!(
        "| task | direct z* | ms | solves | bisect z* | ms | solves | enumerate z* | ms | solves |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for i in 1..=19 {
        let task = Task::from_file(&dir.join(format!("s{i:02}.toml")))?;
        print!("| {} |", task.name);
        for (k, m) in [Method::Direct, Method::Bisect, Method::Enumerate]
            .into_iter()
            .enumerate()
        {
            if m == Method::Enumerate && i > enumerate_tasks {
                print!(" | | |");
                continue;
            }
            let r = find_percentile(&task, &SearchSettings::for_task(&task, m)?)?;
            times[k].push(r.time_s * 1e3);
            solves[k].push(r.solves as f64);
            print!(
                " {} | {:.0} | {} |",
                r.z.map_or("—".into(), |z| format!("{z:.3}")),
                r.time_s * 1e3,
                r.solves
            );
        }
        println!();
    }
    for (k, name) in ["direct", "bisect", "enumerate"].iter().enumerate() {
        let total: f64 = times[k].iter().sum();
        println!(
            "{name}: median {:.0} ms per task, median {:.0} solves, total {:.1} s",
            median(&mut times[k]),
            median(&mut solves[k]),
            total / 1e3
        );
    }
    Ok(())
}
