//! Chains of sketch edges (thesis 2.3.1 and 3.2, step 3: "we are interested in form chains of
//! closed and opened edges"), built in object coordinates so that they are not broken at the
//! window border, each with its type and, once the visibility is known, per-piece visibility.
//!
//! A chain joins sketch edges of one object and one type (external: a contour or border for
//! the observer; internal: any other selected edge) through their shared (welded) vertices.
//! Walks start at the ends of the chain graph (vertices of odd degree), then at its other
//! junctions (even degree above two), each in increasing vertex order, then at the remaining
//! edges in increasing order (these give closed chains, traversed so that the first edge's
//! front-facing face lies on the left).
//! Where several unused edges continue a chain, the thesis' two options choose
//! ([`Continuation`]): the interior candidate is the one turning most to the left in the image
//! (counter-clockwise, y up) relative to the direction of travel, the exterior one the one
//! turning most to the right; for a silhouette travelled with the object on its left, the
//! interior candidate goes into the drawing and the exterior one stays on its outline.

use super::adjacency::NONE;
use super::layout::{class, edge_word, face_word};
use super::project::Projection;
use super::visibility::Piece;
use super::LineDrawing;

/// Which candidate continues a chain at a junction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Continuation {
    /// The leftmost turn.
    Interior,
    /// The rightmost turn.
    #[default]
    Exterior,
}

/// The type of a sketch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SketchType {
    /// A contour or border for the observer (a silhouette).
    External,
    /// Any other sketch.
    Internal,
}

impl SketchType {
    /// The type of an edge word.
    #[must_use]
    pub fn of(word: u32) -> Self {
        if (word >> edge_word::OBSERVER_SHIFT) & 3 == class::NORMAL {
            Self::Internal
        } else {
            Self::External
        }
    }
}

/// An edge of a chain, travelled from `v[0]` to `v[1]` or reversed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChainEdge {
    /// Global edge id.
    pub edge: u32,
    /// Travelled `v[1] -> v[0]`.
    pub reversed: bool,
}

/// An open or closed chain.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chain {
    /// Object index.
    pub object: u32,
    /// Its type.
    pub kind: SketchType,
    /// Its edges in order.
    pub edges: Vec<ChainEdge>,
    /// Whether it ends where it starts.
    pub closed: bool,
    /// Union of the lights that selected its edges (bit `l`).
    pub lights: u32,
}

impl Chain {
    /// Global mesh vertices along the chain (one more than edges; a closed chain repeats its
    /// start at the end).
    #[must_use]
    pub fn vertices(&self, drawing: &LineDrawing) -> Vec<u32> {
        let ends = |c: &ChainEdge| {
            let v = drawing.edges()[c.edge as usize].v;
            if c.reversed {
                [v[1], v[0]]
            } else {
                v
            }
        };
        let mut out = Vec::with_capacity(self.edges.len() + 1);
        if let Some(first) = self.edges.first() {
            out.push(ends(first)[0]);
        }
        out.extend(self.edges.iter().map(|c| ends(c)[1]));
        out
    }
}

/// Welded id (object-local) of a global vertex of `object`.
fn welded(drawing: &LineDrawing, object: usize, v: u32) -> u32 {
    let o = &drawing.objects()[object];
    o.adjacency.welded()[(v - o.offsets.vertex) as usize]
}

/// Joins the sketch edges of `edge_words` into chains (`face_words` for the front faces,
/// `projection` for the turns at junctions).
#[must_use]
pub fn build(
    drawing: &LineDrawing,
    edge_words: &[u32],
    face_words: &[u32],
    projection: &Projection,
    rule: Continuation,
) -> Vec<Chain> {
    let mut chains = Vec::new();
    for (object, lines) in drawing.objects().iter().enumerate() {
        let first = lines.offsets.edge as usize;
        let range = first..first + lines.adjacency.edges().len();
        for kind in [SketchType::External, SketchType::Internal] {
            let edges: Vec<u32> = range
                .clone()
                .filter(|&e| {
                    edge_words[e] & edge_word::SKETCH != 0 && SketchType::of(edge_words[e]) == kind
                })
                .map(|e| e as u32)
                .collect();
            let mut incident = vec![Vec::new(); lines.adjacency.welded_count()];
            for (i, &e) in edges.iter().enumerate() {
                for v in drawing.edges()[e as usize].v {
                    incident[welded(drawing, object, v) as usize].push(i);
                }
            }
            let mut walker = Walker {
                drawing,
                projection,
                edge_words,
                object,
                edges: &edges,
                incident: &incident,
                used: vec![false; edges.len()],
                rule,
            };
            // Ends first (odd degree), then other junctions, so that a chain runs through a
            // junction rather than stopping at it.
            for odd in [true, false] {
                for (w, list) in incident.iter().enumerate() {
                    if list.len() == 2 || (list.len() % 2 == 1) != odd {
                        continue;
                    }
                    while let Some(&i) = list.iter().find(|&&i| !walker.used[i]) {
                        chains.push(walker.walk(i, w as u32, kind));
                    }
                }
            }
            for (i, &e) in edges.iter().enumerate() {
                if !walker.used[i] {
                    let edge = drawing.edges()[e as usize];
                    let front = face_words[edge.faces[0] as usize] & face_word::FRONT != 0;
                    let start = if front { edge.v[0] } else { edge.v[1] };
                    let w = welded(drawing, object, start);
                    chains.push(walker.walk(i, w, kind));
                }
            }
        }
    }
    chains
}

struct Walker<'a> {
    drawing: &'a LineDrawing,
    projection: &'a Projection,
    edge_words: &'a [u32],
    object: usize,
    edges: &'a [u32],
    incident: &'a [Vec<usize>],
    used: Vec<bool>,
    rule: Continuation,
}

impl Walker<'_> {
    /// The global vertex of edge `i` at welded vertex `w`, and the one at its other end.
    fn ends_from(&self, i: usize, w: u32) -> (u32, u32) {
        let v = self.drawing.edges()[self.edges[i] as usize].v;
        if welded(self.drawing, self.object, v[0]) == w {
            (v[0], v[1])
        } else {
            (v[1], v[0])
        }
    }

    fn walk(&mut self, first: usize, start: u32, kind: SketchType) -> Chain {
        let mut chain = Chain {
            object: self.object as u32,
            kind,
            edges: Vec::new(),
            closed: false,
            lights: 0,
        };
        let (mut i, mut at) = (first, start);
        loop {
            self.used[i] = true;
            let e = self.edges[i];
            let (from, to) = self.ends_from(i, at);
            chain.edges.push(ChainEdge {
                edge: e,
                reversed: from != self.drawing.edges()[e as usize].v[0],
            });
            chain.lights |= (self.edge_words[e as usize] >> edge_word::SELECTED_SHIFT) & 0xff;
            at = welded(self.drawing, self.object, to);
            let next: Vec<usize> = self.incident[at as usize]
                .iter()
                .copied()
                .filter(|&j| !self.used[j])
                .collect();
            match next.len() {
                0 => break,
                1 => i = next[0],
                _ => i = self.choose(from, to, &next, at),
            }
        }
        chain.closed = at == start && !chain.edges.is_empty();
        chain
    }

    /// The candidate continuing the travel `from -> to` by the rule (ties to the lower edge).
    fn choose(&self, from: u32, to: u32, candidates: &[usize], at: u32) -> usize {
        let p = |v: u32| self.projection.vertex_up(v);
        let (a, b) = (p(from), p(to));
        let din = [b[0] - a[0], b[1] - a[1]];
        let turn = |j: usize| {
            let (_, other) = self.ends_from(j, at);
            let c = p(other);
            let d = [c[0] - b[0], c[1] - b[1]];
            (din[0] * d[1] - din[1] * d[0]).atan2(din[0] * d[0] + din[1] * d[1])
        };
        let mut best = candidates[0];
        let mut best_turn = turn(best);
        for &j in &candidates[1..] {
            let t = turn(j);
            let better = match self.rule {
                Continuation::Interior => t > best_turn,
                Continuation::Exterior => t < best_turn,
            };
            if better {
                best = j;
                best_turn = t;
            }
        }
        best
    }
}

/// A run of a chain with one visibility: pixel positions with their depth quantity (`1/w` for
/// perspective, view depth for parallel projections) and arc length.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Points `[x, y, depth quantity]` in pixels.
    pub points: Vec<[f64; 3]>,
    /// Global edge id of each segment (one fewer than points).
    pub edges: Vec<u32>,
    /// Faces in front (0: visible).
    pub qi: u32,
    /// Faces behind.
    pub ahead: u32,
    /// Whether the run is drawn as visible: `qi == 0` and not an `invisible_sketch` of the
    /// observer (a concave contour, hidden by its own surface).
    pub visible: bool,
    /// Whether the run continues the previous one without a gap.
    pub joined: bool,
}

/// The pieces of a sketch edge (in its `v[0] -> v[1]` direction), or `None` where it is not
/// drawn.
pub trait EdgePieces {
    /// Pieces of global edge `e`.
    fn pieces(&self, e: u32) -> Option<Vec<Piece>>;
}

/// The runs of `chain`: its edges' pieces in travel order, consecutive pieces of equal
/// visibility merged.
#[must_use]
pub fn runs(
    chain: &Chain,
    drawing: &LineDrawing,
    edge_words: &[u32],
    projection: &Projection,
    pieces: &impl EdgePieces,
) -> Vec<Run> {
    let mut out: Vec<Run> = Vec::new();
    let mut continuing = false;
    for c in &chain.edges {
        let edge = drawing.edges()[c.edge as usize];
        let Some(mut list) = pieces.pieces(c.edge) else {
            continuing = false;
            continue;
        };
        let hidden_locally = (edge_words[c.edge as usize] >> edge_word::OBSERVER_SHIFT) & 3
            == class::INVISIBLE_SKETCH;
        if c.reversed {
            list.reverse();
            for p in &mut list {
                *p = Piece {
                    t0: 1.0 - p.t1,
                    t1: 1.0 - p.t0,
                    ..*p
                };
            }
        }
        let (a, b) = if c.reversed {
            (edge.v[1], edge.v[0])
        } else {
            (edge.v[0], edge.v[1])
        };
        let point = |t: f64| {
            let (na, nb) = (projection.ndc[a as usize], projection.ndc[b as usize]);
            let q = projection.pixel(na + (nb - na) * t);
            let depth = |v: u32| {
                let d = projection.depth[v as usize];
                if projection.parallel {
                    d
                } else {
                    1.0 / d
                }
            };
            [q[0], q[1], depth(a) + (depth(b) - depth(a)) * t]
        };
        for p in list {
            let visible = p.qi == 0 && !hidden_locally;
            match out.last_mut() {
                Some(r) if continuing && (r.qi, r.ahead, r.visible) == (p.qi, p.ahead, visible) => {
                    r.points.push(point(p.t1));
                    r.edges.push(c.edge);
                }
                _ => {
                    out.push(Run {
                        points: vec![point(p.t0), point(p.t1)],
                        edges: vec![c.edge],
                        qi: p.qi,
                        ahead: p.ahead,
                        visible,
                        joined: continuing,
                    });
                }
            }
            continuing = true;
        }
    }
    out
}

/// Every edge whole and visible (modes 2 and 3 test depth in the image instead), except edges
/// with an endpoint behind the near plane.
pub struct WholeEdges<'a> {
    /// The frame's projection.
    pub projection: &'a Projection,
    /// The drawing.
    pub drawing: &'a LineDrawing,
}

impl EdgePieces for WholeEdges<'_> {
    fn pieces(&self, e: u32) -> Option<Vec<Piece>> {
        let v = self.drawing.edges().get(e as usize)?.v;
        v.iter()
            .all(|&v| self.projection.in_front[v as usize])
            .then(|| {
                vec![Piece {
                    t0: 0.0,
                    t1: 1.0,
                    qi: 0,
                    ahead: 0,
                }]
            })
    }
}

/// Pieces looked up through a [`super::visibility::Visibility`]'s slots.
pub struct QiPieces<'a> {
    /// The visibility inputs (sketch list and slots).
    pub visibility: &'a super::visibility::Visibility,
    /// The pieces of its edges.
    pub pieces: &'a super::visibility::Pieces,
}

impl EdgePieces for QiPieces<'_> {
    fn pieces(&self, e: u32) -> Option<Vec<Piece>> {
        let k = self.visibility.sketch.binary_search(&e).ok()?;
        let slot = self.visibility.slot[k];
        (slot != NONE).then(|| self.pieces.of(slot as usize))
    }
}
