//! A lab's own trials, start to finish, on trials generated from the model's own kinematics
//! (tests/capture_support): every reader layout, every repetition, the measured lift's answer
//! and the plates.

mod capture_support;

use capture_support::*;
use dynlift::capture::analysis::{analyse_lift, LoadSchedule, MeasuredMotion};
use dynlift::capture::plates::{plates_in_frame, read_plates, ForcePlateSeries};
use dynlift::capture::*;
use dynlift::model::{Model, SubjectSpec};
use dynlift::strength::StrengthDb;
use std::path::PathBuf;

const RATE: f64 = 100.0;
const BOX_KG: f64 = 15.0;

fn model() -> Model {
    Model::new(&SubjectSpec::male(1.80, 80.0)).unwrap()
}

fn temp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-capture-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[derive(Clone, Copy, Debug)]
enum Layout {
    Trc,
    Motive122,
    MotiveLabelled,
    C3dFloat,
    C3dInteger,
    C3dMips,
    C3dDec,
}

const LAYOUTS: [Layout; 7] = [
    Layout::Trc,
    Layout::Motive122,
    Layout::MotiveLabelled,
    Layout::C3dFloat,
    Layout::C3dInteger,
    Layout::C3dMips,
    Layout::C3dDec,
];

fn lab_for(layout: Layout) -> Lab {
    match layout {
        Layout::Motive122 | Layout::MotiveLabelled => Lab::y_up(20.0),
        _ => Lab::z_up(20.0),
    }
}

fn write(trial: &MarkerTrial, layout: Layout, tag: &str) -> PathBuf {
    match layout {
        Layout::Trc => temp(&format!("{tag}.trc"), write_trc(trial).as_bytes()),
        Layout::Motive122 => temp(
            &format!("{tag}.csv"),
            write_motive(trial, MotiveLayout::V1_22).as_bytes(),
        ),
        Layout::MotiveLabelled => temp(
            &format!("{tag}.csv"),
            write_motive(trial, MotiveLayout::Labelled).as_bytes(),
        ),
        Layout::C3dFloat => temp(
            &format!("{tag}.c3d"),
            &write_c3d(trial, C3dLayout::IntelFloat, &[]),
        ),
        Layout::C3dInteger => temp(
            &format!("{tag}.c3d"),
            &write_c3d(trial, C3dLayout::IntegerWithDisagreement, &[]),
        ),
        Layout::C3dMips => temp(
            &format!("{tag}.c3d"),
            &write_c3d(trial, C3dLayout::MipsFloat, &[]),
        ),
        Layout::C3dDec => temp(
            &format!("{tag}.c3d"),
            &write_c3d(trial, C3dLayout::DecFloat, &[]),
        ),
    }
}

fn options(model: &Model) -> ImportOptions {
    let mut o = ImportOptions::new(MarkerModelConstants::from_model(model));
    o.max_gap_s = 0.5;
    o.events = EventRequest::Auto(RepetitionSettings::default());
    o
}

/// Every lift found on every layout, with and without box markers (hands only: place-and-hold
/// and place-and-release ends); events within 0.1 s on at least 95 % of the lifts found from
/// the box markers and of those found from the hands alone. The rates are printed.
#[test]
fn every_lift_found_on_every_layout_with_and_without_box() {
    let model = model();
    let (mut lifts, mut within) = ([0usize; 2], [0usize; 2]);
    let mut worst: f64 = 0.0;
    for (k, layout) in LAYOUTS.iter().enumerate() {
        for with_box in [true, false] {
            let seed = 10 + k as u64 * 2 + u64::from(with_box);
            let g = generate(&model, RATE, 5, BOX_KG, seed);
            let lab = lab_for(*layout);
            let trial = markers(&model, &g, &lab, LAB_NOISE, with_box, seed);
            let path = write(&trial, *layout, &format!("reps-{k}-{with_box}"));
            let im = import_trial(&path, &options(&model))
                .unwrap_or_else(|e| panic!("{layout:?} box {with_box}: {e}"));
            assert_eq!(
                im.lift_signal,
                Some(if with_box {
                    LiftSignal::Box
                } else {
                    LiftSignal::Hands
                }),
                "{layout:?}: {:?}",
                im.warnings
            );
            assert_eq!(
                im.lifts.len(),
                g.lifts.len(),
                "{layout:?} box {with_box}: found {:?}, truth {:?}",
                im.lifts
                    .iter()
                    .map(|l| (l.start_s, l.end_s))
                    .collect::<Vec<_>>(),
                g.lifts
            );
            for (k, (found, truth)) in im.lifts.iter().zip(&g.lifts).enumerate() {
                let b = usize::from(with_box);
                lifts[b] += 1;
                let err = (found.start_s - truth.0)
                    .abs()
                    .max((found.end_s - truth.1).abs());
                worst = worst.max(err);
                if err > 0.1 {
                    println!(
                        "{layout:?} box {with_box} lift {}: start {:+.3} s, end {:+.3} s",
                        k + 1,
                        found.start_s - truth.0,
                        found.end_s - truth.1
                    );
                }
                if err <= 0.1 {
                    within[b] += 1;
                }
            }
        }
    }
    let rate = |b: usize| within[b] as f64 / lifts[b] as f64;
    println!(
        "events within 0.1 s: box markers {}/{} = {:.1} %, hands only {}/{} = {:.1} %, all {:.1} %; worst {worst:.3} s",
        within[1],
        lifts[1],
        100.0 * rate(1),
        within[0],
        lifts[0],
        100.0 * rate(0),
        100.0 * (within[0] + within[1]) as f64 / (lifts[0] + lifts[1]) as f64
    );
    assert!(rate(1) >= 0.95, "box: {within:?} of {lifts:?}");
    assert!(rate(0) >= 0.95, "hands: {within:?} of {lifts:?}");
}

/// The readers agree with each other and with the generator on the exact trial (mm units, the
/// lab rotated 20° about the vertical).
#[test]
fn every_layout_reads_the_same_trial() {
    let model = model();
    let g = generate(&model, RATE, 1, BOX_KG, 3);
    for layout in LAYOUTS {
        let lab = lab_for(layout);
        let trial = markers(&model, &g, &lab, EXACT, true, 3);
        let path = write(&trial, layout, &format!("same-{layout:?}"));
        let (read, _, _, warnings) = read_trial(&path, None, None).unwrap();
        assert_eq!(read.frame_count(), trial.frame_count(), "{layout:?}");
        for (name, track) in &trial.markers {
            let got = &read.markers[name];
            for (a, b) in track.iter().zip(got) {
                for k in 0..3 {
                    assert!(
                        (a[k] - b[k]).abs() < 2e-4,
                        "{layout:?} {name}: {a:?} vs {b:?}"
                    );
                }
            }
        }
        if matches!(layout, Layout::C3dInteger) {
            assert!(
                warnings.iter().any(|w| w.contains("parameter section")),
                "{warnings:?}"
            );
        }
    }
}

/// Truncated files are errors naming the file and both frame counts.
#[test]
fn truncated_files_name_both_counts() {
    let model = model();
    let g = generate(&model, RATE, 1, BOX_KG, 4);
    let trial = markers(&model, &g, &Lab::z_up(0.0), EXACT, false, 4);
    let n = trial.frame_count();
    let trc = write_trc(&trial);
    let cut: String = trc
        .lines()
        .take(trc.lines().count() - 10)
        .collect::<Vec<_>>()
        .join("\n");
    let motive = write_motive(&trial, MotiveLayout::V1_22);
    let mcut: String = motive
        .lines()
        .take(motive.lines().count() - 10)
        .collect::<Vec<_>>()
        .join("\n");
    let c3d = write_c3d(&trial, C3dLayout::IntelFloat, &[]);
    let ccut = &c3d[..c3d.len() - 4096];
    for (name, bytes) in [
        ("cut.trc", cut.as_bytes()),
        ("cut.csv", mcut.as_bytes()),
        ("cut.c3d", ccut),
    ] {
        let p = temp(name, bytes);
        let e = read_trial(&p, None, None).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
        assert!(e.contains("truncated"), "{e}");
        assert!(e.contains(&n.to_string()), "{e}");
    }
}

/// More frame lines than the header's count (TRC `NumFrames`, Motive `Total Exported Frames`)
/// were read silently; now an error naming the file, the header field and both counts, as a
/// malformed `NumFrames` is (found by the audit of session 19).
#[test]
fn more_frames_than_the_header_says_name_the_field_and_both_counts() {
    let model = model();
    let g = generate(&model, RATE, 1, BOX_KG, 4);
    let trial = markers(&model, &g, &Lab::z_up(0.0), EXACT, false, 4);
    let n = trial.frame_count();
    let short = n - 10;
    let trc = write_trc(&trial);
    let mut lines: Vec<String> = trc.lines().map(str::to_string).collect();
    let mut values: Vec<String> = lines[2].split('\t').map(str::to_string).collect();
    assert_eq!(
        values[2],
        n.to_string(),
        "NumFrames is the third header value"
    );
    let with_num_frames = |v: &str, lines: &mut Vec<String>, values: &mut Vec<String>| {
        values[2] = v.to_string();
        lines[2] = values.join("\t");
        lines.join("\n")
    };
    let more_trc = with_num_frames(&short.to_string(), &mut lines, &mut values);
    let bad_trc = with_num_frames("12.5", &mut lines, &mut values);
    let exact_trc = with_num_frames(&n.to_string(), &mut lines, &mut values);
    let motive = write_motive(&trial, MotiveLayout::V1_22);
    let key = format!("Total Exported Frames,{n},");
    assert!(motive.contains(&key));
    let more_motive = motive.replace(&key, &format!("Total Exported Frames,{short},"));
    for (name, text, field) in [
        ("more.trc", &more_trc, "header NumFrames"),
        ("more.csv", &more_motive, "Total Exported Frames"),
    ] {
        let p = temp(name, text.as_bytes());
        let e = read_trial(&p, None, None).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(field), "{e}");
        assert!(
            e.contains(&n.to_string()) && e.contains(&short.to_string()),
            "{e}"
        );
    }
    let p = temp("bad.trc", bad_trc.as_bytes());
    let e = read_trial(&p, None, None).unwrap_err().to_string();
    assert!(e.contains("NumFrames") && e.contains("12.5"), "{e}");
    let p = temp("exact.trc", exact_trc.as_bytes());
    assert_eq!(read_trial(&p, None, None).unwrap().0.frame_count(), n);
}

/// C3D events of the EVENT group are read.
#[test]
fn c3d_events_are_read() {
    let model = model();
    let g = generate(&model, RATE, 1, BOX_KG, 5);
    let trial = markers(&model, &g, &Lab::z_up(0.0), EXACT, false, 5);
    for layout in [
        C3dLayout::IntelFloat,
        C3dLayout::MipsFloat,
        C3dLayout::DecFloat,
    ] {
        let bytes = write_c3d(
            &trial,
            layout,
            &[("Lift off".into(), 2.25), ("Place".into(), 63.5)],
        );
        let c = dynlift::capture::c3d::read_c3d_contents(&bytes, "e.c3d").unwrap();
        assert_eq!(c.events.len(), 2, "{layout:?}");
        assert_eq!(c.events[0].label, "Lift off");
        assert!((c.events[0].time_s - 2.25).abs() < 1e-5, "{:?}", c.events);
        assert!((c.events[1].time_s - 63.5).abs() < 1e-4, "{:?}", c.events);
    }
}

fn planar_plates_exact(model: &Model, g: &Generated, lab: &Lab) -> ForcePlateSeries {
    let s = plate_samples(model, g, lab, 1);
    ForcePlateSeries {
        source: "synthetic".into(),
        name: "plate".into(),
        times_s: s.iter().map(|r| r.0).collect(),
        rate_hz: g.rate_hz,
        force_n: s.iter().map(|r| r.1).collect(),
        cop_m: s.iter().map(|r| r.2).collect(),
    }
}

/// With exact kinematics, the analysis reproduces the synthetic plates to round-off (force
/// turned from "on the plate" to the reaction).
#[test]
fn analyze_reproduces_synthetic_plates_with_exact_kinematics() {
    let model = model();
    let db = StrengthDb::builtin("default-male").unwrap();
    let g = generate(&model, RATE, 2, BOX_KG, 6);
    let lab = Lab::z_up(20.0);
    let plate = planar_plates_exact(&model, &g, &lab);
    let frame = SagittalFrame {
        up: lab.up,
        forward: lab.forward,
        forward_origin_m: lab.origin.iter().zip(lab.forward).map(|(a, b)| a * b).sum(),
    };
    let planar = plates_in_frame(&[plate], &frame, &g.times, None).unwrap();
    let motion = MeasuredMotion {
        times_s: g.times.clone(),
        states: g.states.clone(),
    };
    for &(t0, t1) in &g.lifts {
        let s = g.times.iter().position(|&t| t >= t0).unwrap();
        let e = g.times.iter().rposition(|&t| t <= t1).unwrap();
        let a = analyse_lift(
            &model,
            &db,
            &motion,
            (s, e),
            LoadSchedule {
                box_mass_kg: BOX_KG,
                on_s: t0,
                off_s: t1,
            },
            Some(&planar),
        );
        let p = a.plates.unwrap();
        assert!(p.frames > 100);
        let rms_v = p.rms_vertical_n.unwrap();
        let rms_h = p.rms_horizontal_n.unwrap();
        let rms_cop = p.rms_cop_zmp_m.unwrap();
        assert!(rms_v < 1e-6, "{rms_v}");
        assert!(rms_h < 1e-6, "{rms_h}");
        assert!(rms_cop < 1e-9, "{rms_cop}");
        assert_eq!(p.lag_s, Some(0.0));
        assert!(p.correlation_vertical.value().unwrap() > 0.999999);
        assert!(a.z.is_finite());
        assert!(a.limiting_interval_s[0] <= a.limiting_interval_s[1]);
    }
}

/// On noisy markers (3 cm offsets, skin motion, gaps up to 0.5 s, mm, 20° rotation), the
/// vertical GRF from the measured motion is within 10 % RMS of the plate (read back from a
/// Motive force-plate CSV at 1 kHz with a duplicated row).
#[test]
fn vertical_grf_within_ten_percent_on_noisy_markers() {
    let model = model();
    let db = StrengthDb::builtin("default-male").unwrap();
    let g = generate(&model, RATE, 5, BOX_KG, 7);
    let lab = Lab::y_up(20.0);
    let trial = markers(&model, &g, &lab, LAB_NOISE, true, 7);
    let path = write(&trial, Layout::Motive122, "grf");
    let im = import_trial(&path, &options(&model)).unwrap();
    let plate_csv = write_motive_plate_csv(&plate_samples(&model, &g, &lab, 10), 10, &lab);
    let plate_path = temp("plate.csv", plate_csv.as_bytes());
    let (plates, warnings) = read_plates(&plate_path).unwrap();
    assert!(
        warnings.iter().any(|w| w.contains("duplicated")),
        "{warnings:?}"
    );
    assert!(
        (plates[0].rate_hz - 1000.0).abs() < 1e-6,
        "{}",
        plates[0].rate_hz
    );
    let planar = plates_in_frame(&plates, &im.frame, &im.times_s, Some(6.0)).unwrap();
    assert!(planar.warnings.iter().any(|w| w.contains("turned round")));
    let q: Vec<[f64; 10]> = im.postures.iter().map(|p| p.q).collect();
    let motion = MeasuredMotion::from_coordinates(&im.times_s, &q);
    let mut worst: f64 = 0.0;
    for l in &im.lifts {
        let a = analyse_lift(
            &model,
            &db,
            &motion,
            (l.start, l.end),
            LoadSchedule {
                box_mass_kg: BOX_KG,
                on_s: l.start_s,
                off_s: l.end_s,
            },
            Some(&planar),
        );
        let p = a.plates.unwrap();
        worst = worst.max(p.rms_vertical_pct_of_measured.unwrap());
        let lag = p.lag_s.unwrap();
        assert!(lag.abs() <= 0.05, "lag {lag}");
    }
    println!("vertical GRF RMS error, worst lift: {worst:.2} % of the measured RMS");
    assert!(worst < 10.0, "{worst} %");
}

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/markers")
        .join(name)
}

/// C3D files written by an independent writer (ezc3d 1.7.2, tests/fixtures/markers/ezc3d/
/// make.py) read as make.py says they must.
#[test]
fn ezc3d_fixtures_read_as_written() {
    let bytes = std::fs::read(fixture("ezc3d/ezc3d_points.c3d")).unwrap();
    let c = dynlift::capture::c3d::read_c3d_contents(&bytes, "ezc3d_points.c3d").unwrap();
    assert_eq!(c.trial.frame_count(), 50);
    assert_eq!(c.trial.rate_hz, 100.0);
    assert_eq!(c.declared_units, Some(LengthUnit::Millimetres));
    for k in 1..=3usize {
        let track = &c.trial.markers[&format!("M{k}")];
        for (i, p) in track.iter().enumerate() {
            if k == 2 && (10..13).contains(&i) {
                assert!(p[0].is_nan(), "M2 frame {i} should be missing: {p:?}");
                continue;
            }
            let want = [
                100.0 * k as f64 + 2.0 * i as f64,
                50.0 * k as f64,
                1000.0 + 10.0 * k as f64 + i as f64,
            ];
            for a in 0..3 {
                assert!(
                    (p[a] - want[a]).abs() < 1e-3,
                    "M{k} frame {i}: {p:?} vs {want:?}"
                );
            }
        }
    }
    let times: Vec<f64> = c.events.iter().map(|e| e.time_s).collect();
    assert_eq!(c.events[0].label, "Lift off");
    assert!(
        (times[0] - 0.12).abs() < 1e-6 && (times[1] - 0.37).abs() < 1e-6,
        "{times:?}"
    );

    let path = fixture("ezc3d/ezc3d_plate.c3d");
    let (plates, _) = read_plates(&path).unwrap();
    assert_eq!(plates.len(), 1);
    let p = &plates[0];
    assert_eq!(p.rate_hz, 1000.0);
    assert_eq!(p.force_n.len(), 500);
    for j in [0usize, 123, 499] {
        let fz = 700.0 + j as f64 / 10.0;
        let f = p.force_n[j];
        assert!(
            (f[0] - 10.0).abs() < 1e-3 && (f[1] + 20.0).abs() < 1e-3 && (f[2] - fz).abs() < 1e-3,
            "{f:?}"
        );
        // M about the surface centre = M_o + ORIGIN × F = (0.2, −2.4, 0) N·m.
        let want = [0.3 + 2.4 / fz, 0.2 + 0.2 / fz, 0.0];
        for a in 0..3 {
            assert!(
                (p.cop_m[j][a] - want[a]).abs() < 1e-6,
                "{:?} vs {want:?}",
                p.cop_m[j]
            );
        }
    }
    // The same plate as type 4 (raw channels and a CAL_MATRIX with cross-talk) reads alike
    // (ezc3d stores the raw channels as float32).
    let (four, _) = read_plates(&fixture("ezc3d/ezc3d_plate_type4.c3d")).unwrap();
    assert_eq!(four.len(), 1);
    assert_eq!(four[0].force_n.len(), p.force_n.len());
    for j in 0..p.force_n.len() {
        for a in 0..3 {
            assert!(
                (four[0].force_n[j][a] - p.force_n[j][a]).abs() < 1e-3,
                "type 4 sample {j}: {:?} vs {:?}",
                four[0].force_n[j],
                p.force_n[j]
            );
            assert!(
                (four[0].cop_m[j][a] - p.cop_m[j][a]).abs() < 1e-5,
                "sample {j}"
            );
        }
    }
    // The bundled lift.c3d written back by ezc3d reads as the original.
    let (a, ..) = read_trial(&fixture("lift.c3d"), None, None).unwrap();
    let (b, ..) = read_trial(&fixture("ezc3d/lift_ezc3d_roundtrip.c3d"), None, None).unwrap();
    assert_eq!(a.frame_count(), b.frame_count());
    assert_eq!(a.rate_hz, b.rate_hz);
    for (name, track) in &a.markers {
        for (x, y) in track.iter().zip(&b.markers[name]) {
            for k in 0..3 {
                assert!((x[k] - y[k]).abs() < 1e-6, "{name}: {x:?} vs {y:?}");
            }
        }
    }
}

/// A lab export to an answer in two commands: `posture from-markers --all-reps --task-out` and
/// `analyze --plates --json --out` on a five-lift Motive 1.22 trial with a Motive plate CSV.
/// With DYNLIFT_CAPTURE_EXAMPLE_DIR set, the files stay there (for the docs).
#[test]
fn two_commands_from_export_to_answer() {
    let model = model();
    let g = generate(&model, RATE, 5, BOX_KG, 21);
    let lab = Lab::y_up(20.0);
    let trial = markers(&model, &g, &lab, LAB_NOISE, true, 21);
    let dir = match std::env::var_os("DYNLIFT_CAPTURE_EXAMPLE_DIR") {
        Some(d) => PathBuf::from(d),
        None => std::env::temp_dir().join(format!("dynlift-capture-cli-{}", std::process::id())),
    };
    std::fs::create_dir_all(&dir).unwrap();
    let take = dir.join("take.csv");
    std::fs::write(&take, write_motive(&trial, MotiveLayout::V1_22)).unwrap();
    let plate = dir.join("take_plate.csv");
    std::fs::write(
        &plate,
        write_motive_plate_csv(&plate_samples(&model, &g, &lab, 10), 10, &lab),
    )
    .unwrap();
    let bin = env!("CARGO_BIN_EXE_dynlift");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let task = dir.join("lift.toml");
    let w = BOX_KG * 9.81;
    let (code, out, err) = run(&[
        "posture",
        "from-markers",
        take.to_str().unwrap(),
        "--events",
        "auto",
        "--all-reps",
        "--max-gap",
        "0.5",
        "--stature",
        "1.8",
        "--mass",
        "80",
        "--box-weight",
        &w.to_string(),
        "--task-out",
        task.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("5 lift(s) found from the box markers"),
        "{out}"
    );
    for k in 1..=5 {
        assert!(dir.join(format!("lift_rep{k}.toml")).exists(), "{out}");
    }
    let figs = dir.join("analysis");
    let (code, out, err) = run(&[
        "analyze",
        take.to_str().unwrap(),
        "--max-gap",
        "0.5",
        "--stature",
        "1.8",
        "--mass",
        "80",
        "--box-weight",
        &w.to_string(),
        "--plates",
        plate.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let reps = v["repetitions"].as_array().unwrap();
    assert_eq!(reps.len(), 5);
    for r in reps {
        let a = &r["analysis"];
        assert!(a["z"].as_f64().unwrap().is_finite());
        assert!(
            a["plates"]["rms_vertical_pct_of_measured"]
                .as_f64()
                .unwrap()
                < 10.0
        );
    }
    assert!(figs.join("rep1_required_z.svg").exists());
    assert!(figs.join("rep5_cop_zmp.svg").exists());
    // Text output and a bad repetition (exit 2, naming the count).
    let (code, out, _) = run(&[
        "analyze",
        take.to_str().unwrap(),
        "--max-gap",
        "0.5",
        "--mass",
        "80",
        "--box-weight",
        "100",
        "--rep",
        "2",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("rep 2:") && out.contains("required z ="),
        "{out}"
    );
    let (code, _, err) = run(&[
        "analyze",
        take.to_str().unwrap(),
        "--max-gap",
        "0.5",
        "--mass",
        "80",
        "--box-weight",
        "100",
        "--rep",
        "9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("5 lift(s)"), "{err}");
}

/// A task that cannot be made feasible is refused: the bundled lift.trc (and lift.c3d, the
/// same motion) starts with the grip beside the thigh (arms hanging, no box held), where a
/// 0.3 m box collides with the legs at every posture of the tracking band. Exit 2, the file
/// not written, the blocking constraint named: the collision, not the hand position the
/// optimiser traded it for.
#[test]
fn an_infeasible_task_is_refused_naming_the_constraint() {
    let out = std::env::temp_dir().join(format!("dynlift-refused-{}.toml", std::process::id()));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args(["posture", "from-markers"])
        .arg(fixture("lift.trc"))
        .args(["--events", "auto", "--stature", "1.8", "--mass", "80"])
        .args(["--box-weight", "150", "--task-out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("blocking constraint is collision"), "{err}");
    assert!(err.contains("at the start"), "{err}");
    assert!(err.contains("not written"), "{err}");
    assert!(!out.exists());
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args(["posture", "from-markers"])
        .arg(fixture("lift.c3d"))
        .args(["--stature", "1.8", "--mass", "80", "--task-out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("blocking constraint is collision"), "{err}");
    assert!(!out.exists());
}

/// The required z of a predicted motion (examples/task.toml at z = 1) is recovered within 0.05
/// when that motion is fed back as markers (exact marker points with pelvis markers, TRC in
/// mm, Z-up lab rotated 20°, the 6 Hz filter on), against the analysis of the prediction's own
/// exact states (which gives z = 1 itself).
#[test]
fn analyze_recovers_the_required_z_of_a_predicted_motion_fed_back_as_markers() {
    use dynlift::lifting::formulation::{problem_for_task, Goal};
    use dynlift::lifting::predict::{predict, time_series, PredictOptions};
    use dynlift::lifting::Task;
    let task_path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
    let task = Task::from_file(&task_path).unwrap();
    let z = 1.0;
    let options = PredictOptions::from_task(&task).unwrap();
    let p = predict(&task, z, &options, None).unwrap();
    assert!(p.is_feasible());
    let problem = problem_for_task(&task, Goal::Effort { z }).unwrap();
    let duration = task.lift.duration_s;
    let n = (duration * RATE).round() as usize + 1;
    let ts = time_series(&problem, &p.x, n, None).unwrap();
    let model = Model::new(&task.subject).unwrap();
    let db = StrengthDb::builtin("default-male").unwrap();
    let box_kg = task.box_.weight_n / 9.81;
    let states: Vec<dynlift::dynamics::JointState<f64>> = (0..n)
        .map(|i| dynlift::dynamics::JointState {
            q: ts.q[i],
            qd: ts.qd[i],
            qdd: ts.qdd[i],
        })
        .collect();
    let exact = analyse_lift(
        &model,
        &db,
        &MeasuredMotion {
            times_s: ts.t.clone(),
            states: states.clone(),
        },
        (0, n - 1),
        LoadSchedule {
            box_mass_kg: box_kg,
            on_s: 0.0,
            off_s: duration,
        },
        None,
    );
    assert!(
        exact.z <= z + 0.05,
        "the prediction at z = {z} needs {}",
        exact.z
    );
    // Fed back as markers, with 1 s at rest before and after.
    let pad = RATE as usize;
    let mut g = Generated {
        rate_hz: RATE,
        times: vec![],
        states: vec![],
        box_centre: vec![],
        box_mass_kg: vec![],
        lifts: vec![(1.0, 1.0 + duration)],
    };
    for i in 0..(n + 2 * pad) {
        let s = if i < pad {
            dynlift::dynamics::JointState::at_rest(ts.q[0])
        } else if i >= pad + n {
            dynlift::dynamics::JointState::at_rest(ts.q[n - 1])
        } else {
            states[i - pad]
        };
        g.times.push(i as f64 / RATE);
        g.box_centre
            .push(dynlift::dynamics::body_points(&model, &s.q).hand);
        g.box_mass_kg.push(0.0);
        g.states.push(s);
    }
    let lab = Lab::z_up(20.0);
    let mut trial = markers(&model, &g, &lab, EXACT, true, 1);
    // The pelvis rotation β is not observable from one hip marker: the prediction's β varies
    // by 0.45 rad, so pelvis markers (ASIS, PSIS) are needed to split trunk and thigh angles.
    add_pelvis_markers(&g, &lab, &mut trial, &model);
    let path = temp("predicted.trc", write_trc(&trial).as_bytes());
    let mut o = ImportOptions::new(MarkerModelConstants::from_model(&model));
    o.events = EventRequest::Window {
        start_s: 1.0,
        end_s: 1.0 + (n - 1) as f64 / RATE,
    };
    let im = import_trial(&path, &o).unwrap();
    let q: Vec<[f64; 10]> = im.postures.iter().map(|p| p.q).collect();
    let motion = MeasuredMotion::from_coordinates(&im.times_s, &q);
    let l = im.events.unwrap();
    let measured = analyse_lift(
        &model,
        &db,
        &motion,
        (l.start, l.end),
        LoadSchedule {
            box_mass_kg: box_kg,
            on_s: l.start_s,
            off_s: l.end_s,
        },
        None,
    );
    let betas: Vec<f64> = ts.q.iter().map(|q| q[2]).collect();
    println!(
        "beta range {:.3} .. {:.3}",
        betas.iter().copied().fold(f64::INFINITY, f64::min),
        betas.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    );
    println!(
        "required z: exact {:.4} ({}), from markers {:.4} ({})",
        exact.z, exact.limiting_joint, measured.z, measured.limiting_joint
    );
    assert!(
        (measured.z - exact.z).abs() <= 0.05,
        "exact {} vs markers {}",
        exact.z,
        measured.z
    );
}

/// Every lift of varied generated trials (six statures, squat, stoop and mixed starts, floor
/// to shelves from 0.8 to 1.3 m, 5–20 kg, lab noise, with and without box markers) gives a
/// task that `dynlift percentile`'s search solves: the postures fitted within the tracking
/// band clear the collision circles, the floor and the feet, and the check finds a feasible
/// motion (with more control points where the default five do not follow the measured
/// motion, or without the middle posture). The generator's lifts are not balanced (its ZMP
/// leaves the feet by 5–27 cm: minimum-jerk joint profiles), so this is harder than a
/// person's lift. Each solvable task's text, read back, is solved by `dynlift percentile`'s
/// search again. The solvable share is printed.
#[test]
fn tasks_written_from_varied_generated_lifts_are_solvable() {
    use dynlift::api::capture::make_solvable;
    use dynlift::posture::predict::Strategy;
    let cases = [
        (
            1.80,
            80.0,
            Strategy::Squat,
            [0.42, 0.07],
            [0.42, 1.09],
            15.0,
        ),
        (1.65, 60.0, Strategy::Stoop, [0.45, 0.12], [0.35, 0.85], 8.0),
        (
            1.92,
            95.0,
            Strategy::Mixed,
            [0.50, 0.20],
            [0.50, 1.25],
            20.0,
        ),
        (1.75, 70.0, Strategy::Squat, [0.40, 0.10], [0.30, 0.80], 5.0),
        (
            1.70,
            65.0,
            Strategy::Mixed,
            [0.47, 0.15],
            [0.45, 1.00],
            12.0,
        ),
        (
            1.85,
            85.0,
            Strategy::Stoop,
            [0.52, 0.18],
            [0.40, 1.30],
            10.0,
        ),
    ];
    let (mut written, mut solvable) = (0usize, 0usize);
    let mut refused = Vec::new();
    let mut moved: Vec<(f64, String)> = Vec::new();
    for (k, (stature, mass, strategy, grip, place, box_kg)) in cases.into_iter().enumerate() {
        let subject = SubjectSpec::male(stature, mass);
        let model = Model::new(&subject).unwrap();
        let shape = LiftShape {
            strategy,
            grip_hand: grip,
            place_hand: place,
        };
        let seed = 100 + k as u64;
        let g = generate_shaped(&model, RATE, 5, box_kg, seed, &shape);
        let lab = if k % 2 == 0 {
            Lab::y_up(20.0)
        } else {
            Lab::z_up(20.0)
        };
        let trial = markers(&model, &g, &lab, LAB_NOISE, k % 3 != 2, seed);
        let path = if k % 2 == 0 {
            write(&trial, Layout::Motive122, &format!("solvable-{k}"))
        } else {
            write(&trial, Layout::Trc, &format!("solvable-{k}"))
        };
        let im = import_trial(&path, &options(&model)).unwrap();
        assert_eq!(im.lifts.len(), 5, "case {k}");
        for (r, l) in im.lifts.iter().enumerate() {
            let w = task_from_trial(
                &im,
                l,
                &TaskSkeletonInputs {
                    name: format!("case{k}_rep{}", r + 1),
                    subject,
                    box_weight_n: box_kg * 9.81,
                    box_depth_m: 0.3,
                },
            )
            .unwrap();
            written += 1;
            // Every measured angle outside the allowed ranges is said, in the file, with how
            // far it moved; every fitted angle lies inside the strength surfaces' ranges.
            assert_eq!(
                w.text.matches("\n# Moved: ").count(),
                w.fitted.range_moves.len(),
                "case {k}"
            );
            for m in &w.fitted.range_moves {
                moved.push((
                    m.moved_deg(),
                    format!("case {k} rep {}: {}", r + 1, m.statement()),
                ));
                let [lo, hi] = m.allowed_deg;
                assert!(
                    lo - 1e-9 <= m.fitted_deg && m.fitted_deg <= hi + 1e-9,
                    "{m:?}"
                );
            }
            let (w, c) = make_solvable(w).unwrap();
            if c.solvable {
                solvable += 1;
                if r == 0 {
                    // The file as written, read back, solves as checked.
                    let t = dynlift::lifting::Task::from_toml_str(&w.text, "written").unwrap();
                    let again = dynlift::api::percentile(&dynlift::api::PercentileRequest {
                        per_joint: false,
                        ..dynlift::api::PercentileRequest::new(t)
                    })
                    .unwrap();
                    assert_eq!(again.z, c.z, "case {k}");
                }
            } else {
                if let Some(d) = std::env::var_os("DYNLIFT_CAPTURE_TASK_DIR") {
                    let p = PathBuf::from(d).join(format!("case{k}_rep{}.toml", r + 1));
                    std::fs::write(p, &w.text).unwrap();
                }
                refused.push(format!("case {k} rep {}: {}", r + 1, c.reason));
            }
        }
    }
    println!(
        "tasks solvable: {solvable}/{written} = {:.1} %",
        100.0 * solvable as f64 / written as f64
    );
    moved.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!(
        "{} measured angles outside the allowed ranges (joint limits, strength surfaces' valid \
         ranges); the largest moves:",
        moved.len()
    );
    for (_, m) in moved.iter().take(5) {
        println!("  {m}");
    }
    assert!(refused.is_empty(), "{refused:#?}");
}

/// The load schedule of `inverse-dynamics`: the box's weight is on the hands between lift-off
/// and placement only (the records outside are those of no box, inside those of the box), and
/// times outside the motion are input errors naming the flag.
#[test]
fn inverse_dynamics_load_schedule() {
    use dynlift::api::{inverse_dynamics, InverseDynamicsRequest};
    let model = model();
    let g = generate(&model, RATE, 1, BOX_KG, 7);
    let mut csv = String::from("time_s");
    for d in dynlift::model::Dof::ALL {
        csv.push(',');
        csv.push_str(d.name());
    }
    csv.push('\n');
    for (t, s) in g.times.iter().zip(&g.states) {
        csv.push_str(&t.to_string());
        for v in s.q {
            csv.push_str(&format!(",{v}"));
        }
        csv.push('\n');
    }
    let subject = SubjectSpec::male(1.80, 80.0);
    let w = BOX_KG * 9.81;
    let run = |weight: f64, on: Option<f64>, off: Option<f64>| {
        let mut r = InverseDynamicsRequest::new(subject, weight, csv.clone(), "gen.csv".into());
        r.box_on_s = on;
        r.box_off_s = off;
        inverse_dynamics(&r)
    };
    let (on, off) = g.lifts[0];
    let scheduled = run(w, Some(on), Some(off)).unwrap();
    let full = run(w, None, None).unwrap();
    let none = run(0.0, None, None).unwrap();
    let (mut inside, mut outside) = (0, 0);
    for ((s, f), z) in scheduled
        .records
        .iter()
        .zip(&full.records)
        .zip(&none.records)
    {
        let want = if (on..=off).contains(&s.time_s) {
            inside += 1;
            f
        } else {
            outside += 1;
            z
        };
        assert_eq!(
            s.joint_torques_n_m, want.joint_torques_n_m,
            "t = {}",
            s.time_s
        );
        assert_eq!(s.grf_n, want.grf_n);
    }
    assert!(inside > 50 && outside > 50, "{inside} {outside}");
    // The box changes the torques where it is on.
    let k = scheduled
        .records
        .iter()
        .position(|r| r.time_s > on + 0.1)
        .unwrap();
    assert!((scheduled.records[k].grf_n[1] - none.records[k].grf_n[1]).abs() > 0.5 * w);
    let e = run(w, Some(-1.0), None).unwrap_err().to_string();
    assert!(e.contains("--box-on"), "{e}");
    let e = run(w, Some(off), Some(on)).unwrap_err().to_string();
    assert!(e.contains("--box-off"), "{e}");
}

/// A realistic lab export end to end: a Motive 1.22 take (empty first cells of the Type /
/// Name / ID / Position rows, `BODY:` and `BOX:` asset-prefixed names, millimetres, occluded
/// cells up to 0.5 s) with a Motive plate CSV holding a duplicated row and five missing
/// device rows → `posture from-markers --all-reps` writes every lift's task → each is solved
/// by `dynlift percentile` (exit 0, the z* the check found) → `analyze --json` gives every
/// repetition its answer and the plates' comparison.
#[test]
fn lab_export_end_to_end() {
    let model = model();
    let g = generate(&model, RATE, 5, BOX_KG, 33);
    let lab = Lab::y_up(20.0);
    let trial = markers(&model, &g, &lab, LAB_NOISE, true, 33);
    let dir = std::env::temp_dir().join(format!("dynlift-lab-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let take = dir.join("Take 2026-12-12 08.00.00 AM.csv");
    let text = write_motive(&trial, MotiveLayout::V1_22Millimetres);
    assert!(text.contains("Length Units,Millimeters") && text.contains("\n,,BODY:RANK"));
    assert!(text.contains(",,"), "occluded cells are empty");
    std::fs::write(&take, text).unwrap();
    let plate_text = write_motive_plate_csv(&plate_samples(&model, &g, &lab, 10), 10, &lab);
    // Five device rows missing (frames 100–104), one duplicated (row 37, by the writer).
    let plate_text: String = plate_text
        .lines()
        .filter(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            !(cells.len() == 12
                && cells[2]
                    .parse::<usize>()
                    .is_ok_and(|d| (100..105).contains(&d)))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    let plate = dir.join("Take 2026-12-12 08.00.00 AM_Force Plate 1.csv");
    std::fs::write(&plate, plate_text).unwrap();
    let bin = env!("CARGO_BIN_EXE_dynlift");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let w = (BOX_KG * 9.81).to_string();
    let task = dir.join("lift.toml");
    let (code, out, err) = run(&[
        "posture",
        "from-markers",
        take.to_str().unwrap(),
        "--all-reps",
        "--max-gap",
        "0.5",
        "--stature",
        "1.8",
        "--mass",
        "80",
        "--box-weight",
        &w,
        "--task-out",
        task.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["file_units"], "mm");
    assert_eq!(v["lift_signal"], "box");
    let files = v["task_files"].as_array().unwrap();
    assert_eq!(files.len(), 5, "{out}");
    for f in files {
        let check = &f["check"];
        assert_eq!(check["solvable"], true, "{f}");
        let path = f["path"].as_str().unwrap();
        let (code, out, err) = run(&["percentile", path, "--json"]);
        assert_eq!(code, 0, "{path}: {err}");
        let r: serde_json::Value = serde_json::from_str(&out).unwrap();
        let z = r["z"].as_f64().unwrap();
        assert!(
            (z - check["z"].as_f64().unwrap()).abs() < 1e-9,
            "{path}: {z} vs {check}"
        );
    }
    let (code, out, err) = run(&[
        "analyze",
        take.to_str().unwrap(),
        "--max-gap",
        "0.5",
        "--stature",
        "1.8",
        "--mass",
        "80",
        "--box-weight",
        &w,
        "--plates",
        plate.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "dynlift-analyze");
    let reps = v["repetitions"].as_array().unwrap();
    assert_eq!(reps.len(), 5);
    for r in reps {
        let a = &r["analysis"];
        assert!(a["z"].as_f64().unwrap().is_finite(), "{a}");
        assert!(
            a["plates"]["rms_vertical_pct_of_measured"]
                .as_f64()
                .unwrap()
                < 10.0,
            "{a}"
        );
    }
    let warnings = v["warnings"].to_string();
    assert!(
        warnings.contains("duplicate") || warnings.contains("missing"),
        "{warnings}"
    );
}

/// A subject whose segment lengths are not the stature-based ones (long thighs, short
/// shanks, a long trunk), and its model.
fn odd_subject() -> (SubjectSpec, Model) {
    let mut spec = SubjectSpec::male(1.78, 75.0);
    spec.segments.spine_length_m = Some(0.56);
    spec.segments.upper_arm_length_m = Some(0.30);
    spec.segments.thigh_length_m = Some(0.48);
    spec.segments.shank_length_m = Some(0.40);
    let model = Model::new(&spec).unwrap();
    (spec, model)
}

const STANDING_NOISE: Noise = Noise {
    gaps: 0,
    max_gap_s: 0.0,
    ..LAB_NOISE
};

/// The static trial (`--static`): with markers on the joint centres, the standing trial's
/// segment lengths rebuild the subject's model — spine, upper arm, forearm, thigh, shank and
/// ankle height to 1e-6 m — where the stature-based model is centimetres off; its posture
/// offsets are zero there. With lab markers (up to 3 cm off the joint centres, skin motion,
/// noise) the lengths stay within 3.5 cm, and subtracting the sole line's standing slope
/// makes the foot, flat all through the trial, read flat (the MTP's RMS error at least
/// halves). Pelvis markers whose line is tilted against the pelvis put β, spine and hip
/// 0.15 rad off; the static trial's tilt removes that to 1e-3. A trial that moves is refused
/// as a static trial. The figures are printed.
#[test]
fn static_trial_gives_the_subjects_segment_lengths_and_offsets() {
    use dynlift::capture::standing::{apply_standing, calibrate_standing, subject_with_lengths};
    use dynlift::model::SegmentId;
    let (_, truth) = odd_subject();
    let stature_based = Model::new(&SubjectSpec::male(1.78, 75.0)).unwrap();
    let segs = [
        SegmentId::Spine,
        SegmentId::UpperArm,
        SegmentId::Forearm,
        SegmentId::Thigh,
        SegmentId::Shank,
    ];
    let worst = |m: &Model| {
        segs.iter()
            .map(|s| (m.segment(*s).length_m - truth.segment(*s).length_m).abs())
            .fold(
                (m.foot.ankle_height_m - truth.foot.ankle_height_m).abs(),
                f64::max,
            )
    };
    assert!(worst(&stature_based) > 0.02, "{}", worst(&stature_based));
    let lab = Lab::z_up(20.0);
    let standing = generate_standing(&truth, RATE, 3.0);
    for (noise, bound) in [(EXACT, 1e-6), (STANDING_NOISE, 0.035)] {
        let m = markers(&truth, &standing, &lab, noise, false, 5);
        let path = write(&m, Layout::Trc, "standing");
        let mut o = ImportOptions::new(MarkerModelConstants::from_model(&stature_based));
        o.max_gap_s = 0.5;
        let im = import_trial(&path, &o).unwrap();
        let (spec, left_out) =
            subject_with_lengths(&im.segment_lengths, &SubjectSpec::male(1.78, 75.0));
        assert!(left_out.is_empty(), "{left_out:?}");
        let from_static = Model::new(&spec).unwrap();
        // As the command line does: the static trial again with the model it built.
        let im = import_trial(
            &path,
            &ImportOptions::new(MarkerModelConstants::from_model(&from_static)),
        )
        .unwrap();
        let cal = calibrate_standing(&im, &from_static, false).unwrap();
        println!(
            "static trial: worst length error {:.2e} m (stature-based {:.3} m), offsets {:?}",
            worst(&from_static),
            worst(&stature_based),
            cal.posture_offsets.map(|v| (v * 1e4).round() / 1e4)
        );
        assert!(worst(&from_static) <= bound, "{}", worst(&from_static));
        if bound < 1e-3 {
            for v in &cal.posture_offsets[2..] {
                assert!(v.abs() < 1e-6, "{:?}", cal.posture_offsets);
            }
            continue;
        }
        // The dynamic trial of the same markers, with and without the standing offsets.
        let g = generate(&truth, RATE, 2, BOX_KG, 5);
        let dynamic = markers(&truth, &g, &lab, LAB_NOISE, true, 5);
        let path = write(&dynamic, Layout::Trc, "standing-dynamic");
        let mut o = options(&from_static);
        o.max_gap_s = 0.5;
        let raw = import_trial(&path, &o).unwrap();
        let mut calibrated = raw.clone();
        apply_standing(&mut calibrated, &cal);
        assert_eq!(calibrated.segment_lengths, cal.segment_lengths);
        let rms = |t: &ImportedTrial| {
            let mut s = 0.0;
            for (p, st) in t.postures.iter().zip(&g.states) {
                for j in 3..9 {
                    s += (p.q[j] - st.q[j]).powi(2);
                }
            }
            (s / (6 * g.states.len()) as f64).sqrt()
        };
        // The sole line's standing slope is subtracted: the foot, flat on the floor all
        // through the trial, reads flat in the model used (q7 = −φ_f).
        let phi = from_static.foot.flat_ankle_angle_rad;
        let mtp = |t: &ImportedTrial| {
            let s: f64 = t.postures.iter().map(|p| (p.q[9] + phi).powi(2)).sum();
            (s / t.postures.len() as f64).sqrt()
        };
        println!(
            "joint angle RMS error (spine … ankle): {:.4} rad without the standing offsets, \
             {:.4} with; MTP {:.4} and {:.4}",
            rms(&raw),
            rms(&calibrated),
            mtp(&raw),
            mtp(&calibrated)
        );
        assert!(mtp(&calibrated) < 0.5 * mtp(&raw));
    }
    // Pelvis markers whose line is tilted 0.15 rad against the pelvis: without a static
    // trial β, spine and hip are 0.15 rad off; the static trial measures the tilt.
    let g = generate(&truth, RATE, 1, BOX_KG, 6);
    let mut dynamic = markers(&truth, &g, &lab, EXACT, true, 6);
    add_tilted_pelvis_markers(&g, &lab, &mut dynamic, &truth, 0.15);
    let mut still = markers(&truth, &standing, &lab, EXACT, false, 6);
    add_tilted_pelvis_markers(&standing, &lab, &mut still, &truth, 0.15);
    let o = options(&truth);
    let raw = import_trial(&write(&dynamic, Layout::Trc, "tilt-dynamic"), &o).unwrap();
    let im = import_trial(
        &write(&still, Layout::Trc, "tilt-standing"),
        &ImportOptions::new(MarkerModelConstants::from_model(&truth)),
    )
    .unwrap();
    let cal = calibrate_standing(&im, &truth, true).unwrap();
    let mut calibrated = raw.clone();
    apply_standing(&mut calibrated, &cal);
    let worst = |t: &ImportedTrial| {
        t.postures
            .iter()
            .zip(&g.states)
            .flat_map(|(p, st)| [2, 3, 6].map(|j| (p.q[j] - st.q[j]).abs()))
            .fold(0.0, f64::max)
    };
    println!(
        "tilted pelvis markers: beta, spine, hip off by {:.4} rad without the static trial, \
         {:.2e} with",
        worst(&raw),
        worst(&calibrated)
    );
    assert!(worst(&raw) > 0.14);
    assert!(worst(&calibrated) < 1e-3, "{}", worst(&calibrated));
    // The error of `trial` (written as NAME.trc) used as the static trial.
    let refused = |trial: &Generated, name: &str| {
        let m = markers(&truth, trial, &lab, EXACT, false, 5);
        let path = write(&m, Layout::Trc, name);
        let im = import_trial(
            &path,
            &ImportOptions::new(MarkerModelConstants::from_model(&truth)),
        )
        .unwrap();
        calibrate_standing(&im, &truth, false)
            .unwrap_err()
            .to_string()
    };
    // A trial that moves is not a static trial.
    let e = refused(&generate(&truth, RATE, 1, BOX_KG, 5), "not-standing");
    assert!(
        e.contains("not-standing.trc") && e.contains("moves by"),
        "{e}"
    );
    // Nor is a glimpse of standing: 0.2 s passes the stillness check without showing it.
    let e = refused(&generate_standing(&truth, RATE, 0.2), "short-standing");
    assert!(
        e.contains("short-standing.trc") && e.contains("static trial") && e.contains("0.5 s"),
        "{e}"
    );
}

/// `--static FILE` on the command line: `posture from-markers` writes the static trial's
/// segment lengths into the task (the subject's own, with markers on the joint centres) and
/// says where they came from; `analyze` builds its model from them, with the stature
/// estimated from the standing trial when not given.
#[test]
fn static_trial_on_the_command_line() {
    let (_, truth) = odd_subject();
    let lab = Lab::z_up(20.0);
    let standing = markers(
        &truth,
        &generate_standing(&truth, RATE, 3.0),
        &lab,
        EXACT,
        false,
        8,
    );
    let standing = write(&standing, Layout::Trc, "cli-standing");
    let g = generate(&truth, RATE, 1, BOX_KG, 8);
    let take = write(
        &markers(&truth, &g, &lab, EXACT, true, 8),
        Layout::Trc,
        "cli-take",
    );
    let task = std::env::temp_dir().join(format!("dynlift-static-{}.toml", std::process::id()));
    let run = |args: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, out, err) = run(&[
        "posture",
        "from-markers",
        take.to_str().unwrap(),
        "--static",
        standing.to_str().unwrap(),
        "--events",
        "auto",
        "--stature",
        "1.78",
        "--mass",
        "75",
        "--box-weight",
        "100",
        "--no-check",
        "--task-out",
        task.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("from the static trial"), "{out}");
    let text = std::fs::read_to_string(&task).unwrap();
    assert!(text.contains("static trial"), "{text}");
    for (key, v) in [
        ("spine_length_m", 0.56),
        ("upper_arm_length_m", 0.30),
        ("thigh_length_m", 0.48),
        ("shank_length_m", 0.40),
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("{key} missing:\n{text}"));
        let x: f64 = line.split('=').nth(1).unwrap().trim().parse().unwrap();
        assert!((x - v).abs() < 1e-4, "{line}");
    }
    let (code, out, err) = run(&[
        "analyze",
        take.to_str().unwrap(),
        "--static",
        standing.to_str().unwrap(),
        "--mass",
        "75",
        "--box-weight",
        "100",
        "--json",
    ]);
    assert_eq!(code, 0, "{out}\n{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stature_source"], "estimated from the static trial");
    assert!(
        v["static_trial"]
            .as_str()
            .unwrap()
            .ends_with("cli-standing.trc"),
        "{}",
        v["static_trial"]
    );
    // The stature whose hip height matches the standing leg (the subject's lengths are not
    // the stature-based ones, so it is not 1.78 m).
    let stature = v["stature_m"].as_f64().unwrap();
    assert!((1.2..=2.3).contains(&stature), "{stature}");
    // A static trial that moves: exit 2 naming it.
    let (code, _, err) = run(&[
        "analyze",
        take.to_str().unwrap(),
        "--static",
        take.to_str().unwrap(),
        "--mass",
        "75",
        "--box-weight",
        "100",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("cli-take.trc") && err.contains("moves by"),
        "{err}"
    );
}

/// The three plate forms agree: the same generated samples as Motive's force-plate CSV and as
/// a plain CSV (time, fx, fy, fz, cop_x, cop_y, cop_z) read as the same forces and CoPs; a
/// Motive plate file with one mocap frame's rows missing keeps its length, leaves those
/// samples missing (NaN) and says so.
#[test]
fn plate_forms_agree_and_missing_frames_are_said() {
    use dynlift::capture::plates::{read_motive_plate_csv, read_plain_plate_csv};
    let model = model();
    let g = generate(&model, RATE, 1, BOX_KG, 3);
    let lab = Lab::y_up(20.0);
    let samples = plate_samples(&model, &g, &lab, 10);
    let motive = write_motive_plate_csv(&samples, 10, &lab);
    let (m, _) = read_motive_plate_csv(&motive, "plate.csv").unwrap();
    let mut plain = String::from("time_s,fx_n,fy_n,fz_n,cop_x_m,cop_y_m,cop_z_m\n");
    for (t, f, c) in &samples {
        plain += &format!(
            "{t},{},{},{},{},{},{}\n",
            f[0], f[1], f[2], c[0], c[1], c[2]
        );
    }
    let p = read_plain_plate_csv(&plain, "plain.csv").unwrap();
    // Motive's reader gives whole mocap frames (the last one's nine later samples missing).
    assert_eq!(p.force_n.len(), samples.len());
    assert!(m.force_n.len() >= samples.len() && m.force_n.len() < samples.len() + 10);
    assert!(
        (p.rate_hz - m.rate_hz).abs() < 1e-6,
        "{} {}",
        p.rate_hz,
        m.rate_hz
    );
    for i in (0..p.force_n.len()).step_by(97) {
        for a in 0..3 {
            assert!(
                (p.force_n[i][a] - m.force_n[i][a]).abs() < 1e-6,
                "sample {i}"
            );
            assert!((p.cop_m[i][a] - m.cop_m[i][a]).abs() < 1e-6, "sample {i}");
        }
    }
    // Mocap frame 20's ten rows removed.
    let cut: String = motive
        .lines()
        .filter(|l| !l.starts_with("20,"))
        .map(|l| format!("{l}\n"))
        .collect();
    let (c, warnings) = read_motive_plate_csv(&cut, "cut.csv").unwrap();
    assert_eq!(c.force_n.len(), m.force_n.len());
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("1 mocap frames have no plate rows")),
        "{warnings:?}"
    );
    let nan = |s: &ForcePlateSeries| s.force_n.iter().filter(|f| f[2].is_nan()).count();
    assert_eq!(nan(&c), nan(&m) + 10);
    assert!(c.force_n[200][2].is_nan() && !c.force_n[199][2].is_nan());
}
