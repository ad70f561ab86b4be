//! `/api/analyze`: a motion-capture trial uploaded in the request body (C3D, TRC or Motive
//! CSV, as `dynlift analyze` reads them), parsed in memory, every repetition found analysed.
//! Force plates come with it as `dynlift analyze --plates` takes them: the plates of the
//! uploaded C3D itself (`plate=trial`), or plate files (Motive force-plate CSV, plain CSV, C3D
//! with `FORCE_PLATFORM`) appended to the body after the trial (`plate=BYTES:NAME`, one per
//! file, in order). The answer is `dynlift analyze --json`'s (without figures: nothing is
//! written).

use crate::capture::import::import_trial_bytes;
use crate::capture::plates::read_plates_bytes;
use crate::capture::{
    EventRequest, ImportOptions, ImportedTrial, MarkerFormat, MarkerModelConstants,
    RepetitionSettings, Side,
};
use crate::error::{check_range, Error, Result};
use crate::model::{Model, SubjectSpec};
use crate::strength::StrengthDb;
use serde_json::Value;

/// Source name of the query's options in error messages.
const QUERY: &str = "query";

/// The options of an upload, from the query string (`?format=c3d&mass_kg=80&box_weight_n=98`).
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzeOptions {
    /// The file's format.
    pub format: MarkerFormat,
    /// The file's name as the user's browser gave it (only shown, never opened).
    pub name: String,
    /// Body mass, kg (30–250).
    pub mass_kg: f64,
    /// Stature, m (1.2–2.3); `None`: estimated from the markers' leg length.
    pub stature_m: Option<f64>,
    /// Box weight, N (0–1000, [`crate::lifting::task::MAX_BOX_WEIGHT_N`]).
    pub box_weight_n: f64,
    /// A built-in strength database.
    pub strength: String,
    /// Body side whose markers are used.
    pub side: Side,
    /// Low-pass cutoff, Hz (0–1000; 0 = no filter).
    pub cutoff_hz: f64,
    /// Longest gap filled, s (0–2).
    pub max_gap_s: f64,
    /// Force plates, in the order given (`plate=…`, repeatable; none: no plates).
    pub plates: Vec<PlateSource>,
}

/// Where an upload's force plates come from (the query's `plate=…`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlateSource {
    /// `plate=trial`: the `FORCE_PLATFORM`s of the uploaded C3D trial itself
    /// (`dynlift analyze trial.c3d --plates trial.c3d`).
    Trial,
    /// `plate=BYTES:NAME`: a plate file of `bytes` bytes appended to the body after the trial
    /// (and after the plate files before it); `name` is its file name (`.c3d`: C3D, else CSV
    /// text), only shown, never opened.
    File {
        /// Its length in the body, bytes.
        bytes: usize,
        /// Its file name.
        name: String,
    },
}

/// Most plate files one upload may carry.
pub const MAX_PLATE_FILES: usize = 16;

/// A file name as given by the browser: control characters dropped, at most 100 characters.
fn clean_name(v: &str) -> String {
    v.chars().filter(|c| !c.is_control()).take(100).collect()
}

fn plate_source(v: &str) -> Result<PlateSource> {
    if v == "trial" {
        return Ok(PlateSource::Trial);
    }
    let bad = || {
        Error::input(
            QUERY,
            "plate",
            format!(
                "{v:?}; allowed: trial (the uploaded C3D's own plates) or BYTES:NAME (a plate \
                 file of BYTES bytes appended to the body, e.g. 52000:take_plate.csv)"
            ),
        )
    };
    let (n, name) = v.split_once(':').ok_or_else(bad)?;
    let bytes: usize = n.trim().parse().map_err(|_| bad())?;
    let name = clean_name(name);
    if bytes == 0 || name.trim().is_empty() {
        return Err(bad());
    }
    Ok(PlateSource::File { bytes, name })
}

/// `%XX` and `+` decoding of one query value.
fn decode(text: &str) -> Result<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'+' => out.push(b' '),
            b'%' => {
                let hex = text
                    .get(i + 1..i + 3)
                    .and_then(|h| u8::from_str_radix(h, 16).ok());
                let Some(b) = hex else {
                    return Err(Error::input(QUERY, "query string", "a bad %-escape"));
                };
                out.push(b);
                i += 2;
            }
            b => out.push(b),
        }
        i += 1;
    }
    String::from_utf8(out).map_err(|_| Error::input(QUERY, "query string", "not UTF-8"))
}

fn number(field: &str, text: &str) -> Result<f64> {
    text.trim()
        .parse::<f64>()
        .map_err(|_| Error::input(QUERY, field, format!("{text:?} is not a number")))
}

impl AnalyzeOptions {
    /// Parse and check the query string (`None`: no query).
    pub fn from_query(query: Option<&str>) -> Result<AnalyzeOptions> {
        let mut format = None;
        let mut name = "upload".to_string();
        let mut mass_kg = None;
        let mut stature_m = None;
        let mut box_weight_n = None;
        let mut strength = "default-male".to_string();
        let mut side = Side::Right;
        let mut cutoff_hz = 6.0;
        let mut max_gap_s = 0.1;
        let mut plates = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        for part in query.unwrap_or("").split('&').filter(|p| !p.is_empty()) {
            let (k, v) = part.split_once('=').unwrap_or((part, ""));
            let v = decode(v)?;
            // Only `plate` repeats; a second value of any other option would silently replace
            // the first (as `--mass 80 --mass 81` is an error for the CLI, it is one here).
            if k != "plate" {
                if seen.contains(&k) {
                    return Err(Error::input(
                        QUERY,
                        clean_name(k),
                        "given more than once (only plate may repeat)",
                    ));
                }
                seen.push(k);
            }
            match k {
                "format" => {
                    format = Some(MarkerFormat::parse(&v).ok_or_else(|| {
                        Error::input(
                            QUERY,
                            "format",
                            format!("{v:?} is not a format; allowed: c3d, trc, motive-csv"),
                        )
                    })?)
                }
                "name" => name = clean_name(&v),
                "plate" => {
                    if plates.len() == MAX_PLATE_FILES {
                        return Err(Error::input(
                            QUERY,
                            "plate",
                            format!("more than {MAX_PLATE_FILES} plate sources"),
                        ));
                    }
                    plates.push(plate_source(&v)?);
                }
                "mass_kg" => mass_kg = Some(number(k, &v)?),
                "stature_m" if !v.trim().is_empty() => stature_m = Some(number(k, &v)?),
                "stature_m" => {}
                "box_weight_n" => box_weight_n = Some(number(k, &v)?),
                "strength" => strength = v,
                "side" => {
                    side = match v.as_str() {
                        "right" => Side::Right,
                        "left" => Side::Left,
                        _ => {
                            return Err(Error::input(
                                QUERY,
                                "side",
                                format!("{v:?}; allowed: right, left"),
                            ))
                        }
                    }
                }
                "cutoff_hz" => cutoff_hz = number(k, &v)?,
                "max_gap_s" => max_gap_s = number(k, &v)?,
                _ => {
                    return Err(Error::input(
                        QUERY,
                        clean_name(k),
                        "unknown option; allowed: format, name, mass_kg, stature_m, \
                         box_weight_n, strength, side, cutoff_hz, max_gap_s, plate",
                    ))
                }
            }
        }
        let missing = |f: &str| Error::input(QUERY, f, "missing (required)");
        let format = format.ok_or_else(|| missing("format"))?;
        let mass_kg = check_range(
            QUERY,
            "mass_kg",
            mass_kg.ok_or_else(|| missing("mass_kg"))?,
            crate::model::MASS_RANGE_KG.0,
            crate::model::MASS_RANGE_KG.1,
            "kg",
        )?;
        let box_weight_n = check_range(
            QUERY,
            "box_weight_n",
            box_weight_n.ok_or_else(|| missing("box_weight_n"))?,
            0.0,
            crate::lifting::task::MAX_BOX_WEIGHT_N,
            "N",
        )?;
        if let Some(s) = stature_m {
            let (lo, hi) = crate::model::STATURE_RANGE_M;
            check_range(QUERY, "stature_m", s, lo, hi, "m")?;
        }
        check_range(QUERY, "cutoff_hz", cutoff_hz, 0.0, 1000.0, "Hz")?;
        check_range(QUERY, "max_gap_s", max_gap_s, 0.0, 2.0, "s")?;
        if !crate::strength::BUILTIN_NAMES.contains(&strength.as_str()) {
            return Err(Error::input(
                QUERY,
                "strength",
                format!(
                    "{strength:?} is not a built-in database (the server reads no files); allowed: {}",
                    crate::strength::BUILTIN_NAMES.join(", ")
                ),
            ));
        }
        if plates.contains(&PlateSource::Trial) && format != MarkerFormat::C3d {
            return Err(Error::input(
                QUERY,
                "plate",
                "trial: only a C3D trial carries force plates (give the plate file instead)",
            ));
        }
        Ok(AnalyzeOptions {
            plates,
            format,
            name,
            mass_kg,
            stature_m,
            box_weight_n,
            strength,
            side,
            cutoff_hz,
            max_gap_s,
        })
    }

    fn import(&self, bytes: &[u8], model: &Model) -> Result<ImportedTrial> {
        let mut o = ImportOptions::new(MarkerModelConstants::from_model(model));
        o.side = self.side;
        o.format = Some(self.format);
        o.max_gap_s = self.max_gap_s;
        o.filter_cutoff_hz = (self.cutoff_hz > 0.0).then_some(self.cutoff_hz);
        o.events = EventRequest::Auto(RepetitionSettings::default());
        import_trial_bytes(bytes, &self.name, self.format, &o)
    }
}

fn subject_model(stature_m: f64, mass_kg: f64) -> Result<Model> {
    let spec = SubjectSpec::male(stature_m, mass_kg);
    spec.validate("query (stature_m, mass_kg)")?;
    Model::new(&spec)
}

/// An upload's parts: the trial's bytes, and each plate file's name and bytes.
type BodyParts<'a> = (&'a [u8], Vec<(&'a str, &'a [u8])>);

/// The body split into the trial and its plate files (`plate=BYTES:NAME`, appended in order
/// after the trial).
fn split_body<'a>(bytes: &'a [u8], o: &'a AnalyzeOptions) -> Result<BodyParts<'a>> {
    let sizes: Vec<(&str, usize)> = o
        .plates
        .iter()
        .filter_map(|p| match p {
            PlateSource::File { bytes, name } => Some((name.as_str(), *bytes)),
            PlateSource::Trial => None,
        })
        .collect();
    let appended = sizes
        .iter()
        .try_fold(0usize, |sum, (_, n)| sum.checked_add(*n));
    let trial_len = appended
        .and_then(|a| bytes.len().checked_sub(a))
        .filter(|&t| t > 0)
        .ok_or_else(|| {
            Error::input(
                QUERY,
                "plate",
                format!(
                    "the plate files' sizes ({} bytes in all) leave no trial in the {}-byte body \
                     (the body is the trial, then each plate file in the order given)",
                    appended.map_or("more than usize".to_string(), |a| a.to_string()),
                    bytes.len()
                ),
            )
        })?;
    let (trial, mut rest) = bytes.split_at(trial_len);
    let mut files = Vec::new();
    for (name, n) in sizes {
        let (file, after) = rest.split_at(n);
        files.push((name, file));
        rest = after;
    }
    Ok((trial, files))
}

/// Import the uploaded trial, find its lifts and analyse every repetition, as
/// `dynlift analyze FILE --mass … --box-weight … [--plates …] --json` (the stature, when not
/// given, is estimated from the markers' leg length in two passes, as the CLI does; plates as
/// [`AnalyzeOptions::plates`] says, in that order).
pub fn analyze(bytes: &[u8], o: &AnalyzeOptions) -> Result<Value> {
    if bytes.is_empty() {
        return Err(Error::input(&o.name, "file", "the upload is empty"));
    }
    let (bytes, plate_files) = split_body(bytes, o)?;
    let (trial, model, stature_note) = match o.stature_m {
        Some(s) => {
            let model = subject_model(s, o.mass_kg)?;
            (o.import(bytes, &model)?, model, "given")
        }
        None => {
            let provisional = subject_model(1.75, o.mass_kg)?;
            let first = o.import(bytes, &provisional)?;
            let est = first
                .segment_lengths
                .hip_height_m()
                .map(|h| h * 1.75 / provisional.hip_height_m)
                .unwrap_or(1.75)
                .clamp(1.2, 2.3);
            let model = subject_model(est, o.mass_kg)?;
            (
                o.import(bytes, &model)?,
                model,
                "estimated from the markers",
            )
        }
    };
    let db = StrengthDb::builtin(&o.strength)?;
    let mut plates = Vec::new();
    let mut files = plate_files.into_iter();
    for p in &o.plates {
        plates.push(match p {
            PlateSource::Trial => crate::capture::plates::plates_from_c3d(bytes, &o.name)?,
            PlateSource::File { .. } => {
                let (name, file) = files.next().ok_or_else(|| {
                    Error::Numerical("a plate file went missing from the body".into())
                })?;
                read_plates_bytes(file, name)?
            }
        });
    }
    let cutoff = (o.cutoff_hz > 0.0).then_some(o.cutoff_hz);
    let report = crate::api::capture::analyze_trial(
        &trial,
        &model,
        stature_note,
        &db,
        plates,
        cutoff,
        o.box_weight_n,
        None,
    )?;
    serde_json::to_value(&report)
        .map_err(|e| Error::Numerical(format!("serialising the answer: {e}")))
}
