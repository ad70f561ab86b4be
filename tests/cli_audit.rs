//! Findings of the hostile- and untuned-input audit of the CLI (session 13, helper acli), each
//! as the command that showed it: an output path that is a device, pipe or socket (the atomic
//! rename replaced it), an output directory under a file or behind a dangling link, a report
//! of a task with no feasible percentile (exit 1 instead of 3), `niosh` of a valid task whose
//! hands are behind the ankle (an internal field, no file), invented zeros for unreadable
//! study tasks, messages that named the wrong flag or value, and a task or database file that
//! never ends (`/dev/zero`) or is too large.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{bin, run, stderr, stdout};

fn scratch(name: &str) -> PathBuf {
    common::scratch("audit", name)
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run dynlift")
}

/// A light lift without postures: its percentile search takes a fraction of a second.
fn light_task(name: &str, hand_start_z_m: f64, duration_s: f64) -> String {
    format!(
        "name = \"{name}\"\n[subject]\nstature_m = 1.75\nmass_kg = 75\n[box]\nweight_n = 100\n\
         [lift]\nduration_s = {duration_s}\nhand_start = {{ z_m = {hand_start_z_m}, y_m = 0.30 }}\n\
         hand_end = {{ z_m = 0.35, y_m = 0.90 }}\n"
    )
}

fn write_task(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[cfg(unix)]
#[test]
fn an_output_file_that_is_a_socket_or_pipe_is_refused_and_kept() {
    use std::os::unix::fs::FileTypeExt as _;
    // `report --out /dev/null` (or /dev/full) as root renamed the report over the device; a
    // socket stands in for it here.
    let d = scratch("special");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    let sock = d.join("r.html");
    let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let o = run(&["report", s(&task), "--out", s(&sock)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("r.html") && err.contains("not a regular file"),
        "{err}"
    );
    assert!(
        std::fs::symlink_metadata(&sock)
            .unwrap()
            .file_type()
            .is_socket(),
        "the socket was replaced"
    );
}

#[test]
fn an_output_directory_under_a_file_or_a_dangling_link_is_named() {
    let d = scratch("outdir");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    let file = d.join("afile");
    std::fs::write(&file, "x").unwrap();
    // Was "afile/sub: Not a directory (os error 20)". Still exit 1, an output failure, as
    // tests/report.rs (unwritable_directory_is_an_io_error) expects.
    let o = run(&[
        "percentile",
        s(&task),
        "--no-per-joint",
        "--out",
        s(&file.join("sub")),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("its parent") && err.contains("afile is a file, not a directory"),
        "{err}"
    );
    // Was exit 1, "File exists (os error 17)".
    #[cfg(unix)]
    {
        let link = d.join("link");
        std::os::unix::fs::symlink(d.join("missing"), &link).unwrap();
        let o = run(&["percentile", s(&task), "--no-per-joint", "--out", s(&link)]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("symbolic link to a missing target"), "{err}");
    }
}

#[test]
fn a_report_of_a_task_without_a_feasible_percentile_exits_3() {
    // A 0.3 s lift of 100 N: no z up to 5 makes it feasible. Was exit 1 (an internal failure).
    let d = scratch("report3");
    let task = write_task(&d, "fast", &light_task("fast", 0.40, 0.3));
    let o = run_in(&d, &["report", s(&task)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("fast.toml") && err.contains("no report written"),
        "{err}"
    );
    assert!(!d.join("fast-report.html").exists());
}

#[test]
fn niosh_of_hands_behind_the_ankle_names_the_file_and_the_field() {
    // A valid task (z_m down to −1 m); the equation was refused as
    // "NIOSH lifting equation: origin.horizontal_cm: -20 cm is not allowed".
    let d = scratch("niosh");
    let task = write_task(&d, "behind", &light_task("behind", -0.2, 1.0));
    let o = run(&["niosh", s(&task)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("behind.toml")
            && err.contains("lift.hand_start.z_m")
            && err.contains("-0.2 m")
            && err.contains("z_m ≥ 0"),
        "{err}"
    );
    // The API names the task.
    let t = dynlift::lifting::Task::from_file(&task).unwrap();
    let e = dynlift::api::niosh(&dynlift::api::NioshRequest {
        task: t,
        frequency_lifts_per_min: None,
        work_duration_h: None,
        coupling: None,
    })
    .unwrap_err();
    assert!(e.is_input(), "{e}");
    assert!(
        e.to_string()
            .starts_with("task behind: lift.hand_start.z_m"),
        "{e}"
    );
}

#[test]
fn study_rows_of_unreadable_task_files_invent_no_inputs() {
    // The table showed "0.00 0.00 0.000 …" and results.csv "0,0,0,0,0,0" for a task file
    // that could not be parsed: a 0 N box lifted in 0 s.
    let d = scratch("studyrows");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    write_task(&tasks, "good", &light_task("good", 0.40, 1.0));
    std::fs::write(tasks.join("broken.toml"), "not toml = = =").unwrap();
    let out = d.join("out");
    let o = run(&["study", s(&tasks), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let table = stdout(&o);
    let row = table
        .lines()
        .find(|l| l.starts_with("broken"))
        .unwrap_or_else(|| panic!("{table}"));
    assert!(!row.contains("0.00"), "{row}");
    assert!(row.contains('—'), "{row}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let broken = csv.lines().find(|l| l.starts_with("broken,")).unwrap();
    assert!(broken.starts_with("broken,,,,,,,error,"), "{broken}");
    let good = csv.lines().find(|l| l.starts_with("good,")).unwrap();
    assert!(
        good.starts_with("good,100,1,0.4,0.3,0.35,0.9,found,"),
        "{good}"
    );
}

#[test]
fn max_weight_capable_errors_name_the_share_given() {
    // `--capable 0` said "capable: 100 % is not strictly between 0 and 100 %".
    let d = scratch("capable");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    for (c, said) in [("0", "0 %"), ("100", "100 %"), ("99.9", "99.9 %")] {
        let o = run(&["max-weight", s(&task), "--capable", c]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("--capable: capable: {said}"))
                && err.contains("allowed 0.00003–99.865 %"),
            "{c}: {err}"
        );
    }
}

#[test]
fn unitless_ranges_read_without_stray_spaces() {
    let d = scratch("unitless");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    let o = run(&["predict", s(&task), "--z", "6"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--z: z: 6 is outside the allowed range -3–5\n"),
        "{err:?}"
    );
}

#[test]
fn strength_show_at_refuses_a_quantity_given_twice() {
    // `q=0,…,q=1` and `q_deg=90,q=1` silently used the last angle.
    for at in [
        "joint=knee,q=0,v=0,q=1",
        "joint=knee,q_deg=90,q=1",
        "joint=knee,joint=hip,q=0",
    ] {
        let o = run(&["strength", "show", "--at", at]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{at}: {err}");
        assert!(err.contains("given twice"), "{at}: {err}");
    }
}

#[test]
fn strength_conversions_print_extreme_numbers_compactly() {
    let o = run(&["strength", "percentile", "1e308"]);
    assert_eq!(o.status.code(), Some(0));
    let out = stdout(&o);
    assert!(out.starts_with("z = 1e308 "), "{out}");
    assert!(out.len() < 100, "{out}");
    let o = run(&["strength", "z", "1e-300"]);
    let out = stdout(&o);
    assert!(out.starts_with("percentile 1e-300 % "), "{out}");
}

fn fit_csv(bom: bool) -> String {
    let mut t = String::from(if bom { "\u{feff}" } else { "" });
    t.push_str("angle_deg,velocity_deg_s,torque_nm\n");
    for a in (0..100).step_by(20) {
        for v in (-200..=200).step_by(100) {
            let torque = 150.0 + 50.0 * (a as f64 / 50.0).sin() - 0.2 * v as f64;
            t.push_str(&format!("{a},{v},{torque}\n"));
        }
    }
    t
}

#[test]
fn strength_fit_names_the_flag_at_fault_and_reads_a_byte_order_mark() {
    let d = scratch("fit");
    let data = d.join("data.csv");
    std::fs::write(&data, fit_csv(false)).unwrap();
    let out = d.join("db.toml");
    let fit = |extra: &[&str], data: &Path| {
        let mut a = vec![
            "strength",
            "fit",
            "--data",
            s(data),
            "--joint",
            "knee",
            "--direction",
            "extension",
            "--out",
            s(&out),
        ];
        a.extend_from_slice(extra);
        run(&a)
    };
    // --cv NaN failed on the written TOML ("cv = NaN … invalid float"), 0 and 9 on
    // "default-male: surface[9] (knee extension).cv".
    for cv in ["nan", "0", "9", "1"] {
        let o = fit(&["--cv", cv], &data);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cv}: {err}");
        assert!(
            err.contains("--cv: cv:") && err.contains("0 < CV < 1"),
            "{cv}: {err}"
        );
    }
    // --base was reported as "--db: db:".
    let o = fit(&["--cv", "0.2", "--base", "nope"], &data);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--base: base: \"nope\""), "{err}");
    // A spreadsheet's byte-order mark: the same database as without it.
    let o = fit(&["--cv", "0.2"], &data);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let plain = std::fs::read_to_string(&out).unwrap();
    let bom = d.join("bom.csv");
    std::fs::write(&bom, fit_csv(true)).unwrap();
    let o = fit(&["--cv", "0.2"], &bom);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let with_bom = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        plain.replace("bom.csv", "data.csv"),
        with_bom.replace("bom.csv", "data.csv")
    );
}

#[test]
fn export_of_a_file_or_a_study_directory_says_what_it_was_given() {
    // Was "t.toml/summary.json: Not a directory (os error 20)".
    let d = scratch("export");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    let o = run(&["export", "opensim", s(&task)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("t.toml: result directory: is a file, not a directory"),
        "{err}"
    );
    let study = d.join("study");
    std::fs::create_dir_all(&study).unwrap();
    std::fs::write(study.join("results.json"), "[]").unwrap();
    let o = run(&["export", "opensim", s(&study)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is a study's output directory"), "{err}");
}

#[test]
fn feasible_at_a_raised_lower_bound_is_not_practically_everyone() {
    // `--z-low 4.99` said "feasible already at the search's lower bound z = 4.99 (100.00th
    // percentile): practically everyone can do it": z* ≤ 4.99 says only that at least the
    // share above that percentile can.
    let d = scratch("zlow");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    let o = run(&[
        "percentile",
        s(&task),
        "--no-per-joint",
        "--z-low",
        "-1.5",
        "--z-high",
        "-1.4",
    ]);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(!out.contains("practically everyone"), "{out}");
    assert!(
        out.contains("(6.68th percentile): at least 93.3 % of the population can do it"),
        "{out}"
    );
}

#[test]
fn a_study_task_named_like_the_study_own_files_is_refused_before_solving() {
    // A task named "results.json" was solved (its directory out/results.json made), then the
    // study failed writing results.json: "path: is a directory; give a file name".
    let d = scratch("reserved");
    let tasks = d.join("tasks");
    std::fs::create_dir_all(&tasks).unwrap();
    write_task(&tasks, "good", &light_task("good", 0.40, 1.0));
    write_task(&tasks, "clash", &light_task("Results.JSON", 0.40, 1.0));
    let out = d.join("out");
    let o = run(&["study", s(&tasks), "--out", s(&out)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("clash.toml: name: \"Results.JSON\" is the name of a file the study writes"),
        "{err}"
    );
    assert!(!out.join("good").exists(), "solved before refusing");
    assert!(!out.join("Results.JSON").exists());
}

#[test]
fn a_task_or_database_that_never_ends_or_is_too_large_is_refused_at_its_size_limit() {
    // `percentile /dev/zero` read until memory ran out; a 5 MB file was read whole.
    if Path::new("/dev/zero").exists() {
        let o = run(&["percentile", "/dev/zero"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("/dev/zero: size: more than 4000000 bytes is larger than the task file limit of 4 MB"),
            "{}",
            stderr(&o)
        );
    }
    let d = scratch("size");
    let big = d.join("big.toml");
    std::fs::write(&big, "#".repeat(4_000_001)).unwrap();
    let o = run(&["percentile", big.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("size: 4000001 bytes is larger than the task file limit of 4 MB"),
        "{}",
        stderr(&o)
    );
    // A task whose database is a device.
    if Path::new("/dev/zero").exists() {
        let task = d.join("task.toml");
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml"),
        )
        .unwrap();
        let text = text.replace("database = \"default-male\"", "database = \"/dev/zero\"");
        assert!(text.contains("/dev/zero"), "the example names its database");
        std::fs::write(&task, text).unwrap();
        let o = run(&["percentile", task.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("strength database limit of 16 MB"),
            "{}",
            stderr(&o)
        );
    }
}

// Findings of session 14's audits (helper harden), each as the input that showed it.

/// The example task with its `database = "default-male"` line replaced by `database`.
fn example_with_database(dir: &Path, database: &str) -> PathBuf {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml"))
            .unwrap();
    let text = text.replace(
        "database = \"default-male\"",
        &format!("database = {database:?}"),
    );
    assert!(text.contains(database), "the example names its database");
    write_task(dir, "task", &text)
}

#[test]
fn a_strength_database_that_is_a_directory_names_the_field_and_what_is_expected() {
    // `strength.database = "dbdir"` said only "/…/dbdir: Is a directory (os error 21)".
    let d = scratch("dbdir");
    std::fs::create_dir_all(d.join("dbdir")).unwrap();
    let task = example_with_database(&d, "dbdir");
    let o = run(&["percentile", s(&task)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("task example-s05: strength.database: ")
            && err.contains("dbdir is a directory; expected a strength database TOML file"),
        "{err}"
    );
    // The same directory given to a flag.
    let o = run(&["strength", "show", "--db", s(&d.join("dbdir"))]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "dbdir: strength database: is a directory; expected a strength database TOML file"
        ),
        "{err}"
    );
    // ... naming the flag it was given to.
    assert!(err.contains("--db: db: "), "{err}");
}

#[test]
fn an_empty_workforce_says_it_is_empty_and_gives_the_format() {
    // `capable --workforce ""` said "the fractions sum to -0; they must sum to 1".
    let d = scratch("workforce");
    let task = write_task(&d, "t", &light_task("t", 0.40, 1.0));
    for w in ["", " ", ",", " , "] {
        let o = run(&["capable", s(&task), "--workforce", w]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{w:?}: {err}");
        assert!(
            err.contains(&format!(
                "--workforce: workforce: {w:?} is empty; give POPULATION=FRACTION pairs"
            )) && err.contains("e.g. female=0.4,male=0.6")
                && !err.contains("-0"),
            "{w:?}: {err}"
        );
    }
}

#[test]
fn analyze_allows_the_box_weights_every_other_command_allows() {
    // `analyze --box-weight 1500` was accepted (0–2000 N) where a task, `posture predict`
    // and `inverse-dynamics` allow 0–1000 N (`lifting::task::MAX_BOX_WEIGHT_N`).
    let trc = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/markers/lift.trc");
    let o = run(&["analyze", s(&trc), "--mass", "80", "--box-weight", "1500"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("command line: --box-weight: 1500 N is outside the allowed range 0–1000 N"),
        "{err}"
    );
    let help = stdout(&run(&["analyze", "--help"]));
    assert!(help.contains("Box weight, N (0–1000)"), "{help}");
}

#[test]
fn measured_segment_masses_heavier_than_the_body_are_refused() {
    // Each mass lay in 0.05–150 kg, so `spine_mass_kg = 70, thigh_mass_kg = 30` passed for a
    // 75 kg body (a model of 100+ kg) and was solved.
    let d = scratch("segmass");
    let task = light_task("t", 0.40, 1.0).replace(
        "mass_kg = 75\n",
        "mass_kg = 75\n[subject.segments]\nspine_mass_kg = 70\nthigh_mass_kg = 30\n",
    );
    let task = write_task(&d, "t", &task);
    let o = run(&["predict", s(&task), "--z", "0"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("t.toml: [subject]: segments: the measured segment masses sum to 100 kg")
            && err.contains("spine_mass_kg = 70")
            && err.contains("thigh_mass_kg = 30")
            && err.contains("more than the body mass mass_kg = 75 kg"),
        "{err}"
    );
    // As much as the body weighs is accepted.
    let ok = light_task("t", 0.40, 1.0).replace(
        "mass_kg = 75\n",
        "mass_kg = 75\n[subject.segments]\nspine_mass_kg = 45\nthigh_mass_kg = 30\n",
    );
    let ok = write_task(&d, "ok", &ok);
    let o = run(&["niosh", s(&ok)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// A plain plate CSV over the fixture trial's 2.6 s at 1 kHz with every sample `fz` N.
fn constant_plate(dir: &Path, name: &str, fz: f64) -> PathBuf {
    let mut text = String::from("time,fx,fy,fz,cop_x,cop_y,cop_z\n");
    for i in 0..2700 {
        text.push_str(&format!("{},0,0,{fz},0.1,0.1,0\n", i as f64 / 1000.0));
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The fixture lift.trc with every frame its first: markers that never move.
fn flat_trial(dir: &Path) -> PathBuf {
    let trc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/markers/lift.trc"),
    )
    .unwrap();
    let lines: Vec<&str> = trc.lines().collect();
    let first: Vec<&str> = lines[6].split('\t').collect();
    let mut out: Vec<String> = lines[..6].iter().map(|l| l.to_string()).collect();
    for i in 0..131 {
        let mut row: Vec<String> = first.iter().map(|c| c.to_string()).collect();
        row[0] = (i + 1).to_string();
        row[1] = format!("{:.5}", i as f64 * 0.02);
        out.push(row.join("\t"));
    }
    let p = dir.join("flat.trc");
    std::fs::write(&p, out.join("\n") + "\n").unwrap();
    p
}

#[test]
fn analyze_says_why_a_plate_number_is_undefined_and_writes_no_nan() {
    // A constant plate force printed "r = NaN" (twice) and "lag +0.000 s"; a plate never
    // loaded during the lift printed NaN for every number.
    let d = scratch("nan");
    let trc = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/markers/lift.trc");
    let flat = flat_trial(&d);
    let constant = constant_plate(&d, "constant.csv", 1000.0);
    let unloaded = constant_plate(&d, "unloaded.csv", 0.0);
    let window = ["--window", "0.5..2.0"];
    for (trial, extra, plate, says) in [
        (
            &trc,
            &[][..],
            &constant,
            &[
                "r undefined: the measured force is constant; horizontal",
                "lag undefined (no shift has a correlation)",
            ][..],
        ),
        (
            &trc,
            &[][..],
            &unloaded,
            &["plates (0 frames): no frame of the lift has a loaded plate (vertical force > 0)"][..],
        ),
        (
            &flat,
            &window[..],
            &constant,
            &["r undefined: the measured and the model's force are constant"][..],
        ),
    ] {
        let mut args = vec![
            "analyze",
            s(trial),
            "--mass",
            "80",
            "--box-weight",
            "100",
            "--plates",
            s(plate),
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        let out = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        for said in says {
            assert!(out.contains(said), "{said}: {out}");
        }
        assert!(!out.contains("NaN") && !out.contains("inf"), "{out}");
        args.push("--json");
        let o = run(&args);
        let text = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let p = &v["repetitions"][0]["analysis"]["plates"];
        assert!(p["correlation_vertical"].is_null(), "{p}");
        assert!(p["correlation_horizontal"].is_null(), "{p}");
        assert!(p["lag_s"].is_null(), "{p}");
    }
    // A plate that varies keeps its numbers.
    let mut text = String::from("time,fx,fy,fz,cop_x,cop_y,cop_z\n");
    for i in 0..2700 {
        let t = i as f64 / 1000.0;
        text.push_str(&format!("{t},0,0,{},0.1,0.1,0\n", 800.0 + 100.0 * t));
    }
    let ramp = d.join("ramp.csv");
    std::fs::write(&ramp, text).unwrap();
    let o = run(&[
        "analyze",
        s(&trc),
        "--mass",
        "80",
        "--box-weight",
        "100",
        "--plates",
        s(&ramp),
    ]);
    let out = stdout(&o);
    assert!(out.contains("), r = ") && out.contains("; lag "), "{out}");
}
