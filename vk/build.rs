//! Compiles `../shaders/**/*.comp` to SPIR-V in `OUT_DIR` (see `imsynth-shaderbuild`); a
//! compile error stops the build with the compiler's file, line and message.

use std::path::PathBuf;

fn main() {
    let manifest =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(message) = imsynth_shaderbuild::compile_tree(&manifest.join("../shaders"), &out_dir)
    {
        eprintln!("shader compilation failed:\n{message}");
        std::process::exit(1);
    }
}
