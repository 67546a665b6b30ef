//! SPIR-V of every compute shader, compiled from `shaders/` by `build.rs`.

macro_rules! spirv {
    ($(#[$doc:meta])* $name:ident, $file:literal) => {
        $(#[$doc])*
        pub const $name: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/", $file, ".spv"));
    };
}

spirv!(
    /// `shaders/zbuffer/vertex.comp`: object space to clip space.
    ZBUFFER_VERTEX,
    "zbuffer_vertex"
);

spirv!(
    /// `shaders/zbuffer/clip.comp`: frustum culling and homogeneous clipping.
    ZBUFFER_CLIP,
    "zbuffer_clip"
);

spirv!(
    /// `shaders/zbuffer/setup.comp`: fixed-point triangle setup.
    ZBUFFER_SETUP,
    "zbuffer_setup"
);

spirv!(
    /// `shaders/zbuffer/raster_small.comp`: one invocation per small triangle.
    ZBUFFER_RASTER_SMALL,
    "zbuffer_raster_small"
);

spirv!(
    /// `shaders/zbuffer/raster_tiles.comp`: 16x16 tiles for large triangles.
    ZBUFFER_RASTER_TILES,
    "zbuffer_raster_tiles"
);

spirv!(
    /// `shaders/zbuffer/resolve.comp`: shading and output.
    ZBUFFER_RESOLVE,
    "zbuffer_resolve"
);
