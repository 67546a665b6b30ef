//! Deformations in scene and spec files (issue 5): `[animation]` (the master clock),
//! `[[functions]]` (the thesis' time functions), and `deform = [...]` lists of Barr
//! deformations, extended non-linear transformations, point drags and free-form deformations,
//! converted to `imsynth_kernel::deform::anim` stacks and hierarchies.
//!
//! Every number of a deformation or control function is a constant or the name of a time
//! function (a string), whose value at the frame's time is used (thesis 2.4.3). A control
//! function is a number or name (a constant function) or a table with a `shape`. The formulas
//! are those of `imsynth_kernel::deform` (course V.3 to V.6, thesis 2.4 and A.3); the README
//! documents every field with an example.

use std::collections::HashMap;
use std::fmt;

use glam::DVec3;
use imsynth_kernel::deform::anim::{
    DeformationSpec, DomainSpec, EntrySpec, FalloffSpec, FunctionSpec, Input, MasterClock, Node,
    Param, ShapeSpec, TimeFunction,
};
use imsynth_kernel::deform::cylindrical::CylindricalFfd;
use imsynth_kernel::deform::enlt::EnltKind;
use imsynth_kernel::deform::ffd::{Ffd, Parallelepiped};
use imsynth_kernel::deform::{Axis, DeformError, Extension, Hierarchy, Stack};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;

use super::check::{check_params, dvec3, invalid, Invalid};
use super::file::AxisName;
use super::locate::FieldPath;

/// Most frames a master clock may have.
pub const MAX_FRAMES: u32 = 100_000;
/// Most entries in one `deform` list (and in one lattice's `control` list).
pub const MAX_ENTRIES: usize = 1024;
/// Most control points per lattice axis (`divisions` + 1); the GPU kernel takes Bernstein
/// degrees up to `imsynth_kernel::deform::gpu::MAX_FFD_DEGREE`.
pub const MAX_LATTICE_POINTS: usize = 64;

/// `[animation]`: the master clock (thesis A.3), `frames` ticks evenly from `start` to `end`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnimationSection {
    /// Number of frames (default 1).
    pub frames: Option<u32>,
    /// Time of the first frame (default 0).
    pub start: Option<f64>,
    /// Time of the last frame (default 1).
    pub end: Option<f64>,
}

/// A number: a constant, or the name of a time function.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamEntry {
    /// A constant.
    Value(f64),
    /// A `[[functions]]` name.
    Function(String),
}

struct ParamVisitor;

impl<'de> Visitor<'de> for ParamVisitor {
    type Value = ParamEntry;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a number or the name of a time function")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Value(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Value(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Value(v as f64))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<ParamEntry, E> {
        Ok(ParamEntry::Function(v.to_string()))
    }
}

impl<'de> Deserialize<'de> for ParamEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ParamVisitor)
    }
}

/// A control function: a constant (number or time-function name) or a table with a `shape`.
#[derive(Debug)]
pub enum FunctionEntry {
    /// `f = 1.5` or `f = "stretch"`.
    Constant(ParamEntry),
    /// `f = { shape = "sine", ... }`.
    Table(Box<FunctionTable>),
}

struct FunctionVisitor;

impl<'de> Visitor<'de> for FunctionVisitor {
    type Value = FunctionEntry;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a number, the name of a time function, or a table with a `shape`")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<FunctionEntry, E> {
        ParamVisitor.visit_f64(v).map(FunctionEntry::Constant)
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<FunctionEntry, E> {
        ParamVisitor.visit_i64(v).map(FunctionEntry::Constant)
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<FunctionEntry, E> {
        ParamVisitor.visit_u64(v).map(FunctionEntry::Constant)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<FunctionEntry, E> {
        ParamVisitor.visit_str(v).map(FunctionEntry::Constant)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<FunctionEntry, A::Error> {
        FunctionTable::deserialize(de::value::MapAccessDeserializer::new(map))
            .map(|t| FunctionEntry::Table(Box::new(t)))
    }
}

impl<'de> Deserialize<'de> for FunctionEntry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(FunctionVisitor)
    }
}

/// Control-function shapes (`imsynth_kernel::deform::Shape`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeName {
    /// `value`.
    Constant,
    /// `intercept + slope tau`.
    Linear,
    /// `sum coefficients[i] tau^i`.
    Polynomial,
    /// `amplitude sin(frequency theta + phase) + shift`.
    Sine,
    /// Clamped uniform B-spline over `values`.
    Bspline,
}

/// How a function extends outside its `domain`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtensionName {
    /// The value at the nearer end.
    Clamp,
    /// The formula continued.
    Analytic,
    /// The tangent line at the nearer end.
    Tangent,
}

impl From<ExtensionName> for Extension {
    fn from(e: ExtensionName) -> Self {
        match e {
            ExtensionName::Clamp => Self::Clamp,
            ExtensionName::Analytic => Self::Analytic,
            ExtensionName::Tangent => Self::Tangent,
        }
    }
}

/// A control function table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FunctionTable {
    /// The formula.
    pub shape: ShapeName,
    /// Constant: the value.
    pub value: Option<ParamEntry>,
    /// Linear: value at `tau = 0` (default 0).
    pub intercept: Option<ParamEntry>,
    /// Linear: change per unit of `tau` (default 1).
    pub slope: Option<ParamEntry>,
    /// Polynomial: `c_0, c_1, ...`.
    pub coefficients: Option<Vec<ParamEntry>>,
    /// Sine: amplitude (default 1).
    pub amplitude: Option<ParamEntry>,
    /// Sine: frequency (default 1).
    pub frequency: Option<ParamEntry>,
    /// Sine: phase in radians (default 0).
    pub phase: Option<ParamEntry>,
    /// Sine: constant added (default 0).
    pub shift: Option<ParamEntry>,
    /// B-spline: order 2 to 4 (default: the number of values, at most 4).
    pub order: Option<usize>,
    /// B-spline: control values.
    pub values: Option<Vec<ParamEntry>>,
    /// B-spline: `[min, max]` the curve's range is mapped onto (thesis A.3).
    pub ordinates: Option<[ParamEntry; 2]>,
    /// `[min, max]` over which `tau` runs from 0 to 1 (none: `tau = x`).
    pub domain: Option<[ParamEntry; 2]>,
    /// Outside the domain (default `clamp`).
    pub extension: Option<ExtensionName>,
}

/// `[[functions]]`: a time function (thesis 2.4.3), `function(input)`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeFunctionEntry {
    /// The name numbers refer to it by.
    pub name: String,
    /// `"clock"` (the master clock's time, default) or another time function's name.
    pub input: Option<String>,
    /// The function of the input.
    pub function: FunctionEntry,
}

/// `deform[].kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeformKind {
    /// Course V.3.2.1.
    Taper,
    /// Course V.3.2.2.
    Twist,
    /// Course V.3.2.3.
    Bend,
    /// Course V.3.2.4.
    Translation,
    /// Course V.3.2.5.
    Pinch,
    /// Thesis 2.4.1.
    Enlt,
    /// Course V.3.2.6.
    Drag,
    /// Course V.4.
    Ffd,
    /// Course V.5.
    CylindricalFfd,
}

impl DeformKind {
    fn name(self) -> &'static str {
        match self {
            Self::Taper => "taper",
            Self::Twist => "twist",
            Self::Bend => "bend",
            Self::Translation => "translation",
            Self::Pinch => "pinch",
            Self::Enlt => "enlt",
            Self::Drag => "drag",
            Self::Ffd => "ffd",
            Self::CylindricalFfd => "cylindrical_ffd",
        }
    }
}

/// An ENLT's transformation (thesis A.4: TRASLACION, ESCALADO, ROTACION).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnltName {
    /// Adds `f` to the application coordinate.
    Translation,
    /// Multiplies the application coordinate by `f`.
    Scaling,
    /// Rotates about the application axis by `f` radians.
    Rotation,
}

/// A point drag's falloff.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FalloffName {
    /// `K = 1 - d/R`.
    Uniform,
    /// `(1 - (d/R)^u)^v` towards `A'`.
    Convergent,
}

/// One control point moved: `index = [i, j, k]` and either `to` (the new point) or `by` (the
/// displacement). FFD points are world coordinates; cylindrical grid points are grid
/// coordinates `(r, a, h)`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MoveEntry {
    /// `[i, j, k]`.
    pub index: [usize; 3],
    /// New position.
    pub to: Option<[f64; 3]>,
    /// Displacement.
    pub by: Option<[f64; 3]>,
}

/// One deformation of a `deform` list; which fields go with which `kind` is checked in
/// conversion.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeformEntry {
    /// The deformation.
    pub kind: DeformKind,
    /// Copy the final list into the initial list after it (thesis A.4; default false).
    pub actualize: Option<bool>,
    /// Taper, twist, translation, pinch: the selection axis (the course's z; default z).
    pub axis: Option<AxisName>,
    /// Bend (default y), ENLT: the selection axis.
    pub selection: Option<AxisName>,
    /// Bend (default z), ENLT: the application axis.
    pub application: Option<AxisName>,
    /// ENLT: what it does.
    pub transformation: Option<EnltName>,
    /// The control function (taper: ratio of the first other axis; twist: angle in radians;
    /// translation: shift of the first other axis; pinch: ratio; ENLT).
    pub f: Option<FunctionEntry>,
    /// Second control function (taper: ratio, translation: shift of the second other axis).
    pub g: Option<FunctionEntry>,
    /// Bend region start.
    pub ymin: Option<ParamEntry>,
    /// Bend region end.
    pub ymax: Option<ParamEntry>,
    /// Centre of bend (default `ymin`).
    pub y0: Option<ParamEntry>,
    /// Bending rate (radians per unit length).
    pub k: Option<ParamEntry>,
    /// Pinch region start.
    pub zmin: Option<ParamEntry>,
    /// Pinch region end.
    pub zmax: Option<ParamEntry>,
    /// Drag: the point `A`.
    pub a: Option<[ParamEntry; 3]>,
    /// Drag: its destination `A'`.
    pub target: Option<[ParamEntry; 3]>,
    /// Drag: radius `R`; cylindrical FFD: radius of the cylinder.
    pub radius: Option<ParamEntry>,
    /// Drag: uniform (default) or convergent.
    pub falloff: Option<FalloffName>,
    /// Drag, convergent: `[u, v]` (default `[1, 1]`).
    pub exponents: Option<[ParamEntry; 2]>,
    /// Lattice origin `P0`.
    pub origin: Option<[f64; 3]>,
    /// Lattice edge `S` (FFD: the whole edge; cylindrical: one radial step).
    pub s: Option<[f64; 3]>,
    /// Lattice edge `T`.
    pub t: Option<[f64; 3]>,
    /// Lattice edge `U`.
    pub u: Option<[f64; 3]>,
    /// FFD: axis-aligned box corner (instead of `origin`, `s`, `t`, `u`).
    pub min: Option<[f64; 3]>,
    /// FFD: the opposite corner.
    pub max: Option<[f64; 3]>,
    /// Cylindrical FFD: centre of the base (instead of `origin`, `s`, `t`, `u`).
    pub base: Option<[f64; 3]>,
    /// Cylindrical FFD: direction of the cylinder's axis (with `base`; default +z).
    pub up: Option<[f64; 3]>,
    /// Cylindrical FFD: height of the cylinder (with `base`).
    pub height: Option<f64>,
    /// `[l, m, n]`: FFD divisions (Bernstein degrees); cylindrical: radial layers, angular
    /// points, height layers.
    pub divisions: Option<[usize; 3]>,
    /// Control points moved.
    #[serde(default)]
    pub moves: Vec<MoveEntry>,
    /// Course V.6: a deformation list applied to the control points first.
    #[serde(default)]
    pub control: Vec<DeformEntry>,
}

/// The names of the time functions, for resolving string parameters.
pub struct Names(HashMap<String, usize>);

impl Names {
    /// The name of time function `index`.
    fn name_of(&self, index: usize) -> String {
        self.0
            .iter()
            .find(|(_, &i)| i == index)
            .map_or_else(|| format!("#{index}"), |(n, _)| n.clone())
    }

    fn param(&self, field: &FieldPath, p: &ParamEntry) -> Result<Param, Invalid> {
        match p {
            ParamEntry::Value(v) if v.is_finite() => Ok(Param::Value(*v)),
            ParamEntry::Value(v) => invalid(field, format!("must be finite, got {v}")),
            ParamEntry::Function(name) => match self.0.get(name) {
                Some(&i) => Ok(Param::Function(i)),
                None => invalid(field, self.unknown(name)),
            },
        }
    }

    fn unknown(&self, name: &str) -> String {
        let mut known: Vec<&str> = self.0.keys().map(String::as_str).collect();
        known.sort_unstable();
        if known.is_empty() {
            format!("no time function is named '{name}' (there are no [[functions]])")
        } else {
            format!(
                "no time function is named '{name}' (known: {})",
                known.join(", ")
            )
        }
    }

    fn params<const N: usize>(
        &self,
        field: &FieldPath,
        ps: &[ParamEntry; N],
    ) -> Result<[Param; N], Invalid> {
        let mut out = [Param::Value(0.0); N];
        for (i, (o, p)) in out.iter_mut().zip(ps).enumerate() {
            *o = self.param(&field.index(i), p)?;
        }
        Ok(out)
    }

    fn function(&self, field: &FieldPath, f: &FunctionEntry) -> Result<FunctionSpec, Invalid> {
        let table = match f {
            FunctionEntry::Constant(p) => return Ok(FunctionSpec::constant(self.param(field, p)?)),
            FunctionEntry::Table(t) => t,
        };
        let opt = |name: &str, p: &Option<ParamEntry>, default: f64| match p {
            Some(p) => self.param(&field.key(name), p),
            None => Ok(Param::Value(default)),
        };
        let list = |name: &str, ps: &Option<Vec<ParamEntry>>| -> Result<Vec<Param>, Invalid> {
            let ps = ps.as_deref().unwrap_or_default();
            ps.iter()
                .enumerate()
                .map(|(i, p)| self.param(&field.key(name).index(i), p))
                .collect()
        };
        let present = [
            ("value", table.value.is_some()),
            ("intercept", table.intercept.is_some()),
            ("slope", table.slope.is_some()),
            ("coefficients", table.coefficients.is_some()),
            ("amplitude", table.amplitude.is_some()),
            ("frequency", table.frequency.is_some()),
            ("phase", table.phase.is_some()),
            ("shift", table.shift.is_some()),
            ("order", table.order.is_some()),
            ("values", table.values.is_some()),
            ("ordinates", table.ordinates.is_some()),
        ];
        let (allowed, required): (&[&str], &[&str]) = match table.shape {
            ShapeName::Constant => (&[], &["value"]),
            ShapeName::Linear => (&["intercept", "slope"], &[]),
            ShapeName::Polynomial => (&[], &["coefficients"]),
            ShapeName::Sine => (&["amplitude", "frequency", "phase", "shift"], &[]),
            ShapeName::Bspline => (&["order", "ordinates"], &["values"]),
        };
        let shape_name = format!("shape = \"{}\"", shape_label(table.shape));
        check_params(field, &shape_name, &present, allowed, required)?;
        let shape = match table.shape {
            ShapeName::Constant => ShapeSpec::Constant(opt("value", &table.value, 0.0)?),
            ShapeName::Linear => ShapeSpec::Linear {
                intercept: opt("intercept", &table.intercept, 0.0)?,
                slope: opt("slope", &table.slope, 1.0)?,
            },
            ShapeName::Polynomial => {
                ShapeSpec::Polynomial(list("coefficients", &table.coefficients)?)
            }
            ShapeName::Sine => ShapeSpec::Sine {
                amplitude: opt("amplitude", &table.amplitude, 1.0)?,
                frequency: opt("frequency", &table.frequency, 1.0)?,
                phase: opt("phase", &table.phase, 0.0)?,
                shift: opt("shift", &table.shift, 0.0)?,
            },
            ShapeName::Bspline => {
                let values = list("values", &table.values)?;
                let order = table.order.unwrap_or(values.len().min(4));
                if values.len() < 2 {
                    return invalid(
                        &field.key("values"),
                        format!("a B-spline needs at least 2 values, got {}", values.len()),
                    );
                }
                if !(2..=4).contains(&order) || order > values.len() {
                    return invalid(
                        &field.key("order"),
                        format!(
                            "must be in 2..=4 and at most the number of values ({}), got {order}",
                            values.len()
                        ),
                    );
                }
                let ordinates = match &table.ordinates {
                    Some(o) => Some(self.params(&field.key("ordinates"), o)?),
                    None => None,
                };
                ShapeSpec::BSpline {
                    order,
                    values,
                    ordinates,
                }
            }
        };
        let domain = match &table.domain {
            Some(d) => {
                let [min, max] = self.params(&field.key("domain"), d)?;
                if let (Param::Value(a), Param::Value(b)) = (min, max) {
                    if !(b > a) {
                        return invalid(
                            &field.key("domain"),
                            format!("must be [min, max] with min < max, got [{a}, {b}]"),
                        );
                    }
                }
                Some(DomainSpec {
                    min,
                    max,
                    extension: table.extension.map_or(Extension::Clamp, Into::into),
                })
            }
            None if table.extension.is_some() => {
                return invalid(&field.key("extension"), "needs a `domain`");
            }
            None => None,
        };
        Ok(FunctionSpec { shape, domain })
    }
}

fn shape_label(s: ShapeName) -> &'static str {
    match s {
        ShapeName::Constant => "constant",
        ShapeName::Linear => "linear",
        ShapeName::Polynomial => "polynomial",
        ShapeName::Sine => "sine",
        ShapeName::Bspline => "bspline",
    }
}

fn axis(a: Option<AxisName>, default: Axis) -> Axis {
    match a {
        Some(AxisName::X) => Axis::X,
        Some(AxisName::Y) => Axis::Y,
        Some(AxisName::Z) => Axis::Z,
        None => default,
    }
}

/// Converts `[[functions]]` (at `path`, e.g. `functions`) into time functions and their
/// names. Inputs and parameters may name functions defined later; cycles are found when the
/// stack is resolved.
///
/// # Errors
/// A duplicate or empty name, an unknown input, or a bad function.
pub fn build_functions(
    entries: &[TimeFunctionEntry],
    path: &FieldPath,
) -> Result<(Vec<TimeFunction>, Names), Invalid> {
    let mut names = HashMap::new();
    for (i, e) in entries.iter().enumerate() {
        let field = path.index(i).key("name");
        if e.name.is_empty() || e.name == "clock" {
            return invalid(&field, "must be a non-empty name other than \"clock\"");
        }
        if names.insert(e.name.clone(), i).is_some() {
            return invalid(
                &field,
                format!("a time function named '{}' exists already", e.name),
            );
        }
    }
    let names = Names(names);
    let functions = entries
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let at = path.index(i);
            let input = match e.input.as_deref() {
                None | Some("clock") => Input::Clock,
                Some(name) => match names.0.get(name) {
                    Some(&j) => Input::Function(j),
                    None => return invalid(&at.key("input"), names.unknown(name)),
                },
            };
            Ok(TimeFunction {
                input,
                function: names.function(&at.key("function"), &e.function)?,
            })
        })
        .collect::<Result<Vec<_>, Invalid>>()?;
    Ok((functions, names))
}

/// Most resolutions of one deformation or time function spent checking a file at load time
/// (frames times entries): a million-frame clock over a thousand deformations would otherwise
/// take minutes before anything happens.
pub const CHECK_BUDGET: u64 = 200_000;

/// The frames at which a file's stacks are resolved when it is read: frame 0 alone without
/// time functions (nothing then depends on the time); every frame when `work` (entries and
/// functions resolved per frame) times the frame count is within [`CHECK_BUDGET`]; else that
/// many frames spread evenly, the first and last included. A value that goes bad only at a
/// frame not checked is reported when that frame is rendered (exit 65, naming the object and
/// the frame).
#[must_use]
pub fn frames_to_check(clock: &MasterClock, work: usize, timed: bool) -> Vec<(u32, f64)> {
    let n = clock.frames;
    let count = if timed {
        (CHECK_BUDGET / (work.max(1) as u64))
            .max(2)
            .min(u64::from(n)) as u32
    } else {
        1
    };
    if count >= n {
        return clock.ticks().collect();
    }
    (0..count)
        .filter_map(|i| {
            let frame = if count == 1 {
                0
            } else {
                (u64::from(i) * u64::from(n - 1) / u64::from(count - 1)) as u32
            };
            clock.time(frame).map(|t| (frame, t))
        })
        .collect()
}

/// Resolves `stack` at the frames of [`frames_to_check`], so a bad value is reported at load
/// time: a time function that fails (or a dependency cycle) names `functions[i]`, a
/// deformation that fails names its entry `deform[i]` (under `path`).
///
/// # Errors
/// The first frame at which something does not resolve.
pub fn check_stack(
    stack: &Stack,
    clock: &MasterClock,
    path: &FieldPath,
    functions: &FieldPath,
    names: &Names,
) -> Result<(), Invalid> {
    let work = stack.entries.len() + stack.functions.len();
    for (frame, time) in frames_to_check(clock, work, !stack.functions.is_empty()) {
        let at = |e: &dyn fmt::Display| format!("at frame {frame} (time {time}): {e}");
        if let Err(e) = stack.time_values(time) {
            return match e {
                DeformError::FunctionCycle { index } => invalid(
                    &functions.index(index),
                    format!(
                        "time function '{}' is on a dependency cycle (its input or \
                         parameters lead back to it)",
                        names.name_of(index)
                    ),
                ),
                other => invalid(functions, at(&other)),
            };
        }
        if stack.at(time).is_ok() {
            continue;
        }
        // Find the entry that fails, alone with the same time functions.
        for (i, entry) in stack.entries.iter().enumerate() {
            let one = Stack {
                functions: stack.functions.clone(),
                entries: vec![entry.clone()],
            };
            if let Err(e) = one.at(time) {
                return invalid(&path.index(i), at(&e));
            }
        }
        if let Err(e) = stack.at(time) {
            return invalid(path, at(&e));
        }
    }
    Ok(())
}

/// The master clock of `[animation]` (1 frame at time 0 when absent).
///
/// # Errors
/// No frames, too many, or a time not finite.
pub fn build_clock(
    section: Option<&AnimationSection>,
    path: &FieldPath,
) -> Result<MasterClock, Invalid> {
    let frames = section.and_then(|s| s.frames).unwrap_or(1);
    if !(1..=MAX_FRAMES).contains(&frames) {
        return invalid(
            &path.key("frames"),
            format!("must be in 1..={MAX_FRAMES}, got {frames}"),
        );
    }
    let start = section.and_then(|s| s.start).unwrap_or(0.0);
    let end = section.and_then(|s| s.end).unwrap_or(1.0);
    for (name, v) in [("start", start), ("end", end)] {
        if !v.is_finite() {
            return invalid(&path.key(name), format!("must be finite, got {v}"));
        }
    }
    MasterClock::new(frames, start, end).or_else(|e| invalid(path, e.to_string()))
}

/// Converts a `deform` list (at `path`) into stack entries.
///
/// # Errors
/// The first field that is missing, extra or invalid.
pub fn build_entries(
    entries: &[DeformEntry],
    names: &Names,
    path: &FieldPath,
) -> Result<Vec<EntrySpec>, Invalid> {
    if entries.len() > MAX_ENTRIES {
        return invalid(
            path,
            format!("at most {MAX_ENTRIES} deformations, got {}", entries.len()),
        );
    }
    entries
        .iter()
        .enumerate()
        .map(|(i, e)| {
            Ok(EntrySpec {
                deformation: build_entry(e, names, &path.index(i))?,
                actualize: e.actualize.unwrap_or(false),
            })
        })
        .collect()
}

/// The fields a deformation kind allows and requires.
fn kind_params(kind: DeformKind) -> (&'static [&'static str], &'static [&'static str]) {
    match kind {
        DeformKind::Taper | DeformKind::Translation => (&["axis"], &["f", "g"]),
        DeformKind::Twist => (&["axis"], &["f"]),
        DeformKind::Bend => (&["selection", "application", "y0"], &["ymin", "ymax", "k"]),
        DeformKind::Pinch => (&["axis"], &["zmin", "zmax", "f"]),
        DeformKind::Enlt => (&[], &["transformation", "selection", "application", "f"]),
        DeformKind::Drag => (&["falloff", "exponents"], &["a", "target", "radius"]),
        DeformKind::Ffd => (
            &["origin", "s", "t", "u", "min", "max", "moves", "control"],
            &["divisions"],
        ),
        DeformKind::CylindricalFfd => (
            &[
                "origin", "s", "t", "u", "base", "up", "radius", "height", "moves", "control",
            ],
            &["divisions"],
        ),
    }
}

fn build_entry(
    e: &DeformEntry,
    names: &Names,
    path: &FieldPath,
) -> Result<DeformationSpec, Invalid> {
    let present = [
        ("axis", e.axis.is_some()),
        ("selection", e.selection.is_some()),
        ("application", e.application.is_some()),
        ("transformation", e.transformation.is_some()),
        ("f", e.f.is_some()),
        ("g", e.g.is_some()),
        ("ymin", e.ymin.is_some()),
        ("ymax", e.ymax.is_some()),
        ("y0", e.y0.is_some()),
        ("k", e.k.is_some()),
        ("zmin", e.zmin.is_some()),
        ("zmax", e.zmax.is_some()),
        ("a", e.a.is_some()),
        ("target", e.target.is_some()),
        ("radius", e.radius.is_some()),
        ("falloff", e.falloff.is_some()),
        ("exponents", e.exponents.is_some()),
        ("origin", e.origin.is_some()),
        ("s", e.s.is_some()),
        ("t", e.t.is_some()),
        ("u", e.u.is_some()),
        ("min", e.min.is_some()),
        ("max", e.max.is_some()),
        ("base", e.base.is_some()),
        ("up", e.up.is_some()),
        ("height", e.height.is_some()),
        ("divisions", e.divisions.is_some()),
        ("moves", !e.moves.is_empty()),
        ("control", !e.control.is_empty()),
    ];
    let (allowed, required) = kind_params(e.kind);
    let what = format!("kind = \"{}\"", e.kind.name());
    check_params(path, &what, &present, allowed, required)?;
    // Every required field was checked present above; these defaults are never used for them.
    let func = |name: &str, f: &Option<FunctionEntry>| match f {
        Some(f) => names.function(&path.key(name), f),
        None => Ok(FunctionSpec::constant(0.0)),
    };
    let param = |name: &str, p: &Option<ParamEntry>| match p {
        Some(p) => names.param(&path.key(name), p),
        None => Ok(Param::Value(0.0)),
    };
    let one_axis = axis(e.axis, Axis::Z);
    Ok(match e.kind {
        DeformKind::Taper => DeformationSpec::Taper {
            axis: one_axis,
            f: func("f", &e.f)?,
            g: func("g", &e.g)?,
        },
        DeformKind::Translation => DeformationSpec::Translation {
            axis: one_axis,
            f: func("f", &e.f)?,
            g: func("g", &e.g)?,
        },
        DeformKind::Twist => DeformationSpec::Twist {
            axis: one_axis,
            f: func("f", &e.f)?,
        },
        DeformKind::Pinch => DeformationSpec::Pinch {
            axis: one_axis,
            zmin: param("zmin", &e.zmin)?,
            zmax: param("zmax", &e.zmax)?,
            f: func("f", &e.f)?,
        },
        DeformKind::Bend => {
            let (selection, application) =
                (axis(e.selection, Axis::Y), axis(e.application, Axis::Z));
            if selection == application {
                return invalid(
                    &path.key("application"),
                    "must differ from the selection axis",
                );
            }
            let ymin = param("ymin", &e.ymin)?;
            DeformationSpec::Bend {
                selection,
                application,
                ymin,
                ymax: param("ymax", &e.ymax)?,
                y0: match &e.y0 {
                    Some(p) => names.param(&path.key("y0"), p)?,
                    None => ymin,
                },
                k: param("k", &e.k)?,
            }
        }
        DeformKind::Enlt => DeformationSpec::Enlt {
            kind: match e.transformation {
                Some(EnltName::Scaling) => EnltKind::Scaling,
                Some(EnltName::Rotation) => EnltKind::Rotation,
                _ => EnltKind::Translation,
            },
            selection: axis(e.selection, Axis::Y),
            application: axis(e.application, Axis::Y),
            f: func("f", &e.f)?,
        },
        DeformKind::Drag => {
            let point = |name: &str, p: &Option<[ParamEntry; 3]>| match p {
                Some(p) => names.params(&path.key(name), p),
                None => Ok([Param::Value(0.0); 3]),
            };
            let falloff = match e.falloff {
                Some(FalloffName::Convergent) => {
                    let [u, v] = match &e.exponents {
                        Some(x) => names.params(&path.key("exponents"), x)?,
                        None => [Param::Value(1.0); 2],
                    };
                    FalloffSpec::Convergent { u, v }
                }
                _ if e.exponents.is_some() => {
                    return invalid(
                        &path.key("exponents"),
                        "only used with falloff = \"convergent\"",
                    );
                }
                _ => FalloffSpec::Uniform,
            };
            DeformationSpec::PointDrag {
                a: point("a", &e.a)?,
                target: point("target", &e.target)?,
                radius: param("radius", &e.radius)?,
                falloff,
            }
        }
        DeformKind::Ffd => DeformationSpec::Ffd {
            lattice: lattice(e, path)?,
            control: build_entries(&e.control, names, &path.key("control"))?,
        },
        DeformKind::CylindricalFfd => DeformationSpec::CylindricalFfd {
            grid: cylindrical_grid(e, path)?,
            control: build_entries(&e.control, names, &path.key("control"))?,
        },
    })
}

/// `divisions`, each in `min..=MAX_LATTICE_POINTS - 1` (`min` 1; 3 for the angular points).
fn divisions(e: &DeformEntry, path: &FieldPath, min_m: usize) -> Result<[usize; 3], Invalid> {
    let d = e.divisions.unwrap_or([1, 1, 1]);
    let max = MAX_LATTICE_POINTS - 1;
    for (i, (&v, lo)) in d.iter().zip([1, min_m, 1]).enumerate() {
        if !(lo..=max).contains(&v) {
            return invalid(
                &path.key("divisions").index(i),
                format!("must be in {lo}..={max}, got {v}"),
            );
        }
    }
    Ok(d)
}

/// The frame from `origin, s, t, u`, all four required together.
fn explicit_frame(e: &DeformEntry, path: &FieldPath) -> Result<Option<Parallelepiped>, Invalid> {
    let parts = [("origin", e.origin), ("s", e.s), ("t", e.t), ("u", e.u)];
    if parts.iter().all(|(_, v)| v.is_none()) {
        return Ok(None);
    }
    let mut v = [DVec3::ZERO; 4];
    for (slot, (name, value)) in v.iter_mut().zip(parts) {
        match value {
            Some(x) => *slot = dvec3(&path.key(name), x)?,
            None => return invalid(&path.key(name), "origin, s, t and u go together"),
        }
    }
    Ok(Some(Parallelepiped {
        origin: v[0],
        s: v[1],
        t: v[2],
        u: v[3],
    }))
}

/// Applies `moves` with `set(i, j, k, current -> new)`.
fn apply_moves(
    e: &DeformEntry,
    path: &FieldPath,
    mut get: impl FnMut([usize; 3]) -> Option<DVec3>,
    mut set: impl FnMut([usize; 3], DVec3) -> bool,
) -> Result<(), Invalid> {
    for (n, m) in e.moves.iter().enumerate() {
        let at = path.key("moves").index(n);
        let Some(current) = get(m.index) else {
            return invalid(
                &at.key("index"),
                format!("{:?} is outside the lattice", m.index),
            );
        };
        let new = match (m.to, m.by) {
            (Some(to), None) => dvec3(&at.key("to"), to)?,
            (None, Some(by)) => current + dvec3(&at.key("by"), by)?,
            _ => return invalid(&at, "give exactly one of `to` and `by`"),
        };
        if !set(m.index, new) {
            return invalid(&at, "the moved point is not finite");
        }
    }
    Ok(())
}

fn lattice(e: &DeformEntry, path: &FieldPath) -> Result<Ffd, Invalid> {
    let d = divisions(e, path, 1)?;
    if (e.min.is_some() || e.max.is_some()) && [e.origin, e.s, e.t, e.u].iter().any(Option::is_some)
    {
        return invalid(
            &path.key("min"),
            "give either origin, s, t, u or min and max, not both",
        );
    }
    let frame = match (explicit_frame(e, path)?, e.min, e.max) {
        (Some(f), None, None) => f,
        (None, Some(lo), Some(hi)) => {
            let (lo, hi) = (dvec3(&path.key("min"), lo)?, dvec3(&path.key("max"), hi)?);
            if !hi.cmpgt(lo).all() {
                return invalid(
                    &path.key("max"),
                    format!("must be greater than min on every axis, got min {lo} and max {hi}"),
                );
            }
            Parallelepiped::axis_aligned(lo, hi)
        }
        _ => {
            return invalid(
                path,
                "an FFD lattice needs either origin, s, t, u or both min and max",
            )
        }
    };
    let ffd = Ffd::new(frame, d).or_else(|err| invalid(path, err.to_string()))?;
    let mut points = ffd.clone();
    apply_moves(
        e,
        path,
        |[i, j, k]| ffd.index(i, j, k).map(|x| ffd.points()[x]),
        |[i, j, k], p| points.set_point(i, j, k, p),
    )?;
    Ok(points)
}

fn cylindrical_grid(e: &DeformEntry, path: &FieldPath) -> Result<CylindricalFfd, Invalid> {
    let d = divisions(e, path, 3)?;
    let grid = match (explicit_frame(e, path)?, e.base) {
        (Some(f), None) => {
            let extra = [
                ("radius", e.radius.is_some()),
                ("height", e.height.is_some()),
                ("up", e.up.is_some()),
            ];
            if let Some((name, _)) = extra.iter().find(|(_, given)| *given) {
                return invalid(
                    &path.key(name),
                    "only used with `base` (the frame origin, s, t, u gives the grid's size)",
                );
            }
            CylindricalFfd::new(f, d)
        }
        (None, Some(base)) => {
            let radius = match &e.radius {
                Some(ParamEntry::Value(r)) if *r > 0.0 && r.is_finite() => *r,
                _ => return invalid(&path.key("radius"), "must be a positive number with `base`"),
            };
            let height = match e.height {
                Some(h) if h > 0.0 && h.is_finite() => h,
                _ => return invalid(&path.key("height"), "must be a positive number with `base`"),
            };
            let up = dvec3(&path.key("up"), e.up.unwrap_or([0.0, 0.0, 1.0]))?;
            CylindricalFfd::around(dvec3(&path.key("base"), base)?, up, radius, height, d)
        }
        (Some(_), Some(_)) => {
            return invalid(
                &path.key("base"),
                "give either origin, s, t, u or base, radius and height, not both",
            )
        }
        (None, None) => {
            return invalid(
                path,
                "a cylindrical FFD needs either origin, s, t, u or base, radius and height",
            )
        }
    }
    .or_else(|err| invalid(path, err.to_string()))?;
    let mut moved = grid.clone();
    apply_moves(
        e,
        path,
        |[i, j, k]| grid.index(i, j, k).map(|x| grid.points()[x]),
        |[i, j, k], p| moved.set_point(i, j, k, p),
    )?;
    Ok(moved)
}

/// One object's part of a hierarchy: its deformations, its parent's name and how it extends
/// its ancestors' functions.
pub struct NodeEntry<'a> {
    /// The object's name.
    pub name: &'a str,
    /// `deform`.
    pub deform: &'a [DeformEntry],
    /// `parent`.
    pub parent: Option<&'a str>,
    /// `extension`.
    pub extension: Option<ExtensionName>,
    /// The object's field path (`objects[i]`).
    pub path: FieldPath,
}

/// The hierarchy of the scene's objects (thesis 2.4.2): one node per object, each stack with
/// every time function.
///
/// # Errors
/// A bad deformation, an unknown or self parent, or parents in a cycle.
pub fn build_hierarchy(
    nodes: &[NodeEntry<'_>],
    functions: &[TimeFunction],
    names: &Names,
) -> Result<Hierarchy, Invalid> {
    // A name given to two objects maps to `None`: it cannot be a parent.
    let mut index: HashMap<&str, Option<usize>> = HashMap::new();
    for (i, n) in nodes.iter().enumerate() {
        index
            .entry(n.name)
            .and_modify(|e| *e = None)
            .or_insert(Some(i));
    }
    let mut out = Vec::with_capacity(nodes.len());
    for (i, n) in nodes.iter().enumerate() {
        let parent = match n.parent {
            None => None,
            Some(p) => match index.get(p) {
                Some(&Some(j)) if j != i => Some(j),
                Some(Some(_)) => {
                    return invalid(&n.path.key("parent"), "an object cannot follow itself")
                }
                Some(None) => {
                    return invalid(
                        &n.path.key("parent"),
                        format!("several objects are named '{p}'"),
                    )
                }
                None => return invalid(&n.path.key("parent"), format!("no object is named '{p}'")),
            },
        };
        if n.extension.is_some() && parent.is_none() {
            return invalid(&n.path.key("extension"), "needs a `parent`");
        }
        out.push(Node {
            stack: Stack {
                functions: functions.to_vec(),
                entries: build_entries(n.deform, names, &n.path.key("deform"))?,
            },
            parent,
            extension: n.extension.map(Into::into),
        });
    }
    for (i, n) in nodes.iter().enumerate() {
        let (mut at, mut hops) = (out[i].parent, 0);
        while let Some(p) = at {
            hops += 1;
            if hops > out.len() {
                return invalid(&n.path.key("parent"), "parent links form a cycle");
            }
            at = out[p].parent;
        }
    }
    Ok(Hierarchy { nodes: out })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_time_checks_stay_within_the_budget() {
        let clock = MasterClock::new(100_000, 0.0, 1.0).expect("valid clock");
        // Nothing depends on the time: frame 0 stands for all.
        assert_eq!(frames_to_check(&clock, 1000, false), vec![(0, 0.0)]);
        // 1000 resolutions a frame: 200 frames, evenly spread, the first and the last included.
        let frames = frames_to_check(&clock, 1000, true);
        assert_eq!(frames.len(), 200);
        assert_eq!(frames.first(), Some(&(0, 0.0)));
        assert_eq!(frames.last(), Some(&(99_999, 1.0)));
        assert!(frames.windows(2).all(|w| w[0].0 < w[1].0));
        // Within the budget every frame is checked.
        let short = MasterClock::new(50, 0.0, 0.98).expect("valid clock");
        assert_eq!(
            frames_to_check(&short, 4, true),
            short.ticks().collect::<Vec<_>>()
        );
        assert_eq!(frames_to_check(&clock, usize::MAX, true).len(), 2);
        let single = MasterClock::new(1, 0.5, 0.5).expect("valid clock");
        for timed in [false, true] {
            assert_eq!(frames_to_check(&single, 1000, timed), vec![(0, 0.5)]);
        }
    }
}
