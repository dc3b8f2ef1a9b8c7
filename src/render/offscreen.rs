//! One egui frame drawn off-screen: the context is run on a screen of the requested size and
//! scale, its shapes tessellated and rasterised on the CPU.

use super::raster::{Canvas, TextureStore};
use crate::{files, Error, Result};
use egui::{Color32, Event, RawInput, Rect, TexturesDelta, Vec2, ViewportId};
use std::path::Path;

/// The largest width or height of an off-screen image (a screenshot, a video frame): a
/// frame is drawn in memory at 4 bytes a pixel, 256 MiB at 8192 x 8192 (the default video is
/// 1920 x 1080).
pub const MAX_IMAGE_SIDE_PX: u32 = 8192;

/// Refuses an image size of zero or more than [`MAX_IMAGE_SIDE_PX`] on a side; `what` names
/// it ("size", "screenshot").
pub fn check_image_size(what: &str, size_px: [u32; 2]) -> Result<()> {
    let [width, height] = size_px;
    if width == 0 || height == 0 {
        return Err(Error::invalid(
            what,
            format!("{width}x{height} pixels is empty"),
        ));
    }
    if width > MAX_IMAGE_SIDE_PX || height > MAX_IMAGE_SIDE_PX {
        return Err(Error::invalid(
            what,
            format!(
                "{width}x{height} pixels is more than the limit of {MAX_IMAGE_SIDE_PX} on a side \
                 (a frame is drawn in memory at 4 bytes a pixel)"
            ),
        ));
    }
    Ok(())
}

/// An egui context with its textures, drawing frames off-screen.
///
/// The context lives across frames like a window's does: the font atlas is uploaded once,
/// widget state (scroll, focus, animations) carries over. egui's clock advances by the
/// input's `predicted_dt` (1/60 s) per frame unless the input sets `time`, so a sequence of
/// frames is the same on every run.
pub struct Offscreen {
    context: egui::Context,
    textures: TextureStore,
    /// What the canvas holds before the frame is drawn; transparent by default (a panel's
    /// fill covers it in a full UI).
    pub background: Color32,
}

impl Default for Offscreen {
    fn default() -> Self {
        Offscreen::new()
    }
}

impl Offscreen {
    /// A fresh context (egui's default style and fonts), transparent background.
    pub fn new() -> Offscreen {
        Offscreen::with_context(egui::Context::default())
    }

    /// Draws with a context that is set up already (style, fonts, zoom).
    pub fn with_context(context: egui::Context) -> Offscreen {
        Offscreen {
            context,
            textures: TextureStore::new(),
            background: Color32::TRANSPARENT,
        }
    }

    /// The egui context (to change style or fonts, or read memory between frames).
    pub fn context(&self) -> &egui::Context {
        &self.context
    }

    /// The textures egui has uploaded so far.
    pub fn textures(&self) -> &TextureStore {
        &self.textures
    }

    /// Runs `ui` for one frame on a screen of `size_px` (width, height in pixels) at
    /// `pixels_per_point`, with the given input events, and returns the image (straight alpha).
    pub fn render(
        &mut self,
        size_px: [u32; 2],
        pixels_per_point: f32,
        events: Vec<Event>,
        ui: impl FnMut(&mut egui::Ui),
    ) -> image::RgbaImage {
        let input = RawInput {
            events,
            ..RawInput::default()
        };
        self.render_input(size_px, pixels_per_point, input, ui)
            .to_image()
    }

    /// [`Offscreen::render`] with a whole `RawInput` (time, modifiers, focus...); its screen
    /// rectangle and scale are set from `size_px` and `pixels_per_point`. Returns the canvas
    /// (premultiplied), which can be read pixel by pixel or turned into an image.
    pub fn render_input(
        &mut self,
        size_px: [u32; 2],
        pixels_per_point: f32,
        mut input: RawInput,
        ui: impl FnMut(&mut egui::Ui),
    ) -> Canvas {
        let size_points = Vec2::new(size_px[0] as f32, size_px[1] as f32) / pixels_per_point;
        input.screen_rect = Some(Rect::from_min_size(egui::Pos2::ZERO, size_points));
        input
            .viewports
            .entry(ViewportId::ROOT)
            .or_default()
            .native_pixels_per_point = Some(pixels_per_point);
        let mut output = self.context.run_ui(input, ui);
        let primitives = self
            .context
            .tessellate(std::mem::take(&mut output.shapes), output.pixels_per_point);
        let mut canvas = Canvas::new(size_px, self.background);
        self.textures.apply_set(&output.textures_delta);
        canvas.draw(&primitives, &self.textures, output.pixels_per_point);
        self.textures.apply_free(&output.textures_delta);
        output.textures_delta.clear();
        canvas
    }
}

/// Writes `image` as a PNG file, atomically (temporary name, then rename).
pub fn save_png(image: &image::RgbaImage, path: &Path) -> Result<()> {
    files::write_atomically(path, &encode_png(image)?)
}

/// `image` encoded as PNG bytes.
pub fn encode_png(image: &image::RgbaImage) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            image.as_raw(),
            image.width(),
            image.height(),
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| Error::new(format!("cannot encode PNG: {e}")))?;
    Ok(bytes)
}

/// The rasteriser as the renderer of a frame's output: keeps the textures egui uploads frame
/// after frame (the font atlas) and draws any frame's shapes. The headless workbench draws
/// with it; the snapshot tests wrap it as egui_kittest's renderer (tests/common/kittest.rs).
#[derive(Debug, Clone, Default)]
pub struct OutputRenderer {
    textures: TextureStore,
    /// What the canvas holds before the frame is drawn (transparent, as kittest's wgpu
    /// renderer clears to).
    pub background: Color32,
}

impl OutputRenderer {
    /// A renderer with no textures yet and a transparent background.
    pub fn new() -> OutputRenderer {
        OutputRenderer::default()
    }

    /// Takes a frame's texture changes (and clears them): call it for every frame, so that
    /// any later frame can be drawn.
    pub fn handle_delta(&mut self, delta: &mut TexturesDelta) {
        self.textures.apply_set(delta);
        self.textures.apply_free(delta);
        delta.clear();
    }

    /// Draws `output`, a frame of `context`, at the context's size and scale (straight
    /// alpha).
    pub fn render(
        &mut self,
        context: &egui::Context,
        output: &egui::FullOutput,
    ) -> image::RgbaImage {
        let pixels_per_point = context.pixels_per_point();
        let size = context.content_rect().size() * pixels_per_point;
        let size_px = [size.x.round() as u32, size.y.round() as u32];
        let primitives = context.tessellate(output.shapes.clone(), pixels_per_point);
        let mut canvas = Canvas::new(size_px, self.background);
        canvas.draw(&primitives, &self.textures, pixels_per_point);
        canvas.to_image()
    }
}
