//! The errors of the scene library (DESIGN §8): what failed and with what (file, line,
//! field, device, limit), so a caller prints each as one line.

use std::fmt;
use std::io;
use std::path::{Path, PathBuf};

use imsynth_kernel::deform::DeformError;
use imsynth_kernel::scene::SceneError;
use imsynth_vk::VkError;

use imsynth_kernel::mesh::MeshError;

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

/// Why an OBJ file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// Reading or writing the file failed (the action, the path and the OS error).
    #[error(transparent)]
    Io(#[from] FileError),
    /// `tobj` rejected the text.
    #[error("{file}: {location}: OBJ parse error: {source}")]
    Parse {
        /// The file (or origin name).
        file: String,
        /// Where: `line N`, or `whole file` when the line is not known.
        location: String,
        /// `tobj`'s error.
        #[source]
        source: tobj::LoadError,
    },
    /// The text parses but its data is unusable.
    #[error("{file}: {location}: {what}")]
    InvalidData {
        /// The file (or origin name).
        file: String,
        /// What is wrong.
        what: String,
        /// Where: `line N`, `byte N` or `whole file`.
        location: String,
    },
    /// The mesh read or to be written does not pass [`Mesh::validate`].
    #[error("{file}: invalid mesh: {source}")]
    InvalidMesh {
        /// The file (or origin name).
        file: String,
        /// The mesh's defect.
        #[source]
        source: MeshError,
    },
}

/// Everything the scene library can fail with. Each variant is one kind of failure, so a
/// caller (the `imsynth` CLI) maps it to an exit code by kind alone.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A request that cannot be carried out as asked: a frame past the master clock, an
    /// unknown reference scene, an update from the CPU backend, or a command-line value the
    /// parser's own checks do not catch (the CLI reports these as usage errors, exit 2).
    #[error("{0}")]
    Request(String),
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
    /// Generating or reading a Data Matrix failed (`imsynth dmc`): bad options (2), or no
    /// symbol read (65).
    #[error("dmc {0}")]
    Dmc(#[from] imsynth_kernel::dmc::DmcError),
    /// A scene the line drawing cannot use (a non-manifold mesh, a bad line configuration)
    /// (65).
    #[error("line drawing: {0}")]
    Lines(#[from] imsynth_kernel::line_drawing::LineDrawingError),
    /// A request over the host memory budget (`imsynth_kernel::memory`, 65).
    #[error(transparent)]
    Memory(#[from] imsynth_kernel::memory::MemoryError),
    /// A bug: a panic caught at the top level, or a broken invariant.
    #[error("internal error: {0}")]
    Internal(String),
}

#[cfg(test)]
mod tests {
    use super::*;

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
