//! `imsynth profile KERNEL [SCENE]`: times a GPU kernel with GPU timestamps (warm-up runs,
//! then N timed runs; per-stage median, min, max and relative spread) on a scene file or the
//! built-in benchmark scenes ([`crate::bench_scenes`]), and prints the report as text or JSON
//! ([`crate::profile_report`]), optionally with a Chrome trace ([`crate::trace_json`]).
//! Progress goes to stderr. Speed is reported, never judged.

use std::path::Path;

use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::scene::Scene;
use imsynth_vk::deform::GpuDeformError;
use imsynth_vk::profile::{
    profile_deform, profile_deform_meshes, profile_raytrace, profile_zbuffer,
};
use imsynth_vk::Context;

use crate::cli::{Kernel, ProfileArgs};
use crate::profile_report::{KernelReport, ProfileReport, SceneFacts, SCHEMA_VERSION};
use crate::run::{check_validation, gpu_context, Progress};
use crate::trace_json::write_trace;
use imsynth_scene::animate::{frame_scene, Animation, Deformer};
use imsynth_scene::bench_scenes::{bench_deformation, bench_scene, NAMES};
use imsynth_scene::format::{load_scene, Overrides};
use imsynth_scene::Error;

/// A scene to profile, with its animation (still for the built-in scenes).
struct ProfiledScene {
    name: String,
    scene: Scene,
    animation: Animation,
}

/// The scenes to profile: `scene` (a built-in name, else a scene file), or every built-in one.
fn scenes(scene: Option<&str>, progress: &Progress) -> Result<Vec<ProfiledScene>, Error> {
    let built_in = |name: &str, scene: Scene| ProfiledScene {
        name: name.to_string(),
        animation: Animation::still(scene.objects.len()),
        scene,
    };
    let Some(given) = scene else {
        return Ok(NAMES
            .iter()
            .filter_map(|&n| bench_scene(n).map(|s| built_in(n, s)))
            .collect());
    };
    if let Some(s) = bench_scene(given) {
        return Ok(vec![built_in(given, s)]);
    }
    let path = Path::new(given);
    if !path.exists() {
        return Err(Error::Request(format!(
            "'{given}' is neither a built-in scene ({}) nor a scene file",
            NAMES.join(", ")
        )));
    }
    let loaded = load_scene(path, &Overrides::default())?;
    for w in &loaded.warnings {
        progress.note(&format!("warning: {w}"));
    }
    Ok(vec![ProfiledScene {
        name: given.to_string(),
        scene: loaded.scene,
        animation: loaded.animation,
    }])
}

/// Runs `kernel` on one scene.
fn profile_one(
    ctx: &Context,
    driver_ctx: &Context,
    args: &ProfileArgs,
    profiled: &ProfiledScene,
    progress: &Progress,
) -> Result<KernelReport, Error> {
    let name = profiled.name.as_str();
    // The renderers see an animated scene at frame 0, deformed by the CPU reference (only when
    // they need it); the deformation kernel gets the undeformed meshes and the scene's own
    // stacks.
    let frame0 = || frame_scene(&profiled.scene, &profiled.animation, 0, &Deformer::Cpu);
    let scene = &profiled.scene;
    let facts = SceneFacts {
        name: name.to_string(),
        width: scene.width,
        height: scene.height,
        vertices: scene
            .objects
            .iter()
            .map(|o| o.mesh.positions.len() as u64)
            .sum(),
    };
    let (warmup, runs) = (args.warmup, args.runs);
    let step = |m: &str| progress.stage(format!("{} on {name}: {m}", args.kernel.name()));
    Ok(match args.kernel {
        Kernel::Zbuffer => {
            let p = profile_zbuffer(ctx, driver_ctx, &*frame0()?, warmup, runs, step)?;
            KernelReport::zbuffer(&facts, &p)
        }
        Kernel::Raytrace => {
            let options = args.trace_options.options();
            let p = profile_raytrace(ctx, &*frame0()?, &options, warmup, runs, step)?;
            KernelReport::raytrace(&facts, &p, options.max_depth)
        }
        Kernel::Deform if profiled.animation.is_animated() => {
            let time = profiled.animation.time(0)?;
            let stacks = profiled
                .animation
                .stacks(time)
                .map_err(|(i, source)| Error::Deform {
                    object: profiled.scene.objects[i].name.clone(),
                    frame: 0,
                    source,
                })?;
            let jobs: Vec<_> = profiled
                .scene
                .objects
                .iter()
                .zip(&stacks)
                .filter_map(|(o, s)| s.as_ref().map(|s| (&o.mesh, s)))
                .collect();
            let triangles = jobs.iter().map(|(m, _)| m.triangles.len() as u64).sum();
            let p = profile_deform_meshes(ctx, &jobs, warmup, runs, step).map_err(|e| match e {
                GpuDeformError::Vk(v) => Error::Vk(v),
                GpuDeformError::Deform(source) => Error::Deform {
                    object: name.to_string(),
                    frame: 0,
                    source,
                },
            })?;
            KernelReport::deform(&facts, triangles, &p)
        }
        Kernel::Deform => {
            step("flattening the scene");
            let prepared = prepare(scene)?;
            let stack = bench_deformation().map_err(|e| {
                Error::Internal(format!("the built-in deformation does not encode: {e}"))
            })?;
            let p = profile_deform(
                ctx,
                &prepared.positions,
                &prepared.normals,
                &stack,
                warmup,
                runs,
                step,
            )?;
            KernelReport::deform(&facts, prepared.tris.len() as u64, &p)
        }
    })
}

/// Runs `imsynth profile`.
///
/// # Errors
/// Bad options (2), an unknown scene name (2), an invalid scene (65), no Vulkan device (69), a
/// GPU failure, or a trace file that cannot be written (74).
pub fn profile(args: &ProfileArgs) -> Result<(), Error> {
    if args.trace_options.given() && args.kernel != Kernel::Raytrace {
        return Err(Error::Request(
            "--max-depth and --no-shadows only apply to profile raytrace".into(),
        ));
    }
    if args.trace.as_ref().is_some_and(|t| t.file_name().is_none()) {
        return Err(Error::Request("--trace must name a file".into()));
    }
    let progress = Progress::new();
    progress.stage("loading the scenes".into());
    let scenes = scenes(args.scene.as_deref(), &progress)?;
    progress.stage("starting Vulkan".into());
    let ctx = gpu_context(args.device.as_deref())?;
    // The driver's rasterizer gets a logical device of its own (see `profile_zbuffer`).
    let driver_ctx = match args.kernel {
        Kernel::Zbuffer => Some(gpu_context(args.device.as_deref())?),
        _ => None,
    };
    let mut profiles = Vec::with_capacity(scenes.len());
    for profiled in &scenes {
        let driver = driver_ctx.as_ref().unwrap_or(&ctx);
        profiles.push(profile_one(&ctx, driver, args, profiled, &progress)?);
    }
    check_validation(&ctx, &progress)?;
    if let Some(driver) = &driver_ctx {
        check_validation(driver, &progress)?;
    }
    let report = ProfileReport {
        schema_version: SCHEMA_VERSION,
        imsynth_version: env!("CARGO_PKG_VERSION").into(),
        device: ctx.info().into(),
        warmup: args.warmup,
        runs: args.runs,
        profiles,
    };
    if let Some(path) = &args.trace {
        progress.stage(format!("writing {}", path.display()));
        write_trace(path, &report)?;
    }
    drop(progress);
    if args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Error::Internal(format!("cannot serialise the report: {e}")))?;
        println!("{text}");
    } else {
        println!("{}", report.to_text());
        if let Some(path) = &args.trace {
            println!("wrote {}", path.display());
        }
    }
    Ok(())
}
