//! Mechanical energy of the body and the box: kinetic (translation of every segment's centre of
//! mass plus its rotation) and gravitational potential (zero at the ground). Used to check the
//! inverse dynamics by the power balance Σ τ·q̇ = dE/dt on motions where no external force does
//! work.

use super::kinematics::{body_motion, JointState};
use crate::model::{Model, SegmentId};
use crate::{Real, GRAVITY_M_S2};

/// Kinetic and potential energy of the body with a box held at the grip, J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy<T> {
    /// Σ ½ m |v_com|² + ½ I_com ψ̇² over the segments, plus ½ m_box |v_hand|², J.
    pub kinetic_j: T,
    /// Σ m g y_com over the segments, plus m_box g y_hand, J (zero at the ground).
    pub potential_j: T,
}

impl<T: Real> Energy<T> {
    /// Total mechanical energy, J.
    pub fn total_j(&self) -> T {
        self.kinetic_j + self.potential_j
    }
}

/// Energy at a state (`state.qdd` is not used) with a box of `box_mass_kg` at the grip.
pub fn energy<T: Real>(model: &Model, state: &JointState<T>, box_mass_kg: T) -> Energy<T> {
    let motion = body_motion(model, state);
    let mut kinetic = T::from(0.0);
    let mut potential = T::from(0.0);
    for id in SegmentId::ALL {
        let s = model.segment(id);
        let c = motion.com(model, id);
        let w = motion.segment(id).psi_d;
        kinetic += (c.v[0] * c.v[0] + c.v[1] * c.v[1]) * (0.5 * s.mass_kg)
            + w * w * (0.5 * s.inertia_com_kg_m2);
        potential += c.p[1] * (s.mass_kg * GRAVITY_M_S2);
    }
    let hand = motion.hand(model);
    kinetic += (hand.v[0] * hand.v[0] + hand.v[1] * hand.v[1]) * box_mass_kg * 0.5;
    potential += hand.p[1] * box_mass_kg * GRAVITY_M_S2;
    Energy {
        kinetic_j: kinetic,
        potential_j: potential,
    }
}
