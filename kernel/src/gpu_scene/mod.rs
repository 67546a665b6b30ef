//! The GPU scene both renderers read (DESIGN §3, §4): a [`crate::scene::Scene`] flattened into
//! world-space vertex arrays, per-triangle records, materials, lights, texels and the
//! per-image constants ([`layout::SceneParams`]). The z-buffer (CPU twin and GPU kernels) and
//! the ray tracer (CPU twin and GPU kernels) take one [`prepare::Prepared`] and the GPU uploads
//! it once (`imsynth_vk::scene::SceneBuffers`).

pub mod layout;
pub mod prepare;
