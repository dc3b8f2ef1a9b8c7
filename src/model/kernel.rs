//! The training arithmetic: loss and gradient of a mini-batch, in the kernel's float type.
//!
//! One implementation for every network size (the direct model 12 -> H -> 3, the inverse
//! 2 -> H -> 6, the release model). Parameters live in one flat vector whose hidden-unit blocks
//! are padded to whole vectors of [`LANES`]: `[w1t (I x S, input-major), b1 (S), w2 (O x S,
//! output-major), b2 (O)]` with S the units rounded up to a multiple of [`LANES`] (a padded
//! unit's activation is forced to 0, so its weights get no gradient and stay 0).
//!
//! A batch is walked block by block of [`LANES`] hidden units: a block's weights stay in
//! registers while every row of the batch (up to [`CHUNK`] at a time) goes through it, so the
//! gradient of the block accumulates in registers too, rather than in memory row after row.
//! The forward pass stores the rows' activations for the backward pass. Sums are taken in a
//! fixed order and every operation is an IEEE operation on each lane (multiply-adds are fused
//! in every build, the exponential is a polynomial, see [`exp`]), so each build (one per
//! [`Isa`]: AVX-512, AVX2 + FMA, portable) gives the same bits and a run is reproducible bit
//! for bit.

use super::activation::Activation;
use crate::simd::Isa;

/// The float type of the training arithmetic. f32 doubles the SIMD width of f64 and is far
/// more precise than the gradient noise of a 64-row batch; the optimiser's state and the
/// master weights stay f64 (see `adam.rs`).
pub(super) type F = f32;

/// Hidden units handled together: one AVX-512 register of f32 (two AVX2 ones).
pub(super) const LANES: usize = 16;

/// Rows that go through a block together; a batch of more is walked in chunks of this many.
pub(super) const CHUNK: usize = 64;

type V = [F; LANES];

/// The network's sizes, and where each block of the flat parameter vector starts.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    pub inputs: usize,
    pub units: usize,
    pub outputs: usize,
}

impl Layout {
    /// The units rounded up to whole blocks: the length of each row of the parameter blocks.
    pub fn stride(self) -> usize {
        self.units.div_ceil(LANES) * LANES
    }
    pub fn len(self) -> usize {
        (self.inputs + 1 + self.outputs) * self.stride() + self.outputs
    }
    fn split(self, p: &[F]) -> (&[F], &[F], &[F], &[F]) {
        let s = self.stride();
        let (w1t, rest) = p.split_at(self.inputs * s);
        let (b1, rest) = rest.split_at(s);
        let (w2, b2) = rest.split_at(self.outputs * s);
        (w1t, b1, w2, b2)
    }
    /// Index of hidden weight (unit h, input i) in the flat vector.
    pub fn w1(self, h: usize, i: usize) -> usize {
        i * self.stride() + h
    }
    /// Index of hidden bias h.
    pub fn b1(self, h: usize) -> usize {
        self.inputs * self.stride() + h
    }
    /// Index of output weight (output o, unit h).
    pub fn w2(self, o: usize, h: usize) -> usize {
        (self.inputs + 1 + o) * self.stride() + h
    }
    /// Index of output bias o.
    pub fn b2(self, o: usize) -> usize {
        (self.inputs + 1 + self.outputs) * self.stride() + o
    }
}

/// Training data in the kernel's type, normalised, row-major (`inputs` then `outputs` numbers
/// per row).
pub(super) struct Data {
    pub inputs: usize,
    pub outputs: usize,
    pub x: Vec<F>,
    pub y: Vec<F>,
}

impl Data {
    /// Row r's inputs. A slice of the data's length rather than an array of `I`: known to
    /// hold exactly `I`, LLVM's SLP vectoriser would load them as one vector and spill the
    /// registers to take them apart.
    #[inline(always)]
    fn x(&self, r: usize) -> &[F] {
        &self.x[r * self.inputs..(r + 1) * self.inputs]
    }
    /// Row r's outputs (`O` = `outputs`).
    #[inline(always)]
    fn y<const O: usize>(&self, r: usize) -> &[F; O] {
        self.y[r * O..(r + 1) * O].try_into().unwrap()
    }
}

/// Scratch space for one chunk of rows: their activations, output sums and output errors.
pub(super) struct Scratch {
    /// Activations, row-major (`stride` per row).
    a: Vec<F>,
    /// Per row and output, the lane-wise partial sums of the output's dot product.
    sums: Vec<V>,
    /// Per row and output, the loss's derivative by the output.
    d: Vec<F>,
}

impl Scratch {
    pub fn new(layout: Layout) -> Scratch {
        Scratch {
            a: vec![0.0; CHUNK * layout.stride()],
            sums: vec![[0.0; LANES]; CHUNK * layout.outputs],
            d: vec![0.0; CHUNK * layout.outputs],
        }
    }
}

/// Calls the generic function with the activation's type as its last type parameter.
macro_rules! by_activation {
    ($activation:expr, $f:ident::<$($g:tt),*>($($arg:expr),*)) => {
        match $activation {
            Activation::Relu => $f::<$($g),*, Relu>($($arg),*),
            Activation::Tanh => $f::<$($g),*, Tanh>($($arg),*),
            Activation::Sigmoid => $f::<$($g),*, Sigmoid>($($arg),*),
        }
    };
}

/// Writes into `grad` the gradient of the batch's MSE (mean over rows and outputs) and returns
/// the batch's sum of squared errors.
pub(super) fn batch_gradient<const I: usize, const O: usize>(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    batch_gradient_on::<I, O>(
        Isa::widest(),
        layout,
        activation,
        params,
        data,
        rows,
        grad,
        scratch,
    )
}

/// [`batch_gradient`] on the given instruction set (which the CPU must support).
#[allow(clippy::too_many_arguments)]
pub(super) fn batch_gradient_on<const I: usize, const O: usize>(
    build: Isa,
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    assert!(layout.inputs == I && layout.outputs == O && data.inputs == I && data.outputs == O);
    let call = Call {
        layout,
        params,
        data,
        rows,
    };
    match build {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the caller picked a build the CPU supports.
        Isa::Avx512 => unsafe { gradient_avx512::<I, O>(activation, call, grad, scratch) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Isa::Avx2Fma => unsafe { gradient_avx2::<I, O>(activation, call, grad, scratch) },
        _ => by_activation!(activation, gradient::<I, O, 16>(call, grad, scratch)),
    }
}

/// The sum of squared errors over `rows` (no gradient).
pub(super) fn sum_squared_error<const I: usize, const O: usize>(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    scratch: &mut Scratch,
) -> f64 {
    sum_squared_error_on::<I, O>(
        Isa::widest(),
        layout,
        activation,
        params,
        data,
        rows,
        scratch,
    )
}

/// [`sum_squared_error`] on the given instruction set (which the CPU must support).
pub(super) fn sum_squared_error_on<const I: usize, const O: usize>(
    build: Isa,
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    scratch: &mut Scratch,
) -> f64 {
    assert!(layout.inputs == I && layout.outputs == O && data.inputs == I && data.outputs == O);
    let call = Call {
        layout,
        params,
        data,
        rows,
    };
    match build {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the caller picked a build the CPU supports.
        Isa::Avx512 => unsafe { loss_avx512::<I, O>(activation, call, scratch) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Isa::Avx2Fma => unsafe { loss_avx2::<I, O>(activation, call, scratch) },
        _ => by_activation!(activation, loss::<I, O, 16>(call, scratch)),
    }
}

/// What every kernel call reads.
#[derive(Clone, Copy)]
struct Call<'a> {
    layout: Layout,
    params: &'a [F],
    data: &'a Data,
    rows: &'a [usize],
}

// The same generic code compiled for each instruction set: blocks of 16 units as one register
// with AVX-512, as two passes of 8 with AVX2 (16 would spill the gradient's registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn gradient_avx512<const I: usize, const O: usize>(
    activation: Activation,
    call: Call<'_>,
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    by_activation!(activation, gradient::<I, O, 16>(call, grad, scratch))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn gradient_avx2<const I: usize, const O: usize>(
    activation: Activation,
    call: Call<'_>,
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    by_activation!(activation, gradient::<I, O, 8>(call, grad, scratch))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx2,fma")]
fn loss_avx512<const I: usize, const O: usize>(
    activation: Activation,
    call: Call<'_>,
    scratch: &mut Scratch,
) -> f64 {
    by_activation!(activation, loss::<I, O, 16>(call, scratch))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn loss_avx2<const I: usize, const O: usize>(
    activation: Activation,
    call: Call<'_>,
    scratch: &mut Scratch,
) -> f64 {
    by_activation!(activation, loss::<I, O, 8>(call, scratch))
}

/// The gradient and the sum of squared errors of `call.rows`, chunk by chunk, in blocks of
/// `L` units.
#[inline(always)]
fn gradient<const I: usize, const O: usize, const L: usize, A: Act>(
    call: Call<'_>,
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    let layout = call.layout;
    let s = layout.stride();
    grad.fill(0.0);
    let d_scale = 2.0 / (call.rows.len() * O) as F;
    let (_, _, w2, b2) = layout.split(call.params);
    let mut sse = 0.0f64;
    for chunk in call.rows.chunks(CHUNK) {
        forward::<I, O, L, A>(call, chunk, scratch);
        for (j, &r) in chunk.iter().enumerate() {
            let y = call.data.y::<O>(r);
            for o in 0..O {
                let e = b2[o] + sum_lanes(scratch.sums[j * O + o]) - y[o];
                sse += (e as f64) * (e as f64);
                let d = e * d_scale;
                scratch.d[j * O + o] = d;
                grad[layout.b2(o)] += d;
            }
        }
        for c in (0..s).step_by(L) {
            let wo: [[F; L]; O] = load_rows(w2, s, c);
            let mut g1 = [[0.0; L]; I];
            let mut gb = [0.0; L];
            let mut g2 = [[0.0; L]; O];
            for (j, &r) in chunk.iter().enumerate() {
                let x = call.data.x(r);
                let a: [F; L] = load(&scratch.a[j * s + c..]);
                let mut dz = [0.0; L];
                for o in 0..O {
                    let d = [scratch.d[j * O + o]; L];
                    dz = mul_add(d, wo[o], dz);
                    g2[o] = mul_add(d, a, g2[o]);
                }
                let dz = mul(dz, A::derivative(a));
                gb = add(gb, dz);
                for i in 0..I {
                    g1[i] = mul_add([x[i]; L], dz, g1[i]);
                }
            }
            for i in 0..I {
                add_into(&mut grad[layout.w1(c, i)..], g1[i]);
            }
            add_into(&mut grad[layout.b1(c)..], gb);
            for o in 0..O {
                add_into(&mut grad[layout.w2(o, c)..], g2[o]);
            }
        }
    }
    sse
}

/// The sum of squared errors of `call.rows`.
#[inline(always)]
fn loss<const I: usize, const O: usize, const L: usize, A: Act>(
    call: Call<'_>,
    scratch: &mut Scratch,
) -> f64 {
    let (_, _, _, b2) = call.layout.split(call.params);
    let mut sse = 0.0f64;
    for chunk in call.rows.chunks(CHUNK) {
        forward::<I, O, L, A>(call, chunk, scratch);
        for (j, &r) in chunk.iter().enumerate() {
            let y = call.data.y::<O>(r);
            for o in 0..O {
                let e = (b2[o] + sum_lanes(scratch.sums[j * O + o]) - y[o]) as f64;
                sse += e * e;
            }
        }
    }
    sse
}

/// The forward pass of up to [`CHUNK`] rows: each row's activations into `scratch.a` and its
/// outputs' lane-wise partial sums into `scratch.sums` (unit u adds to lane u mod 16, in the
/// order of the units, whatever `L`).
#[inline(always)]
fn forward<const I: usize, const O: usize, const L: usize, A: Act>(
    call: Call<'_>,
    rows: &[usize],
    scratch: &mut Scratch,
) {
    let layout = call.layout;
    let s = layout.stride();
    let (w1t, b1, w2, _) = layout.split(call.params);
    scratch.sums[..rows.len() * O].fill([0.0; LANES]);
    for c in (0..s).step_by(L) {
        let w: [[F; L]; I] = load_rows(w1t, s, c);
        let b: [F; L] = load(&b1[c..]);
        let wo: [[F; L]; O] = load_rows(w2, s, c);
        let valid = layout.units.saturating_sub(c);
        let lane = c % LANES;
        for (j, &r) in rows.iter().enumerate() {
            let x = call.data.x(r);
            let mut z = b;
            for i in 0..I {
                z = mul_add([x[i]; L], w[i], z);
            }
            let mut a = A::apply(z);
            if valid < L {
                // Padding: no activation, so no output and no gradient.
                a[valid..].fill(0.0);
            }
            scratch.a[j * s + c..j * s + c + L].copy_from_slice(&a);
            for (o, wo) in wo.iter().enumerate() {
                let sums = &mut scratch.sums[j * O + o][lane..lane + L];
                let next = mul_add(a, *wo, load(sums));
                sums.copy_from_slice(&next);
            }
        }
    }
}

/// The lanes summed in a fixed order (pairwise halves).
#[inline(always)]
fn sum_lanes(mut v: [F; LANES]) -> F {
    let mut n = LANES;
    while n > 1 {
        n /= 2;
        for k in 0..n {
            v[k] += v[k + n];
        }
    }
    v[0]
}

#[inline(always)]
fn load<const L: usize>(s: &[F]) -> [F; L] {
    s[..L].try_into().unwrap()
}

/// Units c..c+L of each of the R rows of a block of stride s.
#[inline(always)]
fn load_rows<const R: usize, const L: usize>(block: &[F], s: usize, c: usize) -> [[F; L]; R] {
    let mut rows = [[0.0; L]; R];
    for (i, row) in rows.iter_mut().enumerate() {
        *row = load(&block[i * s + c..]);
    }
    rows
}

#[inline(always)]
fn add_into<const L: usize>(s: &mut [F], v: [F; L]) {
    for (t, v) in s[..L].iter_mut().zip(v) {
        *t += v;
    }
}

#[inline(always)]
fn mul_add<const L: usize>(a: [F; L], b: [F; L], c: [F; L]) -> [F; L] {
    let mut r = c;
    for k in 0..L {
        r[k] = a[k].mul_add(b[k], r[k]);
    }
    r
}

#[inline(always)]
fn mul<const L: usize>(a: [F; L], b: [F; L]) -> [F; L] {
    let mut r = a;
    for k in 0..L {
        r[k] = a[k] * b[k];
    }
    r
}

#[inline(always)]
fn add<const L: usize>(a: [F; L], b: [F; L]) -> [F; L] {
    let mut r = a;
    for k in 0..L {
        r[k] = a[k] + b[k];
    }
    r
}

/// A hidden activation on a block of units, and its derivative in terms of its value.
trait Act {
    fn apply<const L: usize>(z: [F; L]) -> [F; L];
    fn derivative<const L: usize>(a: [F; L]) -> [F; L];
}

struct Relu;
struct Tanh;
struct Sigmoid;

// Loops rather than `map` with closures: a closure is not always inlined, and outside the
// build's target features a multiply-add is a call to libm's fmaf.
impl Act for Relu {
    #[inline(always)]
    fn apply<const L: usize>(z: [F; L]) -> [F; L] {
        let mut a = z;
        for k in 0..L {
            // A comparison rather than max(): it vectorises without NaN bookkeeping.
            a[k] = if z[k] > 0.0 { z[k] } else { 0.0 };
        }
        a
    }
    #[inline(always)]
    fn derivative<const L: usize>(a: [F; L]) -> [F; L] {
        let mut d = a;
        for k in 0..L {
            d[k] = if a[k] > 0.0 { 1.0 } else { 0.0 };
        }
        d
    }
}

impl Act for Tanh {
    /// tanh z = 1 - 2 / (e^2z + 1).
    #[inline(always)]
    fn apply<const L: usize>(z: [F; L]) -> [F; L] {
        let mut a = z;
        for k in 0..L {
            a[k] = 2.0 * z[k];
        }
        let e = exp(a);
        for k in 0..L {
            a[k] = 1.0 - 2.0 / (e[k] + 1.0);
        }
        a
    }
    #[inline(always)]
    fn derivative<const L: usize>(a: [F; L]) -> [F; L] {
        let mut d = a;
        for k in 0..L {
            d[k] = 1.0 - a[k] * a[k];
        }
        d
    }
}

impl Act for Sigmoid {
    #[inline(always)]
    fn apply<const L: usize>(z: [F; L]) -> [F; L] {
        let mut a = z;
        for k in 0..L {
            a[k] = -z[k];
        }
        let e = exp(a);
        for k in 0..L {
            a[k] = 1.0 / (1.0 + e[k]);
        }
        a
    }
    #[inline(always)]
    fn derivative<const L: usize>(a: [F; L]) -> [F; L] {
        let mut d = a;
        for k in 0..L {
            d[k] = a[k] * (1.0 - a[k]);
        }
        d
    }
}

/// e^x lane by lane, in arithmetic that vectorises (libm's expf is a call per number, a third
/// of the training's time): x = n ln 2 + r with |r| <= ln 2 / 2 (Cody and Waite's two-part
/// ln 2), e^r by Cephes' degree-7 polynomial (within 2 ulps of f32), 2^n built in the exponent
/// bits. x is clamped to [-87, 88], where e^x is a normal f32 (the activations are then exact
/// to f32's rounding: e^-87 next to 1 is nothing); NaN stays NaN.
#[inline(always)]
pub(super) fn exp<const L: usize>(x: [F; L]) -> [F; L] {
    // 1.5 * 2^23: adding it rounds x log2(e) to an integer, which then sits in the low bits.
    const ROUND: F = 12_582_912.0;
    const LN2_HI: F = 0.693_359_4;
    const LN2_LO: F = -2.121_944_4e-4;
    let mut out = x;
    for k in 0..L {
        let x = x[k].clamp(-87.0, 88.0);
        let t = x.mul_add(std::f32::consts::LOG2_E, ROUND);
        let n = t - ROUND;
        let r = (-n).mul_add(LN2_HI, x);
        let r = (-n).mul_add(LN2_LO, r);
        let mut p: F = 1.987_569_1e-4;
        p = p.mul_add(r, 1.398_199_9e-3);
        p = p.mul_add(r, 8.333_452e-3);
        p = p.mul_add(r, 4.166_579_6e-2);
        p = p.mul_add(r, 1.666_666_5e-1);
        p = p.mul_add(r, 0.5);
        let e = p.mul_add(r * r, r) + 1.0;
        let two_n = (t.to_bits().wrapping_sub(ROUND.to_bits()).wrapping_add(127)) << 23;
        out[k] = e * F::from_bits(two_n);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{INPUTS, OUTPUTS};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    fn random_case(
        inputs: usize,
        units: usize,
        outputs: usize,
        rows: usize,
        seed: u64,
    ) -> (Layout, Data, Vec<F>) {
        let layout = Layout {
            inputs,
            units,
            outputs,
        };
        let mut rng = StdRng::seed_from_u64(seed);
        let data = Data {
            inputs,
            outputs,
            x: (0..rows * inputs)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
            y: (0..rows * outputs)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect(),
        };
        // Weights of real units only (the padding stays 0, as training keeps it); biases away
        // from 0 keep ReLU kinks away from the finite-difference steps.
        let mut params = vec![0.0; layout.len()];
        for u in 0..units {
            for i in 0..inputs {
                params[layout.w1(u, i)] = rng.random_range(-0.8..0.8);
            }
            params[layout.b1(u)] = rng.random_range(-0.8..0.8);
            for o in 0..outputs {
                params[layout.w2(o, u)] = rng.random_range(-0.8..0.8);
            }
        }
        for o in 0..outputs {
            params[layout.b2(o)] = rng.random_range(-0.8..0.8);
        }
        (layout, data, params)
    }

    /// The analytic batch gradient against central differences of the batch loss, for every
    /// parameter, with a unit count that is no whole number of blocks.
    #[test]
    fn batch_gradient_matches_finite_differences() {
        // The direct model's shape and the inverse's (2 -> H -> 6).
        gradient_check::<INPUTS, OUTPUTS>();
        gradient_check::<2, 6>();
    }

    fn gradient_check<const I: usize, const O: usize>() {
        let rows = 10;
        let (layout, data, params) = random_case(I, 19, O, rows, 1);
        let batch: Vec<usize> = (0..rows).collect();
        let h = 1e-2f32;
        for activation in Activation::ALL {
            for build in Isa::available() {
                let mut scratch = Scratch::new(layout);
                let mut grad = vec![0.0; layout.len()];
                let sse = batch_gradient_on::<I, O>(
                    build,
                    layout,
                    activation,
                    &params,
                    &data,
                    &batch,
                    &mut grad,
                    &mut scratch,
                );
                let loss = |p: &[F], s: &mut Scratch| {
                    sum_squared_error_on::<I, O>(build, layout, activation, p, &data, &batch, s)
                        / (rows * O) as f64
                };
                assert!((sse / (rows * O) as f64 - loss(&params, &mut scratch)).abs() < 1e-5);
                let mut worst = 0.0f64;
                for u in 0..layout.units {
                    // A ReLU unit with a row on its kink within the step has no derivative
                    // there for the differences to find.
                    let on_kink = (0..rows).any(|r| {
                        let x = data.x(r);
                        let z: f64 = params[layout.b1(u)] as f64
                            + (0..I)
                                .map(|i| (params[layout.w1(u, i)] * x[i]) as f64)
                                .sum::<f64>();
                        z.abs() < 4.0 * h as f64
                    });
                    if activation == Activation::Relu && on_kink {
                        continue;
                    }
                    let mut indices: Vec<usize> = (0..I).map(|i| layout.w1(u, i)).collect();
                    indices.push(layout.b1(u));
                    indices.extend((0..O).map(|o| layout.w2(o, u)));
                    for k in indices {
                        let (mut up, mut down) = (params.clone(), params.clone());
                        up[k] += h;
                        down[k] -= h;
                        let fd = (loss(&up, &mut scratch) - loss(&down, &mut scratch))
                            / (2.0 * h as f64);
                        worst = worst.max((fd - grad[k] as f64).abs());
                    }
                }
                for o in 0..O {
                    let k = layout.b2(o);
                    let (mut up, mut down) = (params.clone(), params.clone());
                    up[k] += h;
                    down[k] -= h;
                    let fd =
                        (loss(&up, &mut scratch) - loss(&down, &mut scratch)) / (2.0 * h as f64);
                    worst = worst.max((fd - grad[k] as f64).abs());
                }
                // f32 arithmetic and a 1e-2 step: agreement to 1e-3 separates right from wrong
                // (a wrong term or factor is off by the gradient's own size, ~0.1).
                assert!(
                    worst < 1e-3,
                    "{activation} {build:?}: worst gradient error {worst}"
                );
                // The padding's weights get no gradient, so they stay 0.
                for u in layout.units..layout.stride() {
                    assert_eq!(grad[layout.b1(u)], 0.0);
                    for o in 0..O {
                        assert_eq!(grad[layout.w2(o, u)], 0.0, "{activation} {build:?}");
                    }
                    for i in 0..I {
                        assert_eq!(grad[layout.w1(u, i)], 0.0);
                    }
                }
            }
        }
    }

    /// Every build this CPU has gives the same bits, for a batch of more than one chunk and a
    /// unit count that is no whole number of blocks.
    #[test]
    fn simd_builds_agree_bit_for_bit() {
        let rows = CHUNK + 6;
        let (layout, data, params) = random_case(INPUTS, 64 + 5, OUTPUTS, rows, 2);
        let batch: Vec<usize> = (0..rows).rev().collect();
        let builds = Isa::available();
        eprintln!("kernel builds: {builds:?}");
        for activation in Activation::ALL {
            let mut results = Vec::new();
            for &build in &builds {
                let mut scratch = Scratch::new(layout);
                let mut grad = vec![0.0; layout.len()];
                let sse = batch_gradient_on::<INPUTS, OUTPUTS>(
                    build,
                    layout,
                    activation,
                    &params,
                    &data,
                    &batch,
                    &mut grad,
                    &mut scratch,
                );
                let loss = sum_squared_error_on::<INPUTS, OUTPUTS>(
                    build,
                    layout,
                    activation,
                    &params,
                    &data,
                    &batch,
                    &mut scratch,
                );
                let bits: Vec<u32> = grad.iter().map(|g| g.to_bits()).collect();
                results.push((sse.to_bits(), loss.to_bits(), bits));
            }
            assert!(
                results.windows(2).all(|w| w[0] == w[1]),
                "{activation}: builds {builds:?} differ"
            );
        }
    }

    /// The exponential against f64's over the clamped range, in ulps of the f32 result, and at
    /// the edges (clamped, never infinite or zero; NaN stays NaN).
    #[test]
    fn exp_is_within_two_ulps() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x <= 88.0 {
            let xs: [F; 16] = std::array::from_fn(|k| x + k as F * 0.000_37);
            for (x, e) in xs.iter().zip(exp(xs)) {
                let exact = (*x as f64).exp();
                let ulp = (exact as F).abs() * F::EPSILON;
                worst = worst.max((e as f64 - exact).abs() / ulp as f64);
            }
            x += 0.0137;
        }
        assert!(worst <= 2.0, "worst error {worst} ulps");
        let edges = exp([
            -1e30,
            -100.0,
            100.0,
            f32::INFINITY,
            f32::NAN,
            0.0,
            1.0,
            -1.0,
        ]);
        assert!(edges[..4].iter().all(|e| e.is_finite() && *e > 0.0));
        assert!(edges[4].is_nan());
        assert_eq!(edges[5], 1.0);
        assert!((edges[6] as f64 - 1f64.exp()).abs() < 3e-7);
        assert!((edges[7] as f64 - (-1f64).exp()).abs() < 1e-7);
    }
}
