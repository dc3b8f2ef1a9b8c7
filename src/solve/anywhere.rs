//! Evaluations of targets off the ground plane, through the release model: Table 2 at a
//! height (or for targets that move), and drops into random reachable boxes.
//!
//! Goals are drawn as for the paper's Table 2 (uniformly over the region where throws come
//! down through the height), each solved, thrown in the simulator (a group at a time, in
//! batched rods) and refined together when asked; every goal goes through the very steps of
//! [`Thrower::aim_target`].

use super::aim::{Aim, AimOptions, Thrower};
use super::evaluate::{
    category_stats, median, refine_together, CategoryStats, EvaluateOptions, Evaluation, GoalResult,
};
use super::target::TargetSolver;
use crate::actuation::Actuation;
use crate::dataset::workspace::ReachableRegion;
use crate::progress::Progress;
use crate::rod::RodBatch;
use crate::target::{OpenBox, Target, TargetReport};
use crate::throw::{throw_many, Extent};
use crate::{Error, Result};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// Aims at every target (no walls), a group at a time on `options.threads` threads: planned
/// without refusal, thrown together, refined together when asked.
fn aim_all(
    thrower: &Thrower,
    targets: &[Target],
    options: &EvaluateOptions,
    label: &str,
    stop: &AtomicBool,
) -> Result<Vec<Aim>> {
    let aim_options = AimOptions {
        solve: options.solve.clone(),
        warm_start: true,
        refine: options.refine,
        refine_tolerance_of_d: options.refine_tolerance_of_d,
        refine_max_throws: options.refine_max_throws,
        ..AimOptions::default()
    };
    let group = RodBatch::throws();
    let groups: Vec<&[Target]> = targets.chunks(group).collect();
    let mut progress = Progress::new(label, "goals", targets.len() as u64, 0);
    let mut finished = 0;
    let results = crate::parallel::map_with(
        groups.len(),
        options.threads,
        stop,
        || (),
        |_, index| aim_group(thrower, groups[index], &aim_options),
        |done| {
            finished = (done * group).min(targets.len());
            progress.update(finished as u64);
        },
    );
    progress.finish(finished as u64);
    if stop.load(Ordering::Relaxed) {
        return Err(Error::interrupted(format!("{label}: interrupted")));
    }
    let mut aims = Vec::with_capacity(targets.len());
    for group in results {
        aims.extend(group?);
    }
    Ok(aims)
}

/// One group of [`aim_all`].
fn aim_group(thrower: &Thrower, targets: &[Target], options: &AimOptions) -> Result<Vec<Aim>> {
    let mut plans: Vec<(TargetSolver<'_>, super::goal::Solution, f64)> = Vec::new();
    for target in targets {
        plans.push(thrower.plan_target(target, &[], options, false)?);
    }
    let actuations: Vec<Actuation> = plans
        .iter()
        .map(|(_, solution, _)| Actuation::mirrored(solution.tau))
        .collect();
    let outcomes = throw_many(thrower.thrown_arm(), &actuations, Extent::ToRelease);
    let mut aims = Vec::with_capacity(targets.len());
    for ((solver, solution, d_m), outcome) in plans.into_iter().zip(outcomes) {
        let aim = thrower.open_loop_target(&solver, solution, outcome?, d_m);
        aims.push((aim, solver, ()));
    }
    if options.refine {
        refine_together(thrower, &mut aims, options)?;
    }
    Ok(aims.into_iter().map(|(aim, ..)| aim).collect())
}

/// What the goals of a Table 2 off the ground are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalKind {
    /// Points at this height (the object comes down through it).
    AtHeight(f64),
    /// Ground targets moving at this speed (m/s) in a random direction; drawn where they are
    /// at the landing, so that the goals cover the workspace as still ones do.
    Moving(f64),
}

/// Table 2 for goals of `kind`: the same evaluation (and JSON) as the ground's, with d and
/// the categories of the region at the goals' height.
pub fn evaluate_targets(
    thrower: &Thrower,
    kind: GoalKind,
    options: &EvaluateOptions,
    stop: &AtomicBool,
) -> Result<Evaluation> {
    super::evaluate::check_goal_count(options.goals)?;
    let height = match kind {
        GoalKind::AtHeight(z) => z,
        GoalKind::Moving(_) => thrower.scenario.ground_z_m,
    };
    let region = thrower.region_at(height)?;
    let d_m = region.d_m;
    let mut rng = rand::rngs::StdRng::seed_from_u64(options.seed);
    let goals = region.sample(options.goals, &mut rng);
    let flight = thrower.flight();
    let targets: Vec<Target> = goals
        .iter()
        .map(|&[x, y]| match kind {
            GoalKind::AtHeight(z) => Target::Point([x, y, z]),
            GoalKind::Moving(speed) => {
                // Met at (x, y) by a throw that lands there (the direct model's answer): the
                // start is back along the velocity by that throw's time, so a throw that meets
                // the target exists.
                let angle = rng.random_range(0.0..std::f64::consts::TAU);
                let velocity = [speed * angle.cos(), speed * angle.sin()];
                let since = flight.release_time_s + flight_to(thrower, &options.solve, [x, y]);
                Target::Moving {
                    start_m: [x - velocity[0] * since, y - velocity[1] * since],
                    velocity_m_s: velocity,
                }
            }
        })
        .collect();
    let aims = aim_all(thrower, &targets, options, "evaluate", stop)?;
    let results: Vec<GoalResult> = aims
        .iter()
        .map(|aim| {
            let geometry = aim.geometry.as_ref().expect("a target off the ground");
            let open = geometry.open_loop.as_ref();
            // Judged where the goal was met: the point at the height, or where the moving
            // target was at the landing.
            let met = match kind {
                GoalKind::AtHeight(_) => aim.goal,
                GoalKind::Moving(_) => open.and_then(|r| r.target_at_arrival_m).unwrap_or(aim.goal),
            };
            GoalResult {
                goal: met,
                category: super::super::dataset::workspace::category(met, d_m),
                tau: aim.open_loop.tau,
                predicted: aim.solution.predicted,
                landing: open.map_or([f64::NAN; 3], |r| r.arrival_m),
                error_mm: open.map_or(f64::INFINITY, |r| r.miss_mm),
                solve_ms: aim.solution.solve_ms,
                refined_error_mm: aim.refined.as_ref().map(|r| 1e3 * r.miss_m),
                refined_throws: aim.refined.as_ref().map(|r| r.throws),
                evaluations: aim.solution.evaluations,
                inverse: None,
                correction_throws: None,
            }
        })
        .collect();
    Ok(Evaluation::of_goals(results, d_m, options.refine))
}

/// The flight time of the throw the direct model finds for the ground goal `goal`, through
/// the release model.
fn flight_to(thrower: &Thrower, solve: &super::goal::SolveOptions, goal: [f64; 2]) -> f64 {
    let options = AimOptions {
        solve: solve.clone(),
        warm_start: false,
        ..AimOptions::default()
    };
    match thrower
        .solver(&options)
        .and_then(|mut s| s.solve(goal, &[]))
    {
        Ok(solution) => thrower.predicted_flight_s(&solution.tau).unwrap_or(0.0),
        Err(_) => 0.0,
    }
}

/// The boxes of [`evaluate_boxes`]: square, of side `size_m`, walls `wall_height_m` high,
/// floors at `floor_z_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxOptions {
    pub boxes: usize,
    pub size_m: f64,
    pub wall_height_m: f64,
    pub floor_z_m: f64,
}

/// How the drops into random boxes went.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BoxEvaluation {
    pub boxes: usize,
    /// Throws that entered through the opening and landed on the floor (refined ones when
    /// refined).
    pub hits: usize,
    /// Why the others missed: reason -> count.
    pub misses: BTreeMap<String, usize>,
    pub open_loop_hits: usize,
    pub open_loop_misses: BTreeMap<String, usize>,
    pub box_size_m: f64,
    pub wall_height_m: f64,
    pub floor_z_m: f64,
    /// d of the region at the floor's height.
    pub d_m: f64,
    /// The final throws' clearance inside the walls (the smaller of the rim's and the
    /// floor's), in mm: smallest and median over the hits.
    pub clearance_mm_min: f64,
    pub clearance_mm_median: f64,
    /// The hit point's miss of the box's centre, by category (final throws).
    pub categories: BTreeMap<String, CategoryStats>,
    pub refine_throws_median: Option<f64>,
    pub solve_ms_median: f64,
    /// Every box and its final throw.
    #[serde(default)]
    pub throws: Vec<BoxThrow>,
}

/// One box of [`evaluate_boxes`] and how its final throw met it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BoxThrow {
    /// The floor's centre (x, y).
    pub centre: [f64; 2],
    pub category: char,
    /// The hit point's miss of the centre, in mm.
    pub miss_mm: f64,
    /// Inside the walls by (the smaller of the rim's and the floor's), in mm, when it came down
    /// as high as the rim.
    pub clearance_mm: Option<f64>,
    /// `None` for a hit, else why not.
    pub missed: Option<String>,
}

/// Why a throw did not land in its box, or `None` for a hit.
pub fn box_miss_reason(report: Option<&TargetReport>) -> Option<&'static str> {
    let Some(report) = report else {
        return Some("never as high as the rim");
    };
    let [rim, floor] = report.box_clearance_mm?;
    if rim <= 0.0 {
        Some("outside the opening")
    } else if floor <= 0.0 {
        Some("onto an inner wall")
    } else {
        None
    }
}

/// Drops into `boxes.boxes` random reachable boxes: centres drawn uniformly where throws come
/// down through both the floor's and the rim's height.
pub fn evaluate_boxes(
    thrower: &Thrower,
    boxes: &BoxOptions,
    options: &EvaluateOptions,
    stop: &AtomicBool,
) -> Result<BoxEvaluation> {
    super::evaluate::check_goal_count(boxes.boxes)?;
    if !(boxes.size_m > 0.0 && boxes.wall_height_m > 0.0) {
        return Err(Error::invalid("box size", "must be positive"));
    }
    let floor = thrower.region_at(boxes.floor_z_m)?;
    let rim = thrower.region_at(boxes.floor_z_m + boxes.wall_height_m)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(options.seed);
    let centres = reachable_in_both(&floor, &rim, boxes.boxes, &mut rng)?;
    let targets: Vec<Target> = centres
        .iter()
        .map(|&[x, y]| {
            Target::Box(OpenBox {
                floor_m: [x, y, boxes.floor_z_m],
                width_m: boxes.size_m,
                depth_m: boxes.size_m,
                wall_height_m: boxes.wall_height_m,
            })
        })
        .collect();
    let aims = aim_all(thrower, &targets, options, "evaluate boxes", stop)?;
    let count = |reports: &mut dyn Iterator<Item = Option<&TargetReport>>| {
        let mut hits = 0;
        let mut misses = BTreeMap::new();
        for report in reports {
            match box_miss_reason(report) {
                None => hits += 1,
                Some(why) => *misses.entry(why.to_string()).or_insert(0) += 1,
            }
        }
        (hits, misses)
    };
    // Each box's open-loop and final throws' meetings.
    let meetings = |last: bool| {
        aims.iter().map(move |a| {
            let g = a.geometry.as_ref().expect("a box");
            if last {
                g.last()
            } else {
                g.open_loop.as_ref()
            }
        })
    };
    let (open_loop_hits, open_loop_misses) = count(&mut meetings(false));
    let (hits, misses) = count(&mut meetings(true));
    let mut clearances: Vec<f64> = meetings(true)
        .flatten()
        .filter(|r| box_miss_reason(Some(r)).is_none())
        .filter_map(|r| r.box_clearance_mm.map(|[a, b]| a.min(b)))
        .collect();
    clearances.sort_by(f64::total_cmp);
    let errors: Vec<(char, f64)> = aims.iter().map(|a| (a.category, a.error_mm())).collect();
    let throws: Vec<f64> = aims
        .iter()
        .filter_map(|a| a.refined.as_ref().map(|r| r.throws as f64))
        .collect();
    let times: Vec<f64> = aims.iter().map(|a| a.solution.solve_ms).collect();
    let each = aims
        .iter()
        .zip(&centres)
        .zip(meetings(true))
        .map(|((a, &centre), report)| BoxThrow {
            centre,
            category: a.category,
            miss_mm: a.error_mm(),
            clearance_mm: report.and_then(|r| r.box_clearance_mm.map(|[a, b]| a.min(b))),
            missed: box_miss_reason(report).map(str::to_string),
        })
        .collect();
    Ok(BoxEvaluation {
        boxes: aims.len(),
        hits,
        misses,
        open_loop_hits,
        open_loop_misses,
        box_size_m: boxes.size_m,
        wall_height_m: boxes.wall_height_m,
        floor_z_m: boxes.floor_z_m,
        d_m: floor.d_m,
        clearance_mm_min: clearances.first().copied().unwrap_or(f64::NAN),
        clearance_mm_median: if clearances.is_empty() {
            f64::NAN
        } else {
            median(&clearances)
        },
        categories: category_stats(&errors, floor.d_m),
        refine_throws_median: (!throws.is_empty()).then(|| median(&throws)),
        solve_ms_median: median(&times),
        throws: each,
    })
}

/// The figures of a box evaluation into `dir`: `boxes.png`, the boxes' centres by category
/// with their throws' misses (Figure 7's drawing), and `box_clearance.png`, the histogram of
/// how far inside the walls the hits came down.
pub fn write_box_figures(evaluation: &BoxEvaluation, dir: &std::path::Path) -> Result<()> {
    let points: Vec<crate::plot::GoalPoint> = evaluation
        .throws
        .iter()
        .map(|t| crate::plot::GoalPoint {
            x: t.centre[0],
            y: t.centre[1],
            category: t.category,
            error_mm: t.miss_mm,
        })
        .collect();
    crate::plot::goals_figure(&dir.join("boxes.png"), &points, evaluation.d_m)?;
    let clearances: Vec<f64> = evaluation
        .throws
        .iter()
        .filter(|t| t.missed.is_none())
        .filter_map(|t| t.clearance_mm)
        .collect();
    if !clearances.is_empty() {
        crate::plot::histogram_figure(
            &dir.join("box_clearance.png"),
            &format!(
                "{} boxes of {} m with {} m walls: clearance inside the walls of the {} hits",
                evaluation.boxes,
                evaluation.box_size_m,
                evaluation.wall_height_m,
                clearances.len()
            ),
            "clearance (mm)",
            &clearances,
            40,
        )?;
    }
    Ok(())
}

/// `count` points drawn uniformly over `a` that `b` contains too.
fn reachable_in_both(
    a: &ReachableRegion,
    b: &ReachableRegion,
    count: usize,
    rng: &mut impl Rng,
) -> Result<Vec<[f64; 2]>> {
    let mut points = Vec::with_capacity(count);
    while points.len() < count {
        let drawn = a.sample(count - points.len(), rng);
        let before = points.len();
        points.extend(drawn.into_iter().filter(|&p| b.contains(p)));
        if points.len() == before && before == 0 {
            return Err(Error::invalid(
                "box",
                "no point is reachable at both the floor's and the rim's height",
            ));
        }
    }
    Ok(points)
}
