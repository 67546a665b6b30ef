//! `imsynth image --histogram OUT.png`: the histograms of the input and of the result of a
//! chain (`imsynth_kernel::image::histogram::plot_data`) drawn as a PNG a person can look at.
//! Two panels, "before" above "after", one line per channel (blue for a single channel; red,
//! green, blue for RGB; alpha in grey), counts on a linear axis from 0 to the panel's largest
//! bin. Drawn like every plot ([`crate::io::plot`]). Same histograms, same bytes.

use std::path::Path;

use imsynth_kernel::image::histogram::Histogram;
use plotters::prelude::*;

use crate::error::ImageIoError;
use crate::io::plot::{encode_rgb_png, font, FONT, PALETTE};

/// Width of the plot in pixels.
pub const PLOT_WIDTH: u32 = 800;
/// Height of the plot in pixels (two panels of half this).
pub const PLOT_HEIGHT: u32 = 600;

/// The line colour of a single-channel histogram.
pub const GREY_CHANNEL_COLOUR: [u8; 3] = {
    let RGBColor(r, g, b) = PALETTE[0];
    [r, g, b]
};

/// The line colour of channel `c` of a histogram with `channels` channels: blue for a single
/// channel, red, green and blue for RGB, grey for alpha ([`PALETTE`]).
fn channel_colour(channels: usize, c: usize) -> RGBColor {
    match (channels, c) {
        (1 | 2, 0) | (_, 2) => PALETTE[0],
        (_, 0) => PALETTE[1],
        (_, 1) if channels >= 3 => PALETTE[2],
        _ => PALETTE[7],
    }
}

/// The names of the channels in the legend.
fn channel_name(channels: usize, c: usize) -> &'static str {
    match (channels, c) {
        (1 | 2, 0) => "grey",
        (_, 0) => "R",
        (_, 1) if channels >= 3 => "G",
        (_, 2) => "B",
        _ => "A",
    }
}

/// Draws the before/after plot into an RGB8 buffer of [`PLOT_WIDTH`] x [`PLOT_HEIGHT`].
fn draw(before: &Histogram, after: &Histogram, title: &str) -> Result<Vec<u8>, String> {
    font()?;
    let mut rgb = vec![255_u8; (PLOT_WIDTH * PLOT_HEIGHT * 3) as usize];
    {
        let root =
            BitMapBackend::with_buffer(&mut rgb, (PLOT_WIDTH, PLOT_HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (top, bottom) = root.split_vertically(PLOT_HEIGHT / 2);
        for (area, h, when) in [(top, before, "before"), (bottom, after, "after")] {
            let largest = h.bins.iter().flatten().copied().max().unwrap_or(0).max(1);
            let mut chart = ChartBuilder::on(&area)
                .caption(format!("{title}: {when}"), (FONT, 16))
                .margin(10)
                .x_label_area_size(28)
                .y_label_area_size(70)
                .build_cartesian_2d(h.lo..h.hi, 0.0..f64::from(largest) * 1.05)
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .disable_mesh()
                .label_style((FONT, 12))
                .x_label_formatter(&|v| {
                    if h.hi - h.lo >= 10.0 {
                        format!("{v:.0}")
                    } else {
                        format!("{v:.3}")
                    }
                })
                .y_label_formatter(&|v| format!("{v:.0}"))
                .y_desc("pixels")
                .draw()
                .map_err(|e| e.to_string())?;
            let channels = h.bins.len();
            for (c, bins) in h.bins.iter().enumerate() {
                let colour = channel_colour(channels, c);
                let width = (h.hi - h.lo) / bins.len().max(1) as f64;
                // Each bin as a step: flat over its interval, so a single full bin shows.
                let steps = bins.iter().enumerate().flat_map(|(i, &n)| {
                    let x = h.lo + i as f64 * width;
                    [(x, f64::from(n)), (x + width, f64::from(n))]
                });
                chart
                    .draw_series(LineSeries::new(steps, &colour))
                    .map_err(|e| e.to_string())?
                    .label(channel_name(channels, c))
                    .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
            }
            chart
                .configure_series_labels()
                .label_font((FONT, 12))
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

/// The PNG bytes of the before/after histogram plot of `before` and `after`, titled `title`
/// (e.g. the chain's op names), for the file `path`.
///
/// # Errors
/// [`ImageIoError::Encode`] naming `path` when the plot cannot be drawn or encoded.
pub fn encode_histogram_plot(
    path: &Path,
    before: &Histogram,
    after: &Histogram,
    title: &str,
) -> Result<Vec<u8>, ImageIoError> {
    let encode = |reason: String| ImageIoError::Encode {
        path: path.to_path_buf(),
        reason,
    };
    let rgb = draw(before, after, title).map_err(|e| encode(format!("histogram plot: {e}")))?;
    encode_rgb_png(path, PLOT_WIDTH, PLOT_HEIGHT, &rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn single_bin(bin: usize) -> Histogram {
        let mut bins = vec![0; 256];
        bins[bin] = 1000;
        Histogram {
            lo: 0.0,
            hi: 256.0,
            bins: vec![bins],
        }
    }

    /// Columns of the pixels of `colour` in the rows `rows` (within 40 levels per component:
    /// lines are anti-aliased against white).
    fn columns_of(rgb: &[u8], colour: [u8; 3], rows: std::ops::Range<u32>) -> Vec<u32> {
        let mut cols = Vec::new();
        for y in rows {
            for x in 0..PLOT_WIDTH {
                let i = ((y * PLOT_WIDTH + x) * 3) as usize;
                if (0..3).all(|k| rgb[i + k].abs_diff(colour[k]) <= 40) {
                    cols.push(x);
                }
            }
        }
        cols
    }

    #[test]
    fn a_single_full_bin_rises_where_its_value_is() {
        // Before: every pixel at 0; after: every pixel at 255. A full bin is drawn as a step up
        // to the panel's top: the only columns of the line colour more than 100 rows tall are
        // that step's, at the left end of the top panel's axis and the right end of the
        // bottom one's (the baseline and the legend's sample are horizontal).
        let rgb = draw(&single_bin(0), &single_bin(255), "test").expect("drawn");
        let half = PLOT_HEIGHT / 2;
        let tall_columns = |rows: std::ops::Range<u32>| {
            let cols = columns_of(&rgb, GREY_CHANNEL_COLOUR, rows);
            let mut tall: Vec<u32> = (0..PLOT_WIDTH)
                .filter(|x| cols.iter().filter(|&&c| c == *x).count() > 100)
                .collect();
            tall.dedup();
            tall
        };
        let before = tall_columns(0..half);
        let after = tall_columns(half..PLOT_HEIGHT);
        assert!(
            !before.is_empty() && !after.is_empty(),
            "{before:?} {after:?}"
        );
        assert!(before.iter().all(|&x| x < PLOT_WIDTH / 5), "{before:?}");
        assert!(after.iter().all(|&x| x > PLOT_WIDTH * 4 / 5), "{after:?}");
    }

    #[test]
    fn rgb_channels_get_their_own_colours_and_the_bytes_repeat() {
        let h = Histogram {
            lo: 0.0,
            hi: 256.0,
            bins: (0..3)
                .map(|c| (0..256).map(|i| ((i * (c + 1)) % 97) as u32).collect())
                .collect(),
        };
        let rgb = draw(&h, &h, "rgb").expect("drawn");
        for c in 0..3 {
            let RGBColor(r, g, b) = channel_colour(3, c);
            assert!(
                !columns_of(&rgb, [r, g, b], 0..PLOT_HEIGHT).is_empty(),
                "channel {c}"
            );
        }
        let path = Path::new("h.png");
        let a = encode_histogram_plot(path, &h, &h, "rgb").expect("encoded");
        let b = encode_histogram_plot(path, &h, &h, "rgb").expect("encoded");
        assert_eq!(a, b);
        let decoded = image::load_from_memory(&a).expect("a PNG");
        assert_eq!(
            (decoded.width(), decoded.height()),
            (PLOT_WIDTH, PLOT_HEIGHT)
        );
    }
}
