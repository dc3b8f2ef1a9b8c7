//! Colours and sizes of the scene, in one place so that it reads well as a whole: the rod is
//! drawn at its true radius, markers are a little larger so that they stay visible from a
//! camera that frames the whole workspace (several metres).

use re_sdk_types::components::Color;
use re_sdk_types::datatypes::Rgba32;

const fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color(Rgba32::from_rgb(r, g, b))
}

pub const GROUND: Color = rgb(0xe4, 0xe0, 0xd8);
pub const GRID: Color = rgb(0xa8, 0xa4, 0x9c);
pub const BASE: Color = rgb(0x40, 0x40, 0x48);
pub const ROD: Color = rgb(0x2f, 0x6f, 0xb5);
pub const ROD_TIP: Color = rgb(0x1b, 0x3f, 0x6a);
pub const OBJECT: Color = rgb(0xf0, 0x8a, 0x24);
pub const FLIGHT: Color = rgb(0xf0, 0xa8, 0x5c);
pub const RELEASE: Color = rgb(0xc9, 0x2c, 0x9c);
pub const TARGET: Color = rgb(0xd6, 0x27, 0x28);
pub const LANDING: Color = rgb(0x2c, 0xa0, 0x2c);

/// Half the thickness of the ground slab, whose top face is the ground plane.
pub const GROUND_THICKNESS_M: f32 = 0.01;
pub const GRID_RADIUS_M: f32 = 0.004;
pub const OBJECT_RADIUS_M: f32 = 0.045;
pub const MARKER_RADIUS_M: f32 = 0.05;
pub const RELEASE_RADIUS_M: f32 = 0.035;
pub const FLIGHT_RADIUS_M: f32 = 0.01;
pub const ARROW_RADIUS_M: f32 = 0.015;
/// The velocity arrow is the distance covered in this time (1.7 m/s -> 0.34 m), so that it
/// stays on the scale of the arm; its label gives the speed.
pub const VELOCITY_ARROW_S: f64 = 0.2;
/// Points on the drawn flight path (a parabola: 64 segments are smooth at any zoom).
pub const FLIGHT_SAMPLES: usize = 64;

// The time series. The control values about d1 (a1..a3) are blues and those about d2
// (b1..b3) oranges, darker further along the arm, so that a plot of all six reads by group.
pub const TIP_SPEED: Color = ROD;
pub const BENDING_ENERGY: Color = rgb(0x1f, 0x9e, 0x89);
pub const CONTROLS: [Color; 6] = [
    rgb(0x7f, 0xb8, 0xe6),
    rgb(0x3a, 0x7d, 0xc4),
    rgb(0x1b, 0x3f, 0x8a),
    rgb(0xf5, 0xb0, 0x6b),
    rgb(0xe0, 0x70, 0x24),
    rgb(0x9c, 0x42, 0x0c),
];
/// Line width of the time series, in UI points.
pub const SERIES_WIDTH: f32 = 1.5;
/// Size of the one-point markers (release, error), in UI points.
pub const SERIES_MARKER: f32 = 6.0;
