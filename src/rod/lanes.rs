//! Four f64 lanes operated on together, so that the rod's element loops are written once and
//! compile to one vector instruction per operation (AVX2: one ymm register) without relying
//! on the loop vectoriser, which left scalar remainders and run-time overlap checks.
//!
//! Every operation is lane by lane and IEEE-exact per lane, so a lane computes bit for bit what
//! the same formula computes on a plain f64; [`Real`] lets the rotation formulas serve both.
//! Multiply-adds are fused ([`Real::mul_add`]): one instruction with FMA hardware (which the
//! rod's vector path requires), a correctly rounded library call elsewhere, the same result.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per [`F4`].
pub const LANES: usize = 4;

/// The arithmetic the rotation formulas need, for f64 and for [`F4`].
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The value in every lane.
    fn splat(value: f64) -> Self;

    /// self * a + b with one rounding (IEEE fused multiply-add).
    fn mul_add(self, a: Self, b: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(value: f64) -> f64 {
        value
    }

    #[inline(always)]
    fn mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }
}

/// x < limit: false for NaN, so that a NaN counts as out of a series' range.
#[inline(always)]
pub fn below(x: f64, limit: f64) -> bool {
    x < limit
}

/// Four f64 lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F4(pub [f64; LANES]);

impl F4 {
    /// Lane by lane `f`.
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F4 {
        let [a, b, c, d] = self.0;
        F4([f(a), f(b), f(c), f(d)])
    }

    /// Lane by lane `f` of two.
    #[inline(always)]
    fn zip(self, other: F4, f: impl Fn(f64, f64) -> f64) -> F4 {
        let ([a, b, c, d], [e, g, h, i]) = (self.0, other.0);
        F4([f(a, e), f(b, g), f(c, h), f(d, i)])
    }

    /// The square root of every lane.
    #[inline(always)]
    pub fn sqrt(self) -> F4 {
        self.map(f64::sqrt)
    }

    /// Per lane: `if_below` where self < limit (false for NaN), else `otherwise`.
    #[inline(always)]
    pub fn select_below(self, limit: f64, if_below: F4, otherwise: F4) -> F4 {
        let pick = |l: usize| {
            if self.0[l] < limit {
                if_below.0[l]
            } else {
                otherwise.0[l]
            }
        };
        F4([pick(0), pick(1), pick(2), pick(3)])
    }

    /// Per lane the larger of the two (the first where they compare false, as with NaN).
    #[inline(always)]
    pub fn max(self, other: F4) -> F4 {
        self.zip(other, |a, b| if b > a { b } else { a })
    }

    /// Per lane the smaller of the two (the first where they compare false, as with NaN).
    #[inline(always)]
    pub fn min(self, other: F4) -> F4 {
        self.zip(other, |a, b| if b < a { b } else { a })
    }

    /// Whether any lane is not above `limit` (NaN included).
    #[inline(always)]
    pub fn any_not_above(self, limit: f64) -> bool {
        self.0.iter().fold(false, |any, &x| any | !below(limit, x))
    }

    /// Whether any lane is not below `limit` (NaN included).
    #[inline(always)]
    pub fn any_not_below(self, limit: f64) -> bool {
        self.0.iter().fold(false, |any, &x| any | !below(x, limit))
    }

    /// Whether every lane is finite.
    #[inline(always)]
    pub fn all_finite(self) -> bool {
        self.0.iter().fold(true, |all, &x| all & x.is_finite())
    }
}

impl Real for F4 {
    #[inline(always)]
    fn splat(value: f64) -> F4 {
        F4([value; LANES])
    }

    #[inline(always)]
    fn mul_add(self, a: F4, b: F4) -> F4 {
        let ([x0, x1, x2, x3], [a0, a1, a2, a3], [b0, b1, b2, b3]) = (self.0, a.0, b.0);
        F4([
            x0.mul_add(a0, b0),
            x1.mul_add(a1, b1),
            x2.mul_add(a2, b2),
            x3.mul_add(a3, b3),
        ])
    }
}

impl Add for F4 {
    type Output = F4;
    #[inline(always)]
    fn add(self, other: F4) -> F4 {
        self.zip(other, |a, b| a + b)
    }
}

impl Sub for F4 {
    type Output = F4;
    #[inline(always)]
    fn sub(self, other: F4) -> F4 {
        self.zip(other, |a, b| a - b)
    }
}

impl Mul for F4 {
    type Output = F4;
    #[inline(always)]
    fn mul(self, other: F4) -> F4 {
        self.zip(other, |a, b| a * b)
    }
}

impl Div for F4 {
    type Output = F4;
    #[inline(always)]
    fn div(self, other: F4) -> F4 {
        self.zip(other, |a, b| a / b)
    }
}

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        self.map(|a| -a)
    }
}

/// The first `chunks` groups of [`LANES`] entries of `x`.
#[inline(always)]
pub fn chunks(x: &[f64], chunks: usize) -> &[[f64; LANES]] {
    x[..chunks * LANES].as_chunks::<LANES>().0
}

/// The first `chunks` groups of [`LANES`] entries of `x`, to write.
#[inline(always)]
pub fn chunks_mut(x: &mut [f64], chunks: usize) -> &mut [[f64; LANES]] {
    x[..chunks * LANES].as_chunks_mut::<LANES>().0
}
