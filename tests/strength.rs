//! Strength surfaces, databases, percentiles and the fitter.

use dynlift::strength::source::{self, SpineVariant, REFERENCE_BODY};
use dynlift::strength::{
    fit_logistic, percentile_from_z, z_from_percentile, BodySize, FitSample, StrengthDb,
    StrengthJoint, Surface,
};
use num_dual::Dual64;
use rand::SeedableRng;
use rand_distr_free::normal;

/// Box–Muller normal samples (no extra dependency).
mod rand_distr_free {
    use rand::Rng;
    pub fn normal(rng: &mut impl Rng, sd: f64) -> f64 {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        sd * (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

const FIT_BOUND: f64 = 0.10;

#[test]
fn fitted_default_surfaces_reproduce_their_sources() {
    let cases = [
        ("default-male", SpineVariant::PostureStudy),
        ("male-spine-chaffin", SpineVariant::Chaffin),
        ("male-spine-gymnast", SpineVariant::Gymnast),
        ("male-spine-flat", SpineVariant::Flat),
    ];
    let mut worst_overall: f64 = 0.0;
    for (name, variant) in cases {
        let db = StrengthDb::builtin(name).unwrap();
        for src in source::source_surfaces(variant).unwrap() {
            // The variants differ from default-male only in the spine extension entry.
            if name != "default-male"
                && !(src.joint == StrengthJoint::Spine && src.direction.name() == "extension")
            {
                continue;
            }
            let err = source::worst_relative_error(&db, &src);
            println!(
                "{name:<20} {:<8} {:<15} worst error {:5.2} % of peak",
                src.joint.name(),
                src.direction.name(),
                100.0 * err
            );
            assert!(
                err < FIT_BOUND,
                "{name} {} {}: {err}",
                src.joint,
                src.direction
            );
            worst_overall = worst_overall.max(err);
        }
    }
    println!("worst overall {:.2} %", 100.0 * worst_overall);
}

#[test]
fn anderson_kind_reproduces_source_exactly() {
    // The anderson-male database stores Anderson's own form for hip/knee/ankle: equal to the
    // source up to round-off.
    let db = StrengthDb::builtin("anderson-male").unwrap();
    for src in source::source_surfaces(SpineVariant::PostureStudy).unwrap() {
        if src.anderson_c.is_some() {
            let err = source::worst_relative_error(&db, &src);
            assert!(err < 1e-12, "{} {}: {err}", src.joint, src.direction);
        }
    }
}

#[test]
fn checked_in_databases_are_what_the_build_produces() {
    let built = source::build_databases().unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/strength");
    let body = BodySize {
        mass_kg: 80.0,
        stature_m: 1.8,
    };
    for b in built {
        let file = StrengthDb::from_file(&dir.join(&b.file_name)).unwrap();
        for joint in StrengthJoint::ALL {
            for i in 0..=10 {
                for k in 0..=6 {
                    let q = -0.3 + 1.8 * i as f64 / 10.0;
                    let v = -3.0 + k as f64;
                    let a = file.limits(joint, &body, q, v, 0.5);
                    let c = b.db.limits(joint, &body, q, v, 0.5);
                    assert!(
                        (a.upper - c.upper).abs() < 1e-6 * (1.0 + c.upper.abs())
                            && (a.lower - c.lower).abs() < 1e-6 * (1.0 + c.lower.abs()),
                        "{} {joint} q={q} v={v}: file {a:?} vs build {c:?}; rerun `cargo run --release --example build_strength_db`",
                        b.file_name
                    );
                }
            }
        }
    }
}

#[test]
fn fitter_recovers_known_coefficients_from_noisy_data() {
    let truth = [20.0, 80.0, 0.8, 0.45, 40.0, -0.5, 2.0, 60.0];
    let surface = Surface::Logistic { c: truth };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let sd = 1.0;
    let mut samples = Vec::new();
    for i in 0..25 {
        for k in 0..21 {
            let q = -0.2 + 2.2 * i as f64 / 24.0;
            let v = -5.0 + 10.0 * k as f64 / 20.0;
            let t: f64 = surface.peak_torque(q, v, 1.0, 0.0);
            samples.push(FitSample {
                angle_rad: q,
                velocity_rad_s: v,
                torque_nm: t + normal(&mut rng, sd),
                sd_nm: Some(0.2 * t),
            });
        }
    }
    let fit = fit_logistic(&samples, "synthetic").unwrap();
    println!("{fit:#?}");
    for (k, (got, want)) in fit.coefficients.iter().zip(truth).enumerate() {
        let tol = 0.03 * want.abs().max(1.0);
        assert!((got - want).abs() < tol, "c{}: {got} vs {want}", k + 1);
    }
    assert!((fit.rmse_nm - sd).abs() < 0.1 * sd, "RMSE {}", fit.rmse_nm);
    assert!(fit.r_squared > 0.99);
    assert!((fit.cv.unwrap() - 0.2).abs() < 0.01);
    assert_eq!(fit.angle_range_rad, [-0.2, 2.0]);
}

#[test]
fn fit_rejects_too_few_rows() {
    let rows: Vec<FitSample> = (0..10)
        .map(|i| FitSample {
            angle_rad: i as f64 * 0.1,
            velocity_rad_s: (i % 3) as f64,
            torque_nm: 100.0,
            sd_nm: None,
        })
        .collect();
    let err = fit_logistic(&rows, "dyno.csv").unwrap_err();
    assert!(err.is_input());
    let text = err.to_string();
    assert!(text.contains("dyno.csv") && text.contains("rows"), "{text}");
}

#[test]
fn percentiles_match_tables_and_round_trip() {
    // The values.
    for (z, p) in [(1.63, 94.84), (-0.25, 40.13), (0.86, 80.51)] {
        assert!((percentile_from_z(z) - p).abs() < 0.005, "z {z}");
    }
    // Tabulated values of Φ (Abramowitz & Stegun Table 26.1 / exact values to 16 digits).
    for (z, phi) in [
        (0.0, 0.5),
        (1.0, 0.841_344_746_068_542_9),
        (1.96, 0.975_002_104_851_779_5),
        (-3.0, 0.001_349_898_031_630_094_6),
    ] {
        assert!((percentile_from_z(z) / 100.0 - phi).abs() < 1e-14, "z {z}");
    }
    let mut worst: f64 = 0.0;
    for i in 0..=1000 {
        let z = -5.0 + 10.0 * i as f64 / 1000.0;
        let back = z_from_percentile(percentile_from_z(z)).unwrap();
        worst = worst.max((back - z).abs());
    }
    println!("worst z round-trip error {worst:e}");
    assert!(worst < 1e-9);
    for p in [0.0, 100.0, -1.0, f64::NAN] {
        assert!(z_from_percentile(p).unwrap_err().is_input());
    }
}

fn anderson_row(joint: &str, dir: &str) -> [f64; 6] {
    let text = include_str!("../data/strength/reference/anderson2007_table3_mean.csv");
    let cells: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with(&format!("{joint},{dir},M,18-25")))
        .unwrap()
        .split(',')
        .collect();
    std::array::from_fn(|k| cells[4 + k].parse().unwrap())
}

#[test]
fn sign_mapping_follows_the_model() {
    // anderson-male stores Anderson's rows as they are: the model's limits must pick the row
    // whose direction the model sign names, both legs, with the velocity sense of that row.
    let db = StrengthDb::builtin("anderson-male").unwrap();
    let body = BodySize {
        mass_kg: 80.0,
        stature_m: 1.8,
    };
    let mgh = 80.0 * 9.81 * 1.8;
    let iso = |c: [f64; 6], q: f64| 2.0 * c[0] * mgh * (c[1] * (q - c[2])).cos();
    let q = 0.6;
    let hip = db.limits(StrengthJoint::Hip, &body, q, 0.0, 0.0);
    assert!((hip.upper - iso(anderson_row("hip", "ext"), q)).abs() < 1e-9);
    assert!((hip.lower + iso(anderson_row("hip", "flex"), q)).abs() < 1e-9);
    let knee = db.limits(StrengthJoint::Knee, &body, q, 0.0, 0.0);
    assert!((knee.upper - iso(anderson_row("knee", "flex"), q)).abs() < 1e-9);
    assert!((knee.lower + iso(anderson_row("knee", "ext"), q)).abs() < 1e-9);
    let ankle = db.limits(StrengthJoint::Ankle, &body, 0.1, 0.0, 0.0);
    assert!((ankle.upper - iso(anderson_row("ankle", "ext"), 0.1)).abs() < 1e-9);
    assert!((ankle.lower + iso(anderson_row("ankle", "flex"), 0.1)).abs() < 1e-9);
    // Velocity sense: extending the hip (flexion velocity < 0) is concentric for extension:
    // less upper (extension) strength than isometric, and eccentric for flexion (lower).
    let hip_ext_moving = db.limits(StrengthJoint::Hip, &body, q, -3.0, 0.0);
    assert!(hip_ext_moving.upper < 0.8 * hip.upper);
    // Flexing the knee fast is concentric for knee flexion (model +).
    let knee_flexing = db.limits(StrengthJoint::Knee, &body, q, 3.0, 0.0);
    assert!(knee_flexing.upper < 0.8 * knee.upper);
    // Spine: model-negative torque is extension, the stronger direction.
    let dflt = StrengthDb::builtin("default-male").unwrap();
    let spine = dflt.limits(StrengthJoint::Spine, &REFERENCE_BODY, 0.0, 0.0, 0.0);
    assert!(spine.lower < -200.0 && spine.lower > -270.0, "{spine:?}");
    assert!(spine.upper > 120.0 && spine.upper < 170.0, "{spine:?}");
    // And the default's hip extension limit is close to Anderson's, both legs.
    let d_hip = dflt.limits(StrengthJoint::Hip, &body, q, 0.0, 0.0);
    assert!(
        (d_hip.upper / hip.upper - 1.0).abs() < 0.05,
        "{d_hip:?} vs {hip:?}"
    );
}

#[test]
fn percentile_scaling_is_spec_section_4() {
    let db = StrengthDb::builtin("default-male").unwrap();
    for joint in StrengthJoint::ALL {
        let at0 = db.limits(joint, &REFERENCE_BODY, 0.3, 0.5, 0.0);
        let at = db.limits(joint, &REFERENCE_BODY, 0.3, 0.5, 1.3);
        let cv_u = db.entry(joint, true).cv;
        let cv_l = db.entry(joint, false).cv;
        assert!((at.upper - at0.upper * (1.0 + 1.3 * cv_u)).abs() < 1e-9);
        assert!((at.lower - at0.lower * (1.0 + 1.3 * cv_l)).abs() < 1e-9);
        assert!(at0.lower <= 0.0 && at0.upper >= 0.0);
    }
}

#[test]
fn body_size_scales_with_mass_times_stature() {
    let db = StrengthDb::builtin("default-male").unwrap();
    let big = BodySize {
        mass_kg: 90.0,
        stature_m: 1.9,
    };
    let ratio: f64 = 90.0 * 1.9 / (75.0 * 1.75);
    for joint in StrengthJoint::ALL {
        let a = db.limits(joint, &REFERENCE_BODY, 0.4, -0.5, 0.0);
        let b = db.limits(joint, &big, 0.4, -0.5, 0.0);
        assert!((b.upper / a.upper - ratio).abs() < 1e-12);
    }
}

#[test]
fn derivatives_match_finite_differences() {
    for name in ["default-male", "anderson-male"] {
        let db = StrengthDb::builtin(name).unwrap();
        for joint in StrengthJoint::ALL {
            let (q, v, z) = (0.35, 0.7, 0.4);
            let dq = db.limits(
                joint,
                &REFERENCE_BODY,
                Dual64::from(q).derivative(),
                Dual64::from(v),
                Dual64::from(z),
            );
            let dv = db.limits(
                joint,
                &REFERENCE_BODY,
                Dual64::from(q),
                Dual64::from(v).derivative(),
                Dual64::from(z),
            );
            let dz = db.limits(
                joint,
                &REFERENCE_BODY,
                Dual64::from(q),
                Dual64::from(v),
                Dual64::from(z).derivative(),
            );
            let h = 1e-6;
            let f = |q: f64, v: f64, z: f64| db.limits(joint, &REFERENCE_BODY, q, v, z);
            let fd = |a: f64, b: f64| (a - b) / (2.0 * h);
            let checks = [
                (dq.upper.eps, fd(f(q + h, v, z).upper, f(q - h, v, z).upper)),
                (dq.lower.eps, fd(f(q + h, v, z).lower, f(q - h, v, z).lower)),
                (dv.upper.eps, fd(f(q, v + h, z).upper, f(q, v - h, z).upper)),
                (dv.lower.eps, fd(f(q, v + h, z).lower, f(q, v - h, z).lower)),
                (dz.upper.eps, fd(f(q, v, z + h).upper, f(q, v, z - h).upper)),
            ];
            for (exact, approx) in checks {
                assert!(
                    (exact - approx).abs() < 1e-5 * (1.0 + approx.abs()),
                    "{name} {joint}: {exact} vs {approx}"
                );
            }
            assert!((dq.upper.re - f(q, v, z).upper).abs() < 1e-12 * f(q, v, z).upper.abs());
        }
    }
}

#[test]
fn outside_the_range_clamps_and_reports() {
    let db = StrengthDb::builtin("default-male").unwrap();
    let e = db.entry(StrengthJoint::Knee, true);
    let top = e.angle_range_rad[1];
    let inside = db.limits(StrengthJoint::Knee, &REFERENCE_BODY, top, 0.0, 0.0);
    let outside = db.limits(StrengthJoint::Knee, &REFERENCE_BODY, top + 0.5, 0.0, 0.0);
    assert!(!inside.out_of_range && outside.out_of_range);
    assert_eq!(inside.upper, outside.upper);
    let fast = db.limits(StrengthJoint::Knee, &REFERENCE_BODY, 1.0, 20.0, 0.0);
    assert!(fast.out_of_range && fast.upper > 0.0);
    let d = db.limits(
        StrengthJoint::Knee,
        &REFERENCE_BODY,
        Dual64::from(top + 0.5).derivative(),
        Dual64::from(0.0),
        Dual64::from(0.0),
    );
    assert_eq!(d.upper.eps, 0.0);
}

#[test]
fn static_database_is_constant_at_the_isometric_maximum() {
    let st = StrengthDb::builtin("static-male").unwrap();
    let an = StrengthDb::builtin("anderson-male").unwrap();
    let body = REFERENCE_BODY;
    let a = st.limits(StrengthJoint::Hip, &body, 0.1, -2.0, 0.0);
    let b = st.limits(StrengthJoint::Hip, &body, 1.5, 3.0, 0.0);
    assert_eq!(a, b);
    let iso_max = (0..=400)
        .map(|i| -0.35 + 2.45 * i as f64 / 400.0)
        .map(|q| an.limits(StrengthJoint::Hip, &body, q, 0.0, 0.0).upper)
        .fold(0.0, f64::max);
    assert!(
        (a.upper / iso_max - 1.0).abs() < 1e-3,
        "{} vs {iso_max}",
        a.upper
    );
}

#[test]
fn toml_round_trip() {
    for name in dynlift::strength::BUILTIN_NAMES {
        let db = StrengthDb::builtin(name).unwrap();
        let again = StrengthDb::from_toml_str(&db.to_toml_string(), &db.source_name).unwrap();
        assert_eq!(db, again, "{name}");
    }
}

fn default_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/strength/default-male.toml"
    ))
    .unwrap()
}

fn expect_input_error(text: &str, field_part: &str) {
    let err = StrengthDb::from_toml_str(text, "bad.toml").unwrap_err();
    assert!(err.is_input(), "{err}");
    let msg = err.to_string();
    assert!(msg.starts_with("bad.toml: "), "{msg}");
    assert!(msg.contains(field_part), "expected {field_part:?} in {msg}");
}

#[test]
fn bad_databases_are_rejected_with_file_and_field() {
    let good = default_text();
    expect_input_error(
        &good.replacen("joint = \"hip\"", "joint = \"hipp\"", 1),
        "joint",
    );
    expect_input_error(
        &good.replacen("kind = \"logistic\"", "kind = \"cubic\"", 1),
        "kind",
    );
    let missing = good.replacen("\nc5 = ", "\n# c5 = ", 1);
    expect_input_error(&missing, "coefficients.c5");
    expect_input_error(&good.replacen("cv = 0.33", "cv = 0.0", 1), "cv");
    expect_input_error(&good.replacen("cv = 0.33", "cv = 1.0", 1), "cv");
    expect_input_error(
        &good.replacen(
            "angle_range_rad = [-0.35, 1.4]",
            "angle_range_rad = [1.4, -0.35]",
            1,
        ),
        "angle_range_rad",
    );
    expect_input_error(
        &good.replacen("model_sign = \"+\"", "model_sign = \"-\"", 1),
        "model_sign",
    );
    expect_input_error(&good.replacen("sides = 1", "sides = 2", 1), "sides"); // the spine is single
    expect_input_error("name = [", "TOML syntax");
}
