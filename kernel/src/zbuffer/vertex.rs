//! Vertex stage (DESIGN §3.1), the CPU twin of `shaders/zbuffer/vertex.comp`: object-space
//! positions to clip space with the same f32 operations in the same order as the shader.

pub use crate::gpu_scene::layout::Mat4Columns;

/// `M * p` summed column by column, left to right, without fused multiply-add:
/// `((c0 * x + c1 * y) + c2 * z) + c3 * w` (mirrors `mat_mul` in `shaders/common/transform.glsl`).
#[must_use]
pub fn mat_mul(m: &Mat4Columns, p: [f32; 4]) -> [f32; 4] {
    let mut r = [0.0_f32; 4];
    for (k, rk) in r.iter_mut().enumerate() {
        let mut acc = m[0][k] * p[0];
        acc += m[1][k] * p[1];
        acc += m[2][k] * p[2];
        acc += m[3][k] * p[3];
        *rk = acc;
    }
    r
}

/// Transforms packed `xyz` positions (three floats per vertex) to clip space with `mvp`.
#[must_use]
pub fn transform_vertices(mvp: &Mat4Columns, positions: &[f32]) -> Vec<[f32; 4]> {
    positions
        .chunks_exact(3)
        .map(|p| mat_mul(mvp, [p[0], p[1], p[2], 1.0]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_keeps_points_and_sets_w_to_one() {
        let id = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        assert_eq!(
            transform_vertices(&id, &[1.5, -2.0, 3.25]),
            vec![[1.5, -2.0, 3.25, 1.0]]
        );
    }

    #[test]
    fn translation_column_is_added() {
        let t = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [10.0, 20.0, 30.0, 1.0],
        ];
        assert_eq!(mat_mul(&t, [1.0, 2.0, 3.0, 1.0]), [11.0, 22.0, 33.0, 1.0]);
        assert_eq!(mat_mul(&t, [1.0, 2.0, 3.0, 0.0]), [1.0, 2.0, 3.0, 0.0]);
    }
}
