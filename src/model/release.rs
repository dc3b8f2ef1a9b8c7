//! The release model: a network from the 12 actuation numbers to the release state (the
//! object's position and velocity as it leaves the tip), trained on the same dataset as the
//! direct model (its columns `release_x .. release_vz`).
//!
//! The object's flight after the release is exact ballistics ([`crate::throw::landing_point`]),
//! so this one network serves every target: a point at any height, a box, a wall to clear, a
//! target that moves (see [`crate::target`]). The direct landing model stays for the ground
//! plane (the paper's Table 2).
//!
//! The same network, training and file as the direct model (`elastoss-mlp/1`) with 6 outputs;
//! the file says `"direction": "release"` and carries the dataset's grid `levels`, over which
//! the reachable region at any height is found ([`ReleaseModel::region_at`]).

use super::config::TrainConfig;
use super::fit::fit_network;
use super::io::{read_network, write_network, Direction, Extras};
use super::network::{Metrics, Network, TrainedOn};
use super::train::EpochProgress;
use super::{Predictor, INPUTS, RELEASE};
use crate::dataset::workspace::ReachableRegion;
use crate::dataset::{Dataset, RowParts};
use crate::error::{Error, Result};
use crate::throw::{landing_point, ReleaseState};
use std::ops::{Deref, DerefMut};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// `assets/release.json`, embedded: the release model trained on the full paper grid, used
/// with the shipped direct model.
pub const SHIPPED_RELEASE_JSON: &str = include_str!("../../assets/release.json");

/// The release model: (tau_ru, tau) -> release position (x, y, z) and velocity (vx, vy, vz).
///
/// Its metrics are held-out ground-landing errors of the exact flight from the predicted
/// release state, in mm, comparable with the direct model's.
#[derive(Debug, Clone, PartialEq)]
pub struct ReleaseModel {
    /// The network: 12 inputs, 6 outputs.
    pub network: Network,
    /// The grid levels of the dataset it learnt from, when it was a grid.
    pub levels: Option<Vec<f64>>,
}

impl Deref for ReleaseModel {
    type Target = Network;

    fn deref(&self) -> &Network {
        &self.network
    }
}

impl DerefMut for ReleaseModel {
    fn deref_mut(&mut self) -> &mut Network {
        &mut self.network
    }
}

impl ReleaseModel {
    /// The shipped release model ([`SHIPPED_RELEASE_JSON`]).
    pub fn shipped() -> ReleaseModel {
        ReleaseModel::from_json(SHIPPED_RELEASE_JSON).expect("the shipped release model is valid")
    }

    /// The fast evaluator of the release state and its Jacobian.
    pub fn predictor(&self) -> Predictor<RELEASE> {
        Predictor::of_network(&self.network)
    }

    /// Checks sizes, finiteness and non-zero scales.
    pub fn validate(&self) -> Result<()> {
        self.network.validate(INPUTS, RELEASE)?;
        if let Some(levels) = &self.levels {
            if levels.is_empty() || levels.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid(
                    "levels",
                    "must be finite numbers, at least one",
                ));
            }
        }
        Ok(())
    }

    /// Writes the file atomically (a temporary name, then renamed).
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::files::write_atomically(path, self.to_json()?.as_bytes())
    }

    /// Reads and checks a release model file.
    pub fn load(path: &Path) -> Result<ReleaseModel> {
        crate::files::read_parsed(path, ReleaseModel::from_json)
    }

    /// The release model that goes with the direct model file `model_path`: `release.json`
    /// beside it when it was trained on the same data (as `learn` leaves them).
    pub fn beside(model_path: &Path, model: &super::Model) -> Result<Option<ReleaseModel>> {
        let beside = model_path.with_file_name("release.json");
        if !beside.is_file() {
            return Ok(None);
        }
        let release = ReleaseModel::load(&beside)?;
        let data = |t: &Option<TrainedOn>| t.as_ref().map(|t| t.checksum.clone());
        Ok((data(&model.trained_on) == data(&release.trained_on)).then_some(release))
    }

    /// The file's text: `elastoss-mlp/1` with `"direction": "release"`, 12 inputs, 6 outputs.
    pub fn to_json(&self) -> Result<String> {
        self.validate()?;
        let extras = Extras {
            levels: self.levels.clone(),
            ..Extras::default()
        };
        write_network(&self.network, Direction::Release, &extras)
    }

    /// Parses and checks the file's text.
    pub fn from_json(text: &str) -> Result<ReleaseModel> {
        let (network, extras) = read_network(text, Direction::Release)?;
        let model = ReleaseModel {
            network,
            levels: extras.levels,
        };
        model.validate()?;
        Ok(model)
    }

    /// The predicted release states of the model's grid (none without levels); a caller that
    /// asks for regions at many heights keeps them ([`region_of_states`]).
    pub fn grid_states(&self) -> Vec<[f64; RELEASE]> {
        let Some(levels) = self.levels.as_deref() else {
            return Vec::new();
        };
        let predictor = self.predictor();
        let n = levels.len();
        (0..n.pow(6))
            .map(|index| {
                let mut rest = index;
                let mut tau = [0.0; 6];
                for slot in (0..6).rev() {
                    tau[slot] = levels[rest % n];
                    rest /= n;
                }
                predictor.predict_tau(&tau)
            })
            .collect()
    }

    /// The highest point any throw of the grid reaches (predicted), in z.
    pub fn highest_apex_m(&self, gravity_m_s2: f64) -> f64 {
        highest_apex_of_states(&self.grid_states(), gravity_m_s2)
    }

    /// The region where the throws of the grid cross the height `z_m` on their way down,
    /// from the predicted release states over the model's grid (`gravity_m_s2` pulls along
    /// -z). Refuses a model without levels, and a height no throw comes down through.
    pub fn region_at(&self, gravity_m_s2: f64, z_m: f64) -> Result<ReachableRegion> {
        if self.levels.is_none() {
            return Err(Error::invalid(
                "levels",
                "the release model records no grid levels",
            ));
        }
        region_of_states(&self.grid_states(), gravity_m_s2, z_m)
    }
}

/// The highest point the flights from `states` reach, in z.
pub fn highest_apex_of_states(states: &[[f64; RELEASE]], gravity_m_s2: f64) -> f64 {
    states
        .iter()
        .map(|s| crate::target::apex_z(&release_state(s), gravity_m_s2))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The region where the flights from the release `states` of a grid
/// ([`ReleaseModel::grid_states`]) come down through the height `z_m`.
pub fn region_of_states(
    states: &[[f64; RELEASE]],
    gravity_m_s2: f64,
    z_m: f64,
) -> Result<ReachableRegion> {
    let crossings: Vec<[f64; 2]> = states
        .iter()
        .filter_map(|s| crossing_of(s, gravity_m_s2, z_m))
        .collect();
    ReachableRegion::new(&crossings).map_err(|_| {
        Error::invalid(
            "target",
            format!("no throw of the grid comes down through z = {z_m} m"),
        )
    })
}

/// The region where the throws of `data` come down through the height `z_m`, from the exact
/// flights of their recorded release states.
pub fn dataset_region_at(data: &Dataset, gravity_m_s2: f64, z_m: f64) -> Result<ReachableRegion> {
    let crossings: Vec<[f64; 2]> = data
        .rows
        .iter()
        .filter_map(|r| crossing_of(&r.release(), gravity_m_s2, z_m))
        .collect();
    ReachableRegion::new(&crossings).map_err(|_| {
        Error::invalid(
            "target",
            format!("no throw of the dataset comes down through z = {z_m} m"),
        )
    })
}

/// The release state's six numbers as a [`ReleaseState`] (time unknown here: 0).
pub fn release_state(state: &[f64; RELEASE]) -> ReleaseState {
    ReleaseState {
        time_s: 0.0,
        position_m: [state[0], state[1], state[2]],
        velocity_m_s: [state[3], state[4], state[5]],
    }
}

/// Where a flight from `state` comes down through the height `z_m` (x, y), if it does.
fn crossing_of(state: &[f64; RELEASE], gravity_m_s2: f64, z_m: f64) -> Option<[f64; 2]> {
    let release = release_state(state);
    let [.., z0] = release.position_m;
    let vz = release.velocity_m_s[2];
    (vz * vz + 2.0 * gravity_m_s2 * (z0 - z_m) >= 0.0).then(|| {
        let (p, _) = landing_point(&release, gravity_m_s2, z_m);
        [p[0], p[1]]
    })
}

/// Trains the release model on `data` with the direct model's split of `config.seed` (members
/// on at most `threads` threads), and records the held-out error: the distance between each
/// test row's landing and the exact flight's from the predicted release state, in mm.
pub fn fit_release(
    data: &Dataset,
    config: &TrainConfig,
    threads: usize,
    progress: &mut dyn FnMut(&EpochProgress),
    stop: &AtomicBool,
) -> Result<ReleaseModel> {
    let (network, split) = fit_network(data, config, threads, |r| r.release(), progress, stop)?;
    let scenario = data
        .sidecar
        .as_ref()
        .map(|s| s.scenario.clone())
        .unwrap_or_else(crate::scenario::Scenario::paper);
    let mut model = ReleaseModel {
        network,
        levels: data.sidecar.as_ref().map(|s| s.levels.clone()),
    };
    let predictor = model.predictor();
    let misses_mm: Vec<f64> = split
        .test
        .iter()
        .map(|&r| {
            let row = &data.rows[r];
            let state = predictor.predict(&row.inputs());
            let (p, _) = landing_point(
                &release_state(&state),
                scenario.gravity_m_s2,
                scenario.ground_z_m,
            );
            let l = row.landing();
            1e3 * (p[0] - l[0]).hypot(p[1] - l[1])
        })
        .collect();
    model.network.metrics = Some(Metrics::of_misses_mm(&misses_mm));
    model.network.trained_on = Some(TrainedOn::of(data));
    Ok(model)
}
