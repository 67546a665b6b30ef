//! Virtual lights (thesis 2.3.2, Definitions 1-5; 3.2.1, Definitions 7-9; Appendix A.2): the
//! per-object configuration that selects which edges become sketches, and its resolution to
//! world space for one frame.
//!
//! A virtual light is a direction (non-local, at infinity) or a position (local), with a
//! diffuse or a specular illumination model and no intensity (Definition 1). Its coordinates
//! are anchored in the world, in the object (it moves with the object, the thesis' mobility
//! `SI`) or in the observer's frame (it moves with the camera); [`Source::Eye`] is the
//! observer light of the external sketches, a diffuse light at the eye (for a parallel
//! projection, at infinity along the projectors).
//!
//! For a face with normal `N` and reference point `c` (its centroid), `L` is the light's
//! direction or `position - c`, `V = eye - c`, all normalised:
//! - diffuse (Definition 2): `I = N.L = cos(theta)`;
//! - specular (Definition 3): `R = 2 (N.L) N - L`, `I = sign(R.V) |R.V|^n` (the thesis writes
//!   `cos^n(alpha)` and says `I` lies in `[-1, 1]`; the sign keeps that range for a negative
//!   cosine and a real exponent).
//!
//! A light selects an edge by [`Selection::Contour`] (Definition 8: one face visible from the
//! light, `N.L > 0`, the other not) or by [`Selection::Conditions`], the three intervals of
//! Definition 9 with Appendix A.2's operators:
//! - IC ([`Conditions::face1`], [`Conditions::face2`]): the angle `theta` in degrees between
//!   each face's normal and the light, in `[0, 180]` (the extracted text's `CARA1`/`CARA2`
//!   conditions; 90 degrees is the visibility limit);
//! - DC ([`Conditions::normals`]): the angle between the two faces' normals in degrees, signed
//!   (our reading of "a more concave or convex configuration"): positive for a convex fold,
//!   negative for a concave one, 0 for coplanar faces, so `[-180, 180]`;
//! - RC ([`Conditions::reflection`], [`Conditions::reflection_range`]): one of A.2's
//!   operations on the two faces' reflections `I1`, `I2` (e.g. `ABS(CARA1-CARA2)`), and
//!   [`Conditions::relation`], A.2's `CARA1_MENOR_CARA2` ... `INDISTINTA`.
//!
//! The thesis does not say which face of an edge is `CARA1`; we accept either assignment: an
//! edge passes when the conditions hold with (face 1, face 2) = (left, right) or
//! (right, left), so the result does not depend on the mesh's numbering.
//!
//! Each condition is a [`Condition`]: A.2's operators `>, >=, <, <=` are one bound, `LI`/`LS`
//! (lower and upper limit) both, `=` an inclusive interval of one value, `!=` its negation and
//! `NINGUNA` no bound. The lights' results are combined by [`Combination`], A.2's
//! `REFLEXION_SI/NO O/Y ...` list, folded left to right; per-edge [`EdgeAttribute`]s
//! (always/never/depends, one per light) override a light's result for chosen edges, e.g. to
//! drop the shared silhouettes of joined objects.
//!
//! Angles are compared through keys that only need the cosine, so the comparison is the same
//! on the GPU: `1 - cos(theta)` for IC and `sign(phi) (1 - cos|phi|)` for DC, both increasing
//! in the angle.

use glam::{DMat4, DVec3, Vec3};

use super::adjacency::{Adjacency, NonManifold};
use super::layout::{attribute, condition, GpuLineObject, GpuVirtualLight, MAX_LIGHTS, MAX_TERMS};
use super::LineDrawingError;
use crate::scene::Camera;

/// The illumination model of a virtual light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Illumination {
    /// `I = N.L` (the thesis' `DIFUSA`).
    Diffuse,
    /// `I = sign(R.V) |R.V|^n` (`SPECULAR`), `n >= 0` the brightness of the object.
    Specular {
        /// The exponent n.
        exponent: f64,
    },
}

/// Where a virtual light is (the thesis' `type_of_position` and coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// Non-local (`DIRECCIONAL`): the direction towards the light.
    Direction(DVec3),
    /// Local (`POSICIONAL`): a position.
    Position(DVec3),
    /// The observer: a local light at the eye, or for a parallel projection a non-local one
    /// along the projectors towards the viewer.
    Eye,
}

/// The frame a light's coordinates are given in (the thesis' `movilidad`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Anchor {
    /// World coordinates: the light stays where it is (`movilidad NO`).
    #[default]
    World,
    /// Object coordinates: the light moves with its object's transform (`movilidad SI`).
    Object,
    /// View coordinates (camera at the origin looking down -z): it moves with the observer.
    Observer,
}

/// A virtual light (Definition 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VirtualLight {
    /// Illumination model.
    pub illumination: Illumination,
    /// Direction or position.
    pub source: Source,
    /// Frame of the coordinates (ignored for [`Source::Eye`]).
    pub anchor: Anchor,
}

impl VirtualLight {
    /// The observer light: diffuse, at the eye (it gives the external sketches).
    #[must_use]
    pub fn observer() -> Self {
        Self {
            illumination: Illumination::Diffuse,
            source: Source::Eye,
            anchor: Anchor::World,
        }
    }
}

/// One bound of a [`Condition`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// The limit.
    pub value: f64,
    /// Whether the limit itself passes.
    pub inclusive: bool,
}

/// `lower < x < upper` (each bound optional, inclusive or not), negated when asked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Condition {
    /// Lower limit (`LI`, `>`, `>=`).
    pub lower: Option<Bound>,
    /// Upper limit (`LS`, `<`, `<=`).
    pub upper: Option<Bound>,
    /// Negate the result (`!=`).
    pub negate: bool,
}

impl Condition {
    /// Always true (`NINGUNA`).
    pub const ANY: Self = Self {
        lower: None,
        upper: None,
        negate: false,
    };

    /// `lo <= x <= hi`.
    #[must_use]
    pub fn between(lo: f64, hi: f64) -> Self {
        Self {
            lower: Some(Bound {
                value: lo,
                inclusive: true,
            }),
            upper: Some(Bound {
                value: hi,
                inclusive: true,
            }),
            negate: false,
        }
    }

    /// `x > v`.
    #[must_use]
    pub fn above(v: f64) -> Self {
        Self {
            lower: Some(Bound {
                value: v,
                inclusive: false,
            }),
            ..Self::ANY
        }
    }

    /// `x < v`.
    #[must_use]
    pub fn below(v: f64) -> Self {
        Self {
            upper: Some(Bound {
                value: v,
                inclusive: false,
            }),
            ..Self::ANY
        }
    }

    /// Whether `x` passes (in the condition's own units).
    #[must_use]
    pub fn holds(&self, x: f64) -> bool {
        let lower = self.lower.is_none_or(|b| {
            if b.inclusive {
                x >= b.value
            } else {
                x > b.value
            }
        });
        let upper = self.upper.is_none_or(|b| {
            if b.inclusive {
                x <= b.value
            } else {
                x < b.value
            }
        });
        (lower && upper) != self.negate
    }
}

impl std::ops::Not for Condition {
    type Output = Self;

    /// The condition negated (A.2's `!=` is the negation of `=`).
    fn not(self) -> Self {
        Self {
            negate: !self.negate,
            ..self
        }
    }
}

/// Relation between the two faces' reflections (A.2's `relation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Relation {
    /// `INDISTINTA`.
    #[default]
    Any,
    /// `CARA1_MENOR_CARA2`: `I1 < I2`.
    Less,
    /// `CARA1_MAYOR_CARA2`: `I1 > I2`.
    Greater,
    /// `CARA1_IGUAL_CARA2`: `I1 == I2`.
    Equal,
}

/// A.2's `reflection_operation` on the faces' reflections `I1`, `I2`. (A.2 lists nine; two are
/// repeats: `ABS(ABS(CARA2)-ABS(CARA1))` is [`ReflectionOp::AbsDiffOfAbs`] and
/// `ABS(CARA2-CARA1)` is [`ReflectionOp::AbsDiff`].)
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ReflectionOp {
    /// `ABS(ABS(CARA1)+ABS(CARA2))`: `|I1| + |I2|`.
    AbsSumOfAbs,
    /// `ABS(ABS(CARA1)-ABS(CARA2))`: `||I1| - |I2||`.
    AbsDiffOfAbs,
    /// `ABS(CARA1+CARA2)`: `|I1 + I2|`.
    AbsSum,
    /// `ABS(CARA1-CARA2)`: `|I1 - I2|`.
    #[default]
    AbsDiff,
    /// `CARA1+CARA2`.
    Sum,
    /// `CARA1-CARA2`.
    Diff,
    /// `CARA2-CARA1`.
    ReverseDiff,
}

impl ReflectionOp {
    /// The code the shader switches on.
    #[must_use]
    pub fn code(self) -> u32 {
        self as u32
    }
}

/// The intervals of Definition 9 (A.2's per-face and `CONJUNTA` conditions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Conditions {
    /// IC of face 1: angle between its normal and the light, degrees in `[0, 180]`.
    pub face1: Condition,
    /// IC of face 2.
    pub face2: Condition,
    /// DC: signed angle between the normals, degrees in `[-180, 180]` (convex positive).
    pub normals: Condition,
    /// Relation between `I1` and `I2`.
    pub relation: Relation,
    /// The operation on `I1`, `I2` that RC constrains.
    pub reflection: ReflectionOp,
    /// RC: the interval for the operation's value.
    pub reflection_range: Condition,
}

/// How a light selects edges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Selection {
    /// Definition 8: one face visible from the light and the other not (and every border).
    Contour,
    /// Definition 9 (borders are never selected: they have no second face).
    Conditions(Conditions),
}

/// A virtual light and how it selects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSpec {
    /// The light.
    pub light: VirtualLight,
    /// Its selection.
    pub selection: Selection,
}

impl LightSpec {
    /// The observer light selecting contours: the external sketches.
    #[must_use]
    pub fn external() -> Self {
        Self {
            light: VirtualLight::observer(),
            selection: Selection::Contour,
        }
    }
}

/// A.2's logical operator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Op {
    /// `O`.
    #[default]
    Or,
    /// `Y`.
    And,
}

/// One term of a [`Combination`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Term {
    /// Index of the light in the object's list.
    pub light: usize,
    /// `REFLEXION_SI` (true: "the light selects it") or `REFLEXION_NO` (false: "it does not").
    pub selected: bool,
}

/// `term op term op ...`, evaluated left to right.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Combination {
    /// The first term.
    pub first: Term,
    /// The following terms with the operator joining each to what comes before.
    pub rest: Vec<(Op, Term)>,
}

impl Combination {
    /// `light 0 OR light 1 OR ...` over `count` lights (the default); `None` for no lights.
    #[must_use]
    pub fn any_of(count: usize) -> Option<Self> {
        (count > 0).then(|| Self {
            first: Term {
                light: 0,
                selected: true,
            },
            rest: (1..count)
                .map(|light| {
                    (
                        Op::Or,
                        Term {
                            light,
                            selected: true,
                        },
                    )
                })
                .collect(),
        })
    }

    /// The combination of the lights' results `selected[l]`.
    #[must_use]
    pub fn eval(&self, selected: &[bool]) -> bool {
        let term = |t: &Term| selected.get(t.light).copied().unwrap_or(false) == t.selected;
        self.rest
            .iter()
            .fold(term(&self.first), |acc, (op, t)| match op {
                Op::Or => acc || term(t),
                Op::And => acc && term(t),
            })
    }
}

/// A per-edge attribute for one light (thesis 3.2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EdgeAttribute {
    /// The light's conditions decide.
    #[default]
    Depends,
    /// Always selected.
    Always,
    /// Never selected.
    Never,
}

/// Which edges an [`EdgeRule`] applies to.
#[derive(Clone, Debug, PartialEq)]
pub enum EdgeSet {
    /// Every edge.
    All,
    /// Border edges.
    Border,
    /// Edges between these mesh vertices (welded: any copy of a vertex names it).
    Pairs(Vec<[u32; 2]>),
    /// Edges whose two vertices lie in this object-space box (inclusive), in the mesh the
    /// setup was built from.
    Inside {
        /// Lower corner.
        min: Vec3,
        /// Upper corner.
        max: Vec3,
    },
}

/// Sets the attribute of some edges for one light or for all.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeRule {
    /// The edges.
    pub edges: EdgeSet,
    /// The light (`None`: every light of the object).
    pub light: Option<usize>,
    /// The attribute.
    pub attribute: EdgeAttribute,
}

/// The line-drawing configuration of one object (a scene file's `[[objects.virtual_lights]]`
/// and edge attributes map onto this; see docs/line_drawing.md).
#[derive(Clone, Debug, PartialEq)]
pub struct LineConfig {
    /// The object's virtual lights (at most [`MAX_LIGHTS`]).
    pub lights: Vec<LightSpec>,
    /// How their results combine (`None`: any of them).
    pub combination: Option<Combination>,
    /// Edge attributes, applied in order (a later rule overrides an earlier one).
    pub edge_rules: Vec<EdgeRule>,
    /// What to do with non-manifold edges.
    pub non_manifold: NonManifold,
}

impl Default for LineConfig {
    /// The external sketches only: the observer light selecting contours.
    fn default() -> Self {
        Self {
            lights: vec![LightSpec::external()],
            combination: None,
            edge_rules: Vec::new(),
            non_manifold: NonManifold::Error,
        }
    }
}

fn config_error(path: String, reason: impl Into<String>) -> LineDrawingError {
    LineDrawingError::Config {
        path,
        reason: reason.into(),
    }
}

fn finite_vec(path: String, v: DVec3, nonzero: bool) -> Result<(), LineDrawingError> {
    if !v.is_finite() {
        return Err(config_error(path, format!("{v} is not finite")));
    }
    if nonzero && v == DVec3::ZERO {
        return Err(config_error(path, "a direction must not be zero"));
    }
    Ok(())
}

fn check_condition(path: &str, c: &Condition) -> Result<(), LineDrawingError> {
    for (name, b) in [("lower", c.lower), ("upper", c.upper)] {
        if let Some(b) = b {
            if !b.value.is_finite() {
                return Err(config_error(
                    format!("{path}.{name}"),
                    format!("{} is not finite", b.value),
                ));
            }
        }
    }
    Ok(())
}

impl LineConfig {
    /// Checks the lights, the combination and the edge rules.
    ///
    /// # Errors
    /// [`LineDrawingError::Config`] naming the field (`virtual_lights[1].face1.lower`,
    /// `combination[2]`, `edge_rules[0].light`) and what is wrong.
    pub fn validate(&self) -> Result<(), LineDrawingError> {
        if self.lights.len() > MAX_LIGHTS {
            return Err(config_error(
                "virtual_lights".into(),
                format!(
                    "{} lights, at most {MAX_LIGHTS} per object",
                    self.lights.len()
                ),
            ));
        }
        for (i, spec) in self.lights.iter().enumerate() {
            let path = format!("virtual_lights[{i}]");
            match spec.light.source {
                Source::Direction(d) => finite_vec(format!("{path}.direction"), d, true)?,
                Source::Position(p) => finite_vec(format!("{path}.position"), p, false)?,
                Source::Eye => {}
            }
            if let Illumination::Specular { exponent } = spec.light.illumination {
                if !(exponent >= 0.0) || !exponent.is_finite() {
                    return Err(config_error(
                        format!("{path}.exponent"),
                        format!("must be finite and >= 0, got {exponent}"),
                    ));
                }
            }
            if let Selection::Conditions(c) = &spec.selection {
                check_condition(&format!("{path}.face1"), &c.face1)?;
                check_condition(&format!("{path}.face2"), &c.face2)?;
                check_condition(&format!("{path}.normals"), &c.normals)?;
                check_condition(&format!("{path}.reflection_range"), &c.reflection_range)?;
            }
        }
        if let Some(c) = &self.combination {
            if c.rest.len() + 1 > MAX_TERMS {
                return Err(config_error(
                    "combination".into(),
                    format!("{} terms, at most {MAX_TERMS}", c.rest.len() + 1),
                ));
            }
            let terms = std::iter::once(&c.first).chain(c.rest.iter().map(|(_, t)| t));
            for (k, t) in terms.enumerate() {
                if t.light >= self.lights.len() {
                    return Err(config_error(
                        format!("combination[{k}]"),
                        format!(
                            "light {} does not exist ({} defined)",
                            t.light,
                            self.lights.len()
                        ),
                    ));
                }
            }
        }
        for (i, rule) in self.edge_rules.iter().enumerate() {
            if let Some(l) = rule.light {
                if l >= self.lights.len() {
                    return Err(config_error(
                        format!("edge_rules[{i}].light"),
                        format!("light {l} does not exist ({} defined)", self.lights.len()),
                    ));
                }
            }
            if let EdgeSet::Inside { min, max } = &rule.edges {
                if !min.is_finite() || !max.is_finite() {
                    return Err(config_error(
                        format!("edge_rules[{i}].edges"),
                        "box corners must be finite",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The GPU record of the combination (terms only; the light range is filled by the
    /// caller).
    #[must_use]
    pub fn gpu_object(&self, first_light: u32) -> GpuLineObject {
        let combination = self
            .combination
            .clone()
            .or_else(|| Combination::any_of(self.lights.len()));
        let mut o = GpuLineObject {
            first_light,
            light_count: self.lights.len() as u32,
            ..GpuLineObject::default()
        };
        if let Some(c) = combination {
            let terms = std::iter::once((Op::Or, c.first)).chain(c.rest);
            for (k, (op, t)) in terms.enumerate().take(MAX_TERMS) {
                o.terms[k] =
                    t.light as u32 | (u32::from(t.selected) << 8) | (u32::from(op == Op::And) << 9);
                o.term_count = k as u32 + 1;
            }
        }
        o
    }

    /// The attribute word of every edge of `adjacency` (two bits per light), from the rules
    /// in order; `positions` are the mesh's (object space) for [`EdgeSet::Inside`].
    #[must_use]
    pub fn edge_attributes(&self, adjacency: &Adjacency, positions: &[Vec3]) -> Vec<u32> {
        let welded = adjacency.welded();
        let mut words = vec![0_u32; adjacency.edges().len()];
        for rule in &self.edge_rules {
            let code = match rule.attribute {
                EdgeAttribute::Depends => attribute::DEPENDS,
                EdgeAttribute::Always => attribute::ALWAYS,
                EdgeAttribute::Never => attribute::NEVER,
            };
            let lights: Vec<usize> = match rule.light {
                Some(l) => vec![l],
                None => (0..self.lights.len()).collect(),
            };
            let pairs: Vec<[u32; 2]> = match &rule.edges {
                EdgeSet::Pairs(p) => p
                    .iter()
                    .filter_map(|&[a, b]| {
                        let wa = *welded.get(a as usize)?;
                        let wb = *welded.get(b as usize)?;
                        Some([wa.min(wb), wa.max(wb)])
                    })
                    .collect(),
                _ => Vec::new(),
            };
            for (e, edge) in adjacency.edges().iter().enumerate() {
                let hit = match &rule.edges {
                    EdgeSet::All => true,
                    EdgeSet::Border => edge.is_border(),
                    EdgeSet::Pairs(_) => {
                        let [a, b] = edge.v.map(|v| welded[v as usize]);
                        pairs.contains(&[a.min(b), a.max(b)])
                    }
                    EdgeSet::Inside { min, max } => edge.v.iter().all(|&v| {
                        positions
                            .get(v as usize)
                            .is_some_and(|p| p.cmpge(*min).all() && p.cmple(*max).all())
                    }),
                };
                if hit {
                    for &l in &lights {
                        let shift = 2 * l as u32;
                        words[e] = (words[e] & !(3 << shift)) | (code << shift);
                    }
                }
            }
        }
        words
    }
}

/// `cos` of an angle in degrees, exact at multiples of 90.
fn cos_deg(a: f64) -> f64 {
    let r = a.rem_euclid(360.0);
    if r == 0.0 {
        1.0
    } else if r == 90.0 || r == 270.0 {
        0.0
    } else if r == 180.0 {
        -1.0
    } else {
        r.to_radians().cos()
    }
}

/// The IC key `1 - cos(theta)` of an angle in degrees (clamped to `[0, 180]`: below 0 every
/// face passes a lower bound, above 180 none).
#[must_use]
pub fn ic_key(degrees: f64) -> f32 {
    if degrees < 0.0 {
        -1.0
    } else if degrees > 180.0 {
        3.0
    } else {
        (1.0 - cos_deg(degrees)) as f32
    }
}

/// The DC key `sign(phi) (1 - cos|phi|)` of a signed angle in degrees (clamped to
/// `[-180, 180]`).
#[must_use]
pub fn dc_key(degrees: f64) -> f32 {
    if degrees < -180.0 {
        -3.0
    } else if degrees > 180.0 {
        3.0
    } else {
        let k = 1.0 - cos_deg(degrees.abs());
        (if degrees < 0.0 { -k } else { k }) as f32
    }
}

/// Bound keys and flags of one condition, with `key` mapping its values.
fn encode(c: &Condition, key: impl Fn(f64) -> f32) -> ([f32; 2], u32) {
    let mut flags = 0;
    let mut keys = [0.0; 2];
    if let Some(b) = c.lower {
        flags |= condition::HAS_LOWER;
        if b.inclusive {
            flags |= condition::LOWER_INCLUSIVE;
        }
        keys[0] = key(b.value);
    }
    if let Some(b) = c.upper {
        flags |= condition::HAS_UPPER;
        if b.inclusive {
            flags |= condition::UPPER_INCLUSIVE;
        }
        keys[1] = key(b.value);
    }
    if c.negate {
        flags |= condition::NEGATE;
    }
    (keys, flags)
}

/// The frame's transforms a light is resolved with.
#[derive(Clone, Copy, Debug)]
pub struct LightFrame {
    /// Object to world.
    pub object: DMat4,
    /// View to world (the inverse of the camera's view).
    pub view_to_world: DMat4,
    /// The eye (w = 1) or the direction towards the viewer (w = 0), world space.
    pub eye: [f32; 4],
}

impl LightFrame {
    /// The transforms of `camera` and an object placed by `object`.
    #[must_use]
    pub fn new(camera: &Camera, object: DMat4) -> Self {
        Self {
            object,
            view_to_world: camera.view.inverse(),
            eye: crate::gpu_scene::prepare::eye(camera),
        }
    }
}

/// `spec` resolved to world space for one frame.
#[must_use]
pub fn resolve(spec: &LightSpec, frame: &LightFrame) -> GpuVirtualLight {
    let anchor = match spec.light.anchor {
        Anchor::World => DMat4::IDENTITY,
        Anchor::Object => frame.object,
        Anchor::Observer => frame.view_to_world,
    };
    let source = match spec.light.source {
        Source::Direction(d) => anchor.transform_vector3(d).as_vec3().extend(0.0).to_array(),
        Source::Position(p) => anchor.transform_point3(p).as_vec3().extend(1.0).to_array(),
        Source::Eye => frame.eye,
    };
    let (model, exponent) = match spec.light.illumination {
        Illumination::Diffuse => (0, 0.0),
        Illumination::Specular { exponent } => (1, exponent as f32),
    };
    let mut light = GpuVirtualLight {
        source,
        exponent,
        model,
        ..GpuVirtualLight::default()
    };
    if let Selection::Conditions(c) = &spec.selection {
        light.selection = 1;
        let relation = match c.relation {
            Relation::Any => 0,
            Relation::Less => 1,
            Relation::Greater => 2,
            Relation::Equal => 3,
        };
        light.relation = relation | (c.reflection.code() << 8);
        let parts = [
            encode(&c.face1, ic_key),
            encode(&c.face2, ic_key),
            encode(&c.normals, dc_key),
            encode(&c.reflection_range, |v| v as f32),
        ];
        for (i, (keys, flags)) in parts.into_iter().enumerate() {
            light.keys[2 * i] = keys[0];
            light.keys[2 * i + 1] = keys[1];
            light.flags |= flags << (8 * i);
        }
    }
    light
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_increasing_and_exact_at_right_angles() {
        assert_eq!(ic_key(90.0), 1.0);
        assert_eq!(ic_key(0.0), 0.0);
        assert_eq!(ic_key(180.0), 2.0);
        assert_eq!(ic_key(60.0), 0.5);
        assert_eq!(dc_key(-90.0), -1.0);
        assert_eq!(dc_key(0.0), 0.0);
        let ics: Vec<f32> = (0..=180).map(|a| ic_key(f64::from(a))).collect();
        assert!(ics.windows(2).all(|w| w[0] < w[1]));
        let dcs: Vec<f32> = (-180..=180).map(|a| dc_key(f64::from(a))).collect();
        assert!(dcs.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn conditions_follow_the_operators() {
        let c = Condition::between(10.0, 20.0);
        assert!(c.holds(10.0) && c.holds(20.0) && !c.holds(9.9));
        assert!((!c).holds(25.0) && !(!c).holds(15.0));
        assert!(Condition::above(1.0).holds(1.5) && !Condition::above(1.0).holds(1.0));
        assert!(Condition::below(1.0).holds(0.5) && !Condition::below(1.0).holds(1.0));
        assert!(Condition::ANY.holds(f64::MAX));
    }

    #[test]
    fn combinations_fold_left_to_right() {
        let t = |light, selected| Term { light, selected };
        let c = Combination {
            first: t(0, true),
            rest: vec![(Op::Or, t(1, true)), (Op::And, t(2, false))],
        };
        // (l0 OR l1) AND NOT l2.
        for bits in 0..8_u32 {
            let s = [bits & 1 != 0, bits & 2 != 0, bits & 4 != 0];
            assert_eq!(c.eval(&s), (s[0] || s[1]) && !s[2], "{s:?}");
        }
        assert!(Combination::any_of(0).is_none());
        let gpu = LineConfig {
            lights: vec![LightSpec::external(); 3],
            combination: Some(c),
            ..LineConfig::default()
        }
        .gpu_object(5);
        assert_eq!(gpu.first_light, 5);
        assert_eq!(gpu.term_count, 3);
        assert_eq!(gpu.terms[..3], [0x100, 0x101, 0x202]);
    }

    #[test]
    fn bad_configurations_name_the_field() {
        let mut config = LineConfig::default();
        config.lights.push(LightSpec {
            light: VirtualLight {
                illumination: Illumination::Specular { exponent: -1.0 },
                source: Source::Direction(DVec3::Y),
                anchor: Anchor::World,
            },
            selection: Selection::Contour,
        });
        let err = config.validate().expect_err("negative exponent");
        assert!(
            err.to_string().contains("virtual_lights[1].exponent"),
            "{err}"
        );
        config.lights[1].light.illumination = Illumination::Diffuse;
        config.lights[1].light.source = Source::Direction(DVec3::ZERO);
        let err = config.validate().expect_err("zero direction");
        assert!(
            err.to_string().contains("virtual_lights[1].direction"),
            "{err}"
        );
        config.lights[1].light.source = Source::Position(DVec3::ONE);
        config.lights[1].selection = Selection::Conditions(Conditions {
            normals: Condition::above(f64::NAN),
            ..Conditions::default()
        });
        let err = config.validate().expect_err("NaN bound");
        assert!(
            err.to_string().contains("virtual_lights[1].normals.lower"),
            "{err}"
        );
        config.lights[1].selection = Selection::Contour;
        config.combination = Some(Combination {
            first: Term {
                light: 0,
                selected: true,
            },
            rest: vec![(
                Op::And,
                Term {
                    light: 4,
                    selected: true,
                },
            )],
        });
        let err = config.validate().expect_err("missing light");
        assert!(err.to_string().contains("combination[1]"), "{err}");
        config.combination = None;
        config.lights = vec![LightSpec::external(); MAX_LIGHTS + 1];
        assert!(config.validate().is_err());
    }

    #[test]
    fn lights_follow_their_anchor() {
        let object = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0));
        let view_to_world = DMat4::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let frame = LightFrame {
            object,
            view_to_world,
            eye: [0.0, 0.0, 5.0, 1.0],
        };
        let spec = |source, anchor| LightSpec {
            light: VirtualLight {
                illumination: Illumination::Diffuse,
                source,
                anchor,
            },
            selection: Selection::Contour,
        };
        let p = resolve(&spec(Source::Position(DVec3::X), Anchor::Object), &frame);
        assert_eq!(p.source, [2.0, 2.0, 3.0, 1.0]);
        let d = resolve(&spec(Source::Direction(DVec3::X), Anchor::Object), &frame);
        assert_eq!(d.source, [1.0, 0.0, 0.0, 0.0]);
        let o = resolve(&spec(Source::Direction(DVec3::X), Anchor::Observer), &frame);
        assert!((o.source[2] + 1.0).abs() < 1e-6 && o.source[3] == 0.0);
        let e = resolve(&LightSpec::external(), &frame);
        assert_eq!(e.source, [0.0, 0.0, 5.0, 1.0]);
    }
}
