//! The importer on every core gives the scene of one image after another: the same texels in
//! every level, the same warnings; its images decode to the texels of the `image` crate's own
//! decode and RGBA conversion (what halfway did before it decoded JPEGs straight to RGBA);
//! nothing is decoded that no picture uses; and `Imported::timing` accounts for the import.

mod common;

use std::path::{Path, PathBuf};

use base64::Engine;
use common::cli::{halfway, stderr};
use common::gltf_files::{Doc, QUAD_INDICES, QUAD_NORMALS, QUAD_POSITIONS, QUAD_UVS, temp_dir, write};
use common::*;
use halfway::{ImportOptions, ImportTiming, Imported, PhaseTime, Texture, load_gltf};
use image::{ExtendedColorType, ImageEncoder};
use serde_json::{Value, json};

fn import(path: &Path, options: &ImportOptions) -> Imported {
    load_gltf(path, options).unwrap_or_else(|e| panic!("{e}"))
}

/// Bytes from a fixed linear congruential sequence, so every image is different noise.
fn noise(len: usize, seed: u64) -> Vec<u8> {
    let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..len)
        .map(|_| {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 56) as u8
        })
        .collect()
}

/// An image file of `width × height` texels of `layout`, with its MIME type.
fn encoded(format: &str, layout: ExtendedColorType, width: u32, height: u32, seed: u64) -> (Vec<u8>, &'static str) {
    let channels = match layout {
        ExtendedColorType::L8 => 1,
        ExtendedColorType::La8 => 2,
        ExtendedColorType::Rgb8 => 3,
        ExtendedColorType::Rgba8 => 4,
        ExtendedColorType::Rgb16 => 6,
        other => panic!("{other:?}"),
    };
    // Smooth gradients with noise on top, so JPEG has something like a photograph to code.
    let texels = noise((width * height) as usize * channels, seed);
    let texels: Vec<u8> = texels
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let x = (i / channels) as u32 % width;
            ((x * 255 / width.max(1)) as u8).wrapping_add(n / 8)
        })
        .collect();
    let mut out = Vec::new();
    match format {
        "png" => image::codecs::png::PngEncoder::new(&mut out).write_image(&texels, width, height, layout).unwrap(),
        "jpeg" => image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90)
            .write_image(&texels, width, height, layout)
            .unwrap(),
        other => panic!("{other}"),
    }
    (out, if format == "png" { "image/png" } else { "image/jpeg" })
}

/// Today's decode, the oracle: the `image` crate's decode of the file, then its RGBA8 conversion.
fn reference_rgba(bytes: &[u8]) -> Vec<u8> {
    image::load_from_memory(bytes).unwrap().into_rgba8().into_raw()
}

/// The images of the synthetic file: PNGs of every 8-bit layout and of 16-bit RGB, baseline
/// JPEGs in color (YCbCr, decoded straight to RGBA) and grey (through the crate's conversion),
/// from 1×1 to 1024², square, wide, tall and odd.
fn many_images() -> Vec<(Vec<u8>, &'static str)> {
    use ExtendedColorType::*;
    let specs: [(&str, ExtendedColorType, u32, u32); 14] = [
        ("png", Rgba8, 257, 129),
        ("png", Rgb8, 300, 200),
        ("png", L8, 64, 64),
        ("png", La8, 33, 17),
        ("png", Rgb16, 40, 30),
        ("jpeg", Rgb8, 640, 480),
        ("jpeg", L8, 128, 96),
        ("png", Rgba8, 1, 1),
        ("png", Rgb8, 1000, 3),
        ("jpeg", Rgb8, 17, 1023),
        ("png", Rgba8, 1024, 1024),
        ("jpeg", Rgb8, 513, 511),
        ("png", Rgb8, 2, 700),
        ("jpeg", Rgb8, 1024, 768),
    ];
    specs.iter().enumerate().map(|(i, &(f, layout, w, h))| encoded(f, layout, w, h, i as u64)).collect()
}

/// A quad whose materials sample `images`: texture `i` samples image `i`, every second one
/// with a sampler that filters between levels (so it gets mips) and the others with one that
/// does not; material `k` puts textures `2k` and `2k + 1` in its base color (sRGB) and
/// metallic-roughness (linear) slots, and a last material (given six images or more) samples
/// texture 5 (linear there) as its emissive texture (sRGB), so one decoded image makes two
/// textures.
fn file_of(images: &[(Vec<u8>, &str)]) -> Value {
    let mut doc = Doc::new();
    let (mut json_images, mut textures) = (Vec::new(), Vec::new());
    for (i, (bytes, mime)) in images.iter().enumerate() {
        let view = doc.view(bytes);
        json_images.push(json!({"bufferView": view, "mimeType": mime, "name": format!("image{i}")}));
        textures.push(json!({"source": i, "sampler": i % 2}));
    }
    doc.json["images"] = json!(json_images);
    doc.json["textures"] = json!(textures);
    doc.json["samplers"] = json!([{"minFilter": 9987, "magFilter": 9729}, {"minFilter": 9729, "magFilter": 9729}]);
    for k in 0..images.len().div_ceil(2) {
        let mut pbr = json!({"baseColorTexture": {"index": 2 * k}});
        if 2 * k + 1 < images.len() {
            pbr["metallicRoughnessTexture"] = json!({"index": 2 * k + 1});
        }
        doc.material(json!({"pbrMetallicRoughness": pbr}));
    }
    if images.len() > 5 {
        doc.material(json!({"emissiveTexture": {"index": 5}}));
    }
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let normal = doc.floats(&QUAD_NORMALS, 3);
    let uv = doc.floats(&QUAD_UVS, 2);
    let indices = doc.indices(&QUAD_INDICES);
    let mesh = doc.mesh(json!({
        "attributes": {"POSITION": position, "NORMAL": normal, "TEXCOORD_0": uv}, "indices": indices, "material": 0,
    }));
    doc.node(json!({"mesh": mesh}));
    doc.finish()
}

#[test]
fn a_decode_of_many_images_in_parallel_gives_the_same_texels_as_one_by_one() {
    let images = many_images();
    let dir = temp_dir("parallel-many");
    let path = write(&dir, "many.gltf", &file_of(&images));
    // One thread decodes one image after another, in the queue's order; eight on this
    // machine's cores interleave them every which way.
    let serial = import(&path, &ImportOptions::default().with_threads(1));
    let parallel = import(&path, &ImportOptions::default().with_threads(8));
    assert_eq!(serial.timing.threads, 1);
    assert_eq!(parallel.timing.threads, 8);
    assert_eq!(serial.scene.textures.len(), images.len() + 1, "every texture once, and texture 5 twice");
    assert!(serial.scene.textures == parallel.scene.textures, "the textures differ between 1 and 8 threads");
    assert_eq!(serial.warnings, parallel.warnings);
    // Each texture's level 0 is the image crate's decode of its image, and its levels are the
    // mip chain of that level 0 (held to the straightforward builder in src/scene/texture.rs).
    let mut seen = 0;
    for (t, texture) in serial.scene.textures.iter().enumerate() {
        let image: usize = texture.name.as_deref().and_then(|n| n.strip_prefix("image")).unwrap().parse().unwrap();
        assert!(
            texture.levels[0] == reference_rgba(&images[image].0),
            "texture {t}: level 0 is not image {image}'s texels"
        );
        let expected = match texture.sampler.mipmap_filter {
            Some(_) => {
                Texture::new(texture.width, texture.height, texture.levels[0].clone(), texture.srgb, texture.sampler)
                    .with_mips()
                    .levels
            }
            None => vec![texture.levels[0].clone()].into(),
        };
        assert!(texture.levels == expected, "texture {t}: its levels are not level 0's mip chain");
        seen |= 1 << image;
    }
    assert_eq!(seen, (1 << images.len()) - 1, "every image is some texture's");
    // Halved to a budget of 600 texels (with a warning per image larger), the same again.
    let small = ImportOptions::default().with_max_texture_size(600);
    let serial = import(&path, &small.clone().with_threads(1));
    let parallel = import(&path, &small.with_threads(8));
    assert!(serial.scene.textures == parallel.scene.textures, "the downscaled textures differ between 1 and 8 threads");
    assert_eq!(serial.warnings, parallel.warnings);
    assert_eq!(serial.warnings.iter().filter(|w| w.contains("downscaled")).count(), 6, "{:#?}", serial.warnings);
    assert!(serial.scene.textures.iter().all(|t| t.width <= 600 && t.height <= 600));
}

#[test]
fn a_large_texture_filtered_in_bands_is_the_texture_filtered_whole() {
    // One 1024² image with mips: its texture's job finds the queue empty, so on four threads its
    // top levels are made in bands (256 rows of level 2, four bands), joined by the last band.
    let image = encoded("png", ExtendedColorType::Rgba8, 1024, 1024, 99);
    let dir = temp_dir("parallel-bands");
    let path = write(&dir, "one.gltf", &file_of(std::slice::from_ref(&image)));
    let whole = import(&path, &ImportOptions::default().with_threads(1));
    for _ in 0..3 {
        let banded = import(&path, &ImportOptions::default().with_threads(4));
        assert!(banded.scene.textures == whole.scene.textures, "the banded mips differ");
    }
    let t = &whole.scene.textures[0];
    assert_eq!(t.levels.len(), 11);
    assert!(t.levels == Texture::new(1024, 1024, reference_rgba(&image.0), t.srgb, t.sampler).with_mips().levels);
}

/// The bytes of every PNG and JPEG image of a glTF file, read with the gltf crate (buffers
/// from the GLB chunk, `data:` URIs or files beside it).
fn image_files(path: &Path) -> Vec<Vec<u8>> {
    let bytes = std::fs::read(path).unwrap();
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes).unwrap();
    let folder = path.parent().unwrap();
    let uri_bytes = |uri: &str| -> Vec<u8> {
        match uri.strip_prefix("data:") {
            Some(rest) => base64::engine::general_purpose::STANDARD.decode(rest.split_once(',').unwrap().1).unwrap(),
            None => std::fs::read(folder.join(uri.replace("%20", " "))).unwrap(),
        }
    };
    let buffers: Vec<Vec<u8>> = gltf
        .buffers()
        .map(|b| match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().unwrap(),
            gltf::buffer::Source::Uri(uri) => uri_bytes(uri),
        })
        .collect();
    gltf.images()
        .map(|image| match image.source() {
            gltf::image::Source::View { view, .. } => {
                buffers[view.buffer().index()][view.offset()..view.offset() + view.length()].to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => uri_bytes(uri),
        })
        .filter(|b| {
            image::guess_format(b).is_ok_and(|f| matches!(f, image::ImageFormat::Png | image::ImageFormat::Jpeg))
        })
        .collect()
}

#[test]
fn the_khronos_samples_import_alike_on_one_thread_and_on_every_core() {
    // Progressive and baseline JPEGs with restart markers and chroma subsampling, PNGs of
    // several layouts, textures shared between slots: the decode of real files.
    let files: Vec<PathBuf> = sample_files();
    let mut textured = 0;
    for path in &files {
        let Ok(serial) = load_gltf(path, &ImportOptions::default().with_threads(1)) else { continue };
        if serial.scene.textures.is_empty() {
            continue;
        }
        textured += 1;
        let parallel = import(path, &ImportOptions::default());
        assert!(serial.scene.textures == parallel.scene.textures, "{}: the textures differ", path.display());
        assert_eq!(serial.warnings, parallel.warnings, "{}", path.display());
        let decoded: Vec<Vec<u8>> = image_files(path).iter().map(|b| reference_rgba(b)).collect();
        for (t, texture) in serial.scene.textures.iter().enumerate() {
            assert!(
                decoded.contains(&texture.levels[0]),
                "{}: texture {t}'s level 0 is none of the file's images as the image crate decodes them",
                path.display()
            );
        }
    }
    assert!(files.is_empty() || textured >= 15, "only {textured} textured samples");
}

#[test]
fn nothing_is_decoded_that_no_picture_uses() {
    // Image 1 is not an image at all: decoding it would fail the import. Texture 1 samples it
    // but only KHR_materials_transmission (which halfway does not read) names texture 1;
    // image 2, as broken, is no texture's.
    let (png, _) = encoded("png", ExtendedColorType::Rgba8, 4, 4, 7);
    let mut doc = Doc::new();
    let views = [doc.view(&png), doc.view(b"not an image"), doc.view(b"nor this")];
    doc.json["images"] =
        json!(views.iter().map(|v| json!({"bufferView": v, "mimeType": "image/png"})).collect::<Vec<_>>());
    doc.json["textures"] = json!([{"source": 0}, {"source": 1}]);
    doc.json["extensionsUsed"] = json!(["KHR_materials_transmission"]);
    doc.material(json!({
        "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
        "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1, "transmissionTexture": {"index": 1}}},
    }));
    let position = doc.floats(&QUAD_POSITIONS, 3);
    let indices = doc.indices(&QUAD_INDICES);
    doc.mesh(json!({"attributes": {"POSITION": position}, "indices": indices, "material": 0}));
    doc.node(json!({"mesh": 0}));
    let json = doc.finish();
    let dir = temp_dir("parallel-unused");
    let imported = import(&write(&dir, "unused.gltf", &json), &ImportOptions::default());
    assert_eq!(imported.scene.textures.len(), 1);
    assert_eq!(imported.timing.images.items, 1, "one image decoded");
    assert!(imported.warnings.iter().any(|w| w.contains("KHR_materials_transmission is not supported")));
    // The control: the same broken image in a slot halfway reads is an error naming it.
    let mut broken = json.clone();
    broken["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = json!({"index": 1});
    let err = load_gltf(write(&dir, "broken.gltf", &broken), &ImportOptions::default()).unwrap_err().to_string();
    assert!(err.contains("image 1 is neither PNG nor JPEG"), "{err}");
}

/// The checks every timing passes: each phase with work was done by one thread or more, one
/// without has no time; the calling thread's phases, rest and waiting fit in the wall time;
/// and all the work fits in `threads` threads for the wall time.
fn assert_consistent(t: &ImportTiming, what: &str) {
    assert!(t.threads >= 1 && t.wall.as_nanos() > 0, "{what}: {t:?}");
    for (name, p) in t.phases() {
        if p.items == 0 {
            assert_eq!(p, PhaseTime::default(), "{what}: {name} has no work but {p:?}");
        } else {
            assert!(p.threads >= 1 && p.threads <= t.threads, "{what}: {name}: {p:?}");
        }
    }
    assert!(t.rest + t.waiting <= t.wall, "{what}: {t:?}");
    assert!(t.busy() + t.waiting <= t.wall * t.threads as u32, "{what}: more work than threads × wall: {t:?}");
    assert!(t.read.items >= 1, "{what}: the file is read and parsed");
}

#[test]
fn the_timing_names_each_phase_that_had_work() {
    let Some(helmet) = sample_path("DamagedHelmet/glTF-Binary/DamagedHelmet.glb") else { return };
    // DamagedHelmet: five JPEGs, five mip chains, MikkTSpace for its normal texture (it has no
    // TANGENT), nothing compressed.
    for threads in [1, 2, 4] {
        let t = import(&helmet, &ImportOptions::default().with_threads(threads)).timing;
        let what = format!("DamagedHelmet on {threads} threads");
        assert_consistent(&t, &what);
        assert_eq!((t.threads, t.images.items, t.mips.items, t.tangents.items), (threads, 5, 5, 1), "{what}: {t:?}");
        assert_eq!((t.buffers.items, t.decompression.items, t.transcodes.items), (1, 0, 0), "{what}: {t:?}");
        assert_eq!(t.tangents.threads, 1, "{what}: tangents run on the calling thread");
        if threads == 1 {
            assert_eq!((t.images.threads, t.mips.threads), (1, 1), "{what}");
            assert!(t.waiting.is_zero(), "{what}: one thread waits for no other: {t:?}");
        }
    }
    // A Draco file: its streams are decompression, and with no images no worker is started.
    let Some(draco) = sample_path("Box/glTF-Draco/Box.gltf") else { return };
    let t = import(&draco, &ImportOptions::default()).timing;
    assert_consistent(&t, "Draco Box");
    assert_eq!((t.threads, t.decompression.items, t.images.items, t.mips.items), (1, 1, 0, 0), "{t:?}");
    // A KTX2 texture is a transcode, not an image decode.
    let ktx2 = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ktx2/uastc.gltf");
    let t = import(&ktx2, &ImportOptions::default()).timing;
    assert_consistent(&t, "UASTC quad");
    assert_eq!((t.transcodes.items, t.images.items, t.mips.items), (1, 0, 1), "{t:?}");
}

#[test]
fn info_timing_reports_the_phases_as_text_and_json() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ktx2/png.gltf");
    let file = file.to_str().unwrap();
    let run = halfway(&["info", file, "--timing"]);
    assert!(run.status.success(), "{}", stderr(&run));
    let text = String::from_utf8_lossy(&run.stdout);
    let report = text.split_once("import timing: ").map(|(_, r)| r).unwrap_or_else(|| panic!("no timing:\n{text}"));
    assert!(report.contains("ms wall on") && report.contains("of work summed across them"), "{report}");
    for phase in ["read", "buffers", "decompression", "images", "transcodes", "mips", "tangents", "the rest", "waiting"]
    {
        assert!(report.lines().any(|l| l.trim_start().starts_with(phase)), "no {phase} line:\n{report}");
    }
    assert!(report.lines().any(|l| l.trim_start().starts_with("images") && l.contains("1 item")), "{report}");
    let run = halfway(&["info", file, "--timing", "--json"]);
    let json: Value = serde_json::from_slice(&run.stdout).expect("valid JSON");
    let timing = &json["timing"];
    assert!(timing["wall_ms"].as_f64().is_some_and(|ms| ms > 0.0), "{timing}");
    assert_eq!(timing["phases"]["images"]["items"], 1, "{timing}");
    assert_eq!(timing["phases"]["mips"]["items"], 1, "{timing}");
    assert_eq!(timing["phases"]["transcodes"]["items"], 0, "{timing}");
    let parts = ["rest_ms", "waiting_ms"].iter().map(|k| timing[k].as_f64().unwrap()).sum::<f64>();
    assert!(parts <= timing["wall_ms"].as_f64().unwrap(), "{timing}");
    // Without --timing the report is what it was: no figure that changes from run to run.
    let run = halfway(&["info", file, "--json"]);
    let json: Value = serde_json::from_slice(&run.stdout).expect("valid JSON");
    assert!(json.get("timing").is_none());
    let run = halfway(&["info", file]);
    assert!(!String::from_utf8_lossy(&run.stdout).contains("import timing"));
}
