//! What the minimisers minimise: a value with its analytic gradient, on fixed-size arrays.
//!
//! Fixed-size arrays (`[f64; N]`) keep the hot loop free of allocations and let the compiler
//! unroll the small vector operations; the throwing inverse is 6-D.

/// A differentiable objective f: R^N -> R.
///
/// Any `FnMut(&[f64; N], &mut [f64; N]) -> f64` closure is an objective.
pub trait Objective<const N: usize> {
    /// Returns f(x) and writes the gradient ∇f(x) into `grad`.
    ///
    /// A non-finite value marks x as unusable: the line search backs off from it.
    fn value_and_gradient(&mut self, x: &[f64; N], grad: &mut [f64; N]) -> f64;
}

impl<F, const N: usize> Objective<N> for F
where
    F: FnMut(&[f64; N], &mut [f64; N]) -> f64,
{
    fn value_and_gradient(&mut self, x: &[f64; N], grad: &mut [f64; N]) -> f64 {
        self(x, grad)
    }
}

/// A residual vector r: R^N -> R^M with its Jacobian J = ∂r/∂x (M rows of N).
///
/// For the throwing inverse r(tau) = x_hat(-tau, tau) - x_goal over the ground plane (M = 2).
pub trait Residuals<const M: usize, const N: usize> {
    /// Writes r(x) into `r` and its Jacobian into `jacobian` (`jacobian[i][j]` = ∂r_i/∂x_j).
    fn residuals_and_jacobian(
        &mut self,
        x: &[f64; N],
        r: &mut [f64; M],
        jacobian: &mut [[f64; N]; M],
    );
}

/// The least-squares objective f(x) = ½‖r(x)‖², gradient Jᵀr, of some [`Residuals`] with
/// `M` components.
///
/// Why not minimise the distance ‖r‖ itself (as the paper writes it): the two share their
/// minimisers, but ‖r‖ is a cone at r = 0, not differentiable exactly where a reachable goal
/// puts the solution, and its curvature blows up as ‖r‖ → 0, so a quasi-Newton model of it
/// keeps being wrong and line searches stall. ½‖r‖² is smooth there, its Hessian is
/// JᵀJ + Σ rᵢ∇²rᵢ → JᵀJ (the Gauss-Newton matrix) as the residual vanishes, which is
/// what L-BFGS learns from its (s, y) pairs; near a zero-residual solution it converges
/// superlinearly. Report the distance as [`distance_from_half_squared`] of f.
#[derive(Debug, Clone)]
pub struct HalfSquaredNorm<R, const M: usize> {
    /// The residuals whose half squared norm is minimised.
    pub residuals: R,
}

impl<R, const M: usize> HalfSquaredNorm<R, M> {
    /// Wraps `residuals`.
    pub fn new(residuals: R) -> Self {
        HalfSquaredNorm { residuals }
    }
}

/// The distance ‖r‖ = sqrt(2 f) for a value f = ½‖r‖² of a [`HalfSquaredNorm`].
pub fn distance_from_half_squared(f: f64) -> f64 {
    (2.0 * f.max(0.0)).sqrt()
}

/// The value f = ½ d² of a [`HalfSquaredNorm`] at distance d, e.g. to turn a tolerance on
/// the miss into an `f_tol`.
pub fn half_squared_from_distance(d: f64) -> f64 {
    0.5 * d * d
}

impl<R, const M: usize, const N: usize> Objective<N> for HalfSquaredNorm<R, M>
where
    R: Residuals<M, N>,
{
    fn value_and_gradient(&mut self, x: &[f64; N], grad: &mut [f64; N]) -> f64 {
        let mut r = [0.0; M];
        let mut jac = [[0.0; N]; M];
        self.residuals.residuals_and_jacobian(x, &mut r, &mut jac);
        *grad = [0.0; N];
        for (ri, row) in r.iter().zip(&jac) {
            for (g, j) in grad.iter_mut().zip(row) {
                *g += j * ri;
            }
        }
        0.5 * r.iter().map(|v| v * v).sum::<f64>()
    }
}
