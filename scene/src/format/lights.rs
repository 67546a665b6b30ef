//! `[[lights]]` to `kernel::shade::Light` (Course IX.3): directional, point and spot lights.

use imsynth_kernel::scene::Light;

use super::check::{
    check_params, color, direction, in_range, invalid, point, positive, to_f32, vec3_f32, Invalid,
};
use super::file::{LightEntry, LightKind};
use super::locate::FieldPath;

/// Light intensity when `color` is not given.
pub const DEFAULT_LIGHT_COLOR: [f64; 3] = [1.0, 1.0, 1.0];
/// Attenuation `(c, l, q)` when not given: none.
pub const DEFAULT_ATTENUATION: [f64; 3] = [1.0, 0.0, 0.0];
/// Spot exponent when not given.
pub const DEFAULT_SPOT_EXPONENT: f64 = 1.0;

/// Converts light `entry`; `path` is `lights[i]`.
///
/// # Errors
/// A missing, extra or invalid field.
pub fn build_light(entry: &LightEntry, path: &FieldPath) -> Result<Light, Invalid> {
    let present = [
        ("direction", entry.direction.is_some()),
        ("position", entry.position.is_some()),
        ("color", entry.color.is_some()),
        ("attenuation", entry.attenuation.is_some()),
        ("cutoff_deg", entry.cutoff_deg.is_some()),
        ("exponent", entry.exponent.is_some()),
    ];
    let (kind, allowed, required): (_, &[&str], &[&str]) = match entry.kind {
        LightKind::Directional => ("directional", &["color"], &["direction"]),
        LightKind::Point => ("point", &["color", "attenuation"], &["position"]),
        LightKind::Spot => (
            "spot",
            &["color", "attenuation", "exponent"],
            &["position", "direction", "cutoff_deg"],
        ),
    };
    check_params(
        path,
        &format!("kind = \"{kind}\""),
        &present,
        allowed,
        required,
    )?;
    let color = color(
        &path.key("color"),
        entry.color.unwrap_or(DEFAULT_LIGHT_COLOR),
    )?;
    let dir = || {
        let p = path.key("direction");
        direction(&p, entry.direction.unwrap_or_default()).and_then(|d| vec3_f32(&p, d.to_array()))
    };
    let position = || {
        let p = path.key("position");
        point(&p, entry.position.unwrap_or_default()).and_then(|q| vec3_f32(&p, q.to_array()))
    };
    Ok(match entry.kind {
        LightKind::Directional => Light::Directional {
            direction: dir()?,
            color,
        },
        LightKind::Point => Light::Point {
            position: position()?,
            color,
            attenuation: attenuation(entry, path)?,
        },
        LightKind::Spot => {
            let cutoff = in_range(
                &path.key("cutoff_deg"),
                entry.cutoff_deg.unwrap_or(f64::NAN),
                0.0,
                90.0,
            )?;
            if cutoff == 0.0 {
                return invalid(&path.key("cutoff_deg"), "must be > 0");
            }
            let exponent = entry.exponent.unwrap_or(DEFAULT_SPOT_EXPONENT);
            let exponent = in_range(&path.key("exponent"), exponent, 0.0, f64::from(f32::MAX))?;
            Light::Spot {
                position: position()?,
                direction: dir()?,
                color,
                attenuation: attenuation(entry, path)?,
                cutoff: to_f32(&path.key("cutoff_deg"), cutoff.to_radians())?,
                exponent: exponent as f32,
            }
        }
    })
}

/// Attenuation `(c, l, q)` of `1 / (c + l d + q d²)`: each finite and >= 0, and `c + l + q > 0`
/// so the factor is finite for every distance d > 0.
fn attenuation(entry: &LightEntry, path: &FieldPath) -> Result<[f32; 3], Invalid> {
    let p = path.key("attenuation");
    let a = color(&p, entry.attenuation.unwrap_or(DEFAULT_ATTENUATION))?;
    positive(&p, f64::from(a.x + a.y + a.z)).map_err(|_| Invalid {
        field: p.clone(),
        message: "must not be all zero".into(),
    })?;
    Ok(a.to_array())
}
