//! Motions that stay physical (issue #12, SPEC §5 item 9): the box, a rectangle of the task's
//! depth and height held at the hands, stays at or above the floor and clear of the legs and
//! feet, every landmark stays above the ground, and all of it holds between the grid points
//! (the dense check, refined). Checked here by an independent recomputation from the joint
//! positions, densely, on every bundled study task; the derivatives of the new rows against
//! finite differences; what decides the answer is said.

use dynlift::dynamics::body_points;
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::{checked_point, DENSE_TOLERANCE};
use dynlift::lifting::rows::rectangle_distance;
use dynlift::lifting::task::StrengthRange;
use dynlift::lifting::{predict, Goal, Parameterisation, PredictOptions, Task};
use dynlift::model::Model;
use dynlift::solver::check_derivatives;
use num_dual::Dual64;
use std::path::Path;

mod common;

fn study_task(i: usize) -> Task {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/studies/xiang2019")
        .join(format!("s{i:02}.toml"));
    Task::from_file(&path).unwrap()
}

/// Distance from point `p` to the segment `a`–`b`'s point at `along` m from `a`, minus `r`.
fn circle_on(a: [f64; 2], b: [f64; 2], along: f64) -> [f64; 2] {
    let (dz, dy) = (b[0] - a[0], b[1] - a[1]);
    let l = dz.hypot(dy);
    [a[0] + dz * along / l, a[1] + dy * along / l]
}

/// The smallest clearance (m) between the box rectangle and the leg and foot circles, and the
/// lowest box bottom and hand height, recomputed from the joint positions alone: the box
/// outline sampled every millimetre, the circle centres placed along the thigh and shank (the
/// model's proportions) and on the flat foot.
fn independent_clearances(model: &Model, task: &Task, q: &[f64; 10]) -> (f64, f64, f64) {
    let p = body_points(model, q);
    let h = model.subject.stature_m;
    let thigh = model.segments[3].length_m;
    let shank = model.segments[4].length_m;
    let f = model.foot;
    let mut circles = vec![
        (circle_on(p.hip, p.knee, 0.35 * thigh), 0.040 * h),
        (circle_on(p.hip, p.knee, 0.75 * thigh), 0.036 * h),
        (p.knee, 0.030 * h),
        (circle_on(p.knee, p.ankle, 0.35 * shank), 0.028 * h),
        (circle_on(p.knee, p.ankle, 0.70 * shank), 0.022 * h),
    ];
    // The flat foot, the ankle above the sole at height ankle_height_m.
    let a = f.ankle_height_m;
    let ground = p.ankle[1] - a;
    circles.push(([p.ankle[0], ground + 0.5 * a], 0.5 * a));
    circles.push((
        [p.ankle[0] + 0.5 * f.ankle_to_mtp_m, ground + 0.25 * a],
        0.25 * a,
    ));
    circles.push((
        [
            p.ankle[0] + f.ankle_to_mtp_m + 0.5 * f.mtp_to_toe_m,
            ground + 0.125 * a,
        ],
        0.125 * a,
    ));
    let b = task.box_;
    let (z0, z1) = (p.hand[0] - 0.5 * b.depth_m, p.hand[0] + 0.5 * b.depth_m);
    let (y0, y1) = (
        p.hand[1] - b.grip_height_m,
        p.hand[1] - b.grip_height_m + b.height_m,
    );
    let mut outline = Vec::new();
    let n = 1000;
    for i in 0..=n {
        let s = i as f64 / n as f64;
        outline.push([z0 + s * (z1 - z0), y0]);
        outline.push([z0 + s * (z1 - z0), y1]);
        outline.push([z0, y0 + s * (y1 - y0)]);
        outline.push([z1, y0 + s * (y1 - y0)]);
    }
    let mut clearance = f64::INFINITY;
    for (c, r) in &circles {
        let inside = (z0..=z1).contains(&c[0]) && (y0..=y1).contains(&c[1]);
        let d = outline
            .iter()
            .map(|o| (o[0] - c[0]).hypot(o[1] - c[1]))
            .fold(f64::INFINITY, f64::min);
        clearance = clearance.min(if inside { -d } else { d - r });
    }
    (clearance, y0, p.hand[1])
}

#[test]
fn the_box_and_the_hands_stay_above_the_floor_and_clear_of_the_legs_on_every_study_task() {
    for i in 1..=19 {
        let task = study_task(i);
        let options = PredictOptions::from_task(&task).unwrap();
        // Well above every study task's z*: a feasible motion for each.
        let p = predict(&task, 2.0, &options, None).unwrap();
        assert!(p.is_feasible(), "s{i:02}: {:?}", p.status);
        assert!(p.dense_rows.is_empty(), "s{i:02}: {:?}", p.dense_rows);
        let problem = problem_for_task(&task, Goal::Effort { z: 2.0 }).unwrap();
        let n = 8 * (problem.n_points() - 1) + 1;
        let times: Vec<f64> = (0..n)
            .map(|k| task.lift.duration_s * k as f64 / (n - 1) as f64)
            .collect();
        let points = problem.quantities_at(&p.x, &times).unwrap();
        let mut worst = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for q in &points {
            let (c, bottom, hand) = independent_clearances(&problem.model, &task, &q.state.q);
            worst = (worst.0.min(c), worst.1.min(bottom), worst.2.min(hand));
            // Every landmark above the ground: joints and the body's collision circles.
            let b = body_points(&problem.model, &q.state.q);
            for (name, y) in [
                ("hip", b.hip[1]),
                ("shoulder", b.shoulder[1]),
                ("elbow", b.elbow[1]),
                ("knee", b.knee[1]),
                ("ankle", b.ankle[1]),
            ] {
                assert!(y >= -DENSE_TOLERANCE, "s{i:02}: the {name} at {y} m");
            }
        }
        eprintln!(
            "s{i:02}: clearance {:.4} m, box bottom {:.4} m, hands {:.4} m",
            worst.0, worst.1, worst.2
        );
        // The sampled outline is within 1 mm of the true rectangle; 2 mm covers it.
        assert!(
            worst.0 >= -DENSE_TOLERANCE - 2e-3,
            "s{i:02}: the box overlaps a leg or foot circle by {:.4} m",
            -worst.0
        );
        assert!(
            worst.1 >= -DENSE_TOLERANCE,
            "s{i:02}: box bottom {}",
            worst.1
        );
        assert!(worst.2 >= -DENSE_TOLERANCE, "s{i:02}: hands {}", worst.2);
    }
}

#[test]
fn the_box_distance_is_continuously_differentiable_outside_and_its_duals_match_differences() {
    let c = [0.3, 0.2];
    let half = [0.15, 0.125];
    let d = |p: [f64; 2]| {
        rectangle_distance([c[0], c[1]].map(Dual64::from), half, p.map(Dual64::from)).re
    };
    // Beside an edge, above an edge, near a corner, inside.
    for p in [
        [0.0, 0.2],
        [0.3, 0.5],
        [0.6, 0.45],
        [0.01, -0.1],
        [0.35, 0.25],
    ] {
        for axis in 0..2 {
            let mut q = p.map(Dual64::from);
            q[axis] = Dual64::new(p[axis], 1.0);
            let exact = rectangle_distance(c.map(Dual64::from), half, q).eps;
            let h = 1e-6;
            let (mut a, mut b) = (p, p);
            a[axis] += h;
            b[axis] -= h;
            let fd = (d(a) - d(b)) / (2.0 * h);
            assert!(
                (exact - fd).abs() < 1e-6,
                "{p:?} axis {axis}: {exact} vs {fd}"
            );
        }
    }
    // Known values: 0.15 behind the back edge, and a corner gap of (0.15, 0.125).
    assert!((d([0.0, 0.2]) - 0.15).abs() < 1e-12);
    assert!((d([0.6, 0.45]) - 0.15f64.hypot(0.125)).abs() < 1e-12);
    assert!(d([0.35, 0.25]) < 0.0);
    // Across the boundary between an edge region and a corner region the slope is continuous.
    let eps = 1e-7;
    for axis in 0..2 {
        let slope = |p: [f64; 2]| {
            let mut q = p.map(Dual64::from);
            q[axis] = Dual64::new(p[axis], 1.0);
            rectangle_distance(c.map(Dual64::from), half, q).eps
        };
        let at = [0.45 + 0.05, 0.325];
        let (below, above) = ([at[0], at[1] - eps], [at[0], at[1] + eps]);
        assert!((slope(below) - slope(above)).abs() < 1e-5, "axis {axis}");
    }
}

#[test]
fn the_new_rows_derivatives_match_finite_differences_near_a_lifting_motion() {
    for formulation in [Parameterisation::Reduced, Parameterisation::Paper] {
        let mut task = study_task(10);
        task.optimisation.formulation = formulation;
        task.box_.grip_height_m = 0.05;
        task.box_.height_m = 0.4;
        let options = PredictOptions::from_task(&task).unwrap();
        let p = predict(&task, 1.5, &options, None).unwrap();
        let mut problem = problem_for_task(&task, Goal::Effort { z: 1.5 }).unwrap();
        let mut x = p.x.clone();
        for (i, v) in x.iter_mut().enumerate() {
            *v += 1e-3 * ((i as f64) * 1.3).sin();
        }
        // The box rows are close to binding on this motion: the derivatives are checked
        // where they matter.
        let nearest = problem
            .evaluate_points(&x)
            .iter()
            .flat_map(|q| q.floor[4..12].to_vec())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 0.1,
            "{formulation:?}: box at least {nearest} m from the legs"
        );
        let c = check_derivatives(&mut problem, &x, 1e-6);
        assert!(c.entries_outside_structure.is_empty(), "{c:?}");
        assert!(c.max_jacobian_rel_error < 1e-5, "{formulation:?}: {c:?}");
    }
}

#[test]
fn a_strength_surface_used_outside_its_range_is_named_with_direction_and_distance() {
    let mut task = study_task(10);
    task.optimisation.strength_range = StrengthRange::Clamp;
    let options = PredictOptions::from_task(&task).unwrap();
    let problem = problem_for_task(&task, Goal::Effort { z: 0.5 }).unwrap();
    // A wild motion: joints far from the measured ranges somewhere.
    let mut x = problem.initial_guess(0.5);
    for (i, v) in x.iter_mut().enumerate() {
        *v += 1.2 * ((i as f64) * 1.7).sin();
    }
    let p = checked_point(&problem, x, &options);
    assert!(!p.strength_range.is_empty());
    let lines = p.explanations();
    for e in &p.strength_range {
        let line = lines
            .iter()
            .find(|l| l.contains(&e.direction) && l.contains(&e.variable))
            .unwrap_or_else(|| panic!("{e:?} not said in {lines:?}"));
        assert!(line.contains(&format!("{:.1}", e.distance)), "{line}");
        assert!(line.contains("beyond the valid"), "{line}");
        assert!(e.distance > 0.0);
    }
}

#[test]
fn a_violation_between_the_grid_points_makes_a_point_infeasible_and_is_printed() {
    // A point feasible on the grid cannot be made without a solve; a wild point instead has
    // violations both on and between the grid points: the dense ones are named with a time.
    let task = study_task(3);
    let options = PredictOptions::from_task(&task).unwrap();
    let problem = problem_for_task(&task, Goal::Effort { z: 0.5 }).unwrap();
    let mut x = problem.initial_guess(0.5);
    for (i, v) in x.iter_mut().enumerate() {
        *v += 0.8 * ((i as f64) * 2.3).cos();
    }
    let p = checked_point(&problem, x, &options);
    assert!(!p.is_feasible());
    assert!(!p.dense_rows.is_empty());
    let lines = p.explanations();
    for d in &p.dense_rows {
        assert!(d.value > DENSE_TOLERANCE);
        assert!(
            lines
                .iter()
                .any(|l| l.contains("between the grid points") && l.contains(&d.row)),
            "{d:?} not printed"
        );
    }
}

#[test]
fn a_box_height_out_of_range_is_refused_naming_file_field_and_range() {
    let dir = std::env::temp_dir().join(format!("dynlift-physical-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(common::example()).unwrap();
    for bad in ["height_m = 1.5", "height_m = -0.1"] {
        let file = dir.join("tall_box.toml");
        let edited = text.replacen("[box]\n", &format!("[box]\n{bad}\n"), 1);
        assert_ne!(edited, text, "the example has a [box] table");
        std::fs::write(&file, edited).unwrap();
        let path = file.display().to_string();
        let (code, _, err) = common::dynlift(&["predict", &path, "--z", "0"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("tall_box.toml"), "{err}");
        assert!(err.contains("box.height_m"), "{err}");
        assert!(err.contains("0–1"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn posture_tracking_that_decides_the_motion_is_said_naming_the_joints() {
    // The example task (subject 5, with tracked predicted postures) just above its z*: the
    // tracked postures bind there.
    let task = Task::from_file(Path::new(&common::example())).unwrap();
    let options = PredictOptions::from_task(&task).unwrap();
    let p = predict(&task, 0.76, &options, None).unwrap();
    assert!(p.is_feasible(), "{:?}", p.status);
    assert!(!p.tracking_active.is_empty());
    let lines = p.explanations();
    let line = lines
        .iter()
        .find(|l| l.starts_with("posture tracking is active"))
        .unwrap_or_else(|| panic!("not said: {lines:?}"));
    for t in &p.tracking_active {
        assert!(
            line.contains(&format!("{} at {}", t.joint, t.posture)),
            "{t:?} not named in {line}"
        );
    }
    // Without tracked postures nothing of the kind is said.
    let mut free = task.clone();
    free.postures = Default::default();
    let q = predict(&free, 0.76, &options, None).unwrap();
    assert!(q.tracking_active.is_empty());
    assert!(!q
        .explanations()
        .iter()
        .any(|l| l.contains("posture tracking")));
}

/// random-151 of tests/random_tasks.rs (issue #12): the certification starts' minimum-z solves
/// converge on the grid below the direct search's z*, and the dense refinement's re-solve used
/// to be stopped by the stall watch at a hand-position violation of 1.14e-4 (the certified z*
/// stayed at -1.108 while bisection found -1.457 feasible). The re-solve now continues and the
/// certified z* is bisection's, its motion feasible by our own check, the dense one included.
#[test]
fn a_dense_refinement_re_solve_stopped_near_feasibility_continues_to_the_lower_z() {
    use dynlift::percentile::{find_percentile, Method, SearchSettings};
    let text = "name = \"random-151\"\n\
        [subject]\nstature_m = 1.998\nmass_kg = 107.9\nsex = \"male\"\n\
        [box]\nweight_n = 215.3\n\
        [lift]\nduration_s = 2.62\n\
        hand_start = { z_m = 0.579, y_m = 0.240 }\n\
        hand_end = { z_m = 0.575, y_m = 1.055 }\n\
        [optimisation]\nformulation = \"reduced\"\n";
    let task = Task::from_toml_str(text, "random-151").unwrap();
    let mut s = SearchSettings::for_task(&task, Method::Certified).unwrap();
    s.per_joint = false;
    let r = find_percentile(&task, &s).unwrap();
    let z = r.z.expect("a z* is found");
    // Measured 2026-12-15: -1.4578 (before the fix -1.1083; bisection -1.457).
    assert!(
        z < -1.4,
        "certified z* = {z}, bisection finds -1.457 feasible"
    );
    let p = r.prediction.expect("the motion at z*");
    assert!(p.is_feasible(), "{:?}", p.status);
    assert!(p.dense_rows.is_empty(), "{:?}", p.dense_rows);
}
