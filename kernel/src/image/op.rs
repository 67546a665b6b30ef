//! The operations of course chapter I as one enum with typed parameters, a parser from a name
//! and `key=value` strings (what `imsynth image --op NAME k=v ...` passes), and the CPU chain
//! runner. The GPU runs the same [`Op`] values (`imsynth_vk::image`).
//!
//! Names and parameters (defaults in brackets; `border` is `reflect101` [default], `reflect`,
//! `replicate` or `constant` with `border_value` [0]):
//!
//! | op | parameters |
//! |---|---|
//! | `gray`, `hsv`, `yuv` | none |
//! | `rgb` | `from=hsv\|yuv\|gray` |
//! | `add` | `value=NUM` or `image=NAME`; with an image `alpha` [1], `beta` [1], `gamma` [0] |
//! | `sub` | `value` or `image` |
//! | `mul`, `div` | `value` or `image`, `scale` [1] |
//! | `and`, `or`, `xor` | `value` or `image` |
//! | `not`, `equalize` | none |
//! | `gaussian` | `sigma`, `ksize` [0: OpenCV's rule], `border` |
//! | `box` | `ksize` [3], `border` |
//! | `median` | `ksize` [3] (3 or 5) |
//! | `sobel` | `output=dx\|dy\|mag\|dir` [mag], `norm=l1\|l2` [l2], `depth=u8\|f32`, `border` |
//! | `laplacian` | `neighbours=4\|8` [4], `depth`, `border` |
//! | `canny` | `low`, `high`, `l2` [false] |
//! | `threshold` | `thresh`, `maxval` [255, f32: 1], `type=binary\|binary_inv\|trunc\|tozero\|tozero_inv` [binary] |
//! | `multi_threshold` | `thresholds=T1,T2,..`, `levels=L0,L1,..` [even levels] |
//! | `otsu` | `maxval` [255], `invert` [false] |
//! | `adaptive_threshold` | `method=mean\|gaussian` [mean], `block` [11], `c` [2], `maxval` [255], `invert` [false] |
//! | `normalize` | `alpha` [0], `beta` [255 for 8-bit output, 1 for f32], `depth` |
//! | `erode`, `dilate`, `open`, `close` | `shape=rect\|cross\|ellipse` [rect], `ksize` [3] |
//! | `label` | `connectivity=4\|8` [8] |
//! | `noise` | `kind=gaussian\|salt_pepper` [gaussian], `sigma` [10], `mean` [0], `amount` [0.05], `seed` [0] |
//!
//! A second image operand is named: `image=input` is the chain's input; other names are bound
//! by the caller ([`run_chain_with`]; the command line loads them from files).

use super::arith::{
    arith_f32_image, arith_u8, logic_f32_image, logic_u8_image, not_f32, not_u8, Arith, ArithOp,
    LogicOp, Operand,
};
use super::colour::{self, ColourSpace};
use super::contour::{self, Canny, Depth, Gradient, Laplacian, Norm, Sobel, SobelOutput};
use super::error::{ImageError, Result};
use super::filter::{self, check_ksize, Gaussian};
use super::histogram::{self, Normalize, Normalized};
use super::label::{self, Component, Connectivity};
use super::morphology::{self, element_for, Element, MorphOp, Shape};
use super::noise::{self, Noise, NoiseKind};
use super::segment::{
    self, AdaptiveMethod, AdaptiveThreshold, MultiThreshold, Otsu, Threshold, ThresholdType,
};
use super::types::{AnyImage, Border, Image, SampleType};

/// One image operation with its parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    /// RGB(A) to grey.
    Gray,
    /// RGB(A) to HSV.
    Hsv,
    /// RGB(A) to YUV.
    Yuv,
    /// Back to RGB from a colour space.
    Rgb(ColourSpace),
    /// `add`, `sub`, `mul`, `div`.
    Arith(Arith),
    /// `and`, `or`, `xor`.
    Logic(LogicOp, Operand),
    /// Bitwise or mask NOT.
    Not,
    /// Gaussian blur.
    Gaussian(Gaussian),
    /// Box (mean) filter of odd size.
    Box {
        /// Window side.
        ksize: u32,
        /// Border mode.
        border: Border,
    },
    /// Median filter (3 or 5).
    Median {
        /// Window side.
        ksize: u32,
    },
    /// Sobel gradient.
    Sobel(Sobel),
    /// Laplacian.
    Laplacian(Laplacian),
    /// Canny edges.
    Canny(Canny),
    /// Fixed threshold.
    Threshold(Threshold),
    /// Several thresholds into classes.
    MultiThreshold(MultiThreshold),
    /// Otsu's threshold and binarisation.
    Otsu(Otsu),
    /// Adaptive threshold.
    AdaptiveThreshold(AdaptiveThreshold),
    /// Min-max normalisation.
    Normalize(Normalize),
    /// Histogram equalisation.
    Equalize,
    /// Erode, dilate, open or close.
    Morph(MorphOp, Element),
    /// Connected-component labelling.
    Label(Connectivity),
    /// Gaussian or salt-and-pepper noise.
    Noise(Noise),
}

/// Every op name, in the order.
pub const OP_NAMES: [&str; 30] = [
    "gray",
    "hsv",
    "yuv",
    "rgb",
    "add",
    "sub",
    "mul",
    "div",
    "and",
    "or",
    "xor",
    "not",
    "gaussian",
    "box",
    "median",
    "sobel",
    "laplacian",
    "canny",
    "threshold",
    "multi_threshold",
    "otsu",
    "adaptive_threshold",
    "normalize",
    "equalize",
    "erode",
    "dilate",
    "open",
    "close",
    "label",
    "noise",
];

/// `key=value` arguments of one op, consumed as they are read; what is left is unknown.
struct Params {
    op: &'static str,
    known: &'static [&'static str],
    pairs: Vec<(String, String)>,
}

impl Params {
    fn new<S: AsRef<str>>(
        op: &'static str,
        known: &'static [&'static str],
        args: &[S],
    ) -> Result<Self> {
        let mut pairs: Vec<(String, String)> = Vec::new();
        for a in args {
            let a = a.as_ref();
            let Some((k, v)) = a.split_once('=') else {
                return Err(ImageError::Syntax {
                    op,
                    arg: a.into(),
                    reason: "is not key=value",
                });
            };
            let k = k.trim().to_ascii_lowercase();
            if !known.contains(&k.as_str()) {
                return Err(ImageError::UnknownParam {
                    op,
                    param: k,
                    known: if known.is_empty() {
                        "none".into()
                    } else {
                        known.join(", ")
                    },
                });
            }
            if pairs.iter().any(|(p, _)| *p == k) {
                return Err(ImageError::Syntax {
                    op,
                    arg: a.into(),
                    reason: "is given twice",
                });
            }
            pairs.push((k, v.trim().to_string()));
        }
        Ok(Self { op, known, pairs })
    }

    fn take(&mut self, key: &'static str) -> Option<String> {
        debug_assert!(
            self.known.contains(&key),
            "{key} not declared for {}",
            self.op
        );
        let i = self.pairs.iter().position(|(k, _)| k == key)?;
        Some(self.pairs.remove(i).1)
    }

    fn bad(&self, param: &'static str, value: &str, reason: impl Into<String>) -> ImageError {
        ImageError::BadParam {
            op: self.op,
            param,
            value: value.into(),
            reason: reason.into(),
        }
    }

    fn f64_opt(&mut self, key: &'static str) -> Result<Option<f64>> {
        match self.take(key) {
            None => Ok(None),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Some(x)),
                _ => Err(self.bad(key, &v, "must be a finite number")),
            },
        }
    }

    fn f64_or(&mut self, key: &'static str, default: f64) -> Result<f64> {
        Ok(self.f64_opt(key)?.unwrap_or(default))
    }

    fn f64_req(&mut self, key: &'static str, hint: &'static str) -> Result<f64> {
        self.f64_opt(key)?.ok_or(ImageError::MissingParam {
            op: self.op,
            param: key,
            hint,
        })
    }

    fn u32_or(&mut self, key: &'static str, default: u32) -> Result<u32> {
        match self.take(key) {
            None => Ok(default),
            Some(v) => v
                .parse::<u32>()
                .map_err(|_| self.bad(key, &v, "must be a whole number >= 0")),
        }
    }

    fn u64_or(&mut self, key: &'static str, default: u64) -> Result<u64> {
        match self.take(key) {
            None => Ok(default),
            Some(v) => v
                .parse::<u64>()
                .map_err(|_| self.bad(key, &v, "must be a whole number >= 0")),
        }
    }

    fn bool_or(&mut self, key: &'static str, default: bool) -> Result<bool> {
        match self.take(key).as_deref() {
            None => Ok(default),
            Some("true" | "1" | "yes") => Ok(true),
            Some("false" | "0" | "no") => Ok(false),
            Some(v) => Err(self.bad(key, v, "must be true or false")),
        }
    }

    fn choice<T: Copy>(
        &mut self,
        key: &'static str,
        choices: &[(&str, T)],
        default: Option<T>,
    ) -> Result<T> {
        match self.take(key) {
            None => default.ok_or(ImageError::MissingParam {
                op: self.op,
                param: key,
                hint: "one of the listed choices",
            }),
            Some(v) => choices
                .iter()
                .find(|(name, _)| name.eq_ignore_ascii_case(&v))
                .map(|&(_, t)| t)
                .ok_or_else(|| {
                    let names: Vec<&str> = choices.iter().map(|c| c.0).collect();
                    self.bad(key, &v, format!("must be one of {}", names.join(", ")))
                }),
        }
    }

    fn list(&mut self, key: &'static str) -> Result<Option<Vec<f64>>> {
        let Some(v) = self.take(key) else {
            return Ok(None);
        };
        v.split(',')
            .map(|s| s.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .map(Some)
            .ok_or_else(|| self.bad(key, &v, "must be comma-separated numbers"))
    }

    fn border(&mut self) -> Result<Border> {
        let kind = self.choice(
            "border",
            &[
                ("reflect101", 0),
                ("reflect_101", 0),
                ("reflect", 1),
                ("replicate", 2),
                ("constant", 3),
            ],
            Some(0),
        )?;
        let value = self.f64_or("border_value", 0.0)? as f32;
        Ok(match kind {
            0 => Border::Reflect101,
            1 => Border::Reflect,
            2 => Border::Replicate,
            _ => Border::Constant(value),
        })
    }

    fn operand(&mut self) -> Result<Operand> {
        match (self.take("value"), self.take("image")) {
            (Some(v), None) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .map(Operand::Scalar)
                .ok_or_else(|| self.bad("value", &v, "must be a finite number")),
            (None, Some(name)) if !name.is_empty() => Ok(Operand::Image(name)),
            (Some(_), Some(_)) => Err(self.bad("value", "", "give value= or image=, not both")),
            _ => Err(ImageError::MissingParam {
                op: self.op,
                param: "value",
                hint: "value=NUMBER or image=NAME",
            }),
        }
    }

    fn depth(&mut self) -> Result<Option<Depth>> {
        match self.take("depth") {
            None => Ok(None),
            Some(v) => match v.to_ascii_lowercase().as_str() {
                "u8" | "8" => Ok(Some(Depth::U8)),
                "f32" | "float" => Ok(Some(Depth::F32)),
                _ => Err(self.bad("depth", &v, "must be u8 or f32")),
            },
        }
    }
}

impl Op {
    /// The op's script name.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Gray => "gray",
            Self::Hsv => "hsv",
            Self::Yuv => "yuv",
            Self::Rgb(_) => "rgb",
            Self::Arith(a) => super::arith::arith_name(a.op),
            Self::Logic(op, _) => super::arith::logic_name(*op),
            Self::Not => "not",
            Self::Gaussian(_) => "gaussian",
            Self::Box { .. } => "box",
            Self::Median { .. } => "median",
            Self::Sobel(_) => "sobel",
            Self::Laplacian(_) => "laplacian",
            Self::Canny(_) => "canny",
            Self::Threshold(_) => "threshold",
            Self::MultiThreshold(_) => "multi_threshold",
            Self::Otsu(_) => "otsu",
            Self::AdaptiveThreshold(_) => "adaptive_threshold",
            Self::Normalize(_) => "normalize",
            Self::Equalize => "equalize",
            Self::Morph(MorphOp::Erode, _) => "erode",
            Self::Morph(MorphOp::Dilate, _) => "dilate",
            Self::Morph(MorphOp::Open, _) => "open",
            Self::Morph(MorphOp::Close, _) => "close",
            Self::Label(_) => "label",
            Self::Noise(_) => "noise",
        }
    }

    /// The image operand names this op reads (`image=NAME`), for the caller to load.
    #[must_use]
    pub fn operand_name(&self) -> Option<&str> {
        match self {
            Self::Arith(Arith {
                operand: Operand::Image(n),
                ..
            })
            | Self::Logic(_, Operand::Image(n)) => Some(n),
            _ => None,
        }
    }

    /// Parses op `name` with `key=value` arguments, checking every parameter.
    ///
    /// # Errors
    /// An unknown op or parameter, a malformed or out-of-range value, a missing parameter,
    /// even or zero kernel sizes, `sigma <= 0`, a low threshold above the high one.
    pub fn parse<S: AsRef<str>>(name: &str, args: &[S]) -> Result<Self> {
        let lower = name.trim().to_ascii_lowercase();
        let Some(&op) = OP_NAMES.iter().find(|&&n| n == lower) else {
            return Err(ImageError::UnknownOp {
                op: name.into(),
                known: OP_NAMES.join(", "),
            });
        };
        let known: &'static [&'static str] = match op {
            "rgb" => &["from"],
            "add" => &["value", "image", "alpha", "beta", "gamma"],
            "sub" | "and" | "or" | "xor" => &["value", "image"],
            "mul" | "div" => &["value", "image", "scale"],
            "gaussian" => &["sigma", "ksize", "border", "border_value"],
            "box" => &["ksize", "border", "border_value"],
            "median" => &["ksize"],
            "sobel" => &["output", "norm", "depth", "border", "border_value"],
            "laplacian" => &["neighbours", "depth", "border", "border_value"],
            "canny" => &["low", "high", "l2"],
            "threshold" => &["thresh", "maxval", "type"],
            "multi_threshold" => &["thresholds", "levels"],
            "otsu" => &["maxval", "invert"],
            "adaptive_threshold" => &["method", "block", "c", "maxval", "invert"],
            "normalize" => &["alpha", "beta", "depth"],
            "erode" | "dilate" | "open" | "close" => &["shape", "ksize"],
            "label" => &["connectivity"],
            "noise" => &["kind", "sigma", "mean", "amount", "seed"],
            _ => &[],
        };
        let mut p = Params::new(op, known, args)?;
        let parsed = match op {
            "gray" => Self::Gray,
            "hsv" => Self::Hsv,
            "yuv" => Self::Yuv,
            "rgb" => Self::Rgb(p.choice(
                "from",
                &[
                    ("hsv", ColourSpace::Hsv),
                    ("yuv", ColourSpace::Yuv),
                    ("gray", ColourSpace::Gray),
                ],
                None,
            )?),
            "add" | "sub" | "mul" | "div" => {
                let kind = match op {
                    "add" => ArithOp::Add,
                    "sub" => ArithOp::Sub,
                    "mul" => ArithOp::Mul,
                    _ => ArithOp::Div,
                };
                let operand = p.operand()?;
                let mut a = Arith::new(kind, operand);
                if kind == ArithOp::Add {
                    let weights = [p.f64_opt("alpha")?, p.f64_opt("beta")?, p.f64_opt("gamma")?];
                    if matches!(a.operand, Operand::Scalar(_))
                        && weights.iter().any(Option::is_some)
                    {
                        return Err(p.bad("alpha", "", "weights alpha, beta, gamma need image="));
                    }
                    a.alpha = weights[0].unwrap_or(1.0);
                    a.beta = weights[1].unwrap_or(1.0);
                    a.gamma = weights[2].unwrap_or(0.0);
                }
                if matches!(kind, ArithOp::Mul | ArithOp::Div) {
                    a.scale = p.f64_or("scale", 1.0)?;
                }
                Self::Arith(a)
            }
            "and" | "or" | "xor" => {
                let kind = match op {
                    "and" => LogicOp::And,
                    "or" => LogicOp::Or,
                    _ => LogicOp::Xor,
                };
                Self::Logic(kind, p.operand()?)
            }
            "not" => Self::Not,
            "gaussian" => {
                let g = Gaussian {
                    sigma: p.f64_req("sigma", "the standard deviation in pixels, > 0")?,
                    ksize: p.u32_or("ksize", 0)?,
                    border: p.border()?,
                };
                g.validate()?;
                Self::Gaussian(g)
            }
            "box" => {
                let ksize = p.u32_or("ksize", 3)?;
                check_ksize("box", "ksize", ksize, 1)?;
                Self::Box {
                    ksize,
                    border: p.border()?,
                }
            }
            "median" => {
                let ksize = p.u32_or("ksize", 3)?;
                if ksize != 3 && ksize != 5 {
                    return Err(p.bad("ksize", &ksize.to_string(), "must be 3 or 5"));
                }
                Self::Median { ksize }
            }
            "sobel" => Self::Sobel(Sobel {
                output: p.choice(
                    "output",
                    &[
                        ("dx", SobelOutput::Dx),
                        ("dy", SobelOutput::Dy),
                        ("mag", SobelOutput::Magnitude),
                        ("magnitude", SobelOutput::Magnitude),
                        ("dir", SobelOutput::Direction),
                        ("direction", SobelOutput::Direction),
                    ],
                    Some(SobelOutput::Magnitude),
                )?,
                norm: p.choice(
                    "norm",
                    &[("l1", Norm::L1), ("l2", Norm::L2)],
                    Some(Norm::L2),
                )?,
                depth: p.depth()?,
                border: p.border()?,
            }),
            "laplacian" => {
                let neighbours = p.u32_or("neighbours", 4)?;
                if neighbours != 4 && neighbours != 8 {
                    return Err(p.bad("neighbours", &neighbours.to_string(), "must be 4 or 8"));
                }
                Self::Laplacian(Laplacian {
                    neighbours,
                    depth: p.depth()?,
                    border: p.border()?,
                })
            }
            "canny" => {
                let c = Canny {
                    low: p.f64_req("low", "the low hysteresis threshold")?,
                    high: p.f64_req("high", "the high hysteresis threshold")?,
                    l2: p.bool_or("l2", false)?,
                };
                c.validate()?;
                Self::Canny(c)
            }
            "threshold" => Self::Threshold(Threshold {
                thresh: p.f64_req("thresh", "the threshold")?,
                maxval: p.f64_opt("maxval")?,
                kind: p.choice(
                    "type",
                    &[
                        ("binary", ThresholdType::Binary),
                        ("binary_inv", ThresholdType::BinaryInv),
                        ("trunc", ThresholdType::Trunc),
                        ("tozero", ThresholdType::ToZero),
                        ("tozero_inv", ThresholdType::ToZeroInv),
                    ],
                    Some(ThresholdType::Binary),
                )?,
            }),
            "multi_threshold" => {
                let thresholds = p.list("thresholds")?.ok_or(ImageError::MissingParam {
                    op: "multi_threshold",
                    param: "thresholds",
                    hint: "comma-separated increasing thresholds",
                })?;
                let levels = match p.list("levels")? {
                    None => Vec::new(),
                    Some(l) => l
                        .iter()
                        .map(|&v| {
                            (v.fract() == 0.0 && (0.0..=255.0).contains(&v))
                                .then_some(v as u8)
                                .ok_or_else(|| {
                                    p.bad("levels", &v.to_string(), "levels are integers 0 to 255")
                                })
                        })
                        .collect::<Result<_>>()?,
                };
                let m = MultiThreshold { thresholds, levels };
                m.validate()?;
                Self::MultiThreshold(m)
            }
            "otsu" => Self::Otsu(Otsu {
                maxval: p.f64_or("maxval", 255.0)?,
                invert: p.bool_or("invert", false)?,
            }),
            "adaptive_threshold" => {
                let a = AdaptiveThreshold {
                    method: p.choice(
                        "method",
                        &[
                            ("mean", AdaptiveMethod::Mean),
                            ("gaussian", AdaptiveMethod::Gaussian),
                        ],
                        Some(AdaptiveMethod::Mean),
                    )?,
                    block: p.u32_or("block", 11)?,
                    c: p.f64_or("c", 2.0)?,
                    maxval: p.f64_or("maxval", 255.0)?,
                    invert: p.bool_or("invert", false)?,
                };
                a.validate()?;
                Self::AdaptiveThreshold(a)
            }
            "normalize" => Self::Normalize(Normalize {
                alpha: p.f64_or("alpha", 0.0)?,
                beta: p.f64_opt("beta")?,
                depth: p.depth()?,
            }),
            "equalize" => Self::Equalize,
            "erode" | "dilate" | "open" | "close" => {
                let kind = match op {
                    "erode" => MorphOp::Erode,
                    "dilate" => MorphOp::Dilate,
                    "open" => MorphOp::Open,
                    _ => MorphOp::Close,
                };
                let shape = p.choice(
                    "shape",
                    &[
                        ("rect", Shape::Rect),
                        ("cross", Shape::Cross),
                        ("ellipse", Shape::Ellipse),
                    ],
                    Some(Shape::Rect),
                )?;
                let ksize = p.u32_or("ksize", 3)?;
                Self::Morph(kind, element_for(op, shape, ksize)?)
            }
            "label" => Self::Label(p.choice(
                "connectivity",
                &[("4", Connectivity::Four), ("8", Connectivity::Eight)],
                Some(Connectivity::Eight),
            )?),
            "noise" => {
                let kind = p.choice("kind", &[("gaussian", 0), ("salt_pepper", 1)], Some(0))?;
                let kind = if kind == 0 {
                    NoiseKind::Gaussian {
                        mean: p.f64_or("mean", 0.0)?,
                        sigma: p.f64_or("sigma", 10.0)?,
                    }
                } else {
                    NoiseKind::SaltPepper {
                        amount: p.f64_or("amount", 0.05)?,
                    }
                };
                let n = Noise {
                    kind,
                    seed: p.u64_or("seed", 0)?,
                };
                n.validate()?;
                Self::Noise(n)
            }
            _ => unreachable!("every name of OP_NAMES is handled"),
        };
        // Parameters of the other variant (e.g. `amount` for Gaussian noise) are left over.
        if let Some((k, _)) = p.pairs.first() {
            return Err(ImageError::Syntax {
                op: p.op,
                arg: k.clone(),
                reason: "does not apply with the other parameters given",
            });
        }
        Ok(parsed)
    }
}

impl Op {
    /// The sample type and channel count this op makes of an image with `ty` samples and
    /// `channels` channels, or the error the CPU would give: the op is run on a 1x1 image
    /// (and 1x1 operands) of that kind, so every backend reports the same errors for the same
    /// chain. Operand images still need their own shape check.
    ///
    /// # Errors
    /// As [`apply`].
    pub fn output_kind(&self, ty: SampleType, channels: u32) -> Result<(SampleType, u32)> {
        let probe = match ty {
            SampleType::U8 => AnyImage::U8(Image::filled(1, 1, channels, 0)?),
            SampleType::F32 => AnyImage::F32(Image::filled(1, 1, channels, 0.0)?),
            SampleType::U32 => AnyImage::U32(Image::filled(1, 1, channels, 0)?),
        };
        let named: Vec<(&str, &AnyImage)> = self
            .operand_name()
            .map(|n| (n, &probe))
            .into_iter()
            .collect();
        let out = apply(self, &probe, &probe, &named)?;
        Ok((out.image.sample_type(), out.image.channels()))
    }
}

/// What a chain of operations produced.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainOutput {
    /// The last image.
    pub image: AnyImage,
    /// The threshold of the last `otsu` op, if any.
    pub threshold: Option<u8>,
    /// The components of the last `label` op, if any.
    pub components: Option<Vec<Component>>,
}

/// The result of one op.
#[derive(Clone, Debug, PartialEq)]
pub struct OpOutput {
    /// The image.
    pub image: AnyImage,
    /// Otsu's threshold (otsu only).
    pub threshold: Option<u8>,
    /// The components (label only).
    pub components: Option<Vec<Component>>,
}

impl From<AnyImage> for OpOutput {
    fn from(image: AnyImage) -> Self {
        Self {
            image,
            threshold: None,
            components: None,
        }
    }
}

fn unsupported(op: &Op, image: &AnyImage, what: &str) -> ImageError {
    ImageError::Unsupported {
        op: op.name(),
        // The kind only, not the size: [`Op::output_kind`] probes with a 1x1 image.
        reason: format!(
            "needs {what}, got a {}-channel {} image",
            image.channels(),
            image.sample_type()
        ),
    }
}

/// Looks up operand `name` among `input` and `operands` (the CPU chain and the GPU chain's
/// host-side check both use it).
///
/// # Errors
/// [`ImageError::UnknownOperand`] listing the known names.
pub fn operand_image<'a>(
    op: &Op,
    name: &str,
    input: &'a AnyImage,
    operands: &[(&str, &'a AnyImage)],
) -> Result<&'a AnyImage> {
    if name == "input" {
        return Ok(input);
    }
    operands
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, i)| *i)
        .ok_or_else(|| {
            let mut known = vec!["input"];
            known.extend(operands.iter().map(|(n, _)| *n));
            ImageError::UnknownOperand {
                op: op.name(),
                name: name.into(),
                known: known.join(", "),
            }
        })
}

fn gradient(g: Gradient) -> AnyImage {
    match g {
        Gradient::U8(i) => AnyImage::U8(i),
        Gradient::F32(i) => AnyImage::F32(i),
    }
}

fn normalized(n: Normalized) -> AnyImage {
    match n {
        Normalized::U8(i) => AnyImage::U8(i),
        Normalized::F32(i) => AnyImage::F32(i),
    }
}

/// Applies one op on the CPU. `input` is the chain's input (operand `image=input`),
/// `operands` the other named operand images.
///
/// # Errors
/// Bad parameters, an image the op does not apply to (sample type, channels), an unknown or
/// mismatched operand image.
pub fn apply(
    op: &Op,
    image: &AnyImage,
    input: &AnyImage,
    operands: &[(&str, &AnyImage)],
) -> Result<OpOutput> {
    use AnyImage::{F32, U32, U8};
    if let U32(_) = image {
        return Err(unsupported(
            op,
            image,
            "an 8-bit or f32 image (labels are u32)",
        ));
    }
    let other = match op.operand_name() {
        Some(name) => Some(operand_image(op, name, input, operands)?),
        None => None,
    };
    let mismatch = |o: &AnyImage| ImageError::ShapeMismatch {
        op: op.name(),
        expected: image.shape(),
        got: o.shape(),
    };
    let out: AnyImage = match (op, image) {
        (Op::Gray, U8(i)) => U8(colour::gray_u8(i)?),
        (Op::Gray, F32(i)) => F32(colour::gray_f32(i)?),
        (Op::Hsv, U8(i)) => U8(colour::hsv_u8(i)?),
        (Op::Hsv, F32(i)) => F32(colour::hsv_f32(i)?),
        (Op::Yuv, U8(i)) => U8(colour::yuv_u8(i)?),
        (Op::Yuv, F32(i)) => F32(colour::yuv_f32(i)?),
        (Op::Rgb(from), U8(i)) => U8(colour::rgb_u8(i, *from)?),
        (Op::Rgb(from), F32(i)) => F32(colour::rgb_f32(i, *from)?),
        (Op::Arith(a), U8(i)) => match other {
            None => U8(arith_u8(i, a, None)?),
            Some(U8(o)) => U8(arith_u8(i, a, Some(o))?),
            Some(o) => return Err(mismatch(o)),
        },
        (Op::Arith(a), F32(i)) => match other {
            None => F32(arith_f32_image(i, a, None)?),
            Some(F32(o)) => F32(arith_f32_image(i, a, Some(o))?),
            Some(o) => return Err(mismatch(o)),
        },
        (Op::Logic(l, operand), U8(i)) => match other {
            None => U8(logic_u8_image(i, *l, operand, None)?),
            Some(U8(o)) => U8(logic_u8_image(i, *l, operand, Some(o))?),
            Some(o) => return Err(mismatch(o)),
        },
        (Op::Logic(l, operand), F32(i)) => match other {
            None => F32(logic_f32_image(i, *l, operand, None)?),
            Some(F32(o)) => F32(logic_f32_image(i, *l, operand, Some(o))?),
            Some(o) => return Err(mismatch(o)),
        },
        (Op::Not, U8(i)) => U8(not_u8(i)),
        (Op::Not, F32(i)) => F32(not_f32(i)),
        (Op::Gaussian(g), U8(i)) => U8(filter::gaussian_u8(i, g)?),
        (Op::Gaussian(g), F32(i)) => F32(filter::gaussian_f32(i, g)?),
        (Op::Box { ksize, border }, U8(i)) => U8(filter::box_u8(i, *ksize, *border)?),
        (Op::Box { ksize, border }, F32(i)) => F32(filter::box_f32(i, *ksize, *border)?),
        (Op::Median { ksize }, U8(i)) => U8(filter::median_u8(i, *ksize)?),
        (Op::Median { ksize }, F32(i)) => F32(filter::median_f32(i, *ksize)?),
        (Op::Sobel(s), U8(i)) => gradient(contour::sobel_u8(i, s)?),
        (Op::Sobel(s), F32(i)) => F32(contour::sobel_f32_image(i, s)?),
        (Op::Laplacian(l), U8(i)) => gradient(contour::laplacian_u8(i, l)?),
        (Op::Laplacian(l), F32(i)) => F32(contour::laplacian_f32_image(i, l)?),
        (Op::Canny(c), U8(i)) => U8(contour::canny_u8(i, c)?),
        (Op::Canny(c), F32(i)) => U8(contour::canny_f32(i, c)?),
        (Op::Threshold(t), U8(i)) => U8(segment::threshold_u8(i, t)?),
        (Op::Threshold(t), F32(i)) => F32(segment::threshold_f32(i, t)?),
        (Op::MultiThreshold(m), U8(i)) => U8(segment::multi_threshold_u8(i, m)?),
        (Op::MultiThreshold(m), F32(i)) => U8(segment::multi_threshold_f32(i, m)?),
        (Op::Otsu(o), U8(i)) => {
            let (out, t) = segment::otsu(i, o)?;
            return Ok(OpOutput {
                image: U8(out),
                threshold: Some(t),
                components: None,
            });
        }
        (Op::AdaptiveThreshold(a), U8(i)) => U8(segment::adaptive_threshold(i, a)?),
        (Op::Otsu(_) | Op::AdaptiveThreshold(_) | Op::Equalize, F32(_)) => {
            return Err(unsupported(
                op,
                image,
                "an 8-bit image (OpenCV's too; use normalize depth=u8)",
            ))
        }
        (Op::Normalize(n), U8(i)) => normalized(histogram::normalize_u8(i, n)?),
        (Op::Normalize(n), F32(i)) => normalized(histogram::normalize_f32(i, n)?),
        (Op::Equalize, U8(i)) => U8(histogram::equalize(i)),
        (Op::Morph(m, e), U8(i)) => U8(morphology::morph(i, *m, e)),
        (Op::Morph(m, e), F32(i)) => F32(morphology::morph(i, *m, e)),
        (Op::Label(c), U8(i)) => return Ok(labelled(label::label(i, *c)?)),
        (Op::Label(c), F32(i)) => return Ok(labelled(label::label(i, *c)?)),
        (Op::Noise(n), U8(i)) => U8(noise::noise_u8(i, n)?),
        (Op::Noise(n), F32(i)) => F32(noise::noise_f32(i, n)?),
        (_, U32(_)) => unreachable!("checked above"),
    };
    Ok(out.into())
}

fn labelled(l: label::Labels) -> OpOutput {
    OpOutput {
        image: AnyImage::U32(l.image),
        threshold: None,
        components: Some(l.components),
    }
}

/// Runs `ops` in order on the CPU, starting from `input`.
///
/// # Errors
/// The first op that fails, as [`apply`].
pub fn run_chain(ops: &[Op], input: &AnyImage) -> Result<ChainOutput> {
    run_chain_with(ops, input, &[])
}

/// [`run_chain`] with named operand images for `image=NAME`.
///
/// # Errors
/// The first op that fails, as [`apply`].
pub fn run_chain_with(
    ops: &[Op],
    input: &AnyImage,
    operands: &[(&str, &AnyImage)],
) -> Result<ChainOutput> {
    let mut out = ChainOutput {
        image: input.clone(),
        threshold: None,
        components: None,
    };
    for op in ops {
        let step = apply(op, &out.image, input, operands)?;
        out.image = step.image;
        if step.threshold.is_some() {
            out.threshold = step.threshold;
        }
        if step.components.is_some() {
            out.components = step.components;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::types::ImageU8;

    fn err(name: &str, args: &[&str]) -> String {
        Op::parse(name, args).unwrap_err().to_string()
    }

    #[test]
    fn every_name_parses_with_its_required_parameters() {
        let required: &[(&str, &[&str])] = &[
            ("rgb", &["from=hsv"]),
            ("add", &["value=3"]),
            ("sub", &["image=input"]),
            ("mul", &["value=2", "scale=0.5"]),
            ("div", &["value=2"]),
            ("and", &["value=15"]),
            ("or", &["value=15"]),
            ("xor", &["image=other"]),
            ("gaussian", &["sigma=2"]),
            ("canny", &["low=50", "high=150"]),
            ("threshold", &["thresh=128"]),
            ("multi_threshold", &["thresholds=50,150"]),
        ];
        for name in OP_NAMES {
            let args = required
                .iter()
                .find(|(n, _)| *n == name)
                .map_or(&[][..], |(_, a)| a);
            let op = Op::parse(name, args).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(op.name(), name);
        }
    }

    #[test]
    fn bad_parameters_give_errors_naming_op_and_parameter() {
        assert!(err("blur", &[]).contains("unknown image operation 'blur'"));
        assert!(
            err("gaussian", &["sigma=2", "size=3"]).contains("gaussian: unknown parameter 'size'")
        );
        assert!(err("gaussian", &["sigma=0"]).contains("gaussian: sigma=0"));
        assert!(err("gaussian", &["sigma=-1"]).contains("sigma"));
        assert!(err("gaussian", &[]).contains("missing parameter 'sigma'"));
        assert!(err("gaussian", &["sigma=1", "ksize=4"]).contains("gaussian: ksize=4: must be odd"));
        assert!(err("box", &["ksize=0"]).contains("box: ksize=0"));
        assert!(err("erode", &["ksize=2"]).contains("erode: ksize=2"));
        assert!(err("median", &["ksize=7"]).contains("median: ksize=7"));
        assert!(err("canny", &["low=200", "high=100"]).contains("low threshold above high"));
        assert!(err("canny", &["low=x", "high=100"]).contains("canny: low=x"));
        assert!(err("adaptive_threshold", &["block=1"]).contains("block=1"));
        assert!(err("add", &["value=1", "image=input"]).contains("not both"));
        assert!(err("add", &["value=1", "alpha=0.5"]).contains("need image="));
        assert!(err("sobel", &["output=up"]).contains("must be one of"));
        assert!(err("noise", &["kind=salt_pepper", "sigma=3"]).contains("does not apply"));
        assert!(err("threshold", &["128"]).contains("not key=value"));
        assert!(err("label", &["connectivity=6"]).contains("connectivity=6"));
    }

    #[test]
    fn output_kind_agrees_with_apply() {
        let args: &[(&str, &[&str])] = &[
            ("gray", &[]),
            ("hsv", &[]),
            ("multi_threshold", &["thresholds=0.5"]),
            ("sobel", &["depth=f32"]),
            ("canny", &["low=1", "high=2"]),
            ("label", &[]),
            ("normalize", &["depth=u8"]),
            ("otsu", &[]),
        ];
        for (name, a) in args {
            let op = Op::parse(name, a).unwrap();
            for (ty, c) in [
                (SampleType::U8, 1),
                (SampleType::U8, 3),
                (SampleType::F32, 1),
                (SampleType::F32, 4),
            ] {
                let img = match ty {
                    SampleType::U8 => AnyImage::U8(ImageU8::filled(5, 4, c, 7).unwrap()),
                    _ => AnyImage::F32(Image::filled(5, 4, c, 0.25).unwrap()),
                };
                let full = apply(&op, &img, &img, &[])
                    .map(|o| (o.image.sample_type(), o.image.channels()));
                assert_eq!(op.output_kind(ty, c), full, "{name} on {ty} x{c}");
            }
        }
    }

    #[test]
    fn chain_runs_ops_in_order_with_operands() {
        let img = ImageU8::from_fn(8, 8, 3, |x, y, c| (x * 30 + y * 3 + c * 50) as u8).unwrap();
        let ops = [
            Op::parse("gray", &[] as &[&str]).unwrap(),
            Op::parse("threshold", &["thresh=100"]).unwrap(),
            Op::parse("label", &["connectivity=4"]).unwrap(),
        ];
        let out = run_chain(&ops, &AnyImage::U8(img.clone())).unwrap();
        let gray = colour::gray_u8(&img).unwrap();
        let expected = label::label(
            &segment::threshold_u8(
                &gray,
                &Threshold {
                    thresh: 100.0,
                    maxval: None,
                    kind: ThresholdType::Binary,
                },
            )
            .unwrap(),
            Connectivity::Four,
        )
        .unwrap();
        assert_eq!(out.image, AnyImage::U32(expected.image));
        assert_eq!(out.components, Some(expected.components));
        let sub = [Op::parse("sub", &["image=input"]).unwrap()];
        let z = run_chain(&sub, &AnyImage::U8(img.clone())).unwrap();
        assert!(matches!(z.image, AnyImage::U8(ref i) if i.data().iter().all(|&v| v == 0)));
        let missing = [Op::parse("sub", &["image=mask"]).unwrap()];
        let e = run_chain(&missing, &AnyImage::U8(img))
            .unwrap_err()
            .to_string();
        assert!(e.contains("operand image 'mask' was not given"), "{e}");
    }
}
