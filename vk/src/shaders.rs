//! SPIR-V of the z-buffer's compute shaders, compiled from `shaders/zbuffer/` by `build.rs`.

/// `shaders/zbuffer/vertex.comp`: object space to clip space.
pub const ZBUFFER_VERTEX: &[u8] = spirv!("zbuffer_vertex");
/// `shaders/zbuffer/clip.comp`: frustum culling and setup; lists the triangles that need
/// clipping.
pub const ZBUFFER_CLIP: &[u8] = spirv!("zbuffer_clip");
/// `shaders/zbuffer/clip_slow.comp`: homogeneous clipping and setup of the listed triangles.
pub const ZBUFFER_CLIP_SLOW: &[u8] = spirv!("zbuffer_clip_slow");
/// `shaders/zbuffer/dispatch_args.comp`: indirect workgroup counts from a counter.
pub const ZBUFFER_DISPATCH_ARGS: &[u8] = spirv!("zbuffer_dispatch_args");
/// `shaders/zbuffer/raster_small.comp`: one invocation per small triangle.
pub const ZBUFFER_RASTER_SMALL: &[u8] = spirv!("zbuffer_raster_small");
/// `shaders/zbuffer/raster_tiles.comp`: 32x32 tiles for large triangles.
pub const ZBUFFER_RASTER_TILES: &[u8] = spirv!("zbuffer_raster_tiles");
/// `shaders/zbuffer/resolve.comp`: shading and output.
pub const ZBUFFER_RESOLVE: &[u8] = spirv!("zbuffer_resolve");
/// `shaders/test/layout.comp`: writes every field of the shared structs (layout drift test).
pub const TEST_LAYOUT: &[u8] = spirv!("test_layout");
/// `shaders/test/spin.comp`: a deliberately long dispatch (timeout tests).
pub const TEST_SPIN: &[u8] = spirv!("test_spin");
