//! The certified default search (issue #12): z* with a bracket whose lower end is infeasible
//! from every start the evidence names, and the issue's example task, where the direct search
//! alone stopped at z = −0.42 while motions down to −1.15 are feasible.

use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::time_series;
use dynlift::lifting::{predict, Goal, PredictOptions, Prediction, Task};
use dynlift::percentile::certified::{certification_starts, rerun_start};
use dynlift::percentile::{
    find_percentile, Method, PercentileResult, SearchSettings, SearchStatus, StartOutcome,
};
use std::path::Path;

mod common;
use common::effort::effort_from_named_starts;

/// The example of issue #12: no postures, a tall light subject, a 242.4 N box; strength
/// clamped outside its valid ranges, as when the issue was written (the default now enforces
/// them).
fn issue_example() -> Task {
    Task::from_toml_str(
        r#"
name = "issue-12-example"
[subject]
stature_m = 1.98
mass_kg = 65.5
sex = "male"
[box]
weight_n = 242.4
[lift]
duration_s = 1.72
hand_start = { z_m = 0.256, y_m = 0.301 }
hand_end = { z_m = 0.299, y_m = 0.834 }
[optimisation]
strength_range = "clamp"
"#,
        "issue example",
    )
    .unwrap()
}

fn study(name: &str) -> Task {
    Task::from_file(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/studies/xiang2019")
            .join(name),
    )
    .unwrap()
}

/// Floor tolerance of the dense check, m: the grid rows hold within 1e-5; between grid points
/// the box bottom may dip by at most this.
const FLOOR_DENSE_TOLERANCE_M: f64 = 1e-3;

/// Lowest box bottom (hand height − grip height) over 401 samples of the motion, m.
fn lowest_box_bottom(task: &Task, p: &Prediction) -> f64 {
    let problem = problem_for_task(task, Goal::Effort { z: p.z }).unwrap();
    let ts = time_series(&problem, &p.x, 401, None).unwrap();
    ts.hand
        .iter()
        .map(|h| h[1] - task.box_.grip_height_m)
        .fold(f64::INFINITY, f64::min)
}

fn certified(task: &Task) -> (PercentileResult, SearchSettings) {
    let mut s = SearchSettings::for_task(task, Method::default()).unwrap();
    s.per_joint = false;
    (find_percentile(task, &s).unwrap(), s)
}

#[test]
fn the_default_method_is_the_certified_search() {
    assert_eq!(Method::default(), Method::Certified);
    assert_eq!(Method::Certified.name(), "certified");
}

/// The effort solve of step 3 runs beside the first certification round, from the first
/// z_hi; its motion is the answer's only if that round moved nothing. On s12 the first round
/// moves z* from 0.783 to 0.767, on s04 nothing moves: either way the reported motion is the
/// effort-optimal one just above the final z* (z* + 0.002, else z* + 0.01), feasible.
#[test]
fn the_reported_motion_is_solved_just_above_the_final_z_star_whether_or_not_a_round_moved_it() {
    for (name, moved) in [("s12.toml", true), ("s04.toml", false)] {
        let (r, _) = certified(&study(name));
        let z = r.z.unwrap();
        let first = match r.evidence[0].outcome {
            StartOutcome::MinimumAbove { z } => z,
            ref o => panic!("{name}: the direct search's evidence is {o:?}"),
        };
        assert_eq!(
            first > z + 1e-3,
            moved,
            "{name}: first z_hi {first}, z* {z}"
        );
        let p = r.prediction.as_ref().expect("a motion at z*");
        assert!(p.is_feasible(), "{name}");
        let above = p.z - z;
        assert!(
            [0.002, 0.01].iter().any(|dz| (above - dz).abs() < 1e-9),
            "{name}: the motion is at z* + {above}, not at z* + 0.002 or + 0.01"
        );
    }
}

#[test]
fn the_issue_example_comes_out_near_minus_1_15_not_minus_0_42() {
    let t = issue_example();
    let (r, _) = certified(&t);
    let z = r.z.unwrap();
    assert_eq!(r.status, SearchStatus::Found);
    // −1.150 before the box got its height and the rows keeping it clear of the legs and
    // feet (#12 item 3); those raise it to −1.096: still far below direct's −0.419.
    assert!(z <= -1.05, "certified z* = {z} (direct alone: -0.419)");
    let p = r.prediction.as_ref().unwrap();
    assert!(p.is_feasible());
    let b = r.bracket.unwrap();
    assert_eq!(b.z_hi, z);
    assert!((b.z_hi - b.z_lo - b.tolerance).abs() < 1e-12);
    // The direct search alone is the first z_hi, and the evidence shows where z* moved.
    assert!(r
        .evidence
        .iter()
        .any(|e| matches!(e.outcome, StartOutcome::FeasibleBelow { .. })));
    assert!(r.certainty.contains("moved"), "{}", r.certainty);
}

#[test]
fn z_lo_is_infeasible_from_every_start_listed() {
    for t in [issue_example(), study("s05.toml"), study("s12.toml")] {
        let (r, settings) = certified(&t);
        let b = r
            .bracket
            .unwrap_or_else(|| panic!("{}: no bracket", t.name));
        assert!(r.prediction.as_ref().unwrap().is_feasible(), "{}", t.name);
        // Every start is named in the evidence, and its final run found nothing at z ≤ z_lo.
        let mut named = Vec::new();
        for start in certification_starts(&settings) {
            let last = r
                .evidence
                .iter()
                .rev()
                .find(|e| e.start == start)
                .unwrap_or_else(|| panic!("{}: start {start} missing", t.name));
            assert!(last.is_infeasible(), "{}: {last:?}", t.name);
            assert!(last.z_bound >= b.z_lo - 1e-12, "{}: {last:?}", t.name);
            named.push(start);
        }
        // Re-run each start exactly at z_lo: none finds a feasible motion there.
        for start in named {
            let (ev, found) = rerun_start(&t, &settings, start, b.z_lo, &r.neighbour_x).unwrap();
            assert!(
                found.is_none() && ev.is_infeasible(),
                "{}: start {start} is feasible at z_lo = {}: {ev:?}",
                t.name,
                b.z_lo
            );
        }
        // And the other method's own check at z_lo (effort solves, cold and from the motion
        // at z*) agrees.
        let options = PredictOptions::from_task(&t).unwrap();
        let cold = predict(&t, b.z_lo, &options, None).unwrap();
        assert!(
            !cold.is_feasible(),
            "{}: cold effort solve feasible at z_lo",
            t.name
        );
        // The certainty line names the bracket.
        assert!(
            r.certainty.starts_with("certified to 0.010"),
            "{}",
            r.certainty
        );
    }
}

#[test]
fn the_certified_search_is_never_above_the_direct_one_and_keeps_the_box_above_the_floor_on_the_bundled_tasks(
) {
    use rayon::prelude::*;
    let names: Vec<String> = (1..=19).map(|i| format!("s{i:02}.toml")).collect();
    let gaps: Vec<(String, f64, f64)> = names
        .par_iter()
        .map(|n| {
            let t = study(n);
            let (c, _) = certified(&t);
            let mut s = SearchSettings::for_task(&t, Method::Direct).unwrap();
            s.per_joint = false;
            let d = find_percentile(&t, &s).unwrap();
            let p = c.prediction.as_ref().unwrap();
            let bottom = lowest_box_bottom(&t, p);
            assert!(
                bottom >= -FLOOR_DENSE_TOLERANCE_M,
                "{n}: the box bottom goes {bottom:.4} m below the floor"
            );
            (n.clone(), c.z.unwrap(), d.z.unwrap())
        })
        .collect();
    for (n, c, d) in gaps {
        assert!(c <= d + 1e-9, "{n}: certified {c} above direct {d}");
        // On the bundled tasks the methods already agreed within 0.01 (tests/percentile.rs);
        // the certified search may only lower z* a little there.
        assert!(c >= d - 0.05, "{n}: certified {c} far below direct {d}");
    }
}

#[test]
fn strength_outside_its_valid_range_is_named_or_kept_out_by_rows() {
    assert_eq!(
        dynlift::lifting::task::OptimisationSpec::default().strength_range,
        dynlift::lifting::task::StrengthRange::Enforce,
        "strength is used only where measured by default"
    );
    // Clamped (selected in the task): the issue's example at z* uses strength surfaces beyond their
    // valid ranges, and the output names joint, direction and distance.
    let t = issue_example();
    let (r, _) = certified(&t);
    let p = r.prediction.as_ref().unwrap();
    assert!(!p.strength_range.is_empty());
    let lines = p.explanations();
    let e = &p.strength_range[0];
    assert!(e.distance > 0.0 && (e.value < e.range[0] || e.value > e.range[1]));
    assert!(
        lines
            .iter()
            .any(|l| l.contains("outside its measured range") && l.contains(&e.direction)),
        "{lines:?}"
    );
    // Enforced: no excursion beyond 0.5° (or °/s) even between the grid points, and the
    // lift needs at least as much strength as with the clamp.
    let mut enforced = t.clone();
    enforced.optimisation.strength_range = dynlift::lifting::task::StrengthRange::Enforce;
    let (re, _) = certified(&enforced);
    let pe = re.prediction.as_ref().unwrap();
    assert!(pe.is_feasible());
    for e in &pe.strength_range {
        assert!(e.distance < 0.5, "{e:?}");
    }
    assert!(
        re.z.unwrap() >= r.z.unwrap() - 0.02,
        "{:?} vs {:?}",
        re.z,
        r.z
    );
}

#[test]
fn a_box_that_would_start_below_the_floor_is_refused() {
    let text = r#"
[subject]
stature_m = 1.8
mass_kg = 80
[box]
weight_n = 100
height_m = 0.3
grip_height_m = 0.15
[lift]
duration_s = 1.5
hand_start = { z_m = 0.45, y_m = 0.10 }
hand_end = { z_m = 0.40, y_m = 1.0 }
"#;
    let e = Task::from_toml_str(text, "low.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("lift.hand_start.y_m") && e.contains("below the floor"),
        "{e}"
    );
    let ok = text.replace("y_m = 0.10", "y_m = 0.20");
    let t = Task::from_toml_str(&ok, "ok.toml").unwrap();
    // The box bottom (hand height − 0.15 m) stays at or above the floor, densely checked.
    let (r, _) = certified(&t);
    let p = r.prediction.as_ref().unwrap();
    assert!(p.is_feasible());
    let bottom = lowest_box_bottom(&t, p);
    assert!(bottom >= -FLOOR_DENSE_TOLERANCE_M, "{bottom}");
}

/// Where Ipopt is built in (`--features ipopt`) and its starts are asked for, it is among the
/// starts and the motion at z* is the best effort optimum of both backends: no cold Ipopt effort solve at that z finds a
/// lower effort (measured before: on s09 cold Ipopt 0.9152 against the SQP's 0.9178).
#[cfg(feature = "ipopt")]
#[test]
fn with_ipopt_built_in_the_motion_at_z_star_is_the_best_effort_optimum_of_both_backends() {
    use dynlift::solver::Backend;
    for name in ["s09.toml", "s05.toml"] {
        let t = study(name);
        let mut settings = SearchSettings::for_task(&t, Method::default()).unwrap();
        settings.per_joint = false;
        settings.ipopt_starts = true;
        let r = find_percentile(&t, &settings).unwrap();
        for start in dynlift::percentile::certified::IPOPT_STARTS {
            assert!(
                r.evidence.iter().any(|e| e.start == start),
                "{name}: no {start} start"
            );
        }
        assert!(
            certification_starts(&settings).len()
                > dynlift::percentile::certified::CERTIFICATION_STARTS.len()
        );
        let p = r.prediction.as_ref().unwrap();
        assert!(p.is_feasible(), "{name}");
        let mut options = PredictOptions::from_task(&t).unwrap();
        options.solver.backend = Backend::Ipopt;
        let cold = predict(&t, p.z, &options, None).unwrap();
        eprintln!(
            "{name}: z {:.4}, effort at z* {} ({}), cold Ipopt {} ({:?})",
            p.z, p.effort, p.backend, cold.effort, cold.status
        );
        if cold.is_feasible() {
            assert!(
                p.effort <= cold.effort * (1.0 + 1e-6),
                "{name}: cold Ipopt effort {} below the reported {}",
                cold.effort,
                p.effort
            );
        }
    }
}

/// Monotonicity on bundled tasks (issue #12): a heavier box or a faster lift never needs a
/// lower z. On three study tasks the certified z* must not fall (beyond the bracket's
/// tolerance) as the box gets heavier (0 N, the task's, +100 N) or the lift faster (the task's
/// duration, 80 %, 65 %). tests/random_tasks.rs checks the same on random tasks, where a few
/// local misses of the easier task are allowed and printed.
#[test]
fn a_heavier_box_or_a_faster_lift_never_needs_a_lower_z_on_study_tasks() {
    use rayon::prelude::*;
    let tol = dynlift::percentile::certified::BRACKET_TOLERANCE;
    let drops: Vec<String> = ["s05.toml", "s09.toml", "s16.toml"]
        .par_iter()
        .flat_map(|n| {
            let base = study(n);
            let weights = [0.0, base.box_.weight_n, base.box_.weight_n + 100.0];
            let durations = [
                base.lift.duration_s,
                0.8 * base.lift.duration_s,
                0.65 * base.lift.duration_s,
            ];
            let z = |t: &Task| certified(t).0.z.unwrap_or(f64::INFINITY);
            let by_weight: Vec<f64> = weights
                .iter()
                .map(|&w| {
                    let mut t = base.clone();
                    t.box_.weight_n = w;
                    z(&t)
                })
                .collect();
            let by_speed: Vec<f64> = durations
                .iter()
                .map(|&d| {
                    let mut t = base.clone();
                    t.lift.duration_s = d;
                    z(&t)
                })
                .collect();
            eprintln!("{n}: z* by weight {weights:?}: {by_weight:?}; by duration {durations:?}: {by_speed:?}");
            let mut out = Vec::new();
            for (what, zs) in [("heavier box", &by_weight), ("faster lift", &by_speed)] {
                for k in 1..zs.len() {
                    if zs[k] < zs[k - 1] - tol {
                        out.push(format!("{n}, {what}: z* {} → {}", zs[k - 1], zs[k]));
                    }
                }
            }
            out
        })
        .collect();
    assert!(drops.is_empty(), "lower z* for a harder lift: {drops:#?}");
}

/// Issue #14 "share work between starts": on s03 the posture starts settle on the point where
/// the `effort` start (run first) stalled, and stop there as joined; that is infeasible
/// evidence, and each joined start re-run on its own (nothing to join) ends infeasible too.
#[test]
fn starts_that_reach_the_effort_starts_stall_point_stop_there_as_evidence() {
    use dynlift::percentile::StartOutcome;
    let t = study("s03.toml");
    let (r, settings) = certified(&t);
    let b = r.bracket.expect("s03 is certified");
    let effort = r
        .evidence
        .iter()
        .rev()
        .find(|e| e.start == "effort")
        .expect("an effort start");
    let StartOutcome::Stalled {
        violation: stalled_at,
        ..
    } = effort.outcome
    else {
        panic!("effort did not stall: {effort:?}");
    };
    let joined: Vec<_> = r
        .evidence
        .iter()
        .filter(|e| matches!(&e.outcome, StartOutcome::Joined { start, .. } if start == "effort"))
        .collect();
    // Measured 2026-12-17 (elastic weight 10³): squat, stoop, free and tucked joined. (On
    // s01, where the test ran with 10⁴, squat, stoop, free and tucked joined; with 10³ only
    // stoop does, the others stalling nearby on their own.)
    assert!(joined.len() >= 2, "{:#?}", r.evidence);
    for e in &joined {
        assert!(e.is_infeasible(), "{e:?}");
        let StartOutcome::Joined { violation, .. } = e.outcome else {
            unreachable!()
        };
        // The same point: the same violation to within a few per cent.
        assert!(
            (violation - stalled_at).abs() <= 0.05 * stalled_at,
            "{e:?} against effort's {stalled_at}"
        );
        assert!(e.solver_status.contains("`effort` stalled"), "{e:?}");
        let (alone, found) = rerun_start(&t, &settings, &e.start, b.z_lo, &r.neighbour_x).unwrap();
        assert!(found.is_none() && alone.is_infeasible(), "{alone:?}");
    }
    assert!(
        r.certainty.starts_with("certified to 0.010"),
        "{}",
        r.certainty
    );
}

/// Issue #12 asks for a start "from the other formulation": with
/// `other_formulation_start`, the certification also starts the task's minimum-z problem from
/// the other parameterisation's minimum-z motion, names it in the evidence, and the answer is
/// never above the default's (the default's starts all run as well).
#[test]
fn the_other_formulations_motion_is_a_named_start_of_the_certification() {
    use dynlift::lifting::Parameterisation;
    for (name, formulation) in [
        ("s05.toml", Parameterisation::Reduced),
        ("s12.toml", Parameterisation::Paper),
    ] {
        let mut task = study(name);
        task.optimisation.formulation = formulation;
        let default = SearchSettings::for_task(&task, Method::Certified).unwrap();
        let mut thorough = default.clone();
        thorough.other_formulation_start = true;
        assert!(certification_starts(&thorough).contains(&"other-formulation"));
        assert!(!certification_starts(&default).contains(&"other-formulation"));
        let a = find_percentile(&task, &default).unwrap();
        let b = find_percentile(&task, &thorough).unwrap();
        let (za, zb) = (a.z.unwrap(), b.z.unwrap());
        assert!(zb <= za + 1e-9, "{name}: {zb} above the default's {za}");
        let ev = b
            .evidence
            .iter()
            .find(|e| e.start == "other-formulation")
            .unwrap_or_else(|| panic!("{name}: no other-formulation evidence"));
        assert!(
            ev.solver_status.contains("formulation's minimum-z motion"),
            "{name}: {}",
            ev.solver_status
        );
        assert!(
            !matches!(ev.outcome, StartOutcome::NotBuilt { .. }),
            "{name}: {:?}",
            ev.outcome
        );
    }
}

/// random-120 of tests/random_tasks.rs (seed 12), as `write_the_random_tasks_as_task_files`
/// writes it: before the effort solves at z* from the named starts, the `squat` start's effort
/// optimum at z* (1.52985) was below the reported motion's (1.53046).
fn random_120() -> Task {
    Task::from_toml_str(
        r#"
name = "random-120"
description = ""

[subject]
stature_m = 1.719
mass_kg = 62.8
sex = "male"

[subject.segments]

[box]
weight_n = 138.0
depth_m = 0.3
height_m = 0.25
grip_height_m = 0.0

[lift]
duration_s = 1.35

[lift.hand_start]
z_m = 0.424
y_m = 0.413

[lift.hand_end]
z_m = 0.505
y_m = 0.876

[postures]
tolerance_rad = 0.1
source = ""

[postures.start]
spine_deg = 30.78411384570193
shoulder_deg = -61.05197012219772
elbow_deg = -28.6478016609946
hip_deg = -95.78414776180664
knee_deg = 113.8770835774358
ankle_deg = 4.35464167768321

[postures.mid]

[postures.end]
spine_deg = 3.0402136045678065
shoulder_deg = -38.9433520136271
elbow_deg = -11.03397128762929
hip_deg = -3.0402134587972456
knee_deg = -3.5084083025324047
ankle_deg = 23.6897187067589

[strength]
database = "default-male"

[optimisation]
formulation = "reduced"
control_points = 5
grid_points = 31
backend = "sqp"
max_iterations = 150
max_time_s = 30.0
contact_tolerance_m = 0.005
strength_range = "enforce"

[niosh]
frequency_lifts_per_min = 1.0
work_duration = "short"
coupling = "fair"
asymmetry_deg = 0.0
"#,
        "random-120",
    )
    .unwrap()
}

#[test]
fn the_motion_at_z_star_has_no_more_effort_than_the_generic_starts_effort_solve_at_its_z() {
    use dynlift::percentile::EFFORT_AT_Z_STAR_ITERATIONS;
    for task in [random_120(), study("s01.toml")] {
        let (r, _) = certified(&task);
        let p = r.prediction.as_ref().unwrap();
        assert!(p.is_feasible(), "{}", task.name);
        for cap in [Some(EFFORT_AT_Z_STAR_ITERATIONS), None] {
            let starts = effort_from_named_starts(&task, p.z, cap);
            eprintln!(
                "{}: z = {:.5}, reported effort {:.6}; named starts (cap {cap:?}): {starts:?}",
                task.name, p.z, p.effort
            );
            if cap.is_some() {
                assert!(!starts.is_empty(), "{}", task.name);
                for (name, e) in &starts {
                    // The generic start's effort solve is one the search runs: never below
                    // the reported motion. The other named starts' are not run (their cost):
                    // within 1e-6 relative (random-120 before: 4e-4 above).
                    let tol = if name == "generic" { 1e-9 } else { 1e-6 };
                    assert!(
                        p.effort <= e * (1.0 + tol),
                        "{}: the reported effort {} is above `{name}`'s effort optimum {e} at z = {}",
                        task.name,
                        p.effort,
                        p.z
                    );
                }
            }
        }
    }
}

/// The continuation of a certification solve (src/percentile/certified.rs,
/// `CERTIFY_MAX_ITERATIONS`), independent of any task's iteration count: s05's `free` start at
/// z ≤ 0.9 (above its z* ≈ 0.74, so a feasible motion exists) solved with the certification cap
/// made tiny (3 iterations) ends where the same start solved with no certification cap ends
/// (the task's own cap only): it is continued from its end point, not judged there.
#[test]
fn a_certification_solve_stopped_at_a_tiny_cap_is_continued_to_the_uncapped_end() {
    let t = study("s05.toml");
    let mut settings = SearchSettings::for_task(&t, Method::Certified).unwrap();
    settings.per_joint = false;
    let z_lo = 0.9;
    let mut uncapped = settings.clone();
    uncapped.certify_max_iterations = settings.predict.solver.max_iterations;
    let (full, full_p) = rerun_start(&t, &uncapped, "free", z_lo, &[]).unwrap();
    let mut tiny = settings.clone();
    tiny.certify_max_iterations = 3;
    let (cont, cont_p) = rerun_start(&t, &tiny, "free", z_lo, &[]).unwrap();
    eprintln!("uncapped: {full:?}\ncontinued: {cont:?}");
    assert!(
        full.iterations > 3 && !full.solver_status.contains("continued"),
        "{full:?}"
    );
    assert!(
        cont.solver_status
            .contains("continued from its end point at the 3-iteration cap"),
        "{cont:?}"
    );
    let (StartOutcome::FeasibleBelow { z: z_full }, StartOutcome::FeasibleBelow { z: z_cont }) =
        (&full.outcome, &cont.outcome)
    else {
        panic!("both should find a feasible motion below {z_lo}: {full:?} / {cont:?}");
    };
    assert!(*z_full <= z_lo + 1e-9 && *z_cont <= z_lo + 1e-9);
    assert!(
        (z_full - z_cont).abs() < 1e-4,
        "continued to {z_cont}, uncapped to {z_full}"
    );
    assert!(full_p.is_some_and(|p| p.is_feasible()));
    assert!(cont_p.is_some_and(|p| p.is_feasible()));
}

/// The `tucked` start (src/percentile/certified.rs, `TUCKED_START`) holds the shoulder and the
/// elbow at the flexion edge of their strength surfaces' valid angle range over the whole lift,
/// in both formulations, and the edge comes from the task's strength database: with the elbow's
/// range narrowed to 2.2 rad in a copy of the default database, the elbow follows it.
#[test]
fn the_tucked_start_holds_the_arms_at_their_strength_ranges_flexion_edge_in_both_formulations() {
    use dynlift::lifting::problem::valid_strength_ranges;
    use dynlift::lifting::Parameterisation;
    use dynlift::model::Dof;
    use dynlift::percentile::certified::{arm_edges, tucked_start};
    let dir = std::env::temp_dir().join(format!("dynlift-tucked-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("data/strength/default-male.toml"),
    )
    .unwrap();
    assert_eq!(
        db.matches("[0.0, 2.5]").count(),
        2,
        "the elbow's two ranges"
    );
    let narrowed = dir.join("narrow-elbow.toml");
    std::fs::write(&narrowed, db.replace("[0.0, 2.5]", "[0.0, 2.2]")).unwrap();
    for (database, elbow_edge) in [(None, 2.5), (Some(&narrowed), 2.2)] {
        for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
            let mut t = issue_example();
            t.optimisation.formulation = formulation;
            if let Some(path) = database {
                t.strength.database = path.to_string_lossy().into_owned();
            }
            let problem = problem_for_task(&t, Goal::Effort { z: 0.0 }).unwrap();
            let ranges = valid_strength_ranges(&problem.strength);
            assert!((ranges[2].0[1] - elbow_edge).abs() < 1e-12, "{ranges:?}");
            // Flexion is negative in the model's sign for both arm joints.
            let shoulder = -ranges[1].0[1];
            let elbow = -elbow_edge;
            let edges = arm_edges(&problem).unwrap();
            assert_eq!(edges, vec![(1, shoulder), (2, elbow)]);
            let x = tucked_start(&problem, 0.0).unwrap();
            let ts = time_series(&problem, &x, 61, None).unwrap();
            for q in &ts.q {
                for (dof, edge) in [(Dof::Shoulder, shoulder), (Dof::Elbow, elbow)] {
                    assert!(
                        (q[dof.index()] - edge).abs() < 1e-9,
                        "{formulation:?}, {database:?}: {} at {} rad, edge {edge}",
                        dof.name(),
                        q[dof.index()]
                    );
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The JSON of a result without its wall times (the only thing a search started from a given
/// direct minimum may change).
fn without_times(r: &PercentileResult) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| k != "time_s" && k != "solve_time_s");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(r).unwrap();
    strip(&mut v);
    v
}

/// A certified search started from a direct search's minimum of the same inputs (what
/// `dynlift serve` does when a box held in a drag is let go) gives the answer of one run from
/// scratch, evidence and solve count included: on s03 (nothing moves), s12 (the first round
/// moves z*) and the issue example (z* moves from −0.42 to −1.15). A minimum found for
/// another task is not taken.
#[test]
fn a_certified_search_from_a_direct_searchs_minimum_gives_the_answer_it_gives_alone() {
    for task in [study("s03.toml"), study("s12.toml"), issue_example()] {
        let (alone, settings) = certified(&task);
        let mut direct_settings = settings.clone();
        direct_settings.method = Method::Direct;
        let direct = find_percentile(&task, &direct_settings).unwrap();
        let minimum = direct
            .direct_minimum
            .clone()
            .expect("a direct search keeps its minimum");
        assert!(minimum.is_for(&task, &settings), "{}", task.name);
        assert_eq!(
            minimum.z(),
            alone.evidence.first().map(|e| e.z_bound),
            "{}",
            task.name
        );
        let from = find_percentile(&task, &settings.clone().with_direct_minimum(minimum)).unwrap();
        assert_eq!(without_times(&from), without_times(&alone), "{}", task.name);
        assert!(
            from.direct_minimum.is_none(),
            "only a direct search keeps one"
        );
    }
    // Another task's minimum is ignored: the search runs its own direct search.
    let (s03, s04) = (study("s03.toml"), study("s04.toml"));
    let (alone, settings) = certified(&s04);
    let mut direct_settings = SearchSettings::for_task(&s03, Method::Direct).unwrap();
    direct_settings.per_joint = false;
    let other = find_percentile(&s03, &direct_settings)
        .unwrap()
        .direct_minimum
        .unwrap();
    assert!(!other.is_for(&s04, &settings));
    let from = find_percentile(&s04, &settings.with_direct_minimum(other)).unwrap();
    assert_eq!(without_times(&from), without_times(&alone));
}

/// Issue #14: a certification start first travels on a coarse grid
/// (`certified::COARSE_ITERATIONS` iterations over every third grid point). That problem is a
/// relaxation of the task's own: the same variables, and each of its rows is the task's row of
/// the same point, with the same bounds (the per-point rows of grid points 0, 3, …, 30, then
/// the hand and posture rows). Checked on s05 (postures at the start and end) at its initial
/// guess.
#[test]
fn the_coarse_grid_of_the_certification_starts_is_a_subset_of_the_task_grid() {
    use dynlift::percentile::certified::coarse_grid_points;
    use dynlift::solver::Nlp;
    assert_eq!(coarse_grid_points(31), Some(11));
    assert_eq!(coarse_grid_points(21), Some(11));
    assert_eq!(coarse_grid_points(25), Some(9));
    assert_eq!(coarse_grid_points(9), Some(5));
    for none in [5, 7, 11] {
        assert_eq!(coarse_grid_points(none), None, "{none} points");
    }
    let fine_task = study("s05.toml");
    let mut coarse_task = fine_task.clone();
    coarse_task.optimisation.grid_points = 11;
    let mut fine = problem_for_task(&fine_task, Goal::MinZ).unwrap();
    let mut coarse = problem_for_task(&coarse_task, Goal::MinZ).unwrap();
    assert_eq!(fine.n_vars(), coarse.n_vars());
    let (mf, mc) = (fine.n_cons(), coarse.n_cons());
    // 31 r + tail rows against 11 r + the same tail.
    assert_eq!((mf - mc) % 20, 0);
    let r = (mf - mc) / 20;
    let tail = mf - 31 * r;
    assert_eq!(mc, 11 * r + tail);
    let x = fine.initial_guess(0.5);
    let (mut cf, mut cc) = (vec![0.0; mf], vec![0.0; mc]);
    fine.constraints(&x, &mut cf);
    coarse.constraints(&x, &mut cc);
    let (mut lf, mut uf) = (vec![0.0; mf], vec![0.0; mf]);
    let (mut lc, mut uc) = (vec![0.0; mc], vec![0.0; mc]);
    fine.con_bounds(&mut lf, &mut uf);
    coarse.con_bounds(&mut lc, &mut uc);
    let of_fine = |i: usize| {
        if i < 11 * r {
            (i / r) * 3 * r + i % r
        } else {
            31 * r + (i - 11 * r)
        }
    };
    for i in 0..mc {
        let k = of_fine(i);
        assert!(
            (cc[i] - cf[k]).abs() <= 1e-9 * (1.0 + cf[k].abs()),
            "coarse row {i} = {} against the task's row {k} = {}",
            cc[i],
            cf[k]
        );
        assert_eq!((lc[i], uc[i]), (lf[k], uf[k]), "bounds of coarse row {i}");
    }
}
