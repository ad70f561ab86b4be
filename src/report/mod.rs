//! Drawing what the library computed: plots of strength databases, as SVG and PNG from the same
//! drawing code. `report` computes no science; it draws what it is given. Text uses the
//! bundled DejaVu Sans ([`font`]), so no system font is needed.

pub mod font;
mod render;
pub mod strength_plot;
