//! `dynlift export opensim RESULT_DIR`: the predicted lift as OpenSim files (`.mot` of the
//! coordinates in degrees, `.sto` of joint moments and of the ground reaction).

use dynlift::files::opensim::{grf_storage, motion_storage, torque_storage};
use dynlift::files::result_dir::{read_result_dir, GROUND_FILE, TORQUES_FILE};
use dynlift::files::results::columns;
use dynlift::files::results::write_atomic;
use dynlift::model::{Dof, Model, NDOF};
use std::path::PathBuf;

/// Arguments of `dynlift export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    #[command(subcommand)]
    format: ExportFormat,
}

#[derive(clap::Subcommand, Debug)]
enum ExportFormat {
    /// OpenSim: `<name>.mot` (coordinates, degrees), `<name>_moments.sto` (N·m, N) and
    /// `<name>_grf.sto` (N, m); coordinate mapping in docs/REPORT.md.
    Opensim {
        /// A result directory (from `percentile --out`, `predict --out` or a study task).
        result_dir: PathBuf,
        /// Output directory (default: RESULT_DIR/opensim).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the files written as JSON.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(args: ExportArgs) -> anyhow::Result<()> {
    let ExportFormat::Opensim {
        result_dir,
        out,
        json,
    } = args.format;
    let r = read_result_dir(&result_dir)?;
    dynlift::api::check_result_dir_motion(&r)?;
    let model = Model::new(&r.task.subject)?;
    let out = out.unwrap_or_else(|| result_dir.join("opensim"));
    let name = &r.task.name;
    let t = &r.motion.time_s;
    let q: Vec<[f64; NDOF]> = r.motion.states.iter().map(|s| s.q).collect();
    let mot = motion_storage(&model, name, t, &q);

    // A column missing from a result file is a bad input naming the file (exit 2).
    let col = |table: &dynlift::files::result_dir::CsvTable, file: &str, c: &str| {
        table.column(c).ok_or_else(|| {
            dynlift::Error::input(
                result_dir.join(file).display().to_string(),
                "header",
                format!(
                    "no {c} column; the header has: {}",
                    table.columns.join(", ")
                ),
            )
        })
    };
    let tt = col(&r.torques, TORQUES_FILE, columns::TIME)?;
    let mut tau = vec![[0.0; NDOF]; tt.len()];
    for (d, c) in [
        (Dof::Z, columns::RESIDUAL_Z.to_string()),
        (Dof::Y, columns::RESIDUAL_Y.to_string()),
        (Dof::Beta, columns::RESIDUAL_BETA.to_string()),
    ]
    .into_iter()
    .chain(Dof::BODY.map(|d| (d, columns::torque(d))))
    {
        for (i, v) in col(&r.torques, TORQUES_FILE, &c)?.into_iter().enumerate() {
            tau[i][d.index()] = v;
        }
    }
    let moments = torque_storage(&model, &format!("{name} joint moments"), &tt, &tau);
    let gt = col(&r.ground, GROUND_FILE, columns::TIME)?;
    let gh = col(&r.ground, GROUND_FILE, columns::GRF_HORIZONTAL)?;
    let gv = col(&r.ground, GROUND_FILE, columns::GRF_VERTICAL)?;
    let zmp = col(&r.ground, GROUND_FILE, columns::ZMP)?;
    let grf: Vec<[f64; 2]> = gh.iter().zip(&gv).map(|(h, v)| [*h, *v]).collect();
    let ground = grf_storage(&format!("{name} ground reaction"), &gt, &grf, &zmp);

    let files = [
        (format!("{name}.mot"), mot.to_text()),
        (format!("{name}_moments.sto"), moments.to_text()),
        (format!("{name}_grf.sto"), ground.to_text()),
    ];
    let out = dynlift::files::OutputDir::create(&out)?;
    let mut written = Vec::new();
    for (f, text) in files {
        let p = out.join(&f)?;
        write_atomic(&p, text.as_bytes())?;
        written.push(p.display().to_string());
    }
    if json {
        let files = dynlift::api::FilesWritten { files: written };
        outln!("{}", serde_json::to_string_pretty(&files)?);
    } else {
        for p in written {
            outln!("{p}");
        }
    }
    Ok(())
}
