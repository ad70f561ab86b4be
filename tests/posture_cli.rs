//! `dynlift posture predict` and `dynlift posture from-markers` end to end: outputs, files
//! readable by the task and motion readers, and exit code 2 for bad input.

use dynlift::files::motion_csv::read_motion_csv;
use dynlift::lifting::Task;
use std::path::{Path, PathBuf};

mod common;
use common::dynlift;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-posture-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/markers")
        .join(name)
        .display()
        .to_string()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn predict_json_puts_the_hands_on_the_target() {
    let (code, out, err) = dynlift(&[
        "posture",
        "predict",
        "--stature",
        "1.808",
        "--mass",
        "82.17",
        "--hand",
        "z=0.42,y=0.07",
        "--strategy",
        "squat",
        "--box-weight",
        "233.73",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let hand: Vec<f64> = serde_json::from_value(v["hand"].clone()).unwrap();
    assert!((hand[0] - 0.42).abs() < 1e-6 && (hand[1] - 0.07).abs() < 1e-6);
    assert_eq!(v["strategy"], "squat");
    assert_eq!(v["checks"]["satisfied"], true);
    // Text output carries a task-file posture table.
    let (code, out, _) = dynlift(&[
        "posture",
        "predict",
        "--stature",
        "1.808",
        "--mass",
        "82.17",
        "--hand",
        "y=1.0,z=0.35",
        "--strategy",
        "upright",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("knee_deg = "), "{out}");
}

#[test]
fn predict_bad_input_exits_2() {
    let base = [
        "posture",
        "predict",
        "--stature",
        "1.808",
        "--mass",
        "82.17",
        "--strategy",
        "stoop",
    ];
    for hand in [
        "z=1.1,y=0.07",
        "z=0.4",
        "z=0.4,y=abc",
        "z=0.4,y=0.1,x=3",
        "z=0.4,y=-0.2",
    ] {
        let mut a = base.to_vec();
        a.extend(["--hand", hand]);
        let (code, _, err) = dynlift(&a);
        assert_eq!(code, 2, "--hand {hand}: {err}");
        assert!(err.contains("--hand") || err.contains("hand"), "{err}");
    }
}

#[test]
fn from_markers_writes_a_task_and_a_motion() {
    let (task, motion) = (tmp("lift_task.toml"), tmp("lift_motion.csv"));
    let (code, out, err) = dynlift(&[
        "posture",
        "from-markers",
        &fixture("lift.trc"),
        "--events",
        "auto",
        "--out",
        s(&motion),
        "--task-out",
        s(&task),
        "--stature",
        "1.80",
        "--mass",
        "80",
        "--box-weight",
        "150",
        // The fixture's start has the grip beside the shank, where a 0.3 m box collides with
        // the legs: the task is infeasible and from-markers refuses it unless told not to check.
        "--no-check",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["file_units"], "mm");
    let t = Task::from_file(&task).unwrap();
    assert_eq!(
        (t.subject.stature_m, t.subject.mass_kg, t.box_.weight_n),
        (1.8, 80.0, 150.0)
    );
    for (name, p) in [
        ("start", &t.postures.start),
        ("mid", &t.postures.mid),
        ("end", &t.postures.end),
    ] {
        let want = &v["events"][name];
        let knee = want["angles_deg"]["knee"].as_f64().unwrap();
        // Postures are fitted to the hands within the tracking band (0.1 rad, less a margin).
        assert!(
            (p.knee_deg.unwrap() - knee).abs() < 0.1f64.to_degrees(),
            "{name}"
        );
        assert!(p.angles_rad().iter().all(Option::is_some));
    }
    let t0 = v["events"]["start"]["time_s"].as_f64().unwrap();
    let t1 = v["events"]["end"]["time_s"].as_f64().unwrap();
    assert!((t.lift.duration_s - (t1 - t0)).abs() < 1e-3);
    // The fixture's lift: squatting start with the grip near the ankle's vertical, upright end
    // with the hands well in front; z is measured from the ankle, y from the floor.
    assert!(
        t.lift.hand_start.z_m.abs() < 0.05,
        "{:?}",
        t.lift.hand_start
    );
    assert!(
        t.lift.hand_end.z_m > 0.5 && t.lift.hand_end.y_m > 1.0,
        "{:?}",
        t.lift.hand_end
    );
    // The motion CSV is read by the motion reader and by inverse dynamics.
    let m = read_motion_csv(&motion).unwrap();
    assert_eq!(m.time_s.len(), 131);
    let (code, _, err) = dynlift(&[
        "inverse-dynamics",
        "--stature",
        "1.80",
        "--mass",
        "80",
        "--motion",
        s(&motion),
        "--box-weight",
        "150",
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn from_markers_frames_and_formats() {
    for f in ["lift.c3d", "lift_motive.csv"] {
        let (code, out, err) = dynlift(&[
            "posture",
            "from-markers",
            &fixture(f),
            "--frames",
            "start=30,mid=66,end=100",
        ]);
        assert_eq!(code, 0, "{f}: {err}");
        assert!(out.contains("start") && out.contains("end"), "{out}");
    }
}

#[test]
fn from_markers_bad_input_exits_2() {
    let trc = std::fs::read_to_string(fixture("lift.trc")).unwrap();
    // Unknown marker names: the error lists what the file has.
    let renamed = tmp("renamed.trc");
    std::fs::write(&renamed, trc.replace("RKNE", "KNEE_R")).unwrap();
    let (code, _, err) = dynlift(&["posture", "from-markers", s(&renamed)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("KNEE_R") && err.contains("knee"), "{err}");
    // Not the stated format.
    let (code, _, err) = dynlift(&[
        "posture",
        "from-markers",
        &fixture("lift.trc"),
        "--format",
        "c3d",
    ]);
    assert_eq!(code, 2, "{err}");
    // Millimetres declared as metres.
    let wrong_units = tmp("wrong_units.trc");
    std::fs::write(&wrong_units, trc.replacen("\tmm\t", "\tm\t", 1)).unwrap();
    let (code, _, err) = dynlift(&["posture", "from-markers", s(&wrong_units)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mm"), "{err}");
    // Frames out of range, and in the wrong order.
    for frames in [
        "start=1,end=500",
        "start=80,end=20",
        "start=x,end=3",
        "end=20",
    ] {
        let (code, _, err) = dynlift(&[
            "posture",
            "from-markers",
            &fixture("lift.trc"),
            "--frames",
            frames,
        ]);
        assert_eq!(code, 2, "{frames}: {err}");
    }
    // --task-out needs stature and mass.
    let (code, _, err) = dynlift(&[
        "posture",
        "from-markers",
        &fixture("lift.trc"),
        "--task-out",
        s(&tmp("x.toml")),
    ]);
    assert_eq!(code, 2, "{err}");
    // A missing input file is bad input (#13): exit 2.
    let (code, _, _) = dynlift(&["posture", "from-markers", "/nonexistent/lift.trc"]);
    assert_eq!(code, 2);
}

/// A task tracks its mid posture at half the lift's duration, so `--frames mid=K` must be a
/// frame at that time: within 2 % of the duration (or one frame) of halfway. Frame 20 of a
/// 1–131 lift (0.38 s of 0–2.6 s) was written as `postures.mid` and tracked at 1.3 s; mid equal
/// to start or end was accepted although the message says start < mid < end.
#[test]
fn from_markers_mid_frame_must_be_strictly_inside_and_at_halfway() {
    let task_out = tmp("mid_frame_task.toml");
    let run = |frames: &str| {
        let _ = std::fs::remove_file(&task_out);
        dynlift(&[
            "posture",
            "from-markers",
            &fixture("lift.trc"),
            "--frames",
            frames,
            "--task-out",
            s(&task_out),
            "--stature",
            "1.8",
            "--mass",
            "80",
            "--no-check",
        ])
    };
    for frames in ["start=1,end=131,mid=1", "start=1,end=131,mid=131"] {
        let (code, _, err) = run(frames);
        assert_eq!(code, 2, "{frames}: {err}");
        assert!(err.contains("need start < mid < end"), "{frames}: {err}");
        assert!(!task_out.exists(), "{frames}: a task was written");
    }
    // Halfway of frames 1–131 (0–2.6 s) is frame 66 (1.3 s); 2 % of 2.6 s is 0.052 s, 2 frames.
    let (code, _, err) = run("start=1,end=131,mid=20");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("lift.trc: mid frame: frame 20 is at 0.380 s")
            && err.contains("postures.mid")
            && err.contains("1.300 s, frame 66"),
        "{err}"
    );
    assert!(!task_out.exists(), "a task was written");
    let (code, _, err) = run("start=1,end=131,mid=69");
    assert_eq!(code, 2, "{err}");
    for frames in [
        "start=1,end=131,mid=66",
        "start=1,end=131,mid=68",
        "start=1,end=131,mid=64",
    ] {
        let (code, _, err) = run(frames);
        assert_eq!(code, 0, "{frames}: {err}");
        assert!(task_out.exists(), "{frames}");
    }
    let _ = std::fs::remove_file(&task_out);
}
