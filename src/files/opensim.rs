//! The predicted lift in OpenSim's storage formats: coordinates as a `.mot` (degrees), joint
//! moments and ground reactions as `.sto`, so the lift can be viewed and post-processed in
//! OpenSim. The mapping of dynlift's 10 DOF to OpenSim coordinate names is [`COORDINATES`]
//! (names and signs of the Rajagopal et al. 2016 full-body model); docs/REPORT.md explains it.
//!
//! Conventions:
//! - OpenSim's ground frame is X forward, Y up, Z to the right; dynlift's `[z, y]` are X and Y,
//!   with the same origin (the ankle's projection on the floor).
//! - The pelvis translation is dynlift's hip point (`pelvis_ty` = standing hip height + y); an
//!   OpenSim model whose pelvis origin is not at the hip joint needs that offset added.
//! - Joint angles are anatomical (0 = neutral, as dynlift's flexion angles), signed as the
//!   OpenSim coordinate is; arms and legs are written for both sides with the same value.
//! - Moments of the bilateral joints are split half to each side (dynlift's arms and legs are
//!   both sides combined); the ground reaction likewise, half under each foot, at the ZMP.

use crate::model::{Dof, Model, NDOF};
use crate::{Error, Result};
use std::fmt::Write as _;

/// One OpenSim coordinate written from a dynlift DOF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordinate {
    /// OpenSim coordinate name without side suffix, e.g. "hip_flexion".
    pub name: &'static str,
    /// The dynlift DOF it comes from.
    pub dof: Dof,
    /// For body joints: OpenSim value = `sign` · dynlift anatomical flexion angle; for the
    /// pelvis: OpenSim value = `sign` · q (+ hip height for `pelvis_ty`).
    pub sign: f64,
    /// Whether OpenSim has a right and a left copy (`_r`, `_l`).
    pub bilateral: bool,
}

const fn c(name: &'static str, dof: Dof, sign: f64, bilateral: bool) -> Coordinate {
    Coordinate {
        name,
        dof,
        sign,
        bilateral,
    }
}

/// dynlift DOF → OpenSim coordinate (see the module documentation and docs/REPORT.md).
pub const COORDINATES: [Coordinate; NDOF] = [
    c("pelvis_tx", Dof::Z, 1.0, false),
    c("pelvis_ty", Dof::Y, 1.0, false),
    // OpenSim + = posterior tilt (the trunk backward); dynlift + β turns up toward forward.
    c("pelvis_tilt", Dof::Beta, -1.0, false),
    c("lumbar_extension", Dof::Spine, -1.0, false),
    c("arm_flex", Dof::Shoulder, 1.0, true),
    c("elbow_flex", Dof::Elbow, 1.0, true),
    c("hip_flexion", Dof::Hip, 1.0, true),
    c("knee_angle", Dof::Knee, 1.0, true),
    c("ankle_angle", Dof::Ankle, 1.0, true),
    // OpenSim + = toe extension (dorsiflexion); dynlift's MTP flexion angle is + toward flexion.
    c("mtp_angle", Dof::Mtp, -1.0, true),
];

/// Column names of a coordinate (one, or `_r` and `_l`).
fn names(co: &Coordinate, suffix: &str) -> Vec<String> {
    if co.bilateral {
        vec![
            format!("{}_r{suffix}", co.name),
            format!("{}_l{suffix}", co.name),
        ]
    } else {
        vec![format!("{}{suffix}", co.name)]
    }
}

/// An OpenSim storage table (`.mot` / `.sto`): a name, whether angles are in degrees, the
/// column labels (the first is `time`) and the rows.
#[derive(Clone, Debug, PartialEq)]
pub struct Storage {
    /// The first header line (the table's name).
    pub name: String,
    /// `inDegrees=yes`: rotational columns are in degrees.
    pub in_degrees: bool,
    /// Column labels, `time` first.
    pub columns: Vec<String>,
    /// One row per time, as many values as columns.
    pub rows: Vec<Vec<f64>>,
}

impl Storage {
    /// The values of the column `name`, if present.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// The storage as OpenSim text: header (`name`, `version=1`, `nRows`, `nColumns`,
    /// `inDegrees`, `endheader`), then tab-separated labels and rows.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        writeln!(s, "{}", self.name).unwrap();
        writeln!(s, "version=1").unwrap();
        writeln!(s, "nRows={}", self.rows.len()).unwrap();
        writeln!(s, "nColumns={}", self.columns.len()).unwrap();
        writeln!(
            s,
            "inDegrees={}",
            if self.in_degrees { "yes" } else { "no" }
        )
        .unwrap();
        writeln!(s, "endheader").unwrap();
        writeln!(s, "{}", self.columns.join("\t")).unwrap();
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(|v| format!("{v:.9}")).collect();
            writeln!(s, "{}", cells.join("\t")).unwrap();
        }
        s
    }

    /// Parse OpenSim storage text; `source_name` names it in errors. The header must end with
    /// `endheader`; `nRows`/`nColumns`, when given, must match the table.
    pub fn parse(text: &str, source_name: &str) -> Result<Storage> {
        let bad = |field: &str, msg: String| Error::input(source_name, field, msg);
        let mut lines = text.lines();
        let mut name = String::new();
        let mut in_degrees = false;
        let mut n_rows: Option<usize> = None;
        let mut n_cols: Option<usize> = None;
        let mut ended = false;
        for (i, line) in lines.by_ref().enumerate() {
            let l = line.trim();
            if l == "endheader" {
                ended = true;
                break;
            }
            if i == 0 && !l.contains('=') {
                name = l.to_string();
                continue;
            }
            if let Some((k, v)) = l.split_once('=') {
                let count = |v: &str| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| bad(k, format!("\"{v}\" is not a count")))
                };
                match k.trim() {
                    "nRows" => n_rows = Some(count(v)?),
                    "nColumns" => n_cols = Some(count(v)?),
                    "inDegrees" => in_degrees = v.trim().eq_ignore_ascii_case("yes"),
                    _ => {}
                }
            }
        }
        if !ended {
            return Err(bad("endheader", "the header has no endheader line".into()));
        }
        let columns: Vec<String> = lines
            .next()
            .ok_or_else(|| bad("columns", "no column labels after endheader".into()))?
            .split('\t')
            .map(|s| s.trim().to_string())
            .collect();
        if columns.first().map(String::as_str) != Some("time") {
            return Err(bad("columns", "the first column must be \"time\"".into()));
        }
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
            let row: Vec<f64> = line
                .split_whitespace()
                .map(|v| {
                    v.parse::<f64>()
                        .map_err(|_| bad("rows", format!("row {}: \"{v}\" is not a number", i + 1)))
                })
                .collect::<Result<_>>()?;
            if row.len() != columns.len() {
                return Err(bad(
                    "rows",
                    format!(
                        "row {} has {} values for {} columns",
                        i + 1,
                        row.len(),
                        columns.len()
                    ),
                ));
            }
            rows.push(row);
        }
        if let Some(n) = n_cols.filter(|n| *n != columns.len()) {
            return Err(bad(
                "nColumns",
                format!("header says {n}, the table has {}", columns.len()),
            ));
        }
        if let Some(n) = n_rows.filter(|n| *n != rows.len()) {
            return Err(bad(
                "nRows",
                format!("header says {n}, the table has {}", rows.len()),
            ));
        }
        Ok(Storage {
            name,
            in_degrees,
            columns,
            rows,
        })
    }
}

/// The OpenSim value (degrees for rotations, m for translations) of DOF `co` at q.
fn to_opensim(model: &Model, co: &Coordinate, q: &[f64; NDOF]) -> f64 {
    let v = q[co.dof.index()];
    match co.dof {
        Dof::Z => v,
        Dof::Y => v + model.hip_height_m,
        Dof::Beta => (co.sign * v).to_degrees(),
        d => {
            let a = model.joint_anatomy(d).expect("body joint");
            (co.sign * a.flexion_angle(v)).to_degrees()
        }
    }
}

/// Inverse of [`to_opensim`]: the dynlift coordinate (rad or m) of an OpenSim value.
fn from_opensim(model: &Model, co: &Coordinate, v: f64, in_degrees: bool) -> f64 {
    let rad = |v: f64| if in_degrees { v.to_radians() } else { v };
    match co.dof {
        Dof::Z => v,
        Dof::Y => v - model.hip_height_m,
        Dof::Beta => co.sign * rad(v),
        d => {
            let a = model.joint_anatomy(d).expect("body joint");
            a.neutral_rad + co.sign * rad(v) / a.flexion_sign
        }
    }
}

/// A storage with `time` and, per coordinate of [`COORDINATES`], the columns
/// `names(co, suffix(co))` holding `value(co, sample)` at each time; a bilateral coordinate's
/// value is written to both sides, halved on each when `split_bilateral`.
fn coordinate_storage(
    name: &str,
    in_degrees: bool,
    t: &[f64],
    samples: &[[f64; NDOF]],
    suffix: impl Fn(&Coordinate) -> &'static str,
    value: impl Fn(&Coordinate, &[f64; NDOF]) -> f64,
    split_bilateral: bool,
) -> Storage {
    let mut columns = vec!["time".to_string()];
    for co in &COORDINATES {
        columns.extend(names(co, suffix(co)));
    }
    let rows = t
        .iter()
        .zip(samples)
        .map(|(t, x)| {
            let mut r = vec![*t];
            for co in &COORDINATES {
                let v = value(co, x);
                match (co.bilateral, split_bilateral) {
                    (false, _) => r.push(v),
                    (true, false) => r.extend([v, v]),
                    (true, true) => r.extend([0.5 * v, 0.5 * v]),
                }
            }
            r
        })
        .collect();
    Storage {
        name: name.to_string(),
        in_degrees,
        columns,
        rows,
    }
}

/// The `.mot` of a motion: time and every OpenSim coordinate of [`COORDINATES`], degrees.
pub fn motion_storage(model: &Model, name: &str, t: &[f64], q: &[[f64; NDOF]]) -> Storage {
    coordinate_storage(
        name,
        true,
        t,
        q,
        |_| "",
        |co, q| to_opensim(model, co, q),
        false,
    )
}

/// Read a motion back from a `.mot` written by [`motion_storage`] (right side for the
/// bilateral coordinates): times and dynlift coordinates (rad, m).
pub fn motion_from_storage(
    model: &Model,
    mot: &Storage,
    source_name: &str,
) -> Result<(Vec<f64>, Vec<[f64; NDOF]>)> {
    let mut cols = Vec::new();
    for co in &COORDINATES {
        let label = names(co, "").remove(0);
        let v = mot.column(&label).ok_or_else(|| {
            Error::input(
                source_name,
                label.clone(),
                "this coordinate column is missing",
            )
        })?;
        cols.push(v);
    }
    let t = mot.column("time").unwrap_or_default();
    let q = (0..t.len())
        .map(|i| {
            std::array::from_fn(|k| {
                from_opensim(model, &COORDINATES[k], cols[k][i], mot.in_degrees)
            })
        })
        .collect();
    Ok((t, q))
}

/// The `.sto` of joint moments (N·m) and pelvis residual forces (N) in OpenSim's
/// inverse-dynamics labels (`<coordinate>_moment`, `<coordinate>_force`). `tau` is dynlift's
/// generalised force per DOF (model sign); bilateral moments are split half to each side.
pub fn torque_storage(model: &Model, name: &str, t: &[f64], tau: &[[f64; NDOF]]) -> Storage {
    let suffix = |co: &Coordinate| {
        if co.dof.is_prismatic() {
            "_force"
        } else {
            "_moment"
        }
    };
    // The OpenSim coordinate is sign·flexion_sign·q (+ offset), so its generalised force is
    // sign·flexion_sign·τ (both factors are ±1).
    let value = |co: &Coordinate, tau: &[f64; NDOF]| {
        let f = match co.dof {
            Dof::Z | Dof::Y | Dof::Beta => co.sign,
            d => co.sign * model.joint_anatomy(d).expect("body joint").flexion_sign,
        };
        f * tau[co.dof.index()]
    };
    coordinate_storage(name, false, t, tau, suffix, value, true)
}

/// The `.sto` of the ground reaction, half under each foot, in OpenSim's external-loads
/// labels: `{r,l}_ground_force_v{x,y,z}` (N), `{r,l}_ground_force_p{x,y,z}` (m, the ZMP; the
/// lateral position is 0) and `{r,l}_ground_torque_{x,y,z}` (N·m, 0: the force acts at the ZMP).
pub fn grf_storage(name: &str, t: &[f64], grf: &[[f64; 2]], zmp: &[f64]) -> Storage {
    let mut columns = vec!["time".to_string()];
    for side in ["r", "l"] {
        for k in ["vx", "vy", "vz", "px", "py", "pz"] {
            columns.push(format!("{side}_ground_force_{k}"));
        }
    }
    for side in ["r", "l"] {
        for k in ["x", "y", "z"] {
            columns.push(format!("{side}_ground_torque_{k}"));
        }
    }
    let rows = (0..t.len().min(grf.len()).min(zmp.len()))
        .map(|i| {
            let mut r = vec![t[i]];
            for _ in 0..2 {
                r.extend([0.5 * grf[i][0], 0.5 * grf[i][1], 0.0, zmp[i], 0.0, 0.0]);
            }
            r.extend([0.0; 6]);
            r
        })
        .collect();
    Storage {
        name: name.to_string(),
        in_degrees: false,
        columns,
        rows,
    }
}
