//! Every command's `--json` against a stored example (tests/fixtures/json/NAME.json): the same
//! keys and structure, the same strings, numbers within a tolerance (timings only need to be
//! numbers). A deliberate change of a response type updates the examples:
//! `DYNLIFT_UPDATE_JSON_FIXTURES=1 cargo test --release --test cli_json`.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

mod common;
use common::{example, fixture, root};

/// Keys whose values are wall times: any number will do.
const TIMING_KEYS: [&str; 4] = ["time_s", "time_ms", "solve_time_s", "elapsed_s"];

fn compare(path: &str, want: &Value, got: &Value, errors: &mut Vec<String>) {
    let leaf = path.rsplit('.').next().unwrap_or("");
    match (want, got) {
        (Value::Object(w), Value::Object(g)) => {
            let wk: Vec<&String> = w.keys().collect();
            let gk: Vec<&String> = g.keys().collect();
            if wk != gk {
                errors.push(format!("{path}: keys {wk:?} != {gk:?}"));
                return;
            }
            for (k, v) in w {
                compare(&format!("{path}.{k}"), v, &g[k], errors);
            }
        }
        (Value::Array(w), Value::Array(g)) => {
            if w.len() != g.len() {
                errors.push(format!("{path}: {} items != {}", w.len(), g.len()));
                return;
            }
            for (i, (a, b)) in w.iter().zip(g).enumerate() {
                compare(&format!("{path}[{i}]"), a, b, errors);
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            if TIMING_KEYS.contains(&leaf) {
                return;
            }
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            if (a - b).abs() > 1e-6 + 1e-6 * a.abs().max(b.abs()) {
                errors.push(format!("{path}: {a} != {b}"));
            }
        }
        (a, b) if TIMING_KEYS.contains(&leaf) && a.is_number() == b.is_number() => {}
        (a, b) => {
            if a != b {
                errors.push(format!("{path}: {a} != {b}"));
            }
        }
    }
}

/// Run `dynlift ARGS --json`, with `scratch` shown as `<scratch>` in its output, and compare
/// with (or, when asked, store as) `tests/fixtures/json/NAME.json`.
fn check(name: &str, args: &[String], scratch: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout)
        .unwrap()
        .replace(&scratch.display().to_string(), "<scratch>")
        .replace(&root().display().to_string(), "<root>");
    let got: Value =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: not JSON: {e}\n{text}"));
    let stored = root()
        .join("tests/fixtures/json")
        .join(format!("{name}.json"));
    if std::env::var_os("DYNLIFT_UPDATE_JSON_FIXTURES").is_some() {
        std::fs::create_dir_all(stored.parent().unwrap()).unwrap();
        std::fs::write(&stored, serde_json::to_string_pretty(&got).unwrap() + "\n").unwrap();
        return;
    }
    let want: Value = serde_json::from_str(
        &std::fs::read_to_string(&stored).unwrap_or_else(|e| panic!("{}: {e}", stored.display())),
    )
    .unwrap();
    let mut errors = Vec::new();
    compare(name, &want, &got, &mut errors);
    assert!(
        errors.is_empty(),
        "{name}: --json differs from {} (update it if the change is meant):\n{}",
        stored.display(),
        errors[..errors.len().min(20)].join("\n")
    );
}

/// A marker trial of tests/fixtures/markers.
fn markers(name: &str) -> String {
    root()
        .join("tests/fixtures/markers")
        .join(name)
        .display()
        .to_string()
}

/// Every subcommand that has `--json` (the CLI's own help lists them) has a case below.
#[test]
fn every_command_with_json_has_a_stored_example() {
    let help = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_dynlift"))
            .args(args)
            .arg("--help")
            .output()
            .unwrap();
        String::from_utf8(o.stdout).unwrap()
    };
    // The subcommands of `dynlift` and of its groups, from their help's "Commands:" list.
    let commands = |args: &[&str]| -> Vec<String> {
        let text = help(args);
        text.lines()
            .skip_while(|l| !l.starts_with("Commands:"))
            .skip(1)
            .take_while(|l| l.starts_with("  "))
            .filter_map(|l| l.split_whitespace().next().map(str::to_string))
            .filter(|c| c != "help")
            .collect()
    };
    let mut with_json = Vec::new();
    for top in commands(&[]) {
        let subs = commands(&[&top]);
        let leaves: Vec<Vec<String>> = if subs.is_empty() {
            vec![vec![top.clone()]]
        } else {
            subs.into_iter().map(|s| vec![top.clone(), s]).collect()
        };
        for leaf in leaves {
            let args: Vec<&str> = leaf.iter().map(String::as_str).collect();
            if help(&args).contains("--json") {
                with_json.push(leaf.join("_").replace('-', "_"));
            }
        }
    }
    assert!(with_json.len() >= 18, "{with_json:?}");
    let missing: Vec<&String> = with_json
        .iter()
        .filter(|name| {
            !root()
                .join("tests/fixtures/json")
                .join(format!("{name}.json"))
                .is_file()
        })
        .collect();
    assert!(
        missing.is_empty(),
        "commands with --json and no stored example in tests/fixtures/json: {missing:?}"
    );
}

#[test]
fn every_command_json_matches_its_stored_example() {
    let d = std::env::temp_dir().join(format!("dynlift-json-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("tasks")).unwrap();
    std::fs::copy(
        root().join("data/studies/xiang2019/s03.toml"),
        d.join("tasks/s03.toml"),
    )
    .unwrap();
    let s = |x: &str| x.to_string();
    let p = |x: &str| d.join(x).display().to_string();
    let result = p("result");
    let cases: Vec<(&str, Vec<String>)> = vec![
        (
            "model",
            vec![
                s("model"),
                s("--stature"),
                s("1.808"),
                s("--mass"),
                s("82.17"),
            ],
        ),
        (
            "inverse_dynamics",
            vec![
                s("inverse-dynamics"),
                s("--stature"),
                s("1.8"),
                s("--mass"),
                s("80"),
                s("--box-weight"),
                s("100"),
                s("--motion"),
                fixture("motion.csv"),
            ],
        ),
        (
            "predict",
            vec![
                s("predict"),
                example(),
                s("--z"),
                s("0.8"),
                s("--out"),
                result.clone(),
            ],
        ),
        ("percentile", vec![s("percentile"), example()]),
        ("capable", vec![s("capable"), example()]),
        (
            "max_weight",
            vec![
                s("max-weight"),
                example(),
                s("--percentile"),
                s("50"),
                s("--tolerance-n"),
                s("20"),
            ],
        ),
        (
            "study",
            vec![s("study"), p("tasks"), s("--out"), p("study")],
        ),
        ("niosh", vec![s("niosh"), example()]),
        (
            "posture_predict",
            vec![
                s("posture"),
                s("predict"),
                s("--stature"),
                s("1.8"),
                s("--mass"),
                s("80"),
                s("--hand"),
                s("y=0.07,z=0.42"),
                s("--strategy"),
                s("squat"),
            ],
        ),
        (
            "strength_show",
            vec![
                s("strength"),
                s("show"),
                s("--at"),
                s("joint=hip,q_deg=30,v=-1"),
            ],
        ),
        (
            "strength_percentile",
            vec![s("strength"), s("percentile"), s("0.5")],
        ),
        ("strength_z", vec![s("strength"), s("z"), s("80")]),
        (
            "strength_fit",
            vec![
                s("strength"),
                s("fit"),
                s("--data"),
                fixture("dyno.csv"),
                s("--joint"),
                s("knee"),
                s("--direction"),
                s("positive"),
                s("--out"),
                p("knee.toml"),
            ],
        ),
        (
            "strength_plot",
            vec![s("strength"), s("plot"), s("--out"), p("plot")],
        ),
        (
            "export_opensim",
            vec![
                s("export"),
                s("opensim"),
                result.clone(),
                s("--out"),
                p("opensim"),
            ],
        ),
        (
            "report",
            vec![s("report"), result, s("--out"), p("report.html")],
        ),
        (
            "posture_from_markers",
            vec![s("posture"), s("from-markers"), markers("lift.trc")],
        ),
        (
            "analyze",
            vec![
                s("analyze"),
                markers("lift.trc"),
                s("--mass"),
                s("80"),
                s("--box-weight"),
                s("100"),
            ],
        ),
    ];
    for (name, args) in &cases {
        check(name, args, &d);
    }
    let _ = std::fs::remove_dir_all(&d);
}
