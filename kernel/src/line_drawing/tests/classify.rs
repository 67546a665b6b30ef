//! The classification against independent `f64` geometry.

use glam::{DMat4, DVec3, Vec3};

use crate::line_drawing::adjacency::NONE;
use crate::line_drawing::classify::{face_geometry, face_term};
use crate::line_drawing::layout::{class, edge_word, face_word, GpuVirtualLight};
use crate::line_drawing::test_support::{
    bumpy, classified, corners, height_field, normal64, parallel, perspective, random_closed_mesh,
    random_rigid, scene, Lcg,
};
use crate::line_drawing::virtual_light::{
    Anchor, Combination, Condition, Conditions, EdgeAttribute, EdgeRule, EdgeSet, Illumination,
    LightSpec, LineConfig, Op, ReflectionOp, Selection, Source, Term, VirtualLight,
};
use crate::line_drawing::{world_position, Frame, LineDrawing, LineDrawingError};
use crate::mesh::{sphere, torus, unit_cube};

/// Whether face `f` faces the eye, `None` when too close to edge-on to tell in `f32`.
fn front64(drawing: &LineDrawing, frame: &Frame, f: u32) -> Option<bool> {
    let p = corners(drawing, frame, f);
    let n = normal64(p);
    let c = (p[0] + p[1] + p[2]) / 3.0;
    let e = DVec3::new(
        f64::from(frame.eye[0]),
        f64::from(frame.eye[1]),
        f64::from(frame.eye[2]),
    );
    let v = if frame.eye[3] != 0.0 { e - c } else { e };
    let s = n.dot(v) / (n.length() * v.length());
    (s.abs() > 1e-4).then_some(s > 0.0)
}

fn observer_class(word: u32) -> u32 {
    (word >> edge_word::OBSERVER_SHIFT) & 3
}

#[test]
fn external_sketches_are_the_edges_with_exactly_one_front_face() {
    let mut rng = Lcg(11);
    for case in 0..12 {
        let mesh = random_closed_mesh(case, &mut rng);
        let eye = rng.unit() * rng.range(3.0, 6.0);
        let camera = if case % 4 == 3 {
            parallel(eye, DVec3::ZERO, 2.0)
        } else {
            perspective(eye, DVec3::ZERO, 64, 64)
        };
        let scene = scene(vec![(mesh, random_rigid(&mut rng))], camera, 64, 64);
        let (drawing, frame, edges, faces) = classified(&scene, &[]);
        let mut external = 0;
        for (e, edge) in drawing.edges().iter().enumerate() {
            let [Some(f0), Some(f1)] = edge.faces.map(|f| front64(&drawing, &frame, f)) else {
                continue;
            };
            let expected = f0 != f1;
            let word = edges[e];
            assert_eq!(
                observer_class(word) != class::NORMAL,
                expected,
                "case {case} edge {e}"
            );
            assert_eq!(
                word & edge_word::SKETCH != 0,
                expected,
                "case {case} edge {e}"
            );
            external += usize::from(expected);
        }
        assert!(
            external > 8,
            "case {case}: only {external} silhouette edges"
        );
        for (f, &word) in faces.iter().enumerate() {
            if let Some(front) = front64(&drawing, &frame, f as u32) {
                assert_eq!(word & face_word::FRONT != 0, front, "case {case} face {f}");
            }
        }
    }
}

/// Whether the segment from the eye to `q` crosses triangle `t` (Moller-Trumbore in `f64`).
fn segment_hits(eye: DVec3, q: DVec3, t: [DVec3; 3]) -> bool {
    let d = q - eye;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-14 {
        return false;
    }
    let s = eye - t[0];
    let u = s.dot(p) / det;
    let qv = s.cross(e1);
    let v = d.dot(qv) / det;
    let h = e2.dot(qv) / det;
    u > 0.0 && v > 0.0 && u + v < 1.0 && h > 0.0 && h < 1.0
}

#[test]
fn a_contour_is_a_visible_sketch_iff_its_visible_face_is_in_front() {
    // From the observer (a perspective eye), "in front" is tested directly: the segment from
    // the eye to a point of the invisible face next to the edge crosses the visible face.
    let mut rng = Lcg(5);
    let mut counts = [0; 3];
    for case in 0..8 {
        let mesh = height_field(14, &mut rng, 0.25);
        let eye = DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(0.4, 1.5),
            rng.range(2.0, 3.0),
        );
        let camera = perspective(eye, DVec3::ZERO, 64, 64);
        let scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, 64, 64);
        let (drawing, frame, edges, _) = classified(&scene, &[]);
        for (e, edge) in drawing.edges().iter().enumerate() {
            if edge.is_border() {
                assert_eq!(observer_class(edges[e]), class::BORDER);
                continue;
            }
            let [Some(f0), Some(f1)] = edge.faces.map(|f| front64(&drawing, &frame, f)) else {
                continue;
            };
            if f0 == f1 {
                continue;
            }
            let (vis, inv) = if f0 { (0, 1) } else { (1, 0) };
            let a = world_position(&frame, edge.v[0]).as_dvec3();
            let b = world_position(&frame, edge.v[1]).as_dvec3();
            let o = world_position(&frame, edge.opposite[inv]).as_dvec3();
            // Close enough to the edge that its projection falls inside the visible face's even when
            // that face is nearly edge-on.
            let q = (a + b) / 2.0 + ((o - (a + b) / 2.0) * 1e-6);
            let in_front = segment_hits(eye, q, corners(&drawing, &frame, edge.faces[vis]));
            let expected = if in_front {
                class::VISIBLE_SKETCH
            } else {
                class::INVISIBLE_SKETCH
            };
            assert_eq!(observer_class(edges[e]), expected, "case {case} edge {e}");
            counts[expected as usize] += 1;
        }
    }
    assert!(counts[1] > 10 && counts[2] > 10, "{counts:?}");
}

/// Signed angle between the normals of an interior edge's faces in degrees (convex positive),
/// `None` too close to flat to have a sign.
fn dihedral64(drawing: &LineDrawing, frame: &Frame, e: usize) -> Option<f64> {
    let edge = drawing.edges()[e];
    let n0 = normal64(corners(drawing, frame, edge.faces[0]));
    let n1 = normal64(corners(drawing, frame, edge.faces[1]));
    let angle = n0.cross(n1).length().atan2(n0.dot(n1)).to_degrees();
    let a = world_position(frame, edge.v[0]).as_dvec3();
    let o1 = world_position(frame, edge.opposite[1]).as_dvec3();
    let s = n0.normalize().dot((o1 - a).normalize());
    (s.abs() > 1e-5 && angle > 1e-3).then_some(if s < 0.0 { angle } else { -angle })
}

fn crease_light(lo: f64, hi: f64) -> LightSpec {
    LightSpec {
        light: VirtualLight::observer(),
        selection: Selection::Conditions(Conditions {
            normals: Condition::between(lo, hi),
            ..Conditions::default()
        }),
    }
}

#[test]
fn a_crease_is_selected_iff_its_dihedral_angle_is_in_dc() {
    let mut rng = Lcg(23);
    let mut hits = [0; 2];
    for case in 0..24 {
        let mesh = height_field(10, &mut rng, 0.3);
        let lo = rng.range(-90.0, 30.0);
        let hi = lo + rng.range(5.0, 90.0);
        let config = LineConfig {
            lights: vec![crease_light(lo, hi)],
            ..LineConfig::default()
        };
        let camera = perspective(DVec3::new(0.3, 2.0, 3.0), DVec3::ZERO, 32, 32);
        let scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, 32, 32);
        let (drawing, frame, edges, _) = classified(&scene, &[config]);
        for (e, edge) in drawing.edges().iter().enumerate() {
            let selected = edges[e] & edge_word::SKETCH != 0;
            if edge.is_border() {
                assert!(!selected, "conditions never select a border");
                continue;
            }
            let Some(phi) = dihedral64(&drawing, &frame, e) else {
                continue;
            };
            if (phi - lo).abs() < 1e-2 || (phi - hi).abs() < 1e-2 {
                continue;
            }
            let expected = phi >= lo && phi <= hi;
            assert_eq!(
                selected, expected,
                "case {case} edge {e}: {phi} in [{lo}, {hi}]"
            );
            hits[usize::from(expected)] += 1;
        }
    }
    assert!(hits[0] > 100 && hits[1] > 100, "{hits:?}");
}

fn sketch_set(edges: &[u32]) -> Vec<bool> {
    edges.iter().map(|w| w & edge_word::SKETCH != 0).collect()
}

#[test]
fn and_or_combinations_behave_as_sets() {
    let mut rng = Lcg(41);
    let lights = vec![
        LightSpec::external(),
        LightSpec {
            light: VirtualLight {
                illumination: Illumination::Diffuse,
                source: Source::Direction(DVec3::new(0.3, 1.0, -0.2)),
                anchor: Anchor::World,
            },
            selection: Selection::Contour,
        },
        crease_light(15.0, 180.0),
    ];
    let mesh = bumpy(
        &torus(DVec3::ZERO, 0.6, 1.4, 24, 12).expect("torus"),
        &mut rng,
        0.1,
    );
    let camera = perspective(DVec3::new(1.0, 2.5, 3.5), DVec3::ZERO, 48, 48);
    let scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, 48, 48);
    let single: Vec<Vec<bool>> = lights
        .iter()
        .map(|&l| {
            let config = LineConfig {
                lights: vec![l],
                ..LineConfig::default()
            };
            sketch_set(&classified(&scene, &[config]).2)
        })
        .collect();
    for s in &single {
        let n = s.iter().filter(|&&b| b).count();
        assert!(n > 5 && n < s.len() / 2, "{n} of {}", s.len());
    }
    let t = |light, selected| Term { light, selected };
    let combinations = [
        Combination {
            first: t(0, true),
            rest: vec![(Op::Or, t(1, true))],
        },
        Combination {
            first: t(0, true),
            rest: vec![(Op::And, t(2, true))],
        },
        Combination {
            first: t(1, true),
            rest: vec![(Op::And, t(0, false)), (Op::Or, t(2, true))],
        },
        Combination {
            first: t(2, false),
            rest: vec![(Op::And, t(1, false))],
        },
    ];
    for c in combinations {
        let config = LineConfig {
            lights: lights.clone(),
            combination: Some(c.clone()),
            ..LineConfig::default()
        };
        let edges = classified(&scene, &[config]).2;
        for (e, &word) in edges.iter().enumerate() {
            let member = [single[0][e], single[1][e], single[2][e]];
            for (l, &m) in member.iter().enumerate() {
                assert_eq!(word >> (edge_word::SELECTED_SHIFT + l as u32) & 1 == 1, m);
            }
            assert_eq!(
                word & edge_word::SKETCH != 0,
                c.eval(&member),
                "{c:?} edge {e}"
            );
        }
    }
}

#[test]
fn angle_conditions_at_90_degrees_are_the_contour() {
    // IC "face 1 below 90, face 2 at least 90" selects exactly the contour of the light.
    let mut rng = Lcg(3);
    let source = Source::Direction(rng.unit());
    let light = VirtualLight {
        illumination: Illumination::Diffuse,
        source,
        anchor: Anchor::Object,
    };
    let contour = LineConfig {
        lights: vec![LightSpec {
            light,
            selection: Selection::Contour,
        }],
        ..LineConfig::default()
    };
    let by_angles = LineConfig {
        lights: vec![LightSpec {
            light,
            selection: Selection::Conditions(Conditions {
                face1: Condition::below(90.0),
                face2: !Condition::below(90.0),
                ..Conditions::default()
            }),
        }],
        ..LineConfig::default()
    };
    let mesh = random_closed_mesh(0, &mut rng);
    let camera = perspective(DVec3::new(0.0, 1.0, 4.0), DVec3::ZERO, 32, 32);
    let scene = scene(vec![(mesh, random_rigid(&mut rng))], camera, 32, 32);
    let a = sketch_set(&classified(&scene, &[contour]).2);
    let b = sketch_set(&classified(&scene, &[by_angles]).2);
    assert_eq!(a, b);
    assert!(a.iter().filter(|&&s| s).count() > 10);
}

/// The diffuse reflection `N.L` of a face in `f64`.
fn diffuse64(p: [DVec3; 3], l: DVec3) -> f64 {
    normal64(p).normalize().dot(l.normalize())
}

#[test]
fn reflection_differences_select_by_rc() {
    let mut rng = Lcg(9);
    let dir = DVec3::new(0.5, 1.0, 0.2);
    let threshold = 0.08;
    let config = LineConfig {
        lights: vec![LightSpec {
            light: VirtualLight {
                illumination: Illumination::Diffuse,
                source: Source::Direction(dir),
                anchor: Anchor::World,
            },
            selection: Selection::Conditions(Conditions {
                reflection: ReflectionOp::AbsDiff,
                reflection_range: Condition::above(threshold),
                ..Conditions::default()
            }),
        }],
        ..LineConfig::default()
    };
    let mesh = height_field(12, &mut rng, 0.2);
    let camera = perspective(DVec3::new(0.0, 2.0, 3.0), DVec3::ZERO, 32, 32);
    let scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, 32, 32);
    let (drawing, frame, edges, _) = classified(&scene, &[config]);
    let mut hits = [0; 2];
    for (e, edge) in drawing.edges().iter().enumerate() {
        if edge.is_border() {
            continue;
        }
        let i = edge
            .faces
            .map(|f| diffuse64(corners(&drawing, &frame, f), dir));
        let d = (i[0] - i[1]).abs();
        if (d - threshold).abs() < 1e-5 {
            continue;
        }
        let expected = d > threshold;
        assert_eq!(edges[e] & edge_word::SKETCH != 0, expected, "edge {e}: {d}");
        hits[usize::from(expected)] += 1;
    }
    assert!(hits[0] > 20 && hits[1] > 20, "{hits:?}");
}

#[test]
fn face_terms_follow_the_illumination_models() {
    let mut rng = Lcg(77);
    for _ in 0..200 {
        let p: [DVec3; 3] = [rng.unit(), rng.unit(), rng.unit()];
        let positions: Vec<f32> = p.iter().flat_map(|q| q.as_vec3().to_array()).collect();
        let g = face_geometry(&positions, [0, 1, 2]);
        let p32 = p.map(|q| q.as_vec3().as_dvec3());
        let n = normal64(p32).normalize();
        let c = (p32[0] + p32[1] + p32[2]) / 3.0;
        let light_pos = rng.unit() * 3.0;
        let eye = rng.unit() * 4.0;
        let exponent = rng.range(1.0, 40.0);
        let l = (light_pos.as_vec3().as_dvec3() - c).normalize();
        let v = (eye.as_vec3().as_dvec3() - c).normalize();
        let r = 2.0 * n.dot(l) * n - l;
        let rv = r.dot(v);
        let expected = [n.dot(l), rv.signum() * rv.abs().powf(exponent)];
        for (model, want) in expected.into_iter().enumerate() {
            let light = GpuVirtualLight {
                source: light_pos.as_vec3().extend(1.0).to_array(),
                exponent: exponent as f32,
                model: model as u32,
                ..GpuVirtualLight::default()
            };
            let t = face_term(&light, eye.as_vec3().extend(1.0).to_array(), &g);
            let tol = if model == 0 {
                1e-5
            } else {
                1e-4 * (1.0 + exponent)
            };
            assert!(
                (f64::from(t.intensity) - want).abs() < tol,
                "{model}: {} vs {want}",
                t.intensity
            );
            if n.dot(l).abs() > 1e-5 {
                assert_eq!(t.visible, n.dot(l) > 0.0);
            }
            assert!((f64::from(t.key) - (1.0 - n.dot(l))).abs() < 1e-5);
        }
    }
}

#[test]
fn edge_attributes_override_a_light() {
    // Two cubes joined along x = 0.5: the joint face's edges are marked "never".
    let cube = unit_cube();
    let camera = perspective(DVec3::new(1.5, 2.0, 3.0), DVec3::new(0.5, 0.0, 0.0), 32, 32);
    let objects = vec![
        (cube.clone(), DMat4::IDENTITY),
        (cube, DMat4::from_translation(DVec3::X)),
    ];
    let scene = scene(objects, camera, 32, 32);
    let joint = |x: f32| EdgeRule {
        edges: EdgeSet::Inside {
            min: Vec3::new(x, -1.0, -1.0),
            max: Vec3::new(x, 1.0, 1.0),
        },
        light: None,
        attribute: EdgeAttribute::Never,
    };
    let plain = sketch_set(&classified(&scene, &[]).2);
    let configs = [
        LineConfig {
            edge_rules: vec![joint(0.5)],
            ..LineConfig::default()
        },
        LineConfig {
            edge_rules: vec![joint(-0.5)],
            ..LineConfig::default()
        },
    ];
    let (drawing, frame, edges, _) = classified(&scene, &configs);
    let joined = sketch_set(&edges);
    let mut dropped = 0;
    for (e, edge) in drawing.edges().iter().enumerate() {
        let on_joint = edge
            .v
            .iter()
            .all(|&v| (world_position(&frame, v).x - 0.5).abs() < 1e-6);
        if on_joint {
            assert!(!joined[e]);
            dropped += usize::from(plain[e]);
        } else {
            assert_eq!(joined[e], plain[e]);
        }
    }
    assert!(dropped >= 2, "the joint had silhouettes to drop");
    // "always" selects an edge the light would not.
    let hidden = plain.iter().position(|&s| !s).expect("a non-sketch edge") as u32;
    let edge = drawing.edges()[hidden as usize];
    let object = edge.object as usize;
    let base = drawing.objects()[object].offsets.vertex;
    let always = LineConfig {
        edge_rules: vec![EdgeRule {
            edges: EdgeSet::Pairs(vec![edge.v.map(|v| v - base)]),
            light: Some(0),
            attribute: EdgeAttribute::Always,
        }],
        ..LineConfig::default()
    };
    let mut configs = vec![LineConfig::default(), LineConfig::default()];
    configs[object] = always;
    let forced = sketch_set(&classified(&scene, &configs).2);
    for e in 0..plain.len() {
        assert_eq!(forced[e], plain[e] || e == hidden as usize);
    }
}

#[test]
fn borders_are_contours_of_every_light() {
    let mut rng = Lcg(1);
    let mesh = height_field(6, &mut rng, 0.2);
    let camera = perspective(DVec3::new(0.0, 2.0, 3.0), DVec3::ZERO, 32, 32);
    let scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, 32, 32);
    let config = LineConfig {
        lights: vec![
            LightSpec::external(),
            LightSpec {
                light: VirtualLight {
                    illumination: Illumination::Specular { exponent: 8.0 },
                    source: Source::Position(DVec3::new(0.0, 3.0, 0.0)),
                    anchor: Anchor::Observer,
                },
                selection: Selection::Contour,
            },
        ],
        ..LineConfig::default()
    };
    let (drawing, _, edges, faces) = classified(&scene, &[config]);
    let borders = drawing.edges().iter().filter(|e| e.is_border()).count();
    assert_eq!(borders, 4 * 6);
    for (e, edge) in drawing.edges().iter().enumerate() {
        if edge.is_border() {
            assert_eq!(edges[e] & 0xf, class::BORDER | (class::BORDER << 2));
            assert_eq!(observer_class(edges[e]), class::BORDER);
            assert!(edges[e] & edge_word::SKETCH != 0);
            let f = edge.faces[0] as usize;
            assert!(faces[f] & face_word::SKETCH_FACE != 0);
        } else {
            assert_ne!(edge.faces[1], NONE);
        }
    }
}

#[test]
fn frames_take_new_positions_of_the_same_topology() {
    let mesh = sphere(DVec3::ZERO, 1.0, 8, 10).expect("sphere");
    let camera = perspective(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, 32, 32);
    let mut scene = scene(vec![(mesh, DMat4::IDENTITY)], camera, 32, 32);
    let drawing = LineDrawing::new(&scene, &[]).expect("drawing");
    let first = drawing.frame(&scene).expect("frame 0");
    for p in &mut scene.objects[0].mesh.positions {
        p.y *= 1.5;
    }
    let second = drawing.frame(&scene).expect("frame 1");
    assert_ne!(first.positions, second.positions);
    assert_eq!(second.positions[1], first.positions[1] * 1.5);
    scene.objects[0].mesh.triangles.swap(0, 1);
    assert!(matches!(
        drawing.frame(&scene),
        Err(LineDrawingError::Object { .. })
    ));
    scene.objects.pop();
    assert!(matches!(
        drawing.frame(&scene),
        Err(LineDrawingError::Topology(_))
    ));
}

#[test]
fn configuration_errors_name_the_object() {
    let camera = perspective(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, 32, 32);
    let scene = scene(vec![(unit_cube(), DMat4::IDENTITY)], camera, 32, 32);
    let config = LineConfig {
        lights: vec![crease_light(f64::INFINITY, 1.0)],
        ..LineConfig::default()
    };
    let err = LineDrawing::new(&scene, &[config]).expect_err("bad bound");
    let text = err.to_string();
    assert!(
        text.contains("object 0 'object0'") && text.contains("virtual_lights[0].normals.lower"),
        "{text}"
    );
}
