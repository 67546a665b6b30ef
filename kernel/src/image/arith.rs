//! Arithmetic and logical operations on images (course I.2.1.2 "simple mathematical
//! operations (+, *, -, /) on the elements of two images", I.2.1.3 AND, OR, XOR, NOT "for
//! masking or combining"), with a second operand that is a scalar or another image of the same
//! shape, as OpenCV 4 computes them (`add`, `subtract`, `multiply`, `divide`, `addWeighted`,
//! `bitwise_*`).
//!
//! 8-bit results saturate to `[0, 255]` and round half to even (bit-equal to OpenCV):
//! - `add` image: `saturate(fma(a, alpha, fma(b, beta, gamma)))` in f32 (OpenCV's
//!   `addWeighted`; with the default `alpha = beta = 1, gamma = 0` it is the exact
//!   `saturate(a + b)` of `add`); `add`/`sub` scalar: the scalar is rounded to an integer first
//!   (OpenCV converts it to the image depth), then `saturate(a +- s)`;
//! - `sub` image: `saturate(a - b)`;
//! - `mul`: `saturate((scale a) b)` in f32 (image or scalar `b`);
//! - `div`: `saturate((a scale) / b)` in f32, and 0 where `b = 0` (OpenCV's rule);
//! - `and`, `or`, `xor`, `not`: bitwise (a scalar must be an integer in `0..=255`).
//!
//! f32: the same formulas in f32 without saturation; division by zero gives 0 too (OpenCV 4
//! follows IEEE there, giving inf or NaN; we keep every pixel finite so later operations and
//! 8-bit conversion stay defined). Logic on f32 treats images as masks: a sample is true when
//! it is not 0, and the result is 1.0 or 0.0 (`not`: 1.0 where the sample is 0).
//!
//! A scalar applies to every channel (OpenCV's `Scalar(s)` would touch channel 0 only).

use super::error::{ImageError, Result};
use super::types::{saturate_u8, shape_of, Image, ImageF32, ImageU8, Sample};

/// The second operand of a binary operation.
#[derive(Clone, Debug, PartialEq)]
pub enum Operand {
    /// The same number for every sample.
    Scalar(f64),
    /// An image of the same shape and sample type, by name: `input` is the chain's input, other
    /// names are given to [`super::op::run_chain_with`].
    Image(String),
}

/// An arithmetic operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArithOp {
    /// `a + b` (weighted with an image operand).
    Add,
    /// `a - b`.
    Sub,
    /// `scale a b`.
    Mul,
    /// `a scale / b`, 0 where `b = 0`.
    Div,
}

/// An arithmetic operation and its parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Arith {
    /// The operation.
    pub op: ArithOp,
    /// The second operand.
    pub operand: Operand,
    /// Factor of `mul` and `div` (1).
    pub scale: f64,
    /// `add` with an image: weight of the image (1).
    pub alpha: f64,
    /// `add` with an image: weight of the operand (1).
    pub beta: f64,
    /// `add` with an image: added constant (0).
    pub gamma: f64,
}

impl Arith {
    /// `op` with `operand` and default factors.
    #[must_use]
    pub fn new(op: ArithOp, operand: Operand) -> Self {
        Self {
            op,
            operand,
            scale: 1.0,
            alpha: 1.0,
            beta: 1.0,
            gamma: 0.0,
        }
    }
}

/// A bitwise (8-bit) or mask (f32) operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LogicOp {
    /// AND.
    And,
    /// OR.
    Or,
    /// XOR.
    Xor,
}

/// 8-bit arithmetic of one sample with a scalar or an operand sample (`b`), f32 factors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArithU8 {
    /// The operation.
    pub op: ArithOp,
    /// Whether the operand is a scalar (add and sub round it first).
    pub scalar: bool,
    /// `scale` as f32.
    pub scale: f32,
    /// `alpha`, `beta`, `gamma` as f32.
    pub weights: [f32; 3],
}

impl ArithU8 {
    /// The factors of `p` in f32.
    #[must_use]
    pub fn of(p: &Arith) -> Self {
        Self {
            op: p.op,
            scalar: matches!(p.operand, Operand::Scalar(_)),
            scale: p.scale as f32,
            weights: [p.alpha as f32, p.beta as f32, p.gamma as f32],
        }
    }

    /// `a op b` for 8-bit `a` and operand `b` (an 8-bit sample, or the scalar as f32; add and
    /// sub scalars are rounded to integers by the caller).
    #[must_use]
    pub fn apply(&self, a: u8, b: f32) -> u8 {
        let a = f32::from(a);
        match self.op {
            ArithOp::Add if self.scalar => saturate_u8(a + b),
            ArithOp::Add => {
                let [alpha, beta, gamma] = self.weights;
                saturate_u8(a.mul_add(alpha, b.mul_add(beta, gamma)))
            }
            ArithOp::Sub => saturate_u8(a - b),
            ArithOp::Mul => saturate_u8(self.scale * a * b),
            ArithOp::Div => {
                if b == 0.0 {
                    0
                } else {
                    saturate_u8(a * self.scale / b)
                }
            }
        }
    }
}

/// f32 arithmetic of one sample with an operand sample or scalar `b`.
#[must_use]
pub fn arith_f32(op: ArithOp, scalar: bool, scale: f32, weights: [f32; 3], a: f32, b: f32) -> f32 {
    match op {
        ArithOp::Add if scalar => a + b,
        ArithOp::Add => a.mul_add(weights[0], b.mul_add(weights[1], weights[2])),
        ArithOp::Sub => a - b,
        ArithOp::Mul => scale * a * b,
        ArithOp::Div => {
            if b == 0.0 {
                0.0
            } else {
                a * scale / b
            }
        }
    }
}

/// The 8-bit scalar operand of add and sub: `round_half_even(s)` (OpenCV converts the scalar
/// to the image depth with `saturate_cast<int>`), as f32; mul and div use `s` as f32.
#[must_use]
pub fn scalar_u8_operand(op: ArithOp, s: f64) -> f32 {
    match op {
        ArithOp::Add | ArithOp::Sub => s.round_ties_even().clamp(-1e6, 1e6) as f32,
        ArithOp::Mul | ArithOp::Div => s as f32,
    }
}

/// Name of an arithmetic op for messages.
#[must_use]
pub fn arith_name(op: ArithOp) -> &'static str {
    match op {
        ArithOp::Add => "add",
        ArithOp::Sub => "sub",
        ArithOp::Mul => "mul",
        ArithOp::Div => "div",
    }
}

/// Name of a logic op for messages.
#[must_use]
pub fn logic_name(op: LogicOp) -> &'static str {
    match op {
        LogicOp::And => "and",
        LogicOp::Or => "or",
        LogicOp::Xor => "xor",
    }
}

/// Checks that `b` has the shape of `a`.
///
/// # Errors
/// [`ImageError::ShapeMismatch`].
pub fn check_operand<T: Sample>(op: &'static str, a: &Image<T>, b: &Image<T>) -> Result<()> {
    if !a.same_shape(b) {
        return Err(ImageError::ShapeMismatch {
            op,
            expected: shape_of(a),
            got: shape_of(b),
        });
    }
    Ok(())
}

/// Checks the factors of `p` (finite numbers; weights only with an image operand).
///
/// # Errors
/// A non-finite factor or scalar.
pub fn check_arith(p: &Arith) -> Result<()> {
    let op = arith_name(p.op);
    let mut values = vec![
        ("scale", p.scale),
        ("alpha", p.alpha),
        ("beta", p.beta),
        ("gamma", p.gamma),
    ];
    if let Operand::Scalar(s) = p.operand {
        values.push(("value", s));
    }
    for (param, v) in values {
        if !v.is_finite() {
            return Err(ImageError::BadParam {
                op,
                param,
                value: v.to_string(),
                reason: "must be a finite number".into(),
            });
        }
    }
    Ok(())
}

/// `image op operand` for 8-bit images; `operand` is the image for [`Operand::Image`].
///
/// # Errors
/// Bad factors, or an operand image of another shape.
pub fn arith_u8(image: &ImageU8, p: &Arith, operand: Option<&ImageU8>) -> Result<ImageU8> {
    check_arith(p)?;
    let k = ArithU8::of(p);
    match (&p.operand, operand) {
        (Operand::Scalar(s), _) => {
            let b = scalar_u8_operand(p.op, *s);
            Ok(image.map(|a| k.apply(a, b)))
        }
        (Operand::Image(_), Some(other)) => {
            check_operand(arith_name(p.op), image, other)?;
            let data = image
                .data()
                .iter()
                .zip(other.data())
                .map(|(&a, &b)| k.apply(a, f32::from(b)))
                .collect();
            Ok(image.with_data(image.channels(), data))
        }
        (Operand::Image(name), None) => Err(missing_operand(arith_name(p.op), name)),
    }
}

/// `image op operand` for f32 images.
///
/// # Errors
/// Bad factors, or an operand image of another shape.
pub fn arith_f32_image(
    image: &ImageF32,
    p: &Arith,
    operand: Option<&ImageF32>,
) -> Result<ImageF32> {
    check_arith(p)?;
    let (scale, w) = (
        p.scale as f32,
        [p.alpha as f32, p.beta as f32, p.gamma as f32],
    );
    match (&p.operand, operand) {
        (Operand::Scalar(s), _) => {
            let b = *s as f32;
            Ok(image.map(|a| arith_f32(p.op, true, scale, w, a, b)))
        }
        (Operand::Image(_), Some(other)) => {
            check_operand(arith_name(p.op), image, other)?;
            let data = image
                .data()
                .iter()
                .zip(other.data())
                .map(|(&a, &b)| arith_f32(p.op, false, scale, w, a, b))
                .collect();
            Ok(image.with_data(image.channels(), data))
        }
        (Operand::Image(name), None) => Err(missing_operand(arith_name(p.op), name)),
    }
}

fn missing_operand(op: &'static str, name: &str) -> ImageError {
    ImageError::UnknownOperand {
        op,
        name: name.into(),
        known: "input".into(),
    }
}

/// Bitwise `a op b`.
#[must_use]
pub fn logic_u8(op: LogicOp, a: u8, b: u8) -> u8 {
    match op {
        LogicOp::And => a & b,
        LogicOp::Or => a | b,
        LogicOp::Xor => a ^ b,
    }
}

/// Mask `a op b` on f32 samples (true when not 0): 1.0 or 0.0.
#[must_use]
pub fn logic_f32(op: LogicOp, a: f32, b: f32) -> f32 {
    let (a, b) = (a != 0.0, b != 0.0);
    let r = match op {
        LogicOp::And => a && b,
        LogicOp::Or => a || b,
        LogicOp::Xor => a != b,
    };
    if r {
        1.0
    } else {
        0.0
    }
}

/// The 8-bit scalar of a logic op.
///
/// # Errors
/// A scalar that is not an integer in `0..=255`.
pub fn logic_scalar_u8(op: LogicOp, s: f64) -> Result<u8> {
    if s.fract() != 0.0 || !(0.0..=255.0).contains(&s) {
        return Err(ImageError::BadParam {
            op: logic_name(op),
            param: "value",
            value: s.to_string(),
            reason: "must be an integer 0 to 255 on 8-bit images".into(),
        });
    }
    Ok(s as u8)
}

/// `image op operand` bitwise for 8-bit images.
///
/// # Errors
/// A bad scalar or an operand image of another shape.
pub fn logic_u8_image(
    image: &ImageU8,
    op: LogicOp,
    operand: &Operand,
    other: Option<&ImageU8>,
) -> Result<ImageU8> {
    match (operand, other) {
        (Operand::Scalar(s), _) => {
            let b = logic_scalar_u8(op, *s)?;
            Ok(image.map(|a| logic_u8(op, a, b)))
        }
        (Operand::Image(_), Some(other)) => {
            check_operand(logic_name(op), image, other)?;
            let data = image
                .data()
                .iter()
                .zip(other.data())
                .map(|(&a, &b)| logic_u8(op, a, b))
                .collect();
            Ok(image.with_data(image.channels(), data))
        }
        (Operand::Image(name), None) => Err(missing_operand(logic_name(op), name)),
    }
}

/// `image op operand` as masks for f32 images.
///
/// # Errors
/// An operand image of another shape.
pub fn logic_f32_image(
    image: &ImageF32,
    op: LogicOp,
    operand: &Operand,
    other: Option<&ImageF32>,
) -> Result<ImageF32> {
    match (operand, other) {
        (Operand::Scalar(s), _) => {
            let b = *s as f32;
            Ok(image.map(|a| logic_f32(op, a, b)))
        }
        (Operand::Image(_), Some(other)) => {
            check_operand(logic_name(op), image, other)?;
            let data = image
                .data()
                .iter()
                .zip(other.data())
                .map(|(&a, &b)| logic_f32(op, a, b))
                .collect();
            Ok(image.with_data(image.channels(), data))
        }
        (Operand::Image(name), None) => Err(missing_operand(logic_name(op), name)),
    }
}

/// Bitwise NOT of an 8-bit image (`255 - v`).
#[must_use]
pub fn not_u8(image: &ImageU8) -> ImageU8 {
    image.map(|v| !v)
}

/// Mask complement of an f32 image: 1.0 where the sample is 0, else 0.0.
#[must_use]
pub fn not_f32(image: &ImageF32) -> ImageF32 {
    image.map(|v| if v == 0.0 { 1.0 } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn u8_arithmetic_saturates_like_integers(a: u8, b: u8) {
            let add = ArithU8::of(&Arith::new(ArithOp::Add, Operand::Image("x".into())));
            prop_assert_eq!(add.apply(a, f32::from(b)), (u16::from(a) + u16::from(b)).min(255) as u8);
            let sub = ArithU8::of(&Arith::new(ArithOp::Sub, Operand::Image("x".into())));
            prop_assert_eq!(sub.apply(a, f32::from(b)), a.saturating_sub(b));
            let mul = ArithU8::of(&Arith::new(ArithOp::Mul, Operand::Image("x".into())));
            prop_assert_eq!(mul.apply(a, f32::from(b)), (u32::from(a) * u32::from(b)).min(255) as u8);
            let div = ArithU8::of(&Arith::new(ArithOp::Div, Operand::Image("x".into())));
            let q = if b == 0 { 0 } else { (f64::from(a) / f64::from(b)).round_ties_even() as u8 };
            prop_assert_eq!(div.apply(a, f32::from(b)), q);
        }

        #[test]
        fn logic_laws(a: u8, b: u8) {
            prop_assert_eq!(!logic_u8(LogicOp::And, a, b), logic_u8(LogicOp::Or, !a, !b));
            prop_assert_eq!(logic_u8(LogicOp::Xor, logic_u8(LogicOp::Xor, a, b), b), a);
        }
    }

    #[test]
    fn scalars_round_before_add_and_division_by_zero_is_zero() {
        let img = ImageU8::new(3, 1, 1, vec![0, 10, 200]).unwrap();
        let out = arith_u8(&img, &Arith::new(ArithOp::Add, Operand::Scalar(2.5)), None).unwrap();
        assert_eq!(out.data(), &[2, 12, 202]); // 2.5 rounds to 2 (half to even)
        let out = arith_u8(&img, &Arith::new(ArithOp::Div, Operand::Scalar(0.0)), None).unwrap();
        assert_eq!(out.data(), &[0, 0, 0]);
        let f = ImageF32::new(2, 1, 1, vec![1.0, -3.0]).unwrap();
        let z = ImageF32::new(2, 1, 1, vec![0.0, 2.0]).unwrap();
        let d = arith_f32_image(
            &f,
            &Arith::new(ArithOp::Div, Operand::Image("z".into())),
            Some(&z),
        )
        .unwrap();
        assert_eq!(d.data(), &[0.0, -1.5]);
        assert!(logic_scalar_u8(LogicOp::And, 3.5).is_err());
        let other = ImageU8::new(1, 1, 1, vec![0]).unwrap();
        let e = arith_u8(
            &img,
            &Arith::new(ArithOp::Add, Operand::Image("b".into())),
            Some(&other),
        )
        .unwrap_err();
        assert!(e.to_string().contains("operand image is 1x1"), "{e}");
    }
}
