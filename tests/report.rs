//! Figures of a motion prediction and of a study: every file is written, SVGs carry the labels
//! a reader needs, the study's PNGs decode and are neither blank nor flooded, the box drawn is
//! the box the constraint rows hold, and bad or odd data (empty, mismatched, NaN, unwritable
//! directory) is an error or is drawn around, never a panic.

use std::path::{Path, PathBuf};

use dynlift::dynamics::body_series::{body_series, BodySeries};
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::{active_limits, time_series, ActiveLimit, TimeSeries};
use dynlift::lifting::{Goal, LiftProblem, Task};
use dynlift::report::{
    stick_frames, write_prediction_figures, write_study_figure, HeldBox, StudyFigureRow,
};
use dynlift::strength::StrengthDb;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn problem() -> LiftProblem {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
    let task = Task::from_file(&path).expect("example task");
    problem_for_task(&task, Goal::Effort { z: 0.0 }).expect("problem")
}

/// The initial guess of the example task, sampled: a smooth squat-to-stand lift.
fn series(problem: &LiftProblem) -> (Vec<f64>, TimeSeries) {
    let x = problem.initial_guess(0.0);
    let db = StrengthDb::builtin("static-male").expect("static db");
    let s = time_series(problem, &x, 61, Some(&db)).expect("series");
    (x, s)
}

/// The body at every sample of `s` (what the figures are given besides the series).
fn body(problem: &LiftProblem, s: &TimeSeries) -> BodySeries {
    body_series(&problem.model, &s.q)
}

/// [`write_prediction_figures`] with the body of `s` itself.
fn figures(
    dir: &Path,
    p: &LiftProblem,
    s: &TimeSeries,
    active: &[ActiveLimit],
    depth_m: f64,
    title: &str,
) -> dynlift::Result<Vec<PathBuf>> {
    write_prediction_figures(dir, s, &body(p, s), active, boxed(depth_m), title)
}

/// A box of `depth_m` with the default height (0.25 m), the hands under it.
fn boxed(depth_m: f64) -> HeldBox {
    HeldBox {
        depth_m,
        height_m: 0.25,
        grip_height_m: 0.0,
    }
}

fn hip_span() -> ActiveLimit {
    ActiveLimit {
        joint: "hip".into(),
        direction: "hip extension".into(),
        limit: "upper".into(),
        start_s: 0.0,
        end_s: 0.45,
    }
}

/// Remove a test's output unless `DYNLIFT_KEEP_FIGURES` is set (to look at the figures).
fn done(dir: &Path) {
    if std::env::var_os("DYNLIFT_KEEP_FIGURES").is_some() {
        eprintln!("figures kept in {}", dir.display());
    } else {
        std::fs::remove_dir_all(dir).ok();
    }
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Fraction of pixels that are not (near) white.
fn ink(png: &Path) -> f64 {
    let img = image::load_from_memory(&read(png))
        .expect("decodes")
        .to_rgb8();
    let dark = img
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c < 235))
        .count();
    dark as f64 / (img.width() * img.height()) as f64
}

/// The text elements of an SVG, trimmed.
fn texts(p: &Path) -> Vec<String> {
    let svg = String::from_utf8(read(p)).expect("utf-8");
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn check_svg(p: &Path, labels: &[&str]) {
    let text = String::from_utf8(read(p)).expect("utf-8");
    assert!(text.trim_start().starts_with("<svg"), "{}", p.display());
    assert!(text.trim_end().ends_with("</svg>"), "{}", p.display());
    for l in labels {
        assert!(text.contains(l), "{} lacks {l:?}", p.display());
    }
}

fn check_png(p: &Path, min_ink: f64) {
    let bytes = read(p);
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", p.display());
    let f = ink(p);
    assert!(f > min_ink && f < 0.5, "{}: ink {f}", p.display());
}

#[test]
fn prediction_figures_are_written_and_labelled() {
    let p = problem();
    let (x, s) = series(&p);
    let mut active = active_limits(&p, &x, 4);
    active.push(hip_span());
    let dir = tmp("prediction");
    let files = figures(&dir, &p, &s, &active, 0.30, "example-s05, z = 0").unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    // SVG only (the README promises PNGs for the study figures alone, #14).
    assert_eq!(names.len(), 4, "{names:?}");
    for stem in ["stick", "angles", "grf", "torques"] {
        assert!(names.contains(&format!("{stem}.svg")), "{names:?}");
    }
    for f in &files {
        assert!(f.is_file(), "{}", f.display());
    }
    check_svg(
        &dir.join("stick.svg"),
        &[
            "example-s05, z = 0",
            "t = 0.00 s",
            "t = 1.44 s",
            "height, y (m)",
        ],
    );
    check_svg(
        &dir.join("angles.svg"),
        &[
            "spine (+ flexion)",
            "shoulder (+ extension)",
            "elbow (+ extension)",
            "hip (+ extension)",
            "knee (+ flexion)",
            "ankle (+ plantarflexion)",
            "joint angle (deg)",
            "time (s)",
        ],
    );
    check_svg(
        &dir.join("grf.svg"),
        &["force (N)", "vertical (+ up)", "ZMP", "foot support"],
    );
    check_svg(
        &dir.join("torques.svg"),
        &[
            "torque (N·m)",
            "upper active 0.00–0.45 s",
            "static limits",
            "active limit",
            "dynamic limit, upper (+)",
        ],
    );
    // Six torque panels, each with its own title: the ankle's is there too.
    check_svg(&dir.join("torques.svg"), &["ankle (+ plantarflexion)"]);
    done(&dir);
}

#[test]
fn active_span_is_shaded_in_the_svg() {
    // The same series with and without an active span: the shaded version has a filled panel
    // rectangle in the colour of the shade (240, 120, 40), as wide as the hip's 0–0.45 s.
    let p = problem();
    let (_, s) = series(&p);
    let shades = |dir: &Path| {
        let svg = String::from_utf8(read(&dir.join("torques.svg"))).unwrap();
        svg.split("<rect")
            .skip(1)
            .filter(|r| {
                let tag = &r[..r.find('>').unwrap()];
                tag.contains("fill=\"#F07828\"") && !tag.contains("opacity=\"0\"")
            })
            .map(|r| {
                let tag = &r[..r.find('>').unwrap()];
                let attr = |a: &str| -> f64 {
                    let i = tag.find(&format!(" {a}=\"")).unwrap() + a.len() + 3;
                    tag[i..i + tag[i..].find('"').unwrap()].parse().unwrap()
                };
                (attr("width"), attr("height"))
            })
            // The legend's key (28 × 14 px) is there in both.
            .filter(|&(_, h)| h > 20.0)
            .map(|(w, _)| w)
            .collect::<Vec<f64>>()
    };
    let a = tmp("shade-none");
    let b = tmp("shade-hip");
    figures(&a, &p, &s, &[], 0.3, "none").unwrap();
    figures(&b, &p, &s, &[hip_span()], 0.3, "hip").unwrap();
    let (na, nb) = (shades(&a), shades(&b));
    assert!(na.is_empty(), "shades without an active span: {na:?}");
    assert_eq!(nb.len(), 1, "{nb:?}");
    // A panel is a third of 1500 px wide, less its labels; the span is 0.45 of 1.44 s.
    assert!(nb[0] > 80.0 && nb[0] < 200.0, "shade width {} px", nb[0]);
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

#[test]
fn stick_frames_are_evenly_spaced_and_end_at_the_targets() {
    let p = problem();
    let (_, s) = series(&p);
    let frames = stick_frames(&s.t, &body(&p, &s), boxed(0.3), 7);
    assert_eq!(frames.len(), 7);
    let dt = p.duration_s / 6.0;
    for (k, f) in frames.iter().enumerate() {
        assert!((f.t_s - k as f64 * dt).abs() < 0.5 * p.duration_s / 60.0 + 1e-12);
    }
    // The hand point of the snapshots is the problem's hand (an independent path: the problem's
    // own point quantities), and the initial guess puts it on the start target.
    let hand0 = frames[0].points.hand;
    assert!((hand0[0] - s.hand[0][0]).abs() < 1e-9 && (hand0[1] - s.hand[0][1]).abs() < 1e-9);
    let target = p.hand_targets[0];
    assert!(
        (hand0[0] - target[0]).hypot(hand0[1] - target[1]) < 0.02,
        "{hand0:?} vs {target:?}"
    );
    // More frames than samples: no duplicates.
    let short = TimeSeries {
        t: s.t[..3].to_vec(),
        q: s.q[..3].to_vec(),
        ..s.clone()
    };
    assert_eq!(
        stick_frames(&short.t, &body(&p, &short), boxed(0.3), 7).len(),
        3
    );
}

#[test]
fn bad_series_are_input_errors_and_nan_is_drawn_around() {
    let p = problem();
    let (_, s) = series(&p);
    let dir = tmp("bad");
    let empty = TimeSeries {
        t: vec![],
        q: vec![],
        qd: vec![],
        qdd: vec![],
        tau: vec![],
        dynamic_limits: vec![],
        static_limits: None,
        grf: vec![],
        zmp: vec![],
        fsr: s.fsr,
        hand: vec![],
    };
    let e = figures(&dir, &p, &empty, &[], 0.3, "t").unwrap_err();
    assert!(e.is_input(), "{e}");
    let mut short = s.clone();
    short.zmp.pop();
    let e = figures(&dir, &p, &short, &[], 0.3, "t").unwrap_err();
    assert!(e.is_input() && e.to_string().contains("zmp"), "{e}");
    let e = figures(&dir, &p, &s, &[], f64::NAN, "t").unwrap_err();
    assert!(e.is_input(), "{e}");
    // A body of another motion (fewer samples) is an input error naming the body.
    let fewer = TimeSeries {
        q: s.q[..3].to_vec(),
        ..s.clone()
    };
    let e =
        write_prediction_figures(&dir, &s, &body(&p, &fewer), &[], boxed(0.3), "t").unwrap_err();
    assert!(e.is_input() && e.to_string().contains("body"), "{e}");

    // NaN and infinite samples everywhere, a single-sample series, and a NaN active span.
    let mut nan = s.clone();
    for i in (0..nan.t.len()).step_by(7) {
        nan.q[i][6] = f64::NAN;
        nan.tau[i][3] = f64::INFINITY;
        nan.grf[i][1] = f64::NAN;
        nan.zmp[i] = f64::NAN;
        nan.dynamic_limits[i][0].1 = f64::NAN;
        nan.hand[i] = [f64::NAN; 2];
    }
    let weird = ActiveLimit {
        start_s: f64::NAN,
        ..hip_span()
    };
    let files = figures(&dir, &p, &nan, &[weird], 0.3, "nan").unwrap();
    assert_eq!(files.len(), 4);
    check_svg(&dir.join("torques.svg"), &["torque (N·m)"]);
    let one = TimeSeries {
        t: vec![0.0],
        q: vec![s.q[0]],
        qd: vec![s.qd[0]],
        qdd: vec![s.qdd[0]],
        tau: vec![s.tau[0]],
        dynamic_limits: vec![s.dynamic_limits[0]],
        static_limits: None,
        grf: vec![s.grf[0]],
        zmp: vec![s.zmp[0]],
        fsr: s.fsr,
        hand: vec![s.hand[0]],
    };
    figures(&dir, &p, &one, &[], 0.0, "one sample").unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unwritable_directory_is_an_io_error() {
    let p = problem();
    let (_, s) = series(&p);
    let file = tmp("not-a-dir");
    std::fs::write(&file, b"x").unwrap();
    let e = figures(&file.join("sub"), &p, &s, &[], 0.3, "t").unwrap_err();
    assert!(matches!(e, dynlift::Error::Io { .. }), "{e}");
    std::fs::remove_file(&file).ok();
}

#[test]
fn study_figures() {
    let p = problem();
    let (_, s) = series(&p);
    let frames = stick_frames(&s.t, &body(&p, &s), boxed(0.3), 6);
    let rows: Vec<StudyFigureRow> = [(1, Some(-0.8)), (2, Some(0.0)), (3, None), (4, Some(1.7))]
        .into_iter()
        .map(|(i, z)| StudyFigureRow {
            label: format!("S{i}"),
            z,
            stick_frames: if i == 3 { vec![] } else { frames.clone() },
        })
        .collect();
    let dir = tmp("study");
    let files = write_study_figure(&dir, &rows).unwrap();
    assert_eq!(files.len(), 4);
    // z = 0 is the 50th percentile, z = 1.7 the 95.5th (Φ(1.7) = 0.9554), to three places as
    // the study table prints z* (#12).
    // Every subject has its own axis label.
    let labels = texts(&dir.join("study_z.svg"));
    for l in ["S1", "S2", "S3", "S4"] {
        assert!(labels.iter().any(|t| t == l), "{l} not among {labels:?}");
    }
    check_svg(
        &dir.join("study_z.svg"),
        &[
            "n/a",
            "percentile (%)",
            "z-score",
            "0.000 (50.0 %)",
            "1.700 (95.5 %)",
        ],
    );
    check_svg(
        &dir.join("study_sticks.svg"),
        &["S2: z* = 0.000 (50.0 %)", "S3: no result"],
    );
    check_png(&dir.join("study_z.png"), 0.01);
    check_png(&dir.join("study_sticks.png"), 0.01);
    assert!(write_study_figure(&dir, &[]).unwrap_err().is_input());
    // One subject, with NaN z: drawn as "n/a".
    let one = [StudyFigureRow {
        label: "only".into(),
        z: Some(f64::NAN),
        stick_frames: frames,
    }];
    write_study_figure(&dir, &one).unwrap();
    check_svg(&dir.join("study_z.svg"), &["only", "n/a"]);
    done(&dir);
}

/// The box the figures draw is the box the constraint rows hold (#12): at every snapshot, the
/// drawn rectangle's bottom is the rows' "box bottom above the floor" value, and its distance
/// to each leg and foot collision circle (computed here from the drawn corners, with the
/// library's own rectangle distance) is the rows' clearance value. A box of another size or
/// placement (the old square of side depth on the hands) fails.
#[test]
fn drawn_box_is_the_constrained_box() {
    use dynlift::dynamics::{body_motion, JointState};
    use dynlift::lifting::problem::{BOX_LEG_CIRCLES, FLOOR_ROW_NAMES};
    use dynlift::lifting::rows::rectangle_distance;

    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
    let mut task = Task::from_file(&path).expect("example task");
    // Not the default sizes, and the hands above the box's bottom: every parameter shows.
    task.box_.depth_m = 0.40;
    task.box_.height_m = 0.34;
    task.box_.grip_height_m = 0.05;
    let p = problem_for_task(&task, Goal::Effort { z: 0.0 }).expect("problem");
    let x = p.initial_guess(0.0);
    let s = time_series(&p, &x, 13, None).expect("series");
    let frames = stick_frames(&s.t, &body(&p, &s), HeldBox::of(&task.box_), 7);
    assert_eq!(frames.len(), 7);
    let times: Vec<f64> = frames.iter().map(|f| f.t_s).collect();
    let rows = p.quantities_at(&x, &times).expect("rows");
    let model = &p.model;
    let circles: Vec<_> = model.collision_circles[BOX_LEG_CIRCLES]
        .iter()
        .chain(&model.foot_circles)
        .collect();
    let first_box_row = FLOOR_ROW_NAMES
        .iter()
        .position(|n| n.starts_with("box clear of"))
        .unwrap();
    assert_eq!(FLOOR_ROW_NAMES[0], "box bottom above the floor");
    let clearances = |corners: [[f64; 2]; 4], q: &[f64; 10]| -> Vec<f64> {
        let (lo, hi) = (corners[0], corners[2]);
        let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])];
        let m = body_motion(model, &JointState::at_rest(*q));
        circles
            .iter()
            .map(|c| rectangle_distance(centre, half, m.landmark(&c.centre).p) - c.radius_m)
            .collect()
    };
    let mut old_square_off = 0.0f64;
    for (f, r) in frames.iter().zip(&rows) {
        let corners = f.box_corners().expect("a box is drawn");
        // The hand the box is drawn at is the rows' hand.
        assert!((f.points.hand[0] - r.hand[0]).abs() < 1e-9);
        assert!((f.points.hand[1] - r.hand[1]).abs() < 1e-9);
        let bottom = corners.iter().map(|c| c[1]).fold(f64::INFINITY, f64::min);
        assert!(
            (bottom - r.floor[0]).abs() < 1e-9,
            "t = {}: drawn bottom {bottom}, rows {}",
            f.t_s,
            r.floor[0]
        );
        let width = corners[1][0] - corners[0][0];
        let height = corners[3][1] - corners[0][1];
        assert!((width - 0.40).abs() < 1e-12 && (height - 0.34).abs() < 1e-12);
        let q = &r.state.q;
        for (k, d) in clearances(corners, q).into_iter().enumerate() {
            let row = r.floor[first_box_row + k];
            assert!(
                (d - row).abs() < 1e-9,
                "t = {}: {}: drawn {d}, rows {row}",
                f.t_s,
                FLOOR_ROW_NAMES[first_box_row + k]
            );
        }
        // The box drawn before #12: a square of side depth with its bottom at the hands.
        let h = f.points.hand;
        let square = [
            [h[0] - 0.2, h[1]],
            [h[0] + 0.2, h[1]],
            [h[0] + 0.2, h[1] + 0.4],
            [h[0] - 0.2, h[1] + 0.4],
        ];
        for (k, d) in clearances(square, q).into_iter().enumerate() {
            old_square_off = old_square_off.max((d - r.floor[first_box_row + k]).abs());
        }
        old_square_off = old_square_off.max((h[1] - r.floor[0]).abs());
    }
    assert!(
        old_square_off > 0.01,
        "the comparison cannot tell the old square from the box: {old_square_off}"
    );
}
