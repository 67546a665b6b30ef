//! Test images with ground truth (issue 17 §1; the paper's industrial setting, §1: codes
//! "milled, etched or laser marked directly on different kind of surfaces", low contrast,
//! scratches): a symbol marked on a plane, a cylinder or a sphere as printed square modules or
//! dot-peened round dots, as a texture on a finely tessellated patch of the surface, in a
//! [`Scene`] for our renderers, with the ground truth a reader is scored against.
//!
//! The patch is a grid in surface coordinates `(s, t)` mapped by [`Surface::point`] (the same
//! map the reader's imaginary grid uses), extending three modules beyond the symbol, with
//! `uv` linear in `(s, t)`, so texel positions are exact up to the facets' sagitta (kept below
//! 1/2000 of the radius). The rest of the object (a sphere, a cylinder, a plane) sits 1/500 of
//! the radius (or of the symbol size) below the patch so the z-buffer never mixes them.
//!
//! The camera looks at the symbol centre from `view_angle` off the surface normal, at azimuth
//! `view_azimuth` (0: tilted towards +s), rolled by `roll`, from the distance at which the
//! symbol spans `fill` of the image height. The ground-truth `P` maps local code coordinates
//! to continuous pixel coordinates of the final image (pixel `(x, y)` has its centre at
//! `(x + 1/2, y + 1/2)`): `P = A * projection * view` with
//! `A = [W/2 0 0 W/2; 0 H/2 0 H/2; 0 0 0 1]` (Vulkan clip to pixels; DESIGN §2).
//!
//! Degradations, all deterministic for a seed: low contrast and scratches in the texture
//! (they are on the part), uneven lighting by a point light grazing the part from one side,
//! then on the rendered image: `supersample x supersample` box filtering, BT.601 luma of the
//! linear colour, Gaussian blur (sigma in pixels, reflect-101 border), additive Gaussian noise
//! (sigma in grey levels, Box-Muller on SplitMix64), rounding to u8.

use glam::{DMat4, DVec2, DVec3, Vec2, Vec3};

use super::dlt::{project, Matrix34};
use super::encode::{encode, encode_modules};
use super::grid::{CylinderAxis, ModuleGrid, Surface};
use super::{DmcError, GreyImage, ModuleMatrix, Shape, SurfaceKind};
use crate::framebuffer::Framebuffer;
use crate::mesh::{cylinder, sphere, Mesh};
use crate::projection::perspective_fov;
use crate::reference_frame::look_at;
use crate::scene::{Camera, Light, Material, Object, Scene, ShadingMode, Texture};
use crate::terrain::SplitMix64;
use crate::transform::Transform3;

/// How modules are marked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub enum Style {
    /// Printed: dark squares filling the module.
    #[default]
    Square,
    /// Dot-peened: round dots of 0.8 module diameter (the paper's industrial codes).
    Dot,
}

/// Image degradations (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Degradations {
    /// Gaussian blur sigma in pixels (0: none).
    pub blur: f64,
    /// Gaussian noise sigma in grey levels (0: none).
    pub noise: f64,
    /// Contrast between dark and light modules in (0, 1]: 1 is dark 0.1 on light 0.8 albedo.
    pub contrast: f64,
    /// Strength of the grazing side light in [0, 1] (0: even lighting).
    pub uneven: f64,
    /// Number of scratches across the symbol.
    pub scratches: u32,
}

impl Default for Degradations {
    fn default() -> Self {
        Self {
            blur: 0.0,
            noise: 0.0,
            contrast: 1.0,
            uneven: 0.0,
            scratches: 0,
        }
    }
}

/// Everything that defines a test image; the fields mirror `imsynth dmc generate`'s options
/// (`--text --surface --arc --modules --style --view-angle --noise --blur`, plus the rest).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct GenerateOptions {
    /// Text to encode.
    pub text: String,
    /// Allowed shapes when `modules` is `None`.
    pub shape: Shape,
    /// Force a square symbol of this many modules per side.
    pub modules: Option<usize>,
    /// The surface.
    pub surface: SurfaceKind,
    /// Cylinder axis direction.
    pub axis: CylinderAxis,
    /// Symbol width over radius (the angle it subtends on a cylinder); ignored on a plane.
    pub arc: f64,
    /// Real symbol width (same unit as the radius).
    pub symbol_size: f64,
    /// Printed squares or dots.
    pub style: Style,
    /// Angle between the viewing direction and the surface normal, degrees.
    pub view_angle_deg: f64,
    /// Azimuth of the tilt around the normal, degrees (0: towards +s).
    pub view_azimuth_deg: f64,
    /// Camera roll about its viewing axis, degrees.
    pub roll_deg: f64,
    /// Fraction of the image height the symbol spans.
    pub fill: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Rendering supersampling per axis (1..=4).
    pub supersample: u32,
    /// Degradations.
    pub degrade: Degradations,
    /// Seed of every random choice.
    pub seed: u64,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        Self {
            text: "imsynth".into(),
            shape: Shape::Square,
            modules: None,
            surface: SurfaceKind::Sphere,
            axis: CylinderAxis::AlongColumns,
            arc: 0.8,
            symbol_size: 10.0,
            style: Style::Square,
            view_angle_deg: 20.0,
            view_azimuth_deg: 30.0,
            roll_deg: 10.0,
            fill: 0.45,
            width: 480,
            height: 480,
            supersample: 2,
            degrade: Degradations::default(),
            seed: 1,
        }
    }
}

/// What the image shows, for scoring a reader.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Truth {
    /// The encoded text.
    pub text: String,
    /// The surface in the code's local frame.
    pub surface: Surface,
    /// The radius (`None` for a plane).
    pub radius: Option<f64>,
    /// Real symbol width.
    pub symbol_size: f64,
    /// Local code coordinates to final-image pixels.
    pub p: Matrix34,
    /// The module matrix (no quiet zone).
    pub modules: ModuleMatrix,
    /// Image position of every module centre, row-major.
    pub centres: Vec<DVec2>,
    /// Whether each module centre faces the camera and lies inside the image.
    pub visible: Vec<bool>,
    /// Module pitch in pixels near the symbol centre.
    pub pitch_px: f64,
}

/// A scene to render and how to turn its framebuffer into the test image.
#[derive(Clone, Debug, PartialEq)]
pub struct Marked {
    /// The scene, rendered at `supersample` times the image size.
    pub scene: Scene,
    /// Ground truth.
    pub truth: Truth,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Supersampling factor of the scene.
    pub supersample: u32,
    degrade: Degradations,
    seed: u64,
}

fn invalid(what: &'static str, requirement: &'static str, value: f64) -> DmcError {
    DmcError::InvalidParameter {
        step: "mark",
        what,
        requirement,
        value,
    }
}

/// Albedo of the bare surface and of a dark module at full contrast.
const LIGHT: f32 = 0.8;
const DARK: f32 = 0.1;
/// Texels per module side.
const TEXELS_PER_MODULE: usize = 12;
/// Modules of patch beyond each side of the symbol.
const MARGIN_MODULES: f64 = 3.0;

impl GenerateOptions {
    fn check(&self) -> Result<(), DmcError> {
        let range = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        if !range(self.symbol_size, 1e-6, 1e6) {
            return Err(invalid("symbol_size", "in [1e-6, 1e6]", self.symbol_size));
        }
        if self.surface != SurfaceKind::Plane && !range(self.arc, 0.01, 2.5) {
            return Err(invalid(
                "arc",
                "in [0.01, 2.5] (width over radius)",
                self.arc,
            ));
        }
        if !range(self.view_angle_deg, 0.0, 80.0) {
            return Err(invalid(
                "view_angle",
                "in [0, 80] degrees",
                self.view_angle_deg,
            ));
        }
        if !self.view_azimuth_deg.is_finite() || !self.roll_deg.is_finite() {
            return Err(invalid("view azimuth and roll", "finite", f64::NAN));
        }
        if !range(self.fill, 0.05, 1.5) {
            return Err(invalid("fill", "in [0.05, 1.5]", self.fill));
        }
        if !(1..=4).contains(&self.supersample) {
            return Err(invalid(
                "supersample",
                "in 1..=4",
                f64::from(self.supersample),
            ));
        }
        let d = &self.degrade;
        if !range(d.blur, 0.0, 20.0) || !range(d.noise, 0.0, 128.0) || !range(d.uneven, 0.0, 1.0) {
            return Err(invalid(
                "blur, noise, uneven",
                "in [0, 20], [0, 128], [0, 1]",
                d.blur,
            ));
        }
        if !range(d.contrast, 0.01, 1.0) {
            return Err(invalid("contrast", "in [0.01, 1]", d.contrast));
        }
        if d.scratches > 100 {
            return Err(invalid("scratches", "at most 100", f64::from(d.scratches)));
        }
        Ok(())
    }

    /// The surface of these options.
    #[must_use]
    pub fn surface_model(&self) -> Surface {
        let radius = self.symbol_size / self.arc;
        match self.surface {
            SurfaceKind::Plane => Surface::Plane,
            SurfaceKind::Cylinder => Surface::Cylinder {
                radius,
                axis: self.axis,
            },
            SurfaceKind::Sphere => Surface::Sphere { radius },
        }
    }
}

/// Builds the scene and the ground truth.
///
/// # Errors
/// A parameter out of range, text that does not fit, an image size the renderers refuse.
pub fn mark(opts: &GenerateOptions) -> Result<Marked, DmcError> {
    opts.check()?;
    let modules = match opts.modules {
        Some(n) => encode_modules(&opts.text, n)?,
        None => encode(&opts.text, opts.shape)?,
    };
    let surface = opts.surface_model();
    let grid = ModuleGrid::new(modules.rows, modules.cols, opts.symbol_size);
    let pitch = grid.pitch;
    let half_s = (modules.cols as f64 / 2.0 + MARGIN_MODULES) * pitch;
    let half_t = (modules.rows as f64 / 2.0 + MARGIN_MODULES) * pitch;
    if half_s.hypot(half_t) > 0.97 * surface.max_extent() {
        return Err(invalid(
            "arc",
            "small enough for the symbol and its margin to fit on the surface",
            opts.arc,
        ));
    }
    let (sw, sh) = (
        opts.width.checked_mul(opts.supersample),
        opts.height.checked_mul(opts.supersample),
    );
    let (Some(sw), Some(sh)) = (sw, sh) else {
        return Err(invalid("image size", "small enough", f64::from(opts.width)));
    };
    if opts.width < 16
        || opts.height < 16
        || sw > crate::scene::MAX_IMAGE_SIDE
        || sh > crate::scene::MAX_IMAGE_SIDE
    {
        return Err(invalid(
            "image size",
            "at least 16 and at most 16384 / supersample per side",
            f64::from(opts.width.min(opts.height)),
        ));
    }
    let mut rng = SplitMix64::new(opts.seed);
    let texture = symbol_texture(&modules, opts, half_s, half_t, &mut rng);
    let patch = patch_mesh(&surface, half_s, half_t, pitch);
    let (backing, backing_transform) = backing_mesh(&surface, opts.symbol_size, half_s, half_t)?;

    // Camera.
    let fov = 25f64.to_radians();
    let extent = chord(&surface, modules.cols as f64 * pitch)
        .max(chord(&surface, modules.rows as f64 * pitch));
    let distance = extent / 2.0 / (opts.fill * (fov / 2.0).tan());
    let (va, az) = (
        opts.view_angle_deg.to_radians(),
        opts.view_azimuth_deg.to_radians(),
    );
    let dir = DVec3::new(va.sin() * az.cos(), va.sin() * az.sin(), va.cos());
    let eye = dir * distance;
    let up = Transform3::rotation_axis(dir, opts.roll_deg.to_radians())
        .map_or(DVec3::Y, |r| r.apply_vector(DVec3::Y));
    let view = look_at(eye, DVec3::ZERO, up)
        .or_else(|| look_at(eye, DVec3::ZERO, DVec3::X))
        .ok_or_else(|| {
            invalid(
                "view angle",
                "not along the symbol's rows",
                opts.view_angle_deg,
            )
        })?
        .matrix();
    let aspect = f64::from(opts.width) / f64::from(opts.height);
    let radius = surface.radius().unwrap_or(opts.symbol_size * 4.0);
    let near = (distance - 2.0 * radius).max(distance * 0.05);
    let projection = perspective_fov(fov, aspect, near, distance + 4.0 * radius)
        .map_err(|e| DmcError::Render(format!("camera: {e}")))?;
    let p = pixel_projection(projection * view, opts.width, opts.height);

    // Lights: a key light from the camera side and above, a grazing side light for uneven
    // lighting.
    let up_dir = view.inverse().transform_vector3(DVec3::Y);
    let key = -(dir + 0.35 * up_dir).normalize();
    let mut lights = vec![Light::Directional {
        direction: key.as_vec3(),
        color: Vec3::splat(0.75),
    }];
    if opts.degrade.uneven > 0.0 {
        let side = view.inverse().transform_vector3(DVec3::X);
        let pos = side * (extent * 1.2) + dir * (extent * 0.25);
        lights.push(Light::Point {
            position: pos.as_vec3(),
            color: Vec3::splat((1.6 * opts.degrade.uneven) as f32),
            attenuation: [0.0, 0.0, (1.0 / (extent * extent)) as f32],
        });
    }
    let surface_material = Material {
        color: Vec3::splat(LIGHT),
        ka: 0.35,
        kd: 0.75,
        ks: 0.05,
        shininess: 8.0,
        ..Material::default()
    };
    let scene = Scene {
        width: sw,
        height: sh,
        background: [0.03, 0.03, 0.03, 1.0],
        camera: Camera {
            view,
            projection,
            parallel: false,
        },
        ambient: Vec3::splat(0.45),
        lights,
        materials: vec![
            Material {
                texture: Some(0),
                ..surface_material.clone()
            },
            surface_material,
        ],
        textures: vec![texture],
        objects: vec![
            Object {
                name: "dmc patch".into(),
                mesh: patch,
                transform: DMat4::IDENTITY,
                shading: ShadingMode::Phong,
            },
            Object {
                name: "part".into(),
                mesh: backing,
                transform: backing_transform,
                shading: ShadingMode::Phong,
            },
        ],
        cull_backfaces: false,
    };
    scene
        .validate()
        .map_err(|e| DmcError::Render(e.to_string()))?;

    // Ground truth.
    let mut centres = Vec::with_capacity(modules.rows * modules.cols);
    let mut visible = Vec::with_capacity(modules.rows * modules.cols);
    for r in 0..modules.rows {
        for c in 0..modules.cols {
            let (s, t) = grid.st(r as f64, c as f64);
            let x = surface.point(s, t);
            let u = project(&p, x).unwrap_or(DVec2::splat(f64::NAN));
            let faces = surface.normal(s, t).dot(eye - x) > 0.0;
            let inside = u.x >= 0.0
                && u.y >= 0.0
                && u.x <= f64::from(opts.width)
                && u.y <= f64::from(opts.height);
            centres.push(u);
            visible.push(faces && inside);
        }
    }
    let c0 = project(
        &p,
        grid.centre(
            &surface,
            -0.5 + modules.rows as f64 / 2.0,
            -0.5 + modules.cols as f64 / 2.0,
        ),
    );
    let c1 = project(
        &p,
        grid.centre(
            &surface,
            -0.5 + modules.rows as f64 / 2.0,
            0.5 + modules.cols as f64 / 2.0,
        ),
    );
    let pitch_px = match (c0, c1) {
        (Some(a), Some(b)) => (a - b).length(),
        _ => f64::NAN,
    };
    Ok(Marked {
        scene,
        truth: Truth {
            text: opts.text.clone(),
            surface,
            radius: surface.radius(),
            symbol_size: opts.symbol_size,
            p,
            modules,
            centres,
            visible,
            pitch_px,
        },
        width: opts.width,
        height: opts.height,
        supersample: opts.supersample,
        degrade: opts.degrade,
        seed: opts.seed,
    })
}

/// The 3x4 matrix from world points to continuous pixel coordinates of a `w x h` image for
/// the 4x4 world-to-clip matrix `m`.
#[must_use]
pub fn pixel_projection(m: DMat4, w: u32, h: u32) -> Matrix34 {
    let (hw, hh) = (f64::from(w) / 2.0, f64::from(h) / 2.0);
    let row = |i: usize| m.row(i);
    let (x, y, w4) = (row(0), row(1), row(3));
    let r0 = x * hw + w4 * hw;
    let r1 = y * hh + w4 * hh;
    [r0.to_array(), r1.to_array(), w4.to_array()]
}

/// Straight-line width of an arc of length `len` centred on the symbol.
fn chord(surface: &Surface, len: f64) -> f64 {
    match surface.radius() {
        Some(r) => 2.0 * r * (len / (2.0 * r)).min(std::f64::consts::FRAC_PI_2).sin(),
        None => len,
    }
}

/// The textured patch: a grid over `[-half_s, half_s] x [-half_t, half_t]` in surface
/// coordinates, fine enough that the facets' sagitta `h^2 / 8R` stays below `R / 2000` and at
/// least two cells per module.
fn patch_mesh(surface: &Surface, half_s: f64, half_t: f64, pitch: f64) -> Mesh {
    let cell = surface
        .radius()
        .map_or(pitch / 2.0, |r| (pitch / 2.0).min(r * 0.06));
    let ns = ((2.0 * half_s / cell).ceil() as usize).clamp(2, 600);
    let nt = ((2.0 * half_t / cell).ceil() as usize).clamp(2, 600);
    let mut mesh = Mesh::default();
    for j in 0..=nt {
        for i in 0..=ns {
            let (fu, fv) = (i as f64 / ns as f64, j as f64 / nt as f64);
            let (s, t) = (-half_s + 2.0 * half_s * fu, half_t - 2.0 * half_t * fv);
            mesh.positions.push(surface.point(s, t).as_vec3());
            mesh.normals.push(surface.normal(s, t).as_vec3());
            mesh.uvs.push(Vec2::new(fu as f32, fv as f32));
        }
    }
    let idx = |i: usize, j: usize| (j * (ns + 1) + i) as u32;
    for j in 0..nt {
        for i in 0..ns {
            // Counter-clockwise seen from outside (+z): s right, t up, v down.
            let (a, b, c, d) = (idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j), idx(i, j));
            mesh.triangles.push([a, b, c]);
            mesh.triangles.push([a, c, d]);
            mesh.materials.extend([0, 0]);
        }
    }
    mesh
}

/// The rest of the part, 1/500 of the radius (or symbol size) below the patch.
fn backing_mesh(
    surface: &Surface,
    symbol_size: f64,
    half_s: f64,
    half_t: f64,
) -> Result<(Mesh, DMat4), DmcError> {
    let render = |e: crate::mesh::MeshError| DmcError::Render(e.to_string());
    let (mut mesh, transform) = match *surface {
        Surface::Sphere { radius } => (
            sphere(DVec3::new(0.0, 0.0, -radius), radius * 0.998, 96, 192).map_err(render)?,
            DMat4::IDENTITY,
        ),
        Surface::Cylinder { radius, axis } => {
            let length = (4.0 * half_s.max(half_t)).max(3.0 * radius);
            let m = cylinder(DVec3::ZERO, radius * 0.998, length, 2, 192).map_err(render)?;
            let place = DMat4::from_translation(DVec3::new(0.0, 0.0, -radius));
            let turn = match axis {
                CylinderAxis::AlongColumns => DMat4::IDENTITY,
                CylinderAxis::AlongRows => DMat4::from_rotation_z(std::f64::consts::FRAC_PI_2),
            };
            (m, place * turn)
        }
        Surface::Plane => {
            let (a, b) = (3.0 * half_s, 3.0 * half_t);
            let z = -symbol_size * 0.002;
            let mut m = Mesh::default();
            for (x, y) in [(-a, -b), (a, -b), (a, b), (-a, b)] {
                m.positions.push(DVec3::new(x, y, z).as_vec3());
                m.normals.push(Vec3::Z);
                m.uvs.push(Vec2::ZERO);
            }
            m.triangles = vec![[0, 1, 2], [0, 2, 3]];
            m.materials = vec![0, 0];
            (m, DMat4::IDENTITY)
        }
    };
    mesh.materials.iter_mut().for_each(|m| *m = 1);
    Ok((mesh, transform))
}

/// The symbol's texture over the patch: light surface, dark modules (squares or dots of 0.8
/// module diameter, 4x4 supersampled per texel), scratches as light lines 0.15 module wide.
fn symbol_texture(
    modules: &ModuleMatrix,
    opts: &GenerateOptions,
    half_s: f64,
    half_t: f64,
    rng: &mut SplitMix64,
) -> Texture {
    let pitch = opts.symbol_size / modules.cols as f64;
    let w = ((2.0 * half_s / pitch) * TEXELS_PER_MODULE as f64).round() as usize;
    let h = ((2.0 * half_t / pitch) * TEXELS_PER_MODULE as f64).round() as usize;
    let dark = LIGHT - (LIGHT - DARK) * opts.degrade.contrast as f32;
    // Scratches: segments across the symbol, in module units from the symbol's top-left.
    let scratches: Vec<(DVec2, DVec2)> = (0..opts.degrade.scratches)
        .map(|_| {
            let (cols, rows) = (modules.cols as f64, modules.rows as f64);
            let a = DVec2::new(rng.next_f64() * cols, rng.next_f64() * rows);
            let ang = rng.next_f64() * std::f64::consts::PI;
            let len = (0.4 + 0.6 * rng.next_f64()) * cols;
            let d = DVec2::new(ang.cos(), ang.sin()) * (len / 2.0);
            (a - d, a + d)
        })
        .collect();
    let scratch_at = |q: DVec2| {
        scratches.iter().any(|(a, b)| {
            let ab = *b - *a;
            let k = ((q - *a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            (*a + ab * k - q).length() < 0.075
        })
    };
    let mut texels = Vec::with_capacity(w * h);
    for j in 0..h {
        for i in 0..w {
            let mut cover = 0.0f32;
            for sj in 0..4 {
                for si in 0..4 {
                    // Module coordinates (column, row) from the symbol's top-left corner.
                    let x = (i as f64 + (si as f64 + 0.5) / 4.0) / TEXELS_PER_MODULE as f64
                        - MARGIN_MODULES;
                    let y = (j as f64 + (sj as f64 + 0.5) / 4.0) / TEXELS_PER_MODULE as f64
                        - MARGIN_MODULES;
                    let (c, r) = (x.floor(), y.floor());
                    let on = modules.get(r as isize, c as isize)
                        && match opts.style {
                            Style::Square => true,
                            Style::Dot => (x - c - 0.5).hypot(y - r - 0.5) < 0.4,
                        }
                        && !scratch_at(DVec2::new(x, y));
                    if on {
                        cover += 1.0 / 16.0;
                    }
                }
            }
            let v = LIGHT + (dark - LIGHT) * cover;
            // The texture replaces the material colour, which is LIGHT on the bare part.
            texels.push([v, v, v, 1.0]);
        }
    }
    Texture {
        width: w as u32,
        height: h as u32,
        texels,
    }
}

impl Marked {
    /// The test image from a framebuffer of this scene (module docs: box filter, luma, blur,
    /// noise, rounding).
    ///
    /// # Errors
    /// The framebuffer is not the scene's size.
    pub fn image(&self, fb: &Framebuffer) -> Result<GreyImage, DmcError> {
        let k = self.supersample as usize;
        let (w, h) = (self.width as usize, self.height as usize);
        if fb.width as usize != w * k
            || fb.height as usize != h * k
            || fb.color.len() != w * h * k * k
        {
            return Err(DmcError::Render(format!(
                "framebuffer is {}x{}, the scene is {}x{}",
                fb.width,
                fb.height,
                w * k,
                h * k
            )));
        }
        let luma = |c: [f32; 4]| {
            (0.299 * c[0].clamp(0.0, 1.0)
                + 0.587 * c[1].clamp(0.0, 1.0)
                + 0.114 * c[2].clamp(0.0, 1.0))
                * 255.0
        };
        let mut img = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut sum = 0.0;
                for sy in 0..k {
                    for sx in 0..k {
                        sum += luma(fb.color[(y * k + sy) * w * k + x * k + sx]);
                    }
                }
                img[y * w + x] = sum / (k * k) as f32;
            }
        }
        if self.degrade.blur > 0.0 {
            img = gaussian_blur(&img, w, h, self.degrade.blur);
        }
        let mut rng = SplitMix64::new(self.seed ^ 0x006e_6f69_7365);
        let noise = self.degrade.noise;
        let pixels = img
            .iter()
            .map(|&v| {
                let n = if noise > 0.0 {
                    // Box-Muller: sqrt(-2 ln u1) cos(2 pi u2), u1 in (0, 1].
                    let u1 = 1.0 - rng.next_f64();
                    let u2 = rng.next_f64();
                    noise * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
                } else {
                    0.0
                };
                (f64::from(v) + n).round().clamp(0.0, 255.0) as u8
            })
            .collect();
        Ok(GreyImage {
            width: self.width,
            height: self.height,
            pixels,
        })
    }
}

/// Separable Gaussian blur with reflect-101 borders, radius `ceil(3 sigma)`.
fn gaussian_blur(img: &[f32], w: usize, h: usize, sigma: f64) -> Vec<f32> {
    let r = (3.0 * sigma).ceil() as isize;
    let weights: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let total: f32 = weights.iter().sum();
    let reflect = |i: isize, n: usize| {
        let n = n as isize;
        if n == 1 {
            return 0;
        }
        let period = 2 * (n - 1);
        let m = i.rem_euclid(period);
        (if m < n { m } else { period - m }) as usize
    };
    let pass = |src: &[f32], horizontal: bool| {
        let mut out = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 0.0;
                for (k, wt) in weights.iter().enumerate() {
                    let o = k as isize - r;
                    let (sx, sy) = if horizontal {
                        (reflect(x as isize + o, w), y)
                    } else {
                        (x, reflect(y as isize + o, h))
                    };
                    acc += wt * src[sy * w + sx];
                }
                out[y * w + x] = acc / total;
            }
        }
        out
    };
    pass(&pass(img, true), false)
}

/// Marks, renders with the CPU z-buffer and returns the image with its ground truth.
///
/// # Errors
/// Those of [`mark`] and of the renderer.
pub fn generate(opts: &GenerateOptions) -> Result<(GreyImage, Truth), DmcError> {
    let marked = mark(opts)?;
    let fb = crate::zbuffer::render(&marked.scene).map_err(|e| DmcError::Render(e.to_string()))?;
    let img = marked.image(&fb)?;
    Ok((img, marked.truth))
}
