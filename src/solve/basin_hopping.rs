//! Basin-Hopping (Wales and Doye 1997) over a bounded local minimiser.
//!
//! # The method
//! Basin-Hopping turns f into a staircase of basins, f̃(x) = f(local_min(x)), and walks it
//! with Metropolis Monte Carlo. Each hop:
//! 1. displaces the current minimum by a random step, uniform in [-s, s] per coordinate,
//!    then clipped to the box;
//! 2. minimises locally from there, giving a candidate minimum with value f_new;
//! 3. accepts the candidate as the new current minimum with the Metropolis probability
//!    min(1, exp(-(f_new - f_old) / T)): always if it is lower, sometimes if higher, so the
//!    walk can climb out of a basin; T = 0 accepts only descents.
//!
//! The lowest minimum seen is kept throughout. As SciPy's `basinhopping`, the step size s
//! adapts every `interval` hops: divided by `factor` when the running acceptance rate is
//! above `target_accept_rate` (the walk is too timid), multiplied by it otherwise. The run
//! stops after `niter` hops, after more than `niter_success` hops in a row without a new
//! best (SciPy's rule), or as soon as the best value is at most `f_tol`.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::lbfgsb::{Lbfgsb, LbfgsbOptions};
use super::local::{LocalMinimizer, LocalMinimum};
use super::Bounds;
use crate::error::{Error, Result};

/// Options of [`BasinHopping`]; the defaults are SciPy's `basinhopping` ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasinHoppingOptions {
    /// Number of hops (SciPy `niter`, 100).
    pub niter: usize,
    /// Metropolis temperature T, in units of f (SciPy `T`, 1.0); 0 accepts only descents.
    pub temperature: f64,
    /// Initial half-width s of the uniform random displacement (SciPy `stepsize`, 0.5).
    pub stepsize: f64,
    /// Hops between step-size adjustments (SciPy `interval`, 50).
    pub interval: usize,
    /// Acceptance rate the step size is steered to (SciPy `target_accept_rate`, 0.5).
    pub target_accept_rate: f64,
    /// Factor the step size is multiplied or divided by (SciPy `stepwise_factor`, 0.9).
    pub stepwise_factor: f64,
    /// Stop after more than this many hops in a row without a new best (SciPy `niter_success`).
    pub niter_success: Option<usize>,
    /// For `niter_success`: a new best counts as one only if it lowers the best f by more than
    /// this fraction (0, SciPy's rule: any decrease). Smaller gains are kept but do not
    /// restart the count, so a search creeping along a boundary stops.
    pub min_relative_improvement: f64,
    /// Stop as soon as the best value is at most this (default -inf: never). Local
    /// minimisations also stop once they reach it.
    pub f_tol: f64,
    /// Seed of the random displacements and acceptance draws.
    pub seed: u64,
}

impl Default for BasinHoppingOptions {
    fn default() -> Self {
        BasinHoppingOptions {
            niter: 100,
            temperature: 1.0,
            stepsize: 0.5,
            interval: 50,
            target_accept_rate: 0.5,
            stepwise_factor: 0.9,
            niter_success: None,
            min_relative_improvement: 0.0,
            f_tol: f64::NEG_INFINITY,
            seed: 0,
        }
    }
}

/// Why Basin-Hopping stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoppingStop {
    /// All `niter` hops were made.
    Iterations,
    /// The best did not improve for more than `niter_success` hops.
    NoImprovement,
    /// The best value reached `f_tol`.
    Tolerance,
}

/// The outcome of a Basin-Hopping run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasinHoppingResult<const N: usize> {
    /// The lowest minimum found.
    pub x: [f64; N],
    /// f at `x`.
    pub f: f64,
    /// Hops made (the minimisations from the starts are not hops).
    pub iterations: usize,
    /// Local minimisations run, those from the starts included.
    pub local_minimizations: usize,
    /// Objective evaluations over all local minimisations.
    pub evaluations: usize,
    /// Hops whose candidate was accepted.
    pub accepted: usize,
    /// Local minimisations that ended on a limit or failure rather than convergence.
    pub local_failures: usize,
    /// The step size at the end, after adaptation.
    pub stepsize: f64,
    /// Why it stopped.
    pub stop: HoppingStop,
}

/// Basin-Hopping with a reusable local minimiser `L` (by default [`Lbfgsb`]).
#[derive(Debug, Clone)]
pub struct BasinHopping<const N: usize, L = Lbfgsb<N>> {
    options: BasinHoppingOptions,
    local: L,
}

impl<const N: usize> BasinHopping<N, Lbfgsb<N>> {
    /// Basin-Hopping over [`Lbfgsb`] with these options.
    pub fn new(options: BasinHoppingOptions, local: LbfgsbOptions) -> Result<Self> {
        BasinHopping::with_local(options, Lbfgsb::new(local)?)
    }
}

impl<const N: usize, L> BasinHopping<N, L> {
    /// Basin-Hopping over the given local minimiser; refuses a non-positive step size or
    /// factor, a negative or NaN temperature, a zero interval or a NaN `f_tol`.
    pub fn with_local(options: BasinHoppingOptions, local: L) -> Result<Self> {
        let o = &options;
        if !(o.stepsize > 0.0 && o.stepsize.is_finite()) {
            return Err(Error::new(format!(
                "basin hopping: stepsize must be positive and finite, got {}",
                o.stepsize
            )));
        }
        if o.temperature.is_nan() || o.temperature < 0.0 {
            return Err(Error::new(format!(
                "basin hopping: temperature must be >= 0, got {}",
                o.temperature
            )));
        }
        if o.interval == 0 {
            return Err(Error::new("basin hopping: interval must be at least 1"));
        }
        if !(0.0..1.0).contains(&o.min_relative_improvement) {
            return Err(Error::invalid(
                "basin hopping: min_relative_improvement",
                format!("must be in [0, 1), got {}", o.min_relative_improvement),
            ));
        }
        if !(o.stepwise_factor > 0.0 && o.stepwise_factor <= 1.0) {
            return Err(Error::new(format!(
                "basin hopping: stepwise_factor must be in (0, 1], got {}",
                o.stepwise_factor
            )));
        }
        if o.target_accept_rate.is_nan() || o.f_tol.is_nan() {
            return Err(Error::new(
                "basin hopping: target_accept_rate and f_tol must not be NaN",
            ));
        }
        Ok(BasinHopping { options, local })
    }

    /// The options in force.
    pub fn options(&self) -> &BasinHoppingOptions {
        &self.options
    }

    /// The local minimiser.
    pub fn local(&self) -> &L {
        &self.local
    }

    /// Minimises `objective` on `bounds`: a local minimisation from each of `starts` (e.g.
    /// a warm-start guess and a few spares), then hops from the best of them.
    ///
    /// Deterministic for a given seed. Refuses an empty or non-finite start list.
    pub fn minimize<O>(
        &mut self,
        objective: &mut O,
        starts: &[[f64; N]],
        bounds: &Bounds<N>,
    ) -> Result<BasinHoppingResult<N>>
    where
        L: LocalMinimizer<O, N>,
    {
        if starts.is_empty() {
            return Err(Error::new("basin hopping: no start point given"));
        }
        if let Some(k) = starts.iter().position(|x| x.iter().any(|v| !v.is_finite())) {
            return Err(Error::new(format!(
                "basin hopping: start point {k} is not finite"
            )));
        }
        let o = self.options;
        let mut rng = StdRng::seed_from_u64(o.seed);
        let mut tally = Tally::default();

        let mut current: Option<LocalMinimum<N>> = None;
        for x0 in starts {
            let found = self.local.minimize_to(objective, x0, bounds, o.f_tol);
            tally.record(&found);
            if found.f.is_finite() && current.is_none_or(|c| found.f < c.f) {
                current = Some(found);
            }
            if current.is_some_and(|c| c.f <= o.f_tol) {
                break;
            }
        }
        let Some(mut current) = current else {
            return Err(Error::new(
                "basin hopping: the objective is not finite at any start point",
            ));
        };
        let mut best = current;
        let mut stepsize = o.stepsize;
        let mut accepted = 0;
        let mut hops = 0;
        let mut since_best = 0;
        let mut stop = HoppingStop::Iterations;

        while hops < o.niter {
            if best.f <= o.f_tol {
                stop = HoppingStop::Tolerance;
                break;
            }
            hops += 1;
            // SciPy adjusts on the hop whose count is a multiple of the interval, from the
            // acceptance rate over all hops so far.
            if hops % o.interval == 0 {
                let rate = accepted as f64 / hops as f64;
                if rate > o.target_accept_rate {
                    stepsize /= o.stepwise_factor;
                } else {
                    stepsize *= o.stepwise_factor;
                }
            }
            let mut trial = current.x;
            for v in trial.iter_mut() {
                *v += rng.random_range(-stepsize..stepsize);
            }
            bounds.project(&mut trial);

            let candidate = self.local.minimize_to(objective, &trial, bounds, o.f_tol);
            tally.record(&candidate);
            // Drawn on every hop, so the random stream does not depend on the values.
            let draw: f64 = rng.random();
            if metropolis(candidate.f, current.f, o.temperature, draw) {
                current = candidate;
                accepted += 1;
            }
            since_best += 1;
            if candidate.f < best.f {
                if candidate.f < (1.0 - o.min_relative_improvement) * best.f {
                    since_best = 0;
                }
                best = candidate;
            }
            if since_best > 0 && o.niter_success.is_some_and(|n| since_best > n) {
                stop = HoppingStop::NoImprovement;
                break;
            }
        }
        if best.f <= o.f_tol {
            stop = HoppingStop::Tolerance;
        }
        Ok(BasinHoppingResult {
            x: best.x,
            f: best.f,
            iterations: hops,
            local_minimizations: tally.minimizations,
            evaluations: tally.evaluations,
            accepted,
            local_failures: tally.failures,
            stepsize,
            stop,
        })
    }
}

/// The Metropolis rule: accept a descent always, an ascent Δ = f_new - f_old > 0 with
/// probability exp(-Δ/T), i.e. when the uniform `draw` in [0, 1) is below it; never a
/// non-finite candidate.
fn metropolis(f_new: f64, f_old: f64, temperature: f64, draw: f64) -> bool {
    if !f_new.is_finite() {
        return false;
    }
    let rise = f_new - f_old;
    if rise <= 0.0 {
        return true;
    }
    temperature > 0.0 && draw < (-rise / temperature).exp()
}

/// Counts over all local minimisations of a run.
#[derive(Default)]
struct Tally {
    minimizations: usize,
    evaluations: usize,
    failures: usize,
}

impl Tally {
    fn record<const N: usize>(&mut self, m: &LocalMinimum<N>) {
        self.minimizations += 1;
        self.evaluations += m.evaluations;
        if !m.termination.is_converged() {
            self.failures += 1;
        }
    }
}
