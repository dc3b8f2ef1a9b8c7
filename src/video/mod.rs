//! Demo videos of throws, drawn off-screen by the workbench's own scene code
//! ([`crate::render`]) and encoded without any system library.
//!
//! - [`render_video`]: the `elastoss video` command's work (solve, throw, draw, encode).
//! - [`VideoWriter`]: frames in, an H.264 MP4 ([`mp4`]) or a looping GIF ([`gif`]) out,
//!   written atomically when finished (an interrupted or failed video leaves no file).
//! - [`yuv`]: the RGBA to YUV 4:2:0 conversion (BT.709, limited range).

pub mod demo;
pub mod gif;
pub mod mp4;
pub mod yuv;

pub use demo::{render_video, CameraPreset, VideoOptions, VideoReport, VideoThrow};
pub use gif::MAX_GIF_FPS;

/// The most frames a video may have (half an hour at 60 fps): the encoded video is held in
/// memory until it is written whole.
pub const MAX_FRAMES: u64 = 108_000;

use crate::{files, Result};
use std::path::{Path, PathBuf};

/// The container and codec of a video.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VideoFormat {
    /// H.264 in MP4: plays in browsers and players.
    Mp4,
    /// A looping GIF: small, for documentation pages.
    Gif,
}

impl VideoFormat {
    /// The file name extension.
    pub fn extension(self) -> &'static str {
        match self {
            VideoFormat::Mp4 => "mp4",
            VideoFormat::Gif => "gif",
        }
    }
}

enum Encoder {
    // Boxed: OpenH264's encoder state is kilobytes, the GIF one a few words.
    Mp4(Box<mp4::Mp4Encoder>),
    Gif(gif::GifEncoder),
}

/// A video being written: frames of one size at a constant rate.
pub struct VideoWriter {
    encoder: Encoder,
    path: PathBuf,
}

impl VideoWriter {
    /// A video of `size_px` frames at `fps` to be written to `path` by [`VideoWriter::finish`].
    pub fn new(
        path: &Path,
        format: VideoFormat,
        size_px: [u32; 2],
        fps: u32,
    ) -> Result<VideoWriter> {
        crate::render::offscreen::check_image_size("size", size_px)?;
        let encoder = match format {
            VideoFormat::Mp4 => Encoder::Mp4(Box::new(mp4::Mp4Encoder::new(size_px, fps)?)),
            VideoFormat::Gif => Encoder::Gif(gif::GifEncoder::new(size_px, fps)?),
        };
        Ok(VideoWriter {
            encoder,
            path: path.to_path_buf(),
        })
    }

    /// Adds the next frame (straight-alpha RGBA of the video's size).
    pub fn push(&mut self, frame: &image::RgbaImage) -> Result<()> {
        match &mut self.encoder {
            Encoder::Mp4(e) => e.push(frame),
            Encoder::Gif(e) => e.push(frame),
        }
    }

    /// Frames added so far.
    pub fn frames(&self) -> u64 {
        match &self.encoder {
            Encoder::Mp4(e) => e.frames(),
            Encoder::Gif(e) => e.frames(),
        }
    }

    /// Ends the video and writes the file (temporary name, then rename); returns the path.
    pub fn finish(self) -> Result<PathBuf> {
        let bytes = match self.encoder {
            Encoder::Mp4(e) => e.finish()?,
            Encoder::Gif(e) => e.finish()?,
        };
        files::write_atomically(&self.path, &bytes)?;
        Ok(self.path)
    }
}
