//! Texture sampling as Vulkan specifies it, for the reference.
//!
//! Level of detail from the screen-space derivatives of the texture coordinates:
//! ρ = max(|∂(u·w, v·h)/∂x|, |∂(u·w, v·h)/∂y|), λ = log2 ρ; λ ≤ 0 magnifies (the mag filter at
//! level 0), else minifies (the min filter, at the level the mipmap filter picks: nearest
//! d = ⌈λ + ½⌉ − 1, or linear between ⌊λ⌋ and ⌊λ⌋ + 1). Nearest takes the texel ⌊u·w⌋; linear
//! weighs the four around u·w − ½. Wrapping applies to integer texel coordinates. sRGB texels are
//! decoded to linear before any filtering.

use glam::{Vec2, Vec4};

use crate::scene::{Filter, Texture, Wrap, level_size};

fn wrap(i: i64, size: i64, mode: Wrap) -> i64 {
    match mode {
        Wrap::Repeat => i.rem_euclid(size),
        Wrap::ClampToEdge => i.clamp(0, size - 1),
        Wrap::MirroredRepeat => {
            let t = i.rem_euclid(2 * size);
            if t < size { t } else { 2 * size - 1 - t }
        }
    }
}

fn texel(t: &Texture, level: usize, x: i64, y: i64) -> Vec4 {
    let (w, h) = level_size(t.width, t.height, level);
    let x = wrap(x, w as i64, t.sampler.wrap_s) as usize;
    let y = wrap(y, h as i64, t.sampler.wrap_t) as usize;
    let i = (y * w as usize + x) * 4;
    let d = &t.levels[level][i..i + 4];
    if t.srgb {
        let decode = crate::color::srgb_decode_u8;
        Vec4::new(decode(d[0]), decode(d[1]), decode(d[2]), d[3] as f32 / 255.0)
    } else {
        Vec4::new(d[0] as f32, d[1] as f32, d[2] as f32, d[3] as f32) / 255.0
    }
}

fn filtered(t: &Texture, level: usize, uv: Vec2, filter: Filter) -> Vec4 {
    let (w, h) = level_size(t.width, t.height, level);
    let (u, v) = (uv.x * w as f32, uv.y * h as f32);
    match filter {
        Filter::Nearest => texel(t, level, u.floor() as i64, v.floor() as i64),
        Filter::Linear => {
            let (u, v) = (u - 0.5, v - 0.5);
            let (i, j) = (u.floor(), v.floor());
            let (a, b) = (u - i, v - j);
            let (i, j) = (i as i64, j as i64);
            let top = texel(t, level, i, j).lerp(texel(t, level, i + 1, j), a);
            let bottom = texel(t, level, i, j + 1).lerp(texel(t, level, i + 1, j + 1), a);
            top.lerp(bottom, b)
        }
    }
}

/// Samples `t` at `uv` with the screen derivatives `ddx`, `ddy` of `uv`; linear RGBA.
pub fn sample(t: &Texture, uv: Vec2, ddx: Vec2, ddy: Vec2) -> Vec4 {
    // Coordinates beyond any sane range (a degenerate derivative, a huge transform) would only
    // overflow the texel arithmetic; they sample as 0.
    if !(uv.is_finite() && uv.abs().max_element() < 1e9) {
        return texel(t, 0, 0, 0);
    }
    let size = Vec2::new(t.width as f32, t.height as f32);
    let rho = (ddx * size).length().max((ddy * size).length());
    let lambda = rho.log2();
    let s = &t.sampler;
    if lambda.is_nan() || lambda <= 0.0 {
        return filtered(t, 0, uv, s.mag_filter);
    }
    let last = (t.levels.len() - 1) as f32;
    match s.mipmap_filter {
        None => filtered(t, 0, uv, s.min_filter),
        Some(Filter::Nearest) => {
            let d = ((lambda.min(last) + 0.5).ceil() - 1.0).clamp(0.0, last);
            filtered(t, d as usize, uv, s.min_filter)
        }
        Some(Filter::Linear) => {
            let d = lambda.min(last);
            let lo = d.floor();
            let hi = (lo + 1.0).min(last);
            let a = filtered(t, lo as usize, uv, s.min_filter);
            let b = filtered(t, hi as usize, uv, s.min_filter);
            a.lerp(b, d - lo)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Sampler;

    fn checker(filter: Filter, wrap_mode: Wrap) -> Texture {
        // 2×2 linear texture: black, white / white, black.
        let data = vec![0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255];
        let s = Sampler {
            wrap_s: wrap_mode,
            wrap_t: wrap_mode,
            mag_filter: filter,
            min_filter: filter,
            mipmap_filter: None,
        };
        Texture::new(2, 2, data, false, s)
    }

    #[test]
    fn nearest_and_linear_between_texel_centers() {
        let t = checker(Filter::Nearest, Wrap::Repeat);
        let zero = Vec2::ZERO;
        assert_eq!(sample(&t, Vec2::new(0.25, 0.25), zero, zero).x, 0.0);
        assert_eq!(sample(&t, Vec2::new(0.75, 0.25), zero, zero).x, 1.0);
        let t = checker(Filter::Linear, Wrap::ClampToEdge);
        // Halfway between the centers of texels 0 and 1 of the top row: 0.5.
        assert!((sample(&t, Vec2::new(0.5, 0.25), zero, zero).x - 0.5).abs() < 1e-6);
        // A texel center is exact.
        assert_eq!(sample(&t, Vec2::new(0.25, 0.75), zero, zero).x, 1.0);
    }

    #[test]
    fn wrap_modes_on_integer_coordinates() {
        assert_eq!(wrap(-1, 4, Wrap::Repeat), 3);
        assert_eq!(wrap(5, 4, Wrap::ClampToEdge), 3);
        assert_eq!(wrap(4, 4, Wrap::MirroredRepeat), 3);
        assert_eq!(wrap(-1, 4, Wrap::MirroredRepeat), 0);
        assert_eq!(wrap(9, 4, Wrap::MirroredRepeat), 1);
    }

    #[test]
    fn minification_picks_the_mip_level() {
        // An 8×8 white texture whose level 1 is made black by hand: at ρ = 2 (λ = 1) nearest
        // mipmapping reads level 1.
        let s = Sampler { mipmap_filter: Some(Filter::Nearest), ..Sampler::default() };
        let mut t = Texture::new(8, 8, vec![255; 8 * 8 * 4], false, s).with_mips();
        t.levels[1].iter_mut().for_each(|b| *b = 0);
        let d = Vec2::new(2.0 / 8.0, 0.0);
        assert_eq!(sample(&t, Vec2::splat(0.5), d, d.perp()).x, 0.0);
        assert_eq!(sample(&t, Vec2::splat(0.5), d * 0.5, d.perp() * 0.5).x, 1.0);
    }
}
