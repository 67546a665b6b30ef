//! `[camera]` to `kernel::scene::Camera`: a placement (look-at, the course's observer, or a
//! PHIGS view) and a projection (Course VI.3; `kernel::reference_frame`, `kernel::projection`).
//!
//! Parallel projections other than the front view are defined by the course relative to the
//! world axes, for an observer looking down -z from +z. Here the placement plays that front
//! view: the projection's rotation (orthographic top/side, isometric, dimetric, trimetric) or
//! shear (cavalier, cabinet) is applied about the target point, which lies on the view axis at
//! the placement's distance `d`. So with `look_at = { eye = [0, 0, d], target = [0, 0, 0] }`
//! the matrices are exactly `kernel::projection`'s world-axis ones (a test checks this). The
//! rotation goes into `Camera::view` (which stays rigid, so depth is a true distance), the
//! shear into `Camera::projection`.

use glam::{DMat4, DVec3, DVec4};
use imsynth_kernel::projection::{
    axonometric_rotation, dimetric_angles, frustum, oblique_shear, orthographic, perspective_fov,
    perspective_screen_distance, tan_half_fov_in_range, OrthoView, ProjectionError, CABINET_RATIO,
    CAVALIER_RATIO, ISOMETRIC_PHI, ISOMETRIC_THETA, MAX_TAN_HALF_FOV,
};
use imsynth_kernel::reference_frame::{look_at, observer_view, PhigsView};
use imsynth_kernel::scene::Camera;
use imsynth_kernel::transform::Transform3;

use super::check::{
    check_params, direction, dvec3, finite, in_range, invalid, point, positive, within_range,
    Invalid,
};
use super::file::{CameraSection, OrthoViewName, Phigs, ProjectionKind};
use super::locate::FieldPath;

/// Vertical field of view of a perspective camera that gives neither `fov_deg` nor a screen
/// distance.
pub const DEFAULT_FOV_DEG: f64 = 45.0;
/// Near plane distance when `near` is not given.
pub const DEFAULT_NEAR: f64 = 0.1;
/// Far plane distance when `far` is not given.
pub const DEFAULT_FAR: f64 = 1000.0;
/// Half height of the screen window of a perspective given by its screen distance D, when
/// `screen_half_height` is not given.
pub const DEFAULT_SCREEN_HALF_HEIGHT: f64 = 1.0;

/// Where the camera is: world to view, the distance from the eye to the target along -z, and
/// the observer's screen distance D when it gave one.
struct Placement {
    view: Transform3,
    pivot: f64,
    screen_distance: Option<f64>,
}

/// Builds the camera of `camera` for a `width x height` image; `path` is `camera`.
///
/// # Errors
/// The first invalid or inconsistent field.
pub fn build_camera(
    camera: &CameraSection,
    width: u32,
    height: u32,
    path: &FieldPath,
) -> Result<Camera, Invalid> {
    let given = [
        ("look_at", camera.look_at.is_some()),
        ("observer", camera.observer.is_some()),
        ("phigs", camera.phigs.is_some()),
    ];
    let mut placements = given.iter().filter(|(_, g)| *g).map(|(n, _)| *n);
    let Some(first) = placements.next() else {
        return invalid(path, "needs one of look_at, observer, phigs");
    };
    if let Some(second) = placements.next() {
        return invalid(
            &path.key(second),
            format!("only one of look_at, observer, phigs may be given (also {first})"),
        );
    }
    let aspect = f64::from(width) / f64::from(height);
    if let Some(phigs) = &camera.phigs {
        check_params(
            path,
            "phigs (its window, front, back and parallel set the projection)",
            &projection_params(camera),
            &[],
            &[],
        )?;
        let camera = phigs_camera(phigs, &path.key("phigs"))?;
        return eye_in_range(camera, &path.key("phigs"));
    }
    let placement = placement(camera, path)?;
    let built = projected_camera(camera, &placement, aspect, path)?;
    let name = if camera.look_at.is_some() {
        "look_at"
    } else {
        "observer"
    };
    eye_in_range(built, &path.key(name))
}

/// `camera` if its eye (the centre of projection, or the view's origin for a parallel one)
/// lies in the renderers' coordinate range; `path` names the placement.
fn eye_in_range(camera: Camera, path: &FieldPath) -> Result<Camera, Invalid> {
    let eye = camera.view.inverse().transform_point3(DVec3::ZERO);
    within_range(path, "the eye ", eye, eye)?;
    Ok(camera)
}

/// Which of the projection's flat fields are given (including near and far).
fn projection_params(c: &CameraSection) -> [(&'static str, bool); 13] {
    [
        ("projection", c.projection.is_some()),
        ("fov_deg", c.fov_deg.is_some()),
        ("screen_distance", c.screen_distance.is_some()),
        ("screen_half_height", c.screen_half_height.is_some()),
        ("view", c.view.is_some()),
        ("window", c.window.is_some()),
        ("half_height", c.half_height.is_some()),
        ("ratio", c.ratio.is_some()),
        ("phi_deg", c.phi_deg.is_some()),
        ("theta_deg", c.theta_deg.is_some()),
        ("alpha_deg", c.alpha_deg.is_some()),
        ("near", c.near.is_some()),
        ("far", c.far.is_some()),
    ]
}

/// The look-at or observer placement.
fn placement(camera: &CameraSection, path: &FieldPath) -> Result<Placement, Invalid> {
    if let Some(l) = &camera.look_at {
        let p = path.key("look_at");
        let eye = point(&p.key("eye"), l.eye)?;
        let target = point(&p.key("target"), l.target)?;
        let up = direction(&p.key("up"), l.up.unwrap_or([0.0, 1.0, 0.0]))?;
        let pivot = (target - eye).length();
        if !(pivot > 0.0 && pivot.is_finite()) {
            return invalid(&p.key("target"), "must differ from eye");
        }
        let view = look_at(eye, target, up).ok_or_else(|| Invalid {
            field: p.key("up"),
            message: "must not be parallel to target - eye".into(),
        })?;
        return Ok(Placement {
            view,
            pivot,
            screen_distance: None,
        });
    }
    let Some(o) = &camera.observer else {
        unreachable!("build_camera checked that one placement is given")
    };
    let p = path.key("observer");
    let rho = positive(&p.key("distance"), o.distance)?;
    let theta = finite(&p.key("theta_deg"), o.theta_deg)?.to_radians();
    let phi = finite(&p.key("phi_deg"), o.phi_deg)?.to_radians();
    let target = point(&p.key("target"), o.target.unwrap_or([0.0; 3]))?;
    let screen_distance = o
        .screen_distance
        .map(|d| positive(&p.key("screen_distance"), d))
        .transpose()?;
    let view = observer_view(target, rho, theta, phi).ok_or_else(|| Invalid {
        field: p.clone(),
        message: "does not define a view".into(),
    })?;
    Ok(Placement {
        view,
        pivot: rho,
        screen_distance,
    })
}

/// `kernel::projection`'s error, placed at the camera table.
fn projection_error(path: &FieldPath) -> impl FnOnce(ProjectionError) -> Invalid + '_ {
    move |e| Invalid {
        field: path.clone(),
        message: e.to_string(),
    }
}

/// `m` applied about the target: `T(0, 0, -d) * m * T(0, 0, d)` in view space.
fn about_pivot(m: DMat4, d: f64) -> DMat4 {
    DMat4::from_translation(DVec3::new(0.0, 0.0, -d))
        * m
        * DMat4::from_translation(DVec3::new(0.0, 0.0, d))
}

/// The camera of a look-at or observer placement with `camera.projection`.
fn projected_camera(
    camera: &CameraSection,
    placement: &Placement,
    aspect: f64,
    path: &FieldPath,
) -> Result<Camera, Invalid> {
    use ProjectionKind as K;
    let kind = camera.projection.unwrap_or(K::Perspective);
    const EXTENT: [&str; 2] = ["window", "half_height"];
    let (allowed, required): (&[&str], &[&str]) = match kind {
        K::Perspective => (&["fov_deg", "screen_distance", "screen_half_height"], &[]),
        K::Orthographic => (&["view", "window", "half_height"], &[]),
        K::Isometric => (&EXTENT, &[]),
        K::Dimetric => (&EXTENT, &["ratio"]),
        K::Trimetric => (&EXTENT, &["phi_deg", "theta_deg"]),
        K::Cavalier | K::Cabinet => (&EXTENT, &["alpha_deg"]),
    };
    let common = ["projection", "near", "far"];
    let allowed: Vec<&str> = allowed.iter().copied().chain(common).collect();
    let what = format!("projection = \"{}\"", kind.name());
    check_params(path, &what, &projection_params(camera), &allowed, required)?;
    let near = finite(&path.key("near"), camera.near.unwrap_or(DEFAULT_NEAR))?;
    let far = finite(&path.key("far"), camera.far.unwrap_or(DEFAULT_FAR))?;
    if far <= near {
        return invalid(
            &path.key("far"),
            format!("must be > near ({near}), got {far}"),
        );
    }
    if kind == K::Perspective {
        let projection = perspective(camera, placement, aspect, near, far, path)?;
        return Ok(Camera {
            view: placement.view.matrix(),
            projection,
            parallel: false,
        });
    }
    if placement.screen_distance.is_some() {
        return invalid(
            &path.key("observer").key("screen_distance"),
            format!("only used with projection = \"perspective\", not {what}"),
        );
    }
    let [l, b, r, t] = parallel_window(camera, placement.pivot, aspect, path)?;
    let box_projection = orthographic(l, r, b, t, near, far).map_err(projection_error(path))?;
    let angle =
        |name: &str, v: Option<f64>| finite(&path.key(name), v.unwrap_or(0.0)).map(f64::to_radians);
    let (rotation, shear) = match kind {
        K::Orthographic => (ortho_view(camera.view).view_rotation(), DMat4::IDENTITY),
        K::Isometric => (
            axonometric_rotation(ISOMETRIC_PHI, ISOMETRIC_THETA),
            DMat4::IDENTITY,
        ),
        K::Dimetric => {
            let ratio = in_range(
                &path.key("ratio"),
                camera.ratio.unwrap_or(f64::NAN),
                0.0,
                1.0,
            )?;
            let (phi, theta) = dimetric_angles(ratio).map_err(projection_error(path))?;
            (axonometric_rotation(phi, theta), DMat4::IDENTITY)
        }
        K::Trimetric => {
            let rotation = axonometric_rotation(
                angle("phi_deg", camera.phi_deg)?,
                angle("theta_deg", camera.theta_deg)?,
            );
            (rotation, DMat4::IDENTITY)
        }
        K::Cavalier | K::Cabinet => {
            let ratio = if kind == K::Cavalier {
                CAVALIER_RATIO
            } else {
                CABINET_RATIO
            };
            (
                DMat4::IDENTITY,
                oblique_shear(angle("alpha_deg", camera.alpha_deg)?, ratio),
            )
        }
        K::Perspective => unreachable!("handled above"),
    };
    let d = placement.pivot;
    Ok(Camera {
        view: about_pivot(rotation, d) * placement.view.matrix(),
        projection: box_projection * about_pivot(shear, d),
        parallel: true,
    })
}

/// The kernel's principal view for `camera.view` (front when not given).
fn ortho_view(view: Option<OrthoViewName>) -> OrthoView {
    match view.unwrap_or(OrthoViewName::Front) {
        OrthoViewName::Front => OrthoView::Front,
        OrthoViewName::Top => OrthoView::Top,
        OrthoViewName::Side => OrthoView::Side,
    }
}

/// The perspective matrix from `fov_deg`, or from a screen distance D (the camera's or the
/// observer's) with `screen_half_height`, or from [`DEFAULT_FOV_DEG`].
fn perspective(
    camera: &CameraSection,
    placement: &Placement,
    aspect: f64,
    near: f64,
    far: f64,
    path: &FieldPath,
) -> Result<DMat4, Invalid> {
    positive(&path.key("near"), near)?;
    let screen_distance = match (camera.screen_distance, placement.screen_distance) {
        (Some(_), Some(_)) => {
            return invalid(
                &path.key("screen_distance"),
                "given both here and in camera.observer",
            );
        }
        (Some(d), None) => Some(positive(&path.key("screen_distance"), d)?),
        (None, d) => d,
    };
    match (camera.fov_deg, screen_distance) {
        (Some(_), Some(_)) => invalid(
            &path.key("fov_deg"),
            "give fov_deg or a screen distance, not both",
        ),
        (fov, None) => {
            if camera.screen_half_height.is_some() {
                return invalid(
                    &path.key("screen_half_height"),
                    "only used with a screen distance",
                );
            }
            let fov = fov.unwrap_or(DEFAULT_FOV_DEG);
            if !tan_half_fov_in_range((0.5 * fov).to_radians().tan()) {
                let [lo, hi] =
                    [1.0 / MAX_TAN_HALF_FOV, MAX_TAN_HALF_FOV].map(|t| 2.0 * t.atan().to_degrees());
                return invalid(
                    &path.key("fov_deg"),
                    format!(
                        "must be in [{lo:.5}, {hi:.5}] (tan(fov / 2) in [2^-10, 2^10]), got {fov}"
                    ),
                );
            }
            perspective_fov(fov.to_radians(), aspect, near, far).map_err(projection_error(path))
        }
        (None, Some(d)) => {
            let hh = positive(
                &path.key("screen_half_height"),
                camera
                    .screen_half_height
                    .unwrap_or(DEFAULT_SCREEN_HALF_HEIGHT),
            )?;
            if !tan_half_fov_in_range(hh / d) {
                return invalid(
                    &path.key("screen_half_height"),
                    format!(
                        "screen_half_height / screen distance (tan(fov / 2)) must be in [2^-10, 2^10], got {hh} / {d}"
                    ),
                );
            }
            perspective_screen_distance(d, hh * aspect, hh, near, far)
                .map_err(projection_error(path))
        }
    }
}

/// The view window `[left, bottom, right, top]` of a parallel projection: `window`, or a
/// window centred on the view axis with `half_height` (width from the image's aspect), by
/// default the one a [`DEFAULT_FOV_DEG`] perspective shows at the target's distance `d`:
/// `half_height = d tan(fov / 2)`.
fn parallel_window(
    camera: &CameraSection,
    d: f64,
    aspect: f64,
    path: &FieldPath,
) -> Result<[f64; 4], Invalid> {
    match (camera.window, camera.half_height) {
        (Some(_), Some(_)) => invalid(
            &path.key("half_height"),
            "give window or half_height, not both",
        ),
        (Some(w), None) => window(&path.key("window"), w, "[left, bottom, right, top]"),
        (None, h) => {
            let h = match h {
                Some(h) => positive(&path.key("half_height"), h)?,
                None => d * (DEFAULT_FOV_DEG.to_radians() / 2.0).tan(),
            };
            Ok([-h * aspect, -h, h * aspect, h])
        }
    }
}

/// A finite window `[x0, y0, x1, y1]` with `x0 < x1`, `y0 < y1`.
fn window(path: &FieldPath, w: [f64; 4], layout: &str) -> Result<[f64; 4], Invalid> {
    if w.iter().any(|x| !x.is_finite()) || !(w[0] < w[2] && w[1] < w[3]) {
        return invalid(
            path,
            format!("must be {layout} with finite left < right and bottom < top, got {w:?}"),
        );
    }
    Ok(w)
}

/// The camera of a PHIGS view (thesis App. A.5; `kernel::reference_frame::PhigsView`): world to view
/// with the PRP at the origin, and either the off-axis frustum through the window (perspective)
/// or the shear that sends the direction of projection to -z, fixing the view plane
/// `z = -d`, followed by the orthographic box of the window (parallel; Foley et al. §6.5).
fn phigs_camera(p: &Phigs, path: &FieldPath) -> Result<Camera, Invalid> {
    let view = PhigsView {
        vrp: point(&path.key("vrp"), p.vrp)?,
        vpn: direction(&path.key("vpn"), p.vpn)?,
        vup: direction(&path.key("vup"), p.vup)?,
        prp: dvec3(&path.key("prp"), p.prp)?,
        window: window(&path.key("window"), p.window, "[umin, vmin, umax, vmax]")?,
        front: finite(&path.key("front"), p.front)?,
        back: finite(&path.key("back"), p.back)?,
        parallel: p.parallel.unwrap_or(false),
    };
    if view.back >= view.front {
        return invalid(
            &path.key("back"),
            format!("must be < front ({}), got {}", view.front, view.back),
        );
    }
    if view.prp.z <= 0.0 {
        return invalid(&path.key("prp"), "its n (third) component must be > 0: the PRP must be on the viewer's side of the view plane");
    }
    if !view.parallel && view.prp.z <= view.front {
        return invalid(
            &path.key("prp"),
            "its n (third) component must be > front for a perspective view",
        );
    }
    let world_to_view = view.view().ok_or_else(|| Invalid {
        field: path.key("vup"),
        message: "must not be parallel to vpn".into(),
    })?;
    let volume = view.view_volume().ok_or_else(|| Invalid {
        field: path.clone(),
        message: "does not define a view volume".into(),
    })?;
    let [l, b, r, t] = volume.window_in_view();
    let (n, f, d) = (volume.near, volume.far, volume.view_plane_distance);
    let projection = if view.parallel {
        let dop = volume.direction_of_projection();
        let (sx, sy) = (dop.x / dop.z, dop.y / dop.z);
        let shear = DMat4::from_cols(
            DVec4::X,
            DVec4::Y,
            DVec4::new(-sx, -sy, 1.0, 0.0),
            DVec4::new(-sx * d, -sy * d, 0.0, 1.0),
        );
        orthographic(l, r, b, t, n, f).map(|m| m * shear)
    } else {
        frustum(l * n / d, r * n / d, b * n / d, t * n / d, n, f)
    }
    .map_err(projection_error(path))?;
    if !projection.is_finite() {
        return invalid(path, "the view volume is too extreme to represent");
    }
    Ok(Camera {
        view: world_to_view.matrix(),
        projection,
        parallel: view.parallel,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use imsynth_kernel::projection::{
        cabinet, cavalier, dimetric, isometric, orthographic_view, trimetric, ViewBox,
    };
    use std::f64::consts::PI;

    fn section(toml_text: &str) -> CameraSection {
        toml::from_str(toml_text).unwrap()
    }

    fn camera(toml_text: &str) -> Camera {
        build_camera(
            &section(toml_text),
            200,
            100,
            &FieldPath::root().key("camera"),
        )
        .unwrap()
    }

    fn assert_near(a: DMat4, b: DMat4) {
        let diff = (a - b)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(diff < 1e-12, "matrices differ by {diff}:\n{a}\n{b}");
    }

    /// Camera on +z at distance 5 looking at the origin: the course's front view.
    const FRONT: &str =
        "look_at = { eye = [0, 0, 5], target = [0, 0, 0] }\nnear = 1\nfar = 9\nhalf_height = 2\n";

    #[test]
    fn parallel_projections_about_the_target_equal_kernel_world_axis_projections() {
        // Kernel matrices assume the eye at the world origin; ours has it 5 units back, so the
        // kernel's box is shifted by -5 in depth.
        let vb = ViewBox::centered(4.0, 2.0, 1.0 - 5.0, 9.0 - 5.0);
        let world_to_clip = |extra: &str| {
            let c = camera(&format!("{FRONT}{extra}"));
            assert!(c.parallel);
            c.projection * c.view
        };
        assert_near(
            world_to_clip("projection = \"orthographic\"\nview = \"top\""),
            orthographic_view(OrthoView::Top, vb).unwrap(),
        );
        assert_near(
            world_to_clip("projection = \"orthographic\"\nview = \"side\""),
            orthographic_view(OrthoView::Side, vb).unwrap(),
        );
        assert_near(
            world_to_clip("projection = \"isometric\""),
            isometric(vb).unwrap(),
        );
        assert_near(
            world_to_clip("projection = \"dimetric\"\nratio = 0.5"),
            dimetric(0.5, vb).unwrap(),
        );
        let tri = trimetric(20f64.to_radians(), 30f64.to_radians(), vb).unwrap();
        assert_near(
            world_to_clip("projection = \"trimetric\"\nphi_deg = 20\ntheta_deg = 30"),
            tri,
        );
        assert_near(
            world_to_clip("projection = \"cavalier\"\nalpha_deg = 30"),
            cavalier(PI / 6.0, vb).unwrap(),
        );
        assert_near(
            world_to_clip("projection = \"cabinet\"\nalpha_deg = 45"),
            cabinet(PI / 4.0, vb).unwrap(),
        );
    }

    #[test]
    fn parallel_view_stays_rigid() {
        for (p, extra) in [
            ("isometric", ""),
            ("cavalier", "alpha_deg = 30"),
            ("orthographic", "view = \"top\""),
        ] {
            let c = camera(&format!("{FRONT}projection = \"{p}\"\n{extra}"));
            let q = glam::DMat3::from_mat4(c.view);
            assert_near(DMat4::from_mat3(q.transpose() * q), DMat4::IDENTITY);
        }
    }

    #[test]
    fn perspective_fov_and_screen_distance_agree() {
        // fov 90 degrees <=> D = 1 with screen half height 1.
        let a = camera("look_at = { eye = [1, 2, 3], target = [0, 0, 0] }\nfov_deg = 90");
        let b = camera("look_at = { eye = [1, 2, 3], target = [0, 0, 0] }\nscreen_distance = 1");
        assert_near(a.projection, b.projection);
        assert!(!a.parallel);
        let c = camera("observer = { distance = 4, theta_deg = 30, phi_deg = 20, screen_distance = 2 }\nscreen_half_height = 2");
        assert_near(c.projection, a.projection);
        let expected = perspective_fov(PI / 2.0, 2.0, DEFAULT_NEAR, DEFAULT_FAR).unwrap();
        assert_near(a.projection, expected);
    }

    #[test]
    fn default_parallel_window_matches_default_perspective_at_target() {
        let c = camera(
            "look_at = { eye = [0, 0, 5], target = [0, 0, 0] }\nprojection = \"orthographic\"",
        );
        // The target plane's top edge y = 5 tan(22.5 deg) maps to the top of the image (clip -1).
        let top = c.projection
            * c.view
            * DVec4::new(
                0.0,
                5.0 * (DEFAULT_FOV_DEG.to_radians() / 2.0).tan(),
                0.0,
                1.0,
            );
        assert!((top.y / top.w + 1.0).abs() < 1e-12, "{top}");
    }

    #[test]
    fn phigs_parallel_projects_along_dop_onto_the_window() {
        // Oblique parallel view: PRP off the window centre.
        let c = camera(
            "phigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 1, 0], prp = [1, 1, 4], window = [-2, -2, 2, 2], front = 1, back = -5, parallel = true }",
        );
        assert!(c.parallel);
        let m = c.projection * c.view;
        let ndc = |p: DVec3| {
            let q = m * p.extend(1.0);
            q.truncate() / q.w
        };
        // A window corner on the view plane maps to the clip corner; moving along the DOP
        // (from PRP to the window centre: (-1, -1, -4)) keeps x, y.
        let corner = ndc(DVec3::new(2.0, 2.0, 0.0));
        assert!(
            (corner.x - 1.0).abs() < 1e-12 && (corner.y + 1.0).abs() < 1e-12,
            "{corner}"
        );
        let moved = ndc(DVec3::new(2.0, 2.0, 0.0) + 0.5 * DVec3::new(-1.0, -1.0, -4.0));
        assert!(
            (moved.truncate() - corner.truncate()).length() < 1e-12,
            "{moved} vs {corner}"
        );
        // Front and back planes at depth 0 and 1.
        assert!(ndc(DVec3::new(0.0, 0.0, 1.0)).z.abs() < 1e-12);
        assert!((ndc(DVec3::new(0.0, 0.0, -5.0)).z - 1.0).abs() < 1e-12);
    }

    #[test]
    fn phigs_perspective_maps_window_to_clip_square() {
        let c = camera(
            "phigs = { vrp = [0, 0, 0], vpn = [0, 0, 1], vup = [0, 1, 0], prp = [0, 0, 10], window = [-1, -2, 3, 2], front = 5, back = -5 }",
        );
        assert!(!c.parallel);
        let q = c.projection * c.view * DVec4::new(3.0, 2.0, 0.0, 1.0);
        assert!(
            (q.x / q.w - 1.0).abs() < 1e-12 && (q.y / q.w + 1.0).abs() < 1e-12,
            "{q}"
        );
        let near = c.projection * c.view * DVec4::new(0.0, 0.0, 5.0, 1.0);
        assert!((near.z / near.w).abs() < 1e-12);
    }
}
