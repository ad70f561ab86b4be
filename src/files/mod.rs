//! Files and exchange formats, bytes ↔ types: the one atomic writer and the output directory
//! ([`atomic`]), the motion CSV, the model JSON, the inverse-dynamics CSV, OpenSim storage
//! files and a result directory read back. Formats are documented in docs/MODEL.md.

pub mod atomic;
pub mod id_report;
pub mod model_json;
pub mod motion_csv;
pub mod opensim;
pub mod result_dir;
pub mod results;

pub use atomic::{write_atomic, OutputDir};
