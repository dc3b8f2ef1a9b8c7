//! Pictures of throws drawn with egui, and off-screen images of egui drawings without a GPU:
//! the workbench's screenshots, its snapshot tests and the demo videos all come from one CPU
//! rasteriser of egui's tessellated output, so they are the same pixels on every machine.
//!
//! - [`camera`] and [`scene`]: the 3D scene of a throw, drawn with egui shapes through an
//!   orbit camera (the workbench's viewport and the videos' frames).
//! - [`raster`]: the rasteriser ([`raster::Canvas`]) and the texture store it samples.
//! - [`offscreen`]: an egui context run for one frame at a given size and scale, rasterised
//!   ([`offscreen::Offscreen`]), PNG files, and the rasteriser as the renderer of a frame's
//!   output ([`offscreen::OutputRenderer`], which the snapshot tests give egui_kittest).

pub mod camera;
pub mod offscreen;
pub mod raster;
pub mod scene;
