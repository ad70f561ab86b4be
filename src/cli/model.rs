//! `dynlift model` and `dynlift inverse-dynamics`: parse, call the library, print.

use dynlift::api;
use dynlift::error::read_text_limited;
use dynlift::files::id_report::format_id_csv;
use dynlift::files::motion_csv::MAX_MOTION_CSV_BYTES;
use dynlift::model::{Sex, SubjectSpec};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Sex selecting de Leva's mass and COM fractions.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum SexArg {
    /// Male table (default).
    #[default]
    Male,
    /// Female table.
    Female,
}

/// The subject flags shared by both commands.
#[derive(clap::Args, Debug)]
pub struct SubjectArgs {
    /// Stature, m (1.2–2.3).
    #[arg(long, allow_negative_numbers = true)]
    stature: f64,
    /// Body mass, kg (30–250).
    #[arg(long, allow_negative_numbers = true)]
    mass: f64,
    /// Sex (selects de Leva's segment fractions).
    #[arg(long, value_enum, default_value_t = SexArg::Male)]
    sex: SexArg,
}

impl SubjectArgs {
    fn subject(&self) -> SubjectSpec {
        SubjectSpec {
            sex: match self.sex {
                SexArg::Male => Sex::Male,
                SexArg::Female => Sex::Female,
            },
            ..SubjectSpec::male(self.stature, self.mass)
        }
    }
}

/// Arguments of `dynlift model`.
#[derive(clap::Args, Debug)]
pub struct ModelArgs {
    #[command(flatten)]
    subject: SubjectArgs,
    /// Print the model as one JSON object (the model exchange format, docs/MODEL.md).
    #[arg(long)]
    json: bool,
}

/// Arguments of `dynlift inverse-dynamics`.
#[derive(clap::Args, Debug)]
pub struct InverseDynamicsArgs {
    #[command(flatten)]
    subject: SubjectArgs,
    /// Weight of the box held at the hands, N (0–1000).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    box_weight: f64,
    /// Load schedule: the box is on the hands from this time (lift-off), s, within the
    /// motion's times (default: from the start).
    #[arg(long, allow_negative_numbers = true)]
    box_on: Option<f64>,
    /// Load schedule: the box is on the hands until this time (placement), s, within the
    /// motion's times (default: to the end).
    #[arg(long, allow_negative_numbers = true)]
    box_off: Option<f64>,
    /// Motion CSV: time_s and the 10 DOF in SI units (docs/MODEL.md).
    #[arg(long)]
    motion: PathBuf,
    /// Print the result as JSON instead of CSV.
    #[arg(long)]
    json: bool,
    /// Write inverse_dynamics.csv and inverse_dynamics.json into this directory.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run_model(args: ModelArgs) -> anyhow::Result<()> {
    let report = api::model(&api::ModelRequest {
        subject: args.subject.subject(),
        source: "command line (--stature, --mass)".into(),
    })?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    let mut o = String::new();
    let s = &report.subject;
    writeln!(
        o,
        "Subject: stature {:.3} m, mass {:.2} kg, {:?}",
        s.stature_m, s.mass_kg, s.sex
    )?;
    writeln!(
        o,
        "Standing hip height {:.4} m; segment mass total {:.3} kg; standing COM z {:.4} m, y {:.4} m",
        report.hip_height_m, report.total_mass_kg, report.standing_com_m[0], report.standing_com_m[1]
    )?;
    use Cell::{Num, Text};
    write_table(
        &mut o,
        "Segments (arms and legs: both sides; COM from the proximal joint)",
        &[
            ("segment", 10, None),
            ("length m", 9, Some(4)),
            ("mass kg", 9, Some(3)),
            ("COM along", 10, Some(4)),
            ("COM perp", 10, Some(4)),
            ("I_com kg·m²", 12, Some(5)),
        ],
        report.segments.iter().map(|g| {
            vec![
                Text(g.name),
                Num(g.length_m),
                Num(g.mass_kg),
                Num(g.com_along_m),
                Num(g.com_perp_m),
                Num(g.inertia_com_kg_m2),
            ]
        }),
    )?;
    write_table(
        &mut o,
        "DH table (T = Rz(θ)·Tz(d)·Tx(a)·Rx(α); joint variable adds to d or θ)",
        &[
            ("dof", 9, None),
            ("type", 9, None),
            ("θ deg", 9, Some(2)),
            ("d m", 8, Some(4)),
            ("a m", 8, Some(4)),
            ("α deg", 9, Some(2)),
            ("from", 0, None),
        ],
        report.dh.iter().map(|r| {
            vec![
                Text(r.dof),
                Text(r.joint_type),
                Num(r.theta_rad.to_degrees()),
                Num(r.d_m),
                Num(r.a_m),
                Num(r.alpha_rad.to_degrees()),
                Text(r.parent_frame),
            ]
        }),
    )?;
    writeln!(
        o,
        "\nJoints: limits (model sign, deg) and what positive means"
    )?;
    for j in &report.joints {
        let lim = match (j.lower_deg, j.upper_deg) {
            (Some(l), Some(u)) => format!("{l:>8.1} … {u:>7.1} deg"),
            _ => "   unbounded        ".to_string(),
        };
        let anat = match (j.flexion_sign, j.neutral_rad) {
            (Some(sg), Some(n)) => format!(
                "; anatomical flexion = {}(q {} {:.1}°)",
                if sg > 0.0 { "+" } else { "−" },
                if n < 0.0 { "+" } else { "−" },
                n.to_degrees().abs()
            ),
            _ => String::new(),
        };
        writeln!(
            o,
            "  {:<9} {lim}  + = {}, − = {}{anat}",
            j.dof, j.positive, j.negative
        )?;
    }
    let f = &report.foot;
    writeln!(
        o,
        "\nFoot: ankle height {:.4} m, heel {:.4} m behind the ankle, MTP {:.4} m in front, toe {:.4} m beyond the MTP; flat-foot ankle angle {:.2}°",
        f.ankle_height_m, f.heel_to_ankle_m, f.ankle_to_mtp_m, f.mtp_to_toe_m, f.flat_ankle_angle_rad.to_degrees()
    )?;
    writeln!(
        o,
        "\nLandmarks (segment frame: along, perp; standing position z, y), m"
    )?;
    for l in report.landmarks.iter().chain(&report.collision_circles) {
        let r = l
            .radius_m
            .map_or(String::new(), |r| format!("  radius {r:.4}"));
        writeln!(
            o,
            "  {:<15} {:<10} {:>8.4} {:>8.4}   z {:>8.4} y {:>8.4}{r}",
            l.name, l.segment, l.along_m, l.perp_m, l.standing_m[0], l.standing_m[1]
        )?;
    }
    out!("{o}");
    Ok(())
}

/// A cell of a text table.
enum Cell<'a> {
    /// Left-aligned text.
    Text(&'a str),
    /// A right-aligned number (its column gives the decimals).
    Num(f64),
}

/// Write a table after a blank line and its title: a header line and one line per row, each
/// indented by two spaces, the cells one space apart. A column is (header, width, decimals of a
/// number column); a column of width 0 is a last, unpadded one after two spaces.
fn write_table<'a>(
    o: &mut String,
    title: &str,
    columns: &[(&str, usize, Option<usize>)],
    rows: impl Iterator<Item = Vec<Cell<'a>>>,
) -> std::fmt::Result {
    let line = |o: &mut String, cells: &mut dyn Iterator<Item = String>| -> std::fmt::Result {
        o.push_str("  ");
        for (k, ((_, width, _), cell)) in columns.iter().zip(cells).enumerate() {
            let gap = match (k, width) {
                (_, 0) => "  ",
                (0, _) => "",
                _ => " ",
            };
            write!(o, "{gap}{cell}")?;
        }
        o.push('\n');
        Ok(())
    };
    writeln!(o, "\n{title}")?;
    line(
        o,
        &mut columns.iter().map(|(h, w, d)| match d {
            None => format!("{h:<w$}"),
            Some(_) => format!("{h:>w$}"),
        }),
    )?;
    for row in rows {
        line(
            o,
            &mut columns.iter().zip(row).map(|((_, w, d), c)| match c {
                Cell::Text(t) => format!("{t:<w$}"),
                Cell::Num(v) => format!("{v:>w$.d$}", d = d.unwrap_or(0)),
            }),
        )?;
    }
    Ok(())
}

pub fn run_inverse_dynamics(args: InverseDynamicsArgs) -> anyhow::Result<()> {
    let response = api::inverse_dynamics(&api::InverseDynamicsRequest {
        subject: args.subject.subject(),
        box_weight_n: args.box_weight,
        motion_csv: read_text_limited(&args.motion, MAX_MOTION_CSV_BYTES, "motion CSV")?,
        motion_source: args.motion.display().to_string(),
        box_on_s: args.box_on,
        box_off_s: args.box_off,
    })?;
    if let Some(dir) = &args.out {
        let dir = dynlift::files::OutputDir::create(dir)?;
        let csv = dir.join("inverse_dynamics.csv")?;
        dynlift::files::write_atomic(&csv, format_id_csv(&response.records).as_bytes())?;
        let js = dir.join("inverse_dynamics.json")?;
        dynlift::files::atomic::write_json(&js, &response)?;
        eprintln!("wrote {} and {}", csv.display(), js.display());
    } else if args.json {
        outln!("{}", serde_json::to_string_pretty(&response)?);
    } else {
        out!("{}", format_id_csv(&response.records));
    }
    Ok(())
}
