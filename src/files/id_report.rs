//! The CSV form of an inverse-dynamics series ([`crate::dynamics::id_series`]).

use crate::dynamics::id_series::IdRecord;
use crate::dynamics::FootPart;
use crate::model::Dof;
use std::fmt::Write as _;

/// The records as CSV: `time_s`, `tau_<joint>_n_m` ×7, `residual_z_n`, `residual_y_n`,
/// `residual_beta_n_m`, `grf_horizontal_n`, `grf_vertical_n`, `zmp_z_m`, `heel_z_m`, `toe_z_m`,
/// `zmp_inside_fsr` (0/1), `grf_on`, `lifts_off` (0/1).
pub fn format_id_csv(records: &[IdRecord]) -> String {
    let mut out = String::from("time_s");
    for d in Dof::BODY {
        write!(out, ",tau_{}_n_m", d.name()).unwrap();
    }
    out.push_str(",residual_z_n,residual_y_n,residual_beta_n_m,grf_horizontal_n,grf_vertical_n,zmp_z_m,heel_z_m,toe_z_m,zmp_inside_fsr,grf_on,lifts_off\n");
    for r in records {
        write!(out, "{}", r.time_s).unwrap();
        for v in r
            .joint_torques_n_m
            .iter()
            .chain(&r.residuals)
            .chain(&r.grf_n)
        {
            write!(out, ",{v}").unwrap();
        }
        let part = match r.grf_on {
            FootPart::HindFoot => "hind_foot",
            FootPart::ForeFoot => "fore_foot",
        };
        writeln!(
            out,
            ",{},{},{},{},{part},{}",
            r.zmp_z_m,
            r.fsr_z_m[0],
            r.fsr_z_m[1],
            u8::from(r.zmp_inside_fsr),
            u8::from(r.lifts_off)
        )
        .unwrap();
    }
    out
}
