//! `dynlift strength …`: show, plot and fit strength databases; z ↔ percentile.

use std::path::PathBuf;

use dynlift::api;
use dynlift::strength::{Direction, StrengthJoint, VelocityConvention};
use dynlift::Error;

/// Arguments of `dynlift strength`.
#[derive(clap::Args, Debug)]
pub struct StrengthArgs {
    #[command(subcommand)]
    command: StrengthCommand,
}

#[derive(clap::Subcommand, Debug)]
enum StrengthCommand {
    /// Every joint and direction of a database: surface kind, CV, valid range, source; limits at
    /// given (angle, velocity) with --at.
    Show(Box<ShowArgs>),
    /// Percentile (0–100) of a z-score: 100·Φ(z).
    #[command(allow_negative_numbers = true)]
    Percentile {
        /// z-score.
        z: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// z-score of a percentile (strictly between 0 and 100).
    #[command(allow_negative_numbers = true)]
    Z {
        /// Percentile, %.
        percentile: f64,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Plot each joint and direction's surface over its valid range (SVG and PNG).
    Plot(Box<PlotArgs>),
    /// Fit the SPEC §4 logistic surface to dynamometer rows and write a database with it.
    Fit(Box<FitArgs>),
}

#[derive(clap::Args, Debug)]
struct BodyAndDb {
    /// Strength database: a TOML file, or a built-in name (default-male, static-male,
    /// anderson-male, male-spine-chaffin, male-spine-gymnast, male-spine-flat,
    /// male-paper-sources, female-18-25, female-55-65, female-over-65, male-55-65, male-over-65).
    #[arg(long, default_value = "default-male")]
    db: String,
    /// Stature, m (default: the database's reference body).
    #[arg(long)]
    stature: Option<f64>,
    /// Body mass, kg (default: the database's reference body).
    #[arg(long)]
    mass: Option<f64>,
}

#[derive(clap::Args, Debug)]
struct ShowArgs {
    #[command(flatten)]
    common: BodyAndDb,
    /// z-score for the limits (default 0).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "percentile")]
    z: Option<f64>,
    /// Percentile for the limits, % (instead of --z).
    #[arg(long)]
    percentile: Option<f64>,
    /// Evaluate the limits at `joint=NAME,q=ANGLE_RAD,v=VELOCITY_RAD_S` (anatomical flexion
    /// angle and velocity; `q_deg=`, `v_deg_s=` in degrees; without `v=` the velocity is 0,
    /// isometric; |q| ≤ 2π rad, |v| ≤ 50 rad/s); repeatable.
    #[arg(long, allow_hyphen_values = true)]
    at: Vec<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct PlotArgs {
    #[command(flatten)]
    common: BodyAndDb,
    /// Output directory (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// TTF/OTF font for the figure text (default: $DYNLIFT_FONT, else the bundled DejaVu
    /// Sans).
    #[arg(long)]
    font: Option<PathBuf>,
    /// Print the files written as JSON.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct FitArgs {
    /// CSV with a header: angle_rad|angle_deg, velocity_rad_s|velocity_deg_s, torque_nm[, sd_nm].
    #[arg(long)]
    data: PathBuf,
    /// Joint: spine, shoulder, elbow, hip, knee, ankle.
    #[arg(long)]
    joint: String,
    /// Direction: positive | negative (model sign) or the anatomical name (flexion, extension,
    /// plantarflexion, dorsiflexion).
    #[arg(long)]
    direction: String,
    /// Output database file (the base database with this entry replaced).
    #[arg(long)]
    out: PathBuf,
    /// Base database the fitted entry is put into.
    #[arg(long, default_value = "default-male")]
    base: String,
    /// Velocity column convention: shortening (+ = concentric for this direction) or flexion.
    #[arg(long, default_value = "shortening")]
    velocity_convention: String,
    /// CV to use when the data have no sd_nm column.
    #[arg(long)]
    cv: Option<f64>,
    /// Sides the data describe (1 = one side, doubled for bilateral joints; 2 = both).
    #[arg(long, default_value_t = 1)]
    sides: u32,
    /// Body mass of the tested subject(s), kg: rescales the fit to the base's reference body.
    #[arg(long)]
    subject_mass: Option<f64>,
    /// Stature of the tested subject(s), m (with --subject-mass).
    #[arg(long)]
    subject_stature: Option<f64>,
    /// Provenance text for the entry.
    #[arg(long)]
    source: Option<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Largest dynamometer CSV `strength fit` reads, bytes (16 MB: hundreds of thousands of
/// rows; a dynamometer session has hundreds). A larger file is refused before it is read.
const MAX_FIT_CSV_BYTES: u64 = 16_000_000;

/// Run `dynlift strength …`.
pub fn run(args: StrengthArgs) -> anyhow::Result<()> {
    match args.command {
        StrengthCommand::Show(a) => show(*a),
        StrengthCommand::Percentile { z, json } => {
            let r = api::strength_percentile(z)?;
            if json {
                outln!("{}", serde_json::to_string(&r)?);
            } else {
                let p = r.percentile;
                // `number`: 1e308 as "1e308", not three hundred digits.
                let z = dynlift::error::number(z);
                outln!("z = {z}  →  percentile {p:.2} % ({p:.6})");
            }
            Ok(())
        }
        StrengthCommand::Z { percentile, json } => {
            let r = api::strength_z(percentile)?;
            if json {
                outln!("{}", serde_json::to_string(&r)?);
            } else {
                let z = r.z;
                let percentile = dynlift::error::number(percentile);
                outln!("percentile {percentile} %  →  z = {z:.4} ({z:.9})");
            }
            Ok(())
        }
        StrengthCommand::Plot(a) => plot(*a),
        StrengthCommand::Fit(a) => fit(*a),
    }
}

fn parse_at(spec: &str) -> anyhow::Result<api::AtPoint> {
    let bad = |msg: String| -> anyhow::Error { Error::input("--at", spec, msg).into() };
    let (mut joint, mut q, mut v) = (None, None, None);
    for part in spec.split(',') {
        let (key, value) = part.split_once('=').ok_or_else(|| {
            bad(format!(
                "{part:?} is not key=value; expected joint=hip,q=0.5,v=-1.0"
            ))
        })?;
        let number = || -> anyhow::Result<f64> {
            value
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| bad(format!("{key}={value:?} is not a number")))
        };
        // Each quantity once: `q=1,q=2` or `q=1,q_deg=90` is a typo, not "the last one wins".
        let twice = |name: &str| bad(format!("{name} is given twice; give it once"));
        match key.trim() {
            "joint" if joint.is_some() => return Err(twice("joint")),
            "q" | "q_deg" if q.is_some() => return Err(twice("the angle (q= or q_deg=)")),
            "v" | "v_deg_s" if v.is_some() => return Err(twice("the velocity (v= or v_deg_s=)")),
            "joint" => {
                joint = Some(StrengthJoint::from_name(value).ok_or_else(|| {
                    bad(format!(
                        "unknown joint {value:?}; allowed: spine, shoulder, elbow, hip, knee, ankle"
                    ))
                })?)
            }
            "q" => q = Some(number()?),
            "q_deg" => q = Some(number()?.to_radians()),
            "v" => v = Some(number()?),
            "v_deg_s" => v = Some(number()?.to_radians()),
            other => {
                return Err(bad(format!(
                    "unknown key {other:?}; allowed: joint, q, q_deg, v, v_deg_s"
                )))
            }
        }
    }
    let joint: StrengthJoint = joint.ok_or_else(|| bad("joint=… is required".into()))?;
    Ok(api::AtPoint {
        joint: joint.name().to_string(),
        flexion_angle_rad: q.ok_or_else(|| bad("q=… (rad) or q_deg=… is required".into()))?,
        flexion_velocity_rad_s: v.unwrap_or(0.0),
    })
}

fn show(a: ShowArgs) -> anyhow::Result<()> {
    let points: Vec<api::AtPoint> =
        a.at.iter()
            .map(|s| parse_at(s))
            .collect::<anyhow::Result<_>>()?;
    let r = api::strength_show(&api::StrengthShowRequest {
        database: a.common.db.clone(),
        stature_m: a.common.stature,
        mass_kg: a.common.mass,
        z: a.z,
        percentile: a.percentile,
        at: points,
    })?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let z = r.z;
    outln!("strength database {} ({})", r.database, r.source);
    outln!("  {}", r.description);
    outln!(
        "  body {:.1} kg, {:.3} m; z = {z:.3} (percentile {:.2} %); torques both sides combined for bilateral joints",
        r.body.mass_kg,
        r.body.stature_m,
        r.percentile
    );
    outln!();
    outln!(
        "{:<9} {:<15} {:>4} {:<13} {:>6} {:>10} {:>17} {:>14} {:>23}",
        "joint",
        "direction",
        "sign",
        "kind",
        "CV",
        "file sides",
        "angle range (deg)",
        "vel. (rad/s)",
        "isometric max (N·m @deg)"
    );
    for p in &r.entries {
        let e = &p.entry;
        let conv = match e.velocity_convention {
            VelocityConvention::Flexion => "flex",
            VelocityConvention::Shortening => "short",
        };
        outln!(
            "{:<9} {:<15} {:>4} {:<13} {:>6.3} {:>10} {:>8.0} … {:<6.0} {:>5.1}…{:<4.1}{:>5} {:>14.1} @ {:<5.0}",
            e.joint.name(),
            e.direction.name(),
            if e.model_sign > 0.0 { "+" } else { "−" },
            e.surface.kind_name(),
            e.cv,
            e.sides,
            e.angle_range_rad[0].to_degrees(),
            e.angle_range_rad[1].to_degrees(),
            e.velocity_range_rad_s[0],
            e.velocity_range_rad_s[1],
            conv,
            p.isometric_peak_nm,
            p.isometric_peak_angle_rad.to_degrees()
        );
    }
    outln!();
    outln!("sources:");
    for p in &r.entries {
        outln!(
            "  {} {}: {}",
            p.entry.joint,
            p.entry.direction,
            p.entry.source
        );
    }
    if !r.at.is_empty() {
        outln!();
        for row in &r.at {
            outln!(
                "{} at flexion angle {:.3} rad ({:.1}°), flexion velocity {:.3} rad/s: upper {:+.1} N·m ({}), lower {:+.1} N·m ({}){}",
                row.joint,
                row.flexion_angle_rad,
                row.flexion_angle_rad.to_degrees(),
                row.flexion_velocity_rad_s,
                row.upper_nm,
                row.upper_direction,
                row.lower_nm,
                row.lower_direction,
                if row.out_of_range {
                    "  [outside the valid range: clamped]"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}

fn plot(a: PlotArgs) -> anyhow::Result<()> {
    let db = api::load_database(&a.common.db)?;
    let body = api::body_for(&db, a.common.stature, a.common.mass)?;
    dynlift::files::atomic::create_dir(&a.out)?;
    let font_bytes = match &a.font {
        Some(p) => Some(std::fs::read(p).map_err(|e| Error::read(p, e))?),
        None => None,
    };
    let written = dynlift::report::strength_plot::plot_database(&db, &body, &a.out, font_bytes)?;
    if a.json {
        let files = api::FilesWritten {
            files: written.iter().map(|f| f.display().to_string()).collect(),
        };
        outln!("{}", serde_json::to_string_pretty(&files)?);
        return Ok(());
    }
    for f in written {
        outln!("wrote {}", f.display());
    }
    Ok(())
}

fn fit(a: FitArgs) -> anyhow::Result<()> {
    let data_name = a.data.display().to_string();
    // The database written must not replace the data it was fitted to, or the base it extends.
    let base = std::path::Path::new(&a.base);
    for (flag, input) in [("--data", a.data.as_path()), ("--base", base)] {
        if super::common::same_file(&a.out, input) {
            return Err(dynlift::Error::input(
                "--out",
                "out",
                format!(
                    "{} is the {flag} file: writing the fitted database there would replace it; give another --out",
                    a.out.display()
                ),
            )
            .into());
        }
    }
    let (r, out_db) = api::strength_fit(&api::StrengthFitRequest {
        data_csv: dynlift::error::read_text_limited(&a.data, MAX_FIT_CSV_BYTES, "fit CSV")?,
        data_source: data_name.clone(),
        joint: a.joint.clone(),
        direction: a.direction.clone(),
        base: a.base.clone(),
        velocity_convention: a.velocity_convention.clone(),
        cv: a.cv,
        sides: a.sides,
        subject_mass_kg: a.subject_mass,
        subject_stature_m: a.subject_stature,
        source: a.source.clone(),
        out: a.out.display().to_string(),
    })?;
    dynlift::files::write_atomic(&a.out, out_db.to_toml_string().as_bytes())?;
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    let fit = &r.fit;
    let cv = r.cv;
    let joint = StrengthJoint::from_name(r.joint).unwrap_or(StrengthJoint::Hip);
    let direction = Direction::from_name(r.direction);
    outln!(
        "{} {} (model {}): logistic fit to {} rows of {data_name}",
        r.joint,
        r.direction,
        if direction.and_then(|d| joint.model_sign_of(d)) == Some(1.0) {
            "+"
        } else {
            "−"
        },
        fit.rows
    );
    for (k, v) in fit.coefficients.iter().enumerate() {
        outln!("  c{} = {v:.6}", k + 1);
    }
    outln!(
        "  RMSE {:.3} N·m, R² {:.5}, max error {:.3} N·m ({:.1} % of peak)",
        fit.rmse_nm,
        fit.r_squared,
        fit.max_abs_error_nm,
        100.0 * fit.max_error_rel_peak
    );
    outln!(
        "  fitted range: angle {:.3} … {:.3} rad, velocity {:.3} … {:.3} rad/s; CV {cv:.4}{}",
        fit.angle_range_rad[0],
        fit.angle_range_rad[1],
        fit.velocity_range_rad_s[0],
        fit.velocity_range_rad_s[1],
        if fit.cv.is_some() && a.cv.is_none() {
            " (from sd_nm)"
        } else {
            ""
        }
    );
    outln!(
        "wrote {} (base {} with this entry replaced)",
        a.out.display(),
        a.base
    );
    Ok(())
}
