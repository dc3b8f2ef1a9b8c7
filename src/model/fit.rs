//! Training on a dataset: the paper's 90/10 split, held-out errors, and where the model came
//! from; and the paper's 12-configuration comparison.

use super::train::train_member;
use super::{
    landing_errors, train, Activation, EpochProgress, Metrics, Model, NormalizationKind, Split,
    TrainConfig, TrainedOn,
};
use crate::dataset::{Dataset, RowParts};
use crate::Result;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};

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
/// members train in parallel (as many at once as the machine has cores; the result does not
/// depend on it) and are averaged into one network ([`Model::average`]); `progress` then sees
/// the epochs of all members together (`epoch` of `members x max_epochs`).
pub fn fit(
    data: &Dataset,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Model> {
    config.validate()?;
    let inputs: Vec<[f64; 12]> = data.rows.iter().map(|r| r.inputs()).collect();
    let targets: Vec<[f64; 3]> = data.rows.iter().map(|r| r.landing()).collect();
    let split = Split::new(inputs.len(), TEST_FRACTION, config.seed)?;
    let train_x: Vec<[f64; 12]> = split.train.iter().map(|&r| inputs[r]).collect();
    let train_y: Vec<[f64; 3]> = split.train.iter().map(|&r| targets[r]).collect();
    let mut model = if config.members == 1 {
        train(&train_x, &train_y, config, progress, stop)?
    } else {
        let started = std::time::Instant::now();
        let members = train_members(&train_x, &train_y, config, progress, stop)?;
        let mut model = Model::average(&members)?;
        if let Some(t) = model.training.as_mut() {
            t.epochs = members
                .iter()
                .filter_map(|m| m.training.as_ref())
                .map(|t| t.epochs)
                .max()
                .unwrap_or(0);
            t.seconds = started.elapsed().as_secs_f64();
        }
        model
    };
    let errors = landing_errors(&model, &inputs, &targets, &split.test);
    model.metrics = Some(Metrics {
        test_mean_mm: errors.mean_mm,
        test_max_mm: errors.max_mm,
    });
    // A dataset too sparse to cover a region still trains; its model has no workspace.
    model.workspace = crate::dataset::workspace::ReachableRegion::of_dataset(data).ok();
    model.trained_on = Some(TrainedOn {
        data: data.path.display().to_string(),
        checksum: data.checksum.clone(),
    });
    Ok(model)
}

/// The members of an ensemble, in member order, trained on a pool of threads.
fn train_members(
    inputs: &[[f64; 12]],
    targets: &[[f64; 3]],
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Vec<Model>> {
    let count = config.members;
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(count);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Model>>>> = Mutex::new(vec![None; count]);
    let (sender, receiver) = mpsc::channel::<(usize, EpochProgress)>();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            let sender = sender.clone();
            let (next, results) = (&next, &results);
            scope.spawn(move || loop {
                let member = next.fetch_add(1, Ordering::Relaxed);
                if member >= count {
                    return;
                }
                let mut report = |p: &EpochProgress| {
                    let _ = sender.send((member, *p));
                };
                let model = train_member(inputs, targets, config, member, &mut report, stop);
                results.lock().unwrap()[member] = Some(model);
            });
        }
        drop(sender);
        // The members' epochs, summed into one report on this thread.
        let mut latest: Vec<Option<EpochProgress>> = vec![None; count];
        for (member, p) in receiver {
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
        }
    });
    results
        .into_inner()
        .unwrap()
        .into_iter()
        .map(|r| r.expect("every member was trained"))
        .collect()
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
