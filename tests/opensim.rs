//! `dynlift export opensim`: the `.mot` parses back (header, column count, units) and
//! round-trips the motion of motion.csv; the OpenSim angles, read with OpenSim's own sign
//! conventions in a planar chain written here, put the joints where dynlift's kinematics does;
//! moments and ground reaction split half to each side.

use dynlift::dynamics::body_points;
use dynlift::files::motion_csv::read_motion_csv;
use dynlift::files::opensim::{motion_from_storage, Storage};
use dynlift::files::result_dir::read_result_dir;
use dynlift::model::{Dof, Model, SegmentId};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
use common::dynlift;

/// A result directory of the example task, exported once.
fn exported() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("dynlift-opensim-{}", std::process::id()));
        let task = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
        let d = dir.to_str().unwrap();
        let (code, _, err) = dynlift(&[
            "percentile",
            task.to_str().unwrap(),
            "--no-per-joint",
            "--out",
            d,
        ]);
        assert_eq!(code, 0, "{err}");
        let (code, out, err) = dynlift(&["export", "opensim", d]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(out.lines().count(), 3, "{out}");
        dir
    })
}

fn storage(file: &str) -> (String, Storage) {
    let p = exported().join("opensim").join(file);
    let text = std::fs::read_to_string(&p).unwrap();
    let s = Storage::parse(&text, file).unwrap();
    (text, s)
}

#[test]
fn mot_header_columns_and_units() {
    let (text, mot) = storage("example-s05.mot");
    let header: Vec<&str> = text.lines().take(6).collect();
    assert_eq!(
        header,
        [
            "example-s05",
            "version=1",
            &format!("nRows={}", mot.rows.len()),
            "nColumns=17",
            "inDegrees=yes",
            "endheader"
        ]
    );
    assert!(mot.in_degrees);
    // time + 4 single (pelvis ×3, lumbar) + 6 bilateral ×2.
    assert_eq!(mot.columns.len(), 17);
    assert_eq!(mot.columns[0], "time");
    let labels = text.lines().nth(6).unwrap();
    assert_eq!(labels.split('\t').count(), 17, "tab-separated labels");
    let motion = read_motion_csv(&exported().join("motion.csv")).unwrap();
    assert_eq!(mot.rows.len(), motion.time_s.len());
    // Degrees: the hip flexion of this stoop start is near 90°, not near 1.6 (radians).
    let hip = mot.column("hip_flexion_r").unwrap();
    assert!(hip[0] > 45.0 && hip[0] < 135.0, "{}", hip[0]);
    // The two sides are the same lift.
    assert_eq!(hip, mot.column("hip_flexion_l").unwrap());
}

#[test]
fn mot_round_trips_the_motion() {
    let (_, mot) = storage("example-s05.mot");
    let r = read_result_dir(exported()).unwrap();
    let model = Model::new(&r.task.subject).unwrap();
    let (t, q) = motion_from_storage(&model, &mot, "mot").unwrap();
    assert_eq!(t.len(), r.motion.time_s.len());
    let mut worst = 0.0f64;
    for (i, s) in r.motion.states.iter().enumerate() {
        assert!((t[i] - r.motion.time_s[i]).abs() < 1e-9);
        for (a, b) in q[i].iter().zip(&s.q) {
            worst = worst.max((a - b).abs());
        }
    }
    // Printed with 9 decimals: 5e-10 m, or 5e-10° ≈ 1e-11 rad.
    assert!(worst < 1e-8, "round trip error {worst}");
}

/// Planar chain in OpenSim's conventions (X forward, Y up, rotations about +Z = right, a
/// positive angle turns +X toward +Y): segment directions from the exported angles alone.
#[test]
fn opensim_angles_place_the_joints_where_dynlift_does() {
    let (_, mot) = storage("example-s05.mot");
    let r = read_result_dir(exported()).unwrap();
    let model = Model::new(&r.task.subject).unwrap();
    let len = |s| model.segment(s).length_m;
    let col = |n: &str| mot.column(n).unwrap();
    let (tx, ty, tilt, lumbar) = (
        col("pelvis_tx"),
        col("pelvis_ty"),
        col("pelvis_tilt"),
        col("lumbar_extension"),
    );
    let (arm, elbow, hip, knee) = (
        col("arm_flex_r"),
        col("elbow_flex_r"),
        col("hip_flexion_r"),
        col("knee_angle_r"),
    );
    let dir = |deg: f64| [deg.to_radians().cos(), deg.to_radians().sin()];
    let add = |p: [f64; 2], l: f64, d: [f64; 2]| [p[0] + l * d[0], p[1] + l * d[1]];
    let mut worst = 0.0f64;
    for (i, s) in r.motion.states.iter().enumerate() {
        let pelvis = [tx[i], ty[i]];
        // Trunk up at neutral; extension and posterior tilt turn it backward (CCW).
        let trunk = 90.0 + tilt[i] + lumbar[i];
        // Arm hanging at neutral; flexion swings it forward (CCW); elbow flexion likewise.
        let upper_arm = trunk - 180.0 + arm[i];
        let forearm = upper_arm + elbow[i];
        // Thigh down at neutral; hip flexion swings it forward (CCW); knee flexion back (CW).
        let thigh = -90.0 + tilt[i] + hip[i];
        let shank = thigh - knee[i];
        let shoulder = add(pelvis, len(SegmentId::Spine), dir(trunk));
        let el = add(shoulder, len(SegmentId::UpperArm), dir(upper_arm));
        let hand = add(el, len(SegmentId::Forearm), dir(forearm));
        let kn = add(pelvis, len(SegmentId::Thigh), dir(thigh));
        let ankle = add(kn, len(SegmentId::Shank), dir(shank));
        let b = body_points(&model, &s.q);
        for (a, e) in [
            (pelvis, b.hip),
            (shoulder, b.shoulder),
            (el, b.elbow),
            (hand, b.hand),
            (kn, b.knee),
            (ankle, b.ankle),
        ] {
            worst = worst.max((a[0] - e[0]).abs()).max((a[1] - e[1]).abs());
        }
    }
    assert!(worst < 1e-6, "OpenSim chain vs dynlift points: {worst} m");
    // The ankle angle is dorsiflexion from the flat foot: the flat-foot offset is removed.
    let a = model.joint_anatomy(Dof::Ankle).unwrap();
    let ankle = col("ankle_angle_r");
    let q6 = r.motion.states[0].q[Dof::Ankle.index()];
    assert!((ankle[0] - (a.neutral_rad - q6).to_degrees()).abs() < 1e-6);
}

#[test]
fn moments_and_ground_reaction_split_half_per_side() {
    let (_, sto) = storage("example-s05_moments.sto");
    assert!(!sto.in_degrees);
    let r = read_result_dir(exported()).unwrap();
    let hip = r.torques.column("hip_torque_nm").unwrap();
    let knee = r.torques.column("knee_torque_nm").unwrap();
    let spine = r.torques.column("spine_torque_nm").unwrap();
    let (hr, hl) = (
        sto.column("hip_flexion_r_moment").unwrap(),
        sto.column("hip_flexion_l_moment").unwrap(),
    );
    let kr = sto.column("knee_angle_r_moment").unwrap();
    let lumbar = sto.column("lumbar_extension_moment").unwrap();
    for i in 0..hip.len() {
        // dynlift hip + = extension, OpenSim hip_flexion + = flexion: the sides sum to −τ.
        assert!((hr[i] + hl[i] + hip[i]).abs() < 1e-6);
        assert!((2.0 * kr[i] - knee[i]).abs() < 1e-6);
        // The spine is single: the whole moment, extension positive.
        assert!((lumbar[i] + spine[i]).abs() < 1e-6);
    }
    let (_, grf) = storage("example-s05_grf.sto");
    let v = r.ground.column("grf_vertical_n").unwrap();
    let zmp = r.ground.column("zmp_m").unwrap();
    let (vr, vl) = (
        grf.column("r_ground_force_vy").unwrap(),
        grf.column("l_ground_force_vy").unwrap(),
    );
    let px = grf.column("r_ground_force_px").unwrap();
    for i in 0..v.len() {
        assert!((vr[i] + vl[i] - v[i]).abs() < 1e-6);
        assert!((px[i] - zmp[i]).abs() < 1e-8);
    }
}

#[test]
fn malformed_storage_is_an_input_error() {
    let good =
        "m\nversion=1\nnRows=1\nnColumns=2\ninDegrees=yes\nendheader\ntime\tpelvis_tx\n0\t1\n";
    assert!(Storage::parse(good, "good").is_ok());
    for (bad, field) in [
        (good.replace("nColumns=2", "nColumns=3"), "nColumns"),
        (good.replace("nRows=1", "nRows=2"), "nRows"),
        (good.replace("endheader\n", ""), "endheader"),
        (good.replace("0\t1\n", "0\tx\n"), "rows"),
        (good.replace("0\t1\n", "0\t1\t2\n"), "rows"),
    ] {
        let e = Storage::parse(&bad, "bad.mot").unwrap_err();
        assert!(e.is_input(), "{e}");
        assert!(e.to_string().contains(field), "{e}");
    }
    // A result directory that is not one: an error naming the missing file.
    let e = read_result_dir(Path::new("/nonexistent-dynlift-dir")).unwrap_err();
    assert!(e.to_string().contains("summary.json"), "{e}");
}

/// A result directory whose files are not of one prediction is refused naming both files:
/// `torques.csv` cut to 4 rows beside a 121-row `motion.csv` (as a crash or a careless copy
/// leaves it) gave a 4-row `_moments.sto` beside a 121-row `.mot`, and a report, with exit 0.
/// So is a row whose time differs, and a result file without its time column.
#[test]
fn a_result_directory_whose_files_disagree_is_refused_naming_both() {
    let dir = std::env::temp_dir().join(format!("dynlift-opensim-mixed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["summary.json", "motion.csv", "torques.csv", "ground.csv"] {
        std::fs::copy(exported().join(f), dir.join(f)).unwrap();
    }
    read_result_dir(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let torques = std::fs::read_to_string(exported().join("torques.csv")).unwrap();
    let ground = std::fs::read_to_string(exported().join("ground.csv")).unwrap();
    let short: String = torques.lines().take(5).map(|l| format!("{l}\n")).collect();
    let mut lines: Vec<String> = ground.lines().map(str::to_string).collect();
    let third: Vec<&str> = lines[3].splitn(2, ',').collect();
    lines[3] = format!("{},{}", third[0].parse::<f64>().unwrap() + 0.001, third[1]);
    let shifted = lines.join("\n") + "\n";
    let no_time = torques.replacen("time_s,", "t,", 1);
    for (file, text, says) in [
        ("torques.csv", &short, "torques.csv: rows: 4 rows"),
        ("ground.csv", &shifted, "ground.csv: line 4, time_s: "),
        (
            "torques.csv",
            &no_time,
            "torques.csv: header: no time_s column",
        ),
    ] {
        std::fs::write(dir.join(file), text).unwrap();
        let e = read_result_dir(&dir).unwrap_err();
        assert!(e.is_input(), "{e}");
        let msg = e.to_string();
        assert!(msg.contains(says), "{file}: {msg}");
        if says.contains("rows") || says.contains("line") {
            assert!(msg.contains("motion.csv"), "{file}: {msg}");
        }
        for command in [
            vec!["export", "opensim", d, "--out", d],
            vec!["report", d, "--out"],
        ] {
            let mut args = command.clone();
            let report = dir.join("report.html");
            if args[0] == "report" {
                args.push(report.to_str().unwrap());
            }
            let (code, _, err) = dynlift(&args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(err.contains(says), "{args:?}: {err}");
            let mot = std::fs::read_dir(&dir)
                .unwrap()
                .any(|e| e.unwrap().path().extension().is_some_and(|x| x == "mot"));
            assert!(!report.exists() && !mot, "{args:?}: wrote an output");
        }
        std::fs::copy(exported().join(file), dir.join(file)).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}
