//! Comparing rendered frames: the rasterization-aware comparison the verification suite uses,
//! and the start of the golden-image harness. `golden` knows frames, not renderers.

mod compare;

pub use compare::{CompareError, Report, Tolerance, compare};

/// The GPU renderer against the CPU reference, 8-bit frames (levels of the stored bytes).
///
/// - 1 level: both evaluate the same f32 equation, but in other orders, with lavapipe's `pow`
///   (exp2 of log2) against Rust's `powf`, and with the GPU's sRGB encoding against the exact
///   function; a value within a hair of a rounding boundary lands on either side. Observed: at
///   most 1 level over the verification matrix and every Khronos sample.
/// - Neighbourhood 1 where the expected frame has an edge (contrast above 16 levels): which pixel
///   a silhouette or a spot's hard cutoff lands on depends on the last bits of arithmetic.
/// - Depth 1e-5 (reversed Z, in [0, 1]), where both drew the pixel: screen-space interpolation of
///   z over grazing triangles; observed at most 6.2e-6, but for one sample of 1.7e-5 at a grazing
///   edge of Suzanne (within the budget).
/// - A budget of 1 pixel in 10,000 for samples that lie exactly on an edge shared by two
///   triangles with different normals: which triangle owns them turns on the last bit of the
///   vertex transform, which differs between lavapipe's shader code and Rust's.
pub const GPU_VS_REFERENCE_8BIT: Tolerance =
    Tolerance { threshold: 1.0, relative: 0.0, neighbourhood: 1, edge_contrast: 16.0, depth: 1e-5, budget: 1e-4 };

/// The GPU renderer against the CPU reference, float frames (linear values, unclamped).
///
/// 1e-4 plus 2e-4 of the value: the f32 evaluation differs in order and in `pow`; the error grows
/// with the value (lights of intensity 180 in LightsPunctualLamp give values in the hundreds) and
/// with n_s (observed: 1.2e-4 at an n_s = 32 highlight of value 1). Edges, depth and budget as
/// for [`GPU_VS_REFERENCE_8BIT`], with an edge contrast of 1/16.
pub const GPU_VS_REFERENCE_FLOAT: Tolerance = Tolerance {
    threshold: 1e-4,
    relative: 2e-4,
    neighbourhood: 1,
    edge_contrast: 1.0 / 16.0,
    depth: 1e-5,
    budget: 1e-4,
};

/// The tolerance of the verification suite for frames of `format`.
pub fn gpu_vs_reference(format: crate::ColorFormat) -> Tolerance {
    match format {
        crate::ColorFormat::LinearF32 => GPU_VS_REFERENCE_FLOAT,
        _ => GPU_VS_REFERENCE_8BIT,
    }
}
