//! H.264 in MP4: frames encoded by OpenH264 (built from its bundled C++ source), muxed by the
//! `mp4` crate into a file that browsers and players open: constrained-baseline H.264,
//! YUV 4:2:0 (BT.709, limited range, signalled in the stream's VUI), one sample per frame
//! at a constant rate, the parameter sets in the `avcC` box, a key frame every two seconds (for seeking).
//!
//! The file is built in memory (a 10 s 1080p video is ~10 MB) and written atomically by the
//! caller, so an interrupted or failed encode leaves no partial file.

use super::yuv::rgba_to_i420;
use crate::{Error, Result};
use openh264::encoder::{
    BitRate, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, RateControlMode,
    UsageType, VuiConfig,
};
use openh264::formats::YUVBuffer;
use openh264::OpenH264API;
use std::io::Cursor;

/// Ticks per second of the MP4 track clock: 1000 per frame at the video's rate.
const TICKS_PER_FRAME: u32 = 1000;

/// NAL unit types (H.264 Table 7-1) that go into `avcC` rather than the samples.
const NAL_SPS: u8 = 7;
const NAL_PPS: u8 = 8;

/// An H.264 MP4 being encoded, frame by frame.
pub struct Mp4Encoder {
    encoder: Encoder,
    width: usize,
    height: usize,
    fps: u32,
    frames: u64,
    /// Created at the first frame, when the encoder has produced the parameter sets.
    muxer: Option<mp4::Mp4Writer<Cursor<Vec<u8>>>>,
}

impl Mp4Encoder {
    /// An encoder for frames of `size_px` (both even) at `fps` frames per second.
    pub fn new(size_px: [u32; 2], fps: u32) -> Result<Mp4Encoder> {
        let [width, height] = size_px;
        check_even_size(size_px)?;
        if fps == 0 {
            return Err(Error::invalid("fps", "must be at least 1"));
        }
        // ~0.1 bit per pixel per frame: 1080p60 at ~12 Mbit/s, crisp for flat-shaded
        // drawings with text; the rate control keeps it near that.
        let bits_per_second = (width as f64 * height as f64 * fps as f64 * 0.1) as u32;
        let config = EncoderConfig::new()
            .bitrate(BitRate::from_bps(bits_per_second.max(100_000)))
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .rate_control_mode(RateControlMode::Bufferbased)
            // Every frame is kept: the video's timing is one sample per frame.
            .skip_frames(false)
            .usage_type(UsageType::ScreenContentRealTime)
            // Not available for screen content: OpenH264 turns them off with a warning on stderr.
            .adaptive_quantization(false)
            .background_detection(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(2 * fps))
            .vui(VuiConfig::bt709());
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
            .map_err(|e| Error::new(format!("cannot start the H.264 encoder: {e}")))?;
        Ok(Mp4Encoder {
            encoder,
            width: width as usize,
            height: height as usize,
            fps,
            frames: 0,
            muxer: None,
        })
    }

    /// Frames encoded so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Encodes one frame (straight-alpha RGBA of the encoder's size).
    pub fn push(&mut self, frame: &image::RgbaImage) -> Result<()> {
        if (frame.width() as usize, frame.height() as usize) != (self.width, self.height) {
            return Err(Error::new(format!(
                "video frame is {}x{}, the video {}x{}",
                frame.width(),
                frame.height(),
                self.width,
                self.height
            )));
        }
        let yuv = YUVBuffer::from_vec(
            rgba_to_i420(frame.as_raw(), self.width, self.height),
            self.width,
            self.height,
        );
        let bitstream = self
            .encoder
            .encode(&yuv)
            .map_err(|e| Error::new(format!("H.264 encoding failed: {e}")))?;
        let mut sps = None;
        let mut pps = None;
        let mut sample = Vec::new();
        for l in 0..bitstream.num_layers() {
            let Some(layer) = bitstream.layer(l) else {
                continue;
            };
            for n in 0..layer.nal_count() {
                let Some(nal) = layer.nal_unit(n).map(strip_start_code) else {
                    continue;
                };
                match nal.first().map(|b| b & 0x1f) {
                    Some(NAL_SPS) => sps = Some(nal.to_vec()),
                    Some(NAL_PPS) => pps = Some(nal.to_vec()),
                    Some(_) => {
                        // MP4 samples hold NAL units with a 4-byte big-endian length.
                        sample.extend_from_slice(&(nal.len() as u32).to_be_bytes());
                        sample.extend_from_slice(nal);
                    }
                    None => {}
                }
            }
        }
        // Only an IDR picture lets a player start decoding there.
        let is_sync = matches!(bitstream.frame_type(), FrameType::IDR);
        if sample.is_empty() {
            return Err(Error::new(format!(
                "H.264 encoder produced no picture for frame {}",
                self.frames
            )));
        }
        if self.muxer.is_none() {
            let (Some(sps), Some(pps)) = (sps, pps) else {
                return Err(Error::new(
                    "H.264 encoder gave no parameter sets with its first frame",
                ));
            };
            self.muxer = Some(self.start_muxer(sps, pps)?);
        }
        let muxer = self.muxer.as_mut().expect("started above");
        muxer
            .write_sample(
                1,
                &mp4::Mp4Sample {
                    start_time: self.frames * TICKS_PER_FRAME as u64,
                    duration: TICKS_PER_FRAME,
                    rendering_offset: 0,
                    is_sync,
                    bytes: sample.into(),
                },
            )
            .map_err(mp4_error)?;
        self.frames += 1;
        Ok(())
    }

    fn start_muxer(&self, sps: Vec<u8>, pps: Vec<u8>) -> Result<mp4::Mp4Writer<Cursor<Vec<u8>>>> {
        let brand = |s: &[u8; 4]| mp4::FourCC::from(*s);
        let config = mp4::Mp4Config {
            major_brand: brand(b"isom"),
            minor_version: 512,
            compatible_brands: vec![
                brand(b"isom"),
                brand(b"iso2"),
                brand(b"avc1"),
                brand(b"mp41"),
            ],
            // The track's own clock: the mp4 crate converts every frame's duration to the
            // movie's time scale and adds them up, so a coarser scale would round each frame
            // (1000/60 ms) and shorten the header's length.
            timescale: self.fps * TICKS_PER_FRAME,
        };
        let mut muxer =
            mp4::Mp4Writer::write_start(Cursor::new(Vec::new()), &config).map_err(mp4_error)?;
        muxer
            .add_track(&mp4::TrackConfig {
                track_type: mp4::TrackType::Video,
                timescale: self.fps * TICKS_PER_FRAME,
                language: "und".to_string(),
                media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
                    width: self.width as u16,
                    height: self.height as u16,
                    seq_param_set: sps,
                    pic_param_set: pps,
                }),
            })
            .map_err(mp4_error)?;
        Ok(muxer)
    }

    /// Ends the stream and returns the MP4 file's bytes.
    pub fn finish(self) -> Result<Vec<u8>> {
        let Some(mut muxer) = self.muxer else {
            return Err(Error::new("a video needs at least one frame"));
        };
        muxer.write_end().map_err(mp4_error)?;
        Ok(muxer.into_writer().into_inner())
    }
}

/// Refuses sizes H.264 4:2:0 cannot hold (the field `size_px`).
pub fn check_even_size(size_px: [u32; 2]) -> Result<()> {
    let [width, height] = size_px;
    if width == 0 || height == 0 || !width.is_multiple_of(2) || !height.is_multiple_of(2) {
        return Err(Error::invalid(
            "size_px",
            format!("{width}x{height} cannot be encoded, H.264 with 4:2:0 colour needs an even, non-zero width and height"),
        ));
    }
    if width > u16::MAX as u32 || height > u16::MAX as u32 {
        return Err(Error::invalid(
            "size_px",
            format!("{width}x{height} is too large"),
        ));
    }
    Ok(())
}

/// A NAL unit without its Annex B start code (00 00 01 or 00 00 00 01).
fn strip_start_code(nal: &[u8]) -> &[u8] {
    if nal.starts_with(&[0, 0, 0, 1]) {
        &nal[4..]
    } else if nal.starts_with(&[0, 0, 1]) {
        &nal[3..]
    } else {
        nal
    }
}

fn mp4_error(e: mp4::Error) -> Error {
    Error::new(format!("MP4 muxing failed: {e}"))
}
