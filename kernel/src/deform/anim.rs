//! Animated and hierarchical stacks (thesis 2.4.2, 2.4.3, A.3, A.4): the description of a
//! stack of deformations whose numbers are constants or values of *time functions*, driven by
//! a master clock, resolved at a time into a [`ResolvedStack`].
//!
//! - A [`Param`] is a constant or the value of time function `i` at the current time.
//! - A [`TimeFunction`] (the thesis' global, "movement" functions) is a [`FunctionSpec`]
//!   whose abscissa is the master-clock time ([`Input::Clock`], the thesis' `FUN_0`) or the
//!   value of another time function ([`Input::Function`], the thesis' `FUNCION_D`), and whose
//!   parameters may be other time functions' values: "this variation can be related to
//!   function, which itself can have its parameters variable and so on, until reaching an
//!   initial function that does not depend on other". Cycles are errors.
//! - A deformation's control functions ([`FunctionSpec`] in a [`DeformationSpec`], the
//!   thesis' local functions) are evaluated on the selection coordinate; their parameters,
//!   domain and B-spline ordinate range may be time functions' values (thesis A.4.1: the
//!   translation's B-spline has ordinates `0 .. FUN_1`).
//! - A constant transformation (thesis A.4, CONSTANTE) is a variable one with a constant
//!   control function: "a geometric transformation can be seen as a non-linear
//!   transformation of which the control function is constant" (2.4.1).
//! - [`Hierarchy`]: a child object is deformed by its own stack, then by its parent's, its
//!   grandparent's, ... each starting a fresh initial list from the points it receives; the
//!   child's [`Node::extension`] says how the ancestors' control functions extend over it
//!   (2.4.2: (a) [`Extension::Tangent`], "extend the function linearly" with the end slopes,
//!   or (b) [`Extension::Analytic`], "expand these limits"; `None` keeps them as defined).

use glam::DVec3;

use super::barr::{Bend, Pinch, Taper, Translation, Twist};
use super::control::{BSpline, ControlFunction, Domain, Extension, Shape};
use super::cylindrical::CylindricalFfd;
use super::drag::{Falloff, PointDrag};
use super::enlt::{Enlt, EnltKind};
use super::error::{finite, DeformError};
use super::ffd::Ffd;
use super::stack::{Deformation, ResolvedStack, Step};
use super::Axis;
use crate::mesh::Mesh;

/// A number of a stack: a constant, or the value of a time function at the current time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Param {
    /// A constant.
    Value(f64),
    /// The value of time function `i` (an index into [`Stack::functions`]).
    Function(usize),
}

impl From<f64> for Param {
    fn from(v: f64) -> Self {
        Self::Value(v)
    }
}

/// The time-function values a stack is resolved with.
struct Values<'a>(&'a [f64]);

impl Values<'_> {
    fn get(&self, what: &str, p: Param) -> Result<f64, DeformError> {
        match p {
            Param::Value(v) => finite(what, v),
            Param::Function(index) => match self.0.get(index) {
                Some(&v) => finite(&format!("{what} (time function {index})"), v),
                None => Err(DeformError::UnknownFunction {
                    what: what.into(),
                    index,
                    count: self.0.len(),
                }),
            },
        }
    }

    fn all(&self, what: &str, ps: &[Param]) -> Result<Vec<f64>, DeformError> {
        ps.iter().map(|&p| self.get(what, p)).collect()
    }

    fn point(&self, what: &str, p: [Param; 3]) -> Result<DVec3, DeformError> {
        Ok(DVec3::from_array(
            self.all(what, &p)?.try_into().unwrap_or([f64::NAN; 3]),
        ))
    }
}

/// A [`Shape`] with [`Param`]s.
#[derive(Clone, Debug, PartialEq)]
pub enum ShapeSpec {
    /// [`Shape::Constant`].
    Constant(Param),
    /// [`Shape::Linear`].
    Linear {
        /// Value at `tau = 0`.
        intercept: Param,
        /// Change per unit of `tau`.
        slope: Param,
    },
    /// [`Shape::Polynomial`].
    Polynomial(Vec<Param>),
    /// [`Shape::Sine`].
    Sine {
        /// Amplitude.
        amplitude: Param,
        /// Frequency.
        frequency: Param,
        /// Phase in radians.
        phase: Param,
        /// Constant added.
        shift: Param,
    },
    /// [`Shape::BSpline`], with the thesis' optional ordinate range
    /// ([`BSpline::with_ordinates`]).
    BSpline {
        /// Order 2 to 4.
        order: usize,
        /// Control values.
        values: Vec<Param>,
        /// `[min, max]` the curve's range is mapped onto.
        ordinates: Option<[Param; 2]>,
    },
}

/// A [`Domain`] with [`Param`] ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DomainSpec {
    /// Lower end.
    pub min: Param,
    /// Upper end.
    pub max: Param,
    /// Behaviour outside.
    pub extension: Extension,
}

/// A [`ControlFunction`] with [`Param`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct FunctionSpec {
    /// The formula.
    pub shape: ShapeSpec,
    /// The domain, if any.
    pub domain: Option<DomainSpec>,
}

impl FunctionSpec {
    /// `shape` without a domain.
    #[must_use]
    pub fn new(shape: ShapeSpec) -> Self {
        Self {
            shape,
            domain: None,
        }
    }

    /// The constant `c`.
    #[must_use]
    pub fn constant(c: impl Into<Param>) -> Self {
        Self::new(ShapeSpec::Constant(c.into()))
    }

    /// This function on `[min, max]` with `extension` outside.
    #[must_use]
    pub fn on(self, min: impl Into<Param>, max: impl Into<Param>, extension: Extension) -> Self {
        Self {
            domain: Some(DomainSpec {
                min: min.into(),
                max: max.into(),
                extension,
            }),
            ..self
        }
    }

    /// Every [`Param`] of the function.
    fn params(&self) -> Vec<Param> {
        let mut out = match &self.shape {
            ShapeSpec::Constant(c) => vec![*c],
            ShapeSpec::Linear { intercept, slope } => vec![*intercept, *slope],
            ShapeSpec::Polynomial(c) => c.clone(),
            ShapeSpec::Sine {
                amplitude,
                frequency,
                phase,
                shift,
            } => vec![*amplitude, *frequency, *phase, *shift],
            ShapeSpec::BSpline {
                values, ordinates, ..
            } => values
                .iter()
                .chain(ordinates.iter().flatten())
                .copied()
                .collect(),
        };
        out.extend(self.domain.iter().flat_map(|d| [d.min, d.max]));
        out
    }

    /// The control function with the parameters' values.
    fn resolve(&self, what: &str, values: &Values<'_>) -> Result<ControlFunction, DeformError> {
        let v = |p: Param| values.get(what, p);
        let shape = match &self.shape {
            ShapeSpec::Constant(c) => Shape::Constant(v(*c)?),
            ShapeSpec::Linear { intercept, slope } => Shape::Linear {
                intercept: v(*intercept)?,
                slope: v(*slope)?,
            },
            ShapeSpec::Polynomial(c) => Shape::Polynomial(values.all(what, c)?),
            ShapeSpec::Sine {
                amplitude,
                frequency,
                phase,
                shift,
            } => Shape::Sine {
                amplitude: v(*amplitude)?,
                frequency: v(*frequency)?,
                phase: v(*phase)?,
                shift: v(*shift)?,
            },
            ShapeSpec::BSpline {
                order,
                values: ys,
                ordinates,
            } => {
                let ys = values.all(what, ys)?;
                Shape::BSpline(match ordinates {
                    Some([o0, o1]) => BSpline::with_ordinates(*order, ys, [v(*o0)?, v(*o1)?])?,
                    None => BSpline::new(*order, ys)?,
                })
            }
        };
        let domain = match self.domain {
            Some(d) => Some(Domain {
                min: v(d.min)?,
                max: v(d.max)?,
                extension: d.extension,
            }),
            None => None,
        };
        let f = ControlFunction { shape, domain };
        f.validate(what)?;
        Ok(f)
    }
}

/// The abscissa of a time function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// The master-clock time (the thesis' `FUN_0`).
    Clock,
    /// The value of time function `i` (the thesis' `FUNCION_D`).
    Function(usize),
}

/// A time ("movement") function: `function(input)` (thesis 2.4.3, A.3).
#[derive(Clone, Debug, PartialEq)]
pub struct TimeFunction {
    /// The abscissa.
    pub input: Input,
    /// The function of it.
    pub function: FunctionSpec,
}

/// The master clock (thesis A.3): the global time of each frame, `frames` ticks evenly from
/// `start` to `end` (`start` alone for one frame). The thesis' main loop
/// `while (masterClock.tick()) ObtainImages` is `for (frame, time) in clock.ticks()`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MasterClock {
    /// Number of frames (at least 1).
    pub frames: u32,
    /// Time of the first frame.
    pub start: f64,
    /// Time of the last frame.
    pub end: f64,
}

impl MasterClock {
    /// A clock of `frames` frames from `start` to `end`.
    ///
    /// # Errors
    /// No frames, or a time not finite.
    pub fn new(frames: u32, start: f64, end: f64) -> Result<Self, DeformError> {
        if frames == 0 {
            return Err(DeformError::InvalidCount {
                what: "master clock frames".into(),
                requirement: "at least 1".into(),
                value: 0,
            });
        }
        finite("master clock start", start)?;
        finite("master clock end", end)?;
        Ok(Self { frames, start, end })
    }

    /// The time of `frame`: `start + (end - start) frame / (frames - 1)`; `None` past the last.
    #[must_use]
    pub fn time(&self, frame: u32) -> Option<f64> {
        match self.frames {
            _ if frame >= self.frames => None,
            1 => Some(self.start),
            n => Some(self.start + (self.end - self.start) * f64::from(frame) / f64::from(n - 1)),
        }
    }

    /// Every `(frame, time)`, in order.
    pub fn ticks(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        (0..self.frames).filter_map(|f| self.time(f).map(|t| (f, t)))
    }
}

/// A point drag's falloff with [`Param`] exponents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FalloffSpec {
    /// [`Falloff::Uniform`].
    Uniform,
    /// [`Falloff::Convergent`].
    Convergent {
        /// Exponent `u`.
        u: Param,
        /// Exponent `v`.
        v: Param,
    },
}

/// A [`Deformation`] with [`Param`]s (see each resolved type for the formulas).
#[derive(Clone, Debug, PartialEq)]
pub enum DeformationSpec {
    /// [`Taper`].
    Taper {
        /// Selection axis.
        axis: Axis,
        /// Ratio of the first perpendicular axis.
        f: FunctionSpec,
        /// Ratio of the second perpendicular axis.
        g: FunctionSpec,
    },
    /// [`Twist`].
    Twist {
        /// Selection and rotation axis.
        axis: Axis,
        /// Angle in radians.
        f: FunctionSpec,
    },
    /// [`Bend`].
    Bend {
        /// Axis of the bend region.
        selection: Axis,
        /// Axis the bend curls towards.
        application: Axis,
        /// Region start.
        ymin: Param,
        /// Region end.
        ymax: Param,
        /// Centre of bend.
        y0: Param,
        /// Bending rate (1 / radius).
        k: Param,
    },
    /// [`Translation`].
    Translation {
        /// Selection axis.
        axis: Axis,
        /// Shift of the first perpendicular axis.
        f: FunctionSpec,
        /// Shift of the second perpendicular axis.
        g: FunctionSpec,
    },
    /// [`Pinch`].
    Pinch {
        /// Selection axis.
        axis: Axis,
        /// Region start.
        zmin: Param,
        /// Region end.
        zmax: Param,
        /// Ratio.
        f: FunctionSpec,
    },
    /// [`Enlt`].
    Enlt {
        /// Translation, scaling or rotation.
        kind: EnltKind,
        /// Selection axis.
        selection: Axis,
        /// Application axis.
        application: Axis,
        /// Control function.
        f: FunctionSpec,
    },
    /// [`PointDrag`].
    PointDrag {
        /// The point `A`.
        a: [Param; 3],
        /// Its destination `A'`.
        target: [Param; 3],
        /// Radius `R`.
        radius: Param,
        /// Uniform or convergent.
        falloff: FalloffSpec,
    },
    /// [`Ffd`], whose control points are first moved by `control` (course V.6).
    Ffd {
        /// The lattice.
        lattice: Ffd,
        /// Global deformation of the control points (empty: none).
        control: Vec<EntrySpec>,
    },
    /// [`CylindricalFfd`], whose control points are first moved by `control` (course V.6).
    CylindricalFfd {
        /// The grid.
        grid: CylindricalFfd,
        /// Global deformation of the control points (empty: none).
        control: Vec<EntrySpec>,
    },
}

/// One transformation of a stack (thesis A.4: class, actualization, transformation,
/// parameters).
#[derive(Clone, Debug, PartialEq)]
pub struct EntrySpec {
    /// The transformation.
    pub deformation: DeformationSpec,
    /// Copy the final list into the initial list after it (thesis A.4, actualization SI).
    pub actualize: bool,
}

impl EntrySpec {
    /// An entry without actualization (thesis A.4.1 uses NO throughout).
    #[must_use]
    pub fn new(deformation: DeformationSpec) -> Self {
        Self {
            deformation,
            actualize: false,
        }
    }
}

/// The stack of an object: its time functions and its transformations, first to last.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stack {
    /// Time functions, referred to by index from [`Param::Function`] and [`Input::Function`].
    pub functions: Vec<TimeFunction>,
    /// The transformations, applied in order.
    pub entries: Vec<EntrySpec>,
}

impl Stack {
    /// The value of every time function at `time`, evaluated in dependency order.
    ///
    /// # Errors
    /// A reference to a missing function, a cycle, a bad parameter or a value not finite.
    pub fn time_values(&self, time: f64) -> Result<Vec<f64>, DeformError> {
        finite("time", time)?;
        let n = self.functions.len();
        let mut deps = Vec::with_capacity(n);
        for (i, tf) in self.functions.iter().enumerate() {
            let mut d: Vec<usize> = tf
                .function
                .params()
                .into_iter()
                .filter_map(|p| match p {
                    Param::Function(j) => Some(j),
                    Param::Value(_) => None,
                })
                .collect();
            if let Input::Function(j) = tf.input {
                d.push(j);
            }
            if let Some(&index) = d.iter().find(|&&j| j >= n) {
                return Err(DeformError::UnknownFunction {
                    what: format!("time function {i}"),
                    index,
                    count: n,
                });
            }
            deps.push(d);
        }
        let mut values = vec![f64::NAN; n];
        let mut done = vec![false; n];
        let mut remaining = n;
        while remaining > 0 {
            let mut progress = false;
            for i in 0..n {
                if done[i] || !deps[i].iter().all(|&j| done[j]) {
                    continue;
                }
                let what = format!("time function {i}");
                let tf = &self.functions[i];
                let x = match tf.input {
                    Input::Clock => time,
                    Input::Function(j) => values[j],
                };
                let f = tf.function.resolve(&what, &Values(&values))?;
                values[i] = finite(&what, f.value(x))?;
                done[i] = true;
                remaining -= 1;
                progress = true;
            }
            if !progress {
                let index = done.iter().position(|d| !d).unwrap_or(0);
                return Err(DeformError::FunctionCycle { index });
            }
        }
        Ok(values)
    }

    /// The stack at `time`: every parameter replaced by its value.
    ///
    /// # Errors
    /// As [`Stack::time_values`], or a deformation with a bad parameter.
    pub fn at(&self, time: f64) -> Result<ResolvedStack, DeformError> {
        let values = self.time_values(time)?;
        ResolvedStack::new(resolve_entries(&self.entries, &Values(&values))?)
    }
}

fn resolve_entries(entries: &[EntrySpec], values: &Values<'_>) -> Result<Vec<Step>, DeformError> {
    entries
        .iter()
        .enumerate()
        .map(|(i, e)| {
            Ok(Step {
                deformation: resolve(&e.deformation, i, values)?,
                actualize: e.actualize,
            })
        })
        .collect()
}

fn resolve(
    spec: &DeformationSpec,
    i: usize,
    values: &Values<'_>,
) -> Result<Deformation, DeformError> {
    let name = |what: &str| format!("entry {i} {what}");
    let f = |spec: &FunctionSpec, what: &str| spec.resolve(&name(what), values);
    let v = |p: Param, what: &str| values.get(&name(what), p);
    let control_stack =
        |control: &[EntrySpec]| ResolvedStack::new(resolve_entries(control, values)?);
    Ok(match spec {
        DeformationSpec::Taper { axis, f: ff, g } => Deformation::Taper(Taper {
            axis: *axis,
            f: f(ff, "taper f")?,
            g: f(g, "taper g")?,
        }),
        DeformationSpec::Twist { axis, f: ff } => Deformation::Twist(Twist {
            axis: *axis,
            f: f(ff, "twist f")?,
        }),
        DeformationSpec::Bend {
            selection,
            application,
            ymin,
            ymax,
            y0,
            k,
        } => Deformation::Bend(Bend {
            selection: *selection,
            application: *application,
            ymin: v(*ymin, "bend ymin")?,
            ymax: v(*ymax, "bend ymax")?,
            y0: v(*y0, "bend y0")?,
            k: v(*k, "bend k")?,
        }),
        DeformationSpec::Translation { axis, f: ff, g } => Deformation::Translation(Translation {
            axis: *axis,
            f: f(ff, "translation f")?,
            g: f(g, "translation g")?,
        }),
        DeformationSpec::Pinch {
            axis,
            zmin,
            zmax,
            f: ff,
        } => Deformation::Pinch(Pinch {
            axis: *axis,
            zmin: v(*zmin, "pinch zmin")?,
            zmax: v(*zmax, "pinch zmax")?,
            f: f(ff, "pinch f")?,
        }),
        DeformationSpec::Enlt {
            kind,
            selection,
            application,
            f: ff,
        } => Deformation::Enlt(Enlt {
            kind: *kind,
            selection: *selection,
            application: *application,
            f: f(ff, "ENLT f")?,
        }),
        DeformationSpec::PointDrag {
            a,
            target,
            radius,
            falloff,
        } => Deformation::PointDrag(PointDrag {
            a: values.point(&name("drag A"), *a)?,
            target: values.point(&name("drag A'"), *target)?,
            radius: v(*radius, "drag radius")?,
            falloff: match falloff {
                FalloffSpec::Uniform => Falloff::Uniform,
                FalloffSpec::Convergent { u, v: e } => Falloff::Convergent {
                    u: v(*u, "drag u")?,
                    v: v(*e, "drag v")?,
                },
            },
        }),
        // Without a control list the lattice is used as given (no round trip through the world).
        DeformationSpec::Ffd { lattice, control } if control.is_empty() => {
            Deformation::Ffd(lattice.clone())
        }
        DeformationSpec::Ffd { lattice, control } => {
            Deformation::Ffd(lattice.deformed_by(&control_stack(control)?)?)
        }
        DeformationSpec::CylindricalFfd { grid, control } if control.is_empty() => {
            Deformation::CylindricalFfd(grid.clone())
        }
        DeformationSpec::CylindricalFfd { grid, control } => {
            Deformation::CylindricalFfd(grid.deformed_by(&control_stack(control)?)?)
        }
    })
}

/// The mesh deformed by `stack` at master-clock `time`: positions and normals
/// (`normalize(det(J) J^-T n)`), see [`ResolvedStack::deform_mesh`].
///
/// # Errors
/// A bad stack ([`Stack::at`]) or a bad mesh ([`ResolvedStack::deform_mesh`]).
pub fn deform_mesh(mesh: &Mesh, stack: &Stack, time: f64) -> Result<Mesh, DeformError> {
    stack.at(time)?.deform_mesh(mesh)
}

/// An object of a hierarchy (thesis 2.4.2).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Node {
    /// Its own transformations.
    pub stack: Stack,
    /// The object it follows, if any (an index into [`Hierarchy::nodes`]).
    pub parent: Option<usize>,
    /// How its ancestors' control functions extend over it; `None`: as they are defined.
    pub extension: Option<Extension>,
}

/// Objects whose deformations follow their parents' (thesis 2.4.2, figure 2.13).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hierarchy {
    /// The objects.
    pub nodes: Vec<Node>,
}

impl Hierarchy {
    /// The stack that deforms object `node` at `time`: its own, then its parent's, and so on
    /// up to the root, each starting from the points the previous one produced (its initial
    /// list), the ancestors' control functions extended by the node's
    /// [`Node::extension`].
    ///
    /// # Errors
    /// A node or parent index out of range, parent links in a cycle, or a bad stack.
    pub fn at(&self, node: usize, time: f64) -> Result<ResolvedStack, DeformError> {
        let this = self.nodes.get(node).ok_or(DeformError::Hierarchy {
            node,
            reason: "no such node",
        })?;
        let mut chain = this.stack.at(time)?;
        let mut current = this;
        let mut hops = 0;
        while let Some(parent) = current.parent {
            hops += 1;
            if hops > self.nodes.len() {
                return Err(DeformError::Hierarchy {
                    node,
                    reason: "parent links form a cycle",
                });
            }
            current = self.nodes.get(parent).ok_or(DeformError::Hierarchy {
                node,
                reason: "parent index out of range",
            })?;
            let inherited = current.stack.at(time)?;
            chain = chain.then(match this.extension {
                Some(e) => inherited.extended(e),
                None => inherited,
            });
        }
        Ok(chain)
    }

    /// The mesh of object `node` deformed at `time` (see [`Hierarchy::at`]).
    ///
    /// # Errors
    /// As [`Hierarchy::at`] and [`ResolvedStack::deform_mesh`].
    pub fn deform_mesh(&self, node: usize, mesh: &Mesh, time: f64) -> Result<Mesh, DeformError> {
        self.at(node, time)?.deform_mesh(mesh)
    }
}
