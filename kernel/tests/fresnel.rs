//! The ray tracer's Fresnel and Snell code (`raytrace::whitted::fresnel_refract`) against
//! optics known independently of it (issue 19, item 4):
//! - the Fresnel equations in their angle form (Hecht, Optics, 4.42-4.43):
//!   `Rs = sin^2(i - t) / sin^2(i + t)`, `Rp = tan^2(i - t) / tan^2(i + t)`, `F = (Rs + Rp) / 2`,
//!   with `sin t = eta sin i`, a different formula from the code's cosine form, at every angle,
//!   into and out of glass;
//! - normal incidence: `F = ((n - 1) / (n + 1))^2`, 0.04 for n = 1.5;
//! - Brewster's angle `atan(n)`: `Rp = 0`, so `F = Rs / 2` (replacing `(rs^2 + rp^2) / 2` by
//!   `rs^2` doubles it there);
//! - total internal reflection past the critical angle `asin(1 / n)` when leaving glass;
//! - Snell's law for the refracted direction, reciprocity (the reversed refracted ray comes
//!   back along the incident one, with the same reflectance);
//! - a glass ball's focus, traced through the kernel's BVH, watertight intersection and
//!   Fresnel/Snell code with the renderer's interpolated normals: paraxial rays cross the axis
//!   at the ball-lens focal length `f = n R / (2 (n - 1))` from the centre (Hecht 6.2, thick
//!   lens with both principal planes at the centre), and real rays where an exact f64 trace
//!   of the true sphere says.

use glam::{DMat4, DVec3, Vec3};
use imsynth_kernel::mesh::sphere;
use imsynth_kernel::raytrace::whitted::{fresnel_refract, spawn_ray};
use imsynth_kernel::raytrace::{self, closest_hit, Ray, TraceOptions, TraceScene, NO_HIT};
use imsynth_kernel::scene::{Camera, Object, Scene};
use imsynth_kernel::scene::{Material, ShadingMode};

const N_GLASS: f64 = 1.5;

/// Fresnel reflectance by the angle form of the Fresnel equations, in f64, for incidence
/// angle `i` and index ratio `eta = n1 / n2`; `None` past the critical angle.
fn fresnel_angles(i: f64, eta: f64) -> Option<f64> {
    let sin_t = eta * i.sin();
    if sin_t >= 1.0 {
        return None;
    }
    if i == 0.0 {
        let r = (1.0 - 1.0 / eta) / (1.0 + 1.0 / eta);
        return Some(r * r);
    }
    let t = sin_t.asin();
    let rs = ((i - t).sin() / (i + t).sin()).powi(2);
    let rp = ((i - t).tan() / (i + t).tan()).powi(2);
    Some((rs + rp) / 2.0)
}

/// A unit direction arriving at angle `i` to the normal +z (travelling down), in the xz plane,
/// and that normal (facing it).
fn incoming(i: f64) -> (Vec3, Vec3) {
    (DVec3::new(i.sin(), 0.0, -i.cos()).as_vec3(), Vec3::Z)
}

#[test]
fn normal_incidence_reflects_four_percent_of_light_at_glass() {
    for eta in [1.0 / 1.5_f32, 1.5] {
        let (f, t) = fresnel_refract(-Vec3::Z, Vec3::Z, eta);
        assert!((f - 0.04).abs() < 1e-6, "eta {eta}: F = {f}");
        assert_eq!(t, Some(-Vec3::Z), "eta {eta}: straight through");
    }
    // Water (n = 1.333): ((n - 1) / (n + 1))^2.
    let (f, _) = fresnel_refract(-Vec3::Z, Vec3::Z, 1.0 / 1.333);
    let want = ((1.333_f64 - 1.0) / (1.333 + 1.0)).powi(2);
    assert!((f64::from(f) - want).abs() < 1e-6, "{f} vs {want}");
}

#[test]
fn reflectance_matches_the_angle_form_of_the_fresnel_equations() {
    for eta in [1.0 / N_GLASS, N_GLASS, 1.0 / 1.333, 1.0 / 2.4] {
        for tenth in 1..900 {
            let i = (f64::from(tenth) / 10.0).to_radians();
            let (d, n) = incoming(i);
            let (f, t) = fresnel_refract(d, n, eta as f32);
            match fresnel_angles(i, eta) {
                Some(want) => {
                    // Near the critical angle F is steep in the angle; compare to the f64
                    // value at the f32 angle's precision.
                    let tol = if (eta * i.sin() - 1.0).abs() < 1e-3 {
                        2e-3
                    } else {
                        2e-6
                    };
                    assert!(
                        (f64::from(f) - want).abs() <= tol,
                        "eta {eta}, {} degrees: F = {f}, Fresnel {want}",
                        f64::from(tenth) / 10.0
                    );
                    assert!(t.is_some());
                }
                None => {
                    if eta * i.sin() > 1.0 + 1e-5 {
                        assert_eq!((f, t), (1.0, None), "total internal reflection");
                    }
                }
            }
        }
    }
}

#[test]
fn brewsters_angle_reflects_no_p_polarised_light() {
    for n in [N_GLASS, 1.333, 2.4] {
        // Entering: tan(i_B) = n; the refracted and reflected rays are perpendicular.
        let i = n.atan();
        let t = (i.sin() / n).asin();
        assert!((i + t - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Rp = 0 and Rs = sin^2(i - t) / sin^2(i + t) = sin^2(i - t).
        let rs = (i - t).sin().powi(2);
        let (d, nrm) = incoming(i);
        let (f, _) = fresnel_refract(d, nrm, (1.0 / n) as f32);
        assert!(
            (f64::from(f) - rs / 2.0).abs() < 1e-6,
            "n {n}: F = {f} at Brewster's angle, Rs / 2 = {}",
            rs / 2.0
        );
        // 0.0740 for glass: half of Rs, not Rs.
        if n == N_GLASS {
            assert!((f - 0.0740).abs() < 1e-4, "{f}");
        }
        // Leaving, Brewster's angle is atan(1 / n).
        let (d, nrm) = incoming((1.0 / n).atan());
        let (f_out, _) = fresnel_refract(d, nrm, n as f32);
        assert!(
            (f64::from(f_out) - rs / 2.0).abs() < 1e-6,
            "leaving: {f_out}"
        );
    }
}

#[test]
fn light_leaving_glass_past_the_critical_angle_is_totally_reflected() {
    let critical = (1.0 / N_GLASS).asin();
    assert!((critical.to_degrees() - 41.81).abs() < 0.01);
    for delta in [0.01_f64, 0.5, 10.0, 40.0] {
        let (d, n) = incoming(critical + delta.to_radians());
        assert_eq!(
            fresnel_refract(d, n, N_GLASS as f32),
            (1.0, None),
            "{delta} degrees past the critical angle"
        );
        let (d, n) = incoming(critical - delta.min(40.0).to_radians());
        let (f, t) = fresnel_refract(d, n, N_GLASS as f32);
        assert!(t.is_some() && f < 1.0, "{delta} degrees before it: F = {f}");
    }
    // Entering glass there is no critical angle.
    let (d, n) = incoming(89.9_f64.to_radians());
    assert!(fresnel_refract(d, n, (1.0 / N_GLASS) as f32).1.is_some());
}

#[test]
fn refraction_obeys_snell_and_reverses_along_the_incident_ray() {
    for eta in [1.0 / N_GLASS, N_GLASS, 1.0 / 2.4] {
        for deg in [0.0_f64, 5.0, 20.0, 35.0, 41.0, 60.0, 80.0] {
            let i = deg.to_radians();
            let (d, n) = incoming(i);
            let (f, Some(t)) = fresnel_refract(d, n, eta as f32) else {
                assert!(eta * i.sin() >= 1.0, "only past the critical angle");
                continue;
            };
            let t64 = t.as_dvec3();
            let what = format!("eta {eta}, {deg} degrees");
            assert!((t64.length() - 1.0).abs() < 1e-6, "{what}: unit");
            assert!(t64.y.abs() < 1e-7, "{what}: in the plane of incidence");
            assert!(t64.z < 0.0, "{what}: continues through the surface");
            // sin t = eta sin i, with sin t = |t x n|.
            let sin_t = (t64.x * t64.x + t64.y * t64.y).sqrt();
            assert!((sin_t - eta * i.sin()).abs() < 1e-6, "{what}: Snell");
            // Reciprocity: back along -t from the other side (normal -n), with 1 / eta.
            let (f_back, back) = fresnel_refract(-t, -n, (1.0 / eta) as f32);
            let back = back.expect("the reverse ray refracts");
            assert!(
                (back.as_dvec3() + d.as_dvec3()).length() < 1e-5,
                "{what}: reversed ray {back} vs {}",
                -d
            );
            assert!((f_back - f).abs() < 1e-5, "{what}: F {f} reversed {f_back}");
        }
    }
}

/// A glass ball of radius 1 at the origin (fine tessellation, exact vertex normals).
fn glass_ball() -> TraceScene {
    let scene = Scene {
        width: 1,
        height: 1,
        background: [0.0; 4],
        camera: Camera {
            view: DMat4::look_at_rh(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y),
            projection: DMat4::perspective_rh(0.5, 1.0, 0.1, 20.0),
            parallel: false,
        },
        ambient: Vec3::ZERO,
        lights: Vec::new(),
        materials: vec![Material {
            transparency: 1.0,
            ior: N_GLASS as f32,
            ..Material::default()
        }],
        textures: Vec::new(),
        objects: vec![Object {
            name: "ball".into(),
            mesh: sphere(DVec3::ZERO, 1.0, 257, 512).expect("sphere"),
            transform: DMat4::IDENTITY,
            shading: ShadingMode::Phong,
        }],
        cull_backfaces: false,
    };
    raytrace::prepare(&scene, &TraceOptions::default()).expect("prepare")
}

/// Follows a ray through the ball as the renderer's refraction does: closest hit, the
/// interpolated vertex normal turned to face the ray, `fresnel_refract` with `1 / n` going in
/// and `n` going out, the next ray spawned off the surface. Returns the ray leaving the ball.
fn through_ball(ts: &TraceScene, mut ray: Ray) -> Ray {
    let p = &ts.prepared;
    for crossing in 0..2 {
        let hit = closest_hit(&ts.accel(), &ray, false);
        assert_ne!(hit.tri, NO_HIT, "crossing {crossing} hits the ball");
        let d = Vec3::from_array(ray.dir).normalize();
        let point = Vec3::from_array(ray.origin) + Vec3::from_array(ray.dir) * hit.t;
        let t = hit.tri as usize;
        let b = [1.0 - hit.u - hit.v, hit.u, hit.v];
        let at = |k: usize| {
            let i = 3 * p.indices[3 * t + k] as usize;
            Vec3::new(p.normals[i], p.normals[i + 1], p.normals[i + 2])
        };
        let smooth = (at(0) * b[0] + at(1) * b[1] + at(2) * b[2]).normalize();
        let face = Vec3::from_array([
            p.tris[t].face_normal[0],
            p.tris[t].face_normal[1],
            p.tris[t].face_normal[2],
        ]);
        let entering = d.dot(face) < 0.0;
        assert_eq!(entering, crossing == 0);
        let n = if d.dot(smooth) < 0.0 { smooth } else { -smooth };
        let eta = if entering { 1.0 / N_GLASS } else { N_GLASS } as f32;
        let (_, refracted) = fresnel_refract(d, n, eta);
        let dir = refracted.expect("paraxial rays refract");
        ray = spawn_ray(point, face, dir, f32::INFINITY);
    }
    ray
}

/// Where a ray travelling down -z at height `h` above the axis (x = h, y = 0) crosses the
/// axis after the ball, as a distance from the centre: by the kernel (`kernel`) and by an
/// exact f64 trace of the true sphere (`exact`).
fn focus(ts: &TraceScene, h: f64) -> (f64, f64) {
    let ray = Ray {
        origin: [h as f32, 0.0, 5.0],
        t_min: 0.0,
        dir: [0.0, 0.0, -1.0],
        t_max: f32::INFINITY,
    };
    let out = through_ball(ts, ray);
    let (o, d) = (
        Vec3::from_array(out.origin).as_dvec3(),
        Vec3::from_array(out.dir).as_dvec3(),
    );
    let kernel = -(o.z + d.z * (-o.x / d.x));
    // Exact: Snell's law in vector form on the unit sphere, in f64.
    let refract = |d: DVec3, n: DVec3, eta: f64| {
        let c = -d.dot(n);
        let k = 1.0 - eta * eta * (1.0 - c * c);
        d * eta + n * (eta * c - k.sqrt())
    };
    let p1 = DVec3::new(h, 0.0, (1.0 - h * h).sqrt());
    let d1 = refract(DVec3::NEG_Z, p1, 1.0 / N_GLASS);
    // Second intersection with the unit sphere: p1 + s d1, s = -2 p1.d1.
    let p2 = p1 + d1 * (-2.0 * p1.dot(d1));
    let d2 = refract(d1, -p2, N_GLASS);
    let exact = -(p2.z + d2.z * (-p2.x / d2.x));
    (kernel, exact)
}

#[test]
fn a_glass_ball_focuses_parallel_rays_where_the_lens_formula_says() {
    let ts = glass_ball();
    let paraxial = N_GLASS / (2.0 * (N_GLASS - 1.0));
    assert_eq!(paraxial, 1.5);
    let mut previous = f64::INFINITY;
    let mut near_axis = Vec::new();
    for h in [0.02, 0.05, 0.1, 0.2, 0.4] {
        let (kernel, exact) = focus(&ts, h);
        eprintln!("h {h}: kernel focus {kernel:.6}, exact trace {exact:.6}, paraxial {paraxial}");
        // The tessellated ball (512 meridians) and f32 keep the kernel within 1e-4 of the
        // exact trace (1.5e-5 measured).
        assert!(
            (kernel - exact).abs() <= 1e-4 * exact,
            "h {h}: kernel focus {kernel}, exact trace {exact}"
        );
        // Spherical aberration: outer rays focus closer than the paraxial focus.
        assert!(exact < previous && exact < paraxial, "h {h}: {exact}");
        previous = exact;
        near_axis.push((h, kernel));
    }
    // Third-order aberration moves the focus by a h^2: extrapolating the two rays nearest the
    // axis to h = 0 gives the paraxial focus, which must be the lens formula's.
    let [(h1, f1), (h2, f2)] = [near_axis[0], near_axis[1]];
    let f0 = f1 + (f1 - f2) * h1 * h1 / (h2 * h2 - h1 * h1);
    assert!(
        (f0 - paraxial).abs() <= 1e-4 * paraxial,
        "paraxial focus {f0}, lens formula {paraxial}"
    );
}
