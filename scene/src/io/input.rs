//! Reading an input file whole (DESIGN §7), with the one rule for what may be read (issue 11
//! item 6): a regular file only (symbolic links are followed; a folder, a FIFO or a device is
//! refused before it is opened, so a FIFO cannot block the read and `/dev/zero` cannot fill
//! memory), of at most [`InputKind::max_bytes`] bytes, checked on the file's length before
//! anything is read and again while reading (a file that grows meanwhile), and its length
//! within the host memory budget ([`imsynth_kernel::memory`]). Scene files,
//! deformation specs, reference indexes, viewer scripts, OBJ meshes, textures, `imsynth image`
//! and `imsynth dmc read` inputs and EXR files all read through [`read_input`].

use std::fs::{self, File};
use std::io::{self, Read};
use std::path::{Path, PathBuf};

use imsynth_kernel::memory::{self, MemoryError};
use imsynth_kernel::scene::MAX_IMAGE_SIDE;

use crate::error::{FileError, ImageIoError, ObjError, SceneFileError};
use crate::Error;

/// Largest text input (64 MiB): a scene file, a deformation spec, a reference index, a viewer
/// script. Text of this kind is small; the cap keeps a wrong path (a huge binary) from
/// exhausting memory.
pub const MAX_TEXT_FILE_BYTES: u64 = 64 << 20;

/// Largest OBJ file (1 GiB: some 25 million vertices and as many faces).
pub const MAX_MESH_FILE_BYTES: u64 = 1 << 30;

/// Largest image file (PNG or EXR): 48 bytes a pixel at `MAX_IMAGE_SIDE` squared (12 GiB),
/// room for an uncompressed imsynth EXR (ten 4-byte channels, docs/exr.md) and its offset
/// table.
pub const MAX_IMAGE_FILE_BYTES: u64 = 48 * MAX_IMAGE_SIDE as u64 * MAX_IMAGE_SIDE as u64;

/// What an input file holds, which sets its size cap.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// A scene file, deformation spec, reference index or viewer script:
    /// [`MAX_TEXT_FILE_BYTES`].
    Text,
    /// An OBJ mesh: [`MAX_MESH_FILE_BYTES`].
    Mesh,
    /// A PNG or EXR image (texture, `imsynth image`, `diff`, `dmc read`):
    /// [`MAX_IMAGE_FILE_BYTES`].
    Image,
}

impl InputKind {
    /// The largest file of this kind that is read.
    #[must_use]
    pub const fn max_bytes(self) -> u64 {
        match self {
            Self::Text => MAX_TEXT_FILE_BYTES,
            Self::Mesh => MAX_MESH_FILE_BYTES,
            Self::Image => MAX_IMAGE_FILE_BYTES,
        }
    }

    /// The kind's name in messages.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Text => "a text input (scene, spec, index, script)",
            Self::Mesh => "an OBJ file",
            Self::Image => "an image file",
        }
    }
}

/// Why an input file was not read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// It cannot be opened or read, or it is not a regular file (exit 74).
    #[error(transparent)]
    File(#[from] FileError),
    /// It is larger than its kind's cap (bad input data, exit 65).
    #[error("'{}': the file is {size} bytes, over the limit of {limit} bytes for {kind}", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Its size (at least; a file read past the cap is not read further).
        size: u64,
        /// The cap ([`InputKind::max_bytes`]).
        limit: u64,
        /// [`InputKind::name`].
        kind: &'static str,
    },
    /// Reading it whole would exceed the host memory budget (bad input data, exit 65).
    #[error("'{}': {source}", path.display())]
    Memory {
        /// The file.
        path: PathBuf,
        /// The budget's refusal.
        source: MemoryError,
    },
}

impl InputError {
    /// The message of [`InputError::TooLarge`] without the file name, for error types that
    /// print the file themselves.
    fn reason(&self) -> String {
        match self {
            Self::TooLarge {
                size, limit, kind, ..
            } => format!("the file is {size} bytes, over the limit of {limit} bytes for {kind}"),
            Self::Memory { source, .. } => source.to_string(),
            Self::File(e) => e.to_string(),
        }
    }
}

/// What a file that is not a regular file is, for the message.
fn describe(file_type: fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if file_type.is_dir() {
        "a folder"
    } else if file_type.is_fifo() {
        "a FIFO"
    } else if file_type.is_char_device() || file_type.is_block_device() {
        "a device"
    } else if file_type.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Refuses `metadata` unless it is a regular file.
fn require_regular(
    metadata: &fs::Metadata,
    path: &Path,
    action: &'static str,
) -> Result<(), FileError> {
    if metadata.is_file() {
        Ok(())
    } else {
        Err(FileError::on(action, path)(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "not a regular file ({}); inputs are read from regular files only",
                describe(metadata.file_type())
            ),
        )))
    }
}

/// The bytes of the input file `path` of kind `kind` (see the module's rule); `action` names
/// the read in errors (`"read"`, `"read scene"`: "cannot read scene 'x.toml': ...").
///
/// # Errors
/// [`InputError::File`] when it cannot be opened or read or is not a regular file,
/// [`InputError::TooLarge`] over [`InputKind::max_bytes`].
pub fn read_input(
    path: &Path,
    kind: InputKind,
    action: &'static str,
) -> Result<Vec<u8>, InputError> {
    let limit = kind.max_bytes();
    let too_large = |size: u64| InputError::TooLarge {
        path: path.to_path_buf(),
        size,
        limit,
        kind: kind.name(),
    };
    // Before opening: opening a FIFO blocks until a writer comes.
    let metadata = fs::metadata(path).map_err(FileError::on(action, path))?;
    require_regular(&metadata, path, action)?;
    let file = File::open(path).map_err(FileError::on(action, path))?;
    // Again on the opened file, in case the path was replaced in between.
    let metadata = file.metadata().map_err(FileError::on(action, path))?;
    require_regular(&metadata, path, action)?;
    if metadata.len() > limit {
        return Err(too_large(metadata.len()));
    }
    memory::check(|| "reading the file".into(), u128::from(metadata.len())).map_err(|source| {
        InputError::Memory {
            path: path.to_path_buf(),
            source,
        }
    })?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(FileError::on(action, path))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(bytes.len() as u64));
    }
    Ok(bytes)
}

impl From<InputError> for ImageIoError {
    fn from(e: InputError) -> Self {
        match e {
            InputError::File(f) => Self::File(f),
            InputError::TooLarge { ref path, .. } | InputError::Memory { ref path, .. } => {
                Self::Invalid {
                    path: path.clone(),
                    reason: e.reason(),
                }
            }
        }
    }
}

impl From<InputError> for ObjError {
    fn from(e: InputError) -> Self {
        match e {
            InputError::File(f) => Self::Io(f),
            InputError::TooLarge { ref path, .. } | InputError::Memory { ref path, .. } => {
                Self::InvalidData {
                    file: path.display().to_string(),
                    what: e.reason(),
                    location: "whole file".into(),
                }
            }
        }
    }
}

impl From<InputError> for Error {
    /// For text inputs: a file too large is an invalid input file (65), like a scene file
    /// with a syntax error.
    fn from(e: InputError) -> Self {
        match e {
            InputError::File(f) => Self::File(f),
            InputError::TooLarge { ref path, .. } | InputError::Memory { ref path, .. } => {
                Self::Scene(SceneFileError {
                    file: path.clone(),
                    position: None,
                    field: String::new(),
                    message: e.reason(),
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("imsynth-input-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    #[test]
    fn reads_a_regular_file_whole() {
        let path = scratch("small.txt");
        fs::write(&path, b"hello").unwrap();
        assert_eq!(
            read_input(&path, InputKind::Text, "read").unwrap(),
            b"hello"
        );
    }

    #[test]
    fn devices_folders_and_fifos_are_refused_before_reading() {
        let fifo = scratch("fifo");
        let _ = fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo runs");
        assert!(made.success());
        let dir = scratch("");
        for (path, what) in [
            (Path::new("/dev/zero"), "a device"),
            (dir.as_path(), "a folder"),
            (fifo.as_path(), "a FIFO"),
        ] {
            for kind in [InputKind::Text, InputKind::Mesh, InputKind::Image] {
                let e = read_input(path, kind, "read").unwrap_err();
                assert!(matches!(e, InputError::File(_)), "{e}");
                let m = e.to_string();
                assert!(
                    m.starts_with(&format!("cannot read '{}'", path.display()))
                        && m.contains(&format!("not a regular file ({what})")),
                    "{m}"
                );
            }
        }
    }

    #[test]
    fn a_file_over_its_cap_is_refused_from_its_length() {
        // Sparse: set_len reserves no blocks, and the length check comes before any read.
        for kind in [InputKind::Text, InputKind::Mesh, InputKind::Image] {
            let path = scratch("big");
            let file = File::create(&path).unwrap();
            file.set_len(kind.max_bytes() + 1).unwrap();
            let e = read_input(&path, kind, "read").unwrap_err();
            let InputError::TooLarge { size, limit, .. } = e else {
                panic!("expected TooLarge, got {e}")
            };
            assert_eq!((size, limit), (kind.max_bytes() + 1, kind.max_bytes()));
            file.set_len(kind.max_bytes()).unwrap();
            if kind == InputKind::Text {
                // At the cap itself the file is read (64 MiB of zeros).
                let bytes = read_input(&path, kind, "read").unwrap();
                assert_eq!(bytes.len() as u64, MAX_TEXT_FILE_BYTES);
            }
            fs::remove_file(&path).unwrap();
        }
    }

    #[test]
    fn too_large_converts_to_a_data_error_naming_the_file() {
        let e = || InputError::TooLarge {
            path: "m.obj".into(),
            size: 5,
            limit: 4,
            kind: InputKind::Mesh.name(),
        };
        let obj = ObjError::from(e());
        assert!(matches!(obj, ObjError::InvalidData { .. }));
        assert_eq!(
            obj.to_string(),
            "m.obj: whole file: the file is 5 bytes, over the limit of 4 bytes for an OBJ file"
        );
        assert!(matches!(
            ImageIoError::from(e()),
            ImageIoError::Invalid { .. }
        ));
        assert!(matches!(Error::from(e()), Error::Scene(_)));
    }
}
