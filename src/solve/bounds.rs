//! A box l <= x <= u and the projection onto it.

use crate::error::{Error, Result};

/// A box l <= x <= u in R^N; a side may be infinite (unbounded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds<const N: usize> {
    lower: [f64; N],
    upper: [f64; N],
}

impl<const N: usize> Bounds<N> {
    /// The box `lower <= x <= upper`; refuses NaN, `lower > upper`, a lower bound of +inf or
    /// an upper bound of -inf.
    pub fn new(lower: [f64; N], upper: [f64; N]) -> Result<Self> {
        for i in 0..N {
            let (l, u) = (lower[i], upper[i]);
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(Error::new(format!(
                    "bounds: coordinate {i} has lower {l} and upper {u}; need lower <= upper, no NaN, lower below +inf and upper above -inf"
                )));
            }
        }
        Ok(Bounds { lower, upper })
    }

    /// The same interval `[lower, upper]` on every coordinate, e.g. the actuation box [-0.5, 0.5]^6.
    pub fn uniform(lower: f64, upper: f64) -> Result<Self> {
        Bounds::new([lower; N], [upper; N])
    }

    /// No bounds at all.
    pub fn unbounded() -> Self {
        Bounds {
            lower: [f64::NEG_INFINITY; N],
            upper: [f64::INFINITY; N],
        }
    }

    /// The lower corner.
    pub fn lower(&self) -> &[f64; N] {
        &self.lower
    }

    /// The upper corner.
    pub fn upper(&self) -> &[f64; N] {
        &self.upper
    }

    /// Moves `x` to the nearest point of the box (coordinate-wise clipping).
    pub fn project(&self, x: &mut [f64; N]) {
        for ((v, l), u) in x.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*l, *u);
        }
    }

    /// Whether `x` lies in the box.
    pub fn contains(&self, x: &[f64; N]) -> bool {
        (0..N).all(|i| self.lower[i] <= x[i] && x[i] <= self.upper[i])
    }

    /// The infinity norm of the projected gradient P(x - g) - x, zero exactly at a KKT point.
    ///
    /// This is L-BFGS-B's (and SciPy's `pgtol`) measure of stationarity on a box.
    pub fn projected_gradient_norm(&self, x: &[f64; N], grad: &[f64; N]) -> f64 {
        let mut norm = 0.0_f64;
        for i in 0..N {
            let moved = (x[i] - grad[i]).clamp(self.lower[i], self.upper[i]);
            norm = norm.max((moved - x[i]).abs());
        }
        norm
    }
}
