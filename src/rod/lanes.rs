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

/// On x86_64, eight lanes are operated on as one AVX-512 register (see [`wide`]): returns
/// the result of `wide::$op` on the arguments from the enclosing function when `W` is eight.
macro_rules! on_wide {
    ($op:ident($($x:expr),*)) => {
        #[cfg(target_arch = "x86_64")]
        if W == WIDE {
            return wide::from(wide::$op($(wide::to($x)),*));
        }
    };
}

/// Lanes of one rod's step on AVX2 or the portable target (its consecutive elements): one
/// AVX2 register.
pub const LANES: usize = 4;

/// Lanes of the widest register a step uses: one AVX-512 register.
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
        on_wide!(sqrt(self));
        self.map(f64::sqrt)
    }

    /// Per lane: `if_below` where self < limit (false for NaN), else `otherwise`.
    #[inline(always)]
    pub fn select_below(self, limit: f64, if_below: Lanes<W>, otherwise: Lanes<W>) -> Lanes<W> {
        #[cfg(target_arch = "x86_64")]
        if W == WIDE {
            let [x, yes, no] = [self, if_below, otherwise].map(wide::to);
            return wide::from(wide::select_below(x, limit, yes, no));
        }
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
        on_wide!(max(self, other));
        self.zip(other, |a, b| if b > a { b } else { a })
    }

    /// Per lane the smaller of the two (the first where they compare false, as with NaN).
    #[inline(always)]
    pub fn min(self, other: Lanes<W>) -> Lanes<W> {
        on_wide!(min(self, other));
        self.zip(other, |a, b| if b < a { b } else { a })
    }

    /// Whether any lane is not below `limit` (NaN included).
    #[inline(always)]
    pub fn any_not_below(self, limit: f64) -> bool {
        self.0.iter().fold(false, |any, &x| any | !below(x, limit))
    }
}

impl<const W: usize> Real for Lanes<W> {
    #[inline(always)]
    fn splat(value: f64) -> Lanes<W> {
        Lanes([value; W])
    }

    #[inline(always)]
    fn mul_add(self, a: Lanes<W>, b: Lanes<W>) -> Lanes<W> {
        on_wide!(mul_add(self, a, b));
        Lanes(std::array::from_fn(|l| self.0[l].mul_add(a.0[l], b.0[l])))
    }
}

impl<const W: usize> Add for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn add(self, other: Lanes<W>) -> Lanes<W> {
        on_wide!(add(self, other));
        self.zip(other, |a, b| a + b)
    }
}

impl<const W: usize> Sub for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn sub(self, other: Lanes<W>) -> Lanes<W> {
        on_wide!(sub(self, other));
        self.zip(other, |a, b| a - b)
    }
}

impl<const W: usize> Mul for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn mul(self, other: Lanes<W>) -> Lanes<W> {
        on_wide!(mul(self, other));
        self.zip(other, |a, b| a * b)
    }
}

impl<const W: usize> Div for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn div(self, other: Lanes<W>) -> Lanes<W> {
        on_wide!(div(self, other));
        self.zip(other, |a, b| a / b)
    }
}

impl<const W: usize> Neg for Lanes<W> {
    type Output = Lanes<W>;
    #[inline(always)]
    fn neg(self) -> Lanes<W> {
        on_wide!(neg(self));
        self.map(|a| -a)
    }
}

/// Eight lanes as one AVX-512 register, each operation one instruction with the same IEEE
/// result per lane as the f64 formula (so the lanes' bits do not change).
///
/// Why: written as arrays, the compiler's SLP vectoriser regrouped some loops' eight-lane
/// operations into four- and two-lane pieces with shuffles (the node and element kicks took two
/// to three times the instructions they need); explicit registers leave it nothing to regroup.
///
/// Safety: the intrinsics need AVX-512F. Eight-lane [`Lanes`] are only operated on by the rod
/// step compiled for AVX-512F (`Rod::step_avx512`), which runs only after the CPU was found to
/// have it: no other code makes `Lanes<WIDE>` values (this module is private to the crate).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod wide {
    use std::arch::x86_64::*;

    type Wide = __m512d;

    #[inline(always)]
    pub fn to<const W: usize>(x: super::Lanes<W>) -> Wide {
        debug_assert_eq!(W, super::WIDE);
        // SAFETY: called with W = 8 only: [f64; 8] and __m512d have the same size.
        unsafe { std::mem::transmute_copy(&x.0) }
    }

    #[inline(always)]
    pub fn from<const W: usize>(x: Wide) -> super::Lanes<W> {
        debug_assert_eq!(W, super::WIDE);
        // SAFETY: as in `to`.
        super::Lanes(unsafe { std::mem::transmute_copy(&x) })
    }

    // SAFETY (all below): AVX-512F is present, see the module's doc.
    #[inline(always)]
    pub fn add(a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_add_pd(a, b) }
    }
    #[inline(always)]
    pub fn sub(a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_sub_pd(a, b) }
    }
    #[inline(always)]
    pub fn mul(a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_mul_pd(a, b) }
    }
    #[inline(always)]
    pub fn div(a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_div_pd(a, b) }
    }
    #[inline(always)]
    pub fn sqrt(a: Wide) -> Wide {
        unsafe { _mm512_sqrt_pd(a) }
    }
    /// -a: the sign bit flipped, as f64's negation.
    #[inline(always)]
    pub fn neg(a: Wide) -> Wide {
        unsafe {
            _mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(a),
                _mm512_set1_epi64(i64::MIN),
            ))
        }
    }
    /// x a + b, one rounding.
    #[inline(always)]
    pub fn mul_add(x: Wide, a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_fmadd_pd(x, a, b) }
    }
    /// `if b > a { b } else { a }`: maxpd(b, a) returns its second operand unless the first is
    /// greater (NaN and equal zeros included).
    #[inline(always)]
    pub fn max(a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_max_pd(b, a) }
    }
    /// `if b < a { b } else { a }`, as [`max`].
    #[inline(always)]
    pub fn min(a: Wide, b: Wide) -> Wide {
        unsafe { _mm512_min_pd(b, a) }
    }
    /// Per lane `yes` where x < limit (ordered: false for NaN), else `no`.
    #[inline(always)]
    pub fn select_below(x: Wide, limit: f64, yes: Wide, no: Wide) -> Wide {
        unsafe {
            let below = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(x, _mm512_set1_pd(limit));
            _mm512_mask_blend_pd(below, no, yes)
        }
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
