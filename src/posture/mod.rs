//! Posture: joint angles from motion-capture markers (posture prediction from hand positions
//! comes beside it later).

pub mod markers;
