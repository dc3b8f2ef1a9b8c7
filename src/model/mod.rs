//! The direct model of the paper: a one-hidden-layer network from the 12 actuation numbers
//! (tau_ru, tau) to the landing point, its training, its file and its fast inference.
//!
//! - [`train`] fits a [`Model`] with Adam and early stopping ([`TrainConfig`] holds the paper's
//!   hyper-parameters); [`split_rows`] / [`Split`] give the deterministic train/test split.
//! - [`landing_errors`] measures mean and max landing error in mm on given rows.
//! - [`Model::save`] / [`Model::load`] read and write the `elastoss-mlp/1` JSON file.
//! - [`Predictor`] evaluates the model and its 3x6 Jacobian with respect to tau for the solver.
//! - [`InverseModel`]: the same network the other way, goal (x, y) -> tau ([`fit_inverse`]).
//! - [`ReleaseModel`]: actuation -> release state, whose exact flight reaches any target.
//! - [`Network`] is what both are made of (layers, normalisations, provenance); the file layer
//!   (`io`) reads and writes either through serde with the JSON path in every error.

mod activation;
mod adam;
mod config;
mod fit;
mod inference;
mod inverse;
mod io;
mod kernel;
mod metrics;
mod mlp;
mod network;
mod normalization;
mod release;
mod split;
mod sweep;
mod train;

pub use activation::Activation;
pub use adam::{BETA1, BETA2, EPSILON};
pub use config::{StopReason, TrainConfig, TrainingInfo, MAX_EPOCHS, MAX_MEMBERS, MAX_UNITS};
pub use fit::{
    fit, fit_with_threads, label, sweep_configurations, SHIPPED_MODEL_JSON, TEST_FRACTION,
};
pub use inference::Predictor;
pub use inverse::{
    fit_inverse, inverse_rows, train_inverse, InverseCheck, InverseModel, InverseRows,
    SHIPPED_INVERSE_JSON,
};
pub use io::{Direction, MODEL_FORMAT};
pub use metrics::{landing_errors, LandingErrors};
pub use mlp::Model;
pub use network::{ArmChoice, Dense, Metrics, Network, TrainedOn};
pub use normalization::{Normalization, NormalizationKind};
pub use release::{
    dataset_region_at, fit_release, highest_apex_of_states, region_of_states, release_state,
    ReleaseModel,
};
pub use split::{split_rows, Split, SPLIT_FORMAT};
pub use sweep::{run_sweep, run_sweep_in, sweep_figure, Sweep, SweepResult};
pub use train::{learning_rate_at, train, train_member, EpochBar, EpochProgress};

/// Network inputs: tau_ru a1, a2, a3, b1, b2, b3, then tau a1, a2, a3, b1, b2, b3.
pub const INPUTS: usize = 12;
/// Network outputs: landing x, y, z.
pub const OUTPUTS: usize = 3;
/// The forward actuation values the solver varies (tau_ru = -tau).
pub const TAU: usize = 6;
/// A goal on the ground: landing x, y (the inverse model's inputs).
pub const GOAL: usize = 2;
/// The release state: position x, y, z and velocity vx, vy, vz (the release model's outputs).
pub const RELEASE: usize = 6;
