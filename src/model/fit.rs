//! Training on a dataset: the paper's 90/10 split, held-out errors, and where the model came
//! from; and the paper's 12-configuration comparison.

use super::{
    landing_errors, train, Activation, EpochProgress, Metrics, Model, NormalizationKind, Split,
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
/// errors and the dataset (path and checksum) in the model.
pub fn fit(
    data: &Dataset,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<Model> {
    let inputs: Vec<[f64; 12]> = data.rows.iter().map(|r| r.inputs()).collect();
    let targets: Vec<[f64; 3]> = data.rows.iter().map(|r| r.landing()).collect();
    let split = Split::new(inputs.len(), TEST_FRACTION, config.seed)?;
    let train_x: Vec<[f64; 12]> = split.train.iter().map(|&r| inputs[r]).collect();
    let train_y: Vec<[f64; 3]> = split.train.iter().map(|&r| targets[r]).collect();
    let mut model = train(&train_x, &train_y, config, progress, stop)?;
    let errors = landing_errors(&model, &inputs, &targets, &split.test);
    model.metrics = Some(Metrics {
        test_mean_mm: errors.mean_mm,
        test_max_mm: errors.max_mm,
    });
    model.workspace = Some(crate::dataset::workspace::ReachableRegion::of_dataset(
        data,
    )?);
    model.trained_on = Some(TrainedOn {
        data: data.path.display().to_string(),
        checksum: data.checksum.clone(),
    });
    Ok(model)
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
    format!(
        "{} {} {}",
        config.units,
        config.activation.name(),
        config.normalization.name()
    )
}
