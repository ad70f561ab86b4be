//! Drawing what the library computed: figures of a motion prediction and of a study (SPEC §8),
//! and plots of strength databases, as SVG (and PNG where one is promised) from the same
//! drawing code. `report` computes no science; it draws what it is given. Text uses the
//! bundled DejaVu Sans ([`font`]), so no system font is needed.

pub mod figures;
pub mod font;
pub mod held_box;
pub mod html;
mod render;
pub mod strength_plot;

pub use figures::{
    stick_frames, write_prediction_figures, write_study_figure, BodyPointsFrame, StudyFigureRow,
};
pub use held_box::HeldBox;
