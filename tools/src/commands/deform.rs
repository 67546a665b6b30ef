//! `imsynth deform IN.obj --spec FILE.toml --out OUT.obj`: deformations outside rendering.
//! The spec is a scene file's deformation part (`deform = [...]`, `[[functions]]`,
//! `[animation]`); the mesh is deformed at `--frame` on the GPU kernel or by the CPU reference
//! (positions, and normals by Barr's rule) and written atomically, with the input's vertex
//! order and structure ([`crate::obj_deform`]).

use std::time::Instant;

use imsynth_kernel::mesh::Mesh;
use imsynth_vk::deform::{DeformStage, GpuDeformError};

use imsynth_scene::animate::check_finite;
use imsynth_scene::io::atomic_write::write_bytes_atomically;
use imsynth_scene::render::Backend;

use crate::cli::DeformArgs;
use crate::run::{check_validation, gpu_context, Progress};
use imsynth_scene::format::load_spec;
use imsynth_scene::io::input::{read_input, InputKind};
use imsynth_scene::io::obj::{parse_obj, parse_obj_bytes};
use imsynth_scene::io::obj_deform::deform_obj_text;
use imsynth_scene::{Error, FileError, ObjError};

/// Device name printed for the CPU reference.
pub const CPU_DEFORM_DEVICE: &str = "CPU reference (imsynth-kernel deform, f64)";

/// Runs `imsynth deform`.
///
/// # Errors
/// Bad options (2), an unreadable (74) or invalid (65) OBJ or spec, a frame past the spec's
/// clock (2), a deformation that fails (65), Vulkan unavailable (69), a write failure (74).
pub fn deform(args: &DeformArgs) -> Result<(), Error> {
    let backend = Backend::from(args.backend);
    if args.device.is_some() && backend == Backend::Cpu {
        return Err(Error::Request(
            "--device only applies to --backend gpu".into(),
        ));
    }
    let progress = Progress::new();
    progress.stage(format!("reading {}", args.spec.display()));
    let (stack, clock) = load_spec(&args.spec)?;
    let time = clock.time(args.frame).ok_or_else(|| {
        Error::Request(format!(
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
    let bytes = read_input(&args.input, InputKind::Mesh, "read").map_err(ObjError::from)?;
    // Parsed for its checks only: the output keeps the input's own structure, so the
    // importer's notes (normals computed, uvs filled in) do not apply.
    parse_obj_bytes(&bytes, &args.input.display().to_string())?;
    let text = String::from_utf8_lossy(&bytes);
    let ctx = match backend {
        Backend::Gpu => {
            progress.stage("starting Vulkan".into());
            Some(gpu_context(args.device.as_deref())?)
        }
        Backend::Cpu => None,
    };
    let stage = ctx.as_ref().map(DeformStage::new).transpose()?;
    let device = ctx
        .as_ref()
        .map_or(CPU_DEFORM_DEVICE.to_string(), |c| c.info().name.clone());
    progress.stage(format!("deforming on {device}"));
    let started = Instant::now();
    let apply = |points: &Mesh| -> Result<Mesh, Error> {
        let mesh = match &stage {
            None => resolved.deform_mesh(points).map_err(named)?,
            Some(stage) => stage
                .deform_meshes(&[(points, &resolved)])
                .map_err(|e| match e {
                    GpuDeformError::Deform(d) => named(d),
                    GpuDeformError::Vk(v) => Error::Vk(v),
                })?
                .0
                .pop()
                .ok_or_else(|| Error::Internal("no mesh came back from the GPU".into()))?,
        };
        check_finite(&mesh).map_err(named)?;
        Ok(mesh)
    };
    let origin = args.input.display().to_string();
    let deformed = deform_obj_text(&text, &origin, apply)?;
    if deformed.repaired_normals > 0 {
        progress.note(&format!(
            "warning: {} corner normals had no direction (singular Jacobian): set from the \
             deformed faces",
            deformed.repaired_normals
        ));
    }
    let (out_text, vertices) = (deformed.text, deformed.vertices);
    let elapsed = started.elapsed();
    if let Some(ctx) = &ctx {
        check_validation(ctx, &progress)?;
    }
    // The input parsed and every deformed point is finite, with the input's faces and
    // indices: the one data fault left is a deformation that collapses every face (bad
    // input, 65); any other failure to read our own output back is a bug.
    parse_obj(&out_text, &args.out.display().to_string()).map_err(|e| match e {
        ObjError::InvalidData { .. } => Error::Obj(ObjError::InvalidData {
            file: args.input.display().to_string(),
            what: format!(
                "the deformation at frame {} collapses every face (no triangle keeps three \
                 distinct vertices)",
                args.frame
            ),
            location: "whole file".into(),
        }),
        other => Error::Internal(format!("the deformed OBJ does not parse back: {other}")),
    })?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(FileError::on("create the folder", dir))?;
    }
    progress.stage(format!("writing {}", args.out.display()));
    write_bytes_atomically(&args.out, out_text.as_bytes())?;
    drop(progress);
    println!(
        "deformed {vertices} vertices with {} deformation(s) at frame {} (time {time}) on \
         {device} in {:.1} ms",
        resolved.steps().len(),
        args.frame,
        elapsed.as_secs_f64() * 1e3
    );
    println!("wrote {}", args.out.display());
    Ok(())
}
