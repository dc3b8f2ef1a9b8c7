//! Fast inference for the solver: a network's outputs (the landing point, or the release
//! state) and their Jacobian with respect to tau.

use super::activation::Activation;
use super::mlp::Model;
use super::network::Network;
use super::{INPUTS, OUTPUTS, TAU};

/// One hidden unit's numbers packed together, so one pass over memory serves value and Jacobian.
#[derive(Debug, Clone)]
struct Unit<const O: usize> {
    /// Weights from the 12 normalised inputs.
    w: [f64; INPUTS],
    bias: f64,
    /// Weights to the O (normalised) outputs.
    out: [f64; O],
    /// d(pre-activation)/d(tau_j) through both halves of the input:
    /// input = (-tau, tau), so it is w[6 + j] / scale[6 + j] - w[j] / scale[j].
    dz_dtau: [f64; TAU],
}

/// A network from the 12 actuation inputs to `O` outputs laid out for fast, allocation-free
/// evaluation (build once, call many times): the direct model's landing point (`O` = 3, the
/// default) or the release model's release state (`O` = 6).
///
/// Values are bit-identical to [`Model::predict`]: the sums are taken in the same order.
#[derive(Debug, Clone)]
pub struct Predictor<const O: usize = OUTPUTS> {
    activation: Activation,
    in_shift: [f64; INPUTS],
    in_scale: [f64; INPUTS],
    out_bias: [f64; O],
    out_shift: [f64; O],
    out_scale: [f64; O],
    units: Vec<Unit<O>>,
}

impl Predictor {
    /// Lays out a model (which must be valid, see [`Model::validate`]; loaded models are).
    pub fn new(model: &Model) -> Predictor {
        Predictor::of_network(&model.network)
    }

    /// The 12 inputs for the forward actuation `tau`: (tau_ru, tau) with tau_ru = -tau.
    pub fn input_for_tau(tau: &[f64; TAU]) -> [f64; INPUTS] {
        std::array::from_fn(|i| if i < TAU { -tau[i] } else { tau[i - TAU] })
    }
}

impl<const O: usize> Predictor<O> {
    /// Lays out a valid network of 12 inputs and `O` outputs.
    pub fn of_network(model: &Network) -> Predictor<O> {
        let inn = &model.input_normalization;
        let outn = &model.output_normalization;
        let in_scale: [f64; INPUTS] = std::array::from_fn(|i| inn.scale[i]);
        let units = (0..model.units())
            .map(|h| {
                let w: [f64; INPUTS] = std::array::from_fn(|i| model.hidden.row(h)[i]);
                Unit {
                    w,
                    bias: model.hidden.bias[h],
                    out: std::array::from_fn(|o| model.output.row(o)[h]),
                    dz_dtau: std::array::from_fn(|j| {
                        w[TAU + j] / in_scale[TAU + j] - w[j] / in_scale[j]
                    }),
                }
            })
            .collect();
        Predictor {
            activation: model.activation,
            in_shift: std::array::from_fn(|i| inn.shift[i]),
            in_scale,
            out_bias: std::array::from_fn(|o| model.output.bias[o]),
            out_shift: std::array::from_fn(|o| outn.shift[o]),
            out_scale: std::array::from_fn(|o| outn.scale[o]),
            units,
        }
    }

    /// The predicted outputs for the 12 inputs.
    pub fn predict(&self, input: &[f64; INPUTS]) -> [f64; O] {
        let x = self.normalize(input);
        let mut out = self.out_bias;
        for u in &self.units {
            let a = self.activation.apply(pre_activation(u, &x));
            for (out_o, w) in out.iter_mut().zip(u.out) {
                *out_o += w * a;
            }
        }
        self.denormalize(out)
    }

    /// The predicted outputs for the forward actuation `tau` (tau_ru = -tau).
    pub fn predict_tau(&self, tau: &[f64; TAU]) -> [f64; O] {
        self.predict(&Predictor::input_for_tau(tau))
    }

    /// The predicted outputs for `tau` (tau_ru = -tau) and their Jacobian
    /// `jacobian[o][j] = d output_o / d tau_j`, counting both the run-up and the forward half
    /// of the input. No allocation; about a microsecond for 64 units.
    pub fn predict_with_jacobian(&self, tau: &[f64; TAU]) -> ([f64; O], [[f64; TAU]; O]) {
        let x = self.normalize(&Predictor::input_for_tau(tau));
        let mut out = self.out_bias;
        let mut jac = [[0.0; TAU]; O];
        for u in &self.units {
            let (a, da) = self.activation.apply_with_derivative(pre_activation(u, &x));
            for (out_o, w) in out.iter_mut().zip(u.out) {
                *out_o += w * a;
            }
            // An inactive ReLU unit contributes nothing to the Jacobian.
            if da != 0.0 {
                for (row, w) in jac.iter_mut().zip(u.out) {
                    let c = w * da;
                    for (j, g) in row.iter_mut().zip(u.dz_dtau) {
                        *j += c * g;
                    }
                }
            }
        }
        for (row, s) in jac.iter_mut().zip(self.out_scale) {
            for v in row {
                *v *= s;
            }
        }
        (self.denormalize(out), jac)
    }

    #[inline]
    fn normalize(&self, input: &[f64; INPUTS]) -> [f64; INPUTS] {
        std::array::from_fn(|i| (input[i] - self.in_shift[i]) / self.in_scale[i])
    }

    #[inline]
    fn denormalize(&self, out: [f64; O]) -> [f64; O] {
        std::array::from_fn(|o| out[o] * self.out_scale[o] + self.out_shift[o])
    }
}

/// bias + w . x, summed in input order (the order [`Model::predict`] uses).
#[inline]
fn pre_activation<const O: usize>(u: &Unit<O>, x: &[f64; INPUTS]) -> f64 {
    let mut z = u.bias;
    for (w, xi) in u.w.iter().zip(x) {
        z += w * xi;
    }
    z
}
