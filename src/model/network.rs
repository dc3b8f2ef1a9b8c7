//! The network both models are made of: normalised inputs -> one hidden layer -> linear
//! outputs -> de-normalised, with where it came from and how well it did. The direct model
//! ([`super::Model`], 12 -> 3) and the inverse ([`super::InverseModel`], 2 -> 6) add only
//! their own fields to it.

use super::activation::Activation;
use super::config::TrainingInfo;
use super::normalization::Normalization;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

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

/// Which data a model was trained on (the dataset path and its sidecar checksum), and the arm
/// the data was thrown with.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrainedOn {
    /// The dataset path as given to `train`.
    pub data: String,
    /// The dataset's row checksum from its sidecar.
    pub checksum: String,
    /// The arm (scenario) the dataset was made with, from its sidecar: the arm the model
    /// knows. Files from before it have none and count as the paper arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<crate::scenario::Scenario>,
    /// The scenario's digest (`fnv1a64:` of its JSON), to name the arm in one word.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_digest: Option<String>,
    /// Throws aimed across the workspace that were trained on besides the grid's rows.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub aimed: Option<crate::dataset::AimedThrows>,
}

impl TrainedOn {
    /// The record of `data`: its path, its checksum and the arm of its sidecar.
    pub fn of(data: &crate::dataset::Dataset) -> TrainedOn {
        let scenario = data.sidecar.as_ref().map(|s| s.scenario.clone());
        TrainedOn {
            data: data.path.display().to_string(),
            checksum: data.checksum.clone(),
            scenario_digest: scenario.as_ref().map(crate::scenario::Scenario::digest),
            scenario,
            aimed: data.aimed.clone(),
        }
    }
}

/// Held-out landing errors, in millimetres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean Euclidean distance between predicted and true landing points on the test rows.
    pub test_mean_mm: f64,
    /// Largest such distance.
    pub test_max_mm: f64,
}

impl Metrics {
    /// The mean and the largest of `misses_mm` (0 and 0 for none).
    pub fn of_misses_mm(misses_mm: &[f64]) -> Metrics {
        Metrics {
            test_mean_mm: misses_mm.iter().sum::<f64>() / misses_mm.len().max(1) as f64,
            test_max_mm: misses_mm.iter().fold(0.0, |m: f64, &e| m.max(e)),
        }
    }
}

/// A one-hidden-layer network of any size with its provenance: the fields the direct and
/// the inverse model share (and their files, see [`super::MODEL_FORMAT`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Network {
    /// The hidden layer's activation.
    pub activation: Activation,
    /// Normalisation of the inputs.
    pub input_normalization: Normalization,
    /// Normalisation of the outputs (z-score when trained here).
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
}

impl Network {
    /// Number of hidden units.
    pub fn units(&self) -> usize {
        self.hidden.outputs
    }

    /// The network's output for `input`, in f64: normalise, hidden layer, linear output
    /// layer, de-normalise. The sizes must fit (see [`Network::validate`]).
    pub fn forward<const I: usize, const O: usize>(&self, input: &[f64; I]) -> [f64; O] {
        let x = self.input_normalization.normalize_row(input);
        let (hidden, output) = (&self.hidden, &self.output);
        let mut out = [0.0; O];
        out.copy_from_slice(&output.bias);
        for h in 0..hidden.outputs {
            let mut z = hidden.bias[h];
            for (w, xi) in hidden.row(h).iter().zip(&x) {
                z += w * xi;
            }
            let a = self.activation.apply(z);
            for (o, out_o) in out.iter_mut().enumerate() {
                *out_o += output.weights[o * output.inputs + h] * a;
            }
        }
        self.output_normalization.denormalize_row(&out)
    }

    /// The ensemble of `members` as one network: its prediction is the mean of theirs. With
    /// one normalisation and one activation, (1/K) sum_k (W2_k s(W1_k x + b1_k) + b2_k) is a
    /// single hidden layer of the stacked rows W1_k, b1_k, read out by the side-by-side W2_k / K,
    /// plus the mean b2. Refuses members that differ in normalisation, activation or shape. The
    /// result has no metrics or provenance; the first member's training record.
    pub fn average(members: &[&Network]) -> Result<Network> {
        let first = *members
            .first()
            .ok_or_else(|| Error::new("ensemble: no members"))?;
        let (inputs, outputs) = (first.hidden.inputs, first.output.outputs);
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
                || m.hidden.inputs != inputs
                || m.output.outputs != outputs
            {
                return Err(Error::new(format!(
                    "ensemble: member {k} normalises differently from member 0 (trained on other rows?)"
                )));
            }
        }
        let k = members.len() as f64;
        let units: usize = members.iter().map(|m| m.units()).sum();
        let mut hidden = Dense::zeros(inputs, units);
        let mut output = Dense::zeros(units, outputs);
        let mut offset = 0;
        for m in members {
            let n = m.units();
            hidden.weights[offset * inputs..(offset + n) * inputs]
                .copy_from_slice(&m.hidden.weights);
            hidden.bias[offset..offset + n].copy_from_slice(&m.hidden.bias);
            for o in 0..outputs {
                for h in 0..n {
                    output.weights[o * units + offset + h] = m.output.weights[o * n + h] / k;
                }
                output.bias[o] += m.output.bias[o] / k;
            }
            offset += n;
        }
        Ok(Network {
            activation: first.activation,
            input_normalization: first.input_normalization.clone(),
            output_normalization: first.output_normalization.clone(),
            hidden,
            output,
            trained_on: None,
            metrics: None,
            training: first.training.clone(),
        })
    }

    /// Checks the sizes (`inputs` -> any number of hidden units -> `outputs`), finiteness,
    /// non-zero scales and the metrics; the message names the field (as in the file) and the
    /// reason.
    pub fn validate(&self, inputs: usize, outputs: usize) -> Result<()> {
        check_normalization("input_normalization", &self.input_normalization, inputs)?;
        check_normalization("output_normalization", &self.output_normalization, outputs)?;
        let units = self.hidden.outputs;
        if units == 0 {
            return Err(Error::invalid("layers[0]", "the hidden layer has no units"));
        }
        check_dense("layers[0]", &self.hidden, inputs, units)?;
        check_dense("layers[1]", &self.output, units, outputs)?;
        if let Some(m) = &self.metrics {
            for (name, v) in [
                ("test_mean_mm", m.test_mean_mm),
                ("test_max_mm", m.test_max_mm),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(Error::invalid(
                        format!("metrics.{name}"),
                        format!("must be a finite number >= 0, got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn check_normalization(field: &str, n: &Normalization, len: usize) -> Result<()> {
    for (part, v) in [("shift", &n.shift), ("scale", &n.scale)] {
        if v.len() != len {
            return Err(Error::invalid(
                format!("{field}.{part}"),
                format!("expected {len} numbers, got {}", v.len()),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid(
                format!("{field}.{part}[{i}]"),
                format!("not a finite number ({})", v[i]),
            ));
        }
    }
    if let Some(i) = n.scale.iter().position(|&x| x <= 0.0) {
        return Err(Error::invalid(
            format!("{field}.scale[{i}]"),
            format!("must be > 0, got {}", n.scale[i]),
        ));
    }
    Ok(())
}

fn check_dense(field: &str, d: &Dense, inputs: usize, outputs: usize) -> Result<()> {
    if d.inputs != inputs || d.outputs != outputs {
        return Err(Error::invalid(
            field,
            format!(
                "expected {outputs} rows of {inputs} weights, got {} rows of {}",
                d.outputs, d.inputs
            ),
        ));
    }
    if d.weights.len() != inputs * outputs || d.bias.len() != outputs {
        return Err(Error::invalid(
            field,
            format!(
                "{} weights and {} biases do not fit {outputs} x {inputs}",
                d.weights.len(),
                d.bias.len()
            ),
        ));
    }
    if let Some(k) = d.weights.iter().position(|x| !x.is_finite()) {
        return Err(Error::invalid(
            format!("{field}.weights[{}][{}]", k / inputs, k % inputs),
            format!("not a finite number ({})", d.weights[k]),
        ));
    }
    if let Some(k) = d.bias.iter().position(|x| !x.is_finite()) {
        return Err(Error::invalid(
            format!("{field}.bias[{k}]"),
            format!("not a finite number ({})", d.bias[k]),
        ));
    }
    Ok(())
}

/// The arm a model is used on, and how it was chosen ([`Network::arm_for`]).
#[derive(Debug, Clone)]
pub struct ArmChoice {
    pub scenario: crate::scenario::Scenario,
    /// A note for the user when the arm was assumed (older files record none).
    pub note: Option<String>,
}

impl Network {
    /// The arm the model was trained for, when its file records one.
    pub fn arm(&self) -> Option<&crate::scenario::Scenario> {
        self.trained_on.as_ref()?.scenario.as_ref()
    }

    /// The arm to throw with: `given` (a scenario the user named) must be the model's own arm;
    /// without one, the model's arm; a file that records no arm counts as the paper arm (with
    /// a note), or takes `given` as it is. A different arm is refused with the differing
    /// fields: a model knows only the arm it was trained for.
    pub fn arm_for(&self, given: Option<crate::scenario::Scenario>) -> Result<ArmChoice> {
        use crate::scenario::Scenario;
        match (self.arm(), given) {
            (Some(own), None) => Ok(ArmChoice {
                scenario: own.clone(),
                note: None,
            }),
            (Some(own), Some(given)) => {
                let differences = own.differences(&given);
                if differences.is_empty() {
                    return Ok(ArmChoice {
                        scenario: given,
                        note: None,
                    });
                }
                let shown: Vec<&str> = differences.iter().take(4).map(String::as_str).collect();
                let more = differences.len().saturating_sub(shown.len());
                Err(Error::invalid(
                    "scenario",
                    format!(
                        "'{}' is not the arm the model was trained for ('{}'): {}{}; learn a thrower for this arm first",
                        given.name,
                        own.name,
                        shown.join(", "),
                        if more > 0 {
                            format!(" and {more} more")
                        } else {
                            String::new()
                        }
                    ),
                ))
            }
            (None, Some(given)) => Ok(ArmChoice {
                scenario: given,
                note: None,
            }),
            (None, None) => Ok(ArmChoice {
                scenario: Scenario::paper(),
                note: Some(
                    "the model file records no arm (made before models knew theirs): using the paper arm"
                        .to_string(),
                ),
            }),
        }
    }
}
