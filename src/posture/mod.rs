//! Posture prediction from hand positions without motion capture ([`predict`]).
//!
//! Motion capture (marker and force-plate readers, joint angles from markers, lift events, the
//! measured lift's analysis) lives in [`crate::capture`].

pub mod predict;
pub mod reach;

pub use reach::reach_hand;
