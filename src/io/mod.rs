//! Files and exchange formats: the motion CSV, the model JSON and the inverse-dynamics report.
//! Formats are documented in docs/MODEL.md.

pub mod id_report;
pub mod model_json;
pub mod motion_csv;
pub mod result_dir;
pub mod results;
pub mod spline;
