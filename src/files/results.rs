//! Result files of a prediction (`motion.csv`, `torques.csv`, `ground.csv`) and a study's
//! `results.csv`, written through the one atomic writer ([`crate::files::atomic`]).

use crate::dynamics::id_series::zmp_inside_fsr;
use crate::dynamics::JointState;
use crate::error::Result;
use crate::lifting::predict::TimeSeries;
use crate::model::Dof;
use crate::percentile::study::StudyRow;
use crate::strength::StrengthJoint;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use super::atomic::{write_atomic, write_json};
use super::result_dir::{GROUND_FILE, MOTION_FILE, TORQUES_FILE};

/// Column names of `torques.csv` and `ground.csv`, for their writers and readers.
pub mod columns {
    use crate::model::Dof;

    /// Time, s (both files; the motion CSV's too).
    pub const TIME: &str = crate::files::motion_csv::TIME_COLUMN;
    /// Residual generalised force of z, N.
    pub const RESIDUAL_Z: &str = "residual_z_n";
    /// Residual generalised force of y, N.
    pub const RESIDUAL_Y: &str = "residual_y_n";
    /// Residual generalised moment of β, N·m.
    pub const RESIDUAL_BETA: &str = "residual_beta_nm";
    /// Horizontal GRF, N.
    pub const GRF_HORIZONTAL: &str = "grf_horizontal_n";
    /// Vertical GRF, N.
    pub const GRF_VERTICAL: &str = "grf_vertical_n";
    /// ZMP, forward of the ankle, m.
    pub const ZMP: &str = "zmp_m";
    /// Heel end of the foot support region, m.
    pub const FSR_HEEL: &str = "fsr_heel_m";
    /// Toe end of the foot support region, m.
    pub const FSR_TOE: &str = "fsr_toe_m";
    /// Whether the ZMP lies inside the foot support region ([`crate::dynamics::id_series::zmp_inside_fsr`]).
    pub const ZMP_INSIDE_FSR: &str = "zmp_inside_fsr";

    /// A body joint's torque column, e.g. `hip_torque_nm`.
    pub fn torque(dof: Dof) -> String {
        format!("{}_torque_nm", dof.name())
    }
}

/// `motion.csv`: time and every DOF's coordinate, velocity and acceleration (the motion CSV
/// format of docs/MODEL.md, readable by `dynlift inverse-dynamics`).
pub fn format_motion(series: &TimeSeries) -> String {
    let states: Vec<JointState<f64>> = (0..series.t.len())
        .map(|i| JointState {
            q: series.q[i],
            qd: series.qd[i],
            qdd: series.qdd[i],
        })
        .collect();
    super::motion_csv::format_motion_csv(&series.t, &states)
}

/// `torques.csv`: time, each body joint's torque (model sign, N·m, GRF applied), the dynamic
/// lower/upper limits at the prediction's z and the static ones (if a static database was
/// given), and the global-DOF residuals.
pub fn format_torques(series: &TimeSeries) -> String {
    let mut out = String::from(columns::TIME);
    for d in Dof::BODY {
        write!(out, ",{}", columns::torque(d)).unwrap();
    }
    for j in StrengthJoint::ALL {
        let n = j.name();
        write!(out, ",{n}_dynamic_lower_nm,{n}_dynamic_upper_nm").unwrap();
        if series.static_limits.is_some() {
            write!(out, ",{n}_static_lower_nm,{n}_static_upper_nm").unwrap();
        }
    }
    writeln!(
        out,
        ",{},{},{}",
        columns::RESIDUAL_Z,
        columns::RESIDUAL_Y,
        columns::RESIDUAL_BETA
    )
    .unwrap();
    for i in 0..series.t.len() {
        write!(out, "{}", series.t[i]).unwrap();
        for d in Dof::BODY {
            write!(out, ",{}", series.tau[i][d.index()]).unwrap();
        }
        for k in 0..StrengthJoint::ALL.len() {
            let (lo, hi) = series.dynamic_limits[i][k];
            write!(out, ",{lo},{hi}").unwrap();
            if let Some(s) = &series.static_limits {
                let (lo, hi) = s[i][k];
                write!(out, ",{lo},{hi}").unwrap();
            }
        }
        let tau = &series.tau[i];
        writeln!(out, ",{},{},{}", tau[0], tau[1], tau[2]).unwrap();
    }
    out
}

/// `ground.csv`: time, GRF (horizontal, vertical, N), ZMP (forward of the ankle, m), the foot
/// support region bounds (heel, toe, m) and whether the ZMP lies inside.
pub fn format_ground(series: &TimeSeries) -> String {
    let mut out = [
        columns::TIME,
        columns::GRF_HORIZONTAL,
        columns::GRF_VERTICAL,
        columns::ZMP,
        columns::FSR_HEEL,
        columns::FSR_TOE,
        columns::ZMP_INSIDE_FSR,
    ]
    .join(",");
    out.push('\n');
    let (heel, toe) = series.fsr;
    for i in 0..series.t.len() {
        let zmp = series.zmp[i];
        let inside = zmp_inside_fsr(zmp, (heel, toe), series.grf[i][1]);
        writeln!(
            out,
            "{},{},{},{},{},{},{}",
            series.t[i], series.grf[i][0], series.grf[i][1], zmp, heel, toe, inside
        )
        .unwrap();
    }
    out
}

/// Write the three CSV files of a prediction into `dir`; returns their paths.
pub fn write_series(dir: &Path, series: &TimeSeries) -> Result<Vec<PathBuf>> {
    let files = [
        (MOTION_FILE, format_motion(series)),
        (TORQUES_FILE, format_torques(series)),
        (GROUND_FILE, format_ground(series)),
    ];
    let mut paths = Vec::new();
    for (name, text) in files {
        let p = dir.join(name);
        write_atomic(&p, text.as_bytes())?;
        paths.push(p);
    }
    Ok(paths)
}

/// Whether a study row carries its task's inputs (box weight, duration, hand positions). The
/// row of a task file that could not be read or parsed has no task: its input numbers are
/// placeholders (0, [`StudyRow::error_row`]), which the table and `results.csv` show empty
/// rather than as a 0 N box lifted in 0 s. A task's duration is never 0 (0.2–10 s), so a 0 s
/// duration on an error row marks the placeholders.
pub fn study_row_has_inputs(r: &StudyRow) -> bool {
    !(r.status == crate::percentile::study::RowStatus::Error && r.duration_s == 0.0)
}

/// A study's `results.csv`: one row per task (name, box weight N, duration s, the hands'
/// start and end z, y m, the status word, z*, percentile %, capable %, the limiting direction
/// quoted, solves, wall time ms); an absent number is an empty cell (also the inputs of a
/// task file that could not be read, [`study_row_has_inputs`]).
pub fn format_study_csv(rows: &[StudyRow]) -> String {
    let mut s = String::from(
        "task,box_weight_n,duration_s,hand_start_z_m,hand_start_y_m,hand_end_z_m,hand_end_y_m,status,z,percentile,capable_percent,limiting,solves,time_ms\n",
    );
    for r in rows {
        let o = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
        // A task file that could not be read has no inputs: empty cells, not zeros.
        let input = |v: f64| o(study_row_has_inputs(r).then_some(v));
        let [z0, y0, z1, y1] = r.hands_m.map(input);
        writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},\"{}\",{},{}",
            r.task,
            input(r.box_weight_n),
            input(r.duration_s),
            z0,
            y0,
            z1,
            y1,
            r.status,
            o(r.z),
            o(r.percentile),
            o(r.capable_percent),
            r.limiting,
            r.solves,
            r.time_ms
        )
        .unwrap();
    }
    s
}
