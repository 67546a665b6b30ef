//! The scene file format as serde structs (every table `deny_unknown_fields`). Optional fields
//! are `Option`s: their defaults and the checks of which fields go with which `kind` live in
//! the converters (`camera`, `lights`, `materials`, `objects`), next to the code that uses them.
//! Angles are in degrees, and their field names end in `_deg`.

use serde::Deserialize;

use super::fixed;

pub use super::deform::{AnimationSection, DeformEntry, ExtensionName, TimeFunctionEntry};

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[image]`.
    pub image: Option<ImageSection>,
    /// `[camera]`.
    pub camera: CameraSection,
    /// Ambient intensity Ia.
    #[serde(default, deserialize_with = "fixed::option")]
    pub ambient: Option<[f64; 3]>,
    /// Drop back faces.
    pub cull_backfaces: Option<bool>,
    /// `[[lights]]`.
    #[serde(default)]
    pub lights: Vec<LightEntry>,
    /// `[[materials]]`.
    #[serde(default)]
    pub materials: Vec<MaterialEntry>,
    /// `[[objects]]`.
    #[serde(default)]
    pub objects: Vec<ObjectEntry>,
    /// `[animation]`: the master clock.
    pub animation: Option<AnimationSection>,
    /// `[[functions]]`: time functions the deformations' numbers may name.
    #[serde(default)]
    pub functions: Vec<TimeFunctionEntry>,
}

/// `[image]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageSection {
    /// Width in pixels.
    pub width: Option<u32>,
    /// Height in pixels.
    pub height: Option<u32>,
    /// Linear RGB or RGBA.
    pub background: Option<Vec<f64>>,
}

/// `[camera]`: one placement table and the projection's flat parameters.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    /// Look-at placement.
    pub look_at: Option<LookAt>,
    /// The course's observer placement.
    pub observer: Option<Observer>,
    /// PHIGS view (placement and projection).
    pub phigs: Option<Phigs>,
    /// Projection kind.
    pub projection: Option<ProjectionKind>,
    /// Perspective: vertical field of view.
    pub fov_deg: Option<f64>,
    /// Perspective: the course's screen distance D.
    pub screen_distance: Option<f64>,
    /// Perspective with D: half height of the screen window.
    pub screen_half_height: Option<f64>,
    /// Orthographic: principal view.
    pub view: Option<OrthoViewName>,
    /// Parallel: view window `[left, bottom, right, top]`.
    #[serde(default, deserialize_with = "fixed::option")]
    pub window: Option<[f64; 4]>,
    /// Parallel: half height of a centred view window.
    pub half_height: Option<f64>,
    /// Dimetric: foreshortening ratio of z.
    pub ratio: Option<f64>,
    /// Trimetric: rotation about y.
    pub phi_deg: Option<f64>,
    /// Trimetric: rotation about x.
    pub theta_deg: Option<f64>,
    /// Oblique: angle of the receding axis.
    pub alpha_deg: Option<f64>,
    /// Near plane distance.
    pub near: Option<f64>,
    /// Far plane distance.
    pub far: Option<f64>,
}

/// `camera.look_at`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LookAt {
    /// Eye position.
    #[serde(deserialize_with = "fixed::array")]
    pub eye: [f64; 3],
    /// Point looked at.
    #[serde(deserialize_with = "fixed::array")]
    pub target: [f64; 3],
    /// Up vector.
    #[serde(default, deserialize_with = "fixed::option")]
    pub up: Option<[f64; 3]>,
}

/// `camera.observer`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observer {
    /// Distance ρ from the target.
    pub distance: f64,
    /// Azimuth θ.
    pub theta_deg: f64,
    /// Elevation φ.
    pub phi_deg: f64,
    /// The observed point O.
    #[serde(default, deserialize_with = "fixed::option")]
    pub target: Option<[f64; 3]>,
    /// Screen distance D for a perspective projection.
    pub screen_distance: Option<f64>,
}

/// `camera.phigs`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phigs {
    /// View reference point.
    #[serde(deserialize_with = "fixed::array")]
    pub vrp: [f64; 3],
    /// View plane normal.
    #[serde(deserialize_with = "fixed::array")]
    pub vpn: [f64; 3],
    /// View up vector.
    #[serde(deserialize_with = "fixed::array")]
    pub vup: [f64; 3],
    /// Projection reference point (u, v, n).
    #[serde(deserialize_with = "fixed::array")]
    pub prp: [f64; 3],
    /// Window `[umin, vmin, umax, vmax]`.
    #[serde(deserialize_with = "fixed::array")]
    pub window: [f64; 4],
    /// Front clipping plane n.
    pub front: f64,
    /// Back clipping plane n.
    pub back: f64,
    /// Parallel (true) or perspective (false).
    pub parallel: Option<bool>,
}

/// `camera.projection`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProjectionKind {
    /// Perspective.
    Perspective,
    /// Orthographic.
    Orthographic,
    /// Isometric.
    Isometric,
    /// Dimetric.
    Dimetric,
    /// Trimetric.
    Trimetric,
    /// Oblique cavalier.
    Cavalier,
    /// Oblique cabinet.
    Cabinet,
}

impl ProjectionKind {
    /// The name used in the file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Perspective => "perspective",
            Self::Orthographic => "orthographic",
            Self::Isometric => "isometric",
            Self::Dimetric => "dimetric",
            Self::Trimetric => "trimetric",
            Self::Cavalier => "cavalier",
            Self::Cabinet => "cabinet",
        }
    }
}

/// `camera.view`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OrthoViewName {
    /// Front.
    Front,
    /// Top.
    Top,
    /// Side.
    Side,
}

/// `[[lights]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightEntry {
    /// Light kind.
    pub kind: LightKind,
    /// Direction (directional, spot).
    #[serde(default, deserialize_with = "fixed::option")]
    pub direction: Option<[f64; 3]>,
    /// Position (point, spot).
    #[serde(default, deserialize_with = "fixed::option")]
    pub position: Option<[f64; 3]>,
    /// Intensity Ip.
    #[serde(default, deserialize_with = "fixed::option")]
    pub color: Option<[f64; 3]>,
    /// Attenuation (c, l, q).
    #[serde(default, deserialize_with = "fixed::option")]
    pub attenuation: Option<[f64; 3]>,
    /// Spot half-angle.
    pub cutoff_deg: Option<f64>,
    /// Spot exponent.
    pub exponent: Option<f64>,
}

/// `lights[].kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightKind {
    /// Directional.
    Directional,
    /// Point.
    Point,
    /// Spot.
    Spot,
}

/// `[[materials]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialEntry {
    /// Name objects refer to.
    pub name: String,
    /// Base colour.
    #[serde(default, deserialize_with = "fixed::option")]
    pub color: Option<[f64; 3]>,
    /// Ambient coefficient.
    pub ka: Option<f64>,
    /// Diffuse coefficient.
    pub kd: Option<f64>,
    /// Specular coefficient.
    pub ks: Option<f64>,
    /// Specular exponent.
    pub shininess: Option<f64>,
    /// Texture image path, relative to the scene file.
    pub texture: Option<String>,
    /// Mirror reflectivity.
    pub reflectivity: Option<f64>,
    /// Transparency.
    pub transparency: Option<f64>,
    /// Index of refraction.
    pub ior: Option<f64>,
}

/// `[[objects]]`: common fields and every primitive's parameters.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectEntry {
    /// Name for errors.
    pub name: Option<String>,
    /// Primitive or OBJ.
    pub kind: ObjectKind,
    /// Material name.
    pub material: Option<String>,
    /// Shading mode.
    pub shading: Option<ShadingName>,
    /// Object-to-world steps, first listed applied first.
    #[serde(default)]
    pub transforms: Vec<TransformStep>,
    /// Deformations in object coordinates, first listed applied first (before `transforms`).
    #[serde(default)]
    pub deform: Vec<DeformEntry>,
    /// Name of the object whose deformations this one follows (thesis 2.4.2).
    pub parent: Option<String>,
    /// How the parent's control functions extend over this object.
    pub extension: Option<ExtensionName>,
    /// Primitive centre.
    #[serde(default, deserialize_with = "fixed::option")]
    pub center: Option<[f64; 3]>,
    /// Cube side.
    pub size: Option<f64>,
    /// Sphere, cylinder, cone radius.
    pub radius: Option<f64>,
    /// Cylinder, cone height.
    pub height: Option<f64>,
    /// Torus inner equator radius.
    pub inner_radius: Option<f64>,
    /// Torus outer equator radius.
    pub outer_radius: Option<f64>,
    /// Points per meridian / side line (lab NPV).
    pub npv: Option<u32>,
    /// Points per parallel (lab NPH).
    pub nph: Option<u32>,
    /// Subdivided cube points along x.
    pub npx: Option<u32>,
    /// Subdivided cube points along y.
    pub npy: Option<u32>,
    /// Subdivided cube points along z.
    pub npz: Option<u32>,
    /// Torus points around the axis.
    pub n_major: Option<u32>,
    /// Torus points around the tube.
    pub n_minor: Option<u32>,
    /// OBJ file path, relative to the scene file.
    pub path: Option<String>,
    /// Control points: the `count_u x count_v` grid of a Bezier or B-spline surface (row-major,
    /// `P_ij` at `i * count_v + j`) or the profile of a surface of revolution.
    #[serde(default, deserialize_with = "fixed::option_vec")]
    pub points: Option<Vec<[f64; 3]>>,
    /// Control points along u.
    pub count_u: Option<usize>,
    /// Control points along v.
    pub count_v: Option<usize>,
    /// B-spline surface order along u (degree + 1).
    pub order_u: Option<usize>,
    /// B-spline surface order along v.
    pub order_v: Option<usize>,
    /// Curve order (ruled surface, revolution profile, sweep curve).
    pub order: Option<usize>,
    /// Knot vector along u.
    pub knots_u: Option<KnotsEntry>,
    /// Knot vector along v.
    pub knots_v: Option<KnotsEntry>,
    /// Knot vector of the curves (ruled surface, revolution profile).
    pub knots: Option<KnotsEntry>,
    /// Tessellation cells along u.
    pub div_u: Option<u32>,
    /// Tessellation cells along v.
    pub div_v: Option<u32>,
    /// Bilinear patch or mountain base corners `p00, p10, p01, p11`.
    #[serde(default, deserialize_with = "fixed::option_nested")]
    pub corners: Option<[[f64; 3]; 4]>,
    /// Ruled surface: first curve's control points.
    #[serde(default, deserialize_with = "fixed::option_vec")]
    pub curve0: Option<Vec<[f64; 3]>>,
    /// Ruled surface: second curve's control points.
    #[serde(default, deserialize_with = "fixed::option_vec")]
    pub curve1: Option<Vec<[f64; 3]>>,
    /// Surface of revolution axis.
    pub axis: Option<AxisName>,
    /// Sweeps: control points of the closed (periodic) B-spline curve in the plane z = 0.
    #[serde(default, deserialize_with = "fixed::option_vec")]
    pub curve: Option<Vec<[f64; 2]>>,
    /// Translational sweep direction.
    #[serde(default, deserialize_with = "fixed::option")]
    pub direction: Option<[f64; 3]>,
    /// Translational sweep length.
    pub distance: Option<f64>,
    /// Rotational sweep angle about y.
    pub angle_deg: Option<f64>,
    /// Conical sweep apex.
    #[serde(default, deserialize_with = "fixed::option")]
    pub apex: Option<[f64; 3]>,
    /// Conical sweep: scale of the curve at the top (0 = a cone to the apex).
    pub top_scale: Option<f64>,
    /// Terrain subdivision levels (grid of `2^levels + 1` samples per side).
    pub levels: Option<u32>,
    /// Terrain extent `[x, z]`.
    #[serde(default, deserialize_with = "fixed::option")]
    pub extent: Option<[f64; 2]>,
    /// Terrain initial displacement amplitude.
    pub amplitude: Option<f64>,
    /// Terrain or mountain Hurst exponent in [0, 1] (roughness factor 2^-H per level).
    pub hurst: Option<f64>,
    /// Terrain or mountain random seed.
    pub seed: Option<u64>,
    /// Terrain subdivision rule.
    pub subdivision: Option<SubdivisionName>,
    /// Terrain: largest vertical error of the Delaunay mesh.
    pub epsilon: Option<f64>,
    /// Terrain: vertex budget of the Delaunay mesh.
    pub max_vertices: Option<usize>,
    /// Mountain: height of the displacement.
    pub max_height: Option<f64>,
}

/// A knot vector in a scene file: `"uniform"`, `"open_uniform"` or explicit knots.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum KnotsEntry {
    /// A named kind.
    Named(KnotsName),
    /// Explicit, non-decreasing knots (count = control points + order).
    Explicit(Vec<f64>),
}

/// Knot vector kinds by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KnotsName {
    /// `t_j = j`.
    Uniform,
    /// Clamped (the thesis' `NO_UNIFORME`).
    OpenUniform,
}

/// Axis names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisName {
    /// x axis.
    X,
    /// y axis.
    Y,
    /// z axis.
    Z,
}

/// Terrain subdivision rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SubdivisionName {
    /// The course's rectangle split into four with five new points.
    Midpoint,
    /// Diamond-square.
    DiamondSquare,
}

/// `objects[].kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    /// Cube.
    Cube,
    /// Sphere.
    Sphere,
    /// Cylinder.
    Cylinder,
    /// Cone.
    Cone,
    /// Torus.
    Torus,
    /// The lab's general cube.
    SubdividedCube,
    /// Wavefront OBJ file.
    Obj,
    /// Tensor-product Bezier surface.
    BezierSurface,
    /// Tensor-product B-spline surface (the thesis' SBSPLINE).
    BsplineSurface,
    /// Bilinear patch (SBILINEAL).
    Bilinear,
    /// Ruled surface between two B-spline curves (SBIPARAMETRICA).
    Ruled,
    /// Surface of revolution of a B-spline profile (SREVOLUCION).
    Revolution,
    /// Translational sweep of a closed curve (course II.7.1).
    TranslationalSweep,
    /// Rotational sweep of a closed curve about y (course II.7.2).
    RotationalSweep,
    /// Conical sweep of a closed curve towards an apex (course II.7.3).
    ConicalSweep,
    /// Fractal terrain meshed by greedy Delaunay insertion to a vertical error.
    Terrain,
    /// Fractal terrain as the full regular grid.
    Heightfield,
    /// The thesis' fractal mountain (MONTANIA_FRACTAL).
    Mountain,
}

impl ObjectKind {
    /// Every kind, in the order of the format's documentation.
    pub const ALL: [Self; 18] = [
        Self::Cube,
        Self::Sphere,
        Self::Cylinder,
        Self::Cone,
        Self::Torus,
        Self::SubdividedCube,
        Self::Obj,
        Self::BezierSurface,
        Self::BsplineSurface,
        Self::Bilinear,
        Self::Ruled,
        Self::Revolution,
        Self::TranslationalSweep,
        Self::RotationalSweep,
        Self::ConicalSweep,
        Self::Terrain,
        Self::Heightfield,
        Self::Mountain,
    ];

    /// The name used in the file.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Cube => "cube",
            Self::Sphere => "sphere",
            Self::Cylinder => "cylinder",
            Self::Cone => "cone",
            Self::Torus => "torus",
            Self::SubdividedCube => "subdivided_cube",
            Self::Obj => "obj",
            Self::BezierSurface => "bezier_surface",
            Self::BsplineSurface => "bspline_surface",
            Self::Bilinear => "bilinear",
            Self::Ruled => "ruled",
            Self::Revolution => "revolution",
            Self::TranslationalSweep => "translational_sweep",
            Self::RotationalSweep => "rotational_sweep",
            Self::ConicalSweep => "conical_sweep",
            Self::Terrain => "terrain",
            Self::Heightfield => "heightfield",
            Self::Mountain => "mountain",
        }
    }
}

/// `objects[].shading`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShadingName {
    /// Flat.
    Flat,
    /// Gouraud.
    Gouraud,
    /// Phong.
    Phong,
}

/// One entry of `objects[].transforms`, a one-key inline table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub enum TransformStep {
    /// `{ translate = [dx, dy, dz] }`.
    #[serde(deserialize_with = "fixed::array")]
    Translate([f64; 3]),
    /// `{ scale = [ex, ey, ez] }` about the origin.
    #[serde(deserialize_with = "fixed::array")]
    Scale([f64; 3]),
    /// `{ scale_about = { center = [..], factors = [..] } }`.
    ScaleAbout {
        /// Fixed point.
        #[serde(deserialize_with = "fixed::array")]
        center: [f64; 3],
        /// Factors.
        #[serde(deserialize_with = "fixed::array")]
        factors: [f64; 3],
    },
    /// `{ rotate_x_deg = a }`.
    RotateXDeg(f64),
    /// `{ rotate_y_deg = a }`.
    RotateYDeg(f64),
    /// `{ rotate_z_deg = a }`.
    RotateZDeg(f64),
    /// `{ rotate_axis = { point = [..], axis = [..], angle_deg = a } }`.
    RotateAxis {
        /// A point on the axis.
        #[serde(deserialize_with = "fixed::array")]
        point: [f64; 3],
        /// Axis direction.
        #[serde(deserialize_with = "fixed::array")]
        axis: [f64; 3],
        /// Angle, right-handed about `axis`.
        angle_deg: f64,
    },
}

impl TransformStep {
    /// The step's key in the file.
    #[must_use]
    pub fn key(&self) -> &'static str {
        match self {
            Self::Translate(_) => "translate",
            Self::Scale(_) => "scale",
            Self::ScaleAbout { .. } => "scale_about",
            Self::RotateXDeg(_) => "rotate_x_deg",
            Self::RotateYDeg(_) => "rotate_y_deg",
            Self::RotateZDeg(_) => "rotate_z_deg",
            Self::RotateAxis { .. } => "rotate_axis",
        }
    }
}
