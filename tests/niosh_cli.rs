//! `dynlift niosh` end to end: the task's hand positions become H, V and D; the flags and the
//! task's `[niosh]` table set frequency, duration and coupling; multipliers at their bounds are
//! checked against values computed by hand from the equation's tables (Waters et al. 1993).

use std::path::PathBuf;

mod common;
use common::dynlift;

/// A task file with the given hand positions (m) and extra TOML appended.
fn task_file(
    name: &str,
    start: (f64, f64),
    end: (f64, f64),
    weight_n: f64,
    extra: &str,
) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dynlift-niosh-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "[subject]\nstature_m = 1.80\nmass_kg = 80.0\nsex = \"male\"\n\
             [box]\nweight_n = {weight_n}\n\
             [lift]\nduration_s = 1.4\nhand_start = {{ z_m = {}, y_m = {} }}\nhand_end = {{ z_m = {}, y_m = {} }}\n{extra}",
            start.0, start.1, end.0, end.1
        ),
    )
    .unwrap();
    path
}

fn json(args: &[&str]) -> serde_json::Value {
    let (code, out, err) = dynlift(args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn close(v: &serde_json::Value, want: f64) {
    let got = v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"));
    assert!((got - want).abs() < 1e-9, "got {got}, want {want}");
}

#[test]
fn ideal_origin_gives_the_load_constant() {
    // H = 25 cm (HM = 1), V = 75 cm (VM = 1), D = 25 cm (DM = 0.82 + 4.5/25 = 1), F ≤ 0.2/min
    // short (FM = 1), good coupling (CM = 1): RWL = LC = 23 kg at the origin.
    let w = 10.0 * dynlift::GRAVITY_M_S2;
    let t = task_file("ideal", (0.25, 0.75), (0.25, 1.00), w, "");
    let p = t.to_str().unwrap();
    let v = json(&[
        "niosh",
        p,
        "--frequency",
        "0.2",
        "--duration-h",
        "1",
        "--coupling",
        "good",
        "--json",
    ]);
    for m in ["hm", "vm", "dm", "am", "fm", "cm"] {
        close(&v["origin"][m], 1.0);
    }
    close(&v["origin"]["rwl_kg"], 23.0);
    close(&v["origin"]["lifting_index"], 10.0 / 23.0);
    // The destination differs only in V = 100 cm: VM = 1 − 0.003·25 = 0.925, so it governs.
    close(&v["destination"]["vm"], 0.925);
    close(&v["destination"]["rwl_kg"], 23.0 * 0.925);
    assert_eq!(v["governing"], "destination");
    close(&v["rwl_kg"], 23.0 * 0.925);
    close(&v["input"]["origin"]["horizontal_cm"], 25.0);
}

#[test]
fn flags_and_task_table_set_frequency_duration_coupling() {
    // Origin V = 40 cm < 75: FM at 4/min, ≤ 2 h = 0.72; poor coupling 0.90; H = 40 cm → 25/40;
    // VM = 1 − 0.003·35 = 0.895; D = 60 cm → 0.82 + 4.5/60 = 0.895.
    let t = task_file("flags", (0.40, 0.40), (0.40, 1.00), 100.0, "");
    let p = t.to_str().unwrap();
    let v = json(&[
        "niosh",
        p,
        "--frequency",
        "4",
        "--duration-h",
        "1.5",
        "--coupling",
        "poor",
        "--json",
    ]);
    let o = &v["origin"];
    close(&o["hm"], 25.0 / 40.0);
    close(&o["vm"], 0.895);
    close(&o["dm"], 0.895);
    close(&o["fm"], 0.72);
    close(&o["cm"], 0.90);
    close(&o["rwl_kg"], 23.0 * 0.625 * 0.895 * 0.895 * 0.72 * 0.90);
    assert_eq!(v["input"]["work_duration"], "moderate");
    // The same from the task's [niosh] table (long duration 8 h: FM(4/min) = 0.45; fair
    // coupling at V < 75 cm = 0.95, at V ≥ 75 cm = 1).
    let t = task_file(
        "table",
        (0.40, 0.40),
        (0.40, 1.00),
        100.0,
        "[niosh]\nfrequency_lifts_per_min = 4\nwork_duration = \"long\"\ncoupling = \"fair\"\n",
    );
    let v = json(&["niosh", t.to_str().unwrap(), "--json"]);
    close(&v["origin"]["fm"], 0.45);
    close(&v["origin"]["cm"], 0.95);
    close(&v["destination"]["cm"], 1.0);
    // Defaults without a table: 1 lift/min, short, fair → FM(V < 75) = 0.94.
    let t = task_file("defaults", (0.40, 0.40), (0.40, 1.00), 100.0, "");
    let v = json(&["niosh", t.to_str().unwrap(), "--json"]);
    close(&v["origin"]["fm"], 0.94);
    assert_eq!(v["input"]["coupling"], "fair");
}

#[test]
fn multipliers_beyond_their_bounds_make_rwl_zero() {
    // H = 64 cm > 63 → HM = 0; then RWL = 0 and LI = ∞, printed as null in JSON, ∞ in text.
    let t = task_file("far", (0.64, 0.80), (0.64, 1.00), 50.0, "");
    let p = t.to_str().unwrap();
    let v = json(&["niosh", p, "--json"]);
    close(&v["origin"]["hm"], 0.0);
    close(&v["rwl_kg"], 0.0);
    assert!(v["lifting_index"].is_null(), "{v}");
    let (code, out, err) = dynlift(&["niosh", p]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains('∞') && out.contains("governing"), "{out}");
    // More than 15 lifts/min: FM = 0 at both ends.
    let t = task_file("fast", (0.30, 0.80), (0.30, 1.00), 50.0, "");
    let v = json(&["niosh", t.to_str().unwrap(), "--frequency", "16", "--json"]);
    close(&v["origin"]["fm"], 0.0);
    close(&v["destination"]["fm"], 0.0);
}

#[test]
fn bad_flags_exit_2_naming_the_field() {
    let t = task_file("bad", (0.40, 0.40), (0.40, 1.00), 100.0, "");
    let p = t.to_str().unwrap();
    let (code, _, err) = dynlift(&["niosh", p, "--duration-h", "9"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("work_duration") && err.contains("8"), "{err}");
    let (code, _, err) = dynlift(&["niosh", p, "--frequency", "-1"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("frequency"), "{err}");
    let (code, _, err) = dynlift(&["niosh", p, "--coupling", "excellent"]);
    assert_eq!(code, 2, "{err}");
}
