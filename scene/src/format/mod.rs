//! TOML scene files (DESIGN §7) to validated `imsynth_kernel::scene::Scene`s.
//!
//! A file is parsed twice: once into a tree of byte spans ([`locate`]) and once into the serde
//! structs of [`file`] (every table `deny_unknown_fields`); the converters (`camera`, `lights`,
//! `materials`, `objects`) check every value and name the field they reject, and the span tree
//! places it, so every error reads `file:line:column: field.path: message`. The defaults are
//! the `DEFAULT_*` constants here and in the converters; `scenes/default.toml` uses most
//! of the format.

mod camera;
mod check;
pub mod deform;
mod file;
mod fixed;
mod lights;
mod line_drawing;
mod locate;
mod materials;
mod modelling;
mod objects;

use std::path::Path;

use glam::{DVec3, Vec3};
use imsynth_kernel::deform::{MasterClock, Stack};
use imsynth_kernel::line_drawing::virtual_light::LineConfig;
use imsynth_kernel::scene::ShadingMode;
use imsynth_kernel::scene::{Scene, MAX_IMAGE_SIDE};

pub use camera::{DEFAULT_FAR, DEFAULT_FOV_DEG, DEFAULT_NEAR, DEFAULT_SCREEN_HALF_HEIGHT};
pub use file::ProjectionKind;
pub use lights::{DEFAULT_ATTENUATION, DEFAULT_LIGHT_COLOR, DEFAULT_SPOT_EXPONENT};
pub use locate::line_column;
pub use materials::DEFAULT_MATERIAL;
pub use objects::defaults as primitive_defaults;

use check::{color, invalid, to_f32, Invalid};
use file::SceneFile;
use locate::{FieldPath, SpanTree};

use crate::animate::Animation;
use crate::error::{Error, SceneFileError};
use crate::io::input::{read_input, InputKind};

/// The built-in default scene (scenes/default.toml): the lab's primitives on a ground
/// box, all three shading modes, ambient, directional, point and spot lights, a perspective
/// look-at camera.
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../../scenes/default.toml");
/// The name the default scene has in messages.
pub const DEFAULT_SCENE_NAME: &str = "<built-in>/default.toml";
/// Image width when `[image] width` is not given.
pub const DEFAULT_WIDTH: u32 = 640;
/// Image height when `[image] height` is not given.
pub const DEFAULT_HEIGHT: u32 = 480;
/// Background when `[image] background` is not given: opaque black.
pub const DEFAULT_BACKGROUND: [f32; 4] = [0.0, 0.0, 0.0, 1.0];
/// Ambient intensity Ia when `ambient` is not given.
pub const DEFAULT_AMBIENT: [f64; 3] = [0.1, 0.1, 0.1];

/// Every object kind with its fields, one line each (`sphere: center, radius, npv, nph`;
/// required fields marked `(required)`), for `imsynth mesh --help`.
#[must_use]
pub fn object_kinds_help() -> String {
    file::ObjectKind::ALL
        .iter()
        .map(|&kind| {
            let (allowed, required) = objects::kind_fields(kind);
            let fields: Vec<String> = required
                .iter()
                .map(|f| format!("{f} (required)"))
                .chain(allowed.iter().map(|f| (*f).to_string()))
                .collect();
            format!("  {}: {}", kind.name(), fields.join(", "))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Command-line overrides applied while converting (the camera depends on the image size).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overrides {
    /// Replaces `[image] width`.
    pub width: Option<u32>,
    /// Replaces `[image] height`.
    pub height: Option<u32>,
    /// Replaces every object's `shading`.
    pub shading: Option<ShadingMode>,
}

/// A scene ready for the renderers, with what the output files record about its source.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedScene {
    /// The validated scene.
    pub scene: Scene,
    /// [`source_hash`] of the scene file's bytes.
    pub source_hash: u64,
    /// Non-fatal problems (e.g. degenerate OBJ faces dropped).
    pub warnings: Vec<String>,
    /// The master clock and the objects' deformations ([`crate::animate`]).
    pub animation: Animation,
    /// Every object's line-drawing configuration (its virtual lights and edge attributes),
    /// in object order.
    pub lines: Vec<LineConfig>,
}

/// FNV-1a, 64 bits (Fowler, Noll, Vo): `h = 0xcbf29ce484222325`, then for each byte
/// `h = (h ^ byte) * 0x100000001b3` (wrapping). Stable across platforms and versions; used as
/// `imsynth.scene_hash`.
#[must_use]
pub fn source_hash(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Reads and converts the scene file `path`; relative paths inside it (textures, OBJ files)
/// are relative to its folder.
///
/// # Errors
/// [`Error::File`] when the file cannot be read, [`Error::Scene`] when it is not a valid scene.
pub fn load_scene(path: &Path, overrides: &Overrides) -> Result<LoadedScene, Error> {
    let text = read_text(path, "read scene")?;
    let base_dir = path.parent().unwrap_or(Path::new(""));
    Ok(parse_scene(&text, path, base_dir, overrides)?)
}

/// The UTF-8 text of the text input `path` ([`read_input`]: a regular file of at most
/// [`MAX_TEXT_FILE_BYTES`](crate::io::input::MAX_TEXT_FILE_BYTES)).
/// `action` names the read in errors.
///
/// # Errors
/// As [`read_input`], or [`Error::Scene`] (with the line and column) for text that is not
/// UTF-8.
pub fn read_text(path: &Path, action: &'static str) -> Result<String, Error> {
    let bytes = read_input(path, InputKind::Text, action)?;
    String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let valid_up_to = e.utf8_error().valid_up_to();
        let valid = std::str::from_utf8(&bytes[..valid_up_to]).unwrap_or_default();
        SceneFileError {
            file: path.to_path_buf(),
            position: Some(line_column(valid, valid.len())),
            field: String::new(),
            message: "the file is not valid UTF-8".into(),
        }
        .into()
    })
}

/// The built-in default scene ([`DEFAULT_SCENE_TOML`]), parsed like any file.
///
/// # Errors
/// Only if the built-in text is broken (a test makes sure it is not) or an override is invalid.
pub fn default_scene(overrides: &Overrides) -> Result<LoadedScene, SceneFileError> {
    parse_scene(
        DEFAULT_SCENE_TOML,
        Path::new(DEFAULT_SCENE_NAME),
        Path::new(""),
        overrides,
    )
}

/// Dimetric foreshortening ratio of z used by [`look_at_camera`] (the course's "reduced by
/// 1/2").
pub const VIEW_DIMETRIC_RATIO: f64 = 0.5;
/// Trimetric rotations (about y, then x) used by [`look_at_camera`], degrees.
pub const VIEW_TRIMETRIC_DEG: (f64, f64) = (30.0, 20.0);
/// Oblique receding-axis angle used by [`look_at_camera`], degrees.
pub const VIEW_OBLIQUE_ALPHA_DEG: f64 = 45.0;

/// The camera that the scene file's `[camera]` with `look_at = { eye, target, up }` and
/// `projection = kind` builds for a `width x height` image, every other parameter at its
/// default (dimetric, trimetric and oblique take [`VIEW_DIMETRIC_RATIO`],
/// [`VIEW_TRIMETRIC_DEG`], [`VIEW_OBLIQUE_ALPHA_DEG`]): the viewer's projection key, through
/// the one camera path of the file format.
///
/// # Errors
/// [`Error::Request`] when the placement is degenerate (eye on target, up along the view).
pub fn look_at_camera(
    eye: DVec3,
    target: DVec3,
    up: DVec3,
    kind: ProjectionKind,
    width: u32,
    height: u32,
) -> Result<imsynth_kernel::scene::Camera, Error> {
    use ProjectionKind as K;
    let (ratio, (phi, theta), alpha) = (
        VIEW_DIMETRIC_RATIO,
        VIEW_TRIMETRIC_DEG,
        VIEW_OBLIQUE_ALPHA_DEG,
    );
    let section = file::CameraSection {
        look_at: Some(file::LookAt {
            eye: eye.to_array(),
            target: target.to_array(),
            up: Some(up.to_array()),
        }),
        observer: None,
        phigs: None,
        projection: Some(kind),
        fov_deg: None,
        screen_distance: None,
        screen_half_height: None,
        view: None,
        window: None,
        half_height: None,
        ratio: (kind == K::Dimetric).then_some(ratio),
        phi_deg: (kind == K::Trimetric).then_some(phi),
        theta_deg: (kind == K::Trimetric).then_some(theta),
        alpha_deg: matches!(kind, K::Cavalier | K::Cabinet).then_some(alpha),
        near: None,
        far: None,
    };
    camera::build_camera(&section, width, height, &FieldPath::root().key("camera")).map_err(|e| {
        Error::Request(format!(
            "projection {}: {}: {}",
            kind.name(),
            e.field,
            e.message
        ))
    })
}

/// Parses and converts scene text. `file` names the file in errors; `base_dir` is the folder
/// relative texture and OBJ paths start from. Never panics on any input.
///
/// # Errors
/// The first syntax, type or value error, with file, line, column and field path.
pub fn parse_scene(
    text: &str,
    file: &Path,
    base_dir: &Path,
    overrides: &Overrides,
) -> Result<LoadedScene, SceneFileError> {
    let mut warnings = Vec::new();
    let (scene, animation, lines) = parse_toml(text, file, |f: &SceneFile| {
        convert(f, base_dir, overrides, &mut warnings)
    })?;
    Ok(LoadedScene {
        scene,
        source_hash: source_hash(text.as_bytes()),
        warnings,
        animation,
        lines,
    })
}

/// A deformation spec file (`imsynth deform --spec`): `[animation]`, `[[functions]]` and a
/// top-level `deform = [...]` list, as in a scene file.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    animation: Option<deform::AnimationSection>,
    #[serde(default)]
    functions: Vec<deform::TimeFunctionEntry>,
    #[serde(default)]
    deform: Vec<deform::DeformEntry>,
}

/// Parses a deformation spec (see `imsynth deform`): its stack and master clock. Every
/// frame's stack is resolved once, so a bad parameter is reported here.
///
/// # Errors
/// The first syntax, type or value error, with file, line, column and field path.
pub fn parse_spec(text: &str, file: &Path) -> Result<(Stack, MasterClock), SceneFileError> {
    parse_toml(text, file, |f: &SpecFile| {
        let root = FieldPath::root();
        let clock = deform::build_clock(f.animation.as_ref(), &root.key("animation"))?;
        let (functions, names) = deform::build_functions(&f.functions, &root.key("functions"))?;
        let stack = Stack {
            functions,
            entries: deform::build_entries(&f.deform, &names, &root.key("deform"))?,
        };
        deform::check_stack(
            &stack,
            &clock,
            &root.key("deform"),
            &root.key("functions"),
            &names,
        )?;
        Ok((stack, clock))
    })
}

/// Reads and parses the deformation spec file `path` ([`parse_spec`]).
///
/// # Errors
/// [`Error::File`] when it cannot be read, [`Error::Scene`] when it is not a valid spec.
pub fn load_spec(path: &Path) -> Result<(Stack, MasterClock), Error> {
    let text = read_text(path, "read deformation spec")?;
    Ok(parse_spec(&text, path)?)
}

/// TOML `text` parsed into `T` and converted by `convert`; every error is placed at its file,
/// line, column and field path.
fn parse_toml<T: serde::de::DeserializeOwned, R>(
    text: &str,
    file: &Path,
    convert: impl FnOnce(&T) -> Result<R, Invalid>,
) -> Result<R, SceneFileError> {
    let error = |position: Option<(usize, usize)>, field: String, message: &str| SceneFileError {
        file: file.to_path_buf(),
        position,
        field,
        message: message.split_whitespace().collect::<Vec<_>>().join(" "),
    };
    let at = |offset: usize| line_column(text, offset);
    let tree = SpanTree::parse(text)
        .map_err(|e| error(e.span().map(|s| at(s.start)), String::new(), e.message()))?;
    let parsed: T = toml::from_str(text).map_err(|e| {
        let field = e
            .span()
            .map(|s| tree.path_at(s.start).to_string())
            .unwrap_or_default();
        error(
            e.span().map(|s| at(s.start)),
            field.clone(),
            &with_hint(e.message(), &field),
        )
    })?;
    convert(&parsed).map_err(|e| {
        error(
            tree.span_of(&e.field).map(|s| at(s.start)),
            e.field.to_string(),
            &e.message,
        )
    })
}

/// The keys of the top level of a scene file.
const TOP_LEVEL_KEYS: [&str; 9] = [
    "image",
    "camera",
    "ambient",
    "cull_backfaces",
    "lights",
    "materials",
    "objects",
    "animation",
    "functions",
];

/// toml's `message`, with a hint when a top-level key was read as part of the table `field`
/// (TOML puts every key after a `[table]` header into that table).
fn with_hint(message: &str, field: &str) -> String {
    let misplaced = TOP_LEVEL_KEYS
        .iter()
        .any(|k| message.starts_with(&format!("unknown field `{k}`")));
    if misplaced && !field.is_empty() {
        format!("{message} (top-level keys must come before the first [table] header)")
    } else {
        message.to_string()
    }
}

/// The image side `value` (a field or its override), checked against `MAX_IMAGE_SIDE`.
fn image_side(field: &FieldPath, value: u32) -> Result<u32, Invalid> {
    if (1..=MAX_IMAGE_SIDE).contains(&value) {
        Ok(value)
    } else {
        invalid(
            field,
            format!("must be in 1..={MAX_IMAGE_SIDE}, got {value}"),
        )
    }
}

/// `[image] background`: 3 (opaque) or 4 linear components, finite.
fn background(field: &FieldPath, v: Option<&[f64]>) -> Result<[f32; 4], Invalid> {
    let Some(v) = v else {
        return Ok(DEFAULT_BACKGROUND);
    };
    let mut out = [0.0, 0.0, 0.0, 1.0];
    if !(3..=4).contains(&v.len()) {
        return invalid(
            field,
            format!("must have 3 (RGB) or 4 (RGBA) components, got {}", v.len()),
        );
    }
    for (o, &x) in out.iter_mut().zip(v) {
        *o = to_f32(field, x)?;
    }
    Ok(out)
}

/// The whole conversion; errors name their field.
fn convert(
    f: &SceneFile,
    base_dir: &Path,
    overrides: &Overrides,
    warnings: &mut Vec<String>,
) -> Result<(Scene, Animation, Vec<LineConfig>), Invalid> {
    let root = FieldPath::root();
    let image = root.key("image");
    let section = f.image.as_ref();
    let width = overrides
        .width
        .or(section.and_then(|s| s.width))
        .unwrap_or(DEFAULT_WIDTH);
    let height = overrides
        .height
        .or(section.and_then(|s| s.height))
        .unwrap_or(DEFAULT_HEIGHT);
    let width = image_side(&image.key("width"), width)?;
    let height = image_side(&image.key("height"), height)?;
    let background = background(
        &image.key("background"),
        section.and_then(|s| s.background.as_deref()),
    )?;
    let camera = camera::build_camera(&f.camera, width, height, &root.key("camera"))?;
    let ambient: Vec3 = color(&root.key("ambient"), f.ambient.unwrap_or(DEFAULT_AMBIENT))?;
    let lights = f
        .lights
        .iter()
        .enumerate()
        .map(|(i, l)| lights::build_light(l, &root.key("lights").index(i)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut materials = materials::build_materials(&f.materials, base_dir)?;
    let mut objects = Vec::with_capacity(f.objects.len());
    for (i, o) in f.objects.iter().enumerate() {
        let mut object = objects::build_object(o, i, &mut materials, base_dir, warnings)?;
        if let Some(shading) = overrides.shading {
            object.shading = shading;
        }
        objects.push(object);
    }
    let scene = Scene {
        width,
        height,
        background,
        camera,
        ambient,
        lights,
        materials: materials.materials,
        textures: materials.textures,
        objects,
        cull_backfaces: f.cull_backfaces.unwrap_or(false),
    };
    scene.validate().map_err(|e| Invalid {
        field: root.clone(),
        message: e.to_string(),
    })?;
    let animation = build_animation(f, &scene)?;
    let lines = f
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| line_drawing::build_line_config(o, &root.key("objects").index(i)))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((scene, animation, lines))
}

/// `[animation]`, `[[functions]]` and the objects' `deform`, `parent` and `extension`; every
/// frame's stacks are resolved once here ([`deform::check_stack`]), so a bad parameter is
/// reported at load time with the entry it is in.
fn build_animation(f: &SceneFile, scene: &Scene) -> Result<Animation, Invalid> {
    let root = FieldPath::root();
    let clock = deform::build_clock(f.animation.as_ref(), &root.key("animation"))?;
    let (functions, names) = deform::build_functions(&f.functions, &root.key("functions"))?;
    let nodes: Vec<deform::NodeEntry<'_>> = f
        .objects
        .iter()
        .zip(&scene.objects)
        .enumerate()
        .map(|(i, (entry, object))| deform::NodeEntry {
            name: &object.name,
            deform: &entry.deform,
            parent: entry.parent.as_deref(),
            extension: entry.extension,
            path: root.key("objects").index(i),
        })
        .collect();
    let hierarchy = deform::build_hierarchy(&nodes, &functions, &names)?;
    let unused = Stack {
        functions,
        entries: Vec::new(),
    };
    let functions_path = root.key("functions");
    deform::check_stack(&unused, &clock, &root, &functions_path, &names)?;
    for (i, node) in hierarchy.nodes.iter().enumerate() {
        if !node.stack.entries.is_empty() {
            let path = root.key("objects").index(i).key("deform");
            deform::check_stack(&node.stack, &clock, &path, &functions_path, &names)?;
        }
    }
    let animation = Animation { clock, hierarchy };
    // Each object's own stack resolves; what is left is the chain of a child and its parents.
    let work = animation
        .hierarchy
        .nodes
        .iter()
        .map(|n| n.stack.entries.len())
        .sum::<usize>()
        + f.functions.len();
    let timed = !f.functions.is_empty();
    for (frame, time) in deform::frames_to_check(&animation.clock, work, timed) {
        animation.stacks(time).map_err(|(i, e)| Invalid {
            field: root.key("objects").index(i).key("deform"),
            message: format!("at frame {frame} (time {time}): {e}"),
        })?;
    }
    Ok(animation)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_kinds_help_lists_every_kind_with_its_fields() {
        let help = object_kinds_help();
        assert_eq!(help.lines().count(), file::ObjectKind::ALL.len());
        assert!(
            help.contains("  sphere: center, radius, npv, nph\n"),
            "{help}"
        );
        assert!(help.contains("  obj: path (required)\n"), "{help}");
        // Every kind parses under the name it is listed by.
        for line in help.lines() {
            let name = line.trim().split(':').next().unwrap_or_default();
            let kind: Result<file::ObjectKind, _> = toml::Value::String(name.into()).try_into();
            assert!(kind.is_ok(), "{name}");
        }
    }

    #[test]
    fn fnv1a_64_known_vectors() {
        // Reference values from the FNV specification's test suite.
        assert_eq!(source_hash(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(source_hash(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(source_hash(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn default_scene_parses_and_uses_every_primitive_shading_and_light() {
        let loaded = default_scene(&Overrides::default()).unwrap();
        let s = &loaded.scene;
        assert!(loaded.warnings.is_empty());
        let kinds: Vec<_> = s.objects.iter().map(|o| o.shading).collect();
        for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
            assert!(kinds.contains(&mode), "{mode:?} unused");
        }
        use imsynth_kernel::scene::Light;
        assert!(s
            .lights
            .iter()
            .any(|l| matches!(l, Light::Directional { .. })));
        assert!(s.lights.iter().any(|l| matches!(l, Light::Point { .. })));
        assert!(s.lights.iter().any(|l| matches!(l, Light::Spot { .. })));
        assert!(s.ambient.max_element() > 0.0);
        assert!(!s.camera.parallel);
        assert!(s.objects.len() >= 7);
        assert_eq!(
            loaded.source_hash,
            source_hash(DEFAULT_SCENE_TOML.as_bytes())
        );
    }
}
