//! Throwing at a goal: Basin-Hopping on the direct model, then the simulated throw, and
//! optionally a refinement on the simulator itself.
//!
//! The search runs over the forward set tau in [-bound, bound]^6 (tau_ru = -tau) and
//! minimises f = 1/2 ||x_hat(tau) - x_goal||^2 over the ground plane (x, y): the paper's miss
//! ||x_goal - x_hat||, squared so it is smooth where the miss is zero.
//!
//! Refinement (`--refine`) corrects tau from the simulator's own landing error: Gauss-Newton
//! steps delta = J^T (J J^T)^-1 (x_goal - x(tau)) with J the 2x6 ground-plane Jacobian, first
//! the network's and then updated from each step by Broyden's rule, so the model's error is
//! removed by the true throws.

use super::{
    distance_from_half_squared, half_squared_from_distance, BasinHopping, BasinHoppingOptions,
    Bounds, HalfSquaredNorm, LbfgsbOptions, Residuals,
};
use crate::actuation::{Actuation, Tau};
use crate::model::{InverseModel, Predictor};
use crate::throw::{Arm, ThrowOutcome};
use crate::Result;
use serde::Serialize;
use std::time::Instant;

/// Ground-plane residuals of the direct model for one goal: x_hat(tau)[x, y] - goal.
struct GoalResiduals<'a> {
    predictor: &'a Predictor,
    goal: [f64; 2],
}

impl Residuals<2, 6> for GoalResiduals<'_> {
    fn residuals_and_jacobian(
        &mut self,
        tau: &[f64; 6],
        r: &mut [f64; 2],
        jacobian: &mut [[f64; 6]; 2],
    ) {
        let (landing, jac) = self.predictor.predict_with_jacobian(tau);
        r[0] = landing[0] - self.goal[0];
        r[1] = landing[1] - self.goal[1];
        jacobian[0] = jac[0];
        jacobian[1] = jac[1];
    }
}

/// Settings of the search.
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// Basin-Hopping iterations at most (SciPy's default is 100).
    pub iterations: usize,
    /// Stop as soon as the predicted miss is below this, in metres.
    pub predicted_miss_tolerance_m: f64,
    /// Seeds the random hops.
    pub seed: u64,
    /// Stop after this many hops in a row that lower the predicted miss by less than
    /// `stall_improvement` (relative): where the model cannot reach the goal exactly (at the
    /// workspace's rim), the hops would otherwise all run. `None`: all `iterations` run.
    pub stall_hops: Option<usize>,
    /// The relative drop of the predicted miss that counts as progress for `stall_hops`.
    pub stall_improvement: f64,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            iterations: 100,
            predicted_miss_tolerance_m: 1e-6,
            seed: 0,
            // Measured on the shipped model: 1502 Table-2 goals give the same tau as with all
            // hops, and goals past the rim take 7-13 ms instead of 130-180 ms.
            stall_hops: Some(5),
            stall_improvement: 0.01,
        }
    }
}

impl SolveOptions {
    /// Basin-Hopping with these settings on an objective f = miss^2 / 2 (plus penalties that
    /// vanish at a solution), local L-BFGS stopping on the miss rather than on f's change.
    pub fn hopper(&self) -> Result<BasinHopping<6>> {
        let hopping = BasinHoppingOptions {
            niter: self.iterations,
            f_tol: half_squared_from_distance(self.predicted_miss_tolerance_m),
            seed: self.seed,
            niter_success: self.stall_hops,
            // f = miss^2 / 2: a relative drop q of the miss is 1 - (1 - q)^2 of f.
            min_relative_improvement: 1.0 - (1.0 - self.stall_improvement).powi(2),
            ..BasinHoppingOptions::default()
        };
        let local = LbfgsbOptions {
            ftol: 0.0,
            pgtol: 1e-12,
            ..LbfgsbOptions::default()
        };
        BasinHopping::new(hopping, local)
    }
}

/// The actuation the search found for a goal, and what the model predicts for it.
#[derive(Debug, Clone, Serialize)]
pub struct Solution {
    pub tau: Tau,
    pub predicted: [f64; 3],
    /// The model's miss: || x_hat(tau) - goal || on the ground plane.
    pub predicted_miss_m: f64,
    pub solve_ms: f64,
    pub local_minimizations: usize,
    pub evaluations: usize,
}

/// The start point the inverse model gives for `goal`: its tau, within the bounds (the
/// amortised inverse's answer, about a microsecond). Pass it to [`GoalSolver::solve`] as the
/// first start, or set it up once with [`GoalSolver::with_inverse`].
pub fn warm_start_from_inverse(inverse: &InverseModel, goal: [f64; 2]) -> Tau {
    inverse.predict(goal)
}

/// The inverse model's answer for a goal, thrown as it is (no search).
#[derive(Debug, Clone, Serialize)]
pub struct InverseThrow {
    pub tau: Tau,
    /// Time to evaluate the inverse model.
    pub inverse_ms: f64,
    pub landing: [f64; 3],
    /// Simulated landing minus goal on the ground plane, in mm.
    pub error_mm: f64,
}

/// The amortised inverse's answer for `goal`, timed (to be thrown alone, [`InverseThrow::of`]).
pub fn inverse_answer(inverse: &InverseModel, goal: [f64; 2]) -> (Tau, f64) {
    let started = Instant::now();
    let tau = warm_start_from_inverse(inverse, goal);
    (tau, started.elapsed().as_secs_f64() * 1e3)
}

impl InverseThrow {
    /// The inverse's answer `tau` (found in `inverse_ms`) and where it landed, aimed at `goal`.
    pub fn of(tau: Tau, inverse_ms: f64, outcome: &ThrowOutcome, goal: [f64; 2]) -> InverseThrow {
        InverseThrow {
            tau,
            inverse_ms,
            landing: outcome.landing_point_m,
            error_mm: 1e3 * miss_m(outcome, goal),
        }
    }
}

/// Solves goals on one model; reusable (it allocates nothing per goal).
pub struct GoalSolver<'a> {
    predictor: &'a Predictor,
    hopper: BasinHopping<6>,
    bounds: Bounds<6>,
    tau_bound: f64,
    inverse: Option<&'a InverseModel>,
}

impl<'a> GoalSolver<'a> {
    /// A solver on `predictor` for actuation values within [-tau_bound, tau_bound].
    pub fn new(
        predictor: &'a Predictor,
        tau_bound: f64,
        options: &SolveOptions,
    ) -> Result<GoalSolver<'a>> {
        Ok(GoalSolver {
            predictor,
            hopper: options.hopper()?,
            bounds: Bounds::uniform(-tau_bound, tau_bound)?,
            tau_bound,
            inverse: None,
        })
    }

    /// Warm starts: from now on, a [`solve`](Self::solve) without start points starts from the
    /// inverse model's tau for the goal ([`warm_start_from_inverse`]) instead of the centre
    /// of the box. Explicit start points are used as given.
    pub fn with_inverse(mut self, inverse: &'a InverseModel) -> GoalSolver<'a> {
        self.inverse = Some(inverse);
        self
    }

    /// The model it solves on.
    pub fn predictor(&self) -> &'a Predictor {
        self.predictor
    }

    /// The forward set whose predicted landing is nearest `goal`, starting from `starts`
    /// (when empty: the inverse model's tau with [`with_inverse`](Self::with_inverse), else the
    /// centre of the box). `solve_ms` includes the inverse model's evaluation.
    pub fn solve(&mut self, goal: [f64; 2], starts: &[Tau]) -> Result<Solution> {
        let start = Instant::now();
        let mut objective = HalfSquaredNorm::new(GoalResiduals {
            predictor: self.predictor,
            goal,
        });
        let default_start = [match self.inverse {
            Some(inverse) => warm_start_from_inverse(inverse, goal),
            None => [0.0; 6],
        }];
        let starts = if starts.is_empty() {
            &default_start[..]
        } else {
            starts
        };
        let best = self.hopper.minimize(&mut objective, starts, &self.bounds)?;
        let solve_ms = start.elapsed().as_secs_f64() * 1e3;
        Ok(Solution {
            tau: best.x,
            predicted: self.predictor.predict_tau(&best.x),
            predicted_miss_m: distance_from_half_squared(best.f),
            solve_ms,
            local_minimizations: best.local_minimizations,
            evaluations: best.evaluations,
        })
    }
}

/// What a refinement works through ([`Refining`]): the model's map from tau to the throw's
/// hit point (for the ground, the landing's x, y; see [`crate::target`] for the others), its
/// Jacobian, a search on it, and how a thrown outcome is judged.
pub trait Aiming {
    /// Actuation values stay within [-bound, bound].
    fn tau_bound(&self) -> f64;
    /// d(hit point)/d(tau) of the model at `tau`: 2 rows of 6.
    fn jacobian(&self, tau: &Tau) -> [[f64; 6]; 2];
    /// The model's actuation whose hit point lands on `aim`, searched from `start`.
    fn solve_for(&mut self, aim: [f64; 2], start: &Tau) -> Result<Tau>;
    /// Where a thrown `outcome` hit (x, y, to compare with the goal), and whether it met every
    /// constraint (`false` also when it never reached the target's height).
    fn hit_point(&self, outcome: &ThrowOutcome) -> ([f64; 2], bool);
}

impl Aiming for GoalSolver<'_> {
    fn tau_bound(&self) -> f64 {
        self.tau_bound
    }

    fn jacobian(&self, tau: &Tau) -> [[f64; 6]; 2] {
        let (_, jacobian) = self.predictor.predict_with_jacobian(tau);
        [jacobian[0], jacobian[1]]
    }

    fn solve_for(&mut self, aim: [f64; 2], start: &Tau) -> Result<Tau> {
        Ok(self.solve(aim, &[*start])?.tau)
    }

    fn hit_point(&self, outcome: &ThrowOutcome) -> ([f64; 2], bool) {
        let [x, y, _] = outcome.landing_point_m;
        ([x, y], true)
    }
}

/// The miss of a throw on the ground plane.
pub fn miss_m(outcome: &ThrowOutcome, goal: [f64; 2]) -> f64 {
    (outcome.landing_point_m[0] - goal[0]).hypot(outcome.landing_point_m[1] - goal[1])
}

/// Refinement stops once the miss is below this fraction of d (0.01 %).
pub const REFINE_TOLERANCE_OF_D: f64 = 1e-4;
/// Refinement spends at most this many simulated throws.
pub const REFINE_MAX_THROWS: usize = 16;

/// What a refinement did.
#[derive(Debug, Clone, Serialize)]
pub struct Refinement {
    pub tau: Tau,
    pub landing: [f64; 3],
    /// The best throw's whole outcome (its release state judges any target).
    #[serde(skip)]
    pub outcome: ThrowOutcome,
    pub miss_m: f64,
    /// Simulated throws it took (the open-loop one not counted).
    pub throws: usize,
    /// The miss after each accepted step, in metres.
    pub misses_m: Vec<f64>,
}

/// Corrects `tau` (which landed `outcome` on `arm`) from the arm's landing error until the miss
/// is below `tolerance_m` or `max_throws` more throws are spent. Never returns a worse throw.
/// Local Gauss-Newton/Broyden steps first; when they stall, the model is re-solved for an aim
/// point shifted by the remaining miss (the solver's model is the network the steps start from).
/// The steps are [`Refining`]'s, thrown one by one on `arm`.
pub fn refine(
    arm: &mut dyn Arm,
    solver: &mut dyn Aiming,
    goal: [f64; 2],
    tau: Tau,
    outcome: &ThrowOutcome,
    tolerance_m: f64,
    max_throws: usize,
) -> Result<Refinement> {
    let mut refining = Refining::start(solver, goal, tau, outcome, tolerance_m, max_throws);
    while let Some(trial) = refining.next_trial(solver)? {
        let landed = arm.throw(&Actuation::mirrored(trial))?;
        refining.observe(solver, trial, &landed);
    }
    Ok(refining.finish())
}

/// A refinement between its throws ([`refine`]): asked for its next trial, told where that
/// landed, until it has no more to try. A caller refining many goals at once asks each for its
/// trial, throws them together and reports each landing: every goal goes through the same
/// steps as when refined alone.
#[derive(Debug, Clone)]
pub struct Refining {
    goal: [f64; 2],
    tolerance_m: f64,
    max_throws: usize,
    jacobian: [[f64; 6]; 2],
    best_tau: Tau,
    best_outcome: ThrowOutcome,
    /// The best throw's hit point (the landing's x, y on the ground).
    best_hit: [f64; 2],
    best_miss: f64,
    misses: Vec<f64>,
    throws: usize,
    scale: f64,
    /// Where the model is aimed: the goal, shifted by the simulator's misses when local steps
    /// stall.
    aim: [f64; 2],
}

impl Refining {
    /// The start of [`refine`]: `tau` landed `outcome` when aimed at `goal`.
    pub fn start(
        solver: &dyn Aiming,
        goal: [f64; 2],
        tau: Tau,
        outcome: &ThrowOutcome,
        tolerance_m: f64,
        max_throws: usize,
    ) -> Refining {
        let (hit, clear) = solver.hit_point(outcome);
        Refining {
            goal,
            tolerance_m,
            max_throws,
            jacobian: solver.jacobian(&tau),
            best_tau: tau,
            best_outcome: *outcome,
            best_hit: hit,
            // A throw that breaks a constraint is never kept over one that does not.
            best_miss: miss_of(hit, goal, clear),
            misses: Vec::new(),
            throws: 0,
            scale: 1.0,
            aim: goal,
        }
    }

    /// The next actuation to throw, or `None` once the miss is within the tolerance or the
    /// throws are spent.
    pub fn next_trial(&mut self, solver: &mut dyn Aiming) -> Result<Option<Tau>> {
        let bound = solver.tau_bound();
        loop {
            // Written as refine's loop condition, so that a NaN miss stops it too.
            if !(self.best_miss > self.tolerance_m && self.throws < self.max_throws) {
                return Ok(None);
            }
            let (goal, best) = (self.goal, self.best_hit);
            let r = [goal[0] - best[0], goal[1] - best[1]];
            if self.scale < 0.1 {
                // Local steps are stuck (often against the bounds): aim the model past the goal
                // by the remaining miss and search globally again, from the best tau so far.
                self.aim = [self.aim[0] + r[0], self.aim[1] + r[1]];
                self.jacobian = solver.jacobian(&self.best_tau);
                self.scale = 1.0;
                return Ok(Some(solver.solve_for(self.aim, &self.best_tau)?));
            }
            let step = bounded_min_norm_step(&self.jacobian, r, &self.best_tau, self.scale, bound);
            let Some(step) = step else {
                self.scale = 0.0;
                continue;
            };
            let best_tau = self.best_tau;
            return Ok(Some(std::array::from_fn(|k| {
                (best_tau[k] + step[k]).clamp(-bound, bound)
            })));
        }
    }

    /// Where `trial` (the last [`Refining::next_trial`]) landed; `solver` judges it.
    pub fn observe(&mut self, solver: &dyn Aiming, trial: Tau, landed: &ThrowOutcome) {
        self.throws += 1;
        let delta: [f64; 6] = std::array::from_fn(|k| trial[k] - self.best_tau[k]);
        let (hit, clear) = solver.hit_point(landed);
        let moved = [hit[0] - self.best_hit[0], hit[1] - self.best_hit[1]];
        if moved.iter().all(|m| m.is_finite()) {
            broyden_update(&mut self.jacobian, &delta, moved);
        }
        let miss = miss_of(hit, self.goal, clear);
        if miss < self.best_miss {
            self.best_tau = trial;
            self.best_outcome = *landed;
            self.best_hit = hit;
            self.best_miss = miss;
            self.misses.push(miss);
            self.scale = 1.0;
        } else {
            // A step that made things worse: the Jacobian has learned from it; try shorter.
            self.scale *= 0.5;
        }
    }

    /// What the refinement did.
    pub fn finish(self) -> Refinement {
        Refinement {
            tau: self.best_tau,
            landing: self.best_outcome.landing_point_m,
            outcome: self.best_outcome,
            miss_m: self.best_miss,
            throws: self.throws,
            misses_m: self.misses,
        }
    }
}

/// The miss of a hit point: its distance from the goal, infinite when the throw broke a
/// constraint or never reached the target (so that any clear throw is better).
fn miss_of(hit: [f64; 2], goal: [f64; 2], clear: bool) -> f64 {
    if clear {
        (hit[0] - goal[0]).hypot(hit[1] - goal[1])
    } else {
        f64::INFINITY
    }
}

/// The smallest step that the linear model says lands on the goal, scaled by `scale`, among
/// steps that keep tau in the box: delta = J_F^T (J_F J_F^T)^-1 r over the free values F, where
/// a value is fixed once the step would push it through its bound (an active set, as in
/// projected Gauss-Newton), so the other values make up for it.
fn bounded_min_norm_step(
    jacobian: &[[f64; 6]; 2],
    r: [f64; 2],
    tau: &[f64; 6],
    scale: f64,
    bound: f64,
) -> Option<[f64; 6]> {
    let mut free = [true; 6];
    loop {
        let masked: [[f64; 6]; 2] = std::array::from_fn(|row| {
            std::array::from_fn(|k| if free[k] { jacobian[row][k] } else { 0.0 })
        });
        let step = min_norm_step(&masked, r)?.map(|s| s * scale);
        let mut blocked = false;
        for k in 0..6 {
            let next = tau[k] + step[k];
            if free[k] && (next > bound || next < -bound) {
                free[k] = false;
                blocked = true;
            }
        }
        if !blocked {
            return Some(step);
        }
        if free.iter().filter(|&&f| f).count() < 2 {
            // Too few free values left to move in the plane: take the clamped full step.
            return min_norm_step(jacobian, r).map(|s| s.map(|v| v * scale));
        }
    }
}

/// delta = J^T (J J^T)^-1 r, the smallest step that the linear model says lands on the goal.
fn min_norm_step(jacobian: &[[f64; 6]; 2], r: [f64; 2]) -> Option<[f64; 6]> {
    let dot = |a: &[f64; 6], b: &[f64; 6]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let (a, b, c) = (
        dot(&jacobian[0], &jacobian[0]),
        dot(&jacobian[0], &jacobian[1]),
        dot(&jacobian[1], &jacobian[1]),
    );
    // A little Levenberg-Marquardt damping keeps nearly parallel rows solvable.
    let damping = 1e-10 * (a + c);
    let (a, c) = (a + damping, c + damping);
    let det = a * c - b * b;
    let well_posed = det.is_finite() && det > 0.0;
    if !well_posed {
        return None;
    }
    // (J J^T)^-1 r
    let y0 = (c * r[0] - b * r[1]) / det;
    let y1 = (a * r[1] - b * r[0]) / det;
    Some(std::array::from_fn(|k| {
        jacobian[0][k] * y0 + jacobian[1][k] * y1
    }))
}

/// Broyden's rank-one update: J += (dy - J dx) dx^T / (dx . dx).
fn broyden_update(jacobian: &mut [[f64; 6]; 2], dx: &[f64; 6], dy: [f64; 2]) {
    let norm2: f64 = dx.iter().map(|v| v * v).sum();
    if norm2 == 0.0 {
        return;
    }
    for (row, target) in jacobian.iter_mut().zip(dy) {
        let predicted: f64 = row.iter().zip(dx).map(|(j, d)| j * d).sum();
        let correction = (target - predicted) / norm2;
        for (j, d) in row.iter_mut().zip(dx) {
            *j += correction * d;
        }
    }
}
