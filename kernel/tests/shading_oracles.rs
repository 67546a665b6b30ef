//! The course's local illumination model (course IX.4-IX.6) and bilinear texturing checked
//! against closed forms, not against the code's own outputs (issue 19, item 3):
//! - diffuse `Kd Ip cos(theta)` with `theta` the angle between N and L, 0 past 90 degrees;
//! - specular `Ks Ip cos(alpha)^n` with `alpha` the angle between the mirror direction R of L
//!   and the view vector V (Phong's model, as the course writes it: not Blinn's `N.H`, which
//!   agrees at the mirror direction and nowhere else);
//! - point lights attenuated by `min(1, 1 / (c + l d + q d^2))` at a known distance `d`;
//! - spot lights: the Warn factor `cos(a)^e` inside the cone, a hard edge at the cutoff, 0
//!   outside;
//! - bilinear lookup: texel values at texel centres, a bilinear function reproduced exactly
//!   between them, the repeat wrap at the borders.
//!
//! Vectors are built from angles (rotations of N in a known plane), so every expected value
//! is a cosine of a chosen angle, computed in f64.

use glam::{DMat4, DVec3, Vec2, Vec3};
use imsynth_kernel::gpu_scene::layout::{GpuLight, GpuMaterial};
use imsynth_kernel::gpu_scene::prepare::prepare;
use imsynth_kernel::mesh::Mesh;
use imsynth_kernel::scene::{Camera, Light, Material, Object, Scene, ShadingMode};
use imsynth_kernel::shade::{light_term, sample_bilinear, shade_surface, Viewer};

/// Relative tolerance of f32 shading against f64 closed forms (`powf`, `normalize`).
const REL: f64 = 2e-5;

/// The GPU forms of one light and one material, through the scene flattening every renderer
/// uses (so the cutoff's cosine and the direction's normalisation are covered too).
fn gpu(light: Light, material: Material) -> (GpuLight, GpuMaterial) {
    let scene = Scene {
        width: 1,
        height: 1,
        background: [0.0; 4],
        camera: Camera {
            view: DMat4::IDENTITY,
            projection: DMat4::IDENTITY,
            parallel: true,
        },
        ambient: Vec3::ZERO,
        lights: vec![light],
        materials: vec![material],
        textures: Vec::new(),
        objects: Vec::new(),
        cull_backfaces: false,
    };
    let p = prepare(&scene).expect("prepare");
    (p.lights[0], p.materials[0])
}

fn material(kd: f32, ks: f32, shininess: f32) -> Material {
    Material {
        kd,
        ks,
        shininess,
        ..Material::default()
    }
}

/// An orthonormal frame: the normal N and two tangents T, B (N = T x B up to sign).
fn frame() -> (DVec3, DVec3, DVec3) {
    let n = DVec3::new(0.3, 1.0, -0.2).normalize();
    let t = n.cross(DVec3::new(1.0, 0.0, 0.0)).normalize();
    let b = n.cross(t);
    (n, t, b)
}

/// `a` rotated by `angle` towards `b` (both unit, orthogonal).
fn rotate(a: DVec3, b: DVec3, angle: f64) -> DVec3 {
    a * angle.cos() + b * angle.sin()
}

fn f(v: DVec3) -> Vec3 {
    v.as_vec3()
}

/// Asserts `got` equals `want` per channel within [`REL`] (relative, absolute below 1).
fn close(got: Vec3, want: DVec3, what: &str) {
    for c in 0..3 {
        let (g, w) = (f64::from(got[c]), want[c]);
        assert!(
            (g - w).abs() <= REL * w.abs().max(1.0),
            "{what}: channel {c}: got {g}, closed form {w} (difference {:e})",
            g - w
        );
    }
}

const IP: DVec3 = DVec3::new(0.9, 0.6, 0.3);

fn directional(l: DVec3) -> Light {
    Light::Directional {
        direction: f(-l),
        color: f(IP),
    }
}

#[test]
fn diffuse_is_kd_ip_cos_theta() {
    let (n, t, _) = frame();
    let p = Vec3::new(0.4, -1.0, 2.0);
    for deg in [0.0_f64, 10.0, 25.0, 45.0, 60.0, 80.0, 89.0] {
        let theta = deg.to_radians();
        let (light, m) = gpu(directional(rotate(n, t, theta)), material(0.7, 0.0, 8.0));
        let r = light_term(&light, &m, p, f(n), f(n));
        close(
            r.diffuse,
            IP * 0.7 * theta.cos(),
            &format!("diffuse at {deg} degrees"),
        );
        close(r.specular, DVec3::ZERO, "no specular with Ks = 0");
    }
    for deg in [91.0_f64, 120.0, 180.0] {
        let (light, m) = gpu(
            directional(rotate(n, t, deg.to_radians())),
            material(0.7, 0.3, 8.0),
        );
        let r = light_term(&light, &m, p, f(n), f(n));
        assert_eq!(
            (r.diffuse, r.specular),
            (Vec3::ZERO, Vec3::ZERO),
            "a light {deg} degrees from the normal is behind the surface"
        );
    }
}

#[test]
fn specular_is_ks_ip_cos_n_of_the_angle_between_the_mirror_direction_and_the_view() {
    let (n, t, b) = frame();
    let p = Vec3::new(-0.3, 0.2, 0.5);
    for theta_deg in [0.0_f64, 35.0, 70.0] {
        let theta = theta_deg.to_radians();
        let l = rotate(n, t, theta);
        // The mirror image of L about N: the same angle on the other side, in the plane (N, T).
        let r = rotate(n, t, -theta);
        // Directions at angle alpha from R: in the plane of incidence (towards N or away from
        // it) and across it (towards B).
        let in_plane = r.cross(b).normalize();
        for shininess in [1.0_f32, 8.0, 32.0] {
            let (light, m) = gpu(directional(l), material(0.6, 0.4, shininess));
            let at_mirror = light_term(&light, &m, p, f(n), f(r));
            close(
                at_mirror.specular,
                IP * 0.4,
                &format!("theta {theta_deg}, n {shininess}: V = R"),
            );
            close(at_mirror.diffuse, IP * 0.6 * theta.cos(), "diffuse");
            for alpha_deg in [5.0_f64, 15.0, 30.0, 60.0] {
                let alpha = alpha_deg.to_radians();
                let want = IP * 0.4 * alpha.cos().powf(f64::from(shininess));
                for (side, dir) in [("in the plane", in_plane), ("across it", b)] {
                    for sign in [1.0, -1.0] {
                        let v = rotate(r, dir * sign, alpha);
                        // V must face the surface for the pair to be meaningful.
                        if v.dot(n) <= 0.0 {
                            continue;
                        }
                        let got = light_term(&light, &m, p, f(n), f(v));
                        close(
                            got.specular,
                            want,
                            &format!(
                                "theta {theta_deg}, n {shininess}, V {alpha_deg} degrees \
                                 from R {side} ({sign})"
                            ),
                        );
                        close(got.diffuse, IP * 0.6 * theta.cos(), "diffuse ignores V");
                    }
                }
            }
            // More than 90 degrees from R: no highlight.
            let v = rotate(r, in_plane, 100_f64.to_radians());
            let got = light_term(&light, &m, p, f(n), f(v));
            close(got.specular, DVec3::ZERO, "V beyond 90 degrees of R");
        }
    }
}

#[test]
fn point_lights_attenuate_with_the_distance() {
    let (n, t, _) = frame();
    let p = DVec3::new(1.0, 2.0, -3.0);
    let (c, l, q) = (1.0_f64, 0.3, 0.05);
    for d in [0.5_f64, 2.0, 7.5, 40.0] {
        for deg in [0.0_f64, 50.0] {
            let theta = deg.to_radians();
            let light = Light::Point {
                position: f(p + rotate(n, t, theta) * d),
                color: f(IP),
                attenuation: [c as f32, l as f32, q as f32],
            };
            let (light, m) = gpu(light, material(0.8, 0.0, 1.0));
            let r = light_term(&light, &m, f(p), f(n), f(n));
            let att = 1.0 / (c + l * d + q * d * d);
            close(
                r.diffuse,
                IP * 0.8 * theta.cos() * att,
                &format!("distance {d}, {deg} degrees"),
            );
        }
    }
    // 1 / (c + l d + q d^2) above 1 is capped at 1.
    let light = Light::Point {
        position: f(p + n * 2.0),
        color: f(IP),
        attenuation: [0.2, 0.0, 0.0],
    };
    let (light, m) = gpu(light, material(0.8, 0.0, 1.0));
    close(
        light_term(&light, &m, f(p), f(n), f(n)).diffuse,
        IP * 0.8,
        "attenuation capped at 1",
    );
    // A point at the light itself has no direction to it: no light.
    let r = light_term(&light, &m, light_position(&light), f(n), f(n));
    assert_eq!((r.diffuse, r.specular), (Vec3::ZERO, Vec3::ZERO));
}

fn light_position(l: &GpuLight) -> Vec3 {
    Vec3::new(l.position[0], l.position[1], l.position[2])
}

#[test]
fn spot_lights_follow_the_warn_factor_inside_the_cone_and_stop_at_the_cutoff() {
    // A spot 3 above the plane y = 0 pointing down, cutoff 30 degrees, exponent 4: a floor point
    // seen at angle beta from the axis gets cos(beta)^4 (Warn) times N.L = cos(beta).
    let (height, cutoff, exponent) = (3.0_f64, 30.0_f64.to_radians(), 4.0_f64);
    let spot = |exponent: f64| Light::Spot {
        position: Vec3::new(0.0, height as f32, 0.0),
        direction: Vec3::new(0.0, -1.0, 0.0),
        color: f(IP),
        attenuation: [1.0, 0.0, 0.0],
        cutoff: cutoff as f32,
        exponent: exponent as f32,
    };
    let (light, m) = gpu(spot(exponent), material(0.5, 0.0, 1.0));
    let n = Vec3::Y;
    let at = |beta: f64| {
        let p = Vec3::new((height * beta.tan()) as f32, 0.0, 0.0);
        light_term(&light, &m, p, n, n).diffuse
    };
    for deg in [0.0_f64, 10.0, 20.0, 29.0, 29.99] {
        let beta = deg.to_radians();
        close(
            at(beta),
            IP * 0.5 * beta.cos().powf(exponent) * beta.cos(),
            &format!("{deg} degrees from the axis"),
        );
    }
    // Just inside the cutoff the light is still cos(30)^4 cos(30) = 0.487 of full: the cone
    // has a hard edge, and just outside nothing is lit.
    assert!(at(29.99_f64.to_radians()).x > 0.48 * 0.9 * 0.5);
    for deg in [30.01_f64, 35.0, 60.0, 89.0] {
        assert_eq!(at(deg.to_radians()), Vec3::ZERO, "{deg} degrees is outside");
    }
    // Exponent 0: a uniform cone.
    let (light, m) = gpu(spot(0.0), material(0.5, 0.0, 1.0));
    let beta = 20.0_f64.to_radians();
    let p = Vec3::new((height * beta.tan()) as f32, 0.0, 0.0);
    close(
        light_term(&light, &m, p, n, n).diffuse,
        IP * 0.5 * beta.cos(),
        "exponent 0",
    );
}

/// `shade_surface` (the one shading path of both renderers) on a Phong-shaded triangle in the
/// plane with normal `n`, with a white material: its colour is `Ka Ia` plus every light's term.
#[test]
fn shade_surface_adds_ka_ia_to_every_lights_term() {
    let (n, t, b) = frame();
    let l1 = rotate(n, t, 0.4);
    let l2 = rotate(n, b, 0.9);
    let ia = Vec3::new(0.2, 0.4, 0.6);
    let corners = [DVec3::ZERO, t, b].map(f);
    let scene = Scene {
        width: 1,
        height: 1,
        background: [0.0; 4],
        camera: Camera {
            view: DMat4::IDENTITY,
            projection: DMat4::IDENTITY,
            parallel: true,
        },
        ambient: ia,
        lights: vec![directional(l1), directional(l2)],
        materials: vec![Material {
            color: Vec3::ONE,
            ka: 0.25,
            ..material(0.6, 0.0, 1.0)
        }],
        textures: Vec::new(),
        objects: vec![Object {
            name: "plane".into(),
            mesh: Mesh {
                positions: corners.to_vec(),
                normals: vec![f(n); 3],
                uvs: vec![Vec2::ZERO; 3],
                triangles: vec![[0, 1, 2]],
                materials: vec![0],
            },
            transform: DMat4::IDENTITY,
            shading: ShadingMode::Phong,
        }],
        cull_backfaces: false,
    };
    let prepared = prepare(&scene).expect("prepare");
    let shaded = shade_surface(
        &prepared.view(),
        0,
        [0.2, 0.3, 0.5],
        Viewer::Ray(f(-n)),
        |_, _, _| true,
    );
    close(
        shaded.color,
        ia.as_dvec3() * 0.25 + IP * 0.6 * (0.4_f64.cos() + 0.9_f64.cos()),
        "Ka Ia + sum Kd Ip cos",
    );
}

/// A 5 x 3 texture whose texel (i, j) is `g(i, j) = (i, j, 10 + i j)`, at `offset` in a longer
/// texel buffer. `g` is bilinear, so bilinear interpolation reproduces it exactly between
/// texel centres.
fn texture(offset: usize) -> Vec<[f32; 4]> {
    let mut texels = vec![[-100.0; 4]; offset];
    for j in 0..3 {
        for i in 0..5 {
            texels.push([i as f32, j as f32, 10.0 + (i * j) as f32, 1.0]);
        }
    }
    texels.push([-100.0; 4]);
    texels
}

fn g(x: f64, y: f64) -> DVec3 {
    DVec3::new(x, y, 10.0 + x * y)
}

#[test]
fn bilinear_lookup_returns_texels_at_their_centres() {
    let texels = texture(7);
    for j in 0..3 {
        for i in 0..5 {
            let (u, v) = ((i as f32 + 0.5) / 5.0, (j as f32 + 0.5) / 3.0);
            close(
                sample_bilinear(&texels, 7, 5, 3, u, v),
                g(f64::from(i), f64::from(j)),
                &format!("texel ({i}, {j})"),
            );
            // Repeat: one period to either side.
            for (du, dv) in [(1.0, 0.0), (-1.0, 2.0), (3.0, -1.0)] {
                close(
                    sample_bilinear(&texels, 7, 5, 3, u + du, v + dv),
                    g(f64::from(i), f64::from(j)),
                    &format!("texel ({i}, {j}) repeated by ({du}, {dv})"),
                );
            }
        }
    }
}

#[test]
fn bilinear_lookup_reproduces_a_bilinear_function_between_centres() {
    let texels = texture(0);
    for a in 0..=16 {
        for b in 0..=8 {
            // x = u w - 0.5 in [0, 4], y = v h - 0.5 in [0, 2].
            let (x, y) = (f64::from(a) * 0.25, f64::from(b) * 0.25);
            let (u, v) = (((x + 0.5) / 5.0) as f32, ((y + 0.5) / 3.0) as f32);
            close(
                sample_bilinear(&texels, 0, 5, 3, u, v),
                g(x, y),
                &format!("({x}, {y})"),
            );
        }
    }
}

#[test]
fn bilinear_lookup_wraps_at_the_borders() {
    let texels = texture(3);
    // u = 0 is half way between the last column (4) and the first (0); v = 0 between the
    // last row (2) and the first (0). u = 1 is the same place.
    let mid = |a: DVec3, b: DVec3| (a + b) * 0.5;
    let centre_v = 0.5 / 3.0;
    for u in [0.0_f32, 1.0, -1.0] {
        close(
            sample_bilinear(&texels, 3, 5, 3, u, centre_v),
            mid(g(4.0, 0.0), g(0.0, 0.0)),
            &format!("left/right border at u = {u}"),
        );
    }
    close(
        sample_bilinear(&texels, 3, 5, 3, 0.5 / 5.0, 0.0),
        mid(g(0.0, 2.0), g(0.0, 0.0)),
        "top/bottom border",
    );
    close(
        sample_bilinear(&texels, 3, 5, 3, 0.0, 0.0),
        (g(0.0, 0.0) + g(4.0, 0.0) + g(0.0, 2.0) + g(4.0, 2.0)) * 0.25,
        "corner: the four corner texels",
    );
    // A quarter of the way from the last column's centre to the wrap: 3/4 of it, 1/4 of the
    // first column.
    let x = 4.25_f64;
    close(
        sample_bilinear(&texels, 3, 5, 3, ((x + 0.5) / 5.0) as f32, centre_v),
        g(4.0, 0.0) * 0.75 + g(0.0, 0.0) * 0.25,
        "between the last column and the wrapped first",
    );
}
