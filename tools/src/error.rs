//! The errors of the `imsynth` crate and the exit codes the CLI maps them to (DESIGN §8).
//!
//! Every message says what failed and with what (file, line, field, device, limit), so the CLI
//! prints it as one line: `imsynth: error: <message>`.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use imsynth_kernel::deform::DeformError;

use crate::obj::ObjError;
use imsynth_kernel::scene::SceneError;
use imsynth_vk::VkError;

/// The CLI's exit codes (DESIGN §8; the numbers are BSD `sysexits.h`'s where one fits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExitStatus {
    /// 0: success.
    Ok,
    /// 1: a comparison failed (a difference over its threshold).
    ComparisonFailed,
    /// 2: bad command line.
    Usage,
    /// 65 (`EX_DATAERR`): bad input data: scene, OBJ, texture or EXR content, or a request
    /// larger than the device allows.
    DataError,
    /// 69 (`EX_UNAVAILABLE`): no Vulkan loader or device, or a missing device feature.
    Unavailable,
    /// 70 (`EX_SOFTWARE`): internal error.
    Internal,
    /// 74 (`EX_IOERR`): reading or writing a file failed.
    Io,
    /// 75 (`EX_TEMPFAIL`): GPU timeout or device lost.
    TempFail,
}

impl ExitStatus {
    /// The process exit code.
    #[must_use]
    pub const fn code(self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::ComparisonFailed => 1,
            Self::Usage => 2,
            Self::DataError => 65,
            Self::Unavailable => 69,
            Self::Internal => 70,
            Self::Io => 74,
            Self::TempFail => 75,
        }
    }
}

/// A file operation that failed, with the file and the action.
#[derive(Debug, thiserror::Error)]
#[error("cannot {action} '{}': {source}", path.display())]
pub struct FileError {
    /// What was being done: "read", "create", "write", "rename to", ...
    pub action: &'static str,
    /// The file or folder.
    pub path: PathBuf,
    /// The operating system's error.
    pub source: io::Error,
}

impl FileError {
    /// A closure turning an `io::Error` into a [`FileError`] on `path`, for `map_err`.
    pub fn on<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(io::Error) -> Self + 'a {
        move |source| Self {
            action,
            path: path.to_path_buf(),
            source,
        }
    }
}

/// A scene file that cannot be turned into a valid scene: the file, the position (1-based
/// line and column, in characters) where known, the field path (`objects[2].radius`) where
/// known, and what is wrong. Displayed as `file:line:column: field: message`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct SceneFileError {
    /// The scene file as given (or `<built-in>/default.toml`).
    pub file: PathBuf,
    /// 1-based line and column of the offending text, when known.
    pub position: Option<(usize, usize)>,
    /// The field path, e.g. `objects[2].transforms[0].scale`; empty for TOML syntax errors.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SceneFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.position {
            write!(f, ":{line}:{column}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Reading or writing an image file (EXR, PNG, texture).
#[derive(Debug, thiserror::Error)]
pub enum ImageIoError {
    /// The file could not be opened, read, written or renamed.
    #[error(transparent)]
    File(#[from] FileError),
    /// The file's content is not a valid image of the expected kind (corrupt, truncated,
    /// unsupported, or an EXR without imsynth's channels).
    #[error("'{}': {reason}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The image could not be encoded (an inconsistent framebuffer, an encoder failure).
    #[error("cannot encode '{}': {reason}", path.display())]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// Everything the CLI can fail with; [`Error::exit_status`] picks the exit code.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad command line that clap's own checks do not catch.
    #[error("{0}")]
    Usage(String),
    /// A file could not be read, written or created.
    #[error(transparent)]
    File(#[from] FileError),
    /// The scene file is invalid.
    #[error(transparent)]
    Scene(#[from] SceneFileError),
    /// An image file could not be read or written.
    #[error(transparent)]
    Image(#[from] ImageIoError),
    /// A renderer rejected the scene.
    #[error("invalid scene: {0}")]
    Render(#[from] SceneError),
    /// The Vulkan layer failed.
    #[error(transparent)]
    Vk(#[from] VkError),
    /// An OBJ file that cannot be read (74) or used (65).
    #[error(transparent)]
    Obj(#[from] ObjError),
    /// A deformation that does not resolve or apply at a frame (65).
    #[error("cannot deform object '{object}' at frame {frame}: {source}")]
    Deform {
        /// The object's name.
        object: String,
        /// The frame.
        frame: u32,
        /// What went wrong.
        #[source]
        source: DeformError,
    },
    /// A bug: a panic caught at the top level, or a broken invariant.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    /// The exit code for this error (DESIGN §8).
    #[must_use]
    pub fn exit_status(&self) -> ExitStatus {
        match self {
            Self::Usage(_) => ExitStatus::Usage,
            Self::File(_) => ExitStatus::Io,
            Self::Scene(_) | Self::Render(_) | Self::Deform { .. } => ExitStatus::DataError,
            Self::Image(e) => match e {
                ImageIoError::File(_) => ExitStatus::Io,
                ImageIoError::Invalid { .. } => ExitStatus::DataError,
                ImageIoError::Encode { .. } => ExitStatus::Internal,
            },
            Self::Obj(ObjError::Io(_)) => ExitStatus::Io,
            Self::Obj(_) => ExitStatus::DataError,
            Self::Vk(e) => vk_exit_status(e),
            Self::Internal(_) => ExitStatus::Internal,
        }
    }
}

/// Exit code of a Vulkan-layer error: no loader/device/feature 69 (including a failed call
/// whose result says so: no compatible driver, a missing layer, extension or feature), a
/// request over a device limit or an invalid scene 65 (bad input), timeout or device lost 75,
/// anything else 70.
fn vk_exit_status(e: &VkError) -> ExitStatus {
    use ash::vk::Result as R;
    match e {
        VkError::Loader(_) | VkError::NoDevice(_) | VkError::MissingFeature { .. } => {
            ExitStatus::Unavailable
        }
        VkError::Call {
            result:
                R::ERROR_INCOMPATIBLE_DRIVER
                | R::ERROR_LAYER_NOT_PRESENT
                | R::ERROR_EXTENSION_NOT_PRESENT
                | R::ERROR_FEATURE_NOT_PRESENT,
            ..
        } => ExitStatus::Unavailable,
        VkError::Limit { .. } | VkError::Scene(_) | VkError::Trace(_) => ExitStatus::DataError,
        VkError::Timeout { .. } | VkError::DeviceLost { .. } => ExitStatus::TempFail,
        VkError::Call { .. }
        | VkError::Allocation { .. }
        | VkError::Shader { .. }
        | VkError::BufferUse { .. } => ExitStatus::Internal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vk_errors_map_to_design_exit_codes() {
        let code = |e: VkError| Error::Vk(e).exit_status().code();
        assert_eq!(code(VkError::Loader("x".into())), 69);
        assert_eq!(code(VkError::NoDevice("x".into())), 69);
        assert_eq!(
            code(VkError::MissingFeature {
                device: "d".into(),
                feature: "f"
            }),
            69
        );
        assert_eq!(
            code(VkError::Timeout {
                what: "w".into(),
                seconds: 1.0
            }),
            75
        );
        assert_eq!(
            code(VkError::DeviceLost {
                call: "vkQueueSubmit"
            }),
            75
        );
        let limit = VkError::Limit {
            what: "w".into(),
            value: 2,
            limit: 1,
            limit_name: "l",
        };
        assert_eq!(code(limit), 65);
        assert_eq!(
            code(VkError::Shader {
                name: "s".into(),
                reason: "r".into()
            }),
            70
        );
        let call = |result| VkError::Call {
            call: "vkCreateInstance",
            result,
        };
        assert_eq!(code(call(ash::vk::Result::ERROR_INCOMPATIBLE_DRIVER)), 69);
        assert_eq!(code(call(ash::vk::Result::ERROR_LAYER_NOT_PRESENT)), 69);
        assert_eq!(code(call(ash::vk::Result::ERROR_OUT_OF_HOST_MEMORY)), 70);
    }

    #[test]
    fn scene_file_error_displays_file_line_column_field() {
        let e = SceneFileError {
            file: "scene.toml".into(),
            position: Some((12, 5)),
            field: "objects[2].radius".into(),
            message: "must be > 0".into(),
        };
        assert_eq!(
            e.to_string(),
            "scene.toml:12:5: objects[2].radius: must be > 0"
        );
        let syntax = SceneFileError {
            position: None,
            field: String::new(),
            ..e
        };
        assert_eq!(syntax.to_string(), "scene.toml: must be > 0");
    }
}
