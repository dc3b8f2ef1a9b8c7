//! The Adam optimiser (Kingma & Ba 2015, Algorithm 1) on f64 master weights.

use super::kernel::F;

/// Adam's first-moment decay (the paper's default).
pub const BETA1: f64 = 0.9;
/// Adam's second-moment decay.
pub const BETA2: f64 = 0.999;
/// Adam's denominator guard.
pub const EPSILON: f64 = 1e-8;

/// Moment estimates and step count.
#[derive(Debug, Clone)]
pub(super) struct Adam {
    learning_rate: f64,
    m: Vec<f64>,
    v: Vec<f64>,
    beta1_t: f64,
    beta2_t: f64,
}

impl Adam {
    pub fn new(len: usize, learning_rate: f64) -> Adam {
        Adam {
            learning_rate,
            m: vec![0.0; len],
            v: vec![0.0; len],
            beta1_t: 1.0,
            beta2_t: 1.0,
        }
    }

    /// Changes the step size (a schedule); the moments are kept.
    pub fn set_learning_rate(&mut self, learning_rate: f64) {
        self.learning_rate = learning_rate;
    }

    /// One step: `params -= lr * m_hat / (sqrt(v_hat) + eps)`, with bias-corrected moments.
    /// The moments are f64; the step's square root and division are f32 (the step needs no
    /// more digits than the f32 gradient has, and f64's are the optimiser's slowest part),
    /// so every build gives the same bits.
    pub fn step(&mut self, params: &mut [f64], grad: &[F]) {
        self.beta1_t *= BETA1;
        self.beta2_t *= BETA2;
        let scale = self.learning_rate / (1.0 - self.beta1_t);
        let c2 = 1.0 / (1.0 - self.beta2_t);
        #[cfg(target_arch = "x86_64")]
        if crate::simd::Isa::widest() == crate::simd::Isa::Avx512 {
            // SAFETY: the CPU supports AVX-512 (the training kernel's build), checked just above.
            return unsafe { step_avx512(scale, c2, params, grad, &mut self.m, &mut self.v) };
        }
        step_any(scale, c2, params, grad, &mut self.m, &mut self.v);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn step_avx512(scale: f64, c2: f64, params: &mut [f64], grad: &[F], m: &mut [f64], v: &mut [f64]) {
    step_any(scale, c2, params, grad, m, v);
}

#[inline(always)]
fn step_any(scale: f64, c2: f64, params: &mut [f64], grad: &[F], m: &mut [f64], v: &mut [f64]) {
    for (((p, &g), m), v) in params.iter_mut().zip(grad).zip(m).zip(v) {
        let g = g as f64;
        *m = BETA1 * *m + (1.0 - BETA1) * g;
        *v = BETA2 * *v + (1.0 - BETA2) * g * g;
        let denominator = ((*v * c2) as F).sqrt() + EPSILON as F;
        *p -= ((scale * *m) as F / denominator) as f64;
    }
}
