//! The optimiser core of the inverse: a bounded local minimiser and Basin-Hopping.
//!
//! The throwing inverse minimises the miss ‖x_goal - x_hat(-τ, τ)‖ over τ ∈ [-0.5, 0.5]^6
//! (the paper's eq. 3). Both minimisers are generic over an [`Objective`] that returns its
//! value and analytic gradient on fixed-size arrays, so the hot loop allocates nothing.
//!
//! - [`Lbfgsb`]: projected L-BFGS with a projected Armijo line search, SciPy-like options
//!   and stopping tests (see the `lbfgsb` module doc for the maths).
//! - [`BasinHopping`]: Wales and Doye's Monte-Carlo-over-minima with SciPy's defaults,
//!   adaptive step size, Metropolis acceptance, `niter_success` and an `f_tol` early stop.
//! - [`HalfSquaredNorm`]: turns [`Residuals`] r(x) with Jacobian J into f = ½‖r‖², ∇f = Jᵀr.
//!   Minimise this rather than ‖r‖: same minimisers, but smooth at r = 0 and Gauss-Newton
//!   shaped near a solution. Report the miss as [`distance_from_half_squared`].
//!
//! For the inverse (zero residual when the goal is reachable), stop on the miss, not on the
//! relative change of f: `LbfgsbOptions { ftol: 0.0, pgtol: 1e-12, .. }` and
//! `BasinHoppingOptions { f_tol: half_squared_from_distance(1e-9), .. }`.
//!
//! ```
//! use elastoss::solve::{BasinHopping, BasinHoppingOptions, Bounds, LbfgsbOptions};
//!
//! // A 2-D objective with its gradient: (x0 - 0.3)^2 + (x1 + 2)^2, minimum outside the box.
//! let mut f = |x: &[f64; 2], g: &mut [f64; 2]| {
//!     g[0] = 2.0 * (x[0] - 0.3);
//!     g[1] = 2.0 * (x[1] + 2.0);
//!     (x[0] - 0.3).powi(2) + (x[1] + 2.0).powi(2)
//! };
//! let bounds = Bounds::uniform(-0.5, 0.5)?;
//! let mut hopper = BasinHopping::new(BasinHoppingOptions::default(), LbfgsbOptions::default())?;
//! let best = hopper.minimize(&mut f, &[[0.0, 0.0]], &bounds)?;
//! assert!((best.x[0] - 0.3).abs() < 1e-6 && best.x[1] == -0.5);
//! # Ok::<(), elastoss::Error>(())
//! ```

pub mod aim;
pub mod anywhere;
mod basin_hopping;
mod bounds;
pub mod evaluate;
pub mod goal;
mod lbfgsb;
mod local;
mod objective;
pub mod real_arm;
pub mod target;

pub use basin_hopping::{BasinHopping, BasinHoppingOptions, BasinHoppingResult, HoppingStop};
pub use bounds::Bounds;
pub use lbfgsb::{Lbfgsb, LbfgsbOptions};
pub use local::{LocalMinimizer, LocalMinimum, Termination};
pub use objective::{
    distance_from_half_squared, half_squared_from_distance, HalfSquaredNorm, Objective, Residuals,
};
