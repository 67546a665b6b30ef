//! `deform = [...]` lists: one entry per Barr deformation, extended non-linear
//! transformation, point drag or free-form deformation, checked field by field and converted to
//! stack entries; and the load-time resolution of whole stacks.

use std::fmt;

use imsynth_kernel::deform::anim::{
    DeformationSpec, EntrySpec, FalloffSpec, FunctionSpec, MasterClock, Param,
};
use imsynth_kernel::deform::enlt::EnltKind;
use imsynth_kernel::deform::{Axis, DeformError, Stack};
use serde::Deserialize;

use super::super::check::{check_params, invalid, Invalid};
use super::super::file::AxisName;
use super::super::fixed;
use super::super::locate::FieldPath;
use super::functions::FunctionEntry;
use super::lattices::{cylindrical_grid, lattice, MoveEntry};
use super::params::{Names, ParamEntry};

/// Most entries in one `deform` list (and in one lattice's `control` list).
pub const MAX_ENTRIES: usize = 1024;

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
    #[serde(default, deserialize_with = "fixed::option")]
    pub a: Option<[ParamEntry; 3]>,
    /// Drag: its destination `A'`.
    #[serde(default, deserialize_with = "fixed::option")]
    pub target: Option<[ParamEntry; 3]>,
    /// Drag: radius `R`; cylindrical FFD: radius of the cylinder.
    pub radius: Option<ParamEntry>,
    /// Drag: uniform (default) or convergent.
    pub falloff: Option<FalloffName>,
    /// Drag, convergent: `[u, v]` (default `[1, 1]`).
    #[serde(default, deserialize_with = "fixed::option")]
    pub exponents: Option<[ParamEntry; 2]>,
    /// Lattice origin `P0`.
    #[serde(default, deserialize_with = "fixed::option")]
    pub origin: Option<[f64; 3]>,
    /// Lattice edge `S` (FFD: the whole edge; cylindrical: one radial step).
    #[serde(default, deserialize_with = "fixed::option")]
    pub s: Option<[f64; 3]>,
    /// Lattice edge `T`.
    #[serde(default, deserialize_with = "fixed::option")]
    pub t: Option<[f64; 3]>,
    /// Lattice edge `U`.
    #[serde(default, deserialize_with = "fixed::option")]
    pub u: Option<[f64; 3]>,
    /// FFD: axis-aligned box corner (instead of `origin`, `s`, `t`, `u`).
    #[serde(default, deserialize_with = "fixed::option")]
    pub min: Option<[f64; 3]>,
    /// FFD: the opposite corner.
    #[serde(default, deserialize_with = "fixed::option")]
    pub max: Option<[f64; 3]>,
    /// Cylindrical FFD: centre of the base (instead of `origin`, `s`, `t`, `u`).
    #[serde(default, deserialize_with = "fixed::option")]
    pub base: Option<[f64; 3]>,
    /// Cylindrical FFD: direction of the cylinder's axis (with `base`; default +z).
    #[serde(default, deserialize_with = "fixed::option")]
    pub up: Option<[f64; 3]>,
    /// Cylindrical FFD: height of the cylinder (with `base`).
    pub height: Option<f64>,
    /// `[l, m, n]`: FFD divisions (Bernstein degrees); cylindrical: radial layers, angular
    /// points, height layers.
    #[serde(default, deserialize_with = "fixed::option")]
    pub divisions: Option<[usize; 3]>,
    /// Control points moved.
    #[serde(default)]
    pub moves: Vec<MoveEntry>,
    /// Course V.6: a deformation list applied to the control points first.
    #[serde(default)]
    pub control: Vec<DeformEntry>,
}

fn axis(a: Option<AxisName>, default: Axis) -> Axis {
    match a {
        Some(AxisName::X) => Axis::X,
        Some(AxisName::Y) => Axis::Y,
        Some(AxisName::Z) => Axis::Z,
        None => default,
    }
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
