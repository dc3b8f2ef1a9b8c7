//! elastoss: a soft robotic arm, modelled as a discrete Cosserat rod, that throws an
//! object onto a target on the ground, after "Open-loop Control of a Soft Arm in
//! Throwing Tasks".
//!
//! The pieces, each in its own module:
//! - [`scenario`]: the scenario file (every physical number of a throw) and its validation.
//! - [`actuation`]: the six-number actuation set, its spline and time profile.
//! - [`rod`]: the discrete Cosserat rod and its position-Verlet time stepper.
//! - [`throw`]: one throw: wind-up, swing, release, ballistic flight to the ground.
//! - [`solve`]: bounded L-BFGS and Basin-Hopping, the optimisers of the inverse.
//! - [`reproduce`]: the paper's whole experiment and its report, resumable stage by stage.
//! - [`render`]: the 3D scene of a throw drawn with egui (workbench and videos).
//! - [`app`]: the workbench, its window and its headless runner.

pub mod actuation;
pub mod app;
pub mod cli;
pub mod dataset;
pub mod error;
pub mod files;
pub mod interrupt;
pub mod learn;
pub mod model;
pub mod parallel;
pub mod plot;
pub mod progress;
pub mod record;
pub mod render;
pub mod reproduce;
pub mod rod;
pub mod scenario;
pub mod solve;
pub mod stages;
pub mod throw;
pub mod video;

pub use error::{Error, ErrorKind, Result};
