//! imsynth-kernel: the pure math of the imsynth image-synthesis pipeline.
//!
//! No Vulkan, no files, no threads. Conventions (see `DESIGN.md` §2): column vectors and
//! matrices acting on the left (`M * v`); the course writes row vectors (`P' = P * T`), so every
//! matrix here is the transpose of the course's. `T2 * T1` applies `T1` first. World space is
//! right-handed with y up; the camera looks down -z; clip space is Vulkan's (x right, y down,
//! depth in [0, 1]).

pub mod bvh;
pub mod clip;
pub mod curve;
pub mod deform;
pub mod dmc;
pub mod framebuffer;
pub mod gpu_scene;
pub mod image;
pub mod line_drawing;
pub mod memory;
pub mod mesh;
pub mod orbit;
pub mod place;
pub mod projection;
pub mod raytrace;
pub mod reference_frame;
pub mod scene;
pub mod shade;
pub mod surface;
pub mod terrain;
pub mod transform;
pub mod zbuffer;
