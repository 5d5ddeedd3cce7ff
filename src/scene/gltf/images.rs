//! glTF images and textures: decoded (PNG, JPEG, or KTX2 through `ktx2.rs`), from a bufferView,
//! a `data:` URI or a file beside the glTF, with limits on their size, then turned into
//! [`Texture`]s with their sampler and, where the sampler filters between mip levels, their mip
//! chain.

use std::io::Cursor;
use std::path::Path;

use crate::scene::{Filter, Sampler, Texture, Wrap, halve_rgba8};

use super::{ktx2, source};

/// The largest image side accepted at all (the GPU limit on most adapters).
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// A decoded image: width, height, RGBA8 rows top to bottom.
pub struct Decoded {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

/// An image's encoded bytes, with its size as its header states it (read without decoding).
pub struct Encoded<'b> {
    /// `image N "name"`, for messages.
    pub what: String,
    pub bytes: std::borrow::Cow<'b, [u8]>,
    pub width: u32,
    pub height: u32,
}

impl Encoded<'_> {
    /// The bytes its RGBA8 pixels take once decoded.
    pub fn decoded_bytes(&self) -> u64 {
        self.width as u64 * self.height as u64 * 4
    }
}

/// Reads one image's bytes (from a bufferView, a `data:` URI or a file beside the glTF) and its
/// header: PNG, JPEG or KTX2, and its size. Nothing is decoded yet, so a decompression bomb is seen for
/// what it is before it takes any memory.
pub fn read<'b>(
    image: &gltf::Image,
    buffers: &'b [Vec<u8>],
    folder: &Path,
    allow_outside: bool,
) -> Result<Encoded<'b>, String> {
    let what = match image.name() {
        Some(n) => format!("image {} \"{n}\"", image.index()),
        None => format!("image {}", image.index()),
    };
    let bytes: std::borrow::Cow<[u8]> = match image.source() {
        gltf::image::Source::View { view, .. } => {
            let data = &buffers[view.buffer().index()];
            let end = view.offset().checked_add(view.length()).filter(|&e| e <= data.len());
            let end = end.ok_or_else(|| format!("{what}: bufferView {} reaches past its buffer", view.index()))?;
            data[view.offset()..end].into()
        }
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            source::data_uri(uri).map_err(|e| format!("{what}: {e}"))?.into()
        }
        gltf::image::Source::Uri { uri, .. } => {
            let path = source::resolve(folder, uri, allow_outside).map_err(|e| format!("{what}: {e}"))?;
            std::fs::read(&path).map_err(|e| format!("{what}: cannot read '{}': {e}", path.display()))?.into()
        }
    };
    let (width, height) = if ktx2::is_ktx2(&bytes) {
        let header = ktx2::header(&bytes).map_err(|e| format!("{what}: its KTX2 stream {e}"))?;
        (header.width, header.height)
    } else {
        let reader = reader(&what, &bytes)?;
        reader.into_dimensions().map_err(|e| format!("{what} cannot be read: {e}"))?
    };
    if width == 0 || height == 0 || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(format!("{what} is {width}x{height}; images must be 1 to {MAX_IMAGE_SIDE} pixels per side"));
    }
    Ok(Encoded { what, bytes, width, height })
}

fn reader<'a>(what: &str, bytes: &'a [u8]) -> Result<image::ImageReader<Cursor<&'a [u8]>>, String> {
    let reader =
        image::ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| format!("{what}: {e}"))?;
    // WebP is EXT_texture_webp's; an image of it elsewhere is read all the same.
    if !matches!(reader.format(), Some(image::ImageFormat::Png | image::ImageFormat::Jpeg | image::ImageFormat::WebP)) {
        return Err(format!(
            "{what} is neither PNG nor JPEG (the formats glTF 2.0 core allows) nor WebP (EXT_texture_webp's) nor KTX2 (KHR_texture_basisu's)"
        ));
    }
    Ok(reader)
}

/// Decodes an image whose header [`read`] checked.
pub fn decode(encoded: &Encoded) -> Result<Decoded, String> {
    let what = &encoded.what;
    if ktx2::is_ktx2(&encoded.bytes) {
        let (width, height, rgba8) =
            ktx2::decode(&encoded.bytes).map_err(|e| format!("{what}: its KTX2 stream {e}"))?;
        return Ok(Decoded { width, height, rgba8 });
    }
    let mut reader = reader(what, &encoded.bytes)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    // The header's size, with room for the decoder's own buffers, and no more.
    limits.max_alloc = Some(2 * encoded.decoded_bytes() + (1 << 20));
    reader.limits(limits);
    let decoded = reader.decode().map_err(|e| format!("{what} cannot be decoded: {e}"))?;
    let rgba = decoded.into_rgba8();
    if (rgba.width(), rgba.height()) != (encoded.width, encoded.height) {
        return Err(format!("{what} decodes to another size than its header states"));
    }
    Ok(Decoded { width: rgba.width(), height: rgba.height(), rgba8: rgba.into_raw() })
}

/// glTF's sampler, with halfway's defaults where it says nothing: linear filtering and
/// trilinear minification.
pub fn sampler(s: &gltf::texture::Sampler) -> Sampler {
    use gltf::texture::{MagFilter, MinFilter, WrappingMode};
    let wrap = |w: WrappingMode| match w {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
    };
    let mag_filter = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        Some(MagFilter::Linear) | None => Filter::Linear,
    };
    let (min_filter, mipmap_filter) = match s.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) | None => (Filter::Linear, Some(Filter::Linear)),
    };
    Sampler { wrap_s: wrap(s.wrap_s()), wrap_t: wrap(s.wrap_t()), mag_filter, min_filter, mipmap_filter }
}

/// A texture from a decoded image, in `srgb` or linear, halved until neither side exceeds
/// `max_side` (without a full-size copy); its mips come later ([`add_mips`]).
pub fn texture(name: Option<&str>, image: &Decoded, srgb: bool, sampler: Sampler, max_side: u32) -> Texture {
    let (mut w, mut h) = (image.width, image.height);
    let mut level = std::borrow::Cow::Borrowed(&image.rgba8[..]);
    while w > max_side.max(1) || h > max_side.max(1) {
        level = halve_rgba8(w, h, &level, srgb).into();
        (w, h) = ((w / 2).max(1), (h / 2).max(1));
    }
    let mut t = Texture::new(w, h, level.into_owned(), srgb, sampler);
    t.name = name.map(str::to_string);
    t
}

/// `f` over `items` on every core, in order. Images are decoded and mip chains built this way:
/// they are independent, and a scanned model has several of 2048² each.
pub fn parallel_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(items.len()).max(1);
    let chunk = items.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        let handles: Vec<_> =
            items.chunks(chunk).map(|part| s.spawn(|| part.iter().map(&f).collect::<Vec<R>>())).collect();
        handles.into_iter().flat_map(|h| h.join().expect("a worker of parallel_map panicked")).collect()
    })
}

/// Builds the mip chain of every texture whose sampler filters between levels, in place, on
/// every core.
pub fn add_mips(textures: &mut [Texture]) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(textures.len()).max(1);
    let chunk = textures.len().div_ceil(threads).max(1);
    std::thread::scope(|s| {
        for part in textures.chunks_mut(chunk) {
            s.spawn(|| part.iter_mut().filter(|t| t.sampler.mipmap_filter.is_some()).for_each(Texture::build_mips));
        }
    });
}
