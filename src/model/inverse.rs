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

use super::config::TrainConfig;
use super::fit::TEST_FRACTION;
use super::io::{read_network, write_network, Direction, Extras, RowsFile};
use super::network::{Metrics, Network, TrainedOn};
use super::train::{train_network, EpochProgress};
use super::{Model, Predictor, Split, GOAL, TAU};
use crate::actuation::Tau;
use crate::dataset::{Dataset, RowParts};
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::ops::{Deref, DerefMut};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// `assets/inverse.json`, embedded: the inverse trained on the full paper grid, used for
/// `--inverse shipped`.
pub const SHIPPED_INVERSE_JSON: &str = include_str!("../../assets/inverse.json");

/// How [`fit_inverse`] measures the inverse's held-out error.
#[derive(Debug, Clone, Copy)]
pub enum InverseCheck<'a> {
    /// Through the direct model's predicted landing (no simulation).
    Model(&'a Model),
    /// Thrown on the arm: the inverse's answers for the landings of up to `goals` test rows,
    /// on at most `threads` workers (for an inverse trained before any direct model).
    Thrown {
        scenario: &'a crate::scenario::Scenario,
        goals: usize,
        threads: usize,
    },
}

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

    /// As the file's `rows` object.
    fn to_file(self) -> RowsFile {
        let (kind, cell_m) = match self {
            InverseRows::All => ("all", None),
            InverseRows::Canonical { cell_m } => ("canonical", Some(cell_m)),
        };
        RowsFile {
            cell_m,
            kind: kind.to_string(),
        }
    }

    /// From the file's `rows` object.
    fn from_file(rows: RowsFile) -> Result<InverseRows> {
        match (rows.kind.as_str(), rows.cell_m) {
            ("all", _) => Ok(InverseRows::All),
            ("canonical", Some(cell_m)) => Ok(InverseRows::Canonical { cell_m }),
            ("canonical", None) => Err(Error::invalid("rows.cell_m", "missing")),
            (other, _) => Err(Error::invalid(
                "rows.kind",
                format!("unknown \"{other}\" (expected all or canonical)"),
            )),
        }
    }
}

/// The inverse model: goal (x, y) on the ground -> forward actuation tau (tau_ru = -tau).
///
/// Its network's fields are reached through it (`inverse.hidden`, `inverse.metrics`, ...): an
/// inverse is a [`Network`] of 2 inputs and 6 outputs plus its bound and rows. Its metrics
/// are held-out errors through the direct model (see [`fit_inverse`]).
#[derive(Debug, Clone, PartialEq)]
pub struct InverseModel {
    /// The network: goal (x, y) -> the 6 tau values (linear, then clamped to `output_bound`).
    pub network: Network,
    /// Every tau value is clamped to [-output_bound, output_bound] (the scenario's tau bound).
    pub output_bound: f64,
    /// Which rows it learnt from.
    pub rows: InverseRows,
}

impl Deref for InverseModel {
    type Target = Network;

    fn deref(&self) -> &Network {
        &self.network
    }
}

impl DerefMut for InverseModel {
    fn deref_mut(&mut self) -> &mut Network {
        &mut self.network
    }
}

impl InverseModel {
    /// The tau for `goal`: the network's output clamped to the bound.
    ///
    /// Clamping rather than a squashing output (e.g. a scaled tanh): the training targets all
    /// lie in the box, so the least-squares fit is already inside it where it has data and the
    /// clamp (the projection onto the box, the nearest admissible tau) only acts where the
    /// network extrapolates; and the output layer stays the linear one of the direct model.
    pub fn predict(&self, goal: [f64; 2]) -> Tau {
        let tau: [f64; TAU] = self.network.forward(&goal);
        tau.map(|v| v.clamp(-self.output_bound, self.output_bound))
    }

    /// The shipped inverse ([`SHIPPED_INVERSE_JSON`]).
    pub fn shipped() -> InverseModel {
        InverseModel::from_json(SHIPPED_INVERSE_JSON).expect("the shipped inverse is valid")
    }

    /// Checks sizes, finiteness and the bound; the message names the field and the reason.
    pub fn validate(&self) -> Result<()> {
        self.network.validate(GOAL, TAU)?;
        if !(self.output_bound.is_finite() && self.output_bound > 0.0) {
            return Err(Error::invalid(
                "output_bound",
                format!("must be a finite number > 0, got {}", self.output_bound),
            ));
        }
        if let InverseRows::Canonical { cell_m } = self.rows {
            if !(cell_m.is_finite() && cell_m > 0.0) {
                return Err(Error::invalid(
                    "rows.cell_m",
                    format!("must be a finite number > 0, got {cell_m}"),
                ));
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

    /// The inverse that goes with the direct model file `model_path` (already read as
    /// `model`): `inverse.json` beside it when it was trained on the same data (as `learn`
    /// leaves them); `None` when there is none or it is of other data.
    pub fn beside(model_path: &Path, model: &Model) -> Result<Option<InverseModel>> {
        let beside = model_path.with_file_name("inverse.json");
        if !beside.is_file() {
            return Ok(None);
        }
        let inverse = InverseModel::load(&beside)?;
        let data = |t: &Option<TrainedOn>| t.as_ref().map(|t| t.checksum.clone());
        Ok((data(&model.trained_on) == data(&inverse.trained_on)).then_some(inverse))
    }

    /// The file's text: `elastoss-mlp/1` with `"direction": "inverse"`, 2 inputs, 6 outputs,
    /// `output_bound` and `rows`.
    pub fn to_json(&self) -> Result<String> {
        self.validate()?;
        let extras = Extras {
            output_bound: Some(self.output_bound),
            rows: Some(self.rows.to_file()),
            ..Extras::default()
        };
        write_network(&self.network, Direction::Inverse, &extras)
    }

    /// Parses and checks the file's text.
    pub fn from_json(text: &str) -> Result<InverseModel> {
        let (network, extras) = read_network(text, Direction::Inverse)?;
        let model = InverseModel {
            network,
            output_bound: extras
                .output_bound
                .ok_or_else(|| Error::invalid("output_bound", "missing"))?,
            rows: InverseRows::from_file(
                extras
                    .rows
                    .ok_or_else(|| Error::invalid("rows", "missing"))?,
            )?,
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
    let model = InverseModel {
        network: train_network(goals, taus, config, 0, progress, stop)?,
        output_bound: tau_bound,
        rows,
    };
    model.validate()?;
    Ok(model)
}

/// Trains the inverse on `data` with the train/test split of `config.seed` (the direct
/// model's), learning from the [`InverseRows`] `rows` of the training part, and records the
/// held-out error as `check` says: through the direct model (for each test row, the distance
/// between its landing, the goal, and the model's predicted landing for the inverse's tau, in
/// mm: a simulator-free proxy) or thrown on the arm (the inverse's tau for some of the test
/// rows' landings, where each landed).
#[allow(clippy::too_many_arguments)]
pub fn fit_inverse(
    data: &Dataset,
    check: InverseCheck<'_>,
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
    let miss_mm =
        |goal: [f64; 2], landed: [f64; 3]| 1e3 * (landed[0] - goal[0]).hypot(landed[1] - goal[1]);
    let misses_mm: Vec<f64> = match check {
        InverseCheck::Model(direct) => {
            let predictor = Predictor::new(direct);
            split
                .test
                .iter()
                .map(|&r| {
                    miss_mm(
                        landings[r],
                        predictor.predict_tau(&model.predict(landings[r])),
                    )
                })
                .collect()
        }
        InverseCheck::Thrown {
            scenario,
            goals,
            threads,
        } => {
            let tested = &split.test[..goals.min(split.test.len())];
            let taus: Vec<Tau> = tested.iter().map(|&r| model.predict(landings[r])).collect();
            let thrown = crate::dataset::simulate_rows_on_threads(
                scenario,
                &taus,
                threads,
                "inverse check",
                stop,
            )?;
            if thrown.len() < taus.len() {
                return Err(Error::interrupted("the inverse's check was interrupted"));
            }
            tested
                .iter()
                .zip(&thrown)
                .map(|(&r, row)| miss_mm(landings[r], row.landing()))
                .collect()
        }
    };
    model.metrics = Some(Metrics::of_misses_mm(&misses_mm));
    model.trained_on = Some(TrainedOn::of(data));
    Ok(model)
}
