//! The whole import in one call, for the CLI: read → units → marker map → gap filling →
//! sagittal frame → low-pass filter → planar projection → joint angles, segment lengths, events.

use super::angles::{
    joint_angles_from_markers, MarkerModelConstants, PlanarLandmarks, PostureFromMarkers,
};
use super::events::{detect_lifts, LiftEvents, LiftSignal, RepetitionSettings};
use super::filter::ZeroLagButterworth;
use super::gaps::{fill_gaps, GapFill};
use super::names::{Landmark, MarkerMap, Side};
use super::sagittal::{detect_sagittal_frame, SagittalFrame, SignedAxis};
use super::segments::{estimate_segment_lengths, MarkerSegmentLengths};
use super::text::{export_text, windows_1252_warning, TextEncoding};
use super::units::{resolve_units, LengthUnit};
use super::{c3d, motive, trc, MarkerTrial};
use crate::{Error, Result};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

/// A marker file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MarkerFormat {
    /// C3D (binary).
    C3d,
    /// OpenSim TRC (text).
    Trc,
    /// OptiTrack Motive CSV export.
    MotiveCsv,
}

impl MarkerFormat {
    /// Parse "c3d", "trc", "motive-csv"; `None` otherwise.
    pub fn parse(text: &str) -> Option<Self> {
        match text.to_ascii_lowercase().as_str() {
            "c3d" => Some(Self::C3d),
            "trc" => Some(Self::Trc),
            "motive-csv" | "motive" | "csv" => Some(Self::MotiveCsv),
            _ => None,
        }
    }

    /// The format a file name's extension suggests (.c3d, .trc, .csv).
    pub fn from_extension(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "c3d" => Some(Self::C3d),
            "trc" => Some(Self::Trc),
            "csv" => Some(Self::MotiveCsv),
            _ => None,
        }
    }
}

/// Which lift events to report.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum EventRequest {
    /// No events.
    #[default]
    None,
    /// Find every lift (see [`super::events::detect_lifts`]): from the box markers if the trial
    /// has any, else from the wrist.
    Auto(RepetitionSettings),
    /// Given as frame numbers as the file counts them (mid defaults to halfway in time).
    Frames {
        /// Start frame number.
        start: i64,
        /// Mid frame number, if given: strictly between start and end, and at most
        /// [`MID_FRAME_TOLERANCE_FRACTION`] of the lift's duration or one frame interval
        /// (the larger) from its halfway time, since a task tracks its mid posture at T/2.
        mid: Option<i64>,
        /// End frame number.
        end: i64,
    },
    /// Given as a time window, s (the frames nearest the times).
    Window {
        /// Start time, s.
        start_s: f64,
        /// End time, s.
        end_s: f64,
    },
}

/// How far a mid frame given by hand ([`EventRequest::Frames`]) may lie from the lift's halfway
/// time, as a fraction of the lift's duration (or one frame interval, if that is larger): 2 %.
/// A task tracks its mid posture (`postures.mid`) at t = T/2 (SPEC, constraint 8;
/// docs/METHOD.md) and has no field for another time, so a posture taken elsewhere would be
/// tracked where the subject was not in it.
pub const MID_FRAME_TOLERANCE_FRACTION: f64 = 0.02;

/// Options of [`import_trial`]; `ImportOptions::new(constants)` gives the documented defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportOptions {
    /// File format; `None` = from the extension.
    pub format: Option<MarkerFormat>,
    /// Marker names; `None` = the defaults of `side`.
    pub marker_map: Option<MarkerMap>,
    /// Body side whose markers are used (default right).
    pub side: Side,
    /// Lab axis pointing up; `None` = detect.
    pub up: Option<SignedAxis>,
    /// Lab axis pointing forward; `None` = detect from heel → toe.
    pub forward: Option<SignedAxis>,
    /// Length unit of the file; `None` = header, checked against the magnitudes.
    pub units: Option<LengthUnit>,
    /// Longest gap filled by interpolation, s (default 0.1).
    pub max_gap_s: f64,
    /// Low-pass cutoff (per pass; the pair's gain there is 0.5), Hz; `None` = no filter
    /// (default 6 Hz).
    pub filter_cutoff_hz: Option<f64>,
    /// Events to report (default none).
    pub events: EventRequest,
    /// Which detected lift is `events` (1-based; default 1).
    pub rep: usize,
    /// Box marker names; `None` = every marker whose name or asset prefix starts with "box"
    /// (case-insensitive), e.g. `BOX:FARDL` or a rigid body `Box`.
    pub box_markers: Option<Vec<String>>,
    /// Model constants for the joint angles.
    pub constants: MarkerModelConstants,
}

impl ImportOptions {
    /// Defaults: format from extension, default marker names, right side, axes detected, units
    /// from the header, gaps ≤ 0.1 s filled, 6 Hz zero-lag low-pass, no events.
    pub fn new(constants: MarkerModelConstants) -> Self {
        Self {
            format: None,
            marker_map: None,
            side: Side::Right,
            up: None,
            forward: None,
            units: None,
            max_gap_s: 0.1,
            filter_cutoff_hz: Some(6.0),
            events: EventRequest::None,
            rep: 1,
            box_markers: None,
            constants,
        }
    }
}

/// What [`import_trial`] returns: per-frame coordinates and landmarks, events, segment lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedTrial {
    /// The file read.
    pub source: String,
    /// Its format.
    pub format: MarkerFormat,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Time of each frame, s.
    pub times_s: Vec<f64>,
    /// Number of the first frame as the file counts it.
    pub first_frame: i64,
    /// Unit the file's coordinates were in (converted to metres).
    pub file_units: LengthUnit,
    /// Landmark → marker name used.
    pub markers_used: BTreeMap<Landmark, String>,
    /// The sagittal frame used for the projection.
    pub frame: SagittalFrame,
    /// Filtered planar landmarks per frame, m.
    pub landmarks: Vec<PlanarLandmarks>,
    /// The model's coordinates (z, y, β, q1…q7; unwrapped over time) and grip per frame.
    pub postures: Vec<PostureFromMarkers>,
    /// Lift events of the chosen repetition, if requested.
    pub events: Option<LiftEvents>,
    /// Every lift found (one for `Frames` and `Window` requests), in time order.
    pub lifts: Vec<LiftEvents>,
    /// What the lifts were found from (`None` when given by hand or not requested).
    pub lift_signal: Option<LiftSignal>,
    /// Box markers used (names in the file).
    pub box_markers: Vec<String>,
    /// Filtered planar box centroid per frame, m (`None` without box markers).
    pub box_path: Option<Vec<[f64; 2]>>,
    /// Segment lengths from the markers (medians over the trial).
    pub segment_lengths: MarkerSegmentLengths,
    /// Gaps that were filled.
    pub gaps_filled: Vec<GapFill>,
    /// Things the user should know (units guessed, gaps held at the edges, …).
    pub warnings: Vec<String>,
    /// The static trial whose calibration was applied ([`super::standing::apply_standing`]),
    /// if any.
    pub standing: Option<String>,
}

/// Read a marker file into a [`MarkerTrial`] in metres (format from `format` or the
/// extension; units as [`resolve_units`] decides); returns the trial, the format, the file's
/// unit and warnings.
pub fn read_trial(
    path: &Path,
    format: Option<MarkerFormat>,
    units: Option<LengthUnit>,
) -> Result<(MarkerTrial, MarkerFormat, LengthUnit, Vec<String>)> {
    let source = path.display().to_string();
    let format = match format.or_else(|| MarkerFormat::from_extension(path)) {
        Some(f) => f,
        None => {
            return Err(Error::input(
                &source,
                "format",
                "cannot tell the format from the extension; give it (c3d, trc or motive-csv)",
            ))
        }
    };
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    read_trial_bytes(&bytes, &source, format, units)
}

/// [`read_trial`] of a file's contents already in memory (`source` names it in errors; the
/// format must be given, as there is no extension).
pub fn read_trial_bytes(
    bytes: &[u8],
    source: &str,
    format: MarkerFormat,
    units: Option<LengthUnit>,
) -> Result<(MarkerTrial, MarkerFormat, LengthUnit, Vec<String>)> {
    let source = source.to_string();
    let mut reader_warnings = Vec::new();
    let mut text = || {
        let (text, encoding) = export_text(bytes).ok_or_else(|| {
            Error::input(
                &source,
                "format",
                format!("not a {format:?} file: it is not text (UTF-8, or Windows-1252/Latin-1)"),
            )
        })?;
        if encoding == TextEncoding::Windows1252 {
            reader_warnings.push(windows_1252_warning(&source));
        }
        Ok::<_, Error>(text)
    };
    let (trial, declared) = match format {
        MarkerFormat::C3d => {
            let c = c3d::read_c3d_contents(bytes, &source)?;
            reader_warnings = c.warnings;
            (c.trial, c.declared_units)
        }
        MarkerFormat::Trc => trc::read_trc(&text()?, &source)?,
        MarkerFormat::MotiveCsv => motive::read_motive_csv(&text()?, &source)?,
    };
    trial.validate()?;
    let (unit, mut warnings) = resolve_units(&trial, declared, units)?;
    warnings.splice(0..0, reader_warnings);
    let trial = MarkerTrial {
        units: unit,
        ..trial
    }
    .into_metres();
    check_plausible_positions(&trial)?;
    Ok((trial, format, unit, warnings))
}

/// Farthest a marker may be from the lab origin, m: anything beyond is a corrupt number (and
/// would overflow the filter and the gap interpolation).
pub const MAX_MARKER_DISTANCE_M: f64 = 1000.0;

fn check_plausible_positions(trial: &MarkerTrial) -> Result<()> {
    for (name, track) in &trial.markers {
        for (i, p) in track.iter().enumerate() {
            if p.iter().any(|c| c.abs() > MAX_MARKER_DISTANCE_M) {
                return Err(Error::input(
                    &trial.source,
                    format!("marker {name}, frame {}", trial.frame_number(i)),
                    format!(
                        "position {p:?} m is more than {MAX_MARKER_DISTANCE_M} m from the lab origin; \
                         not a plausible marker position (wrong units, or a corrupt number)"
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn unwrap_in_time(postures: &mut [PostureFromMarkers]) {
    for k in 2..10 {
        for i in 1..postures.len() {
            let prev = postures[i - 1].q[k];
            let mut v = postures[i].q[k];
            while v - prev > PI {
                v -= 2.0 * PI;
            }
            while v - prev < -PI {
                v += 2.0 * PI;
            }
            postures[i].q[k] = v;
        }
    }
}

/// Import a marker trial: the model's coordinates for every frame, times, events, segment
/// lengths and warnings. Bad input of any kind is an [`Error::Input`] (CLI exit code 2).
pub fn import_trial(path: &Path, options: &ImportOptions) -> Result<ImportedTrial> {
    let read = read_trial(path, options.format, options.units)?;
    import_read_trial(read, options)
}

/// [`import_trial`] of a file's contents already in memory (`dynlift serve`'s upload):
/// `source` names it in errors, `format` says what it is.
pub fn import_trial_bytes(
    bytes: &[u8],
    source: &str,
    format: MarkerFormat,
    options: &ImportOptions,
) -> Result<ImportedTrial> {
    let read = read_trial_bytes(bytes, source, format, options.units)?;
    import_read_trial(read, options)
}

fn import_read_trial(
    (mut trial, format, file_units, mut warnings): (
        MarkerTrial,
        MarkerFormat,
        LengthUnit,
        Vec<String>,
    ),
    options: &ImportOptions,
) -> Result<ImportedTrial> {
    let map = options
        .marker_map
        .clone()
        .unwrap_or_else(|| MarkerMap::defaults(options.side));
    let markers_used = map.resolve(&trial)?;
    let names: Vec<&str> = markers_used.values().map(String::as_str).collect();
    let gaps_filled = fill_gaps(&mut trial, &names, options.max_gap_s)?;
    for g in gaps_filled.iter().filter(|g| g.held_at_edge) {
        warnings.push(format!(
            "marker {} is missing at the start or end of the trial; held at its nearest sample",
            g.marker
        ));
    }
    let (frame, w) = detect_sagittal_frame(&trial, &markers_used, options.up, options.forward)?;
    warnings.extend(w);

    // A cutoff the trial's sampling rate cannot carry is an error about this file (its rate).
    let filter = options
        .filter_cutoff_hz
        .map(|fc| ZeroLagButterworth::new(fc, trial.rate_hz))
        .transpose()
        .map_err(|e| match e {
            crate::Error::Input { message, .. } => crate::Error::input(
                &trial.source,
                "sampling rate / low-pass cutoff",
                format!("{message}; filter at a lower cutoff or give a trial sampled faster"),
            ),
            other => other,
        })?;
    let mut tracks: BTreeMap<Landmark, Vec<[f64; 3]>> = BTreeMap::new();
    for (&landmark, name) in &markers_used {
        let raw = &trial.markers[name];
        let track = match &filter {
            Some(f) => {
                let cols: Vec<Vec<f64>> = (0..3)
                    .map(|k| f.filter(&raw.iter().map(|p| p[k]).collect::<Vec<_>>()))
                    .collect();
                (0..raw.len())
                    .map(|i| [cols[0][i], cols[1][i], cols[2][i]])
                    .collect()
            }
            None => raw.clone(),
        };
        tracks.insert(landmark, track);
    }
    let n = trial.frame_count();
    let planar = |l: Landmark, i: usize| frame.project(tracks[&l][i]);
    let landmarks: Vec<PlanarLandmarks> = (0..n)
        .map(|i| PlanarLandmarks {
            shoulder: planar(Landmark::Shoulder, i),
            elbow: planar(Landmark::Elbow, i),
            wrist: planar(Landmark::Wrist, i),
            hip: planar(Landmark::Hip, i),
            knee: planar(Landmark::Knee, i),
            ankle: planar(Landmark::Ankle, i),
            heel: planar(Landmark::Heel, i),
            toe: planar(Landmark::Toe, i),
        })
        .collect();
    // Pelvis rotation β per frame from ASIS and PSIS when both are mapped: the PSIS → ASIS line
    // points forward and level at β = 0 (plus `pelvis_rotation_rad` as a standing offset), and
    // turns down as the pelvis rotates forward; else β is the constant of the options.
    let pelvis: Option<Vec<f64>> = match (tracks.get(&Landmark::Asis), tracks.get(&Landmark::Psis))
    {
        (Some(a), Some(p)) => Some(
            a.iter()
                .zip(p)
                .map(|(a, p)| {
                    let (a, p) = (frame.project(*a), frame.project(*p));
                    super::angles::segment_angle(p, a) - std::f64::consts::FRAC_PI_2
                        + options.constants.pelvis_rotation_rad
                })
                .collect(),
        ),
        _ => None,
    };
    let mut postures: Vec<PostureFromMarkers> = landmarks
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut c = options.constants;
            if let Some(b) = &pelvis {
                c.pelvis_rotation_rad = b[i];
            }
            joint_angles_from_markers(p, &c)
        })
        .collect();
    unwrap_in_time(&mut postures);

    let track_refs: BTreeMap<Landmark, &[[f64; 3]]> =
        tracks.iter().map(|(l, t)| (*l, t.as_slice())).collect();
    let segment_lengths = estimate_segment_lengths(&track_refs, frame.up);

    // Box markers: gaps filled like the body's (a marker with a longer gap is left out).
    let box_names: Vec<String> = match &options.box_markers {
        Some(names) => {
            for n in names {
                if !trial.markers.contains_key(n) {
                    return Err(Error::input(
                        &trial.source,
                        "box markers",
                        format!(
                            "{n:?} is not in the file; the file has: {}",
                            trial.marker_names().join(", ")
                        ),
                    ));
                }
            }
            names.clone()
        }
        None => trial
            .markers
            .keys()
            .filter(|k| k.to_ascii_lowercase().starts_with("box"))
            .cloned()
            .collect(),
    };
    let mut box_used = Vec::new();
    for name in &box_names {
        match fill_gaps(&mut trial, &[name.as_str()], options.max_gap_s) {
            Ok(_) => box_used.push(name.clone()),
            Err(e) => warnings.push(format!("box marker {name} left out: {e}")),
        }
    }
    let box_path: Option<Vec<[f64; 2]>> = (!box_used.is_empty()).then(|| {
        let k = box_used.len() as f64;
        let mut centre: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let mut c = [0.0; 3];
                for name in &box_used {
                    let p = trial.markers[name][i];
                    for a in 0..3 {
                        c[a] += p[a] / k;
                    }
                }
                c
            })
            .collect();
        if let Some(f) = &filter {
            for a in 0..3 {
                let col = f.filter(&centre.iter().map(|p| p[a]).collect::<Vec<_>>());
                for (p, v) in centre.iter_mut().zip(col) {
                    p[a] = v;
                }
            }
        }
        centre.iter().map(|p| frame.project(*p)).collect()
    });

    let nearest = |t: f64| -> usize {
        let mut best = 0;
        for (i, &ti) in trial.times_s.iter().enumerate() {
            if (ti - t).abs() < (trial.times_s[best] - t).abs() {
                best = i;
            }
        }
        best
    };
    let (lifts, lift_signal) = match options.events {
        EventRequest::None => (Vec::new(), None),
        EventRequest::Auto(settings) => {
            let wrist: Vec<[f64; 2]> = landmarks.iter().map(|p| p.wrist).collect();
            let from_box = box_path.as_ref().and_then(|b| {
                match detect_lifts(&trial.times_s, b, LiftSignal::Box, &settings, &trial.source) {
                    Ok(l) => Some(l),
                    Err(e) => {
                        warnings.push(format!(
                            "box markers {} never lift ({e}); lifts found from the wrist",
                            box_used.join(", ")
                        ));
                        None
                    }
                }
            });
            match from_box {
                Some(l) => (l, Some(LiftSignal::Box)),
                None => (
                    detect_lifts(
                        &trial.times_s,
                        &wrist,
                        LiftSignal::Hands,
                        &settings,
                        &trial.source,
                    )?,
                    Some(LiftSignal::Hands),
                ),
            }
        }
        EventRequest::Window { start_s, end_s } => {
            let (t0, t1) = (trial.times_s[0], trial.times_s[n - 1]);
            if !(start_s.is_finite()
                && end_s.is_finite()
                && t0 <= start_s
                && start_s < end_s
                && end_s <= t1)
            {
                return Err(Error::input(
                    &trial.source,
                    "window",
                    format!(
                        "{start_s}..{end_s} s is not a window inside the trial's {t0}–{t1} s \
                         (need start < end)"
                    ),
                ));
            }
            let (s, e) = (nearest(start_s), nearest(end_s));
            if s >= e {
                return Err(Error::input(
                    &trial.source,
                    "window",
                    "shorter than one frame",
                ));
            }
            (
                vec![LiftEvents::from_frames(&trial.times_s, s, None, e)],
                None,
            )
        }
        EventRequest::Frames { start, mid, end } => {
            let last = trial.frame_number(n - 1);
            let index = |what: &str, f: i64| -> Result<usize> {
                if f < trial.first_frame || f > last {
                    return Err(Error::input(
                        &trial.source,
                        format!("{what} frame"),
                        format!(
                            "frame {f} is outside the trial's frames {}–{last}",
                            trial.first_frame
                        ),
                    ));
                }
                Ok((f - trial.first_frame) as usize)
            };
            let (s, e) = (index("start", start)?, index("end", end)?);
            let m = mid.map(|m| index("mid", m)).transpose()?;
            if s >= e || m.is_some_and(|m| m <= s || m >= e) {
                return Err(Error::input(
                    &trial.source,
                    "event frames",
                    format!(
                        "need start < mid < end; got start {start}, mid {}, end {end}",
                        mid.map_or("(halfway)".to_string(), |m| m.to_string())
                    ),
                ));
            }
            let events = LiftEvents::from_frames(&trial.times_s, s, m, e);
            if let Some(mid) = mid {
                let t = &trial.times_s;
                let half_s = 0.5 * (t[s] + t[e]);
                let tolerance_s =
                    (MID_FRAME_TOLERANCE_FRACTION * (t[e] - t[s])).max(1.0 / trial.rate_hz);
                if (events.mid_s - half_s).abs() > tolerance_s * (1.0 + 1e-9) {
                    let halfway = LiftEvents::from_frames(t, s, None, e);
                    return Err(Error::input(
                        &trial.source,
                        "mid frame",
                        format!(
                            "frame {mid} is at {:.3} s, but a task tracks its mid posture \
                             (postures.mid) at half the lift's duration: {half_s:.3} s, frame {} \
                             for start {start} and end {end}; give that frame (or one within \
                             {tolerance_s:.3} s of it: 2 % of the duration, at least one frame), \
                             or leave mid out",
                            events.mid_s,
                            trial.frame_number(halfway.mid)
                        ),
                    ));
                }
            }
            (vec![events], None)
        }
    };
    let events = if lifts.is_empty() {
        None
    } else {
        if options.rep == 0 || options.rep > lifts.len() {
            return Err(Error::input(
                &trial.source,
                "rep",
                format!(
                    "repetition {} does not exist: {} lift(s) found (1–{})",
                    options.rep,
                    lifts.len(),
                    lifts.len()
                ),
            ));
        }
        Some(lifts[options.rep - 1])
    };

    Ok(ImportedTrial {
        source: trial.source.clone(),
        format,
        rate_hz: trial.rate_hz,
        times_s: trial.times_s.clone(),
        first_frame: trial.first_frame,
        file_units,
        markers_used,
        frame,
        landmarks,
        postures,
        events,
        lifts,
        lift_signal,
        box_markers: box_used,
        box_path,
        segment_lengths,
        gaps_filled,
        warnings,
        standing: None,
    })
}
