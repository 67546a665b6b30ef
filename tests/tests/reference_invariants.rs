//! Invariants of the reference scenes that hold independently of the stored images (issue 19
//! item 7): a golden EXR says that something changed, these say what is right.
//!
//! Two kinds, both checked against the renders of every (renderer, backend) pair: the z-buffer
//! and the ray tracer (primary hits: `id`, `prim`, `Z` do not depend on the ray tracer's
//! options), each on the GPU (lavapipe, validation on) and on the CPU.
//!
//! 1. [`KNOWN`], one table: pixels whose object and depth are derived by hand from the scene
//!    files, through a ray cast by [`HandCamera`] (the pixel-centre convention of
//!    docs/reference.md written out, not `imsynth_kernel::projection`) meeting an analytic plane
//!    or sphere. Pairs of pixels on both sides of a silhouette edge pin the image to the
//!    pixel, so a projection shifted by one pixel fails even though the renderers, the
//!    references and the ray oracle below would all move together.
//! 2. [`RayOracle`], every pixel of every scene: a ray from the near plane to the far plane
//!    through the pixel centre (the scene's camera matrices inverted), met with each triangle of
//!    the scene's flattened triangle list by a Möller-Trumbore test in f64 written here (the
//!    renderers' rasterizer, clipper, fill rule, snapping, guard band and BVH all play no part).
//!    Where the four rays `DELTA` pixels to the left, right, above and below meet the same
//!    object (triangle), the render must show that object (triangle) at the pixel, with the
//!    ray's view-space depth; so each object's pixel count lies between the count of its
//!    robust pixels and that count plus the undecided pixels next to it. Only pixels whose
//!    centre lies within `DELTA` of an edge are left undecided (the renderers snap vertices to
//!    1/256 pixel; the tie rule there is checked by tests/tests/oracles_fill_rule.rs).

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, DVec4};
use imsynth_kernel::framebuffer::Framebuffer;
use imsynth_kernel::raytrace::TraceOptions;
use imsynth_kernel::scene::Scene;
use imsynth_scene::reference::{load_index, ReferenceScene};
use imsynth_scene::render::{Backend, Renderer, Renderers};
use imsynth_tests::{assert_no_validation_messages, gpu_context};

fn reference_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reference")
}

/// Offset of the four neighbour rays, in pixels: above the renderers' 1/256-pixel vertex snap
/// (and the f32 deformation of the GPU path), below any feature of the scenes.
const DELTA: f64 = 0.02;

/// Relative depth tolerance (the renderers interpolate depth in f32).
const DEPTH_TOLERANCE: f64 = 1e-4;

// ---------------------------------------------------------------------------------------------
// 1. Known pixels, derived by hand.

/// A camera as the scene file states it, turned into a pixel ray by hand: image x to the
/// right, y down, pixel (x, y) centred at (x + 0.5, y + 0.5), square pixels.
#[derive(Clone, Copy, Debug)]
enum HandCamera {
    /// `look_at` with `fov_deg` (the vertical field of view).
    Perspective {
        eye: [f64; 3],
        target: [f64; 3],
        fov_deg: f64,
    },
    /// A parallel view along `forward` with the image centre on the line through `eye`, image
    /// right `right` and up `up`, `half_height` world units from the centre to the top row's
    /// edge.
    Parallel {
        eye: [f64; 3],
        forward: [f64; 3],
        right: [f64; 3],
        up: [f64; 3],
        half_height: f64,
    },
}

impl HandCamera {
    /// The ray through pixel `(x, y)` of a `w x h` image: origin and a direction whose
    /// component along the viewing axis is 1, so that the ray parameter is the view-space
    /// depth.
    fn ray(self, x: u32, y: u32, w: u32, h: u32) -> (DVec3, DVec3) {
        let aspect = f64::from(w) / f64::from(h);
        // NDC of the pixel centre, y up here.
        let nx = (f64::from(x) + 0.5) * 2.0 / f64::from(w) - 1.0;
        let ny = 1.0 - (f64::from(y) + 0.5) * 2.0 / f64::from(h);
        match self {
            Self::Perspective {
                eye,
                target,
                fov_deg,
            } => {
                let eye = DVec3::from(eye);
                let forward = (DVec3::from(target) - eye).normalize();
                let right = forward.cross(DVec3::Y).normalize();
                let up = right.cross(forward);
                let t = (fov_deg.to_radians() / 2.0).tan();
                (eye, forward + right * (nx * t * aspect) + up * (ny * t))
            }
            Self::Parallel {
                eye,
                forward,
                right,
                up,
                half_height,
            } => {
                let origin = DVec3::from(eye)
                    + DVec3::from(right) * (nx * half_height * aspect)
                    + DVec3::from(up) * (ny * half_height);
                (origin, DVec3::from(forward))
            }
        }
    }
}

/// What the ray of a known pixel meets first.
#[derive(Clone, Copy, Debug)]
enum Surface {
    /// Nothing: background (`id` 0, infinite depth).
    Background,
    /// The plane `n . p = d`.
    Plane { n: [f64; 3], d: f64 },
    /// A sphere; a tessellated one lies inside it, within `tolerance` of it along the ray.
    Sphere { center: [f64; 3], radius: f64 },
}

impl Surface {
    /// The ray parameter (the depth) of the first intersection.
    fn depth(self, origin: DVec3, dir: DVec3) -> f64 {
        match self {
            Self::Background => f64::INFINITY,
            Self::Plane { n, d } => {
                let n = DVec3::from(n);
                (d - n.dot(origin)) / n.dot(dir)
            }
            Self::Sphere { center, radius } => {
                let oc = origin - DVec3::from(center);
                let (a, b, c) = (dir.dot(dir), oc.dot(dir), oc.dot(oc) - radius * radius);
                (-b - (b * b - a * c).sqrt()) / a
            }
        }
    }
}

/// One known pixel: `scene`'s pixel `(x, y)` shows object `id` (0: background) with the depth
/// at which the hand ray meets `surface`, within `tolerance`.
struct Known {
    scene: &'static str,
    camera: HandCamera,
    x: u32,
    y: u32,
    id: u32,
    surface: Surface,
    tolerance: f64,
}

/// The still life of the parallel views (ortho_*, isometric, ..., cavalier, cabinet): the
/// camera 10 from the target, `half_height` 2.6 for 120 rows, so 120 / 5.2 = 23.077 pixels
/// per unit; image centre between pixels 79/80 and rows 59/60. The block (id 1) is the cube
/// of side 1.6 about the origin, the ball (id 2) the sphere of radius 0.5 about (0, 1.3, 0).
fn still_life(forward: [f64; 3], right: [f64; 3], up: [f64; 3]) -> HandCamera {
    let f = DVec3::from(forward);
    HandCamera::Parallel {
        eye: (-f * 10.0).into(),
        forward,
        right,
        up,
        half_height: 2.6,
    }
}

const FRONT: [[f64; 3]; 3] = [[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
// Top: looking down -y, image right +x, image up -z (projection::OrthoView::Top).
const TOP: [[f64; 3]; 3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
// Side: looking down -x, image right -z, image up +y (projection::OrthoView::Side).
const SIDE: [[f64; 3]; 3] = [[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]];

/// The table of known pixels.
fn known() -> Vec<Known> {
    let front = still_life(FRONT[0], FRONT[1], FRONT[2]);
    let top = still_life(TOP[0], TOP[1], TOP[2]);
    let side = still_life(SIDE[0], SIDE[1], SIDE[2]);
    let block_face = |n: [f64; 3]| Surface::Plane { n, d: 0.8 };
    let ball = Surface::Sphere {
        center: [0.0, 1.3, 0.0],
        radius: 0.5,
    };
    let lab = HandCamera::Perspective {
        eye: [0.0, 4.0, 9.0],
        target: [0.0, 0.4, 0.0],
        fov_deg: 40.0,
    };
    let mirror = HandCamera::Perspective {
        eye: [0.0, 2.2, 6.0],
        target: [0.0, 0.5, 0.0],
        fov_deg: 45.0,
    };
    let floor = Surface::Plane {
        n: [0.0, 1.0, 0.0],
        d: 0.0,
    };
    let k = |scene, camera, x, y, id, surface, tolerance| Known {
        scene,
        camera,
        x,
        y,
        id,
        surface,
        tolerance,
    };
    vec![
        // Front: the block's face z = 0.8 at the centre (depth 10 - 0.8); its left edge
        // x = -0.8 falls at column 80 - 0.8 * 23.077 = 61.54: column 61 (centre 61.5) is
        // background, 62 is the block (row 60 is clear of the cone at x < -1.1).
        k(
            "ortho_front",
            front,
            80,
            60,
            1,
            block_face([0.0, 0.0, 1.0]),
            1e-5,
        ),
        k("ortho_front", front, 61, 60, 0, Surface::Background, 0.0),
        k(
            "ortho_front",
            front,
            62,
            60,
            1,
            block_face([0.0, 0.0, 1.0]),
            1e-5,
        ),
        // The ball's front about (0, 1.3, 0.5): row 60 - 1.3 * 23.077 = 30.0. Its tessellation
        // (17 x 32 points) lies inside the sphere by at most r (1 - cos(pi/32) cos(pi/16)).
        k("ortho_front", front, 80, 30, 2, ball, 0.015),
        // Top: the ball's pole (0, 1.8, 0) over the centre; the block's top y = 0.8 at
        // column 93 (x = 0.585, outside the ball's radius 0.5).
        k("ortho_top", top, 80, 60, 2, ball, 0.015),
        k(
            "ortho_top",
            top,
            93,
            60,
            1,
            block_face([0.0, 1.0, 0.0]),
            1e-5,
        ),
        // Side: the block's face x = 0.8 at the centre; its bottom y = -0.8 falls at row
        // 60 + 0.8 * 23.077 = 78.46: row 78 (centre 78.5) is background, 77 the block (the
        // cone, z in [0.4, 1.4], and the post, z in [-1.1, -0.5], are off column 80).
        k(
            "ortho_side",
            side,
            80,
            60,
            1,
            block_face([1.0, 0.0, 0.0]),
            1e-5,
        ),
        k(
            "ortho_side",
            side,
            80,
            77,
            1,
            block_face([1.0, 0.0, 0.0]),
            1e-5,
        ),
        k("ortho_side", side, 80, 78, 0, Surface::Background, 0.0),
        // Perspective lab: the ground's top y = 0 (id 1) in front of the torus at the bottom
        // of the image, and the top rows above everything (background).
        // Row 100 meets it at z = 3.41; row 110 would meet y = 0 at z = 4.03, past the slab's
        // front face z = 4, which it meets instead.
        k("perspective_lab", lab, 80, 100, 1, floor, 1e-4),
        k(
            "perspective_lab",
            lab,
            80,
            110,
            1,
            Surface::Plane {
                n: [0.0, 0.0, 1.0],
                d: 4.0,
            },
            1e-4,
        ),
        k("perspective_lab", lab, 80, 2, 0, Surface::Background, 0.0),
        // Ray-traced mirror scene: the floor's top y = 0 (id 1) at the bottom centre.
        k("raytrace_mirror", mirror, 80, 115, 1, floor, 1e-4),
    ]
}

// ---------------------------------------------------------------------------------------------
// 2. The ray oracle.

/// A triangle of the scene's flattened list in world space, with its object.
struct Tri {
    p: [DVec3; 3],
    object: usize,
}

/// An object's triangles (a range of the flattened list) and a sphere around them.
struct Bounds {
    center: DVec3,
    radius: f64,
    tris: std::ops::Range<usize>,
}

/// What a ray meets first.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sample {
    /// Object index + 1, 0 for none.
    id: u32,
    /// Triangle index + 1 in the flattened list, 0 for none.
    prim: u32,
    /// View-space depth, `+inf` for none.
    depth: f64,
    /// The object of another triangle within the depth tolerance behind the first (a
    /// self-intersecting deformed surface, say): which one a renderer keeps is undecided.
    tie: Option<u32>,
}

const NONE: Sample = Sample {
    id: 0,
    prim: 0,
    depth: f64::INFINITY,
    tie: None,
};

struct RayOracle {
    tris: Vec<Tri>,
    bounds: Vec<Bounds>,
    cull: bool,
    world_from_clip: DMat4,
    view: DMat4,
    width: u32,
    height: u32,
}

impl RayOracle {
    fn new(scene: &Scene) -> Self {
        let mut tris = Vec::new();
        let mut bounds = Vec::new();
        for (object, o) in scene.objects.iter().enumerate() {
            let start = tris.len();
            let world: Vec<DVec3> = o
                .mesh
                .positions
                .iter()
                .map(|p| o.transform.transform_point3(p.as_dvec3()))
                .collect();
            tris.extend(o.mesh.triangles.iter().map(|t| Tri {
                p: t.map(|i| world[i as usize]),
                object,
            }));
            let center = world.iter().sum::<DVec3>() / world.len().max(1) as f64;
            let radius = world.iter().map(|p| p.distance(center)).fold(0.0, f64::max);
            bounds.push(Bounds {
                center,
                radius: radius * (1.0 + 1e-9) + 1e-9,
                tris: start..tris.len(),
            });
        }
        let camera = &scene.camera;
        Self {
            tris,
            bounds,
            cull: scene.cull_backfaces,
            world_from_clip: (camera.projection * camera.view).inverse(),
            view: camera.view,
            width: scene.width,
            height: scene.height,
        }
    }

    fn unproject(&self, nx: f64, ny: f64, z: f64) -> DVec3 {
        let p = self.world_from_clip * DVec4::new(nx, ny, z, 1.0);
        p.truncate() / p.w
    }

    /// The first triangle met by the ray through image point `(px, py)` (pixels, y down) from
    /// the near plane to the far plane; ties in distance go to the lower triangle index.
    fn cast(&self, px: f64, py: f64) -> Sample {
        let nx = px * 2.0 / f64::from(self.width) - 1.0;
        let ny = py * 2.0 / f64::from(self.height) - 1.0;
        let origin = self.unproject(nx, ny, 0.0);
        let dir = self.unproject(nx, ny, 1.0) - origin;
        // The nearest hit and the nearest of the other triangles.
        let mut best: Option<(f64, usize)> = None;
        let mut second: Option<(f64, usize)> = None;
        for b in &self.bounds {
            // Skip objects whose bounding sphere the segment misses.
            let t = ((b.center - origin).dot(dir) / dir.dot(dir)).clamp(0.0, 1.0);
            if (origin + dir * t).distance(b.center) > b.radius {
                continue;
            }
            for i in b.tris.clone() {
                let Some(t) = self.intersect(&self.tris[i], origin, dir) else {
                    continue;
                };
                match best {
                    Some((bt, _)) if t >= bt => {
                        if second.is_none_or(|(st, _)| t < st) {
                            second = Some((t, i));
                        }
                    }
                    _ => {
                        second = best;
                        best = Some((t, i));
                    }
                }
            }
        }
        let depth = |t: f64| -self.view.transform_point3(origin + dir * t).z;
        best.map_or(NONE, |(t, i)| {
            let d = depth(t);
            Sample {
                id: self.tris[i].object as u32 + 1,
                prim: i as u32 + 1,
                depth: d,
                tie: second
                    .filter(|&(st, _)| depth(st) - d <= DEPTH_TOLERANCE * d.max(1.0))
                    .map(|(_, j)| self.tris[j].object as u32 + 1),
            }
        })
    }

    /// Möller-Trumbore: the parameter in (0, 1] at which the segment `origin + t dir` meets
    /// `tri` (a back face, counter-clockwise seen from behind, skipped when culling).
    fn intersect(&self, tri: &Tri, origin: DVec3, dir: DVec3) -> Option<f64> {
        let [a, b, c] = tri.p;
        let (e1, e2) = (b - a, c - a);
        let p = dir.cross(e2);
        let det = e1.dot(p);
        // det = -dir . ((b - a) x (c - a)): positive for a front face.
        if det == 0.0 || (self.cull && det < 0.0) {
            return None;
        }
        let inv = 1.0 / det;
        let s = origin - a;
        let u = s.dot(p) * inv;
        let q = s.cross(e1);
        let v = dir.dot(q) * inv;
        let t = e2.dot(q) * inv;
        (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0 && t <= 1.0).then_some(t)
    }
}

/// Per pixel: the centre's sample, and whether the neighbour rays agree on the object and on
/// the triangle.
struct Expected {
    centre: Vec<Sample>,
    same_object: Vec<bool>,
    same_triangle: Vec<bool>,
}

fn expected(oracle: &RayOracle) -> Expected {
    let n = oracle.width as usize * oracle.height as usize;
    let mut e = Expected {
        centre: Vec::with_capacity(n),
        same_object: Vec::with_capacity(n),
        same_triangle: Vec::with_capacity(n),
    };
    for y in 0..oracle.height {
        for x in 0..oracle.width {
            let (cx, cy) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let c = oracle.cast(cx, cy);
            let around = [(-DELTA, 0.0), (DELTA, 0.0), (0.0, -DELTA), (0.0, DELTA)]
                .map(|(dx, dy)| oracle.cast(cx + dx, cy + dy));
            e.centre.push(c);
            // A tie is decided only when both triangles belong to the same object.
            e.same_object
                .push(around.iter().all(|s| s.id == c.id) && c.tie.is_none_or(|id| id == c.id));
            e.same_triangle
                .push(around.iter().all(|s| s.prim == c.prim) && c.tie.is_none());
        }
    }
    e
}

/// The invariants `fb` breaks (empty: none), one line each.
fn broken(name: &str, fb: &Framebuffer, scene: &Scene, e: &Expected) -> Vec<String> {
    let mut out = Vec::new();
    if (fb.width, fb.height) != (scene.width, scene.height) {
        return vec![format!("{name}: {}x{} image", fb.width, fb.height)];
    }
    let w = fb.width as usize;
    let at = |i: usize| (i % w, i / w);
    let (mut ids, mut prims, mut depths) = (Vec::new(), Vec::new(), Vec::new());
    for (i, c) in e.centre.iter().enumerate() {
        if e.same_object[i] && fb.id[i] != c.id {
            ids.push(format!("{:?} id {} != {}", at(i), fb.id[i], c.id));
        }
        if e.same_triangle[i] {
            if fb.prim[i] != c.prim {
                prims.push(format!("{:?} prim {} != {}", at(i), fb.prim[i], c.prim));
            }
            let z = f64::from(fb.depth[i]);
            let ok = if c.prim == 0 {
                z == f64::INFINITY
            } else {
                (z - c.depth).abs() <= DEPTH_TOLERANCE * c.depth.max(1.0)
            };
            if !ok {
                depths.push(format!("{:?} Z {z} != {}", at(i), c.depth));
            }
        }
    }
    for (what, list) in [("id", ids), ("prim", prims), ("Z", depths)] {
        if !list.is_empty() {
            out.push(format!(
                "{name}: {} pixels with the wrong {what}, first {}",
                list.len(),
                list[..list.len().min(4)].join("; ")
            ));
        }
    }
    // Pixel counts per object: between the robust pixels of the object and those plus the
    // undecided pixels.
    for id in 0..=scene.objects.len() as u32 {
        let robust = (0..fb.len())
            .filter(|&i| e.same_object[i] && e.centre[i].id == id)
            .count();
        let undecided = (0..fb.len()).filter(|&i| !e.same_object[i]).count();
        let rendered = fb.id.iter().filter(|&&v| v == id).count();
        if rendered < robust || rendered > robust + undecided {
            out.push(format!(
                "{name}: object id {id} covers {rendered} pixels, expected {robust} ..= {}",
                robust + undecided
            ));
        }
    }
    out
}

/// The renders of `r` by both renderers on `backend`, each with the scene it shows: the
/// scene at its frame deformed on that backend (the GPU's f32 deformation read back), which
/// the GPU z-buffer deforms in its own batch.
fn renders(
    renderers: &Renderers<'_>,
    r: &ReferenceScene,
    backend: Backend,
) -> (Scene, Vec<(String, Framebuffer)>) {
    let loaded = imsynth_scene::format::load_scene(&r.scene, &Default::default()).unwrap();
    let scene = renderers
        .frame_scene(&loaded.scene, &loaded.animation, r.frame, backend)
        .unwrap()
        .into_owned();
    let primary = TraceOptions {
        max_depth: 0,
        shadows: false,
        ..TraceOptions::default()
    };
    let mut out = Vec::new();
    for renderer in [Renderer::Zbuffer, Renderer::Raytrace] {
        let fb = if renderer == Renderer::Zbuffer && backend == Backend::Gpu {
            renderers
                .sequence(&loaded.scene, &loaded.animation)
                .render(r.frame, renderer, backend, &primary)
        } else {
            renderers.render(&scene, renderer, backend, &primary)
        }
        .unwrap_or_else(|e| panic!("{}: {e}", r.name));
        let label = format!("{} ({} on {})", r.name, renderer.name(), backend.name());
        out.push((label, fb));
    }
    (scene, out)
}

/// The known pixels `fb` (of a scene in `table`) gets wrong, one line each.
fn known_broken(label: &str, fb: &Framebuffer, known: &[&Known]) -> Vec<String> {
    let mut out = Vec::new();
    for k in known {
        let i = (k.y * fb.width + k.x) as usize;
        let (origin, dir) = k.camera.ray(k.x, k.y, fb.width, fb.height);
        let depth = k.surface.depth(origin, dir);
        let z = f64::from(fb.depth[i]);
        let depth_ok = if depth.is_infinite() {
            z == depth
        } else {
            // A tessellated sphere lies inside the true one: deeper, not nearer.
            let (lo, hi) = match k.surface {
                Surface::Sphere { .. } => (depth - 1e-5, depth + k.tolerance),
                _ => (depth - k.tolerance, depth + k.tolerance),
            };
            (lo..=hi).contains(&z)
        };
        if fb.id[i] != k.id || !depth_ok {
            out.push(format!(
                "{label}: pixel ({}, {}) has id {} depth {z}, by hand id {} depth {depth}",
                k.x, k.y, fb.id[i], k.id
            ));
        }
    }
    out
}

#[test]
fn reference_scenes_keep_their_geometric_invariants_in_every_renderer() {
    let ctx = gpu_context();
    let renderers = Renderers::new(Some(&ctx));
    let table = known();
    let all = load_index(&reference_dir()).unwrap();
    assert_eq!(all.len(), 18, "the reference set has 18 scenes");
    for k in &table {
        assert!(
            all.iter().any(|r| r.name == k.scene),
            "known pixel of unknown scene {}",
            k.scene
        );
    }
    let mut failures = Vec::new();
    for r in &all {
        let known: Vec<&Known> = table.iter().filter(|k| k.scene == r.name).collect();
        // The oracle of the scene last rendered (the same on both backends unless deformed).
        let mut last: Option<(Scene, Expected)> = None;
        for backend in [Backend::Gpu, Backend::Cpu] {
            let (scene, fbs) = renders(&renderers, r, backend);
            if last.as_ref().is_none_or(|(s, _)| *s != scene) {
                let e = expected(&RayOracle::new(&scene));
                last = Some((scene, e));
            }
            let (scene, e) = last.as_ref().unwrap();
            let decided = e.same_object.iter().filter(|&&b| b).count();
            assert!(
                decided * 100 >= 95 * e.centre.len(),
                "{}: only {decided} of {} pixels decided",
                r.name,
                e.centre.len()
            );
            // The ray oracle agrees with the hand derivation at the known pixels.
            for k in &known {
                let c = e.centre[(k.y * scene.width + k.x) as usize];
                assert_eq!(
                    c.id, k.id,
                    "{}: the ray oracle at ({}, {})",
                    r.name, k.x, k.y
                );
            }
            for (label, fb) in fbs {
                failures.extend(broken(&label, &fb, scene, e));
                failures.extend(known_broken(&label, &fb, &known));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_no_validation_messages(&ctx);
}
