//! The motion CSV format: one row per time sample, a header naming the columns (any order).
//!
//! - `time_s`: time, s, strictly increasing, in steps of at least [`MIN_TIME_STEP_S`].
//! - the 10 coordinates by DOF name: `z`, `y` (m), `beta`, `spine`, `shoulder`, `elbow`, `hip`,
//!   `knee`, `ankle`, `mtp` (rad, model sign; see docs/MODEL.md).
//! - optional velocities `<dof>_vel` (m/s or rad/s) and accelerations `<dof>_acc` (m/s² or
//!   rad/s²), each set all-or-nothing.
//!
//! Derivatives that are not given come from a not-a-knot cubic spline through the samples,
//! differentiated analytically: velocities from the coordinates; accelerations from the
//! velocity columns if given, else the second derivative of the coordinate spline. Lines
//! starting with `#` and blank lines are ignored.

use crate::dynamics::JointState;
use crate::error::{Error, Result};
use crate::model::{Dof, NDOF};
use crate::motion::sampled_spline::{spline_derivatives, MIN_SPLINE_SAMPLES};
use std::fmt::Write as _;
use std::path::Path;

/// Name of the time column.
pub const TIME_COLUMN: &str = "time_s";

/// Name of the velocity column of a DOF, e.g. `knee_vel`.
pub fn velocity_column(dof: Dof) -> String {
    format!("{}_vel", dof.name())
}

/// Name of the acceleration column of a DOF, e.g. `knee_acc`.
pub fn acceleration_column(dof: Dof) -> String {
    format!("{}_acc", dof.name())
}

/// Where a motion's velocities or accelerations came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DerivativeSource {
    /// Read from the file's columns.
    Columns,
    /// Differentiated from a not-a-knot cubic spline through the samples.
    Spline,
}

/// A sampled motion: times and full joint states.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionSamples {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// The state at each time.
    pub states: Vec<JointState<f64>>,
    /// Source of the velocities.
    pub velocities: DerivativeSource,
    /// Source of the accelerations.
    pub accelerations: DerivativeSource,
}

/// Largest motion CSV read, bytes (64 MB: about 100 000 frames of 31 columns; a lift has
/// hundreds). A larger file is refused before it is read.
pub const MAX_MOTION_CSV_BYTES: u64 = 64_000_000;

/// Read a motion CSV file (see the module documentation for the format).
pub fn read_motion_csv(path: &Path) -> Result<MotionSamples> {
    let text = crate::error::read_text_limited(path, MAX_MOTION_CSV_BYTES, "motion CSV")?;
    parse_motion_csv(&text, &path.display().to_string())
}

/// What a column holds.
#[derive(Clone, Copy, PartialEq)]
enum Col {
    Time,
    Q(usize),
    Qd(usize),
    Qdd(usize),
}

fn column_kind(name: &str) -> Option<Col> {
    if name == TIME_COLUMN {
        return Some(Col::Time);
    }
    for d in Dof::ALL {
        if name == d.name() {
            return Some(Col::Q(d.index()));
        }
        if name == velocity_column(d) {
            return Some(Col::Qd(d.index()));
        }
        if name == acceleration_column(d) {
            return Some(Col::Qdd(d.index()));
        }
    }
    None
}

fn required_columns() -> String {
    let mut s = TIME_COLUMN.to_string();
    for d in Dof::ALL {
        s.push_str(", ");
        s.push_str(d.name());
    }
    s
}

/// Largest |coordinate| accepted: z and y in m, the angles in rad (one full turn; a larger
/// angle is most likely in degrees).
pub const MAX_TRANSLATION_M: f64 = 10.0;
/// Largest |joint angle| accepted, rad (2π).
pub const MAX_ANGLE_RAD: f64 = std::f64::consts::TAU;
/// Smallest time step between samples accepted, s (1 µs: motion capture samples at up to a
/// few kHz; a smaller step is a unit mistake, and differentiating over it gives velocities
/// and torques of 10^300).
pub const MIN_TIME_STEP_S: f64 = 1e-6;

/// Check one coordinate sample against [`MAX_TRANSLATION_M`] / [`MAX_ANGLE_RAD`].
fn check_coordinate(dof: Dof, v: f64) -> std::result::Result<f64, String> {
    let translation = matches!(dof, Dof::Z | Dof::Y);
    if translation && v.abs() > MAX_TRANSLATION_M {
        return Err(format!(
            "{v} m is outside the allowed range ±{MAX_TRANSLATION_M} m"
        ));
    }
    if !translation && v.abs() > MAX_ANGLE_RAD {
        return Err(format!(
            "{v} rad is outside the allowed range ±2π rad (angles are in radians; was it given in degrees?)"
        ));
    }
    Ok(v)
}

/// Parse motion CSV text; `source_name` (the file) is named in every error.
pub fn parse_motion_csv(text: &str, source_name: &str) -> Result<MotionSamples> {
    let err = |field: String, msg: String| Error::input(source_name, field, msg);
    // A spreadsheet's UTF-8 byte-order mark is not part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or_else(|| {
        err(
            "header".into(),
            format!("empty file; expected a header with {}", required_columns()),
        )
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let mut kinds = Vec::with_capacity(names.len());
    for (k, name) in names.iter().enumerate() {
        let kind = column_kind(name).ok_or_else(|| {
            err(
                format!("line {header_line}, column {}", k + 1),
                format!(
                    "unknown column `{name}`; allowed: {}, and optional <dof>_vel, <dof>_acc",
                    required_columns()
                ),
            )
        })?;
        if kinds.contains(&kind) {
            return Err(err(
                format!("line {header_line}"),
                format!("column `{name}` appears twice"),
            ));
        }
        kinds.push(kind);
    }
    let missing = |want: &dyn Fn(usize) -> Col, label: &dyn Fn(Dof) -> String| -> Vec<String> {
        Dof::ALL
            .into_iter()
            .filter(|d| !kinds.contains(&want(d.index())))
            .map(label)
            .collect()
    };
    let mut missing_q = missing(&Col::Q, &|d| d.name().to_string());
    if !kinds.contains(&Col::Time) {
        missing_q.insert(0, TIME_COLUMN.to_string());
    }
    if !missing_q.is_empty() {
        return Err(err(
            format!("line {header_line} (header)"),
            format!(
                "missing column(s) {}; required: {}",
                missing_q.join(", "),
                required_columns()
            ),
        ));
    }
    let mut have = [false; 2];
    for (slot, (want, label)) in [
        (
            &Col::Qd as &dyn Fn(usize) -> Col,
            &velocity_column as &dyn Fn(Dof) -> String,
        ),
        (&Col::Qdd, &acceleration_column),
    ]
    .into_iter()
    .enumerate()
    {
        let miss = missing(want, label);
        have[slot] = miss.len() < NDOF;
        if have[slot] && !miss.is_empty() {
            return Err(err(
                format!("line {header_line} (header)"),
                format!(
                    "missing column(s) {}: give all ten or none",
                    miss.join(", ")
                ),
            ));
        }
    }

    let mut time_s = Vec::new();
    let mut states = Vec::new();
    let mut row_lines = Vec::new();
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            return Err(err(
                format!("line {line}"),
                format!(
                    "{} cells, but the header has {} columns",
                    cells.len(),
                    names.len()
                ),
            ));
        }
        let mut s = JointState::at_rest([0.0; NDOF]);
        let mut t = 0.0;
        for (k, cell) in cells.iter().enumerate() {
            let field = || format!("line {line}, column {}", names[k]);
            let v: f64 = cell
                .parse()
                .map_err(|_| err(field(), format!("`{cell}` is not a number")))?;
            if !v.is_finite() {
                return Err(err(field(), format!("{cell} is not a finite number")));
            }
            match kinds[k] {
                Col::Time => t = v,
                Col::Q(i) => {
                    s.q[i] = check_coordinate(Dof::ALL[i], v).map_err(|m| err(field(), m))?
                }
                Col::Qd(i) => s.qd[i] = v,
                Col::Qdd(i) => s.qdd[i] = v,
            }
        }
        if let Some(&prev) = time_s.last() {
            if t <= prev {
                return Err(err(
                    format!("line {line}, column {TIME_COLUMN}"),
                    format!("time {t} s is not after the previous sample's {prev} s; time must increase strictly"),
                ));
            }
            if t - prev < MIN_TIME_STEP_S {
                use crate::error::number;
                return Err(err(
                    format!("line {line}, column {TIME_COLUMN}"),
                    format!(
                        "time {} s is {} s after the previous sample's {} s; the allowed time step is at least {} s (are the times in seconds?)",
                        number(t),
                        number(t - prev),
                        number(prev),
                        number(MIN_TIME_STEP_S)
                    ),
                ));
            }
        }
        time_s.push(t);
        states.push(s);
        row_lines.push(line);
    }
    let need_spline = !(have[0] && have[1]);
    let min = if need_spline { MIN_SPLINE_SAMPLES } else { 1 };
    if time_s.len() < min {
        return Err(err(
            "rows".into(),
            format!(
                "{} sample(s); at least {min} are needed{}",
                time_s.len(),
                if need_spline {
                    " to differentiate by a cubic spline"
                } else {
                    ""
                }
            ),
        ));
    }
    let spline_of = |states: &mut Vec<JointState<f64>>, from_velocity: bool| {
        for i in 0..NDOF {
            let y: Vec<f64> = states
                .iter()
                .map(|s| if from_velocity { s.qd[i] } else { s.q[i] })
                .collect();
            let (d1, d2) = spline_derivatives(&time_s, &y);
            for (k, s) in states.iter_mut().enumerate() {
                if from_velocity {
                    s.qdd[i] = d1[k];
                } else {
                    if !have[0] {
                        s.qd[i] = d1[k];
                    }
                    if !have[1] {
                        s.qdd[i] = d2[k];
                    }
                }
            }
        }
    };
    if have[0] && !have[1] {
        spline_of(&mut states, true);
    } else if need_spline {
        spline_of(&mut states, false);
    }
    // Finite samples can still overflow the spline (e.g. times 1e300 apart, or 1e-320 apart).
    if let Some(k) = states
        .iter()
        .position(|s| s.qd.iter().chain(&s.qdd).any(|v| !v.is_finite()))
    {
        return Err(err(
            format!("line {}", row_lines[k]),
            "the velocities or accelerations differentiated from the samples are not finite \
             numbers; the times or coordinates are too extreme (time steps must be ordinary \
             positive numbers of seconds)"
                .into(),
        ));
    }
    let src = |given: bool| {
        if given {
            DerivativeSource::Columns
        } else {
            DerivativeSource::Spline
        }
    };
    Ok(MotionSamples {
        time_s,
        states,
        velocities: src(have[0]),
        accelerations: src(have[1]),
    })
}

/// Motion CSV text: `#` comment lines, the header (time, the coordinates and, when `rows`
/// carry them, the velocity and acceleration columns) and one line per sample (full
/// precision). The one writer of both forms of the format.
fn motion_csv_text<'a>(
    comments: &[String],
    derivatives: bool,
    rows: impl Iterator<Item = (f64, &'a [f64])>,
) -> String {
    let mut out = String::new();
    for c in comments {
        writeln!(out, "# {c}").unwrap();
    }
    out.push_str(TIME_COLUMN);
    for d in Dof::ALL {
        write!(out, ",{}", d.name()).unwrap();
    }
    if derivatives {
        for d in Dof::ALL {
            write!(out, ",{}", velocity_column(d)).unwrap();
        }
        for d in Dof::ALL {
            write!(out, ",{}", acceleration_column(d)).unwrap();
        }
    }
    out.push('\n');
    for (t, values) in rows {
        write!(out, "{t}").unwrap();
        for v in values {
            write!(out, ",{v}").unwrap();
        }
        out.push('\n');
    }
    out
}

/// The motion as CSV text with coordinates, velocities and accelerations (full precision).
pub fn format_motion_csv(time_s: &[f64], states: &[JointState<f64>]) -> String {
    let rows: Vec<[f64; 3 * NDOF]> = states
        .iter()
        .map(|s| {
            let mut r = [0.0; 3 * NDOF];
            r[..NDOF].copy_from_slice(&s.q);
            r[NDOF..2 * NDOF].copy_from_slice(&s.qd);
            r[2 * NDOF..].copy_from_slice(&s.qdd);
            r
        })
        .collect();
    motion_csv_text(
        &[],
        true,
        time_s.iter().zip(&rows).map(|(t, r)| (*t, r.as_slice())),
    )
}

/// Coordinates only as a motion CSV (`time_s` and the ten coordinates per sample, m and rad;
/// the reader differentiates a spline through them), after `comments` as `#` lines (each
/// without its `# `).
pub fn format_coordinates_csv(comments: &[String], time_s: &[f64], q: &[[f64; NDOF]]) -> String {
    motion_csv_text(
        comments,
        false,
        time_s.iter().zip(q).map(|(t, q)| (*t, q.as_slice())),
    )
}

/// Write a motion CSV file (see [`format_motion_csv`]).
pub fn write_motion_csv(path: &Path, time_s: &[f64], states: &[JointState<f64>]) -> Result<()> {
    crate::files::write_atomic(path, format_motion_csv(time_s, states).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples() -> (Vec<f64>, Vec<JointState<f64>>) {
        let t: Vec<f64> = (0..=40).map(|k| 0.025 * k as f64).collect();
        let states = t
            .iter()
            .map(|&t| {
                let mut s = JointState::at_rest([0.0; NDOF]);
                for i in 0..NDOF {
                    let w = 1.0 + i as f64 * 0.3;
                    s.q[i] = 0.1 * i as f64 + (w * t).sin();
                    s.qd[i] = w * (w * t).cos();
                    s.qdd[i] = -w * w * (w * t).sin();
                }
                s
            })
            .collect();
        (t, states)
    }

    #[test]
    fn written_motion_reads_back_exactly() {
        let (t, states) = samples();
        let m = parse_motion_csv(&format_motion_csv(&t, &states), "mem").unwrap();
        assert_eq!(m.time_s, t);
        assert_eq!(m.states, states);
        assert_eq!(m.velocities, DerivativeSource::Columns);
        assert_eq!(m.accelerations, DerivativeSource::Columns);
    }

    /// Times 1e-150 s apart (a unit mistake) once gave torques of 10^300 with exit code 0.
    #[test]
    fn time_steps_below_a_microsecond_are_refused_naming_line_and_range() {
        let (t, states) = samples();
        for scale in [1e-7, 1e-150] {
            let t: Vec<f64> = t.iter().map(|v| v * scale / 0.025).collect();
            let e = parse_motion_csv(&format_motion_csv(&t, &states), "fast.csv")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("fast.csv") && e.contains("column time_s") && e.contains("1e-6 s"),
                "{e}"
            );
        }
        let t: Vec<f64> = t.iter().map(|v| v * 2e-6 / 0.025).collect();
        assert!(parse_motion_csv(&format_motion_csv(&t, &states), "mem").is_ok());
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_first_column() {
        let (t, states) = samples();
        let text = format_motion_csv(&t, &states);
        let m = parse_motion_csv(&format!("\u{feff}{text}"), "mem").unwrap();
        assert_eq!(m, parse_motion_csv(&text, "mem").unwrap());
    }

    #[test]
    fn missing_derivatives_come_from_the_spline() {
        let (t, states) = samples();
        let full = format_motion_csv(&t, &states);
        // Keep time + coordinates only (the first 11 columns), and reorder two of them.
        let text: String = full
            .lines()
            .map(|l| {
                let mut c: Vec<&str> = l.split(',').take(11).collect();
                c.swap(3, 7);
                c.join(",") + "\n"
            })
            .collect();
        let m = parse_motion_csv(&text, "mem").unwrap();
        assert_eq!(m.velocities, DerivativeSource::Spline);
        for (a, b) in m.states.iter().zip(&states) {
            for i in 0..NDOF {
                assert!((a.q[i] - b.q[i]).abs() < 1e-15);
                assert!((a.qd[i] - b.qd[i]).abs() < 2e-3, "qd {i}");
                assert!((a.qdd[i] - b.qdd[i]).abs() < 0.2, "qdd {i}");
            }
        }
    }
}
