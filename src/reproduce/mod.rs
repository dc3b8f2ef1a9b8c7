//! The paper's whole experiment from one call: the grid of throws, the workspace figures, the
//! 12-configuration comparison, the best model, the amortised inverse, Table 2 over many goals
//! (open loop, refined on the simulator, the inverse alone and as a warm start), and a report (`report.md` + `report.json`) with every table and figure.
//!
//! Each stage writes its outputs into the run's folder and is entered in `manifest.json` with a
//! key (a checksum of everything it depends on), its wall time and a digest of its main output.
//! A later run reuses a stage whose key is unchanged and whose outputs are still there and match
//! the digest; anything downstream of a changed stage is computed again. Inside a stage, the
//! dataset resumes its partial file and the sweep its per-configuration checkpoints, so an
//! interrupted run loses at most one configuration's training.

mod report;

use crate::dataset;
use crate::dataset::workspace::{self, ReachableRegion, WorkspaceStats};
use crate::model::{self, Model, SweepResult, TrainConfig};
use crate::scenario::Scenario;

use crate::solve::aim::Thrower;
use crate::solve::evaluate::{evaluate, write_figures, EvaluateOptions, Evaluation};
use crate::solve::goal::SolveOptions;
use crate::stages::{digest, Run};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

pub use crate::stages::StageSummary;
pub use report::{FinalModel, Report};

/// What to run.
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    /// The run's folder.
    pub out: PathBuf,
    /// "full" or "quick", for the report.
    pub mode: &'static str,
    /// Grid levels of every actuation value.
    pub levels: Vec<f64>,
    /// Epochs at most per configuration.
    pub max_epochs: usize,
    /// Early-stopping patience.
    pub patience: usize,
    /// Goals of Table 2.
    pub goals: usize,
    /// Seeds the split, the training, the goals and the searches.
    pub seed: u64,
    pub threads: usize,
    /// Networks in the final model (beyond the paper): the best configuration trained this
    /// many times from other starts and averaged into one network; 1 keeps the sweep's best.
    pub members: usize,
}

/// Adam's step for the final model's members: three times the paper's, which the members'
/// held-out errors favour (1.28 against 1.47 mm for one network on the paper grid).
pub const ENSEMBLE_LEARNING_RATE: f64 = 3e-3;

impl ReproduceOptions {
    /// The paper's experiment: the 6^6 grid, up to 2500 epochs, 1502 goals.
    pub fn full(out: PathBuf, threads: usize) -> ReproduceOptions {
        let defaults = TrainConfig::default();
        ReproduceOptions {
            out,
            mode: "full",
            levels: dataset::PAPER_LEVELS.to_vec(),
            max_epochs: defaults.max_epochs,
            patience: defaults.patience,
            goals: 1502,
            seed: 1,
            threads,
            members: 8,
        }
    }

    /// A few minutes' version: 3 levels (3^6 = 729 throws), at most 1000 epochs with patience
    /// 50, 300 goals. Its numbers are not the paper's experiment; the report says so.
    pub fn quick(out: PathBuf, threads: usize) -> ReproduceOptions {
        ReproduceOptions {
            mode: "quick",
            levels: vec![0.5, 0.0, -0.5],
            max_epochs: 1000,
            patience: 50,
            goals: 300,
            members: 2,
            ..ReproduceOptions::full(out, threads)
        }
    }
}

/// `manifest.json`'s format tag.
pub const MANIFEST_FORMAT: &str = "elastoss-reproduce/1";

/// Runs (or resumes) the experiment and writes the report; `stop` interrupts between and inside
/// stages, keeping what is finished.
/// Claims `dir` for this run before its first stage: a manifest with no stage yet, so that a
/// run interrupted in the dataset stage (hours, before any stage is entered) leaves a folder
/// that the command recognises as its own and resumes, rather than one "of other files".
fn claim_folder(dir: &Path) -> Result<()> {
    let manifest = dir.join("manifest.json");
    if manifest.exists() {
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
    let empty = serde_json::json!({ "format": MANIFEST_FORMAT, "stages": {} });
    crate::files::write_atomically(&manifest, empty.to_string().as_bytes())
}

pub fn reproduce(
    scenario: &Scenario,
    options: &ReproduceOptions,
    stop: &AtomicBool,
) -> Result<Report> {
    let run_start = Instant::now();
    let dir = &options.out;
    // The later stages' limits, checked before the grid (which takes hours).
    dataset::Grid::new(options.levels.clone(), scenario.actuation.tau_bound)?;
    TrainConfig {
        max_epochs: options.max_epochs,
        patience: options.patience,
        members: options.members.max(1),
        ..TrainConfig::default()
    }
    .validate()?;
    if options.goals == 0 || options.goals > crate::solve::evaluate::MAX_GOALS {
        return Err(Error::invalid(
            "goals",
            format!(
                "{} is not in 1..={} (each goal is solved, thrown and kept in memory)",
                options.goals,
                crate::solve::evaluate::MAX_GOALS
            ),
        ));
    }
    claim_folder(dir)?;
    let mut run = Run::open(dir, "reproduce", MANIFEST_FORMAT)?;
    let scenario_json = serde_json::to_string(scenario).expect("a scenario serialises");
    let scenario_digest = digest(scenario_json.as_bytes());

    // 1. The grid of throws.
    let (data, _) = run.dataset(scenario, &options.levels, options.threads, stop)?;

    // 2. The workspace (Figure 3c).
    let workspace_path = dir.join("workspace.json");
    let (stats, _) = run.stage(
        "workspace",
        "d, reach, growth, Figure 3c",
        &digest(data.checksum.as_bytes()),
        |record| {
            let text = std::fs::read(&workspace_path).ok()?;
            (digest(&text) == record.digest && dir.join("workspace.png").exists())
                .then(|| serde_json::from_slice::<WorkspaceStats>(&text).ok())?
        },
        || {
            let stats = workspace::workspace_stats(&data)?;
            workspace::workspace_figure(&data, &stats, &dir.join("workspace.png"))?;
            let text = serde_json::to_vec_pretty(&stats).expect("stats serialise");
            crate::files::write_atomically(&workspace_path, &text)?;
            Ok((stats, digest(&text)))
        },
    )?;

    // 3. The 12 configurations (Table 1, Figure 4) and the best model.
    let base = TrainConfig {
        seed: options.seed,
        max_epochs: options.max_epochs,
        patience: options.patience,
        ..TrainConfig::default()
    };
    let configs = model::sweep_configurations(&base);
    let sweep_path = dir.join("sweep.json");
    let model_path = dir.join("model.json");
    let ((results, best_model), model_digest) = run.stage(
        "sweep",
        &format!("{} configurations, best model", configs.len()),
        &digest(format!("{}|{configs:?}", data.checksum).as_bytes()),
        |record| {
            let model_text = std::fs::read_to_string(&model_path).ok()?;
            if digest(model_text.as_bytes()) != record.digest || !dir.join("sweep.png").exists() {
                return None;
            }
            let results: Vec<SweepResult> =
                serde_json::from_slice(&std::fs::read(&sweep_path).ok()?).ok()?;
            Some((results, Model::from_json(&model_text).ok()?))
        },
        || {
            let (sweep, _) = model::run_sweep_in(dir, &data, &configs, options.threads, stop)?;
            let model_text = sweep.best_model.to_json()?;
            crate::files::write_atomically(&model_path, model_text.as_bytes())?;
            Ok((
                (sweep.results, sweep.best_model),
                digest(model_text.as_bytes()),
            ))
        },
    )?;

    // 3b. The final model (beyond the paper): the best configuration as an ensemble, one
    // network whose prediction is the mean of `members` networks trained from other starts.
    let best_config = best_model
        .training
        .as_ref()
        .ok_or_else(|| Error::new("model.json: has no training record"))?
        .config
        .clone();
    let (final_model, model_digest) = if options.members <= 1 {
        (best_model, model_digest)
    } else {
        let ensemble_config = TrainConfig {
            members: options.members,
            learning_rate: ENSEMBLE_LEARNING_RATE,
            ..best_config.clone()
        };
        run.direct_model(
            "ensemble",
            &format!("{} x {}", options.members, model::label(&best_config)),
            &digest(format!("{}|{model_digest}|{ensemble_config:?}", data.checksum).as_bytes()),
            "ensemble.json",
            &data,
            &ensemble_config,
            options.threads,
            stop,
        )?
    };
    let best_model = final_model;

    // 4. The amortised inverse (beyond the paper): goal -> tau, the paper's configuration on
    // the canonical rows (one per 2 cm ground cell).
    let inverse_config = TrainConfig {
        units: 64,
        activation: model::Activation::Relu,
        normalization: model::NormalizationKind::Zscore,
        ..base.clone()
    };
    let (inverse, inverse_digest) = run.inverse(
        &data,
        (model::InverseCheck::Model(&best_model), &model_digest),
        scenario.actuation.tau_bound,
        &inverse_config,
        stop,
    )?;

    // 5. Table 2: goals over the reachable workspace, open loop and refined (Figure 7), and the
    // inverse alone and as the search's warm start.
    let evaluation_path = dir.join("evaluation.json");
    let evaluate_options = EvaluateOptions {
        goals: options.goals,
        seed: options.seed,
        refine: true,
        threads: options.threads,
        solve: SolveOptions {
            seed: options.seed,
            ..SolveOptions::default()
        },
        ..EvaluateOptions::default()
    };
    let interrupted = run.interrupted("the evaluation");
    let (evaluation, _) = run.stage(
        "evaluate",
        &format!("{} goals, open loop and refined", options.goals),
        &digest(
            format!(
                "{model_digest}|{inverse_digest}|{scenario_json}|{}|{}|{}|{}|{:?}",
                data.checksum,
                evaluate_options.goals,
                evaluate_options.seed,
                evaluate_options.refine_tolerance_of_d,
                evaluate_options.solve
            )
            .as_bytes(),
        ),
        |record| {
            let text = std::fs::read(&evaluation_path).ok()?;
            let figures = [
                "goals.png",
                "errors.png",
                "refined_errors.png",
                "solve_times.png",
            ];
            (digest(&text) == record.digest && figures.iter().all(|f| dir.join(f).exists()))
                .then(|| serde_json::from_slice::<Evaluation>(&text).ok())?
        },
        || {
            let thrower = Thrower::new(
                scenario.clone(),
                best_model.clone(),
                Some(inverse.clone()),
                Some(ReachableRegion::of_dataset(&data)?),
            )?;
            let evaluation = evaluate(&thrower, &evaluate_options, stop).map_err(|e| {
                if stop.load(Ordering::Relaxed) {
                    interrupted
                } else {
                    e
                }
            })?;
            write_figures(&evaluation, dir)?;
            let text = serde_json::to_vec_pretty(&evaluation).expect("an evaluation serialises");
            crate::files::write_atomically(&evaluation_path, &text)?;
            Ok((evaluation, digest(&text)))
        },
    )?;

    // 6. The report.
    let report = Report {
        mode: options.mode.to_string(),
        crate_version: dataset::CRATE_VERSION.to_string(),
        scenario: scenario.name.clone(),
        scenario_digest,
        levels: options.levels.clone(),
        seed: options.seed,
        threads: options.threads,
        stages: run.summaries,
        total_seconds: run_start.elapsed().as_secs_f64(),
        dataset_rows: data.rows.len(),
        dataset_checksum: data.checksum.clone(),
        workspace: stats,
        sweep: results,
        best_configuration: model::label(&best_config),
        final_model: FinalModel {
            configuration: model::label(
                &best_model
                    .training
                    .as_ref()
                    .ok_or_else(|| Error::new("the final model has no training record"))?
                    .config,
            ),
            file: if options.members > 1 {
                "ensemble.json"
            } else {
                "model.json"
            }
            .to_string(),
            test_mean_mm: best_model.metrics.map_or(f64::NAN, |m| m.test_mean_mm),
            test_max_mm: best_model.metrics.map_or(f64::NAN, |m| m.test_max_mm),
        },
        model_digest,
        inverse_digest,
        evaluation,
    };
    report.write(dir)?;
    Ok(report)
}
