//! C3D files, read with the `c3dio` crate (pure Rust; integer and float point data, Intel/DEC/
//! SGI byte orders). A sample is missing when its residual word is negative (the C3D rule) or
//! its coordinates are exactly (0, 0, 0) (what several exporters write for gaps). Units come
//! from POINT:UNITS, labels from POINT:LABELS (trimmed; a "Subject:" prefix is kept and
//! matched by [`super::names`]).
//!
//! `c3dio` 0.8 indexes the byte buffer without checking every offset, so a corrupt file could
//! panic inside it; the call is wrapped in `catch_unwind` and such a file is reported as "not a
//! valid C3D file" (the panic message may still be printed by the default panic hook).

use super::{LengthUnit, MarkerTrial};
use crate::{Error, Result};
use std::collections::BTreeMap;

/// Read a C3D file's bytes. Returns the trial (coordinates as in the file) and the unit
/// POINT:UNITS declares, if any.
pub fn read_c3d(bytes: &[u8], source: &str) -> Result<(MarkerTrial, Option<LengthUnit>)> {
    let not_c3d =
        |why: String| Error::input(source, "format", format!("not a valid C3D file: {why}"));
    if bytes.len() < 1024 {
        return Err(not_c3d(format!(
            "{} bytes is shorter than a header and parameter block",
            bytes.len()
        )));
    }
    if bytes[1] != 0x50 {
        return Err(not_c3d(
            "the header's second byte is not the C3D key 0x50".into(),
        ));
    }
    let first_param_block = bytes[0] as usize;
    if first_param_block < 2 || bytes.len() < 512 * first_param_block {
        return Err(not_c3d(format!(
            "parameter block number {first_param_block} is out of the file"
        )));
    }
    let parsed = std::panic::catch_unwind(|| c3dio::C3d::from_bytes(bytes).map_err(Box::new));
    let c3d = match parsed {
        Ok(Ok(c)) => c,
        Ok(Err(e)) => return Err(not_c3d(format!("{e:?}"))),
        Err(_) => {
            return Err(not_c3d(
                "the reader could not parse it (corrupt or truncated)".into(),
            ))
        }
    };
    let points = &c3d.points;
    let rate_hz = f64::from(points.frame_rate);
    let units_text: String = points.units.iter().collect();
    let declared = if units_text.trim().trim_matches('\0').is_empty() {
        None
    } else {
        Some(LengthUnit::parse(&units_text).ok_or_else(|| {
            Error::input(
                source,
                "POINT:UNITS",
                format!(
                    "unknown unit \"{}\"; expected m, cm or mm",
                    units_text.trim()
                ),
            )
        })?)
    };
    let frames = points.rows();
    let n_markers = points.cols();
    let mut markers = BTreeMap::new();
    for m in 0..n_markers {
        let label = points
            .labels
            .get(m)
            .map(|s| s.trim().trim_matches('\0').to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| format!("POINT{}", m + 1));
        let mut track = Vec::with_capacity(frames);
        for i in 0..frames {
            let mp = points.points[(i, m)];
            let p = [
                f64::from(mp.point[0]),
                f64::from(mp.point[1]),
                f64::from(mp.point[2]),
            ];
            let missing =
                mp.residual < 0.0 || p == [0.0, 0.0, 0.0] || p.iter().any(|c| !c.is_finite());
            track.push(if missing { [f64::NAN; 3] } else { p });
        }
        if markers.insert(label.clone(), track).is_some() {
            return Err(Error::input(
                source,
                "POINT:LABELS",
                format!("the label \"{label}\" appears more than once"),
            ));
        }
    }
    let first_frame = i64::from(points.first_frame.max(1));
    let times_s = (0..frames)
        .map(|i| (first_frame - 1 + i as i64) as f64 / rate_hz)
        .collect();
    Ok((
        MarkerTrial {
            rate_hz,
            times_s,
            first_frame,
            markers,
            units: declared.unwrap_or(LengthUnit::Metres),
            source: source.to_string(),
        },
        declared,
    ))
}
