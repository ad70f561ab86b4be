//! Strength databases: the surfaces of a database, z ↔ percentile, and a surface fitted to
//! dynamometer rows.

use crate::error::{check_range, Error, Result};
use crate::lifting::task::{check_z, z_of_percentile};
use crate::model::{MASS_RANGE_KG, STATURE_RANGE_M};
use crate::strength::{
    self, fit_logistic, BodyScaling, BodySize, Direction, DirectionStrength, LogisticFit,
    StrengthDb, StrengthJoint, Surface, VelocityConvention,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A strength database by a built-in name or a file path (a path that exists wins).
pub fn load_database(spec: &str) -> Result<StrengthDb> {
    load_database_from_flag(spec, "--db")
}

/// [`load_database`] for the flag `flag` (`--db`, `strength fit --base`), which the error
/// names.
fn load_database_from_flag(spec: &str, flag: &str) -> Result<StrengthDb> {
    let path = Path::new(spec);
    if path.exists() {
        // A bad file is named with the flag it was given to (the file's own error inside).
        return StrengthDb::from_file(path).map_err(|e| {
            if e.is_input() {
                Error::input(flag, flag.trim_start_matches('-'), e.to_string())
            } else {
                e
            }
        });
    }
    if strength::BUILTIN_NAMES.contains(&spec) {
        return StrengthDb::builtin(spec);
    }
    Err(Error::input(
        flag,
        flag.trim_start_matches('-'),
        format!(
            "{spec:?} is neither a file nor a built-in database ({})",
            strength::BUILTIN_NAMES.join(", ")
        ),
    ))
}

/// A strength database given for tasks by their caller instead of each task's own (`--db` of
/// `percentile`, `predict`, `study`, …; a study request's `database`), as the name the tasks
/// then carry: a file that exists relative to the **working directory** wins and becomes its
/// absolute path, so every task finds the same file wherever its own file lies (a task's own
/// `strength.database` is relative to the task file); else a built-in name. The file is read
/// and checked here, so a bad database is refused before any work; errors name `flag` (e.g.
/// `--db: db: …`).
pub fn resolve_database_for_tasks(spec: &str, flag: &str) -> Result<String> {
    load_database_from_flag(spec, flag)?;
    let path = Path::new(spec);
    if !path.exists() {
        return Ok(spec.to_string());
    }
    let absolute = std::fs::canonicalize(path).map_err(|e| Error::read(path, e))?;
    Ok(absolute.display().to_string())
}

/// The joint of a name, or an error listing the names (`flag` names the source).
pub fn joint_named(flag: &str, name: &str) -> Result<StrengthJoint> {
    StrengthJoint::from_name(name).ok_or_else(|| {
        Error::input(
            flag,
            "joint",
            format!("unknown joint {name:?}; allowed: spine, shoulder, elbow, hip, knee, ankle"),
        )
    })
}

/// The body the limits are shown for: `stature_m`/`mass_kg` if given (checked against the
/// task file's ranges), else the database's reference body.
pub fn body_for(db: &StrengthDb, stature_m: Option<f64>, mass_kg: Option<f64>) -> Result<BodySize> {
    let reference = db
        .reference_body()
        .unwrap_or(strength::source::REFERENCE_BODY);
    let mass_kg = match mass_kg {
        Some(m) => check_range("--mass", "mass", m, MASS_RANGE_KG.0, MASS_RANGE_KG.1, "kg")?,
        None => reference.mass_kg,
    };
    let stature_m = match stature_m {
        Some(s) => check_range(
            "--stature",
            "stature",
            s,
            STATURE_RANGE_M.0,
            STATURE_RANGE_M.1,
            "m",
        )?,
        None => reference.stature_m,
    };
    Ok(BodySize { mass_kg, stature_m })
}

/// A point (anatomical flexion angle and velocity) at which to evaluate a joint's limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtPoint {
    /// The joint: spine, shoulder, elbow, hip, knee, ankle.
    pub joint: String,
    /// Anatomical flexion angle, rad.
    pub flexion_angle_rad: f64,
    /// Anatomical flexion velocity, rad/s.
    pub flexion_velocity_rad_s: f64,
}

/// What to show of a database.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrengthShowRequest {
    /// A built-in name or a database file.
    pub database: String,
    /// Stature, m (default: the database's reference body).
    pub stature_m: Option<f64>,
    /// Body mass, kg (default: the database's reference body).
    pub mass_kg: Option<f64>,
    /// Strength z-score (−3 to 5); `percentile` instead, if given.
    #[serde(default)]
    pub z: Option<f64>,
    /// Strength percentile, % (0.135–99.99997).
    #[serde(default)]
    pub percentile: Option<f64>,
    /// Points at which to evaluate the limits.
    #[serde(default)]
    pub at: Vec<AtPoint>,
}

/// An entry of a database with its isometric peak.
#[derive(Clone, Debug, Serialize)]
pub struct IsometricPeak {
    /// The entry as in the database.
    pub entry: DirectionStrength,
    /// Largest isometric torque over the valid angle range at the request's body and z, both
    /// sides, N·m.
    pub isometric_peak_nm: f64,
    /// The angle of that peak, rad.
    pub isometric_peak_angle_rad: f64,
}

/// A joint's limits at one point.
#[derive(Clone, Debug, Serialize)]
pub struct LimitsAt {
    /// Joint name.
    pub joint: &'static str,
    /// Anatomical flexion angle, rad.
    pub flexion_angle_rad: f64,
    /// Anatomical flexion velocity, rad/s.
    pub flexion_velocity_rad_s: f64,
    /// Upper (model-positive) limit, N·m.
    pub upper_nm: f64,
    /// Its anatomical direction.
    pub upper_direction: &'static str,
    /// Lower (model-negative) limit, N·m.
    pub lower_nm: f64,
    /// Its anatomical direction.
    pub lower_direction: &'static str,
    /// The point lies outside the surface's valid range (clamped).
    pub out_of_range: bool,
}

/// A database's surfaces (`dynlift strength show --json`).
#[derive(Clone, Debug, Serialize)]
pub struct StrengthShowResponse {
    /// Database name.
    pub database: String,
    /// Where it came from (file or built-in).
    pub source: String,
    /// Its description.
    pub description: String,
    /// How strength scales with body size.
    pub body_scaling: BodyScaling,
    /// The body shown.
    pub body: BodySize,
    /// The z-score shown.
    pub z: f64,
    /// Its percentile, %.
    pub percentile: f64,
    /// Every entry with its isometric peak.
    pub entries: Vec<IsometricPeak>,
    /// The limits at the requested points.
    pub at: Vec<LimitsAt>,
}

/// Number of angles sampled for an entry's isometric peak.
const ISOMETRIC_SAMPLES: usize = 181;

/// The largest isometric torque of an entry over its valid angle range, and its angle.
fn isometric_peak(e: &DirectionStrength, scale: f64, m_g_h: f64, z: f64) -> (f64, f64) {
    let mut best = (0.0, 0.0);
    for i in 0..ISOMETRIC_SAMPLES {
        let q = e.angle_range_rad[0]
            + (e.angle_range_rad[1] - e.angle_range_rad[0]) * i as f64
                / (ISOMETRIC_SAMPLES - 1) as f64;
        let (t, _) = e.peak_torque(q, 0.0, scale, m_g_h);
        if t > best.0 {
            best = (t, q);
        }
    }
    (best.0 * e.percentile_factor(z), best.1)
}

/// A database's entries, their isometric peaks and the limits at the requested points.
pub fn strength_show(request: &StrengthShowRequest) -> Result<StrengthShowResponse> {
    let db = load_database(&request.database)?;
    let body = body_for(&db, request.stature_m, request.mass_kg)?;
    let z = match (request.z, request.percentile) {
        (Some(z), _) => check_z("--z", "z", z)?,
        (None, Some(p)) => z_of_percentile("--percentile", "percentile", p)?,
        (None, None) => 0.0,
    };
    let scale = db.body_scaling.ratio(&body);
    let m_g_h = body.mass_kg * crate::GRAVITY_M_S2 * body.stature_m;
    let entries = db
        .entries()
        .map(|e| {
            let (peak, at) = isometric_peak(e, scale, m_g_h, z);
            IsometricPeak {
                entry: e.clone(),
                isometric_peak_nm: peak,
                isometric_peak_angle_rad: at,
            }
        })
        .collect();
    let at = request
        .at
        .iter()
        .map(|p| {
            let joint = joint_named("--at", &p.joint)?;
            // The ranges of dynamometer data (`strength fit`): beyond them a number is a
            // unit mistake (degrees for radians), not a joint state.
            let max_v = crate::strength::MAX_FIT_VELOCITY_RAD_S;
            for (field, v, limit, range) in [
                (
                    "flexion_angle_rad",
                    p.flexion_angle_rad,
                    crate::strength::MAX_FIT_ANGLE_RAD,
                    "±2π rad".to_string(),
                ),
                (
                    "flexion_velocity_rad_s",
                    p.flexion_velocity_rad_s,
                    max_v,
                    format!("±{max_v} rad/s"),
                ),
            ] {
                if v.is_nan() || v.abs() > limit {
                    return Err(crate::Error::input(
                        "--at",
                        field,
                        format!(
                            "{} is outside the allowed range {range}",
                            crate::error::number(v)
                        ),
                    ));
                }
            }
            let lim = db.limits(
                joint,
                &body,
                p.flexion_angle_rad,
                p.flexion_velocity_rad_s,
                z,
            );
            Ok(LimitsAt {
                joint: joint.name(),
                flexion_angle_rad: p.flexion_angle_rad,
                flexion_velocity_rad_s: p.flexion_velocity_rad_s,
                upper_nm: lim.upper,
                upper_direction: joint.model_positive_direction().name(),
                lower_nm: lim.lower,
                lower_direction: joint.model_negative_direction().name(),
                out_of_range: lim.out_of_range,
            })
        })
        .collect::<Result<_>>()?;
    Ok(StrengthShowResponse {
        database: db.name.clone(),
        source: db.source_name.clone(),
        description: db.description.clone(),
        body_scaling: db.body_scaling,
        body,
        z,
        percentile: strength::percentile_from_z(z),
        entries,
        at,
    })
}

/// A z-score and its percentile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ZPercentile {
    /// z-score.
    pub z: f64,
    /// 100·Φ(z), %.
    pub percentile: f64,
}

/// The percentile of a z-score (any finite z).
pub fn strength_percentile(z: f64) -> Result<ZPercentile> {
    if !z.is_finite() {
        return Err(Error::input(
            "z",
            "z",
            format!("{z} is not a finite number"),
        ));
    }
    Ok(ZPercentile {
        z,
        percentile: strength::percentile_from_z(z),
    })
}

/// The z-score of a percentile (strictly between 0 and 100 %).
pub fn strength_z(percentile: f64) -> Result<ZPercentile> {
    Ok(ZPercentile {
        z: strength::z_from_percentile(percentile)?,
        percentile,
    })
}

/// Dynamometer rows to fit a logistic surface to, and where the entry goes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StrengthFitRequest {
    /// The fit CSV's text (angle_rad|angle_deg, velocity_rad_s|velocity_deg_s, torque_nm[, sd_nm]).
    pub data_csv: String,
    /// The data's name in errors and in the entry's provenance (its file).
    pub data_source: String,
    /// Joint: spine, shoulder, elbow, hip, knee, ankle.
    pub joint: String,
    /// positive | negative (model sign) or the anatomical name.
    pub direction: String,
    /// Base database (name or file) the entry is put into.
    pub base: String,
    /// Velocity convention of the data: shortening or flexion.
    pub velocity_convention: String,
    /// CV when the data have no sd_nm column.
    pub cv: Option<f64>,
    /// Sides the data describe (1 or 2).
    pub sides: u32,
    /// Mass of the tested subject(s), kg (with `subject_stature_m`): rescales to the base's
    /// reference body.
    pub subject_mass_kg: Option<f64>,
    /// Stature of the tested subject(s), m.
    pub subject_stature_m: Option<f64>,
    /// Provenance text of the entry (default: a description of the fit).
    pub source: Option<String>,
    /// Where the database will be written (echoed in the response).
    pub out: String,
}

/// The fitted entry (`dynlift strength fit --json`).
#[derive(Clone, Debug, Serialize)]
pub struct StrengthFitResponse {
    /// Joint name.
    pub joint: &'static str,
    /// Anatomical direction.
    pub direction: &'static str,
    /// The fit (coefficients for the tested body, residuals, ranges).
    pub fit: LogisticFit,
    /// The CV used.
    pub cv: f64,
    /// The database file written.
    pub out: String,
}

/// The logistic coefficients that carry the torque's magnitude (c1, c2, c5, c8 of SPEC §4:
/// the offset and the three bell amplitudes); the others are angles, velocities and widths.
const MAGNITUDE_COEFFICIENTS: [usize; 4] = [0, 1, 4, 7];

/// Fit a logistic surface to dynamometer rows; returns the response and the base database
/// with the fitted entry (to be written by the caller).
pub fn strength_fit(request: &StrengthFitRequest) -> Result<(StrengthFitResponse, StrengthDb)> {
    let data_name = &request.data_source;
    let joint = joint_named("--joint", &request.joint)?;
    let direction = match request.direction.to_ascii_lowercase().as_str() {
        "positive" | "+" => joint.model_positive_direction(),
        "negative" | "-" => joint.model_negative_direction(),
        other => Direction::from_name(other)
            .filter(|d| joint.model_sign_of(*d).is_some())
            .ok_or_else(|| {
                let [p, n] = joint.directions();
                Error::input(
                    "--direction",
                    "direction",
                    format!("{other:?} is not a direction of the {joint}; allowed: positive ({p}), negative ({n})"),
                )
            })?,
    };
    let velocity_convention = match request.velocity_convention.as_str() {
        "shortening" => VelocityConvention::Shortening,
        "flexion" => VelocityConvention::Flexion,
        other => {
            return Err(Error::input(
                "--velocity-convention",
                "velocity_convention",
                format!("{other:?}; allowed: shortening, flexion"),
            ))
        }
    };
    if let Some(cv) = request.cv {
        // Checked here, before the fit, so that the error names the flag (0 and 1 excluded).
        if !(cv.is_finite() && cv > 0.0 && cv < 1.0) {
            return Err(Error::input(
                "--cv",
                "cv",
                format!(
                    "{} is outside the allowed range 0 < CV < 1 (the SD of the strength as a \
                     fraction of its mean)",
                    crate::error::number(cv)
                ),
            ));
        }
    }
    let base = load_database_from_flag(&request.base, "--base")?;
    // A spreadsheet's UTF-8 byte-order mark is not part of the first column's name.
    let data_csv = request
        .data_csv
        .strip_prefix('\u{feff}')
        .unwrap_or(&request.data_csv);
    let samples = strength::read_fit_csv(data_csv, data_name)?;
    // A fit that fails on the data is a fault of the data: name the file.
    let fit = fit_logistic(&samples, data_name).map_err(|e| match e {
        Error::Numerical(m) => Error::input(
            data_name,
            "torque_nm",
            format!("{m}: no logistic surface fits these torques (are they in N·m?)"),
        ),
        e => e,
    })?;
    let cv = match (fit.cv, request.cv) {
        (_, Some(cv)) => cv,
        (Some(cv), None) => cv,
        (None, None) => {
            return Err(Error::input(
                data_name,
                "column sd_nm",
                "missing: the CV comes from a per-row sd_nm column, or give --cv",
            ))
        }
    };
    // Coefficients for the base's reference body.
    let mut c = fit.coefficients;
    match (request.subject_mass_kg, request.subject_stature_m) {
        (Some(m), Some(h)) => {
            check_range(
                "--subject-mass",
                "subject_mass",
                m,
                MASS_RANGE_KG.0,
                MASS_RANGE_KG.1,
                "kg",
            )?;
            check_range(
                "--subject-stature",
                "subject_stature",
                h,
                STATURE_RANGE_M.0,
                STATURE_RANGE_M.1,
                "m",
            )?;
            if let Some(reference) = base.reference_body() {
                let s = (reference.mass_kg * reference.stature_m) / (m * h);
                for k in MAGNITUDE_COEFFICIENTS {
                    c[k] *= s;
                }
            }
        }
        (None, None) => {}
        _ => {
            return Err(Error::input(
                "--subject-mass",
                "subject",
                "give both --subject-mass and --subject-stature",
            ))
        }
    }
    let entry = DirectionStrength {
        joint,
        direction,
        model_sign: joint.model_sign_of(direction).unwrap_or(1.0),
        surface: Surface::Logistic { c },
        cv,
        sides: request.sides,
        velocity_convention,
        angle_range_rad: fit.angle_range_rad,
        velocity_range_rad_s: fit.velocity_range_rad_s,
        source: request.source.clone().unwrap_or_else(|| {
            format!(
                "Logistic least-squares fit to {} ({} rows; RMSE {:.2} N·m, R² {:.4})",
                data_name, fit.rows, fit.rmse_nm, fit.r_squared
            )
        }),
    };
    let db = base.with_entry(entry).map_err(|e| {
        Error::input(
            data_name,
            "fitted entry",
            format!("the fitted entry for {joint} {direction} is not valid: {e}"),
        )
    })?;
    Ok((
        StrengthFitResponse {
            joint: joint.name(),
            direction: direction.name(),
            fit,
            cv,
            out: request.out.clone(),
        },
        db,
    ))
}
