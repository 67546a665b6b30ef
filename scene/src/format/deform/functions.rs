//! Time functions (`[[functions]]`, thesis 2.4.3), the control functions of deformations
//! (a constant or a table with a `shape`) and the master clock (`[animation]`, thesis A.3)
//! they run on.

use std::collections::HashMap;
use std::fmt;

use imsynth_kernel::deform::anim::{
    DomainSpec, FunctionSpec, Input, MasterClock, Param, ShapeSpec, TimeFunction,
};
use imsynth_kernel::deform::Extension;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;

use super::super::check::{check_params, invalid, Invalid};
use super::super::fixed;
use super::super::locate::FieldPath;
use super::params::{Names, ParamEntry, ParamVisitor};

/// Most frames a master clock may have.
pub const MAX_FRAMES: u32 = 100_000;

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
    #[serde(default, deserialize_with = "fixed::option")]
    pub ordinates: Option<[ParamEntry; 2]>,
    /// `[min, max]` over which `tau` runs from 0 to 1 (none: `tau = x`).
    #[serde(default, deserialize_with = "fixed::option")]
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

impl Names {
    pub(super) fn function(
        &self,
        field: &FieldPath,
        f: &FunctionEntry,
    ) -> Result<FunctionSpec, Invalid> {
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
