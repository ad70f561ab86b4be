//! `dynlift strength …` end to end: outputs, files, exit codes.

mod common;
use common::dynlift;

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-strength-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn percentile_and_z() {
    let (code, out, _) = dynlift(&["strength", "percentile", "-0.25"]);
    assert_eq!(code, 0);
    assert!(out.contains("40.13 %"), "{out}");
    let (code, out, _) = dynlift(&["strength", "z", "80.51", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["z"].as_f64().unwrap() - 0.86).abs() < 1e-3);
    let (code, _, err) = dynlift(&["strength", "z", "100"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn show_json_and_at() {
    let (code, out, err) = dynlift(&[
        "strength",
        "show",
        "--json",
        "--percentile",
        "50",
        "--at",
        "joint=hip,q=0.5,v=-1.0",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["entries"].as_array().unwrap().len(), 12);
    let at = &v["at"][0];
    assert_eq!(at["upper_direction"], "extension");
    assert!(at["upper_nm"].as_f64().unwrap() > 0.0 && at["lower_nm"].as_f64().unwrap() < 0.0);
    let (code, _, err) = dynlift(&["strength", "show", "--at", "joint=neck,q=0"]);
    assert_eq!(code, 2);
    assert!(err.contains("neck"), "{err}");
}

#[test]
fn bad_database_file_exits_2_naming_file_and_field() {
    let good = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/strength/default-male.toml"
    ))
    .unwrap();
    let path = tmp("bad.toml");
    std::fs::write(&path, good.replacen("cv = 0.33", "cv = 1.5", 1)).unwrap();
    let (code, _, err) = dynlift(&["strength", "show", "--db", path.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.toml") && err.contains("cv"), "{err}");
}

#[test]
fn fit_writes_a_loadable_database_and_rejects_short_data() {
    // Synthetic knee-flexion dynamometer data from a known logistic surface.
    let c = [10.0, 60.0, 0.6, 0.5, 30.0, -0.4, 2.5, 40.0];
    let bell = |x: f64, a: f64, b: f64| {
        let e = (-(x - a) / b).exp();
        4.0 * e / (1.0 + e).powi(2)
    };
    let mut csv = String::from("angle_deg,velocity_rad_s,torque_nm,sd_nm\n");
    for i in 0..12 {
        for k in 0..9 {
            let q = (5.0 + 10.0 * i as f64).to_radians();
            let v = -4.0 + k as f64;
            let t = c[0]
                + c[1] * bell(q, c[2], c[3])
                + c[4] * bell(v, c[5], c[6])
                + c[7] * bell(q, c[2], c[3]) * bell(v, c[5], c[6]);
            csv.push_str(&format!("{},{v},{t},{}\n", q.to_degrees(), 0.2 * t));
        }
    }
    let data = tmp("dyno.csv");
    std::fs::write(&data, &csv).unwrap();
    let out = tmp("knee.toml");
    let (code, stdout, err) = dynlift(&[
        "strength",
        "fit",
        "--data",
        data.to_str().unwrap(),
        "--joint",
        "knee",
        "--direction",
        "positive",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("RMSE") && stdout.contains("R²"), "{stdout}");
    let db = dynlift::strength::StrengthDb::from_file(&out).unwrap();
    let e = db.entry(dynlift::strength::StrengthJoint::Knee, true);
    assert_eq!(e.direction.name(), "flexion");
    assert!((e.cv - 0.2).abs() < 1e-9);

    let short = tmp("short.csv");
    let few: String = csv.lines().take(8).map(|l| format!("{l}\n")).collect();
    std::fs::write(&short, few).unwrap();
    let (code, _, err) = dynlift(&[
        "strength",
        "fit",
        "--data",
        short.to_str().unwrap(),
        "--joint",
        "knee",
        "--direction",
        "positive",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("short.csv") && err.contains("rows"), "{err}");
    let (code, _, err) = dynlift(&[
        "strength",
        "fit",
        "--data",
        data.to_str().unwrap(),
        "--joint",
        "knee",
        "--direction",
        "plantarflexion",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
}

/// `strength fit` refuses data it would misread or lose: an `--out` that is the data file
/// (the data stay as they were), angles in degrees in a column named `angle_rad`, velocities
/// in °/s in `velocity_rad_s`, and rows whose torques are all 0. Each is exit code 2 naming
/// the file, the line and column or the flag, and the allowed range.
#[test]
fn fit_refuses_to_overwrite_its_data_and_data_in_the_wrong_unit() {
    let fit = |data: &std::path::Path, out: &std::path::Path| {
        dynlift(&[
            "strength",
            "fit",
            "--data",
            data.to_str().unwrap(),
            "--joint",
            "hip",
            "--direction",
            "extension",
            "--cv",
            "0.2",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let rows = |angle: f64, velocity: f64, torque: f64| -> String {
        let mut csv = String::from("angle_rad,velocity_rad_s,torque_nm\n");
        for i in 0..5 {
            for k in 0..4 {
                let (q, v) = (angle * (0.2 + 0.2 * i as f64), velocity * (k as f64 - 1.5));
                csv.push_str(&format!("{q},{v},{}\n", torque * (1.0 + 0.1 * i as f64)));
            }
        }
        csv
    };
    let out = tmp("fitted.toml");
    let data = tmp("own.csv");
    let good = rows(1.0, 1.0, 200.0);
    std::fs::write(&data, &good).unwrap();
    let (code, _, err) = fit(&data, &data);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--out") && err.contains("--data"), "{err}");
    assert_eq!(std::fs::read_to_string(&data).unwrap(), good);
    let (code, _, err) = fit(&data, &out);
    assert_eq!(code, 0, "{err}");

    for (name, csv, column, range) in [
        (
            "deg.csv",
            rows(60.0, 1.0, 200.0),
            "column angle_rad",
            "±2π rad",
        ),
        (
            "degs.csv",
            rows(1.0, 120.0, 200.0),
            "column velocity_rad_s",
            "±50 rad/s",
        ),
        (
            "zero.csv",
            rows(1.0, 1.0, 0.0),
            "column torque_nm",
            "at least one row",
        ),
    ] {
        let data = tmp(name);
        std::fs::write(&data, csv).unwrap();
        let (code, _, err) = fit(&data, &out);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(
            err.contains(name) && err.contains(column) && err.contains(range),
            "{name}: {err}"
        );
    }
}

/// `strength show --at` refuses an angle or velocity no joint has (most likely degrees given
/// for radians), naming the field and the range; without `v=` the velocity is 0.
#[test]
fn show_at_refuses_states_outside_the_ranges() {
    for (at, field, range) in [
        ("joint=hip,q=90,v=1", "flexion_angle_rad", "±2π rad"),
        (
            "joint=hip,q=0.5,v=1e308",
            "flexion_velocity_rad_s",
            "±50 rad/s",
        ),
        (
            "joint=knee,q_deg=30,v_deg_s=-9000",
            "flexion_velocity_rad_s",
            "±50 rad/s",
        ),
    ] {
        let (code, _, err) = dynlift(&["strength", "show", "--at", at]);
        assert_eq!(code, 2, "{at}: {err}");
        assert!(err.contains(field) && err.contains(range), "{at}: {err}");
    }
    let (code, out, err) = dynlift(&["strength", "show", "--json", "--at", "joint=hip,q=0.5"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["at"][0]["flexion_velocity_rad_s"], 0.0);
}

#[test]
fn plot_writes_svg_and_png() {
    if dynlift::report::strength_plot::find_system_font().is_none() {
        eprintln!("no system font: skipping");
        return;
    }
    let dir = tmp("plots");
    let (code, _, err) = dynlift(&[
        "strength",
        "plot",
        "--db",
        "static-male",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for ext in ["svg", "png"] {
        let f = dir.join(format!("hip_extension.{ext}"));
        assert!(
            std::fs::metadata(&f)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
            "{}",
            f.display()
        );
    }
}
