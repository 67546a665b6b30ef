//! The six result styles of the thesis (3.5: "A, wireframe; B, sketches; C, flat color;
//! D, two-tone; E, Gouraud shading; F, shading plus specular brights"), as a function from the
//! z-buffer's framebuffer and the line image to a colour image.
//!
//! - [`Style::Wireframe`]: every edge of every mesh, on paper;
//! - [`Style::Sketches`]: the sketches alone, on paper;
//! - [`Style::Flat`]: each visible triangle in its material's colour, unlit, with sketches
//!   (the classical-animation look of Figure 2.3);
//! - [`Style::TwoTone`]: the flat colour, darkened where the surface turns away from a light
//!   (`N.L <= threshold`), with sketches;
//! - [`Style::Gouraud`]: the z-buffer's Gouraud shading without highlights, with sketches;
//! - [`Style::Specular`]: Phong shading with specular highlights, with sketches.
//!
//! [`styled_scene`] gives the scene the z-buffer renders for a style (shading mode and
//! specular coefficients); [`compose`] lays the lines over the base colour:
//! `colour = base (1 - coverage) + line coverage`.

use glam::Vec3;

use super::raster::{LineImage, Primitives};
use crate::framebuffer::Framebuffer;
use crate::scene::Scene;
use crate::scene::{Light, ShadingMode};

/// A result style.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Style {
    /// Every edge.
    Wireframe,
    /// Sketches only.
    Sketches,
    /// Flat colour with sketches.
    #[default]
    Flat,
    /// Two tones with sketches.
    TwoTone,
    /// Gouraud shading with sketches.
    Gouraud,
    /// Shading with specular highlights, with sketches.
    Specular,
}

impl Style {
    /// All six, in the thesis' order.
    pub const ALL: [Self; 6] = [
        Self::Wireframe,
        Self::Sketches,
        Self::Flat,
        Self::TwoTone,
        Self::Gouraud,
        Self::Specular,
    ];

    /// Lower-case name (`two_tone`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Wireframe => "wireframe",
            Self::Sketches => "sketches",
            Self::Flat => "flat",
            Self::TwoTone => "two_tone",
            Self::Gouraud => "gouraud",
            Self::Specular => "specular",
        }
    }
}

/// The two tones: lit where `N.L > threshold` for the unit direction `toward_light`, else
/// the colour times `shadow`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoTone {
    /// Unit direction towards the light (world).
    pub toward_light: Vec3,
    /// Lit above this cosine.
    pub threshold: f32,
    /// Factor of the shadow tone.
    pub shadow: f32,
}

impl TwoTone {
    /// From the scene's first light (towards it: against a directional light's direction, to
    /// a point or spot light's position from the origin), else from above; threshold 0.1,
    /// shadow 0.55.
    #[must_use]
    pub fn from_scene(scene: &Scene) -> Self {
        let toward = scene.lights.first().map_or(Vec3::Y, |l| match *l {
            Light::Directional { direction, .. } => -direction,
            Light::Point { position, .. } | Light::Spot { position, .. } => position,
        });
        Self {
            toward_light: toward.normalize_or(Vec3::Y),
            threshold: 0.1,
            shadow: 0.55,
        }
    }
}

/// `scene` as the z-buffer should render it for `style`: Gouraud without specular
/// highlights, Phong with them (a material without any gets `ks = 0.5`), flat otherwise (the
/// other styles use only the visibility, depth and normals).
#[must_use]
pub fn styled_scene(scene: &Scene, style: Style) -> Scene {
    let mut s = scene.clone();
    let shading = match style {
        Style::Gouraud => ShadingMode::Gouraud,
        Style::Specular => ShadingMode::Phong,
        _ => ShadingMode::Flat,
    };
    for o in &mut s.objects {
        o.shading = shading;
    }
    for m in &mut s.materials {
        match style {
            Style::Gouraud => m.ks = 0.0,
            Style::Specular if m.ks == 0.0 => m.ks = 0.5,
            _ => {}
        }
    }
    s
}

/// Base colour of every triangle of the scene's flattened triangle list: its material's
/// colour.
#[must_use]
pub fn palette(scene: &Scene) -> Vec<[f32; 3]> {
    scene
        .objects
        .iter()
        .flat_map(|o| o.mesh.materials.iter())
        .map(|&m| {
            scene
                .materials
                .get(m as usize)
                .map_or([0.8; 3], |m| m.color.to_array())
        })
        .collect()
}

/// The colour image of `style`: `framebuffer` from the z-buffer (of [`styled_scene`]),
/// `lines` and its `prims` from the line raster, `palette` per triangle, `paper` the
/// background of the wireframe and sketch styles.
#[must_use]
pub fn compose(
    style: Style,
    framebuffer: &Framebuffer,
    lines: &LineImage,
    prims: &Primitives,
    palette: &[[f32; 3]],
    two_tone: &TwoTone,
    paper: [f32; 4],
) -> Vec<[f32; 4]> {
    (0..lines.keys.len())
        .map(|i| {
            let prim = framebuffer.prim.get(i).copied().unwrap_or(0);
            let flat =
                || -> Option<[f32; 3]> { palette.get(prim.checked_sub(1)? as usize).copied() };
            let base = match style {
                Style::Wireframe | Style::Sketches => paper,
                Style::Flat => flat().map_or(framebuffer.color[i], |c| [c[0], c[1], c[2], 1.0]),
                Style::TwoTone => flat().map_or(framebuffer.color[i], |c| {
                    let n = Vec3::from(framebuffer.normal[i]);
                    let lit = n.dot(two_tone.toward_light) > two_tone.threshold;
                    let k = if lit { 1.0 } else { two_tone.shadow };
                    [c[0] * k, c[1] * k, c[2] * k, 1.0]
                }),
                Style::Gouraud | Style::Specular => framebuffer.color[i],
            };
            match lines.prim(i) {
                Some(p) => {
                    let a = lines.coverage(i);
                    let c = prims.colors[p as usize];
                    [
                        base[0] * (1.0 - a) + c[0] * a,
                        base[1] * (1.0 - a) + c[1] * a,
                        base[2] * (1.0 - a) + c[2] * a,
                        base[3].max(a),
                    ]
                }
                None => base,
            }
        })
        .collect()
}
