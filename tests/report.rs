//! Figures of a motion prediction and of a study: every file is written, SVGs carry the labels
//! a reader needs, PNGs decode and are neither blank nor flooded, and bad or odd data (empty,
//! mismatched, NaN, unwritable directory) is an error or is drawn around, never a panic.

use std::path::{Path, PathBuf};

use dynlift::dynamics::body_series::{body_series, BodySeries};
use dynlift::lifting::formulation::problem_for_task;
use dynlift::lifting::predict::{active_limits, time_series, ActiveLimit, TimeSeries};
use dynlift::lifting::{Goal, LiftProblem, Task};
use dynlift::report::{stick_frames, write_prediction_figures, write_study_figure, StudyFigureRow};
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
    write_prediction_figures(dir, s, &body(p, s), active, depth_m, title)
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
    for stem in ["stick", "angles", "grf", "torques"] {
        for ext in ["svg", "png"] {
            assert!(names.contains(&format!("{stem}.{ext}")), "{names:?}");
        }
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
    for stem in ["stick", "angles", "grf", "torques"] {
        check_png(&dir.join(format!("{stem}.png")), 0.01);
    }
    // Six torque panels, each with its own title: the ankle's is there too.
    check_svg(&dir.join("torques.svg"), &["ankle (+ plantarflexion)"]);
    done(&dir);
}

#[test]
fn active_span_is_shaded_in_the_png() {
    // The same series with and without an active span: the shaded version has more ink, in the
    // colour of the shade (orange-ish: red high, blue low).
    let p = problem();
    let (_, s) = series(&p);
    let count_orange = |dir: &Path| {
        let img = image::load_from_memory(&read(&dir.join("torques.png")))
            .unwrap()
            .to_rgb8();
        img.pixels()
            .filter(|q| q.0[0] > 230 && q.0[1] > 180 && q.0[1] < 225 && q.0[2] < 190)
            .count()
    };
    let a = tmp("shade-none");
    let b = tmp("shade-hip");
    figures(&a, &p, &s, &[], 0.3, "none").unwrap();
    figures(&b, &p, &s, &[hip_span()], 0.3, "hip").unwrap();
    let (na, nb) = (count_orange(&a), count_orange(&b));
    // The hip panel is ~1/6 of the figure and the span ~0.45/1.44 of its width.
    assert!(nb > na + 5000, "orange pixels without {na}, with {nb}");
    std::fs::remove_dir_all(&a).ok();
    std::fs::remove_dir_all(&b).ok();
}

#[test]
fn stick_frames_are_evenly_spaced_and_end_at_the_targets() {
    let p = problem();
    let (_, s) = series(&p);
    let frames = stick_frames(&s.t, &body(&p, &s), 0.3, 7);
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
    assert_eq!(stick_frames(&short.t, &body(&p, &short), 0.3, 7).len(), 3);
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
    let e = write_prediction_figures(&dir, &s, &body(&p, &fewer), &[], 0.3, "t").unwrap_err();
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
    assert_eq!(files.len(), 8);
    check_png(&dir.join("torques.png"), 0.01);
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
    let frames = stick_frames(&s.t, &body(&p, &s), 0.3, 6);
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
    // z = 0 is the 50th percentile, z = 1.7 the 95.5th (Φ(1.7) = 0.9554).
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
            "0.00 (50 %)",
            "1.70 (96 %)",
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
