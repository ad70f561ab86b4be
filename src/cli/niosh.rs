//! `dynlift niosh`: the revised NIOSH lifting equation for a task's lift (origin and
//! destination), with the work organisation from the task's `[niosh]` table or the flags.

use dynlift::api;
use dynlift::lifting::Task;
use dynlift::niosh::{Coupling, LiftEnd, NioshResult};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `dynlift niosh`.
#[derive(clap::Args, Debug)]
pub struct NioshArgs {
    /// Task file.
    task: PathBuf,
    /// Lifting frequency, lifts/min (default: the task's, else 1).
    #[arg(long, allow_negative_numbers = true)]
    frequency: Option<f64>,
    /// Work duration, h (≤ 1 short, ≤ 2 moderate, ≤ 8 long; default: the task's, else short).
    #[arg(long, allow_negative_numbers = true)]
    duration_h: Option<f64>,
    /// Hand-to-box coupling (default: the task's, else fair).
    #[arg(long, value_parser = ["good", "fair", "poor"])]
    coupling: Option<String>,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: NioshArgs) -> anyhow::Result<()> {
    let task = Task::from_file(&args.task)?;
    api::check_niosh_hands(&task, &args.task.display().to_string())?;
    let r = api::niosh(&api::NioshRequest {
        task,
        frequency_lifts_per_min: args.frequency,
        work_duration_h: args.duration_h,
        coupling: args.coupling.as_deref().map(|c| match c {
            "good" => Coupling::Good,
            "poor" => Coupling::Poor,
            _ => Coupling::Fair,
        }),
    })?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    out!("{}", describe(&r));
    Ok(())
}

fn fmt_li(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}")
    } else {
        "∞".to_string()
    }
}

fn describe(r: &api::NioshResponse) -> String {
    let input = &r.input;
    let mut s = String::new();
    writeln!(
        s,
        "revised NIOSH lifting equation for {}: load {:.1} kg, {} lifts/min, {:?} work duration, {:?} coupling, asymmetry {}°",
        r.task,
        input.load_kg,
        input.frequency_lifts_per_min,
        input.work_duration,
        input.coupling,
        input.origin.asymmetry_deg
    )
    .unwrap();
    writeln!(
        s,
        "{:<12} {:>6} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>8} {:>6}",
        "", "H cm", "V cm", "D cm", "HM", "VM", "DM", "AM", "FM", "CM", "", "RWL kg", "LI"
    )
    .unwrap();
    let travel = (input.destination.vertical_cm - input.origin.vertical_cm).abs();
    let row = |s: &mut String, name: &str, loc: &dynlift::niosh::HandLocation, x: &NioshResult| {
        writeln!(
            s,
            "{:<12} {:>6.1} {:>6.1} {:>6.1} {:>5.3} {:>5.3} {:>5.3} {:>5.3} {:>5.3} {:>5.3} {:>5} {:>8.2} {:>6}",
            name,
            loc.horizontal_cm,
            loc.vertical_cm,
            travel,
            x.hm,
            x.vm,
            x.dm,
            x.am,
            x.fm,
            x.cm,
            "",
            x.rwl_kg,
            fmt_li(x.lifting_index)
        )
        .unwrap();
    };
    row(&mut s, "origin", &input.origin, &r.origin);
    row(&mut s, "destination", &input.destination, &r.destination);
    let li = r.lifting_index.unwrap_or(f64::INFINITY);
    writeln!(
        s,
        "governing: the {} (RWL {:.2} kg, lifting index {}{})",
        match r.governing {
            LiftEnd::Origin => "origin",
            LiftEnd::Destination => "destination",
        },
        r.rwl_kg,
        fmt_li(li),
        if li > 1.0 {
            ": above 1, an increased risk of lifting-related low-back pain for some workers"
        } else {
            ""
        }
    )
    .unwrap();
    s
}
