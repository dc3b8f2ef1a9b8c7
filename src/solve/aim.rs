//! The goal pipeline: from a target on the ground to the throw that lands on it. One call,
//! [`Thrower::aim`], used by every command, the workbench, the videos and the evaluation:
//!
//! 1. the target is checked against the reachable workspace; outside it, the pipeline either
//!    refuses (naming the nearest reachable point) or aims at that point ([`Outside`]);
//! 2. optionally the amortised inverse's answer is thrown alone (for comparison);
//! 3. Basin-Hopping on the direct model finds tau, started from the inverse's answer
//!    (`warm_start`) or the centre of the box;
//! 4. the arm throws it (open loop);
//! 5. optionally the refinement corrects tau from the arm's own landings.
//!
//! The arm is an [`Arm`]: the scenario's simulator unless the caller passes another one, so
//! the same pipeline streams frames to the workbench or throws on an observed arm. Steps 1-3
//! and 4-5 are also callable apart ([`Thrower::plan`], [`Thrower::finish`]), for a caller that
//! makes the throws of many goals together (the evaluation, in batches).

use super::goal::{
    inverse_answer, miss_m, refine, GoalSolver, InverseThrow, Refinement, Solution, SolveOptions,
    REFINE_MAX_THROWS, REFINE_TOLERANCE_OF_D,
};
use crate::actuation::{Actuation, Tau};
use crate::dataset::workspace::{category, ReachableRegion};
use crate::model::{InverseModel, Model, Predictor};
use crate::scenario::Scenario;
use crate::throw::{Arm, SimulatedArm, ThrowOutcome};
use crate::{Error, Result};
use serde::Serialize;

/// What to do with a target outside the reachable workspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outside {
    /// Refuse it, naming the nearest reachable point.
    #[default]
    Refuse,
    /// Aim at the nearest reachable point instead.
    ThrowNearest,
}

/// How a goal is aimed at.
#[derive(Debug, Clone)]
pub struct AimOptions {
    /// The Basin-Hopping search.
    pub solve: SolveOptions,
    /// Start the search from the amortised inverse's answer, when the thrower has an inverse.
    pub warm_start: bool,
    /// Correct the throw from the arm's own landings after the open-loop throw.
    pub refine: bool,
    /// The refinement stops below this miss, as a fraction of d.
    pub refine_tolerance_of_d: f64,
    /// The refinement throws at most this many times.
    pub refine_max_throws: usize,
    pub outside: Outside,
    /// Also throw the inverse's answer alone (needs an inverse), to compare.
    pub throw_inverse_alone: bool,
}

impl Default for AimOptions {
    /// Warm start when there is an inverse, no refinement, refuse unreachable targets.
    fn default() -> Self {
        AimOptions {
            solve: SolveOptions::default(),
            warm_start: true,
            refine: false,
            refine_tolerance_of_d: REFINE_TOLERANCE_OF_D,
            refine_max_throws: REFINE_MAX_THROWS,
            outside: Outside::Refuse,
            throw_inverse_alone: false,
        }
    }
}

/// Where a target stands with respect to the reachable workspace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Reachability {
    Inside,
    /// Outside; the nearest reachable point and its distance.
    Outside {
        nearest: [f64; 2],
        distance_m: f64,
    },
}

/// One throw the arm made.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Thrown {
    pub tau: Tau,
    pub outcome: ThrowOutcome,
    /// Landing minus goal on the ground plane, in mm.
    pub error_mm: f64,
}

/// What aiming at a target did, and why.
#[derive(Debug, Clone, Serialize)]
pub struct Aim {
    /// What was asked for.
    pub target: [f64; 2],
    /// What was aimed at: the target, or the nearest reachable point.
    pub goal: [f64; 2],
    /// How far the goal was moved from the target (only when it was outside).
    pub moved_m: Option<f64>,
    /// A, B or C by distance from the base (see [`category`]).
    pub category: char,
    /// d of the workspace the goal lies in (the refinement tolerance is relative to it).
    pub d_m: f64,
    /// Whether the search started from the inverse's answer.
    pub warm_started: bool,
    /// The inverse's answer thrown alone, when asked for.
    pub inverse_alone: Option<InverseThrow>,
    pub solution: Solution,
    /// The open-loop throw of the solution.
    pub open_loop: Thrown,
    /// The refinement, when asked for.
    pub refined: Option<Refinement>,
}

impl Aim {
    /// The actuation finally thrown (refined when refined).
    pub fn tau(&self) -> Tau {
        self.refined.as_ref().map_or(self.open_loop.tau, |r| r.tau)
    }

    /// Where the final throw landed.
    pub fn landing(&self) -> [f64; 3] {
        self.refined
            .as_ref()
            .map_or(self.open_loop.outcome.landing_point_m, |r| r.landing)
    }

    /// The final throw's miss, in mm.
    pub fn error_mm(&self) -> f64 {
        self.refined
            .as_ref()
            .map_or(self.open_loop.error_mm, |r| 1e3 * r.miss_m)
    }

    /// The final miss in percent of d.
    pub fn error_percent_of_d(&self) -> f64 {
        100.0 * self.error_mm() / (1e3 * self.d_m)
    }

    /// Lines for a log: where it aimed, how the solver found tau, what the refinement did.
    pub fn notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        if let Some(moved) = self.moved_m {
            notes.push(format!(
                "target ({:.3}, {:.3}) m is outside the reachable workspace: aimed at the nearest reachable point ({:.3}, {:.3}) m, {:.3} m away",
                self.target[0], self.target[1], self.goal[0], self.goal[1], moved
            ));
        }
        let s = &self.solution;
        notes.push(format!(
            "solver: Basin-Hopping on the model ({}), {:.3} ms, {} local minimisations, predicted landing ({:.4}, {:.4}) m, predicted miss {:.2e} m",
            if self.warm_started {
                "warm-started by the amortised inverse"
            } else {
                "cold start"
            },
            s.solve_ms,
            s.local_minimizations,
            s.predicted[0],
            s.predicted[1],
            s.predicted_miss_m
        ));
        notes.push(format!(
            "open loop: error {:.3} mm",
            self.open_loop.error_mm
        ));
        if let Some(r) = &self.refined {
            notes.push(format!(
                "refined on the arm: {} throws, error {:.4} mm",
                r.throws,
                1e3 * r.miss_m
            ));
        }
        notes
    }
}

/// What aims at goals on one arm: the scenario, its direct model, optionally its amortised
/// inverse, and the reachable workspace the model was trained on.
pub struct Thrower {
    pub scenario: Scenario,
    pub model: Model,
    predictor: Predictor,
    pub inverse: Option<InverseModel>,
    pub region: ReachableRegion,
}

impl Thrower {
    /// A thrower; `region` `None` takes the workspace the model file records.
    pub fn new(
        scenario: Scenario,
        model: Model,
        inverse: Option<InverseModel>,
        region: Option<ReachableRegion>,
    ) -> Result<Thrower> {
        let region = match region.or_else(|| model.workspace.clone()) {
            Some(region) => region,
            None => {
                return Err(Error::invalid(
                    "model",
                    "records no reachable workspace (give the dataset it was trained on)",
                ))
            }
        };
        Ok(Thrower {
            predictor: Predictor::new(&model),
            scenario,
            model,
            inverse,
            region,
        })
    }

    /// The direct model's fast evaluator.
    pub fn predictor(&self) -> &Predictor {
        &self.predictor
    }

    /// Whether `target` is reachable, and if not the nearest point that is.
    pub fn reachability(&self, target: [f64; 2]) -> Reachability {
        if self.region.contains(target) {
            return Reachability::Inside;
        }
        let (nearest, distance_m) = self.region.nearest_reachable(target);
        Reachability::Outside {
            nearest,
            distance_m,
        }
    }

    /// A solver on the model with the options' search settings, warm-started when asked and
    /// the thrower has an inverse.
    pub fn solver(&self, options: &AimOptions) -> Result<GoalSolver<'_>> {
        let solver = GoalSolver::new(
            &self.predictor,
            self.scenario.actuation.tau_bound,
            &options.solve,
        )?;
        Ok(match (&self.inverse, options.warm_start) {
            (Some(inverse), true) => solver.with_inverse(inverse),
            _ => solver,
        })
    }

    /// Aims at `target` and throws in the scenario's simulator.
    pub fn aim(&self, target: [f64; 2], options: &AimOptions) -> Result<Aim> {
        let mut arm = SimulatedArm::new(&self.scenario);
        self.aim_on(target, options, &mut arm, &mut |_, _| {})
    }

    /// Aims at `target` and throws on `arm`; `on_solved` sees the goal aimed at and the
    /// solution before the first throw (the workbench shows them at once). The inverse's
    /// answer alone (when asked for) is thrown in the scenario's simulator.
    pub fn aim_on(
        &self,
        target: [f64; 2],
        options: &AimOptions,
        arm: &mut dyn Arm,
        on_solved: &mut dyn FnMut([f64; 2], &Solution),
    ) -> Result<Aim> {
        let planned = self.plan(target, options)?;
        let inverse_alone = match planned.inverse_alone {
            Some((tau, _)) => {
                Some(SimulatedArm::new(&self.scenario).throw(&Actuation::mirrored(tau))?)
            }
            None => None,
        };
        on_solved(planned.goal, &planned.solution);
        let open_loop = arm.throw(&Actuation::mirrored(planned.solution.tau))?;
        self.finish(planned, inverse_alone, open_loop, options, arm)
    }

    /// Steps 1-3 of [`Thrower::aim_on`]: the goal checked, the inverse's answer found (when
    /// asked to throw it alone) and the goal solved on the model; nothing thrown yet.
    pub fn plan(&self, target: [f64; 2], options: &AimOptions) -> Result<Planned<'_>> {
        let (goal, moved_m) = match (self.reachability(target), options.outside) {
            (Reachability::Inside, _) => (target, None),
            (
                Reachability::Outside {
                    nearest,
                    distance_m,
                },
                Outside::ThrowNearest,
            ) => (nearest, Some(distance_m)),
            (
                Reachability::Outside {
                    nearest,
                    distance_m,
                },
                Outside::Refuse,
            ) => {
                return Err(Error::invalid(
                    "target",
                    unreachable_reason(target, nearest, distance_m),
                ))
            }
        };
        let inverse_alone = match (&self.inverse, options.throw_inverse_alone) {
            (Some(inverse), true) => Some(inverse_answer(inverse, goal)),
            (None, true) => {
                return Err(Error::invalid(
                    "inverse",
                    "none given: the inverse alone cannot be thrown",
                ))
            }
            _ => None,
        };
        let mut solver = self.solver(options)?;
        let warm_started = options.warm_start && self.inverse.is_some();
        let solution = solver.solve(goal, &[])?;
        Ok(Planned {
            target,
            goal,
            moved_m,
            warm_started,
            inverse_alone,
            solver,
            solution,
        })
    }

    /// Steps 4-5 of [`Thrower::aim_on`], given the throws of a [`Planned`] goal: the inverse's
    /// answer alone (`Some` exactly when the plan has one) and the solution's open-loop throw,
    /// then the refinement on `arm` when asked for.
    pub fn finish(
        &self,
        planned: Planned<'_>,
        inverse_alone: Option<ThrowOutcome>,
        outcome: ThrowOutcome,
        options: &AimOptions,
        arm: &mut dyn Arm,
    ) -> Result<Aim> {
        let (mut aim, mut solver) = self.open_loop(planned, inverse_alone, outcome);
        if options.refine {
            let open = aim.open_loop;
            aim.refined = Some(refine(
                arm,
                &mut solver,
                aim.goal,
                open.tau,
                &open.outcome,
                options.refine_tolerance_of_d * aim.d_m,
                options.refine_max_throws,
            )?);
        }
        Ok(aim)
    }

    /// Step 4 of [`Thrower::aim_on`] alone: the aim at a [`Planned`] goal from its throws (as
    /// [`Thrower::finish`]), not refined, and the goal's solver, with which a refinement
    /// continues (for a caller that refines many goals together).
    pub fn open_loop<'a>(
        &'a self,
        planned: Planned<'a>,
        inverse_alone: Option<ThrowOutcome>,
        outcome: ThrowOutcome,
    ) -> (Aim, GoalSolver<'a>) {
        let Planned {
            target,
            goal,
            moved_m,
            warm_started,
            inverse_alone: inverse_answer,
            solver,
            solution,
        } = planned;
        let inverse_alone = match (inverse_answer, inverse_alone) {
            (Some((tau, inverse_ms)), Some(thrown)) => {
                Some(InverseThrow::of(tau, inverse_ms, &thrown, goal))
            }
            (None, None) => None,
            _ => panic!("the inverse's answer alone is thrown exactly when planned"),
        };
        let open_loop = Thrown {
            tau: solution.tau,
            outcome,
            error_mm: 1e3 * miss_m(&outcome, goal),
        };
        let d_m = self.region.d_m;
        let aim = Aim {
            target,
            goal,
            moved_m,
            category: category(goal, d_m),
            d_m,
            warm_started,
            inverse_alone,
            solution,
            open_loop,
            refined: None,
        };
        (aim, solver)
    }
}

/// A goal solved on the model, not thrown yet ([`Thrower::plan`]).
pub struct Planned<'a> {
    target: [f64; 2],
    /// What is aimed at: the target, or the nearest reachable point.
    pub goal: [f64; 2],
    moved_m: Option<f64>,
    warm_started: bool,
    /// The inverse's answer and the time it took, to be thrown alone.
    pub inverse_alone: Option<(Tau, f64)>,
    solver: GoalSolver<'a>,
    pub solution: Solution,
}

/// Why a target is refused: "(x, y) is outside the reachable workspace; the nearest reachable
/// point is ..." (the error is about the field `target`).
pub fn unreachable_reason(target: [f64; 2], nearest: [f64; 2], distance_m: f64) -> String {
    format!(
        "({}, {}) is outside the reachable workspace; the nearest reachable point is ({:.3}, {:.3}), {:.3} m away",
        target[0], target[1], nearest[0], nearest[1], distance_m
    )
}
