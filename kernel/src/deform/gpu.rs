//! The GPU form of a deformation stack and the `f32` CPU twin of `shaders/deform/apply.comp`.
//!
//! A [`ResolvedStack`] is encoded ([`GpuStack::push`]) into a flat std430 array of
//! [`GpuRecord`]s (one per step, each with up to two [`GpuFunction`]s) and an array of floats
//! (polynomial coefficients, B-spline values, lattice control points). The structs are
//! declared twice, here (`#[repr(C)]`, `bytemuck::Pod`) and as the GLSL structs of the same
//! names in `shaders/deform/deform.glsl`; the size tests below and the GPU-against-CPU test
//! (`tests/tests/deform_gpu_cpu.rs`) tie them together.
//!
//! One invocation per vertex applies every record in order to the position, with the two
//! vertex lists of [`super::stack`], and accumulates the Jacobian for the normal
//! `normalize(cof(J) n)`. [`deform_vertex`] is the twin: the same variable names, the same
//! `f32` operations in the same order (the shader marks them `precise`, so no fused
//! multiply-add). Transcendental functions (`sin`, `cos`, `atan`, `pow`) are the driver's on
//! the GPU and Rust's here, so results agree to about `1e-6` relative, not bit for bit.
//!
//! Where the shader departs in form, not in arithmetic: it reads and writes vector components
//! by selects instead of dynamic indexing, and runs the B-spline basis loops with constant
//! bounds guarded by the order (both keep small arrays in registers on llvmpipe, which executes
//! every branch under a mask); each record kind group also has its own shader variant
//! ([`group`]). The operations performed on the numbers are those of the loops here.

use std::ops::Range;

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

use super::barr::{Bend, Pinch, Taper, Translation, Twist};
use super::control::{ControlFunction, Extension, Shape};
use super::cylindrical::{CylindricalFfd, AXIS_RADIUS};
use super::drag::{Falloff, PointDrag};
use super::enlt::{Enlt, EnltKind};
use super::error::DeformError;
use super::ffd::Ffd;
use super::stack::{Deformation, ResolvedStack};

/// Workgroup size of `apply.comp`.
pub const WORKGROUP: u32 = 64;
/// Highest Bernstein degree (divisions per axis) of an FFD lattice on the GPU.
pub const MAX_FFD_DEGREE: usize = 15;

/// Record kinds (`GpuRecord::kind`), mirrored in `deform.glsl`.
pub mod kind {
    /// [`super::Taper`].
    pub const TAPER: u32 = 0;
    /// [`super::Twist`].
    pub const TWIST: u32 = 1;
    /// [`super::Bend`].
    pub const BEND: u32 = 2;
    /// [`super::Translation`].
    pub const TRANSLATION: u32 = 3;
    /// [`super::Pinch`].
    pub const PINCH: u32 = 4;
    /// [`super::Enlt`] translation.
    pub const ENLT_TRANSLATION: u32 = 5;
    /// [`super::Enlt`] scaling.
    pub const ENLT_SCALING: u32 = 6;
    /// [`super::Enlt`] rotation.
    pub const ENLT_ROTATION: u32 = 7;
    /// [`super::PointDrag`], uniform.
    pub const DRAG_UNIFORM: u32 = 8;
    /// [`super::PointDrag`], convergent.
    pub const DRAG_CONVERGENT: u32 = 9;
    /// [`super::Ffd`].
    pub const FFD: u32 = 10;
    /// [`super::CylindricalFfd`].
    pub const CYLINDRICAL_FFD: u32 = 11;
}

/// Control-function shapes (`GpuFunction::kind`).
pub mod shape {
    /// Constant `params.x`.
    pub const CONSTANT: u32 = 0;
    /// `params.x + params.y tau`.
    pub const LINEAR: u32 = 1;
    /// `count` coefficients from `data[offset]`.
    pub const POLYNOMIAL: u32 = 2;
    /// `params = (amplitude, frequency, phase, shift)`.
    pub const SINE: u32 = 3;
    /// B-spline of `order` over `count` values from `data[offset]`.
    pub const BSPLINE: u32 = 4;
}

/// Domain extensions (`GpuFunction::extension`).
pub mod extension {
    /// No domain: `tau = x`.
    pub const NONE: u32 = 0;
    /// [`super::Extension::Clamp`].
    pub const CLAMP: u32 = 1;
    /// [`super::Extension::Analytic`].
    pub const ANALYTIC: u32 = 2;
    /// [`super::Extension::Tangent`].
    pub const TANGENT: u32 = 3;
}

/// Kind groups, each compiled into its own shader variant (`DEFORM_KINDS` in `deform.glsl`):
/// a stack whose records all fall in one group runs the variant holding only that group's
/// code (a GPU that executes every branch under a mask then pays for that group only).
pub mod group {
    /// Taper, twist, bend, translation, pinch and the ENLTs (`apply_selection.comp`).
    pub const SELECTION: u32 = 1;
    /// Point drags (`apply_drag.comp`).
    pub const DRAG: u32 = 2;
    /// FFD (`apply_ffd.comp`).
    pub const FFD: u32 = 4;
    /// Cylindrical FFD (`apply_cylindrical.comp`).
    pub const CYLINDRICAL: u32 = 8;
    /// Every kind (`apply.comp`).
    pub const ALL: u32 = 15;
}

/// The group of a record kind.
#[must_use]
pub fn kind_group(k: u32) -> u32 {
    match k {
        kind::DRAG_UNIFORM | kind::DRAG_CONVERGENT => group::DRAG,
        kind::FFD => group::FFD,
        kind::CYLINDRICAL_FFD => group::CYLINDRICAL,
        _ => group::SELECTION,
    }
}

/// The union of the groups of `records` (0 for none).
#[must_use]
pub fn groups(records: &[GpuRecord]) -> u32 {
    records.iter().fold(0, |g, r| g | kind_group(r.kind))
}

/// `GpuRecord::flags` bit: copy the final list into the initial list after the step.
pub const FLAG_ACTUALIZE: u32 = 1;

/// A control function (GLSL `GpuFunction` in `shaders/deform/deform.glsl`, 48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFunction {
    /// Shape parameters (see [`shape`]).
    pub params: [f32; 4],
    /// Domain `[min, max]` (unused without a domain).
    pub domain: [f32; 2],
    /// One of [`shape`].
    pub kind: u32,
    /// One of [`extension`].
    pub extension: u32,
    /// First float in the data array (polynomial, B-spline).
    pub offset: u32,
    /// Number of coefficients or B-spline values.
    pub count: u32,
    /// B-spline order.
    pub order: u32,
    /// Padding to 48 bytes.
    pub pad: u32,
}

/// One step of a stack (GLSL `GpuRecord` in `shaders/deform/deform.glsl`, 256 bytes).
///
/// `v` by kind: bend `v[0] = (ymin, ymax, y0, k)`; pinch `v[0] = (zmin, zmax, -, -)`; drag
/// `v[0] = (A, R)`, `v[1] = (A', u)`, `v[2].x = v`; FFD `v[0] = P0`, `v[1..4]` the gradients of
/// `s, t, u`, `ints = (l, m, n, data offset)`; cylindrical FFD as the FFD and `v[4..7] = S, T,
/// U`, its data the displacements `P_ijk - (i, j, k)`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRecord {
    /// One of [`kind`].
    pub kind: u32,
    /// Selection axis index (the course's `z` for one-axis kinds, `y` for the bend).
    pub selection: u32,
    /// Application axis index (rotation axis, the bend's `z`).
    pub application: u32,
    /// [`FLAG_ACTUALIZE`].
    pub flags: u32,
    /// Lattice sizes and data offset.
    pub ints: [u32; 4],
    /// Parameters by kind (see above).
    pub v: [[f32; 4]; 8],
    /// First control function.
    pub f: GpuFunction,
    /// Second control function.
    pub g: GpuFunction,
}

/// Records and data of one or more stacks, ready to upload.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GpuStack {
    /// The records, stack after stack.
    pub records: Vec<GpuRecord>,
    /// The float data the records point into.
    pub data: Vec<f32>,
}

/// Rounds to `f32`, refusing values that overflow it.
fn narrow(what: &str, v: f64) -> Result<f32, DeformError> {
    let x = v as f32;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(DeformError::Encoding(format!(
            "{what} = {v:e} does not fit in f32"
        )))
    }
}

fn narrow3(what: &str, v: DVec3) -> Result<[f32; 3], DeformError> {
    Ok([narrow(what, v.x)?, narrow(what, v.y)?, narrow(what, v.z)?])
}

fn narrow4(what: &str, v: DVec3, w: f64) -> Result<[f32; 4], DeformError> {
    let [x, y, z] = narrow3(what, v)?;
    Ok([x, y, z, narrow(what, w)?])
}

fn index_u32(what: &str, v: usize) -> Result<u32, DeformError> {
    u32::try_from(v).map_err(|_| DeformError::Encoding(format!("{what} = {v} does not fit in u32")))
}

impl GpuStack {
    /// The encoding of one stack.
    ///
    /// # Errors
    /// See [`GpuStack::push`].
    pub fn new(stack: &ResolvedStack) -> Result<Self, DeformError> {
        let mut g = Self::default();
        g.push(stack)?;
        Ok(g)
    }

    /// Appends the records of `stack` (and their data) and returns their range, to pass as
    /// `first_record, record_count` to the kernel.
    ///
    /// # Errors
    /// A number that overflows `f32`, an FFD degree above [`MAX_FFD_DEGREE`], or more data
    /// than `u32` indices reach; `self` is then unchanged.
    pub fn push(&mut self, stack: &ResolvedStack) -> Result<Range<u32>, DeformError> {
        let mut next = self.clone();
        let first = index_u32("record index", next.records.len())?;
        for step in stack.steps() {
            let mut rec = next.encode(&step.deformation)?;
            rec.flags = if step.actualize { FLAG_ACTUALIZE } else { 0 };
            next.records.push(rec);
        }
        let end = index_u32("record count", next.records.len())?;
        index_u32("data length", next.data.len())?;
        *self = next;
        Ok(first..end)
    }

    /// Appends `values` to the data and returns their offset.
    fn append(
        &mut self,
        what: &str,
        values: impl IntoIterator<Item = f64>,
    ) -> Result<u32, DeformError> {
        let offset = index_u32("data offset", self.data.len())?;
        for v in values {
            self.data.push(narrow(what, v)?);
        }
        Ok(offset)
    }

    fn function(&mut self, f: &ControlFunction) -> Result<GpuFunction, DeformError> {
        let mut g = GpuFunction::default();
        let n = |v: f64| narrow("control function parameter", v);
        match &f.shape {
            Shape::Constant(c) => (g.kind, g.params[0]) = (shape::CONSTANT, n(*c)?),
            Shape::Linear { intercept, slope } => {
                (g.kind, g.params[0], g.params[1]) = (shape::LINEAR, n(*intercept)?, n(*slope)?)
            }
            Shape::Polynomial(c) => {
                g.kind = shape::POLYNOMIAL;
                g.offset = self.append("polynomial coefficient", c.iter().copied())?;
                g.count = index_u32("polynomial coefficients", c.len())?;
            }
            Shape::Sine {
                amplitude,
                frequency,
                phase,
                shift,
            } => {
                g.kind = shape::SINE;
                g.params = [n(*amplitude)?, n(*frequency)?, n(*phase)?, n(*shift)?];
            }
            Shape::BSpline(b) => {
                g.kind = shape::BSPLINE;
                g.offset = self.append("B-spline value", b.values().iter().copied())?;
                g.count = index_u32("B-spline values", b.values().len())?;
                g.order = index_u32("B-spline order", b.order())?;
            }
        }
        if let Some(d) = f.domain {
            g.domain = [n(d.min)?, n(d.max)?];
            g.extension = match d.extension {
                Extension::Clamp => extension::CLAMP,
                Extension::Analytic => extension::ANALYTIC,
                Extension::Tangent => extension::TANGENT,
            };
        }
        Ok(g)
    }

    fn encode(&mut self, d: &Deformation) -> Result<GpuRecord, DeformError> {
        let mut r = GpuRecord::default();
        let axis = |a: super::Axis| a.index() as u32;
        match d {
            Deformation::Taper(Taper { axis: a, f, g })
            | Deformation::Translation(Translation { axis: a, f, g }) => {
                r.kind = if matches!(d, Deformation::Taper(_)) {
                    kind::TAPER
                } else {
                    kind::TRANSLATION
                };
                (r.selection, r.application) = (axis(*a), axis(*a));
                (r.f, r.g) = (self.function(f)?, self.function(g)?);
            }
            Deformation::Twist(Twist { axis: a, f }) => {
                (r.kind, r.selection, r.application) = (kind::TWIST, axis(*a), axis(*a));
                r.f = self.function(f)?;
            }
            Deformation::Bend(b) => {
                let Bend {
                    selection,
                    application,
                    ymin,
                    ymax,
                    y0,
                    k,
                } = *b;
                (r.kind, r.selection, r.application) =
                    (kind::BEND, axis(selection), axis(application));
                r.v[0] = [
                    narrow("bend ymin", ymin)?,
                    narrow("bend ymax", ymax)?,
                    narrow("bend y0", y0)?,
                    narrow("bend k", k)?,
                ];
            }
            Deformation::Pinch(Pinch {
                axis: a,
                zmin,
                zmax,
                f,
            }) => {
                (r.kind, r.selection, r.application) = (kind::PINCH, axis(*a), axis(*a));
                r.v[0] = [
                    narrow("pinch zmin", *zmin)?,
                    narrow("pinch zmax", *zmax)?,
                    0.0,
                    0.0,
                ];
                r.f = self.function(f)?;
            }
            Deformation::Enlt(Enlt {
                kind: k,
                selection,
                application,
                f,
            }) => {
                r.kind = match k {
                    EnltKind::Translation => kind::ENLT_TRANSLATION,
                    EnltKind::Scaling => kind::ENLT_SCALING,
                    EnltKind::Rotation => kind::ENLT_ROTATION,
                };
                (r.selection, r.application) = (axis(*selection), axis(*application));
                r.f = self.function(f)?;
            }
            Deformation::PointDrag(PointDrag {
                a,
                target,
                radius,
                falloff,
            }) => {
                r.v[0] = narrow4("drag A", *a, *radius)?;
                match *falloff {
                    Falloff::Uniform => {
                        r.kind = kind::DRAG_UNIFORM;
                        r.v[1] = narrow4("drag A'", *target, 0.0)?;
                    }
                    Falloff::Convergent { u, v } => {
                        r.kind = kind::DRAG_CONVERGENT;
                        r.v[1] = narrow4("drag A'", *target, u)?;
                        r.v[2][0] = narrow("drag v", v)?;
                    }
                }
            }
            Deformation::Ffd(ffd) => self.ffd(&mut r, ffd)?,
            Deformation::CylindricalFfd(grid) => self.cylindrical(&mut r, grid)?,
        }
        Ok(r)
    }

    fn ffd(&mut self, r: &mut GpuRecord, ffd: &Ffd) -> Result<(), DeformError> {
        let divisions = ffd.divisions();
        if let Some(&d) = divisions.iter().find(|&&d| d > MAX_FFD_DEGREE) {
            return Err(DeformError::Encoding(format!(
                "FFD degree {d} exceeds the GPU limit {MAX_FFD_DEGREE}"
            )));
        }
        r.kind = kind::FFD;
        frame_record(r, ffd.frame(), divisions)?;
        r.ints[3] = self.append(
            "FFD control point",
            ffd.points().iter().flat_map(|p| p.to_array()),
        )?;
        Ok(())
    }

    fn cylindrical(&mut self, r: &mut GpuRecord, grid: &CylindricalFfd) -> Result<(), DeformError> {
        let [l, m, n] = grid.divisions();
        r.kind = kind::CYLINDRICAL_FFD;
        frame_record(r, grid.frame(), [l, m, n])?;
        let f = grid.frame();
        for (i, e) in [f.s, f.t, f.u].into_iter().enumerate() {
            r.v[4 + i] = narrow4("cylindrical FFD frame", e, 0.0)?;
        }
        let mut displacements = Vec::with_capacity(3 * grid.points().len());
        for i in 0..=l {
            for j in 0..m {
                for k in 0..=n {
                    let idx = (i * m + j) * (n + 1) + k;
                    let d = grid.points()[idx] - DVec3::new(i as f64, j as f64, k as f64);
                    displacements.extend(d.to_array());
                }
            }
        }
        r.ints[3] = self.append("cylindrical FFD displacement", displacements)?;
        Ok(())
    }
}

/// Frame and sizes of a lattice record: `v[0] = P0`, `v[1..4]` the gradients, `ints[0..3]`.
fn frame_record(
    r: &mut GpuRecord,
    frame: &super::ffd::Parallelepiped,
    divisions: [usize; 3],
) -> Result<(), DeformError> {
    r.v[0] = narrow4("lattice origin", frame.origin, 0.0)?;
    for (i, g) in frame.gradients().into_iter().enumerate() {
        r.v[1 + i] = narrow4("lattice frame gradient", g, 0.0)?;
    }
    for (i, d) in divisions.into_iter().enumerate() {
        r.ints[i] = index_u32("lattice divisions", d)?;
    }
    Ok(())
}

// ---- the f32 twin of shaders/deform/apply.comp and shaders/deform/deform.glsl ---------------

type V3 = [f32; 3];
/// Column-major 3x3 matrix: `m[col][row]`, as GLSL's `mat3`.
type M3 = [V3; 3];

const TAU: f32 = std::f32::consts::TAU;
const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `(a.x b.x + a.y b.y) + a.z b.z` (GLSL `dot3`).
fn dot3(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross3(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn xyz(v: [f32; 4]) -> V3 {
    [v[0], v[1], v[2]]
}

/// `m v = (m[0] v.x + m[1] v.y) + m[2] v.z` (GLSL `mat_vec3`).
fn mat_vec(m: &M3, v: V3) -> V3 {
    add(add(scale(m[0], v[0]), scale(m[1], v[1])), scale(m[2], v[2]))
}

/// `a b`, column by column (GLSL `mat_mul3`).
fn mat_mul(a: &M3, b: &M3) -> M3 {
    [mat_vec(a, b[0]), mat_vec(a, b[1]), mat_vec(a, b[2])]
}

/// `m + u w^T` (GLSL `add_outer`).
fn add_outer(m: &M3, u: V3, w: V3) -> M3 {
    [
        add(m[0], scale(u, w[0])),
        add(m[1], scale(u, w[1])),
        add(m[2], scale(u, w[2])),
    ]
}

fn datum(data: &[f32], i: u32) -> f32 {
    data.get(i as usize).copied().unwrap_or(0.0)
}

fn datum3(data: &[f32], i: u32) -> V3 {
    [datum(data, i), datum(data, i + 1), datum(data, i + 2)]
}

/// Integer span in `[0, last]` of `x` (float clamp, then integer clamp: no index out of range
/// even for NaN).
fn span_index(x: f32, last: i32) -> i32 {
    (x.floor().clamp(0.0, last as f32) as i32).clamp(0, last)
}

/// Clamped uniform B-spline knot `t_i` (GLSL `bspline_knot`).
fn bspline_knot(i: i32, order: i32, count: i32) -> f32 {
    (i - (order - 1)).clamp(0, count - order + 1) as f32
}

/// Value and `d/dtau` of a B-spline function (GLSL `bspline_eval`).
fn bspline_eval(f: &GpuFunction, data: &[f32], tau: f32) -> (f32, f32) {
    let order = f.order as i32;
    let count = f.count as i32;
    let spans = (count - order + 1) as f32;
    let u = tau * spans;
    let mu = span_index(u, count - order) + order - 1;
    let p = order - 1;
    let mut basis = [0.0_f32; 4];
    let mut lower = [0.0_f32; 4];
    let mut left = [0.0_f32; 4];
    let mut right = [0.0_f32; 4];
    basis[0] = 1.0;
    for j in 1..=p {
        if j == p {
            lower = basis;
        }
        let ju = j as usize;
        left[ju] = u - bspline_knot(mu + 1 - j, order, count);
        right[ju] = bspline_knot(mu + j, order, count) - u;
        let mut saved = 0.0_f32;
        for r in 0..ju {
            let temp = basis[r] / (right[r + 1] + left[ju - r]);
            basis[r] = saved + right[r + 1] * temp;
            saved = left[ju - r] * temp;
        }
        basis[ju] = saved;
    }
    let first = f.offset + (mu - p) as u32;
    let mut value = 0.0_f32;
    for r in 0..=p {
        value += basis[r as usize] * datum(data, first + r as u32);
    }
    let mut slope = 0.0_f32;
    for r in 0..p {
        let dy = datum(data, first + r as u32 + 1) - datum(data, first + r as u32);
        let dt =
            bspline_knot(mu + r + 1, order, count) - bspline_knot(mu + r + 1 - p, order, count);
        slope += lower[r as usize] * (p as f32) * dy / dt;
    }
    (value, slope * spans)
}

/// Value and `d/dtau` of a shape (GLSL `shape_eval`).
fn shape_eval(f: &GpuFunction, data: &[f32], tau: f32) -> (f32, f32) {
    match f.kind {
        shape::CONSTANT => (f.params[0], 0.0),
        shape::LINEAR => (f.params[0] + f.params[1] * tau, f.params[1]),
        shape::POLYNOMIAL => {
            let (mut v, mut d) = (0.0_f32, 0.0_f32);
            for i in (0..f.count).rev() {
                d = d * tau + v;
                v = v * tau + datum(data, f.offset + i);
            }
            (v, d)
        }
        shape::SINE => {
            let theta_per_tau = if f.extension == extension::NONE {
                1.0
            } else {
                TAU
            };
            let arg = f.params[1] * (theta_per_tau * tau) + f.params[2];
            (
                f.params[0] * arg.sin() + f.params[3],
                f.params[0] * f.params[1] * theta_per_tau * arg.cos(),
            )
        }
        _ => bspline_eval(f, data, tau),
    }
}

/// Value and derivative of a control function at `x` (GLSL `function_eval`): one shape
/// evaluation, at `tau` clamped to `[0, 1]` for the clamped and tangent extensions, then the
/// extension applied (`f(end) + f'(end) (tau - end)` for the tangent).
pub fn function_eval(f: &GpuFunction, data: &[f32], x: f32) -> (f32, f32) {
    if f.extension == extension::NONE {
        return shape_eval(f, data, x);
    }
    let width = f.domain[1] - f.domain[0];
    let tau = (x - f.domain[0]) / width;
    let bounded = f.extension == extension::CLAMP || f.extension == extension::TANGENT;
    let t = if bounded { tau.clamp(0.0, 1.0) } else { tau };
    let (mut value, mut slope) = shape_eval(f, data, t);
    if f.extension == extension::CLAMP && !(0.0..=1.0).contains(&tau) {
        slope = 0.0;
    }
    if f.extension == extension::TANGENT && tau < 0.0 {
        value += slope * tau;
    }
    if f.extension == extension::TANGENT && tau > 1.0 {
        value += slope * (tau - 1.0);
    }
    (value, slope / width)
}

/// `sin(x) / x` from `sin_x = sin(x)`, by its series for `|x| < 1e-2` (GLSL `sinc`).
fn sinc(x: f32, sin_x: f32) -> f32 {
    if x.abs() < 1e-2 {
        1.0 - x * x / 6.0
    } else {
        sin_x / x
    }
}

/// One step: new final point, `dT/dp`, `dT/ds` (zero for kinds without a selection axis).
struct StepResult {
    q: V3,
    a: M3,
    ds: V3,
}

/// The rotation of `p` about axis `c` by the angle whose sine and cosine are given, `dtheta`
/// its derivative by `s` (GLSL `rotate_step`).
fn rotate_step(p: V3, c: usize, sin: f32, cos: f32, dtheta: f32) -> StepResult {
    let (a, b) = ((c + 1) % 3, (c + 2) % 3);
    let mut res = StepResult {
        q: p,
        a: IDENTITY,
        ds: [0.0; 3],
    };
    res.q[a] = p[a] * cos - p[b] * sin;
    res.q[b] = p[a] * sin + p[b] * cos;
    res.a[a][a] = cos;
    res.a[b][a] = -sin;
    res.a[a][b] = sin;
    res.a[b][b] = cos;
    res.ds[a] = (-p[a] * sin - p[b] * cos) * dtheta;
    res.ds[b] = (p[a] * cos - p[b] * sin) * dtheta;
    res
}

/// A selection-axis step (GLSL `selection_step`). The control functions, the bend's clamped
/// coordinate and one sine and cosine are computed for every kind (the GPU may execute every
/// branch under a mask, so shared work is done once).
fn selection_step(rec: &GpuRecord, data: &[f32], p: V3, s: f32) -> StepResult {
    let sel = rec.selection as usize;
    let app = rec.application as usize;
    let (a, b) = ((sel + 1) % 3, (sel + 2) % 3);
    let (f, df) = function_eval(&rec.f, data, s);
    let (g, dg) = function_eval(&rec.g, data, s);
    let [ymin, ymax, y0, k] = rec.v[0];
    let y_hat = s.max(ymin).min(ymax);
    let d = y_hat - y0;
    let theta = if rec.kind == kind::BEND { k * d } else { f };
    let (sin, cos) = (theta.sin(), theta.cos());
    let mut res = StepResult {
        q: p,
        a: IDENTITY,
        ds: [0.0; 3],
    };
    match rec.kind {
        kind::TAPER => {
            res.q[a] = f * p[a];
            res.q[b] = g * p[b];
            res.a[a][a] = f;
            res.a[b][b] = g;
            res.ds[a] = df * p[a];
            res.ds[b] = dg * p[b];
        }
        kind::TWIST | kind::ENLT_ROTATION => res = rotate_step(p, app, sin, cos, df),
        kind::BEND => {
            let (y, z) = (sel, app);
            let s_k = d * sinc(theta, sin);
            let half = 0.5 * theta;
            let sin_half = half.sin();
            let c_k = d * sin_half * sinc(half, sin_half);
            let dy = p[y] - y_hat;
            res.q[y] = y0 + cos * dy - sin * p[z] + s_k;
            res.q[z] = sin * dy + cos * p[z] + c_k;
            res.a[y][y] = cos;
            res.a[y][z] = sin;
            res.a[z][y] = -sin;
            res.a[z][z] = cos;
            if ymin <= s && s <= ymax {
                res.ds[y] = -k * (sin * dy + cos * p[z]);
                res.ds[z] = k * (cos * dy - sin * p[z]);
            }
        }
        kind::TRANSLATION => {
            res.q[a] = p[a] + f;
            res.q[b] = p[b] + g;
            res.ds[a] = df;
            res.ds[b] = dg;
        }
        kind::PINCH => {
            // v[0] = (zmin, zmax): the same slots as the bend's (ymin, ymax).
            if ymin <= s && s <= ymax {
                res.q[a] = f * p[a];
                res.q[b] = f * p[b];
                res.a[a][a] = f;
                res.a[b][b] = f;
                res.ds[a] = df * p[a];
                res.ds[b] = df * p[b];
            }
        }
        kind::ENLT_TRANSLATION => {
            res.q[app] = p[app] + f;
            res.ds[app] = df;
        }
        _ => {
            // ENLT_SCALING
            res.q[app] = f * p[app];
            res.a[app][app] = f;
            res.ds[app] = df * p[app];
        }
    }
    res
}

/// A point drag step (GLSL `drag_step`).
fn drag_step(rec: &GpuRecord, m: V3) -> StepResult {
    let mut res = StepResult {
        q: m,
        a: IDENTITY,
        ds: [0.0; 3],
    };
    let a = xyz(rec.v[0]);
    let radius = rec.v[0][3];
    let target = xyz(rec.v[1]);
    let diff = sub(m, a);
    let d = dot3(diff, diff).sqrt();
    if !(d < radius) {
        return res;
    }
    let q = d / radius;
    let (k, dk) = if rec.kind == kind::DRAG_UNIFORM {
        (1.0 - q, -1.0 / radius)
    } else {
        let (u, v) = (rec.v[1][3], rec.v[2][0]);
        let base = 1.0 - q.powf(u);
        (
            base.powf(v),
            -v * base.powf(v - 1.0) * u * q.powf(u - 1.0) / radius,
        )
    };
    let grad_k = if d > 0.0 {
        scale(diff, dk / d)
    } else {
        [0.0; 3]
    };
    if rec.kind == kind::DRAG_UNIFORM {
        let pull = sub(target, a);
        res.q = add(m, scale(pull, k));
        res.a = add_outer(&IDENTITY, pull, grad_k);
    } else {
        let pull = sub(target, m);
        res.q = add(m, scale(pull, k));
        let diag = [
            [1.0 - k, 0.0, 0.0],
            [0.0, 1.0 - k, 0.0],
            [0.0, 0.0, 1.0 - k],
        ];
        res.a = add_outer(&diag, pull, grad_k);
    }
    res
}

/// The Bernstein polynomials of degree `n` and their derivatives (GLSL `bernstein`).
fn bernstein(n: i32, s: f32) -> ([f32; 16], [f32; 16]) {
    let mut b = [0.0_f32; 16];
    let mut lower = [0.0_f32; 16];
    b[0] = 1.0;
    for r in 1..=n {
        if r == n {
            lower = b;
        }
        let mut i = r;
        while i >= 1 {
            let iu = i as usize;
            b[iu] = s * b[iu - 1] + (1.0 - s) * b[iu];
            i -= 1;
        }
        b[0] *= 1.0 - s;
    }
    let mut db = [0.0_f32; 16];
    for i in 0..=n {
        let iu = i as usize;
        let left = if i > 0 { lower[iu - 1] } else { 0.0 };
        let right = if i < n { lower[iu] } else { 0.0 };
        db[iu] = n as f32 * (left - right);
    }
    (b, db)
}

/// Local coordinates `(s, t, u)` from the record's origin and gradients.
fn local_coordinates(rec: &GpuRecord, p: V3) -> V3 {
    let d = sub(p, xyz(rec.v[0]));
    [
        dot3(xyz(rec.v[1]), d),
        dot3(xyz(rec.v[2]), d),
        dot3(xyz(rec.v[3]), d),
    ]
}

/// `J = [X_s X_t X_u] [grad s; grad t; grad u]`, column by column.
fn lattice_jacobian(rec: &GpuRecord, x: &M3) -> M3 {
    let (gs, gt, gu) = (xyz(rec.v[1]), xyz(rec.v[2]), xyz(rec.v[3]));
    let col = |c: usize| {
        add(
            add(scale(x[0], gs[c]), scale(x[1], gt[c])),
            scale(x[2], gu[c]),
        )
    };
    [col(0), col(1), col(2)]
}

/// An FFD step (GLSL `ffd_step`).
fn ffd_step(rec: &GpuRecord, data: &[f32], p: V3) -> StepResult {
    let mut res = StepResult {
        q: p,
        a: IDENTITY,
        ds: [0.0; 3],
    };
    let l = local_coordinates(rec, p);
    if !(l[0] >= 0.0 && l[0] <= 1.0 && l[1] >= 0.0 && l[1] <= 1.0 && l[2] >= 0.0 && l[2] <= 1.0) {
        return res;
    }
    let (nl, nm, nn) = (rec.ints[0] as i32, rec.ints[1] as i32, rec.ints[2] as i32);
    let (bs, ds) = bernstein(nl, l[0]);
    let (bt, dt) = bernstein(nm, l[1]);
    let (bu, du) = bernstein(nn, l[2]);
    let mut x = [0.0_f32; 3];
    let mut xd: M3 = [[0.0; 3]; 3];
    for i in 0..=nl as usize {
        for j in 0..=nm as usize {
            for k in 0..=nn as usize {
                let idx = ((i * (nm as usize + 1) + j) * (nn as usize + 1) + k) as u32;
                let cp = datum3(data, rec.ints[3] + 3 * idx);
                x = add(x, scale(cp, bs[i] * bt[j] * bu[k]));
                xd[0] = add(xd[0], scale(cp, ds[i] * bt[j] * bu[k]));
                xd[1] = add(xd[1], scale(cp, bs[i] * dt[j] * bu[k]));
                xd[2] = add(xd[2], scale(cp, bs[i] * bt[j] * du[k]));
            }
        }
    }
    res.q = x;
    res.a = lattice_jacobian(rec, &xd);
    res
}

/// The uniform cubic B-spline basis and derivatives (GLSL `cubic_basis`).
fn cubic_basis(w: f32) -> ([f32; 4], [f32; 4]) {
    let v = 1.0 - w;
    let (w2, w3) = (w * w, w * w * w);
    (
        [
            v * v * v / 6.0,
            (3.0 * w3 - 6.0 * w2 + 4.0) / 6.0,
            (-3.0 * w3 + 3.0 * w2 + 3.0 * w + 1.0) / 6.0,
            w3 / 6.0,
        ],
        [
            -0.5 * v * v,
            0.5 * (3.0 * w2 - 4.0 * w),
            0.5 * (-3.0 * w2 + 2.0 * w + 1.0),
            0.5 * w2,
        ],
    )
}

/// Layers and weights making grid layer `i` (phantoms at `-1` and `last + 1`).
fn layers(i: i32, last: i32) -> ([i32; 2], [f32; 2]) {
    if i < 0 {
        ([0, 1], [2.0, -1.0])
    } else if i > last {
        ([last, last - 1], [2.0, -1.0])
    } else {
        ([i, i], [1.0, 0.0])
    }
}

/// Displacement of grid layer `(i, j, k)` (GLSL `grid_displacement`).
fn grid_displacement(rec: &GpuRecord, data: &[f32], i: i32, j: i32, k: i32) -> V3 {
    let (l, m, n) = (rec.ints[0] as i32, rec.ints[1] as i32, rec.ints[2] as i32);
    // j is in [-1, m + 1]; GLSL's % is undefined for negative operands.
    let jw = if j < 0 {
        j + m
    } else if j >= m {
        j - m
    } else {
        j
    };
    let (ii, wi) = layers(i, l);
    let (kk, wk) = layers(k, n);
    let mut d = [0.0_f32; 3];
    for x in 0..2 {
        for z in 0..2 {
            let w = wi[x] * wk[z];
            if w != 0.0 {
                let idx = ((ii[x] * m + jw) * (n + 1) + kk[z]) as u32;
                d = add(d, scale(datum3(data, rec.ints[3] + 3 * idx), w));
            }
        }
    }
    d
}

/// Blended displacement and its derivatives at cylindrical `c` (GLSL `grid_blend`).
fn grid_blend(rec: &GpuRecord, data: &[f32], c: V3) -> (V3, M3) {
    let (l, m, n) = (rec.ints[0] as i32, rec.ints[1] as i32, rec.ints[2] as i32);
    let i0 = span_index(c[0], l - 1);
    let j0 = span_index(c[1], m - 1);
    let k0 = span_index(c[2], n - 1);
    let (nr, dr) = cubic_basis(c[0] - i0 as f32);
    let (na, da) = cubic_basis(c[1] - j0 as f32);
    let (nh, dh) = cubic_basis(c[2] - k0 as f32);
    let mut d = [0.0_f32; 3];
    let mut g: M3 = [[0.0; 3]; 3];
    for ii in 0..4 {
        for jj in 0..4 {
            for kk in 0..4 {
                let disp = grid_displacement(
                    rec,
                    data,
                    i0 + ii as i32 - 1,
                    j0 + jj as i32 - 1,
                    k0 + kk as i32 - 1,
                );
                d = add(d, scale(disp, nr[ii] * na[jj] * nh[kk]));
                g[0] = add(g[0], scale(disp, dr[ii] * na[jj] * nh[kk]));
                g[1] = add(g[1], scale(disp, nr[ii] * da[jj] * nh[kk]));
                g[2] = add(g[2], scale(disp, nr[ii] * na[jj] * dh[kk]));
            }
        }
    }
    (d, g)
}

/// `O + S s' + T t' + U u'`.
fn frame_world(rec: &GpuRecord, l: V3) -> V3 {
    add(
        add(
            add(xyz(rec.v[0]), scale(xyz(rec.v[4]), l[0])),
            scale(xyz(rec.v[5]), l[1]),
        ),
        scale(xyz(rec.v[6]), l[2]),
    )
}

/// A cylindrical FFD step (GLSL `cylindrical_step`).
fn cylindrical_step(rec: &GpuRecord, data: &[f32], p: V3) -> StepResult {
    let mut res = StepResult {
        q: p,
        a: IDENTITY,
        ds: [0.0; 3],
    };
    let (l, m, n) = (rec.ints[0] as f32, rec.ints[1] as f32, rec.ints[2] as f32);
    let st = local_coordinates(rec, p);
    let r = (st[0] * st[0] + st[1] * st[1]).sqrt();
    // GLSL's atan(y, x) is undefined at the origin: the course's a = 0 for s = t = 0.
    let mut alpha = if st[0] == 0.0 && st[1] == 0.0 {
        0.0
    } else {
        st[1].atan2(st[0])
    };
    if alpha < 0.0 {
        alpha += TAU;
    }
    let mut a = alpha * m / TAU;
    if a >= m {
        a -= m;
    }
    let mut c = [r, a, st[2]];
    if !(c[0] <= l && c[2] >= 0.0 && c[2] <= n) {
        return res;
    }
    let (mut d, mut g) = grid_blend(rec, data, c);
    let image = add(c, d);
    let phi_image = TAU * image[1] / m;
    res.q = frame_world(
        rec,
        [
            image[0] * phi_image.cos(),
            image[0] * phi_image.sin(),
            image[2],
        ],
    );
    if c[0] == 0.0 {
        c = [AXIS_RADIUS as f32, 0.0, c[2]];
        (d, g) = grid_blend(rec, data, c);
    }
    let per = m / TAU;
    let alpha = c[1] / per;
    let phi = (c[1] + d[1]) / per;
    let e_r = [alpha.cos(), alpha.sin(), 0.0];
    let e_alpha = [-alpha.sin(), alpha.cos(), 0.0];
    let e_rp = [phi.cos(), phi.sin(), 0.0];
    let e_phi = [-phi.sin(), phi.cos(), 0.0];
    let r_image = c[0] + d[0];
    let ratio = 1.0 + d[0] / c[0];
    let v = [e_rp, scale(e_phi, r_image / per), [0.0, 0.0, 1.0]];
    let w = [e_r, scale(e_alpha, per / c[0]), [0.0, 0.0, 1.0]];
    let mut lm: M3 = [[0.0; 3]; 3];
    for y in 0..3 {
        for x in 0..3 {
            let dg = g[x][y] + if x == y { 1.0 } else { 0.0 };
            lm = if x == 1 && y == 1 {
                add_outer(&lm, scale(e_phi, ratio * dg), e_alpha)
            } else {
                add_outer(&lm, scale(v[y], dg), w[x])
            };
        }
    }
    // J = [S T U] L [grad s; grad t; grad u].
    let edges: M3 = [xyz(rec.v[4]), xyz(rec.v[5]), xyz(rec.v[6])];
    let el = mat_mul(&edges, &lm);
    res.a = lattice_jacobian(rec, &el);
    res
}

/// One record on the two lists (GLSL `deform_step`).
fn deform_step(rec: &GpuRecord, data: &[f32], p: V3, r: V3) -> (StepResult, bool) {
    match rec.kind {
        kind::DRAG_UNIFORM | kind::DRAG_CONVERGENT => (drag_step(rec, p), false),
        kind::FFD => (ffd_step(rec, data, p), false),
        kind::CYLINDRICAL_FFD => (cylindrical_step(rec, data, p), false),
        _ => (
            selection_step(rec, data, p, r[rec.selection as usize]),
            true,
        ),
    }
}

/// `normalize(cof(J) n)`, zero for a zero vector (GLSL `deformed_normal`).
fn deformed_normal(j: &M3, n: V3) -> V3 {
    let cof = [cross3(j[1], j[2]), cross3(j[2], j[0]), cross3(j[0], j[1])];
    let m = mat_vec(&cof, n);
    let len2 = dot3(m, m);
    if len2 > 0.0 {
        scale(m, 1.0 / len2.sqrt())
    } else {
        [0.0; 3]
    }
}

/// The twin of one invocation of `apply.comp`: vertex `p0` with normal `n0` through
/// `records` (the two lists and the Jacobian as in [`super::stack`]).
#[must_use]
pub fn deform_vertex(
    records: &[GpuRecord],
    data: &[f32],
    p0: [f32; 3],
    n0: [f32; 3],
) -> ([f32; 3], [f32; 3]) {
    let (mut p, mut r) = (p0, p0);
    let (mut jp, mut jr) = (IDENTITY, IDENTITY);
    for rec in records {
        let (res, has_selection) = deform_step(rec, data, p, r);
        let mut jn = mat_mul(&res.a, &jp);
        if has_selection {
            let sel = rec.selection as usize;
            jn = add_outer(&jn, res.ds, [jr[0][sel], jr[1][sel], jr[2][sel]]);
        }
        p = res.q;
        jp = jn;
        if rec.flags & FLAG_ACTUALIZE != 0 {
            r = p;
            jr = jp;
        }
    }
    (p, deformed_normal(&jp, n0))
}

/// The twin of a dispatch of `apply.comp` over packed `xyz` positions and normals (three floats
/// per vertex, deformed in place), with `records` a stack's range of `stack.records`. Without
/// normals (`normals` empty) only positions are deformed.
pub fn deform_vertices(
    stack: &GpuStack,
    records: Range<u32>,
    positions: &mut [f32],
    normals: &mut [f32],
) {
    let recs = stack
        .records
        .get(records.start as usize..records.end as usize)
        .unwrap_or(&[]);
    let has_normals = normals.len() == positions.len();
    for (i, p) in positions.chunks_exact_mut(3).enumerate() {
        let n = if has_normals {
            [normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]]
        } else {
            [0.0; 3]
        };
        let (q, m) = deform_vertex(recs, &stack.data, [p[0], p[1], p[2]], n);
        p.copy_from_slice(&q);
        if has_normals {
            normals[3 * i..3 * i + 3].copy_from_slice(&m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gpu_structs_have_std430_sizes_and_offsets() {
        assert_eq!(std::mem::size_of::<GpuFunction>(), 48);
        assert_eq!(std::mem::offset_of!(GpuFunction, domain), 16);
        assert_eq!(std::mem::offset_of!(GpuFunction, kind), 24);
        assert_eq!(std::mem::offset_of!(GpuFunction, pad), 44);
        assert_eq!(std::mem::size_of::<GpuRecord>(), 256);
        assert_eq!(std::mem::offset_of!(GpuRecord, ints), 16);
        assert_eq!(std::mem::offset_of!(GpuRecord, v), 32);
        assert_eq!(std::mem::offset_of!(GpuRecord, f), 160);
        assert_eq!(std::mem::offset_of!(GpuRecord, g), 208);
    }
}
