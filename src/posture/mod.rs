//! Posture prediction from hand positions without motion capture ([`predict`]).
//!
//! Motion capture (marker and force-plate readers, joint angles from markers, lift events, the
//! measured lift's analysis) lives in [`crate::capture`]; `capture` is kept as an alias
//! of it so existing code keeps compiling.

pub use crate::capture as markers;
pub mod predict;
pub mod reach;

pub use reach::reach_hand;
