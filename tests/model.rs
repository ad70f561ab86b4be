//! The subject model: masses, proportions, overrides, DH table and limits.

use dynlift::model::{Dof, Model, SegmentId, SegmentOverrides, Sex, SubjectSpec};

#[test]
fn segment_masses_sum_to_body_mass() {
    for (h, m, sex) in [
        (1.808, 82.17, Sex::Male),
        (1.62, 55.0, Sex::Female),
        (2.0, 120.0, Sex::Male),
    ] {
        let spec = SubjectSpec {
            sex,
            ..SubjectSpec::male(h, m)
        };
        let model = Model::new(&spec).unwrap();
        assert!(
            (model.total_mass_kg() - m).abs() < 1e-9 * m,
            "{sex:?}: {}",
            model.total_mass_kg()
        );
        for s in &model.segments {
            assert!(s.length_m > 0.0 && s.mass_kg >= 0.0 && s.inertia_com_kg_m2 >= 0.0);
        }
    }
}

#[test]
fn standing_heights_follow_winter_proportions() {
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let h = 1.808;
    assert!(
        (model.hip_height_m / h - 0.53).abs() < 0.005,
        "{}",
        model.hip_height_m / h
    );
    let shoulder = model.hip_height_m + model.segment(SegmentId::Spine).length_m;
    assert!((shoulder / h - 0.818).abs() < 1e-9);
    // Thigh and shank lengths of de Leva.
    assert!((model.segment(SegmentId::Thigh).length_m / h - 0.2425).abs() < 1e-12);
    assert!((model.segment(SegmentId::Shank).length_m / h - 0.2493).abs() < 1e-12);
}

#[test]
fn measured_segments_override_the_defaults() {
    let mut spec = SubjectSpec::male(1.808, 82.17);
    spec.segments = SegmentOverrides {
        thigh_length_m: Some(0.47),
        shank_length_m: Some(0.41),
        ankle_height_m: Some(0.08),
        upper_arm_length_m: Some(0.33),
        forearm_length_m: Some(0.36),
        spine_length_m: Some(0.55),
        thigh_mass_kg: Some(18.0),
        ..SegmentOverrides::default()
    };
    let model = Model::new(&spec).unwrap();
    let len = |id| model.segment(id).length_m;
    assert!((len(SegmentId::Thigh) - 0.47).abs() < 1e-12);
    assert!((len(SegmentId::Shank) - 0.41).abs() < 1e-12);
    assert!((len(SegmentId::UpperArm) - 0.33).abs() < 1e-12);
    assert!((len(SegmentId::Forearm) - 0.36).abs() < 1e-12);
    assert!((len(SegmentId::Spine) - 0.55).abs() < 1e-12);
    assert!((model.hip_height_m - (0.47 + 0.41 + 0.08)).abs() < 1e-12);
    assert!((model.foot.ankle_height_m - 0.08).abs() < 1e-12);
    assert!((model.segment(SegmentId::Thigh).mass_kg - 18.0).abs() < 1e-12);
    // The DH table carries the new lengths.
    assert!((model.dh[Dof::Hip.index()].a_m - 0.47).abs() < 1e-12);
    assert!((model.dh[Dof::Y.index()].d_m - model.hip_height_m).abs() < 1e-12);
}

#[test]
fn out_of_range_subjects_are_input_errors() {
    for (h, m, field) in [
        (1.1, 70.0, "stature_m"),
        (2.4, 70.0, "stature_m"),
        (1.8, 29.0, "mass_kg"),
        (1.8, 251.0, "mass_kg"),
        (f64::NAN, 70.0, "stature_m"),
    ] {
        let err = Model::new(&SubjectSpec::male(h, m)).unwrap_err();
        assert!(err.is_input());
        let msg = err.to_string();
        assert!(msg.contains(field), "{msg}");
    }
    let mut spec = SubjectSpec::male(1.8, 80.0);
    spec.segments.thigh_length_m = Some(-0.1);
    assert!(Model::new(&spec)
        .unwrap_err()
        .to_string()
        .contains("thigh_length_m"));
}

#[test]
fn every_measured_segment_value_is_checked_by_the_range_of_its_unit() {
    // Each field of SegmentOverrides, set alone to a value outside its unit's range (or NaN),
    // is refused naming that field; inside the range it is accepted.
    // The field names, as serde lists them for an unknown field.
    let err = toml::from_str::<SegmentOverrides>("no_such_field = 1.0")
        .unwrap_err()
        .to_string();
    let listed = &err[err.find("expected one of").expect(&err)..];
    let fields: Vec<String> = listed
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    assert_eq!(fields.len(), 13);
    for field in &fields {
        let (bad, good) = if field.ends_with("_kg") {
            (151.0, 3.0)
        } else {
            (1.3, 0.1)
        };
        for value in [bad, f64::NAN] {
            let text = format!("stature_m = 1.8\nmass_kg = 80.0\n[segments]\n{field} = {value}\n");
            let spec: SubjectSpec = toml::from_str(&text.replace("NaN", "nan")).unwrap();
            let msg = spec.validate("t.toml").unwrap_err().to_string();
            assert!(
                msg.contains(&format!("segments.{field}")),
                "{field} = {value}: {msg}"
            );
        }
        let text = format!("stature_m = 1.8\nmass_kg = 80.0\n[segments]\n{field} = {good}\n");
        let spec: SubjectSpec = toml::from_str(&text).unwrap();
        spec.validate("t.toml").unwrap();
    }
}

#[test]
fn joint_limits_contain_the_standing_posture_and_pseudo_inertia_is_consistent() {
    let model = Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap();
    let q = model.standing_posture();
    for dof in Dof::ALL {
        let (lo, hi) = model.joint_limits[dof.index()];
        assert!(lo < q[dof.index()] && q[dof.index()] < hi, "{dof:?}");
    }
    // Pseudo-inertia: mass, first moments = m·COM (DH frame), and J00 + J11 = I about the
    // distal joint (parallel axis theorem).
    for s in &model.segments {
        let j = s.pseudo_inertia();
        let c = s.com_in_dh_frame();
        assert!((j[3][3] - s.mass_kg).abs() < 1e-12);
        assert!((j[0][3] - s.mass_kg * c[0]).abs() < 1e-12);
        let i_joint = s.inertia_com_kg_m2 + s.mass_kg * (c[0] * c[0] + c[1] * c[1]);
        assert!((j[0][0] + j[1][1] - i_joint).abs() < 1e-12);
    }
}
