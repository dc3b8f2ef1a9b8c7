//! The direct model: normalised inputs -> one hidden layer -> linear outputs -> de-normalised.

use super::activation::Activation;
use super::normalization::Normalization;
use super::{INPUTS, OUTPUTS};
use crate::error::{Error, Result};

/// A fully connected layer: `out = weights * in + bias`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    /// Number of inputs.
    pub inputs: usize,
    /// Number of outputs.
    pub outputs: usize,
    /// Row-major, `outputs` rows of `inputs` numbers (the file's layout).
    pub weights: Vec<f64>,
    /// One per output.
    pub bias: Vec<f64>,
}

impl Dense {
    /// A layer of zeros.
    pub fn zeros(inputs: usize, outputs: usize) -> Dense {
        Dense {
            inputs,
            outputs,
            weights: vec![0.0; inputs * outputs],
            bias: vec![0.0; outputs],
        }
    }

    /// Row `o` of the weights (the weights into output `o`).
    pub fn row(&self, o: usize) -> &[f64] {
        &self.weights[o * self.inputs..(o + 1) * self.inputs]
    }
}

/// Which data a model was trained on (the dataset path and its sidecar checksum).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TrainedOn {
    /// The dataset path as given to `train`.
    pub data: String,
    /// The dataset's row checksum from its sidecar.
    pub checksum: String,
}

/// Held-out landing errors, in millimetres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Mean Euclidean distance between predicted and true landing points on the test rows.
    pub test_mean_mm: f64,
    /// Largest such distance.
    pub test_max_mm: f64,
}

/// Why training stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The validation loss did not improve for `patience` epochs.
    Patience,
    /// `max_epochs` were run.
    MaxEpochs,
    /// The stop flag was raised from outside (e.g. Ctrl-C).
    Interrupted,
}

impl StopReason {
    /// The name written in model files.
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Patience => "patience",
            StopReason::MaxEpochs => "max_epochs",
            StopReason::Interrupted => "interrupted",
        }
    }
}

/// How a model was trained: the configuration and what happened (the file's `training` object).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingInfo {
    /// The configuration used.
    pub config: super::train::TrainConfig,
    /// Rows used for the gradient steps.
    pub train_rows: usize,
    /// Rows held out for early stopping.
    pub validation_rows: usize,
    /// Epochs run.
    pub epochs: usize,
    /// The epoch (1-based) whose weights were kept.
    pub best_epoch: usize,
    /// Validation MSE (on z-scored outputs) of the kept weights.
    pub best_validation_loss: f64,
    /// Why training stopped.
    pub stop_reason: StopReason,
    /// Wall-clock seconds of the training loop.
    pub seconds: f64,
}

/// The direct model from the 12 actuation numbers (tau_ru, tau) to the landing point (x, y, z).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The hidden layer's activation.
    pub activation: Activation,
    /// Normalisation of the 12 inputs.
    pub input_normalization: Normalization,
    /// Normalisation of the 3 outputs (z-score when trained here).
    pub output_normalization: Normalization,
    /// Inputs -> hidden units.
    pub hidden: Dense,
    /// Hidden units -> outputs (linear).
    pub output: Dense,
    /// The data it was trained on; required to save.
    pub trained_on: Option<TrainedOn>,
    /// Held-out errors; required to save.
    pub metrics: Option<Metrics>,
    /// How it was trained (optional in files).
    pub training: Option<TrainingInfo>,
    /// The ground region its training data covers (the file's `workspace` object): lets the
    /// solver tell a reachable goal from an unreachable one without the dataset.
    pub workspace: Option<crate::dataset::workspace::ReachableRegion>,
}

impl Model {
    /// Number of hidden units.
    pub fn units(&self) -> usize {
        self.hidden.outputs
    }

    /// The predicted landing point for the 12 inputs (tau_ru a1..b3, tau a1..b3).
    ///
    /// Allocation-free; [`super::Predictor`] gives bit-identical values (same summation order)
    /// plus the Jacobian.
    pub fn predict(&self, input: &[f64; INPUTS]) -> [f64; OUTPUTS] {
        forward(
            self.activation,
            &self.input_normalization,
            &self.output_normalization,
            &self.hidden,
            &self.output,
            input,
        )
    }

    /// The ensemble of `members` as one network: its prediction is the mean of theirs. With
    /// one normalisation and one activation, (1/K) sum_k (W2_k s(W1_k x + b1_k) + b2_k) is a
    /// single hidden layer of the stacked rows W1_k, b1_k, read out by the side-by-side W2_k / K,
    /// plus the mean b2. Refuses members that differ in normalisation or activation. The
    /// result has no metrics, provenance or workspace; the first member's training record.
    pub fn average(members: &[Model]) -> Result<Model> {
        let first = members
            .first()
            .ok_or_else(|| Error::new("ensemble: no members"))?;
        for (k, m) in members.iter().enumerate().skip(1) {
            if m.activation != first.activation {
                return Err(Error::new(format!(
                    "ensemble: member {k} uses {} but member 0 {}",
                    m.activation.name(),
                    first.activation.name()
                )));
            }
            if m.input_normalization != first.input_normalization
                || m.output_normalization != first.output_normalization
            {
                return Err(Error::new(format!(
                    "ensemble: member {k} normalises differently from member 0 (trained on other rows?)"
                )));
            }
        }
        let k = members.len() as f64;
        let units: usize = members.iter().map(Model::units).sum();
        let mut hidden = Dense::zeros(INPUTS, units);
        let mut output = Dense::zeros(units, OUTPUTS);
        let mut offset = 0;
        for m in members {
            let n = m.units();
            hidden.weights[offset * INPUTS..(offset + n) * INPUTS]
                .copy_from_slice(&m.hidden.weights);
            hidden.bias[offset..offset + n].copy_from_slice(&m.hidden.bias);
            for o in 0..OUTPUTS {
                for h in 0..n {
                    output.weights[o * units + offset + h] = m.output.weights[o * n + h] / k;
                }
                output.bias[o] += m.output.bias[o] / k;
            }
            offset += n;
        }
        Ok(Model {
            activation: first.activation,
            input_normalization: first.input_normalization.clone(),
            output_normalization: first.output_normalization.clone(),
            hidden,
            output,
            trained_on: None,
            metrics: None,
            training: first.training.clone(),
            workspace: None,
        })
    }

    /// Checks sizes, finiteness and non-zero scales; the message names the field and the reason.
    pub fn validate(&self) -> Result<()> {
        check_normalization("input_normalization", &self.input_normalization, INPUTS)?;
        check_normalization("output_normalization", &self.output_normalization, OUTPUTS)?;
        let units = self.hidden.outputs;
        if units == 0 {
            return Err(Error::new("layers[0]: the hidden layer has no units"));
        }
        check_dense("layers[0]", &self.hidden, INPUTS, units)?;
        check_dense("layers[1]", &self.output, units, OUTPUTS)?;
        if let Some(m) = &self.metrics {
            for (name, v) in [
                ("test_mean_mm", m.test_mean_mm),
                ("test_max_mm", m.test_max_mm),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::new(format!(
                        "metrics.{name}: must be a finite number >= 0, got {v}"
                    )));
                }
            }
        }
        Ok(())
    }
}

/// The network of any size in f64: normalise, hidden layer, linear output layer, de-normalise.
/// Shared by the direct and the inverse model (the sizes must fit: see [`check_dense`]).
pub(super) fn forward<const I: usize, const O: usize>(
    activation: Activation,
    input_normalization: &Normalization,
    output_normalization: &Normalization,
    hidden: &Dense,
    output: &Dense,
    input: &[f64; I],
) -> [f64; O] {
    let x = input_normalization.normalize_row(input);
    let mut out = [0.0; O];
    out.copy_from_slice(&output.bias);
    for h in 0..hidden.outputs {
        let mut z = hidden.bias[h];
        for (w, xi) in hidden.row(h).iter().zip(&x) {
            z += w * xi;
        }
        let a = activation.apply(z);
        for (o, out_o) in out.iter_mut().enumerate() {
            *out_o += output.weights[o * output.inputs + h] * a;
        }
    }
    output_normalization.denormalize_row(&out)
}

pub(super) fn check_normalization(field: &str, n: &Normalization, len: usize) -> Result<()> {
    for (part, v) in [("shift", &n.shift), ("scale", &n.scale)] {
        if v.len() != len {
            return Err(Error::new(format!(
                "{field}.{part}: expected {len} numbers, got {}",
                v.len()
            )));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::new(format!(
                "{field}.{part}[{i}]: not a finite number ({})",
                v[i]
            )));
        }
    }
    if let Some(i) = n.scale.iter().position(|&x| x <= 0.0) {
        return Err(Error::new(format!(
            "{field}.scale[{i}]: must be > 0, got {}",
            n.scale[i]
        )));
    }
    Ok(())
}

pub(super) fn check_dense(field: &str, d: &Dense, inputs: usize, outputs: usize) -> Result<()> {
    if d.inputs != inputs || d.outputs != outputs {
        return Err(Error::new(format!(
            "{field}: expected {outputs} rows of {inputs} weights, got {} rows of {}",
            d.outputs, d.inputs
        )));
    }
    if d.weights.len() != inputs * outputs || d.bias.len() != outputs {
        return Err(Error::new(format!(
            "{field}: {} weights and {} biases do not fit {outputs} x {inputs}",
            d.weights.len(),
            d.bias.len()
        )));
    }
    if let Some(k) = d.weights.iter().position(|x| !x.is_finite()) {
        return Err(Error::new(format!(
            "{field}.weights[{}][{}]: not a finite number ({})",
            k / inputs,
            k % inputs,
            d.weights[k]
        )));
    }
    if let Some(k) = d.bias.iter().position(|x| !x.is_finite()) {
        return Err(Error::new(format!(
            "{field}.bias[{k}]: not a finite number ({})",
            d.bias[k]
        )));
    }
    Ok(())
}
