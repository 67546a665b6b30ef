//! Links the static glslang and SPIRV-Tools libraries that Debian 12's
//! `libshaderc_combined.a` leaves out, in dependency order. Every binary that links this
//! crate (the build script of imsynth-vk) gets them. Debian's shared `libshaderc.so` is
//! underlinked and mixing it with static glslang crashes at run time, so it is never used.

const STATIC_LIBS: [&str; 10] = [
    "glslang",
    "MachineIndependent",
    "GenericCodeGen",
    "OSDependent",
    "OGLCompiler",
    "HLSL",
    "SPIRV",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
    "glslang-default-resource-limits",
];

fn main() {
    let lib_dir = std::env::var("IMSYNTH_GLSLANG_LIB_DIR")
        .unwrap_or_else(|_| "/usr/lib/x86_64-linux-gnu".to_string());
    println!("cargo:rerun-if-env-changed=IMSYNTH_GLSLANG_LIB_DIR");
    println!("cargo:rustc-link-search=native={lib_dir}");
    for lib in STATIC_LIBS {
        println!("cargo:rustc-link-lib=static={lib}");
    }
}
