//! OptiTrack Motive CSV export:
//!
//! ```text
//! Format Version,1.23,Take Name,lift01,…,Export Frame Rate,120.000000,…,Length Units,Meters,…
//! (blank)
//! ,Type,Marker,Marker,Marker,…            (or "Type,,Marker,…")
//! ,Name,Skeleton:RSHO,Skeleton:RSHO,…
//! ,ID,1,1,1,…
//! ,,Position,Position,Position,…
//! Frame,Time (Seconds),X,Y,Z,X,Y,Z,…
//! 0,0.000000,0.1021,1.4310,0.0213,…
//! ```
//!
//! Motive 1.x (format 1.0–1.2x) leaves the first two cells of the Type / Name / ID / Position
//! rows empty; newer exports label them. Motive's world is Y up. The header rows are found by
//! their labels wherever the label sits in the first two columns, or else by their content (see
//! `header_roles`); the data start after the row that begins with "Frame". Names may carry an
//! asset prefix (`BODY:RKNE`, `BOX:FARDL`), matched by [`super::names`]. Rigid bodies give a
//! position column block of their own (named as the rigid body) besides rotation columns
//! (quaternion X Y Z W or Euler X Y Z), which are skipped. A file with fewer frame rows than
//! its "Total Exported Frames" (truncated), or more (metadata of another take), is an error
//! naming both counts. Only "Position" columns are read (rotations, marker quality and errors are skipped);
//! a name that appears under several types (e.g. a rigid-body marker and a marker) is read from
//! its first "Marker" columns; a name repeated under one type is an error. Empty cells (or NaN) are
//! missing samples; an infinite coordinate is an error. The metadata's "Export Frame Rate" (else "Capture Frame Rate") must agree
//! with the Time column's median step within 1 %
//! ([`super::MarkerTrial::check_rate_against_times`]); without either, the rate is the Time
//! column's.

use super::{LengthUnit, MarkerTrial};
use crate::{Error, Result};
use std::collections::BTreeMap;

fn split_csv(line: &str) -> Vec<String> {
    // Motive does not quote fields except where a name holds a comma; handle simple quotes.
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    for ch in line.trim_end_matches(['\r', '\n']).chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(ch),
        }
    }
    out.push(cur);
    out.into_iter().map(|s| s.trim().to_string()).collect()
}

fn row_label(row: &[String]) -> String {
    row.iter()
        .take(2)
        .find(|s| !s.is_empty())
        .map(|s| s.to_ascii_lowercase())
        .unwrap_or_default()
}

/// What a header row between the metadata line and the "Frame" row holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Type,
    Name,
    Id,
    Parent,
    Kind,
}

const TYPE_WORDS: [&str; 8] = [
    "marker",
    "rigid body",
    "rigid body marker",
    "bone",
    "bone marker",
    "skeleton",
    "force plate",
    "device",
];

/// The role of each header row: by its label where the first two cells carry one (newer
/// exports), else by its content (Motive 1.x leaves the first two cells empty): the row with
/// "Position"/"Rotation" cells is the kind row, one whose cells are all Motive types (Marker,
/// Rigid Body, …) the type row, one of numbers or hex ids the ID row, and the first remaining
/// row the names.
fn header_roles(rows: &[Vec<String>]) -> Vec<Option<Role>> {
    let data_cells = |r: &Vec<String>| -> Vec<String> {
        r.iter()
            .skip(2)
            .filter(|c| !c.is_empty())
            .map(|c| c.to_ascii_lowercase())
            .collect()
    };
    let mut roles: Vec<Option<Role>> = rows
        .iter()
        .map(|r| match row_label(r).as_str() {
            "type" => Some(Role::Type),
            "name" => Some(Role::Name),
            "id" => Some(Role::Id),
            "parent" => Some(Role::Parent),
            _ => None,
        })
        .collect();
    for (i, r) in rows.iter().enumerate() {
        if roles[i].is_some() {
            continue;
        }
        let cells = data_cells(r);
        if cells.is_empty() {
            continue;
        }
        let has = |role: Role, roles: &[Option<Role>]| roles.contains(&Some(role));
        if !has(Role::Kind, &roles) && cells.iter().any(|c| c == "position" || c == "rotation") {
            roles[i] = Some(Role::Kind);
        } else if !has(Role::Type, &roles) && cells.iter().all(|c| TYPE_WORDS.contains(&c.as_str()))
        {
            roles[i] = Some(Role::Type);
        } else if !has(Role::Id, &roles)
            && cells.iter().all(|c| {
                c.parse::<i64>().is_ok()
                    || c.chars()
                        .all(|ch| ch.is_ascii_hexdigit() || ch == ':' || ch == 'x')
            })
        {
            roles[i] = Some(Role::Id);
        }
    }
    // Names: the labelled row, else the first unlabelled row before the kind row.
    if !roles.contains(&Some(Role::Name)) {
        if let Some(i) =
            (0..rows.len()).find(|&i| roles[i].is_none() && !data_cells(&rows[i]).is_empty())
        {
            roles[i] = Some(Role::Name);
        }
    }
    roles
}

/// Read a Motive CSV export's text. Returns the trial (coordinates as in the file, Y up) and the
/// unit the metadata line declares ("Length Units"), if any.
pub fn read_motive_csv(text: &str, source: &str) -> Result<(MarkerTrial, Option<LengthUnit>)> {
    let not_motive = |why: &str| {
        Error::input(
            source,
            "format",
            format!("not an OptiTrack Motive CSV export: {why}"),
        )
    };
    let lines: Vec<&str> = text.lines().collect();
    let meta = split_csv(
        lines
            .first()
            .ok_or_else(|| not_motive("the file is empty"))?,
    );
    if !meta
        .first()
        .is_some_and(|s| s.eq_ignore_ascii_case("format version"))
    {
        let first = meta.first().map(String::as_str).unwrap_or("");
        // Two exports a lab makes by mistake get their cause named.
        let why = if first.parse::<f64>().is_ok() {
            "the first line is data, not the \"Format Version\" header: the export was made \
             with Motive's \"Header information\" option off, and the marker names are in the \
             header; export again with it on"
        } else if first.to_ascii_lowercase().starts_with("format version;") {
            "the file is separated by semicolons, not commas (a spreadsheet re-saved it with a \
             European locale); export it from Motive again, or save it as comma-separated"
        } else {
            "the first line does not start with \"Format Version\""
        };
        return Err(not_motive(why));
    }
    let meta_value = |key: &str| -> Option<&str> {
        meta.iter()
            .position(|s| s.eq_ignore_ascii_case(key))
            .and_then(|i| meta.get(i + 1))
            .map(String::as_str)
    };
    let declared_units = match meta_value("Length Units") {
        Some(u) => Some(LengthUnit::parse(u).ok_or_else(|| {
            Error::input(
                source,
                "Length Units",
                format!("unknown unit \"{u}\"; expected Meters, Centimeters or Millimeters"),
            )
        })?),
        None => None,
    };
    let meta_rate = meta_value("Export Frame Rate")
        .map(|v| ("Export Frame Rate", v))
        .or_else(|| meta_value("Capture Frame Rate").map(|v| ("Capture Frame Rate", v)))
        .and_then(|(field, v)| Some((field, v.parse::<f64>().ok()?)));

    // Header rows up to the "Frame" row.
    let header_end = lines
        .iter()
        .position(|l| {
            split_csv(l)
                .first()
                .is_some_and(|s| s.eq_ignore_ascii_case("frame"))
        })
        .ok_or_else(|| not_motive("no header row starting with \"Frame\""))?;
    let rows: Vec<Vec<String>> = lines[1..header_end]
        .iter()
        .map(|l| split_csv(l))
        .filter(|r| r.iter().any(|c| !c.is_empty()))
        .collect();
    let roles = header_roles(&rows);
    let find = |role: Role| {
        roles
            .iter()
            .position(|r| *r == Some(role))
            .map(|i| &rows[i])
    };
    let names = find(Role::Name).ok_or_else(|| not_motive("no \"Name\" header row"))?;
    let types = find(Role::Type);
    let kinds = find(Role::Kind).ok_or_else(|| not_motive("no \"Position\" header row"))?;
    let axes = split_csv(lines[header_end]);

    // Column → (name, axis) for position columns; first "Marker"-typed block wins per name.
    let mut columns: BTreeMap<String, [Option<usize>; 3]> = BTreeMap::new();
    let mut chosen_type: BTreeMap<String, String> = BTreeMap::new();
    for (j, axis_label) in axes.iter().enumerate().skip(2) {
        let kind = kinds.get(j).map(String::as_str).unwrap_or("");
        if !kind.eq_ignore_ascii_case("position") {
            continue;
        }
        let axis = match axis_label.to_ascii_uppercase().as_str() {
            "X" => 0,
            "Y" => 1,
            "Z" => 2,
            _ => continue,
        };
        let name = names.get(j).cloned().unwrap_or_default();
        if name.is_empty() {
            continue;
        }
        let ty = types
            .and_then(|t| t.get(j).cloned())
            .unwrap_or_else(|| "Marker".into());
        match chosen_type.get(&name) {
            Some(prev) if prev != &ty => {
                // Prefer plain markers over rigid-body/bone (solved) markers of the same name.
                if !ty.eq_ignore_ascii_case("marker") || prev.eq_ignore_ascii_case("marker") {
                    continue;
                }
                columns.insert(name.clone(), [None; 3]);
                chosen_type.insert(name.clone(), ty.clone());
            }
            Some(_) => {}
            None => {
                chosen_type.insert(name.clone(), ty.clone());
            }
        }
        let slot = columns.entry(name.clone()).or_insert([None; 3]);
        match slot[axis] {
            None => slot[axis] = Some(j),
            // Two blocks of one type under one name: which is the marker cannot be told (the
            // TRC and C3D readers refuse a repeated name too; this one read the first block).
            Some(first) => {
                return Err(Error::input(
                    source,
                    format!("marker {name}"),
                    format!(
                        "the name appears in two {ty} position blocks ({} columns {} and {}); \
                         rename one in Motive or export one of them",
                        ["X", "Y", "Z"][axis],
                        first + 1,
                        j + 1
                    ),
                ))
            }
        }
    }
    let columns: Vec<(String, [usize; 3])> = columns
        .into_iter()
        .filter_map(|(n, c)| Some((n, [c[0]?, c[1]?, c[2]?])))
        .collect();
    if columns.is_empty() {
        return Err(not_motive("no marker position (X, Y, Z) columns"));
    }

    let mut times = Vec::new();
    let mut first_frame = None;
    let mut tracks: Vec<Vec<[f64; 3]>> = vec![Vec::new(); columns.len()];
    for (lineno, line) in lines.iter().enumerate().skip(header_end + 1) {
        if line.trim().is_empty() {
            continue;
        }
        let f = split_csv(line);
        let at = |col: &str| format!("line {}, {col}", lineno + 1);
        let frame: i64 = f[0].parse().map_err(|_| {
            Error::input(
                source,
                at("Frame"),
                format!("\"{}\" is not a frame number", f[0]),
            )
        })?;
        let time: f64 = f
            .get(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::input(source, at("Time"), "missing or not a number"))?;
        first_frame.get_or_insert(frame);
        times.push(time);
        for ((name, cols), track) in columns.iter().zip(tracks.iter_mut()) {
            let mut p = [f64::NAN; 3];
            for k in 0..3 {
                match f.get(cols[k]).map(String::as_str) {
                    None | Some("") => {}
                    Some(s) => {
                        p[k] = super::parse_coordinate(
                            s,
                            source,
                            || at(&format!("marker {name} {}", ["X", "Y", "Z"][k])),
                            "an empty cell",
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
    let promised = meta_value("Total Exported Frames")
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&n| n > 0);
    if let Some(p) = promised {
        if times.len() < p {
            return Err(Error::input(
                source,
                "frames",
                format!(
                    "the file is truncated: it holds {} frame rows but its metadata promises {p} \
                     (Total Exported Frames)",
                    times.len()
                ),
            ));
        }
        if times.len() > p {
            return Err(Error::input(
                source,
                "Total Exported Frames",
                format!(
                    "the metadata says {p} frames but the file holds {} frame rows: the metadata \
                     and the data disagree (two takes joined in one file, or rows added by \
                     hand?); export the take again",
                    times.len()
                ),
            ));
        }
    }
    let rate_hz = match meta_rate {
        Some((_, r)) => r,
        None if times.len() >= 2 => (times.len() - 1) as f64 / (times[times.len() - 1] - times[0]),
        None => return Err(not_motive("no frame rate in the metadata line")),
    };
    let markers = columns.into_iter().map(|(n, _)| n).zip(tracks).collect();
    let trial = MarkerTrial {
        rate_hz,
        times_s: times,
        first_frame: first_frame.unwrap_or(0),
        markers,
        units: declared_units.unwrap_or(LengthUnit::Metres),
        source: source.to_string(),
    };
    if let Some((field, _)) = meta_rate {
        trial.check_rate_against_times(field)?;
    }
    Ok((trial, declared_units))
}
