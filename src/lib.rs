//! elastoss: a soft robotic arm, modelled as a discrete Cosserat rod, that throws an
//! object onto a target on the ground, after "Open-loop Control of a Soft Arm in
//! Throwing Tasks".
//!
//! The pieces, each in its own module:
//! - [`scenario`]: the scenario file (every physical number of a throw) and its validation.
//! - [`actuation`]: the six-number actuation set, its spline and time profile.
//! - [`rod`]: the discrete Cosserat rod and its position-Verlet time stepper.
//! - [`throw`]: one throw: wind-up, swing, release, ballistic flight to the ground.
//! - [`target`]: targets as geometry (a point at any height, a box, walls, a moving target)
//!   judged on the exact flight from a release state.
//! - [`solve`]: bounded L-BFGS and Basin-Hopping, the optimisers of the inverse.
//! - [`reproduce`]: the paper's whole experiment and its report, resumable stage by stage.
//! - [`record`]: Rerun recordings of throws (feature `recording`), and the rod's frames along
//!   a throw (also with `render`).
//! - [`render`]: the 3D scene of a throw drawn with egui (feature `render`: workbench and
//!   videos).
//! - [`app`]: the workbench, its window and its headless runner (feature `workbench`).
//! - [`video`]: demo videos, H.264 MP4 and GIF (feature `video`).
//!
//! Without default features the crate is the core (scenario, actuation, rod, throw, dataset,
//! model, solve, files, plot, reproduce), free of the UI, recording and video crates.

pub mod actuation;
#[cfg(feature = "workbench")]
pub mod app;
pub mod dataset;
pub mod error;
pub mod files;
pub mod identify;
pub mod interrupt;
pub mod learn;
pub mod model;
pub mod parallel;
pub mod plot;
pub mod progress;
#[cfg(feature = "recording")]
pub mod record;
/// Without `recording`, the scene drawing still needs the rod's frames along a throw: the same
/// capture and metrics modules as `record`'s, without the Rerun recordings.
#[cfg(all(feature = "render", not(feature = "recording")))]
pub mod record {
    #[path = "capture.rs"]
    mod capture;
    #[path = "metrics.rs"]
    mod metrics;
    pub use capture::{capture, capture_streamed, Capture, RodFrame};
    pub use metrics::{
        bending_energy_j, control_values, elevation_deg, rod_bending_energy_j, speed_m_s,
        CONTROL_NAMES,
    };
}
#[cfg(feature = "render")]
pub mod render;
pub mod reproduce;
pub mod rod;
pub mod scenario;
pub mod simd;
pub mod solve;
pub mod stages;
pub mod target;
pub mod throw;
#[cfg(feature = "video")]
pub mod video;

pub use error::{Error, ErrorKind, Result};
