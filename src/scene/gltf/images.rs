//! glTF images and textures: decoded (PNG or JPEG), from a bufferView, a `data:` URI or a file
//! beside the glTF, with limits on their size, then turned into [`Texture`]s with their sampler
//! and, where the sampler filters between mip levels, their mip chain.

use std::io::Cursor;
use std::path::Path;

use crate::scene::{Filter, Sampler, Texture, Wrap};

use super::source;

/// The largest image side accepted (the GPU limit on most adapters).
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// The most memory one decoded image may take.
const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// A decoded image: width, height, RGBA8 rows top to bottom.
pub struct Decoded {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

/// Reads and decodes one image of the document.
pub fn decode(image: &gltf::Image, buffers: &[Vec<u8>], folder: &Path, allow_outside: bool) -> Result<Decoded, String> {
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
    let mut reader =
        image::ImageReader::new(Cursor::new(&bytes[..])).with_guessed_format().map_err(|e| format!("{what}: {e}"))?;
    if !matches!(reader.format(), Some(image::ImageFormat::Png | image::ImageFormat::Jpeg)) {
        return Err(format!("{what} is neither PNG nor JPEG (the formats glTF 2.0 core allows)"));
    }
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(MAX_IMAGE_BYTES);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|e| format!("{what} cannot be decoded: {e}"))?;
    let rgba = decoded.to_rgba8();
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

/// A texture from a decoded image, in `srgb` or linear (its mips come later, see [`add_mips`]).
pub fn texture(name: Option<&str>, image: &Decoded, srgb: bool, sampler: Sampler) -> Texture {
    let mut t = Texture::new(image.width, image.height, image.rgba8.clone(), srgb, sampler);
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
