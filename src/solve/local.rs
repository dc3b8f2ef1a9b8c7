//! What any bounded local minimiser returns, and the interface Basin-Hopping calls it through.

use super::Bounds;

/// Why a local minimisation stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The projected gradient's infinity norm fell to `pgtol` (a KKT point of the box).
    ProjectedGradient,
    /// The relative reduction of f in the last step fell to `ftol`.
    FunctionChange,
    /// f reached the caller's target value (e.g. the miss is already below tolerance).
    TargetReached,
    /// The iteration limit was hit.
    MaxIterations,
    /// The evaluation limit was hit.
    MaxEvaluations,
    /// No step along the search direction, nor along the projected steepest descent,
    /// decreased f enough: usually f is flat to rounding error at the returned point.
    LineSearchFailed,
    /// f or its gradient is not finite at the (projected) start point.
    NonFiniteStart,
}

impl Termination {
    /// Whether this is a convergence criterion rather than a limit or a failure
    /// (SciPy's `success`).
    pub fn is_converged(self) -> bool {
        matches!(
            self,
            Termination::ProjectedGradient
                | Termination::FunctionChange
                | Termination::TargetReached
        )
    }
}

/// The result of one local minimisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalMinimum<const N: usize> {
    /// The final point, inside the box.
    pub x: [f64; N],
    /// f at `x`.
    pub f: f64,
    /// Accepted steps.
    pub iterations: usize,
    /// Calls of the objective, the start included.
    pub evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

/// A bounded local minimiser of objectives of type `O`, as Basin-Hopping uses it.
pub trait LocalMinimizer<O, const N: usize> {
    /// Minimises `objective` on `bounds` from `x0` (projected onto the box first), stopping
    /// early once f <= `f_target` (pass `f64::NEG_INFINITY` for no target).
    fn minimize_to(
        &mut self,
        objective: &mut O,
        x0: &[f64; N],
        bounds: &Bounds<N>,
        f_target: f64,
    ) -> LocalMinimum<N>;
}
