//! The training arithmetic: loss and gradient of a mini-batch, in the kernel's float type.
//!
//! One implementation for every network size (the direct model 12 -> H -> 3, the inverse
//! 2 -> H -> 6). Parameters live in one flat vector, laid out so that every inner loop runs
//! over the hidden units, contiguous in memory, and vectorises: `[w1t (I x H, input-major),
//! b1 (H), w2 (O x H, output-major), b2 (O)]`. The batch is walked row by row, so the only
//! per-row state is one hidden-layer vector. Sums are taken in a fixed order, so a run is
//! reproducible bit for bit.

use super::activation::Activation;

/// The float type of the training arithmetic. f32 doubles the SIMD width of f64 and is far
/// more precise than the gradient noise of a 64-row batch; the optimiser's state and the
/// master weights stay f64 (see `adam.rs`).
pub(super) type F = f32;

/// The network's sizes, and where each block of the flat parameter vector starts.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    pub inputs: usize,
    pub units: usize,
    pub outputs: usize,
}

impl Layout {
    pub fn len(self) -> usize {
        (self.inputs + 1 + self.outputs) * self.units + self.outputs
    }
    fn split(self, p: &[F]) -> (&[F], &[F], &[F], &[F]) {
        let h = self.units;
        let (w1t, rest) = p.split_at(self.inputs * h);
        let (b1, rest) = rest.split_at(h);
        let (w2, b2) = rest.split_at(self.outputs * h);
        (w1t, b1, w2, b2)
    }
    fn split_mut(self, p: &mut [F]) -> (&mut [F], &mut [F], &mut [F], &mut [F]) {
        let h = self.units;
        let (w1t, rest) = p.split_at_mut(self.inputs * h);
        let (b1, rest) = rest.split_at_mut(h);
        let (w2, b2) = rest.split_at_mut(self.outputs * h);
        (w1t, b1, w2, b2)
    }
    /// Index of hidden weight (unit h, input i) in the flat vector.
    pub fn w1(self, h: usize, i: usize) -> usize {
        i * self.units + h
    }
    /// Index of hidden bias h.
    pub fn b1(self, h: usize) -> usize {
        self.inputs * self.units + h
    }
    /// Index of output weight (output o, unit h).
    pub fn w2(self, o: usize, h: usize) -> usize {
        (self.inputs + 1 + o) * self.units + h
    }
    /// Index of output bias o.
    pub fn b2(self, o: usize) -> usize {
        (self.inputs + 1 + self.outputs) * self.units + o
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
    fn x(&self, r: usize) -> &[F] {
        &self.x[r * self.inputs..(r + 1) * self.inputs]
    }
    fn y(&self, r: usize) -> &[F] {
        &self.y[r * self.outputs..(r + 1) * self.outputs]
    }
}

/// Scratch space for one row: its hidden layer and its output errors.
pub(super) struct Scratch {
    a: Vec<F>,
    d: Vec<F>,
}

impl Scratch {
    pub fn new(layout: Layout) -> Scratch {
        Scratch {
            a: vec![0.0; layout.units],
            d: vec![0.0; layout.outputs],
        }
    }
}

/// Hidden units handled together, held in registers (two AVX or four SSE vectors of f32).
const BLOCK: usize = 16;

/// Writes into `grad` the gradient of the batch's MSE (mean over rows and outputs) and returns
/// the batch's sum of squared errors.
pub(super) fn batch_gradient(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe {
            batch_gradient_avx2(layout, activation, params, data, rows, grad, scratch)
        };
    }
    batch_gradient_any(layout, activation, params, data, rows, grad, scratch)
}

/// The sum of squared errors over `rows` (no gradient).
pub(super) fn sum_squared_error(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    scratch: &mut Scratch,
) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU supports AVX2, checked just above.
        return unsafe { sum_squared_error_avx2(layout, activation, params, data, rows, scratch) };
    }
    sum_squared_error_any(layout, activation, params, data, rows, scratch)
}

// The same code compiled for AVX2: every operation is lane-wise or a sum in a fixed order (no
// fused multiply-add: Rust never contracts), so both builds give identical bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn batch_gradient_avx2(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    batch_gradient_any(layout, activation, params, data, rows, grad, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sum_squared_error_avx2(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    scratch: &mut Scratch,
) -> f64 {
    sum_squared_error_any(layout, activation, params, data, rows, scratch)
}

#[inline(always)]
fn batch_gradient_any(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    grad: &mut [F],
    scratch: &mut Scratch,
) -> f64 {
    let (w1t, b1, w2, b2) = layout.split(params);
    grad.fill(0.0);
    let (gw1t, gb1, gw2, gb2) = layout.split_mut(grad);
    let h = layout.units;
    let d_scale = 2.0 / (rows.len() * layout.outputs) as F;
    let mut sse = 0.0f64;
    let a = &mut scratch.a[..];
    let d = &mut scratch.d[..];
    for &r in rows {
        let x = data.x(r);
        let y = data.y(r);
        hidden_forward(activation, w1t, b1, x, a, h);
        for o in 0..layout.outputs {
            let e = b2[o] + dot(a, &w2[o * h..(o + 1) * h]) - y[o];
            sse += (e as f64) * (e as f64);
            d[o] = e * d_scale;
            gb2[o] += d[o];
        }
        let full = h - h % BLOCK;
        for c in (0..full).step_by(BLOCK) {
            backward_block::<BLOCK>(activation, w2, x, a, d, c, h, gw1t, gb1, gw2);
        }
        for c in full..h {
            backward_block::<1>(activation, w2, x, a, d, c, h, gw1t, gb1, gw2);
        }
    }
    sse
}

#[inline(always)]
fn sum_squared_error_any(
    layout: Layout,
    activation: Activation,
    params: &[F],
    data: &Data,
    rows: &[usize],
    scratch: &mut Scratch,
) -> f64 {
    let (w1t, b1, w2, b2) = layout.split(params);
    let h = layout.units;
    let a = &mut scratch.a[..];
    let mut sse = 0.0f64;
    for &r in rows {
        hidden_forward(activation, w1t, b1, data.x(r), a, h);
        let y = data.y(r);
        for o in 0..layout.outputs {
            let e = (b2[o] + dot(a, &w2[o * h..(o + 1) * h]) - y[o]) as f64;
            sse += e * e;
        }
    }
    sse
}

/// a = activation(b1 + W1 x) for one row, blocks of units at a time.
#[inline(always)]
fn hidden_forward(activation: Activation, w1t: &[F], b1: &[F], x: &[F], a: &mut [F], h: usize) {
    let full = h - h % BLOCK;
    for c in (0..full).step_by(BLOCK) {
        forward_block::<BLOCK>(activation, w1t, b1, x, a, c, h);
    }
    for c in full..h {
        forward_block::<1>(activation, w1t, b1, x, a, c, h);
    }
}

/// Units c..c+W: the pre-activation accumulates input by input in registers, then activates.
#[inline(always)]
fn forward_block<const W: usize>(
    activation: Activation,
    w1t: &[F],
    b1: &[F],
    x: &[F],
    a: &mut [F],
    c: usize,
    h: usize,
) {
    let mut z: [F; W] = b1[c..c + W].try_into().unwrap();
    for (i, &xi) in x.iter().enumerate() {
        let w = &w1t[i * h + c..i * h + c + W];
        for k in 0..W {
            z[k] += xi * w[k];
        }
    }
    let out = &mut a[c..c + W];
    for k in 0..W {
        out[k] = activate(activation, z[k]);
    }
}

/// Units c..c+W of one row: the error reaching them and their share of the gradient.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn backward_block<const W: usize>(
    activation: Activation,
    w2: &[F],
    x: &[F],
    a: &[F],
    d: &[F],
    c: usize,
    h: usize,
    gw1t: &mut [F],
    gb1: &mut [F],
    gw2: &mut [F],
) {
    let a: [F; W] = a[c..c + W].try_into().unwrap();
    let mut dz = [0.0 as F; W];
    for (o, &d_o) in d.iter().enumerate() {
        let w = &w2[o * h + c..o * h + c + W];
        let g = &mut gw2[o * h + c..o * h + c + W];
        for k in 0..W {
            dz[k] += d_o * w[k];
            g[k] += d_o * a[k];
        }
    }
    for k in 0..W {
        dz[k] *= derivative(activation, a[k]);
    }
    let gb = &mut gb1[c..c + W];
    for k in 0..W {
        gb[k] += dz[k];
    }
    for (i, &xi) in x.iter().enumerate() {
        let g = &mut gw1t[i * h + c..i * h + c + W];
        for k in 0..W {
            g[k] += xi * dz[k];
        }
    }
}

#[inline(always)]
fn activate(activation: Activation, z: F) -> F {
    match activation {
        // A comparison rather than max(): it vectorises without NaN bookkeeping.
        Activation::Relu => {
            if z > 0.0 {
                z
            } else {
                0.0
            }
        }
        // Through exp, which is several times faster than libm's tanhf; the absolute error
        // stays at f32 rounding level (e^2z overflowing to infinity gives exactly 1).
        Activation::Tanh => 1.0 - 2.0 / ((2.0 * z).exp() + 1.0),
        Activation::Sigmoid => 1.0 / (1.0 + (-z).exp()),
    }
}

/// The activation's derivative, written in terms of its value a.
#[inline(always)]
fn derivative(activation: Activation, a: F) -> F {
    match activation {
        Activation::Relu => {
            if a > 0.0 {
                1.0
            } else {
                0.0
            }
        }
        Activation::Tanh => 1.0 - a * a,
        Activation::Sigmoid => a * (1.0 - a),
    }
}

/// x . y with eight interleaved partial sums (so it vectorises) combined in a fixed order.
#[inline(always)]
fn dot(x: &[F], y: &[F]) -> F {
    const L: usize = 8;
    let mut acc = [0.0 as F; L];
    let xc = x.chunks_exact(L);
    let yc = y.chunks_exact(L);
    let tail: F = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(a, b)| a * b)
        .sum();
    for (cx, cy) in xc.zip(yc) {
        for k in 0..L {
            acc[k] += cx[k] * cy[k];
        }
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{INPUTS, OUTPUTS};
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// The analytic batch gradient against central differences of the batch loss, for every
    /// parameter, with a unit count that exercises both the 16-unit blocks and the remainder.
    #[test]
    fn batch_gradient_matches_finite_differences() {
        // The direct model's shape and the inverse's (2 -> H -> 6).
        for (inputs, outputs) in [(INPUTS, OUTPUTS), (2, 6)] {
            gradient_check(inputs, outputs);
        }
    }

    fn gradient_check(inputs: usize, outputs: usize) {
        let layout = Layout {
            inputs,
            units: 19,
            outputs,
        };
        let mut rng = StdRng::seed_from_u64(1);
        let rows = 10;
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
        let batch: Vec<usize> = (0..rows).collect();
        for activation in Activation::ALL {
            // Biases away from 0 keep ReLU kinks away from the finite-difference steps.
            let params: Vec<F> = (0..layout.len())
                .map(|_| rng.random_range(-0.8..0.8))
                .collect();
            let mut scratch = Scratch::new(layout);
            let mut grad = vec![0.0; layout.len()];
            let sse = batch_gradient(
                layout,
                activation,
                &params,
                &data,
                &batch,
                &mut grad,
                &mut scratch,
            );
            let loss = |p: &[F], s: &mut Scratch| {
                sum_squared_error(layout, activation, p, &data, &batch, s) / (rows * outputs) as f64
            };
            assert!((sse / (rows * outputs) as f64 - loss(&params, &mut scratch)).abs() < 1e-5);
            let h = 1e-2f32;
            let mut worst = 0.0f64;
            for k in 0..layout.len() {
                let (mut up, mut down) = (params.clone(), params.clone());
                up[k] += h;
                down[k] -= h;
                let fd = (loss(&up, &mut scratch) - loss(&down, &mut scratch)) / (2.0 * h as f64);
                worst = worst.max((fd - grad[k] as f64).abs());
            }
            // f32 arithmetic and a 1e-2 step: agreement to 1e-3 separates right from wrong
            // (a wrong term or factor is off by the gradient's own size, ~0.1).
            assert!(worst < 1e-3, "{activation}: worst gradient error {worst}");
        }
    }

    /// The AVX2 build and the baseline build of the same code give the same bits (on a CPU
    /// without AVX2 both calls take the baseline path and the test is trivially true).
    #[test]
    fn simd_builds_agree_bit_for_bit() {
        let layout = Layout {
            inputs: INPUTS,
            units: 64 + 5,
            outputs: OUTPUTS,
        };
        let mut rng = StdRng::seed_from_u64(2);
        let rows = 70;
        let data = Data {
            inputs: INPUTS,
            outputs: OUTPUTS,
            x: (0..rows * INPUTS)
                .map(|_| rng.random_range(-2.0..2.0))
                .collect(),
            y: (0..rows * OUTPUTS)
                .map(|_| rng.random_range(-2.0..2.0))
                .collect(),
        };
        let batch: Vec<usize> = (0..rows).rev().collect();
        let params: Vec<F> = (0..layout.len())
            .map(|_| rng.random_range(-0.5..0.5))
            .collect();
        for activation in Activation::ALL {
            let mut scratch = Scratch::new(layout);
            let (mut g1, mut g2) = (vec![0.0; layout.len()], vec![0.0; layout.len()]);
            let s1 = batch_gradient(
                layout,
                activation,
                &params,
                &data,
                &batch,
                &mut g1,
                &mut scratch,
            );
            let s2 = batch_gradient_any(
                layout,
                activation,
                &params,
                &data,
                &batch,
                &mut g2,
                &mut scratch,
            );
            assert_eq!(s1.to_bits(), s2.to_bits());
            assert!(g1.iter().zip(&g2).all(|(a, b)| a.to_bits() == b.to_bits()));
            let e1 = sum_squared_error(layout, activation, &params, &data, &batch, &mut scratch);
            let e2 =
                sum_squared_error_any(layout, activation, &params, &data, &batch, &mut scratch);
            assert_eq!(e1.to_bits(), e2.to_bits());
        }
    }
}
