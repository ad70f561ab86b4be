//! One drawing, any backend: every figure is drawn by the same code onto an SVG and, where a PNG
//! is promised (the study figures, the strength plots), a PNG backend. Both are rendered in
//! memory and then written, so a write failure is an [`Error::Io`] on the file and a drawing
//! failure an [`Error::Numerical`] naming it.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::font;
use crate::{Error, Result};

/// A figure that can draw itself on any plotters backend.
pub(crate) trait Figure {
    /// Width and height, px (the SVG uses the same user units).
    fn size(&self) -> (u32, u32);
    /// Draw onto `root` (already sized); errors are messages.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>;

    /// Draw onto `rgb`, an RGB8 bitmap of [`Figure::size`] (the PNG's pixels): by default
    /// [`Figure::draw`] on one bitmap backend; a figure of independent panels may draw them in
    /// parallel to the same pixels.
    fn draw_rgb(&self, rgb: &mut [u8]) -> std::result::Result<(), String> {
        draw_on_bitmap(self, rgb)
    }
}

/// [`Figure::draw`] on one bitmap backend over `rgb` (RGB8, [`Figure::size`]): the default
/// [`Figure::draw_rgb`], and the reference a figure's own `draw_rgb` must equal.
pub(crate) fn draw_on_bitmap<F: Figure + ?Sized>(
    fig: &F,
    rgb: &mut [u8],
) -> std::result::Result<(), String> {
    let (w, h) = fig.size();
    let root = BitMapBackend::with_buffer(rgb, (w, h)).into_drawing_area();
    fig.draw(&root)?;
    root.present().map_err(msg)
}

/// A plotters drawing error as text.
pub(crate) fn msg<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// The SVG text of `fig` (`name` names it in errors).
pub(crate) fn render_svg(name: &str, fig: &impl Figure) -> Result<String> {
    let (w, h) = fig.size();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        let failed = |m: String| Error::Numerical(format!("{name}: drawing failed: {m}"));
        fig.draw(&root).map_err(failed)?;
        root.present().map_err(|m| failed(msg(m)))?;
    }
    Ok(svg)
}

/// Write `<stem>.svg` and `<stem>.png` of `fig` into `dir` (created if missing). The two
/// drawings are made in parallel (on the caller's rayon pool, so a study's worker threads share
/// them), and the PNG is filtered with Paeth on every row rather than the adaptive choice of
/// five: on the largest plot (torques) a quarter less time for 2 % more bytes, on the small
/// ones about the same (BENCHMARKS.md).
pub(crate) fn write_svg_png(
    dir: &Path,
    stem: &str,
    fig: &(impl Figure + Sync),
) -> Result<Vec<PathBuf>> {
    font::ensure_font()?;
    crate::files::atomic::create_dir(dir)?;
    let svg_path = dir.join(format!("{stem}.svg"));
    let png_path = dir.join(format!("{stem}.png"));
    let (svg, png) = rayon::join(
        || render_svg(&svg_path.display().to_string(), fig),
        || render_png(&png_path, fig),
    );
    crate::files::write_atomic(&svg_path, svg?.as_bytes())?;
    crate::files::write_atomic(&png_path, &png?)?;
    Ok(vec![svg_path, png_path])
}

/// The PNG bytes of `fig` (`path` names it in errors).
fn render_png(path: &Path, fig: &impl Figure) -> Result<Vec<u8>> {
    let (w, h) = fig.size();
    let failed = |m: String| Error::Numerical(format!("{}: drawing failed: {m}", path.display()));
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    fig.draw_rgb(&mut rgb).map_err(failed)?;
    let mut png = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new_with_quality(
            &mut png,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Paeth,
        ),
        &rgb,
        w,
        h,
        image::ColorType::Rgb8,
    )
    .map_err(|e| failed(e.to_string()))?;
    Ok(png)
}
