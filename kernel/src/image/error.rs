//! Errors of `kernel::image` (course chapter I): each names the operation, the parameter and the
//! value that is wrong, so a command line can print one clear line.

/// What is wrong with an image, an operation or its parameters.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImageError {
    /// An image that would not fit the host memory budget.
    #[error(transparent)]
    Memory(#[from] crate::memory::MemoryError),
    /// Width, height or channel count do not describe the data given.
    #[error(
        "image of {width}x{height} with {channels} channels needs {needed} samples, got {got}"
    )]
    DataSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Channels per pixel.
        channels: u32,
        /// Samples the shape needs (`None`: more than `usize` holds).
        needed: String,
        /// Samples given.
        got: usize,
    },
    /// A channel count outside 1..=4.
    #[error("{what}: {channels} channels; images have 1 to 4")]
    Channels {
        /// What was built or asked.
        what: String,
        /// The count.
        channels: u32,
    },
    /// An operation name that does not exist.
    #[error("unknown image operation '{op}' (known: {known})")]
    UnknownOp {
        /// The name given.
        op: String,
        /// The known names.
        known: String,
    },
    /// A parameter the operation does not have.
    #[error("{op}: unknown parameter '{param}' (known: {known})")]
    UnknownParam {
        /// The operation.
        op: &'static str,
        /// The parameter given.
        param: String,
        /// Its parameters.
        known: String,
    },
    /// A parameter given twice, or not as `key=value`.
    #[error("{op}: '{arg}' {reason}")]
    Syntax {
        /// The operation.
        op: &'static str,
        /// The argument.
        arg: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A required parameter is missing.
    #[error("{op}: missing parameter '{param}' ({hint})")]
    MissingParam {
        /// The operation.
        op: &'static str,
        /// The parameter.
        param: &'static str,
        /// What it is.
        hint: &'static str,
    },
    /// A parameter value that does not parse or is out of range.
    #[error("{op}: {param}={value}: {reason}")]
    BadParam {
        /// The operation.
        op: &'static str,
        /// The parameter.
        param: &'static str,
        /// The value given.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// The operation does not apply to this kind of image.
    #[error("{op}: {reason}")]
    Unsupported {
        /// The operation.
        op: &'static str,
        /// Why (sample type, channel count).
        reason: String,
    },
    /// Two images that must have the same shape do not.
    #[error("{op}: operand image is {got}, the image is {expected}")]
    ShapeMismatch {
        /// The operation.
        op: &'static str,
        /// The image's shape (`WxH, C channels, type`).
        expected: String,
        /// The operand's shape.
        got: String,
    },
    /// An operand image that the chain was not given.
    #[error("{op}: operand image '{name}' was not given (known: {known})")]
    UnknownOperand {
        /// The operation.
        op: &'static str,
        /// The name used in `image=NAME`.
        name: String,
        /// The names available.
        known: String,
    },
}

/// Short alias of this module family.
pub type Result<T> = std::result::Result<T, ImageError>;
