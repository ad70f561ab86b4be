//! The one font every figure uses: DejaVu Sans, embedded in the binary (assets/fonts, licence in
//! assets/fonts/LICENSE-DejaVu.txt), so plotting never depends on system fonts. `$DYNLIFT_FONT`
//! (a TTF/OTF file) overrides it. The font is registered with plotters' ab_glyph text renderer
//! under the family name [`FAMILY`]; SVG and PNG both use it to lay text out.

use std::path::PathBuf;
use std::sync::{Mutex, OnceLock};

use plotters::style::{register_font, FontStyle};

use crate::{Error, Result};

/// The family name figures ask for.
pub const FAMILY: &str = "sans-serif";

/// The bundled DejaVu Sans 2.37 (TrueType).
pub static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The environment variable naming a TTF/OTF font file that replaces the bundled font.
pub const FONT_ENV: &str = "DYNLIFT_FONT";

/// The outcome of the first default registration (bundled or `$DYNLIFT_FONT`), kept so the
/// environment is read and the font parsed once per process.
static DEFAULT: OnceLock<std::result::Result<(), String>> = OnceLock::new();
/// Serialises explicit registrations (a font file given by the caller).
static EXPLICIT: Mutex<()> = Mutex::new(());

/// Register the default font once: `$DYNLIFT_FONT` if set, else the bundled DejaVu Sans. Every
/// figure writer calls this; an unreadable or invalid `$DYNLIFT_FONT` is an input error.
pub fn ensure_font() -> Result<()> {
    let outcome = DEFAULT.get_or_init(|| match std::env::var_os(FONT_ENV) {
        Some(path) if !path.is_empty() => {
            let path = PathBuf::from(path);
            match std::fs::read(&path) {
                Ok(bytes) => register_bytes(bytes)
                    .map_err(|_| format!("{} is not a valid TTF/OTF font file", path.display())),
                Err(e) => Err(format!("{}: {e}", path.display())),
            }
        }
        _ => register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
            .map_err(|_| "the bundled DejaVu Sans did not parse".to_string()),
    });
    outcome
        .clone()
        .map_err(|m| Error::input(format!("${FONT_ENV}"), "font", m))
}

/// Register a caller-supplied TTF/OTF font (e.g. a `--font FILE`), replacing the default for
/// the rest of the process. `source_name` names where the bytes came from, for the error.
pub fn use_font_bytes(bytes: Vec<u8>, source_name: &str) -> Result<()> {
    // Make sure the default registration has happened first, so it cannot later replace this.
    let _ = DEFAULT.get_or_init(|| {
        register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS).map_err(|_| String::new())
    });
    let _guard = EXPLICIT.lock().unwrap_or_else(|e| e.into_inner());
    register_bytes(bytes)
        .map_err(|_| Error::input(source_name, "font", "not a valid TTF/OTF font file"))
}

/// Register owned font bytes; plotters needs `'static` data, so they are leaked (once per
/// registration, a few hundred kB at most per process).
fn register_bytes(bytes: Vec<u8>) -> std::result::Result<(), ()> {
    let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
    register_font(FAMILY, FontStyle::Normal, bytes).map_err(|_| ())
}
