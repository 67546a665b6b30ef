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
