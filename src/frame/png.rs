//! PNG output: 8-bit RGBA, encoded in memory, then written atomically.

use std::path::Path;

use image::ImageEncoder;
use image::codecs::png::PngEncoder;

use super::{Color, ColorFormat, Frame};
use crate::output::{OutputError, write_atomic};

/// Writes `frame` to `path` as an 8-bit RGBA PNG in `format` (`Srgb8` or `Linear8`; see
/// [`Frame::to_rgba8`]). A failure leaves any earlier file at `path` untouched.
pub fn write_png(frame: &Frame, path: &Path, format: ColorFormat) -> Result<(), OutputError> {
    let encode_err = |reason: String| OutputError::Encode { path: path.to_path_buf(), reason };
    let samples = match &frame.color {
        Color::Srgb8(d) | Color::Linear8(d) => d.len(),
        Color::LinearF32(d) => d.len(),
    };
    if samples != frame.width as usize * frame.height as usize * 4 {
        return Err(encode_err(format!(
            "the frame holds {samples} samples, not the {}x{}x4 its size says",
            frame.width, frame.height
        )));
    }
    let rgba = frame.to_rgba8(format);
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(&rgba, frame.width, frame.height, image::ExtendedColorType::Rgba8)
        .map_err(|e| encode_err(format!("PNG encoding failed: {e}")))?;
    write_atomic(path, &png)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;

    fn frame() -> Frame {
        Frame { width: 2, height: 1, color: Color::Srgb8(vec![255, 0, 0, 255, 0, 0, 255, 128]), depth: None }
    }

    #[test]
    fn writes_and_reads_back() {
        let dir = std::env::temp_dir().join(format!("halfway-png-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.png");
        write_png(&frame(), &path, ColorFormat::Srgb8).unwrap();
        let img = image::open(&path).unwrap().to_rgba8();
        assert_eq!(img.as_raw(), &vec![255, 0, 0, 255, 0, 0, 255, 128]);
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1, "no temporary file is left");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_keeps_the_old_file() {
        let dir = std::env::temp_dir().join(format!("halfway-png-fail-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("keep.png");
        fs::write(&path, b"old").unwrap();
        // A frame whose size does not match its data makes the encoder fail.
        let bad = Frame { width: 3, height: 3, ..frame() };
        assert!(write_png(&bad, &path, ColorFormat::Srgb8).is_err());
        // A destination whose folder cannot be made (a file is in the way) fails before any
        // temporary file; a missing folder is made.
        assert!(write_png(&frame(), &path.join("x.png"), ColorFormat::Srgb8).is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        write_png(&frame(), &dir.join("made/deeper/x.png"), ColorFormat::Srgb8).unwrap();
        assert!(dir.join("made/deeper/x.png").is_file());
        fs::remove_dir_all(&dir).unwrap();
    }
}
