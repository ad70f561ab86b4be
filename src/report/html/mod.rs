//! A report a safety engineer can read: one self-contained HTML file (inline CSS, inline SVG, a
//! little vanilla JavaScript; no network, no external scripts or fonts) with the task, dynlift's
//! answer in one line, the predicted lift animated (box, ground reaction at the ZMP, foot support
//! region; play/pause and a scrubber), the figures, each joint's own required z, the revised NIOSH
//! lifting equation for the same task beside dynlift's answer, and the solver's status and
//! timings. A study report has the table of all subjects and each subject's figures.
//!
//! The generators take plain data ([`PredictionReport`], [`StudyReport`]); reading result
//! directories is `crate::files::result_dir`. The key numbers are also written as `data-*`
//! attributes (`#answer`, `#niosh`) so that tools and tests can read them from the DOM.

mod animation;
mod page;
mod prediction;
mod study;

pub use animation::AnimationFrame;
pub use page::escape;
pub use prediction::{prediction_html, Answer, LimitSpan, PredictionReport, SolverInfo};
pub use study::{study_html, StudyReport, StudySubject};
