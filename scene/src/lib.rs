//! imsynth-scene: the scene library between the files and the kernels (DESIGN §1).
//!
//! Data flows one way: a TOML scene file ([`format`]) becomes a validated
//! `imsynth_kernel::scene::Scene` and its [`animate::Animation`]; [`render`] runs the chosen
//! renderer on the chosen backend (the `imsynth_vk` kernels or the `imsynth_kernel` CPU
//! references) into a `Framebuffer`; [`io`] writes it (EXR, PNG) and reads and writes OBJ
//! meshes, every output file whole or not at all ([`io::atomic_write`]). [`line_drawing`] draws
//! sketches over the z-buffer's image (the thesis' line drawings). [`diff`] compares two
//! framebuffers and [`reference`] checks a set of scenes against stored references; [`view`]
//! is the live viewer's domain. No command-line crates here: the `imsynth` binary (`tools/`)
//! is a thin layer on top.

pub mod animate;
pub mod bench_scenes;
pub mod diff;
pub mod error;
pub mod format;
pub mod io;
pub mod line_drawing;
pub mod memory;
pub mod reference;
pub mod render;
pub mod view;

pub use error::{Error, FileError, ImageIoError, ObjError, SceneFileError};
