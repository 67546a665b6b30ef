//! `imsynth reference --check | --update`: re-renders every scene of a reference set
//! ([`crate::reference`]) and compares it with its reference EXR (exit 1 when one fails or is
//! missing), or rewrites the references from the GPU path.

use imsynth_scene::render::Backend;

use crate::cli::ReferenceArgs;
use crate::exit::ExitStatus;
use crate::run::{check_validation, gpu_context, Progress};
use imsynth_scene::diff::{ChannelDiff, ChannelStats, Diff};
use imsynth_scene::reference::{load_index, run, Outcome, RunOptions, SceneResult};
use imsynth_scene::Error;

/// The largest float error of a passing diff (the first channel with it), for the `ok` line.
fn worst(diff: &Diff) -> String {
    let worst = diff
        .channels
        .iter()
        .filter_map(|c| match &c.stats {
            ChannelStats::Float(f) => Some((c.channel, f.max_abs)),
            ChannelStats::Uint(_) => None,
        })
        .fold(None, |best: Option<(_, f64)>, (c, e)| match best {
            Some((_, b)) if b >= e => best,
            _ => Some((c, e)),
        });
    match worst {
        Some((c, e)) if e > 0.0 => format!("largest float error {e:.2e} ({c})"),
        _ => "identical".into(),
    }
}

/// What a failing channel did.
fn failing(c: &ChannelDiff) -> String {
    match &c.stats {
        ChannelStats::Float(f) => {
            let at = f
                .max_at
                .map_or(String::new(), |p| format!(" at ({}, {})", p.x, p.y));
            format!(
                "{}: {} pixels over {:.0e}, max {:.3e}{at}",
                c.channel, f.over_tolerance, f.tolerance, f.max_abs
            )
        }
        ChannelStats::Uint(u) => match u.first {
            Some(d) => format!(
                "{}: {} pixels differ, first at ({}, {}): {} vs reference {}",
                c.channel, u.differing, d.at.x, d.at.y, d.a, d.b
            ),
            None => String::new(),
        },
    }
}

/// The report lines of one scene.
fn report(r: &SceneResult) -> Vec<String> {
    let what = format!(
        "{} ({} on {})",
        r.scene.name,
        r.scene.renderer.name(),
        r.backend.name()
    );
    let written = |files: &[std::path::PathBuf]| {
        let names: Vec<String> = files.iter().map(|p| p.display().to_string()).collect();
        format!("  wrote {}", names.join(", "))
    };
    let mut lines = match &r.outcome {
        Outcome::Passed(d) => vec![format!("ok      {what}: {}", worst(d))],
        Outcome::Updated(p) => vec![format!("updated {what}: {}", p.display())],
        Outcome::Missing => vec![format!(
            "MISSING {what}: no reference {} (create it with --update)",
            r.scene.exr.display()
        )],
        Outcome::Unreadable(e) => vec![format!("FAIL    {what}: {e}")],
        Outcome::ShapeMismatch(m, files) => {
            vec![format!("FAIL    {what}: {m}"), written(files)]
        }
        Outcome::Failed(d, files) => {
            let mut v = vec![format!("FAIL    {what}: {}", r.scene.description)];
            v.extend(
                d.channels
                    .iter()
                    .filter(|c| !c.passes())
                    .map(|c| format!("  {}", failing(c))),
            );
            v.push(written(files));
            v
        }
    };
    lines.extend(r.warnings.iter().map(|w| format!("  warning: {w}")));
    lines
}

/// Runs `imsynth reference`; the status is 1 when a check failed.
///
/// # Errors
/// As [`imsynth_scene::reference::run`], and no Vulkan device for a GPU scene (69).
pub fn reference(args: &ReferenceArgs) -> Result<ExitStatus, Error> {
    let progress = Progress::new();
    let backend = args.backend.map(Backend::from);
    let needs_gpu = match backend {
        Some(b) => b == Backend::Gpu,
        None => load_index(&args.dir)?
            .iter()
            .any(|s| s.backend == Backend::Gpu),
    };
    let ctx = if needs_gpu {
        progress.stage("starting Vulkan".into());
        Some(gpu_context(args.device.as_deref())?)
    } else {
        None
    };
    if let Some(ctx) = &ctx {
        let info = ctx.info();
        progress.println(&format!("device: {} (driver: {})", info.name, info.driver));
    }
    let options = RunOptions {
        update: args.update,
        only: args.only.clone(),
        backend,
        failures: args.failures.clone(),
    };
    let results = run(&args.dir, ctx.as_ref(), &options, |m| {
        progress.stage(format!("rendering {m}"));
    })?;
    if let Some(ctx) = &ctx {
        check_validation(ctx, &progress)?;
    }
    drop(progress);
    for r in &results {
        for line in report(r) {
            println!("{line}");
        }
    }
    let failed = results.iter().filter(|r| r.outcome.is_failure()).count();
    let verb = if args.update { "updated" } else { "checked" };
    println!(
        "{verb} {} scenes in {}: {failed} failed",
        results.len(),
        args.dir.display()
    );
    Ok(if failed == 0 {
        ExitStatus::Ok
    } else {
        ExitStatus::ComparisonFailed
    })
}
