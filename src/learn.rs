//! A thrower for any arm from one call: the throws of a grid on the arm, the direct model
//! (the configuration the paper arm's sweep found best, trained as an ensemble), the amortised
//! inverse, the reachable workspace (inside the model file), and a short check (Table 2 on a
//! few hundred goals, open loop and refined), in one folder:
//!
//! | file | what |
//! |---|---|
//! | `data.csv` (+ sidecar) | the grid of throws on the arm |
//! | `model.json` | the thrower: every command and the workbench take it |
//! | `inverse.json` | the amortised inverse (goal -> tau), the search's warm start |
//! | `check.json` | the check's evaluation |
//! | `report.md`, `report.json` | what was learnt and how well it throws |
//! | `manifest.json` | the stages, so that the same call resumes or reuses them ([`crate::stages`]) |
//!
//! The grid is the paper's spacing scaled to the arm's tau bound (six levels: +-b/5, +-3b/5,
//! +-b); `levels` takes any other. A five-level grid with a level at 0 (15625 throws, a third of
//! the time) was measured on the paper arm and threw worse everywhere, near the base included
//! (open loop 0.099 % of d against 0.068 % with four members; see the README).

use crate::dataset::workspace::ReachableRegion;
use crate::model::{self, Activation, InverseModel, Model, NormalizationKind, ReleaseModel};
use crate::model::{SweepResult, TrainConfig};
use crate::scenario::Scenario;
use crate::solve::aim::Thrower;
use crate::solve::evaluate::{evaluate, table_2, CategoryStats, EvaluateOptions, Evaluation};
use crate::solve::goal::SolveOptions;
use crate::stages::{digest, Run, StageSummary};
use crate::{Error, ErrorKind, Result};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// `manifest.json`'s format tag for a learn folder.
pub const MANIFEST_FORMAT: &str = "elastoss-learn/1";

/// The default grid for an arm whose actuation values lie in [-tau_bound, tau_bound]: the
/// paper's levels (0.5, 0.3, 0.1, -0.1, -0.3, -0.5 for its bound 0.5) scaled to the bound.
pub fn grid_levels(tau_bound: f64) -> Vec<f64> {
    let paper_bound = 0.5;
    crate::dataset::PAPER_LEVELS
        .iter()
        .map(|v| v / paper_bound * tau_bound)
        .collect()
}

/// The direct model's configuration: the best of the paper arm's 12-configuration sweep
/// (128 sigmoid units, rescaled inputs), at Adam step 3e-3, trained as 4 members averaged into
/// one network (see the README's model section for the measurements behind each choice).
pub fn thrower_config(seed: u64) -> TrainConfig {
    TrainConfig {
        units: 128,
        activation: Activation::Sigmoid,
        normalization: NormalizationKind::Rescaling,
        learning_rate: crate::reproduce::ENSEMBLE_LEARNING_RATE,
        members: 4,
        seed,
        ..TrainConfig::default()
    }
}

/// What to learn and where.
#[derive(Debug, Clone)]
pub struct LearnOptions {
    /// The folder of the thrower.
    pub out: PathBuf,
    /// Grid levels of every actuation value.
    pub levels: Vec<f64>,
    /// The direct model's configuration (its `members` are averaged into one network).
    pub config: TrainConfig,
    /// Run the paper's 12-configuration sweep first and train the ensemble of its best
    /// configuration instead of `config`'s network.
    pub sweep: bool,
    /// Goals of the check (Table 2 on this arm).
    pub check_goals: usize,
    /// Seeds the split, the training, the check's goals and the searches.
    pub seed: u64,
    pub threads: usize,
    /// Require an earlier run in the folder to continue.
    pub resume: bool,
    /// Replace a thrower of another arm (or another grid) found in the folder.
    pub force: bool,
    /// Also train the release model (`dir/release.json`) for targets off the ground.
    pub release: bool,
}

impl LearnOptions {
    /// The defaults for `scenario`'s arm: the paper's grid scaled to its tau bound, the
    /// thrower configuration, 300 check goals, seed 1.
    pub fn new(scenario: &Scenario, out: PathBuf, threads: usize) -> LearnOptions {
        LearnOptions {
            out,
            levels: grid_levels(scenario.actuation.tau_bound),
            config: thrower_config(1),
            sweep: false,
            check_goals: 300,
            seed: 1,
            threads,
            resume: false,
            force: false,
            release: false,
        }
    }
}

/// What a learn folder was made for (`arm.json`): the arm and the grid. Another run in the same
/// folder continues it when they match, and is refused otherwise unless forced.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
struct FolderArm {
    format: String,
    scenario: Scenario,
    levels: Vec<f64>,
}

const ARM_FORMAT: &str = "elastoss-learn-arm/1";

/// Checks the folder against this run: empty or absent (a fresh start), or made for the same arm
/// and grid (a resume), or `force`. Writes `arm.json` for a fresh start.
fn claim_folder(scenario: &Scenario, options: &LearnOptions) -> Result<()> {
    let dir = &options.out;
    let arm_path = dir.join("arm.json");
    let this = FolderArm {
        format: ARM_FORMAT.to_string(),
        scenario: scenario.clone(),
        levels: options.levels.clone(),
    };
    if arm_path.exists() {
        let found: FolderArm = crate::files::read_tagged_json(
            &arm_path,
            "learn folder",
            ARM_FORMAT,
            |a: &FolderArm| &a.format,
        )?;
        if found == this || options.force {
            if found != this {
                let text = serde_json::to_vec_pretty(&this).expect("an arm serialises");
                crate::files::write_atomically(&arm_path, &text)?;
            }
            return Ok(());
        }
        let what = if found.scenario != this.scenario {
            format!("the arm '{}'", found.scenario.name)
        } else {
            format!("another grid ({:?})", found.levels)
        };
        return Err(Error::of_kind(
            ErrorKind::Exists,
            format!(
                "{}: holds a thrower for {what}, not for this run's (replacing it loses it)",
                dir.display()
            ),
        ));
    }
    let occupied = std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_some());
    if occupied && !options.force {
        return Err(Error::of_kind(
            ErrorKind::Exists,
            format!(
                "{}: is not empty and holds no thrower (arm.json); choose another folder",
                dir.display()
            ),
        ));
    }
    if options.resume {
        return Err(Error::invalid(
            dir.display(),
            "has no earlier run to resume",
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
    let text = serde_json::to_vec_pretty(&this).expect("an arm serialises");
    crate::files::write_atomically(&arm_path, &text)
}

/// The folder of the thrower for `scenario`'s arm in a folder of throwers (the workbench's
/// `throwers/`): `<name>-<the first 8 hex digits of the scenario's digest>`, the name kept to
/// letters, digits, '-' and '_'. One folder per arm: a changed scenario file gets a folder of
/// its own, so no thrower is ever replaced by another arm's.
pub fn thrower_dir(throwers: &Path, scenario: &Scenario) -> PathBuf {
    let name: String = scenario
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .take(40)
        .collect();
    let digest = scenario.digest();
    let hex: String = digest
        .rsplit(':')
        .next()
        .unwrap_or(&digest)
        .chars()
        .take(8)
        .collect();
    let name = if name.is_empty() {
        "arm".to_string()
    } else {
        name
    };
    throwers.join(format!("{name}-{hex}"))
}

/// A thrower that `learn` finished: the direct model and the inverse beside it.
#[derive(Debug, Clone)]
pub struct FinishedThrower {
    pub model: Model,
    /// `inverse.json` when it goes with the model (see [`InverseModel::beside`]).
    pub inverse: Option<InverseModel>,
    /// `release.json` when it goes with the model (`learn --release`; see
    /// [`ReleaseModel::beside`]).
    pub release: Option<ReleaseModel>,
    /// `dir/model.json`.
    pub model_path: PathBuf,
}

/// The thrower for `scenario`'s arm that a completed `learn` left in `dir` (its `report.json`
/// is written last): `Ok(None)` when the folder holds no finished run, or a model of another
/// arm; an error when its files are there but cannot be read.
pub fn finished_thrower(dir: &Path, scenario: &Scenario) -> Result<Option<FinishedThrower>> {
    let model_path = dir.join("model.json");
    if !dir.join("report.json").is_file() || !model_path.is_file() {
        return Ok(None);
    }
    let model = Model::load(&model_path)?;
    if model.arm_for(Some(scenario.clone())).is_err() {
        return Ok(None);
    }
    let inverse = InverseModel::beside(&model_path, &model)?;
    let release = ReleaseModel::beside(&model_path, &model)?;
    Ok(Some(FinishedThrower {
        model,
        inverse,
        release,
        model_path,
    }))
}

/// What `learn` made.
#[derive(Debug, Clone, Serialize)]
pub struct LearnReport {
    pub dir: PathBuf,
    /// The thrower: `dir/model.json`.
    pub model: PathBuf,
    pub inverse: PathBuf,
    /// The release model, with `release`: `dir/release.json`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release: Option<PathBuf>,
    /// Its held-out ground landings through the exact flight, in mm (mean, max).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release_test_mm: Option<[f64; 2]>,
    pub scenario: String,
    pub levels: Vec<f64>,
    pub dataset_rows: usize,
    pub d_m: f64,
    pub configuration: String,
    pub test_mean_mm: f64,
    pub test_max_mm: f64,
    /// The sweep's results, with `sweep`.
    pub sweep: Option<Vec<SweepResult>>,
    /// The check, open loop by category.
    pub open_loop_categories: BTreeMap<String, CategoryStats>,
    /// The check refined on the simulator, by category.
    pub refined_categories: BTreeMap<String, CategoryStats>,
    pub check_goals: usize,
    pub stages: Vec<StageSummary>,
    /// This run's wall time.
    pub seconds: f64,
}

/// The stages [`learn`] runs with `options`, in order: their names in `manifest.json` and in
/// the progress it reports ([`crate::progress::ProgressUpdate::stage`]).
pub fn stages(options: &LearnOptions) -> Vec<&'static str> {
    let mut stages = vec!["dataset"];
    if options.sweep {
        stages.push("sweep");
    }
    stages.extend(["model", "inverse"]);
    if options.release {
        stages.push("release");
    }
    stages.push("check");
    stages
}

/// Learns (or resumes, or reuses) a thrower for `scenario`'s arm in `options.out`.
///
/// Each stage's start and its progress go to stderr, or to the calling thread's sink of
/// [`crate::progress::reporting_to`]; `stop` ends the run at the next safe point with an
/// interrupted error, and the same call then continues where it stopped.
pub fn learn(
    scenario: &Scenario,
    options: &LearnOptions,
    stop: &AtomicBool,
) -> Result<LearnReport> {
    let started = Instant::now();
    scenario.validate()?;
    options.config.validate()?;
    if options.levels.len() < 2 {
        return Err(Error::invalid(
            "levels",
            "at least 2 per actuation value are needed to span the arm's throws",
        ));
    }
    // The grid and the check are refused here, before the folder is claimed for them.
    crate::dataset::Grid::new(options.levels.clone(), scenario.actuation.tau_bound)?;
    if options.check_goals == 0 {
        return Err(Error::invalid("check goals", "must be at least 1"));
    }
    let max_goals = crate::solve::evaluate::MAX_GOALS;
    if options.check_goals > max_goals {
        return Err(Error::invalid(
            "check goals",
            format!(
                "{} is more than the limit of {max_goals}",
                options.check_goals
            ),
        ));
    }
    let dir = options.out.as_path();
    claim_folder(scenario, options)?;
    let mut run = Run::open(dir, "learn", MANIFEST_FORMAT)?;
    let scenario_json = serde_json::to_string(scenario).expect("a scenario serialises");

    // 1. The grid of throws on the arm (the dataset resumes its partial file).
    let (data, data_digest) = run.dataset(scenario, &options.levels, options.threads, stop)?;
    // The workspace must be something to aim at: refused here with the reason.
    let region = ReachableRegion::of_dataset(&data)?;

    // 2. Optionally the sweep, for the configuration.
    let base = TrainConfig {
        seed: options.seed,
        ..options.config.clone()
    };
    let (sweep, config) = if options.sweep {
        let configs = model::sweep_configurations(&TrainConfig {
            members: 1,
            ..base.clone()
        });
        let sweep_path = dir.join("sweep.json");
        let (results, _) = run.stage(
            "sweep",
            &format!("{} configurations", configs.len()),
            &digest(format!("{data_digest}|{configs:?}").as_bytes()),
            |record| {
                let text = std::fs::read(&sweep_path).ok()?;
                (digest(&text) == record.digest)
                    .then(|| serde_json::from_slice::<Vec<SweepResult>>(&text).ok())?
            },
            || {
                let sweep = model::run_sweep(&data, &configs, Some(&dir.join("sweep")), stop)?;
                let text = serde_json::to_vec_pretty(&sweep.results).expect("results serialise");
                crate::files::write_atomically(&sweep_path, &text)?;
                model::sweep_figure(&dir.join("sweep.png"), &sweep.results)?;
                Ok((sweep.results, digest(&text)))
            },
        )?;
        let best = results
            .iter()
            .min_by(|a, b| a.test_mean_mm.total_cmp(&b.test_mean_mm))
            .ok_or_else(|| Error::new("learn: the sweep has no result"))?;
        let config = configs
            .iter()
            .find(|c| model::label(c) == best.configuration)
            .cloned()
            .ok_or_else(|| {
                Error::new("learn: the sweep's best configuration is not in the sweep")
            })?;
        (
            Some(results),
            TrainConfig {
                members: base.members,
                learning_rate: base.learning_rate,
                ..config
            },
        )
    } else {
        (None, base.clone())
    };

    // 3. The direct model: the thrower.
    let model_path = dir.join("model.json");
    let (model, model_digest) = run.direct_model(
        "model",
        &model::label(&config),
        &digest(format!("{data_digest}|{config:?}").as_bytes()),
        "model.json",
        &data,
        &config,
        options.threads,
        stop,
    )?;

    // 4. The amortised inverse, the search's warm start.
    let inverse_path = dir.join("inverse.json");
    let inverse_config = TrainConfig {
        units: 64,
        activation: Activation::Relu,
        normalization: NormalizationKind::Zscore,
        members: 1,
        learning_rate: TrainConfig::default().learning_rate,
        ..base.clone()
    };
    let (inverse, _) = run.inverse(
        &data,
        &model,
        &model_digest,
        scenario.actuation.tau_bound,
        &inverse_config,
        stop,
    )?;

    // 5. Optionally the release model, for targets off the ground (`release.json` beside the
    // model, which `--model DIR/model.json` picks up).
    let release = if options.release {
        Some(run.release_model(&data, &config, options.threads, stop)?.0)
    } else {
        None
    };

    // 6. The check: Table 2 on this arm, open loop and refined.
    let check_path = dir.join("check.json");
    let evaluate_options = EvaluateOptions {
        goals: options.check_goals,
        seed: options.seed,
        refine: true,
        threads: options.threads,
        solve: SolveOptions {
            seed: options.seed,
            ..SolveOptions::default()
        },
        ..EvaluateOptions::default()
    };
    let interrupted = run.interrupted("the check");
    let (check, _) = run.stage(
        "check",
        &format!("{} goals, open loop and refined", options.check_goals),
        &digest(
            format!(
                "{scenario_json}|{model_digest}|{}|{}",
                options.check_goals, options.seed
            )
            .as_bytes(),
        ),
        |record| {
            let text = std::fs::read(&check_path).ok()?;
            (digest(&text) == record.digest)
                .then(|| serde_json::from_slice::<Evaluation>(&text).ok())?
        },
        || {
            let thrower =
                Thrower::new(scenario.clone(), model.clone(), None, Some(region.clone()))?;
            let evaluation = evaluate(&thrower, &evaluate_options, stop).map_err(|e| {
                if stop.load(Ordering::Relaxed) {
                    interrupted
                } else {
                    e
                }
            })?;
            let text = serde_json::to_vec_pretty(&evaluation).expect("an evaluation serialises");
            crate::files::write_atomically(&check_path, &text)?;
            Ok((evaluation, digest(&text)))
        },
    )?;
    drop(inverse);
    let release_metrics = release.as_ref().and_then(|r| r.metrics);

    let metrics = model.metrics;
    let report = LearnReport {
        dir: dir.to_path_buf(),
        model: model_path,
        inverse: inverse_path,
        release: release.as_ref().map(|_| dir.join("release.json")),
        release_test_mm: release_metrics.map(|m| [m.test_mean_mm, m.test_max_mm]),
        scenario: scenario.name.clone(),
        levels: options.levels.clone(),
        dataset_rows: data.rows.len(),
        d_m: region.d_m,
        configuration: model::label(&config),
        test_mean_mm: metrics.map_or(f64::NAN, |m| m.test_mean_mm),
        test_max_mm: metrics.map_or(f64::NAN, |m| m.test_max_mm),
        sweep,
        open_loop_categories: check.categories.clone(),
        refined_categories: check
            .refined_categories
            .clone()
            .ok_or_else(|| Error::new("learn: the check was not refined"))?,
        check_goals: check.goals.len(),
        stages: run.summaries,
        seconds: started.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_vec_pretty(&report).expect("a report serialises");
    crate::files::write_atomically(&dir.join("report.json"), &json)?;
    crate::files::write_atomically(&dir.join("report.md"), report.markdown().as_bytes())?;
    Ok(report)
}

impl LearnReport {
    /// The report as Markdown.
    pub fn markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "# A thrower for the arm '{}'\n", self.scenario);
        let _ = writeln!(
            md,
            "The thrower is `{}`: pass it as `--model` to `solve`, `evaluate`, `record`, `video` and `app`.\n",
            self.model.display()
        );
        let _ = writeln!(
            md,
            "- grid: {} levels per actuation value ({:?}), {} throws",
            self.levels.len(),
            self.levels,
            self.dataset_rows
        );
        let _ = writeln!(
            md,
            "- workspace: d = {:.4} m (half side of the square around the landings)",
            self.d_m
        );
        let _ = writeln!(
            md,
            "- model: {}, held-out test error mean {:.3} mm, max {:.3} mm",
            self.configuration, self.test_mean_mm, self.test_max_mm
        );
        let _ = writeln!(md, "\n## Check: {} goals on this arm\n", self.check_goals);
        let _ = writeln!(md, "```text");
        md.push_str(&table_2("open loop", &self.open_loop_categories));
        md.push_str(&table_2(
            "refined on the simulator",
            &self.refined_categories,
        ));
        let _ = writeln!(md, "```");
        let _ = writeln!(
            md,
            "\nThe paper's columns are the paper's arm and its 1502 goals, for comparison only.\n"
        );
        let _ = writeln!(md, "## Stages\n");
        let _ = writeln!(md, "| stage | what | seconds | |");
        let _ = writeln!(md, "|---|---|---|---|");
        for s in &self.stages {
            let _ = writeln!(
                md,
                "| {} | {} | {:.1} | {} |",
                s.name,
                s.what,
                s.seconds,
                if s.reused { "reused" } else { "computed" }
            );
        }
        let _ = writeln!(md, "\nThis run: {:.1} s.", self.seconds);
        md
    }
}
