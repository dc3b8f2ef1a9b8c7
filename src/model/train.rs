//! Training as in the paper: MSE on z-scored outputs, Adam, mini-batches, early stopping.

use super::adam::Adam;
use super::config::{StopReason, TrainConfig, TrainingInfo};
use super::kernel::{self, Data, Layout, Scratch, F};
use super::mlp::Model;
use super::network::{Dense, Network};
use super::normalization::{Normalization, NormalizationKind};
use super::{INPUTS, OUTPUTS};
use crate::error::{Error, Result};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Adam's step for `epoch` (from 1): constant, or the cosine of
/// [`TrainConfig::final_learning_rate`].
pub fn learning_rate_at(config: &TrainConfig, epoch: usize) -> f64 {
    match config.final_learning_rate {
        None => config.learning_rate,
        Some(last) => {
            let progress = if config.max_epochs > 1 {
                (epoch.saturating_sub(1)) as f64 / (config.max_epochs - 1) as f64
            } else {
                1.0
            };
            last + (config.learning_rate - last)
                * 0.5
                * (1.0 + (std::f64::consts::PI * progress).cos())
        }
    }
}

/// What the progress callback is told after each epoch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochProgress {
    /// The epoch just finished, from 1.
    pub epoch: usize,
    /// The configured maximum.
    pub max_epochs: usize,
    /// Mean squared error (z-scored outputs) over the epoch's batches, as they were trained.
    pub train_loss: f64,
    /// Mean squared error on the validation rows after the epoch.
    pub validation_loss: f64,
    /// The epoch with the lowest validation loss so far (0: the initial weights).
    pub best_epoch: usize,
    /// That lowest validation loss.
    pub best_validation_loss: f64,
}

/// Trains the direct model on `inputs` (tau_ru, tau) and landing `targets` (the training rows
/// only: hold the test rows out before, see [`super::split_rows`]).
///
/// - Normalisation is fitted on all given rows: inputs by `config.normalization`, outputs z-score.
/// - A `validation_fraction` of the rows (at least one) is carved out at random by the seed and
///   never trained on; the rest are shuffled every epoch and walked in batches of `batch_size`.
/// - Weights start Glorot/Xavier uniform (limit sqrt(6 / (fan_in + fan_out))), biases at 0.
///   An output that is the same on every row (landing_z) is not trained: it is predicted exactly.
/// - Adam updates the weights after every batch; an exponential moving average of them (decay
///   `weight_average_decay` per step, starting from the initial weights) is what is validated
///   and returned (0: the raw weights themselves).
/// - Early stopping: after every epoch the validation MSE of the averaged weights is computed; a
///   strictly lower value becomes the best and those weights are kept. Training stops when
///   `patience` epochs in a row bring no new best, after `max_epochs`, or when `stop` is found
///   raised between epochs. The returned model always has the best (averaged) weights seen
///   (restore-best), never the last ones.
/// - `progress` is called after every epoch.
///
/// Deterministic: the same rows, configuration and seed give the same weights, bit for bit
/// (single-threaded, fixed summation order; `StdRng` streams may change across `rand` versions).
/// The model returned has `trained_on` and `metrics` unset: the caller knows the data and the
/// test rows (see [`super::landing_errors`]).
pub fn train(
    inputs: &[[f64; INPUTS]],
    targets: &[[f64; OUTPUTS]],
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Model> {
    train_member(inputs, targets, config, 0, progress, stop)
}

/// Member `member` of an ensemble of `config`: member 0 is [`train`]'s network; the others
/// draw their initial weights and shuffles from their own stream, on the same training and
/// validation rows.
pub fn train_member(
    inputs: &[[f64; INPUTS]],
    targets: &[[f64; OUTPUTS]],
    config: &TrainConfig,
    member: usize,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Model> {
    let network = train_network(inputs, targets, config, member, progress, stop)?;
    Ok(Model::new(network))
}

/// The training algorithm of [`train`] for a network from `I` inputs to `O` outputs (the rules
/// are documented there): what [`train`] (the direct model) and [`super::train_inverse`] (the
/// inverse model) are made of. `trained_on` and `metrics` are left unset.
pub(super) fn train_network<const I: usize, const O: usize>(
    inputs: &[[f64; I]],
    targets: &[[f64; O]],
    config: &TrainConfig,
    member: usize,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Network> {
    config.validate()?;
    check_rows(inputs, targets)?;
    let start = Instant::now();
    let n = inputs.len();
    let input_norm = Normalization::fit(config.normalization, inputs);
    let output_norm = Normalization::fit(NormalizationKind::Zscore, targets);
    let data = Data {
        inputs: I,
        outputs: O,
        x: inputs
            .iter()
            .flat_map(|r| input_norm.normalize_row(r))
            .map(|v| v as F)
            .collect(),
        y: targets
            .iter()
            .flat_map(|r| output_norm.normalize_row(r))
            .map(|v| v as F)
            .collect(),
    };

    let mut rng = StdRng::seed_from_u64(config.seed);
    let layout = Layout {
        inputs: I,
        units: config.units,
        outputs: O,
    };
    let mut params = glorot_init(layout, &mut rng);
    // An output that never varies (landing_z, the ground height) is not trained: its weights
    // stay 0, so it is predicted exactly and Adam's per-weight steps add no noise to it.
    let frozen: Vec<usize> = (0..O)
        .filter(|&o| targets.iter().all(|t| t[o] == targets[0][o]))
        .flat_map(|o| {
            (0..layout.units)
                .map(move |h| layout.w2(o, h))
                .chain([layout.b2(o)])
        })
        .collect();
    for &k in &frozen {
        params[k] = 0.0;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut rng);
    let n_val = ((n as f64 * config.validation_fraction).round() as usize).clamp(1, n - 1);
    let (val_rows, train_rows) = order.split_at(n_val);
    let val_rows = val_rows.to_vec();
    let mut train_rows = train_rows.to_vec();
    if member > 0 {
        // After the validation carve-out, so that every member holds out the same rows.
        rng = StdRng::seed_from_u64(
            config.seed ^ (member as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
        );
        params = glorot_init(layout, &mut rng);
        for &k in &frozen {
            params[k] = 0.0;
        }
    }

    let mut adam = Adam::new(layout.len(), config.learning_rate);
    let mut scratch = Scratch::new(layout);
    let mut kernel_params: Vec<F> = params.iter().map(|&p| p as F).collect();
    let mut grad = vec![0.0 as F; layout.len()];
    let val_loss = |p: &[F], s: &mut Scratch| {
        kernel::sum_squared_error::<I, O>(layout, config.activation, p, &data, &val_rows, s)
            / (val_rows.len() * O) as f64
    };

    let mut best_params = params.clone();
    let mut best_loss = val_loss(&kernel_params, &mut scratch);
    let decay = config.weight_average_decay;
    let mut averaged = params.clone();
    let mut averaged_kernel = kernel_params.clone();
    let mut best_epoch = 0;
    let mut epochs = 0;
    let stop_reason = loop {
        if stop.load(Ordering::Relaxed) {
            break StopReason::Interrupted;
        }
        if epochs == config.max_epochs {
            break StopReason::MaxEpochs;
        }
        epochs += 1;
        adam.set_learning_rate(learning_rate_at(config, epochs));
        train_rows.shuffle(&mut rng);
        let mut sse = 0.0;
        for batch in train_rows.chunks(config.batch_size) {
            sse += kernel::batch_gradient::<I, O>(
                layout,
                config.activation,
                &kernel_params,
                &data,
                batch,
                &mut grad,
                &mut scratch,
            );
            for &k in &frozen {
                grad[k] = 0.0;
            }
            adam.step(&mut params, &grad);
            for (k, p) in kernel_params.iter_mut().zip(&params) {
                *k = *p as F;
            }
            if decay > 0.0 {
                for (a, p) in averaged.iter_mut().zip(&params) {
                    *a = decay * *a + (1.0 - decay) * *p;
                }
            }
        }
        let train_loss = sse / (train_rows.len() * O) as f64;
        let validated = if decay > 0.0 {
            for (k, a) in averaged_kernel.iter_mut().zip(&averaged) {
                *k = *a as F;
            }
            &averaged_kernel
        } else {
            &kernel_params
        };
        let validation_loss = val_loss(validated, &mut scratch);
        if !(train_loss.is_finite() && validation_loss.is_finite()) {
            return Err(Error::new(format!(
                "training diverged at epoch {epochs} (loss not finite); try a smaller learning_rate"
            )));
        }
        if validation_loss < best_loss {
            best_loss = validation_loss;
            best_epoch = epochs;
            best_params.copy_from_slice(if decay > 0.0 { &averaged } else { &params });
        }
        progress(&EpochProgress {
            epoch: epochs,
            max_epochs: config.max_epochs,
            train_loss,
            validation_loss,
            best_epoch,
            best_validation_loss: best_loss,
        });
        if epochs - best_epoch >= config.patience {
            break StopReason::Patience;
        }
    };

    let (hidden, output) = to_layers(layout, &best_params);
    Ok(Network {
        activation: config.activation,
        input_normalization: input_norm,
        output_normalization: output_norm,
        hidden,
        output,
        trained_on: None,
        metrics: None,
        training: Some(TrainingInfo {
            config: config.clone(),
            train_rows: train_rows.len(),
            validation_rows: val_rows.len(),
            epochs,
            best_epoch,
            best_validation_loss: best_loss,
            stop_reason,
            seconds: start.elapsed().as_secs_f64(),
        }),
    })
}

fn check_rows<const I: usize, const O: usize>(
    inputs: &[[f64; I]],
    targets: &[[f64; O]],
) -> Result<()> {
    if inputs.len() != targets.len() {
        return Err(Error::new(format!(
            "training data: {} input rows but {} target rows",
            inputs.len(),
            targets.len()
        )));
    }
    if inputs.len() < 2 {
        return Err(Error::new(format!(
            "training data: need at least 2 rows (one to train, one to validate), got {}",
            inputs.len()
        )));
    }
    let bad = |r: &[f64]| r.iter().any(|v| !v.is_finite());
    if let Some(r) = inputs.iter().position(|r| bad(r)) {
        return Err(Error::new(format!(
            "training data: input row {r} is not finite"
        )));
    }
    if let Some(r) = targets.iter().position(|r| bad(r)) {
        return Err(Error::new(format!(
            "training data: target row {r} is not finite"
        )));
    }
    Ok(())
}

/// Glorot/Xavier uniform weights (hidden layer first, in file order), zero biases.
fn glorot_init(layout: Layout, rng: &mut StdRng) -> Vec<f64> {
    let h = layout.units;
    let mut p = vec![0.0; layout.len()];
    let limit1 = (6.0 / (layout.inputs + h) as f64).sqrt();
    for u in 0..h {
        for i in 0..layout.inputs {
            p[layout.w1(u, i)] = rng.random_range(-limit1..limit1);
        }
    }
    let limit2 = (6.0 / (h + layout.outputs) as f64).sqrt();
    for o in 0..layout.outputs {
        for u in 0..h {
            p[layout.w2(o, u)] = rng.random_range(-limit2..limit2);
        }
    }
    p
}

/// The flat parameters as the file's layers.
fn to_layers(layout: Layout, p: &[f64]) -> (Dense, Dense) {
    let (h, inputs) = (layout.units, layout.inputs);
    let mut hidden = Dense::zeros(inputs, h);
    let mut output = Dense::zeros(h, layout.outputs);
    for u in 0..h {
        for i in 0..inputs {
            hidden.weights[u * inputs + i] = p[layout.w1(u, i)];
        }
        hidden.bias[u] = p[layout.b1(u)];
    }
    for o in 0..layout.outputs {
        for u in 0..h {
            output.weights[o * h + u] = p[layout.w2(o, u)];
        }
        output.bias[o] = p[layout.b2(o)];
    }
    (hidden, output)
}

/// Training's progress bar on stderr: epochs of the configured maximum, with the validation
/// loss and the best epoch so far.
pub struct EpochBar {
    bar: crate::progress::Progress,
    /// The last epoch shown (for an ensemble, the members' epochs summed).
    epochs: usize,
}

impl EpochBar {
    /// A bar labelled `label` for up to `max_epochs`.
    pub fn new(label: &str, max_epochs: usize) -> EpochBar {
        EpochBar {
            bar: crate::progress::Progress::new(label, "epochs", max_epochs as u64, 0),
            epochs: 0,
        }
    }

    /// Shows one finished epoch.
    pub fn update(&mut self, p: &EpochProgress) {
        self.bar.note = format!("val {:.3e} best@{}", p.validation_loss, p.best_epoch);
        self.epochs = p.epoch;
        self.bar.update(p.epoch as u64);
    }

    /// Ends the bar at the epochs actually run (the last one shown).
    pub fn finish(&mut self) {
        self.bar.finish(self.epochs as u64);
    }
}
