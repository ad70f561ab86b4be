//! Links the system Ipopt (Debian `coinor-libipopt-dev`) when cargo feature `ipopt` is on.
//! Set `IPOPT_LIB_DIR` if libipopt.so is not on the linker's default path.
//!
//! Also sets `DYNLIFT_SOURCE_HASH`, a 64-bit FNV-1a hash of every file under `src/` and `data/`
//! (paths and bytes, in sorted order): the study cache keys on it, so a rebuilt binary whose
//! solver or data changed never reuses a result of the old one.

use std::path::{Path, PathBuf};

include!("src/percentile/fnv1a.rs");

/// Every file under `dir`, recursively, sorted by path.
fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// FNV-1a, 64 bit, over the paths and contents of `src/` and `data/`.
fn source_hash() -> u64 {
    let mut files = Vec::new();
    files_under(Path::new("src"), &mut files);
    files_under(Path::new("data"), &mut files);
    files.sort();
    let mut h = FNV1A_OFFSET;
    for f in &files {
        h = fnv1a_eat(h, f.to_string_lossy().as_bytes());
        h = fnv1a_eat(h, &std::fs::read(f).unwrap_or_default());
    }
    h
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=data");
    println!("cargo:rustc-env=DYNLIFT_SOURCE_HASH={:016x}", source_hash());
    println!("cargo:rerun-if-env-changed=IPOPT_LIB_DIR");
    if std::env::var_os("CARGO_FEATURE_IPOPT").is_some() {
        if let Some(dir) = std::env::var_os("IPOPT_LIB_DIR") {
            println!("cargo:rustc-link-search=native={}", dir.to_string_lossy());
        }
        println!("cargo:rustc-link-lib=dylib=ipopt");
    }
}
