//! Posture: joint angles from motion-capture markers ([`markers`]) and posture prediction from
//! hand positions without motion capture ([`predict`]).

pub mod markers;
pub mod predict;
