//! The paper's comparison of configurations (Table 1, Figure 4) as one library call, used by
//! `elastoss train --sweep` and `elastoss reproduce`: each configuration is trained with
//! [`super::fit`], its held-out errors tabled, and the best (lowest test mean) kept.

use super::{fit_with_threads, label, EpochProgress, Model, TrainConfig};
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

/// Trains every configuration on `data` on `threads` threads, as many configurations at a
/// time (the threads left over go to one configuration's ensemble members), and keeps the
/// best. The results do not depend on `threads`.
///
/// With `checkpoints`, each trained configuration is saved there as it finishes
/// (`NN-<label>.json`) and a configuration whose checkpoint exists, was trained on the same
/// rows (checksum) and with the same configuration is loaded instead of trained again, so an
/// interrupted sweep resumes where it stopped. An interruption (`stop`) is an error: a sweep
/// with configurations missing has no best. One bar shows the epochs of all configurations.
pub fn run_sweep(
    data: &Dataset,
    configs: &[TrainConfig],
    checkpoints: Option<&Path>,
    threads: usize,
    stop: &AtomicBool,
) -> Result<Sweep> {
    if configs.is_empty() {
        return Err(Error::new("sweep: no configurations"));
    }
    if let Some(dir) = checkpoints {
        std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
    }
    let checkpoint = |k: usize| checkpoints.map(|dir| checkpoint_path(dir, k, &label(&configs[k])));
    let mut models: Vec<Option<Model>> = (0..configs.len())
        .map(|k| checkpoint(k).and_then(|path| reusable(&path, data, &configs[k])))
        .collect();
    let reused = models.iter().flatten().count();
    let todo: Vec<usize> = (0..configs.len())
        .filter(|&k| models[k].is_none())
        .collect();
    let epochs: usize = todo
        .iter()
        .map(|&k| configs[k].members * configs[k].max_epochs)
        .sum();
    let mut bar = crate::progress::Progress::new(
        &format!("train {} configurations", todo.len()),
        "epochs",
        epochs as u64,
        0,
    );
    // The cores go to configurations first, and what is left to each one's members.
    let at_once = threads.max(1).min(todo.len().max(1));
    let per_configuration = (threads / at_once).max(1);
    let mut latest = vec![0; todo.len()];
    let trained = crate::parallel::map_reporting(
        todo.len(),
        at_once,
        stop,
        |i, report| {
            let k = todo[i];
            let model = fit_with_threads(
                data,
                &configs[k],
                per_configuration,
                &mut |p: &EpochProgress| report(p.epoch),
                stop,
            )?;
            // Stopped mid-training: its best weights so far are no result.
            if stop.load(Ordering::Relaxed) {
                return Ok(None);
            }
            if let Some(path) = checkpoint(k) {
                model.save(&path)?;
            }
            Ok(Some(model))
        },
        |i, epoch| {
            latest[i] = epoch;
            bar.update(latest.iter().sum::<usize>() as u64);
        },
    );
    bar.finish(latest.iter().sum::<usize>() as u64);
    for (&k, model) in todo.iter().zip(trained) {
        models[k] = model?;
    }
    let done = models.iter().flatten().count();
    if done < configs.len() {
        return Err(Error::interrupted(format!(
            "sweep: interrupted; {done} of {} configurations done",
            configs.len()
        )));
    }
    let mut models: Vec<Model> = models.into_iter().flatten().collect();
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

/// [`run_sweep`] for a run's folder (`reproduce`, `learn --sweep`): its checkpoints in
/// `dir/sweep/`, then its table `dir/sweep.json` and its figure `dir/sweep.png` written.
/// Returns the sweep and the table's bytes.
pub fn run_sweep_in(
    dir: &Path,
    data: &Dataset,
    configs: &[TrainConfig],
    threads: usize,
    stop: &AtomicBool,
) -> Result<(Sweep, Vec<u8>)> {
    let sweep = run_sweep(data, configs, Some(&dir.join("sweep")), threads, stop)?;
    let table = serde_json::to_vec_pretty(&sweep.results).expect("results serialise");
    crate::files::write_atomically(&dir.join("sweep.json"), &table)?;
    sweep_figure(&dir.join("sweep.png"), &sweep.results)?;
    Ok((sweep, table))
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
