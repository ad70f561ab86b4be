//! Rebuild the shipped strength databases in `data/strength/` from the reference data:
//! `cargo run --release --example build_strength_db` (writes the files), or with `--check`
//! (exit 1 if a checked-in file differs from what the build produces).

use std::path::Path;

fn main() -> anyhow::Result<()> {
    let check = std::env::args().any(|a| a == "--check");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/strength");
    let built = dynlift::strength::source::build_databases()?;
    let mut differs = false;
    for b in &built {
        let path = dir.join(&b.file_name);
        let text = b.db.to_toml_string();
        if check {
            let old = std::fs::read_to_string(&path).unwrap_or_default();
            if old != text {
                println!("DIFFERS: {}", path.display());
                differs = true;
            }
        } else {
            std::fs::write(&path, &text)?;
            println!("wrote {}", path.display());
        }
        for r in &b.fits {
            println!(
                "  {:<8} {:<14} RMSE {:6.2} N·m  R² {:.4}  worst error {:5.2} % of peak  ({} LM iterations)",
                r.joint.name(),
                r.direction.name(),
                r.fit.rmse_nm,
                r.fit.r_squared,
                100.0 * r.worst_relative_error,
                r.fit.iterations
            );
        }
    }
    if differs {
        std::process::exit(1);
    }
    Ok(())
}
