//! Sign conventions on drawn postures (what positive means for every joint, SPEC §2) and the
//! 4×4 DH product giving the same points as the planar kinematics.

use dynlift::dynamics::kinematics::{body_points, BodyPoints};
use dynlift::dynamics::recursive_lagrangian::{frame_transforms, planar};
use dynlift::model::{Dof, Model, SubjectSpec, NDOF};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::FRAC_PI_2;

fn model() -> Model {
    Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap()
}

/// Points after turning `dof` by +0.2 rad from `q`, and before.
fn nudge(m: &Model, q: [f64; NDOF], dof: Dof) -> (BodyPoints, BodyPoints) {
    let mut q1 = q;
    q1[dof.index()] += 0.2;
    (body_points(m, &q), body_points(m, &q1))
}

fn positive(m: &Model, dof: Dof) -> &'static str {
    m.joint_anatomy(dof).unwrap().positive
}

#[test]
fn standing_posture_is_upright_with_flat_feet() {
    let m = model();
    let p = body_points(&m, &m.standing_posture());
    let h = m.subject.stature_m;
    for (name, pt) in [("heel", p.heel), ("mtp", p.mtp), ("toe", p.toe)] {
        assert!(pt[1].abs() < 1e-12, "{name} at height {}", pt[1]);
    }
    assert!(p.heel[0] < p.ankle[0] && p.ankle[0] < p.mtp[0] && p.mtp[0] < p.toe[0]);
    // Straight legs, hip over ankle; spine up; arms hanging below the shoulder.
    assert!(p.knee[0].abs() < 1e-12 && p.ankle[0].abs() < 1e-12 && p.shoulder[0].abs() < 1e-12);
    assert!(p.hand[0].abs() < 1e-12 && p.hand[1] < p.elbow[1] && p.elbow[1] < p.shoulder[1]);
    assert!(
        (p.hip[1] / h - 0.53).abs() < 0.01,
        "hip at {} H",
        p.hip[1] / h
    );
    assert!(
        (p.shoulder[1] / h - 0.818).abs() < 1e-9,
        "shoulder at {} H",
        p.shoulder[1] / h
    );
}

#[test]
fn positive_rotation_of_each_joint_moves_the_body_as_documented() {
    let m = model();
    let stand = m.standing_posture();

    // β: the whole upper body tips forward, the legs swing back.
    let (a, b) = nudge(&m, stand, Dof::Beta);
    assert!(b.shoulder[0] > a.shoulder[0] && b.knee[0] < a.knee[0]);

    // q1: the shoulder moves forward = trunk flexion.
    let (a, b) = nudge(&m, stand, Dof::Spine);
    assert!(b.shoulder[0] > a.shoulder[0] + 0.05);
    assert_eq!(b.knee, a.knee);
    assert_eq!(positive(&m, Dof::Spine), "flexion");

    // q2: the hanging arm swings backward = shoulder extension.
    let (a, b) = nudge(&m, stand, Dof::Shoulder);
    assert!(b.elbow[0] < a.elbow[0] - 0.03);
    assert_eq!(positive(&m, Dof::Shoulder), "extension");
    // Arms forward (q2 = −90°) is shoulder flexion: the hand is in front at shoulder height.
    let mut fwd = stand;
    fwd[Dof::Shoulder.index()] = -FRAC_PI_2;
    let p = body_points(&m, &fwd);
    assert!(p.hand[0] > 0.5 && (p.hand[1] - p.shoulder[1]).abs() < 1e-12);

    // q3: from a 90° flexed elbow (forearm forward), positive q3 lowers the hand = extension.
    let mut bent = stand;
    bent[Dof::Elbow.index()] = -FRAC_PI_2;
    let p = body_points(&m, &bent);
    assert!(p.hand[0] > p.elbow[0] + 0.3 && (p.hand[1] - p.elbow[1]).abs() < 1e-12);
    let (a, b) = nudge(&m, bent, Dof::Elbow);
    assert!(b.hand[1] < a.hand[1] - 0.03);
    assert_eq!(positive(&m, Dof::Elbow), "extension");

    // q4: the knee moves backward = hip extension.
    let (a, b) = nudge(&m, stand, Dof::Hip);
    assert!(b.knee[0] < a.knee[0] - 0.05);
    assert_eq!(b.shoulder, a.shoulder);
    assert_eq!(positive(&m, Dof::Hip), "extension");

    // q5: the ankle moves backward = knee flexion.
    let (a, b) = nudge(&m, stand, Dof::Knee);
    assert!(b.ankle[0] < a.ankle[0] - 0.05 && b.knee == a.knee);
    assert_eq!(positive(&m, Dof::Knee), "flexion");

    // q6: with the shank fixed the front of the foot goes down = plantarflexion.
    let (a, b) = nudge(&m, stand, Dof::Ankle);
    assert!(b.mtp[1] < a.mtp[1] - 0.01 && b.toe[1] < a.toe[1]);
    assert_eq!(positive(&m, Dof::Ankle), "plantarflexion");

    // q7: the toe tip goes down relative to the MTP joint = toe flexion.
    let (a, b) = nudge(&m, stand, Dof::Mtp);
    assert!(b.toe[1] < a.toe[1] - 0.005 && b.mtp == a.mtp);
    assert_eq!(positive(&m, Dof::Mtp), "flexion");
}

#[test]
fn anatomical_angles_are_zero_when_standing_and_flexion_positive() {
    let m = model();
    let stand = m.standing_posture();
    for dof in Dof::BODY {
        let an = m.joint_anatomy(dof).unwrap();
        assert!(
            an.flexion_angle(stand[dof.index()]).abs() < 1e-12,
            "{dof:?}"
        );
    }
    // Knee and trunk flex with positive q, hip/shoulder/elbow with negative q; ankle dorsiflexes
    // (toes up) with negative q6.
    let flexing = [
        (Dof::Spine, 0.3),
        (Dof::Shoulder, -0.3),
        (Dof::Elbow, -0.3),
        (Dof::Hip, -0.3),
        (Dof::Knee, 0.3),
        (Dof::Ankle, -0.3),
    ];
    for (dof, dq) in flexing {
        let an = m.joint_anatomy(dof).unwrap();
        let q = stand[dof.index()] + dq;
        assert!((an.flexion_angle(q) - 0.3).abs() < 1e-12, "{dof:?}");
        assert!(an.direction_name(dq).ends_with(if dof == Dof::Ankle {
            "dorsiflexion"
        } else {
            "flexion"
        }));
    }
}

#[test]
fn dh_product_gives_the_planar_points() {
    let m = model();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..200 {
        let q: [f64; NDOF] = std::array::from_fn(|i| {
            if i < 2 {
                rng.random_range(-0.5..0.5)
            } else {
                rng.random_range(-3.0..3.0)
            }
        });
        let a = frame_transforms(&m, &q);
        let p = body_points(&m, &q);
        let origin = |i: usize| planar(&[a[i][0][3], a[i][1][3], a[i][2][3], 1.0]);
        let pairs = [
            (Dof::Beta, p.hip),
            (Dof::Spine, p.shoulder),
            (Dof::Shoulder, p.elbow),
            (Dof::Elbow, p.hand),
            (Dof::Hip, p.knee),
            (Dof::Knee, p.ankle),
            (Dof::Ankle, p.mtp),
            (Dof::Mtp, p.toe),
        ];
        for (dof, pt) in pairs {
            let o = origin(dof.index());
            assert!(
                (o[0] - pt[0]).abs() < 1e-12 && (o[1] - pt[1]).abs() < 1e-12,
                "{dof:?}"
            );
            // The lateral coordinate stays 0: the model is planar.
            assert!(a[dof.index()][0][3].abs() < 1e-12);
        }
    }
}
