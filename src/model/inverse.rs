//! The amortised inverse: a network straight from a goal on the ground (landing x, y) to the
//! forward actuation tau, trained on the same dataset as the direct model. It answers in
//! about a microsecond, with no search; on its own its throws miss by centimetres (the map
//! from tau to the landing is many-to-one, see [`InverseRows`]), so its main use is as the
//! first start point of the Basin-Hopping search on the direct model
//! ([`crate::solve::goal::warm_start_from_inverse`]).
//!
//! It is the same network, training and file as the direct model ([`super::train`], the
//! `elastoss-mlp/1` file) with 2 inputs and 6 outputs; the file says `"direction": "inverse"`
//! and carries the bound the outputs are clamped to (`output_bound`).

use super::fit::TEST_FRACTION;
use super::io::{network_json, read_network, Direction, Extras, NetworkRef, Obj};
use super::mlp::{
    check_dense, check_normalization, forward, Dense, Metrics, TrainedOn, TrainingInfo,
};
use super::normalization::Normalization;
use super::train::{train_network, EpochProgress, TrainConfig};
use super::{Activation, Model, Predictor, Split, GOAL, TAU};
use crate::actuation::Tau;
use crate::dataset::{Dataset, RowParts};
use crate::error::{Error, Result};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// `assets/inverse.json`, embedded: the inverse trained on the full paper grid, used for
/// `--inverse shipped`.
pub const SHIPPED_INVERSE_JSON: &str = include_str!("../../assets/inverse.json");

/// Which training rows the inverse learns from.
///
/// Many actuation sets land at (nearly) the same point, each far from the others in tau, and
/// a network trained on all of them learns their mean, which may land somewhere else
/// entirely. `Canonical` keeps one representative per ground cell, the set of least effort
/// (smallest ||tau||), so that each goal has one answer that varies little from cell to cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InverseRows {
    /// Every training row.
    All,
    /// Per square ground cell of this side, the row with the smallest ||tau||.
    Canonical {
        /// The cell side, in metres.
        cell_m: f64,
    },
}

impl InverseRows {
    /// The default: canonical rows on 2 cm cells.
    pub const DEFAULT: InverseRows = InverseRows::Canonical { cell_m: 0.02 };

    fn to_json(self) -> Value {
        match self {
            InverseRows::All => json!({"kind": "all"}),
            InverseRows::Canonical { cell_m } => json!({"kind": "canonical", "cell_m": cell_m}),
        }
    }
}

/// The inverse model: goal (x, y) on the ground -> forward actuation tau (tau_ru = -tau).
#[derive(Debug, Clone, PartialEq)]
pub struct InverseModel {
    /// The hidden layer's activation.
    pub activation: Activation,
    /// Normalisation of the goal (x, y).
    pub input_normalization: Normalization,
    /// Normalisation of the 6 tau values.
    pub output_normalization: Normalization,
    /// Goal -> hidden units.
    pub hidden: Dense,
    /// Hidden units -> tau (linear, then clamped to `output_bound`).
    pub output: Dense,
    /// Every tau value is clamped to [-output_bound, output_bound] (the scenario's tau bound).
    pub output_bound: f64,
    /// Which rows it learnt from.
    pub rows: InverseRows,
    /// The data it was trained on; required to save.
    pub trained_on: Option<TrainedOn>,
    /// Held-out errors through the direct model (see [`fit_inverse`]); required to save.
    pub metrics: Option<Metrics>,
    /// How it was trained (optional in files).
    pub training: Option<TrainingInfo>,
}

impl InverseModel {
    /// The tau for `goal`: the network's output clamped to the bound.
    ///
    /// Clamping rather than a squashing output (e.g. a scaled tanh): the training targets all
    /// lie in the box, so the least-squares fit is already inside it where it has data and the
    /// clamp (the projection onto the box, the nearest admissible tau) only acts where the
    /// network extrapolates; and the output layer stays the linear one of the direct model.
    pub fn predict(&self, goal: [f64; 2]) -> Tau {
        let tau: [f64; TAU] = forward(
            self.activation,
            &self.input_normalization,
            &self.output_normalization,
            &self.hidden,
            &self.output,
            &goal,
        );
        tau.map(|v| v.clamp(-self.output_bound, self.output_bound))
    }

    /// Number of hidden units.
    pub fn units(&self) -> usize {
        self.hidden.outputs
    }

    /// The shipped inverse ([`SHIPPED_INVERSE_JSON`]).
    pub fn shipped() -> InverseModel {
        InverseModel::from_json(SHIPPED_INVERSE_JSON).expect("the shipped inverse is valid")
    }

    /// Checks sizes, finiteness and the bound; the message names the field and the reason.
    pub fn validate(&self) -> Result<()> {
        check_normalization("input_normalization", &self.input_normalization, GOAL)?;
        check_normalization("output_normalization", &self.output_normalization, TAU)?;
        let units = self.hidden.outputs;
        if units == 0 {
            return Err(Error::new("layers[0]: the hidden layer has no units"));
        }
        check_dense("layers[0]", &self.hidden, GOAL, units)?;
        check_dense("layers[1]", &self.output, units, TAU)?;
        if !(self.output_bound.is_finite() && self.output_bound > 0.0) {
            return Err(Error::new(format!(
                "output_bound: must be a finite number > 0, got {}",
                self.output_bound
            )));
        }
        if let InverseRows::Canonical { cell_m } = self.rows {
            if !(cell_m.is_finite() && cell_m > 0.0) {
                return Err(Error::new(format!(
                    "rows.cell_m: must be a finite number > 0, got {cell_m}"
                )));
            }
        }
        Ok(())
    }

    /// Writes the file (temporary name, then renamed); refuses an invalid model or one without
    /// `trained_on` and `metrics`.
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::files::write_atomically(path, self.to_json()?.as_bytes())
    }

    /// Reads and checks an inverse model file.
    pub fn load(path: &Path) -> Result<InverseModel> {
        crate::files::read_parsed(path, InverseModel::from_json)
    }

    /// The file's text: `elastoss-mlp/1` with `"direction": "inverse"`, 2 inputs, 6 outputs,
    /// `output_bound` and `rows`.
    pub fn to_json(&self) -> Result<String> {
        self.validate()?;
        network_json(
            &NetworkRef {
                direction: Direction::Inverse,
                activation: self.activation,
                input_normalization: &self.input_normalization,
                output_normalization: &self.output_normalization,
                hidden: &self.hidden,
                output: &self.output,
                trained_on: self.trained_on.as_ref(),
                metrics: self.metrics.as_ref(),
                training: self.training.as_ref(),
            },
            Extras {
                output_bound: Some(self.output_bound),
                rows: Some(self.rows.to_json()),
                ..Extras::default()
            },
        )
    }

    /// Parses and checks the file's text.
    pub fn from_json(text: &str) -> Result<InverseModel> {
        let value: Value =
            serde_json::from_str(text).map_err(|e| Error::new(format!("not JSON: {e}")))?;
        let top = Obj::new(&value, "model")?;
        let net = read_network(&top, Direction::Inverse)?;
        let r = top.obj("rows")?;
        let rows = match r.str("kind")? {
            "all" => InverseRows::All,
            "canonical" => InverseRows::Canonical {
                cell_m: r.f64("cell_m")?,
            },
            other => {
                return Err(Error::new(format!(
                    "rows.kind: unknown \"{other}\" (expected all or canonical)"
                )))
            }
        };
        let model = InverseModel {
            activation: net.activation,
            input_normalization: net.input_normalization,
            output_normalization: net.output_normalization,
            hidden: net.hidden,
            output: net.output,
            output_bound: top.f64("output_bound")?,
            rows,
            trained_on: Some(net.trained_on),
            metrics: Some(net.metrics),
            training: net.training,
        };
        model.validate()?;
        Ok(model)
    }
}

/// The rows of `rows` that [`InverseRows`] keeps, ascending.
pub fn inverse_rows(
    landings: &[[f64; 2]],
    taus: &[Tau],
    rows: &[usize],
    which: InverseRows,
) -> Vec<usize> {
    let cell_m = match which {
        InverseRows::All => return rows.to_vec(),
        InverseRows::Canonical { cell_m } => cell_m,
    };
    let effort = |r: usize| taus[r].iter().map(|v| v * v).sum::<f64>();
    let mut best: BTreeMap<(i64, i64), usize> = BTreeMap::new();
    for &r in rows {
        let cell = (
            (landings[r][0] / cell_m).floor() as i64,
            (landings[r][1] / cell_m).floor() as i64,
        );
        best.entry(cell)
            .and_modify(|b| {
                // Ties go to the lower row, so the choice does not depend on the order given.
                if (effort(r), r) < (effort(*b), *b) {
                    *b = r;
                }
            })
            .or_insert(r);
    }
    let mut kept: Vec<usize> = best.into_values().collect();
    kept.sort_unstable();
    kept
}

/// Trains the inverse on (goal, tau) pairs: the training algorithm of [`super::train`] on a
/// 2 -> units -> 6 network, outputs clamped to `tau_bound` when used. `trained_on` and
/// `metrics` are left unset.
pub fn train_inverse(
    goals: &[[f64; GOAL]],
    taus: &[Tau],
    tau_bound: f64,
    rows: InverseRows,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<InverseModel> {
    let net = train_network(goals, taus, config, 0, progress, stop)?;
    let model = InverseModel {
        activation: config.activation,
        input_normalization: net.input_normalization,
        output_normalization: net.output_normalization,
        hidden: net.hidden,
        output: net.output,
        output_bound: tau_bound,
        rows,
        trained_on: None,
        metrics: None,
        training: Some(net.training),
    };
    model.validate()?;
    Ok(model)
}

/// Trains the inverse on `data` with the train/test split of `config.seed` (the direct
/// model's), learning from the [`InverseRows`] `rows` of the training part, and records the
/// held-out error: for each test row, the distance between its landing (the goal) and the
/// `direct` model's predicted landing for the inverse's tau, in mm (a simulator-free proxy;
/// `evaluate --inverse` throws in the simulator).
#[allow(clippy::too_many_arguments)]
pub fn fit_inverse(
    data: &Dataset,
    direct: &Model,
    tau_bound: f64,
    rows: InverseRows,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<InverseModel> {
    let landings: Vec<[f64; 2]> = data
        .rows
        .iter()
        .map(|r| {
            let l = r.landing();
            [l[0], l[1]]
        })
        .collect();
    let taus: Vec<Tau> = data.rows.iter().map(|r| r.tau()).collect();
    let split = Split::new(landings.len(), TEST_FRACTION, config.seed)?;
    let kept = inverse_rows(&landings, &taus, &split.train, rows);
    let goals: Vec<[f64; 2]> = kept.iter().map(|&r| landings[r]).collect();
    let targets: Vec<Tau> = kept.iter().map(|&r| taus[r]).collect();
    let mut model = train_inverse(&goals, &targets, tau_bound, rows, config, progress, stop)?;
    let predictor = Predictor::new(direct);
    let misses_mm: Vec<f64> = split
        .test
        .iter()
        .map(|&r| {
            let p = predictor.predict_tau(&model.predict(landings[r]));
            1e3 * (p[0] - landings[r][0]).hypot(p[1] - landings[r][1])
        })
        .collect();
    model.metrics = Some(Metrics {
        test_mean_mm: misses_mm.iter().sum::<f64>() / misses_mm.len().max(1) as f64,
        test_max_mm: misses_mm.iter().fold(0.0, |m: f64, &e| m.max(e)),
    });
    model.trained_on = Some(TrainedOn {
        data: data.path.display().to_string(),
        checksum: data.checksum.clone(),
    });
    Ok(model)
}
