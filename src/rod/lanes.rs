//! f64 lanes operated on together, so that the rod's element loops are written once and
//! compile to one vector instruction per operation (four lanes: one AVX2 ymm register; eight:
//! one AVX-512 zmm register) without relying on the loop vectoriser, which left scalar
//! remainders and run-time overlap checks.
//!
//! Every operation is lane by lane and IEEE-exact per lane, so a lane computes bit for bit what
//! the same formula computes on a plain f64; [`Real`] lets the rotation formulas serve both.
//! Multiply-adds are fused ([`Real::mul_add`]): one instruction with FMA hardware (which the
//! rod's vector path requires), a correctly rounded library call elsewhere, the same result.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes of one rod's [`F4`] (its consecutive elements).
pub const LANES: usize = 4;

/// Lanes of the widest register a step uses, [`F8`] (AVX-512).
pub const WIDE: usize = 8;

/// The arithmetic the rotation formulas need, for f64 and for [`Lanes`].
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

/// `W` f64 lanes, operated on lane by lane: one vector register (or two, or four) per value,
/// depending on the instructions the step is compiled for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lanes<const W: usize>(pub [f64; W]);

/// Four lanes: one AVX2 register.
pub type F4 = Lanes<LANES>;

/// Eight lanes: one AVX-512 register (two AVX2 ones).
pub type F8 = Lanes<WIDE>;

impl<const W: usize> Lanes<W> {
    /// Lane by lane `f`.
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Lanes<W> {
        Lanes(std::array::from_fn(|l| f(self.0[l])))
    }

    /// Lane by lane `f` of two.
    #[inline(always)]
    fn zip(self, other: Lanes<W>, f: impl Fn(f64, f64) -> f64) -> Lanes<W> {
        Lanes(std::array::from_fn(|l| f(self.0[l], other.0[l])))
    }

    /// The square root of every lane.
    #[inline(always)]
    pub fn sqrt(self) -> Lanes<W> {
        self.map(f64::sqrt)
    }

    /// Per lane: `if_below` where self < limit (false for NaN), else `otherwise`.
    #[inline(always)]
    pub fn select_below(self, limit: f64, if_below: Lanes<W>, otherwise: Lanes<W>) -> Lanes<W> {
        Lanes(std::array::from_fn(|l| {
            if self.0[l] < limit {
                if_below.0[l]
            } else {
                otherwise.0[l]
            }
        }))
    }

    /// Per lane the larger of the two (the first where they compare false, as with NaN).
    #[inline(always)]
    pub fn max(self, other: Lanes<W>) -> Lanes<W> {
        self.zip(other, |a, b| if b > a { b } else { a })
    }

    /// Per lane the smaller of the two (the first where they compare false, as with NaN).
    #[inline(always)]
    pub fn min(self, other: Lanes<W>) -> Lanes<W> {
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

impl<const W: usize> Real for Lanes<W> {
    #[inline(always)]
    fn splat(value: f64) -> Lanes<W> {
        Lanes([value; W])
    }

    #[inline(always)]
    fn mul_add(self, a: Lanes<W>, b: Lanes<W>) -> Lanes<W> {
        Lanes(std::array::from_fn(|l| self.0[l].mul_add(a.0[l], b.0[l])))
    }
}

impl<const W: usize> Add for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn add(self, other: Lanes<W>) -> Lanes<W> {
        self.zip(other, |a, b| a + b)
    }
}

impl<const W: usize> Sub for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn sub(self, other: Lanes<W>) -> Lanes<W> {
        self.zip(other, |a, b| a - b)
    }
}

impl<const W: usize> Mul for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn mul(self, other: Lanes<W>) -> Lanes<W> {
        self.zip(other, |a, b| a * b)
    }
}

impl<const W: usize> Div for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn div(self, other: Lanes<W>) -> Lanes<W> {
        self.zip(other, |a, b| a / b)
    }
}

impl<const W: usize> Neg for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn neg(self) -> Lanes<W> {
        self.map(|a| -a)
    }
}

/// The first `chunks` groups of `W` entries of `x`.
#[inline(always)]
pub fn chunks<const W: usize>(x: &[f64], chunks: usize) -> &[[f64; W]] {
    x[..chunks * W].as_chunks::<W>().0
}

/// The first `chunks` groups of `W` entries of `x`, to write.
#[inline(always)]
pub fn chunks_mut<const W: usize>(x: &mut [f64], chunks: usize) -> &mut [[f64; W]] {
    x[..chunks * W].as_chunks_mut::<W>().0
}
