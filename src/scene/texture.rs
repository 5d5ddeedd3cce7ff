//! Textures: decoded images with their mip chains, samplers, and references from materials.
//!
//! Images are decoded and their mip chains built on import, so both renderers sample the very
//! same texels: the GPU uploads the levels, the reference reads them. An sRGB texture (base
//! color, emissive) holds encoded bytes and is decoded to linear before filtering, as Vulkan
//! does; a linear one (metallic-roughness) is read as it is.

use std::ops::{Deref, DerefMut};
use std::sync::Arc;

use glam::{Mat3, Vec2};

use super::mips;

/// How texture coordinates outside [0, 1] wrap (glTF's wrapS / wrapT).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// REPEAT (the default).
    #[default]
    Repeat,
    /// CLAMP_TO_EDGE.
    ClampToEdge,
    /// MIRRORED_REPEAT.
    MirroredRepeat,
}

/// Texel filtering.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    /// The nearest texel.
    Nearest,
    /// Bilinear between the four nearest texels (glTF's default where unstated).
    #[default]
    Linear,
}

/// How a texture is filtered and wrapped.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Sampler {
    /// Along u.
    pub wrap_s: Wrap,
    /// Along v.
    pub wrap_t: Wrap,
    /// When a texel covers more than a pixel.
    pub mag_filter: Filter,
    /// When a pixel covers more than a texel.
    pub min_filter: Filter,
    /// Between mip levels; `None` samples level 0 only.
    pub mipmap_filter: Option<Filter>,
}

/// A texture: RGBA8 levels, level 0 first, each half the size of the one before (at least 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// A name for messages.
    pub name: Option<String>,
    /// Level 0 width.
    pub width: u32,
    /// Level 0 height.
    pub height: u32,
    /// RGBA8 texels per level, rows top to bottom (glTF's UV origin is the top-left corner).
    pub levels: Levels,
    /// The bytes are sRGB-encoded (decode to linear before filtering).
    pub srgb: bool,
    /// How to sample it.
    pub sampler: Sampler,
}

/// A texture's levels (`Vec<Vec<u8>>` to read and to change), shared by the copies of a texture
/// until one of them changes: copy on write.
///
/// Why: a scene is copied whole where a use must not change the caller's (the reference's
/// prepared scene, each golden case of a file read once), and a scanned model's textures with
/// their mips are most of its bytes (about 107 MB for DamagedHelmet). Copying them was a fresh
/// page to fault in for every texel, per copy.
///
/// ```
/// use halfway::Levels;
///
/// let a = Levels::from(vec![vec![1u8, 2, 3, 4]]);
/// let mut b = a.clone(); // shares a's bytes
/// b[0][0] = 9; // b's own bytes from here on
/// assert_eq!((a[0][0], b[0][0]), (1, 9));
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Levels(Arc<Vec<Vec<u8>>>);

impl Deref for Levels {
    type Target = Vec<Vec<u8>>;

    fn deref(&self) -> &Vec<Vec<u8>> {
        &self.0
    }
}

impl DerefMut for Levels {
    /// The levels to change: this copy's own, copied first where other copies share them.
    fn deref_mut(&mut self) -> &mut Vec<Vec<u8>> {
        Arc::make_mut(&mut self.0)
    }
}

impl From<Vec<Vec<u8>>> for Levels {
    fn from(levels: Vec<Vec<u8>>) -> Self {
        Levels(Arc::new(levels))
    }
}

impl FromIterator<Vec<u8>> for Levels {
    fn from_iter<I: IntoIterator<Item = Vec<u8>>>(levels: I) -> Self {
        Levels::from(levels.into_iter().collect::<Vec<_>>())
    }
}

/// The size of mip level `level` of a `width × height` texture.
pub fn level_size(width: u32, height: u32, level: usize) -> (u32, u32) {
    ((width >> level).max(1), (height >> level).max(1))
}

impl Texture {
    /// A texture of one level.
    pub fn new(width: u32, height: u32, rgba8: Vec<u8>, srgb: bool, sampler: Sampler) -> Self {
        Texture { name: None, width, height, levels: Levels::from(vec![rgba8]), srgb, sampler }
    }

    /// Adds the full mip chain below level 0: each level the 2×2 box average of the one above,
    /// in linear light for sRGB data (averaged in f32 down the chain, then stored as the nearest
    /// byte).
    pub fn with_mips(mut self) -> Self {
        self.build_mips();
        self
    }

    /// [`Texture::with_mips`] in place.
    pub fn build_mips(&mut self) {
        self.levels.truncate(1);
        let below = mips::chain(self.width as usize, self.height as usize, &self.levels[0], self.srgb);
        self.levels.extend(below);
    }
}

/// A `w × h` RGBA8 image halved (2×2 box average, in linear light for sRGB data, as the mips
/// are made): the image's next mip level.
pub(crate) fn halve_rgba8(w: u32, h: u32, rgba8: &[u8], srgb: bool) -> Vec<u8> {
    mips::halve_rgba8(w as usize, h as usize, rgba8, srgb)
}

/// A material's use of a texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`crate::Scene::textures`].
    pub texture: usize,
    /// Which texture coordinates: 0 (TEXCOORD_0) or 1 (TEXCOORD_1).
    pub tex_coord: u32,
    /// KHR_texture_transform as a 3×3 matrix on (u, v, 1): `T · R · S`.
    pub transform: Mat3,
}

impl TextureRef {
    /// A plain reference to TEXCOORD_0, no transform.
    pub fn new(texture: usize) -> Self {
        TextureRef { texture, tex_coord: 0, transform: Mat3::IDENTITY }
    }
}

/// KHR_texture_transform's matrix on (u, v, 1): translation × rotation × scale, with the
/// rotation as the extension's own example requires (offset [0, 1], rotation π/2, scale 0.5
/// "utilizes only the lower left quadrant of the source image"), which is also what
/// glTF-Sample-Viewer, three.js, Babylon.js and Blender do. (The GLSL listing in the extension's
/// README has the transpose, KhronosGroup/glTF#1563; it is not followed.)
///
/// ```text
/// u' = cos r · sx u + sin r · sy v + ox        | sx cos r    sy sin r   ox |
/// v' = −sin r · sx u + cos r · sy v + oy       | −sx sin r   sy cos r   oy |
///                                              | 0           0          1  |
/// ```
pub fn texture_transform(offset: Vec2, rotation: f32, scale: Vec2) -> Mat3 {
    let (s, c) = rotation.sin_cos();
    Mat3::from_cols(
        glam::Vec3::new(scale.x * c, -scale.x * s, 0.0),
        glam::Vec3::new(scale.y * s, scale.y * c, 0.0),
        glam::Vec3::new(offset.x, offset.y, 1.0),
    )
}

impl TextureRef {
    /// The same reference through KHR_texture_transform's `offset`, `rotation` (radians) and
    /// `scale`: `uv' = T(offset) · R(−rotation) · S(scale) · uv`, the matrix the extension's
    /// own example builds.
    pub fn with_transform(mut self, offset: Vec2, rotation: f32, scale: Vec2) -> Self {
        self.transform = texture_transform(offset, rotation, scale);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copies_of_a_texture_share_its_texels_until_one_changes_them() {
        let t = Texture::new(2, 2, vec![7; 16], false, Sampler::default()).with_mips();
        let copy = t.clone();
        // The same bytes, not equal ones: a copy of a scene copies no texels.
        assert_eq!(copy.levels[0].as_ptr(), t.levels[0].as_ptr());
        assert_eq!(copy.levels[1].as_ptr(), t.levels[1].as_ptr());
        let mut changed = t.clone();
        changed.levels[1][0] = 0;
        // Changed, the copy has its own; the original and the other copy are as they were.
        assert_ne!(changed.levels[0].as_ptr(), t.levels[0].as_ptr());
        assert_eq!((t.levels[1][0], copy.levels[1][0], changed.levels[1][0]), (7, 7, 0));
        assert_ne!(changed, t);
        assert_eq!(copy, t);
    }

    #[test]
    fn mips_halve_down_to_one_texel_and_average_in_linear_light() {
        // A 4×2 sRGB texture of black and white columns: level 1 (2×1) averages to linear 0.5,
        // which encodes as sRGB 188, not 128.
        let row = [0, 0, 0, 255, 255, 255, 255, 255];
        let data: Vec<u8> = row.iter().chain(row.iter()).chain(row.iter()).chain(row.iter()).copied().collect();
        let t = Texture::new(4, 2, data, true, Sampler::default()).with_mips();
        assert_eq!(t.levels.len(), 3);
        assert_eq!(t.levels[1].len(), 2 * 4);
        assert_eq!(t.levels[2].len(), 4);
        assert_eq!(&t.levels[1][..4], &[188, 188, 188, 255]);
        assert_eq!(level_size(4, 2, 2), (1, 1));
    }

    /// The mip builder as it was first written, the plainest statement of the rule: a closure
    /// per channel, the sRGB decode per read, `round` per write. The fast one must match it
    /// byte for byte, so that both renderers see the texels they always saw.
    fn reference_mips(width: u32, height: u32, level0: &[u8], srgb: bool) -> Vec<Vec<u8>> {
        use crate::color::{srgb_decode_u8, srgb_encode_u8};
        fn halve(w: usize, h: usize, at: impl Fn(usize) -> f32) -> Vec<f32> {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let mut next = Vec::with_capacity(nw * nh * 4);
            for y in 0..nh {
                let (row0, row1) = (2 * y * w, (2 * y + 1).min(h - 1) * w);
                for x in 0..nw {
                    let (x0, x1) = (2 * x, (2 * x + 1).min(w - 1));
                    for c in 0..4 {
                        let texel = |row: usize, x: usize| at((row + x) * 4 + c);
                        next.push(0.25 * (texel(row0, x0) + texel(row0, x1) + texel(row1, x0) + texel(row1, x1)));
                    }
                }
            }
            next
        }
        let color = |i: usize| srgb && i % 4 < 3;
        let mut levels = vec![level0.to_vec()];
        let (mut w, mut h) = (width as usize, height as usize);
        let mut linear: Option<Vec<f32>> = None;
        while w > 1 || h > 1 {
            let next = match &linear {
                None => halve(w, h, |i| if color(i) { srgb_decode_u8(level0[i]) } else { level0[i] as f32 / 255.0 }),
                Some(above) => halve(w, h, |i| above[i]),
            };
            levels.push(
                next.iter()
                    .enumerate()
                    .map(|(i, &v)| if color(i) { srgb_encode_u8(v) } else { (v.clamp(0.0, 1.0) * 255.0).round() as u8 })
                    .collect(),
            );
            linear = Some(next);
            (w, h) = ((w / 2).max(1), (h / 2).max(1));
        }
        levels
    }

    /// Bytes from a fixed linear congruential sequence: every value occurs, no pattern the
    /// filter could hide a mistake in.
    fn noise(len: usize, seed: u64) -> Vec<u8> {
        let mut x = seed;
        (0..len)
            .map(|_| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (x >> 56) as u8
            })
            .collect()
    }

    #[test]
    fn the_fast_mips_are_the_reference_mips_byte_for_byte() {
        // Square, wide, tall, odd and one-texel sides (an odd side drops its last column or
        // row, a side of 1 pairs with itself), in sRGB and linear; noise, and the extremes.
        let sizes = [(1, 1), (2, 2), (1, 7), (9, 1), (5, 3), (37, 19), (64, 64), (256, 8), (3, 130), (129, 127)];
        for (i, &(w, h)) in sizes.iter().enumerate() {
            for srgb in [true, false] {
                for data in [noise(w as usize * h as usize * 4, i as u64 + 1), vec![255; w as usize * h as usize * 4]] {
                    let expected = reference_mips(w, h, &data, srgb);
                    let t = Texture::new(w, h, data.clone(), srgb, Sampler::default()).with_mips();
                    assert_eq!(t.levels.len(), expected.len(), "{w}x{h} srgb {srgb}");
                    for (l, (got, want)) in t.levels.iter().zip(&expected).enumerate() {
                        assert!(got == want, "{w}x{h} srgb {srgb}: level {l} differs");
                    }
                    if let Some(level1) = expected.get(1) {
                        assert!(
                            &halve_rgba8(w, h, &data, srgb) == level1,
                            "{w}x{h} srgb {srgb}: the downscale differs"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_transform_maps_like_the_extensions_own_example() {
        // Offset (0.5, 0), no rotation, scale 2: (0.25, 0.25) → (1.0, 0.5).
        let m = texture_transform(Vec2::new(0.5, 0.0), 0.0, Vec2::splat(2.0));
        assert!((m.transform_point2(Vec2::splat(0.25)) - Vec2::new(1.0, 0.5)).length() < 1e-6);
        // The extension's example: offset [0, 1], rotation π/2, scale [0.5, 0.5] uses only the
        // lower-left quadrant (u in [0, 0.5], v in [0.5, 1], v down): the corners of the unit
        // square land on (0, 1), (0, 0.5), (0.5, 1), (0.5, 0.5).
        let m = texture_transform(Vec2::new(0.0, 1.0), std::f32::consts::FRAC_PI_2, Vec2::splat(0.5));
        for (uv, expected) in [
            (Vec2::new(0.0, 0.0), Vec2::new(0.0, 1.0)),
            (Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.5)),
            (Vec2::new(0.0, 1.0), Vec2::new(0.5, 1.0)),
            (Vec2::new(1.0, 1.0), Vec2::new(0.5, 0.5)),
        ] {
            assert!((m.transform_point2(uv) - expected).length() < 1e-6, "{uv} → {}", m.transform_point2(uv));
        }
    }
}
