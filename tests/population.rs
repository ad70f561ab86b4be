//! Strength populations (issue #15): each sex × age group database traces to its source rows,
//! the subject's sex and age choose her own population, a weaker population needs a higher z
//! for the same lift, and percent capable is a share (0–100 %) that falls with the box weight.

mod common;

use dynlift::lifting::Task;
use dynlift::percentile::capable::{percent_capable, population_share, Workforce};
use dynlift::percentile::{find_percentile, Method, SearchSettings};
use dynlift::strength::source::populations::{
    scaled_entry, FEMALE_REFERENCE_BODY, MAX_FIT_ERROR, MIN_PLAUSIBLE_CV,
};
use dynlift::strength::source::REFERENCE_BODY;
use dynlift::strength::{AgeGroup, BodySize, Population, PopulationSex, StrengthDb, StrengthJoint};
use std::path::Path;

const G: f64 = 9.81;

/// One row of a reference CSV, read here independently of the build.
fn csv(name: &str) -> Vec<Vec<String>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/strength/reference")
        .join(name);
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.trim().to_string()).collect())
        .collect()
}

fn row(table: &[Vec<String>], joint: &str, dir: &str, sex: &str, age: &str) -> [f64; 6] {
    let r = table
        .iter()
        .find(|r| r[0] == joint && r[1] == dir && r[2] == sex && r[3] == age)
        .unwrap_or_else(|| panic!("no row {joint} {dir} {sex} {age}"));
    std::array::from_fn(|k| r[4 + k].parse().unwrap())
}

/// Anderson et al. (2007)'s torque, one side, θ anatomical flexion angle, ω shortening velocity.
fn anderson(c: [f64; 6], body: &BodySize, theta: f64, w: f64) -> f64 {
    let (a, b, d) = (
        2.0 * c[3] * c[4],
        c[4] - 3.0 * c[3],
        2.0 * c[4] - 4.0 * c[3],
    );
    let f = if w >= 0.0 {
        (a + w * b) / (a + w * d)
    } else {
        (a - w * b) / (a - w * d) * (1.0 - c[5] * w)
    };
    (c[0] * body.mass_kg * G * body.stature_m * (c[1] * (theta - c[2])).cos() * f).max(0.0)
}

fn lim(
    db: &StrengthDb,
    joint: StrengthJoint,
    body: &BodySize,
    theta: f64,
    v: f64,
) -> dynlift::strength::TorqueLimits<f64> {
    db.limits(joint, body, theta, v, 0.0)
}

fn anderson_age(age: AgeGroup) -> &'static str {
    age.anderson_column()
}

#[test]
fn female_and_older_hip_knee_ankle_trace_to_their_anderson_rows() {
    let mean = csv("anderson2007_table3_mean.csv");
    let sd = csv("anderson2007_table3_sd.csv");
    let body = BodySize {
        mass_kg: 68.0,
        stature_m: 1.70,
    };
    let dirs = [
        (StrengthJoint::Hip, "hip", "ext", true, [-0.3, 2.0], 4.5),
        (StrengthJoint::Hip, "hip", "flex", false, [-0.3, 2.0], 4.5),
        (StrengthJoint::Knee, "knee", "ext", true, [0.05, 2.1], 5.5),
        (StrengthJoint::Knee, "knee", "flex", false, [0.05, 2.1], 5.5),
        (
            StrengthJoint::Ankle,
            "ankle",
            "ext",
            true,
            [-0.55, 0.55],
            5.5,
        ),
        (
            StrengthJoint::Ankle,
            "ankle",
            "flex",
            false,
            [-0.55, 0.55],
            5.5,
        ),
    ];
    let mut checked = 0;
    for p in Population::ALL {
        let db = StrengthDb::builtin(&p.database_name()).unwrap();
        let sex = if p.sex == PopulationSex::Female {
            "F"
        } else {
            "M"
        };
        for (joint, j, d, extension, range, vmax) in dirs {
            let c = row(&mean, j, d, sex, anderson_age(p.age));
            // CV: SD(C1)/mean(C1), or below the plausible floor the mean of the other groups.
            let raw = row(&sd, j, d, sex, anderson_age(p.age))[0] / c[0];
            let cv = if raw >= MIN_PLAUSIBLE_CV {
                raw
            } else {
                AgeGroup::ALL
                    .into_iter()
                    .filter(|g| *g != p.age)
                    .map(|g| {
                        row(&sd, j, d, sex, anderson_age(g))[0]
                            / row(&mean, j, d, sex, anderson_age(g))[0]
                    })
                    .sum::<f64>()
                    / 2.0
            };
            let direction = if joint == StrengthJoint::Ankle {
                if extension {
                    dynlift::strength::Direction::Plantarflexion
                } else {
                    dynlift::strength::Direction::Dorsiflexion
                }
            } else if extension {
                dynlift::strength::Direction::Extension
            } else {
                dynlift::strength::Direction::Flexion
            };
            let entry = db.entry_for(joint, direction).unwrap();
            assert!(
                (entry.cv - cv).abs() < 1e-12,
                "{} {j} {d}: CV {} vs {cv}",
                p.label(),
                entry.cv
            );
            // Peak torque against Anderson's row over the valid range (both sides = 2 × one).
            let model_sign = joint.model_sign_of(direction).unwrap();
            let (mut worst, mut peak) = (0.0f64, 0.0f64);
            for i in 0..=20 {
                let theta = range[0] + (range[1] - range[0]) * i as f64 / 20.0;
                for k in 0..=10 {
                    let w = -vmax + 2.0 * vmax * k as f64 / 10.0;
                    let source = 2.0 * anderson(c, &body, theta, w);
                    let flex_velocity = if direction.increases_flexion_angle() {
                        w
                    } else {
                        -w
                    };
                    let lim = lim(&db, joint, &body, theta, flex_velocity);
                    let got = if model_sign > 0.0 {
                        lim.upper
                    } else {
                        -lim.lower
                    };
                    worst = worst.max((got - source).abs());
                    peak = peak.max(source);
                }
            }
            assert!(
                worst / peak <= MAX_FIT_ERROR + 1e-9,
                "{} {j} {d}: worst {:.1} % of peak",
                p.label(),
                100.0 * worst / peak
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 36, "every row of Anderson's Table 3 is used once");
}

#[test]
fn female_trunk_and_arms_follow_the_published_ratios() {
    // Stockdale (2011): trunk extension women 197.5 / men 328.5 N·m; Bohannon (1997): elbow
    // flexion women 155 / men 285 N; Laubach (1976): upper extremity 55.8 %. A woman of the
    // female reference body against a man of the male reference body.
    let male = StrengthDb::builtin("default-male").unwrap();
    let female = StrengthDb::builtin("female-18-25").unwrap();
    for (joint, theta, ratio) in [
        (StrengthJoint::Spine, 0.6, 197.5 / 328.5),
        (StrengthJoint::Elbow, 0.8, 155.0 / 285.0),
        (StrengthJoint::Shoulder, 0.4, 0.558),
    ] {
        let f = lim(&female, joint, &FEMALE_REFERENCE_BODY, theta, 0.2);
        let m = lim(&male, joint, &REFERENCE_BODY, theta, 0.2);
        for (a, b) in [(f.upper, m.upper), (f.lower, m.lower)] {
            if joint == StrengthJoint::Spine && (a / b - 111.8 / 182.0).abs() < 1e-9 {
                continue; // spine flexion: Stockdale's flexion ratio
            }
            assert!(
                (a / b - ratio).abs() < 1e-9,
                "{joint}: {a} / {b} = {} vs {ratio}",
                a / b
            );
        }
    }
    // Older women: trunk × the mean of Anderson's six lower-limb C1 ratios (same sex).
    let mean = csv("anderson2007_table3_mean.csv");
    let factor: f64 = [
        ("hip", "ext"),
        ("hip", "flex"),
        ("knee", "ext"),
        ("knee", "flex"),
        ("ankle", "ext"),
        ("ankle", "flex"),
    ]
    .iter()
    .map(|(j, d)| row(&mean, j, d, "F", ">65")[0] / row(&mean, j, d, "F", "18-25")[0])
    .sum::<f64>()
        / 6.0;
    let old = StrengthDb::builtin("female-over-65").unwrap();
    let a = lim(&old, StrengthJoint::Spine, &FEMALE_REFERENCE_BODY, 0.6, 0.0);
    let b = lim(
        &female,
        StrengthJoint::Spine,
        &FEMALE_REFERENCE_BODY,
        0.6,
        0.0,
    );
    assert!((a.lower / b.lower - factor).abs() < 1e-9);
    // Arms: Bohannon's elbow flexion 70–79 against 20–29 years, women 130 / 155.
    let a = lim(&old, StrengthJoint::Elbow, &FEMALE_REFERENCE_BODY, 0.8, 0.0);
    let b = lim(
        &female,
        StrengthJoint::Elbow,
        &FEMALE_REFERENCE_BODY,
        0.8,
        0.0,
    );
    assert!((a.upper / b.upper - 130.0 / 155.0).abs() < 1e-9);
}

#[test]
fn paper_sources_database_has_stockdales_spreads_and_maxima() {
    let db = StrengthDb::builtin("male-paper-sources").unwrap();
    let spine_ext = db
        .entry_for(
            StrengthJoint::Spine,
            dynlift::strength::Direction::Extension,
        )
        .unwrap();
    assert!((spine_ext.cv - 52.0 / 328.5).abs() < 1e-12);
    let hip_ext = db
        .entry_for(StrengthJoint::Hip, dynlift::strength::Direction::Extension)
        .unwrap();
    assert!((hip_ext.cv - 71.0 / 181.0).abs() < 1e-12);
    // Isometric maximum of spine extension over the valid angles ≈ 328.5 N·m (the fit's error
    // aside) for the reference body.
    let max = (0..=200)
        .map(|i| {
            let theta = -0.35 + 1.75 * i as f64 / 200.0;
            -lim(&db, StrengthJoint::Spine, &REFERENCE_BODY, theta, 0.0).lower
        })
        .fold(0.0, f64::max);
    assert!((max - 328.5).abs() < 0.1 * 328.5, "max {max}");
}

fn task_text(subject: &str, strength: &str) -> String {
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml"))
            .unwrap();
    // Replace the subject block and the strength block of the example task.
    let mut out = String::new();
    let mut skip = false;
    for line in base.lines() {
        if line.starts_with('[') {
            skip = line == "[subject]" || line == "[strength]";
            if line == "[subject]" {
                out.push_str("[subject]\n");
                out.push_str(subject);
                out.push('\n');
            }
        }
        if !skip {
            out.push_str(line);
            out.push('\n');
        }
    }
    out.push_str(strength);
    out
}

#[test]
fn the_subjects_sex_and_age_choose_her_population() {
    let body = "stature_m = 1.808\nmass_kg = 82.17";
    let cases = [
        ("sex = \"female\"", "female-18-25"),
        ("sex = \"female\"\nage_years = 39.9", "female-18-25"),
        ("sex = \"female\"\nage_years = 40", "female-55-65"),
        ("sex = \"female\"\nage_years = 65", "female-55-65"),
        ("sex = \"female\"\nage_years = 65.5", "female-over-65"),
        ("sex = \"male\"", "default-male"),
        ("sex = \"male\"\nage_years = 58", "male-55-65"),
        ("age_years = 80", "male-over-65"),
    ];
    for (subject, want) in cases {
        let t = Task::from_toml_str(&task_text(&format!("{body}\n{subject}"), ""), "t").unwrap();
        assert_eq!(t.strength.database, want, "{subject}");
        assert_eq!(
            t.population_used().population.unwrap().database_name(),
            want
        );
    }
    // --db / an explicit database still wins.
    let t = Task::from_toml_str(
        &task_text(
            &format!("{body}\nsex = \"female\""),
            "\n[strength]\ndatabase = \"default-male\"\n",
        ),
        "t",
    )
    .unwrap();
    assert_eq!(t.strength.database, "default-male");
    // Bad ages name the field and the range.
    for bad in ["12", "130", "nan"] {
        let e = Task::from_toml_str(
            &task_text(&format!("{body}\nage_years = {bad}"), ""),
            "t.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("age_years") && e.contains("18"), "{e}");
    }
    // Population names.
    assert_eq!(
        Population::parse("female", AgeGroup::Old, "x").unwrap(),
        Population::new(PopulationSex::Female, AgeGroup::Old)
    );
    assert_eq!(
        Population::parse("Male-55-65", AgeGroup::Young, "x").unwrap(),
        Population::new(PopulationSex::Male, AgeGroup::Middle)
    );
    let e = Population::parse("women-40", AgeGroup::Young, "--population")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--population") && e.contains("female-over-65"),
        "{e}"
    );
}

fn example_task() -> Task {
    Task::from_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml")).unwrap()
}

fn z_star(task: &Task) -> f64 {
    let s = SearchSettings::for_task(task, Method::Direct).unwrap();
    find_percentile(task, &s).unwrap().z.unwrap()
}

#[test]
fn a_weaker_population_needs_a_higher_z_for_the_same_lift() {
    let task = example_task();
    // A population 20 % weaker in every joint and direction, same spreads: a file database.
    let base = StrengthDb::builtin("default-male").unwrap();
    let weaker: Vec<_> = base
        .entries()
        .map(|e| scaled_entry(e, 0.8, e.cv, format!("0.8 × default-male. {}", e.source)))
        .collect();
    let weaker = StrengthDb::from_entries("weaker", "test", base.body_scaling, weaker).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("population");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("weaker.toml");
    std::fs::write(&file, weaker.to_toml_string()).unwrap();
    let mut t = task.clone();
    t.strength.database = file.display().to_string();
    let (z_base, z_weak) = (z_star(&task), z_star(&t));
    assert!(z_weak > z_base + 0.1, "{z_weak} vs {z_base}");
    // The shipped populations: older women are weaker than young women at this lift's binding
    // spine and hip, and need a higher z.
    let mut young = task.clone();
    young.strength.database = "female-18-25".into();
    let mut old = task.clone();
    old.strength.database = "female-55-65".into();
    let (zy, zo) = (z_star(&young), z_star(&old));
    assert!(zo > zy, "female 55–65 {zo} vs 18–25 {zy}");
}

#[test]
fn capable_shares_fall_with_the_box_weight_and_stay_within_0_and_100() {
    let task = example_task();
    let mut settings = SearchSettings::for_task(&task, Method::Direct).unwrap();
    settings.per_joint = true;
    for population in [
        Population::new(PopulationSex::Female, AgeGroup::Young),
        Population::new(PopulationSex::Male, AgeGroup::Old),
    ] {
        let mut last = f64::INFINITY;
        for weight_n in [20.0, 120.0, 220.0, 320.0, 600.0] {
            let mut t = task.clone();
            t.box_.weight_n = weight_n;
            let s = population_share(&t, population, &settings).unwrap();
            let c = s.capable_percent.unwrap();
            assert!((0.0..=100.0).contains(&c), "{c}");
            assert!(
                c <= last + 1e-6,
                "{}: {c} % at {weight_n} N after {last} %",
                population
            );
            // Each joint alone limits no more than all together.
            for j in &s.joints {
                let jc = j.capable_percent.unwrap();
                assert!((0.0..=100.0).contains(&jc));
                assert!(jc + 0.5 >= c, "{} {}: {jc} < {c}", population, j.joint);
            }
            assert_eq!(s.used.database, population.database_name());
            last = c;
        }
        assert!(last < 1.0, "{population}: {last} % lift 600 N");
    }
}

#[test]
fn a_workforce_share_is_the_mix_of_its_populations() {
    let task = example_task();
    let mut settings = SearchSettings::for_task(&task, Method::Direct).unwrap();
    settings.per_joint = false;
    let w = Workforce::parse("female=0.4, male=0.6", AgeGroup::Young, "--workforce").unwrap();
    let r = percent_capable(&task, &[], &settings, Some(&w)).unwrap();
    assert_eq!(r.populations.len(), 2);
    let f = r.populations[0].capable_percent.unwrap();
    let m = r.populations[1].capable_percent.unwrap();
    let total = r.workforce.unwrap().capable_percent.unwrap();
    assert!((total - (0.4 * f + 0.6 * m)).abs() < 1e-9);
    for bad in [
        "female=0.4,male=0.4",
        "female=0.4",
        "female=x,male=1",
        "female=1,female=0",
    ] {
        let e = Workforce::parse(bad, AgeGroup::Young, "--workforce").unwrap_err();
        assert!(e.is_input() && e.to_string().contains("--workforce"), "{e}");
    }
    // An empty mix is said to be empty by the parser itself (any caller), not "sum to -0".
    for empty in ["", " ", ",", " , "] {
        let e = Workforce::parse(empty, AgeGroup::Young, "--workforce").unwrap_err();
        let text = e.to_string();
        assert!(
            e.is_input() && text.contains("is empty") && !text.contains("-0"),
            "{text}"
        );
    }
}

#[test]
fn cli_capable_max_weight_and_study_name_their_population() {
    let task = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
    let task = task.to_str().unwrap();
    let (code, out, err) = common::dynlift(&[
        "capable",
        task,
        "--workforce",
        "female=0.4,male=0.6",
        "--no-per-joint",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("female 18–25 (female-18-25)") && out.contains("workforce"),
        "{out}"
    );
    let (code, out, err) = common::dynlift(&["capable", task, "--all", "--no-per-joint", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["populations"].as_array().unwrap().len(), 6);
    let (code, _, err) = common::dynlift(&["capable", task, "--workforce", "female=0.5,male=0.6"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--workforce"), "{err}");
    let (code, out, err) = common::dynlift(&[
        "max-weight",
        task,
        "--capable",
        "75",
        "--population",
        "female",
        "--tolerance-n",
        "5",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("75.0 % of female 18–25"), "{out}");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("population-study");
    let (code, out, err) = common::dynlift(&[
        "study",
        "--population",
        "female",
        "--force",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("strength against: female 18–25 (female-18-25)"),
        "{out}"
    );
}

#[test]
fn the_subjects_age_range_is_the_populations() {
    assert_eq!(
        dynlift::model::AGE_RANGE_YEARS,
        dynlift::strength::population::AGE_RANGE_YEARS
    );
}

#[test]
fn capable_compares_women_and_men_of_the_subjects_age_group() {
    let body = "stature_m = 1.808\nmass_kg = 82.17\nsex = \"female\"\nage_years = 70";
    let t = Task::from_toml_str(&task_text(body, ""), "t").unwrap();
    let p = dynlift::percentile::capable::default_populations(&t).unwrap();
    assert_eq!(
        p,
        vec![
            Population::new(PopulationSex::Female, AgeGroup::Old),
            Population::new(PopulationSex::Male, AgeGroup::Old)
        ]
    );
}

#[test]
fn the_box_three_quarters_of_women_can_lift_is_lighter_than_half_of_them_can() {
    use dynlift::lifting::PredictOptions;
    use dynlift::percentile::capable::max_weight_for_share;
    let task = example_task();
    let options = PredictOptions::from_task(&task).unwrap();
    let women = Population::new(PopulationSex::Female, AgeGroup::Young);
    let w75 = max_weight_for_share(&task, women, 75.0, &options, 1000.0, 2.0).unwrap();
    let w50 = max_weight_for_share(&task, women, 50.0, &options, 1000.0, 2.0).unwrap();
    assert!((w75.z - (-0.6745)).abs() < 1e-3, "{}", w75.z);
    assert_eq!(w75.used.database, "female-18-25");
    let (a, b) = (
        w75.result.max_weight_n.unwrap(),
        w50.result.max_weight_n.unwrap(),
    );
    assert!(a < b, "75 %: {a} N, 50 %: {b} N");
    // Outside the strength range: an input error naming the share.
    let e = max_weight_for_share(&task, women, 99.99, &options, 1000.0, 2.0).unwrap_err();
    assert!(
        e.is_input() && e.to_string().contains("capable share"),
        "{e}"
    );
}
