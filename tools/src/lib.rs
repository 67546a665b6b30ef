//! imsynth: scene files, EXR/PNG/texture I/O and the command line (DESIGN §1, §7, §8).
//!
//! Data flows one way: a TOML scene file ([`scene`]) becomes a validated
//! `imsynth_kernel::scene::Scene`; a renderer (CPU reference or GPU) turns it into a
//! `Framebuffer`; [`exr_io`] and [`image_io`] write it, atomically ([`atomic`]). [`cli`] is the
//! `imsynth` binary; [`error`] holds the error types and exit codes.

pub mod animate;
pub mod atomic;
pub mod bench_scenes;
pub mod cli;
pub mod cli_deform;
pub mod cli_devices;
pub mod cli_diff;
pub mod cli_mesh;
pub mod cli_profile;
pub mod cli_reference;
pub mod cli_render;
pub mod diff;
pub mod error;
pub mod exr_io;
pub mod image_io;
pub mod obj;
pub mod obj_deform;
pub mod profile_report;
pub mod reference;
pub mod scene;
pub mod trace_json;
