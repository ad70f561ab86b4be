//! Reproduces the comparisons reported in BENCHMARKS.md: z* of every bundled task under the
//! default (reduced formulation, 5 control points, 31 grid points, dynamic strength) and under
//! each variant — 8 control points, a 61-point grid, the paper formulation, static strength —
//! plus the effort optimum at z = 1.
//!
//!     cargo run --release --example compare_formulations

use dynlift::lifting::{predict, Parameterisation, PredictOptions, Task};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use std::path::Path;

struct Variant {
    name: &'static str,
    apply: fn(&mut Task),
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let mut files: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let variants = [
        Variant {
            name: "default",
            apply: |_| {},
        },
        Variant {
            name: "8 control points",
            apply: |t| t.optimisation.control_points = 8,
        },
        Variant {
            name: "61 grid points",
            apply: |t| t.optimisation.grid_points = 61,
        },
        Variant {
            name: "paper formulation",
            apply: |t| t.optimisation.formulation = Parameterisation::Paper,
        },
        Variant {
            name: "static strength",
            apply: |t| t.strength.database = "static-male".into(),
        },
    ];
    print!("| task |");
    for v in &variants {
        print!(" z* {} |", v.name);
    }
    for v in &variants {
        print!(" effort@z=1 {} |", v.name);
    }
    println!();
    println!("|{}", "---|".repeat(1 + 2 * variants.len()));
    let mut sums = vec![(0.0f64, 0.0f64, 0usize); variants.len()];
    let mut esums = vec![(0.0f64, 0usize); variants.len()];
    let mut z0 = vec![0.0; files.len()];
    let mut e0 = vec![0.0f64; files.len()];
    for (i, f) in files.iter().enumerate() {
        let base = Task::from_file(f)?;
        print!("| {} |", base.name);
        let mut efforts = Vec::new();
        for (k, v) in variants.iter().enumerate() {
            let mut t = base.clone();
            (v.apply)(&mut t);
            let r = find_percentile(&t, &SearchSettings::for_task(&t, Method::Direct)?)?;
            match r.z {
                Some(z) => {
                    if k == 0 {
                        z0[i] = z;
                    }
                    let d = z - z0[i];
                    sums[k].0 += d.abs();
                    sums[k].1 = sums[k].1.max(d.abs());
                    sums[k].2 += 1;
                    print!(" {z:.3} |");
                }
                None => print!(" — |"),
            }
            let p = predict(&t, 1.0, &PredictOptions::from_task(&t)?, None)?;
            if p.is_feasible() {
                if k == 0 {
                    e0[i] = p.effort;
                }
                // Averaged over the tasks feasible at z = 1 in the default too.
                if e0[i] > 0.0 {
                    esums[k].0 += (p.effort - e0[i]) / e0[i];
                    esums[k].1 += 1;
                }
                efforts.push(format!(" {:.4} |", p.effort));
            } else {
                efforts.push(" not feasible |".to_string());
            }
        }
        println!("{}", efforts.concat());
    }
    println!();
    for (k, v) in variants.iter().enumerate() {
        let (s, m, n) = sums[k];
        let (es, en) = esums[k];
        println!(
            "{}: mean |Δz*| = {:.3}, max |Δz*| = {:.3} over {n} tasks; mean relative effort change at z = 1: {:+.2} %",
            v.name,
            s / n.max(1) as f64,
            m,
            100.0 * es / en.max(1) as f64
        );
    }
    Ok(())
}
