//! Force plates: readers for what labs export, and the plates' ground reaction in the trial's
//! sagittal frame at its frame times.
//!
//! Three forms are read into a [`ForcePlateSeries`] (lab axes, SI units):
//! - **Motive force-plate CSV**: `key,value` header lines (`Device Name`, `Frame Rate`,
//!   `PlateLength` and `PlateWidth` in inches, the four corners `PosX_PosY_X` … `PosX_NegY_Z`
//!   in lab metres, `Offset_X…Z`), then a row `MocapFrame,MocapTime,DeviceFrame,Fx,Fy,Fz,Mx,
//!   My,Mz,Cx,Cy,Cz` and the samples (several device samples per mocap frame). Forces in N,
//!   CoP (Cx, Cy, Cz) in lab metres. A duplicated row (same MocapFrame and DeviceFrame) is
//!   dropped; a missing mocap frame leaves its samples missing (NaN), counted in a warning.
//! - **C3D `FORCE_PLATFORM`** types 2, 3 (Kistler) and 4 ([`super::c3d`]): force and moment in
//!   plate axes, turned into lab axes with the corners (plate x = corner 1 − corner 2, y =
//!   corner 1 − corner 4, the C3D numbering) and the CoP on the plate's surface from the moments
//!   about the surface centre (transducer origin + ORIGIN; for type 3 the sensor plane's centre,
//!   which gives Kistler's CoP formulas).
//! - **Plain CSV**: a header naming `time` and `fx, fy, fz` and optionally `cop_x, cop_y,
//!   cop_z` (case-insensitive; a `_s`, `_n`, `_m` unit suffix is allowed), lab axes, N and m;
//!   a `frame` or `sample` column is passed over, any other column is an error naming it.
//!
//! Every force, moment and CoP read is range-checked like the markers
//! ([`MAX_PLATE_FORCE_N`], [`MAX_PLATE_MOMENT_N_M`], CoP within
//! [`super::import::MAX_MARKER_DISTANCE_M`] of the lab origin): a value beyond is an input
//! error naming the file, the column and the row (line, or the C3D plate and analog sample).
//! An empty cell (or NaN) is a missing sample.
//!
//! Sign: plates measure the force the subject applies; dynlift compares the reaction on the
//! body. Whichever sign a file uses, a plate whose mean vertical force points down is turned
//! round (with a warning), since a person standing is pushed up.

use super::sagittal::SagittalFrame;
use super::ZeroLagButterworth;
use crate::{Error, Result};
use std::path::Path;

/// Largest force component a plate may report, N: 100 kN, several times the range of any lab
/// force plate (10–40 kN). Anything beyond is a corrupt number or wrong units, and would
/// overflow the comparison's RMS and correlation (one Fz of 1e300 N gave "RMS error inf N").
pub const MAX_PLATE_FORCE_N: f64 = 1e5;

/// Largest moment component a C3D plate may report, N·m (100 kN at 1 m).
pub const MAX_PLATE_MOMENT_N_M: f64 = 1e5;

/// `value` as read from `column` at `row` of a plate file, if it is missing (NaN) or within
/// ±`limit`; else an input error naming them and the allowed range. `what` says what it is
/// ("force", "moment", "centre of pressure").
fn plausible(
    source: &str,
    row: &str,
    column: &str,
    value: f64,
    (limit, unit, what): (f64, &str, &str),
) -> Result<f64> {
    if value.abs() > limit {
        return Err(Error::input(
            source,
            format!("{row}, {column}"),
            format!(
                "{} {unit} is outside the allowed range ±{} {unit}; not a plausible plate \
                 {what} (a corrupt number, or wrong units)",
                crate::error::number(value),
                crate::error::number(limit)
            ),
        ));
    }
    Ok(value)
}

const FORCE: (f64, &str, &str) = (MAX_PLATE_FORCE_N, "N", "force");
const MOMENT: (f64, &str, &str) = (MAX_PLATE_MOMENT_N_M, "N·m", "moment");
const COP: (f64, &str, &str) = (
    super::import::MAX_MARKER_DISTANCE_M,
    "m",
    "centre of pressure (lab coordinates)",
);

/// One force plate's signals in lab axes.
#[derive(Clone, Debug, PartialEq)]
pub struct ForcePlateSeries {
    /// Where it came from.
    pub source: String,
    /// Plate name (device name, or "plate N").
    pub name: String,
    /// Sample times, s (uniform at `rate_hz`).
    pub times_s: Vec<f64>,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Force per sample, lab axes, N (NaN = missing sample).
    pub force_n: Vec<[f64; 3]>,
    /// Centre of pressure per sample, lab coordinates, m (NaN = unloaded or missing).
    pub cop_m: Vec<[f64; 3]>,
}

/// The plates' combined reaction on the body in the sagittal plane at a trial's frame times.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarPlates {
    /// Frame times, s.
    pub times_s: Vec<f64>,
    /// (horizontal forward, vertical) reaction on the body, N (NaN where no sample).
    pub force_n: Vec<[f64; 2]>,
    /// Combined CoP, forward coordinate of the sagittal frame, m (NaN where unloaded).
    pub cop_z_m: Vec<f64>,
    /// Warnings (sign turned, samples missing).
    pub warnings: Vec<String>,
}

/// One Motive plate row: mocap time (s), force (N), CoP (m).
type PlateRow = (f64, [f64; 3], [f64; 3]);

fn split(line: &str) -> Vec<String> {
    line.trim_end_matches(['\r', '\n'])
        .split(',')
        .map(|s| s.trim().trim_matches('"').to_string())
        .collect()
}

/// Read a plate file: Motive force-plate CSV, plain CSV or C3D (by extension and content).
pub fn read_plates(path: &Path) -> Result<(Vec<ForcePlateSeries>, Vec<String>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::read(path, e))?;
    read_plates_bytes(&bytes, &path.display().to_string())
}

/// [`read_plates`] of a file's contents already in memory (`dynlift serve`'s upload):
/// `source` is the file's name (its extension `.c3d`, any case, says C3D; anything else is
/// read as CSV text) and names it in errors.
pub fn read_plates_bytes(
    bytes: &[u8],
    source: &str,
) -> Result<(Vec<ForcePlateSeries>, Vec<String>)> {
    let source = source.to_string();
    let is_c3d = Path::new(&source)
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d"));
    if is_c3d {
        return plates_from_c3d(bytes, &source);
    }
    let (text, encoding) = super::text::export_text(bytes).ok_or_else(|| {
        Error::input(
            &source,
            "format",
            "a plate file must be C3D or CSV text (UTF-8, or Windows-1252/Latin-1)",
        )
    })?;
    let mut warnings = Vec::new();
    if encoding == super::text::TextEncoding::Windows1252 {
        warnings.push(super::text::windows_1252_warning(&source));
    }
    if text
        .lines()
        .any(|l| l.to_ascii_lowercase().starts_with("mocapframe"))
    {
        let (p, w) = read_motive_plate_csv(&text, &source)?;
        warnings.extend(w);
        Ok((vec![p], warnings))
    } else {
        Ok((vec![read_plain_plate_csv(&text, &source)?], warnings))
    }
}

/// Read Motive's force-plate CSV export (see the module doc).
pub fn read_motive_plate_csv(text: &str, source: &str) -> Result<(ForcePlateSeries, Vec<String>)> {
    let lines: Vec<&str> = text.lines().collect();
    let header = lines
        .iter()
        .position(|l| l.to_ascii_lowercase().starts_with("mocapframe"))
        .ok_or_else(|| {
            Error::input(
                source,
                "format",
                "no \"MocapFrame,MocapTime,DeviceFrame,…\" row",
            )
        })?;
    let mut meta = std::collections::BTreeMap::new();
    for l in &lines[..header] {
        let f = split(l);
        if f.len() >= 2 && !f[0].is_empty() {
            meta.insert(f[0].to_ascii_lowercase(), f[1].clone());
        }
    }
    let cols = split(lines[header]);
    let col = |name: &str| -> Result<usize> {
        cols.iter()
            .position(|c| c.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                Error::input(
                    source,
                    "header",
                    format!("no {name} column; the row has: {}", cols.join(", ")),
                )
            })
    };
    let (c_mf, c_mt, c_df) = (col("MocapFrame")?, col("MocapTime")?, col("DeviceFrame")?);
    let cf = [col("Fx")?, col("Fy")?, col("Fz")?];
    let cc = [col("Cx")?, col("Cy")?, col("Cz")?];
    let mut warnings = Vec::new();
    // (mocap frame, device frame) → (mocap time, F, C)
    let mut rows: std::collections::BTreeMap<(i64, i64), PlateRow> =
        std::collections::BTreeMap::new();
    let mut duplicates = 0;
    for (k, l) in lines.iter().enumerate().skip(header + 1) {
        if l.trim().is_empty() {
            continue;
        }
        let f = split(l);
        let at = |c: usize, what: &str| -> Result<f64> {
            let s = f.get(c).map(String::as_str).unwrap_or("");
            if s.is_empty() {
                return Ok(f64::NAN);
            }
            s.parse::<f64>().map_err(|_| {
                Error::input(
                    source,
                    format!("line {}, {what}", k + 1),
                    format!("\"{s}\" is not a number"),
                )
            })
        };
        let mf = at(c_mf, "MocapFrame")?;
        let df = at(c_df, "DeviceFrame")?;
        if !(mf.is_finite() && df.is_finite()) {
            return Err(Error::input(
                source,
                format!("line {}", k + 1),
                "MocapFrame and DeviceFrame must be frame numbers",
            ));
        }
        let row = format!("line {}", k + 1);
        let checked = |c: usize, what: &str, range| -> Result<f64> {
            plausible(source, &row, what, at(c, what)?, range)
        };
        let force = [
            checked(cf[0], "Fx", FORCE)?,
            checked(cf[1], "Fy", FORCE)?,
            checked(cf[2], "Fz", FORCE)?,
        ];
        let cop = [
            checked(cc[0], "Cx", COP)?,
            checked(cc[1], "Cy", COP)?,
            checked(cc[2], "Cz", COP)?,
        ];
        let key = (mf as i64, df as i64);
        if rows.contains_key(&key) {
            duplicates += 1;
            continue;
        }
        rows.insert(key, (at(c_mt, "MocapTime")?, force, cop));
    }
    if rows.len() < 2 {
        return Err(Error::input(source, "samples", "fewer than two samples"));
    }
    if duplicates > 0 {
        warnings.push(format!(
            "{source}: {duplicates} duplicated sample rows dropped"
        ));
    }
    // Device samples per mocap frame: the most common count; mocap rate from the times.
    let mut per_frame: std::collections::BTreeMap<i64, Vec<(i64, PlateRow)>> =
        std::collections::BTreeMap::new();
    for ((mf, df), (t, f, c)) in rows {
        per_frame.entry(mf).or_default().push((df, (t, f, c)));
    }
    let mut counts: Vec<usize> = per_frame.values().map(Vec::len).collect();
    counts.sort_unstable();
    let k = counts[counts.len() / 2].max(1);
    let frames: Vec<(&i64, &Vec<_>)> = per_frame.iter().collect();
    let (f0, fl) = (*frames[0].0, *frames[frames.len() - 1].0);
    let (t0, tl) = (frames[0].1[0].1 .0, frames[frames.len() - 1].1[0].1 .0);
    let mocap_rate = if fl > f0 && tl > t0 {
        (fl - f0) as f64 / (tl - t0)
    } else {
        meta.get("frame rate")
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| Error::input(source, "MocapTime", "cannot tell the mocap frame rate"))?
    };
    let rate_hz = mocap_rate * k as f64;
    let n = ((fl - f0) as usize + 1) * k;
    let mut force_n = vec![[f64::NAN; 3]; n];
    let mut cop_m = vec![[f64::NAN; 3]; n];
    let mut missing_frames = 0;
    for mf in f0..=fl {
        match per_frame.get(&mf) {
            None => missing_frames += 1,
            Some(samples) => {
                for (j, (_, (_, f, c))) in samples.iter().take(k).enumerate() {
                    let i = (mf - f0) as usize * k + j;
                    force_n[i] = *f;
                    cop_m[i] = *c;
                }
            }
        }
    }
    if missing_frames > 0 {
        warnings.push(format!(
            "{source}: {missing_frames} mocap frames have no plate rows; those samples are missing"
        ));
    }
    if let Some(len) = meta.get("platelength").and_then(|v| v.parse::<f64>().ok()) {
        let corner = |a: &str| -> Option<[f64; 3]> {
            Some([
                meta.get(&format!("{a}_x"))?.parse().ok()?,
                meta.get(&format!("{a}_y"))?.parse().ok()?,
                meta.get(&format!("{a}_z"))?.parse().ok()?,
            ])
        };
        if let (Some(a), Some(b)) = (corner("posx_posy"), corner("negx_posy")) {
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let l = len * 0.0254;
            let w = meta
                .get("platewidth")
                .and_then(|v| v.parse::<f64>().ok())
                .map_or(l, |w| w * 0.0254);
            if (d - l).abs() > 0.02 && (d - w).abs() > 0.02 {
                warnings.push(format!(
                    "{source}: the corners are {d:.3} m apart but PlateLength/PlateWidth say \
                     {l:.3}/{w:.3} m (inches × 0.0254)"
                ));
            }
        }
    }
    let name = meta
        .get("device name")
        .cloned()
        .unwrap_or_else(|| "plate 1".into());
    Ok((
        ForcePlateSeries {
            source: source.to_string(),
            name,
            times_s: (0..n).map(|i| t0 + i as f64 / rate_hz).collect(),
            rate_hz,
            force_n,
            cop_m,
        },
        warnings,
    ))
}

/// Read a plain plate CSV (see the module doc).
pub fn read_plain_plate_csv(text: &str, source: &str) -> Result<ForcePlateSeries> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (_, head) = lines
        .next()
        .ok_or_else(|| Error::input(source, "format", "the file is empty"))?;
    let cols: Vec<String> = split(head)
        .into_iter()
        .map(|c| {
            let c = c.to_ascii_lowercase().replace(' ', "_");
            for suffix in ["_s", "_n", "_m"] {
                if let Some(b) = c.strip_suffix(suffix) {
                    return b.to_string();
                }
            }
            c
        })
        .collect();
    let find = |names: &[&str]| cols.iter().position(|c| names.contains(&c.as_str()));
    let need = |names: &[&str]| {
        find(names).ok_or_else(|| {
            Error::input(
                source,
                "header",
                format!(
                    "no {} column; the header has: {}",
                    names[0],
                    cols.join(", ")
                ),
            )
        })
    };
    let ct = need(&["time", "t"])?;
    let cf = [need(&["fx"])?, need(&["fy"])?, need(&["fz"])?];
    let cop_names: [&[&str]; 3] = [
        &["cop_x", "copx", "cx"],
        &["cop_y", "copy", "cy"],
        &["cop_z", "copz", "cz"],
    ];
    let cc = cop_names.map(find);
    // A column read as nothing would drop what it holds without a word (a `cop_x_mm` column
    // left the CoP out): only a frame or sample number and empty names (a spreadsheet's
    // trailing comma) are passed over.
    let known = |c: &str| {
        ["time", "t", "fx", "fy", "fz", "frame", "sample", ""].contains(&c)
            || cop_names.iter().any(|n| n.contains(&c))
    };
    if let Some(c) = cols.iter().find(|c| !known(c)) {
        return Err(Error::input(
            source,
            format!("header, column {c}"),
            "not a column of a plain plate CSV, which has time, fx, fy, fz and optionally \
             cop_x, cop_y, cop_z (and frame), in s, N and m (a unit suffix _s, _n or _m is \
             allowed); moments are not read: give the centre of pressure",
        ));
    }
    let (mut times, mut force, mut cop) = (Vec::new(), Vec::new(), Vec::new());
    for (k, l) in lines {
        let f = split(l);
        let num = |c: usize, what: &str| -> Result<f64> {
            let s = f.get(c).map(String::as_str).unwrap_or("");
            if s.is_empty() {
                return Ok(f64::NAN);
            }
            s.parse().map_err(|_| {
                Error::input(
                    source,
                    format!("line {}, {what}", k + 1),
                    format!("\"{s}\" is not a number"),
                )
            })
        };
        times.push(num(ct, "time")?);
        let row = format!("line {}", k + 1);
        let checked = |c: usize, what: &str, range| -> Result<f64> {
            plausible(source, &row, what, num(c, what)?, range)
        };
        force.push([
            checked(cf[0], "fx", FORCE)?,
            checked(cf[1], "fy", FORCE)?,
            checked(cf[2], "fz", FORCE)?,
        ]);
        let mut c = [f64::NAN; 3];
        for a in 0..3 {
            if let Some(col) = cc[a] {
                c[a] = checked(col, cop_names[a][0], COP)?;
            }
        }
        cop.push(c);
    }
    if times.len() < 2
        || times
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(Error::input(
            source,
            "time",
            "need at least two samples with increasing times",
        ));
    }
    let rate_hz = (times.len() - 1) as f64 / (times[times.len() - 1] - times[0]);
    Ok(ForcePlateSeries {
        source: source.to_string(),
        name: "plate 1".into(),
        times_s: times,
        rate_hz,
        force_n: force,
        cop_m: cop,
    })
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn norm(a: [f64; 3]) -> [f64; 3] {
    let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    a.map(|c| c / l)
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The force platforms of a C3D file as lab-axis series (see the module doc).
pub fn plates_from_c3d(bytes: &[u8], source: &str) -> Result<(Vec<ForcePlateSeries>, Vec<String>)> {
    let c = super::c3d::read_c3d_contents(bytes, source)?;
    let analog = c.analog.as_ref();
    let rate = analog.map_or(0.0, |a| a.rate_hz);
    if c.force_platforms.is_empty() || rate <= 0.0 {
        return Err(Error::input(
            source,
            "FORCE_PLATFORM",
            "the file has no force platform of type 2, 3 or 4 with analog data",
        ));
    }
    let t0 = c.trial.times_s.first().copied().unwrap_or(0.0);
    let mut out = Vec::new();
    for (k, p) in c.force_platforms.iter().enumerate() {
        let cr = p.corners_m;
        let x = norm(sub(cr[0], cr[1]));
        let y = norm(sub(cr[0], cr[3]));
        let z = cross(x, y);
        let centre: [f64; 3] = std::array::from_fn(|a| (0..4).map(|j| cr[j][a]).sum::<f64>() / 4.0);
        let to_lab = |v: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|a| v[0] * x[a] + v[1] * y[a] + v[2] * z[a])
        };
        check_c3d_plate(source, k, p, rate, t0)?;
        let (mut force, mut cop) = (Vec::new(), Vec::new());
        for (f, m) in p.force_n.iter().zip(&p.moment_n_m) {
            // Moment about the surface centre: M_c = M_o + r × F, r = origin − centre = ORIGIN.
            let r = p.origin_m;
            let rf = cross(r, *f);
            let mc = [m[0] + rf[0], m[1] + rf[1], m[2] + rf[2]];
            let cp = if f[2].abs() > 10.0 {
                [-mc[1] / f[2], mc[0] / f[2], 0.0]
            } else {
                [f64::NAN; 3]
            };
            let lab = to_lab(cp);
            cop.push(std::array::from_fn(|a| centre[a] + lab[a]));
            force.push(to_lab(*f));
        }
        out.push(ForcePlateSeries {
            source: source.to_string(),
            name: format!("plate {}", k + 1),
            times_s: (0..force.len()).map(|i| t0 + i as f64 / rate).collect(),
            rate_hz: rate,
            force_n: force,
            cop_m: cop,
        });
    }
    Ok((out, c.warnings))
}

/// Range-check a C3D plate's force and moment (plate axes) at every analog sample, as the CSV
/// readers check theirs; the row is the plate's number and the sample (and its time, from
/// `t0_s` at `rate_hz`).
fn check_c3d_plate(
    source: &str,
    k: usize,
    p: &super::c3d::C3dForcePlatform,
    rate_hz: f64,
    t0_s: f64,
) -> Result<()> {
    for (i, (f, m)) in p.force_n.iter().zip(&p.moment_n_m).enumerate() {
        let row = || {
            format!(
                "FORCE_PLATFORM plate {}, analog sample {} (t = {:.4} s)",
                k + 1,
                i + 1,
                t0_s + i as f64 / rate_hz
            )
        };
        for (a, axis) in ["x", "y", "z"].iter().enumerate() {
            if f[a].abs() > MAX_PLATE_FORCE_N {
                plausible(source, &row(), &format!("F{axis}"), f[a], FORCE)?;
            }
            if m[a].abs() > MAX_PLATE_MOMENT_N_M {
                plausible(source, &row(), &format!("M{axis}"), m[a], MOMENT)?;
            }
        }
    }
    Ok(())
}

/// Linear interpolation of a sampled signal at `t` (NaN outside, or next to a missing sample).
fn interp(times: &[f64], v: &[f64], t: f64) -> f64 {
    let n = times.len();
    if n == 0 || t < times[0] - 1e-9 || t > times[n - 1] + 1e-9 {
        return f64::NAN;
    }
    let i = times.partition_point(|&x| x <= t).clamp(1, n - 1);
    let (a, b) = (i - 1, i);
    let w = ((t - times[a]) / (times[b] - times[a])).clamp(0.0, 1.0);
    if w == 0.0 {
        return v[a];
    }
    if w == 1.0 {
        return v[b];
    }
    v[a] * (1.0 - w) + v[b] * w
}

/// The plates' combined reaction on the body in `frame` (forward, up) at `frame_times_s`:
/// each plate's force and CoP low-pass filtered at `cutoff_hz` (if given; missing samples
/// bridged linearly first), interpolated to the frame times, the forces summed and the CoPs
/// averaged with the vertical forces as weights. A plate pushing down on average is turned
/// round (with a warning).
pub fn plates_in_frame(
    plates: &[ForcePlateSeries],
    frame: &SagittalFrame,
    frame_times_s: &[f64],
    cutoff_hz: Option<f64>,
) -> Result<PlanarPlates> {
    let n = frame_times_s.len();
    let mut force = vec![[0.0; 2]; n];
    let mut cop_num = vec![0.0; n];
    let mut cop_den = vec![0.0; n];
    let mut warnings = Vec::new();
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    for p in plates {
        let mut v: Vec<f64> = p.force_n.iter().map(|f| dot(*f, frame.up)).collect();
        let mut h: Vec<f64> = p.force_n.iter().map(|f| dot(*f, frame.forward)).collect();
        let mut c: Vec<f64> = p
            .cop_m
            .iter()
            .map(|c| dot(*c, frame.forward) - frame.forward_origin_m)
            .collect();
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        if mean < 0.0 {
            warnings.push(format!(
                "{} ({}): the vertical force points down on average; read as the force on the \
                 plate and turned round to the reaction on the body",
                p.source, p.name
            ));
            v.iter_mut().for_each(|x| *x = -*x);
            h.iter_mut().for_each(|x| *x = -*x);
        }
        let missing: Vec<bool> = v.iter().map(|x| !x.is_finite()).collect();
        if let Some(fc) = cutoff_hz {
            let filt = ZeroLagButterworth::new(fc, p.rate_hz).map_err(|_| {
                Error::input(
                    &p.source,
                    "sampling rate / low-pass cutoff",
                    format!(
                        "{fc} Hz is not below the plate's Nyquist frequency ({} Hz)",
                        p.rate_hz / 2.0
                    ),
                )
            })?;
            for sig in [&mut v, &mut h, &mut c] {
                bridge(sig);
                *sig = filt.filter(sig);
            }
        }
        let mut covered = 0usize;
        for (i, &t) in frame_times_s.iter().enumerate() {
            let near_missing = {
                let k = p.times_s.partition_point(|&x| x < t);
                (k.saturating_sub(1)..(k + 1).min(p.times_s.len())).any(|j| missing[j])
            };
            let (vi, hi, ci) = (
                interp(&p.times_s, &v, t),
                interp(&p.times_s, &h, t),
                interp(&p.times_s, &c, t),
            );
            if near_missing || !vi.is_finite() {
                force[i] = [f64::NAN; 2];
                continue;
            }
            covered += 1;
            force[i][0] += hi;
            force[i][1] += vi;
            if ci.is_finite() && vi > 0.0 {
                cop_num[i] += ci * vi;
                cop_den[i] += vi;
            }
        }
        if covered == 0 && n > 0 {
            // Compared over no frame at all, the plate gave "0 frames … NaN N" and exit 0.
            let span = |t: &[f64]| match (t.first(), t.last()) {
                (Some(a), Some(b)) => format!("{a:.3}–{b:.3} s"),
                _ => "none".to_string(),
            };
            return Err(Error::input(
                &p.source,
                format!("{} samples", p.name),
                format!(
                    "no sample falls on a frame of the trial: the plate has {} finite samples \
                     over {}, the trial's frames span {}; a plate file of another take, or \
                     its times on another clock",
                    finite.len(),
                    span(&p.times_s),
                    span(frame_times_s)
                ),
            ));
        }
        // A plate file that covers part of the trial: the frames beyond its samples are not
        // compared, which a lift's plate line alone (its frame count) would not make plain.
        if let (Some(&a), Some(&b)) = (p.times_s.first(), p.times_s.last()) {
            let outside = frame_times_s
                .iter()
                .filter(|&&t| t < a - 1e-9 || t > b + 1e-9)
                .count();
            if outside > 0 {
                warnings.push(format!(
                    "{} ({}): its samples span {a:.3}–{b:.3} s, the trial's frames {:.3}–{:.3} s: \
                     {outside} of the trial's {n} frames have no plate sample and are not \
                     compared",
                    p.source,
                    p.name,
                    frame_times_s[0],
                    frame_times_s[n - 1]
                ));
            }
        }
    }
    let cop_z_m = (0..n)
        .map(|i| {
            if cop_den[i] > 20.0 {
                cop_num[i] / cop_den[i]
            } else {
                f64::NAN
            }
        })
        .collect();
    Ok(PlanarPlates {
        times_s: frame_times_s.to_vec(),
        force_n: force,
        cop_z_m,
        warnings,
    })
}

/// Replace NaN runs by straight lines between their neighbours (held at the ends).
fn bridge(x: &mut [f64]) {
    let n = x.len();
    let Some(first) = x.iter().position(|v| v.is_finite()) else {
        return;
    };
    for i in 0..first {
        x[i] = x[first];
    }
    let mut i = first;
    while i < n {
        if x[i].is_finite() {
            i += 1;
            continue;
        }
        let a = i - 1;
        let mut b = i;
        while b < n && !x[b].is_finite() {
            b += 1;
        }
        if b == n {
            for j in i..n {
                x[j] = x[a];
            }
            break;
        }
        for j in i..b {
            let w = (j - a) as f64 / (b - a) as f64;
            x[j] = x[a] * (1.0 - w) + x[b] * w;
        }
        i = b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A C3D plate's force or moment beyond its range is an input error naming the plate, the
    /// channel and the sample; a missing (NaN) sample is left to the comparison.
    #[test]
    fn c3d_plate_values_are_range_checked() {
        let plate = |force: [f64; 3], moment: [f64; 3]| super::super::c3d::C3dForcePlatform {
            plate_type: 2,
            corners_m: [[0.0; 3]; 4],
            origin_m: [0.0; 3],
            force_n: vec![[0.0, 0.0, 800.0], force],
            moment_n_m: vec![[0.0; 3], moment],
        };
        let ok = plate([f64::NAN, 0.0, 9e4], [0.0, -9e4, 0.0]);
        check_c3d_plate("t.c3d", 0, &ok, 1000.0, 0.0).unwrap();
        let e = check_c3d_plate("t.c3d", 1, &plate([0.0, 0.0, 1e300], [0.0; 3]), 1000.0, 0.5)
            .unwrap_err();
        assert!(e.is_input(), "{e}");
        assert_eq!(
            e.to_string(),
            "t.c3d: FORCE_PLATFORM plate 2, analog sample 2 (t = 0.5010 s), Fz: 1e300 N is \
             outside the allowed range ±100000 N; not a plausible plate force (a corrupt \
             number, or wrong units)"
        );
        let e = check_c3d_plate(
            "t.c3d",
            0,
            &plate([0.0; 3], [f64::INFINITY, 0.0, 0.0]),
            1e3,
            0.0,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("sample 2 (t = 0.0010 s), Mx: inf N·m"),
            "{e}"
        );
    }
}
