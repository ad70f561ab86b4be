//! `dynlift posture predict` and `dynlift posture from-markers`: parse, call the library, print.

use super::analyze::{event_request, import_with_model, TrialArgs};
use anyhow::Context;
use dynlift::api::capture::{
    make_solvable, trial_lift, trial_motion_csv, FromMarkersReport, TaskFileReport,
};
use dynlift::capture::{export::hand_for_task, task_from_trial, EventRequest, TaskSkeletonInputs};
use dynlift::error::check_range;
use dynlift::model::SubjectSpec;
use dynlift::posture::predict::Strategy;
use dynlift::Error;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `dynlift posture`.
#[derive(clap::Args, Debug)]
pub struct PostureArgs {
    #[command(subcommand)]
    command: PostureCommand,
}

#[derive(clap::Subcommand, Debug)]
enum PostureCommand {
    /// Predict a statically balanced posture with the hands at a target (no motion capture).
    Predict(PredictArgs),
    /// Joint angles, events and a task skeleton from a motion-capture marker file.
    FromMarkers(Box<FromMarkersArgs>),
}

/// How the person reaches the target.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum StrategyArg {
    /// Large ankle dorsiflexion and knee flexion, small spine flexion.
    Squat,
    /// Large spine and hip flexion, knees nearly straight.
    Stoop,
    /// Between squat and stoop.
    Mixed,
    /// Standing upright (e.g. the box at a table).
    Upright,
}

#[derive(clap::Args, Debug)]
struct PredictArgs {
    /// Stature, m (1.2–2.3).
    #[arg(long, allow_negative_numbers = true)]
    stature: f64,
    /// Body mass, kg (30–250).
    #[arg(long, allow_negative_numbers = true)]
    mass: f64,
    /// Hand (grip centre) target: `y=HEIGHT,z=FORWARD` in m (height above the ground, distance
    /// in front of the ankle), e.g. `y=0.07,z=0.42`.
    #[arg(long)]
    hand: String,
    /// Posture strategy.
    #[arg(long, value_enum)]
    strategy: StrategyArg,
    #[command(flatten)]
    box_: BoxArgs,
}

#[derive(clap::Args, Debug)]
struct FromMarkersArgs {
    #[command(flatten)]
    trial: TrialArgs,
    /// Write the coordinates as a motion CSV (readable by `dynlift inverse-dynamics`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write a task file (needs --stature and --mass; events default to auto). With
    /// --all-reps, one file per lift: NAME_rep1.toml, NAME_rep2.toml, …
    #[arg(long, requires_all = ["stature", "mass"])]
    task_out: Option<PathBuf>,
    /// Write the task without first checking that it is feasible at the strongest z searched.
    #[arg(long)]
    no_check: bool,
    /// Stature, m (default: estimated from the markers' leg length).
    #[arg(long, allow_negative_numbers = true)]
    stature: Option<f64>,
    /// Body mass, kg (only written to the task file).
    #[arg(long, allow_negative_numbers = true)]
    mass: Option<f64>,
    #[command(flatten)]
    box_: BoxArgs,
}

/// The box of both posture commands (held at the hands in `predict`, written to the task file
/// in `from-markers`), and `--json`.
#[derive(clap::Args, Debug)]
struct BoxArgs {
    /// Box weight, N (0–1000): held at the hands (`predict`), written to the task file
    /// (`from-markers`).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    box_weight: f64,
    /// Front-to-back box size, m (collision radius = depth/2).
    #[arg(long, default_value_t = 0.30, allow_negative_numbers = true)]
    box_depth: f64,
    /// Print the result as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(args: PostureArgs) -> anyhow::Result<()> {
    match args.command {
        PostureCommand::Predict(a) => run_predict(a),
        PostureCommand::FromMarkers(a) => run_from_markers(*a),
    }
}

/// Parse `key=value,key=value` into pairs; `flag` names the option in errors.
fn parse_pairs(text: &str, flag: &str, keys: &[&str]) -> dynlift::Result<Vec<(String, String)>> {
    let mut out: Vec<(String, String)> = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((k, v)) = part.split_once('=') else {
            return Err(Error::input(
                "command line",
                flag,
                format!("{part:?} is not KEY=VALUE (keys: {})", keys.join(", ")),
            ));
        };
        let k = k.trim().to_ascii_lowercase();
        if !keys.contains(&k.as_str()) {
            return Err(Error::input(
                "command line",
                flag,
                format!("unknown key {k:?}; allowed: {}", keys.join(", ")),
            ));
        }
        if out.iter().any(|(have, _)| *have == k) {
            return Err(Error::input(
                "command line",
                flag,
                format!("{k} given twice"),
            ));
        }
        out.push((k, v.trim().to_string()));
    }
    Ok(out)
}

fn parse_hand(text: &str) -> dynlift::Result<[f64; 2]> {
    let pairs = parse_pairs(text, "--hand", &["y", "z"])?;
    let get = |key: &str| -> dynlift::Result<f64> {
        let v = pairs.iter().find(|(k, _)| k == key).ok_or_else(|| {
            Error::input(
                "command line",
                "--hand",
                format!("{key} is missing; give y=HEIGHT,z=FORWARD in m"),
            )
        })?;
        v.1.parse::<f64>().map_err(|_| {
            Error::input(
                "command line",
                "--hand",
                format!("{key}={} is not a number", v.1),
            )
        })
    };
    Ok([get("z")?, get("y")?])
}

fn run_predict(a: PredictArgs) -> anyhow::Result<()> {
    let hand = parse_hand(&a.hand)?;
    let strategy = match a.strategy {
        StrategyArg::Squat => Strategy::Squat,
        StrategyArg::Stoop => Strategy::Stoop,
        StrategyArg::Mixed => Strategy::Mixed,
        StrategyArg::Upright => Strategy::Upright,
    };
    let p = dynlift::api::posture(&dynlift::api::PostureRequest {
        subject: SubjectSpec::male(a.stature, a.mass),
        hand_m: hand,
        strategy,
        box_weight_n: a.box_.box_weight,
        box_depth_m: a.box_.box_depth,
    })?;
    if a.box_.json {
        outln!("{}", serde_json::to_string_pretty(&p)?);
        return Ok(());
    }
    let mut o = String::new();
    writeln!(
        o,
        "Posture ({}) for hand target z = {:.3} m, y = {:.3} m, box {:.1} N; stature {:.3} m, mass {:.1} kg",
        strategy.name(),
        hand[0],
        hand[1],
        a.box_.box_weight,
        a.stature,
        a.mass
    )?;
    writeln!(
        o,
        "  {:<9} {:>10} {:>12} {:>14}",
        "joint", "model deg", "flexion deg", "torque N·m"
    )?;
    let names = ["spine", "shoulder", "elbow", "hip", "knee", "ankle"];
    for (j, name) in names.iter().enumerate() {
        writeln!(
            o,
            "  {:<9} {:>10.2} {:>12.2} {:>14.1}",
            name,
            p.q[j].to_degrees(),
            p.flexion_deg[j],
            p.joint_torques_n_m[j]
        )?;
    }
    writeln!(
        o,
        "  (flexion: anatomical, ankle = dorsiflexion; torques model sign, both sides)"
    )?;
    writeln!(
        o,
        "Trunk inclination {:.1}° from vertical; hand at z = {:.4} m, y = {:.4} m",
        p.trunk_inclination_deg, p.hand[0], p.hand[1]
    )?;
    writeln!(
        o,
        "Static ZMP z = {:.4} m, foot support {:.4} … {:.4} m ({:.3} m inside); nearest collision circle {} ({:.3} m clear)",
        p.zmp_z_m,
        p.fsr.0,
        p.fsr.1,
        p.checks.zmp_inside_m,
        p.checks.nearest_circle,
        p.checks.collision_clearance_m
    )?;
    writeln!(
        o,
        "Objective {:.4} (deviation {:.4} + effort {:.4}); start {} of {} ({} feasible), {}",
        p.objective,
        p.deviation,
        p.effort,
        p.start_index + 1,
        p.starts_tried,
        p.starts_feasible,
        p.status
    )?;
    writeln!(o, "\nAs a task-file posture table (degrees, model sign):")?;
    for (name, q) in names.iter().zip(p.q) {
        writeln!(o, "{name}_deg = {:.2}", q.to_degrees())?;
    }
    out!("{o}");
    Ok(())
}

fn parse_frames(text: &str) -> dynlift::Result<EventRequest> {
    let pairs = parse_pairs(text, "--frames", &["start", "mid", "end"])?;
    let get = |key: &str| -> dynlift::Result<Option<i64>> {
        pairs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| {
                v.parse::<i64>().map_err(|_| {
                    Error::input(
                        "command line",
                        "--frames",
                        format!("{key}={v} is not a whole frame number"),
                    )
                })
            })
            .transpose()
    };
    let need = |key: &str, v: Option<i64>| {
        v.ok_or_else(|| {
            Error::input(
                "command line",
                "--frames",
                format!("{key} is missing; give start=N,end=M[,mid=K]"),
            )
        })
    };
    Ok(EventRequest::Frames {
        start: need("start", get("start")?)?,
        mid: get("mid")?,
        end: need("end", get("end")?)?,
    })
}

/// An input error, before any work, when `--out` or `--task-out` is one of the files read:
/// the trial, the static trial or the marker map (a lab's recording replaced by a CSV).
fn refuse_an_input_as_output(a: &FromMarkersArgs) -> anyhow::Result<()> {
    let inputs = [
        ("the trial", Some(&a.trial.file)),
        ("the --static trial", a.trial.static_trial.as_ref()),
        ("the --markers map", a.trial.markers.as_ref()),
    ];
    for (flag, out) in [("--out", &a.out), ("--task-out", &a.task_out)] {
        let Some(out) = out else { continue };
        for (what, input) in inputs {
            if input.is_some_and(|i| super::common::same_file(out, i)) {
                return Err(Error::input(
                    flag,
                    flag.trim_start_matches('-').replace('-', "_"),
                    format!(
                        "{} is {what}: writing there would replace it; give another {flag}",
                        out.display()
                    ),
                )
                .into());
            }
        }
    }
    Ok(())
}

fn run_from_markers(a: FromMarkersArgs) -> anyhow::Result<()> {
    refuse_an_input_as_output(&a)?;
    // Mass does not enter the kinematics; it is only written to the task file.
    let mass = a.mass.unwrap_or(75.0);
    let events = event_request(&a.trial, a.task_out.is_some(), parse_frames)?;
    let (trial, model, stature_note) = import_with_model(&a.trial, a.stature, mass, events)?;
    if let Some(path) = &a.out {
        dynlift::files::write_atomic(path, trial_motion_csv(&trial).as_bytes())?;
    }
    let mut task_reports: Vec<TaskFileReport> = Vec::new();
    if let Some(path) = &a.task_out {
        check_range(
            "command line",
            "--box-weight",
            a.box_.box_weight,
            0.0,
            dynlift::lifting::task::MAX_BOX_WEIGHT_N,
            "N",
        )?;
        // Refused before any search: a directory (or a path ending in a separator, which names
        // one) would get its tasks beside it (`DIR_rep1.toml`) or a file named as it.
        let text = path.as_os_str().to_string_lossy();
        if path.is_dir() || text.ends_with(std::path::is_separator) {
            return Err(Error::input(
                text.into_owned(),
                "--task-out",
                "names a directory; give a file name (with --all-reps, NAME.toml gives \
                 NAME_rep1.toml, NAME_rep2.toml, … beside it)",
            )
            .into());
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "task".into());
        let chosen: Vec<(usize, dynlift::capture::LiftEvents)> = if a.trial.all_reps {
            trial
                .lifts
                .iter()
                .copied()
                .enumerate()
                .map(|(k, l)| (k + 1, l))
                .collect()
        } else {
            let e = trial.events.context("no lift events for the task file")?;
            vec![(a.trial.rep.unwrap_or(1), e)]
        };
        for (rep, events) in chosen {
            let (name, out) = if a.trial.all_reps {
                let name = format!("{stem}_rep{rep}");
                (name.clone(), path.with_file_name(format!("{name}.toml")))
            } else {
                (stem.clone(), path.clone())
            };
            let written = task_from_trial(
                &trial,
                &events,
                &TaskSkeletonInputs {
                    name,
                    subject: model.subject,
                    box_weight_n: a.box_.box_weight,
                    box_depth_m: a.box_.box_depth,
                },
            )?;
            let (written, check) = if a.no_check {
                (written, None)
            } else {
                let (w, c) = make_solvable(written)?;
                (w, Some(c))
            };
            if let Some(c) = check.as_ref().filter(|c| !c.solvable) {
                return Err(Error::input(
                    out.display().to_string(),
                    format!("task of lift {rep}"),
                    format!(
                        "not written: the task cannot be solved; the blocking constraint is {} \
                         ({}); choose the events by hand (--window) or write it anyway with \
                         --no-check",
                        c.blocking.map(|f| f.name()).unwrap_or("unknown"),
                        c.reason
                    ),
                )
                .into());
            }
            dynlift::files::write_atomic(&out, written.text.as_bytes())?;
            task_reports.push(TaskFileReport {
                rep,
                path: out.display().to_string(),
                written: true,
                check,
                range_moves: written.fitted.range_moves.clone(),
            });
        }
    }
    if a.box_.json {
        let report = FromMarkersReport {
            source: trial.source.clone(),
            format: trial.format,
            rate_hz: trial.rate_hz,
            frames: trial.times_s.len(),
            first_frame: trial.first_frame,
            file_units: trial.file_units.symbol(),
            stature_m: model.subject.stature_m,
            stature_source: stature_note.to_string(),
            static_trial: trial.standing.clone(),
            markers_used: trial
                .markers_used
                .iter()
                .map(|(l, n)| (l.key().to_string(), n.clone()))
                .collect(),
            up: trial.frame.up,
            forward: trial.frame.forward,
            events: trial
                .events
                .as_ref()
                .map(|e| trial_lift(&trial, a.trial.rep.unwrap_or(1), e)),
            lift_signal: trial.lift_signal,
            lifts: trial
                .lifts
                .iter()
                .enumerate()
                .map(|(k, l)| trial_lift(&trial, k + 1, l))
                .collect(),
            segment_lengths_m: trial.segment_lengths,
            gaps_filled: trial.gaps_filled.len(),
            warnings: trial.warnings.clone(),
            motion_csv: a.out.as_ref().map(|p| p.display().to_string()),
            task_files: task_reports,
        };
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    let mut o = String::new();
    writeln!(
        o,
        "{}: {:?}, {} frames at {} Hz (first frame {}), file units {}",
        trial.source,
        trial.format,
        trial.times_s.len(),
        trial.rate_hz,
        trial.first_frame,
        trial.file_units.symbol()
    )?;
    writeln!(
        o,
        "Stature {:.3} m ({stature_note}); markers: {}",
        model.subject.stature_m,
        trial
            .markers_used
            .iter()
            .map(|(l, n)| format!("{}={n}", l.key()))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    if let Some(st) = &trial.standing {
        writeln!(
            o,
            "Segment lengths and the sole's (and pelvis's) standing offsets from the static \
             trial {st}"
        )?;
    }
    if !trial.lifts.is_empty() {
        writeln!(
            o,
            "{} lift(s) found{}:",
            trial.lifts.len(),
            match trial.lift_signal {
                Some(dynlift::capture::LiftSignal::Box) => " from the box markers",
                Some(dynlift::capture::LiftSignal::Hands) => " from the hands",
                None => "",
            }
        )?;
        for (k, l) in trial.lifts.iter().enumerate() {
            writeln!(
                o,
                "  rep {}: frames {}–{} ({:.3}–{:.3} s, {:.3} s)",
                k + 1,
                trial.first_frame + l.start as i64,
                trial.first_frame + l.end as i64,
                l.start_s,
                l.end_s,
                l.end_s - l.start_s
            )?;
        }
    }
    if let Some(e) = &trial.events {
        writeln!(
            o,
            "  {:<6} {:>6} {:>8} {:>8} {:>8}  angles deg (spine shoulder elbow hip knee ankle)",
            "event", "frame", "t s", "hand z", "hand y"
        )?;
        for (name, i) in [("start", e.start), ("mid", e.mid), ("end", e.end)] {
            let h = hand_for_task(&trial, i);
            let q = &trial.postures[i].q;
            writeln!(
                o,
                "  {:<6} {:>6} {:>8.3} {:>8.3} {:>8.3}  {}",
                name,
                trial.first_frame + i as i64,
                trial.times_s[i],
                h[0],
                h[1],
                (3..9)
                    .map(|k| format!("{:7.2}", q[k].to_degrees()))
                    .collect::<Vec<_>>()
                    .join(" ")
            )?;
        }
    }
    for w in &trial.warnings {
        writeln!(o, "warning: {w}")?;
    }
    if let Some(p) = &a.out {
        writeln!(o, "wrote {}", p.display())?;
    }
    for t in &task_reports {
        match &t.check {
            Some(c) => writeln!(
                o,
                "wrote {} (rep {}: solvable, z* = {:.3}, {:.1}th percentile by `dynlift percentile`; postures moved by at most {:.3} rad, hands by {:.3} and {:.3} m)",
                t.path,
                t.rep,
                c.z.unwrap_or(f64::NAN),
                c.percentile.unwrap_or(f64::NAN),
                c.max_posture_change_rad,
                c.hand_shift_m[0],
                c.hand_shift_m[1]
            )?,
            None => writeln!(o, "wrote {} (rep {}, not checked)", t.path, t.rep)?,
        }
        for m in &t.range_moves {
            writeln!(o, "  moved: {}", m.statement())?;
        }
    }
    out!("{o}");
    Ok(())
}
