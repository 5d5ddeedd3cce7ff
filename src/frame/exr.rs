//! OpenEXR output: linear float pictures, encoded in memory, then written atomically.
//!
//! Channels: a picture is `R`, `G`, `B`, `A` (32-bit float, linear, unclamped; the frame's
//! values, or an 8-bit frame's decoded ones). Lossless ZIP compression, scan lines top to
//! bottom. AOVs are written by `aov/exr.rs` through [`write_channels`].

use std::io::Cursor;
use std::path::Path;

use exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, SmallVec, WritableImage,
};

use super::Frame;
use crate::output::{OutputError, write_atomic};

/// Writes `frame` to `path` as a linear RGBA float OpenEXR image. A failure leaves any earlier
/// file at `path` untouched.
pub fn write_exr(frame: &Frame, path: &Path) -> Result<(), OutputError> {
    let pixels = frame.width as usize * frame.height as usize;
    let linear: Vec<[f32; 4]> =
        (0..frame.height).flat_map(|y| (0..frame.width).map(move |x| frame.linear(x, y))).collect();
    let channel = |name: &str, c: usize| AnyChannel::new(name, FlatSamples::F32(linear.iter().map(|p| p[c]).collect()));
    debug_assert_eq!(linear.len(), pixels);
    let channels = vec![channel("R", 0), channel("G", 1), channel("B", 2), channel("A", 3)];
    write_channels(path, (frame.width, frame.height), channels)
}

/// Encodes `channels` of a `w`×`h` image as OpenEXR and writes them to `path` atomically; the
/// AOVs' writer ([`crate::aov`]) shares it.
pub(crate) fn write_channels(
    path: &Path,
    (w, h): (u32, u32),
    channels: Vec<AnyChannel<FlatSamples>>,
) -> Result<(), OutputError> {
    let layer = Layer::new(
        (w as usize, h as usize),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let mut bytes = Cursor::new(Vec::new());
    Image::from_layer(layer).write().to_buffered(&mut bytes).map_err(|e| OutputError::Encode {
        path: path.to_path_buf(),
        reason: format!("OpenEXR encoding failed: {e}"),
    })?;
    write_atomic(path, bytes.get_ref())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::frame::Color;
    use exr::prelude::{ReadChannels, ReadLayers, read};

    /// The channels of the EXR file at `path`, by name, as the file sorts them.
    pub(crate) fn read_channels(path: &Path) -> Vec<(String, FlatSamples)> {
        let image = read().no_deep_data().largest_resolution_level().all_channels().all_layers().all_attributes();
        let image = image.from_file(path).unwrap();
        let layer = &image.layer_data[0];
        layer.channel_data.list.iter().map(|c| (c.name.to_string(), c.sample_data.clone())).collect()
    }

    #[test]
    fn a_picture_reads_back_exactly() {
        let dir = std::env::temp_dir().join(format!("halfway-exr-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let frame = Frame {
            width: 2,
            height: 1,
            color: Color::LinearF32(vec![0.5, 2.0, -1.0, 1.0, 0.0, 0.25, 1e-8, 0.0]),
            depth: None,
        };
        write_exr(&frame, &dir.join("a.exr")).unwrap();
        let channels = read_channels(&dir.join("a.exr"));
        let names: Vec<&str> = channels.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["A", "B", "G", "R"]);
        assert_eq!(channels[3].1, FlatSamples::F32(vec![0.5, 0.0]));
        assert_eq!(channels[2].1, FlatSamples::F32(vec![2.0, 0.25]));
        assert_eq!(channels[1].1, FlatSamples::F32(vec![-1.0, 1e-8]));

        std::fs::remove_dir_all(&dir).unwrap();
    }
}
