//! Fuzzing every parser a user can feed (task TOML, strength database TOML, motion CSV,
//! dynamometer CSV, marker files: TRC, Motive CSV, C3D) with proptest, bounded so the whole file
//! runs in plain `cargo test --release` within seconds.
//!
//! Two kinds of input per parser: (a) arbitrary bytes / strings, (b) structure-aware mutations of
//! a valid file from the repository (numbers replaced by NaN / inf / huge / negative values, lines
//! deleted, duplicated or swapped, cells deleted, text truncated or garbage inserted; for C3D
//! bytes, words and floats overwritten). The property: the parser never panics, and returns
//! either `Ok` with every validated number finite (and in range where the format says so) or an
//! `Error::Input` that names the source. Failing inputs shrink to a minimal case; any that ever
//! crashed are kept in `tests/fixtures/fuzz/` and replayed by `regressions_stay_fixed`.

use dynlift::capture::{
    c3d::read_c3d, import_trial, motive::read_motive_csv, read_trial, trc::read_trc, ImportOptions,
    MarkerFormat, MarkerModelConstants, MarkerTrial,
};
use dynlift::dynamics::JointState;
use dynlift::files::motion_csv::{format_motion_csv, parse_motion_csv, MotionSamples};
use dynlift::lifting::Task;
use dynlift::model::{Model, SubjectSpec, NDOF};
use dynlift::strength::{read_fit_csv, BodySize, FitSample, StrengthDb, StrengthJoint};
use dynlift::Error;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::TestCaseError;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

const SRC: &str = "fuzz-input";
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn repo_text(rel: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(rel)).unwrap()
}

fn repo_bytes(rel: &str) -> Vec<u8> {
    std::fs::read(Path::new(ROOT).join(rel)).unwrap()
}

/// Run a parser; a panic or a non-input error (or one that does not name the source) fails the
/// case. Returns the value for `Ok`.
fn run<T>(
    what: &str,
    source: &str,
    f: impl FnOnce() -> dynlift::Result<T>,
) -> Result<Option<T>, TestCaseError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(TestCaseError::fail(format!("{what} panicked: {msg}")))
        }
        Ok(Ok(v)) => Ok(Some(v)),
        Ok(Err(Error::Input { source_name, .. })) if source_name.starts_with(source) => Ok(None),
        Ok(Err(e)) => Err(TestCaseError::fail(format!(
            "{what}: error is not an input error naming {source:?}: {e:?}"
        ))),
    }
}

/// Cases per property: `default` unless the environment sets `PROPTEST_CASES` (for longer runs,
/// e.g. `PROPTEST_CASES=20000 cargo test --release --test fuzz_parsers`).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

// ---------------------------------------------------------------------------------------------
// Mutations

/// Values a number in a valid file is replaced with.
const SPECIAL_NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "1e308",
    "-1e308",
    "1e999",
    "-1",
    "0",
    "-0",
    "1e-320",
    "99999999999999999999",
    "",
    "0x10",
    "1_0",
    "2.5e3",
    "-7.25",
    "4",
    "1.",
];

/// One edit of a text file.
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the `.0`-th number token by `SPECIAL_NUMBERS[.1]`.
    Number(Index, Index),
    /// Replace the `.0`-th number token by an arbitrary float.
    RandomNumber(Index, f64),
    DeleteLine(Index),
    DuplicateLine(Index),
    SwapLines(Index, Index),
    /// Delete one comma-, tab- or space-separated cell of a line.
    DeleteCell(Index, Index),
    Truncate(Index),
    Insert(Index, String),
}

fn edit_strategy() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::Number(a, b)),
        2 => (any::<Index>(), any::<f64>()).prop_map(|(a, v)| Edit::RandomNumber(a, v)),
        2 => any::<Index>().prop_map(Edit::DeleteLine),
        1 => any::<Index>().prop_map(Edit::DuplicateLine),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::DeleteCell(a, b)),
        1 => any::<Index>().prop_map(Edit::Truncate),
        1 => (any::<Index>(), "[\\[\\]{}=,\t\" a-z0-9.#\n-]{0,12}").prop_map(|(a, s)| Edit::Insert(a, s)),
    ]
}

/// Byte spans of number-like tokens (a run of digits, sign, '.', 'e' containing a digit).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let is_num = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'-' | b'+' | b'e' | b'E');
        if is_num(b[i]) && (i == 0 || !b[i - 1].is_ascii_alphabetic()) {
            let start = i;
            while i < b.len() && is_num(b[i]) {
                i += 1;
            }
            if b[start..i].iter().any(u8::is_ascii_digit) {
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply_edit(text: &str, edit: &Edit) -> String {
    let lines: Vec<&str> = text.split('\n').collect();
    let mut owned: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    match edit {
        Edit::Number(at, _) | Edit::RandomNumber(at, _) if !number_spans(text).is_empty() => {
            let spans = number_spans(text);
            let (s, e) = spans[at.index(spans.len())];
            let value = match edit {
                Edit::Number(_, v) => SPECIAL_NUMBERS[v.index(SPECIAL_NUMBERS.len())].to_string(),
                Edit::RandomNumber(_, x) => format!("{x:?}"),
                _ => unreachable!(),
            };
            format!("{}{}{}", &text[..s], value, &text[e..])
        }
        Edit::Number(..) | Edit::RandomNumber(..) => text.to_string(),
        Edit::DeleteLine(at) => {
            owned.remove(at.index(owned.len()));
            owned.join("\n")
        }
        Edit::DuplicateLine(at) => {
            let i = at.index(owned.len());
            let l = owned[i].clone();
            owned.insert(i, l);
            owned.join("\n")
        }
        Edit::SwapLines(a, b) => {
            let (i, j) = (a.index(owned.len()), b.index(owned.len()));
            owned.swap(i, j);
            owned.join("\n")
        }
        Edit::DeleteCell(at, cell) => {
            let i = at.index(owned.len());
            let sep = if owned[i].contains('\t') {
                '\t'
            } else if owned[i].contains(',') {
                ','
            } else {
                ' '
            };
            let mut cells: Vec<&str> = owned[i].split(sep).collect();
            cells.remove(cell.index(cells.len()));
            owned[i] = cells.join(&sep.to_string());
            owned.join("\n")
        }
        Edit::Truncate(at) => {
            let i = floor_char_boundary(text, at.index(text.len() + 1));
            text[..i].to_string()
        }
        Edit::Insert(at, s) => {
            let i = floor_char_boundary(text, at.index(text.len() + 1));
            format!("{}{}{}", &text[..i], s, &text[i..])
        }
    }
}

fn mutate(text: &str, edits: &[Edit]) -> String {
    edits
        .iter()
        .fold(text.to_string(), |t, e| apply_edit(&t, e))
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit_strategy(), 1..5)
}

/// One edit of a binary (C3D) file.
#[derive(Clone, Debug)]
enum ByteEdit {
    /// Overwrite a byte in the first 2 KiB (header and parameters) or anywhere.
    Byte(Index, bool, u8),
    /// Overwrite a 16-bit word (little-endian) in the first 2 KiB.
    Word(Index, i16),
    /// Overwrite an f32 anywhere with NaN / inf / huge / negative.
    Float(Index, Index),
    Truncate(Index),
}

fn byte_edit_strategy() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        3 => (any::<Index>(), any::<bool>(), any::<u8>()).prop_map(|(a, h, v)| ByteEdit::Byte(a, h, v)),
        3 => (any::<Index>(), any::<i16>()).prop_map(|(a, v)| ByteEdit::Word(a, v)),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(a, v)| ByteEdit::Float(a, v)),
        1 => any::<Index>().prop_map(ByteEdit::Truncate),
    ]
}

fn apply_byte_edit(bytes: &mut Vec<u8>, edit: &ByteEdit) {
    let head = bytes.len().min(2048);
    match edit {
        ByteEdit::Byte(at, in_head, v) if !bytes.is_empty() => {
            let i = at.index(if *in_head { head } else { bytes.len() });
            bytes[i] = *v;
        }
        ByteEdit::Word(at, v) if head >= 2 => {
            let i = at.index(head / 2) * 2;
            bytes[i..i + 2].copy_from_slice(&v.to_le_bytes());
        }
        ByteEdit::Float(at, v) if bytes.len() >= 4 => {
            let specials = [
                f32::NAN,
                f32::INFINITY,
                -f32::INFINITY,
                f32::MAX,
                -1.0,
                0.0,
                1e30,
            ];
            let i = at.index(bytes.len() / 4) * 4;
            bytes[i..i + 4].copy_from_slice(&specials[v.index(specials.len())].to_le_bytes());
        }
        ByteEdit::Truncate(at) => {
            let n = at.index(bytes.len() + 1);
            bytes.truncate(n);
        }
        _ => {}
    }
}

// ---------------------------------------------------------------------------------------------
// Checks of Ok results

fn finite(what: &str, v: f64) -> Result<(), TestCaseError> {
    prop_assert!(v.is_finite(), "{what} = {v} is not finite");
    Ok(())
}

fn check_task(task: &Task) -> Result<(), TestCaseError> {
    let s = &task.subject;
    finite("stature", s.stature_m)?;
    finite("mass", s.mass_kg)?;
    let seg = &s.segments;
    let masses = [
        seg.spine_mass_kg,
        seg.upper_arm_mass_kg,
        seg.forearm_mass_kg,
        seg.thigh_mass_kg,
        seg.shank_mass_kg,
        seg.foot_mass_kg,
    ];
    let lengths = [
        seg.spine_length_m,
        seg.upper_arm_length_m,
        seg.forearm_length_m,
        seg.thigh_length_m,
        seg.shank_length_m,
        seg.foot_length_m,
        seg.ankle_height_m,
    ];
    for v in lengths.into_iter().chain(masses).flatten() {
        prop_assert!(v.is_finite() && v > 0.0, "segment value {v}");
    }
    let measured_kg: f64 = masses.into_iter().flatten().sum();
    prop_assert!(
        measured_kg <= s.mass_kg,
        "segment masses summing to {measured_kg} kg accepted for a {} kg body",
        s.mass_kg
    );
    finite("box weight", task.box_.weight_n)?;
    prop_assert!(task.box_.weight_n >= 0.0);
    finite("box depth", task.box_.depth_m)?;
    prop_assert!(task.lift.duration_s > 0.0 && task.lift.duration_s.is_finite());
    for h in [task.lift.hand_start, task.lift.hand_end] {
        finite("hand z", h.z_m)?;
        finite("hand y", h.y_m)?;
    }
    prop_assert!(task.postures.tolerance_rad > 0.0 && task.postures.tolerance_rad.is_finite());
    for p in [&task.postures.start, &task.postures.mid, &task.postures.end] {
        for a in p.angles_rad().into_iter().flatten() {
            finite("posture angle", a)?;
        }
    }
    let o = &task.optimisation;
    prop_assert!(o.max_time_s > 0.0 && o.max_time_s.is_finite());
    prop_assert!(
        (0.0..=0.05).contains(&o.contact_tolerance_m),
        "contact_tolerance_m {} accepted (allowed 0–0.05 m)",
        o.contact_tolerance_m
    );
    let model = Model::new(&task.subject)
        .map_err(|e| TestCaseError::fail(format!("validated subject, no model: {e}")))?;
    for dof in dynlift::lifting::task::POSTURE_JOINTS {
        let (lo, hi) = model.joint_limits[dof.index()];
        prop_assert!(
            lo.is_finite() && hi.is_finite() && lo < hi,
            "{dof:?} limits {lo} {hi}"
        );
    }
    Ok(())
}

fn check_strength_db(db: &StrengthDb) -> Result<(), TestCaseError> {
    for e in db.entries() {
        prop_assert!(e.cv > 0.0 && e.cv < 1.0);
        for r in [e.angle_range_rad, e.velocity_range_rad_s] {
            prop_assert!(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]);
        }
    }
    // Limits are finite with the right signs everywhere (clamped outside the valid ranges).
    for body in [
        BodySize {
            mass_kg: 75.0,
            stature_m: 1.75,
        },
        BodySize {
            mass_kg: 45.0,
            stature_m: 1.5,
        },
    ] {
        for joint in StrengthJoint::ALL {
            let e = db.entry(joint, true);
            let [a0, a1] = e.angle_range_rad;
            let [w0, w1] = e.velocity_range_rad_s;
            for i in 0..=8 {
                for k in 0..=8 {
                    let q = a0 + (a1 - a0) * (i as f64 / 8.0);
                    let w = w0 + (w1 - w0) * (k as f64 / 8.0);
                    for (q, w) in [(q, w), (q, -w)] {
                        for z in [-2.0, 0.0, 2.0] {
                            let l = db.limits(joint, &body, q, w, z);
                            prop_assert!(
                                l.upper.is_finite() && l.lower.is_finite(),
                                "{joint:?} limits {l:?} at q {q} w {w} z {z}"
                            );
                            prop_assert!(l.upper >= 0.0 && l.lower <= 0.0, "{l:?}");
                        }
                    }
                }
            }
        }
    }
    // What the writer writes, the reader reads back the same.
    let text = db.to_toml_string();
    let back = StrengthDb::from_toml_str(&text, &db.source_name)
        .map_err(|e| TestCaseError::fail(format!("re-reading the written database: {e}")))?;
    prop_assert_eq!(&back, db);
    Ok(())
}

fn check_motion(m: &MotionSamples) -> Result<(), TestCaseError> {
    prop_assert_eq!(m.time_s.len(), m.states.len());
    for w in m.time_s.windows(2) {
        prop_assert!(w[1] > w[0]);
    }
    for (t, s) in m.time_s.iter().zip(&m.states) {
        finite("time", *t)?;
        for i in 0..NDOF {
            prop_assert!(
                s.q[i].is_finite() && s.qd[i].is_finite() && s.qdd[i].is_finite(),
                "non-finite state at t = {t}: q {:?} qd {:?} qdd {:?}",
                s.q,
                s.qd,
                s.qdd
            );
        }
    }
    Ok(())
}

fn check_fit_rows(rows: &[FitSample]) -> Result<(), TestCaseError> {
    for r in rows {
        finite("angle", r.angle_rad)?;
        finite("velocity", r.velocity_rad_s)?;
        prop_assert!(r.torque_nm.is_finite() && r.torque_nm >= 0.0, "{r:?}");
        if let Some(sd) = r.sd_nm {
            prop_assert!(sd.is_finite() && sd >= 0.0, "{r:?}");
        }
    }
    Ok(())
}

/// A reader's raw trial: coordinates finite or NaN (missing), never infinite.
fn check_raw_trial(t: &MarkerTrial) -> Result<(), TestCaseError> {
    for (name, track) in &t.markers {
        prop_assert_eq!(track.len(), t.times_s.len(), "marker {}", name);
        for p in track {
            prop_assert!(
                p.iter().all(|c| c.is_finite()) || p.iter().all(|c| c.is_nan()),
                "marker {name}: {p:?}"
            );
        }
    }
    Ok(())
}

/// A trial after `read_trial` (validated, in metres).
fn check_read_trial(t: &MarkerTrial) -> Result<(), TestCaseError> {
    check_raw_trial(t)?;
    prop_assert!(
        t.rate_hz.is_finite() && t.rate_hz > 0.0,
        "rate {}",
        t.rate_hz
    );
    prop_assert!(!t.times_s.is_empty());
    for w in t.times_s.windows(2) {
        prop_assert!(w[0].is_finite() && w[1].is_finite() && w[1] > w[0], "{w:?}");
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Inputs

fn valid_motion_csv() -> String {
    let t: Vec<f64> = (0..8).map(|i| 0.1 * i as f64).collect();
    let states: Vec<JointState<f64>> = t
        .iter()
        .map(|&t| JointState {
            q: std::array::from_fn(|i| (0.3 * i as f64 + 1.0) * t.sin()),
            qd: std::array::from_fn(|i| (0.3 * i as f64 + 1.0) * t.cos()),
            qdd: std::array::from_fn(|i| -(0.3 * i as f64 + 1.0) * t.sin()),
        })
        .collect();
    format_motion_csv(&t, &states)
}

/// The same motion, coordinates only (derivatives by spline).
fn valid_motion_csv_q_only() -> String {
    let full = valid_motion_csv();
    full.lines()
        .map(|l| l.split(',').take(1 + NDOF).collect::<Vec<_>>().join(","))
        .collect::<Vec<_>>()
        .join("\n")
}

fn valid_fit_csv() -> String {
    let mut s = String::from("# dynamometer rows\nangle_deg,velocity_deg_s,torque_nm,sd_nm\n");
    for a in [0, 30, 60, 90] {
        for v in [-60, 0, 60, 120, 180] {
            let tau = 150.0 + a as f64 * 0.4 - v as f64 * 0.2;
            s.push_str(&format!("{a},{v},{tau:.2},{:.2}\n", 0.25 * tau));
        }
    }
    s
}

/// The example task with every optional table and field written out (segments, postures,
/// optimisation), so mutations reach them.
fn task_with_every_table() -> String {
    let mut s = repo_text("examples/task.toml");
    s.push_str(
        // The example has start and end postures; a middle one completes the tables.
        "[postures.mid]\nspine_deg = 40.0\nknee_deg = 90.0\nhip_deg = -5.0\n\
         [optimisation]\nformulation = \"paper\"\ncontrol_points = 5\ngrid_points = 31\n\
         backend = \"sqp\"\nmax_iterations = 300\nmax_time_s = 30.0\ncontact_tolerance_m = 0.005\n",
    );
    s.replace(
        "sex = \"male\"\n",
        "sex = \"male\"\n[subject.segments]\nthigh_length_m = 0.45\nfoot_mass_kg = 2.5\nankle_height_m = 0.08\n",
    )
}

fn scratch_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn constants() -> MarkerModelConstants {
    MarkerModelConstants::from_model(&Model::new(&SubjectSpec::male(1.80, 80.0)).unwrap())
}

/// Write `bytes` to a scratch file with `ext`, read it as a marker trial and import it; both
/// must succeed or give an input error naming the file.
fn check_marker_file(bytes: &[u8], ext: &str, tag: &str) -> Result<(), TestCaseError> {
    let path = scratch_dir().join(format!("{tag}-{:?}.{ext}", std::thread::current().id()));
    std::fs::write(&path, bytes).unwrap();
    let source = path.display().to_string();
    if let Some((trial, _, _, _)) = run("read_trial", &source, || read_trial(&path, None, None))? {
        check_read_trial(&trial)?;
    }
    let options = ImportOptions::new(constants());
    if let Some(imported) = run("import_trial", &source, || import_trial(&path, &options))? {
        for p in &imported.postures {
            prop_assert!(
                p.q.iter().all(|v| v.is_finite()),
                "imported non-finite posture {:?}",
                p.q
            );
        }
        for w in imported.times_s.windows(2) {
            prop_assert!(w[1] > w[0]);
        }
    }
    Ok(())
}

fn text_parsers(text: &str) -> Result<(), TestCaseError> {
    if let Some(t) = run("Task::from_toml_str", SRC, || {
        Task::from_toml_str(text, SRC)
    })? {
        check_task(&t)?;
    }
    if let Some(db) = run("StrengthDb::from_toml_str", SRC, || {
        StrengthDb::from_toml_str(text, SRC)
    })? {
        check_strength_db(&db)?;
    }
    if let Some(m) = run("parse_motion_csv", SRC, || parse_motion_csv(text, SRC))? {
        check_motion(&m)?;
    }
    if let Some(rows) = run("read_fit_csv", SRC, || read_fit_csv(text, SRC))? {
        check_fit_rows(&rows)?;
    }
    if let Some((t, _)) = run("read_trc", SRC, || read_trc(text, SRC))? {
        check_raw_trial(&t)?;
    }
    if let Some((t, _)) = run("read_motive_csv", SRC, || read_motive_csv(text, SRC))? {
        check_raw_trial(&t)?;
    }
    Ok(())
}

/// On failure, keep the input in `target/fuzz-failures/<name>` (the last one written is the
/// shrunk, minimal one) so it can be added to `tests/fixtures/fuzz/`.
fn keep_failure(
    name: &str,
    input: &[u8],
    result: Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    if result.is_err() {
        let dir = Path::new(ROOT).join("target/fuzz-failures");
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(dir.join(name), input);
    }
    result
}

// ---------------------------------------------------------------------------------------------
// Properties

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(3000), max_shrink_iters: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// (a) Arbitrary strings and bytes into every text parser and the C3D reader.
    #[test]
    fn arbitrary_text_never_panics(text in "(?s).{0,300}") {
        keep_failure("arbitrary.txt", text.as_bytes(), text_parsers(&text))?;
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        keep_failure("arbitrary.bin", &bytes, (|| {
            text_parsers(&String::from_utf8_lossy(&bytes))?;
            run("read_c3d", SRC, || read_c3d(&bytes, SRC)).map(|_| ())
        })())?;
    }

    /// Text built from the formats' own vocabulary, so it gets past the first checks.
    #[test]
    fn vocabulary_soup_never_panics(words in prop::collection::vec(prop_oneof![
        Just("PathFileType\t4\n"), Just("Frame#\tTime\tA\t\t\tB\n"), Just("\tX1\tY1\tZ1\n"),
        Just("DataRate\tUnits\tNumMarkers\n"), Just("100\tmm\t2\n"), Just("1\t0.0\t1\t2\t3\n"),
        Just("Format Version,1.23,Length Units,Meters,Export Frame Rate,100\n"),
        Just(",Type,Marker,Marker,Marker\n"), Just(",Name,A,A,A\n"), Just(",,Position,Position,Position\n"),
        Just("Frame,Time,X,Y,Z\n"), Just("0,0.0,1,2,3\n"), Just("1,0.01,,,\n"),
        Just("time_s,z,y,beta,spine,shoulder,elbow,hip,knee,ankle,mtp\n"),
        Just("0,0,0,0,0,0,0,0,0,0,0\n"), Just("angle_rad,velocity_rad_s,torque_nm\n"),
        Just("0.1,0.2,30\n"), Just("[subject]\nstature_m = 1.8\nmass_kg = 80\n"),
        Just("[box]\nweight_n = 100\n"), Just("[lift]\nduration_s = 1\nhand_start = { z_m = 0.4, y_m = 0.1 }\nhand_end = { z_m = 0.4, y_m = 1 }\n"),
        Just("nan"), Just("inf"), Just(","), Just("\t"), Just("\n"), Just("-1e308"),
    ], 0..24)) {
        let text = words.concat();
        keep_failure("soup.txt", text.as_bytes(), text_parsers(&text))?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(3000), max_shrink_iters: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    /// (b) Mutations of valid task files.
    #[test]
    fn mutated_task_files(which in 0usize..3, e in edits()) {
        let base = [repo_text("examples/task.toml"), repo_text("data/studies/xiang2019/s05.toml"), task_with_every_table()];
        let text = mutate(&base[which], &e);
        keep_failure("task.toml", text.as_bytes(), (|| {
            if let Some(t) = run("Task::from_toml_str", SRC, || Task::from_toml_str(&text, SRC))? {
                check_task(&t)?;
            }
            Ok(())
        })())?;
    }

    /// (b) Mutations of the default strength database.
    #[test]
    fn mutated_strength_databases(e in edits()) {
        let text = mutate(&repo_text("data/strength/default-male.toml"), &e);
        keep_failure("strength.toml", text.as_bytes(), (|| {
            if let Some(db) = run("StrengthDb::from_toml_str", SRC, || StrengthDb::from_toml_str(&text, SRC))? {
                check_strength_db(&db)?;
            }
            Ok(())
        })())?;
    }

    /// (b) Mutations of motion CSV files (with and without derivative columns).
    #[test]
    fn mutated_motion_csv(full in any::<bool>(), e in edits()) {
        let base = if full { valid_motion_csv() } else { valid_motion_csv_q_only() };
        let text = mutate(&base, &e);
        keep_failure("motion.csv.txt", text.as_bytes(), (|| {
            if let Some(m) = run("parse_motion_csv", SRC, || parse_motion_csv(&text, SRC))? {
                check_motion(&m)?;
            }
            Ok(())
        })())?;
    }

    /// (b) Mutations of dynamometer CSV files.
    #[test]
    fn mutated_fit_csv(e in edits()) {
        let text = mutate(&valid_fit_csv(), &e);
        keep_failure("fit.csv.txt", text.as_bytes(), (|| {
            if let Some(rows) = run("read_fit_csv", SRC, || read_fit_csv(&text, SRC))? {
                check_fit_rows(&rows)?;
            }
            Ok(())
        })())?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(1000), max_shrink_iters: 500, failure_persistence: None, ..ProptestConfig::default() })]

    /// (b) Mutations of the marker fixtures, through the readers and the whole import.
    #[test]
    fn mutated_trc(e in edits()) {
        let text = mutate(&repo_text("tests/fixtures/markers/lift.trc"), &e);
        keep_failure("markers.trc", text.as_bytes(), (|| {
            if let Some((t, _)) = run("read_trc", SRC, || read_trc(&text, SRC))? {
                check_raw_trial(&t)?;
            }
            check_marker_file(text.as_bytes(), "trc", "trc")
        })())?;
    }

    #[test]
    fn mutated_motive_csv(e in edits()) {
        let text = mutate(&repo_text("tests/fixtures/markers/lift_motive.csv"), &e);
        keep_failure("markers.csv", text.as_bytes(), (|| {
            if let Some((t, _)) = run("read_motive_csv", SRC, || read_motive_csv(&text, SRC))? {
                check_raw_trial(&t)?;
            }
            check_marker_file(text.as_bytes(), "csv", "motive")
        })())?;
    }

    /// The fixture's header with random parameters (c3dio's parameter parser is where a
    /// corrupt file reaches unchecked offsets), then its data.
    #[test]
    fn c3d_with_random_parameters(params in prop::collection::vec(any::<u8>(), 4..1536), keep_data in any::<bool>()) {
        let fixture = repo_bytes("tests/fixtures/markers/lift.c3d");
        // Header and the parameter section's own 4-byte header (processor type) kept.
        let mut bytes = fixture[..516].to_vec();
        bytes.extend_from_slice(&params);
        if keep_data {
            bytes.resize(512 * (bytes.len().div_ceil(512)), 0);
            let data_start = 512 * (usize::from(fixture[0]) + 1);
            bytes.extend_from_slice(fixture.get(data_start..).unwrap_or(&[]));
        } else {
            bytes.resize(bytes.len().max(1024), 0);
        }
        keep_failure("params.c3d", &bytes, run("read_c3d", SRC, || read_c3d(&bytes, SRC)).map(|_| ()))?;
    }

    #[test]
    fn mutated_c3d(e in prop::collection::vec(byte_edit_strategy(), 1..6)) {
        let mut bytes = repo_bytes("tests/fixtures/markers/lift.c3d");
        for edit in &e {
            apply_byte_edit(&mut bytes, edit);
        }
        keep_failure("markers.c3d", &bytes, (|| {
            if let Some((t, _)) = run("read_c3d", SRC, || read_c3d(&bytes, SRC))? {
                check_raw_trial(&t)?;
            }
            check_marker_file(&bytes, "c3d", "c3d")
        })())?;
    }
}

/// Inputs that once crashed or lied (kept small, in `tests/fixtures/fuzz/`), replayed through
/// every parser of their kind.
#[test]
fn regressions_stay_fixed() {
    let dir = Path::new(ROOT).join("tests/fixtures/fuzz");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for entry in entries {
        let path = entry.unwrap().path();
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext == "md" {
            continue;
        }
        let bytes = std::fs::read(&path).unwrap();
        let result = (|| -> Result<(), TestCaseError> {
            text_parsers(&String::from_utf8_lossy(&bytes))?;
            run("read_c3d", SRC, || read_c3d(&bytes, SRC))?;
            if MarkerFormat::from_extension(&path).is_some() {
                check_marker_file(&bytes, ext, "regression")?;
            }
            Ok(())
        })();
        assert!(result.is_ok(), "{}: {result:?}", path.display());
    }
}

/// The unmutated bases are valid (else the mutation tests would only test the error paths).
#[test]
fn the_bases_are_valid() {
    Task::from_toml_str(&repo_text("examples/task.toml"), SRC).unwrap();
    Task::from_toml_str(&repo_text("data/studies/xiang2019/s05.toml"), SRC).unwrap();
    Task::from_toml_str(&task_with_every_table(), SRC).unwrap();
    StrengthDb::from_toml_str(&repo_text("data/strength/default-male.toml"), SRC).unwrap();
    parse_motion_csv(&valid_motion_csv(), SRC).unwrap();
    parse_motion_csv(&valid_motion_csv_q_only(), SRC).unwrap();
    read_fit_csv(&valid_fit_csv(), SRC).unwrap();
    let options = ImportOptions::new(constants());
    for f in ["lift.trc", "lift_motive.csv", "lift.c3d"] {
        let path = Path::new(ROOT).join("tests/fixtures/markers").join(f);
        import_trial(&path, &options).unwrap();
    }
}

/// A C3D file that makes `c3dio` panic is a plain input error from the binary: exit code 2,
/// one error line, no panic message on stderr.
#[test]
fn a_c3d_that_panics_the_reader_is_a_quiet_input_error() {
    let path = Path::new(ROOT).join("tests/fixtures/fuzz/c3d-reader-panics.c3d");
    let bytes = std::fs::read(&path).unwrap();
    let e = read_c3d(&bytes, "x.c3d").unwrap_err();
    // dynlift's own C3D reader (which replaced c3dio) sees this file as truncated.
    assert!(e.to_string().contains("truncated"), "{e}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args(["posture", "from-markers"])
        .arg(&path)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
}
