//! Build-time shader compilation for imsynth-vk: every `*.comp` under a shader root (and the
//! benchmark-only `*.vert` / `*.frag` of the driver-rasterizer comparison) is compiled
//! to SPIR-V (Vulkan 1.2 target) with shaderc, resolving `#include "..."` first against the
//! including file's own folder (a kernel's private includes live beside its shaders) and then
//! against the root's `common/` folder (what several kernels share). Inputs are sorted and every shader and include is reported with
//! `cargo:rerun-if-changed`, so builds are reproducible and incremental.

use std::fs;
use std::path::{Path, PathBuf};

/// Shader stages by file extension.
const STAGES: [(&str, shaderc::ShaderKind); 3] = [
    ("comp", shaderc::ShaderKind::Compute),
    ("vert", shaderc::ShaderKind::Vertex),
    ("frag", shaderc::ShaderKind::Fragment),
];

fn collect(dir: &Path, ext: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            collect(&path, ext, out);
        } else if path
            .extension()
            .is_some_and(|e| ext.iter().any(|x| e == *x))
        {
            out.push(path);
        }
    }
}

/// The SPIR-V file name of a shader: its path under the root with `/` turned into `_`, the
/// `.comp` extension dropped and others kept (`zbuffer/vertex.comp` -> `zbuffer_vertex.spv`,
/// `bench/driver.vert` -> `bench_driver_vert.spv`).
#[must_use]
pub fn spirv_name(root: &Path, source: &Path) -> String {
    let rel = source.strip_prefix(root).unwrap_or(source);
    let stem = if rel.extension().is_some_and(|e| e == "comp") {
        rel.with_extension("")
    } else {
        rel.to_path_buf()
    };
    format!(
        "{}.spv",
        stem.to_string_lossy().replace(['/', '\\', '.'], "_")
    )
}

/// Compiles every `*.comp` under `root` into `out_dir`. Returns the written SPIR-V paths, or
/// every compiler message (file, line, text) when any shader fails.
///
/// # Errors
/// The compiler cannot be created, a source cannot be read, or a shader does not compile.
pub fn compile_tree(root: &Path, out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    println!("cargo:rerun-if-changed={}", root.display());
    let common = root.join("common");
    let mut includes = Vec::new();
    collect(root, &["glsl"], &mut includes);
    includes.sort();
    for inc in &includes {
        println!("cargo:rerun-if-changed={}", inc.display());
    }
    let mut sources = Vec::new();
    collect(root, &STAGES.map(|(e, _)| e), &mut sources);
    sources.sort();

    let compiler = shaderc::Compiler::new().map_err(|e| format!("shaderc: {e}"))?;
    let mut written = Vec::new();
    let mut failures = Vec::new();
    for src in &sources {
        println!("cargo:rerun-if-changed={}", src.display());
        let text = fs::read_to_string(src).map_err(|e| format!("{}: {e}", src.display()))?;
        let mut options = shaderc::CompileOptions::new().map_err(|e| format!("shaderc: {e}"))?;
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_2 as u32,
        );
        options.set_optimization_level(shaderc::OptimizationLevel::Performance);
        let common = common.clone();
        options.set_include_callback(move |requested, _ty, from, _depth| {
            let beside = Path::new(from).parent().map(|dir| dir.join(requested));
            let path = beside
                .filter(|p| p.is_file())
                .unwrap_or_else(|| common.join(requested));
            fs::read_to_string(&path)
                .map(|content| shaderc::ResolvedInclude {
                    resolved_name: path.to_string_lossy().into_owned(),
                    content,
                })
                .map_err(|e| format!("cannot include {}: {e}", path.display()))
        });
        let file_name = src.to_string_lossy();
        let kind = STAGES
            .iter()
            .find(|(e, _)| src.extension().is_some_and(|x| x == *e))
            .map_or(shaderc::ShaderKind::Compute, |&(_, k)| k);
        match compiler.compile_into_spirv(&text, kind, &file_name, "main", Some(&options)) {
            Ok(artifact) => {
                let spv = out_dir.join(spirv_name(root, src));
                fs::write(&spv, artifact.as_binary_u8())
                    .map_err(|e| format!("{}: {e}", spv.display()))?;
                written.push(spv);
            }
            Err(e) => failures.push(e.to_string()),
        }
    }
    if failures.is_empty() {
        Ok(written)
    } else {
        Err(failures.join("\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spirv_names_flatten_folders() {
        let root = Path::new("/s");
        assert_eq!(
            spirv_name(root, Path::new("/s/zbuffer/vertex.comp")),
            "zbuffer_vertex.spv"
        );
        assert_eq!(spirv_name(root, Path::new("/s/a/b/c.comp")), "a_b_c.spv");
        assert_eq!(
            spirv_name(root, Path::new("/s/bench/driver.vert")),
            "bench_driver_vert.spv"
        );
    }

    #[test]
    fn compile_errors_name_the_file_and_line() {
        let dir = std::env::temp_dir().join(format!("imsynth-shaderbuild-{}", std::process::id()));
        fs::create_dir_all(dir.join("common")).expect("temp dir");
        fs::write(
            dir.join("bad.comp"),
            "#version 460\nlayout(local_size_x = 1) in;\nvoid main() { undefined_call(); }\n",
        )
        .expect("write");
        let err = compile_tree(&dir, &dir).expect_err("the shader is invalid");
        assert!(
            err.contains("bad.comp:3"),
            "message should give file and line: {err}"
        );
        fs::write(
            dir.join("bad.comp"),
            "#version 460\nlayout(local_size_x = 1) in;\nvoid main() {}\n",
        )
        .expect("write");
        let ok = compile_tree(&dir, &dir).expect("valid shader compiles");
        assert_eq!(ok.len(), 1);
        let bytes = fs::read(&ok[0]).expect("read spv");
        assert_eq!(&bytes[..4], &0x0723_0203_u32.to_le_bytes(), "SPIR-V magic");
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn includes_resolve_beside_the_shader_before_common() {
        let dir =
            std::env::temp_dir().join(format!("imsynth-shaderbuild-inc-{}", std::process::id()));
        fs::create_dir_all(dir.join("common")).expect("temp dir");
        fs::create_dir_all(dir.join("k")).expect("temp dir");
        // The same name in both folders: the kernel's own file must win.
        fs::write(
            dir.join("common/x.glsl"),
            "const int X = undefined_in_common;\n",
        )
        .expect("write");
        fs::write(
            dir.join("k/x.glsl"),
            "const int X = 1;\n#include \"y.glsl\"\n",
        )
        .expect("write");
        fs::write(dir.join("common/y.glsl"), "const int Y = 2;\n").expect("write");
        fs::write(
            dir.join("k/a.comp"),
            "#version 460\n#include \"x.glsl\"\nlayout(local_size_x = X + Y) in;\nvoid main() {}\n",
        )
        .expect("write");
        let out = compile_tree(&dir, &dir).expect("includes resolve: k/x.glsl, then common/y.glsl");
        assert_eq!(out.len(), 1);
        let _ = fs::remove_dir_all(&dir);
    }
}
