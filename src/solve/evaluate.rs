//! The paper's Table 2: many goals drawn over the reachable workspace, each solved on the
//! model, thrown in the simulator and measured; errors by category of distance.

use super::aim::{Aim, AimOptions, Outside, Thrower};
use super::goal::{Aiming, Refining, SolveOptions};
use crate::actuation::Actuation;
use crate::progress::Progress;
use crate::rod::RodBatch;
use crate::throw::{throw_many, Extent};
use crate::{Error, Result};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// The most goals one evaluation takes: each goal is solved, thrown and kept in memory for
/// the tables and figures (the paper's Table 2 has 1502).
pub const MAX_GOALS: usize = 1_000_000;

/// What to evaluate.
#[derive(Debug, Clone)]
pub struct EvaluateOptions {
    pub goals: usize,
    /// Seeds the goals (and the searches).
    pub seed: u64,
    /// Refine each throw on the simulator.
    pub refine: bool,
    /// Refinement stops below this miss, as a fraction of d (0.01 % by default).
    pub refine_tolerance_of_d: f64,
    /// Refinement throws at most.
    pub refine_max_throws: usize,
    pub threads: usize,
    pub solve: SolveOptions,
    /// Targets past the workspace's rim to time (aimed at the nearest reachable point); 0: none.
    pub rim_targets: usize,
}

impl Default for EvaluateOptions {
    fn default() -> Self {
        EvaluateOptions {
            goals: 1502,
            seed: 0,
            refine: false,
            refine_tolerance_of_d: super::goal::REFINE_TOLERANCE_OF_D,
            refine_max_throws: super::goal::REFINE_MAX_THROWS,
            threads: 1,
            solve: SolveOptions::default(),
            rim_targets: 0,
        }
    }
}

/// One goal's result.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GoalResult {
    pub goal: [f64; 2],
    pub category: char,
    pub tau: [f64; 6],
    pub predicted: [f64; 3],
    pub landing: [f64; 3],
    /// Open-loop error: simulated landing minus goal, in mm.
    pub error_mm: f64,
    pub solve_ms: f64,
    /// After refinement, when asked for.
    pub refined_error_mm: Option<f64>,
    pub refined_throws: Option<usize>,
    /// Objective evaluations of the (cold-started) search.
    pub evaluations: usize,
    /// With an inverse model: its answer alone and as the search's warm start.
    pub inverse: Option<InverseGoalResult>,
    /// With an identified arm: the simulated throws of it that corrected the solution.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub correction_throws: Option<usize>,
}

/// One goal with the inverse model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InverseGoalResult {
    /// The inverse's tau, thrown as it is.
    pub tau: [f64; 6],
    pub landing: [f64; 3],
    pub error_mm: f64,
    /// Time to evaluate the inverse.
    pub inverse_ms: f64,
    /// Basin-Hopping warm-started at the inverse's tau: its tau, thrown.
    pub warm_tau: [f64; 6],
    pub warm_landing: [f64; 3],
    pub warm_error_mm: f64,
    /// The warm-started search's time, the inverse's evaluation included.
    pub warm_solve_ms: f64,
    pub warm_evaluations: usize,
}

/// The inverse model's rows of Table 2.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InverseEvaluation {
    /// The inverse alone (its tau thrown), by category.
    pub categories: BTreeMap<String, CategoryStats>,
    /// Basin-Hopping warm-started from it, by category.
    pub warm_categories: BTreeMap<String, CategoryStats>,
    pub inverse_ms_median: f64,
    pub warm_solve_ms_median: f64,
    pub warm_solve_ms_max: f64,
    /// Median objective evaluations per goal, warm and cold.
    pub warm_evaluations_median: f64,
    pub cold_evaluations_median: f64,
}

/// Errors of one category, in mm and in percent of d.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct CategoryStats {
    pub throws: usize,
    pub max_mm: f64,
    pub mean_mm: f64,
    pub max_percent: f64,
    pub mean_percent: f64,
}

/// The whole evaluation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Evaluation {
    pub d_m: f64,
    /// Open loop, by category A, B, C and all.
    pub categories: BTreeMap<String, CategoryStats>,
    /// After refinement, when asked for.
    pub refined_categories: Option<BTreeMap<String, CategoryStats>>,
    pub solve_ms_median: f64,
    pub solve_ms_max: f64,
    /// With an inverse model (`--inverse`).
    pub inverse: Option<InverseEvaluation>,
    /// Targets past the rim, when asked for.
    #[serde(default)]
    pub rim: Option<RimTiming>,
    pub goals: Vec<GoalResult>,
}

/// Targets outside the reachable workspace, each moved to the nearest reachable point and
/// aimed at as the workbench does for a click there: how long the solve takes, how far the
/// goal moved and how close the throw lands.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RimTiming {
    pub targets: usize,
    /// Side of the square around the base the targets were drawn from (4 d).
    pub square_m: f64,
    pub solve_ms_median: f64,
    pub solve_ms_max: f64,
    pub moved_m_median: f64,
    pub error_mm_mean: f64,
    pub error_mm_max: f64,
}

/// Table-2 statistics of (category, error in mm) pairs.
pub fn category_stats(errors: &[(char, f64)], d_m: f64) -> BTreeMap<String, CategoryStats> {
    let mut table = BTreeMap::new();
    for name in ["A", "B", "C", "all"] {
        let picked: Vec<f64> = errors
            .iter()
            .filter(|(c, _)| name == "all" || name.starts_with(*c))
            .map(|&(_, e)| e)
            .collect();
        let throws = picked.len();
        let max_mm = picked.iter().fold(0.0f64, |m, &e| m.max(e));
        let mean_mm = if throws > 0 {
            picked.iter().sum::<f64>() / throws as f64
        } else {
            0.0
        };
        let percent = |mm: f64| 100.0 * mm / (1e3 * d_m);
        table.insert(
            name.to_string(),
            CategoryStats {
                throws,
                max_mm,
                mean_mm,
                max_percent: percent(max_mm),
                mean_percent: percent(mean_mm),
            },
        );
    }
    table
}

/// The median of some values (NaN when empty).
pub fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    match sorted.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => sorted[n / 2],
        n => 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]),
    }
}

/// Draws the goals over the thrower's workspace, then aims at each through the goal pipeline
/// ([`Thrower::aim`]: cold-started Basin-Hopping, the paper's method, thrown and optionally
/// refined), on `options.threads` threads. With an inverse in the thrower, also, per goal,
/// its tau thrown as it is and Basin-Hopping warm-started from it (same seed): the extra rows
/// of Table 2.
pub fn evaluate(
    thrower: &Thrower,
    options: &EvaluateOptions,
    stop: &AtomicBool,
) -> Result<Evaluation> {
    check_goal_count(options.goals)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(options.seed);
    let goals = thrower.region.sample(options.goals, &mut rng);
    let evaluation = evaluate_goals(thrower, &goals, options, "evaluate", stop)?;
    let rim = match options.rim_targets {
        0 => None,
        n => Some(rim_timing(thrower, n, options, &mut rng)?),
    };
    Ok(Evaluation { rim, ..evaluation })
}

/// [`evaluate`] on the given goals (no rim timing), its progress bar named `stage`.
pub fn evaluate_goals(
    thrower: &Thrower,
    goals: &[[f64; 2]],
    options: &EvaluateOptions,
    stage: &str,
    stop: &AtomicBool,
) -> Result<Evaluation> {
    let inverse = thrower.inverse.as_ref();
    let d_m = thrower.region.d_m;
    let mut progress = Progress::new(stage, "goals", goals.len() as u64, 0);
    let mut finished = 0;
    // Goals go to the workers a group at a time, so that a group's open-loop throws share
    // batched rods (as many goals as a batch has throws).
    let group = RodBatch::throws();
    let groups: Vec<&[[f64; 2]]> = goals.chunks(group).collect();
    let results = crate::parallel::map_with(
        groups.len(),
        options.threads,
        stop,
        || (),
        |_, index| goal_group(thrower, groups[index], options),
        |done| {
            finished = (done * group).min(goals.len());
            progress.update(finished as u64);
        },
    );
    progress.finish(finished as u64);
    if stop.load(Ordering::Relaxed) {
        return Err(Error::interrupted("evaluate: interrupted"));
    }
    let mut all = Vec::with_capacity(goals.len());
    for results in results {
        all.extend(results?);
    }
    let goals: Vec<GoalResult> = all;
    let inverse = inverse.map(|_| {
        let with: Vec<(char, &InverseGoalResult)> = goals
            .iter()
            .map(|g| (g.category, g.inverse.as_ref().expect("inverse result")))
            .collect();
        let stats = |f: fn(&InverseGoalResult) -> f64| {
            let errors: Vec<(char, f64)> = with.iter().map(|&(c, r)| (c, f(r))).collect();
            category_stats(&errors, d_m)
        };
        let values = |f: fn(&InverseGoalResult) -> f64| -> Vec<f64> {
            with.iter().map(|&(_, r)| f(r)).collect()
        };
        let warm_times = values(|r| r.warm_solve_ms);
        let cold_evaluations: Vec<f64> = goals.iter().map(|g| g.evaluations as f64).collect();
        InverseEvaluation {
            categories: stats(|r| r.error_mm),
            warm_categories: stats(|r| r.warm_error_mm),
            inverse_ms_median: median(&values(|r| r.inverse_ms)),
            warm_solve_ms_median: median(&warm_times),
            warm_solve_ms_max: warm_times.iter().fold(0.0f64, |m, &t| m.max(t)),
            warm_evaluations_median: median(&values(|r| r.warm_evaluations as f64)),
            cold_evaluations_median: median(&cold_evaluations),
        }
    });
    Ok(Evaluation {
        inverse,
        ..Evaluation::of_goals(goals, d_m, options.refine)
    })
}

impl Evaluation {
    /// The tables of `goals` (open loop, and refined when `refined`) by category of `d_m`,
    /// and their solve times; no inverse rows, no rim timing.
    pub fn of_goals(goals: Vec<GoalResult>, d_m: f64, refined: bool) -> Evaluation {
        let open: Vec<(char, f64)> = goals.iter().map(|g| (g.category, g.error_mm)).collect();
        let refined_categories = refined.then(|| {
            let refined: Vec<(char, f64)> = goals
                .iter()
                .map(|g| (g.category, g.refined_error_mm.expect("refined")))
                .collect();
            category_stats(&refined, d_m)
        });
        let times: Vec<f64> = goals.iter().map(|g| g.solve_ms).collect();
        Evaluation {
            d_m,
            categories: category_stats(&open, d_m),
            refined_categories,
            solve_ms_median: median(&times),
            solve_ms_max: times.iter().fold(0.0f64, |m, &t| m.max(t)),
            inverse: None,
            rim: None,
            goals,
        }
    }
}

/// Refuses no goals, or more than [`MAX_GOALS`].
pub fn check_goal_count(goals: usize) -> Result<()> {
    if goals == 0 {
        return Err(Error::invalid("goals", "must be at least 1"));
    }
    if goals > MAX_GOALS {
        return Err(Error::invalid(
            "goals",
            format!(
                "{goals} is more than the limit of {MAX_GOALS} (each goal is solved, thrown and \
                 kept in memory for the tables; the paper's Table 2 has 1502)"
            ),
        ));
    }
    Ok(())
}

/// Draws `n` targets outside the workspace, uniformly in the square of side 4 d around the
/// base, and aims at each (warm-started as the workbench does), one at a time so the times
/// are not shared with other work.
fn rim_timing(
    thrower: &Thrower,
    n: usize,
    options: &EvaluateOptions,
    rng: &mut rand::rngs::StdRng,
) -> Result<RimTiming> {
    use rand::Rng;
    let half = 2.0 * thrower.region.d_m;
    let aim_options = AimOptions {
        solve: options.solve.clone(),
        outside: Outside::ThrowNearest,
        ..AimOptions::default()
    };
    let (mut times, mut moved, mut errors) = (Vec::new(), Vec::new(), Vec::new());
    while times.len() < n {
        let target = [rng.random_range(-half..half), rng.random_range(-half..half)];
        if thrower.region.contains(target) {
            continue;
        }
        let aim = thrower.aim(target, &aim_options)?;
        times.push(aim.solution.solve_ms);
        moved.push(aim.moved_m.unwrap_or(0.0));
        errors.push(aim.error_mm());
    }
    let max = |v: &[f64]| v.iter().fold(0.0f64, |m, &x| m.max(x));
    Ok(RimTiming {
        targets: n,
        square_m: 2.0 * half,
        solve_ms_median: median(&times),
        solve_ms_max: max(&times),
        moved_m_median: median(&moved),
        error_mm_mean: errors.iter().sum::<f64>() / n as f64,
        error_mm_max: max(&errors),
    })
}

/// Goals through the pipeline: per goal the cold-started aim of Table 2, and with an inverse
/// the inverse alone and the warm-started search. Every goal is solved first
/// ([`Thrower::plan`]), then all the group's open-loop throws are made together
/// ([`throw_many`], bit for bit the single throws), then the goals are refined together when
/// asked ([`refine_together`]).
fn goal_group(
    thrower: &Thrower,
    goals: &[[f64; 2]],
    options: &EvaluateOptions,
) -> Result<Vec<GoalResult>> {
    let cold = AimOptions {
        solve: options.solve.clone(),
        warm_start: false,
        refine: options.refine,
        refine_tolerance_of_d: options.refine_tolerance_of_d,
        refine_max_throws: options.refine_max_throws,
        outside: Outside::Refuse,
        throw_inverse_alone: false,
        margin_m: super::target::DEFAULT_MARGIN_M,
    };
    let warm = AimOptions {
        warm_start: true,
        refine: false,
        throw_inverse_alone: true,
        ..cold.clone()
    };
    let mut plans = Vec::with_capacity(goals.len());
    for &goal in goals {
        let warm_plan = match &thrower.inverse {
            Some(_) => Some(thrower.plan(goal, &warm)?),
            None => None,
        };
        plans.push((thrower.plan(goal, &cold)?, warm_plan));
    }
    // Per goal, in this order: the inverse alone and the warm start (with an inverse), the
    // cold start.
    let mut actuations = Vec::with_capacity(3 * goals.len());
    for (cold_plan, warm_plan) in &plans {
        if let Some(warm_plan) = warm_plan {
            let (alone, _) = warm_plan
                .inverse_alone
                .expect("asked for the inverse alone");
            actuations.push(Actuation::mirrored(alone));
            actuations.push(Actuation::mirrored(warm_plan.tau()));
        }
        actuations.push(Actuation::mirrored(cold_plan.tau()));
    }
    let mut outcomes = throw_many(thrower.thrown_arm(), &actuations, Extent::ToRelease).into_iter();
    let mut next = || outcomes.next().expect("one outcome per actuation");
    let mut aims = Vec::with_capacity(goals.len());
    for (cold_plan, warm_plan) in plans {
        let inverse = match warm_plan {
            None => None,
            Some(warm_plan) => {
                let (alone, open) = (next()?, next()?);
                // Not refined: its open loop is what the table compares.
                let (warm, _) = thrower.open_loop(warm_plan, Some(alone), open);
                let alone = warm.inverse_alone.expect("asked for the inverse alone");
                Some(InverseGoalResult {
                    tau: alone.tau,
                    landing: alone.landing,
                    error_mm: alone.error_mm,
                    inverse_ms: alone.inverse_ms,
                    warm_tau: warm.open_loop.tau,
                    warm_landing: warm.open_loop.outcome.landing_point_m,
                    warm_error_mm: warm.open_loop.error_mm,
                    warm_solve_ms: warm.solution.solve_ms,
                    warm_evaluations: warm.solution.evaluations,
                })
            }
        };
        let (aim, solver) = thrower.open_loop(cold_plan, None, next()?);
        aims.push((aim, solver, inverse));
    }
    if cold.refine {
        refine_together(thrower, &mut aims, &cold)?;
    }
    let mut results = Vec::with_capacity(goals.len());
    for (aim, _, inverse) in aims {
        results.push(GoalResult {
            goal: aim.goal,
            category: aim.category,
            tau: aim.open_loop.tau,
            predicted: aim.solution.predicted,
            landing: aim.open_loop.outcome.landing_point_m,
            error_mm: aim.open_loop.error_mm,
            solve_ms: aim.solution.solve_ms,
            refined_error_mm: aim.refined.as_ref().map(|r| 1e3 * r.miss_m),
            refined_throws: aim.refined.as_ref().map(|r| r.throws),
            evaluations: aim.solution.evaluations,
            inverse,
            correction_throws: aim.corrected.as_ref().map(|c| c.simulated_throws),
        });
    }
    Ok(results)
}

/// Refines the open-loop aims of a group together: each round, every goal not yet done gives
/// its next trial ([`Refining`]) and all the trials are thrown as batches; each goal goes
/// through the very steps [`crate::solve::goal::refine`] takes alone.
pub(super) fn refine_together<S: Aiming, T>(
    thrower: &Thrower,
    aims: &mut [(Aim, S, T)],
    options: &AimOptions,
) -> Result<()> {
    let mut refining: Vec<Option<Refining>> = aims
        .iter()
        .map(|(aim, solver, _)| {
            let open = &aim.open_loop;
            Some(Refining::start(
                solver,
                aim.goal,
                open.tau,
                &open.outcome,
                options.refine_tolerance_of_d * aim.d_m,
                options.refine_max_throws,
            ))
        })
        .collect();
    loop {
        let mut trials = Vec::new();
        for (index, ((aim, solver, _), state)) in aims.iter_mut().zip(&mut refining).enumerate() {
            let Some(refinement) = state else { continue };
            match refinement.next_trial(solver)? {
                Some(trial) => trials.push((index, trial)),
                None => {
                    if let Some(refined) = state.take().map(Refining::finish) {
                        thrower.set_refined(aim, refined);
                    }
                }
            }
        }
        if trials.is_empty() {
            return Ok(());
        }
        let actuations: Vec<Actuation> = trials
            .iter()
            .map(|&(_, t)| Actuation::mirrored(t))
            .collect();
        let landed = throw_many(thrower.thrown_arm(), &actuations, Extent::ToRelease);
        for ((index, trial), landed) in trials.into_iter().zip(landed) {
            let state = refining[index].as_mut().expect("a goal still refining");
            state.observe(&aims[index].1, trial, &landed?);
        }
    }
}

/// The paper's Table 2 (for comparison columns only): category, throws, max mm, max %,
/// mean mm, mean %.
pub const PAPER_TABLE_2: [(&str, usize, f64, f64, f64, f64); 4] = [
    ("A", 260, 1.36, 0.11, 0.49, 0.04),
    ("B", 741, 5.97, 0.47, 0.81, 0.06),
    ("C", 501, 10.47, 0.83, 1.25, 0.10),
    ("all", 1502, 10.47, 0.83, 0.90, 0.07),
];

/// Table 2 as text: our numbers with the paper's beside them.
pub fn table_2(title: &str, ours: &BTreeMap<String, CategoryStats>) -> String {
    let mut text = format!(
        "{title}\n{:<4} {:>7} {:>10} {:>8} {:>10} {:>8}   | paper: {:>5} {:>7} {:>6} {:>7} {:>6}\n",
        "cat",
        "throws",
        "max mm",
        "max %",
        "mean mm",
        "mean %",
        "n",
        "max mm",
        "max %",
        "mean mm",
        "mean %"
    );
    for (name, n, max_mm, max_pc, mean_mm, mean_pc) in PAPER_TABLE_2 {
        let s = ours[name];
        text.push_str(&format!(
            "{name:<4} {:>7} {:>10.3} {:>8.3} {:>10.3} {:>8.3}   |        {n:>5} {max_mm:>7.2} {max_pc:>6.2} {mean_mm:>7.2} {mean_pc:>6.2}\n",
            s.throws, s.max_mm, s.max_percent, s.mean_mm, s.mean_percent
        ));
    }
    text
}

/// Writes the evaluation's figures into `dir`: goals by category and error (Figure 7),
/// the error histogram and the solve times.
pub fn write_figures(evaluation: &Evaluation, dir: &std::path::Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io("create", dir, e))?;
    let points: Vec<crate::plot::GoalPoint> = evaluation
        .goals
        .iter()
        .map(|g| crate::plot::GoalPoint {
            x: g.goal[0],
            y: g.goal[1],
            category: g.category,
            // The paper's Figure 7: the open-loop throw (refined errors have their histogram).
            error_mm: g.error_mm,
        })
        .collect();
    crate::plot::goals_figure(&dir.join("goals.png"), &points, evaluation.d_m)?;
    let errors: Vec<f64> = evaluation.goals.iter().map(|g| g.error_mm).collect();
    crate::plot::histogram_figure(
        &dir.join("errors.png"),
        "Open-loop landing error",
        "error [mm]",
        &errors,
        40,
    )?;
    if evaluation.refined_categories.is_some() {
        let refined: Vec<f64> = evaluation
            .goals
            .iter()
            .filter_map(|g| g.refined_error_mm)
            .collect();
        crate::plot::histogram_figure(
            &dir.join("refined_errors.png"),
            "Refined landing error",
            "error [mm]",
            &refined,
            40,
        )?;
    }
    let times: Vec<f64> = evaluation.goals.iter().map(|g| g.solve_ms).collect();
    crate::plot::histogram_figure(
        &dir.join("solve_times.png"),
        "Basin-Hopping solve time",
        "time [ms]",
        &times,
        40,
    )
}
