//! `dynlift report` without a browser: the HTML is self-contained, carries the same numbers as
//! `dynlift percentile` and `dynlift niosh` for the task, its animation data obeys the task's
//! hand positions, balance and momentum, user text is escaped, and a study report has every
//! subject. (tests/html_browser.rs renders it in Chromium.)

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
use common::dynlift;

fn tmp() -> PathBuf {
    let d = std::env::temp_dir().join(format!("dynlift-report-html-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml")
}

/// The example task's report (and its kept result directory), made once.
fn task_report() -> &'static (String, PathBuf) {
    static R: OnceLock<(String, PathBuf)> = OnceLock::new();
    R.get_or_init(|| {
        let out = tmp().join("task.html");
        let res = tmp().join("task-results");
        let (code, stdout, err) = dynlift(&[
            "report",
            example().to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--results",
            res.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(stdout.trim(), out.to_str().unwrap());
        (std::fs::read_to_string(&out).unwrap(), res)
    })
}

/// The value of `attr="…"` in the first element with `id="id"`.
fn attr(html: &str, id: &str, attr: &str) -> String {
    let start = html
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no #{id}"));
    let tag_start = html[..start].rfind('<').unwrap();
    let tag = &html[tag_start..tag_start + html[tag_start..].find('>').unwrap()];
    let key = format!("{attr}=\"");
    let i = tag
        .find(&key)
        .unwrap_or_else(|| panic!("no {attr} in {tag}"))
        + key.len();
    tag[i..i + tag[i..].find('"').unwrap()].to_string()
}

fn num_attr(html: &str, id: &str, a: &str) -> f64 {
    attr(html, id, a).parse().unwrap()
}

#[test]
fn self_contained() {
    let (html, _) = task_report();
    assert!(html.starts_with("<!DOCTYPE html>"));
    let lower = html.to_ascii_lowercase();
    for bad in [
        "<link",
        "@import",
        "src=\"http",
        "src='http",
        "url(http",
        "<iframe",
        "<img",
    ] {
        assert!(!lower.contains(bad), "external reference {bad}");
    }
    // The only URLs are XML namespace names of the inline SVGs.
    let mut rest = lower.as_str();
    while let Some(i) = rest.find("http") {
        let url = &rest[i..i + 40.min(rest.len() - i)];
        assert!(url.starts_with("http://www.w3.org/"), "{url}");
        rest = &rest[i + 4..];
    }
    // The four figures are inlined and the animation has its controls.
    assert!(html.matches("<svg").count() >= 5);
    for id in [
        "anim-svg",
        "play",
        "scrub",
        "time",
        "box",
        "grf",
        "zmp",
        "fsr",
        "per-joint",
        "solver",
        "task-inputs",
    ] {
        assert!(html.contains(&format!("id=\"{id}\"")), "#{id}");
    }
}

#[test]
fn numbers_agree_with_percentile_and_niosh() {
    let (html, _) = task_report();
    let ex = example();
    let (code, out, err) = dynlift(&["percentile", ex.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let p: serde_json::Value = serde_json::from_str(&out).unwrap();
    let z = p["z"].as_f64().unwrap();
    assert!((num_attr(html, "answer", "data-z") - z).abs() < 1e-3);
    assert!(
        (num_attr(html, "answer", "data-percentile") - p["percentile"].as_f64().unwrap()).abs()
            < 0.05
    );
    assert!(
        (num_attr(html, "answer", "data-capable") - p["capable_percent"].as_f64().unwrap()).abs()
            < 0.05
    );
    assert_eq!(attr(html, "answer", "data-status"), "found");
    let lim = attr(html, "answer", "data-limiting");
    assert!(
        p["limiting"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l["direction"] == lim.as_str()),
        "{lim}"
    );
    // Each joint's own z is in the table.
    for j in p["per_joint"].as_array().unwrap() {
        let name = j["joint"].as_str().unwrap();
        assert!(html.contains(&format!("data-joint=\"{name}\"")), "{name}");
    }
    let (code, out, err) = dynlift(&["niosh", ex.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let n: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((num_attr(html, "niosh", "data-rwl-kg") - n["rwl_kg"].as_f64().unwrap()).abs() < 1e-3);
    assert!(
        (num_attr(html, "niosh", "data-li") - n["lifting_index"].as_f64().unwrap()).abs() < 1e-3
    );
    // The text shows them too.
    assert!(html.contains(&format!("{:.1}th", p["percentile"].as_f64().unwrap())));
    assert!(html.contains(&format!("{:.1} kg", n["rwl_kg"].as_f64().unwrap())));
}

#[test]
fn animation_data_obeys_the_task() {
    let (html, res) = task_report();
    let start = html
        .find("<script type=\"application/json\" id=\"anim-data\">")
        .unwrap();
    let body = &html[start..];
    let json = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let d: serde_json::Value = serde_json::from_str(json).unwrap();
    let t: Vec<f64> = d["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let motion = std::fs::read_to_string(res.join("motion.csv")).unwrap();
    assert_eq!(
        t.len(),
        motion.lines().count() - 1,
        "one frame per motion sample"
    );
    let task = dynlift::lifting::Task::from_file(&example()).unwrap();
    // Points per frame: hip, shoulder, elbow, hand, … → the hand is entries 6, 7.
    let hand = |k: usize| {
        let p = &d["p"][k];
        [p[6].as_f64().unwrap(), p[7].as_f64().unwrap()]
    };
    let n = t.len();
    let (h0, h1) = (hand(0), hand(n - 1));
    let (s, e) = (task.lift.hand_start, task.lift.hand_end);
    assert!(
        (h0[0] - s.z_m).abs() < 2e-3 && (h0[1] - s.y_m).abs() < 2e-3,
        "{h0:?}"
    );
    assert!(
        (h1[0] - e.z_m).abs() < 2e-3 && (h1[1] - e.y_m).abs() < 2e-3,
        "{h1:?}"
    );
    // Balance: the ZMP stays in the foot support region.
    let (heel, toe) = (d["fsr"][0].as_f64().unwrap(), d["fsr"][1].as_f64().unwrap());
    for z in d["zmp"].as_array().unwrap() {
        let z = z.as_f64().unwrap();
        assert!(
            z >= heel - 1e-3 && z <= toe + 1e-3,
            "ZMP {z} outside [{heel}, {toe}]"
        );
    }
    // Momentum: at rest at both ends, so the mean vertical GRF is the weight of body and box.
    let fy: Vec<f64> = d["grf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g[1].as_f64().unwrap())
        .collect();
    let mut integral = 0.0;
    for k in 1..n {
        integral += 0.5 * (fy[k] + fy[k - 1]) * (t[k] - t[k - 1]);
    }
    let mean = integral / t[n - 1];
    let model = dynlift::model::Model::new(&task.subject).unwrap();
    let weight = model.total_mass_kg() * dynlift::GRAVITY_M_S2 + task.box_.weight_n;
    assert!(
        (mean / weight - 1.0).abs() < 0.01,
        "mean GRF {mean} vs weight {weight}"
    );
    // The box as the rows hold it: depth, height and the grip's height above its bottom.
    let b = &d["box"];
    assert!((b["depth"].as_f64().unwrap() - task.box_.depth_m).abs() < 1e-9);
    assert!((b["height"].as_f64().unwrap() - task.box_.height_m).abs() < 1e-9);
    assert!((b["grip"].as_f64().unwrap() - task.box_.grip_height_m).abs() < 1e-9);
}

/// One z everywhere (#12): the headline, the strength card, the per-joint table's note and the
/// figure titles show z* rounded as the text output prints it (three places), and one
/// paragraph says which z the motion shown was computed at (the summary's).
#[test]
fn one_z_everywhere() {
    let (html, res) = task_report();
    let z: f64 = attr(html, "answer", "data-z").parse().unwrap();
    let z3 = format!("{z:.3}");
    let answer = &html[html.find("id=\"answer\"").unwrap()..];
    let answer = &answer[..answer.find("</p>").unwrap()];
    assert!(answer.contains(&format!("z = <b>{z3}</b>")), "{answer}");
    assert!(html.contains(&format!("<span class=\"big\">z = {z3}</span>")));
    assert!(html.contains(&format!("The whole-body z* = {z3} ")));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("summary.json")).unwrap()).unwrap();
    let motion_z = summary["prediction"]["z"].as_f64().unwrap();
    assert!((num_attr(html, "motion-z", "data-z") - motion_z).abs() < 1e-4);
    let note = &html[html.find("id=\"motion-z\"").unwrap()..];
    let note = &note[..note.find("</p>").unwrap()];
    assert!(
        note.contains(&format!("computed at z = {motion_z:.3}")),
        "{note}"
    );
    // The figure titles (stick, angles, grf, torques) carry the same z*.
    let titles = html.matches(&format!("z* = {z3}")).count();
    assert!(titles >= 4, "z* = {z3} in {titles} places");
}

#[test]
fn result_dir_report_matches_and_user_text_is_escaped() {
    let (_, res) = task_report();
    let (code, out, err) = dynlift(&["report", res.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(PathBuf::from(out.trim()), res.join("report.html"));
    let html = std::fs::read_to_string(res.join("report.html")).unwrap();
    let (task_html, _) = task_report();
    assert_eq!(
        attr(&html, "answer", "data-z"),
        attr(task_html, "answer", "data-z")
    );
    // A description with markup is shown as text.
    let text = std::fs::read_to_string(example()).unwrap().replace(
        "description = \"",
        "description = \"<script>alert(1)</script> & ",
    );
    let t = tmp().join("evil.toml");
    std::fs::write(&t, text).unwrap();
    let out = tmp().join("evil.html");
    let (code, _, err) = dynlift(&[
        "report",
        t.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(!html.contains("<script>alert"));
    assert!(html.contains("&lt;script&gt;alert(1)&lt;/script&gt; &amp; "));
    // Not a result directory: the missing file is named.
    let empty = tmp().join("empty-dir");
    std::fs::create_dir_all(&empty).unwrap();
    let (code, _, err) = dynlift(&["report", empty.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("summary.json"), "{err}");
}

#[test]
fn study_report_has_every_subject() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/studies/xiang2019");
    let dir = tmp().join("study-in");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["s01.toml", "s02.toml"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let out = tmp().join("study-out");
    let (code, _, err) = dynlift(&[
        "study",
        dir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = dynlift(&["report", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    for r in rows.as_array().unwrap() {
        let name = r["task"].as_str().unwrap();
        assert!(
            html.contains(&format!("<tr data-task=\"{name}\"")),
            "{name} row"
        );
        assert!(
            html.contains(&format!("id=\"subject-{name}\"")),
            "{name} section"
        );
        let row = &html[html.find(&format!("<tr data-task=\"{name}\"")).unwrap()..];
        let key = "data-z=\"";
        let i = row.find(key).unwrap() + key.len();
        let z: f64 = row[i..i + row[i..].find('"').unwrap()].parse().unwrap();
        assert!((z - r["z"].as_f64().unwrap()).abs() < 1e-3, "{name} z");
    }
    // Two study figures + four per subject, inline.
    assert_eq!(html.matches("<svg").count(), 2 + 4 * 2);
    assert!(html.contains("data-js-ready") && !html.to_ascii_lowercase().contains("<link"));
}

/// The task report's percent-capable table (#15) shows women and men of the subject's age group
/// with the shares `dynlift capable` gives for the same task.
#[test]
fn task_report_shows_percent_capable_by_population() {
    let (html, _) = task_report();
    let (code, stdout, err) = dynlift(&["capable", example().to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let cap: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let pops = cap["populations"].as_array().unwrap();
    assert_eq!(pops.len(), 2, "women and men of the subject's age group");
    // z* is against the subject's own population, named in the report.
    let own = cap["subject_population"]["sex"].as_str().unwrap();
    let db = attr(html, "population", "data-database");
    assert!(
        pops.iter()
            .any(|p| p["used"]["database"] == db.as_str() && p["population"]["sex"] == own),
        "report names {db}, not the subject's own population"
    );
    let table_start = html.find("<table id=\"capable\">").expect("capable table");
    let table = &html[table_start..table_start + html[table_start..].find("</table>").unwrap()];
    for p in pops {
        let db = p["used"]["database"].as_str().unwrap();
        let key = format!("data-database=\"{db}\" data-capable=\"");
        let i = table
            .find(&key)
            .unwrap_or_else(|| panic!("no row for {db}"))
            + key.len();
        let shown: f64 = table[i..i + table[i..].find('"').unwrap()].parse().unwrap();
        let want = p["capable_percent"].as_f64().unwrap();
        assert!(
            (shown - want).abs() < 1e-3,
            "{db}: report {shown} vs capable {want}"
        );
        assert!((0.0..=100.0).contains(&shown));
    }
}

#[test]
fn a_predictions_report_lists_the_limits_binding_in_its_motion() {
    // The heading "Strength limits binding in the motion shown" was written with an empty,
    // unclosed list: the limits themselves were listed only for a search's report.
    let d = tmp().join("prediction-limits");
    let _ = std::fs::remove_dir_all(&d);
    let task = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
    let res = d.join("res");
    let (code, _, err) = dynlift(&[
        "predict",
        task.to_str().unwrap(),
        "--z",
        "0.8",
        "--out",
        res.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(res.join("summary.json")).unwrap()).unwrap();
    let limits = summary["prediction"]["active_limits"]
        .as_array()
        .expect("prediction.active_limits");
    assert!(
        !limits.is_empty(),
        "the example at z = 0.8 has binding limits"
    );
    let (code, out, err) = dynlift(&["report", res.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(out.trim()).unwrap();
    let at = html
        .find("Strength limits binding in the motion shown:</p><ul>")
        .expect("the prediction's limits heading");
    let list = &html[at..html[at..]
        .find("</ul>")
        .map(|e| at + e)
        .expect("the list is closed")];
    assert_eq!(list.matches("<li>").count(), limits.len(), "{list}");
    for l in limits {
        assert!(list.contains(l["direction"].as_str().unwrap()), "{list}");
    }
}

#[test]
fn the_report_of_a_failed_prediction_says_no_feasible_lift_was_found_and_gives_no_required_strength(
) {
    // A 0.3 s lift at z = −2: no feasible motion (the solver's last one is written). Its
    // report read "Required strength z = …: … % of the population is strong enough" and
    // "Binding strength limits at z*", as if it were an answer.
    let d = tmp().join("failed-prediction");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let task = d.join("fast.toml");
    std::fs::write(
        &task,
        "name = \"fast\"\n[subject]\nstature_m = 1.75\nmass_kg = 75\n[box]\nweight_n = 100\n\
         [lift]\nduration_s = 0.3\nhand_start = { z_m = 0.4, y_m = 0.1 }\n\
         hand_end = { z_m = 0.35, y_m = 1.0 }\n",
    )
    .unwrap();
    let res = d.join("res");
    let (code, _, err) = dynlift(&[
        "predict",
        task.to_str().unwrap(),
        "--z",
        "-2",
        "--out",
        res.to_str().unwrap(),
    ]);
    assert_ne!(code, 0, "the prediction was expected to fail: {err}");
    let summary =
        std::fs::read_to_string(res.join("summary.json")).expect("the failed motion is written");
    assert!(!summary.contains("\"kind\": \"feasible\""), "{summary}");
    let (code, out, err) = dynlift(&["report", res.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(out.trim()).unwrap();
    assert_eq!(
        attr(&html, "answer", "data-status"),
        "prediction_infeasible"
    );
    assert!(
        html.contains("No feasible lift was found at z = -2.000"),
        "{html}"
    );
    assert!(html.contains("It is not an answer."));
    assert!(
        !html.contains("Required strength"),
        "a failed prediction gives no required strength"
    );
    assert!(!html.contains("Binding strength limits at z*"));
    assert!(html.contains("class=\"answer bad\""));
}
