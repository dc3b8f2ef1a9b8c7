//! A thrower for any arm from one call: the throws of a grid on the arm, the amortised inverse,
//! throws aimed across the workspace with a pilot model, the direct model on both (the
//! configuration the paper arm's sweep found best, trained as an ensemble), the reachable
//! workspace (inside the model file), and a short check (Table 2 on a few hundred goals, open
//! loop and refined), in one folder:
//!
//! | file | what |
//! |---|---|
//! | `data.csv` (+ sidecar) | the grid of throws on the arm |
//! | `inverse.json` | the amortised inverse (goal -> tau), the search's warm start |
//! | `pilot.json` | a quick model on the grid alone, to find where the thrower will aim |
//! | `aimed.csv` | throws at the pilot's solutions for goals over the workspace (a quarter thrown, the others their mirror images) |
//! | `model.json` | the thrower: every command and the workbench take it |
//! | `check.json` | the check's evaluation |
//! | `report.md`, `report.json` | what was learnt and how well it throws |
//! | `manifest.json` | the stages, so that the same call resumes or reuses them ([`crate::stages`]) |
//!
//! Why the aimed throws: the searches' solutions lie on two sheets of the actuation space,
//! mostly between the grid's levels (the commands search from the inverse's answer, Table 2,
//! the paper's method, from the centre; on the paper arm the two lie a median 0.14 of tau apart,
//! as far as the grid's spacing, and the inverse's answers are no substitute for either);
//! throws on those sheets teach the model the arm where it is used. So the aimed throws are the
//! solutions of a quick pilot model, every other goal searched each way. Half their goals lie
//! in the paper's category A (within d/2 of the base), a quarter each in B and C (see
//! [`LearnOptions::aimed_throws`] for why).
//!
//! The grid is the paper's spacing scaled to the arm's tau bound (six levels: +-b/5, +-3b/5,
//! +-b); `levels` takes any other. A five-level grid with a level at 0 (15625 throws, a third of
//! the time) was measured on the paper arm and threw worse everywhere, near the base included
//! (open loop 0.099 % of d against 0.068 % with four members; see the README).

use crate::dataset::workspace::ReachableRegion;
use crate::model::{self, Activation, InverseModel, Model, NormalizationKind, ReleaseModel};
use crate::model::{SweepResult, TrainConfig};
use crate::scenario::Scenario;
use crate::solve::aim::{AimOptions, Thrower};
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
    /// Throws at the solutions (on a pilot model, from the inverse's answer) for goals drawn
    /// over the workspace, trained on with the grid's rows (0: the grid alone, as the paper).
    /// Half the goals come from the workspace's part in the paper's category A (r < d/2), a
    /// quarter each from B and C ([`ReachableRegion::sample_by_category`]), each uniform over
    /// its part: the accuracy asked is in % of d, the same tolerance in mm in every category,
    /// and the near-base category is the hardest for a model trained on a grid without a level
    /// at 0 (uniform goals put a quarter of the throws in A on the paper arm; a third, and
    /// half, brought its mean down, see the README). A quarter of them are solved and thrown,
    /// and each throw gives its three mirror images (exact, as the grid's rows): the throws
    /// for the mirrored goals at a quarter of the time.
    pub aimed_throws: usize,
}

/// The default number of aimed throws ([`LearnOptions::aimed_throws`]). The searches'
/// solutions lie on sheets over the two-dimensional workspace, so the count is about the
/// workspace's resolution (15000 goals: about 120 x 120), not the grid's size. Measured: 5000
/// and 15000 on the paper arm and long-soft (see the README); 15000 is the first to bring
/// long-soft's open loop within the paper's mean.
pub const AIMED_THROWS: usize = 15000;

/// The most aimed throws a run takes (the largest grid's rows).
pub const MAX_AIMED_THROWS: usize = crate::dataset::MAX_GRID_ROWS;

/// Held-out goals the inverse is checked on by throwing (it is trained before the direct model).
const INVERSE_CHECK_GOALS: usize = 256;

/// The pilot model the aimed throws are solved on: members and epochs (a twentieth of the
/// thrower's training: its solutions lie within a few thousandths of tau of the thrower's).
const PILOT_MEMBERS: usize = 2;
const PILOT_EPOCHS: usize = 300;

/// The aimed throws' shares of the categories A, B, C ([`LearnOptions::aimed_throws`]).
const AIMED_SHARES: [usize; 3] = [2, 1, 1];

/// An aimed throw and its mirror images ([`crate::dataset::MIRROR_IMAGES`]), in this order.
const MIRROR_GROUP: usize = 1 + crate::dataset::MIRROR_IMAGES.len();

/// Seeds the aimed throws' goals apart from the check's (which draws with the seed itself).
const AIMED_STREAM: u64 = 0xA1ED_7A26_E75C_0DE5;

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
            aimed_throws: AIMED_THROWS,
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
    /// Throws at the pilot model's solutions for goals over the workspace, trained on with
    /// the grid.
    pub aimed_throws: usize,
    /// How far those throws landed from their goals (the pilot's open loop), in mm (mean, max).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub aimed_miss_mm: Option<[f64; 2]>,
    pub stages: Vec<StageSummary>,
    /// This run's wall time.
    pub seconds: f64,
}

/// The aimed throws of a learn folder (`aimed.csv`): their rows and how far from their goals
/// they landed.
struct Aimed {
    rows: crate::dataset::Dataset,
    miss_mm: [f64; 2],
}

/// The stage "aimed": `options.aimed_throws` throws where the thrower will aim, into
/// `dir/aimed.csv` (dataset rows, no sidecar: they are no grid). A quarter of them are solved
/// and thrown: goals shared over the workspace's parts in the paper's categories
/// ([`AIMED_SHARES`]), each uniform over its part (a stream of the seed apart from the
/// check's; see [`LearnOptions::aimed_throws`]), each solved by `aimer` (the pilot model; every other goal
/// from the inverse's answer, the others from the centre) and thrown on the arm; each throw
/// then gives its three mirror images ([`crate::dataset::mirror_row`], exact, as the grid's
/// rows), the throws of the mirrored goals. `key` names the models; the digest is the rows'.
fn aimed_throws(
    run: &mut Run<'_>,
    aimer: &Thrower,
    key: &str,
    options: &LearnOptions,
    stop: &AtomicBool,
) -> Result<Aimed> {
    use rand::SeedableRng;
    let path = run.dir().join("aimed.csv");
    let count = options.aimed_throws;
    let goals = aimer.region.sample_by_category(
        count.div_ceil(MIRROR_GROUP),
        AIMED_SHARES,
        &mut rand::rngs::StdRng::seed_from_u64(options.seed ^ AIMED_STREAM),
    );
    // Each solved goal's throw is the first of its group of mirror images.
    let miss_mm = |rows: &crate::dataset::Dataset| {
        let misses: Vec<f64> = rows
            .rows
            .iter()
            .step_by(MIRROR_GROUP)
            .zip(&goals)
            .map(|(row, goal)| 1e3 * (row[12] - goal[0]).hypot(row[13] - goal[1]))
            .collect();
        let metrics = model::Metrics::of_misses_mm(&misses);
        [metrics.test_mean_mm, metrics.test_max_mm]
    };
    let interrupted = run.interrupted("the aimed throws");
    let (rows, _) = run.stage(
        "aimed",
        &format!(
            "{count} throws where the pilot aims, a quarter solved and thrown, the others their \
             mirror images"
        ),
        &digest(
            format!(
                "{key}|{count}|{}|warm,cold|strata {AIMED_SHARES:?}|mirrored",
                options.seed
            )
            .as_bytes(),
        ),
        |record| {
            let rows = crate::dataset::Dataset::load(&path).ok()?;
            (rows.checksum == record.digest && rows.rows.len() == count).then_some(rows)
        },
        || {
            // Every other goal as each kind of search aims: from the inverse's answer (the
            // commands and the workbench) and from the centre (Table 2, the paper's method).
            // Their solutions lie on two different sheets, about 0.14 of tau apart.
            let warm = AimOptions {
                solve: SolveOptions {
                    seed: options.seed,
                    ..SolveOptions::default()
                },
                ..AimOptions::default()
            };
            let cold = AimOptions {
                warm_start: false,
                ..warm.clone()
            };
            let solving = goals.len();
            let mut bar = crate::progress::Progress::new("aimed goals", "goals", solving as u64, 0);
            let solved = crate::parallel::map_with(
                solving,
                options.threads,
                stop,
                || (aimer.solver(&warm), aimer.solver(&cold)),
                |(warm, cold), i| match if i % 2 == 0 { warm } else { cold } {
                    Ok(solver) => solver.solve(goals[i], &[]).map(|s| s.tau),
                    Err(e) => Err(e.clone()),
                },
                |done| bar.update(done as u64),
            );
            bar.finish(solved.len() as u64);
            if solved.len() < solving {
                return Err(interrupted);
            }
            let taus = solved.into_iter().collect::<Result<Vec<_>>>()?;
            let thrown = crate::dataset::simulate_rows_on_threads(
                &aimer.scenario,
                &taus,
                options.threads,
                "aimed throws",
                stop,
            )?;
            if thrown.len() < solving {
                return Err(interrupted);
            }
            let mirrored = thrown
                .iter()
                .flat_map(|row| {
                    let images = crate::dataset::MIRROR_IMAGES
                        .map(|(a, b)| crate::dataset::mirror_row(row, a, b));
                    std::iter::once(*row).chain(images)
                })
                .take(count)
                .collect();
            let rows = crate::dataset::write_rows(&path, mirrored)?;
            let checksum = rows.checksum.clone();
            Ok((rows, checksum))
        },
    )?;
    Ok(Aimed {
        miss_mm: miss_mm(&rows),
        rows,
    })
}

/// The stages [`learn`] runs with `options`, in order: their names in `manifest.json` and in
/// the progress it reports ([`crate::progress::ProgressUpdate::stage`]).
pub fn stages(options: &LearnOptions) -> Vec<&'static str> {
    let mut stages = vec!["dataset"];
    if options.sweep {
        stages.push("sweep");
    }
    stages.push("inverse");
    if options.aimed_throws > 0 {
        stages.extend(["pilot", "aimed"]);
    }
    stages.push("model");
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
                let (sweep, table) =
                    model::run_sweep_in(dir, &data, &configs, options.threads, stop)?;
                Ok((sweep.results, digest(&table)))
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

    // 3. The amortised inverse, the search's warm start, from the grid's rows alone.
    let inverse_path = dir.join("inverse.json");
    let inverse_config = TrainConfig {
        units: 64,
        activation: Activation::Relu,
        normalization: NormalizationKind::Zscore,
        members: 1,
        learning_rate: TrainConfig::default().learning_rate,
        ..base.clone()
    };
    let inverse_check = model::InverseCheck::Thrown {
        scenario,
        goals: INVERSE_CHECK_GOALS,
        threads: options.threads,
    };
    let (inverse, inverse_digest) = run.inverse(
        &data,
        (inverse_check, &format!("thrown {INVERSE_CHECK_GOALS}")),
        scenario.actuation.tau_bound,
        &inverse_config,
        stop,
    )?;

    // 4. Throws where the thrower will aim: goals over the workspace solved on a quick pilot
    // model as the searches solve them (from the inverse's answer and from the centre), thrown
    // on the arm and trained on with the grid. The final model's solutions lie next to the
    // pilot's.
    let (training, aimed) = if options.aimed_throws > 0 {
        let pilot_config = TrainConfig {
            members: PILOT_MEMBERS,
            max_epochs: PILOT_EPOCHS.min(config.max_epochs),
            ..config.clone()
        };
        let (pilot, pilot_digest) = run.direct_model(
            "pilot",
            &format!("{} to aim with", model::label(&pilot_config)),
            &digest(format!("{data_digest}|pilot|{pilot_config:?}").as_bytes()),
            "pilot.json",
            &data,
            &pilot_config,
            options.threads,
            stop,
        )?;
        let aimer = Thrower::new(
            scenario.clone(),
            pilot,
            Some(inverse.clone()),
            Some(region.clone()),
        )?;
        let aimed = aimed_throws(
            &mut run,
            &aimer,
            &format!("{inverse_digest}|{pilot_digest}"),
            options,
            stop,
        )?;
        (data.with_aimed(&aimed.rows), Some(aimed))
    } else {
        (data.clone(), None)
    };
    let training_digest = match &aimed {
        Some(aimed) => format!("{data_digest}|{}", aimed.rows.checksum),
        None => data_digest.clone(),
    };

    // 5. The direct model: the thrower.
    let model_path = dir.join("model.json");
    let (model, model_digest) = run.direct_model(
        "model",
        &model::label(&config),
        &digest(format!("{training_digest}|{config:?}").as_bytes()),
        "model.json",
        &training,
        &config,
        options.threads,
        stop,
    )?;

    // 6. Optionally the release model, for targets off the ground (`release.json` beside the
    // model, which `--model DIR/model.json` picks up).
    let release = if options.release {
        Some(
            run.release_model(&training, &config, options.threads, stop)?
                .0,
        )
    } else {
        None
    };

    // 7. The check: Table 2 on this arm, open loop and refined, aimed as every command aims
    // with this folder's model (the inverse's answer as the search's start).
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
                "{scenario_json}|{model_digest}|{inverse_digest}|{}|{}",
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
            let thrower = Thrower::new(
                scenario.clone(),
                model.clone(),
                Some(inverse.clone()),
                Some(region.clone()),
            )?;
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
        aimed_throws: aimed.as_ref().map_or(0, |a| a.rows.rows.len()),
        aimed_miss_mm: aimed.as_ref().map(|a| a.miss_mm),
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
        if let Some([mean, max]) = self.aimed_miss_mm {
            let _ = writeln!(
                md,
                "- aimed throws: {} at a pilot model's solutions for goals over the workspace \
                 (half of them within d/2 of the base; a quarter thrown, the others their mirror \
                 images), trained on with the grid (the thrown ones landed {mean:.2} mm from \
                 their goals on average, {max:.2} mm at most)",
                self.aimed_throws
            );
        }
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
