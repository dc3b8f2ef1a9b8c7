//! Videos: an egui drawing encoded as H.264 MP4 and as GIF, decoded back with independent
//! code paths (the `mp4` demuxer and OpenH264's decoder; the `gif` decoder).

use egui::{pos2, Color32};
use elastoss::render::offscreen::Offscreen;
use elastoss::video::{VideoFormat, VideoWriter};
use openh264::formats::YUVSource;
use std::path::PathBuf;

const SIZE: [u32; 2] = [160, 96];
const FRAMES: usize = 12;
const FPS: u32 = 24;
const BACKGROUND: Color32 = Color32::from_rgb(30, 40, 60);
const DISC: Color32 = Color32::from_rgb(240, 200, 40);

/// The disc's centre in frame `k`: it moves 8 px to the right per frame.
fn disc_centre(k: usize) -> egui::Pos2 {
    pos2(20.0 + 8.0 * k as f32, 48.0)
}

fn frames() -> Vec<image::RgbaImage> {
    let mut offscreen = Offscreen::new();
    offscreen.background = BACKGROUND;
    (0..FRAMES)
        .map(|k| {
            offscreen.render(SIZE, 1.0, vec![], |ui| {
                ui.painter().circle_filled(disc_centre(k), 12.0, DISC);
            })
        })
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("elastoss-video-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write_video(path: &std::path::Path, format: VideoFormat) {
    let mut writer = VideoWriter::new(path, format, SIZE, FPS).unwrap();
    for frame in frames() {
        writer.push(&frame).unwrap();
    }
    assert_eq!(writer.frames(), FRAMES as u64);
    assert_eq!(writer.finish().unwrap(), path);
}

/// BT.709 limited-range luma of an sRGB colour (the conversion the encoder documents).
fn luma(c: Color32) -> f64 {
    let [r, g, b] = [c.r(), c.g(), c.b()].map(|v| v as f64 / 255.0);
    16.0 + 219.0 * (0.2126 * r + 0.7152 * g + 0.0722 * b)
}

/// One decoded frame's luma plane, row-major, without stride padding.
struct Luma {
    width: usize,
    values: Vec<u8>,
}

impl Luma {
    fn at(&self, x: usize, y: usize) -> f64 {
        self.values[y * self.width + x] as f64
    }
}

#[test]
fn mp4_decodes_to_the_frames_it_was_given() {
    let dir = temp_dir("mp4");
    let path = dir.join("disc.mp4");
    write_video(&path, VideoFormat::Mp4);

    let bytes = std::fs::read(&path).unwrap();
    let mut reader =
        mp4::Mp4Reader::read_header(std::io::Cursor::new(&bytes), bytes.len() as u64).unwrap();
    let (track_id, sps, pps) = {
        let track = reader
            .tracks()
            .values()
            .find(|t| t.media_type().ok() == Some(mp4::MediaType::H264))
            .expect("an H.264 track");
        assert_eq!(
            (track.width() as u32, track.height() as u32),
            (SIZE[0], SIZE[1])
        );
        assert_eq!(track.sample_count() as usize, FRAMES);
        // The track's clock: FRAMES frames at FPS (to the millisecond).
        let seconds = track.duration().as_secs_f64();
        assert!(
            (seconds - FRAMES as f64 / FPS as f64).abs() < 1e-3,
            "duration {seconds} s"
        );
        // The movie header and the track header give the same length, frames / fps exactly
        // (in their own time scales), not a sum of per-frame durations rounded to 1 ms.
        let movie_timescale = reader.moov.mvhd.timescale as u64;
        assert_eq!(
            reader.moov.mvhd.duration * FPS as u64,
            FRAMES as u64 * movie_timescale,
            "movie header: {} ticks of 1/{movie_timescale} s",
            reader.moov.mvhd.duration
        );
        assert_eq!(
            track.trak.tkhd.duration * FPS as u64,
            FRAMES as u64 * movie_timescale,
            "track header"
        );
        assert!(
            (track.frame_rate() - FPS as f64).abs() < 1e-6,
            "frame rate {}",
            track.frame_rate()
        );
        (
            track.track_id(),
            track.sequence_parameter_set().unwrap().to_vec(),
            track.picture_parameter_set().unwrap().to_vec(),
        )
    };
    // A baseline-profile SPS (profile_idc 66) from the avcC box.
    assert_eq!(sps[0] & 0x1f, 7, "SPS NAL type");
    assert_eq!(sps[1], 66, "profile_idc");

    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let mut decoded = Vec::new();
    let mut keep = |yuv: &openh264::decoder::DecodedYUV<'_>| {
        let (w, h) = yuv.dimensions();
        assert_eq!((w as u32, h as u32), (SIZE[0], SIZE[1]));
        let stride = yuv.strides().0;
        let values = (0..h)
            .flat_map(|y| yuv.y()[y * stride..y * stride + w].to_vec())
            .collect();
        decoded.push(Luma { width: w, values });
    };
    for i in 1..=FRAMES as u32 {
        let sample = reader.read_sample(track_id, i).unwrap().expect("sample");
        // MP4 samples are length-prefixed NAL units; the decoder reads Annex B start codes,
        // with the parameter sets in front of the first picture.
        let mut annex_b = Vec::new();
        if i == 1 {
            for ps in [&sps, &pps] {
                annex_b.extend_from_slice(&[0, 0, 0, 1]);
                annex_b.extend_from_slice(ps);
            }
        }
        let mut rest = &sample.bytes[..];
        while rest.len() >= 4 {
            let n = u32::from_be_bytes(rest[..4].try_into().unwrap()) as usize;
            annex_b.extend_from_slice(&[0, 0, 0, 1]);
            annex_b.extend_from_slice(&rest[4..4 + n]);
            rest = &rest[4 + n..];
        }
        assert!(rest.is_empty(), "sample {i} has trailing bytes");
        if let Some(yuv) = decoder.decode(&annex_b).unwrap() {
            keep(&yuv);
        }
    }
    for yuv in decoder.flush_remaining().unwrap() {
        keep(&yuv);
    }
    assert_eq!(decoded.len(), FRAMES, "decoded frames");

    // Lossy: ±6 luma levels of the documented BT.709 conversion on flat areas (the encoder
    // at this bit rate keeps flat colour within a few levels).
    for (k, frame) in decoded.iter().enumerate() {
        let c = disc_centre(k);
        let disc = frame.at(c.x as usize, c.y as usize);
        let background = frame.at(150, 8);
        assert!(
            (disc - luma(DISC)).abs() <= 6.0,
            "frame {k}: disc luma {disc}"
        );
        assert!(
            (background - luma(BACKGROUND)).abs() <= 6.0,
            "frame {k}: background luma {background}"
        );
    }
    // Consecutive frames differ where the disc moved: its old centre is background now.
    for k in 1..FRAMES {
        let old = disc_centre(k - 1);
        let (x, y) = (old.x as usize - 9, old.y as usize);
        let before = decoded[k - 1].at(x, y);
        let after = decoded[k].at(x, y);
        assert!(
            (before - after).abs() > 40.0,
            "frame {k}: pixel ({x}, {y}) went from {before} to {after}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn gif_decodes_to_the_frames_it_was_given() {
    let dir = temp_dir("gif");
    let path = dir.join("disc.gif");
    write_video(&path, VideoFormat::Gif);

    let sources = frames();
    let file = std::fs::File::open(&path).unwrap();
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(file).unwrap();
    assert_eq!(
        (decoder.width() as u32, decoder.height() as u32),
        (SIZE[0], SIZE[1])
    );
    // Compose each frame over the previous ones (the frames use "keep" and transparency).
    let mut screen = vec![0u8; (SIZE[0] * SIZE[1] * 4) as usize];
    let mut count = 0;
    let mut total_delay = 0u32;
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        for y in 0..frame.height as usize {
            for x in 0..frame.width as usize {
                let src = &frame.buffer[(y * frame.width as usize + x) * 4..][..4];
                if src[3] != 0 {
                    let (sx, sy) = (x + frame.left as usize, y + frame.top as usize);
                    let i = (sy * SIZE[0] as usize + sx) * 4;
                    screen[i..i + 4].copy_from_slice(src);
                }
            }
        }
        total_delay += frame.delay as u32;
        // The shown picture is the source frame up to quantisation: mean channel error
        // below 4 levels of 255 (flat colours exact, anti-aliased edges approximated).
        let source = &sources[count];
        let error: f64 = screen
            .iter()
            .zip(source.as_raw())
            .map(|(&a, &b)| (a as f64 - b as f64).abs())
            .sum::<f64>()
            / screen.len() as f64;
        assert!(error < 4.0, "frame {count}: mean error {error}");
        count += 1;
    }
    assert_eq!(count, FRAMES);
    // Hundredths of a second: 12 frames at 24 fps last 0.5 s.
    assert_eq!(total_delay, 50);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn odd_sizes_and_gif_rates_are_refused_naming_the_field() {
    let dir = temp_dir("refused");
    let path = dir.join("odd.mp4");
    let err = VideoWriter::new(&path, VideoFormat::Mp4, [161, 96], 30)
        .err()
        .expect("odd width refused");
    assert!(err.message().starts_with("size_px:"), "{err}");
    assert!(err.message().contains("161x96"), "{err}");
    let err = VideoWriter::new(&path, VideoFormat::Mp4, [160, 95], 30)
        .err()
        .expect("odd height refused");
    assert!(err.message().starts_with("size_px:"), "{err}");
    let err = VideoWriter::new(&dir.join("fast.gif"), VideoFormat::Gif, SIZE, 60)
        .err()
        .expect("60 fps GIF refused");
    assert!(err.message().starts_with("fps:"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A video given up half way (interrupted, failed) leaves no file.
#[test]
fn unfinished_video_leaves_no_file() {
    let dir = temp_dir("unfinished");
    let path = dir.join("half.mp4");
    let mut writer = VideoWriter::new(&path, VideoFormat::Mp4, SIZE, FPS).unwrap();
    for frame in frames().iter().take(3) {
        writer.push(frame).unwrap();
    }
    drop(writer);
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

fn elastoss(args: &[&str]) -> (bool, String, String) {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_elastoss"))
        .args(args)
        .env("ELASTOSS_QUIET", "1")
        .output()
        .expect("the binary runs");
    (
        output.status.success(),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// `elastoss video`: two throws on the shipped model, a small MP4 whose sample count is the
/// frame count the command reports, and an error per throw from the simulated landing.
#[test]
fn video_command_writes_the_frames_it_reports() {
    let dir = temp_dir("cli");
    let out = dir.join("demo.mp4");
    let (ok, stdout, stderr) = elastoss(&[
        "video",
        "--targets",
        "0.6,0.45; -0.5,0.8",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "160x96",
        "--fps",
        "10",
        "--slowmo",
        "1",
        "--camera",
        "side",
        "--json",
    ]);
    assert!(ok, "video failed: {stderr}");
    // Progress only: the encoder's own messages stay out of the user's terminal.
    assert!(
        !stderr.contains("OpenH264"),
        "encoder noise on stderr: {stderr}"
    );
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(json["path"].as_str(), out.to_str());
    let frames = json["frames"].as_u64().unwrap();
    let throws = json["throws"].as_array().unwrap();
    assert_eq!(throws.len(), 2);
    for t in throws {
        // The shipped model aims within centimetres of a reachable goal.
        let error = t["error_mm"].as_f64().unwrap();
        assert!(error.is_finite() && error < 100.0, "error {error} mm");
    }
    let bytes = std::fs::read(&out).unwrap();
    let reader =
        mp4::Mp4Reader::read_header(std::io::Cursor::new(&bytes), bytes.len() as u64).unwrap();
    let track = reader.tracks().values().next().unwrap();
    assert_eq!(track.sample_count() as u64, frames);
    assert_eq!((track.width(), track.height()), (160, 96));
    // Nothing else left beside it (no temporary file).
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `elastoss video` with targets off the ground: a box and a point at a height, a wall
/// standing; the throws are reported with their kind and how they met the target (inside the
/// box's walls, over the wall).
#[test]
fn video_command_throws_at_boxes_and_points_over_walls() {
    let dir = temp_dir("cli-box");
    let out = dir.join("box.mp4");
    let (ok, stdout, stderr) = elastoss(&[
        "video",
        "--box",
        "0.9,0.2,-1.35,0.14,0.14,0.1",
        "--target",
        "0.7,-0.4,-1.2",
        "--wall",
        "0.55,-0.2,0.55,0.7,0.35",
        "--out",
        out.to_str().unwrap(),
        "--size",
        "160x96",
        "--fps",
        "10",
        "--slowmo",
        "1",
        "--json",
    ]);
    assert!(ok, "video failed: {stderr}");
    let json: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let throws = json["throws"].as_array().unwrap();
    let kinds: Vec<&str> = throws.iter().map(|t| t["kind"].as_str().unwrap()).collect();
    // The points are thrown before the boxes.
    assert_eq!(kinds, ["point", "box"]);
    for t in throws {
        let meeting = &t["meeting"];
        assert_eq!(meeting["clear"], true, "{t}");
        // The release model's held-out landings are 1.4 mm off on average.
        assert!(t["error_mm"].as_f64().unwrap() < 20.0, "{t}");
    }
    let the_box = &throws[1];
    assert!(the_box["meeting"]["box_clearance_mm"][0].as_f64().unwrap() > 0.0);
    assert!(the_box["meeting"]["wall_clearance_mm"][0].as_f64().unwrap() > 0.0);
    // It came to rest on the box's floor.
    assert_eq!(the_box["landing"][2].as_f64(), Some(-1.35));
    assert!(out.is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn video_command_refuses_bad_flags_in_one_line() {
    let dir = temp_dir("cli-bad");
    let out = dir.join("x.mp4");
    let out = out.to_str().unwrap();
    for (args, expected) in [
        (vec!["--size", "161x96"], "--size:"),
        (vec!["--size", "wide"], "--size:"),
        (vec!["--camera", "drone"], "--camera:"),
        (vec!["--slowmo", "0"], "--slowmo:"),
        (vec!["--gif"], "--out:"),
    ] {
        let mut all = vec!["video", "--targets", "0.6,0.45", "--out", out];
        all.extend(args.iter().copied());
        let (ok, stdout, stderr) = elastoss(&all);
        assert!(!ok, "{all:?} should fail");
        assert!(stdout.is_empty(), "{all:?}: {stdout}");
        assert_eq!(stderr.lines().count(), 1, "{all:?}: {stderr}");
        assert!(stderr.contains(expected), "{all:?}: {stderr}");
    }
    let (ok, _, stderr) = elastoss(&["video", "--out", out]);
    assert!(!ok && stderr.contains("--targets:"), "{stderr}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}
