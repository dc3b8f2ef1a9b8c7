//! The CPU rasteriser as egui_kittest's renderer, so that the snapshot tests need no GPU:
//! `Harness::builder().renderer(kittest::Raster::new())`. (The library's renderer has the
//! methods; the trait is kittest's, implemented here for the tests only.)

use elastoss::render::offscreen::OutputRenderer;

/// [`OutputRenderer`] behind egui_kittest's `TestRenderer`.
#[derive(Debug, Clone, Default)]
pub struct Raster(pub OutputRenderer);

impl Raster {
    /// A renderer with no textures yet and a transparent background.
    pub fn new() -> Raster {
        Raster(OutputRenderer::new())
    }
}

impl egui_kittest::TestRenderer for Raster {
    fn handle_delta(&mut self, delta: &mut egui::TexturesDelta) {
        self.0.handle_delta(delta);
    }

    fn render(
        &mut self,
        context: &egui::Context,
        output: &egui::FullOutput,
    ) -> Result<image::RgbaImage, String> {
        Ok(self.0.render(context, output))
    }
}
