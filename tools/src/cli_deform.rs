//! `imsynth deform IN.obj --spec FILE.toml --out OUT.obj`: deformations outside rendering.
//! The spec is a scene file's deformation part (`deform = [...]`, `[[functions]]`,
//! `[animation]`); the mesh is deformed at `--frame` on the GPU kernel or by the CPU reference
//! (positions, and normals by Barr's rule) and written atomically.

use std::time::Instant;

use imsynth_vk::deform::{DeformStage, GpuDeformError};

use crate::animate::check_finite;
use crate::cli::{Backend, DeformArgs};
use crate::cli_render::{check_validation, gpu_context, Progress};
use crate::error::{Error, FileError};
use crate::obj::{load_obj, write_obj};
use crate::scene::load_spec;

/// Device name printed for the CPU reference.
pub const CPU_DEFORM_DEVICE: &str = "CPU reference (imsynth-kernel deform, f64)";

/// Runs `imsynth deform`.
///
/// # Errors
/// Bad options (2), an unreadable (74) or invalid (65) OBJ or spec, a frame past the spec's
/// clock (2), a deformation that fails (65), Vulkan unavailable (69), a write failure (74).
pub fn deform(args: &DeformArgs) -> Result<(), Error> {
    if args.device.is_some() && args.backend == Backend::Cpu {
        return Err(Error::Usage(
            "--device only applies to --backend gpu".into(),
        ));
    }
    let progress = Progress::new();
    progress.stage(format!("reading {}", args.spec.display()));
    let (stack, clock) = load_spec(&args.spec)?;
    let time = clock.time(args.frame).ok_or_else(|| {
        Error::Usage(format!(
            "--frame {} is past the spec's {} frame(s)",
            args.frame, clock.frames
        ))
    })?;
    let named = |source| Error::Deform {
        object: args.input.display().to_string(),
        frame: args.frame,
        source,
    };
    let resolved = stack.at(time).map_err(named)?;
    progress.stage(format!("reading {}", args.input.display()));
    let import = load_obj(&args.input)?;
    for w in &import.warnings {
        progress.note(&format!("warning: {w}"));
    }
    let started = Instant::now();
    let (mesh, device) = match args.backend {
        Backend::Cpu => {
            progress.stage("deforming on the CPU reference".into());
            let mesh = resolved.deform_mesh(&import.mesh).map_err(named)?;
            (mesh, CPU_DEFORM_DEVICE.to_string())
        }
        Backend::Gpu => {
            progress.stage("starting Vulkan".into());
            let ctx = gpu_context(args.device.as_deref())?;
            progress.stage(format!("deforming on {}", ctx.info().name));
            let stage = DeformStage::new(&ctx)?;
            let (mut meshes, _) =
                stage
                    .deform_meshes(&[(&import.mesh, &resolved)])
                    .map_err(|e| match e {
                        GpuDeformError::Deform(d) => named(d),
                        GpuDeformError::Vk(v) => Error::Vk(v),
                    })?;
            check_validation(&ctx, &progress)?;
            let mesh = meshes
                .pop()
                .ok_or_else(|| Error::Internal("no mesh came back from the GPU".into()))?;
            (mesh, ctx.info().name.clone())
        }
    };
    let elapsed = started.elapsed();
    check_finite(&mesh).map_err(named)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
    }
    progress.stage(format!("writing {}", args.out.display()));
    write_obj(&mesh, &args.out)?;
    drop(progress);
    println!(
        "deformed {} vertices with {} deformation(s) at frame {} (time {time}) on {device} in \
         {:.1} ms",
        mesh.positions.len(),
        resolved.steps().len(),
        args.frame,
        elapsed.as_secs_f64() * 1e3
    );
    println!("wrote {}", args.out.display());
    Ok(())
}
