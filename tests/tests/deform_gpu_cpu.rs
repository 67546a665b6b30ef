//! Deformations on the GPU (`shaders/deform/apply.comp`) against the f32 CPU twin
//! (`imsynth_kernel::deform::gpu`), for every kind of record, every control-function shape and
//! extension, stacks with both vertex lists, vertex sub-ranges and 2D dispatch grids; and the
//! GPU mesh deformation against the f64 reference. Validation stays clean.

use std::ops::Range;

use glam::{DVec3, Vec3};
use imsynth_kernel::deform::anim::{DeformationSpec, EntrySpec, FunctionSpec, ShapeSpec};
use imsynth_kernel::deform::barr::{Bend, Pinch, Taper, Translation, Twist};
use imsynth_kernel::deform::cylindrical::CylindricalFfd;
use imsynth_kernel::deform::drag::{Falloff, PointDrag};
use imsynth_kernel::deform::enlt::{Enlt, EnltKind};
use imsynth_kernel::deform::ffd::{Ffd, Parallelepiped};
use imsynth_kernel::deform::gpu::{deform_vertices, group, groups, GpuStack};
use imsynth_kernel::deform::{
    deform_mesh, Axis, BSpline, ControlFunction, Deformation, Extension, ResolvedStack, Shape,
    Stack, Step,
};
use imsynth_kernel::mesh::{cylinder, subdivided_cube, Mesh};
use imsynth_tests::{assert_no_validation_messages, gpu_context, gpu_context_with, max_abs_diff};
use imsynth_vk::deform::{
    deform_mesh_gpu, DeformInputs, DeformStage, DeformTarget, GpuDeformError,
};
use imsynth_vk::{Batch, Buffer, Context, Validation};

/// GPU against the f32 twin: `|gpu - cpu| <= TOLERANCE * max(1, |cpu|)` per component.
/// (The operations are the same; only `sin`, `cos`, `atan` and `pow` are the driver's.)
const TOLERANCE: f32 = 1e-5;

/// A deterministic spread of values in `[-1, 1)` (a linear congruential generator).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1_u64 << 52) as f64 - 1.0
    }

    fn point(&mut self, r: f64) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next()) * r
    }
}

/// Packed points in `[-1.5, 1.5]^3` and unit normals.
fn cloud(n: usize, seed: u64) -> (Vec<f32>, Vec<f32>) {
    let mut rng = Lcg(seed);
    let mut positions = Vec::with_capacity(3 * n);
    let mut normals = Vec::with_capacity(3 * n);
    for _ in 0..n {
        positions.extend(rng.point(1.5).as_vec3().to_array());
        let v = rng.point(1.0);
        normals.extend(v.try_normalize().unwrap_or(DVec3::Z).as_vec3().to_array());
    }
    (positions, normals)
}

/// Every shape with every extension, over `[-1.2, 1.3]` where there is a domain.
fn functions(centre: f64) -> Vec<ControlFunction> {
    let bspline = |k: usize, v: &[f64]| {
        Shape::BSpline(BSpline::new(k, v.iter().map(|y| centre + y).collect()).expect("valid"))
    };
    vec![
        ControlFunction::constant(centre + 0.3),
        ControlFunction::linear(centre, 0.4),
        ControlFunction::new(Shape::Polynomial(vec![centre, 0.3, -0.2, 0.1])),
        ControlFunction::new(Shape::Sine {
            amplitude: 0.4,
            frequency: 1.3,
            phase: 0.2,
            shift: centre,
        }),
        ControlFunction::new(Shape::Sine {
            amplitude: 0.3,
            frequency: 1.5,
            phase: -0.4,
            shift: centre,
        })
        .on(-1.2, 1.3, Extension::Clamp),
        ControlFunction::new(bspline(2, &[0.1, -0.3, 0.4, 0.0, 0.2])).on(
            -1.2,
            1.3,
            Extension::Tangent,
        ),
        ControlFunction::new(bspline(3, &[0.0, 0.5, -0.2, 0.3])).on(-1.2, 1.3, Extension::Analytic),
        ControlFunction::new(bspline(4, &[0.2, -0.4, 0.5, 0.1, -0.3, 0.0])).on(
            -1.2,
            1.3,
            Extension::Clamp,
        ),
        ControlFunction::new(Shape::Polynomial(vec![centre, -0.2, 0.3])).on(
            -1.2,
            1.3,
            Extension::Tangent,
        ),
        ControlFunction::new(bspline(4, &[0.1, 0.3, -0.2, 0.4])),
    ]
}

fn lattice(rng: &mut Lcg, divisions: [usize; 3], amp: f64) -> Ffd {
    let frame = Parallelepiped {
        origin: DVec3::new(-1.2, -1.1, -1.3),
        s: DVec3::new(2.5, 0.2, 0.0),
        t: DVec3::new(-0.3, 2.4, 0.1),
        u: DVec3::new(0.1, 0.2, 2.6),
    };
    let base = Ffd::new(frame, divisions).expect("valid lattice");
    let points = base.points().iter().map(|&p| p + rng.point(amp)).collect();
    Ffd::from_points(frame, divisions, points).expect("valid lattice")
}

fn grid(rng: &mut Lcg, divisions: [usize; 3], amp: f64) -> CylindricalFfd {
    let base = CylindricalFfd::around(
        DVec3::new(0.1, -1.4, 0.2),
        DVec3::new(0.2, 1.0, -0.1),
        1.4,
        2.8,
        divisions,
    )
    .expect("valid grid");
    let points = base.points().iter().map(|&p| p + rng.point(amp)).collect();
    CylindricalFfd::from_points(*base.frame(), divisions, points).expect("valid grid")
}

/// One stack per kind and function, then mixed stacks with both vertex lists.
fn stacks() -> Vec<ResolvedStack> {
    let mut rng = Lcg(7);
    let mut out = Vec::new();
    let one = |d: Deformation| ResolvedStack::composition(vec![d]).expect("valid");
    let axes = [Axis::X, Axis::Y, Axis::Z];
    for (i, (f, g)) in functions(1.0)
        .into_iter()
        .zip(functions(0.9).into_iter().rev())
        .enumerate()
    {
        let axis = axes[i % 3];
        let angle = functions(0.0)[i].clone();
        out.push(one(Deformation::Taper(Taper {
            axis,
            f: f.clone(),
            g: g.clone(),
        })));
        out.push(one(Deformation::Twist(Twist {
            axis,
            f: angle.clone(),
        })));
        out.push(one(Deformation::Translation(Translation {
            axis,
            f: angle.clone(),
            g: functions(0.0)[9 - i].clone(),
        })));
        out.push(one(Deformation::Pinch(Pinch {
            axis,
            zmin: -0.8,
            zmax: 0.9,
            f: f.clone(),
        })));
        for kind in [EnltKind::Translation, EnltKind::Scaling, EnltKind::Rotation] {
            let application = axes[(i + 1 + kind as usize) % 3];
            let f = if kind == EnltKind::Scaling {
                f.clone()
            } else {
                angle.clone()
            };
            out.push(one(Deformation::Enlt(Enlt {
                kind,
                selection: axis,
                application,
                f,
            })));
        }
    }
    for (sel, app, k) in [
        (Axis::Y, Axis::Z, 0.7),
        (Axis::Z, Axis::X, -1.1),
        (Axis::X, Axis::Y, 0.003),
        (Axis::Y, Axis::X, 0.0),
    ] {
        out.push(one(Deformation::Bend(Bend {
            selection: sel,
            application: app,
            ymin: -0.6,
            ymax: 0.8,
            y0: 0.1,
            k,
        })));
    }
    for falloff in [
        Falloff::Uniform,
        Falloff::Convergent { u: 2.0, v: 1.5 },
        Falloff::Convergent { u: 0.7, v: 3.0 },
    ] {
        out.push(one(Deformation::PointDrag(PointDrag {
            a: DVec3::new(0.2, -0.3, 0.1),
            target: DVec3::new(0.5, 0.2, -0.4),
            radius: 1.3,
            falloff,
        })));
    }
    for divisions in [[1, 1, 1], [3, 2, 4], [3, 3, 3], [7, 7, 7], [15, 2, 1]] {
        out.push(one(Deformation::Ffd(lattice(&mut rng, divisions, 0.25))));
    }
    for divisions in [[1, 3, 1], [2, 8, 3], [3, 5, 2]] {
        out.push(one(Deformation::CylindricalFfd(grid(
            &mut rng, divisions, 0.2,
        ))));
    }
    // Mixed stacks: initial-list steps (actualize false) and resets (true).
    let mixed = |steps: Vec<(Deformation, bool)>| {
        ResolvedStack::new(
            steps
                .into_iter()
                .map(|(deformation, actualize)| Step {
                    deformation,
                    actualize,
                })
                .collect(),
        )
        .expect("valid")
    };
    let f = functions(1.0);
    let a = functions(0.0);
    out.push(mixed(vec![
        (
            Deformation::Twist(Twist {
                axis: Axis::Z,
                f: a[1].clone(),
            }),
            false,
        ),
        (
            Deformation::Taper(Taper {
                axis: Axis::Z,
                f: f[4].clone(),
                g: f[6].clone(),
            }),
            false,
        ),
        (Deformation::Bend(Bend::new(-0.5, 0.7, 0.0, 0.6)), true),
        (
            Deformation::Enlt(Enlt {
                kind: EnltKind::Rotation,
                selection: Axis::Y,
                application: Axis::X,
                f: a[3].clone(),
            }),
            false,
        ),
        (Deformation::Ffd(lattice(&mut rng, [3, 3, 3], 0.2)), true),
        (
            Deformation::Translation(Translation {
                axis: Axis::X,
                f: a[5].clone(),
                g: a[7].clone(),
            }),
            false,
        ),
    ]));
    out.push(mixed(vec![
        (
            Deformation::Enlt(Enlt {
                kind: EnltKind::Translation,
                selection: Axis::Y,
                application: Axis::Y,
                f: a[8].clone(),
            }),
            false,
        ),
        (
            Deformation::Enlt(Enlt {
                kind: EnltKind::Scaling,
                selection: Axis::Y,
                application: Axis::Z,
                f: f[7].clone(),
            }),
            false,
        ),
        (
            Deformation::Enlt(Enlt {
                kind: EnltKind::Scaling,
                selection: Axis::Y,
                application: Axis::X,
                f: f[7].clone(),
            }),
            false,
        ),
        (
            Deformation::CylindricalFfd(grid(&mut rng, [2, 6, 2], 0.15)),
            false,
        ),
        (
            Deformation::PointDrag(PointDrag {
                a: DVec3::ZERO,
                target: DVec3::splat(0.3),
                radius: 1.0,
                falloff: Falloff::Convergent { u: 2.5, v: 2.0 },
            }),
            true,
        ),
        (
            Deformation::Pinch(Pinch {
                axis: Axis::Y,
                zmin: -1.0,
                zmax: 0.5,
                f: f[2].clone(),
            }),
            false,
        ),
    ]));
    out
}

fn assert_close(what: &str, gpu: &[f32], cpu: &[f32]) {
    assert_eq!(gpu.len(), cpu.len(), "{what}: lengths");
    let mut worst = (0.0_f32, 0);
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        let err = (g - c).abs() / c.abs().max(1.0);
        assert!(
            err.is_finite() || g.to_bits() == c.to_bits(),
            "{what} [{i}]: gpu {g} cpu {c}"
        );
        if err > worst.0 {
            worst = (err, i);
        }
    }
    let i = worst.1;
    assert!(
        worst.0 <= TOLERANCE,
        "{what}: float {i} (vertex {}) gpu {} cpu {}, relative {:e}",
        i / 3,
        gpu[i],
        cpu[i],
        worst.0
    );
}

/// The first stack of each record kind and the mixed stacks (several records).
fn representative(stacks: Vec<ResolvedStack>) -> Vec<ResolvedStack> {
    let mut seen = [false; 12];
    stacks
        .into_iter()
        .filter(|stack| {
            let kinds: Vec<u32> = GpuStack::new(stack)
                .expect("encodable")
                .records
                .iter()
                .map(|r| r.kind)
                .collect();
            let new = kinds
                .iter()
                .any(|&k| !std::mem::replace(&mut seen[k as usize], true));
            new || kinds.len() > 1
        })
        .collect()
}

/// GPU against the twin for `stacks` on `vertices` points.
fn check_stacks(ctx: &Context, vertices: usize, stacks: &[ResolvedStack]) {
    let stage = DeformStage::new(ctx).expect("pipeline");
    let (positions, normals) = cloud(vertices, 11);
    for (s, stack) in stacks.iter().enumerate() {
        let gpu_stack = GpuStack::new(stack).expect("encodable");
        let records = 0..gpu_stack.records.len() as u32;
        let (gp, gn, timings) = stage
            .run(&gpu_stack, records.clone(), &positions, &normals)
            .expect("GPU deformation");
        assert_eq!(timings.len(), 1);
        let (mut cp, mut cn) = (positions.clone(), normals.clone());
        deform_vertices(&gpu_stack, records, &mut cp, &mut cn);
        assert_close(&format!("stack {s} positions"), &gp, &cp);
        assert_close(&format!("stack {s} normals"), &gn, &cn);
    }
}

#[test]
fn gpu_deform_equals_cpu_twin_for_every_kind() {
    let ctx = gpu_context();
    check_stacks(&ctx, 4096, &stacks());
    assert_no_validation_messages(&ctx);
}

#[test]
fn gpu_deform_is_clean_under_sync_validation() {
    let ctx = gpu_context_with(Validation::Sync);
    check_stacks(&ctx, 65, &representative(stacks()));
    assert_no_validation_messages(&ctx);
}

#[test]
fn gpu_deform_is_clean_under_gpu_assisted_validation() {
    // Out-of-bounds checks of every buffer access in every variant (selection, drag, FFD,
    // cylindrical FFD and all kinds), on few vertices. Before the cylindrical FFD's gather loops
    // were kept rolled ([[dont_unroll]], docs/renderers.md), llvmpipe needed over 5 GB and 10
    // minutes to compile the instrumented cylindrical and all-kinds variants.
    let ctx = gpu_context_with(Validation::GpuAssisted);
    let sample = representative(stacks());
    let variant = |s: &ResolvedStack| {
        let g = groups(&GpuStack::new(s).expect("encodable").records);
        if g.count_ones() == 1 {
            g
        } else {
            group::ALL
        }
    };
    let mut variants: Vec<u32> = sample.iter().map(variant).collect();
    variants.sort_unstable();
    variants.dedup();
    assert_eq!(
        variants,
        [
            group::SELECTION,
            group::DRAG,
            group::FFD,
            group::CYLINDRICAL,
            group::ALL
        ],
        "one stack of each variant at least"
    );
    check_stacks(&ctx, 65, &sample);
    assert_no_validation_messages(&ctx);
}

/// A scene-like object: a subdivided box and a cylinder.
fn object() -> Mesh {
    let mut mesh = subdivided_cube(DVec3::new(0.0, 0.1, 0.0), 2.0, 9, 13, 11).expect("valid box");
    mesh.append(&cylinder(DVec3::new(0.3, 0.0, -0.2), 0.6, 2.2, 12, 24).expect("valid cylinder"))
        .expect("fits");
    mesh
}

/// The thesis' squash-and-stretch stack (A.4.1) plus a twist, taper and bend.
fn animated_stack() -> Stack {
    use imsynth_kernel::deform::anim::{Input, Param, TimeFunction};
    let clock_sine = |amplitude: f64, shift: f64| TimeFunction {
        input: Input::Clock,
        function: FunctionSpec::new(ShapeSpec::Sine {
            amplitude: amplitude.into(),
            frequency: 1.0.into(),
            phase: 0.0.into(),
            shift: shift.into(),
        })
        .on(0.0, 1.0, Extension::Analytic),
    };
    let bspline = |values: Vec<f64>, ordinates: [Param; 2]| {
        FunctionSpec::new(ShapeSpec::BSpline {
            order: values.len(),
            values: values.into_iter().map(Param::Value).collect(),
            ordinates: Some(ordinates),
        })
        .on(-1.0, 1.2, Extension::Clamp)
    };
    let enlt = |kind, selection, application, f: FunctionSpec| {
        EntrySpec::new(DeformationSpec::Enlt {
            kind,
            selection,
            application,
            f,
        })
    };
    let linear = |a: f64, b: f64| {
        FunctionSpec::new(ShapeSpec::Linear {
            intercept: a.into(),
            slope: b.into(),
        })
    };
    Stack {
        functions: vec![clock_sine(0.4, 0.0), clock_sine(-0.3, 1.0)],
        entries: vec![
            enlt(
                EnltKind::Translation,
                Axis::Y,
                Axis::Y,
                bspline(vec![0.0, 1.0], [0.0.into(), Param::Function(0)]),
            ),
            enlt(
                EnltKind::Scaling,
                Axis::Y,
                Axis::Z,
                bspline(vec![0.0, 1.0, 0.0], [1.0.into(), Param::Function(1)]),
            ),
            enlt(
                EnltKind::Scaling,
                Axis::Y,
                Axis::X,
                bspline(vec![0.0, 1.0, 0.0], [1.0.into(), Param::Function(1)]),
            ),
            EntrySpec {
                deformation: DeformationSpec::Twist {
                    axis: Axis::Y,
                    f: linear(0.0, 0.8),
                },
                actualize: true,
            },
            EntrySpec::new(DeformationSpec::Taper {
                axis: Axis::Y,
                f: linear(1.0, -0.2),
                g: linear(1.0, 0.15),
            }),
            EntrySpec::new(DeformationSpec::Bend {
                selection: Axis::Y,
                application: Axis::Z,
                ymin: (-0.5).into(),
                ymax: 0.9.into(),
                y0: 0.0.into(),
                k: 0.5.into(),
            }),
        ],
    }
}

#[test]
fn gpu_deform_mesh_matches_the_f64_reference() {
    let ctx = gpu_context();
    let mesh = object();
    let stack = animated_stack();
    for time in [0.0, 0.3, 0.75] {
        let (gpu, timings) = deform_mesh_gpu(&ctx, &mesh, &stack, time).expect("GPU deformation");
        assert!(timings.iter().all(|t| t.label.starts_with("deform.apply")));
        let cpu = deform_mesh(&mesh, &stack, time).expect("CPU deformation");
        assert_eq!(
            (gpu.uvs.len(), gpu.triangles.len(), gpu.materials.len()),
            (mesh.uvs.len(), mesh.triangles.len(), mesh.materials.len())
        );
        // f32 against f64: a few ulps of the coordinates, more for normals where J is less
        // well conditioned.
        for (i, (g, c)) in gpu.positions.iter().zip(&cpu.positions).enumerate() {
            assert!(
                max_abs_diff(g.to_array(), c.to_array())
                    .is_ok_and(|d| d <= 2e-5 * c.abs().max_element().max(1.0)),
                "t = {time}, vertex {i}: {g} vs {c}"
            );
        }
        for (i, (g, c)) in gpu.normals.iter().zip(&cpu.normals).enumerate() {
            assert!(
                (*g - *c).length() <= 1e-4,
                "t = {time}, normal {i}: {g} vs {c}"
            );
        }
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn cylindrical_grid_normals_on_its_axis_match_the_f64_reference() {
    // A cylinder whose cap centres lie on the grid's axis (r = 0), the grid bent by its control
    // list (course V.6): on the axis the Jacobian is taken at AXIS_RADIUS on the ray a = 0,
    // which f32 must resolve as well as f64 does.
    let ctx = gpu_context();
    let mesh = cylinder(DVec3::ZERO, 0.5, 1.0, 5, 24).expect("valid cylinder");
    let grid = CylindricalFfd::around(DVec3::new(0.0, -0.5, 0.0), DVec3::Y, 0.75, 1.0, [2, 8, 4])
        .expect("valid grid")
        .deformed_by(&Bend::new(-0.5, 0.5, -0.5, 1.0))
        .expect("bent grid");
    let stack = Stack {
        functions: vec![],
        entries: vec![EntrySpec::new(DeformationSpec::CylindricalFfd {
            grid,
            control: vec![],
        })],
    };
    let on_axis = mesh
        .positions
        .iter()
        .filter(|p| p.x == 0.0 && p.z == 0.0)
        .count();
    assert!(on_axis >= 2, "the caps' centres are on the axis");
    let (gpu, _) = deform_mesh_gpu(&ctx, &mesh, &stack, 0.0).expect("GPU deformation");
    let cpu = deform_mesh(&mesh, &stack, 0.0).expect("CPU deformation");
    for (i, (g, c)) in gpu.normals.iter().zip(&cpu.normals).enumerate() {
        assert!(
            (*g - *c).length() <= 5e-4,
            "normal {i} at {}: {g} vs {c}",
            mesh.positions[i]
        );
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn twisted_box_on_gpu_matches_the_closed_form_twist() {
    let ctx = gpu_context();
    let k = 1.3;
    let cube = subdivided_cube(DVec3::new(0.1, -0.2, 0.3), 1.5, 7, 9, 13).expect("valid cube");
    let stack = Stack {
        functions: vec![],
        entries: vec![EntrySpec::new(DeformationSpec::Twist {
            axis: Axis::Z,
            f: FunctionSpec::new(ShapeSpec::Linear {
                intercept: 0.0.into(),
                slope: k.into(),
            }),
        })],
    };
    let (gpu, _) = deform_mesh_gpu(&ctx, &cube, &stack, 0.0).expect("GPU deformation");
    for (i, ((p, n0), (g, gn))) in cube
        .positions
        .iter()
        .zip(&cube.normals)
        .zip(gpu.positions.iter().zip(&gpu.normals))
        .enumerate()
    {
        let (p, n0) = (p.as_dvec3(), n0.as_dvec3());
        let (s, c) = (k * p.z).sin_cos();
        let direct = DVec3::new(p.x * c - p.y * s, p.x * s + p.y * c, p.z);
        assert!(
            (g.as_dvec3() - direct).length() < 1e-5,
            "vertex {i}: {g} vs {direct}"
        );
        // The twisted face's normal from the closed-form partial derivatives.
        let d = |v: DVec3| {
            DVec3::new(v.x * c - v.y * s, v.x * s + v.y * c, v.z)
                + v.z * k * DVec3::new(-p.x * s - p.y * c, p.x * c - p.y * s, 0.0)
        };
        let t1 = n0.any_orthonormal_vector();
        let analytic = d(t1).cross(d(n0.cross(t1))).normalize();
        assert!(
            (gn.as_dvec3() - analytic).length() < 1e-5,
            "normal {i}: {gn} vs {analytic}"
        );
    }
    assert_no_validation_messages(&ctx);
}

/// Deforms `range` of a packed buffer with records `records` of `gpu` in one batch, with at most
/// `row_limit` workgroups per dispatch row.
fn deform_range(
    ctx: &Context,
    gpu: &GpuStack,
    records: Range<u32>,
    positions: &[f32],
    range: Range<u32>,
    row_limit: u32,
) -> Vec<f32> {
    let stage = DeformStage::new(ctx)
        .expect("pipeline")
        .with_row_limit(row_limit);
    let inputs = DeformInputs::new(ctx, gpu).expect("upload");
    let buffer = Buffer::from_slice(ctx, "test.positions", positions).expect("buffer");
    let mut batch = Batch::new(ctx, "test.deform").expect("batch");
    stage
        .record(
            &mut batch,
            &inputs,
            records,
            &DeformTarget {
                positions: &buffer,
                normals: None,
                vertices: range,
            },
        )
        .expect("record");
    batch.submit().expect("submit");
    buffer.read(positions.len()).expect("read")
}

#[test]
fn recorded_stage_deforms_only_its_vertex_range_with_its_records() {
    let ctx = gpu_context();
    // Two objects' stacks in one record buffer; the second deforms vertices 100..300.
    let mut gpu = GpuStack::default();
    let twist = ResolvedStack::composition(vec![Deformation::Twist(Twist {
        axis: Axis::Z,
        f: ControlFunction::linear(0.1, 0.7),
    })])
    .expect("valid");
    let taper = ResolvedStack::composition(vec![Deformation::Taper(Taper {
        axis: Axis::Y,
        f: ControlFunction::linear(1.0, 0.3),
        g: ControlFunction::constant(0.5),
    })])
    .expect("valid");
    let first = gpu.push(&twist).expect("encodable");
    let second = gpu.push(&taper).expect("encodable");
    assert_eq!((first.clone(), second.clone()), (0..1, 1..2));
    let (positions, _) = cloud(400, 3);
    let out = deform_range(&ctx, &gpu, second.clone(), &positions, 100..300, u32::MAX);
    let mut expect = positions.clone();
    deform_vertices(&gpu, second, &mut expect[300..900], &mut []);
    assert_eq!(
        &out[..300],
        &positions[..300],
        "vertices before the range are untouched"
    );
    assert_eq!(
        &out[900..],
        &positions[900..],
        "vertices after the range are untouched"
    );
    assert_close("range", &out[300..900], &expect[300..900]);
    assert_no_validation_messages(&ctx);
}

#[test]
fn vertex_ranges_beyond_one_row_use_a_two_dimensional_grid() {
    // Vertices 7..1000 (993, 16 workgroups of 64) with rows of 1, 3, 7 or all workgroups: grids
    // of 1 x 16, 3 x 6, 7 x 3 and 16 x 1, the last rows partly idle. Each vertex of the range
    // must be deformed exactly once and the others not at all. (By default the row limit is the
    // device's maxComputeWorkGroupCount[0], 65535 on llvmpipe, i.e. 4.2M vertices.)
    let ctx = gpu_context();
    let n = 1000;
    let positions: Vec<f32> = (0..3 * n).map(|i| (i % 1000) as f32 * 1e-3 - 0.5).collect();
    let shift = ResolvedStack::composition(vec![Deformation::Translation(Translation {
        axis: Axis::Z,
        f: ControlFunction::constant(0.25),
        g: ControlFunction::linear(0.0, 2.0),
    })])
    .expect("valid");
    let gpu = GpuStack::new(&shift).expect("encodable");
    for row_limit in [1, 3, 7, u32::MAX] {
        let out = deform_range(&ctx, &gpu, 0..1, &positions, 7..n as u32, row_limit);
        for i in 0..n {
            let (x, y, z) = (positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]);
            let expect = if i < 7 {
                [x, y, z]
            } else {
                [x + 0.25, y + 2.0 * z, z]
            };
            assert_eq!(
                &out[3 * i..3 * i + 3],
                &expect,
                "vertex {i}, rows of {row_limit} workgroups"
            );
        }
    }
    assert_no_validation_messages(&ctx);
}

#[test]
fn bad_stacks_and_meshes_are_errors() {
    let ctx = gpu_context();
    let mesh = object();
    let bad_k = Stack {
        functions: vec![],
        entries: vec![EntrySpec::new(DeformationSpec::Bend {
            selection: Axis::Y,
            application: Axis::Z,
            ymin: 0.0.into(),
            ymax: 1.0.into(),
            y0: 0.0.into(),
            k: f64::NAN.into(),
        })],
    };
    assert!(matches!(
        deform_mesh_gpu(&ctx, &mesh, &bad_k, 0.0),
        Err(GpuDeformError::Deform(_))
    ));
    let mut broken = mesh.clone();
    broken.positions[5] = Vec3::new(f32::NAN, 0.0, 0.0);
    assert!(matches!(
        deform_mesh_gpu(&ctx, &broken, &animated_stack(), 0.0),
        Err(GpuDeformError::Deform(_))
    ));
    broken.positions[5] = Vec3::ZERO;
    broken.normals.truncate(3);
    assert!(matches!(
        deform_mesh_gpu(&ctx, &broken, &animated_stack(), 0.0),
        Err(GpuDeformError::Deform(_))
    ));
    // Records out of range are refused before anything is dispatched.
    let gpu = GpuStack::new(&ResolvedStack::default()).expect("empty");
    let (positions, _) = cloud(10, 1);
    let stage = DeformStage::new(&ctx).expect("pipeline");
    assert!(stage.run(&gpu, 0..2, &positions, &[]).is_err());
    // An empty stack is the identity, an empty mesh is fine.
    let (same, _, _) = stage.run(&gpu, 0..0, &positions, &[]).expect("identity");
    assert_eq!(same, positions);
    let (empty, _) =
        deform_mesh_gpu(&ctx, &Mesh::default(), &animated_stack(), 0.0).expect("empty mesh");
    assert!(empty.positions.is_empty());
    assert_no_validation_messages(&ctx);
}
