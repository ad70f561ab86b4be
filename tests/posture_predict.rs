//! Posture prediction (`dynlift::posture::predict`): every constraint re-checked here by forward
//! kinematics and by the static ZMP computed as the ground projection of the whole-body + box
//! centre of mass (a different algorithm from the Newton–Euler ZMP the predictor uses); the
//! strategies differ as described; targets that cannot be met are input errors.

use dynlift::dynamics::feet_fixed::full_state;
use dynlift::dynamics::kinematics::{body_points, center_of_mass};
use dynlift::model::{Dof, Model, SegmentId, SubjectSpec};
use dynlift::posture::predict::{predict_posture, PostureOptions, PosturePrediction, Strategy};
use dynlift::GRAVITY_M_S2;

fn model() -> Model {
    Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap()
}

/// The six joints of a posture prediction's angles, in their order.
const JOINTS: [Dof; 6] = Dof::DRIVEN;

/// Check a prediction's constraints from its six angles alone.
fn assert_meets_constraints(m: &Model, p: &PosturePrediction, target: [f64; 2], box_n: f64) {
    let opts = PostureOptions::default();
    let q = full_state(m, &p.q, &[0.0; 6], &[0.0; 6]).q;
    let pts = body_points(m, &q);
    // Hand on target.
    let err = (pts.hand[0] - target[0]).hypot(pts.hand[1] - target[1]);
    assert!(
        err < 1e-5,
        "{:?}: hand {:?} vs target {target:?}",
        p.strategy,
        pts.hand
    );
    // Feet flat, ankle at z = 0.
    for s in [pts.heel, pts.mtp, pts.toe] {
        assert!(s[1].abs() < 1e-9, "sole point above ground: {s:?}");
    }
    assert!(pts.ankle[0].abs() < 1e-9);
    // Static ZMP = projection of the centre of mass of body + box.
    let body_mass = m.total_mass_kg();
    let box_mass = box_n / GRAVITY_M_S2;
    let com = center_of_mass(m, &q);
    let zmp = (body_mass * com[0] + box_mass * pts.hand[0]) / (body_mass + box_mass);
    assert!(
        (zmp - p.zmp_z_m).abs() < 1e-6,
        "ZMP from COM {zmp} vs reported {}",
        p.zmp_z_m
    );
    let margin = opts.zmp_margin_m - 1e-6;
    assert!(
        zmp >= pts.heel[0] + margin && zmp <= pts.toe[0] - margin,
        "{:?}: ZMP {zmp} outside FSR {:?}",
        p.strategy,
        (pts.heel[0], pts.toe[0])
    );
    // Joint limits.
    for (j, d) in JOINTS.iter().enumerate() {
        let (lo, hi) = m.joint_limits[d.index()];
        assert!(
            p.q[j] >= lo - 1e-9 && p.q[j] <= hi + 1e-9,
            "{d:?} {}",
            p.q[j]
        );
    }
    // Box clear of the body: circle centres placed on the joint-to-joint lines.
    let r_box = 0.5 * opts.box_depth_m;
    for c in &m.collision_circles {
        let (a, b) = match c.centre.segment {
            SegmentId::Spine => (pts.hip, pts.shoulder),
            SegmentId::Thigh => (pts.hip, pts.knee),
            SegmentId::Shank => (pts.knee, pts.ankle),
            other => panic!("unexpected circle segment {other:?}"),
        };
        assert_eq!(c.centre.perp_m, 0.0);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let s = c.centre.along_m / len;
        let centre = [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])];
        let d = (pts.hand[0] - centre[0]).hypot(pts.hand[1] - centre[1]);
        assert!(
            d >= r_box + c.radius_m - 1e-6,
            "{:?}: box overlaps {} ({d} < {})",
            p.strategy,
            c.centre.name,
            r_box + c.radius_m
        );
    }
    // The box is in front of the knees (the topological choice of the start).
    assert!(
        pts.hand[0] > pts.knee[0],
        "{:?}: hands behind the knees",
        p.strategy
    );
    assert!(p.checks.satisfied);
}

#[test]
fn floor_postures_meet_their_constraints() {
    let m = model();
    // Start positions of SPEC §7 subjects 1, 8, 10, 15 with their box weights.
    for (target, w) in [
        ([0.428, 0.070], 343.98),
        ([0.514, 0.077], 233.73),
        ([0.528, 0.050], 233.73),
        ([0.393, 0.067], 167.58),
    ] {
        for s in [Strategy::Squat, Strategy::Stoop, Strategy::Mixed] {
            let p = predict_posture(&m, target, s, w).unwrap_or_else(|e| panic!("{s:?}: {e}"));
            assert_meets_constraints(&m, &p, target, w);
        }
    }
}

#[test]
fn upright_postures_meet_their_constraints_and_stand() {
    let m = model();
    for (target, w) in [
        ([0.323, 0.980], 343.98),
        ([0.581, 1.144], 233.73),
        ([0.493, 1.21], 233.73),
    ] {
        let p = predict_posture(&m, target, Strategy::Upright, w).unwrap();
        assert_meets_constraints(&m, &p, target, w);
        let knee = p.flexion_deg[4];
        assert!(knee.abs() < 15.0, "upright knee flexion {knee}°");
        assert!(
            p.trunk_inclination_deg.abs() < 20.0,
            "{}",
            p.trunk_inclination_deg
        );
    }
}

#[test]
fn squat_and_stoop_differ_as_described() {
    let m = model();
    let target = [0.45, 0.08];
    let get = |s| predict_posture(&m, target, s, 233.73).unwrap();
    let (squat, stoop, mixed) = (
        get(Strategy::Squat),
        get(Strategy::Stoop),
        get(Strategy::Mixed),
    );
    let (spine, knee, ankle) = (0, 4, 5);
    // Squat: large knee flexion and ankle dorsiflexion; stoop: knees nearly straight.
    assert!(squat.flexion_deg[knee] > 90.0, "{:?}", squat.flexion_deg);
    assert!(stoop.flexion_deg[knee] < 30.0, "{:?}", stoop.flexion_deg);
    assert!(squat.flexion_deg[ankle] > stoop.flexion_deg[ankle] + 10.0);
    // Stoop: larger spine flexion and trunk inclination.
    assert!(stoop.flexion_deg[spine] > squat.flexion_deg[spine] + 15.0);
    assert!(stoop.trunk_inclination_deg > squat.trunk_inclination_deg + 30.0);
    // Mixed lies between them in knee and spine flexion.
    for j in [spine, knee] {
        let (a, b) = (squat.flexion_deg[j], stoop.flexion_deg[j]);
        let x = mixed.flexion_deg[j];
        assert!(x > a.min(b) && x < a.max(b), "joint {j}: {a} {x} {b}");
    }
}

#[test]
fn unreachable_target_is_an_input_error() {
    let m = model();
    // Beyond the stretched chain.
    let e = predict_posture(&m, [1.45, 0.07], Strategy::Squat, 100.0).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("reach"), "{e}");
    // Within the chain's length but not with the feet flat and the body in balance.
    let e = predict_posture(&m, [1.1, 0.07], Strategy::Stoop, 200.0).unwrap_err();
    let text = e.to_string();
    assert!(e.is_input(), "{text}");
    assert!(
        ["hand position", "ZMP", "collision"]
            .iter()
            .any(|w| text.contains(w)),
        "error names no constraint: {text}"
    );
    // Out of range.
    assert!(predict_posture(&m, [0.4, -0.1], Strategy::Squat, 0.0).is_err());
}

#[test]
fn prediction_is_deterministic() {
    let m = model();
    let a = predict_posture(&m, [0.44, 0.10], Strategy::Mixed, 200.0).unwrap();
    let b = predict_posture(&m, [0.44, 0.10], Strategy::Mixed, 200.0).unwrap();
    assert_eq!(a.q, b.q);
}
