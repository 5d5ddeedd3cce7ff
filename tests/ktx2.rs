//! KHR_texture_basisu: the KTX2 twins of a PNG (ETC1S, and UASTC with and without Zstandard;
//! `tests/data/ktx2/README.md`) decode within the codec's loss of it and render like it on both
//! renderers; a texture offering a KTX2 and a fallback uses the KTX2 where it decodes and the
//! fallback where it does not; broken streams are errors that name the image.

mod common;

use std::path::{Path, PathBuf};

use base64::Engine;
use common::gltf_files::{temp_dir, write};
use common::*;
use halfway::golden::{compare, gpu_vs_reference_sampled};
use halfway::{ColorFormat, Frame, ImportOptions, Imported, Texture, View, ViewSpec, load_gltf, load_gltf_bytes};
use serde_json::{Value, json};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ktx2").join(name)
}

fn import(path: &Path) -> Imported {
    load_gltf(path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// The one texture of a quad file.
fn texture(imported: &Imported) -> &Texture {
    assert_eq!(imported.scene.textures.len(), 1);
    &imported.scene.textures[0]
}

/// The largest difference and the RMS difference of R, G and B between two RGBA8 images.
fn error(a: &[u8], b: &[u8]) -> (u8, f64) {
    assert_eq!(a.len(), b.len());
    let (mut max, mut sum) = (0u8, 0.0);
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for c in 0..3 {
            let d = p[c].abs_diff(q[c]);
            max = max.max(d);
            sum += (d as f64).powi(2);
        }
    }
    (max, (sum / (a.len() / 4 * 3) as f64).sqrt())
}

/// The KTX2 twins with the codec's loss on them: the largest and the RMS error, in 8-bit
/// levels, of the reference C++ transcoder's decode of each against `logo64.png` (measured
/// when the files were made; tests/data/ktx2/README.md). A decoder that is right reproduces
/// them (halfway's is byte for byte the reference's); a wrong channel order, row order or block
/// decode does not come near.
const TWINS: [(&str, u8, f64); 3] = [("etc1s.gltf", 106, 9.69), ("uastc.gltf", 9, 0.75), ("uastc-raw.gltf", 9, 0.75)];

#[test]
fn ktx2_twins_decode_within_the_codecs_loss_of_their_png() {
    let png = import(&data("png.gltf"));
    let source = texture(&png);
    for (name, max, rms) in TWINS {
        let imported = import(&data(name));
        assert!(imported.warnings.is_empty(), "{name}: {:?}", imported.warnings);
        let t = texture(&imported);
        assert_eq!((t.width, t.height, t.srgb), (64, 64, true), "{name}: a base color texture, 64², sRGB");
        let (got_max, got_rms) = error(&t.levels[0], &source.levels[0]);
        eprintln!("{name}: against the PNG, max {got_max} levels, RMS {got_rms:.3}");
        assert!(
            got_max <= max && got_rms <= rms,
            "{name}: max {got_max} (bound {max}), RMS {got_rms:.3} (bound {rms})"
        );
        assert!(t.levels[0].chunks_exact(4).all(|p| p[3] == 255), "{name}: the logo is opaque");
        // Mips come from level 0 as a PNG's do (the file's own 7 levels are not used).
        let rebuilt = Texture::new(64, 64, t.levels[0].clone(), true, t.sampler).with_mips();
        assert_eq!(t.levels.len(), 7, "{name}");
        assert_eq!(t.levels, rebuilt.levels, "{name}: its mips are not those of its level 0");
    }
}

#[test]
fn a_ktx2_image_is_srgb_or_linear_by_the_slot_that_samples_it() {
    // As for a PNG: the decoded bytes are the texels in both; an sRGB slot (base color) decodes
    // them to linear before filtering, a linear one (metallic-roughness) reads them as they are,
    // so only their mips differ.
    let mut doc: Value = serde_json::from_slice(&std::fs::read(data("uastc.gltf")).unwrap()).unwrap();
    doc["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] = json!({"index": 0});
    let dir = temp_dir("ktx2-linear");
    std::fs::copy(data("logo64.uastc.ktx2"), dir.join("logo64.uastc.ktx2")).unwrap();
    let both = import(&write(&dir, "linear.gltf", &doc));
    let [srgb, linear] = &both.scene.textures[..] else { panic!("{} textures", both.scene.textures.len()) };
    assert_eq!((srgb.srgb, linear.srgb), (true, false));
    assert_eq!(srgb.levels[0], texture(&import(&data("uastc.gltf"))).levels[0]);
    assert_eq!(linear.levels[0], srgb.levels[0]);
    assert_eq!(linear.levels, Texture::new(64, 64, srgb.levels[0].clone(), false, linear.sampler).with_mips().levels);
    assert_ne!(linear.levels[1], srgb.levels[1], "mips of the two color spaces must differ on the logo's edges");
}

/// The largest and RMS 8-bit sRGB error between two frames (the whole picture).
fn frame_error(a: &Frame, b: &Frame) -> (u8, f64) {
    error(&a.to_rgba8(ColorFormat::Srgb8), &b.to_rgba8(ColorFormat::Srgb8))
}

#[test]
fn ktx2_twins_render_like_their_png_on_both_renderers() {
    // The quad is unlit, so a pixel is its texture filtered (bilinear between texels at 128²,
    // from the mip chain at 24²): a weighted mean of texels, in linear light, whose error
    // against the PNG's is at most the largest texel error, plus one level for the rounding of
    // each picture's output. Over the picture, filtering averages the texels' errors and the
    // background has none, so the RMS is held to the texels' plus half a level of rounding
    // (measured: 4.4 against 9.7 for ETC1S at 128², 0.31 against 0.74 for UASTC).
    let png = import(&data("png.gltf")).scene;
    for (name, _, _) in TWINS {
        let imported = import(&data(name));
        let (texel_max, texel_rms) =
            error(&texture(&imported).levels[0], &texture(&import(&data("png.gltf"))).levels[0]);
        let ktx2 = imported.scene;
        for size in [128, 24] {
            let view = View::resolve(&png, &ViewSpec::default().with_size(Some((size, size)))).unwrap();
            let (a, b) = (render(&ktx2, &view), render(&png, &view));
            for ((renderer, fa), (_, fb)) in a.each().into_iter().zip(b.each()) {
                let (max, rms) = frame_error(fa, fb);
                eprintln!(
                    "{name} at {size}² on the {renderer}: max {max}, RMS {rms:.3} (texels: {texel_max}, {texel_rms:.3})"
                );
                assert!(
                    max <= texel_max + 1 && rms <= texel_rms + 0.5,
                    "{name} at {size}² on the {renderer}: max {max}, RMS {rms:.3} against the texels' {texel_max}, {texel_rms:.3}"
                );
            }
            // Covered: the quad fills much of the view, so the comparison saw the texture.
            let covered = a.cpu.to_rgba8(ColorFormat::Srgb8).chunks_exact(4).filter(|p| p[3] > 0).count();
            assert!(covered * 4 >= (size * size) as usize, "{name} at {size}²: the quad covers {covered} pixels");
            // And the two renderers agree on the KTX2 scene as on every textured one.
            let report = compare(&a.gpu, &a.cpu, &gpu_vs_reference_sampled(ColorFormat::Srgb8, true, 1)).unwrap();
            assert!(report.passed(), "{name} at {size}²: {report}");
        }
    }
}

/// A copy of `tests/data/ktx2`'s `gltf` and `logo64.png` in a fresh folder, with the ETC1S
/// stream cut to its first 1,400 bytes (of 1,601): within level 0's data, past the header.
fn with_cut_ktx2(test: &str, gltf: &str) -> PathBuf {
    let dir = temp_dir(test);
    std::fs::copy(data(gltf), dir.join(gltf)).unwrap();
    std::fs::copy(data("logo64.png"), dir.join("logo64.png")).unwrap();
    let ktx2 = std::fs::read(data("logo64.etc1s.ktx2")).unwrap();
    std::fs::write(dir.join("logo64.etc1s.ktx2"), &ktx2[..1400]).unwrap();
    dir.join(gltf)
}

#[test]
fn a_texture_with_a_fallback_uses_the_ktx2_where_it_decodes_and_the_fallback_where_not() {
    // fallback.gltf: `source` is the PNG, KHR_texture_basisu's source the ETC1S KTX2, the
    // extension used, not required. The spec's order: the extension's image where the client
    // reads it.
    let both = import(&data("fallback.gltf"));
    assert!(both.warnings.is_empty(), "{:?}", both.warnings);
    let (ktx2, png) = (import(&data("etc1s.gltf")), import(&data("png.gltf")));
    assert_eq!(texture(&both).levels, texture(&ktx2).levels, "the KTX2 is what a texture offering it samples");
    assert_ne!(texture(&ktx2).levels[0], texture(&png).levels[0], "the twins must differ for this test to tell");
    // The KTX2 cut short: the PNG, with a warning that says why.
    let cut = import(&with_cut_ktx2("ktx2-fallback", "fallback.gltf"));
    assert_eq!(texture(&cut).levels, texture(&png).levels, "a KTX2 that fails falls back to `source`");
    assert!(
        cut.warnings.iter().any(|w| w.contains("texture 0: image 1 \"ktx2\": its KTX2 stream is cut")
            && w.contains("image 0 \"png\" used instead")),
        "{:?}",
        cut.warnings
    );
    // With no fallback (the extension required, no `source`), the same stream is an error
    // naming the file and the image.
    let path = with_cut_ktx2("ktx2-required", "etc1s.gltf");
    let err = load_gltf(&path, &ImportOptions::default()).unwrap_err().to_string();
    assert!(err.contains("etc1s.gltf") && err.contains("image 0 \"logo\": its KTX2 stream is cut"), "{err}");
}

/// etc1s.gltf with its image replaced by `ktx2` as a data URI, imported from memory.
fn import_stream(ktx2: &[u8]) -> Result<Imported, String> {
    let mut doc: Value = serde_json::from_slice(&std::fs::read(data("etc1s.gltf")).unwrap()).unwrap();
    let uri = format!("data:image/ktx2;base64,{}", base64::engine::general_purpose::STANDARD.encode(ktx2));
    doc["images"][0] = json!({"uri": uri, "mimeType": "image/ktx2", "name": "logo"});
    let path = Path::new("broken.gltf");
    load_gltf_bytes(&serde_json::to_vec(&doc).unwrap(), path, &ImportOptions::default()).map_err(|e| e.to_string())
}

fn set_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

fn set_u64(b: &mut [u8], at: usize, v: u64) {
    b[at..at + 8].copy_from_slice(&v.to_le_bytes());
}

#[test]
fn broken_ktx2_streams_are_errors_naming_the_image() {
    let etc1s = std::fs::read(data("logo64.etc1s.ktx2")).unwrap();
    let uastc = std::fs::read(data("logo64.uastc-raw.ktx2")).unwrap();
    assert!(import_stream(&etc1s).is_ok() && import_stream(&uastc).is_ok(), "the unbroken streams import");
    // KTX2's header: 12 bytes of identifier, then u32 fields (width at 20, height at 24,
    // levelCount at 40, supercompressionScheme at 44, ...), the level index from byte 80 (per
    // level: byteOffset, byteLength, uncompressedByteLength, u64 each).
    let broken: Vec<(&str, Vec<u8>, &str)> = vec![
        ("cut in the header", etc1s[..60].to_vec(), "is cut: 60 bytes, less than a KTX2 header"),
        (
            "cut in BasisLZ's codebooks",
            etc1s[..1000].to_vec(),
            "is cut: its BasisLZ global data reaches byte 1208 of a 1000-byte stream",
        ),
        (
            "cut in the level data",
            etc1s[..1400].to_vec(),
            "is cut: its level 0 reaches byte 1601 of a 1400-byte stream",
        ),
        (
            "an unknown supercompression",
            {
                let mut b = etc1s.clone();
                set_u32(&mut b, 44, 9);
                b
            },
            "uses supercompression scheme 9, which KTX2 does not define",
        ),
        (
            "ETC1S under Zstandard",
            {
                let mut b = etc1s.clone();
                set_u32(&mut b, 44, 2);
                b
            },
            "holds ETC1S under Zstandard, which KHR_texture_basisu does not allow",
        ),
        (
            "zero width",
            {
                let mut b = etc1s.clone();
                set_u32(&mut b, 20, 0);
                b
            },
            "is 0x64; images must be 1 to 16384 pixels per side",
        ),
        (
            "more levels than its size has",
            {
                let mut b = etc1s.clone();
                set_u32(&mut b, 40, 8);
                b
            },
            "has 8 mip levels; a 64x64 texture has at most 7",
        ),
        (
            "an empty level",
            {
                let mut b = etc1s.clone();
                set_u64(&mut b, 80 + 6 * 24 + 8, 0);
                b
            },
            "level 6 (1x1) is empty",
        ),
        (
            "a UASTC level of the wrong size",
            {
                let mut b = uastc.clone();
                set_u64(&mut b, 80 + 8, 4096 - 16);
                b
            },
            "level 0 holds 4080 bytes of UASTC, where a 64x64 level holds 4096",
        ),
        (
            "BasisLZ's codebooks zeroed",
            {
                let mut b = etc1s.clone();
                let (at, len) = (
                    u64::from_le_bytes(b[64..72].try_into().unwrap()) as usize,
                    u64::from_le_bytes(b[72..80].try_into().unwrap()) as usize,
                );
                b[at..at + len].fill(0);
                b
            },
            "cannot be decoded",
        ),
    ];
    for (what, bytes, expected) in broken {
        let err = match import_stream(&bytes) {
            Ok(_) => panic!("{what}: imported"),
            Err(e) => e,
        };
        assert!(
            err.starts_with("broken.gltf: ") && err.contains("image 0 \"logo\": its KTX2 stream "),
            "{what}: {err}"
        );
        assert!(err.contains(expected), "{what}: {expected:?} not in {err:?}");
    }
}
