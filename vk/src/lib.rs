//! imsynth-vk: a thin, explicit `ash` layer (context, memory, pipelines, timing) and the GPU
//! compute kernels of imsynth. Every kernel has a CPU twin in `imsynth-kernel`.
//!
//! The environment variables it reads (`IMSYNTH_DEVICE`, `IMSYNTH_VALIDATION`,
//! `IMSYNTH_TIMEOUT_S`) are described once, in `docs/cli.md` ("Environment").

/// The SPIR-V bytes of a shader compiled by `build.rs`: `spirv!("zbuffer_vertex")` is
/// `shaders/zbuffer/vertex.comp`.
macro_rules! spirv {
    ($file:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $file, ".spv"))
    };
}

pub mod batch;
pub mod buffer;
pub mod context;
pub mod debug;
pub mod deform;
pub mod driver_raster;
pub mod error;
pub mod image;
pub mod output;
pub mod pipeline;
pub mod place;
pub mod present;
pub mod profile;
pub mod raytrace;
pub mod scene;
pub mod shaders;
pub mod zbuffer;

pub use batch::{Batch, DispatchTime};
pub use buffer::{Buffer, MemoryLocation};
pub use context::{list_devices, Context, ContextOptions, DeviceInfo, Validation};
pub use error::{Result, VkError};
pub use pipeline::ComputePipeline;
pub use scene::SceneBuffers;
