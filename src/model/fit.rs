//! Training on a dataset: the paper's 90/10 split, held-out errors, and where the model came
//! from; and the paper's 12-configuration comparison.

use super::network::Network;
use super::train::train_network;
use super::{
    landing_errors, Activation, EpochProgress, Metrics, Model, NormalizationKind, Split,
    TrainConfig, TrainedOn,
};
use crate::dataset::{Dataset, RowParts};
use crate::Result;
use std::sync::atomic::AtomicBool;

/// `assets/model.json`, embedded: the best of the paper's 12 configurations trained on the
/// full paper grid, used when no `--model` is given.
pub const SHIPPED_MODEL_JSON: &str = include_str!("../../assets/model.json");

impl Model {
    /// The shipped model ([`SHIPPED_MODEL_JSON`]).
    pub fn shipped() -> Model {
        Model::from_json(SHIPPED_MODEL_JSON).expect("the shipped model is valid")
    }
}

/// The share of rows held out as the test set.
pub const TEST_FRACTION: f64 = 0.1;

/// Trains `config` on `data` with the split of `config.seed`, and records the held-out test
/// errors and the dataset (path and checksum) in the model. With `config.members` > 1 the
/// members train in parallel, as many at once as the machine has cores (see
/// [`fit_with_threads`]).
pub fn fit(
    data: &Dataset,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Model> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    fit_with_threads(data, config, cores, progress, stop)
}

/// [`fit`] with at most `threads` members of an ensemble training at once (0 counts as 1).
/// The result does not depend on `threads`. The members are averaged into one network
/// ([`Model::average`]); `progress` sees the epochs of all members together (`epoch` of
/// `members x max_epochs`).
///
/// The thread count is an argument rather than a [`TrainConfig`] field: the configuration is
/// what a model file records and what checkpoints and reproduction stages are keyed on, and
/// the count changes none of the results.
pub fn fit_with_threads(
    data: &Dataset,
    config: &TrainConfig,
    threads: usize,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Model> {
    let (network, split) = fit_network(data, config, threads, |r| r.landing(), progress, stop)?;
    let mut model = Model::new(network);
    let inputs: Vec<[f64; 12]> = data.rows.iter().map(|r| r.inputs()).collect();
    let targets: Vec<[f64; 3]> = data.rows.iter().map(|r| r.landing()).collect();
    let errors = landing_errors(&model, &inputs, &targets, &split.test);
    model.metrics = Some(Metrics {
        test_mean_mm: errors.mean_mm,
        test_max_mm: errors.max_mm,
    });
    // A dataset too sparse to cover a region still trains; its model has no workspace.
    model.workspace = crate::dataset::workspace::ReachableRegion::of_dataset(data).ok();
    model.trained_on = Some(TrainedOn::of(data));
    Ok(model)
}

/// The training of [`fit_with_threads`] for a network from the 12 actuation inputs to the
/// `O` numbers `target` takes from each row (the landing point, or the release state): the
/// split of `config.seed`, the members trained on at most `threads` threads and averaged.
/// Returns the network (no metrics or provenance yet) and the split, whose test rows the
/// caller measures it on.
pub(super) fn fit_network<const O: usize>(
    data: &Dataset,
    config: &TrainConfig,
    threads: usize,
    target: impl Fn(&crate::dataset::Row) -> [f64; O],
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<(Network, Split)> {
    config.validate()?;
    let inputs: Vec<[f64; 12]> = data.rows.iter().map(|r| r.inputs()).collect();
    let targets: Vec<[f64; O]> = data.rows.iter().map(target).collect();
    let split = Split::new(inputs.len(), TEST_FRACTION, config.seed)?;
    let train_x: Vec<[f64; 12]> = split.train.iter().map(|&r| inputs[r]).collect();
    let train_y: Vec<[f64; O]> = split.train.iter().map(|&r| targets[r]).collect();
    let network = if config.members == 1 {
        train_network(&train_x, &train_y, config, 0, progress, stop)?
    } else {
        let started = std::time::Instant::now();
        let members = train_members(&train_x, &train_y, config, threads, progress, stop)?;
        let mut network = Network::average(&members.iter().collect::<Vec<_>>())?;
        if let Some(t) = network.training.as_mut() {
            t.epochs = members
                .iter()
                .filter_map(|m| m.training.as_ref())
                .map(|t| t.epochs)
                .max()
                .unwrap_or(0);
            t.seconds = started.elapsed().as_secs_f64();
        }
        network
    };
    Ok((network, split))
}

/// The members of an ensemble, in member order, trained on at most `threads` threads.
fn train_members<const O: usize>(
    inputs: &[[f64; 12]],
    targets: &[[f64; O]],
    config: &TrainConfig,
    threads: usize,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Vec<Network>> {
    let count = config.members;
    // Each member watches `stop` itself and ends with its best weights so far; the map is
    // never stopped, so that no member is left out of the average.
    let never = AtomicBool::new(false);
    // The members' epochs, summed into one report on this thread (`progress` is not `Send`).
    let mut latest: Vec<Option<EpochProgress>> = vec![None; count];
    let members = crate::parallel::map_reporting(
        count,
        threads,
        &never,
        |member, report| train_network(inputs, targets, config, member, &mut |p| report(*p), stop),
        |member, p: EpochProgress| {
            latest[member] = Some(p);
            let done: usize = latest.iter().flatten().map(|p| p.epoch).sum();
            let best = latest
                .iter()
                .flatten()
                .map(|p| p.best_validation_loss)
                .fold(f64::INFINITY, f64::min);
            progress(&EpochProgress {
                epoch: done,
                max_epochs: count * config.max_epochs,
                best_validation_loss: best,
                ..p
            });
        },
    );
    members.into_iter().collect()
}

/// The paper's comparison (Table 1, Figure 4): 64 or 128 units x ReLU, Tanh or Sigmoid x
/// z-score or rescaling of the inputs, the rest as `base`.
pub fn sweep_configurations(base: &TrainConfig) -> Vec<TrainConfig> {
    let mut configs = Vec::new();
    for units in [64, 128] {
        for activation in [Activation::Relu, Activation::Tanh, Activation::Sigmoid] {
            for normalization in [NormalizationKind::Zscore, NormalizationKind::Rescaling] {
                configs.push(TrainConfig {
                    units,
                    activation,
                    normalization,
                    ..base.clone()
                });
            }
        }
    }
    configs
}

/// A short label such as "64 relu zscore".
pub fn label(config: &TrainConfig) -> String {
    let members = if config.members > 1 {
        format!("{}x", config.members)
    } else {
        String::new()
    };
    format!(
        "{members}{} {} {}",
        config.units,
        config.activation.name(),
        config.normalization.name()
    )
}
