//! Classification of faces and edges by the virtual lights (thesis 3.2, step 1, and 3.2.1:
//! Definitions 7-9, the per-edge attributes and the AND/OR combination): f32 CPU twin of
//! `shaders/line_drawing/classify_edges.comp` and `shaders/line_drawing/classify_faces.comp`,
//! with the same names and the same operations in the same order (no fused multiply-add;
//! square roots and powers from [`super::detmath`]), so the words are equal edge for edge.
//!
//! Per face, with corners `p0, p1, p2`: the normal `N = (p1 - p0) x (p2 - p0)` (not
//! normalised) and the centroid `c = (p0 + p1 + p2) / 3`. Per face and light (module
//! [`super::virtual_light`]): `L = source - c` (local) or the source direction; the face is
//! visible iff `N.L > 0` (Definition 7: any point of the plane gives the same sign);
//! `cos(theta) = (N.L) / (|N| |L|)` (its sign is that of `N.L`), the IC key `1 - cos(theta)`
//! and the reflection `I` of the light's model.
//!
//! Per edge with faces `F0` (running `a -> b`) and `F1`, opposite vertices `o0` and `o1`:
//! - class (3.2): `normal` if both faces have the same visibility; otherwise
//!   `visible_sketch` if the visible face is in front of the invisible one, `invisible_sketch`
//!   if behind. From the light, the visible face is in front exactly when the fold is convex,
//!   that is when the invisible face's opposite vertex lies behind the visible face's plane:
//!   `N_vis . (o_invis - a) <= 0`. A border edge has class `border`.
//! - DC key: `s = N0 . (o1 - a)` says convex (`s < 0`), concave (`s > 0`) or flat;
//!   `cos(phi) = (N0.N1) / (|N0| |N1|)`; key `+-(1 - cos(phi))`.
//! - A light selects the edge by its class (contour: any class but `normal`) or by its
//!   conditions (either assignment of the two faces to `CARA1`/`CARA2`); the edge's attribute
//!   for the light (always/never) overrides; the object's combination of the lights' results
//!   makes it a sketch. The observer's class (the eye as a diffuse light) is kept as well.
//!
//! Per face: its visibility from each light, from the observer, and `sketch_face` when one of
//! its edges is a sketch.

use super::adjacency::NONE;
use super::detmath::{rsqrt, signed_pow};
use super::layout::{
    attribute, class, condition, edge_word, face_word, GpuEdge, GpuFace, GpuLineObject,
    GpuVirtualLight, MAX_LIGHTS,
};

type V3 = [f32; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The inputs of both classification passes.
#[derive(Clone, Copy, Debug)]
pub struct ClassifyInputs<'a> {
    /// World positions, `xyz` packed, global vertex order.
    pub positions: &'a [f32],
    /// Edges.
    pub edges: &'a [GpuEdge],
    /// Faces.
    pub faces: &'a [GpuFace],
    /// Every object's lights, resolved for the frame.
    pub lights: &'a [GpuVirtualLight],
    /// Objects.
    pub objects: &'a [GpuLineObject],
    /// Eye position (w = 1) or direction towards the viewer (w = 0).
    pub eye: [f32; 4],
}

fn position(positions: &[f32], v: u32) -> V3 {
    let i = 3 * v as usize;
    [positions[i], positions[i + 1], positions[i + 2]]
}

/// A face's unnormalised normal and centroid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceGeometry {
    /// `(p1 - p0) x (p2 - p0)`.
    pub n: [f32; 3],
    /// `(p0 + p1 + p2) / 3`.
    pub c: [f32; 3],
}

/// [`FaceGeometry`] of the face with global corners `v`.
#[must_use]
pub fn face_geometry(positions: &[f32], v: [u32; 3]) -> FaceGeometry {
    let p0 = position(positions, v[0]);
    let p1 = position(positions, v[1]);
    let p2 = position(positions, v[2]);
    FaceGeometry {
        n: cross(sub(p1, p0), sub(p2, p0)),
        c: scale(add(add(p0, p1), p2), 1.0 / 3.0),
    }
}

/// `L` of a source (w = 1 position, w = 0 direction) at point `c`.
fn towards(source: [f32; 4], c: V3) -> V3 {
    let s = [source[0], source[1], source[2]];
    if source[3] != 0.0 {
        sub(s, c)
    } else {
        s
    }
}

/// A face seen from one light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceTerm {
    /// `N.L > 0` (Definition 7).
    pub visible: bool,
    /// The IC key `1 - cos(theta)`.
    pub key: f32,
    /// The reflection `I` of the light's model.
    pub intensity: f32,
}

/// The face `g` seen from `light` (`eye` for the specular model's `V`).
#[must_use]
pub fn face_term(light: &GpuVirtualLight, eye: [f32; 4], g: &FaceGeometry) -> FaceTerm {
    let l = towards(light.source, g.c);
    let d = dot(g.n, l);
    let rn = rsqrt(dot(g.n, g.n));
    let rl = rsqrt(dot(l, l));
    let cos = d * (rn * rl);
    let intensity = if light.model == 0 {
        cos
    } else {
        let r = sub(scale(scale(g.n, rn), 2.0 * cos), scale(l, rl));
        let v = towards(eye, g.c);
        let rv = dot(r, v) * rsqrt(dot(v, v));
        signed_pow(rv, light.exponent)
    };
    FaceTerm {
        visible: d > 0.0,
        key: 1.0 - cos,
        intensity,
    }
}

/// Whether the face is visible from the eye (front-facing).
#[must_use]
pub fn front(eye: [f32; 4], g: &FaceGeometry) -> bool {
    dot(g.n, towards(eye, g.c)) > 0.0
}

/// The class of an edge `a -> b` between faces `g0`, `g1` (opposite vertices `o0`, `o1`) whose
/// visibility is `vis0`, `vis1`.
fn edge_class(vis0: bool, vis1: bool, n0: V3, n1: V3, o0: V3, o1: V3, a: V3) -> u32 {
    if vis0 == vis1 {
        return class::NORMAL;
    }
    let (nv, oi) = if vis0 { (n0, o1) } else { (n1, o0) };
    if dot(nv, sub(oi, a)) > 0.0 {
        class::INVISIBLE_SKETCH
    } else {
        class::VISIBLE_SKETCH
    }
}

/// Condition `c` ([`condition`] index) of `light` on `x`.
fn holds(light: &GpuVirtualLight, c: usize, x: f32) -> bool {
    let flags = (light.flags >> (8 * c)) & 0xff;
    let (lo, hi) = (light.keys[2 * c], light.keys[2 * c + 1]);
    let mut ok = true;
    if flags & condition::HAS_LOWER != 0 {
        ok = ok
            && if flags & condition::LOWER_INCLUSIVE != 0 {
                x >= lo
            } else {
                x > lo
            };
    }
    if flags & condition::HAS_UPPER != 0 {
        ok = ok
            && if flags & condition::UPPER_INCLUSIVE != 0 {
                x <= hi
            } else {
                x < hi
            };
    }
    if flags & condition::NEGATE != 0 {
        ok = !ok;
    }
    ok
}

/// A.2's reflection operation `op` on `(i1, i2)`.
fn reflection(op: u32, i1: f32, i2: f32) -> f32 {
    match op {
        0 => i1.abs() + i2.abs(),
        1 => (i1.abs() - i2.abs()).abs(),
        2 => (i1 + i2).abs(),
        3 => (i1 - i2).abs(),
        4 => i1 + i2,
        5 => i1 - i2,
        _ => i2 - i1,
    }
}

/// The conditions of `light` with face 1 = `f1`, face 2 = `f2`.
fn assign(light: &GpuVirtualLight, f1: &FaceTerm, f2: &FaceTerm) -> bool {
    let relation = match light.relation & 0xff {
        1 => f1.intensity < f2.intensity,
        2 => f1.intensity > f2.intensity,
        3 => f1.intensity == f2.intensity,
        _ => true,
    };
    holds(light, condition::FACE1, f1.key)
        && holds(light, condition::FACE2, f2.key)
        && relation
        && holds(
            light,
            condition::REFLECTION,
            reflection(light.relation >> 8, f1.intensity, f2.intensity),
        )
}

/// The object's combination of its lights' selections (bits of `selected`).
fn combine(object: &GpuLineObject, selected: u32) -> bool {
    let mut result = false;
    for k in 0..object.term_count.min(MAX_LIGHTS as u32) as usize {
        let t = object.terms[k];
        let term = (selected >> (t & 0xff) & 1 == 1) == (t >> 8 & 1 == 1);
        result = if k == 0 {
            term
        } else if t >> 9 & 1 == 1 {
            result && term
        } else {
            result || term
        };
    }
    result
}

/// The word of edge `e` ([`edge_word`]).
#[must_use]
pub fn classify_edge(inputs: &ClassifyInputs<'_>, e: u32) -> u32 {
    let edge = &inputs.edges[e as usize];
    let object = &inputs.objects[edge.object as usize];
    let p = inputs.positions;
    let g0 = face_geometry(p, inputs.faces[edge.faces[0] as usize].v);
    let border = edge.faces[1] == NONE;
    let mut g1 = g0;
    let (mut o0, mut o1) = ([0.0; 3], [0.0; 3]);
    let a = position(p, edge.v[0]);
    let mut dc = 0.0;
    if !border {
        g1 = face_geometry(p, inputs.faces[edge.faces[1] as usize].v);
        o0 = position(p, edge.opposite[0]);
        o1 = position(p, edge.opposite[1]);
        let s = dot(g0.n, sub(o1, a));
        let cos = dot(g0.n, g1.n) * (rsqrt(dot(g0.n, g0.n)) * rsqrt(dot(g1.n, g1.n)));
        let k = 1.0 - cos;
        dc = if s < 0.0 {
            k
        } else if s > 0.0 {
            -k
        } else {
            0.0
        };
    }
    let mut word = 0;
    let mut selected = 0;
    for l in 0..object.light_count.min(MAX_LIGHTS as u32) {
        let light = &inputs.lights[(object.first_light + l) as usize];
        let t0 = face_term(light, inputs.eye, &g0);
        let (c, mut sel) = if border {
            (class::BORDER, light.selection == 0)
        } else {
            let t1 = face_term(light, inputs.eye, &g1);
            let c = edge_class(t0.visible, t1.visible, g0.n, g1.n, o0, o1, a);
            let sel = if light.selection == 0 {
                c != class::NORMAL
            } else {
                holds(light, condition::NORMALS, dc)
                    && (assign(light, &t0, &t1) || assign(light, &t1, &t0))
            };
            (c, sel)
        };
        let attr = (edge.attributes >> (2 * l)) & 3;
        if attr == attribute::ALWAYS {
            sel = true;
        } else if attr == attribute::NEVER {
            sel = false;
        }
        word |= c << (edge_word::CLASS_SHIFT + 2 * l);
        if sel {
            selected |= 1 << l;
        }
    }
    word |= selected << edge_word::SELECTED_SHIFT;
    if combine(object, selected) {
        word |= edge_word::SKETCH;
    }
    let observer = if border {
        class::BORDER
    } else {
        edge_class(
            front(inputs.eye, &g0),
            front(inputs.eye, &g1),
            g0.n,
            g1.n,
            o0,
            o1,
            a,
        )
    };
    word | (observer << edge_word::OBSERVER_SHIFT)
}

/// The word of face `f` ([`face_word`]), given every edge's word.
#[must_use]
pub fn classify_face(inputs: &ClassifyInputs<'_>, edge_words: &[u32], f: u32) -> u32 {
    let face = &inputs.faces[f as usize];
    let object = &inputs.objects[face.object as usize];
    let g = face_geometry(inputs.positions, face.v);
    let mut word = 0;
    for l in 0..object.light_count.min(MAX_LIGHTS as u32) {
        let light = &inputs.lights[(object.first_light + l) as usize];
        if face_term(light, inputs.eye, &g).visible {
            word |= 1 << (face_word::VISIBLE_SHIFT + l);
        }
    }
    if front(inputs.eye, &g) {
        word |= face_word::FRONT;
    }
    for e in face.edges {
        if e != NONE && edge_words[e as usize] & edge_word::SKETCH != 0 {
            word |= face_word::SKETCH_FACE;
        }
    }
    word
}

/// Both passes over every edge and face: `(edge words, face words)`.
#[must_use]
pub fn classify(inputs: &ClassifyInputs<'_>) -> (Vec<u32>, Vec<u32>) {
    let edges: Vec<u32> = (0..inputs.edges.len() as u32)
        .map(|e| classify_edge(inputs, e))
        .collect();
    let faces = (0..inputs.faces.len() as u32)
        .map(|f| classify_face(inputs, &edges, f))
        .collect();
    (edges, faces)
}
