//! Reference sets (`imsynth reference`, DESIGN §9): canonical scenes with reference EXRs
//! rendered by the GPU path, re-rendered and compared by [`run`].
//!
//! # Layout
//! A folder (`tests/reference/`) holds `index.toml`, the scene files and the reference EXRs.
//! Adding a scene is one scene file, one `[[scene]]` entry and one EXR (made by `--update`):
//!
//! ```toml
//! [[scene]]
//! name = "cabinet"            # [A-Za-z0-9_-]+; the reference is <name>.exr
//! scene = "cabinet.toml"      # optional, default "<name>.toml" (relative to the folder)
//! renderer = "zbuffer"        # optional: "zbuffer" (default) or "raytrace"
//! backend = "gpu"             # optional: "gpu" (default) or "cpu"
//! max_depth = 4               # optional, raytrace only (default 4)
//! shadows = true              # optional, raytrace only (default true)
//! frame = 12                  # optional: the frame of the scene's [animation] (default 0)
//! tolerance = { R = 3e-5 }    # optional per-channel overrides, at most MAX_TOLERANCE
//! description = "..."         # optional
//! ```
//!
//! # Comparison
//! With [`crate::diff::compare`]: `id` and `prim` exactly; colour (`R G B A`) within
//! [`COLOR_TOLERANCE`], normals within [`NORMAL_TOLERANCE`], depth within [`DEPTH_TOLERANCE`]
//! (each relative to the reference value above magnitude 1, absolute below; `+inf == +inf`).
//! [`reference_tolerances`] refuses any override above [`MAX_TOLERANCE`], so a reference test
//! cannot be quietly loosened. A missing reference fails unless updating, and so does a
//! reference rendered from another version of its scene file (the EXR's `imsynth.scene_hash`
//! is not the file's): the image may still match, but it no longer says what the scene shows.
//! An index without scenes is an error: a check of nothing must not pass.
//!
//! On failure the current image (`<name>.exr` and `.png`), the reference's PNG
//! (`<name>.reference.png`) and the heat maps (`<name>.heat.exr`, `<name>.heat.png`) are
//! written to the failures folder (by default `target/reference-failures/`, ignored by git);
//! a scene that passes removes its stale failure files.
//!
//! Updating rewrites the references (atomically) and is refused for the CPU backend (references
//! come from the GPU path) and under CI ([`CI_VARIABLE`] set to anything but empty, `0` or
//! `false`): a failing reference in CI is a finding, never something to regenerate. A normal
//! check never writes into the reference folder.

use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

use imsynth_kernel::raytrace::{TraceOptions, MAX_TRACE_DEPTH};
use imsynth_vk::Context;
use serde::Deserialize;

use crate::diff::{
    compare, heat_map, tolerance_channels, write_heat_map_exr, write_heat_map_png, Channel, Diff,
    Tolerances,
};
use crate::error::{Error, FileError, SceneFileError};
use crate::format::{line_column, load_scene, Overrides};
use crate::io::exr::{read_exr, write_exr, ExrMetadata, ATTR_SCENE_HASH};
use crate::io::png::write_png;
use crate::render::Renderers;
use crate::render::{Backend, Renderer};

/// The index file of a reference set.
pub const INDEX_FILE: &str = "index.toml";
/// Tolerance of `R G B A` (GPU float rounding of `pow`, `sqrt`, `normalize` across drivers).
pub const COLOR_TOLERANCE: f64 = 2e-5;
/// Tolerance of `normal.X normal.Y normal.Z`.
pub const NORMAL_TOLERANCE: f64 = 2e-5;
/// Tolerance of `Z` (relative above depth 1).
pub const DEPTH_TOLERANCE: f64 = 1e-5;
/// The largest tolerance an index entry may ask for.
pub const MAX_TOLERANCE: f64 = 1e-4;
/// The environment variable CI services set (`CI=true`): updating references is refused while
/// it is set.
pub const CI_VARIABLE: &str = "CI";

/// Refuses an update under CI: `ci` is the value of [`CI_VARIABLE`] (`None` when unset); any
/// value but empty, `0` and `false` (ASCII case ignored) means CI.
///
/// # Errors
/// [`Error::Request`] (exit 2) naming the variable and its value.
pub fn refuse_update_under_ci(ci: Option<&str>) -> Result<(), Error> {
    match ci.map(str::trim) {
        None | Some("" | "0") => Ok(()),
        Some(v) if v.eq_ignore_ascii_case("false") => Ok(()),
        Some(v) => Err(Error::Request(format!(
            "{CI_VARIABLE}={v}: references are never updated under CI; run --update on a \
             developer machine and commit the new references with the change that explains them"
        ))),
    }
}

/// `index.toml`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IndexFile {
    #[serde(default)]
    scene: Vec<IndexEntry>,
}

/// One `[[scene]]` entry (module docs).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IndexEntry {
    name: String,
    scene: Option<String>,
    renderer: Option<Renderer>,
    backend: Option<Backend>,
    max_depth: Option<u32>,
    shadows: Option<bool>,
    frame: Option<u32>,
    #[serde(default)]
    tolerance: BTreeMap<String, f64>,
    description: Option<String>,
}

/// A scene of a reference set, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceScene {
    /// Its name.
    pub name: String,
    /// The scene file.
    pub scene: PathBuf,
    /// The reference EXR.
    pub exr: PathBuf,
    /// The renderer.
    pub renderer: Renderer,
    /// The backend the reference comes from.
    pub backend: Backend,
    /// Ray-tracer options.
    pub trace: TraceOptions,
    /// The frame of the scene's animation rendered.
    pub frame: u32,
    /// Tolerances.
    pub tolerances: Tolerances,
    /// What the scene shows (empty when not given).
    pub description: String,
}

/// The default tolerances with `overrides` (keys as for [`tolerance_channels`]) applied.
///
/// # Errors
/// An unknown channel name, a negative or non-finite value, or one above [`MAX_TOLERANCE`].
pub fn reference_tolerances(overrides: &BTreeMap<String, f64>) -> Result<Tolerances, String> {
    let mut t = Tolerances::uniform(COLOR_TOLERANCE);
    for c in [Channel::NormalX, Channel::NormalY, Channel::NormalZ] {
        t.set(c, NORMAL_TOLERANCE).map_err(|e| e.to_string())?;
    }
    t.set(Channel::Z, DEPTH_TOLERANCE)
        .map_err(|e| e.to_string())?;
    for (name, &value) in overrides {
        let channels = tolerance_channels(name)
            .ok_or_else(|| format!("'{name}' is not a float channel, color, normal or all"))?;
        if value > MAX_TOLERANCE {
            return Err(format!(
                "{name} = {value} is above the cap of {MAX_TOLERANCE}; fix the renderer or the \
                 scene instead of loosening the reference"
            ));
        }
        for c in channels {
            t.set(c, value).map_err(|e| e.to_string())?;
        }
    }
    Ok(t)
}

/// An error in `index.toml` at `field` (entry `i`).
fn index_error(file: &Path, field: String, message: String) -> Error {
    SceneFileError {
        file: file.to_path_buf(),
        position: None,
        field,
        message,
    }
    .into()
}

/// Checks and resolves one entry.
fn resolve(dir: &Path, file: &Path, i: usize, e: IndexEntry) -> Result<ReferenceScene, Error> {
    let field = |k: &str| format!("scene[{i}].{k}");
    let valid_name = !e.name.is_empty()
        && e.name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if !valid_name {
        return Err(index_error(
            file,
            field("name"),
            format!("'{}' must be non-empty letters, digits, _ and -", e.name),
        ));
    }
    let renderer = e.renderer.unwrap_or(Renderer::Zbuffer);
    if renderer != Renderer::Raytrace && (e.max_depth.is_some() || e.shadows.is_some()) {
        return Err(index_error(
            file,
            field("max_depth"),
            "max_depth and shadows only apply to renderer = \"raytrace\"".into(),
        ));
    }
    let d = TraceOptions::default();
    let max_depth = e.max_depth.unwrap_or(d.max_depth);
    if max_depth > MAX_TRACE_DEPTH {
        return Err(index_error(
            file,
            field("max_depth"),
            format!("must be at most {MAX_TRACE_DEPTH}, got {max_depth}"),
        ));
    }
    let tolerances =
        reference_tolerances(&e.tolerance).map_err(|m| index_error(file, field("tolerance"), m))?;
    let scene = e.scene.unwrap_or_else(|| format!("{}.toml", e.name));
    Ok(ReferenceScene {
        scene: dir.join(scene),
        exr: dir.join(format!("{}.exr", e.name)),
        name: e.name,
        renderer,
        backend: e.backend.unwrap_or(Backend::Gpu),
        trace: TraceOptions {
            max_depth,
            shadows: e.shadows.unwrap_or(d.shadows),
            ..d
        },
        frame: e.frame.unwrap_or(0),
        tolerances,
        description: e.description.unwrap_or_default(),
    })
}

/// Reads `dir/index.toml`.
///
/// # Errors
/// The index cannot be read (74) or is invalid (65: syntax, unknown key, bad name, duplicate,
/// a tolerance over the cap).
pub fn load_index(dir: &Path) -> Result<Vec<ReferenceScene>, Error> {
    let file = dir.join(INDEX_FILE);
    let text = crate::format::read_text(&file, "read")?;
    let index: IndexFile = toml::from_str(&text).map_err(|e| SceneFileError {
        file: file.clone(),
        position: e.span().map(|s| line_column(&text, s.start)),
        field: String::new(),
        message: e.message().to_string(),
    })?;
    if index.scene.is_empty() {
        return Err(index_error(
            &file,
            "scene".into(),
            "no [[scene]] entries: a reference set must check at least one scene".into(),
        ));
    }
    let mut seen = HashSet::new();
    let mut out = Vec::with_capacity(index.scene.len());
    for (i, e) in index.scene.into_iter().enumerate() {
        let r = resolve(dir, &file, i, e)?;
        if !seen.insert(r.name.clone()) {
            return Err(index_error(
                &file,
                format!("scene[{i}].name"),
                format!("duplicate name '{}'", r.name),
            ));
        }
        out.push(r);
    }
    Ok(out)
}

/// What to do.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Rewrite the references instead of checking them.
    pub update: bool,
    /// Only the scenes with these names (all when empty).
    pub only: Vec<String>,
    /// Render with this backend instead of each scene's (check only).
    pub backend: Option<Backend>,
    /// Where failed checks write their images.
    pub failures: PathBuf,
}

/// How one scene fared.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Within tolerance.
    Passed(Diff),
    /// Over tolerance; the files written to the failures folder.
    Failed(Diff, Vec<PathBuf>),
    /// The render and the reference differ in size; the files written.
    ShapeMismatch(String, Vec<PathBuf>),
    /// The reference EXR does not exist.
    Missing,
    /// The reference EXR cannot be read.
    Unreadable(String),
    /// The reference was rendered from another version of the scene file (the message says
    /// which hashes).
    SceneChanged(String),
    /// The reference was rewritten.
    Updated(PathBuf),
}

impl Outcome {
    /// Whether this outcome fails a check.
    #[must_use]
    pub fn is_failure(&self) -> bool {
        !matches!(self, Self::Passed(_) | Self::Updated(_))
    }
}

/// One scene's result.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneResult {
    /// The scene.
    pub scene: ReferenceScene,
    /// The backend it was rendered with.
    pub backend: Backend,
    /// What happened.
    pub outcome: Outcome,
    /// Non-fatal notes (scene warnings).
    pub warnings: Vec<String>,
}

/// The failure files of scene `name`: current EXR and PNG, reference PNG, heat maps.
fn failure_paths(failures: &Path, name: &str) -> [PathBuf; 5] {
    [
        failures.join(format!("{name}.exr")),
        failures.join(format!("{name}.png")),
        failures.join(format!("{name}.reference.png")),
        failures.join(format!("{name}.heat.exr")),
        failures.join(format!("{name}.heat.png")),
    ]
}

/// Writes the failure files of a scene; the heat maps only when the sizes agree.
fn write_failure(
    failures: &Path,
    name: &str,
    current: &imsynth_kernel::framebuffer::Framebuffer,
    meta: &ExrMetadata,
    reference: &imsynth_kernel::framebuffer::Framebuffer,
    tolerances: &Tolerances,
) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(failures).map_err(FileError::on("create the folder", failures))?;
    let [exr, png, reference_png, heat_exr, heat_png] = failure_paths(failures, name);
    write_exr(&exr, current, meta)?;
    write_png(&png, current)?;
    write_png(&reference_png, reference)?;
    let mut written = vec![exr, png, reference_png];
    if let Ok(heat) = heat_map(current, reference, &Channel::ALL, tolerances) {
        write_heat_map_exr(&heat_exr, &heat)?;
        write_heat_map_png(&heat_png, &heat)?;
        written.extend([heat_exr, heat_png]);
    }
    Ok(written)
}

/// The scenes `options.only` selects.
fn selected(all: Vec<ReferenceScene>, only: &[String]) -> Result<Vec<ReferenceScene>, Error> {
    if let Some(unknown) = only.iter().find(|n| !all.iter().any(|s| &s.name == *n)) {
        let names: Vec<&str> = all.iter().map(|s| s.name.as_str()).collect();
        return Err(Error::Request(format!(
            "no reference scene named '{unknown}' (known: {})",
            names.join(", ")
        )));
    }
    Ok(all
        .into_iter()
        .filter(|s| only.is_empty() || only.contains(&s.name))
        .collect())
}

/// Checks or updates the reference set in `dir` (module docs), rendering GPU scenes on
/// `ctx`. `progress` is told which scene is being rendered.
///
/// # Errors
/// A bad index or option (2, 65), an update from the CPU backend (2), a GPU scene without a
/// context (70), a scene that does not load or render (65, 69, 74, ...), a file that cannot be
/// written (74). A scene over tolerance is no error: see [`Outcome::is_failure`].
pub fn run(
    dir: &Path,
    ctx: Option<&Context>,
    options: &RunOptions,
    mut progress: impl FnMut(&str),
) -> Result<Vec<SceneResult>, Error> {
    let scenes = selected(load_index(dir)?, &options.only)?;
    if options.update && options.backend == Some(Backend::Cpu) {
        return Err(Error::Request(
            "references come from the GPU path: refusing to update them from the CPU backend"
                .into(),
        ));
    }
    if options.update {
        refuse_update_under_ci(std::env::var(CI_VARIABLE).ok().as_deref())?;
    }
    let renderers = Renderers::new(ctx);
    let mut results = Vec::with_capacity(scenes.len());
    for scene in scenes {
        let backend = options.backend.unwrap_or(scene.backend);
        if options.update && backend == Backend::Cpu {
            return Err(Error::Request(format!(
                "scene '{}' asks for the CPU backend: references come from the GPU path, \
                 refusing to update it",
                scene.name
            )));
        }
        progress(&format!(
            "{} ({} on {})",
            scene.name,
            scene.renderer.name(),
            backend.name()
        ));
        let loaded = load_scene(&scene.scene, &Overrides::default())?;
        let warnings = loaded.warnings.clone();
        if scene.frame >= loaded.animation.clock.frames {
            return Err(index_error(
                &dir.join("index.toml"),
                format!("scene '{}'.frame", scene.name),
                format!(
                    "frame {} is past the {} frame(s) of '{}'",
                    scene.frame,
                    loaded.animation.clock.frames,
                    scene.scene.display()
                ),
            ));
        }
        let current = renderers
            .sequence(&loaded.scene, &loaded.animation)
            .render(scene.frame, scene.renderer, backend, &scene.trace)?;
        let (device, driver) = renderers.device(scene.renderer, backend);
        let meta = ExrMetadata {
            device,
            driver,
            scene_hash: loaded.source_hash,
            version: env!("CARGO_PKG_VERSION").into(),
        };
        let outcome = if options.update {
            write_exr(&scene.exr, &current, &meta)?;
            Outcome::Updated(scene.exr.clone())
        } else if !scene.exr.exists() {
            Outcome::Missing
        } else {
            match read_exr(&scene.exr) {
                Err(e) => Outcome::Unreadable(e.to_string()),
                Ok(reference) => 'checked: {
                    let hash = format!("fnv1a64:{:016x}", loaded.source_hash);
                    let stored = reference.attributes.get(ATTR_SCENE_HASH);
                    if stored != Some(&hash) {
                        break 'checked Outcome::SceneChanged(format!(
                            "the reference was rendered from another version of {} (its \
                             {ATTR_SCENE_HASH} is {}, the file's {hash}); run --update if the \
                             change is intended",
                            scene.scene.display(),
                            stored.map_or("missing", String::as_str)
                        ));
                    }
                    let r = &reference.framebuffer;
                    let failed = |diff: Option<Diff>, reason: String| -> Result<Outcome, Error> {
                        let written = write_failure(
                            &options.failures,
                            &scene.name,
                            &current,
                            &meta,
                            r,
                            &scene.tolerances,
                        )?;
                        Ok(match diff {
                            Some(d) => Outcome::Failed(d, written),
                            None => Outcome::ShapeMismatch(reason, written),
                        })
                    };
                    match compare(&current, r, &Channel::ALL, &scene.tolerances) {
                        Ok(d) if d.within_tolerance() => {
                            for stale in failure_paths(&options.failures, &scene.name) {
                                // Best effort: a stale file that stays is only confusing.
                                let _ = std::fs::remove_file(stale);
                            }
                            Outcome::Passed(d)
                        }
                        Ok(d) => failed(Some(d), String::new())?,
                        Err(mismatch) => failed(None, mismatch.to_string())?,
                    }
                }
            }
        };
        results.push(SceneResult {
            scene,
            backend,
            outcome,
            warnings,
        });
    }
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_tolerances_refuse_values_above_the_cap() {
        let over = BTreeMap::from([("R".to_string(), 2.0 * MAX_TOLERANCE)]);
        let e = reference_tolerances(&over).unwrap_err();
        assert!(e.contains("above the cap"), "{e}");
        let ok = BTreeMap::from([("normal".to_string(), MAX_TOLERANCE)]);
        let t = reference_tolerances(&ok).unwrap();
        assert_eq!(t.get(Channel::NormalY), Some(MAX_TOLERANCE));
        assert_eq!(t.get(Channel::R), Some(COLOR_TOLERANCE));
        assert_eq!(t.get(Channel::Z), Some(DEPTH_TOLERANCE));
        let int = BTreeMap::from([("id".to_string(), 0.0)]);
        assert!(reference_tolerances(&int).is_err());
    }

    fn index_in(name: &str, text: &str) -> Result<Vec<ReferenceScene>, Error> {
        let dir =
            std::env::temp_dir().join(format!("imsynth-reference-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(INDEX_FILE), text).unwrap();
        let r = load_index(&dir);
        std::fs::remove_dir_all(&dir).unwrap();
        r
    }

    #[test]
    fn updates_are_refused_under_ci() {
        for ci in [None, Some(""), Some("0"), Some("false"), Some("FALSE")] {
            assert!(refuse_update_under_ci(ci).is_ok(), "{ci:?}");
        }
        for ci in ["true", "1", "yes", "TRUE"] {
            let e = refuse_update_under_ci(Some(ci)).unwrap_err();
            assert!(matches!(e, Error::Request(_)), "{e}");
            assert!(e.to_string().contains(&format!("CI={ci}")), "{e}");
        }
    }

    /// Issue 11 item 13: `--check` of an index without scenes passed ("checked 0 scenes").
    #[test]
    fn an_index_without_scenes_is_an_error() {
        for (i, text) in ["", "# nothing\n", "scene = []\n"].iter().enumerate() {
            let e = index_in(&format!("empty{i}"), text).unwrap_err();
            assert!(matches!(e, Error::Scene(_)), "{e}");
            assert!(e.to_string().contains("no [[scene]] entries"), "{e}");
        }
    }

    #[test]
    fn index_entries_get_defaults() {
        let s = index_in("defaults", "[[scene]]\nname = \"a\"\n").unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].renderer, Renderer::Zbuffer);
        assert_eq!(s[0].backend, Backend::Gpu);
        assert!(s[0].scene.ends_with("a.toml") && s[0].exr.ends_with("a.exr"));
    }

    #[test]
    fn bad_index_entries_are_rejected_with_their_field() {
        let cases = [
            ("[[scene]]\nname = \"../x\"\n", "scene[0].name"),
            (
                "[[scene]]\nname = \"a\"\n[[scene]]\nname = \"a\"\n",
                "duplicate",
            ),
            (
                "[[scene]]\nname = \"a\"\nmax_depth = 2\n",
                "scene[0].max_depth",
            ),
            (
                "[[scene]]\nname = \"a\"\ntolerance = { R = 1.0 }\n",
                "above the cap",
            ),
            ("[[scene]]\nname = \"a\"\nrenderer = \"magic\"\n", "magic"),
        ];
        for (i, (text, fragment)) in cases.iter().enumerate() {
            let e = index_in(&format!("bad{i}"), text).unwrap_err();
            assert!(matches!(e, Error::Scene(_)), "bad index data: {e}");
            assert!(e.to_string().contains(fragment), "{e}");
        }
    }
}
