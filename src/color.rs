//! Color encoding: the sRGB transfer function, its 8-bit tables, and quantization to bytes.
//!
//! Shared by the scene (mip chains of sRGB textures), both renderers and the frame's encoders;
//! it is not part of the shading equation (which is evaluated in linear RGB) and has no WGSL
//! twin: on the GPU, `*Srgb` texture formats do this work.

/// The sRGB transfer function (IEC 61966-2-1), linear [0, 1] to encoded [0, 1].
pub fn srgb_encode(linear: f32) -> f32 {
    let x = linear.clamp(0.0, 1.0);
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * x.powf(1.0 / 2.4) - 0.055 }
}

/// [`srgb_decode`] of every 8-bit value, made once.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| srgb_decode(i as f32 / 255.0)))
}

/// [`srgb_decode`] of an 8-bit value, from a table.
pub fn srgb_decode_u8(byte: u8) -> f32 {
    srgb_table()[byte as usize]
}

/// Buckets of [`srgb_encode_u8`]'s index: for each of `ENCODE_BUCKETS` equal steps of [0, 1),
/// the last byte that decodes at or below the step's start.
const ENCODE_BUCKETS: usize = 4096;

fn srgb_encode_index() -> &'static [u8; ENCODE_BUCKETS] {
    static INDEX: std::sync::OnceLock<[u8; ENCODE_BUCKETS]> = std::sync::OnceLock::new();
    INDEX.get_or_init(|| {
        let table = srgb_table();
        std::array::from_fn(|k| {
            let start = k as f32 / ENCODE_BUCKETS as f32;
            (table.partition_point(|&v| v <= start) - 1) as u8
        })
    })
}

/// The sRGB byte whose decoded value is nearest to `linear` (ties to the lower byte): a bucket
/// index gives a byte at or below, and a step or two up the decode table finds it; no `powf`.
pub fn srgb_encode_u8(linear: f32) -> u8 {
    let table = srgb_table();
    let x = linear.clamp(0.0, 1.0);
    let bucket = ((x * ENCODE_BUCKETS as f32) as usize).min(ENCODE_BUCKETS - 1);
    // lo: the last byte that decodes at or below x.
    let mut lo = srgb_encode_index()[bucket] as usize;
    while lo < 255 && table[lo + 1] <= x {
        lo += 1;
    }
    let hi = (lo + 1).min(255);
    let nearest = if (table[hi] - x).abs() < (x - table[lo]).abs() { hi } else { lo };
    nearest as u8
}

/// The inverse of [`srgb_encode`].
pub fn srgb_decode(encoded: f32) -> f32 {
    let x = encoded.clamp(0.0, 1.0);
    if x <= 0.040_45 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) }
}

/// `clamp(v, 0, 1)` to the nearest byte, as unorm conversion does.
pub fn quantize(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips() {
        for i in 0..=255 {
            let e = i as f32 / 255.0;
            assert!((srgb_encode(srgb_decode(e)) - e).abs() < 1e-5);
            assert_eq!(srgb_encode_u8(srgb_decode_u8(i as u8)), i as u8);
        }
        // Between two bytes' decoded values, the nearer byte.
        let mid = 0.25 * srgb_decode_u8(100) + 0.75 * srgb_decode_u8(101);
        assert_eq!(srgb_encode_u8(mid), 101);
        assert_eq!((srgb_encode_u8(-1.0), srgb_encode_u8(2.0)), (0, 255));
    }

    #[test]
    fn the_bucketed_srgb_encoder_is_the_nearest_byte_everywhere() {
        // Against a plain search of the whole table, on a fine grid and at every midpoint
        // between neighboring decoded values (and one step of f32 either side of it).
        let table = srgb_table();
        let nearest = |x: f32| {
            let x = x.clamp(0.0, 1.0);
            let mut best = 0;
            for b in 1..256 {
                if (table[b] - x).abs() < (table[best] - x).abs() {
                    best = b;
                }
            }
            best as u8
        };
        let mut xs: Vec<f32> = (0..=200_000).map(|i| i as f32 / 200_000.0).collect();
        for b in 0..255 {
            let mid = 0.5 * (table[b] + table[b + 1]);
            xs.extend([mid, mid.next_down(), mid.next_up(), table[b], table[b + 1]]);
        }
        for x in xs {
            assert_eq!(srgb_encode_u8(x), nearest(x), "x = {x}");
        }
    }
}
