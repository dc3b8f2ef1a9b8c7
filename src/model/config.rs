//! Training's configuration and its record: what is asked of a training run and what it did
//! (together, the model file's `training` object).

use super::activation::Activation;
use super::normalization::NormalizationKind;
use crate::error::{Error, Result};
use std::str::FromStr;

/// The most epochs a training may run: the paper's run 2500, and each epoch is a pass over
/// every training row.
pub const MAX_EPOCHS: usize = 1_000_000;

/// The most networks in an ensemble: each member is a whole training, and the averaged
/// network has members x units hidden units (the shipped model has 8).
pub const MAX_MEMBERS: usize = 256;

/// The most hidden units of a network: the paper compares 64 and 128, and a layer's weights
/// are units x inputs numbers in memory and in the model file.
pub const MAX_UNITS: usize = 65_536;

/// Hyper-parameters. [`Default`] gives the paper's (Table 1) and its best model (64 ReLU, z-score).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// Hidden units (the paper compares 64 and 128).
    pub units: usize,
    /// Hidden activation.
    pub activation: Activation,
    /// Input normalisation (outputs are always z-scored).
    pub normalization: NormalizationKind,
    /// Seeds initialisation, the validation carve-out and the per-epoch shuffles.
    pub seed: u64,
    /// Adam's step size.
    pub learning_rate: f64,
    /// Rows per gradient step (the last batch of an epoch may be smaller).
    pub batch_size: usize,
    /// Upper bound on epochs.
    pub max_epochs: usize,
    /// Early stopping: stop after this many epochs without a lower validation loss. The default
    /// 100 rather than 50: with a constant Adam step the validation loss wanders by about 10 %
    /// from epoch to epoch on its slow final descent, and 50 stopped there too early
    /// (mean held-out error 4 % worse on the synthetic benchmark, half the training time).
    pub patience: usize,
    /// Share of the given rows held out for early stopping, in (0, 1).
    pub validation_fraction: f64,
    /// Decay per gradient step of the exponential moving average of the weights (Polyak
    /// averaging) that is validated, kept as the best and returned; 0 uses the raw weights.
    /// Adam with a constant step leaves the raw weights jittering around the minimum, which
    /// makes the validation loss wander by about 8 % from epoch to epoch (scikit-learn's too),
    /// so patience stopped on noise, early and at a random epoch; the average (0.999: a memory
    /// of about 1000 steps, 1.5 epochs of the paper grid) moves by about 0.1 % per epoch and
    /// stops on the real plateau.
    pub weight_average_decay: f64,
    /// Adam's step at the last epoch: the step follows a cosine from `learning_rate` down to
    /// this over `max_epochs` (`None`: constant, the paper's). A constant step leaves the
    /// weights jittering at a noise floor set by the step; annealing it lets them settle.
    pub final_learning_rate: Option<f64>,
    /// Networks trained and averaged into one (an ensemble; 1: a single network). Members
    /// share the training and validation rows and differ in their initial weights and
    /// shuffles; their mean is itself one network of `members x units` hidden units
    /// ([`super::Model::average`]), so the file format does not change.
    pub members: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            units: 64,
            activation: Activation::Relu,
            normalization: NormalizationKind::Zscore,
            seed: 0,
            learning_rate: 1e-3,
            batch_size: 64,
            max_epochs: 2500,
            patience: 100,
            validation_fraction: 0.1,
            weight_average_decay: 0.999,
            final_learning_rate: None,
            members: 1,
        }
    }
}

impl TrainConfig {
    /// Refuses meaningless settings, naming the field.
    pub fn validate(&self) -> Result<()> {
        if self.units == 0 {
            return Err(Error::new("units: must be at least 1"));
        }
        if self.units > MAX_UNITS {
            return Err(Error::invalid(
                "units",
                format!(
                    "{} is more than the limit of {MAX_UNITS} (a layer's weights are units x \
                     inputs numbers; the paper compares 64 and 128)",
                    self.units
                ),
            ));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(Error::new(format!(
                "learning_rate: must be a finite number > 0, got {}",
                self.learning_rate
            )));
        }
        if self.members == 0 {
            return Err(Error::new("members: must be at least 1"));
        }
        if self.members > MAX_MEMBERS {
            return Err(Error::invalid(
                "members",
                format!(
                    "{} is more than the limit of {MAX_MEMBERS} (each member is a whole \
                     training; the shipped model has 8)",
                    self.members
                ),
            ));
        }
        if self.batch_size == 0 {
            return Err(Error::new("batch_size: must be at least 1"));
        }
        if self.max_epochs == 0 {
            return Err(Error::new("max_epochs: must be at least 1"));
        }
        if self.max_epochs > MAX_EPOCHS {
            return Err(Error::invalid(
                "max_epochs",
                format!(
                    "{} is more than the limit of {MAX_EPOCHS} (each epoch is a pass over every \
                     training row; the paper's training stops by 2500)",
                    self.max_epochs
                ),
            ));
        }
        if self.patience == 0 {
            return Err(Error::new("patience: must be at least 1"));
        }
        if !(self.weight_average_decay >= 0.0 && self.weight_average_decay < 1.0) {
            return Err(Error::new(format!(
                "weight_average_decay: must be in [0, 1), got {}",
                self.weight_average_decay
            )));
        }
        if let Some(last) = self.final_learning_rate {
            if !(last.is_finite() && last > 0.0 && last <= self.learning_rate) {
                return Err(Error::new(format!(
                    "final_learning_rate: must be a finite number in (0, learning_rate = {}], got {last}",
                    self.learning_rate
                )));
            }
        }
        if !(self.validation_fraction > 0.0 && self.validation_fraction < 1.0) {
            return Err(Error::new(format!(
                "validation_fraction: must be in (0, 1), got {}",
                self.validation_fraction
            )));
        }
        Ok(())
    }
}

/// Why training stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The validation loss did not improve for `patience` epochs.
    Patience,
    /// `max_epochs` were run.
    MaxEpochs,
    /// The stop flag was raised from outside (e.g. Ctrl-C).
    Interrupted,
}

impl StopReason {
    /// The name written in model files.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Patience => "patience",
            StopReason::MaxEpochs => "max_epochs",
            StopReason::Interrupted => "interrupted",
        }
    }
}

impl FromStr for StopReason {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        [
            StopReason::Patience,
            StopReason::MaxEpochs,
            StopReason::Interrupted,
        ]
        .into_iter()
        .find(|r| r.name() == s)
        .ok_or_else(|| {
            Error::new(format!(
                "unknown \"{s}\" (expected patience, max_epochs or interrupted)"
            ))
        })
    }
}

/// How a model was trained: the configuration and what happened (the file's `training` object).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingInfo {
    /// The configuration used.
    pub config: TrainConfig,
    /// Rows used for the gradient steps.
    pub train_rows: usize,
    /// Rows held out for early stopping.
    pub validation_rows: usize,
    /// Epochs run.
    pub epochs: usize,
    /// The epoch (1-based) whose weights were kept.
    pub best_epoch: usize,
    /// Validation MSE (on z-scored outputs) of the kept weights.
    pub best_validation_loss: f64,
    /// Why training stopped.
    pub stop_reason: StopReason,
    /// Wall-clock seconds of the training loop.
    pub seconds: f64,
}
