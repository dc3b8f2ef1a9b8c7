//! A looping GIF: each frame stores only the rectangle that changed since the previous one
//! (unchanged pixels inside it transparent, earlier pixels kept), with its own 256-colour
//! palette (exact when the changed pixels have few colours, NeuQuant otherwise). Flat-shaded
//! drawings with a still camera then take a few kilobytes per frame.

use crate::{Error, Result};

/// The largest frame rate a GIF shows faithfully: delays are whole hundredths of a second,
/// and browsers slow delays below 2/100 s down to 1/10 s.
pub const MAX_GIF_FPS: u32 = 50;

/// NeuQuant's sampling factor (1 best, 30 fastest); 10 is the gif crate's advice.
const QUANTISER_SPEED: i32 = 10;

/// A GIF being encoded, frame by frame, in memory.
pub struct GifEncoder {
    encoder: gif::Encoder<Vec<u8>>,
    width: u32,
    height: u32,
    fps: u32,
    frames: u64,
    previous: Option<image::RgbaImage>,
}

impl GifEncoder {
    /// An encoder of `size_px` frames at `fps` (at most [`MAX_GIF_FPS`]).
    pub fn new(size_px: [u32; 2], fps: u32) -> Result<GifEncoder> {
        let [width, height] = size_px;
        if width == 0 || height == 0 || width > u16::MAX as u32 || height > u16::MAX as u32 {
            return Err(Error::invalid(
                "size_px",
                format!("{width}x{height} is not a GIF size"),
            ));
        }
        if fps == 0 || fps > MAX_GIF_FPS {
            return Err(Error::invalid(
                "fps",
                format!("{fps} for a GIF; give 1 to {MAX_GIF_FPS} (GIF delays are hundredths of a second), e.g. 25"),
            ));
        }
        let mut encoder =
            gif::Encoder::new(Vec::new(), width as u16, height as u16, &[]).map_err(gif_error)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(gif_error)?;
        Ok(GifEncoder {
            encoder,
            width,
            height,
            fps,
            frames: 0,
            previous: None,
        })
    }

    /// Frames encoded so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Adds one frame (straight-alpha RGBA of the encoder's size; GIF keeps alpha as
    /// opaque or not).
    pub fn push(&mut self, frame: &image::RgbaImage) -> Result<()> {
        if frame.dimensions() != (self.width, self.height) {
            return Err(Error::new(format!(
                "video frame is {}x{}, the GIF {}x{}",
                frame.width(),
                frame.height(),
                self.width,
                self.height
            )));
        }
        // Delays from rounded timestamps, so that rates like 30 fps keep their average.
        let at = |k: u64| ((k * 100) as f64 / self.fps as f64).round() as u64;
        let delay = (at(self.frames + 1) - at(self.frames)) as u16;
        let region = match &self.previous {
            None => Some((0, 0, self.width, self.height)),
            Some(previous) => changed_region(previous, frame),
        };
        let mut gif_frame = match region {
            Some((left, top, width, height)) => {
                let mut rgba = Vec::with_capacity((width * height * 4) as usize);
                for y in top..top + height {
                    for x in left..left + width {
                        let pixel = frame.get_pixel(x, y).0;
                        let unchanged = self
                            .previous
                            .as_ref()
                            .is_some_and(|p| p.get_pixel(x, y).0 == pixel);
                        // Transparent: the pixel shown before stays.
                        let opaque = [pixel[0], pixel[1], pixel[2], 255];
                        rgba.extend_from_slice(if unchanged { &[0, 0, 0, 0] } else { &opaque });
                    }
                }
                let mut f = gif::Frame::from_rgba_speed(
                    width as u16,
                    height as u16,
                    &mut rgba,
                    QUANTISER_SPEED,
                );
                f.left = left as u16;
                f.top = top as u16;
                f
            }
            // Nothing changed: a one-pixel transparent frame carries the delay.
            None => {
                let mut rgba = [0u8; 4];
                gif::Frame::from_rgba_speed(1, 1, &mut rgba, QUANTISER_SPEED)
            }
        };
        gif_frame.delay = delay;
        gif_frame.dispose = gif::DisposalMethod::Keep;
        self.encoder.write_frame(&gif_frame).map_err(gif_error)?;
        self.previous = Some(frame.clone());
        self.frames += 1;
        Ok(())
    }

    /// Ends the GIF and returns its bytes.
    pub fn finish(self) -> Result<Vec<u8>> {
        if self.frames == 0 {
            return Err(Error::new("a video needs at least one frame"));
        }
        self.encoder.into_inner().map_err(gif_error)
    }
}

/// The bounding box (left, top, width, height) of the pixels that differ.
fn changed_region(a: &image::RgbaImage, b: &image::RgbaImage) -> Option<(u32, u32, u32, u32)> {
    let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0, 0);
    for (x, y, pixel) in b.enumerate_pixels() {
        if a.get_pixel(x, y) != pixel {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
    }
    (x0 <= x1).then(|| (x0, y0, x1 - x0 + 1, y1 - y0 + 1))
}

fn gif_error(e: gif::EncodingError) -> Error {
    Error::new(format!("GIF encoding failed: {e}"))
}
