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
use super::target::TargetSolver;
use crate::actuation::{Actuation, Tau};
use crate::dataset::workspace::{category, ReachableRegion};
use crate::model::{InverseModel, Model, Predictor, ReleaseModel, RELEASE};
use crate::scenario::Scenario;
use crate::target::{Flight, Target, TargetReport, Wall};
use crate::throw::{Arm, SimulatedArm, ThrowOutcome};
use crate::{Error, Result};
use serde::Serialize;
use std::sync::{Arc, Mutex};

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
    /// Targets off the ground: the clearance the search keeps from box walls and wall tops.
    pub margin_m: f64,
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
            margin_m: super::target::DEFAULT_MARGIN_M,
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
    /// For a target off the ground plane (or with walls): how the throws met it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geometry: Option<Geometry>,
    /// With an identified arm: the model's solution corrected on its simulator before the
    /// open-loop throw ([`Thrower::identified`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corrected: Option<Correction>,
}

/// How the model's solution was corrected on the identified arm's simulator before it was
/// thrown (no throw of the arm itself).
#[derive(Debug, Clone, Serialize)]
pub struct Correction {
    /// The model's solution, before the correction.
    pub model_tau: Tau,
    /// Simulated throws of the identified arm it took (the first, of the model's solution,
    /// included).
    pub simulated_throws: usize,
    /// The corrected throw's miss on the identified arm, in mm.
    pub identified_miss_mm: f64,
}

/// How the throws of an [`Aim`] met a target that is not a bare ground point.
#[derive(Debug, Clone, Serialize)]
pub struct Geometry {
    pub target: Target,
    pub walls: Vec<Wall>,
    /// The open-loop throw's meeting with the target.
    pub open_loop: Option<TargetReport>,
    /// The refined throw's, when refined.
    pub refined: Option<TargetReport>,
}

impl Geometry {
    /// The final throw's meeting (refined when refined).
    pub fn last(&self) -> Option<&TargetReport> {
        self.refined.as_ref().or(self.open_loop.as_ref())
    }
}

impl Aim {
    /// Records the correction of the solution on the identified arm (the open-loop throw is
    /// of `corrected.tau`).
    fn set_corrected(&mut self, corrected: Refinement) {
        self.open_loop.tau = corrected.tau;
        self.corrected = Some(Correction {
            model_tau: self.solution.tau,
            simulated_throws: 1 + corrected.throws,
            identified_miss_mm: 1e3 * corrected.miss_m,
        });
    }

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
    /// The release model, for targets off the ground plane ([`Thrower::with_release`]).
    release: Option<(ReleaseModel, Predictor<RELEASE>)>,
    /// The release model's predicted release states over its grid, found once: the regions
    /// at every height come from them.
    grid_states: std::sync::OnceLock<Vec<[f64; RELEASE]>>,
    /// Regions at heights found so far (z's bits, the region), the ground's from the start.
    regions: Mutex<Vec<(u64, Arc<ReachableRegion>)>>,
    /// The arm as identified from observed throws (`elastoss identify`): each solution of the
    /// model is corrected on this arm's simulator (refined there, within the refinement's
    /// tolerance) before it is thrown, so that the throw is the identified arm's answer, not
    /// the model's arm's. `None`: the model's solution is thrown as it is.
    pub identified: Option<Scenario>,
    /// The arm the throws of [`Thrower::aim`] and the evaluations are made on when it is not
    /// the model's (a scenario standing in for hardware): the solver never reads it, only the
    /// landings it produces are seen.
    pub real_arm: Option<Scenario>,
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
        let ground = (height_key(scenario.ground_z_m), Arc::new(region.clone()));
        Ok(Thrower {
            predictor: Predictor::new(&model),
            scenario,
            model,
            inverse,
            region,
            release: None,
            grid_states: std::sync::OnceLock::new(),
            regions: Mutex::new(vec![ground]),
            identified: None,
            real_arm: None,
        })
    }

    /// The thrower with a release model: it then aims at any [`Target`] too.
    pub fn with_release(mut self, release: ReleaseModel) -> Thrower {
        let predictor = release.predictor();
        self.release = Some((release, predictor));
        self.grid_states = std::sync::OnceLock::new();
        self
    }

    /// The arm thrown on: the real arm when there is one, else the model's.
    pub fn thrown_arm(&self) -> &Scenario {
        self.real_arm.as_ref().unwrap_or(&self.scenario)
    }

    /// With an identified arm, `tau` (the solution for `goal` of `solver`, on the model)
    /// corrected on that arm's simulator: refined there until its miss is within the
    /// refinement's tolerance of d or its throws are spent ([`refine`]).
    fn correct(
        &self,
        solver: &mut dyn super::goal::Aiming,
        goal: [f64; 2],
        tau: Tau,
        options: &AimOptions,
        d_m: f64,
    ) -> Result<Option<Refinement>> {
        let Some(identified) = &self.identified else {
            return Ok(None);
        };
        let mut arm = SimulatedArm::new(identified);
        let outcome = arm.throw(&Actuation::mirrored(tau))?;
        let corrected = refine(
            &mut arm,
            solver,
            goal,
            tau,
            &outcome,
            options.refine_tolerance_of_d * d_m,
            options.refine_max_throws,
        )?;
        Ok(Some(corrected))
    }

    /// The release model, if it has one.
    pub fn release(&self) -> Option<&ReleaseModel> {
        self.release.as_ref().map(|(m, _)| m)
    }

    /// The release model's predicted states over its grid (found on first use), when it has
    /// a release model that records its grid.
    fn release_grid_states(&self) -> Option<&[[f64; RELEASE]]> {
        let (release, _) = self.release.as_ref()?;
        release.levels.as_ref()?;
        Some(self.grid_states.get_or_init(|| release.grid_states()))
    }

    /// The flight's world of the scenario: gravity, ground, the release time.
    pub fn flight(&self) -> Flight {
        let s = &self.scenario;
        Flight {
            gravity_m_s2: s.gravity_m_s2,
            ground_z_m: s.ground_z_m,
            release_time_s: s.release_step() as f64 * s.time_step_s,
        }
    }

    /// Takes `region` as the region where throws come down through `z_m` (e.g. found from
    /// a dataset's release states) instead of the release model's.
    pub fn remember_region_at(&self, z_m: f64, region: ReachableRegion) {
        let mut regions = self.regions.lock().unwrap_or_else(|e| e.into_inner());
        regions.retain(|(z, _)| *z != height_key(z_m));
        regions.push((height_key(z_m), Arc::new(region)));
    }

    /// The region where throws come down through the height `z_m`: the ground's is the
    /// thrower's region; others come from the release model over its grid (found once per
    /// height). Refuses a height no throw comes down through, saying how high they go.
    pub fn region_at(&self, z_m: f64) -> Result<Arc<ReachableRegion>> {
        if let Some((_, r)) = self
            .regions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .iter()
            .find(|(z, _)| *z == height_key(z_m))
        {
            return Ok(r.clone());
        }
        let (release, _) = self.release.as_ref().ok_or_else(no_release_model)?;
        let gravity = self.scenario.gravity_m_s2;
        let region = Arc::new(match self.release_grid_states() {
            Some(states) => crate::model::region_of_states(states, gravity, z_m)?,
            // Refused with the reason (no grid levels).
            None => release.region_at(gravity, z_m)?,
        });
        self.regions
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((height_key(z_m), region.clone()));
        Ok(region)
    }

    /// A solver for `target` with `walls` on the release model, warm-started (when asked and
    /// there is an inverse) from the inverse's answer for the target's goal.
    pub fn target_solver(
        &self,
        target: &Target,
        walls: &[Wall],
        options: &AimOptions,
    ) -> Result<TargetSolver<'_>> {
        let (_, predictor) = self.release.as_ref().ok_or_else(no_release_model)?;
        let mut solver = TargetSolver::new(
            predictor,
            *target,
            walls.to_vec(),
            self.flight(),
            self.scenario.actuation.tau_bound,
            &options.solve,
        )?;
        solver.aimed.margin_m = options.margin_m;
        if let (Some(inverse), true) = (&self.inverse, options.warm_start) {
            solver.starts = vec![inverse.predict(self.meeting_estimate(target))];
            solver.warm_started = true;
        }
        Ok(solver)
    }

    /// The release model's flight time of `tau`'s throw from the release to the ground, if it
    /// has a release model and the flight is finite.
    pub fn predicted_flight_s(&self, tau: &Tau) -> Option<f64> {
        let (_, release) = self.release.as_ref()?;
        let flight = self.flight();
        let (_, t) = crate::throw::landing_point(
            &crate::model::release_state(&release.predict_tau(tau)),
            flight.gravity_m_s2,
            flight.ground_z_m,
        );
        t.is_finite().then_some(t)
    }

    /// Where the throw will meet `target` on the ground, roughly: its goal, or for a moving
    /// target where it will be after the inverse's throw there (two fixed-point rounds of the
    /// flight time through the release model), so that the search starts near the meeting.
    fn meeting_estimate(&self, target: &Target) -> [f64; 2] {
        let (Target::Moving { .. }, Some(inverse)) = (target, &self.inverse) else {
            return target.goal();
        };
        let mut meeting = target.goal();
        for _ in 0..2 {
            let Some(t) = self.predicted_flight_s(&inverse.predict(meeting)) else {
                break;
            };
            meeting = target
                .moving_at(self.flight().release_time_s + t)
                .expect("a moving target");
        }
        meeting
    }

    /// Aims at any target with `walls` standing and throws on `arm`: a ground point without
    /// walls goes through [`Thrower::aim_on`] (the direct model, the paper's way); anything
    /// else through the release model and the exact flight ([`TargetSolver`]). The target is
    /// refused, with the reason, when it is out of reach: too high, outside the workspace at
    /// its height, behind a wall, or too fast.
    pub fn aim_target(
        &self,
        target: &Target,
        walls: &[Wall],
        options: &AimOptions,
        arm: &mut dyn Arm,
    ) -> Result<Aim> {
        self.aim_target_on(target, walls, options, arm, &mut |_, _| {})
    }

    /// [`Thrower::aim_target`], with `on_solved` seeing the goal aimed at and the solution
    /// before the first throw (as in [`Thrower::aim_on`]).
    pub fn aim_target_on(
        &self,
        target: &Target,
        walls: &[Wall],
        options: &AimOptions,
        arm: &mut dyn Arm,
        on_solved: &mut dyn FnMut([f64; 2], &Solution),
    ) -> Result<Aim> {
        if let (Target::Ground(p), []) = (target, walls) {
            return self.aim_on(*p, options, arm, on_solved);
        }
        let (mut solver, solution, d_m) = self.plan_target(target, walls, options, true)?;
        let corrected = self.correct(&mut solver, target.goal(), solution.tau, options, d_m)?;
        let tau = corrected.as_ref().map_or(solution.tau, |c| c.tau);
        on_solved(
            target.goal(),
            &Solution {
                tau,
                ..solution.clone()
            },
        );
        let outcome = arm.throw(&Actuation::mirrored(tau))?;
        let mut aim = self.open_loop_target(&solver, solution, outcome, d_m);
        if let Some(c) = corrected {
            aim.set_corrected(c);
        }
        if options.refine {
            let refined = refine(
                arm,
                &mut solver,
                aim.goal,
                aim.open_loop.tau,
                &outcome,
                options.refine_tolerance_of_d * d_m,
                options.refine_max_throws,
            )?;
            self.set_refined(&mut aim, refined);
        }
        Ok(aim)
    }

    /// Steps 1-3 of [`Thrower::aim_target`] for a target off the ground: its reachability
    /// checked, its solver made and the model's solution found (checked against the
    /// constraints when `check`), nothing thrown yet; with d of the region at its height.
    pub fn plan_target(
        &self,
        target: &Target,
        walls: &[Wall],
        options: &AimOptions,
        check: bool,
    ) -> Result<(TargetSolver<'_>, Solution, f64)> {
        let height = target.height_m(self.scenario.ground_z_m);
        let region = self.reachable_at(target, height, check)?;
        let mut solver = self.target_solver(target, walls, options)?;
        let solution = solver.solve(target.goal(), &[])?;
        if check {
            self.check_solution(target, &solver, &solution, &region)?;
        }
        Ok((solver, solution, region.d_m))
    }

    /// Step 4 of [`Thrower::aim_target`]: the aim of a planned target from its open-loop
    /// throw, not refined.
    pub fn open_loop_target(
        &self,
        solver: &TargetSolver<'_>,
        solution: Solution,
        outcome: ThrowOutcome,
        d_m: f64,
    ) -> Aim {
        let aimed = &solver.aimed;
        let (target, goal) = (aimed.target, aimed.target.goal());
        let (hit, _) = super::goal::Aiming::hit_point(solver, &outcome);
        let open_loop = Thrown {
            tau: solution.tau,
            outcome,
            error_mm: 1e3 * (hit[0] - goal[0]).hypot(hit[1] - goal[1]),
        };
        Aim {
            target: goal,
            goal,
            moved_m: None,
            category: category(goal, d_m),
            d_m,
            warm_started: solver.warm_started,
            inverse_alone: None,
            solution,
            open_loop,
            refined: None,
            geometry: Some(Geometry {
                target,
                walls: aimed.walls.clone(),
                open_loop: TargetReport::of(&target, &aimed.walls, &outcome, &aimed.flight),
                refined: None,
            }),
            corrected: None,
        }
    }

    /// Step 5: the refinement of an aim, with its meeting when the target is off the ground.
    pub fn set_refined(&self, aim: &mut Aim, refined: Refinement) {
        if let Some(g) = aim.geometry.as_mut() {
            g.refined = TargetReport::of(&g.target, &g.walls, &refined.outcome, &self.flight());
        }
        aim.refined = Some(refined);
    }

    /// The region a target's goal must lie in (at its height; a box's at its floor and rim),
    /// or why it is out of reach.
    fn reachable_at(
        &self,
        target: &Target,
        height: f64,
        check: bool,
    ) -> Result<Arc<ReachableRegion>> {
        let too_high = |e: Error| match &self.release {
            Some((release, _)) => {
                let gravity = self.scenario.gravity_m_s2;
                let apex = match self.release_grid_states() {
                    Some(states) => crate::model::highest_apex_of_states(states, gravity),
                    None => release.highest_apex_m(gravity),
                };
                Error::invalid(
                    "target",
                    format!("too high: no throw comes down through z = {height} m (the highest any throw of the grid reaches is {apex:.3} m)"),
                )
            }
            None => e,
        };
        let region = self.region_at(height).map_err(too_high)?;
        let goal = target.goal();
        let mut heights = vec![(height, region.clone())];
        if let Target::Box(b) = target {
            let rim = self.region_at(b.rim_z_m()).map_err(too_high)?;
            heights.push((b.rim_z_m(), rim));
        }
        if check && !matches!(target, Target::Moving { .. }) {
            for (z, r) in &heights {
                if !r.contains(goal) {
                    let (nearest, distance) = r.nearest_reachable(goal);
                    return Err(Error::invalid(
                        "target",
                        format!(
                            "({}, {}) is outside the reachable workspace at z = {z} m; the nearest reachable point there is ({:.3}, {:.3}), {:.3} m away",
                            goal[0], goal[1], nearest[0], nearest[1], distance
                        ),
                    ));
                }
            }
        }
        Ok(region)
    }

    /// Refuses a solution that cannot meet the target: one that breaks a constraint (behind
    /// a wall, cannot drop into the box) or, for a moving target, cannot catch it.
    fn check_solution(
        &self,
        target: &Target,
        solver: &TargetSolver<'_>,
        solution: &Solution,
        region: &ReachableRegion,
    ) -> Result<()> {
        let Some(meeting) = solver.aimed.predicted_meeting(&solution.tau) else {
            return Err(Error::invalid(
                "target",
                "out of reach: no throw the model knows comes down through its height",
            ));
        };
        for (k, c) in meeting.wall_clearance.iter().enumerate() {
            if let Some(c) = c.filter(|c| c.value < 0.0) {
                return Err(Error::invalid(
                    "wall",
                    format!(
                        "behind a wall: the best throw the model finds passes {:.0} mm below the top of wall {} ({:?} to {:?})",
                        -1e3 * c.value,
                        k + 1,
                        solver.aimed.walls[k].from,
                        solver.aimed.walls[k].to
                    ),
                ));
            }
        }
        if let Some([rim, floor]) = meeting.box_clearance {
            if rim.value < 0.0 || floor.value < 0.0 {
                return Err(Error::invalid(
                    "box",
                    format!(
                        "out of reach: the best throw the model finds comes down {:.0} mm outside the opening (the box is too small or too far for the arm's steepest throws there)",
                        -1e3 * rim.value.min(floor.value)
                    ),
                ));
            }
        }
        // A goal the model cannot bring the hit point onto within a percent of d.
        if solution.predicted_miss_m > 0.01 * region.d_m {
            let [.., t] = meeting.arrival.map(|d| d.value);
            let since = t + solver.aimed.flight.release_time_s;
            let why = match target.moving_at(since) {
                Some(at) => {
                    format!(
                        "too fast: it would be at ({:.3}, {:.3}) when the object lands {:.3} s after the start, and no throw meets it there (the model's best misses by {:.0} mm)",
                        at[0], at[1], since, 1e3 * solution.predicted_miss_m
                    )
                }
                None => {
                    // A wall between the release and the goal that the throw stays short of.
                    let [x0, y0, ..] = solver.aimed.predicted_release(&solution.tau);
                    let blocking = solver
                        .aimed
                        .walls
                        .iter()
                        .position(|w| w.separates([x0, y0], target.goal()));
                    match blocking {
                        Some(k) => {
                            return Err(Error::invalid(
                                "wall",
                                format!(
                                    "behind a wall: no throw the model knows clears wall {} ({} m high) and comes down on the goal; the best misses by {:.0} mm",
                                    k + 1,
                                    solver.aimed.walls[k].height_m,
                                    1e3 * solution.predicted_miss_m
                                ),
                            ))
                        }
                        None => format!(
                            "out of reach: the model's best throw misses by {:.0} mm",
                            1e3 * solution.predicted_miss_m
                        ),
                    }
                }
            };
            return Err(Error::invalid("target", why));
        }
        Ok(())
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

    /// Aims at `target` and throws in the simulator of the arm thrown on
    /// ([`Thrower::thrown_arm`]).
    pub fn aim(&self, target: [f64; 2], options: &AimOptions) -> Result<Aim> {
        let mut arm = SimulatedArm::new(self.thrown_arm());
        self.aim_on(target, options, &mut arm, &mut |_, _| {})
    }

    /// Aims at `target` and throws on `arm`; `on_solved` sees the goal aimed at and the
    /// solution before the first throw (the workbench shows them at once), its tau the one
    /// thrown (corrected on the identified arm when the thrower has one). The inverse's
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
        on_solved(
            planned.goal,
            &Solution {
                tau: planned.tau(),
                ..planned.solution.clone()
            },
        );
        let open_loop = arm.throw(&Actuation::mirrored(planned.tau()))?;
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
        let corrected = self.correct(&mut solver, goal, solution.tau, options, self.region.d_m)?;
        Ok(Planned {
            target,
            goal,
            moved_m,
            warm_started,
            inverse_alone,
            solver,
            solution,
            corrected,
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
            corrected,
        } = planned;
        let inverse_alone = match (inverse_answer, inverse_alone) {
            (Some((tau, inverse_ms)), Some(thrown)) => {
                Some(InverseThrow::of(tau, inverse_ms, &thrown, goal))
            }
            (None, None) => None,
            _ => panic!("the inverse's answer alone is thrown exactly when planned"),
        };
        let open_loop = Thrown {
            // The corrected tau when corrected (`Aim::set_corrected`).
            tau: solution.tau,
            outcome,
            error_mm: 1e3 * miss_m(&outcome, goal),
        };
        let d_m = self.region.d_m;
        let mut aim = Aim {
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
            geometry: None,
            corrected: None,
        };
        if let Some(c) = corrected {
            aim.set_corrected(c);
        }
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
    /// The solution corrected on the identified arm, when the thrower has one.
    corrected: Option<Refinement>,
}

impl Planned<'_> {
    /// The actuation to throw: the corrected solution, or the model's.
    pub fn tau(&self) -> Tau {
        self.corrected.as_ref().map_or(self.solution.tau, |c| c.tau)
    }
}

/// The key of a height in the thrower's regions: its bits, -0 counted as 0.
fn height_key(z_m: f64) -> u64 {
    (z_m + 0.0).to_bits()
}

/// The error of a target off the ground without a release model.
fn no_release_model() -> Error {
    Error::invalid(
        "release model",
        "none: targets off the ground plane, boxes, walls and moving targets need one (`elastoss train --release`, saved as release.json beside the model)",
    )
}

/// Why a target is refused: "(x, y) is outside the reachable workspace; the nearest reachable
/// point is ..." (the error is about the field `target`).
pub fn unreachable_reason(target: [f64; 2], nearest: [f64; 2], distance_m: f64) -> String {
    format!(
        "({}, {}) is outside the reachable workspace; the nearest reachable point is ({:.3}, {:.3}), {:.3} m away",
        target[0], target[1], nearest[0], nearest[1], distance_m
    )
}
