//! Plots a person looks at (the histograms of `imsynth image --histogram`, the read rates of
//! `imsynth dmc study`): drawn by `plotters` into an RGB buffer and encoded by our PNG writer.
//! Their labels use DejaVu Sans Mono, embedded from `scene/assets/` (licence beside it), so no
//! system font is looked up and the same data gives the same bytes on every machine.

use std::path::Path;
use std::sync::OnceLock;

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::error::ImageIoError;

/// The font family name of every plot's text.
pub const FONT: &str = "imsynth-dejavu-sans-mono";
const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSansMono.ttf");

/// Registers the embedded font with `plotters` (once).
///
/// # Errors
/// The embedded font could not be parsed.
pub fn font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    REGISTERED
        .get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok())
        .then_some(())
        .ok_or_else(|| "the embedded plot font could not be read".into())
}

/// The PNG bytes of an RGB8 buffer of `width x height`, for the file `path`.
///
/// # Errors
/// [`ImageIoError::Encode`] naming `path`.
pub fn encode_rgb_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<Vec<u8>, ImageIoError> {
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(rgb, width, height, ExtendedColorType::Rgb8)
        .map_err(|e| ImageIoError::Encode {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    Ok(png)
}

/// Line colours, in order of the series (the histogram plot's channel colours too).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// One line of a [`LinePlot`], with a marker at each point.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Its name in the legend.
    pub name: String,
    /// Its points, in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// A plot of lines on linear axes.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot {
    /// The caption.
    pub title: String,
    /// The x axis' description.
    pub x_label: String,
    /// The y axis' description.
    pub y_label: String,
    /// The y axis range (the x range is that of the points).
    pub y_range: (f64, f64),
    /// The lines.
    pub series: Vec<Series>,
}

/// Width of a [`LinePlot`] in pixels.
pub const LINE_PLOT_WIDTH: u32 = 800;
/// Height of a [`LinePlot`] in pixels.
pub const LINE_PLOT_HEIGHT: u32 = 500;

fn draw_lines(plot: &LinePlot) -> Result<Vec<u8>, String> {
    font()?;
    let xs = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let (lo, hi) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(x), hi.max(x))
    });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let margin = (hi - lo) * 0.03;
    let mut rgb = vec![255_u8; (LINE_PLOT_WIDTH * LINE_PLOT_HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (LINE_PLOT_WIDTH, LINE_PLOT_HEIGHT))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&plot.title, (FONT, 16))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(lo - margin..hi + margin, plot.y_range.0..plot.y_range.1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .label_style((FONT, 12))
            .x_desc(plot.x_label.as_str())
            .y_desc(plot.y_label.as_str())
            .axis_desc_style((FONT, 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, s) in plot.series.iter().enumerate() {
            let colour = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied(),
                    colour.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

/// The PNG bytes of `plot` ([`LINE_PLOT_WIDTH`] x [`LINE_PLOT_HEIGHT`]) for the file `path`.
///
/// # Errors
/// [`ImageIoError::Encode`] naming `path` when the plot cannot be drawn or encoded.
pub fn encode_line_plot(path: &Path, plot: &LinePlot) -> Result<Vec<u8>, ImageIoError> {
    let rgb = draw_lines(plot).map_err(|e| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason: format!("plot: {e}"),
    })?;
    encode_rgb_png(path, LINE_PLOT_WIDTH, LINE_PLOT_HEIGHT, &rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rising_line_is_drawn_from_lower_left_to_upper_right() {
        // One series from (0, 0) to (1, 1) on y in [0, 1]: its colour's pixels in the left
        // tenth of the plot lie lower (larger rows) than those in the right tenth.
        let plot = LinePlot {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            y_range: (0.0, 1.0),
            series: vec![Series {
                name: "rise".into(),
                points: vec![(0.0, 0.0), (0.5, 0.5), (1.0, 1.0)],
            }],
        };
        let rgb = draw_lines(&plot).expect("drawn");
        let RGBColor(r, g, b) = PALETTE[0];
        let mean_row = |cols: std::ops::Range<u32>| {
            let mut rows = Vec::new();
            for y in 60..LINE_PLOT_HEIGHT {
                for x in cols.clone() {
                    let i = ((y * LINE_PLOT_WIDTH + x) * 3) as usize;
                    if rgb[i..i + 3] == [r, g, b] {
                        rows.push(f64::from(y));
                    }
                }
            }
            assert!(!rows.is_empty(), "no line pixels in {cols:?}");
            rows.iter().sum::<f64>() / rows.len() as f64
        };
        let w = LINE_PLOT_WIDTH;
        assert!(mean_row(w / 10..w / 5) > mean_row(w * 3 / 5..w * 7 / 10) + 100.0);
        let path = Path::new("p.png");
        assert_eq!(
            encode_line_plot(path, &plot).expect("encoded"),
            encode_line_plot(path, &plot).expect("encoded")
        );
    }
}
