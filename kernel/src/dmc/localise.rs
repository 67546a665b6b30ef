//! Coarse localisation (paper §2, Fig. 2 "Data Matrix Localization", "Labeling", "Data
//! Matrix Corners Detection"): the image is smoothed a little (our addition, against sensor
//! noise: [`smooth_op`]), thresholded with an adaptive level, closed so the
//! separate modules become one solid shape, labelled, and the symbol's region and its four
//! corners are taken from the labelled objects.
//!
//! The image operations themselves are `kernel::image`'s ops, run on the CPU or by the GPU
//! kernels behind the [`FrontEnd`] trait; this module chooses their parameters and reads their
//! output.
//!
//! "The maximum and the minimum coordinates gives us the four corners of each object": for a
//! rotated symbol the extreme points along the axes are its corners, for an upright one they
//! are ambiguous. We take the generalisation: the four extreme points of the region along the
//! directions `theta + 45 + 90 k` degrees, for the `theta` (1 degree steps over 90 degrees) that
//! gives the quadrilateral of largest area; the region is the largest labelled object whose
//! area is close to that quadrilateral's (a solid four-sided shape, not a ring or a stroke).

use glam::DVec2;

use crate::image::filter::Gaussian;
use crate::image::morphology::{Element, MorphOp, Shape as MorphShape};
use crate::image::segment::{AdaptiveMethod, AdaptiveThreshold};
use crate::image::{run_chain, AnyImage, Border, Connectivity, ImageU8, Op};

use super::{DmcError, GreyImage};

/// A binary image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` values; `true` where the pixel is set (dark, for a thresholded image).
    pub set: Vec<bool>,
}

impl Mask {
    /// Whether pixel `(x, y)` is set; `false` outside the image.
    #[must_use]
    pub fn at(&self, x: i64, y: i64) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.set[y as usize * self.width + x as usize]
    }

    /// Whether the pixel containing the continuous point `p` is set (pixel `(x, y)` covers
    /// `[x, x + 1) x [y, y + 1)`).
    #[must_use]
    pub fn at_point(&self, p: DVec2) -> bool {
        p.is_finite() && self.at(p.x.floor() as i64, p.y.floor() as i64)
    }
}

/// The image operations of the method's front end: one op of `kernel::image` at a time, run
/// by the CPU reference ([`Cpu`]) or by the GPU kernels (`imsynth_vk::image::ImageGpu`), so
/// both front ends compute the same thing by construction. The ops this module asks for are
/// [`smooth_op`], [`threshold_op`], [`close_op`] and [`LABEL_OP`].
pub trait FrontEnd {
    /// Runs `op` on `image` and returns its result.
    ///
    /// # Errors
    /// The operation failed (bad parameters, a device error or limit).
    fn run(&self, op: &Op, image: &AnyImage) -> Result<AnyImage, DmcError>;
}

/// The CPU front end: `kernel::image` itself.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Cpu;

impl FrontEnd for Cpu {
    fn run(&self, op: &Op, image: &AnyImage) -> Result<AnyImage, DmcError> {
        run_chain(std::slice::from_ref(op), image)
            .map(|out| out.image)
            .map_err(|e| DmcError::Image(e.to_string()))
    }
}

/// Gaussian smoothing of standard deviation `sigma` pixels (OpenCV's kernel size rule and
/// border), against sensor noise before the threshold.
#[must_use]
pub fn smooth_op(sigma: f64) -> Op {
    Op::Gaussian(Gaussian {
        sigma,
        ksize: 0,
        border: Border::Reflect101,
    })
}

/// Dark pixels: `pixel <= mean over a block x block window - c`, OpenCV's
/// `adaptiveThreshold(ADAPTIVE_THRESH_MEAN_C, THRESH_BINARY_INV)`, `block` odd (set pixels
/// 255).
#[must_use]
pub fn threshold_op(block: u32, c: f64) -> Op {
    Op::AdaptiveThreshold(AdaptiveThreshold {
        method: AdaptiveMethod::Mean,
        block,
        c,
        maxval: 255.0,
        invert: true,
    })
}

/// Morphological closing with a `size x size` square, `size` odd (outside the image counts
/// as neither set nor unset, OpenCV's default border for morphology).
///
/// # Errors
/// An even or zero `size`.
pub fn close_op(size: u32) -> Result<Op, DmcError> {
    Element::new(MorphShape::Rect, size)
        .map(|e| Op::Morph(MorphOp::Close, e))
        .map_err(|e| DmcError::Image(e.to_string()))
}

/// 8-connected components: one label per pixel, 0 for unset pixels, components numbered from
/// 1 in raster order of their first pixel.
pub const LABEL_OP: Op = Op::Label(Connectivity::Eight);

impl Mask {
    /// The mask as an 8-bit image (set pixels 255).
    ///
    /// # Errors
    /// A mask whose `set` is not `width * height` long, or a side over `u32`.
    pub fn to_image(&self) -> Result<AnyImage, DmcError> {
        let data = self.set.iter().map(|&s| if s { 255 } else { 0 }).collect();
        let side = |n: usize| u32::try_from(n).map_err(|e| DmcError::Image(e.to_string()));
        ImageU8::new(side(self.width)?, side(self.height)?, 1, data)
            .map(AnyImage::U8)
            .map_err(|e| DmcError::Image(e.to_string()))
    }

    /// The set (non-zero) pixels of a one-channel 8-bit image.
    ///
    /// # Errors
    /// Another kind of image.
    pub fn of_image(image: &AnyImage) -> Result<Self, DmcError> {
        match image {
            AnyImage::U8(i) if i.channels() == 1 => Ok(Self {
                width: i.width() as usize,
                height: i.height() as usize,
                set: i.data().iter().map(|&v| v != 0).collect(),
            }),
            other => Err(DmcError::Image(format!(
                "the front end returned {} where a mask was expected",
                other.shape()
            ))),
        }
    }
}

/// The dark pixels of `image` through `front`: [`smooth_op`] (when `sigma > 0`), then
/// [`threshold_op`].
///
/// # Errors
/// A bad sigma or block size, an image that is not one byte per pixel, or the front end's
/// failure.
pub fn threshold(
    front: &dyn FrontEnd,
    image: &GreyImage,
    sigma: f64,
    block: u32,
    c: f64,
) -> Result<Mask, DmcError> {
    let grey = ImageU8::new(image.width, image.height, 1, image.pixels.clone())
        .map_err(|e| DmcError::Image(e.to_string()))?;
    let mut grey = AnyImage::U8(grey);
    if sigma > 0.0 {
        grey = front.run(&smooth_op(sigma), &grey)?;
    }
    Mask::of_image(&front.run(&threshold_op(block, c), &grey)?)
}

/// `mask` closed with a `size x size` square ([`close_op`]) through `front`.
///
/// # Errors
/// An even `size`, or the front end's failure.
pub fn close(front: &dyn FrontEnd, mask: &Mask, size: u32) -> Result<Mask, DmcError> {
    Mask::of_image(&front.run(&close_op(size)?, &mask.to_image()?)?)
}

/// The 8-connected components of `mask` ([`LABEL_OP`]) through `front`.
///
/// # Errors
/// The front end's failure, or a result that is not a label image.
pub fn label(front: &dyn FrontEnd, mask: &Mask) -> Result<Vec<u32>, DmcError> {
    match front.run(&LABEL_OP, &mask.to_image()?)? {
        AnyImage::U32(labels) => Ok(labels.data().to_vec()),
        other => Err(DmcError::Image(format!(
            "the front end returned {} where labels were expected",
            other.shape()
        ))),
    }
}

/// `mask` without its 8-connected dark structures that touch the image border.
///
/// # Errors
/// The front end's failure.
pub fn clear_border(front: &dyn FrontEnd, mask: &Mask) -> Result<Mask, DmcError> {
    let labels = label(front, mask)?;
    let (w, h) = (mask.width, mask.height);
    let mut touching = std::collections::BTreeSet::new();
    for x in 0..w {
        touching.insert(labels[x]);
        touching.insert(labels[(h - 1) * w + x]);
    }
    for y in 0..h {
        touching.insert(labels[y * w]);
        touching.insert(labels[y * w + w - 1]);
    }
    touching.remove(&0);
    Ok(Mask {
        width: w,
        height: h,
        set: labels
            .iter()
            .map(|l| *l != 0 && !touching.contains(l))
            .collect(),
    })
}

/// The located symbol region.
#[derive(Clone, Debug, PartialEq)]
pub struct Located {
    /// The four corners, clockwise in the image (y down), starting anywhere.
    pub corners: [DVec2; 4],
    /// Pixels of the region.
    pub area: usize,
    /// Its label.
    pub label: u32,
    /// Area of the region over that of its corner quadrilateral.
    pub fill: f64,
}

/// Estimated module pitch in pixels from a dark mask: the median length of the horizontal
/// and vertical dark runs of at least 3 pixels (single modules are the commonest runs, so the
/// median lies between one and two modules), `None` with too few runs.
#[must_use]
pub fn run_pitch(mask: &Mask) -> Option<f64> {
    let mut runs = Vec::new();
    let mut scan = |len: usize, at: &dyn Fn(usize) -> bool| {
        let mut run = 0;
        for i in 0..=len {
            if i < len && at(i) {
                run += 1;
            } else {
                if run >= 3 {
                    runs.push(run);
                }
                run = 0;
            }
        }
    };
    for y in 0..mask.height {
        scan(mask.width, &|x| mask.set[y * mask.width + x]);
    }
    for x in 0..mask.width {
        scan(mask.height, &|y| mask.set[y * mask.width + x]);
    }
    if runs.len() < 20 {
        return None;
    }
    runs.sort_unstable();
    Some(runs[runs.len() / 2] as f64)
}

/// Convex hull (Andrew's monotone chain), counter-clockwise in a y-up frame.
fn hull(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut lower: Vec<DVec2> = Vec::new();
    for &p in &pts {
        while lower.len() >= 2 && cross(lower[lower.len() - 2], lower[lower.len() - 1], p) <= 0.0 {
            lower.pop();
        }
        lower.push(p);
    }
    let mut upper: Vec<DVec2> = Vec::new();
    for &p in pts.iter().rev() {
        while upper.len() >= 2 && cross(upper[upper.len() - 2], upper[upper.len() - 1], p) <= 0.0 {
            upper.pop();
        }
        upper.push(p);
    }
    lower.pop();
    upper.pop();
    lower.extend(upper);
    lower
}

fn quad_area(q: &[DVec2; 4]) -> f64 {
    0.5 * (0..4)
        .map(|i| q[i].perp_dot(q[(i + 1) % 4]))
        .sum::<f64>()
        .abs()
}

/// The quadrilateral of extreme points (module docs) of a point set's hull.
#[must_use]
pub fn extreme_quad(h: &[DVec2]) -> Option<[DVec2; 4]> {
    if h.len() < 4 {
        return None;
    }
    let mut best: Option<([DVec2; 4], f64)> = None;
    for deg in 0..90 {
        let q: [DVec2; 4] = std::array::from_fn(|k| {
            let a = (f64::from(deg) + 45.0 + 90.0 * k as f64).to_radians();
            let d = DVec2::new(a.cos(), a.sin());
            *h.iter()
                .max_by(|p, q| p.dot(d).total_cmp(&q.dot(d)))
                .unwrap_or(&h[0])
        });
        let area = quad_area(&q);
        if best.as_ref().is_none_or(|(_, a)| area > *a) {
            best = Some((q, area));
        }
    }
    best.map(|(q, _)| q)
}

/// Picks the symbol among the labelled regions of the closed mask and finds its corners.
///
/// # Errors
/// [`DmcError::NotFound`] when no region is a solid four-sided shape of at least
/// `min_area` pixels; [`DmcError::PartlyOutside`] when the chosen region touches the image
/// border.
pub fn locate(
    labels: &[u32],
    width: usize,
    height: usize,
    min_area: usize,
) -> Result<Located, DmcError> {
    let count = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut area = vec![0usize; count + 1];
    let mut border = vec![false; count + 1];
    let mut boundary: Vec<Vec<DVec2>> = vec![Vec::new(); count + 1];
    let at = |x: i64, y: i64| {
        if x < 0 || y < 0 || x as usize >= width || y as usize >= height {
            0
        } else {
            labels[y as usize * width + x as usize]
        }
    };
    for y in 0..height {
        for x in 0..width {
            let l = labels[y * width + x];
            if l == 0 {
                continue;
            }
            let l = l as usize;
            area[l] += 1;
            if x == 0 || y == 0 || x + 1 == width || y + 1 == height {
                border[l] = true;
            }
            let (xi, yi) = (x as i64, y as i64);
            if [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|(dx, dy)| at(xi + dx, yi + dy) as usize != l)
            {
                // Pixel corners, so the hull is that of the pixels' squares.
                for (cx, cy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                    boundary[l].push(DVec2::new(x as f64 + cx, y as f64 + cy));
                }
            }
        }
    }
    let mut best: Option<Located> = None;
    let mut outside: Option<Located> = None;
    for l in 1..=count {
        if area[l] < min_area {
            continue;
        }
        let h = hull(std::mem::take(&mut boundary[l]));
        let Some(q) = extreme_quad(&h) else { continue };
        let qa = quad_area(&q);
        let fill = area[l] as f64 / qa.max(1.0);
        // Sides no shorter than a third of the longest: a symbol seen at up to ~70 degrees.
        let sides: Vec<f64> = (0..4).map(|i| (q[(i + 1) % 4] - q[i]).length()).collect();
        let (lo, hi) = sides.iter().fold((f64::INFINITY, 0f64), |(lo, hi), s| {
            (lo.min(*s), hi.max(*s))
        });
        if !(0.55..=1.4).contains(&fill) || lo < hi / 3.0 {
            continue;
        }
        // Clockwise in the image: sort by angle about the centroid (y down).
        let c = (q[0] + q[1] + q[2] + q[3]) / 4.0;
        let mut corners = q;
        corners.sort_by(|a, b| (*a - c).to_angle().total_cmp(&(*b - c).to_angle()));
        let found = Located {
            corners,
            area: area[l],
            label: l as u32,
            fill,
        };
        let slot = if border[l] { &mut outside } else { &mut best };
        if slot.as_ref().is_none_or(|b| found.area > b.area) {
            *slot = Some(found);
        }
    }
    match (best, outside) {
        (Some(b), _) => Ok(b),
        (None, Some(o)) => Err(DmcError::PartlyOutside {
            corners: o.corners.map(|c| [c.x, c.y]),
        }),
        (None, None) => Err(DmcError::NotFound(format!(
            "no solid four-sided dark region of at least {min_area} pixels among {count} regions"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_labels(w: usize, h: usize, centre: DVec2, half: f64, angle: f64) -> Vec<u32> {
        let (c, s) = (angle.cos(), angle.sin());
        (0..w * h)
            .map(|i| {
                let p = DVec2::new((i % w) as f64 + 0.5, (i / w) as f64 + 0.5) - centre;
                let q = DVec2::new(c * p.x + s * p.y, -s * p.x + c * p.y);
                u32::from(q.x.abs() <= half && q.y.abs() <= half)
            })
            .collect()
    }

    #[test]
    fn corners_of_rotated_squares() {
        for deg in [0.0f64, 10.0, 30.0, 45.0, 80.0] {
            let a = deg.to_radians();
            let centre = DVec2::new(60.0, 55.0);
            let labels = square_labels(120, 110, centre, 30.0, a);
            let loc = locate(&labels, 120, 110, 100).expect("found");
            for k in 0..4 {
                let b = a + std::f64::consts::FRAC_PI_4 + std::f64::consts::FRAC_PI_2 * k as f64;
                let want = centre + DVec2::new(b.cos(), b.sin()) * 30.0 * 2f64.sqrt();
                let d = loc
                    .corners
                    .iter()
                    .map(|c| (*c - want).length())
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 1.5, "{deg} deg corner {k}: {d} px from {want}");
            }
            assert!((loc.fill - 1.0).abs() < 0.05, "{}", loc.fill);
        }
    }

    #[test]
    fn rings_and_border_regions_are_refused() {
        // A ring (a silhouette outline) is not a symbol.
        let (w, h) = (100, 100);
        let outer = square_labels(w, h, DVec2::splat(50.0), 40.0, 0.3);
        let inner = square_labels(w, h, DVec2::splat(50.0), 36.0, 0.3);
        let ring: Vec<u32> = outer.iter().zip(&inner).map(|(a, b)| a & (1 - b)).collect();
        assert!(matches!(
            locate(&ring, w, h, 50),
            Err(DmcError::NotFound(_))
        ));
        // A square cut by the image border.
        let cut = square_labels(w, h, DVec2::new(10.0, 50.0), 20.0, 0.0);
        assert!(matches!(
            locate(&cut, w, h, 50),
            Err(DmcError::PartlyOutside { .. })
        ));
    }
}
