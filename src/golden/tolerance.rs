//! What two frames must satisfy: one type for every metric of [`compare`](super::compare).
//!
//! The per-pixel figures (threshold, the rasterization-aware neighborhood, depth, mean, a budget
//! of failing pixels) are always judged; PSNR and FLIP only where a limit is set; masks hide
//! regions from all of them. One type rather than a per-pixel core wrapped in a wider one: a
//! preset, a manifest entry and the command line's options all state the same figures.

/// A rectangle of pixels to ignore: x in [x0, x1), y in [y0, y1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl Mask {
    pub(super) fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }
}

/// How many pixels may fail (color or depth, each counted against it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    /// A fraction of the frame's pixels, 0 to 1 (rounded down to whole pixels).
    Fraction(f64),
    /// A number of pixels, whatever the frame's size.
    Pixels(usize),
}

impl Budget {
    /// The failing pixels allowed in a frame of `pixels` pixels.
    pub fn pixels(self, pixels: usize) -> usize {
        match self {
            Budget::Fraction(f) => (f * pixels as f64).floor() as usize,
            Budget::Pixels(n) => n,
        }
    }
}

/// FLIP limits: on its mean, and/or on one percentile of its error map (values in [0, 1]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlipTolerance {
    /// The largest mean FLIP error allowed.
    pub mean: Option<f32>,
    /// (p, v): the p-th quantile (p in [0, 1]) of the error map must be at most v.
    pub percentile: Option<(f32, f32)>,
    /// The viewing condition, in pixels per degree of visual angle (FLIP's default: 67, a 0.7 m
    /// wide 4K monitor seen from 0.7 m).
    pub pixels_per_degree: f32,
}

impl Default for FlipTolerance {
    fn default() -> Self {
        FlipTolerance { mean: None, percentile: None, pixels_per_degree: nv_flip::DEFAULT_PIXELS_PER_DEGREE }
    }
}

/// How close two frames must be; every metric that is set must pass. Thresholds are in the
/// frames' own units: levels (0 to 255) of the stored bytes for 8-bit frames, linear values for
/// float frames.
#[derive(Clone, Debug, PartialEq)]
pub struct Tolerance {
    /// The largest difference allowed in any channel (RGBA) of a pixel...
    pub threshold: f32,
    /// ...plus this fraction of the larger of the two values (for float frames, whose values
    /// can be far above 1; 0 for 8-bit frames).
    pub relative: f32,
    /// How far (in pixels) an edge pixel may look for a match in the other image; 0 compares
    /// exact positions only.
    pub neighborhood: u32,
    /// A pixel is on an edge when, in the expected image, some channel differs by more than this
    /// between it and a pixel of its neighborhood. (Only the expected image: an error must not
    /// make its own excuse.)
    pub edge_contrast: f32,
    /// The largest depth difference allowed, where both frames have depth and both drew the
    /// pixel (where only one did, the color comparison judges the coverage).
    pub depth: f32,
    /// The largest mean per-pixel error allowed (infinite: no limit): where the threshold is
    /// wide, the mean still catches an error that is small but everywhere.
    pub mean: f32,
    /// The pixels that may fail. A budget for isolated disagreements that no local rule can tell
    /// from errors, such as which of two triangles owns a sample lying on their shared edge when
    /// the two renderers' vertex arithmetic differs in the last bit.
    pub budget: Budget,
    /// The lowest PSNR allowed, in dB (over RGB, 8-bit levels or float values clamped to
    /// [0, 1]); `None`: no limit (the report gives the figure anyway).
    pub psnr: Option<f64>,
    /// FLIP limits; `None`: FLIP is not computed.
    pub flip: Option<FlipTolerance>,
    /// Regions every metric ignores: there the actual frame is taken to equal the expected one.
    pub masks: Vec<Mask>,
}

impl Tolerance {
    /// The widest neighborhood allowed, in pixels. A rasterizer's edge lands within a pixel of
    /// another's; a few pixels cover any blur or resampling a user may compare, while each pixel
    /// that fails costs (2r + 1)² lookups, so a radius in the millions would never return.
    pub const MAX_NEIGHBORHOOD: u32 = 16;

    /// Exact equality: no threshold, no neighborhood, no budget, no PSNR or FLIP limit, no mask.
    pub const EXACT: Tolerance = Tolerance {
        threshold: 0.0,
        relative: 0.0,
        neighborhood: 0,
        edge_contrast: 0.0,
        depth: 0.0,
        mean: 0.0,
        budget: Budget::Fraction(0.0),
        psnr: None,
        flip: None,
        masks: Vec::new(),
    };
}
