//! Value checks shared by the scene converters: each names the field it rejects, so the error
//! can be placed in the file.

use glam::{DVec3, Vec3};
use imsynth_kernel::scene::{in_coordinate_range, MAX_COORDINATE};

use super::locate::FieldPath;

/// A value the scene file may not contain, with its field path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Invalid {
    /// Which field.
    pub field: FieldPath,
    /// What is wrong with it.
    pub message: String,
}

/// `Err(Invalid)` at `field`.
pub fn invalid<T>(field: &FieldPath, message: impl Into<String>) -> Result<T, Invalid> {
    Err(Invalid {
        field: field.clone(),
        message: message.into(),
    })
}

/// `x` if it is finite.
pub fn finite(field: &FieldPath, x: f64) -> Result<f64, Invalid> {
    if x.is_finite() {
        Ok(x)
    } else {
        invalid(field, format!("must be finite, got {x}"))
    }
}

/// `x` if it is finite and > 0.
pub fn positive(field: &FieldPath, x: f64) -> Result<f64, Invalid> {
    if finite(field, x)? > 0.0 {
        Ok(x)
    } else {
        invalid(field, format!("must be > 0, got {x}"))
    }
}

/// `x` if it lies in `[lo, hi]`.
pub fn in_range(field: &FieldPath, x: f64, lo: f64, hi: f64) -> Result<f64, Invalid> {
    if (lo..=hi).contains(&x) {
        Ok(x)
    } else {
        invalid(field, format!("must be in [{lo}, {hi}], got {x}"))
    }
}

/// `x` as f32 if it is finite and stays finite in f32.
pub fn to_f32(field: &FieldPath, x: f64) -> Result<f32, Invalid> {
    let y = finite(field, x)? as f32;
    if y.is_finite() {
        Ok(y)
    } else {
        invalid(field, format!("{x} is out of the f32 range"))
    }
}

/// A finite point or vector.
pub fn dvec3(field: &FieldPath, v: [f64; 3]) -> Result<DVec3, Invalid> {
    let d = DVec3::from_array(v);
    if d.is_finite() {
        Ok(d)
    } else {
        invalid(field, format!("must be finite, got {v:?}"))
    }
}

/// A point in the renderers' coordinate range ([`MAX_COORDINATE`]).
pub fn point(field: &FieldPath, v: [f64; 3]) -> Result<DVec3, Invalid> {
    let d = dvec3(field, v)?;
    within_range(field, "", d, d)?;
    Ok(d)
}

/// Checks that the box `[lo, hi]` (`what` names it in the message, e.g. "the transformed
/// bounding box ") lies within the renderers' coordinate range ([`MAX_COORDINATE`]).
pub fn within_range(field: &FieldPath, what: &str, lo: DVec3, hi: DVec3) -> Result<(), Invalid> {
    if in_coordinate_range(lo.to_array()) && in_coordinate_range(hi.to_array()) {
        return Ok(());
    }
    let shown = if lo == hi {
        format!("{:?}", lo.to_array())
    } else {
        format!("{:?} .. {:?}", lo.to_array(), hi.to_array())
    };
    invalid(
        field,
        format!("{what}must lie within +-{MAX_COORDINATE} (2^24) in every coordinate, got {shown}"),
    )
}

/// A finite, nonzero direction.
pub fn direction(field: &FieldPath, v: [f64; 3]) -> Result<DVec3, Invalid> {
    let d = dvec3(field, v)?;
    if d.length_squared() > 0.0 && d.length_squared().is_finite() {
        Ok(d)
    } else {
        invalid(
            field,
            format!("must be a finite, nonzero direction, got {v:?}"),
        )
    }
}

/// A vector representable in f32.
pub fn vec3_f32(field: &FieldPath, v: [f64; 3]) -> Result<Vec3, Invalid> {
    let d = dvec3(field, v)?.as_vec3();
    if d.is_finite() {
        Ok(d)
    } else {
        invalid(field, format!("{v:?} is out of the f32 range"))
    }
}

/// A colour or intensity: every component finite and >= 0.
pub fn color(field: &FieldPath, v: [f64; 3]) -> Result<Vec3, Invalid> {
    let c = vec3_f32(field, v)?;
    if c.min_element() >= 0.0 {
        Ok(c)
    } else {
        invalid(field, format!("components must be >= 0, got {v:?}"))
    }
}

/// Checks that of the optional parameters `present` (name, given?), only those in `allowed`
/// are given, and every one in `required` is. `what` names the variant for messages, e.g.
/// `kind = "sphere"`.
pub fn check_params(
    path: &FieldPath,
    what: &str,
    present: &[(&'static str, bool)],
    allowed: &[&str],
    required: &[&str],
) -> Result<(), Invalid> {
    for &(name, given) in present {
        if given && !allowed.contains(&name) && !required.contains(&name) {
            let list = required
                .iter()
                .chain(allowed)
                .copied()
                .collect::<Vec<_>>()
                .join(", ");
            let hint = if list.is_empty() {
                "it takes none".to_string()
            } else {
                format!("it takes {list}")
            };
            return invalid(&path.key(name), format!("not used with {what} ({hint})"));
        }
    }
    for &name in required {
        if !present.iter().any(|&(n, given)| n == name && given) {
            return invalid(&path.key(name), format!("required with {what}"));
        }
    }
    Ok(())
}
