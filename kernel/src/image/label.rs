//! Connected-component labelling (course I.2.2.1, the analysis stage that "identifies objects"
//! in a segmented image; the front end of the Data Matrix reader): 4- or 8-connected
//! components of the non-zero pixels, numbered 1, 2, ... in raster order of each component's
//! first pixel (0 is the background), with per-component area, bounding box and centroid, as
//! OpenCV's `connectedComponentsWithStats` (`CC_STAT_LEFT, TOP, WIDTH, HEIGHT, AREA` and the
//! centroid: the mean of the pixel coordinates `(x, y)`).
//!
//! OpenCV numbers components in the order its scan creates them: for 4-connectivity (SAUF) that
//! is the raster order of first pixels, as here; its default 8-connected algorithms
//! (Spaghetti/BBDT scan 2x2 blocks, and the parallel versions merge bands) may number them
//! otherwise. The partition and the statistics are the same; the oracle tests compare them
//! after renumbering OpenCV's labels by first pixel.
//!
//! Two passes: provisional labels with union-find (union to the smaller label), then each
//! pixel's root renumbered by increasing root. The smallest provisional label of a component is
//! the one created at its raster-first pixel (whose earlier neighbours are all background), so
//! the numbering is by first pixel.

use super::contour::one_channel;
use super::error::{ImageError, Result};
use super::types::{Image, LabelImage, Sample};

/// Which neighbours connect pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connectivity {
    /// Left, right, up, down.
    Four,
    /// The 8 surrounding pixels.
    Eight,
}

/// One connected component.
#[derive(Clone, Debug, PartialEq)]
pub struct Component {
    /// Its label (1-based).
    pub label: u32,
    /// Number of pixels.
    pub area: u64,
    /// Leftmost column.
    pub left: u32,
    /// Top row.
    pub top: u32,
    /// Bounding-box width.
    pub width: u32,
    /// Bounding-box height.
    pub height: u32,
    /// Mean `(x, y)` of its pixels.
    pub centroid: [f64; 2],
}

/// A label image and its components (index `i` holds label `i + 1`).
#[derive(Clone, Debug, PartialEq)]
pub struct Labels {
    /// Labels: 0 background, 1..=n components.
    pub image: LabelImage,
    /// The components in label order.
    pub components: Vec<Component>,
}

/// Integer sums of one component, from which [`Component`] is made (the GPU accumulates the
/// same sums with atomics).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ComponentSums {
    /// Pixel count.
    pub area: u64,
    /// Smallest and largest x.
    pub x: (u32, u32),
    /// Smallest and largest y.
    pub y: (u32, u32),
    /// Sum of x and of y.
    pub sum: (u64, u64),
}

impl ComponentSums {
    /// The component `label` described by these sums.
    #[must_use]
    pub fn component(&self, label: u32) -> Component {
        let a = self.area.max(1) as f64;
        Component {
            label,
            area: self.area,
            left: self.x.0,
            top: self.y.0,
            width: self.x.1 - self.x.0 + 1,
            height: self.y.1 - self.y.0 + 1,
            centroid: [self.sum.0 as f64 / a, self.sum.1 as f64 / a],
        }
    }
}

/// The components of a label image with `count` labels.
#[must_use]
pub fn components_of(labels: &LabelImage, count: u32) -> Vec<Component> {
    let mut sums = vec![
        ComponentSums {
            area: 0,
            x: (u32::MAX, 0),
            y: (u32::MAX, 0),
            sum: (0, 0),
        };
        count as usize
    ];
    let w = labels.width() as usize;
    for (i, &l) in labels.data().iter().enumerate() {
        if l == 0 {
            continue;
        }
        let (x, y) = ((i % w) as u32, (i / w) as u32);
        let s = &mut sums[l as usize - 1];
        s.area += 1;
        s.x = (s.x.0.min(x), s.x.1.max(x));
        s.y = (s.y.0.min(y), s.y.1.max(y));
        s.sum = (s.sum.0 + u64::from(x), s.sum.1 + u64::from(y));
    }
    sums.iter()
        .enumerate()
        .map(|(i, s)| s.component(i as u32 + 1))
        .collect()
}

fn find(parent: &mut [u32], mut a: u32) -> u32 {
    while parent[a as usize] != a {
        let up = parent[parent[a as usize] as usize];
        parent[a as usize] = up;
        a = up;
    }
    a
}

fn union(parent: &mut [u32], a: u32, b: u32) -> u32 {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi as usize] = lo;
    lo
}

/// Connected components of the non-zero pixels of a 1-channel image.
///
/// # Errors
/// More than one channel, or more than `u32::MAX - 1` pixels.
pub fn label<T: Sample>(mask: &Image<T>, connectivity: Connectivity) -> Result<Labels> {
    one_channel("label", mask)?;
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    if mask.pixel_count() >= u32::MAX as usize {
        return Err(ImageError::Unsupported {
            op: "label",
            reason: format!(
                "{} pixels; at most {} can be labelled",
                mask.pixel_count(),
                u32::MAX - 1
            ),
        });
    }
    let fg: Vec<bool> = mask.data().iter().map(|&v| v != T::default()).collect();
    let mut provisional = vec![0_u32; w * h];
    let mut parent = vec![0_u32]; // label 0 is the background
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !fg[i] {
                continue;
            }
            let mut neighbours = [0_u32; 4];
            let mut n = 0;
            let mut look = |xx: isize, yy: isize| {
                if xx >= 0 && yy >= 0 && (xx as usize) < w {
                    let j = yy as usize * w + xx as usize;
                    if fg[j] {
                        neighbours[n] = provisional[j];
                        n += 1;
                    }
                }
            };
            let (xi, yi) = (x as isize, y as isize);
            look(xi - 1, yi);
            look(xi, yi - 1);
            if connectivity == Connectivity::Eight {
                look(xi - 1, yi - 1);
                look(xi + 1, yi - 1);
            }
            provisional[i] = if n == 0 {
                let l = parent.len() as u32;
                parent.push(l);
                l
            } else {
                let mut l = neighbours[0];
                for &m in &neighbours[1..n] {
                    l = union(&mut parent, l, m);
                }
                find(&mut parent, l)
            };
        }
    }
    let mut number = vec![0_u32; parent.len()];
    let mut count = 0;
    for l in 1..parent.len() as u32 {
        if find(&mut parent, l) == l {
            count += 1;
            number[l as usize] = count;
        }
    }
    let data: Vec<u32> = provisional
        .iter()
        .map(|&p| {
            if p == 0 {
                0
            } else {
                number[find(&mut parent, p) as usize]
            }
        })
        .collect();
    let image = mask.with_data(1, data);
    let components = components_of(&image, count);
    Ok(Labels { image, components })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::types::ImageU8;
    use proptest::prelude::*;

    /// Labels by breadth-first flood fill from each unlabelled pixel in raster order (the
    /// simple reference the issue asks for).
    fn flood(mask: &[bool], w: usize, h: usize, eight: bool) -> Vec<u32> {
        let mut out = vec![0_u32; w * h];
        let mut next = 0;
        for start in 0..w * h {
            if !mask[start] || out[start] != 0 {
                continue;
            }
            next += 1;
            out[start] = next;
            let mut queue = std::collections::VecDeque::from([start]);
            while let Some(i) = queue.pop_front() {
                let (x, y) = ((i % w) as i64, (i / w) as i64);
                for dy in -1..=1_i64 {
                    for dx in -1..=1_i64 {
                        if (dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0) {
                            continue;
                        }
                        let (xx, yy) = (x + dx, y + dy);
                        if xx < 0 || yy < 0 || xx >= w as i64 || yy >= h as i64 {
                            continue;
                        }
                        let j = yy as usize * w + xx as usize;
                        if mask[j] && out[j] == 0 {
                            out[j] = next;
                            queue.push_back(j);
                        }
                    }
                }
            }
        }
        out
    }

    proptest! {
        #[test]
        fn labels_equal_a_flood_fill(bits in proptest::collection::vec(0..100_u8, 23 * 17), density in 20..80_u8, eight: bool) {
            let (w, h) = (23, 17);
            let mask: Vec<bool> = bits.iter().map(|&b| b < density).collect();
            let img = ImageU8::new(w as u32, h as u32, 1, mask.iter().map(|&m| u8::from(m) * 255).collect()).unwrap();
            let conn = if eight { Connectivity::Eight } else { Connectivity::Four };
            let labels = label(&img, conn).unwrap();
            let reference = flood(&mask, w, h, eight);
            prop_assert_eq!(labels.image.data(), &reference[..]);
            let n = reference.iter().copied().max().unwrap_or(0);
            prop_assert_eq!(labels.components.len(), n as usize);
            for c in &labels.components {
                let pixels: Vec<(usize, usize)> = (0..w * h).filter(|&i| reference[i] == c.label).map(|i| (i % w, i / w)).collect();
                prop_assert_eq!(c.area, pixels.len() as u64);
                prop_assert_eq!(c.left as usize, pixels.iter().map(|p| p.0).min().unwrap());
                prop_assert_eq!(c.top as usize, pixels[0].1);
                let mx = pixels.iter().map(|p| p.0 as f64).sum::<f64>() / pixels.len() as f64;
                prop_assert!((c.centroid[0] - mx).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn diagonal_pixels_join_only_with_8_connectivity() {
        let img = ImageU8::new(3, 3, 1, vec![255, 0, 0, 0, 255, 0, 0, 0, 255]).unwrap();
        assert_eq!(label(&img, Connectivity::Four).unwrap().components.len(), 3);
        let l8 = label(&img, Connectivity::Eight).unwrap();
        assert_eq!(l8.components.len(), 1);
        assert_eq!(
            (
                l8.components[0].width,
                l8.components[0].height,
                l8.components[0].area
            ),
            (3, 3, 3)
        );
        assert_eq!(l8.components[0].centroid, [1.0, 1.0]);
    }
}
