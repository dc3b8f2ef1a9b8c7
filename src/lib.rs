//! elastoss: a soft robotic arm, modelled as a discrete Cosserat rod, that throws an
//! object onto a target on the ground, after "Open-loop Control of a Soft Arm in
//! Throwing Tasks".
//!
//! The pieces, each in its own module:
//! - [`scenario`]: the scenario file (every physical number of a throw) and its validation.
//! - [`actuation`]: the six-number actuation set, its spline and time profile.
//! - [`rod`]: the discrete Cosserat rod and its position-Verlet time stepper.
//! - [`throw`]: one throw: wind-up, swing, release, ballistic flight to the ground.

pub mod actuation;
pub mod error;
pub mod rod;
pub mod scenario;
pub mod throw;

pub use error::{Error, Result};
