//! The direct model: the [`Network`] from the 12 actuation numbers to the landing point, with
//! the ground region its training data covers.

use super::io::{read_network, write_network, Direction, Extras};
use super::network::Network;
use super::{INPUTS, OUTPUTS};
use crate::error::Result;
use std::borrow::Cow;
use std::ops::{Deref, DerefMut};
use std::path::Path;

/// The direct model from the 12 actuation numbers (tau_ru, tau) to the landing point (x, y, z).
///
/// Its network's fields are reached through it (`model.hidden`, `model.trained_on`, ...):
/// a direct model is a [`Network`] of 12 inputs and 3 outputs plus its workspace.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The network: 12 inputs, 3 outputs (z-scored when trained here).
    pub network: Network,
    /// The ground region its training data covers (the file's `workspace` object): lets the
    /// solver tell a reachable goal from an unreachable one without the dataset.
    pub workspace: Option<crate::dataset::workspace::ReachableRegion>,
}

impl Deref for Model {
    type Target = Network;

    fn deref(&self) -> &Network {
        &self.network
    }
}

impl DerefMut for Model {
    fn deref_mut(&mut self) -> &mut Network {
        &mut self.network
    }
}

impl Model {
    /// A direct model of `network`, without a workspace.
    pub fn new(network: Network) -> Model {
        Model {
            network,
            workspace: None,
        }
    }

    /// The predicted landing point for the 12 inputs (tau_ru a1..b3, tau a1..b3).
    ///
    /// Allocation-free; [`super::Predictor`] gives bit-identical values (same summation order)
    /// plus the Jacobian.
    pub fn predict(&self, input: &[f64; INPUTS]) -> [f64; OUTPUTS] {
        self.network.forward(input)
    }

    /// The ensemble of `members` as one model ([`Network::average`]).
    pub fn average(members: &[Model]) -> Result<Model> {
        let networks: Vec<&Network> = members.iter().map(|m| &m.network).collect();
        Ok(Model::new(Network::average(&networks)?))
    }

    /// Checks sizes, finiteness and non-zero scales; the message names the field and the reason.
    pub fn validate(&self) -> Result<()> {
        self.network.validate(INPUTS, OUTPUTS)
    }

    /// Writes the model file: to a temporary name beside `path`, then renamed over it, so a
    /// failure never leaves a half-written model. Refuses an invalid model or one without
    /// `trained_on` and `metrics`.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = self.to_json()?;
        crate::files::write_atomically(path, text.as_bytes())
    }

    /// Reads and checks a model file; errors name the file, the field and the reason.
    pub fn load(path: &Path) -> Result<Model> {
        crate::files::read_parsed(path, Model::from_json)
    }

    /// The model file's text (one line of JSON and a newline).
    pub fn to_json(&self) -> Result<String> {
        self.validate()?;
        let extras = Extras {
            workspace: self.workspace.as_ref().map(Cow::Borrowed),
            ..Extras::default()
        };
        write_network(&self.network, Direction::Direct, &extras)
    }

    /// Parses and checks the model file's text.
    pub fn from_json(text: &str) -> Result<Model> {
        let (network, extras) = read_network(text, Direction::Direct)?;
        let model = Model {
            network,
            workspace: extras.workspace.map(Cow::into_owned),
        };
        model.validate()?;
        Ok(model)
    }
}
