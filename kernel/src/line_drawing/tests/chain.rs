//! Chains: closed silhouettes of convex solids, partitions of the sketch edges, the interior
//! and exterior choices at a junction.

use glam::{DMat4, DVec3};

use crate::line_drawing::chain::{build, Chain, Continuation, SketchType};
use crate::line_drawing::layout::edge_word;
use crate::line_drawing::project::Projection;
use crate::line_drawing::test_support::{
    classified, height_field, parallel, perspective, random_closed_mesh, random_rigid, scene, Lcg,
};
use crate::line_drawing::virtual_light::{
    Condition, Conditions, EdgeAttribute, EdgeRule, EdgeSet, LightSpec, LineConfig, Selection,
    VirtualLight,
};
use crate::line_drawing::visibility::{GridSize, Visibility};
use crate::line_drawing::LineDrawing;
use crate::mesh::{sphere, subdivided_cube};

fn welded_vertices(drawing: &LineDrawing, chain: &Chain) -> Vec<u32> {
    let object = &drawing.objects()[chain.object as usize];
    chain
        .vertices(drawing)
        .iter()
        .map(|&v| object.adjacency.welded()[(v - object.offsets.vertex) as usize])
        .collect()
}

#[test]
fn external_sketches_of_a_convex_solid_form_one_visible_closed_chain() {
    let mut rng = Lcg(31);
    for case in 0..9 {
        let mesh = match case % 3 {
            0 => sphere(DVec3::ZERO, 1.0, 14, 20).expect("sphere"),
            1 => sphere(DVec3::ZERO, 1.0, 9, 7).expect("sphere"),
            _ => subdivided_cube(DVec3::ZERO, 1.5, 3, 4, 2).expect("cube"),
        };
        let shape = random_rigid(&mut rng)
            * DMat4::from_scale(DVec3::new(
                rng.range(0.5, 1.5),
                rng.range(0.5, 1.5),
                rng.range(0.5, 1.5),
            ));
        let eye = rng.unit() * rng.range(4.0, 8.0);
        let camera = if case % 4 == 1 {
            parallel(eye, DVec3::ZERO, 2.0)
        } else {
            perspective(eye, DVec3::ZERO, 64, 64)
        };
        let scene = scene(vec![(mesh, shape)], camera, 64, 64);
        let (drawing, frame, edges, faces) = classified(&scene, &[]);
        let projection = Projection::new(&frame);
        for rule in [Continuation::Interior, Continuation::Exterior] {
            let chains = build(&drawing, &edges, &faces, &projection, rule);
            assert_eq!(chains.len(), 1, "case {case}: {} chains", chains.len());
            let chain = &chains[0];
            assert!(chain.closed, "case {case}");
            assert_eq!(chain.kind, SketchType::External);
            let sketches = edges.iter().filter(|w| *w & edge_word::SKETCH != 0).count();
            assert_eq!(chain.edges.len(), sketches);
            let w = welded_vertices(&drawing, chain);
            assert_eq!(w.first(), w.last());
            let mut inner = w[..w.len() - 1].to_vec();
            inner.sort_unstable();
            inner.dedup();
            assert_eq!(inner.len(), w.len() - 1, "a simple loop");
        }
        let vis = Visibility::new(&drawing, &projection, &edges, GridSize::Auto).expect("vis");
        let pieces = vis.pieces(&vis.count_events());
        for i in 0..vis.edges.len() {
            for p in pieces.of(i) {
                assert_eq!(
                    (p.qi, p.ahead),
                    (0, 0),
                    "case {case}: a convex outline is visible"
                );
            }
        }
    }
}

#[test]
fn chains_partition_the_sketch_edges() {
    let mut rng = Lcg(4);
    for case in 0..6 {
        let objects = vec![
            (random_closed_mesh(case, &mut rng), random_rigid(&mut rng)),
            (
                height_field(8, &mut rng, 0.3),
                DMat4::from_translation(DVec3::new(0.0, -1.5, 0.0)),
            ),
        ];
        let crease = LightSpec {
            light: VirtualLight::observer(),
            selection: Selection::Conditions(Conditions {
                normals: !Condition::between(-12.0, 12.0),
                ..Conditions::default()
            }),
        };
        let config = LineConfig {
            lights: vec![LightSpec::external(), crease],
            ..LineConfig::default()
        };
        let camera = perspective(rng.unit() * 6.0, DVec3::ZERO, 64, 64);
        let scene = scene(objects, camera, 64, 64);
        let (drawing, frame, edges, faces) = classified(&scene, &[config.clone(), config]);
        let projection = Projection::new(&frame);
        let chains = build(
            &drawing,
            &edges,
            &faces,
            &projection,
            Continuation::Interior,
        );
        let mut seen = vec![0; edges.len()];
        let mut kinds = [0; 2];
        for chain in &chains {
            assert!(!chain.edges.is_empty());
            kinds[usize::from(chain.kind == SketchType::Internal)] += 1;
            let w = welded_vertices(&drawing, chain);
            assert_eq!(chain.closed, w.first() == w.last());
            for (k, c) in chain.edges.iter().enumerate() {
                seen[c.edge as usize] += 1;
                let word = edges[c.edge as usize];
                assert_eq!(SketchType::of(word), chain.kind);
                assert_eq!(drawing.edges()[c.edge as usize].object, chain.object);
                // Consecutive edges meet in a welded vertex (their mesh vertices may be
                // copies at a seam).
                let object = &drawing.objects()[chain.object as usize];
                let weld = |v: u32| object.adjacency.welded()[(v - object.offsets.vertex) as usize];
                let v = drawing.edges()[c.edge as usize].v.map(weld);
                let (a, b) = if c.reversed {
                    (v[1], v[0])
                } else {
                    (v[0], v[1])
                };
                assert_eq!((w[k], w[k + 1]), (a, b));
                assert_ne!(chain.lights & (word >> edge_word::SELECTED_SHIFT), 0);
            }
        }
        for (e, &w) in edges.iter().enumerate() {
            assert_eq!(seen[e], u32::from(w & edge_word::SKETCH != 0), "edge {e}");
        }
        assert!(kinds[0] > 0 && kinds[1] > 0, "{kinds:?}");
    }
}

#[test]
fn junctions_continue_by_the_interior_or_the_exterior_candidate() {
    // A flat 2 x 2 grid in the plane y = 0 whose four edges around the centre are sketches
    // (a plus sign). Seen from above with +z up in the image, a walk arriving at the centre
    // from x = -1 travels towards the image's left; the leftmost turn goes to z = -1, the
    // rightmost to z = +1. Seen from below (+z still up) the image is mirrored.
    let mut rng = Lcg(0);
    let mut mesh = height_field(2, &mut rng, 0.0);
    for p in &mut mesh.positions {
        p.y = 0.0;
    }
    // Mesh vertex (i, j) is at x = i - 1, z = j - 1, index 3 j + i.
    let centre = 4;
    let rules = vec![
        EdgeRule {
            edges: EdgeSet::All,
            light: None,
            attribute: EdgeAttribute::Never,
        },
        EdgeRule {
            edges: EdgeSet::Pairs(vec![[centre, 1], [centre, 3], [centre, 5], [centre, 7]]),
            light: None,
            attribute: EdgeAttribute::Always,
        },
    ];
    let config = LineConfig {
        edge_rules: rules,
        ..LineConfig::default()
    };
    for (eye, left_target) in [(3.0, 1), (-3.0, 7)] {
        let camera = perspective(DVec3::new(0.0, eye, 0.0), DVec3::ZERO, 32, 32);
        let scene = scene(vec![(mesh.clone(), DMat4::IDENTITY)], camera, 32, 32);
        let (drawing, frame, edges, faces) = classified(&scene, std::slice::from_ref(&config));
        let projection = Projection::new(&frame);
        for (rule, target) in [
            (Continuation::Interior, left_target),
            (Continuation::Exterior, 8 - left_target),
        ] {
            let chains = build(&drawing, &edges, &faces, &projection, rule);
            assert_eq!(chains.len(), 2);
            let first = chains[0].vertices(&drawing);
            // Welded ids follow first use: vertex 3 (x = -1, z = 0) is the lowest endpoint.
            assert_eq!(first, vec![3, centre, target], "eye y = {eye}, {rule:?}");
            assert!(!chains[0].closed && !chains[1].closed);
        }
    }
}
