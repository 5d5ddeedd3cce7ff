//! The rendered frame: color (and optionally depth), whichever renderer made it.
//!
//! Pixels are laid out as the crate's [conventions](crate#conventions) say, four channels each
//! (RGBA). Color is in one of three formats ([`ColorFormat`]); depth is the value the depth test
//! compared (0 where nothing was drawn).

pub(crate) mod exr;
mod png;

pub use exr::write_exr;
pub use png::write_png;

use crate::color::{quantize, srgb_decode, srgb_encode};

/// How color is stored in a [`Frame`] (and in the render target that produced it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// 8 bits per channel, `clamp(I, 0, 1)` sRGB-encoded (the default; the GPU encodes).
    #[default]
    Srgb8,
    /// 8 bits per channel, `clamp(I, 0, 1)` stored without encoding.
    Linear8,
    /// 32-bit float per channel, `I` unclamped (HDR).
    LinearF32,
}

/// The color samples of a frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Color {
    /// [`ColorFormat::Srgb8`] bytes, RGBA.
    Srgb8(Vec<u8>),
    /// [`ColorFormat::Linear8`] bytes, RGBA.
    Linear8(Vec<u8>),
    /// [`ColorFormat::LinearF32`] floats, RGBA.
    LinearF32(Vec<f32>),
}

impl Color {
    /// The format of these samples.
    pub fn format(&self) -> ColorFormat {
        match self {
            Color::Srgb8(_) => ColorFormat::Srgb8,
            Color::Linear8(_) => ColorFormat::Linear8,
            Color::LinearF32(_) => ColorFormat::LinearF32,
        }
    }
}

/// A rendered image.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA color, `width × height` pixels.
    pub color: Color,
    /// Reversed-Z depth, `width × height` values, when the view asked for it.
    pub depth: Option<Vec<f32>>,
}

impl Frame {
    fn index(&self, x: u32, y: u32) -> usize {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{}", self.width, self.height);
        (y as usize * self.width as usize + x as usize) * 4
    }

    /// The stored RGBA bytes of pixel (x, y) of an 8-bit frame; `None` for a float frame.
    ///
    /// # Panics
    ///
    /// If (x, y) is outside the frame (`x >= width` or `y >= height`).
    pub fn rgba8(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        let i = self.index(x, y);
        match &self.color {
            Color::Srgb8(d) | Color::Linear8(d) => Some([d[i], d[i + 1], d[i + 2], d[i + 3]]),
            Color::LinearF32(_) => None,
        }
    }

    /// Pixel (x, y) as linear RGBA: exact for float frames, decoded for 8-bit ones.
    ///
    /// # Panics
    ///
    /// If (x, y) is outside the frame (`x >= width` or `y >= height`).
    pub fn linear(&self, x: u32, y: u32) -> [f32; 4] {
        let i = self.index(x, y);
        match &self.color {
            Color::LinearF32(d) => [d[i], d[i + 1], d[i + 2], d[i + 3]],
            Color::Linear8(d) => std::array::from_fn(|c| d[i + c] as f32 / 255.0),
            Color::Srgb8(d) => std::array::from_fn(|c| {
                let v = d[i + c] as f32 / 255.0;
                if c == 3 { v } else { srgb_decode(v) }
            }),
        }
    }

    /// The depth at pixel (x, y), if the frame has depth.
    ///
    /// # Panics
    ///
    /// If (x, y) is outside the frame (`x >= width` or `y >= height`).
    pub fn depth_at(&self, x: u32, y: u32) -> Option<f32> {
        let i = self.index(x, y) / 4;
        self.depth.as_ref().map(|d| d[i])
    }

    /// The color as 8-bit RGBA bytes in `format` (`Srgb8` or `Linear8`): stored bytes are
    /// returned as they are; a float frame is clamped to [0, 1] and encoded with the exact sRGB
    /// function (or not encoded, for `Linear8`).
    pub fn to_rgba8(&self, format: ColorFormat) -> Vec<u8> {
        match (&self.color, format) {
            (Color::Srgb8(d), ColorFormat::Srgb8) | (Color::Linear8(d), ColorFormat::Linear8) => d.clone(),
            _ => (0..self.height)
                .flat_map(|y| (0..self.width).map(move |x| (x, y)))
                .flat_map(|(x, y)| {
                    let p = self.linear(x, y);
                    std::array::from_fn::<u8, 4, _>(|c| match (c, format) {
                        (3, _) | (_, ColorFormat::Linear8 | ColorFormat::LinearF32) => quantize(p[c]),
                        (_, ColorFormat::Srgb8) => quantize(srgb_encode(p[c])),
                    })
                })
                .collect(),
        }
    }
}
