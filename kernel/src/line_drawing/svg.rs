//! An SVG description of the chains (thesis 3.2: chains as units with their own attributes):
//! one polyline per run of constant visibility, in pixel coordinates, visible and hidden runs
//! in separate groups. The file itself is written by the I/O layer; [`to_svg_string`] gives
//! its text.

use std::fmt::Write;

use super::chain::{runs, Chain, EdgePieces, SketchType};
use super::project::Projection;
use super::raster::LineStyle;
use super::LineDrawing;

/// One polyline of the drawing.
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// Pixel positions.
    pub points: Vec<[f64; 2]>,
    /// Drawn as visible (no face in front and not a concave contour).
    pub visible: bool,
    /// The chain's type.
    pub kind: SketchType,
    /// Faces in front.
    pub qi: u32,
    /// Index of the chain it belongs to.
    pub chain: usize,
}

/// The runs of every chain as polylines.
#[must_use]
pub fn polylines(
    drawing: &LineDrawing,
    edge_words: &[u32],
    projection: &Projection,
    chains: &[Chain],
    pieces: &impl EdgePieces,
) -> Vec<Polyline> {
    let mut out = Vec::new();
    for (k, chain) in chains.iter().enumerate() {
        for run in runs(chain, drawing, edge_words, projection, pieces) {
            out.push(Polyline {
                points: run.points.iter().map(|p| [p[0], p[1]]).collect(),
                visible: run.visible,
                kind: chain.kind,
                qi: run.qi,
                chain: k,
            });
        }
    }
    out
}

fn hex(c: [f32; 3]) -> String {
    let b = |v: f32| (v.clamp(0.0, 1.0).powf(1.0 / 2.2) * 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", b(c[0]), b(c[1]), b(c[2]))
}

/// The SVG text of `lines` on a `size` canvas: group `visible` with external and internal
/// widths and colours of `style`, group `hidden` dashed (empty when `style` omits hidden
/// pieces).
#[must_use]
pub fn to_svg_string(size: [u32; 2], lines: &[Polyline], style: &LineStyle) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#,
        w = size[0],
        h = size[1]
    );
    let dash = match style.hidden {
        super::raster::Hidden::Dashed { dash, gap } => {
            format!(" stroke-dasharray=\"{dash} {gap}\"")
        }
        super::raster::Hidden::Omit => String::new(),
    };
    for (group, visible) in [("hidden", false), ("visible", true)] {
        let color = if visible {
            hex(style.external_color)
        } else {
            hex(style.hidden_color)
        };
        let _ = writeln!(
            s,
            r#"  <g id="{group}" fill="none" stroke="{color}" stroke-linecap="round" stroke-linejoin="round"{}>"#,
            if visible { "" } else { dash.as_str() }
        );
        let drawn = visible || !matches!(style.hidden, super::raster::Hidden::Omit);
        for line in lines.iter().filter(|l| drawn && l.visible == visible) {
            let (width, class) = match line.kind {
                SketchType::External => (style.external_width, "external"),
                SketchType::Internal => (style.internal_width, "internal"),
            };
            let width = if visible {
                width
            } else {
                width * style.hidden_scale
            };
            let points: Vec<String> = line
                .points
                .iter()
                .map(|p| format!("{:.2},{:.2}", p[0], p[1]))
                .collect();
            let _ = writeln!(
                s,
                r#"    <polyline class="{class}" data-chain="{}" data-qi="{}" stroke-width="{width}" points="{}"/>"#,
                line.chain,
                line.qi,
                points.join(" ")
            );
        }
        let _ = writeln!(s, "  </g>");
    }
    s.push_str("</svg>\n");
    s
}
