//! Static standing: the GRF carries the weight and the ZMP is the ground projection of the
//! centre of mass (body, then body + box). Expected values come from statics, not from the
//! inverse-dynamics code.

use dynlift::dynamics::kinematics::{body_points, center_of_mass};
use dynlift::dynamics::{inverse_dynamics, JointState};
use dynlift::model::{Dof, Model, SubjectSpec};
use dynlift::GRAVITY_M_S2;
use std::f64::consts::FRAC_PI_2;

fn model() -> Model {
    Model::new(&SubjectSpec::male(1.808, 82.17)).unwrap()
}

#[test]
fn standing_with_arms_hanging_puts_the_weight_over_the_com() {
    let m = model();
    let q = m.standing_posture();
    let id = inverse_dynamics(&m, &JointState::at_rest(q), 0.0);
    let weight = 82.17 * GRAVITY_M_S2;
    assert!((id.grf.force_n[1] - weight).abs() < 1e-9 * weight);
    assert!(id.grf.force_n[0].abs() < 1e-9);
    let com = center_of_mass(&m, &q);
    assert!(
        (id.grf.zmp_z_m - com[0]).abs() < 1e-12,
        "{} vs {}",
        id.grf.zmp_z_m,
        com[0]
    );
    // The COM lies over the foot, between heel and toe.
    let p = body_points(&m, &q);
    assert!(p.heel[0] < id.grf.zmp_z_m && id.grf.zmp_z_m < p.toe[0]);
    assert!(!id.grf.lifts_off);
}

#[test]
fn a_box_held_in_front_moves_the_zmp_forward_by_its_moment() {
    let m = model();
    let mut q = m.standing_posture();
    q[Dof::Shoulder.index()] = -FRAC_PI_2; // shoulder flexion 90°: arms forward, horizontal
    let body_kg = m.total_mass_kg();
    let box_kg = 15.0;
    let without = inverse_dynamics(&m, &JointState::at_rest(q), 0.0);
    let with = inverse_dynamics(&m, &JointState::at_rest(q), box_kg);
    let g = GRAVITY_M_S2;
    assert!((with.grf.force_n[1] - (body_kg + box_kg) * g).abs() < 1e-9);
    assert!(with.grf.force_n[0].abs() < 1e-9);
    let com = center_of_mass(&m, &q);
    let hand = body_points(&m, &q).hand;
    // Arms forward: the hand is in front of the shoulder by the arm length, at shoulder height.
    assert!(hand[0] > 0.5, "hand at {hand:?}");
    assert!((without.grf.zmp_z_m - com[0]).abs() < 1e-12);
    let shift = box_kg * g * (hand[0] - com[0]) / ((body_kg + box_kg) * g);
    assert!(
        (with.grf.zmp_z_m - without.grf.zmp_z_m - shift).abs() < 1e-12,
        "shift {} expected {shift}",
        with.grf.zmp_z_m - without.grf.zmp_z_m
    );
    // Holding the box statically needs shoulder flexion torque (negative model torque) equal
    // to the box moment plus the arm's own.
    let tau_sh = with.tau[Dof::Shoulder.index()] - without.tau[Dof::Shoulder.index()];
    let shoulder = body_points(&m, &q).shoulder;
    assert!((tau_sh + box_kg * g * (hand[0] - shoulder[0])).abs() < 1e-9);
}
