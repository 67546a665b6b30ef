//! Mathematical morphology (course I.2.2: the analysis stages that clean a binary image before
//! labelling): erosion, dilation, opening and closing with rectangle, cross and ellipse
//! structuring elements of any odd size, as OpenCV 4 computes them (`erode`, `dilate`,
//! `morphologyEx(MORPH_OPEN / MORPH_CLOSE)`, `getStructuringElement`).
//!
//! Grey-level (and so binary) morphology: erosion is the minimum, dilation the maximum, over
//! the element centred on the pixel; pixels outside the image do not take part (OpenCV's
//! default border value for morphology, `+inf` for erosion and `-inf` for dilation). Opening is
//! dilation of the erosion, closing erosion of the dilation. Per channel.
//!
//! The ellipse element of size `k` (OpenCV's): with `r = c = k / 2`, row `i` holds the columns
//! `c - dx ..= c + dx` where `dx = round_half_even(c sqrt((r^2 - (i - r)^2) / r^2))`.

use super::error::{ImageError, Result};
use super::filter::check_ksize;
use super::types::{Image, Sample};

/// The shape of a structuring element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// The full `k x k` square.
    Rect,
    /// The centre row and column.
    Cross,
    /// OpenCV's digital ellipse (a disc for square elements).
    Ellipse,
}

/// A structuring element: an odd `size x size` mask centred on the pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Element {
    /// Side length (odd).
    pub size: u32,
    /// For each row `0..size`, the inclusive column span `(first, last)` that is set (every
    /// shape here is convex along rows), or `None` for an empty row.
    pub rows: Vec<Option<(u32, u32)>>,
}

impl Element {
    /// The element of `shape` and odd `size` (OpenCV's `getStructuringElement`).
    ///
    /// # Errors
    /// An even or zero size.
    pub fn new(shape: Shape, size: u32) -> Result<Self> {
        check_ksize("morphology", "ksize", size, 1)?;
        let c = size / 2;
        let shape = if size == 1 { Shape::Rect } else { shape };
        let rows = (0..size)
            .map(|i| match shape {
                Shape::Rect => Some((0, size - 1)),
                Shape::Cross if i == c => Some((0, size - 1)),
                Shape::Cross => Some((c, c)),
                Shape::Ellipse => {
                    let r = f64::from(c);
                    let dy = f64::from(i) - r;
                    let inv_r2 = 1.0 / (r * r);
                    let dx = (r * ((r * r - dy * dy) * inv_r2).sqrt()).round_ties_even() as u32;
                    Some((c.saturating_sub(dx), (c + dx).min(size - 1)))
                }
            })
            .collect();
        Ok(Self { size, rows })
    }

    /// Whether `(col, row)` of the element is set.
    #[must_use]
    pub fn contains(&self, col: u32, row: u32) -> bool {
        self.rows
            .get(row as usize)
            .copied()
            .flatten()
            .is_some_and(|(a, b)| (a..=b).contains(&col))
    }
}

/// A morphological operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MorphOp {
    /// Minimum over the element.
    Erode,
    /// Maximum over the element.
    Dilate,
    /// Dilation of the erosion.
    Open,
    /// Erosion of the dilation.
    Close,
}

/// Minimum (`erode`) or maximum over `element` around each pixel, inside the image.
fn extremum<T: Sample + PartialOrd>(image: &Image<T>, element: &Element, erode: bool) -> Image<T> {
    let (w, h, c) = (image.width(), image.height(), image.channels());
    let r = i64::from(element.size / 2);
    let mut data = Vec::with_capacity(image.data().len());
    for y in 0..h {
        for x in 0..w {
            for ch in 0..c {
                let mut best = image.get(x, y, ch);
                for (row, span) in element.rows.iter().enumerate() {
                    let Some((a, b)) = *span else { continue };
                    let yy = i64::from(y) + row as i64 - r;
                    if yy < 0 || yy >= i64::from(h) {
                        continue;
                    }
                    for col in a..=b {
                        let xx = i64::from(x) + i64::from(col) - r;
                        if xx < 0 || xx >= i64::from(w) {
                            continue;
                        }
                        let v = image.get(xx as u32, yy as u32, ch);
                        if (erode && v < best) || (!erode && v > best) {
                            best = v;
                        }
                    }
                }
                data.push(best);
            }
        }
    }
    image.with_data(c, data)
}

/// Erosion: the minimum over the element (pixels outside the image ignored).
#[must_use]
pub fn erode<T: Sample + PartialOrd>(image: &Image<T>, element: &Element) -> Image<T> {
    extremum(image, element, true)
}

/// Dilation: the maximum over the element (pixels outside the image ignored).
#[must_use]
pub fn dilate<T: Sample + PartialOrd>(image: &Image<T>, element: &Element) -> Image<T> {
    extremum(image, element, false)
}

/// Opening: dilation of the erosion (removes bright specks smaller than the element).
#[must_use]
pub fn open<T: Sample + PartialOrd>(image: &Image<T>, element: &Element) -> Image<T> {
    dilate(&erode(image, element), element)
}

/// Closing: erosion of the dilation (fills dark gaps smaller than the element).
#[must_use]
pub fn close<T: Sample + PartialOrd>(image: &Image<T>, element: &Element) -> Image<T> {
    erode(&dilate(image, element), element)
}

/// `op` with `element`.
#[must_use]
pub fn morph<T: Sample + PartialOrd>(image: &Image<T>, op: MorphOp, element: &Element) -> Image<T> {
    match op {
        MorphOp::Erode => erode(image, element),
        MorphOp::Dilate => dilate(image, element),
        MorphOp::Open => open(image, element),
        MorphOp::Close => close(image, element),
    }
}

/// The element parameters of a morphology op, checked.
///
/// # Errors
/// An even or zero size.
pub fn element_for(op: &'static str, shape: Shape, size: u32) -> Result<Element> {
    Element::new(shape, size).map_err(|e| match e {
        ImageError::BadParam {
            param,
            value,
            reason,
            ..
        } => ImageError::BadParam {
            op,
            param,
            value,
            reason,
        },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::types::ImageU8;
    use proptest::prelude::*;

    fn mask(w: u32, h: u32, bits: &[bool]) -> ImageU8 {
        ImageU8::from_fn(
            w,
            h,
            1,
            |x, y, _| if bits[(y * w + x) as usize] { 255 } else { 0 },
        )
        .unwrap()
    }

    #[test]
    fn ellipse_matches_opencv_5x5_and_7x7() {
        // cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5)) and (7, 7).
        let e5 = Element::new(Shape::Ellipse, 5).unwrap();
        assert_eq!(
            e5.rows,
            [
                Some((2, 2)),
                Some((0, 4)),
                Some((0, 4)),
                Some((0, 4)),
                Some((2, 2))
            ]
        );
        let e7 = Element::new(Shape::Ellipse, 7).unwrap();
        assert_eq!(
            e7.rows,
            [
                Some((3, 3)),
                Some((1, 5)),
                Some((0, 6)),
                Some((0, 6)),
                Some((0, 6)),
                Some((1, 5)),
                Some((3, 3))
            ]
        );
        let c = Element::new(Shape::Cross, 3).unwrap();
        assert!(c.contains(1, 0) && !c.contains(0, 0) && c.contains(0, 1));
        assert!(Element::new(Shape::Rect, 4).is_err());
    }

    fn shape_of(i: u32) -> Shape {
        [Shape::Rect, Shape::Cross, Shape::Ellipse][i as usize % 3]
    }

    proptest! {
        #[test]
        fn erosion_below_image_below_dilation(bits in proptest::collection::vec(any::<u8>(), 12 * 9), s in 0..3_u32, k in 0..3_u32) {
            let img = ImageU8::new(12, 9, 1, bits).unwrap();
            let e = Element::new(shape_of(s), 2 * k + 1).unwrap();
            let (lo, hi) = (erode(&img, &e), dilate(&img, &e));
            for i in 0..img.data().len() {
                prop_assert!(lo.data()[i] <= img.data()[i] && img.data()[i] <= hi.data()[i]);
            }
        }

        #[test]
        fn open_and_close_are_idempotent(bits in proptest::collection::vec(any::<bool>(), 14 * 11), s in 0..3_u32, k in 0..3_u32) {
            let img = mask(14, 11, &bits);
            let e = Element::new(shape_of(s), 2 * k + 1).unwrap();
            let o = open(&img, &e);
            prop_assert_eq!(open(&o, &e), o);
            let c = close(&img, &e);
            prop_assert_eq!(close(&c, &e), c);
        }

        #[test]
        fn erosion_is_dilation_of_the_complement(bits in proptest::collection::vec(any::<u8>(), 10 * 10), s in 0..3_u32, k in 0..3_u32) {
            // The elements are symmetric, so erode(f) = 255 - dilate(255 - f) (border pixels
            // are ignored on both sides, so the duality holds at the edges too).
            let img = ImageU8::new(10, 10, 1, bits).unwrap();
            let e = Element::new(shape_of(s), 2 * k + 1).unwrap();
            let not = |i: &ImageU8| i.map(|v| 255 - v);
            prop_assert_eq!(erode(&img, &e), not(&dilate(&not(&img), &e)));
            prop_assert_eq!(close(&img, &e), not(&open(&not(&img), &e)));
        }
    }
}
