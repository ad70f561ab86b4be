//! Links the system Ipopt (Debian `coinor-libipopt-dev`) when cargo feature `ipopt` is on.
//! Set `IPOPT_LIB_DIR` if libipopt.so is not on the linker's default path.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=IPOPT_LIB_DIR");
    if std::env::var_os("CARGO_FEATURE_IPOPT").is_some() {
        if let Some(dir) = std::env::var_os("IPOPT_LIB_DIR") {
            println!("cargo:rustc-link-search=native={}", dir.to_string_lossy());
        }
        println!("cargo:rustc-link-lib=dylib=ipopt");
    }
}
