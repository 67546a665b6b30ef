//! What the viewer shows of a framebuffer: the colour (sRGB-encoded, the bytes of the PNG
//! preview) or one of the other channels as false colours, each as 8-bit RGBA bytes.
//!
//! The viewer converts on the GPU (`shaders/present/channel.comp`, recorded by
//! `imsynth_vk::present::ChannelPass`); [`channel_rgba8`] is that shader's f32 CPU twin, the
//! definition its test compares against (`tests/tests/view_channel_gpu_cpu.rs`).
//!
//! Ids (object and primitive) are shown exactly: `id * ID_SPREAD mod 2^24` as 24-bit RGB.
//! Multiplying by an odd number is a bijection of the integers mod 2^24, so every id below
//! 2^24 has its own colour (neighbouring ids far apart) and [`id_from_false_colour`] gives the
//! id back from a screenshot. Id 0 (background) is black.

use imsynth_kernel::framebuffer::Framebuffer;
pub use imsynth_kernel::framebuffer::{Channel, ID_SPREAD};

use crate::io::png::preview_rgba8;

/// `ID_SPREAD`'s inverse mod 2^24 (Newton's iteration `x <- x (2 - a x)` doubles the correct
/// low bits each step: 3, 6, 12, 24).
const ID_UNSPREAD: u32 = {
    let mut x = ID_SPREAD;
    let mut i = 0;
    while i < 5 {
        x = x.wrapping_mul(2_u32.wrapping_sub(ID_SPREAD.wrapping_mul(x)));
        i += 1;
    }
    x & 0xFF_FFFF
};

/// The false colour of `id` (taken mod 2^24).
#[must_use]
pub fn id_false_colour(id: u32) -> [u8; 3] {
    let v = id.wrapping_mul(ID_SPREAD) & 0xFF_FFFF;
    [(v >> 16) as u8, (v >> 8) as u8, v as u8]
}

/// The id (mod 2^24) whose false colour is `rgb`.
#[must_use]
pub fn id_from_false_colour(rgb: [u8; 3]) -> u32 {
    let v = u32::from(rgb[0]) << 16 | u32::from(rgb[1]) << 8 | u32::from(rgb[2]);
    v.wrapping_mul(ID_UNSPREAD) & 0xFF_FFFF
}

/// `channel` of `framebuffer` as RGBA bytes, row 0 first (alpha 255 except for the colour,
/// whose alpha is the preview's).
#[must_use]
pub fn channel_rgba8(framebuffer: &Framebuffer, channel: Channel) -> Vec<u8> {
    let ids = |ids: &[u32]| {
        ids.iter()
            .flat_map(|&id| {
                let [r, g, b] = id_false_colour(id);
                [r, g, b, 255]
            })
            .collect()
    };
    match channel {
        Channel::Colour => preview_rgba8(framebuffer),
        Channel::Id => ids(&framebuffer.id),
        Channel::Prim => ids(&framebuffer.prim),
        Channel::Normal => framebuffer
            .normal
            .iter()
            .flat_map(|n| {
                if n.iter().all(|&c| c == 0.0) {
                    return [0, 0, 0, 255];
                }
                let byte = |c: f32| ((c.clamp(-1.0, 1.0) * 0.5 + 0.5) * 255.0).round() as u8;
                [byte(n[0]), byte(n[1]), byte(n[2]), 255]
            })
            .collect(),
        Channel::Depth => {
            let finite = framebuffer.depth.iter().filter(|d| d.is_finite());
            let (near, far) = finite.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &d| {
                (lo.min(d), hi.max(d))
            });
            let span = far - near;
            framebuffer
                .depth
                .iter()
                .flat_map(|&d| {
                    if !d.is_finite() {
                        return [0, 0, 0, 255];
                    }
                    // Nearest 255, farthest 48: every hit stays brighter than the background.
                    let t = if span > 0.0 { (d - near) / span } else { 0.0 };
                    let g = (255.0 - 207.0 * t).round() as u8;
                    [g, g, g, 255]
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn id_false_colours_are_invertible_and_spread() {
        assert_eq!(id_false_colour(0), [0, 0, 0]);
        assert_eq!(ID_SPREAD.wrapping_mul(ID_UNSPREAD) & 0xFF_FFFF, 1);
        for id in (0..5000).chain([0xFF_FFFF, 123_456, 1 << 23]) {
            assert_eq!(id_from_false_colour(id_false_colour(id)), id, "id {id}");
        }
        // Neighbouring ids differ by a lot in at least one channel.
        for id in 1..200 {
            let (a, b) = (id_false_colour(id), id_false_colour(id + 1));
            let most = (0..3).map(|i| a[i].abs_diff(b[i])).max().unwrap();
            assert!(most >= 32, "ids {id} and {}: {a:?} {b:?}", id + 1);
        }
    }

    fn framebuffer() -> Framebuffer {
        let mut fb = Framebuffer::new(3, 1, [0.0, 0.0, 0.0, 1.0]);
        fb.color = vec![[1.0, 0.0, 0.5, 1.0], [0.0; 4], [0.2, 0.2, 0.2, 0.5]];
        fb.depth = vec![2.0, f32::INFINITY, 6.0];
        fb.normal = vec![[0.0, 0.0, 1.0], [0.0; 3], [-1.0, 0.0, 0.0]];
        fb.id = vec![1, 0, 2];
        fb.prim = vec![7, 0, 9];
        fb
    }

    #[test]
    fn each_channel_maps_to_its_false_colours() {
        let fb = framebuffer();
        assert_eq!(channel_rgba8(&fb, Channel::Colour), preview_rgba8(&fb));
        assert_eq!(
            channel_rgba8(&fb, Channel::Depth),
            [255, 255, 255, 255, 0, 0, 0, 255, 48, 48, 48, 255]
        );
        assert_eq!(
            channel_rgba8(&fb, Channel::Normal),
            [128, 128, 255, 255, 0, 0, 0, 255, 0, 128, 128, 255]
        );
        let id = channel_rgba8(&fb, Channel::Id);
        let decoded: Vec<u32> = id
            .chunks_exact(4)
            .map(|p| id_from_false_colour([p[0], p[1], p[2]]))
            .collect();
        assert_eq!(decoded, fb.id);
        let prim = channel_rgba8(&fb, Channel::Prim);
        assert_eq!(id_from_false_colour([prim[8], prim[9], prim[10]]), 9);
    }

    #[test]
    fn channels_cycle_through_every_one_and_parse_by_name() {
        let mut c = Channel::Colour;
        let mut seen = vec![c];
        for _ in 0..4 {
            c = c.next();
            seen.push(c);
        }
        assert_eq!(seen, Channel::ALL);
        assert_eq!(c.next(), Channel::Colour);
        for c in Channel::ALL {
            assert_eq!(Channel::from_name(c.name()), Some(c));
        }
        assert_eq!(Channel::from_name("alpha"), None);
    }
}
