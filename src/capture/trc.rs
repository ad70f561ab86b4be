//! OpenSim TRC marker files (tab-separated text):
//!
//! ```text
//! PathFileType  4  (X/Y/Z)  walk.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//! 100  100  250  8  mm  100  1  250
//! Frame#  Time  RSHO      RELB      …
//!               X1 Y1 Z1  X2 Y2 Z2  …
//! 1  0.000  …
//! ```
//!
//! Missing samples are empty fields (or "NaN"; an infinite coordinate is an error); a data line
//! cut short leaves its last markers missing. The header's `NumFrames`, when given, must be
//! the number of frame lines (fewer: a truncated file; more: a header of another take). Fields are split at tabs when the line has any,
//! else at runs of spaces. The header's
//! `DataRate` (else `CameraRate`) must agree with the Time column's median step within 1 %
//! ([`super::MarkerTrial::check_rate_against_times`]).

use super::{LengthUnit, MarkerTrial};
use crate::{Error, Result};
use std::collections::BTreeMap;

fn fields(line: &str) -> Vec<&str> {
    let line = line.trim_end_matches(['\r', '\n']);
    if line.contains('\t') {
        line.split('\t').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

/// Read a TRC file's text. Returns the trial (coordinates as in the file) and the unit its
/// header declares, if any. `source` names the file in errors.
pub fn read_trc(text: &str, source: &str) -> Result<(MarkerTrial, Option<LengthUnit>)> {
    let mut lines = text.lines().enumerate();
    let not_trc =
        |why: &str| Error::input(source, "format", format!("not an OpenSim TRC file: {why}"));
    let (_, first) = lines.next().ok_or_else(|| not_trc("the file is empty"))?;
    if !first.trim_start().starts_with("PathFileType") {
        return Err(not_trc(
            "the first line does not start with \"PathFileType\"",
        ));
    }
    let (_, keys_line) = lines.next().ok_or_else(|| not_trc("no header line"))?;
    let (_, values_line) = lines.next().ok_or_else(|| not_trc("no header values"))?;
    let keys = fields(keys_line);
    let values = fields(values_line);
    let header: BTreeMap<String, String> = keys
        .iter()
        .zip(values.iter())
        .map(|(k, v)| (k.to_ascii_lowercase(), v.to_string()))
        .collect();
    let (rate_field, rate_hz): (&str, f64) = header
        .get("datarate")
        .map(|v| ("header DataRate", v))
        .or_else(|| header.get("camerarate").map(|v| ("header CameraRate", v)))
        .and_then(|(field, v)| Some((field, v.parse().ok()?)))
        .ok_or_else(|| not_trc("no numeric DataRate in the header"))?;
    let declared_units = match header.get("units") {
        Some(u) => Some(LengthUnit::parse(u).ok_or_else(|| {
            Error::input(
                source,
                "header Units",
                format!("unknown unit \"{u}\"; expected m, cm or mm"),
            )
        })?),
        None => None,
    };
    let (_, names_line) = lines.next().ok_or_else(|| not_trc("no marker-name line"))?;
    let names_fields = fields(names_line);
    if names_fields.len() < 2 || !names_fields[0].to_ascii_lowercase().starts_with("frame") {
        return Err(not_trc(
            "the marker-name line does not start with \"Frame#\"",
        ));
    }
    let names: Vec<String> = names_fields[2..]
        .iter()
        .filter(|s| !s.is_empty())
        .map(|s| s.to_string())
        .collect();
    if names.is_empty() {
        return Err(not_trc("no marker names"));
    }
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(Error::input(
                source,
                "marker names",
                format!("the name \"{n}\" appears more than once"),
            ));
        }
    }
    if let Some(n) = header
        .get("nummarkers")
        .and_then(|v| v.parse::<usize>().ok())
    {
        if n != names.len() {
            return Err(Error::input(
                source,
                "header NumMarkers",
                format!("says {n} markers but the name line lists {}", names.len()),
            ));
        }
    }
    let mut tracks: Vec<Vec<[f64; 3]>> = vec![Vec::new(); names.len()];
    let mut times = Vec::new();
    let mut first_frame = None;
    for (lineno, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let f = fields(line);
        // The X1/Y1/Z1 line (its first fields are empty or it starts with "X1").
        if times.is_empty() && f.iter().any(|s| s.eq_ignore_ascii_case("x1")) {
            continue;
        }
        let at = |col: &str| format!("line {}, {col}", lineno + 1);
        let frame: f64 = f[0]
            .parse()
            .ok()
            .filter(|v: &f64| v.fract() == 0.0 && v.abs() <= 1e15)
            .ok_or_else(|| {
                Error::input(
                    source,
                    at("Frame#"),
                    format!("\"{}\" is not a frame number (a whole number)", f[0]),
                )
            })?;
        let time: f64 = f
            .get(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::input(source, at("Time"), "missing or not a number"))?;
        if first_frame.is_none() {
            first_frame = Some(frame as i64);
        }
        times.push(time);
        for (m, track) in tracks.iter_mut().enumerate() {
            let mut p = [f64::NAN; 3];
            for (k, c) in p.iter_mut().enumerate() {
                let col = 2 + 3 * m + k;
                match f.get(col).copied() {
                    None | Some("") => {}
                    Some(s) => {
                        *c = super::parse_coordinate(
                            s,
                            source,
                            || at(&format!("marker {} {}", names[m], ["X", "Y", "Z"][k])),
                            "an empty field or NaN",
                        )?;
                    }
                }
            }
            if p.iter().any(|c| !c.is_finite()) {
                p = [f64::NAN; 3];
            }
            track.push(p);
        }
    }
    if let Some(v) = header.get("numframes").filter(|v| !v.is_empty()) {
        let n: usize = v.parse().map_err(|_| {
            Error::input(
                source,
                "header NumFrames",
                format!("\"{v}\" is not a frame count (a whole number ≥ 0)"),
            )
        })?;
        if times.len() < n {
            return Err(Error::input(
                source,
                "frames",
                format!(
                    "the file is truncated: it holds {} frame lines but its header promises {n} \
                     (NumFrames)",
                    times.len()
                ),
            ));
        }
        // More frames than promised: the header is of another take (two files joined, or
        // frames added by hand), so neither count can be trusted.
        if times.len() > n {
            return Err(Error::input(
                source,
                "header NumFrames",
                format!(
                    "says {n} frames but the file holds {} frame lines: the header and the data \
                     disagree (two takes joined in one file, or frames added or removed by hand?); \
                     correct NumFrames or export the take again",
                    times.len()
                ),
            ));
        }
    }
    let markers = names.into_iter().zip(tracks).collect();
    let trial = MarkerTrial {
        rate_hz,
        times_s: times,
        first_frame: first_frame.unwrap_or(1),
        markers,
        units: declared_units.unwrap_or(LengthUnit::Metres),
        source: source.to_string(),
    };
    trial.check_rate_against_times(rate_field)?;
    Ok((trial, declared_units))
}
