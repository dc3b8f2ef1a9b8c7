//! The paper's comparison of configurations (Table 1, Figure 4) as one library call, used by
//! `elastoss train --sweep` and `elastoss reproduce`: each configuration is trained with
//! [`fit`], its held-out errors tabled, and the best (lowest test mean) kept.

use super::{fit, label, EpochBar, Model, TrainConfig};
use crate::dataset::Dataset;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// One configuration's line of the comparison table (the `*.sweep.json` rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepResult {
    /// For example "64 relu zscore".
    pub configuration: String,
    pub units: usize,
    pub activation: String,
    pub normalization: String,
    pub test_mean_mm: f64,
    pub test_max_mm: f64,
    pub epochs: usize,
    pub best_epoch: usize,
    pub seconds: f64,
    pub seconds_per_epoch: f64,
}

impl SweepResult {
    fn of(model: &Model) -> Result<SweepResult> {
        let info = model
            .training
            .as_ref()
            .ok_or_else(|| Error::new("sweep: a trained model lacks its training record"))?;
        let metrics = model
            .metrics
            .ok_or_else(|| Error::new("sweep: a trained model lacks its test errors"))?;
        let config = &info.config;
        Ok(SweepResult {
            configuration: label(config),
            units: config.units,
            activation: config.activation.name().to_string(),
            normalization: config.normalization.name().to_string(),
            test_mean_mm: metrics.test_mean_mm,
            test_max_mm: metrics.test_max_mm,
            epochs: info.epochs,
            best_epoch: info.best_epoch,
            seconds: info.seconds,
            seconds_per_epoch: info.seconds / info.epochs.max(1) as f64,
        })
    }
}

/// The outcome of a sweep: one result per configuration, in order, and the best model.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub results: Vec<SweepResult>,
    /// Index into `results` of the best configuration.
    pub best: usize,
    pub best_model: Model,
    /// Configurations taken from checkpoints rather than trained now.
    pub reused: usize,
}

/// Trains every configuration on `data` and keeps the best.
///
/// With `checkpoints`, each trained configuration is saved there as it finishes
/// (`NN-<label>.json`) and a configuration whose checkpoint exists, was trained on the same
/// rows (checksum) and with the same configuration is loaded instead of trained again, so an
/// interrupted sweep resumes where it stopped. An interruption (`stop`) is an error: a sweep
/// with configurations missing has no best.
pub fn run_sweep(
    data: &Dataset,
    configs: &[TrainConfig],
    checkpoints: Option<&Path>,
    stop: &AtomicBool,
) -> Result<Sweep> {
    if configs.is_empty() {
        return Err(Error::new("sweep: no configurations"));
    }
    if let Some(dir) = checkpoints {
        std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
    }
    let mut models = Vec::with_capacity(configs.len());
    let mut reused = 0;
    for (k, config) in configs.iter().enumerate() {
        let name = label(config);
        let checkpoint = checkpoints.map(|dir| checkpoint_path(dir, k, &name));
        if let Some(model) = checkpoint
            .as_deref()
            .and_then(|path| reusable(path, data, config))
        {
            models.push(model);
            reused += 1;
            continue;
        }
        let mut bar = EpochBar::new(
            &format!("train {}/{} {name}", k + 1, configs.len()),
            config.members * config.max_epochs,
        );
        let model = fit(data, config, &mut |p| bar.update(p), stop)?;
        bar.finish();
        if stop.load(Ordering::Relaxed) {
            return Err(Error::interrupted(format!(
                "sweep: interrupted while training {name}; {} of {} configurations done",
                k,
                configs.len()
            )));
        }
        if let Some(path) = &checkpoint {
            model.save(path)?;
        }
        models.push(model);
    }
    let results = models
        .iter()
        .map(SweepResult::of)
        .collect::<Result<Vec<_>>>()?;
    let best = (0..results.len())
        .min_by(|&a, &b| results[a].test_mean_mm.total_cmp(&results[b].test_mean_mm))
        .expect("at least one configuration");
    Ok(Sweep {
        results,
        best,
        best_model: models.swap_remove(best),
        reused,
    })
}

fn checkpoint_path(dir: &Path, index: usize, label: &str) -> PathBuf {
    dir.join(format!("{:02}-{}.json", index + 1, label.replace(' ', "-")))
}

/// The checkpoint's model when it is this configuration trained to completion on these rows.
fn reusable(path: &Path, data: &Dataset, config: &TrainConfig) -> Option<Model> {
    let model = Model::load(path).ok()?;
    let info = model.training.as_ref()?;
    let same_rows = model
        .trained_on
        .as_ref()
        .is_some_and(|t| t.checksum == data.checksum);
    let finished = info.stop_reason != super::StopReason::Interrupted;
    (same_rows && finished && &info.config == config && model.metrics.is_some()).then_some(model)
}

/// The comparison's chart (the paper's Figure 4): test error per configuration, as PNG.
pub fn sweep_figure(path: &Path, results: &[SweepResult]) -> Result<()> {
    let rows: Vec<crate::plot::ConfigurationError> = results
        .iter()
        .map(|r| crate::plot::ConfigurationError {
            label: r.configuration.clone(),
            mean_mm: r.test_mean_mm,
            max_mm: r.test_max_mm,
        })
        .collect();
    crate::plot::configuration_errors_figure(path, &rows)
}
