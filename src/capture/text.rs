//! The text of a lab's text export (TRC, Motive CSV, a plate CSV): UTF-8 when its bytes are
//! UTF-8 (a leading byte-order mark dropped), else Windows-1252, the code page Motive and
//! Cortex write on a Western-European Windows (marker or take names with é, ü, µ). Windows-1252
//! is Latin-1 (ISO 8859-1) but for 0x80–0x9F, where it has printable characters (€, ‚, “, ”,
//! Š, …) instead of C1 control codes; the five bytes it leaves undefined read as the Latin-1
//! control code of the same value, as the WHATWG decoder reads them. A file with control bytes
//! (other than tab, line feed and carriage return) that is not UTF-8 is not text (e.g. a C3D
//! given as `--format trc`) and is refused as before.

use std::borrow::Cow;

/// How a text export's bytes were read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TextEncoding {
    /// Valid UTF-8 (with or without a byte-order mark).
    Utf8,
    /// Not UTF-8: read as Windows-1252 (Latin-1 with printable 0x80–0x9F).
    Windows1252,
}

/// Windows-1252's characters for the bytes 0x80–0x9F (undefined ones: the C1 code itself).
const WINDOWS_1252_80_9F: [char; 32] = [
    '\u{20AC}', '\u{0081}', '\u{201A}', '\u{0192}', '\u{201E}', '\u{2026}', '\u{2020}', '\u{2021}',
    '\u{02C6}', '\u{2030}', '\u{0160}', '\u{2039}', '\u{0152}', '\u{008D}', '\u{017D}', '\u{008F}',
    '\u{0090}', '\u{2018}', '\u{2019}', '\u{201C}', '\u{201D}', '\u{2022}', '\u{2013}', '\u{2014}',
    '\u{02DC}', '\u{2122}', '\u{0161}', '\u{203A}', '\u{0153}', '\u{009D}', '\u{017E}', '\u{0178}',
];

/// One byte as Windows-1252 reads it.
pub fn windows_1252_char(byte: u8) -> char {
    match byte {
        0x80..=0x9F => WINDOWS_1252_80_9F[usize::from(byte - 0x80)],
        _ => char::from(byte),
    }
}

/// `bytes` read as Windows-1252 (every byte is a character).
pub fn decode_windows_1252(bytes: &[u8]) -> String {
    bytes.iter().map(|&b| windows_1252_char(b)).collect()
}

/// The text of an export's `bytes` and how it was read; `None` when they are neither UTF-8
/// nor text in Windows-1252 (a control byte other than tab, LF, CR: a binary file).
pub fn export_text(bytes: &[u8]) -> Option<(Cow<'_, str>, TextEncoding)> {
    if let Ok(text) = std::str::from_utf8(bytes) {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        return Some((Cow::Borrowed(text), TextEncoding::Utf8));
    }
    let binary = bytes
        .iter()
        .any(|&b| (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r')) || b == 0x7F);
    if binary {
        return None;
    }
    Some((
        Cow::Owned(decode_windows_1252(bytes)),
        TextEncoding::Windows1252,
    ))
}

/// The warning a reader gives for a file read as Windows-1252: its names may be mis-read if it
/// was written in another code page.
pub fn windows_1252_warning(source: &str) -> String {
    format!(
        "{source}: not UTF-8 text; read as Windows-1252/Latin-1 (marker and take names with \
         other code pages' characters may read wrongly)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utf8_is_kept_and_latin1_and_windows_1252_are_decoded() {
        assert_eq!(
            export_text("\u{feff}Sujeté".as_bytes()),
            Some((Cow::Borrowed("Sujeté"), TextEncoding::Utf8))
        );
        let (t, e) = export_text(b"Suj\xe9t\xfc \xb5m \x80 \x93x\x94\r\n").unwrap();
        assert_eq!(e, TextEncoding::Windows1252);
        assert_eq!(t, "Sujétü µm € “x”\r\n");
        assert_eq!(windows_1252_char(0x81), '\u{81}');
        assert_eq!(windows_1252_char(0x9F), 'Ÿ');
        assert_eq!(windows_1252_char(0xFF), 'ÿ');
        // Not UTF-8 and with control bytes: not text.
        assert_eq!(export_text(b"\xe9\x00\x01"), None);
        // UTF-8 with a NUL stays UTF-8 (the readers refuse what they cannot read).
        assert!(export_text(b"a\x00").is_some());
    }
}
