//! C3D files (the biomechanics interchange format, <https://www.c3d.org>), read by dynlift's own
//! reader so that files written by other tools (Vicon, Qualisys, Motive, ezc3d, btk) are read
//! as they are:
//!
//! - the three processor types of the parameter section (84 Intel, 85 DEC — VAX floats —, 86
//!   MIPS/SGI big-endian), integer (POINT:SCALE > 0) and float (POINT:SCALE < 0) storage;
//! - where the header and the parameter section disagree (number of points, frames, scale,
//!   rate, data start), the **parameter section wins** and a warning names both values;
//! - a file with fewer frames than it promises is an error naming the file and both counts;
//! - analog channels (ANALOG group: scale, offset, general scale, unsigned format; sampled
//!   ANALOG:RATE / POINT:RATE times per frame, a ratio C3D requires to be whole — where it is
//!   not, the samples are taken as evenly spaced within the frame, with a warning),
//!   `FORCE_PLATFORM` types 2 (six calibrated channels Fx Fy Fz Mx My Mz), 3 (Kistler: eight
//!   channels Fx12 Fx34 Fy14 Fy23 Fz1…Fz4, the sensor offsets a, b, az0 in ORIGIN) and 4 (six
//!   raw channels and a 6×6 calibration matrix), and events of the EVENT group.
//!
//! A point sample is missing when its residual word is negative (the C3D rule) or its
//! coordinates are exactly (0, 0, 0) (what several exporters write for gaps). Units come from
//! POINT:UNITS, labels from POINT:LABELS (and LABELS2, …; trimmed; a "Subject:" prefix is kept
//! and matched by [`super::names`]; bytes that are not UTF-8 are read as Windows-1252/Latin-1,
//! what Vicon and Qualisys on European Windows write). Every offset is checked before it is
//! read, so a corrupt file is an input error, never a panic (nor an allocation the file's size
//! does not back).

use super::{LengthUnit, MarkerTrial};
use crate::{Error, Result};
use std::collections::BTreeMap;

/// Byte order and float format of a C3D file (the processor type of its parameter section).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Processor {
    /// 84: Intel, little-endian IEEE floats.
    Intel,
    /// 85: DEC, little-endian integers and VAX F floats.
    Dec,
    /// 86: MIPS / SGI, big-endian IEEE floats.
    Mips,
}

impl Processor {
    fn i16(self, b: [u8; 2]) -> i16 {
        match self {
            Processor::Mips => i16::from_be_bytes(b),
            _ => i16::from_le_bytes(b),
        }
    }
    fn u16(self, b: [u8; 2]) -> u16 {
        self.i16(b) as u16
    }
    fn f32(self, b: [u8; 4]) -> f32 {
        match self {
            Processor::Intel => f32::from_le_bytes(b),
            Processor::Mips => f32::from_be_bytes(b),
            Processor::Dec => {
                // VAX F: 16-bit words in little-endian order, the first holding sign, exponent
                // (bias 128) and the high mantissa; as IEEE bits it is 4 times the value.
                let v = f32::from_bits(u32::from_le_bytes([b[2], b[3], b[0], b[1]]));
                v / 4.0
            }
        }
    }
}

/// One C3D event (EVENT group).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct C3dEvent {
    /// EVENT:LABELS entry, e.g. "Foot Strike", "Lift off".
    pub label: String,
    /// EVENT:CONTEXTS entry, e.g. "Right", "General".
    pub context: String,
    /// Time, s (60 · minutes + seconds of EVENT:TIMES).
    pub time_s: f64,
}

/// One force platform of a C3D file, with its signals in lab axes.
#[derive(Clone, Debug, PartialEq)]
pub struct C3dForcePlatform {
    /// FORCE_PLATFORM:TYPE (2, 3 or 4).
    pub plate_type: i16,
    /// Corners in lab coordinates, metres (FORCE_PLATFORM:CORNERS, converted from POINT:UNITS).
    pub corners_m: [[f64; 3]; 4],
    /// FORCE_PLATFORM:ORIGIN: the transducer origin relative to the plate's surface centre, in
    /// the plate's axes, metres. For a type-3 (Kistler) plate, whose ORIGIN holds the sensor
    /// offsets (a, b, az0) instead, (0, 0, −az0): the centre of the sensor plane, about which
    /// [`Self::moment_n_m`] is taken, so that the CoP is Kistler's
    /// a_x = (F_x·az0 − M_y)/F_z, a_y = (F_y·az0 + M_x)/F_z.
    pub origin_m: [f64; 3],
    /// Force the subject applies to the plate, plate axes, N, one per analog sample.
    pub force_n: Vec<[f64; 3]>,
    /// Moment about the transducer origin, plate axes, N·m, one per analog sample.
    pub moment_n_m: Vec<[f64; 3]>,
}

/// Analog channels of a C3D file, scaled to their units.
#[derive(Clone, Debug, PartialEq)]
pub struct C3dAnalog {
    /// Sampling rate, Hz (ANALOG:RATE).
    pub rate_hz: f64,
    /// Channel labels.
    pub labels: Vec<String>,
    /// Samples per channel.
    pub channels: Vec<Vec<f64>>,
}

/// Everything dynlift reads from a C3D file.
#[derive(Clone, Debug, PartialEq)]
pub struct C3dContents {
    /// The marker trial (coordinates as in the file).
    pub trial: MarkerTrial,
    /// The unit POINT:UNITS declares, if any.
    pub declared_units: Option<LengthUnit>,
    /// The processor type of the parameter section.
    pub processor: Processor,
    /// True if the points are stored as 16-bit integers (POINT:SCALE > 0).
    pub integer_storage: bool,
    /// Analog data, if the file has channels.
    pub analog: Option<C3dAnalog>,
    /// Force platforms of types 2, 3 and 4 (other types are skipped with a warning).
    pub force_platforms: Vec<C3dForcePlatform>,
    /// Events of the EVENT group.
    pub events: Vec<C3dEvent>,
    /// Header/parameter disagreements and other things the user should know.
    pub warnings: Vec<String>,
}

#[derive(Clone, Debug)]
struct Param {
    ty: i8,
    dims: Vec<usize>,
    data: Vec<u8>,
}

struct Params {
    map: BTreeMap<(String, String), Param>,
    proc: Processor,
}

impl Params {
    fn get(&self, group: &str, name: &str) -> Option<&Param> {
        self.map.get(&(group.to_string(), name.to_string()))
    }
    fn ints(&self, group: &str, name: &str) -> Option<Vec<i64>> {
        let p = self.get(group, name)?;
        Some(match p.ty {
            2 => p
                .data
                .chunks_exact(2)
                .map(|c| i64::from(self.proc.i16([c[0], c[1]])))
                .collect(),
            1 => p.data.iter().map(|&b| i64::from(b as i8)).collect(),
            4 => p
                .data
                .chunks_exact(4)
                .map(|c| self.proc.f32([c[0], c[1], c[2], c[3]]) as i64)
                .collect(),
            _ => return None,
        })
    }
    fn int(&self, group: &str, name: &str) -> Option<i64> {
        self.ints(group, name)?.first().copied()
    }
    /// A count stored as int16 that may exceed 32767 (read as unsigned).
    fn count(&self, group: &str, name: &str) -> Option<usize> {
        let p = self.get(group, name)?;
        if p.ty == 2 && p.data.len() >= 2 {
            return Some(usize::from(self.proc.u16([p.data[0], p.data[1]])));
        }
        self.int(group, name)
            .map(|v| usize::try_from(v.max(0)).unwrap_or(0))
    }
    fn floats(&self, group: &str, name: &str) -> Option<Vec<f64>> {
        let p = self.get(group, name)?;
        Some(match p.ty {
            4 => p
                .data
                .chunks_exact(4)
                .map(|c| f64::from(self.proc.f32([c[0], c[1], c[2], c[3]])))
                .collect(),
            2 => p
                .data
                .chunks_exact(2)
                .map(|c| f64::from(self.proc.i16([c[0], c[1]])))
                .collect(),
            1 => p.data.iter().map(|&b| f64::from(b as i8)).collect(),
            _ => return None,
        })
    }
    fn float(&self, group: &str, name: &str) -> Option<f64> {
        self.floats(group, name)?.first().copied()
    }
    fn strings(&self, group: &str, name: &str) -> Option<Vec<String>> {
        let p = self.get(group, name)?;
        if p.ty != -1 {
            return None;
        }
        let clean = |b: &[u8]| {
            let text = match std::str::from_utf8(b) {
                Ok(t) => t.to_string(),
                // Windows-1252 / Latin-1 (a label "Sujet\xe9:RSHO"), as the text exports.
                Err(_) => super::text::decode_windows_1252(b),
            };
            text.trim_matches(|c: char| c == '\0' || c.is_whitespace())
                .to_string()
        };
        Some(match p.dims.len() {
            0 | 1 => vec![clean(&p.data)],
            _ => {
                let w = p.dims[0].max(1);
                p.data.chunks(w).map(clean).collect()
            }
        })
    }
    /// A label list continued in NAME2, NAME3, … (C3D's way past 255 entries).
    fn labels(&self, group: &str, name: &str) -> Vec<String> {
        let mut out = self.strings(group, name).unwrap_or_default();
        for k in 2..100 {
            match self.strings(group, &format!("{name}{k}")) {
                Some(more) => out.extend(more),
                None => break,
            }
        }
        out
    }
}

fn parse_params(bytes: &[u8], start: usize, source: &str) -> Result<Params> {
    let bad = |why: String| Error::input(source, "format", format!("not a valid C3D file: {why}"));
    let head = bytes
        .get(start..start + 4)
        .ok_or_else(|| bad("the parameter section is beyond the end of the file".into()))?;
    let proc = match head[3] {
        84 => Processor::Intel,
        85 => Processor::Dec,
        86 => Processor::Mips,
        other => {
            return Err(bad(format!(
                "processor type {other} in the parameter section; expected 84 (Intel), 85 (DEC) \
                 or 86 (MIPS)"
            )))
        }
    };
    let blocks = usize::from(head[2]).max(1);
    let end = (start + 512 * blocks).min(bytes.len());
    let mut groups: BTreeMap<i8, String> = BTreeMap::new();
    let mut raw: Vec<(i8, String, Param)> = Vec::new();
    let mut i = start + 4;
    while i + 2 <= end {
        let nlen = usize::from((bytes[i] as i8).unsigned_abs());
        let id = bytes[i + 1] as i8;
        if nlen == 0 || id == 0 {
            break;
        }
        let name_end = i + 2 + nlen;
        let Some(name_bytes) = bytes.get(i + 2..name_end) else {
            break;
        };
        // Names are ASCII; anything else (a corrupt section) is shown as '?' so that an error
        // naming it does not print control bytes to the terminal.
        let name: String = String::from_utf8_lossy(name_bytes)
            .trim()
            .to_ascii_uppercase()
            .chars()
            .map(|c| if c.is_ascii_graphic() { c } else { '?' })
            .collect();
        let Some(off) = bytes.get(name_end..name_end + 2) else {
            break;
        };
        let offset = proc.u16([off[0], off[1]]) as usize;
        let body = name_end + 2;
        if id < 0 {
            groups.insert(-id, name);
        } else {
            let ty = *bytes
                .get(body)
                .ok_or_else(|| bad(format!("parameter {name} is cut off")))?
                as i8;
            let nd = usize::from(
                *bytes
                    .get(body + 1)
                    .ok_or_else(|| bad(format!("parameter {name} is cut off")))?,
            );
            let dims: Vec<usize> = bytes
                .get(body + 2..body + 2 + nd)
                .ok_or_else(|| bad(format!("parameter {name} is cut off")))?
                .iter()
                .map(|&d| usize::from(d))
                .collect();
            let elem = usize::from(ty.unsigned_abs());
            if ![1, 2, 4].contains(&elem) {
                return Err(bad(format!(
                    "parameter {name} has data type {ty}; expected -1, 1, 2 or 4"
                )));
            }
            // Up to 255 dimensions of up to 255 each: the product can overflow (a corrupt
            // section), which is the same "runs past the file" as any other oversize.
            let count = dims
                .iter()
                .try_fold(1usize, |acc, &d| acc.checked_mul(d))
                .and_then(|n| n.max(1).checked_mul(elem))
                .filter(|n| body + 2 + nd + n <= bytes.len())
                .ok_or_else(|| bad(format!("parameter {name}'s data run past the file")))?;
            let count = if nd == 0 { elem } else { count };
            let data = bytes
                .get(body + 2 + nd..body + 2 + nd + count)
                .ok_or_else(|| bad(format!("parameter {name}'s data run past the file")))?
                .to_vec();
            raw.push((id, name, Param { ty, dims, data }));
        }
        if offset == 0 {
            break;
        }
        i = name_end + offset;
    }
    let mut map = BTreeMap::new();
    for (id, name, p) in raw {
        if let Some(g) = groups.get(&id) {
            map.insert((g.clone(), name), p);
        }
    }
    Ok(Params { map, proc })
}

/// Read a C3D file's bytes. Returns the trial (coordinates as in the file) and the unit
/// POINT:UNITS declares, if any (see [`read_c3d_contents`] for analog data, plates, events and
/// warnings).
pub fn read_c3d(bytes: &[u8], source: &str) -> Result<(MarkerTrial, Option<LengthUnit>)> {
    let c = read_c3d_contents(bytes, source)?;
    Ok((c.trial, c.declared_units))
}

/// Read everything dynlift uses from a C3D file's bytes (see the module doc for the rules).
#[allow(clippy::needless_range_loop)]
pub fn read_c3d_contents(bytes: &[u8], source: &str) -> Result<C3dContents> {
    let bad = |why: String| Error::input(source, "format", format!("not a valid C3D file: {why}"));
    if bytes.len() < 1024 {
        return Err(bad(format!(
            "{} bytes is shorter than a header and parameter block",
            bytes.len()
        )));
    }
    if bytes[1] != 0x50 {
        return Err(bad(
            "the header's second byte is not the C3D key 0x50".into()
        ));
    }
    let first_param_block = usize::from(bytes[0]);
    if first_param_block < 2 || bytes.len() < 512 * first_param_block {
        return Err(bad(format!(
            "parameter block number {first_param_block} is out of the file"
        )));
    }
    let params = parse_params(bytes, 512 * (first_param_block - 1), source)?;
    let proc = params.proc;
    let w = |k: usize| proc.u16([bytes[2 * k], bytes[2 * k + 1]]);
    let hf = |k: usize| {
        f64::from(proc.f32([
            bytes[2 * k],
            bytes[2 * k + 1],
            bytes[2 * k + 2],
            bytes[2 * k + 3],
        ]))
    };
    let mut warnings = Vec::new();
    let mut disagree = |what: &str, header: String, param: String| {
        warnings.push(format!(
            "{source}: the header says {what} {header} but the parameter section says {param}; \
             following the parameter section"
        ));
    };
    // Header words (1-based word numbers of the C3D manual minus one).
    let h_points = usize::from(w(1));
    let h_analog_per_frame = usize::from(w(2));
    let h_first = usize::from(w(3));
    let h_last = usize::from(w(4));
    let h_scale = hf(6);
    let h_data_start = usize::from(w(8));
    let h_rate = hf(10);

    let points = params.count("POINT", "USED").unwrap_or(h_points);
    if points != h_points {
        disagree("point count", h_points.to_string(), points.to_string());
    }
    let scale = params.float("POINT", "SCALE").unwrap_or(h_scale);
    if scale != 0.0
        && (scale.is_sign_negative() != h_scale.is_sign_negative()
            || (scale.abs() - h_scale.abs()).abs() > 1e-6 * scale.abs().max(1e-12))
    {
        disagree("scale", format!("{h_scale}"), format!("{scale}"));
    }
    if !scale.is_finite() || scale == 0.0 && points > 0 {
        return Err(Error::input(
            source,
            "POINT:SCALE",
            format!("{scale} is not a usable scale; expected a non-zero number"),
        ));
    }
    let float_storage = scale < 0.0;
    let rate_hz = params.float("POINT", "RATE").unwrap_or(h_rate);
    if (rate_hz - h_rate).abs() > 1e-3 * rate_hz.abs().max(1.0) {
        disagree(
            "frame rate",
            format!("{h_rate} Hz"),
            format!("{rate_hz} Hz"),
        );
    }
    let h_frames = (h_last + 1)
        .saturating_sub(h_first.max(1))
        .max(if h_last >= h_first { 1 } else { 0 });
    let frames = match (
        params.ints("TRIAL", "ACTUAL_START_FIELD"),
        params.ints("TRIAL", "ACTUAL_END_FIELD"),
    ) {
        (Some(s), Some(e)) if s.len() >= 2 && e.len() >= 2 => {
            let word = |v: &[i64]| (v[0] as u16 as u64) | ((v[1] as u16 as u64) << 16);
            (word(&e) + 1).saturating_sub(word(&s)) as usize
        }
        _ => params.count("POINT", "FRAMES").unwrap_or(h_frames),
    };
    if frames != h_frames && h_frames != 65535 {
        disagree("frame count", h_frames.to_string(), frames.to_string());
    }
    let data_start = params.count("POINT", "DATA_START").unwrap_or(h_data_start);
    if data_start != h_data_start {
        disagree(
            "data start block",
            h_data_start.to_string(),
            data_start.to_string(),
        );
    }
    if data_start < 2 {
        return Err(Error::input(
            source,
            "POINT:DATA_START",
            format!("block {data_start} is not after the header; expected ≥ 2"),
        ));
    }
    let analog_used = params.count("ANALOG", "USED").unwrap_or(0);
    let analog_rate = params.float("ANALOG", "RATE").unwrap_or(0.0);
    let ratio = if analog_used > 0 && rate_hz > 0.0 && analog_rate > 0.0 {
        (analog_rate / rate_hz).round().clamp(1.0, 1e9) as usize
    } else {
        h_analog_per_frame
            .checked_div(analog_used)
            .map_or(0, |r| r.max(1))
    };
    if ratio > 10_000 {
        return Err(Error::input(
            source,
            "ANALOG:RATE",
            format!(
                "{ratio} analog samples per point frame (ANALOG:RATE {analog_rate} Hz, POINT:RATE \
                 {rate_hz} Hz); expected at most 10000"
            ),
        ));
    }
    if analog_used * ratio != h_analog_per_frame && !(analog_used == 0 && h_analog_per_frame == 0) {
        disagree(
            "analog samples per frame",
            h_analog_per_frame.to_string(),
            (analog_used * ratio).to_string(),
        );
    }
    // The channels are laid out `ratio` samples per frame, so that is their rate, whatever
    // ANALOG:RATE says (C3D requires a whole multiple; timing the plates by a rate that is not
    // one drifts them against the markers, 1 % per second at 1010 Hz on 100 Hz frames).
    let analog_rate = if analog_used > 0 && ratio > 0 && rate_hz > 0.0 {
        let laid_out = ratio as f64 * rate_hz;
        if (analog_rate - laid_out).abs() > 1e-6 * laid_out {
            warnings.push(format!(
                "{source}: ANALOG:RATE {analog_rate} Hz is not a whole multiple of POINT:RATE \
                 {rate_hz} Hz; the channels hold {ratio} samples per frame and are read at \
                 {laid_out} Hz"
            ));
        }
        laid_out
    } else {
        analog_rate
    };
    let word = if float_storage { 4 } else { 2 };
    let frame_words = 4 * points + analog_used * ratio;
    let frame_bytes = frame_words * word;
    if frame_bytes == 0 && frames > 0 {
        // Nothing to read per frame, so the byte count cannot bound the frame count (a file
        // claiming 2^31 frames once made the frame times alone a 16 GB allocation).
        return Err(Error::input(
            source,
            "POINT:USED / ANALOG:USED",
            format!(
                "the file has no points and no analog channels (both 0) but claims {frames} \
                 frames; expected at least one point or channel"
            ),
        ));
    }
    let offset = 512 * (data_start - 1);
    let available = bytes.len().saturating_sub(offset);
    if frame_bytes > 0 && available / frame_bytes < frames {
        return Err(Error::input(
            source,
            "frames",
            format!(
                "the file is truncated: it holds {} complete frames but its parameters promise {} \
                 (POINT:FRAMES / header frames {}–{})",
                available / frame_bytes,
                frames,
                h_first,
                h_last
            ),
        ));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Error::input(
            source,
            "POINT:RATE",
            format!("{rate_hz} Hz is not a valid frame rate; expected > 0 Hz"),
        ));
    }

    let units_text = params
        .strings("POINT", "UNITS")
        .and_then(|v| v.into_iter().next())
        .unwrap_or_default();
    let declared = if units_text.is_empty() {
        None
    } else {
        Some(LengthUnit::parse(&units_text).ok_or_else(|| {
            Error::input(
                source,
                "POINT:UNITS",
                format!("unknown unit \"{units_text}\"; expected m, cm or mm"),
            )
        })?)
    };
    let labels = params.labels("POINT", "LABELS");
    let read_word = |pos: usize| -> f64 {
        if float_storage {
            f64::from(proc.f32([bytes[pos], bytes[pos + 1], bytes[pos + 2], bytes[pos + 3]]))
        } else {
            f64::from(proc.i16([bytes[pos], bytes[pos + 1]]))
        }
    };
    let mut tracks: Vec<Vec<[f64; 3]>> = vec![Vec::with_capacity(frames); points];
    let analog_scale = params.floats("ANALOG", "SCALE").unwrap_or_default();
    let analog_offset = params.floats("ANALOG", "OFFSET").unwrap_or_default();
    let gen_scale = params.float("ANALOG", "GEN_SCALE").unwrap_or(1.0);
    let unsigned = params
        .strings("ANALOG", "FORMAT")
        .and_then(|v| v.into_iter().next())
        .is_some_and(|f| f.eq_ignore_ascii_case("unsigned"));
    let mut channels: Vec<Vec<f64>> = vec![Vec::with_capacity(frames * ratio); analog_used];
    let point_scale = if float_storage { 1.0 } else { scale.abs() };
    for f in 0..frames {
        let base = offset + f * frame_bytes;
        for (m, track) in tracks.iter_mut().enumerate() {
            let pos = base + 4 * m * word;
            let p = [
                read_word(pos),
                read_word(pos + word),
                read_word(pos + 2 * word),
            ];
            let residual = if float_storage {
                read_word(pos + 3 * word)
            } else {
                f64::from(proc.i16([bytes[pos + 6], bytes[pos + 7]]))
            };
            let missing =
                residual < 0.0 || p == [0.0, 0.0, 0.0] || p.iter().any(|c| !c.is_finite());
            track.push(if missing {
                [f64::NAN; 3]
            } else {
                p.map(|c| c * point_scale)
            });
        }
        for s in 0..ratio {
            for (c, ch) in channels.iter_mut().enumerate() {
                let pos = base + (4 * points + s * analog_used + c) * word;
                let raw = if float_storage {
                    read_word(pos)
                } else if unsigned {
                    f64::from(proc.u16([bytes[pos], bytes[pos + 1]]))
                } else {
                    read_word(pos)
                };
                let off = analog_offset.get(c).copied().unwrap_or(0.0);
                let off = if unsigned && off < 0.0 {
                    off + 65536.0
                } else {
                    off
                };
                let sc = analog_scale.get(c).copied().unwrap_or(1.0);
                ch.push((raw - off) * sc * gen_scale);
            }
        }
    }
    let mut markers = BTreeMap::new();
    for (m, track) in tracks.into_iter().enumerate() {
        let label = labels
            .get(m)
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| format!("POINT{}", m + 1));
        if markers.insert(label.clone(), track).is_some() {
            return Err(Error::input(
                source,
                "POINT:LABELS",
                format!("the label \"{label}\" appears more than once"),
            ));
        }
    }
    let first_frame = params
        .ints("TRIAL", "ACTUAL_START_FIELD")
        .filter(|v| v.len() >= 2)
        .map(|v| ((v[0] as u16 as u64) | ((v[1] as u16 as u64) << 16)) as i64)
        .unwrap_or(h_first as i64)
        .max(1);
    let times_s = (0..frames)
        .map(|i| (first_frame - 1 + i as i64) as f64 / rate_hz)
        .collect();
    let unit_scale = declared.map_or(1.0, LengthUnit::to_metres);

    // Events.
    let mut events = Vec::new();
    let n_events = params.count("EVENT", "USED").unwrap_or(0);
    if n_events > 0 {
        let labels = params.labels("EVENT", "LABELS");
        let contexts = params.labels("EVENT", "CONTEXTS");
        let times = params.floats("EVENT", "TIMES").unwrap_or_default();
        for k in 0..n_events {
            if let (Some(min), Some(sec)) = (times.get(2 * k), times.get(2 * k + 1)) {
                events.push(C3dEvent {
                    label: labels.get(k).cloned().unwrap_or_default(),
                    context: contexts.get(k).cloned().unwrap_or_default(),
                    time_s: 60.0 * min + sec,
                });
            }
        }
        events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }

    // Force platforms.
    let mut force_platforms = Vec::new();
    let n_plates = params.count("FORCE_PLATFORM", "USED").unwrap_or(0);
    if n_plates > 0 {
        let types = params.ints("FORCE_PLATFORM", "TYPE").unwrap_or_default();
        let corners = params
            .floats("FORCE_PLATFORM", "CORNERS")
            .unwrap_or_default();
        let origins = params
            .floats("FORCE_PLATFORM", "ORIGIN")
            .unwrap_or_default();
        let chan = params.get("FORCE_PLATFORM", "CHANNEL").cloned();
        let chan_rows = chan
            .as_ref()
            .and_then(|p| p.dims.first().copied())
            .unwrap_or(6);
        let chan_vals = params.ints("FORCE_PLATFORM", "CHANNEL").unwrap_or_default();
        let cal = params
            .floats("FORCE_PLATFORM", "CAL_MATRIX")
            .unwrap_or_default();
        for k in 0..n_plates {
            let ty = types.get(k).copied().unwrap_or(0) as i16;
            if ![2, 3, 4].contains(&ty) {
                warnings.push(format!(
                    "{source}: force platform {} has type {ty}; only types 2, 3 and 4 are read",
                    k + 1
                ));
                continue;
            }
            // Type 3 (Kistler): eight channels, and ORIGIN holds the sensor offsets a, b, az0.
            let n_ch = if ty == 3 { 8 } else { 6 };
            let field = format!("FORCE_PLATFORM plate {}", k + 1);
            let c: Vec<f64> = (0..12)
                .map(|j| corners.get(12 * k + j).copied().unwrap_or(f64::NAN))
                .collect();
            if c.iter().any(|v| !v.is_finite()) {
                return Err(Error::input(source, &field, "CORNERS is missing or short"));
            }
            let corners_m: [[f64; 3]; 4] =
                std::array::from_fn(|j| std::array::from_fn(|a| c[3 * j + a] * unit_scale));
            let origin_file: [f64; 3] = std::array::from_fn(|a| {
                origins.get(3 * k + a).copied().unwrap_or(0.0) * unit_scale
            });
            let origin_m = if ty == 3 {
                [0.0, 0.0, -origin_file[2]]
            } else {
                origin_file
            };
            if chan_rows < n_ch {
                return Err(Error::input(
                    source,
                    &field,
                    format!(
                        "CHANNEL has {chan_rows} rows; a type-{ty} plate needs {n_ch} channels"
                    ),
                ));
            }
            let ch: Vec<usize> = (0..n_ch)
                .map(|j| chan_vals.get(chan_rows * k + j).copied().unwrap_or(0))
                .map(|v| usize::try_from(v).unwrap_or(0))
                .collect();
            if ch.iter().any(|&v| v == 0 || v > analog_used) {
                return Err(Error::input(
                    source,
                    &field,
                    format!("CHANNEL {ch:?} names analog channels outside 1–{analog_used}"),
                ));
            }
            // Moments in N·mm when the length unit is mm: convert with the unit scale.
            let n = channels.first().map_or(0, Vec::len);
            let mut force_n = Vec::with_capacity(n);
            let mut moment_n_m = Vec::with_capacity(n);
            for s in 0..n {
                if ty == 3 {
                    let r: [f64; 8] = std::array::from_fn(|j| channels[ch[j] - 1][s]);
                    let (a, b) = (origin_file[0], origin_file[1]);
                    let [fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4] = r;
                    force_n.push([fx12 + fx34, fy14 + fy23, fz1 + fz2 + fz3 + fz4]);
                    // About the sensor plane's centre, in N·m (a and b are in metres already).
                    moment_n_m.push([
                        b * (fz1 + fz2 - fz3 - fz4),
                        a * (-fz1 + fz2 + fz3 - fz4),
                        b * (-fx12 + fx34) + a * (fy14 - fy23),
                    ]);
                    continue;
                }
                let raw: [f64; 6] = std::array::from_fn(|j| channels[ch[j] - 1][s]);
                let v: [f64; 6] = if ty == 4 {
                    if cal.len() < 36 * (k + 1) {
                        return Err(Error::input(
                            source,
                            &field,
                            "type 4 without a 6×6 CAL_MATRIX",
                        ));
                    }
                    // Stored column-major (first dimension fastest): cal[i + 6 j] = M[i][j].
                    std::array::from_fn(|i| (0..6).map(|j| cal[36 * k + i + 6 * j] * raw[j]).sum())
                } else {
                    raw
                };
                force_n.push([v[0], v[1], v[2]]);
                moment_n_m.push([v[3] * unit_scale, v[4] * unit_scale, v[5] * unit_scale]);
            }
            force_platforms.push(C3dForcePlatform {
                plate_type: ty,
                corners_m,
                origin_m,
                force_n,
                moment_n_m,
            });
        }
    }
    let analog = (analog_used > 0).then(|| C3dAnalog {
        rate_hz: analog_rate,
        labels: params.labels("ANALOG", "LABELS"),
        channels,
    });
    Ok(C3dContents {
        trial: MarkerTrial {
            rate_hz,
            times_s,
            first_frame,
            markers,
            units: declared.unwrap_or(LengthUnit::Metres),
            source: source.to_string(),
        },
        declared_units: declared,
        processor: proc,
        integer_storage: !float_storage,
        analog,
        force_platforms,
        events,
        warnings,
    })
}
