//! Projected L-BFGS for box constraints, in the spirit of L-BFGS-B.
//!
//! # The method
//! L-BFGS keeps the last m steps s_k = x_{k+1} - x_k and gradient changes
//! y_k = ∇f_{k+1} - ∇f_k and applies the inverse-Hessian approximation H they define (BFGS
//! updates of H_0 = γI, γ = sᵀy / yᵀy of the newest pair) to a vector with the two-loop
//! recursion, in O(mN) and without forming H.
//!
//! Box constraints l <= x <= u are handled as in projected quasi-Newton methods (Kim, Sra
//! and Dhillon 2010), a simpler relative of L-BFGS-B's Cauchy point + subspace step:
//! - the *binding set* B holds the coordinates at a bound whose gradient pushes outwards
//!   (x_i = l_i with g_i > 0, or x_i = u_i with g_i < 0); they are held fixed this step;
//! - the direction is d = -P_F H P_F g, with P_F zeroing the binding coordinates. As H is
//!   positive definite, gᵀd = -(P_F g)ᵀ H (P_F g) < 0: d is a descent direction;
//! - the line search follows the projected path x(α) = P(x + αd), P the clipping onto the box,
//!   backtracking (safeguarded quadratic interpolation) from α = 1 until the Armijo condition
//!   f(x(α)) <= f(x) + c₁ ∇f(x)ᵀ(x(α) - x) holds. If it cannot, the history is dropped and the
//!   projected steepest-descent path is searched instead, which always descends.
//!
//! # Stopping (as SciPy's L-BFGS-B)
//! - ‖P(x - ∇f) - x‖_∞ <= `pgtol`: the projected gradient vanishes, a KKT point of the box;
//! - (f_k - f_{k+1}) / max(|f_k|, |f_{k+1}|, 1) <= `ftol` (SciPy's `factr · eps`);
//! - f <= `f_target`, or the iteration / evaluation limits.
//!
//! Note for zero-residual least squares, f = ½‖r‖²: the `ftol` test is absolute once f < 1,
//! so with the default 2.2e-9 it stops near ‖r‖ ≈ 1e-4. Set `ftol` to 0 there and stop on
//! `f_target` and `pgtol` instead.

use super::local::{LocalMinimizer, LocalMinimum, Termination};
use super::{Bounds, Objective};
use crate::error::{Error, Result};

/// Sufficient-decrease constant of the Armijo condition (as in Moré-Thuente and SciPy).
const ARMIJO_C1: f64 = 1e-4;

/// Options of [`Lbfgsb`]; the defaults are SciPy's `minimize(method="L-BFGS-B")` ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LbfgsbOptions {
    /// Number m of stored correction pairs (SciPy `maxcor`, 10).
    pub memory: usize,
    /// Maximum accepted steps (SciPy `maxiter`, 15000).
    pub max_iterations: usize,
    /// Maximum objective evaluations (SciPy `maxfun`, 15000).
    pub max_evaluations: usize,
    /// Stop when the projected gradient's infinity norm is at most this (SciPy `gtol`, 1e-5).
    pub pgtol: f64,
    /// Stop when the relative reduction of f is at most this (SciPy `ftol`, 1e7 · eps ≈ 2.2e-9).
    pub ftol: f64,
    /// Stop as soon as f <= this (default -inf: never).
    pub f_target: f64,
    /// Maximum trial steps of one line search (SciPy `maxls`, 20).
    pub max_line_search_steps: usize,
}

impl Default for LbfgsbOptions {
    fn default() -> Self {
        LbfgsbOptions {
            memory: 10,
            max_iterations: 15000,
            max_evaluations: 15000,
            pgtol: 1e-5,
            ftol: 1e7 * f64::EPSILON,
            f_target: f64::NEG_INFINITY,
            max_line_search_steps: 20,
        }
    }
}

/// The bounded local minimiser: projected L-BFGS with a projected Armijo line search.
///
/// It owns its correction-pair storage, so repeated calls (as Basin-Hopping makes) allocate
/// nothing.
#[derive(Debug, Clone)]
pub struct Lbfgsb<const N: usize> {
    options: LbfgsbOptions,
    history: History<N>,
}

/// Why a line search gave up.
enum LineSearchFailure {
    NoDecrease,
    Evaluations,
}

impl<const N: usize> Lbfgsb<N> {
    /// A minimiser with these options; refuses a zero memory or line-search length and
    /// negative or NaN tolerances.
    pub fn new(options: LbfgsbOptions) -> Result<Self> {
        if options.memory == 0 {
            return Err(Error::new("lbfgsb: memory must be at least 1"));
        }
        if options.max_line_search_steps == 0 {
            return Err(Error::new(
                "lbfgsb: max_line_search_steps must be at least 1",
            ));
        }
        if options.max_evaluations == 0 {
            return Err(Error::new("lbfgsb: max_evaluations must be at least 1"));
        }
        let negative_or_nan = |v: f64| v.is_nan() || v < 0.0;
        if negative_or_nan(options.pgtol)
            || negative_or_nan(options.ftol)
            || options.f_target.is_nan()
        {
            return Err(Error::new(format!(
                "lbfgsb: pgtol {} and ftol {} must be >= 0 and f_target {} not NaN",
                options.pgtol, options.ftol, options.f_target
            )));
        }
        Ok(Lbfgsb {
            options,
            history: History::new(options.memory),
        })
    }

    /// The options in force.
    pub fn options(&self) -> &LbfgsbOptions {
        &self.options
    }

    /// Minimises `objective` on `bounds` from `x0` (projected onto the box first).
    pub fn minimize<O: Objective<N>>(
        &mut self,
        objective: &mut O,
        x0: &[f64; N],
        bounds: &Bounds<N>,
    ) -> LocalMinimum<N> {
        self.run(objective, x0, bounds, self.options.f_target)
    }

    fn run<O: Objective<N>>(
        &mut self,
        objective: &mut O,
        x0: &[f64; N],
        bounds: &Bounds<N>,
        f_target: f64,
    ) -> LocalMinimum<N> {
        let opts = self.options;
        self.history.clear();

        let mut x = *x0;
        bounds.project(&mut x);
        let mut g = [0.0; N];
        let mut f = objective.value_and_gradient(&x, &mut g);
        let mut evaluations = 1;
        let mut iterations = 0;
        let finish = |termination, x, f, iterations, evaluations| LocalMinimum {
            x,
            f,
            iterations,
            evaluations,
            termination,
        };
        if !f.is_finite() || !all_finite(&g) {
            return finish(Termination::NonFiniteStart, x, f, 0, evaluations);
        }
        if f <= f_target {
            return finish(Termination::TargetReached, x, f, 0, evaluations);
        }

        let mut x_new = x;
        let mut g_new = g;
        loop {
            if bounds.projected_gradient_norm(&x, &g) <= opts.pgtol {
                return finish(
                    Termination::ProjectedGradient,
                    x,
                    f,
                    iterations,
                    evaluations,
                );
            }
            if iterations >= opts.max_iterations {
                return finish(Termination::MaxIterations, x, f, iterations, evaluations);
            }

            let free = free_coordinates(&x, &g, bounds);
            let mut d = [0.0; N];
            let f_new = loop {
                let quasi_newton = !self.history.is_empty();
                // d = -P_F H P_F g (H = identity without history).
                for i in 0..N {
                    d[i] = if free[i] { g[i] } else { 0.0 };
                }
                self.history.apply_inverse_hessian(&mut d);
                for i in 0..N {
                    d[i] = if free[i] { -d[i] } else { 0.0 };
                }
                // Without curvature information the scale of -g is unknown: make the first
                // trial step of unit length (as SciPy does on its first iteration).
                let step = if quasi_newton { 1.0 } else { 1.0 / norm(&d) };
                let search = line_search(
                    objective,
                    bounds,
                    (&x, f, &g),
                    &d,
                    step,
                    (&mut x_new, &mut g_new),
                    &mut evaluations,
                    &opts,
                );
                match search {
                    Ok(f_new) => break f_new,
                    Err(LineSearchFailure::Evaluations) => {
                        return finish(Termination::MaxEvaluations, x, f, iterations, evaluations);
                    }
                    Err(LineSearchFailure::NoDecrease) if quasi_newton => {
                        // The curvature model misled us: retry along projected steepest descent.
                        self.history.clear();
                    }
                    Err(LineSearchFailure::NoDecrease) => {
                        return finish(
                            Termination::LineSearchFailed,
                            x,
                            f,
                            iterations,
                            evaluations,
                        );
                    }
                }
            };
            iterations += 1;

            let mut s = [0.0; N];
            let mut y = [0.0; N];
            for i in 0..N {
                s[i] = x_new[i] - x[i];
                y[i] = g_new[i] - g[i];
            }
            // Keep only pairs with positive curvature so H stays positive definite (the
            // Armijo search, unlike a Wolfe search, does not guarantee sᵀy > 0).
            let sy = dot(&s, &y);
            if sy > f64::EPSILON * dot(&y, &y) {
                self.history.push(&s, &y, sy);
            }

            let f_old = f;
            x = x_new;
            g = g_new;
            f = f_new;
            if f <= f_target {
                return finish(Termination::TargetReached, x, f, iterations, evaluations);
            }
            if f_old - f <= opts.ftol * f_old.abs().max(f.abs()).max(1.0) {
                return finish(Termination::FunctionChange, x, f, iterations, evaluations);
            }
        }
    }
}

impl<O: Objective<N>, const N: usize> LocalMinimizer<O, N> for Lbfgsb<N> {
    /// Runs [`Lbfgsb::minimize`], stopping at the higher of `f_target` and the options' one.
    fn minimize_to(
        &mut self,
        objective: &mut O,
        x0: &[f64; N],
        bounds: &Bounds<N>,
        f_target: f64,
    ) -> LocalMinimum<N> {
        let target = f_target.max(self.options.f_target);
        self.run(objective, x0, bounds, target)
    }
}

/// Backtracking along the projected path x(α) = P(x + αd) until the Armijo condition holds.
///
/// On success `x_new`, `g_new` hold the accepted point and its gradient and f there is returned.
#[allow(clippy::too_many_arguments)]
fn line_search<O: Objective<N>, const N: usize>(
    objective: &mut O,
    bounds: &Bounds<N>,
    (x, f, g): (&[f64; N], f64, &[f64; N]),
    d: &[f64; N],
    mut step: f64,
    (x_new, g_new): (&mut [f64; N], &mut [f64; N]),
    evaluations: &mut usize,
    opts: &LbfgsbOptions,
) -> std::result::Result<f64, LineSearchFailure> {
    let slope = dot(g, d);
    if slope.is_nan() || slope >= 0.0 || !step.is_finite() {
        return Err(LineSearchFailure::NoDecrease);
    }
    for _ in 0..opts.max_line_search_steps {
        let mut moved = false;
        let mut predicted = 0.0;
        for i in 0..N {
            x_new[i] = (x[i] + step * d[i]).clamp(bounds.lower()[i], bounds.upper()[i]);
            moved |= x_new[i] != x[i];
            predicted += g[i] * (x_new[i] - x[i]);
        }
        if !moved {
            return Err(LineSearchFailure::NoDecrease);
        }
        if predicted.is_nan() || predicted >= 0.0 {
            // Clipping turned the step uphill to first order; shorter steps clip less.
            step *= 0.5;
            continue;
        }
        if *evaluations >= opts.max_evaluations {
            return Err(LineSearchFailure::Evaluations);
        }
        let f_new = objective.value_and_gradient(x_new, g_new);
        *evaluations += 1;
        if f_new.is_finite() && all_finite(g_new) && f_new <= f + ARMIJO_C1 * predicted {
            return Ok(f_new);
        }
        step = if f_new.is_finite() {
            // Minimiser of the quadratic through f, slope and f_new, kept in [0.1, 0.5] step.
            let curvature = f_new - f - slope * step;
            let trial = if curvature > 0.0 {
                -slope * step * step / (2.0 * curvature)
            } else {
                0.5 * step
            };
            trial.clamp(0.1 * step, 0.5 * step)
        } else {
            0.1 * step
        };
    }
    Err(LineSearchFailure::NoDecrease)
}

/// Coordinates not held at a bound this step: the binding ones sit on a bound with the
/// gradient pointing out of the box.
fn free_coordinates<const N: usize>(x: &[f64; N], g: &[f64; N], bounds: &Bounds<N>) -> [bool; N] {
    let mut free = [true; N];
    for i in 0..N {
        let at_lower = x[i] <= bounds.lower()[i] && g[i] > 0.0;
        let at_upper = x[i] >= bounds.upper()[i] && g[i] < 0.0;
        free[i] = !(at_lower || at_upper);
    }
    free
}

/// The last m correction pairs (s, y, ρ = 1/sᵀy) in a ring buffer, allocated once.
#[derive(Debug, Clone)]
struct History<const N: usize> {
    s: Vec<[f64; N]>,
    y: Vec<[f64; N]>,
    rho: Vec<f64>,
    alpha: Vec<f64>,
    start: usize,
    len: usize,
}

impl<const N: usize> History<N> {
    fn new(memory: usize) -> Self {
        History {
            s: vec![[0.0; N]; memory],
            y: vec![[0.0; N]; memory],
            rho: vec![0.0; memory],
            alpha: vec![0.0; memory],
            start: 0,
            len: 0,
        }
    }

    fn capacity(&self) -> usize {
        self.s.len()
    }

    fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn clear(&mut self) {
        self.start = 0;
        self.len = 0;
    }

    /// Stores a pair, dropping the oldest when full.
    fn push(&mut self, s: &[f64; N], y: &[f64; N], sy: f64) {
        let m = self.capacity();
        let slot = if self.len < m {
            self.len += 1;
            (self.start + self.len - 1) % m
        } else {
            let oldest = self.start;
            self.start = (self.start + 1) % m;
            oldest
        };
        self.s[slot] = *s;
        self.y[slot] = *y;
        self.rho[slot] = 1.0 / sy;
    }

    /// q <- H q by the two-loop recursion (Nocedal and Wright, Algorithm 7.4); the identity
    /// when empty.
    fn apply_inverse_hessian(&mut self, q: &mut [f64; N]) {
        if self.len == 0 {
            return;
        }
        let m = self.capacity();
        for k in (0..self.len).rev() {
            let i = (self.start + k) % m;
            let a = self.rho[i] * dot(&self.s[i], q);
            self.alpha[i] = a;
            axpy(-a, &self.y[i], q);
        }
        let newest = (self.start + self.len - 1) % m;
        let gamma = 1.0 / (self.rho[newest] * dot(&self.y[newest], &self.y[newest]));
        for v in q.iter_mut() {
            *v *= gamma;
        }
        for k in 0..self.len {
            let i = (self.start + k) % m;
            let b = self.rho[i] * dot(&self.y[i], q);
            axpy(self.alpha[i] - b, &self.s[i], q);
        }
    }
}

fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm<const N: usize>(a: &[f64; N]) -> f64 {
    dot(a, a).sqrt()
}

/// y <- y + a x.
fn axpy<const N: usize>(a: f64, x: &[f64; N], y: &mut [f64; N]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}
